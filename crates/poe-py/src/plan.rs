//! `plan()` and `Plan`: a joint trajectory along a Cartesian task with its torques, poses and
//! metrics (poe_ik::task_file, tracking, plan), the same pipeline as `poe plan`.

use crate::convert::{array, from_vec, poses_to_py, vec1};
use crate::errors::{self, Kind, guard};
use crate::robot::Robot;
use nalgebra::Vector3;
use poe_core::Environment;
use poe_ik::mcap_io::{McapError, McapMeta, write_plan};
use poe_ik::obstacles::Scene;
use poe_ik::plan::{NrOptions, Plan as RustPlan, PlanError, Planned, Solved, plan_nr};
use poe_ik::si_poe::{self, Mode, SiPoeError, SiPoeOptions};
use poe_ik::task_file::Task;
use poe_ik::tracking::{JointTrajectory, TrackingError, TrackingOptions};
use pyo3::exceptions::{PyIOError, PyNotImplementedError, PyTypeError, PyUserWarning, PyValueError};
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
    /// Metrics beyond `PlanMetrics` (SI-PoE's report), also written to MCAP.
    extra_metrics: Map<String, Value>,
    /// The arguments as given, for the MCAP `poe` metadata record.
    options: Value,
    seed: Option<u64>,
}

/// MCAP header library of the files the wheel writes.
const LIBRARY: &str = concat!("poe_py/", env!("CARGO_PKG_VERSION"));

fn partial_dict<'py>(py: Python<'py>, t: &JointTrajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (k, n) = (t.len(), t.dof);
    d.set_item("t", vec1(py, &t.t))?;
    d.set_item("q", from_vec(py, t.q.clone(), &[k, n])?)?;
    d.set_item("qd", from_vec(py, t.qd.clone(), &[k, n])?)?;
    d.set_item("qdd", from_vec(py, t.qdd.clone(), &[k, n])?)?;
    Ok(d)
}

fn infeasible(py: Python<'_>, msg: String, waypoint: usize, t: f64, reason: &str, partial: &JointTrajectory) -> PyErr {
    let err = errors::new(Kind::InfeasiblePlan, msg);
    let attrs: Vec<(&str, Py<PyAny>)> = vec![
        ("waypoint", waypoint.into_pyobject(py).map(|x| x.into_any().unbind()).unwrap_or(py.None())),
        ("t", t.into_pyobject(py).map(|x| x.into_any().unbind()).unwrap_or(py.None())),
        ("reason", reason.into_pyobject(py).map(|x| x.into_any().unbind()).unwrap_or(py.None())),
        ("partial", partial_dict(py, partial).map(|x| x.into_any().unbind()).unwrap_or(py.None())),
    ];
    errors::with_attrs(err, &attrs)
}

fn tracking_error(py: Python<'_>, e: TrackingError) -> PyErr {
    let msg = format!("planning failed: {e}");
    match &e {
        TrackingError::Ik { step, t, partial, .. } => infeasible(py, msg, *step, *t, "ik", partial),
        TrackingError::Jump { step, t, partial, .. } => infeasible(py, msg, *step, *t, "jump", partial),
        TrackingError::Singular { step, t, partial } => infeasible(py, msg, *step, *t, "singular", partial),
        TrackingError::Input(c) => errors::core_with_context(c, "start_joints"),
        #[allow(unreachable_patterns)]
        _ => errors::new(Kind::Poe, msg),
    }
}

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

fn parse_options(options: Option<&Bound<'_, PyDict>>, seed: u64, method: &str) -> PyResult<Options> {
    let mut o = Options {
        tracking: TrackingOptions::default(),
        si_poe: SiPoeOptions::default(),
        bezier_order: None,
        gravity: Environment::default().gravity,
        friction: 0.0,
    };
    o.tracking.ik.seed = seed;
    let Some(d) = options else {
        o.si_poe.seed = seed;
        return Ok(o);
    };
    // SI-PoE: the mode first, since it sets the defaults of the other options.
    if method == "si-poe"
        && let Some(m) = d.get_item("mode")?
    {
        let m: String = m.extract()?;
        o.si_poe = match m.as_str() {
            "default" => SiPoeOptions::default(),
            "faithful" => SiPoeOptions::faithful(),
            _ => return Err(PyValueError::new_err(format!("mode: expected 'default' or 'faithful', got {m:?}"))),
        };
    }
    o.si_poe.seed = seed;
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        if method == "si-poe" {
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
                "bezier_order" => o.bezier_order = Some(v.extract()?),
                "gravity" => {
                    let g = array(&v, "gravity")?.expect(&[3])?;
                    o.gravity = Vector3::from_row_slice(g.slice());
                }
                "friction" => o.friction = v.extract()?,
                _ => {
                    return Err(PyTypeError::new_err(format!(
                        "plan(method='si-poe') got an unexpected keyword argument '{key}' (options: {SI_POE_OPTIONS})"
                    )));
                }
            }
            continue;
        }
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
            "bezier_order" => o.bezier_order = Some(v.extract()?),
            "gravity" => {
                let g = array(&v, "gravity")?.expect(&[3])?;
                o.gravity = Vector3::from_row_slice(g.slice());
            }
            "friction" => o.friction = v.extract()?,
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "plan() got an unexpected keyword argument '{key}' (options: {NR_OPTIONS})"
                )));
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
///   configuration jumps refused (chapter 3; poe_ik::tracking::track). Does not avoid
///   obstacles (a UserWarning says so when `obstacles` is given). Options: eps_omega, eps_v,
///   max_iterations, damping, error_damping, max_step, respect_limits (the IK per sample, see
///   Robot.ik), max_joint_step [rad or m] (0.25) and rate_damping (1e-6).
/// - "si-poe": swarm-intelligence PoE IK with obstacle avoidance (chapter 5; poe_ik::si_poe),
///   on the robot's collision geometry (the Sawyer's URDF primitives, a URDF's <collision>
///   elements, else a capsule along each link). Options: mode ("default" or "faithful", the
///   published algorithm), particles, max_iterations, fitness_goal, sigma_p, sigma_r, margin
///   [m] (default: the obstacle file's), refine, warm_start, velocity_limits, backtracks,
///   interpolation, filter_window, eps_position, eps_orientation, rate_damping. `seed` seeds
///   every random stream (same seed, same plan, bit for bit).
/// - "csa", "dqn": NotImplementedError until their planners land in poe-ik.
///
/// derivatives: "exact" (θ̇ = J†V, θ̈ = d/dt(J†V) from the task's twist; SI-PoE adds the
/// self-motion of its postures) or "bezier" (the dissertation's Bézier fit of θ(t), order
/// `bezier_order`, default 9). gravity (3,) [m/s², default (0, 0, −9.81)] and friction η give
/// the torques τ = RNEA(θ, θ̇, θ̈). obstacles: an obstacle file (TOML, poe_ik::obstacles).
///
/// Raises InfeasiblePlanError when a sample cannot be followed (IK failure, configuration jump,
/// singular Jacobian, non-finite rates; for SI-PoE also no collision-free posture, a velocity
/// limit or a swept collision), InvalidInputError for bad files or values, ValueError for
/// inconsistent arguments and TypeError for an unknown option.
#[pyfunction]
#[pyo3(signature = (robot, method="nr", path=None, to=None, obstacles=None, seed=0, duration=None, dt=None,
    start_joints=None, derivatives="exact", **options))]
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
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<Plan> {
    guard(|| {
        match method {
            "nr" | "si-poe" => {}
            "csa" | "dqn" => {
                return Err(PyNotImplementedError::new_err(format!(
                    "plan(method='{method}'): this planner is not available yet in poe-ik"
                )));
            }
            _ => {
                return Err(PyValueError::new_err(format!(
                    "method: expected 'nr', 'si-poe', 'csa' or 'dqn', got {method:?}"
                )));
            }
        }
        let opts = parse_options(options, seed, method)?;
        let bezier_order = match (derivatives, opts.bezier_order) {
            ("exact", None) => None,
            ("exact", Some(_)) => return Err(PyValueError::new_err("bezier_order needs derivatives='bezier'")),
            ("bezier", k) => Some(k.unwrap_or(DEFAULT_BEZIER_ORDER)),
            (d, _) => {
                return Err(PyValueError::new_err(format!("derivatives: expected 'exact' or 'bezier', got {d:?}")));
            }
        };
        let recorded =
            record_options(py, method, &path, &to, &obstacles, seed, duration, dt, start_joints, derivatives, options)?;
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
                Task::from_file(p, model).map_err(|e| errors::invalid_input(e.to_string()))?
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
            Some(p) => Some(Scene::from_file(p).map_err(|e| errors::invalid_input(e.to_string()))?),
        };
        if scene.is_some() && method == "nr" {
            let cat = py.get_type::<PyUserWarning>();
            PyErr::warn(
                py,
                cat.as_any(),
                c"plan(method='nr') does not avoid obstacles: the scene is only kept with the plan (use method='si-poe')",
                1,
            )?;
        }
        if method == "si-poe" {
            opts.si_poe.validate(model).map_err(|e| errors::invalid_input(e.to_string()))?;
        }
        let env = Environment { gravity: opts.gravity, f_tip: poe_core::se3::Wrench::zeros(), friction: opts.friction };
        let names = r.joint_names.clone();
        let geometry = if method == "si-poe" { Some(r.geometry()) } else { None };
        let empty = Scene::default();
        let nr = NrOptions { tracking: opts.tracking.clone(), bezier_order };
        let result = py.detach(|| -> Result<(Planned, Map<String, Value>), Box<Failure>> {
            let Some(geometry) = &geometry else {
                let planned = plan_nr(model, names, &task, &env, &nr).map_err(|e| Box::new(Failure::Plan(e)))?;
                return Ok((planned, Map::new()));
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
            Ok((planned, extra))
        });
        let (planned, mut extra_metrics) = match result.map_err(|e| *e) {
            Ok(x) => x,
            Err(Failure::SiPoe(e)) => return Err(si_poe_error(py, e)),
            Err(Failure::Plan(e)) => return Err(plan_error(py, e)),
        };
        if let Some(m) = &planned.bezier_maape {
            extra_metrics.insert("bezier_maape".into(), Value::from(m.clone()));
        }
        let plan = planned.plan;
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

/// The arguments of `plan` as JSON (through Python's `json`, non-JSON values as their str()).
fn record_options(
    py: Python<'_>,
    method: &str,
    path: &Option<PathBuf>,
    to: &Option<Vec<f64>>,
    obstacles: &Option<PathBuf>,
    seed: u64,
    duration: Option<f64>,
    dt: Option<f64>,
    start_joints: Option<&Bound<'_, PyAny>>,
    derivatives: &str,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<Value> {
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

fn si_poe_error(py: Python<'_>, e: SiPoeError) -> PyErr {
    let msg = format!("planning failed (SI-PoE): {e}");
    let (reason, t) = match &e {
        SiPoeError::WaypointInObstacle { t, .. } => ("waypoint_in_obstacle", *t),
        SiPoeError::OutOfReach { t, .. } => ("out_of_reach", *t),
        SiPoeError::NoCollisionFreePosture { t, .. } => ("no_collision_free_posture", *t),
        SiPoeError::VelocityLimit { t, .. } => ("velocity_limit", *t),
        SiPoeError::SweptCollision { t, .. } => ("swept_collision", *t),
        SiPoeError::InvalidInput(m) => return errors::invalid_input(format!("SI-PoE: {m}")),
        #[allow(unreachable_patterns)]
        _ => return errors::new(Kind::Poe, msg),
    };
    match (e.waypoint(), e.partial()) {
        (Some(w), Some(p)) => infeasible(py, msg, w, t, reason, &p.trajectory),
        _ => errors::new(Kind::InfeasiblePlan, msg),
    }
}

/// Why planning stopped: SI-PoE itself, or the shared tail of poe_ik::plan.
enum Failure {
    SiPoe(SiPoeError),
    Plan(PlanError),
}

/// A poe_ik::plan failure as the Python exception `plan()` documents.
fn plan_error(py: Python<'_>, e: PlanError) -> PyErr {
    let msg = format!("planning failed: {e}");
    match e {
        PlanError::Tracking(e) => tracking_error(py, e),
        PlanError::Bezier { order, source } => errors::invalid_input(format!("bezier_order {order}: {source}")),
        PlanError::Evaluate(e) => errors::core(&e),
        PlanError::NonFiniteRates { sample, t, partial, .. } | PlanError::NonFiniteTorque { sample, t, partial } => {
            infeasible(py, msg, sample, t, "non_finite", &partial)
        }
    }
}

fn value_to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(x) => match (x.as_i64(), x.as_f64()) {
            (Some(i), _) if !x.is_f64() => i.into_pyobject(py)?.into_any().unbind(),
            (_, Some(f)) => f.into_pyobject(py)?.into_any().unbind(),
            _ => py.None(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(a) if a.iter().all(|x| x.is_f64() || x.is_i64() || x.is_u64()) => {
            vec1(py, &a.iter().filter_map(Value::as_f64).collect::<Vec<_>>()).unbind()
        }
        Value::Array(a) => {
            let items = a.iter().map(|x| value_to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            pyo3::types::PyList::new(py, items)?.into_any().unbind()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, value_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

fn opt_f64(py: Python<'_>, x: Option<f64>) -> Py<PyAny> {
    match x {
        Some(v) => v.into_pyobject(py).map(|v| v.into_any().unbind()).unwrap_or(py.None()),
        None => py.None(),
    }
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
    /// The planner: "nr".
    #[getter]
    fn method(&self) -> &str {
        &self.plan.method
    }
    /// "exact" or "bezier".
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
    /// (Eq. 3.20) with derivatives="bezier".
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
            self.plan.write_csv(&mut w)?;
            std::io::Write::flush(&mut w)?;
            Ok(())
        })
    }

    /// Writes the plan as an MCAP file for Foxglove and ROS 2 tools (poe_ik::mcap_io::write_plan,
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
