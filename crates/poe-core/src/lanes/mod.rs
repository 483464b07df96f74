//! Structure-of-arrays lanes: [`F8`] holds one number of eight configurations, and the batch
//! kernels ([`crate::batch`]) are written once over it.
//!
//! Why plain arrays and not a SIMD crate's vector type: `wide`'s f64x4 picks its backend from
//! the *compile-time* target features, so in an abi3 wheel built for baseline x86-64 it is two
//! SSE2 halves even on an AVX2 machine. Here every operation is a loop over eight `f64`s marked
//! `#[inline(always)]`; the batch entry points compile the same kernel three times — once as is
//! (baseline: SSE2 on x86-64, NEON on aarch64) and once each inside `#[target_feature(enable =
//! "avx2")]` and `#[target_feature(enable = "avx512f")]` functions — and [`crate::batch`] picks
//! the widest at run time with `is_x86_feature_detected!`. LLVM turns each eight-lane loop into
//! one AVX-512 instruction, two AVX2 or four SSE2 ones. Why eight and not four: with AVX-512 a
//! lane set is one register, and AVX-512's 32 registers hold a lane pose and its temporaries
//! without spilling; with AVX2 the two independent halves overlap in the pipeline (measured:
//! benches/README.md). No FMA is formed (Rust never contracts a multiply and an add) and nothing
//! is reassociated: each lane performs exactly the IEEE operations a scalar `f64` would, in the
//! same order, so the dispatch never changes a bit.

pub mod sincos;
pub(crate) mod spatial;

use core::ops::{Add, AddAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// Number of configurations in one lane set.
pub const LANES: usize = 8;

/// One `f64` of [`LANES`] configurations.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct F8(pub [f64; LANES]);

impl F8 {
    /// All lanes zero.
    pub const ZERO: F8 = F8([0.0; LANES]);

    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(x: f64) -> F8 {
        F8([x; LANES])
    }

    /// (sin, cos) of every lane ([`sincos::sin_cos`]: the same bits as the scalar call).
    #[inline(always)]
    pub fn sin_cos(self) -> (F8, F8) {
        let mut s = F8::ZERO;
        let mut c = F8::ZERO;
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
        impl $tr for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, o: F8) -> F8 {
                let mut r = self;
                for l in 0..LANES {
                    r.0[l] = self.0[l] $op o.0[l];
                }
                r
            }
        }
        impl $tra for F8 {
            #[inline(always)]
            fn $fa(&mut self, o: F8) {
                *self = *self $op o;
            }
        }
    };
}
lane_op!(Add, add, +, AddAssign, add_assign);
lane_op!(Sub, sub, -, SubAssign, sub_assign);
lane_op!(Mul, mul, *, MulAssign, mul_assign);

impl Mul<f64> for F8 {
    type Output = F8;
    #[inline(always)]
    fn mul(self, o: f64) -> F8 {
        self * F8::splat(o)
    }
}

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        let mut r = self;
        for l in 0..LANES {
            r.0[l] = -self.0[l];
        }
        r
    }
}
