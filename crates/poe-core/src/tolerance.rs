//! Named tolerances. Every threshold the core uses lives here, with what it bounds.
//!
//! The Taylor switches follow Pinocchio's rule (`taylor-expansion.hpp`): a series truncated after
//! the term of degree `d` is exact to machine precision when `|x| < ε^(1/(d+1))`.

/// Machine epsilon for `f64`.
pub const EPS: f64 = f64::EPSILON;

/// Below this rotation angle [rad] the exponential and logarithm of SO(3)/SE(3) use their Taylor
/// series (kept to the θ⁴ term, so the truncation error is ≤ θ⁶ ≈ ε). `ε^(1/4) ≈ 1.2e-4`.
pub const SMALL_ANGLE: f64 = 1.220_703_125e-4;

/// Within this distance of π [rad] the SO(3) logarithm reads the axis from the symmetric part of
/// R, where the skew part has lost its precision (sin θ → 0).
pub const NEAR_PI: f64 = 1.0e-3;

/// Accepted deviation of a unit screw axis' norm from 1 (‖ω‖ for revolute joints, ‖v‖ for
/// prismatic joints) when a model is validated.
pub const UNIT_AXIS: f64 = 1.0e-6;

/// Accepted pitch |ω·v| of a revolute screw axis when a model is validated: only zero-pitch
/// (pure rotation) revolute joints are supported, as in URDF.
pub const ZERO_PITCH: f64 = 1.0e-6;

/// Accepted ‖RᵀR − 1‖_max and |det R − 1| of a rotation matrix given to the model.
pub const ROTATION: f64 = 1.0e-6;

/// Accepted violation of the triangle inequality of principal moments of inertia (and of positive
/// semidefiniteness), relative to the trace: 1e-4. Published models round their tensors (romeo's
/// URDF breaks the inequality by 6.6e-6 kg·m², a relative 3e-5); a larger violation is not
/// rounding, and the URDF loader then loads the link for kinematics only.
pub const TRIANGLE: f64 = 1.0e-4;

/// Absolute floor [kg·m²] under which a principal moment (or a violation of the triangle
/// inequality) counts as zero: URDF exporters write point masses as tensors of rounding noise
/// (icub: −5.4e-20); a 1 g, 1 mm body has 1e-9.
pub const INERTIA_ABS: f64 = 1.0e-12;
