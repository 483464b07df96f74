//! DQN-IK (ch. 6): deep Q-learning inverse kinematics along a Cartesian path.
//!
//! The agent's state is the joint vector θ (§6.2.1); its 3ⁿ actions (3⁷ = 2187 for the Sawyer)
//! move every joint by −δθ, 0 or +δθ at once. After an action the tool pose T(θ) comes from PoE FK
//! (Eq. 6.1), the fitness f is one of Eq. 6.5–6.8 (default Eq. 6.8, f = ‖log(T(θ)⁻¹T_d)‖), and the
//! reward is Eq. 6.9,
//!
//!   R = m · arctan((f_{i−1} − f_i) · (π/2) / f_g),
//!
//! with goal fitness f_g = 0.005 and magnification m = 10 (Table 6.1). Following Algorithm 1, the
//! path's first waypoint is the start posture; for each later waypoint the agent starts from the
//! previous waypoint's solution and acts (Algorithm 1's "episodes") until f ≤ f_g or a step budget
//! runs out. One [`crate::learn::DqnAgent`] (network 7→128→256→2187, Fig. 6.1) learns over the
//! whole path from the replay buffer.
//!
//! ## Faithful and practical settings
//! [`DqnIkOptions::faithful`] is the thesis: δθ = 0.0025°, θ-only state, uniform ε-greedy
//! exploration, a gradient step on every action. Its cost is dominated by the tiny step (tens of
//! actions per millimetre) and the 2187-wide network. [`DqnIkOptions::default`] keeps the agent,
//! the reward and the goal but changes, each as its own option:
//! - [`StepRule::Adaptive`]: δθ grows with the fitness, δθ = clamp(k·f, δθ_min, δθ_max), so far
//!   targets take few actions and near ones stay precise;
//! - [`Exploration::LookAhead`]: exploring actions are the best of all 3ⁿ actions, found by
//!   evaluating every action's fitness with FK in one batch (instead of a uniform draw), with a
//!   fraction of uniform draws kept so that different seeds find different joint trajectories;
//! - `observe_error`: the network also sees the body-frame pose error (scaled by 1/f_g), so what it
//!   learns at one waypoint transfers to the next (θ alone does not say where the target is);
//! - a faster ε decay (0.02 per gradient step to a floor of 0.05) and learning rate 1e-3, so that
//!   after the first few dozen actions the network chooses most actions itself;
//! - `dqn.train_every`: one gradient step every k actions (1 by default; ε decays per gradient
//!   step, so a larger k also slows the decay per action).
//!
//! The report counts how many actions the network chose, how many of those lowered the fitness and
//! how often its greedy choice agreed with the look-ahead's best, so how much the network itself
//! contributes is measured, not assumed. (With ε held at 1 — the look-ahead alone — the same path
//! is solved faster: see benches/README.md. The default keeps the network in charge because that is
//! the method.)
//!
//! The result is a joint trajectory at the waypoint times; velocities and accelerations are finite
//! differences of the positions (optionally smoothed by a centred moving average), and
//! [`DqnIkPlan::evaluate`] gives torques and errors like every other method.

use crate::learn::{DqnAgent, DqnConfig, Epsilon, LearnError};
use crate::path::cartesian::TaskSample;
use crate::path::joint::JointTrajectory;
use crate::path::profiles::finite_difference_rates;
use crate::path::profiles::moving_average;
use poe_core::se3::{Pose, log6};
use poe_core::{Data, Environment, Model};
use std::time::Instant;

/// The fitness of a posture against the desired pose of waypoint j (Eq. 6.5–6.8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fitness {
    /// ‖p − p_d‖ (Eq. 6.5) [m].
    Position,
    /// |Σ p − Σ p_d| (Eq. 6.6) [m]; zero on a whole plane of errors, kept for completeness.
    PositionSum,
    /// ‖v part of log(T⁻¹T_d)‖ (Eq. 6.7).
    LogLinear,
    /// ‖log(T⁻¹T_d)‖, rotation [rad] and translation [m] together (Eq. 6.8).
    Log,
}

impl Fitness {
    /// The fitness of tool pose `t` against `desired`.
    pub fn eval(self, t: &Pose, desired: &Pose) -> f64 {
        match self {
            Fitness::Position => (t.translation - desired.translation).norm(),
            Fitness::PositionSum => (t.translation.sum() - desired.translation.sum()).abs(),
            Fitness::LogLinear => log6(&t.inv_mul(desired)).fixed_rows::<3>(3).norm(),
            Fitness::Log => log6(&t.inv_mul(desired)).norm(),
        }
    }

    /// Whether orientation enters the fitness.
    pub fn tracks_orientation(self) -> bool {
        self == Fitness::Log
    }
}

/// How far one action moves a joint. Serde: `{"kind": "fixed", "step_rad": 4.363e-5}`,
/// `{"kind": "adaptive", "gain": 0.5, "min_rad": 4.363e-5, "max_rad": 0.02}`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum StepRule {
    /// Always δθ = `step_rad` (Table 6.1: 0.0025° = 4.363e-5 rad).
    Fixed { step_rad: f64 },
    /// δθ = clamp(gain · f, min_rad, max_rad) with f the current fitness.
    Adaptive { gain: f64, min_rad: f64, max_rad: f64 },
}

impl StepRule {
    /// δθ at fitness f.
    pub fn step(&self, f: f64) -> f64 {
        match *self {
            StepRule::Fixed { step_rad } => step_rad,
            StepRule::Adaptive { gain, min_rad, max_rad } => (gain * f).clamp(min_rad, max_rad),
        }
    }
}

/// What an exploring action is. Serde: `{"kind": "uniform"}`,
/// `{"kind": "look-ahead", "uniform_fraction": 0.1}`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Exploration {
    /// A uniformly random action (the thesis, MATLAB's ε-greedy).
    Uniform,
    /// The best action by evaluating all 3ⁿ candidates with FK, except that with probability
    /// `uniform_fraction` a uniform draw is taken instead.
    LookAhead { uniform_fraction: f64 },
}

/// DQN-IK settings. `Default` is the practical setting, [`DqnIkOptions::faithful`] the thesis's.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DqnIkOptions {
    pub fitness: Fitness,
    /// f_g (Table 6.1: 0.005).
    pub goal_fitness: f64,
    /// m in Eq. 6.9 (Table 6.1: 10).
    pub magnification: f64,
    pub step: StepRule,
    pub exploration: Exploration,
    /// Append the body pose error log(T⁻¹T_d)/f_g to the network's state.
    pub observe_error: bool,
    /// Largest number of actions at one waypoint before planning fails there.
    pub max_steps_per_waypoint: usize,
    /// Centred moving-average window applied to the positions before differencing (1 = none).
    pub smooth_window: usize,
    /// The agent (layer sizes, learning rate, γ, threshold, minibatch, τ, replay, ε, train_every).
    pub dqn: DqnConfig,
    pub seed: u64,
}

impl Default for DqnIkOptions {
    fn default() -> Self {
        DqnIkOptions {
            fitness: Fitness::Log,
            goal_fitness: 0.005,
            magnification: 10.0,
            step: StepRule::Adaptive { gain: 0.5, min_rad: 0.0025f64.to_radians(), max_rad: 0.02 },
            exploration: Exploration::LookAhead { uniform_fraction: 0.1 },
            observe_error: true,
            max_steps_per_waypoint: 2000,
            smooth_window: 1,
            dqn: DqnConfig {
                learning_rate: 1e-3,
                train_every: 1,
                replay_capacity: 20_000,
                epsilon: Epsilon { start: 1.0, min: 0.05, decay: 0.02 },
                ..DqnConfig::default()
            },
            seed: 0,
        }
    }
}

impl DqnIkOptions {
    /// The thesis's setting (Table 6.1): δθ = 0.0025°, θ-only state, uniform ε-greedy exploration,
    /// learning rate 0.01, γ = 0.9, gradient threshold 1, minibatch 64, τ = 1e-3, a gradient step
    /// on every action.
    pub fn faithful() -> Self {
        DqnIkOptions {
            step: StepRule::Fixed { step_rad: 0.0025f64.to_radians() },
            exploration: Exploration::Uniform,
            observe_error: false,
            max_steps_per_waypoint: 100_000,
            dqn: DqnConfig { train_every: 1, ..DqnConfig::default() },
            ..DqnIkOptions::default()
        }
    }

    /// "faithful" or "default" when these are [`DqnIkOptions::faithful`] or
    /// [`DqnIkOptions::default`] (whatever the seed), else "custom".
    pub fn label(&self) -> &'static str {
        if *self == (DqnIkOptions { seed: self.seed, ..DqnIkOptions::faithful() }) {
            "faithful"
        } else if *self == (DqnIkOptions { seed: self.seed, ..DqnIkOptions::default() }) {
            "default"
        } else {
            "custom"
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self, model: &Model) -> Result<(), DqnIkError> {
        let bad = |m: String| Err(DqnIkError::Options(m));
        let n = model.dof();
        if n == 0 || n > MAX_DQN_DOF {
            return bad(format!("DQN-IK needs 1..={MAX_DQN_DOF} joints (3^n actions), the model has {n}"));
        }
        if !(self.goal_fitness.is_finite() && self.goal_fitness > 0.0) {
            return bad(format!("goal_fitness must be finite and > 0, got {}", self.goal_fitness));
        }
        if !(self.magnification.is_finite() && self.magnification > 0.0) {
            return bad(format!("magnification must be finite and > 0, got {}", self.magnification));
        }
        match self.step {
            StepRule::Fixed { step_rad } if !(step_rad.is_finite() && step_rad > 0.0) => {
                return bad(format!("step_rad must be finite and > 0, got {step_rad}"));
            }
            StepRule::Adaptive { gain, min_rad, max_rad }
                if !(gain.is_finite()
                    && gain > 0.0
                    && min_rad.is_finite()
                    && min_rad > 0.0
                    && max_rad.is_finite()
                    && max_rad >= min_rad) =>
            {
                return bad(format!(
                    "adaptive step needs finite gain > 0 and 0 < min_rad ≤ max_rad, got gain {gain}, min_rad {min_rad}, max_rad {max_rad}"
                ));
            }
            _ => {}
        }
        if let Exploration::LookAhead { uniform_fraction } = self.exploration
            && !(0.0..=1.0).contains(&uniform_fraction)
        {
            return bad(format!("uniform_fraction must be in [0, 1], got {uniform_fraction}"));
        }
        if self.max_steps_per_waypoint == 0 || self.max_steps_per_waypoint > 10_000_000 {
            return bad(format!("max_steps_per_waypoint must be in 1..=10^7, got {}", self.max_steps_per_waypoint));
        }
        if self.smooth_window == 0 {
            return bad("smooth_window must be ≥ 1 (1 = no smoothing)".into());
        }
        self.dqn.validate().map_err(DqnIkError::Learner)
    }
}

/// Largest chain DQN-IK accepts: 3⁹ = 19 683 actions.
pub const MAX_DQN_DOF: usize = 9;

/// Progress after each waypoint (for a progress bar).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Waypoint just solved (1-based among the solved ones; waypoint 0 is the start).
    pub waypoint: usize,
    pub waypoints: usize,
    /// Actions taken at this waypoint.
    pub steps: usize,
    pub fitness: f64,
    pub epsilon: f64,
}

/// What happened at one waypoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaypointReport {
    pub steps: usize,
    pub fitness: f64,
    /// ‖p − p_d‖ [m].
    pub position_error_m: f64,
}

/// Diagnostics of a DQN-IK run.
#[derive(Clone, Debug, PartialEq)]
pub struct DqnIkReport {
    pub waypoints: Vec<WaypointReport>,
    /// Actions taken in all (in the partial plan of a failed run, including those at the
    /// waypoint that failed, which `waypoints` does not list).
    pub steps: u64,
    /// Gradient steps of the network.
    pub train_steps: u64,
    /// Actions chosen by the network (greedy), the rest were exploration.
    pub greedy_steps: u64,
    /// Greedy actions that equalled the look-ahead's best (only counted with look-ahead).
    pub greedy_agreed: u64,
    /// Greedy actions that lowered the fitness.
    pub greedy_improved: u64,
    /// Uses of each of the 3ⁿ actions (digit j of the index in base 3: 0 = −δθ, 1 = hold, 2 = +δθ
    /// for joint j, joint 1 the least significant).
    pub action_counts: Vec<u64>,
    /// Per joint: how often it was decreased, held, increased (the bar chart of Fig. 6.4).
    pub joint_action_counts: Vec<[u64; 3]>,
    /// Largest fitness and tool position error over the waypoints.
    pub max_fitness: f64,
    pub max_position_error_m: f64,
    pub final_epsilon: f64,
    pub last_loss: Option<f64>,
    pub compute_time_s: f64,
    pub orientation_tracked: bool,
}

impl DqnIkReport {
    /// The `k` most used actions as (index, per-joint step signs −1/0/+1, count), most used first.
    pub fn top_actions(&self, k: usize) -> Vec<(usize, Vec<i8>, u64)> {
        let n = self.joint_action_counts.len();
        let mut idx: Vec<usize> = (0..self.action_counts.len()).filter(|&a| self.action_counts[a] > 0).collect();
        idx.sort_by(|&a, &b| self.action_counts[b].cmp(&self.action_counts[a]).then(a.cmp(&b)));
        idx.truncate(k);
        idx.into_iter().map(|a| (a, action_signs(a, n), self.action_counts[a])).collect()
    }
}

/// The reward of Eq. 6.9 for a fitness change f_prev → f: m · arctan((f_prev − f)(π/2)/f_g), in
/// (−mπ/2, mπ/2), positive when the fitness fell.
pub fn reward(f_prev: f64, f: f64, goal: f64, magnification: f64) -> f64 {
    magnification * ((f_prev - f) * std::f64::consts::FRAC_PI_2 / goal).atan()
}

/// The step signs of action `a` for `n` joints.
pub fn action_signs(a: usize, n: usize) -> Vec<i8> {
    let mut a = a;
    (0..n)
        .map(|_| {
            let d = (a % 3) as i8 - 1;
            a /= 3;
            d
        })
        .collect()
}

/// A DQN-IK plan.
#[derive(Clone, Debug, PartialEq)]
pub struct DqnIkPlan {
    pub trajectory: JointTrajectory,
    pub samples: Vec<TaskSample>,
    pub report: DqnIkReport,
}

impl DqnIkPlan {
    /// The plan as a [`crate::plan::Plan`] (method "dqn").
    pub fn evaluate(&self, model: &Model, env: &Environment) -> Result<crate::plan::Plan, poe_core::Error> {
        let names = model.joints().iter().map(|j| j.name.as_str().to_string()).collect();
        crate::plan::Plan::evaluate(
            model,
            crate::plan::Label { method: "dqn", joint_names: names, compute_time_s: self.report.compute_time_s },
            self.trajectory.clone(),
            &self.samples,
            env,
            self.report.orientation_tracked,
        )
    }
}

/// Why DQN-IK stopped.
#[derive(Clone, Debug, thiserror::Error)]
pub enum DqnIkError {
    #[error("invalid DQN-IK options: {0}")]
    Options(String),
    #[error(transparent)]
    Learner(LearnError),
    #[error("invalid DQN-IK input: {0}")]
    Input(String),
    /// The time budget ([`crate::budget`]) ran out.
    #[error(transparent)]
    TimedOut(#[from] crate::budget::TimedOut),
    /// The step budget ran out at a waypoint; `partial` holds the waypoints solved before it.
    #[error(
        "waypoint {waypoint} (t = {t:.3} s): DQN-IK did not reach the goal fitness {goal} in {steps} actions (best fitness {best:.5}, position error {position_error_m:.4} m)"
    )]
    NotConverged {
        waypoint: usize,
        t: f64,
        steps: usize,
        best: f64,
        goal: f64,
        position_error_m: f64,
        partial: Box<DqnIkPlan>,
    },
}

/// Plans joint positions for the desired tool states `samples` (waypoint 0 must be reached by
/// `start`: its fitness must already be within the goal) with DQN-IK. `progress` is called after
/// every waypoint.
pub fn plan(
    model: &Model,
    samples: &[TaskSample],
    start: &[f64],
    opts: &DqnIkOptions,
    mut progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<DqnIkPlan, DqnIkError> {
    let clock = Instant::now();
    opts.validate(model)?;
    let n = model.dof();
    if start.len() != n {
        return Err(DqnIkError::Input(format!("start has {} joints, the model {n}", start.len())));
    }
    if let Some(i) = poe_core::first_non_finite(start) {
        return Err(DqnIkError::Input(format!("start joint {} is not finite ({})", i + 1, start[i])));
    }
    if samples.is_empty() {
        return Err(DqnIkError::Input("the path has no waypoints".into()));
    }
    if let Some(k) = samples.iter().position(|s| !(s.t.is_finite() && s.pose.translation.iter().all(|x| x.is_finite())))
    {
        return Err(DqnIkError::Input(format!("waypoint {k} is not finite")));
    }
    let n_actions = 3usize.pow(n as u32);
    let state_dim = n + if opts.observe_error { 6 } else { 0 };
    let mut agent = DqnAgent::new(state_dim, n_actions, opts.dqn.clone(), opts.seed).map_err(DqnIkError::Learner)?;
    let mut data = Data::new(model);
    let limits: Vec<(f64, f64)> = model.joints().iter().map(|j| (j.limits.lower, j.limits.upper)).collect();
    let fk = |data: &mut Data, q: &[f64]| model.fk_space(data, q).expect("joint vector of the model's length");

    let mut q = start.to_vec();
    let mut q_try = vec![0.0; n];
    let mut s = vec![0.0; state_dim];
    let mut s2 = vec![0.0; state_dim];
    let mut report = DqnIkReport {
        waypoints: Vec::with_capacity(samples.len()),
        steps: 0,
        train_steps: 0,
        greedy_steps: 0,
        greedy_agreed: 0,
        greedy_improved: 0,
        action_counts: vec![0; n_actions],
        joint_action_counts: vec![[0; 3]; n],
        max_fitness: 0.0,
        max_position_error_m: 0.0,
        final_epsilon: agent.epsilon(),
        last_loss: None,
        compute_time_s: 0.0,
        orientation_tracked: opts.fitness.tracks_orientation(),
    };
    let mut q_all: Vec<f64> = Vec::with_capacity(samples.len() * n);

    // Waypoint 0: the start posture.
    let t0 = fk(&mut data, &q);
    let f0 = opts.fitness.eval(&t0, &samples[0].pose);
    if f0 > opts.goal_fitness {
        return Err(DqnIkError::Input(format!(
            "the start posture is not at the path's first waypoint: fitness {f0:.5} > goal {}",
            opts.goal_fitness
        )));
    }
    let pos_err = |t: &Pose, d: &Pose| (t.translation - d.translation).norm();
    let e0 = pos_err(&t0, &samples[0].pose);
    report.waypoints.push(WaypointReport { steps: 0, fitness: f0, position_error_m: e0 });
    report.max_fitness = f0;
    report.max_position_error_m = e0;
    q_all.extend_from_slice(&q);

    let observe = |q: &[f64], t: &Pose, desired: &Pose, out: &mut [f64]| {
        for i in 0..n {
            out[i] = q[i] / std::f64::consts::PI;
        }
        if opts.observe_error {
            let e = log6(&t.inv_mul(desired));
            for i in 0..6 {
                out[n + i] = (e[i] / opts.goal_fitness).clamp(-50.0, 50.0);
            }
        }
    };
    // Applies action `a` with step `delta` to `q` into `out` (joints held at their limits).
    let apply = |q: &[f64], a: usize, delta: f64, out: &mut [f64]| {
        let mut code = a;
        for i in 0..n {
            let d = (code % 3) as f64 - 1.0;
            code /= 3;
            out[i] = (q[i] + d * delta).clamp(limits[i].0, limits[i].1);
        }
    };

    for (k, sample) in samples.iter().enumerate().skip(1) {
        let desired = &sample.pose;
        let mut t = fk(&mut data, &q);
        let mut f = opts.fitness.eval(&t, desired);
        let mut best = (f, q.clone());
        let mut steps = 0usize;
        while f > opts.goal_fitness {
            crate::budget::check()?;
            if steps == opts.max_steps_per_waypoint {
                let (bf, bq) = best;
                let tb = fk(&mut data, &bq);
                let mut rep = report.clone();
                rep.train_steps = agent.train_steps();
                rep.final_epsilon = agent.epsilon();
                rep.last_loss = agent.last_loss();
                let partial = finish(model, samples, &q_all, k, rep, opts, clock);
                return Err(DqnIkError::NotConverged {
                    waypoint: k,
                    t: sample.t,
                    steps,
                    best: bf,
                    goal: opts.goal_fitness,
                    position_error_m: pos_err(&tb, desired),
                    partial: Box::new(partial),
                });
            }
            let delta = opts.step.step(f);
            observe(&q, &t, desired, &mut s);
            // The look-ahead's best action (computed only when it can be used).
            let mut look = None;
            let lookahead = |data: &mut Data, q_try: &mut [f64]| {
                let mut best_a = 0;
                let mut best_f = f64::INFINITY;
                for a in 0..n_actions {
                    apply(&q, a, delta, q_try);
                    let fa = opts.fitness.eval(&fk(data, q_try), desired);
                    if fa < best_f {
                        best_f = fa;
                        best_a = a;
                    }
                }
                best_a
            };
            let mut explored = false;
            let a = match opts.exploration {
                Exploration::Uniform => agent.act_guided(&s, |rng| {
                    explored = true;
                    rng.below(n_actions)
                }),
                Exploration::LookAhead { uniform_fraction } => {
                    let mut chosen_look = None;
                    let a = agent.act_guided(&s, |rng| {
                        explored = true;
                        if rng.unit() < uniform_fraction {
                            rng.below(n_actions)
                        } else {
                            let b = lookahead(&mut data, &mut q_try);
                            chosen_look = Some(b);
                            b
                        }
                    });
                    look = chosen_look;
                    a
                }
            };
            if !explored {
                report.greedy_steps += 1;
                if matches!(opts.exploration, Exploration::LookAhead { .. }) {
                    let b = look.unwrap_or_else(|| lookahead(&mut data, &mut q_try));
                    if b == a {
                        report.greedy_agreed += 1;
                    }
                }
            }
            apply(&q, a, delta, &mut q_try);
            let t_new = fk(&mut data, &q_try);
            let f_new = opts.fitness.eval(&t_new, desired);
            let reward = reward(f, f_new, opts.goal_fitness, opts.magnification);
            let done = f_new <= opts.goal_fitness;
            if !explored && f_new < f {
                report.greedy_improved += 1;
            }
            observe(&q_try, &t_new, desired, &mut s2);
            agent.observe(&s, a, reward, &s2, done);
            q.copy_from_slice(&q_try);
            t = t_new;
            f = f_new;
            if f < best.0 {
                best = (f, q.clone());
            }
            steps += 1;
            report.steps += 1;
            report.action_counts[a] += 1;
            let mut code = a;
            for j in 0..n {
                report.joint_action_counts[j][code % 3] += 1;
                code /= 3;
            }
        }
        let pe = pos_err(&t, desired);
        report.max_fitness = report.max_fitness.max(f);
        report.max_position_error_m = report.max_position_error_m.max(pe);
        report.waypoints.push(WaypointReport { steps, fitness: f, position_error_m: pe });
        q_all.extend_from_slice(&q);
        if let Some(p) = progress.as_mut() {
            p(Progress { waypoint: k, waypoints: samples.len() - 1, steps, fitness: f, epsilon: agent.epsilon() });
        }
    }
    report.train_steps = agent.train_steps();
    report.final_epsilon = agent.epsilon();
    report.last_loss = agent.last_loss();
    Ok(finish(model, samples, &q_all, samples.len(), report, opts, clock))
}

/// The plan of the first `count` waypoints from their positions.
fn finish(
    model: &Model,
    samples: &[TaskSample],
    q_all: &[f64],
    count: usize,
    mut report: DqnIkReport,
    opts: &DqnIkOptions,
    clock: Instant,
) -> DqnIkPlan {
    let n = model.dof();
    let t: Vec<f64> = samples[..count].iter().map(|s| s.t).collect();
    let q = moving_average(&q_all[..count * n], n, opts.smooth_window);
    let (qd, qdd) = finite_difference_rates(&t, &q, n);
    report.compute_time_s = clock.elapsed().as_secs_f64();
    DqnIkPlan { trajectory: JointTrajectory { dof: n, t, q, qd, qdd }, samples: samples[..count].to_vec(), report }
}
