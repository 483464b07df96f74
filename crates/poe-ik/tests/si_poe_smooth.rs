//! SI-PoE's smoothing stage (issue #17 item 2, `planners/si_poe/smooth.rs`) on the default
//! scenario (assets/scenarios: the thesis's spheres): the stored trajectory has a peak jerk at
//! least 10× below that of the solved postures' rates, stays clear of the spheres by the margin
//! on every segment (re-measured here by an independent swept check of the checker), is back on
//! the path to the projection tolerance, and stores a cubic spline's rates; a window too wide to
//! stay clear is rejected and the postures are kept.

use poe_ik::Robot;
use poe_ik::collision::Scene;
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::task::Task;
use poe_ik::planners::si_poe::{self, PROJECTION_TOLERANCE, SiPoeError, SiPoeOptions, SiPoePlan};

fn asset(name: &str) -> String {
    std::fs::read_to_string(format!("{}/../../assets/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn scenario(robot: &Robot) -> (Task, Scene) {
    let task = poe_io::task::parse(&asset("scenarios/thesis_path.toml"), "path", &robot.model).unwrap();
    let scene = poe_io::obstacles::parse(&asset("scenarios/thesis_spheres.toml"), "spheres").unwrap();
    (task, scene)
}

fn run(robot: &Robot, opts: &SiPoeOptions) -> Result<SiPoePlan, SiPoeError> {
    let (task, scene) = scenario(robot);
    let checker = robot.checker(&scene);
    let opts = SiPoeOptions { self_collision: Some(false), ..opts.clone() };
    si_poe::plan_with_checker(&robot.model, &checker, &scene, &task.trajectory, &task.times, &task.start_joints, &opts)
}

/// The smallest clearance over the samples and the segments between them, by the checker's
/// swept query at a tenth of the planner's sub-sample travel.
fn swept_minimum(robot: &Robot, traj: &JointTrajectory) -> f64 {
    let (_, scene) = scenario(robot);
    let checker = robot.checker(&scene);
    let mut data = poe_core::Data::new(&robot.model);
    let mut min = f64::INFINITY;
    for k in 1..traj.len() {
        if let Some((c, _)) = checker.swept_clearance(&mut data, traj.q(k - 1), traj.q(k), 0.0002) {
            min = min.min(c.distance);
        }
    }
    min
}

/// max |Δθ̈| / Δt over the samples and joints, computed here from the stored accelerations.
fn jerk(t: &poe_ik::path::joint::JointTrajectory) -> f64 {
    (1..t.len())
        .flat_map(|k| (0..t.dof).map(move |j| (t.qdd(k)[j] - t.qdd(k - 1)[j]).abs() / (t.t[k] - t.t[k - 1])))
        .fold(0.0, f64::max)
}

#[test]
fn the_default_scenario_is_smoothed_to_a_tenth_of_its_jerk_and_stays_clear() {
    let robot = Robot::sawyer();
    let smooth = run(&robot, &SiPoeOptions::default()).unwrap();
    let raw = run(&robot, &SiPoeOptions { smoothing_window: 0.0, ..SiPoeOptions::default() }).unwrap();
    assert!(raw.report.smoothing.is_none());
    let s = smooth.report.smoothing.as_ref().expect("the default mode smooths");
    assert!(s.window_s.is_some(), "no window passed: {:?}", s.rejected);
    // The jerk before is that of the unsmoothed plan's stored rates.
    assert_eq!(s.peak_jerk_before, jerk(&raw.trajectory));
    assert_eq!(s.peak_jerk, jerk(&smooth.trajectory));
    assert!(s.peak_jerk * 10.0 <= s.peak_jerk_before, "peak jerk {} vs {} before", s.peak_jerk, s.peak_jerk_before);
    // The first and last HOLD postures only projected onto the path (by less than the
    // refinement's tolerance allows); every posture moved by at most the reported adjustment.
    let n = 7;
    let last = raw.trajectory.len() - 1;
    for k in (0..si_poe::HOLD).chain(last + 1 - si_poe::HOLD..=last) {
        let d = (0..n).map(|i| (smooth.trajectory.q(k)[i] - raw.trajectory.q(k)[i]).abs()).fold(0.0, f64::max);
        assert!(d < 1e-3, "sample {k}: {d}");
    }
    let moved =
        (0..raw.trajectory.q.len()).map(|j| (smooth.trajectory.q[j] - raw.trajectory.q[j]).abs()).fold(0.0, f64::max);
    assert_eq!(moved, s.max_adjustment);
    assert!(moved > 0.0 && moved < 0.2, "{moved}");
    // Back on the path.
    assert!(smooth.report.max_position_error_m <= raw.report.max_position_error_m.max(PROJECTION_TOLERANCE));
    assert!(s.max_position_error_m <= 1e-4, "{}", s.max_position_error_m);
    // Clear of the spheres by the margin, re-measured.
    let margin = smooth.report.margin_m;
    let clear = swept_minimum(&robot, &smooth.trajectory);
    assert!(clear >= margin, "swept clearance {clear} below the margin {margin}");
    assert!(smooth.report.min_clearance.unwrap().distance_m >= margin);
    // At rest at the ends if the solved plan is (the spline's end slopes: one-sided differences of
    // the held end postures otherwise), and the stored θ̈ continuous: its steps are the spline's
    // jerk × Δt.
    for k in [0, last] {
        let at_rest = raw.trajectory.qd(k).iter().all(|v| *v == 0.0);
        assert_eq!(smooth.trajectory.qd(k).iter().all(|v| *v == 0.0), at_rest, "sample {k}");
    }
    let h = smooth.trajectory.t[1] - smooth.trajectory.t[0];
    for k in 1..=last {
        for i in 0..n {
            let step = (smooth.trajectory.qdd(k)[i] - smooth.trajectory.qdd(k - 1)[i]).abs();
            assert!(step <= s.peak_jerk * h * (1.0 + 1e-12));
        }
    }
}

#[test]
fn a_window_too_wide_to_stay_clear_is_rejected_and_the_postures_are_kept() {
    let robot = Robot::sawyer();
    let wide = run(&robot, &SiPoeOptions { smoothing_window: 6.0, ..SiPoeOptions::default() }).unwrap();
    let raw = run(&robot, &SiPoeOptions { smoothing_window: 0.0, ..SiPoeOptions::default() }).unwrap();
    let s = wide.report.smoothing.as_ref().unwrap();
    assert_eq!(s.rejected[0].window_s, 6.0);
    assert!(s.rejected[0].reason.contains("below the margin"), "{:?}", s.rejected);
    match s.window_s {
        // Every halving failed too: the solved postures and rates are kept.
        None => {
            assert_eq!(s.rejected.len(), si_poe::HALVINGS + 1);
            assert_eq!(wide.trajectory, raw.trajectory);
        }
        Some(w) => {
            assert!(w < 6.0 && s.rejected.len() as f64 == (6.0f64 / w).log2());
            assert!(swept_minimum(&robot, &wide.trajectory) >= wide.report.margin_m);
        }
    }
}

#[test]
fn a_negative_window_is_refused_by_name() {
    let robot = Robot::sawyer();
    let e = run(&robot, &SiPoeOptions { smoothing_window: -0.1, ..SiPoeOptions::default() }).unwrap_err();
    assert!(e.to_string().contains("smoothing_window"), "{e}");
}
