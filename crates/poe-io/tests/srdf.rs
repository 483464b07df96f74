//! The SRDF reader (crates/poe-io/src/urdf/srdf.rs) and `LoadOptions::srdf`: valid files, errors
//! with their line, pairs naming links the robot does not have (a note, not an error), hostile
//! input (size cap, nesting depth, devices), and the allowed pairs a loaded robot ends up with.

use poe_ik::collision::{AllowedSource, Scene};
use poe_io::robot::{LoadOptions, load_urdf_file_with, load_urdf_str_with};
use poe_io::urdf::UrdfError;
use poe_io::urdf::srdf::{allowed_collisions, parse_srdf, read_srdf};
use std::path::PathBuf;

/// Three links in a row with a collision box each, and a fixed tool link without geometry.
const URDF: &str = r#"<robot name="three">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.2"/><geometry><box size="0.05 0.05 0.3"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0 0 0.2"/><geometry><box size="0.05 0.05 0.3"/></geometry></collision></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.05"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="l2"/><child link="tool"/><origin xyz="0 0 0.4"/></joint>
</robot>"#;

const SRDF: &str = r#"<?xml version="1.0"?>
<robot name="three">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <disable_collisions link1="base" link2="l1" reason="Adjacent"/>
  <disable_collisions link1="l2" link2="base" reason="Never"/>
  <disable_collisions link1="l1" link2="gripper_finger" reason="Adjacent"/>
</robot>
"#;

fn tmp(name: &str, text: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("poe-srdf-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_valid_srdf_gives_its_disable_collisions_in_file_order() {
    let s = parse_srdf(SRDF).unwrap();
    assert_eq!(s.robot_name, "three");
    let got: Vec<(&str, &str, Option<&str>, usize)> =
        s.disabled.iter().map(|d| (d.link1.as_str(), d.link2.as_str(), d.reason.as_deref(), d.line)).collect();
    assert_eq!(
        got,
        vec![
            ("base", "l1", Some("Adjacent"), 4),
            ("l2", "base", Some("Never"), 5),
            ("l1", "gripper_finger", Some("Adjacent"), 6)
        ]
    );
}

#[test]
fn malformed_srdfs_are_errors_naming_the_line() {
    let e = parse_srdf("<robot>\n  <disable_collisions link1=\"a\" link2=\"b\">\n</robot>\n").unwrap_err();
    assert!(e.contains("line 3"), "{e}");
    let e = parse_srdf("<robot>\n\n  <disable_collisions link1=\"a\"/>\n</robot>").unwrap_err();
    assert!(e.contains("line 3") && e.contains("no link2 attribute"), "{e}");
    let e = parse_srdf("<robot>\n<disable_collisions link1=\" \" link2=\"b\"/></robot>").unwrap_err();
    assert!(e.contains("line 2") && e.contains("no link1 attribute"), "{e}");
    let e = parse_srdf("<?xml version=\"1.0\"?>\n<model/>").unwrap_err();
    assert!(e.contains("line 2") && e.contains("not <robot>"), "{e}");
    let e = parse_srdf("not xml").unwrap_err();
    assert!(e.contains("line 1"), "{e}");
    let e = parse_srdf("<!DOCTYPE r [<!ENTITY a \"b\">]><robot/>").unwrap_err();
    assert!(e.contains("line 1"), "{e}");
}

#[test]
fn hostile_srdfs_are_refused_without_reading_them_whole() {
    let deep = format!("<robot>{}{}</robot>", "<a>".repeat(100_000), "</a>".repeat(100_000));
    let e = parse_srdf(&deep).unwrap_err();
    assert!(e.contains("deeper") || e.contains("depth") || e.contains("nest"), "{e}");
    let e = read_srdf(std::path::Path::new("/dev/zero")).unwrap_err();
    assert!(e.starts_with("cannot read SRDF file /dev/zero"), "{e}");
    let e = read_srdf(std::path::Path::new("/no/such/file.srdf")).unwrap_err();
    assert!(e.contains("/no/such/file.srdf"), "{e}");
    // Over the size cap (raised back at once; no other test of this file reads a file).
    let big = tmp("big.srdf", format!("<robot>{}</robot>", " ".repeat(5000)).as_bytes());
    poe_io::input::set_input_cap(1000);
    let e = read_srdf(&big).unwrap_err();
    poe_io::input::set_input_cap(poe_io::input::MAX_TEXT_BYTES);
    assert!(e.contains("more than the limit of 1000 bytes"), "{e}");
    let file = tmp("three.srdf", SRDF.as_bytes());
    let urdf = tmp("three.urdf", URDF.as_bytes());
    let opts = LoadOptions { srdf: Some(file.clone()), ..LoadOptions::default() };
    let r = load_urdf_file_with(&urdf, None, Some("tool"), &opts).unwrap();
    assert_eq!(r.allowed_collisions.source, AllowedSource::Srdf { path: Some(file.display().to_string()) });
    let bad = LoadOptions { srdf: Some(PathBuf::from("/no/such/file.srdf")), ..LoadOptions::default() };
    let e = load_urdf_file_with(&urdf, None, Some("tool"), &bad).unwrap_err();
    assert!(matches!(e, UrdfError::Srdf { .. }) && e.to_string().contains("/no/such/file.srdf"), "{e}");
}

#[test]
fn unknown_links_are_a_note_and_the_known_pairs_are_exactly_the_allowed_ones() {
    let s = parse_srdf(SRDF).unwrap();
    let known: Vec<String> = ["base", "l1", "l2", "tool"].iter().map(|x| x.to_string()).collect();
    let (a, notes) = allowed_collisions(&s, &known, Some("three.srdf".into()));
    let pairs: Vec<[&str; 2]> = a.pairs.iter().map(|[x, y]| [x.as_str(), y.as_str()]).collect();
    assert_eq!(pairs, vec![["base", "l1"], ["base", "l2"]]);
    assert_eq!(notes.len(), 1);
    assert!(notes[0].contains("'gripper_finger' (line 6)"), "{}", notes[0]);
}

#[test]
fn a_loaded_robot_checks_what_its_srdf_does_not_allow() {
    // Default rule: base–l1 and l1–l2 adjacent, base–l2 checked.
    let r = load_urdf_str_with(URDF, None, Some("tool"), &LoadOptions::default()).unwrap();
    assert!(matches!(r.allowed_collisions.source, AllowedSource::Default { .. }));
    let pairs: Vec<[&str; 2]> = r.allowed_collisions.pairs.iter().map(|[x, y]| [x.as_str(), y.as_str()]).collect();
    assert_eq!(pairs, vec![["base", "l1"], ["l1", "l2"]]);
    assert!(
        r.notes.iter().any(|n| n.starts_with("self-collision: 2 pairs allowed by the default rule")),
        "{:?}",
        r.notes
    );
    let c = r.checker(&Scene::default());
    assert_eq!(c.self_pair_names(), vec![("base".to_string(), "l2".to_string())]);
    // With the SRDF: exactly its pairs, so l1–l2 (adjacent, not listed) is checked and base–l2 not.
    let file = tmp("three-b.srdf", SRDF.as_bytes());
    let opts = LoadOptions { srdf: Some(file), ..LoadOptions::default() };
    let urdf = tmp("three-b.urdf", URDF.as_bytes());
    let r = load_urdf_file_with(&urdf, None, Some("tool"), &opts).unwrap();
    let c = r.checker(&Scene::default());
    assert_eq!(c.self_pair_names(), vec![("l1".to_string(), "l2".to_string())]);
    assert!(r.notes.iter().any(|n| n.starts_with("self-collision: 2 pairs allowed from the SRDF")), "{:?}", r.notes);
    assert!(r.notes.iter().any(|n| n.contains("gripper_finger")), "{:?}", r.notes);
}
