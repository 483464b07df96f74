//! The θ̇, θ̈ every plan stores are the derivatives of the θ it stores (issue #17 item 1), for
//! every method through the planner façade (`Solved::finish` → `path::consistent`).
//!
//! The tolerance. For a trajectory whose θ is a C² cubic spline through the samples (jerk J_k,
//! constant on interval k), the central difference of θ at an interior sample is exactly
//! θ̇_k + h²(J_{k−1} + J_k)/12 on an even grid, and that of θ̇ is θ̈_k + h(J_k − J_{k−1})/4. The
//! test bounds J by the samples' own third differences, J_θ = max|Δ³θ|/h³ — from the positions
//! alone, so a wrong θ̈ cannot loosen it — times 3: the jumps of the spline's θ̈ solve
//! tridiag(1, 4, 1)·ΔM = (6/h²)·Δ³θ, and ‖tridiag(1, 4, 1)⁻¹‖∞ ≤ 1/2, so |J| ≤ 3·J_θ:
//!
//! ```text
//! |(θ_{k+1} − θ_{k−1})/2h − θ̇_k| ≤ (h²/6)·3·J_θ + 2e-3·max|θ̇|
//! |(θ̇_{k+1} − θ̇_{k−1})/2h − θ̈_k| ≤ (h/2)·3·J_θ + 2e-3·max|θ̈|
//! ```
//!
//! (the 2e-3 admits a method's own rates, kept when they agree with the spline's to 1e-3 of the
//! peak, `MISMATCH_TOLERANCE`). Before the stage, the NR plan of the dissertation's line from
//! θ = 0 stored θ̈ of order 10⁵ rad/s² in its first samples, far outside this.

use poe_ik::Robot;
use poe_ik::collision::Scene;
use poe_ik::path::consistent::{MISMATCH_TOLERANCE, SINGULAR_SIGMA};
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::task::Task;
use poe_ik::planner::{self, Method, PlanRequest, Planned, Rates};

const BENT: [f64; 7] = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];

fn asset(name: &str) -> String {
    std::fs::read_to_string(format!("{}/../../assets/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn task_file(robot: &Robot, name: &str) -> Task {
    poe_io::task::parse(&asset(name), name, &robot.model).unwrap()
}

/// The largest violations of the two bounds of the module docs, as fractions of them (≤ 1 passes).
fn consistency(traj: &JointTrajectory) -> (f64, f64) {
    let (n, len) = (traj.dof, traj.len());
    let h = traj.t[1] - traj.t[0];
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut jerk = 0.0f64;
    for k in 0..len - 3 {
        for i in 0..n {
            let q = |j: usize| traj.q[(k + j) * n + i];
            jerk = jerk.max((q(3) - 3.0 * q(2) + 3.0 * q(1) - q(0)).abs() / h.powi(3));
        }
    }
    let bound_v = h * h / 2.0 * jerk + 2.0 * MISMATCH_TOLERANCE * peak(&traj.qd);
    let bound_a = 1.5 * h * jerk + 2.0 * MISMATCH_TOLERANCE * peak(&traj.qdd);
    let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
    for k in 1..len - 1 {
        for i in 0..n {
            let cd = |v: &[f64]| (v[(k + 1) * n + i] - v[(k - 1) * n + i]) / (traj.t[k + 1] - traj.t[k - 1]);
            worst_v = worst_v.max((cd(&traj.q) - traj.qd[k * n + i]).abs() / bound_v);
            worst_a = worst_a.max((cd(&traj.qd) - traj.qdd[k * n + i]).abs() / bound_a);
        }
    }
    (worst_v, worst_a)
}

fn assert_consistent(planned: &Planned, what: &str) {
    let traj = &planned.plan.trajectory;
    let (v, a) = consistency(traj);
    let rates = planned.plan.metrics.rates.as_ref().expect("every finished plan reports its rates");
    assert!(v <= 1.0 && a <= 1.0, "{what}: θ̇ at {v:.3}, θ̈ at {a:.3} of the bound (rates {rates:?})");
    // The report's peak jerk is the stored θ̈'s.
    let n = traj.dof;
    for i in 0..n {
        let fd = (1..traj.len())
            .map(|k| (traj.qdd[k * n + i] - traj.qdd[(k - 1) * n + i]).abs() / (traj.t[k] - traj.t[k - 1]))
            .fold(0.0, f64::max);
        assert_eq!(planned.plan.metrics.peak_jerk[i], fd, "{what}: joint {}", i + 1);
    }
}

fn plan(robot: &Robot, task: Task, method: Method, rates: Rates, scene: Option<Scene>) -> Planned {
    let mut request = PlanRequest::new(task, method).with_rates(rates);
    request.scene = scene;
    planner::plan(robot, &request).unwrap()
}

#[test]
fn nr_from_the_singular_home_posture_stores_the_positions_derivatives() {
    let robot = Robot::sawyer();
    let task = task_file(&robot, "paths/thesis_line.toml");
    let planned = plan(&robot, task, Method::from_choice("nr", false, None).unwrap(), Rates::Exact, None);
    assert_consistent(&planned, "nr, thesis line");
    let r = planned.plan.metrics.rates.as_ref().unwrap();
    assert_eq!(r.source, "spline", "J†V is ill-conditioned at θ = 0: {r:?}");
    assert!(r.near_singular_samples > 0 && r.min_singular_value.unwrap() < SINGULAR_SIGMA);
    assert_eq!(r.min_singular_value_at.unwrap().sample, 0);
    let note = r.note.as_deref().unwrap();
    assert!(note.contains("near-singular") && note.contains("t = 0.000–"), "{note}");
    // Consistent rates make the reference torques physical: within the effort limits.
    assert!(planned.plan.metrics.peak_torque_ratio < 1.0, "{}", planned.plan.metrics.peak_torque_ratio);
    assert!(planned.plan.metrics.max_position_error_m < 1e-6, "{}", planned.plan.metrics.max_position_error_m);
}

#[test]
fn nr_away_from_singularities_keeps_its_exact_rates_and_converges_as_dt_squared() {
    let robot = Robot::sawyer();
    let mut errors = Vec::new();
    for dt in [0.02, 0.01, 0.005] {
        let task = Task::line(&robot.model, &BENT, [0.6, 0.3, 0.6], None, 4.0, dt).unwrap();
        let planned = plan(&robot, task, Method::from_choice("nr", false, None).unwrap(), Rates::Exact, None);
        assert_consistent(&planned, &format!("nr line dt {dt}"));
        let r = planned.plan.metrics.rates.as_ref().unwrap();
        assert_eq!(r.source, "method", "dt {dt}: {r:?}");
        assert!(r.velocity_mismatch.unwrap() < MISMATCH_TOLERANCE && r.note.is_none());
        let t = &planned.plan.trajectory;
        let n = t.dof;
        let peak = t.qd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = (1..t.len() - 1)
            .flat_map(|k| (0..n).map(move |i| (k, i)))
            .map(|(k, i)| ((t.q[(k + 1) * n + i] - t.q[(k - 1) * n + i]) / (2.0 * dt) - t.qd[k * n + i]).abs())
            .fold(0.0, f64::max);
        errors.push(worst / peak);
    }
    // O(dt²): each halving divides the central-difference error by about 4.
    for w in errors.windows(2) {
        assert!(w[0] / w[1] > 3.5 && w[0] / w[1] < 4.5, "{errors:?}");
    }
}

#[test]
fn bezier_rates_store_the_fitted_curves_as_positions() {
    let robot = Robot::sawyer();
    let task = task_file(&robot, "paths/thesis_line.toml");
    let planned = plan(&robot, task, Method::from_choice("nr", false, None).unwrap(), Rates::Bezier { order: 9 }, None);
    assert_consistent(&planned, "nr, bezier rates");
    assert_eq!(planned.plan.metrics.rates.as_ref().unwrap().source, "bezier");
    // The positions are the fitted curves, not the IK solutions: the tool is off the line by
    // the fit's error, which the MAAPE reports.
    let m = &planned.plan.metrics;
    assert!(m.max_position_error_m > 1e-6, "{}", m.max_position_error_m);
    assert!(planned.metrics.bezier_maape.as_ref().is_some_and(|v| v.len() == 7));
}

#[test]
fn every_other_method_stores_consistent_rates() {
    let robot = Robot::sawyer();
    let line = Task::line(&robot.model, &BENT, [0.85, 0.25, 0.45], None, 2.0, 0.05).unwrap();
    // The learners' Bézier demo path at 50 segments (CSA needs a Bézier path).
    let mut bezier = task_file(&robot, "paths/bezier_demo.toml");
    let tf = bezier.trajectory.duration;
    bezier.times = (0..=50).map(|k| tf * k as f64 / 50.0).collect();
    for (name, faithful, solver) in
        [("si-poe", false, None), ("si-poe", true, None), ("csa", false, Some("q")), ("dqn", false, None)]
    {
        let method = Method::from_choice(name, faithful, solver).unwrap();
        let scene = (name == "si-poe").then(Scene::thesis_spheres);
        let task = if name == "si-poe" { line.clone() } else { bezier.clone() };
        let planned = plan(&robot, task, method, Rates::Exact, scene);
        assert_consistent(&planned, &format!("{name} faithful={faithful}"));
    }
}

#[test]
fn the_default_si_poe_scenario_stores_consistent_rates() {
    let robot = Robot::sawyer();
    let task = task_file(&robot, "scenarios/thesis_path.toml");
    let scene = poe_io::obstacles::parse(&asset("scenarios/thesis_spheres.toml"), "spheres").unwrap();
    let planned = plan(&robot, task, Method::from_choice("si-poe", false, None).unwrap(), Rates::Exact, Some(scene));
    assert_consistent(&planned, "si-poe default scenario");
}
