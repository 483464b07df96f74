//! "Did you mean" hints for the messages of the TOML front ends (path and obstacle files).
//!
//! The parsers in poe-ik reject unknown keys through serde, whose message lists the expected
//! keys but suggests none: `unknown field `durration`, expected one of `duration`, `dt`, ...`.
//! [`did_you_mean`] appends the closest expected key (by edit distance, the rule of
//! `poe_io::urdf::closest`) to that line, does the same for the path file's
//! `unknown law "fixd" (expected "fixed", "slerp" or "free")`, and trims the trailing newline toml
//! leaves.

use poe_io::urdf::closest;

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
