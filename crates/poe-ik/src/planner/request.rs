//! What to plan: [`PlanRequest`] (task, scene, environment, joint-rate method, seed and the
//! method with its typed options). Serializable and versioned, so a request can be recorded in a
//! plan file, replayed, or shipped to another process.

use crate::collision::Scene;
use crate::ik::tracking::TrackingOptions;
use crate::path::task::Task;
use crate::planners::csa::{CsaOptions, CsaSolver};
use crate::planners::dqn_ik::DqnIkOptions;
use crate::planners::si_poe::SiPoeOptions;
use poe_core::Environment;
use serde::{Deserialize, Serialize};

/// Version of the [`PlanRequest`] / [`super::SimRequest`] documents and of the metrics every
/// face prints (`"schema_version"` in `poe plan --json` and `Plan.metrics`).
pub const SCHEMA_VERSION: u32 = 1;

/// Order of the Bézier fit of θ(t) when none is given (the dissertation's choice, §3.2.4).
pub const DEFAULT_BEZIER_ORDER: usize = 9;

/// How θ̇ and θ̈ of a plan are made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Rates {
    /// From the method itself: for NR and CSA exactly from the task's twist, θ̇ = J†V,
    /// θ̈ = d/dt(J†V); SI-PoE adds the self-motion of its postures; DQN-IK differences its
    /// waypoints.
    #[default]
    Exact,
    /// A least-squares Bézier fit of order `order` of each θ_i(t) (§3.2.4, Eq. 3.20 MAAPE).
    Bezier { order: usize },
}

impl Rates {
    /// "exact" or "bezier".
    pub fn as_str(self) -> &'static str {
        match self {
            Rates::Exact => "exact",
            Rates::Bezier { .. } => "bezier",
        }
    }

    /// The Bézier order, if fitted.
    pub fn bezier_order(self) -> Option<usize> {
        match self {
            Rates::Exact => None,
            Rates::Bezier { order } => Some(order),
        }
    }

    /// From a face's choice: `derivatives` "exact" or "bezier", and an optional order (only with
    /// "bezier"; default [`DEFAULT_BEZIER_ORDER`]).
    ///
    /// # Errors
    /// An unknown name, or an order without "bezier".
    pub fn from_choice(derivatives: &str, order: Option<usize>) -> Result<Rates, RequestError> {
        match (derivatives, order) {
            ("exact", None) => Ok(Rates::Exact),
            ("exact", Some(_)) => Err(RequestError::new("bezier_order", "needs derivatives 'bezier'")),
            ("bezier", k) => Ok(Rates::Bezier { order: k.unwrap_or(DEFAULT_BEZIER_ORDER) }),
            (d, _) => Err(RequestError::new("derivatives", format!("expected 'exact' or 'bezier', got {d:?}"))),
        }
    }
}

/// The NR planner's options (chapter 3).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NrMethod {
    /// IK per sample and the continuity check between samples.
    pub tracking: TrackingOptions,
}

/// The CSA planner's options (chapter 4): the fit, then NR IK of the fitted screw motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CsaMethod {
    /// The solver that fits the screw (§4.2).
    pub solver: CsaSolver,
    /// Every solver's options (only `solver`'s are used).
    pub fit: CsaOptions,
    /// NR IK of the screw motion.
    pub tracking: TrackingOptions,
}

impl Default for CsaMethod {
    fn default() -> Self {
        CsaMethod { solver: CsaSolver::Pso, fit: CsaOptions::default(), tracking: TrackingOptions::default() }
    }
}

/// A planning method with its typed options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "name", content = "options", rename_all = "kebab-case")]
// One request per plan, moved rarely: boxing the large options would only make them awkward to
// build and match.
#[allow(clippy::large_enum_variant)]
pub enum Method {
    /// Newton–Raphson IK at every sample (Eq. 3.18–3.19).
    Nr(NrMethod),
    /// Swarm-intelligence PoE IK with obstacle avoidance (chapter 5); the mode is in the options.
    SiPoe(SiPoeOptions),
    /// Constant screw axis fitted by PSO, Q-learning or DQN, then NR IK (chapter 4).
    Csa(CsaMethod),
    /// Deep Q-learning IK (chapter 6).
    #[serde(rename = "dqn")]
    DqnIk(DqnIkOptions),
}

/// The method names, as the CLI's `--method` and the wheel's `method=` take them.
pub const METHOD_NAMES: [&str; 4] = ["nr", "si-poe", "csa", "dqn"];

impl Method {
    /// "nr", "si-poe", "csa" or "dqn".
    pub fn name(&self) -> &'static str {
        match self {
            Method::Nr(_) => "nr",
            Method::SiPoe(_) => "si-poe",
            Method::Csa(_) => "csa",
            Method::DqnIk(_) => "dqn",
        }
    }

    /// The method a face names: `name` (one of [`METHOD_NAMES`]), `faithful` (the published
    /// algorithm: si-poe and dqn only) and `solver` ("pso", "q" or "dqn": csa only; default pso),
    /// with default options.
    ///
    /// # Errors
    /// An unknown name or solver, `faithful` or `solver` with a method that has none.
    pub fn from_choice(name: &str, faithful: bool, solver: Option<&str>) -> Result<Method, RequestError> {
        if !METHOD_NAMES.contains(&name) {
            return Err(RequestError::new("method", format!("expected 'nr', 'si-poe', 'csa' or 'dqn', got {name:?}")));
        }
        if faithful && !matches!(name, "si-poe" | "dqn") {
            return Err(RequestError::new("faithful", format!("applies to methods si-poe and dqn only, not {name}")));
        }
        if solver.is_some() && name != "csa" {
            return Err(RequestError::new("solver", format!("applies to method csa only, not {name}")));
        }
        Ok(match name {
            "nr" => Method::Nr(NrMethod::default()),
            "si-poe" if faithful => Method::SiPoe(SiPoeOptions::faithful()),
            "si-poe" => Method::SiPoe(SiPoeOptions::default()),
            "dqn" if faithful => Method::DqnIk(DqnIkOptions::faithful()),
            "dqn" => Method::DqnIk(DqnIkOptions::default()),
            _ => Method::Csa(CsaMethod { solver: csa_solver(solver.unwrap_or("pso"))?, ..CsaMethod::default() }),
        })
    }

    /// This method with named options replaced ([`super::overrides::apply`]): for nr the
    /// tracking options (the wheel's `NrOptions`), else the method's own options (`SiPoeOptions`,
    /// `CsaOptions`, `DqnIkOptions`). No options: unchanged.
    ///
    /// # Errors
    /// A name that is not an option (the message lists them), or a bad value.
    pub fn with_overrides(self, options: &serde_json::Map<String, serde_json::Value>) -> Result<Method, RequestError> {
        use super::overrides::apply;
        if options.is_empty() {
            return Ok(self);
        }
        Ok(match self {
            Method::Nr(m) => Method::Nr(NrMethod { tracking: apply(&m.tracking, options, "NrOptions")? }),
            Method::SiPoe(m) => Method::SiPoe(apply(&m, options, "SiPoeOptions")?),
            Method::Csa(m) => Method::Csa(apply(&m, options, "CsaOptions")?),
            Method::DqnIk(m) => Method::DqnIk(apply(&m, options, "DqnIkOptions")?),
        })
    }

    /// Whether the method uses the request's seed (NR is deterministic).
    pub fn is_stochastic(&self) -> bool {
        !matches!(self, Method::Nr(_))
    }

    /// Whether the method avoids the request's obstacles (only SI-PoE does).
    pub fn avoids_obstacles(&self) -> bool {
        matches!(self, Method::SiPoe(_))
    }
}

/// The CSA solver named "pso", "q" or "dqn" (the CLI's `--solver` values).
///
/// # Errors
/// Any other name.
pub fn csa_solver(name: &str) -> Result<CsaSolver, RequestError> {
    match name {
        "pso" => Ok(CsaSolver::Pso),
        "q" => Ok(CsaSolver::QLearning),
        "dqn" => Ok(CsaSolver::Dqn),
        s => Err(RequestError::new("solver", format!("expected 'pso', 'q' or 'dqn', got {s:?}"))),
    }
}

/// A request that cannot be planned as given: which argument, and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{argument}: {message}")]
pub struct RequestError {
    /// The argument at fault, as the wheel spells it (the CLI adds `--` and kebab case).
    pub argument: String,
    /// What is wrong with it.
    pub message: String,
}

impl RequestError {
    pub fn new(argument: &str, message: impl Into<String>) -> RequestError {
        RequestError { argument: argument.to_string(), message: message.into() }
    }
}

/// Everything a plan depends on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    /// [`SCHEMA_VERSION`] of the document.
    pub schema_version: u32,
    /// Where the tool goes and when.
    pub task: Task,
    /// Obstacles: avoided by SI-PoE; for every method the plan's clearance to them is reported.
    pub scene: Option<Scene>,
    /// Gravity, tip wrench and friction of the torques τ = RNEA(θ, θ̇, θ̈).
    pub environment: Environment,
    /// How θ̇ and θ̈ are made.
    pub rates: Rates,
    /// Seed of every random stream of the stochastic methods (it replaces the seed fields of the
    /// method's options): same request, same plan, bit for bit.
    pub seed: u64,
    /// The method and its options.
    pub method: Method,
    /// Size limits (samples, obstacles, control points); defaults when absent.
    #[serde(default)]
    pub limits: super::Limits,
    /// Refuse a plan that leaves the joint limits (position, velocity or effort, at any sample):
    /// [`super::PlanError::LimitsExceeded`] names the first violation ([`super::first_violation`]).
    /// `false` (the default, also when absent): such a plan is returned, its metrics'
    /// `first_limit_violation` saying where it is not executable.
    #[serde(default)]
    pub strict_limits: bool,
    /// The task's own clock (the default, also when absent), or a time-optimal retiming of the
    /// planned joint path under the limits ([`super::Timing`]).
    #[serde(default)]
    pub timing: super::Timing,
}

impl PlanRequest {
    /// A request for `task` by `method`, without obstacles, with the default environment
    /// (gravity −9.81 m/s² along z), exact rates and seed 0.
    pub fn new(task: Task, method: Method) -> PlanRequest {
        PlanRequest {
            schema_version: SCHEMA_VERSION,
            task,
            scene: None,
            environment: Environment::default(),
            rates: Rates::Exact,
            seed: 0,
            method,
            limits: super::Limits::default(),
            strict_limits: false,
            timing: super::Timing::Fixed,
        }
    }

    /// The same request with obstacles.
    pub fn with_scene(mut self, scene: Scene) -> PlanRequest {
        self.scene = Some(scene);
        self
    }

    /// The same request with another seed.
    pub fn with_seed(mut self, seed: u64) -> PlanRequest {
        self.seed = seed;
        self
    }

    /// The same request with another rate method.
    pub fn with_rates(mut self, rates: Rates) -> PlanRequest {
        self.rates = rates;
        self
    }
}
