//! Path files: the documented forms parse into the intended trajectories; every defect is an
//! error that names the file and the field.

use poe_core::robots;
use poe_ik::path::cartesian::OrientationLaw;
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::task::Task;

const BEZIER: &str = r#"
duration = 10.0
dt = 0.01
start_joints = [0, 0, 0, 0, 0, 0, 0]
orientation = "fixed"
[bezier]
control_points = [[0.986, 0.1517, 0.317], [0.9, 0.3, 0.45], [0.7, 0.2, 0.6]]
"#;

fn parse(text: &str) -> Result<Task, String> {
    poe_io::task::parse(text, "test.toml", &robots::sawyer()).map_err(|e| e.to_string())
}

#[test]
fn the_documented_forms_parse() {
    let task = parse(BEZIER).unwrap();
    assert_eq!(task.times.len(), 1001);
    assert_eq!(*task.times.last().unwrap(), 10.0);
    assert!(matches!(task.trajectory.path, PathLaw::Bezier(_)));
    assert!(matches!(task.trajectory.orientation, OrientationLaw::Fixed(_)));
    // The tool starts exactly at the FK of the start joints and ends at the last control point.
    let start = task.trajectory.sample(0.0).pose.translation;
    assert!((start - robots::sawyer().tool_home().translation).norm() < 1e-15);
    let end = task.trajectory.sample(10.0).pose.translation;
    assert!((end - nalgebra::Vector3::new(0.7, 0.2, 0.6)).norm() < 1e-15);

    let slerp = BEZIER.replace("orientation = \"fixed\"", "orientation = \"slerp\"\nend_rpy = [0.1, 0.2, 0.3]");
    assert!(matches!(parse(&slerp).unwrap().trajectory.orientation, OrientationLaw::Slerp { .. }));
    let free = BEZIER.replace("\"fixed\"", "\"free\"");
    assert!(!parse(&free).unwrap().trajectory.orientation.tracks_orientation());
    let line = "duration = 5.0\ndt = 0.05\n[line]\nto = [0.7, 0.2, 0.6]\nto_rpy = [3.0, 0.5, 0.0]\norientation_is_not_here = 1\n";
    assert!(parse(line).is_err()); // unknown key inside [line]
    let line =
        "duration = 5.0\ndt = 0.05\norientation = \"slerp\"\n[line]\nto = [0.7, 0.2, 0.6]\nto_rpy = [3.0, 0.5, 0.0]\n";
    let task = parse(line).unwrap();
    assert_eq!(task.times.len(), 101);
    assert_eq!(task.start_joints, vec![0.0; 7]);
    assert!(matches!(task.trajectory.path, PathLaw::Line { .. }));
}

#[test]
fn defects_name_the_field() {
    let cases: &[(&str, &str)] = &[
        (&BEZIER.replace("duration = 10.0", "durration = 10.0"), "durration"),
        (&BEZIER.replace("dt = 0.01", "dt = -0.01"), "dt"),
        (&BEZIER.replace("dt = 0.01", "dt = 20.0"), "dt"),
        (&BEZIER.replace("duration = 10.0", "duration = 0.0"), "duration"),
        (&BEZIER.replace("dt = 0.01", "dt = 1e-9"), "samples"),
        (&BEZIER.replace("[0, 0, 0, 0, 0, 0, 0]", "[0, 0, 0]"), "start_joints"),
        (&BEZIER.replace("[0.986, 0.1517, 0.317]", "[0.9, 0.1517, 0.317]"), "control_points[0]"),
        (
            &BEZIER.replace("[[0.986, 0.1517, 0.317], [0.9, 0.3, 0.45], [0.7, 0.2, 0.6]]", "[[0.986, 0.1517, 0.317]]"),
            "at least 2",
        ),
        (&BEZIER.replace("\"fixed\"", "\"sideways\""), "sideways"),
        (&BEZIER.replace("\"fixed\"", "\"slerp\""), "end_rpy"),
        (&BEZIER.replace("[bezier]", "[curve]"), "curve"),
        (
            &BEZIER
                .replace("[bezier]\ncontrol_points = [[0.986, 0.1517, 0.317], [0.9, 0.3, 0.45], [0.7, 0.2, 0.6]]", ""),
            "[bezier] or a [line]",
        ),
        (&BEZIER.replace("0.45", "nan"), "finite"),
        (&BEZIER.replace("dt = 0.01", "dt = \"fast\""), "dt"),
        ("duration = 10.0\ndt = 0.01\n[bezier\n", "test.toml"),
    ];
    for (text, needle) in cases {
        let err = parse(text).expect_err(needle);
        assert!(err.contains(needle), "expected '{needle}' in: {err}");
        assert!(err.starts_with("test.toml"), "{err}");
    }
}
