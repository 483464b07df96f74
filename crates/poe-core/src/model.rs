//! The chain model: screw axes, home poses, limits and inertias, validated once on construction.
//!
//! A model holds what the dissertation's PoE formulation needs (§1.3, §3.1.1):
//! - the space screw axes S_i of Eq. 1.13–1.14 and the body axes B_i = Ad_{M⁻¹} S_i of Eq. 1.9;
//! - the tool home pose M (Eq. 1.15) and the home poses M_si of the link CG frames (Eq. 5.2–5.5)
//!   and of extra "virtual points" attached to a link (Eq. 5.9, 6.2);
//! - each link's mass and rotational inertia about its CG (G_i = diag(I_b, m·1), Eq. 3.3);
//! - position, velocity and effort limits per joint.
//!
//! # Capacity
//! A model has 1 to [`MAX_DOF`] = 16 joints and up to [`MAX_FRAMES`] frames, stored in fixed-size
//! arrays. We chose a fixed capacity over const generics because the joint count of a URDF is
//! only known at run time and the CLI, the Python wheel and the planners must all handle any
//! chain through one type; loops run to the real `dof()`, so a 7-DoF arm pays for 7 joints, and
//! nothing is ever allocated on the heap.
//!
//! # Internal joint frames
//! On construction each joint i gets a frame {j_i} whose z axis is the joint axis and whose
//! origin lies on it (for a revolute joint). Then e^{[S_i]θ} = J_i Rot_z(θ) J_i⁻¹, and the product
//! of Eq. 1.7 regroups exactly into T_sb(θ) = J_1 Rot_z(θ_1) X_12 Rot_z(θ_2) ⋯ Rot_z(θ_n) J_n⁻¹M
//! with constant X_{i−1,i} = J_{i−1}⁻¹J_i. This is the same product, evaluated with a cheap
//! rotation per joint instead of a general matrix exponential; the inertias are re-expressed in
//! these frames once, so the dynamics recursions also work with axes along z.

use crate::error::{Error, Result};
use crate::inertia::SpatialInertia;
use crate::name::Name;
use crate::se3::{Pose, Twist, angular, linear, stack};
use crate::so3::so3_deviation;
use crate::tolerance;
use nalgebra::{Matrix3, Vector3};

/// Most joints a chain may have.
pub const MAX_DOF: usize = 16;
/// Most frames (link CG frames plus virtual points) a model may carry.
pub const MAX_FRAMES: usize = 64;

/// The kind of a one-degree-of-freedom joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(rename_all = "kebab-case"))]
pub enum JointKind {
    /// Rotation about a line: S = (ω̂, −ω̂ × q), ‖ω̂‖ = 1, zero pitch. θ in rad.
    Revolute,
    /// Translation along a direction: S = (0, v̂), ‖v̂‖ = 1. θ in m.
    Prismatic,
}

/// Joint limits, in rad (m), rad/s (m/s) and N·m (N). Missing limits are ±∞.
///
/// With feature `serde` each field is a number or `"inf"`/`"-inf"` ([`crate::serde_f64`]), and a
/// field left out of a document is ±∞ (no limit).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(default, deny_unknown_fields))]
pub struct JointLimits {
    /// Lowest position.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub lower: f64,
    /// Highest position.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub upper: f64,
    /// Largest |velocity|.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub velocity: f64,
    /// Largest |effort|.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_f64"))]
    pub effort: f64,
}

impl JointLimits {
    /// No limits at all.
    pub const NONE: JointLimits =
        JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: f64::INFINITY, effort: f64::INFINITY };
}

impl Default for JointLimits {
    fn default() -> Self {
        Self::NONE
    }
}

/// A joint: its kind, its screw axis S_i in the space frame at the home configuration, limits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(deny_unknown_fields))]
pub struct Joint {
    pub name: Name,
    pub kind: JointKind,
    /// S_i = (ω, v) in {s} at θ = 0 (Eq. 1.10).
    pub screw: Twist,
    #[cfg_attr(feature = "serde", serde(default))]
    pub limits: JointLimits,
}

impl Joint {
    /// A revolute joint with space screw axis `screw`.
    pub fn revolute(name: &str, screw: Twist) -> Joint {
        Joint { name: Name::new(name), kind: JointKind::Revolute, screw, limits: JointLimits::NONE }
    }
    /// A prismatic joint with space screw axis `screw` = (0, v̂).
    pub fn prismatic(name: &str, screw: Twist) -> Joint {
        Joint { name: Name::new(name), kind: JointKind::Prismatic, screw, limits: JointLimits::NONE }
    }
    /// The same joint with limits.
    pub fn with_limits(mut self, limits: JointLimits) -> Joint {
        self.limits = limits;
        self
    }
}

/// A link moved by joint i: its mass, its CG frame at home and its inertia about the CG.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(deny_unknown_fields))]
pub struct Link {
    pub name: Name,
    /// m_i [kg]; 0 together with a zero `inertia` makes a massless link.
    pub mass: f64,
    /// M_si: the CG frame's pose in {s} at θ = 0 (Eq. 5.2–5.5).
    pub cg_home: Pose,
    /// Rotational inertia about the CG in the CG frame's axes [kg·m²] (Table 1.2).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_rows"))]
    pub inertia: Matrix3<f64>,
    /// The link's inertial data is unusable (e.g. a URDF tensor that is not positive
    /// semidefinite): it is stored massless, kinematics work, and every dynamics entry point
    /// refuses the model with [`Error::KinematicsOnly`] naming this link ([`Model::check_dynamics`]).
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "core::ops::Not::not"))]
    pub kinematics_only: bool,
}

impl Link {
    pub fn new(name: &str, mass: f64, cg_home: Pose, inertia: Matrix3<f64>) -> Link {
        Link { name: Name::new(name), mass, cg_home, inertia, kinematics_only: false }
    }
    /// A link without mass (e.g. a URDF link with no `<inertial>`), its frame at `home`.
    pub fn massless(name: &str, home: Pose) -> Link {
        Link { name: Name::new(name), mass: 0.0, cg_home: home, inertia: Matrix3::zeros(), kinematics_only: false }
    }
    /// A link whose inertial data is unusable: massless for every computation, and marked so that
    /// the dynamics refuse the model ([`Model::check_dynamics`]); its frame at `home`. The loader
    /// says why in its notes.
    pub fn kinematics_only(name: &str, home: Pose) -> Link {
        Link { kinematics_only: true, ..Link::massless(name, home) }
    }
}

/// A frame rigidly attached to a link: a link CG frame or a "virtual point" (Eq. 5.9, 6.2).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(deny_unknown_fields))]
pub struct Frame {
    pub name: Name,
    /// The link it moves with: 0 is the fixed base, i ∈ 1..=dof the link after joint i.
    pub link: usize,
    /// Its pose in {s} at θ = 0 (M_sj of Eq. 5.9).
    pub home: Pose,
}

/// A validated serial chain. Immutable; all computation goes through a [`crate::Data`].
///
/// With feature `serde` a model is written as its spec (joints, links, tool home pose, tool name
/// and the frames added with [`Model::add_frame`]) and read back through [`Model::new`], so an
/// invalid document is a deserialization error, never an invalid model.
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) n: usize,
    pub(crate) joints: [Joint; MAX_DOF],
    pub(crate) links: [Link; MAX_DOF],
    pub(crate) tool_home: Pose,
    pub(crate) tool_name: Name,
    pub(crate) frames: [Frame; MAX_FRAMES],
    pub(crate) n_frames: usize,
    // Derived once, used by every algorithm.
    pub(crate) body_screws: [Twist; MAX_DOF],
    pub(crate) joint_home: [Pose; MAX_DOF],
    pub(crate) x_rel: [Pose; MAX_DOF],
    pub(crate) tool_in_joint: Pose,
    pub(crate) inertia_j: [SpatialInertia; MAX_DOF],
    pub(crate) frame_in_joint: [Pose; MAX_FRAMES],
}

const NO_JOINT: Joint = Joint {
    name: Name::EMPTY,
    kind: JointKind::Revolute,
    screw: Twist::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    limits: JointLimits::NONE,
};
const NO_LINK: Link = Link {
    name: Name::EMPTY,
    mass: 0.0,
    cg_home: Pose::IDENTITY,
    inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    kinematics_only: false,
};
const NO_FRAME: Frame = Frame { name: Name::EMPTY, link: 0, home: Pose::IDENTITY };

/// A unit vector perpendicular to the unit vector `z`, chosen deterministically.
fn perpendicular(z: &Vector3<f64>) -> Vector3<f64> {
    let a = if z.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let x = a - z * z.dot(&a);
    x / x.norm()
}

/// A frame with z axis `z` (unit) and origin `o`.
fn frame_from_axis(z: &Vector3<f64>, o: Vector3<f64>) -> Pose {
    let x = perpendicular(z);
    let y = z.cross(&x);
    Pose::new(Matrix3::from_columns(&[x, y, *z]), o)
}

fn check_pose(which: &'static str, index: usize, t: &Pose) -> Result<()> {
    let dev = so3_deviation(&t.rotation);
    let finite = t.translation.iter().all(|x| x.is_finite());
    if !(dev <= tolerance::ROTATION) || !finite {
        return Err(Error::NotSe3 { which, index, deviation: if finite { dev } else { f64::INFINITY } });
    }
    Ok(())
}

/// Checks a link's mass and rotational inertia about its CG: mass finite and ≥ 0 (0 only with a
/// zero tensor); the tensor symmetric (to 1e-9 of its largest entry) and positive semidefinite
/// (smallest eigenvalue ≥ −([`tolerance::SEMIDEFINITE`] × trace + [`tolerance::INERTIA_ABS`])), so a
/// point mass (zero tensor, or one of rounding noise) or a
/// thin rod is accepted; and its principal moments within the triangle inequality
/// I₁ + I₂ ≥ I₃ to [`tolerance::TRIANGLE`] × trace (Featherstone 2008, §2.14; urdfdom checks
/// nothing, Pinocchio accepts any tensor).
///
/// # Errors
/// [`Error::BadMass`], [`Error::InertiaNotPositiveDefinite`], [`Error::InertiaTriangle`] (with
/// link index `link`).
pub fn check_inertia(link: usize, mass: f64, i: &Matrix3<f64>) -> Result<()> {
    if !mass.is_finite() || mass < 0.0 || !i.iter().all(|x| x.is_finite()) {
        return Err(Error::BadMass { link, mass });
    }
    if mass == 0.0 {
        if i.iter().all(|&x| x == 0.0) {
            return Ok(());
        }
        return Err(Error::BadMass { link, mass });
    }
    let sym = (i - i.transpose()).abs().max();
    let scale = i.abs().max().max(f64::MIN_POSITIVE);
    if sym > 1e-9 * scale {
        return Err(Error::InertiaNotPositiveDefinite { link, min_eigenvalue: f64::NAN });
    }
    let eig = i.symmetric_eigenvalues();
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let tol = tolerance::SEMIDEFINITE * (a.abs() + b.abs() + c.abs()) + tolerance::INERTIA_ABS;
    let min = eig.min();
    if !(min >= -tol) {
        return Err(Error::InertiaNotPositiveDefinite { link, min_eigenvalue: min });
    }
    if triangle_excess(i) > tolerance::TRIANGLE {
        return Err(Error::InertiaTriangle { link });
    }
    Ok(())
}

/// How far the principal moments of the symmetric tensor `i` break the triangle inequality,
/// relative to the trace: (I₃ − I₁ − I₂) / (I₁ + I₂ + I₃) for the largest moment I₃, or 0 when
/// I₃ − I₁ − I₂ ≤ [`tolerance::INERTIA_ABS`] (a valid tensor, or one of rounding noise).
pub fn triangle_excess(i: &Matrix3<f64>) -> f64 {
    let eig = i.symmetric_eigenvalues();
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let trace = a.abs() + b.abs() + c.abs();
    if !(trace > 0.0) {
        return 0.0;
    }
    let excess = (c - a - b).max(a - b - c).max(b - a - c);
    if excess <= tolerance::INERTIA_ABS {
        return 0.0;
    }
    excess / trace
}

impl Model {
    /// Builds and validates a model from its joints (space screws at home), one link per joint
    /// (link i moves with joint i) and the tool home pose M. Link CG frames become frames
    /// `0..dof` of the model, named after the links.
    ///
    /// # Errors
    /// [`Error::DofOutOfRange`], [`Error::SizeMismatch`] (links ≠ joints), [`Error::NotUnitAxis`],
    /// [`Error::NonZeroPitch`], [`Error::NotSe3`], [`Error::BadMass`],
    /// [`Error::InertiaNotPositiveDefinite`], [`Error::InertiaTriangle`], [`Error::BadLimits`].
    pub fn new(joints: &[Joint], links: &[Link], tool_home: Pose) -> Result<Model> {
        let n = joints.len();
        if n == 0 || n > MAX_DOF {
            return Err(Error::DofOutOfRange { dof: n, max: MAX_DOF });
        }
        if links.len() != n {
            return Err(Error::SizeMismatch { what: "links", expected: n, got: links.len() });
        }
        for (i, j) in joints.iter().enumerate() {
            let w = angular(&j.screw);
            let v = linear(&j.screw);
            if !j.screw.iter().all(|x| x.is_finite()) {
                return Err(Error::NotUnitAxis { joint: i, norm: f64::NAN });
            }
            match j.kind {
                JointKind::Revolute => {
                    let nw = w.norm();
                    if (nw - 1.0).abs() > tolerance::UNIT_AXIS {
                        return Err(Error::NotUnitAxis { joint: i, norm: nw });
                    }
                    let pitch = w.dot(&v);
                    if pitch.abs() > tolerance::ZERO_PITCH {
                        return Err(Error::NonZeroPitch { joint: i, pitch });
                    }
                }
                JointKind::Prismatic => {
                    let nv = v.norm();
                    if w.norm() > tolerance::UNIT_AXIS || (nv - 1.0).abs() > tolerance::UNIT_AXIS {
                        return Err(Error::NotUnitAxis { joint: i, norm: if w.norm() > 0.0 { w.norm() } else { nv } });
                    }
                }
            }
            let l = &j.limits;
            if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper || !(l.velocity >= 0.0) || !(l.effort >= 0.0) {
                return Err(Error::BadLimits { joint: i });
            }
        }
        check_pose("tool home pose", 0, &tool_home)?;
        for (i, l) in links.iter().enumerate() {
            check_pose("link CG frame", i, &l.cg_home)?;
            check_inertia(i, l.mass, &l.inertia)?;
        }

        let mut m = Model {
            n,
            joints: [NO_JOINT; MAX_DOF],
            links: [NO_LINK; MAX_DOF],
            tool_home,
            tool_name: Name::new("tool"),
            frames: [NO_FRAME; MAX_FRAMES],
            n_frames: 0,
            body_screws: [Twist::zeros(); MAX_DOF],
            joint_home: [Pose::IDENTITY; MAX_DOF],
            x_rel: [Pose::IDENTITY; MAX_DOF],
            tool_in_joint: Pose::IDENTITY,
            inertia_j: [SpatialInertia::ZERO; MAX_DOF],
            frame_in_joint: [Pose::IDENTITY; MAX_FRAMES],
        };
        m.joints[..n].copy_from_slice(joints);
        m.links[..n].copy_from_slice(links);
        // Re-normalise the axes (validated to 1e-6 above) so that the algorithms see exact units.
        for j in &mut m.joints[..n] {
            let (w, v) = (angular(&j.screw), linear(&j.screw));
            j.screw = match j.kind {
                JointKind::Revolute => {
                    let w = w / w.norm();
                    stack(&w, &(v - w * w.dot(&v)))
                }
                JointKind::Prismatic => stack(&Vector3::zeros(), &(v / v.norm())),
            };
        }
        let m_inv = tool_home.inverse();
        let mut prev_origin = Vector3::zeros();
        for i in 0..n {
            let s = m.joints[i].screw;
            m.body_screws[i] = m_inv.act_twist(&s);
            let (w, v) = (angular(&s), linear(&s));
            m.joint_home[i] = match m.joints[i].kind {
                // The point of the axis closest to {s}'s origin: q = ω × v (v = −ω × q).
                JointKind::Revolute => frame_from_axis(&w, w.cross(&v)),
                JointKind::Prismatic => frame_from_axis(&v, prev_origin),
            };
            prev_origin = m.joint_home[i].translation;
            m.x_rel[i] = if i == 0 { m.joint_home[0] } else { m.joint_home[i - 1].inv_mul(&m.joint_home[i]) };
            let cg_in_joint = m.joint_home[i].inv_mul(&m.links[i].cg_home);
            m.inertia_j[i] = SpatialInertia::from_cg(m.links[i].mass, &m.links[i].inertia, &cg_in_joint);
        }
        m.tool_in_joint = m.joint_home[n - 1].inv_mul(&tool_home);
        for i in 0..n {
            let (name, home) = (m.links[i].name.with_suffix("_cg"), m.links[i].cg_home);
            m.push_frame(name, i + 1, home)?;
        }
        Ok(m)
    }

    fn push_frame(&mut self, name: Name, link: usize, home: Pose) -> Result<usize> {
        if link > self.n {
            return Err(Error::NoSuchLink { link });
        }
        if self.n_frames == MAX_FRAMES {
            return Err(Error::TooManyFrames { max: MAX_FRAMES });
        }
        check_pose("frame", self.n_frames, &home)?;
        let k = self.n_frames;
        self.frames[k] = Frame { name, link, home };
        self.frame_in_joint[k] = if link == 0 { home } else { self.joint_home[link - 1].inv_mul(&home) };
        self.n_frames += 1;
        Ok(k)
    }

    /// Attaches a frame ("virtual point", Eq. 5.9) to link `link` (0 = base, i = after joint i)
    /// with home pose `home` in {s}; returns its index in [`Model::frames`].
    pub fn add_frame(&mut self, name: &str, link: usize, home: Pose) -> Result<usize> {
        self.push_frame(Name::new(name), link, home)
    }

    /// `Ok` when every link's inertial data is usable; called first by each dynamics entry point
    /// (RNEA and its torque functions, mass matrix, forward dynamics, integrators, energy).
    ///
    /// # Errors
    /// [`Error::KinematicsOnly`] naming the first link built with [`Link::kinematics_only`].
    #[inline]
    pub fn check_dynamics(&self) -> Result<()> {
        match self.links[..self.n].iter().position(|l| l.kinematics_only) {
            Some(link) => Err(Error::KinematicsOnly { link, name: self.links[link].name }),
            None => Ok(()),
        }
    }

    /// Renames the tool frame (default "tool").
    pub fn set_tool_name(&mut self, name: &str) {
        self.tool_name = Name::new(name);
    }

    /// Number of joints n.
    #[inline]
    pub fn dof(&self) -> usize {
        self.n
    }
    /// The joints, in chain order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints[..self.n]
    }
    /// The links, link i moved by joint i.
    pub fn links(&self) -> &[Link] {
        &self.links[..self.n]
    }
    /// Space screw axis S_i (Eq. 1.13–1.14), i in 0..dof.
    pub fn space_screw(&self, i: usize) -> Twist {
        self.joints[i].screw
    }
    /// Body screw axis B_i = Ad_{M⁻¹} S_i (Eq. 1.9).
    pub fn body_screw(&self, i: usize) -> Twist {
        self.body_screws[i]
    }
    /// The tool home pose M (Eq. 1.15).
    pub fn tool_home(&self) -> &Pose {
        &self.tool_home
    }
    /// The tool frame's name.
    pub fn tool_name(&self) -> &str {
        self.tool_name.as_str()
    }
    /// All frames: the link CG frames first (indices 0..dof), then added virtual points.
    pub fn frames(&self) -> &[Frame] {
        &self.frames[..self.n_frames]
    }
    /// The index of the frame named `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames().iter().position(|f| f.name.as_str() == name)
    }
    /// The spatial inertia G_i of link i in its CG frame: diag(I_b, m·1) (Eq. 3.3).
    pub fn spatial_inertia_cg(&self, i: usize) -> SpatialInertia {
        SpatialInertia { mass: self.links[i].mass, h: Vector3::zeros(), i_o: self.links[i].inertia }
    }
    /// M_{i−1,i}: the home pose of CG frame i seen from CG frame i−1 ({s} for i = 0), and for
    /// i = dof the tool seen from the last CG frame, as in MR's `Mlist` (n + 1 entries).
    pub fn relative_cg_home(&self, i: usize) -> Pose {
        let prev = if i == 0 { Pose::IDENTITY } else { self.links[i - 1].cg_home };
        let next = if i == self.n { self.tool_home } else { self.links[i].cg_home };
        prev.inv_mul(&next)
    }
    /// Whether `q` has `dof()` entries, each within its joint's position limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.n && q.iter().zip(self.joints()).all(|(x, j)| *x >= j.limits.lower && *x <= j.limits.upper)
    }
    /// The total mass of the chain [kg].
    pub fn total_mass(&self) -> f64 {
        self.links().iter().map(|l| l.mass).sum()
    }
    /// The joint frames at θ = 0 in {s}: frame i has its origin on joint i's axis (the foot of the
    /// previous origin) and z along the axis (what URDF export writes as joint origins).
    pub fn joint_home(&self, i: usize) -> &Pose {
        &self.joint_home[i]
    }
    /// Joint frame i seen from joint frame i − 1 ({s} for i = 0) at θ = 0.
    pub fn joint_relative_home(&self, i: usize) -> &Pose {
        &self.x_rel[i]
    }
    /// The tool frame seen from the last joint frame at θ = 0.
    pub fn tool_in_joint(&self) -> &Pose {
        &self.tool_in_joint
    }
}
