//! Batch family: FK (tool pose) and RNEA over `BATCH` = 10 000 seeded Sawyer configurations,
//! serially and with rayon on pools of 1 and 2 threads. Each rayon worker gets its own `Data`
//! (`map_init`, at most one per job split of ≥ `MIN_LEN` items), as a caller would do.
//!
//! Bench ids: `batch_fk/{serial,rayon1,rayon2}`, `batch_rnea/{serial,rayon1,rayon2}`, with
//! criterion's throughput in configurations per second. After criterion, the bench prints the
//! 2-thread speedup measured separately from 51 interleaved whole-batch runs at 1 and 2 threads:
//! `speedup <op> median <t1_ms> <t2_ms> <t1/t2> min <t1_ms> <t2_ms> <t1/t2>`. On a shared
//! machine the second core is not always free; the ratio of minima is the uncontended figure.
//!
//! Run: `cargo bench -p poe-benches --bench batch`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use poe_benches::{State, sawyer, states};
use poe_core::{Data, Environment, Model};
use rayon::prelude::*;
use std::hint::black_box;
use std::time::Instant;

const BATCH: usize = 10_000;
const MIN_LEN: usize = 256;
const BATCH_SEED: u64 = 0xBA7C_0003;

#[derive(Clone, Copy)]
enum Op {
    Fk,
    Rnea,
}

impl Op {
    fn name(self) -> &'static str {
        match self {
            Op::Fk => "fk",
            Op::Rnea => "rnea",
        }
    }
}

/// One evaluation, reduced to a number so that nothing is optimised away.
#[inline(always)]
fn eval(op: Op, m: &Model, d: &mut Data, s: &State, env: &Environment) -> f64 {
    match op {
        Op::Fk => m.fk_space(d, s.q()).unwrap().translation.x,
        Op::Rnea => m.rnea(d, s.q(), s.qd(), s.qdd(), env).unwrap()[0],
    }
}

fn serial(op: Op, m: &Model, d: &mut Data, xs: &[State], env: &Environment) -> f64 {
    xs.iter().map(|s| eval(op, m, d, s, env)).sum()
}

fn parallel(op: Op, m: &Model, xs: &[State], env: &Environment) -> f64 {
    xs.par_iter().with_min_len(MIN_LEN).map_init(|| Data::new(m), |d, s| eval(op, m, d, s, env)).sum()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("rayon pool")
}

fn batch(c: &mut Criterion) {
    let robot = sawyer();
    let m = &robot.model;
    let xs = states(m, BATCH, BATCH_SEED);
    let env = Environment::default();
    let pools = [(1, pool(1)), (2, pool(2))];
    for op in [Op::Fk, Op::Rnea] {
        let mut g = c.benchmark_group(format!("batch_{}", op.name()));
        g.throughput(Throughput::Elements(BATCH as u64));
        let mut d = Data::new(m);
        g.bench_function(BenchmarkId::from_parameter("serial"), |b| {
            b.iter(|| black_box(serial(op, m, &mut d, black_box(&xs), &env)))
        });
        for (k, p) in &pools {
            g.bench_function(BenchmarkId::from_parameter(format!("rayon{k}")), |b| {
                b.iter(|| p.install(|| black_box(parallel(op, m, black_box(&xs), &env))))
            });
        }
        g.finish();
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The 2-thread speedup, measured apart from criterion: 51 interleaved whole-batch runs per
/// pool size; medians and minima compared.
fn print_speedups() {
    let robot = sawyer();
    let m = &robot.model;
    let xs = states(m, BATCH, BATCH_SEED);
    let env = Environment::default();
    let (p1, p2) = (pool(1), pool(2));
    for op in [Op::Fk, Op::Rnea] {
        let (mut t1, mut t2) = (Vec::new(), Vec::new());
        for _ in 0..51 {
            for (p, t) in [(&p1, &mut t1), (&p2, &mut t2)] {
                let start = Instant::now();
                black_box(p.install(|| parallel(op, m, black_box(&xs), &env)));
                t.push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
        let (a, b) = (median(&mut t1), median(&mut t2));
        let (a0, b0) = (t1[0], t2[0]); // sorted by `median`
        println!("speedup {} median {a:.3} {b:.3} {:.2} min {a0:.3} {b0:.3} {:.2}", op.name(), a / b, a0 / b0);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(poe_benches::WARM_UP)
        .measurement_time(poe_benches::MEASUREMENT);
    targets = batch
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    // `cargo bench` passes `--bench`; `cargo test --benches` does not (quick smoke run only).
    if std::env::args().any(|a| a == "--bench") {
        print_speedups();
    }
}
