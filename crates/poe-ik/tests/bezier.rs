//! Bézier curves: evaluation, hodographs, degree elevation, arc length, control-polygon bounds,
//! least-squares fitting (Pastva 1998, §3.2.4) and MAAPE (Eq. 3.20).

use approx::assert_relative_eq;
use poe_ik::path::bezier::ARC_LENGTH_REL_TOL;
use poe_ik::path::bezier::Bezier;
use poe_ik::path::bezier::BezierError;
use poe_ik::path::bezier::FIT_MAX_CONDITION;
use poe_ik::path::bezier::bernstein_into;
use poe_ik::path::bezier::maape;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::joint_line;
use poe_ik::path::time_scaling::sample_times;
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// Reference: de Casteljau's algorithm, repeated linear interpolation of the control polygon.
fn de_casteljau(b: &Bezier, u: f64) -> Vec<f64> {
    let mut pts: Vec<Vec<f64>> = b.control_points().map(|p| p.to_vec()).collect();
    let n = b.order();
    for r in 1..=n {
        for i in 0..=n - r {
            for j in 0..b.dim() {
                pts[i][j] = (1.0 - u) * pts[i][j] + u * pts[i + 1][j];
            }
        }
    }
    pts.swap_remove(0)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn curve3() -> Bezier {
    Bezier::from_points3(&[[0.0, 0.0, 0.0], [1.0, 2.0, -1.0], [3.0, 2.5, 0.5], [4.0, -1.0, 2.0], [5.0, 0.5, 1.0]])
        .unwrap()
}

#[test]
fn construction_and_accessors() {
    let b = curve3();
    assert_eq!(b.order(), 4);
    assert_eq!(b.dim(), 3);
    assert_eq!(b.control_point(1), &[1.0, 2.0, -1.0]);
    assert_eq!(b.control_points().len(), 5);
    assert_eq!(b.as_flat().len(), 15);
    let v: Vec<Vec<f64>> = vec![vec![1.0], vec![2.0]];
    let c = Bezier::new(&v).unwrap();
    assert_eq!((c.order(), c.dim()), (1, 1));
    assert_eq!(Bezier::from_flat(1, vec![1.0, 2.0]).unwrap(), c);
    assert_eq!(
        Bezier::from_flat(2, vec![1.0, 2.0, 3.0, 4.0]).unwrap(),
        Bezier::new(&[[1.0, 2.0], [3.0, 4.0]]).unwrap()
    );
}

#[test]
#[should_panic(expected = "control point 5 does not exist")]
fn control_point_out_of_range_panics() {
    let _ = curve3().control_point(5);
}

#[test]
fn construction_errors() {
    let empty: [[f64; 3]; 0] = [];
    assert_eq!(Bezier::from_points3(&empty), Err(BezierError::Empty { what: "control points" }));
    let zero: [[f64; 0]; 2] = [[], []];
    assert_eq!(Bezier::new(&zero), Err(BezierError::ZeroDimension { what: "control points" }));
    let ragged = vec![vec![0.0, 1.0], vec![1.0]];
    assert_eq!(
        Bezier::new(&ragged),
        Err(BezierError::DimensionMismatch { what: "control points", index: 1, expected: 2, got: 1 })
    );
    assert!(matches!(
        Bezier::from_points3(&[[0.0; 3], [0.0, f64::NAN, 0.0]]),
        Err(BezierError::NonFinite { index: 1, .. })
    ));
    assert!(matches!(Bezier::from_points3(&[[f64::INFINITY, 0.0, 0.0]]), Err(BezierError::NonFinite { index: 0, .. })));
    assert_eq!(Bezier::from_flat(2, vec![1.0, 2.0, 3.0]), Err(BezierError::NotMultipleOfDim { len: 3, dim: 2 }));
    assert_eq!(Bezier::from_flat(0, vec![1.0]), Err(BezierError::ZeroDimension { what: "control points" }));
    assert_eq!(Bezier::from_flat(1, vec![]), Err(BezierError::Empty { what: "control points" }));
    let msg = Bezier::new(&ragged).unwrap_err().to_string();
    assert_eq!(msg, "control points[1] has 1 coordinates, expected 2 (the dimension of control points[0])");
}

#[test]
fn endpoints_are_interpolated_exactly() {
    let b = curve3();
    assert_eq!(b.eval(0.0), b.control_point(0));
    assert_eq!(b.eval(1.0), b.control_point(4));
    // u is clamped, not extrapolated.
    assert_eq!(b.eval(-0.5), b.control_point(0));
    assert_eq!(b.eval(1.5), b.control_point(4));
    assert!(b.eval(f64::NAN).iter().all(|x| x.is_nan()));
    let c = Bezier::from_flat(2, vec![3.0, 4.0]).unwrap(); // order 0
    assert_eq!(c.eval(0.3), vec![3.0, 4.0]);
    assert!(c.eval(f64::NAN).iter().all(|x| x.is_nan()));
}

#[test]
fn eval_matches_de_casteljau() {
    let b = curve3();
    for k in 0..=1000 {
        let u = k as f64 / 1000.0;
        let d = max_abs_diff(&b.eval(u), &de_casteljau(&b, u));
        assert!(d < 1e-14, "u = {u}: {d}");
    }
    // High orders: no overflow of binomial coefficients, no loss of accuracy.
    for n in [20_usize, 60, 200] {
        let pts: Vec<[f64; 2]> = (0..=n).map(|i| [(i as f64 * 0.7).sin(), (i as f64 * 1.3).cos() * 2.0]).collect();
        let b = Bezier::new(&pts).unwrap();
        for k in 0..=200 {
            let u = k as f64 / 200.0;
            let d = max_abs_diff(&b.eval(u), &de_casteljau(&b, u));
            // Both are O(n ε) stable; 200·ε·max|P| ≈ 1e-13.
            assert!(d < 2e-13, "order {n}, u = {u}: {d}");
        }
    }
}

#[test]
fn eval_into_checks_size_and_matches_eval() {
    let b = curve3();
    let mut out = [0.0; 3];
    b.eval_into(0.37, &mut out).unwrap();
    assert_eq!(out.to_vec(), b.eval(0.37));
    let mut short = [0.0; 2];
    assert_eq!(
        b.eval_into(0.5, &mut short),
        Err(BezierError::LengthMismatch { what: "output point", expected: 3, got: 2 })
    );
}

#[test]
fn bernstein_basis_is_a_partition_of_unity() {
    let mut b = [0.0; 8];
    for k in 0..=100 {
        let u = k as f64 / 100.0;
        bernstein_into(u, &mut b);
        assert!(b.iter().all(|&x| x >= 0.0));
        assert_relative_eq!(b.iter().sum::<f64>(), 1.0, epsilon = 1e-15);
        // b₃,₇(u) = 35 u³ (1 − u)⁴
        assert_relative_eq!(b[3], 35.0 * u.powi(3) * (1.0 - u).powi(4), epsilon = 1e-15);
    }
}

#[test]
fn end_derivatives_are_scaled_end_segments() {
    let b = curve3();
    let n = b.order() as f64;
    let p = |i: usize| b.control_point(i).to_vec();
    let d0: Vec<f64> = (0..3).map(|j| n * (p(1)[j] - p(0)[j])).collect();
    let d1: Vec<f64> = (0..3).map(|j| n * (p(4)[j] - p(3)[j])).collect();
    assert_eq!(b.eval_derivative(0.0, 1), d0);
    assert_eq!(b.eval_derivative(1.0, 1), d1);
    let h = b.derivative();
    assert_eq!(h.order(), 3);
    assert_eq!(h.control_point(0), d0.as_slice());
    // Second derivative at 0: n(n−1)(P₂ − 2P₁ + P₀).
    let dd0: Vec<f64> = (0..3).map(|j| n * (n - 1.0) * (p(2)[j] - 2.0 * p(1)[j] + p(0)[j])).collect();
    assert!(max_abs_diff(&b.eval_derivative(0.0, 2), &dd0) < 1e-14);
}

#[test]
fn derivatives_of_low_orders() {
    let c = Bezier::from_flat(2, vec![3.0, 4.0]).unwrap();
    assert_eq!(c.derivative(), Bezier::from_flat(2, vec![0.0, 0.0]).unwrap());
    let b = curve3();
    assert_eq!(b.nth_derivative(0), b);
    assert_eq!(b.nth_derivative(4).order(), 0);
    assert_eq!(b.nth_derivative(5), Bezier::from_flat(3, vec![0.0; 3]).unwrap());
    assert_eq!(b.nth_derivative(usize::MAX), Bezier::from_flat(3, vec![0.0; 3]).unwrap());
    assert_eq!(b.eval_derivative(0.3, 9), vec![0.0; 3]);
    // The 4th derivative of an order-4 curve is constant: 4!·Δ⁴P₀.
    let p = |i: usize| b.control_point(i)[0];
    let d4 = 24.0 * (p(4) - 4.0 * p(3) + 6.0 * p(2) - 4.0 * p(1) + p(0));
    assert_relative_eq!(b.eval_derivative(0.8, 4)[0], d4, epsilon = 1e-12);
}

/// Central differences in u with h = 1e-5 (first) and 1e-4 (second derivative): truncation
/// h²/6·|B‴| ≲ 1e-8 and h²/12·|B⁗| ≲ 1e-6 for these O(10) coefficient curves, rounding ε/h and
/// 4ε/h² ≲ 1e-7.
#[test]
fn derivatives_match_finite_differences() {
    let b = curve3();
    for k in 1..100 {
        let u = k as f64 / 100.0;
        let h = 1e-5;
        let (m, p) = (b.eval(u - h), b.eval(u + h));
        let fd: Vec<f64> = (0..3).map(|j| (p[j] - m[j]) / (2.0 * h)).collect();
        let d = max_abs_diff(&fd, &b.eval_derivative(u, 1));
        assert!(d < 1e-7, "B′ at u = {u}: {d}");
        let h = 1e-4;
        let (m, x, p) = (b.eval(u - h), b.eval(u), b.eval(u + h));
        let fd2: Vec<f64> = (0..3).map(|j| (p[j] - 2.0 * x[j] + m[j]) / (h * h)).collect();
        let d = max_abs_diff(&fd2, &b.eval_derivative(u, 2));
        assert!(d < 1e-5, "B″ at u = {u}: {d}");
        let h = 1e-5;
        let (m, p) = (b.eval_derivative(u - h, 2), b.eval_derivative(u + h, 2));
        let fd3: Vec<f64> = (0..3).map(|j| (p[j] - m[j]) / (2.0 * h)).collect();
        assert!(max_abs_diff(&fd3, &b.eval_derivative(u, 3)) < 1e-6, "B‴ at u = {u}");
    }
}

#[test]
fn degree_elevation_preserves_the_curve() {
    let b = curve3();
    let mut e = b.clone();
    for step in 1..=6 {
        e = e.elevate();
        assert_eq!(e.order(), b.order() + step);
        assert_eq!(e.control_point(0), b.control_point(0));
        assert_eq!(e.control_point(e.order()), b.control_point(b.order()));
        for k in 0..=200 {
            let u = k as f64 / 200.0;
            assert!(max_abs_diff(&e.eval(u), &b.eval(u)) < 1e-13, "elevated {step}× at u = {u}");
            assert!(max_abs_diff(&e.eval_derivative(u, 1), &b.eval_derivative(u, 1)) < 1e-12);
            assert!(max_abs_diff(&e.eval_derivative(u, 2), &b.eval_derivative(u, 2)) < 1e-11);
        }
        // Elevation shortens (or keeps) the control polygon: corner cutting.
        assert!(e.control_polygon_length() <= b.control_polygon_length() + 1e-12);
    }
    // Order 0 elevates to a constant line.
    let c = Bezier::from_flat(1, vec![2.5]).unwrap().elevate();
    assert_eq!(c.as_flat(), &[2.5, 2.5]);
}

#[test]
fn arc_length_of_straight_lines_is_the_chord() {
    // Evenly spaced collinear points: B(u) = P₀ + u(P₃ − P₀).
    let b = Bezier::from_points3(&[[0.0, 0.0, 0.0], [1.0, 2.0, 2.0], [2.0, 4.0, 4.0], [3.0, 6.0, 6.0]]).unwrap();
    assert_relative_eq!(b.arc_length(), 9.0, max_relative = 1e-14);
    // Unevenly spaced but monotone along the line: still the chord (speed varies, path doesn't).
    let b = Bezier::from_points3(&[[1.0, 1.0, 1.0], [1.1, 1.2, 1.3], [3.0, 5.0, 7.0], [4.0, 7.0, 10.0]]).unwrap();
    let chord = (9.0_f64 + 36.0 + 81.0).sqrt();
    assert_relative_eq!(b.arc_length(), chord, max_relative = 1e-10);
    // A single point, and coincident points.
    assert_eq!(Bezier::from_points3(&[[1.0, 2.0, 3.0]]).unwrap().arc_length(), 0.0);
    assert_eq!(Bezier::from_points3(&[[1.0, 2.0, 3.0]; 4]).unwrap().arc_length(), 0.0);
}

#[test]
fn arc_length_of_a_parabola_closed_form() {
    // B(u) = (u, u²): ∫₀¹ √(1 + 4u²) du = √5/2 + asinh(2)/4.
    let b = Bezier::new(&[[0.0, 0.0], [0.5, 0.0], [1.0, 1.0]]).unwrap();
    let exact = 5.0_f64.sqrt() / 2.0 + 2.0_f64.asinh() / 4.0;
    assert_relative_eq!(b.arc_length(), exact, max_relative = ARC_LENGTH_REL_TOL);
}

#[test]
fn arc_length_through_a_cusp() {
    // 1-D B(u) = 2u − 2.2u² turns back at u = 1/2.2 (B′ = 0, a kink in |B′|):
    // L = 2·B(u*) − B(1) = 2·(1/2.2) + 0.2.
    let b = Bezier::from_flat(1, vec![0.0, 1.0, -0.2]).unwrap();
    assert_relative_eq!(b.arc_length(), 2.0 / 2.2 + 0.2, max_relative = ARC_LENGTH_REL_TOL);
    // A planar cusp: control polygon crossing itself, B′(1/2) = 0 exactly.
    let b = Bezier::new(&[[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]]).unwrap();
    let reference = polyline_length(&b, 2_000_000);
    assert_relative_eq!(b.arc_length(), reference, max_relative = 1e-9);
}

/// Length of the inscribed polyline with `segments` chords: it underestimates by
/// ≈ L·κ²h²/24 (h the chord length), ≲ 1e-12 relative for these curves at 10⁶ segments.
fn polyline_length(b: &Bezier, segments: usize) -> f64 {
    let mut prev = b.eval(0.0);
    let mut sum = 0.0;
    let mut cur = vec![0.0; b.dim()];
    for k in 1..=segments {
        b.eval_into(k as f64 / segments as f64, &mut cur).unwrap();
        sum += prev.iter().zip(&cur).map(|(a, c)| (c - a) * (c - a)).sum::<f64>().sqrt();
        prev.copy_from_slice(&cur);
    }
    sum
}

#[test]
fn arc_length_of_a_quarter_circle_approximation() {
    // The standard cubic quarter circle of radius r: handles at k·r, k = 4(√2 − 1)/3.
    let r = 2.0;
    let k = 4.0 * (2.0_f64.sqrt() - 1.0) / 3.0;
    let b = Bezier::from_points3(&[[r, 0.0, 0.5], [r, k * r, 0.5], [k * r, r, 0.5], [0.0, r, 0.5]]).unwrap();
    let reference = polyline_length(&b, 1_000_000);
    let l = b.arc_length();
    assert_relative_eq!(l, reference, max_relative = 1e-10);
    // Within 3e-4 of the true quarter circle πr/2 (the approximation's radial error is 2.7e-4).
    assert_relative_eq!(l, std::f64::consts::PI * r / 2.0, max_relative = 3e-4);
    assert!(l < b.control_polygon_length());
    // A looser tolerance still lands close; absurd tolerances fall back to the default.
    assert_relative_eq!(b.arc_length_with_tol(1e-6), reference, max_relative = 1e-6);
    assert_relative_eq!(b.arc_length_with_tol(-1.0), l, max_relative = 1e-12);
    assert_relative_eq!(b.arc_length_with_tol(0.0), l, max_relative = 1e-12);
    assert_relative_eq!(b.arc_length_with_tol(1e-30), l, max_relative = 1e-10);
}

#[test]
fn control_polygon_length_and_box() {
    let b = Bezier::new(&[[0.0, 0.0], [3.0, 4.0], [3.0, 0.0]]).unwrap();
    assert_eq!(b.control_polygon_length(), 9.0);
    assert_eq!(b.bounding_box(), (vec![0.0, 0.0], vec![3.0, 4.0]));
    let c = Bezier::from_flat(2, vec![1.0, -1.0]).unwrap();
    assert_eq!(c.control_polygon_length(), 0.0);
    assert_eq!(c.bounding_box(), (vec![1.0, -1.0], vec![1.0, -1.0]));
}

fn curve_strategy() -> impl Strategy<Value = Bezier> {
    (1_usize..=3, 1_usize..=9).prop_flat_map(|(dim, points)| {
        prop::collection::vec(-10.0..10.0_f64, dim * points).prop_map(move |v| Bezier::from_flat(dim, v).unwrap())
    })
}

proptest! {
    /// Convex hull property: B([0, 1]) lies inside the control points' bounding box. The
    /// evaluation is a chain of convex combinations, so only rounding (≲ 1e-14 here) can leak.
    #[test]
    fn curve_inside_control_box(b in curve_strategy(), u in 0.0..=1.0_f64) {
        let (lo, hi) = b.bounding_box();
        let x = b.eval(u);
        for j in 0..b.dim() {
            prop_assert!(x[j] >= lo[j] - 1e-12 && x[j] <= hi[j] + 1e-12, "coordinate {} = {} outside [{}, {}]", j, x[j], lo[j], hi[j]);
        }
    }

    #[test]
    fn eval_agrees_with_de_casteljau(b in curve_strategy(), u in 0.0..=1.0_f64) {
        prop_assert!(max_abs_diff(&b.eval(u), &de_casteljau(&b, u)) < 1e-12);
    }

    /// chord ≤ arc length ≤ control polygon length.
    #[test]
    fn arc_length_bounds(b in curve_strategy()) {
        let chord = b.eval(0.0).iter().zip(b.eval(1.0)).map(|(a, c)| (c - a) * (c - a)).sum::<f64>().sqrt();
        let l = b.arc_length();
        prop_assert!(l >= chord * (1.0 - 1e-10) - 1e-12, "L = {} < chord {}", l, chord);
        prop_assert!(l <= b.control_polygon_length() * (1.0 + 1e-10) + 1e-12);
    }

    #[test]
    fn elevation_is_exact(b in curve_strategy(), u in 0.0..=1.0_f64) {
        prop_assert!(max_abs_diff(&b.elevate().eval(u), &b.eval(u)) < 1e-12);
    }

    /// A curve's own samples are fitted back to the curve (and, one order up, to its elevation).
    #[test]
    fn fit_recovers_random_curves(b in curve_strategy()) {
        let n = b.order();
        let params: Vec<f64> = (0..=3 * n + 4).map(|k| k as f64 / (3 * n + 4) as f64).collect();
        let samples: Vec<Vec<f64>> = params.iter().map(|&u| b.eval(u)).collect();
        let f = Bezier::fit(&params, &samples, n).unwrap();
        prop_assert!(max_abs_diff(f.as_flat(), b.as_flat()) < 1e-9);
        let g = Bezier::fit(&params, &samples, n + 1).unwrap();
        prop_assert!(max_abs_diff(g.as_flat(), b.elevate().as_flat()) < 1e-9);
    }

    #[test]
    fn maape_is_in_range(a in prop::collection::vec(-5.0..5.0_f64, 1..50), noise in -3.0..3.0_f64) {
        let b: Vec<f64> = a.iter().enumerate().map(|(k, x)| x + noise * (k as f64).sin()).collect();
        let m = maape(&a, &b).unwrap();
        prop_assert!((0.0..=FRAC_PI_2).contains(&m));
    }
}

#[test]
fn fit_recovers_a_polynomial_exactly() {
    // θ(u) = 1 + 2u − 3u² + 0.5u³ (degree 3), fitted with orders 3, 4, 5 at uniform and
    // non-uniform parameters. Least squares on exact data is exact up to rounding.
    let theta = |u: f64| 1.0 + u * (2.0 + u * (-3.0 + 0.5 * u));
    let dtheta = |u: f64| 2.0 + u * (-6.0 + 1.5 * u);
    let ddtheta = |u: f64| -6.0 + 3.0 * u;
    let uniform: Vec<f64> = (0..=40).map(|k| k as f64 / 40.0).collect();
    let squared: Vec<f64> = uniform.iter().map(|u| u * u).collect();
    for params in [&uniform, &squared] {
        let samples: Vec<[f64; 1]> = params.iter().map(|&u| [theta(u)]).collect();
        for order in 3..=5 {
            let b = Bezier::fit(params, &samples, order).unwrap();
            assert_eq!((b.order(), b.dim()), (order, 1));
            for k in 0..=100 {
                let u = k as f64 / 100.0;
                assert!((b.eval(u)[0] - theta(u)).abs() < 1e-10, "order {order}, u = {u}");
                assert!((b.eval_derivative(u, 1)[0] - dtheta(u)).abs() < 1e-10, "θ′, order {order}, u = {u}");
                assert!((b.eval_derivative(u, 2)[0] - ddtheta(u)).abs() < 1e-9, "θ″, order {order}, u = {u}");
            }
        }
        // Order 3: the control values themselves (monomial → Bernstein): 1, 5/3, 4/3, 0.5.
        let b = Bezier::fit(params, &samples, 3).unwrap();
        for (got, want) in b.as_flat().iter().zip([1.0, 5.0 / 3.0, 4.0 / 3.0, 0.5]) {
            assert!((got - want).abs() < 1e-11, "{got} vs {want}");
        }
    }
}

#[test]
fn fit_recovers_a_3d_curve_and_its_derivatives() {
    let b = curve3();
    let params: Vec<f64> = (0..=30).map(|k| (k as f64 / 30.0).powf(1.5)).collect();
    let samples: Vec<Vec<f64>> = params.iter().map(|&u| b.eval(u)).collect();
    let f = Bezier::fit(&params, &samples, 4).unwrap();
    assert!(max_abs_diff(f.as_flat(), b.as_flat()) < 1e-10);
    let f7 = Bezier::fit(&params, &samples, 7).unwrap();
    for k in 0..=50 {
        let u = k as f64 / 50.0;
        assert!(max_abs_diff(&f7.eval(u), &b.eval(u)) < 1e-10);
        assert!(max_abs_diff(&f7.eval_derivative(u, 1), &b.eval_derivative(u, 1)) < 1e-9);
        assert!(max_abs_diff(&f7.eval_derivative(u, 2), &b.eval_derivative(u, 2)) < 1e-8);
    }
}

#[test]
fn fit_uniform_matches_fit() {
    let b = curve3();
    let n = 21;
    let samples: Vec<Vec<f64>> = (0..n).map(|k| b.eval(k as f64 / (n - 1) as f64)).collect();
    let params: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
    assert_eq!(Bezier::fit_uniform(&samples, 4).unwrap(), Bezier::fit(&params, &samples, 4).unwrap());
    // One sample fits an order-0 curve.
    assert_eq!(Bezier::fit_uniform(&[[2.0, 3.0]], 0).unwrap(), Bezier::new(&[[2.0, 3.0]]).unwrap());
}

/// The least-squares residual cannot grow with the order (each order's space contains the
/// previous one's), the shape of the dissertation's Fig. 3.7; here on a non-polynomial sin.
#[test]
fn fit_residual_decreases_with_order() {
    let t = sample_times(10.0, 0.01).unwrap();
    let samples: Vec<[f64; 1]> = t.iter().map(|&t| [0.3 * (0.5 * t).sin() + 0.1 * t]).collect();
    let mut prev = f64::INFINITY;
    let mut prev_maape = f64::INFINITY;
    for order in 1..=9 {
        let b = Bezier::fit_uniform(&samples, order).unwrap();
        let fitted: Vec<f64> = t.iter().map(|&t| b.eval(t / 10.0)[0]).collect();
        let sse: f64 = fitted.iter().zip(&samples).map(|(f, s)| (f - s[0]).powi(2)).sum();
        assert!(sse <= prev * (1.0 + 1e-9) + 1e-24, "order {order}: {sse} > {prev}");
        prev = sse;
        // MAAPE over t₁ … t_N (Eq. 3.20–3.21: k = 1 … N, leaving out t₀ where θ = 0).
        let actual: Vec<f64> = samples[1..].iter().map(|s| s[0]).collect();
        let m = maape(&actual, &fitted[1..]).unwrap();
        if order >= 3 {
            assert!(m < prev_maape * 1.5, "order {order}: MAAPE {m} after {prev_maape}");
        }
        prev_maape = m;
    }
    assert!(prev < 1e-8, "order 9 should fit a smooth function closely: SSE {prev}");
    assert!(prev_maape < 1e-4, "MAAPE at order 9: {prev_maape}");
}

/// §3.2.4 end to end: a quintic-scaled joint line θ(t) = θ₀ + Δθ·s(t) is a degree-5 polynomial in
/// u = t/t_f, so an order-5 fit of its samples gives θ̇ and θ̈ (through the chain rule) equal to
/// Eq. 3.11–3.12's.
#[test]
fn fitted_joint_trajectory_gives_exact_rates() {
    let (tf, dt) = (10.0, 0.01);
    let (start, end) = ([0.0], [1.2]);
    let t = sample_times(tf, dt).unwrap();
    let exact: Vec<_> =
        t.iter().map(|&t| joint_line(&start, &end, &TimeScaling::Quintic.eval(t, tf)).unwrap()).collect();
    let samples: Vec<Vec<f64>> = exact.iter().map(|(q, _, _)| q.clone()).collect();
    let b = Bezier::fit_uniform(&samples, 5).unwrap();
    for (k, &tk) in t.iter().enumerate().step_by(7) {
        let (q, qd, qdd) = b.time_derivatives(tk / tf, tf);
        assert!((q[0] - exact[k].0[0]).abs() < 1e-10, "θ at t = {tk}");
        assert!((qd[0] - exact[k].1[0]).abs() < 1e-10, "θ̇ at t = {tk}: {} vs {}", qd[0], exact[k].1[0]);
        assert!((qdd[0] - exact[k].2[0]).abs() < 1e-10, "θ̈ at t = {tk}: {} vs {}", qdd[0], exact[k].2[0]);
    }
    // Rest to rest: the fitted velocity and acceleration vanish at both ends.
    for u in [0.0, 1.0] {
        let (_, qd, qdd) = b.time_derivatives(u, tf);
        assert!(qd[0].abs() < 1e-10 && qdd[0].abs() < 1e-10);
    }
    // A cubic fit is visibly worse (the MAAPE of Eq. 3.20 grows), a quintic one is exact.
    let actual: Vec<f64> = samples[1..].iter().map(|q| q[0]).collect();
    let fitted = |b: &Bezier| -> Vec<f64> { t[1..].iter().map(|&t| b.eval(t / tf)[0]).collect() };
    let m5 = maape(&actual, &fitted(&b)).unwrap();
    let m3 = maape(&actual, &fitted(&Bezier::fit_uniform(&samples, 3).unwrap())).unwrap();
    assert!(m5 < 1e-9, "{m5}");
    assert!(m3 > 1e-3, "{m3}");
}

#[test]
fn time_derivatives_chain_rule() {
    let b = Bezier::from_flat(1, vec![0.0, 0.0, 1.0]).unwrap();
    let (q, qd, qdd) = b.time_derivatives(0.5, 2.0);
    assert_eq!((q[0], qd[0], qdd[0]), (0.25, 0.5, 0.5));
    let c = curve3();
    let (q, qd, qdd) = c.time_derivatives(0.3, 4.0);
    assert_eq!(q, c.eval(0.3));
    assert!(max_abs_diff(&qd, &c.eval_derivative(0.3, 1).iter().map(|x| x / 4.0).collect::<Vec<_>>()) < 1e-15);
    assert!(max_abs_diff(&qdd, &c.eval_derivative(0.3, 2).iter().map(|x| x / 16.0).collect::<Vec<_>>()) < 1e-15);
}

#[test]
fn fit_errors() {
    let s3: Vec<[f64; 1]> = vec![[0.0], [1.0], [2.0]];
    let p3 = [0.0, 0.5, 1.0];
    let none: [[f64; 1]; 0] = [];
    assert_eq!(Bezier::fit(&[], &none, 1), Err(BezierError::Empty { what: "samples" }));
    assert_eq!(Bezier::fit_uniform(&none, 0), Err(BezierError::Empty { what: "samples" }));
    assert_eq!(
        Bezier::fit(&[0.0, 1.0], &s3, 1),
        Err(BezierError::LengthMismatch { what: "parameters", expected: 3, got: 2 })
    );
    assert_eq!(Bezier::fit(&p3, &s3, 3), Err(BezierError::TooFewSamples { order: 3, samples: 3 }));
    assert_eq!(
        Bezier::fit(&p3, &s3, 3).unwrap_err().to_string(),
        "an order-3 fit needs at least 4 samples (one per control point), got 3"
    );
    assert_eq!(Bezier::fit(&p3, &s3, usize::MAX), Err(BezierError::TooFewSamples { order: usize::MAX, samples: 3 }));
    assert!(Bezier::fit(&p3, &s3, 2).is_ok());
    assert_eq!(Bezier::fit(&[0.0, 1.5, 1.0], &s3, 1), Err(BezierError::ParameterOutOfRange { index: 1, value: 1.5 }));
    assert_eq!(
        Bezier::fit(&[-1e-9, 0.5, 1.0], &s3, 1),
        Err(BezierError::ParameterOutOfRange { index: 0, value: -1e-9 })
    );
    assert!(matches!(Bezier::fit(&[0.0, f64::NAN, 1.0], &s3, 1), Err(BezierError::NonFinite { index: 1, .. })));
    assert!(matches!(
        Bezier::fit(&p3, &[[0.0], [f64::INFINITY], [1.0]], 1),
        Err(BezierError::NonFinite { what: "samples", index: 1, .. })
    ));
    let ragged = vec![vec![0.0, 1.0], vec![1.0], vec![2.0, 0.0]];
    assert!(matches!(Bezier::fit(&p3, &ragged, 1), Err(BezierError::DimensionMismatch { index: 1, .. })));
    // Singular: all samples at one parameter cannot determine a line, nor two parameters a parabola.
    let e = Bezier::fit(&[0.5, 0.5, 0.5], &s3, 1).unwrap_err();
    assert!(matches!(e, BezierError::Singular { order: 1, max, .. } if max == FIT_MAX_CONDITION), "{e:?}");
    assert!(e.to_string().contains("singular"));
    let e = Bezier::fit(&[0.0, 1.0, 1.0, 0.0], &[[0.0], [1.0], [1.0], [0.0]], 2).unwrap_err();
    assert!(matches!(e, BezierError::Singular { order: 2, .. }), "{e:?}");
}

#[test]
fn maape_by_hand() {
    // Terms: |1 − 1.1|/1 = 0.1, |2 − 1.8|/2 = 0.1, 0, |−1 − (−1.5)|/1 = 0.5.
    let m = maape(&[1.0, 2.0, 4.0, -1.0], &[1.1, 1.8, 4.0, -1.5]).unwrap();
    let want = (2.0 * 0.1_f64.atan() + 0.5_f64.atan()) / 4.0;
    assert_relative_eq!(m, want, max_relative = 1e-12);
    assert_relative_eq!(m, 0.165_746_2, epsilon = 1e-7); // (2·0.0996687 + 0.4636476)/4
    // A 100 % error on every sample: arctan(1) = π/4.
    assert_relative_eq!(maape(&[1.0, -2.0], &[2.0, -4.0]).unwrap(), FRAC_PI_4, max_relative = 1e-15);
    assert_relative_eq!(maape(&[1.0, -2.0], &[0.0, 0.0]).unwrap(), FRAC_PI_4, max_relative = 1e-15);
}

#[test]
fn maape_identical_inputs_is_zero() {
    let a = [0.0, 1e-300, -3.0, 7.5, 0.0];
    assert_eq!(maape(&a, &a).unwrap(), 0.0);
}

#[test]
fn maape_with_zero_actual_values() {
    // arctan(|x/0|) = π/2 for x ≠ 0 and 0/0 counts as no error.
    assert_eq!(maape(&[0.0], &[1e-12]).unwrap(), FRAC_PI_2);
    assert_eq!(maape(&[0.0], &[0.0]).unwrap(), 0.0);
    assert_relative_eq!(maape(&[0.0, 0.0], &[0.0, -2.0]).unwrap(), FRAC_PI_4, max_relative = 1e-15);
    // Bounded by π/2 even for huge relative errors (MAPE would be unbounded).
    assert_eq!(maape(&[0.0; 7], &[1.0; 7]).unwrap(), FRAC_PI_2);
    let m = maape(&[1e-300, 1e-300, 1e-300], &[1e10, 1e10, 1e10]).unwrap();
    assert!(m <= FRAC_PI_2 && m > FRAC_PI_2 - 1e-15, "{m}");
}

#[test]
fn maape_errors() {
    assert_eq!(maape(&[], &[]), Err(BezierError::Empty { what: "actual values" }));
    assert_eq!(
        maape(&[1.0, 2.0], &[1.0]),
        Err(BezierError::LengthMismatch { what: "approximate values", expected: 2, got: 1 })
    );
    assert!(matches!(maape(&[1.0, f64::NAN], &[1.0, 1.0]), Err(BezierError::NonFinite { index: 1, .. })));
    assert!(matches!(
        maape(&[1.0, 1.0], &[f64::INFINITY, 1.0]),
        Err(BezierError::NonFinite { what: "approximate values", index: 0, .. })
    ));
}

/// The doc examples of bezier.rs, run here too.
#[test]
fn doc_examples() {
    let b = Bezier::from_points3(&[[0.0, 0.0, 0.0], [1.0, 2.0, 0.0], [2.0, 0.0, 0.0]]).unwrap();
    assert_eq!(b.order(), 2);
    assert_eq!(b.eval(0.5), vec![1.0, 1.0, 0.0]);
    assert_eq!(b.eval_derivative(0.0, 1), vec![2.0, 4.0, 0.0]);

    let u: Vec<f64> = (0..=10).map(|k| k as f64 / 10.0).collect();
    let x: Vec<[f64; 1]> = u.iter().map(|&u| [u * u]).collect();
    let b = Bezier::fit(&u, &x, 2).unwrap();
    assert_relative_eq!(b.control_point(2)[0], 1.0, epsilon = 1.0e-12);
    assert_relative_eq!(b.eval_derivative(0.5, 1)[0], 1.0, epsilon = 1.0e-12);

    let e = maape(&[1.0, 2.0, 0.0], &[1.1, 2.0, 0.5]).unwrap();
    assert_relative_eq!(e, (0.1_f64.atan() + std::f64::consts::FRAC_PI_2) / 3.0, epsilon = 1.0e-12);
}
