//! The poe-core `Model` behind a `poe_py.mr` call, and the small cache that keeps it.
//!
//! Modern Robotics' functions take the chain (Slist or Blist, M, Mlist, Glist) with every call.
//! Building and validating a `Model` and its `Data` from them costs ≈ 11 µs for a 7-joint arm
//! (`benches/src/bin/py_overhead_rust.rs`, `model_build`): 10 to 30 times the computation itself.
//! So the chains of the last [`CAPACITY`] distinct argument sets are kept, each keyed on the exact
//! bits of the arrays that define it (compared in full, not by a hash): a call with the same
//! arrays (the usual case: one robot, many configurations) reuses the validated model, and any
//! change of any bit builds and validates a new one. Validation therefore runs for every chain
//! that is used, once.
//!
//! Non-unit screw axes (MR allows ‖ω‖ ≠ 1) are normalised here: S = k·Ŝ with k = ‖ω‖ (‖v‖ for a
//! prismatic axis, ‖ω‖ ≤ 1e-6), and the model holds Ŝ; callers scale joint values by k.

use crate::convert::{In, fmt_shape, pose_from_slice};
use crate::errors::{self, core_with_context};
use crate::robot::screws::mr_links;
use nalgebra::{Matrix3, Vector3};
use poe_core::se3::Twist;
use poe_core::{Data, Joint, Link, MAX_DOF, Model, Pose, tolerance};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::{Arc, Mutex, TryLockError};

/// InvalidInputError naming `a` and its first NaN or infinite entry.
pub fn check_finite(a: &In<'_>) -> PyResult<()> {
    match poe_core::first_non_finite(a.slice()) {
        Some(i) => Err(errors::invalid_input(format!("{}: entry {i} (flat index) is not a finite number", a.name))),
        None => Ok(()),
    }
}

/// Chains kept (distinct argument sets); the least recently used one is dropped.
pub const CAPACITY: usize = 16;

/// ‖ω‖ at or below this makes a screw axis prismatic (MR's NearZero threshold, so that the same
/// axes are prismatic for both).
const PRISMATIC_OMEGA: f64 = 1e-6;

/// What a chain was built from, part of its cache key.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Form {
    /// Space screw axes Slist and the tool home pose M (FKinSpace, IKinSpace).
    Space,
    /// Body screw axes Blist and M (FKinBody, IKinBody): S_i = Ad_M B_i.
    Body,
    /// Screw axes alone, M = 1 (JacobianSpace with Slist, JacobianBody with Blist).
    Screws,
    /// Slist, Mlist and Glist (the dynamics functions).
    Dynamic,
}

/// A validated model, the scale k_i of each of its MR screw axes, and its scratch.
pub struct Chain {
    pub model: Model,
    pub scale: [f64; MAX_DOF],
    data: Mutex<Box<Data>>,
}

impl Chain {
    fn new(model: Model, scale: [f64; MAX_DOF]) -> Chain {
        let data = Mutex::new(Box::new(Data::new(&model)));
        Chain { model, scale, data }
    }

    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// k_i·x_i for each joint (MR joint values to the unit-axis model's).
    pub fn scaled(&self, x: &[f64]) -> [f64; MAX_DOF] {
        let mut out = [0.0; MAX_DOF];
        for (o, (a, k)) in out.iter_mut().zip(x.iter().zip(&self.scale)) {
            *o = a * k;
        }
        out
    }

    /// Runs `f` with the model and its scratch `Data` (a fresh one if another thread holds it).
    pub fn with_data<R>(&self, f: impl FnOnce(&Model, &mut Data) -> R) -> R {
        match self.data.try_lock() {
            Ok(mut d) => f(&self.model, &mut d),
            Err(TryLockError::Poisoned(p)) => {
                let mut d = p.into_inner();
                **d = Data::new(&self.model);
                f(&self.model, &mut d)
            }
            Err(TryLockError::WouldBlock) => f(&self.model, &mut Data::new(&self.model)),
        }
    }
}

struct Entry {
    form: Form,
    /// The defining arrays, concatenated (their shapes follow from the form and the length).
    key: Vec<f64>,
    chain: Arc<Chain>,
}

static CACHE: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn matches(e: &Entry, form: Form, parts: &[&[f64]]) -> bool {
    if e.form != form || e.key.len() != parts.iter().map(|p| p.len()).sum::<usize>() {
        return false;
    }
    let mut off = 0;
    parts.iter().all(|p| {
        let ok = same_bits(&e.key[off..off + p.len()], p);
        off += p.len();
        ok
    })
}

/// The chain of `form` defined by `parts` (exact bits), built by `build` on a miss. A failed
/// build is not kept, so a bad chain raises on every call.
fn cached(form: Form, parts: &[&[f64]], build: impl FnOnce() -> PyResult<Chain>) -> PyResult<Arc<Chain>> {
    {
        let mut c = CACHE.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(pos) = c.iter().position(|e| matches(e, form, parts)) {
            c[..=pos].rotate_right(1);
            return Ok(c[0].chain.clone());
        }
    }
    // Built outside the lock (validation may call into Python to make an exception).
    let chain = Arc::new(build()?);
    let mut c = CACHE.lock().unwrap_or_else(|p| p.into_inner());
    c.insert(0, Entry { form, key: parts.concat(), chain: chain.clone() });
    c.truncate(CAPACITY);
    Ok(chain)
}

/// Empties the cache (tests: a build after this validates again).
pub fn clear() {
    CACHE.lock().unwrap_or_else(|p| p.into_inner()).clear();
}

/// Number of chains kept.
pub fn len() -> usize {
    CACHE.lock().unwrap_or_else(|p| p.into_inner()).len()
}

/// n of MR's (6, n) screw-axis array (a (6,) array is one axis); ValueError for another shape.
pub fn screw_count(s: &In<'_>) -> PyResult<usize> {
    match s.shape() {
        [6] => Ok(1),
        [6, n] => Ok(*n),
        other => Err(PyValueError::new_err(format!(
            "{}: expected shape (6, n) (one screw axis (ω, v) per column), got {}",
            s.name,
            fmt_shape(other)
        ))),
    }
}

/// The unit axes Ŝ_i (rows) and scales k_i of MR's (6, n) columns S_i = k_i·Ŝ_i.
fn unit_axes(s: &In<'_>, n: usize) -> PyResult<(Vec<Twist>, [f64; MAX_DOF])> {
    if n == 0 || n > MAX_DOF {
        return Err(errors::invalid_model(format!(
            "{}: a chain must have 1 to {MAX_DOF} joints, got {n} screw axes",
            s.name
        )));
    }
    check_finite(s)?;
    let v = s.slice();
    let mut rows = Vec::with_capacity(n);
    let mut scale = [1.0; MAX_DOF];
    for i in 0..n {
        let col = Twist::from_fn(|r, _| v[r * n + i]);
        let (w, lin) = (Vector3::new(col[0], col[1], col[2]).norm(), Vector3::new(col[3], col[4], col[5]).norm());
        let k = if w > PRISMATIC_OMEGA { w } else { lin };
        if k == 0.0 {
            return Err(PyValueError::new_err(format!("{}: screw axis {i} is zero", s.name)));
        }
        scale[i] = k;
        rows.push(col / k);
    }
    Ok((rows, scale))
}

fn joints(rows: &[Twist]) -> Vec<Joint> {
    rows.iter()
        .enumerate()
        .map(|(i, s)| {
            let name = format!("joint{}", i + 1);
            if Vector3::new(s[0], s[1], s[2]).norm() <= tolerance::UNIT_AXIS {
                Joint::prismatic(&name, *s)
            } else {
                Joint::revolute(&name, *s)
            }
        })
        .collect()
}

/// M (4, 4), finite and in SE(3) (InvalidModelError, as `Robot.from_screws`).
fn tool_pose(m: &In<'_>) -> PyResult<Pose> {
    check_finite(m)?;
    pose_from_slice(m.slice(), m.name).map_err(errors::as_invalid_model)
}

fn model(rows: &[Twist], links: &[Link], tool: Pose, what: &str) -> PyResult<Model> {
    Model::new(&joints(rows), links, tool).map_err(|e| core_with_context(&e, what))
}

/// Unit inertias at M (a kinematic chain: dynamics are never asked of it).
fn unit_links(n: usize, tool: Pose) -> Vec<Link> {
    (1..=n).map(|i| Link::new(&format!("link{i}"), 1.0, tool, Matrix3::identity())).collect()
}

/// The kinematic chain of `form` (Space, Body or Screws) of screw axes `s` (6, n) and, for Space
/// and Body, the tool home pose `m` (4, 4, shape already checked).
pub fn kinematic(form: Form, s: &In<'_>, m: Option<&In<'_>>) -> PyResult<Arc<Chain>> {
    let n = screw_count(s)?;
    let nf = [n as f64];
    let parts: [&[f64]; 3] = [&nf, s.slice(), m.map_or(&[], |m| m.slice())];
    cached(form, &parts, || {
        let (rows, scale) = unit_axes(s, n)?;
        let tool = match m {
            Some(m) => tool_pose(m)?,
            None => Pose::IDENTITY,
        };
        let rows: Vec<Twist> = match form {
            // S_i = Ad_M B_i: the body axes seen from {s} at the home pose.
            Form::Body => rows.iter().map(|b| tool.act_twist(b)).collect(),
            _ => rows,
        };
        let what = if form == Form::Body { "Blist" } else { s.name };
        Ok(Chain::new(model(&rows, &unit_links(n, tool), tool, what)?, scale))
    })
}

/// The dynamic chain of Slist (6, n), Mlist (n + 1, 4, 4) and Glist (n, 6, 6); ValueError for
/// shapes that do not fit together.
pub fn dynamic(mlist: &In<'_>, glist: &In<'_>, slist: &In<'_>) -> PyResult<Arc<Chain>> {
    let n = screw_count(slist)?;
    if mlist.shape() != [n + 1, 4, 4] {
        return Err(PyValueError::new_err(format!(
            "Mlist: expected {} frames of shape (4, 4) for {n} joints, i.e. shape ({}, 4, 4), got shape {}",
            n + 1,
            n + 1,
            fmt_shape(mlist.shape())
        )));
    }
    if glist.shape() != [n, 6, 6] {
        return Err(PyValueError::new_err(format!(
            "Glist: expected {n} inertias of shape (6, 6) for {n} joints, i.e. shape ({n}, 6, 6), got shape {}",
            fmt_shape(glist.shape())
        )));
    }
    let nf = [n as f64];
    let parts: [&[f64]; 4] = [&nf, slist.slice(), mlist.slice(), glist.slice()];
    cached(Form::Dynamic, &parts, || {
        let (rows, scale) = unit_axes(slist, n)?;
        check_finite(mlist)?;
        check_finite(glist)?;
        let (links, tool) = mr_links(mlist.slice(), glist.slice(), n)?;
        Ok(Chain::new(model(&rows, &links, tool, "Slist, Mlist, Glist")?, scale))
    })
}
