//! The structural checks of a read URDF, before any chain is built: it has links, no name is
//! defined twice, every joint names links that exist, no link has two parent joints, and the
//! joints form no cycle. Each error cites the lines of the elements concerned
//! ([`super::xml::Positions`]).

use super::UrdfError;
use super::xml::Positions;
use std::collections::HashMap;

/// The links' tree: each link's parent joint and child joints (indices into the robot's vectors).
pub(crate) struct Tree {
    pub parent: Vec<Option<usize>>,
    pub children: Vec<Vec<usize>>,
    /// Joint j's parent and child links.
    pub ends: Vec<(usize, usize)>,
}

/// The first name defined twice, with both lines.
fn duplicate<'a>(names: impl Iterator<Item = (&'a str, usize)>) -> Option<(String, usize, usize)> {
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (name, line) in names {
        if let Some(&first) = seen.get(name) {
            return Some((name.to_string(), first, line));
        }
        seen.insert(name, line);
    }
    None
}

/// Checks the structure of `robot` and returns its tree.
///
/// # Errors
/// No link; a link or joint name defined twice; a joint's parent or child link missing; a link
/// with two parent joints; a cycle of joints.
pub(crate) fn tree(robot: &urdf_rs::Robot, pos: &Positions) -> Result<Tree, UrdfError> {
    if robot.links.is_empty() {
        return Err(UrdfError::NoLinks { line: pos.robot.line, xacro: pos.xacro });
    }
    let link_lines = robot.links.iter().zip(&pos.links).map(|(l, p)| (l.name.as_str(), p.line));
    if let Some((name, first, second)) = duplicate(link_lines) {
        return Err(UrdfError::Duplicate { kind: "link", name, lines: (first, second) });
    }
    let joint_lines = robot.joints.iter().zip(&pos.joints).map(|(j, p)| (j.name.as_str(), p.at.line));
    if let Some((name, first, second)) = duplicate(joint_lines) {
        return Err(UrdfError::Duplicate { kind: "joint", name, lines: (first, second) });
    }
    let names: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
    let index: HashMap<&str, usize> = names.iter().enumerate().map(|(i, n)| (n.as_str(), i)).collect();
    let n = names.len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut ends = Vec::with_capacity(robot.joints.len());
    for (j, (joint, jp)) in robot.joints.iter().zip(&pos.joints).enumerate() {
        let find = |role: &'static str, link: &str, line: usize| {
            index.get(link).copied().ok_or_else(|| UrdfError::MissingLink {
                joint: joint.name.clone(),
                role,
                link: link.to_string(),
                line,
                known: names.clone(),
            })
        };
        let p = find("parent", &joint.parent.link, jp.parent.line)?;
        let c = find("child", &joint.child.link, jp.child.line)?;
        if p == c {
            return Err(UrdfError::Cycle { links: vec![names[p].clone(), names[p].clone()], line: jp.at.line });
        }
        if let Some(other) = parent[c] {
            return Err(UrdfError::TwoParents {
                link: names[c].clone(),
                joints: [
                    (robot.joints[other].name.clone(), pos.joints[other].at.line),
                    (joint.name.clone(), jp.at.line),
                ],
            });
        }
        parent[c] = Some(j);
        children[p].push(j);
        ends.push((p, c));
    }
    // With one parent per link, a cycle is a walk up the parents that comes back. Each link is
    // walked once: 0 = not seen, 1 = on the current walk, 2 = done (reaches a root).
    let mut state = vec![0u8; n];
    for start in 0..n {
        let mut walk = Vec::new();
        let mut l = start;
        while state[l] == 0 {
            state[l] = 1;
            walk.push(l);
            match parent[l] {
                Some(j) => l = ends[j].0,
                None => break,
            }
        }
        // The walk stops at a root (still marked 1, but without a parent), at a link already
        // done, or at a link of this walk: a cycle.
        if state[l] == 1 && parent[l].is_some() {
            // The cycle is the part of the walk from l on, walked child → parent: report it
            // parent → child, starting at the link that comes first in the file.
            let from = walk.iter().position(|&x| x == l).unwrap_or(0);
            let mut cycle: Vec<usize> = walk[from..].to_vec();
            cycle.reverse();
            let first = (0..cycle.len()).min_by_key(|&k| cycle[k]).unwrap_or(0);
            cycle.rotate_left(first);
            let mut links: Vec<String> = cycle.iter().map(|&k| names[k].clone()).collect();
            links.push(links[0].clone());
            let line = parent[cycle[0]].and_then(|j| pos.joints.get(j)).map_or(0, |p| p.at.line);
            return Err(UrdfError::Cycle { links, line });
        }
        for &k in &walk {
            state[k] = 2;
        }
    }
    Ok(Tree { parent, children, ends })
}
