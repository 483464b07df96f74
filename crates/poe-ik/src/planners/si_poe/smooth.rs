//! The smoothing stage of the default mode (issue #17 item 2): the solved postures become a
//! trajectory with continuous accelerations and a bounded, reported jerk — the point of the
//! dissertation's finite-jerk time scaling (§3.2.1, Eq. 3.10) and of QPFJ (§5.3), which the
//! per-waypoint swarm and refinement do not give: each posture is solved on its own, so the
//! self-motion that steers round an obstacle turns in a few samples, and second differences of
//! the postures (the accelerations) are jagged.
//!
//! For a window w (the option `smoothing_window`, halved up to [`HALVINGS`] times when a check
//! fails):
//! 1. every joint's θ_i(t_k) is smoothed by [`smooth_jerk`] (third-difference penalty, time
//!    scale w, the first and last [`HOLD`] postures held, so the plan starts and ends as solved);
//! 2. each smoothed posture (the held ones too) is projected back onto the task by
//!    Newton–Raphson from itself
//!    ([`crate::ik::ik`], no restarts, joint limits kept) to [`PROJECTION_TOLERANCE`] in
//!    position (and orientation when tracked): min-norm steps lie in the row space of J, so the
//!    smoothed self-motion is kept and the tool is back on the path (the stated tool-position
//!    tolerance of the fit);
//! 3. the result is checked as the planner checks a waypoint: at every sample and on every
//!    segment (swept) the clearance must exceed the margin by max_travel/2, and the
//!    self-clearance the self margin when self-collision is avoided, the joint steps within the
//!    velocity limits when they are enforced;
//! 4. θ̇, θ̈ are a clamped cubic spline's through the projected postures
//!    ([`crate::path::consistent::spline_rates`]: at rest at an end where the solved plan is), so
//!    the stored rates are the derivatives of the stored positions.
//!
//! The first window that passes is used; if none does, the plan keeps its solved postures and
//! rates, and the report says why each window was rejected.

use super::planner::Planner;
use super::report::{SiPoePlan, SiPoeReport};
use crate::ik::{IkOptions, IkTask, ik};
use crate::path::consistent::spline_rates;
use crate::path::joint::JointTrajectory;
use crate::path::spline::smooth_jerk;

/// Tool tolerance the smoothed postures are projected back to [m and rad].
pub const PROJECTION_TOLERANCE: f64 = 1.0e-9;
/// Samples held at each end by the smoother (before the projection): the start and end postures
/// and, to O(Δt), their rates and accelerations.
pub const HOLD: usize = 3;
/// How many times a rejected window is halved before the stage gives up.
pub const HALVINGS: usize = 3;

/// A window the stage tried and did not use.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RejectedWindow {
    /// The window [s].
    pub window_s: f64,
    /// Why: the check that failed, with its sample.
    pub reason: String,
}

/// What the smoothing stage did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SmoothingReport {
    /// The window used [s]; `null` when no window passed the checks (the solved postures kept).
    pub window_s: Option<f64>,
    /// The windows rejected before it, largest first.
    pub rejected: Vec<RejectedWindow>,
    /// Peak |θ⃛| over joints and samples before the stage: finite differences of the θ̈ the
    /// solved postures had (task rates plus self-motion) [rad/s³].
    pub peak_jerk_before: f64,
    /// Peak |θ⃛| of the trajectory stored (the spline's jerk, constant between samples) [rad/s³].
    pub peak_jerk: f64,
    /// Largest change of a joint position by the stage [rad or m].
    pub max_adjustment: f64,
    /// The largest tool position error after projection [m].
    pub max_position_error_m: f64,
}

impl Planner<'_> {
    /// The plan with smoothed postures and consistent rates and its re-measured report, or the
    /// plan unchanged, its report saying why (module docs). Off (`smoothing_window` 0) or with
    /// fewer than 2·HOLD + 3 samples the plan is returned as is, without a smoothing report.
    pub(super) fn smooth(&self, plan: SiPoePlan) -> SiPoePlan {
        let raw = &plan.trajectory;
        let len = raw.len();
        let window = self.opts.smoothing_window;
        if window <= 0.0 || len < 2 * HOLD + 3 || plan.samples.len() != len {
            return plan;
        }
        let before = raw.peak_jerk();
        let mut smoothing = SmoothingReport {
            window_s: None,
            rejected: Vec::new(),
            peak_jerk_before: before,
            peak_jerk: before,
            max_adjustment: 0.0,
            max_position_error_m: plan.report.max_position_error_m,
        };
        let h = (raw.t[len - 1] - raw.t[0]) / (len - 1) as f64;
        let uneven = (1..len).find(|&k| ((raw.t[k] - raw.t[k - 1]) - h).abs() > 1e-9 * h.max(1.0));
        if let Some(k) = uneven {
            smoothing.rejected.push(RejectedWindow {
                window_s: window,
                reason: format!("the samples are not evenly spaced (step {} s at sample {k})", raw.t[k] - raw.t[k - 1]),
            });
        } else {
            let mut w = window;
            for _ in 0..=HALVINGS {
                match self.try_window(&plan, h, w) {
                    Ok((trajectory, mut report, adjustment)) => {
                        smoothing.window_s = Some(w);
                        smoothing.peak_jerk = trajectory.peak_jerk();
                        smoothing.max_adjustment = adjustment;
                        smoothing.max_position_error_m = report.max_position_error_m;
                        report.smoothing = Some(smoothing);
                        report.backtracks = plan.report.backtracks;
                        return SiPoePlan { trajectory, samples: plan.samples, report };
                    }
                    Err(reason) => smoothing.rejected.push(RejectedWindow { window_s: w, reason }),
                }
                w *= 0.5;
            }
        }
        let mut plan = plan;
        plan.report.smoothing = Some(smoothing);
        plan
    }

    /// Steps 1–4 of the module docs for one window; `Err` names the check that failed.
    fn try_window(&self, plan: &SiPoePlan, h: f64, window: f64) -> Result<(JointTrajectory, SiPoeReport, f64), String> {
        let (raw, samples) = (&plan.trajectory, &plan.samples[..]);
        let (n, len) = (self.n, raw.len());
        let mut q = vec![0.0; len * n];
        let mut y = vec![0.0; len];
        for i in 0..n {
            for (k, v) in y.iter_mut().enumerate() {
                *v = raw.q[k * n + i];
            }
            for (k, z) in smooth_jerk(&y, h, window, HOLD).into_iter().enumerate() {
                q[k * n + i] = z;
            }
        }
        let opts = IkOptions {
            eps_v: PROJECTION_TOLERANCE,
            eps_omega: PROJECTION_TOLERANCE,
            restarts: 0,
            max_iterations: 50,
            task: if self.orientation_tracked { IkTask::Full } else { IkTask::PositionOnly },
            ..IkOptions::default()
        };
        let mut data = self.pool.take();
        let mut adjustment = 0.0f64;
        // Every posture goes back onto the task, the held ones too: the solved postures are on
        // it only to the refinement's 0.1 mm, whose jitter a spline would differentiate.
        for k in 0..len {
            let seed = q[k * n..(k + 1) * n].to_vec();
            let sol = ik(self.model, &mut data, &samples[k].pose, &seed, &opts);
            match sol {
                Ok(s) => q[k * n..(k + 1) * n].copy_from_slice(&s.joints),
                Err(e) => {
                    self.pool.give(data);
                    return Err(format!(
                        "sample {k} (t = {:.3} s): the smoothed posture does not project back onto the path ({e})",
                        samples[k].t
                    ));
                }
            }
            for i in 0..n {
                adjustment = adjustment.max((q[k * n + i] - raw.q[k * n + i]).abs());
            }
        }
        self.pool.give(data);
        let report = self.measure(samples, &q, plan.report.waypoints.clone(), true, None);
        let o = self.opts;
        if let Some(c) = &report.min_clearance
            && c.distance_m - 0.5 * o.max_travel < self.margin
        {
            return Err(format!(
                "clearance {:.4} m at sample {} (+{:.2} of the segment) is below the margin {} m + max_travel/2",
                c.distance_m, c.sample, c.fraction, self.margin
            ));
        }
        if self.self_required(0).is_some()
            && let Some(c) = &report.min_self_clearance
            && c.distance_m - 0.5 * o.max_travel < o.self_margin
        {
            return Err(format!(
                "self-clearance {:.4} m ({} – {}) at sample {} is below the self margin {} m + max_travel/2",
                c.distance_m, c.parts[0], c.parts[1], c.sample, o.self_margin
            ));
        }
        if o.velocity_limits && report.max_step_speed_ratio > 1.0 {
            let (k, i) = report.max_step_speed_at.unwrap_or((0, 0));
            return Err(format!(
                "joint {} steps at {:.3} of its velocity limit into sample {k}",
                i + 1,
                report.max_step_speed_ratio
            ));
        }
        let traj = JointTrajectory { dof: n, t: raw.t.clone(), q, qd: raw.qd.clone(), qdd: raw.qdd.clone() };
        let traj = spline_rates(&traj).map_err(|e| format!("no spline through the smoothed postures: {e}"))?;
        Ok((traj, report, adjustment))
    }
}
