//! Closed-loop and open-loop simulation (§3.1, §3.2.5).
//!
//! The plant is the model's forward dynamics integrated by RK4 (`Model::rk4_step`), the torque
//! held over each control period. The computed-torque controller (Eq. 3.22–3.23) is
//! τ = M̃(θ)(θ̈_d + K_p e + K_i ∫e dt + K_d ė) + h̃(θ, θ̇), e = θ_d − θ, where M̃ and h̃ come from a
//! controller model that may differ from the plant: [`perturbed_model`] reproduces the thesis's
//! uncertainty, a random relative change of up to ±2 % in the position vectors of the relative
//! link frames M_{i−1,i} and in the gravity vector, seeded.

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

/// The controller's model of the thesis's uncertainty experiment: every component of the position
/// vectors of the relative CG frames M_{i−1,i} (i = 1..n, and the tool frame M_{n,n+1}) and of
/// gravity scaled by (1 + u), u uniform in [−fraction, fraction]. Screw axes, masses and inertias
/// are unchanged, as in the thesis. Returns the perturbed model and gravity.
pub fn perturbed_model(
    model: &Model,
    gravity: &Vector3<f64>,
    fraction: f64,
    seed: u64,
) -> Result<(Model, Vector3<f64>), poe_core::Error> {
    let nj = model.joint_count();
    let mut rng = SplitMix64::new(seed);
    let mut links: Vec<Link> = model.links().to_vec();
    // On a tree each CG frame is perturbed relative to its parent link's (perturbed) CG frame;
    // for a chain the parent is the previous link, as in the thesis.
    let cg_of = |links: &[Link], link: usize| if link == 0 { Pose::IDENTITY } else { links[link - 1].cg_home };
    for i in 0..nj {
        let mut rel = model.relative_cg_home(i);
        for c in 0..3 {
            rel.translation[c] *= 1.0 + rng.sym(fraction);
        }
        links[i].cg_home = cg_of(&links, model.parent(i)).mul(&rel);
    }
    let mut rel_tool = model.relative_cg_home(nj);
    for c in 0..3 {
        rel_tool.translation[c] *= 1.0 + rng.sym(fraction);
    }
    let tool = cg_of(&links, model.tool_link()).mul(&rel_tool);
    let g = gravity.map(|x| x * (1.0 + rng.sym(fraction)));
    let joints = model.all_joints().to_vec();
    Ok((Model::new_tree(&joints, model.parents(), &links, tool, model.tool_link())?, g))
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
    /// ([`simulate_computed_torque_saturated`]).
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
/// `ctrl_gravity` (pass the plant's own for an exact model). The plant starts at the reference's
/// first state; each control period is integrated with `substeps` RK4 steps. The actuators
/// apply any torque ([`simulate_computed_torque_saturated`] limits it).
pub fn simulate_computed_torque(
    model: &Model,
    env: &Environment,
    ctrl_model: &Model,
    ctrl_gravity: &Vector3<f64>,
    reference: &JointTrajectory,
    gains: &Gains,
    substeps: usize,
) -> Result<Simulation, SimulationError> {
    simulate_ctc(model, env, ctrl_model, ctrl_gravity, reference, gains, substeps, false)
}

/// [`simulate_computed_torque`] with saturated actuators (#17 item 3): at every sample the
/// commanded τ_i is clipped to [−τ_max,i, τ_max,i], τ_max,i the plant model's effort limit of
/// joint i, and the clipped torque is what the plant integrates and what [`Simulation::tau`]
/// records. A joint without an effort limit (∞) is not clipped. Within the limits the result is
/// bit for bit that of [`simulate_computed_torque`]. [`Simulation::saturation`] counts the clipped
/// samples. The integral term keeps integrating the error (no anti-windup), as the thesis's law.
pub fn simulate_computed_torque_saturated(
    model: &Model,
    env: &Environment,
    ctrl_model: &Model,
    ctrl_gravity: &Vector3<f64>,
    reference: &JointTrajectory,
    gains: &Gains,
    substeps: usize,
) -> Result<Simulation, SimulationError> {
    simulate_ctc(model, env, ctrl_model, ctrl_gravity, reference, gains, substeps, true)
}

#[allow(clippy::too_many_arguments)] // private: the two public entry points' arguments and the switch
fn simulate_ctc(
    model: &Model,
    env: &Environment,
    ctrl_model: &Model,
    ctrl_gravity: &Vector3<f64>,
    reference: &JointTrajectory,
    gains: &Gains,
    substeps: usize,
    saturated: bool,
) -> Result<Simulation, SimulationError> {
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
    let substeps = substeps.max(1);
    for k in 0..reference.len() {
        let (qr, qdr, qddr) = (reference.q(k), reference.qd(k), reference.qdd(k));
        let mut cmd = [0.0; MAX_DOF];
        for i in 0..n {
            let e = qr[i] - q[i];
            let ed = qdr[i] - qd[i];
            cmd[i] = qddr[i] + gains.kp * e + gains.ki * integral[i] + gains.kd * ed;
        }
        // τ = M̃ cmd + h̃ = RNEÃ(θ, θ̇, cmd).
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
        let mut tau: Vec<f64> = match ctrl_model.rnea(&mut ctrl, &q[..n], &qd[..n], &cmd[..n], &ctrl_env) {
            Ok(t) => t.to_vec(),
            Err(e) => return Err(fail(e, &states, &taus, &saturation)),
        };
        if let Some(s) = &mut saturation {
            let mut clipped = false;
            for (i, joint) in model.joints().iter().enumerate().take(n) {
                s.max_commanded[i] = s.max_commanded[i].max(tau[i].abs());
                if saturate(&mut tau[i], joint.limits.effort) {
                    s.per_joint[i] += 1;
                    clipped = true;
                }
            }
            s.samples += usize::from(clipped);
        }
        let qdd = match model.forward_dynamics(&mut plant, &q[..n], &qd[..n], &tau, env) {
            Ok(a) => a.to_vec(),
            Err(e) => return Err(fail(e, &states, &taus, &saturation)),
        };
        states.push(reference.t[k], &q[..n], &qd[..n], &qdd);
        taus.extend_from_slice(&tau);
        if k + 1 < reference.len() {
            let dt = reference.t[k + 1] - reference.t[k];
            for i in 0..n {
                integral[i] += (qr[i] - q[i]) * dt;
            }
            let h = dt / substeps as f64;
            for _ in 0..substeps {
                if let Err(e) = model.rk4_step(&mut plant, &mut q[..n], &mut qd[..n], &tau, env, h) {
                    return Err(fail(e, &states, &taus, &saturation));
                }
            }
        }
    }
    Ok(Simulation { states, tau: taus, saturation })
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
