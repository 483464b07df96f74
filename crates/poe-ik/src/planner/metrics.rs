//! The typed metrics of a plan: [`Metrics`] (what every method reports, [`PlanMetrics`] and the
//! rest) plus one struct per method ([`MethodMetrics`]). `poe plan --json`, the wheel's
//! `Plan.metrics` and the MCAP `metrics` record are this struct serialized; no face assembles
//! metrics of its own.

use super::request::SCHEMA_VERSION;
use crate::plan::PlanMetrics;
use crate::planners::csa::CsaPlanned;
use crate::planners::dqn_ik::{DqnIkOptions, DqnIkReport};
use crate::planners::si_poe::{ClearanceAt, Mode, SelfClearanceAt, SiPoeReport};
use serde::Serialize;

/// `x` serialized as a JSON object (a struct of numbers, strings and lists always is one).
pub(super) fn json_object<T: Serialize>(x: &T) -> serde_json::Map<String, serde_json::Value> {
    match serde_json::to_value(x) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => serde_json::Map::new(),
    }
}

/// What every plan reports, flattened with its method's own metrics when serialized.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// [`SCHEMA_VERSION`] of this document.
    pub schema_version: u32,
    /// "nr", "si-poe", "csa" or "dqn".
    pub method: &'static str,
    /// The robot's name.
    pub robot: String,
    /// How θ̇, θ̈ were made: "exact", "bezier", or "finite-difference" (DQN-IK).
    pub derivatives: &'static str,
    /// Tracking errors, limits, peaks, compute time.
    #[serde(flatten)]
    pub plan: PlanMetrics,
    /// θ at the last sample.
    pub final_joints: Vec<f64>,
    /// MAAPE of the Bézier fit per joint (Eq. 3.20, in [0, π/2]), with Bézier rates only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bezier_maape: Option<Vec<f64>>,
    /// Smallest signed distance between the robot's geometry and an obstacle over the plan [m]
    /// (SI-PoE: over the samples and the segments between them; the other methods: over the
    /// samples); `null` without obstacles.
    pub min_clearance_m: Option<f64>,
    /// Smallest signed distance between two of the robot's own parts that may collide (the
    /// pairs not allowed by [`crate::robot::Robot::allowed_collisions`]) over the plan [m]
    /// (SI-PoE: samples and segments; the other methods: samples); < 0 is a self-collision.
    /// `null` without such pairs.
    pub min_self_clearance_m: Option<f64>,
    /// Where, and between which two parts.
    pub min_self_clearance_at: Option<SelfClearanceAt>,
    /// "fixed" (the task's clock) or "optimal" (retimed under the limits).
    pub timing: &'static str,
    /// What the retiming did and found (`null` with fixed timing).
    pub retiming: Option<super::RetimeMetrics>,
    /// The first sample at which the plan leaves the joint limits (position, velocity or effort;
    /// [`super::first_violation`]), `null` when it is executable as is (`within_limits`).
    pub first_limit_violation: Option<super::LimitViolation>,
    /// The method's own figures.
    #[serde(flatten)]
    pub method_metrics: MethodMetrics,
}

impl Metrics {
    /// The metrics as a JSON object (what `--json`, `Plan.metrics` and MCAP show).
    pub fn to_json(&self) -> serde_json::Map<String, serde_json::Value> {
        json_object(self)
    }

    pub(super) fn new(
        robot: &str,
        plan: &crate::plan::Plan,
        derivatives: &'static str,
        bezier_maape: Option<Vec<f64>>,
        min_clearance_m: Option<f64>,
        method_metrics: MethodMetrics,
    ) -> Metrics {
        let t = &plan.trajectory;
        let final_joints = if t.is_empty() { Vec::new() } else { t.q(t.len() - 1).to_vec() };
        Metrics {
            schema_version: SCHEMA_VERSION,
            method: method_metrics.method(),
            robot: robot.to_string(),
            derivatives,
            plan: plan.metrics.clone(),
            final_joints,
            bezier_maape,
            min_clearance_m,
            min_self_clearance_m: None,
            min_self_clearance_at: None,
            first_limit_violation: None,
            timing: "fixed",
            retiming: None,
            method_metrics,
        }
    }
}

/// One method's own metrics.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum MethodMetrics {
    /// NR reports nothing beyond [`Metrics`].
    Nr(NrMetrics),
    SiPoe(SiPoeMetrics),
    Csa(CsaMetrics),
    DqnIk(DqnIkMetrics),
    /// A user's joint path retimed ([`super::retime`]): nothing beyond [`Metrics`].
    Retime(RetimeInputMetrics),
}

impl MethodMetrics {
    fn method(&self) -> &'static str {
        match self {
            MethodMetrics::Nr(_) => "nr",
            MethodMetrics::SiPoe(_) => "si-poe",
            MethodMetrics::Csa(_) => "csa",
            MethodMetrics::DqnIk(_) => "dqn",
            MethodMetrics::Retime(_) => "retime",
        }
    }
}

/// A retimed joint path's metrics: none beyond the common ones.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct RetimeInputMetrics {}

/// NR's metrics: none beyond the common ones.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct NrMetrics {}

/// SI-PoE's metrics (from its [`SiPoeReport`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SiPoeMetrics {
    /// "default" or "faithful".
    pub mode: Mode,
    /// The clearance required [m].
    pub margin_m: f64,
    /// The self-clearance required [m] (`null`: self-collision not avoided).
    pub self_margin_m: Option<f64>,
    /// Where the smallest clearance was measured (`null` without obstacles).
    pub min_clearance_at: Option<ClearanceAt>,
    /// The thesis's own measure: the smallest signed distance of a virtual point (Eq. 5.9) to
    /// an obstacle over the samples [m] (`null` without obstacles).
    pub min_virtual_point_distance_m: Option<f64>,
    /// Backtracking repairs used (default mode).
    pub backtracks: usize,
    /// Swarm updates over all waypoints (was `swarm_iterations` in `poe plan --json`).
    pub total_iterations: usize,
    /// Fitness evaluations over all waypoints.
    pub total_evaluations: usize,
    /// max over steps and joints of (|θ_k − θ_{k−1}|/Δt) / velocity limit.
    pub max_step_speed_ratio: f64,
    /// The smoothing stage ([`crate::planners::si_poe::SmoothingReport`]: window used, windows
    /// rejected and why, peak jerk before and after); `null` in the faithful mode or when off.
    pub smoothing: Option<crate::planners::si_poe::SmoothingReport>,
}

impl From<&SiPoeReport> for SiPoeMetrics {
    fn from(r: &SiPoeReport) -> Self {
        SiPoeMetrics {
            mode: r.mode,
            margin_m: r.margin_m,
            self_margin_m: r.self_margin_m,
            min_clearance_at: r.min_clearance,
            min_virtual_point_distance_m: r.min_virtual_point_distance_m,
            backtracks: r.backtracks,
            total_iterations: r.total_iterations,
            total_evaluations: r.total_evaluations,
            max_step_speed_ratio: r.max_step_speed_ratio,
            smoothing: r.smoothing.clone(),
        }
    }
}

/// CSA's metrics: the fit (§4.2) and what the constant screw costs against the Bézier path.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CsaMetrics {
    /// "pso", "q-learning" or "dqn".
    pub solver: &'static str,
    /// The fitted (θ₁, θ₂, θ₃) of the end rotation (Eq. 4.4–4.7) [rad].
    pub csa_angles_rad: [f64; 3],
    /// E of Eq. 4.12 at the fit [m].
    pub fitness: f64,
    /// E where the solver started [m].
    pub start_fitness: f64,
    /// Samples of E.
    pub fitness_samples: usize,
    pub iterations: usize,
    pub evaluations: usize,
    /// False: stopped at its iteration cap.
    pub converged: bool,
    /// Time of the fit [s] (included in `compute_time_s`).
    pub fit_time_s: f64,
    /// Largest distance of the tool from the Bézier point B(s(t)) over the samples [m].
    pub max_bezier_deviation_m: f64,
}

impl From<&CsaPlanned> for CsaMetrics {
    fn from(c: &CsaPlanned) -> Self {
        let fit = &c.fit;
        CsaMetrics {
            solver: fit.solver.name(),
            csa_angles_rad: fit.angles_rad,
            fitness: fit.fitness,
            start_fitness: fit.start_fitness,
            fitness_samples: c.fitness_samples,
            iterations: fit.iterations,
            evaluations: fit.evaluations,
            converged: fit.converged,
            fit_time_s: fit.compute_time_s,
            max_bezier_deviation_m: c.max_bezier_deviation_m,
        }
    }
}

/// One of the most used DQN-IK actions.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct TopAction {
    /// Action index (digit j in base 3 is joint j's move: 0 = −δθ, 1 = hold, 2 = +δθ).
    pub action: usize,
    /// Per joint −1, 0 or +1.
    pub signs: Vec<i8>,
    /// Uses.
    pub count: u64,
}

/// DQN-IK's metrics (chapter 6). The whole 3ⁿ-entry action histogram is in
/// [`super::Planned::action_histogram`] (and the MCAP `metrics` record), not here.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DqnIkMetrics {
    /// "default", "faithful" or "custom".
    pub mode: &'static str,
    /// Actions taken in all.
    pub actions: u64,
    /// Gradient steps of the network.
    pub gradient_steps: u64,
    /// Actions chosen by the network.
    pub greedy_actions: u64,
    /// Of those, the ones that lowered the fitness.
    pub greedy_improving_actions: u64,
    /// Largest fitness over the waypoints, and the goal.
    pub max_fitness: f64,
    pub goal_fitness: f64,
    pub final_epsilon: f64,
    /// Per joint how often it was decreased, held, increased (Fig. 6.4).
    pub joint_action_counts: Vec<[u64; 3]>,
    /// The 10 most used actions.
    pub top_actions: Vec<TopAction>,
}

impl DqnIkMetrics {
    pub(super) fn new(r: &DqnIkReport, opts: &DqnIkOptions) -> DqnIkMetrics {
        DqnIkMetrics {
            mode: opts.label(),
            actions: r.steps,
            gradient_steps: r.train_steps,
            greedy_actions: r.greedy_steps,
            greedy_improving_actions: r.greedy_improved,
            max_fitness: r.max_fitness,
            goal_fitness: opts.goal_fitness,
            final_epsilon: r.final_epsilon,
            joint_action_counts: r.joint_action_counts.clone(),
            top_actions: r
                .top_actions(10)
                .into_iter()
                .map(|(action, signs, count)| TopAction { action, signs, count })
                .collect(),
        }
    }
}
