//! The collision geometry of a URDF: the `<collision>` shapes as [`CollisionGeometry`], and the
//! loaded robot's [`RobotGeometry`] for `poe_ik::collision`.

use super::{LoadedUrdf, UrdfError};
use crate::mesh::{self, MeshContext};
use nalgebra::Vector3;
use poe_ik::collision::{MESH_CAPSULE_RADIUS, Part, PartShape, RobotGeometry, chain_anchors, segment_part};
use poe_ik::robot::PartSource;

/// A URDF collision (or visual) shape: [`poe_ik::display::ShapeGeometry`], which the robot's
/// [`poe_ik::display::RobotDisplay`] keeps as written. A `<mesh>` is read by
/// [`robot_geometry_meshes`] (`crate::mesh`), a capsule in [`robot_geometry_with`].
pub use poe_ik::display::ShapeGeometry as CollisionGeometry;

pub(crate) fn collision_geometry(link: &str, g: &urdf_rs::Geometry) -> Result<CollisionGeometry, UrdfError> {
    let check = |what: &str, xs: &[f64]| {
        if poe_core::first_non_finite(xs).is_none() {
            Ok(())
        } else {
            Err(UrdfError::NonFinite { what: format!("collision {what} of link '{link}'") })
        }
    };
    Ok(match g {
        urdf_rs::Geometry::Sphere { radius } => {
            check("sphere radius", &[*radius])?;
            CollisionGeometry::Sphere { radius: *radius }
        }
        urdf_rs::Geometry::Box { size } => {
            check("box size", &size.0)?;
            CollisionGeometry::Box { half_extents: Vector3::from(size.0) * 0.5 }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            check("cylinder size", &[*radius, *length])?;
            CollisionGeometry::Cylinder { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            check("capsule size", &[*radius, *length])?;
            CollisionGeometry::Capsule { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.as_ref().map_or([1.0; 3], |v| v.0);
            check("mesh scale", &scale)?;
            CollisionGeometry::Mesh { filename: filename.clone(), scale }
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Collision geometry of a loaded URDF, for poe_ik::collision.

/// The collision primitives of a loaded URDF ([`LoadedUrdf::collisions`]). A `<mesh>` is
/// replaced by a capsule of [`MESH_CAPSULE_RADIUS`] along the link (the segment
/// [`RobotGeometry::capsules_along_chain`] uses; one per link however many meshes it has);
/// primitives with a zero or negative size are left out. A URDF without any collision
/// element gives an empty geometry: use [`RobotGeometry::capsules_along_chain`] then.
/// [`robot_geometry_with`] also says what was replaced or left out.
pub fn robot_geometry(loaded: &LoadedUrdf) -> RobotGeometry {
    robot_geometry_with(loaded, MESH_CAPSULE_RADIUS).0
}

/// [`robot_geometry`] with the capsule radius for meshes \[m\], and notes naming
/// each replaced mesh and each primitive left out.
pub fn robot_geometry_with(loaded: &LoadedUrdf, mesh_radius: f64) -> (RobotGeometry, Vec<String>) {
    let (g, notes, _) = geometry(loaded, mesh_radius, None);
    (g, notes)
}

/// The collision geometry with each `<mesh>` read as its convex hull ([`crate::mesh`], scale
/// and origin applied, URIs resolved by `ctx`). A mesh that cannot be found or read becomes the
/// capsule of [`robot_geometry_with`] (one per link), with a note naming the file and why (the
/// places searched, or the parser's error).
/// Also returns where each part came from (same order as the parts).
pub fn robot_geometry_meshes(
    loaded: &LoadedUrdf,
    mesh_radius: f64,
    ctx: &MeshContext,
) -> (RobotGeometry, Vec<String>, Vec<PartSource>) {
    geometry(loaded, mesh_radius, Some(ctx))
}

fn geometry(
    loaded: &LoadedUrdf,
    mesh_radius: f64,
    ctx: Option<&MeshContext>,
) -> (RobotGeometry, Vec<String>, Vec<PartSource>) {
    let model = &loaded.model;
    let anchors = chain_anchors(model);
    let mut parts = Vec::new();
    let mut sources = Vec::new();
    let mut notes = Vec::new();
    let mut meshed = vec![false; model.joint_count() + 1];
    for c in &loaded.collisions {
        let shape = match &c.geometry {
            CollisionGeometry::Sphere { radius } => PartShape::Sphere { radius: *radius },
            CollisionGeometry::Box { half_extents } => PartShape::Cuboid { half_extents: *half_extents },
            CollisionGeometry::Cylinder { radius, length } => {
                PartShape::Cylinder { radius: *radius, half_length: length / 2.0 }
            }
            CollisionGeometry::Capsule { radius, length } => {
                PartShape::Capsule { radius: *radius, half_length: length / 2.0 }
            }
            CollisionGeometry::Mesh { filename, scale } => {
                let why = match ctx.map(|ctx| mesh::load_hull(filename, *scale, ctx)) {
                    Some(Ok(h)) => {
                        sources.push(PartSource { mesh: Some(h.path.display().to_string()), fallback: false });
                        // The part frame is put at the centre of the hull's bounding box: the
                        // checker's broad phase bounds a part by a ball about its frame origin,
                        // and a mesh's own frame is its link's, often at one end of the link
                        // (the Panda's SI-PoE plan of tests/zoo: 234 → 188 ms with this).
                        let (centre, vertices) = centred(&h.vertices);
                        parts.push(Part {
                            name: c.name.clone(),
                            link: c.link,
                            home: c.home.mul(&poe_core::Pose::from_translation(centre)),
                            shape: PartShape::ConvexHull { vertices },
                        });
                        continue;
                    }
                    Some(Err(e)) => format!(" ({e})"),
                    None => String::new(),
                };
                if c.link < meshed.len() && !meshed[c.link] {
                    meshed[c.link] = true;
                    // Link k (≥ 1) runs from anchor k to anchor k + 1; the base from {s}'s
                    // origin to anchor 1.
                    let (a, b) = if c.link == 0 {
                        (Vector3::zeros(), anchors[0])
                    } else {
                        (anchors[c.link - 1], anchors[c.link])
                    };
                    parts.push(segment_part(c.name.clone(), c.link, a, b, mesh_radius));
                    sources.push(PartSource { mesh: Some(filename.clone()), fallback: true });
                    notes.push(format!(
                        "link '{}': mesh '{filename}' replaced by a capsule of radius {mesh_radius} m along the link{why}",
                        c.name
                    ));
                } else if !why.is_empty() {
                    notes.push(format!("link '{}': mesh '{filename}' not read{why}", c.name));
                }
                continue;
            }
        };
        if !shape.is_valid() {
            notes.push(format!("link '{}': collision {shape:?} has a non-positive size; left out", c.name));
            continue;
        }
        parts.push(Part { name: c.name.clone(), link: c.link, home: c.home, shape });
        sources.push(PartSource::default());
    }
    (RobotGeometry { parts }, notes, sources)
}

/// The centre of the bounding box of `v` and the points relative to it.
fn centred(v: &[Vector3<f64>]) -> (Vector3<f64>, poe_ik::collision::HullPoints) {
    let (mut lo, mut hi) = (Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY));
    for p in v {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let c = if v.is_empty() { Vector3::zeros() } else { (lo + hi) * 0.5 };
    (c, poe_ik::collision::HullPoints::new(v.iter().map(|p| p - c).collect()))
}
