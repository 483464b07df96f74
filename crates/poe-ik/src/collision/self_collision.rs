//! Self-collision: the signed distance between pairs of the arm's own parts (issue #16 item 2).
//!
//! Which pairs are checked: every pair of parts on *different* bodies (poe link indices; a
//! URDF link fixed to a chain link rides on the same body and is never checked against it),
//! except the allowed ones of an [`AllowedCollisions`]:
//! - from an SRDF: exactly its `<disable_collisions link1= link2=>` pairs (URDF link names,
//!   matched against [`super::Part::name`]; `poe_io::urdf::srdf` reads the file);
//! - otherwise the default rule ([`AllowedCollisions::default_rule`]), as MoveIt's setup
//!   assistant makes its "Adjacent" and "Default" pairs: a body and its parent body, plus every
//!   pair whose distance at the reference posture is ≤ [`CONTACT_TOLERANCE`]. The reference
//!   posture is θ = 0 with each joint clamped into its position limits.
//!
//! The queries mirror the obstacle ones ([`CollisionChecker::clearance`],
//! [`CollisionChecker::close_pairs`], [`CollisionChecker::swept_clearance_above`]): a broad
//! phase by bounding balls (|c_a − c_b| − r_a − r_b is a lower bound on the pair's distance),
//! then [`super::narrow::pair`] on the pairs that could beat the running minimum. None
//! allocates (`close_self_pairs` grows its output vector only).

use super::checker::{CollisionChecker, dpose, dvec, nvec};
use super::geometry::RobotGeometry;
use super::narrow::{SCALE, pair};
use nalgebra::Vector3;
use parry3d_f64::glamx::DPose3;
use poe_core::{Data, Model};
use serde::{Deserialize, Serialize};

/// Default smallest self-clearance SI-PoE keeps between two parts that may collide \[m\]
/// (1 cm: the obstacle margin of a typical task, and enough to absorb the capsule stand-ins'
/// rounding of real link surfaces near a joint).
pub const DEFAULT_SELF_MARGIN: f64 = 0.01;

/// The default rule allows a pair whose distance at the reference posture is at most this \[m\]
/// (MoveIt's "Default" pairs, in collision at the default posture): the default self margin,
/// so that the reference posture is always self-clear by it. On the built-in Sawyer this adds
/// right_arm_base_link–right_l1_2, 7.0 mm apart at θ = 0 (its base cylinder and the j1 housing).
pub const CONTACT_TOLERANCE: f64 = DEFAULT_SELF_MARGIN;

/// Where the allowed pairs came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum AllowedSource {
    /// An SRDF's `<disable_collisions>` (`path`: the file, `None` for SRDF text).
    Srdf { path: Option<String> },
    /// [`AllowedCollisions::default_rule`]: adjacent bodies plus pairs within
    /// `contact_tolerance_m` at the reference posture.
    Default { contact_tolerance_m: f64 },
}

/// The pairs of parts (by name: URDF link names) that are never checked for self-collision,
/// and where that list came from. Serialized with a [`crate::robot::Robot`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AllowedCollisions {
    pub source: AllowedSource,
    /// Unordered name pairs, each stored (smaller, larger) and sorted.
    pub pairs: Vec<[String; 2]>,
}

fn ordered(a: &str, b: &str) -> [String; 2] {
    if a <= b { [a.to_string(), b.to_string()] } else { [b.to_string(), a.to_string()] }
}

/// The reference posture of the default rule: θ = 0 clamped into each joint's position limits.
pub fn reference_posture(model: &Model) -> Vec<f64> {
    model.joints().iter().map(|j| 0.0f64.clamp(j.limits.lower, j.limits.upper)).collect()
}

impl AllowedCollisions {
    /// A list from explicit name pairs (duplicates and order do not matter).
    pub fn from_pairs<S: AsRef<str>>(source: AllowedSource, pairs: &[(S, S)]) -> AllowedCollisions {
        let mut v: Vec<[String; 2]> = pairs.iter().map(|(a, b)| ordered(a.as_ref(), b.as_ref())).collect();
        v.sort();
        v.dedup();
        AllowedCollisions { source, pairs: v }
    }

    /// The default rule (see the [module docs](self)): the names of every pair of parts on
    /// different bodies where one body is the other's parent body, or whose signed distance at
    /// [`reference_posture`] is ≤ [`CONTACT_TOLERANCE`].
    pub fn default_rule(model: &Model, geometry: &RobotGeometry) -> AllowedCollisions {
        let nj = model.joint_count();
        let parts = &geometry.parts;
        let parent_body = |l: usize| if l == 0 { None } else { Some(model.parent(l - 1)) };
        let everything = AllowedCollisions { source: AllowedSource::Srdf { path: None }, pairs: Vec::new() };
        let checker = CollisionChecker::new(model, geometry, &crate::collision::Scene::default())
            .with_self_collision(geometry, &everything);
        let mut data = Data::new(model);
        let q = reference_posture(model);
        let mut close = Vec::new();
        checker.close_self_pairs(&mut data, &q, CONTACT_TOLERANCE + 1e-12, &mut close);
        let mut pairs: Vec<(String, String)> = Vec::new();
        for (i, a) in parts.iter().enumerate() {
            for b in &parts[i + 1..] {
                if a.link == b.link || a.link > nj || b.link > nj {
                    continue;
                }
                if parent_body(a.link) == Some(b.link) || parent_body(b.link) == Some(a.link) {
                    pairs.push((a.name.clone(), b.name.clone()));
                }
            }
        }
        for c in &close {
            pairs.push((parts[c.part_a].name.clone(), parts[c.part_b].name.clone()));
        }
        AllowedCollisions::from_pairs(AllowedSource::Default { contact_tolerance_m: CONTACT_TOLERANCE }, &pairs)
    }

    /// Whether the pair (`a`, `b`) of part names is allowed (never checked).
    pub fn allows(&self, a: &str, b: &str) -> bool {
        let key = ordered(a, b);
        self.pairs.binary_search(&key).is_ok()
    }

    /// One line for the robot's notes: the count, the source and the names.
    pub fn describe(&self) -> String {
        let source = match &self.source {
            AllowedSource::Srdf { path: Some(p) } => format!("from the SRDF {p}"),
            AllowedSource::Srdf { path: None } => "from the SRDF text".to_string(),
            AllowedSource::Default { contact_tolerance_m } => format!(
                "by the default rule (adjacent bodies, and pairs within {contact_tolerance_m} m at θ = 0 clamped \
                 into the limits)"
            ),
        };
        let names: Vec<String> = self.pairs.iter().map(|[a, b]| format!("{a}–{b}")).collect();
        let list = if names.is_empty() { "none".to_string() } else { names.join(", ") };
        format!("self-collision: {} pairs allowed {source}: {list}", self.pairs.len())
    }
}

/// The closest pair of the arm's own parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfClearance {
    /// Signed distance \[m\] (< 0: penetration depth).
    pub distance: f64,
    /// The two parts ([`RobotGeometry::parts`] indices) and their links.
    pub part_a: usize,
    pub part_b: usize,
    pub link_a: usize,
    pub link_b: usize,
    /// Witness points on part a and part b, in {s} \[m\].
    pub point_a: Vector3<f64>,
    pub point_b: Vector3<f64>,
    /// Unit normal in {s} from part b towards part a: moving a by ε·normal (or b by −ε·normal)
    /// increases `distance` by ε to first order.
    pub normal: Vector3<f64>,
}

impl SelfClearance {
    const CLEAR: SelfClearance = SelfClearance {
        distance: f64::INFINITY,
        part_a: 0,
        part_b: 0,
        link_a: 0,
        link_b: 0,
        point_a: Vector3::new(0.0, 0.0, 0.0),
        point_b: Vector3::new(0.0, 0.0, 0.0),
        normal: Vector3::new(0.0, 0.0, 1.0),
    };
    fn invalid() -> SelfClearance {
        let nan = Vector3::repeat(f64::NAN);
        SelfClearance { distance: f64::NAN, point_a: nan, point_b: nan, normal: nan, ..SelfClearance::CLEAR }
    }
}

/// The checked pairs of a [`CollisionChecker`] (empty until
/// [`CollisionChecker::with_self_collision`]).
#[derive(Clone, Debug, Default)]
pub(super) struct SelfPairs {
    /// (a, b) indices into the checker's parts, a < b.
    pairs: Vec<(usize, usize)>,
    /// Part names, by part index (for messages).
    names: Vec<String>,
}

impl CollisionChecker {
    /// This checker with self-collision checks: every pair of active parts of `geometry` (the
    /// geometry the checker was built from) on different bodies that `allowed` does not allow.
    pub fn with_self_collision(mut self, geometry: &RobotGeometry, allowed: &AllowedCollisions) -> CollisionChecker {
        let nj = self.model().joint_count();
        let parts = &geometry.parts;
        let mut pairs = Vec::new();
        for (i, a) in parts.iter().enumerate() {
            for (j, b) in parts.iter().enumerate().skip(i + 1) {
                if a.link != b.link && a.link <= nj && b.link <= nj && !allowed.allows(&a.name, &b.name) {
                    pairs.push((i, j));
                }
            }
        }
        self.self_pairs = SelfPairs { pairs, names: parts.iter().map(|p| p.name.clone()).collect() };
        self
    }

    /// Number of part pairs checked for self-collision.
    pub fn num_self_pairs(&self) -> usize {
        self.self_pairs.pairs.len()
    }

    /// The checked pairs by part name, in check order.
    pub fn self_pair_names(&self) -> Vec<(String, String)> {
        let n = &self.self_pairs.names;
        self.self_pairs.pairs.iter().map(|&(a, b)| (n[a].clone(), n[b].clone())).collect()
    }

    /// The name of part `i` ("" if there is none).
    pub fn part_name(&self, i: usize) -> &str {
        self.self_pairs.names.get(i).map_or("", String::as_str)
    }

    /// Visits every checked pair whose bounding-ball lower bound is below `cutoff()` (read
    /// before each pair, so a shrinking running minimum prunes the rest), with the exact result
    /// when it is below `cutoff()`.
    fn for_self_pairs(&self, data: &Data, mut cutoff: impl FnMut() -> f64, mut visit: impl FnMut(SelfClearance)) {
        for &(ia, ib) in &self.self_pairs.pairs {
            let (a, b) = (&self.parts[ia], &self.parts[ib]);
            let ta = self.part_pose(data, a, true);
            let tb = self.part_pose(data, b, true);
            let c = cutoff();
            if (ta.translation - tb.translation).norm() - a.bound - b.bound >= c {
                continue;
            }
            let pose = |p: &super::checker::CheckPart, t: &poe_core::Pose| {
                if p.rotates { dpose(t) } else { DPose3::from_translation(dvec(&t.translation) * SCALE) }
            };
            if let Some(h) = pair(&pose(b, &tb), &b.solid, &pose(a, &ta), &a.solid, c)
                && h.dist < c
            {
                visit(SelfClearance {
                    distance: h.dist,
                    part_a: a.index,
                    part_b: b.index,
                    link_a: a.link,
                    link_b: b.link,
                    point_a: nvec(h.point_part),
                    point_b: nvec(h.point_obstacle),
                    normal: nvec(h.normal),
                });
            }
        }
    }

    /// The smallest signed distance over the checked self pairs at `q` (runs FK into `data`).
    /// `None` without checked pairs; a NaN distance for a `q` of the wrong length or with a NaN.
    /// Never allocates.
    pub fn self_clearance(&self, data: &mut Data, q: &[f64]) -> Option<SelfClearance> {
        if self.self_pairs.pairs.is_empty() {
            return None;
        }
        if self.model().fk_space(data, q).is_err() {
            return Some(SelfClearance::invalid());
        }
        self.self_clearance_at(data)
    }

    /// [`CollisionChecker::self_clearance`] at the joint frames already in `data` (from a
    /// `fk_space`, `fk_all`, `jacobian_space` or clearance query at the posture wanted).
    pub fn self_clearance_at(&self, data: &Data) -> Option<SelfClearance> {
        if self.self_pairs.pairs.is_empty() {
            return None;
        }
        let mut best = SelfClearance::CLEAR;
        let best_d = std::cell::Cell::new(f64::INFINITY);
        self.for_self_pairs(
            data,
            || best_d.get(),
            |c| {
                best_d.set(c.distance);
                best = c;
            },
        );
        Some(best)
    }

    /// Every checked self pair closer than `cutoff` \[m\] at `q`, into `out` (cleared first; empty
    /// for a bad `q`).
    pub fn close_self_pairs(&self, data: &mut Data, q: &[f64], cutoff: f64, out: &mut Vec<SelfClearance>) {
        out.clear();
        if self.self_pairs.pairs.is_empty() || self.model().fk_space(data, q).is_err() {
            return;
        }
        self.for_self_pairs(data, || cutoff, |c| out.push(c));
    }

    /// Upper bound \[m\] on how much the distance of any self pair can change along the straight
    /// segment q0 → q1: both parts move, each by at most [`CollisionChecker::travel_bound`], so
    /// the relative travel is at most twice it.
    pub fn self_travel_bound(&self, q0: &[f64], q1: &[f64]) -> f64 {
        2.0 * self.travel_bound(q0, q1)
    }

    /// [`CollisionChecker::swept_clearance_above`] for the self pairs: postures at s = 0, 1 and in
    /// between at steps over which no pair's distance can change by more than `max_travel`
    /// (by [`CollisionChecker::self_travel_bound`]), longer where the distance exceeds
    /// min(running minimum, `floor`). The true minimum over the segment is ≥ min(r, floor) −
    /// max_travel/2 for the returned r. `None` without checked pairs; NaN for bad input. Never
    /// allocates.
    pub fn swept_self_clearance_above(
        &self,
        data: &mut Data,
        q0: &[f64],
        q1: &[f64],
        max_travel: f64,
        floor: f64,
    ) -> Option<(SelfClearance, f64)> {
        if self.self_pairs.pairs.is_empty() {
            return None;
        }
        let n = self.model().dof();
        let ok = |q: &[f64]| q.len() == n && q.iter().all(|x| x.is_finite());
        if !ok(q0) || !ok(q1) || max_travel.is_nan() || max_travel <= 0.0 || floor.is_nan() {
            return Some((SelfClearance::invalid(), 0.0));
        }
        let total = self.self_travel_bound(q0, q1);
        super::checker::advance(q0, q1, total, max_travel, floor, |q| self.self_clearance(data, q), |c| c.distance)
    }
}
