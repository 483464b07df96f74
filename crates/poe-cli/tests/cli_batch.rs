//! `poe tasks generate` and `poe batch` end to end on the real binary (#21): a mixed generated
//! set (nr, si-poe, csa; some infeasible on purpose), failures counted in the exit code and the
//! message, the JSON summary, a killed batch resumed to the same tables, bad input.

mod common;
use common::poe_in;
use std::path::Path;
use std::process::{Command, Stdio};

fn run(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let o = poe_in(dir, args, None);
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

fn generate(dir: &Path, count: &str) {
    let (code, out, err) = run(
        dir,
        &[
            "tasks",
            "generate",
            "--count",
            count,
            "--seed",
            "4",
            "--obstacles",
            "1",
            "--method",
            "nr,si-poe,csa",
            "--infeasible",
            "0.2",
            "-o",
            "tasks.jsonl",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains(&format!("wrote {count} tasks")), "{out}");
}

#[test]
fn generate_then_batch_with_failures_counted() {
    let dir = tempfile::tempdir().unwrap();
    generate(dir.path(), "12");
    let again = tempfile::tempdir().unwrap();
    generate(again.path(), "12");
    let a = std::fs::read(dir.path().join("tasks.jsonl")).unwrap();
    assert_eq!(a, std::fs::read(again.path().join("tasks.jsonl")).unwrap(), "a seed gives one file");
    assert_eq!(String::from_utf8(a).unwrap().lines().count(), 12);

    let (code, out, err) = run(dir.path(), &["batch", "tasks.jsonl", "-o", "out", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out} {err}"));
    let failed = v["infeasible"].as_u64().unwrap() + v["timeout"].as_u64().unwrap() + v["error"].as_u64().unwrap();
    assert!(failed > 0, "the generated set has infeasible tasks: {v}");
    assert_eq!(code, 1, "failed tasks give exit code 1: {err}");
    assert!(err.contains(&format!("error: {failed} of 12 tasks failed")), "{err}");
    assert_eq!(v["tasks"], 12);
    assert_eq!(v["ok"].as_u64().unwrap() + failed, 12);
    for f in ["summary.parquet", "trajectories.parquet"] {
        assert!(dir.path().join("out").join(f).is_file(), "{f}");
    }
    let plans = std::fs::read_dir(dir.path().join("out/plans")).unwrap().count() as u64;
    assert_eq!(plans, v["ok"].as_u64().unwrap());

    // The same run again: everything resumed, the same trajectory table.
    let before = std::fs::read(dir.path().join("out/trajectories.parquet")).unwrap();
    let (code, out, _) = run(dir.path(), &["batch", "tasks.jsonl", "-o", "out", "--json", "--jobs", "1"]);
    assert_eq!(code, 1);
    let w: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(w["resumed"], 12);
    assert_eq!(std::fs::read(dir.path().join("out/trajectories.parquet")).unwrap(), before);
}

#[test]
fn a_killed_batch_resumes_to_the_same_tables() {
    let dir = tempfile::tempdir().unwrap();
    generate(dir.path(), "16");
    let (_, _, _) = run(dir.path(), &["batch", "tasks.jsonl", "-o", "full", "--jobs", "1"]);
    let mut child = Command::new(common::POE)
        .args(["batch", "tasks.jsonl", "-o", "killed", "--jobs", "1"])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once some tasks are recorded (or when it is done, on a fast machine).
    let tasks = dir.path().join("killed/tasks");
    let t0 = std::time::Instant::now();
    loop {
        let n = std::fs::read_dir(&tasks)
            .map(|d| d.filter(|e| e.as_ref().is_ok_and(|e| e.path().extension().is_some_and(|x| x == "json"))).count())
            .unwrap_or(0);
        if n >= 3 || t0.elapsed().as_secs() > 60 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    let (code, out, err) = run(dir.path(), &["batch", "tasks.jsonl", "-o", "killed", "--json"]);
    assert!(code == 0 || code == 1, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["resumed"].as_u64().unwrap() >= 1, "nothing was resumed: {v}");
    let read = |d: &str| std::fs::read(dir.path().join(d).join("trajectories.parquet")).unwrap();
    assert_eq!(read("killed"), read("full"), "the resumed batch's trajectories differ");
}

#[test]
fn bad_task_files_and_flags_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.jsonl"), "{\"id\": \"a\", \"pat\": \"x.toml\"}\n").unwrap();
    let (code, out, err) = run(dir.path(), &["batch", "bad.jsonl", "-o", "out"]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(err.starts_with("error: bad.jsonl line 1: unknown field `pat`"), "{err}");
    let (code, _, err) = run(dir.path(), &["batch", "missing.jsonl", "-o", "out"]);
    assert_eq!(code, 2);
    assert!(err.contains("missing.jsonl"), "{err}");
    let (code, _, err) = run(dir.path(), &["batch", "bad.jsonl", "-o", "out", "--task-timeout", "-1"]);
    assert_eq!(code, 2);
    assert!(err.contains("--task-timeout"), "{err}");
    let (code, _, err) = run(dir.path(), &["tasks", "generate", "--method", "rrt", "-o", "t.jsonl"]);
    assert_eq!(code, 2);
    assert!(err.contains("rrt"), "{err}");
    assert!(!dir.path().join("t.jsonl").exists());
}

#[test]
fn mcap_files_are_on_by_default_and_no_mcap_turns_them_off() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = run(dir.path(), &["tasks", "generate", "--count", "3", "--method", "nr", "-o", "t.jsonl"]);
    assert_eq!(code, 0, "{err}");
    let plans = |d: &str| std::fs::read_dir(dir.path().join(d).join("plans")).unwrap().count();
    for (out, flags, want) in [("a", vec![], 3), ("b", vec!["--no-mcap"], 0), ("c", vec!["--no-mcap", "--mcap"], 3)] {
        let mut args = vec!["batch", "t.jsonl", "-o", out];
        args.extend(flags);
        let (code, _, err) = run(dir.path(), &args);
        assert_eq!(code, 0, "{err}");
        assert_eq!(plans(out), want, "{args:?}");
        assert!(dir.path().join(out).join("trajectories.parquet").is_file());
    }
}
