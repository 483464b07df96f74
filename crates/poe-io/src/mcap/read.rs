//! Reading plan files back ([`read_summary`], [`read_joint_states`], [`read_urdf`], [`inspect_file`]
//! and their forms for bytes in memory) and the text summary `poe inspect` prints. Every entry
//! point verifies the file first ([`super::verify_bytes`]), then decodes it with the `mcap` crate.

use super::ros::*;
use super::verify::one_line;
use super::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

pub(super) fn read_err(path: &Path) -> impl Fn(mcap::McapError) -> McapError + '_ {
    move |e| McapError::Read { path: path.to_path_buf(), message: one_line(&e.to_string(), 200) }
}

/// Checks that an index record of the summary (MetadataIndex, AttachmentIndex: `offset`,
/// `length`) points inside the file, before the `mcap` crate slices the file with it (it adds
/// the two unchecked). Needed when the summary CRC is 0 ("not computed") and so did not vouch
/// for the index.
fn index_in_file(path: &Path, what: &str, offset: u64, length: u64, len: usize) -> Result<(), McapError> {
    match offset.checked_add(length) {
        Some(end) if end <= len as u64 => Ok(()),
        _ => Err(McapError::Malformed {
            path: path.to_path_buf(),
            message: format!(
                "is damaged: the summary's index of {what} points at {length} bytes from byte {offset}, outside the file ({len} bytes)"
            ),
        }),
    }
}

pub(super) fn not_a_plan(path: &Path, message: impl Into<String>) -> McapError {
    McapError::NotAPlan { path: path.to_path_buf(), message: one_line(&message.into(), 300) }
}

/// What `poe inspect` reads: the summary and the decoded `/joint_states` of the plan file `path`,
/// read and verified once ([`super::read_file`]), with one `/joint_states` message per sample.
///
/// # Errors
/// As [`read_summary`] and [`read_joint_states`]; [`McapError::Malformed`] ("is damaged") if the
/// message count differs from the `poe` metadata's sample count.
pub fn inspect_file(path: &Path) -> Result<(PlanSummary, JointStateSeries), McapError> {
    let buf = super::read_file(path)?;
    inspect_verified(&buf, path)
}

/// [`inspect_file`] for a file held in memory; `origin` names it in messages.
///
/// # Errors
/// As [`inspect_file`].
pub fn inspect_bytes(buf: &[u8], origin: &Path) -> Result<(PlanSummary, JointStateSeries), McapError> {
    super::verify_bytes(buf, origin)?;
    inspect_verified(buf, origin)
}

fn inspect_verified(buf: &[u8], path: &Path) -> Result<(PlanSummary, JointStateSeries), McapError> {
    let summary = summary_of(buf, path)?;
    let states = joint_states_of(buf, path)?;
    if states.t.len() as u64 != summary.samples {
        return Err(McapError::Malformed {
            path: path.to_path_buf(),
            message: format!(
                "is damaged: {} has {} messages, the metadata says {} samples",
                topic::JOINT_STATES,
                states.t.len(),
                summary.samples
            ),
        });
    }
    Ok((summary, states))
}

/// Reads the summary of a plan file: the `poe` and `metrics` metadata, channels with message
/// counts, attachments. For `poe inspect`.
///
/// # Errors
/// [`McapError::Read`] if the file cannot be read, [`McapError::Malformed`] if it is not MCAP,
/// truncated or damaged ([`super::verify_bytes`]), [`McapError::NotAPlan`] if it has no summary
/// section or no valid `poe` metadata record.
pub fn read_summary(path: &Path) -> Result<PlanSummary, McapError> {
    summary_of(&super::read_file(path)?, path)
}

/// [`read_summary`] for a file held in memory; `origin` names it in messages.
///
/// # Errors
/// As [`read_summary`].
pub fn read_summary_bytes(buf: &[u8], origin: &Path) -> Result<PlanSummary, McapError> {
    super::verify_bytes(buf, origin)?;
    summary_of(buf, origin)
}

fn summary_of(buf: &[u8], path: &Path) -> Result<PlanSummary, McapError> {
    let rerr = read_err(path);
    let (profile, library) = match mcap::read::LinearReader::new(buf).map_err(&rerr)?.next() {
        Some(Ok(mcap::records::Record::Header(h))) => (h.profile, h.library),
        Some(Err(e)) => return Err(rerr(e)),
        _ => return Err(not_a_plan(path, "no MCAP header record")),
    };
    let summary = mcap::Summary::read(buf).map_err(&rerr)?.ok_or_else(|| not_a_plan(path, "no summary section"))?;
    let mut records = BTreeMap::new();
    for index in &summary.metadata_indexes {
        index_in_file(path, "a metadata record", index.offset, index.length, buf.len())?;
        let m = mcap::read::metadata(buf, index).map_err(&rerr)?;
        records.insert(m.name, m.metadata);
    }
    let poe = records.get(POE_METADATA).ok_or_else(|| not_a_plan(path, "no 'poe' metadata record"))?;
    let text = |key: &str| -> Result<String, McapError> {
        poe.get(key).cloned().ok_or_else(|| not_a_plan(path, format!("metadata 'poe' has no '{key}'")))
    };
    pub(super) fn parse<T: serde::de::DeserializeOwned>(path: &Path, key: &str, s: &str) -> Result<T, McapError> {
        serde_json::from_str(s)
            .map_err(|e| not_a_plan(path, format!("metadata 'poe' field '{key}' = \"{}\": {e}", one_line(s, 60))))
    }
    let field = |key: &str| -> Result<Value, McapError> { parse(path, key, &text(key)?) };

    let stats = summary.stats.clone().unwrap_or_default();
    let mut ids: Vec<u16> = summary.channels.keys().copied().collect();
    ids.sort_unstable();
    let channels = ids
        .iter()
        .map(|id| {
            let c = &summary.channels[id];
            ChannelSummary {
                topic: c.topic.clone(),
                schema: c.schema.as_ref().map(|s| s.name.clone()).unwrap_or_default(),
                schema_encoding: c.schema.as_ref().map(|s| s.encoding.clone()).unwrap_or_default(),
                message_encoding: c.message_encoding.clone(),
                message_count: stats.channel_message_counts.get(id).copied().unwrap_or(0),
            }
        })
        .collect();
    let attachments: Vec<AttachmentSummary> = summary
        .attachment_indexes
        .iter()
        .map(|a| AttachmentSummary { name: a.name.clone(), media_type: a.media_type.clone(), bytes: a.data_size })
        .collect();
    let metrics = records
        .get(METRICS_METADATA)
        .map(|m| {
            m.iter()
                .map(|(k, v)| (k.clone(), serde_json::from_str(v).unwrap_or_else(|_| Value::String(v.clone()))))
                .collect()
        })
        .unwrap_or_default();
    let as_f64 = |key: &str| -> Result<f64, McapError> {
        field(key)?.as_f64().ok_or_else(|| not_a_plan(path, format!("metadata 'poe' field '{key}' is not a number")))
    };
    let opt =
        |key: &str| -> Result<Value, McapError> { if poe.contains_key(key) { field(key) } else { Ok(Value::Null) } };
    Ok(PlanSummary {
        file_bytes: buf.len() as u64,
        library,
        profile,
        layout: text("layout")?,
        poe_version: text("poe_version")?,
        robot: text("robot")?,
        method: text("method")?,
        seed: parse(path, "seed", &text("seed")?)?,
        options: field("options")?,
        request: opt("request")?,
        dof: parse(path, "dof", &text("dof")?)?,
        joint_names: parse(path, "joint_names", &text("joint_names")?)?,
        tool_frame: text("tool_frame")?,
        samples: parse(path, "samples", &text("samples")?)?,
        duration_s: as_f64("duration_s")?,
        dt_s: opt("dt_s")?.as_f64(),
        obstacles: opt("obstacles")?.as_u64().map(|x| x as usize),
        margin_m: opt("margin_m")?.as_f64(),
        start_time_ns: stats.message_start_time,
        end_time_ns: stats.message_end_time,
        metrics,
        channels,
        has_urdf: attachments.iter().any(|a| a.name == URDF_ATTACHMENT),
        attachments,
    })
}

/// Decodes `/joint_states` (in log-time order).
///
/// # Errors
/// [`McapError::Read`] for an unreadable file, [`McapError::Malformed`] for one that fails
/// [`super::verify_bytes`], [`McapError::NotAPlan`] if the channel is missing, a message does
/// not decode, or the joint names change between messages.
pub fn read_joint_states(path: &Path) -> Result<JointStateSeries, McapError> {
    joint_states_of(&super::read_file(path)?, path)
}

/// [`read_joint_states`] for a file held in memory; `origin` names it in messages.
///
/// # Errors
/// As [`read_joint_states`].
pub fn read_joint_states_bytes(buf: &[u8], origin: &Path) -> Result<JointStateSeries, McapError> {
    super::verify_bytes(buf, origin)?;
    joint_states_of(buf, origin)
}

fn joint_states_of(buf: &[u8], path: &Path) -> Result<JointStateSeries, McapError> {
    let rerr = read_err(path);
    let mut s = JointStateSeries {
        t: Vec::new(),
        log_time_ns: Vec::new(),
        names: Vec::new(),
        position: Vec::new(),
        velocity: Vec::new(),
        effort: Vec::new(),
    };
    let mut found = false;
    for m in mcap::MessageStream::new(buf).map_err(&rerr)? {
        let m = m.map_err(&rerr)?;
        if m.channel.topic != topic::JOINT_STATES {
            continue;
        }
        if m.channel.message_encoding != "cdr" {
            return Err(not_a_plan(path, format!("{} is not CDR-encoded", topic::JOINT_STATES)));
        }
        let msg: JointStateMsg = cdr::deserialize(&m.data)
            .map_err(|e| not_a_plan(path, format!("{} message {}: {e}", topic::JOINT_STATES, s.t.len())))?;
        if !found {
            s.names = msg.name;
            found = true;
        } else if msg.name != s.names {
            return Err(not_a_plan(
                path,
                format!("{} message {}: joint names changed", topic::JOINT_STATES, s.t.len()),
            ));
        }
        s.t.push(msg.header.stamp.sec as f64 + msg.header.stamp.nanosec as f64 * 1e-9);
        s.log_time_ns.push(m.log_time);
        s.position.push(msg.position);
        s.velocity.push(msg.velocity);
        s.effort.push(msg.effort);
    }
    if !found {
        return Err(not_a_plan(path, format!("no {} messages", topic::JOINT_STATES)));
    }
    Ok(s)
}

/// The `robot.urdf` attachment's text, if present.
///
/// # Errors
/// [`McapError::Read`] for an unreadable file or a broken index, [`McapError::Malformed`] for
/// one that fails [`super::verify_bytes`] (the attachment's CRC included),
/// [`McapError::NotAPlan`] for a file without a summary or an attachment that is not UTF-8.
pub fn read_urdf(path: &Path) -> Result<Option<String>, McapError> {
    urdf_of(&super::read_file(path)?, path)
}

/// [`read_urdf`] for a file held in memory; `origin` names it in messages.
///
/// # Errors
/// As [`read_urdf`].
pub fn read_urdf_bytes(buf: &[u8], origin: &Path) -> Result<Option<String>, McapError> {
    super::verify_bytes(buf, origin)?;
    urdf_of(buf, origin)
}

fn urdf_of(buf: &[u8], path: &Path) -> Result<Option<String>, McapError> {
    let rerr = read_err(path);
    let summary = mcap::Summary::read(buf).map_err(&rerr)?.ok_or_else(|| not_a_plan(path, "no summary section"))?;
    let Some(index) = summary.attachment_indexes.iter().find(|a| a.name == URDF_ATTACHMENT) else {
        return Ok(None);
    };
    index_in_file(path, "the attachment", index.offset, index.length, buf.len())?;
    let a = mcap::read::attachment(buf, index).map_err(&rerr)?;
    String::from_utf8(a.data.into_owned())
        .map(Some)
        .map_err(|_| not_a_plan(path, format!("attachment {URDF_ATTACHMENT} is not UTF-8")))
}

impl fmt::Display for PlanSummary {
    /// The human-readable summary of `poe inspect`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = |k: &str| self.metrics.get(k).filter(|v| !v.is_null());
        let num = |k: &str| m(k).and_then(Value::as_f64);
        let g = |x: Option<f64>, unit: &str| x.map_or("-".to_string(), |x| format!("{x:.3e} {unit}"));
        let r = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
        writeln!(
            f,
            "file:      {} bytes, {} (layout {}, poe {})",
            self.file_bytes, self.library, self.layout, self.poe_version
        )?;
        writeln!(f, "robot:     {} ({} joints: {})", self.robot, self.dof, self.joint_names.join(", "))?;
        let seed = self.seed.map_or("none".to_string(), |s| s.to_string());
        writeln!(f, "method:    {} (seed {seed}, options {})", self.method, self.options)?;
        let dt = self.dt_s.map_or("non-uniform".to_string(), |d| format!("dt {d} s"));
        writeln!(f, "samples:   {} over {} s ({dt})", self.samples, self.duration_s)?;
        writeln!(
            f,
            "errors:    position max {}, mean {}; orientation max {}",
            g(num("max_position_error_m"), "m"),
            g(num("mean_position_error_m"), "m"),
            m("max_orientation_error_rad")
                .and_then(Value::as_f64)
                .map_or("not tracked".to_string(), |x| format!("{x:.3e} rad"))
        )?;
        let clearance = match (num("min_clearance_m"), self.obstacles) {
            (Some(c), _) => {
                format!("{c:.4} m (margin {})", self.margin_m.map_or("-".to_string(), |x| format!("{x} m")))
            }
            (None, Some(k)) => format!("not computed ({k} obstacles)"),
            (None, None) => "no obstacles".to_string(),
        };
        writeln!(f, "clearance: {clearance}")?;
        let within = m("within_limits").and_then(Value::as_bool).map_or("-", |b| if b { "yes" } else { "NO" });
        writeln!(
            f,
            "limits:    within limits {within} (joint margin {}, speed {} and torque {} of limit)",
            r(num("min_joint_limit_margin")),
            r(num("peak_speed_ratio")),
            r(num("peak_torque_ratio"))
        )?;
        writeln!(f, "compute:   {} s", num("compute_time_s").map_or("-".to_string(), |x| format!("{x:.3}")))?;
        writeln!(f, "channels:")?;
        for c in &self.channels {
            writeln!(
                f,
                "  {:<20} {:<38} {}/{:<5} {:>7} msgs",
                c.topic, c.schema, c.schema_encoding, c.message_encoding, c.message_count
            )?;
        }
        write!(f, "attachments:")?;
        if self.attachments.is_empty() {
            write!(f, " none")?;
        }
        for a in &self.attachments {
            write!(f, "\n  {} ({}, {} bytes)", a.name, a.media_type, a.bytes)?;
        }
        Ok(())
    }
}
