//! The PSO fit (§4.2, Eq. 4.13–4.15) on the shared update law of [`crate::pso`].

use super::CsaError;
use super::problem::{CsaFit, CsaMethod, CsaProblem, canonical_angles, check_option, variance};
use crate::pso::{Law, constriction};
use crate::rng::SplitMix64;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
use std::time::Instant;

/// PSO options; `Default` is §4.2.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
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
    #[serde(with = "poe_core::serde_f64")]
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
pub(super) struct Particle {
    pub(super) x: [f64; 3],
    pub(super) v: [f64; 3],
    pub(super) e: f64,
    pub(super) pb: [f64; 3],
    pub(super) pb_e: f64,
    pub(super) r: [f64; 6],
}

/// The particle with the lowest personal best (the first on ties).
pub(super) fn best(swarm: &[Particle]) -> &Particle {
    swarm.iter().fold(&swarm[0], |b, p| if p.pb_e < b.pb_e { p } else { b })
}

/// Fits θ by particle swarm optimisation (§4.2): particles x_i start on a
/// `grid_per_axis`³ grid over ±`grid_half_range_rad`, with random velocities, and move by
///
/// v_i ← κ[ω v_i + c₁r₁(PB_i − x_i) + c₂r₂(GB − x_i)],  x_i ← x_i + v_i  (Eq. 4.13–4.14),
///
/// κ = 2/|2 − φ − √(φ² − 4φ)|, φ = c₁ + c₂ > 4 (Eq. 4.15, [`crate::pso::constriction`]),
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
    let law = Law { kappa, inertia: o.inertia, c1: o.c1, c2: o.c2 };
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
        crate::budget::check()?;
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
                p.v[d] = law.velocity(p.v[d], p.x[d], p.pb[d], gb[d], p.r[d], p.r[3 + d]);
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
