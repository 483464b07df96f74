//! IK on real arms (issue #16, item 4): success rate and time per target over seeded random
//! reachable poses, per arm, the built-in Sawyer in the same run as the reference.
//!
//! ```text
//! cargo run --release -p poe-benches --bin ik_arms -- --robots DIR [--count N] [--seed S]
//!                                                     [--threads T] [--repeat R] [--only NAME,NAME]
//! ```
//!
//! `DIR` is example-robot-data's `robots/` directory (`benches/ik_arms.sh` finds it from the
//! installed pip package). For each arm: N joint vectors θ uniform within the limits (±π where a
//! bound is missing; SplitMix64, seed S and the arm's index) give the targets FK(θ); N more, drawn
//! the same way, are the seeds. Each target is solved with `IkOptions::default()` (ε_ω = ε_v =
//! 1e-6, 100 iterations per attempt, 20 restarts, limits on), one `Data` reused, each call timed
//! on its own on one thread; then the same N solves split over T threads (default 2), one `Data`
//! per thread, timed as a whole. R rounds (default 3) run over all arms in turn, and a target's
//! time (a batch's) is the least of its R, so that a preemption on a shared machine does not
//! count and every arm is timed in the same stretch of the run as the Sawyer. A solve succeeds
//! when `ik` returns Ok, the joints are within the limits, and an independent FK (`fk_body`, the
//! body-form product) of the returned joints is within the tolerances of the target (counted
//! on one more, untimed, solve of every target). One line per arm:
//!
//! `arm dof success_rate mean_us p50_us p99_us batch_us mean_iterations mean_attempts ratio`
//!
//! where `batch_us` is the wall time of the T-thread batch per target and `ratio` the arm's
//! `mean_us` over the Sawyer's.

use poe_benches::{Rng, sawyer};
use poe_core::{Data, Model, Pose, so3};
use poe_ik::ik::{IkOptions, ik};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Seed of the targets and seeds (the arm's index is added).
const SEED: u64 = 0x1C_A2A5;

/// The arms (benches/arms.tsv, shared with ik_vs_rtb.py and pinocchio_arms.sh): name, URDF
/// under robots/, base link, tip link, one tab-separated line each; `#` lines are comments.
const ARMS_TSV: &str = include_str!("../../arms.tsv");

fn arms() -> Vec<(&'static str, &'static str, &'static str, &'static str)> {
    ARMS_TSV
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert_eq!(f.len(), 4, "benches/arms.tsv: expected 4 tab-separated fields in {l:?}");
            (f[0], f[1], f[2], f[3])
        })
        .collect()
}

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .map(|i| args.get(i + 1).unwrap_or_else(|| panic!("{name} needs a value")).clone())
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() as f64 - 1.0) * p).round() as usize]
}

/// One arm: its model, targets, seeds and the least time per target seen so far.
struct Case {
    name: String,
    model: Model,
    targets: Vec<Pose>,
    seeds: Vec<Vec<f64>>,
    times: Vec<f64>,
    batch_us: f64,
}

impl Case {
    fn new(name: &str, model: Model, count: usize, seed: u64) -> Case {
        let mut rng = Rng::new(seed);
        let mut data = Data::new(&model);
        let targets: Vec<Pose> =
            rng.joints_within_limits(&model, count).iter().map(|q| model.fk_space(&mut data, q).unwrap()).collect();
        let seeds = rng.joints_within_limits(&model, count);
        Case { name: name.into(), model, targets, seeds, times: vec![f64::INFINITY; count], batch_us: f64::INFINITY }
    }

    /// One round: every target timed on its own on this thread, then the batch on `threads`.
    fn round(&mut self, opts: &IkOptions, threads: usize) {
        let model = &self.model;
        let mut data = Data::new(model);
        for (t, s) in self.targets.iter().zip(&self.seeds).take(200) {
            let _ = black_box(ik(model, &mut data, black_box(t), s, opts));
        }
        for (k, (t, s)) in self.targets.iter().zip(&self.seeds).enumerate() {
            let start = Instant::now();
            let _ = black_box(ik(model, &mut data, black_box(t), s, opts));
            self.times[k] = self.times[k].min(start.elapsed().as_secs_f64() * 1e6);
        }
        let chunk = self.targets.len().div_ceil(threads);
        let start = Instant::now();
        std::thread::scope(|scope| {
            for (ts, ss) in self.targets.chunks(chunk).zip(self.seeds.chunks(chunk)) {
                scope.spawn(move || {
                    let mut data = Data::new(model);
                    for (t, s) in ts.iter().zip(ss) {
                        let _ = black_box(ik(model, &mut data, black_box(t), s, opts));
                    }
                });
            }
        });
        self.batch_us = self.batch_us.min(start.elapsed().as_secs_f64() * 1e6 / self.targets.len() as f64);
    }

    /// Success rate, mean iterations and attempts (one more, untimed, solve of every target).
    fn check(&self, opts: &IkOptions) -> (f64, f64, f64) {
        let model = &self.model;
        let mut data = Data::new(model);
        let (mut ok, mut iterations, mut attempts) = (0usize, 0usize, 0usize);
        for (t, s) in self.targets.iter().zip(&self.seeds) {
            let sol = match ik(model, &mut data, t, s, opts) {
                Ok(s) => s,
                Err(poe_ik::ik::IkError::NotConverged { best }) => best,
                Err(e) => panic!("{}: {e}", self.name),
            };
            iterations += sol.iterations;
            attempts += sol.attempts;
            let c = model.fk_body(&sol.joints).unwrap();
            let ev = (c.translation - t.translation).norm();
            let ew = so3::rotation_angle(&(c.rotation.transpose() * t.rotation));
            if sol.converged && model.within_limits(&sol.joints) && ev <= opts.eps_v && ew <= opts.eps_omega {
                ok += 1;
            }
        }
        let n = self.targets.len() as f64;
        (ok as f64 / n, iterations as f64 / n, attempts as f64 / n)
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let robots =
        PathBuf::from(arg(&args, "--robots").expect("--robots DIR (example-robot-data's robots/) is required"));
    let count: usize = arg(&args, "--count").map_or(10_000, |v| v.parse().expect("--count"));
    let seed: u64 = arg(&args, "--seed").map_or(SEED, |v| v.parse().expect("--seed"));
    let threads: usize = arg(&args, "--threads").map_or(2, |v| v.parse().expect("--threads"));
    let repeat: usize = arg(&args, "--repeat").map_or(3, |v| v.parse().expect("--repeat"));
    let only: Option<Vec<String>> = arg(&args, "--only").map(|v| v.split(',').map(str::to_string).collect());
    let wanted = |name: &str| only.as_ref().is_none_or(|o| o.iter().any(|x| x == name));

    let mut cases = vec![Case::new("sawyer", sawyer().model, count, seed)];
    for (k, (name, urdf, base, tip)) in arms().into_iter().enumerate() {
        if wanted(name) {
            let path: &Path = &robots.join(urdf);
            let robot = poe_io::robot::load_urdf_file(path, Some(base), Some(tip))
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            cases.push(Case::new(name, robot.model, count, seed.wrapping_add(1 + k as u64)));
        }
    }
    let opts = IkOptions::default();
    // Rounds over all arms, so that each arm's least time comes from the same stretch of the run
    // as the Sawyer's (the machine may be shared).
    for _ in 0..repeat {
        for c in &mut cases {
            c.round(&opts, threads);
        }
    }
    println!("targets {count} seed {seed} threads {threads} rounds {repeat}");
    println!(
        "{:20} {:>3} {:>8} {:>8} {:>8} {:>8} {:>8} {:>6} {:>6} {:>6}",
        "arm", "dof", "success", "mean_us", "p50_us", "p99_us", "batch_us", "iter", "att", "ratio"
    );
    let mean = |c: &Case| c.times.iter().sum::<f64>() / c.times.len() as f64;
    let reference = mean(&cases[0]);
    for c in &cases {
        let (success, iterations, attempts) = c.check(&opts);
        let mut sorted = c.times.clone();
        sorted.sort_by(f64::total_cmp);
        println!(
            "{:20} {:>3} {:>8.4} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>6.2} {:>6.3} {:>6.2}",
            c.name,
            c.model.dof(),
            success,
            mean(c),
            percentile(&sorted, 0.5),
            percentile(&sorted, 0.99),
            c.batch_us,
            iterations,
            attempts,
            mean(c) / reference
        );
    }
}
