//! `Robot.to_mr`: the model in Modern Robotics' form (serial chains only).

use crate::convert::{new_array, write_pose};
use crate::errors;
use poe_core::Model;
use pyo3::prelude::*;

/// (Mlist (n+1, 4, 4), Glist, Slist (6, n)) of `model`; `glist` is `Robot.spatial_inertias`.
/// A tree or a model with mimic joints has no such form: InvalidModelError.
#[allow(clippy::type_complexity)]
pub(super) fn to_mr<'py>(
    py: Python<'py>,
    model: &Model,
    glist: Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    if !model.is_serial() {
        return Err(errors::invalid_model(format!(
            "to_mr: Modern Robotics' form describes a serial chain of independent joints; this model has {} joints for {} DoF (a branch or mimic joints)",
            model.joint_count(),
            model.dof()
        )));
    }
    let n = model.dof();
    let mlist = new_array(py, &[n + 1, 4, 4], |o| {
        for i in 0..=n {
            write_pose(&mut o[16 * i..16 * i + 16], &model.relative_cg_home(i));
        }
    });
    let slist = new_array(py, &[6, n], |o| {
        for i in 0..n {
            let s = model.space_screw(i);
            for r in 0..6 {
                o[r * n + i] = s[r];
            }
        }
    });
    Ok((mlist, glist, slist))
}
