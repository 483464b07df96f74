//! Convex-hull parts (`PartShape::ConvexHull`, the shape a URDF mesh becomes) against every
//! obstacle kind, checked against closed forms: a cube given as its 8 corners and a corner
//! tetrahedron, separated and penetrating, against a sphere, a box, a capsule and a half-space;
//! a cube hull against the `Cuboid` primitive of the same size at random poses (two paths through
//! parry that must agree); bounding radius, validity and serde (old documents still load).

use nalgebra::{Matrix3, Vector3};
use poe_core::so3::exp3;
use poe_core::{Data, Pose, robots};
use poe_ik::collision::{CollisionChecker, HullPoints, Obstacle, Part, PartShape, RobotGeometry, Scene, Shape};

/// Slack for GJK/EPA results against exact values [m] (as in tests/collision.rs).
const TOL: f64 = 1e-7;

fn cube(a: f64) -> PartShape {
    let mut v = Vec::new();
    for &x in &[-a, a] {
        for &y in &[-a, a] {
            for &z in &[-a, a] {
                v.push(Vector3::new(x, y, z));
            }
        }
    }
    PartShape::ConvexHull { vertices: HullPoints::new(v) }
}

/// The tetrahedron with corners 0, s·x, s·y, s·z.
fn tetra(s: f64) -> PartShape {
    let v = vec![Vector3::zeros(), Vector3::x() * s, Vector3::y() * s, Vector3::z() * s];
    PartShape::ConvexHull { vertices: HullPoints::new(v) }
}

/// The signed distance of `shape` placed at `home` on the Sawyer's base (link 0, so every
/// configuration gives the same pose) to one obstacle.
fn distance(shape: &PartShape, home: Pose, obstacle: Obstacle) -> f64 {
    let model = robots::sawyer();
    let geometry = RobotGeometry { parts: vec![Part { name: "hull".into(), link: 0, home, shape: shape.clone() }] };
    let scene = Scene { margin: 0.0, obstacles: vec![obstacle] };
    let checker = CollisionChecker::new(&model, &geometry, &scene);
    let mut data = Data::new(&model);
    checker.clearance(&mut data, &[0.0; 7]).expect("one pair").distance
}

fn obstacle(shape: Shape, pose: Pose) -> Obstacle {
    Obstacle { name: "o".into(), shape, pose }
}

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_translation(Vector3::new(x, y, z))
}

fn close(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() <= TOL, "{what}: got {got}, want {want} (diff {:e})", got - want);
}

#[test]
fn cube_hull_against_sphere_closed_form() {
    let (a, r) = (0.05, 0.03);
    let c = cube(a);
    // Separated off a face, an edge and a corner: |c − box| − r.
    close(distance(&c, Pose::IDENTITY, Obstacle::sphere("s", Vector3::new(0.1, 0.0, 0.0), r)), 0.1 - a - r, "face");
    let e = Vector3::new(0.09, 0.08, 0.0);
    let want = ((e.x - a).powi(2) + (e.y - a).powi(2)).sqrt() - r;
    close(distance(&c, Pose::IDENTITY, Obstacle::sphere("s", e, r)), want, "edge");
    let k = Vector3::new(0.1, 0.1, 0.1);
    close(distance(&c, Pose::IDENTITY, Obstacle::sphere("s", k, r)), ((k.x - a) * 3f64.sqrt()) - r, "corner");
    // Penetrating: centre outside by 0.01 (depth r − 0.01) and inside (depth (a − |c|∞) + r).
    close(distance(&c, Pose::IDENTITY, Obstacle::sphere("s", Vector3::new(a + 0.01, 0.0, 0.0), r)), 0.01 - r, "pen");
    close(
        distance(&c, Pose::IDENTITY, Obstacle::sphere("s", Vector3::new(0.03, 0.01, 0.0), r)),
        -(a - 0.03) - r,
        "deep",
    );
    // The part's pose counts: the cube moved by +0.2 x.
    close(distance(&c, at(0.2, 0.0, 0.0), Obstacle::sphere("s", Vector3::new(0.3, 0.0, 0.0), r)), 0.1 - a - r, "moved");
}

#[test]
fn cube_hull_against_box_capsule_halfspace_closed_form() {
    let a = 0.05;
    let c = cube(a);
    let b = Shape::Cuboid { half_extents: Vector3::new(0.02, 0.03, 0.04) };
    close(distance(&c, Pose::IDENTITY, obstacle(b, at(a + 0.02 + 0.015, 0.0, 0.0))), 0.015, "box separated");
    close(distance(&c, Pose::IDENTITY, obstacle(b, at(a + 0.02 - 0.004, 0.01, 0.0))), -0.004, "box penetrating");
    let cap = Shape::Capsule { radius: 0.02, half_length: 0.1 };
    close(distance(&c, Pose::IDENTITY, obstacle(cap, at(a + 0.02 + 0.03, 0.0, 0.0))), 0.03, "capsule separated");
    close(distance(&c, Pose::IDENTITY, obstacle(cap, at(a + 0.02 - 0.006, 0.0, 0.0))), -0.006, "capsule penetrating");
    // A half-space (free side +z of its frame), tilted: min over the corners of n·(v − p0).
    let rot = exp3(&Vector3::new(0.3, -0.5, 0.2));
    let n = rot.column(2).into_owned();
    for (off, what) in [(-0.12, "half-space separated"), (-0.02, "half-space penetrating")] {
        let p0 = n * off;
        let corners = match cube(a) {
            PartShape::ConvexHull { vertices } => vertices.to_vec(),
            _ => unreachable!(),
        };
        let want = corners.iter().map(|v| n.dot(&(v - p0))).fold(f64::INFINITY, f64::min);
        close(distance(&c, Pose::IDENTITY, obstacle(Shape::HalfSpace, Pose::new(rot, p0))), want, what);
    }
}

#[test]
fn tetrahedron_hull_closed_forms() {
    let (s, r) = (0.1, 0.02);
    let t = tetra(s);
    // Beyond the slanted face, on its normal through the centroid: (3u − s)/√3 − r.
    let u = 0.1;
    let want = (3.0 * u - s) / 3f64.sqrt() - r;
    close(distance(&t, Pose::IDENTITY, Obstacle::sphere("s", Vector3::repeat(u), r)), want, "slanted face");
    // Behind the corner at the origin: |c| − r.
    let c = Vector3::new(-0.03, -0.02, -0.04);
    close(distance(&t, Pose::IDENTITY, Obstacle::sphere("s", c, r)), c.norm() - r, "corner");
    // A sphere centred at the centroid: depth = distance to the nearest face (the slanted one,
    // s/(4√3)) + r.
    let want = -(s / (4.0 * 3f64.sqrt())) - r;
    close(distance(&t, Pose::IDENTITY, Obstacle::sphere("s", Vector3::repeat(s / 4.0), r)), want, "centroid");
    // A box below the z = 0 face: separated by its gap.
    let b = Shape::Cuboid { half_extents: Vector3::new(0.2, 0.2, 0.01) };
    close(distance(&t, Pose::IDENTITY, obstacle(b, at(0.0, 0.0, -0.01 - 0.007))), 0.007, "box under face");
    close(distance(&t, Pose::IDENTITY, obstacle(b, at(0.0, 0.0, -0.01 + 0.003))), -0.003, "box into face");
}

/// A cube hull and the `Cuboid` primitive of the same size, at the same random poses against
/// random obstacles, give the same signed distance (separated and penetrating).
#[test]
fn cube_hull_matches_cuboid_primitive() {
    let mut seed = 0x1234_5678_9abc_def1_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let a = 0.04;
    let (hull, prim) = (cube(a), PartShape::Cuboid { half_extents: Vector3::repeat(a) });
    let mut penetrating = 0;
    for i in 0..200 {
        let rot: Matrix3<f64> = exp3(&Vector3::new(next() - 0.5, next() - 0.5, next() - 0.5).scale(4.0));
        let home = Pose::new(rot, Vector3::new(next() - 0.5, next() - 0.5, next() - 0.5).scale(0.1));
        let orot: Matrix3<f64> = exp3(&Vector3::new(next() - 0.5, next() - 0.5, next() - 0.5).scale(4.0));
        let opose = Pose::new(orot, Vector3::new(next() - 0.5, next() - 0.5, next() - 0.5).scale(0.2));
        let shape = match i % 4 {
            0 => Shape::Sphere { radius: 0.02 + 0.05 * next() },
            1 => Shape::Cuboid { half_extents: Vector3::new(0.01 + 0.05 * next(), 0.01 + 0.05 * next(), 0.03) },
            2 => Shape::Capsule { radius: 0.02 + 0.03 * next(), half_length: 0.05 * next() },
            _ => Shape::HalfSpace,
        };
        let dh = distance(&hull, home, obstacle(shape, opose));
        let dp = distance(&prim, home, obstacle(shape, opose));
        penetrating += usize::from(dp < 0.0);
        assert!((dh - dp).abs() <= TOL, "case {i} ({shape:?}): hull {dh}, cuboid {dp}");
    }
    assert!(penetrating > 20 && penetrating < 180, "both regimes covered: {penetrating} of 200 penetrating");
}

#[test]
fn bounding_radius_validity_and_serde() {
    let c = cube(0.05);
    assert!((c.bounding_radius() - 0.05 * 3f64.sqrt()).abs() < 1e-15);
    assert!(c.is_valid());
    assert!(tetra(0.1).is_valid());
    let flat = PartShape::ConvexHull {
        vertices: HullPoints::new(vec![Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::new(1.0, 1.0, 0.0)]),
    };
    assert!(!flat.is_valid(), "coplanar points span no volume");
    let three = PartShape::ConvexHull { vertices: HullPoints::new(vec![Vector3::zeros(), Vector3::x(), Vector3::y()]) };
    assert!(!three.is_valid());
    let nan = PartShape::ConvexHull {
        vertices: HullPoints::new(vec![Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::new(0.0, 0.0, f64::NAN)]),
    };
    assert!(!nan.is_valid());
    // The checker still handles a flat "hull" (parry builds the flat polygon): the unit square
    // at z = 0 is 3 − 0.5 from a ball of radius 0.5 at (0, 0, 3).
    let d = distance(&flat, Pose::IDENTITY, Obstacle::sphere("s", Vector3::new(0.0, 0.0, 3.0), 0.5));
    close(d, 2.5, "flat hull");

    let json = serde_json::to_string(&tetra(0.1)).unwrap();
    assert!(json.starts_with(r#"{"kind":"convex-hull","vertices":[[0.0,0.0,0.0],"#), "{json}");
    let back: PartShape = serde_json::from_str(&json).unwrap();
    assert_eq!(back, tetra(0.1));
    let old: PartShape = serde_json::from_str(r#"{"kind": "capsule", "radius": 0.05, "half_length": 0.1}"#).unwrap();
    assert_eq!(old, PartShape::Capsule { radius: 0.05, half_length: 0.1 });
}
