//! What `poe plan` plans without --to or --path: the default SI-PoE scenario (the thesis's three
//! spheres and a Bézier path round them), and the learners' Bézier demo path for csa and dqn.
//! --duration and --dt resample them; the built-in Sawyer only.

use crate::robot::Robot;
use crate::task::{LoadedTask, TaskArgs, flag_times};
use anyhow::{Result, anyhow, bail};
use poe_ik::collision::Scene;
use poe_ik::path::task::Task;
use poe_ik::robot::BuiltIn;

/// The message for `poe plan --method nr` without --to or --path.
pub const NO_TASK: &str = "no task given: use --to or --path (without a task, poe plan runs the default SI-PoE scenario with --method si-poe)";

/// The default SI-PoE scenario (assets/scenarios): the thesis's three spheres and a Bézier path
/// round them from a raised start posture (the home posture collides with sphere 1).
const DEFAULT_PATH: &str = include_str!("../../../assets/scenarios/thesis_path.toml");
const DEFAULT_OBSTACLES: &str = include_str!("../../../assets/scenarios/thesis_spheres.toml");
/// The learners' default task: the Bézier demo path, with 100 segments (the dissertation's
/// 100-point paths of §6.3) unless --dt says otherwise.
const DEFAULT_LEARNER_PATH: &str = include_str!("../../../assets/paths/bezier_demo.toml");
const DEFAULT_LEARNER_ORIGIN: &str = "assets/paths/bezier_demo.toml";
/// Waypoint intervals of the learners' default task.
const DEFAULT_LEARNER_SEGMENTS: usize = 100;

/// The default task of `method` ("si-poe", "csa" or "dqn") for the built-in Sawyer, retimed by
/// --duration and --dt; for si-poe also the thesis's spheres when no --obstacles was given.
///
/// # Errors
/// Another robot or method ([`NO_TASK`]), or bad --duration / --dt.
pub fn default_task(method: &str, robot: &Robot, flags: &TaskArgs, scene: &mut Option<Scene>) -> Result<LoadedTask> {
    if robot.built_in_kind() != Some(BuiltIn::Sawyer) {
        bail!("{NO_TASK}");
    }
    let model = &robot.model;
    match method {
        "si-poe" => {
            if scene.is_none() {
                *scene = Some(
                    poe_io::obstacles::parse(DEFAULT_OBSTACLES, "assets/scenarios/thesis_spheres.toml")
                        .map_err(|e| anyhow!("{e}"))?,
                );
            }
            let mut task = poe_io::task::parse(DEFAULT_PATH, "assets/scenarios/thesis_path.toml", model)
                .map_err(|e| anyhow!("{e}"))?;
            if flags.duration.is_some() || flags.dt.is_some() {
                let file_dt = task.times[1] - task.times[0];
                retime(&mut task, flags.duration, |tf| flag_times(tf, flags.dt.unwrap_or(file_dt)))?;
            }
            Ok(LoadedTask { task, source: "the default scenario (assets/scenarios: thesis spheres)".to_string() })
        }
        "csa" | "dqn" => {
            let mut task =
                poe_io::task::parse(DEFAULT_LEARNER_PATH, DEFAULT_LEARNER_ORIGIN, model).map_err(|e| anyhow!("{e}"))?;
            retime(&mut task, flags.duration, |tf| match flags.dt {
                Some(dt) => flag_times(tf, dt),
                None => Ok((0..=DEFAULT_LEARNER_SEGMENTS)
                    .map(|k| tf * k as f64 / DEFAULT_LEARNER_SEGMENTS as f64)
                    .collect()),
            })?;
            Ok(LoadedTask { task, source: format!("the learners' default path ({DEFAULT_LEARNER_ORIGIN})") })
        }
        _ => bail!("{NO_TASK}"),
    }
}

/// Applies `--duration` (the default path runs over t_f = that instead of its file's) and the
/// sample times `times(t_f)` (from `--dt`, or the default path's own sampling) to a default path.
fn retime(task: &mut Task, duration: Option<f64>, times: impl Fn(f64) -> Result<Vec<f64>>) -> Result<()> {
    let tf = duration.unwrap_or(task.trajectory.duration);
    task.times = times(tf)?;
    task.trajectory.duration = tf;
    Ok(())
}
