//! Numerical inverse kinematics: Newton–Raphson on SE(3) (Eq. 3.18–3.19; Modern Robotics §6.2),
//! made robust with damped least squares, step clamping, joint-limit projection, a null-space
//! secondary objective and random restarts.
//!
//! # The iteration
//! Given the target T_sd and the current tool pose T_sb(θⁱ), one iteration computes an error e
//! and a Jacobian J, then steps θⁱ⁺¹ = θⁱ + Δθ with
//!
//! ```text
//! Δθ = J† e,   J† = Jᵀ(JJᵀ + λ²1)⁻¹          (Eq. 3.19 when λ = 0: J† = Jᵀ(JJᵀ)⁻¹)
//! ```
//!
//! | task, frame            | e                                              | J                     |
//! |------------------------|------------------------------------------------|-----------------------|
//! | `Full`, `Space`        | V_s = Ad_{T_sb} log(T_sb⁻¹T_sd)  (Eq. 3.18)    | J_s (rows ω, v)       |
//! | `Full`, `Body`         | V_b = log(T_sb⁻¹T_sd)                          | J_b (rows ω, v)       |
//! | `PositionOnly`         | p_d − p                                        | ṗ rows: v_i + ω_i × p |
//! | `Weighted { w }`       | (w·ω_err, p_d − p), ω_err = R log(RᵀR_d)       | (w·ω_i, v_i + ω_i × p)|
//!
//! JJᵀ is 6×6 (3×3 for position only); it is factored by Cholesky on the stack. With λ = 0 and
//! a full-rank J the space and body forms give the same step (the minimum-norm Δθ with
//! J_s Δθ = V_s is the one with J_b Δθ = V_b, since J_s = Ad_{T_sb} J_b and V_s = Ad_{T_sb} V_b);
//! they differ through the damping. The position-only and weighted errors are written in
//! world-aligned axes whatever `frame` says: a rotation of the rows changes neither the
//! least-squares problem nor the damping, so the tool-aligned form would give the same iterates.
//!
//! # Damping: adaptive λ
//! λ² = `damping`² + `error_damping`·‖e‖² (e in rad and m), a Levenberg–Marquardt rule after
//! Sugihara ("Solvability-unconcerned inverse kinematics by the Levenberg–Marquardt method",
//! IEEE T-RO 27(5), 2011, who uses ½‖e‖²). Far from the target the error term shortens the step,
//! so a near-singular J (the Sawyer stretched out at θ = 0, a target on the workspace boundary)
//! gives a bounded, gradient-like step instead of a huge one. As the error vanishes λ →
//! `damping` (default 1e-4), negligible next to σ²_min of a well-conditioned J, so the step
//! becomes the pseudo-inverse step of Eq. 3.19 and convergence is quadratic; near a singularity
//! `damping` keeps JJᵀ + λ²1 positive definite (were it 0 at an exact singularity, the
//! factorization falls back to a tiny λ). On the Sawyer sweep of `benches/` (10 000 targets
//! from θ = 0), `error_damping` = 0.05 takes 12 % fewer iterations than 0 (pure clamped
//! Newton) and 25 % fewer than Sugihara's 0.5; success is the same within 0.02 %.
//!
//! # Step clamp
//! If ‖Δθ‖∞ > `max_step`, Δθ is scaled down (direction kept) to ‖Δθ‖∞ = `max_step`.
//!
//! # Joint limits: free stage, then clamping with re-solve (an active set)
//! With `respect_limits`, every attempt starts inside the limits: the seed is moved into them
//! first (a revolute joint by whole turns when that lands inside, which leaves the pose
//! unchanged; otherwise clamped to the nearer bound), and restarts are drawn inside. Then:
//! 1. **Free stage.** The iteration runs without limits until it meets the tolerances or
//!    stalls. A converged θ outside the limits is moved into them as the seed was (so a
//!    revolute joint past its bound by a whole turn costs nothing) and, if that changed the
//!    pose, goes on to stage 2; a stalled one goes on to stage 2 from its projection.
//! 2. **Limited stage.** Each step keeps θ inside: a revolute joint whose new value leaves its
//!    range but lands inside after ±2π is wrapped (same pose); any other joint that would cross
//!    a bound is stopped exactly at it and locked for this iteration, its column is removed from
//!    J, the error is reduced by its (truncated) motion J_i Δθ_i, and the step of the remaining
//!    joints is solved again, up to n times. A joint at a bound that the step pushes outward
//!    therefore no longer takes part, and the others take over its share of the motion, which
//!    keeps the iteration converging where plain clamping stalls.
//!
//! Only iterates inside the limits are ever returned. Why two stages: the active set alone
//! keeps iterates from crossing a bound on their way to a solution that lies inside, and then
//! stalls at that bound; on seeded random 6- and 7-DoF chains with ±2–2.8 rad limits the free
//! stage cut the attempts needed 1.1–2.6× and the failures after 20 restarts from 27 to 4 in
//! 900 targets (3 chains × 300). On the Sawyer (ranges of 5.9–9.4 rad) both give ≥ 99.97 %.
//!
//! # Null space
//! With [`NullSpace`] { preferred θ_p, gain k } and z = k(θ_p − θ), the step is
//! Δθ = J†e + (1 − J†J) z: the secondary motion lies in the null space of the task (exactly so
//! for λ = 0), and both parts come from one factorization of JJᵀ + λ²1. The task has priority:
//! after the clamp of J†e to `max_step`, the null-space part is scaled into what is left of
//! `max_step`, and at an iterate that does not meet the tolerances to no more than the task step
//! itself. (Moving along the self-motion manifold by u adds a task error of order ‖u‖²; were the
//! null-space motion not to fade with the task step, a large gain would keep the task from
//! converging.) So the iteration alternates: a converged iterate takes the full null-space step,
//! the next ones mostly correct the task, and the attempt keeps going until the step of a
//! converged iterate is below [`NULLSPACE_STEP_TOL`] in ‖Δθ‖∞, or no converged iterate has come
//! nearer θ_p for [`STALL_ITERATIONS`] steps, or `max_iterations` is reached. It returns the
//! converged iterate nearest θ_p: a local minimum of ‖θ − θ_p‖ on the self-motion manifold, so
//! a 7-DoF arm settles near θ_p instead of wherever the iteration happened to stop.
//!
//! # Attempts and restarts
//! The first attempt starts from the seed. An attempt ends when it meets the tolerances, after
//! `max_iterations` steps, or when it stalls: the score max(‖p − p_d‖/ε_v, angle/ε_ω) has not
//! fallen by [`STALL_DECREASE`] within [`STALL_ITERATIONS`] steps. Then up to `restarts` further
//! attempts start from θ drawn uniformly within the limits (a missing bound is replaced by one a
//! turn, 2π, from the other, or by ±π; prismatic joints use ±[`RESTART_SPAN_PRISMATIC`] m) by a
//! SplitMix64 generator seeded from `seed`, so a call is deterministic.
//!
//! # Convergence
//! The tolerances are on frame-independent errors: the rotation angle between achieved and
//! target orientation, angle(R_sbᵀR_sd) ≤ `eps_omega` (rad), and the tool position error
//! ‖p − p_d‖ ≤ `eps_v` (m). The thesis stops when ‖ω_s‖ < ε_ω and ‖v_s‖ < ε_v (after
//! Eq. 3.19), as MR's `IKinSpace` does; ‖ω_s‖ is the same angle, but ‖v_s‖ is the velocity of
//! the point at the origin of {s}, which grows with the tool's distance from {s} and is not a
//! position error. `PositionOnly` ignores the orientation; `Weighted` with w > 0 checks both.

use crate::rng::SplitMix64;
use nalgebra::Vector3;
use poe_core::dls::Cholesky;
use poe_core::se3::{angular, log6, point_velocity};
use poe_core::so3::{log3, rotation_angle, so3_deviation};
use poe_core::{Data, Error as CoreError, JointKind, MAX_DOF, Model, Pose, tolerance};

pub mod rates;
pub mod tracking;

/// An attempt stalls when its score has not fallen by this fraction within [`STALL_ITERATIONS`].
pub const STALL_DECREASE: f64 = 0.05;
/// Steps an attempt may go without a [`STALL_DECREASE`] fall of its score before it is abandoned.
pub const STALL_ITERATIONS: usize = 10;
/// With a [`NullSpace`] objective, a converged attempt stops once ‖Δθ‖∞ is below this (rad or m).
pub const NULLSPACE_STEP_TOL: f64 = 1.0e-4;
/// Half-width (m) of the restart range of a prismatic joint with a missing bound.
pub const RESTART_SPAN_PRISMATIC: f64 = 1.0;

const TWO_PI: f64 = 2.0 * core::f64::consts::PI;

/// Which Jacobian and error twist the full-pose step uses (see the [module docs](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IkFrame {
    /// V_s = Ad_{T_sb} log(T_sb⁻¹T_sd) with J_s: twist at the origin of {s}, axes of {s} (Eq. 3.18).
    #[default]
    Space,
    /// V_b = log(T_sb⁻¹T_sd) with J_b: twist at the tool origin, tool axes (MR `IKinBody`).
    Body,
}

/// What the solver has to match.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum IkTask {
    /// Position and orientation of the tool.
    #[default]
    Full,
    /// The tool position only; the orientation is free (and reported, not checked).
    PositionOnly,
    /// Position and orientation, the orientation rows scaled by `orientation_weight` (m/rad) in
    /// the least-squares step: ‖p − p_d‖² + w²‖ω_err‖² is what a damped step trades off.
    /// Converges under the same tolerances as [`IkTask::Full`]; w = 0 is [`IkTask::PositionOnly`].
    Weighted { orientation_weight: f64 },
}

/// A secondary objective: move toward `preferred` in the null space of the task.
///
/// Each step adds (1 − J†J)·`gain`·(θ_pref − θ) (see the [module docs](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct NullSpace {
    /// θ_pref (dim `model.dof()`), rad or m.
    pub preferred: Vec<f64>,
    /// k ∈ (0, 1]: the fraction of θ_pref − θ asked for per step (dimensionless).
    pub gain: f64,
}

impl NullSpace {
    /// Default gain of [`NullSpace::mid_range`].
    pub const DEFAULT_GAIN: f64 = 0.5;

    /// Toward `preferred` with gain `gain`.
    pub fn new(preferred: Vec<f64>, gain: f64) -> NullSpace {
        NullSpace { preferred, gain }
    }

    /// Toward the middle of every joint's range (0 for a joint with a missing bound), with
    /// [`NullSpace::DEFAULT_GAIN`]: keeps a redundant arm away from its limits.
    pub fn mid_range(model: &Model) -> NullSpace {
        let preferred = model
            .joints()
            .iter()
            .map(|j| {
                let (lo, hi) = (j.limits.lower, j.limits.upper);
                if lo.is_finite() && hi.is_finite() { 0.5 * (lo + hi) } else { 0.0 }
            })
            .collect();
        NullSpace { preferred, gain: Self::DEFAULT_GAIN }
    }
}

/// Options of [`ik`]. Every threshold is here, with its unit; see the [module docs](self).
///
/// ```
/// use poe_ik::ik::{IkFrame, IkOptions, IkTask};
/// let opts = IkOptions { frame: IkFrame::Body, task: IkTask::PositionOnly, ..IkOptions::default() };
/// assert_eq!(opts.eps_v, 1.0e-6);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct IkOptions {
    /// Largest accepted rotation angle between achieved and target orientation, rad (1e-6).
    pub eps_omega: f64,
    /// Largest accepted tool position error ‖p − p_d‖, m (1e-6).
    pub eps_v: f64,
    /// Most steps per attempt (100).
    pub max_iterations: usize,
    /// λ floor of the adaptive damping λ² = damping² + error_damping·‖e‖² (1e-4; see the
    /// [module docs](self)). Units of e: rad and m.
    pub damping: f64,
    /// The error term's coefficient in λ² = damping² + error_damping·‖e‖² (0.05, dimensionless).
    pub error_damping: f64,
    /// Largest ‖Δθ‖∞ of one step, rad or m (0.5).
    pub max_step: f64,
    /// Random restarts within the limits after the attempt from the seed fails (20).
    pub restarts: usize,
    /// Seed of the restart generator (SplitMix64).
    pub seed: u64,
    /// Space or body form of the full-pose step (Space, as Eq. 3.18).
    pub frame: IkFrame,
    /// Full pose, position only or weighted (Full).
    pub task: IkTask,
    /// Keep θ within the position limits (true).
    pub respect_limits: bool,
    /// Optional null-space secondary objective (None).
    pub nullspace: Option<NullSpace>,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            eps_omega: 1.0e-6,
            eps_v: 1.0e-6,
            max_iterations: 100,
            damping: 1.0e-4,
            error_damping: 0.05,
            max_step: 0.5,
            restarts: 20,
            seed: 0x1CE_5EED,
            frame: IkFrame::Space,
            task: IkTask::Full,
            respect_limits: true,
            nullspace: None,
        }
    }
}

impl IkOptions {
    /// Checks the options against `model`.
    ///
    /// # Errors
    /// [`IkError::InvalidOptions`] naming the offending field: a tolerance or `max_step` that is
    /// not positive and finite, `max_iterations` = 0, a negative or non-finite `damping`,
    /// `error_damping` or orientation weight, or a null-space objective of the wrong size, with a
    /// non-finite entry or with a gain outside (0, 1].
    pub fn validate(&self, model: &Model) -> Result<(), IkError> {
        let positive = |name: &str, x: f64| {
            if x > 0.0 && x.is_finite() {
                Ok(())
            } else {
                Err(IkError::InvalidOptions(format!("{name} must be positive and finite, got {x}")))
            }
        };
        positive("eps_omega", self.eps_omega)?;
        positive("eps_v", self.eps_v)?;
        positive("max_step", self.max_step)?;
        if self.max_iterations == 0 {
            return Err(IkError::InvalidOptions("max_iterations must be at least 1".into()));
        }
        for (name, x) in [("damping", self.damping), ("error_damping", self.error_damping)] {
            if !(x >= 0.0 && x.is_finite()) {
                return Err(IkError::InvalidOptions(format!("{name} must be non-negative and finite, got {x}")));
            }
        }
        if let IkTask::Weighted { orientation_weight: w } = self.task
            && !(w >= 0.0 && w.is_finite())
        {
            return Err(IkError::InvalidOptions(format!(
                "orientation_weight must be non-negative and finite, got {w}"
            )));
        }
        if let Some(ns) = &self.nullspace {
            if ns.preferred.len() != model.dof() {
                return Err(IkError::InvalidOptions(format!(
                    "nullspace.preferred: expected {} values, got {}",
                    model.dof(),
                    ns.preferred.len()
                )));
            }
            if let Some((i, x)) = ns.preferred.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(IkError::InvalidOptions(format!("nullspace.preferred[{i}] is not finite: {x}")));
            }
            if !(ns.gain > 0.0 && ns.gain <= 1.0) {
                return Err(IkError::InvalidOptions(format!("nullspace.gain must be in (0, 1], got {}", ns.gain)));
            }
        }
        Ok(())
    }
}

/// A joint vector and how well it reaches the target.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// θ (dim `model.dof()`), rad or m; within the limits when `respect_limits` was set.
    pub joints: Vec<f64>,
    /// Whether the tolerances are met.
    pub converged: bool,
    /// Steps taken, summed over attempts.
    pub iterations: usize,
    /// Attempts made: 1 for the seed, plus the restarts used.
    pub attempts: usize,
    /// Rotation angle of R_sbᵀR_sd, rad (reported for `PositionOnly` too, but not checked).
    pub error_omega: f64,
    /// ‖p − p_d‖ (m).
    pub error_v: f64,
}

/// Why [`ik`] gave no solution.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// No attempt met the tolerances; `best` is the closest iterate found (inside the limits
    /// when `respect_limits` is set), with its residuals, attempts and iterations.
    ///
    /// When: the target is out of reach (then `best` is the nearest pose found, usually on the
    /// workspace boundary), reachable only at or beyond the joint limits, or reachable but not
    /// found within 1 + `restarts` attempts. To handle: use `best` if its residual is
    /// acceptable, or retry with a seed nearer the answer, more `restarts`, a different `seed`,
    /// looser tolerances or a position-only/weighted task.
    #[error(
        "IK did not converge after {} attempts ({} iterations): position error {} m, rotation error {} rad",
        best.attempts, best.iterations, Sig3(best.error_v), Sig3(best.error_omega)
    )]
    NotConverged { best: IkSolution },
    /// A seed of the wrong size or with NaN/∞, or a `Data` made for another model.
    #[error("invalid IK input: {0}")]
    Input(CoreError),
    /// The target is not in SE(3) (rotation not orthonormal to `poe_core::tolerance::ROTATION`,
    /// or a non-finite entry).
    #[error("IK target is not a rigid transform (rotation not orthonormal, or NaN/infinite entries)")]
    InvalidTarget,
    /// Inconsistent options (see [`IkOptions::validate`]).
    #[error("invalid IK options: {0}")]
    InvalidOptions(String),
}

/// Displays a residual with 3 significant digits ("0.0123", "1.80", "4.56e-7").
struct Sig3(f64);

impl core::fmt::Display for Sig3 {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let x = self.0;
        let a = x.abs();
        if x == 0.0 || !x.is_finite() {
            write!(f, "{x}")
        } else if (1e-3..1e4).contains(&a) {
            let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
            write!(f, "{x:.decimals$}")
        } else {
            write!(f, "{x:.2e}")
        }
    }
}

impl From<CoreError> for IkError {
    fn from(e: CoreError) -> Self {
        IkError::Input(e)
    }
}

/// Inverse kinematics of the tool: θ with T_sb(θ) = T_sd, by damped Newton–Raphson
/// (Eq. 3.18–3.19; Modern Robotics §6.2.2) with limits, null space and restarts as in the
/// [module docs](self).
///
/// - `target`: T_sd, the desired tool pose in {s} (m).
/// - `seed`: θ⁰ (dim `model.dof()`), rad or m; may lie outside the limits.
/// - `data`: scratch for `model` (left holding FK and the Jacobian of the last iterate).
///
/// Only the returned `Vec` allocates; the iteration runs on the stack.
///
/// ```
/// use approx::assert_relative_eq;
/// use poe_core::{Data, robots};
/// use poe_ik::ik::{IkOptions, ik};
/// let model = robots::sawyer();
/// let mut data = Data::new(&model);
/// let q = [0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5];
/// let target = model.fk_space(&mut data, &q).unwrap();
/// let sol = ik(&model, &mut data, &target, &[0.0; 7], &IkOptions::default()).unwrap();
/// assert!(sol.converged && model.within_limits(&sol.joints));
/// let t = model.fk_space(&mut data, &sol.joints).unwrap();
/// assert_relative_eq!(t.translation, target.translation, epsilon = 1.0e-6);
/// assert_relative_eq!(t.rotation, target.rotation, epsilon = 1.0e-6);
/// ```
///
/// # Errors
/// - [`IkError::NotConverged`] with the best iterate and its residuals when no attempt meets
///   the tolerances (unreachable targets end here, after at most 1 + `restarts` attempts);
/// - [`IkError::Input`] for a seed of the wrong size or with NaN/∞, or a `data` of another size;
/// - [`IkError::InvalidTarget`] for a target outside SE(3);
/// - [`IkError::InvalidOptions`] from [`IkOptions::validate`].
pub fn ik(
    model: &Model,
    data: &mut Data,
    target: &Pose,
    seed: &[f64],
    opts: &IkOptions,
) -> Result<IkSolution, IkError> {
    solve(model, data, target, seed, opts, opts.frame)
}

/// [`ik`] with the space form V_s = Ad_{T_sb} log(T_sb⁻¹T_sd), J_s (Eq. 3.18–3.19; MR
/// `IKinSpace`), whatever `opts.frame` says.
///
/// # Errors
/// As [`ik`].
pub fn ik_space(
    model: &Model,
    data: &mut Data,
    target: &Pose,
    seed: &[f64],
    opts: &IkOptions,
) -> Result<IkSolution, IkError> {
    solve(model, data, target, seed, opts, IkFrame::Space)
}

/// [`ik`] with the body form V_b = log(T_sb⁻¹T_sd), J_b (MR `IKinBody`), whatever `opts.frame`
/// says.
///
/// # Errors
/// As [`ik`].
pub fn ik_body(
    model: &Model,
    data: &mut Data,
    target: &Pose,
    seed: &[f64],
    opts: &IkOptions,
) -> Result<IkSolution, IkError> {
    solve(model, data, target, seed, opts, IkFrame::Body)
}

// ---------------------------------------------------------------------------------------------
// Implementation.

/// The rows the step works with.
#[derive(Clone, Copy, PartialEq)]
enum Rows {
    /// Full twist (ω, v) in the space or body frame.
    Twist(IkFrame),
    /// Position only, 3 rows.
    Position,
    /// (w·ω, ṗ), 6 rows.
    Weighted(f64),
}

/// Everything fixed for one call.
struct Problem<'a> {
    model: &'a Model,
    target: &'a Pose,
    n: usize,
    rows: Rows,
    check_rotation: bool,
    eps_v: f64,
    eps_omega: f64,
    max_iterations: usize,
    damping2: f64,
    error_damping: f64,
    max_step: f64,
    limits: bool,
    lower: [f64; MAX_DOF],
    upper: [f64; MAX_DOF],
    revolute: [bool; MAX_DOF],
    nullspace: Option<(&'a [f64], f64)>,
}

/// The outcome of one attempt (or of the whole search).
#[derive(Clone, Copy)]
struct Best {
    q: [f64; MAX_DOF],
    score: f64,
    /// ‖θ − θ_pref‖² of a converged iterate under a null-space objective (0 without one).
    cost: f64,
    error_v: f64,
    error_omega: f64,
    converged: bool,
}

impl Best {
    const NONE: Best = Best {
        q: [0.0; MAX_DOF],
        score: f64::INFINITY,
        cost: f64::INFINITY,
        error_v: f64::INFINITY,
        error_omega: f64::INFINITY,
        converged: false,
    };
}

/// Error and Jacobian at one iterate, columns of J stored contiguously.
struct Linearization {
    e: [f64; 6],
    jac: [[f64; 6]; MAX_DOF],
    error_v: f64,
    error_omega: f64,
}

fn solve(
    model: &Model,
    data: &mut Data,
    target: &Pose,
    seed: &[f64],
    opts: &IkOptions,
    frame: IkFrame,
) -> Result<IkSolution, IkError> {
    let n = model.dof();
    if data.dof() != n {
        return Err(IkError::Input(CoreError::SizeMismatch { what: "IK data", expected: n, got: data.dof() }));
    }
    if seed.len() != n {
        return Err(IkError::Input(CoreError::SizeMismatch { what: "IK seed", expected: n, got: seed.len() }));
    }
    if let Some(index) = poe_core::first_non_finite(seed) {
        return Err(IkError::Input(CoreError::NonFinite { what: "IK seed", index }));
    }
    let finite = target.rotation.iter().chain(target.translation.iter()).all(|x| x.is_finite());
    // With finite entries the deviation is finite: a plain comparison suffices.
    if !finite || so3_deviation(&target.rotation) > tolerance::ROTATION {
        return Err(IkError::InvalidTarget);
    }
    opts.validate(model)?;

    let (rows, check_rotation) = match opts.task {
        IkTask::Full => (Rows::Twist(frame), true),
        IkTask::PositionOnly => (Rows::Position, false),
        IkTask::Weighted { orientation_weight: 0.0 } => (Rows::Position, false),
        IkTask::Weighted { orientation_weight } => (Rows::Weighted(orientation_weight), true),
    };
    let mut p = Problem {
        model,
        target,
        n,
        rows,
        check_rotation,
        eps_v: opts.eps_v,
        eps_omega: opts.eps_omega,
        max_iterations: opts.max_iterations,
        damping2: opts.damping * opts.damping,
        error_damping: opts.error_damping,
        max_step: opts.max_step,
        limits: opts.respect_limits,
        lower: [f64::NEG_INFINITY; MAX_DOF],
        upper: [f64::INFINITY; MAX_DOF],
        revolute: [false; MAX_DOF],
        nullspace: opts.nullspace.as_ref().map(|ns| (ns.preferred.as_slice(), ns.gain)),
    };
    for (i, j) in model.joints().iter().enumerate() {
        p.lower[i] = j.limits.lower;
        p.upper[i] = j.limits.upper;
        p.revolute[i] = j.kind == JointKind::Revolute;
    }

    let mut rng = SplitMix64(opts.seed);
    let mut q = [0.0; MAX_DOF];
    q[..n].copy_from_slice(seed);
    if p.limits {
        for i in 0..n {
            q[i] = p.project(i, q[i]);
        }
    }
    let mut best = Best::NONE;
    let mut iterations = 0;
    let mut attempts = 0;
    loop {
        attempts += 1;
        let (found, used) = p.attempt(data, q);
        iterations += used;
        if found.converged || found.score < best.score {
            best = found;
        }
        if best.converged || attempts > opts.restarts {
            break;
        }
        p.random_start(&mut rng, seed, &mut q);
    }
    let sol = IkSolution {
        joints: best.q[..n].to_vec(),
        converged: best.converged,
        iterations,
        attempts,
        error_omega: best.error_omega,
        error_v: best.error_v,
    };
    if sol.converged { Ok(sol) } else { Err(IkError::NotConverged { best: sol }) }
}

impl Problem<'_> {
    /// θ_i moved into its limits: a revolute joint by whole turns when that lands inside,
    /// otherwise clamped to the nearer bound (for a revolute joint, nearer around the circle).
    fn project(&self, i: usize, x: f64) -> f64 {
        let (lo, hi) = (self.lower[i], self.upper[i]);
        if x >= lo && x <= hi {
            return x;
        }
        if !self.revolute[i] || !lo.is_finite() || !hi.is_finite() {
            return x.clamp(lo, hi);
        }
        // c ∈ [lo, lo + 2π), the same angle as x.
        let c = x - TWO_PI * ((x - lo) / TWO_PI).floor();
        if c <= hi {
            return c;
        }
        if c - hi <= lo + TWO_PI - c { hi } else { lo }
    }

    /// The same angle as x within the limits if a whole turn gets there, for a revolute joint.
    #[inline]
    fn wrap(&self, i: usize, x: f64) -> Option<f64> {
        if !self.revolute[i] {
            return None;
        }
        let (lo, hi) = (self.lower[i], self.upper[i]);
        let y = if x > hi { x - TWO_PI * ((x - hi) / TWO_PI).ceil() } else { x + TWO_PI * ((lo - x) / TWO_PI).ceil() };
        (y >= lo && y <= hi).then_some(y)
    }

    fn random_start(&self, rng: &mut SplitMix64, seed: &[f64], q: &mut [f64; MAX_DOF]) {
        for i in 0..self.n {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            let (span, mid) = if self.revolute[i] { (TWO_PI, 0.0) } else { (2.0 * RESTART_SPAN_PRISMATIC, seed[i]) };
            let (a, b) = match (lo.is_finite(), hi.is_finite()) {
                (true, true) => (lo, hi),
                (true, false) => (lo, lo + span),
                (false, true) => (hi - span, hi),
                (false, false) => (mid - 0.5 * span, mid + 0.5 * span),
            };
            q[i] = a + (b - a) * rng.unit();
        }
    }

    /// Score used to rank iterates: the worst error relative to its tolerance.
    #[inline]
    fn score(&self, error_v: f64, error_omega: f64) -> f64 {
        let sv = error_v / self.eps_v;
        if self.check_rotation { sv.max(error_omega / self.eps_omega) } else { sv }
    }

    /// FK, Jacobian and error at q; false if q was refused (cannot happen: the seed is checked
    /// and steps are finite).
    #[inline]
    fn linearize(&self, data: &mut Data, q: &[f64; MAX_DOF], lin: &mut Linearization) -> bool {
        let n = self.n;
        let body = self.rows == Rows::Twist(IkFrame::Body);
        let jac = if body { self.model.jacobian_body(data, &q[..n]) } else { self.model.jacobian_space(data, &q[..n]) };
        let Ok(jac) = jac else { return false };
        for i in 0..n {
            let c = jac.column(i);
            lin.jac[i] = [c[0], c[1], c[2], c[3], c[4], c[5]];
        }
        let t_sb = *data.tool_pose();
        let dp = self.target.translation - t_sb.translation;
        lin.error_v = dp.norm();
        match self.rows {
            Rows::Twist(frame) => {
                let v_b = log6(&t_sb.inv_mul(self.target));
                lin.error_omega = angular(&v_b).norm();
                let e = if frame == IkFrame::Space { t_sb.act_twist(&v_b) } else { v_b };
                lin.e = [e[0], e[1], e[2], e[3], e[4], e[5]];
            }
            Rows::Position | Rows::Weighted(_) => {
                let r_bd = t_sb.rotation.tr_mul(&self.target.rotation);
                let p = t_sb.translation;
                let w = if let Rows::Weighted(w) = self.rows { w } else { 0.0 };
                if w > 0.0 {
                    let w_b = log3(&r_bd);
                    lin.error_omega = w_b.norm();
                    let w_s = t_sb.rotation * w_b * w;
                    lin.e = [w_s.x, w_s.y, w_s.z, dp.x, dp.y, dp.z];
                } else {
                    lin.error_omega = rotation_angle(&r_bd);
                    lin.e = [dp.x, dp.y, dp.z, 0.0, 0.0, 0.0];
                }
                // Columns become (w·ω_i, v_i + ω_i × p), or (v_i + ω_i × p, 0) for position only.
                for i in 0..n {
                    let c = &lin.jac[i];
                    let om = Vector3::new(c[0], c[1], c[2]);
                    let pd = point_velocity(&om, &Vector3::new(c[3], c[4], c[5]), &p);
                    lin.jac[i] = if w > 0.0 {
                        [w * om.x, w * om.y, w * om.z, pd.x, pd.y, pd.z]
                    } else {
                        [pd.x, pd.y, pd.z, 0.0, 0.0, 0.0]
                    };
                }
            }
        }
        true
    }

    /// One attempt from `q`: the best iterate and the number of steps taken.
    fn attempt(&self, data: &mut Data, mut q: [f64; MAX_DOF]) -> (Best, usize) {
        let mut lin = Linearization { e: [0.0; 6], jac: [[0.0; 6]; MAX_DOF], error_v: 0.0, error_omega: 0.0 };
        let mut best = Best::NONE;
        let mut reference = f64::INFINITY;
        let mut last_progress = 0;
        let mut steps = 0;
        let mut refine_progress = 0;
        // Stage 1 iterates without the active set; stage 2 (`free` false) with it.
        let mut free = self.limits;
        loop {
            if !self.linearize(data, &q, &mut lin) {
                return (best, steps);
            }
            let score = self.score(lin.error_v, lin.error_omega);
            let converged = score <= 1.0;
            if free && converged {
                free = false;
                if !self.inside(&q) {
                    // Into the limits by whole turns (same pose) or, failing that, clamped; then
                    // stage 2 from there.
                    for i in 0..self.n {
                        q[i] = self.project(i, q[i]);
                    }
                    reference = f64::INFINITY;
                    last_progress = steps;
                    continue;
                }
            }
            // Stage-1 iterates outside the limits are never kept (the start is inside). Among
            // converged iterates, the one nearest θ_pref is kept.
            let admissible = !free || self.inside(&q);
            let cost = if converged { self.nullspace_cost(&q) } else { 0.0 };
            if admissible
                && (if converged { !best.converged || cost < best.cost } else { !best.converged && score < best.score })
            {
                if converged {
                    refine_progress = steps;
                }
                best = Best { q, score, cost, error_v: lin.error_v, error_omega: lin.error_omega, converged };
            }
            if converged && self.nullspace.is_none() {
                return (best, steps);
            }
            if steps == self.max_iterations || (best.converged && steps - refine_progress >= STALL_ITERATIONS) {
                return (best, steps);
            }
            if score < reference * (1.0 - STALL_DECREASE) {
                reference = score;
                last_progress = steps;
            } else if !best.converged && steps - last_progress >= STALL_ITERATIONS {
                if !free {
                    return (best, steps);
                }
                free = false;
                for i in 0..self.n {
                    q[i] = self.project(i, q[i]);
                }
                reference = f64::INFINITY;
                last_progress = steps;
                continue;
            }
            let constrained = self.limits && !free;
            let dq = self.step(&q, &lin, converged, constrained);
            steps += 1;
            if converged {
                // Null-space refinement: stop when the secondary motion has died out (or, above,
                // when no converged iterate has come nearer θ_pref for STALL_ITERATIONS steps).
                let size = dq[..self.n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
                if size < NULLSPACE_STEP_TOL {
                    return (best, steps);
                }
            }
            for i in 0..self.n {
                q[i] += dq[i];
                if constrained && !(q[i] >= self.lower[i] && q[i] <= self.upper[i]) {
                    // Only a wrapped revolute joint gets here (others were stopped at the bound).
                    q[i] = self.wrap(i, q[i]).unwrap_or_else(|| q[i].clamp(self.lower[i], self.upper[i]));
                }
            }
        }
    }

    /// ‖θ − θ_pref‖² (0 without a null-space objective).
    #[inline]
    fn nullspace_cost(&self, q: &[f64; MAX_DOF]) -> f64 {
        self.nullspace.map_or(0.0, |(pref, _)| (0..self.n).map(|i| (q[i] - pref[i]) * (q[i] - pref[i])).sum())
    }

    #[inline]
    fn inside(&self, q: &[f64; MAX_DOF]) -> bool {
        (0..self.n).all(|i| q[i] >= self.lower[i] && q[i] <= self.upper[i])
    }

    /// The step Δθ at `q` (see the module docs), with limits handled by an active set.
    #[inline]
    /// `refining`: the attempt has met the tolerances once (the null-space motion gets its full
    /// share of the step then, before only as much as the task step).
    fn step(&self, q: &[f64; MAX_DOF], lin: &Linearization, refining: bool, limits: bool) -> [f64; MAX_DOF] {
        match self.rows {
            Rows::Position => self.step_rows::<3>(q, lin, refining, limits),
            _ => self.step_rows::<6>(q, lin, refining, limits),
        }
    }

    fn step_rows<const M: usize>(
        &self,
        q: &[f64; MAX_DOF],
        lin: &Linearization,
        refining: bool,
        limits: bool,
    ) -> [f64; MAX_DOF] {
        let n = self.n;
        let mut e = [0.0; M];
        e.copy_from_slice(&lin.e[..M]);
        let e2: f64 = e.iter().map(|x| x * x).sum();
        let lambda2 = self.damping2 + self.error_damping * e2;
        let mut z = [0.0; MAX_DOF];
        if let Some((pref, gain)) = self.nullspace {
            for i in 0..n {
                z[i] = gain * (pref[i] - q[i]);
            }
        }
        let mut locked = [false; MAX_DOF];
        let mut dq = [0.0; MAX_DOF];
        let mut dq_null = [0.0; MAX_DOF];
        for _ in 0..=n {
            // A = Σ_free J_i J_iᵀ and J z over the free joints; e is already reduced by the
            // locked joints' motion.
            let mut a = [[0.0; M]; M];
            let mut jz = [0.0; M];
            for i in 0..n {
                if locked[i] {
                    continue;
                }
                let c = &lin.jac[i];
                for row in 0..M {
                    jz[row] += c[row] * z[i];
                    for col in 0..=row {
                        a[row][col] += c[row] * c[col];
                    }
                }
            }
            let Some(l) = Cholesky::<M>::factor_raising(&a, M, lambda2) else { return [0.0; MAX_DOF] };
            // Task step J†e and null-space step (1 − J†J)z, from one factorization.
            let y_task = l.solve(e);
            let y_null = if self.nullspace.is_some() { l.solve(jz) } else { [0.0; M] };
            let (mut big_task, mut big_null) = (0.0f64, 0.0f64);
            for i in 0..n {
                if locked[i] {
                    continue;
                }
                let c = &lin.jac[i];
                let (mut t, mut u) = (0.0, z[i]);
                for row in 0..M {
                    t += c[row] * y_task[row];
                    u -= c[row] * y_null[row];
                }
                dq[i] = t;
                dq_null[i] = u;
                big_task = big_task.max(t.abs());
                big_null = big_null.max(u.abs());
            }
            if !(big_task.is_finite() && big_null.is_finite()) {
                // Cannot happen for finite inputs; never step to NaN.
                return [0.0; MAX_DOF];
            }
            // Task first: it gets up to max_step, the null-space motion what is left of it, and
            // until the attempt first converges no more than the task step itself (so that the
            // second-order task error its motion causes vanishes with the task step).
            let k_task = if big_task > self.max_step { self.max_step / big_task } else { 1.0 };
            let room = self.max_step - k_task * big_task;
            let cap = if refining { room } else { room.min(k_task * big_task) };
            let k_null = if big_null > cap { cap / big_null } else { 1.0 };
            for i in 0..n {
                if !locked[i] {
                    dq[i] = k_task * dq[i] + k_null * dq_null[i];
                }
            }
            if !limits {
                return dq;
            }
            let mut violated = false;
            for i in 0..n {
                if locked[i] {
                    continue;
                }
                let x = q[i] + dq[i];
                if x >= self.lower[i] && x <= self.upper[i] || self.wrap(i, x).is_some() {
                    continue;
                }
                // Stop at the bound and lock: the others take over the rest of the motion.
                let bound = if x > self.upper[i] { self.upper[i] } else { self.lower[i] };
                dq[i] = bound - q[i];
                locked[i] = true;
                violated = true;
                let c = &lin.jac[i];
                for row in 0..M {
                    e[row] -= c[row] * dq[i];
                }
            }
            if !violated {
                break;
            }
        }
        dq
    }
}
