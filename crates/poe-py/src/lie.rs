//! so(3)/SO(3) and se(3)/SE(3) functions of poe_core::{so3, se3}, as module functions.
//!
//! Twists V = (ω, v) and screw axes are (6,) arrays, angular part first; poses (4, 4).

use crate::convert::{array, checked, matrix3, matrix4, new_array, pose_arg, vec1, write_pose};
use crate::errors::{self, guard};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use poe_core::se3::{self, Pose};
use poe_core::so3;
use poe_core::tolerance;
use pyo3::prelude::*;

fn m3_out<'py>(py: Python<'py>, m: &Matrix3<f64>) -> Bound<'py, PyAny> {
    new_array(py, &[3, 3], |o| {
        for r in 0..3 {
            for c in 0..3 {
                o[3 * r + c] = m[(r, c)];
            }
        }
    })
}

fn m6_out<'py>(py: Python<'py>, m: &Matrix6<f64>) -> Bound<'py, PyAny> {
    new_array(py, &[6, 6], |o| {
        for r in 0..6 {
            for c in 0..6 {
                o[6 * r + c] = m[(r, c)];
            }
        }
    })
}

/// The elements of a finite array of `shape` (InvalidInputError for NaN or infinity).
fn finite<R>(obj: &Bound<'_, PyAny>, name: &'static str, shape: &[usize], f: impl FnOnce(&[f64]) -> R) -> PyResult<R> {
    let a = array(obj, name)?.expect(shape)?;
    let s = a.slice();
    if let Some(i) = poe_core::first_non_finite(s) {
        return Err(errors::invalid_input(format!("{name}: entry {i} (flat index) is not a finite number")));
    }
    Ok(f(s))
}

fn v3(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Vector3<f64>> {
    finite(obj, name, &[3], Vector3::from_row_slice)
}

fn v6(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Vector6<f64>> {
    finite(obj, name, &[6], Vector6::from_row_slice)
}

fn m3(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Matrix3<f64>> {
    finite(obj, name, &[3, 3], matrix3)
}

/// A rotation argument, checked to be in SO(3) to `tolerance::ROTATION`.
fn rotation(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Matrix3<f64>> {
    let r = m3(obj, name)?;
    let dev = so3::so3_deviation(&r);
    if dev.is_nan() || dev > tolerance::ROTATION {
        return Err(errors::invalid_input(format!(
            "{name} is not a rotation matrix in SO(3): it deviates from orthonormal by {dev:.3e}"
        )));
    }
    Ok(r)
}

/// [ω] (3, 3): the skew-symmetric matrix of ω (3,) with [ω]x = ω × x.
#[pyfunction]
pub fn hat<'py>(py: Python<'py>, omega: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| Ok(m3_out(py, &so3::hat(&v3(omega, "omega")?))))
}

/// ω (3,) from a 3×3 matrix: the vector of its skew-symmetric part, ½(m − mᵀ) (the symmetric
/// part is ignored).
#[pyfunction]
pub fn vee<'py>(py: Python<'py>, m: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| Ok(vec1(py, so3::vee(&m3(m, "m")?).as_slice())))
}

/// exp([ω]) ∈ SO(3), (3, 3), for exponential coordinates ω = ω̂θ (3,) (Rodrigues' formula,
/// series below θ = 1.2e-4).
#[pyfunction]
pub fn exp3<'py>(py: Python<'py>, omega: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| checked(m3_out(py, &so3::exp3(&v3(omega, "omega")?)), "exp3(omega)"))
}

/// log(R) as exponential coordinates ω̂θ (3,), θ ∈ [0, π], accurate near 0 and π (never NaN
/// for a rotation). R must be in SO(3) to 1e-6 (InvalidInputError otherwise).
#[pyfunction]
pub fn log3<'py>(py: Python<'py>, r: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| checked(vec1(py, so3::log3(&rotation(r, "R")?).as_slice()), "log3(R)"))
}

/// The rotation angle θ ∈ [0, π] of R (atan2 of the skew and trace parts).
#[pyfunction]
pub fn rotation_angle(r: &Bound<'_, PyAny>) -> PyResult<f64> {
    guard(|| Ok(so3::rotation_angle(&rotation(r, "R")?)))
}

/// R = Rz(yaw)·Ry(pitch)·Rx(roll) (URDF's fixed-axis roll-pitch-yaw), (3, 3).
#[pyfunction]
pub fn rpy_to_rotation<'py>(py: Python<'py>, roll: f64, pitch: f64, yaw: f64) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        for (x, name) in [(roll, "roll"), (pitch, "pitch"), (yaw, "yaw")] {
            if !x.is_finite() {
                return Err(errors::invalid_input(format!("{name} is not a finite number, got {x}")));
            }
        }
        Ok(m3_out(py, &so3::rpy_to_rotation(roll, pitch, yaw)))
    })
}

/// (roll, pitch, yaw) of a rotation, URDF convention (roll = 0 at pitch = ±π/2).
#[pyfunction]
pub fn rotation_to_rpy(r: &Bound<'_, PyAny>) -> PyResult<(f64, f64, f64)> {
    guard(|| Ok(so3::rotation_to_rpy(&rotation(r, "R")?)))
}

/// [V] ∈ se(3), (4, 4), of a twist V = (ω, v) (6,).
#[pyfunction]
pub fn hat6<'py>(py: Python<'py>, v: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let m = se3::hat6(&v6(v, "V")?);
        Ok(new_array(py, &[4, 4], |o| {
            for r in 0..4 {
                for c in 0..4 {
                    o[4 * r + c] = m[(r, c)];
                }
            }
        }))
    })
}

/// V = (ω, v) (6,) from [V] (4, 4): ω from entries (2,1), (0,2), (1,0), v from the last column.
#[pyfunction]
pub fn vee6<'py>(py: Python<'py>, m: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| Ok(vec1(py, se3::vee6(&finite(m, "m", &[4, 4], matrix4)?).as_slice())))
}

/// exp([S]θ) ∈ SE(3), (4, 4), for a twist or screw axis S = (ω, v) (6,) scaled by theta
/// (default 1). Any S is accepted, unit or not.
#[pyfunction]
#[pyo3(signature = (s, theta=1.0))]
pub fn exp6<'py>(py: Python<'py>, s: &Bound<'py, PyAny>, theta: f64) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let s = v6(s, "S")?;
        if !s.iter().all(|x| x.is_finite()) || !theta.is_finite() {
            return Err(errors::invalid_input("exp6: S and theta must be finite".into()));
        }
        let t = se3::exp6(&s, theta);
        checked(new_array(py, &[4, 4], |o| write_pose(o, &t)), "exp6(S, theta)")
    })
}

/// log(T) as exponential coordinates Sθ = (ω̂θ, vθ) (6,), accurate near θ = 0 and π. T must be
/// in SE(3) to 1e-6 (InvalidInputError otherwise).
#[pyfunction]
pub fn log6<'py>(py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| checked(vec1(py, se3::log6(&pose_arg(t, "T")?).as_slice()), "log6(T)"))
}

/// Ad_T (6, 6) = [[R, 0], [[p]R, R]] of T (4, 4), acting on (ω, v) twists.
#[pyfunction]
pub fn adjoint<'py>(py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| checked(m6_out(py, &pose_arg(t, "T")?.adjoint()), "Ad_T"))
}

/// ad_V (6, 6) = [[[ω], 0], [[v], [ω]]] of a twist V = (ω, v) (6,) (the Lie bracket matrix).
#[pyfunction]
pub fn ad<'py>(py: Python<'py>, v: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| Ok(m6_out(py, &se3::ad(&v6(v, "V")?))))
}

/// T⁻¹ = [[Rᵀ, −Rᵀp], [0, 1]] of T (4, 4) (poe_core::Pose::inverse).
#[pyfunction]
pub fn pose_inverse<'py>(py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let t: Pose = pose_arg(t, "T")?;
        checked(new_array(py, &[4, 4], |o| write_pose(o, &t.inverse())), "T^-1")
    })
}

/// The nearest rotation (SVD polar factor, det +1) to a 3×3 matrix.
#[pyfunction]
pub fn project_to_so3<'py>(py: Python<'py>, m: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let m = m3(m, "m")?;
        match so3::project_to_so3(&m) {
            Some(r) => checked(m3_out(py, &r), "project_to_so3(m)"),
            None => Err(errors::invalid_input("project_to_so3: the matrix is singular".into())),
        }
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(hat, m)?)?;
    m.add_function(wrap_pyfunction!(vee, m)?)?;
    m.add_function(wrap_pyfunction!(exp3, m)?)?;
    m.add_function(wrap_pyfunction!(log3, m)?)?;
    m.add_function(wrap_pyfunction!(rotation_angle, m)?)?;
    m.add_function(wrap_pyfunction!(rpy_to_rotation, m)?)?;
    m.add_function(wrap_pyfunction!(rotation_to_rpy, m)?)?;
    m.add_function(wrap_pyfunction!(hat6, m)?)?;
    m.add_function(wrap_pyfunction!(vee6, m)?)?;
    m.add_function(wrap_pyfunction!(exp6, m)?)?;
    m.add_function(wrap_pyfunction!(log6, m)?)?;
    m.add_function(wrap_pyfunction!(adjoint, m)?)?;
    m.add_function(wrap_pyfunction!(ad, m)?)?;
    m.add_function(wrap_pyfunction!(pose_inverse, m)?)?;
    m.add_function(wrap_pyfunction!(project_to_so3, m)?)?;
    Ok(())
}
