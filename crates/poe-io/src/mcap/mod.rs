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
//! | `/robot_geometry` | `foxglove.SceneUpdate` (`jsonschema` / `json`) | once at t₀: one frame-locked entity per link with collision parts, on its `/tf` frame (spheres, boxes, cylinders; a capsule as a cylinder and two spheres; a convex hull as its triangles), so the arm is drawn where meshes cannot be resolved |
//! | `/clearance` | `poe.Clearance` (`jsonschema` / `json`) | one per sample, when a scene is given and the robot has parts: the signed distance to the nearest obstacle, the margin, whether it holds, the part, its link frame, the obstacle, and the closest pair of points in `base` |
//! | `/closest_pair` | `foxglove.SceneUpdate` (`jsonschema` / `json`) | one per sample, with `/clearance`: the closest pair as a line with a dot at each end and a label "12.3 mm to sphere 2", green while the margin holds, red when not |
//!
//! **Schemas.** The Foxglove schemas are the official files of `foxglove/foxglove-sdk`
//! (`schemas/jsonschema/`), kept in `crates/poe-io/schemas/foxglove` and embedded byte for byte
//! ([`schema`]), so Foxglove and Lichtblick parse them as their own (their reader's schema
//! parser throws on an array without `items`, which dropped `/obstacles` before #19).
//! `poe.Clearance` is poe's own, in the same style (`crates/poe-io/schemas/poe`).
//!
//! **The robot description** (`/robot_description` and the attachment) is
//! [`crate::urdf::to_urdf_display`]: poe's link frames, with `<visual>` and `<collision>`
//! elements — the built-in Sawyer's collision primitives (from the official URDF) as visuals, a
//! URDF robot's own visual and collision elements as its file wrote them (meshes by the same
//! URI, so Foxglove finds them where it can resolve the user's `package://` paths).
//!
//! Plus the attachment `robot.urdf` (`application/xml`, from [`crate::urdf::to_urdf_display`]) and two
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
//! child of the last link, named [`poe_core::Model::tool_name`]. So Foxglove's 3D panel shows the arm's
//! frames moving from `/tf` alone, and a URDF layer on the attachment (or on
//! `/robot_description`) finds its links in the same tree. Frames added with
//! [`poe_core::Model::add_frame`] (virtual points) are children of their link; the link CG frames are not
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
//! Readers ([`read_summary`], [`read_joint_states`], [`read_urdf`], and their `_bytes` forms for
//! a file already in memory) load the whole file into memory ([`read_file`]: the magic bytes of a
//! regular file are checked before the rest is read), verify it record by record before
//! decoding anything ([`verify_bytes`]: structure, every CRC, each chunk inflated into a buffer
//! bounded by its declared and plausible size), and read files written by this module (zstd or
//! uncompressed chunks).

use serde::Serialize;
use serde_json::{Map, Value};
use std::path::PathBuf;

mod foxglove;
mod read;
mod robot_scene;
mod ros;
mod verify;
mod write;

pub use foxglove::schema;
pub use read::{
    inspect_bytes, inspect_file, read_joint_states, read_joint_states_bytes, read_summary, read_summary_bytes,
    read_urdf, read_urdf_bytes,
};
pub use verify::{
    CHUNK_SLACK_BYTES, Integrity, MAGIC, MAX_INFLATED_BYTES, MAX_INFLATION_RATIO, read_file, verify_bytes,
};
pub use write::{plan_bytes, write_plan, write_plan_to};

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
    /// `foxglove.SceneUpdate`, once: the collision parts, frame-locked on the link frames (JSON).
    pub const ROBOT_GEOMETRY: &str = "/robot_geometry";
    /// `poe.Clearance` per sample, when a scene is given (JSON).
    pub const CLEARANCE: &str = "/clearance";
    /// `foxglove.SceneUpdate` per sample, when a scene is given: the closest pair (JSON).
    pub const CLOSEST_PAIR: &str = "/closest_pair";
}

/// What the file records besides the plan itself.
#[derive(Clone, Debug, PartialEq)]
pub struct McapMeta {
    /// Robot name ("sawyer", or the URDF's robot name); also the URDF attachment's robot name.
    pub robot: String,
    /// The planner's seed, if it used one.
    pub seed: Option<u64>,
    /// The face's arguments as given (any JSON; `null` for none).
    pub options: Value,
    /// The library request that produced the file (a serialized
    /// [`poe_ik::planner::PlanRequest`] or [`poe_ik::planner::SimRequest`]; `null` for none).
    pub request: Value,
    /// MCAP header library: `poe-cli/<version>` or `poe_py/<version>`.
    pub library: String,
    /// Metrics computed outside [`poe_ik::plan::Plan::evaluate`] (e.g. `min_clearance_m`), merged into the
    /// `metrics` metadata; a key that repeats a [`poe_ik::plan::PlanMetrics`] field replaces it.
    pub extra_metrics: Map<String, Value>,
    /// URDF joints the plan does not move, at constant positions: the locked joints off the
    /// chain ([`poe_ik::Robot::locked`]). `/joint_states` lists them after the chain's joints
    /// (velocity and effort 0), so a viewer places every link of the URDF.
    pub fixed_joints: Vec<(String, f64)>,
    /// The robot's collision parts: drawn on `/robot_geometry`, and the geometry of
    /// `/clearance` and `/closest_pair` (empty: nothing is drawn and no clearance is written).
    pub geometry: poe_ik::collision::RobotGeometry,
    /// The robot's own visual and collision elements for the robot description
    /// ([`crate::urdf::to_urdf_display`]).
    pub display: poe_ik::display::RobotDisplay,
}

impl McapMeta {
    /// Metadata with no seed, no options and no extra metrics.
    pub fn new(robot: &str, library: &str) -> McapMeta {
        McapMeta {
            robot: robot.to_string(),
            seed: None,
            options: Value::Null,
            request: Value::Null,
            library: library.to_string(),
            extra_metrics: Map::new(),
            fixed_joints: Vec::new(),
            geometry: poe_ik::collision::RobotGeometry::default(),
            display: poe_ik::display::RobotDisplay::default(),
        }
    }

    /// [`McapMeta::new`] for `robot`: its name, its locked joints as
    /// [`McapMeta::fixed_joints`], its geometry and its display shapes.
    pub fn for_robot(robot: &poe_ik::Robot, library: &str) -> McapMeta {
        let mut meta = McapMeta::new(&robot.name, library);
        meta.fixed_joints = robot.locked.iter().map(|l| (l.name.clone(), l.value)).collect();
        meta.geometry = robot.geometry.clone();
        meta.display = robot.display.clone();
        meta
    }
}

/// What [`write_plan`] wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct McapWritten {
    /// File size \[bytes\].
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
    /// The file could not be read (missing, a directory or device, over the size cap).
    #[error("cannot read {}: {message}", path.display())]
    Read { path: PathBuf, message: String },
    /// The file is not MCAP, is truncated, or fails an integrity check ([`verify_bytes`]); the
    /// message starts with "is not an MCAP file", "is truncated" or "is damaged" and says where.
    #[error("{} {message}", path.display())]
    Malformed { path: PathBuf, message: String },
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
/// stable JSON (`poe inspect --json`); [`std::fmt::Display`] gives the human-readable summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanSummary {
    /// File size \[bytes\].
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
    /// The library request recorded (`null` in files written before it was).
    pub request: Value,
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
