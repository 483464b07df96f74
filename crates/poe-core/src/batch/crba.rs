//! Batch mass matrices by the composite-rigid-body algorithm (Featherstone 2008 §6.2), eight
//! configurations per lane set: the lane form of [`crate::Model::mass_matrix`] (composite
//! inertias onto each parent, then each column walked up the ancestors; M = GᵀM_full G).

use super::load_lanes;
use crate::lanes::spatial::{InertiaL, PoseL, V6, joint_transform};
use crate::lanes::{F8, LANES};
use crate::model::{JointKind, MAX_DOF, MAX_JOINTS, Model};

/// F = I^c A for the joint axis A (the scalar `composite_times_axis`).
#[inline(always)]
fn composite_times_axis(kind: JointKind, ic: &InertiaL) -> V6 {
    match kind {
        JointKind::Revolute => [ic.i_o[0][2], ic.i_o[1][2], ic.i_o[2][2], -ic.h[1], ic.h[0], F8::ZERO],
        JointKind::Prismatic => [ic.h[1], -ic.h[0], F8::ZERO, F8::ZERO, F8::ZERO, ic.mass],
    }
}

#[inline(always)]
fn select(kind: JointKind, f: &V6) -> F8 {
    match kind {
        JointKind::Revolute => f[2],
        JointKind::Prismatic => f[5],
    }
}

#[inline(always)]
pub(crate) fn crba_all_chunks(m: &Model, q: &[f64], out: &mut [f64]) {
    let (n, nj) = (m.n, m.nj);
    let mut qf = [F8::ZERO; MAX_JOINTS];
    let mut t_rel = [PoseL::ZERO; MAX_JOINTS];
    let mut ic = [InertiaL::ZERO; MAX_JOINTS];
    let mut mass = [[F8::ZERO; MAX_DOF]; MAX_DOF];
    let count = out.len() / (n * n);
    for k0 in (0..count).step_by(LANES) {
        load_lanes(m, q, k0, true, &mut qf);
        for i in 0..nj {
            let (s, c) = qf[i].sin_cos();
            t_rel[i] = joint_transform(&m.x_rel[i], m.joints[i].kind, qf[i], s, c);
            ic[i] = InertiaL::splat(&m.inertia_j[i]);
        }
        for i in (0..nj).rev() {
            let p = m.parents[i];
            if p > 0 {
                let up = ic[i].transformed(&t_rel[i]);
                ic[p - 1] = ic[p - 1].add(&up);
            }
        }
        if m.serial {
            for i in 0..n {
                let kind = m.joints[i].kind;
                let mut f = composite_times_axis(kind, &ic[i]);
                mass[i][i] = select(kind, &f);
                for j in (0..i).rev() {
                    f = t_rel[j + 1].act_wrench(&f);
                    let mij = select(m.joints[j].kind, &f);
                    mass[i][j] = mij;
                    mass[j][i] = mij;
                }
            }
        } else {
            for r in 0..n {
                mass[r][..n].fill(F8::ZERO);
            }
            for i in 0..nj {
                let (ki, gi) = (m.dof_of[i], F8::splat(m.mult[i]));
                let mut f = composite_times_axis(m.joints[i].kind, &ic[i]);
                mass[ki][ki] += gi * gi * select(m.joints[i].kind, &f);
                let mut cur = i;
                while m.parents[cur] > 0 {
                    f = t_rel[cur].act_wrench(&f);
                    cur = m.parents[cur] - 1;
                    let (kj, gj) = (m.dof_of[cur], F8::splat(m.mult[cur]));
                    let mij = gi * gj * select(m.joints[cur].kind, &f);
                    mass[ki][kj] += mij;
                    mass[kj][ki] += mij;
                }
            }
        }
        for l in 0..LANES.min(count - k0) {
            let o = &mut out[(k0 + l) * n * n..(k0 + l + 1) * n * n];
            for r in 0..n {
                for c in 0..n {
                    o[r * n + c] = mass[r][c].0[l];
                }
            }
        }
    }
}
