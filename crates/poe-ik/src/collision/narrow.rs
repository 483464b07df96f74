//! One obstacle × part pair by parry3d-f64: signed distance, witness points and normal.
//!
//! parry's own `query::contact` runs GJK on the full shapes and builds a new EPA (four heap
//! buffers) for every penetrating pair. Here the pair is dispatched by hand so that
//! - pairs with a ball or a half-space use parry's closed forms (ball × ball, point projection
//!   for ball × convex, the support point for half-space × convex): exact;
//! - a capsule is its core segment plus its radius (the signed distance of A ⊕ B_r is that of A
//!   minus r, in every regime), so capsule × capsule is parry's closed-form segment × segment
//!   and capsule × box is GJK on a polytope, which converges exactly; GJK then only iterates on
//!   curved surfaces for cylinders (accurate to ~1e-6 m relative to the distance);
//! - a convex hull (a URDF mesh's) is a polytope core of radius 0 whose support map climbs its
//!   vertex graph ([`HullSupport`], `hull_support.rs`; exact, unlike parry's linear scan not
//!   O(vertices) per call): GJK/EPA like a box, also against a ball (the ball is a point core of
//!   its radius, instead of parry's point projection, which scans every vertex); against a
//!   half-space the closed form: the signed height of the support point along the inward normal;
//! - penetrating pairs without a closed form use EPA from a per-thread instance that keeps its
//!   buffers, so no query allocates after a thread's first penetration.
//!
//! parry's GJK tolerances are absolute (e.g. a new support point within √(10 ε) ≈ 5e-8 of the
//! simplex's line counts as a duplicate and ends the iteration), tuned for shapes about 1 unit
//! across. Arm parts are centimetres across, so all parry data here is in units of
//! 1/[`SCALE`] m (centimetres). In metres, GJK results on cylinder pairs were up to ~1e-5 m
//! off; in centimetres ≤ 4e-9 m in the tests (against sampled exact SDFs). Closed forms are
//! unaffected; [`pair`] takes and returns metres.

use super::hull_support::HullSupport;
use parry3d_f64::glamx::{DPose3, DVec3};
use parry3d_f64::query::epa::EPA;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::query::{self, DefaultQueryDispatcher, QueryDispatcher};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, HalfSpace, Segment, Shape, SupportMap};
use std::cell::RefCell;
use std::sync::Arc;

/// A parry shape standing for a part or an obstacle (cylinders along parry's local y).
#[derive(Clone, Debug)]
pub(crate) enum Solid {
    Ball(Ball),
    Capsule(Capsule),
    Cylinder(Cylinder),
    Cuboid(Cuboid),
    HalfSpace(HalfSpace),
    /// A convex hull with its fast support map, shared between clones of a checker.
    Hull(Arc<HullSupport>),
}

/// The result of one pair, in {s}: shape 1 is the obstacle, shape 2 the part.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Hit {
    pub dist: f64,
    pub point_obstacle: DVec3,
    pub point_part: DVec3,
    /// Unit, from the obstacle towards the part.
    pub normal: DVec3,
}

/// A convex core (its support map) and the radius swept around it.
enum Core<'a> {
    Segment(Segment, f64),
    Cuboid(&'a Cuboid),
    Cylinder(&'a Cylinder),
    Hull(&'a HullSupport),
}

impl Core<'_> {
    fn radius(&self) -> f64 {
        match self {
            Core::Segment(_, r) => *r,
            _ => 0.0,
        }
    }
    fn support(&self) -> &dyn SupportMap {
        match self {
            Core::Segment(s, _) => s,
            Core::Cuboid(c) => *c,
            Core::Cylinder(c) => *c,
            Core::Hull(c) => *c,
        }
    }
}

impl Solid {
    fn as_dyn(&self) -> &dyn Shape {
        match self {
            Solid::Ball(s) => s,
            Solid::Capsule(s) => s,
            Solid::Cylinder(s) => s,
            Solid::Cuboid(s) => s,
            Solid::HalfSpace(s) => s,
            Solid::Hull(s) => s.polyhedron(),
        }
    }
    /// The core and radius, for the shapes without a closed form against each other.
    fn core(&self) -> Option<Core<'_>> {
        match self {
            Solid::Capsule(c) => Some(Core::Segment(c.segment, c.radius)),
            Solid::Cuboid(c) => Some(Core::Cuboid(c)),
            Solid::Cylinder(c) => Some(Core::Cylinder(c)),
            Solid::Hull(c) => Some(Core::Hull(c)),
            Solid::Ball(_) | Solid::HalfSpace(_) => None,
        }
    }
    /// The core against `other`: as [`Solid::core`], and a ball against a hull is its centre
    /// (a zero-length segment) of its radius, so that the pair runs GJK on the hull's fast
    /// support map rather than parry's point projection (a scan over the hull's vertices).
    fn core_against(&self, other: &Solid) -> Option<Core<'_>> {
        match (self, other) {
            (Solid::Ball(b), Solid::Hull(_)) => Some(Core::Segment(Segment::new(DVec3::ZERO, DVec3::ZERO), b.radius)),
            _ => self.core(),
        }
    }
}

/// parry works in units of 1/SCALE m (see the module docs).
pub(crate) const SCALE: f64 = 100.0;

thread_local! {
    static EPA_SCRATCH: RefCell<EPA> = RefCell::new(EPA::new());
}

/// Any unit vector perpendicular to the unit vector `a`.
fn perpendicular(a: DVec3) -> DVec3 {
    let t = if a.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    (t - a * a.dot(t)).normalize()
}

/// The signed distance \[m\], witness points (in {s}, m) and normal of the pair, or `None` if the
/// distance exceeds `prediction` \[m\]. Poses and shapes are in parry units (1/[`SCALE`] m).
pub(crate) fn pair(pos_obs: &DPose3, obs: &Solid, pos_part: &DPose3, part: &Solid, prediction: f64) -> Option<Hit> {
    let h = pair_scaled(pos_obs, obs, pos_part, part, prediction * SCALE)?;
    Some(Hit {
        dist: h.dist / SCALE,
        point_obstacle: h.point_obstacle / SCALE,
        point_part: h.point_part / SCALE,
        normal: h.normal,
    })
}

fn pair_scaled(pos_obs: &DPose3, obs: &Solid, pos_part: &DPose3, part: &Solid, prediction: f64) -> Option<Hit> {
    let pos12 = pos_obs.inv_mul(pos_part);
    if let (Solid::HalfSpace(h), Solid::Hull(hull)) = (obs, part) {
        // The hull's deepest point along the inward normal and its signed height.
        let n = h.normal;
        let p = pos12 * hull.local_support_point(pos12.rotation.inverse() * -n);
        let dist = n.dot(p);
        if dist > prediction {
            return None;
        }
        return Some(Hit {
            dist,
            point_obstacle: pos_obs * (p - n * dist),
            point_part: pos_obs * p,
            normal: pos_obs.rotation * n,
        });
    }
    let (Some(c1), Some(c2)) = (obs.core_against(part), part.core_against(obs)) else {
        // A ball or a half-space is involved: parry's closed forms.
        let c = DefaultQueryDispatcher.contact(&pos12, obs.as_dyn(), part.as_dyn(), prediction).ok().flatten()?;
        return Some(Hit {
            dist: c.dist,
            point_obstacle: pos_obs * c.point1,
            point_part: pos_part * c.point2,
            normal: pos_obs.rotation * c.normal1,
        });
    };
    let (r1, r2) = (c1.radius(), c2.radius());
    let reach = prediction + r1 + r2;
    // Core witness points, both in the obstacle's frame, and the normal there.
    let (p1, p2, n, core_dist) = if let (Core::Segment(s1, _), Core::Segment(s2, _)) = (&c1, &c2) {
        let (l1, l2) = query::details::closest_points_segment_segment_with_locations(&pos12, s1, s2);
        let (p1, p2) = (s1.point_at(&l1), pos12 * s2.point_at(&l2));
        let (n, d) = (p2 - p1).normalize_and_length();
        if d > reach {
            return None;
        }
        if d > 1e-12 {
            (p1, p2, n, d)
        } else {
            // Crossing axes: the depth is r1 + r2 along their common normal (the CSO is flat
            // along it), oriented from the obstacle's centre towards the part's.
            let (a1, a2) = (s1.b - s1.a, pos12.rotation * (s2.b - s2.a));
            let mut n = a1.cross(a2).try_normalize().unwrap_or_else(|| perpendicular(a1.normalize_or(DVec3::X)));
            if n.dot(pos12.translation) < 0.0 {
                n = -n;
            }
            (p1, p2, n, 0.0)
        }
    } else {
        let (g1, g2) = (c1.support(), c2.support());
        let mut simplex = VoronoiSimplex::new();
        let dir = pos12.translation.try_normalize().unwrap_or(DVec3::X);
        simplex.reset(CsoPoint::from_shapes(&pos12, g1, g2, dir));
        match gjk::closest_points(&pos12, g1, g2, reach, true, &mut simplex) {
            GJKResult::ClosestPoints(p1, p2, n) => (p1, p2, n, (p2 - p1).dot(n)),
            GJKResult::NoIntersection(_) => return None,
            _ => {
                let epa = EPA_SCRATCH.with(|e| e.borrow_mut().closest_points(&pos12, g1, g2, &simplex));
                match epa {
                    Some((p1, p2, n)) => (p1, p2, n, (p2 - p1).dot(n)),
                    // EPA gave up (a degenerate configuration): report a penetration of at
                    // least the radii between the centres, so the pair is never taken as clear.
                    None => {
                        let n = pos12.translation.try_normalize().unwrap_or(DVec3::Z);
                        (DVec3::ZERO, pos12.translation, n, -pos12.translation.length())
                    }
                }
            }
        }
    };
    let dist = core_dist - r1 - r2;
    if dist > prediction {
        return None;
    }
    Some(Hit {
        dist,
        point_obstacle: pos_obs * (p1 + n * r1),
        point_part: pos_obs * (p2 - n * r2),
        normal: pos_obs.rotation * n,
    })
}
