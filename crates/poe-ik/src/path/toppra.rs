//! Time-optimal path parameterization by reachability analysis — TOPP-RA (H. Pham and Q.-C.
//! Pham, "A new approach to time-optimal path parameterization based on reachability analysis",
//! IEEE T-RO 34(3), 2018; issue #18 item 1).
//!
//! A joint path θ(s), s ∈ [0, 1], is retimed as s(t). With x = ṡ² and u = s̈,
//!
//! ```text
//! θ̇ = θ′ ṡ,    θ̈ = θ′ u + θ″ x,    τ = a(s) u + b(s) x + c(s),
//! a = M(θ) θ′,  b = M(θ) θ″ + C(θ, θ′) θ′,  c = g(θ)
//! ```
//!
//! (a, b and c from poe's RNEA along the path: a = RNEA(θ, 0, θ′) and b = RNEA(θ, θ′, θ″) without
//! gravity or tip wrench, c = RNEA(θ, 0, 0) with both — no numeric differentiation of torques). On a grid
//! s_0 < … < s_m, x_{i+1} = x_i + 2Δ_i u_i (s̈ constant on each segment) and the limits are
//! imposed at each grid point on (u_i, x_i) (collocation):
//! |θ′_j| √x ≤ v_j, |θ′_j u + θ″_j x| ≤ α_j, |a_j u + b_j x + c_j| ≤ τ_j.
//!
//! 1. Backward pass: the controllable sets K_i = [lo_i, hi_i] — the x at s_i from which some
//!    admissible u reaches K_{i+1} — from K_m = {x_end}; each end of each K_i is a
//!    two-variable linear program (max or min x over (u, x)).
//! 2. Forward pass: from x_0 = x_start, the greatest admissible u_i that keeps x_{i+1} in
//!    K_{i+1} (a one-variable LP: an interval of u).
//! 3. t_{i+1} = t_i + 2Δ_i / (√x_i + √x_{i+1}).
//!
//! The two-variable LPs are solved exactly: for fixed x the admissible u form an interval
//! [L(x), U(x)], L the maximum of the rows' lines and U their minimum, so g(x) = U(x) − L(x) is
//! concave and piecewise linear, and its largest (smallest) root is reached by Newton steps from
//! the upper (lower) bound of x, each landing on the root of the active pieces — a finite,
//! monotone sequence (at most one step per row). Everything is allocated once, at setup.

use crate::path::joint::JointTrajectory;
use crate::path::spline::{CubicSpline, SplineError, end_slopes};
use poe_core::{Data, Environment, MAX_DOF, Model};
use serde::Serialize;

/// The grid of the default retiming: 201 points in s, as the issue's toppra measurement.
pub const DEFAULT_GRID_POINTS: usize = 201;

/// Why a path could not be retimed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ToppraError {
    /// The waypoints or options are not usable (named).
    #[error("{0}")]
    Input(String),
    /// The path's spline could not be built.
    #[error("the joint path: {0}")]
    Spline(#[from] SplineError),
    /// No admissible speed exists at this point of the path: e.g. gravity alone needs more than
    /// an effort limit. Names the constraint that binds there.
    #[error(
        "no admissible speed at s = {s:.6} (grid point {grid_point}): the {quantity} limit of joint {joint} cannot be met there"
    )]
    Infeasible { s: f64, grid_point: usize, joint: usize, quantity: Quantity },
    /// The dynamics could not be evaluated (poe-core's error).
    #[error("the dynamics along the path: {0}")]
    Dynamics(#[from] poe_core::Error),
}

/// The kind of a limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Quantity {
    Velocity,
    Acceleration,
    Effort,
    /// Not a limit here: reaching the next controllable set binds — a limit further along (or
    /// the end state) makes the motion brake or hold its speed. (A segment that ends on the
    /// velocity limit is reported as `Velocity` of the joint that sets it.)
    Controllability,
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Quantity::Velocity => "velocity",
            Quantity::Acceleration => "acceleration",
            Quantity::Effort => "effort",
            Quantity::Controllability => "controllability",
        })
    }
}

/// A joint path θ(s), s ∈ [0, 1]: one clamped cubic spline per joint through waypoints placed by
/// chord length, s_k = Σ_{l ≤ k} ‖θ_l − θ_{l−1}‖ / Σ ‖θ_l − θ_{l−1}‖ (waypoints that repeat the
/// previous one are dropped), with the end slopes of the parabola through the three end
/// waypoints. Chord length makes ‖θ′‖ ≈ the path's length everywhere: a plan's own samples are
/// uniform in *its* time, so at a start at rest they crowd together and θ′ → 0 there, where a
/// time-optimal profile would then take a huge s̈ that the limits checked at the grid points
/// allow but the motion between them does not.
#[derive(Clone, Debug, PartialEq)]
pub struct JointPath {
    splines: Vec<CubicSpline>,
    knots: Vec<f64>,
    sources: Vec<usize>,
}

impl JointPath {
    /// The path through `q` (N × n row-major, N ≥ 2, not all equal).
    ///
    /// # Errors
    /// [`ToppraError::Input`] for sizes that do not fit, non-finite positions or a path that
    /// does not move; [`ToppraError::Spline`] if a spline cannot be built.
    pub fn through(q: &[f64], n: usize) -> Result<JointPath, ToppraError> {
        if n == 0 || n > MAX_DOF || !q.len().is_multiple_of(n) || q.len() / n < 2 {
            return Err(ToppraError::Input(format!(
                "waypoints: expected N × {n} values with N ≥ 2 and 1 ≤ n ≤ {MAX_DOF}, got {}",
                q.len()
            )));
        }
        if let Some(k) = q.iter().position(|v| !v.is_finite()) {
            return Err(ToppraError::Input(format!("waypoints: waypoint {} joint {} is not finite", k / n, k % n + 1)));
        }
        let rows: Vec<&[f64]> = q.chunks(n).collect();
        let dist = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
        let total: f64 = rows.windows(2).map(|w| dist(w[0], w[1])).sum();
        if !(total > 0.0 && total.is_finite()) {
            return Err(ToppraError::Input("waypoints: the path does not move (every waypoint is the same)".into()));
        }
        // Keep the waypoints that move on from the last kept one (and always the last).
        let mut kept: Vec<&[f64]> = vec![rows[0]];
        let mut sources = vec![0];
        let mut length = vec![0.0];
        for (k, r) in rows.iter().enumerate().skip(1) {
            let step = dist(kept[kept.len() - 1], r);
            if step > 1e-12 * total {
                kept.push(r);
                sources.push(k);
                length.push(length[length.len() - 1] + step);
            } else if k == rows.len() - 1 {
                let last = kept.len() - 1;
                kept[last] = r;
                sources[last] = k;
            }
        }
        if kept.len() < 2 {
            return Err(ToppraError::Input("waypoints: the path does not move".into()));
        }
        let end = length[length.len() - 1];
        let s: Vec<f64> = length.iter().map(|l| l / end).collect();
        let mut splines = Vec::with_capacity(n);
        for i in 0..n {
            let y: Vec<f64> = kept.iter().map(|r| r[i]).collect();
            let (d0, dn) = end_slopes(&s, &y);
            splines.push(CubicSpline::clamped(&s, &y, d0, dn)?);
        }
        Ok(JointPath { splines, knots: s, sources })
    }

    /// The waypoints' path parameters s_k (those kept), from 0 to 1.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The index of each kept waypoint in the input (same length as [`JointPath::knots`]).
    pub fn sources(&self) -> &[usize] {
        &self.sources
    }

    /// Where s lies among the kept waypoints: (i, f) with s = (1 − f) s_i + f s_{i+1}, f ∈ [0, 1].
    pub fn locate(&self, s: f64) -> (usize, f64) {
        let (k, i) = (&self.knots, self.piece(s));
        (i, ((s - k[i]) / (k[i + 1] - k[i])).clamp(0.0, 1.0))
    }

    /// The piece i (s_i ≤ s ≤ s_{i+1}) of the kept waypoints that holds s.
    fn piece(&self, s: f64) -> usize {
        let k = &self.knots;
        k.partition_point(|&v| v <= s).saturating_sub(1).min(k.len() - 2)
    }

    /// Joint count.
    pub fn dof(&self) -> usize {
        self.splines.len()
    }

    /// θ(s), θ′(s), θ″(s) into the first `dof()` entries of the slices.
    pub fn eval(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        // One search for every joint: the splines share the knots.
        let s = s.clamp(0.0, 1.0);
        let k = self.piece(s);
        for (i, sp) in self.splines.iter().enumerate() {
            (q[i], dq[i], ddq[i]) = sp.eval_on(k, s);
        }
    }
}

/// The limits and settings of a retiming.
#[derive(Clone, Debug, PartialEq)]
pub struct ToppraOptions {
    /// Grid points in s (at least 2).
    pub grid_points: usize,
    /// |θ̇_j| limits [rad/s or m/s] (∞: none).
    pub velocity: Vec<f64>,
    /// |θ̈_j| limits [rad/s² or m/s²] (∞: none).
    pub acceleration: Vec<f64>,
    /// |τ_j| limits [N·m or N], or `None` for no torque constraint.
    pub effort: Option<Vec<f64>>,
    /// ṡ at s = 0 and s = 1 (0: at rest).
    pub start_speed: f64,
    pub end_speed: f64,
}

impl ToppraOptions {
    /// The model's velocity limits, `acceleration` for every joint, and its effort limits when
    /// `torque`, each scaled by its factor in (0, 1]; at rest at both ends.
    pub fn from_model(model: &Model, acceleration: &[f64], torque: bool, scales: [f64; 3]) -> ToppraOptions {
        let joints = model.joints();
        ToppraOptions {
            grid_points: DEFAULT_GRID_POINTS,
            velocity: joints.iter().map(|j| j.limits.velocity * scales[0]).collect(),
            acceleration: acceleration.iter().map(|a| a * scales[1]).collect(),
            effort: torque.then(|| joints.iter().map(|j| j.limits.effort * scales[2]).collect()),
            start_speed: 0.0,
            end_speed: 0.0,
        }
    }

    fn check(&self, n: usize, torque_model: bool) -> Result<(), ToppraError> {
        let bad = |what: &str, why: String| Err(ToppraError::Input(format!("{what}: {why}")));
        if self.grid_points < 2 {
            return bad("grid_points", format!("must be at least 2, got {}", self.grid_points));
        }
        // NaN counts as not positive.
        let positive = |v: &[f64]| v.iter().position(|x| x.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater));
        for (what, v) in [("velocity", &self.velocity), ("acceleration", &self.acceleration)] {
            if v.len() != n {
                return bad(what, format!("expected {n} limits, got {}", v.len()));
            }
            if let Some(j) = positive(v) {
                return bad(what, format!("limit of joint {} must be positive, got {}", j + 1, v[j]));
            }
        }
        if let Some(e) = &self.effort {
            if !torque_model {
                return bad("effort", "torque limits need the model's dynamics (a model with masses)".into());
            }
            if e.len() != n {
                return bad("effort", format!("expected {n} limits, got {}", e.len()));
            }
            if let Some(j) = positive(e) {
                return bad("effort", format!("limit of joint {} must be positive, got {}", j + 1, e[j]));
            }
        }
        for (what, v) in [("start_speed", self.start_speed), ("end_speed", self.end_speed)] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(what, format!("must be finite and non-negative, got {v}"));
            }
        }
        Ok(())
    }
}

/// One linear constraint a·u + b·x ≤ c at a grid point, and what it limits.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Row {
    a: f64,
    b: f64,
    c: f64,
    joint: usize,
    quantity: Quantity,
}

/// The binding constraint of a segment.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Active {
    /// 1-based joint (0 for controllability).
    pub joint: usize,
    pub quantity: Quantity,
}

/// A time-optimal parameterization: the grid, x = ṡ² at it, u = s̈ on each segment, the times.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    pub s: Vec<f64>,
    /// ṡ² at the grid points.
    pub x: Vec<f64>,
    /// s̈ on each of the m segments.
    pub u: Vec<f64>,
    /// t at the grid points [s].
    pub t: Vec<f64>,
    /// The constraint that set u on each segment.
    pub active: Vec<Active>,
}

impl Profile {
    /// The retimed motion's duration [s].
    pub fn duration(&self) -> f64 {
        self.t.last().copied().unwrap_or(0.0)
    }

    /// s, ṡ, s̈ at time `t` (clamped to [0, duration]).
    pub fn state(&self, t: f64) -> (f64, f64, f64) {
        let t = t.clamp(0.0, self.duration());
        self.state_on(self.segment(t), t)
    }

    /// The segment i (t_i ≤ t ≤ t_{i+1}) that holds time `t` in [0, duration].
    pub(crate) fn segment(&self, t: f64) -> usize {
        let m = self.u.len();
        match self.t.binary_search_by(|v| v.total_cmp(&t)) {
            Ok(i) => i.min(m - 1),
            Err(i) => i.saturating_sub(1).min(m - 1),
        }
    }

    /// [`Profile::state`] on segment i (from [`Profile::segment`]).
    pub(crate) fn state_on(&self, i: usize, t: f64) -> (f64, f64, f64) {
        let (tau, v0, u) = (t - self.t[i], self.x[i].sqrt(), self.u[i]);
        let s = (self.s[i] + v0 * tau + 0.5 * u * tau * tau).clamp(self.s[i], self.s[i + 1]);
        (s, (v0 + u * tau).max(0.0), u)
    }

    /// The retimed joint trajectory sampled every `dt` from 0 to the duration (its last sample
    /// at the duration): θ(s(t)), θ′ṡ, θ′s̈ + θ″ṡ².
    ///
    /// # Errors
    /// [`ToppraError::Input`] for a non-positive `dt` or more than 10⁷ samples.
    pub fn sample(&self, path: &JointPath, dt: f64) -> Result<JointTrajectory, ToppraError> {
        let d = self.duration();
        if !(dt > 0.0 && dt.is_finite()) || d / dt > 1e7 {
            return Err(ToppraError::Input(format!("dt: must be positive and give at most 10^7 samples, got {dt}")));
        }
        let n = path.dof();
        let steps = (d / dt).ceil().max(1.0) as usize;
        let mut traj = JointTrajectory::new(n);
        let (mut q, mut dq, mut ddq) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
        let (mut qd, mut qdd) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        for k in 0..=steps {
            let t = (k as f64 * dt).min(d);
            let (s, sd, sdd) = self.state(t);
            path.eval(s, &mut q, &mut dq, &mut ddq);
            for i in 0..n {
                qd[i] = dq[i] * sd;
                qdd[i] = dq[i] * sdd + ddq[i] * sd * sd;
            }
            traj.push(t, &q[..n], &qd[..n], &qdd[..n]);
        }
        Ok(traj)
    }
}

/// The time-optimal parameterization of `path` under `opts` (module docs). `model` gives the
/// dynamics for the torque limits (gravity from `env`; friction is not modelled); it may be
/// any model with `path.dof()` joints when `opts.effort` is `None`.
///
/// # Errors
/// [`ToppraError::Input`] for options that do not fit the path, [`ToppraError::Infeasible`]
/// where no admissible speed exists, [`ToppraError::Dynamics`] if RNEA fails.
pub fn toppra(
    model: &Model,
    env: &Environment,
    path: &JointPath,
    opts: &ToppraOptions,
) -> Result<Profile, ToppraError> {
    let n = path.dof();
    if model.dof() != n {
        return Err(ToppraError::Input(format!("the model has {} joints, the path {n}", model.dof())));
    }
    opts.check(n, model.check_dynamics().is_ok())?;
    let m = opts.grid_points - 1;
    let s: Vec<f64> = (0..=m).map(|i| i as f64 / m as f64).collect();
    let Constraints { rows, xmax, xmax_joint } = constraint_rows(model, env, path, opts, &s)?;
    let per = rows.len() / (m + 1);
    let at = |i: usize| &rows[i * per..(i + 1) * per];
    // Backward pass: the controllable sets.
    let x_end = opts.end_speed * opts.end_speed;
    if x_end > xmax[m] * (1.0 + 1e-12) {
        return Err(infeasible_velocity(path, &s, m));
    }
    let mut lo = vec![0.0; m + 1];
    let mut hi = vec![0.0; m + 1];
    (lo[m], hi[m]) = (x_end, x_end);
    let mut scratch: Vec<Row> = Vec::with_capacity(per + 2);
    for i in (0..m).rev() {
        let d = s[i + 1] - s[i];
        scratch.clear();
        scratch.extend_from_slice(at(i));
        scratch.push(Row { a: 2.0 * d, b: 1.0, c: hi[i + 1], joint: 0, quantity: Quantity::Controllability });
        scratch.push(Row { a: -2.0 * d, b: -1.0, c: -lo[i + 1], joint: 0, quantity: Quantity::Controllability });
        let top = extreme(&scratch, 0.0, xmax[i], true);
        let bottom = extreme(&scratch, 0.0, xmax[i], false);
        match (top, bottom) {
            (Ok(h), Ok(l)) => (lo[i], hi[i]) = (l.min(h), h),
            (Err(row), _) | (_, Err(row)) => {
                return Err(ToppraError::Infeasible {
                    s: s[i],
                    grid_point: i,
                    joint: row.joint,
                    quantity: row.quantity,
                });
            }
        }
    }
    let x_start = opts.start_speed * opts.start_speed;
    if x_start > hi[0] * (1.0 + 1e-12) + 1e-300 {
        return Err(ToppraError::Input(format!(
            "start_speed: {} is above the largest admissible ṡ at s = 0, {}",
            opts.start_speed,
            hi[0].sqrt()
        )));
    }
    if x_start < lo[0] * (1.0 - 1e-12) - 1e-300 {
        return Err(ToppraError::Input(format!(
            "start_speed: {} is below the smallest ṡ at s = 0 from which the path can be followed, {}",
            opts.start_speed,
            lo[0].sqrt()
        )));
    }
    // Forward pass: the greatest admissible u that stays controllable.
    let mut x = vec![0.0; m + 1];
    let mut u = vec![0.0; m];
    let mut active = Vec::with_capacity(m);
    x[0] = x_start.min(hi[0]);
    for i in 0..m {
        let d = s[i + 1] - s[i];
        let (mut lower, mut upper, mut bind) =
            (f64::NEG_INFINITY, f64::INFINITY, Active { joint: 0, quantity: Quantity::Controllability });
        for r in at(i) {
            let v = (r.c - r.b * x[i]) / r.a;
            if r.a > 0.0 && v < upper {
                upper = v;
                bind = Active { joint: r.joint, quantity: r.quantity };
            } else if r.a < 0.0 && v > lower {
                lower = v;
            }
        }
        let reach = (hi[i + 1] - x[i]) / (2.0 * d);
        if reach <= upper {
            upper = reach;
            bind = Active { joint: 0, quantity: Quantity::Controllability };
        }
        lower = lower.max((lo[i + 1] - x[i]) / (2.0 * d));
        // The greatest admissible u; where rounding leaves the interval empty, its lower end.
        u[i] = if upper >= lower { upper } else { lower };
        x[i + 1] = (x[i] + 2.0 * d * u[i]).clamp(lo[i + 1], hi[i + 1]).max(0.0);
        u[i] = (x[i + 1] - x[i]) / (2.0 * d);
        // Reaching the next set's top where that top is the velocity limit: the velocity binds.
        if bind.quantity == Quantity::Controllability && x[i + 1] >= xmax[i + 1] * (1.0 - 1e-9) {
            bind = Active { joint: xmax_joint[i + 1], quantity: Quantity::Velocity };
        }
        active.push(bind);
    }
    let mut t = vec![0.0; m + 1];
    for i in 0..m {
        let speed = x[i].sqrt() + x[i + 1].sqrt();
        if speed.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(ToppraError::Infeasible {
                s: s[i],
                grid_point: i,
                joint: active[i].joint,
                quantity: active[i].quantity,
            });
        }
        t[i + 1] = t[i] + 2.0 * (s[i + 1] - s[i]) / speed;
    }
    Ok(Profile { s, x, u, t, active })
}

/// The error for an end speed above the velocity limit at s = 1.
fn infeasible_velocity(path: &JointPath, s: &[f64], i: usize) -> ToppraError {
    let n = path.dof();
    let (mut q, mut dq, mut ddq) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
    path.eval(s[i], &mut q, &mut dq, &mut ddq);
    let joint = (0..n).max_by(|a, b| dq[*a].abs().total_cmp(&dq[*b].abs())).unwrap_or(0) + 1;
    ToppraError::Infeasible { s: s[i], grid_point: i, joint, quantity: Quantity::Velocity }
}

/// τ = a s̈ + b ṡ² + c along the path at θ with θ′, θ″ (module docs): a = RNEA(θ, 0, θ′) and
/// b = RNEA(θ, θ′, θ″) without gravity or tip wrench, c = RNEA(θ, 0, 0) with `env`'s; friction is not modelled.
/// Written to `abc[0..3][..n]`.
fn torque_coefficients(
    model: &Model,
    data: &mut Data,
    env: &Environment,
    q: &[f64],
    dq: &[f64],
    ddq: &[f64],
    abc: &mut [[f64; MAX_DOF]; 3],
) -> Result<(), poe_core::Error> {
    let n = q.len();
    let zeros = [0.0; MAX_DOF];
    // a and b are the parts that scale with s̈ and ṡ²: no gravity and no tip wrench (c has both).
    let no_gravity =
        Environment { gravity: nalgebra::Vector3::zeros(), f_tip: poe_core::Wrench::zeros(), friction: 0.0 };
    let with_gravity = Environment { friction: 0.0, ..*env };
    abc[0][..n].copy_from_slice(model.rnea(data, q, &zeros[..n], dq, &no_gravity)?);
    abc[1][..n].copy_from_slice(model.rnea(data, q, dq, ddq, &no_gravity)?);
    abc[2][..n].copy_from_slice(model.rnea(data, q, &zeros[..n], &zeros[..n], &with_gravity)?);
    Ok(())
}

/// The rows (acceleration, then effort, per joint, both signs) at every grid point, the
/// velocity bound on x there and the (1-based) joint that sets it.
fn constraint_rows(
    model: &Model,
    env: &Environment,
    path: &JointPath,
    opts: &ToppraOptions,
    s: &[f64],
) -> Result<Constraints, ToppraError> {
    let n = path.dof();
    let per = 2 * n * (1 + usize::from(opts.effort.is_some()));
    let mut rows = Vec::with_capacity(per * s.len());
    let mut xmax = Vec::with_capacity(s.len());
    let mut xmax_joint = Vec::with_capacity(s.len());
    let mut data = Data::new(model);
    let (mut q, mut dq, mut ddq) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
    let mut abc = [[0.0; MAX_DOF]; 3];
    for &si in s {
        path.eval(si, &mut q, &mut dq, &mut ddq);
        let (mut bound, mut joint) = (f64::INFINITY, 0);
        for j in 0..n {
            if dq[j] != 0.0 && (opts.velocity[j] / dq[j]).powi(2) < bound {
                (bound, joint) = ((opts.velocity[j] / dq[j]).powi(2), j + 1);
            }
        }
        xmax.push(bound);
        xmax_joint.push(joint);
        for j in 0..n {
            let lim = opts.acceleration[j];
            let (jj, qa) = (j + 1, Quantity::Acceleration);
            rows.push(Row { a: dq[j], b: ddq[j], c: lim, joint: jj, quantity: qa });
            rows.push(Row { a: -dq[j], b: -ddq[j], c: lim, joint: jj, quantity: qa });
        }
        if let Some(effort) = &opts.effort {
            torque_coefficients(model, &mut data, env, &q[..n], &dq[..n], &ddq[..n], &mut abc)?;
            let [a, b, c] = &abc;
            for j in 0..n {
                let (jj, qe) = (j + 1, Quantity::Effort);
                rows.push(Row { a: a[j], b: b[j], c: effort[j] - c[j], joint: jj, quantity: qe });
                rows.push(Row { a: -a[j], b: -b[j], c: effort[j] + c[j], joint: jj, quantity: qe });
            }
        }
    }
    Ok(Constraints { rows, xmax, xmax_joint })
}

/// What [`constraint_rows`] gives: the rows, and per grid point the velocity bound on x and the
/// (1-based) joint that sets it.
struct Constraints {
    rows: Vec<Row>,
    xmax: Vec<f64>,
    xmax_joint: Vec<usize>,
}

/// The largest (`maximize`) or smallest x in [xlo, xhi] for which some u satisfies every row,
/// or the row that binds where none does (module docs: Newton steps on the concave
/// g(x) = U(x) − L(x)).
fn extreme(rows: &[Row], xlo: f64, xhi: f64, maximize: bool) -> Result<f64, Row> {
    // Rows without u bound x alone.
    let (mut xlo, mut xhi) = (xlo, xhi);
    let mut worst = rows[0];
    for r in rows.iter().filter(|r| r.a == 0.0) {
        if r.b > 0.0 && r.c / r.b < xhi {
            (xhi, worst) = (r.c / r.b, *r);
        } else if r.b < 0.0 && r.c / r.b > xlo {
            (xlo, worst) = (r.c / r.b, *r);
        } else if r.b == 0.0 && r.c < 0.0 {
            return Err(*r);
        }
    }
    if xlo > xhi * (1.0 + 1e-12) + 1e-300 {
        return Err(worst);
    }
    let mut x = if maximize { xhi } else { xlo };
    if !x.is_finite() {
        // No velocity limit along this piece of path: x is bounded by the other rows only.
        x = if maximize { 1e12 } else { 0.0 };
    }
    for _ in 0..rows.len() + 2 {
        // U(x): min over a > 0 of (c − b x)/a; L(x): max over a < 0; slope of each line −b/a.
        let (mut up, mut low) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut up_row, mut low_row) = (worst, worst);
        for r in rows.iter().filter(|r| r.a != 0.0) {
            let v = (r.c - r.b * x) / r.a;
            if r.a > 0.0 && v < up {
                (up, up_row) = (v, *r);
            } else if r.a < 0.0 && v > low {
                (low, low_row) = (v, *r);
            }
        }
        let g = up - low;
        let tol = 1e-12 * (1.0 + up.abs().min(1e300) + low.abs().min(1e300));
        if g >= -tol || !g.is_finite() {
            return Ok(x);
        }
        // The slope of g on the side we move to: the active pieces there.
        let (mut su, mut sl) = (
            if maximize { f64::NEG_INFINITY } else { f64::INFINITY },
            if maximize { f64::INFINITY } else { f64::NEG_INFINITY },
        );
        for r in rows.iter().filter(|r| r.a != 0.0) {
            let v = (r.c - r.b * x) / r.a;
            let slope = -r.b / r.a;
            if r.a > 0.0 && (v - up).abs() <= tol {
                su = if maximize { su.max(slope) } else { su.min(slope) };
            } else if r.a < 0.0 && (v - low).abs() <= tol {
                sl = if maximize { sl.min(slope) } else { sl.max(slope) };
            }
        }
        let slope = su - sl;
        let culprit = if up_row.quantity == Quantity::Controllability { low_row } else { up_row };
        // Moving left (maximize) g changes by −slope per unit; moving right by +slope.
        // g < 0 here. Maximizing, x moves left, which raises g only where its left slope is
        // negative; minimizing, x moves right, which needs a positive right slope. Either way
        // the Newton step is −g / slope.
        let rising = if maximize { slope < 0.0 } else { slope > 0.0 };
        let step = -g / slope;
        if !rising || !step.is_finite() {
            return Err(culprit);
        }
        x += step;
        if x < xlo - 1e-12 * (1.0 + xlo.abs()) || x > xhi + 1e-12 * (1.0 + xhi.abs()) {
            return Err(culprit);
        }
    }
    Ok(x)
}
