//! Batch space Jacobians (Eq. 1.11), eight configurations per lane set: the lane form of
//! [`crate::Model::jacobian_space`] (each joint's current screw axis (R e_z, p × R e_z), then
//! J = J_full G on a tree with mimic joints).

use super::fk::forward_lanes;
use super::load_lanes;
use crate::lanes::spatial::{PoseL, V6, V6_ZERO, cross};
use crate::lanes::{F8, LANES};
use crate::model::{JointKind, MAX_DOF, MAX_JOINTS, Model};

#[inline(always)]
pub(crate) fn jacobian_all_chunks(m: &Model, q: &[f64], out: &mut [f64]) {
    let (n, nj) = (m.n, m.nj);
    let mut qf = [F8::ZERO; MAX_JOINTS];
    let mut t_sj = [PoseL::ZERO; MAX_JOINTS];
    let mut jac: [V6; MAX_DOF] = [V6_ZERO; MAX_DOF];
    let path = if m.tool_link == 0 { 0 } else { m.support[m.tool_link - 1] };
    let count = out.len() / (6 * n);
    for k0 in (0..count).step_by(LANES) {
        load_lanes(m, q, k0, true, &mut qf);
        forward_lanes(m, &qf, &mut t_sj);
        if !m.serial {
            jac[..n].fill(V6_ZERO);
        }
        for i in 0..nj {
            let t = &t_sj[i];
            let z = [t.r[0][2], t.r[1][2], t.r[2][2]];
            let col: V6 = match m.joints[i].kind {
                JointKind::Revolute => {
                    let v = cross(&t.p, &z);
                    [z[0], z[1], z[2], v[0], v[1], v[2]]
                }
                JointKind::Prismatic => [F8::ZERO, F8::ZERO, F8::ZERO, z[0], z[1], z[2]],
            };
            if m.serial {
                jac[i] = col;
            } else if path & (1 << i) != 0 {
                // Column dof_of[i] += mult_i · col (the scalar path's axpy, 0 + 1·x for a DoF).
                let (k, g) = (m.dof_of[i], F8::splat(m.mult[i]));
                for r in 0..6 {
                    jac[k][r] = g * col[r] + jac[k][r];
                }
            }
        }
        for l in 0..LANES.min(count - k0) {
            let o = &mut out[(k0 + l) * 6 * n..(k0 + l + 1) * 6 * n];
            for r in 0..6 {
                for c in 0..n {
                    o[r * n + c] = jac[c][r].0[l];
                }
            }
        }
    }
}
