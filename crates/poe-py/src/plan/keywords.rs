//! A misspelt keyword of `plan()` or `simulate()`: a TypeError that lists the valid keywords,
//! suggests the closest one, and says which options class takes it when it is a method option
//! (PyO3's own message names only the bad keyword).

use super::{CsaOptions, DqnIkOptions, NrOptions, SiPoeOptions};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The keywords of `plan()`, in signature order (the stub and the signature list the same).
pub const PLAN: &[&str] = &[
    "robot",
    "method",
    "path",
    "to",
    "obstacles",
    "seed",
    "duration",
    "dt",
    "start_joints",
    "derivatives",
    "bezier_order",
    "solver",
    "faithful",
    "options",
    "gravity",
    "friction",
    "strict_limits",
    "max_samples",
    "max_obstacles",
    "max_control_points",
    "timing",
    "max_acceleration",
    "velocity_scale",
    "acceleration_scale",
    "effort_scale",
    "effort_limits",
    "grid_points",
    "max_jerk",
];
/// The keywords of `retime()`, in signature order.
pub const RETIME: &[&str] = &[
    "robot",
    "q_path",
    "times",
    "max_acceleration",
    "velocity_scale",
    "acceleration_scale",
    "effort_scale",
    "effort_limits",
    "grid_points",
    "max_jerk",
    "gravity",
    "friction",
    "strict_limits",
    "max_samples",
];
/// The keywords of `simulate()`, in signature order.
pub const SIMULATE: &[&str] = &[
    "robot",
    "controller",
    "path",
    "to",
    "duration",
    "dt",
    "start_joints",
    "derivatives",
    "bezier_order",
    "uncertainty",
    "seed",
    "uncertainty_model",
    "integral_start",
    "friction",
    "substeps",
    "control_period",
    "saturate",
    "strict_limits",
    "max_samples",
    "max_control_points",
];

/// TypeError for the first keyword in `extra` (the `**` catch-all of `function`), if any.
pub fn reject(py: Python<'_>, function: &str, extra: Option<&Bound<'_, PyDict>>, valid: &[&str]) -> PyResult<()> {
    let Some((key, _)) = extra.and_then(|d| d.iter().next()) else { return Ok(()) };
    let key = key.str()?.to_string();
    let names: Vec<String> = valid.iter().map(|s| s.to_string()).collect();
    let mut msg = format!("{function}() got an unexpected keyword argument '{key}'");
    if let Some(c) = poe_io::urdf::closest(&key, &names) {
        msg.push_str(&format!(" (did you mean '{c}'?)"));
    }
    if function == "plan" {
        for (class, ty) in [
            ("NrOptions", py.get_type::<NrOptions>()),
            ("SiPoeOptions", py.get_type::<SiPoeOptions>()),
            ("CsaOptions", py.get_type::<CsaOptions>()),
            ("DqnIkOptions", py.get_type::<DqnIkOptions>()),
        ] {
            let options: Vec<String> = ty.call_method0("names")?.extract()?;
            if options.contains(&key) {
                msg.push_str(&format!("; '{key}' is an option of {class}: pass options={class}({key}=...)"));
                break;
            }
        }
    }
    msg.push_str(&format!("; valid keywords: {}", valid.join(", ")));
    Err(PyTypeError::new_err(msg))
}
