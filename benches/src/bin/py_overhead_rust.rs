//! The Rust side of `benches/python_overhead.py`: the wheel's single calls (`Robot.fk_space(q)`,
//! `jacobian_space`, `jacobian_body`, `rnea`, `mass_matrix`) as plain library calls on the
//! built-in Sawyer, on the same inputs the Python script times, so that the difference is the
//! wheel's per-call overhead (argument parsing, dtype and shape checks, output allocation).
//!
//! ```text
//! py_overhead_rust INPUTS REPEAT    INPUTS: one line per sample, 21 numbers (θ, θ̇, θ̈ of 7
//!                                   joints); prints `<op> <ns per call>` (best of REPEAT runs,
//!                                   each run cycling 64 times through the inputs)
//! ```
//!
//! Each timed call uses the `Data` the wheel's `Robot` keeps and `black_box`es its result; the
//! Jacobian and the mass matrix are read in full (the wheel copies them into the NumPy output),
//! so the Rust figure is the work the wheel cannot avoid. `model_build` is what it costs to build
//! and validate the Sawyer's `Model` and its `Data` from joints, links and tool pose, the work
//! `poe_py.mr`'s model cache saves on every call after the first.

use poe_core::{Data, Environment, Model, robots};
use std::hint::black_box;
use std::time::Instant;

const CYCLES: usize = 64;

fn best_ns(repeat: usize, calls: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..repeat {
        let t0 = Instant::now();
        for i in 0..calls {
            f(i);
        }
        best = best.min(t0.elapsed().as_nanos() as f64 / calls as f64);
    }
    best
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(path), Some(repeat)) = (args.get(1), args.get(2).and_then(|r| r.parse::<usize>().ok())) else {
        eprintln!("usage: py_overhead_rust INPUTS REPEAT");
        std::process::exit(2);
    };
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|x| x.parse().expect("a number")).collect())
        .collect();
    let model = robots::sawyer();
    let n = model.dof();
    assert!(!rows.is_empty() && rows.iter().all(|r| r.len() == 3 * n), "each line needs {} numbers", 3 * n);
    let q: Vec<&[f64]> = rows.iter().map(|r| &r[..n]).collect();
    let qd: Vec<&[f64]> = rows.iter().map(|r| &r[n..2 * n]).collect();
    let qdd: Vec<&[f64]> = rows.iter().map(|r| &r[2 * n..]).collect();
    let k = rows.len();
    let calls = CYCLES * k;
    let mut d = Data::new(&model);
    let env = Environment::default();

    let fk = best_ns(repeat, calls, |i| {
        black_box(model.fk_space(&mut d, black_box(q[i % k])).unwrap());
    });
    println!("fk_space {fk:.1}");
    let js = best_ns(repeat, calls, |i| {
        let j = model.jacobian_space(&mut d, black_box(q[i % k])).unwrap();
        black_box(j[(5, n - 1)]);
    });
    println!("jacobian_space {js:.1}");
    let jb = best_ns(repeat, calls, |i| {
        let j = model.jacobian_body(&mut d, black_box(q[i % k])).unwrap();
        black_box(j[(5, n - 1)]);
    });
    println!("jacobian_body {jb:.1}");
    let rnea = best_ns(repeat, calls, |i| {
        let x = i % k;
        black_box(model.rnea(&mut d, black_box(q[x]), qd[x], qdd[x], &env).unwrap()[n - 1]);
    });
    println!("rnea {rnea:.1}");
    let mm = best_ns(repeat, calls, |i| {
        let m = model.mass_matrix(&mut d, black_box(q[i % k])).unwrap();
        black_box(m[(n - 1, n - 1)]);
    });
    println!("mass_matrix {mm:.1}");
    let (joints, links, tool) = (model.joints().to_vec(), model.links().to_vec(), *model.tool_home());
    let build = best_ns(repeat, 2000, |_| {
        let m = Model::new(black_box(&joints), &links, tool).unwrap();
        black_box(Data::new(black_box(&m)));
    });
    println!("model_build {build:.1}");
}
