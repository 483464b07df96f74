//! URDF `<mimic>` joints (#15 item 2): a mimic joint on the chain and an off-chain mimic of a
//! chain joint (a moving branch) load as poe_core mimic joints, and the loaded model of
//! poe-core's tests/golden/mimic_arm.urdf agrees with Pinocchio 4's own mimic model
//! (`buildModelFromUrdf(path, mimic=True)`, numbers in mimic_arm.json written by
//! gen_mimic_golden.py); mimics of mimics resolve, mimics of locked joints are locked, export
//! writes `<mimic>` back, and bad mimics are errors naming the joint and line.

use nalgebra::{DMatrix, Matrix4};
use poe_core::{Data, Environment, Model};
use poe_io::urdf::{load_str, load_str_with, to_urdf};

const ARM: &str = include_str!("../../poe-core/tests/golden/mimic_arm.urdf");
const GOLDEN: &str = include_str!("../../poe-core/tests/golden/mimic_arm.json");

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    (a - b).abs().max() / (1.0 + b.abs().max())
}

fn mat(v: &serde_json::Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect())
        .collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |r, c| rows[r][c])
}

fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn col(x: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(x.len(), 1, x)
}

fn h(m: &Matrix4<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(4, 4, |r, c| m[(r, c)])
}

/// Worst relative disagreement with Pinocchio's cases: FK, J_s, J_b, RNEA, CRBA, FD, θ_full.
fn against_pinocchio(model: &Model, cases: &serde_json::Value) -> [f64; 7] {
    let mut data = Data::new(model);
    let env = Environment::default();
    let mut worst = [0.0f64; 7];
    let n = model.dof();
    for c in cases.as_array().unwrap() {
        let (q, v, a, tau) = (vec_of(&c["q"]), vec_of(&c["v"]), vec_of(&c["a"]), vec_of(&c["tau"]));
        let t = model.fk_space(&mut data, &q).unwrap();
        worst[0] = worst[0].max(rel(&h(&t.to_homogeneous()), &mat(&c["T"])));
        let js = model.jacobian_space(&mut data, &q).unwrap();
        worst[1] = worst[1].max(rel(&DMatrix::from_fn(6, n, |r, k| js[(r, k)]), &mat(&c["Js"])));
        let jb = model.jacobian_body(&mut data, &q).unwrap();
        worst[2] = worst[2].max(rel(&DMatrix::from_fn(6, n, |r, k| jb[(r, k)]), &mat(&c["Jb"])));
        worst[3] = worst[3].max(rel(&col(model.rnea(&mut data, &q, &v, &a, &env).unwrap()), &col(&vec_of(&c["rnea"]))));
        let m = model.mass_matrix(&mut data, &q).unwrap();
        worst[4] = worst[4].max(rel(&DMatrix::from_fn(n, n, |r, k| m[(r, k)]), &mat(&c["M"])));
        let fd = model.forward_dynamics(&mut data, &q, &v, &tau, &env).unwrap();
        worst[5] = worst[5].max(rel(&col(fd), &col(&vec_of(&c["aba"]))));
        if let Some(full) = c.get("q_full") {
            let mut all = vec![0.0; model.joint_count()];
            model.expand_positions(&q, &mut all).unwrap();
            worst[6] = worst[6].max(rel(&col(&all), &col(&vec_of(full))));
        }
    }
    worst
}

#[test]
fn the_mimic_arm_loads_as_pinocchios_mimic_model() {
    let loaded = load_str(ARM, None, None).unwrap();
    let m = &loaded.model;
    assert_eq!((loaded.base.as_str(), loaded.tip.as_str()), ("base_link", "tool"));
    assert_eq!((m.dof(), m.joint_count()), (4, 6));
    assert_eq!(loaded.joint_names, ["j1", "j2", "j4", "finger1_joint"]);
    let all: Vec<&str> = m.all_joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(all, ["j1", "j2", "j3", "j4", "finger1_joint", "finger2_joint"]);
    let mimic = |i: usize| m.all_joints()[i].mimic.map(|x| (x.master, x.multiplier, x.offset));
    assert_eq!((mimic(2), mimic(5)), (Some((1, 0.5, 0.1)), Some((4, -1.5, 0.01))));
    // finger2 hangs from the hand (merged into link4), the tool from finger1.
    assert_eq!((m.parent(5), m.parent(4), m.tool_link()), (4, 4, 5));
    for (joint, words) in [("j3", "mimics 'j2'"), ("finger2_joint", "mimics 'finger1_joint'")] {
        assert!(loaded.notes.iter().any(|n| n.contains(joint) && n.contains(words)), "{joint}: {:?}", loaded.notes);
    }
    let golden: serde_json::Value = serde_json::from_str(GOLDEN).unwrap();
    let worst = against_pinocchio(m, &golden["cases"]);
    println!("mimic_arm.urdf loaded vs Pinocchio (T, Js, Jb, rnea, M, fd, q_full): {worst:?}");
    assert!(worst.iter().all(|&e| e < 1e-12), "{worst:?}");
}

#[test]
fn a_written_mimic_model_loads_back_the_same() {
    let a = load_str(ARM, None, None).unwrap().model;
    let text = to_urdf(&a, "mimic_arm");
    assert_eq!(text.matches("<mimic ").count(), 2, "{text}");
    let b = load_str(&text, None, Some("tool")).unwrap().model;
    assert_eq!((b.dof(), b.joint_count()), (4, 6));
    let golden: serde_json::Value = serde_json::from_str(GOLDEN).unwrap();
    let worst = against_pinocchio(&b, &golden["cases"]);
    assert!(worst.iter().all(|&e| e < 1e-12), "{worst:?}");
}

const CHAIN3: &str = r#"<robot name="m">
  <link name="b"/><link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="side"><inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="a" type="revolute"><parent link="b"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2"/></joint>
  <joint name="b2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/>
    <mimic joint="a" multiplier="2" offset="0.1"/></joint>
  <joint name="c" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/>
    <mimic joint="b2" multiplier="-0.5" offset="0.2"/></joint>
  <joint name="s" type="revolute"><parent link="b"/><child link="side"/><origin xyz="0 0.2 0"/><axis xyz="1 0 0"/><limit lower="-2" upper="2"/></joint>
  <joint name="t" type="revolute"><parent link="l1"/><child link="extra"/><origin xyz="0 0 0.2"/><axis xyz="1 0 0"/><limit lower="-2" upper="2"/>
    <mimic joint="s" multiplier="3"/></joint>
  <link name="extra"/>
</robot>"#;

#[test]
fn a_mimic_of_a_mimic_follows_the_first_master() {
    // c mimics b2, which mimics a: c = −0.5·(2a + 0.1) + 0.2 = −a + 0.15.
    let loaded = load_str(CHAIN3, None, Some("l3")).unwrap();
    let m = &loaded.model;
    assert_eq!((m.dof(), m.joint_count()), (1, 3));
    let c = m.all_joints()[2].mimic.unwrap();
    assert_eq!((c.master, c.multiplier), (0, -1.0));
    assert!((c.offset - 0.15).abs() < 1e-15);
    let mut all = [0.0; 3];
    m.expand_positions(&[0.4], &mut all).unwrap();
    assert!((all[1] - 0.9).abs() < 1e-15 && (all[2] + 0.25).abs() < 1e-15, "{all:?}");
    // 't' mimics the locked 's' (off the chain, at 0.3): locked at 3 × 0.3 = 0.9 rad.
    let locked = load_str_with(CHAIN3, None, Some("l3"), &[("s".to_string(), 0.3)]).unwrap();
    let t = locked.locked.iter().find(|l| l.name == "t").unwrap();
    assert!((t.value - 0.9).abs() < 1e-15, "{:?}", locked.locked);
}

#[test]
fn a_mimic_on_the_chain_of_a_locked_master_is_locked() {
    // The chain b → l1 → extra runs through 't', which mimics the locked 's': t is fixed at
    // 3 × s, and the chain has one DoF ('a'); b2 and c (mimics of 'a') ride on as a branch.
    let loaded = load_str_with(CHAIN3, None, Some("extra"), &[("s".to_string(), 0.2)]).unwrap();
    assert_eq!((loaded.model.dof(), loaded.model.joint_count()), (1, 3));
    assert!(loaded.notes.iter().any(|n| n.contains("'t'") && n.contains("locked")), "{:?}", loaded.notes);
    let t = loaded.locked.iter().find(|l| l.name == "t").unwrap();
    assert!((t.value - 0.6).abs() < 1e-15);
    // FK of the tip: 'extra' sits 0.2 above l1, turned by 0.6 rad about x (no effect on the
    // origin), so the tip is at (0, 0, 0.2) for any 'a'.
    let mut d = Data::new(&loaded.model);
    let p = loaded.model.fk_space(&mut d, &[0.7]).unwrap().translation;
    assert!((p - nalgebra::Vector3::new(0.0, 0.0, 0.2)).norm() < 1e-15, "{p}");
    let r = loaded.model.fk_space(&mut d, &[0.0]).unwrap().rotation;
    assert!((r[(2, 1)] - 0.6f64.sin()).abs() < 1e-15);
}

/// A `<mimic>` naming no joint of the file is ignored with a note, as Pinocchio and urdfdom read
/// it (example-robot-data's alex_psyonic_hands): the joint moves on its own.
#[test]
fn a_mimic_of_no_joint_is_ignored_with_a_note() {
    let unknown = CHAIN3.replace(r#"<mimic joint="a""#, r#"<mimic joint="nope""#);
    let coupled = load_str(CHAIN3, None, Some("l3")).unwrap();
    let loaded = load_str(&unknown, None, Some("l3")).unwrap();
    assert_eq!(loaded.model.dof(), coupled.model.dof() + 1, "{:?}", loaded.joint_names);
    assert!(loaded.joint_names.iter().any(|n| n == "b2"), "{:?}", loaded.joint_names);
    let note = loaded.notes.iter().find(|n| n.contains("'nope'")).expect("a note on the unknown master");
    assert!(note.contains("joint 'b2'") && note.contains("line") && note.contains("moves on its own"), "{note}");
}

#[test]
fn bad_mimics_are_errors_naming_the_joint() {
    let cycle = CHAIN3.replace(r#"<mimic joint="a""#, r#"<mimic joint="c""#);
    let e = load_str(&cycle, None, Some("l3")).unwrap_err().to_string();
    assert!(e.contains("cycle") && e.contains("line"), "{e}");
}
