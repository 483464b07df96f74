//! `poe batch`'s Parquet tables (`poe_io::batch::parquet`, #21): the trajectory table of a real
//! Sawyer plan read back value for value, the summary's flattened metric columns and their
//! types, consolidation of parts (with different joint counts) by copying column chunks, and
//! `row_count` on damaged bytes.
//!
//! Set `POE_BATCH_PARQUET_DIR` to keep the files the tests write (e.g. to read them with
//! pyarrow); by default they go to a temporary directory.

use nalgebra::{Quaternion, UnitQuaternion};
use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::{Field, Row};
use poe_ik::Robot;
use poe_ik::path::task::Task;
use poe_ik::plan::Plan;
use poe_ik::planner::{Method, PlanRequest, Planned, plan};
use poe_io::batch::parquet::{SummaryRow, consolidate, row_count, summary_bytes, trajectory_bytes};
use serde_json::{Map, Value, json};
use std::fs::File;
use std::path::{Path, PathBuf};

const START: [f64; 7] = [0.0, -0.5, 0.0, 1.0, 0.0, 0.5, 0.0];

/// NR on the Sawyer: a line 5 cm from the tool position at `START`, sampled every 0.1 s.
fn line_plan(duration: f64) -> Planned {
    let robot = Robot::sawyer();
    let p = robot.model.fk_space(&mut poe_core::Data::new(&robot.model), &START).unwrap().translation;
    let to = [p.x + 0.03, p.y - 0.03, p.z + 0.0229];
    let task = Task::line(&robot.model, &START, to, None, duration, 0.1).unwrap();
    plan(&robot, &PlanRequest::new(task, Method::Nr(Default::default()))).unwrap()
}

/// `plan` cut to its first `m` joints (a consistent plan of another joint count).
fn first_joints(plan: &Plan, m: usize) -> Plan {
    let n = plan.trajectory.dof;
    let cut = |v: &[f64]| v.chunks(n).flat_map(|row| row[..m].to_vec()).collect::<Vec<f64>>();
    let mut p = plan.clone();
    p.trajectory.dof = m;
    p.trajectory.q = cut(&plan.trajectory.q);
    p.trajectory.qd = cut(&plan.trajectory.qd);
    p.trajectory.qdd = cut(&plan.trajectory.qdd);
    p.tau = cut(&plan.tau);
    p.joint_names.truncate(m);
    p.method = "cut".into();
    p
}

/// Where the tests' files go: `POE_BATCH_PARQUET_DIR` or a temporary directory.
struct Dir {
    path: PathBuf,
    _temp: Option<tempfile::TempDir>,
}

fn dir() -> Dir {
    match std::env::var_os("POE_BATCH_PARQUET_DIR") {
        Some(p) => {
            std::fs::create_dir_all(&p).unwrap();
            Dir { path: p.into(), _temp: None }
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            Dir { path: t.path().to_path_buf(), _temp: Some(t) }
        }
    }
}

/// Writes `bytes` to `dir/name` and opens it with the parquet crate's reader.
fn open(dir: &Path, name: &str, bytes: &[u8]) -> SerializedFileReader<File> {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    SerializedFileReader::try_from(path.as_path()).unwrap()
}

fn rows(reader: &SerializedFileReader<File>) -> Vec<Row> {
    reader.get_row_iter(None).unwrap().map(|r| r.unwrap()).collect()
}

fn get<'a>(row: &'a Row, name: &str) -> &'a Field {
    row.get_column_iter().find(|(n, _)| n.as_str() == name).map(|(_, f)| f).unwrap_or_else(|| panic!("no {name}"))
}

fn double(f: &Field) -> f64 {
    match f {
        Field::Double(x) => *x,
        other => panic!("expected a double, got {other:?}"),
    }
}

fn doubles(f: &Field) -> Vec<f64> {
    match f {
        Field::ListInternal(l) => l.elements().iter().map(double).collect(),
        other => panic!("expected a list, got {other:?}"),
    }
}

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

fn key_values(reader: &SerializedFileReader<File>) -> Vec<(String, String)> {
    let kv = reader.metadata().file_metadata().key_value_metadata().cloned().unwrap_or_default();
    kv.into_iter().map(|e| (e.key, e.value.unwrap_or_default())).collect()
}

/// (name, physical type, logical type, max definition level, max repetition level) per leaf.
fn leaves(reader: &SerializedFileReader<File>) -> Vec<(String, PhysicalType, Option<LogicalType>, i16, i16)> {
    let schema = reader.metadata().file_metadata().schema_descr();
    (0..schema.num_columns())
        .map(|i| {
            let c = schema.column(i);
            let name = c.path().parts().join("/");
            (name, c.physical_type(), c.logical_type_ref().cloned(), c.max_def_level(), c.max_rep_level())
        })
        .collect()
}

/// Every column chunk is Zstd-compressed and has statistics.
fn assert_zstd_with_statistics(reader: &SerializedFileReader<File>) {
    for g in reader.metadata().row_groups() {
        for c in g.columns() {
            assert!(matches!(c.compression(), Compression::ZSTD(_)), "{:?}", c.column_path());
            assert!(c.statistics().is_some(), "{:?}", c.column_path());
        }
    }
}

#[test]
fn trajectory_table_holds_the_plan_bit_for_bit() {
    let planned = line_plan(1.0);
    let plan = &planned.plan;
    let (samples, n) = (plan.trajectory.len(), plan.trajectory.dof);
    assert_eq!((samples, n), (11, 7));
    let bytes = trajectory_bytes("task-7", plan).unwrap();
    assert_eq!(row_count(&bytes).unwrap(), samples);
    let dir = dir();
    let reader = open(&dir.path, "trajectory.parquet", &bytes);
    assert_eq!(reader.num_row_groups(), 1);
    assert_eq!(reader.metadata().file_metadata().num_rows(), samples as i64);
    assert_zstd_with_statistics(&reader);
    let names = serde_json::to_string(&plan.joint_names).unwrap();
    let expected_kv = [("poe.schema", "trajectory/1"), ("poe.joint_names", names.as_str()), ("poe.method", "nr")];
    assert_eq!(key_values(&reader), expected_kv.map(|(k, v)| (k.to_string(), v.to_string())));
    let joint_names: Vec<String> = serde_json::from_str(&names).unwrap();
    assert_eq!(joint_names.len(), 7);

    use PhysicalType::{BYTE_ARRAY, DOUBLE, INT32};
    let mut expected = vec![
        ("task_id".to_string(), BYTE_ARRAY, Some(LogicalType::String), 0, 0),
        ("sample".to_string(), INT32, None, 0, 0),
        ("t".to_string(), DOUBLE, None, 0, 0),
    ];
    for list in ["q", "qd", "qdd", "tau"] {
        expected.push((format!("{list}/list/element"), DOUBLE, None, 1, 1));
    }
    for s in ["tool_x", "tool_y", "tool_z", "tool_qw", "tool_qx", "tool_qy", "tool_qz", "desired_x", "desired_y"] {
        expected.push((s.to_string(), DOUBLE, None, 0, 0));
    }
    expected.push(("desired_z".to_string(), DOUBLE, None, 0, 0));
    assert_eq!(leaves(&reader), expected);
    for f in reader.metadata().file_metadata().schema().get_fields() {
        assert_eq!(f.get_basic_info().repetition(), Repetition::REQUIRED, "{}", f.name());
        if ["q", "qd", "qdd", "tau"].contains(&f.name()) {
            assert_eq!(f.get_basic_info().logical_type_ref(), Some(&LogicalType::List));
        }
    }

    let rows = rows(&reader);
    assert_eq!(rows.len(), samples);
    let mut prev = [0.0; 4];
    for (k, row) in rows.iter().enumerate() {
        let names: Vec<&str> = row.get_column_iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, expected_top_level());
        assert_eq!(get(row, "task_id"), &Field::Str("task-7".into()));
        assert_eq!(get(row, "sample"), &Field::Int(k as i32));
        assert_eq!(double(get(row, "t")).to_bits(), plan.trajectory.t[k].to_bits());
        let traj = &plan.trajectory;
        for (name, want) in [("q", traj.q(k)), ("qd", traj.qd(k)), ("qdd", traj.qdd(k)), ("tau", plan.tau(k))] {
            let got = doubles(get(row, name));
            assert_eq!(got.len(), n, "{name}");
            assert_eq!(bits(&got), bits(want), "{name} at {k}");
        }
        let (a, d) = (&plan.achieved[k], &plan.desired[k]);
        let tool: Vec<f64> = ["tool_x", "tool_y", "tool_z"].iter().map(|c| double(get(row, c))).collect();
        assert_eq!(bits(&tool), bits(a.translation.as_slice()));
        let desired: Vec<f64> = ["desired_x", "desired_y", "desired_z"].iter().map(|c| double(get(row, c))).collect();
        assert_eq!(bits(&desired), bits(d.translation.as_slice()));
        let [w, x, y, z] = ["tool_qw", "tool_qx", "tool_qy", "tool_qz"].map(|c| double(get(row, c)));
        // Continuous along the trajectory: qw ≥ 0 first, then the sign nearest the previous one.
        if k == 0 {
            assert!(w >= 0.0);
        } else {
            assert!(w * prev[0] + x * prev[1] + y * prev[2] + z * prev[3] >= 0.0, "sign jump at {k}");
        }
        prev = [w, x, y, z];
        let q = Quaternion::new(w, x, y, z);
        assert!((q.norm() - 1.0).abs() < 1e-12, "|q| = {}", q.norm());
        let r = UnitQuaternion::new_unchecked(q).to_rotation_matrix();
        assert!((r.matrix() - a.rotation).abs().max() < 1e-12, "sample {k}");
    }
}

fn expected_top_level() -> Vec<&'static str> {
    vec![
        "task_id",
        "sample",
        "t",
        "q",
        "qd",
        "qdd",
        "tau",
        "tool_x",
        "tool_y",
        "tool_z",
        "tool_qw",
        "tool_qx",
        "tool_qy",
        "tool_qz",
        "desired_x",
        "desired_y",
        "desired_z",
    ]
}

#[test]
fn trajectory_of_an_inconsistent_plan_is_an_error() {
    let mut plan = line_plan(1.0).plan;
    plan.tau.pop();
    let e = trajectory_bytes("x", &plan).unwrap_err();
    assert!(e.to_string().contains("tau"), "{e}");
    let mut plan = line_plan(1.0).plan;
    plan.achieved.pop();
    assert!(trajectory_bytes("x", &plan).is_err());
}

/// Dotted names of `m`'s leaves, in order (the expected flattening).
fn flat(m: &Map<String, Value>, prefix: &str, out: &mut Vec<(String, Value)>) {
    for (k, v) in m {
        let name = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            Value::Object(o) => flat(o, &name, out),
            v => out.push((name, v.clone())),
        }
    }
}

#[test]
fn summary_flattens_metrics_into_typed_columns() {
    let planned = line_plan(1.0);
    let ok_metrics = planned.metrics.to_json();
    assert_eq!(ok_metrics["samples"], json!(11));
    assert!(ok_metrics["retiming"].is_null() && ok_metrics["min_clearance_m"].is_null(), "{ok_metrics:?}");
    let hand = json!({
        "smoothing": {"peak_jerk": 2.5, "passes": 3, "inner": {"flag": false}},
        "weights": [1.0, null, 2.5],
        "top_actions": [{"action": 1, "uses": 4}, {"action": 2, "uses": 1}],
        "labels": ["a", "b"],
        "empty": {},
        "samples": "many",
        "retiming": {"limits": {"velocity": 0.5}},
        "method": "si-poe",
        "within_limits": true,
    });
    let Value::Object(hand) = hand else { unreachable!() };
    let rows = vec![
        SummaryRow {
            id: "a".into(),
            method: "nr".into(),
            robot: "sawyer".into(),
            status: "ok".into(),
            message: None,
            compute_time_s: planned.plan.metrics.compute_time_s,
            metrics: ok_metrics.clone(),
        },
        SummaryRow {
            id: "b".into(),
            method: "nr".into(),
            robot: "sawyer".into(),
            status: "infeasible".into(),
            message: Some("IK diverged at sample 3".into()),
            compute_time_s: 0.25,
            metrics: Map::new(),
        },
        SummaryRow {
            id: "c".into(),
            method: "si-poe".into(),
            robot: "sawyer".into(),
            status: "ok".into(),
            message: None,
            compute_time_s: 1.5,
            metrics: hand.clone(),
        },
    ];
    let bytes = summary_bytes(&rows).unwrap();
    assert_eq!(row_count(&bytes).unwrap(), 3);
    let dir = dir();
    let reader = open(&dir.path, "summary.parquet", &bytes);
    assert_zstd_with_statistics(&reader);
    assert_eq!(key_values(&reader), vec![("poe.schema".to_string(), "summary/1".to_string())]);

    // The columns: fixed ones, then the flattened metrics in order of first appearance.
    let fixed = ["id", "method", "robot", "status", "message", "compute_time_s"];
    let (mut a, mut c) = (Vec::new(), Vec::new());
    flat(&ok_metrics, "", &mut a);
    flat(&hand, "", &mut c);
    let rename = |n: &str| if fixed.contains(&n) { format!("metrics.{n}") } else { n.to_string() };
    let mut names: Vec<String> = fixed.iter().map(|s| s.to_string()).collect();
    for (n, _) in a.iter().chain(&c) {
        let n = rename(n);
        if !names.contains(&n) && n != "retiming" {
            names.push(n);
        }
    }
    let fields = reader.metadata().file_metadata().schema().get_fields().to_vec();
    let got: Vec<String> = fields.iter().map(|f| f.name().to_string()).collect();
    assert_eq!(got, names);
    for must in ["metrics.method", "metrics.robot", "metrics.compute_time_s", "retiming.limits.velocity"] {
        assert!(got.iter().any(|g| g == must), "{must}");
    }
    assert!(!got.iter().any(|g| g == "empty" || g == "retiming"), "{got:?}");
    for f in &fields {
        let required = fixed.contains(&f.name()) && f.name() != "message";
        let want = if required { Repetition::REQUIRED } else { Repetition::OPTIONAL };
        assert_eq!(f.get_basic_info().repetition(), want, "{}", f.name());
    }

    // Types from the schema.
    use PhysicalType::{BOOLEAN, BYTE_ARRAY, DOUBLE};
    let leaves = leaves(&reader);
    let leaf = |name: &str| leaves.iter().find(|l| l.0 == name).unwrap_or_else(|| panic!("no leaf {name}")).clone();
    let text = Some(LogicalType::String);
    assert_eq!(leaf("id"), ("id".into(), BYTE_ARRAY, text.clone(), 0, 0));
    assert_eq!(leaf("message"), ("message".into(), BYTE_ARRAY, text.clone(), 1, 0));
    assert_eq!(leaf("compute_time_s"), ("compute_time_s".into(), DOUBLE, None, 0, 0));
    assert_eq!(leaf("smoothing.peak_jerk"), ("smoothing.peak_jerk".into(), DOUBLE, None, 1, 0));
    assert_eq!(leaf("smoothing.passes").1, DOUBLE); // integers are doubles
    assert_eq!(leaf("smoothing.inner.flag").1, BOOLEAN);
    assert_eq!(leaf("within_limits").1, BOOLEAN);
    assert_eq!(leaf("weights/list/element"), ("weights/list/element".into(), DOUBLE, None, 3, 1));
    assert_eq!(leaf("peak_torque/list/element").1, DOUBLE);
    assert_eq!(leaf("min_clearance_m"), ("min_clearance_m".into(), DOUBLE, None, 1, 0)); // null everywhere
    // Strings, and JSON text: arrays of objects or strings, and a number in row a but a string in c.
    for string in ["top_actions", "labels", "samples", "metrics.method", "derivatives"] {
        assert_eq!(leaf(string), (string.into(), BYTE_ARRAY, text.clone(), 1, 0), "{string}");
    }
    let weights = fields.iter().find(|f| f.name() == "weights").unwrap();
    assert_eq!(weights.get_basic_info().logical_type_ref(), Some(&LogicalType::List));

    // Values.
    let table = crate::rows(&reader);
    assert_eq!(table.len(), 3);
    let ids: Vec<&Field> = table.iter().map(|r| get(r, "id")).collect();
    assert_eq!(ids, [&Field::Str("a".into()), &Field::Str("b".into()), &Field::Str("c".into())]);
    assert_eq!(get(&table[0], "message"), &Field::Null);
    assert_eq!(get(&table[1], "message"), &Field::Str("IK diverged at sample 3".into()));
    assert_eq!(get(&table[1], "status"), &Field::Str("infeasible".into()));
    assert_eq!(double(get(&table[0], "compute_time_s")).to_bits(), rows[0].compute_time_s.to_bits());
    assert_eq!(get(&table[2], "compute_time_s"), &Field::Double(1.5));
    // The failed row holds null in every metric column.
    for (name, f) in table[1].get_column_iter().skip(fixed.len()) {
        assert_eq!(f, &Field::Null, "{name}");
    }
    // Row a: every metric as it was, but "samples", which row c turned into JSON text.
    for (name, v) in &a {
        if name == "retiming" {
            continue; // null here, an object in row c: only its dotted columns exist
        }
        let f = get(&table[0], &rename(name));
        match v {
            Value::Null => assert_eq!(f, &Field::Null, "{name}"),
            _ if name == "samples" => assert_eq!(f, &Field::Str("11".into())),
            Value::Number(x) => assert_eq!(double(f).to_bits(), x.as_f64().unwrap().to_bits(), "{name}"),
            Value::Bool(b) => assert_eq!(f, &Field::Bool(*b), "{name}"),
            Value::String(s) => assert_eq!(f, &Field::Str(s.clone()), "{name}"),
            Value::Array(xs) if xs.iter().all(Value::is_number) => {
                let want: Vec<f64> = xs.iter().map(|x| x.as_f64().unwrap()).collect();
                assert_eq!(bits(&doubles(f)), bits(&want), "{name}");
            }
            other => assert_eq!(f, &Field::Str(serde_json::to_string(other).unwrap()), "{name}"),
        }
    }
    let c_row = &table[2];
    assert_eq!(get(c_row, "smoothing.peak_jerk"), &Field::Double(2.5));
    assert_eq!(get(c_row, "smoothing.passes"), &Field::Double(3.0));
    assert_eq!(get(c_row, "smoothing.inner.flag"), &Field::Bool(false));
    let Field::ListInternal(w) = get(c_row, "weights") else { panic!("weights") };
    assert_eq!(w.elements(), [Field::Double(1.0), Field::Null, Field::Double(2.5)]);
    assert_eq!(get(&table[0], "weights"), &Field::Null);
    let actions = r#"[{"action":1,"uses":4},{"action":2,"uses":1}]"#;
    assert_eq!(get(c_row, "top_actions"), &Field::Str(actions.into()));
    assert_eq!(get(c_row, "labels"), &Field::Str(r#"["a","b"]"#.into()));
    assert_eq!(get(c_row, "samples"), &Field::Str(r#""many""#.into()));
    assert_eq!(get(c_row, "retiming.limits.velocity"), &Field::Double(0.5));
    assert_eq!(get(&table[0], "retiming.limits.velocity"), &Field::Null);
    assert_eq!(get(c_row, "metrics.method"), &Field::Str("si-poe".into()));
    assert_eq!(get(c_row, "within_limits"), &Field::Bool(true));
    assert_eq!(get(c_row, "peak_torque"), &Field::Null); // an NR metric: null for si-poe
    assert_eq!(get(c_row, "min_clearance_m"), &Field::Null);
}

#[test]
fn summary_edge_cases() {
    let empty = summary_bytes(&[]).unwrap();
    assert_eq!(row_count(&empty).unwrap(), 0);
    let row = |metrics: Value| SummaryRow {
        id: "x".into(),
        method: "nr".into(),
        robot: "r".into(),
        status: "error".into(),
        message: Some("boom".into()),
        compute_time_s: 0.0,
        metrics: metrics.as_object().unwrap().clone(),
    };
    // Two metrics of one row flattening to one name.
    let e = summary_bytes(&[row(json!({"a.b": 1, "a": {"b": 2}}))]).unwrap_err();
    assert!(e.to_string().contains("a.b"), "{e}");
    // Across rows the same name is the same column; an empty list, a null list.
    let bytes = summary_bytes(&[row(json!({"a.b": 1, "v": []})), row(json!({"a": {"b": 2}, "v": null}))]).unwrap();
    let dir = dir();
    let reader = open(&dir.path, "summary_edge.parquet", &bytes);
    let table = rows(&reader);
    assert_eq!(get(&table[0], "a.b"), &Field::Double(1.0));
    assert_eq!(get(&table[1], "a.b"), &Field::Double(2.0));
    let Field::ListInternal(v) = get(&table[0], "v") else { panic!("v") };
    assert!(v.elements().is_empty());
    assert_eq!(get(&table[1], "v"), &Field::Null);
}

#[test]
fn consolidate_copies_the_parts_in_order() {
    let (one, two) = (line_plan(1.0).plan, line_plan(2.0).plan);
    let three = first_joints(&one, 3);
    let parts = vec![
        trajectory_bytes("first", &one).unwrap(),
        trajectory_bytes("second", &two).unwrap(),
        trajectory_bytes("third", &three).unwrap(),
    ];
    let table = consolidate(&parts).unwrap();
    assert_eq!(consolidate(&parts).unwrap(), table, "deterministic");
    let counts = [one.trajectory.len(), two.trajectory.len(), three.trajectory.len()];
    assert_eq!(counts, [11, 21, 11]);
    assert_eq!(row_count(&table).unwrap(), 43);
    let dir = dir();
    let reader = open(&dir.path, "trajectories.parquet", &table);
    assert_eq!(reader.num_row_groups(), 3);
    assert_zstd_with_statistics(&reader);
    assert_eq!(key_values(&reader), vec![("poe.schema".to_string(), "trajectory/1".to_string())]);
    let got = rows(&reader);
    let mut want = Vec::new();
    for (i, part) in parts.iter().enumerate() {
        let r = open(&dir.path, &format!("part{i}.parquet"), part);
        assert_eq!(r.metadata().file_metadata().schema(), reader.metadata().file_metadata().schema());
        // The column chunks are the parts' bytes, copied.
        let (src, dst) = (&r.metadata().row_groups()[0], &reader.metadata().row_groups()[i]);
        assert_eq!(dst.num_rows(), src.num_rows());
        for (s, d) in src.columns().iter().zip(dst.columns()) {
            let (s_range, d_range) = (s.byte_range(), d.byte_range());
            let (s0, d0) = (s_range.0 as usize, d_range.0 as usize);
            assert_eq!(s_range.1, d_range.1);
            let len = s_range.1 as usize;
            assert_eq!(part[s0..s0 + len], table[d0..d0 + len], "{:?}", s.column_path());
            assert_eq!(s.statistics(), d.statistics());
        }
        want.extend(rows(&r));
    }
    assert_eq!(got, want);
    let ids: Vec<&Field> = got.iter().map(|r| get(r, "task_id")).collect();
    let expect: Vec<Field> = [("first", 11), ("second", 21), ("third", 11)]
        .iter()
        .flat_map(|(s, k)| vec![Field::Str(s.to_string()); *k])
        .collect();
    assert_eq!(ids, expect.iter().collect::<Vec<_>>());
    assert_eq!(doubles(get(&got[40], "q")).len(), 3);
    assert_eq!(bits(&doubles(get(&got[40], "q"))), bits(three.trajectory.q(8)));
    assert_eq!(get(&got[12], "sample"), &Field::Int(1));
    assert_eq!(double(get(&got[31], "t")).to_bits(), two.trajectory.t[21 - 1].to_bits());

    // No parts: an empty table; a part of another table: an error.
    assert_eq!(row_count(&consolidate(&[]).unwrap()).unwrap(), 0);
    let summary = summary_bytes(&[]).unwrap();
    assert!(consolidate(&[parts[0].clone(), summary]).unwrap_err().to_string().contains("part 1"));
    assert!(consolidate(&[b"garbage".to_vec()]).is_err());
}

#[test]
fn row_count_rejects_damaged_bytes() {
    let bytes = trajectory_bytes("t", &line_plan(1.0).plan).unwrap();
    assert_eq!(row_count(&bytes).unwrap(), 11);
    for len in 0..bytes.len() {
        assert!(row_count(&bytes[..len]).is_err(), "truncated to {len} of {} bytes", bytes.len());
    }
    let mut fake = b"PAR1".to_vec();
    fake.extend([0u8; 64]);
    fake.extend(40u32.to_le_bytes());
    fake.extend(b"PAR1");
    for garbage in [&b""[..], b"not a parquet file", b"PAR1PAR1", b"PAR1\0\0\0\0PAR1", &fake] {
        assert!(row_count(garbage).is_err(), "{garbage:?}");
    }
    // A damaged data page is an error, not a panic.
    let reader = open(&dir().path, "damaged.parquet", &bytes);
    let (start, len) = reader.metadata().row_groups()[0].column(3).byte_range();
    let mut damaged = bytes.clone();
    for b in &mut damaged[start as usize + len as usize / 2..(start + len) as usize] {
        *b ^= 0x5a;
    }
    assert!(row_count(&damaged).is_err());
}

#[test]
fn damaged_files_give_errors_not_panics() {
    let planned = line_plan(1.0);
    let summary = SummaryRow {
        id: "a".into(),
        method: "nr".into(),
        robot: "sawyer".into(),
        status: "ok".into(),
        message: None,
        compute_time_s: 1.0,
        metrics: planned.metrics.to_json(),
    };
    let files = [trajectory_bytes("t", &planned.plan).unwrap(), summary_bytes(&[summary]).unwrap()];
    let mut errors = 0;
    for bytes in &files {
        for i in 0..bytes.len() {
            for mask in [0x01u8, 0xff] {
                let mut damaged = bytes.clone();
                damaged[i] ^= mask;
                for result in [row_count(&damaged).map(|_| ()), consolidate(&[damaged]).map(|_| ())] {
                    if let Err(e) = result {
                        assert!(!e.to_string().contains("panicked"), "byte {i} ^ {mask:#x}: {e}");
                        errors += 1;
                    }
                }
            }
        }
    }
    assert!(errors > 0);
}
