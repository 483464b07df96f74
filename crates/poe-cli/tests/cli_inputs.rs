//! Bounded inputs (#14): a device, a directory or a deeply nested URDF given as an input ends at
//! once with exit 2 and one `error:` line naming it; `-` reads the path file or the URDF from
//! standard input.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

mod common;
const BEZIER: &str = include_str!("../../../assets/paths/bezier_demo.toml");
const SAWYER_URDF: &str = include_str!("../../../assets/sawyer.urdf");

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("poe-inputs-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

fn poe(dir: &Path, args: &[&str], stdin: Option<&str>) -> Output {
    common::poe_in(dir, args, stdin)
}

#[test]
fn devices_directories_and_deep_xml_end_at_once_with_one_line() {
    let d = scratch("bad");
    // An endless device, made here (CI runs as root; never touch the real /dev).
    assert!(Command::new("mknod").arg(d.join("zero")).args(["c", "1", "5"]).status().unwrap().success());
    fs::create_dir(d.join("dir")).unwrap();
    let deep = format!("<robot name=\"x\">{}{}</robot>", "<a>".repeat(12_500), "</a>".repeat(12_500));
    fs::write(d.join("deep.urdf"), deep).unwrap();
    let cases: [(&[&str], &str); 7] = [
        (&["model", "--urdf", "zero"], "is a device"),
        (&["plan", "--path", "zero"], "is a device"),
        (&["plan", "--to", "0.6,0.3,0.6", "--obstacles", "zero"], "is a device"),
        (&["inspect", "zero"], "is a device"),
        (&["plan", "--path", "dir"], "is a directory"),
        (&["model", "--urdf", "dir"], "is a directory"),
        (&["model", "--urdf", "deep.urdf"], "nested deeper than 256"),
    ];
    for (args, words) in cases {
        let started = Instant::now();
        let out = poe(&d, args, None);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with("error: ") && stderr.contains(words), "{args:?}: {stderr}");
        assert!(started.elapsed() < Duration::from_secs(10), "{args:?} took {:?}", started.elapsed());
    }
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_dash_reads_the_input_from_stdin() {
    let d = scratch("stdin");
    let out = poe(&d, &["plan", "--path", "-", "--json"], Some(BEZIER));
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["samples"], 1001);
    let out = poe(&d, &["model", "--urdf", "-", "--json"], Some(SAWYER_URDF));
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["dof"], 7);
    fs::remove_dir_all(&d).unwrap();
}
