//! How a plan is timed (issue #18 item 3): [`Timing::Fixed`] keeps the task's own clock (the
//! dissertation's `--duration`), [`Timing::Optimal`] retimes the planned joint path as fast as
//! the robot's limits allow, with bounded jerk. Both faces build [`Timing`] with
//! [`Timing::from_choice`]; the plan façade and [`super::retime`] run [`retime_trajectory`].
//!
//! The stage: the plan's positions become a chord-length joint path θ(s)
//! ([`JointPath::through`]), TOPP-RA ([`crate::path::toppra`]) finds the time-optimal s(t) under
//! the velocity, acceleration and torque limits (τ = a s̈ + b ṡ² + c from the model's RNEA), and
//! the jerk stage ([`crate::path::smooth_timing`]) box-smooths s(t) so the accelerations are
//! continuous, stretches it until every limit holds again at every stored sample, and states the
//! slowdown. The desired tool states follow the new clock: the input's, interpolated at the
//! input time each retimed sample corresponds to, their rates by the chain rule.

use crate::path::cartesian::TaskSample;
use crate::path::joint::JointTrajectory;
use crate::path::smooth_timing::{SmoothTiming, smooth_timing, with_max_jerk};
use crate::path::spline::{MonotoneCubic, cubic_hermite};
use crate::path::time_scaling::ScalingSample;
use crate::path::toppra::{DEFAULT_GRID_POINTS, JointPath, Profile, Quantity, ToppraError, ToppraOptions, toppra};
use poe_core::so3::{exp3, log3};
use poe_core::{Environment, Model, Pose};
use serde::{Deserialize, Serialize};

use super::request::RequestError;

/// The acceleration limit of every joint when none is given [rad/s² or m/s²]: URDFs carry none;
/// 10 is the value of the issue's `toppra` measurement and a moderate figure for a 7-DoF arm.
pub const DEFAULT_MAX_ACCELERATION: f64 = 10.0;
/// The jerk stage's window as a fraction of the time-optimal duration when no jerk bound is given
/// (the slowdown is about this fraction: 5 %).
pub const DEFAULT_WINDOW_FRACTION: f64 = 0.05;
/// Most grid points of a retiming.
pub const MAX_GRID_POINTS: usize = 100_000;

/// How a plan is timed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "options", rename_all = "kebab-case")]
pub enum Timing {
    /// The task's own sample times (`--duration`, `--dt`, the path file's timing).
    #[default]
    Fixed,
    /// Time-optimal under the limits, then the jerk stage.
    Optimal(RetimeOptions),
}

impl Timing {
    /// "fixed" or "optimal".
    pub fn as_str(&self) -> &'static str {
        match self {
            Timing::Fixed => "fixed",
            Timing::Optimal(_) => "optimal",
        }
    }

    /// The timing a face names, `timing` "fixed" or "optimal", with the retiming options given
    /// (only with "optimal").
    ///
    /// # Errors
    /// An unknown name, an option with "fixed", or an option out of range ([`RetimeChoice::options`]).
    pub fn from_choice(timing: &str, choice: &RetimeChoice) -> Result<Timing, RequestError> {
        match timing {
            "fixed" => match choice.first_given() {
                Some(name) => Err(RequestError::new(name, "needs timing 'optimal'")),
                None => Ok(Timing::Fixed),
            },
            "optimal" => Ok(Timing::Optimal(choice.options())),
            t => Err(RequestError::new("timing", format!("expected 'fixed' or 'optimal', got {t:?}"))),
        }
    }
}

/// The limits and settings of a retiming.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RetimeOptions {
    /// |θ̈| limit per joint [rad/s² or m/s²]: empty for [`DEFAULT_MAX_ACCELERATION`], one value
    /// for every joint, or one per joint.
    pub max_acceleration: Vec<f64>,
    /// Factors in (0, 1] on the model's velocity limits, the acceleration limits and the model's
    /// effort limits.
    pub velocity_scale: f64,
    pub acceleration_scale: f64,
    pub effort_scale: f64,
    /// Impose the model's effort limits (τ from RNEA along the path; friction not modelled).
    pub effort_limits: bool,
    /// Grid points of TOPP-RA in the path parameter.
    pub grid_points: usize,
    /// A bound on every joint's jerk [rad/s³ or m/s³]: the jerk stage takes the smallest window
    /// that meets it. `None`: a window of [`DEFAULT_WINDOW_FRACTION`] of the optimal duration.
    pub max_jerk: Option<f64>,
}

impl Default for RetimeOptions {
    fn default() -> Self {
        RetimeOptions {
            max_acceleration: Vec::new(),
            velocity_scale: 1.0,
            acceleration_scale: 1.0,
            effort_scale: 1.0,
            effort_limits: true,
            grid_points: DEFAULT_GRID_POINTS,
            max_jerk: None,
        }
    }
}

impl RetimeOptions {
    /// Checks the options for a robot of `n` joints.
    ///
    /// # Errors
    /// The option at fault, as the wheel spells it.
    pub fn check(&self, n: usize) -> Result<(), RequestError> {
        let a = &self.max_acceleration;
        if !(a.is_empty() || a.len() == 1 || a.len() == n) {
            return Err(RequestError::new(
                "max_acceleration",
                format!("expected one value or {n} (one per joint), got {}", a.len()),
            ));
        }
        if let Some(x) = a.iter().find(|x| x.partial_cmp(&&0.0) != Some(std::cmp::Ordering::Greater)) {
            return Err(RequestError::new("max_acceleration", format!("must be positive, got {x}")));
        }
        for (name, v) in [
            ("velocity_scale", self.velocity_scale),
            ("acceleration_scale", self.acceleration_scale),
            ("effort_scale", self.effort_scale),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(RequestError::new(name, format!("must be in (0, 1], got {v}")));
            }
        }
        if !(2..=MAX_GRID_POINTS).contains(&self.grid_points) {
            return Err(RequestError::new(
                "grid_points",
                format!("must be from 2 to {MAX_GRID_POINTS}, got {}", self.grid_points),
            ));
        }
        if let Some(j) = self.max_jerk.filter(|j| !(*j > 0.0 && j.is_finite())) {
            return Err(RequestError::new("max_jerk", format!("must be positive and finite, got {j}")));
        }
        Ok(())
    }

    /// The acceleration limit of each of `n` joints, before the scale.
    pub fn accelerations(&self, n: usize) -> Vec<f64> {
        match self.max_acceleration.as_slice() {
            [] => vec![DEFAULT_MAX_ACCELERATION; n],
            [a] => vec![*a; n],
            a => a.to_vec(),
        }
    }
}

/// The retiming options as a face takes them (flags or keywords); `None` keeps the default.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RetimeChoice {
    pub max_acceleration: Option<Vec<f64>>,
    pub velocity_scale: Option<f64>,
    pub acceleration_scale: Option<f64>,
    pub effort_scale: Option<f64>,
    pub effort_limits: Option<bool>,
    pub grid_points: Option<usize>,
    pub max_jerk: Option<f64>,
}

impl RetimeChoice {
    /// The first option given, by its name.
    fn first_given(&self) -> Option<&'static str> {
        [
            ("max_acceleration", self.max_acceleration.is_some()),
            ("velocity_scale", self.velocity_scale.is_some()),
            ("acceleration_scale", self.acceleration_scale.is_some()),
            ("effort_scale", self.effort_scale.is_some()),
            ("effort_limits", self.effort_limits.is_some()),
            ("grid_points", self.grid_points.is_some()),
            ("max_jerk", self.max_jerk.is_some()),
        ]
        .into_iter()
        .find_map(|(name, given)| given.then_some(name))
    }

    /// The options: the defaults with the given ones replaced (not yet checked: the planner runs
    /// [`RetimeOptions::check`], which needs the joint count).
    pub fn options(&self) -> RetimeOptions {
        let d = RetimeOptions::default();
        RetimeOptions {
            max_acceleration: self.max_acceleration.clone().unwrap_or(d.max_acceleration),
            velocity_scale: self.velocity_scale.unwrap_or(d.velocity_scale),
            acceleration_scale: self.acceleration_scale.unwrap_or(d.acceleration_scale),
            effort_scale: self.effort_scale.unwrap_or(d.effort_scale),
            effort_limits: self.effort_limits.unwrap_or(d.effort_limits),
            grid_points: self.grid_points.unwrap_or(d.grid_points),
            max_jerk: self.max_jerk.or(d.max_jerk),
        }
    }
}

/// One run of grid segments whose time-optimal acceleration is set by the same constraint.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ActiveRun {
    /// Path parameter where the run starts and ends.
    pub s_from: f64,
    pub s_to: f64,
    /// The same on the time-optimal clock [s].
    pub t_from: f64,
    pub t_to: f64,
    /// "velocity", "acceleration", "effort" or "controllability" (the limits further on bind).
    pub quantity: Quantity,
    /// 1-based joint, `null` for controllability.
    pub joint: Option<usize>,
    pub joint_name: Option<String>,
}

/// The peaks of the retimed plan over its (scaled) limits: ≤ 1 within them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PeakRatios {
    pub velocity: f64,
    pub acceleration: f64,
    /// `null` without effort limits.
    pub effort: Option<f64>,
}

/// The limits a retiming used, after the scales (∞: none).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UsedLimits {
    #[serde(with = "crate::planner::timing::finite_or_null")]
    pub velocity: Vec<f64>,
    #[serde(with = "crate::planner::timing::finite_or_null")]
    pub acceleration: Vec<f64>,
    #[serde(with = "crate::planner::timing::finite_or_null_opt")]
    pub effort: Option<Vec<f64>>,
}

/// What `poe plan --timing optimal --json`, `poe retime --json` and `Plan.metrics["retiming"]`
/// report about the retiming.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RetimeMetrics {
    /// The input's duration [s] (`null` for a joint path without times).
    pub input_duration_s: Option<f64>,
    /// TOPP-RA's time-optimal duration T [s].
    pub optimal_duration_s: f64,
    /// The duration after the jerk stage [s] (the plan's `duration_s`).
    pub duration_s: f64,
    /// (duration − T) / T.
    pub slowdown: f64,
    /// The jerk stage's window [s] and uniform stretch λ ≥ 1.
    pub jerk_window_s: f64,
    pub stretch: f64,
    /// max over joints and samples of |Δθ̈| / Δt of the stored samples [rad/s³ or m/s³].
    pub peak_jerk: f64,
    /// The bound asked for, if any.
    pub max_jerk: Option<f64>,
    pub grid_points: usize,
    pub limits: UsedLimits,
    /// Joints whose model has no usable velocity or effort limit (≤ 0 or not finite): not
    /// constrained in that quantity, e.g. "right_j0 effort".
    pub unconstrained: Vec<String>,
    pub peak_ratios: PeakRatios,
    /// The binding constraints along the path, in order.
    pub active: Vec<ActiveRun>,
    /// Wall-clock time of the retiming (path spline, TOPP-RA, jerk stage, sampling) [s].
    pub compute_time_s: f64,
}

/// Why a retiming failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RetimeError {
    /// An option or the joint path is not usable (named).
    #[error("{0}")]
    Input(String),
    /// No admissible speed exists there: names the path parameter, the input's time (or its
    /// waypoint, for a path without times), the joint and the limit.
    #[error(
        "no admissible speed at s = {s:.6} ({at}, grid point {grid_point}): the {quantity} limit of joint {joint} ({joint_name}) cannot be met there"
    )]
    Infeasible {
        s: f64,
        at: String,
        t: Option<f64>,
        grid_point: usize,
        joint: usize,
        joint_name: String,
        quantity: Quantity,
    },
    /// The dynamics could not be evaluated along the path.
    #[error("the dynamics along the path: {0}")]
    Dynamics(poe_core::Error),
}

impl RetimeError {
    /// Whether the input was wrong (options, waypoints) rather than the limits infeasible.
    pub fn is_input(&self) -> bool {
        !matches!(self, RetimeError::Infeasible { .. })
    }
}

/// A retimed trajectory with its desired tool states and what the retiming reports (its
/// `peak_ratios` are filled by [`RetimeMetrics::finish`] once the torques are known).
#[derive(Clone, Debug, PartialEq)]
pub struct Retimed {
    pub trajectory: JointTrajectory,
    pub desired: Vec<TaskSample>,
    pub metrics: RetimeMetrics,
}

/// The input's clock: sample times, or none (then waypoint indices stand for them).
fn input_time(times: Option<&[f64]>, k: usize) -> f64 {
    times.map_or(k as f64, |t| t[k])
}

/// Retimes the joint path `q` (N × n row-major) of `model` in `env` under `opts` (module docs).
/// `times` are the input's sample times, if it has any (for the messages and the desired
/// states' clock); `desired` the desired tool state at each input sample.
///
/// # Errors
/// [`RetimeError::Input`] for options or waypoints that do not fit, [`RetimeError::Infeasible`]
/// where no admissible speed exists, [`RetimeError::Dynamics`] if RNEA fails.
pub fn retime_trajectory(
    model: &Model,
    env: &Environment,
    q: &[f64],
    times: Option<&[f64]>,
    desired: &[TaskSample],
    opts: &RetimeOptions,
) -> Result<Retimed, RetimeError> {
    let started = std::time::Instant::now();
    let n = model.dof();
    opts.check(n).map_err(|e| RetimeError::Input(e.to_string()))?;
    let samples = q.len().checked_div(n).unwrap_or(0);
    if desired.len() != samples || times.is_some_and(|t| t.len() != samples) {
        return Err(RetimeError::Input(format!("waypoints: {samples} samples but {} desired states", desired.len())));
    }
    let path = JointPath::through(q, n).map_err(|e| toppra_error(e, None, times, model))?;
    let (toppra_opts, unconstrained) = toppra_options(model, opts);
    let profile = toppra(model, env, &path, &toppra_opts).map_err(|e| toppra_error(e, Some(&path), times, model))?;
    // Keep about the input's sample count over the smoothed span.
    let window = opts.max_jerk.map_or(DEFAULT_WINDOW_FRACTION * profile.duration(), |_| 0.0);
    let span = profile.duration() + window;
    let dt = span / (samples.max(2) - 1) as f64;
    let smooth = match opts.max_jerk {
        Some(j) => with_max_jerk(model, env, &path, &profile, &toppra_opts, j, dt),
        None => smooth_timing(model, env, &path, &profile, &toppra_opts, window, dt),
    }
    .map_err(|e| toppra_error(e, Some(&path), times, model))?;
    let desired = retimed_desired(&path, times, desired, &smooth);
    let metrics = RetimeMetrics {
        input_duration_s: times.map(|t| t[t.len() - 1] - t[0]),
        optimal_duration_s: smooth.optimal_duration_s,
        duration_s: smooth.duration_s,
        slowdown: smooth.slowdown,
        jerk_window_s: smooth.window_s,
        stretch: smooth.stretch,
        peak_jerk: smooth.peak_jerk,
        max_jerk: opts.max_jerk,
        grid_points: opts.grid_points,
        limits: UsedLimits {
            velocity: toppra_opts.velocity.clone(),
            acceleration: toppra_opts.acceleration.clone(),
            effort: toppra_opts.effort.clone(),
        },
        unconstrained,
        peak_ratios: PeakRatios { velocity: 0.0, acceleration: 0.0, effort: None },
        active: active_runs(&profile, model),
        compute_time_s: started.elapsed().as_secs_f64(),
    };
    Ok(Retimed { trajectory: smooth.trajectory, desired, metrics })
}

impl RetimeMetrics {
    /// The peak ratios of the evaluated retimed trajectory (`tau` N × n) over the limits used.
    pub fn finish(&mut self, trajectory: &JointTrajectory, tau: &[f64]) {
        let n = trajectory.dof;
        let peak = |v: &[f64], lim: &[f64]| -> f64 {
            v.chunks(n).flat_map(|r| r.iter().zip(lim).map(|(x, l)| x.abs() / l)).fold(0.0, f64::max)
        };
        self.peak_ratios = PeakRatios {
            velocity: peak(&trajectory.qd, &self.limits.velocity),
            acceleration: peak(&trajectory.qdd, &self.limits.acceleration),
            effort: self.limits.effort.as_ref().map(|e| peak(tau, e)),
        };
    }
}

/// TOPP-RA's options from the model and `opts`; the model's unusable limits become ∞ (named).
fn toppra_options(model: &Model, opts: &RetimeOptions) -> (ToppraOptions, Vec<String>) {
    let n = model.dof();
    let mut unconstrained = Vec::new();
    let mut usable = |name: &str, what: &str, limit: f64, scale: f64| -> f64 {
        if limit > 0.0 && limit.is_finite() {
            limit * scale
        } else {
            unconstrained.push(format!("{name} {what}"));
            f64::INFINITY
        }
    };
    let joints = model.joints();
    let velocity =
        joints.iter().map(|j| usable(j.name.as_str(), "velocity", j.limits.velocity, opts.velocity_scale)).collect();
    let effort = opts.effort_limits.then(|| {
        joints.iter().map(|j| usable(j.name.as_str(), "effort", j.limits.effort, opts.effort_scale)).collect()
    });
    let acceleration = opts.accelerations(n).iter().map(|a| a * opts.acceleration_scale).collect();
    let o = ToppraOptions {
        grid_points: opts.grid_points,
        velocity,
        acceleration,
        effort,
        start_speed: 0.0,
        end_speed: 0.0,
    };
    (o, unconstrained)
}

/// The input's time at path parameter s (linear between the kept waypoints).
fn time_at(path: &JointPath, times: Option<&[f64]>, s: f64) -> f64 {
    let (i, f) = path.locate(s);
    let (a, b) = (path.sources()[i], path.sources()[i + 1]);
    let (ta, tb) = (input_time(times, a), input_time(times, b));
    ta + f * (tb - ta)
}

/// A TOPP-RA error as a retiming error: an infeasible point gets the input's time and the
/// joint's name.
fn toppra_error(e: ToppraError, path: Option<&JointPath>, times: Option<&[f64]>, model: &Model) -> RetimeError {
    match e {
        ToppraError::Infeasible { s, grid_point, joint, quantity } => {
            let t = path.map(|p| time_at(p, times, s));
            let at = match (t, times) {
                (Some(t), Some(_)) => format!("t = {t:.4} s of the input"),
                (Some(w), None) => format!("near waypoint {}", w.round() as usize),
                (None, _) => "on the path".to_string(),
            };
            let joint_name = model.joints().get(joint.wrapping_sub(1)).map_or_else(String::new, |j| j.name.to_string());
            RetimeError::Infeasible { s, at, t: t.filter(|_| times.is_some()), grid_point, joint, joint_name, quantity }
        }
        ToppraError::Dynamics(e) => RetimeError::Dynamics(e),
        e => RetimeError::Input(e.to_string()),
    }
}

/// Runs of equal binding constraints on the time-optimal profile.
fn active_runs(profile: &Profile, model: &Model) -> Vec<ActiveRun> {
    let mut runs: Vec<ActiveRun> = Vec::new();
    for (i, a) in profile.active.iter().enumerate() {
        let joint = (a.joint > 0).then_some(a.joint);
        if let Some(last) = runs.last_mut().filter(|r| r.quantity == a.quantity && r.joint == joint) {
            last.s_to = profile.s[i + 1];
            last.t_to = profile.t[i + 1];
            continue;
        }
        runs.push(ActiveRun {
            s_from: profile.s[i],
            s_to: profile.s[i + 1],
            t_from: profile.t[i],
            t_to: profile.t[i + 1],
            quantity: a.quantity,
            joint,
            joint_name: joint.and_then(|j| model.joints().get(j - 1)).map(|j| j.name.to_string()),
        });
    }
    runs
}

/// The desired tool state at every retimed sample: the input's, at the input time τ(s) of the
/// sample's path parameter. τ(s) is the monotone cubic through the kept waypoints' (s_k, t_k)
/// ([`MonotoneCubic`]); between two input samples the position, the twist and the time scaling
/// are cubic Hermite curves through their values and rates (the rotation geodesic), so the
/// stored rates are the derivatives of the stored states: with τ̇ = τ′ṡ, τ̈ = τ″ṡ² + τ′s̈,
/// ṗ = p′τ̇, p̈ = p″τ̇² + p′τ̈, V = V_in τ̇, V̇ = V_in′ τ̇² + V_in τ̈.
fn retimed_desired(
    path: &JointPath,
    times: Option<&[f64]>,
    desired: &[TaskSample],
    smooth: &SmoothTiming,
) -> Vec<TaskSample> {
    let sources = path.sources();
    let clock_t: Vec<f64> = sources.iter().map(|&k| input_time(times, k)).collect();
    let clock = MonotoneCubic::new(path.knots(), &clock_t);
    smooth
        .trajectory
        .t
        .iter()
        .zip(&smooth.path_state)
        .map(|(&t, &[s, sd, sdd, sddd])| {
            let (i, _) = path.locate(s);
            let [tau, d1, d2, d3] = clock.eval_on(i, s);
            let td = d1 * sd;
            let tdd = d2 * sd * sd + d1 * sdd;
            let tddd = d3 * sd * sd * sd + 3.0 * d2 * sd * sdd + d1 * sddd;
            // The input interval [t_j, t_{j+1}] that holds τ, among the waypoints i and i + 1.
            let (a, b) = (sources[i], sources[i + 1]);
            let j = (a..b).rev().find(|&j| input_time(times, j) <= tau).unwrap_or(a);
            let (ta, tb) = (input_time(times, j), input_time(times, j + 1));
            let h = tb - ta;
            let g = ((tau - ta) / h).clamp(0.0, 1.0);
            let (da, db) = (&desired[j], &desired[j + 1]);
            let cubic = |y0: f64, m0: f64, y1: f64, m1: f64| cubic_hermite(y0, m0, y1, m1, g, h);
            let mut translation = nalgebra::Vector3::zeros();
            let (mut p1, mut p2) = (nalgebra::Vector3::zeros(), nalgebra::Vector3::zeros());
            for c in 0..3 {
                let [y, y1, y2, _] = cubic(da.pose.translation[c], da.p_dot[c], db.pose.translation[c], db.p_dot[c]);
                (translation[c], p1[c], p2[c]) = (y, y1, y2);
            }
            let (mut v, mut v1) = (poe_core::Twist::zeros(), poe_core::Twist::zeros());
            for c in 0..6 {
                let [y, y1, _, _] = cubic(da.twist[c], da.accel[c], db.twist[c], db.accel[c]);
                (v[c], v1[c]) = (y, y1);
            }
            let rotation = da.pose.rotation * exp3(&(log3(&(da.pose.rotation.transpose() * db.pose.rotation)) * g));
            let (sa, sb) = (&da.scaling, &db.scaling);
            let [u, u1, u2, u3] = cubic(sa.s, sa.sd, sb.s, sb.sd);
            TaskSample {
                t,
                scaling: ScalingSample {
                    s: u,
                    sd: u1 * td,
                    sdd: u2 * td * td + u1 * tdd,
                    sddd: u3 * td * td * td + 3.0 * u2 * td * tdd + u1 * tddd,
                },
                pose: Pose { rotation, translation },
                twist: v * td,
                accel: v1 * td * td + v * tdd,
                p_dot: p1 * td,
                p_ddot: p2 * td * td + p1 * tdd,
            }
        })
        .collect()
}

/// Limits as JSON numbers, ∞ as `null`.
mod finite_or_null {
    use serde::Serializer;
    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|x| x.is_finite().then_some(*x)))
    }
}

mod finite_or_null_opt {
    use serde::Serializer;
    pub fn serialize<S: Serializer>(v: &Option<Vec<f64>>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => super::finite_or_null::serialize(v, s),
            None => s.serialize_none(),
        }
    }
}
