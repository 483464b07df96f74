//! `poe inspect`: the summary of a plan file written by `poe plan -o` or `poe simulate -o`.

use crate::cli::Context;
use crate::output::Report;
use anyhow::{Result, anyhow};
use clap::Args;
use poe_io::mcap::inspect_file;
use serde_json::{Map, Value};
use std::path::PathBuf;

/// Summarise an MCAP plan file: robot, method, samples, errors, clearance, limits, channels
///
/// Reads the file's summary section and its `poe` and `metrics` metadata, and checks the data:
/// /joint_states is decoded and must have one message per sample. Prints the robot and its
/// joints, the method with its seed and options (the flags the file was made with), the sample
/// count, duration and step, the tracking errors, the minimum clearance when the planner computed
/// one, the joint-limit margin and the peak speed and torque ratios, every channel with its
/// schema, encodings and message count, and the attachments (the robot.urdf).
///
/// Before decoding, the whole file is verified: the MCAP magic bytes (a regular file's first 8
/// bytes are checked before the rest is read), every record's length and the lengths of its
/// fields, every summary index against the file, the CRC of every chunk, of every attachment,
/// of the data section (DataEnd) and of the summary section (Footer) (a CRC of 0 means "not
/// computed" in MCAP and is skipped; poe writes all of them), and every zstd chunk is inflated
/// into a buffer no larger than its declared uncompressed size, which must be at most 1024 x its
/// compressed size + 4 KiB (all chunks together at most 64 GiB).
///
/// A file that is not MCAP, is truncated or damaged, or is MCAP but not a poe plan file gives exit
/// code 2 and one line "error: FILE <what is wrong, at which byte>", e.g. "FILE is truncated: it
/// ends at byte N, inside a Chunk record (at byte K) that declares M bytes". Nothing is written.
///
/// JSON: {"file", "file_bytes", "library", "profile", "layout", "poe_version", "robot", "method",
/// "seed", "options", "dof", "joint_names", "tool_frame", "samples", "duration_s", "dt_s",
/// "obstacles" (count, or null without a scene), "margin_m", "start_time_ns", "end_time_ns",
/// "metrics" {every field of `poe plan --json`'s metrics, plus e.g. "min_clearance_m"},
/// "channels" [{"topic", "schema", "schema_encoding", "message_encoding", "message_count"}],
/// "attachments" [{"name", "media_type", "bytes"}], "has_urdf"}.
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  poe plan --path assets/paths/bezier_demo.toml -o plan.mcap\n  \
poe inspect plan.mcap\n  poe inspect plan.mcap --json")]
pub struct InspectCommand {
    /// The MCAP file.
    #[arg(value_name = "FILE.mcap")]
    pub file: PathBuf,
}

pub fn dispatch(ctx: &Context, cmd: &InspectCommand) -> Result<Report> {
    let (summary, _states) = inspect_file(&cmd.file).map_err(|e| anyhow!("{e}"))?;
    Ok(Report::new(
        ctx.json,
        || format!("{summary}\n"),
        || {
            let mut v = Map::new();
            v.insert("file".into(), cmd.file.display().to_string().into());
            if let Ok(Value::Object(fields)) = serde_json::to_value(&summary) {
                v.extend(fields);
            }
            Value::Object(v)
        },
        Vec::new(),
    ))
}
