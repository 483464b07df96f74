//! Bounded reading of input files (#14): every file poe reads (URDF, path and obstacle TOML,
//! MCAP) goes through [`read_bounded`], so `--urdf /dev/zero` or a 2 GiB file ends at once with
//! an error instead of filling the memory.
//!
//! - Regular files are read if their size is within the cap (checked before reading); pipes and
//!   FIFOs (`--urdf <(xacro …)`) and `-` (standard input) are read up to the cap, and a longer
//!   stream is an error naming the cap.
//! - Directories, devices and sockets are refused with a message saying what they are.
//! - XML is checked for its nesting depth before it is parsed ([`check_xml_depth`]), so a
//!   deeply nested document is an error, not a stack overflow.

use std::fs;
use std::io::{self, Read};
use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// Largest URDF or TOML file read [bytes] (64 MiB: a URDF of a few hundred links is ~1 MB).
pub const MAX_TEXT_BYTES: u64 = 64 << 20;
/// Largest MCAP file read [bytes] (4 GiB: a 10⁶-sample 7-joint plan is ~1 GB).
pub const MAX_MCAP_BYTES: u64 = 4 << 30;
/// The caps in force: [`MAX_TEXT_BYTES`] and [`MAX_MCAP_BYTES`] unless raised (or lowered) for
/// the whole process by [`set_input_cap`] (the CLI's `--max-input-mib`, the wheel's
/// `poe_py.set_max_input_mib`).
static TEXT_CAP: AtomicU64 = AtomicU64::new(MAX_TEXT_BYTES);
static MCAP_CAP: AtomicU64 = AtomicU64::new(MAX_MCAP_BYTES);

/// Sets the cap of every input file read from now on, text and MCAP alike, to `bytes` (> 0).
pub fn set_input_cap(bytes: u64) {
    let bytes = bytes.max(1);
    TEXT_CAP.store(bytes, Ordering::Relaxed);
    MCAP_CAP.store(bytes, Ordering::Relaxed);
}

/// The cap of URDF and TOML files in force [bytes].
pub fn text_cap() -> u64 {
    TEXT_CAP.load(Ordering::Relaxed)
}

/// The cap of MCAP files in force [bytes].
pub fn mcap_cap() -> u64 {
    MCAP_CAP.load(Ordering::Relaxed)
}

/// Deepest XML element nesting accepted (a URDF nests 4–6 levels).
pub const MAX_XML_DEPTH: usize = 256;

/// The bytes of `path` (`-` is standard input), at most `cap` of them.
///
/// # Errors
/// The file cannot be opened or read, is a directory, device or socket, or is longer than
/// `cap` (the message says which, with the size and the cap).
pub fn read_bounded(path: &Path, cap: u64) -> Result<Vec<u8>, String> {
    let too_long =
        |size: &str| format!("is {size} bytes, more than the limit of {cap} bytes (raise it with --max-input-mib)");
    if path.as_os_str() == "-" {
        return read_stream(io::stdin().lock(), cap).map_err(|e| e.unwrap_or_else(|| too_long("more than")));
    }
    let meta = fs::metadata(path).map_err(|e| e.to_string())?;
    let kind = meta.file_type();
    if kind.is_dir() {
        return Err("is a directory, not a file".to_string());
    }
    if kind.is_char_device() || kind.is_block_device() || kind.is_socket() {
        return Err("is a device or socket, not a file".to_string());
    }
    if kind.is_file() && meta.len() > cap {
        return Err(too_long(&meta.len().to_string()));
    }
    let file = fs::File::open(path).map_err(|e| e.to_string())?;
    read_stream(file, cap).map_err(|e| e.unwrap_or_else(|| too_long("more than")))
}

/// The first `n` bytes of `path` (fewer if it is shorter) and its size, when `path` is a regular
/// file; `None` for `-` and anything else, which [`read_bounded`] then reads or refuses. For a
/// format check (magic bytes) that must fail before a large file is read.
///
/// # Errors
/// The file's metadata cannot be read, or it cannot be opened or read.
pub fn peek_regular_file(path: &Path, n: usize) -> Result<Option<(Vec<u8>, u64)>, String> {
    if path.as_os_str() == "-" {
        return Ok(None);
    }
    let meta = fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.file_type().is_file() {
        return Ok(None);
    }
    let mut head = Vec::with_capacity(n);
    fs::File::open(path).and_then(|f| f.take(n as u64).read_to_end(&mut head)).map_err(|e| e.to_string())?;
    Ok(Some((head, meta.len())))
}

/// [`read_bounded`] as UTF-8 text.
///
/// # Errors
/// As [`read_bounded`], or the bytes are not UTF-8.
pub fn read_text(path: &Path) -> Result<String, String> {
    let bytes = read_bounded(path, text_cap())?;
    String::from_utf8(bytes).map_err(|e| format!("is not UTF-8 text (byte {})", e.utf8_error().valid_up_to()))
}

/// Reads at most `cap` bytes; `Err(None)` when there are more.
fn read_stream(r: impl Read, cap: u64) -> Result<Vec<u8>, Option<String>> {
    let mut buf = Vec::new();
    r.take(cap + 1).read_to_end(&mut buf).map_err(|e| Some(e.to_string()))?;
    if buf.len() as u64 > cap { Err(None) } else { Ok(buf) }
}

/// Checks that no element of the XML `text` is nested deeper than [`MAX_XML_DEPTH`], by a scan
/// of its tags without recursion (quote-aware; comments, CDATA, processing instructions and
/// declarations skipped): the scan the URDF reader runs before it parses.
///
/// # Errors
/// The depth and the line where it was exceeded.
pub fn check_xml_depth(text: &str) -> Result<(), String> {
    crate::urdf::xml::outline(text).map(|_| ())
}
