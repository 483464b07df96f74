//! The task file of `poe batch` (poe_io::batch::spec, #21): parsing, its errors, inline and file
//! paths and obstacles giving the same request, option overrides, and generated tasks written
//! and read back.

use poe_ik::Robot;
use poe_ik::batch::{GenerateOptions, generate};
use poe_io::batch::spec::{RobotSpec, Robots, from_generated, parse, resolve_one, to_line};
use std::path::Path;

const PATH_TOML: &str = "duration = 2.0\ndt = 0.1\nstart_joints = [0.0, -0.5, 0.0, 1.0, 0.0, 0.5, 0.0]\n\
orientation = \"free\"\n[line]\nto = [0.5, 0.1, 0.5]\n";
const OBSTACLES_TOML: &str =
    "margin = 0.02\n[[obstacle]]\nshape = \"sphere\"\ncenter = [0.3, -0.4, 0.3]\nradius = 0.05\n";
const INLINE: &str = r#"{"id": "a", "method": "si-poe", "seed": 3,
 "path": {"duration": 2.0, "dt": 0.1, "start_joints": [0.0, -0.5, 0.0, 1.0, 0.0, 0.5, 0.0], "orientation": "free", "line": {"to": [0.5, 0.1, 0.5]}},
 "obstacles": {"margin": 0.02, "obstacle": [{"shape": "sphere", "center": [0.3, -0.4, 0.3], "radius": 0.05}]}}"#;

fn one_line(s: &str) -> String {
    s.replace('\n', "")
}

#[test]
fn inline_and_file_tasks_give_the_same_request() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("p")).unwrap();
    std::fs::write(dir.path().join("p/line.toml"), PATH_TOML).unwrap();
    std::fs::write(dir.path().join("obs.toml"), OBSTACLES_TOML).unwrap();
    let text = format!(
        "# a comment, then a blank line\n\n{}\n{}\n",
        one_line(INLINE),
        r#"{"id": "b", "method": "si-poe", "seed": 3, "path": "p/line.toml", "obstacles": "obs.toml"}"#
    );
    let file = parse(&text, "t.jsonl", dir.path()).unwrap();
    assert_eq!(file.tasks.len(), 2);
    let mut robots = Robots::default();
    let a = resolve_one(&file.tasks[0], dir.path(), &mut robots).unwrap();
    let b = resolve_one(&file.tasks[1], dir.path(), &mut robots).unwrap();
    assert_eq!(a.request, b.request);
    assert!(std::sync::Arc::ptr_eq(&a.robot, &b.robot), "one robot per spec");
    assert_eq!(a.request.seed, 3);
    assert_eq!(a.request.method.name(), "si-poe");
    assert_eq!(a.request.scene.as_ref().unwrap().obstacles.len(), 1);
}

#[test]
fn task_file_errors_name_the_line_and_the_key() {
    let dir = Path::new(".");
    let cases = [
        (r#"{"id": "a", "pth": "x.toml"}"#, "line 1: unknown field `pth`"),
        (
            "{\"id\": \"a\", \"path\": \"x.toml\"}\n{\"id\": \"a\", \"path\": \"y.toml\"}",
            "line 2: id \"a\" is used by an earlier task",
        ),
        (r#"{"id": "../up", "path": "x.toml"}"#, "line 1: id:"),
        (r#"{"id": "a", "path": "x.toml", "seed": -1}"#, "line 1: invalid value"),
        ("not json", "line 1: expected"),
        ("# only a comment\n", "no task"),
    ];
    for (text, want) in cases {
        let e = parse(text, "t.jsonl", dir).unwrap_err().to_string();
        assert!(e.starts_with("t.jsonl") && e.contains(want), "{text:?}: {e}");
    }
}

#[test]
fn resolution_errors_name_the_key_without_toml_positions() {
    let dir = tempfile::tempdir().unwrap();
    let mut robots = Robots::default();
    let cases = [
        (INLINE.replace("[0.5, 0.1, 0.5]", "[0.5, 0.1]"), "line.to: expected 3 numbers, got 2"),
        (INLINE.replace("\"radius\": 0.05", "\"radius\": -1"), "radius"),
        (INLINE.replace("\"seed\": 3", "\"options\": {\"partcles\": 3}"), "not an option of SiPoeOptions"),
        (INLINE.replace("\"seed\": 3", "\"options\": {\"particles\": \"many\"}"), "particles"),
        (INLINE.replace("\"si-poe\"", "\"rrt\""), "method"),
        (INLINE.replace("\"seed\": 3", "\"robot\": \"ur5\""), "unknown built-in robot \"ur5\""),
        (INLINE.replace("\"seed\": 3", "\"robot\": {\"urdf\": \"missing.urdf\"}"), "missing.urdf"),
        (INLINE.replace("\"path\": {", "\"path\": {\"durration\": 1, "), "durration"),
        (INLINE.replace("\"obstacles\": {", "\"obstacles\": \"nope.toml\", \"x\": {"), "unknown field `x`"),
    ];
    for (text, want) in cases {
        match parse(&one_line(&text), "t.jsonl", dir.path()) {
            Err(e) => assert!(e.to_string().contains(want), "{e}"),
            Ok(file) => {
                let e = resolve_one(&file.tasks[0], dir.path(), &mut robots).expect_err("resolved a bad task");
                assert!(e.contains(want), "{want}: {e}");
                assert!(!e.contains(" at line "), "a TOML position for an inline table: {e}");
            }
        }
    }
}

#[test]
fn generated_tasks_round_trip_through_the_file() {
    let robot = Robot::sawyer();
    let g = generate(
        &robot,
        &GenerateOptions {
            count: 6,
            seed: 2,
            obstacles: 2,
            methods: vec!["nr".into(), "si-poe".into()],
            ..Default::default()
        },
    )
    .unwrap();
    let text: String = g.iter().map(|t| to_line(&from_generated(t, &RobotSpec::default())) + "\n").collect();
    let file = parse(&text, "gen.jsonl", Path::new(".")).unwrap();
    let mut robots = Robots::default();
    for (t, spec) in g.iter().zip(&file.tasks) {
        let b = resolve_one(spec, Path::new("."), &mut robots).unwrap();
        assert_eq!(b.id, t.id);
        assert_eq!(b.request.seed, t.seed);
        assert_eq!(b.request.method.name(), t.method);
        // The file's task is the generator's, to the rounding of the text.
        let want = t.task(&robot).unwrap();
        assert_eq!(b.request.task.times, want.times);
        assert_eq!(b.request.task.start_joints, want.start_joints);
        let s = b.request.scene.unwrap();
        assert_eq!(s.obstacles.len(), 2);
        for (o, w) in s.obstacles.iter().zip(&t.scene.obstacles) {
            assert_eq!((o.shape, o.pose.translation), (w.shape, w.pose.translation));
        }
    }
    // Writing the file again gives the same bytes.
    let again: String = file.tasks.iter().map(|s| to_line(s) + "\n").collect();
    assert_eq!(again, text);
}
