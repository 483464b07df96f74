//! se(3) and SE(3): rigid transforms, twists and wrenches (Modern Robotics ch. 3, §3.3).
//!
//! Conventions (ours and MR's): a twist is V = (ω, v) ∈ ℝ⁶, angular part first; a wrench is
//! F = (m, f), moment first; `[V] = [[ω], v; 0, 0]` (Eq. 1.12). The adjoint of T = (R, p) is
//! `Ad_T = [[R, 0], [[p]R, R]]`. `x_ab` reads "frame b seen from frame a".

use crate::math::sin_cos;
use crate::so3::{exp3, hat, log3, rodrigues_coefficients, so3_deviation};
use crate::tolerance::SMALL_ANGLE;
use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3, Vector6};

/// A twist V = (ω, v) [rad/s, m/s] or a unit screw axis S = (ω, v).
pub type Twist = Vector6<f64>;
/// A wrench F = (m, f) [N·m, N].
pub type Wrench = Vector6<f64>;

/// The angular part ω of a twist (or moment m of a wrench).
#[inline(always)]
pub fn angular(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}
/// The linear part v of a twist (or force f of a wrench).
#[inline(always)]
pub fn linear(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}
/// Stacks (ω, v) into a 6-vector.
#[inline(always)]
pub fn stack(w: &Vector3<f64>, v: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z)
}

/// The velocity ṗ = v + ω × p of the point p (in {s}) moving with the space twist (ω, v). For the
/// columns (ω_k, v_k) of a space Jacobian it is column k of the point Jacobian of p, the
/// J_p = J_v − [p]J_ω of position-only IK, joint rates, clearance gradients and SI-PoE's
/// refinement ([`crate::Data::point_jacobian_column`]).
#[inline]
pub fn point_velocity(w: &Vector3<f64>, v: &Vector3<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    v + w.cross(p)
}

/// A rigid transform T = (R, p) ∈ SE(3), stored as a rotation and a translation: twelve `f64`
/// in a row, R column by column, then p (`repr(C)`; the batch FK writes whole poses so).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Pose {
    /// R ∈ SO(3).
    pub rotation: Matrix3<f64>,
    /// p ∈ ℝ³ [m].
    pub translation: Vector3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Builds a pose from R and p without checking R.
    #[inline]
    pub const fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Pose { rotation, translation }
    }

    /// A pure translation.
    #[inline]
    pub fn from_translation(p: Vector3<f64>) -> Self {
        Pose { rotation: Matrix3::identity(), translation: p }
    }

    /// Builds a pose from a 4×4 homogeneous matrix, checking that it is in SE(3) to within `tol`
    /// (orthonormal rotation, det +1, last row (0, 0, 0, 1)). Returns the deviation on failure.
    pub fn try_from_matrix(m: &Matrix4<f64>, tol: f64) -> Result<Self, f64> {
        let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
        let p = Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
        let last = (m[(3, 0)].abs() + m[(3, 1)].abs() + m[(3, 2)].abs() + (m[(3, 3)] - 1.0).abs()).max(0.0);
        let dev = so3_deviation(&r) + last;
        if !(dev <= tol) || !p.iter().all(|x| x.is_finite()) {
            return Err(if dev.is_finite() { dev } else { f64::INFINITY });
        }
        Ok(Pose { rotation: r, translation: p })
    }

    /// Builds a pose from a 4×4 matrix without checks.
    pub fn from_matrix_unchecked(m: &Matrix4<f64>) -> Self {
        Pose {
            rotation: m.fixed_view::<3, 3>(0, 0).into_owned(),
            translation: Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        }
    }

    /// The 4×4 homogeneous matrix [[R, p], [0, 1]] (Eq. 1.6).
    pub fn to_homogeneous(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m[(0, 3)] = self.translation.x;
        m[(1, 3)] = self.translation.y;
        m[(2, 3)] = self.translation.z;
        m
    }

    /// T⁻¹ = (Rᵀ, −Rᵀp).
    #[inline]
    #[must_use]
    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.transpose();
        Pose { rotation: rt, translation: -(rt * self.translation) }
    }

    /// T₁·T₂.
    #[inline]
    #[must_use]
    pub fn mul(&self, rhs: &Pose) -> Pose {
        Pose { rotation: self.rotation * rhs.rotation, translation: self.rotation * rhs.translation + self.translation }
    }

    /// T₁⁻¹·T₂, computed without forming the inverse (as nalgebra's `inv_mul`).
    #[inline]
    #[must_use]
    pub fn inv_mul(&self, rhs: &Pose) -> Pose {
        let rt = self.rotation.transpose();
        Pose { rotation: rt * rhs.rotation, translation: rt * (rhs.translation - self.translation) }
    }

    /// Transforms a point: R x + p.
    #[inline]
    pub fn transform_point(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * x + self.translation
    }

    /// `Ad_T` ∈ ℝ⁶ˣ⁶ = [[R, 0], [[p]R, R]] (MR Def. 3.20).
    pub fn adjoint(&self) -> Matrix6<f64> {
        let mut a = Matrix6::zeros();
        let pr = hat(&self.translation) * self.rotation;
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotation);
        a.fixed_view_mut::<3, 3>(3, 0).copy_from(&pr);
        a
    }

    /// `Ad_T V`: a twist given in frame b, expressed in frame a, for T = T_ab.
    /// ω' = Rω, v' = Rv + p × Rω.
    #[inline]
    pub fn act_twist(&self, v: &Twist) -> Twist {
        let w = self.rotation * angular(v);
        let lin = self.rotation * linear(v) + self.translation.cross(&w);
        stack(&w, &lin)
    }

    /// `Ad_{T⁻¹} V`: a twist given in frame a, expressed in frame b, for T = T_ab.
    /// ω' = Rᵀω, v' = Rᵀ(v − p × ω).
    #[inline]
    pub fn inv_act_twist(&self, v: &Twist) -> Twist {
        let w = angular(v);
        let wb = self.rotation.tr_mul(&w);
        let vb = self.rotation.tr_mul(&(linear(v) - self.translation.cross(&w)));
        stack(&wb, &vb)
    }

    /// `Ad_{T⁻¹}ᵀ F`: a wrench given in frame b, expressed in frame a, for T = T_ab
    /// (MR Eq. 3.95: F_a = Ad_{T_ba}ᵀ F_b). f' = Rf, m' = Rm + p × Rf.
    #[inline]
    pub fn act_wrench(&self, f: &Wrench) -> Wrench {
        let fa = self.rotation * linear(f);
        let ma = self.rotation * angular(f) + self.translation.cross(&fa);
        stack(&ma, &fa)
    }

    /// `Ad_Tᵀ F`: a wrench given in frame a, expressed in frame b, for T = T_ab.
    #[inline]
    pub fn inv_act_wrench(&self, f: &Wrench) -> Wrench {
        let fa = linear(f);
        let m = angular(f) - self.translation.cross(&fa);
        stack(&self.rotation.tr_mul(&m), &self.rotation.tr_mul(&fa))
    }
}

/// `[V] ∈ se(3)`: the 4×4 matrix of a twist (Eq. 1.12).
pub fn hat6(v: &Twist) -> Matrix4<f64> {
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&hat(&angular(v)));
    m[(0, 3)] = v[3];
    m[(1, 3)] = v[4];
    m[(2, 3)] = v[5];
    m
}

/// V from `[V]` (the "un-wedge" of Eq. 3.18).
pub fn vee6(m: &Matrix4<f64>) -> Twist {
    Vector6::new(m[(2, 1)], m[(0, 2)], m[(1, 0)], m[(0, 3)], m[(1, 3)], m[(2, 3)])
}

/// `ad_V` ∈ ℝ⁶ˣ⁶ = [[[ω], 0], [[v], [ω]]] (MR Eq. 8.38), the Lie bracket matrix.
pub fn ad(v: &Twist) -> Matrix6<f64> {
    let w = hat(&angular(v));
    let l = hat(&linear(v));
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    a.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    a.fixed_view_mut::<3, 3>(3, 0).copy_from(&l);
    a
}

/// `ad_V W` = (ω × ω_W, v × ω_W + ω × v_W) without forming the matrix.
#[inline]
pub fn ad_mul(v: &Twist, x: &Twist) -> Twist {
    let (w, l) = (angular(v), linear(v));
    let (wx, lx) = (angular(x), linear(x));
    stack(&w.cross(&wx), &(l.cross(&wx) + w.cross(&lx)))
}

/// `ad_Vᵀ F` = (−ω × m − v × f, −ω × f) without forming the matrix.
#[inline]
pub fn ad_transpose_mul(v: &Twist, f: &Wrench) -> Wrench {
    let (w, l) = (angular(v), linear(v));
    let (m, fl) = (angular(f), linear(f));
    stack(&(-(w.cross(&m) + l.cross(&fl))), &(-w.cross(&fl)))
}

/// `exp([S]θ) ∈ SE(3)` for a twist `s` scaled by `theta` (MR Prop. 3.25). `s` need not be a unit
/// screw: the exponential of the se(3) element [s]θ is returned for any s and θ.
pub fn exp6(s: &Twist, theta: f64) -> Pose {
    let w = angular(s) * theta;
    let v = linear(s) * theta;
    let t = w.norm();
    let (_, b, c) = rodrigues_coefficients(t);
    let k = hat(&w);
    let kk = k * k;
    let rotation = exp3(&w);
    // G(θ)v with exponential coordinates folded in: (1 + b[ω] + c[ω]²) v.
    let translation = v + k * v * b + kk * v * c;
    Pose { rotation, translation }
}

/// `exp([S]θ)` for a unit revolute screw S = (ω̂, v) with ‖ω̂‖ = 1 (cheaper than [`exp6`]).
#[inline]
pub fn exp6_unit_revolute(s: &Twist, theta: f64) -> Pose {
    let w = angular(s);
    let v = linear(s);
    let (st, ct) = sin_cos(theta);
    let k = hat(&w);
    let kk = k * k;
    let rotation = Matrix3::identity() + k * st + kk * (1.0 - ct);
    let translation = v * theta + k * v * (1.0 - ct) + kk * v * (theta - st);
    Pose { rotation, translation }
}

/// `log(T)` as the exponential coordinates Sθ = (ω̂θ, vθ) ∈ ℝ⁶ (MR Algorithm §3.3.3.2), for every
/// T ∈ SE(3), accurate near θ = 0 and θ = π.
pub fn log6(t: &Pose) -> Twist {
    let w = log3(&t.rotation);
    let theta = w.norm();
    let k = hat(&w);
    // G⁻¹(θ) p = (1 − [ω]/2 + α[ω]²) p with α = (1 − (θ/2)cot(θ/2))/θ² (ω carries θ).
    let alpha = if theta < SMALL_ANGLE {
        let t2 = theta * theta;
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        let half = 0.5 * theta;
        let (s, c) = sin_cos(half);
        (1.0 - half * c / s) / (theta * theta)
    };
    let p = t.translation;
    let v = p - k * p * 0.5 + k * (k * p) * alpha;
    stack(&w, &v)
}
