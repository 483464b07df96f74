//! Byte surgery on MCAP files for the hostile-MCAP tables of poe-io (`mcap_hostile.rs`) and of
//! the CLI (`cli_corpus_mcap.rs`), which include this file with `#[path]`: the top-level
//! records of a file, bit flips, and a chunk replaced by one of the test's choosing.
#![allow(dead_code)] // each includer uses its own part

/// The little-endian u64 at `at`.
pub fn le64(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

/// Top-level records between the magic bytes: (opcode, offset, body length).
pub fn records(b: &[u8]) -> Vec<(u8, usize, usize)> {
    let mut v = Vec::new();
    let mut p = 8;
    while p + 9 <= b.len() - 8 {
        let n = le64(b, p + 1) as usize;
        v.push((b[p], p, n));
        p += 9 + n;
    }
    v
}

/// The first top-level record with opcode `op` at or after `from`: (offset, body length).
pub fn first(b: &[u8], op: u8, from: usize) -> (usize, usize) {
    match records(b).into_iter().find(|r| r.0 == op && r.1 >= from) {
        Some((_, at, n)) => (at, n),
        None => panic!("no record 0x{op:02x} at or after byte {from}"),
    }
}

/// Where the summary section starts (the Footer's `summary_start`).
pub fn summary_start(b: &[u8]) -> usize {
    le64(b, b.len() - 8 - 20) as usize
}

/// `b` with bit 5 of byte `at` flipped.
pub fn flip(b: &[u8], at: usize) -> Vec<u8> {
    let mut v = b.to_vec();
    v[at] ^= 0x20;
    v
}

/// The file with its first chunk replaced by a zstd chunk of `records_z` declaring `declared`
/// uncompressed bytes and the CRC `crc`; returns the file and the chunk's offset.
pub fn splice_chunk(b: &[u8], records_z: &[u8], declared: u64, crc: u32) -> (Vec<u8>, usize) {
    let (at, n) = first(b, 0x06, 0);
    let mut body = [0u64.to_le_bytes(), 0u64.to_le_bytes(), declared.to_le_bytes()].concat();
    body.extend_from_slice(&crc.to_le_bytes());
    body.extend_from_slice(&4u32.to_le_bytes());
    body.extend_from_slice(b"zstd");
    body.extend_from_slice(&(records_z.len() as u64).to_le_bytes());
    body.extend_from_slice(records_z);
    let mut out = b[..at].to_vec();
    out.push(0x06);
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&body);
    out.extend_from_slice(&b[at + 9 + n..]);
    (out, at)
}
