//! MCAP plan files: written by `poe_io::mcap::write_plan`, read back here with the `mcap` and
//! `cdr` crates directly (not through the module's readers) and through the module's readers.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use poe_core::{Data, Environment, Model, Pose, robots};
use poe_ik::collision::Scene;
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;
use poe_ik::plan::Plan;
use poe_io::mcap as mcap_io;
use poe_io::mcap::McapError;
use poe_io::mcap::McapMeta;
use poe_io::mcap::topic;
use poe_io::urdf;
use serde::Deserialize;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const BENT: [f64; 7] = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];

/// A tracked 1 s line from the bent posture with `samples` samples.
fn demo_plan(model: &Model, samples: usize) -> Plan {
    let a = model.fk_space(&mut Data::new(model), &BENT).unwrap();
    let b = Pose::new(a.rotation, a.translation + Vector3::new(-0.1, 0.08, 0.1));
    let duration = 1.0;
    let traj = CartesianTrajectory::line(&a, &b, duration, TimeScaling::Quintic);
    let times = sample_times(duration, duration / (samples - 1) as f64).unwrap();
    let (jt, task) = track(model, &traj, &times, &BENT, &TrackingOptions::default()).unwrap();
    let names = model.joints().iter().map(|j| j.name.to_string()).collect();
    Plan::evaluate(
        model,
        poe_ik::plan::Label { method: "nr", joint_names: names, compute_time_s: 0.25 },
        jt,
        &task,
        &Environment::default(),
        true,
    )
    .unwrap()
}

fn all_shapes() -> Scene {
    poe_io::obstacles::parse(
        r#"
margin = 0.02
[[obstacle]]
name = "ball"
shape = "sphere"
center = [0.5, -0.5, 0.3]
radius = 0.1
[[obstacle]]
name = "crate"
shape = "box"
center = [0.6, 0.5, 0.1]
half_extents = [0.1, 0.2, 0.05]
rpy = [0.0, 0.0, 0.3]
[[obstacle]]
name = "pole"
shape = "capsule"
center = [-0.3, -0.4, 0.3]
radius = 0.05
half_length = 0.2
[[obstacle]]
name = "drum"
shape = "cylinder"
center = [-0.3, 0.4, 0.3]
radius = 0.08
half_length = 0.15
[[obstacle]]
name = "table"
shape = "half_space"
point = [0.0, 0.0, -0.05]
normal = [0.0, 0.0, 1.0]
"#,
        "test scene",
    )
    .unwrap()
}

fn meta() -> McapMeta {
    let mut m = McapMeta::new("sawyer", "poe-test/0.0.0");
    m.seed = Some(7);
    m.options = json!({"dt": 0.01, "max_joint_step": 0.25});
    m.extra_metrics.insert("min_clearance_m".to_string(), json!(0.125));
    m
}

/// A fresh, empty directory for one test.
fn tmp_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("mcap_io-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[derive(Deserialize)]
struct Time {
    sec: i32,
    nanosec: u32,
}
#[derive(Deserialize)]
struct Header {
    stamp: Time,
    frame_id: String,
}
#[derive(Deserialize)]
struct JointState {
    header: Header,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}
#[derive(Deserialize)]
struct Point {
    positions: Vec<f64>,
    velocities: Vec<f64>,
    accelerations: Vec<f64>,
    effort: Vec<f64>,
    time_from_start: Time,
}
#[derive(Deserialize)]
struct JointTrajectory {
    header: Header,
    joint_names: Vec<String>,
    points: Vec<Point>,
}
#[derive(Deserialize)]
struct RosString {
    data: String,
}

struct Msg {
    log_time: u64,
    publish_time: u64,
    data: Vec<u8>,
}

/// All messages by topic, in file order.
fn messages(buf: &[u8]) -> BTreeMap<String, Vec<Msg>> {
    let mut out: BTreeMap<String, Vec<Msg>> = BTreeMap::new();
    let mut last = 0;
    for m in mcap::MessageStream::new(buf).unwrap() {
        let m = m.unwrap();
        assert!(m.log_time >= last, "log times must not decrease across the file");
        last = m.log_time;
        out.entry(m.channel.topic.clone()).or_default().push(Msg {
            log_time: m.log_time,
            publish_time: m.publish_time,
            data: m.data.into_owned(),
        });
    }
    out
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

fn stamp_ns(v: &Value) -> u64 {
    v["sec"].as_u64().unwrap() * 1_000_000_000 + v["nsec"].as_u64().unwrap()
}

fn pose_of(position: &Value, q: &Value) -> Pose {
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
    let uq = UnitQuaternion::new_normalize(Quaternion::new(f(q, "w"), f(q, "x"), f(q, "y"), f(q, "z")));
    Pose::new(uq.to_rotation_matrix().into_inner(), Vector3::new(f(position, "x"), f(position, "y"), f(position, "z")))
}

fn assert_pose_close(a: &Pose, b: &Pose, tol: f64, what: &str) {
    let dp = (a.translation - b.translation).norm();
    let dr = (a.rotation - b.rotation).abs().max();
    assert!(dp <= tol && dr <= tol, "{what}: position off by {dp:e}, rotation by {dr:e}");
}

#[test]
fn a_written_plan_reads_back_with_its_layout_and_values() {
    let model = robots::sawyer();
    let plan = demo_plan(&model, 51);
    let scene = all_shapes();
    let dir = tmp_dir("roundtrip");
    let path = dir.join("plan.mcap");
    let written = mcap_io::write_plan(&path, &model, &plan, Some(&scene), &meta()).unwrap();
    assert_eq!(entries(&dir), ["plan.mcap"]);
    let buf = std::fs::read(&path).unwrap();
    assert_eq!(written.bytes, buf.len() as u64);
    let n_samples = plan.trajectory.len();
    assert_eq!(n_samples, 51);

    // Header, chunks, channels, schemas, counts.
    match mcap::read::LinearReader::new(&buf).unwrap().next().unwrap().unwrap() {
        mcap::records::Record::Header(h) => {
            assert_eq!(h.library, "poe-test/0.0.0");
            assert_eq!(h.profile, "");
        }
        other => panic!("first record is {other:?}"),
    }
    let summary = mcap::Summary::read(&buf).unwrap().expect("a summary section");
    assert!(!summary.chunk_indexes.is_empty());
    assert!(summary.chunk_indexes.iter().all(|c| c.compression == "zstd"));
    let expected = [
        (topic::JOINT_STATES, "sensor_msgs/msg/JointState", "ros2msg", "cdr", n_samples),
        (topic::JOINT_TRAJECTORY, "trajectory_msgs/msg/JointTrajectory", "ros2msg", "cdr", 1),
        (topic::ROBOT_DESCRIPTION, "std_msgs/msg/String", "ros2msg", "cdr", 1),
        (topic::TF, "foxglove.FrameTransforms", "jsonschema", "json", n_samples),
        (topic::TOOL_POSE, "foxglove.PoseInFrame", "jsonschema", "json", n_samples),
        (topic::DESIRED_PATH, "foxglove.PosesInFrame", "jsonschema", "json", 1),
        (topic::OBSTACLES, "foxglove.SceneUpdate", "jsonschema", "json", 1),
        // The metadata has no geometry: an empty scene of link shapes, and no clearance.
        (topic::ROBOT_GEOMETRY, "foxglove.SceneUpdate", "jsonschema", "json", 1),
    ];
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(summary.channels.len(), expected.len());
    assert_eq!(written.messages, stats.message_count);
    for (topic, schema, schema_encoding, encoding, count) in expected {
        let (id, c) = summary.channels.iter().find(|(_, c)| c.topic == topic).unwrap_or_else(|| panic!("{topic}"));
        let s = c.schema.as_ref().unwrap();
        assert_eq!(
            (s.name.as_str(), s.encoding.as_str(), c.message_encoding.as_str()),
            (schema, schema_encoding, encoding)
        );
        if schema_encoding == "jsonschema" {
            let js: Value = serde_json::from_slice(&s.data).unwrap();
            assert_eq!(js["title"], schema);
            assert_eq!(js["type"], "object");
        } else {
            assert!(std::str::from_utf8(&s.data).unwrap().contains(if topic == topic::ROBOT_DESCRIPTION {
                "string data"
            } else {
                "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec"
            }));
        }
        assert_eq!(stats.channel_message_counts[id], count as u64, "{topic}");
    }

    // Times: per-sample topics at the sample times, once topics at t0; publish = log time.
    let msgs = messages(&buf);
    let times: Vec<u64> = plan.trajectory.t.iter().map(|&t| ns(t)).collect();
    assert_eq!(times[0], 0);
    assert!(times.windows(2).all(|w| w[0] < w[1]));
    for (topic, list) in &msgs {
        for m in list {
            assert_eq!(m.publish_time, m.log_time, "{topic}");
        }
        let logs: Vec<u64> = list.iter().map(|m| m.log_time).collect();
        if list.len() == 1 {
            assert_eq!(logs, [times[0]], "{topic}");
        } else {
            assert_eq!(logs, times, "{topic}");
        }
    }

    // /joint_states: names, bit-exact positions, velocities and torques, stamps.
    for (k, m) in msgs[topic::JOINT_STATES].iter().enumerate() {
        assert_eq!(&m.data[..4], &[0, 1, 0, 0], "CDR little-endian encapsulation header");
        let js: JointState = cdr::deserialize(&m.data).unwrap();
        assert_eq!(js.name, plan.joint_names);
        assert_eq!(js.name[0], "right_j0");
        assert_eq!(js.position, plan.trajectory.q(k));
        assert_eq!(js.velocity, plan.trajectory.qd(k));
        assert_eq!(js.effort, plan.tau(k));
        assert_eq!(js.header.stamp.sec as u64 * 1_000_000_000 + js.header.stamp.nanosec as u64, m.log_time);
        assert_eq!(js.header.frame_id, "");
    }

    // /joint_trajectory: every sample, bit-exact, time_from_start = t − t0.
    let jt: JointTrajectory = cdr::deserialize(&msgs[topic::JOINT_TRAJECTORY][0].data).unwrap();
    assert_eq!((jt.header.stamp.sec, jt.header.stamp.nanosec), (0, 0));
    assert_eq!(jt.joint_names, plan.joint_names);
    assert_eq!(jt.points.len(), n_samples);
    for (k, p) in jt.points.iter().enumerate() {
        assert_eq!(p.positions, plan.trajectory.q(k));
        assert_eq!(p.velocities, plan.trajectory.qd(k));
        assert_eq!(p.accelerations, plan.trajectory.qdd(k));
        assert_eq!(p.effort, plan.tau(k));
        assert_eq!(p.time_from_start.sec as u64 * 1_000_000_000 + p.time_from_start.nanosec as u64, times[k]);
    }

    // /tf: the chain world → base → right_l0 … right_l6 → tool reproduces the tool pose; the
    // decoded positions reproduce /tool_pose through poe's FK.
    let mut data = Data::new(&model);
    for (k, m) in msgs[topic::TF].iter().enumerate() {
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        let mut parent_of = BTreeMap::new();
        for tr in v["transforms"].as_array().unwrap() {
            assert_eq!(stamp_ns(&tr["timestamp"]), m.log_time);
            let child = tr["child_frame_id"].as_str().unwrap().to_string();
            let parent = tr["parent_frame_id"].as_str().unwrap().to_string();
            parent_of.insert(child, (parent, pose_of(&tr["translation"], &tr["rotation"])));
        }
        assert_eq!(parent_of.len(), 1 + 7 + 1);
        assert_eq!(parent_of["base"].0, "world");
        assert_eq!(parent_of["right_l0"].0, "base");
        assert_eq!(parent_of["right_l3"].0, "right_l2");
        assert_eq!(parent_of["tool"].0, "right_l6");
        let mut frame = "tool".to_string();
        let mut pose = Pose::IDENTITY;
        while frame != "world" {
            let (parent, rel) = &parent_of[&frame];
            pose = rel.mul(&pose);
            frame = parent.clone();
        }
        assert_pose_close(&pose, &plan.achieved[k], 1e-12, "tf chain vs achieved pose");
        let q = plan.trajectory.q(k);
        model.fk_all(&mut data, q).unwrap();
        let mut l3 = Pose::IDENTITY;
        for f in ["right_l3", "right_l2", "right_l1", "right_l0", "base"] {
            l3 = parent_of[f].1.mul(&l3);
        }
        assert_pose_close(&l3, data.joint_frame_pose(3), 1e-12, "tf chain vs joint frame 4");
    }
    let js = mcap_io::read_joint_states(&path).unwrap();
    for (k, m) in msgs[topic::TOOL_POSE].iter().enumerate() {
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        assert_eq!(stamp_ns(&v["timestamp"]), m.log_time);
        assert_eq!(v["frame_id"], "base");
        let pose = pose_of(&v["pose"]["position"], &v["pose"]["orientation"]);
        let fk = model.fk_space(&mut data, &js.position[k]).unwrap();
        assert_eq!(pose.translation, fk.translation, "JSON floats round-trip exactly");
        assert_pose_close(&pose, &fk, 1e-12, "tool pose vs FK of the decoded positions");
    }

    // /desired_path: the whole path once.
    let v: Value = serde_json::from_slice(&msgs[topic::DESIRED_PATH][0].data).unwrap();
    assert_eq!(v["frame_id"], "base");
    assert_eq!(stamp_ns(&v["timestamp"]), 0);
    let poses = v["poses"].as_array().unwrap();
    assert_eq!(poses.len(), n_samples);
    for (p, d) in poses.iter().zip(&plan.desired) {
        let pose = pose_of(&p["position"], &p["orientation"]);
        assert_eq!(pose.translation, d.translation);
        assert_pose_close(&pose, d, 1e-12, "desired path");
    }
    let last = poses.last().unwrap();
    assert_eq!(pose_of(&last["position"], &last["orientation"]).translation, plan.desired[n_samples - 1].translation);

    // /obstacles: one entity per obstacle, primitives by shape.
    let v: Value = serde_json::from_slice(&msgs[topic::OBSTACLES][0].data).unwrap();
    let entities = v["entities"].as_array().unwrap();
    assert_eq!(entities.len(), 5);
    let count = |e: &Value, k: &str| e[k].as_array().unwrap().len();
    let shape_counts: Vec<(&str, usize, usize, usize)> = entities
        .iter()
        .map(|e| {
            assert_eq!(e["frame_id"], "base");
            assert_eq!(stamp_ns(&e["timestamp"]), 0);
            (e["id"].as_str().unwrap(), count(e, "spheres"), count(e, "cubes"), count(e, "cylinders"))
        })
        .collect();
    assert_eq!(
        shape_counts,
        [("ball", 1, 0, 0), ("crate", 0, 1, 0), ("pole", 2, 0, 1), ("drum", 0, 0, 1), ("table", 0, 1, 0)]
    );
    assert_eq!(entities[0]["spheres"][0]["size"], json!({"x": 0.2, "y": 0.2, "z": 0.2}));
    assert_eq!(entities[1]["cubes"][0]["size"], json!({"x": 0.2, "y": 0.4, "z": 0.1}));
    assert_eq!(entities[3]["cylinders"][0]["size"], json!({"x": 0.16, "y": 0.16, "z": 0.3}));
    // The capsule's caps sit at ±half_length along its axis; the table slab's top is the plane.
    let cap = &entities[2]["spheres"][1]["pose"]["position"];
    assert!((cap["z"].as_f64().unwrap() - 0.5).abs() < 1e-12);
    let slab = &entities[4]["cubes"][0];
    let top = slab["pose"]["position"]["z"].as_f64().unwrap() + slab["size"]["z"].as_f64().unwrap() / 2.0;
    assert!((top - -0.05).abs() < 1e-12);

    // URDF: attachment and /robot_description agree, and the URDF reproduces the model's FK.
    let index = summary.attachment_indexes.iter().find(|a| a.name == "robot.urdf").unwrap();
    let att = mcap::read::attachment(&buf, index).unwrap();
    assert_eq!(att.media_type, "application/xml");
    let text = String::from_utf8(att.data.into_owned()).unwrap();
    let rd: RosString = cdr::deserialize(&msgs[topic::ROBOT_DESCRIPTION][0].data).unwrap();
    assert_eq!(rd.data, text);
    assert_eq!(mcap_io::read_urdf(&path).unwrap().as_deref(), Some(text.as_str()));
    let loaded = urdf::load_str(&text, None, None).unwrap();
    assert_eq!(loaded.robot_name, "sawyer");
    assert_eq!(loaded.joint_names, plan.joint_names);
    let mut d2 = Data::new(&loaded.model);
    for k in [0, 25, 50] {
        let q = plan.trajectory.q(k);
        let a = model.fk_space(&mut data, q).unwrap();
        let b = loaded.model.fk_space(&mut d2, q).unwrap();
        assert_pose_close(&a, &b, 1e-12, "URDF FK");
    }

    // Metadata.
    let mut records = BTreeMap::new();
    for i in &summary.metadata_indexes {
        let m = mcap::read::metadata(&buf, i).unwrap();
        records.insert(m.name, m.metadata);
    }
    let poe = &records["poe"];
    assert_eq!(poe["robot"], "sawyer");
    assert_eq!(poe["method"], "nr");
    assert_eq!(poe["seed"], "7");
    assert_eq!(poe["dof"], "7");
    assert_eq!(poe["samples"], "51");
    assert_eq!(poe["library"], "poe-test/0.0.0");
    assert_eq!(poe["layout"], mcap_io::LAYOUT);
    assert_eq!(serde_json::from_str::<Value>(&poe["options"]).unwrap(), meta().options);
    assert_eq!(serde_json::from_str::<f64>(&poe["dt_s"]).unwrap(), 0.02);
    let metrics = &records["metrics"];
    let expected_metrics = serde_json::to_value(&plan.metrics).unwrap();
    for (k, v) in expected_metrics.as_object().unwrap() {
        assert_eq!(&serde_json::from_str::<Value>(&metrics[k]).unwrap(), v, "metric {k}");
    }
    assert_eq!(metrics["min_clearance_m"], "0.125");

    // The module's readers.
    let s = mcap_io::read_summary(&path).unwrap();
    assert_eq!((s.robot.as_str(), s.method.as_str(), s.seed, s.dof, s.samples), ("sawyer", "nr", Some(7), 7, 51));
    assert_eq!(s.joint_names, plan.joint_names);
    assert_eq!(s.duration_s, 1.0);
    assert_eq!(s.dt_s, Some(0.02));
    assert_eq!((s.obstacles, s.margin_m), (Some(5), Some(0.02)));
    assert_eq!((s.start_time_ns, s.end_time_ns), (0, 1_000_000_000));
    assert_eq!(s.library, "poe-test/0.0.0");
    assert_eq!(s.tool_frame, "tool");
    assert!(s.has_urdf);
    assert_eq!(s.file_bytes, buf.len() as u64);
    assert_eq!(s.metrics["max_position_error_m"], expected_metrics["max_position_error_m"]);
    assert_eq!(s.metrics["min_clearance_m"], json!(0.125));
    let counts: Vec<(&str, u64)> = s.channels.iter().map(|c| (c.topic.as_str(), c.message_count)).collect();
    assert_eq!(counts.len(), 8);
    assert!(counts.contains(&("/joint_states", 51)) && counts.contains(&("/desired_path", 1)));
    let text = s.to_string();
    for needle in ["sawyer", "right_j6", "51 over 1 s", "within limits yes", "clearance: 0.1250 m", "/obstacles"] {
        assert!(text.contains(needle), "summary lacks {needle:?}:\n{text}");
    }
    let json = serde_json::to_value(&s).unwrap();
    assert_eq!(json["samples"], 51);
    assert_eq!(js.names, plan.joint_names);
    assert_eq!(js.t.len(), n_samples);
    for k in 0..n_samples {
        assert_eq!(js.position[k], plan.trajectory.q(k));
        assert!((js.t[k] - plan.trajectory.t[k]).abs() <= 1e-9);
    }
}

#[test]
fn without_a_scene_there_is_no_obstacle_channel_and_files_are_reproducible() {
    let model = robots::sawyer();
    let plan = demo_plan(&model, 11);
    let dir = tmp_dir("noscene");
    let (a, b) = (dir.join("a.mcap"), dir.join("b.mcap"));
    mcap_io::write_plan(&a, &model, &plan, None, &McapMeta::new("sawyer", "poe-test/0")).unwrap();
    mcap_io::write_plan(&b, &model, &plan, None, &McapMeta::new("sawyer", "poe-test/0")).unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "same plan, same bytes");
    let s = mcap_io::read_summary(&a).unwrap();
    assert!(s.channels.iter().all(|c| c.topic != topic::OBSTACLES && c.topic != topic::CLEARANCE));
    assert_eq!(s.channels.len(), 7);
    assert_eq!((s.obstacles, s.margin_m, s.seed, s.options.clone()), (None, None, None, Value::Null));
    assert!(s.to_string().contains("no obstacles"));
}

#[test]
fn added_model_frames_are_published_under_their_link() {
    let mut model = robots::sawyer();
    let home = Pose::from_translation(Vector3::new(0.5, 0.2, 0.3));
    let k = model.add_frame("camera", 4, home).unwrap();
    let plan = demo_plan(&model, 6);
    let dir = tmp_dir("frames");
    let path = dir.join("p.mcap");
    mcap_io::write_plan(&path, &model, &plan, None, &McapMeta::new("sawyer", "t")).unwrap();
    let buf = std::fs::read(&path).unwrap();
    let msgs = messages(&buf);
    let v: Value = serde_json::from_slice(&msgs[topic::TF][3].data).unwrap();
    let cam = v["transforms"].as_array().unwrap().iter().find(|t| t["child_frame_id"] == "camera").unwrap();
    assert_eq!(cam["parent_frame_id"], "right_l3");
    let mut data = Data::new(&model);
    model.fk_all(&mut data, plan.trajectory.q(3)).unwrap();
    let expected = data.joint_frame_pose(3).inv_mul(&data.frame_poses()[k]);
    assert_pose_close(&pose_of(&cam["translation"], &cam["rotation"]), &expected, 1e-12, "camera frame");
}

#[test]
fn a_missing_directory_fails_cleanly() {
    let model = robots::sawyer();
    let plan = demo_plan(&model, 6);
    let dir = tmp_dir("nodir");
    let path = dir.join("missing").join("plan.mcap");
    let err = mcap_io::write_plan(&path, &model, &plan, None, &meta()).unwrap_err();
    assert!(matches!(err, McapError::Write { .. }), "{err:?}");
    assert!(err.to_string().contains("missing"), "{err}");
    assert!(entries(&dir).is_empty());
}

#[test]
fn a_bad_plan_leaves_no_file_and_keeps_an_existing_one() {
    let model = robots::sawyer();
    let good = demo_plan(&model, 6);
    let dir = tmp_dir("badplan");
    let path = dir.join("plan.mcap");

    let mut short = good.clone();
    short.trajectory.q.truncate(good.trajectory.q.len() - 3);
    let mut no_names = good.clone();
    no_names.joint_names.pop();
    let mut backwards = good.clone();
    backwards.trajectory.t[3] = backwards.trajectory.t[2] - 0.001;
    let mut negative = good.clone();
    negative.trajectory.t[0] = -0.1;
    let mut nan = good.clone();
    nan.trajectory.qd[9] = f64::NAN;
    let mut few_poses = good.clone();
    few_poses.desired.pop();
    let mut empty = good.clone();
    empty.trajectory = poe_ik::path::joint::JointTrajectory::new(7);
    empty.tau.clear();
    empty.desired.clear();
    empty.achieved.clear();
    let cases = [
        (short, "trajectory.q has 39 values, expected 6 samples × 7 joints = 42"),
        (no_names, "6 joint names for 7 joints"),
        (backwards, "sample 3: time"),
        (negative, "sample 0: time -0.1 s"),
        (nan, "trajectory.qd: sample 1, joint 3 is NaN"),
        (few_poses, "desired has 5 poses, expected 6"),
        (empty, "no samples"),
    ];
    for (plan, message) in &cases {
        let err = mcap_io::write_plan(&path, &model, plan, None, &meta()).unwrap_err();
        assert!(matches!(err, McapError::InvalidPlan { .. }), "{err:?}");
        assert!(err.to_string().contains(message), "{err} lacks {message:?}");
        assert!(err.to_string().contains("plan.mcap"), "{err}");
        assert!(entries(&dir).is_empty(), "{message}: left {:?}", entries(&dir));
    }

    // A failed rewrite leaves the previous file as it was.
    mcap_io::write_plan(&path, &model, &good, None, &meta()).unwrap();
    let before = std::fs::read(&path).unwrap();
    assert!(mcap_io::write_plan(&path, &model, &cases[0].0, None, &meta()).is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert_eq!(entries(&dir), ["plan.mcap"]);
}

#[test]
fn a_failed_rename_removes_the_finished_temporary_file() {
    // The target is a non-empty directory: the whole file is written, then the rename fails.
    let model = robots::sawyer();
    let plan = demo_plan(&model, 6);
    let dir = tmp_dir("rename");
    let target = dir.join("plan.mcap");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), b"x").unwrap();
    let err = mcap_io::write_plan(&target, &model, &plan, None, &meta()).unwrap_err();
    assert!(matches!(err, McapError::Write { .. }), "{err:?}");
    assert!(err.to_string().contains("rename"), "{err}");
    assert_eq!(entries(&dir), ["plan.mcap"]);
    assert_eq!(entries(&target), ["keep"]);
}

#[test]
fn readers_reject_files_that_are_not_plans() {
    let dir = tmp_dir("notplan");
    let text = dir.join("notes.mcap");
    std::fs::write(&text, b"not an mcap file").unwrap();
    let err = mcap_io::read_summary(&text).unwrap_err();
    assert!(matches!(err, McapError::Malformed { .. }) && err.to_string().contains("is not an MCAP file"), "{err}");
    assert!(matches!(mcap_io::read_summary(&dir.join("absent.mcap")), Err(McapError::Read { .. })));

    // Valid MCAP without poe's records.
    let bare = dir.join("bare.mcap");
    {
        let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&bare).unwrap())).unwrap();
        w.finish().unwrap();
    }
    let err = mcap_io::read_summary(&bare).unwrap_err();
    assert!(matches!(err, McapError::NotAPlan { .. }) && err.to_string().contains("'poe' metadata"), "{err}");
    let err = mcap_io::read_joint_states(&bare).unwrap_err();
    assert!(err.to_string().contains("no /joint_states messages"), "{err}");
    assert_eq!(mcap_io::read_urdf(&bare).unwrap(), None);
}

#[test]
fn joint_states_carry_the_locked_joints_at_their_values() {
    // A robot whose URDF had joints off the chain (#15): /joint_states lists them after the
    // chain's joints, at their lock values, so a viewer places every link.
    let mut robot = poe_ik::Robot::sawyer();
    robot.locked = vec![
        poe_ik::robot::LockedJoint { name: "head_pan".into(), value: 0.3 },
        poe_ik::robot::LockedJoint { name: "finger".into(), value: -0.02 },
    ];
    let plan = demo_plan(&robot.model, 11);
    let dir = tmp_dir("locked");
    let path = dir.join("l.mcap");
    mcap_io::write_plan(&path, &robot.model, &plan, None, &McapMeta::for_robot(&robot, "poe-test/0")).unwrap();
    let s = mcap_io::read_joint_states(&path).unwrap();
    let mut names = plan.joint_names.clone();
    names.extend(["head_pan".to_string(), "finger".to_string()]);
    assert_eq!(s.names, names);
    for k in 0..s.t.len() {
        assert_eq!(&s.position[k][..7], plan.trajectory.q(k));
        assert_eq!(&s.position[k][7..], [0.3, -0.02]);
        assert_eq!(&s.velocity[k][7..], [0.0, 0.0]);
        assert_eq!(s.effort[k].len(), 9);
    }
}

#[test]
fn joint_states_carry_the_mimic_joints_at_their_coupled_values() {
    // poe-core's mimic_arm.urdf (#15 item 2): 4 DoF, j3 mimics j2 (×0.5 + 0.1), finger2 mimics
    // finger1 (×−1.5 + 0.01). /joint_states lists the mimic joints after the chain's, at their
    // coupled positions and rates, so a viewer places both fingers.
    let text = include_str!("../../poe-core/tests/golden/mimic_arm.urdf");
    let robot = poe_io::robot::load_urdf_str(text, None, None).unwrap();
    assert_eq!((robot.model.dof(), robot.model.joint_count()), (4, 6));
    // A straight joint-space motion, its task poses from FK.
    let model = &robot.model;
    let mut jt = poe_ik::path::joint::JointTrajectory::new(4);
    let mut task = Vec::new();
    let mut data = Data::new(model);
    for k in 0..11 {
        let t = k as f64 * 0.1;
        let (q, qd) = ([0.3 - 0.2 * t, -0.4 + 0.5 * t, 0.05 - 0.1 * t, 0.01 + 0.02 * t], [-0.2, 0.5, -0.1, 0.02]);
        jt.push(t, &q, &qd, &[0.0; 4]);
        let pose = model.fk_space(&mut data, &q).unwrap();
        let scaling = poe_ik::path::time_scaling::ScalingSample { s: t, sd: 1.0, sdd: 0.0, sddd: 0.0 };
        let (z, z3) = (poe_core::Twist::zeros(), Vector3::zeros());
        task.push(poe_ik::path::cartesian::TaskSample { t, scaling, pose, twist: z, accel: z, p_dot: z3, p_ddot: z3 });
    }
    let label = poe_ik::plan::Label { method: "nr", joint_names: robot.joint_names.clone(), compute_time_s: 0.1 };
    let plan = Plan::evaluate(model, label, jt, &task, &Environment::default(), true).unwrap();
    let dir = tmp_dir("mimic");
    let path = dir.join("m.mcap");
    mcap_io::write_plan(&path, &robot.model, &plan, None, &McapMeta::for_robot(&robot, "poe-test/0")).unwrap();
    let s = mcap_io::read_joint_states(&path).unwrap();
    let mut names = plan.joint_names.clone();
    names.extend(["j3".to_string(), "finger2_joint".to_string()]);
    assert_eq!(s.names, names);
    let mut all = [0.0; 6];
    for k in 0..s.t.len() {
        let (q, qd) = (plan.trajectory.q(k), plan.trajectory.qd(k));
        assert_eq!(&s.position[k][..4], q);
        robot.model.expand_positions(q, &mut all).unwrap();
        assert!((s.position[k][4] - all[2]).abs() < 1e-15 && (s.position[k][5] - all[5]).abs() < 1e-15);
        assert!((s.position[k][4] - (0.5 * q[1] + 0.1)).abs() < 1e-15);
        assert!((s.velocity[k][5] - (-1.5 * qd[3])).abs() < 1e-15);
        assert_eq!(s.effort[k].len(), 6);
    }
}

/// The JSON channels of `buf`: topic → (schema bytes, messages).
fn json_channels(buf: &[u8]) -> std::collections::BTreeMap<String, (Vec<u8>, Vec<Value>)> {
    let mut out: std::collections::BTreeMap<String, (Vec<u8>, Vec<Value>)> = Default::default();
    for m in mcap::MessageStream::new(buf).unwrap() {
        let m = m.unwrap();
        let Some(s) = m.channel.schema.as_ref() else { continue };
        if s.encoding != "jsonschema" {
            continue;
        }
        let e = out.entry(m.channel.topic.clone()).or_insert_with(|| (s.data.to_vec(), Vec::new()));
        e.1.push(serde_json::from_slice(&m.data).unwrap());
    }
    out
}

#[test]
fn the_robots_parts_clearance_and_closest_pair_are_written_with_the_official_schemas() {
    let robot = poe_ik::Robot::sawyer();
    let plan = demo_plan(&robot.model, 21);
    let scene = all_shapes();
    let dir = tmp_dir("geometry");
    let path = dir.join("p.mcap");
    let meta = McapMeta::for_robot(&robot, "poe-test/0");
    mcap_io::write_plan(&path, &robot.model, &plan, Some(&scene), &meta).unwrap();
    let channels = json_channels(&std::fs::read(&path).unwrap());
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas");
    for (topic, file) in [
        (topic::TF, "foxglove/FrameTransforms.json"),
        (topic::TOOL_POSE, "foxglove/PoseInFrame.json"),
        (topic::DESIRED_PATH, "foxglove/PosesInFrame.json"),
        (topic::OBSTACLES, "foxglove/SceneUpdate.json"),
        (topic::ROBOT_GEOMETRY, "foxglove/SceneUpdate.json"),
        (topic::CLOSEST_PAIR, "foxglove/SceneUpdate.json"),
        (topic::CLEARANCE, "poe/Clearance.json"),
    ] {
        assert_eq!(channels[topic].0, std::fs::read(root.join(file)).unwrap(), "{topic} embeds {file} verbatim");
    }
    // One frame-locked entity per body with parts, on its /tf frame; every part drawn (a capsule
    // as a cylinder and two spheres).
    let update = &channels[topic::ROBOT_GEOMETRY].1[0];
    let entities = update["entities"].as_array().unwrap();
    let frames: Vec<&str> = channels[topic::TF].1[0]["transforms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["child_frame_id"].as_str().unwrap())
        .collect();
    assert_eq!(entities.len(), 8);
    let mut drawn = 0;
    for e in entities {
        assert!(frames.contains(&e["frame_id"].as_str().unwrap()) && e["frame_locked"] == true, "{}", e["id"]);
        drawn += ["cubes", "spheres", "cylinders", "triangles"]
            .iter()
            .map(|k| e[k].as_array().unwrap().len())
            .sum::<usize>();
    }
    let capsules =
        robot.geometry.parts.iter().filter(|p| matches!(p.shape, poe_ik::collision::PartShape::Capsule { .. })).count();
    assert_eq!(drawn, robot.geometry.parts.len() + 2 * capsules);
    // /clearance is the checker's at every sample, its pair on /closest_pair.
    let checker = robot.checker(&scene);
    let mut data = poe_core::Data::new(&robot.model);
    let (clearance, pairs) = (&channels[topic::CLEARANCE].1, &channels[topic::CLOSEST_PAIR].1);
    assert_eq!((clearance.len(), pairs.len()), (21, 21));
    for (k, (c, pair)) in clearance.iter().zip(pairs).enumerate() {
        let want = checker.clearance(&mut data, plan.trajectory.q(k)).unwrap();
        assert_eq!(c["distance_m"].as_f64().unwrap(), want.distance, "sample {k}");
        assert_eq!(c["margin_m"].as_f64().unwrap(), 0.02);
        assert_eq!(c["part"], robot.geometry.parts[want.part].name.as_str());
        assert_eq!(c["obstacle"], scene.obstacles[want.obstacle].name.as_str());
        assert_eq!(stamp_ns(&c["timestamp"]), (plan.trajectory.t[k] * 1e9).round() as u64);
        let line = &pair["entities"][0]["lines"][0]["points"];
        assert_eq!(line[0]["x"].as_f64().unwrap(), want.point_on_link.x);
        assert_eq!(line[1]["z"].as_f64().unwrap(), want.point_on_obstacle.z);
        let label = pair["entities"][0]["texts"][0]["text"].as_str().unwrap();
        assert!(label.starts_with(&format!("{:.1} mm", want.distance * 1e3)), "{label}");
    }
}
