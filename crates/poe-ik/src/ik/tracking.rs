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
//!
//! Each sample is solved [`POLISH`] times tighter than the IK tolerances asked for (≈ 1e-10 m
//! and rad by default), and the tighter solve's best iterate is accepted when it meets the
//! tolerances asked for (near a singularity the damped iteration may stall above the tighter
//! ones): the positions are then precise enough to be differentiated — a cubic spline through
//! them has θ̈ noise of the order of 6ε/Δt², 0.06 rad/s² at ε = 1e-6 and Δt = 10 ms, but 6e-6 at
//! 1e-10 — which the consistent-rates stage of every plan does ([`crate::path::consistent`]).

use crate::ik::rates::joint_rates;
use crate::ik::{IkError, IkOptions, IkTask, ik};
use crate::path::cartesian::{CartesianTrajectory, TaskSample};
use crate::path::joint::JointTrajectory;
use poe_core::{Data, Model};

/// The factor by which [`track`] tightens the IK tolerances of each sample (module docs).
pub const POLISH: f64 = 1e-4;

/// Options of [`track`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingOptions {
    /// IK options per sample; `restarts` is forced to 0 (a restart would jump branches).
    pub ik: IkOptions,
    /// Largest change of any joint between consecutive samples [rad or m]. Default 0.25; ∞
    /// (`"inf"` in a document) turns the jump check off.
    #[serde(with = "poe_core::serde_f64")]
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
    /// The time budget ([`crate::budget`]) ran out.
    #[error(transparent)]
    TimedOut(#[from] crate::budget::TimedOut),
}

impl TrackingError {
    /// The trajectory solved before the failure.
    pub fn partial(&self) -> Option<&JointTrajectory> {
        match self {
            TrackingError::Ik { partial, .. }
            | TrackingError::Jump { partial, .. }
            | TrackingError::Singular { partial, .. } => Some(partial),
            TrackingError::Input(_) | TrackingError::TimedOut(_) => None,
        }
    }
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
    let (eps_v, eps_omega) = (ik_opts.eps_v, ik_opts.eps_omega);
    ik_opts.eps_v *= POLISH;
    ik_opts.eps_omega *= POLISH;
    let mut out = JointTrajectory::new(n);
    let mut q_prev = q0.to_vec();
    let mut qd_prev = vec![0.0; n];
    let mut qdd_prev = vec![0.0; n];
    for (k, sample) in samples.iter().enumerate() {
        crate::budget::check()?;
        let dt = if k == 0 { 0.0 } else { sample.t - samples[k - 1].t };
        let seed = predict(&q_prev, &qd_prev, &qdd_prev, dt);
        let sol = match ik(model, &mut data, &sample.pose, &seed, &ik_opts) {
            Ok(s) => s,
            Err(IkError::NotConverged { best })
                if best.error_v <= eps_v && (position_only || best.error_omega <= eps_omega) =>
            {
                best
            }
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
        qdd_prev.copy_from_slice(&qdd[..n]);
    }
    Ok((out, samples))
}

/// The IK seed of the next sample: the second-order Taylor step θ + Δt θ̇ + Δt²/2 θ̈ of the
/// minimum-norm motion, so that the solved posture stays on it to O(Δt³) per step (Newton's
/// min-norm correction keeps the seed's null-space component; a first-order seed drifts from
/// the minimum-norm path by O(Δt²) per step, and its rates then differ from the positions'
/// derivatives by O(Δt)). Where the second-order term is not smaller than the first (near a
/// singularity, where J†V̇ is ill-conditioned) the step is first order.
fn predict(q: &[f64], qd: &[f64], qdd: &[f64], dt: f64) -> Vec<f64> {
    let norm = |v: &[f64], s: f64| v.iter().fold(0.0f64, |m, x| m.max((x * s).abs()));
    let (first, second) = (norm(qd, dt), norm(qdd, 0.5 * dt * dt));
    let c = if second < first { 0.5 * dt * dt } else { 0.0 };
    (0..q.len()).map(|i| q[i] + dt * qd[i] + c * qdd[i]).collect()
}
