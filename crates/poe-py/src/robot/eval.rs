//! How `Robot`'s methods take their inputs: one call or a batch (each input of shape (w,) or
//! (N, w)), the environment, and the small conversions they share.

use super::Robot;
use crate::convert::*;
use crate::errors::{self, core};
use nalgebra::Vector3;
use poe_core::se3::Wrench;
use poe_core::{Data, Environment, JointKind, Model, Pose};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::{Mutex, TryLockError};

/// Most array inputs one call takes (q, qd, qdd/tau, f_tip).
pub(super) const MAX_INPUTS: usize = 4;

/// Gravity when none is given [m/s²]: poe-core's `Environment::default()`.
pub(super) fn default_gravity() -> Vector3<f64> {
    Environment::default().gravity
}

impl Robot {
    pub fn new(robot: poe_ik::Robot) -> Robot {
        let data = Mutex::new(Box::new(Data::new(&robot.model)));
        Robot { robot: Box::new(robot), data }
    }

    /// Runs `f` with this robot's scratch `Data` (a fresh one if another thread holds it).
    pub fn with_data<R>(&self, f: impl FnOnce(&mut Data) -> R) -> R {
        match self.data.try_lock() {
            Ok(mut d) => f(&mut d),
            Err(TryLockError::Poisoned(p)) => {
                let mut d = p.into_inner();
                **d = Data::new(&self.robot.model);
                f(&mut d)
            }
            Err(TryLockError::WouldBlock) => f(&mut Data::new(&self.robot.model)),
        }
    }

    /// [`Robot::eval`] that runs batches through the lane kernel `lanes` of poe_core::batch.
    pub(super) fn lanes(&self, lanes: Lanes) -> WithLanes<'_> {
        WithLanes { robot: self, lanes }
    }

    /// Evaluates `f` on inputs of widths `w_i`, each of shape (w_i,) or (N, w_i), as one call or
    /// a batch (see the class docs); the output of one row has shape `out_tail` and is named
    /// `what` in errors. A batch whose output would exceed the cap is refused before anything is
    /// allocated, and a non-finite result (overflow) is an InvalidInputError naming the row.
    pub(super) fn eval<'py, F>(
        &self,
        py: Python<'py>,
        inputs: &[(&In<'py>, usize)],
        out_tail: &[usize],
        what: &str,
        f: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Model, &mut Data, &[&[f64]], &mut [f64]) -> Result<(), poe_core::Error> + Sync + Send,
    {
        self.eval_impl(py, inputs, out_tail, what, f, None)
    }

    /// Evaluates `f` on inputs of widths `w_i`, each of shape (w_i,) or (N, w_i), as one call or
    /// a batch (see the class docs); the output of one row has shape `out_tail` and is named
    /// `what` in errors. A batch whose output would exceed the cap is refused before anything is
    /// allocated, and a non-finite result (overflow) is an InvalidInputError naming the row.
    fn eval_impl<'py, F>(
        &self,
        py: Python<'py>,
        inputs: &[(&In<'py>, usize)],
        out_tail: &[usize],
        what: &str,
        f: F,
        lanes: Option<Lanes>,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Model, &mut Data, &[&[f64]], &mut [f64]) -> Result<(), poe_core::Error> + Sync + Send,
    {
        let mut rows: Option<(usize, &'static str)> = None;
        for (a, w) in inputs {
            if let Some(r) = a.single_or_batch(&[*w])? {
                match rows {
                    None => rows = Some((r, a.name)),
                    Some((r0, name0)) if r0 != r => {
                        return Err(PyValueError::new_err(format!(
                            "{}: batch of {r} rows does not match {name0}'s {r0} rows (shape {})",
                            a.name,
                            fmt_shape(a.shape())
                        )));
                    }
                    _ => {}
                }
            }
        }
        let stride: usize = out_tail.iter().product();
        match rows {
            None => {
                let mut sl: [&[f64]; MAX_INPUTS] = [&[]; MAX_INPUTS];
                for (i, (a, _)) in inputs.iter().enumerate() {
                    sl[i] = a.slice();
                }
                let mut err = None;
                let out = self.with_data(|d| {
                    new_array(py, out_tail, |o| {
                        err = match f(&self.robot.model, d, &sl[..inputs.len()], o) {
                            Err(e) => Some(result_error(&e, what, None)),
                            Ok(()) => check_output(o, 0, what).err(),
                        }
                    })
                });
                match err {
                    Some(e) => Err(e),
                    None => Ok(out),
                }
            }
            Some((rows, name)) => {
                check_batch_size(rows, out_tail, name)?;
                let owned: Vec<(Vec<f64>, usize, bool)> =
                    inputs.iter().map(|(a, w)| (a.slice().to_vec(), *w, a.ndim() == 2)).collect();
                let shape: Vec<usize> = std::iter::once(rows).chain(out_tail.iter().copied()).collect();
                if let Some(l) = lanes.filter(|l| l.applies(&owned)) {
                    let out = run_lanes(py, &self.robot.model, l, rows, stride, &owned, &f)
                        .map_err(|(row, e)| result_error(&e, what, Some(row)))?;
                    check_output(&out, stride, what)?;
                    return from_vec(py, out, &shape);
                }
                let out = batch(py, &self.robot.model, rows, stride, |m, d, k, o| {
                    let mut sl: [&[f64]; MAX_INPUTS] = [&[]; MAX_INPUTS];
                    for (i, (v, w, batched)) in owned.iter().enumerate() {
                        sl[i] = if *batched { &v[k * w..(k + 1) * w] } else { &v[..] };
                    }
                    f(m, d, &sl[..owned.len()], o)
                })
                .map_err(|(row, e)| result_error(&e, what, Some(row)))?;
                check_output(&out, stride, what)?;
                from_vec(py, out, &shape)
            }
        }
    }

    /// The error of a failed RK4 step. poe-core reports a mass matrix it could not factor at an
    /// intermediate stage as a singular (degenerate) model; when M(q) at the start is fine, the
    /// stage state overflowed float64 (qd, tau or dt too large), a bad input, not a bad model.
    pub(super) fn rk4_error(&self, e: &poe_core::Error, start: [&[f64]; 3], env: &Environment) -> PyErr {
        let start_ok = matches!(e, poe_core::Error::SingularMassMatrix)
            && self.with_data(|d| {
                // Ok, or finite inputs whose bias overflowed: either way M(q) is not the problem.
                matches!(
                    self.robot.model.forward_dynamics(d, start[0], start[1], start[2], env),
                    Ok(_) | Err(poe_core::Error::NonFiniteResult { .. })
                )
            });
        if start_ok {
            errors::invalid_input(format!(
                "rk4_step: the state is not finite within the step ({e} at an intermediate stage, while M(q) at the \
                 start is positive definite): qd, tau or dt is too large for float64 arithmetic (overflow)"
            ))
        } else {
            core(e)
        }
    }

    pub(super) fn env(gravity: Option<&Bound<'_, PyAny>>, friction: f64) -> PyResult<Environment> {
        let g = vec3_arg(gravity, "gravity", default_gravity())?;
        Ok(Environment { gravity: g, f_tip: Wrench::zeros(), friction })
    }
}

/// The batch kernel of poe_core::batch an (N, n) call runs instead of N scalar calls, four
/// configurations per lane set: FK, space Jacobian, RNEA (one f_tip for all rows) and the mass
/// matrix. The results equal the scalar call's (the batch contract), so a row of a batch is the
/// single call's answer.
#[derive(Clone, Copy)]
pub(super) enum Lanes {
    Fk,
    Jacobian,
    Rnea(Environment),
    Mass,
}

/// Rows per lane-kernel task across rayon's threads.
const LANE_ROWS_PER_TASK: usize = 256;

impl Lanes {
    /// The inputs the kernel takes row by row; the others (RNEA's f_tip) must be shared.
    fn batched(self) -> usize {
        match self {
            Lanes::Rnea(_) => 3,
            _ => 1,
        }
    }

    /// Whether the kernel can run these inputs: the first `batched()` are (N, w), the rest not.
    fn applies(self, owned: &[(Vec<f64>, usize, bool)]) -> bool {
        owned.iter().enumerate().all(|(i, (_, _, b))| *b == (i < self.batched()))
    }

    /// The kernel on whole rows `x` into `out` (row-major, `stride` numbers per row).
    fn run(self, m: &Model, x: &[&[f64]], out: &mut [f64]) -> Result<(), poe_core::Error> {
        match self {
            Lanes::Fk => {
                let mut poses = vec![Pose::IDENTITY; out.len() / 16];
                m.fk_batch(x[0], &mut poses)?;
                for (o, p) in out.chunks_exact_mut(16).zip(&poses) {
                    write_pose(o, p);
                }
                Ok(())
            }
            Lanes::Jacobian => m.jacobian_batch(x[0], out),
            Lanes::Rnea(env) => {
                let env = Environment { f_tip: Wrench::from_row_slice(x[3]), ..env };
                m.rnea_batch(x[0], x[1], x[2], &env, out)
            }
            Lanes::Mass => m.mass_matrix_batch(x[0], out),
        }
    }
}

/// [`Robot::eval`] with a lane kernel for batches.
pub(super) struct WithLanes<'a> {
    robot: &'a Robot,
    lanes: Lanes,
}

impl WithLanes<'_> {
    pub(super) fn eval<'py, F>(
        &self,
        py: Python<'py>,
        inputs: &[(&In<'py>, usize)],
        out_tail: &[usize],
        what: &str,
        f: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Model, &mut Data, &[&[f64]], &mut [f64]) -> Result<(), poe_core::Error> + Sync + Send,
    {
        self.robot.eval_impl(py, inputs, out_tail, what, f, Some(self.lanes))
    }
}

/// A batch through the lane kernel, in tasks of [`LANE_ROWS_PER_TASK`] rows on rayon's threads
/// with the GIL released. A task whose kernel fails is redone row by row with the scalar `f`,
/// so an error names the same first bad row, with the same message, as the scalar batch.
fn run_lanes<F>(
    py: Python<'_>,
    model: &Model,
    lanes: Lanes,
    rows: usize,
    stride: usize,
    owned: &[(Vec<f64>, usize, bool)],
    f: &F,
) -> Result<Vec<f64>, (usize, poe_core::Error)>
where
    F: Fn(&Model, &mut Data, &[&[f64]], &mut [f64]) -> Result<(), poe_core::Error> + Sync + Send,
{
    use rayon::prelude::*;
    let mut out = vec![0.0; rows * stride];
    if rows == 0 || stride == 0 {
        return Ok(out);
    }
    py.detach(|| {
        out.par_chunks_mut(LANE_ROWS_PER_TASK * stride).enumerate().try_for_each(|(c, o)| {
            let (k0, k1) = (c * LANE_ROWS_PER_TASK, c * LANE_ROWS_PER_TASK + o.len() / stride);
            let mut x: [&[f64]; MAX_INPUTS] = [&[]; MAX_INPUTS];
            for (i, (v, w, batched)) in owned.iter().enumerate() {
                x[i] = if *batched { &v[k0 * w..k1 * w] } else { &v[..] };
            }
            if lanes.run(model, &x[..owned.len()], o).is_ok() {
                return Ok(());
            }
            let mut d = Data::new(model);
            for k in k0..k1 {
                for (i, (v, w, batched)) in owned.iter().enumerate() {
                    x[i] = if *batched { &v[k * w..(k + 1) * w] } else { &v[..] };
                }
                f(model, &mut d, &x[..owned.len()], &mut o[(k - k0) * stride..(k - k0 + 1) * stride])
                    .map_err(|e| (k, e))?;
            }
            Ok(())
        })
    })?;
    Ok(out)
}

pub(super) fn copy_into(out: &mut [f64], x: &[f64]) {
    out.copy_from_slice(x);
}

/// `f_tip` as an input of width 6 (zeros when None).
pub(super) fn f_tip_input<'py>(f_tip: Option<&Bound<'py, PyAny>>) -> PyResult<In<'py>> {
    match opt_array(f_tip, "f_tip")? {
        Some(a) => Ok(a),
        // Made in Rust, not as a NumPy array: a default costs no allocation on the Python heap.
        None => Ok(In::owned(vec![0.0; 6], &[6], "f_tip")),
    }
}

pub(super) fn pose_input<'py>(target: &Bound<'py, PyAny>, name: &'static str) -> PyResult<In<'py>> {
    array(target, name)
}

pub(super) fn kind_name(k: JointKind) -> &'static str {
    match k {
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
    }
}

pub(super) fn check_finite(a: &In<'_>) -> PyResult<()> {
    match poe_core::first_non_finite(a.slice()) {
        Some(i) => Err(errors::invalid_input(format!("{}: entry {i} (flat index) is not a finite number", a.name))),
        None => Ok(()),
    }
}

/// Writes a 6 × n Jacobian view row-major.
pub(super) fn write_jacobian(o: &mut [f64], j: &poe_core::JacobianView<'_>, n: usize) {
    for r in 0..6 {
        for c in 0..n {
            o[r * n + c] = j[(r, c)];
        }
    }
}
