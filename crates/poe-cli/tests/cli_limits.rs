//! `poe plan --strict-limits`, `poe simulate --strict-limits` and `poe simulate --saturate` (#17
//! items 3 and 4), through the real binary: an over-limit plan is refused with exit code 1 and a
//! message naming the sample, time, joint, quantity, value and limit, and no output file exists
//! afterwards (a pre-existing one is left byte-identical); without the flag it is written and the
//! text says it is not executable; saturated actuators apply at most the effort limits.

use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const POE: &str = env!("CARGO_BIN_EXE_poe");
const BENT: &str = "0,-0.3,0,0.6,0,-0.3,0";
/// The Sawyer's effort limits [N·m] (assets/sawyer.urdf).
const EFFORT: [f64; 7] = [80.0, 80.0, 40.0, 40.0, 9.0, 9.0, 9.0];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("poe-limits-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

fn poe(dir: &Path, args: &[&str]) -> Output {
    Command::new(POE).args(args).current_dir(dir).output().expect("cannot start poe")
}

/// The line of the README's examples from a bent start over `duration` s (dt 10 ms).
fn line(duration: &'static str) -> Vec<&'static str> {
    vec!["--to", "0.6,0.3,0.6", "--start-joints", BENT, "--duration", duration, "--dt", "0.01"]
}

fn args<'a>(head: &[&'a str], task: &[&'a str], tail: &[&'a str]) -> Vec<&'a str> {
    head.iter().chain(task).chain(tail).copied().collect()
}

/// Every file in `dir` (name, bytes), sorted.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), fs::read(e.path()).unwrap()))
        .collect();
    v.sort();
    v
}

fn json_of(out: &Output) -> Value {
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// The number that follows `word ` in `text`.
fn number_after(text: &str, word: &str) -> f64 {
    let rest =
        &text[text.find(&format!("{word} ")).unwrap_or_else(|| panic!("{word:?} not in {text:?}")) + word.len()..];
    rest.split_whitespace().next().unwrap().parse().unwrap_or_else(|_| panic!("no number after {word:?}: {text:?}"))
}

/// The refusal's first stderr line names every field of `v` (the non-strict run's
/// "first_limit_violation"): sample, time, joint and its name, quantity, value (4 significant
/// digits), limit and unit; and says nothing was written.
fn names_the_violation(line: &str, what: &str, v: &Value) {
    assert!(line.starts_with(&format!("error: --strict-limits: the {what} is not executable as is: ")), "{line}");
    let (q, unit) = (v["quantity"].as_str().unwrap(), v["unit"].as_str().unwrap());
    for part in [
        format!("joint {} ({}) {q} ", v["joint"], v["joint_name"].as_str().unwrap()),
        format!("(sample {})", v["sample"]),
        format!("at t = {} s", v["t"].as_f64().unwrap()),
        format!(" {unit} "),
        "nothing was written".to_string(),
    ] {
        assert!(line.contains(&part), "{line:?} lacks {part:?}");
    }
    let value = v["value"].as_f64().unwrap();
    assert!((number_after(line, q) - value).abs() <= 5e-4 * value, "{line} vs {value}");
    let limit = v["limit"].as_f64().unwrap();
    assert!((number_after(line, "its limit") - limit).abs() <= 5e-4 * limit, "{line} vs {limit}");
}

#[test]
fn plan_strict_limits_refuses_an_over_limit_plan_and_writes_nothing() {
    let d = scratch("plan");
    let fast = line("0.5");
    // Without the flag: exit 0, the violation in the JSON, files written.
    let loose = json_of(&poe(&d, &args(&["plan", "--method", "nr"], &fast, &["--json"])));
    assert_eq!(loose["within_limits"], false);
    let v = loose["first_limit_violation"].clone();
    assert_eq!(v["quantity"], "velocity", "{v}");
    assert!(v["value"].as_f64().unwrap() > v["limit"].as_f64().unwrap(), "{v}");
    // With it, every output flag at once, over a pre-existing MCAP file.
    fs::write(d.join("old.mcap"), "OLD").unwrap();
    let before = snapshot(&d);
    let outputs = ["-o", "old.mcap", "--csv", "new.csv", "--report", "new.svg"];
    let out = poe(&d, &args(&["plan", "--method", "nr", "--strict-limits"], &fast, &outputs));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(out.stdout.is_empty(), "text output on a refusal");
    names_the_violation(stderr.lines().next().unwrap_or(""), "plan", &v);
    assert_eq!(snapshot(&d), before, "a file was written or changed");
    // --json: the refusal's fields on stdout, the same as the loose run's.
    let out = poe(&d, &args(&["plan", "--method", "nr", "--strict-limits", "--json"], &fast, &["--csv", "new.csv"]));
    assert_eq!(out.status.code(), Some(1));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (&doc["reason"], &doc["first_limit_violation"], &doc["schema_version"]),
        (&"limits_exceeded".into(), &v, &1.into())
    );
    let first = String::from_utf8_lossy(&out.stderr).lines().next().unwrap_or("").to_string();
    assert_eq!(first, format!("error: {}", doc["error"].as_str().unwrap()));
    // -o -: nothing at all on stdout.
    let out = poe(&d, &args(&["plan", "--method", "nr", "--strict-limits"], &fast, &["-o", "-"]));
    assert_eq!((out.status.code(), out.stdout.len()), (Some(1), 0));
    assert_eq!(snapshot(&d), before);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn without_strict_limits_an_over_limit_plan_is_written_and_called_not_executable() {
    let d = scratch("loose");
    let out = poe(&d, &args(&["plan", "--method", "nr"], &line("0.5"), &["--csv", "p.csv"]));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let verdict = stdout.lines().find(|l| l.starts_with("NOT EXECUTABLE AS IS: joint ")).expect(&stdout);
    assert!(verdict.contains("the plan was written anyway") && verdict.contains("--strict-limits"), "{verdict}");
    assert!(fs::read_to_string(d.join("p.csv")).unwrap().starts_with("t,q1"));
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn strict_limits_changes_nothing_for_a_plan_within_the_limits() {
    let d = scratch("within");
    let slow = line("4");
    let strict =
        json_of(&poe(&d, &args(&["plan", "--method", "nr", "--strict-limits"], &slow, &["--json", "--csv", "a.csv"])));
    let loose = json_of(&poe(&d, &args(&["plan", "--method", "nr"], &slow, &["--json", "--csv", "b.csv"])));
    assert_eq!((&strict["within_limits"], &strict["first_limit_violation"]), (&Value::Bool(true), &Value::Null));
    assert_eq!(strict["final_joints"], loose["final_joints"]);
    assert_eq!(fs::read(d.join("a.csv")).unwrap(), fs::read(d.join("b.csv")).unwrap());
    let text = poe(&d, &args(&["plan", "--method", "nr", "--strict-limits"], &slow, &[]));
    assert!(!String::from_utf8_lossy(&text.stdout).contains("NOT EXECUTABLE"));
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn simulate_strict_limits_refuses_an_over_limit_reference_and_writes_nothing() {
    let d = scratch("simulate");
    let fast = line("0.5");
    let loose = json_of(&poe(&d, &args(&["simulate", "--controller", "ctc"], &fast, &["--json"])));
    let v = loose["reference_first_limit_violation"].clone();
    assert!(v.is_object(), "{loose}");
    assert_eq!(loose["plan"]["within_limits"], false);
    fs::write(d.join("old.csv"), "OLD").unwrap();
    let before = snapshot(&d);
    let outputs = ["-o", "new.mcap", "--csv", "old.csv", "--report", "new.svg"];
    let out = poe(&d, &args(&["simulate", "--controller", "ctc", "--strict-limits"], &fast, &outputs));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(out.stdout.is_empty());
    names_the_violation(stderr.lines().next().unwrap_or(""), "reference plan", &v);
    assert_eq!(snapshot(&d), before, "a file was written or changed");
    // Without the flag the text says so, and simulates.
    let out = poe(&d, &args(&["simulate", "--controller", "ctc"], &fast, &[]));
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("NOT EXECUTABLE AS IS: the reference plan's joint "));
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn saturate_needs_the_ctc_controller() {
    let d = scratch("none");
    let out = poe(&d, &["simulate", "--controller", "none", "--saturate", "--csv", "x.csv"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.starts_with("error: --saturate: applies to controller ctc only"), "{stderr}");
    assert!(snapshot(&d).is_empty());
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn saturated_actuators_apply_at_most_the_effort_limits() {
    let d = scratch("saturate");
    let fast = line("0.3");
    let free = json_of(&poe(&d, &args(&["simulate", "--controller", "ctc"], &fast, &["--json"])));
    let out = poe(&d, &args(&["simulate", "--controller", "ctc", "--saturate"], &fast, &["--json", "--csv", "s.csv"]));
    let sat = json_of(&out);
    assert!(free["max_torque_ratio"].as_f64().unwrap() > 1.2, "{}", free["max_torque_ratio"]);
    assert_eq!((&free["saturate"], &free["saturated_samples"]), (&Value::Bool(false), &0.into()));
    assert_eq!(sat["saturate"], true);
    assert!(sat["max_torque_ratio"].as_f64().unwrap() <= 1.0);
    assert!(sat["saturated_samples"].as_u64().unwrap() > 0 && !sat["saturated_joints"].as_array().unwrap().is_empty());
    let applied: Vec<f64> = sat["max_torque"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let commanded: Vec<f64> =
        sat["max_commanded_torque"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    for i in 0..7 {
        assert!(
            applied[i] <= EFFORT[i] && applied[i] <= commanded[i],
            "joint {}: {} {}",
            i + 1,
            applied[i],
            commanded[i]
        );
        let clipped = sat["saturated_joints"].as_array().unwrap().contains(&(i + 1).into());
        assert_eq!(clipped, commanded[i] > EFFORT[i], "joint {}", i + 1);
    }
    // The CSV's torque columns are the applied, clipped torque.
    let csv = fs::read_to_string(d.join("s.csv")).unwrap();
    for row in csv.lines().skip(1) {
        let x: Vec<f64> = row.split(',').map(|s| s.parse().unwrap()).collect();
        for i in 0..7 {
            assert!(x[1 + 21 + i].abs() <= EFFORT[i], "{row}");
        }
    }
    assert!(sat["max_position_error_m"].as_f64().unwrap() > free["max_position_error_m"].as_f64().unwrap());
    let text = poe(&d, &args(&["simulate", "--controller", "ctc", "--saturate"], &fast, &[]));
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("TORQUE CLIPPED at ") && text.contains("commanded |τ|"), "{text}");
    fs::remove_dir_all(&d).unwrap();
}
