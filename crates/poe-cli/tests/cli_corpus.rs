//! The robustness corpus of #14: hostile flags, TOML, input files, size limits and output files,
//! each run through the real `poe` binary in a fresh directory, with
//! - the expected exit code;
//! - the expected words on the **first** line of stderr, which starts with `error: ` (at most one
//!   more line follows, a short hint), and a short stderr (no echoed input);
//! - nothing on stdout for a failure;
//! - the expected state of **every** file in the directory afterwards: each pre-existing file
//!   byte-identical with its mode and kind (device, FIFO, symlink) unless the case says it was
//!   written, no other file created, no temporary or backup file left.
//!
//! The MCAP and URDF families have their own tables (cli_corpus_mcap.rs, cli_corpus_urdf.rs);
//! cli_robustness.rs holds the older bad-file table of `plan` and `simulate`, cli_outputs.rs the
//! signal cases.

use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const POE: &str = env!("CARGO_BIN_EXE_poe");
const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");
const LINE: &str =
    "duration = 1.0\ndt = 0.1\nstart_joints = [0, -0.3, 0, 0.6, 0, -0.3, 0]\n[line]\nto = [0.85, 0.25, 0.45]\n";
const BEZIER: &str =
    "duration = 1.0\ndt = 0.5\n[bezier]\ncontrol_points = [[0.986, 0.1517, 0.317], [0.9, 0.3, 0.45]]\n";
const SPHERE: &str = "[[obstacle]]\nshape = \"sphere\"\ncenter = [0.5, 0.0, 0.3]\nradius = 0.1\n";
/// A fast NR task from a bent posture: 11 samples.
const TASK: [&str; 8] =
    ["--to", "0.85,0.25,0.45", "--start-joints", "0,-0.3,0,0.6,0,-0.3,0", "--duration", "1", "--dt", "0.1"];

/// What a file looks like: kind, mode and (for regular files and links) contents.
#[derive(Clone, Debug, PartialEq)]
struct State {
    kind: &'static str,
    mode: u32,
    bytes: Vec<u8>,
}

fn state(path: &Path) -> State {
    let m = fs::symlink_metadata(path).unwrap();
    let t = m.file_type();
    let (kind, bytes) = if t.is_symlink() {
        ("symlink", fs::read_link(path).unwrap().into_os_string().into_encoded_bytes())
    } else if t.is_file() {
        ("file", fs::read(path).unwrap())
    } else if t.is_dir() {
        ("dir", Vec::new())
    } else if t.is_fifo() {
        ("fifo", Vec::new())
    } else if t.is_char_device() {
        ("char device", m.rdev().to_le_bytes().to_vec())
    } else {
        ("other", Vec::new())
    };
    State { kind, mode: m.mode() & 0o7777, bytes }
}

fn snapshot(dir: &Path) -> BTreeMap<String, State> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.file_name().to_string_lossy().into_owned(), state(&e.path()))
        })
        .collect()
}

/// What a case expects of a file afterwards, besides "unchanged".
enum After {
    /// Written by the run: a regular file that starts with these bytes.
    Written(&'static [u8]),
    /// Still of this kind (write-through outputs: devices, FIFOs), contents not compared.
    Kind(&'static str),
    /// Gone (e.g. a stale temporary file of a dead process).
    Removed,
}

struct Case {
    name: &'static str,
    /// Arguments; `{d}` is replaced by the case's directory.
    args: Vec<String>,
    stdin: Option<Vec<u8>>,
    code: i32,
    /// Words the first stderr line must contain (for exit code 0: none).
    words: Vec<&'static str>,
    /// Creates the case's files in its directory (besides the common inputs).
    setup: Box<dyn Fn(&Path)>,
    after: Vec<(&'static str, After)>,
    /// Skip (with a note) unless this holds, e.g. running as root for mknod.
    needs: Option<fn() -> bool>,
}

fn case(name: &'static str, args: &[&str], code: i32, words: &[&'static str]) -> Case {
    Case {
        name,
        args: args.iter().map(|s| s.to_string()).collect(),
        stdin: None,
        code,
        words: words.to_vec(),
        setup: Box::new(|_| {}),
        after: Vec::new(),
        needs: None,
    }
}

impl Case {
    fn setup(mut self, f: impl Fn(&Path) + 'static) -> Case {
        self.setup = Box::new(f);
        self
    }
    fn stdin(mut self, bytes: Vec<u8>) -> Case {
        self.stdin = Some(bytes);
        self
    }
    fn after(mut self, name: &'static str, a: After) -> Case {
        self.after.push((name, a));
        self
    }
    fn needs(mut self, f: fn() -> bool) -> Case {
        self.needs = Some(f);
        self
    }
}

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

fn put(dir: &Path, name: &str, text: &str) {
    fs::write(dir.join(name), text).unwrap();
}

fn mknod(path: &Path, major: u32, minor: u32) {
    let ok = Command::new("mknod").arg(path).args(["c", &major.to_string(), &minor.to_string()]).status();
    assert!(ok.is_ok_and(|s| s.success()), "mknod {}", path.display());
}

fn mkfifo(path: &Path) {
    assert!(Command::new("mkfifo").arg(path).status().unwrap().success());
}

/// The inputs every case directory starts with.
fn common_inputs(d: &Path) {
    put(d, "line.toml", LINE);
    put(d, "bezier.toml", BEZIER);
    put(d, "sphere.toml", SPHERE);
    fs::copy(format!("{ASSETS}/sawyer.urdf"), d.join("sawyer.urdf")).unwrap();
    put(d, "old.mcap", "OLD MCAP\n");
    put(d, "old.csv", "OLD CSV\n");
}

fn run_case(root: &Path, c: &Case) -> Result<(), String> {
    let d = root.join(c.name.replace([' ', '/'], "_"));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    common_inputs(&d);
    (c.setup)(&d);
    let before = snapshot(&d);
    let dir = d.to_str().unwrap();
    let args: Vec<String> = c.args.iter().map(|a| a.replace("{d}", dir)).collect();
    let mut child = Command::new(POE)
        .args(&args)
        .current_dir(&d)
        .stdin(if c.stdin.is_some() { Stdio::piped() } else { Stdio::null() })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    if let Some(bytes) = &c.stdin {
        let mut pipe = child.stdin.take().unwrap();
        let bytes = bytes.clone();
        // A writer thread: poe may stop reading early (the cap), which closes the pipe.
        std::thread::spawn(move || {
            let _ = pipe.write_all(&bytes);
        });
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let first = stderr.lines().next().unwrap_or("");
    let mut problems = Vec::new();
    if out.status.code() != Some(c.code) {
        problems.push(format!("exit code {:?}, expected {}", out.status.code(), c.code));
    }
    if c.code != 0 {
        if !out.stdout.is_empty() {
            problems.push(format!("stdout not empty: {}", String::from_utf8_lossy(&out.stdout)));
        }
        if !first.starts_with("error: ") {
            problems.push("the first stderr line does not start with 'error: '".into());
        }
        let lines = stderr.lines().filter(|l| !l.starts_with("note: ") && !l.starts_with("warning: ")).count();
        if lines > 2 {
            problems.push(format!("{lines} stderr lines, at most 2 (error + hint)"));
        }
        if stderr.len() > 2000 {
            problems.push(format!("stderr is {} bytes (echoed input?)", stderr.len()));
        }
    }
    for w in &c.words {
        let w = w.replace("{d}", dir);
        if !first.contains(&w) {
            problems.push(format!("first line lacks {w:?}"));
        }
    }
    let after = snapshot(&d);
    for (name, old) in &before {
        match (c.after.iter().find(|(n, _)| n == name).map(|(_, a)| a), after.get(name)) {
            (None, Some(new)) if new != old => problems.push(format!("{name} changed: {old:?} -> {:?}", new.kind)),
            (None, None) => problems.push(format!("{name} was removed")),
            (Some(After::Removed), Some(_)) => problems.push(format!("{name} should have been removed")),
            (Some(After::Kind(k)), Some(new)) if new.kind != *k => {
                problems.push(format!("{name} is a {}, should still be a {k}", new.kind))
            }
            (Some(After::Written(head)), Some(new)) if new.kind != "file" || !new.bytes.starts_with(head) => {
                problems.push(format!("{name} was not written as expected"))
            }
            _ => {}
        }
    }
    for name in after.keys().filter(|n| !before.contains_key(*n)) {
        let expected = c.after.iter().any(|(n, a)| n == name && matches!(a, After::Written(_)));
        if !expected {
            problems.push(format!("file left behind: {name}"));
        }
    }
    for (name, a) in &c.after {
        if matches!(a, After::Written(_)) && !after.contains_key(*name) {
            problems.push(format!("{name} was not written"));
        }
    }
    let _ = fs::remove_dir_all(&d);
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{}: {}\n  args {args:?}\n  stderr: {stderr}", c.name, problems.join("; ")))
    }
}

fn run_all(name: &str, cases: Vec<Case>) -> usize {
    let root = std::env::temp_dir().join(format!("poe-corpus-{}-{name}", std::process::id()));
    fs::create_dir_all(&root).unwrap();
    let mut failures = Vec::new();
    let mut ran = 0;
    for c in &cases {
        if let Some(needs) = c.needs
            && !needs()
        {
            eprintln!("note: skipping {} (needs root)", c.name);
            continue;
        }
        ran += 1;
        if let Err(e) = run_case(&root, c) {
            failures.push(e);
        }
    }
    let _ = fs::remove_dir_all(&root);
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
    println!("corpus {name}: {ran} of {} cases ran and passed", cases.len());
    ran
}

fn with<'a>(base: &[&'a str], more: &[&'a str]) -> Vec<&'a str> {
    base.iter().chain(more).copied().collect()
}

const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

#[test]
fn flags_are_refused_in_one_line() {
    let plan_task =
        |more: &[&'static str]| with(&["plan", "--to", "0.85,0.25,0.45", "--duration", "1", "--dt", "0.1"], more);
    let cases = vec![
        case("unknown flag", &["plan", "--bogus"], 2, &["unexpected argument '--bogus' found"]),
        case("misspelt flag", &["plan", "--durtion", "3"], 2, &["a similar argument exists: '--duration'"]),
        case(
            "unknown command",
            &["plann"],
            2,
            &["unrecognized subcommand 'plann'", "similar subcommand exists: 'plan'"],
        ),
        case("no command", &[], 2, &["no command given: expected one of model, fk"]),
        case("missing value", &["fk", "--joints"], 2, &["a value is required for '--joints"]),
        case(
            "bad enum",
            &["simulate", "--controller", "pid"],
            2,
            &["invalid value 'pid' for '--controller", "possible values"],
        ),
        case("conflicting flags", &["plan", "--to", "1,2,3", "--path", "line.toml"], 2, &["cannot be used with"]),
        case(
            "required flag missing",
            &["model", "--base", "x"],
            2,
            &["required arguments were not provided", "--urdf"],
        ),
        case("max-samples 0", &["plan", "--max-samples", "0"], 2, &["'--max-samples <N>'", "0 is not in 1..=10000000"]),
        case(
            "max-samples text",
            &["plan", "--max-samples", "many"],
            2,
            &["invalid value 'many' for '--max-samples <N>'"],
        ),
        case("max-obstacles 0", &["plan", "--max-obstacles", "0"], 2, &["'--max-obstacles <N>'"]),
        case("max-control-points too high", &["plan", "--max-control-points", "20000"], 2, &["1..=10000"]),
        case("float seed", &["plan", "--seed", "1e3"], 2, &["invalid value '1e3' for '--seed <N>'"]),
        case("underflowing dt", &["plan", "--to", "0.6,0.3,0.6", "--dt", "1e-400"], 2, &["'--dt <S>'", "must be > 0"]),
        case("short joints", &["fk", "--joints", "0,0,0"], 2, &["--joints", "expected 7 values", "got 3"]),
        case("nan joint", &["fk", "--joints", "0,0,nan,0,0,0,0"], 2, &["--joints"]),
        case(
            "bad frame",
            &["jacobian", "--joints", "0,0,0,0,0,0,0", "--frame", "world"],
            2,
            &["invalid value 'world'"],
        ),
        case(
            "start joint out of limits",
            &plan_task(&["--start-joints", "100,0,0,0,0,0,0"]),
            2,
            &["--start-joints: joint 1 (right_j0) is 100, outside its position limits [-3.0503, 3.0503]"],
        ),
        case(
            "start joint just out of limits",
            &plan_task(&["--start-joints", "0,0,0,0,0,0,4.6"]),
            2,
            &["joint 7 (right_j6) is 4.6, outside its position limits"],
        ),
        case(
            "open-loop start out of limits",
            &["simulate", "--controller", "none", "--duration", "1", "--dt", "0.5", "--start-joints", "0,-9,0,0,0,0,0"],
            2,
            &["joint 2 (right_j1) is -9"],
        ),
    ];
    assert!(run_all("flags", cases) >= 20);
}

#[test]
fn non_finite_results_fail_with_exit_1() {
    let z = "0,0,0,0,0,0,0";
    let cases = vec![
        case(
            "huge velocities",
            &["dynamics", "--joints", z, "--velocities", "1e200,0,0,0,0,0,0"],
            1,
            &["dynamics: the result joint torques[0] is not a finite number"],
        ),
        case(
            "huge accelerations",
            &["dynamics", "--joints", z, "--accelerations", "1e308,1e308,0,0,0,0,0", "--json"],
            1,
            &["joint torques", "not a finite number"],
        ),
        case("huge gravity", &["dynamics", "--joints", z, "--gravity", "0,0,1e308"], 1, &["not a finite number"]),
        case("unreachable ik", &["ik", "--pose", "5,5,5"], 1, &[]),
        case(
            "unreachable plan keeps outputs",
            &["plan", "--to", "5,5,5", "--duration", "1", "--dt", "0.5", "-o", "old.mcap", "--csv", "old.csv"],
            1,
            &[],
        ),
    ];
    assert!(run_all("nonfinite", cases) >= 5);
}

#[test]
fn size_limits_name_the_flag() {
    let many_points = |d: &Path| {
        let mut t = String::from("duration = 1.0\ndt = 0.5\n[bezier]\ncontrol_points = [[0.986, 0.1517, 0.317]");
        for _ in 0..100 {
            t.push_str(", [0.9, 0.3, 0.45]");
        }
        t.push_str("]\n");
        put(d, "many_points.toml", &t);
    };
    let many_obstacles = |d: &Path| put(d, "many.toml", &SPHERE.repeat(1001));
    let cases = vec![
        case(
            "samples",
            &["plan", "--to", "0.6,0.3,0.6", "--max-samples", "10"],
            2,
            &["--max-samples: the task has 1001 samples, more than the limit of 10"],
        ),
        case(
            "samples in simulate",
            &["simulate", "--controller", "none", "--max-samples", "10"],
            2,
            &["--max-samples: the task has 1001 samples"],
        ),
        case(
            "default sample limit",
            &["plan", "--to", "0.6,0.3,0.6", "--duration", "30", "--dt", "0.0001"],
            2,
            &["--max-samples: the task has 300001 samples, more than the limit of 250000"],
        ),
        case(
            "hard sample ceiling",
            &["plan", "--to", "0.6,0.3,0.6", "--duration", "1e4", "--dt", "1e-4"],
            2,
            &["more than the limit of 10000000"],
        ),
        case(
            "obstacles",
            &with(&["plan", "--obstacles", "sphere.toml", "--max-obstacles", "0"], &[]),
            2,
            &["'--max-obstacles <N>'"],
        ),
        case(
            "default obstacle limit",
            &with(&["plan", "--obstacles", "many.toml"], &TASK),
            2,
            &["--max-obstacles: the scene has 1001 obstacles, more than the limit of 1000"],
        )
        .setup(many_obstacles),
        case(
            "obstacle limit raised",
            &with(&["plan", "--obstacles", "many.toml", "--max-obstacles", "1001", "-q"], &TASK),
            0,
            &[],
        )
        .setup(many_obstacles),
        case(
            "control points",
            &["plan", "--path", "bezier.toml", "--max-control-points", "1"],
            2,
            &["--max-control-points: the Bézier path has 2 control points, more than the limit of 1"],
        ),
        case(
            "default control point limit",
            &["plan", "--path", "many_points.toml"],
            2,
            &["the Bézier path has 101 control points, more than the limit of 100"],
        )
        .setup(many_points),
    ];
    assert!(run_all("limits", cases) >= 9);
}

#[test]
fn toml_errors_give_the_field_line_and_column() {
    let path = |name: &'static str, text: &'static str, words: &[&'static str]| {
        case(name, &["plan", "--path", "p.toml"], 2, words).setup(move |d| put(d, "p.toml", text))
    };
    let obstacles = |name: &'static str, text: &'static str, words: &[&'static str]| {
        case(name, &with(&["plan", "--obstacles", "o.toml"], &TASK), 2, words).setup(move |d| put(d, "o.toml", text))
    };
    let cases = vec![
        path(
            "point with 4 numbers",
            "duration = 1\ndt = 0.5\n[bezier]\ncontrol_points = [[0.986, 0.1517, 0.317, 4], [0.9, 0.3, 0.45]]\n",
            &["--path: p.toml: bezier.control_points[0]: expected 3 numbers, got 4 at line 4, column 19"],
        ),
        path(
            "point with a string",
            "duration = 1\ndt = 0.5\n[bezier]\ncontrol_points = [[0.986, 0.1517, 0.317], [0.9, \"a\", 0.45]]\n",
            &["bezier.control_points: invalid type: string \"a\", expected f64 at line 4"],
        ),
        path(
            "second point short",
            "duration = 1\ndt = 0.5\n[bezier]\ncontrol_points = [[0.986, 0.1517, 0.317], [0.9, 0.3]]\n",
            &["bezier.control_points[1]: expected 3 numbers, got 2"],
        ),
        path(
            "line.to with 4 numbers",
            "duration = 1\ndt = 0.5\n[line]\nto = [0.6, 0.1, 0.9, 1]\n",
            &["line.to: expected 3 numbers, got 4 at line 4, column 6"],
        ),
        path(
            "to_rpy with 2 numbers",
            "duration = 1\ndt = 0.5\n[line]\nto = [0.6, 0.1, 0.9]\nto_rpy = [0, 1]\n",
            &["line.to_rpy: expected 3 numbers, got 2 at line 5"],
        ),
        path(
            "end_rpy with 4 numbers",
            "duration = 1\ndt = 0.5\norientation = \"slerp\"\nend_rpy = [0, 0, 0, 0]\n[line]\nto = [0.6, 0.1, 0.9]\n",
            &["end_rpy: expected 3 numbers, got 4 at line 4"],
        ),
        path(
            "start joints out of limits",
            "duration = 1\ndt = 0.5\nstart_joints = [0, 0, 0, 0, 0, 0, 5]\n[line]\nto = [0.6, 0.1, 0.9]\n",
            &["--path: p.toml: start_joints: joint 7 (right_j6) is 5, outside its position limits"],
        ),
        path("duplicate key", "duration = 1\ndt = 0.5\ndt = 0.2\n", &["p.toml: duplicate key at line 3, column 1"]),
        path(
            "unknown field",
            "duration = 1\ndt = 0.5\nspeed = 3\n[line]\nto = [0.6, 0.1, 0.9]\n",
            &["unknown field `speed`, expected one of `duration`", "at line 3, column 1"],
        ),
        path(
            "typo with hint",
            "durration = 1\ndt = 0.5\n[line]\nto = [0.6, 0.1, 0.9]\n",
            &["unknown field `durration`", "(did you mean `duration`?)", "at line 1, column 1"],
        ),
        path(
            "table twice",
            "duration = 1\ndt = 0.5\n[line]\nto = [0.6, 0.1, 0.9]\n[line]\nto = [0.6, 0.1, 0.9]\n",
            &["p.toml:", "line 5"],
        ),
        path("bad escape", "duration = 1\ndt = 0.5\norientation = \"\\q\"\n", &["p.toml:", "line 3"]),
        obstacles(
            "centre with 4 numbers",
            "[[obstacle]]\nshape = \"sphere\"\ncenter = [1, 2, 3, 4]\nradius = 0.1\n",
            &["--obstacles: o.toml: obstacle 1 ('obstacle 1'): center: expected 3 numbers, got 4 at line 3, column 10"],
        ),
        obstacles(
            "box with 2 half extents",
            "[[obstacle]]\nshape = \"box\"\ncenter = [1, 2, 3]\nhalf_extents = [0.1, 0.1]\n",
            &["obstacle 1 ('obstacle 1'): half_extents: expected 3 numbers, got 2 at line 4"],
        ),
        obstacles(
            "normal with 4 numbers",
            "[[obstacle]]\nshape = \"half_space\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1, 0]\n",
            &["normal: expected 3 numbers, got 4 at line 4"],
        ),
        obstacles(
            "rpy as a string",
            "[[obstacle]]\nshape = \"box\"\ncenter = [1, 2, 3]\nhalf_extents = [0.1, 0.1, 0.1]\nrpy = \"up\"\n",
            &["obstacle.rpy: invalid type: string \"up\"", "at line 5"],
        ),
        obstacles(
            "named obstacle with a short centre",
            "[[obstacle]]\nname = \"table\"\nshape = \"sphere\"\ncenter = [1, 2]\nradius = 0.1\n",
            &["obstacle 1 ('table'): center: expected 3 numbers, got 2 at line 4"],
        ),
        case("deep nesting", &["plan", "--path", "deep.toml"], 2, &["p", "max recursion depth met at line 1"])
            .setup(|d| put(d, "deep.toml", &format!("x = {}{}\n", "[".repeat(20_000), "]".repeat(20_000)))),
        case(
            "a megabyte line is not echoed",
            &["plan", "--path", "long.toml"],
            2,
            &["unknown field `zz`", "at line 6, column 1"],
        )
        .setup(|d| put(d, "long.toml", &format!("{LINE}zz = \"{}\"\n", "a".repeat(1 << 20)))),
    ];
    assert!(run_all("toml", cases) >= 19);
}

#[test]
fn input_files_are_read_within_bounds() {
    let cases = vec![
        case(
            "path is a char device",
            &["plan", "--path", "zero"],
            2,
            &["cannot read path file zero: is a device or socket, not a file"],
        )
        .setup(|d| mknod(&d.join("zero"), 1, 5))
        .needs(is_root),
        case("urdf is a char device", &["model", "--urdf", "zero"], 2, &["zero", "is a device or socket, not a file"])
            .setup(|d| mknod(&d.join("zero"), 1, 5))
            .needs(is_root),
        case(
            "obstacles is a char device",
            &with(&["plan", "--obstacles", "zero"], &TASK),
            2,
            &["cannot read obstacle file zero: is a device or socket, not a file"],
        )
        .setup(|d| mknod(&d.join("zero"), 1, 5))
        .needs(is_root),
        case(
            "obstacles is a directory",
            &with(&["plan", "--obstacles", "dir"], &TASK),
            2,
            &["cannot read obstacle file dir: is a directory, not a file"],
        )
        .setup(|d| fs::create_dir(d.join("dir")).unwrap()),
        case(
            "sparse 100 MB path file",
            &["plan", "--path", "big.toml"],
            2,
            &["cannot read path file big.toml: is 104857600 bytes, more than the limit of 67108864 bytes"],
        )
        .setup(|d| fs::File::create(d.join("big.toml")).unwrap().set_len(100 << 20).unwrap()),
        case("a lowered input cap", &["plan", "-q", "--path", "line.toml", "--max-input-mib", "1"], 0, &[]),
        case(
            "sparse 3 MiB file over a 1 MiB cap",
            &["plan", "--max-input-mib", "1", "--path", "big.toml"],
            2,
            &["is 3145728 bytes, more than the limit of 1048576 bytes (raise it with --max-input-mib)"],
        )
        .setup(|d| fs::File::create(d.join("big.toml")).unwrap().set_len(3 << 20).unwrap()),
        case("stdin beyond the cap", &["plan", "--path", "-"], 2, &["more than the limit of 67108864 bytes"])
            .stdin(vec![b' '; (64 << 20) + 10]),
        case("path from stdin", &["plan", "--path", "-", "-q", "--json"], 0, &[]).stdin(LINE.as_bytes().to_vec()),
        case("bad path from stdin", &["plan", "--path", "-"], 2, &["dt: invalid type"])
            .stdin(b"duration = 1\ndt = \"x\"\n".to_vec()),
        case(
            "symlink loop",
            &["plan", "--path", "loop.toml"],
            2,
            &["cannot read path file loop.toml", "symbolic links"],
        )
        .setup(|d| std::os::unix::fs::symlink("loop.toml", d.join("loop.toml")).unwrap()),
        case("not UTF-8", &["plan", "--path", "bin.toml"], 2, &["is not UTF-8 text"])
            .setup(|d| fs::write(d.join("bin.toml"), b"duration = 1\xff\n").unwrap()),
        case(
            "missing file",
            &["plan", "--path", "nowhere.toml"],
            2,
            &["cannot read path file nowhere.toml", "No such file"],
        ),
    ];
    assert!(run_all("inputs", cases) >= 9);
}

#[test]
fn outputs_never_lose_or_clobber_a_file() {
    let plan = |more: &[&'static str]| with(&with(&["plan", "-q"], &TASK), more);
    let cases = vec![
        // The data-loss case: a later bad output must not delete an earlier one.
        case(
            "trailing slash keeps the earlier output",
            &[
                "plan",
                "--path",
                concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml"),
                "-o",
                "old.mcap",
                "--csv",
                "x.csv/",
            ],
            2,
            &["--csv x.csv/: ends with '/'"],
        ),
        case(
            "trailing slash on the report",
            &plan(&["-o", "old.mcap", "--report", "x.svg/"]),
            2,
            &["--report x.svg/: ends with '/'"],
        ),
        case(
            "output onto the path file",
            &["plan", "--path", "line.toml", "-o", "line.toml"],
            2,
            &["-o line.toml: is the --path file; writing it would destroy the input"],
        ),
        case(
            "csv onto the obstacle file",
            &plan(&["--obstacles", "sphere.toml", "--csv", "sphere.toml"]),
            2,
            &["--csv sphere.toml: is the --obstacles file"],
        ),
        case(
            "report onto the urdf",
            &plan(&["--urdf", "sawyer.urdf", "--report", "sawyer.urdf"]),
            2,
            &["--report sawyer.urdf: is the --urdf file"],
        ),
        case(
            "output through a symlink to the input",
            &["plan", "--path", "line.toml", "-o", "link.mcap"],
            2,
            &["-o link.mcap: is the --path file"],
        )
        .setup(|d| std::os::unix::fs::symlink("line.toml", d.join("link.mcap")).unwrap()),
        case(
            "output is a hard link of the input",
            &["plan", "--path", "line.toml", "--csv", "hard.csv"],
            2,
            &["--csv hard.csv: is the --path file"],
        )
        .setup(|d| fs::hard_link(d.join("line.toml"), d.join("hard.csv")).unwrap()),
        case(
            "two outputs, one file",
            &plan(&["-o", "x.out", "--csv", "x.out"]),
            2,
            &["-o and --csv name the same file x.out"],
        ),
        case(
            "missing directory",
            &plan(&["-o", "no/such/dir/x.mcap"]),
            2,
            &["the directory no/such/dir does not exist"],
        ),
        case("output is a directory", &plan(&["--csv", "dir"]), 2, &["--csv dir: is a directory, not a file"])
            .setup(|d| fs::create_dir(d.join("dir")).unwrap()),
        case("csv to stdout refused", &plan(&["--csv", "-"]), 2, &["--csv -: only -o can write to standard output"]),
        case("a null device is written through", &plan(&["-o", "null"]), 0, &[])
            .setup(|d| mknod(&d.join("null"), 1, 3))
            .after("null", After::Kind("char device"))
            .needs(is_root),
        case(
            "a full device names the OS reason",
            &plan(&["-o", "full", "--csv", "old.csv"]),
            2,
            &["-o full: cannot write: No space left on device"],
        )
        .setup(|d| mknod(&d.join("full"), 1, 7))
        .after("full", After::Kind("char device"))
        .needs(is_root),
        case("a FIFO output is written through", &plan(&["-o", "fifo"]), 0, &[])
            .setup(|d| {
                let fifo = d.join("fifo");
                mkfifo(&fifo);
                std::thread::spawn(move || {
                    let mut bytes = Vec::new();
                    let _ = fs::File::open(&fifo).and_then(|mut f| std::io::Read::read_to_end(&mut f, &mut bytes));
                    assert!(bytes.starts_with(MCAP_MAGIC), "the FIFO's reader got no MCAP file");
                });
            })
            .after("fifo", After::Kind("fifo")),
        case("overwriting keeps the mode", &plan(&["-o", "old.mcap"]), 0, &[])
            .setup(|d| fs::set_permissions(d.join("old.mcap"), fs::Permissions::from_mode(0o600)).unwrap())
            .after("old.mcap", After::Written(MCAP_MAGIC)),
        case("a symlinked output keeps the link", &plan(&["--csv", "link.csv"]), 0, &[])
            .setup(|d| std::os::unix::fs::symlink("old.csv", d.join("link.csv")).unwrap())
            .after("old.csv", After::Written(b"t,q1")),
        case("stale temp files of a dead process are removed", &plan(&["-o", "new.mcap"]), 0, &[])
            .setup(|d| put(d, ".poe-tmp-4000000000-new.mcap", "stale"))
            .after(".poe-tmp-4000000000-new.mcap", After::Removed)
            .after("new.mcap", After::Written(MCAP_MAGIC)),
        case("all three outputs written", &plan(&["-o", "a.mcap", "--csv", "a.csv", "--report", "a.svg"]), 0, &[])
            .after("a.mcap", After::Written(MCAP_MAGIC))
            .after("a.csv", After::Written(b"t,q1"))
            .after("a.svg", After::Written(b"<svg")),
        case(
            "failure after planning leaves every file",
            &plan(&["-o", "old.mcap", "--csv", "full"]),
            2,
            &["--csv full: cannot write: No space left on device"],
        )
        .setup(|d| mknod(&d.join("full"), 1, 7))
        .after("full", After::Kind("char device"))
        .needs(is_root),
        case("a 255-byte output name", &plan(&["--csv", &*Box::leak("n".repeat(255).into_boxed_str())]), 0, &[])
            .after(Box::leak("n".repeat(255).into_boxed_str()), After::Written(b"t,q1")),
    ];
    assert!(run_all("outputs", cases) >= 15);
}

#[test]
fn mcap_goes_to_stdout_with_dash() {
    let out =
        Command::new(POE).args(["plan", "--json"]).args(TASK).args(["-o", "-"]).stdin(Stdio::null()).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stdout.starts_with(MCAP_MAGIC) && out.stdout.ends_with(MCAP_MAGIC));
    // The JSON the command would have printed is on stderr, and says where the MCAP went.
    let stderr = String::from_utf8_lossy(&out.stderr);
    let json_start = stderr.find('{').unwrap();
    let v: serde_json::Value = serde_json::from_str(&stderr[json_start..]).unwrap();
    assert_eq!(v["outputs"]["mcap"], "-");
    assert_eq!(v["outputs"]["mcap_bytes"].as_u64(), Some(out.stdout.len() as u64));
    // The bytes are a plan file poe can read back.
    let file: PathBuf = std::env::temp_dir().join(format!("poe-corpus-{}-stdout.mcap", std::process::id()));
    fs::write(&file, &out.stdout).unwrap();
    let inspect = Command::new(POE).arg("inspect").arg(&file).output().unwrap();
    let _ = fs::remove_file(&file);
    assert!(inspect.status.success(), "{}", String::from_utf8_lossy(&inspect.stderr));
    assert!(String::from_utf8_lossy(&inspect.stdout).contains("samples:   11"));
}
