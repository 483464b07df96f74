//! Damped least squares on the stack: the one kernel behind IK steps (Eq. 3.18–3.19 with
//! damping), the exact joint rates θ̇ = J†V and the prioritised steps of SI-PoE's refinement.
//!
//! For a matrix A with m rows (m ≤ the capacity `C`) the damped pseudo-inverse is
//! A† = Aᵀ(AAᵀ + λ²1)⁻¹, and x = A†b minimises ‖Ax − b‖² + λ²‖x‖². Callers form the m × m Gram
//! matrix AAᵀ (lower triangle) in a `[[f64; C]; C]`, factor it once with [`Cholesky::factor`] (or
//! [`Cholesky::factor_raising`], which raises λ² until the factorization succeeds) and solve
//! for as many right-hand sides as they need with [`Cholesky::solve`]. Everything lives in
//! fixed-size arrays: no call allocates, and the capacity is a compile-time bound, so the
//! hot loops of the planners run without the heap.
//!
//! ```
//! use poe_core::dls::{Cholesky, gram_of_rows};
//! // A = [[1, 0, 1], [0, 2, 0]] (2 rows, 3 columns); x = A†b for b = (2, 4).
//! let rows = [[1.0, 0.0, 1.0], [0.0, 2.0, 0.0]];
//! let g = gram_of_rows::<2>(&rows, 2, 3);
//! let l = Cholesky::<2>::factor(&g, 2, 0.0).unwrap();
//! let y = l.solve([2.0, 4.0]);
//! let x: Vec<f64> = (0..3).map(|k| rows[0][k] * y[0] + rows[1][k] * y[1]).collect();
//! assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 2.0).abs() < 1e-15 && (x[2] - 1.0).abs() < 1e-15);
//! ```

use crate::math::sqrt;

/// The Cholesky factor L (lower triangle, A + λ²1 = LLᵀ) of an m × m symmetric positive
/// semi-definite matrix A damped by λ², m ≤ `C`, stored on the stack.
#[derive(Clone, Copy, Debug)]
pub struct Cholesky<const C: usize> {
    l: [[f64; C]; C],
    m: usize,
}

impl<const C: usize> Cholesky<C> {
    /// Factors A + λ²1 for the m × m matrix in the lower triangle of `a` (entries beyond m are
    /// ignored); `None` if it is not positive definite (or not finite) or m > `C`.
    #[inline]
    pub fn factor(a: &[[f64; C]; C], m: usize, lambda2: f64) -> Option<Self> {
        if m > C {
            return None;
        }
        let mut l = *a;
        for i in 0..m {
            l[i][i] += lambda2;
        }
        let ok = if m == C { cholesky_in_place(&mut l, C) } else { cholesky_in_place(&mut l, m) };
        ok.then_some(Cholesky { l, m })
    }

    /// As [`Cholesky::factor`], but should the factorization fail (λ = 0 at an exact
    /// singularity), λ² is raised — to 1e-12·(tr A + 1) if it was 0, then ×100 — until it
    /// succeeds; `None` only if A is not finite or m > `C`.
    #[inline]
    pub fn factor_raising(a: &[[f64; C]; C], m: usize, lambda2: f64) -> Option<Self> {
        if m > C {
            return None;
        }
        let trace: f64 = (0..m).map(|i| a[i][i]).sum();
        let mut l2 = lambda2;
        loop {
            if let Some(f) = Self::factor(a, m, l2) {
                return Some(f);
            }
            l2 = if l2 > 0.0 { l2 * 100.0 } else { 1e-12 * (trace + 1.0) };
            if !l2.is_finite() {
                return None;
            }
        }
    }

    /// The dimension m.
    pub fn dim(&self) -> usize {
        self.m
    }

    /// y with (A + λ²1) y = r (the first m entries of `r`; the rest are returned unchanged).
    #[inline]
    pub fn solve(&self, r: [f64; C]) -> [f64; C] {
        // The full-size case gets the dimension as a constant, so that the loops unroll.
        if self.m == C { substitute(&self.l, r, C) } else { substitute(&self.l, r, self.m) }
    }
}

/// Forward and back substitution with L and Lᵀ on the leading m × m block.
#[inline(always)]
fn substitute<const C: usize>(l: &[[f64; C]; C], mut r: [f64; C], m: usize) -> [f64; C] {
    for i in 0..m {
        let mut s = r[i];
        for k in 0..i {
            s -= l[i][k] * r[k];
        }
        r[i] = s / l[i][i];
    }
    for i in (0..m).rev() {
        let mut s = r[i];
        for k in i + 1..m {
            s -= l[k][i] * r[k];
        }
        r[i] = s / l[i][i];
    }
    r
}

/// Overwrites the lower triangle of the m × m leading block of `a` with L, A = LLᵀ; false if
/// it is not positive definite (a pivot ≤ 0 or NaN).
#[inline(always)]
fn cholesky_in_place<const C: usize>(a: &mut [[f64; C]; C], m: usize) -> bool {
    for j in 0..m {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[j][k] * a[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let l = sqrt(d);
        a[j][j] = l;
        let inv = 1.0 / l;
        for i in j + 1..m {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s * inv;
        }
    }
    true
}

/// The Gram matrix AAᵀ (lower triangle and diagonal) of the first `m` rows of `rows`, each
/// row's first `n` entries being A's columns: (AAᵀ)_ij = Σ_k A_ik A_jk, summed in k order.
pub fn gram_of_rows<const C: usize>(rows: &[impl AsRef<[f64]>], m: usize, n: usize) -> [[f64; C]; C] {
    let mut g = [[0.0; C]; C];
    for i in 0..m.min(C) {
        let ri = rows[i].as_ref();
        for j in 0..=i {
            let rj = rows[j].as_ref();
            g[i][j] = (0..n).map(|k| ri[k] * rj[k]).sum();
        }
    }
    g
}
