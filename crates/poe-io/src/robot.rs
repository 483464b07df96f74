//! A [`Robot`] from a URDF: the chain ([`crate::urdf::load_file`]), its `<collision>` elements
//! as the robot's geometry ([`crate::urdf::robot_geometry_with`]; meshes become capsules), or a
//! capsule along each link when the file has none — each choice recorded in the robot's notes.
//! Both faces load URDF robots here, so the CLI and the wheel plan with the same geometry.

use crate::urdf::{self, LoadedUrdf, UrdfError};
use poe_ik::collision::MESH_CAPSULE_RADIUS;
use poe_ik::robot::{GeometrySource, Robot, RobotSource};
use std::path::Path;

/// Loads the chain from link `base` (default: the root) to link `tip` (default: the end of the
/// longest chain) of the URDF file `path`.
///
/// # Errors
/// As [`urdf::load_file`]; also a file the XML parser cannot take without panicking (reported
/// as [`UrdfError::Parse`]).
pub fn load_urdf_file(path: impl AsRef<Path>, base: Option<&str>, tip: Option<&str>) -> Result<Robot, UrdfError> {
    let path = path.as_ref();
    let loaded = guarded(|| urdf::load_file(path, base, tip))?;
    Ok(from_loaded(loaded, Some(path.display().to_string())))
}

/// As [`load_urdf_file`], from the URDF text itself.
///
/// # Errors
/// As [`urdf::load_str`].
pub fn load_urdf_str(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<Robot, UrdfError> {
    let loaded = guarded(|| urdf::load_str(text, base, tip))?;
    Ok(from_loaded(loaded, None))
}

/// The robot of a loaded URDF, its geometry from the `<collision>` elements.
pub fn from_loaded(l: LoadedUrdf, path: Option<String>) -> Robot {
    let (geometry, geometry_notes) = urdf::robot_geometry_with(&l, MESH_CAPSULE_RADIUS);
    let name = if l.robot_name.is_empty() { path.clone().unwrap_or_else(|| "robot".to_string()) } else { l.robot_name };
    let mut robot = Robot {
        name,
        model: l.model,
        joint_names: l.joint_names,
        base: Some(l.base),
        tip: Some(l.tip),
        source: RobotSource::Urdf { path },
        geometry,
        geometry_source: GeometrySource::UrdfCollision,
        notes: l.notes,
    };
    robot.notes.extend(geometry_notes);
    if robot.geometry.parts.is_empty() {
        robot.use_capsules(MESH_CAPSULE_RADIUS);
    }
    robot
}

/// Runs a URDF load, turning a panic inside the XML parser into a bad-input error.
///
/// urdf-rs 0.10 (through RustyXML 0.3) panics on some malformed XML instead of returning an error:
/// fuzzing found `<i xmlns=" ":=""/>` ("No namespace prefix bound", in urdf-rs's
/// `sort_link_joint`). The panic is caught here, with a silent panic hook for the duration so no
/// backtrace is printed, and reported as an invalid file.
fn guarded(load: impl FnOnce() -> Result<LoadedUrdf, UrdfError>) -> Result<LoadedUrdf, UrdfError> {
    use std::sync::{Arc, Mutex};
    let message = Arc::new(Mutex::new(String::new()));
    let previous = std::panic::take_hook();
    let sink = Arc::clone(&message);
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let text = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string());
        if let Ok(mut m) = sink.lock() {
            *m = text;
        }
    }));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(load));
    std::panic::set_hook(previous);
    result.unwrap_or_else(|_| {
        let why = message.lock().map(|m| m.clone()).unwrap_or_default();
        Err(UrdfError::Parse { message: format!("the XML parser failed ({why})") })
    })
}
