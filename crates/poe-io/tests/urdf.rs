//! URDF loading: the shipped asset reproduces the built-in Sawyer, written models round-trip, a
//! chain built like the official Sawyer URDF gives the published holding torque, fixed joints
//! are folded in correctly, and every malformed input is a specific error.

#![allow(clippy::approx_constant)] // the official URDF writes π/2 as 1.57079632679
// The seeded chains and comparison helpers of poe-core's tests (one copy for both crates).
#[path = "../../poe-core/tests/common/mod.rs"]
mod common;
use common::{Rng, max_abs, max_abs_diff4, random_chain, rel_err};
use nalgebra::Vector3;
use poe_core::{Data, Environment, JointKind, Model, Pose, robots};
use poe_io::urdf::{UrdfError, load_file, load_str, to_urdf};

const ASSET: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/sawyer.urdf");

fn assert_same_model(a: &Model, b: &Model, tol: f64) {
    assert_eq!(a.dof(), b.dof());
    for i in 0..a.dof() {
        assert!((a.space_screw(i) - b.space_screw(i)).norm() < tol, "S{i}");
        let (la, lb) = (&a.links()[i], &b.links()[i]);
        assert!((la.mass - lb.mass).abs() < tol);
        assert!(max_abs_diff4(&la.cg_home.to_homogeneous(), &lb.cg_home.to_homogeneous()) < tol, "CG {i}");
        assert!((la.inertia - lb.inertia).abs().max() < tol, "inertia {i}");
        let (ja, jb) = (&a.joints()[i].limits, &b.joints()[i].limits);
        assert_eq!((ja.lower, ja.upper, ja.velocity, ja.effort), (jb.lower, jb.upper, jb.velocity, jb.effort));
        assert_eq!(a.joints()[i].kind, b.joints()[i].kind);
    }
    assert!(max_abs_diff4(&a.tool_home().to_homogeneous(), &b.tool_home().to_homogeneous()) < tol);
    // And the dynamics agree at random states.
    let (mut da, mut db) = (Data::new(a), Data::new(b));
    let mut rng = Rng(5);
    for _ in 0..10 {
        let n = a.dof();
        let (q, qd, qdd) = (rng.vec(n, -3.0, 3.0), rng.vec(n, -1.0, 1.0), rng.vec(n, -1.0, 1.0));
        let ta = a.rnea(&mut da, &q, &qd, &qdd, &Environment::default()).unwrap().to_vec();
        let tb = b.rnea(&mut db, &q, &qd, &qdd, &Environment::default()).unwrap().to_vec();
        assert!(rel_err(&ta, &tb) < 1e-11);
    }
}

#[test]
fn the_shipped_asset_reproduces_the_builtin_sawyer() {
    let loaded = load_file(ASSET, None, None).unwrap();
    assert_eq!(loaded.robot_name, "sawyer");
    assert_eq!((loaded.base.as_str(), loaded.tip.as_str()), ("base", "tool"));
    assert_eq!(loaded.joint_names, poe_core::robots::SAWYER_JOINT_NAMES.to_vec());
    assert_same_model(&loaded.model, &robots::sawyer(), 1e-12);
}

#[test]
fn the_shipped_asset_is_what_to_urdf_writes() {
    // Regenerate with `cargo run -p poe-core --example write_sawyer_urdf > assets/sawyer.urdf`.
    let text = std::fs::read_to_string(ASSET).unwrap();
    assert_eq!(text, to_urdf(&robots::sawyer(), "sawyer"));
}

#[test]
fn written_models_round_trip() {
    let mut rng = Rng(99);
    for n in [1, 2, 6, 12, 16] {
        let model = random_chain(&mut rng, n, |i| i % 3 == 1);
        let loaded = load_str(&to_urdf(&model, "random"), None, None).unwrap();
        assert_same_model(&loaded.model, &model, 1e-12);
    }
}

/// A URDF with the structure of the official Sawyer arm: the joint origins of
/// `sawyer_base.urdf.xacro` (including the −0.17453 rad twist of right_j6 and the rounded 3.1416),
/// a heavy fixed `right_arm_base_link`, a `head` hanging off right_l0 through the revolute
/// `head_pan`, and the placeholder `right_hand` inertial (1e-8 kg, singular tensor). The CG
/// positions and inertias are the published ones; inertial origins are converted into link frames.
fn official_like_sawyer() -> String {
    let origins: [([f64; 3], [f64; 3]); 7] = [
        ([0.0, 0.0, 0.08], [0.0, 0.0, 0.0]),
        ([0.081, 0.05, 0.237], [-1.57079632679, 1.57079632679, 0.0]),
        ([0.0, -0.14, 0.1425], [1.57079632679, 0.0, 0.0]),
        ([0.0, -0.042, 0.26], [-1.57079632679, 0.0, 0.0]),
        ([0.0, -0.125, -0.1265], [1.57079632679, 0.0, 0.0]),
        ([0.0, 0.031, 0.275], [-1.57079632679, 0.0, 0.0]),
        ([0.0, -0.11, 0.1053], [-1.57079632679, -0.17453, 3.1416]),
    ];
    let cg: [[f64; 3]; 7] = [
        [0.024366, 0.010969, 0.223630],
        [0.107811, 0.142521, 0.320085],
        [0.356820, 0.177533, 0.317160],
        [0.509100, 0.066346, 0.321814],
        [0.740100, 0.030900, 0.318884],
        [0.904697, 0.131416, 0.310887],
        [0.986043, 0.151845, 0.318483],
    ];
    let mass = [5.3213, 4.505, 1.745, 2.5097, 1.1136, 1.5625, 0.3292];
    let inertia: [[f64; 6]; 7] = [
        [0.053314, 0.057902, 0.023659, 0.0047093, 0.011734, 0.0080179],
        [0.022398, 0.014613, 0.017295, -0.00023986, -0.00029362, -0.0060875],
        [0.025506, 0.0253, 0.0034179, 4.4101E-06, 1.4955E-05, -0.0033204],
        [0.01016, 0.0065685, 0.0069078, -9.7452E-06, 0.00026624, 0.0030316],
        [0.013557, 0.013555, 0.0013658, 1.8109E-05, 0.00013523, 0.0010561],
        [0.0047328, 0.0029676, 0.0031762, 0.00011526, 4.6269E-05, -0.0011557],
        [0.00031105, 0.00021549, 0.00035976, 1.4771E-06, -3.7074E-07, -8.4533E-06],
    ];
    let mut s = String::from("<robot name=\"sawyer_like\">\n<link name=\"base\"/>\n");
    s += "<link name=\"right_arm_base_link\"><inertial><origin xyz=\"-0.0006 0 0.12\"/><mass value=\"2.0687\"/><inertia ixx=\"0.0067\" ixy=\"0\" ixz=\"0\" iyy=\"0.0067\" iyz=\"0\" izz=\"0.0074\"/></inertial></link>\n";
    s += "<joint name=\"right_arm_mount\" type=\"fixed\"><parent link=\"base\"/><child link=\"right_arm_base_link\"/></joint>\n";
    let mut t = Pose::IDENTITY;
    let mut parent = "right_arm_base_link".to_string();
    for i in 0..7 {
        let (xyz, rpy) = origins[i];
        t = t.mul(&Pose::new(poe_core::so3::rpy_to_rotation(rpy[0], rpy[1], rpy[2]), Vector3::from(xyz)));
        let local = t.inverse().transform_point(&Vector3::from(cg[i]));
        let [ixx, iyy, izz, ixy, ixz, iyz] = inertia[i];
        s += &format!(
            "<link name=\"right_l{i}\"><inertial><origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/><mass value=\"{}\"/><inertia ixx=\"{ixx}\" ixy=\"{ixy}\" ixz=\"{ixz}\" iyy=\"{iyy}\" iyz=\"{iyz}\" izz=\"{izz}\"/></inertial></link>\n",
            local.x, local.y, local.z, mass[i]
        );
        s += &format!(
            "<joint name=\"right_j{i}\" type=\"revolute\"><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><parent link=\"{parent}\"/><child link=\"right_l{i}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" effort=\"80\" velocity=\"1.74\"/></joint>\n",
            xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]
        );
        parent = format!("right_l{i}");
    }
    s += "<link name=\"head\"><inertial><origin xyz=\"0.0053207 -2.6549E-05 0.1021\"/><mass value=\"1.5795\"/><inertia ixx=\"0.0118\" ixy=\"-5.5E-06\" ixz=\"0.0002\" iyy=\"0.0088\" iyz=\"0\" izz=\"0.0067\"/></inertial></link>\n";
    s += "<joint name=\"head_pan\" type=\"revolute\"><origin xyz=\"0 0 0.2965\"/><parent link=\"right_l0\"/><child link=\"head\"/><axis xyz=\"0 0 1\"/><limit lower=\"-5\" upper=\"0.9\" effort=\"8\" velocity=\"1.8\"/></joint>\n";
    s += "<link name=\"right_hand\"><inertial><origin xyz=\"0 0 0\"/><mass value=\"1e-08\"/><inertia ixx=\"1e-08\" ixy=\"1e-08\" ixz=\"1e-08\" iyy=\"1e-08\" iyz=\"1e-08\" izz=\"1e-08\"/></inertial></link>\n";
    s += "<joint name=\"right_hand\" type=\"fixed\"><origin xyz=\"0 0 0.0245\" rpy=\"0 0 1.570796\"/><parent link=\"right_l6\"/><child link=\"right_hand\"/></joint>\n</robot>\n";
    s
}

#[test]
fn an_official_like_sawyer_urdf_gives_the_published_holding_torque_and_flange() {
    let loaded = load_str(&official_like_sawyer(), None, Some("right_hand")).unwrap();
    let m = &loaded.model;
    assert_eq!(m.dof(), 7);
    assert!(loaded.notes.iter().any(|n| n.contains("head_pan")), "{:?}", loaded.notes);
    assert!(loaded.notes.iter().any(|n| n.contains("right_hand") && n.contains("placeholder")), "{:?}", loaded.notes);
    let mut data = Data::new(m);
    let z = [0.0; 7];
    let tau = m.rnea(&mut data, &z, &z, &z, &Environment::default()).unwrap().to_vec();
    let expected = [0.0, -39.1952, -6.1951, -11.6478, 2.1347, -0.7025, -0.0273];
    assert!(max_abs(&tau, &expected) < 1e-4, "{tau:?}");
    // The flange right_hand at θ = 0 (reference notes, 4 d.p.).
    #[rustfmt::skip]
    let m_ee = nalgebra::Matrix4::new(
        0.0, 0.0, 1.0, 1.0155,
        -0.9848, -0.1736, 0.0, 0.1603,
        0.1736, -0.9848, 0.0, 0.3170,
        0.0, 0.0, 0.0, 1.0);
    assert!(max_abs_diff4(&m.tool_home().to_homogeneous(), &m_ee) < 1e-4);
    // S2 = (0, 1, 0, −0.317, 0, 0.081).
    assert!((m.space_screw(1) - poe_core::Twist::new(0.0, 1.0, 0.0, -0.317, 0.0, 0.081)).norm() < 1e-9);
    // Every chain link is also a named frame.
    assert!(m.frame_index("right_l3").is_some() && m.frame_index("right_hand").is_some());
    // The default tip is the end of the longest chain: right_hand (8 links deep) over head.
    assert_eq!(load_str(&official_like_sawyer(), None, None).unwrap().tip, "right_hand");
    // A sub-chain.
    let sub = load_str(&official_like_sawyer(), Some("right_l2"), Some("right_l5")).unwrap();
    assert_eq!(sub.joint_names, vec!["right_j3", "right_j4", "right_j5"]);
}

fn two_link(extra: &str, second_inertial: &str) -> String {
    format!(
        r#"<robot name="t">
  <link name="a"/>
  <link name="b"><inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="c">{second_inertial}</link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="j2" type="continuous"><origin xyz="0 0 0.3"/><parent link="b"/><child link="c"/><axis xyz="1 0 0"/></joint>
  {extra}
</robot>"#
    )
}

#[test]
fn fixed_children_are_merged_by_the_parallel_axis_theorem() {
    // Body after j2: 1 kg at x = 0.1 (I = diag(0.01)) plus a fixed child of 2 kg at x = 0.4
    // (I = diag(0.02)). By hand: m = 3, c = (0.1 + 0.8)/3 = 0.3, and
    // I_yy = I_zz = 0.01 + 0.02 + 1·0.2² + 2·0.1² = 0.09, I_xx = 0.03.
    let split = two_link(
        r#"<link name="d"><inertial><origin xyz="0.4 0 0"/><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="c"/><child link="d"/></joint>"#,
        r#"<inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#,
    );
    let merged = two_link(
        "",
        r#"<inertial><origin xyz="0.3 0 0"/><mass value="3"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.09"/></inertial>"#,
    );
    let a = load_str(&split, Some("a"), Some("c")).unwrap();
    let b = load_str(&merged, None, None).unwrap();
    assert_eq!(a.model.dof(), 2);
    assert_eq!(a.model.joints()[1].kind, JointKind::Revolute);
    assert_eq!(a.model.joints()[1].limits.lower, f64::NEG_INFINITY); // continuous
    let (mut da, mut db) = (Data::new(&a.model), Data::new(&b.model));
    for q in [[0.3, -0.7], [1.0, 2.0]] {
        let ma = a.model.mass_matrix(&mut da, &q).unwrap().into_owned();
        let mb = b.model.mass_matrix(&mut db, &q).unwrap().into_owned();
        assert!((ma - mb).abs().max() < 1e-14);
    }
    assert!(a.model.frame_index("d").is_some());
}

#[test]
fn malformed_urdfs_are_specific_errors() {
    let ok = two_link("", "");
    assert!(load_str(&ok, None, None).is_ok());
    assert!(matches!(load_str("<robot name=\"x\"><link name=", None, None), Err(UrdfError::Parse { .. })));
    assert!(matches!(load_str("not xml at all", None, None), Err(UrdfError::Parse { .. })));
    assert!(matches!(load_file("/no/such/file.urdf", None, None), Err(UrdfError::Io { .. })));
    let e = load_str(&ok, None, Some("cc")).unwrap_err();
    assert!(matches!(e, UrdfError::UnknownLink { .. }));
    assert!(e.to_string().contains("did you mean 'c'"), "{e}");
    let floating = ok.replace("type=\"continuous\"", "type=\"floating\"");
    assert!(matches!(load_str(&floating, None, None), Err(UrdfError::UnsupportedJoint { .. })));
    let planar = ok.replace("type=\"continuous\"", "type=\"planar\"");
    assert!(load_str(&planar, None, None).unwrap_err().to_string().contains("planar"));
    let zero_axis = ok.replace("axis xyz=\"1 0 0\"", "axis xyz=\"0 0 0\"");
    assert!(matches!(load_str(&zero_axis, None, None), Err(UrdfError::BadAxis { .. })));
    // A negative moment, or a tensor that is not physical (ixx above iyy + izz), loads the link
    // for kinematics only, with a note naming the link and line (tests/urdf_lenient.rs).
    for bad in ["ixx=\"-0.01\"", "ixx=\"0.05\""] {
        let l = load_str(&ok.replace("ixx=\"0.01\"", bad), None, None).unwrap();
        assert!(l.model.links()[0].kinematics_only, "{bad}");
        let note = l.notes.iter().find(|n| n.contains("kinematics only")).unwrap();
        assert!(note.contains("link 'b'") && note.contains("line 3"), "{note}");
    }
    let nan = ok.replace("xyz=\"0 0 0.3\"", "xyz=\"0 NaN 0.3\"");
    assert!(load_str(&nan, None, None).is_err());
    let two_roots = ok.replace("<link name=\"a\"/>", "<link name=\"a\"/><link name=\"z\"/>");
    assert!(matches!(load_str(&two_roots, None, None), Err(UrdfError::AmbiguousRoot { .. })));
    assert!(matches!(load_str(&ok, Some("c"), Some("a")), Err(UrdfError::NoChain { .. })));
    let fixed_only = "<robot name=\"f\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>";
    assert!(matches!(load_str(fixed_only, None, None), Err(UrdfError::DofOutOfRange { dof: 0 })));
    let two_parents = ok.replace("<parent link=\"b\"/><child link=\"c\"/>", "<parent link=\"b\"/><child link=\"b\"/>");
    assert!(load_str(&two_parents, None, None).is_err());
}

#[test]
fn collision_primitives_are_collected_from_the_chain_and_its_fixed_children() {
    use poe_io::urdf::CollisionGeometry;
    // a (base) —j1 at 0→ b —j2 at z 0.3→ c —weld at z 0.2→ d; e hangs off b through a movable
    // joint (a branch, locked at 0: it moves with b, and so does its collision).
    let text = two_link(
        r#"<link name="d"><collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
    <collision><geometry><mesh filename="package://x/d.stl" scale="2 2 2"/></geometry></collision></link>
  <joint name="weld" type="fixed"><origin xyz="0 0 0.2"/><parent link="c"/><child link="d"/></joint>
  <link name="e"><collision><geometry><sphere radius="0.3"/></geometry></collision></link>
  <joint name="branch" type="revolute"><parent link="b"/><child link="e"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
        r#"<collision><origin xyz="0.1 0 0" rpy="0 0 1.5707963267948966"/><geometry><sphere radius="0.05"/></geometry></collision>"#,
    )
    .replace(
        r#"<link name="a"/>"#,
        r#"<link name="a"><collision><origin xyz="0 0 -0.1"/><geometry><box size="0.2 0.4 0.6"/></geometry></collision></link>"#,
    );
    let loaded = load_str(&text, Some("a"), Some("c")).unwrap();
    let mut got: Vec<_> =
        loaded.collisions.iter().map(|c| (c.name.as_str(), c.link, c.home, c.geometry.clone())).collect();
    got.sort_by(|x, y| x.0.cmp(y.0));
    assert_eq!(got.len(), 5, "{got:?}");
    let close = |p: &Pose, t: [f64; 3]| (p.translation - Vector3::from(t)).norm() < 1e-12;
    // Base link: body 0, the box's half extents.
    assert_eq!((got[0].0, got[0].1), ("a", 0));
    assert!(close(&got[0].2, [0.0, 0.0, -0.1]));
    assert_eq!(got[0].3, CollisionGeometry::Box { half_extents: Vector3::new(0.1, 0.2, 0.3) });
    // c: after j2 (body 2), at j2's origin + the collision origin, rotated by its rpy.
    assert_eq!((got[1].0, got[1].1), ("c", 2));
    assert!(close(&got[1].2, [0.1, 0.0, 0.3]));
    assert!((got[1].2.rotation * Vector3::x() - Vector3::y()).norm() < 1e-12);
    assert_eq!(got[1].3, CollisionGeometry::Sphere { radius: 0.05 });
    // d is welded to c: body 2, both of its elements (the mesh as a file name).
    let d: Vec<_> = got.iter().filter(|c| c.0 == "d").collect();
    assert!(d.iter().all(|c| c.1 == 2));
    assert!(
        d.iter()
            .any(|c| close(&c.2, [0.0, 0.0, 0.55]) && c.3 == CollisionGeometry::Cylinder { radius: 0.02, length: 0.1 })
    );
    assert!(d.iter().any(|c| close(&c.2, [0.0, 0.0, 0.5])
        && c.3 == CollisionGeometry::Mesh { filename: "package://x/d.stl".into(), scale: [2.0; 3] }));
    // e: locked at 0 on b (body 1), at b's origin.
    assert_eq!((got[4].0, got[4].1), ("e", 1));
    assert!(close(&got[4].2, [0.0, 0.0, 0.0]));
    // A NaN size is an error naming the link.
    let nan = text.replace("radius=\"0.05\"", "radius=\"NaN\"");
    let e = load_str(&nan, Some("a"), Some("c")).unwrap_err();
    assert!(matches!(e, UrdfError::NonFinite { .. }) && e.to_string().contains("link 'c'"), "{e}");
    // The shipped asset has no collision elements.
    assert!(load_file(ASSET, None, None).unwrap().collisions.is_empty());
}

#[test]
fn a_tip_after_a_movable_joint_writes_a_loadable_urdf() {
    // Fuzzing found that the tool link took the last link's name, giving a duplicate link.
    let loaded = load_file(ASSET, None, Some("right_l6")).unwrap();
    let text = to_urdf(&loaded.model, "sawyer");
    let again = load_str(&text, None, None).unwrap();
    assert_eq!(again.model.dof(), 7);
    let q = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.7];
    let a = loaded.model.fk_body(&q).unwrap().to_homogeneous();
    let b = again.model.fk_body(&q).unwrap().to_homogeneous();
    assert!(max_abs_diff4(&a, &b) < 1e-12);
}

#[test]
fn malformed_xml_that_crashes_the_parser_is_an_error() {
    // Fuzzing: urdf-rs panics on this input; load_str must return an error instead.
    let prev = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let r = load_str(r#"<i xmlns=" ":=""/>"#, None, None);
    std::panic::set_hook(prev);
    assert!(matches!(r, Err(UrdfError::Parse { .. })), "{r:?}");
}
