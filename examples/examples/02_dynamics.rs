//! Step 2: dynamics of the built-in Sawyer.
//!
//! Teaches: inverse dynamics τ = M(θ)θ̈ + h(θ, θ̇) by the recursive Newton–Euler algorithm (RNEA,
//! Eq. 1.1, §3.1.1); the mass matrix M(θ) (Eq. 3.1; computed by CRBA); the bias torques
//! h(θ, θ̇) = RNEA(θ, θ̇, 0) (Eq. 3.2: Coriolis, centripetal, gravity); forward dynamics
//! θ̈ = M⁻¹(τ − h) (Eq. 1.2–1.3). `Environment` holds gravity (default (0, 0, −9.81) m/s²), a tip
//! wrench and friction.
//! Checks: M(θ)θ̈ + h = τ, and forward dynamics of RNEA's τ gives back θ̈.
//!
//! Run: cargo run -p poe-examples --example 02_dynamics

use nalgebra::DVector;
use poe_core::{Data, Environment, robots};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let env = Environment::default();
    println!(
        "Sawyer: {} joints, total mass {:.2} kg, gravity {:?} m/s^2",
        model.dof(),
        model.total_mass(),
        env.gravity.as_slice()
    );

    // A state: positions [rad], velocities [rad/s], accelerations [rad/s²].
    let q = [0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5];
    let qd = [0.5, -0.2, 0.3, 0.1, -0.4, 0.25, 0.6];
    let qdd = [1.0, 0.5, -0.8, 0.3, 2.0, -1.5, 0.7];

    // Inverse dynamics. The results are slices into `data`: copy them before the next call.
    let tau = model.rnea(&mut data, &q, &qd, &qdd, &env)?.to_vec();
    println!("tau = RNEA(q, qd, qdd)        = {tau:.4?} N m");
    let tau_hold = model.rnea(&mut data, &q, &[0.0; 7], &[0.0; 7], &env)?.to_vec();
    println!("tau to hold q still (gravity) = {tau_hold:.4?} N m");

    // Mass matrix (symmetric positive definite) and bias torques.
    let m = model.mass_matrix(&mut data, &q)?.into_owned();
    let h = DVector::from_column_slice(model.bias(&mut data, &q, &qd, &env)?);
    let eig = m.clone().symmetric_eigenvalues();
    print!("M(q):{m:.4}");
    println!("eigenvalues of M: min {:.2e}, max {:.3} kg m^2", eig.min(), eig.max());
    println!("h(q, qd) = {:.4?} N m", h.as_slice());

    // Check 1: M θ̈ + h = τ.
    let tau_from_m = &m * DVector::from_row_slice(&qdd) + &h;
    let err_tau = (tau_from_m - DVector::from_row_slice(&tau)).amax();
    println!("|M qdd + h - tau|_max = {err_tau:.1e} N m");

    // Check 2: forward dynamics of RNEA's τ returns θ̈.
    let qdd_fd = model.forward_dynamics(&mut data, &q, &qd, &tau, &env)?.to_vec();
    let err_qdd = qdd_fd.iter().zip(&qdd).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    println!("forward_dynamics(q, qd, tau)  = {qdd_fd:.6?} rad/s^2");
    println!("|forward_dynamics - qdd|_max = {err_qdd:.1e} rad/s^2");

    assert!((&m - m.transpose()).amax() < 1e-12 && eig.min() > 0.0, "M is not symmetric positive definite");
    assert!(err_tau < 1e-10, "M qdd + h differs from RNEA's tau by {err_tau}");
    assert!(err_qdd < 1e-9, "forward dynamics does not invert RNEA: error {err_qdd}");
    println!("ok: RNEA, M(q) and forward dynamics agree");
    Ok(())
}
