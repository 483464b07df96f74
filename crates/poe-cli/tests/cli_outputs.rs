//! Output files as robust tools write them (#14): a failure anywhere leaves every pre-existing
//! file byte-identical, no input is overwritten by an output, a device or FIFO is written through
//! and a symlink followed, an overwritten file keeps its mode, and a signal or a killed run
//! leaves no temporary file behind. Each case runs the real binary in a scratch directory and
//! checks the exit code, the first stderr line and every file afterwards.

use std::fs;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const POE: &str = env!("CARGO_BIN_EXE_poe");
const BEZIER: &str = include_str!("../../../assets/paths/bezier_demo.toml");
const SPHERES: &str = include_str!("../../../assets/scenarios/thesis_spheres.toml");
const SAWYER_URDF: &str = include_str!("../../../assets/sawyer.urdf");

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("poe-outputs-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    fs::write(d.join("path.toml"), BEZIER).unwrap();
    fs::write(d.join("obstacles.toml"), SPHERES).unwrap();
    fs::write(d.join("robot.urdf"), SAWYER_URDF).unwrap();
    d
}

fn poe(dir: &Path, args: &[&str]) -> Output {
    Command::new(POE).args(args).current_dir(dir).output().expect("cannot start poe")
}

/// Every file in `dir` (name, bytes), sorted.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), fs::read(e.path()).unwrap()))
        .collect();
    v.sort();
    v
}

fn no_temp_files(dir: &Path) {
    for e in fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with(".poe-") && !name.contains(".tmp-"), "temporary file left: {name}");
    }
}

/// Exit 2, nothing on stdout, a first stderr line `error: …` containing `words`, and the
/// directory exactly as before.
fn refused(dir: &Path, args: &[&str], words: &str) {
    let before = snapshot(dir);
    let out = poe(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let first = stderr.lines().next().unwrap_or("");
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "{args:?}: stdout not empty");
    assert!(first.starts_with("error: ") && first.contains(words), "{args:?}: first line {first:?}");
    assert_eq!(snapshot(dir), before, "{args:?}: a file changed");
    no_temp_files(dir);
}

#[test]
fn a_failing_later_output_keeps_the_earlier_one() {
    let d = scratch("later");
    fs::write(d.join("a.mcap"), "OLD").unwrap();
    for bad in [["--csv", "x.csv/"], ["--report", "x.svg/"]] {
        refused(&d, &["plan", "--path", "path.toml", "-o", "a.mcap", bad[0], bad[1]], "names a directory");
    }
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn no_output_may_overwrite_an_input() {
    let d = scratch("inputs");
    refused(&d, &["plan", "--path", "path.toml", "-o", "path.toml"], "is the --path file");
    refused(
        &d,
        &["plan", "--path", "path.toml", "--obstacles", "obstacles.toml", "--csv", "obstacles.toml"],
        "is the --obstacles file",
    );
    refused(
        &d,
        &["plan", "--urdf", "robot.urdf", "--to", "0.6,0.3,0.6", "--report", "./robot.urdf"],
        "is the --urdf file",
    );
    // Another name for the same file (a hard link, a symlink) is the same input.
    fs::hard_link(d.join("path.toml"), d.join("alias.csv")).unwrap();
    std::os::unix::fs::symlink("path.toml", d.join("link.mcap")).unwrap();
    refused(&d, &["plan", "--path", "path.toml", "--csv", "alias.csv"], "is the --path file");
    refused(&d, &["plan", "--path", "path.toml", "-o", "link.mcap"], "is the --path file");
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn devices_and_fifos_are_written_through_and_symlinks_followed() {
    let d = scratch("special");
    // A character device like /dev/null, made here (CI runs as root; never touch the real /dev).
    let made = Command::new("mknod").arg(d.join("null")).args(["c", "1", "3"]).status().unwrap();
    assert!(made.success(), "mknod needs root");
    // A FIFO with a reader.
    assert!(Command::new("mkfifo").arg(d.join("pipe")).status().unwrap().success());
    let fifo = d.join("pipe");
    let reader = std::thread::spawn(move || fs::read(fifo).unwrap());
    // A symlink to an existing file of mode 0640.
    fs::write(d.join("real.csv"), "OLD").unwrap();
    fs::set_permissions(d.join("real.csv"), fs::Permissions::from_mode(0o640)).unwrap();
    std::os::unix::fs::symlink("real.csv", d.join("link.csv")).unwrap();
    let out = poe(&d, &["plan", "--path", "path.toml", "-o", "null", "--report", "pipe", "--csv", "link.csv"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let svg = reader.join().unwrap();
    assert!(svg.starts_with(b"<svg"), "the report went through the FIFO");
    let meta = |p: &str| fs::symlink_metadata(d.join(p)).unwrap();
    assert!(meta("null").file_type().is_char_device(), "the device is still a device");
    assert!(meta("pipe").file_type().is_fifo(), "the FIFO is still a FIFO");
    assert!(meta("link.csv").file_type().is_symlink(), "the link is still a link");
    assert!(fs::read_to_string(d.join("real.csv")).unwrap().starts_with("t,q1"), "its target was written");
    assert_eq!(meta("real.csv").permissions().mode() & 0o777, 0o640, "the mode is kept");
    no_temp_files(&d);
    fs::remove_dir_all(&d).unwrap();
}

/// Runs `poe plan … -o keep.mcap` held with its outputs staged, sends `signal` once the
/// temporary file exists, and checks the exit code and that nothing was left or replaced.
fn signalled(signal: &str, code: i32) {
    let d = scratch(&format!("signal-{signal}"));
    fs::write(d.join("keep.mcap"), "OLD").unwrap();
    let mut child = Command::new(POE)
        .args(["plan", "--path", "path.toml", "-o", "keep.mcap", "--csv", "keep.csv", "-q"])
        .current_dir(&d)
        .env("POE_TEST_HOLD_STAGED_MS", "20000")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let staged = || {
        fs::read_dir(&d)
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with(".poe-tmp-"))
            .count()
    };
    while staged() < 2 {
        assert!(started.elapsed() < Duration::from_secs(60), "the outputs were never staged");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().unwrap().success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(code), "{signal}");
    no_temp_files(&d);
    assert_eq!(fs::read_to_string(d.join("keep.mcap")).unwrap(), "OLD");
    assert!(!d.join("keep.csv").exists());
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn sigint_sigterm_and_sighup_remove_the_staged_files() {
    signalled("INT", 130);
    signalled("TERM", 143);
    signalled("HUP", 129);
}

#[test]
fn the_temp_files_of_a_killed_run_are_removed_by_the_next() {
    let d = scratch("stale");
    // A process that has exited: its pid names no running process.
    let mut gone = Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    let stale = d.join(format!(".poe-tmp-{pid}-out.mcap"));
    fs::write(&stale, "half a file").unwrap();
    let out = poe(&d, &["plan", "--path", "path.toml", "-o", "out.mcap"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!stale.exists(), "the stale temporary file is still there");
    assert!(d.join("out.mcap").exists());
    no_temp_files(&d);
    fs::remove_dir_all(&d).unwrap();
}
