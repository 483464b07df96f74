//! IK family: time per `poe_ik::ik::ik` solve on the Sawyer, over a fixed set of seeded
//! reachable targets (FK of joints uniform within the limits), from θ = 0 with the default
//! options (ε_ω = ε_v = 1e-6, restarts on). One `Data`, reused; targets cycled over `N_INPUTS`
//! and passed through `black_box`.
//!
//! Bench ids: `ik/sawyer_space`, `ik/sawyer_body`, `ik/sawyer_position_only`,
//! `ik/sawyer_nullspace` (mid-range posture), and `ik/sawyer_warm` (seeded at the answer
//! perturbed by 0.05 rad per joint, as trajectory IK is). Run with
//! `cargo bench -p poe-benches --bench ik`. Success rate and per-solve statistics over 10 000
//! targets come from `cargo run --release -p poe-benches --bin ik_sweep` instead; the
//! comparison with modern_robotics.IKinSpace from `benches/ik_vs_mr.py`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use poe_benches::{Cycle, N_INPUTS, Rng, sawyer};
use poe_core::{Data, Model, Pose};
use poe_ik::ik::{IkFrame, IkOptions, IkTask, NullSpace, ik};
use std::hint::black_box;

/// Seed of the IK targets (the same as `src/bin/ik_sweep.rs`).
const IK_SEED: u64 = 0x1C_7A26E7;

/// (θ, FK(θ)) for `count` joint vectors uniform within the limits (±π where a bound is missing).
fn targets(model: &Model, count: usize, seed: u64) -> Vec<(Vec<f64>, Pose)> {
    let mut rng = Rng::new(seed);
    let mut data = Data::new(model);
    (0..count)
        .map(|_| {
            let q: Vec<f64> = model
                .joints()
                .iter()
                .map(|j| {
                    let lo = if j.limits.lower.is_finite() { j.limits.lower } else { -std::f64::consts::PI };
                    let hi = if j.limits.upper.is_finite() { j.limits.upper } else { std::f64::consts::PI };
                    rng.uniform(lo, hi)
                })
                .collect();
            let t = model.fk_space(&mut data, &q).unwrap();
            (q, t)
        })
        .collect()
}

fn bench_ik(c: &mut Criterion) {
    let r = sawyer();
    let model = &r.model;
    let n = model.dof();
    let inputs = targets(model, N_INPUTS, IK_SEED);
    let zero = vec![0.0; n];
    let mut data = Data::new(model);
    let mut g = c.benchmark_group("ik");
    let cases = [
        ("sawyer_space", IkOptions::default()),
        ("sawyer_body", IkOptions { frame: IkFrame::Body, ..IkOptions::default() }),
        ("sawyer_position_only", IkOptions { task: IkTask::PositionOnly, ..IkOptions::default() }),
        ("sawyer_nullspace", IkOptions { nullspace: Some(NullSpace::mid_range(model)), ..IkOptions::default() }),
    ];
    for (name, opts) in &cases {
        let mut cyc = Cycle::new(&inputs);
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| {
                let (_, t) = cyc.next();
                black_box(ik(model, &mut data, black_box(t), &zero, opts).ok())
            })
        });
    }
    let warm: Vec<(Vec<f64>, Pose)> = inputs
        .iter()
        .map(|(q, t)| (q.iter().enumerate().map(|(i, x)| x + 0.05 * (-1f64).powi(i as i32)).collect(), *t))
        .collect();
    let opts = IkOptions::default();
    let mut cyc = Cycle::new(&warm);
    g.bench_function(BenchmarkId::from_parameter("sawyer_warm"), |b| {
        b.iter(|| {
            let (seed, t) = cyc.next();
            black_box(ik(model, &mut data, black_box(t), seed, &opts).ok())
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(poe_benches::WARM_UP)
        .measurement_time(poe_benches::MEASUREMENT);
    targets = bench_ik
}
criterion_main!(benches);
