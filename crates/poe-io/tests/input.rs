//! poe_io::input: size caps on files and streams, devices and directories refused, the XML
//! nesting check that protects the recursive URDF parser.

use poe_io::input::{MAX_XML_DEPTH, check_xml_depth, read_bounded, read_text};
use std::fs;
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("poe-input-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn files_are_read_within_their_cap_and_refused_beyond_it() {
    let d = scratch("cap");
    let f = d.join("a.toml");
    fs::write(&f, "x".repeat(100)).unwrap();
    assert_eq!(read_bounded(&f, 100).unwrap().len(), 100);
    let e = read_bounded(&f, 99).unwrap_err();
    assert!(e.contains("100 bytes") && e.contains("limit of 99 bytes"), "{e}");
    assert!(read_bounded(&d, 100).unwrap_err().contains("is a directory"));
    assert!(read_bounded(&d.join("missing"), 100).unwrap_err().contains("No such file"));
    fs::write(&f, [0xff, 0xfe]).unwrap();
    assert!(read_text(&f).unwrap_err().contains("not UTF-8"));
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_endless_stream_stops_at_the_cap() {
    let d = scratch("stream");
    // A character device that never ends (like /dev/zero) is refused without reading it...
    let zero = d.join("zero");
    assert!(std::process::Command::new("mknod").arg(&zero).args(["c", "1", "5"]).status().unwrap().success());
    assert!(read_bounded(&zero, 1 << 20).unwrap_err().contains("device"));
    // ...and a FIFO fed without end is read up to the cap and then refused.
    let fifo = d.join("fifo");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            use std::io::Write;
            let mut f = fs::OpenOptions::new().write(true).open(fifo).unwrap();
            let block = [b'x'; 4096];
            while f.write_all(&block).is_ok() {}
        })
    };
    let e = read_bounded(&fifo, 1 << 16).unwrap_err();
    assert!(e.contains("more than the limit of 65536 bytes"), "{e}");
    // The reader has closed the FIFO: the writer's next write fails (EPIPE) and it stops.
    writer.join().unwrap();
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn xml_nesting_is_checked_before_parsing() {
    let ok = "<?xml version=\"1.0\"?><!-- <a><a><a> --><robot name=\"r\"><link name=\"a\"/><![CDATA[<x><y>]]></robot>";
    check_xml_depth(ok).unwrap();
    let deep = |n: usize| format!("<robot>{}{}</robot>", "<a>".repeat(n), "</a>".repeat(n));
    check_xml_depth(&deep(MAX_XML_DEPTH - 1)).unwrap();
    let e = check_xml_depth(&deep(MAX_XML_DEPTH)).unwrap_err();
    assert!(e.contains("deeper than 256") && e.contains("line 1"), "{e}");
    // Self-closing elements do not nest.
    check_xml_depth(&format!("<robot>{}</robot>", "<a/>".repeat(10_000))).unwrap();
    // The URDF loader refuses the deep document instead of overflowing its stack.
    let e = poe_io::urdf::load_str(&deep(12_500), None, None).unwrap_err().to_string();
    assert!(e.contains("nested deeper"), "{e}");
}
