//! `Plan`: a joint trajectory with its torques, poses and the library's typed metrics (a plan
//! from `plan()`, or a simulated motion from `simulate()`), with CSV and MCAP writers.

use super::values::value_to_py;
use crate::convert::{from_vec, poses_to_py, vec1};
use crate::errors::{self, Kind, guard};
use crate::robot::Robot;
use poe_ik::collision::Scene;
use poe_ik::plan::Plan as RustPlan;
use poe_io::mcap::{McapError, McapMeta, write_plan};
use pyo3::exceptions::PyIOError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{Map, Value};
use std::path::PathBuf;

/// MCAP header library of the files the wheel writes.
const LIBRARY: &str = concat!("poe_py/", env!("CARGO_PKG_VERSION"));

/// A planned joint trajectory: N samples of n joints with torques, poses and metrics.
#[pyclass(module = "poe_py._poe", frozen)]
pub struct Plan {
    pub plan: RustPlan,
    pub robot: Py<Robot>,
    /// The library's metrics document (`poe plan --json` without the CLI's keys).
    pub metrics: Map<String, Value>,
    /// What the MCAP `metrics` record holds (the metrics, and DQN-IK's action histogram).
    pub mcap_metrics: Map<String, Value>,
    pub scene: Option<Scene>,
    /// The arguments as given, for the MCAP `poe` record.
    pub options: Value,
    /// The library request, for the MCAP `poe` record.
    pub request: Value,
    pub seed: Option<u64>,
    pub clearance: Option<Vec<f64>>,
    /// A simulation's reference plan.
    pub reference: Option<Py<Plan>>,
}

/// The Python exception of a failed write: OSError for the file system, InvalidInputError for
/// an inconsistent plan, PoeError otherwise.
fn write_error(e: McapError) -> PyErr {
    match e {
        McapError::Write { .. } => PyIOError::new_err(e.to_string()),
        McapError::InvalidPlan { .. } => errors::invalid_input(e.to_string()),
        _ => errors::new(Kind::Poe, e.to_string()),
    }
}

impl Plan {
    /// The MCAP metadata of this plan: the robot's, the seed, the arguments and the metrics.
    fn mcap_meta(&self, robot: &poe_ik::Robot) -> McapMeta {
        let mut meta = McapMeta::for_robot(robot, LIBRARY);
        meta.seed = self.seed;
        meta.options = self.options.clone();
        meta.request = self.request.clone();
        meta.extra_metrics = self.mcap_metrics.clone();
        meta
    }

    /// The wheel's `Plan` of a planner result: `planned` for `robot`, with the arguments as given
    /// (`options`), the library request serialized (`request`), the seed if the method used one
    /// and the scene planned against.
    pub fn from_planned(
        planned: poe_ik::planner::Planned,
        robot: Py<Robot>,
        options: Value,
        request: Value,
        seed: Option<u64>,
        scene: Option<Scene>,
    ) -> Plan {
        Plan {
            mcap_metrics: planned.mcap_metrics(),
            metrics: planned.metrics.to_json(),
            plan: planned.plan,
            robot,
            seed,
            options,
            request,
            clearance: planned.clearance,
            scene,
            reference: None,
        }
    }
}

#[pymethods]
impl Plan {
    /// Sample times [s], (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec1(py, &self.plan.trajectory.t)
    }
    /// Joint positions θ [rad or m], (N, n).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.plan.trajectory;
        from_vec(py, t.q.clone(), &[t.len(), t.dof])
    }
    /// Joint velocities θ̇, (N, n).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.plan.trajectory;
        from_vec(py, t.qd.clone(), &[t.len(), t.dof])
    }
    /// Joint accelerations θ̈, (N, n).
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.plan.trajectory;
        from_vec(py, t.qdd.clone(), &[t.len(), t.dof])
    }
    /// Inverse-dynamics torques τ = RNEA(θ, θ̇, θ̈) [N·m], (N, n).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.plan.trajectory;
        from_vec(py, self.plan.tau.clone(), &[t.len(), t.dof])
    }
    /// Tool poses reached, T_sb(θ_k), (N, 4, 4).
    #[getter]
    fn tool_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        poses_to_py(py, &self.plan.achieved)
    }
    /// Desired tool poses T_sd(t_k), (N, 4, 4).
    #[getter]
    fn desired_pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        poses_to_py(py, &self.plan.desired)
    }
    /// The planner: "nr", "si-poe", "csa" or "dqn".
    #[getter]
    fn method(&self) -> &str {
        &self.plan.method
    }
    /// How θ̇ and θ̈ were computed: "exact" or "bezier"; "finite-difference" for method="dqn"
    /// (differences of the waypoints' joints).
    #[getter]
    fn derivatives(&self) -> String {
        self.metrics.get("derivatives").and_then(|v| v.as_str()).unwrap_or("exact").to_string()
    }
    /// Joint names, in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.plan.joint_names.clone()
    }
    /// The robot planned for.
    #[getter]
    fn robot(&self, py: Python<'_>) -> Py<Robot> {
        self.robot.clone_ref(py)
    }
    /// Whether an obstacle scene was given.
    #[getter]
    fn has_obstacles(&self) -> bool {
        self.scene.is_some()
    }
    /// What to check before sending the plan to a robot, the keys of `poe plan --json` (without
    /// its "obstacles" and "outputs"; `poe simulate --json` for a simulation): schema_version,
    /// method, robot, derivatives, samples, duration_s, max_position_error_m,
    /// mean_position_error_m, max_orientation_error_rad (None for position-only paths),
    /// min_joint_limit_margin (None without limits; negative: violated), peak_joint_speed (n,),
    /// peak_speed_ratio, peak_torque (n,), peak_torque_ratio (ratios are peak / limit),
    /// within_limits, compute_time_s, final_joints (n,), bezier_maape (n,) (Eq. 3.20) with
    /// derivatives="bezier", min_clearance_m (to the obstacles; None without), then the method's
    /// own (poe_ik::planner::metrics):
    /// - "si-poe": mode, margin_m, min_clearance_at (dict), min_virtual_point_distance_m,
    ///   backtracks, total_iterations, total_evaluations, max_step_speed_ratio.
    /// - "csa": solver ("pso", "q-learning" or "dqn"), csa_angles_rad (3,) (Eq. 4.4–4.7),
    ///   fitness and start_fitness (E of Eq. 4.12 [m]), fitness_samples, iterations,
    ///   evaluations, converged, fit_time_s (included in compute_time_s) and
    ///   max_bezier_deviation_m (the cost of the constant screw against the Bézier path).
    /// - "dqn": mode, actions, gradient_steps, greedy_actions, greedy_improving_actions,
    ///   max_fitness, goal_fitness, final_epsilon, joint_action_counts (n, 3) int64 (per joint
    ///   −/0/+), top_actions (the 10 most used: dicts with action, signs (n,) int64 and count);
    ///   the whole 3ⁿ-entry histogram is `action_histogram`.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.metrics {
            d.set_item(k, value_to_py(py, v)?)?;
        }
        Ok(d)
    }

    /// DQN-IK: uses of each of the 3ⁿ actions, (3ⁿ,) int64 (digit j of the index in base 3 is
    /// joint j's move, 0 = −δθ, 1 = hold, 2 = +δθ, joint 1 the least significant); None for the
    /// other methods.
    #[getter]
    fn action_histogram(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        match self.mcap_metrics.get("action_histogram") {
            Some(v) => value_to_py(py, v),
            None => Ok(py.None()),
        }
    }

    /// Signed distance of the robot's collision geometry to the nearest obstacle per sample [m]
    /// (inf where no part is near any), (N,); None without obstacles.
    #[getter]
    fn clearance<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.clearance.as_ref().map(|c| vec1(py, c))
    }

    /// For a simulation: the NR plan of the task it tracked (None without a task); None for a
    /// plan.
    #[getter]
    fn reference(&self, py: Python<'_>) -> Option<Py<Plan>> {
        self.reference.as_ref().map(|r| r.clone_ref(py))
    }

    /// Writes every sample as CSV: t,q1..qn,qd1..qdn,qdd1..qddn,tau1..taun,x,y,z (SI units;
    /// x, y, z the tool position reached, in {s}), as `poe plan --csv`.
    fn to_csv(&self, path: PathBuf) -> PyResult<()> {
        guard(|| {
            // The io error's kind picks the OSError subclass; the message names the file.
            let named =
                |e: std::io::Error| std::io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display()));
            let f = std::fs::File::create(&path).map_err(named)?;
            let mut w = std::io::BufWriter::new(f);
            poe_io::csv::write_plan(&self.plan, &mut w).map_err(named)?;
            std::io::Write::flush(&mut w).map_err(named)?;
            Ok(())
        })
    }

    /// Writes the plan as an MCAP file for Foxglove and ROS 2 tools (poe_io::mcap::write_plan,
    /// layout "poe-mcap/1", atomically): /joint_states (sensor_msgs/msg/JointState, CDR) per
    /// sample, /joint_trajectory once, /robot_description, /tf, /tool_pose, /desired_path and
    /// /obstacles (with an obstacle scene) as Foxglove JSON, the robot.urdf attachment and the
    /// 'poe' and 'metrics' metadata records. Log time = trajectory time (t = 0 is log time 0).
    /// Returns (bytes, messages) written. Raises OSError when the file cannot be written.
    fn to_mcap(&self, py: Python<'_>, path: PathBuf) -> PyResult<(u64, u64)> {
        guard(|| {
            let robot = self.robot.bind(py).get();
            let meta = self.mcap_meta(&robot.robot);
            let written = py
                .detach(|| write_plan(&path, &robot.robot.model, &self.plan, self.scene.as_ref(), &meta))
                .map_err(write_error)?;
            Ok((written.bytes, written.messages))
        })
    }

    /// Writes a self-contained HTML page that animates the plan in 3D (the arm's link shapes,
    /// the obstacles, the desired and the actual tool path, the clearance) with plots of θ, θ̇, τ
    /// and their limits: the page of `poe plan --html` and `poe view`, made from this plan's
    /// MCAP file (written in memory), atomically. Returns the page's size in bytes. Raises
    /// OSError when the file cannot be written.
    fn to_html(&self, py: Python<'_>, path: PathBuf) -> PyResult<usize> {
        guard(|| {
            let robot = self.robot.bind(py).get();
            let meta = self.mcap_meta(&robot.robot);
            py.detach(|| -> Result<usize, McapError> {
                let bytes =
                    poe_io::mcap::plan_bytes(&path, &robot.robot.model, &self.plan, self.scene.as_ref(), &meta)?;
                let html = poe_io::view::html_of_bytes(&bytes, &path)?;
                poe_io::view::write_html(&path, &html)?;
                Ok(html.len())
            })
            .map_err(write_error)
        })
    }

    fn __len__(&self) -> usize {
        self.plan.trajectory.len()
    }

    fn __repr__(&self) -> String {
        let m = &self.plan.metrics;
        format!(
            "Plan(method={:?}, samples={}, duration_s={}, max_position_error_m={:.3e}, within_limits={})",
            self.plan.method,
            m.samples,
            m.duration_s,
            m.max_position_error_m,
            if m.within_limits { "True" } else { "False" }
        )
    }
}
