//! Time scalings, sample times and point-to-point trajectories (poe_ik::path::time_scaling,
//! poe_ik::path::cartesian).

use crate::convert::{MAX_BATCH_ROWS, array, check_output, from_vec, pose_arg, vec1, write_pose};
use crate::errors::{self, guard};
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::cartesian::OrientationLaw;
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::joint_line_into;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyFloat;

pub fn scaling_arg(s: &str) -> PyResult<TimeScaling> {
    match s {
        "quintic" => Ok(TimeScaling::Quintic),
        "cubic" => Ok(TimeScaling::Cubic),
        _ => Err(PyValueError::new_err(format!("scaling: expected 'quintic' or 'cubic', got {s:?}"))),
    }
}

fn timing(e: poe_ik::path::time_scaling::TimingError) -> PyErr {
    errors::invalid_input(e.to_string())
}

/// Times as a flat list, and whether a scalar was given.
fn times_arg(t: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, bool)> {
    if t.is_instance_of::<PyFloat>() || t.extract::<i64>().is_ok() {
        return Ok((vec![t.extract::<f64>()?], true));
    }
    let a = array(t, "t")?;
    if a.ndim() > 1 {
        return Err(a.shape_error("() or (N,)"));
    }
    if a.slice().len() > MAX_BATCH_ROWS {
        return Err(errors::invalid_input(format!(
            "t: {} times are more than the cap of {MAX_BATCH_ROWS} (poe_py.MAX_BATCH_ROWS); split them",
            a.slice().len()
        )));
    }
    Ok((a.slice().to_vec(), a.ndim() == 0))
}

/// The time scaling s(t) and its derivatives (s, ṡ, s̈, s⃛) for a rest-to-rest motion of
/// `duration` t_f [s]: "quintic" s = 10τ³ − 15τ⁴ + 6τ⁵ or "cubic" s = 3τ² − 2τ³, τ = t/t_f.
/// Outside [0, t_f] the motion is at rest (s = 0 before, 1 after: t is clamped).
/// t: a float → four floats; (N,) → four (N,) arrays.
#[pyfunction]
#[pyo3(signature = (t, duration, scaling="quintic"))]
pub fn time_scaling<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    duration: f64,
    scaling: &str,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let k = scaling_arg(scaling)?;
        let (ts, scalar) = times_arg(t)?;
        let mut out = [
            Vec::with_capacity(ts.len()),
            Vec::with_capacity(ts.len()),
            Vec::with_capacity(ts.len()),
            Vec::with_capacity(ts.len()),
        ];
        for &ti in &ts {
            let x = k.try_eval(ti, duration).map_err(timing)?;
            out[0].push(x.s);
            out[1].push(x.sd);
            out[2].push(x.sdd);
            out[3].push(x.sddd);
        }
        if scalar {
            Ok((out[0][0], out[1][0], out[2][0], out[3][0]).into_pyobject(py)?.into_any())
        } else {
            let [a, b, c, d] = out;
            Ok((vec1(py, &a), vec1(py, &b), vec1(py, &c), vec1(py, &d)).into_pyobject(py)?.into_any())
        }
    })
}

/// Sample times 0, dt, 2dt, …, ending exactly at `duration` [s] (poe_ik::path::time_scaling::
/// sample_times): (N,). A duration that is a whole multiple of dt (to 1e-9 relative) ends on
/// it; otherwise the last interval is shorter.
#[pyfunction]
pub fn sample_times<'py>(py: Python<'py>, duration: f64, dt: f64) -> PyResult<Bound<'py, PyAny>> {
    guard(|| Ok(vec1(py, &poe_ik::path::time_scaling::sample_times(duration, dt).map_err(timing)?)))
}

/// The joint-space straight line θ(s) = θ_start + s(θ_end − θ_start) run by a time scaling:
/// returns (q, qd, qdd), each (n,) for a scalar t or (N, n) for t of shape (N,).
#[pyfunction]
#[pyo3(signature = (start, end, t, duration, scaling="quintic"))]
pub fn joint_line<'py>(
    py: Python<'py>,
    start: &Bound<'py, PyAny>,
    end: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    duration: f64,
    scaling: &str,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let k = scaling_arg(scaling)?;
        let start = array(start, "start")?;
        if start.ndim() != 1 {
            return Err(start.shape_error("(n,)"));
        }
        let n = start.shape()[0];
        let end = array(end, "end")?.expect(&[n])?;
        let (ts, scalar) = times_arg(t)?;
        let (mut q, mut qd, mut qdd) = (vec![0.0; n * ts.len()], vec![0.0; n * ts.len()], vec![0.0; n * ts.len()]);
        for (i, &ti) in ts.iter().enumerate() {
            let x = k.try_eval(ti, duration).map_err(timing)?;
            let r = i * n..(i + 1) * n;
            joint_line_into(start.slice(), end.slice(), &x, &mut q[r.clone()], &mut qd[r.clone()], &mut qdd[r])
                .map_err(timing)?;
        }
        for (v, what) in [(&q, "q"), (&qd, "qd"), (&qdd, "qdd")] {
            check_output(v, n, what)?;
        }
        let shape: Vec<usize> = if scalar { vec![n] } else { vec![ts.len(), n] };
        Ok((from_vec(py, q, &shape)?, from_vec(py, qd, &shape)?, from_vec(py, qdd, &shape)?)
            .into_pyobject(py)?
            .into_any())
    })
}

/// An SE(3) point-to-point trajectory sampled at times t (N,) (poe_ik::path::cartesian::
/// CartesianTrajectory): path "line" moves the origin on a straight line and slerps the
/// orientation, R(s) = R₀ exp(log(R₀ᵀR₁)s); path "screw" follows the constant screw
/// T(s) = T₀ exp(log(T₀⁻¹T₁)s). Returns (poses (N, 4, 4), twists (N, 6), accels (N, 6)):
/// the desired pose, its spatial twist V_s = (ω_s, v_s) with [V_s] = ṪT⁻¹, and dV_s/dt.
#[pyfunction]
#[pyo3(signature = (start, end, t, duration, scaling="quintic", path="line"))]
pub fn cartesian_trajectory<'py>(
    py: Python<'py>,
    start: &Bound<'py, PyAny>,
    end: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    duration: f64,
    scaling: &str,
    path: &str,
) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let k = scaling_arg(scaling)?;
        let (a, b) = (pose_arg(start, "start")?, pose_arg(end, "end")?);
        if !(duration > 0.0 && duration.is_finite()) {
            return Err(errors::invalid_input(format!("duration must be positive and finite, got {duration}")));
        }
        let traj = match path {
            "line" => CartesianTrajectory::line(&a, &b, duration, k),
            "screw" => CartesianTrajectory {
                path: PathLaw::Screw { from: a, to: b },
                orientation: OrientationLaw::Fixed(a.rotation),
                duration,
                scaling: k,
            },
            _ => return Err(PyValueError::new_err(format!("path: expected 'line' or 'screw', got {path:?}"))),
        };
        let (ts, _) = times_arg(t)?;
        if let Some(x) = ts.iter().find(|x| !x.is_finite()) {
            return Err(errors::invalid_input(format!("t must be finite, got {x}")));
        }
        let samples = traj.sample_times(&ts);
        let n = samples.len();
        let (mut poses, mut tw, mut acc) = (vec![0.0; 16 * n], vec![0.0; 6 * n], vec![0.0; 6 * n]);
        for (i, s) in samples.iter().enumerate() {
            write_pose(&mut poses[16 * i..16 * i + 16], &s.pose);
            tw[6 * i..6 * i + 6].copy_from_slice(s.twist.as_slice());
            acc[6 * i..6 * i + 6].copy_from_slice(s.accel.as_slice());
        }
        check_output(&poses, 16, "pose")?;
        check_output(&tw, 6, "twist")?;
        check_output(&acc, 6, "acceleration")?;
        Ok((from_vec(py, poses, &[n, 4, 4])?, from_vec(py, tw, &[n, 6])?, from_vec(py, acc, &[n, 6])?)
            .into_pyobject(py)?
            .into_any())
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(time_scaling, m)?)?;
    m.add_function(wrap_pyfunction!(sample_times, m)?)?;
    m.add_function(wrap_pyfunction!(joint_line, m)?)?;
    m.add_function(wrap_pyfunction!(cartesian_trajectory, m)?)?;
    Ok(())
}
