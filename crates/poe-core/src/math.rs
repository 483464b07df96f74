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
