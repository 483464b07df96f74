//! The planner façade (poe_ik::planner): requests round-trip through JSON, the façade plans what
//! the planners plan, every method reports one metrics document, bad requests are errors naming
//! the argument, option overrides name a misspelt option; the simulation façade likewise.

use poe_core::Environment;
use poe_ik::Robot;
use poe_ik::collision::Scene;
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::path::task::Task;
use poe_ik::plan::{NrOptions, track_task};
use poe_ik::planner::{
    self, Controller, Method, MethodMetrics, PlanError, PlanRequest, Rates, SimError, SimReference, SimRequest,
    overrides,
};
use poe_ik::planners::si_poe::{self, SiPoeOptions};
use serde_json::{Value, json};

const BENT: [f64; 7] = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];

fn line(robot: &Robot, duration: f64, dt: f64) -> Task {
    Task::line(&robot.model, &BENT, [0.85, 0.25, 0.45], None, duration, dt).unwrap()
}

fn methods() -> Vec<Method> {
    vec![
        Method::from_choice("nr", false, None).unwrap(),
        Method::from_choice("si-poe", false, None).unwrap(),
        Method::from_choice("si-poe", true, None).unwrap(),
        Method::from_choice("csa", false, Some("q")).unwrap(),
        Method::from_choice("dqn", false, None).unwrap(),
        Method::from_choice("dqn", true, None).unwrap(),
    ]
}

#[test]
fn every_request_round_trips_through_json() {
    let robot = Robot::sawyer();
    for method in methods() {
        let mut req =
            PlanRequest::new(line(&robot, 1.0, 0.1), method).with_seed(42).with_scene(Scene::thesis_spheres());
        if !matches!(req.method, Method::DqnIk(_)) {
            req.rates = Rates::Bezier { order: 7 };
        }
        req.environment = Environment { friction: 0.1, ..Environment::default() };
        let text = serde_json::to_string(&req).unwrap();
        let back: PlanRequest = serde_json::from_str(&text).unwrap();
        assert_eq!(back, req, "{}", req.method.name());
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["schema_version"], 1);
        assert_eq!(v["method"]["name"], req.method.name());
    }
}

#[test]
fn a_misspelt_request_key_is_refused() {
    let robot = Robot::sawyer();
    let req = PlanRequest::new(line(&robot, 1.0, 0.1), Method::from_choice("nr", false, None).unwrap());
    let mut v = serde_json::to_value(&req).unwrap();
    v["sed"] = json!(3);
    let e = serde_json::from_value::<PlanRequest>(v).unwrap_err().to_string();
    assert!(e.contains("sed"), "{e}");
}

#[test]
fn method_choices_are_checked_once_for_both_faces() {
    let err = |name, faithful, solver| Method::from_choice(name, faithful, solver).unwrap_err().argument;
    assert_eq!(err("astar", false, None), "method");
    assert_eq!(err("nr", true, None), "faithful");
    assert_eq!(err("csa", true, None), "faithful");
    assert_eq!(err("si-poe", false, Some("pso")), "solver");
    assert_eq!(err("csa", false, Some("sgd")), "solver");
    assert!(
        matches!(Method::from_choice("si-poe", true, None).unwrap(), Method::SiPoe(o) if o == SiPoeOptions::faithful())
    );
}

#[test]
fn the_facade_plans_what_the_planners_plan() {
    let robot = Robot::sawyer();
    let task = line(&robot, 2.0, 0.05);
    // NR: the façade is track_task with the request's rates and environment.
    let req = PlanRequest::new(task.clone(), Method::from_choice("nr", false, None).unwrap());
    let planned = planner::plan(&robot, &req).unwrap();
    let direct = track_task(
        &robot.model,
        "nr",
        robot.joint_names.clone(),
        &task,
        &Environment::default(),
        &NrOptions::default(),
    )
    .unwrap();
    assert_eq!(planned.plan.trajectory, direct.plan.trajectory);
    assert_eq!(planned.plan.tau, direct.plan.tau);
    // SI-PoE: the façade runs si_poe::plan_with_checker with the robot's geometry and
    // self-collision pairs (Robot::checker) and the request's seed.
    let scene = Scene::thesis_spheres();
    let req = PlanRequest::new(task.clone(), Method::from_choice("si-poe", false, None).unwrap())
        .with_scene(scene.clone())
        .with_seed(9);
    let planned = planner::plan(&robot, &req).unwrap();
    let opts = SiPoeOptions { seed: 9, ..SiPoeOptions::default() };
    let checker = robot.checker(&scene);
    let (traj, times, q0) = (&task.trajectory, &task.times, &task.start_joints);
    let direct = si_poe::plan_with_checker(&robot.model, &checker, &scene, traj, times, q0, &opts).unwrap();
    assert_eq!(planned.plan.trajectory, direct.trajectory);
    // This line never comes within the self margin plus a buffer of self-contact, so avoiding
    // self-collision leaves it as it was without.
    let aware = SiPoeOptions { self_collision: Some(true), ..opts.clone() };
    let with = si_poe::plan_with_checker(&robot.model, &checker, &scene, traj, times, q0, &aware).unwrap();
    assert_eq!(with.trajectory, direct.trajectory);
    assert!(direct.report.min_self_clearance.as_ref().unwrap().distance_m > 0.02);
    let MethodMetrics::SiPoe(m) = &planned.metrics.method_metrics else { panic!("not SI-PoE metrics") };
    assert_eq!(m.total_iterations, direct.report.total_iterations);
    assert_eq!(planned.metrics.min_clearance_m, direct.report.min_clearance.map(|c| c.distance_m));
}

#[test]
fn every_method_reports_one_metrics_document() {
    let robot = Robot::sawyer();
    let common = [
        "schema_version",
        "method",
        "robot",
        "derivatives",
        "samples",
        "duration_s",
        "max_position_error_m",
        "peak_torque",
        "within_limits",
        "compute_time_s",
        "final_joints",
        "min_clearance_m",
    ];
    let own: [(&str, &[&str]); 3] = [
        ("nr", &[]),
        ("si-poe", &["mode", "margin_m", "min_clearance_at", "total_iterations", "total_evaluations", "backtracks"]),
        ("dqn", &["mode", "actions", "gradient_steps", "joint_action_counts", "top_actions"]),
    ];
    for (name, keys) in own {
        let task = Task::line(&robot.model, &BENT, [0.94, 0.16, 0.33], None, 1.0, 0.1).unwrap();
        let req = PlanRequest::new(task, Method::from_choice(name, false, None).unwrap()).with_seed(5);
        let planned = planner::plan(&robot, &req).unwrap_or_else(|e| panic!("{name}: {e}"));
        let doc = planned.metrics.to_json();
        for k in common.iter().chain(keys) {
            assert!(doc.contains_key(*k), "{name}: no {k} in {doc:?}");
        }
        assert_eq!(doc["method"], name);
        assert_eq!(doc["schema_version"], 1);
        assert_eq!(doc["derivatives"], if name == "dqn" { "finite-difference" } else { "exact" });
        assert_eq!(planned.action_histogram.is_some(), name == "dqn");
        assert!(planned.plan.tau.iter().all(|x| x.is_finite()), "{name}: the finish checks ran");
    }
}

#[test]
fn every_method_reports_its_clearance_to_the_obstacles() {
    let robot = Robot::sawyer();
    let req = PlanRequest::new(line(&robot, 2.0, 0.05), Method::from_choice("nr", false, None).unwrap())
        .with_scene(Scene::thesis_spheres());
    let planned = planner::plan(&robot, &req).unwrap();
    let c = planned.clearance.as_ref().expect("per-sample clearance");
    assert_eq!(c.len(), planned.plan.trajectory.len());
    assert_eq!(planned.metrics.min_clearance_m, Some(c.iter().copied().fold(f64::INFINITY, f64::min)));
    let none = planner::plan(&robot, &PlanRequest { scene: None, ..req }).unwrap();
    assert!(none.clearance.is_none() && none.metrics.min_clearance_m.is_none());
}

#[test]
fn bad_requests_name_the_argument() {
    let robot = Robot::sawyer();
    let base = PlanRequest::new(line(&robot, 1.0, 0.1), Method::from_choice("nr", false, None).unwrap());
    let argument = |req: &PlanRequest| match planner::plan(&robot, req) {
        Err(PlanError::Request(e)) => e.argument,
        other => panic!("expected a request error, got {other:?}"),
    };
    assert_eq!(argument(&PlanRequest { schema_version: 2, ..base.clone() }), "schema_version");
    let dqn = PlanRequest { method: Method::from_choice("dqn", false, None).unwrap(), ..base.clone() };
    assert_eq!(argument(&dqn.with_rates(Rates::Bezier { order: 9 })), "derivatives");
    let mut short = base.clone();
    short.task.start_joints.pop();
    assert_eq!(argument(&short), "start_joints");
    let mut friction = base.clone();
    friction.environment.friction = -1.0;
    assert_eq!(argument(&friction), "friction");
    let tracking = TrackingOptions { max_joint_step: 0.0, ..TrackingOptions::default() };
    let nr = PlanRequest { method: Method::Nr(planner::NrMethod { tracking }), ..base };
    assert_eq!(argument(&nr), "max_joint_step");
}

#[test]
fn overrides_apply_named_options_and_name_a_misspelt_one() {
    let base = SiPoeOptions::default();
    let set = |v: Value| v.as_object().unwrap().clone();
    let o = overrides::apply(&base, &set(json!({"particles": 40, "margin": 0.03})), "SiPoeOptions").unwrap();
    assert_eq!((o.particles, o.margin), (Some(40), Some(0.03)));
    assert_eq!(SiPoeOptions { particles: base.particles, margin: base.margin, ..o }, base);
    let e = overrides::apply(&base, &set(json!({"partcles": 40})), "SiPoeOptions").unwrap_err();
    assert_eq!(e.argument, "partcles");
    assert!(e.message.contains("particles") && e.message.contains("max_iterations"), "{e}");
    let e = overrides::apply(&base, &set(json!({"margin": 0.02, "particles": "many"})), "SiPoeOptions").unwrap_err();
    assert_eq!(e.argument, "particles", "{e}");
    // A nested struct merges field by field.
    let t =
        overrides::apply(&TrackingOptions::default(), &set(json!({"ik": {"max_iterations": 7}})), "NrOptions").unwrap();
    assert_eq!(t.ik.max_iterations, 7);
    assert_eq!(t.ik.eps_omega, TrackingOptions::default().ik.eps_omega);
    assert_eq!(overrides::names(&TrackingOptions::default()), ["ik", "max_joint_step", "rate_damping"]);
}

#[test]
fn simulation_requests_round_trip_and_are_checked() {
    let robot = Robot::sawyer();
    let task = line(&robot, 1.0, 0.01);
    let mut req = SimRequest::new(Controller::Ctc, SimReference::Task { task });
    req.uncertainty = 0.02;
    let back: SimRequest = serde_json::from_str(&serde_json::to_string(&req).unwrap()).unwrap();
    assert_eq!(back, req);
    let bad = |r: SimRequest| match planner::simulate(&robot, &r) {
        Err(SimError::Request(e)) => e.argument,
        other => panic!("expected a request error, got {other:?}"),
    };
    assert_eq!(bad(SimRequest { controller: Controller::None, ..req.clone() }), "uncertainty");
    assert_eq!(bad(SimRequest { substeps: 0, ..req.clone() }), "substeps");
    let hold = SimReference::Hold { start_joints: BENT.to_vec(), times: vec![0.0, 0.1] };
    assert_eq!(bad(SimRequest::new(Controller::Ctc, hold)), "reference");
}

#[test]
fn computed_torque_with_the_exact_model_tracks_its_reference() {
    let robot = Robot::sawyer();
    let req = SimRequest::new(Controller::Ctc, SimReference::Task { task: line(&robot, 1.0, 0.01) });
    let s = planner::simulate(&robot, &req).unwrap();
    let m = &s.metrics;
    assert_eq!((m.controller, m.reference, m.samples), ("ctc", "nr plan", 101));
    // With the torque held over each sample period (control_period 0) the exact model tracks to
    // that hold's error: about a millimetre at dt = 10 ms, shrinking with the period; the default
    // 1 kHz controller along the Hermite reference does better than the 10 ms hold.
    let held = |dt: f64| {
        let r = SimRequest {
            control_period: 0.0,
            ..SimRequest::new(Controller::Ctc, SimReference::Task { task: line(&robot, 1.0, dt) })
        };
        planner::simulate(&robot, &r).unwrap().metrics.max_position_error_m
    };
    let (coarse, fine) = (held(0.01), held(0.0025));
    assert!(coarse < 2e-3, "{coarse}");
    assert!(fine < 0.5 * coarse, "{fine} vs {coarse}");
    assert!(m.max_position_error_m < coarse, "{} vs {coarse}", m.max_position_error_m);
    assert_eq!(s.plan.method, "simulate-ctc");
    assert_eq!(s.plan.tau, s.simulation.tau, "the plan carries the applied torque");
    let reference = s.reference.as_ref().unwrap();
    assert_eq!(m.plan.as_ref(), Some(&reference.plan.metrics));
    // Zero torque from the start posture: the arm falls.
    let hold = SimReference::Hold { start_joints: BENT.to_vec(), times: (0..=100).map(|k| k as f64 * 0.01).collect() };
    let fall = planner::simulate(&robot, &SimRequest::new(Controller::None, hold)).unwrap();
    assert_eq!(fall.metrics.reference, "start posture");
    assert!(fall.metrics.max_position_error_m > 0.05, "{}", fall.metrics.max_position_error_m);
}
