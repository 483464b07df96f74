//! `Robot`: a poe-core `Model` with its names, constructors, properties, and the kinematics,
//! dynamics and IK calls in single and batch form. Every method converts its arguments, calls
//! the library, and converts the result back.

use crate::convert::{
    array, check_output, new_array, opt_array, pose_arg, pose_from_slice, pose_to_py, vec1, vec3_arg, write_pose,
};
use crate::errors::guard;
use crate::ik::{self, IkBatchResult, IkResult};

mod eval;
mod mr;
pub(crate) mod screws;
mod urdf;

use eval::{Lanes, check_finite, copy_into, default_gravity, f_tip_input, kind_name, pose_input, write_jacobian};
use nalgebra::Vector6;
use poe_core::{Data, Environment, Pose};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;

/// A serial chain: screw axes, home poses, limits and inertias (a validated poe-core `Model`).
///
/// Conventions: twists are (ω, v) and wrenches (m, f), angular part first; poses are 4×4
/// homogeneous float64 arrays [[R, p], [0, 0, 0, 1]] in the space frame {s}; SI units (rad, m,
/// kg, s, N, N·m). Every method that takes joint vectors of shape (n,) also takes a batch of
/// shape (N, n) and then returns results with a leading N; batches run in Rust on all cores with
/// the GIL released. Arguments of shape (n,) next to (N, n) ones are shared by every row.
#[pyclass(module = "poe_py._poe", frozen)]
pub struct Robot {
    /// The library's robot: model, names, origin, collision geometry.
    pub robot: Box<poe_ik::Robot>,
    data: Mutex<Box<Data>>,
}

#[pymethods]
impl Robot {
    // ---------------------------------------------------------------- constructors

    /// The 7-DoF Rethink Sawyer of the dissertation (poe_core::robots::sawyer): screw axes of
    /// Eq. 1.13–1.14, tool home pose M of Eq. 1.15 (the link-7 CG frame), masses, CG frames and
    /// inertias of Tables 1.1–1.2, joint limits of the official URDF.
    #[staticmethod]
    fn sawyer() -> PyResult<Robot> {
        guard(|| Ok(Robot::new(poe_ik::Robot::sawyer())))
    }

    /// Loads the chain from link `base` (default: the root) to `tip` (default: the end of the
    /// longest chain) of a URDF file (poe_io::urdf::load_file); fixed joints are folded into
    /// their links, the tool frame is the tip link. Joints off the chain are locked (at 0, or
    /// `lock={"joint": value}`, the CLI's `--lock`), their subtrees' mass merged onto the chain.
    /// `<collision>` meshes become convex hulls (cached); `package://PKG/…` URIs resolve from
    /// `package_paths` (`--package-path`), ROS_PACKAGE_PATH, then the URDF's directory tree; a
    /// mesh not found or unreadable becomes a capsule, with a note. `srdf` (`--srdf`): its
    /// <disable_collisions> pairs are never checked for self-collision (default: adjacent links
    /// and the pairs in contact at θ = 0 clamped into the limits). `notes` says all of this.
    /// InvalidInputError: unreadable or invalid file or SRDF (naming the line), unknown link, bad
    /// lock; InvalidModelError: a chain poe cannot represent. Read with the GIL released.
    #[staticmethod]
    #[pyo3(signature = (path, base=None, tip=None, lock=None, package_paths=None, srdf=None))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        base: Option<&str>,
        tip: Option<&str>,
        lock: Option<std::collections::BTreeMap<String, f64>>,
        package_paths: Option<Vec<std::path::PathBuf>>,
        srdf: Option<std::path::PathBuf>,
    ) -> PyResult<Robot> {
        urdf::from_file(py, &path, base, tip, urdf::options(lock, package_paths, srdf))
    }

    /// As `from_urdf`, from the URDF text itself (relative and package:// mesh URIs resolve
    /// from `package_paths`, ROS_PACKAGE_PATH and the working directory).
    #[staticmethod]
    #[pyo3(signature = (text, base=None, tip=None, lock=None, package_paths=None, srdf=None))]
    fn from_urdf_str(
        text: &str,
        base: Option<&str>,
        tip: Option<&str>,
        lock: Option<std::collections::BTreeMap<String, f64>>,
        package_paths: Option<Vec<std::path::PathBuf>>,
        srdf: Option<std::path::PathBuf>,
    ) -> PyResult<Robot> {
        urdf::from_text(text, base, tip, urdf::options(lock, package_paths, srdf))
    }

    /// A chain from its space screw axes and tool home pose (poe_core::Model::new).
    ///
    /// - S: (n, 6), row i the space screw axis S_i = (ω, v) of joint i at θ = 0. A row with
    ///   ω = 0 is a prismatic joint (‖v‖ = 1), any other a revolute one (‖ω‖ = 1, zero pitch
    ///   ω·v = 0). Non-unit or pitched axes raise InvalidModelError (poe_py.mr rescales
    ///   non-unit axes for MR's functions; screw joints are not supported).
    /// - M: (4, 4), the tool home pose in {s}; may be None when Mlist is given (then it is
    ///   M_01·…·M_n,n+1).
    /// - Mlist: (n + 1, 4, 4), MR's relative CG home frames M_{i-1,i} (M_01 … M_n,n+1), and
    ///   Glist: (n, 6, 6), MR's spatial inertias G_i = diag(I_b, m·1) in those CG frames. Give
    ///   both or neither; with them, M must equal M_01·…·M_n,n+1 (to 1e-6).
    ///   Without them the model is kinematic only and gets **unit inertias**: every link has
    ///   G_i = 1₆ (1 kg, 1 kg·m² about each axis) with its CG frame at M. Dynamics then run but
    ///   describe no real robot.
    /// - joint_limits: (n, 2) [lower, upper] or (n, 4) [lower, upper, velocity, effort];
    ///   default none (±∞).
    /// - joint_names: n names (default "joint1", …); name: the robot's name.
    #[staticmethod]
    #[pyo3(signature = (S, M=None, Mlist=None, Glist=None, joint_limits=None, joint_names=None, name="robot"))]
    #[allow(non_snake_case)]
    fn from_screws(
        S: &Bound<'_, PyAny>,
        M: Option<&Bound<'_, PyAny>>,
        Mlist: Option<&Bound<'_, PyAny>>,
        Glist: Option<&Bound<'_, PyAny>>,
        joint_limits: Option<&Bound<'_, PyAny>>,
        joint_names: Option<Vec<String>>,
        name: &str,
    ) -> PyResult<Robot> {
        screws::from_screws(S, M, Mlist, Glist, joint_limits, joint_names, name)
    }

    // ---------------------------------------------------------------- properties

    /// The robot's name.
    #[getter]
    fn name(&self) -> &str {
        &self.robot.name
    }
    /// Where the model came from: "built-in", "urdf:<path>", "urdf:<string>" or "model" (from
    /// screw axes).
    #[getter]
    fn source(&self) -> String {
        self.robot.source.describe()
    }
    /// Number of joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.robot.model.dof()
    }
    /// Joint names, in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.robot.joint_names.clone()
    }
    /// "revolute" or "prismatic" per joint.
    #[getter]
    fn joint_kinds(&self) -> Vec<&'static str> {
        self.robot.model.joints().iter().map(|j| kind_name(j.kind)).collect()
    }
    /// Link names (link i moves with joint i).
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.robot.model.links().iter().map(|l| l.name.as_str().to_string()).collect()
    }
    /// Names of the frames `fk_all` returns: the link CG frames, then any extra frames.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.robot.model.frames().iter().map(|f| f.name.as_str().to_string()).collect()
    }
    /// The URDF base link (None for other models).
    #[getter]
    fn base_link(&self) -> Option<String> {
        self.robot.base.clone()
    }
    /// The URDF tip link, the tool frame (None for other models).
    #[getter]
    fn tip_link(&self) -> Option<String> {
        self.robot.tip.clone()
    }
    /// What the URDF loader decided that a user may want to know.
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.robot.notes.clone()
    }
    /// The URDF's movable joints off the chain and the values they are locked at, as
    /// (name, value) pairs in file order ([] for other models).
    #[getter]
    fn locked(&self) -> Vec<(String, f64)> {
        self.robot.locked.iter().map(|l| (l.name.clone(), l.value)).collect()
    }
    /// The collision shapes, one dict per part (as `poe model --json`'s "shapes"): link, body,
    /// kind, sizes or vertex count, mesh (the file it was read from) and fallback (a capsule
    /// standing in for a mesh that could not be found or read).
    fn shapes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        urdf::shapes(py, &self.robot)
    }
    /// Part `i`'s convex hull at θ = 0 in {s}: (vertices (N, 3), face planes (M, 4) as (n, d)
    /// with n·x ≤ d inside); None for a primitive part. Raises IndexError for a bad `i`.
    fn shape_hull<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>> {
        urdf::shape_hull(py, &self.robot, i)
    }
    /// Space screw axes S_i, shape (n, 6), rows (ω, v) in {s} at θ = 0 (MR's Slist is its
    /// transpose).
    #[getter]
    fn screw_axes<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let n = self.robot.model.dof();
        new_array(py, &[n, 6], |o| {
            for i in 0..n {
                copy_into(&mut o[6 * i..6 * i + 6], self.robot.model.space_screw(i).as_slice());
            }
        })
    }
    /// Body screw axes B_i = Ad_{M⁻¹} S_i, shape (n, 6), rows (ω, v) in the tool frame at θ = 0.
    #[getter]
    fn body_screw_axes<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let n = self.robot.model.dof();
        new_array(py, &[n, 6], |o| {
            for i in 0..n {
                copy_into(&mut o[6 * i..6 * i + 6], self.robot.model.body_screw(i).as_slice());
            }
        })
    }
    /// Tool home pose M, (4, 4).
    #[getter]
    fn home_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        pose_to_py(py, self.robot.model.tool_home())
    }
    /// Joint limits as a dict of (n,) arrays: "lower", "upper" [rad or m], "velocity"
    /// [rad/s or m/s], "effort" [N·m or N]; missing limits are ±inf.
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let j = self.robot.model.joints();
        d.set_item("lower", vec1(py, &j.iter().map(|j| j.limits.lower).collect::<Vec<_>>()))?;
        d.set_item("upper", vec1(py, &j.iter().map(|j| j.limits.upper).collect::<Vec<_>>()))?;
        d.set_item("velocity", vec1(py, &j.iter().map(|j| j.limits.velocity).collect::<Vec<_>>()))?;
        d.set_item("effort", vec1(py, &j.iter().map(|j| j.limits.effort).collect::<Vec<_>>()))?;
        Ok(d)
    }
    /// Link masses m_i [kg], shape (links,).
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec1(py, &self.robot.model.links().iter().map(|l| l.mass).collect::<Vec<_>>())
    }
    /// Rotational inertias about each link's CG in its CG frame's axes [kg·m²], (links, 3, 3):
    /// one per link, links = n for a chain, the joint count for a tree or with mimic joints.
    #[getter]
    fn inertias<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let n = self.robot.model.joint_count();
        new_array(py, &[n, 3, 3], |o| {
            for (i, l) in self.robot.model.links().iter().enumerate() {
                for r in 0..3 {
                    for c in 0..3 {
                        o[9 * i + 3 * r + c] = l.inertia[(r, c)];
                    }
                }
            }
        })
    }
    /// Home poses M_si of the link CG frames in {s}, (links, 4, 4).
    #[getter]
    fn cg_home_poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let n = self.robot.model.joint_count();
        new_array(py, &[n, 4, 4], |o| {
            for (i, l) in self.robot.model.links().iter().enumerate() {
                write_pose(&mut o[16 * i..16 * i + 16], &l.cg_home);
            }
        })
    }
    /// Spatial inertias G_i = diag(I_b, m·1) in the CG frames, (links, 6, 6), rows (ω, v).
    #[getter]
    fn spatial_inertias<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let n = self.robot.model.joint_count();
        new_array(py, &[n, 6, 6], |o| {
            for i in 0..n {
                let g = self.robot.model.spatial_inertia_cg(i).to_matrix();
                for r in 0..6 {
                    for c in 0..6 {
                        o[36 * i + 6 * r + c] = g[(r, c)];
                    }
                }
            }
        })
    }
    /// Total mass [kg].
    #[getter]
    fn total_mass(&self) -> f64 {
        self.robot.model.total_mass()
    }

    /// The model in Modern Robotics' form: (Mlist (n+1, 4, 4), Glist (n, 6, 6), Slist (6, n)),
    /// Mlist the relative CG home frames M_{i-1,i} ending with the tool seen from the last CG
    /// frame, Glist the CG-frame spatial inertias, Slist the space screw axes as columns.
    #[allow(non_snake_case)]
    fn to_mr<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        mr::to_mr(py, &self.robot.model, self.spatial_inertias(py))
    }

    /// The model as URDF text, with the robot's collision geometry as <collision> elements
    /// (poe_io::urdf::to_urdf_with_geometry; loading it back gives the same geometry).
    #[pyo3(signature = (robot_name=None))]
    fn to_urdf(&self, robot_name: Option<&str>) -> PyResult<String> {
        guard(|| {
            let r = &self.robot;
            Ok(poe_io::urdf::to_urdf_with_geometry(&r.model, robot_name.unwrap_or(&r.name), &r.geometry))
        })
    }

    /// Every joint of the model's tree, mimic joints included, in model order (= joint_names
    /// for a chain without mimic joints); expand_positions gives their values.
    #[getter]
    fn all_joint_names(&self) -> Vec<String> {
        self.robot.all_joint_names()
    }
    /// The mimic joints as (name, master, multiplier, offset): θ = multiplier·θ_master + offset
    /// (URDF <mimic>); they are not degrees of freedom. [] without mimic joints.
    #[getter]
    fn mimic_joints(&self) -> Vec<(String, String, f64, f64)> {
        self.robot.mimic_joints()
    }
    /// Every joint's position, mimic joints included (θ = multiplier·θ_master + offset), in the
    /// order of all_joint_names: q (n,) → (J,), (N, n) → (N, J).
    fn expand_positions<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let q = array(q, "q")?;
            let j = self.robot.model.joint_count();
            self.eval(py, &[(&q, self.robot.model.dof())], &[j], "the joint positions", |m, _d, x, o| {
                m.expand_positions(x[0], o)?;
                Ok(())
            })
        })
    }

    /// Whether q (n,) lies within the position limits.
    fn within_limits(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        let q = array(q, "q")?.expect(&[self.robot.model.dof()])?;
        Ok(self.robot.model.within_limits(q.slice()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={}, source={:?})",
            self.robot.name,
            self.robot.dof(),
            self.robot.source.describe()
        )
    }

    // ---------------------------------------------------------------- kinematics

    /// Tool pose T_sb(θ) = e^{[S_1]θ_1}⋯e^{[S_n]θ_n} M (space PoE), (4, 4); q (n,) → (4, 4),
    /// (N, n) → (N, 4, 4).
    fn fk_space<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let q = array(q, "q")?;
            let lanes = self.lanes(Lanes::Fk);
            lanes.eval(py, &[(&q, self.robot.model.dof())], &[4, 4], "T_sb (the tool pose)", |m, d, x, o| {
                write_pose(o, &m.fk_space(d, x[0])?);
                Ok(())
            })
        })
    }

    /// Tool pose T_sb(θ) = M e^{[B_1]θ_1}⋯e^{[B_n]θ_n} (body PoE; same pose as fk_space by
    /// another algorithm); q (n,) → (4, 4), (N, n) → (N, 4, 4).
    fn fk_body<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let q = array(q, "q")?;
            self.eval(py, &[(&q, self.robot.model.dof())], &[4, 4], "T_sb (the tool pose)", |m, _d, x, o| {
                write_pose(o, &m.fk_body(x[0])?);
                Ok(())
            })
        })
    }

    /// Poses in {s} of every frame in `frame_names` (link CG frames, then extra frames);
    /// q (n,) → (F, 4, 4), (N, n) → (N, F, 4, 4).
    fn fk_all<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let q = array(q, "q")?;
            let f = self.robot.model.frames().len();
            self.eval(py, &[(&q, self.robot.model.dof())], &[f, 4, 4], "T (the frame poses)", |m, d, x, o| {
                m.fk_all(d, x[0])?;
                for (k, t) in d.frame_poses().iter().enumerate() {
                    write_pose(&mut o[16 * k..16 * k + 16], t);
                }
                Ok(())
            })
        })
    }

    /// Space Jacobian J_s(θ), (6, n): rows (ω, v) in {s}, V_s = J_s θ̇; q (N, n) → (N, 6, n).
    fn jacobian_space<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let q = array(q, "q")?;
            let n = self.robot.model.dof();
            self.lanes(Lanes::Jacobian).eval(py, &[(&q, n)], &[6, n], "J_s", |m, d, x, o| {
                write_jacobian(o, &m.jacobian_space(d, x[0])?, n);
                Ok(())
            })
        })
    }

    /// Body Jacobian J_b(θ) = Ad_{T_sb⁻¹} J_s, (6, n): rows (ω, v) in the tool frame,
    /// V_b = J_b θ̇; q (N, n) → (N, 6, n).
    fn jacobian_body<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let q = array(q, "q")?;
            let n = self.robot.model.dof();
            self.eval(py, &[(&q, n)], &[6, n], "J_b", |m, d, x, o| {
                write_jacobian(o, &m.jacobian_body(d, x[0])?, n);
                Ok(())
            })
        })
    }

    /// J̇_s(θ, θ̇), (6, n), rows (ω, v) in {s}; batch (N, n) → (N, 6, n).
    fn jacobian_dot_space<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let (q, qd) = (array(q, "q")?, array(qd, "qd")?);
            let n = self.robot.model.dof();
            self.eval(py, &[(&q, n), (&qd, n)], &[6, n], "dJ_s/dt", |m, d, x, o| {
                write_jacobian(o, &m.jacobian_dot_space(d, x[0], x[1])?, n);
                Ok(())
            })
        })
    }

    /// J̇_b(θ, θ̇), (6, n), rows (ω, v) in the tool frame; batch (N, n) → (N, 6, n).
    fn jacobian_dot_body<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let (q, qd) = (array(q, "q")?, array(qd, "qd")?);
            let n = self.robot.model.dof();
            self.eval(py, &[(&q, n), (&qd, n)], &[6, n], "dJ_b/dt", |m, d, x, o| {
                write_jacobian(o, &m.jacobian_dot_body(d, x[0], x[1])?, n);
                Ok(())
            })
        })
    }

    // ---------------------------------------------------------------- dynamics

    /// Inverse dynamics τ = M(θ)θ̈ + c(θ, θ̇) + g(θ) + J_bᵀF_tip + η θ̇ by recursive Newton–Euler.
    ///
    /// q, qd, qdd: (n,) [rad, rad/s, rad/s²] or (N, n); gravity: (3,) in {s} [m/s²], default
    /// (0, 0, −9.81); f_tip: (6,) or (N, 6), the wrench (m, f) the tool applies to the
    /// environment, in the tool frame (MR's Ftip); friction: viscous coefficient η ≥ 0.
    /// Returns τ (n,) [N·m] or (N, n).
    #[allow(clippy::too_many_arguments)] // the Python keyword signature
    #[pyo3(signature = (q, qd, qdd, *, gravity=None, f_tip=None, friction=0.0))]
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
        f_tip: Option<&Bound<'py, PyAny>>,
        friction: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let (q, qd, qdd) = (array(q, "q")?, array(qd, "qd")?, array(qdd, "qdd")?);
            let ft = f_tip_input(f_tip)?;
            let env = Robot::env(gravity, friction)?;
            let n = self.robot.model.dof();
            let lanes = self.lanes(Lanes::Rnea(env));
            lanes.eval(py, &[(&q, n), (&qd, n), (&qdd, n), (&ft, 6)], &[n], "tau", |m, d, x, o| {
                let env = Environment { f_tip: Vector6::from_row_slice(x[3]), ..env };
                copy_into(o, m.rnea(d, x[0], x[1], x[2], &env)?);
                Ok(())
            })
        })
    }

    /// Mass matrix M(θ) (n, n), symmetric positive definite (CRBA); q (N, n) → (N, n, n).
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let q = array(q, "q")?;
            let n = self.robot.model.dof();
            self.lanes(Lanes::Mass).eval(py, &[(&q, n)], &[n, n], "M (the mass matrix)", |m, d, x, o| {
                let mm = m.mass_matrix(d, x[0])?;
                for i in 0..n {
                    for j in 0..n {
                        o[i * n + j] = mm[(i, j)];
                    }
                }
                Ok(())
            })
        })
    }

    /// h(θ, θ̇) = RNEA(θ, θ̇, 0): Coriolis, centripetal, gravity, friction and tip-wrench
    /// torques (n,) [N·m]; batch (N, n). Arguments as `rnea`.
    #[pyo3(signature = (q, qd, *, gravity=None, f_tip=None, friction=0.0))]
    fn bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
        f_tip: Option<&Bound<'py, PyAny>>,
        friction: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let (q, qd) = (array(q, "q")?, array(qd, "qd")?);
            let ft = f_tip_input(f_tip)?;
            let env = Robot::env(gravity, friction)?;
            let n = self.robot.model.dof();
            self.eval(py, &[(&q, n), (&qd, n), (&ft, 6)], &[n], "h (the bias torques)", |m, d, x, o| {
                let env = Environment { f_tip: Vector6::from_row_slice(x[2]), ..env };
                copy_into(o, m.bias(d, x[0], x[1], &env)?);
                Ok(())
            })
        })
    }

    /// Gravity torques g(θ) (n,) [N·m] under gravity (3,) [m/s²] (default (0, 0, −9.81));
    /// batch (N, n) (MR's GravityForces).
    #[pyo3(signature = (q, gravity=None))]
    fn gravity_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let q = array(q, "q")?;
            let g = vec3_arg(gravity, "gravity", default_gravity())?;
            self.eval(
                py,
                &[(&q, self.robot.model.dof())],
                &[self.robot.model.dof()],
                "g (the gravity torques)",
                |m, d, x, o| {
                    copy_into(o, m.gravity_torques(d, x[0], &g)?);
                    Ok(())
                },
            )
        })
    }

    /// Coriolis and centripetal torques c(θ, θ̇) (n,) [N·m] (no gravity, tip wrench or
    /// friction; MR's VelQuadraticForces); batch (N, n).
    fn velocity_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let (q, qd) = (array(q, "q")?, array(qd, "qd")?);
            let n = self.robot.model.dof();
            self.eval(py, &[(&q, n), (&qd, n)], &[n], "c (the velocity torques)", |m, d, x, o| {
                copy_into(o, m.velocity_torques(d, x[0], x[1])?);
                Ok(())
            })
        })
    }

    /// J_bᵀ(θ) F_tip (n,) [N·m]: the torques that make the tool apply the wrench f_tip (6,)
    /// = (m, f) in the tool frame (MR's EndEffectorForces); batch (N, n), f_tip (6,) or (N, 6).
    fn tip_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        f_tip: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let (q, ft) = (array(q, "q")?, array(f_tip, "f_tip")?);
            let n = self.robot.model.dof();
            self.eval(py, &[(&q, n), (&ft, 6)], &[n], "J_b^T F_tip (the tip torques)", |m, d, x, o| {
                copy_into(o, m.tip_torques(d, x[0], &Vector6::from_row_slice(x[1]))?);
                Ok(())
            })
        })
    }

    /// Forward dynamics θ̈ = M(θ)⁻¹(τ − h(θ, θ̇) − J_bᵀF_tip) (n,) [rad/s²]; batch (N, n).
    /// Arguments as `rnea` with tau (n,) or (N, n) [N·m] in place of qdd. Raises
    /// InvalidModelError if M(θ) is singular (massless end links).
    #[allow(clippy::too_many_arguments)] // the Python keyword signature
    #[pyo3(signature = (q, qd, tau, *, gravity=None, f_tip=None, friction=0.0))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        gravity: Option<&Bound<'py, PyAny>>,
        f_tip: Option<&Bound<'py, PyAny>>,
        friction: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let (q, qd, tau) = (array(q, "q")?, array(qd, "qd")?, array(tau, "tau")?);
            let ft = f_tip_input(f_tip)?;
            let env = Robot::env(gravity, friction)?;
            let n = self.robot.model.dof();
            self.eval(py, &[(&q, n), (&qd, n), (&tau, n), (&ft, 6)], &[n], "qdd", |m, d, x, o| {
                let env = Environment { f_tip: Vector6::from_row_slice(x[3]), ..env };
                copy_into(o, m.forward_dynamics(d, x[0], x[1], x[2], &env)?);
                Ok(())
            })
        })
    }

    /// One classical RK4 step of the forward dynamics over dt [s] with τ held constant:
    /// returns (q, qd) at t + dt, each (n,). Single state only.
    #[allow(clippy::too_many_arguments)] // the Python keyword signature
    #[pyo3(signature = (q, qd, tau, dt, *, gravity=None, f_tip=None, friction=0.0))]
    fn rk4_step<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        dt: f64,
        gravity: Option<&Bound<'py, PyAny>>,
        f_tip: Option<&Bound<'py, PyAny>>,
        friction: f64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        guard(|| {
            let n = self.robot.model.dof();
            let (q, qd, tau) =
                (array(q, "q")?.expect(&[n])?, array(qd, "qd")?.expect(&[n])?, array(tau, "tau")?.expect(&[n])?);
            let mut env = Robot::env(gravity, friction)?;
            env.f_tip = crate::convert::vec6_arg(f_tip, "f_tip", Vector6::zeros())?;
            let (mut qv, mut qdv) = (q.slice().to_vec(), qd.slice().to_vec());
            self.with_data(|d| self.robot.model.rk4_step(d, &mut qv, &mut qdv, tau.slice(), &env, dt))
                .map_err(|e| self.rk4_error(&e, [q.slice(), qd.slice(), tau.slice()], &env))?;
            check_output(&qv, 0, "q (after the step)")?;
            check_output(&qdv, 0, "qd (after the step)")?;
            Ok((vec1(py, &qv), vec1(py, &qdv)))
        })
    }

    // ---------------------------------------------------------------- inverse kinematics

    /// Inverse kinematics of the tool (poe_ik::ik::ik): θ with T_sb(θ) = target, by damped
    /// Newton–Raphson on SE(3) with step clamping, joint limits, an optional null-space
    /// objective and random restarts.
    ///
    /// - target: (4, 4) desired tool pose T_sd in {s}.
    /// - seed: (n,) initial guess θ⁰ (default zeros); may lie outside the limits.
    /// - eps_omega [rad] / eps_v [m]: tolerances on the rotation angle of R_sbᵀR_sd and on
    ///   ‖p − p_d‖ (default 1e-6 each); max_iterations per attempt (100); damping λ floor
    ///   (1e-4) and error_damping (0.05) of λ² = damping² + error_damping·‖e‖²; max_step
    ///   ‖Δθ‖∞ per step (0.5); restarts after the seed fails (20), drawn with rng_seed.
    /// - frame: "space" (V_s, J_s; default) or "body" (V_b, J_b).
    /// - task: "full" (default), "position_only" or "weighted" (orientation rows scaled by
    ///   orientation_weight, m/rad).
    /// - respect_limits: keep θ within the position limits (True).
    /// - nullspace: None, "mid_range", or a preferred θ (n,) to approach in the null space, with
    ///   nullspace_gain in (0, 1] (0.5).
    /// - raise_on_failure: raise NotConvergedError (default) or return the best IkResult with
    ///   converged=False.
    #[pyo3(signature = (target, seed=None, *, eps_omega=None, eps_v=None, max_iterations=None, damping=None,
        error_damping=None, max_step=None, restarts=None, rng_seed=None, frame=None, task=None,
        orientation_weight=None, respect_limits=None, nullspace=None, nullspace_gain=None, raise_on_failure=true))]
    #[allow(clippy::too_many_arguments)] // the Python keyword signature
    fn ik(
        &self,
        target: &Bound<'_, PyAny>,
        seed: Option<&Bound<'_, PyAny>>,
        eps_omega: Option<f64>,
        eps_v: Option<f64>,
        max_iterations: Option<usize>,
        damping: Option<f64>,
        error_damping: Option<f64>,
        max_step: Option<f64>,
        restarts: Option<usize>,
        rng_seed: Option<u64>,
        frame: Option<&str>,
        task: Option<&str>,
        orientation_weight: Option<f64>,
        respect_limits: Option<bool>,
        nullspace: Option<&Bound<'_, PyAny>>,
        nullspace_gain: Option<f64>,
        raise_on_failure: bool,
    ) -> PyResult<IkResult> {
        guard(|| {
            let n = self.robot.model.dof();
            let kw = ik::IkKwargs {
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
            };
            let opts = ik::options(&self.robot.model, kw)?;
            let target = pose_arg(target, "target")?;
            let seed = match opt_array(seed, "seed")? {
                Some(s) => s.expect(&[n])?.slice().to_vec(),
                None => vec![0.0; n],
            };
            let r = self.with_data(|d| poe_ik::ik::ik(&self.robot.model, d, &target, &seed, &opts));
            ik::result(r, raise_on_failure)
        })
    }

    /// Batch IK: targets (N, 4, 4), seeds None (zeros), (n,) shared or (N, n); options as `ik`.
    /// Solved in parallel with the GIL released. Never raises NotConvergedError: read
    /// `converged` of the IkBatchResult (joints (N, n) hold the best iterate of each row).
    #[pyo3(signature = (targets, seeds=None, *, eps_omega=None, eps_v=None, max_iterations=None, damping=None,
        error_damping=None, max_step=None, restarts=None, rng_seed=None, frame=None, task=None,
        orientation_weight=None, respect_limits=None, nullspace=None, nullspace_gain=None))]
    #[allow(clippy::too_many_arguments)] // the Python keyword signature
    fn ik_batch(
        &self,
        py: Python<'_>,
        targets: &Bound<'_, PyAny>,
        seeds: Option<&Bound<'_, PyAny>>,
        eps_omega: Option<f64>,
        eps_v: Option<f64>,
        max_iterations: Option<usize>,
        damping: Option<f64>,
        error_damping: Option<f64>,
        max_step: Option<f64>,
        restarts: Option<usize>,
        rng_seed: Option<u64>,
        frame: Option<&str>,
        task: Option<&str>,
        orientation_weight: Option<f64>,
        respect_limits: Option<bool>,
        nullspace: Option<&Bound<'_, PyAny>>,
        nullspace_gain: Option<f64>,
    ) -> PyResult<IkBatchResult> {
        guard(|| {
            let n = self.robot.model.dof();
            let kw = ik::IkKwargs {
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
            };
            let opts = ik::options(&self.robot.model, kw)?;
            let t = pose_input(targets, "targets")?;
            let rows = match t.shape() {
                [r, 4, 4] => *r,
                _ => return Err(t.shape_error("(N, 4, 4)")),
            };
            let poses: Vec<Pose> = t
                .slice()
                .chunks(16)
                .enumerate()
                .map(|(k, s)| pose_from_slice(s, &format!("targets[{k}]")))
                .collect::<PyResult<_>>()?;
            let seeds: Vec<f64> = match opt_array(seeds, "seeds")? {
                None => vec![0.0; n],
                Some(s) => match s.single_or_batch(&[n])? {
                    None => s.slice().to_vec(),
                    Some(r) if r == rows => s.slice().to_vec(),
                    Some(r) => {
                        return Err(PyValueError::new_err(format!("seeds: {r} rows for {rows} targets")));
                    }
                },
            };
            ik::solve_batch(py, &self.robot.model, &poses, &seeds, &opts)
        })
    }
}
