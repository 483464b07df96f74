//! The simulation façade: [`simulate`]`(&Robot, &SimRequest)` runs the plant (forward dynamics,
//! RK4, §3.1) under computed-torque control of a task's NR plan (Eq. 3.22–3.23, §3.2.5) or with
//! zero torque (§3.1.2), and measures it against the reference. Both faces call it.

use super::request::{Rates, RequestError, SCHEMA_VERSION};
use super::strict::{LimitViolation, first_violation};
use crate::path::cartesian::{CartesianTrajectory, TaskSample};
use crate::path::joint::JointTrajectory;
use crate::path::task::Task;
use crate::path::time_scaling::TimeScaling;
use crate::plan::{FinishError, Finished, Label, NrOptions, Plan, PlanMetrics, first_non_finite, track_task};
use crate::robot::Robot;
use crate::sim::{
    CtcOptions, Gains, IntegralStart, Simulation, UncertaintyModel, perturbed_model, simulate_computed_torque,
    simulate_open_loop,
};
use poe_core::{Data, Environment};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Viscous friction of the open-loop experiment (§3.1.2) [N·m·s/rad].
pub const OPEN_LOOP_FRICTION: f64 = 0.05;

/// What drives the joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Controller {
    /// Computed torque (Eq. 3.22–3.23) tracking the NR plan of the task.
    Ctc,
    /// Zero torque: the arm moves under gravity and friction (§3.1.2).
    None,
}

impl Controller {
    /// "ctc" or "none".
    pub fn as_str(self) -> &'static str {
        match self {
            Controller::Ctc => "ctc",
            Controller::None => "none",
        }
    }
}

/// What the simulation is measured against.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
// One per simulation: boxing the task would only make it awkward to build and match.
#[allow(clippy::large_enum_variant)]
pub enum SimReference {
    /// A task, planned by NR: the controller tracks that plan (ctc), or the zero-torque motion
    /// from its start is compared with it (none).
    Task { task: Task },
    /// Zero torque from `start_joints` at rest over `times`, compared with that posture (the
    /// drift). Controller none only.
    Hold { start_joints: Vec<f64>, times: Vec<f64> },
}

/// Everything a simulation depends on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimRequest {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    pub controller: Controller,
    pub reference: SimReference,
    /// Rates of the reference plan (ctc only).
    pub rates: Rates,
    /// Controller model uncertainty: every component of the relative link frame positions and of
    /// gravity scaled by 1 + u, u uniform in [−uncertainty, uncertainty] (ctc only; 0 exact).
    pub uncertainty: f64,
    /// Seed of that perturbation.
    pub seed: u64,
    /// How the perturbed relative frames are composed ([`UncertaintyModel`]; per link when absent).
    #[serde(default)]
    pub uncertainty_model: UncertaintyModel,
    /// Where the PID's integral term starts ([`IntegralStart`]; settled when absent). ctc only.
    #[serde(default)]
    pub integral_start: IntegralStart,
    /// Viscous friction η of the plant [N·m·s/rad]; `None`: 0 for ctc, 0.05 for none.
    pub friction: Option<f64>,
    /// RK4 steps per control period (1..=1000).
    pub substeps: usize,
    /// The computed-torque controller's period [s] (ctc only): it runs ⌈dt / control_period⌉
    /// times per sample period dt of the reference, following the quintic Hermite curve through
    /// the samples between them ([`crate::sim::reference_at`]); 0: once per sample, the torque
    /// held over the whole sample (the thesis's and Modern Robotics' `SimulateControl`).
    /// [`DEFAULT_CONTROL_PERIOD`] (1 kHz, the Sawyer's joint control rate) when absent.
    #[serde(default = "default_control_period")]
    pub control_period: f64,
    /// PID gains of the computed-torque law.
    pub gains: Gains,
    /// Size limits (samples, control points of the task); defaults when absent.
    #[serde(default)]
    pub limits: super::Limits,
    /// Saturated actuators (ctc only): the commanded torque is clipped per joint to ± the plant's
    /// effort limit at every sample ([`crate::sim::CtcOptions::saturate`]; joints
    /// without an effort limit are not clipped). `false` (also when absent): any torque is applied.
    #[serde(default)]
    pub saturate: bool,
    /// Refuse a reference plan that leaves the joint limits ([`SimError::LimitsExceeded`], as
    /// [`super::PlanRequest::strict_limits`]); nothing is simulated. `false` when absent.
    #[serde(default)]
    pub strict_limits: bool,
}

/// The controller period when none is given [s]: 1 ms, the Sawyer's 1 kHz joint control rate.
pub const DEFAULT_CONTROL_PERIOD: f64 = 0.001;
/// Most control updates per sample period.
pub const MAX_CONTROL_STEPS: usize = 1000;

fn default_control_period() -> f64 {
    DEFAULT_CONTROL_PERIOD
}

/// The controller period a face gives (`None`: [`DEFAULT_CONTROL_PERIOD`]); with controller
/// "none", which has no controller, a given period is an error.
///
/// # Errors
/// `control_period` given with controller none.
pub fn control_period_choice(controller: Controller, given: Option<f64>) -> Result<f64, RequestError> {
    match (controller, given) {
        (Controller::None, Some(_)) => {
            Err(RequestError::new("control_period", "applies to controller ctc only (none applies no torque)"))
        }
        (_, period) => Ok(period.unwrap_or(DEFAULT_CONTROL_PERIOD)),
    }
}

/// Control updates per sample period `dt` for a controller period `period` (0: one).
pub fn control_steps(dt: f64, period: f64) -> usize {
    if period > 0.0 && dt > period { ((dt / period) * (1.0 - 1e-12)).ceil() as usize } else { 1 }
}

impl SimRequest {
    /// A request with the CLI's defaults: exact rates, no uncertainty (seed 1, per-link when
    /// set), a settled integral, friction by controller, 2 substeps, the thesis's gains.
    pub fn new(controller: Controller, reference: SimReference) -> SimRequest {
        SimRequest {
            schema_version: SCHEMA_VERSION,
            controller,
            reference,
            rates: Rates::Exact,
            uncertainty: 0.0,
            seed: 1,
            uncertainty_model: UncertaintyModel::PerLink,
            integral_start: IntegralStart::Settled,
            friction: None,
            substeps: 2,
            control_period: DEFAULT_CONTROL_PERIOD,
            gains: Gains::default(),
            limits: super::Limits::default(),
            saturate: false,
            strict_limits: false,
        }
    }

    /// The plant's friction in force.
    pub fn friction(&self) -> f64 {
        self.friction.unwrap_or(match self.controller {
            Controller::Ctc => 0.0,
            Controller::None => OPEN_LOOP_FRICTION,
        })
    }
}

/// Where an error maximum was found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorAt {
    pub sample: usize,
    pub t: f64,
    /// 1-based joint (for joint errors).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint: Option<usize>,
}

/// What `poe simulate --json` and `poe_py.simulate(...).metrics` show.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimMetrics {
    pub schema_version: u32,
    /// "ctc" or "none".
    pub controller: &'static str,
    pub robot: String,
    /// "nr plan" or "start posture".
    pub reference: &'static str,
    /// Rates of the reference plan (ctc), else `null`.
    pub derivatives: Option<&'static str>,
    pub uncertainty: f64,
    /// The perturbation seed (ctc), else `null`.
    pub seed: Option<u64>,
    /// "per-link" or "chained" ([`UncertaintyModel`]) when the model is perturbed, else `null`.
    pub uncertainty_model: Option<&'static str>,
    /// "settled" or "zero" ([`IntegralStart`]) for ctc, else `null`.
    pub integral_start: Option<&'static str>,
    pub friction: f64,
    pub substeps: usize,
    /// The controller's period as run, dt / control_steps [s] (ctc), else `null`.
    pub control_period_s: Option<f64>,
    /// Control updates per sample period (ctc; 1: the torque held over each sample), else `null`.
    pub control_steps: Option<usize>,
    /// The PID gains (ctc), else `null`.
    pub gains: Option<Gains>,
    pub samples: usize,
    pub duration_s: f64,
    /// max over samples and joints of |θ_sim − θ_ref| [deg].
    pub max_joint_error_deg: f64,
    pub max_joint_error_at: ErrorAt,
    /// max over samples of ‖p(θ_sim) − p_d‖ [m].
    pub max_position_error_m: f64,
    pub max_position_error_at: ErrorAt,
    /// Per joint max |τ| applied [N·m]: with `saturate`, the clipped torque the plant received.
    pub max_torque: Vec<f64>,
    /// max over joints of that / the effort limit.
    pub max_torque_ratio: f64,
    /// Whether the actuators saturate at the effort limits (the request's `saturate`).
    pub saturate: bool,
    /// Per joint max |τ| the controller commanded, before any clipping [N·m] (= `max_torque`
    /// without `saturate`).
    pub max_commanded_torque: Vec<f64>,
    /// Samples at which at least one joint's torque was clipped (0 without `saturate`).
    pub saturated_samples: usize,
    /// The joints (1-based) whose torque was clipped at some sample, in chain order.
    pub saturated_joints: Vec<usize>,
    /// The reference plan's first violation of the joint limits ([`super::first_violation`]), or
    /// `null` (within the limits, or no reference plan).
    pub reference_first_limit_violation: Option<LimitViolation>,
    pub final_joints: Vec<f64>,
    /// The reference plan's metrics (as `poe plan --json`), or `null`.
    pub plan: Option<PlanMetrics>,
    /// MAAPE of the reference's Bézier rates, or `null`.
    pub bezier_maape: Option<Vec<f64>>,
    /// Wall-clock time of the simulation [s].
    pub simulation_time_s: f64,
}

/// A finished simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulated {
    /// The plant's motion as a plan (method "simulate-ctc" / "simulate-none"): its θ, θ̇, θ̈ and
    /// the applied torque against the reference tool path, for CSV, MCAP and the report figure.
    pub plan: Plan,
    /// The NR plan of the task, if there was one.
    pub reference: Option<Finished>,
    /// The states and applied torques.
    pub simulation: Simulation,
    pub metrics: SimMetrics,
}

/// Why [`simulate`] stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// An inconsistent request (bad input).
    #[error(transparent)]
    Request(#[from] RequestError),
    /// The reference could not be planned.
    #[error("planning the reference failed: {0}")]
    Reference(#[from] FinishError),
    /// The state became NaN or infinite: where, and the errors up to then (faces add a hint
    /// about the sample period and substeps).
    #[error("simulation diverged: {0}")]
    Diverged(String),
    /// The simulated motion could not be measured against its reference (a bug if it happens).
    #[error("cannot measure the simulation: {0}")]
    Measure(String),
    /// `strict_limits` and the reference plan leaves the joint limits: its first violation and the
    /// refused plan; nothing was simulated.
    #[error("the reference plan is not executable as is: {violation} (strict limits)")]
    LimitsExceeded { violation: LimitViolation, plan: Box<Plan> },
}

impl SimError {
    /// Whether the input was wrong rather than the simulation infeasible.
    pub fn is_input(&self) -> bool {
        match self {
            SimError::Request(_) => true,
            SimError::Reference(e) => e.is_input(),
            SimError::Diverged(_) | SimError::Measure(_) | SimError::LimitsExceeded { .. } => false,
        }
    }
}

/// Simulates `request` on `robot`.
///
/// # Errors
/// [`SimError::Request`] for an inconsistent request (uncertainty, Bézier rates, saturate or a
/// zero integral start with controller none, a chained uncertainty model without uncertainty, a
/// hold reference with ctc, substeps out of 1..=1000, bad friction or uncertainty); [`SimError::Reference`] when the task's NR plan
/// fails; [`SimError::LimitsExceeded`] with `strict_limits` when that plan leaves the joint
/// limits; [`SimError::Diverged`] when the state stops being finite.
pub fn simulate(robot: &Robot, request: &SimRequest) -> Result<Simulated, SimError> {
    check(request)?;
    let model = &robot.model;
    let env = Environment { friction: request.friction(), ..Environment::default() };
    let n = robot.dof();
    let reference = match &request.reference {
        SimReference::Task { task } => {
            let planned = plan_reference(robot, task, request.rates)?;
            if let (true, Some(violation)) = (request.strict_limits, first_violation(model, &planned.plan)) {
                return Err(SimError::LimitsExceeded { violation, plan: Box::new(planned.plan) });
            }
            Some((task, planned))
        }
        SimReference::Hold { start_joints, .. } if start_joints.len() != n => {
            return Err(
                RequestError::new("start_joints", format!("expected {n} values, got {}", start_joints.len())).into()
            );
        }
        SimReference::Hold { start_joints, .. } => {
            super::check_start_joints(model, start_joints)?;
            None
        }
    };
    let started = Instant::now();
    let sim = match (request.controller, &reference) {
        (Controller::Ctc, Some((_, planned))) => {
            let (ctrl_model, ctrl_gravity) = if request.uncertainty > 0.0 {
                perturbed_model(model, &env.gravity, request.uncertainty, request.seed, request.uncertainty_model)
                    .map_err(|e| RequestError::new("uncertainty", format!("cannot perturb the model: {e}")))?
            } else {
                (model.clone(), env.gravity)
            };
            let reference = &planned.plan.trajectory;
            let options = CtcOptions {
                gains: request.gains,
                substeps: request.substeps,
                control_steps: control_steps(sample_period(reference), request.control_period),
                saturate: request.saturate,
                integral_start: request.integral_start,
            };
            simulate_computed_torque(model, &env, &ctrl_model, &ctrl_gravity, reference, &options)
        }
        (Controller::Ctc, None) => return Err(RequestError::new("reference", "controller ctc tracks a task").into()),
        (Controller::None, _) => {
            let (q0, times) = match &request.reference {
                SimReference::Task { task } => (task.start_joints.clone(), task.times.clone()),
                SimReference::Hold { start_joints, times } => (start_joints.clone(), times.clone()),
            };
            let zeros = vec![0.0; n];
            simulate_open_loop(model, &env, &q0, &zeros, &zeros, &times, request.substeps)
        }
    }
    .map_err(|e| SimError::Diverged(e.to_string()))?;
    let time_s = started.elapsed().as_secs_f64();
    let reference = reference.map(|(_, p)| p);
    let (desired, tracked) = desired_path(robot, request, reference.as_ref(), &sim)?;
    let errors = measure(robot, reference.as_ref(), &desired, &sim)?;
    let plan = simulated_plan(robot, request, &env, &sim, &desired, tracked, &errors.max_torque, time_s)?;
    let metrics = sim_metrics(robot, request, &env, &sim, reference.as_ref(), errors, time_s);
    Ok(Simulated { plan, reference, simulation: sim, metrics })
}

/// The sample period of a reference (its first; poe's tasks are uniform), 0 for fewer than two
/// samples.
fn sample_period(reference: &JointTrajectory) -> f64 {
    if reference.len() < 2 { 0.0 } else { reference.t[1] - reference.t[0] }
}

fn check(r: &SimRequest) -> Result<(), RequestError> {
    if r.schema_version != SCHEMA_VERSION {
        return Err(RequestError::new("schema_version", format!("{} is not supported", r.schema_version)));
    }
    r.limits.check()?;
    match &r.reference {
        SimReference::Task { task } => r.limits.check_task(task)?,
        SimReference::Hold { times, .. } => r.limits.check_samples(times.len())?,
    }
    if !(1..=1000).contains(&r.substeps) {
        return Err(RequestError::new("substeps", format!("must be in 1..=1000, got {}", r.substeps)));
    }
    let cp = r.control_period;
    if !(cp >= 0.0 && cp.is_finite()) {
        return Err(RequestError::new("control_period", format!("must be 0 or a positive period in s, got {cp}")));
    }
    if let SimReference::Task { task } = &r.reference {
        let dt = if task.times.len() < 2 { 0.0 } else { task.times[1] - task.times[0] };
        if control_steps(dt, cp) > MAX_CONTROL_STEPS {
            return Err(RequestError::new(
                "control_period",
                format!("{cp} s gives more than {MAX_CONTROL_STEPS} control updates per sample period of {dt} s"),
            ));
        }
    }
    if !(r.uncertainty >= 0.0 && r.uncertainty < 1.0) {
        return Err(RequestError::new("uncertainty", format!("must be in [0, 1), got {}", r.uncertainty)));
    }
    if r.friction.is_some_and(|f| !(f >= 0.0 && f.is_finite())) {
        return Err(RequestError::new("friction", "must be non-negative and finite"));
    }
    if r.uncertainty_model != UncertaintyModel::PerLink && r.uncertainty == 0.0 {
        return Err(RequestError::new(
            "uncertainty_model",
            format!(
                "{} composes a perturbed model; without uncertainty > 0 there is none",
                r.uncertainty_model.as_str()
            ),
        ));
    }
    if r.controller == Controller::None {
        if r.integral_start != IntegralStart::Settled {
            return Err(RequestError::new(
                "integral_start",
                "applies to controller ctc only: controller none has no integral term",
            ));
        }
        if r.uncertainty > 0.0 {
            return Err(RequestError::new(
                "uncertainty",
                "perturbs the controller's model; controller none has no controller",
            ));
        }
        if r.rates != Rates::Exact {
            return Err(RequestError::new(
                "derivatives",
                "set the reference rates of controller ctc; none uses no rates",
            ));
        }
        if r.saturate {
            return Err(RequestError::new(
                "saturate",
                "applies to controller ctc only: it clips the controller's torque, and controller none applies none",
            ));
        }
    }
    Ok(())
}

/// The NR plan of the task (default environment: the reference is the ideal motion).
fn plan_reference(robot: &Robot, task: &Task, rates: Rates) -> Result<Finished, FinishError> {
    let nr = NrOptions { bezier_order: rates.bezier_order(), ..NrOptions::default() };
    track_task(&robot.model, "nr", robot.joint_names.clone(), task, &Environment::default(), &nr)
}

/// The reference tool path at the sample times: the task's, or the start pose held still.
fn desired_path(
    robot: &Robot,
    request: &SimRequest,
    reference: Option<&Finished>,
    sim: &Simulation,
) -> Result<(Vec<TaskSample>, bool), SimError> {
    if let (Some(p), SimReference::Task { task }) = (reference, &request.reference) {
        return Ok((p.samples.clone(), task.trajectory.orientation.tracks_orientation()));
    }
    let model = &robot.model;
    let states = &sim.states;
    let q0 = if states.is_empty() { vec![0.0; robot.dof()] } else { states.q(0).to_vec() };
    let start =
        model.fk_space(&mut Data::new(model), &q0).map_err(|e| RequestError::new("start_joints", e.to_string()))?;
    let duration = states.t.last().copied().unwrap_or(0.0).max(f64::MIN_POSITIVE);
    let hold = CartesianTrajectory::line(&start, &start, duration, TimeScaling::Quintic);
    Ok((hold.sample_times(&states.t), true))
}

/// The errors of a simulation against its reference.
struct Errors {
    /// max |θ_sim − θ_ref| [rad], at (sample, joint).
    joint: (f64, usize, usize),
    /// max ‖p(θ_sim) − p_d‖ [m], at sample.
    position: (f64, usize),
    max_torque: Vec<f64>,
}

fn measure(
    robot: &Robot,
    reference: Option<&Finished>,
    desired: &[TaskSample],
    sim: &Simulation,
) -> Result<Errors, SimError> {
    let model = &robot.model;
    let n = robot.dof();
    let states = &sim.states;
    let len = states.len();
    let mut data = Data::new(model);
    let ref_q = match reference {
        Some(p) => p.plan.trajectory.q.clone(),
        None => (if len > 0 { states.q(0).to_vec() } else { vec![0.0; n] }).repeat(len),
    };
    if desired.len() != len || ref_q.len() != len * n {
        return Err(SimError::Measure(format!("{len} simulated samples against {} reference samples", desired.len())));
    }
    let mut e = Errors { joint: (0.0, 0, 0), position: (0.0, 0), max_torque: vec![0.0; n] };
    let bad = first_non_finite(states, Some(&sim.tau));
    for k in 0..bad.map_or(len, |(k, _)| k) {
        for i in 0..n {
            let d = (states.q(k)[i] - ref_q[k * n + i]).abs();
            if d > e.joint.0 {
                e.joint = (d, k, i);
            }
            e.max_torque[i] = e.max_torque[i].max(sim.tau[k * n + i].abs());
        }
        let p = model.fk_space(&mut data, states.q(k)).map_err(|err| SimError::Diverged(err.to_string()))?;
        let d = (p.translation - desired[k].pose.translation).norm();
        if d > e.position.0 {
            e.position = (d, k);
        }
    }
    if let Some((k, what)) = bad {
        return Err(SimError::Diverged(format!(
            "at sample {k} (t = {:.3} s): {what} is not finite; up to then the max joint error was {:.4}° and \
             the max position error {:.4} mm",
            states.t[k],
            e.joint.0.to_degrees(),
            e.position.0 * 1e3
        )));
    }
    Ok(e)
}

fn torque_ratio(robot: &Robot, max_torque: &[f64]) -> f64 {
    max_torque.iter().zip(robot.model.joints()).map(|(t, j)| t / j.limits.effort).fold(0.0, f64::max)
}

/// The simulated motion as a plan: [`Plan::evaluate`]'s metrics with the applied torque.
#[allow(clippy::too_many_arguments)] // private: the pieces of one simulation, named at the one call
fn simulated_plan(
    robot: &Robot,
    request: &SimRequest,
    env: &Environment,
    sim: &Simulation,
    desired: &[TaskSample],
    tracked: bool,
    max_torque: &[f64],
    time_s: f64,
) -> Result<Plan, SimError> {
    let method = format!("simulate-{}", request.controller.as_str());
    let label = Label { method: &method, joint_names: robot.joint_names.clone(), compute_time_s: time_s };
    let mut plan = Plan::evaluate(&robot.model, label, sim.states.clone(), desired, env, tracked)
        .map_err(|e| SimError::Measure(format!("cannot evaluate the simulated motion: {e}")))?;
    // The effort is the torque the plant was driven with, not inverse dynamics of its motion.
    plan.tau.clone_from(&sim.tau);
    let m = &mut plan.metrics;
    m.peak_torque = max_torque.to_vec();
    m.peak_torque_ratio = torque_ratio(robot, max_torque);
    m.within_limits =
        m.min_joint_limit_margin.is_none_or(|x| x >= 0.0) && m.peak_speed_ratio <= 1.0 && m.peak_torque_ratio <= 1.0;
    Ok(plan)
}

fn sim_metrics(
    robot: &Robot,
    request: &SimRequest,
    env: &Environment,
    sim: &Simulation,
    reference: Option<&Finished>,
    e: Errors,
    time_s: f64,
) -> SimMetrics {
    let states: &JointTrajectory = &sim.states;
    let t = |k: usize| states.t.get(k).copied().unwrap_or(0.0);
    let ctc = request.controller == Controller::Ctc;
    let (je, jk, ji) = e.joint;
    let (pe, pk) = e.position;
    let final_joints = if states.is_empty() { Vec::new() } else { states.q(states.len() - 1).to_vec() };
    let sat = sim.saturation.as_ref();
    let saturated_joints = sat
        .map(|s| (0..s.per_joint.len()).filter(|&i| s.per_joint[i] > 0).map(|i| i + 1).collect())
        .unwrap_or_default();
    SimMetrics {
        schema_version: SCHEMA_VERSION,
        controller: request.controller.as_str(),
        robot: robot.name.clone(),
        reference: if reference.is_some() { "nr plan" } else { "start posture" },
        derivatives: (ctc && reference.is_some()).then(|| request.rates.as_str()),
        uncertainty: if ctc { request.uncertainty } else { 0.0 },
        seed: ctc.then_some(request.seed),
        uncertainty_model: (ctc && request.uncertainty > 0.0).then(|| request.uncertainty_model.as_str()),
        integral_start: ctc.then(|| request.integral_start.as_str()),
        friction: env.friction,
        substeps: request.substeps,
        control_period_s: ctc
            .then(|| sample_period(states) / control_steps(sample_period(states), request.control_period) as f64),
        control_steps: ctc.then(|| control_steps(sample_period(states), request.control_period)),
        gains: ctc.then_some(request.gains),
        samples: states.len(),
        duration_s: states.t.last().copied().unwrap_or(0.0) - states.t.first().copied().unwrap_or(0.0),
        max_joint_error_deg: je.to_degrees(),
        max_joint_error_at: ErrorAt { sample: jk, t: t(jk), joint: Some(ji + 1) },
        max_position_error_m: pe,
        max_position_error_at: ErrorAt { sample: pk, t: t(pk), joint: None },
        max_torque_ratio: torque_ratio(robot, &e.max_torque),
        saturate: sat.is_some(),
        max_commanded_torque: sat.map_or_else(|| e.max_torque.clone(), |s| s.max_commanded.clone()),
        saturated_samples: sat.map_or(0, |s| s.samples),
        saturated_joints,
        reference_first_limit_violation: reference.and_then(|p| first_violation(&robot.model, &p.plan)),
        max_torque: e.max_torque,
        final_joints,
        plan: reference.map(|p| p.plan.metrics.clone()),
        bezier_maape: reference.and_then(|p| p.bezier_maape.clone()),
        simulation_time_s: time_s,
    }
}

impl SimMetrics {
    /// The metrics as a JSON object.
    pub fn to_json(&self) -> serde_json::Map<String, serde_json::Value> {
        super::metrics::json_object(self)
    }
}
