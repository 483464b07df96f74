//! `poe plan --timing optimal` and `poe retime JOINTS.csv` (issue #18) through the real binary:
//! the retimed plan's JSON keys and its limits, the CSV written by `poe plan --csv` read back as a
//! joint path (from a file and from standard input), the MCAP of a retimed plan, and every bad
//! input named with exit code 2 (an infeasible limit: exit code 1), with no output file left.

mod common;

use common::poe_in;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

const BENT: &str = "0,-0.3,0,0.6,0,-0.3,0";
const LINE: [&str; 8] = ["--to", "0.6,0.3,0.6", "--start-joints", BENT, "--duration", "4", "--dt", "0.01"];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("poe-retime-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

fn poe(dir: &Path, args: &[&str]) -> Output {
    poe_in(dir, args, None)
}

fn json(out: &Output) -> Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Every |θ̇| and |θ̈| of a plan CSV within the limits the retiming reports using.
fn check_csv_limits(csv: &Path, doc: &Value) {
    let used = &doc["retiming"]["limits"];
    let v: Vec<f64> = used["velocity"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let a: Vec<f64> = used["acceleration"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let text = fs::read_to_string(csv).unwrap();
    let mut rows = 0;
    for line in text.lines().skip(1) {
        let x: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
        for j in 0..7 {
            assert!(x[8 + j].abs() <= v[j] * (1.0 + 1e-9), "θ̇ {line}");
            assert!(x[15 + j].abs() <= a[j] * (1.0 + 1e-9), "θ̈ {line}");
        }
        rows += 1;
    }
    assert_eq!(rows, doc["samples"].as_u64().unwrap() as usize);
}

#[test]
fn an_optimal_plan_reports_its_retiming_and_keeps_the_limits() {
    let dir = scratch("plan");
    let fixed = json(&poe(&dir, &[&["plan", "--json"][..], &LINE].concat()));
    assert_eq!(fixed["timing"], "fixed");
    assert!(fixed["retiming"].is_null());
    let out =
        poe(&dir, &[&["plan", "--json", "--timing", "optimal", "--csv", "p.csv", "-o", "p.mcap"][..], &LINE].concat());
    let doc = json(&out);
    assert_eq!(doc["timing"], "optimal");
    let r = &doc["retiming"];
    let d = doc["duration_s"].as_f64().unwrap();
    assert!(
        (d - r["duration_s"].as_f64().unwrap()).abs() < 1e-12
            && d < 4.0
            && d > r["optimal_duration_s"].as_f64().unwrap()
    );
    assert_eq!(r["input_duration_s"], 4.0);
    for key in
        ["slowdown", "jerk_window_s", "stretch", "peak_jerk", "grid_points", "peak_ratios", "active", "unconstrained"]
    {
        assert!(!r[key].is_null(), "{key}");
    }
    assert_eq!(doc["within_limits"], true);
    check_csv_limits(&dir.join("p.csv"), &doc);
    assert!(dir.join("p.mcap").is_file());
    // The text says how it was timed.
    let text = String::from_utf8(poe(&dir, &[&["plan", "--timing", "optimal"][..], &LINE].concat()).stdout).unwrap();
    assert!(text.contains("Timing: optimal") && text.contains("jerk stage") && text.contains("binding:"), "{text}");
}

#[test]
fn a_plan_csv_retimes_from_a_file_and_from_stdin() {
    let dir = scratch("csv");
    json(&poe(&dir, &[&["plan", "--json", "--csv", "plan.csv"][..], &LINE].concat()));
    let from_file = json(&poe(&dir, &["retime", "plan.csv", "--json", "--csv", "fast.csv"]));
    assert_eq!(from_file["method"], "retime");
    assert_eq!(from_file["timing"], "optimal");
    assert_eq!(from_file["input"], "plan.csv");
    assert_eq!(from_file["retiming"]["input_duration_s"], 4.0);
    check_csv_limits(&dir.join("fast.csv"), &from_file);
    // The same optimum as planning with --timing optimal: the same joint path.
    let planned = json(&poe(&dir, &[&["plan", "--json", "--timing", "optimal"][..], &LINE].concat()));
    assert_eq!(from_file["retiming"]["optimal_duration_s"], planned["retiming"]["optimal_duration_s"]);
    let csv = fs::read_to_string(dir.join("plan.csv")).unwrap();
    let stdin = json(&poe_in(&dir, &["retime", "-", "--json"], Some(&csv)));
    assert_eq!(stdin["duration_s"], from_file["duration_s"]);
    // Positions only, no header: the same motion.
    let positions: String =
        csv.lines().skip(1).map(|l| l.split(',').skip(1).take(7).collect::<Vec<_>>().join(",") + "\n").collect();
    fs::write(dir.join("q.csv"), positions).unwrap();
    let bare = json(&poe(&dir, &["retime", "q.csv", "--json"]));
    assert_eq!(bare["duration_s"], from_file["duration_s"]);
    assert!(bare["retiming"]["input_duration_s"].is_null());
}

#[test]
fn bad_inputs_are_named_and_leave_no_file() {
    let dir = scratch("bad");
    fs::write(dir.join("bad.csv"), "0,0,0,0,0,0,0\n0,0,x,0,0,0,0\n").unwrap();
    fs::write(dir.join("narrow.csv"), "0,0,0\n1,1,1\n").unwrap();
    fs::write(dir.join("still.csv"), "0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n").unwrap();
    fs::write(dir.join("ok.csv"), "0,-0.3,0,0.6,0,-0.3,0\n0.2,-0.2,0,0.7,0,-0.3,0\n").unwrap();
    let cases: [(&[&str], &str); 6] = [
        (&["retime", "missing.csv"], "missing.csv"),
        (&["retime", "bad.csv"], "bad.csv: line 2 column 3: 'x' is not a number"),
        (&["retime", "narrow.csv"], "line 1 has 3 values: expected 7 joint positions"),
        (&["retime", "still.csv"], "does not move"),
        (&["retime", "ok.csv", "--velocity-scale", "2"], "--velocity-scale: must be in (0, 1], got 2"),
        (&["plan", "--to", "0.6,0.3,0.6", "--max-jerk", "10"], "--max-jerk: needs timing 'optimal'"),
    ];
    for (args, words) in cases {
        let out = poe(&dir, &[args, &["--csv", "out.csv", "-o", "out.mcap"]].concat());
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(words), "{args:?}: {}", stderr(&out));
    }
    let out = poe(&dir, &[&["plan", "--timing", "optimal", "--velocity-scale", "0"][..], &LINE].concat());
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--velocity-scale: must be in (0, 1], got 0"), "{}", stderr(&out));
    // Limits that gravity alone breaks: the task is infeasible (exit 1), where and which joint.
    let out = poe(
        &dir,
        &[&["plan", "--timing", "optimal", "--effort-scale", "0.05", "--csv", "out.csv"][..], &LINE].concat(),
    );
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(
        e.contains("no admissible speed at s = ")
            && e.contains("s of the input")
            && e.contains("effort limit of joint"),
        "{e}"
    );
    assert!(!dir.join("out.csv").exists() && !dir.join("out.mcap").exists());
}
