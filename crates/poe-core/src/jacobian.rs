//! Space and body Jacobians (Eq. 1.11; MR §5.1) and their time derivatives J̇.

use crate::data::{Data, JacobianView};
use crate::error::{Result, check_vec};
use crate::model::{JointKind, Model};
use crate::se3::{Twist, ad_mul, stack};
use nalgebra::Vector3;

impl Model {
    #[inline]
    fn space_columns(&self, data: &mut Data) {
        for i in 0..self.n {
            let t = &data.t_sj[i];
            let z: Vector3<f64> = t.rotation.column(2).into_owned();
            let col = match self.joints[i].kind {
                // The current axis: ω = R e_z, v = −ω × p = p × ω.
                JointKind::Revolute => stack(&z, &t.translation.cross(&z)),
                JointKind::Prismatic => stack(&Vector3::zeros(), &z),
            };
            data.jac.set_column(i, &col);
        }
    }

    /// Space Jacobian J_s(θ) ∈ ℝ^{6×n}: J_s,i = Ad_{e^{[S_1]θ_1}⋯e^{[S_{i−1}]θ_{i−1}}} S_i
    /// (Eq. 1.11). Rows are (ω, v) in {s}; V_s = J_s θ̇. Writes `data`; never allocates.
    ///
    /// # Errors
    /// [`crate::Error::SizeMismatch`] or [`crate::Error::NonFinite`] for a bad `q`.
    pub fn jacobian_space<'d>(&self, data: &'d mut Data, q: &[f64]) -> Result<JacobianView<'d>> {
        check_vec("joint positions", q, self.n)?;
        self.forward_pass(data, q);
        self.space_columns(data);
        Ok(data.jacobian())
    }

    /// Body Jacobian J_b(θ) = Ad_{T_sb⁻¹} J_s(θ) (MR Eq. 5.22): rows (ω, v) in the tool frame;
    /// V_b = J_b θ̇. Writes `data`; never allocates.
    pub fn jacobian_body<'d>(&self, data: &'d mut Data, q: &[f64]) -> Result<JacobianView<'d>> {
        check_vec("joint positions", q, self.n)?;
        self.forward_pass(data, q);
        self.space_columns(data);
        let tool = data.tool;
        for i in 0..self.n {
            let c: Twist = data.jac.column(i).into_owned();
            data.jac.set_column(i, &tool.inv_act_twist(&c));
        }
        Ok(data.jacobian())
    }

    /// J̇_s(θ, θ̇): column i is ad_{V_{i−1}} J_s,i with V_{i−1} = Σ_{k<i} J_s,k θ̇_k the space twist
    /// of the link before joint i. Then θ̈ of a task is exact: J_s θ̈ = V̇_s − J̇_s θ̇. Also leaves
    /// J_s in [`Data::jacobian`]. Never allocates.
    pub fn jacobian_dot_space<'d>(&self, data: &'d mut Data, q: &[f64], qd: &[f64]) -> Result<JacobianView<'d>> {
        check_vec("joint positions", q, self.n)?;
        check_vec("joint velocities", qd, self.n)?;
        self.forward_pass(data, q);
        self.space_columns(data);
        let mut v = Twist::zeros();
        for i in 0..self.n {
            let c: Twist = data.jac.column(i).into_owned();
            data.jac_dot.set_column(i, &ad_mul(&v, &c));
            v += c * qd[i];
        }
        Ok(data.jacobian_dot())
    }

    /// J̇_b(θ, θ̇) = Ad_{T_sb⁻¹} J̇_s − ad_{V_b} J_b, with V_b = J_b θ̇ the body twist of the tool
    /// (from d/dt Ad_{T⁻¹} = −ad_{V_b} Ad_{T⁻¹}). Also leaves J_b in [`Data::jacobian`].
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
