//! Step 1: forward kinematics and Jacobians of the built-in Sawyer.
//!
//! Teaches: a `Model` (the robot, immutable) and a `Data` (all scratch, reused by every call);
//! the tool pose by the space product of exponentials T_sb = e^{[S_1]θ_1}⋯e^{[S_n]θ_n} M
//! (Eq. 1.7) and by the body form M e^{[B_1]θ_1}⋯e^{[B_n]θ_n} (Eq. 1.8); the pose of one link
//! frame (Eq. 5.9); the space Jacobian J_s (Eq. 1.11) and the body Jacobian J_b = Ad_{T_sb⁻¹} J_s.
//! Checks: J_s θ̇ equals the space twist of a finite difference of FK, and J_b = Ad_{T_sb⁻¹} J_s.
//!
//! Run: cargo run -p poe-examples --example 01_fk_jacobian

use nalgebra::DVector;
use poe_core::se3::log6;
use poe_core::{Data, robots};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    // A bent posture [rad]: every joint away from 0, the elbow (θ4) well bent.
    let q = [0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5];

    // Tool pose, two algorithms for the same product (Eq. 1.7 and 1.8).
    let t_sb = model.fk_space(&mut data, &q)?;
    let t_sb_body = model.fk_body(&q)?;
    print!("T_sb (tool '{}', space PoE) at q = {q:?}:{:.4}", model.tool_name(), t_sb.to_homogeneous());
    let fk_gap = (t_sb.to_homogeneous() - t_sb_body.to_homogeneous()).abs().max();
    println!("|space PoE - body PoE|_max = {fk_gap:.1e}");

    // One link frame: the CG frame of right_l3, the link joint 4 moves (frames 0..dof are the CG frames).
    let k = model.frame_index("right_l3_cg").ok_or("no frame right_l3_cg")?;
    let t_s_l3 = model.fk_frame(&mut data, &q, k)?;
    println!(
        "frame '{}' (moves with link {}) at p = {:.4?} m",
        model.frames()[k].name,
        model.frames()[k].link,
        t_s_l3.translation.as_slice()
    );

    // Jacobians: 6 × 7, rows (ω, v). The calls return views into `data`; copy to keep both.
    let j_s = model.jacobian_space(&mut data, &q)?.into_owned();
    let j_b = model.jacobian_body(&mut data, &q)?.into_owned();
    print!("J_s (rows ω, v in {{s}}):{j_s:.3}");
    print!("J_b (rows ω, v in the tool frame):{j_b:.3}");

    // Check 1: V_s = J_s θ̇ against a central difference of FK along θ̇:
    // T(θ + hθ̇) ≈ e^{[V_s]2h} T(θ − hθ̇), so V_s ≈ log(T(θ + hθ̇) T(θ − hθ̇)⁻¹) / 2h.
    let qd = [0.5, -0.2, 0.3, 0.1, -0.4, 0.25, 0.6];
    let h = 1e-6;
    let q_plus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
    let q_minus: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
    let t_plus = model.fk_space(&mut data, &q_plus)?;
    let t_minus = model.fk_space(&mut data, &q_minus)?;
    let v_s_fd = log6(&t_plus.mul(&t_minus.inverse())) / (2.0 * h);
    let v_s = &j_s * DVector::from_row_slice(&qd);
    let err_twist = (v_s - v_s_fd).norm();
    println!("V_s = J_s qd = {:.5?}", v_s.as_slice());
    println!("|J_s qd - finite difference of FK| = {err_twist:.1e}");

    // Check 2: J_b = Ad_{T_sb⁻¹} J_s (the adjoint maps twists from {s} to the tool frame).
    let err_ad = (t_sb.inverse().adjoint() * &j_s - &j_b).abs().max();
    println!("|Ad(T_sb^-1) J_s - J_b|_max = {err_ad:.1e}");

    assert!(fk_gap < 1e-12, "space and body PoE disagree by {fk_gap}");
    assert!(err_twist < 1e-7, "J_s qd disagrees with the finite difference by {err_twist}");
    assert!(err_ad < 1e-12, "J_b != Ad(T_sb^-1) J_s by {err_ad}");
    println!("ok: FK and both Jacobians check out");
    Ok(())
}
