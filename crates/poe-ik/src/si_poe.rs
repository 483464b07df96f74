//! SI-PoE: swarm-intelligence inverse kinematics along a path with obstacle avoidance
//! (dissertation ch. 5, §5.1–5.3, Eq. 5.6–5.16, Table 5.1–5.2, Fig. 5.3).
//!
//! Each waypoint T_d(t_k) of a Cartesian trajectory is solved by particle swarm optimisation
//! (PSO) over θ ∈ ℝⁿ, warm-started from the previous solution, with a multi-objective fitness.
//! Two modes:
//!
//! # [`Mode::Faithful`]: the algorithm as published
//! - **Swarm** (§5.2.1, Fig. 5.3): 2n + 1 particles, the previous solution θ_p and θ_p ± 1 rad on
//!   one joint at a time ([`Init::Structured`]); or θ_p + U[−0.01, 0.01] rad per joint
//!   ([`Init::Random`], the comparison of Table 5.1). Velocities v⁰ ~ U[−0.1, 0.1].
//! - **Fitness** (Eq. 5.6):
//!   f = σ_p‖p − p_d‖ + σ_R·arccos((tr(R R_dᵀ) − 1)/2) + σ_Jᵀ|x − θ_p| + coll, with p, R from PoE
//!   FK (Eq. 5.7) and coll = 1 if any virtual point lies inside an obstacle (Eq. 5.9–5.10).
//!   Virtual points: the n link CG frames (Eq. 5.2–5.5) and any frames added with
//!   [`Model::add_frame`], plus the tool frame — the 8 points of §5.3 for the Sawyer (whose tool
//!   frame M_se of Eq. 5.8 coincides with CG 7) — optionally with
//!   [`SiPoeOptions::interpolation`] points placed evenly on each segment between consecutive
//!   CG points (§5.1: "interpolate between them"; computed from the FK'd positions, so FK is
//!   called for the CGs only). "Inside" is [`Scene::point_distance`] < margin.
//! - **Update law** (Eq. 5.11–5.13, Table 5.2): v ← κ[ωv + c1 r1 (PB − x) + c2 r2 (GB − x)],
//!   x ← x + v, κ = 2/|2 − φ − √(φ² − 4φ)|, φ = c1 + c2 = 4.5 → κ = 0.5, ω = 1, c1 = 2, c2 = 2.5;
//!   r1, r2 ~ U[0, 1] are scalars per particle and iteration (as printed: they are not vectors in
//!   Eq. 5.11; `random_per_joint` draws them per joint, the common PSO variant). Synchronous:
//!   every particle moves with GB of the previous iteration.
//! - **Stop**: after `max_iterations` (20) updates or when f_GB < `fitness_goal` (0.0005).
//! - **Post-processing** (§5.3): a centred moving-average filter of the joint trajectory
//!   ([`moving_average`], window 5), and joint rates by finite differences of the filtered
//!   positions ([`finite_difference_rates`]; [`crate::tracking::bezier_rates`] gives the §3.2.4
//!   Bézier-fit rates instead). The QPFJ finite-jerk joint profile (Eq. 5.14–5.16, [`qpfj`]) and
//!   the via-point "sewing" the thesis proposes ([`qpfj_sew`]) are separate functions.
//!
//! Deviations, in both modes: particles are projected onto the joint position limits (their
//! velocity component is zeroed where clamped) — the thesis does not mention limits, and a plan
//! beyond them cannot run; and a waypoint whose global best still has coll = 1 is an error
//! ([`SiPoeError::NoCollisionFreePosture`]) instead of a silent collision.
//!
//! # [`Mode::Default`]: what poe adds
//! - **Real link geometry**: the collision term is
//!   coll = `collision_penalty` + w·(margin − d) when d < margin, else 0, with d the signed
//!   distance between the link primitives of a [`RobotGeometry`] and the obstacles
//!   ([`CollisionChecker::clearance`]), w = `clearance_weight` (1000 /m): any clear posture with a
//!   tool error below 1 m beats any colliding one, and among colliding ones the swarm is pulled
//!   out along d.
//! - **Predictor**: an extra particle θ_p + Δt·θ̇_p, with θ̇_p the exact task rate at θ_p
//!   ([`joint_rates`]). The joint term penalises the deviation from this prediction rather than
//!   from θ_p ([`JointReference::Predicted`]): σ_Jᵀ|x − θ_p| charges for keeping pace with the
//!   path (it biases the arm to lag), σ_Jᵀ|x − θ_pred| only for motion beyond the minimum-norm
//!   continuation (a joint-acceleration rather than joint-velocity penalty).
//! - **Refinement** ([`SiPoeOptions::refine`]): from the swarm's answer, a collision-aware damped
//!   least-squares iteration with three priority levels, solved per step by nested projections:
//!   1. clearance constraints: every close pair (d < required + buffer, [`CollisionChecker::close_pairs`])
//!      whose distance the step would take below required + buffer/2 gets the row
//!      g = nᵀJ_pt(x) (n the unit normal from obstacle to link, x the closest point on link L,
//!      J_pt(x) columns v_k + ω_k × x of the space Jacobian for joints k ≤ L, 0 beyond) and the
//!      equality g·Δθ = required + buffer/2 − d (an active set, re-checked up to 3 times);
//!   2. the task: Δθ_T = (T N_G)†(e − T Δθ_G) in the null space N_G = 1 − G†G of the active
//!      constraints, T the tool point Jacobian (rows v_k + ω_k × p; with σ_R > 0 also the angular
//!      rows ω_k) and e = (p_d − p) (and R log(RᵀR_d));
//!   3. in the null space of both, z = k(θ_ref − θ) (a pull toward the predictor), plus for every
//!      pair with d < required + `push_distance` the push k_d·(required + push_distance − d)·
//!      g/‖g‖² (away from the obstacle: the arm reconfigures in its self-motion *before* a
//!      constraint pins it, after Maciejewski & Klein 1985), plus a push back into the range for
//!      a joint within `limit_buffer` of a position limit (so that avoiding an obstacle does not
//!      park a joint at its limit, where it would pin the arm).
//!
//!   Damping λ² = `refine_damping`² + 0.05‖e‖² (as [`crate::ik`]), ‖Δθ‖∞ ≤ `max_step`, joints
//!   that would leave their box are stopped at the bound and locked (their column removed) for
//!   the step. It stops when ‖p − p_d‖ ≤ `eps_position` (0.1 mm), the rotation angle ≤
//!   `eps_orientation` (if orientation is tracked) and d ≥ required, once the null-space motion
//!   has died out (‖Δθ‖∞ < 1e-4), or when the task error stalls (no 5 % fall in 8 steps) or
//!   `refine_max_iterations` is reached; the last converged iterate is kept. With
//!   [`SiPoeOptions::warm_start`] the predictor is refined *before* the swarm, and if that
//!   converges (tolerances met, clearance ≥ required) the swarm is skipped (0 iterations in the
//!   report): the swarm then works only where the refinement cannot find a clear posture from
//!   the predictor. (Requiring the fitness goal as well made the swarm run its full 20
//!   iterations at every waypoint of coarsely sampled paths, where the joint term alone exceeds
//!   0.0005, without improving the answer.) Otherwise the global best and then the next-best
//!   personal bests are refined (`refine_candidates`).
//! - **Backtracking repair**: greedy tracking can commit to the wrong side of an obstacle and
//!   end pinned there (a constraint on one link and a joint at its limit) while the path stays
//!   feasible in another branch of the redundancy. When a waypoint k fails (other than out of
//!   reach), a clear posture θ* at k is searched without the velocity box (the swarm about θ_p
//!   and IK from seeded random postures, each refined; the one nearest θ_p), and waypoints
//!   k − `backtrack_window` ..= k are planned again with the reference θ_ref blended linearly
//!   toward θ*, so that the null-space pull migrates the arm into that branch in time; at most
//!   `backtracks` repairs per plan (the report counts them).
//! - **Hard limits**: joint positions, and joint velocities as the box
//!   |θ − θ_p| ≤ v_max·Δt for every particle and refinement step (`velocity_limits`).
//! - **Continuous safety**: [`CollisionChecker::swept_clearance`] between consecutive waypoints
//!   (the straight joint-space segment, sub-sampled so that no link point moves more than
//!   `max_travel` between checks) must stay ≥ margin + max_travel/2, which bounds the continuous
//!   minimum by the margin; if not, the waypoint is solved again with the required clearance
//!   raised by one buffer per retry (`swept_retries`), then it is an error naming the segment.
//! - **Rates**: θ̇ = J†V + (1 − J†J)θ̇_fd and θ̈ = θ̈_task + (1 − J†J)θ̈_fd: the exact task rates
//!   of [`joint_rates`] (minimum norm, with the term that makes θ̈ their derivative) plus the
//!   self-motion the solved postures actually make (the null-space part of the finite
//!   differences), so that θ̇ is consistent with θ when the arm moves in its null space to avoid
//!   an obstacle, and exact for the task. [`SiPoeOptions::filter_window`] is 1 (no filter).
//!
//! # Determinism and parallelism
//! Every particle draws from its own SplitMix64 stream seeded by a hash of (`seed`, waypoint,
//! attempt, particle index), never from thread identity; particles are updated and evaluated
//! independently (in parallel with rayon when [`SiPoeOptions::parallel`] and the swarm has at
//! least `parallel_min_particles`), and PB/GB are reduced afterwards in particle order (ties
//! keep the lower index). So the same seed gives the same
//! trajectory bit for bit, whatever the number of rayon threads. [`plan_many`] runs independent
//! tasks in parallel.
//!
//! # Errors
//! Up front, a waypoint whose desired tool point lies within the margin of an obstacle
//! ([`SiPoeError::WaypointInObstacle`]); then, per waypoint in order, out of reach, no
//! collision-free posture, a velocity limit, or a swept collision (in the default mode after
//! the backtracking repairs) — each naming the first failing waypoint and its time, with the
//! plan solved so far in `partial`.

// `!(x > 0.0)` is deliberate: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::collision::{Clearance, CollisionChecker, RobotGeometry};
use crate::ik::{IkOptions, IkTask, ik};
use crate::obstacles::Scene;
use crate::plan::Plan;
use crate::rng::{SplitMix64, mix64};
use crate::task_file::Task;
use crate::tracking::{JointTrajectory, joint_rates};
use crate::trajectory::{CartesianTrajectory, TaskSample};
use nalgebra::{DMatrix, DVector, Vector3};
use poe_core::so3::{log3, rotation_angle};
use poe_core::{Data, Environment, MAX_DOF, Model, Pose};
use rayon::prelude::*;
use std::sync::Mutex;

/// Default σ_J of joint 1 (Eq. 5.6: σ_J = (0.01, 0.009, …, 0.004) for the 7 Sawyer joints).
pub const SIGMA_J_FIRST: f64 = 0.01;
/// Decrease of σ_J from one joint to the next.
pub const SIGMA_J_STEP: f64 = 0.001;
/// Smallest default σ_J (for chains longer than 10 joints).
pub const SIGMA_J_FLOOR: f64 = 0.001;

/// The default joint-motion weights σ_J for `n` joints: 0.01 − 0.001·i (i = 0..n−1), at least
/// 0.001. For n = 7 exactly Eq. 5.6's (0.01, 0.009, …, 0.004): joints near the base, which move
/// more mass, are penalised more.
///
/// ```
/// let s = poe_ik::si_poe::default_sigma_j(7);
/// assert_eq!(s.len(), 7);
/// assert!((s[0] - 0.01).abs() < 1e-15 && (s[6] - 0.004).abs() < 1e-15);
/// assert!((poe_ik::si_poe::default_sigma_j(12)[11] - 0.001).abs() < 1e-15);
/// ```
pub fn default_sigma_j(n: usize) -> Vec<f64> {
    (0..n).map(|i| (SIGMA_J_FIRST - SIGMA_J_STEP * i as f64).max(SIGMA_J_FLOOR)).collect()
}

/// Clerc's constriction factor κ = 2/|2 − φ − √(φ² − 4φ)| with φ = c1 + c2 (Eq. 5.13); `None`
/// unless φ > 4. Table 5.2: c1 = 2, c2 = 2.5 → φ = 4.5, κ = 0.5.
///
/// ```
/// assert_eq!(poe_ik::si_poe::constriction(2.0, 2.5), Some(0.5));
/// assert_eq!(poe_ik::si_poe::constriction(2.0, 2.0), None);
/// ```
pub fn constriction(c1: f64, c2: f64) -> Option<f64> {
    let phi = c1 + c2;
    (phi > 4.0 && phi.is_finite()).then(|| 2.0 / (2.0 - phi - (phi * phi - 4.0 * phi).sqrt()).abs())
}

/// Which algorithm [`plan`] runs (see the [module docs](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The dissertation's algorithm: point membership of virtual points, no refinement, moving
    /// average, finite-difference rates.
    Faithful,
    /// Real link geometry, predictor particle, collision-aware refinement to 0.1 mm, hard
    /// position and velocity limits, swept checks, exact rates.
    #[default]
    Default,
}

/// How the initial swarm is placed about the previous solution θ_p.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Init {
    /// θ_p, then θ_p ± `structured_offset` on one joint at a time (Fig. 5.3); particles beyond
    /// 2n + 1 are θ_p + U[−offset, offset] per joint.
    #[default]
    Structured,
    /// θ_p + U[−`random_offset`, `random_offset`] per joint for every particle (Table 5.1).
    Random,
}

/// What the joint term σ_Jᵀ|x − θ_ref| of the fitness measures motion from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum JointReference {
    /// θ_ref = θ_p, the previous solution (Eq. 5.6).
    Previous,
    /// θ_ref = θ_p + Δt·θ̇_p, the predictor.
    Predicted,
}

/// Options of [`plan`]. `Default` is [`Mode::Default`]; [`SiPoeOptions::faithful`] the
/// published algorithm. Units: rad, m, s.
///
/// ```
/// use poe_ik::si_poe::{Mode, SiPoeOptions};
/// let o = SiPoeOptions::faithful();
/// assert_eq!(o.mode, Mode::Faithful);
/// assert_eq!((o.max_iterations, o.fitness_goal, o.c1, o.c2), (20, 0.0005, 2.0, 2.5));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SiPoeOptions {
    /// Faithful or default algorithm (Default).
    pub mode: Mode,
    /// Structured (Fig. 5.3) or random (Table 5.1) initial swarm (Structured).
    pub init: Init,
    /// Number of swarm particles; `None` = 2n + 1 (15 for the Sawyer). The default mode adds
    /// the predictor (and the refined predictor with `warm_start`) on top.
    pub particles: Option<usize>,
    /// Offset of the structured particles from θ_p [rad or m] (1, Table 5.2).
    pub structured_offset: f64,
    /// Half-width of the random initial offsets [rad or m] (0.01, §5.2.1).
    pub random_offset: f64,
    /// Initial velocities are U[−v, v] per joint (0.1, Table 5.2).
    pub initial_velocity: f64,
    /// Inertia weight ω (1, Table 5.2).
    pub inertia: f64,
    /// Cognitive parameter c1 (2, Table 5.2).
    pub c1: f64,
    /// Social parameter c2 (2.5, Table 5.2).
    pub c2: f64,
    /// Constriction κ; `None` = Eq. 5.13 from c1 + c2 (which must then exceed 4).
    pub constriction: Option<f64>,
    /// Draw r1, r2 per joint instead of one scalar per particle and iteration (false: Eq. 5.11
    /// as printed, where r1 and r2 are scalars).
    pub random_per_joint: bool,
    /// Most swarm updates per waypoint (20, §5.2.3).
    pub max_iterations: usize,
    /// Stop when f_GB < this (0.0005, §5.2.3).
    pub fitness_goal: f64,
    /// Position weight σ_p [1/m] (1).
    pub sigma_p: f64,
    /// Orientation weight σ_R [1/rad] (0: position only, as in the thesis's runs). Orientation is
    /// tracked only when σ_R > 0 and the trajectory's orientation law tracks it.
    pub sigma_r: f64,
    /// Joint-motion weights σ_J (dim n); `None` = [`default_sigma_j`].
    pub sigma_j: Option<Vec<f64>>,
    /// Reference of the joint term; `None` = Previous (faithful) / Predicted (default).
    pub joint_reference: Option<JointReference>,
    /// Seed of every random stream.
    pub seed: u64,
    /// Required clearance \[m\]; `None` = the scene's margin.
    pub margin: Option<f64>,
    /// coll of Eq. 5.10 (1), also the constant part of the default mode's penalty.
    pub collision_penalty: f64,
    /// w of the default mode's penalty w·(margin − d) [1/m] (1000).
    pub clearance_weight: f64,
    /// Extra virtual points per segment between consecutive CG points (faithful mode; 0).
    pub interpolation: usize,
    /// Moving-average window in samples; `None` = 5 (faithful) / 1, no filter (default).
    pub filter_window: Option<usize>,
    /// Refine each waypoint (default mode only; true).
    pub refine: bool,
    /// Refine the predictor before the swarm and skip the swarm if that converges (true).
    pub warm_start: bool,
    /// How many swarm answers (GB, then the best PBs) refinement may try per waypoint (8).
    pub refine_candidates: usize,
    /// Most refinement steps per candidate (40).
    pub refine_max_iterations: usize,
    /// Tool position tolerance of the refinement \[m\] (1e-4 = 0.1 mm).
    pub eps_position: f64,
    /// Tool orientation tolerance of the refinement \[rad\] (1e-3), when orientation is tracked.
    pub eps_orientation: f64,
    /// Clearance constraints become active within this of the required clearance \[m\] (0.01).
    pub clearance_buffer: f64,
    /// λ floor of the refinement's damping (1e-4).
    pub refine_damping: f64,
    /// Gain of the refinement's null-space pull toward the reference (0.5).
    pub nullspace_gain: f64,
    /// Within this of the required clearance \[m\] the refinement pushes the links away from the
    /// obstacle in the null space of the task (0.05), so that the arm reconfigures before a
    /// constraint pins it.
    pub push_distance: f64,
    /// Gain of that push: the fraction of the missing clearance asked for per step (0.5).
    pub push_gain: f64,
    /// Within this of a position limit [rad or m] the refinement's null-space motion pushes the
    /// joint back toward its range (0.3), so that avoiding an obstacle does not park a joint at
    /// its limit, where it would pin the arm.
    pub limit_buffer: f64,
    /// Largest ‖Δθ‖∞ of one refinement step [rad or m] (0.2).
    pub max_step: f64,
    /// Largest travel of any link point between the sub-samples of a swept check \[m\] (0.002).
    /// The swept minimum must exceed the margin by half of it (the continuous minimum between
    /// sub-samples can be that much lower, see [`CollisionChecker::swept_clearance`]).
    pub max_travel: f64,
    /// Enforce |θ_k − θ_{k−1}| ≤ v_max·Δt (default mode; true).
    pub velocity_limits: bool,
    /// Re-solves of a waypoint whose segment fails the swept check (2).
    pub swept_retries: usize,
    /// Backtracking repairs per plan (4): when a waypoint fails (other than out of reach), a
    /// clear posture is searched there without the velocity box and the last
    /// `backtrack_window` waypoints are planned again with the null-space reference blended
    /// toward it.
    pub backtracks: usize,
    /// Waypoints re-planned by one repair (20).
    pub backtrack_window: usize,
    /// Damping of the pseudo-inverse of the task rates (1e-6, as [`crate::tracking`]).
    pub rate_damping: f64,
    /// Evaluate particles in parallel with rayon (true). The result does not depend on it.
    pub parallel: bool,
    /// Swarms smaller than this are evaluated serially even with `parallel` (32): one
    /// fork-join per iteration costs more than 15 fitness evaluations of ~2 µs (measured on the
    /// demo scenario, faithful mode: 63 ms serial vs 141 ms with rayon at 15 particles, 104 vs
    /// 74 ms at 31). 0 or 1 always parallelises.
    pub parallel_min_particles: usize,
}

impl Default for SiPoeOptions {
    fn default() -> Self {
        SiPoeOptions {
            mode: Mode::Default,
            init: Init::Structured,
            particles: None,
            structured_offset: 1.0,
            random_offset: 0.01,
            initial_velocity: 0.1,
            inertia: 1.0,
            c1: 2.0,
            c2: 2.5,
            constriction: None,
            random_per_joint: false,
            max_iterations: 20,
            fitness_goal: 0.0005,
            sigma_p: 1.0,
            sigma_r: 0.0,
            sigma_j: None,
            joint_reference: None,
            seed: 0x51_B0E5,
            margin: None,
            collision_penalty: 1.0,
            clearance_weight: 1000.0,
            interpolation: 0,
            filter_window: None,
            refine: true,
            warm_start: true,
            refine_candidates: 8,
            refine_max_iterations: 40,
            eps_position: 1e-4,
            eps_orientation: 1e-3,
            clearance_buffer: 0.01,
            refine_damping: 1e-4,
            nullspace_gain: 0.5,
            push_distance: 0.05,
            push_gain: 0.5,
            limit_buffer: 0.3,
            max_step: 0.2,
            max_travel: 0.002,
            velocity_limits: true,
            swept_retries: 2,
            backtracks: 4,
            backtrack_window: 20,
            rate_damping: 1e-6,
            parallel: true,
            parallel_min_particles: 32,
        }
    }
}

impl SiPoeOptions {
    /// The published algorithm (§5.2–5.3) with Table 5.2's parameters.
    pub fn faithful() -> Self {
        SiPoeOptions { mode: Mode::Faithful, ..SiPoeOptions::default() }
    }

    /// Checks the options against `model`.
    ///
    /// # Errors
    /// [`SiPoeError::InvalidInput`] naming the field.
    pub fn validate(&self, model: &Model) -> Result<(), SiPoeError> {
        let bad = |m: String| Err(SiPoeError::InvalidInput(m));
        let nonneg = [
            ("structured_offset", self.structured_offset),
            ("random_offset", self.random_offset),
            ("initial_velocity", self.initial_velocity),
            ("inertia", self.inertia),
            ("c1", self.c1),
            ("c2", self.c2),
            ("fitness_goal", self.fitness_goal),
            ("sigma_p", self.sigma_p),
            ("sigma_r", self.sigma_r),
            ("collision_penalty", self.collision_penalty),
            ("clearance_weight", self.clearance_weight),
            ("clearance_buffer", self.clearance_buffer),
            ("push_distance", self.push_distance),
            ("push_gain", self.push_gain),
            ("limit_buffer", self.limit_buffer),
            ("refine_damping", self.refine_damping),
            ("rate_damping", self.rate_damping),
        ];
        for (name, x) in nonneg {
            if !(x >= 0.0 && x.is_finite()) {
                return bad(format!("{name} must be non-negative and finite, got {x}"));
            }
        }
        for (name, x) in [
            ("eps_position", self.eps_position),
            ("eps_orientation", self.eps_orientation),
            ("max_step", self.max_step),
            ("max_travel", self.max_travel),
        ] {
            if !(x > 0.0 && x.is_finite()) {
                return bad(format!("{name} must be positive and finite, got {x}"));
            }
        }
        if !(self.nullspace_gain >= 0.0 && self.nullspace_gain <= 1.0) {
            return bad(format!("nullspace_gain must be in [0, 1], got {}", self.nullspace_gain));
        }
        if self.particles == Some(0) {
            return bad("particles must be at least 1".into());
        }
        match self.constriction {
            Some(k) if !(k > 0.0 && k.is_finite()) => return bad(format!("constriction must be positive, got {k}")),
            None if constriction(self.c1, self.c2).is_none() => {
                return bad(format!(
                    "c1 + c2 must exceed 4 for the constriction of Eq. 5.13 (got {}); or set constriction",
                    self.c1 + self.c2
                ));
            }
            _ => {}
        }
        if let Some(s) = &self.sigma_j {
            if s.len() != model.dof() {
                return bad(format!("sigma_j: expected {} values, got {}", model.dof(), s.len()));
            }
            if let Some((i, x)) = s.iter().enumerate().find(|(_, x)| !(**x >= 0.0 && x.is_finite())) {
                return bad(format!("sigma_j[{i}] must be non-negative and finite, got {x}"));
            }
        }
        if let Some(m) = self.margin
            && !(m >= 0.0 && m.is_finite())
        {
            return bad(format!("margin must be non-negative and finite, got {m}"));
        }
        if self.filter_window == Some(0) {
            return bad("filter_window must be at least 1 (1 = no filter)".into());
        }
        if self.refine_candidates == 0 {
            return bad("refine_candidates must be at least 1".into());
        }
        Ok(())
    }
}

/// Where a clearance was measured: at sample `sample` (`fraction` 0) or on the joint-space
/// segment from `sample` to `sample + 1` at `fraction` ∈ (0, 1].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ClearanceAt {
    /// Signed distance between the link and the obstacle \[m\] (< 0: penetration).
    pub distance_m: f64,
    /// Sample index (start of the segment).
    pub sample: usize,
    /// Position along the segment to the next sample (0 = at the sample).
    pub fraction: f64,
    /// The geometry part ([`RobotGeometry::parts`] index).
    pub part: usize,
    /// The link (0 base, i after joint i).
    pub link: usize,
    /// The obstacle ([`Scene::obstacles`] index).
    pub obstacle: usize,
}

/// How a waypoint was solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The swarm's global best (faithful mode, or default mode without refinement).
    Swarm,
    /// The refined predictor converged; the swarm was skipped.
    WarmStart,
    /// Refinement of the swarm's `n`-th best answer (0 = GB).
    Refined(usize),
    /// All candidates failed inside the velocity box; refining the best of them without the box
    /// landed inside it after all.
    Recovered,
}

/// Per-waypoint diagnostics.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct WaypointReport {
    /// t_k \[s\].
    pub t: f64,
    /// Swarm updates (0 when the goal was met by the initial swarm or the swarm was skipped).
    pub iterations: usize,
    /// Fitness evaluations, swarm and warm start.
    pub evaluations: usize,
    /// f_GB of the swarm, or the fitness of the accepted warm start.
    pub fitness: f64,
    /// Refinement steps, summed over the candidates tried.
    pub refine_iterations: usize,
    /// How the posture was obtained.
    pub source: Source,
    /// Extra clearance that swept-check retries demanded at this waypoint \[m\].
    pub extra_clearance_m: f64,
    /// ‖p(θ_k) − p_d(t_k)‖ of the final trajectory \[m\].
    pub position_error_m: f64,
    /// angle(R(θ_k)ᵀR_d(t_k)) of the final trajectory \[rad\].
    pub orientation_error_rad: f64,
    /// Clearance of the real geometry at θ_k \[m\] (`None` without obstacles or parts).
    pub clearance_m: Option<f64>,
    /// Smallest clearance on the segment from θ_{k−1} to θ_k \[m\].
    pub swept_clearance_m: Option<f64>,
}

/// What a plan achieved; see [`WaypointReport`] for the per-waypoint figures.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SiPoeReport {
    /// The mode that produced it.
    pub mode: Mode,
    /// The required clearance \[m\].
    pub margin_m: f64,
    /// Whether orientation was tracked (σ_R > 0 and an orientation law that tracks it).
    pub orientation_tracked: bool,
    /// One entry per solved waypoint.
    pub waypoints: Vec<WaypointReport>,
    /// max_k ‖p(θ_k) − p_d(t_k)‖ \[m\].
    pub max_position_error_m: f64,
    /// mean_k ‖p(θ_k) − p_d(t_k)‖ \[m\].
    pub mean_position_error_m: f64,
    /// max_k angle(R(θ_k)ᵀR_d(t_k)) \[rad\].
    pub max_orientation_error_rad: f64,
    /// max position error before the moving average (faithful mode) \[m\].
    pub unfiltered_max_position_error_m: Option<f64>,
    /// The smallest clearance of the real geometry over all samples and the segments between
    /// them, and where (`None` without obstacles).
    pub min_clearance: Option<ClearanceAt>,
    /// The smallest signed distance of a virtual point (Eq. 5.9) to an obstacle over the
    /// samples, the thesis's own measure \[m\].
    pub min_virtual_point_distance_m: Option<f64>,
    /// max over steps and joints of (|θ_k − θ_{k−1}|/Δt) / velocity limit.
    pub max_step_speed_ratio: f64,
    /// (waypoint, joint) of that maximum.
    pub max_step_speed_at: Option<(usize, usize)>,
    /// Backtracking repairs used (default mode).
    pub backtracks: usize,
    /// Swarm updates over all waypoints.
    pub total_iterations: usize,
    /// Fitness evaluations over all waypoints.
    pub total_evaluations: usize,
    /// Wall-clock planning time \[s\].
    pub compute_time_s: f64,
}

/// A planned joint trajectory with its task and report.
#[derive(Clone, Debug, PartialEq)]
pub struct SiPoePlan {
    /// θ, θ̇, θ̈ at the sample times.
    pub trajectory: JointTrajectory,
    /// The desired tool states at the sample times.
    pub samples: Vec<TaskSample>,
    /// Diagnostics.
    pub report: SiPoeReport,
}

impl SiPoePlan {
    /// The plan as a [`Plan`] (method "si-poe"): torques by RNEA in `env`, achieved poses,
    /// limit checks.
    ///
    /// # Errors
    /// From RNEA/FK on bad inputs (cannot happen for a plan of `model`).
    pub fn evaluate(&self, model: &Model, env: &Environment) -> Result<Plan, poe_core::Error> {
        let names = model.joints().iter().map(|j| j.name.as_str().to_string()).collect();
        Plan::evaluate(
            model,
            "si-poe",
            names,
            self.trajectory.clone(),
            &self.samples,
            env,
            self.report.orientation_tracked,
            self.report.compute_time_s,
        )
    }
}

/// Why [`plan`] stopped. Every per-waypoint variant carries the plan solved before it.
#[derive(Clone, Debug, thiserror::Error)]
pub enum SiPoeError {
    /// The desired tool point of waypoint `waypoint` is within the margin of (or inside) an
    /// obstacle: no posture can meet it. Detected before solving (`partial` is empty).
    #[error(
        "waypoint {waypoint} (t = {t:.3} s): the desired tool point is {} obstacle {} ('{name}'): signed distance {distance:.4} m, margin {margin} m",
        if *distance < 0.0 { "inside" } else { "within the margin of" }, obstacle + 1
    )]
    WaypointInObstacle {
        waypoint: usize,
        t: f64,
        obstacle: usize,
        name: String,
        distance: f64,
        margin: f64,
        partial: Box<SiPoePlan>,
    },
    /// No posture reaches the tool target of `waypoint` (IK without obstacles fails too).
    #[error(
        "waypoint {waypoint} (t = {t:.3} s) is out of reach: the closest posture found misses the tool target by {position_error:.4} m"
    )]
    OutOfReach { waypoint: usize, t: f64, position_error: f64, partial: Box<SiPoePlan> },
    /// The target is reachable, but no posture found keeps the clearance.
    #[error(
        "waypoint {waypoint} (t = {t:.3} s): no collision-free posture found (best: clearance {clearance:.4} m against margin {margin} m, tool error {position_error:.2e} m)"
    )]
    NoCollisionFreePosture {
        waypoint: usize,
        t: f64,
        clearance: f64,
        margin: f64,
        position_error: f64,
        partial: Box<SiPoePlan>,
    },
    /// Reaching `waypoint` collision-free needs joint `joint` (0-based) faster than its limit.
    #[error(
        "waypoint {waypoint} (t = {t:.3} s): joint {} would need {speed:.3} (limit {limit}) per second; slow the trajectory down",
        joint + 1
    )]
    VelocityLimit { waypoint: usize, t: f64, joint: usize, speed: f64, limit: f64, partial: Box<SiPoePlan> },
    /// The joint-space segment into `waypoint` passes closer than the margin to an obstacle.
    #[error(
        "segment {} → {waypoint} (t = {t:.3} s): link {link} comes within {clearance:.4} m of obstacle {} at {:.0}% of the segment (margin {margin} m)",
        waypoint - 1, obstacle + 1, fraction * 100.0
    )]
    SweptCollision {
        waypoint: usize,
        t: f64,
        fraction: f64,
        clearance: f64,
        margin: f64,
        link: usize,
        obstacle: usize,
        partial: Box<SiPoePlan>,
    },
    /// Bad start joints, times or options.
    #[error("invalid SI-PoE input: {0}")]
    InvalidInput(String),
}

impl SiPoeError {
    /// The plan solved before the failure (`None` for invalid input).
    pub fn partial(&self) -> Option<&SiPoePlan> {
        match self {
            SiPoeError::WaypointInObstacle { partial, .. }
            | SiPoeError::OutOfReach { partial, .. }
            | SiPoeError::NoCollisionFreePosture { partial, .. }
            | SiPoeError::VelocityLimit { partial, .. }
            | SiPoeError::SweptCollision { partial, .. } => Some(partial),
            SiPoeError::InvalidInput(_) => None,
        }
    }

    /// The failing waypoint (`None` for invalid input).
    pub fn waypoint(&self) -> Option<usize> {
        match self {
            SiPoeError::WaypointInObstacle { waypoint, .. }
            | SiPoeError::OutOfReach { waypoint, .. }
            | SiPoeError::NoCollisionFreePosture { waypoint, .. }
            | SiPoeError::VelocityLimit { waypoint, .. }
            | SiPoeError::SweptCollision { waypoint, .. } => Some(*waypoint),
            SiPoeError::InvalidInput(_) => None,
        }
    }
}

/// Plans `trajectory` at `times` from the start joints `q0` with SI-PoE (see the
/// [module docs](self)).
///
/// - `geometry`: the link primitives; the default mode's fitness and refinement use them, and
///   both modes report the clearance they measure.
/// - `scene`: the obstacles; its margin unless [`SiPoeOptions::margin`] is set.
/// - `times`: sample times \[s\], strictly increasing (the trajectory is sampled there).
/// - `q0`: θ at the start (dim `model.dof()`), within the position limits; it is θ_p of the
///   first waypoint, which is solved like the others but without a velocity bound (there is no
///   Δt before it): when FK(q0) is the path's start and q0 is clear, θ_0 = q0 to the tolerance;
///   otherwise θ_0 is the nearest clear posture the search finds, and the robot must be brought
///   there first.
///
/// ```
/// use poe_core::robots;
/// use poe_ik::collision::RobotGeometry;
/// use poe_ik::obstacles::Scene;
/// use poe_ik::si_poe::{SiPoeOptions, plan};
/// use poe_ik::time_scaling::{TimeScaling, sample_times};
/// use poe_ik::trajectory::CartesianTrajectory;
/// let model = robots::sawyer();
/// let q0 = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];
/// let a = model.fk_space(&mut poe_core::Data::new(&model), &q0).unwrap();
/// let mut b = a;
/// b.translation += nalgebra::Vector3::new(-0.1, 0.1, 0.1);
/// let traj = CartesianTrajectory::line(&a, &b, 2.0, TimeScaling::Quintic);
/// let times = sample_times(2.0, 0.1).unwrap();
/// let geometry = RobotGeometry::sawyer();
/// let p = plan(&model, &geometry, &Scene::default(), &traj, &times, &q0, &SiPoeOptions::default()).unwrap();
/// assert!(p.report.max_position_error_m <= 1e-4);
/// ```
///
/// # Errors
/// See [`SiPoeError`]: invalid input; a waypoint inside an obstacle (checked first, for all
/// waypoints); then the first waypoint that is out of reach, has no collision-free posture,
/// needs a joint beyond its velocity limit, or whose segment fails the swept check (default
/// mode), with the partial plan.
pub fn plan(
    model: &Model,
    geometry: &RobotGeometry,
    scene: &Scene,
    trajectory: &CartesianTrajectory,
    times: &[f64],
    q0: &[f64],
    opts: &SiPoeOptions,
) -> Result<SiPoePlan, SiPoeError> {
    let checker = CollisionChecker::new(model, geometry, scene);
    plan_with_checker(model, &checker, scene, trajectory, times, q0, opts)
}

/// [`plan`] with a [`CollisionChecker`] built once (for repeated plans in one scene). The
/// checker must have been built for `model` and `scene`.
///
/// # Errors
/// As [`plan`].
pub fn plan_with_checker(
    model: &Model,
    checker: &CollisionChecker,
    scene: &Scene,
    trajectory: &CartesianTrajectory,
    times: &[f64],
    q0: &[f64],
    opts: &SiPoeOptions,
) -> Result<SiPoePlan, SiPoeError> {
    let start = std::time::Instant::now();
    let planner = Planner::new(model, checker, scene, trajectory, opts)?;
    planner.check_inputs(times, q0)?;
    let samples = trajectory.sample_times(times);
    planner.check_waypoints(&samples)?;
    let mut out = match opts.mode {
        Mode::Faithful => planner.run_faithful(&samples, q0),
        Mode::Default => planner.run_default(&samples, q0),
    };
    let elapsed = start.elapsed().as_secs_f64();
    match &mut out {
        Ok(p) => p.report.compute_time_s = elapsed,
        Err(e) => {
            if let Some(p) = e.partial_mut() {
                p.report.compute_time_s = elapsed;
            }
        }
    }
    out
}

/// Plans independent tasks in parallel (rayon), each as [`plan`] with the same options; the
/// results are in the order of `tasks` and are the same as planning them one by one.
pub fn plan_many(
    model: &Model,
    geometry: &RobotGeometry,
    scene: &Scene,
    tasks: &[Task],
    opts: &SiPoeOptions,
) -> Vec<Result<SiPoePlan, SiPoeError>> {
    let checker = CollisionChecker::new(model, geometry, scene);
    tasks
        .par_iter()
        .map(|t| plan_with_checker(model, &checker, scene, &t.trajectory, &t.times, &t.start_joints, opts))
        .collect()
}

impl SiPoeError {
    fn partial_mut(&mut self) -> Option<&mut SiPoePlan> {
        match self {
            SiPoeError::WaypointInObstacle { partial, .. }
            | SiPoeError::OutOfReach { partial, .. }
            | SiPoeError::NoCollisionFreePosture { partial, .. }
            | SiPoeError::VelocityLimit { partial, .. }
            | SiPoeError::SweptCollision { partial, .. } => Some(partial),
            SiPoeError::InvalidInput(_) => None,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Post-processing: moving average, finite differences, QPFJ and sewing.

/// Centred moving average of a row-major N × `dof` series (§5.3): row k becomes the mean of
/// rows k − h ..= k + h with h = (window − 1)/2, the half-width shrunk to min(h, k, N − 1 − k)
/// near the ends so that the window stays centred (the first and last rows are kept, and a
/// constant or a uniformly sampled straight line passes unchanged). `window` ≤ 1 returns the
/// input; an even window acts as the next smaller odd one.
///
/// ```
/// let q = [0.0, 1.0, 2.0, 3.0, 10.0];
/// let f = poe_ik::si_poe::moving_average(&q, 1, 3);
/// assert_eq!(f, vec![0.0, 1.0, 2.0, 5.0, 10.0]);
/// ```
pub fn moving_average(q: &[f64], dof: usize, window: usize) -> Vec<f64> {
    if dof == 0 || window <= 1 {
        return q.to_vec();
    }
    let len = q.len() / dof;
    let h = (window - 1) / 2;
    let mut out = vec![0.0; len * dof];
    for k in 0..len {
        let w = h.min(k).min(len - 1 - k);
        let inv = 1.0 / (2 * w + 1) as f64;
        for i in 0..dof {
            let s: f64 = (k - w..=k + w).map(|j| q[j * dof + i]).sum();
            out[k * dof + i] = s * inv;
        }
    }
    out
}

/// θ̇ and θ̈ of a row-major N × `dof` series sampled at `t` by finite differences: the
/// second-order central formulas for non-uniform steps inside (h₁ = t_k − t_{k−1},
/// h₂ = t_{k+1} − t_k), one-sided first differences at the ends, where θ̈ repeats its neighbour.
/// One sample gives zeros.
pub fn finite_difference_rates(t: &[f64], q: &[f64], dof: usize) -> (Vec<f64>, Vec<f64>) {
    let len = t.len();
    let mut qd = vec![0.0; len * dof];
    let mut qdd = vec![0.0; len * dof];
    if len < 2 {
        return (qd, qdd);
    }
    for k in 0..len {
        for i in 0..dof {
            let at = |j: usize| q[j * dof + i];
            if k == 0 {
                qd[i] = (at(1) - at(0)) / (t[1] - t[0]);
            } else if k == len - 1 {
                qd[k * dof + i] = (at(k) - at(k - 1)) / (t[k] - t[k - 1]);
            } else {
                let (h1, h2) = (t[k] - t[k - 1], t[k + 1] - t[k]);
                qd[k * dof + i] = -h2 / (h1 * (h1 + h2)) * at(k - 1)
                    + (h2 - h1) / (h1 * h2) * at(k)
                    + h1 / (h2 * (h1 + h2)) * at(k + 1);
                qdd[k * dof + i] =
                    2.0 * (at(k - 1) / (h1 * (h1 + h2)) - at(k) / (h1 * h2) + at(k + 1) / (h2 * (h1 + h2)));
            }
        }
    }
    if len >= 3 {
        for i in 0..dof {
            qdd[i] = qdd[dof + i];
            qdd[(len - 1) * dof + i] = qdd[(len - 2) * dof + i];
        }
    }
    (qd, qdd)
}

/// The QPFJ joint profile (Eq. 5.14–5.16) at time t ∈ [0, t_end] from `start` to `end`:
/// θ(t) = θ_start + (θ_end − θ_start)·s(τ), θ̇ = (θ_end − θ_start)·ṡ, θ̈ = (θ_end − θ_start)·s̈,
/// s = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/t_end (the thesis prints θ_start = 0). Rest to rest with zero
/// acceleration at both ends: finite jerk. t outside [0, t_end] is clamped (at rest).
///
/// ```
/// use approx::assert_relative_eq;
/// let (q, qd, qdd) = poe_ik::si_poe::qpfj(&[0.0], &[2.0], 4.0, 2.0);
/// assert_relative_eq!(q[0], 1.0, epsilon = 1e-12);
/// assert_relative_eq!(qd[0], 2.0 * 30.0 * 0.0625 / 4.0, epsilon = 1e-12); // 30τ²(1−τ)²/t_end
/// assert_relative_eq!(qdd[0], 0.0, epsilon = 1e-12);
/// ```
pub fn qpfj(start: &[f64], end: &[f64], t_end: f64, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let sc = crate::time_scaling::TimeScaling::Quintic.eval(t, t_end);
    let d = start.iter().zip(end).map(|(a, b)| b - a);
    (
        start.iter().zip(end).map(|(a, b)| a + (b - a) * sc.s).collect(),
        d.clone().map(|x| x * sc.sd).collect(),
        d.map(|x| x * sc.sdd).collect(),
    )
}

/// The QPFJ profile of [`qpfj`] sampled at `times`, starting at `times[0]` and lasting until
/// the last time.
pub fn qpfj_trajectory(start: &[f64], end: &[f64], times: &[f64]) -> JointTrajectory {
    let mut out = JointTrajectory::new(start.len());
    let (t0, t1) = (times.first().copied().unwrap_or(0.0), times.last().copied().unwrap_or(0.0));
    for &t in times {
        let (q, qd, qdd) = qpfj(start, end, t1 - t0, t - t0);
        out.push(t, &q, &qd, &qdd);
    }
    out
}

/// How [`qpfj_sew`] joins its quintic pieces at the via points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sewing {
    /// Each piece is the rest-to-rest QPFJ of Eq. 5.14–5.16 between two via points: the arm
    /// stops at every via point (θ̇ = θ̈ = 0 there), C² and finite-jerk throughout.
    RestToRest,
    /// Each piece is the quintic with the positions, velocities and accelerations of the
    /// SI-PoE trajectory at its two via points (quintic Hermite): C² at the via points, no
    /// stops, finite jerk; the pieces follow the SI-PoE trajectory much more closely.
    #[default]
    Matched,
}

/// "Sews" a finite-jerk joint trajectory through via points of an SI-PoE joint trajectory
/// (§5.3: "use several via-points on the SI-PoE joint position trajectory and sew the trajectory
/// from the finite-jerk profile piece-by-piece"). `via` are sample indices of `traj` (the first
/// and last sample are added if missing); between consecutive via points a and b the result is
/// the quintic of `sewing`, sampled at `traj.t[a..=b]`. With [`Sewing::Matched`] a piece is
/// θ(τ) = θ_a + V_aτ + ½A_aτ² + c₃τ³ + c₄τ⁴ + c₅τ⁵, τ = (t − t_a)/T, V = θ̇T, A = θ̈T²,
/// c₃ = 10D − 4E + F/2, c₄ = −15D + 7E − F, c₅ = 6D − 3E + F/2 with D = θ_b − θ_a − V_a − A_a/2,
/// E = V_b − V_a − A_a, F = A_b − A_a.
///
/// # Errors
/// [`SiPoeError::InvalidInput`] for a via index beyond the trajectory, or times that do not
/// increase.
pub fn qpfj_sew(traj: &JointTrajectory, via: &[usize], sewing: Sewing) -> Result<JointTrajectory, SiPoeError> {
    let n = traj.dof;
    let len = traj.len();
    let mut out = JointTrajectory::new(n);
    if len == 0 {
        return Ok(out);
    }
    if let Some(v) = via.iter().find(|&&v| v >= len) {
        return Err(SiPoeError::InvalidInput(format!("via point {v} is beyond the last sample {}", len - 1)));
    }
    let mut pts: Vec<usize> = via.to_vec();
    pts.push(0);
    pts.push(len - 1);
    pts.sort_unstable();
    pts.dedup();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    if pts.len() == 1 {
        out.push(traj.t[0], traj.q(0), &qd, &qdd);
        return Ok(out);
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let big_t = traj.t[b] - traj.t[a];
        if !(big_t > 0.0) {
            return Err(SiPoeError::InvalidInput(format!("times must increase between samples {a} and {b}")));
        }
        let first = if a == 0 { a } else { a + 1 };
        for k in first..=b {
            let tau = (traj.t[k] - traj.t[a]) / big_t;
            for i in 0..n {
                let (pa, pb) = (traj.q(a)[i], traj.q(b)[i]);
                let (va, vb, aa, ab) = match sewing {
                    Sewing::RestToRest => (0.0, 0.0, 0.0, 0.0),
                    Sewing::Matched => (
                        traj.qd(a)[i] * big_t,
                        traj.qd(b)[i] * big_t,
                        traj.qdd(a)[i] * big_t * big_t,
                        traj.qdd(b)[i] * big_t * big_t,
                    ),
                };
                let d = pb - pa - va - 0.5 * aa;
                let e = vb - va - aa;
                let f = ab - aa;
                let (c3, c4, c5) = (10.0 * d - 4.0 * e + 0.5 * f, -15.0 * d + 7.0 * e - f, 6.0 * d - 3.0 * e + 0.5 * f);
                let (t2, t3) = (tau * tau, tau * tau * tau);
                q[i] = pa + va * tau + 0.5 * aa * t2 + c3 * t3 + c4 * t3 * tau + c5 * t3 * t2;
                qd[i] = (va + aa * tau + 3.0 * c3 * t2 + 4.0 * c4 * t3 + 5.0 * c5 * t3 * tau) / big_t;
                qdd[i] = (aa + 6.0 * c3 * tau + 12.0 * c4 * t2 + 20.0 * c5 * t3) / (big_t * big_t);
            }
            out.push(traj.t[k], &q, &qd, &qdd);
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Random streams.

/// The stream of one particle: a hash of (seed, waypoint, attempt, particle), independent of
/// which thread evaluates it.
fn stream(seed: u64, waypoint: usize, attempt: usize, particle: usize) -> SplitMix64 {
    let mut h = mix64(seed ^ 0x5150_0E00_D15E_A5E5);
    for x in [waypoint as u64, attempt as u64, particle as u64] {
        h = mix64(h ^ x.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(0x632B_E59B_D9B4_E019));
    }
    SplitMix64(h)
}

// ---------------------------------------------------------------------------------------------
// The planner.

type Joints = [f64; MAX_DOF];

/// Scratch `Data` shared by the worker threads: a chunk of particles takes one and gives it
/// back. Which buffer a chunk gets does not matter: every call overwrites what it reads.
struct DataPool<'m> {
    model: &'m Model,
    free: Mutex<Vec<Data>>,
}

impl<'m> DataPool<'m> {
    fn new(model: &'m Model) -> Self {
        DataPool { model, free: Mutex::new(Vec::new()) }
    }
    fn take(&self) -> Data {
        let popped = self.free.lock().unwrap_or_else(|e| e.into_inner()).pop();
        popped.unwrap_or_else(|| Data::new(self.model))
    }
    fn give(&self, d: Data) {
        self.free.lock().unwrap_or_else(|e| e.into_inner()).push(d);
    }
}

/// The collision term of the fitness.
#[derive(Clone, Copy)]
enum CollisionTerm {
    /// coll = penalty if a virtual point is within the margin (Eq. 5.10).
    Points,
    /// coll = penalty + w·(required − d) if d < required.
    Geometry { required: f64 },
}

/// One fitness evaluation.
#[derive(Clone, Copy, Debug)]
struct Eval {
    f: f64,
    position_error: f64,
    orientation_error: f64,
    /// Min distance (points or geometry) \[m\]; +∞ without obstacles.
    distance: f64,
    colliding: bool,
}

impl Eval {
    const WORST: Eval = Eval {
        f: f64::INFINITY,
        position_error: f64::INFINITY,
        orientation_error: 0.0,
        distance: 0.0,
        colliding: true,
    };
}

/// Everything fixed for one waypoint.
struct Waypoint {
    target: Pose,
    reference: Joints,
    lower: Joints,
    upper: Joints,
    term: CollisionTerm,
}

#[derive(Clone)]
struct Particle {
    x: Joints,
    v: Joints,
    pb: Joints,
    f: f64,
    pb_f: f64,
    rng: SplitMix64,
}

struct SwarmOutcome {
    gb: Joints,
    gb_f: f64,
    iterations: usize,
    evaluations: usize,
    /// Distinct personal bests, best first (GB first).
    ranked: Vec<(Joints, f64)>,
}

#[derive(Clone, Copy)]
struct Refined {
    q: Joints,
    converged: bool,
    position_error: f64,
    orientation_error: f64,
    clearance: f64,
    iterations: usize,
}

/// Random IK starts [`Planner::find_goal`] tries per repair.
const GOAL_STARTS: usize = 16;

/// A backtracking repair in progress: waypoints `from..=to` are re-planned with the reference
/// blended from `base` (the posture before `from`) to `q` (found at `to`).
struct Goal {
    q: Joints,
    base: Joints,
    from: usize,
    to: usize,
}

/// Why a waypoint failed (the error without its waypoint, time and partial plan).
enum Failure {
    Velocity { joint: usize, speed: f64, limit: f64 },
    OutOfReach { position_error: f64 },
    NoPosture { clearance: f64, position_error: f64 },
    Swept { fraction: f64, clearance: f64, link: usize, obstacle: usize },
}

impl Failure {
    fn into_error(self, waypoint: usize, t: f64, margin: f64, partial: Box<SiPoePlan>) -> SiPoeError {
        match self {
            Failure::Velocity { joint, speed, limit } => {
                SiPoeError::VelocityLimit { waypoint, t, joint, speed, limit, partial }
            }
            Failure::OutOfReach { position_error } => SiPoeError::OutOfReach { waypoint, t, position_error, partial },
            Failure::NoPosture { clearance, position_error } => {
                SiPoeError::NoCollisionFreePosture { waypoint, t, clearance, margin, position_error, partial }
            }
            Failure::Swept { fraction, clearance, link, obstacle } => {
                SiPoeError::SweptCollision { waypoint, t, fraction, clearance, margin, link, obstacle, partial }
            }
        }
    }
}

/// The outcome of [`Planner::diagnose`].
enum Diagnosis {
    Recovered(Box<(Joints, WaypointReport)>),
    Velocity { joint: usize, speed: f64 },
    OutOfReach { position_error: f64 },
    NoPosture,
}

struct Planner<'a> {
    model: &'a Model,
    checker: &'a CollisionChecker,
    scene: &'a Scene,
    opts: &'a SiPoeOptions,
    n: usize,
    margin: f64,
    sigma_r: f64,
    orientation_tracked: bool,
    sigma_j: Vec<f64>,
    kappa: f64,
    particles: usize,
    reference: JointReference,
    filter_window: usize,
    lower: Joints,
    upper: Joints,
    vmax: Joints,
    pool: DataPool<'a>,
}

impl<'a> Planner<'a> {
    fn new(
        model: &'a Model,
        checker: &'a CollisionChecker,
        scene: &'a Scene,
        trajectory: &CartesianTrajectory,
        opts: &'a SiPoeOptions,
    ) -> Result<Self, SiPoeError> {
        opts.validate(model)?;
        let n = model.dof();
        let orientation_tracked = opts.sigma_r > 0.0 && trajectory.orientation.tracks_orientation();
        let (mut lower, mut upper, mut vmax) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [f64::INFINITY; MAX_DOF]);
        for (i, j) in model.joints().iter().enumerate() {
            lower[i] = j.limits.lower;
            upper[i] = j.limits.upper;
            if j.limits.velocity > 0.0 && j.limits.velocity.is_finite() {
                vmax[i] = j.limits.velocity;
            }
        }
        let faithful = opts.mode == Mode::Faithful;
        Ok(Planner {
            model,
            checker,
            scene,
            opts,
            n,
            margin: opts.margin.unwrap_or(scene.margin),
            sigma_r: if orientation_tracked { opts.sigma_r } else { 0.0 },
            orientation_tracked,
            sigma_j: opts.sigma_j.clone().unwrap_or_else(|| default_sigma_j(n)),
            kappa: opts.constriction.or_else(|| constriction(opts.c1, opts.c2)).unwrap_or(1.0),
            particles: opts.particles.unwrap_or(2 * n + 1),
            reference: opts.joint_reference.unwrap_or(if faithful {
                JointReference::Previous
            } else {
                JointReference::Predicted
            }),
            filter_window: opts.filter_window.unwrap_or(if faithful { 5 } else { 1 }),
            lower,
            upper,
            vmax,
            pool: DataPool::new(model),
        })
    }

    fn check_inputs(&self, times: &[f64], q0: &[f64]) -> Result<(), SiPoeError> {
        let bad = |m: String| Err(SiPoeError::InvalidInput(m));
        if q0.len() != self.n {
            return bad(format!("start joints: expected {} values, got {}", self.n, q0.len()));
        }
        if let Some(i) = q0.iter().position(|x| !x.is_finite()) {
            return bad(format!("start joints[{i}] is not finite"));
        }
        if let Some(i) = (0..self.n).find(|&i| q0[i] < self.lower[i] || q0[i] > self.upper[i]) {
            return bad(format!(
                "start joint {} = {} is outside its limits [{}, {}]",
                i + 1,
                q0[i],
                self.lower[i],
                self.upper[i]
            ));
        }
        if times.is_empty() {
            return bad("no sample times".into());
        }
        if let Some(i) = times.iter().position(|t| !t.is_finite()) {
            return bad(format!("times[{i}] is not finite"));
        }
        if let Some(i) = (1..times.len()).find(|&i| !(times[i] > times[i - 1])) {
            return bad(format!("times must increase strictly: times[{i}] = {} after {}", times[i], times[i - 1]));
        }
        Ok(())
    }

    /// Up-front check: no desired tool point within the margin of an obstacle.
    fn check_waypoints(&self, samples: &[TaskSample]) -> Result<(), SiPoeError> {
        for (k, s) in samples.iter().enumerate() {
            if let Some((d, o)) = self.scene.point_distance(&s.pose.translation)
                && d < self.margin
            {
                return Err(SiPoeError::WaypointInObstacle {
                    waypoint: k,
                    t: s.t,
                    obstacle: o,
                    name: self.scene.obstacles[o].name.clone(),
                    distance: d,
                    margin: self.margin,
                    partial: Box::new(self.empty_plan()),
                });
            }
        }
        Ok(())
    }

    fn empty_plan(&self) -> SiPoePlan {
        SiPoePlan { trajectory: JointTrajectory::new(self.n), samples: Vec::new(), report: self.report(Vec::new()) }
    }

    fn report(&self, waypoints: Vec<WaypointReport>) -> SiPoeReport {
        let len = waypoints.len();
        let max_p = waypoints.iter().map(|w| w.position_error_m).fold(0.0, f64::max);
        let mean_p = if len > 0 { waypoints.iter().map(|w| w.position_error_m).sum::<f64>() / len as f64 } else { 0.0 };
        SiPoeReport {
            mode: self.opts.mode,
            margin_m: self.margin,
            orientation_tracked: self.orientation_tracked,
            max_position_error_m: max_p,
            mean_position_error_m: mean_p,
            max_orientation_error_rad: waypoints.iter().map(|w| w.orientation_error_rad).fold(0.0, f64::max),
            unfiltered_max_position_error_m: None,
            min_clearance: None,
            min_virtual_point_distance_m: None,
            max_step_speed_ratio: 0.0,
            max_step_speed_at: None,
            backtracks: 0,
            total_iterations: waypoints.iter().map(|w| w.iterations).sum(),
            total_evaluations: waypoints.iter().map(|w| w.evaluations).sum(),
            compute_time_s: 0.0,
            waypoints,
        }
    }

    // -- fitness --------------------------------------------------------------------------

    /// Signed distance of the virtual points (Eq. 5.9) to the nearest obstacle; needs FK of all
    /// frames in `data` (from [`Model::fk_all`]).
    fn virtual_point_distance(&self, data: &Data) -> f64 {
        let mut best = f64::INFINITY;
        if self.scene.obstacles.is_empty() {
            return best;
        }
        let mut check = |p: &Vector3<f64>| {
            if let Some((d, _)) = self.scene.point_distance(p) {
                best = best.min(d);
            }
        };
        let frames = data.frame_poses();
        let chain = self.n.min(frames.len());
        for f in frames {
            check(&f.translation);
        }
        let tool = data.tool_pose().translation;
        check(&tool);
        let m = self.opts.interpolation;
        if m > 0 && chain > 0 {
            for k in 0..chain {
                let a = frames[k].translation;
                let b = if k + 1 < chain { frames[k + 1].translation } else { tool };
                for j in 1..=m {
                    let s = j as f64 / (m + 1) as f64;
                    check(&(a + (b - a) * s));
                }
            }
        }
        best
    }

    fn evaluate(&self, data: &mut Data, wp: &Waypoint, x: &[f64]) -> Eval {
        let n = self.n;
        let (distance, colliding, coll) = match wp.term {
            CollisionTerm::Points => {
                if self.model.fk_all(data, &x[..n]).is_err() {
                    return Eval::WORST;
                }
                let d = self.virtual_point_distance(data);
                let hit = d < self.margin;
                (d, hit, if hit { self.opts.collision_penalty } else { 0.0 })
            }
            CollisionTerm::Geometry { required } => {
                // The checker runs FK into `data` (tool pose included); without obstacles it
                // does not, and FK runs here.
                let d = match self.checker.clearance(data, &x[..n]) {
                    Some(c) => c.distance,
                    None => {
                        if self.model.fk_space(data, &x[..n]).is_err() {
                            return Eval::WORST;
                        }
                        f64::INFINITY
                    }
                };
                if d.is_nan() {
                    return Eval::WORST;
                }
                let hit = d < required;
                let coll =
                    if hit { self.opts.collision_penalty + self.opts.clearance_weight * (required - d) } else { 0.0 };
                (d, hit, coll)
            }
        };
        let t = data.tool_pose();
        let position_error = (t.translation - wp.target.translation).norm();
        let orientation_error =
            if self.sigma_r > 0.0 { rotation_angle(&t.rotation.tr_mul(&wp.target.rotation)) } else { 0.0 };
        let joint: f64 = (0..n).map(|i| self.sigma_j[i] * (x[i] - wp.reference[i]).abs()).sum();
        let f = self.opts.sigma_p * position_error + self.sigma_r * orientation_error + joint + coll;
        Eval { f, position_error, orientation_error, distance, colliding }
    }

    // -- swarm ----------------------------------------------------------------------------

    /// Applies `f` to every particle, in parallel chunks when enabled. Each particle's result
    /// depends only on its own state and the shared read-only inputs.
    fn for_each_particle(&self, particles: &mut [Particle], f: impl Fn(&mut Data, &mut Particle) + Sync + Send) {
        let threads = rayon::current_num_threads();
        if !self.opts.parallel || particles.len() < self.opts.parallel_min_particles.max(2) || threads < 2 {
            let mut d = self.pool.take();
            for p in particles.iter_mut() {
                f(&mut d, p);
            }
            self.pool.give(d);
            return;
        }
        let size = particles.len().div_ceil(threads);
        particles.par_chunks_mut(size).for_each(|chunk| {
            let mut d = self.pool.take();
            for p in chunk.iter_mut() {
                f(&mut d, p);
            }
            self.pool.give(d);
        });
    }

    fn clamp(&self, wp: &Waypoint, x: &mut Joints, v: Option<&mut Joints>) {
        let mut v = v;
        for i in 0..self.n {
            let c = x[i].clamp(wp.lower[i], wp.upper[i]);
            if c != x[i] {
                x[i] = c;
                if let Some(v) = v.as_deref_mut() {
                    v[i] = 0.0;
                }
            }
        }
    }

    /// PSO at one waypoint (§5.2): initial swarm about `prev` plus `extra` particles, then the
    /// update law until the goal or the iteration cap.
    fn swarm(&self, k: usize, attempt: usize, wp: &Waypoint, prev: &Joints, extra: &[Joints]) -> SwarmOutcome {
        let n = self.n;
        let o = self.opts;
        let count = self.particles + extra.len();
        let mut particles: Vec<Particle> = (0..count)
            .map(|i| {
                let mut rng = stream(o.seed, k, attempt, i);
                let mut x = *prev;
                if i >= self.particles {
                    x = extra[i - self.particles];
                } else {
                    match o.init {
                        Init::Structured => {
                            if (1..=n).contains(&i) {
                                x[i - 1] += o.structured_offset;
                            } else if (n + 1..=2 * n).contains(&i) {
                                x[i - n - 1] -= o.structured_offset;
                            } else if i > 2 * n {
                                for j in 0..n {
                                    x[j] += rng.sym(o.structured_offset);
                                }
                            }
                        }
                        Init::Random => {
                            for j in 0..n {
                                x[j] += rng.sym(o.random_offset);
                            }
                        }
                    }
                }
                let mut v = [0.0; MAX_DOF];
                for j in 0..n {
                    v[j] = rng.sym(o.initial_velocity);
                }
                self.clamp(wp, &mut x, None);
                Particle { x, v, pb: x, f: f64::INFINITY, pb_f: f64::INFINITY, rng }
            })
            .collect();
        self.for_each_particle(&mut particles, |data, p| {
            p.f = self.evaluate(data, wp, &p.x).f;
            p.pb_f = p.f;
        });
        let mut evaluations = count;
        let (mut gb, mut gb_f) = (particles[0].pb, particles[0].pb_f);
        let reduce = |particles: &[Particle], gb: &mut Joints, gb_f: &mut f64| {
            for p in particles {
                if p.pb_f < *gb_f {
                    *gb_f = p.pb_f;
                    *gb = p.pb;
                }
            }
        };
        reduce(&particles, &mut gb, &mut gb_f);
        let mut iterations = 0;
        while iterations < o.max_iterations && !(gb_f < o.fitness_goal) {
            iterations += 1;
            let g = gb;
            let (kappa, w, c1, c2, per_joint) = (self.kappa, o.inertia, o.c1, o.c2, o.random_per_joint);
            self.for_each_particle(&mut particles, |data, p| {
                let (mut r1, mut r2) = (p.rng.unit(), p.rng.unit());
                for j in 0..n {
                    if per_joint && j > 0 {
                        (r1, r2) = (p.rng.unit(), p.rng.unit());
                    }
                    p.v[j] = kappa * (w * p.v[j] + c1 * r1 * (p.pb[j] - p.x[j]) + c2 * r2 * (g[j] - p.x[j]));
                    p.x[j] += p.v[j];
                }
                let (mut x, mut v) = (p.x, p.v);
                self.clamp(wp, &mut x, Some(&mut v));
                p.x = x;
                p.v = v;
                p.f = self.evaluate(data, wp, &p.x).f;
                if p.f < p.pb_f {
                    p.pb_f = p.f;
                    p.pb = p.x;
                }
            });
            evaluations += count;
            reduce(&particles, &mut gb, &mut gb_f);
        }
        let mut ranked: Vec<(Joints, f64)> = vec![(gb, gb_f)];
        let mut order: Vec<usize> = (0..count).collect();
        order.sort_by(|&a, &b| particles[a].pb_f.total_cmp(&particles[b].pb_f).then(a.cmp(&b)));
        for i in order {
            let p = &particles[i];
            if ranked.iter().all(|(q, _)| (0..n).any(|j| (q[j] - p.pb[j]).abs() > 1e-6)) {
                ranked.push((p.pb, p.pb_f));
            }
        }
        SwarmOutcome { gb, gb_f, iterations, evaluations, ranked }
    }

    // -- refinement -----------------------------------------------------------------------

    /// Collision-aware damped least squares from `start` (see the module docs).
    fn refine(
        &self,
        data: &mut Data,
        wp: &Waypoint,
        start: &Joints,
        required: f64,
        pairs: &mut Vec<Clearance>,
    ) -> Refined {
        let n = self.n;
        let o = self.opts;
        let rows = if self.sigma_r > 0.0 { 6 } else { 3 };
        let buffer = o.clearance_buffer;
        let mut q = *start;
        let mut best: Option<Refined> = None;
        let mut last = Refined {
            q,
            converged: false,
            position_error: f64::INFINITY,
            orientation_error: f64::INFINITY,
            clearance: f64::NEG_INFINITY,
            iterations: 0,
        };
        let mut best_err = f64::INFINITY;
        let mut stall = 0usize;
        for it in 0..=o.refine_max_iterations {
            // Clearance pairs first (the checker runs its own FK), then J_s and the tool pose.
            pairs.clear();
            let reach = buffer.max(o.push_distance);
            self.checker.close_pairs(data, &q[..n], required + reach, pairs);
            let clearance = pairs.iter().map(|c| c.distance).fold(f64::INFINITY, f64::min);
            let Ok(jac) = self.model.jacobian_space(data, &q[..n]) else { break };
            let js = jac.into_owned();
            let tool = *data.tool_pose();
            let p = tool.translation;
            let e_p = wp.target.translation - p;
            let w_err = tool.rotation * log3(&tool.rotation.tr_mul(&wp.target.rotation));
            let (pe, re) = (e_p.norm(), if rows == 6 { w_err.norm() } else { 0.0 });
            let task_ok = pe <= o.eps_position && (rows == 3 || re <= o.eps_orientation);
            let clear_ok = clearance >= required;
            last = Refined {
                q,
                converged: task_ok && clear_ok,
                position_error: pe,
                orientation_error: re,
                clearance,
                iterations: it,
            };
            if last.converged {
                best = Some(last);
            }
            if it == o.refine_max_iterations {
                break;
            }
            // Stall: no 5 % fall of the task error in 8 steps while not converged.
            let score = pe / o.eps_position + re / o.eps_orientation;
            if score < best_err * 0.95 {
                best_err = score;
                stall = 0;
            } else if !last.converged {
                stall += 1;
                if stall >= 8 {
                    break;
                }
            }
            // Task rows T (m × n) and error e.
            let mut t = DMatrix::<f64>::zeros(rows, n);
            let mut e = DVector::<f64>::zeros(rows);
            for kk in 0..n {
                let w = Vector3::new(js[(0, kk)], js[(1, kk)], js[(2, kk)]);
                let v = Vector3::new(js[(3, kk)], js[(4, kk)], js[(5, kk)]);
                let pd = v + w.cross(&p);
                for r in 0..3 {
                    t[(r, kk)] = pd[r];
                    if rows == 6 {
                        t[(3 + r, kk)] = w[r];
                    }
                }
            }
            for r in 0..3 {
                e[r] = e_p[r];
                if rows == 6 {
                    e[3 + r] = w_err[r];
                }
            }
            // Constraint gradients g_c = nᵀ J_pt(x_c) for the close pairs; pairs within the push
            // distance push the posture away in the null space (level 3).
            let mut z = DVector::<f64>::zeros(n);
            for i in 0..n {
                let (lo, hi) = (self.lower[i] + o.limit_buffer, self.upper[i] - o.limit_buffer);
                let away = if q[i] < lo {
                    lo - q[i]
                } else if q[i] > hi {
                    hi - q[i]
                } else {
                    0.0
                };
                z[i] = o.nullspace_gain * (wp.reference[i] - q[i] + away);
            }
            let mut grads: Vec<(DVector<f64>, f64)> = Vec::with_capacity(pairs.len());
            for c in pairs.iter() {
                let mut g = DVector::<f64>::zeros(n);
                for kk in 0..c.link.min(n) {
                    let w = Vector3::new(js[(0, kk)], js[(1, kk)], js[(2, kk)]);
                    let v = Vector3::new(js[(3, kk)], js[(4, kk)], js[(5, kk)]);
                    g[kk] = c.normal.dot(&(v + w.cross(&c.point_on_link)));
                }
                let g2 = g.norm_squared();
                if g2 < 1e-18 {
                    continue;
                }
                let missing = required + o.push_distance - c.distance;
                if missing > 0.0 {
                    z.axpy(o.push_gain * missing / g2, &g, 1.0);
                }
                if c.distance < required + buffer {
                    grads.push((g, c.distance));
                }
            }
            let lambda2 = o.refine_damping * o.refine_damping + 0.05 * e.norm_squared();
            let target = required + 0.5 * buffer;
            let mut locked = [false; MAX_DOF];
            let mut dq = DVector::<f64>::zeros(n);
            for _pass in 0..=n {
                let mut active: Vec<usize> = Vec::new();
                for _round in 0..3 {
                    let step = prioritized_step(&grads, &active, target, &t, &e, &z, &locked[..n], lambda2);
                    dq = step;
                    let mut added = false;
                    for (ci, (g, d)) in grads.iter().enumerate() {
                        if !active.contains(&ci) && d + g.dot(&dq) < target - 1e-12 {
                            active.push(ci);
                            added = true;
                        }
                    }
                    if !added {
                        break;
                    }
                }
                let big = dq.amax();
                if big > o.max_step {
                    dq *= o.max_step / big;
                }
                let mut violated = false;
                for i in 0..n {
                    if !locked[i] && (q[i] + dq[i] > wp.upper[i] || q[i] + dq[i] < wp.lower[i]) {
                        locked[i] = true;
                        violated = true;
                    }
                }
                if !violated {
                    break;
                }
            }
            if last.converged && dq.amax() < 1e-4 {
                break;
            }
            for i in 0..n {
                q[i] = (q[i] + dq[i]).clamp(wp.lower[i], wp.upper[i]);
            }
        }
        let mut out = best.unwrap_or(last);
        // Verify with the exact minimum (close_pairs only lists pairs within the cutoff).
        out.clearance = self.checker.clearance(data, &out.q[..n]).map_or(f64::INFINITY, |c| c.distance);
        out.converged = out.converged && out.clearance >= required;
        out
    }

    // -- the two modes --------------------------------------------------------------------

    fn waypoint_box(&self, prev: &Joints, dt: Option<f64>) -> (Joints, Joints) {
        let (mut lo, mut hi) = (self.lower, self.upper);
        if let Some(dt) = dt {
            for i in 0..self.n {
                if self.vmax[i].is_finite() {
                    lo[i] = lo[i].max(prev[i] - self.vmax[i] * dt);
                    hi[i] = hi[i].min(prev[i] + self.vmax[i] * dt);
                }
            }
        }
        (lo, hi)
    }

    fn run_faithful(&self, samples: &[TaskSample], q0: &[f64]) -> Result<SiPoePlan, SiPoeError> {
        let n = self.n;
        let mut prev = [0.0; MAX_DOF];
        prev[..n].copy_from_slice(q0);
        let mut q_all: Vec<f64> = Vec::with_capacity(samples.len() * n);
        let mut reports: Vec<WaypointReport> = Vec::with_capacity(samples.len());
        let mut data = self.pool.take();
        for (k, s) in samples.iter().enumerate() {
            let wp = Waypoint {
                target: s.pose,
                reference: prev,
                lower: self.lower,
                upper: self.upper,
                term: CollisionTerm::Points,
            };
            let sw = self.swarm(k, 0, &wp, &prev, &[]);
            let ev = self.evaluate(&mut data, &wp, &sw.gb);
            if ev.colliding && !self.scene.obstacles.is_empty() {
                let partial = self.finish_faithful(samples, &q_all, reports);
                return Err(SiPoeError::NoCollisionFreePosture {
                    waypoint: k,
                    t: s.t,
                    clearance: ev.distance,
                    margin: self.margin,
                    position_error: ev.position_error,
                    partial: Box::new(partial),
                });
            }
            reports.push(WaypointReport {
                t: s.t,
                iterations: sw.iterations,
                evaluations: sw.evaluations,
                fitness: sw.gb_f,
                refine_iterations: 0,
                source: Source::Swarm,
                extra_clearance_m: 0.0,
                position_error_m: ev.position_error,
                orientation_error_rad: ev.orientation_error,
                clearance_m: None,
                swept_clearance_m: None,
            });
            q_all.extend_from_slice(&sw.gb[..n]);
            prev = sw.gb;
        }
        self.pool.give(data);
        Ok(self.finish_faithful(samples, &q_all, reports))
    }

    fn run_default(&self, samples: &[TaskSample], q0: &[f64]) -> Result<SiPoePlan, SiPoeError> {
        let n = self.n;
        let o = self.opts;
        let position_only = !self.orientation_tracked;
        let mut data = self.pool.take();
        let mut pairs: Vec<Clearance> = Vec::new();
        let mut start = [0.0; MAX_DOF];
        start[..n].copy_from_slice(q0);
        let mut q_all: Vec<f64> = Vec::with_capacity(samples.len() * n);
        let mut rates: Vec<([f64; MAX_DOF], [f64; MAX_DOF])> = Vec::with_capacity(samples.len());
        let mut reports: Vec<WaypointReport> = Vec::with_capacity(samples.len());
        let mut notes: Vec<[Option<ClearanceAt>; 2]> = Vec::with_capacity(samples.len());
        let mut goal: Option<Goal> = None;
        let mut backtracks = 0;
        let mut k = 0;
        while k < samples.len() {
            let s = &samples[k];
            let (prev, qd_prev) = if k == 0 {
                (start, [0.0; MAX_DOF])
            } else {
                let mut p = [0.0; MAX_DOF];
                p[..n].copy_from_slice(&q_all[(k - 1) * n..k * n]);
                (p, rates[k - 1].0)
            };
            let dt = (k > 0).then(|| s.t - samples[k - 1].t);
            let mut pred = prev;
            if let Some(dt) = dt {
                for i in 0..n {
                    pred[i] += dt * qd_prev[i];
                }
            }
            let mut reference = if self.reference == JointReference::Predicted { pred } else { prev };
            if let Some(g) = &goal
                && (g.from..=g.to).contains(&k)
            {
                // Backtracking repair: blend the reference toward the posture found at the
                // waypoint that failed, so that the null-space motion migrates the arm there.
                let f = (k - g.from + 1) as f64 / (g.to - g.from + 1) as f64;
                for i in 0..n {
                    reference[i] = g.base[i] + f * (g.q[i] - g.base[i]);
                }
            }
            match self.solve_with_retries(k, s, &prev, &pred, &reference, dt, &mut data, &mut pairs) {
                Ok((q, rep, note)) => {
                    let (qd, qdd) = joint_rates(self.model, &mut data, &q[..n], s, position_only, o.rate_damping)
                        .unwrap_or(([0.0; MAX_DOF], [0.0; MAX_DOF]));
                    q_all.extend_from_slice(&q[..n]);
                    rates.push((qd, qdd));
                    reports.push(rep);
                    notes.push(note);
                    k += 1;
                    if goal.as_ref().is_some_and(|g| k > g.to) {
                        goal = None;
                    }
                }
                Err(failure) => {
                    let repairable = !matches!(failure, Failure::OutOfReach { .. });
                    if repairable
                        && k > 1
                        && backtracks < o.backtracks
                        && let Some(target) = self.find_goal(k, backtracks, s, &prev, &mut data, &mut pairs)
                    {
                        backtracks += 1;
                        let from = k.saturating_sub(o.backtrack_window).max(1);
                        q_all.truncate(from * n);
                        rates.truncate(from);
                        reports.truncate(from);
                        notes.truncate(from);
                        let mut base = [0.0; MAX_DOF];
                        base[..n].copy_from_slice(&q_all[(from - 1) * n..from * n]);
                        goal = Some(Goal { q: target, base, from, to: k });
                        k = from;
                        continue;
                    }
                    let mut partial = self.finish_default(samples, &q_all, &rates, reports, &notes);
                    partial.report.backtracks = backtracks;
                    self.pool.give(data);
                    return Err(failure.into_error(k, s.t, self.margin, Box::new(partial)));
                }
            }
        }
        self.pool.give(data);
        let mut out = self.finish_default(samples, &q_all, &rates, reports, &notes);
        out.report.backtracks = backtracks;
        Ok(out)
    }

    /// One waypoint with the swept check and its retries (the required clearance raised by one
    /// buffer each): the posture, its report and the clearances noted at the sample and on the
    /// segment into it.
    fn solve_with_retries(
        &self,
        k: usize,
        s: &TaskSample,
        prev: &Joints,
        pred: &Joints,
        reference: &Joints,
        dt: Option<f64>,
        data: &mut Data,
        pairs: &mut Vec<Clearance>,
    ) -> Result<(Joints, WaypointReport, [Option<ClearanceAt>; 2]), Failure> {
        let n = self.n;
        let o = self.opts;
        let vel_dt = if o.velocity_limits { dt } else { None };
        let (lower, upper) = self.waypoint_box(prev, vel_dt);
        let mut pred = *pred;
        let mut last = Failure::NoPosture { clearance: f64::NEG_INFINITY, position_error: f64::INFINITY };
        for attempt in 0..=o.swept_retries {
            let required = self.margin + attempt as f64 * o.clearance_buffer;
            let mut wp = Waypoint {
                target: s.pose,
                reference: *reference,
                lower,
                upper,
                term: CollisionTerm::Geometry { required },
            };
            self.clamp(&wp, &mut pred, None);
            let (q, mut rep) = match self.solve_default_waypoint(k, attempt, &wp, prev, &pred, required, data, pairs) {
                Ok(x) => x,
                Err(best) => match self.diagnose(&mut wp, prev, &best, vel_dt, required, data, pairs) {
                    Diagnosis::Recovered(found) => *found,
                    Diagnosis::Velocity { joint, speed } => {
                        return Err(Failure::Velocity { joint, speed, limit: self.vmax[joint] });
                    }
                    Diagnosis::OutOfReach { position_error } => return Err(Failure::OutOfReach { position_error }),
                    Diagnosis::NoPosture => {
                        return Err(Failure::NoPosture {
                            clearance: best.clearance,
                            position_error: best.position_error,
                        });
                    }
                },
            };
            rep.t = s.t;
            rep.extra_clearance_m = required - self.margin;
            let mut note = [None, None];
            if let Some(c) = self.checker.clearance(data, &q[..n]) {
                rep.clearance_m = Some(c.distance);
                note_clearance(&mut note[0], &c, k, 0.0);
            }
            if k > 0
                && let Some((c, frac)) = self.checker.swept_clearance(data, &prev[..n], &q[..n], o.max_travel)
            {
                rep.swept_clearance_m = Some(c.distance);
                note_clearance(&mut note[1], &c, k - 1, frac);
                // Between its sub-samples the continuous minimum can be up to max_travel/2
                // below what the sweep returns.
                if c.distance - 0.5 * o.max_travel < self.margin {
                    last = Failure::Swept { fraction: frac, clearance: c.distance, link: c.link, obstacle: c.obstacle };
                    continue;
                }
            }
            return Ok((q, rep, note));
        }
        Err(last)
    }

    /// A clear posture at waypoint `k` found without the velocity box, for the backtracking
    /// repair: the swarm about θ_p and IK (position only, no obstacles) from seeded random
    /// postures, each refined with the clearance constraints; of those that converge, the one
    /// nearest θ_p.
    fn find_goal(
        &self,
        k: usize,
        round: usize,
        s: &TaskSample,
        prev: &Joints,
        data: &mut Data,
        pairs: &mut Vec<Clearance>,
    ) -> Option<Joints> {
        let n = self.n;
        let o = self.opts;
        let required = self.margin + o.clearance_buffer;
        let wide = |reference: Joints| Waypoint {
            target: s.pose,
            reference,
            lower: self.lower,
            upper: self.upper,
            term: CollisionTerm::Geometry { required },
        };
        let mut found: Vec<Joints> = Vec::new();
        let sw = self.swarm(k, 1000 + round, &wide(*prev), prev, &[]);
        for (cand, _) in sw.ranked.iter().take(o.refine_candidates) {
            let r = self.refine(data, &wide(*cand), cand, required, pairs);
            if r.converged {
                found.push(r.q);
            }
        }
        let task = if self.orientation_tracked { IkTask::Full } else { IkTask::PositionOnly };
        let ik_opts = IkOptions { task, restarts: 0, ..IkOptions::default() };
        for a in 0..GOAL_STARTS {
            if found.len() >= 4 {
                break;
            }
            let mut rng = stream(o.seed, k, 2000 + round * GOAL_STARTS + a, 0);
            let mut x = [0.0; MAX_DOF];
            for i in 0..n {
                let (lo, hi) = (self.lower[i].max(-std::f64::consts::PI), self.upper[i].min(std::f64::consts::PI));
                x[i] = lo + (hi - lo) * rng.unit();
            }
            let Ok(sol) = ik(self.model, data, &s.pose, &x[..n], &ik_opts) else { continue };
            x[..n].copy_from_slice(&sol.joints);
            let r = self.refine(data, &wide(x), &x, required, pairs);
            if r.converged {
                found.push(r.q);
            }
        }
        let dist = |q: &Joints| (0..n).map(|i| (q[i] - prev[i]).powi(2)).sum::<f64>();
        found.into_iter().min_by(|a, b| dist(a).total_cmp(&dist(b)))
    }

    /// One waypoint of the default mode: warm start, swarm, refinement of the best candidates.
    /// `Err` carries the best refinement outcome for the diagnosis.
    fn solve_default_waypoint(
        &self,
        k: usize,
        attempt: usize,
        wp: &Waypoint,
        prev: &Joints,
        pred: &Joints,
        required: f64,
        data: &mut Data,
        pairs: &mut Vec<Clearance>,
    ) -> Result<(Joints, WaypointReport), Box<Refined>> {
        let o = self.opts;
        let mut rep = WaypointReport {
            t: 0.0,
            iterations: 0,
            evaluations: 0,
            fitness: f64::INFINITY,
            refine_iterations: 0,
            source: Source::Swarm,
            extra_clearance_m: 0.0,
            position_error_m: f64::INFINITY,
            orientation_error_rad: 0.0,
            clearance_m: None,
            swept_clearance_m: None,
        };
        let extra = [*pred];
        let mut best_fail: Option<Refined> = None;
        let keep_fail = |r: Refined, best_fail: &mut Option<Refined>| {
            let worse = best_fail.as_ref().is_some_and(|b| {
                (b.clearance.min(required), -b.position_error) >= (r.clearance.min(required), -r.position_error)
            });
            if !worse {
                *best_fail = Some(r);
            }
        };
        if o.refine && o.warm_start {
            let r = self.refine(data, wp, pred, required, pairs);
            rep.refine_iterations += r.iterations;
            if r.converged {
                rep.evaluations += 1;
                rep.fitness = self.evaluate(data, wp, &r.q).f;
                rep.source = Source::WarmStart;
                rep.position_error_m = r.position_error;
                rep.orientation_error_rad = r.orientation_error;
                return Ok((r.q, rep));
            }
            keep_fail(r, &mut best_fail);
        }
        let sw = self.swarm(k, attempt, wp, prev, &extra);
        rep.iterations = sw.iterations;
        rep.evaluations += sw.evaluations;
        rep.fitness = sw.gb_f;
        if !o.refine {
            let ev = self.evaluate(data, wp, &sw.gb);
            rep.position_error_m = ev.position_error;
            rep.orientation_error_rad = ev.orientation_error;
            if ev.colliding {
                let clearance = ev.distance;
                return Err(Box::new(Refined {
                    q: sw.gb,
                    converged: false,
                    position_error: ev.position_error,
                    orientation_error: ev.orientation_error,
                    clearance,
                    iterations: 0,
                }));
            }
            return Ok((sw.gb, rep));
        }
        for (c, (cand, _)) in sw.ranked.iter().take(o.refine_candidates).enumerate() {
            let r = self.refine(data, wp, cand, required, pairs);
            rep.refine_iterations += r.iterations;
            if r.converged {
                rep.source = Source::Refined(c);
                rep.position_error_m = r.position_error;
                rep.orientation_error_rad = r.orientation_error;
                return Ok((r.q, rep));
            }
            keep_fail(r, &mut best_fail);
        }
        Err(Box::new(best_fail.unwrap_or(Refined {
            q: sw.gb,
            converged: false,
            position_error: f64::INFINITY,
            orientation_error: f64::INFINITY,
            clearance: f64::NEG_INFINITY,
            iterations: 0,
        })))
    }

    /// Why a waypoint failed: refines the best failed candidate again without the velocity box
    /// (if there was one) — a result inside the box after all is a solution, one outside names
    /// the joint that would be too fast — and otherwise asks IK without obstacles whether the
    /// target is reachable at all.
    fn diagnose(
        &self,
        wp: &mut Waypoint,
        prev: &Joints,
        best: &Refined,
        vel_dt: Option<f64>,
        required: f64,
        data: &mut Data,
        pairs: &mut Vec<Clearance>,
    ) -> Diagnosis {
        let n = self.n;
        if let Some(dt) = vel_dt {
            wp.lower = self.lower;
            wp.upper = self.upper;
            let r = self.refine(data, wp, &best.q, required, pairs);
            if r.converged {
                let ratio = |i: usize| (r.q[i] - prev[i]).abs() / dt / self.vmax[i];
                let joint = (0..n).max_by(|&a, &b| ratio(a).total_cmp(&ratio(b))).unwrap_or(0);
                if ratio(joint) <= 1.0 {
                    let rep = WaypointReport {
                        t: 0.0,
                        iterations: 0,
                        evaluations: 0,
                        fitness: f64::NAN,
                        refine_iterations: r.iterations,
                        source: Source::Recovered,
                        extra_clearance_m: 0.0,
                        position_error_m: r.position_error,
                        orientation_error_rad: r.orientation_error,
                        clearance_m: None,
                        swept_clearance_m: None,
                    };
                    return Diagnosis::Recovered(Box::new((r.q, rep)));
                }
                return Diagnosis::Velocity { joint, speed: (r.q[joint] - prev[joint]).abs() / dt };
            }
        }
        match self.reachable(data, &wp.target, prev) {
            Err(position_error) => Diagnosis::OutOfReach { position_error },
            Ok(()) => Diagnosis::NoPosture,
        }
    }

    /// Whether IK without obstacles reaches `target` (to `eps_position`); `Err` with the best
    /// position error otherwise.
    fn reachable(&self, data: &mut Data, target: &Pose, seed: &Joints) -> Result<(), f64> {
        let task = if self.orientation_tracked { IkTask::Full } else { IkTask::PositionOnly };
        let opts = IkOptions {
            task,
            eps_v: self.opts.eps_position,
            eps_omega: self.opts.eps_orientation,
            restarts: 10,
            seed: self.opts.seed,
            ..IkOptions::default()
        };
        match ik(self.model, data, target, &seed[..self.n], &opts) {
            Ok(_) => Ok(()),
            Err(crate::ik::IkError::NotConverged { best }) => Err(best.error_v),
            Err(_) => Err(f64::INFINITY),
        }
    }

    /// Errors, clearances (with `swept`: at every sample and on every segment, else only the
    /// `recorded` minimum) and step speeds of a finished (or partial) joint series; fills the
    /// per-waypoint errors and returns the report.
    fn measure(
        &self,
        samples: &[TaskSample],
        q_all: &[f64],
        mut reports: Vec<WaypointReport>,
        swept: bool,
        recorded: Option<ClearanceAt>,
    ) -> SiPoeReport {
        let n = self.n;
        let len = reports.len();
        let mut data = self.pool.take();
        let mut min_vp = f64::INFINITY;
        let mut min_clear = recorded;
        let (mut ratio, mut at) = (0.0f64, None);
        for k in 0..len {
            let q = &q_all[k * n..(k + 1) * n];
            if self.model.fk_all(&mut data, q).is_err() {
                continue;
            }
            let t = *data.tool_pose();
            reports[k].position_error_m = (t.translation - samples[k].pose.translation).norm();
            reports[k].orientation_error_rad = rotation_angle(&t.rotation.tr_mul(&samples[k].pose.rotation));
            min_vp = min_vp.min(self.virtual_point_distance(&data));
            if swept {
                if let Some(c) = self.checker.clearance(&mut data, q) {
                    reports[k].clearance_m = Some(c.distance);
                    note_clearance(&mut min_clear, &c, k, 0.0);
                }
                if k > 0 {
                    let qp = &q_all[(k - 1) * n..k * n];
                    if let Some((c, frac)) = self.checker.swept_clearance(&mut data, qp, q, self.opts.max_travel) {
                        reports[k].swept_clearance_m = Some(c.distance);
                        note_clearance(&mut min_clear, &c, k - 1, frac);
                    }
                }
            }
            if k > 0 {
                let dt = samples[k].t - samples[k - 1].t;
                for i in 0..n {
                    let r = (q[i] - q_all[(k - 1) * n + i]).abs() / dt / self.vmax[i];
                    if r > ratio {
                        ratio = r;
                        at = Some((k, i));
                    }
                }
            }
        }
        self.pool.give(data);
        let mut report = self.report(reports);
        report.min_clearance = min_clear;
        report.min_virtual_point_distance_m = min_vp.is_finite().then_some(min_vp);
        report.max_step_speed_ratio = ratio;
        report.max_step_speed_at = at;
        report
    }

    /// The faithful mode's post-processing: moving average, finite-difference rates, report.
    fn finish_faithful(&self, samples: &[TaskSample], q_raw: &[f64], reports: Vec<WaypointReport>) -> SiPoePlan {
        let n = self.n;
        let len = reports.len();
        let unfiltered = reports.iter().map(|w| w.position_error_m).fold(0.0, f64::max);
        let q = moving_average(q_raw, n, self.filter_window);
        let t: Vec<f64> = samples[..len].iter().map(|s| s.t).collect();
        let (qd, qdd) = finite_difference_rates(&t, &q, n);
        let mut report = self.measure(samples, &q, reports, true, None);
        report.unfiltered_max_position_error_m = Some(unfiltered);
        SiPoePlan { trajectory: JointTrajectory { dof: n, t, q, qd, qdd }, samples: samples[..len].to_vec(), report }
    }

    /// The default mode's trajectory: task rates plus the self-motion of the finite
    /// differences; errors and speeds measured, clearances as recorded while solving.
    fn finish_default(
        &self,
        samples: &[TaskSample],
        q_all: &[f64],
        rates: &[([f64; MAX_DOF], [f64; MAX_DOF])],
        reports: Vec<WaypointReport>,
        notes: &[[Option<ClearanceAt>; 2]],
    ) -> SiPoePlan {
        let mut min_clear = None;
        for c in notes.iter().flatten().flatten() {
            if min_clear.is_none_or(|m: ClearanceAt| c.distance_m < m.distance_m) {
                min_clear = Some(*c);
            }
        }
        let n = self.n;
        let len = reports.len();
        let t: Vec<f64> = samples[..len].iter().map(|s| s.t).collect();
        let (fd_qd, fd_qdd) = finite_difference_rates(&t, q_all, n);
        let mut qd = vec![0.0; len * n];
        let mut qdd = vec![0.0; len * n];
        let mut data = self.pool.take();
        for k in 0..len {
            let q = &q_all[k * n..(k + 1) * n];
            let (task_qd, task_qdd) = &rates[k];
            let proj = if len >= 3 { self.null_projector(&mut data, q) } else { None };
            for i in 0..n {
                let (mut a, mut b) = (task_qd[i], task_qdd[i]);
                if let Some(p) = &proj {
                    for j in 0..n {
                        a += p[(i, j)] * fd_qd[k * n + j];
                        b += p[(i, j)] * fd_qdd[k * n + j];
                    }
                }
                qd[k * n + i] = a;
                qdd[k * n + i] = b;
            }
        }
        self.pool.give(data);
        let report = self.measure(samples, q_all, reports, false, min_clear);
        SiPoePlan {
            trajectory: JointTrajectory { dof: n, t, q: q_all.to_vec(), qd, qdd },
            samples: samples[..len].to_vec(),
            report,
        }
    }

    /// 1 − J†J for the task rows at q (J† with the rate damping).
    fn null_projector(&self, data: &mut Data, q: &[f64]) -> Option<DMatrix<f64>> {
        let n = self.n;
        let js = self.model.jacobian_space(data, q).ok()?.into_owned();
        let p = data.tool_pose().translation;
        let rows = if self.orientation_tracked { 6 } else { 3 };
        let mut j = DMatrix::<f64>::zeros(rows, n);
        for k in 0..n {
            let w = Vector3::new(js[(0, k)], js[(1, k)], js[(2, k)]);
            let v = Vector3::new(js[(3, k)], js[(4, k)], js[(5, k)]);
            if rows == 6 {
                for r in 0..6 {
                    j[(r, k)] = js[(r, k)];
                }
            } else {
                let pd = v + w.cross(&p);
                for r in 0..3 {
                    j[(r, k)] = pd[r];
                }
            }
        }
        let mut jjt = &j * j.transpose();
        for r in 0..rows {
            jjt[(r, r)] += self.opts.rate_damping * self.opts.rate_damping;
        }
        let inv = jjt.cholesky()?.inverse();
        let pinv = j.transpose() * inv;
        Some(DMatrix::identity(n, n) - pinv * j)
    }
}

/// Keeps the smaller of `min` and the clearance `c` measured at (sample, fraction).
fn note_clearance(min: &mut Option<ClearanceAt>, c: &Clearance, sample: usize, fraction: f64) {
    if min.is_none_or(|m| c.distance < m.distance_m) {
        *min = Some(ClearanceAt {
            distance_m: c.distance,
            sample,
            fraction,
            part: c.part,
            link: c.link,
            obstacle: c.obstacle,
        });
    }
}

/// The damped pseudo-inverse A† = Aᵀ(AAᵀ + λ²1)⁻¹; `None` for an empty A.
fn damped_pinv(a: &DMatrix<f64>, lambda2: f64) -> Option<DMatrix<f64>> {
    if a.nrows() == 0 {
        return None;
    }
    let mut aat = a * a.transpose();
    for r in 0..aat.nrows() {
        aat[(r, r)] += lambda2.max(1e-12);
    }
    let inv = aat.cholesky()?.inverse();
    Some(a.transpose() * inv)
}

/// One prioritised step (see the module docs): active constraints G Δθ = h first, then the task
/// in their null space, then the pull z in the null space of both. Locked joints' columns are
/// zero, so they do not move.
fn prioritized_step(
    grads: &[(DVector<f64>, f64)],
    active: &[usize],
    target: f64,
    t: &DMatrix<f64>,
    e: &DVector<f64>,
    z: &DVector<f64>,
    locked: &[bool],
    lambda2: f64,
) -> DVector<f64> {
    let n = t.ncols();
    let mut t = t.clone();
    let mut z = z.clone();
    for i in 0..n {
        if locked[i] {
            t.column_mut(i).fill(0.0);
            z[i] = 0.0;
        }
    }
    let a = active.len();
    let mut g = DMatrix::<f64>::zeros(a, n);
    let mut h = DVector::<f64>::zeros(a);
    for (r, &ci) in active.iter().enumerate() {
        let (gc, d) = &grads[ci];
        for i in 0..n {
            g[(r, i)] = if locked[i] { 0.0 } else { gc[i] };
        }
        h[r] = target - d;
    }
    let eye = DMatrix::<f64>::identity(n, n);
    let (x1, ng) = match damped_pinv(&g, 1e-10) {
        Some(gp) => (&gp * &h, &eye - &gp * &g),
        None => (DVector::zeros(n), eye.clone()),
    };
    let tn = &t * &ng;
    let x2 = match damped_pinv(&tn, lambda2) {
        Some(p) => &ng * (p * (e - &t * &x1)),
        None => DVector::zeros(n),
    };
    let mut dq = x1 + x2;
    if z.amax() > 0.0 {
        let mut stacked = DMatrix::<f64>::zeros(a + t.nrows(), n);
        stacked.rows_mut(0, a).copy_from(&g);
        stacked.rows_mut(a, t.nrows()).copy_from(&t);
        if let Some(sp) = damped_pinv(&stacked, 1e-8) {
            let nz = &z - sp * (&stacked * &z);
            dq += nz;
        }
    }
    for i in 0..n {
        if locked[i] {
            dq[i] = 0.0;
        }
    }
    dq
}
