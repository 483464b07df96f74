//! Forward kinematics: the space form (Eq. 1.7), the body form (Eq. 1.8) and the literal product
//! of general exponentials agree; every frame of `fk_all` is e^{[S_1]θ_1}⋯e^{[S_m]θ_m} M_sj.

mod common;
use common::{Rng, literal_space_poe, max_abs_diff4, random_chain};
use poe_core::{Data, Error, Pose, robots};
use proptest::prelude::*;

#[test]
fn sawyer_home_pose_is_eq_1_15() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let t = model.fk_space(&mut data, &[0.0; 7]).unwrap().to_homogeneous();
    #[rustfmt::skip]
    let m = nalgebra::Matrix4::new(
        0.0, 0.0, 1.0, 0.9860,
        0.0, -1.0, 0.0, 0.1517,
        1.0, 0.0, 0.0, 0.3170,
        0.0, 0.0, 0.0, 1.0);
    assert!(max_abs_diff4(&t, &m) < 1e-15);
}

#[test]
fn sawyer_joint_one_turns_the_tool_about_z() {
    // Independent check by hand: a quarter turn of joint 1 (axis z through the origin) maps the
    // tool position (x, y, z) to (−y, x, z).
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let q = [std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let p = model.fk_space(&mut data, &q).unwrap().translation;
    assert!((p - nalgebra::Vector3::new(-0.1517, 0.9860, 0.3170)).norm() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn space_body_and_literal_products_agree(seed in any::<u64>(), n in 1usize..=16) {
        let mut rng = Rng(seed);
        let model = random_chain(&mut rng, n, |i| i % 4 == 3);
        let mut data = Data::new(&model);
        let q = rng.vec(n, -3.0, 3.0);
        let a = model.fk_space(&mut data, &q).unwrap().to_homogeneous();
        let b = model.fk_body(&q).unwrap().to_homogeneous();
        let c = literal_space_poe(&model, &q, model.tool_home(), n).to_homogeneous();
        prop_assert!(max_abs_diff4(&a, &b) < 1e-12, "space vs body {}", max_abs_diff4(&a, &b));
        prop_assert!(max_abs_diff4(&a, &c) < 1e-12, "space vs literal {}", max_abs_diff4(&a, &c));
    }

    #[test]
    fn every_frame_is_its_own_product_of_exponentials(seed in any::<u64>()) {
        let mut rng = Rng(seed);
        let mut model = random_chain(&mut rng, 7, |_| false);
        let vp = Pose::new(rng.rotation(), nalgebra::Vector3::new(0.3, 0.1, 0.2));
        let k = model.add_frame("virtual", 4, vp).unwrap();
        let base_frame = model.add_frame("on_base", 0, vp).unwrap();
        let mut data = Data::new(&model);
        let q = rng.vec(7, -3.0, 3.0);
        model.fk_all(&mut data, &q).unwrap();
        let frames = data.frame_poses().to_vec();
        prop_assert_eq!(frames.len(), 9);
        for (j, f) in model.frames().iter().enumerate() {
            let expected = literal_space_poe(&model, &q, &f.home, f.link);
            prop_assert!(max_abs_diff4(&frames[j].to_homogeneous(), &expected.to_homogeneous()) < 1e-12);
        }
        prop_assert_eq!(frames[base_frame], vp);
        let one = model.fk_frame(&mut data, &q, k).unwrap();
        prop_assert_eq!(one, frames[k]);
    }
}

#[test]
fn cg_frames_at_home_are_the_model_cg_poses() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    model.fk_all(&mut data, &[0.0; 7]).unwrap();
    for (f, link) in data.frame_poses().iter().zip(model.links()) {
        assert!(max_abs_diff4(&f.to_homogeneous(), &link.cg_home.to_homogeneous()) < 1e-15);
    }
    assert_eq!(model.frames()[3].name.as_str(), "right_l3_cg");
}

#[test]
fn bad_joint_vectors_are_errors() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    assert_eq!(
        model.fk_space(&mut data, &[0.0; 6]),
        Err(Error::SizeMismatch { what: "joint positions", expected: 7, got: 6 })
    );
    let mut q = [0.0; 7];
    q[3] = f64::NAN;
    assert_eq!(model.fk_body(&q), Err(Error::NonFinite { what: "joint positions", index: 3 }));
    q[3] = f64::INFINITY;
    assert!(model.fk_all(&mut data, &q).is_err());
    assert!(model.fk_frame(&mut data, &[0.0; 7], 99).is_err());
}
