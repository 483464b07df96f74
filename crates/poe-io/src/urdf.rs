//! URDF models: load a serial chain from a URDF into a PoE [`Model`],
//! and write a model back out as URDF.
//!
//! Loading picks the chain from a base link to a tip link (default: the root link and the end of
//! the longest chain, counted in movable joints), then for each movable joint i takes the joint
//! frame at θ = 0 in the base frame, T_si, and its axis a (in that frame) to form the space screw
//! S_i = (R a, −R a × p) for revolute and continuous joints, (0, R a) for prismatic ones (MR
//! §4.1.3). Fixed joints are folded in: the inertials of every link rigidly attached to the body
//! after joint i (on the chain or hanging off it through fixed joints) are merged into one link
//! with the combined mass, CG and inertia about the combined CG. The tool frame is the tip link.
//! Loading allocates; computing on the loaded model does not.
//!
//! Rules a user should know:
//! - `continuous` joints are revolute without position limits; `floating`, `planar` and
//!   `spherical` joints on the chain are an error; branches off the chain through movable joints
//!   are skipped (listed in [`LoadedUrdf::notes`]).
//! - Inertials lighter than [`PLACEHOLDER_MASS`] are treated as massless placeholders (the
//!   official Sawyer URDF gives `right_hand` 1e-8 kg with a singular tensor).
//! - Omitted or zero velocity/effort limits mean "unlimited"; a revolute joint with
//!   lower = upper = 0 (URDF < 1.2 omitted limits) is treated as unlimited too (and noted).
//! - Every link on the chain and every fixed child of it becomes a named frame of the model
//!   (after the link CG frames), so `fk_all` reports them.
//! - The `<collision>` elements of the same links (the chain and its fixed children, as for the
//!   inertials) are listed in [`LoadedUrdf::collisions`], each placed in {s} at θ = 0 and tagged
//!   with the body it moves with; `poe-ik`'s collision checker builds on them.

// `!(x > 0.0)` is deliberate: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::{Matrix3, Vector3};
use poe_core::Error;
use poe_core::se3::{Pose, Twist, stack};
use poe_core::so3::{hat, rotation_to_rpy, rpy_to_rotation};
use poe_core::{Joint, JointKind, JointLimits, Link, MAX_DOF, MAX_FRAMES, Model};
use poe_ik::collision::{MESH_CAPSULE_RADIUS, Part, PartShape, RobotGeometry, chain_anchors, segment_part};
use std::collections::HashMap;
use std::fmt;
use std::path::Path;

/// Inertials with a mass below this [kg] are ignored as placeholders.
pub const PLACEHOLDER_MASS: f64 = 1e-6;

/// What went wrong while loading a URDF. Messages name the file, link or joint concerned.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read.
    Io { path: String, message: String },
    /// The text is not a valid URDF document.
    Parse { message: String },
    /// A link named on the command line or in a joint does not exist.
    UnknownLink { link: String, known: Vec<String> },
    /// Several links have no parent: the base must be chosen.
    AmbiguousRoot { roots: Vec<String> },
    /// A link has two parent joints, or the joints form a loop.
    NotATree { link: String },
    /// The tip is not below the base.
    NoChain { base: String, tip: String },
    /// The chain has no movable joint, or more than [`MAX_DOF`].
    DofOutOfRange { dof: usize },
    /// A joint type poe cannot represent lies on the chain.
    UnsupportedJoint { joint: String, kind: String },
    /// A joint's axis is zero or not finite.
    BadAxis { joint: String },
    /// A value is NaN or infinite where a number is required.
    NonFinite { what: String },
    /// The chain failed model validation (e.g. a non-positive-definite inertia); `context` names
    /// the joint or link.
    Model { context: String, error: Error },
}

impl fmt::Display for UrdfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UrdfError::Io { path, message } => write!(f, "cannot read URDF file {path}: {message}"),
            UrdfError::Parse { message } => write!(f, "invalid URDF: {message}"),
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
            UrdfError::UnsupportedJoint { joint, kind } => write!(
                f,
                "joint '{joint}' is of type {kind}, which a serial PoE chain cannot represent (supported: revolute, continuous, prismatic, fixed)"
            ),
            UrdfError::BadAxis { joint } => write!(f, "joint '{joint}' has a zero or non-finite axis"),
            UrdfError::NonFinite { what } => write!(f, "{what} is not a finite number"),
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
    candidates
        .iter()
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
    /// Things the loader decided that a user may want to know (skipped branches, placeholders).
    pub notes: Vec<String>,
    /// The collision primitives of every link on the chain and of its fixed children, in file
    /// order within each link (links in the loader's walk order).
    pub collisions: Vec<CollisionPrimitive>,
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

/// A URDF collision shape, centred on its frame (URDF conventions), sizes in metres.
#[derive(Clone, Debug, PartialEq)]
pub enum CollisionGeometry {
    /// `<sphere radius>`.
    Sphere { radius: f64 },
    /// `<box size>`, given here as half the size along x, y, z.
    Box { half_extents: Vector3<f64> },
    /// `<cylinder radius length>`: the axis is the local z, |z| ≤ length / 2.
    Cylinder { radius: f64, length: f64 },
    /// `<capsule radius length>` (a URDF extension): the cylinder part of `length` along the local
    /// z axis, capped by hemispheres of `radius`.
    Capsule { radius: f64, length: f64 },
    /// `<mesh filename>`: not read (the scale is ignored too).
    Mesh { filename: String },
}

fn collision_geometry(link: &str, g: &urdf_rs::Geometry) -> Result<CollisionGeometry, UrdfError> {
    let check = |what: &str, xs: &[f64]| {
        if poe_core::first_non_finite(xs).is_none() {
            Ok(())
        } else {
            Err(UrdfError::NonFinite { what: format!("collision {what} of link '{link}'") })
        }
    };
    Ok(match g {
        urdf_rs::Geometry::Sphere { radius } => {
            check("sphere radius", &[*radius])?;
            CollisionGeometry::Sphere { radius: *radius }
        }
        urdf_rs::Geometry::Box { size } => {
            check("box size", &size.0)?;
            CollisionGeometry::Box { half_extents: Vector3::from(size.0) * 0.5 }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            check("cylinder size", &[*radius, *length])?;
            CollisionGeometry::Cylinder { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            check("capsule size", &[*radius, *length])?;
            CollisionGeometry::Capsule { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Mesh { filename, .. } => CollisionGeometry::Mesh { filename: filename.clone() },
    })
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
    let path = path.as_ref();
    let text =
        crate::input::read_text(path).map_err(|message| UrdfError::Io { path: path.display().to_string(), message })?;
    load_str(&text, base, tip)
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

/// `urdf_rs::read_from_string`, with a panic inside the XML parser turned into a parse error.
///
/// urdf-rs 0.10 (through RustyXML 0.3) panics on some malformed XML instead of returning an error:
/// fuzzing found `<i xmlns=" ":=""/>` ("No namespace prefix bound"). The panic is caught, with a
/// silent panic hook for the duration so that no backtrace reaches the user's terminal.
fn parse_quietly(text: &str) -> Result<Result<urdf_rs::Robot, urdf_rs::UrdfError>, UrdfError> {
    use std::sync::{Arc, Mutex};
    let message = Arc::new(Mutex::new(String::new()));
    let previous = std::panic::take_hook();
    let sink = Arc::clone(&message);
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let text = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "malformed XML".to_string());
        if let Ok(mut m) = sink.lock() {
            *m = text;
        }
    }));
    let result = std::panic::catch_unwind(|| urdf_rs::read_from_string(text));
    std::panic::set_hook(previous);
    result.map_err(|_| {
        let why = message.lock().map(|m| m.clone()).unwrap_or_default();
        UrdfError::Parse { message: format!("the XML parser failed ({why})") }
    })
}

/// Loads a chain from URDF text; see [`load_file`].
pub fn load_str(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<LoadedUrdf, UrdfError> {
    // The XML parser recurses per element: refuse a nesting that would overflow its stack.
    crate::input::check_xml_depth(text).map_err(|message| UrdfError::Parse { message })?;
    let parsed = parse_quietly(text)?;
    let robot = parsed.map_err(|e| UrdfError::Parse { message: e.to_string() })?;
    let names: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
    let index: HashMap<&str, usize> = names.iter().enumerate().map(|(i, n)| (n.as_str(), i)).collect();
    let lookup = |name: &str| -> Result<usize, UrdfError> {
        index.get(name).copied().ok_or_else(|| UrdfError::UnknownLink { link: name.to_string(), known: names.clone() })
    };
    // Parent joint of each link; children of each link.
    let mut parent: Vec<Option<usize>> = vec![None; names.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); names.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        let p = lookup(&joint.parent.link)?;
        let c = lookup(&joint.child.link)?;
        if parent[c].is_some() {
            return Err(UrdfError::NotATree { link: joint.child.link.clone() });
        }
        parent[c] = Some(j);
        children[p].push(j);
    }
    let base_idx = match base {
        Some(b) => lookup(b)?,
        None => {
            let roots: Vec<usize> = (0..names.len()).filter(|&i| parent[i].is_none()).collect();
            match roots.as_slice() {
                [r] => *r,
                [] => return Err(UrdfError::NotATree { link: names.first().cloned().unwrap_or_default() }),
                _ => return Err(UrdfError::AmbiguousRoot { roots: roots.iter().map(|&i| names[i].clone()).collect() }),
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
            let c = lookup(&joint.child.link)?;
            let t = home[l].unwrap_or_default().mul(&urdf_pose(&format!("joint '{}'", joint.name), &joint.origin)?);
            home[c] = Some(t);
            depth[c] = depth[l] + usize::from(movable(j));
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
        // Longest chain in movable joints, then in all joints (so a fixed flange at the end is the
        // tip); remaining ties go to the earliest link in the file.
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
        l = lookup(&robot.joints[j].parent.link)?;
    }
    path_joints.reverse();
    let on_path: Vec<bool> = {
        let mut v = vec![false; robot.joints.len()];
        for &j in &path_joints {
            v[j] = true;
        }
        v
    };
    let mut notes = Vec::new();
    // Body index of each link: 0 for the base body, k for the body after the k-th movable joint.
    let mut body_of: Vec<Option<usize>> = vec![None; names.len()];
    body_of[base_idx] = Some(0);
    let mut joints = Vec::new();
    let mut joint_names = Vec::new();
    let mut body_names = vec![names[base_idx].clone()];
    for &l in &order {
        let Some(b) = body_of[l] else { continue };
        for &j in &children[l] {
            let joint = &robot.joints[j];
            let c = lookup(&joint.child.link)?;
            if on_path[j] && movable(j) {
                let kind = match joint.joint_type {
                    urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
                    urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                    ref other => {
                        return Err(UrdfError::UnsupportedJoint {
                            joint: joint.name.clone(),
                            kind: format!("{other:?}").to_lowercase(),
                        });
                    }
                };
                let a = Vector3::from(joint.axis.xyz.0);
                if !(a.norm() > 1e-9) || !a.iter().all(|x| x.is_finite()) {
                    return Err(UrdfError::BadAxis { joint: joint.name.clone() });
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
                let mut pj = Joint { name: poe_core::Name::new(&joint.name), kind, screw, limits };
                pj.limits = limits;
                joints.push(pj);
                joint_names.push(joint.name.clone());
                body_names.push(names[c].clone());
                body_of[c] = Some(joints.len());
            } else if !movable(j) {
                body_of[c] = Some(b);
            } else {
                notes.push(format!(
                    "skipped the branch at joint '{}' ({:?}) off the chain",
                    joint.name, joint.joint_type
                ));
            }
        }
    }
    let n = joints.len();
    if n == 0 || n > MAX_DOF {
        return Err(UrdfError::DofOutOfRange { dof: n });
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
    for &l in &order {
        let Some(b) = body_of[l] else { continue };
        let inertial = &robot.links[l].inertial;
        let m = inertial.mass.value;
        if !m.is_finite() {
            return Err(UrdfError::NonFinite { what: format!("mass of link '{}'", names[l]) });
        }
        if m < PLACEHOLDER_MASS {
            if m > 0.0 {
                notes.push(format!("link '{}': mass {m} kg treated as a massless placeholder", names[l]));
            }
            continue;
        }
        let i = &inertial.inertia;
        let tensor = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        if !tensor.iter().all(|x| x.is_finite()) {
            return Err(UrdfError::NonFinite { what: format!("inertia of link '{}'", names[l]) });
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
    if bodies[0].mass > 0.0 {
        notes.push(format!(
            "{:.4} kg fixed to the base link '{}' does not affect the joint dynamics",
            bodies[0].mass, names[base_idx]
        ));
    }
    let mut links = Vec::with_capacity(n);
    for k in 1..=n {
        let b = &bodies[k];
        let lname = &body_names[k];
        let link = match (b.contributors, b.single) {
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
        links.push(link);
    }
    let tool = home[tip_idx].unwrap_or_default();
    let mut model = Model::new(&joints, &links, tool).map_err(|error| {
        let context = match error {
            Error::NotUnitAxis { joint, .. } | Error::NonZeroPitch { joint, .. } | Error::BadLimits { joint } => {
                format!("joint '{}'", joint_names.get(joint).cloned().unwrap_or_default())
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
    Ok(LoadedUrdf {
        model,
        robot_name: robot.name,
        base: names[base_idx].clone(),
        tip: names[tip_idx].clone(),
        joint_names,
        notes,
        collisions,
    })
}

fn fmt_vec(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

fn fmt_origin(t: &Pose) -> String {
    let (r, p, y) = rotation_to_rpy(&t.rotation);
    format!("<origin xyz=\"{}\" rpy=\"{} {} {}\"/>", fmt_vec(&t.translation), r, p, y)
}

/// Writes `model` as a URDF document named `robot_name`.
///
/// Link k's frame is poe's internal joint frame k (z along the joint axis, `<axis xyz="0 0 1"/>`),
/// each joint's origin is the home transform between consecutive joint frames, the inertial of
/// link k is its CG frame seen from joint frame k, and the tool is a fixed child link named after
/// [`Model::tool_name`]. Numbers are written in Rust's shortest round-trip form, so loading the
/// result with [`load_str`] reproduces the model to rounding (≈1e-15).
pub fn to_urdf(model: &Model, robot_name: &str) -> String {
    to_urdf_with_geometry(model, robot_name, &RobotGeometry::default())
}

/// [`to_urdf`] with `geometry`'s parts as `<collision>` elements of their links (spheres,
/// cylinders, capsules and boxes, origins in the link frames), so that loading the document with
/// [`load_str`] and [`robot_geometry`] gives the same geometry back (to rounding).
pub fn to_urdf_with_geometry(model: &Model, robot_name: &str, geometry: &RobotGeometry) -> String {
    let collisions = |link: usize| -> String {
        let frame = if link == 0 { Pose::IDENTITY } else { *model.joint_home(link - 1) };
        let mut out = String::new();
        for p in geometry.parts.iter().filter(|p| p.link == link) {
            let shape = match p.shape {
                PartShape::Sphere { radius } => format!("<sphere radius=\"{radius}\"/>"),
                PartShape::Cylinder { radius, half_length } => {
                    format!("<cylinder radius=\"{radius}\" length=\"{}\"/>", 2.0 * half_length)
                }
                PartShape::Capsule { radius, half_length } => {
                    format!("<capsule radius=\"{radius}\" length=\"{}\"/>", 2.0 * half_length)
                }
                PartShape::Cuboid { half_extents } => format!("<box size=\"{}\"/>", fmt_vec(&(half_extents * 2.0))),
            };
            out.push_str(&format!(
                "    <collision name=\"{}\">\n      {}\n      <geometry>{shape}</geometry>\n    </collision>\n",
                p.name,
                fmt_origin(&frame.inv_mul(&p.home))
            ));
        }
        out
    };
    let mut s = String::new();
    s.push_str(&format!(
        "<?xml version=\"1.0\"?>\n<!-- Written by poe-core {} from its PoE model. Twist order (w, v); SI units. -->\n",
        env!("CARGO_PKG_VERSION")
    ));
    s.push_str(&format!("<robot name=\"{robot_name}\">\n"));
    match collisions(0).as_str() {
        "" => s.push_str("  <link name=\"base\"/>\n"),
        c => s.push_str(&format!("  <link name=\"base\">\n{c}  </link>\n")),
    }
    let mut parent = "base".to_string();
    for (i, (joint, link)) in model.joints().iter().zip(model.links()).enumerate() {
        let lname = link.name.as_str().to_string();
        let cg = model.joint_home(i).inv_mul(&link.cg_home);
        s.push_str(&format!("  <link name=\"{lname}\">\n"));
        if link.mass > 0.0 {
            let it = &link.inertia;
            s.push_str(&format!(
                "    <inertial>\n      {}\n      <mass value=\"{}\"/>\n      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>\n",
                fmt_origin(&cg),
                link.mass,
                it[(0, 0)],
                it[(0, 1)],
                it[(0, 2)],
                it[(1, 1)],
                it[(1, 2)],
                it[(2, 2)]
            ));
        }
        s.push_str(&collisions(i + 1));
        s.push_str("  </link>\n");
        let kind = match joint.kind {
            JointKind::Revolute if joint.limits.lower.is_finite() || joint.limits.upper.is_finite() => "revolute",
            JointKind::Revolute => "continuous",
            JointKind::Prismatic => "prismatic",
        };
        let l = &joint.limits;
        let num = |x: f64| {
            if x.is_finite() {
                x.to_string()
            } else if x > 0.0 {
                "1e300".to_string()
            } else {
                "-1e300".to_string()
            }
        };
        // Unlimited velocity/effort are written as 0, which the loader reads back as unlimited.
        let rate = |x: f64| if x.is_finite() { x.to_string() } else { "0".to_string() };
        let position = if kind == "continuous" {
            String::new()
        } else {
            format!("lower=\"{}\" upper=\"{}\" ", num(l.lower), num(l.upper))
        };
        s.push_str(&format!(
            "  <joint name=\"{}\" type=\"{kind}\">\n    {}\n    <parent link=\"{parent}\"/>\n    <child link=\"{lname}\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit {position}effort=\"{}\" velocity=\"{}\"/>\n  </joint>\n",
            joint.name,
            fmt_origin(model.joint_relative_home(i)),
            rate(l.effort),
            rate(l.velocity),
        ));
        parent = lname;
    }
    // A tool frame loaded from a URDF tip that follows a movable joint carries that link's name:
    // give the tool link its own name so the document has no duplicate link.
    let mut tool = model.tool_name().to_string();
    while tool == "base" || model.links().iter().any(|l| l.name.as_str() == tool) {
        tool.push_str("_tool");
    }
    s.push_str(&format!(
        "  <link name=\"{tool}\"/>\n  <joint name=\"{tool}_fixed\" type=\"fixed\">\n    {}\n    <parent link=\"{parent}\"/>\n    <child link=\"{tool}\"/>\n  </joint>\n</robot>\n",
        fmt_origin(model.tool_in_joint())
    ));
    s
}

// ---------------------------------------------------------------------------------------------
// Collision geometry of a loaded URDF, for poe_ik::collision.

/// The collision primitives of a loaded URDF ([`LoadedUrdf::collisions`]). A `<mesh>` is
/// replaced by a capsule of [`MESH_CAPSULE_RADIUS`] along the link (the segment
/// [`RobotGeometry::capsules_along_chain`] uses; one per link however many meshes it has);
/// primitives with a zero or negative size are left out. A URDF without any collision
/// element gives an empty geometry: use [`RobotGeometry::capsules_along_chain`] then.
/// [`robot_geometry_with`] also says what was replaced or left out.
pub fn robot_geometry(loaded: &LoadedUrdf) -> RobotGeometry {
    robot_geometry_with(loaded, MESH_CAPSULE_RADIUS).0
}

/// [`robot_geometry`] with the capsule radius for meshes \[m\], and notes naming
/// each replaced mesh and each primitive left out.
pub fn robot_geometry_with(loaded: &LoadedUrdf, mesh_radius: f64) -> (RobotGeometry, Vec<String>) {
    let model = &loaded.model;
    let anchors = chain_anchors(model);
    let mut parts = Vec::new();
    let mut notes = Vec::new();
    let mut meshed = vec![false; model.dof() + 1];
    for c in &loaded.collisions {
        let shape = match &c.geometry {
            CollisionGeometry::Sphere { radius } => PartShape::Sphere { radius: *radius },
            CollisionGeometry::Box { half_extents } => PartShape::Cuboid { half_extents: *half_extents },
            CollisionGeometry::Cylinder { radius, length } => {
                PartShape::Cylinder { radius: *radius, half_length: length / 2.0 }
            }
            CollisionGeometry::Capsule { radius, length } => {
                PartShape::Capsule { radius: *radius, half_length: length / 2.0 }
            }
            CollisionGeometry::Mesh { filename } => {
                if c.link < meshed.len() && !meshed[c.link] {
                    meshed[c.link] = true;
                    // Link k (≥ 1) runs from anchor k to anchor k + 1; the base from {s}'s
                    // origin to anchor 1.
                    let (a, b) = if c.link == 0 {
                        (Vector3::zeros(), anchors[0])
                    } else {
                        (anchors[c.link - 1], anchors[c.link])
                    };
                    parts.push(segment_part(c.name.clone(), c.link, a, b, mesh_radius));
                    notes.push(format!(
                        "link '{}': mesh '{filename}' replaced by a capsule of radius {mesh_radius} m along the link",
                        c.name
                    ));
                }
                continue;
            }
        };
        if !shape.is_valid() {
            notes.push(format!("link '{}': collision {shape:?} has a non-positive size; left out", c.name));
            continue;
        }
        parts.push(Part { name: c.name.clone(), link: c.link, home: c.home, shape });
    }
    (RobotGeometry { parts }, notes)
}
