//! The serde forms (feature `serde`): models round-trip exactly through JSON, infinite limits
//! survive, and an invalid document is an error that names the defect.
#![cfg(feature = "serde")]

use nalgebra::{Matrix3, Vector3};
use poe_core::{Data, Environment, Joint, JointLimits, Link, Model, Pose, Twist, robots};

fn roundtrip(m: &Model) -> Model {
    let json = serde_json::to_string_pretty(m).unwrap();
    serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}\n{json}"))
}

/// A deterministic pseudo-random θ in (−π, π) (a 64-bit LCG; no rand dependency).
fn random_q(n: usize, mut state: u64) -> Vec<f64> {
    (0..n)
        .map(|_| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * core::f64::consts::PI
        })
        .collect()
}

#[test]
fn sawyer_round_trips_exactly() {
    let mut m = robots::sawyer();
    m.set_tool_name("right_hand");
    let tip = Pose::from_translation(Vector3::new(0.9, 0.16, 0.32));
    m.add_frame("virtual_tip", 7, tip).unwrap();
    m.add_frame("base_marker", 0, Pose::from_translation(Vector3::new(0.0, 0.0, 0.1))).unwrap();
    let back = roundtrip(&m);
    assert_eq!(back.joints(), m.joints());
    assert_eq!(back.links(), m.links());
    assert_eq!(back.tool_home(), m.tool_home());
    assert_eq!(back.tool_name(), "right_hand");
    assert_eq!(back.frames(), m.frames());
    assert_eq!(back.frame_index("virtual_tip"), Some(7));
    for i in 0..m.dof() {
        assert_eq!(back.body_screw(i), m.body_screw(i));
    }
    let q = random_q(7, 0x5eed);
    let (mut d1, mut d2) = (Data::new(&m), Data::new(&back));
    assert_eq!(back.fk_space(&mut d2, &q).unwrap(), m.fk_space(&mut d1, &q).unwrap());
    let env = Environment::default();
    let tau = m.rnea(&mut d1, &q, &q, &q, &env).unwrap().to_vec();
    assert_eq!(back.rnea(&mut d2, &q, &q, &q, &env).unwrap(), &tau[..]);
}

#[test]
fn the_document_is_readable() {
    let v: serde_json::Value = serde_json::to_value(robots::sawyer()).unwrap();
    let j1 = &v["joints"][1];
    assert_eq!(j1["name"], "right_j1");
    assert_eq!(j1["kind"], "revolute");
    assert_eq!(j1["screw"], serde_json::json!([0.0, 1.0, 0.0, -0.317, 0.0, 0.081]));
    assert_eq!(j1["limits"]["lower"], -3.8095);
    // Rotations and inertias are written row by row.
    let l0 = &v["links"][0];
    assert_eq!(l0["inertia"][0][1], 4.71e-3);
    assert_eq!(v["tool_name"], "tool");
    assert_eq!(v["frames"], serde_json::json!([]));
    assert!(v["tool_home"]["rotation"].as_array().unwrap().len() == 3);
}

#[test]
fn infinite_limits_round_trip() {
    let json = serde_json::to_string(&JointLimits::NONE).unwrap();
    assert_eq!(json, r#"{"lower":"-inf","upper":"inf","velocity":"inf","effort":"inf"}"#);
    let back: JointLimits = serde_json::from_str(&json).unwrap();
    assert_eq!(back, JointLimits::NONE);
    // Left-out limits are none; numbers and the strings mix.
    let l: JointLimits = serde_json::from_str(r#"{"lower": -1, "upper": 1.5}"#).unwrap();
    assert_eq!(l, JointLimits { lower: -1.0, upper: 1.5, ..JointLimits::NONE });
    let nan: JointLimits = serde_json::from_str(r#"{"effort": "nan"}"#).unwrap();
    assert!(nan.effort.is_nan());
    let err = serde_json::from_str::<JointLimits>(r#"{"upper": "infinite"}"#).unwrap_err().to_string();
    assert!(err.contains("infinite") && err.contains(r#""inf""#), "{err}");
    let err = serde_json::from_str::<JointLimits>(r#"{"uper": 1}"#).unwrap_err().to_string();
    assert!(err.contains("uper"), "{err}");
}

fn one_joint_doc(screw: &str, inertia: &str) -> String {
    format!(
        r#"{{"joints": [{{"name": "j", "kind": "revolute", "screw": {screw}}}],
            "links": [{{"name": "l", "mass": 1.0, "cg_home": {{"translation": [0.1, 0, 0]}},
                        "inertia": {inertia}}}],
            "tool_home": {{"translation": [0.2, 0, 0]}}}}"#
    )
}

#[test]
fn a_minimal_document_builds_the_model() {
    let m: Model = serde_json::from_str(&one_joint_doc("[0,0,1,0,0,0]", "[[0.01,0,0],[0,0.01,0],[0,0,0.01]]")).unwrap();
    let expected = Model::new(
        &[Joint::revolute("j", Twist::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0))],
        &[Link::new("l", 1.0, Pose::from_translation(Vector3::new(0.1, 0.0, 0.0)), Matrix3::identity() * 0.01)],
        Pose::from_translation(Vector3::new(0.2, 0.0, 0.0)),
    )
    .unwrap();
    assert_eq!(m.joints(), expected.joints());
    assert_eq!(m.links(), expected.links());
    assert_eq!(m.frames(), expected.frames());
    assert_eq!(m.tool_name(), "tool");
    assert_eq!(m.joints()[0].limits, JointLimits::NONE);
}

#[test]
fn invalid_documents_are_errors_naming_the_defect() {
    let good_i = "[[0.01,0,0],[0,0.01,0],[0,0,0.01]]";
    let err = serde_json::from_str::<Model>(&one_joint_doc("[0,0,2,0,0,0]", good_i)).unwrap_err().to_string();
    assert!(err.contains("joint 0") && err.contains("not a unit axis"), "{err}");
    let bad_i = "[[0.01,0,0],[0,0.01,0],[0,0,-0.01]]";
    let err = serde_json::from_str::<Model>(&one_joint_doc("[0,0,1,0,0,0]", bad_i)).unwrap_err().to_string();
    assert!(err.contains("link 0") && err.contains("positive definite"), "{err}");
    let err = serde_json::from_str::<Model>(&one_joint_doc("[0,0,1,0,0]", good_i)).unwrap_err().to_string();
    assert!(err.contains("length 5"), "{err}");
    // A frame on a link that does not exist, and a misspelt key.
    let mut v: serde_json::Value = serde_json::from_str(&one_joint_doc("[0,0,1,0,0,0]", good_i)).unwrap();
    v["frames"] = serde_json::json!([{"name": "tip", "link": 3, "home": {}}]);
    let err = serde_json::from_value::<Model>(v.clone()).unwrap_err().to_string();
    assert!(err.contains("frame \"tip\"") && err.contains("link 3"), "{err}");
    v["frames"] = serde_json::json!([]);
    v["tool_hom"] = serde_json::json!({});
    let err = serde_json::from_value::<Model>(v).unwrap_err().to_string();
    assert!(err.contains("tool_hom"), "{err}");
    let long = "x".repeat(64);
    let err = serde_json::from_str::<poe_core::Name>(&format!("\"{long}\"")).unwrap_err().to_string();
    assert!(err.contains("63 bytes"), "{err}");
}

#[test]
fn environment_fills_in_defaults() {
    let e: Environment = serde_json::from_str(r#"{"friction": 0.5}"#).unwrap();
    assert_eq!(e, Environment { friction: 0.5, ..Environment::default() });
    let back: Environment = serde_json::from_str(&serde_json::to_string(&e).unwrap()).unwrap();
    assert_eq!(back, e);
}

#[test]
fn a_model_with_tilted_axes_round_trips() {
    // Axes that are not along {s}'s axes: Model::new re-normalises them, and reading the written
    // (already normalised) axes must give the same model again.
    let w = Vector3::new(1.0, 2.0, 3.0).normalize();
    let q = Vector3::new(0.1, -0.2, 0.3);
    let v = -w.cross(&q);
    let s1 = Twist::new(w.x, w.y, w.z, v.x, v.y, v.z);
    let u = Vector3::new(-0.3, 0.7, 0.2).normalize();
    let s2 = Twist::new(0.0, 0.0, 0.0, u.x, u.y, u.z);
    let link =
        |x: f64| Link::new("l", 1.0, Pose::from_translation(Vector3::new(x, 0.0, 0.0)), Matrix3::identity() * 0.01);
    let m = Model::new(
        &[Joint::revolute("a", s1), Joint::prismatic("b", s2)],
        &[link(0.1), link(0.2)],
        Pose::from_translation(Vector3::new(0.3, 0.0, 0.0)),
    )
    .unwrap();
    let back = roundtrip(&m);
    let q = random_q(2, 7);
    let (mut d1, mut d2) = (Data::new(&m), Data::new(&back));
    let (t1, t2) = (m.fk_space(&mut d1, &q).unwrap(), back.fk_space(&mut d2, &q).unwrap());
    assert_eq!(back.joints(), m.joints());
    assert_eq!(t2, t1);
}
