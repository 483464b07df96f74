//! The core's error type: small, `Copy`, allocation-free, carrying numbers rather than strings.

use core::fmt;

/// Everything that can go wrong in poe-core. Hot paths only ever return the first two kinds
/// ([`Error::SizeMismatch`], [`Error::NonFinite`]); the rest come from model construction and
/// loading, which validate the model once so that computing on it cannot fail later.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// An input slice had the wrong length: `what` expected `expected` entries, got `got`.
    SizeMismatch { what: &'static str, expected: usize, got: usize },
    /// An input contained NaN or ±∞ at `index`.
    NonFinite { what: &'static str, index: usize },
    /// The model has no joints, or more than [`crate::MAX_DOF`].
    DofOutOfRange { dof: usize, max: usize },
    /// The model's tree has more than [`crate::MAX_JOINTS`] joints (mimic joints included).
    TooManyJoints { joints: usize, max: usize },
    /// Joint `joint` hangs from link `parent`, which is not the base or an earlier joint's link
    /// (a tree's joints must be in topological order: parent ∈ 0..=joint).
    BadParent { joint: usize, parent: usize },
    /// Joint `joint` mimics joint `master`, which is not allowed: `why` says what is wrong.
    BadMimic { joint: usize, master: usize, why: &'static str },
    /// Too many extra frames (link CGs plus virtual points exceed [`crate::MAX_FRAMES`]).
    TooManyFrames { max: usize },
    /// Joint `joint`'s screw axis is not a unit axis (‖ω‖ = 1 for revolute, ω = 0 and ‖v‖ = 1 for
    /// prismatic); `norm` is the offending norm.
    NotUnitAxis { joint: usize, norm: f64 },
    /// Joint `joint` is revolute with non-zero pitch ω·v = `pitch` (screw joints are unsupported).
    NonZeroPitch { joint: usize, pitch: f64 },
    /// A pose given to the model is not in SE(3): its rotation deviates from orthonormal by
    /// `deviation`. `which` names the pose (e.g. "tool home pose", "link CG frame").
    NotSe3 { which: &'static str, index: usize, deviation: f64 },
    /// Link `link` has a non-positive or non-finite mass.
    BadMass { link: usize, mass: f64 },
    /// Link `link`'s rotational inertia is not symmetric positive definite (`min_eigenvalue`).
    InertiaNotPositiveDefinite { link: usize, min_eigenvalue: f64 },
    /// Link `link`'s principal moments violate the triangle inequality I₁ + I₂ ≥ I₃.
    InertiaTriangle { link: usize },
    /// The model has a link whose inertial data is unusable ([`crate::Link::kinematics_only`]):
    /// kinematics work, dynamics are refused. `link` is its index, `name` its name.
    KinematicsOnly { link: usize, name: crate::Name },
    /// Joint `joint`'s limits are inconsistent (lower > upper, or a negative velocity/effort).
    BadLimits { joint: usize },
    /// A frame was attached to link `link`, which does not exist.
    NoSuchLink { link: usize },
    /// The mass matrix was not positive definite during a Cholesky solve (a degenerate model).
    SingularMassMatrix,
    /// A result came out NaN or ±∞ from finite inputs (they overflow f64, e.g. joint velocities
    /// of 1e200 rad/s squared in the Coriolis terms): `what[index]` is the first such entry.
    NonFiniteResult { what: &'static str, index: usize },
}

pub type Result<T> = core::result::Result<T, Error>;

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::SizeMismatch { what, expected, got } => {
                write!(f, "wrong size for {what}: expected {expected} values, got {got}")
            }
            Error::NonFinite { what, index } => {
                write!(f, "{what}[{index}] is not a finite number (NaN or infinity)")
            }
            Error::DofOutOfRange { dof, max } => {
                write!(f, "a chain must have 1 to {max} joints, this one has {dof}")
            }
            Error::TooManyJoints { joints, max } => {
                write!(f, "a model may have at most {max} joints in all (mimic joints included), this one has {joints}")
            }
            Error::BadParent { joint, parent } => write!(
                f,
                "joint {joint} hangs from link {parent}, which comes after it: a tree's joints must be in topological order (parent 0 = base, p = the link of joint p − 1, p ≤ {joint})"
            ),
            Error::BadMimic { joint, master, why } => {
                write!(f, "joint {joint} cannot mimic joint {master}: {why}")
            }
            Error::TooManyFrames { max } => {
                write!(f, "too many frames: at most {max} are supported")
            }
            Error::NotUnitAxis { joint, norm } => write!(
                f,
                "joint {joint}: screw axis is not a unit axis (norm {norm}); revolute joints need ‖ω‖ = 1, prismatic ones ω = 0 and ‖v‖ = 1"
            ),
            Error::NonZeroPitch { joint, pitch } => write!(
                f,
                "joint {joint}: revolute screw axis has non-zero pitch ω·v = {pitch}; only pure rotations are supported"
            ),
            Error::NotSe3 { which, index, deviation } => write!(
                f,
                "{which} {index} is not a rigid transform: its rotation deviates from orthonormal by {deviation}"
            ),
            Error::BadMass { link, mass } => {
                write!(f, "link {link}: mass must be positive and finite, got {mass}")
            }
            Error::InertiaNotPositiveDefinite { link, min_eigenvalue } => write!(
                f,
                "link {link}: rotational inertia is not symmetric positive definite (smallest eigenvalue {min_eigenvalue})"
            ),
            Error::InertiaTriangle { link } => {
                write!(f, "link {link}: principal moments of inertia violate the triangle inequality")
            }
            Error::KinematicsOnly { link, name } => write!(
                f,
                "link '{name}' (link {link}) has unusable inertial data: the model is loaded for kinematics only, and dynamics are refused"
            ),
            Error::BadLimits { joint } => {
                write!(f, "joint {joint}: limits are inconsistent (lower > upper, NaN, or negative velocity/effort)")
            }
            Error::NoSuchLink { link } => write!(f, "link {link} does not exist in this chain"),
            Error::SingularMassMatrix => write!(f, "the mass matrix is not positive definite"),
            Error::NonFiniteResult { what, index } => {
                write!(f, "the result {what}[{index}] is not a finite number: the inputs overflow double precision")
            }
        }
    }
}

impl core::error::Error for Error {}

/// Checks that `x` has `n` finite entries.
#[inline]
pub(crate) fn check_vec(what: &'static str, x: &[f64], n: usize) -> Result<()> {
    if x.len() != n {
        return Err(Error::SizeMismatch { what, expected: n, got: x.len() });
    }
    match first_non_finite(x) {
        Some(index) => Err(Error::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// `Ok(x)` when every entry of the result `x` is finite, else [`Error::NonFiniteResult`].
#[inline]
pub(crate) fn finite_result<'a>(what: &'static str, x: &'a [f64]) -> Result<&'a [f64]> {
    match first_non_finite(x) {
        Some(index) => Err(Error::NonFiniteResult { what, index }),
        None => Ok(x),
    }
}

/// The index of the first NaN or ±∞ in `x`: the one finiteness scan that every input check of
/// poe (core, planners, file readers, the wheel) builds its message on.
#[inline]
pub fn first_non_finite(x: &[f64]) -> Option<usize> {
    // Eight entries at a time without a branch per entry (the test vectorises), and the exact
    // index only once a block has one: a batch's check is then a small part of its cost (the
    // per-entry scan cost ≈ 3 % of a 10 000-configuration `fk_batch`: 19.9 → 19.3 ns per
    // configuration, benches/README.md).
    let mut blocks = x.chunks_exact(8);
    let mut base = 0;
    for block in &mut blocks {
        if !block.iter().fold(true, |ok, v| ok & v.is_finite()) {
            return block.iter().position(|v| !v.is_finite()).map(|i| base + i);
        }
        base += 8;
    }
    blocks.remainder().iter().position(|v| !v.is_finite()).map(|i| base + i)
}

/// Checks that every entry of `x` is finite; [`Error::NonFinite`] names `what` and the index.
#[inline]
pub(crate) fn check_finite(what: &'static str, x: &[f64]) -> Result<()> {
    check_vec(what, x, x.len())
}
