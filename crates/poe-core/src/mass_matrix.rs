//! The joint-space mass matrix M(θ) by the composite-rigid-body algorithm (Featherstone 2008,
//! §6.2). The dissertation builds M(θ) column by column from n RNEA calls (Eq. 3.1); tests check
//! CRBA against exactly that.
//!
//! On a serial chain the composite inertias are formed in {s} from the joint frames of the
//! forward pass (Pinocchio's scheme), so that only the forward kinematics is a chain of
//! dependent steps; forward dynamics, which has the relative transforms from RNEA, recurses in
//! the joint frames instead.
//!
//! On a tree the composite inertias are accumulated onto each joint's parent link, and M_full's
//! off-diagonal entries walk up each joint's ancestors (Featherstone Table 6.2); other pairs are
//! zero. Mimic joints: M = GᵀM_full G, accumulated entry by entry, M_kl += G_ik M_full,ij G_jl.

use crate::data::{Data, MassMatrixView};
use crate::error::{Result, check_vec};
use crate::math::mul_add;
use crate::model::{JointKind, Model};
use crate::se3::{Wrench, stack};
use nalgebra::Vector3;

impl Model {
    #[inline]
    pub(crate) fn crba_unchecked(&self, data: &mut Data, q: &[f64]) {
        if self.serial {
            return self.crba_space(data, q);
        }
        let qf = crate::fk::Expanded::new(self, q, true);
        self.relative_transforms(data, qf.get(self.nj));
        self.crba_from_transforms(data);
    }

    /// CRBA on a serial chain with the composite inertias in {s} (Pinocchio's scheme; Featherstone
    /// 2008 §6.2 in ground coordinates): each link's inertia into {s} from its joint frame,
    /// I^s_i = Ad_{T_{s,i}⁻¹}ᵀ G_i Ad_{T_{s,i}⁻¹}, the composites as suffix sums I^c_i = Σ_{k≥i} I^s_k,
    /// and M_ij = S_jᵀ I^c_i S_i for j ≤ i with S the current space screw axes (the columns of
    /// J_s, Eq. 1.11). The link transforms do not depend on one another and the entries are
    /// dot products, so only the forward kinematics is a chain of dependent steps; the
    /// body-frame recursion ([`Model::crba_from_transforms`], used by forward dynamics, which
    /// has the relative transforms from RNEA) waits on every composite and every column step.
    /// Also leaves the space screw axes for [`Model::point_jacobian_column`].
    #[inline]
    fn crba_space(&self, data: &mut Data, q: &[f64]) {
        self.joint_frames_dof(data, q);
        // `min` tells the compiler n ≤ MAX_DOF, so the index checks below fold away.
        let n = self.n.min(crate::MAX_DOF);
        for i in 0..n {
            data.ic[i] = self.inertia_j[i].transformed(&data.t_sj[i]);
            data.jcol[i] = crate::jacobian::screw_axis(self.joints[i].kind, &data.t_sj[i]);
        }
        for i in (0..n - 1).rev() {
            data.ic[i] = data.ic[i].add(&data.ic[i + 1]);
        }
        let (mass, jcol, ic) = (&mut data.mass, &data.jcol, &data.ic);
        for i in 0..n {
            let f = ic[i].mul_twist(&jcol[i]);
            for (j, s) in jcol[..i + 1].iter().enumerate() {
                let mij = mul_add(
                    s[5],
                    f[5],
                    mul_add(s[4], f[4], mul_add(s[3], f[3], mul_add(s[2], f[2], mul_add(s[1], f[1], s[0] * f[0])))),
                );
                // i, j < n ≤ MAX_DOF, a power of two: the masks change nothing and let the
                // compiler drop the index checks.
                let (a, b) = (i & (crate::MAX_DOF - 1), j & (crate::MAX_DOF - 1));
                mass[(a, b)] = mij;
                mass[(b, a)] = mij;
            }
        }
    }

    /// CRBA on the relative transforms already in `data.t_rel`.
    #[inline]
    pub(crate) fn crba_from_transforms(&self, data: &mut Data) {
        let (n, nj) = (self.n, self.nj);
        if self.serial {
            // Composite inertias I^c_i = G_i + Ad_{T_{i+1,i}}ᵀ I^c_{i+1} Ad_{T_{i+1,i}}.
            data.ic[n - 1] = self.inertia_j[n - 1];
            for i in (0..n - 1).rev() {
                data.ic[i] = self.inertia_j[i].add(&data.ic[i + 1].transformed(&data.t_rel[i + 1]));
            }
            self.crba_serial_columns(data);
            return;
        }
        data.ic[..nj].copy_from_slice(&self.inertia_j[..nj]);
        for i in (0..nj).rev() {
            let p = self.parents[i];
            if p > 0 {
                let up = data.ic[i].transformed(&data.t_rel[i]);
                data.ic[p - 1] = data.ic[p - 1].add(&up);
            }
        }
        for r in 0..n {
            for c in 0..n {
                data.mass[(r, c)] = 0.0;
            }
        }
        for i in 0..nj {
            let (ki, gi) = (self.dof_of[i], self.mult[i]);
            let mut f = composite_times_axis(self.joints[i].kind, &data.ic[i]);
            data.mass[(ki, ki)] += gi * gi * select(self.joints[i].kind, &f);
            // Walk up the ancestors j of i: M_full,ij = A_jᵀ X_{j..i}ᵀ I^c_i A_i.
            let mut cur = i;
            while self.parents[cur] > 0 {
                f = data.t_rel[cur].act_wrench(&f);
                cur = self.parents[cur] - 1;
                let (kj, gj) = (self.dof_of[cur], self.mult[cur]);
                let mij = gi * gj * select(self.joints[cur].kind, &f);
                data.mass[(ki, kj)] += mij;
                data.mass[(kj, ki)] += mij;
            }
        }
    }

    /// M on a serial chain from the composite inertias: column i starts as F_i = I^c_i A_i
    /// (M_ii = A_iᵀF_i) and is carried down the chain, F ← Ad_{T_{j+1,j}}ᵀ F, giving M_ij =
    /// A_jᵀF for j < i. Every column still moving at level j takes the same transform T_{j,j+1},
    /// so the columns travel together, eight per lane set ([`crate::lanes::F8`]): n(n−1)/2 wrench
    /// transforms become ≈ n²/16 lane-set ones. Each column sees exactly the operations of a
    /// one-column walk, so the entries are those of the batch kernel bit for bit.
    #[inline]
    fn crba_serial_columns(&self, data: &mut Data) {
        use crate::lanes::LANES;
        use crate::lanes::spatial::{PoseL, V6, V6_ZERO};
        const SETS: usize = crate::MAX_DOF.div_ceil(LANES);
        // `min` tells the compiler n ≤ MAX_DOF, so the index checks below fold away.
        let n = self.n.min(crate::MAX_DOF);
        let mut f: [V6; SETS] = [V6_ZERO; SETS];
        let put = |f: &mut [V6; SETS], i: usize, w: &Wrench| {
            for r in 0..6 {
                f[i / LANES][r].0[i % LANES] = w[r];
            }
        };
        let w = composite_times_axis(self.joints[0].kind, &data.ic[0]);
        data.mass[(0, 0)] = select(self.joints[0].kind, &w);
        // Level j: column j + 1 starts (F = I^c A in its own frame), then columns i > j move
        // from frame j + 1 to frame j. Lanes of columns ≤ j hold values that are never read:
        // those columns start later, from their own I^c A.
        for j in (0..n - 1).rev() {
            let w = composite_times_axis(self.joints[j + 1].kind, &data.ic[j + 1]);
            data.mass[(j + 1, j + 1)] = select(self.joints[j + 1].kind, &w);
            put(&mut f, j + 1, &w);
            let t = PoseL::splat(&data.t_rel[j + 1]);
            for set in (j + 1) / LANES..n.div_ceil(LANES) {
                f[set] = t.act_wrench(&f[set]);
            }
            let row = match self.joints[j].kind {
                JointKind::Revolute => 2,
                JointKind::Prismatic => 5,
            };
            // A_jᵀF of every column, lane by lane into one flat row, then M_ij = M_ji.
            let mut sel = [0.0; SETS * LANES];
            for set in 0..SETS {
                sel[set * LANES..(set + 1) * LANES].copy_from_slice(&f[set][row].0);
            }
            for i in j + 1..n {
                data.mass[(i, j)] = sel[i];
                data.mass[(j, i)] = sel[i];
            }
        }
    }

    /// The mass matrix M(θ) ∈ ℝ^{n×n} of Eq. 1.1, symmetric positive definite, by CRBA; for a
    /// mimic model the coupled M = GᵀM_full G (module docs). Stored in `data`; never allocates.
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

/// F = I^c A for the joint axis A (revolute e_z rotation, prismatic e_z translation).
#[inline(always)]
fn composite_times_axis(kind: JointKind, ic: &crate::inertia::SpatialInertia) -> Wrench {
    match kind {
        JointKind::Revolute => stack(&ic.i_o.column(2).into_owned(), &Vector3::new(-ic.h.y, ic.h.x, 0.0)),
        JointKind::Prismatic => stack(&Vector3::new(ic.h.y, -ic.h.x, 0.0), &Vector3::new(0.0, 0.0, ic.mass)),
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
