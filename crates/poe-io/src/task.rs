//! The path file (TOML) that `poe plan --path` and `poe_py.plan(path=...)` read.
//!
//! ```toml
//! duration = 10.0              # t_f [s]
//! dt = 0.01                    # sample period [s]
//! start_joints = [0, 0, 0, 0, 0, 0, 0]   # optional, default zeros
//! orientation = "fixed"        # "fixed" | "slerp" (to end_rpy) | "free" (position only)
//! end_rpy = [0.0, 0.0, 0.0]    # with "slerp": roll, pitch, yaw [rad], R = Rz·Ry·Rx
//! [bezier]
//! control_points = [[0.986, 0.1517, 0.317], [0.9, 0.3, 0.45], [0.7, 0.2, 0.6]]
//! ```
//! or, instead of `[bezier]`, a straight line `[line] to = [x, y, z]` with optional
//! `to_rpy = [r, p, y]` (then the orientation is slerped to it). The tool position at time t is
//! B(s(t)) with the quintic time scaling s (the Bézier parameter runs with s, not arc length);
//! the first control point must be the tool position at `start_joints` (checked to 1 mm).
//! Unknown keys are errors, and every error names the file and the field; TOML errors and
//! 3-vectors of the wrong length also give the line and column (one line, no echoed input:
//! [`crate::toml_error`]).

use crate::toml_error::{array3, describe, did_you_mean};
use nalgebra::Vector3;
use poe_core::so3::rpy_to_rotation;
use poe_core::{Data, Model};
use poe_ik::path::bezier::Bezier;
use poe_ik::path::cartesian::{CartesianTrajectory, OrientationLaw, PathLaw};
use poe_ik::path::task::{Task, TaskError, check_finite};
use poe_ik::path::time_scaling::{TimeScaling, sample_times};
use serde::Deserialize;
use toml::Spanned;

/// How far the first Bézier control point may be from the start tool position [m].
pub const START_TOLERANCE_M: f64 = 1e-3;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    duration: f64,
    dt: f64,
    start_joints: Option<Vec<f64>>,
    #[serde(default)]
    orientation: Option<String>,
    end_rpy: Option<Spanned<Vec<f64>>>,
    bezier: Option<RawBezier>,
    line: Option<RawLine>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBezier {
    control_points: Vec<Spanned<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLine {
    to: Spanned<Vec<f64>>,
    to_rpy: Option<Spanned<Vec<f64>>>,
}

/// Parses a path file's text for `model`. `origin` names the file in messages.
pub fn parse(text: &str, origin: &str, model: &Model) -> Result<Task, TaskError> {
    let raw: RawTask = toml::from_str(text).map_err(|e| TaskError(describe(origin, text, &e)))?;
    let fail = |m: String| TaskError(format!("{origin}: {m}"));
    let vec3 = |field: &str, v: &Spanned<Vec<f64>>| array3(field, v, text).map_err(fail);
    let end_rpy = raw.end_rpy.as_ref().map(|v| vec3("end_rpy", v)).transpose()?;
    let n = model.dof();
    let start_joints = raw.start_joints.unwrap_or_else(|| vec![0.0; n]);
    if start_joints.len() != n {
        return Err(fail(format!("start_joints: expected {n} values for this robot, got {}", start_joints.len())));
    }
    check_finite("start_joints", &start_joints).map_err(|e| fail(e.0))?;
    poe_ik::planner::check_start_joints(model, &start_joints).map_err(|e| fail(e.to_string()))?;
    if !(raw.duration.is_finite() && raw.duration > 0.0) {
        return Err(fail(format!("duration must be a positive number of seconds, got {}", raw.duration)));
    }
    let times = sample_times(raw.duration, raw.dt).map_err(|e| fail(e.to_string()))?;
    let mut data = Data::new(model);
    let start = model.fk_space(&mut data, &start_joints).map_err(|e| fail(format!("start_joints: {e}")))?;
    let mut line_rpy = None;
    let path = match (raw.bezier, raw.line) {
        (Some(_), Some(_)) => return Err(fail("give either [bezier] or [line], not both".into())),
        (None, None) => return Err(fail("missing the path: add a [bezier] or a [line] table".into())),
        (Some(b), None) => {
            if b.control_points.len() < 2 {
                return Err(fail(format!(
                    "bezier.control_points: need at least 2 points, got {}",
                    b.control_points.len()
                )));
            }
            let mut pts = Vec::with_capacity(b.control_points.len());
            for (i, p) in b.control_points.iter().enumerate() {
                let field = format!("bezier.control_points[{i}]");
                let p = vec3(&field, p)?;
                check_finite(&field, &p).map_err(|e| fail(e.0))?;
                pts.push(p);
            }
            let gap = (Vector3::from(pts[0]) - start.translation).norm();
            if gap > START_TOLERANCE_M {
                let p = start.translation;
                return Err(fail(format!(
                    "bezier.control_points[0] must be the tool position at start_joints, ({:.4}, {:.4}, {:.4}) m; it is {:.1} mm away",
                    p.x,
                    p.y,
                    p.z,
                    gap * 1e3
                )));
            }
            // Start exactly at the tool (the check above allows 1 mm of rounding in the file).
            pts[0] = [start.translation.x, start.translation.y, start.translation.z];
            PathLaw::Bezier(Bezier::from_points3(&pts).map_err(|e| fail(format!("bezier: {e}")))?)
        }
        (None, Some(l)) => {
            let to = vec3("line.to", &l.to)?;
            check_finite("line.to", &to).map_err(|e| fail(e.0))?;
            line_rpy = l.to_rpy.as_ref().map(|v| vec3("line.to_rpy", v)).transpose()?;
            if line_rpy.is_some() && end_rpy.is_some() {
                return Err(fail("give the end orientation once: line.to_rpy or end_rpy".into()));
            }
            PathLaw::Line { from: start.translation, to: Vector3::from(to) }
        }
    };
    let end_rpy = end_rpy.or(line_rpy);
    // A line's `to_rpy` implies the slerp law; otherwise the default is "fixed".
    let law = raw.orientation.as_deref().unwrap_or(if line_rpy.is_some() { "slerp" } else { "fixed" });
    let orientation = match law {
        "fixed" => {
            if end_rpy.is_some() {
                return Err(fail("end_rpy / to_rpy are only used with orientation = \"slerp\"".into()));
            }
            OrientationLaw::Fixed(start.rotation)
        }
        "free" => OrientationLaw::Free(start.rotation),
        "slerp" => {
            let rpy =
                end_rpy.ok_or_else(|| fail("orientation = \"slerp\" needs end_rpy = [roll, pitch, yaw]".into()))?;
            check_finite("end_rpy", &rpy).map_err(|e| fail(e.0))?;
            OrientationLaw::Slerp { from: start.rotation, to: rpy_to_rotation(rpy[0], rpy[1], rpy[2]) }
        }
        other => {
            return Err(fail(did_you_mean(&format!(
                "orientation: unknown law \"{other}\" (expected \"fixed\", \"slerp\" or \"free\")"
            ))));
        }
    };
    Ok(Task {
        trajectory: CartesianTrajectory { path, orientation, duration: raw.duration, scaling: TimeScaling::Quintic },
        times,
        start_joints,
    })
}

/// Reads and parses a path file.
pub fn read(path: &std::path::Path, model: &Model) -> Result<Task, TaskError> {
    let text = crate::input::read_text(path)
        .map_err(|e| TaskError(format!("cannot read path file {}: {e}", path.display())))?;
    parse(&text, &path.display().to_string(), model)
}
