//! `poe inspect` on hostile files (#14), end to end through the real binary: a table of cases,
//! each run as `inspect FILE` and `inspect FILE --json`. Each case states the exit code, the
//! words on the first line of stderr (which starts with `error: `), that stdout is empty, and
//! that every file in the case's directory is left exactly as it was.

use std::collections::BTreeMap;
use std::fs;
use std::io::{Read, Write};
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const POE: &str = env!("CARGO_BIN_EXE_poe");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("poe-cli-corpus-mcap-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

#[path = "../../../tests/support/mcap_bytes.rs"]
mod mcap_bytes;
use mcap_bytes::{first, flip, le64, splice_chunk};

/// What a directory holds: per entry, its type, size, mtime (not for a FIFO: writing into it
/// moves it), block count and (for regular files up to 64 MiB) its bytes.
type Snapshot = BTreeMap<String, (String, u64, i64, u64, Option<Vec<u8>>)>;

fn snapshot(dir: &Path) -> Snapshot {
    let mut m = BTreeMap::new();
    for e in fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let meta = fs::symlink_metadata(e.path()).unwrap();
        let t = meta.file_type();
        let kind = if t.is_file() {
            "file"
        } else if t.is_dir() {
            "dir"
        } else if t.is_symlink() {
            "symlink"
        } else if t.is_fifo() {
            "fifo"
        } else if t.is_char_device() {
            "char device"
        } else if t.is_block_device() {
            "block device"
        } else {
            "other"
        };
        let bytes = (t.is_file() && meta.len() <= 64 << 20).then(|| fs::read(e.path()).unwrap());
        let mtime = if t.is_fifo() { 0 } else { meta.mtime_nsec() + meta.mtime() * 1_000_000_000 };
        m.insert(
            e.file_name().to_string_lossy().into_owned(),
            (kind.to_string(), meta.len(), mtime, meta.blocks(), bytes),
        );
    }
    m
}

enum Input {
    /// `inspect FILE` with this file written in the case directory.
    File(Vec<u8>),
    /// `inspect -` with these bytes on stdin.
    Stdin(Vec<u8>),
    /// Something that is not a regular file, built by the closure; `None` skips the case.
    Special(fn(&Path) -> Option<PathBuf>),
    /// A FIFO with these bytes written into it by a thread.
    Fifo(Vec<u8>),
}

struct Case {
    name: &'static str,
    input: Input,
    code: i32,
    /// Words on stderr's first line (`{file}` is the path given to inspect).
    words: Vec<String>,
}

fn case(name: &'static str, input: Input, words: &[&str]) -> Case {
    Case { name, input, code: 2, words: words.iter().map(|w| w.to_string()).collect() }
}

fn mknod(dir: &Path, kind: &str, major: &str, minor: &str) -> Option<PathBuf> {
    let root = Command::new("id").arg("-u").output().map(|o| o.stdout == b"0\n").unwrap_or(false);
    if !root {
        println!("note: not root, so no mknod {kind} case (it runs in CI as root)");
        return None;
    }
    let path = dir.join(format!("node_{kind}"));
    let ok = Command::new("mknod").arg(&path).args([kind, major, minor]).status().unwrap().success();
    assert!(ok, "mknod failed");
    Some(path)
}

fn run_case(dir: &Path, c: &Case, json: bool) {
    let cdir = dir.join(format!("{}{}", c.name.replace([' ', '/'], "_"), if json { "_json" } else { "" }));
    fs::create_dir_all(&cdir).unwrap();
    let (arg, stdin, fifo): (PathBuf, Option<&Vec<u8>>, Option<Vec<u8>>) = match &c.input {
        Input::File(b) => {
            let p = cdir.join("input.mcap");
            fs::write(&p, b).unwrap();
            (p, None, None)
        }
        Input::Stdin(b) => (PathBuf::from("-"), Some(b), None),
        Input::Special(make) => match make(&cdir) {
            Some(p) => (p, None, None),
            None => return,
        },
        Input::Fifo(b) => {
            let p = cdir.join("input.fifo");
            assert!(Command::new("mkfifo").arg(&p).status().unwrap().success());
            (p, None, Some(b.clone()))
        }
    };
    let before = snapshot(&cdir);
    let writer = fifo.map(|b| {
        let p = arg.clone();
        std::thread::spawn(move || {
            let mut f = fs::OpenOptions::new().write(true).open(p).unwrap();
            let _ = f.write_all(&b);
        })
    });
    let mut cmd = Command::new(POE);
    cmd.arg("inspect").arg(&arg);
    if json {
        cmd.arg("--json");
    }
    let started = Instant::now();
    let mut child = cmd.stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let mut pipe = child.stdin.take().unwrap();
    if let Some(b) = stdin {
        let _ = pipe.write_all(b);
    }
    drop(pipe);
    let out = child.wait_with_output().unwrap();
    let elapsed = started.elapsed();
    if let Some(w) = writer {
        w.join().unwrap();
    }
    let what = format!("{} (json {json})", c.name);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(c.code), "{what}: {err}");
    assert!(elapsed < Duration::from_secs(10), "{what}: {elapsed:?}");
    if c.code == 0 {
        assert!(err.is_empty() && !out.stdout.is_empty(), "{what}: {err}");
        if json {
            let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            assert_eq!(v["layout"], "poe-mcap/1", "{what}");
        }
    } else {
        assert!(out.stdout.is_empty(), "{what}: stdout {:?}", String::from_utf8_lossy(&out.stdout));
        let line = err.lines().next().unwrap_or("");
        assert!(line.starts_with("error: "), "{what}: {err}");
        let file = arg.display().to_string();
        for w in &c.words {
            let w = w.replace("{file}", &file);
            assert!(line.contains(&w), "{what}: first line {line:?} lacks {w:?}");
        }
        assert!(line.contains(&file), "{what}: {line:?} does not name {file}");
    }
    assert_eq!(snapshot(&cdir), before, "{what}: inspect changed the files of its directory");
}

#[test]
fn inspect_of_hostile_files_exits_2_with_a_first_line_that_says_what_and_where() {
    let dir = scratch("table");
    let valid = dir.join("valid.mcap");
    let out = Command::new(POE).args(["plan", "--dt", "0.5", "-q", "-o"]).arg(&valid).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let b = fs::read(&valid).unwrap();
    let len = b.len();
    let (chunk, chunk_len) = first(&b, 0x06, 0);
    let sum = le64(&b, len - 8 - 20) as usize;
    let (channel, _) = first(&b, 0x04, sum);
    let (schema, schema_len) = first(&b, 0x03, sum);
    let (attachment, _) = first(&b, 0x09, 0);
    let footer = len - 8 - 29;
    let mut bomb = Vec::new();
    zstd::stream::copy_encode(std::io::repeat(0).take(64 << 20), &mut bomb, 3).unwrap();
    let (bombed, bomb_at) = splice_chunk(&b, &bomb, 1024, 1);
    let (absurd, absurd_at) = splice_chunk(&b, &zstd::encode_all(&b"0123"[..], 3).unwrap(), u64::MAX, 1);
    // Summary CRC 0 ("not computed") and a MetadataIndex whose offset + length wraps around: mcap
    // 0.26 panicked on it (exit 101) before poe checked indexes itself.
    let mut wrapped = b.clone();
    wrapped[footer + 9 + 16..footer + 9 + 20].fill(0);
    let (index, _) = first(&b, 0x0D, sum);
    let offset = le64(&b, index + 9);
    wrapped[index + 17..index + 25].copy_from_slice(&(u64::MAX - offset + 50).to_le_bytes());
    // Both CRCs 0 and a Metadata name declaring 4 GiB: mcap 0.26 reserved that before reading
    // it (an abort under a memory limit) until poe checked every field against its record.
    let mut long_string = b.clone();
    long_string[footer + 9 + 16..footer + 9 + 20].fill(0);
    long_string[sum - 4..sum].fill(0);
    let (meta_at, _) = first(&b, 0x0C, 0);
    long_string[meta_at + 9..meta_at + 13].copy_from_slice(&0xffff_fff7u32.to_le_bytes());
    let trunc = |n: usize| format!("is truncated: it ends at byte {n}");
    let file = |v: &[u8]| Input::File(v.to_vec());

    let mut cases = vec![
        Case { name: "valid", input: file(&b), code: 0, words: vec![] },
        case("empty", file(b""), &["{file} is empty (0 bytes), not an MCAP file"]),
        case("one byte", file(&b[..1]), &["{file} is truncated: it ends at byte 1, inside the MCAP magic bytes"]),
        case("seven bytes", file(&b[..7]), &["{file} is truncated: it ends at byte 7, inside the MCAP magic bytes"]),
        case(
            "wrong magic",
            file(b"\x89MCAP9\r\n0123456789"),
            &["{file} is not an MCAP file (it does not start with the MCAP magic bytes)"],
        ),
        case("a CSV file", file(b"t,q1\n0,0\n"), &["is not an MCAP file"]),
        case("magic only", file(&b[..8]), &["after the magic bytes, before its DataEnd record"]),
        case("truncated in the header", file(&b[..20]), &[&trunc(20), "inside a Header record (at byte 8)"]),
        case(
            "truncated in the first chunk",
            file(&b[..chunk + 64]),
            &[&trunc(chunk + 64), &format!("inside a Chunk record (at byte {chunk}) that declares {chunk_len} bytes")],
        ),
        case("truncated in the summary", file(&b[..sum + 30]), &[&trunc(sum + 30)]),
        case("truncated in the footer", file(&b[..footer + 12]), &[&trunc(footer + 12), "inside a Footer record"]),
        case("one byte short", file(&b[..len - 1]), &[&trunc(len - 1), "inside its closing magic bytes"]),
        case(
            "renamed topic",
            file(&flip(&b, channel + 9 + 8 + 1)),
            &["is damaged: the summary section's CRC does not match (stored 0x", ", computed 0x"],
        ),
        case(
            "flipped schema bytes",
            file(&flip(&b, schema + 9 + schema_len - 2)),
            &["the summary section's CRC does not match"],
        ),
        case(
            "flipped chunk byte",
            file(&flip(&b, chunk + 9 + chunk_len / 2)),
            &[&format!("is damaged: the chunk at byte {chunk} ")],
        ),
        case("flipped footer byte", file(&flip(&b, footer + 9 + 17)), &["the summary section's CRC does not match"]),
        case(
            "flipped attachment",
            file(&flip(&b, attachment + 300)),
            &[&format!("the attachment \"robot.urdf\" at byte {attachment} does not match its CRC")],
        ),
        case(
            "zstd bomb",
            file(&bombed),
            &[&format!("the chunk at byte {bomb_at} inflates past its declared size of 1024 bytes")],
        ),
        case(
            "absurd chunk size",
            file(&absurd),
            &[&format!(
                "the chunk at byte {absurd_at} declares an uncompressed size of {} bytes, more than the",
                u64::MAX
            )],
        ),
        case("trailing bytes", file(&[&b[..], b"\n"].concat()), &["goes on for 1 bytes after its closing magic bytes"]),
        case(
            "wrapping summary index",
            file(&wrapped),
            &["is damaged: the summary's index of a metadata record points at", "outside the file"],
        ),
        case(
            "4 GiB string length, CRCs 0",
            file(&long_string),
            &[&format!(
                "is damaged: the Metadata record at byte {meta_at} is malformed: its name field runs past the record's end"
            )],
        ),
        case("missing file", Input::Special(|d| Some(d.join("absent.mcap"))), &["cannot read {file}: No such file"]),
        case(
            "a directory",
            Input::Special(|d| Some(d.to_path_buf())),
            &["cannot read {file}: is a directory, not a file"],
        ),
        case(
            "2 GiB sparse file",
            Input::Special(|d| {
                let p = d.join("sparse.mcap");
                fs::File::create(&p).unwrap().set_len(2 << 30).unwrap();
                Some(p)
            }),
            &["{file} is not an MCAP file (it does not start with the MCAP magic bytes)"],
        ),
        case(
            "symlink to a truncated file",
            Input::Special(|d| {
                fs::write(d.join("short.mcap"), b"\x89MCAP0\r\n\x01").unwrap();
                let p = d.join("link.mcap");
                std::os::unix::fs::symlink("short.mcap", &p).unwrap();
                Some(p)
            }),
            &["{file} is truncated: it ends at byte 9, inside the opcode and length of the record at byte 8"],
        ),
        case(
            "char device (null)",
            Input::Special(|d| mknod(d, "c", "1", "3")),
            &["cannot read {file}: is a device or socket, not a file"],
        ),
        case("char device (zero)", Input::Special(|d| mknod(d, "c", "1", "5")), &["is a device or socket"]),
        case("block device", Input::Special(|d| mknod(d, "b", "7", "0")), &["is a device or socket"]),
        case("FIFO with a truncated file", Input::Fifo(b[..len / 2].to_vec()), &[&trunc(len / 2)]),
        case("FIFO with nothing", Input::Fifo(Vec::new()), &["is empty (0 bytes)"]),
        case(
            "stdin truncated",
            Input::Stdin(b[..chunk + 64].to_vec()),
            &["- is truncated", &format!("inside a Chunk record (at byte {chunk}) that declares {chunk_len} bytes")],
        ),
        case("stdin empty", Input::Stdin(Vec::new()), &["- is empty (0 bytes), not an MCAP file"]),
    ];
    cases.push(Case { name: "valid on stdin", input: Input::Stdin(b.clone()), code: 0, words: vec![] });
    assert!(cases.len() >= 25);
    for c in &cases {
        for json in [false, true] {
            run_case(&dir, c, json);
        }
    }
    println!("corpus mcap: {} cases passed, each as text and --json", cases.len());
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_2_gib_sparse_file_fails_in_milliseconds() {
    let dir = scratch("sparse");
    let p = dir.join("sparse.mcap");
    fs::File::create(&p).unwrap().set_len(2 << 30).unwrap();
    let started = Instant::now();
    let out = Command::new(POE).arg("inspect").arg(&p).output().unwrap();
    let elapsed = started.elapsed();
    assert_eq!(out.status.code(), Some(2));
    assert!(elapsed < Duration::from_millis(500), "{elapsed:?}: the file was read before its magic was checked");
    assert_eq!(fs::metadata(&p).unwrap().blocks(), 0, "still sparse");
    let _ = fs::remove_dir_all(&dir);
}
