//! Structure-of-arrays lanes: [`F4`] holds one number of four configurations, and the batch
//! kernels ([`crate::batch`]) are written once over it.
//!
//! Why plain arrays and not a SIMD crate's vector type: `wide`'s f64x4 picks its backend from
//! the *compile-time* target features, so in an abi3 wheel built for baseline x86-64 it is two
//! SSE2 halves even on an AVX2 machine. Here every operation is a loop over four `f64`s marked
//! `#[inline(always)]`; the batch entry points compile the same kernel twice — once as is
//! (baseline: SSE2 on x86-64, NEON on aarch64) and once inside a `#[target_feature(enable =
//! "avx2")]` function — and [`crate::batch`] picks one at run time with
//! `is_x86_feature_detected!`. LLVM turns each four-lane loop into one AVX2 instruction (or two
//! SSE2 ones). No FMA is enabled and nothing is reassociated: each lane performs exactly the IEEE
//! operations a scalar `f64` would, in the same order, so the dispatch never changes a bit.

pub mod sincos;
pub(crate) mod spatial;

use core::ops::{Add, AddAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// Number of configurations in one lane set.
pub const LANES: usize = 4;

/// One `f64` of [`LANES`] configurations.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F4(pub [f64; LANES]);

impl F4 {
    /// All lanes zero.
    pub const ZERO: F4 = F4([0.0; LANES]);

    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(x: f64) -> F4 {
        F4([x; LANES])
    }

    /// (sin, cos) of every lane ([`sincos::sin_cos`]: the same bits as the scalar call).
    #[inline(always)]
    pub fn sin_cos(self) -> (F4, F4) {
        let mut s = F4::ZERO;
        let mut c = F4::ZERO;
        // One vector compare, not four branches (`&` does not short-circuit).
        if self.0.iter().fold(true, |ok, x| ok & (x.abs() <= sincos::LIMIT)) {
            for l in 0..LANES {
                (s.0[l], c.0[l]) = sincos::sin_cos_in_range(self.0[l]);
            }
        } else {
            for l in 0..LANES {
                (s.0[l], c.0[l]) = sincos::sin_cos(self.0[l]);
            }
        }
        (s, c)
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt, $tra:ident, $fa:ident) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                let mut r = self;
                for l in 0..LANES {
                    r.0[l] = self.0[l] $op o.0[l];
                }
                r
            }
        }
        impl $tra for F4 {
            #[inline(always)]
            fn $fa(&mut self, o: F4) {
                *self = *self $op o;
            }
        }
    };
}
lane_op!(Add, add, +, AddAssign, add_assign);
lane_op!(Sub, sub, -, SubAssign, sub_assign);
lane_op!(Mul, mul, *, MulAssign, mul_assign);

impl Mul<f64> for F4 {
    type Output = F4;
    #[inline(always)]
    fn mul(self, o: f64) -> F4 {
        self * F4::splat(o)
    }
}

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        let mut r = self;
        for l in 0..LANES {
            r.0[l] = -self.0[l];
        }
        r
    }
}
