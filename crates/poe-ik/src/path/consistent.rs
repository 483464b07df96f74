//! The consistent-rates stage every plan ends with (issue #17, item 1): the θ̇ and θ̈ a plan
//! stores — and that a computed-torque controller tracks as θ̇_d, θ̈_d (Eq. 3.22) — are the
//! derivatives of the θ it stores.
//!
//! A method's own rates are exact derivatives of *its* motion: NR's θ̇ = J†V, θ̈ = d/dt(J†V)
//! (Eq. 3.18–3.19 differentiated) of the minimum-norm path, SI-PoE's task rates plus the
//! self-motion of its postures. They stop being the derivatives of the stored positions where
//! J is ill-conditioned — at the Sawyer's θ = 0, where the dissertation's closed-loop case
//! starts, J†V and its derivative are unbounded while the solved postures move smoothly — and
//! where the solved postures drift in the null space away from the minimum-norm path.
//!
//! So the stage fits a clamped cubic spline (C², [`crate::path::spline`]) through each stored
//! θ_i(t_k), with zero end slopes where the method starts or ends at rest (NR's J†·0 = 0) and
//! one-sided second-order differences of the positions otherwise ([`spline_rates`]), and
//! compares its derivatives with the method's rates. If they agree — the largest difference
//! below [`MISMATCH_TOLERANCE`] of the plan's peak |θ̇| (and of its peak |θ̈| for θ̈) — the method's
//! rates are kept (`source` "method"); otherwise the spline's are stored (`source` "spline"),
//! and the report says where the two differ most and where J is near-singular (its smallest
//! singular value below [`SINGULAR_SIGMA`]). Either way central differences of the stored θ
//! agree with the stored θ̇ to O(Δt²), and θ̈ is continuous in time.

use crate::path::joint::JointTrajectory;
use crate::path::spline::{CubicSpline, SplineError, end_slopes};
use nalgebra::{Matrix3, Matrix6, SymmetricEigen};
use poe_core::{Data, Model};
use serde::Serialize;

/// Largest difference between a method's rates and the stored positions' derivatives, relative
/// to the plan's peak, at which the method's rates are kept.
pub const MISMATCH_TOLERANCE: f64 = 1.0e-3;
/// Smallest singular value of the task Jacobian (rad and m rows) below which the report calls a
/// sample near-singular.
pub const SINGULAR_SIGMA: f64 = 1.0e-2;

/// A sample (and joint, 1-based) where a figure of the report is found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SampleAt {
    pub sample: usize,
    pub t: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint: Option<usize>,
}

/// How the stored θ̇, θ̈ were obtained, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RatesReport {
    /// "method" (the method's own rates, which agree with the positions' derivatives), "spline"
    /// (a clamped cubic spline through the stored positions) or "bezier" (the fitted Bézier
    /// curves are stored as positions and rates, §3.2.4).
    pub source: &'static str,
    /// max |θ̇_method − θ̇_spline| / peak |θ̇_spline| over samples and joints (before any
    /// replacement); `null` for "bezier".
    pub velocity_mismatch: Option<f64>,
    /// The same for θ̈.
    pub acceleration_mismatch: Option<f64>,
    /// Where the larger of the two is found.
    pub mismatch_at: Option<SampleAt>,
    /// The smallest singular value of the task Jacobian over the plan, and where.
    pub min_singular_value: Option<f64>,
    pub min_singular_value_at: Option<SampleAt>,
    /// Samples whose singular value is below [`SINGULAR_SIGMA`].
    pub near_singular_samples: usize,
    /// Where and why the method's rates were replaced (`null` when kept).
    pub note: Option<String>,
}

/// θ̇, θ̈ of a clamped cubic spline through every joint's stored positions (module docs); the
/// positions are unchanged. The end slopes are 0 at an end where the trajectory's own θ̇ is 0
/// for every joint (a method that starts or ends at rest, as NR's J†·0), else the slope at
/// the end of the parabola through the three end samples (a one-sided second-order difference).
///
/// # Errors
/// [`SplineError`] for fewer than 2 samples, non-increasing times or non-finite positions.
pub fn spline_rates(traj: &JointTrajectory) -> Result<JointTrajectory, SplineError> {
    let (n, len) = (traj.dof, traj.len());
    let mut out = traj.clone();
    if len < 2 {
        return Err(SplineError::TooFew(len));
    }
    let mut y = vec![0.0; len];
    for i in 0..n {
        for (k, v) in y.iter_mut().enumerate() {
            *v = traj.q[k * n + i];
        }
        // 0 at an end at rest, else the slope there of the parabola through the three end samples.
        let at_rest = |k: usize| traj.qd(k).iter().all(|v| *v == 0.0);
        let (d0, dn) = end_slopes(&traj.t, &y);
        let (d0, dn) = (if at_rest(0) { 0.0 } else { d0 }, if at_rest(len - 1) { 0.0 } else { dn });
        let s = CubicSpline::clamped(&traj.t, &y, d0, dn)?;
        for k in 0..len {
            out.qd[k * n + i] = s.velocity(k);
            out.qdd[k * n + i] = s.acceleration(k);
        }
    }
    Ok(out)
}

/// The smallest singular value of the task Jacobian at every sample (6 × n rows ω, v; 3 × n
/// point rows for a position-only task).
fn singular_values(model: &Model, traj: &JointTrajectory, position_only: bool) -> Vec<f64> {
    let n = traj.dof;
    let mut data = Data::new(model);
    (0..traj.len())
        .map(|k| {
            if model.jacobian_space(&mut data, traj.q(k)).is_err() {
                return f64::NAN;
            }
            if position_only {
                let p = data.tool_pose().translation;
                let mut g = Matrix3::zeros();
                for c in 0..n {
                    let col = data.point_jacobian_column(c, &p);
                    g += col * col.transpose();
                }
                SymmetricEigen::new(g).eigenvalues.min().max(0.0).sqrt()
            } else {
                let j = data.jacobian();
                let mut g = Matrix6::zeros();
                for c in 0..n {
                    let col = j.column(c);
                    g += col * col.transpose();
                }
                SymmetricEigen::new(g).eigenvalues.min().max(0.0).sqrt()
            }
        })
        .collect()
}

/// The trajectory with consistent rates, and the report (module docs). `traj` holds the
/// method's positions and rates; `position_only` selects the Jacobian rows of the report.
///
/// # Errors
/// [`SplineError`] as [`spline_rates`].
pub fn make_consistent(
    model: &Model,
    traj: JointTrajectory,
    position_only: bool,
) -> Result<(JointTrajectory, RatesReport), SplineError> {
    let (n, len) = (traj.dof, traj.len());
    let spline = spline_rates(&traj)?;
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (peak_v, peak_a) = (peak(&spline.qd), peak(&spline.qdd));
    let mut worst = (0.0f64, 0.0f64, None::<SampleAt>, 0.0f64);
    for k in 0..len {
        for i in 0..n {
            let dv = (traj.qd[k * n + i] - spline.qd[k * n + i]).abs() / peak_v.max(f64::MIN_POSITIVE);
            let da = (traj.qdd[k * n + i] - spline.qdd[k * n + i]).abs() / peak_a.max(f64::MIN_POSITIVE);
            // NaN (a method rate not finite) counts as the worst mismatch.
            let dv = if dv.is_nan() { f64::INFINITY } else { dv };
            let da = if da.is_nan() { f64::INFINITY } else { da };
            worst.0 = worst.0.max(dv);
            worst.1 = worst.1.max(da);
            if dv.max(da) > worst.3 {
                worst.3 = dv.max(da);
                worst.2 = Some(SampleAt { sample: k, t: traj.t[k], joint: Some(i + 1) });
            }
        }
    }
    let (vm, am, at, _) = worst;
    let sigmas = singular_values(model, &traj, position_only);
    let (mut smin, mut smin_at) = (None::<f64>, None);
    for (k, s) in sigmas.iter().enumerate() {
        if s.is_finite() && smin.is_none_or(|m| *s < m) {
            smin = Some(*s);
            smin_at = Some(SampleAt { sample: k, t: traj.t[k], joint: None });
        }
    }
    let singular: Vec<usize> = (0..len).filter(|&k| sigmas[k] < SINGULAR_SIGMA).collect();
    let keep = vm <= MISMATCH_TOLERANCE && am <= MISMATCH_TOLERANCE;
    let note = (!keep).then(|| {
        let pct = |x: f64| if x.is_finite() { format!("{:.3} %", 100.0 * x) } else { "∞".to_string() };
        let at_s = at.map_or(String::new(), |a| {
            format!(" (largest at sample {}, t = {:.3} s, joint {})", a.sample, a.t, a.joint.unwrap_or(0))
        });
        let why = if singular.is_empty() {
            format!(
                "J is well-conditioned throughout (smallest singular value {:.3}), so the solved postures \
                 move in the null space away from the minimum-norm path",
                smin.unwrap_or(f64::NAN)
            )
        } else {
            format!(
                "J is near-singular (smallest singular value below {SINGULAR_SIGMA}) at {} samples ({}), where \
                 J†V and its derivative are ill-conditioned",
                singular.len(),
                describe_runs(&singular, &traj.t)
            )
        };
        format!(
            "the method's rates differ from the derivatives of its positions by {} of the peak θ̇ and {} of the \
             peak θ̈{at_s}: {why}; θ̇ and θ̈ are those of a cubic spline through the positions",
            pct(vm),
            pct(am)
        )
    });
    let report = RatesReport {
        source: if keep { "method" } else { "spline" },
        velocity_mismatch: Some(vm),
        acceleration_mismatch: Some(am),
        mismatch_at: at,
        min_singular_value: smin,
        min_singular_value_at: smin_at,
        near_singular_samples: singular.len(),
        note,
    };
    Ok((if keep { traj } else { spline }, report))
}

/// The runs of consecutive samples in `ks` (sorted) as "t = 0.000–0.480 s, t = 6.900–7.030 s"
/// (a single sample as "t = 1.000 s"); after 4 runs, "and N more".
fn describe_runs(ks: &[usize], t: &[f64]) -> String {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for &k in ks {
        match runs.last_mut() {
            Some((_, end)) if *end + 1 == k => *end = k,
            _ => runs.push((k, k)),
        }
    }
    let mut parts: Vec<String> = runs
        .iter()
        .take(4)
        .map(|&(a, b)| if a == b { format!("t = {:.3} s", t[a]) } else { format!("t = {:.3}–{:.3} s", t[a], t[b]) })
        .collect();
    if runs.len() > 4 {
        parts.push(format!("and {} more", runs.len() - 4));
    }
    parts.join(", ")
}

/// The report of a plan whose positions and rates are fitted Bézier curves.
pub fn bezier_report() -> RatesReport {
    RatesReport {
        source: "bezier",
        velocity_mismatch: None,
        acceleration_mismatch: None,
        mismatch_at: None,
        min_singular_value: None,
        min_singular_value_at: None,
        near_singular_samples: 0,
        note: None,
    }
}
