//! Batch inverse dynamics by recursive Newton–Euler (Eq. 1.1, §3.1.1), eight states per lane
//! set: the lane form of [`crate::Model::rnea`], on trees and mimic joints too (τ = Gᵀτ_full).

use super::{load_lanes, transpose_lanes};
use crate::lanes::spatial::{InertiaL, PoseL, V6, V6_ZERO, cross, joint_transform, splat6};
use crate::lanes::{F8, LANES};
use crate::model::{JointKind, MAX_DOF, MAX_JOINTS, Model};
use crate::rnea::Environment;

#[inline(always)]
pub(crate) fn rnea_all_chunks(m: &Model, q: &[f64], qd: &[f64], qdd: &[f64], env: &Environment, out: &mut [f64]) {
    let (n, nj) = (m.n, m.nj);
    let (mut qf, mut qdf, mut qddf) = ([F8::ZERO; MAX_JOINTS], [F8::ZERO; MAX_JOINTS], [F8::ZERO; MAX_JOINTS]);
    let mut qd_dof = [F8::ZERO; MAX_JOINTS];
    let mut t_rel = [PoseL::ZERO; MAX_JOINTS];
    let mut vel: [V6; MAX_JOINTS] = [V6_ZERO; MAX_JOINTS];
    let mut acc: [V6; MAX_JOINTS] = [V6_ZERO; MAX_JOINTS];
    let mut f_child: [V6; MAX_JOINTS] = [V6_ZERO; MAX_JOINTS];
    let mut tau = [F8::ZERO; MAX_DOF];
    let g = -env.gravity;
    let a0: V6 = [F8::ZERO, F8::ZERO, F8::ZERO, F8::splat(g.x), F8::splat(g.y), F8::splat(g.z)];
    let tip: V6 = splat6(&m.tool_in_joint.act_wrench(&env.f_tip));
    let friction = F8::splat(env.friction);
    let count = out.len() / n;
    for k0 in (0..count).step_by(LANES) {
        load_lanes(m, q, k0, true, &mut qf);
        load_lanes(m, qd, k0, false, &mut qdf);
        load_lanes(m, qdd, k0, false, &mut qddf);
        // The DoF rates for the friction term (θ̇ as given, not expanded): on a serial chain,
        // those already loaded.
        let rates = if m.serial {
            &qdf
        } else {
            transpose_lanes(qd, n, k0, &mut qd_dof);
            &qd_dof
        };
        // Forward: V_i = Ad_{T_i,p} V_p + A_i θ̇_i, V̇_i = Ad_{T_i,p} V̇_p + ad_{V_i} A_i θ̇_i + A_i θ̈_i.
        for i in 0..nj {
            let (s, c) = qf[i].sin_cos();
            let t = joint_transform(&m.x_rel[i], m.joints[i].kind, qf[i], s, c);
            t_rel[i] = t;
            let p = m.parents[i];
            let (v_prev, a_prev) = if p == 0 { (&V6_ZERO, &a0) } else { (&vel[p - 1], &acc[p - 1]) };
            let mut v = t.inv_act_twist(v_prev);
            let mut a = t.inv_act_twist(a_prev);
            let (qdi, qddi) = (qdf[i], qddf[i]);
            match m.joints[i].kind {
                JointKind::Revolute => {
                    a[0] += v[1] * qdi;
                    a[1] -= v[0] * qdi;
                    a[3] += v[4] * qdi;
                    a[4] -= v[3] * qdi;
                    a[2] += qddi;
                    v[2] += qdi;
                }
                JointKind::Prismatic => {
                    a[3] += v[1] * qdi;
                    a[4] -= v[0] * qdi;
                    a[5] += qddi;
                    v[5] += qdi;
                }
            }
            vel[i] = v;
            acc[i] = a;
            f_child[i] = V6_ZERO;
        }
        if m.tool_link > 0 {
            f_child[m.tool_link - 1] = tip;
        }
        // Backward: F_i = G_i V̇_i − ad_{V_i}ᵀ G_i V_i + Σ_children Ad_{T_c,i}ᵀ F_c.
        tau[..n].fill(F8::ZERO);
        for i in (0..nj).rev() {
            let gi = &m.inertia_j[i];
            let v = &vel[i];
            let p = InertiaL::const_mul_twist(gi, v);
            let (w, l) = ([v[0], v[1], v[2]], [v[3], v[4], v[5]]);
            let (pm, pf) = ([p[0], p[1], p[2]], [p[3], p[4], p[5]]);
            let mut f = InertiaL::const_mul_twist(gi, &acc[i]);
            let (wm, lf, wf) = (cross(&w, &pm), cross(&l, &pf), cross(&w, &pf));
            let bias = [wm[0] + lf[0], wm[1] + lf[1], wm[2] + lf[2], wf[0], wf[1], wf[2]];
            for r in 0..6 {
                f[r] += bias[r] + f_child[i][r];
            }
            let ti = match m.joints[i].kind {
                JointKind::Revolute => f[2],
                JointKind::Prismatic => f[5],
            };
            let k = m.dof_of[i];
            tau[k] += if m.joints[i].mimic.is_some() { F8::splat(m.mult[i]) * ti } else { ti };
            let parent = m.parents[i];
            if parent > 0 {
                let up = t_rel[i].act_wrench(&f);
                for r in 0..6 {
                    f_child[parent - 1][r] += up[r];
                }
            }
        }
        for j in 0..n {
            tau[j] += friction * rates[j];
        }
        if k0 + LANES <= count {
            // A whole lane set: eight stores of each torque, unrolled.
            let rows = &mut out[k0 * n..(k0 + LANES) * n];
            for (j, t) in tau[..n].iter().enumerate() {
                for (l, &x) in t.0.iter().enumerate() {
                    rows[l * n + j] = x;
                }
            }
        } else {
            for l in 0..count - k0 {
                for j in 0..n {
                    out[(k0 + l) * n + j] = tau[j].0[l];
                }
            }
        }
    }
}
