//! Scalar functions that work with and without `std` (through nalgebra's `libm` backend).

#[cfg(all(not(feature = "std"), not(feature = "libm")))]
compile_error!("poe-core needs either the `std` feature (default) or the `libm` feature");

macro_rules! shim {
    ($($name:ident),*) => {$(
        #[cfg(feature = "std")]
        #[inline(always)]
        pub(crate) fn $name(x: f64) -> f64 { x.$name() }
        #[cfg(not(feature = "std"))]
        #[inline(always)]
        pub(crate) fn $name(x: f64) -> f64 { <f64 as nalgebra::ComplexField>::$name(x) }
    )*};
}
shim!(sin, cos, sqrt);

#[cfg(feature = "std")]
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    y.atan2(x)
}
#[cfg(not(feature = "std"))]
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    <f64 as nalgebra::RealField>::atan2(y, x)
}

/// (sin x, cos x) in one branch-free pass ([`crate::lanes::sincos`]).
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    crate::lanes::sincos::sin_cos(x)
}

/// a·b + c, as one fused operation (one rounding) when the build targets FMA — x86-64-v3 or
/// `-C target-cpu=native` on a CPU that has it, as benches/compare_pinocchio.sh builds (g++
/// contracts Pinocchio's products the same way at `-march=native`) — and as a multiplication
/// then an addition otherwise, never the slow software fma of a baseline build (the abi3
/// wheel's). Results are therefore reproducible per build, not across builds with different
/// target features (they differ by rounding, ≤ 1 ulp per operation).
#[inline(always)]
pub(crate) fn mul_add(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(all(feature = "std", any(target_feature = "fma", target_arch = "aarch64")))]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(all(feature = "std", any(target_feature = "fma", target_arch = "aarch64"))))]
    {
        a * b + c
    }
}
