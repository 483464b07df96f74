//! A Cartesian task: the desired tool trajectory, its sample times and the start joints; what
//! every planner takes. Path files (TOML) that describe one are read by `poe_io::task`.

use crate::path::cartesian::{CartesianTrajectory, OrientationLaw, PathLaw};
use crate::path::time_scaling::{TimeScaling, sample_times};
use nalgebra::Vector3;
use poe_core::so3::rpy_to_rotation;
use poe_core::{Data, Model};

/// A task: the SE(3) trajectory, the sample times and the start joints.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// The desired tool trajectory.
    pub trajectory: CartesianTrajectory,
    /// Sample times 0, dt, …, t_f.
    pub times: Vec<f64>,
    /// θ at t = 0.
    pub start_joints: Vec<f64>,
}

/// A path file problem; the message names the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct TaskError(pub String);

/// `Err` naming `what[i]` for the first entry of `xs` that is NaN or ±∞ (path files and tasks).
pub fn check_finite(what: &str, xs: &[f64]) -> Result<(), TaskError> {
    match poe_core::first_non_finite(xs) {
        Some(i) => Err(TaskError(format!("{what}[{i}] is not a finite number"))),
        None => Ok(()),
    }
}

impl Task {
    /// A straight Cartesian line from the tool pose at `start_joints` to position `to` [m], with
    /// the orientation slerped to `to_rpy` or kept fixed (Eq. 3.10), run by the quintic scaling.
    pub fn line(
        model: &Model,
        start_joints: &[f64],
        to: [f64; 3],
        to_rpy: Option<[f64; 3]>,
        duration: f64,
        dt: f64,
    ) -> Result<Task, TaskError> {
        check_finite("to", &to)?;
        if let Some(r) = to_rpy {
            check_finite("to rpy", &r)?;
        }
        let times = sample_times(duration, dt).map_err(|e| TaskError(e.to_string()))?;
        let mut data = Data::new(model);
        let start = model.fk_space(&mut data, start_joints).map_err(|e| TaskError(format!("start joints: {e}")))?;
        let orientation = match to_rpy {
            Some([r, p, y]) => OrientationLaw::Slerp { from: start.rotation, to: rpy_to_rotation(r, p, y) },
            None => OrientationLaw::Fixed(start.rotation),
        };
        let trajectory = CartesianTrajectory {
            path: PathLaw::Line { from: start.translation, to: Vector3::from(to) },
            orientation,
            duration,
            scaling: TimeScaling::Quintic,
        };
        Ok(Task { trajectory, times, start_joints: start_joints.to_vec() })
    }
}
