//! The default mode's refinement: collision-aware damped least squares with three priority levels
//! (clearance constraints, the task, a null-space pull and pushes; see the [module docs](super)).

use super::planner::{Joints, Planner, Waypoint};
use crate::collision::Clearance;
use nalgebra::{DMatrix, DVector, Vector3};
use poe_core::se3::point_velocity;
use poe_core::so3::log3;
use poe_core::{Data, MAX_DOF};

#[derive(Clone, Copy)]
pub(super) struct Refined {
    pub(super) q: Joints,
    pub(super) converged: bool,
    pub(super) position_error: f64,
    pub(super) orientation_error: f64,
    pub(super) clearance: f64,
    pub(super) iterations: usize,
}

impl Planner<'_> {
    /// Collision-aware damped least squares from `start` (see the module docs).
    pub(super) fn refine(
        &self,
        data: &mut Data,
        wp: &Waypoint,
        start: &Joints,
        required: f64,
        pairs: &mut Vec<Clearance>,
    ) -> Refined {
        let n = self.n;
        let o = self.opts;
        let rows = if self.sigma_r > 0.0 { 6 } else { 3 };
        let buffer = o.clearance_buffer;
        let mut q = *start;
        let mut best: Option<Refined> = None;
        let mut last = Refined {
            q,
            converged: false,
            position_error: f64::INFINITY,
            orientation_error: f64::INFINITY,
            clearance: f64::NEG_INFINITY,
            iterations: 0,
        };
        let mut best_err = f64::INFINITY;
        let mut stall = 0usize;
        for it in 0..=o.refine_max_iterations {
            // Clearance pairs first (the checker runs its own FK), then J_s and the tool pose.
            pairs.clear();
            let reach = buffer.max(o.push_distance);
            self.checker.close_pairs(data, &q[..n], required + reach, pairs);
            let clearance = pairs.iter().map(|c| c.distance).fold(f64::INFINITY, f64::min);
            let Ok(jac) = self.model.jacobian_space(data, &q[..n]) else { break };
            let js = jac.into_owned();
            let tool = *data.tool_pose();
            let p = tool.translation;
            let e_p = wp.target.translation - p;
            let w_err = tool.rotation * log3(&tool.rotation.tr_mul(&wp.target.rotation));
            let (pe, re) = (e_p.norm(), if rows == 6 { w_err.norm() } else { 0.0 });
            let task_ok = pe <= o.eps_position && (rows == 3 || re <= o.eps_orientation);
            let clear_ok = clearance >= required;
            last = Refined {
                q,
                converged: task_ok && clear_ok,
                position_error: pe,
                orientation_error: re,
                clearance,
                iterations: it,
            };
            if last.converged {
                best = Some(last);
            }
            if it == o.refine_max_iterations {
                break;
            }
            // Stall: no 5 % fall of the task error in 8 steps while not converged.
            let score = pe / o.eps_position + re / o.eps_orientation;
            if score < best_err * 0.95 {
                best_err = score;
                stall = 0;
            } else if !last.converged {
                stall += 1;
                if stall >= 8 {
                    break;
                }
            }
            // Task rows T (m × n) and error e.
            let mut t = DMatrix::<f64>::zeros(rows, n);
            let mut e = DVector::<f64>::zeros(rows);
            for kk in 0..n {
                let w = Vector3::new(js[(0, kk)], js[(1, kk)], js[(2, kk)]);
                let v = Vector3::new(js[(3, kk)], js[(4, kk)], js[(5, kk)]);
                let pd = point_velocity(&w, &v, &p);
                for r in 0..3 {
                    t[(r, kk)] = pd[r];
                    if rows == 6 {
                        t[(3 + r, kk)] = w[r];
                    }
                }
            }
            for r in 0..3 {
                e[r] = e_p[r];
                if rows == 6 {
                    e[3 + r] = w_err[r];
                }
            }
            // Constraint gradients g_c = nᵀ J_pt(x_c) for the close pairs; pairs within the push
            // distance push the posture away in the null space (level 3).
            let mut z = DVector::<f64>::zeros(n);
            for i in 0..n {
                let (lo, hi) = (self.lower[i] + o.limit_buffer, self.upper[i] - o.limit_buffer);
                let away = if q[i] < lo {
                    lo - q[i]
                } else if q[i] > hi {
                    hi - q[i]
                } else {
                    0.0
                };
                z[i] = o.nullspace_gain * (wp.reference[i] - q[i] + away);
            }
            let mut grads: Vec<(DVector<f64>, f64)> = Vec::with_capacity(pairs.len());
            for c in pairs.iter() {
                let mut g = DVector::<f64>::zeros(n);
                for kk in 0..c.link.min(n) {
                    let w = Vector3::new(js[(0, kk)], js[(1, kk)], js[(2, kk)]);
                    let v = Vector3::new(js[(3, kk)], js[(4, kk)], js[(5, kk)]);
                    g[kk] = c.normal.dot(&point_velocity(&w, &v, &c.point_on_link));
                }
                let g2 = g.norm_squared();
                if g2 < 1e-18 {
                    continue;
                }
                let missing = required + o.push_distance - c.distance;
                if missing > 0.0 {
                    z.axpy(o.push_gain * missing / g2, &g, 1.0);
                }
                if c.distance < required + buffer {
                    grads.push((g, c.distance));
                }
            }
            let lambda2 = o.refine_damping * o.refine_damping + 0.05 * e.norm_squared();
            let target = required + 0.5 * buffer;
            let mut locked = [false; MAX_DOF];
            let mut dq = DVector::<f64>::zeros(n);
            for _pass in 0..=n {
                let mut active: Vec<usize> = Vec::new();
                for _round in 0..3 {
                    let step = prioritized_step(&grads, &active, target, &t, &e, &z, &locked[..n], lambda2);
                    dq = step;
                    let mut added = false;
                    for (ci, (g, d)) in grads.iter().enumerate() {
                        if !active.contains(&ci) && d + g.dot(&dq) < target - 1e-12 {
                            active.push(ci);
                            added = true;
                        }
                    }
                    if !added {
                        break;
                    }
                }
                let big = dq.amax();
                if big > o.max_step {
                    dq *= o.max_step / big;
                }
                let mut violated = false;
                for i in 0..n {
                    if !locked[i] && (q[i] + dq[i] > wp.upper[i] || q[i] + dq[i] < wp.lower[i]) {
                        locked[i] = true;
                        violated = true;
                    }
                }
                if !violated {
                    break;
                }
            }
            if last.converged && dq.amax() < 1e-4 {
                break;
            }
            for i in 0..n {
                q[i] = (q[i] + dq[i]).clamp(wp.lower[i], wp.upper[i]);
            }
        }
        let mut out = best.unwrap_or(last);
        // Verify with the exact minimum (close_pairs only lists pairs within the cutoff).
        out.clearance = self.checker.clearance(data, &out.q[..n]).map_or(f64::INFINITY, |c| c.distance);
        out.converged = out.converged && out.clearance >= required;
        out
    }
}

/// The damped pseudo-inverse A† = Aᵀ(AAᵀ + λ²1)⁻¹; `None` for an empty A.
pub(super) fn damped_pinv(a: &DMatrix<f64>, lambda2: f64) -> Option<DMatrix<f64>> {
    if a.nrows() == 0 {
        return None;
    }
    let mut aat = a * a.transpose();
    for r in 0..aat.nrows() {
        aat[(r, r)] += lambda2.max(1e-12);
    }
    let inv = aat.cholesky()?.inverse();
    Some(a.transpose() * inv)
}

/// One prioritised step (see the module docs): active constraints G Δθ = h first, then the task
/// in their null space, then the pull z in the null space of both. Locked joints' columns are
/// zero, so they do not move.
pub(super) fn prioritized_step(
    grads: &[(DVector<f64>, f64)],
    active: &[usize],
    target: f64,
    t: &DMatrix<f64>,
    e: &DVector<f64>,
    z: &DVector<f64>,
    locked: &[bool],
    lambda2: f64,
) -> DVector<f64> {
    let n = t.ncols();
    let mut t = t.clone();
    let mut z = z.clone();
    for i in 0..n {
        if locked[i] {
            t.column_mut(i).fill(0.0);
            z[i] = 0.0;
        }
    }
    let a = active.len();
    let mut g = DMatrix::<f64>::zeros(a, n);
    let mut h = DVector::<f64>::zeros(a);
    for (r, &ci) in active.iter().enumerate() {
        let (gc, d) = &grads[ci];
        for i in 0..n {
            g[(r, i)] = if locked[i] { 0.0 } else { gc[i] };
        }
        h[r] = target - d;
    }
    let eye = DMatrix::<f64>::identity(n, n);
    let (x1, ng) = match damped_pinv(&g, 1e-10) {
        Some(gp) => (&gp * &h, &eye - &gp * &g),
        None => (DVector::zeros(n), eye.clone()),
    };
    let tn = &t * &ng;
    let x2 = match damped_pinv(&tn, lambda2) {
        Some(p) => &ng * (p * (e - &t * &x1)),
        None => DVector::zeros(n),
    };
    let mut dq = x1 + x2;
    if z.amax() > 0.0 {
        let mut stacked = DMatrix::<f64>::zeros(a + t.nrows(), n);
        stacked.rows_mut(0, a).copy_from(&g);
        stacked.rows_mut(a, t.nrows()).copy_from(&t);
        if let Some(sp) = damped_pinv(&stacked, 1e-8) {
            let nz = &z - sp * (&stacked * &z);
            dq += nz;
        }
    }
    for i in 0..n {
        if locked[i] {
            dq[i] = 0.0;
        }
    }
    dq
}
