//! The exception hierarchy and the mapping of every Rust error to it, in one place.
//!
//! ```text
//! PoeError(Exception)
//! ├── InvalidModelError                  a chain poe cannot represent or that fails validation
//! ├── NotConvergedError                  IK missed its tolerances: .joints, .residual, .iterations
//! ├── InfeasiblePlanError                planning stopped at a sample: .waypoint, .t, .reason, .partial
//! │   └── LimitsExceededError            strict_limits=True refused a plan outside the joint limits:
//! │                                      .sample, .joint, .joint_name, .quantity, .value, .limit, .unit
//! └── InvalidInputError(PoeError, ValueError)   bad files and bad values (NaN, not in SE(3), …)
//! ```
//! Shapes and dtypes raise the builtin `ValueError` / `TypeError`. A Rust panic is caught at the
//! boundary ([`guard`]) and raised as `PoeError` ("internal error"), never as `PanicException`.
//!
//! The classes are made with `type(name, bases, namespace)` at import, because
//! `InvalidInputError` has two bases, which `create_exception!` cannot express.

use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use std::panic::{AssertUnwindSafe, catch_unwind};

struct Classes {
    poe: Py<PyType>,
    invalid_model: Py<PyType>,
    not_converged: Py<PyType>,
    infeasible_plan: Py<PyType>,
    limits_exceeded: Py<PyType>,
    invalid_input: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

const POE_DOC: &str = "Base class of every error poe raises itself.";
const INVALID_MODEL_DOC: &str = "The chain cannot be represented or fails validation: a screw axis that is not a unit \
axis, a pitched (screw) joint, a pose outside SE(3), a non-positive-definite inertia, too many joints, or a \
singular mass matrix.";
const NOT_CONVERGED_DOC: &str = "Inverse kinematics missed its tolerances.\n\nAttributes:\n    joints: the best \
joint vector found, shape (n,).\n    residual: (error_omega, error_v), its rotation error [rad] and position error \
[m].\n    iterations: Newton steps taken over all attempts.\n    result: the best iterate as an IkResult.";
const INFEASIBLE_PLAN_DOC: &str = "Planning stopped at a sample (IK failure, configuration jump, singular \
Jacobian, non-finite rates, or a planner that could not reach it).\n\nAttributes:\n    waypoint: index of the failing sample.\n    t: its time [s].\n    \
reason: 'ik', 'jump', 'singular' or 'non_finite' (NR); 'waypoint_in_obstacle', 'out_of_reach', \
'no_collision_free_posture', 'velocity_limit' or 'swept_collision' (SI-PoE); 'not_converged' (DQN-IK: the \
waypoint was not reached within its action budget); 'limits_exceeded' (strict_limits=True: LimitsExceededError).\n    partial: the samples solved before it, a dict with 't' (k,), \
'q', 'qd', 'qdd' (k, n).";
const LIMITS_EXCEEDED_DOC: &str = "strict_limits=True refused a plan (or a simulation's reference plan) that \
leaves the robot's joint limits: a position outside [lower, upper], |θ̇| above the velocity limit or |τ| above the \
effort limit. Its attributes are the first such sample, as the metrics' 'first_limit_violation' of the same plan \
without strict_limits.\n\nAttributes:\n    sample: the sample (0-based; also .waypoint).\n    t: its time [s].\n    \
joint: the joint, 1-based.\n    joint_name: its name.\n    quantity: 'position', 'velocity' or 'effort'.\n    \
value: θ_i (signed), |θ̇_i| or |τ_i| at that sample.\n    limit: the limit exceeded (the position limit passed, \
or the velocity or effort limit).\n    unit: the unit of value and limit ('rad', 'rad/s', 'N·m'; 'm', 'm/s', 'N' \
for a prismatic joint).\n    reason: 'limits_exceeded'.\n    partial: the whole refused plan, a dict with 't', \
'q', 'qd', 'qdd'.";
const INVALID_INPUT_DOC: &str = "A bad file or a bad value: an unreadable or invalid URDF, path or obstacle file, \
NaN or infinity, a pose that is not in SE(3), inconsistent options. Also a ValueError.";

fn make(
    py: Python<'_>,
    name: &str,
    bases: Vec<Bound<'_, PyType>>,
    doc: &str,
    attrs: &[(&str, Py<PyAny>)],
) -> PyResult<Py<PyType>> {
    let ns = PyDict::new(py);
    ns.set_item("__module__", "poe_py._poe")?;
    ns.set_item("__doc__", doc)?;
    for (k, v) in attrs {
        ns.set_item(*k, v)?;
    }
    let ty = py.import("builtins")?.getattr("type")?;
    let cls = ty.call1((name, PyTuple::new(py, bases)?, ns))?;
    Ok(cls.cast_into::<PyType>()?.unbind())
}

/// Creates the classes and adds them to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = CLASSES.get_or_try_init(py, || -> PyResult<Classes> {
        let exc = py.get_type::<PyException>();
        let poe = make(py, "PoeError", vec![exc], POE_DOC, &[])?;
        let base = || poe.bind(py).clone();
        let none = || py.None();
        let int0 = || 0i64.into_pyobject(py).map(|x| x.into_any().unbind());
        let float0 = || 0.0f64.into_pyobject(py).map(|x| x.into_any().unbind());
        let empty = || "".into_pyobject(py).map(|x| x.into_any().unbind());
        let infeasible_plan = make(
            py,
            "InfeasiblePlanError",
            vec![base()],
            INFEASIBLE_PLAN_DOC,
            &[("waypoint", int0()?), ("t", float0()?), ("reason", empty()?), ("partial", none())],
        )?;
        let limits_exceeded = make(
            py,
            "LimitsExceededError",
            vec![infeasible_plan.bind(py).clone()],
            LIMITS_EXCEEDED_DOC,
            &[
                ("sample", int0()?),
                ("joint", int0()?),
                ("joint_name", empty()?),
                ("quantity", empty()?),
                ("value", float0()?),
                ("limit", float0()?),
                ("unit", empty()?),
            ],
        )?;
        Ok(Classes {
            invalid_model: make(py, "InvalidModelError", vec![base()], INVALID_MODEL_DOC, &[])?,
            not_converged: make(
                py,
                "NotConvergedError",
                vec![base()],
                NOT_CONVERGED_DOC,
                &[
                    ("joints", none()),
                    ("residual", none()),
                    ("iterations", 0i64.into_pyobject(py)?.into_any().unbind()),
                    ("result", none()),
                ],
            )?,
            infeasible_plan,
            limits_exceeded,
            invalid_input: make(
                py,
                "InvalidInputError",
                vec![base(), py.get_type::<PyValueError>()],
                INVALID_INPUT_DOC,
                &[],
            )?,
            poe,
        })
    })?;
    m.add("PoeError", c.poe.bind(py))?;
    m.add("InvalidModelError", c.invalid_model.bind(py))?;
    m.add("NotConvergedError", c.not_converged.bind(py))?;
    m.add("InfeasiblePlanError", c.infeasible_plan.bind(py))?;
    m.add("LimitsExceededError", c.limits_exceeded.bind(py))?;
    m.add("InvalidInputError", c.invalid_input.bind(py))?;
    Ok(())
}

#[derive(Clone, Copy)]
pub enum Kind {
    Poe,
    InvalidModel,
    NotConverged,
    InfeasiblePlan,
    LimitsExceeded,
    InvalidInput,
}

/// An exception of `kind` with message `msg`.
pub fn new(kind: Kind, msg: String) -> PyErr {
    Python::attach(|py| match CLASSES.get(py) {
        Some(c) => {
            let ty = match kind {
                Kind::Poe => &c.poe,
                Kind::InvalidModel => &c.invalid_model,
                Kind::NotConverged => &c.not_converged,
                Kind::InfeasiblePlan => &c.infeasible_plan,
                Kind::LimitsExceeded => &c.limits_exceeded,
                Kind::InvalidInput => &c.invalid_input,
            };
            PyErr::from_type(ty.bind(py).clone(), msg)
        }
        None => PyException::new_err(msg),
    })
}

/// The same error with attributes set on its instance.
pub fn with_attrs(err: PyErr, attrs: &[(&str, Py<PyAny>)]) -> PyErr {
    Python::attach(|py| {
        let v = err.value(py);
        for (k, x) in attrs {
            let _ = v.setattr(*k, x);
        }
    });
    err
}

pub fn invalid_input(msg: String) -> PyErr {
    new(Kind::InvalidInput, msg)
}

pub fn invalid_model(msg: String) -> PyErr {
    new(Kind::InvalidModel, msg)
}

/// The same message as an InvalidModelError (a pose or value that is bad as part of a model).
pub fn as_invalid_model(e: PyErr) -> PyErr {
    let msg = Python::attach(|py| e.value(py).to_string());
    invalid_model(msg)
}

pub fn internal(msg: String) -> PyErr {
    new(Kind::Poe, format!("internal error in poe (a bug; please report it): {msg}"))
}

/// poe-core errors: a size mismatch is a shape error (ValueError), NaN/∞ in or out a bad value
/// (InvalidInputError: a result that overflows float64 comes from too large inputs),
/// everything else comes from model validation (InvalidModelError).
pub fn core(e: &poe_core::Error) -> PyErr {
    core_with_context(e, "")
}

pub fn core_with_context(e: &poe_core::Error, context: &str) -> PyErr {
    let msg = if context.is_empty() { e.to_string() } else { format!("{context}: {e}") };
    match e {
        poe_core::Error::SizeMismatch { .. } => PyValueError::new_err(msg),
        poe_core::Error::NonFinite { .. } | poe_core::Error::NonFiniteResult { .. } => invalid_input(msg),
        _ => invalid_model(msg),
    }
}

/// URDF errors: the model failing validation is InvalidModelError, a joint type poe cannot
/// represent too; everything else about the file is InvalidInputError.
pub fn urdf(e: &poe_io::urdf::UrdfError) -> PyErr {
    use poe_io::urdf::UrdfError as U;
    match e {
        U::Model { .. } | U::UnsupportedJoint { .. } | U::DofOutOfRange { .. } => invalid_model(e.to_string()),
        _ => invalid_input(e.to_string()),
    }
}

/// Runs `f`, turning a Rust panic into `PoeError` instead of pyo3's `PanicException`.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a Rust panic".to_string());
            Err(internal(msg))
        }
    }
}
