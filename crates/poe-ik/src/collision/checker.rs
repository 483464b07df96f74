//! Distances between the arm's parts and the obstacles, by parry3d-f64 (glam types, converted at
//! this boundary).

use super::geometry::{PartShape, RobotGeometry};
use super::hull_support::HullSupport;
use super::narrow::{SCALE, Solid, pair};
use super::self_collision::SelfPairs;
use crate::collision::Scene;
use crate::collision::Shape;
use nalgebra::{Matrix3, Vector3};
use parry3d_f64::glamx::{DMat3, DPose3, DQuat, DVec3};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, HalfSpace};
use poe_core::{Data, JointKind, MAX_DOF, MAX_JOINTS, Model, Pose};
use std::sync::Arc;

/// The most sub-steps [`CollisionChecker::swept_clearance`] takes on one segment.
pub const MAX_SWEEP_STEPS: usize = 100_000;

/// The closest pair between the arm and the obstacles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Signed distance \[m\]: > 0 separated, < 0 penetrating (−depth of the smallest translation
    /// that separates the two shapes).
    pub distance: f64,
    /// Index of the part in the checker's [`RobotGeometry::parts`].
    pub part: usize,
    /// The link the part moves with (0 = base, i = after joint i).
    pub link: usize,
    /// Index of the obstacle in the [`Scene::obstacles`].
    pub obstacle: usize,
    /// The witness point on the part, in {s} \[m\] (when penetrating: the part's deepest point).
    pub point_on_link: Vector3<f64>,
    /// The witness point on the obstacle, in {s} \[m\].
    pub point_on_obstacle: Vector3<f64>,
    /// Unit normal in {s} pointing from the obstacle towards the link: translating the part by
    /// ε·normal increases `distance` by ε (to first order), also when penetrating.
    pub normal: Vector3<f64>,
}

/// parry's cylinders run along their local y axis, ours along z: parry frame = ours · Rx(π/2)
/// (which maps y to z).
fn y_to_z() -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
}

/// The parry shape of a part, in parry units (1/SCALE m), and the rotation from our part frame
/// to parry's shape frame. A hull parry cannot build (e.g. fewer than 3 distinct points; not a
/// valid part, see [`PartShape::is_valid`]) becomes the ball of its bounding radius, which
/// contains it.
fn solid_of_part(shape: &PartShape) -> (Solid, Matrix3<f64>) {
    let s = SCALE;
    match *shape {
        PartShape::ConvexHull { ref vertices } => {
            let pts: Vec<DVec3> = vertices.iter().map(|v| dvec(v) * s).collect();
            match HullSupport::from_points(&pts) {
                Some(h) => (Solid::Hull(Arc::new(h)), Matrix3::identity()),
                None => (Solid::Ball(Ball::new(shape.bounding_radius() * s)), Matrix3::identity()),
            }
        }
        PartShape::Sphere { radius } => (Solid::Ball(Ball::new(radius * s)), Matrix3::identity()),
        PartShape::Capsule { radius, half_length } => {
            (Solid::Capsule(Capsule::new_z(half_length * s, radius * s)), Matrix3::identity())
        }
        PartShape::Cylinder { radius, half_length } => {
            (Solid::Cylinder(Cylinder::new(half_length * s, radius * s)), y_to_z())
        }
        PartShape::Cuboid { half_extents } => {
            (Solid::Cuboid(Cuboid::new(dvec(&(half_extents * s)))), Matrix3::identity())
        }
    }
}

#[inline(always)]
pub(super) fn dvec(v: &Vector3<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

#[inline(always)]
pub(super) fn nvec(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra (R, p) \[m\] → glam pose (unit quaternion, translation in parry units).
#[inline(always)]
pub(super) fn dpose(t: &Pose) -> DPose3 {
    let r = &t.rotation;
    let m = DMat3::from_cols(
        DVec3::new(r[(0, 0)], r[(1, 0)], r[(2, 0)]),
        DVec3::new(r[(0, 1)], r[(1, 1)], r[(2, 1)]),
        DVec3::new(r[(0, 2)], r[(1, 2)], r[(2, 2)]),
    );
    DPose3::from_parts(dvec(&t.translation) * SCALE, DQuat::from_mat3(&m).normalize())
}

#[derive(Clone, Debug)]
pub(super) struct CheckPart {
    /// Index in the geometry's parts.
    pub(super) index: usize,
    /// Whether the part's link exists in the model (others are ignored).
    active: bool,
    pub(super) link: usize,
    /// The part frame relative to joint frame `link − 1` ({s} for the base).
    x_jp: Pose,
    /// The same for parry's frame of the shape (differs for cylinders).
    x_jp_parry: Pose,
    /// The parry frame needs a rotation (false for balls).
    pub(super) rotates: bool,
    pub(super) solid: Solid,
    /// Bounding-ball radius about the part origin \[m\].
    pub(super) bound: f64,
}

#[derive(Clone, Debug)]
struct CheckObstacle {
    pose: DPose3,
    solid: Solid,
    /// Centre of the bounding ball, or a point of the plane for a half-space.
    center: Vector3<f64>,
    /// Bounding-ball radius; `None` for a half-space (bounded by its plane instead).
    bound: Option<f64>,
    /// Outward normal of a half-space (towards the free side).
    normal: Vector3<f64>,
}

/// Distance queries between an arm's collision parts and a scene's obstacles.
///
/// Built once from a model, its geometry and a scene ([`CollisionChecker::new`]); every query
/// runs FK into a caller-owned [`Data`] and does not allocate (except `close_pairs` and
/// `part_poses` growing their output vectors, and the first penetrating pair on a thread sizing
/// that thread's EPA buffers). The checker is `Send + Sync`: share one between rayon workers,
/// each with its own `Data`. Each part × obstacle pair is
/// first bounded below by the distance between bounding balls (or, for a half-space, between
/// the part's bounding ball and the plane); only pairs that could beat the current minimum
/// reach parry's exact query, which gives the signed distance, the witness points and the
/// normal in one call: closed forms for balls, half-spaces and capsule × capsule; otherwise GJK
/// when separated and EPA when penetrating, with a capsule reduced to its segment plus radius
/// and the shapes in centimetres (parry's GJK tolerances are absolute and suit unit-sized
/// shapes; in metres its results on cylinders were off by up to ~1e-5 m, in centimetres by
/// ~3e-9 m in our tests).
#[derive(Clone, Debug)]
pub struct CollisionChecker {
    model: Model,
    pub(super) parts: Vec<CheckPart>,
    obstacles: Vec<CheckObstacle>,
    /// Self-collision pairs ([`CollisionChecker::with_self_collision`]; none by default).
    pub(super) self_pairs: SelfPairs,
    margin: f64,
    /// |o_{k+1} − o_k| at θ = 0 between consecutive joint-frame origins (k = 0..n−1); on a tree
    /// |o_k − o_{parent joint of k}| (0 for a joint on the base).
    joint_gaps: [f64; MAX_JOINTS],
    /// Largest |part point − o_m| over the parts on link m (−∞ if none), m = 1..=joint_count at
    /// index m−1.
    link_reach: [f64; MAX_JOINTS],
}

impl CollisionChecker {
    /// Precomputes each part's pose relative to its link's joint frame and the parry shapes.
    ///
    /// `geometry` parts on a link beyond `model.joint_count()` are ignored (their pose is their
    /// home);
    /// [`Clearance::part`] indexes `geometry.parts`. The scene's margin is kept
    /// for [`CollisionChecker::margin`] but not subtracted from any distance.
    pub fn new(model: &Model, geometry: &RobotGeometry, scene: &Scene) -> CollisionChecker {
        let (n, nj) = (model.dof(), model.joint_count());
        let mut data = Data::new(model);
        let zeros = [0.0; MAX_DOF];
        let _ = model.fk_space(&mut data, &zeros[..n]);
        // Parts are placed at home, every joint at 0; with mimic joints q = 0 puts them at their
        // offsets, so a tree takes the home joint frames (a chain keeps FK at 0, the same frames).
        let joint_home: Vec<Pose> = if model.is_serial() {
            (0..nj).map(|i| *data.joint_frame_pose(i)).collect()
        } else {
            (0..nj).map(|i| *model.joint_home(i)).collect()
        };
        let mut parts = Vec::with_capacity(geometry.parts.len());
        for (index, p) in geometry.parts.iter().enumerate() {
            let (solid, fix) = solid_of_part(&p.shape);
            let active = p.link <= nj;
            let x_jp = if p.link == 0 || !active { p.home } else { joint_home[p.link - 1].inv_mul(&p.home) };
            let x_jp_parry = Pose::new(x_jp.rotation * fix, x_jp.translation);
            let rotates = !matches!(p.shape, PartShape::Sphere { .. });
            let bound = p.shape.bounding_radius();
            parts.push(CheckPart { index, active, link: p.link, x_jp, x_jp_parry, rotates, solid, bound });
        }
        let obstacles = scene
            .obstacles
            .iter()
            .map(|o| {
                let as_part = match o.shape {
                    Shape::Sphere { radius } => Some(PartShape::Sphere { radius }),
                    Shape::Cuboid { half_extents } => Some(PartShape::Cuboid { half_extents }),
                    Shape::Capsule { radius, half_length } => Some(PartShape::Capsule { radius, half_length }),
                    Shape::Cylinder { radius, half_length } => Some(PartShape::Cylinder { radius, half_length }),
                    Shape::HalfSpace => None,
                };
                let (solid, fix, bound) = match as_part {
                    Some(shape) => {
                        let (solid, fix) = solid_of_part(&shape);
                        (solid, fix, Some(shape.bounding_radius()))
                    }
                    None => (Solid::HalfSpace(HalfSpace::new(DVec3::Z)), Matrix3::identity(), None),
                };
                let pose = Pose::new(o.pose.rotation * fix, o.pose.translation);
                CheckObstacle {
                    pose: dpose(&pose),
                    solid,
                    center: o.pose.translation,
                    bound,
                    normal: o.pose.rotation.column(2).into_owned(),
                }
            })
            .collect();
        let mut joint_gaps = [0.0; MAX_JOINTS];
        if model.is_serial() {
            for k in 0..n.saturating_sub(1) {
                joint_gaps[k] = (joint_home[k + 1].translation - joint_home[k].translation).norm();
            }
        } else {
            for k in 0..nj {
                let p = model.parent(k);
                if p > 0 {
                    joint_gaps[k] = (joint_home[k].translation - joint_home[p - 1].translation).norm();
                }
            }
        }
        let mut link_reach = [f64::NEG_INFINITY; MAX_JOINTS];
        for p in parts.iter().filter(|p| p.link > 0 && p.active) {
            let r = p.x_jp.translation.norm() + p.bound;
            link_reach[p.link - 1] = link_reach[p.link - 1].max(r);
        }
        CollisionChecker {
            model: model.clone(),
            parts,
            obstacles,
            self_pairs: SelfPairs::default(),
            margin: scene.margin,
            joint_gaps,
            link_reach,
        }
    }

    /// The scene's required clearance \[m\] (not applied to the distances reported here).
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// Number of parts checked.
    pub fn num_parts(&self) -> usize {
        self.parts.len()
    }

    /// Number of obstacles.
    pub fn num_obstacles(&self) -> usize {
        self.obstacles.len()
    }

    /// The model the checker was built for.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Pose in {s} of part `i`'s frame, or of its parry frame, from the joint frames in `data`.
    #[inline(always)]
    pub(super) fn part_pose(&self, data: &Data, p: &CheckPart, parry_frame: bool) -> Pose {
        let x = if parry_frame { &p.x_jp_parry } else { &p.x_jp };
        if p.link == 0 || !p.active { *x } else { data.joint_frame_pose(p.link - 1).mul(x) }
    }

    /// Lower bound on the distance between part `p` at `t_sp` and obstacle `o`.
    #[inline(always)]
    fn lower_bound(p: &CheckPart, center: &Vector3<f64>, o: &CheckObstacle) -> f64 {
        match o.bound {
            Some(b) => (center - o.center).norm() - p.bound - b,
            None => o.normal.dot(&(center - o.center)) - p.bound,
        }
    }

    /// Runs parry on one pair; `None` if the distance exceeds `prediction`.
    #[inline(always)]
    fn exact(
        &self,
        p: &CheckPart,
        pose: &DPose3,
        obstacle: usize,
        o: &CheckObstacle,
        prediction: f64,
    ) -> Option<Clearance> {
        let h = pair(&o.pose, &o.solid, pose, &p.solid, prediction)?;
        Some(Clearance {
            distance: h.dist,
            part: p.index,
            link: p.link,
            obstacle,
            point_on_link: nvec(h.point_part),
            point_on_obstacle: nvec(h.point_obstacle),
            normal: nvec(h.normal),
        })
    }

    /// The minimum over pairs at the joint frames currently in `data`.
    fn min_clearance_at(&self, data: &Data) -> Option<Clearance> {
        if self.obstacles.is_empty() {
            return None;
        }
        let mut best: Option<Clearance> = None;
        let mut best_d = f64::MAX;
        for p in self.parts.iter().filter(|p| p.active) {
            let t = self.part_pose(data, p, true);
            let mut pose: Option<DPose3> = None;
            for (j, o) in self.obstacles.iter().enumerate() {
                if Self::lower_bound(p, &t.translation, o) >= best_d {
                    continue;
                }
                let pp = *pose.get_or_insert_with(|| {
                    if p.rotates { dpose(&t) } else { DPose3::from_translation(dvec(&t.translation) * SCALE) }
                });
                if let Some(c) = self.exact(p, &pp, j, o, best_d)
                    && c.distance < best_d
                {
                    best_d = c.distance;
                    best = Some(c);
                }
            }
        }
        // With no parts there is nothing to collide: infinitely clear.
        Some(best.unwrap_or(Clearance {
            distance: f64::INFINITY,
            part: 0,
            link: 0,
            obstacle: 0,
            point_on_link: Vector3::zeros(),
            point_on_obstacle: Vector3::zeros(),
            normal: Vector3::z(),
        }))
    }

    fn invalid() -> Clearance {
        let nan = Vector3::repeat(f64::NAN);
        Clearance {
            distance: f64::NAN,
            part: 0,
            link: 0,
            obstacle: 0,
            point_on_link: nan,
            point_on_obstacle: nan,
            normal: nan,
        }
    }

    /// Minimum signed clearance over all parts × obstacles at `q` \[m\] (runs FK into `data`).
    ///
    /// `q`: joint positions (dim `model.dof()`). `None` if the scene has no obstacles. A `q` of
    /// the wrong length or with a NaN gives a distance of NaN (which fails any `≥ margin` test);
    /// a geometry without parts gives +∞. Never allocates.
    pub fn clearance(&self, data: &mut Data, q: &[f64]) -> Option<Clearance> {
        if self.obstacles.is_empty() {
            return None;
        }
        if self.model.fk_space(data, q).is_err() {
            return Some(Self::invalid());
        }
        self.min_clearance_at(data)
    }

    /// Every part × obstacle pair whose signed distance is below `cutoff` \[m\] at `q`, written into
    /// `out` (cleared first), in part-then-obstacle order. With a bad `q`, `out` stays empty.
    pub fn close_pairs(&self, data: &mut Data, q: &[f64], cutoff: f64, out: &mut Vec<Clearance>) {
        out.clear();
        if self.obstacles.is_empty() || self.model.fk_space(data, q).is_err() {
            return;
        }
        for p in self.parts.iter().filter(|p| p.active) {
            let t = self.part_pose(data, p, true);
            let mut pose: Option<DPose3> = None;
            for (j, o) in self.obstacles.iter().enumerate() {
                if Self::lower_bound(p, &t.translation, o) >= cutoff {
                    continue;
                }
                let pp = *pose.get_or_insert_with(|| {
                    if p.rotates { dpose(&t) } else { DPose3::from_translation(dvec(&t.translation) * SCALE) }
                });
                if let Some(c) = self.exact(p, &pp, j, o, cutoff)
                    && c.distance < cutoff
                {
                    out.push(c);
                }
            }
        }
    }

    /// Upper bound \[m\] on how far any part point moves along the straight joint-space segment
    /// q0 → q1: Σ_k |Δθ_k| · L_k, where for a revolute joint L_k bounds the distance from any
    /// point of a part beyond joint k to a point of joint k's axis (the sum of the fixed
    /// distances between consecutive joint-frame origins up to the part's link, plus the part's
    /// reach from its link's joint origin; prismatic extensions along the way are added at their
    /// largest |θ| on the segment), and L_k = 1 for a prismatic joint. Conservative for every
    /// posture on the segment, not only at its ends. On a tree or with mimic joints the bound is
    /// the largest, over the links with parts, of the same sum along that link's path, with
    /// |Δθ| of a mimic joint = |multiplier|·|Δθ_master| ([`CollisionChecker::tree_travel_bound`]).
    pub fn travel_bound(&self, q0: &[f64], q1: &[f64]) -> f64 {
        if !self.model.is_serial() {
            return self.tree_travel_bound(q0, q1);
        }
        let n = self.model.dof();
        let joints = self.model.joints();
        // reach[k]: largest distance from o_k to a part point on links k+1..n (0-based joint k).
        let mut total = 0.0;
        let mut reach = f64::NEG_INFINITY;
        for k in (0..n).rev() {
            if k + 1 < n {
                let mut gap = self.joint_gaps[k];
                if joints[k + 1].kind == JointKind::Prismatic {
                    gap += q0[k + 1].abs().max(q1[k + 1].abs());
                }
                reach += gap;
            }
            reach = reach.max(self.link_reach[k]);
            if reach == f64::NEG_INFINITY {
                continue;
            }
            let w = match joints[k].kind {
                JointKind::Revolute => reach,
                JointKind::Prismatic => 1.0,
            };
            total += (q1[k] - q0[k]).abs() * w;
        }
        total
    }

    /// [`CollisionChecker::travel_bound`] of a tree / mimic model: max over links m with parts of
    /// Σ_{j on m's path} |Δθ_j| L_{j,m}, L_{j,m} = reach of m's parts from o_m plus the gaps
    /// between the joint origins from j to m (each prismatic joint after j on the path adding its
    /// largest |θ| on the segment), or 1 for a prismatic j. Never allocates.
    fn tree_travel_bound(&self, q0: &[f64], q1: &[f64]) -> f64 {
        let m = &self.model;
        let mut all0 = [0.0; MAX_JOINTS];
        let mut all1 = [0.0; MAX_JOINTS];
        let nj = m.joint_count();
        if m.expand_positions(q0, &mut all0[..nj]).is_err() || m.expand_positions(q1, &mut all1[..nj]).is_err() {
            return f64::NAN;
        }
        let joints = m.all_joints();
        let mut best: f64 = 0.0;
        for link in 1..=nj {
            let mut reach = self.link_reach[link - 1];
            if reach == f64::NEG_INFINITY {
                continue;
            }
            let mut total = 0.0;
            let mut j = link - 1;
            loop {
                let w = match joints[j].kind {
                    JointKind::Revolute => reach,
                    JointKind::Prismatic => 1.0,
                };
                total += (all1[j] - all0[j]).abs() * w;
                let p = m.parent(j);
                if p == 0 {
                    break;
                }
                reach += self.joint_gaps[j];
                if joints[j].kind == JointKind::Prismatic {
                    reach += all0[j].abs().max(all1[j].abs());
                }
                j = p - 1;
            }
            best = best.max(total);
        }
        best
    }

    /// Minimum clearance over the straight joint-space segment q0 → q1, and the interpolation
    /// fraction s ∈ [0, 1] (q = q0 + s(q1 − q0)) where it occurred.
    ///
    /// Postures are checked at s = 0, 1 and in between at steps over which no part point moves
    /// more than `max_travel` \[m\] (by [`CollisionChecker::travel_bound`]); where the clearance
    /// already exceeds the running minimum by more than that, the step grows to the excess
    /// (conservative advancement: nothing in it can come closer than the running minimum). So the
    /// true minimum over the continuous segment is at least the returned distance − max_travel/2,
    /// and an obstacle thicker than `max_travel` cannot be tunnelled through. At most
    /// [`MAX_SWEEP_STEPS`] steps are taken. `None` if there are no obstacles; a NaN distance for
    /// a bad `q0`/`q1` or a non-positive `max_travel`. Never allocates.
    pub fn swept_clearance(
        &self,
        data: &mut Data,
        q0: &[f64],
        q1: &[f64],
        max_travel: f64,
    ) -> Option<(Clearance, f64)> {
        self.swept_clearance_above(data, q0, q1, max_travel, f64::INFINITY)
    }

    /// [`CollisionChecker::swept_clearance`] that resolves the minimum only where it is below
    /// `floor` \[m\] (e.g. the scene's margin): steps advance by the clearance's excess over
    /// min(running minimum, floor), so far from the obstacles they are long. The returned
    /// distance r is still a checked posture's clearance (r ≥ the true minimum), and the true
    /// minimum is ≥ min(r, floor) − max_travel/2: if r ≥ floor, the whole segment is clear by
    /// floor − max_travel/2. With `floor` = +∞ this is `swept_clearance`.
    pub fn swept_clearance_above(
        &self,
        data: &mut Data,
        q0: &[f64],
        q1: &[f64],
        max_travel: f64,
        floor: f64,
    ) -> Option<(Clearance, f64)> {
        if self.obstacles.is_empty() {
            return None;
        }
        let n = self.model.dof();
        let ok = |q: &[f64]| q.len() == n && q.iter().all(|x| x.is_finite());
        if !ok(q0) || !ok(q1) || max_travel.is_nan() || max_travel <= 0.0 || floor.is_nan() {
            return Some((Self::invalid(), 0.0));
        }
        let total = self.travel_bound(q0, q1);
        advance(q0, q1, total, max_travel, floor, |q| self.clearance(data, q), |c| c.distance)
    }

    /// The part frames in {s} at `q` (for visualisation), in part order, written into `out`
    /// (cleared first; empty for a bad `q`).
    pub fn part_poses(&self, data: &mut Data, q: &[f64], out: &mut Vec<Pose>) {
        out.clear();
        if self.model.fk_space(data, q).is_err() {
            return;
        }
        out.extend(self.parts.iter().map(|p| self.part_pose(data, p, false)));
    }
}

/// Conservative advancement along the joint-space segment q0 → q1 (q0, q1 of one length, finite;
/// `total` the travel bound of the segment, `max_travel` > 0): the distance `at` gives is taken at
/// s = 0, 1 and in between at steps of `max_travel` of travel, or of the excess of the last
/// distance over min(running minimum, `floor`) when larger — within that travel nothing can come
/// closer. Returns the smallest distance found and its s; `None` if `at` gives none. At most
/// [`MAX_SWEEP_STEPS`] steps; never allocates. Shared by the obstacle and the self checks.
pub(super) fn advance<C>(
    q0: &[f64],
    q1: &[f64],
    total: f64,
    max_travel: f64,
    floor: f64,
    mut at: impl FnMut(&[f64]) -> Option<C>,
    distance: impl Fn(&C) -> f64,
) -> Option<(C, f64)> {
    let n = q0.len();
    let min_step = (max_travel / total).max(1.0 / MAX_SWEEP_STEPS as f64);
    let mut q = [0.0; MAX_DOF];
    let mut best = at(q0)?;
    let (mut best_d, mut best_s, mut s) = (distance(&best), 0.0, 0.0);
    let mut d = best_d;
    while s < 1.0 {
        let step = if total > 0.0 { min_step.max((d - best_d.min(floor)) / total) } else { 1.0 };
        s = (s + step).min(1.0);
        for k in 0..n {
            q[k] = if s >= 1.0 { q1[k] } else { q0[k] + s * (q1[k] - q0[k]) };
        }
        let c = at(&q[..n])?;
        d = distance(&c);
        if d < best_d {
            best = c;
            best_d = d;
            best_s = s;
        }
    }
    Some((best, best_s))
}
