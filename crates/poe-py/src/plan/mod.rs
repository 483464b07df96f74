//! `plan()` and `simulate()`: the keywords become the library's `PlanRequest` / `SimRequest`
//! (poe_ik::planner), the same requests `poe plan` and `poe simulate` build from their flags,
//! and the result a `Plan`.

mod failures;
mod keywords;
mod object;
mod options;
mod page;
mod retiming;
mod task;
pub(crate) mod values;

pub use object::Plan;
pub use options::{CsaOptions, DqnIkOptions, NrOptions, SiPoeOptions};
pub use page::view;
pub use retiming::retime;

use crate::convert::array;
use crate::errors::{self, guard};
use crate::robot::Robot;
use failures::plan_error;
use nalgebra::Vector3;
use poe_core::Environment;
use poe_ik::collision::Scene;
use poe_ik::planner::{
    self, Limits, Method, NrMethod, PlanRequest, Rates, RequestError, SimError, SimReference, SimRequest,
};
use poe_ik::sim::{IntegralStart, UncertaintyModel};
use pyo3::exceptions::{PyTypeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;
use std::path::PathBuf;
use task::TaskArgs;
use values::py_to_value;

/// An inconsistent combination of arguments (ValueError, as documented).
fn value_error(e: RequestError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The method named `name` with `faithful`, `solver` or an options object (only one of them).
fn method_from(
    name: &str,
    faithful: bool,
    solver: Option<&str>,
    options: Option<&Bound<'_, PyAny>>,
) -> PyResult<Method> {
    let method = Method::from_choice(name, faithful, solver).map_err(value_error)?;
    let Some(o) = options.filter(|o| !o.is_none()) else {
        return Ok(method);
    };
    if faithful || solver.is_some() {
        return Err(PyValueError::new_err(
            "give faithful=/solver= or options=, not both (SiPoeOptions(mode='faithful'), \
             DqnIkOptions(faithful=True) and CsaOptions(solver=...) choose them in the options)",
        ));
    }
    let wrong = |expected: &str| {
        let got = o.get_type().name().map(|n| n.to_string()).unwrap_or_default();
        PyTypeError::new_err(format!("plan(method='{name}') takes options={expected}(...), got {got}"))
    };
    Ok(match method {
        Method::Nr(_) => Method::Nr(NrMethod {
            tracking: o.cast::<NrOptions>().map_err(|_| wrong("NrOptions"))?.get().inner.clone(),
        }),
        Method::SiPoe(_) => {
            Method::SiPoe(o.cast::<SiPoeOptions>().map_err(|_| wrong("SiPoeOptions"))?.get().inner.clone())
        }
        Method::Csa(_) => Method::Csa(o.cast::<CsaOptions>().map_err(|_| wrong("CsaOptions"))?.get().inner.clone()),
        Method::DqnIk(_) => {
            Method::DqnIk(o.cast::<DqnIkOptions>().map_err(|_| wrong("DqnIkOptions"))?.get().inner.clone())
        }
    })
}

/// The obstacle file, read with the GIL released (a FIFO's writer may be a Python thread).
fn read_scene(py: Python<'_>, obstacles: &Option<PathBuf>) -> PyResult<Option<Scene>> {
    match obstacles {
        None => Ok(None),
        Some(p) => {
            Ok(Some(py.detach(|| poe_io::obstacles::read(p)).map_err(|e| errors::invalid_input(e.to_string()))?))
        }
    }
}

/// The arguments as given (JSON), for the MCAP record of them.
fn recorded(py: Python<'_>, args: &[(&str, Py<PyAny>)]) -> PyResult<Value> {
    let d = PyDict::new(py);
    for (k, v) in args {
        if !v.is_none(py) {
            d.set_item(k, v)?;
        }
    }
    py_to_value(d.as_any())
}

/// Plans a joint trajectory that moves the tool along a Cartesian task (poe_ik::planner::plan,
/// the pipeline of `poe plan`: same arguments, same plan).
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
///   configuration jumps refused (chapter 3). Does not avoid obstacles (a UserWarning says so
///   when `obstacles` is given). options: NrOptions.
/// - "si-poe": swarm-intelligence PoE IK with obstacle avoidance (chapter 5), on the robot's
///   collision geometry (the Sawyer's URDF primitives, a URDF's <collision> elements, else a
///   capsule along each link). faithful=True is the published algorithm (same as
///   options=SiPoeOptions(mode="faithful")). options: SiPoeOptions.
/// - "csa": constant screw axis (chapter 4). The path must be a Bézier curve (a path file with
///   a [bezier] section). `solver` ("pso", the default; "q": tabular Q-learning; "dqn": a deep
///   Q-network, Table 4.1) fits the end orientation whose screw motion is closest to the Bézier
///   path (Eq. 4.12); that screw motion is then planned by NR. options: CsaOptions.
/// - "dqn": deep Q-learning IK (chapter 6): every sample is a waypoint, reached when
///   ‖log(T(θ)⁻¹T_d)‖ ≤ 0.005. faithful=True is Table 6.1's setting (slow). θ̇ and θ̈ are finite
///   differences of the waypoints' joints (derivatives must stay "exact"). options:
///   DqnIkOptions. Chains of at most 9 joints (3ⁿ actions).
///
/// `seed` seeds every random stream of si-poe, csa and dqn (same seed, same plan, bit for bit;
/// it replaces the options' own seed). derivatives: "exact" or "bezier" (the dissertation's
/// Bézier fit of θ(t), order `bezier_order`, default 9; not with "dqn"). gravity (3,) [m/s²,
/// default (0, 0, −9.81)] and friction η give the torques τ = RNEA(θ, θ̇, θ̈). obstacles: an
/// obstacle file (TOML); only "si-poe" avoids it, every method reports its clearance.
///
/// max_samples (default 250000), max_obstacles (1000) and max_control_points (100) are the size
/// limits: a larger task or scene raises ValueError naming the limit (the CLI's --max-samples,
/// --max-obstacles, --max-control-points; the README's "Limits" gives their cost).
///
/// strict_limits=True refuses a plan that leaves the robot's joint limits (a position outside
/// [lower, upper], |θ̇| above the velocity limit or |τ| above the effort limit at any sample):
/// LimitsExceededError names the first such sample (`poe plan --strict-limits`). Without it
/// such a plan is returned and its metrics' "first_limit_violation" says where ({"sample", "t",
/// "joint" (1-based), "joint_name", "quantity", "value", "limit", "unit"}, None within them).
///
/// Raises InfeasiblePlanError when a sample cannot be followed (attributes waypoint, t, reason,
/// partial), LimitsExceededError (an InfeasiblePlanError) with strict_limits=True,
/// InvalidInputError (a ValueError) for bad files or values, ValueError for
/// inconsistent arguments and TypeError for an options object of another method.
#[allow(clippy::too_many_arguments)] // the Python keyword signature
#[pyfunction]
#[pyo3(signature = (robot, method="nr", path=None, to=None, obstacles=None, seed=0, duration=None, dt=None,
    start_joints=None, derivatives="exact", *, bezier_order=None, solver=None, faithful=false, options=None,
    gravity=None, friction=0.0, strict_limits=false, max_samples=None, max_obstacles=None, max_control_points=None,
    timing="fixed", max_acceleration=None, velocity_scale=None, acceleration_scale=None, effort_scale=None,
    effort_limits=None, grid_points=None, max_jerk=None, **unknown))]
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
    bezier_order: Option<usize>,
    solver: Option<&str>,
    faithful: bool,
    options: Option<&Bound<'_, PyAny>>,
    gravity: Option<&Bound<'_, PyAny>>,
    friction: f64,
    strict_limits: bool,
    max_samples: Option<usize>,
    max_obstacles: Option<usize>,
    max_control_points: Option<usize>,
    timing: &str,
    max_acceleration: Option<&Bound<'_, PyAny>>,
    velocity_scale: Option<f64>,
    acceleration_scale: Option<f64>,
    effort_scale: Option<f64>,
    effort_limits: Option<bool>,
    grid_points: Option<usize>,
    max_jerk: Option<f64>,
    unknown: Option<&Bound<'_, PyDict>>,
) -> PyResult<Plan> {
    guard(|| {
        keywords::reject(py, "plan", unknown, keywords::PLAN)?;
        let retiming = retiming::RetimeKeywords {
            max_acceleration,
            velocity_scale,
            acceleration_scale,
            effort_scale,
            effort_limits,
            grid_points,
            max_jerk,
        };
        let timing = planner::Timing::from_choice(timing, &retiming.choice()?).map_err(value_error)?;
        let rates = Rates::from_choice(derivatives, bezier_order).map_err(value_error)?;
        let method = method_from(method, faithful, solver, options)?;
        let r = robot.get();
        let args = TaskArgs { path: &path, to: &to, duration, dt, start_joints };
        let task = args
            .task(py, &r.robot.model)?
            .ok_or_else(|| PyValueError::new_err("no task: give to=(x, y, z[, roll, pitch, yaw]) or path=FILE"))?;
        let scene = read_scene(py, &obstacles)?;
        if scene.is_some() && !method.avoids_obstacles() {
            let msg = std::ffi::CString::new(format!(
                "plan(method='{}') does not avoid obstacles: the scene is kept with the plan and its clearance \
                 reported (use method='si-poe')",
                method.name()
            ))
            .map_err(|e| errors::internal(e.to_string()))?;
            PyErr::warn(py, py.get_type::<PyUserWarning>().as_any(), &msg, 1)?;
        }
        let gravity = match gravity {
            Some(g) if !g.is_none() => Vector3::from_row_slice(array(g, "gravity")?.expect(&[3])?.slice()),
            _ => Environment::default().gravity,
        };
        let mut request = PlanRequest::new(task, method).with_rates(rates).with_seed(seed);
        request.scene = scene;
        request.environment = Environment { gravity, friction, ..Environment::default() };
        request.limits = limits(max_samples, max_obstacles, max_control_points);
        request.strict_limits = strict_limits;
        request.timing = timing;
        let timing_given = (request.timing != planner::Timing::Fixed).then(|| request.timing.as_str());
        let mut given: Vec<(&str, Py<PyAny>)> = vec![
            ("method", request.method.name().into_pyobject(py)?.into_any().unbind()),
            ("path", path.as_ref().map(|p| p.display().to_string()).into_pyobject(py)?.into_any().unbind()),
            ("to", to.clone().into_pyobject(py)?.into_any().unbind()),
            ("obstacles", obstacles.as_ref().map(|p| p.display().to_string()).into_pyobject(py)?.into_any().unbind()),
            ("seed", seed.into_pyobject(py)?.into_any().unbind()),
            ("duration", duration.into_pyobject(py)?.into_any().unbind()),
            ("dt", dt.into_pyobject(py)?.into_any().unbind()),
            ("start_joints", start_joints.map_or(py.None(), |s| s.clone().unbind())),
            ("derivatives", derivatives.into_pyobject(py)?.into_any().unbind()),
            ("bezier_order", bezier_order.into_pyobject(py)?.into_any().unbind()),
            ("solver", solver.into_pyobject(py)?.into_any().unbind()),
            ("faithful", (if faithful { Some(true) } else { None }).into_pyobject(py)?.into_any().unbind()),
            ("strict_limits", (if strict_limits { Some(true) } else { None }).into_pyobject(py)?.into_any().unbind()),
            ("max_samples", max_samples.into_pyobject(py)?.into_any().unbind()),
            ("max_obstacles", max_obstacles.into_pyobject(py)?.into_any().unbind()),
            ("max_control_points", max_control_points.into_pyobject(py)?.into_any().unbind()),
            ("timing", timing_given.into_pyobject(py)?.into_any().unbind()),
        ];
        given.extend(retiming.recorded(py)?);
        let given = recorded(py, &given)?;
        let planned = py.detach(|| planner::plan(&r.robot, &request)).map_err(|e| plan_error(py, e))?;
        let document = serde_json::to_value(&request).unwrap_or(Value::Null);
        let seed = request.method.is_stochastic().then_some(seed);
        Ok(Plan::from_planned(planned, robot.clone().unbind(), given, document, seed, request.scene))
    })
}

/// Simulates the arm (poe_ik::planner::simulate, the pipeline of `poe simulate`: same
/// arguments, same keys): the plant is the robot's forward dynamics (gravity −9.81 m/s² along z,
/// viscous friction `friction`, default 0 for "ctc" and 0.05 for "none"), integrated by RK4 with
/// `substeps` steps per control period, the torque held over each control period. "ctc" runs
/// every `control_period` seconds (default 0.001, the Sawyer's 1 kHz; `poe simulate
/// --control-period`), ⌈dt / control_period⌉ times per sample period, following the quintic
/// Hermite curve through the samples' θ, θ̇, θ̈ between them; 0: once per sample, the torque held
/// over it (the thesis's sample-and-hold). The metrics' "control_period_s" and "control_steps"
/// say what ran.
///
/// controller "ctc": computed torque (Eq. 3.22–3.23, k_p = 50, k_i = 20, k_d = 10) tracking the
/// NR plan of the task (`to` or `path` as in `plan()`, `derivatives`/`bezier_order` its rates);
/// `uncertainty` scales the controller model's relative link frames and gravity by up to
/// ±uncertainty (seeded by `seed`), composed as `uncertainty_model` says ("per-link": each CG
/// frame from its parent's true one; "chained": down the chain as Modern Robotics' Mlist, the
/// errors accumulating towards the tool; `poe simulate --uncertainty-model`). `integral_start`
/// "settled" starts the PID's integral where a controller holding the start posture has
/// integrated to (zero with an exact model), "zero" at zero (`--integral-start`). controller
/// "none": zero torque from the task's start (or from `start_joints` at rest over `duration`/`dt`
/// without a task, §3.1.2).
///
/// saturate=True (ctc only; with "none" a ValueError): saturated actuators, the commanded torque
/// clipped per joint to ± its effort limit [N·m or N] before the plant integrates it (`poe
/// simulate --saturate`); the metrics' "max_torque" and the Plan's τ are then the applied torque,
/// "max_commanded_torque" the torque before clipping, "saturated_samples" and "saturated_joints"
/// (1-based) where it was clipped. strict_limits=True refuses a reference plan that leaves the
/// joint limits (LimitsExceededError, nothing simulated); without it the metrics'
/// "reference_first_limit_violation" says where.
///
/// Returns the simulated motion as a `Plan` (method "simulate-ctc" or "simulate-none": the
/// plant's θ, θ̇, θ̈ and the applied τ; `reference` is the NR plan) whose `metrics` are the keys
/// of `poe simulate --json` without "obstacles" and "outputs". Raises InfeasiblePlanError when
/// the reference cannot be planned or the simulation diverges, LimitsExceededError (an
/// InfeasiblePlanError) with strict_limits=True, InvalidInputError for bad values
/// and ValueError for inconsistent arguments.
#[allow(clippy::too_many_arguments)] // the Python keyword signature
#[pyfunction]
#[pyo3(signature = (robot, controller, path=None, to=None, duration=None, dt=None, start_joints=None,
    derivatives="exact", *, bezier_order=None, uncertainty=0.0, seed=1, uncertainty_model="per-link",
    integral_start="settled", friction=None, substeps=2, control_period=None, saturate=false, strict_limits=false,
    max_samples=None, max_control_points=None, **unknown))]
pub fn simulate(
    py: Python<'_>,
    robot: Bound<'_, Robot>,
    controller: &str,
    path: Option<PathBuf>,
    to: Option<Vec<f64>>,
    duration: Option<f64>,
    dt: Option<f64>,
    start_joints: Option<&Bound<'_, PyAny>>,
    derivatives: &str,
    bezier_order: Option<usize>,
    uncertainty: f64,
    seed: u64,
    uncertainty_model: &str,
    integral_start: &str,
    friction: Option<f64>,
    substeps: usize,
    control_period: Option<f64>,
    saturate: bool,
    strict_limits: bool,
    max_samples: Option<usize>,
    max_control_points: Option<usize>,
    unknown: Option<&Bound<'_, PyDict>>,
) -> PyResult<Plan> {
    guard(|| {
        keywords::reject(py, "simulate", unknown, keywords::SIMULATE)?;
        let controller = match controller {
            "ctc" => planner::Controller::Ctc,
            "none" => planner::Controller::None,
            c => return Err(PyValueError::new_err(format!("controller: expected 'ctc' or 'none', got {c:?}"))),
        };
        let rates = Rates::from_choice(derivatives, bezier_order).map_err(value_error)?;
        let uncertainty_model = UncertaintyModel::from_name(uncertainty_model).ok_or_else(|| {
            PyValueError::new_err(format!(
                "uncertainty_model: expected 'per-link' or 'chained', got {uncertainty_model:?}"
            ))
        })?;
        let integral_start = IntegralStart::from_name(integral_start).ok_or_else(|| {
            PyValueError::new_err(format!("integral_start: expected 'settled' or 'zero', got {integral_start:?}"))
        })?;
        let r = robot.get();
        let args = TaskArgs { path: &path, to: &to, duration, dt, start_joints };
        let reference = match (args.task(py, &r.robot.model)?, controller) {
            (Some(task), _) => SimReference::Task { task },
            (None, planner::Controller::Ctc) => {
                return Err(PyValueError::new_err("controller 'ctc' tracks a task: give to= or path="));
            }
            (None, planner::Controller::None) => {
                SimReference::Hold { start_joints: args.start_joints(r.robot.dof())?, times: args.times()? }
            }
        };
        let mut request = SimRequest::new(controller, reference);
        request.rates = rates;
        request.uncertainty = uncertainty;
        request.seed = seed;
        request.uncertainty_model = uncertainty_model;
        request.integral_start = integral_start;
        request.friction = friction;
        request.substeps = substeps;
        request.control_period =
            planner::control_period_choice(request.controller, control_period).map_err(value_error)?;
        request.saturate = saturate;
        request.strict_limits = strict_limits;
        request.limits = limits(max_samples, None, max_control_points);
        let sim = py.detach(|| planner::simulate(&r.robot, &request)).map_err(|e| match e {
            SimError::Request(e) => errors::invalid_input(e.to_string()),
            SimError::Reference(e) => plan_error(py, planner::PlanError::Finish(e)),
            SimError::LimitsExceeded { violation, plan } => {
                failures::limits_exceeded(py, "reference plan", &violation, &plan)
            }
            e @ SimError::Diverged(_) => errors::new(
                errors::Kind::InfeasiblePlan,
                format!("{e} (the integration blew up; try a smaller dt or more substeps)"),
            ),
            e => errors::new(errors::Kind::Poe, e.to_string()),
        })?;
        let reference = match sim.reference {
            Some(f) => Some(Py::new(
                py,
                Plan {
                    metrics: serde_json::to_value(&f.plan.metrics)
                        .ok()
                        .and_then(|v| v.as_object().cloned())
                        .unwrap_or_default(),
                    mcap_metrics: serde_json::Map::new(),
                    plan: f.plan,
                    robot: robot.clone().unbind(),
                    scene: None,
                    options: Value::Null,
                    request: Value::Null,
                    seed: None,
                    clearance: None,
                    reference: None,
                },
            )?),
            None => None,
        };
        let metrics = sim.metrics.to_json();
        Ok(Plan {
            mcap_metrics: metrics.clone(),
            metrics,
            plan: sim.plan,
            robot: robot.clone().unbind(),
            scene: None,
            options: Value::Null,
            request: serde_json::to_value(&request).unwrap_or(Value::Null),
            seed: (controller == planner::Controller::Ctc && uncertainty > 0.0).then_some(seed),
            clearance: None,
            reference,
        })
    })
}

/// The size limits: the given ones, the library's defaults for the others.
fn limits(max_samples: Option<usize>, max_obstacles: Option<usize>, max_control_points: Option<usize>) -> Limits {
    let d = Limits::default();
    Limits {
        max_samples: max_samples.unwrap_or(d.max_samples),
        max_obstacles: max_obstacles.unwrap_or(d.max_obstacles),
        max_control_points: max_control_points.unwrap_or(d.max_control_points),
    }
}

/// Sets the largest input file read from now on (URDF, path and obstacle TOML), in MiB, for the
/// whole process: the CLI's --max-input-mib. The default is 64 MiB; a longer file raises
/// InvalidInputError naming the limit.
#[pyfunction]
pub fn set_max_input_mib(mib: u64) -> PyResult<()> {
    if !(1..=1 << 20).contains(&mib) {
        return Err(PyValueError::new_err(format!("max_input_mib: must be in 1..=1048576, got {mib}")));
    }
    poe_io::input::set_input_cap(mib << 20);
    Ok(())
}
