//! Closed-loop and open-loop simulation (§3.1, §3.2.5).
//!
//! The plant is the model's forward dynamics integrated by RK4 (`Model::rk4_step`), the torque
//! held over each control period. The controller runs `control_steps` times per sample period of
//! the reference (once: the thesis's and Modern Robotics' `SimulateControl`, the torque held over
//! a whole sample); between two samples it follows the quintic Hermite curve through their θ, θ̇
//! and θ̈ ([`reference_at`]), as a joint trajectory controller interpolates the points it is given.
//! The computed-torque controller (Eq. 3.22–3.23) is
//! τ = M̃(θ)(θ̈_d + K_p e + K_i ∫e dt + K_d ė) + h̃(θ, θ̇), e = θ_d − θ, where M̃ and h̃ come from a
//! controller model that may differ from the plant: [`perturbed_model`] reproduces the thesis's
//! uncertainty, a random relative change of up to ±2 % in the position vectors of the relative
//! link frames M_{i−1,i} and in the gravity vector, seeded ([`UncertaintyModel`] says how the
//! changed frames are composed).

use crate::path::joint::JointTrajectory;
use crate::rng::SplitMix64;
use nalgebra::Vector3;
use poe_core::{Data, Environment, Link, MAX_DOF, Model, Pose};

/// Scalar PID gains K = k·1 (Eq. 3.22; thesis values k_p = 50, k_i = 20, k_d = 10).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Gains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Gains { kp: 50.0, ki: 20.0, kd: 10.0 }
    }
}

/// How the perturbed relative CG frames M̃_{i−1,i} (§3.2.5) make the controller's model.
///
/// The thesis changes "the position vectors of the relative configuration matrices M_{i−1,i}" by
/// up to 2 % and says no more. Composed as Modern Robotics' `Mlist` is (M̃_i = M̃_{i−1}·M̃_{i−1,i})
/// while the screw axes stay where they are, every change moves all the CG frames after it: on
/// the Sawyer (seeds 1–10) the link-7 CG then moves up to 8.9 mm off its true place, the size
/// of its 8.6 mm offset from joint 7's axis that sets the wrist's gravity torque. Applied to each
/// link alone, the error stays where the thesis puts it, in that link's CG location.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UncertaintyModel {
    /// Each CG frame (and the tool frame) is its parent link's *true* CG frame times the
    /// perturbed relative frame: CG i moves by at most the fraction of each component of its
    /// offset from CG i−1, and no error is passed down the chain.
    #[default]
    PerLink,
    /// The perturbed relative frames composed down the chain (MR's `Mlist` composition): the
    /// errors accumulate towards the tool.
    Chained,
}

impl UncertaintyModel {
    /// "per-link" or "chained".
    pub fn as_str(self) -> &'static str {
        match self {
            UncertaintyModel::PerLink => "per-link",
            UncertaintyModel::Chained => "chained",
        }
    }

    /// The rule named by [`UncertaintyModel::as_str`]'s text, if it is one.
    pub fn from_name(name: &str) -> Option<UncertaintyModel> {
        [UncertaintyModel::PerLink, UncertaintyModel::Chained].into_iter().find(|m| m.as_str() == name)
    }
}

/// The controller's model of the thesis's uncertainty experiment: every component of the position
/// vectors of the relative CG frames M_{i−1,i} (i = 1..n, and the tool frame M_{n,n+1}) and of
/// gravity scaled by (1 + u), u uniform in [−fraction, fraction], composed as `rule` says. Screw
/// axes, masses and inertias are unchanged, as in the thesis. The same seed draws the same u for
/// either rule. Returns the perturbed model and gravity.
pub fn perturbed_model(
    model: &Model,
    gravity: &Vector3<f64>,
    fraction: f64,
    seed: u64,
    rule: UncertaintyModel,
) -> Result<(Model, Vector3<f64>), poe_core::Error> {
    let nj = model.joint_count();
    let mut rng = SplitMix64::new(seed);
    let mut links: Vec<Link> = model.links().to_vec();
    // On a tree each CG frame hangs from its parent link's CG frame; for a chain the parent is
    // the previous link, as in the thesis. Chained: the parent's perturbed frame; per link: its
    // true one.
    let cg_of = |links: &[Link], link: usize| if link == 0 { Pose::IDENTITY } else { links[link - 1].cg_home };
    let parent_frame = |links: &[Link], link: usize| match rule {
        UncertaintyModel::Chained => cg_of(links, link),
        UncertaintyModel::PerLink => cg_of(model.links(), link),
    };
    for i in 0..nj {
        let mut rel = model.relative_cg_home(i);
        for c in 0..3 {
            rel.translation[c] *= 1.0 + rng.sym(fraction);
        }
        links[i].cg_home = parent_frame(&links, model.parent(i)).mul(&rel);
    }
    let mut rel_tool = model.relative_cg_home(nj);
    for c in 0..3 {
        rel_tool.translation[c] *= 1.0 + rng.sym(fraction);
    }
    let tool = parent_frame(&links, model.tool_link()).mul(&rel_tool);
    let g = gravity.map(|x| x * (1.0 + rng.sym(fraction)));
    let joints = model.all_joints().to_vec();
    Ok((Model::new_tree(&joints, model.parents(), &links, tool, model.tool_link())?, g))
}

/// Where the PID's integral term starts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegralStart {
    /// Settled: the integral starts at the value that makes the controller's first torque the
    /// plant's inverse dynamics of the reference's first sample, k_i·∫e = M̃⁻¹(τ_plant − h̃) − θ̈_d
    /// at (θ_d, θ̇_d, θ̈_d)(0). For a reference that starts at rest that is the equilibrium a
    /// controller holding the start posture has integrated to (a real arm holds its start before
    /// it moves); with an exact model it is zero. Without an integral gain (k_i = 0) it is zero.
    #[default]
    Settled,
    /// Zero: the controller is switched on at t = 0, and a model error acts as a step there.
    Zero,
}

impl IntegralStart {
    /// "settled" or "zero".
    pub fn as_str(self) -> &'static str {
        match self {
            IntegralStart::Settled => "settled",
            IntegralStart::Zero => "zero",
        }
    }

    /// The start named by [`IntegralStart::as_str`]'s text, if it is one.
    pub fn from_name(name: &str) -> Option<IntegralStart> {
        [IntegralStart::Settled, IntegralStart::Zero].into_iter().find(|m| m.as_str() == name)
    }
}

/// The computed-torque controller's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CtcOptions {
    /// PID gains (the thesis's by default).
    pub gains: Gains,
    /// RK4 steps per control period (at least 1; default 2).
    pub substeps: usize,
    /// Control updates per sample period of the reference (at least 1; default 1, the torque
    /// held over each sample as the thesis): the reference between samples is [`reference_at`].
    pub control_steps: usize,
    /// Saturated actuators (#17 item 3): at every sample the commanded τ_i is clipped to
    /// [−τ_max,i, τ_max,i], τ_max,i the plant model's effort limit of joint i, and the clipped
    /// torque is what the plant integrates and what [`Simulation::tau`] records. A joint without an
    /// effort limit (∞) is not clipped. Within the limits the result is bit for bit that of the
    /// unsaturated plant. [`Simulation::saturation`] counts the clipped samples. The integral term
    /// keeps integrating the error (no anti-windup), as the thesis's law.
    pub saturate: bool,
    /// Where the integral term starts (settled by default).
    pub integral_start: IntegralStart,
}

impl Default for CtcOptions {
    fn default() -> Self {
        CtcOptions {
            gains: Gains::default(),
            substeps: 2,
            control_steps: 1,
            saturate: false,
            integral_start: IntegralStart::Settled,
        }
    }
}

/// A simulation that could not continue: the inputs were invalid or the state became non-finite
/// (the integration blew up). Names the sample and keeps the states simulated before it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("at sample {step} (t = {t:.3} s): {source}")]
pub struct SimulationError {
    /// The sample at which it failed.
    pub step: usize,
    /// Its time [s].
    pub t: f64,
    /// What poe-core reported.
    pub source: poe_core::Error,
    /// The simulation up to the failing sample.
    pub partial: Box<Simulation>,
}

/// The result of a simulation: the plant's states and the applied torques at the sample times.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulation {
    /// Plant states (θ, θ̇) and θ̈ from the plant's forward dynamics under the applied torque.
    pub states: JointTrajectory,
    /// Applied torque, N × n row-major [N·m] (after clipping, with actuator saturation).
    pub tau: Vec<f64>,
    /// What the actuator saturation did, when the plant had one
    /// ([`CtcOptions::saturate`]).
    pub saturation: Option<Saturation>,
}

/// What clipping the commanded torque to the actuators' effort limits did over a simulation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Saturation {
    /// Samples at which at least one joint's torque was clipped.
    pub samples: usize,
    /// Per joint, the samples at which its torque was clipped.
    pub per_joint: Vec<usize>,
    /// Per joint, max |τ| the controller commanded (before clipping) [N·m].
    pub max_commanded: Vec<f64>,
}

/// τ clipped to [−limit, limit] (a saturated actuator): unchanged, bit for bit, when within it or
/// when the limit is infinite (no effort limit) or NaN. Returns whether it was clipped.
fn saturate(tau: &mut f64, limit: f64) -> bool {
    if *tau > limit {
        *tau = limit;
        true
    } else if *tau < -limit {
        *tau = -limit;
        true
    } else {
        false
    }
}

/// Computed-torque tracking of `reference` (positions, velocities, accelerations at its sample
/// times) on the plant `model` in `env`, with the controller model `ctrl_model` and gravity
/// `ctrl_gravity` (pass the plant's own for an exact model), as `options` say. The plant starts
/// at the reference's first state; each control period is integrated with `options.substeps`
/// RK4 steps.
pub fn simulate_computed_torque(
    model: &Model,
    env: &Environment,
    ctrl_model: &Model,
    ctrl_gravity: &Vector3<f64>,
    reference: &JointTrajectory,
    options: &CtcOptions,
) -> Result<Simulation, SimulationError> {
    let (gains, saturated) = (&options.gains, options.saturate);
    let n = model.dof();
    let mut saturation =
        saturated.then(|| Saturation { samples: 0, per_joint: vec![0; n], max_commanded: vec![0.0; n] });
    let mut plant = Data::new(model);
    let mut ctrl = Data::new(ctrl_model);
    let ctrl_env = Environment { gravity: *ctrl_gravity, ..*env };
    let (mut q, mut qd) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
    if reference.is_empty() {
        return Ok(Simulation { states: JointTrajectory::new(n), tau: Vec::new(), saturation });
    }
    q[..n].copy_from_slice(reference.q(0));
    qd[..n].copy_from_slice(reference.qd(0));
    let mut integral = [0.0; MAX_DOF];
    let mut states = JointTrajectory::new(n);
    let mut taus = Vec::with_capacity(reference.len() * n);
    let substeps = options.substeps.max(1);
    if options.integral_start == IntegralStart::Settled && gains.ki != 0.0 {
        let settled = settled_integral(model, env, ctrl_model, &ctrl_env, reference, gains.ki, &mut plant, &mut ctrl);
        match settled {
            Ok(s) => integral = s,
            Err(e) => {
                let partial = Box::new(Simulation { states, tau: taus, saturation });
                return Err(SimulationError { step: 0, t: reference.t[0], source: e, partial });
            }
        }
    }
    let steps = options.control_steps.max(1);
    let (mut qr, mut qdr, mut qddr) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
    for k in 0..reference.len() {
        let last = k + 1 == reference.len();
        let mut clipped = [false; MAX_DOF];
        // The control updates of sample period k: at the sample itself (its stored state, bit
        // for bit), then at j/steps of the way to the next one on the Hermite curve.
        for j in 0..if last { 1 } else { steps } {
            if j == 0 {
                qr[..n].copy_from_slice(reference.q(k));
                qdr[..n].copy_from_slice(reference.qd(k));
                qddr[..n].copy_from_slice(reference.qdd(k));
            } else {
                reference_at(reference, k, j as f64 / steps as f64, &mut qr[..n], &mut qdr[..n], &mut qddr[..n]);
            }
            let mut cmd = [0.0; MAX_DOF];
            for i in 0..n {
                let e = qr[i] - q[i];
                let ed = qdr[i] - qd[i];
                cmd[i] = qddr[i] + gains.kp * e + gains.ki * integral[i] + gains.kd * ed;
            }
            // τ = M̃ cmd + h̃ = RNEÃ(θ, θ̇, cmd).
            let fail =
                |source, states: &JointTrajectory, taus: &Vec<f64>, saturation: &Option<Saturation>| SimulationError {
                    step: k,
                    t: reference.t[k],
                    source,
                    partial: Box::new(Simulation {
                        states: states.clone(),
                        tau: taus.clone(),
                        saturation: saturation.clone(),
                    }),
                };
            let mut tau = [0.0; MAX_DOF];
            match ctrl_model.rnea(&mut ctrl, &q[..n], &qd[..n], &cmd[..n], &ctrl_env) {
                Ok(t) => tau[..n].copy_from_slice(t),
                Err(e) => return Err(fail(e, &states, &taus, &saturation)),
            }
            if let Some(s) = &mut saturation {
                for (i, joint) in model.joints().iter().enumerate().take(n) {
                    s.max_commanded[i] = s.max_commanded[i].max(tau[i].abs());
                    clipped[i] |= saturate(&mut tau[i], joint.limits.effort);
                }
            }
            if j == 0 {
                let qdd = match model.forward_dynamics(&mut plant, &q[..n], &qd[..n], &tau[..n], env) {
                    Ok(a) => a.to_vec(),
                    Err(e) => return Err(fail(e, &states, &taus, &saturation)),
                };
                states.push(reference.t[k], &q[..n], &qd[..n], &qdd);
                taus.extend_from_slice(&tau[..n]);
            }
            if !last {
                let dt = (reference.t[k + 1] - reference.t[k]) / steps as f64;
                for i in 0..n {
                    integral[i] += (qr[i] - q[i]) * dt;
                }
                let h = dt / substeps as f64;
                for _ in 0..substeps {
                    if let Err(e) = model.rk4_step(&mut plant, &mut q[..n], &mut qd[..n], &tau[..n], env, h) {
                        return Err(fail(e, &states, &taus, &saturation));
                    }
                }
            }
        }
        // A sample period counts as clipped when any of its control updates was.
        if let Some(s) = &mut saturation {
            for (count, c) in s.per_joint.iter_mut().zip(&clipped) {
                *count += usize::from(*c);
            }
            s.samples += usize::from(clipped.iter().any(|c| *c));
        }
    }
    Ok(Simulation { states, tau: taus, saturation })
}

/// The reference at fraction `u` ∈ [0, 1] of sample period k (k + 1 < len): the quintic Hermite
/// curve through θ, θ̇, θ̈ of samples k and k + 1 — C², exact for a quintic, and the samples'
/// own values at u = 0 and 1 — written to `q`, `qd`, `qdd`.
pub fn reference_at(reference: &JointTrajectory, k: usize, u: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
    let h = reference.t[k + 1] - reference.t[k];
    let (u2, u3) = (u * u, u * u * u);
    let (u4, u5) = (u3 * u, u3 * u2);
    // Basis functions for y0, h·v0, h²·a0, y1, h·v1, h²·a1 and their first two derivatives in u.
    let b = [
        1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5,
        u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5,
        0.5 * (u2 - 3.0 * u3 + 3.0 * u4 - u5),
        10.0 * u3 - 15.0 * u4 + 6.0 * u5,
        -4.0 * u3 + 7.0 * u4 - 3.0 * u5,
        0.5 * (u3 - 2.0 * u4 + u5),
    ];
    let d1 = [
        -30.0 * u2 + 60.0 * u3 - 30.0 * u4,
        1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4,
        0.5 * (2.0 * u - 9.0 * u2 + 12.0 * u3 - 5.0 * u4),
        30.0 * u2 - 60.0 * u3 + 30.0 * u4,
        -12.0 * u2 + 28.0 * u3 - 15.0 * u4,
        0.5 * (3.0 * u2 - 8.0 * u3 + 5.0 * u4),
    ];
    let d2 = [
        -60.0 * u + 180.0 * u2 - 120.0 * u3,
        -36.0 * u + 96.0 * u2 - 60.0 * u3,
        0.5 * (2.0 - 18.0 * u + 36.0 * u2 - 20.0 * u3),
        60.0 * u - 180.0 * u2 + 120.0 * u3,
        -24.0 * u + 84.0 * u2 - 60.0 * u3,
        0.5 * (6.0 * u - 24.0 * u2 + 20.0 * u3),
    ];
    let (a, z) = (k, k + 1);
    for i in 0..q.len() {
        let c = [
            reference.q(a)[i],
            h * reference.qd(a)[i],
            h * h * reference.qdd(a)[i],
            reference.q(z)[i],
            h * reference.qd(z)[i],
            h * h * reference.qdd(z)[i],
        ];
        let dot = |w: &[f64; 6]| w.iter().zip(&c).map(|(w, c)| w * c).sum::<f64>();
        q[i] = dot(&b);
        qd[i] = dot(&d1) / h;
        qdd[i] = dot(&d2) / (h * h);
    }
}

/// [`IntegralStart::Settled`]: ∫e = (FD̃(θ_d, θ̇_d, τ) − θ̈_d) / k_i at the reference's first sample,
/// τ = RNEA(θ_d, θ̇_d, θ̈_d) of the plant and FD̃ the controller model's forward dynamics, so that
/// τ̃ = M̃(θ̈_d + k_i∫e) + h̃ = τ there.
#[allow(clippy::too_many_arguments)] // private: the pieces of one simulation
fn settled_integral(
    model: &Model,
    env: &Environment,
    ctrl_model: &Model,
    ctrl_env: &Environment,
    reference: &JointTrajectory,
    ki: f64,
    plant: &mut Data,
    ctrl: &mut Data,
) -> Result<[f64; MAX_DOF], poe_core::Error> {
    let n = model.dof();
    let (q, qd, qdd) = (reference.q(0), reference.qd(0), reference.qdd(0));
    let mut tau = [0.0; MAX_DOF];
    tau[..n].copy_from_slice(model.rnea(plant, q, qd, qdd, env)?);
    let a = ctrl_model.forward_dynamics(ctrl, q, qd, &tau[..n], ctrl_env)?;
    let mut integral = [0.0; MAX_DOF];
    for i in 0..n {
        integral[i] = (a[i] - qdd[i]) / ki;
    }
    Ok(integral)
}

/// Open-loop simulation with a constant torque `tau` (zero for the thesis's §3.1.2 experiment)
/// from (θ₀, θ̇₀) at the given sample times, RK4 with `substeps` steps per interval.
pub fn simulate_open_loop(
    model: &Model,
    env: &Environment,
    q0: &[f64],
    qd0: &[f64],
    tau: &[f64],
    times: &[f64],
    substeps: usize,
) -> Result<Simulation, SimulationError> {
    let n = model.dof();
    let mut data = Data::new(model);
    let (mut q, mut qd) = (q0.to_vec(), qd0.to_vec());
    let mut states = JointTrajectory::new(n);
    let mut taus = Vec::with_capacity(times.len() * n);
    let substeps = substeps.max(1);
    for (k, &t) in times.iter().enumerate() {
        let fail = |source, states: &JointTrajectory, taus: &Vec<f64>| SimulationError {
            step: k,
            t,
            source,
            partial: Box::new(Simulation { states: states.clone(), tau: taus.clone(), saturation: None }),
        };
        let qdd = match model.forward_dynamics(&mut data, &q, &qd, tau, env) {
            Ok(a) => a.to_vec(),
            Err(e) => return Err(fail(e, &states, &taus)),
        };
        states.push(t, &q, &qd, &qdd);
        taus.extend_from_slice(tau);
        if k + 1 < times.len() {
            let h = (times[k + 1] - t) / substeps as f64;
            for _ in 0..substeps {
                if let Err(e) = model.rk4_step(&mut data, &mut q, &mut qd, tau, env, h) {
                    return Err(fail(e, &states, &taus));
                }
            }
        }
    }
    Ok(Simulation { states, tau: taus, saturation: None })
}
