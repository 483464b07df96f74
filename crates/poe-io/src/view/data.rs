//! `POE_DATA`: what the viewer page draws, read from a plan file's channels.

use super::{FORMAT, MAX_FRAMES, MAX_PATH_POINTS};
use crate::mcap::{BASE_FRAME, McapError, PlanSummary, WORLD_FRAME, topic};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::path::Path;

fn not_a_plan(path: &Path, message: impl Into<String>) -> McapError {
    McapError::NotAPlan { path: path.to_path_buf(), message: message.into() }
}

/// `x` to 1e-6 (µm, µrad: far below what a page shows), so the page stays small.
fn r6(x: f64) -> f64 {
    if x.is_finite() { (x * 1e6).round() / 1e6 } else { x }
}

fn num(v: &Value, key: &str) -> Option<f64> {
    v.get(key)?.as_f64()
}

fn vec3(v: &Value) -> Option<Vector3<f64>> {
    Some(Vector3::new(num(v, "x")?, num(v, "y")?, num(v, "z")?))
}

fn quat(v: &Value) -> Option<UnitQuaternion<f64>> {
    let q = Quaternion::new(num(v, "w")?, num(v, "x")?, num(v, "y")?, num(v, "z")?);
    (q.norm() > 0.0).then(|| UnitQuaternion::from_quaternion(q))
}

fn pose_of(v: &Value) -> Option<Isometry3<f64>> {
    Some(Isometry3::from_parts(Translation3::from(vec3(v.get("position")?)?), quat(v.get("orientation")?)?))
}

/// [x, y, z, qx, qy, qz, qw].
fn pose7(p: &Isometry3<f64>) -> Value {
    let (t, q) = (p.translation.vector, p.rotation.coords);
    json!([r6(t.x), r6(t.y), r6(t.z), r6(q.x), r6(q.y), r6(q.z), r6(q.w)])
}

fn xyz3(v: &Vector3<f64>) -> Value {
    json!([r6(v.x), r6(v.y), r6(v.z)])
}

/// Evenly spread indices into `n` items, at most `cap`, the first and the last included.
fn spread(n: usize, cap: usize) -> Vec<usize> {
    if n <= cap {
        return (0..n).collect();
    }
    if cap < 2 {
        return vec![0; cap];
    }
    (0..cap).map(|k| ((k as f64) * (n - 1) as f64 / (cap - 1) as f64).round() as usize).collect()
}

/// The primitives of a `foxglove.SceneUpdate` as shape records: `frame` is the index in
/// `frames` of the entity's frame, −1 for `base`/`world` (fixed in the world).
fn shapes_of(update: &Value, frames: &[String], path: &Path, what: &str) -> Result<Vec<Value>, McapError> {
    let bad = |m: &str| not_a_plan(path, format!("{what}: {m}"));
    let mut out = Vec::new();
    for e in update.get("entities").and_then(Value::as_array).into_iter().flatten() {
        let frame_id = e.get("frame_id").and_then(Value::as_str).unwrap_or(BASE_FRAME);
        let frame = if frame_id == BASE_FRAME || frame_id == WORLD_FRAME {
            -1
        } else {
            frames.iter().position(|f| f == frame_id).ok_or_else(|| bad(&format!("unknown frame '{frame_id}'")))? as i64
        };
        let name = e.get("id").and_then(Value::as_str).unwrap_or("");
        for (list, kind) in
            [("cubes", "cube"), ("spheres", "sphere"), ("cylinders", "cylinder"), ("triangles", "triangles")]
        {
            for p in e.get(list).and_then(Value::as_array).into_iter().flatten() {
                let pose = p.get("pose").and_then(pose_of).ok_or_else(|| bad(&format!("a {kind} has no pose")))?;
                let c = p.get("color");
                let color: Vec<f64> =
                    ["r", "g", "b", "a"].iter().map(|k| c.and_then(|c| num(c, k)).unwrap_or(0.5)).collect();
                let mut rec = json!({"frame": frame, "type": kind, "pose": pose7(&pose), "color": color, "name": name});
                if kind == "triangles" {
                    let pts: Option<Vec<f64>> = p
                        .get("points")
                        .and_then(Value::as_array)
                        .map(|a| a.iter().map(vec3).collect::<Option<Vec<_>>>())
                        .unwrap_or(Some(Vec::new()))
                        .map(|v| v.iter().flat_map(|p| [r6(p.x), r6(p.y), r6(p.z)]).collect());
                    rec["points"] = json!(pts.ok_or_else(|| bad("a triangle list has a bad point"))?);
                } else {
                    let s = p.get("size").and_then(vec3).ok_or_else(|| bad(&format!("a {kind} has no size")))?;
                    rec["size"] = xyz3(&s);
                }
                out.push(rec);
            }
        }
    }
    Ok(out)
}

/// The joint limits of the `robot.urdf` attachment by joint name: (lower, upper, velocity,
/// effort), `None` where unlimited (a continuous joint, a rate written as 0, ±1e300).
fn urdf_limits(urdf: &str) -> HashMap<String, [Option<f64>; 4]> {
    let mut out = HashMap::new();
    let Ok(doc) = roxmltree::Document::parse(urdf) else { return out };
    for j in doc.descendants().filter(|n| n.has_tag_name("joint")) {
        let (Some(name), Some(kind)) = (j.attribute("name"), j.attribute("type")) else { continue };
        let Some(l) = j.children().find(|n| n.has_tag_name("limit")) else { continue };
        let get = |k: &str| l.attribute(k).and_then(|s| s.trim().parse::<f64>().ok()).filter(|x| x.abs() < 1e299);
        let rate = |k: &str| get(k).filter(|x| *x > 0.0);
        let position = kind != "continuous";
        out.insert(
            name.to_string(),
            [get("lower").filter(|_| position), get("upper").filter(|_| position), rate("velocity"), rate("effort")],
        );
    }
    out
}

/// Messages of the JSON channels, by topic, with their log times.
fn json_channels(buf: &[u8], path: &Path) -> Result<HashMap<String, Vec<(u64, Value)>>, McapError> {
    let wanted =
        [topic::TF, topic::TOOL_POSE, topic::DESIRED_PATH, topic::OBSTACLES, topic::ROBOT_GEOMETRY, topic::CLEARANCE];
    let rerr = |e: mcap::McapError| McapError::Read { path: path.to_path_buf(), message: e.to_string() };
    let mut out: HashMap<String, Vec<(u64, Value)>> = HashMap::new();
    for m in mcap::MessageStream::new(buf).map_err(rerr)? {
        let m = m.map_err(rerr)?;
        if !wanted.contains(&m.channel.topic.as_str()) {
            continue;
        }
        let v: Value = serde_json::from_slice(&m.data)
            .map_err(|e| not_a_plan(path, format!("{} message is not JSON: {e}", m.channel.topic)))?;
        out.entry(m.channel.topic.clone()).or_default().push((m.log_time, v));
    }
    Ok(out)
}

/// `POE_DATA` of the plan file held in `buf` (see the module docs for what comes from where).
///
/// # Errors
/// [`McapError::Malformed`] for a file that fails [`crate::mcap::verify_bytes`];
/// [`McapError::NotAPlan`] for a file without `/joint_states` or `/tf`, or with messages that
/// are not what poe writes (a transform without a parent, a shape without a pose).
pub fn view_data(buf: &[u8], origin: &Path) -> Result<Value, McapError> {
    let summary: PlanSummary = crate::mcap::read_summary_bytes(buf, origin)?;
    let js = crate::mcap::read_joint_states_bytes(buf, origin)?;
    let urdf = crate::mcap::read_urdf_bytes(buf, origin)?.unwrap_or_default();
    let channels = json_channels(buf, origin)?;
    let none = Vec::new();
    let topic_messages = |t: &str| channels.get(t).unwrap_or(&none);
    let samples = js.t.len();
    let dof = summary.dof.min(js.names.len());
    let frames_at = spread(samples, MAX_FRAMES);

    // Link poses: compose each /tf message into world poses.
    let tf = topic_messages(topic::TF);
    if tf.len() != samples {
        return Err(not_a_plan(origin, format!("{} has {} messages for {samples} samples", topic::TF, tf.len())));
    }
    let mut frames: Vec<String> = Vec::new();
    let mut poses = Vec::with_capacity(frames_at.len());
    for &k in &frames_at {
        let mut world: HashMap<String, Isometry3<f64>> = HashMap::new();
        world.insert(WORLD_FRAME.to_string(), Isometry3::identity());
        let transforms = tf[k].1.get("transforms").and_then(Value::as_array).cloned().unwrap_or_default();
        for t in &transforms {
            let (Some(parent), Some(child)) =
                (t.get("parent_frame_id").and_then(Value::as_str), t.get("child_frame_id").and_then(Value::as_str))
            else {
                return Err(not_a_plan(origin, format!("{} message {k}: a transform without frames", topic::TF)));
            };
            let rel = match (t.get("translation").and_then(vec3), t.get("rotation").and_then(quat)) {
                (Some(p), Some(q)) => Isometry3::from_parts(Translation3::from(p), q),
                _ => {
                    return Err(not_a_plan(origin, format!("{} message {k}: a bad transform of '{child}'", topic::TF)));
                }
            };
            let Some(up) = world.get(parent).copied() else {
                return Err(not_a_plan(
                    origin,
                    format!("{} message {k}: '{child}' before its parent '{parent}'", topic::TF),
                ));
            };
            world.insert(child.to_string(), up * rel);
            if child != BASE_FRAME && !frames.iter().any(|f| f == child) {
                frames.push(child.to_string());
            }
        }
        poses.push(frames.iter().map(|f| world.get(f).map_or(Value::Null, pose7)).collect::<Vec<_>>());
    }

    // Per-sample channels, aligned with the samples by log time.
    let index: HashMap<u64, usize> = js.log_time_ns.iter().enumerate().map(|(i, &t)| (t, i)).collect();
    let per_sample = |t: &str| -> Vec<Option<&Value>> {
        let mut v = vec![None; samples];
        for (ns, m) in topic_messages(t) {
            if let Some(&i) = index.get(ns) {
                v[i] = Some(m);
            }
        }
        v
    };
    let tool = per_sample(topic::TOOL_POSE);
    let tool_path: Vec<Value> = frames_at
        .iter()
        .map(|&k| {
            tool[k].and_then(|m| m.get("pose")).and_then(pose_of).map_or(Value::Null, |p| xyz3(&p.translation.vector))
        })
        .collect();
    let desired: Vec<Vector3<f64>> = topic_messages(topic::DESIRED_PATH)
        .first()
        .and_then(|(_, m)| m.get("poses").and_then(Value::as_array))
        .map(|a| a.iter().filter_map(|p| p.get("position").and_then(vec3)).collect())
        .unwrap_or_default();
    let desired_path: Vec<Value> = spread(desired.len(), MAX_PATH_POINTS).iter().map(|&i| xyz3(&desired[i])).collect();
    let clearance_msgs = per_sample(topic::CLEARANCE);
    let has_clearance = !topic_messages(topic::CLEARANCE).is_empty();
    let (clearance, closest) = if has_clearance {
        let d: Vec<Value> = frames_at
            .iter()
            .map(|&k| clearance_msgs[k].and_then(|m| num(m, "distance_m")).map_or(Value::Null, |x| json!(r6(x))))
            .collect();
        let pair: Vec<Value> = frames_at
            .iter()
            .map(|&k| {
                let m = clearance_msgs[k];
                match (
                    m.and_then(|m| m.get("point_on_link")).and_then(vec3),
                    m.and_then(|m| m.get("point_on_obstacle")).and_then(vec3),
                ) {
                    (Some(a), Some(b)) => json!([xyz3(&a), xyz3(&b)]),
                    _ => Value::Null,
                }
            })
            .collect();
        (json!(d), json!(pair))
    } else {
        (Value::Null, Value::Null)
    };

    let geometry = match topic_messages(topic::ROBOT_GEOMETRY).first() {
        Some((_, m)) => shapes_of(m, &frames, origin, topic::ROBOT_GEOMETRY)?,
        None => Vec::new(),
    };
    let (base_shapes, shapes): (Vec<Value>, Vec<Value>) = geometry.into_iter().partition(|s| s["frame"] == json!(-1));
    let obstacles = match topic_messages(topic::OBSTACLES).first() {
        Some((_, m)) => shapes_of(m, &frames, origin, topic::OBSTACLES)?,
        None => Vec::new(),
    };

    let limits = urdf_limits(&urdf);
    let limit = |i: usize| -> Vec<Value> {
        js.names[..dof].iter().map(|n| limits.get(n).and_then(|l| l[i]).map_or(Value::Null, |x| json!(x))).collect()
    };
    let rows = |v: &[Vec<f64>]| -> Vec<Value> {
        frames_at.iter().map(|&k| json!(v[k].iter().take(dof).map(|&x| r6(x)).collect::<Vec<_>>())).collect()
    };
    let t: Vec<f64> = frames_at.iter().map(|&k| js.t[k]).collect();
    let title = format!(
        "{}: {}, method {}, {samples} samples over {:.3} s",
        origin.file_name().map_or_else(|| "plan".into(), |n| n.to_string_lossy().into_owned()),
        summary.robot,
        summary.method,
        summary.duration_s
    );
    Ok(json!({
        "format": FORMAT,
        "title": title,
        "robot": summary.robot,
        "method": summary.method,
        "samples": samples,
        "max_frames": MAX_FRAMES,
        "joint_names": js.names[..dof].to_vec(),
        "limits": {"lower": limit(0), "upper": limit(1), "velocity": limit(2), "effort": limit(3)},
        "t": t,
        "q": rows(&js.position),
        "qd": rows(&js.velocity),
        "tau": rows(&js.effort),
        "frames": frames,
        "tool_frame": summary.tool_frame,
        "poses": poses,
        "shapes": shapes,
        "base_shapes": base_shapes,
        "obstacles": obstacles,
        "desired_path": desired_path,
        "tool_path": tool_path,
        "clearance": clearance,
        "margin_m": summary.margin_m,
        "closest": closest,
    }))
}

#[cfg(test)]
mod tests {
    use super::spread;

    #[test]
    fn spread_keeps_the_ends_and_the_cap() {
        assert_eq!(spread(5, 10), vec![0, 1, 2, 3, 4]);
        assert_eq!(spread(0, 10), Vec::<usize>::new());
        let s = spread(1001, 600);
        assert_eq!((s.len(), s[0], s[599]), (600, 0, 1000));
        assert!(s.windows(2).all(|w| w[1] > w[0]));
    }
}
