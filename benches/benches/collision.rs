//! Collision family: time per `poe_ik::collision::CollisionChecker` query on the built-in Sawyer
//! geometry (13 URDF collision primitives) against the thesis's three spheres
//! (`assets/scenarios/thesis_spheres.toml`), the query SI-PoE makes for every particle.
//!
//! Inputs, cycled and passed through `black_box`, with one `Data` reused:
//! - `random`: 256 postures uniform within the joint limits (seed `COLLISION_SEED`); most are far
//!   from the spheres or deep in them.
//! - `path`: the 101 postures of the plain NR tracking solution of
//!   `assets/scenarios/thesis_path.toml`, which passes close to and through sphere 2: the case
//!   where the bounding-ball early-out prunes least.
//!
//! Bench ids: `collision/clearance_random`, `collision/clearance_path`,
//! `collision/close_pairs_path` (cutoff 0.1 m), `collision/swept_path` (one waypoint segment of
//! the NR path, max travel 5 mm), `collision/swept_path_above_margin` (the same, resolved only
//! below the 2 cm margin), and `collision/clearance_path_mixed8` (eight random
//! spheres, boxes, capsules and cylinders plus a floor around the path). Run with
//! `cargo bench -p poe-benches --bench collision`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix3, Vector3};
use poe_benches::{Cycle, N_INPUTS, Rng};
use poe_core::{Data, Pose, robots};
use poe_ik::collision::Obstacle;
use poe_ik::collision::Scene;
use poe_ik::collision::Shape;
use poe_ik::collision::{CollisionChecker, RobotGeometry};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use std::hint::black_box;
use std::path::Path;

/// Seed of the random postures and of the mixed scene.
const COLLISION_SEED: u64 = 0xC011_1DE5;

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/scenarios/");

fn mixed_scene(rng: &mut Rng, near: &[Vector3<f64>]) -> Scene {
    let mut obstacles = Vec::new();
    for i in 0..8 {
        let c = near[(rng.next_u64() as usize) % near.len()] + rng.unit_vector() * rng.uniform(0.1, 0.3);
        let shape = match i % 4 {
            0 => Shape::Sphere { radius: rng.uniform(0.03, 0.1) },
            1 => Shape::Cuboid { half_extents: Vector3::new(0.05, 0.08, 0.04) },
            2 => Shape::Capsule { radius: 0.04, half_length: 0.1 },
            _ => Shape::Cylinder { radius: 0.05, half_length: 0.1 },
        };
        obstacles.push(Obstacle { name: format!("o{i}"), shape, pose: Pose::new(rng.rotation(), c) });
    }
    let floor = Pose::new(Matrix3::identity(), Vector3::new(0.0, 0.0, -0.05));
    obstacles.push(Obstacle { name: "floor".into(), shape: Shape::HalfSpace, pose: floor });
    Scene { margin: 0.02, obstacles }
}

fn bench_collision(c: &mut Criterion) {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let scene =
        poe_io::obstacles::read(Path::new(&format!("{SCENARIO}thesis_spheres.toml"))).expect("scenario obstacles");
    let task = poe_io::task::read(Path::new(&format!("{SCENARIO}thesis_path.toml")), &model).expect("scenario path");
    let (nr, _) =
        track(&model, &task.trajectory, &task.times, &task.start_joints, &TrackingOptions::default()).expect("NR");
    let path: Vec<Vec<f64>> = (0..nr.len()).map(|k| nr.q(k).to_vec()).collect();
    let segments: Vec<(Vec<f64>, Vec<f64>)> = path.windows(2).map(|w| (w[0].clone(), w[1].clone())).collect();
    let mut rng = Rng::new(COLLISION_SEED);
    let random: Vec<Vec<f64>> = (0..N_INPUTS)
        .map(|_| model.joints().iter().map(|j| rng.uniform(j.limits.lower, j.limits.upper)).collect())
        .collect();
    let checker = CollisionChecker::new(&model, &geometry, &scene);
    let mut data = Data::new(&model);
    let mut g = c.benchmark_group("collision");
    for (name, inputs) in [("clearance_random", &random), ("clearance_path", &path)] {
        let mut cyc = Cycle::new(inputs);
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| black_box(checker.clearance(&mut data, black_box(cyc.next()))))
        });
    }
    let mut out = Vec::with_capacity(64);
    let mut cyc = Cycle::new(&path);
    g.bench_function(BenchmarkId::from_parameter("close_pairs_path"), |b| {
        b.iter(|| {
            checker.close_pairs(&mut data, black_box(cyc.next()), 0.1, &mut out);
            black_box(out.len())
        })
    });
    let mut cyc = Cycle::new(&segments);
    g.bench_function(BenchmarkId::from_parameter("swept_path"), |b| {
        b.iter(|| {
            let (q0, q1) = cyc.next();
            black_box(checker.swept_clearance(&mut data, black_box(q0), black_box(q1), 0.005))
        })
    });
    let mut cyc = Cycle::new(&segments);
    g.bench_function(BenchmarkId::from_parameter("swept_path_above_margin"), |b| {
        b.iter(|| {
            let (q0, q1) = cyc.next();
            black_box(checker.swept_clearance_above(&mut data, black_box(q0), black_box(q1), 0.005, scene.margin))
        })
    });
    let mut poses = Vec::new();
    checker.part_poses(&mut data, &path[50], &mut poses);
    let centres: Vec<Vector3<f64>> = poses.iter().map(|t| t.translation).collect();
    let mixed = CollisionChecker::new(&model, &geometry, &mixed_scene(&mut rng, &centres));
    let mut cyc = Cycle::new(&path);
    g.bench_function(BenchmarkId::from_parameter("clearance_path_mixed8"), |b| {
        b.iter(|| black_box(mixed.clearance(&mut data, black_box(cyc.next()))))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(poe_benches::WARM_UP)
        .measurement_time(poe_benches::MEASUREMENT);
    targets = bench_collision
}
criterion_main!(benches);
