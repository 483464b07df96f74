//! Forward kinematics by the product of exponentials, space form (Eq. 1.7) and body form
//! (Eq. 1.8), for the tool and for every frame in one pass. On a tree the product runs over the
//! joints on the path from the base to the frame's link, at the expanded θ_full (mimic joints
//! at multiplier·θ_master + offset; see [`crate::model`]).

use crate::data::Data;
use crate::error::{Result, check_vec};
use crate::lanes::sincos::sin_cos_padded;
use crate::model::{JointKind, MAX_JOINTS, Model};
use crate::placement::AxisMap;
use crate::se3::{Pose, exp6};
use nalgebra::Matrix3;

/// X·Rot_z(θ) (revolute, from s = sin θ and c = cos θ) or X·Trans_z(θ) (prismatic): the
/// joint-frame transform T_{i−1,i}(θ).
#[inline(always)]
pub(crate) fn joint_transform(x: &Pose, kind: JointKind, theta: f64, s: f64, c: f64) -> Pose {
    match kind {
        JointKind::Revolute => {
            let r = &x.rotation;
            // Columns: c0' = c·c0 + s·c1, c1' = −s·c0 + c·c1, c2' = c2.
            let rotation = Matrix3::new(
                c * r[(0, 0)] + s * r[(0, 1)],
                c * r[(0, 1)] - s * r[(0, 0)],
                r[(0, 2)],
                c * r[(1, 0)] + s * r[(1, 1)],
                c * r[(1, 1)] - s * r[(1, 0)],
                r[(1, 2)],
                c * r[(2, 0)] + s * r[(2, 1)],
                c * r[(2, 1)] - s * r[(2, 0)],
                r[(2, 2)],
            );
            Pose { rotation, translation: x.translation }
        }
        JointKind::Prismatic => {
            let r = &x.rotation;
            let t = x.translation + r.column(2) * theta;
            Pose { rotation: x.rotation, translation: t }
        }
    }
}

/// T·X for a constant placement X, whose rotation is the signed permutation `axes` when that is
/// given ([`crate::placement`]: the rotation then takes no arithmetic, with the bits of the
/// general product).
#[inline(always)]
pub(crate) fn place(t: &Pose, x: &Pose, axes: Option<&AxisMap>) -> Pose {
    match axes {
        Some(a) => Pose { rotation: a.right_mul(&t.rotation), translation: t.rotation * x.translation + t.translation },
        None => t.mul(x),
    }
}

/// The expanded joint values of a call: θ itself on a serial chain (no copy), θ_full = Gθ +
/// offset on a tree with mimic joints (copied to the stack).
// A stack value that never moves: boxing the large variant would allocate on every call.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Expanded<'a> {
    Given(&'a [f64]),
    Full([f64; MAX_JOINTS]),
}

impl<'a> Expanded<'a> {
    #[inline(always)]
    pub(crate) fn new(model: &Model, q: &'a [f64], positions: bool) -> Self {
        if model.serial { Expanded::Given(q) } else { Expanded::Full(model.expand(q, positions)) }
    }

    #[inline(always)]
    pub(crate) fn get(&self, nj: usize) -> &[f64] {
        match self {
            Expanded::Given(q) => &q[..nj],
            Expanded::Full(f) => &f[..nj],
        }
    }
}

impl Model {
    /// Fills the relative joint-frame transforms T_{p,i}(θ_full) from the expanded positions
    /// `qf` (no input checks).
    #[inline]
    pub(crate) fn relative_transforms(&self, data: &mut Data, qf: &[f64]) {
        let nj = self.nj;
        sin_cos_padded(&qf[..nj], &mut data.sin, &mut data.cos);
        for i in 0..nj {
            data.t_rel[i] = joint_transform(&self.x_rel[i], self.joints[i].kind, qf[i], data.sin[i], data.cos[i]);
        }
    }

    /// Fills the joint frames in {s} and the tool pose from the expanded positions `qf` (no
    /// input checks).
    #[inline]
    pub(crate) fn forward_pass(&self, data: &mut Data, qf: &[f64]) {
        self.joint_frames(data, qf);
        let l = self.tool_link;
        data.tool = if l == 0 {
            self.tool_in_joint
        } else {
            place(&data.t_sj[l - 1], &self.tool_in_joint, self.tool_axes.as_ref())
        };
    }

    /// [`Model::joint_frames`] from DoF positions `q` (the tool pose is left as it was).
    #[inline]
    pub(crate) fn joint_frames_dof(&self, data: &mut Data, q: &[f64]) {
        let qf = Expanded::new(self, q, true);
        self.joint_frames(data, qf.get(self.nj));
    }

    /// Fills the joint frames in {s} from the expanded positions `qf` (no input checks).
    #[inline(always)]
    fn joint_frames(&self, data: &mut Data, qf: &[f64]) {
        let nj = self.nj;
        sin_cos_padded(&qf[..nj], &mut data.sin, &mut data.cos);
        // T_s,i = (T_s,p · X_i) · Rot_z(θ_i): the constant placement first, then the turn, which
        // changes two columns only.
        if let Some(axes) = &self.axis_chain {
            // One straight loop whose running pose stays in registers (see AxisMap::place_turn).
            let n = nj.min(MAX_JOINTS);
            let mut t = joint_transform(&self.x_rel[0], JointKind::Revolute, qf[0], data.sin[0], data.cos[0]);
            data.t_sj[0] = t;
            for i in 1..n {
                t = axes[i].place_turn(&t, &self.x_rel[i].translation, data.sin[i], data.cos[i]);
                data.t_sj[i] = t;
            }
            return;
        }
        for i in 0..nj {
            let p = self.parents[i];
            let (kind, s, c) = (self.joints[i].kind, data.sin[i], data.cos[i]);
            data.t_sj[i] = match (p, &self.x_axes[i], kind) {
                (0, _, _) => joint_transform(&self.x_rel[i], kind, qf[i], s, c),
                (_, Some(a), JointKind::Revolute) => a.place_turn(&data.t_sj[p - 1], &self.x_rel[i].translation, s, c),
                _ => {
                    let placed = place(&data.t_sj[p - 1], &self.x_rel[i], self.x_axes[i].as_ref());
                    joint_transform(&placed, kind, qf[i], s, c)
                }
            };
        }
    }

    /// [`Model::forward_pass`] from DoF positions `q`.
    #[inline]
    pub(crate) fn forward_pass_dof(&self, data: &mut Data, q: &[f64]) {
        let qf = Expanded::new(self, q, true);
        self.forward_pass(data, qf.get(self.nj));
    }

    /// Tool pose T_sb(θ) = e^{[S_1]θ_1} ⋯ e^{[S_n]θ_n} M (Eq. 1.7), in {s}.
    ///
    /// `q`: joint positions (dim `dof()`), rad or m. Also stores the joint frames in `data` for a
    /// following Jacobian call. Never allocates. Evaluated through the joint frames described in
    /// [`crate::model`], which regroup the same product.
    ///
    /// ```
    /// use poe_core::{Data, robots};
    /// let model = robots::sawyer();
    /// let mut data = Data::new(&model);
    /// let t = model.fk_space(&mut data, &[0.0; 7]).unwrap();
    /// assert!((t.translation - model.tool_home().translation).norm() < 1e-12);
    /// ```
    ///
    /// # Errors
    /// [`crate::Error::SizeMismatch`] or [`crate::Error::NonFinite`] for a bad `q`.
    pub fn fk_space(&self, data: &mut Data, q: &[f64]) -> Result<Pose> {
        check_vec("joint positions", q, self.n)?;
        self.forward_pass_dof(data, q);
        Ok(data.tool)
    }

    /// Tool pose T_sb(θ) = M e^{[B_1]θ_1} ⋯ e^{[B_n]θ_n} (Eq. 1.8), with the body screws B_i of
    /// Eq. 1.9 and a general matrix exponential per joint. Same result as [`Model::fk_space`]
    /// by a different algorithm (tests compare the two). On a tree the product runs over the
    /// joints on the tool's path, in order, at θ_full.
    pub fn fk_body(&self, q: &[f64]) -> Result<Pose> {
        check_vec("joint positions", q, self.n)?;
        let qf = self.expand(q, true);
        let path = if self.tool_link == 0 { 0 } else { self.support[self.tool_link - 1] };
        let mut t = self.tool_home;
        for i in 0..self.nj {
            if path & (1 << i) != 0 {
                t = t.mul(&exp6(&self.body_screws[i], qf[i]));
            }
        }
        Ok(t)
    }

    /// Forward kinematics of every frame in one pass: the tool, each joint frame, each link CG
    /// frame and each virtual point T_sj = e^{[S_1]θ_1} ⋯ e^{[S_m]θ_m} M_sj (Eq. 5.9). Read them
    /// with [`Data::tool_pose`] and [`Data::frame_poses`]. Never allocates.
    pub fn fk_all(&self, data: &mut Data, q: &[f64]) -> Result<()> {
        check_vec("joint positions", q, self.n)?;
        self.forward_pass_dof(data, q);
        for k in 0..self.n_frames {
            let link = self.frames[k].link;
            data.frames[k] =
                if link == 0 { self.frame_in_joint[k] } else { data.t_sj[link - 1].mul(&self.frame_in_joint[k]) };
        }
        data.n_frames = self.n_frames;
        Ok(())
    }

    /// Pose in {s} of frame `k` of [`Model::frames`] at θ (one frame only).
    pub fn fk_frame(&self, data: &mut Data, q: &[f64], k: usize) -> Result<Pose> {
        check_vec("joint positions", q, self.n)?;
        if k >= self.n_frames {
            return Err(crate::Error::NoSuchLink { link: k });
        }
        self.forward_pass_dof(data, q);
        let link = self.frames[k].link;
        Ok(if link == 0 { self.frame_in_joint[k] } else { data.t_sj[link - 1].mul(&self.frame_in_joint[k]) })
    }
}
