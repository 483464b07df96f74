//! Obstacles in the workspace and the obstacle file (TOML) that `poe plan --obstacles` and
//! `poe_py.plan(obstacles=...)` read.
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

use nalgebra::{Matrix3, Vector3};
use poe_core::Pose;
use poe_core::so3::rpy_to_rotation;
use serde::Deserialize;

/// The geometry of an obstacle, in its own frame (see [`Obstacle::pose`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A ball of `radius` [m] about the origin.
    Sphere { radius: f64 },
    /// A box with `half_extents` along the local x, y, z [m].
    Cuboid { half_extents: Vector3<f64> },
    /// A capsule: the points within `radius` of the segment from −half_length·z to +half_length·z.
    Capsule { radius: f64, half_length: f64 },
    /// A solid cylinder of `radius` about the local z axis, |z| ≤ half_length.
    Cylinder { radius: f64, half_length: f64 },
    /// The half-space z ≤ 0 of the local frame (its pose puts the boundary plane in the world).
    HalfSpace,
}

/// An obstacle: a shape placed in the space frame {s}.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Name for messages (default "obstacle <index>").
    pub name: String,
    /// The shape in its local frame.
    pub shape: Shape,
    /// The local frame in {s}.
    pub pose: Pose,
}

impl Obstacle {
    /// A sphere of `radius` at `center`.
    pub fn sphere(name: &str, center: Vector3<f64>, radius: f64) -> Obstacle {
        Obstacle { name: name.to_string(), shape: Shape::Sphere { radius }, pose: Pose::from_translation(center) }
    }

    /// Signed distance of a point in {s} to the obstacle [m]: negative inside. Exact for every
    /// shape; used as the point-membership test of Eq. 5.10 and as an independent oracle.
    pub fn signed_distance(&self, x: &Vector3<f64>) -> f64 {
        let l = self.pose.inverse().transform_point(x);
        match self.shape {
            Shape::Sphere { radius } => l.norm() - radius,
            Shape::Cuboid { half_extents } => {
                let q = l.abs() - half_extents;
                let outside = q.map(|v| v.max(0.0)).norm();
                outside + q.max().min(0.0)
            }
            Shape::Capsule { radius, half_length } => {
                let z = l.z.clamp(-half_length, half_length);
                (l - Vector3::new(0.0, 0.0, z)).norm() - radius
            }
            Shape::Cylinder { radius, half_length } => {
                let d = Vector3::new((l.x * l.x + l.y * l.y).sqrt() - radius, l.z.abs() - half_length, 0.0);
                let outside = (d.x.max(0.0).powi(2) + d.y.max(0.0).powi(2)).sqrt();
                outside + d.x.max(d.y).min(0.0)
            }
            Shape::HalfSpace => l.z,
        }
    }
}

/// The obstacles of a task and the clearance it requires.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Scene {
    /// Required clearance between any link and any obstacle [m] (≥ 0).
    pub margin: f64,
    /// The obstacles.
    pub obstacles: Vec<Obstacle>,
}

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
    center: Option<[f64; 3]>,
    rpy: Option<[f64; 3]>,
    radius: Option<f64>,
    half_extents: Option<[f64; 3]>,
    half_length: Option<f64>,
    point: Option<[f64; 3]>,
    normal: Option<[f64; 3]>,
}

const SHAPES: [&str; 5] = ["sphere", "box", "capsule", "cylinder", "half_space"];

impl Scene {
    /// The dissertation's three spheres (§5.3): diameters 20 cm at (0.5, 0, 0.35) and
    /// (0.6, −0.13, 0.4), 40 cm at (0.5, 0, 0), with no margin.
    pub fn thesis_spheres() -> Scene {
        Scene {
            margin: 0.0,
            obstacles: vec![
                Obstacle::sphere("sphere 1", Vector3::new(0.5, 0.0, 0.35), 0.1),
                Obstacle::sphere("sphere 2", Vector3::new(0.6, -0.13, 0.4), 0.1),
                Obstacle::sphere("sphere 3", Vector3::new(0.5, 0.0, 0.0), 0.2),
            ],
        }
    }

    /// Parses an obstacle file's text; `origin` names the file in messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Scene, SceneError> {
        let raw: RawScene = toml::from_str(text).map_err(|e| SceneError(format!("{origin}: {e}")))?;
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
            let vec3 = |v: Option<[f64; 3]>, field: &str| -> Result<Vector3<f64>, SceneError> {
                let x = v.ok_or_else(|| SceneError(format!("{} is missing", at(field))))?;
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
                match o.rpy {
                    None => Ok(Matrix3::identity()),
                    Some(r) => {
                        let r = vec3(Some(r), "rpy")?;
                        Ok(rpy_to_rotation(r.x, r.y, r.z))
                    }
                }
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
                        Pose::new(rotation()?, vec3(o.center, "center")?),
                    )
                }
                "box" => {
                    unused(&[
                        ("radius", o.radius.is_some()),
                        ("half_length", o.half_length.is_some()),
                        ("point", o.point.is_some()),
                        ("normal", o.normal.is_some()),
                    ])?;
                    let h = vec3(o.half_extents, "half_extents")?;
                    if let Some(k) = h.iter().position(|x| *x <= 0.0) {
                        return Err(SceneError(format!("{}[{k}] must be positive, got {}", at("half_extents"), h[k])));
                    }
                    (Shape::Cuboid { half_extents: h }, Pose::new(rotation()?, vec3(o.center, "center")?))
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
                    (shape, Pose::new(rotation()?, vec3(o.center, "center")?))
                }
                "half_space" => {
                    unused(&[
                        ("radius", o.radius.is_some()),
                        ("half_extents", o.half_extents.is_some()),
                        ("half_length", o.half_length.is_some()),
                        ("center", o.center.is_some()),
                        ("rpy", o.rpy.is_some()),
                    ])?;
                    let p = vec3(o.point, "point")?;
                    let nrm = vec3(o.normal, "normal")?;
                    if nrm.norm() < 1e-9 {
                        return Err(SceneError(format!("{} must not be zero", at("normal"))));
                    }
                    let z = nrm.normalize();
                    let a = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
                    let x = (a - z * z.dot(&a)).normalize();
                    (Shape::HalfSpace, Pose::new(Matrix3::from_columns(&[x, z.cross(&x), z]), p))
                }
                other => {
                    let hint = poe_core::urdf::closest(other, &SHAPES.map(String::from))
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
    pub fn from_file(path: &std::path::Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError(format!("cannot read obstacle file {}: {e}", path.display())))?;
        Scene::from_toml(&text, &path.display().to_string())
    }

    /// The smallest signed distance of a point to any obstacle, and that obstacle's index.
    pub fn point_distance(&self, x: &Vector3<f64>) -> Option<(f64, usize)> {
        self.obstacles.iter().enumerate().map(|(i, o)| (o.signed_distance(x), i)).min_by(|a, b| a.0.total_cmp(&b.0))
    }
}
