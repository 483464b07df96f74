//! Cubic splines through sampled joint positions, and jerk-penalised smoothing of them: the
//! stage that makes a plan's stored θ̇ and θ̈ the derivatives of its stored θ (issue #17).
//!
//! # Interpolation
//! Through the knots (t_k, y_k), k = 0..N, a cubic spline s with second derivatives M_k at the
//! knots is, on [t_k, t_{k+1}] with h_k = t_{k+1} − t_k and δ_k = (y_{k+1} − y_k)/h_k,
//!
//! ```text
//! s'(t_k)   = δ_k − h_k (2 M_k + M_{k+1}) / 6,      s''(t_k) = M_k,
//! s'''      = (M_{k+1} − M_k) / h_k                  (constant on the interval),
//! ```
//!
//! and C² continuity gives the tridiagonal system h_{k−1} M_{k−1} + 2(h_{k−1} + h_k) M_k +
//! h_k M_{k+1} = 6(δ_k − δ_{k−1}) at the interior knots (de Boor, *A Practical Guide to Splines*,
//! ch. IV). The end rows set s'(t_0) and s'(t_N) (a **clamped** spline): 2h_0 M_0 + h_0 M_1 =
//! 6(δ_0 − y'_0) and h_{N−1} M_{N−1} + 2h_{N−1} M_N = 6(y'_N − δ_{N−1}). The matrix is strictly
//! diagonally dominant, so the Thomas algorithm (no pivoting) is stable. For data from a smooth
//! function with exact end slopes the errors are O(h⁴) in s, O(h³) in s' and O(h²) in s''; so
//! central differences of the positions agree with the stored velocities to O(h²).
//!
//! # Smoothing
//! [`smooth_jerk`] returns values z close to noisy samples y with a small discrete jerk: it
//! minimises h Σ_k (z_k − y_k)² + w⁶ Σ_k (Δ³z_k / h³)² h, where Δ³ is the third difference on a
//! uniform grid of step h, with the first and last `hold` samples held (the plan's start and end
//! postures, and with hold ≥ 3 their rates to O(h)) — Whittaker–Henderson graduation with a
//! third-order penalty (Whittaker 1923), the
//! discrete form of ∫ (z − y)² + w⁶ ∫ (z‴)². The window w [s] is the time scale below which
//! motion is smoothed away, whatever the sampling. The normal equations (1 + (w/h)⁶ DᵀD) z = y
//! are banded (bandwidth 3) and positive definite; a banded Cholesky solves them in O(N).

/// Why a spline could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SplineError {
    /// Fewer than two knots.
    #[error("a spline needs at least 2 samples (got {0})")]
    TooFew(usize),
    /// The knot times do not increase strictly, or a value is not finite.
    #[error("sample {0}: times must increase strictly and values be finite")]
    BadKnot(usize),
}

/// The slopes at both ends of the data (x_k, y_k) (x increasing, at least two points) of the
/// parabola through the three end points — one-sided second-order differences — or of the chord
/// with two points: the end conditions of the clamped splines of [`crate::path::consistent`] and
/// [`crate::path::toppra::JointPath`].
pub fn end_slopes(x: &[f64], y: &[f64]) -> (f64, f64) {
    let len = x.len();
    let slope = |k: usize, near: usize, far: usize| -> f64 {
        let (h1, h2) = (x[near] - x[k], x[far] - x[k]);
        if len < 3 {
            return (y[near] - y[k]) / h1;
        }
        ((y[near] - y[k]) * h2 * h2 - (y[far] - y[k]) * h1 * h1) / (h1 * h2 * (h2 - h1))
    };
    let (far0, farn) = if len >= 3 { (2, len - 3) } else { (1, 0) };
    (slope(0, 1, far0), slope(len - 1, len - 2, farn))
}

/// A clamped cubic spline through (t_k, y_k).
#[derive(Clone, Debug, PartialEq)]
pub struct CubicSpline {
    t: Vec<f64>,
    y: Vec<f64>,
    /// s'' at the knots.
    m: Vec<f64>,
    /// The clamped end slopes s'(t_0), s'(t_N).
    ends: (f64, f64),
}

impl CubicSpline {
    /// The clamped spline with s'(t_0) = `d0` and s'(t_N) = `dn`.
    ///
    /// # Errors
    /// [`SplineError`] for fewer than 2 knots, non-increasing times or non-finite values.
    pub fn clamped(t: &[f64], y: &[f64], d0: f64, dn: f64) -> Result<CubicSpline, SplineError> {
        let n = t.len();
        if n < 2 || y.len() != n {
            return Err(SplineError::TooFew(n.min(y.len())));
        }
        for k in 0..n {
            if !y[k].is_finite() || !t[k].is_finite() || (k > 0 && t[k] <= t[k - 1]) {
                return Err(SplineError::BadKnot(k));
            }
        }
        if !d0.is_finite() {
            return Err(SplineError::BadKnot(0));
        }
        if !dn.is_finite() {
            return Err(SplineError::BadKnot(n - 1));
        }
        // Tridiagonal rows: sub a, diagonal b, super c, right-hand side r.
        let h: Vec<f64> = (0..n - 1).map(|k| t[k + 1] - t[k]).collect();
        let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut a = vec![0.0; n];
        let mut r = vec![0.0; n];
        b[0] = 2.0 * h[0];
        c[0] = h[0];
        r[0] = 6.0 * (delta[0] - d0);
        for k in 1..n - 1 {
            a[k] = h[k - 1];
            b[k] = 2.0 * (h[k - 1] + h[k]);
            c[k] = h[k];
            r[k] = 6.0 * (delta[k] - delta[k - 1]);
        }
        a[n - 1] = h[n - 2];
        b[n - 1] = 2.0 * h[n - 2];
        r[n - 1] = 6.0 * (dn - delta[n - 2]);
        // Thomas algorithm.
        for k in 1..n {
            let w = a[k] / b[k - 1];
            b[k] -= w * c[k - 1];
            r[k] -= w * r[k - 1];
        }
        let mut m = vec![0.0; n];
        m[n - 1] = r[n - 1] / b[n - 1];
        for k in (0..n - 1).rev() {
            m[k] = (r[k] - c[k] * m[k + 1]) / b[k];
        }
        Ok(CubicSpline { t: t.to_vec(), y: y.to_vec(), m, ends: (d0, dn) })
    }

    /// Number of knots.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no knots (never: a spline has at least 2).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// s'(t_k) at knot k (at the ends exactly the clamped slopes).
    pub fn velocity(&self, k: usize) -> f64 {
        let last = self.t.len() - 1;
        if k == 0 {
            self.ends.0
        } else if k == last {
            self.ends.1
        } else {
            let h = self.t[k + 1] - self.t[k];
            (self.y[k + 1] - self.y[k]) / h - h * (2.0 * self.m[k] + self.m[k + 1]) / 6.0
        }
    }

    /// s''(t_k) at knot k.
    pub fn acceleration(&self, k: usize) -> f64 {
        self.m[k]
    }

    /// s''' on [t_k, t_{k+1}] (k < N).
    pub fn jerk(&self, k: usize) -> f64 {
        (self.m[k + 1] - self.m[k]) / (self.t[k + 1] - self.t[k])
    }

    /// s(x), s'(x), s''(x) for x in [t_0, t_N] (clamped to it outside).
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let last = self.t.len() - 1;
        let x = x.clamp(self.t[0], self.t[last]);
        let k = match self.t.binary_search_by(|v| v.total_cmp(&x)) {
            Ok(k) => k.min(last - 1),
            Err(k) => k.saturating_sub(1).min(last - 1),
        };
        self.eval_on(k, x)
    }

    /// [`CubicSpline::eval`] on the piece k (t_k ≤ x ≤ t_{k+1}, not checked), for callers that
    /// evaluate several splines on the same knots with one search.
    pub(crate) fn eval_on(&self, k: usize, x: f64) -> (f64, f64, f64) {
        let h = self.t[k + 1] - self.t[k];
        let (u, w) = ((self.t[k + 1] - x) / h, (x - self.t[k]) / h);
        let (m0, m1) = (self.m[k], self.m[k + 1]);
        let s = u * self.y[k] + w * self.y[k + 1] + h * h / 6.0 * ((u * u * u - u) * m0 + (w * w * w - w) * m1);
        let ds = (self.y[k + 1] - self.y[k]) / h + h / 6.0 * (-(3.0 * u * u - 1.0) * m0 + (3.0 * w * w - 1.0) * m1);
        let dds = u * m0 + w * m1;
        (s, ds, dds)
    }
}

/// Values z near `y` (uniform spacing `h` [s]) with a small discrete jerk, the ends held: the
/// minimiser of Σ (z_k − y_k)² + (window/h)⁶ Σ (Δ³z_k)² with z_k = y_k for the first and last
/// `hold` samples (at least 1; module docs). With `window` = 0, or fewer than 2·hold + 3
/// samples, z = y.
pub fn smooth_jerk(y: &[f64], h: f64, window: f64, hold: usize) -> Vec<f64> {
    let n = y.len();
    let hold = hold.max(1);
    if !(window > 0.0 && window.is_finite() && h > 0.0) || n < 2 * hold + 3 {
        return y.to_vec();
    }
    let w = (window / h).powi(6);
    // A = 1 + w DᵀD (rows of D: the third differences (−1, 3, −3, 1) at k..k+3), banded with
    // bandwidth 3; the held ends become identity rows, their values moved to the right side.
    let stencil = [-1.0, 3.0, -3.0, 1.0];
    // band[k][j] = A[k][k + j], j = 0..=3 (upper band; A is symmetric).
    let mut band = vec![[0.0f64; 4]; n];
    for row in &mut band {
        row[0] = 1.0;
    }
    for k in 0..n - 3 {
        for p in 0..4 {
            for q in p..4 {
                band[k + p][q - p] += w * stencil[p] * stencil[q];
            }
        }
    }
    let mut rhs = y.to_vec();
    // Hold the end samples: move their columns to the right side, make their rows identity.
    for fixed in (0..hold).chain(n - hold..n) {
        let v = y[fixed];
        for j in 1..4 {
            if fixed >= j {
                let i = fixed - j;
                rhs[i] -= band[i][j] * v;
                band[i][j] = 0.0;
            }
            if fixed + j < n {
                rhs[fixed + j] -= band[fixed][j] * v;
                band[fixed][j] = 0.0;
            }
        }
        band[fixed][0] = 1.0;
        rhs[fixed] = v;
    }
    // Banded Cholesky A = LLᵀ in place: l[k][j] = L[k + j][k]... stored as U = Lᵀ rows: u[k][j]
    // = U[k][k + j].
    let mut u = band;
    for k in 0..n {
        let mut d = u[k][0];
        for j in 1..4 {
            if k >= j {
                d -= u[k - j][j] * u[k - j][j];
            }
        }
        let d = d.sqrt();
        u[k][0] = d;
        for j in 1..4 {
            if k + j >= n {
                break;
            }
            let mut s = u[k][j];
            // U[k][k+j] = (A[k][k+j] − Σ_i U[i][k] U[i][k+j]) / U[k][k], i < k.
            for i in 1..4 {
                if k >= i && i + j < 4 {
                    s -= u[k - i][i] * u[k - i][i + j];
                }
            }
            u[k][j] = s / d;
        }
    }
    // Uᵀ x = rhs, then U z = x.
    let mut x = rhs;
    for k in 0..n {
        let mut s = x[k];
        for i in 1..4 {
            if k >= i {
                s -= u[k - i][i] * x[k - i];
            }
        }
        x[k] = s / u[k][0];
    }
    for k in (0..n).rev() {
        let mut s = x[k];
        for j in 1..4 {
            if k + j < n {
                s -= u[k][j] * x[k + j];
            }
        }
        x[k] = s / u[k][0];
    }
    x
}

/// A monotone C¹ cubic interpolant (Fritsch–Carlson, SIAM J. Numer. Anal. 17(2), 1980): cubic
/// Hermite pieces whose slopes are the harmonic means of the neighbouring secants (0 where they
/// change sign), so monotone data give a monotone curve with no overshoot — the input clock τ(s)
/// of a retimed plan, which is steep where the input started slowly.
#[derive(Clone, Debug, PartialEq)]
pub struct MonotoneCubic {
    x: Vec<f64>,
    y: Vec<f64>,
    slope: Vec<f64>,
}

impl MonotoneCubic {
    /// Through (x_k, y_k), x strictly increasing (at least two points).
    pub fn new(x: &[f64], y: &[f64]) -> MonotoneCubic {
        let n = x.len();
        let secant: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / (x[k + 1] - x[k])).collect();
        let mut slope = vec![0.0; n];
        slope[0] = secant[0];
        slope[n - 1] = secant[n - 2];
        for k in 1..n - 1 {
            let (a, b) = (secant[k - 1], secant[k]);
            if a * b > 0.0 {
                let (h0, h1) = (x[k] - x[k - 1], x[k + 1] - x[k]);
                let (w0, w1) = (2.0 * h1 + h0, h1 + 2.0 * h0);
                slope[k] = (w0 + w1) / (w0 / a + w1 / b);
            }
        }
        MonotoneCubic { x: x.to_vec(), y: y.to_vec(), slope }
    }

    /// y, y′, y″, y‴ at `x` on the piece `i` (x_i ≤ x ≤ x_{i+1}).
    pub fn eval_on(&self, i: usize, x: f64) -> [f64; 4] {
        let h = self.x[i + 1] - self.x[i];
        cubic_hermite(self.y[i], self.slope[i], self.y[i + 1], self.slope[i + 1], (x - self.x[i]) / h, h)
    }
}

/// The cubic Hermite curve on an interval of length h through y0 and y1 with slopes m0 and m1
/// (per unit of the interval's variable), at the fraction u ∈ [0, 1] of it: y and its first three
/// derivatives.
pub fn cubic_hermite(y0: f64, m0: f64, y1: f64, m1: f64, u: f64, h: f64) -> [f64; 4] {
    let (m0, m1) = (m0 * h, m1 * h);
    // y = y0 h00 + m0 h10 + y1 h01 + m1 h11 in u.
    let c2 = -3.0 * y0 - 2.0 * m0 + 3.0 * y1 - m1;
    let c3 = 2.0 * y0 + m0 - 2.0 * y1 + m1;
    [
        y0 + u * (m0 + u * (c2 + u * c3)),
        (m0 + u * (2.0 * c2 + 3.0 * u * c3)) / h,
        (2.0 * c2 + 6.0 * u * c3) / (h * h),
        6.0 * c3 / (h * h * h),
    ]
}
