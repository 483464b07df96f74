//! Locking the movable joints off the chain, as `pinocchio.buildReducedModel` does: each such
//! joint is held at a reference value (0 unless the caller gives one, `--lock JOINT=VALUE` /
//! `lock={...}`), so its subtree is rigid, and the loader merges the subtree's inertials onto the
//! chain body it hangs from (parallel-axis theorem, at the locked configuration; see
//! `urdf/mod.rs`). A branch off the fixed base is locked the same way; its mass rides on the base
//! and has no effect on the chain's dynamics.
//!
//! Mimic joints off the chain: a joint that mimics a locked joint takes
//! θ = multiplier·θ_master + offset (URDF `<mimic>`), unless a value is given for it. A joint
//! that mimics a joint **on** the chain ([`Role::MimicOfChain`]) is a moving branch of the
//! model's tree (`urdf/mimic.rs` takes it out of the locks) unless the caller gives it a value.

use super::xml::Positions;
use super::{UrdfError, closest};
use nalgebra::Vector3;
use poe_core::se3::Pose;
use poe_core::so3::exp3_axis_angle;
use std::collections::HashMap;
use urdf_rs::JointType;

/// What an off-chain movable joint is for the loader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    /// Locked at its reference value; its subtree merged onto the chain body (or the base).
    Lock,
    /// A `<mimic>` of joint `master`, which is on the chain.
    MimicOfChain { master: usize },
}

/// The role of the movable joint `j`, which is off the chain (`on_path[k]`: joint k is a chain
/// joint).
pub(crate) fn branch_joint_role(robot: &urdf_rs::Robot, j: usize, on_path: &[bool]) -> Role {
    let master = robot.joints[j].mimic.as_ref().and_then(|m| robot.joints.iter().position(|x| x.name == m.joint));
    match master {
        Some(master) if on_path[master] => Role::MimicOfChain { master },
        _ => Role::Lock,
    }
}

/// Whether joint `j` moves with one coordinate (revolute, continuous, prismatic).
pub(crate) fn one_dof(t: &JointType) -> bool {
    matches!(t, JointType::Revolute | JointType::Continuous | JointType::Prismatic)
}

/// The unit of a joint's position, for notes.
pub(crate) fn unit(t: &JointType) -> &'static str {
    if *t == JointType::Prismatic { "m" } else { "rad" }
}

/// The motion of joint `joint` at position `value` in its own frame (after `<origin>`): a
/// rotation by `value` about the unit axis, or a translation along it; the identity for fixed and
/// multi-DoF joints (locked at their neutral pose).
pub(crate) fn motion(joint: &urdf_rs::Joint, value: f64) -> Pose {
    let a = Vector3::from(joint.axis.xyz.0);
    let n = a.norm();
    if value == 0.0 || !(n > 1e-9) {
        return Pose::IDENTITY;
    }
    let a = a / n;
    match joint.joint_type {
        JointType::Revolute | JointType::Continuous => Pose::new(exp3_axis_angle(&a, value), Vector3::zeros()),
        JointType::Prismatic => Pose::from_translation(a * value),
        _ => Pose::IDENTITY,
    }
}

/// The value a mimic of a chain joint is locked at while mimic support is pending: its value with
/// the chain at θ = 0, i.e. the `<mimic offset>`. The mimic support replaces this path.
pub(crate) fn mimic_of_chain_value(joint: &urdf_rs::Joint) -> f64 {
    joint.mimic.as_ref().and_then(|m| m.offset).unwrap_or(0.0)
}

/// The lock value of every joint (`None` for chain and fixed joints), and the roles.
pub(crate) struct Locks {
    pub value: Vec<Option<f64>>,
    pub role: Vec<Option<Role>>,
    /// Given by the caller (rather than the default or a mimic's rule).
    pub given: Vec<bool>,
}

/// Checks the caller's `lock` list against the URDF and resolves the value of every movable joint
/// off the chain.
///
/// # Errors
/// A lock naming an unknown joint (with "did you mean"), a joint on the chain, a fixed or
/// multi-DoF joint, a joint given twice, a non-finite value, or a value outside the joint's
/// limits (naming joint, value, limits and line).
pub(crate) fn resolve(
    robot: &urdf_rs::Robot,
    pos: &Positions,
    on_path: &[bool],
    lock: &[(String, f64)],
) -> Result<Locks, UrdfError> {
    let nj = robot.joints.len();
    let index: HashMap<&str, usize> = robot.joints.iter().enumerate().map(|(i, j)| (j.name.as_str(), i)).collect();
    let line = |j: usize| pos.joints.get(j).map_or(0, |p| p.at.line);
    let mut given: Vec<Option<f64>> = vec![None; nj];
    for (name, value) in lock {
        let Some(&j) = index.get(name.as_str()) else {
            let known: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
            return Err(UrdfError::UnknownJoint { joint: name.clone(), known });
        };
        let joint = &robot.joints[j];
        let bad = |reason: String| UrdfError::BadLock { joint: name.clone(), line: line(j), reason };
        if given[j].is_some() {
            return Err(bad("is given twice".to_string()));
        }
        if !one_dof(&joint.joint_type) {
            let kind = format!("{:?}", joint.joint_type).to_lowercase();
            return Err(bad(format!(
                "is a {kind} joint: only revolute, continuous and prismatic joints are locked at a value"
            )));
        }
        if on_path[j] {
            return Err(bad("is on the chain (only joints off the chain are locked)".to_string()));
        }
        if !value.is_finite() {
            return Err(bad(format!("has the non-finite value {value}")));
        }
        let (lo, hi) = (joint.limit.lower, joint.limit.upper);
        let limited =
            matches!(joint.joint_type, JointType::Revolute | JointType::Prismatic) && !(lo == 0.0 && hi == 0.0);
        if limited && !(lo <= *value && *value <= hi) {
            let u = unit(&joint.joint_type);
            return Err(bad(format!("value {value} {u} is outside its limits [{lo}, {hi}] {u}")));
        }
        given[j] = Some(*value);
    }
    let movable_off = |j: usize| robot.joints[j].joint_type != JointType::Fixed && !on_path[j];
    let role: Vec<Option<Role>> =
        (0..nj).map(|j| movable_off(j).then(|| branch_joint_role(robot, j, on_path))).collect();
    let mut value: Vec<Option<f64>> = (0..nj).map(|j| movable_off(j).then(|| given[j].unwrap_or(0.0))).collect();
    // A mimic of a locked joint follows its master (one pass per link of a mimic chain).
    for _ in 0..nj {
        let mut changed = false;
        for j in 0..nj {
            if given[j].is_some() || value[j].is_none() {
                continue;
            }
            let v = match role[j] {
                Some(Role::MimicOfChain { .. }) => mimic_of_chain_value(&robot.joints[j]),
                _ => {
                    let Some(m) = &robot.joints[j].mimic else { continue };
                    let Some(&master) = index.get(m.joint.as_str()) else { continue };
                    let Some(vm) = value[master] else { continue };
                    m.multiplier.unwrap_or(1.0) * vm + m.offset.unwrap_or(0.0)
                }
            };
            if value[j] != Some(v) {
                value[j] = Some(v);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    Ok(Locks { value, role, given: given.iter().map(Option::is_some).collect() })
}

/// The did-you-mean of an unknown joint name.
pub(crate) fn suggestion(joint: &str, known: &[String]) -> String {
    closest(joint, known).map(|b| format!(" (did you mean '{b}'?)")).unwrap_or_default()
}
