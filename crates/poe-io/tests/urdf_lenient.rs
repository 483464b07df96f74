//! Lenient where urdfdom is lenient, strict where it matters: cosmetic elements never fail a
//! model (a note names the line), a point mass is a valid inertial, a triangle inequality broken
//! by rounding (≤ 1e-4 of the trace) is a note, and an unusable inertia loads the model for
//! kinematics only: FK works, every dynamics entry point refuses it naming the link.

use nalgebra::Vector3;
use poe_core::{Data, Environment, Error};
use poe_io::urdf::{UrdfError, load_str};

/// A one-joint arm (revolute about y at the origin) whose link carries `inertial`, and a
/// `visual` element given by the caller.
fn arm(inertial: &str, visual: &str) -> String {
    format!(
        r#"<robot name="a">
  <material name="m"><texture/></material>
  <link name="base"/>
  <link name="l1">
    {inertial}
    {visual}
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/></joint>
</robot>"#
    )
}

const GOOD: &str = r#"<inertial><origin xyz="0.5 0 0"/><mass value="0.1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>"#;

#[test]
fn cosmetic_elements_never_fail_a_model() {
    let visuals = [
        // <texture/> without filename (romeo, icub), in a link's material and the robot's.
        r#"<visual><geometry><box size="1 1 1"/></geometry><material name="x"><texture/></material></visual>"#,
        // A colour that is not four numbers.
        r#"<visual><geometry><box size="1 1 1"/></geometry><material name="x"><color rgba="1 0"/></material></visual>"#,
        // A visual without geometry, and one with a bad number in its origin.
        r#"<visual><origin xyz="0 0 0"/></visual>"#,
        r#"<visual><origin xyz="0 nan 0"/><geometry><sphere radius="1"/></geometry></visual>"#,
    ];
    for v in visuals {
        let l = load_str(&arm(GOOD, v), None, None).unwrap_or_else(|e| panic!("{v}: {e}"));
        assert_eq!(l.model.dof(), 1);
        // Every note about it names a line.
        assert!(l.notes.iter().any(|n| n.contains("line")), "{v}: {:?}", l.notes);
    }
    let l = load_str(&arm(GOOD, visuals[0]), None, None).unwrap();
    assert!(
        l.notes.iter().any(|n| n == "<texture> without filename ignored (cosmetic, as urdfdom does) at lines 2, 6"),
        "{:?}",
        l.notes
    );
    let l = load_str(&arm(GOOD, visuals[2]), None, None).unwrap();
    assert!(
        l.notes.iter().any(|n| n.contains("<visual> at line 6 ignored") && n.contains("no <geometry>")),
        "{:?}",
        l.notes
    );
    // A collision shape is not cosmetic (planning uses it): still an error, with its line.
    let bad = arm(GOOD, r#"<collision><origin xyz="0 0 0"/></collision>"#);
    let e = load_str(&bad, None, None).unwrap_err().to_string();
    assert!(e.contains("line 6") && e.contains("<geometry>"), "{e}");
}

#[test]
fn a_point_mass_is_accepted_and_its_dynamics_are_exact() {
    // 0.1 kg at x = 0.5 m with a zero tensor (icub's kind), and with a tensor of rounding noise.
    for tensor in [
        r#"ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0""#,
        r#"ixx="-5.42101e-20" ixy="0" ixz="0" iyy="-5.42101e-20" iyz="0" izz="0""#,
    ] {
        let inertial = format!(r#"<inertial><origin xyz="0.5 0 0"/><mass value="0.1"/><inertia {tensor}/></inertial>"#);
        let l = load_str(&arm(&inertial, ""), None, None).unwrap();
        let m = &l.model;
        let mut d = Data::new(m);
        // M = m r² = 0.025 kg·m² (positive definite); holding torque about +y of a mass at +x
        // under g = −9.81 z: −m g r = −0.4905 N·m; at θ = 0.3 the lever is r cos θ.
        let mm = m.mass_matrix(&mut d, &[0.3]).unwrap()[(0, 0)];
        assert!((mm - 0.1 * 0.25).abs() < 1e-15 && mm > 0.0, "{mm}");
        let g = Vector3::new(0.0, 0.0, -9.81);
        let tau = m.gravity_torques(&mut d, &[0.3], &g).unwrap()[0];
        assert!((tau + 0.1 * 9.81 * 0.5 * 0.3f64.cos()).abs() < 1e-14, "{tau}");
        // RNEA with an acceleration: τ = M q̈ + g.
        let env = Environment::gravity(g);
        let t = m.rnea(&mut d, &[0.3], &[0.0], &[2.0], &env).unwrap()[0];
        assert!((t - (0.025 * 2.0 + tau)).abs() < 1e-14, "{t}");
    }
}

#[test]
fn a_triangle_inequality_broken_by_rounding_is_a_note() {
    // I₃ − I₁ − I₂ = 4e-8 of a trace of 4e-3 + ... : relative 2e-5 ≤ 1e-4.
    let inertial = r#"<inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="2.00008e-3"/></inertial>"#;
    let l = load_str(&arm(inertial, ""), None, None).unwrap();
    let note = l.notes.iter().find(|n| n.contains("triangle")).expect("a triangle note");
    assert!(
        note.contains("link 'l1' (<inertial> at line 5)") && note.contains("2.0e-5") && note.contains("accepted"),
        "{note}"
    );
    let mut d = Data::new(&l.model);
    assert!(l.model.mass_matrix(&mut d, &[0.0]).is_ok());
}

#[test]
fn an_unusable_inertia_loads_for_kinematics_only() {
    let cases = [
        // Triangle broken by 1/3 of the trace (romeo_small's kind of tensor).
        (
            r#"<mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="4e-3"/>"#,
            "triangle inequality by 3.3e-1",
        ),
        // A negative principal moment.
        (
            r#"<mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="-1e-3"/>"#,
            "not positive semidefinite",
        ),
        // A negative mass.
        (
            r#"<mass value="-1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>"#,
            "negative mass -1 kg",
        ),
    ];
    for (body, why) in cases {
        let inertial = format!(r#"<inertial><origin xyz="0.5 0 0"/>{body}</inertial>"#);
        let l = load_str(&arm(&inertial, ""), None, None).unwrap_or_else(|e| panic!("{why}: {e}"));
        let note = l.notes.iter().find(|n| n.contains("kinematics only")).expect("a kinematics-only note");
        assert!(note.contains("link 'l1'") && note.contains("line 5") && note.contains(why), "{note}");
        let m = &l.model;
        let mut d = Data::new(m);
        let t = m.fk_space(&mut d, &[0.3]).unwrap();
        assert!(t.translation.norm() < 1e-15); // the tip is the link frame, on the axis
        assert!(m.jacobian_space(&mut d, &[0.3]).is_ok());
        let refused = Error::KinematicsOnly { link: 0, name: poe_core::Name::new("l1") };
        let env = Environment::default();
        assert_eq!(m.rnea(&mut d, &[0.0], &[0.0], &[0.0], &env).unwrap_err(), refused);
        assert_eq!(m.mass_matrix(&mut d, &[0.0]).unwrap_err(), refused);
        assert_eq!(m.forward_dynamics(&mut d, &[0.0], &[0.0], &[0.0], &env).unwrap_err(), refused);
        assert_eq!(m.gravity_torques(&mut d, &[0.0], &Vector3::zeros()).unwrap_err(), refused);
        assert!(refused.to_string().contains("link 'l1'"));
    }
}

#[test]
fn an_empty_xacro_stub_says_so() {
    // example-robot-data's ur3.urdf: a <robot> with the xacro namespace and only a comment.
    let stub =
        "<?xml version=\"1.0\"?>\n<robot xmlns:xacro=\"http://wiki.ros.org/xacro\">\n  <!-- Author -->\n</robot>\n";
    let e = load_str(stub, None, None).unwrap_err();
    assert!(matches!(e, UrdfError::NoLinks { line: 2, xacro: true }), "{e:?}");
    let text = e.to_string();
    assert!(text.contains("defines no links") && text.contains("xacro") && text.contains("--urdf -"), "{text}");
}

#[test]
fn a_body_is_judged_by_its_merged_inertia() {
    // PR2's kind: a light sensor mount with moments (1, 1, 10)e-3 (not physical) welded to a
    // heavy link. The body the dynamics see is physical, so it is used, with a note.
    let inertial = r#"<inertial><origin xyz="0.5 0 0"/><mass value="30"/><inertia ixx="0.5" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.5"/></inertial>"#;
    let mount = r#"</link>
  <link name="mount"><inertial><mass value="0.05"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="l1"/><child link="mount"/><origin xyz="0.2 0 0"/></joint>
  <link name="unused">"#;
    let l = load_str(&arm(inertial, mount), Some("base"), Some("l1")).unwrap();
    let note = l.notes.iter().find(|n| n.contains("'mount'")).expect("a note on the mount");
    assert!(
        note.contains("line 7") && note.contains("triangle") && note.contains("as a whole is physical: accepted"),
        "{note}"
    );
    let link = &l.model.links()[0];
    assert!(!link.kinematics_only && (link.mass - 30.05).abs() < 1e-12);
    // CG by hand: (30 · 0.5 + 0.05 · 0.2) / 30.05 along x.
    assert!((link.cg_home.translation.x - (15.0 + 0.01) / 30.05).abs() < 1e-15);
    let mut d = Data::new(&l.model);
    assert!(l.model.mass_matrix(&mut d, &[0.0]).is_ok());
}
