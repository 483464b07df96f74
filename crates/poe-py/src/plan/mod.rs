//! `plan()` and `Plan`: a joint trajectory along a Cartesian task with its torques, poses and
//! metrics (poe_ik::path::task, tracking, plan, si_poe, csa, dqn_ik), the same pipeline as
//! `poe plan`.

mod failures;
mod values;

use failures::{csa_error, dqn_error, plan_error, si_poe_error};
use values::{opt_f64, value_to_py};

use crate::convert::{array, from_vec, poses_to_py, vec1};
use crate::errors::{self, Kind, guard};
use crate::robot::Robot;
use nalgebra::Vector3;
use poe_core::Environment;
use poe_ik::collision::Scene;
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::path::task::Task;
use poe_ik::plan::NrOptions;
use poe_ik::plan::Plan as RustPlan;
use poe_ik::plan::PlanError;
use poe_ik::plan::Planned;
use poe_ik::plan::Solved;
use poe_ik::planners::csa;
use poe_ik::planners::csa::CsaOptions;
use poe_ik::planners::csa::CsaPlanError;
use poe_ik::planners::csa::CsaSolver;
use poe_ik::planners::dqn_ik;
use poe_ik::planners::dqn_ik::DqnIkError;
use poe_ik::planners::dqn_ik::DqnIkOptions;
use poe_ik::planners::nr::plan_nr;
use poe_ik::planners::si_poe;
use poe_ik::planners::si_poe::Mode;
use poe_ik::planners::si_poe::SiPoeError;
use poe_ik::planners::si_poe::SiPoeOptions;
use poe_io::mcap::McapError;
use poe_io::mcap::McapMeta;
use poe_io::mcap::write_plan;
use pyo3::exceptions::{PyIOError, PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{Map, Value};
use std::path::PathBuf;
use std::time::Instant;

/// t_f of a `to=` line when no duration is given [s] (as `poe plan`).
pub const DEFAULT_DURATION: f64 = 10.0;
/// Sample period of a `to=` line when no dt is given [s] (as `poe plan`).
pub const DEFAULT_DT: f64 = 0.01;
/// Order of the Bézier fit of θ(t) with derivatives="bezier" (the dissertation's choice).
pub const DEFAULT_BEZIER_ORDER: usize = 9;

/// A planned joint trajectory: N samples of n joints with torques, poses and metrics.
#[pyclass(module = "poe_py._poe", frozen)]
pub struct Plan {
    plan: RustPlan,
    robot: Py<Robot>,
    derivatives: String,
    scene: Option<Scene>,
    /// Metrics beyond `PlanMetrics` (SI-PoE's report, the CSA fit, DQN-IK's report), also
    /// written to MCAP.
    extra_metrics: Map<String, Value>,
    /// The arguments as given, for the MCAP `poe` metadata record.
    options: Value,
    seed: Option<u64>,
}

/// MCAP header library of the files the wheel writes.
const LIBRARY: &str = concat!("poe_py/", env!("CARGO_PKG_VERSION"));

/// The keyword options of `plan`.
struct Options {
    tracking: TrackingOptions,
    si_poe: SiPoeOptions,
    bezier_order: Option<usize>,
    gravity: Vector3<f64>,
    friction: f64,
}

const NR_OPTIONS: &str = "eps_omega, eps_v, max_iterations, damping, error_damping, max_step, respect_limits, \
max_joint_step, rate_damping, bezier_order, gravity, friction";
const SI_POE_OPTIONS: &str = "mode ('default' or 'faithful'), particles, max_iterations, fitness_goal, sigma_p, \
sigma_r, margin, refine, warm_start, velocity_limits, backtracks, interpolation, filter_window, eps_position, \
eps_orientation, rate_damping, bezier_order, gravity, friction";
const DQN_OPTIONS: &str = "gravity, friction";

/// The options every method takes: the Bézier order of the rates and the dynamics of τ.
fn common_option(o: &mut Options, key: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    match key {
        "bezier_order" => o.bezier_order = Some(v.extract()?),
        "gravity" => {
            let g = array(v, "gravity")?.expect(&[3])?;
            o.gravity = Vector3::from_row_slice(g.slice());
        }
        "friction" => o.friction = v.extract()?,
        _ => return Ok(false),
    }
    Ok(true)
}

fn parse_options(options: Option<&Bound<'_, PyDict>>, seed: u64, method: &str, faithful: bool) -> PyResult<Options> {
    let mut o = Options {
        tracking: TrackingOptions::default(),
        si_poe: if faithful { SiPoeOptions::faithful() } else { SiPoeOptions::default() },
        bezier_order: None,
        gravity: Environment::default().gravity,
        friction: 0.0,
    };
    o.tracking.ik.seed = seed;
    o.si_poe.seed = seed;
    let Some(d) = options else {
        return Ok(o);
    };
    // SI-PoE: the mode first, since it sets the defaults of the other options.
    if method == "si-poe"
        && let Some(m) = d.get_item("mode")?
    {
        let m: String = m.extract()?;
        o.si_poe = match m.as_str() {
            "faithful" => SiPoeOptions::faithful(),
            "default" if faithful => {
                return Err(PyValueError::new_err("faithful=True contradicts mode='default'"));
            }
            "default" => SiPoeOptions::default(),
            _ => return Err(PyValueError::new_err(format!("mode: expected 'default' or 'faithful', got {m:?}"))),
        };
        o.si_poe.seed = seed;
    }
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        if common_option(&mut o, &key, &v)? {
            continue;
        }
        match method {
            "si-poe" => {
                let sp = &mut o.si_poe;
                match key.as_str() {
                    "mode" => {}
                    "particles" => sp.particles = v.extract()?,
                    "max_iterations" => sp.max_iterations = v.extract()?,
                    "fitness_goal" => sp.fitness_goal = v.extract()?,
                    "sigma_p" => sp.sigma_p = v.extract()?,
                    "sigma_r" => sp.sigma_r = v.extract()?,
                    "margin" => sp.margin = v.extract()?,
                    "refine" => sp.refine = v.extract()?,
                    "warm_start" => sp.warm_start = v.extract()?,
                    "velocity_limits" => sp.velocity_limits = v.extract()?,
                    "backtracks" => sp.backtracks = v.extract()?,
                    "interpolation" => sp.interpolation = v.extract()?,
                    "filter_window" => sp.filter_window = v.extract()?,
                    "eps_position" => sp.eps_position = v.extract()?,
                    "eps_orientation" => sp.eps_orientation = v.extract()?,
                    "rate_damping" => sp.rate_damping = v.extract()?,
                    _ => {
                        return Err(PyTypeError::new_err(format!(
                            "plan(method='si-poe') got an unexpected keyword argument '{key}' (options: {SI_POE_OPTIONS})"
                        )));
                    }
                }
            }
            "dqn" => {
                return Err(PyTypeError::new_err(format!(
                    "plan(method='dqn') got an unexpected keyword argument '{key}' (options: {DQN_OPTIONS}; \
                     faithful=True for Table 6.1's setting)"
                )));
            }
            // "nr", and "csa", which plans its screw motion by NR.
            _ => {
                let ik = &mut o.tracking.ik;
                match key.as_str() {
                    "eps_omega" => ik.eps_omega = v.extract()?,
                    "eps_v" => ik.eps_v = v.extract()?,
                    "max_iterations" => ik.max_iterations = v.extract()?,
                    "damping" => ik.damping = v.extract()?,
                    "error_damping" => ik.error_damping = v.extract()?,
                    "max_step" => ik.max_step = v.extract()?,
                    "respect_limits" => ik.respect_limits = v.extract()?,
                    "max_joint_step" => o.tracking.max_joint_step = v.extract()?,
                    "rate_damping" => o.tracking.rate_damping = v.extract()?,
                    _ => {
                        let call = if method == "csa" { "plan(method='csa')" } else { "plan()" };
                        return Err(PyTypeError::new_err(format!(
                            "{call} got an unexpected keyword argument '{key}' (options: {NR_OPTIONS})"
                        )));
                    }
                }
            }
        }
    }
    let mjs = o.tracking.max_joint_step;
    if !(mjs > 0.0 && mjs.is_finite()) {
        return Err(errors::invalid_input(format!("max_joint_step must be positive and finite, got {mjs}")));
    }
    let rd = o.tracking.rate_damping;
    if !(rd >= 0.0 && rd.is_finite()) {
        return Err(errors::invalid_input(format!("rate_damping must be non-negative and finite, got {rd}")));
    }
    if !(o.friction >= 0.0 && o.friction.is_finite() && o.gravity.iter().all(|x| x.is_finite())) {
        return Err(errors::invalid_input("gravity must be finite and friction non-negative".into()));
    }
    Ok(o)
}

/// The CSA solver named by `plan(solver=...)` (the CLI's `--solver` values).
fn csa_solver(solver: Option<&str>) -> PyResult<CsaSolver> {
    match solver.unwrap_or("pso") {
        "pso" => Ok(CsaSolver::Pso),
        "q" => Ok(CsaSolver::QLearning),
        "dqn" => Ok(CsaSolver::Dqn),
        s => Err(PyValueError::new_err(format!("solver: expected 'pso', 'q' or 'dqn', got {s:?}"))),
    }
}

/// Plans a joint trajectory that moves the tool along a Cartesian task.
///
/// The task is a straight line `to` = (x, y, z) or (x, y, z, roll, pitch, yaw) [m, rad] from the
/// tool pose at `start_joints` (default zeros; the orientation is slerped to roll-pitch-yaw,
/// R = Rz·Ry·Rx, or kept), over `duration` (default 10 s) sampled every `dt` (default 0.01 s),
/// quintic time scaling; or a path file `path` (TOML: a Bézier curve or a line, with its
/// orientation law, duration, dt and start joints; then duration, dt and start_joints must not
/// be given).
///
/// method:
/// - "nr": Newton–Raphson IK at every sample, warm-started from the previous one, with
///   configuration jumps refused (chapter 3; poe_ik::ik::tracking::track). Does not avoid
///   obstacles (a UserWarning says so when `obstacles` is given). Options: eps_omega, eps_v,
///   max_iterations, damping, error_damping, max_step, respect_limits (the IK per sample, see
///   Robot.ik), max_joint_step [rad or m] (0.25) and rate_damping (1e-6).
/// - "si-poe": swarm-intelligence PoE IK with obstacle avoidance (chapter 5; poe_ik::planners::si_poe),
///   on the robot's collision geometry (the Sawyer's URDF primitives, a URDF's <collision>
///   elements, else a capsule along each link). Options: mode ("default" or "faithful", the
///   published algorithm; faithful=True is the same as mode="faithful"), particles,
///   max_iterations, fitness_goal, sigma_p, sigma_r, margin [m] (default: the obstacle file's),
///   refine, warm_start, velocity_limits, backtracks, interpolation, filter_window,
///   eps_position, eps_orientation, rate_damping. `seed` seeds every random stream (same seed,
///   same plan, bit for bit).
/// - "csa": constant screw axis (chapter 4; poe_ik::planners::csa::plan). The path must be a Bézier
///   curve (a path file with a [bezier] section; a straight line raises InvalidInputError).
///   `solver` ("pso", the default: particle swarm, Eq. 4.13–4.15; "q": tabular Q-learning;
///   "dqn": a deep Q-network, Table 4.1), seeded by `seed`, fits the end orientation whose
///   screw motion T(s) = T₀·exp(log(T₀⁻¹T₁)·s) is closest to the Bézier path (fitness E of
///   Eq. 4.12 over 100 samples); that screw motion, not the Bézier path, is then planned by NR
///   with the task's times (options and derivatives as "nr"). So the tool follows the screw to
///   IK precision and deviates from the Bézier path by metrics["max_bezier_deviation_m"].
/// - "dqn": deep Q-learning IK (chapter 6; poe_ik::planners::dqn_ik::plan): every sample of the task is a
///   waypoint, reached when ‖log(T(θ)⁻¹T_d)‖ ≤ 0.005 by actions that move every joint by −δθ, 0
///   or +δθ. Practical setting by default (adaptive δθ, FK look-ahead exploration, one gradient
///   step per 4 actions); faithful=True is Table 6.1's (δθ = 0.0025°, uniform exploration, a
///   gradient step per action; slow). `seed` seeds the agent (same seed, same joints; another
///   seed, in general another joint trajectory). θ̇ and θ̈ are finite differences of the
///   waypoints' joints (derivatives must stay "exact"; Plan.derivatives is
///   "finite-difference"). Options: gravity, friction. Chains of at most 9 joints (3ⁿ actions).
///
/// derivatives: "exact" (θ̇ = J†V, θ̈ = d/dt(J†V) from the task's twist; SI-PoE adds the
/// self-motion of its postures) or "bezier" (the dissertation's Bézier fit of θ(t), order
/// `bezier_order`, default 9). gravity (3,) [m/s², default (0, 0, −9.81)] and friction η give
/// the torques τ = RNEA(θ, θ̇, θ̈). obstacles: an obstacle file (TOML, poe_ik::collision); only
/// "si-poe" avoids it (the others warn and keep it with the plan, for to_mcap).
///
/// Raises InfeasiblePlanError when a sample cannot be followed (IK failure, configuration jump,
/// singular Jacobian, non-finite rates; for SI-PoE also no collision-free posture, a velocity
/// limit or a swept collision; for DQN-IK a waypoint not reached within its action budget,
/// reason "not_converged"), InvalidInputError for bad files or values (also a path CSA cannot
/// fit, a chain DQN-IK cannot take), ValueError for inconsistent arguments (solver without
/// method="csa", faithful with "nr" or "csa") and TypeError for an unknown option.
// The Python keyword signature of `plan()` (typed options replace it in the façade of #13).
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (robot, method="nr", path=None, to=None, obstacles=None, seed=0, duration=None, dt=None,
    start_joints=None, derivatives="exact", *, solver=None, faithful=false, **options))]
pub fn plan(
    py: Python<'_>,
    robot: Bound<'_, Robot>,
    method: &str,
    path: Option<PathBuf>,
    to: Option<Vec<f64>>,
    obstacles: Option<PathBuf>,
    seed: u64,
    duration: Option<f64>,
    dt: Option<f64>,
    start_joints: Option<&Bound<'_, PyAny>>,
    derivatives: &str,
    solver: Option<&str>,
    faithful: bool,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<Plan> {
    guard(|| {
        if !matches!(method, "nr" | "si-poe" | "csa" | "dqn") {
            return Err(PyValueError::new_err(format!(
                "method: expected 'nr', 'si-poe', 'csa' or 'dqn', got {method:?}"
            )));
        }
        if solver.is_some() && method != "csa" {
            return Err(PyValueError::new_err(format!("solver applies to method='csa' only, not {method:?}")));
        }
        if faithful && !matches!(method, "si-poe" | "dqn") {
            return Err(PyValueError::new_err(format!(
                "faithful applies to method='si-poe' and 'dqn' only, not {method:?}"
            )));
        }
        let csa_solver = if method == "csa" { Some(csa_solver(solver)?) } else { None };
        let opts = parse_options(options, seed, method, faithful)?;
        if method == "dqn" && (derivatives != "exact" || opts.bezier_order.is_some()) {
            return Err(PyValueError::new_err(
                "derivatives and bezier_order do not apply to method='dqn': its rates are finite differences of the \
                 waypoints' joints",
            ));
        }
        let bezier_order = match (derivatives, opts.bezier_order) {
            ("exact", None) => None,
            ("exact", Some(_)) => return Err(PyValueError::new_err("bezier_order needs derivatives='bezier'")),
            ("bezier", k) => Some(k.unwrap_or(DEFAULT_BEZIER_ORDER)),
            (d, _) => {
                return Err(PyValueError::new_err(format!("derivatives: expected 'exact' or 'bezier', got {d:?}")));
            }
        };
        let args = PlanArgs {
            method,
            path: &path,
            to: &to,
            obstacles: &obstacles,
            seed,
            duration,
            dt,
            start_joints,
            derivatives,
            solver,
            faithful,
            options,
        };
        let recorded = record_options(py, &args)?;
        let r = robot.get();
        let model = &*r.model;
        let n = model.dof();
        let task = match (&path, &to) {
            (Some(_), Some(_)) => return Err(PyValueError::new_err("give either path or to, not both")),
            (None, None) => {
                return Err(PyValueError::new_err("no task: give to=(x, y, z[, roll, pitch, yaw]) or path=FILE"));
            }
            (Some(p), None) => {
                if duration.is_some() || dt.is_some() || start_joints.is_some() {
                    return Err(PyValueError::new_err(
                        "with path=, the path file gives duration, dt and start_joints: do not pass them",
                    ));
                }
                poe_io::task::read(p, model).map_err(|e| errors::invalid_input(e.to_string()))?
            }
            (None, Some(to)) => {
                let q0 = match start_joints {
                    None => vec![0.0; n],
                    Some(s) if s.is_none() => vec![0.0; n],
                    Some(s) => array(s, "start_joints")?.expect(&[n])?.slice().to_vec(),
                };
                let (p, rpy) = match to.len() {
                    3 => ([to[0], to[1], to[2]], None),
                    6 => ([to[0], to[1], to[2]], Some([to[3], to[4], to[5]])),
                    k => {
                        return Err(PyValueError::new_err(format!(
                            "to: expected (x, y, z) or (x, y, z, roll, pitch, yaw), got {k} values"
                        )));
                    }
                };
                let (tf, h) = (duration.unwrap_or(DEFAULT_DURATION), dt.unwrap_or(DEFAULT_DT));
                Task::line(model, &q0, p, rpy, tf, h).map_err(|e| errors::invalid_input(e.to_string()))?
            }
        };
        let scene = match &obstacles {
            None => None,
            Some(p) => Some(poe_io::obstacles::read(p).map_err(|e| errors::invalid_input(e.to_string()))?),
        };
        if scene.is_some() && method != "si-poe" {
            let cat = py.get_type::<PyUserWarning>();
            let msg = std::ffi::CString::new(format!(
                "plan(method='{method}') does not avoid obstacles: the scene is only kept with the plan (use method='si-poe')"
            ))
            .map_err(|e| errors::internal(e.to_string()))?;
            PyErr::warn(py, cat.as_any(), &msg, 1)?;
        }
        if method == "si-poe" {
            opts.si_poe.validate(model).map_err(|e| errors::invalid_input(e.to_string()))?;
        }
        let env = Environment { gravity: opts.gravity, f_tip: poe_core::se3::Wrench::zeros(), friction: opts.friction };
        let names = r.joint_names.clone();
        let geometry = if method == "si-poe" { Some(r.geometry()) } else { None };
        let empty = Scene::default();
        let nr = NrOptions { tracking: opts.tracking.clone(), bezier_order };
        let mut dqn_opts = if faithful { DqnIkOptions::faithful() } else { DqnIkOptions::default() };
        dqn_opts.seed = seed;
        let result = py.detach(|| -> Result<(RustPlan, Map<String, Value>), Box<Failure>> {
            if let Some(solver) = csa_solver {
                let options = CsaOptions::default();
                let cp =
                    csa::plan(model, names, &task, &env, &csa::FitRequest { solver, options: &options, seed }, &nr)
                        .map_err(|e| Box::new(Failure::Csa(e)))?;
                let extra = cp.metrics();
                return Ok((cp.planned.plan, extra));
            }
            if method == "dqn" {
                let samples = task.trajectory.sample_times(&task.times);
                let dp = dqn_ik::plan(model, &samples, &task.start_joints, &dqn_opts, None)
                    .map_err(|e| Box::new(Failure::Dqn(e)))?;
                let mut plan = dp.evaluate(model, &env).map_err(|e| Box::new(Failure::Evaluate(e)))?;
                plan.joint_names = names;
                let extra = dp.report.metrics(&dqn_opts);
                return Ok((plan, extra));
            }
            let Some(geometry) = &geometry else {
                let planned = plan_nr(model, names, &task, &env, &nr).map_err(|e| Box::new(Failure::Plan(e)))?;
                return Ok(with_maape(planned, Map::new()));
            };
            let start = Instant::now();
            let sc = scene.as_ref().unwrap_or(&empty);
            let sp = si_poe::plan(model, geometry, sc, &task.trajectory, &task.times, &task.start_joints, &opts.si_poe)
                .map_err(|e| Box::new(Failure::SiPoe(e)))?;
            let rep = &sp.report;
            let mut extra = Map::new();
            extra.insert("mode".into(), Value::from(if rep.mode == Mode::Faithful { "faithful" } else { "default" }));
            extra.insert("margin_m".into(), Value::from(rep.margin_m));
            extra.insert(
                "min_clearance_m".into(),
                rep.min_clearance.as_ref().map_or(Value::Null, |c| Value::from(c.distance_m)),
            );
            extra.insert("backtracks".into(), Value::from(rep.backtracks));
            extra.insert("total_iterations".into(), Value::from(rep.total_iterations));
            extra.insert("total_evaluations".into(), Value::from(rep.total_evaluations));
            extra.insert("max_step_speed_ratio".into(), Value::from(rep.max_step_speed_ratio));
            let orientation_tracked = rep.orientation_tracked;
            let solved = Solved { trajectory: sp.trajectory, samples: sp.samples, orientation_tracked };
            let planned = solved
                .finish(model, "si-poe", names, &env, bezier_order, start)
                .map_err(|e| Box::new(Failure::Plan(e)))?;
            Ok(with_maape(planned, extra))
        });
        let (plan, extra_metrics) = match result.map_err(|e| *e) {
            Ok(x) => x,
            Err(Failure::SiPoe(e)) => return Err(si_poe_error(py, e)),
            Err(Failure::Plan(e)) => return Err(plan_error(py, e)),
            Err(Failure::Csa(e)) => return Err(csa_error(py, e)),
            Err(Failure::Dqn(e)) => return Err(dqn_error(py, e)),
            Err(Failure::Evaluate(e)) => return Err(errors::core(&e)),
        };
        let derivatives = if method == "dqn" { "finite-difference" } else { derivatives };
        Ok(Plan {
            plan,
            robot: robot.clone().unbind(),
            derivatives: derivatives.to_string(),
            scene,
            extra_metrics,
            options: recorded,
            seed: Some(seed),
        })
    })
}

/// The arguments `plan` was called with, for the MCAP record of them.
struct PlanArgs<'a, 'py> {
    method: &'a str,
    path: &'a Option<PathBuf>,
    to: &'a Option<Vec<f64>>,
    obstacles: &'a Option<PathBuf>,
    seed: u64,
    duration: Option<f64>,
    dt: Option<f64>,
    start_joints: Option<&'a Bound<'py, PyAny>>,
    derivatives: &'a str,
    solver: Option<&'a str>,
    faithful: bool,
    options: Option<&'a Bound<'py, PyDict>>,
}

/// The arguments of `plan` as JSON (through Python's `json`, non-JSON values as their str()).
fn record_options(py: Python<'_>, args: &PlanArgs<'_, '_>) -> PyResult<Value> {
    let PlanArgs {
        method,
        path,
        to,
        obstacles,
        seed,
        duration,
        dt,
        start_joints,
        derivatives,
        solver,
        faithful,
        options,
    } = *args;
    let d = PyDict::new(py);
    d.set_item("method", method)?;
    if let Some(p) = path {
        d.set_item("path", p.display().to_string())?;
    }
    if let Some(t) = to {
        d.set_item("to", t.clone())?;
    }
    if let Some(p) = obstacles {
        d.set_item("obstacles", p.display().to_string())?;
    }
    d.set_item("seed", seed)?;
    if let Some(x) = duration {
        d.set_item("duration", x)?;
    }
    if let Some(x) = dt {
        d.set_item("dt", x)?;
    }
    if let Some(s) = start_joints.filter(|s| !s.is_none()) {
        let list = py.import("numpy")?.call_method1("asarray", (s,))?.call_method0("tolist")?;
        d.set_item("start_joints", list)?;
    }
    d.set_item("derivatives", derivatives)?;
    if let Some(s) = solver {
        d.set_item("solver", s)?;
    }
    if faithful {
        d.set_item("faithful", true)?;
    }
    if let Some(o) = options {
        for (k, v) in o.iter() {
            let v = match v.call_method0("tolist") {
                Ok(l) => l,
                Err(_) => v,
            };
            d.set_item(k, v)?;
        }
    }
    let json = py.import("json")?;
    let kw = PyDict::new(py);
    kw.set_item("default", py.get_type::<pyo3::types::PyString>())?;
    let text: String = json.call_method("dumps", (d,), Some(&kw))?.extract()?;
    serde_json::from_str(&text).map_err(|e| errors::internal(format!("options JSON: {e}")))
}

/// Why planning stopped: a method itself, or the shared tail of poe_ik::plan.
enum Failure {
    SiPoe(SiPoeError),
    Plan(PlanError),
    Csa(CsaPlanError),
    Dqn(DqnIkError),
    Evaluate(poe_core::Error),
}

/// The plan, with the MAAPE of its Bézier rates (if any) added to `extra`.
fn with_maape(planned: Planned, mut extra: Map<String, Value>) -> (RustPlan, Map<String, Value>) {
    if let Some(m) = planned.bezier_maape {
        extra.insert("bezier_maape".into(), Value::from(m));
    }
    (planned.plan, extra)
}

#[pymethods]
impl Plan {
    /// Sample times [s], (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec1(py, &self.plan.trajectory.t)
    }
    /// Joint positions θ [rad or m], (N, n).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.plan.trajectory;
        from_vec(py, t.q.clone(), &[t.len(), t.dof])
    }
    /// Joint velocities θ̇, (N, n).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.plan.trajectory;
        from_vec(py, t.qd.clone(), &[t.len(), t.dof])
    }
    /// Joint accelerations θ̈, (N, n).
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.plan.trajectory;
        from_vec(py, t.qdd.clone(), &[t.len(), t.dof])
    }
    /// Inverse-dynamics torques τ = RNEA(θ, θ̇, θ̈) [N·m], (N, n).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.plan.trajectory;
        from_vec(py, self.plan.tau.clone(), &[t.len(), t.dof])
    }
    /// Tool poses reached, T_sb(θ_k), (N, 4, 4).
    #[getter]
    fn tool_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        poses_to_py(py, &self.plan.achieved)
    }
    /// Desired tool poses T_sd(t_k), (N, 4, 4).
    #[getter]
    fn desired_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        poses_to_py(py, &self.plan.desired)
    }
    /// The planner: "nr", "si-poe", "csa" or "dqn".
    #[getter]
    fn method(&self) -> &str {
        &self.plan.method
    }
    /// How θ̇ and θ̈ were computed: "exact" or "bezier"; "finite-difference" for method="dqn"
    /// (differences of the waypoints' joints).
    #[getter]
    fn derivatives(&self) -> &str {
        &self.derivatives
    }
    /// Joint names, in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.plan.joint_names.clone()
    }
    /// The robot planned for.
    #[getter]
    fn robot(&self, py: Python<'_>) -> Py<Robot> {
        self.robot.clone_ref(py)
    }
    /// Whether an obstacle scene was given.
    #[getter]
    fn has_obstacles(&self) -> bool {
        self.scene.is_some()
    }
    /// What to check before sending the plan to a robot: samples, duration_s,
    /// max_position_error_m, mean_position_error_m, max_orientation_error_rad (None for
    /// position-only paths), min_joint_limit_margin (None without limits; negative: violated),
    /// peak_joint_speed (n,), peak_speed_ratio, peak_torque (n,), peak_torque_ratio (ratios are
    /// peak / limit), within_limits, compute_time_s, method, derivatives, and bezier_maape (n,)
    /// (Eq. 3.20) with derivatives="bezier". Then what the method reports, all also written to
    /// the MCAP 'metrics' record (for csa and dqn, the keys of `poe plan --json`):
    /// - "si-poe": mode, margin_m, min_clearance_m (None without obstacles), backtracks,
    ///   total_iterations, total_evaluations, max_step_speed_ratio.
    /// - "csa": solver ("pso", "q-learning" or "dqn"), csa_angles_rad (3,) (the fitted
    ///   (θ₁, θ₂, θ₃) of the end rotation, Eq. 4.4–4.7), fitness and start_fitness (E of
    ///   Eq. 4.12 [m] at the fit and where the solver started), fitness_samples, iterations,
    ///   evaluations, converged (False: stopped at its iteration cap), fit_time_s (included in
    ///   compute_time_s) and max_bezier_deviation_m (largest distance of the tool from the Bézier
    ///   point B(s(t)) over the samples: the cost of the constant screw).
    /// - "dqn": mode, actions (taken in all), gradient_steps, greedy_actions (chosen by the
    ///   network), greedy_improving_actions (of those, the ones that lowered the fitness),
    ///   max_fitness and goal_fitness, final_epsilon, joint_action_counts (n, 3) int64 (per joint
    ///   how often it was decreased, held, increased), top_actions (the 10 most used: a list of
    ///   dicts with action, signs (n,) int64 and count) and action_histogram (3ⁿ,) int64 (uses of
    ///   each action; digit j of the index in base 3 is joint j's move, 0 = −δθ, 1 = hold,
    ///   2 = +δθ, joint 1 the least significant).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.plan.metrics;
        let d = PyDict::new(py);
        d.set_item("method", &self.plan.method)?;
        d.set_item("derivatives", &self.derivatives)?;
        d.set_item("samples", m.samples)?;
        d.set_item("duration_s", m.duration_s)?;
        d.set_item("max_position_error_m", m.max_position_error_m)?;
        d.set_item("mean_position_error_m", m.mean_position_error_m)?;
        d.set_item("max_orientation_error_rad", opt_f64(py, m.max_orientation_error_rad))?;
        d.set_item("min_joint_limit_margin", opt_f64(py, m.min_joint_limit_margin))?;
        d.set_item("peak_joint_speed", vec1(py, &m.peak_joint_speed))?;
        d.set_item("peak_speed_ratio", m.peak_speed_ratio)?;
        d.set_item("peak_torque", vec1(py, &m.peak_torque))?;
        d.set_item("peak_torque_ratio", m.peak_torque_ratio)?;
        d.set_item("within_limits", m.within_limits)?;
        d.set_item("compute_time_s", m.compute_time_s)?;
        for (k, v) in &self.extra_metrics {
            d.set_item(k, value_to_py(py, v)?)?;
        }
        Ok(d)
    }

    /// Writes every sample as CSV: t,q1..qn,qd1..qdn,qdd1..qddn,tau1..taun,x,y,z (SI units;
    /// x, y, z the tool position reached, in {s}), as `poe plan --csv`.
    fn to_csv(&self, path: PathBuf) -> PyResult<()> {
        guard(|| {
            let f = std::fs::File::create(&path)?;
            let mut w = std::io::BufWriter::new(f);
            poe_io::csv::write_plan(&self.plan, &mut w)?;
            std::io::Write::flush(&mut w)?;
            Ok(())
        })
    }

    /// Writes the plan as an MCAP file for Foxglove and ROS 2 tools (poe_io::mcap::write_plan,
    /// layout "poe-mcap/1", atomically): /joint_states (sensor_msgs/msg/JointState, CDR) per
    /// sample, /joint_trajectory once, /robot_description, /tf, /tool_pose, /desired_path and
    /// /obstacles (with an obstacle scene) as Foxglove JSON, the robot.urdf attachment and the
    /// 'poe' and 'metrics' metadata records. Log time = trajectory time (t = 0 is log time 0).
    /// Returns (bytes, messages) written. Raises OSError when the file cannot be written.
    fn to_mcap(&self, py: Python<'_>, path: PathBuf) -> PyResult<(u64, u64)> {
        guard(|| {
            let robot = self.robot.bind(py).get();
            let mut meta = McapMeta::new(&robot.name, LIBRARY);
            meta.seed = self.seed;
            meta.options = self.options.clone();
            meta.extra_metrics = self.extra_metrics.clone();
            let written = py
                .detach(|| write_plan(&path, &robot.model, &self.plan, self.scene.as_ref(), &meta))
                .map_err(|e| match e {
                    McapError::Write { .. } => PyIOError::new_err(e.to_string()),
                    McapError::InvalidPlan { .. } => errors::invalid_input(e.to_string()),
                    _ => errors::new(Kind::Poe, e.to_string()),
                })?;
            Ok((written.bytes, written.messages))
        })
    }

    fn __len__(&self) -> usize {
        self.plan.trajectory.len()
    }

    fn __repr__(&self) -> String {
        let m = &self.plan.metrics;
        format!(
            "Plan(method={:?}, samples={}, duration_s={}, max_position_error_m={:.3e}, within_limits={})",
            self.plan.method,
            m.samples,
            m.duration_s,
            m.max_position_error_m,
            if m.within_limits { "True" } else { "False" }
        )
    }
}
