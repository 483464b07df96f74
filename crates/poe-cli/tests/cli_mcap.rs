//! End-to-end tests of the output files: `poe plan -o FILE.mcap`, `poe simulate -o`, `poe inspect`
//! and `--report FILE.svg`. They run the built `poe` binary as a real process and read what it
//! wrote back with `poe_io::mcap`'s readers, the `mcap` crate and resvg.

use poe_core::robots::{SAWYER_JOINT_NAMES, sawyer};
use poe_core::{Data, Model};
use poe_io::mcap::PlanSummary;
use poe_io::mcap::read_joint_states;
use poe_io::mcap::read_summary;
use poe_io::mcap::read_urdf;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const POE: &str = env!("CARGO_BIN_EXE_poe");
const BEZIER_DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");
const SPHERES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/scenarios/thesis_spheres.toml");
/// The tool path of the default SI-PoE scenario (built into the binary).
const SCENARIO_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/scenarios/thesis_path.toml");

fn run(args: &[&str]) -> Output {
    Command::new(POE).args(args).output().expect("cannot start the poe binary")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A fresh, empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("poe-cli-mcap-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A CSV file's rows of numbers (header skipped).
fn read_csv(path: &Path) -> Vec<Vec<f64>> {
    let text = fs::read_to_string(path).unwrap();
    text.lines().skip(1).map(|l| l.split(',').map(|x| x.parse::<f64>().expect("not a number")).collect()).collect()
}

/// (schema, schema encoding, message encoding) per topic, as documented in poe_io::mcap.
fn layout() -> BTreeMap<&'static str, (&'static str, &'static str, &'static str)> {
    BTreeMap::from([
        ("/joint_states", ("sensor_msgs/msg/JointState", "ros2msg", "cdr")),
        ("/joint_trajectory", ("trajectory_msgs/msg/JointTrajectory", "ros2msg", "cdr")),
        ("/robot_description", ("std_msgs/msg/String", "ros2msg", "cdr")),
        ("/tf", ("foxglove.FrameTransforms", "jsonschema", "json")),
        ("/tool_pose", ("foxglove.PoseInFrame", "jsonschema", "json")),
        ("/desired_path", ("foxglove.PosesInFrame", "jsonschema", "json")),
        ("/obstacles", ("foxglove.SceneUpdate", "jsonschema", "json")),
        ("/robot_geometry", ("foxglove.SceneUpdate", "jsonschema", "json")),
        ("/clearance", ("poe.Clearance", "jsonschema", "json")),
        ("/closest_pair", ("foxglove.SceneUpdate", "jsonschema", "json")),
    ])
}

const PER_SAMPLE: [&str; 5] = ["/joint_states", "/tf", "/tool_pose", "/clearance", "/closest_pair"];

/// Every message of the file: topic, log time, publish time, payload.
fn messages(path: &Path) -> Vec<(String, u64, u64, Vec<u8>)> {
    let buf = fs::read(path).unwrap();
    mcap::MessageStream::new(&buf)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            (m.channel.topic.clone(), m.log_time, m.publish_time, m.data.into_owned())
        })
        .collect()
}

/// The channel layout of a 10 s plan of `samples` samples with obstacles (schemas, encodings,
/// message counts) and its timestamps: log time = publish time = trajectory time, monotonic per
/// channel and in the file, per-sample channels from 0 to 10 s. Returns every message.
fn check_layout_and_times(summary: &PlanSummary, mcap: &Path, samples: u64) -> Vec<(String, u64, u64, Vec<u8>)> {
    let expected = layout();
    assert_eq!(summary.channels.len(), expected.len());
    for c in &summary.channels {
        let want = expected[c.topic.as_str()];
        assert_eq!((c.schema.as_str(), c.schema_encoding.as_str(), c.message_encoding.as_str()), want, "{}", c.topic);
        let count = if PER_SAMPLE.contains(&c.topic.as_str()) { samples } else { 1 };
        assert_eq!(c.message_count, count, "{}", c.topic);
    }
    let all = messages(mcap);
    assert_eq!(all.len() as u64, 5 * samples + 5);
    assert!(all.windows(2).all(|w| w[0].1 <= w[1].1), "file order is log-time order");
    for (topic, log, publish, _) in &all {
        assert_eq!(log, publish, "{topic}");
    }
    for topic in PER_SAMPLE {
        let times: Vec<u64> = all.iter().filter(|m| m.0 == topic).map(|m| m.1).collect();
        assert!(times.windows(2).all(|w| w[0] < w[1]), "{topic}: log times not strictly increasing");
        assert_eq!((times[0], *times.last().unwrap()), (0, 10_000_000_000), "{topic}");
    }
    all
}

fn tool_position(model: &Model, q: &[f64]) -> [f64; 3] {
    let mut data = Data::new(model);
    let t = model.fk_space(&mut data, q).unwrap().translation;
    [t.x, t.y, t.z]
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// `poe plan --path bezier_demo.toml -o --csv --report --obstacles` into `dir`; returns the
/// three paths and the JSON output.
fn plan_demo(dir: &Path) -> (PathBuf, PathBuf, PathBuf, Value) {
    let (mcap, csv, svg) = (dir.join("plan.mcap"), dir.join("plan.csv"), dir.join("plan.svg"));
    let out = run(&[
        "plan",
        "--path",
        BEZIER_DEMO,
        "--obstacles",
        SPHERES,
        "-o",
        s(&mcap),
        "--csv",
        s(&csv),
        "--report",
        s(&svg),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("warning: --method nr ignores obstacles"), "{}", stderr(&out));
    let v: Value = serde_json::from_slice(&out.stdout).expect("--json output is not JSON");
    (mcap, csv, svg, v)
}

#[test]
fn plan_mcap_reads_back_and_reproduces_the_tool_path() {
    let dir = scratch("plan");
    let (mcap, csv, svg, v) = plan_demo(&dir);
    assert_eq!(files_in(&dir), ["plan.csv", "plan.mcap", "plan.svg"], "temporary files left behind");
    let outputs = &v["outputs"];
    assert_eq!(outputs["mcap"], s(&mcap));
    assert_eq!(outputs["mcap_bytes"].as_u64().unwrap(), fs::metadata(&mcap).unwrap().len());
    assert_eq!(outputs["csv"], s(&csv));
    assert_eq!(outputs["report_bytes"].as_u64().unwrap(), fs::metadata(&svg).unwrap().len());
    assert_eq!(v["obstacles"], SPHERES);
    let samples = v["samples"].as_u64().unwrap();
    assert_eq!(samples, 1001);

    // The summary: header, metadata, channels with their schemas and counts.
    let summary = read_summary(&mcap).unwrap();
    assert_eq!(summary.library, concat!("poe-cli/", env!("CARGO_PKG_VERSION")));
    assert_eq!((summary.layout.as_str(), summary.profile.as_str()), ("poe-mcap/1", ""));
    assert_eq!((summary.robot.as_str(), summary.method.as_str(), summary.dof), ("sawyer", "nr", 7));
    assert_eq!(summary.joint_names, SAWYER_JOINT_NAMES);
    assert_eq!(summary.samples, samples);
    assert_eq!(summary.seed, None);
    assert_eq!((summary.obstacles, summary.margin_m), (Some(3), Some(0.02)));
    assert!(summary.has_urdf);
    assert_eq!(summary.dt_s, Some(0.01));
    assert_eq!(summary.options["command"], "plan");
    assert_eq!(summary.options["method"], "nr");
    assert_eq!(summary.options["path"], BEZIER_DEMO);
    assert_eq!(summary.options["obstacles"], SPHERES);
    assert_eq!(summary.options["robot"], "sawyer");
    assert!(summary.options.get("duration").is_none(), "only flags given are recorded");
    assert_eq!(summary.metrics["max_position_error_m"], v["max_position_error_m"]);
    assert_eq!(summary.metrics["within_limits"], Value::Bool(true));
    let all = check_layout_and_times(&summary, &mcap, samples);

    // /joint_states decoded: names, sample times, and the very numbers of the CSV.
    let states = read_joint_states(&mcap).unwrap();
    assert_eq!(states.names, SAWYER_JOINT_NAMES);
    assert_eq!(states.t.len() as u64, samples);
    let rows = read_csv(&csv);
    assert_eq!(rows.len() as u64, samples);
    let model = sawyer();
    for (k, row) in rows.iter().enumerate() {
        assert!((states.t[k] - row[0]).abs() < 1e-9, "sample {k}: t");
        assert_eq!(states.log_time_ns[k], (row[0] * 1e9).round() as u64, "sample {k}");
        assert_eq!(states.position[k], row[1..8], "sample {k}: θ");
        assert_eq!(states.velocity[k], row[8..15], "sample {k}: θ̇");
        assert_eq!(states.effort[k], row[22..29], "sample {k}: τ");
        // poe's FK of the decoded positions is the tool position the CSV recorded.
        let p = tool_position(&model, &states.position[k]);
        assert!(dist(&p, &row[29..32]) < 1e-12, "sample {k}: {p:?} vs {:?}", &row[29..32]);
    }

    // ...and it follows the desired path of /desired_path to the planner's tolerance.
    let desired = all.iter().find(|m| m.0 == "/desired_path").unwrap();
    let desired: Value = serde_json::from_slice(&desired.3).unwrap();
    let poses = desired["poses"].as_array().unwrap();
    assert_eq!(poses.len() as u64, samples);
    let worst = poses
        .iter()
        .zip(&states.position)
        .map(|(pose, q)| {
            let d = &pose["position"];
            let want = [d["x"].as_f64().unwrap(), d["y"].as_f64().unwrap(), d["z"].as_f64().unwrap()];
            dist(&tool_position(&model, q), &want)
        })
        .fold(0.0, f64::max);
    assert!(worst <= 1e-6, "FK of the decoded positions is {worst} m off the desired path");
    let first = &poses[0]["position"];
    assert!((first["x"].as_f64().unwrap() - 0.950269).abs() < 1e-6, "{first}");

    // The obstacles are drawn, and the URDF is attached.
    let scene = all.iter().find(|m| m.0 == "/obstacles").unwrap();
    let scene: Value = serde_json::from_slice(&scene.3).unwrap();
    assert_eq!(scene["entities"].as_array().unwrap().len(), 3);
    let urdf = read_urdf(&mcap).unwrap().expect("no robot.urdf attachment");
    assert!(urdf.contains("<robot") && urdf.contains("right_j6"), "{urdf}");
    let _ = fs::remove_dir_all(&dir);
}

/// The README's main job: `poe plan -o FILE.mcap` without a task plans the default SI-PoE scenario
/// (the thesis's three spheres, assets/scenarios). Read back with poe_io::mcap, the file has
/// the documented channels and counts, trajectory-time log times, the Sawyer's joints, and
/// positions whose FK follows the scenario's tool path to SI-PoE's tolerance.
#[test]
fn default_si_poe_scenario_mcap_reads_back_and_reproduces_the_tool_path() {
    /// SI-PoE's default mode refines each waypoint to eps_position = 0.1 mm; 10× that as the
    /// bound (NR's is 1e-6 m).
    const SI_POE_TOLERANCE_M: f64 = 1e-3;
    let dir = scratch("default");
    let mcap = dir.join("demo.mcap");
    let out = run(&["plan", "-o", s(&mcap), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(files_in(&dir), ["demo.mcap"], "temporary files left behind");
    let v: Value = serde_json::from_slice(&out.stdout).expect("--json output is not JSON");
    assert_eq!(v["method"], "si-poe");
    assert_eq!(v["outputs"]["mcap_bytes"].as_u64().unwrap(), fs::metadata(&mcap).unwrap().len());
    let samples = v["samples"].as_u64().unwrap();
    assert_eq!(samples, 101, "the scenario's waypoints");

    let summary = read_summary(&mcap).unwrap();
    assert_eq!(summary.library, concat!("poe-cli/", env!("CARGO_PKG_VERSION")));
    assert_eq!((summary.layout.as_str(), summary.profile.as_str()), ("poe-mcap/1", ""));
    assert_eq!((summary.robot.as_str(), summary.method.as_str(), summary.dof), ("sawyer", "si-poe", 7));
    assert_eq!(summary.joint_names, SAWYER_JOINT_NAMES);
    assert_eq!(summary.samples, samples);
    assert!(summary.seed.is_some(), "SI-PoE records its seed");
    assert_eq!((summary.obstacles, summary.margin_m), (Some(3), Some(0.02)));
    assert!(summary.has_urdf);
    assert_eq!(summary.dt_s, Some(0.1));
    assert_eq!(summary.options, serde_json::json!({"command": "plan", "method": "si-poe", "robot": "sawyer"}));
    assert_eq!(summary.metrics["max_position_error_m"], v["max_position_error_m"]);
    assert_eq!(summary.metrics["min_clearance_m"], v["min_clearance_m"]);
    assert!(summary.metrics["min_clearance_m"].as_f64().unwrap() >= 0.02, "clear of the spheres by the margin");
    let all = check_layout_and_times(&summary, &mcap, samples);

    let states = read_joint_states(&mcap).unwrap();
    assert_eq!(states.names, SAWYER_JOINT_NAMES);
    assert_eq!(states.t.len() as u64, samples);
    for k in 0..states.t.len() {
        assert!((states.t[k] - 0.1 * k as f64).abs() < 1e-9, "sample {k}: t = {}", states.t[k]);
        assert_eq!(states.log_time_ns[k], (states.t[k] * 1e9).round() as u64, "sample {k}");
    }

    // The desired path is the scenario's, and FK of the decoded positions follows it.
    let model = sawyer();
    let task = poe_io::task::read(Path::new(SCENARIO_PATH), &model).unwrap();
    let task_samples = task.trajectory.sample_times(&task.times);
    assert_eq!(states.position[0], task.start_joints, "the plan starts at the scenario's posture");
    let desired = all.iter().find(|m| m.0 == "/desired_path").unwrap();
    let desired: Value = serde_json::from_slice(&desired.3).unwrap();
    let poses = desired["poses"].as_array().unwrap();
    assert_eq!((poses.len(), task_samples.len()), (states.t.len(), states.t.len()));
    let recorded = summary.metrics["max_position_error_m"].as_f64().unwrap();
    let mut worst = 0.0f64;
    for (k, (pose, q)) in poses.iter().zip(&states.position).enumerate() {
        let d = &pose["position"];
        let want = [d["x"].as_f64().unwrap(), d["y"].as_f64().unwrap(), d["z"].as_f64().unwrap()];
        let p = task_samples[k].pose.translation;
        assert!(dist(&want, &[p.x, p.y, p.z]) < 1e-12, "sample {k}: /desired_path is not the scenario's path");
        let e = dist(&tool_position(&model, q), &want);
        assert!(e <= recorded + 1e-9, "sample {k}: FK is {e} m off, more than the recorded max {recorded} m");
        worst = worst.max(e);
    }
    assert!((worst - recorded).abs() < 1e-12, "recorded max error {recorded} m, FK gives {worst} m");
    assert!(worst <= SI_POE_TOLERANCE_M, "FK of the decoded positions is {worst} m off the desired path");

    // /tool_pose is FK of /joint_states.
    let tool: Vec<Value> =
        all.iter().filter(|m| m.0 == "/tool_pose").map(|m| serde_json::from_slice(&m.3).unwrap()).collect();
    for (k, (tp, q)) in tool.iter().zip(&states.position).enumerate() {
        let p = &tp["pose"]["position"];
        let got = [p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap(), p["z"].as_f64().unwrap()];
        assert!(dist(&got, &tool_position(&model, q)) < 1e-12, "sample {k}");
    }

    let scene = all.iter().find(|m| m.0 == "/obstacles").unwrap();
    let scene: Value = serde_json::from_slice(&scene.3).unwrap();
    let ids: Vec<&str> = scene["entities"].as_array().unwrap().iter().map(|e| e["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["sphere 1", "sphere 2", "sphere 3"]);
    let urdf = read_urdf(&mcap).unwrap().expect("no robot.urdf attachment");
    assert!(urdf.contains("<robot") && urdf.contains("right_j6"), "{urdf}");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn inspect_prints_the_summary_as_text_and_json() {
    let dir = scratch("inspect");
    let (mcap, ..) = plan_demo(&dir);
    let out = run(&["inspect", s(&mcap)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for want in [
        "robot:     sawyer (7 joints: right_j0,",
        "method:    nr (seed none, options {",
        "samples:   1001 over 10 s (dt 0.01 s)",
        "errors:    position max",
        "clearance: ",
        " m (margin 0.02 m)",
        "limits:    within limits yes",
        "/joint_states        sensor_msgs/msg/JointState",
        "1001 msgs",
        "/obstacles",
        "robot.urdf (application/xml,",
    ] {
        assert!(text.contains(want), "{want:?} not in\n{text}");
    }
    assert!(text.ends_with('\n'));

    let out = run(&["inspect", s(&mcap), "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["file"], s(&mcap));
    let mut expected = serde_json::to_value(read_summary(&mcap).unwrap()).unwrap();
    expected.as_object_mut().unwrap().insert("file".into(), s(&mcap).into());
    // Every JSON output carries its notes (none here).
    expected.as_object_mut().unwrap().insert("notes".into(), Value::Array(Vec::new()));
    assert_eq!(v, expected);
    assert_eq!(v["samples"], 1001);
    assert_eq!(v["has_urdf"], true);
    assert_eq!(v["channels"].as_array().unwrap().len(), 10);
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(keys[..4], ["file", "file_bytes", "library", "profile"], "stable key order");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn inspect_rejects_truncated_corrupt_and_foreign_files() {
    let dir = scratch("corrupt");
    let (mcap, csv, ..) = plan_demo(&dir);
    let bytes = fs::read(&mcap).unwrap();
    let truncated = dir.join("truncated.mcap");
    fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let tail_cut = dir.join("tail_cut.mcap");
    fs::write(&tail_cut, &bytes[..bytes.len() - 9]).unwrap();
    let flipped = dir.join("flipped.mcap");
    let mut b = bytes.clone();
    let k = b.len() - 200;
    b[k..k + 16].fill(0xff);
    fs::write(&flipped, &b).unwrap();
    // Zeros in the middle of a chunk: the summary is intact, the data is not.
    let damaged = dir.join("damaged.mcap");
    let mut b = bytes.clone();
    let k = b.len() / 2;
    b[k..k + 64].fill(0);
    fs::write(&damaged, &b).unwrap();
    let empty = dir.join("empty.mcap");
    fs::write(&empty, b"").unwrap();
    let missing = dir.join("missing.mcap");
    // A valid MCAP file that poe did not write.
    let foreign = dir.join("foreign.mcap");
    {
        let mut w = mcap::Writer::new(std::io::BufWriter::new(fs::File::create(&foreign).unwrap())).unwrap();
        let ch = w.add_channel(0, "/chatter", "json", &BTreeMap::new()).unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader { channel_id: ch, sequence: 0, log_time: 0, publish_time: 0 },
            b"{}",
        )
        .unwrap();
        w.finish().unwrap();
    }
    let cases: [(&Path, &str); 8] = [
        (&truncated, "is truncated: it ends at byte"),
        (&tail_cut, "is truncated: it ends at byte"),
        (&flipped, "is damaged: "),
        (&damaged, "is damaged: the chunk at byte"),
        (&empty, "is empty (0 bytes), not an MCAP file"),
        (&missing, "cannot read"),
        (&csv, "is not an MCAP file (it does not start with the MCAP magic bytes)"),
        (&foreign, "is not a poe plan file"),
    ];
    for (path, message) in cases {
        for json in [false, true] {
            let mut args = vec!["inspect", s(path)];
            if json {
                args.push("--json");
            }
            let out = run(&args);
            let e = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {e}");
            assert!(out.stdout.is_empty(), "{args:?}");
            assert!(e.starts_with("error: ") && e.contains(s(path)) && e.contains(message), "{args:?}: {e}");
        }
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn simulate_writes_the_simulated_motion_as_a_plan_file() {
    let dir = scratch("simulate");
    let (mcap, csv, svg) = (dir.join("ctc.mcap"), dir.join("ctc.csv"), dir.join("ctc.svg"));
    let args = ["simulate", "--controller", "ctc", "--path", BEZIER_DEMO, "--uncertainty", "0.02", "--seed", "3"];
    let out = run(&[&args[..], &["-o", s(&mcap), "--csv", s(&csv), "--report", s(&svg), "--json"]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outputs"]["mcap"], s(&mcap));
    assert_eq!(files_in(&dir), ["ctc.csv", "ctc.mcap", "ctc.svg"]);
    let summary = read_summary(&mcap).unwrap();
    assert_eq!(summary.method, "simulate-ctc");
    assert_eq!(summary.seed, Some(3));
    assert_eq!(summary.samples, 1001);
    assert_eq!(summary.options["controller"], "ctc");
    assert_eq!(summary.options["uncertainty"], 0.02);
    assert_eq!(summary.options["substeps"], 2);
    assert_eq!(summary.metrics["max_position_error_m"], v["max_position_error_m"]);
    assert_eq!(summary.metrics["peak_torque"], v["max_torque"]);
    assert!(summary.metrics["max_joint_error_deg"].as_f64().unwrap() > 0.0);
    assert_eq!(summary.metrics["schema_version"], 1);
    assert_eq!(summary.request["controller"], "ctc", "the SimRequest is recorded");
    // /joint_states carries the plant's motion and the applied torque: the CSV's numbers.
    let states = read_joint_states(&mcap).unwrap();
    let rows = read_csv(&csv);
    assert_eq!(states.t.len(), rows.len());
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(states.position[k], row[1..8], "sample {k}");
        assert_eq!(states.effort[k], row[22..29], "sample {k}");
    }

    // Zero torque from a bent posture, no task: the reference is the start pose held still.
    let none = dir.join("none.mcap");
    let out = run(&[
        "simulate",
        "--controller",
        "none",
        "--duration",
        "1",
        "--dt",
        "0.01",
        "--start-joints",
        "0,-0.3,0,0.6,0,-0.3,0",
        "-o",
        s(&none),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains(&format!("MCAP written to {}", s(&none))), "{}", stdout(&out));
    let summary = read_summary(&none).unwrap();
    assert_eq!((summary.method.as_str(), summary.samples, summary.seed), ("simulate-none", 101, None));
    assert!(summary.metrics["max_position_error_m"].as_f64().unwrap() > 1e-3, "the arm falls");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_failed_plan_leaves_no_output_file() {
    let dir = scratch("failed");
    let (mcap, csv, svg) = (dir.join("p.mcap"), dir.join("p.csv"), dir.join("p.svg"));
    let out = run(&["plan", "--to", "3,0,0", "-o", s(&mcap), "--csv", s(&csv), "--report", s(&svg)]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("planning failed"), "{}", stderr(&out));
    assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn unwritable_output_paths_exit_2_before_planning() {
    let dir = scratch("unwritable");
    let nowhere = dir.join("no-such-dir").join("p.mcap");
    let csv = dir.join("p.csv");
    let cases: Vec<(Vec<String>, String)> = vec![
        (vec!["-o".into(), s(&nowhere).into()], format!("-o {}: cannot write the file: the directory", s(&nowhere))),
        (vec!["--out".into(), s(&dir).into()], format!("-o {}: is a directory", s(&dir))),
        (vec!["--report".into(), s(&nowhere).into()], format!("--report {}", s(&nowhere))),
        (vec!["-o".into(), s(&csv).into(), "--csv".into(), s(&csv).into()], "-o and --csv name the same file".into()),
    ];
    for (extra, message) in cases {
        for command in [&["plan", "--to", "0.6,0.3,0.6"][..], &["simulate", "--controller", "none", "--dt", "0.1"][..]]
        {
            let args: Vec<&str> = command.iter().copied().chain(extra.iter().map(String::as_str)).collect();
            let out = run(&args);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
            assert!(stderr(&out).contains(&message), "{args:?}: expected {message:?} in {}", stderr(&out));
            assert!(files_in(&dir).is_empty(), "{args:?}: {:?}", files_in(&dir));
        }
    }
    let _ = fs::remove_dir_all(&dir);
}

/// The --report SVG: well-formed, with its panel titles, and drawn (rendered with resvg, which
/// draws no text without fonts: the curves, axes and grid must be there).
#[test]
fn report_svg_is_well_formed_and_renders_non_blank() {
    let dir = scratch("report");
    let (_, _, svg, _) = plan_demo(&dir);
    let text = fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
    for title in ["Joint angles", "Joint velocities", "Joint accelerations", "Joint torques", "Tool position error"] {
        assert!(text.contains(&format!(">{title}<")) || text.contains(&format!(">\n{title}\n<")), "no panel {title:?}");
    }
    // NR does not avoid the obstacles, but every method reports its clearance to them.
    assert!(text.contains("Minimum clearance"), "no clearance panel");
    for name in SAWYER_JOINT_NAMES {
        assert!(text.contains(name), "legend has no {name}");
    }
    assert!(text.contains("stroke-dasharray") || text.matches("<polyline").count() > 40, "no dashed limit lines");
    let tree = resvg::usvg::Tree::from_str(&text, &resvg::usvg::Options::default()).expect("SVG is not well formed");
    let size = tree.size().to_int_size();
    assert!(size.width() >= 1000 && size.height() >= 800, "{size:?}");
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
    if let Ok(keep) = std::env::var("POE_KEEP_REPORT_PNG") {
        pixmap.save_png(keep).unwrap();
    }
    let pixels = pixmap.pixels();
    let drawn = pixels.iter().filter(|p| p.alpha() > 0 && (p.red() < 240 || p.green() < 240 || p.blue() < 240)).count();
    let share = drawn as f64 / pixels.len() as f64;
    assert!(share > 0.02, "only {:.2} % of the pixels are drawn", share * 100.0);
    // Distinct colours (4 bits per channel) with at least 100 pixels each: the 7 joint colours,
    // the error curve, axes and grid.
    let mut colours: BTreeMap<(u8, u8, u8), usize> = BTreeMap::new();
    for p in pixels {
        *colours.entry((p.red() >> 4, p.green() >> 4, p.blue() >> 4)).or_default() += 1;
    }
    let distinct = colours.values().filter(|&&n| n >= 100).count();
    assert!(distinct >= 9, "only {distinct} distinct colours: {colours:?}");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn json_stays_clean_and_quiet_silences_notes() {
    let dir = scratch("quiet");
    let mcap = dir.join("q.mcap");
    let args = ["plan", "--to", "0.6,0.3,0.6", "--seed", "7", "-o", s(&mcap), "--json"];
    let out = run(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON document");
    // In JSON the notes are the document's "notes", not stderr lines.
    let notes = doc["notes"].as_array().unwrap();
    assert!(notes.iter().any(|n| n.as_str().unwrap().starts_with("--seed is ignored")), "{notes:?}");
    let e = stderr(&out);
    assert!(!e.contains("note:"), "{e}");
    assert!(!e.contains('\r') && !e.contains('\u{1b}'), "progress drawn on a non-terminal stderr: {e:?}");
    let out = run(&[&args[..], &["-q"]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
    let quiet: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(quiet["samples"], 1001);
    // Warnings survive -q.
    let out = run(&["plan", "-q", "--to", "0.6,0.3,0.6", "--obstacles", SPHERES]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).starts_with("warning: --method nr ignores obstacles"), "{}", stderr(&out));
    let _ = fs::remove_dir_all(&dir);
}

/// On a terminal (a pseudo-terminal from `script`, where available) the spinner is drawn on
/// stderr, and -q removes it.
#[test]
fn spinner_shows_on_a_terminal_unless_quiet() {
    if Command::new("script").arg("--version").output().is_err() {
        eprintln!("skipped: no `script` command to make a pseudo-terminal");
        return;
    }
    let dir = scratch("tty");
    let under_tty = |quiet: bool| -> String {
        let q = if quiet { " -q" } else { "" };
        // Only stderr goes to the terminal; stdout to a file.
        let cmd = format!(
            "'{POE}' simulate --controller ctc --path '{BEZIER_DEMO}' --json{q} > '{}'",
            s(&dir.join("stdout.json"))
        );
        let out = Command::new("script").args(["-qec", &cmd, "/dev/null"]).output().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let json: Value = serde_json::from_slice(&fs::read(dir.join("stdout.json")).unwrap()).unwrap();
        assert_eq!(json["controller"], "ctc");
        stdout(&out)
    };
    let shown = under_tty(false);
    assert!(shown.contains("simulating (computed torque)"), "{shown:?}");
    let quiet = under_tty(true);
    assert!(!quiet.contains("simulating") && !quiet.contains('\r'), "{quiet:?}");
    let _ = fs::remove_dir_all(&dir);
}
