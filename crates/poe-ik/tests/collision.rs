//! Collision geometry and clearance queries, checked against an independent distance computed
//! here without parry: the parts' surfaces are sampled on grids of spacing `H` (4 mm) and the
//! obstacles' exact signed distance functions (`Obstacle::signed_distance`) are minimised over
//! the samples, with the part poses from poe-core FK of frames added at the parts' home poses.
//! For a separated pair that minimum is an upper bound of the true distance and exceeds it by at
//! most `H` (every surface point is within `H` of a sample, and an SDF is 1-Lipschitz). Ball and
//! capsule pairs are also compared with closed forms, penetration included.
//!
//! Also: sign and normal direction (finite differences), `close_pairs`, the swept checks and their
//! travel bound (including a tunnelling case), the built-in Sawyer geometry against the URDF
//! frames and the thesis's home-posture note, `from_urdf`, `capsules_along_chain`, the shipped
//! scenario (start clear, plain NR collides, a collision-free solution exists) and zero
//! allocations per query.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use poe_core::so3::exp3;
use poe_core::{Data, Joint, JointLimits, Link, Model, Pose, Twist, robots};
use poe_ik::collision::Obstacle;
use poe_ik::collision::Scene;
use poe_ik::collision::Shape;
use poe_ik::collision::{Clearance, CollisionChecker, MESH_CAPSULE_RADIUS, Part, PartShape, RobotGeometry};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::task::Task;
use poe_io::urdf::load_str;

/// Surface sampling resolution [m] of the independent distance.
const H: f64 = 0.004;
/// Slack for parry's iterative (GJK/EPA) results against exact values [m] (measured: ≤ 3.4e-9).
const GJK_TOL: f64 = 1e-7;

// ---------------------------------------------------------------------------------------------
// Fixtures.

struct Rng(u64);
impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn unit(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.uniform(-1.0, 1.0), self.uniform(-1.0, 1.0), self.uniform(-1.0, 1.0));
            if v.norm() > 0.1 && v.norm() < 1.0 {
                return v.normalize();
            }
        }
    }
    fn rotation(&mut self) -> Matrix3<f64> {
        let axis = self.unit();
        exp3(&(axis * self.uniform(0.0, std::f64::consts::PI)))
    }
}

fn sawyer_posture(rng: &mut Rng) -> Vec<f64> {
    robots::sawyer().joints().iter().map(|j| rng.uniform(j.limits.lower.max(-2.5), j.limits.upper.min(2.5))).collect()
}

/// A random chain of `n` joints, every third one prismatic when `prismatic` is set.
fn random_chain(rng: &mut Rng, n: usize, prismatic: bool) -> Model {
    let mut joints = Vec::new();
    let mut links = Vec::new();
    let mut point = Vector3::zeros();
    for i in 0..n {
        point += Vector3::new(rng.uniform(-0.05, 0.25), rng.uniform(-0.15, 0.15), rng.uniform(-0.05, 0.25));
        let w = rng.unit();
        let lim = JointLimits { lower: -2.0, upper: 2.0, velocity: 2.0, effort: 100.0 };
        let joint = if prismatic && i % 3 == 2 {
            Joint::prismatic(&format!("j{i}"), Twist::new(0.0, 0.0, 0.0, w.x, w.y, w.z))
        } else {
            let v = -w.cross(&point);
            Joint::revolute(&format!("j{i}"), Twist::new(w.x, w.y, w.z, v.x, v.y, v.z))
        };
        joints.push(joint.with_limits(lim));
        links.push(Link::new(&format!("l{i}"), 1.0, Pose::from_translation(point), Matrix3::identity() * 0.01));
    }
    let tool = Pose::new(rng.rotation(), point + Vector3::new(0.1, 0.0, 0.05));
    Model::new(&joints, &links, tool).unwrap()
}

fn random_shape(rng: &mut Rng) -> PartShape {
    match (rng.next() * 4.0) as usize {
        0 => PartShape::Sphere { radius: rng.uniform(0.02, 0.1) },
        1 => PartShape::Capsule { radius: rng.uniform(0.02, 0.08), half_length: rng.uniform(0.02, 0.15) },
        2 => PartShape::Cylinder { radius: rng.uniform(0.02, 0.08), half_length: rng.uniform(0.02, 0.15) },
        _ => PartShape::Cuboid {
            half_extents: Vector3::new(rng.uniform(0.02, 0.1), rng.uniform(0.02, 0.1), rng.uniform(0.02, 0.1)),
        },
    }
}

/// Random parts on the links of `model` (and one on the base), placed near the links' CGs.
fn random_geometry(rng: &mut Rng, model: &Model, per_link: usize) -> RobotGeometry {
    let mut parts = Vec::new();
    for link in 0..=model.dof() {
        let at = if link == 0 { Vector3::zeros() } else { model.links()[link - 1].cg_home.translation };
        for k in 0..per_link {
            let offset = Vector3::new(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
            parts.push(Part {
                name: format!("p{link}_{k}"),
                link,
                home: Pose::new(rng.rotation(), at + offset),
                shape: random_shape(rng),
            });
        }
    }
    RobotGeometry { parts }
}

/// Random obstacles near the given points (spheres, boxes, capsules, cylinders) and a floor.
fn random_scene(rng: &mut Rng, near: &[Vector3<f64>], count: usize) -> Scene {
    let mut obstacles = Vec::new();
    for i in 0..count {
        let c = near[(rng.next() * near.len() as f64) as usize % near.len()] + rng.unit() * rng.uniform(0.05, 0.3);
        let pose = Pose::new(rng.rotation(), c);
        let shape = match i % 4 {
            0 => Shape::Sphere { radius: rng.uniform(0.02, 0.15) },
            1 => Shape::Cuboid {
                half_extents: Vector3::new(rng.uniform(0.01, 0.12), rng.uniform(0.01, 0.12), rng.uniform(0.01, 0.12)),
            },
            2 => Shape::Capsule { radius: rng.uniform(0.02, 0.08), half_length: rng.uniform(0.02, 0.2) },
            _ => Shape::Cylinder { radius: rng.uniform(0.02, 0.1), half_length: rng.uniform(0.02, 0.2) },
        };
        obstacles.push(Obstacle { name: format!("o{i}"), shape, pose });
    }
    // A slightly tilted floor a little below the base.
    let n = (Vector3::z() + rng.unit() * 0.1).normalize();
    let a = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let x = (a - n * n.dot(&a)).normalize();
    let floor =
        Pose::new(Matrix3::from_columns(&[x, n.cross(&x), n]), Vector3::new(0.0, 0.0, rng.uniform(-0.3, -0.05)));
    obstacles.push(Obstacle { name: "floor".into(), shape: Shape::HalfSpace, pose: floor });
    Scene { margin: 0.0, obstacles }
}

// ---------------------------------------------------------------------------------------------
// The independent distance.

/// Points on a ring of radius `r` in the plane z = `z`, spaced ≤ `h`.
fn ring(out: &mut Vec<Vector3<f64>>, r: f64, z: f64, h: f64) {
    let n = ((2.0 * std::f64::consts::PI * r / h).ceil() as usize).max(1);
    for i in 0..n {
        let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        out.push(Vector3::new(r * a.cos(), r * a.sin(), z));
    }
}

/// Points of a sphere cap (polar angle φ ∈ [φ0, φ1]) of radius `r` centred at (0, 0, `dz`).
fn sphere_zone(out: &mut Vec<Vector3<f64>>, r: f64, phi0: f64, phi1: f64, dz: f64, h: f64) {
    let n = ((r * (phi1 - phi0) / h).ceil() as usize).max(1);
    for i in 0..=n {
        let phi = phi0 + (phi1 - phi0) * i as f64 / n as f64;
        ring(out, r * phi.sin(), dz + r * phi.cos(), h);
    }
}

/// A grid of spacing ≤ `h` on the face of a box: the points c + s·u + t·v, |s| ≤ a, |t| ≤ b.
fn face(out: &mut Vec<Vector3<f64>>, c: Vector3<f64>, u: Vector3<f64>, a: f64, v: Vector3<f64>, b: f64, h: f64) {
    let (na, nb) = (((2.0 * a / h).ceil() as usize).max(1), ((2.0 * b / h).ceil() as usize).max(1));
    for i in 0..=na {
        for j in 0..=nb {
            out.push(c + u * (-a + 2.0 * a * i as f64 / na as f64) + v * (-b + 2.0 * b * j as f64 / nb as f64));
        }
    }
}

/// Surface samples of a part shape in its own frame, spacing ≤ `h`.
fn surface(shape: &PartShape, h: f64) -> Vec<Vector3<f64>> {
    use std::f64::consts::{FRAC_PI_2, PI};
    let mut out = Vec::new();
    match *shape {
        PartShape::Sphere { radius } => sphere_zone(&mut out, radius, 0.0, PI, 0.0, h),
        PartShape::Capsule { radius, half_length } => {
            sphere_zone(&mut out, radius, 0.0, FRAC_PI_2, half_length, h);
            sphere_zone(&mut out, radius, FRAC_PI_2, PI, -half_length, h);
            let n = ((2.0 * half_length / h).ceil() as usize).max(1);
            for i in 0..=n {
                ring(&mut out, radius, -half_length + 2.0 * half_length * i as f64 / n as f64, h);
            }
        }
        PartShape::Cylinder { radius, half_length } => {
            let n = ((2.0 * half_length / h).ceil() as usize).max(1);
            for i in 0..=n {
                ring(&mut out, radius, -half_length + 2.0 * half_length * i as f64 / n as f64, h);
            }
            let m = ((radius / h).ceil() as usize).max(1);
            for z in [-half_length, half_length] {
                out.push(Vector3::new(0.0, 0.0, z));
                for j in 1..=m {
                    ring(&mut out, radius * j as f64 / m as f64, z, h);
                }
            }
        }
        PartShape::Cuboid { half_extents: e } => {
            let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
            for s in [-1.0, 1.0] {
                face(&mut out, x * e.x * s, y, e.y, z, e.z, h);
                face(&mut out, y * e.y * s, x, e.x, z, e.z, h);
                face(&mut out, z * e.z * s, x, e.x, y, e.y, h);
            }
        }
        PartShape::ConvexHull { .. } => unreachable!("no hulls here (tests/hull.rs)"),
    }
    out
}

/// The part as an `Obstacle` at `pose` (for its exact SDF).
fn part_solid(shape: &PartShape, pose: Pose) -> Obstacle {
    let shape = match *shape {
        PartShape::Sphere { radius } => Shape::Sphere { radius },
        PartShape::Capsule { radius, half_length } => Shape::Capsule { radius, half_length },
        PartShape::Cylinder { radius, half_length } => Shape::Cylinder { radius, half_length },
        PartShape::Cuboid { half_extents } => Shape::Cuboid { half_extents },
        PartShape::ConvexHull { .. } => unreachable!("no hulls here (tests/hull.rs)"),
    };
    Obstacle { name: "part".into(), shape, pose }
}

/// Part poses at `q` by poe-core alone: each part's home becomes a frame of a copy of the model.
struct Oracle {
    model: Model,
    first: usize,
    samples: Vec<Vec<Vector3<f64>>>,
    shapes: Vec<PartShape>,
}

impl Oracle {
    fn new(model: &Model, geometry: &RobotGeometry) -> Oracle {
        let mut m = model.clone();
        let first = m.frames().len();
        for (i, p) in geometry.parts.iter().enumerate() {
            m.add_frame(&format!("part{i}"), p.link, p.home).unwrap();
        }
        Oracle {
            model: m,
            first,
            samples: geometry.parts.iter().map(|p| surface(&p.shape, H)).collect(),
            shapes: geometry.parts.iter().map(|p| p.shape.clone()).collect(),
        }
    }
    fn poses(&self, q: &[f64]) -> Vec<Pose> {
        let mut data = Data::new(&self.model);
        self.model.fk_all(&mut data, q).unwrap();
        data.frame_poses()[self.first..].to_vec()
    }
    /// Min over part `i`'s surface samples of the obstacle's SDF, at part pose `t`.
    fn sampled(&self, i: usize, t: &Pose, o: &Obstacle) -> f64 {
        self.samples[i].iter().map(|x| o.signed_distance(&t.transform_point(x))).fold(f64::INFINITY, f64::min)
    }
}

/// Checks every part × obstacle pair of `checker` at `q` against the sampled distance; returns
/// the number of separated pairs compared by value and of penetrating pairs compared by sign.
fn compare_with_oracle(
    checker: &CollisionChecker,
    oracle: &Oracle,
    scene: &Scene,
    q: &[f64],
    data: &mut Data,
) -> (usize, usize) {
    let poses = oracle.poses(q);
    let mut pairs = Vec::new();
    checker.close_pairs(data, q, f64::INFINITY, &mut pairs);
    assert_eq!(pairs.len(), poses.len() * scene.obstacles.len(), "cutoff ∞ lists every pair");
    let (mut by_value, mut by_sign) = (0, 0);
    let mut oracle_min = f64::INFINITY;
    for c in &pairs {
        let o = &scene.obstacles[c.obstacle];
        let t = &poses[c.part];
        let s = oracle.sampled(c.part, t, o);
        // A bounded obstacle wholly inside the part has no part surface point in it: test its
        // centre against the part's exact SDF too (convex shapes overlap iff one of the two holds).
        let inside = if o.shape == Shape::HalfSpace {
            f64::INFINITY
        } else {
            part_solid(&oracle.shapes[c.part], *t).signed_distance(&o.pose.translation)
        };
        let ctx = format!(
            "q {q:?} part {} ({:?}) obstacle {:?}: parry {} sampled {s}, obstacle centre at {inside} in the part",
            c.part, oracle.shapes[c.part], o, c.distance
        );
        if inside < 0.0 {
            oracle_min = f64::NEG_INFINITY;
            if inside < -H {
                assert!(c.distance < 0.0, "{ctx}");
                by_sign += 1;
            }
            continue;
        }
        oracle_min = oracle_min.min(s);
        if s > H {
            // Separated: parry's exact minimum is below every sample, and within H of the best.
            assert!(c.distance <= s + GJK_TOL, "{ctx}");
            assert!(s - c.distance <= H, "{ctx}");
            by_value += 1;
        } else if s < -H {
            assert!(c.distance < 0.0, "{ctx}");
            by_sign += 1;
        }
    }
    // The minimum over pairs is `clearance`, and it agrees with the oracle's minimum.
    let min = pairs.iter().map(|c| c.distance).fold(f64::INFINITY, f64::min);
    let c = checker.clearance(data, q).unwrap();
    assert_eq!(c.distance, min);
    if oracle_min > H {
        assert!(c.distance <= oracle_min + GJK_TOL && oracle_min - c.distance <= H, "{} vs {oracle_min}", c.distance);
    }
    (by_value, by_sign)
}

// ---------------------------------------------------------------------------------------------
// Distances.

#[test]
fn clearance_matches_the_sampled_distance_on_random_postures_and_obstacle_sets() {
    let mut rng = Rng::new(42);
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let oracle = Oracle::new(&model, &geometry);
    let mut data = Data::new(&model);
    let (mut by_value, mut by_sign) = (0, 0);
    for _ in 0..6 {
        let q = sawyer_posture(&mut rng);
        let centres: Vec<Vector3<f64>> = oracle.poses(&q).iter().map(|t| t.translation).collect();
        let scene = random_scene(&mut rng, &centres, 8);
        let checker = CollisionChecker::new(&model, &geometry, &scene);
        let (v, s) = compare_with_oracle(&checker, &oracle, &scene, &q, &mut data);
        by_value += v;
        by_sign += s;
    }
    // Random chains with random parts of every shape (and prismatic joints).
    for seed in 0..4 {
        let mut rng = Rng::new(100 + seed);
        let model = random_chain(&mut rng, 5, seed % 2 == 1);
        let geometry = random_geometry(&mut rng, &model, 2);
        let oracle = Oracle::new(&model, &geometry);
        let mut data = Data::new(&model);
        for _ in 0..3 {
            let q: Vec<f64> = (0..5).map(|_| rng.uniform(-1.5, 1.5)).collect();
            let centres: Vec<Vector3<f64>> = oracle.poses(&q).iter().map(|t| t.translation).collect();
            let scene = random_scene(&mut rng, &centres, 8);
            let checker = CollisionChecker::new(&model, &geometry, &scene);
            let (v, s) = compare_with_oracle(&checker, &oracle, &scene, &q, &mut data);
            by_value += v;
            by_sign += s;
        }
    }
    // Enough of both regimes were exercised.
    assert!(by_value > 500 && by_sign > 20, "compared {by_value} separated and {by_sign} penetrating pairs");
}

/// Closest distance between segments [a0, a1] and [b0, b1] (exact, by clamped minimisation).
fn segment_distance(a0: Vector3<f64>, a1: Vector3<f64>, b0: Vector3<f64>, b1: Vector3<f64>) -> f64 {
    let point_seg = |p: Vector3<f64>, s0: Vector3<f64>, s1: Vector3<f64>| {
        let d = s1 - s0;
        let t = if d.norm_squared() > 0.0 { ((p - s0).dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
        (p - (s0 + d * t)).norm()
    };
    let (d1, d2, r) = (a1 - a0, b1 - b0, a0 - b0);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let c = d1.dot(&r);
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let mut best =
        point_seg(a0, b0, b1).min(point_seg(a1, b0, b1)).min(point_seg(b0, a0, a1)).min(point_seg(b1, a0, a1));
    if denom > 1e-14 {
        let s = (b * f - c * e) / denom;
        let t = (a * f - b * c) / denom;
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
            best = best.min(((a0 + d1 * s) - (b0 + d2 * t)).norm());
        }
    }
    best
}

#[test]
fn ball_and_capsule_pairs_match_closed_forms_including_penetration() {
    let mut rng = Rng::new(7);
    let model = random_chain(&mut rng, 3, false);
    let mut data = Data::new(&model);
    let (mut deep, mut total) = (0, 0);
    for _ in 0..400 {
        let shape = if rng.next() < 0.5 {
            PartShape::Sphere { radius: rng.uniform(0.02, 0.1) }
        } else {
            PartShape::Capsule { radius: rng.uniform(0.02, 0.08), half_length: rng.uniform(0.01, 0.2) }
        };
        let link = (rng.next() * 4.0) as usize;
        let part =
            Part { name: "p".into(), link, home: Pose::new(rng.rotation(), rng.unit() * 0.3), shape: shape.clone() };
        let q: Vec<f64> = (0..3).map(|_| rng.uniform(-2.0, 2.0)).collect();
        let geometry = RobotGeometry { parts: vec![part.clone()] };
        let pose = Oracle::new(&model, &geometry).poses(&q)[0];
        let (pr, ph) = match shape {
            PartShape::Sphere { radius } => (radius, 0.0),
            PartShape::Capsule { radius, half_length } => (radius, half_length),
            _ => unreachable!(),
        };
        let (pa, pb) =
            (pose.transform_point(&Vector3::new(0.0, 0.0, -ph)), pose.transform_point(&Vector3::new(0.0, 0.0, ph)));
        // An obstacle ball (exact in every regime) or capsule (exact when the axes stay apart).
        let centre = pose.translation + rng.unit() * rng.uniform(0.0, 0.35);
        let ball = rng.next() < 0.6;
        let (or, oh) = (rng.uniform(0.02, 0.12), if ball { 0.0 } else { rng.uniform(0.01, 0.2) });
        let opose = Pose::new(rng.rotation(), centre);
        let shape_o = if ball { Shape::Sphere { radius: or } } else { Shape::Capsule { radius: or, half_length: oh } };
        let scene = Scene { margin: 0.0, obstacles: vec![Obstacle { name: "o".into(), shape: shape_o, pose: opose }] };
        let (oa, ob) =
            (opose.transform_point(&Vector3::new(0.0, 0.0, -oh)), opose.transform_point(&Vector3::new(0.0, 0.0, oh)));
        let axes = segment_distance(pa, pb, oa, ob);
        if !ball && axes < 1e-3 {
            continue; // crossing capsule axes: the penetration depth has no closed form
        }
        let exact = axes - pr - or;
        let c = CollisionChecker::new(&model, &geometry, &scene).clearance(&mut data, &q).unwrap();
        // Ball–ball and ball–capsule are closed forms in parry; capsule–capsule runs GJK/EPA.
        let tol = if ball || matches!(shape, PartShape::Sphere { .. }) { 1e-12 } else { GJK_TOL };
        assert!((c.distance - exact).abs() <= tol, "{shape:?} vs {shape_o:?}: parry {} exact {exact}", c.distance);
        total += 1;
        if exact < -0.01 {
            deep += 1;
        }
    }
    assert!(total > 300 && deep > 50, "{total} pairs, {deep} penetrating by > 1 cm");
}

/// The geometry with part `i` moved by `d` in {s} at posture `q` (same link).
fn moved_part(model: &Model, part: &Part, q: &[f64], d: Vector3<f64>) -> Part {
    let mut data = Data::new(model);
    let zeros = vec![0.0; model.dof()];
    let mut moved = part.clone();
    if part.link == 0 {
        moved.home.translation += d;
        return moved;
    }
    model.fk_space(&mut data, &zeros).unwrap();
    let j_home = *data.joint_frame_pose(part.link - 1);
    model.fk_space(&mut data, q).unwrap();
    let j_q = *data.joint_frame_pose(part.link - 1);
    let x = j_home.inv_mul(&part.home);
    let world = j_q.mul(&x);
    let world_moved = Pose::new(world.rotation, world.translation + d);
    moved.home = j_home.mul(&j_q.inv_mul(&world_moved));
    moved
}

#[test]
fn the_normal_points_from_the_obstacle_to_the_link_and_the_sign_follows() {
    let mut rng = Rng::new(11);
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let mut data = Data::new(&model);
    // Steps large enough that parry's ~1e-6 m GJK accuracy on curved shapes is noise.
    let eps = 1e-3;
    let (mut separated, mut penetrating) = (0, 0);
    for _ in 0..8 {
        let q = sawyer_posture(&mut rng);
        let mut poses = Vec::new();
        let base = CollisionChecker::new(&model, &geometry, &Scene::default());
        base.part_poses(&mut data, &q, &mut poses);
        let centres: Vec<Vector3<f64>> = poses.iter().map(|t| t.translation).collect();
        let scene = random_scene(&mut rng, &centres, 8);
        let checker = CollisionChecker::new(&model, &geometry, &scene);
        let mut pairs = Vec::new();
        checker.close_pairs(&mut data, &q, 0.15, &mut pairs);
        for c in &pairs {
            assert!((c.normal.norm() - 1.0).abs() < 1e-9);
            if c.distance.abs() < 1e-3 {
                continue;
            }
            let o = &scene.obstacles[c.obstacle];
            if c.distance > 0.0 {
                // The witness points are the closest pair: they differ by distance·normal, and the
                // obstacle's SDF at the link point is the distance and grows along the normal.
                assert!((c.point_on_link - c.point_on_obstacle - c.normal * c.distance).norm() < 1e-6, "{c:?}");
                assert!((o.signed_distance(&c.point_on_link) - c.distance).abs() < 1e-6, "{c:?}");
                let grown =
                    o.signed_distance(&(c.point_on_link + c.normal * eps)) - o.signed_distance(&c.point_on_link);
                assert!((grown / eps - 1.0).abs() < 1e-2, "{c:?}: SDF grew by {grown}");
                separated += 1;
            } else {
                penetrating += 1;
            }
            // Translating the whole part by ε·normal increases the distance by exactly ε (by the
            // separating slab when apart; by 1-Lipschitz continuity and the depth's definition
            // when penetrating); by −ε it falls by ε when apart.
            let one = Scene { margin: 0.0, obstacles: vec![o.clone()] };
            let signs: &[f64] = if c.distance > eps { &[-1.0, 1.0] } else { &[1.0] };
            for &s in signs {
                let moved = moved_part(&model, &geometry.parts[c.part], &q, c.normal * (s * eps));
                let g = RobotGeometry { parts: vec![moved] };
                let d = CollisionChecker::new(&model, &g, &one).clearance(&mut data, &q).unwrap().distance;
                let rate = (d - c.distance) / (s * eps);
                assert!((rate - 1.0).abs() < 0.01, "{c:?}: moved by {}ε along the normal, rate {rate}", s);
            }
        }
    }
    assert!(separated > 30 && penetrating > 5, "{separated} separated, {penetrating} penetrating pairs");
}

#[test]
fn close_pairs_contain_the_minimum_and_respect_the_cutoff() {
    let mut rng = Rng::new(5);
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let mut data = Data::new(&model);
    let mut all = Vec::new();
    let mut close = Vec::new();
    for _ in 0..20 {
        let q = sawyer_posture(&mut rng);
        let mut poses = Vec::new();
        CollisionChecker::new(&model, &geometry, &Scene::default()).part_poses(&mut data, &q, &mut poses);
        let centres: Vec<Vector3<f64>> = poses.iter().map(|t| t.translation).collect();
        let scene = random_scene(&mut rng, &centres, 6);
        let checker = CollisionChecker::new(&model, &geometry, &scene);
        let min = checker.clearance(&mut data, &q).unwrap();
        checker.close_pairs(&mut data, &q, f64::INFINITY, &mut all);
        for cutoff in [min.distance + 1e-9, min.distance + 0.05, 0.1, 0.0] {
            close.push(min); // stale content must be cleared
            checker.close_pairs(&mut data, &q, cutoff, &mut close);
            assert!(close.iter().all(|c| c.distance < cutoff));
            let expected: Vec<&Clearance> = all.iter().filter(|c| c.distance < cutoff).collect();
            assert_eq!(close.len(), expected.len(), "cutoff {cutoff}");
            for (a, b) in close.iter().zip(expected) {
                assert_eq!((a.part, a.obstacle), (b.part, b.obstacle));
                assert!((a.distance - b.distance).abs() < 1e-9);
            }
            if min.distance < cutoff {
                assert!(
                    close
                        .iter()
                        .any(|c| c.part == min.part && c.obstacle == min.obstacle && c.distance == min.distance)
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Swept checks.

#[test]
fn swept_clearance_is_bracketed_by_the_ends_and_a_dense_check() {
    let mut rng = Rng::new(9);
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let mut data = Data::new(&model);
    for _ in 0..10 {
        let q0 = sawyer_posture(&mut rng);
        let q1: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.3, 0.3)).collect();
        let mut poses = Vec::new();
        CollisionChecker::new(&model, &geometry, &Scene::default()).part_poses(&mut data, &q0, &mut poses);
        let centres: Vec<Vector3<f64>> = poses.iter().map(|t| t.translation).collect();
        let scene = random_scene(&mut rng, &centres, 6);
        let checker = CollisionChecker::new(&model, &geometry, &scene);
        let max_travel = 0.01;
        let (swept, s) = checker.swept_clearance(&mut data, &q0, &q1, max_travel).unwrap();
        let d0 = checker.clearance(&mut data, &q0).unwrap().distance;
        let d1 = checker.clearance(&mut data, &q1).unwrap().distance;
        assert!(swept.distance <= d0 && swept.distance <= d1);
        assert!((0.0..=1.0).contains(&s));
        // It is the clearance at the reported fraction.
        let qs: Vec<f64> = (0..7).map(|k| q0[k] + s * (q1[k] - q0[k])).collect();
        assert!((checker.clearance(&mut data, &qs).unwrap().distance - swept.distance).abs() < 1e-9);
        // A dense check (2000 steps) bounds the true minimum from above: the swept minimum is at
        // least the true one and at most max_travel/2 above it.
        let dense = (0..=2000)
            .map(|i| {
                let t = i as f64 / 2000.0;
                let q: Vec<f64> = (0..7).map(|k| q0[k] + t * (q1[k] - q0[k])).collect();
                checker.clearance(&mut data, &q).unwrap().distance
            })
            .fold(f64::INFINITY, f64::min);
        assert!(swept.distance <= dense + max_travel / 2.0, "swept {} dense {dense}", swept.distance);
        // Resolving only below a floor: still a checked value, and exact to max_travel/2 below it.
        for floor in [0.0, 0.05, 0.2] {
            let (above, _) = checker.swept_clearance_above(&mut data, &q0, &q1, max_travel, floor).unwrap();
            assert!(above.distance >= swept.distance - max_travel / 2.0);
            assert!(
                above.distance.min(floor) <= dense + max_travel / 2.0,
                "floor {floor}: {} vs {dense}",
                above.distance
            );
        }
    }
}

#[test]
fn swept_clearance_catches_a_thin_obstacle_between_two_clear_waypoints() {
    // The hand sweeps ~0.5 m when j1 turns by 0.6 rad; a 1 cm ball sits where it passes halfway.
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let hand = geometry.parts.iter().position(|p| p.name == "right_hand").unwrap();
    let mut data = Data::new(&model);
    let q0 = [-0.3, -0.4, 0.0, 0.8, 0.0, 0.5, 0.0];
    let q1 = [0.3, -0.4, 0.0, 0.8, 0.0, 0.5, 0.0];
    let mid = [0.0, -0.4, 0.0, 0.8, 0.0, 0.5, 0.0];
    let mut poses = Vec::new();
    CollisionChecker::new(&model, &geometry, &Scene::default()).part_poses(&mut data, &mid, &mut poses);
    let scene = Scene { margin: 0.0, obstacles: vec![Obstacle::sphere("pebble", poses[hand].translation, 0.01)] };
    let checker = CollisionChecker::new(&model, &geometry, &scene);
    let d0 = checker.clearance(&mut data, &q0).unwrap().distance;
    let d1 = checker.clearance(&mut data, &q1).unwrap().distance;
    assert!(d0 > 0.1 && d1 > 0.1, "both waypoints are clear: {d0}, {d1}");
    let (c, s) = checker.swept_clearance(&mut data, &q0, &q1, 0.005).unwrap();
    assert!(c.distance < -0.01, "the swept check finds the pebble: {c:?}");
    assert!((s - 0.5).abs() < 0.05 && c.part == hand, "at s = {s}, part {}", c.part);
    let (c, _) = checker.swept_clearance_above(&mut data, &q0, &q1, 0.005, 0.02).unwrap();
    assert!(c.distance < -0.005, "also when resolving only below a 2 cm floor: {c:?}");
    // The travel bound really covers the hand's motion (arc ≈ 0.6 rad × its reach from j1).
    let bound = checker.travel_bound(&q0, &q1);
    assert!(bound > 0.6 * 0.9 && bound < 3.0, "{bound}");
}

#[test]
fn the_travel_bound_covers_every_part_point_on_random_chains() {
    for seed in 0..6 {
        let mut rng = Rng::new(200 + seed);
        let model = random_chain(&mut rng, 6, true);
        let geometry = random_geometry(&mut rng, &model, 1);
        let oracle = Oracle::new(&model, &geometry);
        let checker = CollisionChecker::new(&model, &geometry, &Scene::default());
        for _ in 0..5 {
            let q0: Vec<f64> = (0..6).map(|_| rng.uniform(-1.5, 1.5)).collect();
            let q1: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.8, 0.8)).collect();
            let bound = checker.travel_bound(&q0, &q1);
            // Path length of each part's surface samples (a coarse subset), by 400 chords.
            let pts: Vec<Vec<Vector3<f64>>> =
                geometry.parts.iter().map(|p| surface(&p.shape, 0.03).into_iter().step_by(7).collect()).collect();
            let mut length = vec![vec![0.0; 0]; pts.len()];
            let mut prev: Option<Vec<Pose>> = None;
            for i in 0..=400 {
                let t = i as f64 / 400.0;
                let q: Vec<f64> = (0..6).map(|k| q0[k] + t * (q1[k] - q0[k])).collect();
                let poses = oracle.poses(&q);
                if let Some(pp) = &prev {
                    for (k, ps) in pts.iter().enumerate() {
                        if length[k].is_empty() {
                            length[k] = vec![0.0; ps.len()];
                        }
                        for (j, x) in ps.iter().enumerate() {
                            length[k][j] += (poses[k].transform_point(x) - pp[k].transform_point(x)).norm();
                        }
                    }
                }
                prev = Some(poses);
            }
            let longest = length.iter().flatten().fold(0.0, |a: f64, b| a.max(*b));
            assert!(longest <= bound + 1e-12, "seed {seed}: a point travelled {longest} > bound {bound}");
            assert!(bound < 50.0 * longest.max(1e-3), "the bound is not absurdly loose: {bound} vs {longest}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Geometry sources.

#[test]
fn the_sawyer_primitives_sit_on_the_thesis_model_as_in_the_urdf() {
    let g = RobotGeometry::sawyer();
    let model = robots::sawyer();
    assert_eq!(g.parts.len(), 13);
    let links: Vec<(&str, usize)> = g.parts.iter().map(|p| (p.name.as_str(), p.link)).collect();
    assert_eq!(
        links,
        [
            ("right_arm_base_link", 0),
            ("right_l0", 1),
            ("head", 1),
            ("right_l1", 2),
            ("right_l1_2", 2),
            ("right_l2", 3),
            ("right_l2_2", 3),
            ("right_l3", 4),
            ("right_l4", 5),
            ("right_l4_2", 5),
            ("right_l5", 6),
            ("right_l6", 7),
            ("right_hand", 7),
        ]
    );
    let part = |n: &str| g.parts.iter().find(|p| p.name == n).unwrap();
    let near = |a: Vector3<f64>, b: [f64; 3], tol: f64| (a - Vector3::from(b)).norm() < tol;
    // right_l6 frame (the collision origin is rpy 0): with the −10° twist undone it has the
    // orientation of the thesis's M_s7 (to the source's rounding of 3.1416 and π/2, ≤ 1e-5).
    let l6 = part("right_l6").home.mul(&Pose::from_translation(Vector3::new(0.0, -0.015, 0.01)));
    assert!((l6.rotation - model.tool_home().rotation).abs().max() < 1e-5);
    // The URDF's l6 CG seen through that frame is the thesis's CG 7 (SAWYER.md: "without it the
    // URDF gives (0.98604, 0.15172, 0.31699)").
    let cg7 = l6.transform_point(&Vector3::new(-8.0726e-6, 0.0085838, -0.0049566));
    assert!(near(cg7, [0.98604, 0.15172, 0.31699], 1e-5), "{cg7}");
    assert!(near(cg7, model.tool_home().translation.into(), 2e-4));
    // The flange right_hand is at M_ee's position (1.0155, 0.1603, 0.3170).
    let flange = part("right_hand").home.transform_point(&Vector3::new(0.0, 0.0, -0.02));
    assert!(near(flange, [1.0155, 0.1603, 0.3170], 1e-4), "{flange}");
    // The other link frames: e.g. right_l2's cylinder at l2 origin (0.221, 0.1925, 0.317) (on
    // S3) + 0.08 along l2's z = x_s; right_l3's sphere 0.12 behind l3's origin (0.481, ...) on S4.
    assert!(near(part("right_l2").home.translation, [0.301, 0.1925, 0.317], 1e-9));
    assert!(near(part("right_l3").home.translation, [0.491, 0.0305, 0.317], 1e-9));
    assert!(near(part("head").home.translation, [0.0, 0.0, 0.4565], 1e-12));
    assert!(near(part("right_arm_base_link").home.translation, [0.0, 0.0, 0.12], 1e-12));
    // The joint axes pass where the URDF puts them: right_l1's frame origin lies on S2.
    let l1 = part("right_l1").home.transform_point(&Vector3::new(0.0, 0.0, -0.1225));
    assert!(near(l1, [0.081, 0.05, 0.317], 1e-9), "{l1}");
}

#[test]
fn at_home_the_arm_is_inside_the_first_thesis_sphere() {
    let model = robots::sawyer();
    let scene = Scene::thesis_spheres();
    // The thesis's own virtual point: the link-4 CG is inside sphere 1.
    let (d, o) = scene.point_distance(&model.links()[3].cg_home.translation).unwrap();
    assert!(d < -0.02 && o == 0, "link-4 CG: {d} from obstacle {o}");
    // With the URDF's primitives: right_l3 (link 4) is 11.4 cm deep in sphere 1.
    let checker = CollisionChecker::new(&model, &RobotGeometry::sawyer(), &scene);
    let mut data = Data::new(&model);
    let c = checker.clearance(&mut data, &[0.0; 7]).unwrap();
    assert_eq!((c.obstacle, c.link), (0, 4));
    assert!((c.distance - (-0.1142)).abs() < 1e-4, "{c:?}");
}

const SMALL_URDF: &str = r#"<robot name="small">
  <link name="base"><collision><origin xyz="0 0 -0.05"/><geometry><box size="0.4 0.4 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.2"/><geometry><sphere radius="0.06"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.04" length="0.3"/></geometry></collision>
    <collision><geometry><mesh filename="package://small/l2.stl"/></geometry></collision>
    <collision><geometry><sphere radius="0"/></geometry></collision></link>
  <link name="tip"><collision><geometry><capsule radius="0.02" length="0.1"/></geometry></collision></link>
  <joint name="j1" type="revolute"><origin xyz="0 0 0.1"/><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><origin xyz="0 0 0.4"/><parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="weld" type="fixed"><origin xyz="0.3 0 0"/><parent link="l2"/><child link="tip"/></joint>
</robot>"#;

#[test]
fn from_urdf_takes_sphere_box_cylinder_and_capsule_and_replaces_meshes() {
    let loaded = load_str(SMALL_URDF, None, None).unwrap();
    let (g, notes) = poe_io::urdf::robot_geometry_with(&loaded, 0.03);
    assert_eq!(
        poe_io::urdf::robot_geometry(&loaded),
        poe_io::urdf::robot_geometry_with(&loaded, MESH_CAPSULE_RADIUS).0
    );
    let by_name = |n: &str| g.parts.iter().filter(|p| p.name == n).collect::<Vec<_>>();
    assert_eq!(by_name("base")[0].shape, PartShape::Cuboid { half_extents: Vector3::new(0.2, 0.2, 0.05) });
    assert_eq!(by_name("base")[0].link, 0);
    assert_eq!(by_name("l1")[0].shape, PartShape::Sphere { radius: 0.06 });
    assert!((by_name("l1")[0].home.translation - Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-12);
    let l2 = by_name("l2");
    assert_eq!(l2.len(), 2, "cylinder + the mesh's capsule; the zero sphere is left out");
    assert!(l2.iter().all(|p| p.link == 2));
    assert!(l2.iter().any(|p| p.shape == PartShape::Cylinder { radius: 0.04, half_length: 0.15 }));
    // The mesh became a capsule along link 2: from j2's axis point to the tool (the tip).
    let cap = l2.iter().find(|p| matches!(p.shape, PartShape::Capsule { .. })).unwrap();
    assert_eq!(cap.shape, PartShape::Capsule { radius: 0.03, half_length: 0.15 });
    assert!((cap.home.translation - Vector3::new(0.15, 0.0, 0.5)).norm() < 1e-12);
    assert_eq!(by_name("tip")[0].shape, PartShape::Capsule { radius: 0.02, half_length: 0.05 });
    assert_eq!(by_name("tip")[0].link, 2);
    assert!(notes.iter().any(|n| n.contains("mesh 'package://small/l2.stl'")), "{notes:?}");
    assert!(notes.iter().any(|n| n.contains("non-positive")), "{notes:?}");
    // The cylinder lies along x after its pitch of π/2: at θ = 0, a ball 0.1 above x = 0.25
    // is 0.1 − 0.04 − r away from it.
    let model = &loaded.model;
    let cyl_only = RobotGeometry {
        parts: vec![(*l2.iter().find(|p| matches!(p.shape, PartShape::Cylinder { .. })).unwrap()).clone()],
    };
    let scene = Scene { margin: 0.0, obstacles: vec![Obstacle::sphere("b", Vector3::new(0.25, 0.0, 0.6), 0.02)] };
    let mut data = Data::new(model);
    let c = CollisionChecker::new(model, &cyl_only, &scene).clearance(&mut data, &[0.0, 0.0]).unwrap();
    assert!((c.distance - (0.1 - 0.04 - 0.02)).abs() < 1e-12, "{c:?}");
    // And it turns with j2: at θ2 = −π/2 the cylinder points up along z.
    let scene = Scene { margin: 0.0, obstacles: vec![Obstacle::sphere("b", Vector3::new(0.0, 0.0, 0.5 + 0.25), 0.02)] };
    let c = CollisionChecker::new(model, &cyl_only, &scene)
        .clearance(&mut data, &[0.0, -std::f64::consts::FRAC_PI_2])
        .unwrap();
    assert!((c.distance - (-0.04 - 0.02)).abs() < 1e-9, "ball centred on the axis: {c:?}");
    // Everything else against the sampled distance.
    let oracle = Oracle::new(model, &g);
    let mut rng = Rng::new(3);
    for _ in 0..4 {
        let q = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
        let centres: Vec<Vector3<f64>> = oracle.poses(&q).iter().map(|t| t.translation).collect();
        let scene = random_scene(&mut rng, &centres, 6);
        let checker = CollisionChecker::new(model, &g, &scene);
        compare_with_oracle(&checker, &oracle, &scene, &q, &mut data);
    }
}

#[test]
fn capsules_along_chain_join_consecutive_joint_axes() {
    for seed in 0..5 {
        let mut rng = Rng::new(300 + seed);
        let model = random_chain(&mut rng, 6, seed % 2 == 0);
        let g = RobotGeometry::capsules_along_chain(&model, 0.04);
        assert_eq!(g.parts.len(), 6);
        let mut data = Data::new(&model);
        model.fk_space(&mut data, &[0.0; 6]).unwrap();
        let ends = |p: &Part| match p.shape {
            PartShape::Capsule { radius, half_length } => {
                assert_eq!(radius, 0.04);
                (
                    p.home.transform_point(&Vector3::new(0.0, 0.0, -half_length)),
                    p.home.transform_point(&Vector3::new(0.0, 0.0, half_length)),
                )
            }
            PartShape::Sphere { radius } => {
                assert_eq!(radius, 0.04);
                (p.home.translation, p.home.translation)
            }
            ref s => panic!("{s:?}"),
        };
        let off_axis = |x: &Vector3<f64>, k: usize| {
            let j = data.joint_frame_pose(k);
            let z = j.rotation.column(2).into_owned();
            let r = x - j.translation;
            (r - z * z.dot(&r)).norm()
        };
        for (k, p) in g.parts.iter().enumerate() {
            assert_eq!(p.link, k + 1);
            let (a, b) = ends(p);
            assert!(off_axis(&a, k) < 1e-9, "link {} starts on axis {}", k + 1, k + 1);
            if k + 1 < 6 {
                assert!(off_axis(&b, k + 1) < 1e-9, "link {} ends on axis {}", k + 1, k + 2);
                assert!((b - ends(&g.parts[k + 1]).0).norm() < 1e-9, "consecutive links meet");
            } else {
                assert!((b - model.tool_home().translation).norm() < 1e-9, "the last link ends at the tool");
            }
        }
        // The checker agrees with the sampled distance on this geometry too.
        let oracle = Oracle::new(&model, &g);
        for _ in 0..2 {
            let q: Vec<f64> = (0..6).map(|_| rng.uniform(-1.5, 1.5)).collect();
            let centres: Vec<Vector3<f64>> = oracle.poses(&q).iter().map(|t| t.translation).collect();
            let scene = random_scene(&mut rng, &centres, 6);
            let checker = CollisionChecker::new(&model, &g, &scene);
            compare_with_oracle(&checker, &oracle, &scene, &q, &mut data);
        }
    }
}

#[test]
fn part_poses_are_the_parts_frames_under_fk_and_degenerate_inputs_are_handled() {
    let model = robots::sawyer();
    let g = RobotGeometry::sawyer();
    let oracle = Oracle::new(&model, &g);
    let scene = Scene::thesis_spheres();
    let checker = CollisionChecker::new(&model, &g, &scene);
    let mut data = Data::new(&model);
    let mut rng = Rng::new(1);
    let mut poses = Vec::new();
    for _ in 0..5 {
        let q = sawyer_posture(&mut rng);
        checker.part_poses(&mut data, &q, &mut poses);
        for (a, b) in poses.iter().zip(oracle.poses(&q)) {
            assert!((a.translation - b.translation).norm() < 1e-12 && (a.rotation - b.rotation).abs().max() < 1e-12);
        }
    }
    assert_eq!((checker.num_parts(), checker.num_obstacles()), (13, 3));
    fn share<T: Send + Sync>(_: &T) {}
    share(&checker);
    // No obstacles: nothing to report.
    let empty = CollisionChecker::new(&model, &g, &Scene::default());
    assert!(empty.clearance(&mut data, &[0.0; 7]).is_none());
    assert!(empty.swept_clearance(&mut data, &[0.0; 7], &[0.1; 7], 0.01).is_none());
    // A bad posture is a NaN distance (fails any clearance test), never a panic.
    assert!(checker.clearance(&mut data, &[0.0; 6]).unwrap().distance.is_nan());
    assert!(checker.clearance(&mut data, &[f64::NAN; 7]).unwrap().distance.is_nan());
    assert!(checker.swept_clearance(&mut data, &[0.0; 7], &[0.1; 7], 0.0).unwrap().0.distance.is_nan());
    checker.part_poses(&mut data, &[0.0; 3], &mut poses);
    assert!(poses.is_empty());
    // No parts: infinitely clear.
    let none = CollisionChecker::new(&model, &RobotGeometry::default(), &scene);
    assert_eq!(none.clearance(&mut data, &[0.0; 7]).unwrap().distance, f64::INFINITY);
}

// ---------------------------------------------------------------------------------------------
// The shipped scenario.

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/scenarios/");

/// The 3 × n point Jacobian of the point `p` (in {s}) moving with links 1..=`upto`.
fn point_jacobian(model: &Model, data: &mut Data, q: &[f64], p: &Vector3<f64>, upto: usize) -> DMatrix<f64> {
    let j = model.jacobian_space(data, q).unwrap().into_owned();
    let mut out = DMatrix::zeros(3, model.dof());
    for k in 0..upto.min(model.dof()) {
        let w = Vector3::new(j[(0, k)], j[(1, k)], j[(2, k)]);
        let v = Vector3::new(j[(3, k)], j[(4, k)], j[(5, k)]);
        out.set_column(k, &(v + w.cross(p)));
    }
    out
}

/// A crude collision-aware tracker (evidence that the scenario has a collision-free solution):
/// per waypoint, Newton steps on the tool position from the previous solution plus a push along
/// ∂d/∂θ of every pair closer than `target`, projected into the null space of the position task.
fn repulsive_tracking(model: &Model, checker: &CollisionChecker, task: &Task, target: f64) -> Vec<Vec<f64>> {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut q = task.start_joints.clone();
    let mut out = Vec::new();
    let mut pairs = Vec::new();
    for sample in task.trajectory.sample_times(&task.times) {
        for _ in 0..300 {
            let t = model.fk_space(&mut data, &q).unwrap();
            let e = sample.pose.translation - t.translation;
            let jp = point_jacobian(model, &mut data, &q, &t.translation, n);
            let pinv = jp.clone().pseudo_inverse(1e-9).unwrap();
            let mut dq = &pinv * DVector::from_column_slice(e.as_slice());
            checker.close_pairs(&mut data, &q, target, &mut pairs);
            let mut grad = DVector::zeros(n);
            for c in &pairs {
                let jl = point_jacobian(model, &mut data, &q, &c.point_on_link, c.link);
                grad += jl.transpose() * DVector::from_column_slice(c.normal.as_slice()) * (target - c.distance);
            }
            dq += (DMatrix::identity(n, n) - &pinv * &jp) * grad * 2.0;
            let m = dq.amax();
            if m > 0.05 {
                dq *= 0.05 / m;
            }
            for k in 0..n {
                q[k] += dq[k];
            }
            if e.norm() < 1e-6 && pairs.iter().all(|c| c.distance > 0.9 * target) {
                break;
            }
        }
        out.push(q.clone());
    }
    out
}

#[test]
fn thesis_scenario_starts_clear_nr_collides_and_a_clear_solution_exists() {
    let model = robots::sawyer();
    let scene = poe_io::obstacles::read(std::path::Path::new(&format!("{SCENARIO}thesis_spheres.toml"))).unwrap();
    // The spheres as printed, with a 2 cm margin.
    assert_eq!(scene.margin, 0.02);
    let printed = Scene::thesis_spheres();
    assert_eq!(scene.obstacles.len(), 3);
    for (a, b) in scene.obstacles.iter().zip(&printed.obstacles) {
        assert_eq!((a.shape, a.pose.translation), (b.shape, b.pose.translation));
    }
    let path_file = format!("{SCENARIO}thesis_path.toml");
    let task = poe_io::task::read(std::path::Path::new(&path_file), &model).unwrap();
    assert!(task.times.len() >= 100);
    // The first control point as written is FK of the start joints to 1e-4.
    let raw: toml::Value = toml::from_str(&std::fs::read_to_string(&path_file).unwrap()).unwrap();
    let p0: Vec<f64> =
        raw["bezier"]["control_points"][0].as_array().unwrap().iter().map(|x| x.as_float().unwrap()).collect();
    let mut data = Data::new(&model);
    let start = model.fk_space(&mut data, &task.start_joints).unwrap().translation;
    assert!((start - Vector3::from_column_slice(&p0)).norm() < 1e-4);
    assert_eq!(raw["orientation"].as_str(), Some("free"));

    let geometry = RobotGeometry::sawyer();
    let checker = CollisionChecker::new(&model, &geometry, &scene);
    // The start posture is clear by at least the margin (13.3 cm).
    let c0 = checker.clearance(&mut data, &task.start_joints).unwrap();
    assert!(c0.distance >= scene.margin && c0.distance > 0.13, "{c0:?}");
    assert!(model.within_limits(&task.start_joints));
    // The tool itself passes near the spheres but never within 12 cm of one.
    let samples = task.trajectory.sample_times(&task.times);
    let tool_min =
        samples.iter().map(|s| scene.point_distance(&s.pose.translation).unwrap().0).fold(f64::INFINITY, f64::min);
    assert!(tool_min > 0.12 && tool_min < 0.15, "{tool_min}");

    // Plain NR tracking (default options) runs the forearm through sphere 2.
    let (traj, _) =
        track(&model, &task.trajectory, &task.times, &task.start_joints, &TrackingOptions::default()).unwrap();
    let clearances: Vec<Clearance> =
        (0..traj.len()).map(|k| checker.clearance(&mut data, traj.q(k)).unwrap()).collect();
    let (worst_k, worst) = clearances
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance))
        .map(|(k, c)| (k, *c))
        .unwrap();
    assert!(worst.distance < -0.03, "NR's min clearance {worst:?}");
    assert_eq!((geometry.parts[worst.part].name.as_str(), worst.obstacle), ("right_l4", 1));
    assert!((traj.t[worst_k] - 4.8).abs() < 0.05, "at t = {}", traj.t[worst_k]);
    let first = clearances.iter().position(|c| c.distance < 0.0).unwrap();
    assert!((traj.t[first] - 4.1).abs() < 0.05, "first penetration at t = {}", traj.t[first]);

    // A collision-free solution exists: the repulsive tracker follows the path to 1e-6 m, within
    // the joint limits, with small joint steps and a swept clearance above the margin.
    let qs = repulsive_tracking(&model, &checker, &task, 0.04);
    let mut swept = f64::INFINITY;
    for w in qs.windows(2) {
        swept = swept.min(checker.swept_clearance(&mut data, &w[0], &w[1], 0.005).unwrap().0.distance);
        let step = (0..7).map(|k| (w[1][k] - w[0][k]).abs()).fold(0.0, f64::max);
        assert!(step < 0.12, "joint step {step}");
    }
    assert!(swept >= scene.margin + 0.01, "swept clearance of the repulsive solution {swept}");
    for (q, s) in qs.iter().zip(&samples) {
        assert!(model.within_limits(q));
        assert!((model.fk_space(&mut data, q).unwrap().translation - s.pose.translation).norm() < 1e-6);
    }
}

// ---------------------------------------------------------------------------------------------
// Allocation.

#[path = "../../poe-core/tests/common/alloc_counter.rs"]
mod alloc_counter;
use alloc_counter::allocations;

#[test]
fn queries_do_not_allocate() {
    let model = robots::sawyer();
    let mut rng = Rng::new(77);
    let centres = [Vector3::new(0.5, 0.0, 0.35), Vector3::new(0.7, 0.2, 0.3)];
    let scene = random_scene(&mut rng, &centres, 8);
    let checker = CollisionChecker::new(&model, &RobotGeometry::sawyer(), &scene);
    let mut data = Data::new(&model);
    let mut pairs = Vec::with_capacity(13 * 9);
    let mut poses = Vec::with_capacity(13);
    let q0 = [0.1, -0.5, 0.2, 1.0, -0.3, 0.4, 0.5];
    let q1 = [0.4, -0.3, 0.0, 1.2, -0.1, 0.2, 0.3];
    let mut acc = 0.0;
    let mut run = |data: &mut Data| {
        acc += checker.clearance(data, &q0).unwrap().distance;
        acc += checker.swept_clearance(data, &q0, &q1, 0.005).unwrap().0.distance;
        checker.close_pairs(data, &q1, f64::INFINITY, &mut pairs);
        checker.part_poses(data, &q1, &mut poses);
    };
    // Warm up: the first penetrating pairs of a thread size the thread's EPA buffers.
    run(&mut data);
    let before = allocations();
    for _ in 0..10 {
        run(&mut data);
    }
    assert_eq!(allocations() - before, 0);
    assert!(acc.is_finite() && pairs.len() == 13 * 9 && poses.len() == 13);
}
