//! The jerk stage after TOPP-RA (issue #18 item 2): a time-optimal profile has a piecewise-
//! constant s̈, so joint accelerations jump at its grid points. This stage makes them continuous
//! and bounds the jerk, at a slowdown it states.
//!
//! 1. **Box smoothing of s(t).** With s extended as 0 before the start and 1 after the end (at
//!    rest), s_w(t) = (1/w) ∫_{t−w}^{t} s(τ) dτ for t ∈ [0, T + w]. Then ṡ_w(t) = (s(t) −
//!    s(t − w))/w, s̈_w(t) = (ṡ(t) − ṡ(t − w))/w is continuous (ṡ is), and s⃛_w = (s̈(t) −
//!    s̈(t − w))/w is bounded by 2 max|s̈| / w. s_w runs from 0 to 1 over T + w and starts and ends
//!    with ṡ = s̈ = 0. The integral of s is exact (s is quadratic on each segment).
//! 2. **Time stretch λ ≥ 1.** An average can exceed a limit where the optimal profile rode it, so
//!    the motion is slowed uniformly, s(t) = s_w(t/λ): θ̇ scales by 1/λ and θ′s̈ + θ″ṡ² by 1/λ²; for
//!    every sample and joint the smallest λ that meets the velocity, acceleration and torque limits
//!    (τ = (a s̈_w + b ṡ_w²)/λ² + c, the gravity torque c unscaled) is solved in closed form, and λ is
//!    the largest of them over the stored samples. These are fixed on the smoothed clock, uniform
//!    at the period h nearest `dt` that divides T + w, and stored at t_k = λ k h, so their needs do
//!    not depend on λ and one pass gives the λ that makes every stored sample exact.
//!
//! The stated slowdown is (λ(T + w) − T)/T: about w/T, since λ stays within a few 10⁻³ of 1 on
//! a chord-length path (measured: T/10 → 10.4 %, T/80 → 1.4 % on a 0.55 s Sawyer line).
//! [`with_max_jerk`] picks the smallest window (from T/100, doubling) whose peak joint jerk —
//! finite differences of θ̈ over the samples, as a plan's `peak_jerk` — is within a bound.

use super::toppra::{JointPath, Profile, ToppraError, ToppraOptions};
use crate::path::joint::JointTrajectory;
use poe_core::{Data, Environment, MAX_DOF, Model};

/// Doublings of the window [`with_max_jerk`] tries after T/100.
pub const WINDOW_DOUBLINGS: usize = 10;

/// The smoothed, re-verified retiming.
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothTiming {
    /// θ, θ̇, θ̈ at uniform times from 0 to the duration (about λ·dt apart; the last at it).
    pub trajectory: JointTrajectory,
    /// (s, ṡ, s̈, s⃛) of the path at each sample of `trajectory` (s⃛ one-sided at the grid
    /// times, where it jumps).
    pub path_state: Vec<[f64; 4]>,
    /// The window w [s].
    pub window_s: f64,
    /// The uniform time stretch λ ≥ 1 that restored the limits.
    pub stretch: f64,
    /// The time-optimal duration T [s].
    pub optimal_duration_s: f64,
    /// λ(T + w) [s].
    pub duration_s: f64,
    /// (duration − T) / T.
    pub slowdown: f64,
    /// max over joints and sample steps of |θ̈_{k+1} − θ̈_k| / Δt [rad/s³ or m/s³].
    pub peak_jerk: f64,
}

/// s, ṡ, s̈ and ∫₀ᵗ s dτ of a profile at any time, s = 0 before 0 and 1 after the end.
struct Integrated<'a> {
    profile: &'a Profile,
    /// ∫₀^{t_i} s dτ at the grid times.
    area: Vec<f64>,
}

impl<'a> Integrated<'a> {
    fn new(profile: &'a Profile) -> Integrated<'a> {
        let mut area = vec![0.0; profile.t.len()];
        for i in 0..profile.u.len() {
            let h = profile.t[i + 1] - profile.t[i];
            let (s, v, u) = (profile.s[i], profile.x[i].sqrt(), profile.u[i]);
            area[i + 1] = area[i] + s * h + v * h * h / 2.0 + u * h * h * h / 6.0;
        }
        Integrated { profile, area }
    }

    fn at(&self, t: f64) -> (f64, f64, f64, f64) {
        let p = self.profile;
        let d = p.duration();
        if t <= 0.0 {
            return (0.0, 0.0, 0.0, 0.0);
        }
        if t >= d {
            return (1.0, 0.0, 0.0, self.area[self.area.len() - 1] + (t - d));
        }
        let i = p.segment(t);
        let (s, sd, sdd) = p.state_on(i, t);
        let h = t - p.t[i];
        (s, sd, sdd, self.area[i] + p.s[i] * h + p.x[i].sqrt() * h * h / 2.0 + p.u[i] * h * h * h / 6.0)
    }

    /// s_w, ṡ_w, s̈_w, s⃛_w at t ∈ [0, T + w].
    fn smoothed(&self, t: f64, w: f64) -> (f64, f64, f64, f64) {
        let (a, b) = (self.at(t - w), self.at(t));
        (((b.3 - a.3) / w).clamp(0.0, 1.0), (b.0 - a.0) / w, (b.1 - a.1) / w, (b.2 - a.2) / w)
    }
}

/// The box-smoothed, stretched retiming of `profile` (module docs) with window `window` [s],
/// sampled at the period nearest `dt` that divides the smoothed span (× λ on the stored clock:
/// uniform, no short last step), every limit of `opts` re-verified at every sample (torques with `model` in
/// `env`, friction not modelled).
///
/// # Errors
/// [`ToppraError::Input`] for a non-positive window or dt or more than 10⁷ samples, or limits that
/// do not fit the path; [`ToppraError::Dynamics`] if RNEA fails.
pub fn smooth_timing(
    model: &Model,
    env: &Environment,
    path: &JointPath,
    profile: &Profile,
    opts: &ToppraOptions,
    window: f64,
    dt: f64,
) -> Result<SmoothTiming, ToppraError> {
    let n = path.dof();
    let t_opt = profile.duration();
    let span = t_opt + window;
    if !(window > 0.0 && window.is_finite()) {
        return Err(ToppraError::Input(format!("window: must be positive and finite, got {window}")));
    }
    if !(dt > 0.0 && dt.is_finite()) || span / dt > 1e7 {
        return Err(ToppraError::Input(format!("dt: must be positive and give at most 10^7 samples, got {dt}")));
    }
    if opts.velocity.len() != n || opts.acceleration.len() != n || opts.effort.as_ref().is_some_and(|e| e.len() != n) {
        return Err(ToppraError::Input(format!("limits: expected {n} per quantity")));
    }
    let integrated = Integrated::new(profile);
    // The samples are fixed on the smoothed clock, uniform: τ_k = k h with h = (T + w)/steps the
    // period nearest dt that divides the span (no short last step), stored at t_k = λ τ_k. The
    // need of each is then independent of λ, so one pass gives the exact λ.
    let steps = (span / dt).round().max(1.0) as usize;
    let h = span / steps as f64;
    let mut states: Vec<[f64; 4]> = Vec::with_capacity(steps + 1);
    // θ, θ′, θ″ of every sample, 3n values each.
    let mut joints: Vec<f64> = Vec::with_capacity(3 * n * (steps + 1));
    let mut data = Data::new(model);
    let no_gravity =
        Environment { gravity: nalgebra::Vector3::zeros(), f_tip: poe_core::Wrench::zeros(), friction: 0.0 };
    let with_gravity = Environment { friction: 0.0, ..*env };
    let zeros = [0.0; MAX_DOF];
    let (mut qd, mut qdd) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
    let mut lambda2 = 1.0f64;
    for k in 0..=steps {
        let tau = if k == steps { span } else { k as f64 * h };
        let (s, sd, sdd, sddd) = integrated.smoothed(tau, window);
        let (mut q, mut dq, mut ddq) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
        path.eval(s, &mut q, &mut dq, &mut ddq);
        for j in 0..n {
            qd[j] = dq[j] * sd;
            qdd[j] = dq[j] * sdd + ddq[j] * sd * sd;
            let v = qd[j].abs() / opts.velocity[j];
            lambda2 = lambda2.max(v * v).max(qdd[j].abs() / opts.acceleration[j]);
        }
        if let Some(effort) = &opts.effort {
            // τ(λ) = d/λ² + c: d = a s̈ + b ṡ² = RNEA(θ, θ̇, θ̈) without gravity (M θ̈ + C θ̇), c the
            // gravity torque. Within ±τ: λ² ≥ d/(τ − c) for d > 0, ≥ −d/(τ + c) for d < 0.
            let mut d = [0.0; MAX_DOF];
            d[..n].copy_from_slice(model.rnea(&mut data, &q[..n], &qd[..n], &qdd[..n], &no_gravity)?);
            let c = model.rnea(&mut data, &q[..n], &zeros[..n], &zeros[..n], &with_gravity)?;
            for j in 0..n {
                let room = if d[j] > 0.0 { effort[j] - c[j] } else { effort[j] + c[j] };
                if d[j] != 0.0 && room > 0.0 {
                    lambda2 = lambda2.max(d[j].abs() / room);
                }
            }
        }
        states.push([s, sd, sdd, sddd]);
        joints.extend_from_slice(&q[..n]);
        joints.extend_from_slice(&dq[..n]);
        joints.extend_from_slice(&ddq[..n]);
    }
    let stretch = lambda2.sqrt();
    let duration = stretch * span;
    let mut traj = JointTrajectory::new(n);
    let mut path_state = Vec::with_capacity(steps + 1);
    for (k, ([s, sd, sdd, sddd], j3)) in states.iter().zip(joints.chunks(3 * n)).enumerate() {
        let (q, dq, ddq) = (&j3[..n], &j3[n..2 * n], &j3[2 * n..]);
        let t = if k == steps { duration } else { stretch * (k as f64 * h) };
        let (sd, sdd, sddd) = (sd / stretch, sdd / lambda2, sddd / (lambda2 * stretch));
        path_state.push([*s, sd, sdd, sddd]);
        for j in 0..n {
            qd[j] = dq[j] * sd;
            qdd[j] = dq[j] * sdd + ddq[j] * sd * sd;
        }
        traj.push(t, q, &qd[..n], &qdd[..n]);
    }
    let peak_jerk = traj.peak_jerk();
    Ok(SmoothTiming {
        trajectory: traj,
        path_state,
        window_s: window,
        stretch,
        optimal_duration_s: t_opt,
        duration_s: duration,
        slowdown: (duration - t_opt) / t_opt.max(f64::MIN_POSITIVE),
        peak_jerk,
    })
}

/// [`smooth_timing`] with the smallest window from T/100, doubling up to [`WINDOW_DOUBLINGS`]
/// times, whose peak joint jerk is at most `max_jerk`.
///
/// # Errors
/// As [`smooth_timing`]; [`ToppraError::Input`] for a non-positive `max_jerk` or when no window
/// tried meets it (the message gives the lowest peak jerk reached).
pub fn with_max_jerk(
    model: &Model,
    env: &Environment,
    path: &JointPath,
    profile: &Profile,
    opts: &ToppraOptions,
    max_jerk: f64,
    dt: f64,
) -> Result<SmoothTiming, ToppraError> {
    if !(max_jerk > 0.0 && max_jerk.is_finite()) {
        return Err(ToppraError::Input(format!("max_jerk: must be positive and finite, got {max_jerk}")));
    }
    let mut window = profile.duration().max(dt) / 100.0;
    let mut lowest = f64::INFINITY;
    for _ in 0..=WINDOW_DOUBLINGS {
        let timing = smooth_timing(model, env, path, profile, opts, window, dt)?;
        if timing.peak_jerk <= max_jerk {
            return Ok(timing);
        }
        lowest = lowest.min(timing.peak_jerk);
        window *= 2.0;
    }
    Err(ToppraError::Input(format!(
        "max_jerk: {max_jerk} is not met by any window up to {:.4} s (the lowest peak jerk reached is {lowest:.4})",
        window / 2.0
    )))
}
