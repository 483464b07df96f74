//! URDF models: load a serial chain from a URDF into a PoE [`Model`],
//! and write a model back out as URDF.
//!
//! # How the XML is read
//!
//! The text goes through a position-aware reader of poe's own (`urdf/xml.rs`): a non-recursive tag scan
//! refuses a nesting deeper than [`MAX_XML_DEPTH`] (256) levels with its line, then roxmltree
//! (non-recursive, DTDs refused, so no entity is expanded) parses it, and the reader builds
//! urdf-rs's own types (`urdf_rs::Robot`, `Link`, `Joint`, …) from that tree, with a side table
//! of the line and column of every link and joint (`xml::Positions`). urdf-rs stays the type
//! vocabulary, but its parser (RustyXML, which gives no positions, recurses per element and
//! panicked on some inputs) no longer runs. Why not keep urdf-rs's parser behind a pre-pass:
//! line numbers and lenient reading (the next issues) need the tree itself, and one reader that
//! both checks and builds keeps every rule in one place. Defaults are those of the URDF
//! specification (<https://wiki.ros.org/urdf/XML>): see `urdf/xml.rs`.
//!
//! Every message says what is wrong and where (the element, its line, the link or joint):
//! an empty text, text that is not XML, a document that ends inside an element (naming it and
//! the line where it opened), a root other than `<robot>`, no `<link>` (an unexpanded xacro
//! file says so), a link or joint name defined twice, a joint whose parent or child link does
//! not exist (with "did you mean"), a link with two parent joints, a cycle of joints
//! (`a → b → c → a`), a non-finite mass or inertia, a negative
//! `<limit velocity>` or `effort`, `lower > upper`, an unknown joint type, and a number that is
//! not one (or not finite, or the wrong count of them).
//!
//! Lenient where urdfdom is: a malformed cosmetic element (`<material>`, `<color>`, `<texture>`
//! without `filename`, `<visual>`) is ignored with a note naming its line. Inertials: a point mass
//! is valid, a triangle inequality broken by ≤ 1e-3 of the trace (rounding) is a note, and an unusable one
//! (negative mass, not positive semidefinite, a larger violation) loads its body with
//! [`poe_core::Link::kinematics_only`] and a note naming the link and line: the dynamics refuse it.
//!
//! `<mimic>`: not supported on the chain yet. A mimic joint on the chain is an **error**: treating
//! it as an independent joint would give plans the robot cannot follow. A mimic joint off the
//! chain is locked like every branch (`urdf/lock.rs`: it follows a locked master; one whose master
//! is on the chain is locked at its offset until mimic support lands, with a note).
//!
//! # How the chain is built
//!
//! Loading picks the chain from a base link to a tip link (default: the root link and the end of
//! the longest chain, counted in movable joints), then for each movable joint i takes the joint
//! frame at θ = 0 in the base frame, T_si, and its axis a (in that frame) to form the space screw
//! S_i = (R a, −R a × p) for revolute and continuous joints, (0, R a) for prismatic ones (MR
//! §4.1.3). Fixed joints are folded in: the inertials of every link rigidly attached to the body
//! after joint i (on the chain or hanging off it through fixed joints, or through movable joints
//! locked at their reference values, as `pinocchio.buildReducedModel` does: `urdf/lock.rs`) are
//! merged into one link with the combined mass, CG and inertia about the combined CG, at the
//! locked configuration. The tool frame is the tip link.
//! Loading allocates; computing on the loaded model does not.
//!
//! Rules a user should know:
//! - `continuous` joints are revolute without position limits; `floating`, `planar` and
//!   `spherical` joints on the chain are an error; branches off the chain through movable joints
//!   are locked and merged (listed in [`LoadedUrdf::notes`] and [`LoadedUrdf::locked`]).
//! - Every inertial counts as given, however light (as in Pinocchio), except one lighter than
//!   [`PLACEHOLDER_MASS`] whose tensor is unusable: that is an exporter's placeholder (the official
//!   Sawyer URDF gives `right_hand` 1e-8 kg with a singular tensor) and is dropped, with a note.
//! - Omitted or zero velocity/effort limits mean "unlimited"; a revolute joint with
//!   lower = upper = 0 (URDF < 1.2 omitted limits) is treated as unlimited too (and noted).
//! - Every link on the chain and every fixed child of it becomes a named frame of the model
//!   (after the link CG frames), so `fk_all` reports them.
//! - The `<collision>` elements of the same links (the chain and its fixed children, as for the
//!   inertials) are listed in [`LoadedUrdf::collisions`], each placed in {s} at θ = 0 and tagged
//!   with the body it moves with; `poe-ik`'s collision checker builds on them.

// `!(x > 0.0)` is deliberate: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[cfg(doc)]
use crate::input::MAX_XML_DEPTH;
use nalgebra::{Matrix3, Vector3};
use poe_core::Error;
use poe_core::se3::{Pose, Twist, stack};
use poe_core::so3::{hat, rpy_to_rotation};
use poe_core::{Joint, JointKind, JointLimits, Link, MAX_DOF, MAX_FRAMES, Model};
pub use poe_ik::robot::LockedJoint;
use std::collections::HashMap;
use std::fmt;
use std::path::Path;

mod checks;
mod export;
mod geometry;
mod lock;
mod mimic;
mod notes;
pub mod srdf;
pub(crate) mod xml;

pub use export::{part_color, to_urdf, to_urdf_display, to_urdf_with_geometry};
use geometry::collision_geometry;
pub use geometry::{CollisionGeometry, robot_geometry, robot_geometry_meshes, robot_geometry_with};
use notes::{BranchInfo, branch_notes, inertia_problem};

/// Inertials with a mass below this \[kg\] and an unusable tensor are dropped as placeholders.
pub const PLACEHOLDER_MASS: f64 = 1e-6;

/// What went wrong while loading a URDF. Messages name the file, link or joint concerned.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read.
    Io { path: String, message: String },
    /// The SRDF given with the URDF could not be read or parsed (`message` names the file and
    /// the line).
    Srdf { message: String },
    /// The text is not a valid URDF document; the message says what is wrong and where (line).
    Parse { message: String },
    /// A link named on the command line (`--base`, `--tip`) does not exist.
    UnknownLink { link: String, known: Vec<String> },
    /// A joint's `<parent>` or `<child>` (`role`) names a link that does not exist.
    MissingLink { joint: String, role: &'static str, link: String, line: usize, known: Vec<String> },
    /// The document defines no `<link>` (`line`: of its `<robot>` element; `xacro`: it uses the
    /// xacro namespace).
    NoLinks { line: usize, xacro: bool },
    /// A link or joint (`kind`) name is defined twice, at these lines.
    Duplicate { kind: &'static str, name: String, lines: (usize, usize) },
    /// A link is the child of two joints (names and lines).
    TwoParents { link: String, joints: [(String, usize); 2] },
    /// The joints form a cycle through these links (the first repeated at the end); `line` is
    /// that of the joint into the first link.
    Cycle { links: Vec<String>, line: usize },
    /// A `<mimic>` (of `joint`, at `line`) that cannot be followed: `reason` says why.
    BadMimic { joint: String, line: usize, reason: String },
    /// Several links have no parent: the base must be chosen (each as "name (line N)").
    AmbiguousRoot { roots: Vec<String> },
    /// A link has two parent joints, or the joints form a loop.
    NotATree { link: String },
    /// The tip is not below the base.
    NoChain { base: String, tip: String },
    /// The chain has no movable joint, or more than [`MAX_DOF`].
    DofOutOfRange { dof: usize },
    /// A joint type poe cannot represent lies on the chain.
    UnsupportedJoint { joint: String, kind: String, line: usize },
    /// A joint's axis is zero or not finite.
    BadAxis { joint: String, line: usize },
    /// A joint named in a lock list does not exist.
    UnknownJoint { joint: String, known: Vec<String> },
    /// A lock cannot be applied: the joint (its line) is on the chain, fixed, multi-DoF, given
    /// twice, or the value is outside its limits (`reason` says which).
    BadLock { joint: String, line: usize, reason: String },
    /// A value is NaN or infinite where a number is required.
    NonFinite { what: String },
    /// The chain failed model validation (e.g. a non-positive-definite inertia); `context` names
    /// the joint or link.
    Model { context: String, error: Error },
}

impl fmt::Display for UrdfError {
    /// One line: control characters from the file (a newline in a name or a value) are escaped.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = Raw(self).to_string();
        if text.contains(char::is_control) {
            let escaped: String = text
                .chars()
                .flat_map(|c| if c.is_control() { c.escape_default().collect() } else { vec![c] })
                .collect();
            f.write_str(&escaped)
        } else {
            f.write_str(&text)
        }
    }
}

/// The message as composed, before control characters are escaped.
struct Raw<'a>(&'a UrdfError);

impl fmt::Display for Raw<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            UrdfError::Io { path, message } => write!(f, "cannot read URDF file {path}: {message}"),
            UrdfError::Srdf { message } => f.write_str(message),
            UrdfError::Parse { message } => f.write_str(message),
            UrdfError::MissingLink { joint, role, link, line, known } => {
                write!(f, "joint '{joint}': the {role} link '{link}' (line {line}) is not defined")?;
                if let Some(best) = closest(link, known) {
                    write!(f, " (did you mean '{best}'?)")?;
                }
                Ok(())
            }
            UrdfError::NoLinks { line, xacro } => {
                write!(f, "defines no links (the <robot> element at line {line} has no <link>)")?;
                if *xacro {
                    f.write_str(
                        " (it is a xacro file: expand it first, e.g. `xacro robot.urdf.xacro | poe … --urdf -`)",
                    )?;
                }
                Ok(())
            }
            UrdfError::Duplicate { kind, name, lines: (a, b) } => {
                write!(f, "{kind} '{name}' is defined twice (lines {a} and {b})")
            }
            UrdfError::TwoParents { link, joints: [(j1, l1), (j2, l2)] } => write!(
                f,
                "link '{link}' has two parent joints, '{j1}' (line {l1}) and '{j2}' (line {l2}); the joints must form a tree"
            ),
            UrdfError::Cycle { links, line } => {
                write!(
                    f,
                    "the joints form a cycle: {} (the joint into '{}' is at line {line})",
                    links.join(" → "),
                    links.first().map_or("", String::as_str)
                )
            }
            UrdfError::BadMimic { joint, line, reason } => {
                write!(f, "joint '{joint}': the <mimic> at line {line} {reason}")
            }
            UrdfError::UnknownLink { link, known } => {
                write!(f, "no link named '{link}' in the URDF")?;
                if let Some(best) = closest(link, known) {
                    write!(f, " (did you mean '{best}'?)")?;
                }
                write!(f, "; links: {}", known.join(", "))
            }
            UrdfError::AmbiguousRoot { roots } => {
                write!(f, "the URDF has several root links ({}); choose one with --base", roots.join(", "))
            }
            UrdfError::NotATree { link } => {
                write!(f, "link '{link}' has more than one parent joint (joints must form a tree)")
            }
            UrdfError::NoChain { base, tip } => write!(f, "link '{tip}' is not below link '{base}'"),
            UrdfError::DofOutOfRange { dof } => {
                write!(f, "the chain has {dof} movable joints; poe supports 1 to {MAX_DOF}")
            }
            UrdfError::UnsupportedJoint { joint, kind, line } => write!(
                f,
                "joint '{joint}' (line {line}) is of type {kind}, which a serial PoE chain cannot represent (supported: revolute, continuous, prismatic, fixed)"
            ),
            UrdfError::BadAxis { joint, line } => {
                write!(f, "joint '{joint}' (line {line}) has a zero or non-finite axis")
            }
            UrdfError::NonFinite { what } => write!(f, "{what} is not a finite number"),
            UrdfError::UnknownJoint { joint, known } => {
                write!(f, "lock: no joint named '{joint}' in the URDF{}", lock::suggestion(joint, known))
            }
            UrdfError::BadLock { joint, line, reason } => write!(f, "lock: joint '{joint}' (line {line}) {reason}"),
            UrdfError::Model { context, error } => write!(f, "{context}: {error}"),
        }
    }
}

impl std::error::Error for UrdfError {}

/// The closest name by edit distance, if reasonably close (for "did you mean").
pub fn closest<'a>(name: &str, candidates: &'a [String]) -> Option<&'a str> {
    fn dist(a: &str, b: &str) -> usize {
        let b: Vec<char> = b.chars().collect();
        let mut prev: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut cur = vec![i + 1; b.len() + 1];
            for (j, cb) in b.iter().enumerate() {
                cur[j + 1] = (prev[j] + usize::from(ca != *cb)).min(prev[j + 1] + 1).min(cur[j] + 1);
            }
            prev = cur;
        }
        prev[b.len()]
    }
    // Bounded work for hostile input: no suggestion for a long name, and only candidates whose
    // length is within the threshold are compared (the distance is at least the difference).
    let n = name.chars().count();
    if n > 256 {
        return None;
    }
    candidates
        .iter()
        .filter(|c| c.chars().count().abs_diff(n) <= (c.len().max(name.len()) / 3).max(2))
        .map(|c| (dist(name, c), c))
        .filter(|(d, c)| *d <= (c.len().max(name.len()) / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.as_str())
}

/// A model loaded from a URDF, with the names and notes of the load.
#[derive(Clone, Debug)]
pub struct LoadedUrdf {
    /// The PoE model of the chain; its space frame is the base link's frame.
    pub model: Model,
    /// The `<robot name>`.
    pub robot_name: String,
    /// Base link (space frame {s}).
    pub base: String,
    /// Tip link (the tool frame).
    pub tip: String,
    /// Names of the movable joints, in chain order.
    pub joint_names: Vec<String>,
    /// Things the loader decided that a user may want to know (locked branches and the mass they
    /// merged, placeholders, ignored cosmetic elements, links loaded for kinematics only).
    pub notes: Vec<String>,
    /// Every movable (one-coordinate) joint of the URDF that is not on the chain, in file order,
    /// at the value it is locked at (for `/joint_states`).
    pub locked: Vec<LockedJoint>,
    /// The collision primitives of every link on the chain and of its fixed children, in file
    /// order within each link (links in the loader's walk order).
    pub collisions: Vec<CollisionPrimitive>,
    /// The `<visual>` and `<collision>` elements of the same links as written (meshes by their
    /// URI, with their colours), for the robot description a viewer draws.
    pub display: poe_ik::display::RobotDisplay,
}

/// One `<collision>` element of a link on the chain (or of a fixed child of one).
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionPrimitive {
    /// The body it moves with, as [`poe_core::Frame::link`]: 0 is the base, i the body after
    /// movable joint i.
    pub link: usize,
    /// The URDF link that carries the element.
    pub name: String,
    /// The primitive's frame (link frame × `<collision><origin>`) in {s} at θ = 0.
    pub home: Pose,
    /// The shape in that frame.
    pub geometry: CollisionGeometry,
}

fn finite3(what: &str, v: &[f64; 3]) -> Result<(), UrdfError> {
    if poe_core::first_non_finite(v).is_none() { Ok(()) } else { Err(UrdfError::NonFinite { what: what.to_string() }) }
}

fn urdf_pose(what: &str, p: &urdf_rs::Pose) -> Result<Pose, UrdfError> {
    finite3(&format!("{what} origin xyz"), &p.xyz.0)?;
    finite3(&format!("{what} origin rpy"), &p.rpy.0)?;
    let [r, pi, y] = p.rpy.0;
    Ok(Pose::new(rpy_to_rotation(r, pi, y), Vector3::from(p.xyz.0)))
}

/// Loads the chain from `base` (default: the root link) to `tip` (default: the end of the
/// longest chain) of the URDF file at `path`.
pub fn load_file(path: impl AsRef<Path>, base: Option<&str>, tip: Option<&str>) -> Result<LoadedUrdf, UrdfError> {
    load_file_with(path, base, tip, &[])
}

/// [`load_file`] with joints off the chain locked at given values (`(joint, value)`, rad or m;
/// the others at 0). The path `-` reads standard input (bounded like every input).
pub fn load_file_with(
    path: impl AsRef<Path>,
    base: Option<&str>,
    tip: Option<&str>,
    lock: &[(String, f64)],
) -> Result<LoadedUrdf, UrdfError> {
    let path = path.as_ref();
    let io = |message| UrdfError::Io { path: path.display().to_string(), message };
    let text = crate::input::read_text(path).map_err(io)?;
    load_str_with(&text, base, tip, lock)
}

struct Body {
    mass: f64,
    // Σ m c and Σ (R I Rᵀ + m(|c|²1 − c cᵀ)) about {s}'s origin in {s} axes.
    first_moment: Vector3<f64>,
    inertia_s: Matrix3<f64>,
    contributors: usize,
    single: Option<(f64, Pose, Matrix3<f64>)>,
    frame: Pose,
}

/// Loads a chain from URDF text; see [`load_file`].
pub fn load_str(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<LoadedUrdf, UrdfError> {
    load_str_with(text, base, tip, &[])
}

/// [`load_str`] with joints off the chain locked at given values; see [`load_file_with`].
pub fn load_str_with(
    text: &str,
    base: Option<&str>,
    tip: Option<&str>,
    lock: &[(String, f64)],
) -> Result<LoadedUrdf, UrdfError> {
    let (mut robot, pos, mut notes) = xml::read(text)?;
    mimic::drop_dangling(&mut robot, &pos, &mut notes);
    let checks::Tree { parent, children, ends } = checks::tree(&robot, &pos)?;
    let names: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
    let index: HashMap<&str, usize> = names.iter().enumerate().map(|(i, n)| (n.as_str(), i)).collect();
    let lookup = |name: &str| -> Result<usize, UrdfError> {
        index.get(name).copied().ok_or_else(|| UrdfError::UnknownLink { link: name.to_string(), known: names.clone() })
    };
    let joint_line = |j: usize| pos.joints.get(j).map_or(0, |p| p.at.line);
    let base_idx = match base {
        Some(b) => lookup(b)?,
        None => {
            let roots: Vec<usize> = (0..names.len()).filter(|&i| parent[i].is_none()).collect();
            match roots.as_slice() {
                [r] => *r,
                [] => return Err(UrdfError::NotATree { link: names.first().cloned().unwrap_or_default() }),
                _ => {
                    let line = |i: usize| pos.links.get(i).map_or(0, |p| p.line);
                    let roots = roots.iter().map(|&i| format!("{} (line {})", names[i], line(i))).collect();
                    return Err(UrdfError::AmbiguousRoot { roots });
                }
            }
        }
    };
    let movable = |j: usize| robot.joints[j].joint_type != urdf_rs::JointType::Fixed;
    // Depth-first walk from the base: home pose of each link below it, movable-joint depth.
    let mut home: Vec<Option<Pose>> = vec![None; names.len()];
    let mut depth = vec![0usize; names.len()];
    let mut total_depth = vec![0usize; names.len()];
    let mut order = Vec::new();
    let mut stack_ = vec![base_idx];
    home[base_idx] = Some(Pose::IDENTITY);
    while let Some(l) = stack_.pop() {
        order.push(l);
        if order.len() > names.len() {
            return Err(UrdfError::NotATree { link: names[l].clone() });
        }
        for &j in &children[l] {
            let joint = &robot.joints[j];
            let c = ends[j].1;
            let t = home[l].unwrap_or_default().mul(&urdf_pose(&format!("joint '{}'", joint.name), &joint.origin)?);
            home[c] = Some(t);
            depth[c] = depth[l] + usize::from(movable(j) && joint.mimic.is_none());
            total_depth[c] = total_depth[l] + 1;
            stack_.push(c);
        }
    }
    let tip_idx = match tip {
        Some(t) => {
            let t = lookup(t)?;
            if home[t].is_none() {
                return Err(UrdfError::NoChain { base: names[base_idx].clone(), tip: names[t].clone() });
            }
            t
        }
        // Longest chain in movable joints that are not mimics, then in all joints (so a fixed
        // flange at the end is the tip); remaining ties go to the earliest link in the file.
        None => (0..names.len())
            .filter(|&l| home[l].is_some())
            .max_by_key(|&l| (depth[l], total_depth[l], std::cmp::Reverse(l)))
            .unwrap_or(base_idx),
    };
    // The chain's joints, base to tip.
    let mut path_joints = Vec::new();
    let mut l = tip_idx;
    while l != base_idx {
        let j = parent[l]
            .ok_or_else(|| UrdfError::NoChain { base: names[base_idx].clone(), tip: names[tip_idx].clone() })?;
        path_joints.push(j);
        l = ends[j].0;
    }
    path_joints.reverse();
    let on_path: Vec<bool> = {
        let mut v = vec![false; robot.joints.len()];
        for &j in &path_joints {
            v[j] = true;
        }
        v
    };
    let mut locks = lock::resolve(&robot, &pos, &on_path, lock)?;
    // What the <mimic> joints become (`urdf/mimic.rs`): joints of the model's tree, or locked.
    let mp = mimic::plan(&robot, &pos, &on_path, &mut locks)?;
    // The locked branch (its top joint) each link belongs to, if any.
    let mut branch_of: Vec<Option<usize>> = vec![None; names.len()];
    // Body index of each link: 0 for the base body, k for the body after the k-th movable joint.
    let mut body_of: Vec<Option<usize>> = vec![None; names.len()];
    body_of[base_idx] = Some(0);
    let mut joints = Vec::new();
    // Per joint of the model's tree: its URDF index and the body it hangs from.
    let (mut tree_urdf, mut parents) = (Vec::new(), Vec::new());
    let mut body_names = vec![names[base_idx].clone()];
    for &l in &order {
        let Some(b) = body_of[l] else { continue };
        for &j in &children[l] {
            let joint = &robot.joints[j];
            let c = ends[j].1;
            // The home pose with locked joints at their values (the tree's joints at 0).
            let origin = urdf_pose(&format!("joint '{}'", joint.name), &joint.origin)?;
            let value = if mp.in_tree[j] { 0.0 } else { mp.chain_locked[j].or(locks.value[j]).unwrap_or(0.0) };
            home[c] = Some(home[l].unwrap_or_default().mul(&origin).mul(&lock::motion(joint, value)));
            branch_of[c] = branch_of[l].or((movable(j) && !on_path[j] && !mp.in_tree[j]).then_some(j));
            if mp.in_tree[j] {
                let kind = match joint.joint_type {
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
                    urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                    ref other => {
                        return Err(UrdfError::UnsupportedJoint {
                            joint: joint.name.clone(),
                            kind: format!("{other:?}").to_lowercase(),
                            line: joint_line(j),
                        });
                    }
                };
                let a = Vector3::from(joint.axis.xyz.0);
                if !(a.norm() > 1e-9) || !a.iter().all(|x| x.is_finite()) {
                    return Err(UrdfError::BadAxis { joint: joint.name.clone(), line: joint_line(j) });
                }
                let t = home[c].unwrap_or_default();
                let w = t.rotation * (a / a.norm());
                let screw: Twist = match kind {
                    JointKind::Revolute => stack(&w, &(-w.cross(&t.translation))),
                    JointKind::Prismatic => stack(&Vector3::zeros(), &w),
                };
                let lim = &joint.limit;
                let inf_if_zero = |x: f64| if x > 0.0 { x } else { f64::INFINITY };
                let (lower, upper) = match joint.joint_type {
                    urdf_rs::JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                    _ if lim.lower == 0.0 && lim.upper == 0.0 => {
                        notes.push(format!(
                            "joint '{}' has no position limits (lower = upper = 0): treated as unlimited",
                            joint.name
                        ));
                        (f64::NEG_INFINITY, f64::INFINITY)
                    }
                    _ => (lim.lower, lim.upper),
                };
                let limits =
                    JointLimits { lower, upper, velocity: inf_if_zero(lim.velocity), effort: inf_if_zero(lim.effort) };
                let mut pj = Joint { name: poe_core::Name::new(&joint.name), kind, screw, limits, mimic: None };
                pj.limits = limits;
                joints.push(pj);
                tree_urdf.push(j);
                parents.push(b);
                body_names.push(names[c].clone());
                body_of[c] = Some(joints.len());
            } else {
                // A fixed joint, or a movable joint locked (`urdf/lock.rs`; a mimic of a locked
                // joint, `urdf/mimic.rs`): the child is rigid with this body.
                body_of[c] = Some(b);
            }
        }
    }
    let tree_names: Vec<String> = tree_urdf.iter().map(|&j| robot.joints[j].name.clone()).collect();
    mimic::couple(&robot, &mp, &on_path, &tree_urdf, &mut joints, &mut notes);
    let joint_names: Vec<String> =
        tree_names.iter().zip(&joints).filter(|(_, j)| j.mimic.is_none()).map(|(n, _)| n.clone()).collect();
    let n = joints.len();
    if joint_names.is_empty() || joint_names.len() > MAX_DOF {
        return Err(UrdfError::DofOutOfRange { dof: joint_names.len() });
    }
    // Merge inertials per body.
    let mut bodies: Vec<Body> = (0..=n)
        .map(|_| Body {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            inertia_s: Matrix3::zeros(),
            contributors: 0,
            single: None,
            frame: Pose::IDENTITY,
        })
        .collect();
    for (k, name) in body_names.iter().enumerate() {
        bodies[k].frame = home[lookup(name)?].unwrap_or_default();
    }
    // Why a body's inertial data is unusable (the dynamics then refuse it), per body.
    let mut unusable: Vec<Vec<String>> = vec![Vec::new(); n + 1];
    // URDF links whose own tensor is not physical, per body: merged all the same, and the body
    // is judged by its merged tensor, which is what the dynamics use (PR2's sensor_mount_link,
    // 0.05 kg with moments (1, 1, 10)e-3, rides on the 36 kg torso).
    let mut suspect: Vec<Vec<String>> = vec![Vec::new(); n + 1];
    let mut branch_mass: Vec<f64> = vec![0.0; robot.joints.len()];
    let mut branch_links: Vec<Vec<usize>> = vec![Vec::new(); robot.joints.len()];
    for &l in &order {
        let Some(b) = body_of[l] else { continue };
        if let Some(r) = branch_of[l] {
            branch_links[r].push(l);
        }
        let inertial = &robot.links[l].inertial;
        let m = inertial.mass.value;
        if !m.is_finite() {
            return Err(UrdfError::NonFinite { what: format!("mass of link '{}'", names[l]) });
        }
        let at = pos.inertials.get(l).copied().flatten().map_or(pos.links.get(l).map_or(0, |p| p.line), |p| p.line);
        if m < 0.0 {
            unusable[b].push(format!("link '{}' (<inertial> at line {at}) has the negative mass {m} kg", names[l]));
            continue;
        }
        if m == 0.0 {
            continue;
        }
        let i = &inertial.inertia;
        let tensor = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        if !tensor.iter().all(|x| x.is_finite()) {
            return Err(UrdfError::NonFinite { what: format!("inertia of link '{}'", names[l]) });
        }
        // A tiny inertial counts as it is (as in Pinocchio) unless its tensor is unusable: then it
        // is an exporter's placeholder (the official Sawyer URDF's `right_hand`, 1e-8 kg with a
        // singular tensor) and is dropped rather than making the body kinematics-only.
        if m < PLACEHOLDER_MASS && poe_core::check_inertia(0, m, &tensor).is_err() {
            notes.push(format!(
                "link '{}': mass {m} kg with an unusable tensor treated as a massless placeholder",
                names[l]
            ));
            continue;
        }
        let excess = poe_core::triangle_excess(&tensor);
        if let Err(e) = poe_core::check_inertia(0, m, &tensor) {
            suspect[b].push(format!("link '{}' (<inertial> at line {at}): {}", names[l], inertia_problem(&e, &tensor)));
        } else if excess > 1e-9 {
            notes.push(format!(
                "link '{}' (<inertial> at line {at}): the principal moments break the triangle inequality by {excess:.1e} of the trace, within the tolerance {:.0e}: accepted",
                names[l],
                poe_core::tolerance::TRIANGLE
            ));
        }
        if let Some(r) = branch_of[l] {
            branch_mass[r] += m;
        }
        let cg =
            home[l].unwrap_or_default().mul(&urdf_pose(&format!("link '{}' inertial", names[l]), &inertial.origin)?);
        let body = &mut bodies[b];
        let c = cg.translation;
        body.mass += m;
        body.first_moment += c * m;
        body.inertia_s += cg.rotation * tensor * cg.rotation.transpose() - hat(&c) * hat(&c) * m;
        body.contributors += 1;
        body.single = Some((m, cg, tensor));
    }
    branch_notes(
        &robot,
        &locks,
        &BranchInfo {
            names: &names,
            body_of: &body_of,
            body_names: &body_names,
            ends: &ends,
            mass: &branch_mass,
            links: &branch_links,
            base: base_idx,
        },
        &mut notes,
    );
    if bodies[0].mass > 0.0 {
        notes.push(format!(
            "{:.4} kg fixed to the base link '{}' (including branches off the fixed base) does not affect the joint dynamics",
            bodies[0].mass, names[base_idx]
        ));
    }
    for why in unusable[0].iter().chain(&suspect[0]) {
        notes.push(format!("{why}: ignored (rides on the fixed base)"));
    }
    let mut links = Vec::with_capacity(n);
    for k in 1..=n {
        let b = &bodies[k];
        let lname = &body_names[k];
        let link = match (b.contributors, b.single) {
            _ if !unusable[k].is_empty() => {
                notes.push(format!(
                    "link '{lname}' is loaded for kinematics only (fk, jacobian and ik work; dynamics refuse it): {}",
                    unusable[k].join("; ")
                ));
                Link::kinematics_only(lname, b.frame)
            }
            (0, _) => Link::massless(lname, b.frame),
            (1, Some((m, cg, tensor))) => Link::new(lname, m, cg, tensor),
            _ => {
                let c = b.first_moment / b.mass;
                let r = b.frame.rotation;
                // About the combined CG: I_c = I_o + m[c]², then into the body frame's axes.
                let i_c_s = b.inertia_s + hat(&c) * hat(&c) * b.mass;
                let i_c = r.transpose() * i_c_s * r;
                let i_c = (i_c + i_c.transpose()) * 0.5;
                Link::new(lname, b.mass, Pose::new(r, c), i_c)
            }
        };
        // The body as the dynamics see it (its merged tensor) decides.
        let link = match poe_core::check_inertia(k - 1, link.mass, &link.inertia) {
            Err(e) if !link.kinematics_only => {
                let mut why = suspect[k].clone();
                if b.contributors > 1 {
                    why.push(format!("the merged inertia: {}", inertia_problem(&e, &link.inertia)));
                }
                notes.push(format!(
                    "link '{lname}' is loaded for kinematics only (fk, jacobian and ik work; dynamics refuse it): {}",
                    why.join("; ")
                ));
                Link::kinematics_only(lname, b.frame)
            }
            _ => {
                for why in &suspect[k] {
                    notes.push(format!(
                        "{why}; merged into link '{lname}', whose inertia as a whole is physical: accepted"
                    ));
                }
                link
            }
        };
        links.push(link);
    }
    let tool = home[tip_idx].unwrap_or_default();
    let tool_link = body_of[tip_idx].unwrap_or(n);
    let mut model = Model::new_tree(&joints, &parents, &links, tool, tool_link).map_err(|error| {
        let context = match error {
            Error::NotUnitAxis { joint, .. }
            | Error::NonZeroPitch { joint, .. }
            | Error::BadLimits { joint }
            | Error::BadMimic { joint, .. } => {
                format!("joint '{}'", tree_names.get(joint).cloned().unwrap_or_default())
            }
            Error::BadMass { link, .. }
            | Error::InertiaNotPositiveDefinite { link, .. }
            | Error::InertiaTriangle { link } => {
                format!(
                    "link '{}' (merged with its fixed children)",
                    body_names.get(link + 1).cloned().unwrap_or_default()
                )
            }
            _ => "URDF chain".to_string(),
        };
        UrdfError::Model { context, error }
    })?;
    model.set_tool_name(&names[tip_idx]);
    let unreachable: Vec<&str> = (0..names.len()).filter(|&l| home[l].is_none()).map(|l| names[l].as_str()).collect();
    if !unreachable.is_empty() && base.is_none() {
        notes.push(format!(
            "links not connected to the root '{}' were ignored: {}",
            names[base_idx],
            unreachable.join(", ")
        ));
    }
    // Link frames of the chain and their fixed children as named frames.
    for &l in &order {
        let Some(b) = body_of[l] else { continue };
        if model.frames().len() == MAX_FRAMES {
            notes.push(format!("more than {MAX_FRAMES} frames: link frames after '{}' are not listed", names[l]));
            break;
        }
        model
            .add_frame(&names[l], b, home[l].unwrap_or_default())
            .map_err(|error| UrdfError::Model { context: format!("link '{}'", names[l]), error })?;
    }
    // Collision primitives of the same links, placed like the inertials.
    let mut collisions = Vec::new();
    for &l in &order {
        let Some(b) = body_of[l] else { continue };
        for c in &robot.links[l].collision {
            let origin = urdf_pose(&format!("link '{}' collision", names[l]), &c.origin)?;
            collisions.push(CollisionPrimitive {
                link: b,
                name: names[l].clone(),
                home: home[l].unwrap_or_default().mul(&origin),
                geometry: collision_geometry(&names[l], &c.geometry)?,
            });
        }
    }
    // What a viewer draws: the visual and collision elements of the same links as written.
    let color_of = |m: &Option<urdf_rs::Material>| -> Option<[f64; 4]> {
        let m = m.as_ref()?;
        let rgba = match &m.color {
            Some(c) => c.rgba.0,
            None => robot.materials.iter().find(|r| r.name == m.name)?.color.as_ref()?.rgba.0,
        };
        poe_core::first_non_finite(&rgba).is_none().then_some(rgba)
    };
    let mut display = poe_ik::display::RobotDisplay::default();
    for &l in &order {
        let Some(b) = body_of[l] else { continue };
        let at = |origin: &urdf_rs::Pose, what: &str| urdf_pose(&format!("link '{}' {what}", names[l]), origin);
        for v in &robot.links[l].visual {
            let shape = at(&v.origin, "visual").and_then(|o| Ok((o, collision_geometry(&names[l], &v.geometry)?)));
            match shape {
                Ok((origin, geometry)) => display.visuals.push(poe_ik::display::LinkShape {
                    link: b,
                    name: names[l].clone(),
                    home: home[l].unwrap_or_default().mul(&origin),
                    geometry,
                    color: color_of(&v.material),
                }),
                Err(e) => notes.push(format!("link '{}': a <visual> is not drawn ({e})", names[l])),
            }
        }
    }
    display.collisions = collisions
        .iter()
        .map(|c| poe_ik::display::LinkShape {
            link: c.link,
            name: c.name.clone(),
            home: c.home,
            geometry: c.geometry.clone(),
            color: None,
        })
        .collect();
    let locked = (0..robot.joints.len())
        .filter_map(|j| {
            let joint = &robot.joints[j];
            let value = mp.chain_locked[j].or(locks.value[j]).unwrap_or(0.0);
            ((!on_path[j] || mp.chain_locked[j].is_some()) && !mp.in_tree[j] && lock::one_dof(&joint.joint_type))
                .then(|| LockedJoint { name: joint.name.clone(), value })
        })
        .collect();
    Ok(LoadedUrdf {
        locked,
        model,
        robot_name: robot.name,
        base: names[base_idx].clone(),
        tip: names[tip_idx].clone(),
        joint_names,
        notes,
        collisions,
        display,
    })
}
