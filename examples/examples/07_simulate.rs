//! Step 7: simulating computed-torque control of a plan.
//!
//! Teaches: `SimRequest` and `poe_ik::planner::simulate`: the task is planned by NR, then the
//! plant (the robot's forward dynamics, RK4, §3.1) tracks it under computed torque
//! τ = M̃(θ)(θ̈_d + K_p e + K_i ∫e + K_d ė) + h̃ (Eq. 3.22–3.23), here with the dissertation's ±2 %
//! model uncertainty (§3.2.5) against a zero-torque run of the same arm.
//! Checks: the controller keeps the tool within a few mm of the path while the uncontrolled arm
//! falls away from it.
//!
//! Run: cargo run -p poe-examples --example 07_simulate

use poe_ik::Robot;
use poe_ik::path::task::Task;
use poe_ik::planner::{self, Controller, Rates, SimReference, SimRequest};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::sawyer();
    let start = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];
    let task = Task::line(&robot.model, &start, [0.85, 0.25, 0.45], None, 2.0, 0.01)?;

    let mut ctc = SimRequest::new(Controller::Ctc, SimReference::Task { task: task.clone() });
    ctc.rates = Rates::Exact;
    ctc.uncertainty = 0.02;
    ctc.seed = 4;
    let tracked = planner::simulate(&robot, &ctc)?;
    let free = planner::simulate(&robot, &SimRequest::new(Controller::None, SimReference::Task { task }))?;

    for (name, s) in [("computed torque, ±2 % model", &tracked), ("zero torque", &free)] {
        let m = &s.metrics;
        println!(
            "{name:28}: max joint error {:8.4}°, max tool error {:8.2} mm, max |tau| {:.1} N·m",
            m.max_joint_error_deg,
            m.max_position_error_m * 1e3,
            m.max_torque.iter().copied().fold(0.0, f64::max)
        );
    }
    // Checks: the controller holds the path to millimetres, the free arm does not.
    let (e_ctc, e_free) = (tracked.metrics.max_position_error_m, free.metrics.max_position_error_m);
    assert!(e_ctc < 5e-3, "computed torque left the path by {e_ctc} m");
    assert!(e_free > 10.0 * e_ctc, "the uncontrolled arm stayed on the path ({e_free} m)");
    println!(
        "ok: computed torque tracks to {:.2} mm; without control the tool drifts {:.0} mm",
        e_ctc * 1e3,
        e_free * 1e3
    );
    Ok(())
}
