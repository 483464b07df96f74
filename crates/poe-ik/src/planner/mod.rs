//! The planner façade: one entry point for every method, which both faces (the `poe` CLI and the
//! `poe_py` wheel) call, so that the same request gives the same answer from either.
//!
//! - [`plan`]`(&Robot, &PlanRequest) -> Result<Planned, PlanError>`: NR (ch. 3), SI-PoE
//!   (ch. 5), CSA (ch. 4) or DQN-IK (ch. 6), by [`Method`]; every method ends in the same
//!   finishing stage ([`crate::plan::Solved::finish`]: optional Bézier-fitted rates, finiteness
//!   checks of θ, θ̇, θ̈, RNEA torques, metrics, finiteness of τ) and reports typed
//!   [`Metrics`], and the per-sample clearance to the request's obstacles.
//! - [`first_violation`]: where a plan first leaves the joint limits (the metrics'
//!   `first_limit_violation`; with the requests' `strict_limits`, an error).
//! - [`simulate`]`(&Robot, &SimRequest)`: computed-torque or open-loop simulation (§3.1,
//!   §3.2.5) of a task's NR plan, with its error metrics.
//!
//! Requests are serde documents with a `schema_version` ([`SCHEMA_VERSION`]); [`overrides`]
//! applies a face's named options to a method's defaults, the one place option names are
//! checked.

mod error;
mod limits;
mod metrics;
pub mod overrides;
mod request;
mod retime;
mod simulate;
mod strict;
pub mod timing;

pub use error::PlanError;
pub use limits::{
    DEFAULT_MAX_CONTROL_POINTS, DEFAULT_MAX_OBSTACLES, DEFAULT_MAX_SAMPLES, Limits, MAX_CONTROL_POINTS, MAX_OBSTACLES,
};
pub use metrics::{
    CsaMetrics, DqnIkMetrics, MethodMetrics, Metrics, NrMetrics, RetimeInputMetrics, SiPoeMetrics, TopAction,
};
pub use request::{
    CsaMethod, DEFAULT_BEZIER_ORDER, METHOD_NAMES, Method, NrMethod, PlanRequest, Rates, RequestError, SCHEMA_VERSION,
    csa_solver,
};
pub use retime::{RetimeRequest, retime};
pub use simulate::{
    Controller, DEFAULT_CONTROL_PERIOD, ErrorAt, MAX_CONTROL_STEPS, OPEN_LOOP_FRICTION, SimError, SimMetrics,
    SimReference, SimRequest, Simulated, control_period_choice, control_steps, simulate,
};
pub use strict::{LimitViolation, Quantity, first_violation};
pub use timing::{RetimeChoice, RetimeError, RetimeMetrics, RetimeOptions, Timing};

use crate::collision::CollisionChecker;
use crate::ik::tracking::TrackingOptions;
use crate::path::cartesian::TaskSample;
use crate::plan::{Finished, NrOptions, Plan, Solved, track_task};
use crate::planners::{csa, dqn_ik, si_poe};
use crate::robot::Robot;
use poe_core::{Data, Model};
use std::time::Instant;

/// A finished plan: the evaluated trajectory, its typed metrics and what the faces draw.
#[derive(Clone, Debug, PartialEq)]
pub struct Planned {
    /// θ, θ̇, θ̈, τ, desired and achieved poses.
    pub plan: Plan,
    /// Everything `poe plan --json` and `Plan.metrics` show.
    pub metrics: Metrics,
    /// The desired tool states at the sample times.
    pub samples: Vec<TaskSample>,
    /// Signed distance of the robot's geometry to the nearest obstacle per sample [m] (∞ where
    /// no part is near any), when the request has obstacles.
    pub clearance: Option<Vec<f64>>,
    /// DQN-IK: uses of each of the 3ⁿ actions (too long for the terminal; in the MCAP file).
    pub action_histogram: Option<Vec<u64>>,
}

impl Planned {
    /// The metrics for the MCAP `metrics` record: [`Metrics`] plus DQN-IK's action histogram.
    pub fn mcap_metrics(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut m = self.metrics.to_json();
        if let Some(h) = &self.action_histogram {
            m.insert("action_histogram".into(), serde_json::Value::from(h.clone()));
        }
        m
    }
}

/// What a long method reports while it runs (DQN-IK after every waypoint).
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// Waypoints done, of `total`.
    pub done: usize,
    pub total: usize,
    /// A short status, e.g. "120 actions, fitness 0.0042, ε 0.31".
    pub status: String,
}

/// Plans `request` for `robot`. Same robot and request, same plan, bit for bit.
///
/// # Errors
/// [`PlanError::Request`] for an inconsistent request (e.g. Bézier rates with DQN-IK, bad
/// tracking options, another `schema_version`); else the method's own error, which
/// [`PlanError::is_input`] classifies as bad input or an infeasible task.
pub fn plan(robot: &Robot, request: &PlanRequest) -> Result<Planned, PlanError> {
    plan_observed(robot, request, None)
}

/// [`plan`], calling `progress` as a long method advances.
///
/// # Errors
/// As [`plan`].
pub fn plan_observed(
    robot: &Robot,
    request: &PlanRequest,
    progress: Option<&mut dyn FnMut(Progress)>,
) -> Result<Planned, PlanError> {
    check(robot, request)?;
    let model = &robot.model;
    let names = robot.joint_names.clone();
    let (env, task, seed) = (&request.environment, &request.task, request.seed);
    let bezier_order = request.rates.bezier_order();
    let started = Instant::now();
    let mut histogram = None;
    let mut min_clearance = None;
    let mut min_self: Option<Option<si_poe::SelfClearanceAt>> = None;
    let (finished, method_metrics): (Finished, MethodMetrics) = match &request.method {
        Method::Nr(o) => {
            let nr = NrOptions { tracking: o.tracking.clone(), bezier_order };
            (track_task(model, "nr", names, task, env, &nr)?, MethodMetrics::Nr(NrMetrics {}))
        }
        Method::SiPoe(o) => {
            // Self-collision avoidance: on unless asked otherwise, but for the built-in Sawyer,
            // whose dissertation scenarios ignore it (SiPoeOptions::self_collision).
            let self_collision = Some(o.self_collision.unwrap_or(robot.built_in_kind().is_none()));
            let opts = si_poe::SiPoeOptions { seed, self_collision, ..o.clone() };
            let scene = request.scene.clone().unwrap_or_default();
            let (traj, times, q0) = (&task.trajectory, &task.times, &task.start_joints);
            let checker = robot.checker(&scene);
            let sp = si_poe::plan_with_checker(model, &checker, &scene, traj, times, q0, &opts)?;
            min_clearance = sp.report.min_clearance.map(|c| c.distance_m);
            min_self = Some(sp.report.min_self_clearance.clone());
            let metrics = SiPoeMetrics::from(&sp.report);
            let orientation_tracked = sp.report.orientation_tracked;
            let solved = Solved { trajectory: sp.trajectory, samples: sp.samples, orientation_tracked };
            (solved.finish(model, "si-poe", names, env, bezier_order, started)?, MethodMetrics::SiPoe(metrics))
        }
        Method::Csa(c) => {
            let fit = csa::FitRequest { solver: c.solver, options: &c.fit, seed };
            let nr = NrOptions { tracking: c.tracking.clone(), bezier_order };
            let cp = csa::plan(model, names, task, env, &fit, &nr)?;
            let metrics = CsaMetrics::from(&cp);
            (cp.planned, MethodMetrics::Csa(metrics))
        }
        Method::DqnIk(o) => {
            let opts = dqn_ik::DqnIkOptions { seed, ..o.clone() };
            let samples = task.trajectory.sample_times(&task.times);
            let mut forward = progress.map(|f| {
                move |p: dqn_ik::Progress| {
                    f(Progress {
                        done: p.waypoint,
                        total: p.waypoints,
                        status: format!("{} actions, fitness {:.4}, ε {:.2}", p.steps, p.fitness, p.epsilon),
                    })
                }
            });
            let observer = forward.as_mut().map(|f| f as &mut dyn FnMut(dqn_ik::Progress));
            let dp = dqn_ik::plan(model, &samples, &task.start_joints, &opts, observer)?;
            let metrics = DqnIkMetrics::new(&dp.report, &opts);
            histogram = Some(dp.report.action_counts.clone());
            let orientation_tracked = dp.report.orientation_tracked;
            let solved = Solved { trajectory: dp.trajectory, samples: dp.samples, orientation_tracked };
            (solved.finish(model, "dqn", names, env, None, started)?, MethodMetrics::DqnIk(metrics))
        }
    };
    let Finished { plan, bezier_maape, samples } = finished;
    let (plan, samples, retiming) = match &request.timing {
        Timing::Fixed => (plan, samples, None),
        Timing::Optimal(o) => {
            let (p, s, m) = retime::retime_plan(model, env, plan, &samples, o)?;
            (p, s, Some(m))
        }
    };
    let clearance = clearance_per_sample(robot, request, &plan);
    if min_clearance.is_none() {
        min_clearance = clearance.as_ref().map(|c| c.iter().copied().fold(f64::INFINITY, f64::min));
    }
    let derivatives = match request.method {
        Method::DqnIk(_) => "finite-difference",
        _ => request.rates.as_str(),
    };
    let min_self = min_self.unwrap_or_else(|| min_self_clearance(robot, &plan));
    let mut metrics = Metrics::new(&robot.name, &plan, derivatives, bezier_maape, min_clearance, method_metrics);
    metrics.min_self_clearance_m = min_self.as_ref().map(|c| c.distance_m);
    metrics.min_self_clearance_at = min_self;
    metrics.first_limit_violation = first_violation(model, &plan);
    metrics.timing = request.timing.as_str();
    metrics.retiming = retiming;
    if let (true, Some(violation)) = (request.strict_limits, &metrics.first_limit_violation) {
        return Err(PlanError::LimitsExceeded { violation: violation.clone(), plan: Box::new(plan) });
    }
    Ok(Planned { plan, metrics, samples, clearance, action_histogram: histogram })
}

/// The signed distance of the robot's geometry to the request's obstacles at every sample.
fn clearance_per_sample(robot: &Robot, request: &PlanRequest, plan: &Plan) -> Option<Vec<f64>> {
    let scene = request.scene.as_ref().filter(|s| !s.obstacles.is_empty())?;
    let checker = CollisionChecker::new(&robot.model, &robot.geometry, scene);
    let mut data = Data::new(&robot.model);
    let t = &plan.trajectory;
    Some((0..t.len()).map(|k| checker.clearance(&mut data, t.q(k)).map_or(f64::INFINITY, |c| c.distance)).collect())
}

/// The smallest self-clearance of the robot over the plan's samples, and where (`None` without
/// self pairs).
fn min_self_clearance(robot: &Robot, plan: &Plan) -> Option<si_poe::SelfClearanceAt> {
    let checker = robot.checker(&crate::collision::Scene::default());
    let mut data = Data::new(&robot.model);
    let t = &plan.trajectory;
    let mut best: Option<si_poe::SelfClearanceAt> = None;
    for k in 0..t.len() {
        let c = checker.self_clearance(&mut data, t.q(k))?;
        if best.as_ref().is_none_or(|b| c.distance < b.distance_m) {
            best = Some(si_poe::SelfClearanceAt::new(&checker, &c, k, 0.0));
        }
    }
    best
}

/// The checks of a request that no method makes itself.
fn check(robot: &Robot, request: &PlanRequest) -> Result<(), RequestError> {
    if request.schema_version != SCHEMA_VERSION {
        return Err(RequestError::new(
            "schema_version",
            format!("{} is not supported (this poe reads version {SCHEMA_VERSION})", request.schema_version),
        ));
    }
    request.limits.check()?;
    request.limits.check_task(&request.task)?;
    request.limits.check_scene(request.scene.as_ref())?;
    let n = robot.dof();
    let q0 = &request.task.start_joints;
    if q0.len() != n {
        return Err(RequestError::new(
            "start_joints",
            format!("expected {n} values for {}, got {}", robot.name, q0.len()),
        ));
    }
    check_start_joints(&robot.model, q0)?;
    if let Timing::Optimal(o) = &request.timing {
        o.check(n)?;
    }
    check_environment(&request.environment)?;
    match &request.method {
        Method::Nr(o) => check_tracking(&o.tracking)?,
        Method::Csa(c) => check_tracking(&c.tracking)?,
        Method::DqnIk(_) if request.rates != Rates::Exact => {
            return Err(RequestError::new(
                "derivatives",
                "Bézier rates do not apply to method dqn: its rates are finite differences of the waypoints' joints",
            ));
        }
        Method::SiPoe(_) | Method::DqnIk(_) => {}
    }
    Ok(())
}

/// Gravity and the tip wrench finite, friction non-negative.
fn check_environment(env: &poe_core::Environment) -> Result<(), RequestError> {
    if !(env.gravity.iter().chain(env.f_tip.iter()).all(|x| x.is_finite())) {
        return Err(RequestError::new("gravity", "gravity and the tip wrench must be finite"));
    }
    if !(env.friction >= 0.0 && env.friction.is_finite()) {
        return Err(RequestError::new("friction", format!("must be non-negative and finite, got {}", env.friction)));
    }
    Ok(())
}

/// How far a start joint may lie outside its position limits (rounding in a file) [rad or m].
pub const START_LIMIT_TOLERANCE: f64 = 1e-9;

/// Start joints outside the position limits are an error naming the joint and its limits
/// (#14 item 3), never clamped or wrapped into range; a continuous joint (±∞ limits) takes any
/// value as given. NaN is refused too.
///
/// # Errors
/// `start_joints`: the first joint that is not finite or is outside its limits.
pub fn check_start_joints(model: &Model, q0: &[f64]) -> Result<(), RequestError> {
    for (i, (joint, &q)) in model.joints().iter().zip(q0).enumerate() {
        let name = &joint.name;
        if !q.is_finite() {
            return Err(RequestError::new(
                "start_joints",
                format!("joint {} ({name}) is {q}, not a finite number", i + 1),
            ));
        }
        let (lo, hi) = (joint.limits.lower, joint.limits.upper);
        if q < lo - START_LIMIT_TOLERANCE || q > hi + START_LIMIT_TOLERANCE {
            return Err(RequestError::new(
                "start_joints",
                format!("joint {} ({name}) is {q}, outside its position limits [{lo:.4}, {hi:.4}]", i + 1),
            ));
        }
    }
    Ok(())
}

fn check_tracking(t: &TrackingOptions) -> Result<(), RequestError> {
    let mjs = t.max_joint_step;
    if !(mjs > 0.0 && mjs.is_finite()) {
        return Err(RequestError::new("max_joint_step", format!("must be positive and finite, got {mjs}")));
    }
    let rd = t.rate_damping;
    if !(rd >= 0.0 && rd.is_finite()) {
        return Err(RequestError::new("rate_damping", format!("must be non-negative and finite, got {rd}")));
    }
    Ok(())
}
