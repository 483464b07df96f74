//! The joint-space mass matrix M(θ) by the composite-rigid-body algorithm (Featherstone 2008,
//! §6.2). The dissertation builds M(θ) column by column from n RNEA calls (Eq. 3.1); tests check
//! CRBA against exactly that.

use crate::data::{Data, MassMatrixView};
use crate::error::{Result, check_vec};
use crate::model::{JointKind, Model};
use crate::se3::{Wrench, stack};
use nalgebra::Vector3;

impl Model {
    #[inline]
    pub(crate) fn crba_unchecked(&self, data: &mut Data, q: &[f64]) {
        self.relative_transforms(data, q);
        self.crba_from_transforms(data);
    }

    /// CRBA on the relative transforms already in `data.t_rel`.
    #[inline]
    pub(crate) fn crba_from_transforms(&self, data: &mut Data) {
        let n = self.n;
        // Composite inertias I^c_i = G_i + Ad_{T_{i+1,i}}ᵀ I^c_{i+1} Ad_{T_{i+1,i}}.
        data.ic[n - 1] = self.inertia_j[n - 1];
        for i in (0..n - 1).rev() {
            data.ic[i] = self.inertia_j[i].add(&data.ic[i + 1].transformed(&data.t_rel[i + 1]));
        }
        for i in 0..n {
            let ic = &data.ic[i];
            // F = I^c_i A_i.
            let mut f: Wrench = match self.joints[i].kind {
                JointKind::Revolute => stack(&ic.i_o.column(2).into_owned(), &Vector3::new(-ic.h.y, ic.h.x, 0.0)),
                JointKind::Prismatic => stack(&Vector3::new(ic.h.y, -ic.h.x, 0.0), &Vector3::new(0.0, 0.0, ic.mass)),
            };
            data.mass[(i, i)] = select(self.joints[i].kind, &f);
            for j in (0..i).rev() {
                f = data.t_rel[j + 1].act_wrench(&f);
                let mij = select(self.joints[j].kind, &f);
                data.mass[(i, j)] = mij;
                data.mass[(j, i)] = mij;
            }
        }
    }

    /// The mass matrix M(θ) ∈ ℝ^{n×n} of Eq. 1.1, symmetric positive definite, by CRBA.
    /// Stored in `data`; never allocates.
    ///
    /// # Errors
    /// [`crate::Error::SizeMismatch`] or [`crate::Error::NonFinite`] for a bad `q`.
    pub fn mass_matrix<'d>(&self, data: &'d mut Data, q: &[f64]) -> Result<MassMatrixView<'d>> {
        self.check_dynamics()?;
        check_vec("joint positions", q, self.n)?;
        self.crba_unchecked(data, q);
        Ok(data.mass_matrix())
    }
}

/// A_iᵀ F: the moment about (revolute) or force along (prismatic) the joint's z axis.
#[inline(always)]
fn select(kind: JointKind, f: &Wrench) -> f64 {
    match kind {
        JointKind::Revolute => f[2],
        JointKind::Prismatic => f[5],
    }
}
