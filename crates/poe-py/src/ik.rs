//! Inverse kinematics results, options and error mapping (poe_ik::ik).

use crate::convert::{array, from_vec, vec1};
use crate::errors::{self, Kind};
use numpy::PyArray;
use poe_core::{Data, Model, Pose};
use poe_ik::ik::{IkError, IkFrame, IkOptions, IkSolution, IkTask, NullSpace, ik};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

/// The result of `Robot.ik`: a joint vector and how well it reaches the target.
#[pyclass(module = "poe_py._poe", frozen)]
pub struct IkResult {
    sol: IkSolution,
}

#[pymethods]
impl IkResult {
    /// θ (n,) [rad or m]; within the limits when respect_limits was set.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec1(py, &self.sol.joints)
    }
    /// Whether both tolerances are met.
    #[getter]
    fn converged(&self) -> bool {
        self.sol.converged
    }
    /// Newton steps taken, summed over attempts.
    #[getter]
    fn iterations(&self) -> usize {
        self.sol.iterations
    }
    /// Attempts made: 1 for the seed, plus the restarts used.
    #[getter]
    fn attempts(&self) -> usize {
        self.sol.attempts
    }
    /// Rotation angle of R_sbᵀR_sd [rad].
    #[getter]
    fn error_omega(&self) -> f64 {
        self.sol.error_omega
    }
    /// Position error ‖p − p_d‖ [m].
    #[getter]
    fn error_v(&self) -> f64 {
        self.sol.error_v
    }
    fn __repr__(&self) -> String {
        format!(
            "IkResult(converged={}, iterations={}, attempts={}, error_omega={:.3e}, error_v={:.3e}, joints={:?})",
            if self.sol.converged { "True" } else { "False" },
            self.sol.iterations,
            self.sol.attempts,
            self.sol.error_omega,
            self.sol.error_v,
            self.sol.joints
        )
    }
}

/// The result of `Robot.ik_batch`: one row per target.
#[pyclass(module = "poe_py._poe", frozen)]
pub struct IkBatchResult {
    dof: usize,
    sols: Vec<IkSolution>,
}

#[pymethods]
impl IkBatchResult {
    /// θ (N, n): each row's solution, or its best iterate where converged is False.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: Vec<f64> = self.sols.iter().flat_map(|s| s.joints.iter().copied()).collect();
        from_vec(py, v, &[self.sols.len(), self.dof])
    }
    /// (N,) bool.
    #[getter]
    fn converged<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        PyArray::from_vec(py, self.sols.iter().map(|s| s.converged).collect()).into_any()
    }
    /// (N,) int64 Newton steps per row.
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        PyArray::from_vec(py, self.sols.iter().map(|s| s.iterations as i64).collect()).into_any()
    }
    /// (N,) int64 attempts per row.
    #[getter]
    fn attempts<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        PyArray::from_vec(py, self.sols.iter().map(|s| s.attempts as i64).collect()).into_any()
    }
    /// (N,) rotation errors [rad].
    #[getter]
    fn error_omega<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec1(py, &self.sols.iter().map(|s| s.error_omega).collect::<Vec<_>>())
    }
    /// (N,) position errors [m].
    #[getter]
    fn error_v<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec1(py, &self.sols.iter().map(|s| s.error_v).collect::<Vec<_>>())
    }
    fn __len__(&self) -> usize {
        self.sols.len()
    }
    /// Row k as an IkResult.
    fn __getitem__(&self, k: isize) -> PyResult<IkResult> {
        let len = self.sols.len() as isize;
        let i = if k < 0 { k + len } else { k };
        if i < 0 || i >= len {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!("index {k} out of range for {len} rows")));
        }
        Ok(IkResult { sol: self.sols[i as usize].clone() })
    }
    fn __repr__(&self) -> String {
        let ok = self.sols.iter().filter(|s| s.converged).count();
        format!("IkBatchResult(rows={}, converged={ok})", self.sols.len())
    }
}

/// The IK keyword arguments of `Robot.ik` and `Robot.ik_batch` (None: keep the default).
pub struct IkKwargs<'a, 'py> {
    pub eps_omega: Option<f64>,
    pub eps_v: Option<f64>,
    pub max_iterations: Option<usize>,
    pub damping: Option<f64>,
    pub error_damping: Option<f64>,
    pub max_step: Option<f64>,
    pub restarts: Option<usize>,
    pub rng_seed: Option<u64>,
    pub frame: Option<&'a str>,
    pub task: Option<&'a str>,
    pub orientation_weight: Option<f64>,
    pub respect_limits: Option<bool>,
    pub nullspace: Option<&'a Bound<'py, PyAny>>,
    pub nullspace_gain: Option<f64>,
}

/// IkOptions from the keyword arguments (unset ones keep `IkOptions::default()`), validated.
pub fn options(model: &Model, kw: IkKwargs<'_, '_>) -> PyResult<IkOptions> {
    let IkKwargs {
        eps_omega,
        eps_v,
        max_iterations,
        damping,
        error_damping,
        max_step,
        restarts,
        rng_seed,
        frame,
        task,
        orientation_weight,
        respect_limits,
        nullspace,
        nullspace_gain,
    } = kw;
    let mut o = IkOptions::default();
    if let Some(x) = eps_omega {
        o.eps_omega = x;
    }
    if let Some(x) = eps_v {
        o.eps_v = x;
    }
    if let Some(x) = max_iterations {
        o.max_iterations = x;
    }
    if let Some(x) = damping {
        o.damping = x;
    }
    if let Some(x) = error_damping {
        o.error_damping = x;
    }
    if let Some(x) = max_step {
        o.max_step = x;
    }
    if let Some(x) = restarts {
        o.restarts = x;
    }
    if let Some(x) = rng_seed {
        o.seed = x;
    }
    if let Some(x) = respect_limits {
        o.respect_limits = x;
    }
    o.frame = match frame {
        None | Some("space") => IkFrame::Space,
        Some("body") => IkFrame::Body,
        Some(f) => return Err(PyValueError::new_err(format!("frame: expected 'space' or 'body', got {f:?}"))),
    };
    o.task = match (task, orientation_weight) {
        (None | Some("full"), None) => IkTask::Full,
        (Some("position_only"), None) => IkTask::PositionOnly,
        (Some("weighted"), w) => IkTask::Weighted { orientation_weight: w.unwrap_or(1.0) },
        (None, Some(w)) => IkTask::Weighted { orientation_weight: w },
        (Some(t @ ("full" | "position_only")), Some(_)) => {
            return Err(PyValueError::new_err(format!(
                "orientation_weight only applies to task='weighted', not {t:?}"
            )));
        }
        (Some(t), _) => {
            return Err(PyValueError::new_err(format!(
                "task: expected 'full', 'position_only' or 'weighted', got {t:?}"
            )));
        }
    };
    let gain = nullspace_gain.unwrap_or(NullSpace::DEFAULT_GAIN);
    o.nullspace = match nullspace {
        None => None,
        Some(x) if x.is_none() => None,
        Some(x) => {
            if let Ok(s) = x.extract::<String>() {
                if s != "mid_range" {
                    return Err(PyValueError::new_err(format!(
                        "nullspace: expected None, 'mid_range' or a preferred joint vector, got {s:?}"
                    )));
                }
                let mut ns = NullSpace::mid_range(model);
                ns.gain = gain;
                Some(ns)
            } else {
                let a = array(x, "nullspace")?.expect(&[model.dof()])?;
                Some(NullSpace::new(a.slice().to_vec(), gain))
            }
        }
    };
    o.validate(model).map_err(|e| map_error(e, false))?;
    Ok(o)
}

fn not_converged(best: IkSolution) -> PyErr {
    let msg = IkError::NotConverged { best: best.clone() }.to_string();
    let err = errors::new(Kind::NotConverged, msg);
    Python::attach(|py| {
        let attrs: Vec<(&str, Py<PyAny>)> = vec![
            ("joints", vec1(py, &best.joints).unbind()),
            (
                "residual",
                (best.error_omega, best.error_v).into_pyobject(py).map(|t| t.into_any().unbind()).unwrap_or(py.None()),
            ),
            ("iterations", best.iterations.into_pyobject(py).map(|t| t.into_any().unbind()).unwrap_or(py.None())),
            ("result", Py::new(py, IkResult { sol: best.clone() }).map(|r| r.into_any()).unwrap_or(py.None())),
        ];
        errors::with_attrs(err, &attrs)
    })
}

/// Maps an IK error: NotConvergedError, InvalidInputError (target, options), or the core
/// error's own kind for a bad seed.
pub fn map_error(e: IkError, _batch: bool) -> PyErr {
    match e {
        IkError::NotConverged { best } => not_converged(best),
        IkError::Input(c) => errors::core_with_context(&c, "seed"),
        IkError::InvalidTarget => errors::invalid_input(e.to_string()),
        IkError::InvalidOptions(_) => errors::invalid_input(e.to_string()),
        #[allow(unreachable_patterns)]
        other => errors::new(Kind::Poe, other.to_string()),
    }
}

/// The Python result of one solve.
pub fn result(r: Result<IkSolution, IkError>, raise_on_failure: bool) -> PyResult<IkResult> {
    match r {
        Ok(sol) => Ok(IkResult { sol }),
        Err(IkError::NotConverged { best }) if !raise_on_failure => Ok(IkResult { sol: best }),
        Err(e) => Err(map_error(e, false)),
    }
}

/// Solves every target in parallel with the GIL released. `seeds` is one shared seed (n) or one
/// per target (N·n).
pub fn solve_batch(
    py: Python<'_>,
    model: &Model,
    targets: &[Pose],
    seeds: &[f64],
    opts: &IkOptions,
) -> PyResult<IkBatchResult> {
    let n = model.dof();
    let shared = seeds.len() == n;
    let results: Vec<Result<IkSolution, IkError>> = py.detach(|| {
        targets
            .par_iter()
            .enumerate()
            .with_min_len(4)
            .map_init(
                || Data::new(model),
                |d, (k, t)| {
                    let seed = if shared { seeds } else { &seeds[k * n..(k + 1) * n] };
                    ik(model, d, t, seed, opts)
                },
            )
            .collect()
    });
    let mut sols = Vec::with_capacity(results.len());
    for (k, r) in results.into_iter().enumerate() {
        match r {
            Ok(s) => sols.push(s),
            Err(IkError::NotConverged { best }) => sols.push(best),
            Err(IkError::Input(c)) => return Err(errors::core_with_context(&c, &format!("seeds[{k}]"))),
            Err(e) => return Err(errors::invalid_input(format!("targets[{k}]: {e}"))),
        }
    }
    Ok(IkBatchResult { dof: n, sols })
}
