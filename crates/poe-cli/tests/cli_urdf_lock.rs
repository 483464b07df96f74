//! The real binary on URDF chains with branches (#15): `--lock` changes the gravity torques as
//! Pinocchio's reduced model does, the notes reach `--json`, `--urdf -` reads stdin, and a model
//! with an unusable inertia runs `fk` but `dynamics` refuses it naming the link.

mod common;
use common::poe_in;
use serde_json::Value;
use std::path::Path;

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../poe-io/tests/data/lock_branches.urdf");

fn run(args: &[&str], stdin: Option<&str>) -> (i32, String, String) {
    let out = poe_in(Path::new(env!("CARGO_MANIFEST_DIR")), args, stdin);
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str], stdin: Option<&str>) -> Value {
    let (code, out, err) = run(args, stdin);
    assert_eq!(code, 0, "poe {args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("poe {args:?}: {e}: {out}"))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn lock_changes_gravity_like_pinocchios_reduced_model_and_notes_are_in_json() {
    let base = ["dynamics", "--urdf", URDF, "--tip", "tool", "--joints", "0.1,0.4,-0.7", "--json"];
    let default = json(&base, None);
    let mut locked_args = base.to_vec();
    locked_args.extend(["--lock", "head_1_joint=0.5,head_2_joint=-0.4", "--lock", "finger_joint=0.7"]);
    let locked = json(&locked_args, None);
    // Pinocchio 4.1.0 buildReducedModel (poe-io/tests/data/lock_branches_pinocchio.txt).
    for (v, want) in [
        (&default, [128.51100000000002, -9.088361874074575, -1.6062789722718593]),
        (&locked, [128.51100000000002, -9.105198090447235, -1.5954207026851028]),
    ] {
        let g = floats(&v["gravity"]);
        for i in 0..3 {
            assert!((g[i] - want[i]).abs() < 1e-12 * 128.6, "gravity[{i}] {} vs {}", g[i], want[i]);
        }
    }
    let notes: Vec<&str> = locked["notes"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    assert!(
        notes
            .iter()
            .any(|n| n.contains("'finger_joint' (revolute) locked at 0.7 rad (given)") && n.contains("0.4000 kg")),
        "{notes:?}"
    );
    assert!(notes.iter().any(|n| n.starts_with("off the fixed base")), "{notes:?}");
    // Every command taking --urdf prints its notes in JSON.
    for cmd in [
        vec!["fk", "--urdf", URDF, "--tip", "tool", "--joints", "0,0,0", "--json"],
        vec!["jacobian", "--urdf", URDF, "--tip", "tool", "--joints", "0,0,0", "--json"],
        vec!["model", "--urdf", URDF, "--tip", "tool", "--json"],
    ] {
        let v = json(&cmd, None);
        let notes = v["notes"].as_array().unwrap_or_else(|| panic!("{cmd:?}: no notes"));
        assert!(notes.iter().any(|n| n.as_str().unwrap().contains("head_1_joint")), "{cmd:?}");
    }
}

#[test]
fn a_bad_lock_exits_2_naming_the_joint() {
    for (lock, want) in [
        ("head_1_joit=0.1", "--lock: no joint named 'head_1_joit' in the URDF (did you mean 'head_1_joint'?)"),
        ("arm_2_joint=0.1", "joint 'arm_2_joint' (line 63) is on the chain"),
        ("head_2_joint=3", "value 3 rad is outside its limits [-1, 0.8] rad"),
        ("head_2_joint", "'head_2_joint' is not JOINT=VALUE"),
    ] {
        let (code, _, err) = run(&["fk", "--urdf", URDF, "--tip", "tool", "--joints", "0,0,0", "--lock", lock], None);
        assert_eq!(code, 2, "{lock}: {err}");
        assert!(err.contains(want), "{lock}: {err}");
    }
}

#[test]
fn urdf_from_stdin_works_like_the_file() {
    let text = std::fs::read_to_string(URDF).unwrap();
    let from_file = json(&["fk", "--urdf", URDF, "--tip", "tool", "--joints", "0.1,0.2,0.3", "--json"], None);
    let from_stdin = json(&["fk", "--urdf", "-", "--tip", "tool", "--joints", "0.1,0.2,0.3", "--json"], Some(&text));
    assert_eq!(from_file, from_stdin);
    let model = json(&["model", "--urdf", "-", "--tip", "tool", "--json"], Some(&text));
    assert_eq!(model["source"], "urdf:-");
}

#[test]
fn fk_loads_an_unusable_inertia_and_dynamics_refuse_it_naming_the_link() {
    let urdf = r#"<robot name="k">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="-1e-3"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/></joint>
</robot>"#;
    let v = json(&["fk", "--urdf", "-", "--joints", "0.2", "--json"], Some(urdf));
    let notes = v["notes"].as_array().unwrap();
    assert!(notes.iter().any(|n| n.as_str().unwrap().contains("link 'l1' is loaded for kinematics only")), "{notes:?}");
    let (code, _, err) = run(&["dynamics", "--urdf", "-", "--joints", "0.2"], Some(urdf));
    assert_ne!(code, 0);
    assert!(err.contains("link 'l1'") && err.contains("kinematics only"), "{err}");
}
