//! Model construction validates every defect once, with a specific error for each.

use nalgebra::{Matrix3, Vector3};
use poe_core::{Error, Joint, JointLimits, Link, MAX_DOF, Model, Pose, Twist, robots};

fn joint() -> Joint {
    Joint::revolute("j", Twist::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0))
}
fn link() -> Link {
    Link::new("l", 1.0, Pose::from_translation(Vector3::new(0.1, 0.0, 0.0)), Matrix3::identity() * 0.01)
}

#[test]
fn the_builtin_sawyer_is_valid_and_as_published() {
    let m = robots::sawyer();
    assert_eq!(m.dof(), 7);
    assert_eq!(m.joints()[1].screw, Twist::new(0.0, 1.0, 0.0, -0.317, 0.0, 0.081));
    assert_eq!(m.links()[2].cg_home.translation.x, 0.3568); // corrected from 0.03568
    assert_eq!(m.links()[4].cg_home.translation.x, 0.7401); // corrected from 0.7301
    assert_eq!(m.links()[4].mass, 1.12);
    assert_eq!(m.links()[0].inertia[(0, 1)], 4.71e-3);
    assert_eq!(m.joints()[1].limits.lower, -3.8095);
    assert!((m.total_mass() - 17.1).abs() < 1e-12);
    // Body screw B7 = Ad_{M⁻¹} S7 (Eq. 1.9), by hand: the tool frame (link-7 CG) sits 8.6 mm off
    // the j7 axis (y = 0.1517 vs the axis at 0.1603), so B7 = (0, 0, 1, −0.0086, 0, 0).
    assert!((m.body_screw(6) - Twist::new(0.0, 0.0, 1.0, -0.0086, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn each_defect_has_its_own_error() {
    let p = Pose::IDENTITY;
    assert_eq!(Model::new(&[], &[], p).unwrap_err(), Error::DofOutOfRange { dof: 0, max: MAX_DOF });
    let many = vec![joint(); MAX_DOF + 1];
    let links = vec![link(); MAX_DOF + 1];
    assert!(matches!(Model::new(&many, &links, p), Err(Error::DofOutOfRange { .. })));
    assert!(matches!(Model::new(&[joint()], &[], p), Err(Error::SizeMismatch { .. })));
    let long = Joint::revolute("j", Twist::new(0.0, 0.0, 2.0, 0.0, 0.0, 0.0));
    assert!(matches!(Model::new(&[long], &[link()], p), Err(Error::NotUnitAxis { joint: 0, .. })));
    let pitched = Joint::revolute("j", Twist::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.5));
    assert!(matches!(Model::new(&[pitched], &[link()], p), Err(Error::NonZeroPitch { .. })));
    let bad_prismatic = Joint::prismatic("j", Twist::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0));
    assert!(matches!(Model::new(&[bad_prismatic], &[link()], p), Err(Error::NotUnitAxis { .. })));
    let nan_axis = Joint::revolute("j", Twist::new(f64::NAN, 0.0, 1.0, 0.0, 0.0, 0.0));
    assert!(Model::new(&[nan_axis], &[link()], p).is_err());
    let mut skewed = Pose::IDENTITY;
    skewed.rotation[(0, 1)] = 0.1;
    assert!(matches!(Model::new(&[joint()], &[link()], skewed), Err(Error::NotSe3 { which: "tool home pose", .. })));
    let mut l = link();
    l.mass = -1.0;
    assert!(matches!(Model::new(&[joint()], &[l], p), Err(Error::BadMass { link: 0, .. })));
    let mut l = link();
    l.inertia = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, -0.001));
    assert!(matches!(Model::new(&[joint()], &[l], p), Err(Error::InertiaNotPositiveDefinite { .. })));
    let mut l = link();
    l.inertia = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.05));
    assert_eq!(Model::new(&[joint()], &[l], p).unwrap_err(), Error::InertiaTriangle { link: 0 });
    let mut l = link();
    l.inertia[(0, 1)] = 0.001;
    assert!(matches!(Model::new(&[joint()], &[l], p), Err(Error::InertiaNotPositiveDefinite { .. })));
    let lim = JointLimits { lower: 1.0, upper: -1.0, ..JointLimits::NONE };
    assert_eq!(Model::new(&[joint().with_limits(lim)], &[link()], p).unwrap_err(), Error::BadLimits { joint: 0 });
    let lim = JointLimits { velocity: -1.0, ..JointLimits::NONE };
    assert!(Model::new(&[joint().with_limits(lim)], &[link()], p).is_err());
    // A massless link with zero inertia is allowed.
    assert!(Model::new(&[joint()], &[Link::massless("l", p)], p).is_ok());
}

#[test]
fn frames_attach_to_existing_links_only() {
    let mut m = robots::sawyer();
    assert!(matches!(m.add_frame("x", 8, Pose::IDENTITY), Err(Error::NoSuchLink { link: 8 })));
    let k = m.add_frame("probe", 4, Pose::IDENTITY).unwrap();
    assert_eq!(k, 7);
    assert_eq!(m.frame_index("probe"), Some(7));
    while m.frames().len() < poe_core::MAX_FRAMES {
        m.add_frame("more", 1, Pose::IDENTITY).unwrap();
    }
    assert!(matches!(m.add_frame("one too many", 1, Pose::IDENTITY), Err(Error::TooManyFrames { .. })));
}

#[test]
fn errors_read_well() {
    let e = Error::SizeMismatch { what: "joint positions", expected: 7, got: 6 };
    assert_eq!(e.to_string(), "wrong size for joint positions: expected 7 values, got 6");
    let e = Error::NonFinite { what: "joint velocities", index: 2 };
    assert!(e.to_string().contains("joint velocities[2]"));
}
