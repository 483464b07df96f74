//! One-line messages for the TOML front ends (path and obstacle files), shared by the CLI and the
//! wheel (#14 item 4).
//!
//! toml's own `Display` runs to five lines: "TOML parse error at line 3, column 1", the echoed
//! input line, a caret line and, last, the reason. [`describe`] turns it into one line that
//! starts with the reason and ends with the place: ``FILE: unknown field `speed`, expected one
//! of `duration`, `dt`, … (did you mean `dt`?) at line 3, column 1`` — never echoing the input.
//!
//! serde's "unknown field `X`, expected ..." suggests no key; [`did_you_mean`] appends the
//! closest expected key (by edit distance, the rule of `poe_io::urdf::closest`), and does the
//! same for the path file's `unknown law "fixd" (expected "fixed", "slerp" or "free")`.
//!
//! [`array3`] is the length check of the files' 3-vectors: serde's fixed-size arrays drop extra
//! entries silently, so the files declare them as lists and check the length here.

use crate::urdf::closest;

/// The one-line message for a TOML error in the text of `origin`: the reason (with a
/// did-you-mean) and, when toml knows it, "at line L, column C" (1-based, columns in characters).
pub fn describe(origin: &str, text: &str, e: &toml::de::Error) -> String {
    let reason = did_you_mean(&e.message().split_whitespace().collect::<Vec<_>>().join(" "));
    match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            let key = if reason.contains("field `") { None } else { key_at(text, span.start) };
            let key = key.map(|k| format!("{k}: ")).unwrap_or_default();
            format!("{origin}: {key}{reason} at line {line}, column {column}")
        }
        None => format!("{origin}: {reason}"),
    }
}

/// The dotted key whose value contains byte `offset` (`bezier.control_points` for a value on a
/// `control_points = …` line under `[bezier]`), when the line has the simple `key = value` form.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = (0..=offset.min(text.len())).rev().find(|&i| text.is_char_boundary(i))?;
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let (key, _) = text[line_start..offset].split_once('=')?;
    let key = key.trim();
    let simple = |k: &str| !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if !simple(key) {
        return None;
    }
    // The table the line is in: the last `[name]` or `[[name]]` header above it.
    let table = text[..line_start].lines().rev().map(str::trim).find(|l| l.starts_with('[')).and_then(|h| {
        let name = h.trim_start_matches('[').split(']').next()?.trim();
        simple(name).then(|| name.to_string())
    });
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_string(),
    })
}

/// The 1-based line and column (in characters) of byte `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = 1 + before.matches('\n').count();
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, 1 + before[line_start..].chars().count())
}

/// `v` as a 3-vector, or a message naming `field` ("expected 3 numbers (x, y, z), got 4") and,
/// from `span` into `text`, the line.
pub fn array3(field: &str, v: &toml::Spanned<Vec<f64>>, text: &str) -> Result<[f64; 3], String> {
    let got = v.get_ref();
    match <[f64; 3]>::try_from(got.as_slice()) {
        Ok(a) => Ok(a),
        Err(_) => {
            let (line, column) = line_column(text, v.span().start);
            Err(format!("{field}: expected 3 numbers, got {} at line {line}, column {column}", got.len()))
        }
    }
}

const UNKNOWN_FIELD: &str = "unknown field `";

/// `message` with " (did you mean `KEY`?)" after serde's "unknown field `X`, expected ..." line,
/// when one of the expected keys is close to `X`; otherwise `message` unchanged. Trailing
/// whitespace is removed either way.
pub fn did_you_mean(message: &str) -> String {
    let message = message.trim_end();
    if let Some(hinted) = unknown_law(message) {
        return hinted;
    }
    let Some(start) = message.find(UNKNOWN_FIELD) else {
        return message.to_string();
    };
    let rest = &message[start + UNKNOWN_FIELD.len()..];
    let Some(end) = rest.find('`') else {
        return message.to_string();
    };
    let unknown = &rest[..end];
    // The expected keys: every `name` on the rest of this line.
    let line_end = rest.find('\n').unwrap_or(rest.len());
    let expected = &rest[end + 1..line_end];
    let Some(expected) = expected.strip_prefix(", expected ") else {
        return message.to_string();
    };
    let candidates: Vec<String> = expected.split('`').skip(1).step_by(2).map(str::to_string).collect();
    let Some(best) = closest(unknown, &candidates) else {
        return message.to_string();
    };
    let at = start + UNKNOWN_FIELD.len() + line_end;
    format!("{} (did you mean `{best}`?){}", &message[..at], &message[at..])
}

const UNKNOWN_LAW: &str = "unknown law \"";

/// The hint for `orientation: unknown law "X" (expected "a", "b" or "c")`.
fn unknown_law(message: &str) -> Option<String> {
    let start = message.find(UNKNOWN_LAW)? + UNKNOWN_LAW.len();
    let rest = &message[start..];
    let unknown = &rest[..rest.find('"')?];
    let open = rest.find("(expected ")?;
    let close = open + rest[open..].find(')')?;
    let candidates: Vec<String> = rest[open..close].split('"').skip(1).step_by(2).map(str::to_string).collect();
    let best = closest(unknown, &candidates)?;
    let at = start + close + 1;
    Some(format!("{} (did you mean \"{best}\"?){}", &message[..at], &message[at..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_the_closest_expected_key() {
        let m = "f.toml: TOML parse error at line 3, column 1\n  |\n3 | durration = 2\n  | ^^^^^^^^^\n\
                 unknown field `durration`, expected one of `duration`, `dt`, `start_joints`\n";
        let h = did_you_mean(m);
        assert!(h.ends_with("expected one of `duration`, `dt`, `start_joints` (did you mean `duration`?)"), "{h}");
        assert!(h.starts_with("f.toml: TOML parse error at line 3"), "{h}");
    }

    #[test]
    fn handles_the_two_and_one_key_forms() {
        let h = did_you_mean("unknown field `to_rp`, expected `to` or `to_rpy`");
        assert_eq!(h, "unknown field `to_rp`, expected `to` or `to_rpy` (did you mean `to_rpy`?)");
        let h = did_you_mean("unknown field `radius_`, expected `radius`\nmore");
        assert_eq!(h, "unknown field `radius_`, expected `radius` (did you mean `radius`?)\nmore");
    }

    #[test]
    fn suggests_orientation_laws() {
        let h = did_you_mean("p.toml: orientation: unknown law \"fixd\" (expected \"fixed\", \"slerp\" or \"free\")");
        assert!(h.ends_with("or \"free\") (did you mean \"fixed\"?)"), "{h}");
        let far = "orientation: unknown law \"qqqqqqq\" (expected \"fixed\", \"slerp\" or \"free\")";
        assert_eq!(did_you_mean(far), far);
    }

    #[test]
    fn leaves_other_messages_alone() {
        assert_eq!(
            did_you_mean("unknown field `zzzzzzzz`, expected `to` or `to_rpy`\n"),
            "unknown field `zzzzzzzz`, expected `to` or `to_rpy`"
        );
        assert_eq!(did_you_mean("unclosed array, expected `]`\n\n"), "unclosed array, expected `]`");
        assert_eq!(did_you_mean("unknown field `x"), "unknown field `x");
        assert_eq!(did_you_mean("unknown field `x`, but"), "unknown field `x`, but");
    }
}
