//! End-to-end tests of `poe ik`, `poe plan` and `poe simulate` that run the built `poe` binary as
//! a real process and parse its output.

use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const POE: &str = env!("CARGO_BIN_EXE_poe");
const BEZIER_DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");
const THESIS_LINE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/thesis_line.toml");
/// The Sawyer's home tool position (M_s7, Eq. 3.16).
const HOME: [f64; 3] = [0.986, 0.1517, 0.317];

fn run(args: &[&str]) -> Output {
    Command::new(POE).args(args).output().expect("cannot start the poe binary")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs `poe ARGS --json`, checks success and parses stdout.
fn json(args: &[&str]) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let out = run(&all);
    assert!(out.status.success(), "poe {all:?} failed: {}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("poe {all:?}: invalid JSON ({e})"))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array().expect("not an array").iter().map(num).collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("not an array").iter().map(vector).collect()
}

fn list(xs: &[f64]) -> String {
    xs.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",")
}

fn max_abs_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter().zip(b).flat_map(|(ra, rb)| ra.iter().zip(rb).map(|(x, y)| (x - y).abs())).fold(0.0, f64::max)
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

/// R = Rz(yaw)·Ry(pitch)·Rx(roll) (URDF), computed independently of poe-core.
fn rpy(r: f64, p: f64, y: f64) -> Vec<Vec<f64>> {
    let rx = [[1.0, 0.0, 0.0], [0.0, r.cos(), -r.sin()], [0.0, r.sin(), r.cos()]];
    let ry = [[p.cos(), 0.0, p.sin()], [0.0, 1.0, 0.0], [-p.sin(), 0.0, p.cos()]];
    let rz = [[y.cos(), -y.sin(), 0.0], [y.sin(), y.cos(), 0.0], [0.0, 0.0, 1.0]];
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    };
    mul(mul(rz, ry), rx).iter().map(|r| r.to_vec()).collect()
}

fn fk(joints: &[f64]) -> Vec<Vec<f64>> {
    matrix(&json(&["fk", "--joints", &list(joints)])["T"])
}

/// A fresh, empty scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("poe-cli-plan-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// A CSV file as its header and rows of numbers.
fn read_csv(path: &Path) -> (String, Vec<Vec<f64>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().expect("empty CSV").to_string();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().expect("not a number")).collect()).collect();
    (header, rows)
}

const HEADER_7: &str = "t,q1,q2,q3,q4,q5,q6,q7,qd1,qd2,qd3,qd4,qd5,qd6,qd7,qdd1,qdd2,qdd3,qdd4,qdd5,qdd6,qdd7,\
tau1,tau2,tau3,tau4,tau5,tau6,tau7,x,y,z";

// ---------------------------------------------------------------------------------------------
// poe ik

#[test]
fn ik_round_trips_pose_matrices() {
    for seed in 1..=4 {
        let q = random(seed, 7, 1.2);
        let t = fk(&q);
        let flat: Vec<f64> = t.iter().flatten().copied().collect();
        let sol = json(&["ik", "--pose-matrix", &list(&flat)]);
        assert_eq!(sol["converged"], Value::Bool(true), "{sol}");
        for key in ["joints", "iterations", "attempts", "error_omega", "error_v"] {
            assert!(sol.get(key).is_some(), "missing {key}: {sol}");
        }
        assert!(num(&sol["error_v"]) <= 1e-6 && num(&sol["error_omega"]) <= 1e-6, "{sol}");
        let back = fk(&vector(&sol["joints"]));
        assert!(max_abs_diff(&back, &t) < 1e-6, "seed {seed}: {back:?} vs {t:?}");
    }
}

#[test]
fn ik_with_roll_pitch_yaw() {
    let (p, r) = ([0.7, 0.2, 0.6], [3.1, 0.2, -0.3]);
    let sol = json(&["ik", "--pose", &list(&[p[0], p[1], p[2], r[0], r[1], r[2]])]);
    assert_eq!(sol["converged"], Value::Bool(true), "{sol}");
    let t = fk(&vector(&sol["joints"]));
    let want = rpy(r[0], r[1], r[2]);
    let rot: Vec<Vec<f64>> = t[..3].iter().map(|row| row[..3].to_vec()).collect();
    assert!(max_abs_diff(&rot, &want) < 1e-6, "{rot:?} vs {want:?}");
    for i in 0..3 {
        assert!((t[i][3] - p[i]).abs() < 1e-6);
    }
    assert!(max_abs_diff(&matrix(&sol["T"]), &t) < 1e-12);
}

#[test]
fn ik_without_rpy_keeps_the_seed_orientation() {
    let seed = [0.1, -0.4, 0.0, 0.8, 0.0, -0.4, 0.2];
    let sol = json(&["ik", "--pose", "0.6,0.3,0.5", "--seed-joints", &list(&seed)]);
    let t = fk(&vector(&sol["joints"]));
    let t0 = fk(&seed);
    let rot = |t: &[Vec<f64>]| t[..3].iter().map(|row| row[..3].to_vec()).collect::<Vec<_>>();
    assert!(max_abs_diff(&rot(&t), &rot(&t0)) < 1e-6);
    assert!((t[0][3] - 0.6).abs() < 1e-6 && (t[1][3] - 0.3).abs() < 1e-6 && (t[2][3] - 0.5).abs() < 1e-6);
}

#[test]
fn ik_position_only() {
    let sol = json(&["ik", "--pose", "0.5,-0.2,0.4", "--position-only"]);
    assert_eq!(sol["converged"], Value::Bool(true));
    assert_eq!(sol["position_only"], Value::Bool(true));
    let t = fk(&vector(&sol["joints"]));
    let p = [t[0][3], t[1][3], t[2][3]];
    assert!((p[0] - 0.5).abs() < 1e-6 && (p[1] + 0.2).abs() < 1e-6 && (p[2] - 0.4).abs() < 1e-6, "{p:?}");
}

#[test]
fn ik_of_an_unreachable_target_exits_1_with_the_residual() {
    let out = run(&["ik", "--pose", "3,0,0"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(e.contains("did not converge") && e.contains("position error") && e.contains("rotation error"), "{e}");
    assert!(out.stdout.is_empty());

    let out = run(&["ik", "--pose", "3,0,0", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("did not converge"));
    let best: Value = serde_json::from_slice(&out.stdout).expect("the best solution as JSON");
    assert_eq!(best["converged"], Value::Bool(false));
    assert_eq!(vector(&best["joints"]).len(), 7);
    // The arm reaches about 1.1 m: the residual is the rest of the way.
    assert!(num(&best["error_v"]) > 1.5, "{best}");
}

#[test]
fn ik_bad_inputs_exit_2() {
    let cases: &[(&[&str], &str)] = &[
        (&["ik", "--pose-matrix", "2,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1"], "not a rigid transform"),
        (&["ik", "--pose-matrix", "1,0,0,0,0,1,0,0,0,0,1,0"], "expected 16 values"),
        (&["ik", "--pose", "1,2"], "expected 3 values"),
        (&["ik"], "required"),
        (&["ik", "--pose", "0.5,0,0.5", "--pose-matrix", "1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1"], "cannot be used"),
        (&["ik", "--pose", "0.5,0,0.5", "--seed-joints", "0,0"], "expected 7 values"),
    ];
    for (args, message) in cases {
        let out = run(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(out.stdout.is_empty(), "{args:?}");
        assert!(stderr(&out).contains(message), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn ik_text_output() {
    let out = run(&["ik", "--pose", "0.6,0.3,0.5"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("converged after") && text.contains("position error"), "{text}");
}

// ---------------------------------------------------------------------------------------------
// poe plan

#[test]
fn plan_line_json_summary() {
    let v = json(&["plan", "--to", "0.6,0.3,0.6"]);
    for key in
        ["max_position_error_m", "max_orientation_error_rad", "samples", "compute_time_s", "min_joint_limit_margin"]
    {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["method"], "nr");
    assert_eq!(v["robot"], "sawyer");
    assert_eq!(v["derivatives"], "exact");
    assert_eq!(v["samples"], 1001);
    assert!(num(&v["max_position_error_m"]) <= 1e-6, "{v}");
    assert!(num(&v["max_orientation_error_rad"]) <= 1e-6, "{v}");
    assert!(num(&v["compute_time_s"]) > 0.0);
    assert_eq!(vector(&v["peak_joint_speed"]).len(), 7);
    assert_eq!(vector(&v["peak_torque"]).len(), 7);
    assert!(v.get("bezier_maape").is_none());
}

#[test]
fn plan_csv_is_a_straight_line() {
    let dir = scratch("line");
    let csv = dir.join("line.csv");
    let to = [0.6, 0.3, 0.6];
    let out = run(&["plan", "--to", &list(&to), "--csv", csv.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (header, rows) = read_csv(&csv);
    assert_eq!(header, HEADER_7);
    assert_eq!(rows.len(), 1001);
    let d: Vec<f64> = (0..3).map(|i| to[i] - HOME[i]).collect();
    let len2: f64 = d.iter().map(|x| x * x).sum();
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 1 + 4 * 7 + 3);
        assert!((row[0] - k as f64 * 0.01).abs() < 1e-9, "t at row {k}: {}", row[0]);
        let p = &row[29..32];
        let s = ((0..3).map(|i| (p[i] - HOME[i]) * d[i]).sum::<f64>() / len2).clamp(0.0, 1.0);
        let dist = (0..3).map(|i| (p[i] - HOME[i] - s * d[i]).powi(2)).sum::<f64>().sqrt();
        assert!(dist <= 1e-6, "row {k}: {p:?} is {dist} m off the segment");
    }
    let end = |row: &[f64], want: &[f64]| (0..3).map(|i| (row[29 + i] - want[i]).abs()).fold(0.0, f64::max);
    assert!(end(&rows[0], &HOME) <= 1e-6, "{:?}", &rows[0][29..]);
    assert!(end(&rows[1000], &to) <= 1e-6, "{:?}", &rows[1000][29..]);
    assert!((rows[1000][0] - 10.0).abs() < 1e-12);
    assert_eq!(files_in(&dir), vec!["line.csv".to_string()], "temporary files left behind");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn plan_bezier_demo_file() {
    let v = json(&["plan", "--path", BEZIER_DEMO]);
    assert_eq!(v["samples"], 1001);
    assert!(num(&v["max_position_error_m"]) <= 1e-6, "{v}");
    assert!(num(&v["max_orientation_error_rad"]) <= 1e-6, "{v}");
    assert_eq!(v["within_limits"], Value::Bool(true), "{v}");
}

#[test]
fn plan_thesis_line_with_bezier_derivatives() {
    let v = json(&["plan", "--path", THESIS_LINE, "--derivatives", "bezier"]);
    assert_eq!(v["derivatives"], "bezier");
    let maape = vector(&v["bezier_maape"]);
    assert_eq!(maape.len(), 7);
    assert!(maape.iter().all(|e| (0.0..0.2).contains(e)), "{maape:?}");
    // The fitted curves are the stored positions (so that the rates are their derivatives): the
    // tool is off the line by the fit's error, 0.24 mm at the default order 9, not the IK's 1e-6.
    let err = num(&v["max_position_error_m"]);
    assert!(err > 1e-6 && err <= 1e-3, "{err}");
    assert_eq!(v["rates"]["source"], "bezier");
    assert_eq!(v["within_limits"], Value::Bool(true), "{v}");
    // The line ends at T(t_f) of Eq. 3.17, to the fit's error.
    let q = vector(&v["final_joints"]);
    let t = fk(&q);
    let want = [[-0.8192, 0.0, 0.5736, 0.6001], [0.0, -1.0, 0.0, 0.1517], [0.5736, 0.0, 0.8192, 1.0584]];
    let want: Vec<Vec<f64>> = want.iter().map(|r| r.to_vec()).collect();
    assert!(max_abs_diff(&t[..3], &want) < 1e-3, "{t:?}");
}

#[test]
fn plan_text_summary() {
    let out = run(&["plan", "--path", BEZIER_DEMO]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in ["Bézier curve of order 3", "position error", "orientation error", "joint-limit margin", "peak speed"]
    {
        assert!(text.contains(needle), "missing {needle:?}:\n{text}");
    }
    assert!(text.contains("Within limits: yes") && text.contains("Compute time:"), "{text}");
}

#[test]
fn plan_bad_inputs_exit_2_with_a_message() {
    let dir = scratch("bad");
    let unknown_key = dir.join("unknown_key.toml");
    fs::write(&unknown_key, "duration = 10.0\ndt = 0.01\nspeed = 2\n[line]\nto = [0.6, 0.1, 0.9]\n").unwrap();
    let unknown = unknown_key.to_str().unwrap();
    let missing = dir.join("missing.toml");
    let missing = missing.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["plan", "--method", "rrt", "--to", "0.6,0.3,0.6"], "invalid value 'rrt'"),
        (
            &["plan", "--method", "nr", "--faithful", "--to", "0.6,0.3,0.6"],
            "--faithful: applies to methods si-poe and dqn only",
        ),
        (&["plan", "--to", "0.6,0.3"], "expected 3 values"),
        (&["plan", "--path", missing], "cannot read path file"),
        (&["plan", "--path", unknown], "unknown field `speed`"),
        (&["plan", "--to", "0.6,0.3,0.6", "--dt", "0"], "must be > 0"),
        (&["plan", "--to", "0.6,0.3,0.6", "--dt", "-0.01"], "must be > 0"),
        (&["plan", "--to", "0.6,0.3,0.6", "--dt", "20"], "longer than the duration"),
        (&["plan", "--to", "0.6,0.3,0.6", "--duration", "0"], "must be > 0"),
        (&["plan", "--to", "0.6,0.3,0.6", "--duration", "-5"], "must be > 0"),
        (&["plan", "--path", BEZIER_DEMO, "--duration", "5"], "cannot be used with"),
        (&["plan", "--path", BEZIER_DEMO, "--dt", "0.1"], "cannot be used with"),
        (&["plan", "--path", BEZIER_DEMO, "--start-joints", "0,0,0,0,0,0,0"], "cannot be used with"),
        (&["plan", "--to", "0.6,0.3,0.6", "--path", BEZIER_DEMO], "cannot be used with"),
        (&["plan", "--to", "0.6,0.3,0.6", "--duration", "1e6", "--dt", "1e-6"], "more than the limit"),
        (&["plan", "--to", "0.6,0.3,0.6", "--start-joints", "0,0"], "expected 7 values"),
        (&["plan", "--to", "0.6,0.3,0.6", "--bezier-order", "5"], "needs --derivatives bezier"),
        (&["plan", "--to", "0.6,0.3,0.6", "--derivatives", "bezier", "--bezier-order", "0"], "--bezier-order"),
        (&["plan", "--method", "nr"], "no task"),
        (&["plan", "--start-joints", "0,0,0,0,0,0,0"], "--start-joints needs a task"),
        (&["plan", "--method", "csa", "--start-joints", "0,0,0,0,0,0,0"], "--start-joints needs a task"),
        (&["plan", "--dt", "20"], "--duration 10 / --dt 20"),
        (&["plan", "--duration", "1e6", "--dt", "1e-6"], "more than the limit"),
    ];
    for (args, message) in cases {
        let out = run(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(out.stdout.is_empty(), "{args:?}: {}", String::from_utf8_lossy(&out.stdout));
        assert!(stderr(&out).contains(message), "{args:?}: expected {message:?} in {}", stderr(&out));
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn planning_failure_exits_1_and_leaves_no_csv() {
    let dir = scratch("fail");
    let csv = dir.join("unreachable.csv");
    let out = run(&["plan", "--to", "3,0,0", "--csv", csv.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(e.contains("planning failed") && e.contains("at sample") && e.contains("position error"), "{e}");
    assert!(out.stdout.is_empty());
    assert!(!csv.exists());
    assert!(files_in(&dir).is_empty(), "left behind: {:?}", files_in(&dir));
    // A CSV path that cannot be written is bad input, and leaves nothing either.
    let bad = dir.join("no-such-dir").join("plan.csv");
    let out = run(&["plan", "--to", "0.6,0.3,0.6", "--csv", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--csv"), "{}", stderr(&out));
    assert!(files_in(&dir).is_empty());
    let _ = fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// poe simulate

#[test]
fn simulate_ctc_reproduces_the_thesis_case() {
    let v = json(&["simulate", "--controller", "ctc", "--path", THESIS_LINE, "--derivatives", "bezier"]);
    let (je, pe) = (num(&v["max_joint_error_deg"]), num(&v["max_position_error_m"]));
    eprintln!("thesis case, CTC, exact model, Bézier rates: max joint error {je}°, max position error {pe} m");
    assert!(je < 1.0, "{v}");
    assert!(pe < 0.005, "{v}");
    assert_eq!(v["controller"], "ctc");
    assert_eq!(v["uncertainty"], 0.0);
    assert_eq!(v["seed"], 1);
    assert_eq!(v["samples"], 1001);
    assert_eq!(vector(&v["max_torque"]).len(), 7);
    assert_eq!(vector(&v["bezier_maape"]).len(), 7);
    // Without task flags, `simulate --controller ctc` runs the same built-in case.
    let built_in = json(&["simulate", "--controller", "ctc", "--derivatives", "bezier"]);
    assert_eq!(built_in["max_joint_error_deg"], v["max_joint_error_deg"]);
}

#[test]
fn simulate_with_uncertainty_depends_on_the_seed() {
    let run_seed = |seed: &str| {
        json(&[
            "simulate",
            "--controller",
            "ctc",
            "--path",
            THESIS_LINE,
            "--derivatives",
            "bezier",
            "--uncertainty",
            "0.02",
            "--seed",
            seed,
        ])
    };
    let (a, b) = (run_seed("3"), run_seed("4"));
    for v in [&a, &b] {
        eprintln!(
            "thesis case, CTC, ±2 % uncertainty, seed {}: max joint error {}°, max position error {} m",
            v["seed"], v["max_joint_error_deg"], v["max_position_error_m"]
        );
        assert_eq!(v["uncertainty"], 0.02);
        assert!(num(&v["max_joint_error_deg"]).is_finite() && num(&v["max_position_error_m"]).is_finite());
    }
    assert_ne!(a["max_joint_error_deg"], b["max_joint_error_deg"]);
    assert_ne!(a["final_joints"], b["final_joints"]);
}

#[test]
fn simulate_open_loop_falls() {
    let v = json(&["simulate", "--controller", "none", "--duration", "10", "--dt", "0.01"]);
    let q = vector(&v["final_joints"]);
    eprintln!("open loop, 10 s: final joints {q:?}");
    assert!(q[1] > 0.0, "joint 2 should fall toward +90°: {q:?}");
    assert_eq!(v["controller"], "none");
    assert_eq!(v["reference"], "start posture");
    assert_eq!(v["friction"], 0.05);
    assert_eq!(v["samples"], 1001);
    assert!(vector(&v["max_torque"]).iter().all(|t| *t == 0.0));
}

#[test]
fn simulate_csv_has_the_plan_header() {
    let dir = scratch("sim");
    let csv = dir.join("sim.csv");
    let out = run(&["simulate", "--controller", "ctc", "--path", BEZIER_DEMO, "--csv", csv.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let (header, rows) = read_csv(&csv);
    assert_eq!(header, HEADER_7);
    assert_eq!(rows.len(), 1001);
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    assert_eq!(files_in(&dir), vec!["sim.csv".to_string()]);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn simulate_exact_rates_from_the_singular_home_never_print_nan() {
    let out = run(&["simulate", "--controller", "ctc", "--path", THESIS_LINE, "--json"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("NaN") && !text.to_lowercase().contains("inf"), "{text}");
    match out.status.code() {
        Some(0) => {
            let v: Value = serde_json::from_str(&text).unwrap();
            assert!(num(&v["max_joint_error_deg"]).is_finite());
        }
        Some(1) => assert!(stderr(&out).contains("simulation diverged"), "{}", stderr(&out)),
        code => panic!("exit code {code:?}: {}", stderr(&out)),
    }
}

#[test]
fn a_diverging_simulation_exits_1_without_output() {
    // Zero torque with 0.5 s RK4 steps: the falling arm's state becomes NaN/∞.
    let dir = scratch("diverged");
    let csv = dir.join("sim.csv");
    let args = ["simulate", "--controller", "none", "--dt", "0.5", "--substeps", "1", "--csv", csv.to_str().unwrap()];
    for json in [false, true] {
        let mut all = args.to_vec();
        if json {
            all.push("--json");
        }
        let out = run(&all);
        assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
        assert!(stderr(&out).contains("simulation diverged"), "{}", stderr(&out));
        assert!(out.stdout.is_empty());
        assert!(files_in(&dir).is_empty());
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn simulate_bad_inputs_exit_2() {
    let cases: &[(&[&str], &str)] = &[
        (&["simulate"], "--controller"),
        (&["simulate", "--controller", "pid"], "invalid value 'pid'"),
        (&["simulate", "--controller", "none", "--uncertainty", "0.02"], "no controller"),
        (&["simulate", "--controller", "ctc", "--uncertainty", "1.5"], "below 1"),
        (&["simulate", "--controller", "ctc", "--duration", "5"], "need --to"),
        (&["simulate", "--controller", "ctc", "--path", THESIS_LINE, "--dt", "0.1"], "cannot be used with"),
        (&["simulate", "--controller", "ctc", "--substeps", "0"], "--substeps"),
        (&["simulate", "--controller", "none", "--friction", "-1"], ">= 0"),
        (&["simulate", "--controller", "none", "--derivatives", "bezier"], "none uses no rates"),
    ];
    for (args, message) in cases {
        let out = run(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(out.stdout.is_empty(), "{args:?}");
        assert!(stderr(&out).contains(message), "{args:?}: expected {message:?} in {}", stderr(&out));
    }
}

#[test]
fn simulate_text_output() {
    let out = run(&["simulate", "--controller", "none", "--duration", "1", "--dt", "0.01"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in ["Controller: none", "start posture", "max joint error", "max position error", "final θ"] {
        assert!(text.contains(needle), "missing {needle:?}:\n{text}");
    }
}

#[test]
fn plan_without_a_task_runs_the_default_si_poe_scenario_clear_of_the_spheres() {
    // The default scenario (assets/scenarios): the thesis's spheres, margin 2 cm, 101 waypoints.
    let out = Command::new(env!("CARGO_BIN_EXE_poe")).args(["plan", "--json", "-q"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["method"], "si-poe");
    assert_eq!(v["samples"], 101);
    assert!(v["max_position_error_m"].as_f64().unwrap() <= 1e-4, "{v}");
    assert!(v["min_clearance_m"].as_f64().unwrap() >= 0.02, "{v}");
    assert_eq!(v["within_limits"], true);
}

/// Without a task, --dt and --duration resample the default paths instead of being ignored: the
/// SI-PoE scenario (10 s every 0.1 s in its file) and the learners' Bézier demo (101 waypoints).
#[test]
fn the_default_paths_take_dt_and_duration() {
    let v = json(&["plan", "--dt", "0.05"]);
    assert_eq!((v["samples"].as_u64(), num(&v["duration_s"])), (Some(201), 10.0));
    let v = json(&["plan", "--duration", "20"]);
    assert_eq!((v["samples"].as_u64(), num(&v["duration_s"])), (Some(201), 20.0));
    let v = json(&["plan", "--duration", "5", "--dt", "0.25"]);
    assert_eq!((v["samples"].as_u64(), num(&v["duration_s"])), (Some(21), 5.0));
    let v = json(&["plan", "--method", "csa", "--duration", "5"]);
    assert_eq!((v["samples"].as_u64(), num(&v["duration_s"])), (Some(101), 5.0));
    let v = json(&["plan", "--method", "csa", "--dt", "0.5"]);
    assert_eq!((v["samples"].as_u64(), num(&v["duration_s"])), (Some(21), 10.0));
}
