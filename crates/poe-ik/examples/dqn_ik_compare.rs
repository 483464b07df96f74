//! DQN-IK on a 100-waypoint Bézier path (the Sawyer, `assets/paths/bezier_demo.toml`), practical
//! and (optionally, on the first waypoints) faithful settings, with time, accuracy and how much the
//! network contributed.
//!
//!   cargo run --release -p poe-ik --example dqn_ik_demo [-- --faithful-waypoints 5] [--seed N]

use poe_core::robots::sawyer;
use poe_ik::dqn_ik::{self, DqnIkOptions};
use poe_ik::task_file::Task;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let seed: u64 = arg("--seed").map(|s| s.parse().expect("--seed N")).unwrap_or(0);
    let faithful_wp: usize = arg("--faithful-waypoints").map(|s| s.parse().expect("N")).unwrap_or(0);
    let model = sawyer();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");
    let task = Task::from_file(std::path::Path::new(path), &model).expect("demo path");
    let times: Vec<f64> = (0..=100).map(|k| task.trajectory.duration * k as f64 / 100.0).collect();
    let samples = task.trajectory.sample_times(&times);
    let mut opts = DqnIkOptions { seed, ..DqnIkOptions::default() };
    if let Some(v) = arg("--train-every") {
        opts.dqn.train_every = v.parse().expect("--train-every N");
    }
    if let Some(v) = arg("--eps-min") {
        opts.dqn.epsilon.min = v.parse().expect("--eps-min X");
    }
    if let Some(v) = arg("--eps-decay") {
        opts.dqn.epsilon.decay = v.parse().expect("--eps-decay X");
    }
    if let Some(v) = arg("--lr") {
        opts.dqn.learning_rate = v.parse().expect("--lr X");
    }
    match dqn_ik::plan(&model, &samples, &task.start_joints, &opts, None) {
        Ok(p) => {
            let r = &p.report;
            println!(
                "practical: {} waypoints in {:.3} s, {} actions ({} greedy: {} lowered the fitness, {} were the look-ahead's best), {} gradient steps, max fitness {:.5}, max position error {:.2} mm, ε {:.3}",
                samples.len(),
                r.compute_time_s,
                r.steps,
                r.greedy_steps,
                r.greedy_improved,
                r.greedy_agreed,
                r.train_steps,
                r.max_fitness,
                r.max_position_error_m * 1e3,
                r.final_epsilon
            );
            println!("top actions: {:?}", r.top_actions(5));
        }
        Err(e) => println!("practical: {e}"),
    }
    if faithful_wp > 0 {
        let opts = DqnIkOptions { seed, ..DqnIkOptions::faithful() };
        let mut last = std::time::Instant::now();
        let mut cb = |p: dqn_ik::Progress| {
            println!(
                "  faithful waypoint {} : {} actions, fitness {:.5}, ε {:.3}, {:.2} s",
                p.waypoint,
                p.steps,
                p.fitness,
                p.epsilon,
                last.elapsed().as_secs_f64()
            );
            last = std::time::Instant::now();
        };
        match dqn_ik::plan(&model, &samples[..=faithful_wp], &task.start_joints, &opts, Some(&mut cb)) {
            Ok(p) => println!(
                "faithful: {} waypoints in {:.3} s, {} actions, {} gradient steps, max position error {:.2} mm",
                faithful_wp,
                p.report.compute_time_s,
                p.report.steps,
                p.report.train_steps,
                p.report.max_position_error_m * 1e3
            ),
            Err(e) => println!("faithful: {e}"),
        }
    }
}
