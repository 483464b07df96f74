//! Locking the movable joints off the chain (`urdf/lock.rs`): the merged model agrees with
//! Pinocchio's `buildReducedModel` (golden numbers from `data/lock_branches_pinocchio.py`, the
//! test needs no Pinocchio), a locked branch is merged by the parallel-axis theorem at its lock
//! value, branches off the fixed base change nothing, bad locks are errors naming the joint,
//! and mimic joints off the chain follow their master.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use poe_core::{Data, Pose};
use poe_io::urdf::{LoadedUrdf, UrdfError, load_str, load_str_with};

const URDF: &str = include_str!("data/lock_branches.urdf");
/// The chain configuration of the golden numbers (lift, arm_1, arm_2).
const Q: [f64; 3] = [0.1, 0.4, -0.7];
const G: [f64; 3] = [0.0, 0.0, -9.81];

fn load(lock: &[(&str, f64)]) -> LoadedUrdf {
    let lock: Vec<(String, f64)> = lock.iter().map(|(j, v)| (j.to_string(), *v)).collect();
    load_str_with(URDF, None, Some("tool"), &lock).unwrap()
}

fn gravity_and_mass(l: &LoadedUrdf, q: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut d = Data::new(&l.model);
    let g = l.model.gravity_torques(&mut d, q, &Vector3::from(G)).unwrap().to_vec();
    let m = l.model.mass_matrix(&mut d, q).unwrap();
    let n = l.model.dof();
    (g, (0..n).map(|i| (0..n).map(|j| m[(i, j)]).collect()).collect())
}

fn assert_close(what: &str, got: &[f64], want: &[f64], rel: f64) {
    let scale = want.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= rel * scale, "{what}[{i}]: poe {g}, Pinocchio {w}");
    }
}

/// Pinocchio 4.1.0, `buildReducedModel` of lock_branches.urdf (lock_branches_pinocchio.txt).
const PIN_DEFAULT_G: [f64; 3] = [128.51100000000002, -9.088361874074575, -1.6062789722718593];
const PIN_DEFAULT_M: [[f64; 3]; 3] = [
    [13.1, -0.926438519273657, -0.16373893703077058],
    [-0.926438519273657, 0.3561104196429885, 0.0649329419822274],
    [-0.16373893703077058, 0.0649329419822274, 0.05274941925604569],
];
const PIN_LOCKED_G: [f64; 3] = [128.51100000000002, -9.105198090447235, -1.5954207026851028];
const PIN_LOCKED_M: [[f64; 3]; 3] = [
    [13.1, -0.9281547492810637, -0.16263207978441413],
    [-0.9281547492810637, 0.3572804205669958, 0.06530172893416933],
    [-0.16263207978441413, 0.06530172893416933, 0.051753663951247794],
];

#[test]
fn locked_branches_agree_with_pinocchios_reduced_model() {
    for (lock, g, m) in [
        (vec![], PIN_DEFAULT_G, PIN_DEFAULT_M),
        (vec![("head_1_joint", 0.5), ("head_2_joint", -0.4), ("finger_joint", 0.7)], PIN_LOCKED_G, PIN_LOCKED_M),
    ] {
        let l = load(&lock);
        assert_eq!(l.joint_names, ["lift", "arm_1_joint", "arm_2_joint"]);
        let (pg, pm) = gravity_and_mass(&l, &Q);
        assert_close("gravity", &pg, &g, 1e-12);
        for i in 0..3 {
            assert_close(&format!("M row {i}"), &pm[i], &m[i], 1e-12);
        }
    }
}

#[test]
fn the_lift_carries_every_kilogram_on_the_chain() {
    // Tiago's repro: the lift's gravity torque is (chain mass) × 9.81 N, head branch included
    // (8 + 1.5 head + 2 + 1.2 + 0.4 finger = 13.1 kg); dropping the branches gave 11.2 kg.
    let l = load(&[]);
    let (g, _) = gravity_and_mass(&l, &Q);
    assert!((g[0] - 13.1 * 9.81).abs() < 1e-11, "{}", g[0]);
    assert!((l.model.total_mass() - 13.1).abs() < 1e-12);
}

#[test]
fn a_locked_branch_is_merged_by_the_parallel_axis_theorem_at_its_lock_value() {
    let theta = 0.7;
    let l = load(&[("finger_joint", theta)]);
    // By hand, in {s} at θ = 0: arm_2_link's frame from the model's named frame, the finger
    // link's frame = arm_2 · origin(0.2, 0, 0; rpy 0.3, 0, 0) · Rot(axis (1, 0, 1)/√2, θ).
    let frame = |name: &str| l.model.frames()[l.model.frame_index(name).unwrap()].home;
    let arm2 = frame("arm_2_link");
    let origin = Pose::new(*Rotation3::from_euler_angles(0.3, 0.0, 0.0).matrix(), Vector3::new(0.2, 0.0, 0.0));
    let axis = Unit::new_normalize(Vector3::new(1.0, 0.0, 1.0));
    let turn = Pose::new(*Rotation3::from_axis_angle(&axis, theta).matrix(), Vector3::zeros());
    let finger = arm2.mul(&origin).mul(&turn);
    let f = frame("finger_link");
    assert!((f.translation - finger.translation).norm() < 1e-12);
    assert!((f.rotation - finger.rotation).abs().max() < 1e-12);
    // Combined mass, CG and inertia about the CG (Steiner), against the model's link 3.
    let (m2, c2, i2) = (1.2, arm2.transform_point(&Vector3::new(0.12, 0.0, 0.01)), arm2.rotation);
    let i2 = i2 * Matrix3::new(0.001, 0.0, 0.0001, 0.0, 0.01, 0.0, 0.0001, 0.0, 0.01) * i2.transpose();
    let (mf, cf) = (0.4, finger.transform_point(&Vector3::new(0.05, 0.0, 0.01)));
    let i_f =
        finger.rotation * Matrix3::from_diagonal(&Vector3::new(0.0002, 0.0004, 0.0004)) * finger.rotation.transpose();
    let m = m2 + mf;
    let c = (c2 * m2 + cf * mf) / m;
    let steiner = |mass: f64, d: Vector3<f64>| (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass;
    let i_c = i2 + steiner(m2, c2 - c) + i_f + steiner(mf, cf - c);
    let link = &l.model.links()[2];
    assert!((link.mass - m).abs() < 1e-14);
    assert!((link.cg_home.translation - c).norm() < 1e-14);
    let i_model = link.cg_home.rotation * link.inertia * link.cg_home.rotation.transpose();
    assert!((i_model - i_c).abs().max() < 1e-14, "{i_model} vs {i_c}");
}

#[test]
fn branches_off_the_fixed_base_change_nothing_and_are_listed_apart() {
    let a = load(&[]);
    let b = load(&[("wheel_left_joint", 1.0), ("wheel_right_joint", -2.0)]);
    assert_eq!(gravity_and_mass(&a, &Q), gravity_and_mass(&b, &Q));
    let base = a.notes.iter().find(|n| n.starts_with("off the fixed base")).expect("base branches note");
    assert!(
        base.contains("wheel_left_joint") && base.contains("wheel_right_joint") && base.contains("1.5000 kg"),
        "{base}"
    );
    assert!(
        a.notes
            .iter()
            .any(|n| n.contains("'head_1_joint'") && n.contains("1.5000 kg") && n.contains("onto link 'torso'"))
    );
    assert!(
        a.notes
            .iter()
            .any(|n| n.contains("'finger_joint'") && n.contains("0.4000 kg") && n.contains("onto link 'arm_2_link'"))
    );
    assert!(b.notes.iter().any(|n| n.contains("'wheel_right_joint' (continuous) locked at -2 rad (given)")));
}

#[test]
fn every_joint_off_the_chain_is_listed_with_its_value() {
    let l = load(&[("head_2_joint", -0.4)]);
    let locked: Vec<(&str, f64)> = l.locked.iter().map(|j| (j.name.as_str(), j.value)).collect();
    assert_eq!(
        locked,
        [
            ("wheel_left_joint", 0.0),
            ("wheel_right_joint", 0.0),
            ("head_1_joint", 0.0),
            ("head_2_joint", -0.4),
            ("finger_joint", 0.0)
        ]
    );
}

#[test]
fn a_bad_lock_is_an_error_naming_the_joint() {
    let err = |lock: &[(&str, f64)]| {
        let lock: Vec<(String, f64)> = lock.iter().map(|(j, v)| (j.to_string(), *v)).collect();
        load_str_with(URDF, None, Some("tool"), &lock).unwrap_err()
    };
    let e = err(&[("head_1_joit", 0.1)]);
    assert!(matches!(e, UrdfError::UnknownJoint { .. }));
    assert!(
        e.to_string().contains("no joint named 'head_1_joit'") && e.to_string().contains("did you mean 'head_1_joint'"),
        "{e}"
    );
    let e = err(&[("arm_1_joint", 0.1)]).to_string();
    assert!(e.contains("'arm_1_joint' (line 58) is on the chain"), "{e}");
    let e = err(&[("head_2_joint", 0.9)]).to_string();
    assert!(e.contains("'head_2_joint' (line 53) value 0.9 rad is outside its limits [-1, 0.8] rad"), "{e}");
    let e = err(&[("tool_joint", 0.0)]).to_string();
    assert!(e.contains("'tool_joint'") && e.contains("is a fixed joint"), "{e}");
    let e = err(&[("finger_joint", 0.1), ("finger_joint", 0.2)]).to_string();
    assert!(e.contains("'finger_joint'") && e.contains("given twice"), "{e}");
    let e = err(&[("finger_joint", f64::NAN)]).to_string();
    assert!(e.contains("non-finite"), "{e}");
}

/// A one-joint arm whose gripper has a master finger and a mimic finger off the chain, and a
/// mimic of the chain joint itself.
const MIMIC: &str = r#"<robot name="m">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.3 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="f1"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <link name="f2"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <link name="tw"><inertial><mass value="0.2"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/></joint>
  <joint name="fj1" type="prismatic"><parent link="arm"/><child link="f1"/><origin xyz="0.5 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.04"/></joint>
  <joint name="fj2" type="prismatic"><parent link="arm"/><child link="f2"/><origin xyz="0.5 0 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1"/>
    <mimic joint="fj1" multiplier="-2" offset="0.01"/></joint>
  <joint name="twin" type="revolute"><parent link="arm"/><child link="tw"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/>
    <mimic joint="j" multiplier="1" offset="0.25"/></joint>
</robot>"#;

#[test]
fn mimic_joints_off_the_chain_follow_their_master_or_ride_on_the_chain() {
    let lock = vec![("fj1".to_string(), 0.03)];
    let l = load_str_with(MIMIC, None, Some("arm"), &lock).unwrap();
    let value = |n: &str| l.locked.iter().find(|j| j.name == n).unwrap().value;
    assert_eq!(value("fj1"), 0.03);
    assert!((value("fj2") - (-2.0 * 0.03 + 0.01)).abs() < 1e-15);
    // The mimic of the chain joint is a moving branch (urdf_mimic.rs), not locked.
    assert!(l.locked.iter().all(|j| j.name != "twin"), "{:?}", l.locked);
    assert_eq!((l.model.dof(), l.model.joint_count()), (1, 2));
    assert!(l.notes.iter().any(|n| n.contains("'twin' mimics 'j' on the chain")), "{:?}", l.notes);
    // Merged at those values: the CG of arm + fingers along x, by hand; twin's link rides alone.
    let x = (1.0 * 0.3 + 0.1 * (0.5 + 0.03) + 0.1 * (0.5 - 0.05)) / 1.2;
    let link = &l.model.links()[0];
    assert!((link.mass - 1.2).abs() < 1e-15 && (link.cg_home.translation.x - x).abs() < 1e-15);
    assert!((l.model.links()[1].mass - 0.2).abs() < 1e-15);
    // A chain through fj2, which mimics the locked fj1: fj2 is locked at −2·0 + 0.01 on the chain.
    let f2 = load_str(MIMIC, None, Some("f2")).unwrap();
    assert_eq!(f2.model.dof(), 1);
    assert_eq!(f2.locked.iter().find(|j| j.name == "fj2").unwrap().value, 0.01);
}

#[test]
fn a_robot_document_keeps_its_locks_and_old_documents_still_load() {
    let lock = vec![("finger_joint".to_string(), 0.7)];
    let robot = poe_io::robot::load_urdf_str_with(
        URDF,
        None,
        Some("tool"),
        &poe_io::robot::LoadOptions { lock, ..Default::default() },
    )
    .unwrap();
    let text = serde_json::to_string(&robot).unwrap();
    let back: poe_ik::Robot = serde_json::from_str(&text).unwrap();
    assert_eq!(back.locked, robot.locked);
    assert_eq!(back.locked.iter().find(|j| j.name == "finger_joint").unwrap().value, 0.7);
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v.as_object_mut().unwrap().remove("locked");
    let old: poe_ik::Robot = serde_json::from_value(v).unwrap();
    assert!(old.locked.is_empty());
}
