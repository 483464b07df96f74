//! The exceptions `plan()` raises: each planner's error as the typed exception of
//! [`crate::errors`], with the waypoint, time, reason and partial trajectory as attributes; a
//! `strict_limits=True` refusal as LimitsExceededError with the violation's fields.

use crate::convert::{from_vec, vec1};
use crate::errors::{self, Kind};
use poe_ik::ik::tracking::TrackingError;
use poe_ik::path::joint::JointTrajectory;
use poe_ik::plan::{FinishError, Plan};
use poe_ik::planner::{LimitViolation, PlanError, RetimeError};
use poe_ik::planners::csa::CsaPlanError;
use pyo3::BoundObject;
use pyo3::prelude::*;
use pyo3::types::PyDict;
pub(super) fn partial_dict<'py>(py: Python<'py>, t: &JointTrajectory) -> PyResult<Bound<'py, PyDict>> {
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

fn obj<'py, T: IntoPyObject<'py>>(py: Python<'py>, x: T) -> Py<PyAny> {
    x.into_pyobject(py).map(|x| x.into_any().unbind()).unwrap_or(py.None())
}

/// `strict_limits=True` refusing the `what` ("plan" or "reference plan"): LimitsExceededError (an
/// InfeasiblePlanError) whose message names the violation as the CLI's `--strict-limits` does, with
/// its fields as attributes, `waypoint` = `sample`, `reason` "limits_exceeded" and `partial` the
/// whole refused plan.
pub fn limits_exceeded(py: Python<'_>, what: &str, v: &LimitViolation, plan: &Plan) -> PyErr {
    let err = errors::new(Kind::LimitsExceeded, format!("strict_limits=True: the {what} is not executable as is: {v}"));
    let partial = partial_dict(py, &plan.trajectory).map(|x| x.into_any().unbind()).unwrap_or(py.None());
    let attrs: Vec<(&str, Py<PyAny>)> = vec![
        ("waypoint", obj(py, v.sample)),
        ("sample", obj(py, v.sample)),
        ("t", obj(py, v.t)),
        ("reason", obj(py, "limits_exceeded")),
        ("partial", partial),
        ("joint", obj(py, v.joint)),
        ("joint_name", obj(py, v.joint_name.as_str())),
        ("quantity", obj(py, v.quantity.as_str())),
        ("value", obj(py, v.value)),
        ("limit", obj(py, v.limit)),
        ("unit", obj(py, v.unit)),
    ];
    errors::with_attrs(err, &attrs)
}

/// A planner failure as the exception `plan()` documents: InfeasiblePlanError with the waypoint,
/// time, reason and partial trajectory when it failed at a sample; InvalidInputError (a
/// ValueError) for bad input; the poe-core error for a model that refused the plan.
pub fn plan_error(py: Python<'_>, e: PlanError) -> PyErr {
    match &e {
        PlanError::Finish(FinishError::Tracking(TrackingError::Input(c)))
        | PlanError::Csa(CsaPlanError::Plan(FinishError::Tracking(TrackingError::Input(c)))) => {
            return errors::core_with_context(c, "start_joints");
        }
        PlanError::Finish(FinishError::Evaluate(c)) | PlanError::Csa(CsaPlanError::Plan(FinishError::Evaluate(c))) => {
            return errors::core(c);
        }
        PlanError::Finish(FinishError::Bezier { order, source })
        | PlanError::Csa(CsaPlanError::Plan(FinishError::Bezier { order, source })) => {
            return errors::invalid_input(format!("bezier_order {order}: {source}"));
        }
        PlanError::LimitsExceeded { violation, plan } => return limits_exceeded(py, "plan", violation, plan),
        PlanError::Retime(RetimeError::Infeasible { s, t, joint, joint_name, quantity, .. }) => {
            let err = errors::new(Kind::InfeasiblePlan, format!("planning failed: {e}"));
            let attrs: Vec<(&str, Py<PyAny>)> = vec![
                ("reason", obj(py, "retime_infeasible")),
                ("s", obj(py, *s)),
                ("t", obj(py, *t)),
                ("joint", obj(py, *joint)),
                ("joint_name", obj(py, joint_name.as_str())),
                ("quantity", obj(py, quantity.to_string())),
                ("waypoint", py.None()),
                ("partial", py.None()),
            ];
            return errors::with_attrs(err, &attrs);
        }
        PlanError::Csa(CsaPlanError::NotBezier(_)) => {
            return errors::invalid_input(format!(
                "plan(method='csa'): {e} (give path= a path file with a [bezier] section)"
            ));
        }
        _ => {}
    }
    let method = match &e {
        PlanError::SiPoe(_) => " (SI-PoE)",
        PlanError::DqnIk(_) => " (DQN-IK)",
        _ => "",
    };
    if let Some((waypoint, t, reason, partial)) = e.at_sample() {
        return infeasible(py, format!("planning failed{method}: {e}"), waypoint, t, reason, partial);
    }
    if e.is_input() {
        return errors::invalid_input(e.to_string());
    }
    errors::new(Kind::InfeasiblePlan, format!("planning failed{method}: {e}"))
}
