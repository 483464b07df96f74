//! MR's dynamics functions (InverseDynamics, MassMatrix, VelQuadraticForces, GravityForces,
//! EndEffectorForces, ForwardDynamics, InverseDynamicsTrajectory, ComputedTorque) on the cached
//! chain of (Mlist, Glist, Slist).
//!
//! Non-unit screw axes S_i = k_i·Ŝ_i: the model's joint values are k_i·θ_i (rates and
//! accelerations too) and its torques τ̂_i = τ_i / k_i, so MR's torques are k_i·τ̂_i, its mass
//! matrix k_i·k_j·M̂_ij, and its accelerations θ̈_i = θ̂̈_i / k_i for τ̂ = τ / k.

use super::chain::{self, Chain, check_finite};
use super::joints;
use crate::convert::{In, array, batch, check_batch_size, check_output, from_vec, new_array, result_error};
use crate::errors::guard;
use nalgebra::{Vector3, Vector6};
use poe_core::{Environment, MAX_DOF};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;

/// A finite (w,) argument (gravity (3,), a wrench (6,)).
fn fixed<'py>(obj: &Bound<'py, PyAny>, w: usize, name: &'static str) -> PyResult<In<'py>> {
    let a = array(obj, name)?.expect(&[w])?;
    check_finite(&a)?;
    Ok(a)
}

fn gravity(g: &Bound<'_, PyAny>) -> PyResult<Vector3<f64>> {
    Ok(Vector3::from_row_slice(fixed(g, 3, "g")?.slice()))
}

fn wrench(f: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Vector6<f64>> {
    Ok(Vector6::from_row_slice(fixed(f, 6, name)?.slice()))
}

fn chain_of(mlist: &Bound<'_, PyAny>, glist: &Bound<'_, PyAny>, slist: &Bound<'_, PyAny>) -> PyResult<Arc<Chain>> {
    chain::dynamic(&array(mlist, "Mlist")?, &array(glist, "Glist")?, &array(slist, "Slist")?)
}

/// An (n,) torque output k∘τ̂ (or τ̂ / k with `divide`), refused if it overflowed.
fn torques_out<'py>(py: Python<'py>, t: &[f64], c: &Chain, divide: bool, what: &str) -> PyResult<Bound<'py, PyAny>> {
    let n = c.dof();
    let mut o = [0.0; MAX_DOF];
    for i in 0..n {
        o[i] = if divide { t[i] / c.scale[i] } else { t[i] * c.scale[i] };
    }
    check_output(&o[..n], 0, what)?;
    Ok(new_array(py, &[n], |a| a.copy_from_slice(&o[..n])))
}

fn inverse_dynamics_with<'py>(
    py: Python<'py>,
    c: &Chain,
    th: &[f64],
    dth: &[f64],
    ddth: &[f64],
    env: &Environment,
) -> PyResult<Bound<'py, PyAny>> {
    let n = c.dof();
    let (q, qd, qdd) = (c.scaled(th), c.scaled(dth), c.scaled(ddth));
    c.with_data(|m, d| {
        let tau = m.rnea(d, &q[..n], &qd[..n], &qdd[..n], env).map_err(|e| result_error(&e, "tau", None))?;
        torques_out(py, tau, c, false, "tau")
    })
}

/// τ = M(θ)θ̈ + c(θ, θ̇) + g(θ) + J_bᵀF_tip (n,) by recursive Newton–Euler (poe:
/// ``Robot.rnea``). Ftip = (m, f) applied by the end effector, in its frame.
#[pyfunction]
#[pyo3(name = "InverseDynamics")]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn inverse_dynamics<'py>(
    py: Python<'py>,
    thetalist: &Bound<'py, PyAny>,
    dthetalist: &Bound<'py, PyAny>,
    ddthetalist: &Bound<'py, PyAny>,
    g: &Bound<'py, PyAny>,
    Ftip: &Bound<'py, PyAny>,
    Mlist: &Bound<'py, PyAny>,
    Glist: &Bound<'py, PyAny>,
    Slist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let c = chain_of(Mlist, Glist, Slist)?;
        let n = c.dof();
        let (th, dth, ddth) = (
            joints(thetalist, n, "thetalist")?,
            joints(dthetalist, n, "dthetalist")?,
            joints(ddthetalist, n, "ddthetalist")?,
        );
        let env = Environment { gravity: gravity(g)?, f_tip: wrench(Ftip, "Ftip")?, friction: 0.0 };
        inverse_dynamics_with(py, &c, th.slice(), dth.slice(), ddth.slice(), &env)
    })
}

/// M(θ) (n, n), by the composite-rigid-body algorithm (poe: ``Robot.mass_matrix``; MR builds it
/// from n RNEA calls; the results agree to rounding).
#[pyfunction]
#[pyo3(name = "MassMatrix")]
#[allow(non_snake_case)]
pub fn mass_matrix<'py>(
    py: Python<'py>,
    thetalist: &Bound<'py, PyAny>,
    Mlist: &Bound<'py, PyAny>,
    Glist: &Bound<'py, PyAny>,
    Slist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let c = chain_of(Mlist, Glist, Slist)?;
        let n = c.dof();
        let q = c.scaled(joints(thetalist, n, "thetalist")?.slice());
        c.with_data(|m, d| {
            let mm = m.mass_matrix(d, &q[..n]).map_err(|e| result_error(&e, "M (the mass matrix)", None))?;
            let mut o = [0.0; MAX_DOF * MAX_DOF];
            for i in 0..n {
                for j in 0..n {
                    o[i * n + j] = mm[(i, j)] * c.scale[i] * c.scale[j];
                }
            }
            check_output(&o[..n * n], 0, "M (the mass matrix)")?;
            Ok(new_array(py, &[n, n], |a| a.copy_from_slice(&o[..n * n])))
        })
    })
}

/// c(θ, θ̇) (n,): Coriolis and centripetal torques (poe: ``Robot.velocity_torques``).
#[pyfunction]
#[pyo3(name = "VelQuadraticForces")]
#[allow(non_snake_case)]
pub fn vel_quadratic_forces<'py>(
    py: Python<'py>,
    thetalist: &Bound<'py, PyAny>,
    dthetalist: &Bound<'py, PyAny>,
    Mlist: &Bound<'py, PyAny>,
    Glist: &Bound<'py, PyAny>,
    Slist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let c = chain_of(Mlist, Glist, Slist)?;
        let n = c.dof();
        let q = c.scaled(joints(thetalist, n, "thetalist")?.slice());
        let qd = c.scaled(joints(dthetalist, n, "dthetalist")?.slice());
        c.with_data(|m, d| {
            let t = m.velocity_torques(d, &q[..n], &qd[..n]).map_err(|e| result_error(&e, "c", None))?;
            torques_out(py, t, &c, false, "c (the velocity torques)")
        })
    })
}

/// g(θ) (n,): the torques that hold the arm against gravity g (3,) (poe:
/// ``Robot.gravity_torques``).
#[pyfunction]
#[pyo3(name = "GravityForces")]
#[allow(non_snake_case)]
pub fn gravity_forces<'py>(
    py: Python<'py>,
    thetalist: &Bound<'py, PyAny>,
    g: &Bound<'py, PyAny>,
    Mlist: &Bound<'py, PyAny>,
    Glist: &Bound<'py, PyAny>,
    Slist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let c = chain_of(Mlist, Glist, Slist)?;
        let n = c.dof();
        let q = c.scaled(joints(thetalist, n, "thetalist")?.slice());
        let g = gravity(g)?;
        c.with_data(|m, d| {
            let t = m.gravity_torques(d, &q[..n], &g).map_err(|e| result_error(&e, "g", None))?;
            torques_out(py, t, &c, false, "g (the gravity torques)")
        })
    })
}

/// J_bᵀ(θ)F_tip (n,): the torques to apply the wrench Ftip = (m, f) at the end effector (poe:
/// ``Robot.tip_torques``).
#[pyfunction]
#[pyo3(name = "EndEffectorForces")]
#[allow(non_snake_case)]
pub fn end_effector_forces<'py>(
    py: Python<'py>,
    thetalist: &Bound<'py, PyAny>,
    Ftip: &Bound<'py, PyAny>,
    Mlist: &Bound<'py, PyAny>,
    Glist: &Bound<'py, PyAny>,
    Slist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let c = chain_of(Mlist, Glist, Slist)?;
        let n = c.dof();
        let q = c.scaled(joints(thetalist, n, "thetalist")?.slice());
        let f = wrench(Ftip, "Ftip")?;
        c.with_data(|m, d| {
            let t = m.tip_torques(d, &q[..n], &f).map_err(|e| result_error(&e, "J_b^T F_tip", None))?;
            torques_out(py, t, &c, false, "J_b^T F_tip (the tip torques)")
        })
    })
}

/// θ̈ = M(θ)⁻¹(τ − h(θ, θ̇) − J_bᵀF_tip) (n,) (poe: ``Robot.forward_dynamics``, CRBA + Cholesky
/// instead of MR's explicit inverse).
#[pyfunction]
#[pyo3(name = "ForwardDynamics")]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn forward_dynamics<'py>(
    py: Python<'py>,
    thetalist: &Bound<'py, PyAny>,
    dthetalist: &Bound<'py, PyAny>,
    taulist: &Bound<'py, PyAny>,
    g: &Bound<'py, PyAny>,
    Ftip: &Bound<'py, PyAny>,
    Mlist: &Bound<'py, PyAny>,
    Glist: &Bound<'py, PyAny>,
    Slist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let c = chain_of(Mlist, Glist, Slist)?;
        let n = c.dof();
        let q = c.scaled(joints(thetalist, n, "thetalist")?.slice());
        let qd = c.scaled(joints(dthetalist, n, "dthetalist")?.slice());
        let tau_in = joints(taulist, n, "taulist")?;
        let mut tau = [0.0; MAX_DOF];
        for i in 0..n {
            tau[i] = tau_in.slice()[i] / c.scale[i];
        }
        let env = Environment { gravity: gravity(g)?, f_tip: wrench(Ftip, "Ftip")?, friction: 0.0 };
        c.with_data(|m, d| {
            let qdd = m
                .forward_dynamics(d, &q[..n], &qd[..n], &tau[..n], &env)
                .map_err(|e| result_error(&e, "ddthetalist", None))?;
            torques_out(py, qdd, &c, true, "ddthetalist")
        })
    })
}

/// Rows of a trajectory argument: (N, w) → Some(N), (w,) (shared by every row) → None.
fn rows_of(a: &In<'_>, w: usize) -> PyResult<Option<usize>> {
    a.single_or_batch(&[w])
}

/// τ (N, n) along a trajectory: one RNEA per row of thetamat, dthetamat, ddthetamat (N, n) and
/// Ftipmat (N, 6) (poe: ``Robot.rnea`` on each row, in parallel with the GIL released). A
/// (n,) or (6,) argument is shared by every row.
#[pyfunction]
#[pyo3(name = "InverseDynamicsTrajectory")]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn inverse_dynamics_trajectory<'py>(
    py: Python<'py>,
    thetamat: &Bound<'py, PyAny>,
    dthetamat: &Bound<'py, PyAny>,
    ddthetamat: &Bound<'py, PyAny>,
    g: &Bound<'py, PyAny>,
    Ftipmat: &Bound<'py, PyAny>,
    Mlist: &Bound<'py, PyAny>,
    Glist: &Bound<'py, PyAny>,
    Slist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let c = chain_of(Mlist, Glist, Slist)?;
        let n = c.dof();
        let ins = [
            (array(thetamat, "thetamat")?, n),
            (array(dthetamat, "dthetamat")?, n),
            (array(ddthetamat, "ddthetamat")?, n),
            (array(Ftipmat, "Ftipmat")?, 6),
        ];
        let mut rows: Option<usize> = None;
        for (a, w) in &ins {
            check_finite(a)?;
            if let Some(r) = rows_of(a, *w)? {
                if rows.is_some_and(|r0| r0 != r) {
                    return Err(PyValueError::new_err(format!(
                        "{}: {r} rows do not match thetamat's {} rows",
                        a.name,
                        rows.unwrap_or(0)
                    )));
                }
                rows = Some(r);
            }
        }
        let g = gravity(g)?;
        let Some(rows) = rows else {
            let env = Environment { gravity: g, f_tip: Vector6::from_row_slice(ins[3].0.slice()), friction: 0.0 };
            return inverse_dynamics_with(py, &c, ins[0].0.slice(), ins[1].0.slice(), ins[2].0.slice(), &env);
        };
        check_batch_size(rows, &[n], "thetamat")?;
        // Copies (the slices borrow Python memory, which must not be read with the GIL released).
        let owned: Vec<(Vec<f64>, usize, bool)> =
            ins.iter().map(|(a, w)| (a.slice().to_vec(), *w, a.ndim() == 2)).collect();
        let row = |k: usize, i: usize| {
            let (v, w, batched) = &owned[i];
            if *batched { &v[k * w..(k + 1) * w] } else { &v[..] }
        };
        let scale = c.scale;
        let out = batch(py, &c.model, rows, n, |m, d, k, o| {
            let (mut q, mut qd, mut qdd) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
            for i in 0..n {
                q[i] = row(k, 0)[i] * scale[i];
                qd[i] = row(k, 1)[i] * scale[i];
                qdd[i] = row(k, 2)[i] * scale[i];
            }
            let env = Environment { gravity: g, f_tip: Vector6::from_row_slice(row(k, 3)), friction: 0.0 };
            let tau = m.rnea(d, &q[..n], &qd[..n], &qdd[..n], &env)?;
            for i in 0..n {
                o[i] = tau[i] * scale[i];
            }
            Ok(())
        })
        .map_err(|(r, e)| result_error(&e, "taumat", Some(r)))?;
        check_output(&out, n, "taumat")?;
        from_vec(py, out, &[rows, n])
    })
}

/// Computed-torque control (MR Eq. 11.35): τ = M(θ)(θ̈_d + K_p e + K_i(e_int + e) + K_d ė)
/// + h(θ, θ̇), e = θ_d − θ, evaluated as one RNEA with θ̈ = θ̈_d + K_p e + K_i(e_int + e) + K_d ė
/// (M θ̈ + h is exactly RNEA(θ, θ̇, θ̈)); no tip wrench.
#[pyfunction]
#[pyo3(name = "ComputedTorque")]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn computed_torque<'py>(
    py: Python<'py>,
    thetalist: &Bound<'py, PyAny>,
    dthetalist: &Bound<'py, PyAny>,
    eint: &Bound<'py, PyAny>,
    g: &Bound<'py, PyAny>,
    Mlist: &Bound<'py, PyAny>,
    Glist: &Bound<'py, PyAny>,
    Slist: &Bound<'py, PyAny>,
    thetalistd: &Bound<'py, PyAny>,
    dthetalistd: &Bound<'py, PyAny>,
    ddthetalistd: &Bound<'py, PyAny>,
    Kp: f64,
    Ki: f64,
    Kd: f64,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let c = chain_of(Mlist, Glist, Slist)?;
        let n = c.dof();
        let th = joints(thetalist, n, "thetalist")?;
        let dth = joints(dthetalist, n, "dthetalist")?;
        let ei = joints(eint, n, "eint")?;
        let thd = joints(thetalistd, n, "thetalistd")?;
        let dthd = joints(dthetalistd, n, "dthetalistd")?;
        let ddthd = joints(ddthetalistd, n, "ddthetalistd")?;
        for (x, name) in [(Kp, "Kp"), (Ki, "Ki"), (Kd, "Kd")] {
            if !x.is_finite() {
                return Err(crate::errors::invalid_input(format!("{name} is not a finite number, got {x}")));
            }
        }
        let mut cmd = [0.0; MAX_DOF];
        for i in 0..n {
            let e = thd.slice()[i] - th.slice()[i];
            cmd[i] = ddthd.slice()[i] + Kp * e + Ki * (ei.slice()[i] + e) + Kd * (dthd.slice()[i] - dth.slice()[i]);
        }
        let env = Environment { gravity: gravity(g)?, f_tip: Vector6::zeros(), friction: 0.0 };
        inverse_dynamics_with(py, &c, th.slice(), dth.slice(), &cmd[..n], &env)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(inverse_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(mass_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(vel_quadratic_forces, m)?)?;
    m.add_function(wrap_pyfunction!(gravity_forces, m)?)?;
    m.add_function(wrap_pyfunction!(end_effector_forces, m)?)?;
    m.add_function(wrap_pyfunction!(forward_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(inverse_dynamics_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(computed_torque, m)?)?;
    Ok(())
}
