//! `poe_py.batch`'s native half (#21): a batch session over a task file
//! ([`poe_io::batch::session::Session`]) and the planning of one self-contained chunk
//! ([`poe_io::batch::session::plan_chunk`], what a Ray worker runs). Conversion only: the flow,
//! the files and the planning are the library's, shared with `poe batch`.

use crate::convert::from_vec;
use crate::errors::{self, guard};
use crate::plan::values::value_to_py;
use poe_ik::batch::RunOptions;
use poe_io::batch::outdir::{BatchError, BatchOptions, TaskOutputs, TaskRecord, Trajectory};
use poe_io::batch::session::{Chunk, Session, TaskResult, plan_chunk};
use poe_io::batch::spec;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;

fn batch_error(e: BatchError) -> PyErr {
    match e {
        BatchError::Write { .. } => pyo3::exceptions::PyOSError::new_err(e.to_string()),
        e => errors::invalid_input(e.to_string()),
    }
}

fn options(jobs: usize, task_timeout: Option<f64>, mcap: bool) -> PyResult<BatchOptions> {
    let task_timeout = match task_timeout {
        None => None,
        Some(s) if s.is_finite() && s > 0.0 => Some(Duration::from_secs_f64(s)),
        Some(s) => {
            return Err(errors::invalid_input(format!("task_timeout: must be a positive number of seconds, got {s}")));
        }
    };
    Ok(BatchOptions { mcap, run: RunOptions { jobs, task_timeout } })
}

/// A batch run of a task file (the native half of `poe_py.batch.plan_many`): resolves the
/// tasks, skips those an earlier run into `outdir` completed, plans the rest here
/// (`run_local`) or hands them out as chunks (`chunks`, `accept`), and `finish`es.
#[pyclass(module = "poe_py._poe", frozen)]
pub struct BatchSession {
    inner: Mutex<Option<Session>>,
}

impl BatchSession {
    fn with<T>(&self, f: impl FnOnce(&mut Session) -> PyResult<T>) -> PyResult<T> {
        let mut g = self.inner.lock().map_err(|_| errors::internal("batch session lock poisoned".into()))?;
        let s = g.as_mut().ok_or_else(|| errors::invalid_input("this batch session is finished".into()))?;
        f(s)
    }
}

#[pymethods]
impl BatchSession {
    /// `text`: the task file's content (JSON Lines); `origin` names it in messages; relative
    /// file names resolve against `base_dir`; `outdir`: the output directory, or None for
    /// results only.
    #[new]
    #[pyo3(signature = (text, origin, base_dir, outdir=None, jobs=0, task_timeout=None, mcap=true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        text: &str,
        origin: &str,
        base_dir: PathBuf,
        outdir: Option<PathBuf>,
        jobs: usize,
        task_timeout: Option<f64>,
        mcap: bool,
    ) -> PyResult<BatchSession> {
        guard(|| {
            let file = spec::parse(text, origin, &base_dir).map_err(|e| errors::invalid_input(e.to_string()))?;
            let options = options(jobs, task_timeout, mcap)?;
            let session = py.detach(|| Session::new(file, outdir.as_deref(), options)).map_err(batch_error)?;
            Ok(BatchSession { inner: Mutex::new(Some(session)) })
        })
    }

    /// Tasks in the file, done so far, and still to plan.
    #[getter]
    fn total(&self) -> PyResult<usize> {
        self.with(|s| Ok(s.total()))
    }
    #[getter]
    fn done(&self) -> PyResult<usize> {
        self.with(|s| Ok(s.done()))
    }
    #[getter]
    fn pending(&self) -> PyResult<usize> {
        self.with(|s| Ok(s.pending()))
    }

    /// The pending tasks as self-contained chunks of at most `size` tasks (JSON text each: the
    /// robots with their collision geometry, the requests), for `plan_chunk` elsewhere.
    fn chunks(&self, size: usize) -> PyResult<Vec<String>> {
        self.with(|s| {
            s.chunks(size)
                .iter()
                .map(|c| serde_json::to_string(c).map_err(|e| errors::internal(e.to_string())))
                .collect()
        })
    }

    /// Plans every pending task on this machine's threads (the GIL released), writing each
    /// task's files as it finishes.
    fn run_local(&self, py: Python<'_>) -> PyResult<()> {
        guard(|| {
            let mut g = self.inner.lock().map_err(|_| errors::internal("batch session lock poisoned".into()))?;
            let s = g.as_mut().ok_or_else(|| errors::invalid_input("this batch session is finished".into()))?;
            py.detach(|| s.run_local(&|_| {})).map_err(batch_error)
        })
    }

    /// Takes the outputs `plan_chunk` returned for some tasks and writes their files.
    fn accept(&self, py: Python<'_>, outputs: &Bound<'_, PyList>) -> PyResult<()> {
        guard(|| {
            let outs: Vec<TaskOutputs> = outputs.iter().map(|o| outputs_from_py(&o)).collect::<PyResult<_>>()?;
            self.with(|s| py.detach(|| outs.into_iter().try_for_each(|o| s.accept(o))).map_err(batch_error))
        })
    }

    /// Writes the tables and returns (results in task-file order, counts).
    fn finish<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyDict>)> {
        guard(|| {
            let s = self
                .inner
                .lock()
                .map_err(|_| errors::internal("batch session lock poisoned".into()))?
                .take()
                .ok_or_else(|| errors::invalid_input("this batch session is finished".into()))?;
            let (results, summary) = py.detach(|| s.finish()).map_err(batch_error)?;
            let list = PyList::empty(py);
            for r in &results {
                list.append(result_to_py(py, r)?)?;
            }
            let d = PyDict::new(py);
            for (k, v) in [
                ("tasks", summary.total),
                ("ok", summary.ok),
                ("infeasible", summary.infeasible),
                ("timeout", summary.timeout),
                ("error", summary.error),
                ("resumed", summary.resumed),
            ] {
                d.set_item(k, v)?;
            }
            Ok((list, d))
        })
    }
}

/// Plans one chunk (JSON text from `BatchSession.chunks`) on `jobs` threads (0: every core),
/// the GIL released; returns each task's outputs as dicts for `BatchSession.accept`.
#[pyfunction]
#[pyo3(signature = (chunk, jobs=1))]
pub fn plan_chunk_json<'py>(py: Python<'py>, chunk: &str, jobs: usize) -> PyResult<Bound<'py, PyList>> {
    guard(|| {
        let c: Chunk = serde_json::from_str(chunk).map_err(|e| errors::invalid_input(format!("chunk: {e}")))?;
        let outs = py.detach(|| plan_chunk(&c, jobs)).map_err(batch_error)?;
        let list = PyList::empty(py);
        for o in &outs {
            list.append(outputs_to_py(py, o)?)?;
        }
        Ok(list)
    })
}

fn trajectory_to_py<'py>(py: Python<'py>, t: &Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (k, n) = (t.t.len(), t.joint_names.len());
    d.set_item("joint_names", t.joint_names.clone())?;
    d.set_item("t", from_vec(py, t.t.clone(), &[k])?)?;
    for (name, v) in [("q", &t.q), ("qd", &t.qd), ("qdd", &t.qdd), ("tau", &t.tau)] {
        d.set_item(name, from_vec(py, v.clone(), &[k, n])?)?;
    }
    Ok(d)
}

fn record_to_py<'py>(py: Python<'py>, r: &TaskRecord, d: &Bound<'py, PyDict>) -> PyResult<()> {
    d.set_item("id", &r.id)?;
    d.set_item("status", r.status.as_str())?;
    d.set_item("message", r.message.clone())?;
    d.set_item("method", &r.method)?;
    d.set_item("robot", &r.robot)?;
    d.set_item("compute_time_s", r.compute_time_s)?;
    d.set_item("metrics", value_to_py(py, &serde_json::Value::Object(r.metrics.clone()))?)?;
    Ok(())
}

fn result_to_py<'py>(py: Python<'py>, r: &TaskResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    record_to_py(py, &r.record, &d)?;
    d.set_item("resumed", r.resumed)?;
    match &r.trajectory {
        Some(t) => d.set_item("trajectory", trajectory_to_py(py, t)?)?,
        None => d.set_item("trajectory", py.None())?,
    }
    Ok(d)
}

fn outputs_to_py<'py>(py: Python<'py>, o: &TaskOutputs) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", o.index)?;
    d.set_item("record", serde_json::to_string(&o.record).map_err(|e| errors::internal(e.to_string()))?)?;
    d.set_item("mcap", o.mcap.as_ref().map(|b| PyBytes::new(py, b)))?;
    d.set_item("part", o.part.as_ref().map(|b| PyBytes::new(py, b)))?;
    match &o.trajectory {
        Some(t) => d.set_item("trajectory", trajectory_to_py(py, t)?)?,
        None => d.set_item("trajectory", py.None())?,
    }
    Ok(d)
}

/// A `plan_chunk_json` dict back (the trajectory stays in Python: the files and the record are
/// what the session writes).
fn outputs_from_py(o: &Bound<'_, PyAny>) -> PyResult<TaskOutputs> {
    let get = |k: &str| o.get_item(k);
    let record: String = get("record")?.extract()?;
    let record: TaskRecord =
        serde_json::from_str(&record).map_err(|e| errors::invalid_input(format!("outputs: record: {e}")))?;
    let bytes = |k: &str| -> PyResult<Option<Vec<u8>>> {
        let v = get(k)?;
        if v.is_none() { Ok(None) } else { Ok(Some(v.cast::<PyBytes>()?.as_bytes().to_vec())) }
    };
    Ok(TaskOutputs {
        index: get("index")?.extract()?,
        record,
        mcap: bytes("mcap")?,
        part: bytes("part")?,
        trajectory: None,
    })
}

/// Reads a task file's text (bounded like every input), for `plan_many(path)`.
#[pyfunction]
pub fn read_task_file(path: PathBuf) -> PyResult<String> {
    poe_io::input::read_text(Path::new(&path))
        .map_err(|e| errors::invalid_input(format!("cannot read task file {}: {e}", path.display())))
}

/// `poe tasks generate` for the wheel: the task file's lines (JSON text each) of a random,
/// reproducible task set for the built-in Sawyer, or the robot a URDF file gives with `base`,
/// `tip`, `lock`, `srdf` and `package_paths` (`--urdf`, `--base`, `--tip`, `--lock`, `--srdf`,
/// `--package-path`).
#[pyfunction]
#[pyo3(signature = (count, seed=0, obstacles=0, methods=vec!["si-poe".to_string()], duration_range=(2.0, 4.0),
    dt=0.05, infeasible=0.0, margin=0.02, urdf=None, base=None, tip=None, lock=None, srdf=None, package_paths=None))]
#[allow(clippy::too_many_arguments)]
pub fn generate_task_lines(
    py: Python<'_>,
    count: usize,
    seed: u64,
    obstacles: usize,
    methods: Vec<String>,
    duration_range: (f64, f64),
    dt: f64,
    infeasible: f64,
    margin: f64,
    urdf: Option<PathBuf>,
    base: Option<String>,
    tip: Option<String>,
    lock: Option<std::collections::BTreeMap<String, f64>>,
    srdf: Option<PathBuf>,
    package_paths: Option<Vec<PathBuf>>,
) -> PyResult<Vec<String>> {
    guard(|| {
        if !(1..=10_000_000).contains(&count) {
            return Err(errors::invalid_input(format!("count: must be 1 to 10000000, got {count}")));
        }
        let (robot, robot_spec) = match &urdf {
            None => (poe_ik::Robot::sawyer(), spec::RobotSpec::default()),
            Some(p) => {
                // Absolute names: a task file's relative names resolve against its own directory.
                let abs = |what: &str, p: &Path| {
                    std::fs::canonicalize(p).map_err(|e| errors::invalid_input(format!("{what}: {}: {e}", p.display())))
                };
                let urdf = abs("urdf", p)?;
                let srdf = srdf.as_deref().map(|q| abs("srdf", q)).transpose()?;
                let dirs: Vec<PathBuf> = package_paths
                    .unwrap_or_default()
                    .iter()
                    .map(|d| abs("package_paths", d))
                    .collect::<PyResult<_>>()?;
                let lock = lock.unwrap_or_default();
                let options = poe_io::robot::LoadOptions {
                    lock: lock.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                    package_paths: dirs.clone(),
                    srdf: srdf.clone(),
                };
                let r = poe_io::robot::load_urdf_file_with(&urdf, base.as_deref(), tip.as_deref(), &options)
                    .map_err(|e| errors::urdf(&e))?;
                let s = spec::UrdfSpec {
                    urdf: urdf.display().to_string(),
                    base,
                    tip,
                    lock,
                    srdf: srdf.map(|p| p.display().to_string()),
                    package_paths: dirs.iter().map(|d| d.display().to_string()).collect(),
                };
                (r, spec::RobotSpec::Urdf(s))
            }
        };
        let options = poe_ik::batch::GenerateOptions {
            count,
            seed,
            obstacles,
            methods,
            duration_s: duration_range,
            dt,
            infeasible_fraction: infeasible,
            margin_m: margin,
        };
        let tasks = py
            .detach(|| poe_ik::batch::generate(&robot, &options))
            .map_err(|e| errors::invalid_input(e.to_string()))?;
        Ok(tasks.iter().map(|t| spec::to_line(&spec::from_generated(t, &robot_spec))).collect())
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(generate_task_lines, m)?)?;
    m.add_class::<BatchSession>()?;
    m.add_function(wrap_pyfunction!(plan_chunk_json, m)?)?;
    m.add_function(wrap_pyfunction!(read_task_file, m)?)?;
    Ok(())
}
