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
//!   ([`crate::path::profiles::moving_average`], window 5), and joint rates by finite differences of the filtered
//!   positions ([`crate::path::profiles::finite_difference_rates`]; [`crate::path::profiles::bezier_rates`] gives the §3.2.4
//!   Bézier-fit rates instead). The QPFJ finite-jerk joint profile (Eq. 5.14–5.16, [`crate::path::profiles::qpfj`]) and
//!   the via-point "sewing" the thesis proposes ([`crate::path::profiles::qpfj_sew`]) are separate functions.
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
//!   ([`crate::ik::rates::joint_rates`]). The joint term penalises the deviation from this prediction rather than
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
//!   of [`crate::ik::rates::joint_rates`] (minimum norm, with the term that makes θ̈ their derivative) plus the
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

mod backtrack;
mod error;
mod fitness;
mod options;
mod planner;
mod refine;
mod report;
mod smooth;
mod swarm;

pub use error::SiPoeError;
pub use options::{
    Init, JointReference, Mode, SIGMA_J_FIRST, SIGMA_J_FLOOR, SIGMA_J_STEP, SiPoeOptions, default_sigma_j,
};
pub use report::{ClearanceAt, SelfClearanceAt, SiPoePlan, SiPoeReport, Source, WaypointReport};
pub use smooth::{HALVINGS, HOLD, PROJECTION_TOLERANCE, RejectedWindow, SmoothingReport};

use crate::collision::{CollisionChecker, RobotGeometry, Scene};
use crate::path::cartesian::CartesianTrajectory;
use crate::path::task::Task;
use planner::Planner;
use poe_core::Model;
use rayon::prelude::*;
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
/// use poe_ik::collision::Scene;
/// use poe_ik::planners::si_poe::{SiPoeOptions, plan};
/// use poe_ik::path::time_scaling::{TimeScaling, sample_times};
/// use poe_ik::path::cartesian::CartesianTrajectory;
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
