//! Shared by the CLI test files that include it (`mod common;`): running the built binary.
#![allow(dead_code)] // each test file uses its own part

use std::ffi::OsStr;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// The `poe` binary cargo built for these tests.
pub const POE: &str = env!("CARGO_BIN_EXE_poe");

/// Runs `poe args` in `dir` with `stdin` as its standard input (none: /dev/null) and waits.
/// The binary may refuse the input before reading it all: a broken pipe is not an error here.
pub fn poe_in<S: AsRef<OsStr>>(dir: &Path, args: &[S], stdin: Option<&str>) -> Output {
    let mut child = Command::new(POE)
        .args(args)
        .current_dir(dir)
        .stdin(if stdin.is_some() { Stdio::piped() } else { Stdio::null() })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot start the poe binary");
    if let Some(text) = stdin {
        let _ = child.stdin.take().unwrap().write_all(text.as_bytes());
    }
    child.wait_with_output().unwrap()
}
