//! Batch family: FK (tool pose) and RNEA over `BATCH` = 10 000 seeded Sawyer configurations,
//! serially and with rayon on pools of 1 and 2 threads. Each rayon worker gets its own `Data`
//! (`map_init`, at most one per job split of ≥ `MIN_LEN` items), as a caller would do.
//!
//! Bench ids: `batch_fk/{serial,rayon1,rayon2,simd,simd_rayon2}`, `batch_rnea/{…}`, with
//! criterion's throughput in configurations per second: `serial` loops over the scalar call,
//! `simd` is one `Model::fk_batch` / `rnea_batch` call on all of them (poe_core::batch, eight
//! configurations per lane set), `simd_rayon2` splits that call in chunks of `MIN_LEN` over 2
//! threads. After criterion, the bench prints, from 51 interleaved whole-batch runs:
//! - `speedup <op> median <t1_ms> <t2_ms> <t1/t2> min <t1_ms> <t2_ms> <t1/t2>`: the scalar loop on
//!   1 and 2 threads (on a shared machine the second core is not always free; the ratio of minima
//!   is the uncontended figure);
//! - `lanes <op> <scalar_ns> <batch_ns> <scalar/batch> simd=<path>`: ns per configuration of the
//!   scalar loop and of the batch call, one thread, for fk, jacobian, rnea and crba (issue #20's
//!   target: ≥ 3 for fk and rnea), on the CPU's widest path and, where that is AVX-512, on the
//!   AVX2 path too;
//! - `sincos <ns> simd=<path>`: the lanes' sin/cos of one configuration's angles alone, per path
//!   (a floor under the batch FK there).
//!
//! Run: `cargo bench -p poe-benches --bench batch`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use poe_benches::{State, sawyer, states};
use poe_core::batch::Simd;
use poe_core::lanes::{F8, LANES};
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

/// The batch's row-major inputs (N, n): θ, θ̇, θ̈.
struct Rows {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    n: usize,
}

fn rows(xs: &[State]) -> Rows {
    let n = xs[0].dof();
    let flat = |f: fn(&State) -> &[f64]| xs.iter().flat_map(|s| f(s).iter().copied()).collect::<Vec<f64>>();
    Rows { q: flat(State::q), qd: flat(State::qd), qdd: flat(State::qdd), n }
}

/// The output buffers of the batch calls, reused from call to call as a caller would (the scalar
/// loop allocates nothing either).
#[derive(Default)]
struct Out {
    f: Vec<f64>,
    poses: Vec<poe_core::Pose>,
}

/// One batch call over `r` (or over its rows `lo..hi`), reduced to a number.
#[allow(clippy::too_many_arguments)]
fn simd(op: &str, path: Simd, m: &Model, r: &Rows, lo: usize, hi: usize, env: &Environment, buf: &mut Out) -> f64 {
    let n = r.n;
    let (q, qd, qdd) = (&r.q[lo * n..hi * n], &r.qd[lo * n..hi * n], &r.qdd[lo * n..hi * n]);
    let count = hi - lo;
    let out = &mut buf.f;
    match op {
        "fk" => {
            let poses = &mut buf.poses;
            poses.resize(count, poe_core::Pose::IDENTITY);
            m.fk_batch_with(path, q, poses).unwrap();
            poses.iter().map(|p| p.translation.x).sum()
        }
        "jacobian" => {
            out.resize(count * 6 * n, 0.0);
            m.jacobian_batch_with(path, q, out).unwrap();
            out[0]
        }
        "rnea" => {
            out.resize(count * n, 0.0);
            m.rnea_batch_with(path, q, qd, qdd, env, out).unwrap();
            out.iter().sum()
        }
        "crba" => {
            out.resize(count * n * n, 0.0);
            m.mass_matrix_batch_with(path, q, out).unwrap();
            out[0]
        }
        _ => unreachable!(),
    }
}

fn simd_parallel(op: &str, m: &Model, r: &Rows, env: &Environment) -> f64 {
    let count = r.q.len() / r.n;
    (0..count.div_ceil(MIN_LEN))
        .into_par_iter()
        .map_init(Out::default, |out, c| {
            simd(op, poe_core::batch::simd(), m, r, c * MIN_LEN, ((c + 1) * MIN_LEN).min(count), env, out)
        })
        .sum()
}

fn scalar_op(op: &str, m: &Model, d: &mut Data, xs: &[State], env: &Environment) -> f64 {
    let mut acc = 0.0;
    for s in xs {
        acc += match op {
            "fk" => m.fk_space(d, s.q()).unwrap().translation.x,
            "jacobian" => m.jacobian_space(d, s.q()).unwrap()[(0, 0)],
            "rnea" => m.rnea(d, s.q(), s.qd(), s.qdd(), env).unwrap()[0],
            "crba" => m.mass_matrix(d, s.q()).unwrap()[(0, 0)],
            _ => unreachable!(),
        };
    }
    acc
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
        let r = rows(&xs);
        let mut out = Out::default();
        g.bench_function(BenchmarkId::from_parameter("simd"), |b| {
            b.iter(|| black_box(simd(op.name(), poe_core::batch::simd(), m, black_box(&r), 0, BATCH, &env, &mut out)))
        });
        g.bench_function(BenchmarkId::from_parameter("simd_rayon2"), |b| {
            b.iter(|| pools[1].1.install(|| black_box(simd_parallel(op.name(), m, black_box(&r), &env))))
        });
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

/// ns per configuration of the scalar loop and of one batch call, one thread, from 51
/// interleaved whole-batch runs (medians): on the widest path this CPU has, and on a CPU with
/// AVX-512 also on the AVX2 path (`*_batch_with(Simd::Avx2, ..)`, what an AVX2-only CPU runs;
/// the scalar call keeps its AVX-512 sin/cos pass there, so that ratio is, if anything, low).
fn print_lanes() {
    let robot = sawyer();
    let m = &robot.model;
    let xs = states(m, BATCH, BATCH_SEED);
    let r = rows(&xs);
    let env = Environment::default();
    let mut d = Data::new(m);
    let mut out = Out::default();
    let detected = poe_core::batch::simd();
    let paths: &[Simd] = if detected == Simd::Avx512 { &[Simd::Avx512, Simd::Avx2] } else { &[detected] };
    for &path in paths {
        for op in ["fk", "jacobian", "rnea", "crba"] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for _ in 0..51 {
                let start = Instant::now();
                black_box(scalar_op(op, m, &mut d, black_box(&xs), &env));
                a.push(start.elapsed().as_secs_f64() * 1e9 / BATCH as f64);
                let start = Instant::now();
                black_box(simd(op, path, m, black_box(&r), 0, BATCH, &env, &mut out));
                b.push(start.elapsed().as_secs_f64() * 1e9 / BATCH as f64);
            }
            let (a, b) = (median(&mut a), median(&mut b));
            println!("lanes {op} {a:.1} {b:.1} {:.2} simd={path:?}", a / b);
        }
    }
    print_sincos(paths, &xs);
}

/// sin and cos of `x`'s lanes into `out` (s + c, every lane kept).
#[inline(always)]
fn sin_cos_sum(x: &[F8], out: &mut [F8]) {
    for (a, o) in x.iter().zip(out.iter_mut()) {
        let (s, c) = a.sin_cos();
        *o = s + c;
    }
}

/// [`sin_cos_sum`] compiled for AVX2 or AVX-512F, as the batch kernels are.
fn sin_cos_on(path: Simd, x: &[F8], out: &mut [F8]) {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        fn avx2(x: &[F8], out: &mut [F8]) {
            sin_cos_sum(x, out)
        }
        #[target_feature(enable = "avx512f")]
        fn avx512(x: &[F8], out: &mut [F8]) {
            sin_cos_sum(x, out)
        }
        // SAFETY: `path` is `Simd::Avx512` or `Simd::Avx2` only when the CPU has it
        // (print_lanes takes the detected path and, on an AVX-512 CPU, AVX2).
        match path {
            Simd::Avx512 => return unsafe { avx512(x, out) },
            Simd::Avx2 => return unsafe { avx2(x, out) },
            Simd::Baseline => {}
        }
    }
    let _ = path;
    sin_cos_sum(x, out)
}

/// `sincos <ns> simd=<path>`: the batch kernels' sin and cos of one configuration's n angles
/// alone (n/8 lane sets of the branch-free sin/cos, min of 51 runs over 10 000 configurations):
/// a floor under the batch FK on that path, since the scalar call computes its n angles in one
/// lane set too and so pays no more for them.
fn print_sincos(paths: &[Simd], xs: &[State]) {
    let n = xs[0].dof();
    let angles: Vec<f64> = xs.iter().flat_map(|s| s.q().iter().copied()).collect();
    let lanes: Vec<F8> = angles.chunks(LANES).map(|c| F8(std::array::from_fn(|l| c[l.min(c.len() - 1)]))).collect();
    let mut out = vec![F8::ZERO; lanes.len()];
    for &path in paths {
        let mut best = f64::INFINITY;
        for _ in 0..51 {
            let start = Instant::now();
            sin_cos_on(path, black_box(&lanes), &mut out);
            black_box(&out);
            best = best.min(start.elapsed().as_secs_f64() * 1e9 / xs.len() as f64);
        }
        println!("sincos {best:.1} simd={path:?} ({n} angles per configuration)");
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
        print_lanes();
    }
}
