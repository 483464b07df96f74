//! The integrity check every reader runs before it decodes anything (#14): [`verify_bytes`]
//! walks the whole file record by record (MCAP spec, "Records": opcode u8, length u64 LE, body)
//! and fails on the first thing that is wrong, with a message that names the file, the byte
//! offset of the record and the reason.
//!
//! What is checked, in file order:
//!
//! - the file starts with the magic bytes `\x89MCAP0\r\n` ("Magic") and its first record is the
//!   Header; for a regular file the first 8 bytes are checked before the rest is read
//!   ([`read_file`]), so a 2 GiB file of zeros fails at once;
//! - every record's declared length fits in the file (else: truncated, with the offset where the
//!   file ends and the record it ends in), its opcode is a spec one or private (0x80–0xff), and
//!   the length-prefixed fields of every record the `mcap` crate decodes (strings, maps, byte
//!   arrays; [`layout`]) fit inside it, so no declared length reaches an allocation;
//! - every Chunk ("Chunk"): its compression is `zstd` or `""`; its declared `uncompressed_size`
//!   is plausible, at most [`MAX_INFLATION_RATIO`] × its compressed bytes + [`CHUNK_SLACK_BYTES`]
//!   and at most [`crate::input::MAX_MCAP_BYTES`], and all chunks together at most
//!   [`MAX_INFLATED_BYTES`]; it is inflated into a buffer of at most that size (the decoder is
//!   stopped one byte past it, so a zstd bomb costs its declared size, not its real one) and must
//!   inflate to exactly that size; its `uncompressed_crc` matches; its records fit in it;
//! - every Attachment ("Attachment"): its `crc` over the preceding fields matches;
//! - the DataEnd record ("Data End"): its `data_section_crc` over bytes 0 up to the DataEnd
//!   record (the leading magic included, as the `mcap` writer computes it) matches;
//! - the Footer ("Footer"): it is 20 bytes, its `summary_start` and `summary_offset_start` point
//!   at the summary and summary-offset sections the walk found, its `summary_crc` over the
//!   summary section start up to and including `summary_offset_start` matches, and the closing
//!   magic follows it and ends the file.
//!
//! **CRC 0.** The spec says a CRC of 0 means "not computed"; such a CRC is accepted and the
//! bytes it would cover are checked by structure only ([`Integrity`] counts what was verified).
//! poe's writer ([`super::write_plan`]) computes all four kinds (the `mcap` writer's defaults,
//! which it does not change), so in a poe file every CRC is checked.

use super::McapError;
use crate::input;
use std::io::Read;
use std::path::Path;

/// The MCAP magic bytes (spec, "Magic").
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// A zstd chunk may declare at most this many uncompressed bytes per compressed byte (plus
/// [`CHUNK_SLACK_BYTES`]). poe's chunks inflate 3–30×; zstd's own limit is ~32 000×, reached only
/// by runs of one byte value.
pub const MAX_INFLATION_RATIO: u64 = 1024;
/// Allowance on top of the ratio rule, for small chunks [bytes].
pub const CHUNK_SLACK_BYTES: u64 = 4096;
/// Largest total of all chunks' uncompressed sizes in one file [bytes] (64 GiB).
pub const MAX_INFLATED_BYTES: u64 = 64 << 30;

/// What [`verify_bytes`] checked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Integrity {
    /// Chunks inflated and walked.
    pub chunks: usize,
    /// Chunks whose `uncompressed_crc` was non-zero and matched.
    pub chunk_crcs_checked: usize,
    /// Attachments.
    pub attachments: usize,
    /// Attachments whose `crc` was non-zero and matched.
    pub attachment_crcs_checked: usize,
    /// The DataEnd record's `data_section_crc` was non-zero and matched.
    pub data_crc_checked: bool,
    /// The Footer's `summary_crc` was non-zero and matched.
    pub summary_crc_checked: bool,
    /// The sum of the chunks' uncompressed sizes [bytes].
    pub inflated_bytes: u64,
}

/// The bytes of the MCAP file `path` (`-` is standard input), verified by [`verify_bytes`].
/// A regular file's first 8 bytes are checked for the magic before the rest is read.
///
/// # Errors
/// [`McapError::Read`] if it cannot be read ([`crate::input::read_bounded`]'s rules, cap
/// [`crate::input::mcap_cap`], 4 GiB unless `--max-input-mib` changed it); [`McapError::Malformed`] as
/// [`verify_bytes`].
pub fn read_file(path: &Path) -> Result<Vec<u8>, McapError> {
    let read = |message| McapError::Read { path: path.to_path_buf(), message };
    if let Some((head, len)) = input::peek_regular_file(path, MAGIC.len()).map_err(read)? {
        check_magic(&head, len, path)?;
    }
    let buf = input::read_bounded(path, input::mcap_cap()).map_err(read)?;
    verify_bytes(&buf, path)?;
    Ok(buf)
}

/// Checks the structure and the CRCs of an MCAP file held in `buf`; `origin` names it in the
/// messages. See the module documentation for the list of checks.
///
/// # Errors
/// [`McapError::Malformed`]: the first problem found, e.g. "`FILE` is truncated: it ends at byte
/// N inside a Chunk record (at byte K) that declares M bytes", "`FILE` is damaged: the summary
/// section's CRC does not match (stored 0x…, computed 0x…)".
pub fn verify_bytes(buf: &[u8], origin: &Path) -> Result<Integrity, McapError> {
    Walk { buf, path: origin, report: Integrity::default() }.run()
}

fn check_magic(head: &[u8], len: u64, path: &Path) -> Result<(), McapError> {
    let bad = |message: String| Err(McapError::Malformed { path: path.to_path_buf(), message });
    if len == 0 {
        return bad("is empty (0 bytes), not an MCAP file".into());
    }
    let n = head.len().min(MAGIC.len());
    if head[..n] != MAGIC[..n] {
        return bad("is not an MCAP file (it does not start with the MCAP magic bytes)".into());
    }
    if len < MAGIC.len() as u64 {
        return bad(format!("is truncated: it ends at byte {len}, inside the MCAP magic bytes"));
    }
    Ok(())
}

/// A record's name for messages (spec, "Records").
fn name(op: u8) -> String {
    let known = [
        "Header",
        "Footer",
        "Schema",
        "Channel",
        "Message",
        "Chunk",
        "MessageIndex",
        "ChunkIndex",
        "Attachment",
        "AttachmentIndex",
        "Statistics",
        "Metadata",
        "MetadataIndex",
        "SummaryOffset",
        "DataEnd",
    ];
    match op {
        1..=15 => known[op as usize - 1].to_string(),
        0x80..=0xff => format!("private (opcode 0x{op:02x})"),
        _ => format!("invalid (opcode 0x{op:02x})"),
    }
}

/// "a Chunk record", "an Attachment record", "a private (opcode 0x80) record".
fn a_record(op: u8) -> String {
    let name = name(op);
    let article = if name.starts_with(['A', 'E', 'I', 'O', 'U', 'i']) { "an" } else { "a" };
    format!("{article} {name} record")
}

/// Text from the file, for a message: lossy UTF-8, escaped (one line), at most 40 characters.
fn quote(bytes: &[u8]) -> String {
    format!("\"{}\"", one_line(&String::from_utf8_lossy(bytes), 40))
}

/// `s` with its control characters escaped (so it is one line), cut after `max` of its
/// characters (`…` marks the cut). Every message that carries text from the file goes through this.
pub(super) fn one_line(s: &str, max: usize) -> String {
    let mut out = String::new();
    for (n, c) in s.chars().enumerate() {
        if n == max {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_debug());
        } else {
            out.push(c);
        }
    }
    out
}

fn crc(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// A little-endian field reader over one record body.
struct Fields<'a> {
    body: &'a [u8],
    at: usize,
}

impl<'a> Fields<'a> {
    fn take(&mut self, n: u64) -> Option<&'a [u8]> {
        let n = usize::try_from(n).ok()?;
        let end = self.at.checked_add(n).filter(|&e| e <= self.body.len())?;
        let s = &self.body[self.at..end];
        self.at = end;
        Some(s)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8).map(le64)
    }
    /// A `String` (u32 length + bytes).
    fn string(&mut self) -> Option<&'a [u8]> {
        let n = self.u32()?;
        self.take(u64::from(n))
    }
    fn rest(&self) -> usize {
        self.body.len() - self.at
    }
}

fn le64(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}

/// A field of a record, for [`layout`].
#[derive(Clone, Copy)]
enum F {
    U8,
    U16,
    U32,
    U64,
    /// A `String` or `Bytes` field: u32 length + that many bytes.
    Str,
    /// A `Map<String, String>`: u32 byte length, then key and value strings filling it.
    StrMap,
}

/// The leading fields of each record the `mcap` crate decodes (MCAP spec, "Records"); a Message's
/// data, a Footer, a Chunk and an Attachment are checked elsewhere, private records not at all.
/// Every length-prefixed field must fit in its record before `mcap` sees it: it reserves a
/// string's declared length before reading it (a 4 GiB `String` length in a Metadata record
/// aborted `poe inspect` under a memory limit; found by the fuzz target with CRCs zeroed).
fn layout(op: u8) -> &'static [(&'static str, F)] {
    use F::*;
    match op {
        0x01 => &[("profile", Str), ("library", Str)],
        0x03 => &[("id", U16), ("name", Str), ("encoding", Str), ("data", Str)],
        0x04 => &[("id", U16), ("schema_id", U16), ("topic", Str), ("message_encoding", Str), ("metadata", StrMap)],
        0x05 => &[("channel_id", U16), ("sequence", U32), ("log_time", U64), ("publish_time", U64)],
        0x07 => &[("channel_id", U16), ("records", Str)],
        0x08 => &[
            ("message_start_time", U64),
            ("message_end_time", U64),
            ("chunk_start_offset", U64),
            ("chunk_length", U64),
            ("message_index_offsets", Str),
            ("message_index_length", U64),
            ("compression", Str),
            ("compressed_size", U64),
            ("uncompressed_size", U64),
        ],
        0x0A => &[
            ("offset", U64),
            ("length", U64),
            ("log_time", U64),
            ("create_time", U64),
            ("data_size", U64),
            ("name", Str),
            ("media_type", Str),
        ],
        0x0B => &[
            ("message_count", U64),
            ("schema_count", U16),
            ("channel_count", U32),
            ("attachment_count", U32),
            ("metadata_count", U32),
            ("chunk_count", U32),
            ("message_start_time", U64),
            ("message_end_time", U64),
            ("channel_message_counts", Str),
        ],
        0x0C => &[("name", Str), ("metadata", StrMap)],
        0x0D => &[("offset", U64), ("length", U64), ("name", Str)],
        0x0E => &[("group_opcode", U8), ("group_start", U64), ("group_length", U64)],
        0x0F => &[("data_section_crc", U32)],
        _ => &[],
    }
}

/// The first field of record `op` (body `body`) that runs past the record's end (or, for a
/// map entry, past the map's end).
fn overrun(op: u8, body: &[u8]) -> Option<&'static str> {
    let mut f = Fields { body, at: 0 };
    for &(field, kind) in layout(op) {
        let ok = match kind {
            F::U8 => f.take(1).is_some(),
            F::U16 => f.take(2).is_some(),
            F::U32 => f.take(4).is_some(),
            F::U64 => f.take(8).is_some(),
            F::Str => f.string().is_some(),
            F::StrMap => f.string().is_some_and(|map| {
                let mut m = Fields { body: map, at: 0 };
                while m.rest() > 0 {
                    if m.string().is_none() || m.string().is_none() {
                        return false;
                    }
                }
                true
            }),
        };
        if !ok {
            return Some(field);
        }
    }
    None
}

struct Walk<'a> {
    buf: &'a [u8],
    path: &'a Path,
    report: Integrity,
}

#[derive(Clone, Copy, PartialEq)]
enum Section {
    Data,
    Summary,
}

impl Walk<'_> {
    fn err(&self, message: String) -> McapError {
        McapError::Malformed { path: self.path.to_path_buf(), message }
    }
    fn damaged(&self, what: String) -> McapError {
        self.err(format!("is damaged: {what}"))
    }
    fn field_err(&self, what: &str, at: usize, field: &str) -> McapError {
        self.damaged(format!(
            "the {what} record at byte {at} is malformed: its {field} field runs past the record's end"
        ))
    }

    fn run(mut self) -> Result<Integrity, McapError> {
        let buf = self.buf;
        let len = buf.len();
        check_magic(buf, len as u64, self.path)?;
        let mut pos = MAGIC.len();
        let mut section = Section::Data;
        let mut prev: Option<u8> = None;
        let mut summary_start = 0usize;
        let mut summary_offset_start = 0usize;
        loop {
            if pos == len {
                let after = prev.map_or("the magic bytes".to_string(), a_record);
                let missing = if section == Section::Data { "DataEnd" } else { "Footer" };
                return Err(self
                    .err(format!("is truncated: it ends at byte {len}, after {after}, before its {missing} record")));
            }
            if len - pos < 9 {
                return Err(self.err(format!(
                    "is truncated: it ends at byte {len}, inside the opcode and length of the record at byte {pos}"
                )));
            }
            let op = buf[pos];
            let declared = le64(&buf[pos + 1..pos + 9]);
            let body_at = pos + 9;
            if matches!(op, 0x00 | 0x10..=0x7f) {
                return Err(self.damaged(format!("the record at byte {pos} has the invalid opcode 0x{op:02x}")));
            }
            if declared > input::MAX_MCAP_BYTES {
                return Err(self.damaged(format!(
                    "the {} record at byte {pos} declares {declared} bytes, more than any file poe reads",
                    name(op)
                )));
            }
            if declared > (len - body_at) as u64 {
                return Err(self.err(format!(
                    "is truncated: it ends at byte {len}, inside {} (at byte {pos}) that declares {declared} bytes",
                    a_record(op)
                )));
            }
            let end = body_at + declared as usize;
            let body = &buf[body_at..end];
            if prev.is_none() && op != 0x01 {
                return Err(
                    self.damaged(format!("the first record (at byte {pos}) is a {} record, not the Header", name(op)))
                );
            }
            if let Some(field) = overrun(op, body) {
                return Err(self.field_err(&name(op), pos, field));
            }
            match (section, op) {
                (_, 0x01) if prev.is_some() => {
                    return Err(self.damaged(format!("a second Header record at byte {pos}")));
                }
                (Section::Data, 0x06) => self.chunk(pos, body)?,
                (Section::Data, 0x09) => self.attachment(pos, body)?,
                (Section::Data, 0x0F) => {
                    let stored = Fields { body, at: 0 }
                        .u32()
                        .ok_or_else(|| self.field_err("DataEnd", pos, "data_section_crc"))?;
                    if stored != 0 {
                        let computed = crc(&buf[..pos]);
                        if computed != stored {
                            return Err(self.damaged(format!(
                                "the data section's CRC does not match (stored 0x{stored:08x}, computed 0x{computed:08x} over bytes 0 to {pos})"
                            )));
                        }
                        self.report.data_crc_checked = true;
                    }
                    section = Section::Summary;
                }
                (Section::Data, 0x02) => {
                    return Err(
                        self.damaged(format!("the Footer record at byte {pos} comes before any DataEnd record"))
                    );
                }
                (Section::Summary, 0x02) => return self.footer(pos, body, end, summary_start, summary_offset_start),
                (Section::Summary, 0x05 | 0x06 | 0x09 | 0x0F) => {
                    return Err(self.damaged(format!("{} at byte {pos}, in the summary section", a_record(op))));
                }
                (Section::Summary, _) => {
                    if summary_start == 0 {
                        summary_start = pos;
                    }
                    if op == 0x0E && summary_offset_start == 0 {
                        summary_offset_start = pos;
                    }
                }
                _ => {}
            }
            prev = Some(op);
            pos = end;
        }
    }

    /// A Chunk record at `at` (spec, "Chunk").
    fn chunk(&mut self, at: usize, body: &[u8]) -> Result<(), McapError> {
        let mut f = Fields { body, at: 0 };
        let fe = |field| self.field_err("Chunk", at, field);
        f.u64().ok_or_else(|| fe("message_start_time"))?;
        f.u64().ok_or_else(|| fe("message_end_time"))?;
        let size = f.u64().ok_or_else(|| fe("uncompressed_size"))?;
        let stored = f.u32().ok_or_else(|| fe("uncompressed_crc"))?;
        let compression = f.string().ok_or_else(|| fe("compression"))?;
        let n = f.u64().ok_or_else(|| fe("records"))?;
        let records = f.take(n).ok_or_else(|| {
            self.damaged(format!(
                "the chunk at byte {at} declares {n} bytes of records, more than the {} bytes left in the record",
                f.rest()
            ))
        })?;
        let compressed = records.len() as u64;
        let data: Vec<u8> = match compression {
            b"" => {
                if size != compressed {
                    return Err(self.damaged(format!(
                        "the uncompressed chunk at byte {at} declares {size} bytes but holds {compressed}"
                    )));
                }
                records.to_vec()
            }
            b"zstd" => {
                let limit =
                    (MAX_INFLATION_RATIO.saturating_mul(compressed) + CHUNK_SLACK_BYTES).min(input::MAX_MCAP_BYTES);
                if size > limit {
                    return Err(self.damaged(format!(
                        "the chunk at byte {at} declares an uncompressed size of {size} bytes, more than the {limit} \
                         allowed for its {compressed} compressed bytes ({MAX_INFLATION_RATIO} × compressed + {CHUNK_SLACK_BYTES})"
                    )));
                }
                let total = self.report.inflated_bytes + size;
                if total > MAX_INFLATED_BYTES {
                    return Err(self.damaged(format!(
                        "its chunks, up to the one at byte {at}, declare {total} uncompressed bytes, more than the limit of {MAX_INFLATED_BYTES}"
                    )));
                }
                let mut out = Vec::with_capacity(size.min(64 << 20) as usize);
                let decoder = zstd::stream::read::Decoder::with_buffer(records)
                    .map_err(|e| self.damaged(format!("the chunk at byte {at} cannot be decompressed (zstd: {e})")))?;
                decoder
                    .take(size + 1)
                    .read_to_end(&mut out)
                    .map_err(|e| self.damaged(format!("the chunk at byte {at} does not decompress (zstd: {e})")))?;
                if out.len() as u64 > size {
                    return Err(
                        self.damaged(format!("the chunk at byte {at} inflates past its declared size of {size} bytes"))
                    );
                }
                if (out.len() as u64) < size {
                    return Err(self.damaged(format!(
                        "the chunk at byte {at} inflates to {} bytes, less than its declared size of {size} bytes",
                        out.len()
                    )));
                }
                out
            }
            other => {
                return Err(self.err(format!(
                    "uses compression {} in the chunk at byte {at}; poe reads only zstd and uncompressed chunks",
                    quote(other)
                )));
            }
        };
        self.report.inflated_bytes += size;
        self.report.chunks += 1;
        if stored != 0 {
            let computed = crc(&data);
            if computed != stored {
                return Err(self.damaged(format!(
                    "the chunk at byte {at} does not match its CRC (stored 0x{stored:08x}, computed 0x{computed:08x})"
                )));
            }
            self.report.chunk_crcs_checked += 1;
        }
        // The chunk's records: Schema, Channel and Message (spec, "Chunk"); each must fit.
        let mut p = 0usize;
        while p < data.len() {
            if data.len() - p < 9 {
                return Err(self.damaged(format!(
                    "the chunk at byte {at} ends inside the opcode and length of its record at byte {p} (of {} uncompressed)",
                    data.len()
                )));
            }
            let op = data[p];
            let n = le64(&data[p + 1..p + 9]);
            if !matches!(op, 0x03..=0x05 | 0x80..=0xff) {
                return Err(self.damaged(format!(
                    "the chunk at byte {at} holds {} (at byte {p} of its uncompressed records)",
                    a_record(op)
                )));
            }
            if n > (data.len() - p - 9) as u64 {
                return Err(self.damaged(format!(
                    "the chunk at byte {at} is malformed: its {} record at byte {p} (of {} uncompressed) declares {n} bytes, past the chunk's end",
                    name(op),
                    data.len()
                )));
            }
            let inner = &data[p + 9..p + 9 + n as usize];
            if let Some(field) = overrun(op, inner) {
                return Err(self.damaged(format!(
                    "the chunk at byte {at} is malformed: its {} at byte {p} (of {} uncompressed) has a {field} field that runs past the record's end",
                    a_record(op),
                    data.len()
                )));
            }
            p += 9 + n as usize;
        }
        Ok(())
    }

    /// An Attachment record at `at` (spec, "Attachment"): its CRC covers every field before it.
    fn attachment(&mut self, at: usize, body: &[u8]) -> Result<(), McapError> {
        let mut f = Fields { body, at: 0 };
        let fe = |field| self.field_err("Attachment", at, field);
        f.u64().ok_or_else(|| fe("log_time"))?;
        f.u64().ok_or_else(|| fe("create_time"))?;
        let name = f.string().ok_or_else(|| fe("name"))?;
        f.string().ok_or_else(|| fe("media_type"))?;
        let n = f.u64().ok_or_else(|| fe("data"))?;
        f.take(n).ok_or_else(|| fe("data"))?;
        let covered = f.at;
        let stored = f.u32().ok_or_else(|| fe("crc"))?;
        self.report.attachments += 1;
        if stored != 0 {
            let computed = crc(&body[..covered]);
            if computed != stored {
                return Err(self.damaged(format!(
                    "the attachment {} at byte {at} does not match its CRC (stored 0x{stored:08x}, computed 0x{computed:08x})",
                    quote(name)
                )));
            }
            self.report.attachment_crcs_checked += 1;
        }
        Ok(())
    }

    /// The Footer record at `at` (spec, "Footer"), ending at `end`.
    fn footer(
        mut self,
        at: usize,
        body: &[u8],
        end: usize,
        summary_start: usize,
        summary_offset_start: usize,
    ) -> Result<Integrity, McapError> {
        let buf = self.buf;
        if body.len() != 20 {
            return Err(self.damaged(format!("the Footer record at byte {at} declares {} bytes, not 20", body.len())));
        }
        let tail = &buf[end..];
        if tail.len() < MAGIC.len() && MAGIC.starts_with(tail) {
            return Err(
                self.err(format!("is truncated: it ends at byte {}, inside its closing magic bytes", buf.len()))
            );
        }
        if !tail.starts_with(MAGIC) {
            return Err(self.damaged(format!(
                "the Footer record at byte {at} is not followed by the MCAP magic bytes (at byte {end})"
            )));
        }
        if tail.len() > MAGIC.len() {
            return Err(self.damaged(format!(
                "it goes on for {} bytes after its closing magic bytes (at byte {end})",
                tail.len() - MAGIC.len()
            )));
        }
        let stored_start = le64(&body[0..8]);
        let stored_offsets = le64(&body[8..16]);
        let stored = u32::from_le_bytes([body[16], body[17], body[18], body[19]]);
        if stored_start != summary_start as u64 {
            return Err(self.damaged(format!(
                "the Footer's summary_start is {stored_start}, but the summary section starts at byte {summary_start}"
            )));
        }
        if stored_offsets != summary_offset_start as u64 {
            return Err(self.damaged(format!(
                "the Footer's summary_offset_start is {stored_offsets}, but the summary offset section starts at byte {summary_offset_start}"
            )));
        }
        if stored != 0 {
            let from = if summary_start == 0 { at } else { summary_start };
            let computed = crc(&buf[from..at + 9 + 16]);
            if computed != stored {
                return Err(self.damaged(format!(
                    "the summary section's CRC does not match (stored 0x{stored:08x}, computed 0x{computed:08x})"
                )));
            }
            self.report.summary_crc_checked = true;
        }
        Ok(self.report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_from_the_file_stays_on_one_short_line() {
        assert_eq!(one_line("a\nb\r\u{1b}c", 40), "a\\nb\\r\\u{1b}c");
        assert_eq!(one_line(&"x".repeat(100), 5), "xxxxx…");
        assert_eq!(quote(b"lz4\n\xff"), "\"lz4\\n\u{fffd}\"");
        assert_eq!(one_line("\n\n\n\n", 3), "\\n\\n\\n…");
    }

    #[test]
    fn records_are_named_with_their_article() {
        assert_eq!(a_record(0x06), "a Chunk record");
        assert_eq!(a_record(0x09), "an Attachment record");
        assert_eq!(a_record(0x0A), "an AttachmentIndex record");
        assert_eq!(a_record(0x90), "a private (opcode 0x90) record");
        assert_eq!(a_record(0x20), "an invalid (opcode 0x20) record");
    }
}
