//! A planned joint trajectory with its torques, the poses it reaches and the metrics a user
//! checks before sending it to a robot ([`Plan`]), and the stage every planner ends with
//! ([`Solved::finish`]: optional Bézier-fitted rates → finiteness checks → [`Plan::evaluate`]).
//! Shared by the CLI and the Python wheel.

use crate::ik::tracking::{TrackingError, TrackingOptions, track};
use crate::path::bezier::BezierError;
use crate::path::cartesian::TaskSample;
use crate::path::consistent::{RatesReport, bezier_report, make_consistent};
use crate::path::joint::JointTrajectory;
use crate::path::profiles::bezier_rates;
use crate::path::task::Task;
use poe_core::so3::rotation_error;
use poe_core::{Data, Environment, Model, Pose};
use std::time::Instant;

/// What to check about a plan, computed from the plan itself and the model's limits.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlanMetrics {
    /// Number of samples.
    pub samples: usize,
    /// t_f [s].
    pub duration_s: f64,
    /// max_k ‖p(θ_k) − p_d(t_k)‖ [m].
    pub max_position_error_m: f64,
    /// mean_k ‖p(θ_k) − p_d(t_k)‖ [m].
    pub mean_position_error_m: f64,
    /// max_k angle(R(θ_k)ᵀR_d(t_k)) [rad]; 0 is reported for position-only tasks as `null`.
    pub max_orientation_error_rad: Option<f64>,
    /// Smallest distance of any joint to a position limit over the plan [rad or m] (negative:
    /// a limit is violated); `null` when no joint has finite limits.
    pub min_joint_limit_margin: Option<f64>,
    /// Per joint max |θ̇| [rad/s].
    pub peak_joint_speed: Vec<f64>,
    /// max over joints of peak |θ̇| / velocity limit (≤ 1 means within limits).
    pub peak_speed_ratio: f64,
    /// Per joint max |τ| [N·m].
    pub peak_torque: Vec<f64>,
    /// max over joints of peak |τ| / effort limit (≤ 1 means within limits).
    pub peak_torque_ratio: f64,
    /// Positions, speeds and torques all within the model's limits.
    pub within_limits: bool,
    /// Per joint max |θ̈_k − θ̈_{k−1}| / (t_k − t_{k−1}) of the stored accelerations [rad/s³].
    pub peak_jerk: Vec<f64>,
    /// How the stored θ̇, θ̈ were made consistent with θ ([`crate::path::consistent`]); `null`
    /// for a trajectory evaluated outside [`Solved::finish`].
    pub rates: Option<RatesReport>,
    /// Wall-clock time spent planning [s].
    pub compute_time_s: f64,
}

/// What [`Plan::evaluate`] records about where a trajectory came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Label<'a> {
    /// The planner ("nr", "si-poe", …).
    pub method: &'a str,
    /// Joint names in chain order.
    pub joint_names: Vec<String>,
    /// Wall-clock time spent planning [s].
    pub compute_time_s: f64,
}

/// A joint trajectory with torques, desired and achieved tool poses, and metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The planner that produced it ("nr", "si-poe", …).
    pub method: String,
    /// Joint names in chain order.
    pub joint_names: Vec<String>,
    /// θ, θ̇, θ̈ at the sample times.
    pub trajectory: JointTrajectory,
    /// Inverse-dynamics torques τ_k = RNEA(θ_k, θ̇_k, θ̈_k) (Eq. 1.1), N × n row-major [N·m].
    pub tau: Vec<f64>,
    /// Desired tool poses T_sd(t_k).
    pub desired: Vec<Pose>,
    /// Tool poses reached, T_sb(θ_k).
    pub achieved: Vec<Pose>,
    /// Summary.
    pub metrics: PlanMetrics,
}

impl Plan {
    /// Evaluates a joint trajectory against its task: torques by RNEA in `env`, tool poses by FK,
    /// errors and limit checks; `label` names the method, the joints and the planning time.
    /// `orientation_tracked = false` reports no orientation error.
    pub fn evaluate(
        model: &Model,
        label: Label<'_>,
        trajectory: JointTrajectory,
        task: &[TaskSample],
        env: &Environment,
        orientation_tracked: bool,
    ) -> Result<Plan, poe_core::Error> {
        Plan::evaluate_at(model, label, trajectory, task, env, orientation_tracked).map_err(|f| f.error)
    }

    /// [`Plan::evaluate`], giving back the trajectory and the sample at which it failed.
    fn evaluate_at(
        model: &Model,
        label: Label<'_>,
        trajectory: JointTrajectory,
        task: &[TaskSample],
        env: &Environment,
        orientation_tracked: bool,
    ) -> Result<Plan, Box<EvaluateFailure>> {
        let Label { method, joint_names, compute_time_s } = label;
        let n = model.dof();
        let mut data = Data::new(model);
        let samples = trajectory.len();
        let mut tau = Vec::with_capacity(samples * n);
        let mut achieved = Vec::with_capacity(samples);
        let (mut max_p, mut sum_p, mut max_r) = (0.0f64, 0.0, 0.0f64);
        let mut peak_speed = vec![0.0f64; n];
        let mut peak_torque = vec![0.0f64; n];
        let mut margin: Option<f64> = None;
        let mut peak_jerk = vec![0.0f64; n];
        for k in 0..samples {
            let (q, qd, qdd) = (trajectory.q(k), trajectory.qd(k), trajectory.qdd(k));
            let torques = match model.rnea(&mut data, q, qd, qdd, env) {
                Ok(torques) => torques,
                Err(error) => return Err(Box::new(EvaluateFailure { sample: k, error, trajectory })),
            };
            tau.extend_from_slice(torques);
            let t = match model.fk_space(&mut data, q) {
                Ok(t) => t,
                Err(error) => return Err(Box::new(EvaluateFailure { sample: k, error, trajectory })),
            };
            let d = &task[k].pose;
            let ep = (t.translation - d.translation).norm();
            max_p = max_p.max(ep);
            sum_p += ep;
            max_r = max_r.max(rotation_error(&t.rotation, &d.rotation));
            achieved.push(t);
            if k > 0 {
                let dt = trajectory.t[k] - trajectory.t[k - 1];
                let before = trajectory.qdd(k - 1);
                for i in 0..n {
                    peak_jerk[i] = peak_jerk[i].max((qdd[i] - before[i]).abs() / dt);
                }
            }
            for i in 0..n {
                let lim = &model.joints()[i].limits;
                peak_speed[i] = peak_speed[i].max(qd[i].abs());
                peak_torque[i] = peak_torque[i].max(tau[k * n + i].abs());
                if lim.lower.is_finite() || lim.upper.is_finite() {
                    let m = (q[i] - lim.lower).min(lim.upper - q[i]);
                    margin = Some(margin.map_or(m, |x: f64| x.min(m)));
                }
            }
        }
        let ratio = |peaks: &[f64], limit: fn(&poe_core::JointLimits) -> f64| {
            peaks.iter().zip(model.joints()).map(|(p, j)| p / limit(&j.limits)).fold(0.0f64, f64::max)
        };
        let peak_speed_ratio = ratio(&peak_speed, |l| l.velocity);
        let peak_torque_ratio = ratio(&peak_torque, |l| l.effort);
        let metrics = PlanMetrics {
            samples,
            duration_s: trajectory.t.last().copied().unwrap_or(0.0) - trajectory.t.first().copied().unwrap_or(0.0),
            max_position_error_m: max_p,
            mean_position_error_m: if samples > 0 { sum_p / samples as f64 } else { 0.0 },
            max_orientation_error_rad: orientation_tracked.then_some(max_r),
            min_joint_limit_margin: margin,
            peak_joint_speed: peak_speed,
            peak_speed_ratio,
            peak_torque,
            peak_torque_ratio,
            within_limits: margin.is_none_or(|m| m >= 0.0) && peak_speed_ratio <= 1.0 && peak_torque_ratio <= 1.0,
            peak_jerk,
            rates: None,
            compute_time_s,
        };
        Ok(Plan {
            method: method.to_string(),
            joint_names,
            trajectory,
            tau,
            desired: task.iter().map(|s| s.pose).collect(),
            achieved,
            metrics,
        })
    }

    /// τ at sample k.
    pub fn tau(&self, k: usize) -> &[f64] {
        let n = self.trajectory.dof;
        &self.tau[k * n..(k + 1) * n]
    }
}

/// How a Cartesian task becomes joints by IK tracking: the options of
/// [`crate::planners::nr::plan_nr`] (and of the NR stage of [`crate::planners::csa::plan`]).
#[derive(Clone, Debug, Default)]
pub struct NrOptions {
    /// IK per sample and the continuity check between samples.
    pub tracking: TrackingOptions,
    /// `None`: exact rates θ̇ = J†V, θ̈ = d/dt(J†V). `Some(k)`: θ̇, θ̈ from a least-squares Bézier
    /// fit of order k of each θ_i(t) (§3.2.4, [`bezier_rates`]).
    pub bezier_order: Option<usize>,
}

/// A plan and what produced it.
#[derive(Clone, Debug, PartialEq)]
pub struct Finished {
    /// The evaluated plan.
    pub plan: Plan,
    /// MAAPE of the Bézier fit per joint (Eq. 3.20), with a Bézier order.
    pub bezier_maape: Option<Vec<f64>>,
    /// The desired tool states at the sample times.
    pub samples: Vec<TaskSample>,
}

/// Why [`crate::planners::nr::plan_nr`] or [`Solved::finish`] stopped. The messages do not say "planning failed":
/// callers prefix it (and name their own flag for [`FinishError::Bezier`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FinishError {
    /// The IK along the task failed (a sample not reached, a configuration jump, a singular
    /// Jacobian) or the start joints are invalid ([`TrackingError::Input`], bad input).
    #[error("{0}")]
    Tracking(TrackingError),
    /// The samples cannot support a Bézier fit of this order (bad input).
    #[error("Bézier order {order}: {source}")]
    Bezier { order: usize, source: BezierError },
    /// θ, θ̇ or θ̈ (`what`) is NaN or ±∞ at `sample`; `partial` holds the samples before it.
    #[error("{what} is not finite at sample {sample} (t = {t:.3} s); the path passes through a singularity")]
    NonFiniteRates { sample: usize, t: f64, what: &'static str, partial: Box<JointTrajectory> },
    /// RNEA or FK refused the trajectory.
    #[error("cannot evaluate the plan: {0}")]
    Evaluate(poe_core::Error),
    /// The inverse-dynamics torque is NaN or ±∞ at `sample`; `partial` holds the samples before it.
    #[error("the torque is not finite at sample {sample} (t = {t:.3} s)")]
    NonFiniteTorque { sample: usize, t: f64, partial: Box<JointTrajectory> },
}

impl FinishError {
    /// The trajectory up to (not including) the failing sample, when the failure is at a sample.
    pub fn partial(&self) -> Option<&JointTrajectory> {
        match self {
            FinishError::Tracking(e) => e.partial(),
            FinishError::NonFiniteRates { partial, .. } | FinishError::NonFiniteTorque { partial, .. } => Some(partial),
            FinishError::Bezier { .. } | FinishError::Evaluate(_) => None,
        }
    }

    /// Whether the input was wrong (invalid start joints, an unsupported Bézier order) rather
    /// than the task infeasible.
    pub fn is_input(&self) -> bool {
        matches!(self, FinishError::Tracking(TrackingError::Input(_)) | FinishError::Bezier { .. })
    }
}

/// A joint trajectory solved along a task (by IK per sample or another planner), before its
/// rates are final and it is evaluated.
#[derive(Clone, Debug, PartialEq)]
pub struct Solved {
    /// θ, θ̇, θ̈ at the sample times.
    pub trajectory: JointTrajectory,
    /// The desired tool states at the sample times.
    pub samples: Vec<TaskSample>,
    /// Whether the orientation was a goal (else no orientation error is reported).
    pub orientation_tracked: bool,
}

impl Solved {
    /// Replaces the rates by a Bézier fit of order `bezier_order` (if given), checks that θ, θ̇, θ̈
    /// are finite, evaluates the plan in `env` ([`Plan::evaluate`], labelled `method`) and checks
    /// that the torques are finite. The compute time reported is from `started` to the end of the
    /// rates.
    ///
    /// # Errors
    /// [`FinishError::Bezier`], [`FinishError::NonFiniteRates`], [`FinishError::Evaluate`],
    /// [`FinishError::NonFiniteTorque`].
    pub fn finish(
        self,
        model: &Model,
        method: &str,
        joint_names: Vec<String>,
        env: &Environment,
        bezier_order: Option<usize>,
        started: Instant,
    ) -> Result<Finished, FinishError> {
        let (trajectory, bezier_maape, rates) = match bezier_order {
            None if self.trajectory.len() >= 2 && first_non_finite_positions(&self.trajectory).is_none() => {
                let position_only = !self.orientation_tracked;
                match make_consistent(model, self.trajectory.clone(), position_only) {
                    Ok((t, report)) => (t, None, Some(report)),
                    Err(_) => (self.trajectory, None, None),
                }
            }
            None => (self.trajectory, None, None),
            Some(order) => {
                let (t, m) =
                    bezier_rates(&self.trajectory, order).map_err(|source| FinishError::Bezier { order, source })?;
                (t, Some(m), Some(bezier_report()))
            }
        };
        let compute_time_s = started.elapsed().as_secs_f64();
        if let Some((sample, what)) = first_non_finite(&trajectory, None) {
            let t = trajectory.t[sample];
            return Err(FinishError::NonFiniteRates {
                sample,
                t,
                what,
                partial: Box::new(prefix(&trajectory, sample)),
            });
        }
        // RNEA refuses a non-finite result (velocity products overflowing to ±∞): that is the
        // non-finite torque of its sample, with the samples before it.
        let mut plan = match Plan::evaluate_at(
            model,
            Label { method, joint_names, compute_time_s },
            trajectory,
            &self.samples,
            env,
            self.orientation_tracked,
        ) {
            Ok(plan) => plan,
            Err(f) if matches!(f.error, poe_core::Error::NonFiniteResult { .. }) => {
                let (sample, t) = (f.sample, f.trajectory.t[f.sample]);
                return Err(FinishError::NonFiniteTorque {
                    sample,
                    t,
                    partial: Box::new(prefix(&f.trajectory, sample)),
                });
            }
            Err(f) => return Err(FinishError::Evaluate(f.error)),
        };
        if let Some((sample, _)) = first_non_finite(&plan.trajectory, Some(&plan.tau)) {
            let t = plan.trajectory.t[sample];
            return Err(FinishError::NonFiniteTorque {
                sample,
                t,
                partial: Box::new(prefix(&plan.trajectory, sample)),
            });
        }
        plan.metrics.rates = rates;
        Ok(Finished { plan, bezier_maape, samples: self.samples })
    }
}

/// The NR stage that the NR and CSA planners share: [`track`] `task` (IK at every sample), then
/// [`Solved::finish`] labelled `method`, with the compute time from the start of the tracking.
///
/// # Errors
/// [`FinishError::Tracking`] when the IK fails at a sample, the configuration jumps, the Jacobian
/// is singular or the start joints are invalid; then as [`Solved::finish`].
pub fn track_task(
    model: &Model,
    method: &str,
    joint_names: Vec<String>,
    task: &Task,
    env: &Environment,
    opts: &NrOptions,
) -> Result<Finished, FinishError> {
    let started = Instant::now();
    let (trajectory, samples) = track(model, &task.trajectory, &task.times, &task.start_joints, &opts.tracking)
        .map_err(FinishError::Tracking)?;
    let orientation_tracked = task.trajectory.orientation.tracks_orientation();
    Solved { trajectory, samples, orientation_tracked }.finish(
        model,
        method,
        joint_names,
        env,
        opts.bezier_order,
        started,
    )
}

/// The first sample whose θ, θ̇ or θ̈ (or τ, if given, n per sample row-major) has a NaN or ±∞,
/// and which of them ("θ", "θ̇", "θ̈", "τ").
pub fn first_non_finite(traj: &JointTrajectory, tau: Option<&[f64]>) -> Option<(usize, &'static str)> {
    let bad = |xs: &[f64]| xs.iter().any(|x| !x.is_finite());
    let n = traj.dof;
    (0..traj.len()).find_map(|k| {
        if bad(traj.q(k)) {
            Some((k, "θ"))
        } else if bad(traj.qd(k)) {
            Some((k, "θ̇"))
        } else if bad(traj.qdd(k)) {
            Some((k, "θ̈"))
        } else if tau.is_some_and(|tau| bad(&tau[k * n..(k + 1) * n])) {
            Some((k, "τ"))
        } else {
            None
        }
    })
}

/// Whether some stored position is NaN or ±∞ (then no spline is fitted; the finiteness check
/// reports the sample).
fn first_non_finite_positions(traj: &JointTrajectory) -> Option<usize> {
    traj.q.iter().position(|x| !x.is_finite())
}

/// The first `k` samples of `traj`.
/// Why [`Plan::evaluate_at`] stopped: the sample, the error, and the trajectory it was given.
struct EvaluateFailure {
    sample: usize,
    error: poe_core::Error,
    trajectory: JointTrajectory,
}

fn prefix(traj: &JointTrajectory, k: usize) -> JointTrajectory {
    let mut out = JointTrajectory::new(traj.dof);
    for i in 0..k {
        out.push(traj.t[i], traj.q(i), traj.qd(i), traj.qdd(i));
    }
    out
}
