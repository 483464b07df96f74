//! Running a task file into an output directory (poe_io::batch::outdir, #21): the layout, failed
//! tasks recorded rather than fatal, the same tables whatever the thread count, and resuming (a
//! complete task is skipped, a damaged or changed one is planned again).

use poe_ik::Robot;
use poe_ik::batch::{GenerateOptions, RunOptions, Status, generate};
use poe_io::batch::outdir::{BatchOptions, TaskRecord};
use poe_io::batch::parquet::row_count;
use poe_io::batch::session::run_batch;
use poe_io::batch::spec::{RobotSpec, TaskFile, from_generated, parse, to_line};
use std::path::Path;

fn task_file(dir: &Path) -> TaskFile {
    let g = generate(
        &Robot::sawyer(),
        &GenerateOptions {
            count: 7,
            seed: 9,
            obstacles: 1,
            methods: vec!["nr".into(), "si-poe".into(), "csa".into()],
            infeasible_fraction: 0.25,
            ..Default::default()
        },
    )
    .unwrap();
    let mut text: String = g.iter().map(|t| to_line(&from_generated(t, &RobotSpec::default())) + "\n").collect();
    text.push_str(r#"{"id": "broken", "path": "missing.toml"}"#);
    text.push('\n');
    parse(&text, "tasks.jsonl", dir).unwrap()
}

fn records(out: &Path, file: &TaskFile) -> Vec<TaskRecord> {
    file.tasks
        .iter()
        .map(|t| {
            let text = std::fs::read_to_string(out.join("tasks").join(format!("{}.json", t.id))).unwrap();
            serde_json::from_str(&text).unwrap()
        })
        .collect()
}

fn options(jobs: usize) -> BatchOptions {
    BatchOptions { mcap: true, run: RunOptions { jobs, task_timeout: None } }
}

#[test]
fn a_batch_writes_every_output_and_records_failures() {
    let dir = tempfile::tempdir().unwrap();
    let file = task_file(dir.path());
    let out = dir.path().join("out");
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let s = run_batch(&file, &out, &options(2), &|_| {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(s.total, 8);
    assert_eq!(calls.into_inner(), 7, "one progress call per planned task (the broken one is not planned)");
    assert_eq!(s.ok + s.failed(), 8);
    assert!(s.error >= 1 && s.infeasible >= 1 && s.ok >= 3, "{s:?}");
    let recs = records(&out, &file);
    let broken = recs.iter().find(|r| r.id == "broken").unwrap();
    assert_eq!(broken.status, Status::Error);
    assert!(broken.message.as_ref().unwrap().contains("missing.toml"), "{:?}", broken.message);
    let mut rows = 0;
    for r in &recs {
        let mcap = out.join("plans").join(format!("{}.mcap", r.id));
        let part = out.join("tasks").join(format!("{}.parquet", r.id));
        assert_eq!(mcap.exists(), r.status == Status::Ok, "{}", r.id);
        assert_eq!(part.exists(), r.status == Status::Ok, "{}", r.id);
        if r.status == Status::Ok {
            let bytes = std::fs::read(&mcap).unwrap();
            poe_io::mcap::verify_bytes(&bytes, &mcap).unwrap();
            rows += row_count(&std::fs::read(&part).unwrap()).unwrap();
            assert!(r.metrics.contains_key("max_position_error_m"));
        } else {
            assert!(r.message.is_some() && r.metrics.is_empty());
        }
    }
    assert_eq!(row_count(&std::fs::read(out.join("summary.parquet")).unwrap()).unwrap(), 8);
    assert_eq!(row_count(&std::fs::read(out.join("trajectories.parquet")).unwrap()).unwrap(), rows);
    let leftovers: Vec<_> = std::fs::read_dir(out.join("tasks"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".poe-tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind");
}

#[test]
fn one_or_two_threads_and_a_resumed_run_give_the_same_tables() {
    let dir = tempfile::tempdir().unwrap();
    let file = task_file(dir.path());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run_batch(&file, &a, &options(1), &|_| {}).unwrap();
    run_batch(&file, &b, &options(2), &|_| {}).unwrap();
    let traj = |d: &Path| std::fs::read(d.join("trajectories.parquet")).unwrap();
    assert_eq!(traj(&a), traj(&b), "the trajectories depend on the thread count");
    let strip = |rs: Vec<TaskRecord>| -> Vec<(String, Status, Option<String>, Option<u32>)> {
        rs.into_iter().map(|r| (r.id, r.status, r.message, r.trajectory_crc32)).collect()
    };
    assert_eq!(strip(records(&a, &file)), strip(records(&b, &file)));

    // A rerun skips everything; the tables come out the same.
    let before = traj(&a);
    let s = run_batch(&file, &a, &options(2), &|_| {}).unwrap();
    assert_eq!(s.resumed, 8);
    assert_eq!(traj(&a), before);

    // A damaged plan file, a lost record and a changed task are planned again.
    let ok: Vec<TaskRecord> = records(&a, &file).into_iter().filter(|r| r.status == Status::Ok).collect();
    let mcap = a.join("plans").join(format!("{}.mcap", ok[0].id));
    let mut bytes = std::fs::read(&mcap).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xff;
    std::fs::write(&mcap, bytes).unwrap();
    std::fs::remove_file(a.join("tasks").join(format!("{}.json", ok[1].id))).unwrap();
    let mut changed = file.clone();
    let i = changed.tasks.iter().position(|t| t.id == ok[2].id).unwrap();
    changed.tasks[i].seed += 1;
    let s = run_batch(&changed, &a, &options(2), &|_| {}).unwrap();
    assert_eq!(s.resumed, 5, "three tasks to redo");
    let m = std::fs::read(&mcap).unwrap();
    poe_io::mcap::verify_bytes(&m, &mcap).unwrap();
    assert_eq!(strip(records(&a, &changed))[..i], strip(records(&b, &file))[..i]);
}
