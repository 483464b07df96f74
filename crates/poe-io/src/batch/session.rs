//! One batch run, the same for every face and executor (#21):
//!
//! 1. [`Session::new`] reads what an earlier run into the output directory completed (the keys
//!    and checks of [`super::outdir`]) and resolves the other tasks (robot, path, obstacles,
//!    options); a task that cannot be resolved is recorded as an error at once;
//! 2. the pending tasks are planned here on local threads ([`Session::run_local`]: `poe batch`,
//!    `plan_many(executor="local")`) or elsewhere, in self-contained [`Chunk`]s — the robots
//!    serialized with their resolved collision geometry, so a worker needs no URDF or mesh — by
//!    [`plan_chunk`] (`plan_many(executor="ray")` runs it as Ray tasks);
//! 3. each task's [`TaskOutputs`] comes back through [`Session::accept`], which writes its files
//!    (record last) as it arrives, so a run killed midway resumes from there;
//! 4. [`Session::finish`] writes the two tables and gives every task's result in task-file order.
//!
//! Planning is deterministic, so the records, parts and tables do not depend on the executor,
//! the number of workers or the order in which results arrive (compute times aside).

use super::outdir::{
    BatchError, BatchOptions, BatchProgress, BatchSummary, Layout, TaskOutputs, TaskRecord, Trajectory, completed,
    remove_stale_temporaries, robot_name, task_key, task_outputs, write_record, write_tables, write_task,
};
use super::spec::{Robots, TaskFile, resolve_one};
use poe_ik::Robot;
use poe_ik::batch::{BatchTask, Outcome, RunOptions, Status};
use poe_ik::planner::PlanRequest;
use serde::{Deserialize, Serialize};
use serde_json::Map;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A task's result as the faces return it.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskResult {
    pub record: TaskRecord,
    /// The joint trajectory of an ok task planned in this run (`None` for a task completed by
    /// an earlier run: its trajectory is in the directory's tables).
    pub trajectory: Option<Trajectory>,
    /// Completed by an earlier run into the same directory.
    pub resumed: bool,
}

/// A self-contained part of a batch for another process ([`plan_chunk`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chunk {
    /// The robots the tasks use, with their collision geometry.
    pub robots: Vec<Robot>,
    pub tasks: Vec<ChunkTask>,
    /// Make the Parquet part (and with `mcap` the plan file) of each ok task.
    pub files: bool,
    pub mcap: bool,
    /// Time budget per task [s].
    pub task_timeout_s: Option<f64>,
}

/// One task of a [`Chunk`].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChunkTask {
    /// Its position in the task file.
    pub index: usize,
    pub id: String,
    pub key: String,
    /// Index into [`Chunk::robots`].
    pub robot: usize,
    pub request: PlanRequest,
}

/// Plans a chunk on `jobs` threads (0: one per core) and returns each task's outputs, in the
/// chunk's order.
///
/// # Errors
/// A task naming a robot the chunk does not have, the threads, or an unencodable plan.
pub fn plan_chunk(chunk: &Chunk, jobs: usize) -> Result<Vec<TaskOutputs>, BatchError> {
    let robots: Vec<Arc<Robot>> = chunk.robots.iter().cloned().map(Arc::new).collect();
    let mut tasks = Vec::with_capacity(chunk.tasks.len());
    for t in &chunk.tasks {
        let robot =
            robots.get(t.robot).ok_or_else(|| BatchError::Chunk(format!("task {}: no robot {}", t.id, t.robot)))?;
        tasks.push(BatchTask { id: t.id.clone(), robot: robot.clone(), request: t.request.clone() });
    }
    let timeout = chunk.task_timeout_s.map(Duration::from_secs_f64);
    let out = Mutex::new(Vec::with_capacity(tasks.len()));
    let run = RunOptions { jobs, task_timeout: timeout };
    poe_ik::batch::run(&tasks, &run, &|_| false, &|o: Outcome| {
        let t = &chunk.tasks[o.index];
        let r = task_outputs(t.index, &tasks[o.index], &t.key, chunk.files, chunk.mcap, &o);
        if let Ok(mut v) = out.lock() {
            v.push((o.index, r));
        }
    })?;
    let mut v = out.into_inner().unwrap_or_default();
    v.sort_by_key(|(i, _)| *i);
    v.into_iter().map(|(_, r)| r).collect()
}

/// One run of a task file (module docs).
pub struct Session {
    file: TaskFile,
    layout: Option<Layout>,
    options: BatchOptions,
    keys: Vec<String>,
    results: Vec<Option<TaskResult>>,
    /// Resolved tasks still to plan, by index in the file (a map: accepting one of a million
    /// is a lookup, not a scan).
    pending: BTreeMap<usize, BatchTask>,
    resumed: usize,
    started: Instant,
}

impl Session {
    /// Starts a run of `file`, into `outdir` (`None`: results only, no files).
    ///
    /// # Errors
    /// The output directory cannot be made or a record cannot be written.
    pub fn new(file: TaskFile, outdir: Option<&Path>, options: BatchOptions) -> Result<Session, BatchError> {
        let layout = outdir.map(|d| Layout { root: d.to_path_buf() });
        if let Some(l) = &layout {
            for sub in ["tasks", "plans"] {
                let d = l.root.join(sub);
                std::fs::create_dir_all(&d)
                    .map_err(|e| BatchError::Write { path: d.clone(), message: e.to_string() })?;
                remove_stale_temporaries(&d);
            }
            remove_stale_temporaries(&l.root);
        }
        let keys: Vec<String> = file.tasks.iter().map(|t| task_key(t, options.run.task_timeout)).collect();
        let mut results: Vec<Option<TaskResult>> = file
            .tasks
            .iter()
            .zip(&keys)
            .map(|(t, k)| {
                let l = layout.as_ref()?;
                let record = completed(l, &t.id, k, options.mcap)?;
                Some(TaskResult { record, trajectory: None, resumed: true })
            })
            .collect();
        let resumed = results.iter().filter(|r| r.is_some()).count();
        let mut robots = Robots::default();
        let mut pending = BTreeMap::new();
        for (i, spec) in file.tasks.iter().enumerate() {
            if results[i].is_some() {
                continue;
            }
            match resolve_one(spec, &file.base_dir, &mut robots) {
                Ok(t) => {
                    pending.insert(i, t);
                }
                Err(m) => {
                    let record = TaskRecord {
                        id: spec.id.clone(),
                        key: keys[i].clone(),
                        method: spec.method.clone(),
                        robot: robot_name(spec),
                        status: Status::Error,
                        message: Some(format!("{} task {}: {m}", file.origin, spec.id)),
                        compute_time_s: 0.0,
                        metrics: Map::new(),
                        mcap: false,
                        trajectory_crc32: None,
                    };
                    if let Some(l) = &layout {
                        write_record(l, &record)?;
                    }
                    results[i] = Some(TaskResult { record, trajectory: None, resumed: false });
                }
            }
        }
        Ok(Session { file, layout, options, keys, results, pending, resumed, started: Instant::now() })
    }

    /// Tasks in the file.
    pub fn total(&self) -> usize {
        self.file.tasks.len()
    }

    /// Tasks done (resumed, unresolvable or accepted) so far.
    pub fn done(&self) -> usize {
        self.results.iter().filter(|r| r.is_some()).count()
    }

    /// Tasks still to plan.
    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    /// The pending tasks in chunks of at most `size` tasks (≥ 1), in task-file order.
    pub fn chunks(&self, size: usize) -> Vec<Chunk> {
        let pending: Vec<(usize, &BatchTask)> = self.pending.iter().map(|(i, t)| (*i, t)).collect();
        pending
            .chunks(size.max(1))
            .map(|part| {
                let mut robots: Vec<Arc<Robot>> = Vec::new();
                let tasks = part
                    .iter()
                    .map(|(i, t)| {
                        let robot = match robots.iter().position(|r| Arc::ptr_eq(r, &t.robot)) {
                            Some(k) => k,
                            None => {
                                robots.push(t.robot.clone());
                                robots.len() - 1
                            }
                        };
                        ChunkTask {
                            index: *i,
                            id: t.id.clone(),
                            key: self.keys[*i].clone(),
                            robot,
                            request: t.request.clone(),
                        }
                    })
                    .collect();
                Chunk {
                    robots: robots.iter().map(|r| (**r).clone()).collect(),
                    tasks,
                    files: self.layout.is_some(),
                    mcap: self.options.mcap,
                    task_timeout_s: self.options.run.task_timeout.map(|d| d.as_secs_f64()),
                }
            })
            .collect()
    }

    /// Takes one task's outputs (from [`plan_chunk`] or [`Session::run_local`]) and writes its
    /// files.
    ///
    /// # Errors
    /// Outputs of a task that is not pending, or a file that cannot be written.
    pub fn accept(&mut self, out: TaskOutputs) -> Result<(), BatchError> {
        if self.pending.get(&out.index).is_none_or(|t| t.id != out.record.id) {
            return Err(BatchError::Chunk(format!(
                "task {} (#{}) is not pending in this run",
                out.record.id, out.index
            )));
        }
        if let Some(l) = &self.layout {
            write_task(l, &out)?;
        }
        self.pending.remove(&out.index);
        self.results[out.index] = Some(TaskResult { record: out.record, trajectory: out.trajectory, resumed: false });
        Ok(())
    }

    /// Plans every pending task on local threads (`options.run.jobs`), accepting each as it
    /// finishes; `progress` is called after each.
    ///
    /// # Errors
    /// As [`Session::accept`]; the threads.
    pub fn run_local(&mut self, progress: &(dyn Fn(BatchProgress) + Sync)) -> Result<(), BatchError> {
        let tasks: Vec<BatchTask> = self.pending.values().cloned().collect();
        let index: Vec<usize> = self.pending.keys().copied().collect();
        let (files, mcap) = (self.layout.is_some(), self.options.mcap);
        let total = self.total();
        let failed0 = self.results.iter().flatten().filter(|r| r.record.status != Status::Ok).count();
        let state = Mutex::new((self.done(), failed0, Vec::new(), None::<BatchError>));
        let this = &*self;
        poe_ik::batch::run(&tasks, &self.options.run, &|_| false, &|o: Outcome| {
            let i = index[o.index];
            let r = task_outputs(i, &tasks[o.index], &this.keys[i], files, mcap, &o).and_then(|out| {
                if let Some(l) = &this.layout {
                    write_task(l, &out)?;
                }
                Ok(out)
            });
            if let Ok(mut s) = state.lock() {
                s.0 += 1;
                match r {
                    Ok(out) => {
                        s.1 += usize::from(out.record.status != Status::Ok);
                        s.2.push(out);
                    }
                    Err(e) => {
                        s.1 += 1;
                        s.3.get_or_insert(e);
                    }
                }
                progress(BatchProgress {
                    done: s.0,
                    failed: s.1,
                    total,
                    elapsed_s: this.started.elapsed().as_secs_f64(),
                });
            }
        })?;
        let (_, _, outs, err) = state.into_inner().map_err(|_| BatchError::Chunk("a worker panicked".into()))?;
        if let Some(e) = err {
            return Err(e);
        }
        for out in outs {
            // Written above already: only take the result.
            self.pending.remove(&out.index);
            self.results[out.index] =
                Some(TaskResult { record: out.record, trajectory: out.trajectory, resumed: false });
        }
        Ok(())
    }

    /// Writes the tables (with an output directory) and returns every task's result in
    /// task-file order, and the counts.
    ///
    /// # Errors
    /// Tasks never accepted (a lost chunk), or a table that cannot be written.
    pub fn finish(self) -> Result<(Vec<TaskResult>, BatchSummary), BatchError> {
        if !self.pending.is_empty() {
            let ids: Vec<&str> = self.pending.values().take(5).map(|t| t.id.as_str()).collect();
            return Err(BatchError::Chunk(format!(
                "{} tasks were never planned (first: {}); run again to finish them",
                self.pending.len(),
                ids.join(", ")
            )));
        }
        let results: Vec<TaskResult> = self.results.into_iter().flatten().collect();
        if let Some(l) = &self.layout {
            let records: Vec<TaskRecord> = results.iter().map(|r| r.record.clone()).collect();
            write_tables(l, &records)?;
        }
        let mut summary = BatchSummary { total: results.len(), resumed: self.resumed, ..BatchSummary::default() };
        for r in &results {
            summary.count(r.record.status);
        }
        Ok((results, summary))
    }
}

/// `poe batch`: every task of `file` into `outdir` on local threads ([`Session`]).
///
/// # Errors
/// Only when the directory or a file cannot be written, or the threads cannot start; a task's
/// failure is recorded, never an error.
pub fn run_batch(
    file: &TaskFile,
    outdir: &Path,
    options: &BatchOptions,
    progress: &(dyn Fn(BatchProgress) + Sync),
) -> Result<BatchSummary, BatchError> {
    let mut session = Session::new(file.clone(), Some(outdir), *options)?;
    session.run_local(progress)?;
    Ok(session.finish()?.1)
}
