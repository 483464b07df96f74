//! `poe batch`: every task of a task file, on all local cores, into an output directory (#21).
//! The run and the directory are [`poe_io::batch::outdir`]'s, shared with `poe_py.batch`.

use crate::cli::Context;
use crate::output::{Failed, Report};
use anyhow::{Result, anyhow, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use poe_ik::batch::RunOptions;
use poe_io::batch::outdir::{BatchOptions, BatchProgress, BatchSummary};
use poe_io::batch::session::run_batch;
use serde_json::json;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Plan every task of a task file on all cores, into an output directory
///
/// TASKS is a JSON Lines file, one task per line: {"id", "path" (a path file or the path inline),
/// "obstacles", "method", "options", "seed", "robot", …}; `poe tasks generate` writes random
/// ones. OUTDIR gets summary.parquet (one row per task: id, method, robot, status ok /
/// infeasible / timeout / error, message, compute_time_s and every metric of `poe plan --json`),
/// trajectories.parquet (every ok task's samples in long format: task_id, sample, t, q, qd, qdd,
/// tau, tool position and orientation, desired position), plans/<id>.mcap (unless --no-mcap) and
/// tasks/<id>.json (each task's record). A failed task never stops the batch; the exit code is 1
/// when any task failed (the message gives the count), 2 for a bad task file or OUTDIR.
///
/// Resumable: run the same command again after a crash or Ctrl-C and the tasks whose outputs are
/// complete (same task line, time limit and poe version; plan files pass their CRC checks) are
/// skipped; the tables are rebuilt at the end of every run.
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  poe tasks generate --count 100 --seed 1 --obstacles 2 -o tasks.jsonl\n  \
poe batch tasks.jsonl -o out/\n  poe batch tasks.jsonl -o out/ --jobs 1 --task-timeout 30 --no-mcap")]
pub struct BatchCommand {
    /// The task file (JSON Lines).
    #[arg(value_name = "TASKS.jsonl")]
    pub tasks: PathBuf,

    /// The output directory (created if missing; a rerun resumes into it).
    #[arg(short = 'o', long = "out", value_name = "OUTDIR")]
    pub out: PathBuf,

    /// Worker threads [default: one per core]. With 1, the planners' own parallel parts run on
    /// that one thread too.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,

    /// Stop a task that takes longer than this [s]; it is recorded with status "timeout".
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub task_timeout: Option<f64>,

    /// Write plans/<id>.mcap for every ok task (the default).
    #[arg(long, overrides_with = "no_mcap")]
    pub mcap: bool,

    /// Do not write plans/<id>.mcap (the tables and records are still written).
    #[arg(long, overrides_with = "mcap")]
    pub no_mcap: bool,
}

pub fn dispatch(ctx: &Context, cmd: &BatchCommand) -> Result<Report> {
    let timeout = match cmd.task_timeout {
        None => None,
        Some(s) if s.is_finite() && s > 0.0 => Some(Duration::from_secs_f64(s)),
        Some(s) => bail!("--task-timeout: must be a positive number of seconds, got {s}"),
    };
    if cmd.jobs == Some(0) {
        bail!("--jobs: must be at least 1");
    }
    let file = poe_io::batch::spec::read(&cmd.tasks).map_err(|e| anyhow!("{e}"))?;
    let options =
        BatchOptions { mcap: !cmd.no_mcap, run: RunOptions { jobs: cmd.jobs.unwrap_or(0), task_timeout: timeout } };
    let total = file.tasks.len();
    let bar = bar(ctx, total as u64);
    let started = Instant::now();
    let on_progress = |p: BatchProgress| {
        if !bar.is_hidden() {
            bar.set_position(p.done as u64);
            bar.set_message(format!("{} failed, {:.1} tasks/s", p.failed, p.done as f64 / p.elapsed_s.max(1e-9)));
        }
    };
    let summary = run_batch(&file, &cmd.out, &options, &on_progress).map_err(|e| anyhow!("-o: {e}"))?;
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    let report = summary_report(ctx, cmd, &summary, elapsed);
    if summary.failed() > 0 {
        let s = &summary;
        return Err(Failed {
            message: format!(
                "{} of {} tasks failed ({} infeasible, {} timed out, {} errors); see {}/summary.parquet",
                s.failed(),
                s.total,
                s.infeasible,
                s.timeout,
                s.error,
                cmd.out.display()
            ),
            report,
        }
        .into());
    }
    Ok(report)
}

fn bar(ctx: &Context, len: u64) -> ProgressBar {
    let target = if ctx.quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
    let bar = ProgressBar::with_draw_target(Some(len), target);
    if !bar.is_hidden() {
        if let Ok(style) = ProgressStyle::with_template("batch [{bar:30}] {pos}/{len} {msg} (ETA {eta})") {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.enable_steady_tick(Duration::from_millis(200));
    }
    bar
}

fn summary_report(ctx: &Context, cmd: &BatchCommand, s: &BatchSummary, elapsed_s: f64) -> Report {
    let out = cmd.out.display().to_string();
    let planned = s.total - s.resumed;
    let rate = planned as f64 / elapsed_s.max(1e-9);
    Report::new(
        ctx.json,
        || {
            format!(
                "{} tasks: {} ok, {} infeasible, {} timed out, {} errors ({} done by an earlier run)\n\
                 {planned} planned in {elapsed_s:.2} s ({rate:.1} tasks/s)\n\
                 wrote {out}/summary.parquet and {out}/trajectories.parquet\n",
                s.total, s.ok, s.infeasible, s.timeout, s.error, s.resumed
            )
        },
        || {
            json!({
                "tasks": s.total, "ok": s.ok, "infeasible": s.infeasible, "timeout": s.timeout,
                "error": s.error, "resumed": s.resumed, "planned": planned, "elapsed_s": elapsed_s,
                "tasks_per_second": rate, "outdir": out,
            })
        },
        Vec::new(),
    )
}
