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
//! A model has 1 to [`MAX_DOF`] = 16 independent joints (degrees of freedom), up to
//! [`MAX_JOINTS`] = 32 joints in all (mimic joints included) and up to [`MAX_FRAMES`] frames,
//! stored in fixed-size arrays. We chose a fixed capacity over const generics because the joint
//! count of a URDF is only known at run time and the CLI, the Python wheel and the planners must
//! all handle any chain through one type; loops run to the real counts, so a 7-DoF arm pays for 7
//! joints, and nothing is ever allocated on the heap.
//!
//! # Trees and mimic joints
//! [`Model::new`] builds a serial chain: joint i moves link i, which carries joint i + 1, and the
//! tool rides on the last link. [`Model::new_tree`] builds a *kinematic tree* of 1-DoF joints in
//! topological order: joint i hangs from link `parents[i]` ∈ 0..=i (0 the fixed base, p ≥ 1 the
//! link after joint p − 1), and the tool is rigidly attached to link `tool_link`. This is how a
//! URDF with a branch that moves with the chain (a gripper's second finger) is represented.
//!
//! A joint with [`Joint::mimic`] = `Some(Mimic { master, multiplier, offset })` is not a degree of
//! freedom: θ_i = multiplier·θ_master + offset, so θ̇_i, θ̈_i are multiplier × the master's
//! (URDF `<mimic>`, Pinocchio's `buildModelFromUrdf(.., mimic=True)`). [`Model::dof`] counts the
//! independent joints only: every θ, θ̇, θ̈, τ, each Jacobian's columns and the mass matrix have
//! `dof()` entries; [`Model::joint_count`] is the number of joints in the tree and
//! [`Model::expand_positions`] gives every joint's value (for `/joint_states`).
//!
//! **Where the coupling lives.** With G the joint_count × dof coupling matrix (G_ik = 1 if joint
//! i is DoF k, the multiplier if joint i mimics DoF k, 0 otherwise), every algorithm runs on the
//! full tree at the expanded θ_full = Gθ + offsets, θ̇_full = Gθ̇, θ̈_full = Gθ̈ and is projected
//! back: J = J_full G (jacobian.rs; off-support joints contribute nothing), J̇ = J̇_full G,
//! τ = Gᵀτ_full (rnea.rs, the generalized force of the coupled system by virtual work),
//! M = GᵀM_full G (mass_matrix.rs); forward dynamics solve θ̈ = M⁻¹(τ − b) with this coupled M.
//! G is never formed: the model stores, per joint, the DoF it follows and the multiplier
//! (`dof_of`, `mult`, `offset`), and each recursion accumulates into the DoF-sized result as it
//! goes. The expanded vectors live in fixed arrays on the stack or in [`crate::Data`], so the
//! no-allocation guarantee holds for trees and mimic models too (tests/alloc.rs runs one).
//! Viscous friction acts on each degree of freedom (the actuator), τ_k += η θ̇_k.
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
use crate::placement::AxisMap;
use crate::se3::{Pose, Twist, angular, linear, stack};
use crate::so3::so3_deviation;
use crate::tolerance;
use nalgebra::{Matrix3, Vector3};

/// Most independent joints (degrees of freedom) a model may have.
pub const MAX_DOF: usize = 16;
/// Most joints a model's tree may have, mimic joints included.
pub const MAX_JOINTS: usize = 32;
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

/// A mimic coupling (URDF `<mimic>`): θ = multiplier·θ_master + offset.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(deny_unknown_fields))]
pub struct Mimic {
    /// Index of the master in the model's full joint list ([`Model::all_joints`]); it must be an
    /// independent joint (not itself a mimic). Kinds may differ (URDF allows it).
    pub master: usize,
    /// θ_mimic / θ_master [rad/rad, m/m, rad/m or m/rad].
    pub multiplier: f64,
    /// θ_mimic at θ_master = 0 [rad or m].
    #[cfg_attr(feature = "serde", serde(default))]
    pub offset: f64,
}

/// A joint: its kind, its screw axis S_i in the space frame at the home configuration, limits,
/// and whether it mimics another joint (then it is not a degree of freedom).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(deny_unknown_fields))]
pub struct Joint {
    pub name: Name,
    pub kind: JointKind,
    /// S_i = (ω, v) in {s} at θ = 0 (Eq. 1.10).
    pub screw: Twist,
    #[cfg_attr(feature = "serde", serde(default))]
    pub limits: JointLimits,
    /// `Some` for a mimic joint (see the module docs, "Trees and mimic joints").
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "Option::is_none"))]
    pub mimic: Option<Mimic>,
}

impl Joint {
    /// A revolute joint with space screw axis `screw`.
    pub fn revolute(name: &str, screw: Twist) -> Joint {
        Joint { name: Name::new(name), kind: JointKind::Revolute, screw, limits: JointLimits::NONE, mimic: None }
    }
    /// A prismatic joint with space screw axis `screw` = (0, v̂).
    pub fn prismatic(name: &str, screw: Twist) -> Joint {
        Joint { name: Name::new(name), kind: JointKind::Prismatic, screw, limits: JointLimits::NONE, mimic: None }
    }
    /// The same joint with limits.
    pub fn with_limits(mut self, limits: JointLimits) -> Joint {
        self.limits = limits;
        self
    }
    /// The same joint mimicking joint `master`: θ = multiplier·θ_master + offset.
    pub fn with_mimic(mut self, master: usize, multiplier: f64, offset: f64) -> Joint {
        self.mimic = Some(Mimic { master, multiplier, offset });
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
    /// The link it moves with: 0 is the fixed base, i ∈ 1..=joint_count the link after joint i.
    pub link: usize,
    /// Its pose in {s} at θ = 0 (M_sj of Eq. 5.9).
    pub home: Pose,
}

/// A validated serial chain or kinematic tree (see the module docs). Immutable; all computation
/// goes through a [`crate::Data`].
///
/// With feature `serde` a model is written as its spec (joints, links, tool home pose, tool name,
/// the frames added with [`Model::add_frame`], and for a tree its parents and tool link) and read
/// back through [`Model::new_tree`], so an invalid document is a deserialization error, never an
/// invalid model.
#[derive(Clone, Debug)]
pub struct Model {
    /// Degrees of freedom (independent joints).
    pub(crate) n: usize,
    /// Joints in the tree.
    pub(crate) nj: usize,
    pub(crate) joints: [Joint; MAX_JOINTS],
    pub(crate) links: [Link; MAX_JOINTS],
    /// Joint i hangs from link parents[i] ∈ 0..=i.
    pub(crate) parents: [usize; MAX_JOINTS],
    pub(crate) tool_link: usize,
    pub(crate) tool_home: Pose,
    pub(crate) tool_name: Name,
    pub(crate) frames: [Frame; MAX_FRAMES],
    pub(crate) n_frames: usize,
    // Derived once, used by every algorithm.
    /// The independent joints, contiguous (what [`Model::joints`] returns).
    pub(crate) dof_joints: [Joint; MAX_DOF],
    /// The tree index of DoF k.
    pub(crate) dof_joint: [usize; MAX_DOF],
    /// The DoF joint i follows (its own for an independent joint), its multiplier and offset.
    pub(crate) dof_of: [usize; MAX_JOINTS],
    pub(crate) mult: [f64; MAX_JOINTS],
    pub(crate) offset: [f64; MAX_JOINTS],
    /// Bit j of support[i]: joint j lies on the path from the base to link i + 1 (j = i too).
    pub(crate) support: [u32; MAX_JOINTS],
    /// Bit j of dof_mask[k]: joint j follows DoF k.
    pub(crate) dof_mask: [u32; MAX_DOF],
    /// A plain serial chain without mimic joints (what [`Model::new`] builds).
    pub(crate) serial: bool,
    pub(crate) body_screws: [Twist; MAX_JOINTS],
    pub(crate) joint_home: [Pose; MAX_JOINTS],
    pub(crate) x_rel: [Pose; MAX_JOINTS],
    /// The rotation of x_rel[i] as a signed permutation, when it is one ([`crate::placement`]).
    pub(crate) x_axes: [Option<AxisMap>; MAX_JOINTS],
    /// `Some` with every placement's map when the model is a serial chain of revolute joints
    /// whose placements after the first all relabel axes (the Sawyer's): forward kinematics
    /// then runs one straight loop of [`AxisMap::place_turn`] steps.
    pub(crate) axis_chain: Option<[AxisMap; MAX_JOINTS]>,
    pub(crate) tool_in_joint: Pose,
    /// The rotation of tool_in_joint as a signed permutation, when it is one.
    pub(crate) tool_axes: Option<AxisMap>,
    pub(crate) inertia_j: [SpatialInertia; MAX_JOINTS],
    pub(crate) frame_in_joint: [Pose; MAX_FRAMES],
}

const NO_JOINT: Joint = Joint {
    name: Name::EMPTY,
    kind: JointKind::Revolute,
    screw: Twist::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    limits: JointLimits::NONE,
    mimic: None,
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
    /// Builds and validates a serial chain from its joints (space screws at home), one link per
    /// joint (link i moves with joint i) and the tool home pose M, the tool riding on the last
    /// link. Link CG frames become frames `0..joint_count` of the model, named after the links.
    /// Same as [`Model::new_tree`] with parents `[0, 1, …, n − 1]` and tool link n; a joint may
    /// still mimic an earlier one.
    ///
    /// # Errors
    /// [`Error::DofOutOfRange`], [`Error::TooManyJoints`], [`Error::SizeMismatch`] (links ≠
    /// joints), [`Error::BadMimic`], [`Error::NotUnitAxis`], [`Error::NonZeroPitch`],
    /// [`Error::NotSe3`], [`Error::BadMass`], [`Error::InertiaNotPositiveDefinite`],
    /// [`Error::InertiaTriangle`], [`Error::BadLimits`].
    pub fn new(joints: &[Joint], links: &[Link], tool_home: Pose) -> Result<Model> {
        let mut parents = [0; MAX_JOINTS];
        let n = joints.len().min(MAX_JOINTS);
        for (i, p) in parents[..n].iter_mut().enumerate() {
            *p = i;
        }
        Model::new_tree(joints, &parents[..n], links, tool_home, joints.len())
    }

    /// Builds and validates a kinematic tree (module docs, "Trees and mimic joints"): joint i
    /// hangs from link `parents[i]` ∈ 0..=i (0 = fixed base, p ≥ 1 = the link after joint p − 1),
    /// link i + 1 moves with joint i, and the tool, with home pose `tool_home` in {s}, rides on
    /// link `tool_link` ∈ 0..=joints.len(). Joints with [`Joint::mimic`] are not degrees of freedom.
    ///
    /// # Errors
    /// As [`Model::new`], plus [`Error::BadParent`] and [`Error::NoSuchLink`] (tool link).
    pub fn new_tree(
        joints: &[Joint],
        parents: &[usize],
        links: &[Link],
        tool_home: Pose,
        tool_link: usize,
    ) -> Result<Model> {
        let nj = joints.len();
        if nj == 0 {
            return Err(Error::DofOutOfRange { dof: 0, max: MAX_DOF });
        }
        if nj > MAX_JOINTS {
            return Err(Error::TooManyJoints { joints: nj, max: MAX_JOINTS });
        }
        let n = joints.iter().filter(|j| j.mimic.is_none()).count();
        if n == 0 || n > MAX_DOF {
            return Err(Error::DofOutOfRange { dof: n, max: MAX_DOF });
        }
        if links.len() != nj {
            return Err(Error::SizeMismatch { what: "links", expected: nj, got: links.len() });
        }
        if parents.len() != nj {
            return Err(Error::SizeMismatch { what: "parents", expected: nj, got: parents.len() });
        }
        for (i, &p) in parents.iter().enumerate() {
            if p > i {
                return Err(Error::BadParent { joint: i, parent: p });
            }
        }
        if tool_link > nj {
            return Err(Error::NoSuchLink { link: tool_link });
        }
        for (i, j) in joints.iter().enumerate() {
            if let Some(mm) = j.mimic {
                let why = if mm.master >= nj {
                    Some("the master does not exist")
                } else if mm.master == i {
                    Some("a joint cannot mimic itself")
                } else if joints[mm.master].mimic.is_some() {
                    Some("the master is itself a mimic joint; give its own master and compose the multipliers")
                } else if !mm.multiplier.is_finite() || !mm.offset.is_finite() {
                    Some("the multiplier and offset must be finite numbers")
                } else {
                    None
                };
                if let Some(why) = why {
                    return Err(Error::BadMimic { joint: i, master: mm.master, why });
                }
            }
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
            nj,
            joints: [NO_JOINT; MAX_JOINTS],
            links: [NO_LINK; MAX_JOINTS],
            parents: [0; MAX_JOINTS],
            tool_link,
            tool_home,
            tool_name: Name::new("tool"),
            frames: [NO_FRAME; MAX_FRAMES],
            n_frames: 0,
            dof_joints: [NO_JOINT; MAX_DOF],
            dof_joint: [0; MAX_DOF],
            dof_of: [0; MAX_JOINTS],
            mult: [1.0; MAX_JOINTS],
            offset: [0.0; MAX_JOINTS],
            support: [0; MAX_JOINTS],
            dof_mask: [0; MAX_DOF],
            serial: tool_link == nj,
            body_screws: [Twist::zeros(); MAX_JOINTS],
            joint_home: [Pose::IDENTITY; MAX_JOINTS],
            x_rel: [Pose::IDENTITY; MAX_JOINTS],
            x_axes: [None; MAX_JOINTS],
            axis_chain: None,
            tool_in_joint: Pose::IDENTITY,
            tool_axes: None,
            inertia_j: [SpatialInertia::ZERO; MAX_JOINTS],
            frame_in_joint: [Pose::IDENTITY; MAX_FRAMES],
        };
        m.joints[..nj].copy_from_slice(joints);
        m.links[..nj].copy_from_slice(links);
        m.parents[..nj].copy_from_slice(parents);
        // Re-normalise the axes (validated to 1e-6 above) so that the algorithms see exact units.
        for j in &mut m.joints[..nj] {
            let (w, v) = (angular(&j.screw), linear(&j.screw));
            j.screw = match j.kind {
                JointKind::Revolute => {
                    let w = w / w.norm();
                    stack(&w, &(v - w * w.dot(&v)))
                }
                JointKind::Prismatic => stack(&Vector3::zeros(), &(v / v.norm())),
            };
        }
        // The coupling: DoF k is the k-th independent joint; a mimic follows its master's DoF.
        let mut k = 0;
        for i in 0..nj {
            if m.joints[i].mimic.is_none() {
                m.dof_joints[k] = m.joints[i];
                m.dof_joint[k] = i;
                m.dof_of[i] = k;
                k += 1;
            }
            m.serial &= parents[i] == i && m.joints[i].mimic.is_none();
        }
        for i in 0..nj {
            if let Some(mm) = m.joints[i].mimic {
                m.dof_of[i] = m.dof_of[mm.master];
                m.mult[i] = mm.multiplier;
                m.offset[i] = mm.offset;
            }
            m.dof_mask[m.dof_of[i]] |= 1 << i;
            let p = parents[i];
            m.support[i] = (1 << i) | if p == 0 { 0 } else { m.support[p - 1] };
        }
        let m_inv = tool_home.inverse();
        for i in 0..nj {
            let s = m.joints[i].screw;
            m.body_screws[i] = m_inv.act_twist(&s);
            let (w, v) = (angular(&s), linear(&s));
            let p = parents[i];
            let parent_origin = if p == 0 { Vector3::zeros() } else { m.joint_home[p - 1].translation };
            m.joint_home[i] = match m.joints[i].kind {
                // The point of the axis closest to {s}'s origin: q = ω × v (v = −ω × q).
                JointKind::Revolute => frame_from_axis(&w, w.cross(&v)),
                JointKind::Prismatic => frame_from_axis(&v, parent_origin),
            };
            m.x_rel[i] = if p == 0 { m.joint_home[i] } else { m.joint_home[p - 1].inv_mul(&m.joint_home[i]) };
            // A rotation that only relabels axes is kept exact (snapped), and multiplied as such.
            m.x_axes[i] = AxisMap::detect(&m.x_rel[i].rotation);
            if let Some(a) = &m.x_axes[i] {
                m.x_rel[i].rotation = a.matrix();
            }
            let cg_in_joint = m.joint_home[i].inv_mul(&m.links[i].cg_home);
            m.inertia_j[i] = SpatialInertia::from_cg(m.links[i].mass, &m.links[i].inertia, &cg_in_joint);
        }
        let revolute = m.joints[..nj].iter().all(|j| j.kind == JointKind::Revolute);
        if m.serial && nj > 0 && revolute && m.x_axes[1..nj].iter().all(Option::is_some) {
            let mut axes = [AxisMap::IDENTITY; MAX_JOINTS];
            for i in 1..nj {
                axes[i] = m.x_axes[i].unwrap_or(AxisMap::IDENTITY);
            }
            m.axis_chain = Some(axes);
        }
        m.tool_in_joint = if tool_link == 0 { tool_home } else { m.joint_home[tool_link - 1].inv_mul(&tool_home) };
        m.tool_axes = AxisMap::detect(&m.tool_in_joint.rotation);
        if let Some(a) = &m.tool_axes {
            m.tool_in_joint.rotation = a.matrix();
        }
        for i in 0..nj {
            let (name, home) = (m.links[i].name.with_suffix("_cg"), m.links[i].cg_home);
            m.push_frame(name, i + 1, home)?;
        }
        Ok(m)
    }

    fn push_frame(&mut self, name: Name, link: usize, home: Pose) -> Result<usize> {
        if link > self.nj {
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

    /// Attaches a frame ("virtual point", Eq. 5.9) to link `link` (0 = base, i = after joint i of
    /// the tree) with home pose `home` in {s}; returns its index in [`Model::frames`].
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
        match self.links[..self.nj].iter().position(|l| l.kinematics_only) {
            Some(link) => Err(Error::KinematicsOnly { link, name: self.links[link].name }),
            None => Ok(()),
        }
    }

    /// Renames the tool frame (default "tool").
    pub fn set_tool_name(&mut self, name: &str) {
        self.tool_name = Name::new(name);
    }

    /// Number of degrees of freedom n: the independent joints, the length of every θ, θ̇, θ̈, τ,
    /// the Jacobians' column count and the mass matrix's size.
    #[inline]
    pub fn dof(&self) -> usize {
        self.n
    }
    /// Number of joints in the tree, mimic joints included (≥ [`Model::dof`]).
    #[inline]
    pub fn joint_count(&self) -> usize {
        self.nj
    }
    /// Whether this is a plain serial chain without mimic joints (as [`Model::new`] builds from
    /// joints without mimic couplings): joint i + 1 hangs from link i + 1, the tool on the last.
    #[inline]
    pub fn is_serial(&self) -> bool {
        self.serial
    }
    /// The independent joints (degrees of freedom), in order: entry k is DoF k.
    pub fn joints(&self) -> &[Joint] {
        &self.dof_joints[..self.n]
    }
    /// Every joint of the tree, in topological order (mimic joints included).
    pub fn all_joints(&self) -> &[Joint] {
        &self.joints[..self.nj]
    }
    /// The link joint i hangs from: 0 = the fixed base, p ≥ 1 = the link after joint p − 1.
    pub fn parent(&self, i: usize) -> usize {
        self.parents[i]
    }
    /// The parents of all joints (see [`Model::parent`]).
    pub fn parents(&self) -> &[usize] {
        &self.parents[..self.nj]
    }
    /// The link the tool rides on (0 = base, i = the link after joint i − 1 of the tree).
    pub fn tool_link(&self) -> usize {
        self.tool_link
    }
    /// The DoF index of tree joint `joint`, `None` for a mimic joint (or no such joint).
    pub fn dof_index(&self, joint: usize) -> Option<usize> {
        (joint < self.nj && self.joints[joint].mimic.is_none()).then(|| self.dof_of[joint])
    }
    /// The tree index of DoF `k` (k < dof).
    pub fn dof_joint(&self, k: usize) -> usize {
        self.dof_joint[k]
    }
    /// The DoF tree joint `joint` follows and its coupling (multiplier, offset): (k, 1, 0) for an
    /// independent joint that is DoF k.
    pub fn coupling(&self, joint: usize) -> (usize, f64, f64) {
        (self.dof_of[joint], self.mult[joint], self.offset[joint])
    }
    /// Whether DoF `k` moves link `link` (0 = base): some joint following DoF k lies on the path
    /// from the base to that link. For a serial chain, k < link.
    #[inline]
    pub fn moves(&self, k: usize, link: usize) -> bool {
        link > 0 && link <= self.nj && k < self.n && self.support[link - 1] & self.dof_mask[k] != 0
    }
    /// Every joint's value θ_full = Gθ + offsets from the DoF values `q` into `out`
    /// (`joint_count()` entries; mimic joints get multiplier·θ_master + offset). Never allocates.
    ///
    /// # Errors
    /// [`Error::SizeMismatch`] / [`Error::NonFinite`] for a bad `q` or an `out` of the wrong size.
    pub fn expand_positions(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        crate::error::check_vec("joint positions", q, self.n)?;
        if out.len() != self.nj {
            return Err(Error::SizeMismatch { what: "all joint positions", expected: self.nj, got: out.len() });
        }
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.expand_one(q, i, true);
        }
        Ok(())
    }
    /// θ_full[i] from DoF values (with the offset for positions, without for rates).
    #[inline(always)]
    pub(crate) fn expand_one(&self, q: &[f64], i: usize, positions: bool) -> f64 {
        match self.joints[i].mimic {
            None => q[self.dof_of[i]],
            Some(_) => self.mult[i] * q[self.dof_of[i]] + if positions { self.offset[i] } else { 0.0 },
        }
    }
    /// θ_full (positions) or Gθ̇ (rates) on the stack.
    #[inline]
    pub(crate) fn expand(&self, q: &[f64], positions: bool) -> [f64; MAX_JOINTS] {
        let mut out = [0.0; MAX_JOINTS];
        for (i, o) in out[..self.nj].iter_mut().enumerate() {
            *o = self.expand_one(q, i, positions);
        }
        out
    }
    /// Space screw axis S of DoF k (Eq. 1.13–1.14), k in 0..dof: the screw of its own joint (for
    /// a mimic model the Jacobian column also has the mimic joints' screws; see
    /// [`Model::all_joints`]).
    pub fn space_screw(&self, k: usize) -> Twist {
        self.dof_joints[k].screw
    }
    /// Body screw axis B = Ad_{M⁻¹} S (Eq. 1.9) of DoF k's own joint.
    pub fn body_screw(&self, k: usize) -> Twist {
        self.body_screws[self.dof_joint[k]]
    }
    /// The tool home pose M (Eq. 1.15).
    pub fn tool_home(&self) -> &Pose {
        &self.tool_home
    }
    /// The tool frame's name.
    pub fn tool_name(&self) -> &str {
        self.tool_name.as_str()
    }
    /// All frames: the link CG frames first (indices 0..joint_count), then added virtual points.
    pub fn frames(&self) -> &[Frame] {
        &self.frames[..self.n_frames]
    }
    /// The index of the frame named `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames().iter().position(|f| f.name.as_str() == name)
    }
    /// The links, one per tree joint: link i + 1 (entry i) moves with joint i.
    pub fn links(&self) -> &[Link] {
        &self.links[..self.nj]
    }
    /// The spatial inertia G_i of link i in its CG frame: diag(I_b, m·1) (Eq. 3.3).
    pub fn spatial_inertia_cg(&self, i: usize) -> SpatialInertia {
        SpatialInertia { mass: self.links[i].mass, h: Vector3::zeros(), i_o: self.links[i].inertia }
    }
    /// M_{p,i}: the home pose of CG frame i seen from the CG frame of the link joint i hangs from
    /// ({s} for the base), and for i = joint_count the tool seen from its link's CG frame: for a
    /// serial chain MR's `Mlist` (n + 1 entries).
    pub fn relative_cg_home(&self, i: usize) -> Pose {
        let link = if i == self.nj { self.tool_link } else { self.parents[i] };
        let prev = if link == 0 { Pose::IDENTITY } else { self.links[link - 1].cg_home };
        let next = if i == self.nj { self.tool_home } else { self.links[i].cg_home };
        prev.inv_mul(&next)
    }
    /// Whether `q` has `dof()` entries, each within its joint's position limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.n && q.iter().zip(self.joints()).all(|(x, j)| *x >= j.limits.lower && *x <= j.limits.upper)
    }
    /// The total mass of all links [kg].
    pub fn total_mass(&self) -> f64 {
        self.links().iter().map(|l| l.mass).sum()
    }
    /// The joint frames at θ = 0 in {s}, one per tree joint: frame i has its origin on joint i's
    /// axis (the foot of the parent's origin) and z along the axis (what URDF export writes as
    /// joint origins).
    pub fn joint_home(&self, i: usize) -> &Pose {
        &self.joint_home[i]
    }
    /// Joint frame i seen from the joint frame of its parent link ({s} for the base) at θ = 0.
    pub fn joint_relative_home(&self, i: usize) -> &Pose {
        &self.x_rel[i]
    }
    /// The tool frame seen from the joint frame of the tool's link at θ = 0.
    pub fn tool_in_joint(&self) -> &Pose {
        &self.tool_in_joint
    }
    /// The rotation of [`Model::joint_relative_home`] `(i)` as a signed permutation, when it is
    /// one (to within [`crate::placement::SNAP`]; the stored rotation is then exact): the case
    /// the hot paths multiply without arithmetic ([`crate::placement`]).
    pub fn joint_placement_axes(&self, i: usize) -> Option<&AxisMap> {
        self.x_axes.get(i).and_then(Option::as_ref)
    }
    /// The same for [`Model::tool_in_joint`].
    pub fn tool_placement_axes(&self) -> Option<&AxisMap> {
        self.tool_axes.as_ref()
    }
}
