//! A [`Robot`] from a URDF: the chain ([`crate::urdf::load_file`]), its `<collision>` elements
//! as the robot's geometry ([`crate::urdf::robot_geometry_meshes`]; meshes become convex hulls,
//! or capsules when they cannot be read), or a
//! capsule along each link when the file has none — each choice recorded in the robot's notes.
//! Both faces load URDF robots here, so the CLI and the wheel plan with the same geometry.

use crate::urdf::{self, LoadedUrdf, UrdfError};
use poe_ik::collision::{AllowedCollisions, AllowedSource, MESH_CAPSULE_RADIUS};
use poe_ik::robot::{GeometrySource, Robot, RobotSource};
use std::path::{Path, PathBuf};

/// Loads the chain from link `base` (default: the root) to link `tip` (default: the end of the
/// longest chain) of the URDF file `path`.
///
/// # Errors
/// As [`urdf::load_file`].
pub fn load_urdf_file(path: impl AsRef<Path>, base: Option<&str>, tip: Option<&str>) -> Result<Robot, UrdfError> {
    load_urdf_file_with(path, base, tip, &LoadOptions::default())
}

/// What a URDF robot is loaded with beyond its base and tip: both faces fill one of these
/// (the CLI from its flags, the wheel from `Robot.from_urdf`'s keywords).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// Joints off the chain locked at these values (rad or m) instead of 0 ([`urdf::load_file_with`]).
    pub lock: Vec<(String, f64)>,
    /// Where `package://PKG/…` mesh URIs are looked for first (`--package-path DIR`, repeatable;
    /// `package_paths=`): each DIR is the package PKG itself or contains PKG/; then
    /// `ROS_PACKAGE_PATH`, then the URDF's directory tree ([`crate::mesh::resolve`]).
    pub package_paths: Vec<PathBuf>,
    /// An SRDF whose `<disable_collisions>` pairs are the allowed self-collision pairs
    /// ([`crate::urdf::srdf`]); without one, the default rule
    /// ([`poe_ik::collision::AllowedCollisions::default_rule`]).
    pub srdf: Option<std::path::PathBuf>,
}

/// [`load_urdf_file`] with [`LoadOptions`] (`-` is standard input, recorded as the path "-").
///
/// # Errors
/// As [`urdf::load_file_with`].
pub fn load_urdf_file_with(
    path: impl AsRef<Path>,
    base: Option<&str>,
    tip: Option<&str>,
    options: &LoadOptions,
) -> Result<Robot, UrdfError> {
    let path = path.as_ref();
    let loaded = urdf::load_file_with(path, base, tip, &options.lock)?;
    from_loaded(loaded, Some(path.display().to_string()), options)
}

/// As [`load_urdf_file`], from the URDF text itself.
///
/// # Errors
/// As [`urdf::load_str`].
pub fn load_urdf_str(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<Robot, UrdfError> {
    load_urdf_str_with(text, base, tip, &LoadOptions::default())
}

/// [`load_urdf_str`] with [`LoadOptions`].
///
/// # Errors
/// As [`urdf::load_str_with`].
pub fn load_urdf_str_with(
    text: &str,
    base: Option<&str>,
    tip: Option<&str>,
    options: &LoadOptions,
) -> Result<Robot, UrdfError> {
    let loaded = urdf::load_str_with(text, base, tip, &options.lock)?;
    from_loaded(loaded, None, options)
}

/// The robot of a loaded URDF, its geometry from the `<collision>` elements, meshes as convex
/// hulls ([`urdf::robot_geometry_meshes`]; relative URIs resolve from the URDF's directory, or
/// the working directory for text and standard input), its allowed self-collision pairs from
/// the SRDF of `options` or the default rule.
///
/// # Errors
/// [`UrdfError::Srdf`]: the SRDF cannot be read or parsed.
pub fn from_loaded(l: LoadedUrdf, path: Option<String>, options: &LoadOptions) -> Result<Robot, UrdfError> {
    let urdf_dir =
        path.as_deref().filter(|p| *p != "-").map(|p| Path::new(p).parent().map(Path::to_path_buf).unwrap_or_default());
    let ctx = crate::mesh::MeshContext::new(urdf_dir, options.package_paths.clone());
    let (geometry, geometry_notes, part_sources) = urdf::robot_geometry_meshes(&l, MESH_CAPSULE_RADIUS, &ctx);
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
        locked: l.locked,
        part_sources,
        allowed_collisions: AllowedCollisions::from_pairs::<&str>(
            AllowedSource::Default { contact_tolerance_m: 0.0 },
            &[],
        ),
        display: l.display,
    };
    robot.notes.extend(geometry_notes);
    if robot.geometry.parts.is_empty() {
        robot.use_capsules(MESH_CAPSULE_RADIUS);
    }
    match &options.srdf {
        None => robot.use_default_allowed_collisions(),
        Some(file) => {
            let srdf = urdf::srdf::read_srdf(file).map_err(|message| UrdfError::Srdf { message })?;
            let mut known = robot.frame_names();
            known.extend(robot.geometry.parts.iter().map(|p| p.name.clone()));
            let (allowed, notes) = urdf::srdf::allowed_collisions(&srdf, &known, Some(file.display().to_string()));
            robot.notes.extend(notes);
            robot.set_allowed_collisions(allowed);
        }
    }
    Ok(robot)
}
