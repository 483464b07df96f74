//! The Newton–Raphson planner (ch. 3): IK at every sample of the task along the straight-line or
//! Bézier path with quintic time scaling ([`crate::ik::tracking::track`], Eq. 3.18–3.19,
//! warm-started, configuration jumps refused), exact or Bézier-fitted joint rates (§3.2.4), then
//! the common finish ([`crate::plan::Solved::finish`]: finiteness checks, RNEA torques, metrics).

use crate::path::task::Task;
use crate::plan::{FinishError, Finished, NrOptions, track_task};
use poe_core::{Environment, Model};

/// Plans `task` by Newton–Raphson IK at every sample ([`crate::ik::tracking::track`]: warm-started from the previous
/// solution, configuration jumps refused; [`track_task`]), with exact or Bézier-fitted rates, and evaluates it
/// in `env` (torques by RNEA, errors, limits; method "nr").
///
/// # Errors
/// [`FinishError::Tracking`] when the IK fails at a sample, the configuration jumps, the Jacobian
/// is singular or the start joints are invalid; then as [`crate::plan::Solved::finish`].
pub fn plan_nr(
    model: &Model,
    joint_names: Vec<String>,
    task: &Task,
    env: &Environment,
    opts: &NrOptions,
) -> Result<Finished, FinishError> {
    track_task(model, "nr", joint_names, task, env, opts)
}
