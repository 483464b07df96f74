//! Integrators: RK4 conserves the energy of the frictionless arm, viscous friction dissipates it
//! monotonically, and the dissertation's open-loop experiment (§3.1.2) behaves as described.

mod common;
use common::Rng;
use nalgebra::Vector3;
use poe_core::{Data, Environment, robots};

const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

fn total_energy(model: &poe_core::Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    let (k, p) = model.energy(data, q, qd, &G).unwrap();
    k + p
}

/// Largest relative energy error over 2 s of frictionless free motion of the Sawyer from a
/// fixed random state, integrated by RK4 at step `dt`.
fn rk4_energy_drift(dt: f64) -> f64 {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut rng = Rng(11);
    let mut q = rng.vec(7, -1.5, 1.5);
    let mut qd = rng.vec(7, -1.0, 1.0);
    let e0 = total_energy(&model, &mut data, &q, &qd);
    let mut worst = 0.0f64;
    for _ in 0..(2.0 / dt).round() as usize {
        model.rk4_step(&mut data, &mut q, &mut qd, &[0.0; 7], &Environment::default(), dt).unwrap();
        worst = worst.max((total_energy(&model, &mut data, &q, &qd) - e0).abs() / (1.0 + e0.abs()));
    }
    worst
}

#[test]
fn rk4_conserves_energy_without_friction_at_fourth_order() {
    // The falling arm spins its light wrist fast, so the drift is not tiny at dt = 1 ms
    // (measured ≈1e-6 relative); what must hold is RK4's order: halving dt divides it by ≈16.
    let coarse = rk4_energy_drift(1e-3);
    let fine = rk4_energy_drift(5e-4);
    assert!(coarse < 1e-5, "drift at 1 ms: {coarse}");
    assert!(coarse / fine > 10.0, "drift ratio {} (expected ≈16 for 4th order)", coarse / fine);
}

#[test]
fn friction_dissipates_energy_monotonically() {
    // dE/dt = −η θ̇ᵀθ̇ ≤ 0: with η = 0.05 (§3.1.2) the energy never rises (up to RK4's error).
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let env = Environment { friction: 0.05, ..Environment::default() };
    let mut q = [0.0; 7];
    let mut qd = [0.0; 7];
    let mut e_prev = total_energy(&model, &mut data, &q, &qd);
    let e0 = e_prev;
    for _ in 0..1000 {
        model.rk4_step(&mut data, &mut q, &mut qd, &[0.0; 7], &env, 0.01).unwrap();
        let e = total_energy(&model, &mut data, &q, &qd);
        assert!(e <= e_prev + 1e-9 * (1.0 + e0.abs()), "energy rose from {e_prev} to {e}");
        e_prev = e;
    }
    assert!(e_prev < e0 - 1.0, "10 s of friction must dissipate a visible amount ({e0} → {e_prev})");
}

#[test]
fn semi_implicit_euler_converges_at_first_order() {
    // Against an RK4 reference at 0.1 ms, the state error after 0.5 s halves with the step.
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let env = Environment { friction: 0.05, ..Environment::default() };
    let run = |data: &mut Data, dt: f64, rk4: bool| {
        let (mut q, mut qd) = ([0.0; 7], [0.0; 7]);
        for _ in 0..(0.5 / dt).round() as usize {
            if rk4 {
                model.rk4_step(data, &mut q, &mut qd, &[0.0; 7], &env, dt).unwrap();
            } else {
                model.semi_implicit_euler_step(data, &mut q, &mut qd, &[0.0; 7], &env, dt).unwrap();
            }
        }
        q
    };
    let reference = run(&mut data, 1e-4, true);
    let e1 = common::max_abs(&run(&mut data, 2e-3, false), &reference);
    let e2 = common::max_abs(&run(&mut data, 1e-3, false), &reference);
    assert!(e1 / e2 > 1.6 && e1 / e2 < 2.5, "error ratio {} ({e1} vs {e2})", e1 / e2);
}

#[test]
fn thesis_open_loop_joint_two_heads_toward_plus_ninety_degrees() {
    // §3.1.2: θ(0) = 0, θ̇(0) = 0, τ = 0, η = 0.05 N·m·s, 10 s at dt = 0.01 s with RK4. "The
    // pitching Joint 2 tries to reach a positive 90 deg deflection, thus pointing downwards."
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let env = Environment { friction: 0.05, ..Environment::default() };
    let (mut q, mut qd) = ([0.0; 7], [0.0; 7]);
    let mut q2 = Vec::new();
    for _ in 0..1000 {
        model.rk4_step(&mut data, &mut q, &mut qd, &[0.0; 7], &env, 0.01).unwrap();
        q2.push(q[1]);
        assert!(q.iter().chain(&qd).all(|x| x.is_finite()));
    }
    // The arm falls: joint 2 swings positive first…
    assert!(q2[20] > 0.0, "joint 2 at 0.2 s: {}", q2[20]);
    // …and oscillates about the hanging posture with a mean near +90° in the second half.
    let mean = q2[500..].iter().sum::<f64>() / 500.0;
    assert!((mean.to_degrees() - 90.0).abs() < 30.0, "mean joint 2 over 5–10 s: {}°", mean.to_degrees());
}

#[test]
fn integrators_reject_bad_input() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let (mut q, mut qd) = ([0.0; 7], [0.0; 7]);
    assert!(model.rk4_step(&mut data, &mut q, &mut qd, &[0.0; 6], &Environment::default(), 0.01).is_err());
    assert!(model.rk4_step(&mut data, &mut q, &mut qd, &[0.0; 7], &Environment::default(), f64::NAN).is_err());
    assert!(
        model
            .semi_implicit_euler_step(&mut data, &mut q[..3], &mut qd, &[0.0; 7], &Environment::default(), 0.01)
            .is_err()
    );
}
