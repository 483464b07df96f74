//! Foxglove JSON schemas (the official files, embedded verbatim) and the JSON of transforms,
//! poses and obstacle scenes.

use super::*;
use super::{HALF_SPACE_SIZE_M, HALF_SPACE_THICKNESS_M};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use poe_core::Pose;
use poe_ik::collision::{Scene, Shape};
use serde_json::{Value, json};

/// The official Foxglove JSON Schemas, copied unchanged from the `foxglove/foxglove-sdk`
/// repository (`schemas/jsonschema/`; `crates/poe-io/schemas/foxglove/README.md` says which
/// commit) and embedded byte for byte as the channels' schemas, so that every reader that knows
/// them (Foxglove, Lichtblick) parses them as it parses its own.
pub mod schema {
    /// `foxglove.FrameTransforms` (`/tf`).
    pub const FRAME_TRANSFORMS: &str = include_str!("../../schemas/foxglove/FrameTransforms.json");
    /// `foxglove.PoseInFrame` (`/tool_pose`).
    pub const POSE_IN_FRAME: &str = include_str!("../../schemas/foxglove/PoseInFrame.json");
    /// `foxglove.PosesInFrame` (`/desired_path`).
    pub const POSES_IN_FRAME: &str = include_str!("../../schemas/foxglove/PosesInFrame.json");
    /// `foxglove.SceneUpdate` (`/obstacles`, `/robot_geometry`, `/closest_pair`).
    pub const SCENE_UPDATE: &str = include_str!("../../schemas/foxglove/SceneUpdate.json");
    /// `poe.Clearance` (`/clearance`): poe's own schema, written in the same style.
    pub const CLEARANCE: &str = include_str!("../../schemas/poe/Clearance.json");
}

pub(super) fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// (x, y, z, w) with w ≥ 0.
pub(super) fn quaternion(r: &Matrix3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let c = q.into_inner().coords; // (i, j, k, w)
    let s = if c.w < 0.0 { -1.0 } else { 1.0 };
    [s * c.x, s * c.y, s * c.z, s * c.w]
}

pub(super) fn xyz(v: &Vector3<f64>) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

pub(super) fn pose_json(p: &Pose) -> Value {
    let [x, y, z, w] = quaternion(&p.rotation);
    json!({"position": xyz(&p.translation), "orientation": {"x": x, "y": y, "z": z, "w": w}})
}

pub(super) fn transform_json(ns: u64, parent: &str, child: &str, p: &Pose) -> Value {
    let [x, y, z, w] = quaternion(&p.rotation);
    json!({"timestamp": stamp(ns), "parent_frame_id": parent, "child_frame_id": child,
        "translation": xyz(&p.translation), "rotation": {"x": x, "y": y, "z": z, "w": w}})
}

pub(super) fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

pub(super) fn json_bytes(v: &Value) -> Vec<u8> {
    // A Value always serializes.
    serde_json::to_vec(v).unwrap_or_default()
}

pub(super) fn scene_update(scene: &Scene, ns: u64) -> Value {
    let solid = color(0.85, 0.25, 0.2, 0.6);
    let plane = color(0.5, 0.5, 0.55, 0.35);
    let ids = super::robot_scene::obstacle_ids(scene);
    let entities: Vec<Value> = scene
        .obstacles
        .iter()
        .zip(&ids)
        .map(|(o, id)| {
            let (mut cubes, mut spheres, mut cylinders) = (Vec::new(), Vec::new(), Vec::new());
            let at = |dz: f64| o.pose.mul(&Pose::from_translation(Vector3::new(0.0, 0.0, dz)));
            let size = |x: f64, y: f64, z: f64| json!({"x": x, "y": y, "z": z});
            let kind = match o.shape {
                Shape::Sphere { radius } => {
                    let d = 2.0 * radius;
                    spheres.push(json!({"pose": pose_json(&o.pose), "size": size(d, d, d), "color": solid}));
                    "sphere"
                }
                Shape::Cuboid { half_extents: h } => {
                    cubes.push(json!({"pose": pose_json(&o.pose), "size": xyz(&(h * 2.0)), "color": solid}));
                    "box"
                }
                Shape::Cylinder { radius, half_length } => {
                    let d = 2.0 * radius;
                    cylinders.push(json!({"pose": pose_json(&o.pose), "size": size(d, d, 2.0 * half_length),
                        "bottom_scale": 1.0, "top_scale": 1.0, "color": solid}));
                    "cylinder"
                }
                Shape::Capsule { radius, half_length } => {
                    let d = 2.0 * radius;
                    cylinders.push(json!({"pose": pose_json(&o.pose), "size": size(d, d, 2.0 * half_length),
                        "bottom_scale": 1.0, "top_scale": 1.0, "color": solid}));
                    for dz in [-half_length, half_length] {
                        spheres.push(json!({"pose": pose_json(&at(dz)), "size": size(d, d, d), "color": solid}));
                    }
                    "capsule"
                }
                Shape::HalfSpace => {
                    let (l, th) = (HALF_SPACE_SIZE_M, HALF_SPACE_THICKNESS_M);
                    cubes.push(json!({"pose": pose_json(&at(-0.5 * th)), "size": size(l, l, th), "color": plane}));
                    "half_space"
                }
            };
            json!({"timestamp": stamp(ns), "frame_id": BASE_FRAME, "id": id,
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false,
                "metadata": [{"key": "name", "value": o.name}, {"key": "shape", "value": kind}],
                "arrows": [], "cubes": cubes, "spheres": spheres, "cylinders": cylinders,
                "lines": [], "triangles": [], "texts": [], "models": []})
        })
        .collect();
    json!({"deletions": [], "entities": entities})
}
