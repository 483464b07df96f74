//! The MCAP plan file (`poe inspect FILE`): `poe_io::mcap::inspect_bytes` (integrity check, then
//! the summary and the decoded `/joint_states`) and `poe_io::mcap::read_urdf_bytes`.
//!
//! Oracle: no panic (overflow checks and debug assertions are on), no allocation past
//! libFuzzer's RSS limit (a chunk inflates into at most its declared, bounded size), and either
//! a clean one-line error that names the file, or a file that verifies, whose inflated bytes
//! obey the ratio rule, and that has one `/joint_states` message per sample.
//!
//! Each input is also read with its summary and data-section CRCs set to 0 ("not computed",
//! which the spec allows), so that mutations of the summary and of the records outside chunks
//! reach the decoding behind the integrity check instead of stopping at a CRC mismatch.
#![no_main]

use libfuzzer_sys::fuzz_target;
use poe_io::mcap::{CHUNK_SLACK_BYTES, MAX_INFLATION_RATIO};
use std::path::Path;

fn check_error(e: &poe_io::mcap::McapError) {
    let m = e.to_string();
    assert!(
        m.starts_with("fuzz.mcap ") || m.starts_with("cannot read fuzz.mcap"),
        "the message does not name the file: {m}"
    );
    assert!(!m.contains('\n') && !m.contains('\r'), "the message is more than one line: {m:?}");
}

/// `data` with the Footer's `summary_crc` and, if the Footer's `summary_start` points just past
/// a DataEnd record, its `data_section_crc` set to 0; `None` if there is no room for a Footer.
fn without_crcs(data: &[u8]) -> Option<Vec<u8>> {
    let len = data.len();
    if len < 8 + 9 + 29 + 8 {
        return None;
    }
    let mut v = data.to_vec();
    v[len - 12..len - 8].fill(0);
    let start = u64::from_le_bytes(v[len - 28..len - 20].try_into().ok()?);
    if let Ok(s) = usize::try_from(start)
        && (8 + 13..=len).contains(&s)
        && v[s - 13] == 0x0F
    {
        v[s - 4..s].fill(0);
    }
    Some(v)
}

fn check(data: &[u8]) {
    let origin = Path::new("fuzz.mcap");
    match poe_io::mcap::inspect_bytes(data, origin) {
        Err(e) => check_error(&e),
        Ok((summary, states)) => {
            let integrity =
                poe_io::mcap::verify_bytes(data, origin).expect("inspect accepted a file that does not verify");
            let bound = MAX_INFLATION_RATIO * data.len() as u64 + CHUNK_SLACK_BYTES * integrity.chunks as u64;
            assert!(
                integrity.inflated_bytes <= bound,
                "{} bytes inflated from {}",
                integrity.inflated_bytes,
                data.len()
            );
            assert_eq!(states.t.len() as u64, summary.samples);
            assert_eq!(summary.file_bytes, data.len() as u64);
        }
    }
    if let Err(e) = poe_io::mcap::read_urdf_bytes(data, origin) {
        check_error(&e);
    }
}

fuzz_target!(|data: &[u8]| {
    check(data);
    if let Some(v) = without_crcs(data) {
        check(&v);
    }
});
