//! so(3) and SO(3): hat/vee, exponential and logarithm (Modern Robotics ch. 3, §3.2.3).
//!
//! Conventions: `hat(ω) = [ω]`, the skew-symmetric matrix with `[ω] x = ω × x`; rotations are
//! `Matrix3<f64>` with orthonormal columns. Both maps are accurate to machine precision for every
//! angle in [0, π], including the neighbourhoods of 0 and π where the textbook formulas divide by
//! zero (the `modern-robotics` package returns NaN there; see its issue #39).

use crate::math::{atan2, sin_cos, sqrt};
use crate::tolerance::{NEAR_PI, SMALL_ANGLE};
use nalgebra::{Matrix3, Vector3};

/// `[ω]`: the so(3) matrix of ω ∈ ℝ³ (MR Eq. 3.30).
#[inline]
pub fn hat(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// ω from `[ω]` (the skew part of `m` is read; its symmetric part is ignored).
#[inline]
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(0.5 * (m[(2, 1)] - m[(1, 2)]), 0.5 * (m[(0, 2)] - m[(2, 0)]), 0.5 * (m[(1, 0)] - m[(0, 1)]))
}

/// Coefficients (sin θ/θ, (1 − cos θ)/θ², (θ − sin θ)/θ³) of Rodrigues' formula and of the SE(3)
/// left Jacobian, from θ² with Taylor series below [`SMALL_ANGLE`].
#[inline]
pub(crate) fn rodrigues_coefficients(theta: f64) -> (f64, f64, f64) {
    let t2 = theta * theta;
    if theta.abs() < SMALL_ANGLE {
        (
            1.0 - t2 / 6.0 * (1.0 - t2 / 20.0),
            0.5 - t2 / 24.0 * (1.0 - t2 / 30.0),
            1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0),
        )
    } else {
        let (s, c) = sin_cos(theta);
        (s / theta, (1.0 - c) / t2, (theta - s) / (t2 * theta))
    }
}

/// `exp([ω]) ∈ SO(3)` for an exponential-coordinates vector ω = ω̂θ (MR Eq. 3.51, Rodrigues).
/// θ = ‖ω‖ may be anything, including 0.
#[inline]
pub fn exp3(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta = w.norm();
    let (a, b, _) = rodrigues_coefficients(theta);
    let k = hat(w);
    Matrix3::identity() + k * a + k * k * b
}

/// Rotation by `theta` about the unit axis `axis` (no normalisation is done).
#[inline]
pub fn exp3_axis_angle(axis: &Vector3<f64>, theta: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(theta);
    let k = hat(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The rotation angle θ ∈ [0, π] of R, computed as atan2 of the skew and trace parts, which is
/// accurate everywhere (unlike acos of the trace near 0 and π).
#[inline]
pub fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    let s = vee(r).norm();
    let c = 0.5 * (r.trace() - 1.0);
    atan2(s, c)
}

/// `log(R)` as exponential coordinates ω̂θ ∈ ℝ³ with θ ∈ [0, π] (MR Algorithm §3.2.3.3).
///
/// Accurate near θ = 0 (series) and θ = π (axis from the symmetric part, sign from the skew
/// part); never NaN for a matrix in SO(3). At θ = π exactly, ω̂ and −ω̂ are both valid; the one
/// with a non-negative largest component is returned.
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let skew = vee(r); // = sin θ · ω̂
    let s = skew.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let theta = atan2(s, c);
    if theta < SMALL_ANGLE {
        // θ/sin θ ≈ 1 + θ²/6 + 7θ⁴/360
        let t2 = theta * theta;
        return skew * (1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0);
    }
    if core::f64::consts::PI - theta > NEAR_PI {
        return skew * (theta / s);
    }
    // Near π: R + Rᵀ = 2(cos θ)1 + 2(1 − cos θ) ω̂ω̂ᵀ, so ω̂ω̂ᵀ = (B − cos θ·1)/(1 − cos θ).
    let b = (r + r.transpose()) * 0.5;
    let one_minus_c = 1.0 - c;
    let d = Vector3::new((b[(0, 0)] - c) / one_minus_c, (b[(1, 1)] - c) / one_minus_c, (b[(2, 2)] - c) / one_minus_c);
    let k = if d.x >= d.y && d.x >= d.z {
        0
    } else if d.y >= d.z {
        1
    } else {
        2
    };
    let dk = sqrt(d[k].max(0.0));
    let mut axis = Vector3::zeros();
    for j in 0..3 {
        axis[j] = if j == k { dk } else { b[(k, j)] / (one_minus_c * dk) };
    }
    axis /= axis.norm();
    // The skew part carries sin θ > 0 times the true axis: use it for the sign.
    if skew.dot(&axis) < 0.0 {
        axis = -axis;
    }
    axis * theta
}

/// Projects a 3×3 matrix onto the nearest rotation (SVD polar factor); used to clean numbers read
/// from files. Returns `None` when the matrix is singular.
#[cfg(feature = "std")]
pub fn project_to_so3(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut r = u * vt;
    if r.determinant() < 0.0 {
        let mut u2 = u;
        u2.column_mut(2).neg_mut();
        r = u2 * vt;
    }
    Some(r)
}

/// max |(RᵀR − 1)_ij| + |det R − 1|: how far `r` is from SO(3).
pub fn so3_deviation(r: &Matrix3<f64>) -> f64 {
    let e = r.transpose() * r - Matrix3::identity();
    e.abs().max() + (r.determinant() - 1.0).abs()
}

/// Rotation from roll-pitch-yaw about fixed axes, as URDF: R = Rz(yaw)·Ry(pitch)·Rx(roll).
pub fn rpy_to_rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = sin_cos(roll);
    let (sp, cp) = sin_cos(pitch);
    let (sy, cy) = sin_cos(yaw);
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Roll-pitch-yaw (URDF convention, R = Rz(yaw)·Ry(pitch)·Rx(roll)) of a rotation. At the
/// singularity pitch = ±π/2 the roll is set to 0.
pub fn rotation_to_rpy(r: &Matrix3<f64>) -> (f64, f64, f64) {
    let sp = -r[(2, 0)];
    let cp = sqrt(r[(0, 0)] * r[(0, 0)] + r[(1, 0)] * r[(1, 0)]);
    let pitch = atan2(sp, cp);
    if cp > 1e-12 {
        (atan2(r[(2, 1)], r[(2, 2)]), pitch, atan2(r[(1, 0)], r[(0, 0)]))
    } else {
        (0.0, pitch, atan2(-r[(0, 1)], r[(1, 1)]))
    }
}

/// R_x(θ): the elementary rotation about x by θ \[rad\] (Eq. 4.5).
///
/// ```
/// use poe_core::so3::{rot_x, rot_y, rot_z, rpy_to_rotation};
/// let (r, p, y) = (0.3, -0.2, 1.1);
/// let d = rot_z(y) * rot_y(p) * rot_x(r) - rpy_to_rotation(r, p, y);
/// assert!(d.amax() < 1e-15);
/// ```
pub fn rot_x(t: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(t);
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// R_y(θ): the elementary rotation about y by θ \[rad\] (Eq. 4.6).
pub fn rot_y(t: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(t);
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// R_z(θ): the elementary rotation about z by θ \[rad\] (Eq. 4.7).
pub fn rot_z(t: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(t);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Orientation distance \[rad\] between two rotations: the angle of R₁ᵀR₂ ([`rotation_angle`]),
/// accurate near 0 and π.
pub fn rotation_error(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    rotation_angle(&(a.transpose() * b))
}
