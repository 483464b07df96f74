//! The multi-objective fitness (Eq. 5.6–5.10): tool position and orientation error, joint motion,
//! and the collision term (virtual points in the faithful mode, real link geometry by default).

use super::planner::{Planner, Waypoint};
use nalgebra::Vector3;
use poe_core::Data;
use poe_core::so3::rotation_angle;

/// The collision term of the fitness.
#[derive(Clone, Copy)]
pub(super) enum CollisionTerm {
    /// coll = penalty if a virtual point is within the margin (Eq. 5.10).
    Points,
    /// coll = penalty + w·(required − d) if d < required, with d the smaller of the obstacle
    /// clearance and the self-clearance shifted by required − self_required (so that a self
    /// pair closer than `self_required` costs penalty + w·(self_required − d_self)); without
    /// `self_required` (self-collision off or no pairs) the obstacles alone.
    Geometry { required: f64, self_required: Option<f64> },
}

/// One fitness evaluation.
#[derive(Clone, Copy, Debug)]
pub(super) struct Eval {
    pub(super) f: f64,
    pub(super) position_error: f64,
    pub(super) orientation_error: f64,
    /// Min distance (points or geometry) \[m\]; +∞ without obstacles.
    pub(super) distance: f64,
    pub(super) colliding: bool,
}

impl Eval {
    const WORST: Eval = Eval {
        f: f64::INFINITY,
        position_error: f64::INFINITY,
        orientation_error: 0.0,
        distance: 0.0,
        colliding: true,
    };
}

impl Planner<'_> {
    /// Signed distance of the virtual points (Eq. 5.9) to the nearest obstacle; needs FK of all
    /// frames in `data` (from [`Model::fk_all`]).
    pub(super) fn virtual_point_distance(&self, data: &Data) -> f64 {
        let mut best = f64::INFINITY;
        if self.scene.obstacles.is_empty() {
            return best;
        }
        let mut check = |p: &Vector3<f64>| {
            if let Some((d, _)) = self.scene.point_distance(p) {
                best = best.min(d);
            }
        };
        let frames = data.frame_poses();
        let chain = self.n.min(frames.len());
        for f in frames {
            check(&f.translation);
        }
        let tool = data.tool_pose().translation;
        check(&tool);
        let m = self.opts.interpolation;
        if m > 0 && chain > 0 {
            for k in 0..chain {
                let a = frames[k].translation;
                let b = if k + 1 < chain { frames[k + 1].translation } else { tool };
                for j in 1..=m {
                    let s = j as f64 / (m + 1) as f64;
                    check(&(a + (b - a) * s));
                }
            }
        }
        best
    }

    pub(super) fn evaluate(&self, data: &mut Data, wp: &Waypoint, x: &[f64]) -> Eval {
        let n = self.n;
        let (distance, colliding, coll) = match wp.term {
            CollisionTerm::Points => {
                if self.model.fk_all(data, &x[..n]).is_err() {
                    return Eval::WORST;
                }
                let d = self.virtual_point_distance(data);
                let hit = d < self.margin;
                (d, hit, if hit { self.opts.collision_penalty } else { 0.0 })
            }
            CollisionTerm::Geometry { required, self_required } => {
                // The checker runs FK into `data` (tool pose included); without obstacles it
                // does not, and FK runs here.
                let d = match self.checker.clearance(data, &x[..n]) {
                    Some(c) => c.distance,
                    None => {
                        if self.model.fk_space(data, &x[..n]).is_err() {
                            return Eval::WORST;
                        }
                        f64::INFINITY
                    }
                };
                // FK at x is in `data` now: the self pairs read its joint frames.
                let d = match self_required.and_then(|sr| self.checker.self_clearance_at(data).map(|c| (sr, c))) {
                    Some((sr, c)) => d.min(c.distance - sr + required),
                    None => d,
                };
                if d.is_nan() {
                    return Eval::WORST;
                }
                let hit = d < required;
                let coll =
                    if hit { self.opts.collision_penalty + self.opts.clearance_weight * (required - d) } else { 0.0 };
                (d, hit, coll)
            }
        };
        let t = data.tool_pose();
        let position_error = (t.translation - wp.target.translation).norm();
        let orientation_error =
            if self.sigma_r > 0.0 { rotation_angle(&t.rotation.tr_mul(&wp.target.rotation)) } else { 0.0 };
        let joint: f64 = (0..n).map(|i| self.sigma_j[i] * (x[i] - wp.reference[i]).abs()).sum();
        let f = self.opts.sigma_p * position_error + self.sigma_r * orientation_error + joint + coll;
        Eval { f, position_error, orientation_error, distance, colliding }
    }
}
