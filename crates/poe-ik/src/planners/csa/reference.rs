//! A reference optimum to measure each solver's gap: a dense grid over the angles, then
//! Levenberg–Marquardt in smooth screw coordinates.

use super::CsaError;
use super::problem::{CsaFit, CsaMethod, CsaProblem, canonical_angles};
use super::problem::{check_option, xyz_angles, xyz_rotation};
use nalgebra::{Matrix3, Vector3};
use poe_core::so3::exp3;
use std::f64::consts::PI;
use std::f64::consts::{FRAC_PI_2, TAU};
use std::time::Instant;

/// Options of [`reference_optimum`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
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
pub(super) const BALL_RADIUS: f64 = PI * (1.0 - 1e-12);

/// ω(u) = ρ sin(|u|) û with ρ = [`BALL_RADIUS`]: a smooth map of ℝ³ onto the ball |ω| ≤ ρ that
/// folds at |u| = π/2, so a minimum on the boundary of the ball is an interior stationary point in
/// u (Levenberg–Marquardt in the XYZ angles stalls there, where E jumps between the two screws of
/// a half turn).
pub(super) fn omega_of_u(u: &[f64; 3]) -> Vector3<f64> {
    let u = Vector3::from(*u);
    let n = u.norm();
    let sinc = if n < 1e-4 { 1.0 - n * n / 6.0 } else { n.sin() / n };
    u * (BALL_RADIUS * sinc)
}

/// A u with ω(u) = `omega` (|u| ≤ π/2; |ω| is clamped to the ball).
pub(super) fn u_of_omega(omega: &Vector3<f64>) -> [f64; 3] {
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
pub(super) fn levenberg_marquardt(
    problem: &CsaProblem,
    u0: [f64; 3],
    max_iter: usize,
) -> ([f64; 3], f64, usize, usize) {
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
