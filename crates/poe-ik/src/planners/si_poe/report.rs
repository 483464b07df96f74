//! What a plan achieved: per-waypoint and whole-plan figures, and the post-processing that makes
//! the final trajectory (§5.3: moving average and finite differences in the faithful mode; task
//! rates plus self-motion in the default mode).

use super::options::Mode;
use super::planner::Planner;
use crate::collision::{Clearance, CollisionChecker, SelfClearance};
use crate::path::cartesian::TaskSample;
use crate::path::joint::JointTrajectory;
use crate::path::profiles::{finite_difference_rates, moving_average};
use crate::plan::Plan;
use poe_core::dls::{Cholesky, gram_of_rows};
use poe_core::so3::rotation_angle;
use poe_core::{Data, Environment, MAX_DOF, Model};

/// Where a clearance was measured: at sample `sample` (`fraction` 0) or on the joint-space
/// segment from `sample` to `sample + 1` at `fraction` ∈ (0, 1].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ClearanceAt {
    /// Signed distance between the link and the obstacle \[m\] (< 0: penetration).
    pub distance_m: f64,
    /// Sample index (start of the segment).
    pub sample: usize,
    /// Position along the segment to the next sample (0 = at the sample).
    pub fraction: f64,
    /// The geometry part ([`crate::collision::RobotGeometry::parts`] index).
    pub part: usize,
    /// The link (0 base, i after joint i).
    pub link: usize,
    /// The obstacle ([`crate::collision::Scene::obstacles`] index).
    pub obstacle: usize,
}

/// Where the smallest self-clearance was measured: at sample `sample` (`fraction` 0) or on the
/// segment to the next sample, and between which two parts (names: URDF link names).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SelfClearanceAt {
    /// Signed distance between the two parts \[m\] (< 0: they overlap).
    pub distance_m: f64,
    pub sample: usize,
    pub fraction: f64,
    /// The two parts ([`crate::collision::RobotGeometry::parts`] names) and their links.
    pub parts: [String; 2],
    pub links: [usize; 2],
}

impl SelfClearanceAt {
    /// From a query result at (sample, fraction) of a plan checked by `checker`.
    pub fn new(checker: &CollisionChecker, c: &SelfClearance, sample: usize, fraction: f64) -> SelfClearanceAt {
        SelfClearanceAt {
            distance_m: c.distance,
            sample,
            fraction,
            parts: [checker.part_name(c.part_a).to_string(), checker.part_name(c.part_b).to_string()],
            links: [c.link_a, c.link_b],
        }
    }
}

/// How a waypoint was solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The swarm's global best (faithful mode, or default mode without refinement).
    Swarm,
    /// The refined predictor converged; the swarm was skipped.
    WarmStart,
    /// Refinement of the swarm's `n`-th best answer (0 = GB).
    Refined(usize),
    /// All candidates failed inside the velocity box; refining the best of them without the box
    /// landed inside it after all.
    Recovered,
}

/// Per-waypoint diagnostics.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct WaypointReport {
    /// t_k \[s\].
    pub t: f64,
    /// Swarm updates (0 when the goal was met by the initial swarm or the swarm was skipped).
    pub iterations: usize,
    /// Fitness evaluations, swarm and warm start.
    pub evaluations: usize,
    /// f_GB of the swarm, or the fitness of the accepted warm start.
    pub fitness: f64,
    /// Refinement steps, summed over the candidates tried.
    pub refine_iterations: usize,
    /// How the posture was obtained.
    pub source: Source,
    /// Extra clearance that swept-check retries demanded at this waypoint \[m\].
    pub extra_clearance_m: f64,
    /// ‖p(θ_k) − p_d(t_k)‖ of the final trajectory \[m\].
    pub position_error_m: f64,
    /// angle(R(θ_k)ᵀR_d(t_k)) of the final trajectory \[rad\].
    pub orientation_error_rad: f64,
    /// Clearance of the real geometry at θ_k \[m\] (`None` without obstacles or parts).
    pub clearance_m: Option<f64>,
    /// Smallest clearance on the segment from θ_{k−1} to θ_k \[m\].
    pub swept_clearance_m: Option<f64>,
}

/// Below this self-clearance \[m\] the report resolves a segment's minimum exactly (to
/// max_travel/2); above it a segment is only shown to stay above it − max_travel/2
/// ([`crate::collision::CollisionChecker::swept_clearance_above`]'s floor). Resolving every
/// segment's minimum at any distance took 70 % of the Panda's SI-PoE plan (callgrind), for
/// figures no check uses; 5 cm is the obstacle push distance, far above any self margin.
const SELF_REPORT_FLOOR: f64 = 0.05;

/// What a plan achieved; see [`WaypointReport`] for the per-waypoint figures.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SiPoeReport {
    /// The mode that produced it.
    pub mode: Mode,
    /// The required clearance \[m\].
    pub margin_m: f64,
    /// Whether orientation was tracked (σ_R > 0 and an orientation law that tracks it).
    pub orientation_tracked: bool,
    /// One entry per solved waypoint.
    pub waypoints: Vec<WaypointReport>,
    /// max_k ‖p(θ_k) − p_d(t_k)‖ \[m\].
    pub max_position_error_m: f64,
    /// mean_k ‖p(θ_k) − p_d(t_k)‖ \[m\].
    pub mean_position_error_m: f64,
    /// max_k angle(R(θ_k)ᵀR_d(t_k)) \[rad\].
    pub max_orientation_error_rad: f64,
    /// max position error before the moving average (faithful mode) \[m\].
    pub unfiltered_max_position_error_m: Option<f64>,
    /// The smallest clearance of the real geometry over all samples and the segments between
    /// them, and where (`None` without obstacles).
    pub min_clearance: Option<ClearanceAt>,
    /// The smallest signed distance of a virtual point (Eq. 5.9) to an obstacle over the
    /// samples, the thesis's own measure \[m\].
    pub min_virtual_point_distance_m: Option<f64>,
    /// The required self-clearance \[m\] (`None`: self-collision was not avoided — switched off,
    /// the faithful mode, or no self pairs).
    pub self_margin_m: Option<f64>,
    /// The smallest self-clearance over all samples and the segments between them, and where
    /// (`None` without self pairs); measured whether or not it was avoided.
    pub min_self_clearance: Option<SelfClearanceAt>,
    /// max over steps and joints of (|θ_k − θ_{k−1}|/Δt) / velocity limit.
    pub max_step_speed_ratio: f64,
    /// (waypoint, joint) of that maximum.
    pub max_step_speed_at: Option<(usize, usize)>,
    /// Backtracking repairs used (default mode).
    pub backtracks: usize,
    /// What the smoothing stage did (default mode with `smoothing_window` > 0;
    /// [`super::SmoothingReport`]), `None` otherwise.
    pub smoothing: Option<super::SmoothingReport>,
    /// Swarm updates over all waypoints.
    pub total_iterations: usize,
    /// Fitness evaluations over all waypoints.
    pub total_evaluations: usize,
    /// Wall-clock planning time \[s\].
    pub compute_time_s: f64,
}

/// A planned joint trajectory with its task and report.
#[derive(Clone, Debug, PartialEq)]
pub struct SiPoePlan {
    /// θ, θ̇, θ̈ at the sample times.
    pub trajectory: JointTrajectory,
    /// The desired tool states at the sample times.
    pub samples: Vec<TaskSample>,
    /// Diagnostics.
    pub report: SiPoeReport,
}

impl SiPoePlan {
    /// The plan as a [`Plan`] (method "si-poe"): torques by RNEA in `env`, achieved poses,
    /// limit checks.
    ///
    /// # Errors
    /// From RNEA/FK on bad inputs (cannot happen for a plan of `model`).
    pub fn evaluate(&self, model: &Model, env: &Environment) -> Result<Plan, poe_core::Error> {
        let names = model.joints().iter().map(|j| j.name.as_str().to_string()).collect();
        Plan::evaluate(
            model,
            crate::plan::Label { method: "si-poe", joint_names: names, compute_time_s: self.report.compute_time_s },
            self.trajectory.clone(),
            &self.samples,
            env,
            self.report.orientation_tracked,
        )
    }
}

impl Planner<'_> {
    pub(super) fn report(&self, waypoints: Vec<WaypointReport>) -> SiPoeReport {
        let len = waypoints.len();
        let max_p = waypoints.iter().map(|w| w.position_error_m).fold(0.0, f64::max);
        let mean_p = if len > 0 { waypoints.iter().map(|w| w.position_error_m).sum::<f64>() / len as f64 } else { 0.0 };
        SiPoeReport {
            mode: self.opts.mode,
            margin_m: self.margin,
            orientation_tracked: self.orientation_tracked,
            max_position_error_m: max_p,
            mean_position_error_m: mean_p,
            max_orientation_error_rad: waypoints.iter().map(|w| w.orientation_error_rad).fold(0.0, f64::max),
            unfiltered_max_position_error_m: None,
            min_clearance: None,
            min_virtual_point_distance_m: None,
            self_margin_m: if self.opts.mode == Mode::Default { self.self_required(0) } else { None },
            min_self_clearance: None,
            max_step_speed_ratio: 0.0,
            max_step_speed_at: None,
            backtracks: 0,
            smoothing: None,
            total_iterations: waypoints.iter().map(|w| w.iterations).sum(),
            total_evaluations: waypoints.iter().map(|w| w.evaluations).sum(),
            compute_time_s: 0.0,
            waypoints,
        }
    }

    /// Errors, clearances (with `swept`: at every sample and on every segment, else only the
    /// `recorded` minimum) and step speeds of a finished (or partial) joint series; fills the
    /// per-waypoint errors and returns the report.
    pub(super) fn measure(
        &self,
        samples: &[TaskSample],
        q_all: &[f64],
        mut reports: Vec<WaypointReport>,
        swept: bool,
        recorded: Option<ClearanceAt>,
    ) -> SiPoeReport {
        let n = self.n;
        let len = reports.len();
        let mut data = self.pool.take();
        let mut min_vp = f64::INFINITY;
        let mut min_clear = recorded;
        let mut min_self: Option<SelfClearanceAt> = None;
        let mut note_self = |c: &SelfClearance, sample: usize, fraction: f64| {
            if min_self.as_ref().is_none_or(|m| c.distance < m.distance_m) {
                min_self = Some(SelfClearanceAt::new(self.checker, c, sample, fraction));
            }
        };
        let (mut ratio, mut at) = (0.0f64, None);
        for k in 0..len {
            let q = &q_all[k * n..(k + 1) * n];
            if self.model.fk_all(&mut data, q).is_err() {
                continue;
            }
            let t = *data.tool_pose();
            reports[k].position_error_m = (t.translation - samples[k].pose.translation).norm();
            reports[k].orientation_error_rad = rotation_angle(&t.rotation.tr_mul(&samples[k].pose.rotation));
            min_vp = min_vp.min(self.virtual_point_distance(&data));
            if swept {
                if let Some(c) = self.checker.clearance(&mut data, q) {
                    reports[k].clearance_m = Some(c.distance);
                    note_clearance(&mut min_clear, &c, k, 0.0);
                }
                if k > 0 {
                    let qp = &q_all[(k - 1) * n..k * n];
                    if let Some((c, frac)) = self.checker.swept_clearance(&mut data, qp, q, self.opts.max_travel) {
                        reports[k].swept_clearance_m = Some(c.distance);
                        note_clearance(&mut min_clear, &c, k - 1, frac);
                    }
                }
            }
            // Self pairs, at every sample and on every segment (both modes).
            if let Some(c) = self.checker.self_clearance(&mut data, q) {
                note_self(&c, k, 0.0);
            }
            if k > 0
                && let Some((c, frac)) = self.checker.swept_self_clearance_above(
                    &mut data,
                    &q_all[(k - 1) * n..k * n],
                    q,
                    self.opts.max_travel,
                    SELF_REPORT_FLOOR,
                )
            {
                note_self(&c, k - 1, frac);
            }
            if k > 0 {
                let dt = samples[k].t - samples[k - 1].t;
                for i in 0..n {
                    let r = (q[i] - q_all[(k - 1) * n + i]).abs() / dt / self.vmax[i];
                    if r > ratio {
                        ratio = r;
                        at = Some((k, i));
                    }
                }
            }
        }
        self.pool.give(data);
        let mut report = self.report(reports);
        report.min_clearance = min_clear;
        report.min_virtual_point_distance_m = min_vp.is_finite().then_some(min_vp);
        report.min_self_clearance = min_self;
        report.max_step_speed_ratio = ratio;
        report.max_step_speed_at = at;
        report
    }

    /// The faithful mode's post-processing: moving average, finite-difference rates, report.
    pub(super) fn finish_faithful(
        &self,
        samples: &[TaskSample],
        q_raw: &[f64],
        reports: Vec<WaypointReport>,
    ) -> SiPoePlan {
        let n = self.n;
        let len = reports.len();
        let unfiltered = reports.iter().map(|w| w.position_error_m).fold(0.0, f64::max);
        let q = moving_average(q_raw, n, self.filter_window);
        let t: Vec<f64> = samples[..len].iter().map(|s| s.t).collect();
        let (qd, qdd) = finite_difference_rates(&t, &q, n);
        let mut report = self.measure(samples, &q, reports, true, None);
        report.unfiltered_max_position_error_m = Some(unfiltered);
        SiPoePlan { trajectory: JointTrajectory { dof: n, t, q, qd, qdd }, samples: samples[..len].to_vec(), report }
    }

    /// The default mode's trajectory: task rates plus the self-motion of the finite
    /// differences; errors and speeds measured, clearances as recorded while solving.
    pub(super) fn finish_default(
        &self,
        samples: &[TaskSample],
        q_all: &[f64],
        rates: &[([f64; MAX_DOF], [f64; MAX_DOF])],
        reports: Vec<WaypointReport>,
        notes: &[[Option<ClearanceAt>; 2]],
    ) -> SiPoePlan {
        let mut min_clear = None;
        for c in notes.iter().flatten().flatten() {
            if min_clear.is_none_or(|m: ClearanceAt| c.distance_m < m.distance_m) {
                min_clear = Some(*c);
            }
        }
        let n = self.n;
        let len = reports.len();
        let t: Vec<f64> = samples[..len].iter().map(|s| s.t).collect();
        let (fd_qd, fd_qdd) = finite_difference_rates(&t, q_all, n);
        let mut qd = vec![0.0; len * n];
        let mut qdd = vec![0.0; len * n];
        let mut data = self.pool.take();
        for k in 0..len {
            let q = &q_all[k * n..(k + 1) * n];
            let (task_qd, task_qdd) = &rates[k];
            let proj = if len >= 3 { self.null_projector(&mut data, q) } else { None };
            for i in 0..n {
                let (mut a, mut b) = (task_qd[i], task_qdd[i]);
                if let Some(p) = &proj {
                    for j in 0..n {
                        a += p[i][j] * fd_qd[k * n + j];
                        b += p[i][j] * fd_qdd[k * n + j];
                    }
                }
                qd[k * n + i] = a;
                qdd[k * n + i] = b;
            }
        }
        self.pool.give(data);
        let report = self.measure(samples, q_all, reports, false, min_clear);
        SiPoePlan {
            trajectory: JointTrajectory { dof: n, t, q: q_all.to_vec(), qd, qdd },
            samples: samples[..len].to_vec(),
            report,
        }
    }

    /// 1 − J†J for the task rows at q (J† with the rate damping), row-major n × n.
    pub(super) fn null_projector(&self, data: &mut Data, q: &[f64]) -> Option<[[f64; MAX_DOF]; MAX_DOF]> {
        let n = self.n;
        self.model.jacobian_space(data, q).ok()?;
        let p = data.tool_pose().translation;
        let rows = if self.orientation_tracked { 6 } else { 3 };
        let mut j = [[0.0; MAX_DOF]; 6];
        let js = data.jacobian();
        for k in 0..n {
            if rows == 6 {
                for r in 0..6 {
                    j[r][k] = js[(r, k)];
                }
            } else {
                let pd = data.point_jacobian_column(k, &p);
                for r in 0..3 {
                    j[r][k] = pd[r];
                }
            }
        }
        let damping2 = self.opts.rate_damping * self.opts.rate_damping;
        let l = Cholesky::<6>::factor(&gram_of_rows(&j[..rows], rows, n), rows, damping2)?;
        // (J†J)_ik = Σ_r J_ri ((JJᵀ + λ²)⁻¹ J)_rk, one solve per column k.
        let mut out = [[0.0; MAX_DOF]; MAX_DOF];
        for k in 0..n {
            let mut col = [0.0; 6];
            for r in 0..rows {
                col[r] = j[r][k];
            }
            let y = l.solve(col);
            for i in 0..n {
                let identity = if i == k { 1.0 } else { 0.0 };
                out[i][k] = identity - (0..rows).map(|r| j[r][i] * y[r]).sum::<f64>();
            }
        }
        Some(out)
    }
}

/// Keeps the smaller of `min` and the clearance `c` measured at (sample, fraction).
pub(super) fn note_clearance(min: &mut Option<ClearanceAt>, c: &Clearance, sample: usize, fraction: f64) {
    if min.is_none_or(|m| c.distance < m.distance_m) {
        *min = Some(ClearanceAt {
            distance_m: c.distance,
            sample,
            fraction,
            part: c.part,
            link: c.link,
            obstacle: c.obstacle,
        });
    }
}
