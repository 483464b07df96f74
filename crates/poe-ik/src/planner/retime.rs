//! Retiming in the façade (issue #18 item 3): a finished plan with `timing` optimal
//! ([`retime_plan`]), and a user's joint path ([`retime`], `poe retime`, `poe_py.retime`).

use super::metrics::{MethodMetrics, Metrics, RetimeInputMetrics};
use super::timing::{RetimeError, RetimeMetrics, RetimeOptions, retime_trajectory};
use super::{Limits, PlanError, Planned, RequestError, SCHEMA_VERSION, check_environment, first_violation};
use crate::path::cartesian::TaskSample;
use crate::path::time_scaling::ScalingSample;
use crate::plan::{Label, Plan};
use crate::robot::Robot;
use poe_core::{Data, Environment, Model, Twist};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What [`Plan::evaluate`] says of the stored rates of a retimed plan.
const RETIMED_NOTE: &str = "retimed: θ̇ = θ′(s)ṡ and θ̈ = θ′(s)s̈ + θ″(s)ṡ² of the chord-length cubic spline through the \
                            planned positions, under the time-optimal s(t) after the jerk stage";

/// `plan` retimed under `opts`: the new trajectory evaluated (torques, poses, errors against the
/// retimed desired states), its compute time added to the plan's.
///
/// # Errors
/// [`PlanError::Retime`].
pub(super) fn retime_plan(
    model: &Model,
    env: &Environment,
    plan: Plan,
    samples: &[TaskSample],
    opts: &RetimeOptions,
) -> Result<(Plan, Vec<TaskSample>, RetimeMetrics), PlanError> {
    let t = &plan.trajectory;
    let r = retime_trajectory(model, env, &t.q, Some(&t.t), samples, opts)?;
    let label = Label {
        method: &plan.method,
        joint_names: plan.joint_names.clone(),
        compute_time_s: plan.metrics.compute_time_s + r.metrics.compute_time_s,
    };
    let orientation = plan.metrics.max_orientation_error_rad.is_some();
    let mut retimed =
        Plan::evaluate(model, label, r.trajectory, &r.desired, env, orientation).map_err(RetimeError::Dynamics)?;
    retimed.metrics.rates = plan.metrics.rates.map(|mut rates| {
        rates.source = "retimed";
        rates.velocity_mismatch = None;
        rates.acceleration_mismatch = None;
        rates.mismatch_at = None;
        rates.note = Some(RETIMED_NOTE.to_string());
        rates
    });
    let mut metrics = r.metrics;
    metrics.finish(&retimed.trajectory, &retimed.tau);
    Ok((retimed, r.desired, metrics))
}

/// A joint path to retime: `poe retime JOINTS.csv`, `poe_py.retime(robot, q_path)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RetimeRequest {
    /// [`SCHEMA_VERSION`] of the document.
    pub schema_version: u32,
    /// Joint positions, N × n row-major (N ≥ 2) [rad or m].
    pub q: Vec<f64>,
    /// The input's sample times [s] (N, increasing), if it has any: for messages and
    /// `input_duration_s` only (the path is placed by chord length).
    pub times: Option<Vec<f64>>,
    /// Gravity and tip wrench of the torque limits and of the reported torques (friction is
    /// added to the reported torques, not modelled in the limits).
    pub environment: Environment,
    /// The limits and settings.
    pub options: RetimeOptions,
    /// Refuse a retimed path outside the joint limits (position limits are not retimed away).
    #[serde(default)]
    pub strict_limits: bool,
    /// Size limits (`max_samples` bounds N).
    #[serde(default)]
    pub limits: Limits,
}

impl RetimeRequest {
    /// A request for `q` (N × n) with default options and environment.
    pub fn new(q: Vec<f64>, times: Option<Vec<f64>>) -> RetimeRequest {
        RetimeRequest {
            schema_version: SCHEMA_VERSION,
            q,
            times,
            environment: Environment::default(),
            options: RetimeOptions::default(),
            strict_limits: false,
            limits: Limits::default(),
        }
    }

    fn check(&self, robot: &Robot) -> Result<(), RequestError> {
        if self.schema_version != SCHEMA_VERSION {
            return Err(RequestError::new(
                "schema_version",
                format!("{} is not supported (this poe reads version {SCHEMA_VERSION})", self.schema_version),
            ));
        }
        self.limits.check()?;
        let n = robot.dof();
        if n == 0 || !self.q.len().is_multiple_of(n) || self.q.len() / n < 2 {
            return Err(RequestError::new(
                "q_path",
                format!("expected N × {n} joint positions for {} with N ≥ 2, got {} values", robot.name, self.q.len()),
            ));
        }
        let samples = self.q.len() / n;
        if samples > self.limits.max_samples {
            return Err(RequestError::new(
                "max_samples",
                format!("the joint path has {samples} waypoints, above the limit of {}", self.limits.max_samples),
            ));
        }
        if let Some(k) = self.q.iter().position(|x| !x.is_finite()) {
            return Err(RequestError::new(
                "q_path",
                format!("waypoint {} joint {} is {}, not a finite number", k / n, k % n + 1, self.q[k]),
            ));
        }
        if let Some(t) = &self.times {
            if t.len() != samples {
                return Err(RequestError::new("times", format!("expected {samples} times, got {}", t.len())));
            }
            if let Some(k) = (0..t.len()).find(|&k| !t[k].is_finite() || (k > 0 && t[k] <= t[k - 1])) {
                return Err(RequestError::new(
                    "times",
                    format!("must be finite and increasing; time {k} is {} after {}", t[k], t[k.saturating_sub(1)]),
                ));
            }
        }
        check_environment(&self.environment)?;
        self.options.check(n)
    }
}

/// The tool states of the waypoints `q` (N × n) on the input's clock (`times`, else the
/// waypoint index): poses by FK, rates by central differences (one-sided at the ends) — the
/// spatial twist from ṗ and ω = vee(Ṙ Rᵀ) — so the interpolated desired path passes through the
/// waypoints' tool poses with Catmull–Rom-like tangents.
fn waypoint_states(model: &Model, q: &[f64], times: Option<&[f64]>) -> Result<Vec<TaskSample>, RetimeError> {
    let n = model.dof();
    let mut data = Data::new(model);
    let poses = q.chunks(n).map(|q| model.fk_space(&mut data, q)).collect::<Result<Vec<_>, _>>();
    let poses = poses.map_err(RetimeError::Dynamics)?;
    let last = poses.len() - 1;
    let clock = |k: usize| times.map_or(k as f64, |t| t[k]);
    let span = |k: usize| (k.saturating_sub(1), (k + 1).min(last));
    let rates: Vec<(nalgebra::Vector3<f64>, Twist)> = (0..=last)
        .map(|k| {
            let (a, b) = span(k);
            let h = clock(b) - clock(a);
            let p_dot = (poses[b].translation - poses[a].translation) / h;
            let omega = poe_core::so3::log3(&(poses[b].rotation * poses[a].rotation.transpose())) / h;
            let v = p_dot - omega.cross(&poses[k].translation);
            (p_dot, Twist::new(omega[0], omega[1], omega[2], v[0], v[1], v[2]))
        })
        .collect();
    Ok((0..=last)
        .map(|k| {
            let (a, b) = span(k);
            let h = clock(b) - clock(a);
            let scaling = ScalingSample { s: 0.0, sd: 0.0, sdd: 0.0, sddd: 0.0 };
            TaskSample {
                t: clock(k),
                scaling,
                pose: poses[k],
                twist: rates[k].1,
                accel: (rates[b].1 - rates[a].1) / h,
                p_dot: rates[k].0,
                p_ddot: (rates[b].0 - rates[a].0) / h,
            }
        })
        .collect())
}

/// Retimes a joint path (a user's waypoints, or another tool's plan) as fast as the robot's
/// limits allow ([`super::timing`]). The plan's desired tool states are the tool poses of the
/// input waypoints (interpolated at the retimed samples), so its position error is how far the
/// spline between the waypoints strays from them; method "retime".
///
/// # Errors
/// [`PlanError::Request`] for a request that does not fit the robot, [`PlanError::Retime`] when
/// the limits cannot be met, [`PlanError::LimitsExceeded`] with `strict_limits`.
pub fn retime(robot: &Robot, request: &RetimeRequest) -> Result<Planned, PlanError> {
    let started = Instant::now();
    request.check(robot)?;
    let model = &robot.model;
    let env = &request.environment;
    let desired = waypoint_states(model, &request.q, request.times.as_deref())?;
    let r = retime_trajectory(model, env, &request.q, request.times.as_deref(), &desired, &request.options)?;
    let label = Label { method: "retime", joint_names: robot.joint_names.clone(), compute_time_s: 0.0 };
    let mut plan = Plan::evaluate(model, label, r.trajectory, &r.desired, env, true).map_err(RetimeError::Dynamics)?;
    plan.metrics.compute_time_s = started.elapsed().as_secs_f64();
    let mut retiming = r.metrics;
    retiming.finish(&plan.trajectory, &plan.tau);
    let mut metrics =
        Metrics::new(&robot.name, &plan, "retimed", None, None, MethodMetrics::Retime(RetimeInputMetrics {}));
    metrics.first_limit_violation = first_violation(model, &plan);
    metrics.timing = "optimal";
    metrics.retiming = Some(retiming);
    if let (true, Some(violation)) = (request.strict_limits, &metrics.first_limit_violation) {
        return Err(PlanError::LimitsExceeded { violation: violation.clone(), plan: Box::new(plan) });
    }
    Ok(Planned { plan, metrics, samples: r.desired, clearance: None, action_histogram: None })
}
