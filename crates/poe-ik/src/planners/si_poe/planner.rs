//! The planner: inputs, the per-waypoint loop of both modes (faithful §5.2–5.3; default with
//! warm start, refinement, swept checks and backtracking) and the diagnosis of a failed waypoint.

use super::backtrack::Goal;
use super::error::{Diagnosis, Failure, SiPoeError};
use super::fitness::CollisionTerm;
use super::options::{JointReference, Mode, SiPoeOptions, default_sigma_j};
use super::refine::{Refined, Scratch};
use super::report::{ClearanceAt, SiPoePlan, Source, WaypointReport, note_clearance};
use crate::collision::{CollisionChecker, Scene};
use crate::ik::rates::joint_rates;
use crate::ik::{IkOptions, IkTask, ik};
use crate::path::cartesian::{CartesianTrajectory, TaskSample};
use crate::path::joint::JointTrajectory;
use crate::pso::constriction;
use crate::rng::{SplitMix64, mix64};
use poe_core::{Data, MAX_DOF, Model, Pose};
use std::sync::Mutex;

/// The stream of one particle: a hash of (seed, waypoint, attempt, particle), independent of
/// which thread evaluates it.
pub(super) fn stream(seed: u64, waypoint: usize, attempt: usize, particle: usize) -> SplitMix64 {
    let mut h = mix64(seed ^ 0x5150_0E00_D15E_A5E5);
    for x in [waypoint as u64, attempt as u64, particle as u64] {
        h = mix64(h ^ x.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(0x632B_E59B_D9B4_E019));
    }
    SplitMix64(h)
}

// ---------------------------------------------------------------------------------------------
// The planner.

pub(super) type Joints = [f64; MAX_DOF];

/// Scratch `Data` shared by the worker threads: a chunk of particles takes one and gives it
/// back. Which buffer a chunk gets does not matter: every call overwrites what it reads.
pub(super) struct DataPool<'m> {
    pub(super) model: &'m Model,
    pub(super) free: Mutex<Vec<Data>>,
}

impl<'m> DataPool<'m> {
    pub(super) fn new(model: &'m Model) -> Self {
        DataPool { model, free: Mutex::new(Vec::new()) }
    }
    pub(super) fn take(&self) -> Data {
        let popped = self.free.lock().unwrap_or_else(|e| e.into_inner()).pop();
        popped.unwrap_or_else(|| Data::new(self.model))
    }
    pub(super) fn give(&self, d: Data) {
        self.free.lock().unwrap_or_else(|e| e.into_inner()).push(d);
    }
}

/// Everything fixed for one waypoint.
pub(super) struct Waypoint {
    pub(super) target: Pose,
    pub(super) reference: Joints,
    pub(super) lower: Joints,
    pub(super) upper: Joints,
    pub(super) term: CollisionTerm,
}

/// What is known of waypoint `k` before it is solved: its sample, the previous solution θ_p,
/// the predictor θ_p + Δt·θ̇_p, the null-space reference and Δt (`None` at the first).
pub(super) struct WaypointInput<'s> {
    pub(super) k: usize,
    pub(super) sample: &'s TaskSample,
    pub(super) prev: Joints,
    pub(super) pred: Joints,
    pub(super) reference: Joints,
    pub(super) dt: Option<f64>,
}

pub(super) struct Planner<'a> {
    pub(super) model: &'a Model,
    pub(super) checker: &'a CollisionChecker,
    pub(super) scene: &'a Scene,
    pub(super) opts: &'a SiPoeOptions,
    pub(super) n: usize,
    pub(super) margin: f64,
    pub(super) sigma_r: f64,
    pub(super) orientation_tracked: bool,
    pub(super) sigma_j: Vec<f64>,
    pub(super) kappa: f64,
    pub(super) particles: usize,
    pub(super) reference: JointReference,
    pub(super) filter_window: usize,
    pub(super) lower: Joints,
    pub(super) upper: Joints,
    pub(super) vmax: Joints,
    pub(super) pool: DataPool<'a>,
}

impl<'a> Planner<'a> {
    pub(super) fn new(
        model: &'a Model,
        checker: &'a CollisionChecker,
        scene: &'a Scene,
        trajectory: &CartesianTrajectory,
        opts: &'a SiPoeOptions,
    ) -> Result<Self, SiPoeError> {
        opts.validate(model)?;
        let n = model.dof();
        let orientation_tracked = opts.sigma_r > 0.0 && trajectory.orientation.tracks_orientation();
        let (mut lower, mut upper, mut vmax) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [f64::INFINITY; MAX_DOF]);
        for (i, j) in model.joints().iter().enumerate() {
            lower[i] = j.limits.lower;
            upper[i] = j.limits.upper;
            if j.limits.velocity > 0.0 && j.limits.velocity.is_finite() {
                vmax[i] = j.limits.velocity;
            }
        }
        let faithful = opts.mode == Mode::Faithful;
        Ok(Planner {
            model,
            checker,
            scene,
            opts,
            n,
            margin: opts.margin.unwrap_or(scene.margin),
            sigma_r: if orientation_tracked { opts.sigma_r } else { 0.0 },
            orientation_tracked,
            sigma_j: opts.sigma_j.clone().unwrap_or_else(|| default_sigma_j(n)),
            kappa: opts.constriction.or_else(|| constriction(opts.c1, opts.c2)).unwrap_or(1.0),
            particles: opts.particles.unwrap_or(2 * n + 1),
            reference: opts.joint_reference.unwrap_or(if faithful {
                JointReference::Previous
            } else {
                JointReference::Predicted
            }),
            filter_window: opts.filter_window.unwrap_or(if faithful { 5 } else { 1 }),
            lower,
            upper,
            vmax,
            pool: DataPool::new(model),
        })
    }

    /// The self-clearance a default-mode waypoint must keep at retry `attempt` (the self margin
    /// raised by one clearance buffer per retry, as the obstacle margin is), or `None` when
    /// self-collision is off or the checker has no self pairs.
    pub(super) fn self_required(&self, attempt: usize) -> Option<f64> {
        (self.opts.self_collision.unwrap_or(true) && self.checker.num_self_pairs() > 0)
            .then_some(self.opts.self_margin + attempt as f64 * self.opts.clearance_buffer)
    }

    pub(super) fn check_inputs(&self, times: &[f64], q0: &[f64]) -> Result<(), SiPoeError> {
        let bad = |m: String| Err(SiPoeError::InvalidInput(m));
        if q0.len() != self.n {
            return bad(format!("start joints: expected {} values, got {}", self.n, q0.len()));
        }
        if let Some(i) = poe_core::first_non_finite(q0) {
            return bad(format!("start joints[{i}] is not finite"));
        }
        if let Some(i) = (0..self.n).find(|&i| q0[i] < self.lower[i] || q0[i] > self.upper[i]) {
            return bad(format!(
                "start joint {} = {} is outside its limits [{}, {}]",
                i + 1,
                q0[i],
                self.lower[i],
                self.upper[i]
            ));
        }
        if times.is_empty() {
            return bad("no sample times".into());
        }
        if let Some(i) = times.iter().position(|t| !t.is_finite()) {
            return bad(format!("times[{i}] is not finite"));
        }
        if let Some(i) = (1..times.len()).find(|&i| !(times[i] > times[i - 1])) {
            return bad(format!("times must increase strictly: times[{i}] = {} after {}", times[i], times[i - 1]));
        }
        Ok(())
    }

    /// Up-front check: no desired tool point within the margin of an obstacle.
    pub(super) fn check_waypoints(&self, samples: &[TaskSample]) -> Result<(), SiPoeError> {
        for (k, s) in samples.iter().enumerate() {
            if let Some((d, o)) = self.scene.point_distance(&s.pose.translation)
                && d < self.margin
            {
                return Err(SiPoeError::WaypointInObstacle {
                    waypoint: k,
                    t: s.t,
                    obstacle: o,
                    name: self.scene.obstacles[o].name.clone(),
                    distance: d,
                    margin: self.margin,
                    partial: Box::new(self.empty_plan()),
                });
            }
        }
        Ok(())
    }

    pub(super) fn empty_plan(&self) -> SiPoePlan {
        SiPoePlan { trajectory: JointTrajectory::new(self.n), samples: Vec::new(), report: self.report(Vec::new()) }
    }

    pub(super) fn waypoint_box(&self, prev: &Joints, dt: Option<f64>) -> (Joints, Joints) {
        let (mut lo, mut hi) = (self.lower, self.upper);
        if let Some(dt) = dt {
            for i in 0..self.n {
                if self.vmax[i].is_finite() {
                    lo[i] = lo[i].max(prev[i] - self.vmax[i] * dt);
                    hi[i] = hi[i].min(prev[i] + self.vmax[i] * dt);
                }
            }
        }
        (lo, hi)
    }

    pub(super) fn run_faithful(&self, samples: &[TaskSample], q0: &[f64]) -> Result<SiPoePlan, SiPoeError> {
        let n = self.n;
        let mut prev = [0.0; MAX_DOF];
        prev[..n].copy_from_slice(q0);
        let mut q_all: Vec<f64> = Vec::with_capacity(samples.len() * n);
        let mut reports: Vec<WaypointReport> = Vec::with_capacity(samples.len());
        let mut data = self.pool.take();
        for (k, s) in samples.iter().enumerate() {
            let wp = Waypoint {
                target: s.pose,
                reference: prev,
                lower: self.lower,
                upper: self.upper,
                term: CollisionTerm::Points,
            };
            let sw = self.swarm(k, 0, &wp, &prev, &[]);
            let ev = self.evaluate(&mut data, &wp, &sw.gb);
            if ev.colliding && !self.scene.obstacles.is_empty() {
                let partial = self.finish_faithful(samples, &q_all, reports);
                return Err(SiPoeError::NoCollisionFreePosture {
                    waypoint: k,
                    t: s.t,
                    clearance: ev.distance,
                    margin: self.margin,
                    position_error: ev.position_error,
                    partial: Box::new(partial),
                });
            }
            reports.push(WaypointReport {
                t: s.t,
                iterations: sw.iterations,
                evaluations: sw.evaluations,
                fitness: sw.gb_f,
                refine_iterations: 0,
                source: Source::Swarm,
                extra_clearance_m: 0.0,
                position_error_m: ev.position_error,
                orientation_error_rad: ev.orientation_error,
                clearance_m: None,
                swept_clearance_m: None,
            });
            q_all.extend_from_slice(&sw.gb[..n]);
            prev = sw.gb;
        }
        self.pool.give(data);
        Ok(self.finish_faithful(samples, &q_all, reports))
    }

    pub(super) fn run_default(&self, samples: &[TaskSample], q0: &[f64]) -> Result<SiPoePlan, SiPoeError> {
        let n = self.n;
        let o = self.opts;
        let position_only = !self.orientation_tracked;
        let mut scratch = Scratch::new(self.pool.take());
        let mut start = [0.0; MAX_DOF];
        start[..n].copy_from_slice(q0);
        let mut q_all: Vec<f64> = Vec::with_capacity(samples.len() * n);
        let mut rates: Vec<([f64; MAX_DOF], [f64; MAX_DOF])> = Vec::with_capacity(samples.len());
        let mut reports: Vec<WaypointReport> = Vec::with_capacity(samples.len());
        let mut notes: Vec<[Option<ClearanceAt>; 2]> = Vec::with_capacity(samples.len());
        let mut goal: Option<Goal> = None;
        let mut backtracks = 0;
        let mut k = 0;
        while k < samples.len() {
            crate::budget::check()?;
            let s = &samples[k];
            let (prev, qd_prev) = if k == 0 {
                (start, [0.0; MAX_DOF])
            } else {
                let mut p = [0.0; MAX_DOF];
                p[..n].copy_from_slice(&q_all[(k - 1) * n..k * n]);
                (p, rates[k - 1].0)
            };
            let dt = (k > 0).then(|| s.t - samples[k - 1].t);
            let mut pred = prev;
            if let Some(dt) = dt {
                for i in 0..n {
                    pred[i] += dt * qd_prev[i];
                }
            }
            let mut reference = if self.reference == JointReference::Predicted { pred } else { prev };
            if let Some(g) = &goal
                && (g.from..=g.to).contains(&k)
            {
                // Backtracking repair: blend the reference toward the posture found at the
                // waypoint that failed, so that the null-space motion migrates the arm there.
                let f = (k - g.from + 1) as f64 / (g.to - g.from + 1) as f64;
                for i in 0..n {
                    reference[i] = g.base[i] + f * (g.q[i] - g.base[i]);
                }
            }
            let input = WaypointInput { k, sample: s, prev, pred, reference, dt };
            match self.solve_with_retries(&input, &mut scratch) {
                Ok((q, rep, note)) => {
                    let (qd, qdd) =
                        joint_rates(self.model, &mut scratch.data, &q[..n], s, position_only, o.rate_damping)
                            .unwrap_or(([0.0; MAX_DOF], [0.0; MAX_DOF]));
                    q_all.extend_from_slice(&q[..n]);
                    rates.push((qd, qdd));
                    reports.push(rep);
                    notes.push(note);
                    k += 1;
                    if goal.as_ref().is_some_and(|g| k > g.to) {
                        goal = None;
                    }
                }
                Err(failure) => {
                    let repairable = !matches!(failure, Failure::OutOfReach { .. });
                    if repairable
                        && k > 1
                        && backtracks < o.backtracks
                        && let Some(target) = self.find_goal(k, backtracks, s, &prev, &mut scratch)
                    {
                        backtracks += 1;
                        let from = k.saturating_sub(o.backtrack_window).max(1);
                        q_all.truncate(from * n);
                        rates.truncate(from);
                        reports.truncate(from);
                        notes.truncate(from);
                        let mut base = [0.0; MAX_DOF];
                        base[..n].copy_from_slice(&q_all[(from - 1) * n..from * n]);
                        goal = Some(Goal { q: target, base, from, to: k });
                        k = from;
                        continue;
                    }
                    let mut partial = self.finish_default(samples, &q_all, &rates, reports, &notes);
                    partial.report.backtracks = backtracks;
                    self.pool.give(scratch.data);
                    return Err(failure.into_error(k, s.t, (self.margin, o.self_margin), Box::new(partial)));
                }
            }
        }
        self.pool.give(scratch.data);
        let mut out = self.finish_default(samples, &q_all, &rates, reports, &notes);
        out.report.backtracks = backtracks;
        Ok(self.smooth(out))
    }

    /// One waypoint with the swept check and its retries (the required clearance raised by one
    /// buffer each): the posture, its report and the clearances noted at the sample and on the
    /// segment into it.
    pub(super) fn solve_with_retries(
        &self,
        input: &WaypointInput<'_>,
        scratch: &mut Scratch,
    ) -> Result<(Joints, WaypointReport, [Option<ClearanceAt>; 2]), Failure> {
        let WaypointInput { k, sample: s, prev, pred, reference, dt } = input;
        let (k, dt) = (*k, *dt);
        let n = self.n;
        let o = self.opts;
        let vel_dt = if o.velocity_limits { dt } else { None };
        let (lower, upper) = self.waypoint_box(prev, vel_dt);
        let mut pred = *pred;
        let mut last = Failure::NoPosture { clearance: f64::NEG_INFINITY, position_error: f64::INFINITY };
        for attempt in 0..=o.swept_retries {
            let required = self.margin + attempt as f64 * o.clearance_buffer;
            let mut wp = Waypoint {
                target: s.pose,
                reference: *reference,
                lower,
                upper,
                term: CollisionTerm::Geometry { required, self_required: self.self_required(attempt) },
            };
            self.clamp(&wp, &mut pred, None);
            let (q, mut rep) = match self.solve_default_waypoint(input, attempt, &wp, &pred, required, scratch) {
                Ok(x) => x,
                Err(best) => match self.diagnose(&mut wp, prev, &best, vel_dt, required, scratch) {
                    Diagnosis::Recovered(found) => *found,
                    Diagnosis::Velocity { joint, speed } => {
                        return Err(Failure::Velocity { joint, speed, limit: self.vmax[joint] });
                    }
                    Diagnosis::OutOfReach { position_error } => return Err(Failure::OutOfReach { position_error }),
                    Diagnosis::NoPosture => {
                        return Err(Failure::NoPosture {
                            clearance: best.clearance,
                            position_error: best.position_error,
                        });
                    }
                },
            };
            rep.t = s.t;
            rep.extra_clearance_m = required - self.margin;
            let mut note = [None, None];
            let data = &mut scratch.data;
            if let Some(c) = self.checker.clearance(data, &q[..n]) {
                rep.clearance_m = Some(c.distance);
                note_clearance(&mut note[0], &c, k, 0.0);
            }
            if k > 0
                && let Some((c, frac)) = self.checker.swept_clearance(data, &prev[..n], &q[..n], o.max_travel)
            {
                rep.swept_clearance_m = Some(c.distance);
                note_clearance(&mut note[1], &c, k - 1, frac);
                // Between its sub-samples the continuous minimum can be up to max_travel/2
                // below what the sweep returns.
                if c.distance - 0.5 * o.max_travel < self.margin {
                    last = Failure::Swept { fraction: frac, clearance: c.distance, link: c.link, obstacle: c.obstacle };
                    continue;
                }
            }
            // The same for the self pairs, against the self margin (the relative travel bound
            // of the sweep is twice the single-part one).
            if k > 0
                && self.self_required(0).is_some()
                && let Some((c, frac)) = self.checker.swept_self_clearance_above(
                    data,
                    &prev[..n],
                    &q[..n],
                    o.max_travel,
                    o.self_margin + o.max_travel,
                )
                && c.distance - 0.5 * o.max_travel < o.self_margin
            {
                last = Failure::SelfSwept {
                    fraction: frac,
                    clearance: c.distance,
                    parts: [self.checker.part_name(c.part_a).to_string(), self.checker.part_name(c.part_b).to_string()],
                };
                continue;
            }
            return Ok((q, rep, note));
        }
        Err(last)
    }

    /// One waypoint of the default mode: warm start, swarm, refinement of the best candidates.
    /// `Err` carries the best refinement outcome for the diagnosis.
    pub(super) fn solve_default_waypoint(
        &self,
        input: &WaypointInput<'_>,
        attempt: usize,
        wp: &Waypoint,
        pred: &Joints,
        required: f64,
        scratch: &mut Scratch,
    ) -> Result<(Joints, WaypointReport), Box<Refined>> {
        let (k, prev) = (input.k, &input.prev);
        let o = self.opts;
        let mut rep = WaypointReport {
            t: 0.0,
            iterations: 0,
            evaluations: 0,
            fitness: f64::INFINITY,
            refine_iterations: 0,
            source: Source::Swarm,
            extra_clearance_m: 0.0,
            position_error_m: f64::INFINITY,
            orientation_error_rad: 0.0,
            clearance_m: None,
            swept_clearance_m: None,
        };
        let extra = [*pred];
        let mut best_fail: Option<Refined> = None;
        let keep_fail = |r: Refined, best_fail: &mut Option<Refined>| {
            let worse = best_fail.as_ref().is_some_and(|b| {
                (b.clearance.min(required), -b.position_error) >= (r.clearance.min(required), -r.position_error)
            });
            if !worse {
                *best_fail = Some(r);
            }
        };
        if o.refine && o.warm_start {
            let r = self.refine(scratch, wp, pred, required);
            rep.refine_iterations += r.iterations;
            if r.converged {
                rep.evaluations += 1;
                rep.fitness = self.evaluate(&mut scratch.data, wp, &r.q).f;
                rep.source = Source::WarmStart;
                rep.position_error_m = r.position_error;
                rep.orientation_error_rad = r.orientation_error;
                return Ok((r.q, rep));
            }
            keep_fail(r, &mut best_fail);
        }
        let sw = self.swarm(k, attempt, wp, prev, &extra);
        rep.iterations = sw.iterations;
        rep.evaluations += sw.evaluations;
        rep.fitness = sw.gb_f;
        if !o.refine {
            let ev = self.evaluate(&mut scratch.data, wp, &sw.gb);
            rep.position_error_m = ev.position_error;
            rep.orientation_error_rad = ev.orientation_error;
            if ev.colliding {
                let clearance = ev.distance;
                return Err(Box::new(Refined {
                    q: sw.gb,
                    converged: false,
                    position_error: ev.position_error,
                    orientation_error: ev.orientation_error,
                    clearance,
                    iterations: 0,
                }));
            }
            return Ok((sw.gb, rep));
        }
        for (c, (cand, _)) in sw.ranked.iter().take(o.refine_candidates).enumerate() {
            let r = self.refine(scratch, wp, cand, required);
            rep.refine_iterations += r.iterations;
            if r.converged {
                rep.source = Source::Refined(c);
                rep.position_error_m = r.position_error;
                rep.orientation_error_rad = r.orientation_error;
                return Ok((r.q, rep));
            }
            keep_fail(r, &mut best_fail);
        }
        Err(Box::new(best_fail.unwrap_or(Refined {
            q: sw.gb,
            converged: false,
            position_error: f64::INFINITY,
            orientation_error: f64::INFINITY,
            clearance: f64::NEG_INFINITY,
            iterations: 0,
        })))
    }

    /// Why a waypoint failed: refines the best failed candidate again without the velocity box
    /// (if there was one) — a result inside the box after all is a solution, one outside names
    /// the joint that would be too fast — and otherwise asks IK without obstacles whether the
    /// target is reachable at all.
    pub(super) fn diagnose(
        &self,
        wp: &mut Waypoint,
        prev: &Joints,
        best: &Refined,
        vel_dt: Option<f64>,
        required: f64,
        scratch: &mut Scratch,
    ) -> Diagnosis {
        let n = self.n;
        if let Some(dt) = vel_dt {
            wp.lower = self.lower;
            wp.upper = self.upper;
            let r = self.refine(scratch, wp, &best.q, required);
            if r.converged {
                let ratio = |i: usize| (r.q[i] - prev[i]).abs() / dt / self.vmax[i];
                let joint = (0..n).max_by(|&a, &b| ratio(a).total_cmp(&ratio(b))).unwrap_or(0);
                if ratio(joint) <= 1.0 {
                    let rep = WaypointReport {
                        t: 0.0,
                        iterations: 0,
                        evaluations: 0,
                        fitness: f64::NAN,
                        refine_iterations: r.iterations,
                        source: Source::Recovered,
                        extra_clearance_m: 0.0,
                        position_error_m: r.position_error,
                        orientation_error_rad: r.orientation_error,
                        clearance_m: None,
                        swept_clearance_m: None,
                    };
                    return Diagnosis::Recovered(Box::new((r.q, rep)));
                }
                return Diagnosis::Velocity { joint, speed: (r.q[joint] - prev[joint]).abs() / dt };
            }
        }
        match self.reachable(&mut scratch.data, &wp.target, prev) {
            Err(position_error) => Diagnosis::OutOfReach { position_error },
            Ok(()) => Diagnosis::NoPosture,
        }
    }

    /// Whether IK without obstacles reaches `target` (to `eps_position`); `Err` with the best
    /// position error otherwise.
    pub(super) fn reachable(&self, data: &mut Data, target: &Pose, seed: &Joints) -> Result<(), f64> {
        let task = if self.orientation_tracked { IkTask::Full } else { IkTask::PositionOnly };
        let opts = IkOptions {
            task,
            eps_v: self.opts.eps_position,
            eps_omega: self.opts.eps_orientation,
            restarts: 10,
            seed: self.opts.seed,
            ..IkOptions::default()
        };
        match ik(self.model, data, target, &seed[..self.n], &opts) {
            Ok(_) => Ok(()),
            Err(crate::ik::IkError::NotConverged { best }) => Err(best.error_v),
            Err(_) => Err(f64::INFINITY),
        }
    }
}
