//! Forward dynamics inverts inverse dynamics (Eq. 1.2–1.3), with gravity, friction and F_tip.

mod common;
use common::{Rng, max_abs, random_chain};
use nalgebra::Vector3;
use poe_core::{Data, Environment, Error, Twist, robots};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn forward_dynamics_inverts_rnea(seed in any::<u64>(), n in 1usize..=16) {
        let mut rng = Rng(seed);
        let model = random_chain(&mut rng, n, |i| i % 4 == 3);
        let mut data = Data::new(&model);
        let (q, qd, qdd) = (rng.vec(n, -3.0, 3.0), rng.vec(n, -1.5, 1.5), rng.vec(n, -3.0, 3.0));
        let env = Environment {
            gravity: Vector3::new(0.3, -0.2, -9.81),
            f_tip: Twist::from_row_slice(&rng.vec(6, -5.0, 5.0)),
            friction: rng.uniform(0.0, 0.2),
        };
        let tau = model.rnea(&mut data, &q, &qd, &qdd, &env).unwrap().to_vec();
        let back = model.forward_dynamics(&mut data, &q, &qd, &tau, &env).unwrap().to_vec();
        // M's condition number for random chains reaches ~1e4: allow 1e-9 relative.
        let scale = 1.0 + qdd.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        prop_assert!(max_abs(&back, &qdd) < 1e-8 * scale, "{:?} vs {:?}", back, qdd);
    }
}

#[test]
fn free_fall_of_the_sawyer_at_rest_is_m_inverse_of_minus_gravity() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let q = [0.2, -0.4, 0.1, 0.9, 0.0, 0.3, 0.0];
    let z = [0.0; 7];
    let qdd = model.forward_dynamics(&mut data, &q, &z, &z, &Environment::default()).unwrap().to_vec();
    let m = model.mass_matrix(&mut data, &q).unwrap().into_owned();
    let g = model.gravity_torques(&mut data, &q, &Vector3::new(0.0, 0.0, -9.81)).unwrap().to_vec();
    let mq: Vec<f64> = (0..7).map(|i| (0..7).map(|j| m[(i, j)] * qdd[j]).sum::<f64>()).collect();
    assert!(max_abs(&mq, &g.iter().map(|x| -x).collect::<Vec<_>>()) < 1e-10);
}

#[test]
fn bad_forward_dynamics_inputs_are_errors() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let z = [0.0; 7];
    assert_eq!(
        model.forward_dynamics(&mut data, &z, &z, &z[..3], &Environment::default()),
        Err(Error::SizeMismatch { what: "joint torques", expected: 7, got: 3 })
    );
    let mut tau = z;
    tau[2] = f64::NAN;
    assert!(model.forward_dynamics(&mut data, &z, &z, &tau, &Environment::default()).is_err());
}
