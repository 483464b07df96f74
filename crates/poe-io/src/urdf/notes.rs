//! The loader's notes on what it decided: the locked branches (joint, value, links and kg merged
//! onto which link; branches off the fixed base apart) and why an inertial is unusable.

use super::lock;
use nalgebra::Matrix3;
use poe_core::Error;

/// What is wrong with an inertial, in words (for notes).
pub(crate) fn inertia_problem(e: &Error, tensor: &Matrix3<f64>) -> String {
    match e {
        Error::InertiaTriangle { .. } => format!(
            "the principal moments break the triangle inequality by {:.1e} of the trace (tolerance {:.0e})",
            poe_core::triangle_excess(tensor),
            poe_core::tolerance::TRIANGLE
        ),
        Error::InertiaNotPositiveDefinite { min_eigenvalue, .. } if min_eigenvalue.is_nan() => {
            "the inertia tensor is not symmetric".to_string()
        }
        Error::InertiaNotPositiveDefinite { min_eigenvalue, .. } => {
            format!(
                "the inertia tensor is not positive semidefinite (smallest principal moment {min_eigenvalue:e} kg·m²)"
            )
        }
        Error::BadMass { mass, .. } => format!("mass {mass} kg with a non-zero tensor"),
        other => other.to_string(),
    }
}

/// The loader's tables a branch note needs.
pub(crate) struct BranchInfo<'a> {
    pub names: &'a [String],
    pub body_of: &'a [Option<usize>],
    pub body_names: &'a [String],
    pub ends: &'a [(usize, usize)],
    pub mass: &'a [f64],
    pub links: &'a [Vec<usize>],
    pub base: usize,
}

/// One note per locked branch (its top joint, its value, the links and kg it merged and onto
/// which link), branches off the fixed base listed apart, then the nested locked joints; and one
/// for each joint not below the base.
pub(crate) fn branch_notes(robot: &urdf_rs::Robot, locks: &lock::Locks, t: &BranchInfo, notes: &mut Vec<String>) {
    let describe = |j: usize| {
        let joint = &robot.joints[j];
        let v = locks.value[j].unwrap_or(0.0);
        let how = if locks.given[j] {
            "given"
        } else if matches!(locks.role[j], Some(lock::Role::MimicOfChain { .. })) {
            "its value with the chain at 0"
        } else if joint.mimic.is_some() {
            "its <mimic> of the locked joint"
        } else {
            "default"
        };
        let mut s = if lock::one_dof(&joint.joint_type) {
            format!(
                "joint '{}' ({}) locked at {v} {} ({how})",
                joint.name,
                format!("{:?}", joint.joint_type).to_lowercase(),
                lock::unit(&joint.joint_type)
            )
        } else {
            format!(
                "joint '{}' ({}) locked at its neutral pose",
                joint.name,
                format!("{:?}", joint.joint_type).to_lowercase()
            )
        };
        if let Some(lock::Role::MimicOfChain { master }) = locks.role[j] {
            s.push_str(&format!(" (a mimic of '{}' on the chain, held still as asked)", robot.joints[master].name));
        }
        s
    };
    let mut off_base = Vec::new();
    let mut nested = Vec::new();
    for j in 0..robot.joints.len() {
        // Only the movable joints off the chain have a lock value.
        if locks.value[j].is_none() {
            continue;
        }
        let (p, _) = t.ends[j];
        let Some(b) = t.body_of[p] else {
            if robot.joints[j].joint_type != urdf_rs::JointType::Fixed {
                notes.push(format!(
                    "joint '{}' is not below the base link '{}': not part of the model (reported at {} in /joint_states)",
                    robot.joints[j].name,
                    t.names[t.base],
                    locks.value[j].unwrap_or(0.0)
                ));
            }
            continue;
        };
        if t.links[j].is_empty() {
            // Not a branch top: a locked joint inside another locked branch.
            nested.push(describe(j));
            continue;
        }
        let count = t.links[j].len();
        let what = format!("{count} link{}, {:.4} kg", if count == 1 { "" } else { "s" }, t.mass[j]);
        if b == 0 {
            off_base.push(format!("{} (branch at link '{}': {what})", describe(j), t.names[p]));
        } else {
            notes.push(format!("{}: its branch ({what}) is merged onto link '{}'", describe(j), t.body_names[b]));
        }
    }
    if !nested.is_empty() {
        notes.push(format!("inside locked branches: {}", nested.join("; ")));
    }
    if !off_base.is_empty() {
        notes.push(format!("off the fixed base, no effect on the chain's dynamics: {}", off_base.join("; ")));
    }
}
