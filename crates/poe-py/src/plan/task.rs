//! The task keywords of `plan()` and `simulate()` (`to`, `path`, `duration`, `dt`,
//! `start_joints`) as a poe_ik `Task`, with the CLI's defaults (10 s, 0.01 s, θ = 0).

use crate::convert::array;
use crate::errors;
use poe_core::Model;
use poe_ik::path::task::Task;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;

/// t_f of a `to=` line when no duration is given [s] (as `poe plan`).
pub const DEFAULT_DURATION: f64 = 10.0;
/// Sample period of a `to=` line when no dt is given [s] (as `poe plan`).
pub const DEFAULT_DT: f64 = 0.01;

/// The task keywords.
pub struct TaskArgs<'a, 'py> {
    pub path: &'a Option<PathBuf>,
    pub to: &'a Option<Vec<f64>>,
    pub duration: Option<f64>,
    pub dt: Option<f64>,
    pub start_joints: Option<&'a Bound<'py, PyAny>>,
}

impl TaskArgs<'_, '_> {
    /// θ at t = 0: `start_joints` (checked to have n entries) or zeros.
    pub fn start_joints(&self, n: usize) -> PyResult<Vec<f64>> {
        match self.start_joints {
            None => Ok(vec![0.0; n]),
            Some(s) if s.is_none() => Ok(vec![0.0; n]),
            Some(s) => Ok(array(s, "start_joints")?.expect(&[n])?.slice().to_vec()),
        }
    }

    /// The task, or `None` when neither `to` nor `path` was given.
    ///
    /// # Errors
    /// ValueError for inconsistent keywords; InvalidInputError for a bad file or timing.
    /// The file is read with the GIL released (a FIFO's writer may be a Python thread).
    pub fn task(&self, py: Python<'_>, model: &Model) -> PyResult<Option<Task>> {
        match (self.path, self.to) {
            (Some(_), Some(_)) => Err(PyValueError::new_err("give either path or to, not both")),
            (None, None) => Ok(None),
            (Some(p), None) => {
                if self.duration.is_some() || self.dt.is_some() || self.start_joints.is_some() {
                    return Err(PyValueError::new_err(
                        "with path=, the path file gives duration, dt and start_joints: do not pass them",
                    ));
                }
                Ok(Some(py.detach(|| poe_io::task::read(p, model)).map_err(|e| errors::invalid_input(e.to_string()))?))
            }
            (None, Some(to)) => {
                let q0 = self.start_joints(model.dof())?;
                let (p, rpy) = match to.len() {
                    3 => ([to[0], to[1], to[2]], None),
                    6 => ([to[0], to[1], to[2]], Some([to[3], to[4], to[5]])),
                    k => {
                        return Err(PyValueError::new_err(format!(
                            "to: expected (x, y, z) or (x, y, z, roll, pitch, yaw), got {k} values"
                        )));
                    }
                };
                let (tf, h) = (self.duration.unwrap_or(DEFAULT_DURATION), self.dt.unwrap_or(DEFAULT_DT));
                let task = Task::line(model, &q0, p, rpy, tf, h).map_err(|e| errors::invalid_input(e.to_string()))?;
                Ok(Some(task))
            }
        }
    }

    /// The sample times of `duration` and `dt` (or their defaults), for a task-free simulation.
    pub fn times(&self) -> PyResult<Vec<f64>> {
        let (tf, h) = (self.duration.unwrap_or(DEFAULT_DURATION), self.dt.unwrap_or(DEFAULT_DT));
        poe_ik::path::time_scaling::sample_times(tf, h)
            .map_err(|e| errors::invalid_input(format!("duration {tf} / dt {h}: {e}")))
    }
}
