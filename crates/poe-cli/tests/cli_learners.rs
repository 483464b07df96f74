//! End-to-end tests of the learning methods in the real `poe` binary: `poe plan --method dqn`
//! (DQN-IK, ch. 6) and `poe plan --method csa` (constant-screw-axis fits, ch. 4) — their JSON
//! fields, their MCAP files read back, seeds, and their input errors.

use poe_core::Data;
use poe_core::robots::sawyer;
use poe_io::mcap::read_joint_states;
use poe_io::mcap::read_summary;
use serde_json::Value;
use std::process::{Command, Output};

const POE: &str = env!("CARGO_BIN_EXE_poe");
const BEZIER_DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");

fn run(args: &[&str]) -> Output {
    Command::new(POE).args(args).output().expect("cannot start the poe binary")
}

fn json(args: &[&str]) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let out = run(&all);
    assert!(out.status.success(), "poe {all:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("poe {all:?}: invalid JSON ({e})"))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("poe-cli-learners-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn dqn_plans_the_default_path_within_5_mm_and_writes_its_histogram() {
    let file = tmp("dqn.mcap");
    let v = json(&["plan", "--method", "dqn", "--seed", "4", "-o", file.to_str().unwrap()]);
    assert_eq!(v["method"], "dqn");
    assert_eq!(num(&v["samples"]), 101.0, "the learners' default path has 100 segments");
    assert!(num(&v["max_position_error_m"]) <= 0.005, "{}", v["max_position_error_m"]);
    assert!(num(&v["max_fitness"]) <= 0.005);
    let actions = num(&v["actions"]);
    assert!(actions > 0.0);
    let per_joint = v["joint_action_counts"].as_array().unwrap();
    assert_eq!(per_joint.len(), 7);
    for c in per_joint {
        let c: Vec<f64> = c.as_array().unwrap().iter().map(num).collect();
        assert_eq!(c.len(), 3);
        assert_eq!(c.iter().sum::<f64>(), actions, "each action moves or holds every joint once");
    }
    assert!(!v["top_actions"].as_array().unwrap().is_empty());
    // The MCAP file: the same layout as every method, the full histogram in the metrics record.
    let s = read_summary(&file).unwrap();
    assert_eq!(s.method, "dqn");
    assert_eq!(s.seed, Some(4));
    assert_eq!(s.samples, 101);
    let hist: Vec<f64> = s.metrics["action_histogram"].as_array().unwrap().iter().map(num).collect();
    assert_eq!(hist.len(), 2187);
    assert_eq!(hist.iter().sum::<f64>(), actions);
    // Decoded joint states reproduce the tool path through poe's FK within the goal.
    let js = read_joint_states(&file).unwrap();
    let model = sawyer();
    let mut data = Data::new(&model);
    let task = poe_io::task::read(std::path::Path::new(BEZIER_DEMO), &model).unwrap();
    for (k, &t) in js.t.iter().enumerate() {
        let q = &js.position[k];
        let p = model.fk_space(&mut data, q).unwrap().translation;
        let d = task.trajectory.sample(t).pose.translation;
        assert!((p - d).norm() <= 0.005 + 1e-9, "sample {k} (t = {t}): {} m from the path", (p - d).norm());
    }
    // Another seed, another joint trajectory for the same path.
    let w = json(&["plan", "--method", "dqn", "--seed", "5"]);
    assert_ne!(v["final_joints"], w["final_joints"]);
    let _ = std::fs::remove_file(&file);
}

#[test]
fn dqn_follows_a_path_file_and_rejects_nr_only_flags() {
    // Every sample of a path file is a waypoint: the demo path with dt = 0.2 s has 51.
    let path = tmp("demo_dt02.toml");
    let text = std::fs::read_to_string(BEZIER_DEMO).unwrap().replace("dt = 0.01 ", "dt = 0.2 ");
    assert!(text.contains("dt = 0.2 "));
    std::fs::write(&path, text).unwrap();
    let v = json(&["plan", "--method", "dqn", "--path", path.to_str().unwrap()]);
    assert_eq!(num(&v["samples"]), 51.0);
    assert!(num(&v["max_position_error_m"]) <= 0.005);
    // Without a task, --dt sets the default path's waypoints.
    let v = json(&["plan", "--method", "dqn", "--dt", "0.5"]);
    assert_eq!(num(&v["samples"]), 21.0);
    let out = run(&["plan", "--method", "dqn", "--derivatives", "bezier"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--derivatives: Bézier rates do not apply to method dqn"));
    let out = run(&["plan", "--method", "nr", "--faithful", "--path", BEZIER_DEMO]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--faithful: applies to methods si-poe and dqn only"));
}

#[test]
fn csa_fits_the_default_path_and_plans_the_screw_motion() {
    let file = tmp("csa.mcap");
    let v = json(&["plan", "--method", "csa", "--seed", "2", "-o", file.to_str().unwrap()]);
    assert_eq!(v["method"], "csa");
    assert_eq!(v["solver"], "pso");
    let angles: Vec<f64> = v["csa_angles_rad"].as_array().unwrap().iter().map(num).collect();
    assert_eq!(angles.len(), 3);
    assert!(angles.iter().all(|a| a.abs() <= std::f64::consts::PI));
    let (e, e0) = (num(&v["fitness"]), num(&v["start_fitness"]));
    assert!(e > 0.0 && e <= e0, "fitness {e} from {e0}");
    assert!(num(&v["iterations"]) >= 1.0);
    assert!(num(&v["fit_time_s"]) > 0.0 && num(&v["compute_time_s"]) >= num(&v["fit_time_s"]));
    // The screw motion is not the Bézier path (E > 0) but the IK follows the screw exactly.
    assert!(num(&v["max_bezier_deviation_m"]) > 1e-3);
    assert!(num(&v["max_position_error_m"]) < 1e-6);
    assert!(num(&v["max_orientation_error_rad"]) < 1e-6, "the CSA motion turns the tool and NR tracks it");
    let s = read_summary(&file).unwrap();
    assert_eq!(s.method, "csa");
    assert_eq!(s.seed, Some(2));
    assert_eq!(s.options["solver"], Value::Null, "--solver not given");
    assert_eq!(s.options["method"], "csa");
    let m_angles: Vec<f64> = s.metrics["csa_angles_rad"].as_array().unwrap().iter().map(num).collect();
    assert_eq!(m_angles, angles);
    let _ = std::fs::remove_file(&file);
    // Q-learning reaches about the same screw on this path; the solver is recorded.
    let q = json(&["plan", "--method", "csa", "--solver", "q"]);
    assert_eq!(q["solver"], "q-learning");
    assert!(num(&q["fitness"]) <= 1.05 * e, "Q-learning {} vs PSO {e}", q["fitness"]);
}

#[test]
fn csa_rejects_tasks_it_cannot_fit() {
    let out = run(&["plan", "--method", "csa", "--to", "0.6,0.3,0.6"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("Bézier path"));
    let out = run(&["plan", "--method", "nr", "--solver", "q", "--path", BEZIER_DEMO]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--solver: applies to method csa only"));
    let out = run(&["plan", "--method", "csa", "--solver", "sgd"]);
    assert_eq!(out.status.code(), Some(2));
}
