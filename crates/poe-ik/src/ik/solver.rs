//! The Newton–Raphson iteration behind [`super::ik`]: damped steps (Eq. 3.18–3.19) on the
//! stack ([`poe_core::dls`]), joint limits by an active set, random restarts, the null-space
//! objective, and the ranking of iterates.

use super::{
    IkError, IkFrame, IkOptions, IkSolution, IkTask, NULLSPACE_STEP_TOL, RESTART_SPAN_PRISMATIC, STALL_DECREASE,
    STALL_ITERATIONS, STALL_ITERATIONS_LIMITED,
};
use crate::rng::SplitMix64;
use nalgebra::Vector3;
use poe_core::dls::Cholesky;
use poe_core::se3::{angular, log6, point_velocity};
use poe_core::so3::{log3, rotation_angle, so3_deviation};
use poe_core::{Data, Error as CoreError, JointKind, MAX_DOF, Model, Pose, tolerance};

const TWO_PI: f64 = 2.0 * core::f64::consts::PI;

/// The rows the step works with.
#[derive(Clone, Copy, PartialEq)]
enum Rows {
    /// Full twist (ω, v) in the space or body frame.
    Twist(IkFrame),
    /// Position only, 3 rows.
    Position,
    /// (w·ω, ṗ), 6 rows.
    Weighted(f64),
}

/// Everything fixed for one call.
struct Problem<'a> {
    model: &'a Model,
    target: &'a Pose,
    n: usize,
    rows: Rows,
    check_rotation: bool,
    eps_v: f64,
    eps_omega: f64,
    max_iterations: usize,
    damping2: f64,
    error_damping: f64,
    max_step: f64,
    limits: bool,
    lower: [f64; MAX_DOF],
    upper: [f64; MAX_DOF],
    revolute: [bool; MAX_DOF],
    nullspace: Option<(&'a [f64], f64)>,
    /// More joints than task rows (a 7-DoF arm on a full pose): the attempt skips the free stage.
    redundant: bool,
    /// Joint i cannot wrap within one step: a finite range of less than 2π − `max_step`.
    never_wraps: [bool; MAX_DOF],
}

/// The outcome of one attempt (or of the whole search).
#[derive(Clone, Copy)]
struct Best {
    q: [f64; MAX_DOF],
    score: f64,
    /// ‖θ − θ_pref‖² of a converged iterate under a null-space objective (0 without one).
    cost: f64,
    error_v: f64,
    error_omega: f64,
    converged: bool,
}

impl Best {
    const NONE: Best = Best {
        q: [0.0; MAX_DOF],
        score: f64::INFINITY,
        cost: f64::INFINITY,
        error_v: f64::INFINITY,
        error_omega: f64::INFINITY,
        converged: false,
    };
}

/// Error and Jacobian at one iterate, columns of J stored contiguously.
struct Linearization {
    e: [f64; 6],
    jac: [[f64; 6]; MAX_DOF],
    error_v: f64,
    error_omega: f64,
}

pub(super) fn solve(
    model: &Model,
    data: &mut Data,
    target: &Pose,
    seed: &[f64],
    opts: &IkOptions,
    frame: IkFrame,
) -> Result<IkSolution, IkError> {
    let n = model.dof();
    if data.dof() != n {
        return Err(IkError::Input(CoreError::SizeMismatch { what: "IK data", expected: n, got: data.dof() }));
    }
    if seed.len() != n {
        return Err(IkError::Input(CoreError::SizeMismatch { what: "IK seed", expected: n, got: seed.len() }));
    }
    if let Some(index) = poe_core::first_non_finite(seed) {
        return Err(IkError::Input(CoreError::NonFinite { what: "IK seed", index }));
    }
    let finite = target.rotation.iter().chain(target.translation.iter()).all(|x| x.is_finite());
    // With finite entries the deviation is finite: a plain comparison suffices.
    if !finite || so3_deviation(&target.rotation) > tolerance::ROTATION {
        return Err(IkError::InvalidTarget);
    }
    opts.validate(model)?;

    let (rows, check_rotation) = match opts.task {
        IkTask::Full => (Rows::Twist(frame), true),
        IkTask::PositionOnly => (Rows::Position, false),
        IkTask::Weighted { orientation_weight: 0.0 } => (Rows::Position, false),
        IkTask::Weighted { orientation_weight } => (Rows::Weighted(orientation_weight), true),
    };
    let mut p = Problem {
        model,
        target,
        n,
        rows,
        check_rotation,
        eps_v: opts.eps_v,
        eps_omega: opts.eps_omega,
        max_iterations: opts.max_iterations,
        damping2: opts.damping * opts.damping,
        error_damping: opts.error_damping,
        max_step: opts.max_step,
        limits: opts.respect_limits,
        lower: [f64::NEG_INFINITY; MAX_DOF],
        upper: [f64::INFINITY; MAX_DOF],
        revolute: [false; MAX_DOF],
        nullspace: opts.nullspace.as_ref().map(|ns| (ns.preferred.as_slice(), ns.gain)),
        redundant: n > if rows == Rows::Position { 3 } else { 6 },
        never_wraps: [false; MAX_DOF],
    };
    for (i, j) in model.joints().iter().enumerate() {
        p.lower[i] = j.limits.lower;
        p.upper[i] = j.limits.upper;
        p.revolute[i] = j.kind == JointKind::Revolute;
        let range = j.limits.upper - j.limits.lower;
        p.never_wraps[i] = !p.revolute[i] || range + opts.max_step < TWO_PI;
    }

    let mut rng = SplitMix64(opts.seed);
    let mut q = [0.0; MAX_DOF];
    q[..n].copy_from_slice(seed);
    if p.limits {
        for i in 0..n {
            q[i] = p.project(i, q[i]);
        }
    }
    let mut best = Best::NONE;
    let mut iterations = 0;
    let mut attempts = 0;
    loop {
        attempts += 1;
        let (found, used) = p.attempt(data, q);
        iterations += used;
        if found.converged || found.score < best.score {
            best = found;
        }
        if best.converged || attempts > opts.restarts {
            break;
        }
        p.random_start(&mut rng, seed, &mut q);
    }
    let sol = IkSolution {
        joints: best.q[..n].to_vec(),
        converged: best.converged,
        iterations,
        attempts,
        error_omega: best.error_omega,
        error_v: best.error_v,
    };
    if sol.converged { Ok(sol) } else { Err(IkError::NotConverged { best: sol }) }
}

impl Problem<'_> {
    /// θ_i moved into its limits: a revolute joint by whole turns when that lands inside,
    /// otherwise clamped to the nearer bound (for a revolute joint, nearer around the circle).
    fn project(&self, i: usize, x: f64) -> f64 {
        let (lo, hi) = (self.lower[i], self.upper[i]);
        if x >= lo && x <= hi {
            return x;
        }
        if !self.revolute[i] || !lo.is_finite() || !hi.is_finite() {
            return x.clamp(lo, hi);
        }
        // c ∈ [lo, lo + 2π), the same angle as x.
        let c = x - TWO_PI * ((x - lo) / TWO_PI).floor();
        if c <= hi {
            return c;
        }
        if c - hi <= lo + TWO_PI - c { hi } else { lo }
    }

    /// The same angle as x within the limits if a whole turn gets there, for a revolute joint.
    #[inline]
    fn wrap(&self, i: usize, x: f64) -> Option<f64> {
        if !self.revolute[i] {
            return None;
        }
        let (lo, hi) = (self.lower[i], self.upper[i]);
        let y = if x > hi { x - TWO_PI * ((x - hi) / TWO_PI).ceil() } else { x + TWO_PI * ((lo - x) / TWO_PI).ceil() };
        (y >= lo && y <= hi).then_some(y)
    }

    fn random_start(&self, rng: &mut SplitMix64, seed: &[f64], q: &mut [f64; MAX_DOF]) {
        for i in 0..self.n {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            let (span, mid) = if self.revolute[i] { (TWO_PI, 0.0) } else { (2.0 * RESTART_SPAN_PRISMATIC, seed[i]) };
            let (a, b) = match (lo.is_finite(), hi.is_finite()) {
                (true, true) => (lo, hi),
                (true, false) => (lo, lo + span),
                (false, true) => (hi - span, hi),
                (false, false) => (mid - 0.5 * span, mid + 0.5 * span),
            };
            q[i] = a + (b - a) * rng.unit();
        }
    }

    /// Score used to rank iterates: the worst error relative to its tolerance.
    #[inline]
    fn score(&self, error_v: f64, error_omega: f64) -> f64 {
        let sv = error_v / self.eps_v;
        if self.check_rotation { sv.max(error_omega / self.eps_omega) } else { sv }
    }

    /// FK, Jacobian and error at q; false if q was refused (cannot happen: the seed is checked
    /// and steps are finite).
    #[inline]
    fn linearize(&self, data: &mut Data, q: &[f64; MAX_DOF], lin: &mut Linearization) -> bool {
        let n = self.n;
        let body = self.rows == Rows::Twist(IkFrame::Body);
        let jac = if body { self.model.jacobian_body(data, &q[..n]) } else { self.model.jacobian_space(data, &q[..n]) };
        let Ok(jac) = jac else { return false };
        for i in 0..n {
            let c = jac.column(i);
            lin.jac[i] = [c[0], c[1], c[2], c[3], c[4], c[5]];
        }
        let t_sb = *data.tool_pose();
        let dp = self.target.translation - t_sb.translation;
        lin.error_v = dp.norm();
        match self.rows {
            Rows::Twist(frame) => {
                let v_b = log6(&t_sb.inv_mul(self.target));
                lin.error_omega = angular(&v_b).norm();
                let e = if frame == IkFrame::Space { t_sb.act_twist(&v_b) } else { v_b };
                lin.e = [e[0], e[1], e[2], e[3], e[4], e[5]];
            }
            Rows::Position | Rows::Weighted(_) => {
                let r_bd = t_sb.rotation.tr_mul(&self.target.rotation);
                let p = t_sb.translation;
                let w = if let Rows::Weighted(w) = self.rows { w } else { 0.0 };
                if w > 0.0 {
                    let w_b = log3(&r_bd);
                    lin.error_omega = w_b.norm();
                    let w_s = t_sb.rotation * w_b * w;
                    lin.e = [w_s.x, w_s.y, w_s.z, dp.x, dp.y, dp.z];
                } else {
                    lin.error_omega = rotation_angle(&r_bd);
                    lin.e = [dp.x, dp.y, dp.z, 0.0, 0.0, 0.0];
                }
                // Columns become (w·ω_i, v_i + ω_i × p), or (v_i + ω_i × p, 0) for position only.
                for i in 0..n {
                    let c = &lin.jac[i];
                    let om = Vector3::new(c[0], c[1], c[2]);
                    let pd = point_velocity(&om, &Vector3::new(c[3], c[4], c[5]), &p);
                    lin.jac[i] = if w > 0.0 {
                        [w * om.x, w * om.y, w * om.z, pd.x, pd.y, pd.z]
                    } else {
                        [pd.x, pd.y, pd.z, 0.0, 0.0, 0.0]
                    };
                }
            }
        }
        true
    }

    /// One attempt from `q`: the best iterate and the number of steps taken.
    fn attempt(&self, data: &mut Data, mut q: [f64; MAX_DOF]) -> (Best, usize) {
        let mut lin = Linearization { e: [0.0; 6], jac: [[0.0; 6]; MAX_DOF], error_v: 0.0, error_omega: 0.0 };
        let mut best = Best::NONE;
        let mut reference = f64::INFINITY;
        let mut last_progress = 0;
        let mut steps = 0;
        let mut refine_progress = 0;
        // Stage 1 iterates without the active set; stage 2 (`free` false) with it. A redundant
        // chain starts in stage 2 (module docs, "Joint limits").
        let mut free = self.limits && !self.redundant;
        loop {
            if !self.linearize(data, &q, &mut lin) {
                return (best, steps);
            }
            let score = self.score(lin.error_v, lin.error_omega);
            let converged = score <= 1.0;
            if free && converged {
                free = false;
                if !self.inside(&q) {
                    // Into the limits by whole turns (same pose) or, failing that, clamped; then
                    // stage 2 from there.
                    for i in 0..self.n {
                        q[i] = self.project(i, q[i]);
                    }
                    reference = f64::INFINITY;
                    last_progress = steps;
                    continue;
                }
            }
            // Stage-1 iterates outside the limits are never kept (the start is inside). Among
            // converged iterates, the one nearest θ_pref is kept.
            let admissible = !free || self.inside(&q);
            let cost = if converged { self.nullspace_cost(&q) } else { 0.0 };
            if admissible
                && (if converged { !best.converged || cost < best.cost } else { !best.converged && score < best.score })
            {
                if converged {
                    refine_progress = steps;
                }
                best = Best { q, score, cost, error_v: lin.error_v, error_omega: lin.error_omega, converged };
            }
            if converged && self.nullspace.is_none() {
                return (best, steps);
            }
            if steps == self.max_iterations || (best.converged && steps - refine_progress >= STALL_ITERATIONS) {
                return (best, steps);
            }
            if score < reference * (1.0 - STALL_DECREASE) {
                reference = score;
                last_progress = steps;
            } else if !best.converged
                && steps - last_progress
                    >= if self.limits && !free { STALL_ITERATIONS_LIMITED } else { STALL_ITERATIONS }
            {
                if !free {
                    return (best, steps);
                }
                free = false;
                for i in 0..self.n {
                    q[i] = self.project(i, q[i]);
                }
                reference = f64::INFINITY;
                last_progress = steps;
                continue;
            }
            let constrained = self.limits && !free;
            let mut stop = [f64::NAN; MAX_DOF];
            let dq = self.step(&q, &lin, converged, constrained, &mut stop);
            steps += 1;
            if converged {
                // Null-space refinement: stop when the secondary motion has died out (or, above,
                // when no converged iterate has come nearer θ_pref for STALL_ITERATIONS steps).
                let size = dq[..self.n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
                if size < NULLSPACE_STEP_TOL {
                    return (best, steps);
                }
            }
            for i in 0..self.n {
                if !stop[i].is_nan() {
                    // Exactly at the bound, so that the next step holds it there.
                    q[i] = stop[i];
                    continue;
                }
                q[i] += dq[i];
                if constrained && !(q[i] >= self.lower[i] && q[i] <= self.upper[i]) {
                    // Only a wrapped revolute joint gets here (others were stopped at the bound).
                    q[i] = self.wrap(i, q[i]).unwrap_or_else(|| q[i].clamp(self.lower[i], self.upper[i]));
                }
            }
        }
    }

    /// ‖θ − θ_pref‖² (0 without a null-space objective).
    #[inline]
    fn nullspace_cost(&self, q: &[f64; MAX_DOF]) -> f64 {
        self.nullspace.map_or(0.0, |(pref, _)| (0..self.n).map(|i| (q[i] - pref[i]) * (q[i] - pref[i])).sum())
    }

    #[inline]
    fn inside(&self, q: &[f64; MAX_DOF]) -> bool {
        (0..self.n).all(|i| q[i] >= self.lower[i] && q[i] <= self.upper[i])
    }

    /// The step Δθ at `q` (see the module docs), with limits handled by an active set.
    #[inline]
    /// `refining`: the attempt has met the tolerances once (the null-space motion gets its full
    /// share of the step then, before only as much as the task step).
    /// `stop[i]` is set to the bound at which joint i was stopped (NaN otherwise).
    fn step(
        &self,
        q: &[f64; MAX_DOF],
        lin: &Linearization,
        refining: bool,
        limits: bool,
        stop: &mut [f64; MAX_DOF],
    ) -> [f64; MAX_DOF] {
        match self.rows {
            Rows::Position => self.step_rows::<3>(q, lin, refining, limits, stop),
            _ => self.step_rows::<6>(q, lin, refining, limits, stop),
        }
    }

    fn step_rows<const M: usize>(
        &self,
        q: &[f64; MAX_DOF],
        lin: &Linearization,
        refining: bool,
        limits: bool,
        stop: &mut [f64; MAX_DOF],
    ) -> [f64; MAX_DOF] {
        let n = self.n;
        let mut e = [0.0; M];
        e.copy_from_slice(&lin.e[..M]);
        let e2: f64 = e.iter().map(|x| x * x).sum();
        let lambda2 = self.damping2 + self.error_damping * e2;
        let mut z = [0.0; MAX_DOF];
        if let Some((pref, gain)) = self.nullspace {
            for i in 0..n {
                z[i] = gain * (pref[i] - q[i]);
            }
        }
        let null = self.nullspace.is_some();
        let mut locked = [false; MAX_DOF];
        let mut dq = [0.0; MAX_DOF];
        let mut dq_null = [0.0; MAX_DOF];
        // A = Σ J_i J_iᵀ (lower triangle) and J z over all joints, formed once; a joint locked
        // below is taken out by a rank-one downdate, as its motion is taken out of e.
        let mut a = [[0.0; M]; M];
        let mut jz = [0.0; M];
        for i in 0..n {
            let c = &lin.jac[i];
            for row in 0..M {
                for col in 0..=row {
                    a[row][col] += c[row] * c[col];
                }
            }
            if null {
                for row in 0..M {
                    jz[row] += c[row] * z[i];
                }
            }
        }
        // A joint that an earlier step stopped at a bound it cannot wrap past starts this step
        // held there (locked, no motion), and is released below if the step of the others
        // would move it inward; so the common case — the same joint pushed outward again —
        // costs one factorization, not two (module docs, "Joint limits").
        let mut held = [false; MAX_DOF];
        if limits {
            for i in 0..n {
                if (q[i] == self.upper[i] || q[i] == self.lower[i]) && self.never_wraps[i] {
                    held[i] = true;
                    locked[i] = true;
                    let c = &lin.jac[i];
                    for row in 0..M {
                        for col in 0..=row {
                            a[row][col] -= c[row] * c[col];
                        }
                        if null {
                            jz[row] -= c[row] * z[i];
                        }
                    }
                }
            }
        }
        // Each pass locks or releases at least one joint, and a released joint is never held
        // again: at most 2n + 1 passes.
        for _ in 0..=2 * n {
            let Some(l) = Cholesky::<M>::factor_raising(&a, M, lambda2) else {
                *stop = [f64::NAN; MAX_DOF];
                return [0.0; MAX_DOF];
            };
            // Task step J†e and null-space step (1 − J†J)z, from one factorization.
            let y_task = l.solve(e);
            let y_null = if null { l.solve(jz) } else { [0.0; M] };
            // A held joint's motion, were it free, has the sign of J_iᵀy (for one held joint
            // exactly the sign of its motion in the step with it free, by Sherman–Morrison).
            let mut released = false;
            for i in 0..n {
                if !held[i] {
                    continue;
                }
                let c = &lin.jac[i];
                let mut t = 0.0;
                for row in 0..M {
                    t += c[row] * y_task[row];
                }
                let outward = if q[i] == self.upper[i] { t > 0.0 } else { t < 0.0 };
                if !outward {
                    held[i] = false;
                    locked[i] = false;
                    released = true;
                    for row in 0..M {
                        for col in 0..=row {
                            a[row][col] += c[row] * c[col];
                        }
                        if null {
                            jz[row] += c[row] * z[i];
                        }
                    }
                }
            }
            if released {
                continue;
            }
            let (mut big_task, mut big_null) = (0.0f64, 0.0f64);
            for i in 0..n {
                if locked[i] {
                    continue;
                }
                let c = &lin.jac[i];
                let mut t = 0.0;
                for row in 0..M {
                    t += c[row] * y_task[row];
                }
                dq[i] = t;
                big_task = big_task.max(t.abs());
                if null {
                    let mut u = z[i];
                    for row in 0..M {
                        u -= c[row] * y_null[row];
                    }
                    dq_null[i] = u;
                    big_null = big_null.max(u.abs());
                }
            }
            if !(big_task.is_finite() && big_null.is_finite()) {
                // Cannot happen for finite inputs; never step to NaN.
                *stop = [f64::NAN; MAX_DOF];
                return [0.0; MAX_DOF];
            }
            // Task first: it gets up to max_step, the null-space motion what is left of it, and
            // until the attempt first converges no more than the task step itself (so that the
            // second-order task error its motion causes vanishes with the task step).
            let k_task = if big_task > self.max_step { self.max_step / big_task } else { 1.0 };
            let room = self.max_step - k_task * big_task;
            let cap = if refining { room } else { room.min(k_task * big_task) };
            let k_null = if big_null > cap { cap / big_null } else { 1.0 };
            for i in 0..n {
                if !locked[i] {
                    dq[i] = k_task * dq[i] + k_null * dq_null[i];
                }
            }
            if !limits {
                return dq;
            }
            let mut violated = false;
            for i in 0..n {
                if locked[i] {
                    continue;
                }
                let x = q[i] + dq[i];
                if x >= self.lower[i] && x <= self.upper[i] || self.wrap(i, x).is_some() {
                    continue;
                }
                // Stop at the bound and lock: the others take over the rest of the motion.
                let bound = if x > self.upper[i] { self.upper[i] } else { self.lower[i] };
                dq[i] = bound - q[i];
                stop[i] = bound;
                locked[i] = true;
                violated = true;
                let c = &lin.jac[i];
                for row in 0..M {
                    e[row] -= c[row] * dq[i];
                    for col in 0..=row {
                        a[row][col] -= c[row] * c[col];
                    }
                    if null {
                        jz[row] -= c[row] * z[i];
                    }
                }
            }
            if !violated {
                break;
            }
        }
        dq
    }
}
