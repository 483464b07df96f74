//! Computation buffers: everything an algorithm writes, sized once, reused on every call.
//!
//! As in Pinocchio's Model/Data split, a [`crate::Model`] is constant and a [`Data`] holds the
//! scratch (per-joint transforms, twists, wrenches, the Jacobian, the mass matrix). Create one
//! `Data` per thread with [`Data::new`] and pass it as `&mut` to every call: nothing allocates.

use crate::inertia::SpatialInertia;
use crate::model::{MAX_DOF, MAX_FRAMES, Model};
use crate::se3::{Pose, Twist, Wrench};
use nalgebra::{Const, Dyn, MatrixView, SMatrix, U1, U6, Vector3};

/// A 6 × n Jacobian view: rows (ω, v), one column per joint.
pub type JacobianView<'a> = MatrixView<'a, f64, U6, Dyn, U1, U6>;
/// An n × n view of the mass matrix.
pub type MassMatrixView<'a> = MatrixView<'a, f64, Dyn, Dyn, U1, Const<MAX_DOF>>;

/// Scratch and results for one model. See the module docs.
#[derive(Clone, Debug)]
pub struct Data {
    pub(crate) n: usize,
    /// T_{i−1,i}(θ): joint frame i seen from joint frame i−1 ({s} for i = 0).
    pub(crate) t_rel: [Pose; MAX_DOF],
    /// T_{s,j_i}(θ): joint frame i in {s}.
    pub(crate) t_sj: [Pose; MAX_DOF],
    pub(crate) tool: Pose,
    pub(crate) frames: [Pose; MAX_FRAMES],
    pub(crate) n_frames: usize,
    pub(crate) jac: SMatrix<f64, 6, MAX_DOF>,
    pub(crate) jac_dot: SMatrix<f64, 6, MAX_DOF>,
    pub(crate) vel: [Twist; MAX_DOF],
    pub(crate) acc: [Twist; MAX_DOF],
    pub(crate) force: [Wrench; MAX_DOF],
    pub(crate) tau: [f64; MAX_DOF],
    pub(crate) qdd: [f64; MAX_DOF],
    pub(crate) mass: SMatrix<f64, MAX_DOF, MAX_DOF>,
    pub(crate) chol: SMatrix<f64, MAX_DOF, MAX_DOF>,
    pub(crate) ic: [SpatialInertia; MAX_DOF],
}

impl Data {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Data {
        Data {
            n: model.dof(),
            t_rel: [Pose::IDENTITY; MAX_DOF],
            t_sj: [Pose::IDENTITY; MAX_DOF],
            tool: *model.tool_home(),
            frames: [Pose::IDENTITY; MAX_FRAMES],
            n_frames: model.frames().len(),
            jac: SMatrix::zeros(),
            jac_dot: SMatrix::zeros(),
            vel: [Twist::zeros(); MAX_DOF],
            acc: [Twist::zeros(); MAX_DOF],
            force: [Wrench::zeros(); MAX_DOF],
            tau: [0.0; MAX_DOF],
            qdd: [0.0; MAX_DOF],
            mass: SMatrix::zeros(),
            chol: SMatrix::zeros(),
            ic: [SpatialInertia::ZERO; MAX_DOF],
        }
    }

    /// Number of joints this buffer was made for.
    pub fn dof(&self) -> usize {
        self.n
    }
    /// The tool pose T_sb from the last FK call.
    pub fn tool_pose(&self) -> &Pose {
        &self.tool
    }
    /// Frame poses T_sj (link CG frames, then virtual points) from the last [`Model::fk_all`].
    pub fn frame_poses(&self) -> &[Pose] {
        &self.frames[..self.n_frames]
    }
    /// Pose in {s} of the internal frame of joint i (z along the joint axis) from the last FK.
    pub fn joint_frame_pose(&self, i: usize) -> &Pose {
        &self.t_sj[i]
    }
    /// The Jacobian from the last Jacobian call (space or body, whichever was called last).
    pub fn jacobian(&self) -> JacobianView<'_> {
        self.jac.columns(0, self.n)
    }
    /// Column k of the point Jacobian of p (in {s}), v_k + ω_k × p ([`crate::se3::point_velocity`]),
    /// from the last [`Model::jacobian_space`]: ṗ = Σ_k (v_k + ω_k × p) θ̇_k for a point p
    /// rigidly attached to the last link (e.g. the tool origin); for a point on link L only the
    /// columns k ≤ L move it.
    #[inline]
    pub fn point_jacobian_column(&self, k: usize, p: &Vector3<f64>) -> Vector3<f64> {
        let c = self.jac.column(k);
        crate::se3::point_velocity(&Vector3::new(c[0], c[1], c[2]), &Vector3::new(c[3], c[4], c[5]), p)
    }
    /// J̇ from the last [`Model::jacobian_dot_space`] / [`Model::jacobian_dot_body`].
    pub fn jacobian_dot(&self) -> JacobianView<'_> {
        self.jac_dot.columns(0, self.n)
    }
    /// The mass matrix M(θ) from the last [`Model::mass_matrix`] or forward dynamics call.
    pub fn mass_matrix(&self) -> MassMatrixView<'_> {
        self.mass.view((0, 0), (self.n, self.n))
    }
    /// Joint torques from the last inverse dynamics call.
    pub fn tau(&self) -> &[f64] {
        &self.tau[..self.n]
    }
    /// Joint accelerations from the last forward dynamics call.
    pub fn qdd(&self) -> &[f64] {
        &self.qdd[..self.n]
    }
    /// Body twist of joint frame i (ω, v in that frame) from the last RNEA.
    pub fn link_twist(&self, i: usize) -> &Twist {
        &self.vel[i]
    }
}
