//! Jacobians against finite differences of FK, the Eq. 1.11 formula and J_s = Ad_{T_sb} J_b;
//! J̇ against finite differences of J.

mod common;
use common::{Rng, fd_jacobians, random_chain};
use nalgebra::{DMatrix, Vector6};
use poe_core::se3::exp6;
use poe_core::{Data, robots};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn jacobians_match_finite_differences(seed in any::<u64>(), n in 1usize..=12) {
        let mut rng = Rng(seed);
        let model = random_chain(&mut rng, n, |i| i % 3 == 2);
        let mut data = Data::new(&model);
        let q = rng.vec(n, -3.0, 3.0);
        let (fs, fb) = fd_jacobians(&model, &q);
        let js = model.jacobian_space(&mut data, &q).unwrap().into_owned();
        prop_assert!((&js - &fs).abs().max() < 1e-7, "space {}", (&js - &fs).abs().max());
        let jb = model.jacobian_body(&mut data, &q).unwrap().into_owned();
        prop_assert!((&jb - &fb).abs().max() < 1e-7, "body {}", (&jb - &fb).abs().max());
        // J_s = Ad_{T_sb} J_b.
        let t = model.fk_space(&mut data, &q).unwrap();
        let ad = t.adjoint();
        let mapped = DMatrix::from_fn(6, n, |r, c| (0..6).map(|k| ad[(r, k)] * jb[(k, c)]).sum::<f64>());
        prop_assert!((&js - mapped).abs().max() < 1e-12);
    }

    #[test]
    fn space_jacobian_is_eq_1_11(seed in any::<u64>()) {
        // J_s,i = Ad_{e^{[S_1]θ_1}⋯e^{[S_{i−1}]θ_{i−1}}} S_i, with general exponentials.
        let mut rng = Rng(seed);
        let model = robots::sawyer();
        let mut data = Data::new(&model);
        let q = rng.vec(7, -3.0, 3.0);
        let js = model.jacobian_space(&mut data, &q).unwrap().into_owned();
        let mut t = poe_core::Pose::IDENTITY;
        for i in 0..7 {
            let col: Vector6<f64> = t.act_twist(&model.space_screw(i));
            prop_assert!((js.column(i) - col).norm() < 1e-13);
            t = t.mul(&exp6(&model.space_screw(i), q[i]));
        }
    }

    #[test]
    fn jacobian_dot_matches_finite_differences_of_j(seed in any::<u64>(), n in 1usize..=10) {
        let mut rng = Rng(seed);
        let model = random_chain(&mut rng, n, |i| i % 4 == 1);
        let mut data = Data::new(&model);
        let q = rng.vec(n, -3.0, 3.0);
        let qd = rng.vec(n, -2.0, 2.0);
        // d/dt J(θ(t)) along θ(t) = θ + t θ̇: central difference in t, h = 1e-6.
        let h = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        for body in [false, true] {
            let jac = |data: &mut Data, x: &[f64]| if body { model.jacobian_body(data, x).unwrap().into_owned() } else { model.jacobian_space(data, x).unwrap().into_owned() };
            let fd = (jac(&mut data, &qp) - jac(&mut data, &qm)) / (2.0 * h);
            let jd = if body { model.jacobian_dot_body(&mut data, &q, &qd) } else { model.jacobian_dot_space(&mut data, &q, &qd) }.unwrap().into_owned();
            prop_assert!((&jd - &fd).abs().max() < 1e-6, "body={body}: {}", (&jd - &fd).abs().max());
            // The Jacobian left in data is J at q.
            let j = data.jacobian().into_owned();
            prop_assert!((j - jac(&mut data, &q)).abs().max() < 1e-14);
        }
    }
}

#[test]
fn sawyer_space_jacobian_at_home_is_the_screw_axes() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let j = model.jacobian_space(&mut data, &[0.0; 7]).unwrap().into_owned();
    for i in 0..7 {
        assert!((j.column(i) - model.space_screw(i)).norm() < 1e-15);
    }
    let jb = model.jacobian_body(&mut data, &[0.0; 7]).unwrap().into_owned();
    for i in 0..7 {
        assert!((jb.column(i) - model.body_screw(i)).norm() < 1e-15);
    }
}
