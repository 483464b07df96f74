//! Serde helpers for `f64` fields that may be ±∞ or NaN (feature `serde`).
//!
//! JSON has no infinities: serde_json writes them as `null` and then cannot read them back, yet
//! "no limit" is ±∞ throughout poe (joint limits, optional caps). Use on a field with
//! `#[serde(with = "poe_core::serde_f64")]`: finite numbers are written as numbers, +∞ as the
//! string `"inf"`, −∞ as `"-inf"` and NaN as `"nan"`; on reading, a number or one of those strings
//! (also `"+inf"`) is accepted. Reading goes through `deserialize_any`, so it needs a
//! self-describing format (JSON, TOML, YAML, …); TOML's own `inf`/`nan` literals are accepted too.
//! [`option`] does the same for an `Option<f64>` (`null`/absent is `None`).

use core::fmt;
use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serializer};

/// Writes `x` as a number when finite, else as `"inf"`, `"-inf"` or `"nan"`.
pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() {
        s.serialize_f64(*x)
    } else if x.is_nan() {
        s.serialize_str("nan")
    } else if *x > 0.0 {
        s.serialize_str("inf")
    } else {
        s.serialize_str("-inf")
    }
}

/// Reads a number, or `"inf"`, `"+inf"`, `"-inf"`, `"nan"`.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    d.deserialize_any(F64Visitor)
}

/// A newtype whose serde form is that of [`serialize`]/[`deserialize`]: for containers of
/// possibly non-finite numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extended(pub f64);

impl serde::Serialize for Extended {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serialize(&self.0, s)
    }
}

impl<'de> Deserialize<'de> for Extended {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        deserialize(d).map(Extended)
    }
}

struct F64Visitor;

impl<'de> Visitor<'de> for F64Visitor {
    type Value = f64;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(r#"a number or one of "inf", "-inf", "nan""#)
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }
    fn visit_f32<E: de::Error>(self, v: f32) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
        match v {
            "inf" | "+inf" => Ok(f64::INFINITY),
            "-inf" => Ok(f64::NEG_INFINITY),
            "nan" => Ok(f64::NAN),
            _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
        }
    }
}

/// [`serialize`]/[`deserialize`] for an `Option<f64>` field: `None` is `null` (and, with
/// `#[serde(default)]`, an absent key).
pub mod option {
    use super::Extended;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes `None` as `null`, `Some(x)` as [`super::serialize`] does.
    pub fn serialize<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        x.map(Extended).serialize(s)
    }

    /// Reads `null` as `None`, else as [`super::deserialize`] does.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Ok(Option::<Extended>::deserialize(d)?.map(|e| e.0))
    }
}
