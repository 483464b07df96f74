//! The arm's collision geometry: shapes rigidly attached to links, placed at θ = 0.

use nalgebra::{Matrix3, Vector3};
use poe_core::so3::{rot_z, rpy_to_rotation};
use poe_core::{Data, Model, Pose, robots};
use std::sync::Arc;

/// Radius \[m\] of the capsule that `poe_io::urdf::robot_geometry` puts in place of a `<mesh>`
/// collision element (poe does not read meshes). 5 cm is about the half-width of a
/// Sawyer- or UR5-sized link; use `poe_io::urdf::robot_geometry_with` to choose another.
pub const MESH_CAPSULE_RADIUS: f64 = 0.05;

/// Segments shorter than this \[m\] become spheres in [`RobotGeometry::capsules_along_chain`].
const MIN_SEGMENT: f64 = 1e-9;

/// The vertices of a convex hull in the part frame \[m\], shared (cloning a [`PartShape`] copies
/// a pointer, not the points). Serde: a list of `[x, y, z]`.
#[derive(Clone, Debug, PartialEq)]
pub struct HullPoints(Arc<[Vector3<f64>]>);

impl HullPoints {
    /// Wraps `points` (any point set: the checker takes their convex hull).
    pub fn new(points: Vec<Vector3<f64>>) -> HullPoints {
        HullPoints(points.into())
    }
}

impl std::ops::Deref for HullPoints {
    type Target = [Vector3<f64>];
    fn deref(&self) -> &[Vector3<f64>] {
        &self.0
    }
}

impl serde::Serialize for HullPoints {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serde::Serialize::serialize(&*self.0, s)
    }
}

impl<'de> serde::Deserialize<'de> for HullPoints {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<HullPoints, D::Error> {
        Ok(HullPoints::new(<Vec<Vector3<f64>> as serde::Deserialize>::deserialize(d)?))
    }
}

/// The shape of a collision part in its own frame (see [`Part::home`]); sizes in metres. Serde
/// as [`crate::collision::Shape`]: `{"kind": "capsule", "radius": 0.05, "half_length": 0.1}`;
/// a hull is `{"kind": "convex-hull", "vertices": [[x, y, z], …]}`. `Clone` is cheap (a hull's
/// points are behind an `Arc`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PartShape {
    /// A ball of `radius` about the origin.
    Sphere { radius: f64 },
    /// The points within `radius` of the segment from −half_length·z to +half_length·z.
    Capsule { radius: f64, half_length: f64 },
    /// A solid cylinder of `radius` about the local z axis, |z| ≤ half_length.
    Cylinder { radius: f64, half_length: f64 },
    /// A box with `half_extents` along the local x, y, z (`"box"`).
    #[serde(rename = "box", alias = "cuboid")]
    Cuboid { half_extents: Vector3<f64> },
    /// The convex hull of `vertices` (part frame): a URDF `<mesh>`'s hull (`poe_io::mesh`).
    /// At least 4 points, not all in one plane.
    ConvexHull { vertices: HullPoints },
}

/// Whether `points` span a solid: 4 finite points not within ~1e-12 m³ of one plane (the
/// tetrahedron of the extreme points has a non-negligible volume relative to the spread).
fn spans_volume(points: &[Vector3<f64>]) -> bool {
    if points.len() < 4 || points.iter().any(|p| !p.iter().all(|x| x.is_finite())) {
        return false;
    }
    let a = points[0];
    let Some(b) = points.iter().max_by(|p, q| (*p - a).norm().total_cmp(&(*q - a).norm())) else { return false };
    let ab = b - a;
    let spread = ab.norm();
    if spread <= 0.0 {
        return false;
    }
    let Some(c) = points.iter().max_by(|p, q| ab.cross(&(*p - a)).norm().total_cmp(&ab.cross(&(*q - a)).norm())) else {
        return false;
    };
    let n = ab.cross(&(c - a));
    if n.norm() <= 1e-9 * spread * spread {
        return false;
    }
    let n = n.normalize();
    points.iter().any(|p| n.dot(&(p - a)).abs() > 1e-9 * spread)
}

impl PartShape {
    /// Radius of the smallest ball about the part frame's origin that contains the shape \[m\].
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            PartShape::Sphere { radius } => radius,
            PartShape::Capsule { radius, half_length } => radius + half_length,
            PartShape::Cylinder { radius, half_length } => radius.hypot(half_length),
            PartShape::Cuboid { half_extents } => half_extents.norm(),
            PartShape::ConvexHull { ref vertices } => vertices.iter().map(|v| v.norm()).fold(0.0, f64::max),
        }
    }

    /// Whether every size is finite and positive (a capsule's half length may be 0); for a hull,
    /// whether its points are finite and span a volume.
    pub fn is_valid(&self) -> bool {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        match *self {
            PartShape::Sphere { radius } => pos(radius),
            PartShape::Capsule { radius, half_length } => pos(radius) && half_length.is_finite() && half_length >= 0.0,
            PartShape::Cylinder { radius, half_length } => pos(radius) && pos(half_length),
            PartShape::Cuboid { half_extents } => half_extents.iter().all(|&x| pos(x)),
            PartShape::ConvexHull { ref vertices } => spans_volume(vertices),
        }
    }
}

/// One collision part: a shape rigidly attached to link `link` (0 = base, i = after joint i).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part {
    /// Name for messages (the URDF link name for URDF and Sawyer geometry).
    pub name: String,
    /// The link it moves with, as [`poe_core::Frame::link`].
    pub link: usize,
    /// The part frame in {s} at θ = 0.
    pub home: Pose,
    /// The shape in the part frame.
    pub shape: PartShape,
}

/// The collision geometry of an arm: a list of parts.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotGeometry {
    /// The parts, in no particular order.
    pub parts: Vec<Part>,
}

/// One row of the Sawyer's joint-origin table: (joint, xyz \[m\], rpy \[rad\]).
type Origin = (&'static str, [f64; 3], [f64; 3]);

/// Joint origins of `sawyer_base.urdf.xacro` (RethinkRobotics/sawyer_robot, master
/// d1ef3d0, gazebo:=false), parent → child, copied from `shared/reference/SAWYER.md` "Joint
/// origins": right_j0..right_j6, then the fixed right_hand. `right_arm_mount` is the identity, so
/// {s} = `base` = `right_arm_base_link`. The numbers are the source's, character for character,
/// including its π/2 ≈ 1.57079632679 and π ≈ 3.1416.
#[allow(clippy::approx_constant)]
const SAWYER_ORIGINS: [Origin; 8] = [
    ("right_j0", [0.0, 0.0, 0.08], [0.0, 0.0, 0.0]),
    ("right_j1", [0.081, 0.05, 0.237], [-1.57079632679, 1.57079632679, 0.0]),
    ("right_j2", [0.0, -0.14, 0.1425], [1.57079632679, 0.0, 0.0]),
    ("right_j3", [0.0, -0.042, 0.26], [-1.57079632679, 0.0, 0.0]),
    ("right_j4", [0.0, -0.125, -0.1265], [1.57079632679, 0.0, 0.0]),
    ("right_j5", [0.0, 0.031, 0.275], [-1.57079632679, 0.0, 0.0]),
    ("right_j6", [0.0, -0.11, 0.1053], [-1.57079632679, -0.17453, 3.1416]),
    ("right_hand", [0.0, 0.0, 0.0245], [0.0, 0.0, 1.570796]),
];

/// Where a Sawyer collision primitive hangs: which URDF frame carries it.
#[derive(Clone, Copy)]
enum SawyerFrame {
    /// `right_arm_base_link` (= {s}).
    Base,
    /// `right_l{k}`, k = 0..=6 (k = 6 with the thesis's θ7 convention, see below).
    L(usize),
    /// `right_hand` (fixed to right_l6).
    Hand,
    /// `head`: on right_l0 through `head_pan` at (0, 0, 0.2965), rpy 0, axis z.
    Head,
}

/// The collision primitives of `sawyer_base.urdf.xacro` (SAWYER.md "Collision primitives"; all
/// origins have rpy = 0): (URDF link, carrier frame, origin xyz in it, shape). Cylinders are
/// `length`/2 = half_length. `right_l1_2`, `right_l2_2` and `right_l4_2` are fixed to
/// right_l1, right_l2 and right_l4 with identity origins, so they sit in those frames.
const SAWYER_PRIMITIVES: [(&str, SawyerFrame, [f64; 3], PartShape); 13] = [
    (
        "right_arm_base_link",
        SawyerFrame::Base,
        [0.0, 0.0, 0.12],
        PartShape::Cylinder { radius: 0.08, half_length: 0.12 },
    ),
    ("right_l0", SawyerFrame::L(0), [0.08, 0.0, 0.23], PartShape::Sphere { radius: 0.07 }),
    ("head", SawyerFrame::Head, [0.0, 0.0, 0.08], PartShape::Sphere { radius: 0.18 }),
    ("right_l1", SawyerFrame::L(1), [0.0, 0.0, 0.1225], PartShape::Sphere { radius: 0.07 }),
    ("right_l1_2", SawyerFrame::L(1), [0.0, 0.0, 0.035], PartShape::Cylinder { radius: 0.07, half_length: 0.07 }),
    ("right_l2", SawyerFrame::L(2), [0.0, 0.0, 0.08], PartShape::Cylinder { radius: 0.06, half_length: 0.17 }),
    ("right_l2_2", SawyerFrame::L(2), [0.0, 0.0, 0.26], PartShape::Sphere { radius: 0.06 }),
    ("right_l3", SawyerFrame::L(3), [0.0, -0.01, -0.12], PartShape::Sphere { radius: 0.06 }),
    ("right_l4", SawyerFrame::L(4), [0.0, 0.0, 0.11], PartShape::Cylinder { radius: 0.045, half_length: 0.15 }),
    ("right_l4_2", SawyerFrame::L(4), [0.0, 0.01, 0.26], PartShape::Sphere { radius: 0.06 }),
    ("right_l5", SawyerFrame::L(5), [0.0, 0.0, 0.1], PartShape::Sphere { radius: 0.06 }),
    ("right_l6", SawyerFrame::L(6), [0.0, 0.015, -0.01], PartShape::Cylinder { radius: 0.055, half_length: 0.025 }),
    ("right_hand", SawyerFrame::Hand, [0.0, 0.0, 0.02], PartShape::Cylinder { radius: 0.035, half_length: 0.015 }),
];

fn origin_pose(o: &Origin) -> Pose {
    let (_, xyz, [r, p, y]) = *o;
    Pose::new(rpy_to_rotation(r, p, y), Vector3::from(xyz))
}

/// The Sawyer URDF link frames at θ = 0 of the dissertation's model, in {s}: right_l0..right_l6,
/// with right_l6 turned by +[`robots::SAWYER_J7_OFFSET`] about its own z axis (see
/// [`RobotGeometry::sawyer`]).
pub(crate) fn sawyer_link_frames() -> [Pose; 7] {
    let mut frames = [Pose::IDENTITY; 7];
    let mut t = Pose::IDENTITY; // right_arm_base_link = base = {s}
    for k in 0..7 {
        t = t.mul(&origin_pose(&SAWYER_ORIGINS[k]));
        frames[k] = t;
    }
    // The thesis's θ7 = 0 is the robot's right_j6 = +0.17453 rad: the −0.17453 rad pitch of the
    // right_j6 origin (a rotation about the child's own z, the j7 axis) is undone.
    frames[6] = frames[6].mul(&Pose::new(rot_z(robots::SAWYER_J7_OFFSET), Vector3::zeros()));
    frames
}

/// Projection of `x` onto the line through `o` along the unit vector `z`.
fn project_on_line(x: &Vector3<f64>, o: &Vector3<f64>, z: &Vector3<f64>) -> Vector3<f64> {
    o + z * z.dot(&(x - o))
}

/// A frame with z along the unit vector `z` and origin `o`.
fn frame_along(z: &Vector3<f64>, o: Vector3<f64>) -> Pose {
    let a = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let x = (a - z * z.dot(&a)).normalize();
    Pose::new(Matrix3::from_columns(&[x, z.cross(&x), *z]), o)
}

/// A capsule of `radius` from `a` to `b` (a sphere if they coincide) attached to `link`.
pub fn segment_part(name: String, link: usize, a: Vector3<f64>, b: Vector3<f64>, radius: f64) -> Part {
    let d = b - a;
    let len = d.norm();
    let mid = (a + b) * 0.5;
    if len < MIN_SEGMENT {
        return Part { name, link, home: Pose::from_translation(mid), shape: PartShape::Sphere { radius } };
    }
    Part {
        name,
        link,
        home: frame_along(&(d / len), mid),
        shape: PartShape::Capsule { radius, half_length: len / 2.0 },
    }
}

/// The chain's skeleton at θ = 0: anchor points p_1..p_n on the joint axes (p_1 = the foot of
/// {s}'s origin on axis 1, p_{k+1} = the foot of p_k on axis k + 1) and the tool origin, so
/// link k runs from p_k to p_{k+1} (p_{n+1} = tool). On a tree (or with mimic joints) there is
/// one anchor per tree joint, the foot of its parent link's anchor on its axis (every joint at
/// 0), then the tool origin.
pub fn chain_anchors(model: &Model) -> Vec<Vector3<f64>> {
    let (n, nj) = (model.dof(), model.joint_count());
    let mut data = Data::new(model);
    let zeros = [0.0; poe_core::MAX_DOF];
    // θ = 0 has the right size, so FK cannot fail.
    let _ = model.fk_space(&mut data, &zeros[..n]);
    let mut anchors: Vec<Vector3<f64>> = Vec::with_capacity(nj + 1);
    let mut p = Vector3::zeros();
    for k in 0..nj {
        let j = if model.is_serial() {
            data.joint_frame_pose(k)
        } else {
            let parent = model.parent(k);
            p = if parent == 0 { Vector3::zeros() } else { anchors[parent - 1] };
            model.joint_home(k)
        };
        p = project_on_line(&p, &j.translation, &j.rotation.column(2).into_owned());
        anchors.push(p);
    }
    anchors.push(model.tool_home().translation);
    anchors
}

/// Where the capsule of link k + 1 (after tree joint k) ends on a tree: the tool origin if the
/// tool rides on it, else the anchor of its first child joint on the tool's path (or of its
/// first child at all), else its own anchor (a sphere).
fn link_end(model: &Model, anchors: &[Vector3<f64>], k: usize) -> Vector3<f64> {
    let nj = model.joint_count();
    if model.tool_link() == k + 1 {
        return anchors[nj];
    }
    let children: Vec<usize> = (k + 1..nj).filter(|&c| model.parent(c) == k + 1).collect();
    let tool_path = |c: usize| {
        let mut l = model.tool_link();
        while l > 0 {
            if l == c + 1 {
                return true;
            }
            l = model.parent(l - 1);
        }
        false
    };
    match children.iter().find(|&&c| tool_path(c)).or(children.first()) {
        Some(&c) => anchors[c],
        None => anchors[k],
    }
}

impl RobotGeometry {
    /// The built-in Sawyer's collision primitives (13 parts), sized and placed as in the
    /// official URDF and attached to the dissertation's model ([`robots::sawyer`]).
    ///
    /// Where the numbers come from (`shared/reference/SAWYER.md`, copied from
    /// `sawyer_base.urdf.xacro`): each primitive's origin in its URDF link frame and its size
    /// are the "Collision primitives" table; the link frames at θ = 0 are composed from the
    /// "Joint origins" table (base → right_j0 → … → right_j6 → right_hand). The model's space
    /// frame is `base`, as in the URDF, and its screw axes agree with the URDF's at 4 d.p.
    /// The thesis's θ7 is the robot's right_j6 − 0.17453 rad ([`robots::SAWYER_J7_OFFSET`]):
    /// its link 7 at θ7 = 0 is the URDF's right_l6 at right_j6 = +0.17453 rad. So the right_l6
    /// and right_hand primitives are placed in the right_l6 frame turned by +0.17453 rad about
    /// its z (the j7 axis), which undoes the −0.17453 rad term of the right_j6 origin.
    ///
    /// Parts: the fixed base cylinder (`right_arm_base_link`, link 0); right_l0 and the `head`
    /// sphere (link 1; the head hangs off right_l0 through `head_pan`, whose axis passes
    /// through the sphere's centre, so the sphere is where it is for any head angle); right_l1
    /// and right_l1_2 (link 2); right_l2 and right_l2_2 (link 3); right_l3 (link 4); right_l4
    /// and right_l4_2 (link 5); right_l5 (link 6); right_l6 and right_hand (link 7). The
    /// pedestal, controller box and feet of the full URDF are left out: they are the stand,
    /// below the base, and would always intersect a table half-space.
    pub fn sawyer() -> RobotGeometry {
        let l = sawyer_link_frames();
        let hand = l[6].mul(&origin_pose(&SAWYER_ORIGINS[7]));
        let head = l[0].mul(&Pose::from_translation(Vector3::new(0.0, 0.0, 0.2965)));
        let parts = SAWYER_PRIMITIVES
            .iter()
            .map(|(name, frame, xyz, shape)| {
                let (carrier, link) = match *frame {
                    SawyerFrame::Base => (Pose::IDENTITY, 0),
                    SawyerFrame::L(k) => (l[k], k + 1),
                    SawyerFrame::Hand => (hand, 7),
                    SawyerFrame::Head => (head, 1),
                };
                Part {
                    name: name.to_string(),
                    link,
                    home: carrier.mul(&Pose::from_translation(Vector3::from(*xyz))),
                    shape: shape.clone(),
                }
            })
            .collect();
        RobotGeometry { parts }
    }

    /// A capsule of `radius` \[m\] along every link (the generic fallback when a model has no
    /// geometry). Link k runs between anchor points on consecutive joint axes at θ = 0: p_1 is
    /// the foot of {s}'s origin on axis 1, p_{k+1} the foot of p_k on axis k + 1, and the last
    /// link ends at the tool origin. A link whose two anchors coincide (intersecting axes)
    /// becomes a sphere of `radius`. Parts are named after the model's links.
    pub fn capsules_along_chain(model: &Model, radius: f64) -> RobotGeometry {
        let anchors = chain_anchors(model);
        let serial = model.is_serial();
        let parts = (0..model.joint_count())
            .map(|k| {
                let name = model.links()[k].name.as_str().to_string();
                let name = if name.is_empty() { format!("link {}", k + 1) } else { name };
                let end = if serial { anchors[k + 1] } else { link_end(model, &anchors, k) };
                segment_part(name, k + 1, anchors[k], end, radius)
            })
            .collect();
        RobotGeometry { parts }
    }
}
