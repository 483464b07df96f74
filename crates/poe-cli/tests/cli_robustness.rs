//! Table-driven bad-input tests of `poe plan` and `poe simulate`: malformed and truncated TOML,
//! wrong types, NaN and ∞, negative sizes, unknown keys (with a did-you-mean), missing and
//! unreadable files, bad URDFs and links, wrong joint counts, bad timing and sample counts beyond
//! the limit, and bad obstacle files.
//!
//! Every case runs the built binary with `-o`, `--csv` and `--report` all given and checks: exit
//! code 2, nothing on stdout, an `error:` first line on stderr that contains the case's key phrase
//! and names the file, flag or field (at most one hint line after it), every input file
//! byte-identical afterwards, and an output directory that is still empty (no output file, no
//! temporary file). The newer corpus (cli_corpus*.rs) checks every file's state the same way.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const POE: &str = env!("CARGO_BIN_EXE_poe");
const SAWYER_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/sawyer.urdf");
const BEZIER_DEMO: &str = include_str!("../../../assets/paths/bezier_demo.toml");
const SPHERES: &str = include_str!("../../../assets/scenarios/thesis_spheres.toml");
const LINE: &str = "duration = 1.0\ndt = 0.1\n[line]\nto = [0.6, 0.1, 0.9]\n";
const TO: [&str; 2] = ["--to", "0.6,0.3,0.6"];

fn run(args: &[String]) -> Output {
    Command::new(POE).args(args).output().expect("cannot start the poe binary")
}

/// One bad input.
struct Case {
    name: &'static str,
    /// Arguments after the command name; `{in}` is replaced by the input directory.
    args: Vec<String>,
    /// Phrases the message must contain (the key phrase, and the file / flag / field it names).
    needles: Vec<String>,
}

fn case(name: &'static str, args: &[&str], needles: &[&str]) -> Case {
    Case {
        name,
        args: args.iter().map(|s| s.to_string()).collect(),
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

/// A fresh, empty directory.
fn fresh(path: PathBuf) -> PathBuf {
    let _ = fs::remove_dir_all(&path);
    fs::create_dir_all(&path).unwrap();
    path
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// Writes the input files of the cases into `dir`.
fn write_inputs(dir: &Path) {
    let put = |name: &str, text: &str| fs::write(dir.join(name), text).unwrap();
    // Path files.
    put("malformed.toml", "duration = 10.0\ndt = = 0.01\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("truncated.toml", &BEZIER_DEMO[..BEZIER_DEMO.find("[0.85, 0.30").unwrap() + 7]);
    put("wrong_type.toml", "duration = \"ten\"\ndt = 0.01\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("nan_duration.toml", "duration = nan\ndt = 0.01\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("inf_dt.toml", "duration = 1.0\ndt = inf\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("negative_dt.toml", "duration = 1.0\ndt = -0.01\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("zero_dt.toml", "duration = 1.0\ndt = 0.0\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("zero_duration.toml", "duration = 0.0\ndt = 0.01\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("negative_duration.toml", "duration = -1.0\ndt = 0.01\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("dt_over_duration.toml", "duration = 1.0\ndt = 2.0\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("huge.toml", "duration = 1e6\ndt = 1e-6\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("unknown_key.toml", &LINE.replace("duration", "durration"));
    put("unknown_nested_key.toml", &format!("{LINE}to_rp = [0.0, 0.0, 0.0]\n"));
    put("unknown_law.toml", &LINE.replace("dt = 0.1\n", "dt = 0.1\norientation = \"fixd\"\n"));
    put("short_joints.toml", &LINE.replace("dt = 0.1\n", "dt = 0.1\nstart_joints = [0, 0, 0]\n"));
    put("inf_joints.toml", &LINE.replace("dt = 0.1\n", "dt = 0.1\nstart_joints = [0, 0, 0, 0, 0, 0, inf]\n"));
    put("nan_point.toml", "duration = 1\ndt = 0.1\n[bezier]\ncontrol_points = [[0.986, 0.1517, 0.317], [nan, 0, 0]]\n");
    put("one_point.toml", "duration = 1\ndt = 0.1\n[bezier]\ncontrol_points = [[0.986, 0.1517, 0.317]]\n");
    put("short_point.toml", "duration = 1\ndt = 0.1\n[bezier]\ncontrol_points = [[0.986, 0.1517], [0.9, 0.3, 0.45]]\n");
    put("far_start.toml", "duration = 1\ndt = 0.1\n[bezier]\ncontrol_points = [[0.5, 0.0, 0.3], [0.6, 0.1, 0.9]]\n");
    put("no_path.toml", "duration = 1\ndt = 0.1\n");
    put("missing_dt.toml", "duration = 1\n[line]\nto = [0.6, 0.1, 0.9]\n");
    put("empty.toml", "");
    fs::write(dir.join("binary.toml"), b"\xff\xfe\x00duration").unwrap();
    fs::create_dir_all(dir.join("a_directory.toml")).unwrap();
    // Obstacle files.
    let sphere = "[[obstacle]]\nshape = \"sphere\"\ncenter = [0.5, 0.0, 0.3]\nradius = 0.1\n";
    put("o_unknown_shape.toml", &sphere.replace("\"sphere\"", "\"sphear\""));
    put(
        "o_zero_radius.toml",
        &sphere.replace("radius = 0.1", "radius = 0.0").replace("[[obstacle]]\n", "[[obstacle]]\nname = \"ball\"\n"),
    );
    put("o_negative_radius.toml", &sphere.replace("radius = 0.1", "radius = -0.1"));
    put("o_nan_radius.toml", &sphere.replace("radius = 0.1", "radius = nan"));
    put("o_missing_radius.toml", &sphere.replace("radius = 0.1\n", ""));
    put("o_missing_center.toml", &sphere.replace("center = [0.5, 0.0, 0.3]\n", ""));
    put("o_missing_shape.toml", &sphere.replace("shape = \"sphere\"\n", ""));
    put("o_nan_center.toml", &sphere.replace("0.0, 0.3", "nan, 0.3"));
    put("o_inf_center.toml", &sphere.replace("[0.5,", "[-inf,"));
    put("o_short_center.toml", &sphere.replace("[0.5, 0.0, 0.3]", "[0.5, 0.0]"));
    put("o_unknown_key.toml", &sphere.replace("radius", "radious"));
    put("o_unknown_top_key.toml", &format!("margn = 0.02\n{sphere}"));
    put("o_negative_margin.toml", &format!("margin = -0.02\n{sphere}"));
    put("o_inf_margin.toml", &format!("margin = inf\n{sphere}"));
    put("o_wrong_type.toml", &sphere.replace("radius = 0.1", "radius = \"big\""));
    put("o_zero_box.toml", "[[obstacle]]\nshape = \"box\"\ncenter = [0.5, 0, 0.3]\nhalf_extents = [0.1, 0.1, 0.0]\n");
    put(
        "o_negative_length.toml",
        "[[obstacle]]\nshape = \"capsule\"\ncenter = [0.5, 0, 0.3]\nradius = 0.1\nhalf_length = -0.2\n",
    );
    put("o_zero_normal.toml", "[[obstacle]]\nshape = \"half_space\"\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\n");
    put("o_wrong_field.toml", &format!("{sphere}half_extents = [1.0, 1.0, 1.0]\n"));
    put("o_malformed.toml", "[[obstacle]\nshape = \"sphere\"\n");
    put("o_truncated.toml", &SPHERES[..SPHERES.find("radius = 0.1").unwrap() + 8]);
    // URDF files.
    let urdf = fs::read_to_string(SAWYER_URDF).unwrap();
    put("truncated.urdf", &urdf[..urdf.len() / 2]);
    put("garbage.urdf", "this is not XML\n");
    put("no_joints.urdf", "<robot name=\"r\"><link name=\"a\"/></robot>");
    put(
        "nan_origin.urdf",
        "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/>\
         <child link=\"b\"/><origin xyz=\"nan 0 0\"/><axis xyz=\"0 0 1\"/>\
         <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>",
    );
    fs::write(dir.join("binary.urdf"), b"\xff\xfe<robot").unwrap();
    // Found by fuzzing (fuzz/README.md): urdf-rs 0.10 panics on it instead of returning an error.
    put("unbound_prefix.urdf", "<i xmlns=\" \":=\"\"/>");
}

/// The cases that `plan` and `simulate --controller ctc` share (the task, robot and obstacle
/// flags).
fn shared_cases() -> Vec<Case> {
    let f = |name: &str| format!("{{in}}/{name}");
    let path = |file: &'static str, needles: &[&str]| -> Case {
        let mut c = case(file, &[], needles);
        c.args = vec!["--path".into(), f(file)];
        c.needles.push(format!("--path: {{in}}/{file}"));
        c
    };
    let path_io = |file: &'static str, needles: &[&str]| -> Case {
        let mut c = case(file, &[], needles);
        c.args = vec!["--path".into(), f(file)];
        c.needles.push(format!("cannot read path file {{in}}/{file}"));
        c
    };
    let obstacles = |file: &'static str, needles: &[&str]| -> Case {
        let mut c = case(file, &TO, needles);
        c.args.extend(["--obstacles".to_string(), f(file)]);
        c.needles.push(format!("--obstacles: {{in}}/{file}"));
        c
    };
    let urdf = |file: &'static str, needles: &[&str]| -> Case {
        let mut c = case(file, &TO, needles);
        c.args.extend(["--urdf".to_string(), f(file)]);
        c.needles.push(format!("{{in}}/{file}"));
        c
    };
    vec![
        // Path files: syntax.
        path("malformed.toml", &["dt: extra `=`, expected nothing at line 2, column 6"]),
        path("truncated.toml", &["unclosed array, expected `]` at line 26"]),
        path("wrong_type.toml", &["duration: invalid type: string \"ten\", expected f64 at line 1, column 12"]),
        path("empty.toml", &["missing field `duration`"]),
        path("missing_dt.toml", &["missing field `dt`"]),
        path("short_point.toml", &["bezier.control_points[0]: expected 3 numbers, got 2 at line 4"]),
        // Path files: unknown keys, with a did-you-mean.
        path("unknown_key.toml", &["unknown field `durration`", "(did you mean `duration`?)"]),
        path("unknown_nested_key.toml", &["line 5", "unknown field `to_rp`", "(did you mean `to_rpy`?)"]),
        path("unknown_law.toml", &["orientation: unknown law \"fixd\"", "(did you mean \"fixed\"?)"]),
        // Path files: values.
        path("nan_duration.toml", &["duration must be a positive number of seconds, got NaN"]),
        path("inf_dt.toml", &["dt must be finite, got inf"]),
        path("negative_dt.toml", &["dt must be positive, got -0.01"]),
        path("zero_dt.toml", &["dt must be positive, got 0"]),
        path("zero_duration.toml", &["duration must be a positive number of seconds, got 0"]),
        path("negative_duration.toml", &["duration must be a positive number of seconds, got -1"]),
        path("dt_over_duration.toml", &["dt = 2 s is longer than the duration 1 s"]),
        path("huge.toml", &["needs 1000000000001 samples, more than the limit of 10000000"]),
        path("short_joints.toml", &["start_joints: expected 7 values for this robot, got 3"]),
        path("inf_joints.toml", &["start_joints[6] is not a finite number"]),
        path("nan_point.toml", &["bezier.control_points[1][0] is not a finite number"]),
        path("one_point.toml", &["bezier.control_points: need at least 2 points, got 1"]),
        path("far_start.toml", &["bezier.control_points[0] must be the tool position at start_joints"]),
        path("no_path.toml", &["missing the path: add a [bezier] or a [line] table"]),
        // Path files that cannot be read.
        path_io("missing.toml", &["No such file or directory"]),
        path_io("a_directory.toml", &["directory"]),
        path_io("binary.toml", &["is not UTF-8 text"]),
        // Obstacle files.
        obstacles("o_unknown_shape.toml", &["obstacle 1", "unknown shape \"sphear\" (did you mean \"sphere\"?)"]),
        obstacles("o_zero_radius.toml", &["obstacle 1 ('ball'): radius must be a positive number of metres, got 0"]),
        obstacles("o_negative_radius.toml", &["radius must be a positive number of metres, got -0.1"]),
        obstacles("o_nan_radius.toml", &["radius must be a positive number of metres, got NaN"]),
        obstacles("o_missing_radius.toml", &["obstacle 1 ('obstacle 1'): radius is missing"]),
        obstacles("o_missing_center.toml", &["center is missing"]),
        obstacles("o_missing_shape.toml", &["missing field `shape`"]),
        obstacles("o_nan_center.toml", &["center[1] is not a finite number"]),
        obstacles("o_inf_center.toml", &["center[0] is not a finite number"]),
        obstacles(
            "o_short_center.toml",
            &["obstacle 1 ('obstacle 1'): center: expected 3 numbers, got 2 at line 3, column 10"],
        ),
        obstacles("o_unknown_key.toml", &["unknown field `radious`", "(did you mean `radius`?)"]),
        obstacles("o_unknown_top_key.toml", &["line 1", "unknown field `margn`", "(did you mean `margin`?)"]),
        obstacles("o_negative_margin.toml", &["margin must be a non-negative number of metres, got -0.02"]),
        obstacles("o_inf_margin.toml", &["margin must be a non-negative number of metres, got inf"]),
        obstacles("o_wrong_type.toml", &["invalid type: string \"big\", expected f64"]),
        obstacles("o_zero_box.toml", &["half_extents[2] must be positive, got 0"]),
        obstacles("o_negative_length.toml", &["half_length must be a positive number of metres, got -0.2"]),
        obstacles("o_zero_normal.toml", &["normal must not be zero"]),
        obstacles("o_wrong_field.toml", &["half_extents does not apply to a sphere"]),
        obstacles("o_malformed.toml", &["unclosed array table, expected `]` at line 1, column 12"]),
        obstacles("o_truncated.toml", &["obstacle.radius: string values must be quoted", "at line 22, column 9"]),
        {
            let mut c = case("missing obstacle file", &TO, &["cannot read obstacle file {in}/o_missing.toml"]);
            c.args.extend(["--obstacles".to_string(), f("o_missing.toml")]);
            c
        },
        // URDF files and links.
        urdf("truncated.urdf", &["--urdf", "ends before the <"]),
        urdf("garbage.urdf", &["--urdf", "is not XML: it starts with 't' at line 1, column 1"]),
        urdf("binary.urdf", &["URDF"]),
        urdf("no_joints.urdf", &["--urdf", "the chain has 0 movable joints"]),
        urdf("unbound_prefix.urdf", &["--urdf", "is not well-formed XML", "line 1, column 13"]),
        urdf("nan_origin.urdf", &["--urdf", "joint 'j': <origin xyz=\"nan 0 0\"> at line 1 is not a finite number"]),
        urdf("missing.urdf", &["cannot read URDF file", "No such file or directory"]),
        urdf("a_directory.toml", &["cannot read URDF file", "directory"]),
        {
            let mut c = case("unknown tip", &TO, &["--tip: no link named 'right_hnd'", "did you mean", "links: base"]);
            c.args.extend(["--urdf", SAWYER_URDF, "--tip", "right_hnd"].map(String::from));
            c
        },
        {
            let mut c = case("unknown base", &TO, &["--base: no link named 'nowhere'"]);
            c.args.extend(["--urdf", SAWYER_URDF, "--base", "nowhere"].map(String::from));
            c
        },
        {
            let q7 = "--start-joints=0,0,0,0,0,0,0";
            let mut c = case("joints of a shorter URDF chain", &TO, &["--start-joints: expected 4 values", "got 7"]);
            c.args.extend(["--urdf", SAWYER_URDF, "--tip", "right_l3", q7].map(String::from));
            c
        },
        // Flags: joints, timing, sample counts, numbers.
        case(
            "short joints",
            &["--to", "0.6,0.3,0.6", "--start-joints", "0,0"],
            &["--start-joints: expected 7 values for the sawyer, got 2"],
        ),
        case(
            "long joints",
            &["--to", "0.6,0.3,0.6", "--start-joints", "0,0,0,0,0,0,0,0"],
            &["--start-joints", "got 8"],
        ),
        case(
            "inf joint",
            &["--to", "0.6,0.3,0.6", "--start-joints", "0,0,0,0,0,0,inf"],
            &["--start-joints", "not finite"],
        ),
        case(
            "text joint",
            &["--to", "0.6,0.3,0.6", "--start-joints", "0,0,x,0,0,0,0"],
            &["--start-joints", "value 3 ('x') is not a number"],
        ),
        case("dt = 0", &["--to", "0.6,0.3,0.6", "--dt", "0"], &["'--dt <S>'", "must be > 0"]),
        case("dt < 0", &["--to", "0.6,0.3,0.6", "--dt", "-0.01"], &["'--dt <S>'", "must be > 0"]),
        case("dt = nan", &["--to", "0.6,0.3,0.6", "--dt", "nan"], &["'--dt <S>'", "not a finite number"]),
        case("duration = 0", &["--to", "0.6,0.3,0.6", "--duration", "0"], &["'--duration <S>'", "must be > 0"]),
        case("duration < 0", &["--to", "0.6,0.3,0.6", "--duration", "-5"], &["'--duration <S>'", "must be > 0"]),
        case(
            "duration = inf",
            &["--to", "0.6,0.3,0.6", "--duration", "inf"],
            &["'--duration <S>'", "not a finite number"],
        ),
        case(
            "dt > duration",
            &["--to", "0.6,0.3,0.6", "--duration", "1", "--dt", "2"],
            &["--duration 1 / --dt 2", "longer than the duration"],
        ),
        case(
            "huge sample count",
            &["--to", "0.6,0.3,0.6", "--duration", "1e6", "--dt", "1e-6"],
            &["--duration 1000000 / --dt 0.000001", "more than the limit of 10000000"],
        ),
        case(
            "just over the limit",
            &["--to", "0.6,0.3,0.6", "--duration", "100", "--dt", "0.0000999"],
            &["--max-samples: the task has 1001002 samples, more than the limit of 250000", "raise this limit"],
        ),
        case("nan target", &["--to", "nan,0.3,0.6"], &["'--to <x,y,z[,roll,pitch,yaw]>'", "not finite"]),
        case("short target", &["--to", "0.6,0.3"], &["'--to <x,y,z[,roll,pitch,yaw]>'", "expected 3 values"]),
        case(
            "bezier order 0",
            &["--to", "0.6,0.3,0.6", "--derivatives", "bezier", "--bezier-order", "0"],
            &["--bezier-order"],
        ),
    ]
}

/// Cases for `plan` only.
fn plan_cases() -> Vec<Case> {
    vec![
        case("no task for nr", &["--method", "nr"], &["no task given: use --to or --path"]),
        case(
            "faithful with nr",
            &["--method", "nr", "--faithful", "--to", "0.6,0.3,0.6"],
            &["--faithful: applies to methods si-poe and dqn only"],
        ),
        case("negative seed", &["--to", "0.6,0.3,0.6", "--seed=-1"], &["invalid value '-1' for '--seed <N>'"]),
        case(
            "unknown method",
            &["--method", "rrt", "--to", "0.6,0.3,0.6"],
            &["invalid value 'rrt' for '--method <METHOD>'"],
        ),
    ]
}

/// Cases for `simulate` only.
fn simulate_cases() -> Vec<Case> {
    vec![
        case("uncertainty 1.5", &["--uncertainty", "1.5"], &["'--uncertainty <FRACTION>'", "below 1"]),
        case("uncertainty nan", &["--uncertainty", "nan"], &["'--uncertainty <FRACTION>'"]),
        case("negative friction", &["--friction", "-1"], &["'--friction <ETA>'", ">= 0"]),
        case("zero substeps", &["--substeps", "0"], &["'--substeps <K>'"]),
        case("timing without a task", &["--duration", "5"], &["--duration, --dt and --start-joints need --to"]),
        case(
            "unknown uncertainty model",
            &["--uncertainty", "0.02", "--uncertainty-model", "mr"],
            &["invalid value 'mr' for '--uncertainty-model <RULE>'"],
        ),
        case(
            "chained without uncertainty",
            &["--uncertainty-model", "chained"],
            &["--uncertainty-model: chained composes a perturbed model; without uncertainty > 0 there is none"],
        ),
        case(
            "unknown integral start",
            &["--integral-start", "warm"],
            &["invalid value 'warm' for '--integral-start <START>'"],
        ),
    ]
}

/// `simulate --controller none` cases (no task: the start posture over --duration / --dt).
fn open_loop_cases() -> Vec<Case> {
    vec![
        case(
            "dt > duration",
            &["--duration", "1", "--dt", "2"],
            &["--duration 1 / --dt 2", "longer than the duration"],
        ),
        case("huge sample count", &["--duration", "1e6", "--dt", "1e-6"], &["more than the limit of 10000000"]),
        case(
            "short joints",
            &["--start-joints", "0,0,0"],
            &["--start-joints: expected 7 values for the sawyer, got 3"],
        ),
        case(
            "uncertainty",
            &["--uncertainty", "0.02"],
            &["--uncertainty: perturbs the controller's model; controller none has no controller"],
        ),
        case(
            "integral start",
            &["--integral-start", "zero"],
            &["--integral-start: applies to controller ctc only: controller none has no integral term"],
        ),
    ]
}

/// Every regular file of `dir` with its bytes (directories by name only).
fn contents(dir: &Path) -> Vec<(String, Option<Vec<u8>>)> {
    files_in(dir).into_iter().map(|n| (n.clone(), fs::read(dir.join(&n)).ok())).collect()
}

fn check(command: &[&str], cases: Vec<Case>, input: &Path, out: &Path) -> usize {
    let dir = input.to_str().unwrap();
    let inputs = contents(input);
    let outputs = ["-o", "x.mcap", "--csv", "x.csv", "--report", "x.svg"];
    let mut failures = Vec::new();
    for c in &cases {
        let mut args: Vec<String> = command.iter().map(|s| s.to_string()).collect();
        args.extend(c.args.iter().map(|a| a.replace("{in}", dir)));
        for pair in outputs.chunks(2) {
            args.extend([pair[0].to_string(), out.join(pair[1]).to_str().unwrap().to_string()]);
        }
        let result = run(&args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        let mut problems = Vec::new();
        if result.status.code() != Some(2) {
            problems.push(format!("exit code {:?}, not 2", result.status.code()));
        }
        if !result.stdout.is_empty() {
            problems.push(format!("stdout: {}", String::from_utf8_lossy(&result.stdout)));
        }
        if !stderr.starts_with("error: ") {
            problems.push("stderr does not start with 'error: '".to_string());
        }
        if stderr.lines().count() > 2 {
            problems.push(format!("{} stderr lines, at most 2 (error + hint)", stderr.lines().count()));
        }
        let first = stderr.lines().next().unwrap_or("");
        for needle in &c.needles {
            let needle = needle.replace("{in}", dir);
            if !first.contains(&needle) {
                problems.push(format!("no {needle:?} on the first line"));
            }
        }
        if contents(input) != inputs {
            problems.push("an input file changed".to_string());
        }
        let left = files_in(out);
        if !left.is_empty() {
            problems.push(format!("files left behind: {left:?}"));
            for f in left {
                let _ = fs::remove_file(out.join(f));
            }
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{} / {}: {}\n  args {args:?}\n  stderr: {stderr}",
                command.join(" "),
                c.name,
                problems.join("; ")
            ));
        }
    }
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
    println!("robustness table: {} cases passed", cases.len());
    cases.len()
}

fn dirs(name: &str) -> (PathBuf, PathBuf) {
    let root = std::env::temp_dir().join(format!("poe-cli-robust-{}-{name}", std::process::id()));
    let input = fresh(root.join("in"));
    let out = fresh(root.join("out"));
    write_inputs(&input);
    (input, out)
}

#[test]
fn plan_rejects_bad_input_with_exit_2_and_no_output() {
    let (input, out) = dirs("plan");
    let n = check(&["plan"], shared_cases().into_iter().chain(plan_cases()).collect(), &input, &out);
    assert!(n >= 75, "{n} cases");
    let _ = fs::remove_dir_all(input.parent().unwrap());
}

#[test]
fn simulate_rejects_bad_input_with_exit_2_and_no_output() {
    let (input, out) = dirs("simulate");
    check(
        &["simulate", "--controller", "ctc"],
        shared_cases().into_iter().chain(simulate_cases()).collect(),
        &input,
        &out,
    );
    check(&["simulate", "--controller", "none"], open_loop_cases(), &input, &out);
    let _ = fs::remove_dir_all(input.parent().unwrap());
}

#[test]
fn the_sample_limit_is_the_documented_one() {
    assert_eq!(poe_ik::path::time_scaling::MAX_SAMPLES, 10_000_000, "update --max-samples' help and the README");
    assert_eq!(poe_ik::planner::DEFAULT_MAX_SAMPLES, 250_000, "update --max-samples' help and the README");
    let help = Command::new(POE).args(["plan", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout).replace(['\n', ' '], "");
    assert!(help.contains("[default:250000;atmost10000000]"), "{help}");
}
