//! Foxglove JSON schemas (the subset of the published schemas that these messages use) and the
//! JSON of transforms, poses and obstacle scenes.

use super::*;
use super::{HALF_SPACE_SIZE_M, HALF_SPACE_THICKNESS_M};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use poe_core::Pose;
use poe_ik::collision::{Scene, Shape};
use serde_json::{Value, json};

pub(super) fn time_schema() -> Value {
    json!({"type": "object", "title": "time", "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}

pub(super) fn vector3_schema() -> Value {
    json!({"title": "foxglove.Vector3", "type": "object", "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}},
        "required": ["x", "y", "z"]})
}

pub(super) fn pose_schema() -> Value {
    json!({"title": "foxglove.Pose", "type": "object", "properties": {
        "position": vector3_schema(),
        "orientation": {"title": "foxglove.Quaternion", "type": "object", "properties": {
            "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}},
            "required": ["x", "y", "z", "w"]}},
        "required": ["position", "orientation"]})
}

pub(super) fn color_schema() -> Value {
    json!({"title": "foxglove.Color", "type": "object", "properties": {
        "r": {"type": "number"}, "g": {"type": "number"}, "b": {"type": "number"}, "a": {"type": "number"}},
        "required": ["r", "g", "b", "a"]})
}

pub(super) fn frame_transforms_schema() -> Value {
    json!({"title": "foxglove.FrameTransforms", "type": "object", "properties": {
        "transforms": {"type": "array", "items": {"title": "foxglove.FrameTransform", "type": "object", "properties": {
            "timestamp": time_schema(),
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": vector3_schema(),
            "rotation": pose_schema()["properties"]["orientation"].clone()},
            "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]}}},
        "required": ["transforms"]})
}

pub(super) fn pose_in_frame_schema() -> Value {
    json!({"title": "foxglove.PoseInFrame", "type": "object", "properties": {
        "timestamp": time_schema(), "frame_id": {"type": "string"}, "pose": pose_schema()},
        "required": ["timestamp", "frame_id", "pose"]})
}

pub(super) fn poses_in_frame_schema() -> Value {
    json!({"title": "foxglove.PosesInFrame", "type": "object", "properties": {
        "timestamp": time_schema(), "frame_id": {"type": "string"},
        "poses": {"type": "array", "items": pose_schema()}},
        "required": ["timestamp", "frame_id", "poses"]})
}

pub(super) fn scene_update_schema() -> Value {
    let primitive = |title: &str, extra: Value| {
        let mut props = json!({"pose": pose_schema(), "size": vector3_schema(), "color": color_schema()});
        if let (Some(p), Value::Object(e)) = (props.as_object_mut(), extra) {
            p.extend(e);
        }
        json!({"type": "array", "items": {"title": title, "type": "object", "properties": props}})
    };
    let duration = json!({"type": "object", "title": "duration", "properties": {
        "sec": {"type": "integer"}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}});
    let entity = json!({"title": "foxglove.SceneEntity", "type": "object", "properties": {
        "timestamp": time_schema(),
        "frame_id": {"type": "string"},
        "id": {"type": "string"},
        "lifetime": duration,
        "frame_locked": {"type": "boolean"},
        "metadata": {"type": "array", "items": {"title": "foxglove.KeyValuePair", "type": "object", "properties": {
            "key": {"type": "string"}, "value": {"type": "string"}}, "required": ["key", "value"]}},
        "arrows": {"type": "array"},
        "cubes": primitive("foxglove.CubePrimitive", json!({})),
        "spheres": primitive("foxglove.SpherePrimitive", json!({})),
        "cylinders": primitive("foxglove.CylinderPrimitive",
            json!({"bottom_scale": {"type": "number"}, "top_scale": {"type": "number"}})),
        "lines": {"type": "array"},
        "triangles": {"type": "array"},
        "texts": {"type": "array"},
        "models": {"type": "array"}}});
    json!({"title": "foxglove.SceneUpdate", "type": "object", "properties": {
        "deletions": {"type": "array"},
        "entities": {"type": "array", "items": entity}},
        "required": ["deletions", "entities"]})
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
    let mut used = HashSet::new();
    let entities: Vec<Value> = scene
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let mut id = o.name.clone();
            if id.is_empty() || !used.insert(id.clone()) {
                id = format!("{} #{}", o.name, i + 1);
                used.insert(id.clone());
            }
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
