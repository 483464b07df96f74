//! The arm's own drawings in a plan file: `/robot_geometry` (the collision parts, frame-locked
//! on the link frames of `/tf`), `/clearance` (`poe.Clearance` per sample) and `/closest_pair`
//! (the closest pair of points as a line and a label per sample).

use super::foxglove::{color, pose_json, stamp, xyz};
use super::write::FrameNames;
use super::*;
use nalgebra::Vector3;
use poe_core::{Model, Pose};
use poe_ik::collision::{Clearance, PartShape, RobotGeometry, Scene};
use serde_json::{Value, json};

/// Primitive lists of one SceneEntity, in Foxglove's field names.
#[derive(Default)]
struct Primitives {
    cubes: Vec<Value>,
    spheres: Vec<Value>,
    cylinders: Vec<Value>,
    triangles: Vec<Value>,
    lines: Vec<Value>,
    texts: Vec<Value>,
}

fn rgba(c: [f64; 4]) -> Value {
    color(c[0], c[1], c[2], c[3])
}

fn size(x: f64, y: f64, z: f64) -> Value {
    json!({"x": x, "y": y, "z": z})
}

fn entity(ns: u64, frame: &str, id: &str, locked: bool, meta: &[(&str, String)], p: Primitives) -> Value {
    let metadata: Vec<Value> = meta.iter().map(|(k, v)| json!({"key": k, "value": v})).collect();
    json!({"timestamp": stamp(ns), "frame_id": frame, "id": id,
        "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": locked, "metadata": metadata,
        "arrows": [], "cubes": p.cubes, "spheres": p.spheres, "cylinders": p.cylinders,
        "lines": p.lines, "triangles": p.triangles, "texts": p.texts, "models": []})
}

/// Adds the Foxglove primitives of `shape` at `pose` (a capsule is a cylinder and two spheres, a
/// hull its triangles).
fn push_part(out: &mut Primitives, shape: &PartShape, pose: &Pose, c: [f64; 4]) {
    let at = |dz: f64| pose.mul(&Pose::from_translation(Vector3::new(0.0, 0.0, dz)));
    match shape {
        PartShape::Sphere { radius } => {
            let d = 2.0 * radius;
            out.spheres.push(json!({"pose": pose_json(pose), "size": size(d, d, d), "color": rgba(c)}));
        }
        PartShape::Cuboid { half_extents } => {
            out.cubes.push(json!({"pose": pose_json(pose), "size": xyz(&(half_extents * 2.0)), "color": rgba(c)}));
        }
        PartShape::Cylinder { radius, half_length } | PartShape::Capsule { radius, half_length } => {
            let d = 2.0 * radius;
            out.cylinders.push(json!({"pose": pose_json(pose), "size": size(d, d, 2.0 * half_length),
                "bottom_scale": 1.0, "top_scale": 1.0, "color": rgba(c)}));
            if matches!(shape, PartShape::Capsule { .. }) {
                for dz in [-half_length, *half_length] {
                    out.spheres.push(json!({"pose": pose_json(&at(dz)), "size": size(d, d, d), "color": rgba(c)}));
                }
            }
        }
        PartShape::ConvexHull { vertices } => {
            let Some(tris) = crate::mesh::hull::hull_triangles(vertices) else { return };
            let points: Vec<Value> = tris.iter().flatten().map(xyz).collect();
            out.triangles.push(json!({"pose": pose_json(pose), "points": points, "color": rgba(c),
                "colors": [], "indices": []}));
        }
    }
}

/// The link frame a part of link `link` is drawn in (`base` for the fixed base).
pub(super) fn link_frame(names: &FrameNames, link: usize) -> &str {
    if link == 0 { BASE_FRAME } else { names.links.get(link - 1).map_or(BASE_FRAME, String::as_str) }
}

/// `/robot_geometry`: one frame-locked entity per link with parts, its primitives placed in the
/// link frame of `/tf` (the part's home pose seen from the link frame's home pose), so the arm
/// is drawn wherever meshes cannot be resolved.
pub(super) fn robot_geometry_update(model: &Model, geometry: &RobotGeometry, names: &FrameNames, ns: u64) -> Value {
    let links = model.joint_count();
    let mut entities = Vec::new();
    for link in 0..=links {
        let parts: Vec<_> = geometry.parts.iter().filter(|p| p.link == link).collect();
        if parts.is_empty() {
            continue;
        }
        let frame_home = if link == 0 { Pose::IDENTITY } else { *model.joint_home(link - 1) };
        let mut prims = Primitives::default();
        for p in &parts {
            push_part(&mut prims, &p.shape, &frame_home.inv_mul(&p.home), crate::urdf::part_color(p));
        }
        let frame = link_frame(names, link);
        let part_names = parts.iter().map(|p| p.name.as_str()).collect::<Vec<_>>().join(", ");
        entities.push(entity(ns, frame, frame, true, &[("link", frame.to_string()), ("parts", part_names)], prims));
    }
    json!({"deletions": [], "entities": entities})
}

/// The entity ids of the obstacles on `/obstacles` (names, made unique).
pub(super) fn obstacle_ids(scene: &Scene) -> Vec<String> {
    let mut used = std::collections::HashSet::new();
    scene
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let mut id = o.name.clone();
            if id.is_empty() || !used.insert(id.clone()) {
                id = format!("{} #{}", o.name, i + 1);
                used.insert(id.clone());
            }
            id
        })
        .collect()
}

/// The `poe.Clearance` message of one sample.
pub(super) fn clearance_json(
    c: &Clearance,
    margin: f64,
    geometry: &RobotGeometry,
    names: &FrameNames,
    ids: &[String],
    ns: u64,
) -> Value {
    let part = geometry.parts.get(c.part).map_or("", |p| p.name.as_str());
    json!({"timestamp": stamp(ns), "frame_id": BASE_FRAME, "distance_m": c.distance, "margin_m": margin,
        "clear": c.distance >= margin, "link_frame": link_frame(names, c.link), "part": part,
        "obstacle": ids.get(c.obstacle).map_or("", String::as_str),
        "point_on_link": xyz(&c.point_on_link), "point_on_obstacle": xyz(&c.point_on_obstacle)})
}

/// `/closest_pair` at one sample: the segment between the two points, a dot at each end and a
/// label with the distance in mm; green when the margin holds, red when it does not.
pub(super) fn closest_pair_update(c: &Clearance, margin: f64, ids: &[String], ns: u64) -> Value {
    let hue = if c.distance >= margin { [0.1, 0.65, 0.2, 1.0] } else { [0.9, 0.1, 0.1, 1.0] };
    let mut prims = Primitives::default();
    let ident = Pose::IDENTITY;
    prims.lines.push(json!({"type": 2, "pose": pose_json(&ident), "thickness": 0.004, "scale_invariant": false,
        "points": [xyz(&c.point_on_link), xyz(&c.point_on_obstacle)], "color": rgba(hue), "colors": [], "indices": []}));
    for p in [c.point_on_link, c.point_on_obstacle] {
        push_part(&mut prims, &PartShape::Sphere { radius: 0.008 }, &Pose::from_translation(p), hue);
    }
    let mid = (c.point_on_link + c.point_on_obstacle) * 0.5;
    let obstacle = ids.get(c.obstacle).map_or("", String::as_str);
    let label = format!("{:.1} mm to {obstacle}", c.distance * 1e3);
    prims.texts.push(json!({"pose": pose_json(&Pose::from_translation(mid + Vector3::new(0.0, 0.0, 0.03))),
        "billboard": true, "font_size": 14.0, "scale_invariant": true, "color": rgba(hue), "text": label}));
    let meta = [("distance_m", c.distance.to_string()), ("obstacle", obstacle.to_string())];
    json!({"deletions": [], "entities": [entity(ns, BASE_FRAME, "closest pair", false, &meta, prims)]})
}
