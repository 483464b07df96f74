//! ROS 2 message definitions (the concatenated form rosbag2 writes) and their CDR structs.

use serde::Deserialize;
use serde::Serialize;

pub(super) const SEPARATOR: &str = "================================================================================";

pub(super) fn ros2_header_defs() -> String {
    format!(
        "{SEPARATOR}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
         {SEPARATOR}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    )
}

pub(super) fn joint_state_def() -> String {
    format!(
        "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n{}",
        ros2_header_defs()
    )
}

pub(super) fn joint_trajectory_def() -> String {
    format!(
        "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n{}\
         {SEPARATOR}\nMSG: trajectory_msgs/JointTrajectoryPoint\nfloat64[] positions\nfloat64[] velocities\n\
         float64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n\
         {SEPARATOR}\nMSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec\n",
        ros2_header_defs()
    )
}

pub(super) const STRING_DEF: &str = "string data\n";

#[derive(Serialize, Deserialize)]
pub(super) struct RosTime {
    pub(super) sec: i32,
    pub(super) nanosec: u32,
}

#[derive(Serialize, Deserialize)]
pub(super) struct RosHeader {
    pub(super) stamp: RosTime,
    pub(super) frame_id: String,
}

#[derive(Serialize, Deserialize)]
pub(super) struct JointStateMsg {
    pub(super) header: RosHeader,
    pub(super) name: Vec<String>,
    pub(super) position: Vec<f64>,
    pub(super) velocity: Vec<f64>,
    pub(super) effort: Vec<f64>,
}

#[derive(Serialize)]
pub(super) struct JointTrajectoryPointMsg<'a> {
    pub(super) positions: &'a [f64],
    pub(super) velocities: &'a [f64],
    pub(super) accelerations: &'a [f64],
    pub(super) effort: &'a [f64],
    pub(super) time_from_start: RosTime,
}

#[derive(Serialize)]
pub(super) struct JointTrajectoryMsg<'a> {
    pub(super) header: RosHeader,
    pub(super) joint_names: &'a [String],
    pub(super) points: Vec<JointTrajectoryPointMsg<'a>>,
}

#[derive(Serialize)]
pub(super) struct StringMsg<'a> {
    pub(super) data: &'a str,
}

pub(super) fn ros_time(ns: u64) -> RosTime {
    // Times are checked to fit i32 seconds before writing.
    RosTime { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 }
}

pub(super) fn cdr<T: Serialize>(msg: &T) -> Vec<u8> {
    // Serializing plain structs of numbers, strings and sequences into a Vec cannot fail.
    cdr::serialize::<_, _, cdr::CdrLe>(msg, cdr::Infinite).unwrap_or_default()
}
