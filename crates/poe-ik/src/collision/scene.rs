//! Obstacles in the workspace: shapes placed in the space frame {s}, and the clearance a task
//! requires. The obstacle file (TOML) that builds a [`Scene`] is read by `poe_io::obstacles`.

use nalgebra::Vector3;
use poe_core::Pose;

/// The geometry of an obstacle, in its own frame (see [`Obstacle::pose`]). Serde:
/// `{"kind": "sphere", "radius": 0.1}`, `{"kind": "box", "half_extents": [x, y, z]}`,
/// `"capsule"`/`"cylinder"` with `radius` and `half_length`, `{"kind": "half-space"}`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Shape {
    /// A ball of `radius` [m] about the origin.
    Sphere { radius: f64 },
    /// A box with `half_extents` along the local x, y, z [m] (`"box"`, as in the obstacle file).
    #[serde(rename = "box", alias = "cuboid")]
    Cuboid { half_extents: Vector3<f64> },
    /// A capsule: the points within `radius` of the segment from −half_length·z to +half_length·z.
    Capsule { radius: f64, half_length: f64 },
    /// A solid cylinder of `radius` about the local z axis, |z| ≤ half_length.
    Cylinder { radius: f64, half_length: f64 },
    /// The half-space z ≤ 0 of the local frame (its pose puts the boundary plane in the world).
    HalfSpace,
}

/// An obstacle: a shape placed in the space frame {s}.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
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
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scene {
    /// Required clearance between any link and any obstacle [m] (≥ 0).
    pub margin: f64,
    /// The obstacles.
    pub obstacles: Vec<Obstacle>,
}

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

    /// The smallest signed distance of a point to any obstacle, and that obstacle's index.
    pub fn point_distance(&self, x: &Vector3<f64>) -> Option<(f64, usize)> {
        self.obstacles.iter().enumerate().map(|(i, o)| (o.signed_distance(x), i)).min_by(|a, b| a.0.total_cmp(&b.0))
    }
}
