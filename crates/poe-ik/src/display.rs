//! What a viewer draws for a robot's links: the URDF's `<visual>` and `<collision>` elements as
//! the user's file wrote them (meshes by their URI), placed on the bodies of the chain. No
//! algorithm reads these: planning and clearance use [`crate::collision::RobotGeometry`]. They
//! exist so that a plan file's robot description (`poe_io::urdf::to_urdf_display`) draws the
//! arm the user loaded, with the same shapes and meshes, in poe's link frames.

use poe_core::Pose;
use serde::{Deserialize, Serialize};

/// A URDF shape, centred on its frame (URDF conventions), sizes in metres.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeGeometry {
    /// `<sphere radius>`.
    Sphere { radius: f64 },
    /// `<box size>`, given here as half the size along x, y, z.
    Box { half_extents: nalgebra::Vector3<f64> },
    /// `<cylinder radius length>`: the axis is the local z, |z| ≤ length / 2.
    Cylinder { radius: f64, length: f64 },
    /// `<capsule radius length>` (a URDF extension): the cylinder part of `length` along the
    /// local z axis, capped by hemispheres of `radius`.
    Capsule { radius: f64, length: f64 },
    /// `<mesh filename scale>` (scale per axis, default 1), the URI as the URDF wrote it.
    Mesh { filename: String, scale: [f64; 3] },
}

/// One `<visual>` or `<collision>` element on a body of the chain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkShape {
    /// The body it moves with, as [`poe_core::Frame::link`]: 0 is the base, i the body after
    /// movable joint i.
    pub link: usize,
    /// The URDF link that carries the element.
    pub name: String,
    /// The shape's frame (link frame × element origin) in {s} at θ = 0.
    pub home: Pose,
    pub geometry: ShapeGeometry,
    /// RGBA in [0, 1] from the element's `<material>` (its own `<color>` or the robot's material
    /// of that name), when it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub color: Option<[f64; 4]>,
}

/// A robot's drawn shapes. Empty for robots that have none of their own (the built-in Sawyer
/// and models built in code): their description then draws [`crate::collision::RobotGeometry`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotDisplay {
    /// The `<visual>` elements, in file order within each link.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub visuals: Vec<LinkShape>,
    /// The `<collision>` elements as written (meshes as meshes, not hulls).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub collisions: Vec<LinkShape>,
}

impl RobotDisplay {
    /// No shapes of its own.
    pub fn is_empty(&self) -> bool {
        self.visuals.is_empty() && self.collisions.is_empty()
    }
}
