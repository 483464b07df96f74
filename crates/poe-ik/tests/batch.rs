//! Fleets of plans (poe_ik::batch, #21): the task generator (reproducible, within the limits,
//! reachable, obstacles clear of the start), the time budget, and the runner (the same plans
//! whatever the number of threads, failures recorded with their status).

use poe_core::Data;
use poe_ik::Robot;
use poe_ik::batch::{BatchTask, GenerateOptions, GeneratedPath, Status, generate, plan_one, run};
use poe_ik::budget;
use poe_ik::collision::CollisionChecker;
use poe_ik::planner::{self, Method, PlanRequest};
use std::sync::{Arc, Mutex};
use std::time::Duration;

fn options(count: usize, seed: u64) -> GenerateOptions {
    GenerateOptions {
        count,
        seed,
        obstacles: 2,
        methods: vec!["nr".into(), "si-poe".into(), "csa".into()],
        infeasible_fraction: 0.2,
        ..GenerateOptions::default()
    }
}

#[test]
fn generation_is_reproducible_and_prefix_stable() {
    let robot = Robot::sawyer();
    let a = generate(&robot, &options(12, 5)).unwrap();
    let b = generate(&robot, &options(12, 5)).unwrap();
    assert_eq!(a, b);
    let c = generate(&robot, &options(30, 5)).unwrap();
    assert_eq!(a[..], c[..12], "the first 12 of 30 are the set of 12");
    let d = generate(&robot, &options(12, 6)).unwrap();
    assert_ne!(a[0].start_joints, d[0].start_joints, "another seed, other tasks");
    let ids: Vec<&str> = a.iter().map(|t| t.id.as_str()).collect();
    assert_eq!(ids[..3], ["task-0000", "task-0001", "task-0002"]);
    let methods: Vec<&str> = a.iter().map(|t| t.method.as_str()).collect();
    assert_eq!(methods[..4], ["nr", "si-poe", "csa", "nr"]);
}

#[test]
fn generated_tasks_are_within_limits_reachable_and_clear_of_their_obstacles() {
    let robot = Robot::sawyer();
    let tasks = generate(&robot, &options(24, 11)).unwrap();
    let model = &robot.model;
    let mut data = Data::new(model);
    let (mut lines, mut curves, mut infeasible) = (0, 0, 0);
    for t in &tasks {
        assert!(model.within_limits(&t.start_joints), "{}: start outside the limits", t.id);
        let task = t.task(&robot).unwrap();
        let start = model.fk_space(&mut data, &t.start_joints).unwrap().translation;
        match &t.path {
            GeneratedPath::Line { .. } => {
                assert_ne!(t.method, "csa", "{}: CSA takes Bézier paths only", t.id);
                lines += 1;
            }
            GeneratedPath::Bezier { control_points } => {
                curves += 1;
                assert!((nalgebra::Vector3::from(control_points[0]) - start).norm() < 1e-12, "{}", t.id);
            }
        }
        let nr = planner::plan(&robot, &PlanRequest::new(task.clone(), Method::Nr(Default::default())));
        if t.infeasible {
            infeasible += 1;
            assert!(t.scene.obstacles.is_empty());
            let e = nr.expect_err("an infeasible task was planned");
            assert!(!e.is_input(), "{}: {e}", t.id);
            continue;
        }
        assert!(nr.is_ok(), "{}: NR cannot follow a generated path: {:?}", t.id, nr.err());
        assert_eq!(t.scene.obstacles.len(), 2, "{}", t.id);
        let checker = CollisionChecker::new(model, &robot.geometry, &t.scene);
        let c = checker.clearance(&mut data, &t.start_joints).unwrap();
        assert!(c.distance > t.scene.margin + 0.02 - 1e-12, "{}: start clearance {}", t.id, c.distance);
        for s in task.trajectory.sample_times(&task.times) {
            for o in &t.scene.obstacles {
                assert!(o.signed_distance(&s.pose.translation) >= 0.02, "{}: the tool path runs into {}", t.id, o.name);
            }
        }
        let n = (t.duration / t.dt).round();
        assert!((n * t.dt - t.duration).abs() < 1e-9 && (2.0..=4.0).contains(&t.duration), "{}", t.id);
    }
    assert!(lines > 0 && curves > 0 && infeasible > 0, "lines {lines}, curves {curves}, infeasible {infeasible}");
}

#[test]
fn bad_generator_options_are_errors_naming_them() {
    let robot = Robot::sawyer();
    let bad = [
        (GenerateOptions { methods: vec!["rrt".into()], ..GenerateOptions::default() }, "rrt"),
        (GenerateOptions { methods: vec![], ..GenerateOptions::default() }, "methods"),
        (GenerateOptions { dt: 0.0, ..GenerateOptions::default() }, "dt"),
        (GenerateOptions { duration_s: (3.0, 1.0), ..GenerateOptions::default() }, "duration"),
        (GenerateOptions { infeasible_fraction: 1.5, ..GenerateOptions::default() }, "infeasible"),
        (GenerateOptions { margin_m: f64::NAN, ..GenerateOptions::default() }, "margin"),
    ];
    for (o, word) in bad {
        let e = generate(&robot, &o).unwrap_err();
        assert!(e.to_string().contains(word), "{e}");
    }
}

#[test]
fn budgets_nest_and_restore() {
    assert!(budget::check().is_ok());
    let inner = budget::with_time_limit(Some(Duration::ZERO), || {
        let outer_expired = budget::check().is_err();
        let nested_ok = budget::with_time_limit(None, budget::check).is_ok();
        (outer_expired, nested_ok, budget::check().is_err())
    });
    assert_eq!(inner, (true, true, true));
    assert!(budget::check().is_ok(), "the budget ends with its closure");
    let e = budget::with_time_limit(Some(Duration::from_millis(5)), || {
        std::thread::sleep(Duration::from_millis(10));
        budget::check()
    });
    assert_eq!(e.unwrap_err().limit_s, 0.005);
}

fn batch_tasks(robot: &Arc<Robot>, count: usize) -> Vec<BatchTask> {
    generate(robot, &options(count, 21))
        .unwrap()
        .iter()
        .map(|g| {
            let method = Method::from_choice(&g.method, false, None).unwrap();
            let request =
                PlanRequest::new(g.task(robot).unwrap(), method).with_scene(g.scene.clone()).with_seed(g.seed);
            BatchTask { id: g.id.clone(), robot: robot.clone(), request }
        })
        .collect()
}

#[test]
fn runs_give_the_plans_of_single_calls_on_any_number_of_threads() {
    let robot = Arc::new(Robot::sawyer());
    let tasks = batch_tasks(&robot, 9);
    let collect = |jobs: usize| {
        let out = Mutex::new(Vec::new());
        let opts = poe_ik::batch::RunOptions { jobs, task_timeout: None };
        run(&tasks, &opts, &|i| i == 4, &|o| out.lock().unwrap().push(o)).unwrap();
        let mut v = out.into_inner().unwrap();
        v.sort_by_key(|o| o.index);
        v
    };
    let (one, two) = (collect(1), collect(2));
    assert_eq!(one.len(), 8, "task 4 was skipped");
    assert!(one.iter().all(|o| o.index != 4));
    for (a, b) in one.iter().zip(&two) {
        assert_eq!((a.index, &a.id, a.status, &a.message), (b.index, &b.id, b.status, &b.message));
        let alone = planner::plan(&robot, &tasks[a.index].request);
        match (&a.planned, alone) {
            (Some(p), Ok(q)) => {
                assert_eq!(p.plan.trajectory, q.plan.trajectory, "{}: threads changed the plan", a.id);
                assert_eq!(p.plan.trajectory, b.planned.as_ref().unwrap().plan.trajectory);
                assert_eq!(a.status, Status::Ok);
            }
            (None, Err(e)) => assert_eq!(a.message.as_deref(), Some(e.to_string().as_str())),
            (p, q) => panic!("{}: batch {:?} vs alone {:?}", a.id, p.is_some(), q.is_ok()),
        }
    }
    assert!(one.iter().any(|o| o.status == Status::Infeasible), "the infeasible tasks are recorded as such");
    assert!(
        one.iter().all(|o| o.status != Status::Error),
        "a generated task is valid input: {:?}",
        one.iter().map(|o| &o.message).collect::<Vec<_>>()
    );
    assert!(one.iter().any(|o| o.status == Status::Ok));
}

#[test]
fn timeouts_and_bad_requests_are_outcomes_not_failures() {
    let robot = Arc::new(Robot::sawyer());
    let mut tasks = batch_tasks(&robot, 3);
    let slow = plan_one(1, &tasks[1], Some(Duration::ZERO));
    assert_eq!(slow.status, Status::Timeout, "{:?}", slow.message);
    assert!(slow.message.unwrap().contains("time limit"));
    tasks[0].request.task.start_joints.pop();
    let bad = plan_one(0, &tasks[0], None);
    assert_eq!(bad.status, Status::Error);
    assert!(bad.message.unwrap().contains("start_joints"));
}
