//! SI-PoE family: whole plans of `poe_ik::planners::si_poe::plan` on the default demo scenario
//! (`assets/scenarios/thesis_path.toml`: a 10 s Bézier tool path, position only, round the
//! front of the thesis's three spheres of `assets/scenarios/thesis_spheres.toml`, 2 cm margin),
//! with the built-in Sawyer and its URDF collision primitives (`RobotGeometry::sawyer`).
//!
//! Bench ids:
//! - `si_poe/default`: the default mode on the scenario's 101 waypoints (100 segments);
//! - `si_poe/default_cold`: the same without the warm start, so that the swarm (16 particles,
//!   up to 20 iterations) runs at every waypoint before the refinement;
//! - `si_poe/faithful`: the published algorithm on the same task (15 particles, evaluated
//!   serially: below `parallel_min_particles` = 32);
//! - `si_poe/faithful_rayon`: the same with the particles forced onto rayon (one fork-join per
//!   iteration), to show what that costs at this swarm size;
//! - `si_poe_waypoints/{25,50,100,200}`: the default mode with the path resampled to that many
//!   segments (N + 1 waypoints, dt = 10 s / N);
//! - `si_poe_obstacles/{1,3,10,30}`: the default mode with 1 obstacle (sphere 2, the one the
//!   plain NR solution hits), the 3 thesis spheres, and the 3 spheres plus 7 or 27 seeded small
//!   spheres (radius 2–4 cm) placed in the workspace at least 20 cm from the tool path and from
//!   the 3-sphere plan's links, so that the plan stays feasible and much the same;
//! - `si_poe_many/{plan_many_8,serial_8}`: the scenario 8 times by `plan_many` (rayon over
//!   tasks) and one after the other.
//!
//! Every plan must succeed; the bench panics otherwise. Run:
//! `cargo bench -p poe-benches --bench si_poe` (RAYON_NUM_THREADS defaults to the cores).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use poe_benches::Rng;
use poe_core::{Data, Model, robots};
use poe_ik::collision::Obstacle;
use poe_ik::collision::Scene;
use poe_ik::collision::{CollisionChecker, RobotGeometry};
use poe_ik::path::task::Task;
use poe_ik::path::time_scaling::sample_times;
use poe_ik::planners::si_poe::SiPoeOptions;
use poe_ik::planners::si_poe::plan;
use poe_ik::planners::si_poe::plan_many;
use std::hint::black_box;
use std::path::PathBuf;

/// Seed of the extra obstacles.
const OBSTACLE_SEED: u64 = 0x51_0B57;

fn scenario(model: &Model) -> (Scene, Task) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios");
    let scene = poe_io::obstacles::read(&root.join("thesis_spheres.toml")).expect("thesis_spheres.toml");
    let task = poe_io::task::read(&root.join("thesis_path.toml"), model).expect("thesis_path.toml");
    (scene, task)
}

/// The thesis spheres plus `extra` small spheres away from the task and the reference plan.
fn crowded(model: &Model, geometry: &RobotGeometry, base: &Scene, task: &Task, extra: usize) -> Scene {
    let reference =
        plan(model, geometry, base, &task.trajectory, &task.times, &task.start_joints, &SiPoeOptions::default())
            .expect("reference plan");
    let desired: Vec<Vector3<f64>> = reference.samples.iter().map(|s| s.pose.translation).collect();
    let mut rng = Rng::new(OBSTACLE_SEED);
    let mut scene = base.clone();
    let mut data = Data::new(model);
    while scene.obstacles.len() < base.obstacles.len() + extra {
        let c = Vector3::new(rng.uniform(0.0, 1.1), rng.uniform(-0.8, 0.8), rng.uniform(-0.1, 1.0));
        let o = Obstacle::sphere("extra", c, rng.uniform(0.02, 0.04));
        if desired.iter().any(|p| o.signed_distance(p) < 0.2) {
            continue;
        }
        let alone = CollisionChecker::new(model, geometry, &Scene { margin: 0.0, obstacles: vec![o.clone()] });
        let clear = (0..reference.trajectory.len())
            .all(|k| alone.clearance(&mut data, reference.trajectory.q(k)).is_none_or(|c| c.distance >= 0.2));
        if clear {
            scene.obstacles.push(o);
        }
    }
    scene
}

fn bench_si_poe(c: &mut Criterion) {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let (scene, task) = scenario(&model);
    let run = |scene: &Scene, times: &[f64], opts: &SiPoeOptions| {
        plan(&model, &geometry, black_box(scene), &task.trajectory, black_box(times), &task.start_joints, opts)
            .expect("plan")
    };

    let mut g = c.benchmark_group("si_poe");
    g.sample_size(10);
    let cases = [
        ("default", SiPoeOptions::default()),
        ("default_cold", SiPoeOptions { warm_start: false, ..SiPoeOptions::default() }),
        ("faithful", SiPoeOptions::faithful()),
        ("faithful_rayon", SiPoeOptions { parallel_min_particles: 0, ..SiPoeOptions::faithful() }),
    ];
    for (name, opts) in &cases {
        let p = run(&scene, &task.times, opts);
        let r = &p.report;
        println!(
            "si_poe/{name}: {} waypoints, max/mean tool error {:.3e}/{:.3e} m, min clearance {:.4} m (sample {}, link {}), swarm iterations {}, evaluations {}, repairs {}",
            r.waypoints.len(),
            r.max_position_error_m,
            r.mean_position_error_m,
            r.min_clearance.map_or(f64::NAN, |c| c.distance_m),
            r.min_clearance.map_or(0, |c| c.sample),
            r.min_clearance.map_or(0, |c| c.link),
            r.total_iterations,
            r.total_evaluations,
            r.backtracks,
        );
        g.bench_function(BenchmarkId::from_parameter(name), |b| b.iter(|| black_box(run(&scene, &task.times, opts))));
    }
    g.finish();

    let mut g = c.benchmark_group("si_poe_waypoints");
    g.sample_size(10);
    let opts = SiPoeOptions::default();
    for n in [25usize, 50, 100, 200] {
        let times = sample_times(task.trajectory.duration, task.trajectory.duration / n as f64).unwrap();
        run(&scene, &times, &opts);
        g.bench_function(BenchmarkId::from_parameter(n), |b| b.iter(|| black_box(run(&scene, &times, &opts))));
    }
    g.finish();

    let mut g = c.benchmark_group("si_poe_obstacles");
    g.sample_size(10);
    let one = Scene { margin: scene.margin, obstacles: vec![scene.obstacles[1].clone()] };
    let scenes = [
        (1, one),
        (3, scene.clone()),
        (10, crowded(&model, &geometry, &scene, &task, 7)),
        (30, crowded(&model, &geometry, &scene, &task, 27)),
    ];
    for (count, s) in &scenes {
        run(s, &task.times, &opts);
        g.bench_function(BenchmarkId::from_parameter(count), |b| b.iter(|| black_box(run(s, &task.times, &opts))));
    }
    g.finish();

    let mut g = c.benchmark_group("si_poe_many");
    g.sample_size(10);
    let tasks: Vec<Task> = (0..8).map(|_| task.clone()).collect();
    g.bench_function("plan_many_8", |b| {
        b.iter(|| {
            let out = plan_many(&model, &geometry, &scene, black_box(&tasks), &opts);
            assert!(out.iter().all(|r| r.is_ok()));
            black_box(out)
        })
    });
    g.bench_function("serial_8", |b| {
        b.iter(|| {
            for _ in 0..8 {
                black_box(run(&scene, &task.times, &opts));
            }
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(poe_benches::WARM_UP)
        .measurement_time(poe_benches::MEASUREMENT);
    targets = bench_si_poe
}
criterion_main!(benches);
