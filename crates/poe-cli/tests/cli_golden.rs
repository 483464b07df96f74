//! Frozen behaviour: every planning method and both simulations on fixed seeds, compared **byte
//! for byte** with the outputs committed in `tests/golden/`.
//!
//! Each case runs the real `poe` binary with `--json` and `--csv`. The JSON is compared after
//! removing the wall-clock keys (every key ending in `time_s`: `compute_time_s`, `fit_time_s`,
//! `simulation_time_s`) and re-printing it (serde_json prints the shortest representation that
//! round-trips, so every bit of every number is compared); the CSV is compared as written.
//!
//! A change that legitimately alters the numbers (a shared kernel that reorders floating-point
//! operations) regenerates the files in a commit of its own that says why:
//!
//!     POE_BLESS=1 cargo test -p poe-cli --test cli_golden
//!
//! and `python3 crates/poe-cli/tests/golden/diff_golden.py OLD_DIR NEW_DIR` shows the largest
//! relative change.

use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const POE: &str = env!("CARGO_BIN_EXE_poe");
const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden");

/// A bent start of the Sawyer (the home posture θ = 0 is singular).
const BENT: &str = "0,-0.3,0,0.6,0,-0.3,0";
/// The Bézier demo path sampled every 0.05 s (201 samples), copied into each case's working
/// directory so that the paths the JSON records (`path`, `outputs.csv`) are the same on every
/// machine.
const BEZIER: &str = "bezier_coarse.toml";

/// Removes every key ending in `time_s`, at any depth.
fn strip_timing(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, _| !k.ends_with("time_s"));
            m.values_mut().for_each(strip_timing);
        }
        Value::Array(a) => a.iter_mut().for_each(strip_timing),
        _ => {}
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("poe-golden-{}-{name}", std::process::id()));
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `poe ARGS --json --csv FILE` and returns (normalised JSON text, CSV text).
fn outputs(name: &str, args: &[String]) -> (String, String) {
    let dir = scratch(name);
    fs::copy(Path::new(GOLDEN).join(BEZIER), dir.join(BEZIER)).unwrap();
    let csv = dir.join("out.csv");
    let out = Command::new(POE)
        .current_dir(&dir)
        .args(args)
        .args(["--json", "--csv", "out.csv"])
        .output()
        .expect("cannot start the poe binary");
    assert!(out.status.success(), "poe {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    let mut v: Value = serde_json::from_slice(&out.stdout).expect("poe printed invalid JSON");
    strip_timing(&mut v);
    let json = serde_json::to_string_pretty(&v).unwrap() + "\n";
    let csv_text = fs::read_to_string(&csv).expect("poe wrote no CSV");
    let _ = fs::remove_dir_all(&dir);
    (json, csv_text)
}

fn check(name: &str, args: &[&str]) {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    let (json, csv) = outputs(name, &args);
    let files = [(format!("{name}.json"), json), (format!("{name}.csv"), csv)];
    if std::env::var_os("POE_BLESS").is_some() {
        for (file, text) in &files {
            fs::write(Path::new(GOLDEN).join(file), text).unwrap();
        }
        return;
    }
    for (file, text) in &files {
        let path = Path::new(GOLDEN).join(file);
        let want = fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if *text != want {
            let line = want.lines().zip(text.lines()).position(|(a, b)| a != b).map_or(0, |i| i + 1);
            panic!(
                "{file} differs from the golden output (first differing line {line}; {} vs {} lines). \
                 If the change is intended, regenerate with POE_BLESS=1 in a commit of its own.",
                text.lines().count(),
                want.lines().count()
            );
        }
    }
}

#[test]
fn nr_line() {
    check(
        "nr_line",
        &[
            "plan",
            "--method",
            "nr",
            "--to",
            "0.85,0.25,0.45",
            "--start-joints",
            BENT,
            "--duration",
            "2",
            "--dt",
            "0.02",
        ],
    );
}

#[test]
fn nr_bezier() {
    check("nr_bezier", &["plan", "--method", "nr", "--path", BEZIER]);
}

#[test]
fn nr_bezier_fitted_rates() {
    check("nr_bezier_fitted_rates", &["plan", "--path", BEZIER, "--derivatives", "bezier", "--bezier-order", "9"]);
}

#[test]
fn si_poe_default() {
    check("si_poe_default", &["plan", "--method", "si-poe", "--seed", "7"]);
}

#[test]
fn si_poe_faithful() {
    check("si_poe_faithful", &["plan", "--method", "si-poe", "--faithful", "--seed", "7"]);
}

#[test]
fn csa_pso() {
    check("csa_pso", &["plan", "--method", "csa", "--solver", "pso", "--seed", "3"]);
}

#[test]
fn csa_q() {
    check("csa_q", &["plan", "--method", "csa", "--solver", "q", "--seed", "3"]);
}

#[test]
fn csa_dqn() {
    check("csa_dqn", &["plan", "--method", "csa", "--solver", "dqn", "--seed", "3"]);
}

#[test]
fn dqn_ik_short() {
    check(
        "dqn_ik_short",
        &[
            "plan",
            "--method",
            "dqn",
            "--to",
            "0.94,0.16,0.33",
            "--start-joints",
            BENT,
            "--duration",
            "1",
            "--dt",
            "0.1",
            "--seed",
            "5",
        ],
    );
}

#[test]
fn simulate_ctc() {
    check(
        "simulate_ctc",
        &["simulate", "--controller", "ctc", "--path", BEZIER, "--uncertainty", "0.02", "--seed", "4"],
    );
}

#[test]
fn simulate_none() {
    check("simulate_none", &["simulate", "--controller", "none", "--duration", "2", "--dt", "0.01"]);
}
