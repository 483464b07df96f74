//! The exceptions `plan()` raises: each planner's error as the typed exception of
//! [`crate::errors`], with the waypoint, time, reason and partial trajectory as attributes.

use crate::convert::{from_vec, vec1};
use crate::errors::{self, Kind};
use poe_ik::ik::tracking::TrackingError;
use poe_ik::path::joint::JointTrajectory;
use poe_ik::plan::PlanError;
use poe_ik::planners::csa::CsaPlanError;
use poe_ik::planners::dqn_ik::DqnIkError;
use poe_ik::planners::si_poe::SiPoeError;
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

pub(super) fn infeasible(
    py: Python<'_>,
    msg: String,
    waypoint: usize,
    t: f64,
    reason: &str,
    partial: &JointTrajectory,
) -> PyErr {
    let err = errors::new(Kind::InfeasiblePlan, msg);
    let attrs: Vec<(&str, Py<PyAny>)> = vec![
        ("waypoint", waypoint.into_pyobject(py).map(|x| x.into_any().unbind()).unwrap_or(py.None())),
        ("t", t.into_pyobject(py).map(|x| x.into_any().unbind()).unwrap_or(py.None())),
        ("reason", reason.into_pyobject(py).map(|x| x.into_any().unbind()).unwrap_or(py.None())),
        ("partial", partial_dict(py, partial).map(|x| x.into_any().unbind()).unwrap_or(py.None())),
    ];
    errors::with_attrs(err, &attrs)
}

pub(super) fn tracking_error(py: Python<'_>, e: TrackingError) -> PyErr {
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

pub(super) fn si_poe_error(py: Python<'_>, e: SiPoeError) -> PyErr {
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

/// A CSA failure: a path or option the fit cannot take is bad input; the NR tail as plan_error.
pub(super) fn csa_error(py: Python<'_>, e: CsaPlanError) -> PyErr {
    match e {
        CsaPlanError::NotBezier(_) => {
            errors::invalid_input(format!("plan(method='csa'): {e} (give path= a path file with a [bezier] section)"))
        }
        CsaPlanError::Csa(e) => errors::invalid_input(format!("plan(method='csa'): {e}")),
        CsaPlanError::Plan(e) => plan_error(py, e),
    }
}

/// A DQN-IK failure: options, learner and input errors are bad input; a waypoint not reached
/// within the action budget is InfeasiblePlanError (reason "not_converged") with the waypoints
/// solved before it.
pub(super) fn dqn_error(py: Python<'_>, e: DqnIkError) -> PyErr {
    match &e {
        DqnIkError::Options(_) | DqnIkError::Learner(_) | DqnIkError::Input(_) => {
            errors::invalid_input(format!("plan(method='dqn'): {e}"))
        }
        DqnIkError::NotConverged { waypoint, t, partial, .. } => infeasible(
            py,
            format!("planning failed (DQN-IK): {e}"),
            *waypoint,
            *t,
            "not_converged",
            &partial.trajectory,
        ),
    }
}

/// A poe_ik::plan failure as the Python exception `plan()` documents.
pub(super) fn plan_error(py: Python<'_>, e: PlanError) -> PyErr {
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
