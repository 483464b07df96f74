//! Parsing of numeric flags: comma-separated lists, fixed-size vectors and scalars.
//!
//! The parsers run inside clap (`value_parser = ...`), so a malformed value is a usage error
//! (exit code 2) whose message names the flag, e.g.
//! `error: invalid value '0.1,abc' for '--joints <q1,..,qn>': value 2 ('abc') is not a number`.
//! Lengths that depend on the robot are checked later with [`expect_len`].

use anyhow::{Result, bail};
use clap::ValueEnum;

/// A comma-separated list of finite numbers, e.g. `0.1, 0, -0.2`.
#[derive(Clone, Debug, PartialEq)]
pub struct Values(pub Vec<f64>);

/// Which frame a kinematic quantity is computed or expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Frame {
    /// The space frame {s} at the base (fk: the Eq. 1.7 product; jacobian: J_s).
    Space,
    /// The body frame {b} at the tool (fk: the Eq. 1.8 product; jacobian: J_b).
    Body,
}

impl Frame {
    pub fn as_str(self) -> &'static str {
        match self {
            Frame::Space => "space",
            Frame::Body => "body",
        }
    }
}

/// Parses `s` as comma-separated finite numbers; whitespace around each number is ignored.
pub fn parse_list(s: &str) -> Result<Values, String> {
    if s.trim().is_empty() {
        return Err("expected a comma-separated list of numbers, got nothing".to_string());
    }
    s.split(',').enumerate().map(|(i, item)| parse_item(i + 1, item)).collect::<Result<Vec<_>, _>>().map(Values)
}

fn parse_item(position: usize, item: &str) -> Result<f64, String> {
    let t = item.trim();
    if t.is_empty() {
        return Err(format!("value {position} is empty (two commas in a row, or a trailing comma?)"));
    }
    let x: f64 = t.parse().map_err(|_| {
        if t.starts_with("--") {
            format!("value {position} ('{t}') is not a number (is the value missing before another flag?)")
        } else {
            format!("value {position} ('{t}') is not a number")
        }
    })?;
    if !x.is_finite() {
        return Err(format!("value {position} ('{t}') is not finite (NaN and infinity are not allowed)"));
    }
    Ok(x)
}

fn parse_fixed<const N: usize>(s: &str, names: &str) -> Result<[f64; N], String> {
    let Values(v) = parse_list(s)?;
    <[f64; N]>::try_from(v.as_slice()).map_err(|_| format!("expected {N} values ({names}), got {}", v.len()))
}

/// Parses a 3-vector such as gravity `gx,gy,gz`.
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    parse_fixed(s, "x, y, z")
}

/// Parses a wrench `mx,my,mz,fx,fy,fz`: moment first, then force.
pub fn parse_wrench(s: &str) -> Result<[f64; 6], String> {
    parse_fixed(s, "mx, my, mz, fx, fy, fz: moment first")
}

/// Parses a finite number ≥ 0.
pub fn parse_non_negative(s: &str) -> Result<f64, String> {
    let x = parse_item(1, s).map_err(|_| format!("'{}' is not a finite number", s.trim()))?;
    if x < 0.0 {
        return Err(format!("must be >= 0, got {x}"));
    }
    Ok(x)
}

/// Checks that `flag` got one value per joint of `robot` (n = `dof`).
pub fn expect_len(flag: &str, values: &[f64], dof: usize, robot: &str) -> Result<()> {
    if values.len() != dof {
        bail!("{flag}: expected {dof} values for the {robot}, got {}", values.len());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_plain_lists() {
        assert_eq!(parse_list("0.1,0,-0.2").unwrap().0, vec![0.1, 0.0, -0.2]);
        assert_eq!(parse_list("1").unwrap().0, vec![1.0]);
        assert_eq!(parse_list("1e-3,-2E2,+3").unwrap().0, vec![1e-3, -200.0, 3.0]);
    }

    #[test]
    fn accepts_spaces_around_values() {
        assert_eq!(parse_list(" 0.1, 0 ,\t-0.2 ").unwrap().0, vec![0.1, 0.0, -0.2]);
    }

    #[test]
    fn rejects_non_numbers_and_names_the_position() {
        let e = parse_list("0.1,abc,0").unwrap_err();
        assert!(e.contains("value 2") && e.contains("'abc'") && e.contains("not a number"), "{e}");
    }

    #[test]
    fn rejects_non_finite_values() {
        for s in ["nan", "0,NaN", "inf", "0,-inf", "1e400"] {
            let e = parse_list(s).unwrap_err();
            assert!(e.contains("not finite"), "{s}: {e}");
        }
    }

    #[test]
    fn rejects_empty_items_and_empty_lists() {
        assert!(parse_list("").unwrap_err().contains("got nothing"));
        assert!(parse_list("  ").unwrap_err().contains("got nothing"));
        assert!(parse_list("1,,2").unwrap_err().contains("value 2 is empty"));
        assert!(parse_list("1,2,").unwrap_err().contains("value 3 is empty"));
    }

    #[test]
    fn hints_at_a_missing_value() {
        assert!(parse_list("--json").unwrap_err().contains("missing"));
    }

    #[test]
    fn fixed_sizes() {
        assert_eq!(parse_vec3("0,0,-9.81").unwrap(), [0.0, 0.0, -9.81]);
        assert!(parse_vec3("0,-9.81").unwrap_err().contains("expected 3 values"));
        assert_eq!(parse_wrench("1,2,3,4,5,6").unwrap(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert!(parse_wrench("1,2,3,4,5").unwrap_err().contains("expected 6 values"));
    }

    #[test]
    fn non_negative_scalars() {
        assert_eq!(parse_non_negative("0.5").unwrap(), 0.5);
        assert_eq!(parse_non_negative("0").unwrap(), 0.0);
        assert!(parse_non_negative("-1").unwrap_err().contains(">= 0"));
        assert!(parse_non_negative("nan").unwrap_err().contains("not a finite number"));
        assert!(parse_non_negative("x").unwrap_err().contains("not a finite number"));
    }

    #[test]
    fn length_check_names_flag_robot_and_counts() {
        let e = expect_len("--joints", &[0.0; 6], 7, "sawyer").unwrap_err().to_string();
        assert_eq!(e, "--joints: expected 7 values for the sawyer, got 6");
        assert!(expect_len("--joints", &[0.0; 7], 7, "sawyer").is_ok());
    }
}
