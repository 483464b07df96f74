//! SE(3) trajectories: straight lines are straight, endpoints exact, and the sampled twists and
//! accelerations are the true derivatives of the sampled poses (finite differences).

use nalgebra::{Matrix3, Vector3};
use poe_core::Pose;
use poe_core::se3::{exp6, log6};
use poe_core::so3::{exp3, rpy_to_rotation};
use poe_ik::path::bezier::Bezier;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::cartesian::OrientationLaw;
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;

fn poses() -> (Pose, Pose) {
    let a = Pose::new(rpy_to_rotation(0.1, -0.4, 0.3), Vector3::new(0.9, 0.15, 0.3));
    let b = Pose::new(rpy_to_rotation(-1.0, 0.6, 2.5), Vector3::new(0.5, -0.2, 0.9));
    (a, b)
}

fn all_laws() -> Vec<CartesianTrajectory> {
    let (a, b) = poses();
    let bez = Bezier::from_points3(&[[0.9, 0.15, 0.3], [0.7, 0.4, 0.5], [0.6, 0.0, 0.9], [0.5, -0.2, 0.9]]).unwrap();
    vec![
        CartesianTrajectory::line(&a, &b, 4.0, TimeScaling::Quintic),
        CartesianTrajectory {
            path: PathLaw::Line { from: a.translation, to: b.translation },
            orientation: OrientationLaw::Fixed(a.rotation),
            duration: 3.0,
            scaling: TimeScaling::Cubic,
        },
        CartesianTrajectory {
            path: PathLaw::Bezier(bez.clone()),
            orientation: OrientationLaw::Slerp { from: a.rotation, to: b.rotation },
            duration: 5.0,
            scaling: TimeScaling::Quintic,
        },
        CartesianTrajectory {
            path: PathLaw::Bezier(bez),
            orientation: OrientationLaw::Free(a.rotation),
            duration: 5.0,
            scaling: TimeScaling::Quintic,
        },
        CartesianTrajectory {
            path: PathLaw::Screw { from: a, to: b },
            orientation: OrientationLaw::Fixed(a.rotation),
            duration: 2.0,
            scaling: TimeScaling::Quintic,
        },
    ]
}

#[test]
fn straight_lines_are_straight_and_end_where_they_should() {
    let (a, b) = poses();
    let traj = CartesianTrajectory::line(&a, &b, 10.0, TimeScaling::Quintic);
    let dir = (b.translation - a.translation).normalize();
    for t in sample_times(10.0, 0.01).unwrap() {
        let p = traj.sample(t).pose.translation - a.translation;
        let off_line = (p - dir * p.dot(&dir)).norm();
        assert!(off_line <= 1e-9, "t = {t}: {off_line} m off the line");
    }
    let end = traj.sample(10.0).pose;
    assert!((end.translation - b.translation).norm() < 1e-15);
    assert!((end.rotation - b.rotation).abs().max() < 1e-12);
    assert_eq!(traj.sample(0.0).pose.translation, a.translation);
    assert!(traj.sample(0.0).twist.norm() == 0.0 && traj.sample(10.0).twist.norm() < 1e-15);
}

#[test]
fn sampled_twists_are_the_derivatives_of_the_poses() {
    // [V_s] = Ṫ T⁻¹: compare with log(T(t+h)T(t−h)⁻¹)/(2h); V̇_s with (V(t+h) − V(t−h))/(2h).
    // Central differences with h = 1e-5 s are exact to ~1e-9 here.
    let h = 1e-5;
    for traj in all_laws() {
        for k in 1..20 {
            let t = traj.duration * k as f64 / 20.0;
            let s = traj.sample(t);
            let (sp, sm) = (traj.sample(t + h), traj.sample(t - h));
            let fd = log6(&sp.pose.mul(&sm.pose.inverse())) / (2.0 * h);
            assert!((fd - s.twist).norm() < 1e-8, "{:?} t={t}: twist {}", traj.path, (fd - s.twist).norm());
            let fda = (sp.twist - sm.twist) / (2.0 * h);
            assert!((fda - s.accel).norm() < 1e-6, "t={t}: accel {}", (fda - s.accel).norm());
            let fdp = (sp.pose.translation - sm.pose.translation) / (2.0 * h);
            assert!((fdp - s.p_dot).norm() < 1e-8);
            let fdpp = (sp.p_dot - sm.p_dot) / (2.0 * h);
            assert!((fdpp - s.p_ddot).norm() < 1e-6);
        }
    }
}

#[test]
fn screw_motion_is_eq_3_9() {
    let (a, b) = poses();
    let traj = CartesianTrajectory {
        path: PathLaw::Screw { from: a, to: b },
        orientation: OrientationLaw::Fixed(a.rotation),
        duration: 2.0,
        scaling: TimeScaling::Quintic,
    };
    let k = log6(&a.inv_mul(&b));
    for t in [0.0, 0.3, 1.0, 1.7, 2.0] {
        let s = TimeScaling::Quintic.eval(t, 2.0).s;
        let expected = a.mul(&exp6(&k, s));
        assert!((traj.sample(t).pose.to_homogeneous() - expected.to_homogeneous()).abs().max() < 1e-13);
    }
    assert!((traj.end_pose().to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-12);
}

#[test]
fn bezier_paths_run_with_the_time_scaling_and_slerp_is_eq_3_10() {
    let (a, b) = poses();
    let bez = Bezier::from_points3(&[[0.9, 0.15, 0.3], [0.7, 0.4, 0.5], [0.5, -0.2, 0.9]]).unwrap();
    let traj = CartesianTrajectory {
        path: PathLaw::Bezier(bez.clone()),
        orientation: OrientationLaw::Slerp { from: a.rotation, to: b.rotation },
        duration: 5.0,
        scaling: TimeScaling::Quintic,
    };
    let k = poe_core::so3::log3(&(a.rotation.transpose() * b.rotation));
    for t in [0.5, 2.5, 4.0] {
        let s = TimeScaling::Quintic.eval(t, 5.0).s;
        let sample = traj.sample(t);
        let p = bez.eval(s);
        assert!((sample.pose.translation - Vector3::new(p[0], p[1], p[2])).norm() < 1e-15);
        let r: Matrix3<f64> = a.rotation * exp3(&(k * s));
        assert!((sample.pose.rotation - r).abs().max() < 1e-14);
    }
    assert!(!OrientationLaw::Free(a.rotation).tracks_orientation());
}
