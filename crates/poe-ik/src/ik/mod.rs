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
//!    joints is solved again. A joint at a bound that the step pushes outward
//!    therefore no longer takes part, and the others take over its share of the motion, which
//!    keeps the iteration converging where plain clamping stalls. A stopped joint is set
//!    exactly to its bound, and a joint at a bound it cannot wrap past within one step (a
//!    finite range below 2π − `max_step`) starts the next step **held** there: its column is
//!    taken out of J before the first solve, and it is released (and the step solved again)
//!    only if the solution y of the others' system would move it inward, J_iᵀy pointing away
//!    from the bound. For one held joint that is exactly the test the free solve would make
//!    (by Sherman–Morrison, the free step of joint i is J_iᵀy / (1 + J_iᵀA⁻¹J_i), of the same
//!    sign), so the common case — the same joint pushed outward again — costs one Cholesky
//!    factorization instead of two; with several held joints it is the multiplier test of an
//!    active-set method. JJᵀ is formed once per step and a locked or released column is a
//!    rank-one down- or update. On the Panda (4 000 targets of `benches/src/bin/ik_arms.rs`)
//!    this cut the factorizations per step from 1.67 to 1.49 and — with several joints held,
//!    the active set differs from the free-solve test — the iterations by 3.3 % and the
//!    attempts by 5.6 %; the Sawyer, whose ranges are all wider than 2π − `max_step`, holds
//!    nothing (1.21 factorizations per step).
//!
//! Only iterates inside the limits are ever returned. Why two stages: the active set alone
//! keeps iterates from crossing a bound on their way to a solution that lies inside, and then
//! stalls at that bound; on seeded random 6- and 7-DoF chains with ±2–2.8 rad limits the free
//! stage cut the attempts needed 1.1–2.6× and the failures after 20 restarts from 27 to 4 in
//! 900 targets (3 chains × 300). On the Sawyer (ranges of 5.9–9.4 rad) both give ≥ 99.97 %.
//!
//! **A redundant chain skips the free stage** (more joints than task rows: 7 on a full pose, 4
//! on a position): it starts in stage 2. With a joint locked at its bound, a redundant arm still
//! has as many free joints as task rows, so the others take over its share; a 6-DoF arm on a
//! full pose has not, which is where the free stage pays. Counted on example-robot-data arms
//! (`benches/src/bin/ik_arms.rs`, 2 000 reachable targets from random in-limit seeds, limits
//! on): the Panda's unconstrained solutions lie outside its limits for 74 % of the targets
//! (joint 4 in [−3.07, −0.07], joint 6 in [−0.02, 3.75]); of the free-stage attempts that
//! converged outside them, 42 % then failed in stage 2 from the clamped point (813 of 1 942
//! attempts, 24 steps each), which made the Panda's mean 26.0 iterations and 1.53 attempts
//! per target against the Sawyer's 14.6 and 1.12. Starting redundant arms in stage 2 (and
//! ending a stage-2 attempt after [`STALL_ITERATIONS_LIMITED`] steps without progress) gives
//! the Panda 17.4 iterations, the xArm7 14.8 (was 20.7) and the Sawyer 12.7, success
//! unchanged; the 6-DoF z1 and the 5-DoF SO-101, run in stage 2 from the start, needed 2.3
//! and 2.6 attempts (1.7 and 2.0 with the free stage), so non-redundant chains keep it.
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
//! fallen by [`STALL_DECREASE`] within [`STALL_ITERATIONS`] steps ([`STALL_ITERATIONS_LIMITED`] in
//! the limited stage: a stall there is at a bound, and a restart is cheaper than waiting; on the
//! arms above 5 instead of 10 cut the iterations by 4–13 % at the same success, and 4 instead
//! of 5 by another 0.6–3.3 % at the same success on 4 000 targets per arm, where 3 would lose
//! one target each on the Panda, the xArm7 and the z1). Then up to `restarts` further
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

use poe_core::{Data, Error as CoreError, Model, Pose};

pub mod rates;
mod solver;
pub mod tracking;

use solver::solve;

/// An attempt stalls when its score has not fallen by this fraction within [`STALL_ITERATIONS`].
pub const STALL_DECREASE: f64 = 0.05;
/// Steps an attempt may go without a [`STALL_DECREASE`] fall of its score before it is abandoned.
pub const STALL_ITERATIONS: usize = 10;
/// [`STALL_ITERATIONS`] of the limited stage (joint limits on, after or instead of the free stage).
pub const STALL_ITERATIONS_LIMITED: usize = 4;
/// With a [`NullSpace`] objective, a converged attempt stops once ‖Δθ‖∞ is below this (rad or m).
pub const NULLSPACE_STEP_TOL: f64 = 1.0e-4;
/// Half-width (m) of the restart range of a prismatic joint with a missing bound.
pub const RESTART_SPAN_PRISMATIC: f64 = 1.0;

/// Which Jacobian and error twist the full-pose step uses (see the [module docs](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IkFrame {
    /// V_s = Ad_{T_sb} log(T_sb⁻¹T_sd) with J_s: twist at the origin of {s}, axes of {s} (Eq. 3.18).
    #[default]
    Space,
    /// V_b = log(T_sb⁻¹T_sd) with J_b: twist at the tool origin, tool axes (MR `IKinBody`).
    Body,
}

/// What the solver has to match. Serde: `{"kind": "full"}`, `{"kind": "position-only"}`,
/// `{"kind": "weighted", "orientation_weight": 0.1}`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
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
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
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
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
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
