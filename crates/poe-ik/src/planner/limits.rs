//! Size limits of a request (#14 item 2): how many samples, obstacles and Bézier control points
//! a plan may have before it is refused, so that a typo (`dt = 1e-6`) or a hostile file (10⁶
//! control points, 10⁵ obstacles) ends at once with an error saying which limit to raise,
//! instead of running for minutes and filling the memory.
//!
//! The defaults and what they cost are measured and listed in the README ("Limits"); each is a
//! named option of both faces (`--max-samples`, `--max-obstacles`, `--max-control-points` in
//! the CLI; `max_samples=`, `max_obstacles=`, `max_control_points=` in the wheel) and may be
//! raised up to the hard ceilings here, which bound what one process can hold.

use super::request::RequestError;
use crate::collision::Scene;
use crate::path::cartesian::PathLaw;
use crate::path::task::Task;
use crate::path::time_scaling::MAX_SAMPLES;
use serde::{Deserialize, Serialize};

/// Default [`Limits::max_samples`].
pub const DEFAULT_MAX_SAMPLES: usize = 250_000;
/// Default [`Limits::max_obstacles`].
pub const DEFAULT_MAX_OBSTACLES: usize = 1_000;
/// Default [`Limits::max_control_points`].
pub const DEFAULT_MAX_CONTROL_POINTS: usize = 100;
/// Hard ceiling of [`Limits::max_obstacles`].
pub const MAX_OBSTACLES: usize = 1_000_000;
/// Hard ceiling of [`Limits::max_control_points`]: de Casteljau evaluation costs O(n²) per
/// sample, and Bernstein weights of a degree-10⁴ curve underflow anyway.
pub const MAX_CONTROL_POINTS: usize = 10_000;

/// The size limits in force for one request.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Most samples (sample times) of the task; at most [`MAX_SAMPLES`].
    pub max_samples: usize,
    /// Most obstacles in the scene; at most [`MAX_OBSTACLES`].
    pub max_obstacles: usize,
    /// Most control points of a Bézier path; at most [`MAX_CONTROL_POINTS`].
    pub max_control_points: usize,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits {
            max_samples: DEFAULT_MAX_SAMPLES,
            max_obstacles: DEFAULT_MAX_OBSTACLES,
            max_control_points: DEFAULT_MAX_CONTROL_POINTS,
        }
    }
}

impl Limits {
    /// Checks the limits themselves (1 up to the ceilings).
    ///
    /// # Errors
    /// The limit out of range, named as the wheel spells it.
    pub fn check(&self) -> Result<(), RequestError> {
        for (name, value, ceiling) in [
            ("max_samples", self.max_samples, MAX_SAMPLES),
            ("max_obstacles", self.max_obstacles, MAX_OBSTACLES),
            ("max_control_points", self.max_control_points, MAX_CONTROL_POINTS),
        ] {
            if !(1..=ceiling).contains(&value) {
                return Err(RequestError::new(name, format!("must be in 1..={ceiling}, got {value}")));
            }
        }
        Ok(())
    }

    /// Checks a sample count against [`Limits::max_samples`].
    ///
    /// # Errors
    /// `max_samples`: how many samples there are and the limit.
    pub fn check_samples(&self, samples: usize) -> Result<(), RequestError> {
        if samples > self.max_samples {
            return Err(RequestError::new(
                "max_samples",
                format!(
                    "the task has {samples} samples, more than the limit of {}; raise this limit (up to {MAX_SAMPLES}) to plan it anyway",
                    self.max_samples
                ),
            ));
        }
        Ok(())
    }

    /// Checks the task's samples and, for a Bézier path, its control points.
    ///
    /// # Errors
    /// `max_samples` or `max_control_points`.
    pub fn check_task(&self, task: &Task) -> Result<(), RequestError> {
        self.check_samples(task.times.len())?;
        if let PathLaw::Bezier(b) = &task.trajectory.path {
            let n = b.control_points().len();
            if n > self.max_control_points {
                return Err(RequestError::new(
                    "max_control_points",
                    format!(
                        "the Bézier path has {n} control points, more than the limit of {}; raise this limit (up to {MAX_CONTROL_POINTS}) to plan it anyway",
                        self.max_control_points
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks the scene's obstacle count.
    ///
    /// # Errors
    /// `max_obstacles`.
    pub fn check_scene(&self, scene: Option<&Scene>) -> Result<(), RequestError> {
        let n = scene.map_or(0, |s| s.obstacles.len());
        if n > self.max_obstacles {
            return Err(RequestError::new(
                "max_obstacles",
                format!(
                    "the scene has {n} obstacles, more than the limit of {}; raise this limit (up to {MAX_OBSTACLES}) to plan it anyway",
                    self.max_obstacles
                ),
            ));
        }
        Ok(())
    }
}
