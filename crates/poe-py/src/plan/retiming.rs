//! The retiming keywords of `plan(timing="optimal", ...)` and `retime()` (issue #18): they
//! become the library's `RetimeChoice`, which checks them as for `poe plan --timing optimal` and
//! `poe retime`; `retime()` builds the `RetimeRequest` that `poe retime` builds from its CSV.

use super::failures::plan_error;
use super::{Plan, keywords, limits, recorded};
use crate::convert::array;
use crate::errors::guard;
use crate::robot::Robot;
use nalgebra::Vector3;
use poe_core::Environment;
use poe_ik::planner::{self, RetimeChoice, RetimeRequest};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;

/// The retiming keywords as given (`None`: the default).
pub struct RetimeKeywords<'a, 'py> {
    pub max_acceleration: Option<&'a Bound<'py, PyAny>>,
    pub velocity_scale: Option<f64>,
    pub acceleration_scale: Option<f64>,
    pub effort_scale: Option<f64>,
    pub effort_limits: Option<bool>,
    pub grid_points: Option<usize>,
    pub max_jerk: Option<f64>,
}

impl RetimeKeywords<'_, '_> {
    /// The library's choice; `max_acceleration` is a float or a sequence of floats.
    pub fn choice(&self) -> PyResult<RetimeChoice> {
        let max_acceleration = match self.max_acceleration.filter(|a| !a.is_none()) {
            None => None,
            Some(a) => match a.extract::<f64>() {
                Ok(x) => Some(vec![x]),
                Err(_) => {
                    let v = array(a, "max_acceleration")?;
                    if v.ndim() != 1 {
                        return Err(v.shape_error("() or (n,)"));
                    }
                    Some(v.slice().to_vec())
                }
            },
        };
        Ok(RetimeChoice {
            max_acceleration,
            velocity_scale: self.velocity_scale,
            acceleration_scale: self.acceleration_scale,
            effort_scale: self.effort_scale,
            effort_limits: self.effort_limits,
            grid_points: self.grid_points,
            max_jerk: self.max_jerk,
        })
    }

    /// The keywords given, for the record of the arguments.
    pub fn recorded(&self, py: Python<'_>) -> PyResult<Vec<(&'static str, Py<PyAny>)>> {
        Ok(vec![
            ("max_acceleration", self.max_acceleration.map_or(py.None(), |a| a.clone().unbind())),
            ("velocity_scale", self.velocity_scale.into_pyobject(py)?.into_any().unbind()),
            ("acceleration_scale", self.acceleration_scale.into_pyobject(py)?.into_any().unbind()),
            ("effort_scale", self.effort_scale.into_pyobject(py)?.into_any().unbind()),
            ("effort_limits", self.effort_limits.into_pyobject(py)?.into_any().unbind()),
            ("grid_points", self.grid_points.into_pyobject(py)?.into_any().unbind()),
            ("max_jerk", self.max_jerk.into_pyobject(py)?.into_any().unbind()),
        ])
    }
}

/// Retimes a joint path as fast as the robot's limits allow (poe_ik::planner::retime, the
/// pipeline of `poe retime`: same arguments, same result).
///
/// `q_path` (N, n), N ≥ 2: the waypoints, in joint order [rad or m]; `times` (N,), increasing,
/// optional: only for messages and "input_duration_s" (the path is placed by chord length). The
/// waypoints become a chord-length cubic spline θ(s); TOPP-RA over `grid_points` (default 201)
/// finds the time-optimal s(t) under the model's velocity limits × `velocity_scale`,
/// `max_acceleration` (a float for every joint or one per joint; default 10 rad/s²) ×
/// `acceleration_scale`, and the model's effort limits × `effort_scale` (τ from RNEA along the
/// path with `gravity`; effort_limits=False drops them). The jerk stage then box-smooths s(t)
/// (the smallest window meeting `max_jerk` [rad/s³], else 5 % of the optimal duration),
/// stretches it until every limit holds at every sample, and states the slowdown. The motion
/// starts and ends at rest.
///
/// Returns a `Plan` (method "retime"; `metrics["timing"]` "optimal", `metrics["retiming"]` as
/// `poe retime --json`). Raises InfeasiblePlanError (reason "retime_infeasible", with `s`, `t`,
/// `joint`, `joint_name`, `quantity`) when a limit cannot be met, LimitsExceededError with
/// strict_limits=True (a waypoint outside its position limits), InvalidInputError (a ValueError)
/// for bad values and ValueError for arrays of the wrong shape.
#[allow(clippy::too_many_arguments)] // the Python keyword signature
#[pyfunction]
#[pyo3(signature = (robot, q_path, times=None, *, max_acceleration=None, velocity_scale=None,
    acceleration_scale=None, effort_scale=None, effort_limits=None, grid_points=None, max_jerk=None, gravity=None,
    friction=0.0, strict_limits=false, max_samples=None, **unknown))]
pub fn retime(
    py: Python<'_>,
    robot: Bound<'_, Robot>,
    q_path: &Bound<'_, PyAny>,
    times: Option<&Bound<'_, PyAny>>,
    max_acceleration: Option<&Bound<'_, PyAny>>,
    velocity_scale: Option<f64>,
    acceleration_scale: Option<f64>,
    effort_scale: Option<f64>,
    effort_limits: Option<bool>,
    grid_points: Option<usize>,
    max_jerk: Option<f64>,
    gravity: Option<&Bound<'_, PyAny>>,
    friction: f64,
    strict_limits: bool,
    max_samples: Option<usize>,
    unknown: Option<&Bound<'_, PyDict>>,
) -> PyResult<Plan> {
    guard(|| {
        keywords::reject(py, "retime", unknown, keywords::RETIME)?;
        let r = robot.get();
        let n = r.robot.dof();
        let q = array(q_path, "q_path")?;
        if q.ndim() != 2 || q.shape()[1] != n {
            return Err(q.shape_error(&format!("(N, {n})")));
        }
        let times = match times.filter(|t| !t.is_none()) {
            None => None,
            Some(t) => {
                let t = array(t, "times")?;
                if t.shape() != [q.shape()[0]] {
                    return Err(t.shape_error(&format!("({},)", q.shape()[0])));
                }
                Some(t.slice().to_vec())
            }
        };
        let kw = RetimeKeywords {
            max_acceleration,
            velocity_scale,
            acceleration_scale,
            effort_scale,
            effort_limits,
            grid_points,
            max_jerk,
        };
        let mut request = RetimeRequest::new(q.slice().to_vec(), times);
        request.options = kw.choice()?.options();
        let gravity = match gravity {
            Some(g) if !g.is_none() => Vector3::from_row_slice(array(g, "gravity")?.expect(&[3])?.slice()),
            _ => Environment::default().gravity,
        };
        request.environment = Environment { gravity, friction, ..Environment::default() };
        request.strict_limits = strict_limits;
        request.limits = limits(max_samples, None, None);
        let mut given = kw.recorded(py)?;
        given.push((
            "strict_limits",
            (if strict_limits { Some(true) } else { None }).into_pyobject(py)?.into_any().unbind(),
        ));
        given.push(("max_samples", max_samples.into_pyobject(py)?.into_any().unbind()));
        let given = recorded(py, &given)?;
        let planned = py.detach(|| planner::retime(&r.robot, &request)).map_err(|e| plan_error(py, e))?;
        let document = serde_json::to_value(&request).unwrap_or(Value::Null);
        Ok(Plan::from_planned(planned, robot.clone().unbind(), given, document, None, None))
    })
}
