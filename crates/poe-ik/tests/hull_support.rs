//! The hill-climbing hull support map (`HullSupport`) against parry's linear scan
//! (`ConvexPolyhedron`): the same support value on random directions for random point clouds
//! and degenerate hulls (grid points on a cube's faces, circles, a cone, exact face normals);
//! GJK/EPA distances with either support map equal to 1e-12 on random poses; and the checker's
//! hull distances (which now use it, also for balls and half-spaces) against parry's own
//! queries on its `ConvexPolyhedron` and a brute-force half-space oracle.

use nalgebra::{Matrix3, Vector3};
use parry3d_f64::glamx::{DPose3, DQuat, DVec3};
use parry3d_f64::query::epa::EPA;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::query::{self, PointQuery};
use parry3d_f64::shape::{Capsule, ConvexPolyhedron, Cuboid, Cylinder, SupportMap};
use poe_core::so3::exp3;
use poe_core::{Data, Pose, robots};
use poe_ik::collision::{
    CollisionChecker, HullPoints, HullSupport, Obstacle, Part, PartShape, RobotGeometry, Scene, Shape,
};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.next() - 1.0
    }
    fn unit(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(self.sym(), self.sym(), self.sym());
            let n = v.length();
            if n > 1e-3 && n <= 1.0 {
                return v / n;
            }
        }
    }
}

fn cloud_in_box(rng: &mut Rng, n: usize) -> Vec<DVec3> {
    (0..n).map(|_| DVec3::new(rng.sym() * 3.0, rng.sym() * 2.0, rng.sym())).collect()
}

fn cloud_on_sphere(rng: &mut Rng, n: usize) -> Vec<DVec3> {
    (0..n).map(|_| rng.unit() * 5.0).collect()
}

/// A cube of half-side 2 with a 5×5 grid of points on every face (coplanar faces, points on
/// edges and inside faces).
fn grid_cube() -> Vec<DVec3> {
    let mut v = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            let (a, b) = (-2.0 + i as f64, -2.0 + j as f64);
            for s in [-2.0, 2.0] {
                v.push(DVec3::new(s, a, b));
                v.push(DVec3::new(a, s, b));
                v.push(DVec3::new(a, b, s));
            }
        }
    }
    v
}

/// Two circles of `n` points (a prism on a regular n-gon) and, with `cone`, one circle and an apex.
fn circles(n: usize, cone: bool) -> Vec<DVec3> {
    let mut v = Vec::new();
    for k in 0..n {
        let t = std::f64::consts::TAU * k as f64 / n as f64;
        v.push(DVec3::new(3.0 * t.cos(), 3.0 * t.sin(), -1.0));
        if !cone {
            v.push(DVec3::new(3.0 * t.cos(), 3.0 * t.sin(), 1.0));
        }
    }
    if cone {
        v.push(DVec3::new(0.0, 0.0, 4.0));
    }
    v
}

/// The support value by the linear scan over the hull's points (parry's own support map).
fn scan_value(poly: &ConvexPolyhedron, d: DVec3) -> f64 {
    poly.points().iter().map(|p| d.dot(*p)).fold(f64::NEG_INFINITY, f64::max)
}

/// Checks `dirs` on the hull of `pts`; returns how many support values were bit-identical.
fn check_support(pts: &[DVec3], dirs: &[DVec3], what: &str) -> usize {
    let h = HullSupport::from_points(pts).expect("a 3-D hull");
    let poly = h.polyhedron();
    let mut exact = 0;
    for d in dirs {
        let want = scan_value(poly, *d);
        assert_eq!(d.dot(poly.local_support_point(*d)), want, "{what}: parry's scan");
        let got = d.dot(h.local_support_point(*d));
        assert!((got - want).abs() <= 1e-12 * (1.0 + want.abs()), "{what}: d = {d:?}: climb {got}, scan {want}");
        exact += usize::from(got == want);
    }
    exact
}

fn random_dirs(rng: &mut Rng, n: usize) -> Vec<DVec3> {
    (0..n).map(|_| rng.unit() * (0.1 + 10.0 * rng.next())).collect()
}

#[test]
fn support_value_equals_linear_scan_on_random_clouds() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for &n in &[4, 10, 100, 1000, 5000] {
        for (k, pts) in [cloud_in_box(&mut rng, n), cloud_on_sphere(&mut rng, n)].iter().enumerate() {
            let dirs = random_dirs(&mut rng, 2000);
            let exact = check_support(pts, &dirs, &format!("cloud {k} of {n}"));
            // Random directions never tie: the climb finds the scan's vertex, bit for bit.
            assert_eq!(exact, dirs.len(), "cloud {k} of {n}");
        }
    }
}

#[test]
fn support_value_equals_linear_scan_on_degenerate_hulls() {
    let mut rng = Rng(0xD1B5_4A32_D192_ED03);
    // Exact face normals and edge/corner directions (plateaus and ties), both signs, and
    // random directions.
    let mut dirs = random_dirs(&mut rng, 2000);
    for x in [-1.0, 0.0, 1.0] {
        for y in [-1.0, 0.0, 1.0] {
            for z in [-1.0, 0.0, 1.0] {
                if x != 0.0 || y != 0.0 || z != 0.0 {
                    dirs.push(DVec3::new(x, y, z));
                }
            }
        }
    }
    check_support(&grid_cube(), &dirs, "grid cube");
    for n in [3, 8, 64, 500] {
        let mut d = dirs.clone();
        // The prism's side-face normals, inward and outward.
        for k in 0..n {
            let t = std::f64::consts::TAU * (k as f64 + 0.5) / n as f64;
            d.push(DVec3::new(t.cos(), t.sin(), 0.0));
            d.push(-DVec3::new(t.cos(), t.sin(), 0.0));
        }
        check_support(&circles(n, false), &d, &format!("prism {n}"));
        check_support(&circles(n, true), &d, &format!("cone {n}"));
    }
    // A zero direction is a tie everywhere: any vertex, value 0.
    let h = HullSupport::from_points(&grid_cube()).unwrap();
    assert_eq!(DVec3::ZERO.dot(h.local_support_point(DVec3::ZERO)), 0.0);
    // Coplanar points: parry builds a flat (two-sided) hull; the climb still agrees.
    let flat: Vec<DVec3> = (0..200).map(|_| DVec3::new(rng.sym(), rng.sym(), 0.0)).collect();
    check_support(&flat, &dirs, "flat cloud");
}

fn random_pose(rng: &mut Rng, spread: f64) -> DPose3 {
    let axis = rng.unit();
    let rot = DQuat::from_axis_angle(axis, std::f64::consts::PI * rng.sym());
    DPose3::from_parts(DVec3::new(rng.sym(), rng.sym(), rng.sym()) * spread, rot)
}

/// GJK (and EPA when penetrating) as the checker runs them, with support map `g2` for the hull:
/// the signed core distance.
fn gjk_epa(pos12: &DPose3, g1: &dyn SupportMap, g2: &dyn SupportMap, epa: &mut EPA) -> f64 {
    let mut simplex = VoronoiSimplex::new();
    let dir = pos12.translation.try_normalize().unwrap_or(DVec3::X);
    simplex.reset(CsoPoint::from_shapes(pos12, g1, g2, dir));
    match gjk::closest_points(pos12, g1, g2, 1e9, true, &mut simplex) {
        GJKResult::ClosestPoints(p1, p2, n) => (p2 - p1).dot(n),
        GJKResult::NoIntersection(_) => panic!("within 1e9"),
        _ => {
            let (p1, p2, n) = epa.closest_points(pos12, g1, g2, &simplex).expect("EPA converges");
            (p2 - p1).dot(n)
        }
    }
}

/// Shapes in parry units (cm, as the checker's), hulls ~10 cm across.
#[test]
fn gjk_epa_distances_equal_with_either_support_map() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let mut epa = EPA::new();
    let (mut separated, mut penetrating) = (0, 0);
    for case in 0..40 {
        let pts = if case % 2 == 0 { cloud_in_box(&mut rng, 200) } else { cloud_on_sphere(&mut rng, 1000) };
        let pts: Vec<DVec3> = pts.iter().map(|p| *p * 2.0).collect();
        let fast = HullSupport::from_points(&pts).unwrap();
        let other = HullSupport::from_points(&cloud_on_sphere(&mut rng, 300)).unwrap();
        let (cuboid, cyl, seg) = (
            Cuboid::new(DVec3::new(3.0, 2.0, 4.0)),
            Cylinder::new(4.0, 2.0),
            parry3d_f64::shape::Segment::new(DVec3::ZERO, DVec3::new(0.0, 0.0, 6.0)),
        );
        for _ in 0..50 {
            let pos12 = random_pose(&mut rng, 14.0);
            let cores: [(&dyn SupportMap, &dyn SupportMap); 4] =
                [(&cuboid, &cuboid), (&cyl, &cyl), (&seg, &seg), (other.polyhedron(), &other)];
            for (c, (slow1, fast1)) in cores.into_iter().enumerate() {
                let a = gjk_epa(&pos12, slow1, fast.polyhedron(), &mut epa);
                let b = gjk_epa(&pos12, fast1, &fast, &mut epa);
                // Polytope cores: GJK/EPA converge exactly, so any maximiser gives the same
                // distance. GJK's directions are often face normals of hull vertices, where
                // several vertices tie exactly and the two maps may return different ones; on
                // the curved cylinder GJK then stops on another path within its tolerance.
                let tol = if c == 1 { 1e-7 } else { 1e-12 * (1.0 + a.abs()) };
                assert!((a - b).abs() <= tol, "case {case} core {c}: scan {a}, climb {b}");
                if a > 0.0 {
                    separated += 1;
                } else {
                    penetrating += 1;
                }
            }
        }
    }
    assert!(separated > 1000 && penetrating > 1000, "{separated} separated, {penetrating} penetrating");
}

/// The checker's distance from a hull part (on the Sawyer's base, at the identity) to one
/// obstacle against parry's query on its `ConvexPolyhedron` in the obstacle's frame (in cm), and
/// against the minimum vertex height for a half-space.
#[test]
fn checker_hull_distances_match_parry_convex_polyhedron() {
    let mut rng = Rng(0x5851_F42D_4C95_7F2D);
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut penetrating = 0;
    for case in 0..200 {
        let pts: Vec<Vector3<f64>> =
            (0..300).map(|_| Vector3::new(rng.sym() * 0.06, rng.sym() * 0.04, rng.sym() * 0.05)).collect();
        let rot: Matrix3<f64> = exp3(&Vector3::new(rng.sym(), rng.sym(), rng.sym()).scale(2.0));
        let t = Vector3::new(rng.sym(), rng.sym(), rng.sym()).scale(0.1);
        let shape = match case % 4 {
            0 => Shape::Sphere { radius: 0.01 + 0.05 * rng.next() },
            1 => Shape::Cuboid { half_extents: Vector3::new(0.01 + 0.05 * rng.next(), 0.02, 0.03) },
            2 => Shape::Capsule { radius: 0.01 + 0.03 * rng.next(), half_length: 0.05 * rng.next() },
            _ => Shape::HalfSpace,
        };
        let geometry = RobotGeometry {
            parts: vec![Part {
                name: "hull".into(),
                link: 0,
                home: Pose::IDENTITY,
                shape: PartShape::ConvexHull { vertices: HullPoints::new(pts.clone()) },
            }],
        };
        let scene =
            Scene { margin: 0.0, obstacles: vec![Obstacle { name: "o".into(), shape, pose: Pose::new(rot, t) }] };
        let checker = CollisionChecker::new(&model, &geometry, &scene);
        let got = checker.clearance(&mut data, &[0.0; 7]).expect("one pair").distance;
        // The hull in the obstacle's frame, in cm.
        let local: Vec<DVec3> = pts
            .iter()
            .map(|p| {
                let l = rot.transpose() * (p - t) * 100.0;
                DVec3::new(l.x, l.y, l.z)
            })
            .collect();
        let poly = ConvexPolyhedron::from_convex_hull(&local).unwrap();
        let id = DPose3::IDENTITY;
        let want = match shape {
            Shape::Sphere { radius } => {
                let proj = poly.project_local_point(DVec3::ZERO, false);
                let d = proj.point.length() * if proj.is_inside { -1.0 } else { 1.0 };
                (d - radius * 100.0) / 100.0
            }
            Shape::Cuboid { half_extents: h } => {
                let c = Cuboid::new(DVec3::new(h.x, h.y, h.z) * 100.0);
                query::contact(&id, &c, &id, &poly, 1e9).unwrap().unwrap().dist / 100.0
            }
            Shape::Capsule { radius, half_length } => {
                let c = Capsule::new_z(half_length * 100.0, radius * 100.0);
                query::contact(&id, &c, &id, &poly, 1e9).unwrap().unwrap().dist / 100.0
            }
            _ => local.iter().map(|p| p.z).fold(f64::INFINITY, f64::min) / 100.0,
        };
        penetrating += usize::from(want < 0.0);
        // parry's capsule × convex contact runs GJK on the curved capsule (the checker: on its
        // segment core, exact), hence the slack of tests/hull.rs there.
        let tol = if matches!(shape, Shape::Capsule { .. }) { 1e-7 } else { 1e-9 };
        assert!((got - want).abs() <= tol, "case {case} ({shape:?}): checker {got}, parry {want}");
    }
    assert!(penetrating > 20 && penetrating < 180, "both regimes: {penetrating} of 200 penetrating");
}
