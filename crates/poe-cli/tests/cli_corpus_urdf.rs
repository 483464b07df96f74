//! Hostile URDF files end to end (#14): each case runs the real `poe` binary (`model`, `fk` or
//! `plan … -o out.mcap`) on one input and checks the exit code, the first stderr line (`error:
//! --urdf FILE: <what is wrong, where>`), an empty stdout on error, and every file of the case's
//! directory afterwards: inputs byte-identical, no output or temporary file left by a failure.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

mod common;
const SAWYER_URDF: &str = include_str!("../../../assets/sawyer.urdf");

/// A minimal 2-link arm (line numbers as in poe-io's tests/urdf_hostile.rs).
#[path = "../../../tests/support/urdf_arm.rs"]
mod urdf_arm;
use urdf_arm::{ARM, arm, arm_plus};

/// Which command a case runs on its input `in.urdf` (or `-`).
#[derive(Clone, Copy)]
enum Cmd {
    Model,
    Fk,
    Plan,
}

struct Case {
    name: &'static str,
    input: String,
    cmd: Cmd,
    /// The document on stdin (`--urdf -`) instead of in `in.urdf`.
    stdin: bool,
    code: i32,
    /// Words of the first stderr line (error cases) or of stdout (success).
    words: Vec<String>,
}

fn err(name: &'static str, input: impl Into<String>, cmd: Cmd, words: &[&str]) -> Case {
    Case { name, input: input.into(), cmd, stdin: false, code: 2, words: words.iter().map(|w| w.to_string()).collect() }
}

fn ok(name: &'static str, input: impl Into<String>, cmd: Cmd, words: &[&str]) -> Case {
    Case { code: 0, ..err(name, input, cmd, words) }
}

fn stdin(mut c: Case) -> Case {
    c.stdin = true;
    c
}

fn cases() -> Vec<Case> {
    use Cmd::*;
    let deep = format!("<robot name=\"deep\">{}{}</robot>", "<a>".repeat(12_500), "</a>".repeat(12_500));
    let cycle = "<robot name=\"c\">\n<link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>\n<joint name=\"ab\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint>\n<joint name=\"bc\" type=\"revolute\"><parent link=\"b\"/><child link=\"c\"/></joint>\n<joint name=\"ca\" type=\"revolute\"><parent link=\"c\"/><child link=\"a\"/></joint>\n</robot>";
    let laughs = "<?xml version=\"1.0\"?>\n<!DOCTYPE r [<!ENTITY a \"aaaaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;\">]>\n<robot name=\"&b;\"/>";
    vec![
        err("empty", "", Model, &["is empty"]),
        err("whitespace", " \n\t\n", Fk, &["is empty"]),
        err("not XML", "hello, robot\n", Model, &["is not XML: it starts with 'h' at line 1, column 1"]),
        err(
            "truncated",
            ARM.lines().take(15).collect::<Vec<_>>().join("\n"),
            Plan,
            &["ends before the <joint> element opened at line 13 is closed"],
        ),
        err(
            "other root",
            "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"/>",
            Model,
            &["has no <robot> element (the root element is <sdf> at line 2)"],
        ),
        err(
            "xacro stub",
            "<robot name=\"ur3\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n  <xacro:include filename=\"ur3.xacro\"/>\n</robot>",
            Model,
            &["defines no links", "xacro"],
        ),
        err(
            "undeclared xacro prefix",
            arm_plus("<xacro:property name=\"pi\" value=\"3.14\"/>"),
            Fk,
            &["namespace prefix 'xacro:' at line 20, column 2"],
        ),
        err(
            "duplicate link",
            arm_plus("  <link name=\"l1\"/>"),
            Model,
            &["link 'l1' is defined twice (lines 4 and 20)"],
        ),
        err(
            "duplicate joint",
            arm("name=\"j2\"", "name=\"j1\""),
            Plan,
            &["joint 'j1' is defined twice (lines 6 and 13)"],
        ),
        err("cycle", cycle, Model, &["the joints form a cycle: a → b → c → a"]),
        err(
            "two parents",
            arm_plus("  <joint name=\"j3\" type=\"fixed\"><parent link=\"base\"/><child link=\"l2\"/></joint>"),
            Fk,
            &["link 'l2' has two parent joints, 'j2' (line 13) and 'j3' (line 20)"],
        ),
        err(
            "unknown parent link",
            arm("<parent link=\"base\"/>", "<parent link=\"bse\"/>"),
            Plan,
            &["joint 'j1': the parent link 'bse' (line 8) is not defined (did you mean 'base'?)"],
        ),
        err(
            "joint without child",
            arm("<child link=\"l2\"/>", ""),
            Model,
            &["joint 'j2' (line 13) has no <child> element"],
        ),
        err(
            "negative mass",
            arm("<mass value=\"1\"/>", "<mass value=\"-1\"/>"),
            Plan,
            &["link 'l1' (link 0) has unusable inertial data", "kinematics only"],
        ),
        ok("negative inertia", arm("ixx=\"0.01\"", "ixx=\"-0.01\""), Model, &["l1"]),
        err(
            "negative velocity",
            arm("velocity=\"2\"", "velocity=\"-2\""),
            Plan,
            &["joint 'j1': <limit velocity=\"-2\"> at line 11 is negative"],
        ),
        err(
            "negative effort",
            arm("effort=\"5\"", "effort=\"-5\""),
            Fk,
            &["joint 'j2': <limit effort=\"-5\"> at line 18 is negative"],
        ),
        err(
            "lower above upper",
            arm("lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\""),
            Model,
            &["<limit> at line 11 has lower = 1 above upper = -1"],
        ),
        err(
            "unknown joint type",
            arm("type=\"revolute\"", "type=\"revolut\""),
            Model,
            &["joint 'j1' (line 6) has the unknown type 'revolut' (did you mean 'revolute'?)"],
        ),
        err(
            "origin with 2 numbers",
            arm("xyz=\"0 0 0.1\" rpy", "xyz=\"1 2\" rpy"),
            Fk,
            &["<origin xyz=\"1 2\"> at line 7: expected 3 numbers, found 2"],
        ),
        err("origin abc", arm("xyz=\"0 0 0.3\"", "xyz=\"abc 0 0\""), Model, &["at line 14: 'abc' is not a number"]),
        err(
            "origin 1e400",
            arm("xyz=\"0 0 0.3\"", "xyz=\"0 0 1e400\""),
            Plan,
            &["<origin xyz=\"0 0 1e400\"> at line 14 is not a finite number"],
        ),
        err(
            "mass nan",
            arm("<mass value=\"1\"/>", "<mass value=\"nan\"/>"),
            Model,
            &["<mass value=\"nan\"> at line 4 is not a finite number"],
        ),
        // Read as Pinocchio and urdfdom read it: the joint moves on its own (a note says so).
        ok(
            "mimic of an unknown joint",
            arm("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 1 0\"/><mimic joint=\"nope\"/>"),
            Model,
            &["j1", "j2"],
        ),
        err("billion laughs", laughs, Model, &["<!DOCTYPE> declaration at line 2"]),
        err("12 500-deep nesting", deep, Plan, &["elements nested deeper than 256 levels (line 1)"]),
        err(
            "unbound prefix (RustyXML panicked)",
            "<i xmlns=\" \":=\"\"/>",
            Model,
            &["is not well-formed XML", "line 1, column 13"],
        ),
        stdin(err(
            "truncated on stdin",
            ARM.lines().take(15).collect::<Vec<_>>().join("\n"),
            Model,
            &["--urdf -: ends before the <joint> element opened at line 13"],
        )),
        // Valid controls.
        ok("minimal arm", ARM, Model, &["j1", "j2"]),
        ok("minimal arm FK, CRLF and BOM", format!("\u{feff}{}", ARM.replace('\n', "\r\n")), Fk, &[]),
        ok(
            "unknown elements",
            arm_plus("<gazebo reference=\"l1\"><material>Gazebo/Red</material></gazebo>"),
            Model,
            &["j1"],
        ),
        stdin(ok("sawyer on stdin", SAWYER_URDF, Model, &["right_j6"])),
        ok("sawyer plan", SAWYER_URDF, Plan, &[]),
    ]
}

fn args(cmd: Cmd, urdf: &str, dof: usize) -> Vec<String> {
    let mut a: Vec<String> = match cmd {
        Cmd::Model => vec!["model".into()],
        Cmd::Fk => vec!["fk".into(), "--joints".into(), vec!["0.3"; dof].join(",")],
        Cmd::Plan => ["plan", "--to", "0.6,0.3,0.6", "--duration", "5", "--dt", "0.1", "-o", "out.mcap"]
            .map(String::from)
            .to_vec(),
    };
    a.extend(["--urdf".to_string(), urdf.to_string()]);
    a
}

fn run(dir: &Path, args: &[String], stdin: Option<&str>) -> Output {
    common::poe_in(dir, args, stdin)
}

fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.file_name().to_string_lossy().into_owned(), fs::read(e.path()).unwrap())
        })
        .collect()
}

#[test]
fn hostile_urdfs_end_in_one_clear_line_and_leave_the_files_alone() {
    let root: PathBuf = std::env::temp_dir().join(format!("poe-corpus-urdf-{}", std::process::id()));
    let _ = fs::remove_dir_all(&root);
    let cases = cases();
    assert!(cases.iter().filter(|c| c.code != 0).count() >= 25);
    let mut failures = Vec::new();
    for (k, c) in cases.iter().enumerate() {
        let dir = root.join(format!("case{k:02}"));
        fs::create_dir_all(&dir).unwrap();
        let urdf = if c.stdin {
            "-".to_string()
        } else {
            fs::write(dir.join("in.urdf"), &c.input).unwrap();
            "in.urdf".to_string()
        };
        let before = snapshot(&dir);
        let dof = if c.input.contains("right_j6") { 7 } else { 2 };
        let started = Instant::now();
        let out = run(&dir, &args(c.cmd, &urdf, dof), c.stdin.then_some(c.input.as_str()));
        let elapsed = started.elapsed();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        let first = stderr.lines().next().unwrap_or("");
        let after = snapshot(&dir);
        let mut wrong = Vec::new();
        if out.status.code() != Some(c.code) {
            wrong.push(format!("exit {:?}, expected {}", out.status.code(), c.code));
        }
        if elapsed > Duration::from_secs(20) {
            wrong.push(format!("took {elapsed:?}"));
        }
        if c.code != 0 {
            let prefix = format!("error: --urdf {urdf}: ");
            if !first.starts_with(&prefix) || !c.words.iter().all(|w| first.contains(w.as_str())) {
                wrong.push(format!("first stderr line {first:?}, expected {prefix:?} and {:?}", c.words));
            }
            if !stdout.is_empty() {
                wrong.push(format!("stdout not empty: {stdout:?}"));
            }
            if after != before {
                wrong.push(format!("files changed: {:?} → {:?}", before.keys(), after.keys()));
            }
        } else {
            if !c.words.iter().all(|w| stdout.contains(w.as_str())) {
                wrong.push(format!("stdout lacks {:?}: {stdout}", c.words));
            }
            // The inputs are untouched; a plan adds exactly its output file.
            let mut expected: Vec<&str> = before.keys().map(String::as_str).collect();
            if matches!(c.cmd, Cmd::Plan) {
                expected.push("out.mcap");
                expected.sort();
            }
            let got: Vec<&str> = after.keys().map(String::as_str).collect();
            if got != expected || before.iter().any(|(k, v)| after.get(k) != Some(v)) {
                wrong.push(format!("files afterwards {got:?}, expected {expected:?} with the inputs unchanged"));
            }
        }
        if !wrong.is_empty() {
            failures.push(format!("{}: {}\n  stderr: {}", c.name, wrong.join("; "), stderr.trim_end()));
        }
    }
    fs::remove_dir_all(&root).unwrap();
    assert!(failures.is_empty(), "{} of {} cases:\n{}", failures.len(), cases.len(), failures.join("\n"));
    println!("corpus urdf: {} cases passed", cases.len());
}
