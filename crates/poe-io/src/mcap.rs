//! Plan files in MCAP: written once here for the CLI (`poe plan -o plan.mcap`, `poe inspect`) and
//! the Python wheel, readable by Foxglove, ROS 2 tools and the Python `mcap` package.
//!
//! # Layout (`poe-mcap/1`)
//!
//! One MCAP file, profile `""`, zstd-compressed chunks, the header's library set by the caller
//! ([`McapMeta::library`], e.g. `poe-cli/0.1.0` or `poe_py/0.1.0`).
//!
//! | topic | schema (schema / message encoding) | messages |
//! |---|---|---|
//! | `/joint_states` | `sensor_msgs/msg/JointState` (`ros2msg` / `cdr`) | one per sample: `name`, `position`, `velocity`, `effort` = τ, `header.stamp` = sample time |
//! | `/joint_trajectory` | `trajectory_msgs/msg/JointTrajectory` (`ros2msg` / `cdr`) | once at t₀: every sample as a point (positions, velocities, accelerations, effort, `time_from_start` = t − t₀); `header.stamp` = 0 ("start on receipt") |
//! | `/robot_description` | `std_msgs/msg/String` (`ros2msg` / `cdr`) | once at t₀: the URDF text |
//! | `/tf` | `foxglove.FrameTransforms` (`jsonschema` / `json`) | one per sample: `world`→`base` (identity), each link frame from its parent, the tool, and any added model frames |
//! | `/tool_pose` | `foxglove.PoseInFrame` (`jsonschema` / `json`) | one per sample: the tool pose reached, in `base` |
//! | `/desired_path` | `foxglove.PosesInFrame` (`jsonschema` / `json`) | once at t₀: the whole desired tool path, in `base` |
//! | `/obstacles` | `foxglove.SceneUpdate` (`jsonschema` / `json`) | once at t₀, only when a scene is given: one entity per obstacle, in `base` |
//!
//! Plus the attachment `robot.urdf` (`application/xml`, from [`crate::urdf::to_urdf`]) and two
//! metadata records, `poe` (robot, method, seed, options, dof, joint names, samples, dt, …; see
//! [`PlanSummary`]) and `metrics` (each [`poe_ik::plan::PlanMetrics`] field, plus
//! [`McapMeta::extra_metrics`]). Metadata values are strings: names are plain text, everything
//! else is JSON text (`"7"`, `"null"`, `"[\"right_j0\", …]"`).
//!
//! **Time.** Trajectory time is log time: a sample at t seconds has `log_time = publish_time =
//! round(t · 10⁹)` ns, so t = 0 is log time 0 (1970-01-01 in viewers that print dates) and a file
//! is byte-for-byte reproducible. Every `header.stamp` (ROS) and `timestamp` (Foxglove) equals
//! its message's log time; Foxglove's 3D panel looks transforms up by that field, not by log time.
//! ROS `builtin_interfaces/Time` is `{sec, nanosec}`, Foxglove JSON time is `{sec, nsec}`.
//!
//! **Frames.** `world` is the root; `base` is poe's space frame {s} (identity to `world`). Link i
//! is poe's joint frame i (z along joint i's axis), named after the link, child of link i − 1
//! (`base` for the first), exactly the tree of the `robot.urdf` attachment; the tool frame is a
//! child of the last link, named [`Model::tool_name`]. So Foxglove's 3D panel shows the arm's
//! frames moving from `/tf` alone, and a URDF layer on the attachment (or on
//! `/robot_description`) finds its links in the same tree. Frames added with
//! [`Model::add_frame`] (virtual points) are children of their link; the link CG frames are not
//! sent. Empty or repeated link names are replaced by `link<i>`.
//!
//! **Why these encodings.** Foxglove decodes both ROS 2 CDR (with the `ros2msg` text) and JSON,
//! and recognises its own schemas by name (`foxglove.FrameTransforms` drives the 3D panel,
//! `foxglove.SceneUpdate` draws primitives). ROS 2 tools (`ros2 bag play` with the MCAP storage
//! plugin, `mcap-ros2-support` in Python) read only `ros2msg`/`cdr`, so what a robot consumes —
//! joint states, the trajectory, the robot description — is CDR with the standard definitions,
//! and a joint trajectory controller can replay `/joint_trajectory` unchanged. The visual-only
//! channels are Foxglove JSON, which needs no message compiler and reads with `json.loads` in
//! Python. The profile is `""` rather than `ros2` because the channels mix CDR and JSON. With
//! `ros2 bag play`, select the CDR topics (`--topics /joint_states /joint_trajectory
//! /robot_description`) **[not tried here: no ROS 2 on this machine]**. There is no separate
//! `foxglove.JointStates` channel: Foxglove plots `/joint_states` directly.
//!
//! **Shapes.** Spheres, boxes and cylinders map to Foxglove primitives of the same size; a
//! capsule is a cylinder plus two spheres; a half-space is a thin square slab
//! ([`HALF_SPACE_SIZE_M`] × [`HALF_SPACE_SIZE_M`] × [`HALF_SPACE_THICKNESS_M`]) whose top face is
//! the boundary plane.
//!
//! **Atomic writes.** [`write_plan`] writes `<path>.tmp-<pid>` in the target directory, syncs it
//! and renames it over `path`; on any error the temporary file is removed and `path` is left as
//! it was (absent, or the previous file). A process killed mid-write can leave only the
//! `.tmp-<pid>` file behind, never a partial `path`.
//!
//! Readers ([`read_summary`], [`read_joint_states`], [`read_urdf`]) load the whole file into
//! memory and read files written by this module (zstd or uncompressed chunks).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use poe_core::{Data, Model, Pose};
use poe_ik::collision::Scene;
use poe_ik::collision::Shape;
use poe_ik::plan::Plan;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};
use std::collections::{BTreeMap, HashSet};
use std::fmt;
use std::fs::{self, File};
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// The layout written by this module (metadata `poe`, key `layout`).
pub const LAYOUT: &str = "poe-mcap/1";
/// Name of the URDF attachment.
pub const URDF_ATTACHMENT: &str = "robot.urdf";
/// Name of the metadata record with the plan's parameters.
pub const POE_METADATA: &str = "poe";
/// Name of the metadata record with the plan's metrics.
pub const METRICS_METADATA: &str = "metrics";
/// The root frame of `/tf`.
pub const WORLD_FRAME: &str = "world";
/// poe's space frame {s}, the URDF's root link, and the frame of poses and obstacles.
pub const BASE_FRAME: &str = "base";
/// Side of the square slab that draws a half-space [m].
pub const HALF_SPACE_SIZE_M: f64 = 4.0;
/// Thickness of that slab [m] (it lies on the solid side of the plane).
pub const HALF_SPACE_THICKNESS_M: f64 = 0.01;

/// Topic names.
pub mod topic {
    /// `sensor_msgs/msg/JointState` per sample (CDR).
    pub const JOINT_STATES: &str = "/joint_states";
    /// `trajectory_msgs/msg/JointTrajectory`, once (CDR).
    pub const JOINT_TRAJECTORY: &str = "/joint_trajectory";
    /// `std_msgs/msg/String` with the URDF, once (CDR).
    pub const ROBOT_DESCRIPTION: &str = "/robot_description";
    /// `foxglove.FrameTransforms` per sample (JSON).
    pub const TF: &str = "/tf";
    /// `foxglove.PoseInFrame` per sample (JSON).
    pub const TOOL_POSE: &str = "/tool_pose";
    /// `foxglove.PosesInFrame`, once (JSON).
    pub const DESIRED_PATH: &str = "/desired_path";
    /// `foxglove.SceneUpdate`, once, when a scene is given (JSON).
    pub const OBSTACLES: &str = "/obstacles";
}

/// What the file records besides the plan itself.
#[derive(Clone, Debug, PartialEq)]
pub struct McapMeta {
    /// Robot name ("sawyer", or the URDF's robot name); also the URDF attachment's robot name.
    pub robot: String,
    /// The planner's seed, if it used one.
    pub seed: Option<u64>,
    /// The planner's options as given (any JSON; `null` for none).
    pub options: Value,
    /// MCAP header library: `poe-cli/<version>` or `poe_py/<version>`.
    pub library: String,
    /// Metrics computed outside [`Plan::evaluate`] (e.g. `min_clearance_m`), merged into the
    /// `metrics` metadata; a key that repeats a [`poe_ik::plan::PlanMetrics`] field replaces it.
    pub extra_metrics: Map<String, Value>,
}

impl McapMeta {
    /// Metadata with no seed, no options and no extra metrics.
    pub fn new(robot: &str, library: &str) -> McapMeta {
        McapMeta {
            robot: robot.to_string(),
            seed: None,
            options: Value::Null,
            library: library.to_string(),
            extra_metrics: Map::new(),
        }
    }
}

/// What [`write_plan`] wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct McapWritten {
    /// File size [bytes].
    pub bytes: u64,
    /// Messages on all channels.
    pub messages: u64,
}

/// Why a plan file could not be written or read. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum McapError {
    /// The plan is inconsistent (lengths, non-finite values, times); nothing was written.
    #[error("cannot write {}: invalid plan: {message}", path.display())]
    InvalidPlan { path: PathBuf, message: String },
    /// Creating, writing, syncing or renaming failed; nothing was written.
    #[error("cannot write {}: {message}", path.display())]
    Write { path: PathBuf, message: String },
    /// The file could not be read or is not valid MCAP.
    #[error("cannot read {}: {message}", path.display())]
    Read { path: PathBuf, message: String },
    /// Valid MCAP, but not a poe plan file (a channel, record or field is missing or malformed).
    #[error("{} is not a poe plan file: {message}", path.display())]
    NotAPlan { path: PathBuf, message: String },
}

/// One channel of a file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ChannelSummary {
    pub topic: String,
    /// Schema name, e.g. `sensor_msgs/msg/JointState`.
    pub schema: String,
    /// `ros2msg` or `jsonschema`.
    pub schema_encoding: String,
    /// `cdr` or `json`.
    pub message_encoding: String,
    pub message_count: u64,
}

/// One attachment of a file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct AttachmentSummary {
    pub name: String,
    pub media_type: String,
    pub bytes: u64,
}

/// What `poe inspect` shows: the `poe` and `metrics` metadata and the file's index. Serializes to
/// stable JSON (`poe inspect --json`); [`fmt::Display`] gives the human-readable summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanSummary {
    /// File size [bytes].
    pub file_bytes: u64,
    /// MCAP header library (`poe-cli/<version>`, …).
    pub library: String,
    /// MCAP profile (`""`).
    pub profile: String,
    /// Layout version ([`LAYOUT`]).
    pub layout: String,
    /// Version of poe-ik that wrote the file.
    pub poe_version: String,
    pub robot: String,
    pub method: String,
    pub seed: Option<u64>,
    pub options: Value,
    pub dof: usize,
    pub joint_names: Vec<String>,
    /// The tool frame's name in `/tf`.
    pub tool_frame: String,
    pub samples: u64,
    /// t_last − t_first [s].
    pub duration_s: f64,
    /// The sample step [s] when uniform (to 1e-9 relative), else `None`.
    pub dt_s: Option<f64>,
    /// Number of obstacles drawn on `/obstacles` (`None`: no scene was given).
    pub obstacles: Option<usize>,
    /// The scene's required clearance [m] (`None`: no scene).
    pub margin_m: Option<f64>,
    /// First and last log time [ns].
    pub start_time_ns: u64,
    pub end_time_ns: u64,
    /// The `metrics` record, each value parsed as JSON (text that is not JSON is kept as a
    /// string).
    pub metrics: Map<String, Value>,
    /// Channels in id order.
    pub channels: Vec<ChannelSummary>,
    pub attachments: Vec<AttachmentSummary>,
    /// Whether the `robot.urdf` attachment is present.
    pub has_urdf: bool,
}

/// The `/joint_states` channel decoded.
#[derive(Clone, Debug, PartialEq)]
pub struct JointStateSeries {
    /// Sample times [s] (header stamps).
    pub t: Vec<f64>,
    /// Log times [ns].
    pub log_time_ns: Vec<u64>,
    /// Joint names (the same in every message).
    pub names: Vec<String>,
    /// Positions per sample [rad, m].
    pub position: Vec<Vec<f64>>,
    /// Velocities per sample.
    pub velocity: Vec<Vec<f64>>,
    /// Efforts (τ) per sample [N·m, N].
    pub effort: Vec<Vec<f64>>,
}

// ---------------------------------------------------------------------------------------------
// ROS 2 message definitions (the concatenated form rosbag2 writes) and their CDR structs.

const SEPARATOR: &str = "================================================================================";

fn ros2_header_defs() -> String {
    format!(
        "{SEPARATOR}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
         {SEPARATOR}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    )
}

fn joint_state_def() -> String {
    format!(
        "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n{}",
        ros2_header_defs()
    )
}

fn joint_trajectory_def() -> String {
    format!(
        "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n{}\
         {SEPARATOR}\nMSG: trajectory_msgs/JointTrajectoryPoint\nfloat64[] positions\nfloat64[] velocities\n\
         float64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n\
         {SEPARATOR}\nMSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec\n",
        ros2_header_defs()
    )
}

const STRING_DEF: &str = "string data\n";

#[derive(Serialize, Deserialize)]
struct RosTime {
    sec: i32,
    nanosec: u32,
}

#[derive(Serialize, Deserialize)]
struct RosHeader {
    stamp: RosTime,
    frame_id: String,
}

#[derive(Serialize, Deserialize)]
struct JointStateMsg {
    header: RosHeader,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}

#[derive(Serialize)]
struct JointTrajectoryPointMsg<'a> {
    positions: &'a [f64],
    velocities: &'a [f64],
    accelerations: &'a [f64],
    effort: &'a [f64],
    time_from_start: RosTime,
}

#[derive(Serialize)]
struct JointTrajectoryMsg<'a> {
    header: RosHeader,
    joint_names: &'a [String],
    points: Vec<JointTrajectoryPointMsg<'a>>,
}

#[derive(Serialize)]
struct StringMsg<'a> {
    data: &'a str,
}

fn ros_time(ns: u64) -> RosTime {
    // Times are checked to fit i32 seconds before writing.
    RosTime { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 }
}

fn cdr<T: Serialize>(msg: &T) -> Vec<u8> {
    // Serializing plain structs of numbers, strings and sequences into a Vec cannot fail.
    cdr::serialize::<_, _, cdr::CdrLe>(msg, cdr::Infinite).unwrap_or_default()
}

// ---------------------------------------------------------------------------------------------
// Foxglove JSON schemas (the subset of the published schemas that these messages use).

fn time_schema() -> Value {
    json!({"type": "object", "title": "time", "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}

fn vector3_schema() -> Value {
    json!({"title": "foxglove.Vector3", "type": "object", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}},
        "required": ["x", "y", "z"]})
}

fn pose_schema() -> Value {
    json!({"title": "foxglove.Pose", "type": "object", "properties": {
        "position": vector3_schema(),
        "orientation": {"title": "foxglove.Quaternion", "type": "object", "properties": {
            "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}},
            "required": ["x", "y", "z", "w"]}},
        "required": ["position", "orientation"]})
}

fn color_schema() -> Value {
    json!({"title": "foxglove.Color", "type": "object", "properties": {
        "r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}},
        "required": ["r", "g", "b", "a"]})
}

fn frame_transforms_schema() -> Value {
    json!({"title": "foxglove.FrameTransforms", "type": "object", "properties": {
        "transforms": {"type": "array", "items": {"title": "foxglove.FrameTransform", "type": "object", "properties": {
            "timestamp": time_schema(),
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": vector3_schema(),
            "rotation": pose_schema()["properties"]["orientation"].clone()},
            "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]}}},
        "required": ["transforms"]})
}

fn pose_in_frame_schema() -> Value {
    json!({"title": "foxglove.PoseInFrame", "type": "object", "properties": {
        "timestamp": time_schema(), "frame_id": {"type": "string"}, "pose": pose_schema()},
        "required": ["timestamp", "frame_id", "pose"]})
}

fn poses_in_frame_schema() -> Value {
    json!({"title": "foxglove.PosesInFrame", "type": "object", "properties": {
        "timestamp": time_schema(), "frame_id": {"type": "string"},
        "poses": {"type": "array", "items": pose_schema()}},
        "required": ["timestamp", "frame_id", "poses"]})
}

fn scene_update_schema() -> Value {
    let primitive = |title: &str, extra: Value| {
        let mut props = json!({"pose": pose_schema(), "size": vector3_schema(), "color": color_schema()});
        if let (Some(p), Value::Object(e)) = (props.as_object_mut(), extra) {
            p.extend(e);
        }
        json!({"type": "array", "items": {"title": title, "type": "object", "properties": props}})
    };
    let duration = json!({"type": "object", "title": "duration", "properties": {
        "sec": {"type": "integer"}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}});
    let entity = json!({"title": "foxglove.SceneEntity", "type": "object", "properties": {
        "timestamp": time_schema(),
        "frame_id": {"type": "string"},
        "id": {"type": "string"},
        "lifetime": duration,
        "frame_locked": {"type": "boolean"},
        "metadata": {"type": "array", "items": {"title": "foxglove.KeyValuePair", "type": "object", "properties": {
            "key": {"type": "string"}, "value": {"type": "string"}}, "required": ["key", "value"]}},
        "arrows": {"type": "array"},
        "cubes": primitive("foxglove.CubePrimitive", json!({})),
        "spheres": primitive("foxglove.SpherePrimitive", json!({})),
        "cylinders": primitive("foxglove.CylinderPrimitive",
            json!({"bottom_scale": {"type": "number"}, "top_scale": {"type": "number"}})),
        "lines": {"type": "array"},
        "triangles": {"type": "array"},
        "texts": {"type": "array"},
        "models": {"type": "array"}}});
    json!({"title": "foxglove.SceneUpdate", "type": "object", "properties": {
        "deletions": {"type": "array"},
        "entities": {"type": "array", "items": entity}},
        "required": ["deletions", "entities"]})
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// (x, y, z, w) with w ≥ 0.
fn quaternion(r: &Matrix3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let c = q.into_inner().coords; // (i, j, k, w)
    let s = if c.w < 0.0 { -1.0 } else { 1.0 };
    [s * c.x, s * c.y, s * c.z, s * c.w]
}

fn xyz(v: &Vector3<f64>) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

fn pose_json(p: &Pose) -> Value {
    let [x, y, z, w] = quaternion(&p.rotation);
    json!({"position": xyz(&p.translation), "orientation": {"x": x, "y": y, "z": z, "w": w}})
}

fn transform_json(ns: u64, parent: &str, child: &str, p: &Pose) -> Value {
    let [x, y, z, w] = quaternion(&p.rotation);
    json!({"timestamp": stamp(ns), "parent_frame_id": parent, "child_frame_id": child,
        "translation": xyz(&p.translation), "rotation": {"x": x, "y": y, "z": z, "w": w}})
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

fn json_bytes(v: &Value) -> Vec<u8> {
    // A Value always serializes.
    serde_json::to_vec(v).unwrap_or_default()
}

fn scene_update(scene: &Scene, ns: u64) -> Value {
    let solid = color(0.85, 0.25, 0.2, 0.6);
    let plane = color(0.5, 0.5, 0.55, 0.35);
    let mut used = HashSet::new();
    let entities: Vec<Value> = scene
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let mut id = o.name.clone();
            if id.is_empty() || !used.insert(id.clone()) {
                id = format!("{} #{}", o.name, i + 1);
                used.insert(id.clone());
            }
            let (mut cubes, mut spheres, mut cylinders) = (Vec::new(), Vec::new(), Vec::new());
            let at = |dz: f64| o.pose.mul(&Pose::from_translation(Vector3::new(0.0, 0.0, dz)));
            let size = |x: f64, y: f64, z: f64| json!({"x": x, "y": y, "z": z});
            let kind = match o.shape {
                Shape::Sphere { radius } => {
                    let d = 2.0 * radius;
                    spheres.push(json!({"pose": pose_json(&o.pose), "size": size(d, d, d), "color": solid}));
                    "sphere"
                }
                Shape::Cuboid { half_extents: h } => {
                    cubes.push(json!({"pose": pose_json(&o.pose), "size": xyz(&(h * 2.0)), "color": solid}));
                    "box"
                }
                Shape::Cylinder { radius, half_length } => {
                    let d = 2.0 * radius;
                    cylinders.push(json!({"pose": pose_json(&o.pose), "size": size(d, d, 2.0 * half_length),
                        "bottom_scale": 1.0, "top_scale": 1.0, "color": solid}));
                    "cylinder"
                }
                Shape::Capsule { radius, half_length } => {
                    let d = 2.0 * radius;
                    cylinders.push(json!({"pose": pose_json(&o.pose), "size": size(d, d, 2.0 * half_length),
                        "bottom_scale": 1.0, "top_scale": 1.0, "color": solid}));
                    for dz in [-half_length, half_length] {
                        spheres.push(json!({"pose": pose_json(&at(dz)), "size": size(d, d, d), "color": solid}));
                    }
                    "capsule"
                }
                Shape::HalfSpace => {
                    let (l, th) = (HALF_SPACE_SIZE_M, HALF_SPACE_THICKNESS_M);
                    cubes.push(json!({"pose": pose_json(&at(-0.5 * th)), "size": size(l, l, th), "color": plane}));
                    "half_space"
                }
            };
            json!({"timestamp": stamp(ns), "frame_id": BASE_FRAME, "id": id,
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false,
                "metadata": [{"key": "name", "value": o.name}, {"key": "shape", "value": kind}],
                "arrows": [], "cubes": cubes, "spheres": spheres, "cylinders": cylinders,
                "lines": [], "triangles": [], "texts": [], "models": []})
        })
        .collect();
    json!({"deletions": [], "entities": entities})
}

// ---------------------------------------------------------------------------------------------
// Writing.

/// Frame names of `/tf`: one per link (as in the URDF), the tool, and added model frames with
/// their parent link index (0 = base).
struct FrameNames {
    links: Vec<String>,
    tool: String,
    extra: Vec<(usize, String, usize)>, // (frame index, name, link)
}

fn frame_names(model: &Model) -> FrameNames {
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
        .skip(model.dof())
        .map(|(k, f)| (k, pick(f.name.as_str(), format!("frame{k}")), f.link))
        .collect();
    FrameNames { links, tool, extra }
}

fn seconds_to_ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

/// Largest sample time [s]: ROS time stores seconds in an int32.
const MAX_TIME_S: f64 = i32::MAX as f64;

fn check_plan(model: &Model, plan: &Plan) -> Result<(), String> {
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
fn uniform_step(t: &[f64]) -> Option<f64> {
    if t.len() < 2 {
        return None;
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let uniform = dt > 0.0 && t.windows(2).all(|w| ((w[1] - w[0]) - dt).abs() <= 1e-9 * dt);
    uniform.then_some(dt)
}

fn to_json_text<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".to_string())
}

struct Channels {
    joint_states: u16,
    joint_trajectory: u16,
    robot_description: u16,
    tf: u16,
    tool_pose: u16,
    desired_path: u16,
    obstacles: Option<u16>,
}

struct Out<W: Write + Seek> {
    w: mcap::Writer<W>,
    sequences: BTreeMap<u16, u32>,
    messages: u64,
}

impl<W: Write + Seek> Out<W> {
    fn send(&mut self, channel: u16, ns: u64, data: &[u8]) -> Result<(), mcap::McapError> {
        let seq = self.sequences.entry(channel).or_insert(0);
        let header =
            mcap::records::MessageHeader { channel_id: channel, sequence: *seq, log_time: ns, publish_time: ns };
        *seq += 1;
        self.messages += 1;
        self.w.write_to_known_channel(&header, data)
    }
}

fn add_channel<W: Write + Seek>(
    w: &mut mcap::Writer<W>,
    topic: &str,
    schema: &str,
    ros: Option<&str>,
    json_schema: Option<Value>,
) -> Result<u16, mcap::McapError> {
    let no_metadata = BTreeMap::new();
    if let Some(def) = ros {
        let id = w.add_schema(schema, "ros2msg", def.as_bytes())?;
        w.add_channel(id, topic, "cdr", &no_metadata)
    } else {
        let data = json_bytes(&json_schema.unwrap_or(Value::Null));
        let id = w.add_schema(schema, "jsonschema", &data)?;
        w.add_channel(id, topic, "json", &no_metadata)
    }
}

/// Writes the whole file into `w`; returns the inner writer and the message count.
fn write_contents<W: Write + Seek>(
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
        tf: add_channel(&mut w, topic::TF, "foxglove.FrameTransforms", None, Some(frame_transforms_schema()))?,
        tool_pose: add_channel(&mut w, topic::TOOL_POSE, "foxglove.PoseInFrame", None, Some(pose_in_frame_schema()))?,
        desired_path: add_channel(
            &mut w,
            topic::DESIRED_PATH,
            "foxglove.PosesInFrame",
            None,
            Some(poses_in_frame_schema()),
        )?,
        obstacles: match scene {
            Some(_) => {
                Some(add_channel(&mut w, topic::OBSTACLES, "foxglove.SceneUpdate", None, Some(scene_update_schema()))?)
            }
            None => None,
        },
    };
    let mut out = Out { w, sequences: BTreeMap::new(), messages: 0 };
    let tr = &plan.trajectory;
    let n = tr.dof;
    let samples = tr.t.len();
    let times: Vec<u64> = tr.t.iter().map(|&t| seconds_to_ns(t)).collect();
    let t0 = times[0];
    let names = frame_names(model);
    let urdf = crate::urdf::to_urdf(model, &meta.robot);
    let mut data = Data::new(model);

    for k in 0..samples {
        let ns = times[k];
        let q = tr.q(k);
        let state = JointStateMsg {
            header: RosHeader { stamp: ros_time(ns), frame_id: String::new() },
            name: plan.joint_names.clone(),
            position: q.to_vec(),
            velocity: tr.qd(k).to_vec(),
            effort: plan.tau(k).to_vec(),
        };
        out.send(channels.joint_states, ns, &cdr(&state))?;

        model.fk_all(&mut data, q).map_err(|e| WriteFailure::Plan(format!("FK at sample {k}: {e}")))?;
        let mut transforms = vec![transform_json(ns, WORLD_FRAME, BASE_FRAME, &Pose::IDENTITY)];
        let frame_pose =
            |data: &Data, link: usize| if link == 0 { Pose::IDENTITY } else { *data.joint_frame_pose(link - 1) };
        let parent_name = |link: usize| if link == 0 { BASE_FRAME } else { names.links[link - 1].as_str() };
        for i in 0..n {
            let rel = frame_pose(&data, i).inv_mul(data.joint_frame_pose(i));
            transforms.push(transform_json(ns, parent_name(i), &names.links[i], &rel));
        }
        let tool = frame_pose(&data, n).inv_mul(data.tool_pose());
        transforms.push(transform_json(ns, parent_name(n), &names.tool, &tool));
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

enum WriteFailure {
    Plan(String),
    Mcap(mcap::McapError),
}

impl From<mcap::McapError> for WriteFailure {
    fn from(e: mcap::McapError) -> Self {
        WriteFailure::Mcap(e)
    }
}

fn temp_path(path: &Path) -> Option<PathBuf> {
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
    let result = (|| {
        let (buf, messages) = write_contents(BufWriter::new(file), model, plan, scene, meta).map_err(|e| match e {
            WriteFailure::Plan(message) => McapError::InvalidPlan { path: path.to_path_buf(), message },
            WriteFailure::Mcap(e) => fail(e.to_string()),
        })?;
        let file = buf.into_inner().map_err(|e| fail(e.error().to_string()))?;
        file.sync_all().map_err(|e| fail(e.to_string()))?;
        let bytes = file.metadata().map_err(|e| fail(e.to_string()))?.len();
        drop(file);
        fs::rename(&tmp, path).map_err(|e| fail(format!("cannot rename {} to it: {e}", tmp.display())))?;
        Ok(McapWritten { bytes, messages })
    })();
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

// ---------------------------------------------------------------------------------------------
// Reading.

fn read_bytes(path: &Path) -> Result<Vec<u8>, McapError> {
    fs::read(path).map_err(|e| McapError::Read { path: path.to_path_buf(), message: e.to_string() })
}

fn read_err(path: &Path) -> impl Fn(mcap::McapError) -> McapError + '_ {
    move |e| McapError::Read { path: path.to_path_buf(), message: e.to_string() }
}

fn not_a_plan(path: &Path, message: impl Into<String>) -> McapError {
    McapError::NotAPlan { path: path.to_path_buf(), message: message.into() }
}

/// Reads the summary of a plan file: the `poe` and `metrics` metadata, channels with message
/// counts, attachments. For `poe inspect`.
///
/// # Errors
/// [`McapError::Read`] if the file cannot be read or is not MCAP, [`McapError::NotAPlan`] if it
/// has no summary section or no valid `poe` metadata record.
pub fn read_summary(path: &Path) -> Result<PlanSummary, McapError> {
    let buf = read_bytes(path)?;
    let rerr = read_err(path);
    let (profile, library) = match mcap::read::LinearReader::new(&buf).map_err(&rerr)?.next() {
        Some(Ok(mcap::records::Record::Header(h))) => (h.profile, h.library),
        Some(Err(e)) => return Err(rerr(e)),
        _ => return Err(not_a_plan(path, "no MCAP header record")),
    };
    let summary = mcap::Summary::read(&buf).map_err(&rerr)?.ok_or_else(|| not_a_plan(path, "no summary section"))?;
    let mut records = BTreeMap::new();
    for index in &summary.metadata_indexes {
        let m = mcap::read::metadata(&buf, index).map_err(&rerr)?;
        records.insert(m.name, m.metadata);
    }
    let poe = records.get(POE_METADATA).ok_or_else(|| not_a_plan(path, "no 'poe' metadata record"))?;
    let text = |key: &str| -> Result<String, McapError> {
        poe.get(key).cloned().ok_or_else(|| not_a_plan(path, format!("metadata 'poe' has no '{key}'")))
    };
    fn parse<T: serde::de::DeserializeOwned>(path: &Path, key: &str, s: &str) -> Result<T, McapError> {
        serde_json::from_str(s).map_err(|e| not_a_plan(path, format!("metadata 'poe' field '{key}' = {s:?}: {e}")))
    }
    let field = |key: &str| -> Result<Value, McapError> { parse(path, key, &text(key)?) };

    let stats = summary.stats.clone().unwrap_or_default();
    let mut ids: Vec<u16> = summary.channels.keys().copied().collect();
    ids.sort_unstable();
    let channels = ids
        .iter()
        .map(|id| {
            let c = &summary.channels[id];
            ChannelSummary {
                topic: c.topic.clone(),
                schema: c.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
                schema_encoding: c.schema.as_ref().map(|s| s.encoding.clone()).unwrap_or_default(),
                message_encoding: c.message_encoding.clone(),
                message_count: stats.channel_message_counts.get(id).copied().unwrap_or(0),
            }
        })
        .collect();
    let attachments: Vec<AttachmentSummary> = summary
        .attachment_indexes
        .iter()
        .map(|a| AttachmentSummary { name: a.name.clone(), media_type: a.media_type.clone(), bytes: a.data_size })
        .collect();
    let metrics = records
        .get(METRICS_METADATA)
        .map(|m| {
            m.iter()
                .map(|(k, v)| (k.clone(), serde_json::from_str(v).unwrap_or_else(|_| Value::String(v.clone()))))
                .collect()
        })
        .unwrap_or_default();
    let as_f64 = |key: &str| -> Result<f64, McapError> {
        field(key)?.as_f64().ok_or_else(|| not_a_plan(path, format!("metadata 'poe' field '{key}' is not a number")))
    };
    let opt =
        |key: &str| -> Result<Value, McapError> { if poe.contains_key(key) { field(key) } else { Ok(Value::Null) } };
    Ok(PlanSummary {
        file_bytes: buf.len() as u64,
        library,
        profile,
        layout: text("layout")?,
        poe_version: text("poe_version")?,
        robot: text("robot")?,
        method: text("method")?,
        seed: parse(path, "seed", &text("seed")?)?,
        options: field("options")?,
        dof: parse(path, "dof", &text("dof")?)?,
        joint_names: parse(path, "joint_names", &text("joint_names")?)?,
        tool_frame: text("tool_frame")?,
        samples: parse(path, "samples", &text("samples")?)?,
        duration_s: as_f64("duration_s")?,
        dt_s: opt("dt_s")?.as_f64(),
        obstacles: opt("obstacles")?.as_u64().map(|x| x as usize),
        margin_m: opt("margin_m")?.as_f64(),
        start_time_ns: stats.message_start_time,
        end_time_ns: stats.message_end_time,
        metrics,
        channels,
        has_urdf: attachments.iter().any(|a| a.name == URDF_ATTACHMENT),
        attachments,
    })
}

/// Decodes `/joint_states` (in log-time order).
///
/// # Errors
/// [`McapError::Read`] for an unreadable file, [`McapError::NotAPlan`] if the channel is missing,
/// a message does not decode, or the joint names change between messages.
pub fn read_joint_states(path: &Path) -> Result<JointStateSeries, McapError> {
    let buf = read_bytes(path)?;
    let rerr = read_err(path);
    let mut s = JointStateSeries {
        t: Vec::new(),
        log_time_ns: Vec::new(),
        names: Vec::new(),
        position: Vec::new(),
        velocity: Vec::new(),
        effort: Vec::new(),
    };
    let mut found = false;
    for m in mcap::MessageStream::new(&buf).map_err(&rerr)? {
        let m = m.map_err(&rerr)?;
        if m.channel.topic != topic::JOINT_STATES {
            continue;
        }
        if m.channel.message_encoding != "cdr" {
            return Err(not_a_plan(path, format!("{} is not CDR-encoded", topic::JOINT_STATES)));
        }
        let msg: JointStateMsg = cdr::deserialize(&m.data)
            .map_err(|e| not_a_plan(path, format!("{} message {}: {e}", topic::JOINT_STATES, s.t.len())))?;
        if !found {
            s.names = msg.name;
            found = true;
        } else if msg.name != s.names {
            return Err(not_a_plan(
                path,
                format!("{} message {}: joint names changed", topic::JOINT_STATES, s.t.len()),
            ));
        }
        s.t.push(msg.header.stamp.sec as f64 + msg.header.stamp.nanosec as f64 * 1e-9);
        s.log_time_ns.push(m.log_time);
        s.position.push(msg.position);
        s.velocity.push(msg.velocity);
        s.effort.push(msg.effort);
    }
    if !found {
        return Err(not_a_plan(path, format!("no {} messages", topic::JOINT_STATES)));
    }
    Ok(s)
}

/// The `robot.urdf` attachment's text, if present.
///
/// # Errors
/// [`McapError::Read`] for an unreadable file or a broken index, [`McapError::NotAPlan`] for a
/// file without a summary or an attachment that is not UTF-8.
pub fn read_urdf(path: &Path) -> Result<Option<String>, McapError> {
    let buf = read_bytes(path)?;
    let rerr = read_err(path);
    let summary = mcap::Summary::read(&buf).map_err(&rerr)?.ok_or_else(|| not_a_plan(path, "no summary section"))?;
    let Some(index) = summary.attachment_indexes.iter().find(|a| a.name == URDF_ATTACHMENT) else {
        return Ok(None);
    };
    let a = mcap::read::attachment(&buf, index).map_err(&rerr)?;
    String::from_utf8(a.data.into_owned())
        .map(Some)
        .map_err(|_| not_a_plan(path, format!("attachment {URDF_ATTACHMENT} is not UTF-8")))
}

impl fmt::Display for PlanSummary {
    /// The human-readable summary of `poe inspect`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = |k: &str| self.metrics.get(k).filter(|v| !v.is_null());
        let num = |k: &str| m(k).and_then(Value::as_f64);
        let g = |x: Option<f64>, unit: &str| x.map_or("-".to_string(), |x| format!("{x:.3e} {unit}"));
        let r = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
        writeln!(
            f,
            "file:      {} bytes, {} (layout {}, poe {})",
            self.file_bytes, self.library, self.layout, self.poe_version
        )?;
        writeln!(f, "robot:     {} ({} joints: {})", self.robot, self.dof, self.joint_names.join(", "))?;
        let seed = self.seed.map_or("none".to_string(), |s| s.to_string());
        writeln!(f, "method:    {} (seed {seed}, options {})", self.method, self.options)?;
        let dt = self.dt_s.map_or("non-uniform".to_string(), |d| format!("dt {d} s"));
        writeln!(f, "samples:   {} over {} s ({dt})", self.samples, self.duration_s)?;
        writeln!(
            f,
            "errors:    position max {}, mean {}; orientation max {}",
            g(num("max_position_error_m"), "m"),
            g(num("mean_position_error_m"), "m"),
            m("max_orientation_error_rad")
                .and_then(Value::as_f64)
                .map_or("not tracked".to_string(), |x| format!("{x:.3e} rad"))
        )?;
        let clearance = match (num("min_clearance_m"), self.obstacles) {
            (Some(c), _) => {
                format!("{c:.4} m (margin {})", self.margin_m.map_or("-".to_string(), |x| format!("{x} m")))
            }
            (None, Some(k)) => format!("not computed ({k} obstacles)"),
            (None, None) => "no obstacles".to_string(),
        };
        writeln!(f, "clearance: {clearance}")?;
        let within = m("within_limits").and_then(Value::as_bool).map_or("-", |b| if b { "yes" } else { "NO" });
        writeln!(
            f,
            "limits:    within limits {within} (joint margin {}, speed {} and torque {} of limit)",
            r(num("min_joint_limit_margin")),
            r(num("peak_speed_ratio")),
            r(num("peak_torque_ratio"))
        )?;
        writeln!(f, "compute:   {} s", num("compute_time_s").map_or("-".to_string(), |x| format!("{x:.3}")))?;
        writeln!(f, "channels:")?;
        for c in &self.channels {
            writeln!(
                f,
                "  {:<20} {:<38} {}/{:<5} {:>7} msgs",
                c.topic, c.schema, c.schema_encoding, c.message_encoding, c.message_count
            )?;
        }
        write!(f, "attachments:")?;
        if self.attachments.is_empty() {
            write!(f, " none")?;
        }
        for a in &self.attachments {
            write!(f, "\n  {} ({}, {} bytes)", a.name, a.media_type, a.bytes)?;
        }
        Ok(())
    }
}
