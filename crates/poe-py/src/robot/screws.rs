//! `Robot.from_screws`: a robot from Modern Robotics' arrays (S, M, Mlist, Glist), as the
//! `modern_robotics` package describes a chain.

use super::{Robot, check_finite};
use crate::convert::{array, matrix3, opt_array, pose_from_slice};
use crate::errors::{self, core, guard};
use nalgebra::{Matrix3, Vector3};
use poe_core::se3::Twist;
use poe_core::{Joint, JointLimits, Link, MAX_DOF, Model, Pose, tolerance};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// See `Robot.from_screws` (the class docs): S (n, 6), M (4, 4), Mlist (n + 1, 4, 4), Glist
/// (n, 6, 6), joint limits (n, 2) or (n, 4), joint names, the robot's name.
#[allow(non_snake_case)]
pub(super) fn from_screws(
    S: &Bound<'_, PyAny>,
    M: Option<&Bound<'_, PyAny>>,
    Mlist: Option<&Bound<'_, PyAny>>,
    Glist: Option<&Bound<'_, PyAny>>,
    joint_limits: Option<&Bound<'_, PyAny>>,
    joint_names: Option<Vec<String>>,
    name: &str,
) -> PyResult<Robot> {
    guard(|| {
        let s = array(S, "S")?;
        if s.ndim() != 2 || s.shape()[1] != 6 {
            return Err(s.shape_error("(n, 6)"));
        }
        let n = s.shape()[0];
        if n == 0 || n > MAX_DOF {
            return Err(errors::invalid_model(format!("a chain must have 1 to {MAX_DOF} joints, S has {n} rows")));
        }
        check_finite(&s)?;
        let given_tool = match opt_array(M, "M")? {
            Some(m) => {
                let m = m.expect(&[4, 4])?;
                check_finite(&m)?;
                Some(pose_from_slice(m.slice(), "M").map_err(errors::as_invalid_model)?)
            }
            None => None,
        };
        let names = match joint_names {
            Some(v) if v.len() != n => {
                return Err(PyValueError::new_err(format!("joint_names: expected {n} names, got {}", v.len())));
            }
            Some(v) => v,
            None => (1..=n).map(|i| format!("joint{i}")).collect(),
        };
        let mut limits = vec![JointLimits::NONE; n];
        if let Some(l) = opt_array(joint_limits, "joint_limits")? {
            let w = match l.shape() {
                [r, 2] if *r == n => 2,
                [r, 4] if *r == n => 4,
                _ => return Err(l.shape_error(&format!("({n}, 2) or ({n}, 4)"))),
            };
            for (i, row) in l.slice().chunks(w).enumerate() {
                limits[i].lower = row[0];
                limits[i].upper = row[1];
                if w == 4 {
                    limits[i].velocity = row[2];
                    limits[i].effort = row[3];
                }
            }
        }
        let mut joints = Vec::with_capacity(n);
        for (i, row) in s.slice().chunks(6).enumerate() {
            let screw = Twist::from_row_slice(row);
            let w = Vector3::new(row[0], row[1], row[2]);
            let j = if w.norm() <= tolerance::UNIT_AXIS {
                Joint::prismatic(&names[i], screw)
            } else {
                Joint::revolute(&names[i], screw)
            };
            joints.push(j.with_limits(limits[i]));
        }
        let (links, tool): (Vec<Link>, Pose) = match (opt_array(Mlist, "Mlist")?, opt_array(Glist, "Glist")?) {
            (None, None) => {
                let Some(tool) = given_tool else {
                    return Err(PyValueError::new_err("M (the tool home pose) is needed when Mlist is not given"));
                };
                let links = (1..=n).map(|i| Link::new(&format!("link{i}"), 1.0, tool, Matrix3::identity())).collect();
                (links, tool)
            }
            (Some(ml), Some(gl)) => {
                let ml = ml.expect(&[n + 1, 4, 4])?;
                let gl = gl.expect(&[n, 6, 6])?;
                check_finite(&ml)?;
                check_finite(&gl)?;
                let (links, t) = mr_links(ml.slice(), gl.slice(), n)?;
                let tool = match given_tool {
                    None => t,
                    Some(tool) => {
                        let dev = (t.to_homogeneous() - tool.to_homogeneous()).abs().max();
                        if dev > 1e-6 {
                            return Err(errors::invalid_model(format!(
                                "M does not equal the product Mlist[0]·…·Mlist[{n}] of the relative CG frames (they differ by {dev:.3e})"
                            )));
                        }
                        tool
                    }
                };
                (links, tool)
            }
            _ => return Err(PyValueError::new_err("give both Mlist and Glist, or neither")),
        };
        let model = Model::new(&joints, &links, tool).map_err(|e| core(&e))?;
        let mut r = poe_ik::Robot::from_model(model, name);
        r.joint_names = names;
        Ok(Robot::new(r))
    })
}

/// The links of Modern Robotics' Mlist (n + 1 relative frames M_{i-1,i}, row-major 4×4 each,
/// finite) and Glist (n spatial inertias, row-major 6×6 each, finite): link i + 1's CG frame is
/// M_01·…·M_{i,i+1} with the mass and inertia of Glist[i]; also returns the whole product, the
/// tool home pose. InvalidModelError for a frame outside SE(3) or an inertia that is not
/// diag(I_b, m·1).
pub(crate) fn mr_links(ml: &[f64], gl: &[f64], n: usize) -> PyResult<(Vec<Link>, Pose)> {
    let mut links = Vec::with_capacity(n);
    let mut t = Pose::IDENTITY;
    for (i, mi) in ml.chunks(16).enumerate() {
        let rel = pose_from_slice(mi, &format!("Mlist[{i}]")).map_err(errors::as_invalid_model)?;
        t = t.mul(&rel);
        if i < n {
            let (mass, inertia) = cg_inertia(&gl[36 * i..36 * (i + 1)], i)?;
            links.push(Link::new(&format!("link{}", i + 1), mass, t, inertia));
        }
    }
    Ok((links, t))
}

/// (m, I_b) of a 6×6 spatial inertia given in a CG frame, which must be diag(I_b, m·1).
fn cg_inertia(g: &[f64], i: usize) -> PyResult<(f64, Matrix3<f64>)> {
    let at = |r: usize, c: usize| g[6 * r + c];
    let mass = at(3, 3);
    let scale = g.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(f64::MIN_POSITIVE);
    let tol = 1e-12 * scale;
    let mut ok = true;
    for r in 0..3 {
        for c in 0..3 {
            ok &= at(r, c + 3).abs() <= tol && at(r + 3, c).abs() <= tol;
            let expect = if r == c { mass } else { 0.0 };
            ok &= (at(r + 3, c + 3) - expect).abs() <= tol;
        }
    }
    if !ok {
        return Err(errors::invalid_model(format!(
            "Glist[{i}] is not a spatial inertia in a CG frame: poe needs G = diag(I_b, m·1) (zero off-diagonal blocks, \
             m times the identity in the lower right)"
        )));
    }
    Ok((mass, matrix3(&[at(0, 0), at(0, 1), at(0, 2), at(1, 0), at(1, 1), at(1, 2), at(2, 0), at(2, 1), at(2, 2)])))
}
