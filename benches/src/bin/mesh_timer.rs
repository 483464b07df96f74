//! URDF collision meshes (#16): load times (cold hull cache, in-process cache, disk cache), hull
//! vertex counts, and the time of one clearance query with hulls next to the built-in Sawyer's
//! primitives, against the thesis's three spheres.
//!
//! `cargo run --release -p poe-benches --bin mesh_timer -- URDF BASE TIP` (e.g. the Panda of
//! example-robot-data: panda.urdf panda_link0 panda_hand_tcp). Sets POE_CACHE_DIR to a fresh
//! directory under the system temp dir.

use poe_core::Data;
use poe_ik::Robot;
use poe_ik::collision::{CollisionChecker, PartShape, Scene};
use poe_io::robot::{LoadOptions, load_urdf_file_with};
use std::hint::black_box;
use std::time::Instant;

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Mean time per clearance query \[µs\] over 256 seeded in-limit postures, cycled.
fn clearance_us(robot: &Robot, scene: &Scene) -> f64 {
    let checker = CollisionChecker::new(&robot.model, &robot.geometry, scene);
    let mut data = Data::new(&robot.model);
    let n = robot.model.dof();
    let mut s = 0x5EED_u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let qs: Vec<Vec<f64>> = (0..256)
        .map(|_| {
            robot
                .model
                .joints()
                .iter()
                .map(|j| {
                    let (lo, hi) = (j.limits.lower.max(-3.0), j.limits.upper.min(3.0));
                    lo + (hi - lo) * next()
                })
                .collect()
        })
        .collect();
    assert!(qs.iter().all(|q| q.len() == n));
    let reps = 20_000;
    for q in qs.iter().take(64) {
        black_box(checker.clearance(&mut data, q));
    }
    let t = Instant::now();
    for i in 0..reps {
        black_box(checker.clearance(&mut data, black_box(&qs[i % qs.len()])));
    }
    t.elapsed().as_secs_f64() * 1e6 / reps as f64
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, urdf, base, tip] = &args[..] else {
        eprintln!("usage: mesh_timer URDF BASE TIP");
        std::process::exit(2);
    };
    let dir = std::env::temp_dir().join(format!("poe-mesh-timer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // SAFETY: single-threaded, before any load.
    unsafe { std::env::set_var("POE_CACHE_DIR", &dir) };
    let opts = LoadOptions::default();
    let t = Instant::now();
    let robot = load_urdf_file_with(urdf, Some(base), Some(tip), &opts).expect("URDF");
    let cold = ms(t);
    let t = Instant::now();
    let _ = load_urdf_file_with(urdf, Some(base), Some(tip), &opts).expect("URDF");
    let memory = ms(t);
    poe_io::mesh::cache::clear_memory();
    let t = Instant::now();
    let _ = load_urdf_file_with(urdf, Some(base), Some(tip), &opts).expect("URDF");
    let disk = ms(t);
    println!("load: cold cache {cold:.1} ms, in-process cache {memory:.1} ms, disk cache {disk:.1} ms");
    let mut total = 0;
    for (p, s) in robot.geometry.parts.iter().zip(poe_io::shapes::shapes(&robot)) {
        if let PartShape::ConvexHull { vertices } = &p.shape {
            total += vertices.len();
            println!("  {:24} hull of {:4} vertices  {}", p.name, vertices.len(), s.mesh.unwrap_or_default());
        } else {
            println!("  {:24} {} (fallback: {})", p.name, s.kind, s.fallback);
        }
    }
    println!("parts {}, hull vertices {total}", robot.geometry.parts.len());
    let scene = Scene::thesis_spheres();
    let arm = clearance_us(&robot, &scene);
    let sawyer = clearance_us(&Robot::sawyer(), &scene);
    println!(
        "clearance query vs the thesis spheres: this robot {arm:.2} µs, built-in Sawyer {sawyer:.2} µs (×{:.2})",
        arm / sawyer
    );
    let _ = std::fs::remove_dir_all(&dir);
}
