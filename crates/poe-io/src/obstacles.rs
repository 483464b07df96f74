//! The obstacle file (TOML) that `poe plan --obstacles` and `poe_py.plan(obstacles=...)` read,
//! parsed into a [`Scene`].
//!
//! ```toml
//! margin = 0.02                      # required clearance [m], default 0
//! [[obstacle]]
//! shape = "sphere"
//! center = [0.5, 0.0, 0.35]
//! radius = 0.1
//! [[obstacle]]
//! shape = "box"
//! center = [0.6, 0.3, 0.1]
//! half_extents = [0.1, 0.1, 0.1]
//! rpy = [0.0, 0.0, 0.0]              # optional, URDF convention R = Rz(yaw)·Ry(pitch)·Rx(roll)
//! [[obstacle]]
//! shape = "capsule"                  # axis along the local z axis
//! center = [0.3, -0.4, 0.3]
//! radius = 0.05
//! half_length = 0.2                  # half the distance between the two cap centres
//! [[obstacle]]
//! shape = "cylinder"                 # axis along the local z axis
//! center = [0.3, 0.4, 0.3]
//! radius = 0.05
//! half_length = 0.2
//! [[obstacle]]
//! shape = "half_space"               # the solid side is where (x − point)·normal ≤ 0
//! point = [0.0, 0.0, -0.05]          # e.g. a table top 5 cm below the base
//! normal = [0.0, 0.0, 1.0]
//! ```
//! Every obstacle may have a `name`. Unknown shapes or keys, missing fields, zero or negative
//! sizes and NaN are errors naming the file, the obstacle (index and name) and the field.

use crate::toml_error::{array3, describe};
use nalgebra::{Matrix3, Vector3};
use poe_core::Pose;
use poe_core::so3::rpy_to_rotation;
use poe_ik::collision::{Obstacle, Scene, Shape};
use serde::Deserialize;
use toml::Spanned;

/// An obstacle-file problem; the message names the file, the obstacle and the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SceneError(pub String);

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[serde(default)]
    margin: Option<f64>,
    #[serde(default, rename = "obstacle")]
    obstacles: Vec<RawObstacle>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    shape: String,
    name: Option<String>,
    center: Option<Spanned<Vec<f64>>>,
    rpy: Option<Spanned<Vec<f64>>>,
    radius: Option<f64>,
    half_extents: Option<Spanned<Vec<f64>>>,
    half_length: Option<f64>,
    point: Option<Spanned<Vec<f64>>>,
    normal: Option<Spanned<Vec<f64>>>,
}

const SHAPES: [&str; 5] = ["sphere", "box", "capsule", "cylinder", "half_space"];

/// Parses an obstacle file's text; `origin` names the file in messages.
pub fn parse(text: &str, origin: &str) -> Result<Scene, SceneError> {
    let raw: RawScene = toml::from_str(text).map_err(|e| SceneError(describe(origin, text, &e)))?;
    let margin = raw.margin.unwrap_or(0.0);
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(SceneError(format!("{origin}: margin must be a non-negative number of metres, got {margin}")));
    }
    let mut obstacles = Vec::with_capacity(raw.obstacles.len());
    for (i, o) in raw.obstacles.into_iter().enumerate() {
        let name = o.name.clone().unwrap_or_else(|| format!("obstacle {}", i + 1));
        let at = |field: &str| format!("{origin}: obstacle {} ('{name}'): {field}", i + 1);
        let need = |v: Option<f64>, field: &str| -> Result<f64, SceneError> {
            let x = v.ok_or_else(|| SceneError(format!("{} is missing", at(field))))?;
            if !(x.is_finite() && x > 0.0) {
                return Err(SceneError(format!("{} must be a positive number of metres, got {x}", at(field))));
            }
            Ok(x)
        };
        let vec3 = |v: &Option<Spanned<Vec<f64>>>, field: &str| -> Result<Vector3<f64>, SceneError> {
            let v = v.as_ref().ok_or_else(|| SceneError(format!("{} is missing", at(field))))?;
            let x = array3(&at(field), v, text).map_err(SceneError)?;
            if let Some(k) = x.iter().position(|c| !c.is_finite()) {
                return Err(SceneError(format!("{}[{k}] is not a finite number", at(field))));
            }
            Ok(Vector3::from(x))
        };
        let unused = |fields: &[(&str, bool)]| -> Result<(), SceneError> {
            match fields.iter().find(|(_, present)| *present) {
                Some((f, _)) => Err(SceneError(format!("{} does not apply to a {}", at(f), o.shape))),
                None => Ok(()),
            }
        };
        let rotation = || -> Result<Matrix3<f64>, SceneError> {
            if o.rpy.is_none() {
                return Ok(Matrix3::identity());
            }
            let r = vec3(&o.rpy, "rpy")?;
            Ok(rpy_to_rotation(r.x, r.y, r.z))
        };
        let (shape, pose) = match o.shape.as_str() {
            "sphere" => {
                unused(&[
                    ("half_extents", o.half_extents.is_some()),
                    ("half_length", o.half_length.is_some()),
                    ("point", o.point.is_some()),
                    ("normal", o.normal.is_some()),
                ])?;
                (
                    Shape::Sphere { radius: need(o.radius, "radius")? },
                    Pose::new(rotation()?, vec3(&o.center, "center")?),
                )
            }
            "box" => {
                unused(&[
                    ("radius", o.radius.is_some()),
                    ("half_length", o.half_length.is_some()),
                    ("point", o.point.is_some()),
                    ("normal", o.normal.is_some()),
                ])?;
                let h = vec3(&o.half_extents, "half_extents")?;
                if let Some(k) = h.iter().position(|x| *x <= 0.0) {
                    return Err(SceneError(format!("{}[{k}] must be positive, got {}", at("half_extents"), h[k])));
                }
                (Shape::Cuboid { half_extents: h }, Pose::new(rotation()?, vec3(&o.center, "center")?))
            }
            "capsule" | "cylinder" => {
                unused(&[
                    ("half_extents", o.half_extents.is_some()),
                    ("point", o.point.is_some()),
                    ("normal", o.normal.is_some()),
                ])?;
                let (radius, half_length) = (need(o.radius, "radius")?, need(o.half_length, "half_length")?);
                let shape = if o.shape == "capsule" {
                    Shape::Capsule { radius, half_length }
                } else {
                    Shape::Cylinder { radius, half_length }
                };
                (shape, Pose::new(rotation()?, vec3(&o.center, "center")?))
            }
            "half_space" => {
                unused(&[
                    ("radius", o.radius.is_some()),
                    ("half_extents", o.half_extents.is_some()),
                    ("half_length", o.half_length.is_some()),
                    ("center", o.center.is_some()),
                    ("rpy", o.rpy.is_some()),
                ])?;
                let p = vec3(&o.point, "point")?;
                let nrm = vec3(&o.normal, "normal")?;
                if nrm.norm() < 1e-9 {
                    return Err(SceneError(format!("{} must not be zero", at("normal"))));
                }
                let z = nrm.normalize();
                let a = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
                let x = (a - z * z.dot(&a)).normalize();
                (Shape::HalfSpace, Pose::new(Matrix3::from_columns(&[x, z.cross(&x), z]), p))
            }
            other => {
                let hint = crate::urdf::closest(other, &SHAPES.map(String::from))
                    .map(|s| format!(" (did you mean \"{s}\"?)"))
                    .unwrap_or_default();
                return Err(SceneError(format!(
                    "{}: unknown shape \"{other}\"{hint}; expected one of {}",
                    at("shape"),
                    SHAPES.join(", ")
                )));
            }
        };
        obstacles.push(Obstacle { name, shape, pose });
    }
    Ok(Scene { margin, obstacles })
}

/// Reads and parses an obstacle file.
pub fn read(path: &std::path::Path) -> Result<Scene, SceneError> {
    let text = crate::input::read_text(path)
        .map_err(|e| SceneError(format!("cannot read obstacle file {}: {e}", path.display())))?;
    parse(&text, &path.display().to_string())
}
