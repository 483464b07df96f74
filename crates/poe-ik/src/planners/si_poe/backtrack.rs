//! Backtracking repair: a clear posture at a failed waypoint, found without the velocity box, that
//! the last waypoints are re-planned toward (see the [module docs](super)).

use super::fitness::CollisionTerm;
use super::planner::{Joints, Planner, Waypoint, stream};
use super::refine::Scratch;
use crate::ik::{IkOptions, IkTask, ik};
use crate::path::cartesian::TaskSample;
use poe_core::MAX_DOF;

/// Random IK starts [`Planner::find_goal`] tries per repair.
pub(super) const GOAL_STARTS: usize = 16;

/// A backtracking repair in progress: waypoints `from..=to` are re-planned with the reference
/// blended from `base` (the posture before `from`) to `q` (found at `to`).
pub(super) struct Goal {
    pub(super) q: Joints,
    pub(super) base: Joints,
    pub(super) from: usize,
    pub(super) to: usize,
}

impl Planner<'_> {
    /// A clear posture at waypoint `k` found without the velocity box, for the backtracking
    /// repair: the swarm about θ_p and IK (position only, no obstacles) from seeded random
    /// postures, each refined with the clearance constraints; of those that converge, the one
    /// nearest θ_p.
    pub(super) fn find_goal(
        &self,
        k: usize,
        round: usize,
        s: &TaskSample,
        prev: &Joints,
        scratch: &mut Scratch,
    ) -> Option<Joints> {
        let n = self.n;
        let o = self.opts;
        let required = self.margin + o.clearance_buffer;
        let wide = |reference: Joints| Waypoint {
            target: s.pose,
            reference,
            lower: self.lower,
            upper: self.upper,
            term: CollisionTerm::Geometry { required, self_required: self.self_required(1) },
        };
        let mut found: Vec<Joints> = Vec::new();
        let sw = self.swarm(k, 1000 + round, &wide(*prev), prev, &[]);
        for (cand, _) in sw.ranked.iter().take(o.refine_candidates) {
            let r = self.refine(scratch, &wide(*cand), cand, required);
            if r.converged {
                found.push(r.q);
            }
        }
        let task = if self.orientation_tracked { IkTask::Full } else { IkTask::PositionOnly };
        let ik_opts = IkOptions { task, restarts: 0, ..IkOptions::default() };
        for a in 0..GOAL_STARTS {
            if found.len() >= 4 {
                break;
            }
            let mut rng = stream(o.seed, k, 2000 + round * GOAL_STARTS + a, 0);
            let mut x = [0.0; MAX_DOF];
            for i in 0..n {
                let (lo, hi) = (self.lower[i].max(-std::f64::consts::PI), self.upper[i].min(std::f64::consts::PI));
                x[i] = lo + (hi - lo) * rng.unit();
            }
            let Ok(sol) = ik(self.model, &mut scratch.data, &s.pose, &x[..n], &ik_opts) else { continue };
            x[..n].copy_from_slice(&sol.joints);
            let r = self.refine(scratch, &wide(x), &x, required);
            if r.converged {
                found.push(r.q);
            }
        }
        let dist = |q: &Joints| (0..n).map(|i| (q[i] - prev[i]).powi(2)).sum::<f64>();
        found.into_iter().min_by(|a, b| dist(a).total_cmp(&dist(b)))
    }
}
