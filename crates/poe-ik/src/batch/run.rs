//! Many plans on all local cores (#21): each task is one [`planner::plan`] call, run on a rayon
//! pool of `jobs` threads (the planners' own parallel parts share that pool, so with `jobs = 1`
//! everything runs on one thread and scaling figures mean something), under an optional time
//! budget per task ([`crate::budget`]). A failed task — infeasible, bad input, out of time, or a
//! bug that panics — never stops the others: it becomes an [`Outcome`] with its status and
//! message. The plans are those of planning each task alone: the same request gives the same
//! plan, bit for bit, whatever the number of threads or the order the tasks finish in.

use crate::budget;
use crate::planner::{self, PlanError, PlanRequest, Planned};
use crate::robot::Robot;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One task of a batch: an id, the robot and the request.
#[derive(Clone, Debug)]
pub struct BatchTask {
    /// Unique within the batch (output file names derive from it).
    pub id: String,
    /// Shared by every task on the same robot.
    pub robot: Arc<Robot>,
    pub request: PlanRequest,
}

/// How a task ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Planned.
    Ok,
    /// The method could not follow the task (out of reach, no collision-free posture, IK
    /// failure, limits exceeded with strict limits, …).
    Infeasible,
    /// The time budget per task ran out.
    Timeout,
    /// The task itself is wrong (bad request, start joints, options), or poe failed on it.
    Error,
}

impl Status {
    /// "ok", "infeasible", "timeout" or "error".
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Infeasible => "infeasible",
            Status::Timeout => "timeout",
            Status::Error => "error",
        }
    }
}

/// The result of one task.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Its position in the batch.
    pub index: usize,
    pub id: String,
    pub status: Status,
    /// Why it is not `Ok` (one line, no "planning failed" prefix).
    pub message: Option<String>,
    /// The plan, when `Ok`.
    pub planned: Option<Box<Planned>>,
    /// Wall-clock time of this task [s].
    pub compute_time_s: f64,
}

/// How a batch runs (default: all cores, no time limit).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// Threads (0: one per core).
    pub jobs: usize,
    /// Time budget per task (none: unlimited).
    pub task_timeout: Option<Duration>,
}

/// The thread pool could not be made.
#[derive(Debug, thiserror::Error)]
#[error("cannot start {jobs} worker threads: {message}")]
pub struct RunError {
    pub jobs: usize,
    pub message: String,
}

/// Plans one task under the budget; never panics (a panic inside a planner is an `Error`
/// outcome naming it).
pub fn plan_one(index: usize, task: &BatchTask, timeout: Option<Duration>) -> Outcome {
    let started = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| {
        budget::with_time_limit(timeout, || planner::plan(&task.robot, &task.request))
    }));
    let compute_time_s = started.elapsed().as_secs_f64();
    let (status, message, planned) = match result {
        Ok(Ok(p)) => (Status::Ok, None, Some(Box::new(p))),
        Ok(Err(e)) => (classify(&e), Some(e.to_string()), None),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            (Status::Error, Some(format!("internal error (please report): {what}")), None)
        }
    };
    Outcome { index, id: task.id.clone(), status, message, planned, compute_time_s }
}

/// Timeout, bad input (error) or infeasible.
pub fn classify(e: &PlanError) -> Status {
    if e.timed_out().is_some() {
        Status::Timeout
    } else if e.is_input() {
        Status::Error
    } else {
        Status::Infeasible
    }
}

/// Plans `tasks` on `options.jobs` threads, calling `on_outcome` (from the worker threads, in
/// completion order) with each result; `skip(i)` true leaves task i out (already done, e.g.
/// when a batch resumes). Returns when every task is done.
///
/// # Errors
/// Only when the thread pool cannot start.
pub fn run(
    tasks: &[BatchTask],
    options: &RunOptions,
    skip: &(dyn Fn(usize) -> bool + Sync),
    on_outcome: &(dyn Fn(Outcome) + Sync),
) -> Result<(), RunError> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs)
        .thread_name(|i| format!("poe-batch-{i}"))
        .build()
        .map_err(|e| RunError { jobs: options.jobs, message: e.to_string() })?;
    pool.install(|| {
        // One task per job split: tasks take milliseconds to seconds, so stealing single tasks
        // balances best.
        tasks.par_iter().enumerate().with_max_len(1).for_each(|(i, t)| {
            if !skip(i) {
                on_outcome(plan_one(i, t, options.task_timeout));
            }
        });
    });
    Ok(())
}
