//! URDF `<mimic>` joints as poe_core mimic joints (#15 item 2).
//!
//! A `<mimic joint="m" multiplier="a" offset="b"/>` makes θ = a·θ_m + b (urdfdom's defaults
//! a = 1, b = 0). A chain of mimics (c mimics b, which mimics a) is resolved to its first master,
//! composing the couplings: θ_c = a_c(a_b θ_a + b_b) + b_c. Then, with the chain chosen:
//! - a mimic joint **on** the chain whose master is on the chain becomes a mimic joint of the
//!   model (not a degree of freedom);
//! - a mimic joint **off** the chain whose master is on the chain becomes a moving branch: a
//!   joint of the model's tree that hangs from the body it is attached to, with its subtree's
//!   fixed links merged onto it and the movable non-mimic joints inside it locked
//!   (`urdf/lock.rs`), as Pinocchio's `buildModelFromUrdf(..., mimic=True)` keeps it;
//! - a mimic of a joint off the chain (locked) is locked too, at a·θ_master + b, on the chain or
//!   off it.

use super::UrdfError;
use super::xml::Positions;
use std::collections::{HashMap, HashSet};

/// Drops every `<mimic>` that names no joint of the file, with a note: the joint is then an
/// ordinary joint, as Pinocchio's parser and urdfdom read it (example-robot-data's
/// alex_psyonic_hands names `index_q1` for `Left_index_q1`). Runs before anything looks at the
/// mimics, so the chain, the default tip and the locks all see the same joints.
pub(crate) fn drop_dangling(robot: &mut urdf_rs::Robot, pos: &Positions, notes: &mut Vec<String>) {
    let known: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
    let names: HashSet<String> = known.iter().cloned().collect();
    for (j, joint) in robot.joints.iter_mut().enumerate() {
        let Some(m) = &joint.mimic else { continue };
        if names.contains(&m.joint) {
            continue;
        }
        let line = pos.joints.get(j).and_then(|p| p.mimic).map_or(0, |p| p.line);
        notes.push(format!(
            "joint '{}': the <mimic> at line {line} names '{}', which is not a joint of this URDF{}: ignored, the joint moves on its own",
            joint.name,
            m.joint,
            super::lock::suggestion(&m.joint, &known)
        ));
        joint.mimic = None;
    }
}

/// The resolved coupling of a URDF mimic joint: its first master (a joint without `<mimic>`),
/// multiplier and offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Coupling {
    pub master: usize,
    pub multiplier: f64,
    pub offset: f64,
}

/// The resolved coupling of every joint (`None` for a joint without `<mimic>`).
///
/// # Errors
/// [`UrdfError::BadMimic`] naming the joint and the line of its `<mimic>`: an unknown master (none
/// once [`drop_dangling`] has run), a master that is not revolute, continuous or prismatic, a non-finite multiplier or offset, or a
/// cycle of mimics.
pub(crate) fn resolve(robot: &urdf_rs::Robot, pos: &Positions) -> Result<Vec<Option<Coupling>>, UrdfError> {
    let nj = robot.joints.len();
    let index: HashMap<&str, usize> = robot.joints.iter().enumerate().map(|(i, j)| (j.name.as_str(), i)).collect();
    let line = |j: usize| pos.joints.get(j).and_then(|p| p.mimic).map_or(0, |p| p.line);
    let bad =
        |j: usize, reason: String| UrdfError::BadMimic { joint: robot.joints[j].name.clone(), line: line(j), reason };
    // The immediate master, multiplier and offset of each mimic joint.
    let mut direct: Vec<Option<(usize, f64, f64)>> = vec![None; nj];
    for (j, joint) in robot.joints.iter().enumerate() {
        let Some(m) = &joint.mimic else { continue };
        if !super::lock::one_dof(&joint.joint_type) {
            continue;
        }
        let Some(&master) = index.get(m.joint.as_str()) else {
            let known: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
            return Err(bad(
                j,
                format!(
                    "mimics '{}', which is not a joint of this URDF{}",
                    m.joint,
                    super::lock::suggestion(&m.joint, &known)
                ),
            ));
        };
        if !super::lock::one_dof(&robot.joints[master].joint_type) {
            let kind = format!("{:?}", robot.joints[master].joint_type).to_lowercase();
            return Err(bad(
                j,
                format!("mimics '{}', a {kind} joint (a master must be revolute, continuous or prismatic)", m.joint),
            ));
        }
        let (a, b) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
        if !a.is_finite() || !b.is_finite() {
            return Err(bad(j, format!("mimics '{}' with a non-finite multiplier {a} or offset {b}", m.joint)));
        }
        direct[j] = Some((master, a, b));
    }
    let mut out = vec![None; nj];
    for j in 0..nj {
        let Some((mut master, mut a, mut b)) = direct[j] else { continue };
        let mut steps = 0;
        while let Some((next, a2, b2)) = direct[master] {
            // θ = a θ_master + b, θ_master = a2 θ_next + b2.
            b += a * b2;
            a *= a2;
            master = next;
            steps += 1;
            if steps > nj || master == j {
                return Err(bad(
                    j,
                    format!("is part of a cycle of <mimic> joints (through '{}')", robot.joints[master].name),
                ));
            }
        }
        out[j] = Some(Coupling { master, multiplier: a, offset: b });
    }
    Ok(out)
}

/// What each joint becomes once the chain is known.
pub(crate) struct MimicPlan {
    /// The resolved coupling of every `<mimic>` joint ([`resolve`]).
    pub coupling: Vec<Option<Coupling>>,
    /// A joint of the model's tree: a movable chain joint (independent, or a mimic of a chain
    /// joint), or a mimic of a chain joint off the chain (a moving branch).
    pub in_tree: Vec<bool>,
    /// A chain joint that mimics a joint off the chain: fixed at multiplier·value + offset.
    pub chain_locked: Vec<Option<f64>>,
}

/// Decides, for the chain `on_path`, which joints join the model's tree; the moving branches
/// leave `locks` (they are not locked), unless the caller gave them a value.
///
/// # Errors
/// As [`resolve`].
pub(crate) fn plan(
    robot: &urdf_rs::Robot,
    pos: &Positions,
    on_path: &[bool],
    locks: &mut super::lock::Locks,
) -> Result<MimicPlan, UrdfError> {
    let coupling = resolve(robot, pos)?;
    let nj = robot.joints.len();
    let (mut in_tree, mut chain_locked) = (vec![false; nj], vec![None; nj]);
    for j in 0..nj {
        if robot.joints[j].joint_type == urdf_rs::JointType::Fixed {
            continue;
        }
        match (on_path[j], coupling[j]) {
            (true, None) => in_tree[j] = true,
            (true, Some(c)) if on_path[c.master] => in_tree[j] = true,
            (true, Some(c)) => {
                chain_locked[j] = Some(c.multiplier * locks.value[c.master].unwrap_or(0.0) + c.offset);
            }
            (false, Some(c)) if on_path[c.master] && !locks.given[j] => {
                in_tree[j] = true;
                locks.value[j] = None;
                locks.role[j] = None;
            }
            (false, _) => {}
        }
    }
    Ok(MimicPlan { coupling, in_tree, chain_locked })
}

/// Sets the mimic couplings of the tree's joints (`tree_urdf[t]`: URDF index of tree joint t),
/// masters as tree indices, and notes each mimic joint and each chain joint locked by its mimic.
pub(crate) fn couple(
    robot: &urdf_rs::Robot,
    mp: &MimicPlan,
    on_path: &[bool],
    tree_urdf: &[usize],
    joints: &mut [poe_core::Joint],
    notes: &mut Vec<String>,
) {
    let name = |j: usize| robot.joints[j].name.as_str();
    let via = |j: usize, c: &Coupling| match &robot.joints[j].mimic {
        Some(m) if m.joint != name(c.master) => format!(", through its <mimic> of '{}'", m.joint),
        _ => String::new(),
    };
    for (t, &j) in tree_urdf.iter().enumerate() {
        let Some(c) = mp.coupling[j] else { continue };
        let Some(master) = tree_urdf.iter().position(|&u| u == c.master) else { continue };
        joints[t].mimic = Some(poe_core::Mimic { master, multiplier: c.multiplier, offset: c.offset });
        let rule = format!("θ = {}·θ_{} + {}{}", c.multiplier, name(c.master), c.offset, via(j, &c));
        notes.push(if on_path[j] {
            format!("joint '{}' on the chain mimics '{}' ({rule}): a mimic joint, not a degree of freedom", name(j), name(c.master))
        } else {
            format!(
                "joint '{}' mimics '{}' on the chain ({rule}): a branch that moves with it (its links ride on it), not a degree of freedom",
                name(j),
                name(c.master)
            )
        });
    }
    for (j, v) in mp.chain_locked.iter().enumerate() {
        if let (Some(v), Some(c)) = (v, mp.coupling[j]) {
            notes.push(format!(
                "joint '{}' on the chain mimics '{}', which is off the chain and locked: '{}' is locked at {v} {}",
                name(j),
                name(c.master),
                name(j),
                super::lock::unit(&robot.joints[j].joint_type)
            ));
        }
    }
}
