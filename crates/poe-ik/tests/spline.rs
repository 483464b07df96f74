//! The clamped cubic spline and the jerk-penalised smoother of `path::spline` against
//! independent oracles: a cubic is reproduced exactly (de Boor: the clamped spline of a cubic
//! with its true end slopes is that cubic), the errors of sin fall as O(h⁴), O(h³), O(h²) in s,
//! s', s'', and the smoother equals a dense solve of its normal equations (nalgebra LU).

use nalgebra::{DMatrix, DVector};
use poe_ik::path::spline::{CubicSpline, SplineError, smooth_jerk};

fn cubic(t: f64) -> (f64, f64, f64, f64) {
    (0.3 - 1.2 * t + 0.7 * t * t - 0.25 * t * t * t, -1.2 + 1.4 * t - 0.75 * t * t, 1.4 - 1.5 * t, -1.5)
}

#[test]
fn a_cubic_is_reproduced_exactly_on_uneven_knots() {
    let t = [0.0, 0.13, 0.4, 0.41, 0.9, 1.3, 2.0];
    let y: Vec<f64> = t.iter().map(|&x| cubic(x).0).collect();
    let s = CubicSpline::clamped(&t, &y, cubic(0.0).1, cubic(2.0).1).unwrap();
    assert_eq!(s.len(), 7);
    for (k, &x) in t.iter().enumerate() {
        let (_, v, a, j) = cubic(x);
        assert!((s.velocity(k) - v).abs() < 1e-12, "s'({x}) = {} vs {v}", s.velocity(k));
        assert!((s.acceleration(k) - a).abs() < 1e-11, "s''({x}) = {} vs {a}", s.acceleration(k));
        if k + 1 < t.len() {
            assert!((s.jerk(k) - j).abs() < 1e-9, "s''' on interval {k} = {} vs {j}", s.jerk(k));
        }
    }
    for x in [0.05, 0.405, 1.0, 1.99] {
        let (p, v, a, _) = cubic(x);
        let (sp, sv, sa) = s.eval(x);
        assert!((sp - p).abs() < 1e-13 && (sv - v).abs() < 1e-12 && (sa - a).abs() < 1e-11, "at {x}");
    }
}

/// Largest errors of the clamped spline of sin on [0, 2] with `n` intervals, at the knots
/// (s', s'') and at the interval midpoints (s).
fn sine_errors(n: usize) -> (f64, f64, f64) {
    let t: Vec<f64> = (0..=n).map(|k| 2.0 * k as f64 / n as f64).collect();
    let y: Vec<f64> = t.iter().map(|x| x.sin()).collect();
    let s = CubicSpline::clamped(&t, &y, 1.0, 2.0f64.cos()).unwrap();
    let (mut ep, mut ev, mut ea) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..=n {
        ev = ev.max((s.velocity(k) - t[k].cos()).abs());
        ea = ea.max((s.acceleration(k) + t[k].sin()).abs());
        if k < n {
            let m = 0.5 * (t[k] + t[k + 1]);
            ep = ep.max((s.eval(m).0 - m.sin()).abs());
        }
    }
    (ep, ev, ea)
}

#[test]
fn errors_of_a_smooth_function_fall_at_the_orders_of_the_theory() {
    let (p1, v1, a1) = sine_errors(20);
    let (p2, v2, a2) = sine_errors(40);
    // Halving h: s error /16, s' error /8 (at least), s'' error /4.
    assert!(p1 / p2 > 14.0, "s: {p1} → {p2}");
    assert!(v1 / v2 > 7.0, "s': {v1} → {v2}");
    assert!(a1 / a2 > 3.6, "s'': {a1} → {a2}");
    assert!(a2 < 2e-3 && v2 < 1e-5, "{a2} {v2}");
}

#[test]
fn bad_knots_are_errors_naming_the_sample() {
    assert_eq!(CubicSpline::clamped(&[0.0], &[1.0], 0.0, 0.0), Err(SplineError::TooFew(1)));
    assert_eq!(CubicSpline::clamped(&[0.0, 1.0, 1.0], &[1.0, 2.0, 3.0], 0.0, 0.0), Err(SplineError::BadKnot(2)));
    assert_eq!(CubicSpline::clamped(&[0.0, 1.0, 2.0], &[1.0, f64::NAN, 3.0], 0.0, 0.0), Err(SplineError::BadKnot(1)));
    assert_eq!(CubicSpline::clamped(&[0.0, 1.0], &[1.0, 2.0], f64::INFINITY, 0.0), Err(SplineError::BadKnot(0)));
    assert!(CubicSpline::clamped(&[0.0, 1.0], &[1.0, 2.0, 3.0], 0.0, 0.0).is_err());
}

/// The smoother's normal equations solved densely: minimise Σ (z − y)² + λ Σ (Δ³z)² with the
/// first and last `hold` samples fixed, λ = (window/h)⁶.
fn dense_smooth(y: &[f64], h: f64, window: f64, hold: usize) -> Vec<f64> {
    let n = y.len();
    let lambda = (window / h).powi(6);
    let mut d = DMatrix::zeros(n - 3, n);
    for k in 0..n - 3 {
        for (j, c) in [-1.0, 3.0, -3.0, 1.0].iter().enumerate() {
            d[(k, k + j)] = *c;
        }
    }
    let a = DMatrix::identity(n, n) + lambda * d.transpose() * &d;
    // Free unknowns; the held ends moved to the right-hand side.
    let free: Vec<usize> = (hold..n - hold).collect();
    let m = free.len();
    let mut af = DMatrix::zeros(m, m);
    let mut bf = DVector::zeros(m);
    for (r, &i) in free.iter().enumerate() {
        bf[r] = y[i] - (0..hold).chain(n - hold..n).map(|j| a[(i, j)] * y[j]).sum::<f64>();
        for (c, &j) in free.iter().enumerate() {
            af[(r, c)] = a[(i, j)];
        }
    }
    let zf = af.lu().solve(&bf).unwrap();
    let mut z = y.to_vec();
    for (r, &i) in free.iter().enumerate() {
        z[i] = zf[r];
    }
    z
}

#[test]
fn the_smoother_is_the_minimiser_of_its_objective() {
    // A smooth motion with a kink and deterministic noise.
    let h = 0.01;
    let y: Vec<f64> = (0..60)
        .map(|k| {
            let t = k as f64 * h;
            (2.0 * t).sin() + 0.3 * (t - 0.3).max(0.0) + 1e-3 * ((k * 7919) % 13) as f64
        })
        .collect();
    for (window, hold) in [(0.02, 1), (0.05, 1), (0.2, 1), (0.05, 3), (0.2, 3)] {
        let z = smooth_jerk(&y, h, window, hold);
        let dense = dense_smooth(&y, h, window, hold);
        let scale = z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // (window/h)⁶ reaches 6.4e7: the normal equations' condition number is of that order, so
        // the two solves agree to about 1e-16 × 6.4e7 relative.
        for k in 0..y.len() {
            assert!(
                (z[k] - dense[k]).abs() < 1e-7 * scale,
                "window {window}, hold {hold}, sample {k}: {} vs {}",
                z[k],
                dense[k]
            );
        }
        assert_eq!(z[..hold], y[..hold], "the start is held");
        assert_eq!(z[60 - hold..], y[60 - hold..], "the end is held");
        // It lowers the third differences (jerk) of the data.
        let jerk = |v: &[f64]| {
            (0..v.len() - 3).map(|k| (v[k + 3] - 3.0 * v[k + 2] + 3.0 * v[k + 1] - v[k]).abs()).fold(0.0, f64::max)
        };
        assert!(jerk(&z) < 0.2 * jerk(&y), "window {window}, hold {hold}: {} vs {}", jerk(&z), jerk(&y));
    }
}

#[test]
fn a_quadratic_is_left_alone_and_window_zero_is_the_identity() {
    let h = 0.05;
    let y: Vec<f64> = (0..30).map(|k| 0.2 + 0.1 * k as f64 - 0.004 * (k * k) as f64).collect();
    let z = smooth_jerk(&y, h, 1.0, 2);
    for k in 0..30 {
        assert!((z[k] - y[k]).abs() < 1e-9, "sample {k}: {} vs {}", z[k], y[k]);
    }
    assert_eq!(smooth_jerk(&y, h, 0.0, 1), y);
    assert_eq!(smooth_jerk(&y[..8], h, 1.0, 3), y[..8].to_vec(), "fewer than 2·hold + 3 samples");
}
