//! Writes a demo plan file: the Sawyer tracking a 5 s straight line from the bent posture
//! [0, −0.4, 0, 0.9, 0, −0.5, 0] past one obstacle of each shape, as MCAP (layout of
//! `poe_io::mcap`), from the library alone. (The MCAP reader tests read files written by the
//! `poe` binary instead: `tests/python/test_mcap_read.py`, `crates/poe-cli/tests/cli_mcap.rs`.)
//!
//! ```text
//! cargo run -p poe-ik --example write_demo_mcap -- out.mcap [samples, default 1001]
//! ```
//! Prints one JSON line on stdout (samples, bytes, messages, plan and write times) and the
//! `poe inspect`-style summary on stderr.

use nalgebra::Vector3;
use poe_core::{Data, Environment, Pose, robots};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;
use poe_ik::plan::Plan;
use poe_io::mcap as mcap_io;
use poe_io::mcap::McapMeta;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

const BENT: [f64; 7] = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];
const DURATION_S: f64 = 5.0;

const SCENE: &str = r#"
margin = 0.02
[[obstacle]]
name = "ball"
shape = "sphere"
center = [0.5, -0.5, 0.3]
radius = 0.1
[[obstacle]]
name = "crate"
shape = "box"
center = [0.6, 0.5, 0.1]
half_extents = [0.1, 0.2, 0.05]
rpy = [0.0, 0.0, 0.3]
[[obstacle]]
name = "pole"
shape = "capsule"
center = [-0.3, -0.4, 0.3]
radius = 0.05
half_length = 0.2
[[obstacle]]
name = "drum"
shape = "cylinder"
center = [-0.3, 0.4, 0.3]
radius = 0.08
half_length = 0.15
[[obstacle]]
name = "table"
shape = "half_space"
point = [0.0, 0.0, -0.05]
normal = [0.0, 0.0, 1.0]
"#;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = args.first().map(PathBuf::from) else {
        eprintln!("usage: write_demo_mcap OUT.mcap [SAMPLES]");
        return ExitCode::from(2);
    };
    let samples: usize = match args.get(1).map(|s| s.parse()) {
        None => 1001,
        Some(Ok(n)) if n >= 2 => n,
        Some(_) => {
            eprintln!("SAMPLES must be an integer ≥ 2");
            return ExitCode::from(2);
        }
    };

    let started = Instant::now();
    let model = robots::sawyer();
    let a = model.fk_space(&mut Data::new(&model), &BENT).expect("FK of a valid posture");
    let b = Pose::new(a.rotation, a.translation + Vector3::new(-0.2, 0.15, 0.2));
    let traj = CartesianTrajectory::line(&a, &b, DURATION_S, TimeScaling::Quintic);
    let times = sample_times(DURATION_S, DURATION_S / (samples - 1) as f64).expect("valid sample times");
    let (jt, task) = match track(&model, &traj, &times, &BENT, &TrackingOptions::default()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("tracking failed: {e}");
            return ExitCode::from(1);
        }
    };
    let names = model.joints().iter().map(|j| j.name.to_string()).collect();
    let plan_s = started.elapsed().as_secs_f64();
    let plan = Plan::evaluate(
        &model,
        poe_ik::plan::Label { method: "nr", joint_names: names, compute_time_s: plan_s },
        jt,
        &task,
        &Environment::default(),
        true,
    )
    .expect("evaluating a tracked plan");
    let scene = poe_io::obstacles::parse(SCENE, "demo scene").expect("the demo scene parses");

    let mut meta = McapMeta::new("sawyer", concat!("poe-ik-example/", env!("CARGO_PKG_VERSION")));
    meta.options = serde_json::json!({"duration_s": DURATION_S, "samples": samples, "scaling": "quintic"});
    let started = Instant::now();
    let written = match mcap_io::write_plan(&out, &model, &plan, Some(&scene), &meta) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(1);
        }
    };
    let write_ms = started.elapsed().as_secs_f64() * 1e3;
    println!(
        "{}",
        serde_json::json!({"path": out.display().to_string(), "samples": samples, "bytes": written.bytes,
            "messages": written.messages, "plan_ms": plan_s * 1e3, "write_ms": write_ms})
    );
    match mcap_io::read_summary(&out) {
        Ok(s) => eprintln!("{s}"),
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(1);
        }
    }
    ExitCode::SUCCESS
}
