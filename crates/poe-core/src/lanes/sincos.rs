//! sin and cos of one angle in one branch-free pass, written so that eight angles
//! vectorise: the joint angles of an FK or RNEA call are all known up front, and glibc's `sin`
//! and `cos` are two opaque calls each (≈ 40 % of a 7-joint FK before this file existed; see
//! benches/README.md, "Where the cycles go").
//!
//! Method (fdlibm / musl, as in every libm): x = n·π/2 + y with n = round(2x/π) and y = y₀ + y₁
//! from a three-step Cody–Waite reduction with π/2 split in 33-bit pieces (exact products for
//! |n| < 2²⁰), then fdlibm's minimax kernels `__kernel_sin` and `__kernel_cos` on |y| ≤ π/4,
//! which use the tail y₁; the quadrant n mod 4 swaps and negates. All three steps always run
//! (fdlibm skips the second and third unless it sees cancellation), so nothing branches on the
//! data. Accuracy: within 1 ulp of the correctly rounded value for |x| ≤ [`LIMIT`] (a test
//! compares with std over 2·10⁶ points, dense near multiples of π/2); outside that range, or for
//! a non-finite x, the platform's `sin`/`cos` are called instead.
//!
//! No FMA and no reassociation: every step is one IEEE operation, so the scalar and the SIMD
//! lanes give the same bits.

// fdlibm's constants, digits as published (they round to the intended doubles).
#![allow(clippy::excessive_precision)]

use super::{F8, LANES};
use crate::math::{cos, sin};

/// Largest |x| the branch-free path takes; beyond it (and for NaN or ±∞) std's sin/cos run.
pub const LIMIT: f64 = 1.0e5;

const TOINT: f64 = 1.5 / f64::EPSILON;
const INV_PIO2: f64 = core::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17; // first 33 bits of π/2
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11; // second 33 bits
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21; // third 33 bits
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// a − b = d + e exactly (Knuth's TwoSum: no condition on the magnitudes).
#[inline(always)]
fn two_diff(a: f64, b: f64) -> (f64, f64) {
    let d = a - b;
    let bb = d - a;
    (d, (a - (d - bb)) + (-b - bb))
}

/// (sin x, cos x) for |x| ≤ [`LIMIT`], without branches (the caller checks the range).
#[inline(always)]
pub fn sin_cos_in_range(x: f64) -> (f64, f64) {
    // n = round(2x/π): adding 1.5·2⁵² rounds to an integer held in the low mantissa bits.
    let t = x * INV_PIO2 + TOINT;
    let quadrant = t.to_bits();
    let f = t - TOINT;
    // Three Cody–Waite steps with π/2 = P1 + P2 + P3 + P3T (fdlibm's __rem_pio2 with every round
    // taken): each f·Pk is exact (33-bit pieces, |f| < 2¹⁷) and each subtraction's rounding
    // error is recovered exactly and carried in the tail (fdlibm drops the second round's, which
    // is zero in the cancellation case where it takes the third round). y = y0 + y1.
    let r1 = x - f * PIO2_1;
    let w2 = f * PIO2_2;
    let (r2, err2) = two_diff(r1, w2);
    let w3 = f * PIO2_3;
    let (r, err3) = two_diff(r2, w3);
    let w = f * PIO2_3T - err3 - err2;
    let y0 = r - w;
    let y1 = (r - y0) - w;
    // fdlibm's kernels on [−π/4, π/4] with the tail y1.
    let z = y0 * y0;
    let zz = z * z;
    let rs = S2 + z * (S3 + z * S4) + z * zz * (S5 + z * S6);
    let v = z * y0;
    let ks = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * S1);
    let rc = z * (C1 + z * (C2 + z * C3)) + zz * zz * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let wc = 1.0 - hz;
    let kc = wc + (((1.0 - wc) - hz) + (z * rc - y0 * y1));
    // Quadrant q = n mod 4: sin = (s, c, −s, −c)[q], cos = (c, −s, −c, s)[q].
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (bs, bc) = (ks.to_bits(), kc.to_bits());
    let s = (bs & !swap) | (bc & swap);
    let c = (bc & !swap) | (bs & swap);
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = (quadrant.wrapping_add(1) & 2) << 62;
    (f64::from_bits(s ^ sin_sign), f64::from_bits(c ^ cos_sign))
}

/// (sin x, cos x) for any x: the branch-free path within [`LIMIT`], std's functions outside.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= LIMIT { sin_cos_in_range(x) } else { (sin(x), cos(x)) }
}

/// The body of a function of (x, s, c) that runs `$inner(x, s, c)` compiled for AVX-512F or
/// AVX2 when the CPU has it (checked at run time), else for the build's baseline target.
macro_rules! dispatch {
    ($inner:ident($x:ident: $tx:ty, $s:ident: $ts:ty, $c:ident: $tc:ty)) => {{
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        {
            #[target_feature(enable = "avx512f")]
            fn avx512($x: $tx, $s: $ts, $c: $tc) {
                $inner($x, $s, $c)
            }
            #[target_feature(enable = "avx2")]
            fn avx2($x: $tx, $s: $ts, $c: $tc) {
                $inner($x, $s, $c)
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F (checked on the line above).
                return unsafe { avx512($x, $s, $c) };
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked on the line above).
                return unsafe { avx2($x, $s, $c) };
            }
        }
        $inner($x, $s, $c)
    }};
}

/// sin and cos of every angle of `x` into `s` and `c` (same length), eight at a time in
/// [`F8`] lanes (the last set padded), compiled for AVX-512 or AVX2 when the CPU has it. Never
/// allocates.
/// Each result has the bits of [`sin_cos`] of its angle.
#[inline]
pub fn sin_cos_slice(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    dispatch!(sin_cos_lanes(x: &[f64], s: &mut [f64], c: &mut [f64]))
}

/// [`sin_cos_slice`] into buffers of `MAX_JOINTS` entries (a [`crate::Data`]'s), `x.len()` ≤
/// `MAX_JOINTS`: every lane set is stored whole (entries past `x.len()` get the sine and cosine
/// of the last angle), and the padding lanes repeat the last angle, so neither the loads nor
/// the stores test each lane. Same bits as [`sin_cos_slice`] for the first `x.len()` entries.
#[inline]
pub(crate) fn sin_cos_padded(x: &[f64], s: &mut [f64; crate::MAX_JOINTS], c: &mut [f64; crate::MAX_JOINTS]) {
    dispatch!(sin_cos_padded_lanes(x: &[f64], s: &mut [f64; crate::MAX_JOINTS], c: &mut [f64; crate::MAX_JOINTS]))
}

#[inline(always)]
fn sin_cos_padded_lanes(x: &[f64], s: &mut [f64; crate::MAX_JOINTS], c: &mut [f64; crate::MAX_JOINTS]) {
    const _: () = assert!(crate::MAX_JOINTS.is_multiple_of(LANES));
    let n = x.len().min(crate::MAX_JOINTS);
    if n == 0 {
        return;
    }
    for set in 0..n.div_ceil(LANES) {
        let i = set * LANES;
        let mut xs = F8::ZERO;
        for l in 0..LANES {
            xs.0[l] = x[(i + l).min(n - 1)];
        }
        let (sl, cl) = xs.sin_cos();
        s[i..i + LANES].copy_from_slice(&sl.0);
        c[i..i + LANES].copy_from_slice(&cl.0);
    }
}

#[inline(always)]
fn sin_cos_lanes(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    let n = x.len().min(s.len()).min(c.len());
    let mut i = 0;
    while i < n {
        // Element by element (a variable-length copy would call memcpy).
        let mut xs = F8::ZERO;
        for l in 0..LANES {
            if i + l < n {
                xs.0[l] = x[i + l];
            }
        }
        let (sl, cl) = xs.sin_cos();
        for l in 0..LANES {
            if i + l < n {
                s[i + l] = sl.0[l];
                c[i + l] = cl.0[l];
            }
        }
        i += LANES;
    }
}
