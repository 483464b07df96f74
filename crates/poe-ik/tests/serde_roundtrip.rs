//! JSON round trips of the request types (tasks, scenes, geometry, every planner's options): what
//! is written reads back equal, partial option documents get the defaults, and misspelt keys or
//! invalid documents are errors naming the problem.

use poe_core::robots::sawyer;
use poe_ik::collision::{Obstacle, PartShape, RobotGeometry, Scene, Shape};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::{IkOptions, IkTask, NullSpace};
use poe_ik::learn::{DqnConfig, Optimizer};
use poe_ik::path::bezier::Bezier;
use poe_ik::path::cartesian::{OrientationLaw, PathLaw};
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::task::Task;
use poe_ik::planners::csa::{CsaOptions, CsaProblemOptions, CsaSolver, CsaStart, ReferenceOptions};
use poe_ik::planners::dqn_ik::{DqnIkOptions, Exploration, StepRule};
use poe_ik::planners::si_poe::{JointReference, Mode, SiPoeOptions};
use poe_ik::sim::Gains;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::fmt::Debug;
use std::path::Path;

/// Writes `x` as JSON, reads it back, checks equality and returns the JSON value.
fn roundtrip<T: Serialize + DeserializeOwned + PartialEq + Debug>(x: &T) -> serde_json::Value {
    let json = serde_json::to_string_pretty(x).unwrap();
    let back: T = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}\n{json}"));
    assert_eq!(&back, x, "{json}");
    serde_json::from_str(&json).unwrap()
}

fn asset(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

#[test]
fn planner_options_round_trip() {
    let v = roundtrip(&SiPoeOptions::default());
    assert_eq!(v["mode"], "default");
    assert_eq!(v["particles"], serde_json::Value::Null);
    let v = roundtrip(&SiPoeOptions::faithful());
    assert_eq!(v["mode"], "faithful");
    roundtrip(&SiPoeOptions {
        sigma_j: Some(vec![0.1; 7]),
        joint_reference: Some(JointReference::Predicted),
        margin: Some(0.02),
        constriction: Some(0.7),
        particles: Some(31),
        ..SiPoeOptions::faithful()
    });
    let v = roundtrip(&DqnIkOptions::default());
    assert_eq!(v["step"]["kind"], "adaptive");
    assert_eq!(v["exploration"]["kind"], "look-ahead");
    assert_eq!(v["fitness"], "log");
    assert_eq!(v["dqn"]["optimizer"]["kind"], "adam");
    let v = roundtrip(&DqnIkOptions::faithful());
    assert_eq!(v["exploration"], serde_json::json!({"kind": "uniform"}));
    let v = roundtrip(&CsaOptions::default());
    assert_eq!(v["q_learning"]["run"]["start"]["kind"], "random");
    roundtrip(&TrackingOptions::default());
    roundtrip(&TrackingOptions {
        ik: IkOptions {
            task: IkTask::Weighted { orientation_weight: 0.3 },
            nullspace: Some(NullSpace::mid_range(&sawyer())),
            ..IkOptions::default()
        },
        ..TrackingOptions::default()
    });
    roundtrip(&Gains::default());
    roundtrip(&CsaProblemOptions::default());
    roundtrip(&ReferenceOptions::default());
    for s in CsaSolver::ALL {
        roundtrip(&s);
    }
    assert_eq!(serde_json::to_value(CsaSolver::QLearning).unwrap(), "q-learning");
    for start in [CsaStart::DirectionGuess, CsaStart::Given([0.1, -0.2, 0.3]), CsaStart::Random { half_range_rad: 1.0 }]
    {
        roundtrip(&start);
    }
    for o in [Optimizer::Sgd, Optimizer::ADAM, Optimizer::RMSPROP] {
        roundtrip(&o);
    }
    roundtrip(&StepRule::Fixed { step_rad: 1e-4 });
    roundtrip(&Exploration::LookAhead { uniform_fraction: 0.25 });
}

#[test]
fn infinite_option_values_round_trip_as_strings() {
    let dqn = DqnConfig { grad_threshold: f64::INFINITY, ..DqnConfig::default() };
    let v = roundtrip(&dqn);
    assert_eq!(v["grad_threshold"], "inf");
    let p = CsaProblemOptions { start_tolerance_m: f64::INFINITY, ..CsaProblemOptions::default() };
    assert_eq!(roundtrip(&p)["start_tolerance_m"], "inf");
    let t = TrackingOptions { max_joint_step: f64::INFINITY, ..TrackingOptions::default() };
    assert_eq!(roundtrip(&t)["max_joint_step"], "inf");
    let mut csa = CsaOptions::default();
    csa.pso.variance_tol = f64::INFINITY;
    csa.dqn.run.variance_tol = f64::INFINITY;
    csa.dqn.agent.grad_threshold = f64::INFINITY;
    roundtrip(&csa);
}

#[test]
fn a_partial_options_document_gets_the_defaults() {
    let o: SiPoeOptions = serde_json::from_str(r#"{"mode": "faithful", "particles": 31, "seed": 7}"#).unwrap();
    assert_eq!(o, SiPoeOptions { mode: Mode::Faithful, particles: Some(31), seed: 7, ..SiPoeOptions::default() });
    let o: SiPoeOptions = serde_json::from_str("{}").unwrap();
    assert_eq!(o, SiPoeOptions::default());
    let o: DqnIkOptions = serde_json::from_str(r#"{"dqn": {"learning_rate": 0.5}, "seed": 3}"#).unwrap();
    let d = DqnIkOptions::default();
    // A nested struct left partial is filled from *its own* Default, not from the parent's value.
    assert_eq!(o, DqnIkOptions { dqn: DqnConfig { learning_rate: 0.5, ..DqnConfig::default() }, seed: 3, ..d });
    let o: CsaOptions = serde_json::from_str(r#"{"pso": {"max_iterations": 50}}"#).unwrap();
    assert_eq!(o.pso.max_iterations, 50);
    assert_eq!(o.q_learning, CsaOptions::default().q_learning);
    let o: TrackingOptions = serde_json::from_str(r#"{"ik": {"task": {"kind": "position-only"}}}"#).unwrap();
    assert_eq!(o.ik.task, IkTask::PositionOnly);
    assert_eq!(o.max_joint_step, TrackingOptions::default().max_joint_step);
    // Numbers, and the infinity strings, both read into possibly infinite fields.
    let o: TrackingOptions = serde_json::from_str(r#"{"max_joint_step": "inf", "rate_damping": 0}"#).unwrap();
    assert_eq!((o.max_joint_step, o.rate_damping), (f64::INFINITY, 0.0));
}

#[test]
fn unknown_keys_and_variants_are_errors_naming_them() {
    let err = serde_json::from_str::<SiPoeOptions>(r#"{"particels": 31}"#).unwrap_err().to_string();
    assert!(err.contains("particels"), "{err}");
    let err = serde_json::from_str::<DqnIkOptions>(r#"{"dqn": {"learning_rte": 0.1}}"#).unwrap_err().to_string();
    assert!(err.contains("learning_rte"), "{err}");
    let err = serde_json::from_str::<CsaOptions>(r#"{"pso": {"intertia": 1}}"#).unwrap_err().to_string();
    assert!(err.contains("intertia"), "{err}");
    let err = serde_json::from_str::<SiPoeOptions>(r#"{"mode": "faithfull"}"#).unwrap_err().to_string();
    assert!(err.contains("faithfull"), "{err}");
    let err = serde_json::from_str::<IkOptions>(r#"{"task": {"kind": "weighted", "orientation_wieght": 1}}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("orientation_wieght"), "{err}");
    let err = serde_json::from_str::<Scene>(
        r#"{"obstacles": [{"name": "a", "shape": {"kind": "sphere", "radius": 1, "center": [0,0,0]}, "pose": {}}]}"#,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("center"), "{err}");
}

#[test]
fn scenes_and_geometry_round_trip() {
    let v = roundtrip(&Scene::thesis_spheres());
    assert_eq!(v["obstacles"][0]["shape"], serde_json::json!({"kind": "sphere", "radius": 0.1}));
    assert_eq!(v["obstacles"][0]["pose"]["translation"], serde_json::json!([0.5, 0.0, 0.35]));
    let mut scene = Scene::thesis_spheres();
    scene.margin = 0.02;
    for shape in [
        Shape::Cuboid { half_extents: nalgebra::Vector3::new(0.1, 0.2, 0.3) },
        Shape::Capsule { radius: 0.05, half_length: 0.2 },
        Shape::Cylinder { radius: 0.05, half_length: 0.2 },
        Shape::HalfSpace,
    ] {
        scene.obstacles.push(Obstacle { name: "extra".into(), shape, pose: poe_core::Pose::IDENTITY });
    }
    let v = roundtrip(&scene);
    assert_eq!(v["obstacles"][3]["shape"]["kind"], "box");
    assert_eq!(v["obstacles"][6]["shape"]["kind"], "half-space");
    let v = roundtrip(&RobotGeometry::sawyer());
    assert!(v["parts"].as_array().unwrap().len() >= 13);
    roundtrip(&RobotGeometry::capsules_along_chain(&sawyer(), 0.05));
    let s: PartShape = serde_json::from_str(r#"{"kind": "cuboid", "half_extents": [1, 2, 3]}"#).unwrap();
    assert_eq!(s, PartShape::Cuboid { half_extents: nalgebra::Vector3::new(1.0, 2.0, 3.0) });
}

#[test]
fn tasks_from_the_shipped_files_round_trip() {
    let model = sawyer();
    for file in ["assets/paths/bezier_demo.toml", "assets/paths/thesis_line.toml", "assets/scenarios/thesis_path.toml"]
    {
        let task = poe_io::task::read(&asset(file), &model).unwrap_or_else(|e| panic!("{file}: {e}"));
        let v = roundtrip(&task);
        assert!(v["trajectory"]["path"]["kind"].is_string(), "{file}");
    }
    let task =
        Task::line(&model, &[0.0, -0.5, 0.0, 1.0, 0.0, 0.5, 0.0], [0.6, 0.1, 0.4], Some([0.0, 3.1, 0.0]), 2.0, 0.1)
            .unwrap();
    let v = roundtrip(&task);
    assert_eq!(v["trajectory"]["path"]["kind"], "line");
    assert_eq!(v["trajectory"]["orientation"]["kind"], "slerp");
    assert_eq!(v["trajectory"]["scaling"], "quintic");
    // A Task built from the screw path law and a free orientation.
    let mut t = task.clone();
    let from = model.fk_space(&mut poe_core::Data::new(&model), &task.start_joints).unwrap();
    t.trajectory.path = PathLaw::Screw { from, to: from };
    t.trajectory.orientation = OrientationLaw::Free(from.rotation);
    roundtrip(&t);
    // Samples carry every field.
    roundtrip(&task.trajectory.sample(0.7));
}

#[test]
fn bezier_and_joint_trajectories_are_checked_on_reading() {
    let b = Bezier::from_points3(&[[0.0, 0.0, 0.0], [0.1, 0.2, 0.0], [0.3, 0.0, 0.1]]).unwrap();
    let v = roundtrip(&b);
    assert_eq!(v, serde_json::json!({"control_points": [[0.0, 0.0, 0.0], [0.1, 0.2, 0.0], [0.3, 0.0, 0.1]]}));
    let err = serde_json::from_str::<Bezier>(r#"{"control_points": []}"#).unwrap_err().to_string();
    assert!(err.contains("empty"), "{err}");
    let err = serde_json::from_str::<Bezier>(r#"{"control_points": [[0, 0, 0], [1, 2]]}"#).unwrap_err().to_string();
    assert!(err.contains("control points[1] has 2 coordinates"), "{err}");
    let mut j = JointTrajectory::new(2);
    j.push(0.0, &[0.1, 0.2], &[0.0, 0.0], &[1.0, -1.0]);
    j.push(0.1, &[0.2, 0.3], &[1.0, 1.0], &[0.0, 0.0]);
    roundtrip(&j);
    let err = serde_json::from_str::<JointTrajectory>(r#"{"dof": 2, "t": [0], "q": [1], "qd": [0, 0], "qdd": [0, 0]}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("q has 1 values"), "{err}");
}
