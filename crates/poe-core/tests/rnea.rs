//! Inverse dynamics (RNEA) against independent oracles: moment arms of gravity, the power
//! balance dE/dt = θ̇ᵀτ, J_bᵀF_tip, and the published Sawyer holding torque.

mod common;
use common::{Rng, max_abs, random_chain, rel_err};
use nalgebra::{Matrix3, Vector3};
use poe_core::{Data, Environment, Joint, JointKind, Link, Model, Pose, Twist, robots};
use proptest::prelude::*;

/// τ_g,i = −Σ_{k ≥ i} m_k gᵀ ∂c_k/∂θ_i, where ∂c/∂θ_i = v_i + ω_i × c for the space Jacobian
/// column (ω_i, v_i): gravity torques from moment arms, without any Newton–Euler recursion.
fn gravity_by_moment_arms(model: &Model, q: &[f64], g: &Vector3<f64>) -> Vec<f64> {
    let mut data = Data::new(model);
    let n = model.dof();
    model.fk_all(&mut data, q).unwrap();
    let cgs: Vec<Vector3<f64>> = data.frame_poses()[..n].iter().map(|p| p.translation).collect();
    let js = model.jacobian_space(&mut data, q).unwrap().into_owned();
    (0..n)
        .map(|i| {
            let w = Vector3::new(js[(0, i)], js[(1, i)], js[(2, i)]);
            let v = Vector3::new(js[(3, i)], js[(4, i)], js[(5, i)]);
            -(i..n).map(|k| model.links()[k].mass * g.dot(&(v + w.cross(&cgs[k])))).sum::<f64>()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn gravity_torques_equal_moment_arms(seed in any::<u64>(), n in 1usize..=16) {
        let mut rng = Rng(seed);
        let model = random_chain(&mut rng, n, |i| i % 5 == 4);
        let mut data = Data::new(&model);
        let q = rng.vec(n, -3.0, 3.0);
        let g = Vector3::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0), -9.81);
        let tau = model.gravity_torques(&mut data, &q, &g).unwrap().to_vec();
        let expected = gravity_by_moment_arms(&model, &q, &g);
        prop_assert!(rel_err(&tau, &expected) < 1e-13, "{tau:?} vs {expected:?}");
        // RNEA with θ̇ = θ̈ = 0 is the gravity torque.
        let z = vec![0.0; n];
        let full = model.rnea(&mut data, &q, &z, &z, &Environment::gravity(g)).unwrap().to_vec();
        prop_assert!(rel_err(&full, &tau) < 1e-14);
    }

    #[test]
    fn power_balance_de_dt_equals_qd_tau(seed in any::<u64>(), n in 1usize..=10) {
        // Along θ(t) = θ + tθ̇ + ½t²θ̈ the mechanical energy (from CRBA and FK, not RNEA) changes
        // at the rate θ̇ᵀτ with τ = RNEA(θ, θ̇, θ̈) (no friction). Central difference, h = 1e-5:
        // error O(h²)·|E'''| ≈ 1e-9 relative.
        let mut rng = Rng(seed);
        let model = random_chain(&mut rng, n, |i| i % 3 == 1);
        let mut data = Data::new(&model);
        let q = rng.vec(n, -3.0, 3.0);
        let qd = rng.vec(n, -1.5, 1.5);
        let qdd = rng.vec(n, -2.0, 2.0);
        let g = Vector3::new(0.0, 0.0, -9.81);
        let tau = model.rnea(&mut data, &q, &qd, &qdd, &Environment::gravity(g)).unwrap().to_vec();
        let power: f64 = qd.iter().zip(&tau).map(|(a, b)| a * b).sum();
        let h = 1e-5;
        let mut energy_at = |t: f64| {
            let qt: Vec<f64> = (0..n).map(|i| q[i] + t * qd[i] + 0.5 * t * t * qdd[i]).collect();
            let vt: Vec<f64> = (0..n).map(|i| qd[i] + t * qdd[i]).collect();
            let (k, p) = model.energy(&mut data, &qt, &vt, &g).unwrap();
            k + p
        };
        let de = (energy_at(h) - energy_at(-h)) / (2.0 * h);
        prop_assert!((de - power).abs() < 1e-6 * (1.0 + power.abs()), "dE/dt {de} vs θ̇ᵀτ {power}");
    }

    #[test]
    fn tip_torques_are_jb_transpose_ftip(seed in any::<u64>(), n in 1usize..=12) {
        let mut rng = Rng(seed);
        let model = random_chain(&mut rng, n, |i| i == 0);
        let mut data = Data::new(&model);
        let q = rng.vec(n, -3.0, 3.0);
        let f = Twist::from_row_slice(&rng.vec(6, -10.0, 10.0));
        let tau = model.tip_torques(&mut data, &q, &f).unwrap().to_vec();
        let jb = model.jacobian_body(&mut data, &q).unwrap().into_owned();
        let expected: Vec<f64> = (0..n).map(|i| jb.column(i).dot(&f)).collect();
        prop_assert!(rel_err(&tau, &expected) < 1e-13);
        // And it superposes in the full RNEA.
        let qd = rng.vec(n, -1.0, 1.0);
        let qdd = rng.vec(n, -1.0, 1.0);
        let env = Environment { f_tip: f, ..Environment::default() };
        let with = model.rnea(&mut data, &q, &qd, &qdd, &env).unwrap().to_vec();
        let without = model.rnea(&mut data, &q, &qd, &qdd, &Environment::default()).unwrap().to_vec();
        let sum: Vec<f64> = without.iter().zip(&expected).map(|(a, b)| a + b).collect();
        prop_assert!(rel_err(&with, &sum) < 1e-13);
    }

    #[test]
    fn friction_adds_eta_qd(seed in any::<u64>()) {
        let mut rng = Rng(seed);
        let model = robots::sawyer();
        let mut data = Data::new(&model);
        let (q, qd, qdd) = (rng.vec(7, -3.0, 3.0), rng.vec(7, -1.0, 1.0), rng.vec(7, -1.0, 1.0));
        let base = model.rnea(&mut data, &q, &qd, &qdd, &Environment::default()).unwrap().to_vec();
        let env = Environment { friction: 0.05, ..Environment::default() };
        let fr = model.rnea(&mut data, &q, &qd, &qdd, &env).unwrap().to_vec();
        let expected: Vec<f64> = base.iter().zip(&qd).map(|(t, v)| t + 0.05 * v).collect();
        prop_assert!(max_abs(&fr, &expected) < 1e-12);
    }
}

#[test]
fn velocity_torques_are_the_bias_without_gravity() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut rng = Rng(7);
    let (q, qd) = (rng.vec(7, -3.0, 3.0), rng.vec(7, -1.0, 1.0));
    let c = model.velocity_torques(&mut data, &q, &qd).unwrap().to_vec();
    let h = model.bias(&mut data, &q, &qd, &Environment::default()).unwrap().to_vec();
    let g = model.gravity_torques(&mut data, &q, &Vector3::new(0.0, 0.0, -9.81)).unwrap().to_vec();
    let sum: Vec<f64> = c.iter().zip(&g).map(|(a, b)| a + b).collect();
    assert!(max_abs(&h, &sum) < 1e-12);
    // Quadratic in θ̇: c(2θ̇) = 4c(θ̇).
    let qd2: Vec<f64> = qd.iter().map(|x| 2.0 * x).collect();
    let c2 = model.velocity_torques(&mut data, &q, &qd2).unwrap().to_vec();
    assert!(max_abs(&c2, &c.iter().map(|x| 4.0 * x).collect::<Vec<_>>()) < 1e-11);
}

/// The official Sawyer arm's PoE numbers as reconciled in the reference notes (URDF-exact CG
/// positions, masses and inertias, S_i at 4 d.p.; these differ from the thesis's rounded ones).
pub fn reference_sawyer() -> Model {
    let s: [[f64; 6]; 7] = [
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, -0.317, 0.0, 0.081],
        [1.0, 0.0, 0.0, 0.0, 0.317, -0.1925],
        [0.0, 1.0, 0.0, -0.317, 0.0, 0.481],
        [1.0, 0.0, 0.0, 0.0, 0.317, -0.024],
        [0.0, 1.0, 0.0, -0.317, 0.0, 0.881],
        [1.0, 0.0, 0.0, 0.0, 0.317, -0.1603],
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
    let m = [5.3213, 4.505, 1.745, 2.5097, 1.1136, 1.5625, 0.3292];
    let joints: Vec<Joint> =
        s.iter().enumerate().map(|(i, x)| Joint::revolute(&format!("j{i}"), Twist::from_row_slice(x))).collect();
    // The holding torque depends only on masses and CG positions: identity CG rotations and a
    // nominal inertia suffice here.
    let links: Vec<Link> = (0..7)
        .map(|i| {
            Link::new(&format!("l{i}"), m[i], Pose::from_translation(Vector3::from(cg[i])), Matrix3::identity() * 0.01)
        })
        .collect();
    Model::new(&joints, &links, Pose::from_translation(Vector3::new(1.0155, 0.1603, 0.317))).unwrap()
}

#[test]
fn reference_sawyer_holding_torque_matches_the_published_value() {
    // τ(θ = 0, g = (0, 0, −9.81)) = (0, −39.1952, −6.1951, −11.6478, 2.1347, −0.7025, −0.0273) N·m.
    let model = reference_sawyer();
    let mut data = Data::new(&model);
    let z = [0.0; 7];
    let tau = model.rnea(&mut data, &z, &z, &z, &Environment::default()).unwrap().to_vec();
    let expected = [0.0, -39.1952, -6.1951, -11.6478, 2.1347, -0.7025, -0.0273];
    assert!(max_abs(&tau, &expected) < 1e-4, "{tau:?}");
}

#[test]
fn thesis_sawyer_holding_torque_is_close_to_the_reference() {
    // The thesis's rounded numbers (and its −10° j7 frame) move the torque by a few 0.01 N·m.
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let z = [0.0; 7];
    let tau = model.rnea(&mut data, &z, &z, &z, &Environment::default()).unwrap().to_vec();
    let reference = [0.0, -39.1952, -6.1951, -11.6478, 2.1347, -0.7025, -0.0273];
    assert!(max_abs(&tau, &reference) < 0.05, "{tau:?}");
    assert_eq!(tau[0], 0.0);
}

#[test]
fn prismatic_joint_holds_its_weight() {
    // One vertical prismatic joint lifting 3 kg: τ = m g plus m θ̈.
    let joint = Joint::prismatic("lift", Twist::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0));
    let link =
        Link::new("carriage", 3.0, Pose::from_translation(Vector3::new(0.1, 0.0, 0.0)), Matrix3::identity() * 0.01);
    let model = Model::new(&[joint], &[link], Pose::IDENTITY).unwrap();
    assert_eq!(model.joints()[0].kind, JointKind::Prismatic);
    let mut data = Data::new(&model);
    let tau = model.rnea(&mut data, &[0.4], &[0.7], &[2.0], &Environment::default()).unwrap()[0];
    assert!((tau - 3.0 * (9.81 + 2.0)).abs() < 1e-12);
}

#[test]
fn bad_dynamics_inputs_are_errors() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let z = [0.0; 7];
    assert!(model.rnea(&mut data, &z, &z[..6], &z, &Environment::default()).is_err());
    let env = Environment { gravity: Vector3::new(0.0, f64::NAN, 0.0), ..Environment::default() };
    assert!(model.rnea(&mut data, &z, &z, &z, &env).is_err());
    let env = Environment { friction: f64::INFINITY, ..Environment::default() };
    assert!(model.bias(&mut data, &z, &z, &env).is_err());
}
