//! Step 3: numerical inverse kinematics of the built-in Sawyer.
//!
//! Teaches: `poe_ik::ik::ik`, Newton–Raphson on SE(3) (Eq. 3.18–3.19): each step takes the error
//! twist V_s = Ad_{T_sb} log(T_sb⁻¹ T_sd) and moves θ by the damped pseudo-inverse J_s† V_s, within
//! the joint limits, with random restarts if an attempt stalls. `IkOptions` holds every
//! tolerance (default 1e-6 rad and 1e-6 m). A target out of reach is an `Err` value,
//! `IkError::NotConverged`, carrying the best iterate found.
//! Checks: the solution's residuals are below the tolerances and its FK is the target.
//!
//! Run: cargo run -p poe-examples --example 03_ik

use nalgebra::Vector3;
use poe_core::{Data, Pose, robots};
use poe_ik::ik::{IkError, IkOptions, ik};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let opts = IkOptions::default();

    // A reachable target: the tool pose of a known posture.
    let q_known = [0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5];
    let t_sd = model.fk_space(&mut data, &q_known)?;
    println!("target T_sd = FK({q_known:?}), p_d = {:.4?} m", t_sd.translation.as_slice());

    // Solve from the home posture θ = 0.
    let sol = ik(&model, &mut data, &t_sd, &[0.0; 7], &opts)?;
    println!("converged: {} after {} iterations ({} attempt(s))", sol.converged, sol.iterations, sol.attempts);
    println!("residuals: rotation {:.2e} rad, position {:.2e} m", sol.error_omega, sol.error_v);
    println!("theta = {:.4?} rad", sol.joints);
    println!("(a 7-joint arm has many solutions per pose: theta need not equal the posture above)");

    // Check: residuals below the tolerances, FK of the answer is the target, limits respected.
    let t_sb = model.fk_space(&mut data, &sol.joints)?;
    let gap = (t_sb.to_homogeneous() - t_sd.to_homogeneous()).abs().max();
    println!("|FK(theta) - T_sd|_max = {gap:.1e}");
    assert!(sol.converged && sol.error_omega <= opts.eps_omega && sol.error_v <= opts.eps_v);
    assert!(gap < 1e-5, "FK of the IK solution misses the target by {gap}");
    assert!(model.within_limits(&sol.joints), "IK solution outside the joint limits");

    // An unreachable target: the same orientation 2 m from the base (the arm reaches about 1.3 m).
    let t_far = Pose::new(t_sd.rotation, Vector3::new(2.0, 0.0, 0.5));
    let few_restarts = IkOptions { restarts: 3, ..IkOptions::default() };
    let err = ik(&model, &mut data, &t_far, &[0.0; 7], &few_restarts).expect_err("an unreachable target was reached");
    println!("unreachable target -> Err: {err}");
    // Any other error kind (bad input, bad options) would be a bug here: pass it on.
    let IkError::NotConverged { best } = &err else { return Err(err.into()) };
    println!("  the best iterate found stops {:.3} m short of it", best.error_v);
    println!("ok: IK reached the target and reported the unreachable one as an error");
    Ok(())
}
