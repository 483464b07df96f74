//! Bézier curves of any order in ℝ^d: evaluation, derivatives (hodographs), degree elevation, arc
//! length, the control-polygon bounds, least-squares fitting (Pastva 1998) and the MAAPE accuracy
//! measure (Eq. 3.20, Kim & Kim 2016).
//!
//! B(u) = Σᵢ₌₀ⁿ bᵢ,ₙ(u) Pᵢ with the Bernstein polynomials bᵢ,ₙ(u) = C(n, i) uⁱ (1 − u)ⁿ⁻ⁱ,
//! u ∈ [0, 1]. The dissertation uses them twice: as end-effector paths in ℝ³ whose control polygon
//! bounds the path for collision checks (§4.1.1), and as 1-D least-squares fits of each IK joint
//! trajectory θ_i(t), differentiated to get θ̇_i and θ̈_i (§3.2.4). For the second use, fit with
//! u = t/t_f and convert with [`Bezier::time_derivatives`].
//!
//! Units are the caller's: d = 3 paths in metres, d = 1 joint curves in radians; derivatives with
//! respect to u carry the same unit (the parameter is dimensionless).

use nalgebra::DMatrix;

/// Default relative accuracy of [`Bezier::arc_length`].
pub const ARC_LENGTH_REL_TOL: f64 = 1.0e-10;

/// Smallest relative accuracy [`Bezier::arc_length_with_tol`] will aim for: about 50 ε, where the
/// rounding of the integrand itself dominates.
pub const ARC_LENGTH_MIN_REL_TOL: f64 = 50.0 * f64::EPSILON;

/// Deepest bisection of the adaptive arc-length quadrature (intervals down to 2⁻⁴⁰ of the
/// parameter range). Only reached next to cusps, where ‖B′‖ has a kink.
const ARC_LENGTH_MAX_DEPTH: u32 = 40;

/// Largest condition number σ_max/σ_min of the Bernstein design matrix [`Bezier::fit`] accepts.
/// Beyond it the fitted control points keep fewer than ~4 significant digits (ε·10¹² ≈ 2e-4), so
/// the problem is treated as singular: too few distinct parameter values for the order.
pub const FIT_MAX_CONDITION: f64 = 1.0e12;

/// A Bézier curve of order n ≥ 0 (n + 1 control points) in ℝ^d, d ≥ 1, with finite control points.
///
/// ```
/// use poe_ik::path::bezier::Bezier;
/// let b = Bezier::from_points3(&[[0.0, 0.0, 0.0], [1.0, 2.0, 0.0], [2.0, 0.0, 0.0]]).unwrap();
/// assert_eq!(b.order(), 2);
/// assert_eq!(b.eval(0.5), vec![1.0, 1.0, 0.0]);
/// assert_eq!(b.eval_derivative(0.0, 1), vec![2.0, 4.0, 0.0]); // n(P₁ − P₀)
/// ```
///
/// Serde: `{"control_points": [[x, y, z], …]}`, read back through [`Bezier::new`], so an empty,
/// ragged or non-finite document is an error naming the problem.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(try_from = "BezierSpec<Vec<f64>>")]
pub struct Bezier {
    dim: usize,
    /// (order + 1)·dim coordinates, one row of `dim` per control point.
    control: Vec<f64>,
}

/// Why a curve could not be built or fitted, or an accuracy measure computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BezierError {
    /// No control points, samples or values were given.
    #[error("{what} is empty: at least one entry is needed")]
    Empty { what: &'static str },
    /// Points with no coordinates (d = 0).
    #[error("{what} have zero coordinates: the dimension must be at least 1")]
    ZeroDimension { what: &'static str },
    /// Point `index` does not have the dimension of the first point.
    #[error("{what}[{index}] has {got} coordinates, expected {expected} (the dimension of {what}[0])")]
    DimensionMismatch { what: &'static str, index: usize, expected: usize, got: usize },
    /// A flat coordinate array whose length is not a multiple of the dimension.
    #[error("{len} coordinates do not split into points of dimension {dim}")]
    NotMultipleOfDim { len: usize, dim: usize },
    /// Entry `index` (a point or a value) contains NaN or ±∞.
    #[error("{what}[{index}] is not finite: contains {value}")]
    NonFinite { what: &'static str, index: usize, value: f64 },
    /// Two inputs that must be as long as each other are not (or an output slice has the wrong size).
    #[error("wrong size for {what}: expected {expected}, got {got}")]
    LengthMismatch { what: &'static str, expected: usize, got: usize },
    /// A fitting parameter is outside [0, 1].
    #[error("parameter u[{index}] = {value} is outside [0, 1]")]
    ParameterOutOfRange { index: usize, value: f64 },
    /// Fewer samples than unknown control points.
    #[error("an order-{order} fit needs at least {} samples (one per control point), got {samples}", .order.saturating_add(1))]
    TooFewSamples { order: usize, samples: usize },
    /// The least-squares normal equations are (numerically) singular.
    #[error(
        "the least-squares system of the order-{order} fit is singular (condition number {condition:e} > {max:e}): use more distinct parameter values or a lower order"
    )]
    Singular { order: usize, condition: f64, max: f64 },
}

/// Checks a list of points: non-empty, one common dimension ≥ 1, finite. Returns the dimension.
fn check_points(what: &'static str, points: &[impl AsRef<[f64]>]) -> Result<usize, BezierError> {
    let first = points.first().ok_or(BezierError::Empty { what })?.as_ref();
    let dim = first.len();
    if dim == 0 {
        return Err(BezierError::ZeroDimension { what });
    }
    for (index, p) in points.iter().enumerate() {
        let p = p.as_ref();
        if p.len() != dim {
            return Err(BezierError::DimensionMismatch { what, index, expected: dim, got: p.len() });
        }
        if let Some(&value) = p.iter().find(|v| !v.is_finite()) {
            return Err(BezierError::NonFinite { what, index, value });
        }
    }
    Ok(dim)
}

fn check_values(what: &'static str, x: &[f64]) -> Result<(), BezierError> {
    match x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(BezierError::NonFinite { what, index, value }),
        None => Ok(()),
    }
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// The n + 1 Bernstein polynomials bᵢ,ₙ(u) = C(n, i) uⁱ(1 − u)ⁿ⁻ⁱ, written into `out`
/// (length n + 1). Built by the de Casteljau recurrence bᵢ,ⱼ = (1 − u) bᵢ,ⱼ₋₁ + u bᵢ₋₁,ⱼ₋₁: O(n²),
/// every step a convex combination of non-negative numbers, so no cancellation and no overflow of
/// C(n, i) at any order. For u in [0, 1] the values are non-negative and sum to 1.
///
/// # Panics
/// If `out` is empty.
pub fn bernstein_into(u: f64, out: &mut [f64]) {
    let n = out.len() - 1;
    out.fill(0.0);
    out[0] = 1.0;
    let v = 1.0 - u;
    for j in 1..=n {
        for i in (1..=j).rev() {
            out[i] = v * out[i] + u * out[i - 1];
        }
        out[0] *= v;
    }
}

/// What a [`Bezier`] is written as and read from.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct BezierSpec<P> {
    control_points: Vec<P>,
}

impl serde::Serialize for Bezier {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        BezierSpec { control_points: self.control_points().collect() }.serialize(s)
    }
}

impl TryFrom<BezierSpec<Vec<f64>>> for Bezier {
    type Error = BezierError;
    fn try_from(s: BezierSpec<Vec<f64>>) -> Result<Self, BezierError> {
        Bezier::new(&s.control_points)
    }
}

impl Bezier {
    /// A curve through the control points P₀ … Pₙ (order n = `points.len()` − 1), each a slice of d
    /// coordinates.
    ///
    /// # Errors
    /// [`BezierError::Empty`] with no points, [`BezierError::ZeroDimension`] for d = 0,
    /// [`BezierError::DimensionMismatch`] if the points differ in length, and
    /// [`BezierError::NonFinite`] for NaN or ±∞.
    pub fn new(points: &[impl AsRef<[f64]>]) -> Result<Bezier, BezierError> {
        let dim = check_points("control points", points)?;
        let control = points.iter().flat_map(|p| p.as_ref().iter().copied()).collect();
        Ok(Bezier { dim, control })
    }

    /// A curve in ℝ³ (a path in metres, §4.1.1).
    ///
    /// # Errors
    /// As [`Bezier::new`] (empty or non-finite input).
    pub fn from_points3(points: &[[f64; 3]]) -> Result<Bezier, BezierError> {
        Bezier::new(points)
    }

    /// A curve from control points stored row by row in one flat array (`control.len()` =
    /// (order + 1)·`dim`), e.g. for d = 1 simply the list of scalar control values.
    ///
    /// # Errors
    /// As [`Bezier::new`], plus [`BezierError::NotMultipleOfDim`].
    pub fn from_flat(dim: usize, control: Vec<f64>) -> Result<Bezier, BezierError> {
        if dim == 0 {
            return Err(BezierError::ZeroDimension { what: "control points" });
        }
        if control.is_empty() {
            return Err(BezierError::Empty { what: "control points" });
        }
        if !control.len().is_multiple_of(dim) {
            return Err(BezierError::NotMultipleOfDim { len: control.len(), dim });
        }
        if let Some((k, &value)) = control.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(BezierError::NonFinite { what: "control points", index: k / dim, value });
        }
        Ok(Bezier { dim, control })
    }

    /// The order (degree) n: one less than the number of control points.
    pub fn order(&self) -> usize {
        self.control.len() / self.dim - 1
    }

    /// The dimension d of the space the curve lives in.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Control point Pᵢ (d coordinates).
    ///
    /// # Panics
    /// If `i > self.order()`.
    pub fn control_point(&self, i: usize) -> &[f64] {
        assert!(i <= self.order(), "control point {i} does not exist: the curve has order {}", self.order());
        &self.control[i * self.dim..(i + 1) * self.dim]
    }

    /// P₀, …, Pₙ in order.
    pub fn control_points(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.control.chunks_exact(self.dim)
    }

    /// All control coordinates, row by row ((order + 1)·dim values).
    pub fn as_flat(&self) -> &[f64] {
        &self.control
    }

    /// B(u), with u clamped to [0, 1] (a NaN `u` gives NaNs). See [`Bezier::eval_into`].
    pub fn eval(&self, u: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.dim];
        self.eval_unchecked(u, &mut out);
        out
    }

    /// B(u) = Σ bᵢ,ₙ(u) Pᵢ written into `out` (length d); never allocates.
    ///
    /// `u` is clamped to [0, 1]: the curve is not extrapolated, so B(u < 0) = P₀ and
    /// B(u > 1) = Pₙ. A NaN `u` gives NaNs. B(0) = P₀ and B(1) = Pₙ exactly.
    ///
    /// Method: a normalised Horner scheme for the Bernstein form. With Wₖ = Σᵢ≤ₖ bᵢ,ₙ(u), the
    /// weighted partial means qₖ = Σᵢ≤ₖ bᵢ,ₙ Pᵢ / Wₖ obey qₖ = qₖ₋₁ + hₖ(Pₖ − qₖ₋₁) with
    /// hₖ = bₖ/Wₖ = gₖ/(1 + gₖ), gₖ = hₖ₋₁·r·(n − k + 1)/k, r = u/(1 − u), h₀ = 1, and qₙ = B(u)
    /// since Wₙ = 1. For u > 1/2 the same runs from Pₙ down with 1 − u, so r ≤ 1 always. Every
    /// step is a convex combination (0 ≤ hₖ ≤ 1): O(n·d) work, no binomial coefficients, no
    /// overflow or underflow at any order, and the result stays in the convex hull of the control
    /// points up to rounding — the same forward-error behaviour as de Casteljau's algorithm, which
    /// costs O(n²·d) and needs scratch space.
    ///
    /// # Errors
    /// [`BezierError::LengthMismatch`] if `out.len()` ≠ d.
    pub fn eval_into(&self, u: f64, out: &mut [f64]) -> Result<(), BezierError> {
        if out.len() != self.dim {
            return Err(BezierError::LengthMismatch { what: "output point", expected: self.dim, got: out.len() });
        }
        self.eval_unchecked(u, out);
        Ok(())
    }

    fn eval_unchecked(&self, u: f64, out: &mut [f64]) {
        let d = self.dim;
        let n = self.order();
        let u = u.clamp(0.0, 1.0);
        // NaN takes the reverse branch and poisons r, hence every h.
        let reverse = u.is_nan() || u > 0.5;
        let x = if reverse { 1.0 - u } else { u };
        let point = |i: usize| {
            let j = if reverse { n - i } else { i };
            &self.control[j * d..(j + 1) * d]
        };
        out.copy_from_slice(point(0));
        if n == 0 {
            if u.is_nan() {
                out.fill(f64::NAN);
            }
            return;
        }
        let r = x / (1.0 - x);
        let mut h = 1.0;
        for k in 1..=n {
            let g = h * r * ((n - k + 1) as f64 / k as f64);
            h = g / (1.0 + g);
            for (q, p) in out.iter_mut().zip(point(k)) {
                *q += h * (p - *q);
            }
        }
    }

    /// The hodograph B′(u): the order-(n − 1) curve with control points n(Pᵢ₊₁ − Pᵢ),
    /// i = 0 … n − 1 (Pastva 1998; Farin, *Curves and Surfaces for CAGD*). The
    /// derivative of an order-0 (constant) curve is the constant zero curve of order 0.
    pub fn derivative(&self) -> Bezier {
        let d = self.dim;
        let n = self.order();
        if n == 0 {
            return Bezier { dim: d, control: vec![0.0; d] };
        }
        let scale = n as f64;
        let mut control = Vec::with_capacity(n * d);
        for i in 0..n {
            for j in 0..d {
                control.push(scale * (self.control[(i + 1) * d + j] - self.control[i * d + j]));
            }
        }
        Bezier { dim: d, control }
    }

    /// The k-th derivative dᵏB/duᵏ as a curve of order n − k (the zero curve of order 0 if k > n);
    /// k = 0 returns a copy of the curve.
    pub fn nth_derivative(&self, k: usize) -> Bezier {
        if k > self.order() {
            return Bezier { dim: self.dim, control: vec![0.0; self.dim] };
        }
        let mut b = self.clone();
        for _ in 0..k {
            b = b.derivative();
        }
        b
    }

    /// dᵏB/duᵏ at u (clamped to [0, 1], so the one-sided end derivatives are returned outside);
    /// k = 0 is B(u). Builds the hodograph each call: to sample many u, take
    /// [`Bezier::nth_derivative`] once and [`Bezier::eval_into`] it.
    pub fn eval_derivative(&self, u: f64, k: usize) -> Vec<f64> {
        if k == 0 {
            return self.eval(u);
        }
        self.nth_derivative(k).eval(u)
    }

    /// Value and time derivatives of a curve used as a function of time through u = t/t_f,
    /// t_f = `duration` [s] (§3.2.4: joint trajectories fitted in u, differentiated in t):
    /// returns (B(u), B′(u)/t_f, B″(u)/t_f²), i.e. (θ, θ̇, θ̈) for a joint curve. `u` is clamped
    /// to [0, 1] as in [`Bezier::eval`]; `duration` must be positive (0 gives ±∞ or NaN).
    ///
    /// ```
    /// use poe_ik::path::bezier::Bezier;
    /// // θ(t) = t²/4 on [0, 2] s: control values 0, 0, 1 in u = t/2.
    /// let b = Bezier::from_flat(1, vec![0.0, 0.0, 1.0]).unwrap();
    /// let (q, qd, qdd) = b.time_derivatives(0.5, 2.0); // t = 1 s
    /// assert_eq!((q[0], qd[0], qdd[0]), (0.25, 0.5, 0.5));
    /// ```
    pub fn time_derivatives(&self, u: f64, duration: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let inv = 1.0 / duration;
        let d1 = self.derivative();
        let d2 = d1.derivative();
        let mut v = d1.eval(u);
        v.iter_mut().for_each(|x| *x *= inv);
        let mut a = d2.eval(u);
        a.iter_mut().for_each(|x| *x *= inv * inv);
        (self.eval(u), v, a)
    }

    /// The same curve as order n + 1 (degree elevation): Q₀ = P₀, Qₙ₊₁ = Pₙ and
    /// Qᵢ = (i/(n+1)) Pᵢ₋₁ + (1 − i/(n+1)) Pᵢ for 1 ≤ i ≤ n (Farin, *Curves and Surfaces for CAGD*).
    pub fn elevate(&self) -> Bezier {
        let d = self.dim;
        let n = self.order();
        let m = (n + 1) as f64;
        let mut control = Vec::with_capacity((n + 2) * d);
        control.extend_from_slice(self.control_point(0));
        for i in 1..=n {
            let a = i as f64 / m;
            for j in 0..d {
                control.push(a * self.control[(i - 1) * d + j] + (1.0 - a) * self.control[i * d + j]);
            }
        }
        control.extend_from_slice(self.control_point(n));
        Bezier { dim: d, control }
    }

    /// Arc length L = ∫₀¹ ‖B′(u)‖ du, to [`ARC_LENGTH_REL_TOL`] (1e-10) relative accuracy.
    /// See [`Bezier::arc_length_with_tol`] for the method.
    pub fn arc_length(&self) -> f64 {
        self.arc_length_with_tol(ARC_LENGTH_REL_TOL)
    }

    /// Arc length ∫₀¹ ‖B′(u)‖ du to the relative accuracy `rel_tol` (raised to at least
    /// [`ARC_LENGTH_MIN_REL_TOL`]; a non-positive or NaN value means [`ARC_LENGTH_REL_TOL`]).
    ///
    /// Method: adaptive Gauss–Kronrod 7–15 quadrature (QUADPACK `qk15` nodes) on the four
    /// quarters of [0, 1], bisecting every interval whose Kronrod–Gauss difference |K₁₅ − G₇|
    /// exceeds its share rel_tol·L·(b − a). |K₁₅ − G₇| estimates the error of the much less
    /// accurate G₇, so the accepted K₁₅ values are well inside the tolerance. ‖B′‖ is smooth
    /// except at cusps (B′ = 0), where the bisection refines locally (down to 2⁻⁴⁰). A curve whose
    /// control points coincide has length 0 exactly. Chord ≤ L ≤ control-polygon length.
    pub fn arc_length_with_tol(&self, rel_tol: f64) -> f64 {
        if self.control_polygon_length() == 0.0 {
            return 0.0;
        }
        let rel_tol = if rel_tol > 0.0 { rel_tol.max(ARC_LENGTH_MIN_REL_TOL) } else { ARC_LENGTH_REL_TOL };
        let hodograph = self.derivative();
        let mut buf = vec![0.0; self.dim];
        let mut speed = |u: f64| {
            hodograph.eval_unchecked(u, &mut buf);
            norm(&buf)
        };
        const QUARTERS: [(f64, f64); 4] = [(0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.0)];
        let first: Vec<(f64, f64)> = QUARTERS.iter().map(|&(a, b)| gk15(&mut speed, a, b)).collect();
        let estimate: f64 = first.iter().map(|(k, _)| k).sum();
        let run = |speed: &mut dyn FnMut(f64) -> f64, scale: f64| -> f64 {
            let tol = rel_tol * scale;
            QUARTERS.iter().zip(&first).map(|(&(a, b), &whole)| adapt(speed, a, b, whole, tol, 0)).sum()
        };
        let length = run(&mut speed, estimate);
        // The tolerance was scaled by a 60-point estimate; if that was far too large (a curve
        // whose speed is concentrated between the nodes), redo with the refined length.
        if length > 0.0 && length < 0.5 * estimate { run(&mut speed, length) } else { length }
    }

    /// The axis-aligned box [min, max] (per coordinate) of the control points. By the convex
    /// hull property the whole curve B([0, 1]) lies inside it — the reason the dissertation builds
    /// paths from Bézier curves: constraining the control points keeps the path clear (§4.1.1).
    pub fn bounding_box(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = self.control_point(0).to_vec();
        let mut hi = lo.clone();
        for p in self.control_points().skip(1) {
            for j in 0..self.dim {
                lo[j] = lo[j].min(p[j]);
                hi[j] = hi[j].max(p[j]);
            }
        }
        (lo, hi)
    }

    /// Length of the control polygon Σ ‖Pᵢ₊₁ − Pᵢ‖, an upper bound of the arc length.
    pub fn control_polygon_length(&self) -> f64 {
        let d = self.dim;
        (0..self.order())
            .map(|i| {
                let (p, q) = (&self.control[i * d..(i + 1) * d], &self.control[(i + 1) * d..(i + 2) * d]);
                p.iter().zip(q).map(|(a, b)| (b - a) * (b - a)).sum::<f64>().sqrt()
            })
            .sum()
    }

    /// Least-squares fit of an order-`order` curve to samples xₖ taken at parameters uₖ
    /// (Pastva 1998; §3.2.4): the control points P minimise Σₖ ‖B(uₖ) − xₖ‖², i.e. solve
    /// min ‖A P − X‖ with the Bernstein design matrix Aₖᵢ = bᵢ,ₙ(uₖ) (N × (n + 1)) and X the
    /// samples row by row (N × d).
    ///
    /// Method: A is triangularised row by row with Givens rotations (A = QR, never storing A or Q,
    /// so memory is O(n² + n·d) for any N), its condition number σ_max/σ_min is taken from the
    /// singular values of R (those of A) and checked against [`FIT_MAX_CONDITION`], and R P = QᵀX
    /// is solved by back substitution. This is the QR route to the normal equations AᵀA P = AᵀX
    /// without squaring the condition number. Samples of a polynomial curve of degree ≤ n are
    /// reproduced exactly up to rounding.
    ///
    /// The parameters are not optimised (Pastva's iterative re-parametrisation is not done): for
    /// time series use uₖ = tₖ/t_f, as [`Bezier::fit_uniform`] does for equal steps.
    ///
    /// ```
    /// use approx::assert_relative_eq;
    /// use poe_ik::path::bezier::Bezier;
    /// let u: Vec<f64> = (0..=10).map(|k| k as f64 / 10.0).collect();
    /// let x: Vec<[f64; 1]> = u.iter().map(|&u| [u * u]).collect();
    /// let b = Bezier::fit(&u, &x, 2).unwrap();
    /// assert_relative_eq!(b.control_point(2)[0], 1.0, epsilon = 1.0e-12);
    /// assert_relative_eq!(b.eval_derivative(0.5, 1)[0], 1.0, epsilon = 1.0e-12);
    /// ```
    ///
    /// # Errors
    /// [`BezierError::Empty`], [`BezierError::LengthMismatch`] (params vs samples),
    /// [`BezierError::ZeroDimension`], [`BezierError::DimensionMismatch`],
    /// [`BezierError::NonFinite`], [`BezierError::ParameterOutOfRange`] (u outside [0, 1]),
    /// [`BezierError::TooFewSamples`] (N < n + 1) and [`BezierError::Singular`] (fewer than n + 1
    /// distinct parameters, or too ill-conditioned).
    pub fn fit(params: &[f64], samples: &[impl AsRef<[f64]>], order: usize) -> Result<Bezier, BezierError> {
        let dim = check_points("samples", samples)?;
        if params.len() != samples.len() {
            return Err(BezierError::LengthMismatch { what: "parameters", expected: samples.len(), got: params.len() });
        }
        check_values("parameters", params)?;
        if let Some((index, &value)) = params.iter().enumerate().find(|(_, u)| !(0.0..=1.0).contains(*u)) {
            return Err(BezierError::ParameterOutOfRange { index, value });
        }
        if samples.len() <= order {
            return Err(BezierError::TooFewSamples { order, samples: samples.len() });
        }
        let m = order + 1;
        // Upper-triangular R (m × m) and the first m rows of QᵀX (m × d), updated one sample at a
        // time: each new row [a | x] is rotated into R until it is zero.
        let mut r = DMatrix::<f64>::zeros(m, m);
        let mut z = DMatrix::<f64>::zeros(m, dim);
        let mut a = vec![0.0; m];
        let mut x = vec![0.0; dim];
        for (&u, sample) in params.iter().zip(samples) {
            bernstein_into(u, &mut a);
            x.copy_from_slice(sample.as_ref());
            for j in 0..m {
                if a[j] == 0.0 {
                    continue;
                }
                let rho = r[(j, j)].hypot(a[j]);
                let (c, s) = (r[(j, j)] / rho, a[j] / rho);
                for k in j..m {
                    let (rk, ak) = (r[(j, k)], a[k]);
                    r[(j, k)] = c * rk + s * ak;
                    a[k] = c * ak - s * rk;
                }
                for k in 0..dim {
                    let (zk, xk) = (z[(j, k)], x[k]);
                    z[(j, k)] = c * zk + s * xk;
                    x[k] = c * xk - s * zk;
                }
            }
        }
        let sv = r.singular_values();
        let (smax, smin) = (sv.max(), sv.min());
        let condition = if smin > 0.0 { smax / smin } else { f64::INFINITY };
        if condition.is_nan() || condition > FIT_MAX_CONDITION {
            return Err(BezierError::Singular { order, condition, max: FIT_MAX_CONDITION });
        }
        let p =
            r.solve_upper_triangular(&z).ok_or(BezierError::Singular { order, condition, max: FIT_MAX_CONDITION })?;
        let mut control = Vec::with_capacity(m * dim);
        for i in 0..m {
            for j in 0..dim {
                control.push(p[(i, j)]);
            }
        }
        Ok(Bezier { dim, control })
    }

    /// [`Bezier::fit`] at equally spaced parameters uₖ = k/(N − 1), k = 0 … N − 1 (u₀ = 0 for a
    /// single sample): the case of a trajectory sampled at a fixed step, u = t/t_f.
    ///
    /// # Errors
    /// As [`Bezier::fit`].
    pub fn fit_uniform(samples: &[impl AsRef<[f64]>], order: usize) -> Result<Bezier, BezierError> {
        let n = samples.len();
        let params: Vec<f64> = match n {
            0 | 1 => vec![0.0; n],
            _ => (0..n).map(|k| if k == n - 1 { 1.0 } else { k as f64 / (n - 1) as f64 }).collect(),
        };
        Bezier::fit(&params, samples, order)
    }
}

/// Gauss–Kronrod 15-point nodes on [−1, 1] (QUADPACK `qk15`), the positive half; `XGK[1]`,
/// `XGK[3]`, `XGK[5]` and `XGK[7]` = 0 are the 7-point Gauss nodes. The quadrature constants keep
/// QUADPACK's 33 digits so they can be checked against it character by character.
#[allow(clippy::excessive_precision)]
const XGK: [f64; 8] = [
    0.991_455_371_120_812_639_206_854_697_526_329,
    0.949_107_912_342_758_524_526_189_684_047_851,
    0.864_864_423_359_769_072_789_712_788_640_926,
    0.741_531_185_599_394_439_863_864_773_280_788,
    0.586_087_235_467_691_130_294_144_845_693_013,
    0.405_845_151_377_397_166_906_606_412_076_961,
    0.207_784_955_007_898_467_600_689_403_773_245,
    0.0,
];
/// Kronrod weights for `XGK`.
#[allow(clippy::excessive_precision)]
const WGK: [f64; 8] = [
    0.022_935_322_010_529_224_963_732_008_058_970,
    0.063_092_092_629_978_553_290_700_663_189_204,
    0.104_790_010_322_250_183_839_876_322_541_518,
    0.140_653_259_715_525_918_745_189_590_510_238,
    0.169_004_726_639_267_902_826_583_426_598_550,
    0.190_350_578_064_785_409_913_256_402_421_014,
    0.204_432_940_075_298_892_414_161_999_234_649,
    0.209_482_141_084_727_828_012_999_174_891_714,
];
/// 7-point Gauss weights for `XGK[1]`, `XGK[3]`, `XGK[5]`, `XGK[7]`.
#[allow(clippy::excessive_precision)]
const WG: [f64; 4] = [
    0.129_484_966_168_869_693_270_611_432_679_082,
    0.279_705_391_489_276_667_901_467_771_423_780,
    0.381_830_050_505_118_944_950_369_775_488_975,
    0.417_959_183_673_469_387_755_102_040_816_327,
];

/// (K₁₅, |K₁₅ − G₇|) for ∫ₐᵇ f.
fn gk15(f: &mut dyn FnMut(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    for j in 0..7 {
        let dx = h * XGK[j];
        let pair = f(c - dx) + f(c + dx);
        k += WGK[j] * pair;
        if j % 2 == 1 {
            g += WG[j / 2] * pair;
        }
    }
    (k * h, (k - g).abs() * h)
}

/// Adaptive bisection: accepts K₁₅ on [a, b] once |K₁₅ − G₇| ≤ tol·(b − a), or once the difference
/// is at rounding level (50 ε K₁₅, the integrand being non-negative), or at the depth limit.
fn adapt(f: &mut dyn FnMut(f64) -> f64, a: f64, b: f64, whole: (f64, f64), tol: f64, depth: u32) -> f64 {
    let (k, err) = whole;
    if err <= tol * (b - a) || err <= ARC_LENGTH_MIN_REL_TOL * k || depth >= ARC_LENGTH_MAX_DEPTH {
        return k;
    }
    let m = 0.5 * (a + b);
    let left = gk15(f, a, m);
    let right = gk15(f, m, b);
    adapt(f, a, m, left, tol, depth + 1) + adapt(f, m, b, right, tol, depth + 1)
}

/// Mean Arctangent Absolute Percentage Error (Eq. 3.20; Kim & Kim 2016):
/// MAAPE = (1/N) Σₖ arctan(|(aₖ − bₖ)/aₖ|), in radians, in [0, π/2], with `actual` aₖ (the
/// desired θ_d(t_k)) and `approx` bₖ (the Bézier fit θ_b(t_k)).
///
/// Unlike MAPE it stays bounded where aₖ is near zero (why §3.2.4 uses it: joint angles start at
/// the zero home configuration). Following Kim & Kim's arctan(∞) = π/2, a term with aₖ = 0 is π/2
/// if bₖ ≠ 0 and 0 if bₖ = 0 (0/0 counts as no error). N is the number of values given: Eq. 3.20
/// sums k = 1 … N with N = t_f/Δt (Eq. 3.21), i.e. t₁ … t_N, leaving out t₀ = 0; to reproduce that,
/// pass the samples after the first (`&actual[1..]`, `&approx[1..]`).
///
/// ```
/// use approx::assert_relative_eq;
/// use poe_ik::path::bezier::maape;
/// // |1 − 1.1|/1 = 0.1, |2 − 2|/2 = 0, and 0 vs 0.5 counts π/2.
/// let e = maape(&[1.0, 2.0, 0.0], &[1.1, 2.0, 0.5]).unwrap();
/// assert_relative_eq!(e, (0.1_f64.atan() + std::f64::consts::FRAC_PI_2) / 3.0, epsilon = 1.0e-12);
/// ```
///
/// # Errors
/// [`BezierError::Empty`] for no values, [`BezierError::LengthMismatch`] if the lengths differ,
/// [`BezierError::NonFinite`] for NaN or ±∞.
pub fn maape(actual: &[f64], approx: &[f64]) -> Result<f64, BezierError> {
    if actual.is_empty() {
        return Err(BezierError::Empty { what: "actual values" });
    }
    if approx.len() != actual.len() {
        return Err(BezierError::LengthMismatch {
            what: "approximate values",
            expected: actual.len(),
            got: approx.len(),
        });
    }
    check_values("actual values", actual)?;
    check_values("approximate values", approx)?;
    let sum: f64 = actual
        .iter()
        .zip(approx)
        .map(|(&a, &b)| {
            if a == 0.0 {
                if b == 0.0 { 0.0 } else { core::f64::consts::FRAC_PI_2 }
            } else {
                // |(a − b)/a| may overflow to ∞ for tiny a; arctan(∞) = π/2 as required.
                ((a - b) / a).abs().atan()
            }
        })
        .sum();
    Ok((sum / actual.len() as f64).min(core::f64::consts::FRAC_PI_2))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quadrature constants: K₁₅ integrates x^p exactly for p ≤ 22 and G₇ for p ≤ 13 on
    /// [−1, 1]. One wrong digit in a node or weight breaks a moment far above 1e-14.
    #[test]
    fn gauss_kronrod_moments() {
        for p in 0..=22 {
            let mut f = |x: f64| x.powi(p);
            let (k, _) = gk15(&mut f, -1.0, 1.0);
            let exact = if p % 2 == 0 { 2.0 / (p as f64 + 1.0) } else { 0.0 };
            assert!((k - exact).abs() < 1e-14, "K15 moment {p}: {k} vs {exact}");
        }
        for p in 0..=13 {
            let f = |x: f64| x.powi(p);
            let mut g = WG[3] * f(0.0);
            for (w, &x) in WG[..3].iter().zip(&[XGK[1], XGK[3], XGK[5]]) {
                g += w * (f(x) + f(-x));
            }
            let exact = if p % 2 == 0 { 2.0 / (p as f64 + 1.0) } else { 0.0 };
            assert!((g - exact).abs() < 1e-14, "G7 moment {p}: {g} vs {exact}");
        }
    }
}
