//! The default mode's refinement: collision-aware damped least squares with three priority levels
//! (clearance constraints, the task, a null-space pull and pushes; see the [module docs](super)).
//!
//! Every step is solved on the stack with [`poe_core::dls`]: after the first call has grown the
//! [`Scratch`] buffers to the number of close pairs, an iteration allocates nothing (a counting
//! allocator checks this in `crates/poe-ik/tests/si_poe.rs`).

use super::fitness::CollisionTerm;
use super::planner::{Joints, Planner, Waypoint};
use crate::collision::{Clearance, SelfClearance};
use poe_core::dls::{Cholesky, gram_of_rows};
use poe_core::so3::log3;
use poe_core::{Data, MAX_DOF};

/// Most rows of one prioritised step: active clearance constraints plus the task rows (3 or 6).
/// Constraints beyond [`MAX_ACTIVE`] are not activated in a step (the remaining ones still push
/// in the null space); with 7 joints more than a handful is already degenerate.
pub const MAX_ROWS: usize = 32;
/// Most active clearance constraints in one step (rows left beside 6 task rows).
pub const MAX_ACTIVE: usize = MAX_ROWS - 6;
/// A step counts as progress when the task score falls below this fraction of the best so far
/// (a 5 % fall) …
pub const STALL_RATIO: f64 = 0.95;
/// … and the refinement stops after this many steps without progress while not converged.
pub const STALL_STEPS: usize = 8;
/// Active-set rounds per pass: constraints the step would violate are added and the step solved
/// again, at most this many times.
pub const ACTIVE_SET_ROUNDS: usize = 3;
/// Error-proportional part of the damping, λ² = `refine_damping`² + this·‖e‖² (as [`crate::ik`]).
pub const ERROR_DAMPING: f64 = 0.05;
/// λ² of the clearance constraints' pseudo-inverse (level 1).
pub const CONSTRAINT_DAMPING2: f64 = 1e-10;
/// λ² of the stacked constraint-and-task pseudo-inverse whose null space the pull lives in
/// (level 3).
pub const STACK_DAMPING2: f64 = 1e-8;
/// Smallest λ² of any pseudo-inverse of the step.
pub const DAMPING2_FLOOR: f64 = 1e-12;
/// A pair whose gradient ‖g‖² is below this (the link point does not move with the joints) gives
/// no constraint and no push.
pub const MIN_GRADIENT2: f64 = 1e-18;
/// A constraint is activated when the step would take its distance below the target by more than
/// this \[m\].
pub const ACTIVE_SLACK_M: f64 = 1e-12;
/// A converged refinement stops once its null-space motion has died out: ‖Δθ‖∞ below this.
pub const SETTLED_STEP: f64 = 1e-4;

/// A row of the constraint Jacobian: g = nᵀJ_pt(x) of one close pair and its distance.
#[derive(Clone, Copy)]
pub(super) struct Gradient {
    pub(super) g: Joints,
    pub(super) distance: f64,
}

/// The buffers one refinement (and the rest of a waypoint's solve) works in, kept across calls.
pub(super) struct Scratch {
    pub(super) data: Data,
    pub(super) pairs: Vec<Clearance>,
    pub(super) self_pairs: Vec<SelfClearance>,
    pub(super) grads: Vec<Gradient>,
}

impl Scratch {
    pub(super) fn new(data: Data) -> Scratch {
        Scratch { data, pairs: Vec::new(), self_pairs: Vec::new(), grads: Vec::new() }
    }
}

#[derive(Clone, Copy)]
pub(super) struct Refined {
    pub(super) q: Joints,
    pub(super) converged: bool,
    pub(super) position_error: f64,
    pub(super) orientation_error: f64,
    pub(super) clearance: f64,
    pub(super) iterations: usize,
}

/// The task rows T (r × n, r = 3 or 6: the tool point Jacobian, then ω_k) and error e.
struct Task {
    rows: usize,
    t: [[f64; MAX_DOF]; 6],
    e: [f64; 6],
}

impl Planner<'_> {
    /// Collision-aware damped least squares from `start` (see the module docs).
    pub(super) fn refine(&self, s: &mut Scratch, wp: &Waypoint, start: &Joints, required: f64) -> Refined {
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
        // Self pairs are held at self_required: their distances enter shifted by
        // required − self_required, so one target serves both kinds of constraint.
        let self_required = match wp.term {
            CollisionTerm::Geometry { self_required, .. } => self_required,
            CollisionTerm::Points => None,
        };
        let shift = self_required.map_or(0.0, |sr| required - sr);
        for it in 0..=o.refine_max_iterations {
            // Clearance pairs first (the checker runs its own FK), then J_s and the tool pose.
            s.pairs.clear();
            let reach = buffer.max(o.push_distance);
            self.checker.close_pairs(&mut s.data, &q[..n], required + reach, &mut s.pairs);
            let mut clearance = s.pairs.iter().map(|c| c.distance).fold(f64::INFINITY, f64::min);
            s.self_pairs.clear();
            if let Some(sr) = self_required {
                self.checker.close_self_pairs(&mut s.data, &q[..n], sr + buffer, &mut s.self_pairs);
                clearance = s.self_pairs.iter().map(|c| c.distance + shift).fold(clearance, f64::min);
            }
            if self.model.jacobian_space(&mut s.data, &q[..n]).is_err() {
                break;
            }
            let data = &s.data;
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
            // Stall: no fall of the task error by STALL_RATIO in STALL_STEPS steps while not
            // converged.
            let score = pe / o.eps_position + re / o.eps_orientation;
            if score < best_err * STALL_RATIO {
                best_err = score;
                stall = 0;
            } else if !last.converged {
                stall += 1;
                if stall >= STALL_STEPS {
                    break;
                }
            }
            // Task rows T (r × n) and error e.
            let mut task = Task { rows, t: [[0.0; MAX_DOF]; 6], e: [0.0; 6] };
            let jac = data.jacobian();
            for kk in 0..n {
                let pd = data.point_jacobian_column(kk, &p);
                for r in 0..3 {
                    task.t[r][kk] = pd[r];
                    if rows == 6 {
                        task.t[3 + r][kk] = jac[(r, kk)];
                    }
                }
            }
            for r in 0..3 {
                task.e[r] = e_p[r];
                if rows == 6 {
                    task.e[3 + r] = w_err[r];
                }
            }
            // Constraint gradients g_c = nᵀ J_pt(x_c) for the close pairs; pairs within the push
            // distance push the posture away in the null space (level 3).
            let mut z = [0.0; MAX_DOF];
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
            s.grads.clear();
            for c in s.pairs.iter() {
                let mut g = [0.0; MAX_DOF];
                // Only the DoFs that move the pair's link (on a tree or with mimic joints not
                // simply those before it) move its witness point.
                for kk in 0..n {
                    if self.model.moves(kk, c.link) {
                        g[kk] = c.normal.dot(&self.model.point_jacobian_column(data, kk, c.link, &c.point_on_link));
                    }
                }
                let g2: f64 = g[..n].iter().map(|x| x * x).sum();
                if g2 < MIN_GRADIENT2 {
                    continue;
                }
                let missing = required + o.push_distance - c.distance;
                if missing > 0.0 {
                    let k = o.push_gain * missing / g2;
                    for i in 0..n {
                        z[i] += k * g[i];
                    }
                }
                if c.distance < required + buffer {
                    s.grads.push(Gradient { g, distance: c.distance });
                }
            }
            // Self pairs: both parts move, so the gradient of their distance is
            // nᵀ(J_a(x_a) − J_b(x_b)) with n from b towards a. Within the clearance buffer of
            // self_required they are constraints and push in the null space (the obstacle pairs
            // push from push_distance on; a self pair only from the buffer, so that the parts an
            // arm carries a few cm apart, e.g. the Sawyer's head and right_l2 at 4 cm, do not
            // perturb plans that never come near self-contact).
            for c in s.self_pairs.iter() {
                let mut g = [0.0; MAX_DOF];
                for kk in 0..n {
                    let mut v = nalgebra::Vector3::zeros();
                    if self.model.moves(kk, c.link_a) {
                        v += self.model.point_jacobian_column(data, kk, c.link_a, &c.point_a);
                    }
                    if self.model.moves(kk, c.link_b) {
                        v -= self.model.point_jacobian_column(data, kk, c.link_b, &c.point_b);
                    }
                    g[kk] = c.normal.dot(&v);
                }
                let g2: f64 = g[..n].iter().map(|x| x * x).sum();
                if g2 < MIN_GRADIENT2 {
                    continue;
                }
                let distance = c.distance + shift;
                let missing = required + buffer - distance;
                if missing > 0.0 {
                    let k = o.push_gain * missing / g2;
                    for i in 0..n {
                        z[i] += k * g[i];
                    }
                }
                s.grads.push(Gradient { g, distance });
            }
            let e2: f64 = task.e[..rows].iter().map(|x| x * x).sum();
            let lambda2 = o.refine_damping * o.refine_damping + ERROR_DAMPING * e2;
            let target = required + 0.5 * buffer;
            let mut locked = [false; MAX_DOF];
            let mut dq = [0.0; MAX_DOF];
            for _pass in 0..=n {
                let (mut active, mut count) = ([0usize; MAX_ACTIVE], 0);
                for _round in 0..ACTIVE_SET_ROUNDS {
                    let step = Step { grads: &s.grads, active: &active[..count], target, locked: &locked, n, lambda2 };
                    dq = step.solve(&task, &z);
                    let mut added = false;
                    for (ci, g) in s.grads.iter().enumerate() {
                        let after = g.distance + (0..n).map(|i| g.g[i] * dq[i]).sum::<f64>();
                        if count < MAX_ACTIVE && !active[..count].contains(&ci) && after < target - ACTIVE_SLACK_M {
                            active[count] = ci;
                            count += 1;
                            added = true;
                        }
                    }
                    if !added {
                        break;
                    }
                }
                let big = amax(&dq[..n]);
                if big > o.max_step {
                    let k = o.max_step / big;
                    for x in dq[..n].iter_mut() {
                        *x *= k;
                    }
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
            if last.converged && amax(&dq[..n]) < SETTLED_STEP {
                break;
            }
            for i in 0..n {
                q[i] = (q[i] + dq[i]).clamp(wp.lower[i], wp.upper[i]);
            }
        }
        let mut out = best.unwrap_or(last);
        // Verify with the exact minimum (close_pairs only lists pairs within the cutoff).
        out.clearance = self.checker.clearance(&mut s.data, &out.q[..n]).map_or(f64::INFINITY, |c| c.distance);
        if self_required.is_some()
            && let Some(c) = self.checker.self_clearance(&mut s.data, &out.q[..n])
        {
            out.clearance = out.clearance.min(c.distance + shift);
        }
        out.converged = out.converged && out.clearance >= required;
        out
    }
}

/// max |x_i|.
fn amax(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// One prioritised step's constraints: the active rows of `grads`, the distance they are held
/// at, the joints locked at a bound for this step (their columns are zero, so they do not move)
/// and the task damping.
struct Step<'a> {
    grads: &'a [Gradient],
    active: &'a [usize],
    target: f64,
    locked: &'a [bool; MAX_DOF],
    n: usize,
    lambda2: f64,
}

impl Step<'_> {
    /// Active constraints G Δθ = h first, then the task in their null space, then the pull z in
    /// the null space of both (see the module docs); every pseudo-inverse is the damped
    /// A† = Aᵀ(AAᵀ + λ²1)⁻¹ of [`poe_core::dls`].
    fn solve(&self, task: &Task, z: &Joints) -> Joints {
        let n = self.n;
        let free = |i: usize| !self.locked[i];
        let r = task.rows;
        let mut t = [[0.0; MAX_DOF]; 6];
        for row in 0..r {
            for i in (0..n).filter(|&i| free(i)) {
                t[row][i] = task.t[row][i];
            }
        }
        let mut zf = [0.0; MAX_DOF];
        for i in (0..n).filter(|&i| free(i)) {
            zf[i] = z[i];
        }
        let a = self.active.len();
        // Rows: the active constraints, then the task (the stacked matrix of level 3).
        let mut rows = [[0.0; MAX_DOF]; MAX_ROWS];
        let mut h = [0.0; MAX_ROWS];
        for (k, &ci) in self.active.iter().enumerate() {
            let gc = &self.grads[ci];
            for i in (0..n).filter(|&i| free(i)) {
                rows[k][i] = gc.g[i];
            }
            h[k] = self.target - gc.distance;
        }
        rows[a..a + r].copy_from_slice(&t[..r]);
        let row_dot = |row: &[f64; MAX_DOF], x: &Joints| (0..n).map(|i| row[i] * x[i]).sum::<f64>();
        // Level 1: x1 = G†h and the projector N_G = 1 − G†G.
        let mut x1 = [0.0; MAX_DOF];
        let mut ng = [[0.0; MAX_DOF]; MAX_DOF];
        for i in 0..n {
            ng[i][i] = 1.0;
        }
        if a > 0
            && let Some(l) = Cholesky::<MAX_ROWS>::factor(
                &gram_of_rows(&rows[..a], a, n),
                a,
                CONSTRAINT_DAMPING2.max(DAMPING2_FLOOR),
            )
        {
            let y = l.solve(h);
            for i in 0..n {
                x1[i] = (0..a).map(|k| rows[k][i] * y[k]).sum();
            }
            // (G†G)_ij = Σ_k G_ki (K⁻¹ G)_kj, one solve per column j of G.
            for j in 0..n {
                let mut col = [0.0; MAX_ROWS];
                for k in 0..a {
                    col[k] = rows[k][j];
                }
                let y = l.solve(col);
                for i in 0..n {
                    ng[i][j] -= (0..a).map(|k| rows[k][i] * y[k]).sum::<f64>();
                }
            }
        }
        // Level 2: Δθ_T = N_G (T N_G)†(e − T x1).
        let mut tn = [[0.0; MAX_DOF]; 6];
        for row in 0..r {
            for j in 0..n {
                tn[row][j] = (0..n).map(|i| t[row][i] * ng[i][j]).sum();
            }
        }
        let mut dq = x1;
        if let Some(l) = Cholesky::<6>::factor(&gram_of_rows(&tn[..r], r, n), r, self.lambda2.max(DAMPING2_FLOOR)) {
            let mut rhs = [0.0; 6];
            for row in 0..r {
                rhs[row] = task.e[row] - row_dot(&t[row], &x1);
            }
            let y = l.solve(rhs);
            let w: Joints =
                core::array::from_fn(|i| if i < n { (0..r).map(|row| tn[row][i] * y[row]).sum() } else { 0.0 });
            for i in 0..n {
                dq[i] += (0..n).map(|j| ng[i][j] * w[j]).sum::<f64>();
            }
        }
        // Level 3: the pull in the null space of constraints and task, z − S†S z.
        if amax(&zf[..n]) > 0.0 {
            let m = a + r;
            if let Some(l) = Cholesky::<MAX_ROWS>::factor(&gram_of_rows(&rows[..m], m, n), m, STACK_DAMPING2) {
                let mut sz = [0.0; MAX_ROWS];
                for k in 0..m {
                    sz[k] = row_dot(&rows[k], &zf);
                }
                let y = l.solve(sz);
                for i in 0..n {
                    dq[i] += zf[i] - (0..m).map(|k| rows[k][i] * y[k]).sum::<f64>();
                }
            }
        }
        for i in 0..n {
            if self.locked[i] {
                dq[i] = 0.0;
            }
        }
        dq
    }
}
