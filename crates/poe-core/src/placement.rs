//! Joint placements whose rotation only relabels axes.
//!
//! The constant placement X_i of joint frame i in its parent's joint frame (see
//! [`crate::model`]) has, on most arms, a rotation that is a signed permutation: every column
//! is ±e_x, ±e_y or ±e_z, because consecutive joint axes are parallel or perpendicular at θ = 0
//! (all seven of the Sawyer's, Eq. 1.13–1.14; the tool frame's too). A product with such a
//! matrix needs no arithmetic, only a choice of columns and signs. [`AxisMap`] records it when
//! the model is built, and forward kinematics takes it instead of a 3×3 product: T_{s,i} =
//! T_{s,p} X_i Rot_z(θ_i) has R_{s,p} R_X equal to three signed columns of R_{s,p}
//! ([`AxisMap::right_mul`], [`AxisMap::place_turn`]), the 27 multiplications and 18 additions of
//! the general product gone. Every algorithm built on the joint frames in {s} gains: FK, both
//! Jacobians, the mass matrix (whose composite inertias are formed in {s}), and the batch FK
//! and Jacobian lanes.
//!
//! Detection is exact or snaps rounding noise: an entry within [`SNAP`] of 0 or ±1 counts as
//! that value, and the model keeps the snapped rotation so that every algorithm uses the same
//! numbers (rpy angles of ±π/2 in a URDF give entries of 6·10⁻¹⁷ where 0 is meant). A product
//! with exact 0 and ±1 entries is exact, so [`AxisMap::right_mul`] gives the bits of the general
//! product (up to the sign of a zero).

use crate::math::mul_add;
use crate::se3::Pose;
use nalgebra::{Matrix3, Vector3};

/// Largest distance of an entry from 0 or ±1 that [`AxisMap::detect`] treats as rounding noise
/// (≈ 4.5 ulp of 1).
pub const SNAP: f64 = 1e-15;

/// A coordinate axis (an index 0, 1 or 2 that the compiler knows is below 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Axis {
    /// x, index 0.
    X = 0,
    /// y, index 1.
    Y = 1,
    /// z, index 2.
    Z = 2,
}

impl Axis {
    /// The index, 0 to 2.
    #[inline(always)]
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A signed permutation matrix R: column j is `sign[j]` times the unit vector along axis
/// `row[j]`, so (R v)[row[j]] = sign[j] v[j] and (A R)[:, j] = sign[j] A[:, row[j]]. `row` is a
/// permutation of the three axes (every map [`AxisMap::detect`] makes); the products assume it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisMap {
    /// The row of column j's nonzero entry.
    pub row: [Axis; 3],
    /// That entry, ±1.
    pub sign: [f64; 3],
}

impl AxisMap {
    /// The identity (no relabelling).
    pub const IDENTITY: AxisMap = AxisMap { row: [Axis::X, Axis::Y, Axis::Z], sign: [1.0; 3] };

    /// The map of `r` when each entry is within [`SNAP`] of 0 or ±1 and each row and column has
    /// exactly one entry near ±1; `None` otherwise (a general rotation).
    pub fn detect(r: &Matrix3<f64>) -> Option<AxisMap> {
        let mut row = [Axis::X; 3];
        let mut sign = [0.0; 3];
        let mut used = [false; 3];
        for j in 0..3 {
            let mut found = None;
            for i in 0..3 {
                let x = r[(i, j)];
                if (x.abs() - 1.0).abs() <= SNAP {
                    if found.is_some() {
                        return None;
                    }
                    found = Some((i, x.signum()));
                } else if !(x.abs() <= SNAP) {
                    return None;
                }
            }
            let (i, s) = found?;
            if used[i] {
                return None;
            }
            used[i] = true;
            row[j] = [Axis::X, Axis::Y, Axis::Z][i];
            sign[j] = s;
        }
        Some(AxisMap { row, sign })
    }

    /// The matrix itself (exact 0 and ±1 entries).
    pub fn matrix(&self) -> Matrix3<f64> {
        let mut m = Matrix3::zeros();
        for j in 0..3 {
            m[(self.row[j].index(), j)] = self.sign[j];
        }
        m
    }

    /// Columns `row[0]`, `row[1]`, `row[2]` of `a`, chosen by value, not by an indexed load: in a
    /// chain of [`AxisMap::place_turn`] steps the parent pose then stays in registers, and the
    /// choice of one of the six permutations, the same for a joint on every call, is a predicted
    /// branch instead of a store-to-load round trip on the dependency chain (measured on the
    /// Sawyer: ≈ 8 ns per step with the indexed load, ≈ 3.6 ns chosen by value;
    /// benches/README.md). The arms assume a permutation, as every map from `detect` is.
    #[inline(always)]
    fn columns(&self, a: &Matrix3<f64>) -> [[f64; 3]; 3] {
        let c = a.as_slice();
        let cols = [[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]];
        use Axis::{X, Y};
        match (self.row[0], self.row[1]) {
            (X, Y) => [cols[0], cols[1], cols[2]],
            (X, _) => [cols[0], cols[2], cols[1]],
            (Y, X) => [cols[1], cols[0], cols[2]],
            (Y, _) => [cols[1], cols[2], cols[0]],
            (_, X) => [cols[2], cols[0], cols[1]],
            _ => [cols[2], cols[1], cols[0]],
        }
    }

    /// A·R: column j of A at `row[j]`, times `sign[j]`. No arithmetic but the signs.
    #[inline(always)]
    pub fn right_mul(&self, a: &Matrix3<f64>) -> Matrix3<f64> {
        let sc = |v: [f64; 3], s: f64| [v[0] * s, v[1] * s, v[2] * s];
        let [x, y, z] = self.columns(a);
        let (x, y, z) = (sc(x, self.sign[0]), sc(y, self.sign[1]), sc(z, self.sign[2]));
        Matrix3::new(x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2])
    }

    /// T_{s,p} X Rot_z(θ) for a placement X whose rotation is this map, from the parent frame
    /// `t` = (R, p), X's translation `x` and (s, c) = (sin θ, cos θ): with a, b, w the columns
    /// `row[0]`, `row[1]`, `row[2]` of R, the rotation is [c σ₀a + s σ₁b, c σ₁b − s σ₀a, σ₂w] and
    /// the translation R x + p. The signs ride on c and s; the products of the turn and of R x
    /// are fused multiply-adds where the build has them ([`crate::math::mul_add`]).
    #[inline(always)]
    pub fn place_turn(&self, t: &Pose, x: &Vector3<f64>, s: f64, c: f64) -> Pose {
        let r = t.rotation.as_slice();
        let [a, b, w] = self.columns(&t.rotation);
        let (ca, sa) = (c * self.sign[0], s * self.sign[0]);
        let (cb, sb) = (c * self.sign[1], s * self.sign[1]);
        let sw = self.sign[2];
        // Written out: `array::map` is not always inlined in this hot loop.
        let c0 = [mul_add(ca, a[0], sb * b[0]), mul_add(ca, a[1], sb * b[1]), mul_add(ca, a[2], sb * b[2])];
        let c1 = [mul_add(cb, b[0], -(sa * a[0])), mul_add(cb, b[1], -(sa * a[1])), mul_add(cb, b[2], -(sa * a[2]))];
        let c2 = [w[0] * sw, w[1] * sw, w[2] * sw];
        let p = &t.translation;
        // (R x) + p in the batch lanes' order, so that a build without FMA gives their bits.
        let tr = |k: usize| mul_add(r[k + 6], x[2], mul_add(r[k + 3], x[1], r[k] * x[0])) + p[k];
        let tr = [tr(0), tr(1), tr(2)];
        Pose {
            rotation: Matrix3::new(c0[0], c1[0], c2[0], c0[1], c1[1], c2[1], c0[2], c1[2], c2[2]),
            translation: Vector3::new(tr[0], tr[1], tr[2]),
        }
    }

    /// R v: v[j] · sign[j] at position `row[j]`.
    #[inline(always)]
    pub fn apply(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let mut out = [0.0; 3];
        for j in 0..3 {
            out[self.row[j].index()] = v[j] * self.sign[j];
        }
        Vector3::new(out[0], out[1], out[2])
    }
}
