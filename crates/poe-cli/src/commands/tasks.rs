//! `poe tasks generate`: a random, reproducible task file for `poe batch` (#21). The drawing is
//! [`poe_ik::batch::generate`]; the file format is [`poe_io::batch::spec`].

use crate::cli::Context;
use crate::output::Report;
use crate::robot::RobotArgs;
use anyhow::{Result, anyhow, bail};
use clap::{Args, Subcommand};
use poe_ik::batch::{GenerateOptions, generate};
use poe_io::batch::outdir::write_atomic;
use poe_io::batch::spec::{RobotSpec, UrdfSpec, from_generated, to_line};
use serde_json::json;
use std::path::PathBuf;

/// Task files for `poe batch`
#[derive(Args, Debug)]
pub struct TasksCommand {
    #[command(subcommand)]
    pub action: TasksAction,
}

/// What `poe tasks` does.
#[derive(Subcommand, Debug)]
pub enum TasksAction {
    Generate(GenerateCommand),
}

/// Write a random task set (JSON Lines, one task per line) for `poe batch`
///
/// Each task starts at a random posture within the joint limits (10 % of each range kept clear
/// at either end) and moves the tool along a straight line or a cubic Bézier curve to the tool
/// position of another random posture, position-only, with quintic time scaling over a random
/// duration in --duration-range; a path is kept only when Newton–Raphson IK can follow it from
/// its start. With --obstacles K, each task gets K random spheres and boxes beside its path,
/// clear of the start posture and of every tool position on the path (by 2 cm). --infeasible F
/// makes a fraction F of the tasks reach 0.5 m beyond the arm on purpose (to test failure
/// handling). The same --seed gives the same file; the first N tasks of a larger set are the
/// set of N.
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  poe tasks generate --count 100 --seed 1 --obstacles 2 --method si-poe -o tasks.jsonl\n  \
poe tasks generate --count 50 --method nr,si-poe,csa --infeasible 0.1 -o mixed.jsonl\n  \
poe batch tasks.jsonl -o out/"
)]
pub struct GenerateCommand {
    /// Number of tasks.
    #[arg(long, value_name = "N", default_value_t = 10,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10_000_000))]
    pub count: usize,

    /// Seed of the whole set.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,

    /// Obstacles per task (spheres and boxes).
    #[arg(long, value_name = "K", default_value_t = 0,
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(0..=64))]
    pub obstacles: usize,

    /// Methods, given to the tasks in turn: nr, si-poe, csa, dqn (comma list).
    #[arg(long, value_name = "M[,M..]", value_delimiter = ',', default_value = "si-poe")]
    pub method: Vec<String>,

    /// Shortest and longest task duration [s].
    #[arg(long, value_name = "MIN,MAX", value_delimiter = ',', num_args = 2, default_values_t = [2.0, 4.0])]
    pub duration_range: Vec<f64>,

    /// Sample period of every task [s].
    #[arg(long, value_name = "S", default_value_t = 0.05)]
    pub dt: f64,

    /// Fraction of tasks made infeasible on purpose (a line 0.5 m beyond the reach).
    #[arg(long, value_name = "F", default_value_t = 0.0)]
    pub infeasible: f64,

    /// Clearance required from the obstacles [m] (the scene margin of every task with some).
    #[arg(long, value_name = "M", default_value_t = 0.02)]
    pub margin: f64,

    /// The task file to write (atomically); `-` writes it to standard output.
    #[arg(short = 'o', long = "out", value_name = "FILE.jsonl")]
    pub out: PathBuf,

    #[command(flatten)]
    pub robot: RobotArgs,
}

pub fn dispatch(ctx: &Context, cmd: &TasksCommand) -> Result<Report> {
    match &cmd.action {
        TasksAction::Generate(g) => generate_tasks(ctx, g),
    }
}

fn generate_tasks(ctx: &Context, cmd: &GenerateCommand) -> Result<Report> {
    let robot = cmd.robot.load()?;
    let spec = match &cmd.robot.urdf {
        None => RobotSpec::BuiltIn(robot.name.clone()),
        Some(p) if p.as_os_str() == "-" => bail!("--urdf -: a task file names its URDF; give a file"),
        Some(p) => {
            // Absolute, since the task file's relative names resolve against its own directory.
            let urdf = std::fs::canonicalize(p).map_err(|e| anyhow!("--urdf {}: {e}", p.display()))?;
            let abs = |q: &PathBuf| std::fs::canonicalize(q).map(|a| a.display().to_string());
            RobotSpec::Urdf(UrdfSpec {
                urdf: urdf.display().to_string(),
                base: cmd.robot.base.clone(),
                tip: cmd.robot.tip.clone(),
                lock: cmd.robot.lock.iter().cloned().collect(),
                srdf: cmd.robot.srdf.as_ref().map(abs).transpose().map_err(|e| anyhow!("--srdf: {e}"))?,
                package_paths: cmd
                    .robot
                    .package_path
                    .iter()
                    .map(abs)
                    .collect::<Result<_, _>>()
                    .map_err(|e| anyhow!("--package-path: {e}"))?,
            })
        }
    };
    let options = GenerateOptions {
        count: cmd.count,
        seed: cmd.seed,
        obstacles: cmd.obstacles,
        methods: cmd.method.iter().map(|m| m.trim().to_string()).collect(),
        duration_s: (cmd.duration_range[0], cmd.duration_range[1]),
        dt: cmd.dt,
        infeasible_fraction: cmd.infeasible,
        margin_m: cmd.margin,
    };
    let tasks =
        crate::progress::run(ctx, "generating tasks", || generate(&robot, &options)).map_err(|e| anyhow!("{e}"))?;
    let mut text = String::new();
    for t in &tasks {
        text.push_str(&to_line(&from_generated(t, &spec)));
        text.push('\n');
    }
    let infeasible = tasks.iter().filter(|t| t.infeasible).count();
    let to_stdout = cmd.out.as_os_str() == "-";
    if to_stdout {
        return Ok(Report { stdout: text, ..Report::default() });
    }
    write_atomic(&cmd.out, text.as_bytes()).map_err(|e| anyhow!("-o: {e}"))?;
    let out = cmd.out.display().to_string();
    Ok(Report::new(
        ctx.json,
        || format!("wrote {} tasks ({infeasible} infeasible on purpose) for {} to {out}\n", tasks.len(), robot.name),
        || json!({"tasks": tasks.len(), "infeasible": infeasible, "robot": robot.name, "out": out, "seed": cmd.seed}),
        Vec::new(),
    ))
}
