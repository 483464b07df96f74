//! The computed-torque controller's rate (#17, the `--to` line's target): the reference between
//! samples is the quintic Hermite curve through their θ, θ̇, θ̈ (exact for a quintic), the
//! controller runs at 1 kHz by default, and the issue's line from θ = 0 — whose NR plan crosses an
//! elbow singularity near t = 7 s — then tracks to the thesis's bounds (≤ 0.2°, ≤ 6 mm), where
//! the thesis's sample-and-hold at 10 ms (`control_period` 0) gives about 1°.

use poe_ik::Robot;
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::task::Task;
use poe_ik::planner::{self, Controller, RequestError, SimError, SimReference, SimRequest, control_steps};
use poe_ik::sim::reference_at;

#[test]
fn the_reference_between_samples_is_exact_for_a_quintic() {
    // y(t) = 1 + 2t − t² + 0.5t³ − 3t⁴ + 0.7t⁵ per joint (scaled), samples at t = 0.2 and 0.35.
    let c = [1.0, 2.0, -1.0, 0.5, -3.0, 0.7];
    let y = |t: f64, s: f64| s * c.iter().enumerate().map(|(k, a)| a * t.powi(k as i32)).sum::<f64>();
    let dy = |t: f64, s: f64| s * (1..6).map(|k| k as f64 * c[k] * t.powi(k as i32 - 1)).sum::<f64>();
    let ddy = |t: f64, s: f64| s * (2..6).map(|k| (k * (k - 1)) as f64 * c[k] * t.powi(k as i32 - 2)).sum::<f64>();
    let mut traj = JointTrajectory::new(2);
    for t in [0.2, 0.35] {
        traj.push(t, &[y(t, 1.0), y(t, -2.0)], &[dy(t, 1.0), dy(t, -2.0)], &[ddy(t, 1.0), ddy(t, -2.0)]);
    }
    let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    for u in [0.0, 0.1, 0.37, 0.5, 0.9, 1.0] {
        reference_at(&traj, 0, u, &mut q, &mut qd, &mut qdd);
        let t = 0.2 + 0.15 * u;
        for (j, s) in [1.0, -2.0].into_iter().enumerate() {
            assert!((q[j] - y(t, s)).abs() < 1e-13, "u {u}: {} vs {}", q[j], y(t, s));
            assert!((qd[j] - dy(t, s)).abs() < 1e-11, "u {u}: {} vs {}", qd[j], dy(t, s));
            assert!((qdd[j] - ddy(t, s)).abs() < 1e-9, "u {u}: {} vs {}", qdd[j], ddy(t, s));
        }
    }
}

#[test]
fn control_updates_per_sample() {
    assert_eq!(control_steps(0.01, 0.001), 10);
    assert_eq!(control_steps(0.01, 0.003), 4);
    assert_eq!(control_steps(0.01, 0.0), 1);
    assert_eq!(control_steps(0.01, 0.01), 1);
    assert_eq!(control_steps(0.01, 0.05), 1);
}

/// The issue's line from the home posture: 10 s, dt 10 ms, orientation slerped.
fn issue_line(robot: &Robot) -> SimRequest {
    let pi = std::f64::consts::PI;
    let task =
        Task::line(&robot.model, &[0.0; 7], [0.6001, 0.1517, 1.0584], Some([0.0, 0.6109, pi]), 10.0, 0.01).unwrap();
    SimRequest::new(Controller::Ctc, SimReference::Task { task })
}

#[test]
fn the_issue_line_tracks_to_the_thesis_bounds_at_the_default_rate() {
    let robot = Robot::sawyer();
    let fast = planner::simulate(&robot, &issue_line(&robot)).unwrap();
    let m = &fast.metrics;
    assert_eq!((m.control_steps, m.control_period_s), (Some(10), Some(0.001)));
    assert!(m.max_joint_error_deg <= 0.2, "{}", m.max_joint_error_deg);
    assert!(m.max_position_error_m <= 6e-3, "{}", m.max_position_error_m);
    // The thesis's sample-and-hold: the same plan, the torque held over each 10 ms sample.
    let held = planner::simulate(&robot, &SimRequest { control_period: 0.0, ..issue_line(&robot) }).unwrap();
    assert_eq!(held.metrics.control_steps, Some(1));
    assert!(held.metrics.max_joint_error_deg > 0.5, "{}", held.metrics.max_joint_error_deg);
    // A period of one sample is the same run, bit for bit.
    let one = planner::simulate(&robot, &SimRequest { control_period: 0.01, ..issue_line(&robot) }).unwrap();
    assert_eq!(one.simulation, held.simulation);
    // The recorded states stay at the plan's sample times.
    assert_eq!(fast.simulation.states.t, held.simulation.states.t);
}

#[test]
fn bad_control_periods_are_named() {
    let robot = Robot::sawyer();
    for bad in [-0.001, f64::NAN, f64::INFINITY, 1e-7] {
        let e = planner::simulate(&robot, &SimRequest { control_period: bad, ..issue_line(&robot) }).unwrap_err();
        assert!(matches!(&e, SimError::Request(RequestError { argument, .. }) if argument == "control_period"), "{e}");
    }
    let e = planner::control_period_choice(Controller::None, Some(0.001)).unwrap_err();
    assert_eq!(e.argument, "control_period");
    assert_eq!(planner::control_period_choice(Controller::Ctc, None).unwrap(), planner::DEFAULT_CONTROL_PERIOD);
}
