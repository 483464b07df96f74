//! so(3)/se(3) maps: exp∘log = id including near θ = 0 and θ = π, adjoint identities, no NaN.

use approx::assert_relative_eq;
use nalgebra::{Matrix3, Vector3};
use poe_core::Pose;
use poe_core::se3::{ad, ad_mul, ad_transpose_mul, exp6, hat6, log6, vee6};
use poe_core::so3::{exp3, exp3_axis_angle, hat, log3, rotation_angle, rotation_to_rpy, rpy_to_rotation, vee};
use proptest::prelude::*;

fn unit(x: f64, y: f64, z: f64) -> Vector3<f64> {
    let v = Vector3::new(x, y, z);
    if v.norm() < 1e-3 { Vector3::x() } else { v / v.norm() }
}

fn axis() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| unit(x, y, z))
}

/// Angles spread over [0, π] plus dedicated neighbourhoods of 0 and π, where log breaks.
fn angle() -> impl Strategy<Value = f64> {
    prop_oneof![
        0.0..std::f64::consts::PI,
        (0.0..1e-3f64),
        (-12.0..-4.0f64).prop_map(|e| 10f64.powf(e)),
        (-12.0..-2.0f64).prop_map(|e| std::f64::consts::PI - 10f64.powf(e)),
        Just(std::f64::consts::PI),
        Just(0.0),
    ]
}

fn pose() -> impl Strategy<Value = Pose> {
    (axis(), angle(), -2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64)
        .prop_map(|(a, t, x, y, z)| Pose::new(exp3_axis_angle(&a, t), Vector3::new(x, y, z)))
}

proptest! {
    #[test]
    fn exp3_of_log3_is_identity(a in axis(), t in angle()) {
        let r = exp3_axis_angle(&a, t);
        let w = log3(&r);
        prop_assert!(w.iter().all(|x| x.is_finite()));
        prop_assert!(w.norm() <= std::f64::consts::PI + 1e-12);
        let back = exp3(&w);
        prop_assert!((back - r).abs().max() < 1e-12, "angle {t}: {}", (back - r).abs().max());
        // Away from π the axis-angle is unique and must be recovered exactly.
        if t < std::f64::consts::PI - 1e-6 {
            prop_assert!((w - a * t).norm() < 1e-10 * (1.0 + t));
        }
    }

    #[test]
    fn exp6_of_log6_is_identity(t in pose()) {
        let s = log6(&t);
        prop_assert!(s.iter().all(|x| x.is_finite()));
        let back = exp6(&s, 1.0);
        prop_assert!((back.to_homogeneous() - t.to_homogeneous()).abs().max() < 1e-11);
    }

    #[test]
    fn log6_of_exp6_recovers_twist(a in axis(), th in 0.0..3.0f64, v in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)) {
        let s = nalgebra::Vector6::new(a.x, a.y, a.z, v.0, v.1, v.2);
        let t = exp6(&s, th);
        let back = log6(&t);
        prop_assert!((back - s * th).norm() < 1e-10);
    }

    #[test]
    fn adjoint_is_a_homomorphism(a in pose(), b in pose()) {
        let lhs = a.mul(&b).adjoint();
        let rhs = a.adjoint() * b.adjoint();
        prop_assert!((lhs - rhs).abs().max() < 1e-11);
        // Ad_{T⁻¹} = (Ad_T)⁻¹.
        let inv = a.inverse().adjoint() * a.adjoint();
        prop_assert!((inv - nalgebra::Matrix6::identity()).abs().max() < 1e-12);
    }

    #[test]
    fn twist_and_wrench_transforms_match_the_matrices(t in pose(), v in proptest::array::uniform6(-2.0..2.0f64)) {
        let v = nalgebra::Vector6::from_row_slice(&v);
        let ad_t = t.adjoint();
        prop_assert!((t.act_twist(&v) - ad_t * v).norm() < 1e-12);
        prop_assert!((t.inv_act_twist(&v) - t.inverse().adjoint() * v).norm() < 1e-12);
        prop_assert!((t.act_wrench(&v) - t.inverse().adjoint().transpose() * v).norm() < 1e-12);
        prop_assert!((t.inv_act_wrench(&v) - ad_t.transpose() * v).norm() < 1e-12);
        // Power is frame independent: Fᵀ V is the same seen from either frame.
        let f = nalgebra::Vector6::new(v[5], -v[1], v[3], v[0], v[2], -v[4]);
        prop_assert!((t.act_wrench(&f).dot(&t.act_twist(&v)) - f.dot(&v)).abs() < 1e-11);
    }

    #[test]
    fn ad_operations_match_the_matrix(v in proptest::array::uniform6(-2.0..2.0f64), x in proptest::array::uniform6(-2.0..2.0f64)) {
        let (v, x) = (nalgebra::Vector6::from_row_slice(&v), nalgebra::Vector6::from_row_slice(&x));
        prop_assert!((ad_mul(&v, &x) - ad(&v) * x).norm() < 1e-12);
        prop_assert!((ad_transpose_mul(&v, &x) - ad(&v).transpose() * x).norm() < 1e-12);
        // [V]·[X] − [X]·[V] = [ad_V X]: the Lie bracket.
        let bracket = hat6(&v) * hat6(&x) - hat6(&x) * hat6(&v);
        prop_assert!((vee6(&bracket) - ad_mul(&v, &x)).norm() < 1e-12);
    }

    #[test]
    fn rpy_round_trip(r in -3.1..3.1f64, p in -1.5..1.5f64, y in -3.1..3.1f64) {
        let m = rpy_to_rotation(r, p, y);
        let expected = exp3_axis_angle(&Vector3::z(), y) * exp3_axis_angle(&Vector3::y(), p) * exp3_axis_angle(&Vector3::x(), r);
        prop_assert!((m - expected).abs().max() < 1e-14);
        let (r2, p2, y2) = rotation_to_rpy(&m);
        prop_assert!((rpy_to_rotation(r2, p2, y2) - m).abs().max() < 1e-12);
    }
}

#[test]
fn log3_at_exactly_pi_about_each_axis() {
    // The branch where MR's MatrixLog3 and several ports return zero or NaN.
    for a in [Vector3::x(), Vector3::y(), Vector3::z(), unit(1.0, 1.0, 0.0), unit(-1.0, 2.0, 3.0)] {
        let r = exp3_axis_angle(&a, std::f64::consts::PI);
        let w = log3(&r);
        assert_relative_eq!(w.norm(), std::f64::consts::PI, epsilon = 1e-12);
        assert!((w / w.norm() - a).norm() < 1e-9 || (w / w.norm() + a).norm() < 1e-9);
        assert!((exp3(&w) - r).abs().max() < 1e-12);
    }
}

#[test]
fn log3_of_identity_and_hat_vee() {
    assert_eq!(log3(&Matrix3::identity()), Vector3::zeros());
    let w = Vector3::new(0.3, -1.2, 2.0);
    assert_eq!(vee(&hat(&w)), w);
    assert_eq!(hat(&w) * Vector3::new(1.0, 2.0, 3.0), w.cross(&Vector3::new(1.0, 2.0, 3.0)));
    assert_relative_eq!(rotation_angle(&exp3(&w)), w.norm(), epsilon = 1e-14);
}

#[test]
fn exp6_matches_the_matrix_exponential_series() {
    // An independent oracle: the truncated power series of the 4×4 matrix [S]θ.
    let s = nalgebra::Vector6::new(0.2, -0.5, 0.4, 1.0, -2.0, 0.5);
    let x = hat6(&s) * 1.3;
    let mut term = nalgebra::Matrix4::identity();
    let mut sum = nalgebra::Matrix4::identity();
    for k in 1..40 {
        term = term * x / k as f64;
        sum += term;
    }
    let t = exp6(&s, 1.3).to_homogeneous();
    assert!((t - sum).abs().max() < 1e-13);
}

#[test]
fn pose_from_matrix_checks_se3() {
    let good = exp6(&nalgebra::Vector6::new(0.1, 0.2, 0.3, 1.0, 2.0, 3.0), 1.0).to_homogeneous();
    assert!(Pose::try_from_matrix(&good, 1e-9).is_ok());
    let mut bad = good;
    bad[(0, 0)] += 0.01;
    assert!(Pose::try_from_matrix(&bad, 1e-9).is_err());
    let mut nan = good;
    nan[(1, 3)] = f64::NAN;
    assert!(Pose::try_from_matrix(&nan, 1e-9).is_err());
}
