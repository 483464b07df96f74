//! Output helpers: what a command prints, number and matrix formatting for text, and JSON.
//!
//! Text numbers have 6 decimals and are right-aligned so that columns line up. JSON numbers keep
//! full f64 precision (shortest round-trip form); ±∞ (e.g. a missing joint limit) become `null`.

use nalgebra::{Dim, Matrix, RawStorage};
use poe_core::Pose;
use serde_json::Value;
use std::fmt::{self, Write as _};

/// Decimals in text output.
pub const DECIMALS: usize = 6;
/// Width of one number column in text output.
pub const WIDTH: usize = 12;

/// What a command wants printed: stdout text (complete, written only on success), notes for
/// stderr (not with `-q`) and warnings for stderr (always).
#[derive(Debug, Default)]
pub struct Report {
    pub stdout: String,
    pub notes: Vec<String>,
    pub warnings: Vec<String>,
    /// Print `stdout` on stderr instead: stdout carries a file (`-o -`).
    pub stdout_taken: bool,
}

impl Report {
    /// Text or JSON, as chosen by `json`. In JSON the notes (the robot's, then the command's) are
    /// the object's `"notes"` array (always present, maybe empty) instead of lines on stderr.
    pub fn new(json: bool, text: impl FnOnce() -> String, value: impl FnOnce() -> Value, notes: Vec<String>) -> Report {
        if !json {
            return Report { stdout: text(), notes, warnings: Vec::new(), stdout_taken: false };
        }
        let mut value = value();
        if let Value::Object(m) = &mut value {
            m.entry("notes").or_insert_with(|| Value::from(notes));
        }
        Report { stdout: to_json(&value), notes: Vec::new(), warnings: Vec::new(), stdout_taken: false }
    }

    /// The same report, printed on stderr when `taken` (the MCAP went to stdout, `-o -`).
    pub fn stdout_taken(mut self, taken: bool) -> Report {
        self.stdout_taken = taken;
        self
    }

    /// The same report with these warnings.
    pub fn with_warnings(mut self, warnings: Vec<String>) -> Report {
        self.warnings = warnings;
        self
    }
}

/// A command that ran but could not do its job: IK did not converge, planning or the simulation
/// failed. `main` prints `report` (e.g. the best IK solution as JSON), then the message, and exits
/// with code 1. Every other error is bad input (exit code 2).
#[derive(Debug)]
pub struct Failed {
    pub message: String,
    pub report: Report,
}

impl Failed {
    /// A failure with nothing on stdout.
    pub fn new(message: impl Into<String>) -> Failed {
        Failed { message: message.into(), report: Report::default() }
    }
}

impl fmt::Display for Failed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Failed {}

/// `x` with [`DECIMALS`] decimals; never prints "-0.000000"; ±∞ as "inf" / "-inf".
pub fn num(x: f64) -> String {
    if x.is_infinite() {
        return if x > 0.0 { "inf".to_string() } else { "-inf".to_string() };
    }
    let s = format!("{x:.DECIMALS$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

/// [`num`] right-aligned in [`WIDTH`] columns.
pub fn cell(x: f64) -> String {
    format!("{:>WIDTH$}", num(x))
}

/// A row of numbers: "[ a  b  c ]" with aligned cells.
pub fn row(xs: impl IntoIterator<Item = f64>) -> String {
    let cells: String = xs.into_iter().map(cell).collect();
    format!("[{cells} ]")
}

/// A matrix as indented text lines, one row per line.
pub fn matrix_text<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>, indent: &str) -> String {
    let mut out = String::new();
    for r in 0..m.nrows() {
        let _ = writeln!(out, "{indent}{}", row((0..m.ncols()).map(|c| m[(r, c)])));
    }
    out
}

/// A pose as 4 indented text lines.
pub fn pose_text(t: &Pose, indent: &str) -> String {
    matrix_text(&t.to_homogeneous(), indent)
}

/// A comma list of numbers for a one-line summary, e.g. "(0.1, 0, -0.2)".
pub fn tuple(xs: &[f64]) -> String {
    let items: Vec<String> = xs.iter().map(|x| short(*x)).collect();
    format!("({})", items.join(", "))
}

/// A number without trailing zeros (for echoing inputs), e.g. "-9.81".
pub fn short(x: f64) -> String {
    let s = num(x);
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// Metres as millimetres, in a readable form.
pub fn mm(x: f64) -> String {
    sci(x * 1e3)
}

/// A number with 4 significant digits, scientific below 1e-3.
pub fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else if x.abs() >= 1e-3 {
        format!("{x:.4}")
    } else {
        format!("{x:.2e}")
    }
}

/// A JSON number (`null` for NaN or ±∞).
pub fn json_num(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// A JSON array of numbers.
pub fn json_vec(xs: impl IntoIterator<Item = f64>) -> Value {
    Value::Array(xs.into_iter().map(json_num).collect())
}

/// A matrix as a JSON list of rows.
pub fn json_matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Value {
    Value::Array((0..m.nrows()).map(|r| json_vec((0..m.ncols()).map(|c| m[(r, c)]))).collect())
}

/// A pose as a 4×4 JSON list of rows.
pub fn json_pose(t: &Pose) -> Value {
    json_matrix(&t.to_homogeneous())
}

/// Pretty JSON with arrays of numbers kept on one line (so a 4×4 pose reads as 4 rows), ending
/// in a newline.
pub fn to_json(v: &Value) -> String {
    let mut out = String::new();
    write_json(&mut out, v, 0);
    out.push('\n');
    out
}

fn is_scalar(v: &Value) -> bool {
    !matches!(v, Value::Array(_) | Value::Object(_))
}

fn write_json(out: &mut String, v: &Value, depth: usize) {
    let pad = |out: &mut String, d: usize| out.extend(std::iter::repeat_n("  ", d));
    match v {
        Value::Array(items) if items.is_empty() => out.push_str("[]"),
        Value::Array(items) if items.iter().all(is_scalar) => {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                out.push_str(&item.to_string());
            }
            out.push(']');
        }
        Value::Array(items) => {
            out.push_str("[\n");
            for (i, item) in items.iter().enumerate() {
                pad(out, depth + 1);
                write_json(out, item, depth + 1);
                out.push_str(if i + 1 < items.len() { ",\n" } else { "\n" });
            }
            pad(out, depth);
            out.push(']');
        }
        Value::Object(map) if map.is_empty() => out.push_str("{}"),
        Value::Object(map) => {
            out.push_str("{\n");
            for (i, (key, item)) in map.iter().enumerate() {
                pad(out, depth + 1);
                out.push_str(&Value::String(key.clone()).to_string());
                out.push_str(": ");
                write_json(out, item, depth + 1);
                out.push_str(if i + 1 < map.len() { ",\n" } else { "\n" });
            }
            pad(out, depth);
            out.push('}');
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn numbers_have_six_decimals_and_no_negative_zero() {
        assert_eq!(num(0.986), "0.986000");
        assert_eq!(num(-1e-17), "0.000000");
        assert_eq!(num(-0.0), "0.000000");
        assert_eq!(num(-0.5), "-0.500000");
        assert_eq!(num(f64::NEG_INFINITY), "-inf");
        assert_eq!(cell(1.0).len(), WIDTH);
    }

    #[test]
    fn small_numbers_read_well() {
        assert_eq!(mm(2.5e-3), "2.5000");
        assert_eq!(mm(1.2e-10), "1.20e-7");
        assert_eq!(sci(0.0), "0");
    }

    #[test]
    fn tuples_echo_inputs_compactly() {
        assert_eq!(tuple(&[0.0, 0.0, -9.81]), "(0, 0, -9.81)");
    }

    #[test]
    fn json_round_trips_and_keeps_number_rows_on_one_line() {
        let v = json!({"T": [[1.0, 0.1], [0.0, 1.0]], "name": "a\"b", "empty": [], "x": null});
        let s = to_json(&v);
        assert!(s.contains("[1.0, 0.1]"), "{s}");
        let back: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn non_finite_json_numbers_are_null() {
        assert_eq!(json_num(f64::INFINITY), Value::Null);
        assert_eq!(json_num(1.5), json!(1.5));
    }
}
