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
//!   as in [`crate::path::task`]). E therefore compares the two *trajectories* sample by sample,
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

mod dqn;
mod env;
mod plan;
mod problem;
mod pso;
mod q_learning;
mod reference;

pub use dqn::{DqnOptions, fit_dqn};
pub use env::{AgentRun, CSA_ACTIONS, CsaStart, action_delta};
pub use plan::{CsaOptions, CsaPlanError, CsaPlanned, CsaSolver, FitRequest, fit, plan};
pub use problem::{
    CsaFit, CsaMethod, CsaProblem, CsaProblemOptions, DirectionGuess, canonical_angles, wrap_angle, xyz_angles,
    xyz_rotation,
};
pub use pso::{PsoOptions, fit_pso};
pub use q_learning::{QLearningOptions, fit_q_learning};
pub use reference::{ReferenceOptions, reference_optimum};

use crate::learn::LearnError;

/// Default number n of samples of E (Eq. 4.12).
pub const DEFAULT_SAMPLES: usize = 100;

/// How far the first Bézier control point may lie from the start position [m] (as the path files'
/// `poe_io::task::START_TOLERANCE_M`).
pub const START_TOLERANCE_M: f64 = 1e-3;

/// Largest ‖RᵀR − 1‖ accepted for R_start (poe-core's rotation tolerance).
pub const ROTATION_TOLERANCE: f64 = poe_core::tolerance::ROTATION;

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
    /// The time budget ([`crate::budget`]) ran out.
    #[error(transparent)]
    TimedOut(#[from] crate::budget::TimedOut),
}
