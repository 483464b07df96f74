//! The dissertation's closed-loop case (§3.2.5) with the ±2 % model uncertainty over seeds 1–10,
//! for both ways of composing the perturbed frames and both integral starts, through the façade
//! (`poe simulate --controller ctc --uncertainty 0.02 --seed N [--uncertainty-model chained]
//! [--integral-start zero]`). Prints the table the README quotes.
//!
//! `cargo run --release -p poe-ik --example uncertainty_sweep`
use poe_ik::Robot;
use poe_ik::planner::{self, Controller, SimReference, SimRequest};
use poe_ik::sim::{IntegralStart, UncertaintyModel};

fn main() {
    let robot = Robot::sawyer();
    let file = format!("{}/../../assets/paths/thesis_line.toml", env!("CARGO_MANIFEST_DIR"));
    let task = poe_io::task::read(std::path::Path::new(&file), &robot.model).expect("thesis_line.toml");
    println!(
        "| rule | integral | seed | max tool error | max joint error | per-joint max error [deg] | ref. τ / limit |"
    );
    println!("|---|---|---|---|---|---|---|");
    for rule in [UncertaintyModel::PerLink, UncertaintyModel::Chained] {
        for start in [IntegralStart::Settled, IntegralStart::Zero] {
            let mut worst = 0.0f64;
            for seed in 1..=10 {
                let mut request = SimRequest::new(Controller::Ctc, SimReference::Task { task: task.clone() });
                (request.uncertainty, request.seed, request.uncertainty_model, request.integral_start) =
                    (0.02, seed, rule, start);
                let s = planner::simulate(&robot, &request).expect("simulation");
                let n = robot.dof();
                let mut per_joint = vec![0.0f64; n];
                let r = &s.reference.as_ref().expect("reference").plan.trajectory;
                for k in 0..r.len() {
                    for i in 0..n {
                        per_joint[i] = per_joint[i].max((s.simulation.states.q(k)[i] - r.q(k)[i]).abs().to_degrees());
                    }
                }
                let m = &s.metrics;
                worst = worst.max(m.max_position_error_m);
                println!(
                    "| {} | {} | {seed} | {:.2} mm (t = {:.2} s) | {:.2}° (joint {}) | {:.2?} | {:.2} |",
                    rule.as_str(),
                    start.as_str(),
                    m.max_position_error_m * 1e3,
                    m.max_position_error_at.t,
                    m.max_joint_error_deg,
                    m.max_joint_error_at.joint.unwrap_or(0),
                    per_joint,
                    m.plan.as_ref().map_or(f64::NAN, |p| p.peak_torque_ratio),
                );
            }
            println!("| {} | {} | worst | {:.2} mm | | | |", rule.as_str(), start.as_str(), worst * 1e3);
        }
    }
}
