//! The CSA problem (§4.1): T_start, the Bézier path, the screw motion T(s) = T_start exp(log(T_start⁻¹T_end) s)
//! for end orientations R_end = R_start R_x(θ₁) R_y(θ₂) R_z(θ₃) (Eq. 4.2–4.7), its fitness (Eq. 4.12),
//! the Eq. 4.11 direction-matching guess, and what a fit returns.

use super::DEFAULT_SAMPLES;
use super::{CsaError, ROTATION_TOLERANCE, START_TOLERANCE_M};
use crate::path::bezier::Bezier;
use crate::path::cartesian::{CartesianTrajectory, OrientationLaw, PathLaw};
use crate::path::time_scaling::TimeScaling;
use nalgebra::{Matrix3, Vector3};
use poe_core::se3::{Pose, Twist, angular, exp6, linear, log6};
use poe_core::so3::{exp3, rot_x, rot_y, rot_z, so3_deviation};
use std::f64::consts::{PI, TAU};

/// Terms of the series of (1 − cos x)/x² and (x − sin x)/x³ in [`bc_series`].
pub(super) const SERIES_TERMS: usize = 14;

/// Largest x² for which [`bc_series`] is used: π² (with a margin for rounding), the range every
/// CSA sample falls in (φ ≤ π for the principal logarithm, s ∈ [0, 1]).
pub(super) const SERIES_MAX_X2: f64 = 9.9;

/// (−1)ᵏ/(2k + offset)!, k = 0 … [`SERIES_TERMS`] − 1.
pub(super) const fn alternating_inverse_factorials(offset: u32) -> [f64; SERIES_TERMS] {
    let mut out = [0.0; SERIES_TERMS];
    let mut k = 0;
    while k < SERIES_TERMS {
        let mut f = 1.0;
        let mut i = 1;
        while i <= 2 * k as u32 + offset {
            f *= i as f64;
            i += 1;
        }
        out[k] = if k % 2 == 0 { 1.0 / f } else { -1.0 / f };
        k += 1;
    }
    out
}

pub(super) const B_SERIES: [f64; SERIES_TERMS] = alternating_inverse_factorials(2);
pub(super) const C_SERIES: [f64; SERIES_TERMS] = alternating_inverse_factorials(3);

/// (b, c) = ((1 − cos x)/x², (x − sin x)/x³) from x² by their Taylor series
/// Σ (−1)ᵏ x²ᵏ/(2k + 2)! and Σ (−1)ᵏ x²ᵏ/(2k + 3)! in Horner form: no trigonometric call and no
/// cancellation near 0. For x² ≤ π² the first omitted terms are below 1e-16 relative and the
/// alternating sums lose at most a few ulps. Larger x² falls back to sin/cos.
#[inline]
pub(super) fn bc_series(x2: f64) -> (f64, f64) {
    if x2.is_nan() || x2 > SERIES_MAX_X2 {
        let x = x2.sqrt();
        let (sn, cs) = x.sin_cos();
        return ((1.0 - cs) / x2, (x - sn) / (x2 * x));
    }
    let mut b = B_SERIES[SERIES_TERMS - 1];
    let mut c = C_SERIES[SERIES_TERMS - 1];
    for i in (0..SERIES_TERMS - 1).rev() {
        b = b * x2 + B_SERIES[i];
        c = c * x2 + C_SERIES[i];
    }
    (b, c)
}

/// R_x(θ₁) R_y(θ₂) R_z(θ₃) = R_start⁻¹ R_end (Eq. 4.4), angles in radians.
pub fn xyz_rotation(angles: &[f64; 3]) -> Matrix3<f64> {
    rot_x(angles[0]) * rot_y(angles[1]) * rot_z(angles[2])
}

/// The angles (θ₁, θ₂, θ₃) with R = R_x(θ₁) R_y(θ₂) R_z(θ₃), θ₁, θ₃ ∈ (−π, π], θ₂ ∈ [−π/2, π/2]
/// [rad]; the inverse of [`xyz_rotation`]. At gimbal lock (cos θ₂ ≈ 0) θ₃ = 0.
///
/// ```
/// use approx::assert_relative_eq;
/// use poe_ik::planners::csa::{xyz_angles, xyz_rotation};
/// let a = [0.3, -0.7, 2.0];
/// let b = xyz_angles(&xyz_rotation(&a));
/// for i in 0..3 {
///     assert_relative_eq!(a[i], b[i], epsilon = 1e-12);
/// }
/// ```
pub fn xyz_angles(r: &Matrix3<f64>) -> [f64; 3] {
    let cos2 = r[(0, 0)].hypot(r[(0, 1)]);
    let t2 = r[(0, 2)].atan2(cos2);
    if cos2 > 1e-12 {
        [(-r[(1, 2)]).atan2(r[(2, 2)]), t2, (-r[(0, 1)]).atan2(r[(0, 0)])]
    } else {
        [r[(2, 1)].atan2(r[(1, 1)]), t2, 0.0]
    }
}

/// An angle wrapped to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let w = a - TAU * (a / TAU).round();
    if w <= -PI { w + TAU } else { w }
}

/// The canonical angles of the rotation R_x(θ₁)R_y(θ₂)R_z(θ₃): θ₁, θ₃ ∈ (−π, π],
/// θ₂ ∈ [−π/2, π/2] (so (θ₁ + π, π − θ₂, θ₃ + π) and θ + 2πk map to the same triple).
pub fn canonical_angles(angles: &[f64; 3]) -> [f64; 3] {
    xyz_angles(&xyz_rotation(angles))
}

/// How the problem is sampled; `Default` is the thesis setting.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CsaProblemOptions {
    /// p_end [m]; `None` = the Bézier path's last control point.
    pub end_position: Option<Vector3<f64>>,
    /// Number n of samples of E (100).
    pub samples: usize,
    /// Time scaling that places the samples s_k = s(t_k) (quintic, Eq. 3.15).
    pub scaling: TimeScaling,
    /// Largest distance between the first control point and the start position [m]
    /// ([`START_TOLERANCE_M`]); ∞ (`"inf"` in a document) accepts any start.
    #[serde(with = "poe_core::serde_f64")]
    pub start_tolerance_m: f64,
}

impl Default for CsaProblemOptions {
    fn default() -> Self {
        CsaProblemOptions {
            end_position: None,
            samples: DEFAULT_SAMPLES,
            scaling: TimeScaling::Quintic,
            start_tolerance_m: START_TOLERANCE_M,
        }
    }
}

/// A CSA fitting problem: T_start, p_end, the Bézier path and its samples (see the
/// [module docs](self)). Immutable after construction; every evaluation is allocation-free.
#[derive(Clone, Debug, PartialEq)]
pub struct CsaProblem {
    t_start: Pose,
    p_end: Vector3<f64>,
    path: Bezier,
    scaling: TimeScaling,
    /// s_k, k = 0 … n − 1.
    s: Vec<f64>,
    /// R_startᵀ(B(s_k) − p_start): the Bézier samples in the start frame, by coordinate.
    target: [Vec<f64>; 3],
    /// R_startᵀ(p_end − p_start): the translation of T_start⁻¹T_end, independent of θ.
    d: Vector3<f64>,
    /// v_s⁽¹⁾ and v_s⁽²⁾ (Eq. 4.8–4.9): first and last non-zero control-polygon segments in {s}.
    seg_first: Vector3<f64>,
    seg_last: Vector3<f64>,
}

/// The screw log(T_start⁻¹T_end) = (w, v) of one θ, with [w]v and [w]²v for the closed-form
/// translation of exp6.
#[derive(Clone, Copy)]
pub(super) struct Screw {
    pub(super) phi: f64,
    pub(super) v: Vector3<f64>,
    pub(super) wv: Vector3<f64>,
    pub(super) wwv: Vector3<f64>,
}

impl Screw {
    pub(super) fn new(k: &Twist) -> Screw {
        let (w, v) = (angular(k), linear(k));
        let wv = w.cross(&v);
        Screw { phi: w.norm(), v, wv, wwv: w.cross(&wv) }
    }

    /// The translation of exp([K]s) (MR Prop. 3.25 with K = Sφ):
    /// s v + (1 − cos φs)/φ² [w]v + (φs − sin φs)/φ³ [w]²v, in the start frame [m].
    #[inline]
    pub(super) fn translation(&self, s: f64) -> Vector3<f64> {
        let s2 = s * s;
        let (b, c) = bc_series(self.phi * self.phi * s2);
        self.v * s + self.wv * (s2 * b) + self.wwv * (s2 * s * c)
    }
}

pub(super) fn check_finite(what: &'static str, x: &[f64]) -> Result<(), CsaError> {
    if poe_core::first_non_finite(x).is_none() { Ok(()) } else { Err(CsaError::NonFinite { what }) }
}

pub(super) fn vec3(p: &[f64]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

impl CsaProblem {
    /// The thesis setting: p_end = the path's last control point, n = 100 samples, quintic
    /// scaling ([`CsaProblemOptions::default`]).
    ///
    /// ```
    /// use poe_core::se3::Pose;
    /// use poe_ik::{path::bezier::Bezier, planners::csa::CsaProblem};
    /// // A straight path: the pure translation θ = 0 follows it exactly.
    /// let path = Bezier::from_points3(&[[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]]).unwrap();
    /// let problem = CsaProblem::new(Pose::IDENTITY, path).unwrap();
    /// assert!(problem.fitness(&[0.0; 3]) < 1e-15);
    /// assert!(problem.fitness(&[0.5, 0.0, 0.0]) < 1e-15); // a roll about the line: the same path
    /// assert!(problem.fitness(&[0.0, 0.5, 0.0]) > 0.01);
    /// ```
    ///
    /// # Errors
    /// As [`CsaProblem::with_options`].
    pub fn new(t_start: Pose, path: Bezier) -> Result<CsaProblem, CsaError> {
        CsaProblem::with_options(t_start, path, &CsaProblemOptions::default())
    }

    /// A problem with explicit sampling options.
    ///
    /// # Errors
    /// [`CsaError::NonFinite`] (T_start, p_end, tolerance), [`CsaError::NotARotation`],
    /// [`CsaError::PathDimension`] (d ≠ 3), [`CsaError::DegeneratePath`] (all control points
    /// equal), [`CsaError::TooFewSamples`] (n < 2) and [`CsaError::StartMismatch`].
    pub fn with_options(t_start: Pose, path: Bezier, options: &CsaProblemOptions) -> Result<CsaProblem, CsaError> {
        check_finite("the start rotation", t_start.rotation.as_slice())?;
        check_finite("the start position", t_start.translation.as_slice())?;
        let deviation = so3_deviation(&t_start.rotation);
        if deviation.is_nan() || deviation > ROTATION_TOLERANCE {
            return Err(CsaError::NotARotation { deviation });
        }
        if path.dim() != 3 {
            return Err(CsaError::PathDimension { dim: path.dim() });
        }
        let points: Vec<Vector3<f64>> = path.control_points().map(vec3).collect();
        // First and last non-zero segments of the control polygon (Eq. 4.8–4.9).
        let seg_first = points.windows(2).map(|w| w[1] - w[0]).find(|v| v.norm() > 0.0);
        let seg_last = points.windows(2).rev().map(|w| w[1] - w[0]).find(|v| v.norm() > 0.0);
        let (Some(seg_first), Some(seg_last)) = (seg_first, seg_last) else {
            return Err(CsaError::DegeneratePath);
        };
        if options.samples < 2 {
            return Err(CsaError::TooFewSamples { samples: options.samples });
        }
        if options.start_tolerance_m.is_nan() {
            return Err(CsaError::NonFinite { what: "the start tolerance" });
        }
        let p_start = t_start.translation;
        let distance = (points[0] - p_start).norm();
        if distance.is_nan() || distance > options.start_tolerance_m {
            return Err(CsaError::StartMismatch { distance, tolerance: options.start_tolerance_m });
        }
        let p_end = options.end_position.unwrap_or(points[points.len() - 1]);
        check_finite("the end position", p_end.as_slice())?;
        let n = options.samples;
        let rt = t_start.rotation.transpose();
        let mut s = Vec::with_capacity(n);
        let mut target = [Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n)];
        let mut b = [0.0; 3];
        for k in 0..n {
            let t = k as f64 / (n - 1) as f64;
            let sk = options.scaling.eval(t, 1.0).s;
            path.eval_into(sk, &mut b).expect("the path is 3-D");
            s.push(sk);
            let q = rt * (Vector3::from(b) - p_start);
            for i in 0..3 {
                target[i].push(q[i]);
            }
        }
        let d = rt * (p_end - p_start);
        Ok(CsaProblem { t_start, p_end, path, scaling: options.scaling, s, target, d, seg_first, seg_last })
    }

    /// T_start.
    pub fn t_start(&self) -> &Pose {
        &self.t_start
    }

    /// p_end [m].
    pub fn p_end(&self) -> &Vector3<f64> {
        &self.p_end
    }

    /// The Bézier path.
    pub fn path(&self) -> &Bezier {
        &self.path
    }

    /// The time scaling that places the samples.
    pub fn scaling(&self) -> TimeScaling {
        self.scaling
    }

    /// The samples s_k = s(t_k) (n values from 0 to 1).
    pub fn sample_params(&self) -> &[f64] {
        &self.s
    }

    /// n.
    pub fn samples(&self) -> usize {
        self.s.len()
    }

    /// R_end = R_start R_x(θ₁) R_y(θ₂) R_z(θ₃) (Eq. 4.4).
    pub fn end_rotation(&self, angles: &[f64; 3]) -> Matrix3<f64> {
        self.t_start.rotation * xyz_rotation(angles)
    }

    /// T_end = (R_end, p_end).
    pub fn end_pose(&self, angles: &[f64; 3]) -> Pose {
        Pose::new(self.end_rotation(angles), self.p_end)
    }

    /// The exponential coordinates log(T_start⁻¹T_end) = (ω̂φ, vφ) of the screw (Eq. 4.2), in the
    /// start frame.
    pub fn screw(&self, angles: &[f64; 3]) -> Twist {
        log6(&Pose::new(xyz_rotation(angles), self.d))
    }

    /// T(s) = T_start exp(log(T_start⁻¹T_end) s) (Eq. 4.2), by poe-core's exp6.
    pub fn pose_at(&self, angles: &[f64; 3], s: f64) -> Pose {
        self.t_start.mul(&exp6(&self.screw(angles), s))
    }

    /// E = √(Σ_k ‖p_CSA(s_k) − B(s_k)‖²) (Eq. 4.12) [m]; never allocates. NaN angles give NaN.
    pub fn fitness(&self, angles: &[f64; 3]) -> f64 {
        self.fitness_rotation(&xyz_rotation(angles))
    }

    /// E for R_start⁻¹R_end = `r_rel`.
    pub(super) fn fitness_rotation(&self, r_rel: &Matrix3<f64>) -> f64 {
        let screw = self.screw_rotation(r_rel);
        let (v, wv, wwv) = (screw.v, screw.wv, screw.wwv);
        let phi2 = screw.phi * screw.phi;
        let n = self.s.len();
        let (s, qx, qy, qz) = (&self.s[..n], &self.target[0][..n], &self.target[1][..n], &self.target[2][..n]);
        let residual2 = |i: usize, b: f64, c: f64| {
            let si = s[i];
            let s2 = si * si;
            let (fb, fc) = (s2 * b, s2 * si * c);
            let rx = si * v.x + fb * wv.x + fc * wwv.x - qx[i];
            let ry = si * v.y + fb * wv.y + fc * wwv.y - qy[i];
            let rz = si * v.z + fb * wv.z + fc * wwv.z - qz[i];
            rx * rx + ry * ry + rz * rz
        };
        // Four samples at a time: four independent Horner chains and sums, which the compiler
        // interleaves (or vectorises). The remainder goes one by one.
        let mut acc = [0.0; 4];
        let n4 = n / 4 * 4;
        for base in (0..n4).step_by(4) {
            let mut x2 = [0.0; 4];
            for j in 0..4 {
                x2[j] = phi2 * s[base + j] * s[base + j];
            }
            if !x2.iter().all(|&x| x <= SERIES_MAX_X2) {
                // Not reached for principal screws (φ ≤ π) unless θ is NaN.
                for j in 0..4 {
                    let (b, c) = bc_series(x2[j]);
                    acc[j] += residual2(base + j, b, c);
                }
                continue;
            }
            let mut b = [B_SERIES[SERIES_TERMS - 1]; 4];
            let mut c = [C_SERIES[SERIES_TERMS - 1]; 4];
            for t in (0..SERIES_TERMS - 1).rev() {
                for j in 0..4 {
                    b[j] = b[j] * x2[j] + B_SERIES[t];
                    c[j] = c[j] * x2[j] + C_SERIES[t];
                }
            }
            for j in 0..4 {
                acc[j] += residual2(base + j, b[j], c[j]);
            }
        }
        for i in n4..n {
            let (b, c) = bc_series(phi2 * s[i] * s[i]);
            acc[0] += residual2(i, b, c);
        }
        ((acc[0] + acc[1]) + (acc[2] + acc[3])).sqrt()
    }

    pub(super) fn screw_rotation(&self, r_rel: &Matrix3<f64>) -> Screw {
        Screw::new(&log6(&Pose::new(*r_rel, self.d)))
    }

    pub(super) fn target_point(&self, k: usize) -> Vector3<f64> {
        Vector3::new(self.target[0][k], self.target[1][k], self.target[2][k])
    }

    /// The 3n residuals p_CSA(s_k) − B(s_k) (in the start frame's axes) for R_start⁻¹R_end =
    /// `r_rel`, written into `out`.
    pub(super) fn residuals_rotation_into(&self, r_rel: &Matrix3<f64>, out: &mut [f64]) {
        let screw = self.screw_rotation(r_rel);
        for (k, &s) in self.s.iter().enumerate() {
            let r = screw.translation(s) - self.target_point(k);
            out[3 * k..3 * k + 3].copy_from_slice(r.as_slice());
        }
    }

    /// The CSA positions p_CSA(s_k) in {s} [m] (n points, for plots and reports).
    pub fn csa_points(&self, angles: &[f64; 3]) -> Vec<Vector3<f64>> {
        let screw = Screw::new(&self.screw(angles));
        self.s.iter().map(|&s| self.t_start.transform_point(&screw.translation(s))).collect()
    }

    /// The Bézier samples B(s_k) in {s} [m].
    pub fn bezier_points(&self) -> Vec<Vector3<f64>> {
        (0..self.samples()).map(|k| self.t_start.transform_point(&self.target_point(k))).collect()
    }

    /// The direction-matching guess of Eq. 4.8–4.11.
    ///
    /// With a = R_start⁻¹v_s⁽¹⁾ (Eq. 4.8, the first control-polygon segment in the start frame) and
    /// b = R_start⁻¹v_s⁽²⁾ (the last segment, in start-frame axes), Eq. 4.11 reads
    /// a = (R_x R_y R_z)ᵀ b. A rotation keeps lengths, so it holds exactly only when ‖a‖ = ‖b‖;
    /// otherwise the least-squares residual ‖a − Rᵀb‖ is at least |‖a‖ − ‖b‖|, reached by every R
    /// with R â = b̂ — a one-parameter family (any extra turn about b̂). This picks the *minimal*
    /// rotation taking â to b̂ (about â × b̂ by the angle between them; a half turn about an axis
    /// ⊥ â if they are opposite), expressed as XYZ angles by [`xyz_angles`]. Zero segments are
    /// skipped (the first/last non-zero ones are used).
    pub fn direction_guess(&self) -> DirectionGuess {
        let rt = self.t_start.rotation.transpose();
        let a = rt * self.seg_first;
        let b = rt * self.seg_last;
        let (ah, bh) = (a.normalize(), b.normalize());
        let axis = ah.cross(&bh);
        let (sn, cs) = (axis.norm(), ah.dot(&bh));
        let r = if sn > 1e-12 {
            exp3(&(axis * (sn.atan2(cs) / sn)))
        } else if cs > 0.0 {
            Matrix3::identity()
        } else {
            // Opposite: a half turn about an axis ⊥ â (â × the least-aligned basis vector).
            let i = ah.iamin();
            let e = Vector3::ith(i, 1.0);
            exp3(&(ah.cross(&e).normalize() * PI))
        };
        let angles_rad = xyz_angles(&r);
        let r_rel = xyz_rotation(&angles_rad);
        let residual = (a - r_rel.transpose() * b).norm();
        let direction_residual = (r_rel * ah - bh).norm();
        DirectionGuess {
            angles_rad,
            fitness: self.fitness(&angles_rad),
            residual_m: residual,
            min_residual_m: (a.norm() - b.norm()).abs(),
            direction_residual,
        }
    }

    /// The CSA motion of `angles` as a trajectory for IK: [`PathLaw::Screw`] from T_start to T_end
    /// over `duration` [s] with `scaling`. The orientation law is the slerp R_start → R_end, which
    /// is the rotation part of the screw motion itself (the screw law ignores it).
    ///
    /// # Errors
    /// [`CsaError::InvalidOption`] if `duration` is not positive and finite, or
    /// [`CsaError::NonFinite`] for non-finite angles.
    pub fn trajectory(
        &self,
        angles: &[f64; 3],
        duration: f64,
        scaling: TimeScaling,
    ) -> Result<CartesianTrajectory, CsaError> {
        if !(duration > 0.0 && duration.is_finite()) {
            return Err(CsaError::InvalidOption {
                what: "duration",
                value: duration,
                expected: "positive and finite [s]",
            });
        }
        check_finite("the CSA angles", angles)?;
        let to = self.end_pose(angles);
        Ok(CartesianTrajectory {
            path: PathLaw::Screw { from: self.t_start, to },
            orientation: OrientationLaw::Slerp { from: self.t_start.rotation, to: to.rotation },
            duration,
            scaling,
        })
    }
}

/// The Eq. 4.11 guess ([`CsaProblem::direction_guess`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DirectionGuess {
    /// (θ₁, θ₂, θ₃) [rad].
    pub angles_rad: [f64; 3],
    /// E at the guess (Eq. 4.12) [m].
    pub fitness: f64,
    /// ‖R_start⁻¹v_s⁽¹⁾ − R_end⁻¹v_s⁽²⁾‖, the residual of Eq. 4.11 [m].
    pub residual_m: f64,
    /// |‖v_s⁽¹⁾‖ − ‖v_s⁽²⁾‖|, the smallest residual any R_end can reach [m].
    pub min_residual_m: f64,
    /// ‖R_rel â − b̂‖ for the unit segments: 0 up to rounding.
    pub direction_residual: f64,
}

/// Which method produced a [`CsaFit`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CsaMethod {
    /// Particle swarm (Eq. 4.13–4.15).
    Pso,
    /// Tabular Q-learning (§4.2).
    QLearning,
    /// Deep Q-network (§4.2, Table 4.1).
    Dqn,
    /// Dense grid search and Levenberg–Marquardt ([`super::reference_optimum`]).
    Reference,
}

impl CsaMethod {
    /// A short lowercase name ("pso", "q-learning", "dqn", "reference").
    pub fn name(self) -> &'static str {
        match self {
            CsaMethod::Pso => "pso",
            CsaMethod::QLearning => "q-learning",
            CsaMethod::Dqn => "dqn",
            CsaMethod::Reference => "reference",
        }
    }
}

impl std::fmt::Display for CsaMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The result of a CSA solver.
#[derive(Clone, Debug, PartialEq)]
pub struct CsaFit {
    /// The best (θ₁, θ₂, θ₃) found, as [`canonical_angles`] [rad].
    pub angles_rad: [f64; 3],
    /// E at `angles_rad` (Eq. 4.12) [m].
    pub fitness: f64,
    /// E where the solver started [m]: the best initial particle (PSO), the initial θ (Q-learning,
    /// DQN), the best grid point (reference).
    pub start_fitness: f64,
    /// Iterations run: swarm updates (PSO), agent steps (Q-learning, DQN), Levenberg–Marquardt
    /// steps (reference).
    pub iterations: usize,
    /// Evaluations of E (for PSO, particles × (iterations + 1)).
    pub evaluations: usize,
    /// Best E so far after each iteration (entry 0 = the start) [m].
    pub history: Vec<f64>,
    /// Whether the solver's convergence test stopped it (false: its iteration cap did).
    pub converged: bool,
    /// Wall-clock time of the solver [s] (problem construction excluded).
    pub compute_time_s: f64,
    /// The method.
    pub solver: CsaMethod,
}

impl CsaFit {
    /// The fitted CSA motion as a trajectory ([`CsaProblem::trajectory`]).
    ///
    /// # Errors
    /// As [`CsaProblem::trajectory`].
    pub fn trajectory(
        &self,
        problem: &CsaProblem,
        duration: f64,
        scaling: TimeScaling,
    ) -> Result<CartesianTrajectory, CsaError> {
        problem.trajectory(&self.angles_rad, duration, scaling)
    }

    /// The optimality gap E − E_ref against a reference fit [m] (negative if this fit is better).
    pub fn gap(&self, reference: &CsaFit) -> f64 {
        self.fitness - reference.fitness
    }
}

/// Sample variance (divisor m − 1, MATLAB's `var`) of `x`; 0 for fewer than 2 values.
pub(super) fn variance(x: impl Iterator<Item = f64> + Clone) -> f64 {
    let (m, sum) = x.clone().fold((0usize, 0.0), |(m, s), v| (m + 1, s + v));
    if m < 2 {
        return 0.0;
    }
    let mean = sum / m as f64;
    x.map(|v| (v - mean) * (v - mean)).sum::<f64>() / (m - 1) as f64
}

pub(super) fn check_option(what: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<(), CsaError> {
    if ok && !value.is_nan() { Ok(()) } else { Err(CsaError::InvalidOption { what, value, expected }) }
}
