//! `poe view FILE.mcap -o FILE.html` and `poe plan --html` (issue #19) through the real binary:
//! the page is self-contained (three.js inlined, no URL to fetch), holds the plan file's samples,
//! link shapes, obstacles and clearance, `--html` gives the page `poe view` makes of the -o file,
//! and bad input is named with exit code 2 and leaves no file. The page itself runs in a real
//! browser in tests/browser (./test.sh).

mod common;

use common::poe_in;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

const BEZIER_DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("poe-view-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

fn poe(dir: &Path, args: &[&str]) -> Output {
    poe_in(dir, args, None)
}

fn ok(out: &Output) {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The POE_DATA object of a page.
fn page_data(html: &str) -> Value {
    let start = html.find("const POE_DATA = ").expect("POE_DATA") + "const POE_DATA = ".len();
    let end = start + html[start..].find(";\n").unwrap();
    serde_json::from_str(&html[start..end].replace("<\\/", "</")).unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    v.sort();
    v
}

#[test]
fn the_page_of_the_default_plan_holds_its_arm_obstacles_and_clearance() {
    let dir = scratch("default");
    ok(&poe(&dir, &["plan", "-o", "plan.mcap", "--html", "direct.html"]));
    let out = poe(&dir, &["view", "plan.mcap", "-o", "plan.html", "--json"]);
    ok(&out);
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    let html = fs::read_to_string(dir.join("plan.html")).unwrap();
    assert_eq!(doc["html_bytes"].as_u64().unwrap() as usize, html.len());
    assert_eq!((doc["samples"].as_u64(), doc["frames"].as_u64()), (Some(101), Some(101)));
    // Self-contained: three.js and its orbit controls inlined, nothing fetched.
    assert!(html.contains("var REVISION=\"111\""), "three.js r111 inlined");
    assert!(html.contains("OrbitControls"));
    // (three.js cites papers by URL in its shader comments; nothing is loaded from one.)
    for needle in ["<script src", "<link ", "src=\"http", "href=\"http", "url(http", "@import"] {
        assert!(!html.contains(needle), "the page refers to {needle}");
    }
    let d = page_data(&html);
    assert_eq!(d["format"], "poe-view/1");
    assert_eq!(d["joint_names"].as_array().unwrap().len(), 7);
    assert_eq!(d["obstacles"].as_array().unwrap().len(), 3);
    assert_eq!(d["clearance"].as_array().unwrap().len(), 101);
    assert_eq!(d["margin_m"], 0.02);
    let shapes = d["shapes"].as_array().unwrap().len() + d["base_shapes"].as_array().unwrap().len();
    assert!(shapes >= 13, "{shapes} link shapes");
    let frames = d["frames"].as_array().unwrap();
    for s in d["shapes"].as_array().unwrap() {
        assert!((s["frame"].as_i64().unwrap() as usize) < frames.len());
    }
    // Every pose row has one pose per frame.
    assert!(d["poses"].as_array().unwrap().iter().all(|p| p.as_array().unwrap().len() == frames.len()));
    // --html is the page `poe view` makes of the -o file, but for the file name in the title.
    let direct = page_data(&fs::read_to_string(dir.join("direct.html")).unwrap());
    let strip = |mut v: Value| {
        v.as_object_mut().unwrap().remove("title");
        v
    };
    assert_eq!(strip(direct), strip(d));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn plan_html_json_reports_the_page() {
    let dir = scratch("json");
    let out = poe(&dir, &["plan", "--path", BEZIER_DEMO, "--html", "p.html", "--json"]);
    ok(&out);
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    let size = fs::metadata(dir.join("p.html")).unwrap().len();
    assert_eq!(doc["outputs"]["html"], "p.html");
    assert_eq!(doc["outputs"]["html_bytes"].as_u64(), Some(size));
    // 1001 samples, shown at the cap of 600 frames.
    let d = page_data(&fs::read_to_string(dir.join("p.html")).unwrap());
    assert_eq!((d["samples"].as_u64(), d["t"].as_array().unwrap().len()), (Some(1001), 600));
    assert_eq!(d["clearance"], Value::Null);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_named_and_writes_nothing() {
    let dir = scratch("bad");
    fs::write(dir.join("junk.mcap"), b"not an mcap file").unwrap();
    let out = poe(&dir, &["view", "junk.mcap", "-o", "a.html"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("junk.mcap") && stderr(&out).contains("not an MCAP file"), "{}", stderr(&out));
    let out = poe(&dir, &["view", "missing.mcap", "-o", "a.html"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("missing.mcap"), "{}", stderr(&out));
    ok(&poe(&dir, &["plan", "--path", BEZIER_DEMO, "-o", "p.mcap"]));
    let before = fs::read(dir.join("p.mcap")).unwrap();
    let out = poe(&dir, &["view", "p.mcap", "-o", "p.mcap"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("would destroy the input"), "{}", stderr(&out));
    assert_eq!(fs::read(dir.join("p.mcap")).unwrap(), before);
    let out = poe(&dir, &["view", "p.mcap", "-o", "no/such/dir/a.html"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let out = poe(&dir, &["plan", "--path", BEZIER_DEMO, "--html", "nodir/x.html"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--html nodir/x.html"), "{}", stderr(&out));
    assert_eq!(names(&dir), ["junk.mcap", "p.mcap"]);
    let _ = fs::remove_dir_all(&dir);
}
