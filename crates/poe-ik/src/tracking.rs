//! IK along a sampled SE(3) trajectory, with exact joint rates (§3.2.3–3.2.4, made exact).
//!
//! Each sample's pose is solved by Newton–Raphson (Eq. 3.18–3.19) warm-started from the previous
//! solution advanced by its rate (θ_k + Δt θ̇_k), without restarts, so the arm follows one
//! continuous branch of the redundant IK. A step in which any joint moves by more than
//! [`TrackingOptions::max_joint_step`] is refused as a configuration jump, naming the sample.
//! Joint velocities and accelerations come from the task's exact twist and its derivative:
//! θ̇ = J_s†V_s (J† = Jᵀ(JJᵀ)⁻¹, the minimum-norm pseudo-inverse) and θ̈ = d/dt(J_s†V_s)
//! = J_s†(V̇_s − J̇_sθ̇) + (1 − J_s†J_s)J̇_sᵀ(J_sJ_sᵀ)⁻¹V_s, so that θ̈ is the true derivative of θ̇
//! (position-only tasks use the 3×n point Jacobian J_p = J_v − [p]J_ω with ṗ and p̈).

use crate::ik::{IkError, IkOptions, IkTask, ik};
use crate::trajectory::{CartesianTrajectory, TaskSample};
use nalgebra::{Matrix3, SMatrix, Vector3};
use poe_core::{Data, MAX_DOF, Model};

/// Options of [`track`].
#[derive(Clone, Debug)]
pub struct TrackingOptions {
    /// IK options per sample; `restarts` is forced to 0 (a restart would jump branches).
    pub ik: IkOptions,
    /// Largest change of any joint between consecutive samples [rad or m]. Default 0.25.
    pub max_joint_step: f64,
    /// Damping λ of the pseudo-inverse used for the rates, J† = Jᵀ(JJᵀ + λ²1)⁻¹. The default
    /// 1e-6 changes well-conditioned rates by a relative λ²/σ_min² (≈1e-12 at σ_min = 1e-3) and
    /// keeps the rates finite at an exactly singular posture such as the Sawyer's θ = 0, where
    /// the task twist is zero anyway at a rest-to-rest start; 0 gives the exact minimum-norm
    /// inverse and reports a singular JJᵀ as an error.
    pub rate_damping: f64,
}

impl Default for TrackingOptions {
    fn default() -> Self {
        TrackingOptions { ik: IkOptions::default(), max_joint_step: 0.25, rate_damping: 1e-6 }
    }
}

/// A joint trajectory: N samples of n joints, stored row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTrajectory {
    /// Joints per sample.
    pub dof: usize,
    /// Sample times [s].
    pub t: Vec<f64>,
    /// Positions, N × n row-major [rad, m].
    pub q: Vec<f64>,
    /// Velocities, N × n.
    pub qd: Vec<f64>,
    /// Accelerations, N × n.
    pub qdd: Vec<f64>,
}

impl JointTrajectory {
    /// An empty trajectory for `dof` joints.
    pub fn new(dof: usize) -> Self {
        JointTrajectory { dof, t: Vec::new(), q: Vec::new(), qd: Vec::new(), qdd: Vec::new() }
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// θ at sample k.
    pub fn q(&self, k: usize) -> &[f64] {
        &self.q[k * self.dof..(k + 1) * self.dof]
    }
    /// θ̇ at sample k.
    pub fn qd(&self, k: usize) -> &[f64] {
        &self.qd[k * self.dof..(k + 1) * self.dof]
    }
    /// θ̈ at sample k.
    pub fn qdd(&self, k: usize) -> &[f64] {
        &self.qdd[k * self.dof..(k + 1) * self.dof]
    }
    /// Appends a sample.
    pub fn push(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        self.t.push(t);
        self.q.extend_from_slice(q);
        self.qd.extend_from_slice(qd);
        self.qdd.extend_from_slice(qdd);
    }
}

/// Why tracking stopped. The partial trajectory up to the failing sample is kept.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrackingError {
    /// IK did not converge at sample `step` (time `t`).
    #[error("IK failed at sample {step} (t = {t:.3} s): {source}")]
    Ik { step: usize, t: f64, source: IkError, partial: Box<JointTrajectory> },
    /// The solution jumped: joint `joint` moved by `delta` between samples `step − 1` and `step`.
    #[error(
        "configuration jump at sample {step} (t = {t:.3} s): joint {} moved {delta:.4} (limit {limit}) between samples",
        joint + 1
    )]
    Jump { step: usize, t: f64, joint: usize, delta: f64, limit: f64, partial: Box<JointTrajectory> },
    /// JJᵀ is singular at sample `step`: the rates are undefined there.
    #[error(
        "singular Jacobian at sample {step} (t = {t:.3} s): joint rates are undefined; move the path away from the singularity or set rate damping"
    )]
    Singular { step: usize, t: f64, partial: Box<JointTrajectory> },
    /// The start joints are not valid for the model.
    #[error("start joints: {0}")]
    Input(poe_core::Error),
}

impl TrackingError {
    /// The trajectory solved before the failure.
    pub fn partial(&self) -> Option<&JointTrajectory> {
        match self {
            TrackingError::Ik { partial, .. }
            | TrackingError::Jump { partial, .. }
            | TrackingError::Singular { partial, .. } => Some(partial),
            TrackingError::Input(_) => None,
        }
    }
}

/// Minimum-norm solution of A x = b for a full-row-rank A (r × n, r = 3 or 6):
/// x = Aᵀy with y = (AAᵀ + λ²1)⁻¹b. Returns (x, y).
fn pinv_solve<const R: usize>(
    a: &SMatrix<f64, R, MAX_DOF>,
    b: &SMatrix<f64, R, 1>,
    n: usize,
    damping: f64,
) -> Option<([f64; MAX_DOF], SMatrix<f64, R, 1>)> {
    let mut aat = SMatrix::<f64, R, R>::zeros();
    for i in 0..R {
        for j in 0..R {
            aat[(i, j)] = (0..n).map(|k| a[(i, k)] * a[(j, k)]).sum();
        }
        aat[(i, i)] += damping * damping;
    }
    let y = aat.cholesky()?.solve(b);
    let mut x = [0.0; MAX_DOF];
    for k in 0..n {
        x[k] = (0..R).map(|i| a[(i, k)] * y[i]).sum();
    }
    Some((x, y))
}

/// θ̇ = J†V and θ̈ = d/dt(J†V) for task rows J (r × n) with derivative J̇, task rate `v` and its
/// derivative `v_dot`. Differentiating J† = Jᵀ(JJᵀ + λ²)⁻¹ gives
/// θ̈ = J†(V̇ − J̇θ̇) + (1 − J†J) J̇ᵀy with y = (JJᵀ + λ²)⁻¹V: the minimum-norm acceleration plus
/// the null-space term that keeps θ̈ the true derivative of the minimum-norm rate (without it a
/// redundant arm's θ̈ disagrees with the differenced θ̇).
fn min_norm_rates<const R: usize>(
    j: &SMatrix<f64, R, MAX_DOF>,
    jd: &SMatrix<f64, R, MAX_DOF>,
    v: &SMatrix<f64, R, 1>,
    v_dot: &SMatrix<f64, R, 1>,
    n: usize,
    damping: f64,
) -> Option<([f64; MAX_DOF], [f64; MAX_DOF])> {
    let (qd, y) = pinv_solve(j, v, n, damping)?;
    let mut bias = SMatrix::<f64, R, 1>::zeros();
    for k in 0..n {
        bias += jd.column(k) * qd[k];
    }
    let (mut qdd, _) = pinv_solve(j, &(v_dot - bias), n, damping)?;
    // z = J̇ᵀy; add z − J†(J z).
    let mut z = [0.0; MAX_DOF];
    for k in 0..n {
        z[k] = (0..R).map(|i| jd[(i, k)] * y[i]).sum();
    }
    let mut jz = SMatrix::<f64, R, 1>::zeros();
    for k in 0..n {
        jz += j.column(k) * z[k];
    }
    let (proj, _) = pinv_solve(j, &jz, n, damping)?;
    for k in 0..n {
        qdd[k] += z[k] - proj[k];
    }
    Some((qd, qdd))
}

/// θ̇ and θ̈ at `q` for the task sample (exact, through J† and J̇); `None` when JJᵀ is singular.
pub fn joint_rates(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    sample: &TaskSample,
    position_only: bool,
    damping: f64,
) -> Option<([f64; MAX_DOF], [f64; MAX_DOF])> {
    let n = model.dof();
    model.jacobian_space(data, q).ok()?;
    let j = data.jacobian().into_owned();
    let p = data.tool_pose().translation;
    if position_only {
        // Point Jacobian of the tool origin p: J_p = J_v − [p] J_ω (ṗ = v_s + ω_s × p).
        let mut jp = SMatrix::<f64, 3, MAX_DOF>::zeros();
        for k in 0..n {
            let w = Vector3::new(j[(0, k)], j[(1, k)], j[(2, k)]);
            let v = Vector3::new(j[(3, k)], j[(4, k)], j[(5, k)]);
            jp.set_column(k, &(v + w.cross(&p)));
        }
        // J̇_p needs θ̇ (through ṗ and J̇), which needs J_p only: solve the rate first.
        let (qd, _) = pinv_solve(&jp, &sample.p_dot, n, damping)?;
        model.jacobian_dot_space(data, q, &qd[..n]).ok()?;
        let jd = data.jacobian_dot().into_owned();
        let p_dot: Vector3<f64> = (0..n).map(|k| jp.column(k) * qd[k]).sum();
        // d/dt (v_k + ω_k × p) = v̇_k + ω̇_k × p + ω_k × ṗ.
        let mut jpd = SMatrix::<f64, 3, MAX_DOF>::zeros();
        for k in 0..n {
            let w = Vector3::new(j[(0, k)], j[(1, k)], j[(2, k)]);
            let wd = Vector3::new(jd[(0, k)], jd[(1, k)], jd[(2, k)]);
            let vd = Vector3::new(jd[(3, k)], jd[(4, k)], jd[(5, k)]);
            jpd.set_column(k, &(vd + wd.cross(&p) + w.cross(&p_dot)));
        }
        return min_norm_rates(&jp, &jpd, &sample.p_dot, &sample.p_ddot, n, damping);
    }
    let mut js = SMatrix::<f64, 6, MAX_DOF>::zeros();
    for k in 0..n {
        js.set_column(k, &j.column(k));
    }
    let (qd, _) = pinv_solve(&js, &sample.twist, n, damping)?;
    model.jacobian_dot_space(data, q, &qd[..n]).ok()?;
    let jd = data.jacobian_dot().into_owned();
    let mut jsd = SMatrix::<f64, 6, MAX_DOF>::zeros();
    for k in 0..n {
        jsd.set_column(k, &jd.column(k));
    }
    min_norm_rates(&js, &jsd, &sample.twist, &sample.accel, n, damping)
}

/// Solves `trajectory` at `times` from the start joints `q0`: IK per sample, continuity check,
/// exact rates. Returns the joint trajectory and the task samples.
///
/// # Errors
/// [`TrackingError`] naming the first failing sample, with the partial trajectory.
pub fn track(
    model: &Model,
    trajectory: &CartesianTrajectory,
    times: &[f64],
    q0: &[f64],
    opts: &TrackingOptions,
) -> Result<(JointTrajectory, Vec<TaskSample>), TrackingError> {
    let n = model.dof();
    let mut data = Data::new(model);
    model.fk_space(&mut data, q0).map_err(TrackingError::Input)?;
    let samples = trajectory.sample_times(times);
    let position_only = !trajectory.orientation.tracks_orientation();
    let mut ik_opts = opts.ik.clone();
    ik_opts.restarts = 0;
    if position_only {
        ik_opts.task = IkTask::PositionOnly;
    }
    let mut out = JointTrajectory::new(n);
    let mut q_prev = q0.to_vec();
    let mut qd_prev = vec![0.0; n];
    for (k, sample) in samples.iter().enumerate() {
        let dt = if k == 0 { 0.0 } else { sample.t - samples[k - 1].t };
        let seed: Vec<f64> = (0..n).map(|i| q_prev[i] + dt * qd_prev[i]).collect();
        let sol = match ik(model, &mut data, &sample.pose, &seed, &ik_opts) {
            Ok(s) => s,
            Err(source) => {
                return Err(TrackingError::Ik { step: k, t: sample.t, source, partial: Box::new(out) });
            }
        };
        if k > 0 {
            for i in 0..n {
                let delta = (sol.joints[i] - q_prev[i]).abs();
                if delta > opts.max_joint_step {
                    return Err(TrackingError::Jump {
                        step: k,
                        t: sample.t,
                        joint: i,
                        delta,
                        limit: opts.max_joint_step,
                        partial: Box::new(out),
                    });
                }
            }
        }
        let Some((qd, qdd)) = joint_rates(model, &mut data, &sol.joints, sample, position_only, opts.rate_damping)
        else {
            return Err(TrackingError::Singular { step: k, t: sample.t, partial: Box::new(out) });
        };
        out.push(sample.t, &sol.joints, &qd[..n], &qdd[..n]);
        q_prev.copy_from_slice(&sol.joints);
        qd_prev.copy_from_slice(&qd[..n]);
    }
    Ok((out, samples))
}

/// Orientation distance [rad] between two rotations (the angle of R₁ᵀR₂), accurate near 0 and π.
pub fn rotation_error(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    poe_core::so3::rotation_angle(&(a.transpose() * b))
}

/// Joint rates by the dissertation's method (§3.2.4): each joint's θ_i(t) is fitted by a
/// least-squares Bézier curve of `order` in u = t/t_f (Pastva 1998), and θ̇, θ̈ are the curve's
/// derivatives (chain rule 1/t_f, 1/t_f²). Positions stay the IK solutions. Returns the
/// trajectory with the fitted rates and the MAAPE of the fit per joint (Eq. 3.20, over samples
/// k = 1..N as in Eq. 3.21, i.e. leaving out t₀).
pub fn bezier_rates(
    traj: &JointTrajectory,
    order: usize,
) -> Result<(JointTrajectory, Vec<f64>), crate::bezier::BezierError> {
    use crate::bezier::{Bezier, maape};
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
            out.qd[k * n + i] = v[0];
            out.qdd[k * n + i] = a[0];
        }
    }
    Ok((out, errors))
}
