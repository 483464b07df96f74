//! Step 4: a straight-line plan through the planner façade.
//!
//! Teaches: a `Task` (here `Task::line`: the tool from its pose at a bent start to a point, quintic
//! time scaling, Eq. 3.10–3.15), a `PlanRequest` (task, method, rates, seed) and
//! `poe_ik::planner::plan`, the one call behind `poe plan` and `poe_py.plan`. Newton–Raphson IK
//! solves every sample (Eq. 3.18–3.19), θ̇ = J†V and θ̈ = d/dt(J†V) come exactly from the task's
//! twist, and τ = RNEA(θ, θ̇, θ̈) (Eq. 1.1). The typed `Metrics` are what `--json` prints.
//! Checks: the tool follows the line to IK precision, and τ of a sample is RNEA of its state.
//!
//! Run: cargo run -p poe-examples --example 04_line_plan

use poe_core::{Data, Environment};
use poe_ik::Robot;
use poe_ik::path::task::Task;
use poe_ik::planner::{self, Method, PlanRequest};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::sawyer();
    let start = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];
    // 2 s from the tool pose at `start` to (0.85, 0.25, 0.45) m, orientation kept, dt = 20 ms.
    let task = Task::line(&robot.model, &start, [0.85, 0.25, 0.45], None, 2.0, 0.02)?;
    let request = PlanRequest::new(task, Method::from_choice("nr", false, None)?);
    let planned = planner::plan(&robot, &request)?;

    let m = &planned.metrics;
    println!("method {}: {} samples over {} s", m.method, m.plan.samples, m.plan.duration_s);
    println!("max position error {:.2e} m, within limits: {}", m.plan.max_position_error_m, m.plan.within_limits);
    println!("peak |tau| per joint = {:.3?} N·m", m.plan.peak_torque);
    println!("final theta = {:.4?} rad", m.final_joints);
    println!("--json would print: {}", serde_json::to_string(&m.to_json())?.chars().take(120).collect::<String>());

    // Checks: IK precision along the path, and the torques are inverse dynamics of the motion.
    assert!(m.plan.max_position_error_m < 1e-6, "the tool left the line by {}", m.plan.max_position_error_m);
    let plan = &planned.plan;
    let k = plan.trajectory.len() / 2;
    let mut data = Data::new(&robot.model);
    let tau = robot.model.rnea(
        &mut data,
        plan.trajectory.q(k),
        plan.trajectory.qd(k),
        plan.trajectory.qdd(k),
        &Environment::default(),
    )?;
    let gap = tau.iter().zip(plan.tau(k)).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(gap < 1e-12, "tau at sample {k} is not RNEA of its state ({gap})");
    println!(
        "ok: the line is followed to {:.1e} m and tau = RNEA(theta, theta', theta'')",
        m.plan.max_position_error_m
    );
    Ok(())
}
