//! Instruction-count workloads for regression checks that machine noise cannot blur: run one
//! under `valgrind --tool=callgrind` (see `benches/README.md`, "Instruction counts").
//!
//! ```text
//! poe_count OP     OP: fk | jacobian | rnea | mass_matrix | fk_batch | rnea_batch | ik_space |
//!                      ik_position_only | ik_warm | si_poe_default | si_poe_default_cold |
//!                      si_poe_faithful
//! ```
//! Each op runs a fixed, seeded workload once and prints a checksum (so nothing is optimised
//! away, and two builds can be compared on the same work).

use poe_benches::{Rng, sawyer};
use poe_core::{Data, Model, Pose};
use poe_ik::collision::RobotGeometry;
use poe_ik::ik::{IkOptions, IkTask, ik};
use poe_ik::planners::si_poe::{SiPoeOptions, plan};
use std::hint::black_box;
use std::path::Path;

fn postures(model: &Model, count: usize) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(0x5EED_C0DE);
    (0..count)
        .map(|_| {
            model
                .joints()
                .iter()
                .map(|j| {
                    let lo = if j.limits.lower.is_finite() { j.limits.lower } else { -3.0 };
                    let hi = if j.limits.upper.is_finite() { j.limits.upper } else { 3.0 };
                    rng.uniform(lo, hi)
                })
                .collect()
        })
        .collect()
}

fn si_poe(opts: SiPoeOptions) -> f64 {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios");
    let model = poe_core::robots::sawyer();
    let scene = poe_io::obstacles::read(&root.join("thesis_spheres.toml")).unwrap();
    let task = poe_io::task::read(&root.join("thesis_path.toml"), &model).unwrap();
    let opts = SiPoeOptions { parallel: false, ..opts };
    let p = plan(&model, &RobotGeometry::sawyer(), &scene, &task.trajectory, &task.times, &task.start_joints, &opts)
        .unwrap();
    p.trajectory.q.iter().sum()
}

fn main() {
    let op = std::env::args().nth(1).unwrap_or_default();
    let model = sawyer().model;
    let mut data = Data::new(&model);
    let qs = postures(&model, 2000);
    let targets: Vec<Pose> = qs.iter().map(|q| model.fk_space(&mut data, q).unwrap()).collect();
    let zero = vec![0.0; model.dof()];
    let mut sum = 0.0;
    let ik_run = |opts: &IkOptions, warm: bool, data: &mut Data| {
        let mut s = 0.0;
        for (q, t) in qs.iter().zip(&targets).take(500) {
            let seed: Vec<f64> = if warm { q.iter().map(|x| x + 0.05).collect() } else { zero.clone() };
            if let Ok(sol) = ik(&model, data, t, &seed, opts) {
                s += sol.joints[0];
            }
        }
        s
    };
    match op.as_str() {
        "fk" => {
            for _ in 0..10 {
                for q in &qs {
                    sum += black_box(model.fk_space(&mut data, q).unwrap()).translation.x;
                }
            }
        }
        "jacobian" => {
            for _ in 0..10 {
                for q in &qs {
                    sum += black_box(model.jacobian_space(&mut data, q).unwrap())[(3, 0)];
                }
            }
        }
        "rnea" => {
            let env = poe_core::Environment::default();
            for _ in 0..10 {
                for (q, qd) in qs.iter().zip(qs.iter().rev()) {
                    sum += black_box(model.rnea(&mut data, q, qd, q, &env).unwrap())[0];
                }
            }
        }
        "mass_matrix" => {
            for _ in 0..10 {
                for q in &qs {
                    sum += black_box(model.mass_matrix(&mut data, q).unwrap())[(0, 1)];
                }
            }
        }
        // The batch kernels on the widest path the CPU reports (under valgrind, which hides
        // AVX-512: the AVX2 path), the same 2000 postures as one (2000, n) call, ten times.
        "fk_batch" => {
            let rows: Vec<f64> = qs.concat();
            let mut poses = vec![Pose::IDENTITY; qs.len()];
            for _ in 0..10 {
                model.fk_batch(black_box(&rows), &mut poses).unwrap();
                sum += poses.iter().map(|p| p.translation.x).sum::<f64>();
            }
        }
        "rnea_batch" => {
            let env = poe_core::Environment::default();
            let rows: Vec<f64> = qs.concat();
            let rates: Vec<f64> = qs.iter().rev().flatten().copied().collect();
            let mut tau = vec![0.0; rows.len()];
            for _ in 0..10 {
                model.rnea_batch(black_box(&rows), &rates, &rows, &env, &mut tau).unwrap();
                sum += tau.iter().step_by(model.dof()).sum::<f64>();
            }
        }
        "ik_space" => sum = ik_run(&IkOptions::default(), false, &mut data),
        "ik_position_only" => {
            sum = ik_run(&IkOptions { task: IkTask::PositionOnly, ..IkOptions::default() }, false, &mut data)
        }
        "ik_warm" => sum = ik_run(&IkOptions::default(), true, &mut data),
        "si_poe_default" => sum = si_poe(SiPoeOptions::default()),
        "si_poe_default_cold" => sum = si_poe(SiPoeOptions { warm_start: false, ..SiPoeOptions::default() }),
        "si_poe_faithful" => sum = si_poe(SiPoeOptions::faithful()),
        _ => {
            eprintln!(
                "usage: poe_count fk|jacobian|rnea|mass_matrix|fk_batch|rnea_batch|ik_space|ik_position_only|ik_warm|si_poe_default|si_poe_default_cold|si_poe_faithful"
            );
            std::process::exit(2);
        }
    }
    println!("{op} {sum:.12e}");
}
