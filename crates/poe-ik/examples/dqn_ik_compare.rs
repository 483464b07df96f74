//! DQN-IK (ch. 6) measured against the issue's targets and a Newton–Raphson baseline, on the
//! 100-waypoint Bézier demo path (the Sawyer, `assets/paths/bezier_demo.toml`, resampled to 101
//! waypoints: waypoint 0 is the start posture). Prints Markdown tables:
//!
//! 1. the practical setting ([`DqnIkOptions::default`]) over `--seeds` seeds (default 5): compute
//!    time, largest tool position error (recomputed here by FK from the returned joints), actions,
//!    gradient steps, greedy actions and the share of them that lowered the fitness;
//! 2. an ablation in which the network never acts (ε fixed at 1, so every action is the
//!    look-ahead's or a uniform draw), to show what the network itself contributes;
//! 3. Newton–Raphson IK along the same waypoints (`poe_ik::ik::tracking::track`, as `poe plan` does);
//! 4. how far the seeds' joint trajectories are apart (max |Δθ|) while all meet the tolerance;
//! 5. the faithful setting ([`DqnIkOptions::faithful`], Table 6.1) under a wall-clock budget
//!    (`--faithful-budget-s`, default 600; 0 skips it): how many waypoints it solved, the time per
//!    solved waypoint and two extrapolations of the full path's time, marked as such.
//!
//! ```text
//! cargo run --release -p poe-ik --example dqn_ik_compare [-- --seeds 5] [--faithful-budget-s 600]
//!     [--faithful-seed 0] [--nr-repeats 50]
//! ```
//!
//! The faithful run happens last, on its own thread; when the budget runs out the example prints
//! what was solved and exits (the planner has no cancellation, so its thread is ended with the
//! process).

use poe_core::robots::sawyer;
use poe_core::se3::{Pose, log6};
use poe_core::{Data, Model};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::learn::Epsilon;
use poe_ik::path::cartesian::TaskSample;
use poe_ik::planners::dqn_ik;
use poe_ik::planners::dqn_ik::DqnIkError;
use poe_ik::planners::dqn_ik::DqnIkOptions;
use poe_ik::planners::dqn_ik::DqnIkPlan;
use poe_ik::planners::dqn_ik::Progress;
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

const GOAL_POSITION_M: f64 = 0.005;

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn max(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

/// Largest tool position error [m] and largest Eq. 6.8 fitness of joints `q` (row-major, 7 per
/// waypoint) against `samples`, recomputed by FK.
fn errors(model: &Model, q: &[f64], samples: &[TaskSample]) -> (f64, f64) {
    let n = model.dof();
    let mut data = Data::new(model);
    let (mut pe, mut fit) = (0.0f64, 0.0f64);
    for (k, s) in samples.iter().enumerate() {
        let t: Pose = model.fk_space(&mut data, &q[k * n..(k + 1) * n]).expect("joint vector");
        pe = pe.max((t.translation - s.pose.translation).norm());
        fit = fit.max(log6(&t.inv_mul(&s.pose)).norm());
    }
    (pe, fit)
}

/// max |θ_a − θ_b| over the waypoints, overall and per joint.
fn joint_gap(a: &[f64], b: &[f64], n: usize) -> (f64, Vec<f64>) {
    let mut per = vec![0.0f64; n];
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        per[i % n] = per[i % n].max((x - y).abs());
    }
    (max(&per), per)
}

struct Run {
    seed: u64,
    plan: DqnIkPlan,
    pos_err: f64,
    fitness: f64,
}

fn run_dqn(model: &Model, samples: &[TaskSample], start: &[f64], opts: &DqnIkOptions) -> Result<Run, DqnIkError> {
    let plan = dqn_ik::plan(model, samples, start, opts, None)?;
    let (pos_err, fitness) = errors(model, &plan.trajectory.q, samples);
    Ok(Run { seed: opts.seed, plan, pos_err, fitness })
}

fn print_runs(title: &str, runs: &[Run]) {
    println!("\n{title}\n");
    println!(
        "| seed | time [s] | max tool error [mm] | max fitness (Eq. 6.8) | actions | gradient steps | greedy actions | greedy that lowered f | greedy = look-ahead best | final ε |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in runs {
        let p = &r.plan.report;
        let share = if p.greedy_steps > 0 {
            format!("{} ({:.0} %)", p.greedy_improved, 100.0 * p.greedy_improved as f64 / p.greedy_steps as f64)
        } else {
            "–".into()
        };
        println!(
            "| {} | {:.3} | {:.2} | {:.5} | {} | {} | {} | {} | {} | {:.3} |",
            r.seed,
            p.compute_time_s,
            r.pos_err * 1e3,
            r.fitness,
            p.steps,
            p.train_steps,
            p.greedy_steps,
            share,
            p.greedy_agreed,
            p.final_epsilon
        );
    }
}

/// One summary row: (time mean, time max, worst error, mean actions, mean gradient steps, greedy
/// actions summed, greedy that lowered f summed).
fn summary_row(name: &str, runs: &[Run]) -> String {
    let times: Vec<f64> = runs.iter().map(|r| r.plan.report.compute_time_s).collect();
    let worst = max(&runs.iter().map(|r| r.pos_err).collect::<Vec<_>>());
    let actions = mean(&runs.iter().map(|r| r.plan.report.steps as f64).collect::<Vec<_>>());
    let grads = mean(&runs.iter().map(|r| r.plan.report.train_steps as f64).collect::<Vec<_>>());
    let greedy: u64 = runs.iter().map(|r| r.plan.report.greedy_steps).sum();
    let improved: u64 = runs.iter().map(|r| r.plan.report.greedy_improved).sum();
    let share = if greedy > 0 { format!("{:.0} %", 100.0 * improved as f64 / greedy as f64) } else { "–".into() };
    format!(
        "| {name} | 100 / 100 ({} seeds) | {:.2} s / {:.2} s | {:.2} mm | {:.0} | {:.0} | {:.1} | {share} |",
        runs.len(),
        mean(&times),
        max(&times),
        worst * 1e3,
        actions,
        grads,
        greedy as f64 / runs.len() as f64,
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let seeds: u64 = arg("--seeds").map(|s| s.parse().expect("--seeds N")).unwrap_or(5);
    let budget_s: f64 = arg("--faithful-budget-s").map(|s| s.parse().expect("--faithful-budget-s S")).unwrap_or(600.0);
    let faithful_seed: u64 = arg("--faithful-seed").map(|s| s.parse().expect("--faithful-seed N")).unwrap_or(0);
    let nr_repeats: usize = arg("--nr-repeats").map(|s| s.parse().expect("--nr-repeats N")).unwrap_or(50);

    let model = sawyer();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");
    let task = poe_io::task::read(std::path::Path::new(path), &model).expect("demo path");
    let times: Vec<f64> = (0..=100).map(|k| task.trajectory.duration * k as f64 / 100.0).collect();
    let samples = task.trajectory.sample_times(&times);
    let start = task.start_joints.clone();
    let travel: Vec<f64> = std::iter::once(0.0)
        .chain(samples.windows(2).map(|w| (w[1].pose.translation - w[0].pose.translation).norm()))
        .collect();
    let total_travel: f64 = travel.iter().sum();
    println!(
        "DQN-IK on assets/paths/bezier_demo.toml: {} waypoints after the start, tool path {:.1} mm (largest step between waypoints {:.2} mm), orientation fixed; load average at start {}",
        samples.len() - 1,
        total_travel * 1e3,
        max(&travel) * 1e3,
        loadavg()
    );

    // 1. Practical setting over the seeds.
    let practical: Vec<Run> = (0..seeds)
        .map(|seed| {
            run_dqn(&model, &samples, &start, &DqnIkOptions { seed, ..DqnIkOptions::default() })
                .unwrap_or_else(|e| panic!("practical DQN-IK, seed {seed}: {e}"))
        })
        .collect();
    print_runs("### Practical setting (`DqnIkOptions::default()`), per seed", &practical);

    // 2. Ablation: the network never acts.
    let mut no_net = DqnIkOptions::default();
    no_net.dqn.epsilon = Epsilon { start: 1.0, min: 1.0, decay: 0.0 };
    let ablation: Vec<Run> = (0..seeds)
        .map(|seed| {
            run_dqn(&model, &samples, &start, &DqnIkOptions { seed, ..no_net.clone() })
                .unwrap_or_else(|e| panic!("ablation, seed {seed}: {e}"))
        })
        .collect();
    print_runs("### Ablation: ε fixed at 1 (the network is trained but never chooses an action), per seed", &ablation);

    // 3. Newton–Raphson along the same waypoints.
    let nr_opts = TrackingOptions::default();
    let mut nr_times = Vec::with_capacity(nr_repeats);
    let mut nr = None;
    for _ in 0..nr_repeats.max(1) {
        let clock = Instant::now();
        let out = track(&model, &task.trajectory, &times, &start, &nr_opts).expect("NR tracking of the demo path");
        nr_times.push(clock.elapsed().as_secs_f64());
        nr = Some(out);
    }
    nr_times.sort_by(f64::total_cmp);
    let (nr_traj, nr_samples) = nr.expect("at least one run");
    let (nr_err, nr_fit) = errors(&model, &nr_traj.q, &nr_samples);
    let nr_median = nr_times[nr_times.len() / 2];

    // 4. Distinct solutions.
    println!("\n### Joint trajectories of different seeds (practical setting)\n");
    println!("| pair | max \\|Δθ\\| [rad] | per joint [rad] | both ≤ 5 mm |");
    println!("|---|---:|---|---|");
    let mut widest = (0.0, 0, 0);
    for i in 0..practical.len() {
        for j in i + 1..practical.len() {
            let (g, per) = joint_gap(&practical[i].plan.trajectory.q, &practical[j].plan.trajectory.q, 7);
            if g > widest.0 {
                widest = (g, i, j);
            }
            if i == 0 {
                let per: Vec<String> = per.iter().map(|x| format!("{x:.3}")).collect();
                let ok = practical[i].pos_err <= GOAL_POSITION_M && practical[j].pos_err <= GOAL_POSITION_M;
                println!(
                    "| seed {} vs {} | {g:.4} | {} | {} |",
                    practical[i].seed,
                    practical[j].seed,
                    per.join(", "),
                    if ok { "yes" } else { "no" }
                );
            }
        }
    }
    if practical.len() > 1 {
        println!(
            "\nWidest pair: seeds {} and {}, max |Δθ| = {:.4} rad ({:.2}°).",
            practical[widest.1].seed,
            practical[widest.2].seed,
            widest.0,
            widest.0.to_degrees()
        );
    }
    if let Some(r) = practical.first() {
        let (g, _) = joint_gap(&r.plan.trajectory.q, &nr_traj.q, 7);
        println!(
            "Seed {} vs Newton–Raphson: max |Δθ| = {g:.4} rad (NR's own branch, warm-started the same way).",
            r.seed
        );
    }

    // 5. Faithful setting under a budget.
    let mut faithful_row = String::from(
        "| DQN-IK faithful (`DqnIkOptions::faithful()`) | skipped (`--faithful-budget-s 0`) | | | | | | |",
    );
    if budget_s > 0.0 {
        println!("\n### Faithful setting (Table 6.1), seed {faithful_seed}, budget {budget_s:.0} s\n");
        let log: Arc<Mutex<Vec<(Progress, f64)>>> = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = mpsc::channel();
        let clock = Instant::now();
        {
            let (model, samples, start, log) = (model.clone(), samples.clone(), start.clone(), Arc::clone(&log));
            std::thread::spawn(move || {
                let opts = DqnIkOptions { seed: faithful_seed, ..DqnIkOptions::faithful() };
                let clock = Instant::now();
                let mut cb = |p: Progress| log.lock().expect("log").push((p, clock.elapsed().as_secs_f64()));
                let out = dqn_ik::plan(&model, &samples, &start, &opts, Some(&mut cb));
                let _ = tx.send(out);
            });
        }
        let outcome = rx.recv_timeout(Duration::from_secs_f64(budget_s));
        let elapsed = clock.elapsed().as_secs_f64();
        let log = log.lock().expect("log").clone();
        let solved = log.len();
        let last_t = log.last().map(|x| x.1).unwrap_or(0.0);
        let actions: usize = log.iter().map(|x| x.0.steps).sum();
        let eps = log.last().map(|x| x.0.epsilon).unwrap_or(1.0);
        let max_fit = log.iter().map(|x| x.0.fitness).fold(0.0, f64::max);
        let solved_travel: f64 = travel[1..=solved].iter().sum();
        let busy: Vec<&(Progress, f64)> = log.iter().filter(|x| x.0.steps > 0).collect();
        println!(
            "| waypoint | tool travel from the previous waypoint [mm] | actions | fitness | ε | time since start [s] |"
        );
        println!("|---:|---:|---:|---:|---:|---:|");
        for (p, t) in &log {
            if p.steps > 0 || p.waypoint <= 3 || p.waypoint == solved {
                println!(
                    "| {} | {:.2} | {} | {:.5} | {:.3} | {t:.1} |",
                    p.waypoint,
                    travel[p.waypoint] * 1e3,
                    p.steps,
                    p.fitness,
                    p.epsilon
                );
            }
        }
        let status = match &outcome {
            Ok(Ok(_)) => "finished the whole path".to_string(),
            Ok(Err(e)) => format!("stopped: {e}"),
            Err(_) => format!("budget of {budget_s:.0} s ran out while waypoint {} was unsolved", solved + 1),
        };
        println!(
            "\nFaithful: {status}. Solved {solved} of 100 waypoints ({} needed actions, {actions} actions in all; a gradient step per action once 64 transitions are stored) in {last_t:.1} s, tool travel {:.1} of {:.1} mm; ε {eps:.3}.",
            busy.len(),
            solved_travel * 1e3,
            total_travel * 1e3
        );
        let (solved_cell, time_cell, extra_cell) = match &outcome {
            Ok(Ok(p)) => {
                let (pe, _) = errors(&model, &p.trajectory.q, &samples);
                (
                    "100 / 100".to_string(),
                    format!("{:.1} s (measured)", p.report.compute_time_s),
                    format!(
                        "{:.2} mm | {} | {} | {} | {} |",
                        pe * 1e3,
                        p.report.steps,
                        p.report.train_steps,
                        p.report.greedy_steps,
                        p.report.greedy_improved
                    ),
                )
            }
            _ => {
                // Rates over the whole elapsed time, so the time already spent on the unsolved
                // waypoint counts too; the prefix is the slow start of the quintic time scaling.
                let per_wp = if solved > 0 { elapsed / solved as f64 } else { f64::INFINITY };
                let per_mm = if solved_travel > 0.0 { elapsed / (solved_travel * 1e3) } else { f64::INFINITY };
                let ex_wp = per_wp * 100.0;
                let ex_mm = per_mm * total_travel * 1e3;
                println!(
                    "Waypoint {} had taken {:.1} s without reaching the goal when the run stopped ({:.1} ms per action over the solved ones: ≈ {:.0} actions there).",
                    solved + 1,
                    elapsed - last_t,
                    1e3 * last_t / actions.max(1) as f64,
                    (elapsed - last_t) / (last_t / actions.max(1) as f64)
                );
                println!(
                    "Over the {elapsed:.0} s run: {per_wp:.2} s per solved waypoint → **extrapolated** full path {ex_wp:.0} s ({:.1} h); {per_mm:.2} s per mm of tool travel → **extrapolated** {ex_mm:.0} s ({:.1} h). Extrapolations, not measurements; the second weights the waypoints by how far the tool moves.",
                    ex_wp / 3600.0,
                    ex_mm / 3600.0
                );
                (
                    format!("{solved} / 100 in {elapsed:.0} s"),
                    format!(
                        "{per_wp:.1} s per solved waypoint; **extrapolated** {ex_wp:.0} s by waypoints, {ex_mm:.0} s by tool travel"
                    ),
                    format!(
                        "fitness ≤ {max_fit:.5} on the solved ones | {actions} (solved waypoints) | ≈ {} | – | – |",
                        actions.saturating_sub(63)
                    ),
                )
            }
        };
        faithful_row = format!(
            "| DQN-IK faithful (`DqnIkOptions::faithful()`, seed {faithful_seed}) | {solved_cell} | {time_cell} | {extra_cell}"
        );
    }

    // Summary.
    println!("\n### Summary (100-waypoint Bézier demo path, targets: ≤ 5 mm in ≤ 60 s)\n");
    println!(
        "| method | waypoints solved | time, mean / max | max tool error | actions (mean) | gradient steps (mean) | greedy actions (mean) | greedy that lowered f |"
    );
    println!("|---|---|---|---|---:|---:|---:|---:|");
    println!("{}", summary_row("DQN-IK practical (`DqnIkOptions::default()`)", &practical));
    println!("{}", summary_row("ablation: network never acts (ε = 1)", &ablation));
    println!(
        "| Newton–Raphson (`tracking::track`, default options; median of {} runs) | 100 / 100 | {:.3} ms / {:.3} ms | {:.2e} mm (fitness {:.1e}) | – | – | – | – |",
        nr_times.len(),
        nr_median * 1e3,
        max(&nr_times) * 1e3,
        nr_err * 1e3,
        nr_fit
    );
    println!("{faithful_row}");
    println!("\nLoad average at the end: {}", loadavg());
    // The faithful planner may still be running on its thread; it has no cancellation.
    std::process::exit(0);
}
