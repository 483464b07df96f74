//! The branch-free sin/cos (poe_core::lanes::sincos) against std's, in ulps, over 2·10⁶ angles:
//! uniform in the joint range, dense around multiples of π/2 (where the reduction cancels), tiny
//! angles, and up to the fast path's limit; and the fallback beyond it.

mod common;
use common::Rng;
use poe_core::lanes::sincos::{LIMIT, sin_cos, sin_cos_slice};
use poe_core::lanes::{F8, LANES};

/// Distance in units in the last place between two finite doubles of the same sign region.
fn ulps(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 { i64::MIN - i } else { i }
    };
    key(a).abs_diff(key(b))
}

fn worst(xs: impl Iterator<Item = f64>) -> (u64, f64) {
    let mut w = (0, 0.0);
    for x in xs {
        let (s, c) = sin_cos(x);
        // std's sin/cos are within 1 ulp of the truth; a 2-ulp gap allows both to be 1 off.
        let e = ulps(s, x.sin()).max(ulps(c, x.cos()));
        if e > w.0 {
            w = (e, x);
        }
    }
    w
}

#[test]
fn within_one_ulp_of_std_in_the_joint_range() {
    let mut rng = Rng(1);
    let (e, x) = worst((0..1_000_000).map(|_| (rng.unit() * 2.0 - 1.0) * 4.0 * std::f64::consts::PI));
    assert!(e <= 1, "{e} ulps at x = {x:e}");
}

#[test]
fn within_one_ulp_near_multiples_of_half_pi() {
    let mut rng = Rng(2);
    let mut xs = vec![];
    for k in -64i32..=64 {
        let centre = f64::from(k) * std::f64::consts::FRAC_PI_2;
        // The doubles nearest the multiple, then a cloud of relative offsets down to 1e-15.
        let mut x = centre;
        for _ in 0..64 {
            xs.push(x);
            x = f64::from_bits(x.to_bits() + 1);
        }
        for _ in 0..4000 {
            let scale = 10f64.powf(-15.0 * rng.unit());
            xs.push(centre + (rng.unit() - 0.5) * scale);
        }
    }
    let (e, x) = worst(xs.into_iter());
    assert!(e <= 1, "{e} ulps at x = {x:e}");
}

#[test]
fn tiny_and_large_angles() {
    let mut rng = Rng(3);
    let tiny = (0..200_000).map(|_| (rng.unit() - 0.5) * 10f64.powf(-300.0 * rng.unit()));
    let (e, x) = worst(tiny);
    assert!(e <= 1, "{e} ulps at x = {x:e}");
    let mut rng = Rng(4);
    let large = (0..300_000).map(|_| (rng.unit() * 2.0 - 1.0) * LIMIT);
    let (e, x) = worst(large);
    assert!(e <= 1, "{e} ulps at x = {x:e}");
    assert_eq!(sin_cos(0.0), (0.0, 1.0));
    assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
}

#[test]
fn beyond_the_limit_and_non_finite_fall_back_to_std() {
    for x in [LIMIT * 1.5, -3.0e7, 1.0e300, f64::MAX] {
        assert_eq!(sin_cos(x), (x.sin(), x.cos()), "x = {x:e}");
    }
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (s, c) = sin_cos(x);
        assert!(s.is_nan() && c.is_nan());
    }
}

#[test]
fn lanes_and_slices_give_the_scalar_bits() {
    let mut rng = Rng(5);
    let xs: Vec<f64> = (0..1003).map(|i| if i == 500 { 2.0e6 } else { (rng.unit() - 0.5) * 20.0 }).collect();
    let (mut s, mut c) = (vec![0.0; xs.len()], vec![0.0; xs.len()]);
    sin_cos_slice(&xs, &mut s, &mut c);
    for (i, &x) in xs.iter().enumerate() {
        let (si, ci) = sin_cos(x);
        assert_eq!((s[i].to_bits(), c[i].to_bits()), (si.to_bits(), ci.to_bits()), "x = {x}");
    }
    for chunk in xs.chunks_exact(LANES) {
        let (sl, cl) = F8(chunk.try_into().unwrap()).sin_cos();
        for l in 0..LANES {
            assert_eq!(sl.0[l].to_bits(), sin_cos(chunk[l]).0.to_bits());
            assert_eq!(cl.0[l].to_bits(), sin_cos(chunk[l]).1.to_bits());
        }
    }
}
