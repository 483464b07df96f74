//! Choosing a solver, and planning the fitted screw motion by NR IK over the task's samples.

use super::CsaError;
use super::dqn::{DqnOptions, fit_dqn};
use super::problem::CsaMethod;
use super::problem::{CsaFit, CsaProblem, CsaProblemOptions};
use super::pso::{PsoOptions, fit_pso};
use super::q_learning::{QLearningOptions, fit_q_learning};
use crate::path::cartesian::PathLaw;
use nalgebra::Vector3;

/// The solvers of §4.2 (serde: `"pso"`, `"q-learning"` (also read as `"q"`, the CLI's
/// `--solver q`), `"dqn"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CsaSolver {
    /// [`fit_pso`].
    Pso,
    /// [`fit_q_learning`].
    #[serde(alias = "q")]
    QLearning,
    /// [`fit_dqn`].
    Dqn,
}

impl CsaSolver {
    /// All three, in the thesis's order.
    pub const ALL: [CsaSolver; 3] = [CsaSolver::Pso, CsaSolver::QLearning, CsaSolver::Dqn];

    /// The [`CsaMethod`] its fits report.
    pub fn method(self) -> CsaMethod {
        match self {
            CsaSolver::Pso => CsaMethod::Pso,
            CsaSolver::QLearning => CsaMethod::QLearning,
            CsaSolver::Dqn => CsaMethod::Dqn,
        }
    }
}

/// Options of every solver; `Default` is the thesis's values.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CsaOptions {
    pub pso: PsoOptions,
    pub q_learning: QLearningOptions,
    pub dqn: DqnOptions,
}

/// Fits θ with `solver`, its options taken from `options`, seeded by `seed`.
///
/// ```
/// use poe_core::se3::Pose;
/// use poe_ik::{path::bezier::Bezier, planners::csa::*};
/// let path = Bezier::from_points3(&[[0.0, 0.0, 0.0], [0.1, 0.1, 0.0], [0.2, 0.1, 0.05], [0.3, 0.0, 0.0]]).unwrap();
/// let problem = CsaProblem::new(Pose::IDENTITY, path).unwrap();
/// let fit = fit(&problem, CsaSolver::Pso, &CsaOptions::default(), 7).unwrap();
/// assert!(fit.fitness <= problem.direction_guess().fitness);
/// let trajectory = fit.trajectory(&problem, 10.0, problem.scaling()).unwrap();
/// assert!((trajectory.end_pose().translation - problem.p_end()).norm() < 1e-12);
/// ```
///
/// # Errors
/// As the solver's function.
pub fn fit(problem: &CsaProblem, solver: CsaSolver, options: &CsaOptions, seed: u64) -> Result<CsaFit, CsaError> {
    match solver {
        CsaSolver::Pso => fit_pso(problem, &options.pso, seed),
        CsaSolver::QLearning => fit_q_learning(problem, &options.q_learning, seed),
        CsaSolver::Dqn => fit_dqn(problem, &options.dqn, seed),
    }
}

/// A fitted CSA motion planned by NR IK.
#[derive(Clone, Debug)]
pub struct CsaPlanned {
    /// The solver's result.
    pub fit: CsaFit,
    /// The screw motion planned by NR IK ([`crate::plan::track_task`]), labelled method "csa"; its compute
    /// time includes the fit.
    pub planned: crate::plan::Finished,
    /// Samples n of the fitness E.
    pub fitness_samples: usize,
    /// Largest distance between the planned tool position and the Bézier point B(s(t)) over the
    /// plan's samples [m]: what the constant-screw constraint costs against the path.
    pub max_bezier_deviation_m: f64,
}

/// Why [`plan`] stopped.
#[derive(Debug, thiserror::Error)]
pub enum CsaPlanError {
    /// The task's path is not a Bézier curve.
    #[error("CSA fits a screw motion to a Bézier path; this task's path is {0}")]
    NotBezier(&'static str),
    /// The fit's input or options.
    #[error(transparent)]
    Csa(#[from] CsaError),
    /// Planning the screw motion (IK failure, bad start joints, non-finite rates).
    #[error(transparent)]
    Plan(#[from] crate::plan::FinishError),
}

/// Which fit [`plan`] runs: the solver, its options and the seed of its random streams.
#[derive(Clone, Copy, Debug)]
pub struct FitRequest<'a> {
    /// The solver (§4.2).
    pub solver: CsaSolver,
    /// Every solver's options (only `solver`'s are used).
    pub options: &'a CsaOptions,
    /// Seed.
    pub seed: u64,
}

/// Fits the CSA motion closest to `task`'s Bézier path (T_start = the tool pose at the task's start
/// joints, the task's time scaling, n = [`super::DEFAULT_SAMPLES`]) with the fit `request`, then plans that motion
/// over the task's duration and sample times by NR IK (full pose: the screw turns the tool).
///
/// # Errors
/// [`CsaPlanError::NotBezier`] for a line or screw task; [`CsaPlanError::Csa`] for a path the fit
/// cannot take (start mismatch, degenerate path) or bad options; [`CsaPlanError::Plan`] from the IK.
pub fn plan(
    model: &poe_core::Model,
    joint_names: Vec<String>,
    task: &crate::path::task::Task,
    env: &poe_core::Environment,
    request: &FitRequest<'_>,
    nr: &crate::plan::NrOptions,
) -> Result<CsaPlanned, CsaPlanError> {
    let FitRequest { solver, options, seed } = *request;
    let bezier = match &task.trajectory.path {
        PathLaw::Bezier(b) => b,
        PathLaw::Line { .. } => return Err(CsaPlanError::NotBezier("a straight line")),
        PathLaw::Screw { .. } => return Err(CsaPlanError::NotBezier("a screw motion")),
    };
    let mut data = poe_core::Data::new(model);
    let t_start = model
        .fk_space(&mut data, &task.start_joints)
        .map_err(|e| crate::plan::FinishError::Tracking(crate::ik::tracking::TrackingError::Input(e)))?;
    let problem = CsaProblem::with_options(
        t_start,
        bezier.clone(),
        &CsaProblemOptions { scaling: task.trajectory.scaling, ..CsaProblemOptions::default() },
    )?;
    let fitted = fit(&problem, solver, options, seed)?;
    let trajectory = fitted.trajectory(&problem, task.trajectory.duration, task.trajectory.scaling)?;
    let screw_task =
        crate::path::task::Task { trajectory, times: task.times.clone(), start_joints: task.start_joints.clone() };
    let mut planned = crate::plan::track_task(model, "csa", joint_names, &screw_task, env, nr)?;
    planned.plan.metrics.compute_time_s += fitted.compute_time_s;
    let max_bezier_deviation_m = planned
        .plan
        .achieved
        .iter()
        .zip(&planned.samples)
        .map(|(a, s)| {
            let p = bezier.eval(s.scaling.s);
            (a.translation - Vector3::new(p[0], p[1], p[2])).norm()
        })
        .fold(0.0, f64::max);
    Ok(CsaPlanned { fit: fitted, planned, fitness_samples: problem.samples(), max_bezier_deviation_m })
}
