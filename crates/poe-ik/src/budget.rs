//! A time budget for one plan (`poe batch --task-timeout`, `plan_many(task_timeout=...)`): the
//! caller runs the planner inside [`with_time_limit`], and the planners' outer loops (NR's
//! samples, SI-PoE's waypoints, the CSA solvers' iterations, DQN-IK's actions) call [`check`],
//! which fails with [`TimedOut`] once the limit has passed. Without a limit nothing changes: a
//! check is one thread-local read, and a plan that finishes in time is bit for bit the plan
//! without a budget.
//!
//! The deadline is the calling thread's: the planners' own parallel parts (SI-PoE's swarm
//! evaluations on rayon) do not check it, their outer loop on the calling thread does. Budgets
//! nest (a worker thread that runs another task while it waits gets that task's budget, and its
//! own back afterwards).

use std::cell::Cell;
use std::time::{Duration, Instant};

/// A planner stopped because its time limit passed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("the time limit of {limit_s} s was reached")]
pub struct TimedOut {
    /// The limit [s].
    pub limit_s: f64,
}

thread_local! {
    static DEADLINE: Cell<Option<(Instant, f64)>> = const { Cell::new(None) };
}

/// Restores the enclosing budget when dropped (also when `f` unwinds).
struct Restore(Option<(Instant, f64)>);

impl Drop for Restore {
    fn drop(&mut self) {
        DEADLINE.with(|d| d.set(self.0));
    }
}

/// Runs `f` with a budget of `limit` from now (none: no limit).
pub fn with_time_limit<R>(limit: Option<Duration>, f: impl FnOnce() -> R) -> R {
    let deadline = limit.map(|l| (Instant::now() + l, l.as_secs_f64()));
    let _restore = Restore(DEADLINE.with(|d| d.replace(deadline)));
    f()
}

/// `Err` once the current budget has passed.
///
/// # Errors
/// [`TimedOut`] with the limit.
#[inline]
pub fn check() -> Result<(), TimedOut> {
    match DEADLINE.with(Cell::get) {
        Some((deadline, limit_s)) if Instant::now() >= deadline => Err(TimedOut { limit_s }),
        _ => Ok(()),
    }
}
