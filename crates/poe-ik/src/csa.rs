//! Constant-screw-axis (CSA) trajectories fitted to a Bézier path (ch. 4).
//!
//! The tool starts at a known pose T_start and must end at a known position p_end with a free
//! end orientation. Every choice of R_end gives one constant-screw-axis motion (Eq. 4.2)
//!
//! T(s) = T_start exp(log(T_start⁻¹ T_end) s),  s ∈ [0, 1],
//!
//! with R_end = R_start R_x(θ₁) R_y(θ₂) R_z(θ₃) (Eq. 4.4–4.7), so the three angles θ select the
//! screw. The module finds the θ whose CSA path is closest to a Bézier path B (§4.1.1), measured
//! by the fitness E of Eq. 4.12, with the thesis's three solvers — PSO (Eq. 4.13–4.15), tabular
//! Q-learning and DQN (§4.2) — plus a reference optimum (dense grid and Levenberg–Marquardt) to
//! measure their optimality gap, and the direction-matching guess of Eq. 4.8–4.11.
//!
//! # Readings of the text
//! - **Samples.** The thesis does not say where its n points lie. Here t_k = k t_f/(n − 1),
//!   k = 0 … n − 1, is a uniform time grid and s_k = s(t_k) the time scaling there (quintic by
//!   default, Eq. 3.15), so s_k does not depend on t_f. Both paths are evaluated at the same s_k:
//!   the CSA pose T(s_k) of Eq. 4.2 and the Bézier point B(s_k) (the Bézier parameter runs with s,
//!   as in [`crate::task_file`]). E therefore compares the two *trajectories* sample by sample,
//!   and the quintic scaling, which puts more samples near both ends, weights the ends more.
//! - **Fitness (Eq. 4.12).** With P_a, P_d ∈ ℝ³ˣⁿ the CSA and Bézier points and ξ the column
//!   norms, E = √(ξ(P_a − P_d) ξ(P_a − P_d)ᵀ) = √(Σ_k ‖p_CSA(s_k) − B(s_k)‖²) [m]. E grows like
//!   √n: E/√n is the RMS distance.
//! - **E depends on θ only through R_x R_y R_z**, so it is 2π-periodic in each angle, and
//!   (θ₁ + π, π − θ₂, θ₃ + π) gives the same rotation: θ₁, θ₃ ∈ [−π, π), θ₂ ∈ [−π/2, π/2] cover
//!   every screw. Where the rotation angle of R_x R_y R_z reaches π the logarithm switches between
//!   the two screws ±ω̂ and E jumps; the solvers never rely on continuity there. Fits report the
//!   canonical triple ([`canonical_angles`]: θ₁, θ₃ ∈ (−π, π], θ₂ ∈ [−π/2, π/2]).
//! - **Eq. 4.11** R_start⁻¹ v_s⁽¹⁾ = R_end⁻¹ v_s⁽²⁾ can only hold exactly when the first and last
//!   control-polygon segments are equally long; see [`CsaProblem::direction_guess`].
//!
//! # Cost
//! [`CsaProblem::fitness`] never allocates: the Bézier points are precomputed in the start frame,
//! the logarithm is taken once per θ, and each sample costs the translation part of exp6 in closed
//! form, (1 − cos x)/x² and (x − sin x)/x³ by a 14-term series (no trigonometric call). About
//! 2–3 µs per evaluation for n = 100 in release builds on the 2-core test machine; a PSO fit
//! (≈ 20–50 sweeps of 125 particles) takes 5–20 ms, 60 ms when it runs to the 200-sweep cap.
//!
//! # Results (`cargo run --release -p poe-ik --example csa_compare`)
//! PSO lands within 4e-6 m of the reference optimum on every path tried; Q-learning does as well
//! when its random start lies in the right basin, and its step δθ = 0.1° bounds its accuracy; DQN
//! with the Table 4.1 settings rarely meets the var(E) rule within 6000 steps.

use crate::bezier::Bezier;
use crate::learn::{DiscreteState, DqnAgent, DqnConfig, Environment, Epsilon, LearnError, Step, TabularQ};
use crate::rng::SplitMix64;
use crate::si_poe::constriction;
use crate::time_scaling::TimeScaling;
use crate::trajectory::{CartesianTrajectory, OrientationLaw, PathLaw};
use nalgebra::{Matrix3, Vector3};
use poe_core::se3::{Pose, Twist, angular, exp6, linear, log6};
use poe_core::so3::{exp3, so3_deviation};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};
use std::time::Instant;

/// Default number n of samples of E (Eq. 4.12).
pub const DEFAULT_SAMPLES: usize = 100;

/// How far the first Bézier control point may lie from the start position [m] (as the path files'
/// [`crate::task_file::START_TOLERANCE_M`]).
pub const START_TOLERANCE_M: f64 = 1e-3;

/// Largest ‖RᵀR − 1‖ accepted for R_start (poe-core's rotation tolerance).
pub const ROTATION_TOLERANCE: f64 = poe_core::tolerance::ROTATION;

/// Terms of the series of (1 − cos x)/x² and (x − sin x)/x³ in [`bc_series`].
const SERIES_TERMS: usize = 14;

/// Largest x² for which [`bc_series`] is used: π² (with a margin for rounding), the range every
/// CSA sample falls in (φ ≤ π for the principal logarithm, s ∈ [0, 1]).
const SERIES_MAX_X2: f64 = 9.9;

/// (−1)ᵏ/(2k + offset)!, k = 0 … [`SERIES_TERMS`] − 1.
const fn alternating_inverse_factorials(offset: u32) -> [f64; SERIES_TERMS] {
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

const B_SERIES: [f64; SERIES_TERMS] = alternating_inverse_factorials(2);
const C_SERIES: [f64; SERIES_TERMS] = alternating_inverse_factorials(3);

/// (b, c) = ((1 − cos x)/x², (x − sin x)/x³) from x² by their Taylor series
/// Σ (−1)ᵏ x²ᵏ/(2k + 2)! and Σ (−1)ᵏ x²ᵏ/(2k + 3)! in Horner form: no trigonometric call and no
/// cancellation near 0. For x² ≤ π² the first omitted terms are below 1e-16 relative and the
/// alternating sums lose at most a few ulps. Larger x² falls back to sin/cos.
#[inline]
fn bc_series(x2: f64) -> (f64, f64) {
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

/// Why a CSA problem could not be built or solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CsaError {
    /// An input holds NaN or ±∞.
    #[error("{what} is not finite")]
    NonFinite { what: &'static str },
    /// R_start is not a rotation.
    #[error("the start rotation is not in SO(3): deviation {deviation:e} > {ROTATION_TOLERANCE:e}")]
    NotARotation { deviation: f64 },
    /// The path is not a curve in ℝ³.
    #[error("the Bézier path must be in R^3, got dimension {dim}")]
    PathDimension { dim: usize },
    /// All control points coincide (or the path has one control point): no direction, no path.
    #[error("the Bézier path is degenerate: its control points all coincide")]
    DegeneratePath,
    /// Fewer than two samples.
    #[error("E needs at least 2 samples, got {samples}")]
    TooFewSamples { samples: usize },
    /// The path does not start at the start pose's position.
    #[error(
        "the Bézier path starts {distance:.6} m from the start position (tolerance {tolerance} m): its first control point must be the tool position at the start"
    )]
    StartMismatch { distance: f64, tolerance: f64 },
    /// A solver option is out of range.
    #[error("option {what} = {value} is invalid: {expected}")]
    InvalidOption { what: &'static str, value: f64, expected: &'static str },
    /// The learner refused its configuration.
    #[error(transparent)]
    Learner(#[from] LearnError),
}

/// R_x(θ₁) (Eq. 4.5).
pub fn rot_x(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// R_y(θ₂) (Eq. 4.6).
pub fn rot_y(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// R_z(θ₃) (Eq. 4.7).
pub fn rot_z(t: f64) -> Matrix3<f64> {
    let (s, c) = t.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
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
/// use poe_ik::csa::{xyz_angles, xyz_rotation};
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
#[derive(Clone, Debug, PartialEq)]
pub struct CsaProblemOptions {
    /// p_end [m]; `None` = the Bézier path's last control point.
    pub end_position: Option<Vector3<f64>>,
    /// Number n of samples of E (100).
    pub samples: usize,
    /// Time scaling that places the samples s_k = s(t_k) (quintic, Eq. 3.15).
    pub scaling: TimeScaling,
    /// Largest distance between the first control point and the start position [m]
    /// ([`START_TOLERANCE_M`]); ∞ accepts any start.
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
struct Screw {
    phi: f64,
    v: Vector3<f64>,
    wv: Vector3<f64>,
    wwv: Vector3<f64>,
}

impl Screw {
    fn new(k: &Twist) -> Screw {
        let (w, v) = (angular(k), linear(k));
        let wv = w.cross(&v);
        Screw { phi: w.norm(), v, wv, wwv: w.cross(&wv) }
    }

    /// The translation of exp([K]s) (MR Prop. 3.25 with K = Sφ):
    /// s v + (1 − cos φs)/φ² [w]v + (φs − sin φs)/φ³ [w]²v, in the start frame [m].
    #[inline]
    fn translation(&self, s: f64) -> Vector3<f64> {
        let s2 = s * s;
        let (b, c) = bc_series(self.phi * self.phi * s2);
        self.v * s + self.wv * (s2 * b) + self.wwv * (s2 * s * c)
    }
}

fn check_finite(what: &'static str, x: &[f64]) -> Result<(), CsaError> {
    if x.iter().all(|v| v.is_finite()) { Ok(()) } else { Err(CsaError::NonFinite { what }) }
}

fn vec3(p: &[f64]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

impl CsaProblem {
    /// The thesis setting: p_end = the path's last control point, n = 100 samples, quintic
    /// scaling ([`CsaProblemOptions::default`]).
    ///
    /// ```
    /// use poe_core::se3::Pose;
    /// use poe_ik::{bezier::Bezier, csa::CsaProblem};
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
    fn fitness_rotation(&self, r_rel: &Matrix3<f64>) -> f64 {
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

    fn screw_rotation(&self, r_rel: &Matrix3<f64>) -> Screw {
        Screw::new(&log6(&Pose::new(*r_rel, self.d)))
    }

    fn target_point(&self, k: usize) -> Vector3<f64> {
        Vector3::new(self.target[0][k], self.target[1][k], self.target[2][k])
    }

    /// The 3n residuals p_CSA(s_k) − B(s_k) (in the start frame's axes) for R_start⁻¹R_end =
    /// `r_rel`, written into `out`.
    fn residuals_rotation_into(&self, r_rel: &Matrix3<f64>, out: &mut [f64]) {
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CsaMethod {
    /// Particle swarm (Eq. 4.13–4.15).
    Pso,
    /// Tabular Q-learning (§4.2).
    QLearning,
    /// Deep Q-network (§4.2, Table 4.1).
    Dqn,
    /// Dense grid search and Levenberg–Marquardt ([`reference_optimum`]).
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
fn variance(x: impl Iterator<Item = f64> + Clone) -> f64 {
    let (m, sum) = x.clone().fold((0usize, 0.0), |(m, s), v| (m + 1, s + v));
    if m < 2 {
        return 0.0;
    }
    let mean = sum / m as f64;
    x.map(|v| (v - mean) * (v - mean)).sum::<f64>() / (m - 1) as f64
}

fn check_option(what: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<(), CsaError> {
    if ok && !value.is_nan() { Ok(()) } else { Err(CsaError::InvalidOption { what, value, expected }) }
}

// ---------------------------------------------------------------------------------------------
// PSO (§4.2, Eq. 4.13–4.15)
// ---------------------------------------------------------------------------------------------

/// PSO options; `Default` is §4.2.
#[derive(Clone, Debug, PartialEq)]
pub struct PsoOptions {
    /// Grid points per axis of the initial swarm (5: 5³ = 125 particles, Fig. 4.2).
    pub grid_per_axis: usize,
    /// Half-width of the initial grid [rad] (π/2: ±90°).
    pub grid_half_range_rad: f64,
    /// Initial velocities are uniform in ±this per component [rad] (π/4, the grid step; the thesis
    /// says only "randomly").
    pub init_speed_rad: f64,
    /// Inertia ω (1).
    pub inertia: f64,
    /// Cognitive c₁ (2).
    pub c1: f64,
    /// Social c₂ (2.5).
    pub c2: f64,
    /// Apply the constriction κ of Eq. 4.15 (true; κ = 0.5 for c₁ + c₂ = 4.5). false: κ = 1.
    pub constriction: bool,
    /// Draw r₁, r₂ per angle (false: one scalar each per particle and iteration, as Eq. 4.13 is
    /// printed).
    pub random_per_dimension: bool,
    /// Most swarm updates (200).
    pub max_iterations: usize,
    /// Stop when the variance of E over the swarm in an iteration is below this (1e-7) [m²].
    pub variance_tol: f64,
    /// Evaluate the particles of a sweep on rayon's threads (false). The random numbers are still
    /// drawn in particle order first, so the result is bit-identical to the serial run.
    pub parallel: bool,
}

impl Default for PsoOptions {
    fn default() -> Self {
        PsoOptions {
            grid_per_axis: 5,
            grid_half_range_rad: FRAC_PI_2,
            init_speed_rad: FRAC_PI_4,
            inertia: 1.0,
            c1: 2.0,
            c2: 2.5,
            constriction: true,
            random_per_dimension: false,
            max_iterations: 200,
            variance_tol: 1e-7,
            parallel: false,
        }
    }
}

/// One PSO particle: position x and velocity v [rad], E(x), personal best, and this sweep's r₁, r₂.
struct Particle {
    x: [f64; 3],
    v: [f64; 3],
    e: f64,
    pb: [f64; 3],
    pb_e: f64,
    r: [f64; 6],
}

/// The particle with the lowest personal best (the first on ties).
fn best(swarm: &[Particle]) -> &Particle {
    swarm.iter().fold(&swarm[0], |b, p| if p.pb_e < b.pb_e { p } else { b })
}

/// Fits θ by particle swarm optimisation (§4.2): particles x_i start on a
/// `grid_per_axis`³ grid over ±`grid_half_range_rad`, with random velocities, and move by
///
/// v_i ← κ[ω v_i + c₁r₁(PB_i − x_i) + c₂r₂(GB − x_i)],  x_i ← x_i + v_i  (Eq. 4.13–4.14),
///
/// κ = 2/|2 − φ − √(φ² − 4φ)|, φ = c₁ + c₂ > 4 (Eq. 4.15, [`crate::si_poe::constriction`]),
/// until var(E) over the swarm < `variance_tol` or `max_iterations`. The global best is updated
/// after each sweep of the swarm (synchronous); positions are unbounded (E is 2π-periodic).
/// Single-threaded and deterministic for a given `seed`.
///
/// # Errors
/// [`CsaError::InvalidOption`] for an empty grid, negative or non-finite coefficients, or
/// `constriction` with c₁ + c₂ ≤ 4.
pub fn fit_pso(problem: &CsaProblem, options: &PsoOptions, seed: u64) -> Result<CsaFit, CsaError> {
    let o = options;
    check_option("grid_per_axis", o.grid_per_axis as f64, o.grid_per_axis >= 1, "at least 1")?;
    for (what, v) in [("grid_half_range_rad", o.grid_half_range_rad), ("init_speed_rad", o.init_speed_rad)] {
        check_option(what, v, v >= 0.0 && v.is_finite(), "non-negative and finite")?;
    }
    for (what, v) in [("inertia", o.inertia), ("c1", o.c1), ("c2", o.c2)] {
        check_option(what, v, v >= 0.0 && v.is_finite(), "non-negative and finite")?;
    }
    check_option("variance_tol", o.variance_tol, o.variance_tol >= 0.0, "non-negative")?;
    let kappa = if o.constriction {
        constriction(o.c1, o.c2).ok_or(CsaError::InvalidOption {
            what: "c1 + c2",
            value: o.c1 + o.c2,
            expected: "greater than 4 for the constriction factor (Eq. 4.15)",
        })?
    } else {
        1.0
    };
    let start = Instant::now();
    let mut rng = SplitMix64::new(seed);
    let g = o.grid_per_axis;
    let coord = |i: usize| {
        if g == 1 { 0.0 } else { -o.grid_half_range_rad + 2.0 * o.grid_half_range_rad * i as f64 / (g - 1) as f64 }
    };
    let m = g * g * g;
    let mut swarm = Vec::with_capacity(m);
    for i in 0..g {
        for j in 0..g {
            for k in 0..g {
                let x = [coord(i), coord(j), coord(k)];
                let v = [rng.sym(o.init_speed_rad), rng.sym(o.init_speed_rad), rng.sym(o.init_speed_rad)];
                let e = problem.fitness(&x);
                swarm.push(Particle { x, v, e, pb: x, pb_e: e, r: [0.0; 6] });
            }
        }
    }
    let (mut gb, mut gb_e) = {
        let b = best(&swarm);
        (b.pb, b.pb_e)
    };
    let start_fitness = gb_e;
    let mut history = Vec::with_capacity(o.max_iterations + 1);
    history.push(gb_e);
    let mut iterations = 0;
    let mut converged = false;
    while iterations < o.max_iterations {
        iterations += 1;
        // r₁, r₂ (three of each with `random_per_dimension`), drawn in particle order.
        for p in swarm.iter_mut() {
            let (r1, r2) = (rng.unit(), rng.unit());
            p.r = [r1, r1, r1, r2, r2, r2];
            if o.random_per_dimension {
                for d in 1..3 {
                    (p.r[d], p.r[3 + d]) = (rng.unit(), rng.unit());
                }
            }
        }
        // Eq. 4.13–4.14, then E and the personal best; the global best is updated after the sweep.
        let update = |p: &mut Particle| {
            for d in 0..3 {
                p.v[d] = kappa
                    * (o.inertia * p.v[d] + o.c1 * p.r[d] * (p.pb[d] - p.x[d]) + o.c2 * p.r[3 + d] * (gb[d] - p.x[d]));
                p.x[d] += p.v[d];
            }
            p.e = problem.fitness(&p.x);
            if p.e < p.pb_e {
                (p.pb, p.pb_e) = (p.x, p.e);
            }
        };
        if o.parallel {
            use rayon::prelude::*;
            swarm.par_iter_mut().for_each(update);
        } else {
            swarm.iter_mut().for_each(update);
        }
        let b = best(&swarm);
        if b.pb_e < gb_e {
            (gb, gb_e) = (b.pb, b.pb_e);
        }
        history.push(gb_e);
        if variance(swarm.iter().map(|p| p.e)) < o.variance_tol {
            converged = true;
            break;
        }
    }
    let angles_rad = canonical_angles(&gb);
    Ok(CsaFit {
        fitness: problem.fitness(&angles_rad),
        angles_rad,
        start_fitness,
        iterations,
        evaluations: m * (iterations + 1),
        history,
        converged,
        compute_time_s: start.elapsed().as_secs_f64(),
        solver: CsaMethod::Pso,
    })
}

// ---------------------------------------------------------------------------------------------
// Reference optimum: dense grid + Levenberg–Marquardt
// ---------------------------------------------------------------------------------------------

/// Options of [`reference_optimum`].
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceOptions {
    /// Grid points in θ₁ ∈ [−π, π), θ₂ ∈ [−π/2, π/2] and θ₃ ∈ [−π, π) ([48, 25, 48]: 7.5° steps,
    /// 57 600 evaluations; this box covers every rotation, see the [module docs](self)).
    pub grid: [usize; 3],
    /// Best grid local minima polished by Levenberg–Marquardt (8), plus the Eq. 4.11 guess.
    pub polish_starts: usize,
    /// Most Levenberg–Marquardt steps per start (200).
    pub max_lm_iterations: usize,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        ReferenceOptions { grid: [48, 25, 48], polish_starts: 8, max_lm_iterations: 200 }
    }
}

/// Radius of the ball of principal screw rotations the reference polishes in: just inside π, so
/// that the principal logarithm of every point is the point itself (on the sphere |ω| = π it
/// would pick one of ±ω̂).
const BALL_RADIUS: f64 = PI * (1.0 - 1e-12);

/// ω(u) = ρ sin(|u|) û with ρ = [`BALL_RADIUS`]: a smooth map of ℝ³ onto the ball |ω| ≤ ρ that
/// folds at |u| = π/2, so a minimum on the boundary of the ball is an interior stationary point in
/// u (Levenberg–Marquardt in the XYZ angles stalls there, where E jumps between the two screws of
/// a half turn).
fn omega_of_u(u: &[f64; 3]) -> Vector3<f64> {
    let u = Vector3::from(*u);
    let n = u.norm();
    let sinc = if n < 1e-4 { 1.0 - n * n / 6.0 } else { n.sin() / n };
    u * (BALL_RADIUS * sinc)
}

/// A u with ω(u) = `omega` (|u| ≤ π/2; |ω| is clamped to the ball).
fn u_of_omega(omega: &Vector3<f64>) -> [f64; 3] {
    let m = omega.norm();
    if m == 0.0 {
        return [0.0; 3];
    }
    let n = (m / BALL_RADIUS).min(1.0).asin();
    (omega * (n / m)).into()
}

/// Minimises ½‖r(u)‖² = ½E² over u from `u0` by Levenberg–Marquardt (Marquardt's diagonal
/// scaling) with a central-difference Jacobian of the 3n residuals r(u) of the rotation
/// exp([ω(u)]). Returns (u, E, steps, evaluations).
fn levenberg_marquardt(problem: &CsaProblem, u0: [f64; 3], max_iter: usize) -> ([f64; 3], f64, usize, usize) {
    const H: f64 = 1e-6;
    let residuals = |u: &[f64; 3], out: &mut [f64]| problem.residuals_rotation_into(&exp3(&omega_of_u(u)), out);
    let len = 3 * problem.samples();
    let mut r = vec![0.0; len];
    let mut rp = vec![0.0; len];
    let mut rm = vec![0.0; len];
    let mut jac = [vec![0.0; len], vec![0.0; len], vec![0.0; len]];
    let mut x = u0;
    residuals(&x, &mut r);
    let mut cost: f64 = r.iter().map(|v| v * v).sum();
    let mut evals = 1;
    let mut lambda = 1e-3;
    let mut steps = 0;
    while steps < max_iter && cost.is_finite() {
        steps += 1;
        for d in 0..3 {
            let (mut xp, mut xm) = (x, x);
            xp[d] += H;
            xm[d] -= H;
            residuals(&xp, &mut rp);
            residuals(&xm, &mut rm);
            for k in 0..len {
                jac[d][k] = (rp[k] - rm[k]) / (2.0 * H);
            }
        }
        evals += 6;
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for a in 0..3 {
            jtr[a] = jac[a].iter().zip(&r).map(|(j, r)| j * r).sum();
            for b in a..3 {
                let v: f64 = jac[a].iter().zip(&jac[b]).map(|(p, q)| p * q).sum();
                jtj[(a, b)] = v;
                jtj[(b, a)] = v;
            }
        }
        let mut improved = false;
        while lambda < 1e12 {
            let mut m = jtj;
            for a in 0..3 {
                m[(a, a)] += lambda * (jtj[(a, a)] + 1e-12);
            }
            let Some(step) = m.cholesky().map(|c| c.solve(&(-jtr))) else {
                lambda *= 4.0;
                continue;
            };
            let xn = [x[0] + step[0], x[1] + step[1], x[2] + step[2]];
            residuals(&xn, &mut rp);
            evals += 1;
            let cn: f64 = rp.iter().map(|v| v * v).sum();
            if cn < cost {
                let decrease = cost - cn;
                x = xn;
                cost = cn;
                std::mem::swap(&mut r, &mut rp);
                lambda = (lambda / 3.0).max(1e-12);
                improved = decrease > 1e-15 * cost && step.norm() > 1e-12;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    (x, cost.sqrt(), steps, evals)
}

/// A reference optimum of E: E on a dense grid over the box that covers every rotation, then
/// Levenberg–Marquardt on the residual vector from the `polish_starts` best grid local minima
/// (with wrap-around in θ₁, θ₃) and from the Eq. 4.11 guess; the best polished point wins.
///
/// The polish runs in smooth coordinates of the principal screw rather than in the angles: the
/// rotation exp([ω]) with ω = ρ sin|u| û, ρ just below π. E is smooth in u, including where the
/// optimum lies on the half-turn surface |ω| = π — which happens (path 4 of
/// `examples/csa_compare.rs`): there E jumps in the angles, and a polish in them stalls short of it.
///
/// Deterministic. Not a proof of global optimality, but with 7.5° steps every basin wider than a
/// grid cell is polished; a solver that beats it by more than rounding shows up as a negative gap.
///
/// # Errors
/// [`CsaError::InvalidOption`] for a grid with fewer than 2 points on an axis or no starts.
pub fn reference_optimum(problem: &CsaProblem, options: &ReferenceOptions) -> Result<CsaFit, CsaError> {
    for &n in &options.grid {
        check_option("grid", n as f64, n >= 2, "at least 2 points per axis")?;
    }
    check_option("polish_starts", options.polish_starts as f64, options.polish_starts >= 1, "at least 1")?;
    let start = Instant::now();
    let [n1, n2, n3] = options.grid;
    let a1 = |i: usize| -PI + TAU * i as f64 / n1 as f64;
    let a2 = |j: usize| -FRAC_PI_2 + PI * j as f64 / (n2 - 1) as f64;
    let a3 = |k: usize| -PI + TAU * k as f64 / n3 as f64;
    let idx = |i: usize, j: usize, k: usize| (i * n2 + j) * n3 + k;
    let mut grid = vec![0.0; n1 * n2 * n3];
    for i in 0..n1 {
        for j in 0..n2 {
            for k in 0..n3 {
                grid[idx(i, j, k)] = problem.fitness(&[a1(i), a2(j), a3(k)]);
            }
        }
    }
    let mut evaluations = grid.len();
    // Discrete local minima: no smaller value among the 26 neighbours (θ₁, θ₃ periodic).
    let mut minima: Vec<(f64, [f64; 3])> = Vec::new();
    for i in 0..n1 {
        for j in 0..n2 {
            for k in 0..n3 {
                let e = grid[idx(i, j, k)];
                if !e.is_finite() {
                    continue;
                }
                let mut is_min = true;
                'nb: for di in [n1 - 1, 0, 1] {
                    for dj in [-1i64, 0, 1] {
                        for dk in [n3 - 1, 0, 1] {
                            let jj = j as i64 + dj;
                            if (di == 0 && dj == 0 && dk == 0) || jj < 0 || jj >= n2 as i64 {
                                continue;
                            }
                            if grid[idx((i + di) % n1, jj as usize, (k + dk) % n3)] < e {
                                is_min = false;
                                break 'nb;
                            }
                        }
                    }
                }
                if is_min {
                    minima.push((e, [a1(i), a2(j), a3(k)]));
                }
            }
        }
    }
    minima.sort_by(|a, b| a.0.total_cmp(&b.0));
    let grid_best = minima.first().map_or(f64::INFINITY, |m| m.0);
    let mut starts: Vec<[f64; 3]> = minima.iter().take(options.polish_starts).map(|m| m.1).collect();
    starts.push(problem.direction_guess().angles_rad);
    let mut best = ([0.0; 3], f64::INFINITY);
    let mut history = vec![grid_best];
    let mut iterations = 0;
    for x0 in starts {
        let u0 = u_of_omega(&poe_core::so3::log3(&xyz_rotation(&x0)));
        let (u, e, steps, evals) = levenberg_marquardt(problem, u0, options.max_lm_iterations);
        let x = xyz_angles(&exp3(&omega_of_u(&u)));
        iterations += steps;
        evaluations += evals;
        if e < best.1 {
            best = (x, e);
        }
        history.push(best.1.min(grid_best));
    }
    let angles_rad = canonical_angles(&best.0);
    Ok(CsaFit {
        fitness: problem.fitness(&angles_rad),
        angles_rad,
        start_fitness: grid_best,
        iterations,
        evaluations,
        history,
        converged: true,
        compute_time_s: start.elapsed().as_secs_f64(),
        solver: CsaMethod::Reference,
    })
}

// ---------------------------------------------------------------------------------------------
// Q-learning and DQN (§4.2): an agent nudging θ by ±δθ
// ---------------------------------------------------------------------------------------------

/// Where an agent's θ starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CsaStart {
    /// Uniform in ±`half_range_rad` per angle, drawn from the solver's seed (§4.2: ±180°).
    Random { half_range_rad: f64 },
    /// The Eq. 4.11 guess ([`CsaProblem::direction_guess`]).
    DirectionGuess,
    /// Given angles [rad].
    Given([f64; 3]),
}

/// The run shared by the Q-learning and DQN solvers; `Default` is §4.2.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentRun {
    /// δθ per action and angle [rad] (0.1°).
    pub step_rad: f64,
    /// Reward when E decreased (+1).
    pub reward_improve: f64,
    /// Reward when E rose or stayed (−1).
    pub reward_worse: f64,
    /// Initial θ (random in ±180°).
    pub start: CsaStart,
    /// Most agent steps (6000).
    pub max_iterations: usize,
    /// Steps over which the variance of E is taken (500).
    pub window: usize,
    /// Stop when var(E) over the last `window` steps < this (1e-8) [m²].
    pub variance_tol: f64,
}

impl Default for AgentRun {
    fn default() -> Self {
        AgentRun {
            step_rad: 0.1f64.to_radians(),
            reward_improve: 1.0,
            reward_worse: -1.0,
            start: CsaStart::Random { half_range_rad: PI },
            max_iterations: 6000,
            window: 500,
            variance_tol: 1e-8,
        }
    }
}

impl AgentRun {
    fn validate(&self) -> Result<(), CsaError> {
        check_option("step_rad", self.step_rad, self.step_rad > 0.0 && self.step_rad.is_finite(), "positive")?;
        for (what, v) in [("reward_improve", self.reward_improve), ("reward_worse", self.reward_worse)] {
            check_option(what, v, v.is_finite(), "finite")?;
        }
        check_option("window", self.window as f64, self.window >= 2, "at least 2")?;
        check_option("variance_tol", self.variance_tol, self.variance_tol >= 0.0, "non-negative")?;
        match self.start {
            CsaStart::Random { half_range_rad: h } => {
                check_option("start half range", h, h >= 0.0 && h.is_finite(), "non-negative and finite")
            }
            CsaStart::Given(a) => check_finite("the start angles", &a),
            CsaStart::DirectionGuess => Ok(()),
        }
    }

    fn initial(&self, problem: &CsaProblem, rng: &mut SplitMix64) -> [f64; 3] {
        match self.start {
            CsaStart::Random { half_range_rad: h } => [rng.sym(h), rng.sym(h), rng.sym(h)],
            CsaStart::DirectionGuess => problem.direction_guess().angles_rad,
            CsaStart::Given(a) => a,
        }
    }
}

/// Q-learning options; `Default` is §4.2.
#[derive(Clone, Debug, PartialEq)]
pub struct QLearningOptions {
    /// Learning rate α (1.1 as printed in §4.2; the update Q ← Q + α(target − Q) is stable for
    /// 0 < α < 2, where it over-relaxes: the error is multiplied by 1 − α = −0.1 each update).
    pub alpha: f64,
    /// Discount γ (0.8).
    pub gamma: f64,
    /// ε schedule: from 1.0, ε ← max(0.01, 0.995 ε) per step (the thesis gives only ε₀ = 1.0;
    /// this is the decay of MATLAB's toolbox, [`Epsilon::default`]).
    pub epsilon: Epsilon,
    /// Initial Q-table entries (0).
    pub q_init: f64,
    /// Step size, rewards, start and stopping rule.
    pub run: AgentRun,
}

impl Default for QLearningOptions {
    fn default() -> Self {
        QLearningOptions { alpha: 1.1, gamma: 0.8, epsilon: Epsilon::default(), q_init: 0.0, run: AgentRun::default() }
    }
}

/// DQN options; `Default` is §4.2 and Table 4.1.
#[derive(Clone, Debug, PartialEq)]
pub struct DqnOptions {
    /// The agent: hidden layers [24, 48] (3 → 24 → 48 → 27 with ReLU), learning rate 0.1 (the
    /// thesis suggests 0.7 to converge faster), Adam, discount 0.9, gradient threshold 1,
    /// minibatch 64, target smooth factor τ = 1e-3, ε from 1.0 with MATLAB's decay.
    pub agent: DqnConfig,
    /// Feed θ/π to the network instead of θ in degrees (false: degrees in [−180, 180], not
    /// normalised, as §4.2 says).
    pub normalize_state: bool,
    /// Step size, rewards, start and stopping rule.
    pub run: AgentRun,
}

impl Default for DqnOptions {
    fn default() -> Self {
        DqnOptions {
            agent: DqnConfig { hidden: vec![24, 48], learning_rate: 0.1, ..DqnConfig::default() },
            normalize_state: false,
            run: AgentRun::default(),
        }
    }
}

/// Number of actions: {−δθ, 0, +δθ}³.
pub const CSA_ACTIONS: usize = 27;

/// The change of θ for action `a` ∈ 0 … 26 in units of δθ: a = 9(d₁ + 1) + 3(d₂ + 1) + (d₃ + 1),
/// d_i ∈ {−1, 0, 1} (action 13 keeps θ).
pub fn action_delta(a: usize) -> [f64; 3] {
    debug_assert!(a < CSA_ACTIONS);
    [(a / 9) as f64 - 1.0, ((a / 3) % 3) as f64 - 1.0, (a % 3) as f64 - 1.0]
}

/// The three states of §4.2.
const INITIAL: usize = 0;
const TRANSITION: usize = 1;
const FINAL: usize = 2;

/// The §4.2 environment: θ moves by an action's ±δθ, and the reward says whether E fell.
/// Observation: θ in degrees (or θ/π); states initial → transition → final.
struct CsaEnv<'a> {
    problem: &'a CsaProblem,
    run: &'a AgentRun,
    theta: [f64; 3],
    e: f64,
    state: usize,
    normalize: bool,
}

impl CsaEnv<'_> {
    fn set(&mut self, theta: [f64; 3]) {
        self.theta = theta;
        self.e = self.problem.fitness(&theta);
        self.state = INITIAL;
    }
}

impl Environment for CsaEnv<'_> {
    fn state_dim(&self) -> usize {
        3
    }
    fn n_actions(&self) -> usize {
        CSA_ACTIONS
    }
    fn observe(&self, out: &mut [f64]) {
        // Wrapped, so the network sees the [−180°, 180°] range of §4.2.
        for (o, &t) in out.iter_mut().zip(&self.theta) {
            let w = wrap_angle(t);
            *o = if self.normalize { w / PI } else { w.to_degrees() };
        }
    }
    fn step(&mut self, action: usize) -> Step {
        let d = action_delta(action);
        for i in 0..3 {
            self.theta[i] += d[i] * self.run.step_rad;
        }
        let e = self.problem.fitness(&self.theta);
        let reward = if e < self.e { self.run.reward_improve } else { self.run.reward_worse };
        self.e = e;
        self.state = TRANSITION;
        Step { reward, done: false }
    }
    fn reset(&mut self, rng: &mut SplitMix64) {
        let theta = self.run.initial(self.problem, rng);
        self.set(theta);
    }
}

impl DiscreteState for CsaEnv<'_> {
    fn n_states(&self) -> usize {
        3
    }
    fn state_index(&self) -> usize {
        self.state
    }
}

/// Best-so-far bookkeeping and the var(E) stopping rule over a sliding window.
struct Tracker {
    best: ([f64; 3], f64),
    start_fitness: f64,
    history: Vec<f64>,
    window: Vec<f64>,
    filled: usize,
    tol: f64,
}

impl Tracker {
    fn new(theta: [f64; 3], e: f64, run: &AgentRun) -> Tracker {
        let mut history = Vec::with_capacity(run.max_iterations + 1);
        history.push(e);
        Tracker {
            best: (theta, e),
            start_fitness: e,
            history,
            window: vec![0.0; run.window],
            filled: 0,
            tol: run.variance_tol,
        }
    }

    /// Records E after a step; true when the last `window` values vary by less than the tolerance.
    fn record(&mut self, theta: [f64; 3], e: f64) -> bool {
        if e < self.best.1 {
            self.best = (theta, e);
        }
        self.history.push(self.best.1);
        let w = self.window.len();
        self.window[self.filled % w] = e;
        self.filled += 1;
        self.filled >= w && variance(self.window.iter().copied()) < self.tol
    }

    fn finish(
        self,
        problem: &CsaProblem,
        iterations: usize,
        converged: bool,
        start: Instant,
        solver: CsaMethod,
    ) -> CsaFit {
        let angles_rad = canonical_angles(&self.best.0);
        CsaFit {
            fitness: problem.fitness(&angles_rad),
            angles_rad,
            start_fitness: self.start_fitness,
            iterations,
            evaluations: iterations + 1,
            history: self.history,
            converged,
            compute_time_s: start.elapsed().as_secs_f64(),
            solver,
        }
    }
}

/// Fits θ by tabular Q-learning (§4.2, Eq. 2.2 on [`TabularQ`]): 3 states (initial, transition,
/// final) × 27 actions (each angle −δθ, 0 or +δθ). Each step picks an ε-greedy action in the
/// current state, moves θ, and rewards `reward_improve` if E fell, `reward_worse` otherwise; the
/// state becomes "transition", or "final" (terminal, no bootstrap) on the last step. Stops when
/// var(E) over the last `window` steps < `variance_tol`, or after `max_iterations`. Returns the
/// best θ visited. Deterministic for a given `seed` (initial θ and exploration).
///
/// With a single non-terminal state the table cannot tell θ apart, so the policy it learns is
/// "repeat what just lowered E": a stochastic coordinate search with step δθ.
///
/// # Errors
/// [`CsaError::InvalidOption`] for a non-positive α or γ outside [0, 1], bad run options;
/// [`CsaError::Learner`] for a bad ε schedule.
pub fn fit_q_learning(problem: &CsaProblem, options: &QLearningOptions, seed: u64) -> Result<CsaFit, CsaError> {
    let o = options;
    check_option("alpha", o.alpha, o.alpha > 0.0 && o.alpha.is_finite(), "positive and finite")?;
    check_option("gamma", o.gamma, (0.0..=1.0).contains(&o.gamma), "in [0, 1]")?;
    o.run.validate()?;
    let mut q = TabularQ::new(3, CSA_ACTIONS, o.q_init)?;
    // TabularQ does not check the schedule; DqnConfig::validate does, through the same type.
    DqnConfig { epsilon: o.epsilon, ..DqnConfig::default() }.validate()?;
    let start = Instant::now();
    let mut rng = SplitMix64::new(seed);
    let mut env = CsaEnv { problem, run: &o.run, theta: [0.0; 3], e: 0.0, state: INITIAL, normalize: false };
    env.reset(&mut rng);
    let mut tracker = Tracker::new(env.theta, env.e, &o.run);
    let mut eps = o.epsilon.start;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < o.run.max_iterations {
        iterations += 1;
        let s = env.state_index();
        let a = q.epsilon_greedy(s, eps, &mut rng);
        let st = env.step(a);
        converged = tracker.record(env.theta, env.e);
        let last = converged || iterations == o.run.max_iterations;
        if last {
            env.state = FINAL;
        }
        q.update(s, a, st.reward, env.state_index(), last, o.alpha, o.gamma);
        eps = o.epsilon.next(eps);
        if converged {
            break;
        }
    }
    Ok(tracker.finish(problem, iterations, converged, start, CsaMethod::QLearning))
}

/// Fits θ by deep Q-learning (§4.2, Table 4.1, on [`DqnAgent`]): the observation is θ, the
/// 3 → 24 → 48 → 27 ReLU network values the 27 actions of [`fit_q_learning`], and every step is
/// stored in the replay buffer and followed by one minibatch update with a soft target network.
/// Same rewards and stopping rule as Q-learning; one episode (the thesis trains "in one epoch
/// with multiple iterations"), no terminal transitions. Returns the best θ visited.
/// Deterministic for a given `seed` (network initialisation, initial θ, exploration, minibatches).
///
/// # Errors
/// [`CsaError::InvalidOption`] for bad run options, [`CsaError::Learner`] for a bad agent
/// configuration.
pub fn fit_dqn(problem: &CsaProblem, options: &DqnOptions, seed: u64) -> Result<CsaFit, CsaError> {
    let o = options;
    o.run.validate()?;
    let start = Instant::now();
    let mut agent = DqnAgent::new(3, CSA_ACTIONS, o.agent.clone(), seed)?;
    let mut env =
        CsaEnv { problem, run: &o.run, theta: [0.0; 3], e: 0.0, state: INITIAL, normalize: o.normalize_state };
    env.reset(agent.rng());
    let mut tracker = Tracker::new(env.theta, env.e, &o.run);
    let (mut s, mut s2) = ([0.0; 3], [0.0; 3]);
    env.observe(&mut s);
    let mut iterations = 0;
    let mut converged = false;
    while iterations < o.run.max_iterations {
        iterations += 1;
        let a = agent.act(&s);
        let st = env.step(a);
        env.observe(&mut s2);
        agent.observe(&s, a, st.reward, &s2, false);
        s = s2;
        converged = tracker.record(env.theta, env.e);
        if converged {
            break;
        }
    }
    Ok(tracker.finish(problem, iterations, converged, start, CsaMethod::Dqn))
}

// ---------------------------------------------------------------------------------------------
// Entry point
// ---------------------------------------------------------------------------------------------

/// The solvers of §4.2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CsaSolver {
    /// [`fit_pso`].
    Pso,
    /// [`fit_q_learning`].
    QLearning,
    /// [`fit_dqn`].
    Dqn,
}

impl CsaSolver {
    /// All three, in the thesis's order.
    pub const ALL: [CsaSolver; 3] = [CsaSolver::Pso, CsaSolver::QLearning, CsaSolver::Dqn];

    /// The [`CsaMethod`] its fits report.
    pub fn method(self) -> CsaMethod {
        match self {
            CsaSolver::Pso => CsaMethod::Pso,
            CsaSolver::QLearning => CsaMethod::QLearning,
            CsaSolver::Dqn => CsaMethod::Dqn,
        }
    }
}

/// Options of every solver; `Default` is the thesis's values.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CsaOptions {
    pub pso: PsoOptions,
    pub q_learning: QLearningOptions,
    pub dqn: DqnOptions,
}

/// Fits θ with `solver`, its options taken from `options`, seeded by `seed`.
///
/// ```
/// use poe_core::se3::Pose;
/// use poe_ik::{bezier::Bezier, csa::*};
/// let path = Bezier::from_points3(&[[0.0, 0.0, 0.0], [0.1, 0.1, 0.0], [0.2, 0.1, 0.05], [0.3, 0.0, 0.0]]).unwrap();
/// let problem = CsaProblem::new(Pose::IDENTITY, path).unwrap();
/// let fit = fit(&problem, CsaSolver::Pso, &CsaOptions::default(), 7).unwrap();
/// assert!(fit.fitness <= problem.direction_guess().fitness);
/// let trajectory = fit.trajectory(&problem, 10.0, problem.scaling()).unwrap();
/// assert!((trajectory.end_pose().translation - problem.p_end()).norm() < 1e-12);
/// ```
///
/// # Errors
/// As the solver's function.
pub fn fit(problem: &CsaProblem, solver: CsaSolver, options: &CsaOptions, seed: u64) -> Result<CsaFit, CsaError> {
    match solver {
        CsaSolver::Pso => fit_pso(problem, &options.pso, seed),
        CsaSolver::QLearning => fit_q_learning(problem, &options.q_learning, seed),
        CsaSolver::Dqn => fit_dqn(problem, &options.dqn, seed),
    }
}

// ---------------------------------------------------------------------------------------------
// A CSA plan: fit, then IK (what the CLI and the wheel both run)
// ---------------------------------------------------------------------------------------------

/// A fitted CSA motion planned by NR IK.
#[derive(Clone, Debug)]
pub struct CsaPlanned {
    /// The solver's result.
    pub fit: CsaFit,
    /// The screw motion planned by [`crate::plan::plan_nr`], labelled method "csa"; its compute
    /// time includes the fit.
    pub planned: crate::plan::Planned,
    /// Samples n of the fitness E.
    pub fitness_samples: usize,
    /// Largest distance between the planned tool position and the Bézier point B(s(t)) over the
    /// plan's samples [m]: what the constant-screw constraint costs against the path.
    pub max_bezier_deviation_m: f64,
}

impl CsaPlanned {
    /// The fit as plan metrics, under the keys `poe plan --method csa --json`, the wheel's
    /// `Plan.metrics` and the MCAP `metrics` record share: `solver`, `csa_angles_rad`, `fitness`,
    /// `start_fitness`, `fitness_samples`, `iterations`, `evaluations`, `converged`, `fit_time_s`,
    /// `max_bezier_deviation_m`, and `bezier_maape` when the rates were Bézier-fitted.
    pub fn metrics(&self) -> serde_json::Map<String, serde_json::Value> {
        use serde_json::Value;
        let fit = &self.fit;
        let mut m = serde_json::Map::new();
        m.insert("solver".into(), Value::from(fit.solver.name()));
        m.insert("csa_angles_rad".into(), Value::from(fit.angles_rad.to_vec()));
        m.insert("fitness".into(), Value::from(fit.fitness));
        m.insert("start_fitness".into(), Value::from(fit.start_fitness));
        m.insert("fitness_samples".into(), Value::from(self.fitness_samples));
        m.insert("iterations".into(), Value::from(fit.iterations));
        m.insert("evaluations".into(), Value::from(fit.evaluations));
        m.insert("converged".into(), Value::from(fit.converged));
        m.insert("fit_time_s".into(), Value::from(fit.compute_time_s));
        m.insert("max_bezier_deviation_m".into(), Value::from(self.max_bezier_deviation_m));
        if let Some(maape) = &self.planned.bezier_maape {
            m.insert("bezier_maape".into(), Value::from(maape.clone()));
        }
        m
    }
}

/// Why [`plan`] stopped.
#[derive(Debug, thiserror::Error)]
pub enum CsaPlanError {
    /// The task's path is not a Bézier curve.
    #[error("CSA fits a screw motion to a Bézier path; this task's path is {0}")]
    NotBezier(&'static str),
    /// The fit's input or options.
    #[error(transparent)]
    Csa(#[from] CsaError),
    /// Planning the screw motion (IK failure, bad start joints, non-finite rates).
    #[error(transparent)]
    Plan(#[from] crate::plan::PlanError),
}

/// Fits the CSA motion closest to `task`'s Bézier path (T_start = the tool pose at the task's start
/// joints, the task's time scaling, n = [`DEFAULT_SAMPLES`]) with `solver`, then plans that motion
/// over the task's duration and sample times by NR IK (full pose: the screw turns the tool).
///
/// # Errors
/// [`CsaPlanError::NotBezier`] for a line or screw task; [`CsaPlanError::Csa`] for a path the fit
/// cannot take (start mismatch, degenerate path) or bad options; [`CsaPlanError::Plan`] from the IK.
pub fn plan(
    model: &poe_core::Model,
    joint_names: Vec<String>,
    task: &crate::task_file::Task,
    env: &poe_core::Environment,
    solver: CsaSolver,
    options: &CsaOptions,
    seed: u64,
    nr: &crate::plan::NrOptions,
) -> Result<CsaPlanned, CsaPlanError> {
    let bezier = match &task.trajectory.path {
        PathLaw::Bezier(b) => b,
        PathLaw::Line { .. } => return Err(CsaPlanError::NotBezier("a straight line")),
        PathLaw::Screw { .. } => return Err(CsaPlanError::NotBezier("a screw motion")),
    };
    let mut data = poe_core::Data::new(model);
    let t_start = model
        .fk_space(&mut data, &task.start_joints)
        .map_err(|e| crate::plan::PlanError::Tracking(crate::tracking::TrackingError::Input(e)))?;
    let problem = CsaProblem::with_options(
        t_start,
        bezier.clone(),
        &CsaProblemOptions { scaling: task.trajectory.scaling, ..CsaProblemOptions::default() },
    )?;
    let fitted = fit(&problem, solver, options, seed)?;
    let trajectory = fitted.trajectory(&problem, task.trajectory.duration, task.trajectory.scaling)?;
    let screw_task =
        crate::task_file::Task { trajectory, times: task.times.clone(), start_joints: task.start_joints.clone() };
    let mut planned = crate::plan::plan_nr(model, joint_names, &screw_task, env, nr)?;
    planned.plan.method = "csa".into();
    planned.plan.metrics.compute_time_s += fitted.compute_time_s;
    let max_bezier_deviation_m = planned
        .plan
        .achieved
        .iter()
        .zip(&planned.samples)
        .map(|(a, s)| {
            let p = bezier.eval(s.scaling.s);
            (a.translation - Vector3::new(p[0], p[1], p[2])).norm()
        })
        .fold(0.0, f64::max);
    Ok(CsaPlanned { fit: fitted, planned, fitness_samples: problem.samples(), max_bezier_deviation_m })
}
