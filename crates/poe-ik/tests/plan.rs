//! Plans: torques by RNEA, metrics against the task and the limits, the CSV layout.

use nalgebra::Vector3;
use poe_core::{Data, Environment, Pose, robots};
use poe_ik::plan::Plan;
use poe_ik::time_scaling::{TimeScaling, sample_times};
use poe_ik::tracking::{TrackingOptions, track};
use poe_ik::trajectory::CartesianTrajectory;

const BENT: [f64; 7] = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];

fn plan(duration: f64) -> Plan {
    let model = robots::sawyer();
    let a = model.fk_space(&mut Data::new(&model), &BENT).unwrap();
    let b = Pose::new(a.rotation, a.translation + Vector3::new(-0.2, 0.15, 0.2));
    let traj = CartesianTrajectory::line(&a, &b, duration, TimeScaling::Quintic);
    let (jt, samples) =
        track(&model, &traj, &sample_times(duration, 0.01).unwrap(), &BENT, &TrackingOptions::default()).unwrap();
    let names = model.joints().iter().map(|j| j.name.to_string()).collect();
    Plan::evaluate(&model, "nr", names, jt, &samples, &Environment::default(), true, 0.0).unwrap()
}

#[test]
fn metrics_are_computed_from_the_plan() {
    let model = robots::sawyer();
    let p = plan(5.0);
    let m = &p.metrics;
    assert_eq!(m.samples, 501);
    assert_eq!(m.duration_s, 5.0);
    assert!(m.max_position_error_m <= 1e-6 && m.mean_position_error_m <= m.max_position_error_m);
    assert!(m.max_orientation_error_rad.unwrap() <= 1e-6);
    // Torques are RNEA of the plan's states.
    let mut data = Data::new(&model);
    let k = 250;
    let t = p.trajectory.q(k);
    let tau = model.rnea(&mut data, t, p.trajectory.qd(k), p.trajectory.qdd(k), &Environment::default()).unwrap();
    assert_eq!(tau, p.tau(k));
    // Peaks and ratios.
    let peak1 = (0..m.samples).map(|k| p.tau(k)[1].abs()).fold(0.0, f64::max);
    assert_eq!(m.peak_torque[1], peak1);
    assert!(
        (m.peak_torque_ratio - (0..7).map(|i| m.peak_torque[i] / model.joints()[i].limits.effort).fold(0.0, f64::max))
            .abs()
            < 1e-15
    );
    assert!(m.within_limits);
    // A faster plan needs more speed.
    assert!(plan(1.0).metrics.peak_speed_ratio > 4.0 * m.peak_speed_ratio);
}

#[test]
fn csv_has_the_documented_layout() {
    let p = plan(1.0);
    let mut out = Vec::new();
    p.write_csv(&mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let expected: Vec<String> = std::iter::once("t".to_string())
        .chain(["q", "qd", "qdd", "tau"].iter().flat_map(|p| (1..=7).map(move |i| format!("{p}{i}"))))
        .chain(["x", "y", "z"].map(String::from))
        .collect();
    assert_eq!(header, expected.join(","));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 101);
    assert!(rows.iter().all(|r| r.len() == 1 + 4 * 7 + 3));
    assert_eq!(rows[100][0], 1.0);
    assert_eq!(rows[37][1..8], *p.trajectory.q(37));
    let last = p.achieved[100].translation;
    assert_eq!(rows[100][29..32], [last.x, last.y, last.z]);
}
