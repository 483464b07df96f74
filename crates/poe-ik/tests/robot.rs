//! poe_ik::Robot: the built-in Sawyer with its geometry, a robot from a model with the noted
//! capsule fallback, and the serialized robot (schema_version, checked on reading).

use poe_core::{Data, robots};
use poe_ik::Robot;
use poe_ik::collision::{MESH_CAPSULE_RADIUS, RobotGeometry};
use poe_ik::robot::{BuiltIn, GeometrySource, RobotSource};
use serde_json::Value;

#[test]
fn the_built_in_sawyer_has_its_urdf_primitives() {
    let r = Robot::sawyer();
    assert_eq!(r.built_in_kind(), Some(BuiltIn::Sawyer));
    assert_eq!(r.geometry, RobotGeometry::sawyer());
    assert_eq!(r.geometry_source, GeometrySource::BuiltIn);
    assert_eq!(r.joint_names.len(), 7);
    assert_eq!(r.describe(), "sawyer (built-in, 7 joints)");
    assert!(r.notes.is_empty());
}

#[test]
fn a_model_without_geometry_gets_capsules_and_says_so() {
    let r = Robot::from_model(robots::sawyer(), "arm");
    assert_eq!(r.source, RobotSource::Model);
    assert_eq!(r.geometry_source, GeometrySource::Capsules { radius_m: MESH_CAPSULE_RADIUS });
    assert_eq!(r.geometry, RobotGeometry::capsules_along_chain(&r.model, MESH_CAPSULE_RADIUS));
    assert!(r.notes.iter().any(|n| n.contains("capsule")), "{:?}", r.notes);
    assert_eq!(r.built_in_kind(), None);
}

#[test]
fn a_robot_round_trips_through_json_with_its_geometry() {
    let r = Robot::sawyer();
    let text = serde_json::to_string(&r).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["schema_version"], 1);
    assert_eq!(v["source"]["kind"], "built-in");
    let back: Robot = serde_json::from_str(&text).unwrap();
    assert_eq!((&back.name, &back.joint_names, &back.source), (&r.name, &r.joint_names, &r.source));
    assert_eq!(back.geometry, r.geometry);
    let q = [0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5];
    let (mut a, mut b) = (Data::new(&r.model), Data::new(&back.model));
    assert_eq!(r.model.fk_space(&mut a, &q).unwrap(), back.model.fk_space(&mut b, &q).unwrap());
}

#[test]
fn a_bad_robot_document_is_refused_naming_the_problem() {
    let mut v = serde_json::to_value(Robot::sawyer()).unwrap();
    v["schema_version"] = Value::from(9);
    let e = serde_json::from_value::<Robot>(v.clone()).unwrap_err().to_string();
    assert!(e.contains("schema_version 9"), "{e}");
    v["schema_version"] = Value::from(1);
    v["joint_names"].as_array_mut().unwrap().pop();
    let e = serde_json::from_value::<Robot>(v).unwrap_err().to_string();
    assert!(e.contains("6 joint names for 7 joints"), "{e}");
}
