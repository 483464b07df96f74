//! IK along trajectories: poses within the IK tolerance, exact rates that are the derivatives of
//! the solved positions, configuration jumps and unreachable waypoints reported by sample.

use nalgebra::Vector3;
use poe_core::{Data, Model, Pose, robots};
use poe_ik::ik::tracking::TrackingError;
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::bezier::Bezier;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::cartesian::OrientationLaw;
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::profiles::bezier_rates;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;

/// A bent, well-conditioned start posture of the Sawyer (θ = 0 is singular: fully stretched).
pub const BENT: [f64; 7] = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];

fn start_pose(model: &Model, q: &[f64]) -> Pose {
    model.fk_space(&mut Data::new(model), q).unwrap()
}

fn line_task(model: &Model) -> CartesianTrajectory {
    let a = start_pose(model, &BENT);
    let b = Pose::new(
        a.rotation * poe_core::so3::exp3(&Vector3::new(0.2, -0.3, 0.4)),
        a.translation + Vector3::new(-0.2, 0.15, 0.2),
    );
    CartesianTrajectory::line(&a, &b, 5.0, TimeScaling::Quintic)
}

#[test]
fn tracked_line_meets_the_pose_tolerance_and_rates_are_exact() {
    let model = robots::sawyer();
    let traj = line_task(&model);
    let times = sample_times(5.0, 0.01).unwrap();
    let (jt, samples) = track(&model, &traj, &times, &BENT, &TrackingOptions::default()).unwrap();
    assert_eq!(jt.len(), 501);
    let mut data = Data::new(&model);
    let dt = 0.01;
    for k in 0..jt.len() {
        let t = model.fk_space(&mut data, jt.q(k)).unwrap();
        assert!((t.translation - samples[k].pose.translation).norm() <= 1e-6 + 1e-12);
        // J_s θ̇ = V_s: the rate reproduces the task twist (up to the 1e-6 rate damping).
        let j = model.jacobian_space(&mut data, jt.q(k)).unwrap().into_owned();
        let v: nalgebra::Vector6<f64> = (0..7).map(|i| j.column(i) * jt.qd(k)[i]).sum();
        assert!((v - samples[k].twist).norm() < 1e-9, "sample {k}: {}", (v - samples[k].twist).norm());
        // And θ̇, θ̈ are the time derivatives of the solved positions and rates: central
        // differences at dt = 0.01 s agree to O(dt²) ≈ 1e-4 of the scale.
        if k > 0 && k + 1 < jt.len() {
            for i in 0..7 {
                let fd = (jt.q(k + 1)[i] - jt.q(k - 1)[i]) / (2.0 * dt);
                assert!((fd - jt.qd(k)[i]).abs() < 2e-4, "sample {k} joint {i}: {fd} vs {}", jt.qd(k)[i]);
                let fda = (jt.qd(k + 1)[i] - jt.qd(k - 1)[i]) / (2.0 * dt);
                assert!((fda - jt.qdd(k)[i]).abs() < 2e-3, "sample {k} joint {i}: {fda} vs {}", jt.qdd(k)[i]);
            }
        }
    }
    // Rest to rest.
    assert!(jt.qd(0).iter().chain(jt.qd(500)).all(|x| x.abs() < 1e-12));
}

#[test]
fn position_only_tasks_track_the_point_and_leave_orientation_free() {
    let model = robots::sawyer();
    let a = start_pose(&model, &BENT);
    let p0 = a.translation;
    let bez = Bezier::from_points3(&[
        [p0.x, p0.y, p0.z],
        [p0.x - 0.1, p0.y + 0.2, p0.z + 0.1],
        [p0.x - 0.25, p0.y + 0.1, p0.z + 0.25],
    ])
    .unwrap();
    let traj = CartesianTrajectory {
        path: PathLaw::Bezier(bez),
        orientation: OrientationLaw::Free(a.rotation),
        duration: 4.0,
        scaling: TimeScaling::Quintic,
    };
    let times = sample_times(4.0, 0.02).unwrap();
    let (jt, samples) = track(&model, &traj, &times, &BENT, &TrackingOptions::default()).unwrap();
    let mut data = Data::new(&model);
    for k in 0..jt.len() {
        let t = model.fk_space(&mut data, jt.q(k)).unwrap();
        assert!((t.translation - samples[k].pose.translation).norm() <= 1e-6 + 1e-12);
        // ṗ = J_p θ̇ with J_p = J_v − [p]J_ω.
        let j = model.jacobian_space(&mut data, jt.q(k)).unwrap().into_owned();
        let mut pd = Vector3::zeros();
        for i in 0..7 {
            let w = Vector3::new(j[(0, i)], j[(1, i)], j[(2, i)]);
            let v = Vector3::new(j[(3, i)], j[(4, i)], j[(5, i)]);
            pd += (v + w.cross(&t.translation)) * jt.qd(k)[i];
        }
        assert!((pd - samples[k].p_dot).norm() < 1e-9);
    }
}

#[test]
fn jumps_and_unreachable_waypoints_name_the_sample() {
    let model = robots::sawyer();
    let traj = line_task(&model);
    let times = sample_times(5.0, 0.01).unwrap();
    let opts = TrackingOptions { max_joint_step: 1e-4, ..TrackingOptions::default() };
    let err = track(&model, &traj, &times, &BENT, &opts).unwrap_err();
    let TrackingError::Jump { step, .. } = &err else { panic!("expected a jump, got {err}") };
    assert_eq!(err.partial().unwrap().len(), *step);
    assert!(err.to_string().contains(&format!("sample {step}")));

    let a = start_pose(&model, &BENT);
    let far = Pose::new(a.rotation, Vector3::new(3.0, 0.0, 0.3));
    let traj = CartesianTrajectory::line(&a, &far, 5.0, TimeScaling::Quintic);
    let err = track(&model, &traj, &times, &BENT, &TrackingOptions::default()).unwrap_err();
    let TrackingError::Ik { step, .. } = &err else { panic!("expected an IK failure, got {err}") };
    assert!(*step > 0 && *step < times.len());
    let partial = err.partial().unwrap();
    assert_eq!(partial.len(), *step);
    assert!(err.to_string().contains("IK failed at sample"), "{err}");

    assert!(matches!(
        track(&model, &traj, &times, &BENT[..6], &TrackingOptions::default()),
        Err(TrackingError::Input(_))
    ));
}

#[test]
fn bezier_fit_rates_approximate_the_exact_ones() {
    // The dissertation's §3.2.4 derivatives: an order-9 fit per joint; MAAPE falls with order
    // (Fig. 3.7) and the fitted rates approach the exact ones away from the ends.
    let model = robots::sawyer();
    let traj = line_task(&model);
    let times = sample_times(5.0, 0.01).unwrap();
    let (jt, _) = track(&model, &traj, &times, &BENT, &TrackingOptions::default()).unwrap();
    let (fit5, m5) = bezier_rates(&jt, 5).unwrap();
    let (fit9, m9) = bezier_rates(&jt, 9).unwrap();
    assert_eq!(m9.len(), 7);
    let mean = |m: &[f64]| m.iter().sum::<f64>() / m.len() as f64;
    assert!(mean(&m9) <= mean(&m5), "MAAPE {m5:?} → {m9:?}");
    assert!(mean(&m9) < 0.05, "{m9:?}");
    let worst = |fit: &poe_ik::path::joint::JointTrajectory| {
        (50..450)
            .flat_map(|k| (0..7).map(move |i| (k, i)))
            .map(|(k, i)| (fit.qd(k)[i] - jt.qd(k)[i]).abs())
            .fold(0.0f64, f64::max)
    };
    assert!(worst(&fit9) < worst(&fit5) + 1e-12);
    assert!(worst(&fit9) < 5e-3, "{}", worst(&fit9));
    // The fitted curves are the positions too (#17): near the IK solutions, and the rates are
    // their derivatives: a central difference of a polynomial at dt = 0.01 s is off by
    // dt²/6·θ⃛(ξ), θ⃛ bounded here by the stored θ̈'s differences (10 % for the O(dt⁴) rest).
    let off = (0..jt.q.len()).map(|j| (fit9.q[j] - jt.q[j]).abs()).fold(0.0f64, f64::max);
    assert!(off > 0.0 && off < 2e-3, "{off}");
    for i in 0..7 {
        let jerk = (1..fit9.len()).map(|k| (fit9.qdd(k)[i] - fit9.qdd(k - 1)[i]).abs() / 0.01).fold(0.0, f64::max);
        for k in 1..fit9.len() - 1 {
            let cd = (fit9.q(k + 1)[i] - fit9.q(k - 1)[i]) / 0.02;
            let e = (cd - fit9.qd(k)[i]).abs();
            assert!(e <= 1.1 * 1e-4 / 6.0 * jerk + 1e-12, "sample {k} joint {i}: {e} vs jerk {jerk}");
        }
    }
}
