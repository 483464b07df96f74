//! Hostile MCAP files (#14): a real plan file written by `poe_io::mcap::write_plan`, then
//! truncated, bit-flipped, spliced with a zstd bomb or an absurd declared size, and a 2 GiB sparse
//! file. Every reader must fail fast with a message that names the file, the reason and the byte
//! offset (`poe_io::mcap::verify`).

use nalgebra::Vector3;
use poe_core::{Data, Environment, Model, Pose, robots};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;
use poe_ik::plan::Plan;
use poe_io::mcap as mcap_io;
use poe_io::mcap::{McapError, McapMeta};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const BENT: [f64; 7] = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];

fn demo_plan(model: &Model, samples: usize) -> Plan {
    let a = model.fk_space(&mut Data::new(model), &BENT).unwrap();
    let b = Pose::new(a.rotation, a.translation + Vector3::new(-0.1, 0.08, 0.1));
    let traj = CartesianTrajectory::line(&a, &b, 1.0, TimeScaling::Quintic);
    let times = sample_times(1.0, 1.0 / (samples - 1) as f64).unwrap();
    let (jt, task) = track(model, &traj, &times, &BENT, &TrackingOptions::default()).unwrap();
    let names = model.joints().iter().map(|j| j.name.to_string()).collect();
    let label = poe_ik::plan::Label { method: "nr", joint_names: names, compute_time_s: 0.25 };
    Plan::evaluate(model, label, jt, &task, &Environment::default(), true).unwrap()
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("poe-mcap-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A real plan file's bytes.
fn plan_bytes(dir: &Path) -> Vec<u8> {
    let model = robots::sawyer();
    let path = dir.join("plan.mcap");
    mcap_io::write_plan(&path, &model, &demo_plan(&model, 21), None, &McapMeta::new("sawyer", "poe-test/0")).unwrap();
    std::fs::read(&path).unwrap()
}

#[path = "../../../tests/support/mcap_bytes.rs"]
mod mcap_bytes;
use mcap_bytes::{first, flip, le64, splice_chunk, summary_start};

struct Case {
    name: &'static str,
    bytes: Vec<u8>,
    words: Vec<String>,
}

fn case(name: &'static str, bytes: Vec<u8>, words: &[&str]) -> Case {
    Case { name, bytes, words: words.iter().map(|w| w.to_string()).collect() }
}

#[test]
fn every_corruption_of_a_plan_file_is_an_error_that_says_where() {
    let dir = tmp_dir("table");
    let b = plan_bytes(&dir);
    let len = b.len();
    let (chunk, chunk_len) = first(&b, 0x06, 0);
    let sum = summary_start(&b);
    let (channel, _) = first(&b, 0x04, sum);
    let (schema, schema_len) = first(&b, 0x03, sum);
    let (attachment, _) = first(&b, 0x09, 0);
    let (msg_index, _) = first(&b, 0x07, 0);
    let footer = len - 8 - 29;
    let trunc = |n: usize| {
        let words = [format!("is truncated: it ends at byte {n}")];
        Case { name: "truncated", bytes: b[..n].to_vec(), words: words.to_vec() }
    };

    let mut cases = vec![
        case("empty", Vec::new(), &["is empty (0 bytes), not an MCAP file"]),
        case(
            "wrong magic",
            b"\x89MCAP1\r\n rest of a file".to_vec(),
            &["is not an MCAP file (it does not start with the MCAP magic bytes)"],
        ),
        case("text", b"not an mcap file at all".to_vec(), &["is not an MCAP file"]),
        case(
            "magic only",
            b[..8].to_vec(),
            &["is truncated: it ends at byte 8, after the magic bytes, before its DataEnd record"],
        ),
        case(
            "renamed topic in the summary",
            flip(&b, channel + 9 + 2 + 2 + 4 + 2),
            &["is damaged: the summary section's CRC does not match (stored 0x"],
        ),
        case(
            "flipped schema bytes in the summary",
            flip(&b, schema + 9 + schema_len - 3),
            &["is damaged: the summary section's CRC does not match"],
        ),
        case(
            "flipped compressed byte in a chunk",
            flip(&b, chunk + 9 + chunk_len / 2),
            &[&format!("is damaged: the chunk at byte {chunk} ")],
        ),
        case(
            "flipped byte in the footer's CRC",
            flip(&b, footer + 9 + 16),
            &["is damaged: the summary section's CRC does not match"],
        ),
        case(
            "flipped byte in the footer's summary_start",
            flip(&b, footer + 9 + 1),
            &["is damaged: the Footer's summary_start is", &format!("but the summary section starts at byte {sum}")],
        ),
        case(
            "flipped byte in the closing magic",
            flip(&b, len - 3),
            &[&format!("is not followed by the MCAP magic bytes (at byte {})", len - 8)],
        ),
        case(
            "flipped URDF attachment",
            flip(&b, attachment + 200),
            &[&format!(
                "is damaged: the attachment \"robot.urdf\" at byte {attachment} does not match its CRC (stored 0x"
            )],
        ),
        case(
            "flipped message index entry",
            flip(&b, msg_index + 9 + 6 + 1),
            &["is damaged: the data section's CRC does not match (stored 0x"],
        ),
        case(
            "flipped message index length",
            flip(&b, msg_index + 9 + 5),
            &[&format!(
                "is damaged: the MessageIndex record at byte {msg_index} is malformed: its records field runs past the record's end"
            )],
        ),
        case(
            "flipped record opcode",
            {
                let mut v = b.clone();
                v[msg_index] = 0x00;
                v
            },
            &[&format!("is damaged: the record at byte {msg_index} has the invalid opcode 0x00")],
        ),
        case(
            "trailing bytes",
            [&b[..], b"x"].concat(),
            &["is damaged: it goes on for 1 bytes after its closing magic bytes"],
        ),
    ];
    for n in 1..8 {
        cases.push(Case {
            name: "1..7 bytes of magic",
            bytes: b[..n].to_vec(),
            words: vec![format!("is truncated: it ends at byte {n}, inside the MCAP magic bytes")],
        });
    }
    for n in [
        12,
        20,
        chunk + 5,
        chunk + 100,
        chunk + chunk_len,
        sum + 3,
        sum + 40,
        footer + 4,
        footer + 20,
        len - 4,
        len - 1,
    ] {
        cases.push(trunc(n));
    }
    cases.push(case(
        "truncated inside the first chunk",
        b[..chunk + 100].to_vec(),
        &[&format!("inside a Chunk record (at byte {chunk}) that declares {chunk_len} bytes")],
    ));
    cases.push(case(
        "truncated after the data section",
        b[..sum].to_vec(),
        &[&format!("is truncated: it ends at byte {sum}, after a DataEnd record, before its Footer record")],
    ));
    cases.push(case("truncated inside the closing magic", b[..len - 1].to_vec(), &["inside its closing magic bytes"]));

    // A zstd bomb: 64 MiB of zeros (a few KB compressed), declared as 1 KiB.
    let mut bomb = Vec::new();
    zstd::stream::copy_encode(std::io::repeat(0).take(64 << 20), &mut bomb, 3).unwrap();
    assert!(bomb.len() < 64 << 10, "{}", bomb.len());
    let (bombed, at) = splice_chunk(&b, &bomb, 1024, 0x1234_5678);
    let bomb_case = case(
        "zstd bomb",
        bombed,
        &[&format!("is damaged: the chunk at byte {at} inflates past its declared size of 1024 bytes")],
    );
    let small = zstd::encode_all(&b"0123456789"[..], 3).unwrap();
    for declared in [u64::MAX, 5 << 30] {
        let (absurd, at) = splice_chunk(&b, &small, declared, 0x1234_5678);
        cases.push(case(
            "absurd declared size",
            absurd,
            &[&format!(
                "is damaged: the chunk at byte {at} declares an uncompressed size of {declared} bytes, more than the"
            )],
        ));
    }
    let (short, at) = splice_chunk(&b, &small, 11, 0x1234_5678);
    cases.push(case(
        "inflates short",
        short,
        &[&format!("the chunk at byte {at} inflates to 10 bytes, less than its declared size of 11 bytes")],
    ));

    for (k, c) in cases.iter().chain([&bomb_case]).enumerate() {
        let path = dir.join(format!("case{k}.mcap"));
        std::fs::write(&path, &c.bytes).unwrap();
        let started = Instant::now();
        let errors = [
            mcap_io::read_summary(&path).unwrap_err(),
            mcap_io::read_joint_states(&path).unwrap_err(),
            mcap_io::read_urdf(&path).unwrap_err(),
            mcap_io::inspect_file(&path).unwrap_err(),
            mcap_io::inspect_bytes(&c.bytes, &path).unwrap_err(),
        ];
        let elapsed = started.elapsed();
        for e in &errors {
            let m = e.to_string();
            assert!(matches!(e, McapError::Malformed { .. }), "{}: {m}", c.name);
            assert!(m.starts_with(&format!("{} ", path.display())), "{}: {m}", c.name);
            assert!(!m.contains('\n'), "{}: {m}", c.name);
            for w in &c.words {
                assert!(m.contains(w.as_str()), "{}: {m:?} lacks {w:?}", c.name);
            }
            assert_eq!(m, errors[0].to_string(), "{}: every reader says the same", c.name);
        }
        assert!(elapsed < Duration::from_secs(2), "{}: {elapsed:?}", c.name);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn poe_files_have_every_crc_and_they_are_checked() {
    let dir = tmp_dir("crcs");
    let b = plan_bytes(&dir);
    let v = mcap_io::verify_bytes(&b, Path::new("plan.mcap")).unwrap();
    assert!(v.chunks >= 1 && v.chunk_crcs_checked == v.chunks, "{v:?}");
    assert_eq!((v.attachments, v.attachment_crcs_checked), (1, 1), "{v:?}");
    assert!(v.data_crc_checked && v.summary_crc_checked, "{v:?}");
    assert!(v.inflated_bytes > b.len() as u64, "{v:?}");
    let (summary, states) = mcap_io::inspect_bytes(&b, Path::new("plan.mcap")).unwrap();
    assert_eq!(states.t.len() as u64, summary.samples);

    // A CRC of 0 means "not computed" (MCAP spec): accepted, and counted as not checked.
    let footer = b.len() - 8 - 29;
    let mut zero = b.clone();
    zero[footer + 9 + 16..footer + 9 + 20].fill(0);
    let v = mcap_io::verify_bytes(&zero, Path::new("plan.mcap")).unwrap();
    assert!(!v.summary_crc_checked && v.data_crc_checked, "{v:?}");
    assert!(mcap_io::inspect_bytes(&zero, Path::new("plan.mcap")).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_2_gib_sparse_file_without_the_magic_fails_at_once() {
    let dir = tmp_dir("sparse");
    let path = dir.join("sparse.mcap");
    std::fs::File::create(&path).unwrap().set_len(2 << 30).unwrap();
    let started = Instant::now();
    let e = mcap_io::read_summary(&path).unwrap_err();
    let e2 = mcap_io::inspect_file(&path).unwrap_err();
    let elapsed = started.elapsed();
    assert_eq!(
        e.to_string(),
        format!("{} is not an MCAP file (it does not start with the MCAP magic bytes)", path.display())
    );
    assert_eq!(e.to_string(), e2.to_string());
    assert!(elapsed < Duration::from_millis(200), "{elapsed:?}: the file was read before its magic was checked");
    let _ = std::fs::remove_dir_all(&dir);
}

/// With the summary CRC 0 ("not computed"), nothing vouches for the summary's indexes: an index
/// whose offset + length wraps around must be an error, not a panic in the `mcap` crate (which
/// adds them unchecked and slices the file with the sum).
#[test]
fn an_unprotected_summary_index_that_wraps_is_an_error() {
    let dir = tmp_dir("index");
    let b = plan_bytes(&dir);
    let sum = summary_start(&b);
    let footer = b.len() - 8 - 29;
    for (op, what) in [(0x0D, "a metadata record"), (0x0A, "the attachment")] {
        let mut v = b.clone();
        v[footer + 9 + 16..footer + 9 + 20].fill(0);
        let (at, _) = first(&v, op, sum);
        let offset = le64(&v, at + 9);
        v[at + 17..at + 25].copy_from_slice(&(u64::MAX - offset + 50).to_le_bytes());
        let path = dir.join("wrapped.mcap");
        std::fs::write(&path, &v).unwrap();
        let e =
            if op == 0x0D { mcap_io::read_summary(&path).unwrap_err() } else { mcap_io::read_urdf(&path).unwrap_err() };
        let m = e.to_string();
        assert!(
            m.contains(&format!("is damaged: the summary's index of {what} points at"))
                && m.contains("outside the file"),
            "{m}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A string length of 4 GiB inside a Metadata record (CRCs 0, so nothing else catches it): the
/// `mcap` crate reserved that many bytes before reading them, which aborts under a memory limit.
#[test]
fn a_string_longer_than_its_record_is_an_error_before_mcap_reserves_it() {
    let dir = tmp_dir("string");
    let b = plan_bytes(&dir);
    let footer = b.len() - 8 - 29;
    let sum = summary_start(&b);
    let mut v = b.clone();
    v[footer + 9 + 16..footer + 9 + 20].fill(0);
    v[sum - 4..sum].fill(0);
    assert_eq!(v[sum - 13], 0x0F, "DataEnd just before the summary");
    let (at, _) = first(&v, 0x0C, 0);
    v[at + 9..at + 13].copy_from_slice(&0xffff_fff7u32.to_le_bytes());
    let path = dir.join("long_string.mcap");
    std::fs::write(&path, &v).unwrap();
    let m = mcap_io::inspect_file(&path).unwrap_err().to_string();
    assert!(
        m.ends_with(&format!(
            "is damaged: the Metadata record at byte {at} is malformed: its name field runs past the record's end"
        )),
        "{m}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every input in `fuzz/regressions/mcap_inspect/` (the fuzz target's findings, and the ones
/// found by hand) is an error that names the file, on one line, not a panic.
#[test]
fn the_fuzz_regressions_are_clean_errors() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/mcap_inspect");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let origin = Path::new("regression.mcap");
        let e = mcap_io::inspect_bytes(&bytes, origin).unwrap_err();
        let m = e.to_string();
        assert!(m.starts_with("regression.mcap ") && !m.contains('\n'), "{}: {m}", path.display());
        let _ = mcap_io::read_urdf_bytes(&bytes, origin);
        n += 1;
    }
    assert!(n >= 1, "no regression inputs in {}", dir.display());
}
