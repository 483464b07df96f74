//! End-to-end tests that run the built `poe` binary as a real process and parse its output.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

const POE: &str = env!("CARGO_BIN_EXE_poe");
const SAWYER_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/sawyer.urdf");

fn run(args: &[&str]) -> Output {
    Command::new(POE).args(args).output().expect("cannot start the poe binary")
}

/// Runs `poe ARGS --json`, checks success and parses stdout.
fn json(args: &[&str]) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let out = run(&all);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "poe {all:?} failed: {stderr}");
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("poe {all:?}: invalid JSON ({e})"))
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array().expect("not an array").iter().map(|x| x.as_f64().expect("not a number")).collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("not an array").iter().map(vector).collect()
}

fn max_abs_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(ra, rb)| {
            assert_eq!(ra.len(), rb.len());
            ra.iter().zip(rb).map(|(x, y)| (x - y).abs())
        })
        .fold(0.0, f64::max)
}

fn max_abs_diff_vec(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// A comma list for `--joints`.
fn list(xs: &[f64]) -> String {
    xs.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",")
}

/// Deterministic pseudo-random values in [-a, a] (a 64-bit LCG, seeded).
fn random(seed: u64, n: usize, a: f64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            a * (2.0 * u - 1.0)
        })
        .collect()
}

const ZERO7: &str = "0,0,0,0,0,0,0";

#[test]
fn fk_at_zero_is_the_sawyer_home_pose() {
    let t = matrix(&json(&["fk", "--joints", ZERO7])["T"]);
    let m = vec![
        vec![0.0, 0.0, 1.0, 0.986],
        vec![0.0, -1.0, 0.0, 0.1517],
        vec![1.0, 0.0, 0.0, 0.317],
        vec![0.0, 0.0, 0.0, 1.0],
    ];
    assert!(max_abs_diff(&t, &m) < 1e-12, "{t:?}");
}

#[test]
fn fk_space_and_body_agree_at_random_configurations() {
    for seed in [42, 7, 2024] {
        let q = list(&random(seed, 7, 2.5));
        let ts = matrix(&json(&["fk", "--joints", &q, "--frame", "space"])["T"]);
        let tb = matrix(&json(&["fk", "--joints", &q, "--frame", "body"])["T"]);
        // Two algorithms on the same product of 7 exponentials: rounding only.
        assert!(max_abs_diff(&ts, &tb) < 1e-12, "seed {seed}: {ts:?} vs {tb:?}");
    }
}

#[test]
fn fk_all_frames_lists_the_seven_cg_frames() {
    let v = json(&["fk", "--joints", "0.1,0.2,0.3,0.4,0.5,0.6,0.7", "--all-frames"]);
    let frames = v["frames"].as_array().expect("frames is a list");
    assert_eq!(frames.len(), 7);
    for f in frames {
        assert!(f["name"].as_str().unwrap().ends_with("_cg"), "{f}");
        assert_eq!(matrix(&f["T"]).len(), 4);
    }
    // The last CG frame of the Sawyer model is the tool frame itself.
    let last = matrix(&frames[6]["T"]);
    assert!(max_abs_diff(&last, &matrix(&v["T"])) < 1e-12);
    // Without the flag there is no "frames" key.
    assert!(json(&["fk", "--joints", ZERO7]).get("frames").is_none());
}

#[test]
fn fk_accepts_spaces_equals_and_negative_leading_values() {
    let a = matrix(&json(&["fk", "--joints", "-0.1,0.2,0,0,0,0,0"])["T"]);
    let b = matrix(&json(&["fk", "--joints=-0.1, 0.2, 0, 0, 0, 0, 0"])["T"]);
    assert!(max_abs_diff(&a, &b) == 0.0);
}

#[test]
fn jacobian_is_6_by_7_and_its_first_column_at_zero_is_the_base_axis() {
    for frame in ["space", "body"] {
        let j = matrix(&json(&["jacobian", "--joints", ZERO7, "--frame", frame])["J"]);
        assert_eq!(j.len(), 6);
        assert!(j.iter().all(|r| r.len() == 7));
    }
    let j = matrix(&json(&["jacobian", "--joints", ZERO7])["J"]);
    let col0: Vec<f64> = j.iter().map(|r| r[0]).collect();
    assert!(max_abs_diff_vec(&col0, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]) < 1e-12, "{col0:?}");
}

#[test]
fn dynamics_at_zero_holds_the_arm_and_has_a_symmetric_mass_matrix() {
    let v = json(&["dynamics", "--joints", ZERO7]);
    let tau = vector(&v["tau"]);
    assert_eq!(tau.len(), 7);
    assert!(tau[1] < -30.0, "joint 2 must hold the outstretched arm: {tau:?}");
    let m = matrix(&v["mass_matrix"]);
    assert_eq!(m.len(), 7);
    for (i, row) in m.iter().enumerate() {
        assert_eq!(row.len(), 7);
        assert!(row[i] > 0.0, "M[{i}][{i}] = {}", row[i]);
        for (k, x) in row.iter().enumerate() {
            assert!((x - m[k][i]).abs() < 1e-12, "M[{i}][{k}] != M[{k}][{i}]");
        }
    }
    // At rest, tau = bias = gravity torques.
    let g = vector(&v["gravity"]);
    let h = vector(&v["bias"]);
    assert!(max_abs_diff_vec(&tau, &g) < 1e-12);
    assert!(max_abs_diff_vec(&tau, &h) < 1e-12);
}

#[test]
fn dynamics_tau_is_mass_matrix_times_qdd_plus_bias() {
    let q = list(&random(1, 7, 2.0));
    let qd = list(&random(2, 7, 1.0));
    let qdd = list(&random(3, 7, 3.0));
    let v = json(&[
        "dynamics",
        "--joints",
        &q,
        "--velocities",
        &qd,
        "--accelerations",
        &qdd,
        "--gravity",
        "0.5,-1,-9.81",
        "--ftip",
        "0.1,-0.2,0.3,1,2,-3",
        "--friction",
        "0.2",
    ]);
    let (tau, bias, m) = (vector(&v["tau"]), vector(&v["bias"]), matrix(&v["mass_matrix"]));
    let qdd = random(3, 7, 3.0);
    for i in 0..7 {
        let mq: f64 = (0..7).map(|k| m[i][k] * qdd[k]).sum();
        // JSON keeps full f64 precision; the sum of 7 terms of size ~10 rounds at ~1e-14.
        assert!((tau[i] - (mq + bias[i])).abs() < 1e-9, "joint {i}: {} vs {}", tau[i], mq + bias[i]);
    }
}

#[test]
fn dynamics_friction_adds_eta_times_velocity() {
    let qd = "0.5,-1,0,0,0,0,2";
    let base = vector(&json(&["dynamics", "--joints", ZERO7, "--velocities", qd])["tau"]);
    let fric = vector(&json(&["dynamics", "--joints", ZERO7, "--velocities", qd, "--friction", "0.3"])["tau"]);
    let qd = [0.5, -1.0, 0.0, 0.0, 0.0, 0.0, 2.0];
    for i in 0..7 {
        assert!((fric[i] - base[i] - 0.3 * qd[i]).abs() < 1e-12);
    }
}

#[test]
fn urdf_sawyer_gives_the_built_in_fk() {
    let q = list(&random(99, 7, 2.0));
    let built_in = matrix(&json(&["fk", "--joints", &q])["T"]);
    // The file's tool link is "tool" (the link-7 CG frame, as the built-in tool frame).
    let from_urdf = matrix(&json(&["fk", "--joints", &q, "--urdf", SAWYER_URDF, "--tip", "tool"])["T"]);
    assert!(max_abs_diff(&built_in, &from_urdf) < 1e-9, "{built_in:?} vs {from_urdf:?}");
}

#[test]
fn model_json_has_the_documented_keys() {
    let v = json(&["model"]);
    assert_eq!(v["dof"], 7);
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 7);
    assert_eq!(joints[0]["name"], "right_j0");
    assert_eq!(joints[0]["kind"], "revolute");
    for key in ["lower", "upper", "velocity", "effort"] {
        assert!(joints[0]["limits"][key].is_f64(), "{key}");
    }
    let s = matrix(&v["S"]);
    let b = matrix(&v["B"]);
    assert!(s.len() == 7 && s.iter().all(|r| r.len() == 6));
    assert!(b.len() == 7 && b.iter().all(|r| r.len() == 6));
    assert_eq!(s[1], vec![0.0, 1.0, 0.0, -0.317, 0.0, 0.081]);
    assert_eq!(matrix(&v["M"]).len(), 4);
    let links = v["links"].as_array().unwrap();
    assert_eq!(links.len(), 7);
    assert_eq!(links[0]["mass"], 5.32);
    assert_eq!(matrix(&links[0]["cg_home"]).len(), 4);
    assert_eq!(matrix(&links[0]["inertia"]).len(), 3);
    assert_eq!(v["frames"].as_array().unwrap().len(), 7);
    assert_eq!(v["tool"], "tool");
    assert!(v["notes"].is_array());
}

#[test]
fn model_from_urdf_reports_its_chain() {
    let v = json(&["model", "--urdf", SAWYER_URDF, "--tip", "tool"]);
    assert_eq!(v["dof"], 7);
    assert_eq!(v["tip"], "tool");
    assert_eq!(v["robot"], "sawyer");
}

#[test]
fn text_output_names_units_and_aligns_numbers() {
    let out = run(&["fk", "--joints", ZERO7]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("0.986000") && text.contains("m"), "{text}");
    let rows: Vec<&str> = text.lines().filter(|l| l.trim_start().starts_with('[')).collect();
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r.len() == rows[0].len()), "rows not aligned:\n{text}");
    for cmd in [&["model"][..], &["jacobian", "--joints", ZERO7], &["dynamics", "--joints", ZERO7]] {
        let out = run(cmd);
        assert!(out.status.success() && !out.stdout.is_empty(), "{cmd:?}");
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(text.contains("(ω, v)") || text.contains("N·m"), "{cmd:?}: no units/conventions named");
    }
}

#[test]
fn help_teaches_the_conventions() {
    let out = run(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("(ω, v)") && text.contains("rad"));
    for cmd in ["model", "fk", "jacobian", "dynamics"] {
        let out = run(&[cmd, "--help"]);
        assert!(out.status.success(), "{cmd} --help");
        assert!(String::from_utf8(out.stdout).unwrap().contains("Examples:"), "{cmd} --help has no examples");
    }
}

/// A file in the temp dir that is removed when dropped.
struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str, contents: &str) -> TempFile {
        let path = std::env::temp_dir().join(format!("poe-cli-test-{}-{name}", std::process::id()));
        std::fs::write(&path, contents).unwrap();
        TempFile(path)
    }
    fn path(&self) -> &str {
        self.0.to_str().unwrap()
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn bad_inputs_fail_with_exit_code_2_and_one_clear_message() {
    let malformed = TempFile::new("malformed.urdf", "<robot name=\"x\"><link name=\"a\"/><joint name=");
    let missing = std::env::temp_dir().join("poe-cli-test-does-not-exist.urdf");
    let missing = missing.to_str().unwrap();
    let six = "0,0,0,0,0,0";
    let cases: &[(&str, &[&str], &str)] = &[
        ("6 joints instead of 7", &["fk", "--joints", six], "expected 7 values for the sawyer, got 6"),
        ("jacobian with 6 joints", &["jacobian", "--joints", six], "expected 7 values"),
        ("dynamics with 6 joints", &["dynamics", "--joints", six], "expected 7 values"),
        ("velocities of the wrong length", &["dynamics", "--joints", ZERO7, "--velocities", "1,2"], "--velocities"),
        ("nan in joints", &["fk", "--joints", "0,nan,0,0,0,0,0"], "not finite"),
        ("inf in joints", &["jacobian", "--joints", "0,0,inf,0,0,0,0"], "not finite"),
        ("abc", &["fk", "--joints", "abc"], "not a number"),
        ("empty value", &["fk", "--joints", "0,,0,0,0,0,0"], "empty"),
        ("missing --urdf file", &["model", "--urdf", missing], "cannot read URDF file"),
        (
            "malformed URDF",
            &["fk", "--joints", ZERO7, "--urdf", malformed.path()],
            "ends before the <joint> element opened at line 1 is closed",
        ),
        ("--tip that does not exist", &["fk", "--joints", ZERO7, "--urdf", SAWYER_URDF, "--tip", "nope"], "--tip"),
        ("--gravity with 2 values", &["dynamics", "--joints", ZERO7, "--gravity", "0,-9.81"], "expected 3 values"),
        ("--ftip with 5 values", &["dynamics", "--joints", ZERO7, "--ftip", "1,2,3,4,5"], "expected 6 values"),
        ("negative --friction", &["dynamics", "--joints", ZERO7, "--friction", "-0.1"], "must be >= 0"),
        ("unknown subcommand", &["invkin", "--joints", ZERO7], "unrecognized subcommand"),
        ("unknown robot", &["model", "--robot", "ur5"], "invalid value"),
        ("--base without --urdf", &["model", "--base", "base"], "--urdf"),
        ("missing --joints", &["fk"], "--joints"),
    ];
    for (what, args, phrase) in cases {
        let out = run(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: exit code (stderr: {stderr})");
        assert!(out.stdout.is_empty(), "{what}: stdout not empty: {}", String::from_utf8_lossy(&out.stdout));
        assert!(stderr.contains(phrase), "{what}: stderr lacks {phrase:?}: {stderr}");
        assert!(stderr.starts_with("error: "), "{what}: {stderr}");
        assert!(!stderr.contains("panicked"), "{what}: panic: {stderr}");
        // --json changes nothing about errors.
        let mut with_json = args.to_vec();
        with_json.push("--json");
        let out = run(&with_json);
        assert_eq!(out.status.code(), Some(2), "{what} --json");
        assert!(out.stdout.is_empty(), "{what} --json: stdout not empty");
    }
}
