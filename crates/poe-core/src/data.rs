//! Computation buffers: everything an algorithm writes, sized once, reused on every call.
//!
//! As in Pinocchio's Model/Data split, a [`crate::Model`] is constant and a [`Data`] holds the
//! scratch (per-joint transforms, twists, wrenches, the Jacobian, the mass matrix). Create one
//! `Data` per thread with [`Data::new`] and pass it as `&mut` to every call: nothing allocates.

use crate::inertia::SpatialInertia;
use crate::model::{MAX_DOF, MAX_FRAMES, MAX_JOINTS, Model};
use crate::se3::{Pose, Twist, Wrench};
use nalgebra::{Const, Dyn, MatrixView, SMatrix, U1, U6, Vector3};

/// A 6 × n Jacobian view: rows (ω, v), one column per degree of freedom.
pub type JacobianView<'a> = MatrixView<'a, f64, U6, Dyn, U1, U6>;
/// An n × n view of the mass matrix.
pub type MassMatrixView<'a> = MatrixView<'a, f64, Dyn, Dyn, U1, Const<MAX_DOF>>;

/// Scratch and results for one model. See the module docs.
#[derive(Clone, Debug)]
pub struct Data {
    /// Degrees of freedom.
    pub(crate) n: usize,
    /// Joints in the tree.
    pub(crate) nj: usize,
    /// T_{p,i}(θ): joint frame i seen from the joint frame of its parent link ({s} for the base).
    pub(crate) t_rel: [Pose; MAX_JOINTS],
    /// sin θ_i and cos θ_i of every tree joint, from one vectorised pass per call.
    pub(crate) sin: [f64; MAX_JOINTS],
    pub(crate) cos: [f64; MAX_JOINTS],
    /// T_{s,j_i}(θ): joint frame i in {s}.
    pub(crate) t_sj: [Pose; MAX_JOINTS],
    /// Space Jacobian column of every tree joint (its current screw axis) from the last Jacobian.
    pub(crate) jcol: [Twist; MAX_JOINTS],
    /// Space twist of every tree link (scratch of J̇).
    pub(crate) vs: [Twist; MAX_JOINTS],
    pub(crate) tool: Pose,
    pub(crate) frames: [Pose; MAX_FRAMES],
    pub(crate) n_frames: usize,
    pub(crate) jac: SMatrix<f64, 6, MAX_DOF>,
    pub(crate) jac_dot: SMatrix<f64, 6, MAX_DOF>,
    pub(crate) vel: [Twist; MAX_JOINTS],
    pub(crate) acc: [Twist; MAX_JOINTS],
    pub(crate) force: [Wrench; MAX_JOINTS],
    /// Wrenches the children of each link (and the tool) exert on it, accumulated by RNEA.
    pub(crate) f_child: [Wrench; MAX_JOINTS],
    pub(crate) tau: [f64; MAX_DOF],
    pub(crate) qdd: [f64; MAX_DOF],
    pub(crate) mass: SMatrix<f64, MAX_DOF, MAX_DOF>,
    pub(crate) chol: SMatrix<f64, MAX_DOF, MAX_DOF>,
    pub(crate) ic: [SpatialInertia; MAX_JOINTS],
}

impl Data {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Data {
        Data {
            n: model.dof(),
            nj: model.joint_count(),
            t_rel: [Pose::IDENTITY; MAX_JOINTS],
            sin: [0.0; MAX_JOINTS],
            cos: [0.0; MAX_JOINTS],
            t_sj: [Pose::IDENTITY; MAX_JOINTS],
            jcol: [Twist::zeros(); MAX_JOINTS],
            vs: [Twist::zeros(); MAX_JOINTS],
            tool: *model.tool_home(),
            frames: [Pose::IDENTITY; MAX_FRAMES],
            n_frames: model.frames().len(),
            jac: SMatrix::zeros(),
            jac_dot: SMatrix::zeros(),
            vel: [Twist::zeros(); MAX_JOINTS],
            acc: [Twist::zeros(); MAX_JOINTS],
            force: [Wrench::zeros(); MAX_JOINTS],
            f_child: [Wrench::zeros(); MAX_JOINTS],
            tau: [0.0; MAX_DOF],
            qdd: [0.0; MAX_DOF],
            mass: SMatrix::zeros(),
            chol: SMatrix::zeros(),
            ic: [SpatialInertia::ZERO; MAX_JOINTS],
        }
    }

    /// Number of degrees of freedom this buffer was made for.
    pub fn dof(&self) -> usize {
        self.n
    }
    /// Number of tree joints this buffer was made for (mimic joints included).
    pub fn joint_count(&self) -> usize {
        self.nj
    }
    /// The tool pose T_sb from the last FK call.
    pub fn tool_pose(&self) -> &Pose {
        &self.tool
    }
    /// Frame poses T_sj (link CG frames, then virtual points) from the last [`Model::fk_all`].
    pub fn frame_poses(&self) -> &[Pose] {
        &self.frames[..self.n_frames]
    }
    /// Pose in {s} of the internal frame of tree joint i (z along the joint axis) from the last
    /// FK, i in 0..joint_count.
    pub fn joint_frame_pose(&self, i: usize) -> &Pose {
        &self.t_sj[i]
    }
    /// The Jacobian from the last Jacobian call (space or body, whichever was called last).
    pub fn jacobian(&self) -> JacobianView<'_> {
        self.jac.columns(0, self.n)
    }
    /// Column k of the point Jacobian of p (in {s}), v_k + ω_k × p ([`crate::se3::point_velocity`]),
    /// from the last [`Model::jacobian_space`]: ṗ = Σ_k (v_k + ω_k × p) θ̇_k for a point p
    /// rigidly attached to the tool's link (e.g. the tool origin). For a point on another link
    /// use [`Model::point_jacobian_column`], which works for trees and mimic joints.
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
    /// Body twist of joint frame i (ω, v in that frame) from the last RNEA, i a tree joint.
    pub fn link_twist(&self, i: usize) -> &Twist {
        &self.vel[i]
    }
}
