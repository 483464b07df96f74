//! Joint-space profiles and post-processing of joint trajectories: the QPFJ finite-jerk profile
//! and its via-point sewing (Eq. 5.14–5.16, §5.3), the centred moving average and
//! finite-difference rates of §5.3, and joint rates by a Bézier fit of θ(t) (§3.2.4, Eq. 3.20).

// `!(x > 0.0)` is deliberate: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::path::joint::JointTrajectory;

/// A joint profile that cannot be built (bad via points or times).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ProfileError(pub String);

/// Centred moving average of a row-major N × `dof` series (§5.3): row k becomes the mean of
/// rows k − h ..= k + h with h = (window − 1)/2, the half-width shrunk to min(h, k, N − 1 − k)
/// near the ends so that the window stays centred (the first and last rows are kept, and a
/// constant or a uniformly sampled straight line passes unchanged). `window` ≤ 1 returns the
/// input; an even window acts as the next smaller odd one.
///
/// ```
/// let q = [0.0, 1.0, 2.0, 3.0, 10.0];
/// let f = poe_ik::path::profiles::moving_average(&q, 1, 3);
/// assert_eq!(f, vec![0.0, 1.0, 2.0, 5.0, 10.0]);
/// ```
pub fn moving_average(q: &[f64], dof: usize, window: usize) -> Vec<f64> {
    if dof == 0 || window <= 1 {
        return q.to_vec();
    }
    let len = q.len() / dof;
    let h = (window - 1) / 2;
    let mut out = vec![0.0; len * dof];
    for k in 0..len {
        let w = h.min(k).min(len - 1 - k);
        let inv = 1.0 / (2 * w + 1) as f64;
        for i in 0..dof {
            let s: f64 = (k - w..=k + w).map(|j| q[j * dof + i]).sum();
            out[k * dof + i] = s * inv;
        }
    }
    out
}

/// θ̇ and θ̈ of a row-major N × `dof` series sampled at `t` by finite differences: the
/// second-order central formulas for non-uniform steps inside (h₁ = t_k − t_{k−1},
/// h₂ = t_{k+1} − t_k), one-sided first differences at the ends, where θ̈ repeats its neighbour.
/// One sample gives zeros.
pub fn finite_difference_rates(t: &[f64], q: &[f64], dof: usize) -> (Vec<f64>, Vec<f64>) {
    let len = t.len();
    let mut qd = vec![0.0; len * dof];
    let mut qdd = vec![0.0; len * dof];
    if len < 2 {
        return (qd, qdd);
    }
    for k in 0..len {
        for i in 0..dof {
            let at = |j: usize| q[j * dof + i];
            if k == 0 {
                qd[i] = (at(1) - at(0)) / (t[1] - t[0]);
            } else if k == len - 1 {
                qd[k * dof + i] = (at(k) - at(k - 1)) / (t[k] - t[k - 1]);
            } else {
                let (h1, h2) = (t[k] - t[k - 1], t[k + 1] - t[k]);
                qd[k * dof + i] = -h2 / (h1 * (h1 + h2)) * at(k - 1)
                    + (h2 - h1) / (h1 * h2) * at(k)
                    + h1 / (h2 * (h1 + h2)) * at(k + 1);
                qdd[k * dof + i] =
                    2.0 * (at(k - 1) / (h1 * (h1 + h2)) - at(k) / (h1 * h2) + at(k + 1) / (h2 * (h1 + h2)));
            }
        }
    }
    if len >= 3 {
        for i in 0..dof {
            qdd[i] = qdd[dof + i];
            qdd[(len - 1) * dof + i] = qdd[(len - 2) * dof + i];
        }
    }
    (qd, qdd)
}

/// The QPFJ joint profile (Eq. 5.14–5.16) at time t ∈ [0, t_end] from `start` to `end`:
/// θ(t) = θ_start + (θ_end − θ_start)·s(τ), θ̇ = (θ_end − θ_start)·ṡ, θ̈ = (θ_end − θ_start)·s̈,
/// s = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/t_end (the thesis prints θ_start = 0). Rest to rest with zero
/// acceleration at both ends: finite jerk. t outside [0, t_end] is clamped (at rest).
///
/// ```
/// use approx::assert_relative_eq;
/// let (q, qd, qdd) = poe_ik::path::profiles::qpfj(&[0.0], &[2.0], 4.0, 2.0);
/// assert_relative_eq!(q[0], 1.0, epsilon = 1e-12);
/// assert_relative_eq!(qd[0], 2.0 * 30.0 * 0.0625 / 4.0, epsilon = 1e-12); // 30τ²(1−τ)²/t_end
/// assert_relative_eq!(qdd[0], 0.0, epsilon = 1e-12);
/// ```
pub fn qpfj(start: &[f64], end: &[f64], t_end: f64, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let sc = crate::path::time_scaling::TimeScaling::Quintic.eval(t, t_end);
    let d = start.iter().zip(end).map(|(a, b)| b - a);
    (
        start.iter().zip(end).map(|(a, b)| a + (b - a) * sc.s).collect(),
        d.clone().map(|x| x * sc.sd).collect(),
        d.map(|x| x * sc.sdd).collect(),
    )
}

/// The QPFJ profile of [`qpfj`] sampled at `times`, starting at `times[0]` and lasting until
/// the last time.
pub fn qpfj_trajectory(start: &[f64], end: &[f64], times: &[f64]) -> JointTrajectory {
    let mut out = JointTrajectory::new(start.len());
    let (t0, t1) = (times.first().copied().unwrap_or(0.0), times.last().copied().unwrap_or(0.0));
    for &t in times {
        let (q, qd, qdd) = qpfj(start, end, t1 - t0, t - t0);
        out.push(t, &q, &qd, &qdd);
    }
    out
}

/// How [`qpfj_sew`] joins its quintic pieces at the via points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sewing {
    /// Each piece is the rest-to-rest QPFJ of Eq. 5.14–5.16 between two via points: the arm
    /// stops at every via point (θ̇ = θ̈ = 0 there), C² and finite-jerk throughout.
    RestToRest,
    /// Each piece is the quintic with the positions, velocities and accelerations of the
    /// SI-PoE trajectory at its two via points (quintic Hermite): C² at the via points, no
    /// stops, finite jerk; the pieces follow the SI-PoE trajectory much more closely.
    #[default]
    Matched,
}

/// "Sews" a finite-jerk joint trajectory through via points of an SI-PoE joint trajectory
/// (§5.3: "use several via-points on the SI-PoE joint position trajectory and sew the trajectory
/// from the finite-jerk profile piece-by-piece"). `via` are sample indices of `traj` (the first
/// and last sample are added if missing); between consecutive via points a and b the result is
/// the quintic of `sewing`, sampled at `traj.t[a..=b]`. With [`Sewing::Matched`] a piece is
/// θ(τ) = θ_a + V_aτ + ½A_aτ² + c₃τ³ + c₄τ⁴ + c₅τ⁵, τ = (t − t_a)/T, V = θ̇T, A = θ̈T²,
/// c₃ = 10D − 4E + F/2, c₄ = −15D + 7E − F, c₅ = 6D − 3E + F/2 with D = θ_b − θ_a − V_a − A_a/2,
/// E = V_b − V_a − A_a, F = A_b − A_a.
///
/// # Errors
/// [`ProfileError`] for a via index beyond the trajectory, or times that do not increase.
pub fn qpfj_sew(traj: &JointTrajectory, via: &[usize], sewing: Sewing) -> Result<JointTrajectory, ProfileError> {
    let n = traj.dof;
    let len = traj.len();
    let mut out = JointTrajectory::new(n);
    if len == 0 {
        return Ok(out);
    }
    if let Some(v) = via.iter().find(|&&v| v >= len) {
        return Err(ProfileError(format!("via point {v} is beyond the last sample {}", len - 1)));
    }
    let mut pts: Vec<usize> = via.to_vec();
    pts.push(0);
    pts.push(len - 1);
    pts.sort_unstable();
    pts.dedup();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    if pts.len() == 1 {
        out.push(traj.t[0], traj.q(0), &qd, &qdd);
        return Ok(out);
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let big_t = traj.t[b] - traj.t[a];
        if !(big_t > 0.0) {
            return Err(ProfileError(format!("times must increase between samples {a} and {b}")));
        }
        let first = if a == 0 { a } else { a + 1 };
        for k in first..=b {
            let tau = (traj.t[k] - traj.t[a]) / big_t;
            for i in 0..n {
                let (pa, pb) = (traj.q(a)[i], traj.q(b)[i]);
                let (va, vb, aa, ab) = match sewing {
                    Sewing::RestToRest => (0.0, 0.0, 0.0, 0.0),
                    Sewing::Matched => (
                        traj.qd(a)[i] * big_t,
                        traj.qd(b)[i] * big_t,
                        traj.qdd(a)[i] * big_t * big_t,
                        traj.qdd(b)[i] * big_t * big_t,
                    ),
                };
                let d = pb - pa - va - 0.5 * aa;
                let e = vb - va - aa;
                let f = ab - aa;
                let (c3, c4, c5) = (10.0 * d - 4.0 * e + 0.5 * f, -15.0 * d + 7.0 * e - f, 6.0 * d - 3.0 * e + 0.5 * f);
                let (t2, t3) = (tau * tau, tau * tau * tau);
                q[i] = pa + va * tau + 0.5 * aa * t2 + c3 * t3 + c4 * t3 * tau + c5 * t3 * t2;
                qd[i] = (va + aa * tau + 3.0 * c3 * t2 + 4.0 * c4 * t3 + 5.0 * c5 * t3 * tau) / big_t;
                qdd[i] = (aa + 6.0 * c3 * tau + 12.0 * c4 * t2 + 20.0 * c5 * t3) / (big_t * big_t);
            }
            out.push(traj.t[k], &q, &qd, &qdd);
        }
    }
    Ok(out)
}

/// Joint rates by the dissertation's method (§3.2.4): each joint's θ_i(t) is fitted by a
/// least-squares Bézier curve of `order` in u = t/t_f (Pastva 1998), and θ̇, θ̈ are the curve's
/// derivatives (chain rule 1/t_f, 1/t_f²). The fitted curves also become the positions, so that
/// the stored θ̇, θ̈ are the derivatives of the stored θ (issue #17; the dissertation kept the IK
/// solutions, whose rates the fit only approximates). Returns the fitted trajectory and the
/// MAAPE of the fit to the IK solutions per joint (Eq. 3.20, over samples k = 1..N as in
/// Eq. 3.21, i.e. leaving out t₀).
pub fn bezier_rates(
    traj: &JointTrajectory,
    order: usize,
) -> Result<(JointTrajectory, Vec<f64>), crate::path::bezier::BezierError> {
    use crate::path::bezier::{Bezier, maape};
    let n = traj.dof;
    let len = traj.len();
    let (t0, tf) = (traj.t.first().copied().unwrap_or(0.0), traj.t.last().copied().unwrap_or(0.0));
    let duration = tf - t0;
    let params: Vec<f64> = traj.t.iter().map(|t| if duration > 0.0 { (t - t0) / duration } else { 0.0 }).collect();
    let mut out = traj.clone();
    let mut errors = Vec::with_capacity(n);
    for i in 0..n {
        let samples: Vec<[f64; 1]> = (0..len).map(|k| [traj.q(k)[i]]).collect();
        let curve = Bezier::fit(&params, &samples, order)?;
        let fitted: Vec<f64> = params.iter().map(|&u| curve.eval(u)[0]).collect();
        let actual: Vec<f64> = (0..len).map(|k| traj.q(k)[i]).collect();
        errors.push(maape(&actual[1.min(len)..], &fitted[1.min(len)..])?);
        for k in 0..len {
            let (_, v, a) = curve.time_derivatives(params[k], duration);
            out.q[k * n + i] = fitted[k];
            out.qd[k * n + i] = v[0];
            out.qdd[k * n + i] = a[0];
        }
    }
    Ok((out, errors))
}
