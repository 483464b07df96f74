//! The output directory of a batch, and running a task file into it (#21), for both faces
//! (`poe batch` and `poe_py.batch.plan_many(outdir=...)`):
//!
//! ```text
//! OUTDIR/summary.parquet          one row per task, in task-file order (parquet.rs: the schema)
//! OUTDIR/trajectories.parquet     every ok task's samples, long format, in task-file order
//! OUTDIR/plans/<id>.mcap          each ok task's plan file (Foxglove, ROS 2), unless mcap is off
//! OUTDIR/tasks/<id>.json          each task's record: key, status, message, metrics, outputs
//! OUTDIR/tasks/<id>.parquet       each ok task's trajectory part (what trajectories.parquet joins)
//! ```
//!
//! Every file is written atomically (a temporary file in the same directory, synced, then
//! renamed), and a task's record last, so a record means its outputs are complete. A rerun into
//! the same directory skips a task whose record has the same **key** — a hash of the task's line,
//! the time budget and the poe version — and whose outputs pass their checks (the plan file's
//! CRCs by the CRC-checking MCAP reader, the trajectory part's CRC-32 stored in the record and
//! its Parquet footer); every other task is planned again. The two tables are rebuilt from the
//! records and parts at the end of every run, so a batch killed midway and resumed ends with the
//! same tables (timings aside) as one that ran through.

use super::parquet::{SummaryRow, TableError, consolidate, row_count, summary_bytes, trajectory_bytes};
use super::spec::{TaskSpec, to_line};
use crate::mcap::McapMeta;
use poe_ik::batch::{BatchTask, Outcome, RunOptions, Status};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The MCAP header library of batch plan files (the same from both faces).
pub const LIBRARY: &str = concat!("poe-batch/", env!("CARGO_PKG_VERSION"));

/// How a batch runs and what it writes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatchOptions {
    /// Write `plans/<id>.mcap` for every ok task.
    pub mcap: bool,
    /// Threads (0: one per core) and the time budget per task.
    pub run: RunOptions,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions { mcap: true, run: RunOptions::default() }
    }
}

/// A task's record (`tasks/<id>.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskRecord {
    pub id: String,
    /// The hash that decides whether a rerun may skip the task ([`task_key`]).
    pub key: String,
    pub method: String,
    pub robot: String,
    pub status: Status,
    pub message: Option<String>,
    pub compute_time_s: f64,
    /// `poe plan --json`'s metrics (empty unless ok).
    pub metrics: Map<String, Value>,
    /// `plans/<id>.mcap` was written.
    pub mcap: bool,
    /// CRC-32 of `tasks/<id>.parquet` (ok tasks).
    pub trajectory_crc32: Option<u32>,
}

impl TaskRecord {
    pub(crate) fn summary_row(&self) -> SummaryRow {
        SummaryRow {
            id: self.id.clone(),
            method: self.method.clone(),
            robot: self.robot.clone(),
            status: self.status.as_str().to_string(),
            message: self.message.clone(),
            compute_time_s: self.compute_time_s,
            metrics: self.metrics.clone(),
        }
    }
}

/// What a run did, for the faces' last line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BatchSummary {
    pub total: usize,
    pub ok: usize,
    pub infeasible: usize,
    pub timeout: usize,
    pub error: usize,
    /// Tasks skipped because an earlier run completed them (counted in their status too).
    pub resumed: usize,
}

impl BatchSummary {
    /// Tasks that did not end ok.
    pub fn failed(&self) -> usize {
        self.infeasible + self.timeout + self.error
    }

    pub(crate) fn count(&mut self, s: Status) {
        match s {
            Status::Ok => self.ok += 1,
            Status::Infeasible => self.infeasible += 1,
            Status::Timeout => self.timeout += 1,
            Status::Error => self.error += 1,
        }
    }
}

/// Progress after each task, for a progress bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatchProgress {
    pub done: usize,
    pub failed: usize,
    pub total: usize,
    /// Since the run started [s].
    pub elapsed_s: f64,
}

/// Why a batch could not run or finish (a task's failure is never one: it is recorded).
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// The output directory or one of its files could not be written.
    #[error("{path}: {message}")]
    Write { path: PathBuf, message: String },
    /// The worker threads could not start.
    #[error(transparent)]
    Run(#[from] poe_ik::batch::RunError),
    /// Results that do not belong to the run, a chunk naming a robot it lacks, or tasks never
    /// planned.
    #[error("{0}")]
    Chunk(String),
}

pub(crate) fn write_error(path: &Path, e: impl std::fmt::Display) -> BatchError {
    BatchError::Write { path: path.to_path_buf(), message: e.to_string() }
}

/// Writes `bytes` at `path` atomically: a synced temporary file beside it, then a rename.
///
/// # Errors
/// The OS's reason, naming the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), BatchError> {
    use std::io::Write;
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".poe-tmp-{}-{name}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        write_error(path, e)
    })
}

/// The key of a task: FNV-1a (64 bits) of the poe version, the time budget and the task's line.
pub fn task_key(spec: &TaskSpec, timeout: Option<Duration>) -> String {
    let text = format!(
        "poe {}\ntimeout {}\n{}",
        env!("CARGO_PKG_VERSION"),
        timeout.map_or(-1.0, |t| t.as_secs_f64()),
        to_line(spec)
    );
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// Where a batch's files go.
pub(crate) struct Layout {
    pub(crate) root: PathBuf,
}

impl Layout {
    pub(crate) fn record(&self, id: &str) -> PathBuf {
        self.root.join("tasks").join(format!("{id}.json"))
    }
    pub(crate) fn part(&self, id: &str) -> PathBuf {
        self.root.join("tasks").join(format!("{id}.parquet"))
    }
    pub(crate) fn mcap(&self, id: &str) -> PathBuf {
        self.root.join("plans").join(format!("{id}.mcap"))
    }
}

/// The record of a completed task whose outputs still check out, if any.
pub(crate) fn completed(layout: &Layout, id: &str, key: &str, mcap: bool) -> Option<TaskRecord> {
    let text = std::fs::read_to_string(layout.record(id)).ok()?;
    let record: TaskRecord = serde_json::from_str(&text).ok()?;
    if record.key != key || record.id != id {
        return None;
    }
    if record.status != Status::Ok {
        return Some(record);
    }
    let part = std::fs::read(layout.part(id)).ok()?;
    if Some(crc32fast::hash(&part)) != record.trajectory_crc32 || row_count(&part).is_err() {
        return None;
    }
    if mcap {
        let path = layout.mcap(id);
        let bytes = std::fs::read(&path).ok()?;
        crate::mcap::verify_bytes(&bytes, &path).ok()?;
    }
    Some(record)
}

/// Removes the temporary files of batches that no longer run (killed while writing).
pub(crate) fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix(".poe-tmp-") else { continue };
        let pid = rest.split('-').next().and_then(|p| p.parse::<u32>().ok());
        let alive = pid.is_some_and(|p| p == std::process::id() || Path::new(&format!("/proc/{p}")).exists());
        if !alive {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

pub(crate) fn robot_name(spec: &TaskSpec) -> String {
    match &spec.robot {
        super::spec::RobotSpec::BuiltIn(n) => n.clone(),
        super::spec::RobotSpec::Urdf(u) => u.urdf.clone(),
    }
}

pub(crate) fn write_record(layout: &Layout, record: &TaskRecord) -> Result<(), BatchError> {
    let path = layout.record(&record.id);
    let text = serde_json::to_string_pretty(record).map_err(|e| write_error(&path, e))?;
    write_atomic(&path, text.as_bytes())
}

/// A task's joint trajectory as plain arrays, for the faces' per-task results.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    pub joint_names: Vec<String>,
    /// Sample times [s] (N).
    pub t: Vec<f64>,
    /// θ, θ̇, θ̈ and τ, row-major (N, n).
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub tau: Vec<f64>,
}

impl Trajectory {
    fn of(plan: &poe_ik::plan::Plan) -> Trajectory {
        let t = &plan.trajectory;
        let (mut q, mut qd, mut qdd) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..t.len() {
            q.extend_from_slice(t.q(k));
            qd.extend_from_slice(t.qd(k));
            qdd.extend_from_slice(t.qdd(k));
        }
        Trajectory { joint_names: plan.joint_names.clone(), t: t.t.clone(), q, qd, qdd, tau: plan.tau.clone() }
    }
}

/// What one finished task leaves: its record and, when ok, its plan file and trajectory part
/// (when asked for) and its trajectory. Made where the task was planned (maybe another process),
/// written where the batch's directory is ([`write_task`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TaskOutputs {
    /// The task's position in its task file.
    pub index: usize,
    pub record: TaskRecord,
    pub mcap: Option<Vec<u8>>,
    pub part: Option<Vec<u8>>,
    pub trajectory: Option<Trajectory>,
}

/// The outputs of an outcome: the record, and for an ok task its trajectory, the Parquet part
/// (with `files`) and the MCAP plan file (with `files` and `mcap`). No file is touched.
///
/// # Errors
/// A plan that cannot be encoded (a bug: planned trajectories are finite).
pub fn task_outputs(
    index: usize,
    task: &BatchTask,
    key: &str,
    files: bool,
    mcap: bool,
    outcome: &Outcome,
) -> Result<TaskOutputs, BatchError> {
    let mut record = TaskRecord {
        id: outcome.id.clone(),
        key: key.to_string(),
        method: task.request.method.name().to_string(),
        robot: task.robot.name.clone(),
        status: outcome.status,
        message: outcome.message.clone(),
        compute_time_s: outcome.compute_time_s,
        metrics: Map::new(),
        mcap: false,
        trajectory_crc32: None,
    };
    let mut out = TaskOutputs { index, record: record.clone(), mcap: None, part: None, trajectory: None };
    if let Some(planned) = &outcome.planned {
        record.metrics = planned.metrics.to_json();
        out.trajectory = Some(Trajectory::of(&planned.plan));
        if files {
            let name = PathBuf::from(format!("tasks/{}.parquet", record.id));
            let part = trajectory_bytes(&record.id, &planned.plan).map_err(|e| write_error(&name, e))?;
            record.trajectory_crc32 = Some(crc32fast::hash(&part));
            out.part = Some(part);
        }
        if files && mcap {
            let name = PathBuf::from(format!("plans/{}.mcap", record.id));
            let mut meta = McapMeta::for_robot(&task.robot, LIBRARY);
            meta.seed = task.request.method.is_stochastic().then_some(task.request.seed);
            meta.request = serde_json::to_value(&task.request).unwrap_or(Value::Null);
            meta.options = serde_json::json!({ "command": "batch", "task": record.id });
            meta.extra_metrics = planned.mcap_metrics();
            let bytes =
                crate::mcap::plan_bytes(&name, &task.robot.model, &planned.plan, task.request.scene.as_ref(), &meta)
                    .map_err(|e| write_error(&name, e))?;
            record.mcap = true;
            out.mcap = Some(bytes);
        }
    }
    out.record = record;
    Ok(out)
}

/// Writes a task's outputs into the batch's directory: the part and the plan file, then the
/// record (last: a record means its files are complete).
///
/// # Errors
/// The OS's reason, naming the file.
pub(crate) fn write_task(layout: &Layout, out: &TaskOutputs) -> Result<(), BatchError> {
    let id = &out.record.id;
    if let Some(bytes) = &out.mcap {
        write_atomic(&layout.mcap(id), bytes)?;
    }
    if let Some(bytes) = &out.part {
        write_atomic(&layout.part(id), bytes)?;
    }
    write_record(layout, &out.record)
}

/// summary.parquet and trajectories.parquet from the records, in task order.
pub(crate) fn write_tables(layout: &Layout, records: &[TaskRecord]) -> Result<(), BatchError> {
    let table = |e: TableError, p: &Path| write_error(p, e);
    let summary = layout.root.join("summary.parquet");
    let rows: Vec<SummaryRow> = records.iter().map(TaskRecord::summary_row).collect();
    write_atomic(&summary, &summary_bytes(&rows).map_err(|e| table(e, &summary))?)?;
    let traj = layout.root.join("trajectories.parquet");
    let mut parts = Vec::new();
    for r in records.iter().filter(|r| r.status == Status::Ok) {
        let p = layout.part(&r.id);
        parts.push(std::fs::read(&p).map_err(|e| write_error(&p, e))?);
    }
    write_atomic(&traj, &consolidate(&parts).map_err(|e| table(e, &traj))?)
}
