//! A planar 3R arm that can fold onto itself, for the self-collision tests: joints about z at
//! (0, 0, 0), (L, 0, 0), (2L, 0, 0), tool at (3L, 0, 0), L = 0.3 m; one capsule of radius R per
//! link along its middle ([`SPAN`]), link 3's lifted by DZ out of the
//! plane so that link 1 × link 3 has a closed form: the distance between two segments in the
//! parallel planes z = 0 and z = DZ is √(DZ² + d₂²) with d₂ the distance of their projections.

use nalgebra::{Matrix3, Vector2, Vector3};
use poe_core::{Joint, JointLimits, Link, Model, Pose, Twist};
use poe_ik::collision::{Part, RobotGeometry, segment_part};

pub const L: f64 = 0.3;
pub const R: f64 = 0.03;
pub const DZ: f64 = 0.04;
/// Where each capsule's core starts and ends along its link [m] (link 3's reaches the tool).
pub const SPAN: [(f64, f64); 3] = [(0.04, 0.26), (0.04, 0.26), (0.04, 0.30)];

pub fn model() -> Model {
    let lim = JointLimits { lower: -3.2, upper: 3.2, velocity: 4.0, effort: 100.0 };
    let joints: Vec<Joint> = (0..3)
        .map(|i| {
            let x = L * i as f64;
            // ω = z through (x, 0, 0): v = −ω × p = (0, x, 0).
            Joint::revolute(&format!("j{}", i + 1), Twist::new(0.0, 0.0, 1.0, 0.0, -x, 0.0)).with_limits(lim)
        })
        .collect();
    let links: Vec<Link> = (0..3)
        .map(|i| {
            let cg = Pose::from_translation(Vector3::new(L * (i as f64 + 0.5), 0.0, 0.0));
            Link::new(&format!("link{}", i + 1), 1.0, cg, Matrix3::identity() * 0.01)
        })
        .collect();
    Model::new(&joints, &links, Pose::from_translation(Vector3::new(3.0 * L, 0.0, 0.0))).unwrap()
}

pub fn geometry() -> RobotGeometry {
    let z = [0.0, DZ / 2.0, DZ];
    let parts: Vec<Part> = (0..3)
        .map(|i| {
            let x0 = L * i as f64;
            let a = Vector3::new(x0 + SPAN[i].0, 0.0, z[i]);
            let b = Vector3::new(x0 + SPAN[i].1, 0.0, z[i]);
            segment_part(format!("link{}", i + 1), i + 1, a, b, R)
        })
        .collect();
    RobotGeometry { parts }
}

/// The planar joint points: origin, elbow A, wrist B, tool T.
pub fn joints_2d(q: &[f64]) -> [Vector2<f64>; 4] {
    let mut p = [Vector2::zeros(); 4];
    let mut a = 0.0;
    for i in 0..3 {
        a += q[i];
        p[i + 1] = p[i] + Vector2::new(a.cos(), a.sin()) * L;
    }
    p
}

/// The core segment of link i (0-based) in the plane.
pub fn core_2d(q: &[f64], i: usize) -> (Vector2<f64>, Vector2<f64>) {
    let p = joints_2d(q);
    let d = (p[i + 1] - p[i]) / L;
    (p[i] + d * SPAN[i].0, p[i] + d * SPAN[i].1)
}

fn point_segment(p: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (a + ab * t - p).norm()
}

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Distance between two plane segments (0 if they cross).
pub fn segment_distance_2d(a: (Vector2<f64>, Vector2<f64>), b: (Vector2<f64>, Vector2<f64>)) -> f64 {
    let (d1, d2) = (a.1 - a.0, b.1 - b.0);
    let s1 = cross(d1, b.0 - a.0) * cross(d1, b.1 - a.0);
    let s2 = cross(d2, a.0 - b.0) * cross(d2, a.1 - b.0);
    if s1 < 0.0 && s2 < 0.0 {
        return 0.0;
    }
    point_segment(a.0, b.0, b.1)
        .min(point_segment(a.1, b.0, b.1))
        .min(point_segment(b.0, a.0, a.1))
        .min(point_segment(b.1, a.0, a.1))
}

/// The closed-form signed distance between the capsules of link 1 and link 3.
pub fn link1_link3(q: &[f64]) -> f64 {
    let d2 = segment_distance_2d(core_2d(q, 0), core_2d(q, 2));
    (DZ * DZ + d2 * d2).sqrt() - 2.0 * R
}
