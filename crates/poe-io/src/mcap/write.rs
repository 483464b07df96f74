//! Writing a plan file ([`write_plan`]): checks, channels, messages, metadata, atomic rename.

use super::foxglove::*;
use super::robot_scene::*;
use super::ros::*;
use super::*;
use poe_core::{Data, Model, Pose};
use poe_ik::collision::{CollisionChecker, Scene};
use poe_ik::plan::Plan;
use serde::Serialize;
use serde_json::{Map, Value, json};
use std::collections::{BTreeMap, HashSet};
use std::fs::{self, File};
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// Frame names of `/tf`: one per link (as in the URDF), the tool, and added model frames with
/// their parent link index (0 = base).
pub(super) struct FrameNames {
    pub(super) links: Vec<String>,
    pub(super) tool: String,
    pub(super) extra: Vec<(usize, String, usize)>, // (frame index, name, link)
}

pub(super) fn frame_names(model: &Model) -> FrameNames {
    let mut used: HashSet<String> = [WORLD_FRAME, BASE_FRAME].map(String::from).into();
    let mut pick = |name: &str, fallback: String| {
        let name = if name.is_empty() || used.contains(name) { fallback } else { name.to_string() };
        let mut unique = name.clone();
        let mut k = 2;
        while !used.insert(unique.clone()) {
            unique = format!("{name}_{k}");
            k += 1;
        }
        unique
    };
    let links: Vec<String> =
        model.links().iter().enumerate().map(|(i, l)| pick(l.name.as_str(), format!("link{}", i + 1))).collect();
    let tool = pick(model.tool_name(), "tool".to_string());
    let extra = model
        .frames()
        .iter()
        .enumerate()
        .skip(model.joint_count())
        .map(|(k, f)| (k, pick(f.name.as_str(), format!("frame{k}")), f.link))
        .collect();
    FrameNames { links, tool, extra }
}

pub(super) fn seconds_to_ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

/// Largest sample time [s]: ROS time stores seconds in an int32.
pub(super) const MAX_TIME_S: f64 = i32::MAX as f64;

pub(super) fn check_plan(model: &Model, plan: &Plan) -> Result<(), String> {
    let n = model.dof();
    let tr = &plan.trajectory;
    let samples = tr.t.len();
    if tr.dof != n {
        return Err(format!("trajectory has {} joints, the model {n}", tr.dof));
    }
    if plan.joint_names.len() != n {
        return Err(format!("{} joint names for {n} joints", plan.joint_names.len()));
    }
    if samples == 0 {
        return Err("the plan has no samples".to_string());
    }
    let need = samples * n;
    for (what, len) in [
        ("trajectory.q", tr.q.len()),
        ("trajectory.qd", tr.qd.len()),
        ("trajectory.qdd", tr.qdd.len()),
        ("tau", plan.tau.len()),
    ] {
        if len != need {
            return Err(format!("{what} has {len} values, expected {samples} samples × {n} joints = {need}"));
        }
    }
    for (what, len) in [("desired", plan.desired.len()), ("achieved", plan.achieved.len())] {
        if len != samples {
            return Err(format!("{what} has {len} poses, expected {samples}"));
        }
    }
    let mut prev = 0.0;
    for (k, &t) in tr.t.iter().enumerate() {
        if !(t.is_finite() && (0.0..=MAX_TIME_S).contains(&t)) {
            return Err(format!("sample {k}: time {t} s is not in [0, {MAX_TIME_S}] s"));
        }
        if k > 0 && t < prev {
            return Err(format!("sample {k}: time {t} s is before the previous sample's {prev} s"));
        }
        prev = t;
    }
    for (what, v) in
        [("trajectory.q", &tr.q), ("trajectory.qd", &tr.qd), ("trajectory.qdd", &tr.qdd), ("tau", &plan.tau)]
    {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("{what}: sample {}, joint {} is {}", i / n, i % n + 1, v[i]));
        }
    }
    for (what, poses) in [("desired", &plan.desired), ("achieved", &plan.achieved)] {
        if let Some(k) =
            poses.iter().position(|p| !(p.rotation.iter().chain(p.translation.iter()).all(|x| x.is_finite())))
        {
            return Err(format!("{what} pose at sample {k} is not finite"));
        }
    }
    Ok(())
}

/// Uniform step (to 1e-9 relative) of sample times, if any.
pub(super) fn uniform_step(t: &[f64]) -> Option<f64> {
    if t.len() < 2 {
        return None;
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let uniform = dt > 0.0 && t.windows(2).all(|w| ((w[1] - w[0]) - dt).abs() <= 1e-9 * dt);
    uniform.then_some(dt)
}

pub(super) fn to_json_text<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".to_string())
}

pub(super) struct Channels {
    pub(super) joint_states: u16,
    pub(super) joint_trajectory: u16,
    pub(super) robot_description: u16,
    pub(super) tf: u16,
    pub(super) tool_pose: u16,
    pub(super) desired_path: u16,
    pub(super) obstacles: Option<u16>,
    pub(super) robot_geometry: u16,
    /// `/clearance` and `/closest_pair`.
    pub(super) clearance: Option<(u16, u16)>,
}

pub(super) struct Out<W: Write + Seek> {
    pub(super) w: mcap::Writer<W>,
    pub(super) sequences: BTreeMap<u16, u32>,
    pub(super) messages: u64,
}

impl<W: Write + Seek> Out<W> {
    pub(super) fn send(&mut self, channel: u16, ns: u64, data: &[u8]) -> Result<(), mcap::McapError> {
        let seq = self.sequences.entry(channel).or_insert(0);
        let header =
            mcap::records::MessageHeader { channel_id: channel, sequence: *seq, log_time: ns, publish_time: ns };
        *seq += 1;
        self.messages += 1;
        self.w.write_to_known_channel(&header, data)
    }
}

pub(super) fn add_channel<W: Write + Seek>(
    w: &mut mcap::Writer<W>,
    topic: &str,
    schema: &str,
    ros: Option<&str>,
    json_schema: Option<&str>,
) -> Result<u16, mcap::McapError> {
    let no_metadata = BTreeMap::new();
    if let Some(def) = ros {
        let id = w.add_schema(schema, "ros2msg", def.as_bytes())?;
        w.add_channel(id, topic, "cdr", &no_metadata)
    } else {
        // The schema text exactly as the file holds it (the official files, verbatim).
        let id = w.add_schema(schema, "jsonschema", json_schema.unwrap_or("{}").as_bytes())?;
        w.add_channel(id, topic, "json", &no_metadata)
    }
}

/// The `/joint_states` message of sample `k` (at `ns`): every joint of the robot description,
/// the chain's from the plan, then the model's mimic joints (θ = multiplier·θ_master + offset,
/// θ̇ = multiplier·θ̇_master; no effort of their own: the coupled torque is the master's), then
/// the ones it does not move ([`McapMeta::fixed_joints`]) at their constant positions. The one
/// place the list is built.
fn joint_state(model: &Model, plan: &Plan, meta: &McapMeta, k: usize, ns: u64) -> JointStateMsg {
    let tr = &plan.trajectory;
    let mut state = JointStateMsg {
        header: RosHeader { stamp: ros_time(ns), frame_id: String::new() },
        name: plan.joint_names.clone(),
        position: tr.q(k).to_vec(),
        velocity: tr.qd(k).to_vec(),
        effort: plan.tau(k).to_vec(),
    };
    for (i, j) in model.all_joints().iter().enumerate() {
        if j.mimic.is_some() {
            let (dof, a, b) = model.coupling(i);
            state.name.push(j.name.as_str().to_string());
            state.position.push(a * tr.q(k)[dof] + b);
            state.velocity.push(a * tr.qd(k)[dof]);
            state.effort.push(0.0);
        }
    }
    for (name, value) in &meta.fixed_joints {
        state.name.push(name.clone());
        state.position.push(*value);
        state.velocity.push(0.0);
        state.effort.push(0.0);
    }
    state
}

/// Writes the whole file into `w`; returns the inner writer and the message count.
pub(super) fn write_contents<W: Write + Seek>(
    w: W,
    model: &Model,
    plan: &Plan,
    scene: Option<&Scene>,
    meta: &McapMeta,
) -> Result<(W, u64), WriteFailure> {
    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .profile("")
        .library(meta.library.clone());
    let mut w = options.create(w)?;
    // Checked with the file already open, so a bad plan also exercises the clean-up path.
    check_plan(model, plan).map_err(WriteFailure::Plan)?;
    let channels = Channels {
        joint_states: add_channel(
            &mut w,
            topic::JOINT_STATES,
            "sensor_msgs/msg/JointState",
            Some(&joint_state_def()),
            None,
        )?,
        joint_trajectory: add_channel(
            &mut w,
            topic::JOINT_TRAJECTORY,
            "trajectory_msgs/msg/JointTrajectory",
            Some(&joint_trajectory_def()),
            None,
        )?,
        robot_description: add_channel(
            &mut w,
            topic::ROBOT_DESCRIPTION,
            "std_msgs/msg/String",
            Some(STRING_DEF),
            None,
        )?,
        tf: add_channel(&mut w, topic::TF, "foxglove.FrameTransforms", None, Some(schema::FRAME_TRANSFORMS))?,
        tool_pose: add_channel(&mut w, topic::TOOL_POSE, "foxglove.PoseInFrame", None, Some(schema::POSE_IN_FRAME))?,
        desired_path: add_channel(
            &mut w,
            topic::DESIRED_PATH,
            "foxglove.PosesInFrame",
            None,
            Some(schema::POSES_IN_FRAME),
        )?,
        obstacles: match scene {
            Some(_) => {
                Some(add_channel(&mut w, topic::OBSTACLES, "foxglove.SceneUpdate", None, Some(schema::SCENE_UPDATE))?)
            }
            None => None,
        },
        robot_geometry: add_channel(
            &mut w,
            topic::ROBOT_GEOMETRY,
            "foxglove.SceneUpdate",
            None,
            Some(schema::SCENE_UPDATE),
        )?,
        clearance: match scene {
            Some(_) if !meta.geometry.parts.is_empty() => Some((
                add_channel(&mut w, topic::CLEARANCE, "poe.Clearance", None, Some(schema::CLEARANCE))?,
                add_channel(&mut w, topic::CLOSEST_PAIR, "foxglove.SceneUpdate", None, Some(schema::SCENE_UPDATE))?,
            )),
            _ => None,
        },
    };
    let mut out = Out { w, sequences: BTreeMap::new(), messages: 0 };
    let tr = &plan.trajectory;
    let n = tr.dof;
    let samples = tr.t.len();
    let times: Vec<u64> = tr.t.iter().map(|&t| seconds_to_ns(t)).collect();
    let t0 = times[0];
    let names = frame_names(model);
    let urdf = crate::urdf::to_urdf_display(model, &meta.robot, &meta.geometry, &meta.display);
    let mut data = Data::new(model);
    let checker = match (channels.clearance, scene) {
        (Some(_), Some(scene)) => Some((CollisionChecker::new(model, &meta.geometry, scene), obstacle_ids(scene))),
        _ => None,
    };
    let mut checker_data = Data::new(model);

    for k in 0..samples {
        let ns = times[k];
        let q = tr.q(k);
        out.send(channels.joint_states, ns, &cdr(&joint_state(model, plan, meta, k, ns)))?;

        model.fk_all(&mut data, q).map_err(|e| WriteFailure::Plan(format!("FK at sample {k}: {e}")))?;
        let mut transforms = vec![transform_json(ns, WORLD_FRAME, BASE_FRAME, &Pose::IDENTITY)];
        let frame_pose =
            |data: &Data, link: usize| if link == 0 { Pose::IDENTITY } else { *data.joint_frame_pose(link - 1) };
        let parent_name = |link: usize| if link == 0 { BASE_FRAME } else { names.links[link - 1].as_str() };
        // Each link under the link its joint hangs from (the previous one on a chain).
        for i in 0..model.joint_count() {
            let p = model.parent(i);
            let rel = frame_pose(&data, p).inv_mul(data.joint_frame_pose(i));
            transforms.push(transform_json(ns, parent_name(p), &names.links[i], &rel));
        }
        let tool_link = model.tool_link();
        let tool = frame_pose(&data, tool_link).inv_mul(data.tool_pose());
        transforms.push(transform_json(ns, parent_name(tool_link), &names.tool, &tool));
        for (f, name, link) in &names.extra {
            let rel = frame_pose(&data, *link).inv_mul(&data.frame_poses()[*f]);
            transforms.push(transform_json(ns, parent_name(*link), name, &rel));
        }
        out.send(channels.tf, ns, &json_bytes(&json!({ "transforms": transforms })))?;

        let pose = json!({"timestamp": stamp(ns), "frame_id": BASE_FRAME, "pose": pose_json(&plan.achieved[k])});
        out.send(channels.tool_pose, ns, &json_bytes(&pose))?;

        if k == 0 {
            // The once-only messages, after the first transforms so that viewers can place them.
            out.send(channels.robot_description, t0, &cdr(&StringMsg { data: &urdf }))?;
            let points = (0..samples)
                .map(|j| JointTrajectoryPointMsg {
                    positions: tr.q(j),
                    velocities: tr.qd(j),
                    accelerations: tr.qdd(j),
                    effort: plan.tau(j),
                    time_from_start: ros_time(times[j] - t0),
                })
                .collect();
            let traj = JointTrajectoryMsg {
                header: RosHeader { stamp: RosTime { sec: 0, nanosec: 0 }, frame_id: String::new() },
                joint_names: &plan.joint_names,
                points,
            };
            out.send(channels.joint_trajectory, t0, &cdr(&traj))?;
            let path = json!({"timestamp": stamp(t0), "frame_id": BASE_FRAME,
                "poses": plan.desired.iter().map(pose_json).collect::<Vec<_>>()});
            out.send(channels.desired_path, t0, &json_bytes(&path))?;
            if let (Some(ch), Some(scene)) = (channels.obstacles, scene) {
                out.send(ch, t0, &json_bytes(&scene_update(scene, t0)))?;
            }
            let parts = robot_geometry_update(model, &meta.geometry, &names, t0);
            out.send(channels.robot_geometry, t0, &json_bytes(&parts))?;
        }
        if let (Some((clearance, pair)), Some((checker, ids))) = (channels.clearance, &checker) {
            let c = checker
                .clearance(&mut checker_data, q)
                .filter(|c| c.distance.is_finite())
                .ok_or_else(|| WriteFailure::Plan(format!("no finite clearance at sample {k}")))?;
            let margin = checker.margin();
            out.send(clearance, ns, &json_bytes(&clearance_json(&c, margin, &meta.geometry, &names, ids, ns)))?;
            out.send(pair, ns, &json_bytes(&closest_pair_update(&c, margin, ids, ns)))?;
        }
    }

    let mut w = out.w;
    w.attach(&mcap::Attachment {
        log_time: t0,
        create_time: t0,
        name: URDF_ATTACHMENT.to_string(),
        media_type: "application/xml".to_string(),
        data: std::borrow::Cow::Borrowed(urdf.as_bytes()),
    })?;
    let duration = tr.t[samples - 1] - tr.t[0];
    let mut poe = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        poe.insert(k.to_string(), v);
    };
    put("layout", LAYOUT.to_string());
    put("poe_version", env!("CARGO_PKG_VERSION").to_string());
    put("library", meta.library.clone());
    put("robot", meta.robot.clone());
    put("method", plan.method.clone());
    put("seed", to_json_text(&meta.seed));
    put("options", to_json_text(&meta.options));
    put("request", to_json_text(&meta.request));
    put("dof", n.to_string());
    put("joint_names", to_json_text(&plan.joint_names));
    put("samples", samples.to_string());
    put("duration_s", to_json_text(&duration));
    put("dt_s", to_json_text(&uniform_step(&tr.t)));
    put("t0_s", to_json_text(&tr.t[0]));
    put("time_base", "log_time_ns = round(t_s * 1e9); t = 0 is log time 0".to_string());
    put("world_frame", WORLD_FRAME.to_string());
    put("base_frame", BASE_FRAME.to_string());
    put("tool_frame", names.tool.clone());
    put("obstacles", to_json_text(&scene.map(|s| s.obstacles.len())));
    put("margin_m", to_json_text(&scene.map(|s| s.margin)));
    w.write_metadata(&mcap::records::Metadata { name: POE_METADATA.to_string(), metadata: poe })?;
    let mut metrics = match serde_json::to_value(&plan.metrics) {
        Ok(Value::Object(m)) => m,
        _ => Map::new(),
    };
    metrics.extend(meta.extra_metrics.clone());
    let metrics: BTreeMap<String, String> = metrics.iter().map(|(k, v)| (k.clone(), to_json_text(v))).collect();
    w.write_metadata(&mcap::records::Metadata { name: METRICS_METADATA.to_string(), metadata: metrics })?;
    w.finish()?;
    Ok((w.into_inner(), out.messages))
}

pub(super) enum WriteFailure {
    Plan(String),
    Mcap(mcap::McapError),
}

/// The reason of a write failure in the OS's words ("No space left on device (os error 28)"):
/// the mcap crate's `Io` variant says only "I/O error from writing, or reading a compression
/// stream", so its source is shown instead (#14 item 4).
pub(super) fn mcap_reason(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(io) => io.to_string(),
        e => e.to_string(),
    }
}

impl From<mcap::McapError> for WriteFailure {
    fn from(e: mcap::McapError) -> Self {
        WriteFailure::Mcap(e)
    }
}

pub(super) fn temp_path(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?;
    let mut tmp = name.to_os_string();
    tmp.push(format!(".tmp-{}", std::process::id()));
    Some(path.with_file_name(tmp))
}

/// Writes `plan` for `model` (and the obstacles of `scene`, if given) to `path` in the layout of
/// the module docs, atomically: on error nothing is left at `path` (an existing file there is
/// kept) and no temporary file remains.
///
/// `plan.joint_names` name the joints in `/joint_states` and `/joint_trajectory`; the method is
/// `plan.method`. Writing a 1001-sample 7-joint plan takes tens of milliseconds.
///
/// # Errors
/// [`McapError::InvalidPlan`] for lengths that disagree with the model or the sample count, no
/// samples, non-finite values, or times that are negative, decreasing or beyond 2³¹ s;
/// [`McapError::Write`] when the file cannot be created, written or renamed.
pub fn write_plan(
    path: &Path,
    model: &Model,
    plan: &Plan,
    scene: Option<&Scene>,
    meta: &McapMeta,
) -> Result<McapWritten, McapError> {
    let fail = |message: String| McapError::Write { path: path.to_path_buf(), message };
    let tmp = temp_path(path).ok_or_else(|| fail("the path has no file name".to_string()))?;
    let file = File::create(&tmp).map_err(|e| fail(format!("cannot create {}: {e}", tmp.display())))?;
    let result = write_plan_to(file, path, model, plan, scene, meta).and_then(|w| {
        fs::rename(&tmp, path).map(|()| w).map_err(|e| fail(format!("cannot rename {} to it: {e}", tmp.display())))
    });
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    } else if let Some(dir) = path.parent() {
        // Make the rename durable; not all platforms can open a directory, so errors are ignored.
        let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    result
}

/// Writes the plan file of [`write_plan`] into `file` (opened for writing, at its start) and
/// syncs it, without renaming anything: for callers that stage several outputs and move them
/// into place together. `path` names the destination in messages.
///
/// # Errors
/// As [`write_plan`].
pub fn write_plan_to(
    file: File,
    path: &Path,
    model: &Model,
    plan: &Plan,
    scene: Option<&Scene>,
    meta: &McapMeta,
) -> Result<McapWritten, McapError> {
    let fail = |message: String| McapError::Write { path: path.to_path_buf(), message };
    let (buf, messages) = write_contents(BufWriter::new(file), model, plan, scene, meta).map_err(|e| match e {
        WriteFailure::Plan(message) => McapError::InvalidPlan { path: path.to_path_buf(), message },
        WriteFailure::Mcap(e) => fail(mcap_reason(&e)),
    })?;
    let file = buf.into_inner().map_err(|e| fail(e.error().to_string()))?;
    file.sync_all().map_err(|e| fail(e.to_string()))?;
    let bytes = file.metadata().map_err(|e| fail(e.to_string()))?.len();
    Ok(McapWritten { bytes, messages })
}

/// The plan file of [`write_plan`] in memory (for a page made from it, `poe plan --html`);
/// `origin` names it in messages.
///
/// # Errors
/// As [`write_plan`].
pub fn plan_bytes(
    origin: &Path,
    model: &Model,
    plan: &Plan,
    scene: Option<&Scene>,
    meta: &McapMeta,
) -> Result<Vec<u8>, McapError> {
    let (cursor, _) =
        write_contents(std::io::Cursor::new(Vec::new()), model, plan, scene, meta).map_err(|e| match e {
            WriteFailure::Plan(message) => McapError::InvalidPlan { path: origin.to_path_buf(), message },
            WriteFailure::Mcap(e) => McapError::Write { path: origin.to_path_buf(), message: mcap_reason(&e) },
        })?;
    Ok(cursor.into_inner())
}
