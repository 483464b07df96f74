//! Modern Robotics' kinematics, IK and dynamics functions with MR's names and arguments, the
//! compiled half of `poe_py.mr` (which documents their semantics and re-exports them).
//!
//! Each call converts its arrays ([`crate::convert::array`]: NumPy float64 in place, lists and
//! strided arrays read in Rust), checks their shapes, finds the validated poe-core `Model` of
//! its chain in [`chain`]'s cache (built and validated on the first call with those arrays),
//! scales joint values for non-unit screw axes, and calls the library once. Nothing is built
//! or cached on the Python side.
//!
//! Files: this one (kinematics and IK), [`dynamics`] (inverse and forward dynamics, the mass
//! matrix, computed torque), [`chain`] (the model cache and the MR-form validation).

pub mod chain;
mod dynamics;

use crate::convert::{In, array, check_output, new_array, pose_arg, result_error, vec1, write_pose};
use crate::errors::guard;
use crate::ik::map_error;
use chain::{Chain, Form, check_finite, screw_count};
use poe_core::{JacobianView, MAX_DOF};
use poe_ik::ik::{IkError, IkFrame, IkOptions};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A joint vector argument of shape (n,), finite.
pub(crate) fn joints<'py>(obj: &Bound<'py, PyAny>, n: usize, name: &'static str) -> PyResult<In<'py>> {
    let a = array(obj, name)?;
    if a.shape() != [n] {
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape ({n},) for {n} joints, got shape {}",
            crate::convert::fmt_shape(a.shape())
        )));
    }
    check_finite(&a)?;
    Ok(a)
}

/// A (4, 4) pose output, refused if it overflowed (InvalidInputError naming `what`).
fn pose_out<'py>(py: Python<'py>, t: &poe_core::Pose, what: &str) -> PyResult<Bound<'py, PyAny>> {
    let mut o = [0.0; 16];
    write_pose(&mut o, t);
    check_output(&o, 0, what)?;
    Ok(new_array(py, &[4, 4], |a| a.copy_from_slice(&o)))
}

/// A (6, n) Jacobian output, column i scaled by k_i.
fn jacobian_out<'py>(py: Python<'py>, j: &JacobianView<'_>, c: &Chain, what: &str) -> PyResult<Bound<'py, PyAny>> {
    let n = c.dof();
    let mut o = [0.0; 6 * MAX_DOF];
    for r in 0..6 {
        for i in 0..n {
            o[r * n + i] = j[(r, i)] * c.scale[i];
        }
    }
    check_output(&o[..6 * n], 0, what)?;
    Ok(new_array(py, &[6, n], |a| a.copy_from_slice(&o[..6 * n])))
}

fn fk<'py>(
    py: Python<'py>,
    form: Form,
    m: &Bound<'py, PyAny>,
    s: &Bound<'py, PyAny>,
    thetalist: &Bound<'py, PyAny>,
    s_name: &'static str,
) -> PyResult<Bound<'py, PyAny>> {
    let m = array(m, "M")?.expect(&[4, 4])?;
    let s = array(s, s_name)?;
    let n = screw_count(&s)?;
    let th = joints(thetalist, n, "thetalist")?;
    let c = chain::kinematic(form, &s, Some(&m))?;
    let q = c.scaled(th.slice());
    let t = c
        .with_data(|model, d| if form == Form::Body { model.fk_body(&q[..n]) } else { model.fk_space(d, &q[..n]) })
        .map_err(|e| result_error(&e, "T", None))?;
    pose_out(py, &t, "T")
}

/// T = e^{[S_1]θ_1}⋯e^{[S_n]θ_n} M (4, 4) (poe: ``Robot.fk_space``). Slist (6, n) columns
/// (ω, v). Pitched screw joints raise InvalidModelError (poe has revolute and prismatic joints
/// only); non-unit axes are handled by scaling θ.
#[pyfunction]
#[pyo3(name = "FKinSpace")]
#[allow(non_snake_case)]
pub fn fkin_space<'py>(
    py: Python<'py>,
    M: &Bound<'py, PyAny>,
    Slist: &Bound<'py, PyAny>,
    thetalist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| fk(py, Form::Space, M, Slist, thetalist, "Slist"))
}

/// T = M e^{[B_1]θ_1}⋯e^{[B_n]θ_n} (4, 4) (poe: ``Robot.fk_body``, with S_i = Ad_M B_i).
/// Blist (6, n) columns (ω, v) in the end-effector frame. Pitched joints raise
/// InvalidModelError.
#[pyfunction]
#[pyo3(name = "FKinBody")]
#[allow(non_snake_case)]
pub fn fkin_body<'py>(
    py: Python<'py>,
    M: &Bound<'py, PyAny>,
    Blist: &Bound<'py, PyAny>,
    thetalist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| fk(py, Form::Body, M, Blist, thetalist, "Blist"))
}

fn jacobian<'py>(
    py: Python<'py>,
    s: &Bound<'py, PyAny>,
    thetalist: &Bound<'py, PyAny>,
    s_name: &'static str,
    body: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let s = array(s, s_name)?;
    let n = screw_count(&s)?;
    let th = joints(thetalist, n, "thetalist")?;
    // With M = 1 the body axes of the model are its space axes, so one chain serves both.
    let c = chain::kinematic(Form::Screws, &s, None)?;
    let q = c.scaled(th.slice());
    let what = if body { "J_b" } else { "J_s" };
    c.with_data(|model, d| {
        let j = if body { model.jacobian_body(d, &q[..n]) } else { model.jacobian_space(d, &q[..n]) };
        jacobian_out(py, &j.map_err(|e| result_error(&e, what, None))?, &c, what)
    })
}

/// Space Jacobian J_s(θ) (6, n), rows (ω, v) (poe: ``Robot.jacobian_space``). Pitched joints
/// raise InvalidModelError; non-unit axes scale their column.
#[pyfunction]
#[pyo3(name = "JacobianSpace")]
#[allow(non_snake_case)]
pub fn jacobian_space<'py>(
    py: Python<'py>,
    Slist: &Bound<'py, PyAny>,
    thetalist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| jacobian(py, Slist, thetalist, "Slist", false))
}

/// Body Jacobian J_b(θ) (6, n), rows (ω, v) (poe: ``Robot.jacobian_body``). Pitched joints raise
/// InvalidModelError; non-unit axes scale their column.
#[pyfunction]
#[pyo3(name = "JacobianBody")]
#[allow(non_snake_case)]
pub fn jacobian_body<'py>(
    py: Python<'py>,
    Blist: &Bound<'py, PyAny>,
    thetalist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| jacobian(py, Blist, thetalist, "Blist", true))
}

#[allow(clippy::too_many_arguments)]
fn ikin<'py>(
    py: Python<'py>,
    form: Form,
    s: &Bound<'py, PyAny>,
    m: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    thetalist0: &Bound<'py, PyAny>,
    eomg: f64,
    ev: f64,
    s_name: &'static str,
) -> PyResult<(Bound<'py, PyAny>, bool)> {
    let m = array(m, "M")?.expect(&[4, 4])?;
    let s = array(s, s_name)?;
    let n = screw_count(&s)?;
    let seed = joints(thetalist0, n, "thetalist0")?;
    let target = pose_arg(t, "T")?;
    let c = chain::kinematic(form, &s, Some(&m))?;
    let frame = if form == Form::Body { IkFrame::Body } else { IkFrame::Space };
    let opts =
        IkOptions { eps_omega: eomg, eps_v: ev, restarts: 0, respect_limits: false, frame, ..IkOptions::default() };
    opts.validate(&c.model).map_err(|e| map_error(e, false))?;
    let q0 = c.scaled(seed.slice());
    let sol = match c.with_data(|model, d| poe_ik::ik::ik(model, d, &target, &q0[..n], &opts)) {
        Ok(s) => s,
        Err(IkError::NotConverged { best }) => best,
        Err(e) => return Err(map_error(e, false)),
    };
    let th: Vec<f64> = sol.joints.iter().zip(&c.scale).map(|(x, k)| x / k).collect();
    Ok((vec1(py, &th), sol.converged))
}

/// (θ, success) with e^{[S_1]θ_1}⋯e^{[S_n]θ_n} M = T, from the seed thetalist0 (poe:
/// ``Robot.ik(frame="space")``).
///
/// poe runs its own robust Newton–Raphson (damped least squares, step clamp, up to 100
/// iterations, no restarts, joint limits off) instead of MR's undamped pseudo-inverse with
/// ``maxiterations = 20`` hard-coded. success means the rotation angle of R_sbᵀR_sd is at most
/// eomg [rad] and the tool position error at most ev [m] (MR checks ‖ω_s‖ and ‖v_s‖ of the
/// space error twist; ‖v_s‖ is not a position error). Pitched joints raise InvalidModelError;
/// T must be in SE(3) to 1e-6 (InvalidInputError).
#[pyfunction]
#[pyo3(name = "IKinSpace")]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn ikin_space<'py>(
    py: Python<'py>,
    Slist: &Bound<'py, PyAny>,
    M: &Bound<'py, PyAny>,
    T: &Bound<'py, PyAny>,
    thetalist0: &Bound<'py, PyAny>,
    eomg: f64,
    ev: f64,
) -> PyResult<(Bound<'py, PyAny>, bool)> {
    guard(|| ikin(py, Form::Space, Slist, M, T, thetalist0, eomg, ev, "Slist"))
}

/// (θ, success) with M e^{[B_1]θ_1}⋯e^{[B_n]θ_n} = T, from the seed thetalist0 (poe:
/// ``Robot.ik(frame="body")``).
///
/// poe runs its own robust Newton–Raphson (damped least squares, step clamp, up to 100
/// iterations, no restarts, joint limits off) instead of MR's undamped pseudo-inverse with
/// ``maxiterations = 20`` hard-coded. success means the rotation angle of R_sbᵀR_sd is at most
/// eomg [rad] and the tool position error at most ev [m]. Pitched joints raise
/// InvalidModelError; T must be in SE(3) to 1e-6 (InvalidInputError).
#[pyfunction]
#[pyo3(name = "IKinBody")]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn ikin_body<'py>(
    py: Python<'py>,
    Blist: &Bound<'py, PyAny>,
    M: &Bound<'py, PyAny>,
    T: &Bound<'py, PyAny>,
    thetalist0: &Bound<'py, PyAny>,
    eomg: f64,
    ev: f64,
) -> PyResult<(Bound<'py, PyAny>, bool)> {
    guard(|| ikin(py, Form::Body, Blist, M, T, thetalist0, eomg, ev, "Blist"))
}

/// Empties poe_py.mr's cache of validated chains and returns how many it held (the next call
/// with any chain validates and builds it again).
#[pyfunction]
pub fn mr_clear_cache() -> usize {
    let n = chain::len();
    chain::clear();
    n
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fkin_space, m)?)?;
    m.add_function(wrap_pyfunction!(fkin_body, m)?)?;
    m.add_function(wrap_pyfunction!(jacobian_space, m)?)?;
    m.add_function(wrap_pyfunction!(jacobian_body, m)?)?;
    m.add_function(wrap_pyfunction!(ikin_space, m)?)?;
    m.add_function(wrap_pyfunction!(ikin_body, m)?)?;
    m.add_function(wrap_pyfunction!(mr_clear_cache, m)?)?;
    m.add("MR_CACHE_CAPACITY", chain::CAPACITY)?;
    dynamics::register(m)
}
