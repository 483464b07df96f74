//! The listing of a robot's collision shapes that `poe model --json` ("shapes") and the wheel's
//! `Robot.shapes()` both print: per part, its link, kind, sizes or vertex count, the mesh file
//! it came from and whether it is a capsule standing in for a mesh.

use poe_ik::Robot;
use poe_ik::collision::PartShape;

/// One collision part, as listed.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ShapeInfo {
    /// The URDF link that carries it (the part's name).
    pub link: String,
    /// The body it moves with (0 = base, i = after movable joint i).
    pub body: usize,
    /// "sphere", "capsule", "cylinder", "box" or "convex-hull".
    pub kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_length: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_extents: Option<[f64; 3]>,
    /// A hull's vertex count.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vertices: Option<usize>,
    /// The mesh file it was read from (or the URI of a mesh that was not found); null for a
    /// URDF primitive or when unknown.
    pub mesh: Option<String>,
    /// A capsule standing in for a mesh that could not be found or read.
    pub fallback: bool,
}

/// The robot's collision parts, in [`poe_ik::collision::RobotGeometry::parts`] order.
pub fn shapes(robot: &Robot) -> Vec<ShapeInfo> {
    robot
        .geometry
        .parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let src = robot.part_sources.get(i).cloned().unwrap_or_default();
            let mut s = ShapeInfo {
                link: p.name.clone(),
                body: p.link,
                kind: "",
                radius: None,
                half_length: None,
                half_extents: None,
                vertices: None,
                mesh: src.mesh,
                fallback: src.fallback,
            };
            match p.shape {
                PartShape::Sphere { radius } => (s.kind, s.radius) = ("sphere", Some(radius)),
                PartShape::Capsule { radius, half_length } => {
                    (s.kind, s.radius, s.half_length) = ("capsule", Some(radius), Some(half_length))
                }
                PartShape::Cylinder { radius, half_length } => {
                    (s.kind, s.radius, s.half_length) = ("cylinder", Some(radius), Some(half_length))
                }
                PartShape::Cuboid { half_extents } => (s.kind, s.half_extents) = ("box", Some(half_extents.into())),
                PartShape::ConvexHull { ref vertices } => (s.kind, s.vertices) = ("convex-hull", Some(vertices.len())),
            }
            s
        })
        .collect()
}

/// The outward face planes (n, d) of the convex hull of `vertices` (n·x ≤ d inside, |n| = 1),
/// one per triangle of parry's quickhull: for checking that points lie inside a hull part.
pub fn hull_planes(vertices: &[nalgebra::Vector3<f64>]) -> Vec<[f64; 4]> {
    use parry3d_f64::glamx::DVec3;
    let pts: Vec<DVec3> = vertices.iter().map(|v| DVec3::new(v.x, v.y, v.z)).collect();
    let Ok((v, tris)) = parry3d_f64::transformation::try_convex_hull(&pts) else { return Vec::new() };
    tris.iter()
        .filter_map(|t| {
            let (a, b, c) = (v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
            let n = (b - a).cross(c - a).try_normalize()?;
            Some([n.x, n.y, n.z, n.dot(a)])
        })
        .collect()
}
