//! poe_io::robot: URDF robots with their <collision> elements as geometry, the capsule fallback,
//! the geometry surviving a write/read round trip, and a parser panic turned into an error.

use poe_ik::Robot;
use poe_ik::robot::{GeometrySource, RobotSource};
use poe_io::robot::{load_urdf_file, load_urdf_str};
use poe_io::urdf::{UrdfError, to_urdf, to_urdf_with_geometry};

#[test]
fn the_sawyer_geometry_survives_a_urdf_round_trip() {
    let sawyer = Robot::sawyer();
    let text = to_urdf_with_geometry(&sawyer.model, "sawyer", &sawyer.geometry);
    assert_eq!(text.matches("<collision").count(), sawyer.geometry.parts.len());
    let r = load_urdf_str(&text, None, None).unwrap();
    assert_eq!(r.geometry_source, GeometrySource::UrdfCollision);
    assert!(!r.notes.iter().any(|n| n.contains("capsule")), "{:?}", r.notes);
    assert_eq!(r.geometry.parts.len(), sawyer.geometry.parts.len());
    for want in &sawyer.geometry.parts {
        let got = r
            .geometry
            .parts
            .iter()
            .find(|p| {
                p.link == want.link
                    && p.shape == want.shape
                    && (p.home.translation - want.home.translation).norm() < 1e-12
            })
            .unwrap_or_else(|| panic!("part {} on link {} not found after the round trip", want.name, want.link));
        assert!((got.home.rotation - want.home.rotation).abs().max() < 1e-12, "{}", want.name);
    }
}

#[test]
fn a_urdf_without_collisions_gets_noted_capsules() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/sawyer.urdf");
    let r = load_urdf_file(path, None, None).unwrap();
    assert_eq!(r.source, RobotSource::Urdf { path: Some(path.to_string()) });
    assert!(matches!(r.geometry_source, GeometrySource::Capsules { .. }));
    assert!(r.notes.iter().any(|n| n.contains("capsule")), "{:?}", r.notes);
    assert_eq!((r.base.as_deref(), r.dof()), (Some("base"), 7));
    // The same file written without geometry is what to_urdf writes.
    assert_eq!(to_urdf(&r.model, "x").matches("<collision").count(), 0);
}

#[test]
fn a_parser_panic_is_an_invalid_file() {
    // urdf-rs 0.10's parser (RustyXML) panicked on this (found by fuzzing); it no longer runs, and
    // the reader says where the XML is malformed.
    match load_urdf_str(r#"<i xmlns=" ":=""/>"#, None, None) {
        Err(UrdfError::Parse { message }) => {
            assert!(message.contains("is not well-formed XML") && message.contains("line 1, column 13"), "{message}")
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}
