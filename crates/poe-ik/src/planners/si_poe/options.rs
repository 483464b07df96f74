//! Options of SI-PoE: the faithful parameters of Table 5.2 and §5.2.3, and what the default mode
//! adds (see the [module docs](super)).

use super::error::SiPoeError;
use crate::pso::constriction;
use poe_core::Model;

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
/// let s = poe_ik::planners::si_poe::default_sigma_j(7);
/// assert_eq!(s.len(), 7);
/// assert!((s[0] - 0.01).abs() < 1e-15 && (s[6] - 0.004).abs() < 1e-15);
/// assert!((poe_ik::planners::si_poe::default_sigma_j(12)[11] - 0.001).abs() < 1e-15);
/// ```
pub fn default_sigma_j(n: usize) -> Vec<f64> {
    (0..n).map(|i| (SIGMA_J_FIRST - SIGMA_J_STEP * i as f64).max(SIGMA_J_FLOOR)).collect()
}

/// Which algorithm [`plan`] runs (see the [module docs](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Init {
    /// θ_p, then θ_p ± `structured_offset` on one joint at a time (Fig. 5.3); particles beyond
    /// 2n + 1 are θ_p + U[−offset, offset] per joint.
    #[default]
    Structured,
    /// θ_p + U[−`random_offset`, `random_offset`] per joint for every particle (Table 5.1).
    Random,
}

/// What the joint term σ_Jᵀ|x − θ_ref| of the fitness measures motion from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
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
/// use poe_ik::planners::si_poe::{Mode, SiPoeOptions};
/// let o = SiPoeOptions::faithful();
/// assert_eq!(o.mode, Mode::Faithful);
/// assert_eq!((o.max_iterations, o.fitness_goal, o.c1, o.c2), (20, 0.0005, 2.0, 2.5));
/// ```
///
/// Serde: a document may give any subset of the fields (the rest are the defaults; for the
/// faithful mode start from [`SiPoeOptions::faithful`] yourself), and an unknown key is an error.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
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
    /// Keep the arm clear of itself (default mode): the fitness, the refinement and the swept
    /// checks include the self pairs of the checker
    /// ([`crate::collision::CollisionChecker::with_self_collision`]). Either way every plan
    /// reports its smallest self-clearance. `None` (the default) = on, except for the built-in
    /// Sawyer through the planner façade ([`crate::planner::plan`]): the dissertation's scenarios
    /// ignore self-collision, and its default scenario brings the Sawyer's head sphere within
    /// 3.9 mm of right_l2 (below the self margin) — with avoidance on that plan changes (min
    /// self-clearance 15.0 mm) and its coarse resamplings (`--dt 0.25`, `--dt 0.5`) find no
    /// posture at one waypoint (README "Self-collision"). `Some(b)` decides for any robot.
    pub self_collision: Option<bool>,
    /// Required self-clearance between two parts that may collide \[m\]
    /// ([`crate::collision::DEFAULT_SELF_MARGIN`] = 0.01).
    pub self_margin: f64,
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
    /// sub-samples can be that much lower, see [`crate::collision::CollisionChecker::swept_clearance`]).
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
    /// Time scale [s] of the default mode's smoothing stage (0.2; 0 = off): the solved postures
    /// are smoothed with a third-difference (jerk) penalty over this window, projected back onto
    /// the path, re-checked for clearance (swept) and given a cubic spline's rates; a window that
    /// fails a check is halved up to 3 times, then the solved postures are kept
    /// ([`super::SmoothingReport`] says which).
    pub smoothing_window: f64,
    /// Damping of the pseudo-inverse of the task rates (1e-6, as [`crate::ik::tracking`]).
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
            self_collision: None,
            self_margin: crate::collision::DEFAULT_SELF_MARGIN,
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
            smoothing_window: 0.2,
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
            ("self_margin", self.self_margin),
            ("push_distance", self.push_distance),
            ("push_gain", self.push_gain),
            ("limit_buffer", self.limit_buffer),
            ("refine_damping", self.refine_damping),
            ("rate_damping", self.rate_damping),
            ("smoothing_window", self.smoothing_window),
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
