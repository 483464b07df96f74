//! The learning environment the Q-learning and DQN fits share (§4.2): 27 actions of ±δ per angle,
//! the reward from the fitness change, the episode bookkeeping.

use super::CsaError;
use super::problem::{CsaFit, CsaMethod, CsaProblem, canonical_angles, variance};
use super::problem::{check_finite, check_option, wrap_angle};
use crate::learn::{DiscreteState, RlEnvironment, Step};
use crate::rng::SplitMix64;
use std::f64::consts::PI;
use std::time::Instant;

/// Where an agent's θ starts. Serde: `{"kind": "random", "half_range_rad": 3.14}`,
/// `{"kind": "direction-guess"}`, `{"kind": "given", "angles_rad": [0.1, 0.2, 0.3]}`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(from = "CsaStartSpec", into = "CsaStartSpec")]
pub enum CsaStart {
    /// Uniform in ±`half_range_rad` per angle, drawn from the solver's seed (§4.2: ±180°).
    Random { half_range_rad: f64 },
    /// The Eq. 4.11 guess ([`CsaProblem::direction_guess`]).
    DirectionGuess,
    /// Given angles [rad].
    Given([f64; 3]),
}

/// [`CsaStart`] as written: internally tagged, which a tuple variant cannot be.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
enum CsaStartSpec {
    Random { half_range_rad: f64 },
    DirectionGuess,
    Given { angles_rad: [f64; 3] },
}

impl From<CsaStartSpec> for CsaStart {
    fn from(s: CsaStartSpec) -> Self {
        match s {
            CsaStartSpec::Random { half_range_rad } => CsaStart::Random { half_range_rad },
            CsaStartSpec::DirectionGuess => CsaStart::DirectionGuess,
            CsaStartSpec::Given { angles_rad } => CsaStart::Given(angles_rad),
        }
    }
}

impl From<CsaStart> for CsaStartSpec {
    fn from(s: CsaStart) -> Self {
        match s {
            CsaStart::Random { half_range_rad } => CsaStartSpec::Random { half_range_rad },
            CsaStart::DirectionGuess => CsaStartSpec::DirectionGuess,
            CsaStart::Given(angles_rad) => CsaStartSpec::Given { angles_rad },
        }
    }
}

/// The run shared by the Q-learning and DQN solvers; `Default` is §4.2.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentRun {
    /// δθ per action and angle [rad] (0.1°).
    pub step_rad: f64,
    /// Reward when E decreased (+1).
    pub reward_improve: f64,
    /// Reward when E rose or stayed (−1).
    pub reward_worse: f64,
    /// Initial θ (random in ±180°).
    pub start: CsaStart,
    /// Most agent steps (6000).
    pub max_iterations: usize,
    /// Steps over which the variance of E is taken (500).
    pub window: usize,
    /// Stop when var(E) over the last `window` steps < this (1e-8) [m²].
    #[serde(with = "poe_core::serde_f64")]
    pub variance_tol: f64,
}

impl Default for AgentRun {
    fn default() -> Self {
        AgentRun {
            step_rad: 0.1f64.to_radians(),
            reward_improve: 1.0,
            reward_worse: -1.0,
            start: CsaStart::Random { half_range_rad: PI },
            max_iterations: 6000,
            window: 500,
            variance_tol: 1e-8,
        }
    }
}

impl AgentRun {
    pub(super) fn validate(&self) -> Result<(), CsaError> {
        check_option("step_rad", self.step_rad, self.step_rad > 0.0 && self.step_rad.is_finite(), "positive")?;
        for (what, v) in [("reward_improve", self.reward_improve), ("reward_worse", self.reward_worse)] {
            check_option(what, v, v.is_finite(), "finite")?;
        }
        check_option("window", self.window as f64, self.window >= 2, "at least 2")?;
        check_option("variance_tol", self.variance_tol, self.variance_tol >= 0.0, "non-negative")?;
        match self.start {
            CsaStart::Random { half_range_rad: h } => {
                check_option("start half range", h, h >= 0.0 && h.is_finite(), "non-negative and finite")
            }
            CsaStart::Given(a) => check_finite("the start angles", &a),
            CsaStart::DirectionGuess => Ok(()),
        }
    }

    pub(super) fn initial(&self, problem: &CsaProblem, rng: &mut SplitMix64) -> [f64; 3] {
        match self.start {
            CsaStart::Random { half_range_rad: h } => [rng.sym(h), rng.sym(h), rng.sym(h)],
            CsaStart::DirectionGuess => problem.direction_guess().angles_rad,
            CsaStart::Given(a) => a,
        }
    }
}

/// Number of actions: {−δθ, 0, +δθ}³.
pub const CSA_ACTIONS: usize = 27;

/// The change of θ for action `a` ∈ 0 … 26 in units of δθ: a = 9(d₁ + 1) + 3(d₂ + 1) + (d₃ + 1),
/// d_i ∈ {−1, 0, 1} (action 13 keeps θ).
pub fn action_delta(a: usize) -> [f64; 3] {
    debug_assert!(a < CSA_ACTIONS);
    [(a / 9) as f64 - 1.0, ((a / 3) % 3) as f64 - 1.0, (a % 3) as f64 - 1.0]
}

/// The three states of §4.2.
pub(super) const INITIAL: usize = 0;
pub(super) const TRANSITION: usize = 1;
pub(super) const FINAL: usize = 2;

/// The §4.2 environment: θ moves by an action's ±δθ, and the reward says whether E fell.
/// Observation: θ in degrees (or θ/π); states initial → transition → final.
pub(super) struct CsaEnv<'a> {
    pub(super) problem: &'a CsaProblem,
    pub(super) run: &'a AgentRun,
    pub(super) theta: [f64; 3],
    pub(super) e: f64,
    pub(super) state: usize,
    pub(super) normalize: bool,
}

impl CsaEnv<'_> {
    pub(super) fn set(&mut self, theta: [f64; 3]) {
        self.theta = theta;
        self.e = self.problem.fitness(&theta);
        self.state = INITIAL;
    }
}

impl RlEnvironment for CsaEnv<'_> {
    fn state_dim(&self) -> usize {
        3
    }
    fn n_actions(&self) -> usize {
        CSA_ACTIONS
    }
    fn observe(&self, out: &mut [f64]) {
        // Wrapped, so the network sees the [−180°, 180°] range of §4.2.
        for (o, &t) in out.iter_mut().zip(&self.theta) {
            let w = wrap_angle(t);
            *o = if self.normalize { w / PI } else { w.to_degrees() };
        }
    }
    fn step(&mut self, action: usize) -> Step {
        let d = action_delta(action);
        for i in 0..3 {
            self.theta[i] += d[i] * self.run.step_rad;
        }
        let e = self.problem.fitness(&self.theta);
        let reward = if e < self.e { self.run.reward_improve } else { self.run.reward_worse };
        self.e = e;
        self.state = TRANSITION;
        Step { reward, done: false }
    }
    fn reset(&mut self, rng: &mut SplitMix64) {
        let theta = self.run.initial(self.problem, rng);
        self.set(theta);
    }
}

impl DiscreteState for CsaEnv<'_> {
    fn n_states(&self) -> usize {
        3
    }
    fn state_index(&self) -> usize {
        self.state
    }
}

/// Best-so-far bookkeeping and the var(E) stopping rule over a sliding window.
pub(super) struct Tracker {
    pub(super) best: ([f64; 3], f64),
    pub(super) start_fitness: f64,
    pub(super) history: Vec<f64>,
    pub(super) window: Vec<f64>,
    pub(super) filled: usize,
    pub(super) tol: f64,
}

impl Tracker {
    pub(super) fn new(theta: [f64; 3], e: f64, run: &AgentRun) -> Tracker {
        let mut history = Vec::with_capacity(run.max_iterations + 1);
        history.push(e);
        Tracker {
            best: (theta, e),
            start_fitness: e,
            history,
            window: vec![0.0; run.window],
            filled: 0,
            tol: run.variance_tol,
        }
    }

    /// Records E after a step; true when the last `window` values vary by less than the tolerance.
    pub(super) fn record(&mut self, theta: [f64; 3], e: f64) -> bool {
        if e < self.best.1 {
            self.best = (theta, e);
        }
        self.history.push(self.best.1);
        let w = self.window.len();
        self.window[self.filled % w] = e;
        self.filled += 1;
        self.filled >= w && variance(self.window.iter().copied()) < self.tol
    }

    pub(super) fn finish(
        self,
        problem: &CsaProblem,
        iterations: usize,
        converged: bool,
        start: Instant,
        solver: CsaMethod,
    ) -> CsaFit {
        let angles_rad = canonical_angles(&self.best.0);
        CsaFit {
            fitness: problem.fitness(&angles_rad),
            angles_rad,
            start_fitness: self.start_fitness,
            iterations,
            evaluations: iterations + 1,
            history: self.history,
            converged,
            compute_time_s: start.elapsed().as_secs_f64(),
            solver,
        }
    }
}
