//! `#[serde(with = "poe_core::serde_rows")]` for a `Matrix3<f64>` field (feature `serde`): written
//! as three rows `[[m11, m12, m13], [m21, …], […]]`, as one reads a matrix, instead of nalgebra's
//! own serde form, a flat column-major array of nine numbers that is easy to misread.

use nalgebra::Matrix3;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The rows of a 3×3 matrix.
pub fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]])
}

/// The matrix with these rows.
pub fn from_rows(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2])
}

/// Writes `m` as three rows.
pub fn serialize<S: Serializer>(m: &Matrix3<f64>, s: S) -> Result<S::Ok, S::Error> {
    rows(m).serialize(s)
}

/// Reads three rows of three numbers.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Matrix3<f64>, D::Error> {
    Ok(from_rows(&<[[f64; 3]; 3]>::deserialize(d)?))
}
