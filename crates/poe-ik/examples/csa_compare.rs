//! Table 4.2 on this machine: the CSA solvers of ch. 4 (PSO, Q-learning, DQN) on four reachable
//! Sawyer Bézier paths × 5 seeds, with each fit's optimality gap against the reference optimum
//! (dense grid + Levenberg–Marquardt) and the Eq. 4.11 guess as a baseline.
//!
//! ```text
//! cargo run --release -p poe-ik --example csa_compare
//! ```
//!
//! T_start is the Sawyer tool pose at the demo path's start joints (θ = (0, −0.3, 0, 0.6, 0,
//! −0.3, 0) rad); every path starts there. Path 1 is `assets/paths/bezier_demo.toml`, a cubic
//! like the thesis's Fig. 4.1 (whose control points are not printed). Each path is checked
//! reachable by Newton–Raphson tracking (position only), and the PSO fit's CSA trajectory (full
//! pose, 10 s, quintic) is tracked too, as `poe plan --method csa` would. E is in metres over
//! n = 100 samples (E/10 is the RMS distance).

use poe_core::{Data, Model, robots::sawyer};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::bezier::Bezier;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::cartesian::OrientationLaw;
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;
use poe_ik::planners::csa::*;

const START_JOINTS: [f64; 7] = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];
const TRIALS: u64 = 5;
const DURATION: f64 = 10.0;

struct Column {
    name: &'static str,
    solver: CsaSolver,
    options: CsaOptions,
}

#[derive(Default, Clone)]
struct Stats {
    fitness: Vec<f64>,
    gap: Vec<f64>,
    time: Vec<f64>,
    iterations: Vec<f64>,
    converged: usize,
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn max(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Largest tool position error [m] of a tracked trajectory, or the tracking error.
fn track_error(model: &Model, traj: &CartesianTrajectory) -> Result<f64, String> {
    let times = sample_times(DURATION, 0.05).unwrap();
    let (joints, samples) =
        track(model, traj, &times, &START_JOINTS, &TrackingOptions::default()).map_err(|e| e.to_string())?;
    let mut data = Data::new(model);
    let mut worst: f64 = 0.0;
    for (k, s) in samples.iter().enumerate() {
        let t = model.fk_space(&mut data, joints.q(k)).unwrap();
        worst = worst.max((t.translation - s.pose.translation).norm());
    }
    Ok(worst)
}

fn main() {
    let model = sawyer();
    let mut data = Data::new(&model);
    let t_start = model.fk_space(&mut data, &START_JOINTS).unwrap();
    let p0 = t_start.translation;
    let p0 = [p0.x, p0.y, p0.z];
    let paths: Vec<(&str, Vec<[f64; 3]>)> = vec![
        ("1 demo (bezier_demo.toml)", vec![p0, [0.85, 0.30, 0.45], [0.70, 0.25, 0.60], [0.60, 0.10, 0.55]]),
        ("2 sweep to −y", vec![p0, [0.95, -0.05, 0.45], [0.80, -0.30, 0.50], [0.65, -0.35, 0.30]]),
        ("3 low arc", vec![p0, [0.85, 0.35, 0.15], [0.65, 0.45, 0.10], [0.50, 0.40, 0.30]]),
        (
            "4 S-curve, order 5",
            vec![
                p0,
                [0.85, 0.35, 0.35],
                [0.75, 0.35, 0.60],
                [0.65, -0.10, 0.60],
                [0.55, -0.20, 0.40],
                [0.60, -0.05, 0.30],
            ],
        ),
    ];

    let mut q_guess = CsaOptions::default();
    q_guess.q_learning.run.start = CsaStart::DirectionGuess;
    let mut dqn_fast = CsaOptions::default();
    dqn_fast.dqn.agent.learning_rate = 0.7;
    let mut practical = CsaOptions::default();
    practical.dqn.normalize_state = true;
    practical.dqn.agent.learning_rate = 1e-3;
    let columns = [
        Column { name: "PSO", solver: CsaSolver::Pso, options: CsaOptions::default() },
        Column { name: "Q-learning", solver: CsaSolver::QLearning, options: CsaOptions::default() },
        Column { name: "Q from Eq. 4.11", solver: CsaSolver::QLearning, options: q_guess },
        Column { name: "DQN", solver: CsaSolver::Dqn, options: CsaOptions::default() },
        Column { name: "DQN lr 0.7", solver: CsaSolver::Dqn, options: dqn_fast },
        Column { name: "DQN θ/π lr 1e-3", solver: CsaSolver::Dqn, options: practical },
    ];
    let mut totals = vec![Stats::default(); columns.len()];
    let mut guess_gaps = Vec::new();
    let mut guess_e = Vec::new();
    let mut ref_e = Vec::new();
    let mut ref_time = Vec::new();

    println!("# CSA fits (ch. 4): {} paths × {TRIALS} seeds per solver\n", paths.len());
    println!("T_start = Sawyer tool pose at θ = {START_JOINTS:?} rad; n = 100 quintic samples; E [m].\n");
    println!(
        "| Path | Bézier IK err [m] | E_ref | E_4.11 (gap) | {} | CSA IK err [m] |",
        columns.iter().map(|c| format!("{} E (max gap)", c.name)).collect::<Vec<_>>().join(" | ")
    );
    println!("|---|---|---|---|{}---|", "---|".repeat(columns.len()));
    for (name, pts) in &paths {
        let path = Bezier::from_points3(pts).unwrap();
        let bez_traj = CartesianTrajectory {
            path: PathLaw::Bezier(path.clone()),
            orientation: OrientationLaw::Free(t_start.rotation),
            duration: DURATION,
            scaling: TimeScaling::Quintic,
        };
        let bez_ik = track_error(&model, &bez_traj);
        let problem = CsaProblem::new(t_start, path).unwrap();
        let reference = reference_optimum(&problem, &ReferenceOptions::default()).unwrap();
        ref_e.push(reference.fitness);
        ref_time.push(reference.compute_time_s);
        let guess = problem.direction_guess();
        guess_e.push(guess.fitness);
        guess_gaps.push(guess.fitness - reference.fitness);
        let mut cells = Vec::new();
        let mut pso_fit = None;
        for (c, column) in columns.iter().enumerate() {
            let mut s = Stats::default();
            for seed in 0..TRIALS {
                let f = fit(&problem, column.solver, &column.options, seed).unwrap();
                s.fitness.push(f.fitness);
                s.gap.push(f.gap(&reference));
                s.time.push(f.compute_time_s);
                s.iterations.push(f.iterations as f64);
                s.converged += f.converged as usize;
                if c == 0 && seed == 0 {
                    pso_fit = Some(f);
                }
            }
            cells.push(format!("{:.5} ({:.1e})", mean(&s.fitness), max(&s.gap)));
            let t = &mut totals[c];
            t.fitness.extend(&s.fitness);
            t.gap.extend(&s.gap);
            t.time.extend(&s.time);
            t.iterations.extend(&s.iterations);
            t.converged += s.converged;
        }
        let csa_traj = pso_fit.unwrap().trajectory(&problem, DURATION, TimeScaling::Quintic).unwrap();
        let csa_ik = track_error(&model, &csa_traj);
        let show = |r: Result<f64, String>| match r {
            Ok(e) => format!("{e:.1e}"),
            Err(e) => format!("fails: {e}"),
        };
        println!(
            "| {name} | {} | {:.5} | {:.5} ({:.1e}) | {} | {} |",
            show(bez_ik),
            reference.fitness,
            guess.fitness,
            guess.fitness - reference.fitness,
            cells.join(" | "),
            show(csa_ik)
        );
    }

    let runs = paths.len() as u64 * TRIALS;
    println!("\n## Table 4.2 on this machine (means over {} paths × {TRIALS} trials)\n", paths.len());
    println!("| Property | {} | Eq. 4.11 guess | Reference |", columns.map(|c| c.name).join(" | "));
    println!("|---|{}---|---|", "---|".repeat(totals.len()));
    let row = |label: &str, f: &dyn Fn(&Stats) -> String, guess: String, reference: String| {
        println!("| {label} | {} | {guess} | {reference} |", totals.iter().map(f).collect::<Vec<_>>().join(" | "));
    };
    row(
        "Avg fitness E [m]",
        &|s| format!("{:.5}", mean(&s.fitness)),
        format!("{:.5}", mean(&guess_e)),
        format!("{:.5}", mean(&ref_e)),
    );
    row(
        "Avg gap E − E_ref [m]",
        &|s| format!("{:.1e}", mean(&s.gap)),
        format!("{:.1e}", mean(&guess_gaps)),
        "0".into(),
    );
    row("Max gap [m]", &|s| format!("{:.1e}", max(&s.gap)), format!("{:.1e}", max(&guess_gaps)), "0".into());
    row(
        "Avg computation time [s]",
        &|s| format!("{:.4}", mean(&s.time)),
        "~1e-6".into(),
        format!("{:.3}", mean(&ref_time)),
    );
    row("Max computation time [s]", &|s| format!("{:.4}", max(&s.time)), "".into(), format!("{:.3}", max(&ref_time)));
    row("Avg iterations", &|s| format!("{:.0}", mean(&s.iterations)), "".into(), "".into());
    row("Stopped by the var(E) rule", &|s| format!("{}/{runs}", s.converged), "".into(), "".into());
    let pso_particle_iters = 125.0 * mean(&totals[0].iterations);
    println!("\nPSO particle-iterations (125 × iterations, the thesis's 2125* = 125 × 17): {pso_particle_iters:.0}.");
    println!(
        "Thesis Table 4.2 (MATLAB, i5-10600K): E 0.948 / 0.922 / 0.957, time 6.00 / 9.56 / 88.06 s, iterations 2125* / 3344 / 4328."
    );
}
