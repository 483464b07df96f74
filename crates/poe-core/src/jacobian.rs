//! Space and body Jacobians (Eq. 1.11; MR §5.1) and their time derivatives J̇.
//!
//! On a tree with mimic joints the tool Jacobian is J = J_full G ([`crate::model`], "Trees and
//! mimic joints"): column k sums, over the joints on the tool's path that follow DoF k, the
//! multiplier times that joint's current screw axis; joints off the tool's path contribute
//! nothing. J̇ = J̇_full G likewise (G is constant).

use crate::data::{Data, JacobianView};
use crate::error::{Result, check_vec};
use crate::math::mul_add;
use crate::model::{JointKind, Model};
use crate::se3::{Pose, Twist, ad_mul, point_velocity, stack};
use nalgebra::Vector3;

/// The current space screw axis of a joint whose frame in {s} is `t` (z along the axis): ω = R e_z,
/// v = −ω × p = p × ω (revolute), or (0, R e_z) (prismatic). Column i of J_s on a serial chain.
#[inline(always)]
pub(crate) fn screw_axis(kind: JointKind, t: &Pose) -> Twist {
    let z: Vector3<f64> = t.rotation.column(2).into_owned();
    match kind {
        JointKind::Revolute => stack(&z, &t.translation.cross(&z)),
        JointKind::Prismatic => stack(&Vector3::zeros(), &z),
    }
}

impl Model {
    /// Every tree joint's current screw axis into `data.jcol`, and the tool Jacobian
    /// J = J_full G into `data.jac`, from the joint frames of the last forward pass.
    #[inline]
    fn space_columns(&self, data: &mut Data) {
        for i in 0..self.nj {
            data.jcol[i] = screw_axis(self.joints[i].kind, &data.t_sj[i]);
        }
        if self.serial {
            for i in 0..self.n {
                data.jac.set_column(i, &data.jcol[i]);
            }
            return;
        }
        self.couple_columns(data, false);
    }

    /// Column k of `jac` (or `jac_dot`) = Σ over the tool path's joints i following DoF k of
    /// mult_i × column i of J_full (`jcol`) or J̇_full (`vs`, reused as scratch by J̇).
    #[inline]
    fn couple_columns(&self, data: &mut Data, dot: bool) {
        let path = if self.tool_link == 0 { 0 } else { self.support[self.tool_link - 1] };
        let out = if dot { &mut data.jac_dot } else { &mut data.jac };
        out.columns_mut(0, self.n).fill(0.0);
        for i in 0..self.nj {
            if path & (1 << i) != 0 {
                let src = if dot { &data.vs[i] } else { &data.jcol[i] };
                let mut col = out.column_mut(self.dof_of[i]);
                col.axpy(self.mult[i], src, 1.0);
            }
        }
    }

    /// Column k of the space point Jacobian of a point `p` (in {s}) rigidly attached to link
    /// `link` (0 = base), from the last [`Model::jacobian_space`] (or any space Jacobian / J̇
    /// call) on `data`: ṗ = Σ_k column_k θ̇_k. It sums mult_i (v_i + ω_i × p) over the joints i
    /// on the link's path that follow DoF k, so it is zero when DoF k does not move the link
    /// ([`Model::moves`]). Works for trees and mimic joints; never allocates.
    pub fn point_jacobian_column(&self, data: &Data, k: usize, link: usize, p: &Vector3<f64>) -> Vector3<f64> {
        let mut out = Vector3::zeros();
        if link == 0 || link > self.nj || k >= self.n {
            return out;
        }
        let mask = self.support[link - 1] & self.dof_mask[k];
        for i in 0..self.nj {
            if mask & (1 << i) != 0 {
                let c = &data.jcol[i];
                let v = point_velocity(&Vector3::new(c[0], c[1], c[2]), &Vector3::new(c[3], c[4], c[5]), p);
                out += if self.joints[i].mimic.is_some() { v * self.mult[i] } else { v };
            }
        }
        out
    }

    /// Space Jacobian J_s(θ) ∈ ℝ^{6×n}: J_s,i = Ad_{e^{[S_1]θ_1}⋯e^{[S_{i−1}]θ_{i−1}}} S_i
    /// (Eq. 1.11). Rows are (ω, v) in {s}; V_s = J_s θ̇. Writes `data`; never allocates.
    ///
    /// # Errors
    /// [`crate::Error::SizeMismatch`] or [`crate::Error::NonFinite`] for a bad `q`.
    pub fn jacobian_space<'d>(&self, data: &'d mut Data, q: &[f64]) -> Result<JacobianView<'d>> {
        check_vec("joint positions", q, self.n)?;
        self.forward_pass_dof(data, q);
        self.space_columns(data);
        Ok(data.jacobian())
    }

    /// Body Jacobian J_b(θ) = Ad_{T_sb⁻¹} J_s(θ) (MR Eq. 5.22): rows (ω, v) in the tool frame;
    /// V_b = J_b θ̇. Writes `data`; never allocates.
    ///
    /// On a serial chain each column comes straight from its joint frame (R_i, p_i) and the tool
    /// pose (R_b, p_b), without forming J_s: with z_i = R_i e_z and d_i = R_bᵀ(p_i − p_b), a
    /// revolute column is (R_bᵀz_i, d_i × R_bᵀz_i) (Ad_{T⁻¹} of (z_i, p_i × z_i), the rotation
    /// taken out of the cross product), a prismatic one (0, R_bᵀz_i). The space point-Jacobian
    /// columns ([`Model::point_jacobian_column`]) are left as the last space Jacobian call
    /// wrote them. On a tree, J_b = Ad_{T_sb⁻¹} J_s column by column.
    pub fn jacobian_body<'d>(&self, data: &'d mut Data, q: &[f64]) -> Result<JacobianView<'d>> {
        check_vec("joint positions", q, self.n)?;
        self.forward_pass_dof(data, q);
        let tool = data.tool;
        if self.serial {
            let (rb, pb) = (&tool.rotation, &tool.translation);
            // R_bᵀ v, one column of R_b per entry, written out so that it fuses where the build
            // has FMA (crate::math::mul_add).
            let c = [0, 1, 2].map(|k| [rb[(0, k)], rb[(1, k)], rb[(2, k)]]);
            let rt = |v: [f64; 3]| {
                let dot = |a: &[f64; 3]| mul_add(a[2], v[2], mul_add(a[1], v[1], a[0] * v[0]));
                Vector3::new(dot(&c[0]), dot(&c[1]), dot(&c[2]))
            };
            // `min` tells the compiler i < MAX_DOF, so the column writes need no index checks.
            for i in 0..self.n.min(crate::MAX_DOF) {
                let t = &data.t_sj[i];
                let w = rt([t.rotation[(0, 2)], t.rotation[(1, 2)], t.rotation[(2, 2)]]);
                let col = match self.joints[i].kind {
                    JointKind::Revolute => {
                        let d = t.translation - pb;
                        stack(&w, &rt([d.x, d.y, d.z]).cross(&w))
                    }
                    JointKind::Prismatic => stack(&Vector3::zeros(), &w),
                };
                data.jac.set_column(i, &col);
            }
            return Ok(data.jacobian());
        }
        self.space_columns(data);
        for i in 0..self.n {
            let c: Twist = data.jac.column(i).into_owned();
            data.jac.set_column(i, &tool.inv_act_twist(&c));
        }
        Ok(data.jacobian())
    }

    /// J̇_s(θ, θ̇): column i is ad_{V_{i−1}} J_s,i with V_{i−1} = Σ_{k<i} J_s,k θ̇_k the space twist
    /// of the link before joint i. Then θ̈ of a task is exact: J_s θ̈ = V̇_s − J̇_s θ̇. Also leaves
    /// J_s in [`Data::jacobian`]. On a tree, V_{i−1} is the space twist of the link joint i hangs
    /// from and J̇_s = J̇_full G. Never allocates.
    pub fn jacobian_dot_space<'d>(&self, data: &'d mut Data, q: &[f64], qd: &[f64]) -> Result<JacobianView<'d>> {
        check_vec("joint positions", q, self.n)?;
        check_vec("joint velocities", qd, self.n)?;
        self.forward_pass_dof(data, q);
        self.space_columns(data);
        if self.serial {
            let mut v = Twist::zeros();
            for i in 0..self.n {
                let c: Twist = data.jac.column(i).into_owned();
                data.jac_dot.set_column(i, &ad_mul(&v, &c));
                v += c * qd[i];
            }
            return Ok(data.jacobian_dot());
        }
        let qdf = self.expand(qd, false);
        // Space twists of the links first (vs), then J̇_full's columns overwrite vs in reverse
        // order: column i needs the twist of its parent link p − 1 < i, still intact.
        for i in 0..self.nj {
            let p = self.parents[i];
            let base = if p == 0 { Twist::zeros() } else { data.vs[p - 1] };
            data.vs[i] = base + data.jcol[i] * qdf[i];
        }
        for i in (0..self.nj).rev() {
            let p = self.parents[i];
            let v = if p == 0 { Twist::zeros() } else { data.vs[p - 1] };
            data.vs[i] = ad_mul(&v, &data.jcol[i]);
        }
        self.couple_columns(data, true);
        Ok(data.jacobian_dot())
    }

    /// J̇_b(θ, θ̇) = Ad_{T_sb⁻¹} J̇_s − ad_{V_b} J_b, with V_b = J_b θ̇ the body twist of the tool
    /// (from d/dt Ad_{T⁻¹} = −ad_{V_b} Ad_{T⁻¹}). Also leaves J_b in [`Data::jacobian`] (and
    /// the space point-Jacobian columns of [`Model::point_jacobian_column`] as they were).
    pub fn jacobian_dot_body<'d>(&self, data: &'d mut Data, q: &[f64], qd: &[f64]) -> Result<JacobianView<'d>> {
        self.jacobian_dot_space(data, q, qd)?;
        let tool = data.tool;
        let mut vb = Twist::zeros();
        for i in 0..self.n {
            let c: Twist = data.jac.column(i).into_owned();
            let cb = tool.inv_act_twist(&c);
            data.jac.set_column(i, &cb);
            vb += cb * qd[i];
        }
        for i in 0..self.n {
            let d: Twist = data.jac_dot.column(i).into_owned();
            let jb: Twist = data.jac.column(i).into_owned();
            data.jac_dot.set_column(i, &(tool.inv_act_twist(&d) - ad_mul(&vb, &jb)));
        }
        Ok(data.jacobian_dot())
    }
}
