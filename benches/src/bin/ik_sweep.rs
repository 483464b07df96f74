//! IK success rate and time per solve over seeded random reachable Sawyer poses.
//!
//! ```text
//! cargo run --release -p poe-benches --bin ik_sweep -- [--count N] [--seed S] [--frame space|body]
//!                                                      [--restarts R] [--dump FILE.json]
//! ```
//!
//! Targets: T_sd = FK(θ) for θ drawn uniformly within the Sawyer's joint limits (SplitMix64,
//! seed `--seed`, default [`IK_SEED`]). Each target is solved once from θ = 0 with
//! `IkOptions::default()` (ε_ω = ε_v = 1e-6, 100 iterations per attempt, 20 restarts), one
//! `Data` reused, each call timed on its own. A solve counts as a success when `ik` returns Ok,
//! the joints are within the limits, and an independent FK (`fk_body`, the body-form product)
//! of the returned joints is within the tolerances of the target. Prints `key value` lines:
//! `success_rate`, `mean_us`, `p50_us`, `p99_us`, `max_us`, `max_pose_error` (max over the
//! successes of max(position error / ε_v, rotation error / ε_ω), in units of the tolerance, and
//! the raw errors), mean iterations and attempts.
//!
//! `--dump FILE.json` also writes the model (Slist, M, limits), the joints and the targets for
//! `benches/ik_vs_mr.py`, which runs modern_robotics.IKinSpace on the same targets.

use poe_benches::{Rng, sawyer};
use poe_core::{Data, Pose, so3};
use poe_ik::ik::{IkFrame, IkOptions, ik};
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

/// Seed of the IK targets (shared with `benches/benches/ik.rs`).
const IK_SEED: u64 = 0x1C_7A26E7;

fn arg<T: std::str::FromStr>(args: &[String], name: &str, default: T) -> T {
    match args.iter().position(|a| a == name) {
        Some(i) => args.get(i + 1).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("bad value for {name}")),
        None => default,
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let k = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[k]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let count: usize = arg(&args, "--count", 10_000);
    let seed: u64 = arg(&args, "--seed", IK_SEED);
    let frame = match arg(&args, "--frame", "space".to_string()).as_str() {
        "space" => IkFrame::Space,
        "body" => IkFrame::Body,
        f => panic!("--frame must be space or body, got {f}"),
    };
    let restarts: usize = arg(&args, "--restarts", IkOptions::default().restarts);
    let dump: Option<String> = args.iter().position(|a| a == "--dump").map(|i| args[i + 1].clone());

    let model = sawyer().model;
    let n = model.dof();
    let mut data = Data::new(&model);
    let joints = Rng::new(seed).joints_within_limits(&model, count);
    let targets: Vec<Pose> = joints.iter().map(|q| model.fk_space(&mut data, q).unwrap()).collect();
    let d = IkOptions::default();
    let opts = IkOptions {
        frame,
        restarts,
        damping: arg(&args, "--damping", d.damping),
        max_step: arg(&args, "--max-step", d.max_step),
        max_iterations: arg(&args, "--max-iterations", d.max_iterations),
        ..d
    };
    let zero = vec![0.0; n];

    // Warm-up (caches, frequency).
    for t in targets.iter().take(200) {
        let _ = black_box(ik(&model, &mut data, black_box(t), &zero, &opts));
    }

    let mut times = Vec::with_capacity(count);
    let mut ok = 0usize;
    let (mut iters, mut attempts) = (0usize, 0usize);
    let (mut max_score, mut max_ev, mut max_ew) = (0.0f64, 0.0f64, 0.0f64);
    let mut failures = Vec::new();
    for (k, t) in targets.iter().enumerate() {
        let start = Instant::now();
        let r = black_box(ik(&model, &mut data, black_box(t), &zero, &opts));
        times.push(start.elapsed().as_secs_f64() * 1e6);
        let sol = match r {
            Ok(s) => s,
            Err(poe_ik::ik::IkError::NotConverged { best }) => best,
            Err(e) => panic!("target {k}: {e}"),
        };
        iters += sol.iterations;
        attempts += sol.attempts;
        let t_check = model.fk_body(&sol.joints).unwrap();
        let ev = (t_check.translation - t.translation).norm();
        let ew = so3::rotation_angle(&(t_check.rotation.transpose() * t.rotation));
        let within = model.within_limits(&sol.joints);
        let success = sol.converged && within && ev <= opts.eps_v && ew <= opts.eps_omega;
        if success {
            ok += 1;
            max_score = max_score.max((ev / opts.eps_v).max(ew / opts.eps_omega));
            max_ev = max_ev.max(ev);
            max_ew = max_ew.max(ew);
        } else {
            failures.push((k, sol.converged, within, ev, ew));
        }
    }
    let mean = times.iter().sum::<f64>() / count as f64;
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    println!("robot sawyer");
    println!("targets {count}");
    println!("frame {frame:?}");
    println!("restarts {restarts}");
    println!("success_rate {:.4}", ok as f64 / count as f64);
    println!("failures {}", count - ok);
    println!("mean_us {mean:.2}");
    println!("p50_us {:.2}", percentile(&sorted, 0.5));
    println!("p99_us {:.2}", percentile(&sorted, 0.99));
    println!("max_us {:.2}", sorted[count - 1]);
    println!("max_pose_error {max_score:.3} (in tolerances; position {max_ev:.2e} m, rotation {max_ew:.2e} rad)");
    println!("mean_iterations {:.2}", iters as f64 / count as f64);
    println!("mean_attempts {:.3}", attempts as f64 / count as f64);
    for (k, conv, within, ev, ew) in failures.iter().take(10) {
        println!(
            "failure target {k}: converged {conv} within_limits {within} position {ev:.3e} m rotation {ew:.3e} rad"
        );
    }

    if let Some(path) = dump {
        let mut s = String::new();
        let list = |s: &mut String, v: &[f64]| {
            s.push('[');
            for (i, x) in v.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                write!(s, "{x:e}").unwrap();
            }
            s.push(']');
        };
        s.push_str("{\n\"robot\": \"sawyer\",\n\"seed\": ");
        write!(s, "{seed},\n\"eps_omega\": {:e},\n\"eps_v\": {:e},\n\"slist\": [", opts.eps_omega, opts.eps_v).unwrap();
        for i in 0..n {
            if i > 0 {
                s.push(',');
            }
            list(&mut s, model.space_screw(i).as_slice());
        }
        s.push_str("],\n\"m\": ");
        let m = model.tool_home().to_homogeneous();
        let rows: Vec<f64> = (0..4).flat_map(|r| (0..4).map(move |c| m[(r, c)])).collect();
        list(&mut s, &rows);
        s.push_str(",\n\"lower\": ");
        list(&mut s, &model.joints().iter().map(|j| j.limits.lower).collect::<Vec<_>>());
        s.push_str(",\n\"upper\": ");
        list(&mut s, &model.joints().iter().map(|j| j.limits.upper).collect::<Vec<_>>());
        s.push_str(",\n\"poe_success_rate\": ");
        write!(s, "{:e},\n\"poe_mean_us\": {mean:e},\n\"joints\": [\n", ok as f64 / count as f64).unwrap();
        for (k, q) in joints.iter().enumerate() {
            if k > 0 {
                s.push_str(",\n");
            }
            list(&mut s, q);
        }
        s.push_str("\n],\n\"targets\": [\n");
        for (k, t) in targets.iter().enumerate() {
            if k > 0 {
                s.push_str(",\n");
            }
            let m = t.to_homogeneous();
            let rows: Vec<f64> = (0..4).flat_map(|r| (0..4).map(move |c| m[(r, c)])).collect();
            list(&mut s, &rows);
        }
        s.push_str("\n]\n}\n");
        std::fs::write(&path, s).unwrap_or_else(|e| panic!("cannot write {path}: {e}"));
        println!("wrote {path}");
    }
}
