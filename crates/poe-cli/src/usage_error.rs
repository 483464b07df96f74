//! clap's usage errors in poe's one-line format (#14 item 4).
//!
//! clap prints 2–17 lines for a bad flag: the reason, a blank line, tips, the possible values, a
//! usage block and "For more information, try '--help'". poe's promise is one `error:` line that
//! says what is wrong and where, then at most a short hint:
//!
//! ```text
//! error: invalid value 'foo' for '--method <METHOD>' (possible values: nr, si-poe, csa, dqn)
//! hint: see 'poe plan --help'
//! ```
//!
//! The tips ("a similar argument exists: '--dt'") and the possible values move onto the first
//! line, in parentheses; the usage block is replaced by the hint naming the command's help.

use clap::error::{Error, ErrorKind};

/// The two lines (without trailing newline) for a clap error that is a usage error, or `None`
/// for `--help` / `--version`, which clap prints itself. `commands` are poe's command names and
/// `given` the command named on the command line, if any (for the hint when clap prints no usage).
pub fn one_line(e: &Error, commands: &[&str], given: Option<&str>) -> Option<String> {
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => return None,
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand | ErrorKind::MissingSubcommand => {
            return Some(format!(
                "error: no command given: expected one of {}\nhint: see 'poe --help'",
                commands.join(", ")
            ));
        }
        _ => {}
    }
    Some(condense(&e.render().to_string(), given))
}

/// The rendered (uncoloured) clap message, condensed as the module doc says.
pub fn condense(rendered: &str, given: Option<&str>) -> String {
    let mut first = String::new();
    let mut extras = Vec::new();
    let mut command = given.map_or_else(|| "poe".to_string(), |c| format!("poe {c}"));
    for line in rendered.lines() {
        let t = line.trim();
        if let Some(reason) = t.strip_prefix("error: ") {
            if first.is_empty() {
                first = reason.to_string();
            }
        } else if let Some(tip) = t.strip_prefix("tip: ") {
            extras.push(tip.to_string());
        } else if let Some(values) = t.strip_prefix('[').and_then(|v| v.strip_suffix(']')) {
            extras.push(values.to_string());
        } else if let Some(usage) = t.strip_prefix("Usage: ") {
            // "poe plan [OPTIONS]" → "poe plan": the words before the first placeholder.
            let words: Vec<&str> = usage.split_whitespace().take_while(|w| !w.starts_with(['[', '<', '-'])).collect();
            if !words.is_empty() {
                command = words.join(" ");
            }
        } else if !t.is_empty() && !t.starts_with("For more information") {
            if first.is_empty() {
                first = t.to_string();
            } else if first.ends_with(':') || first.ends_with(',') {
                // "the following required arguments were not provided:" and its indented list.
                first = format!("{first} {t}");
                if !first.ends_with(',') {
                    first.push(',');
                }
            }
        }
    }
    let mut first = first.trim_end_matches(',').to_string();
    if first.is_empty() {
        first = "invalid command line".to_string();
    }
    let extras = if extras.is_empty() { String::new() } else { format!(" ({})", extras.join("; ")) };
    format!("error: {first}{extras}\nhint: see '{command} --help'")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn condenses_values_tips_and_usage() {
        let m = "error: invalid value 'foo' for '--method <METHOD>'\n  [possible values: nr, si-poe, csa, dqn]\n\n\
                 For more information, try '--help'.\n";
        assert_eq!(
            condense(m, Some("plan")),
            "error: invalid value 'foo' for '--method <METHOD>' (possible values: nr, si-poe, csa, dqn)\n\
             hint: see 'poe plan --help'"
        );
        let m = "error: unrecognized subcommand 'plann'\n\n  tip: a similar subcommand exists: 'plan'\n\n\
                 Usage: poe [OPTIONS] <COMMAND>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            condense(m, None),
            "error: unrecognized subcommand 'plann' (a similar subcommand exists: 'plan')\nhint: see 'poe --help'"
        );
        let m = "error: unexpected argument '--bogus' found\n\nUsage: poe plan [OPTIONS]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            condense(m, Some("plan")),
            "error: unexpected argument '--bogus' found\nhint: see 'poe plan --help'"
        );
    }
}
