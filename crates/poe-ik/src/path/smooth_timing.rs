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
//!    the largest of them over the samples the stretched motion is stored at (which move with λ:
//!    repeated until no sample needs more, at most [`STRETCH_ROUNDS`] rounds).
//!
//! The stated slowdown is (λ(T + w) − T)/T: about w/T, since λ stays within a few 10⁻³ of 1 on
//! a chord-length path (measured: T/10 → 10.4 %, T/80 → 1.4 % on a 0.55 s Sawyer line).
//! [`with_max_jerk`] picks the smallest window (from T/100, doubling) whose peak joint jerk —
//! finite differences of θ̈ over the samples, as a plan's `peak_jerk` — is within a bound.

use super::toppra::{JointPath, Profile, ToppraError, ToppraOptions, torque_coefficients};
use crate::path::joint::JointTrajectory;
use poe_core::{Data, Environment, MAX_DOF, Model};

/// Doublings of the window [`with_max_jerk`] tries after T/100.
pub const WINDOW_DOUBLINGS: usize = 10;
/// Rounds of the stretch (module docs, step 2) at most.
pub const STRETCH_ROUNDS: usize = 8;

/// The smoothed, re-verified retiming.
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothTiming {
    /// θ, θ̇, θ̈ every `dt` from 0 to the duration (the last sample at it).
    pub trajectory: JointTrajectory,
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
        let (s, sd, sdd) = p.state(t);
        let m = p.u.len();
        let i = match p.t.binary_search_by(|v| v.total_cmp(&t)) {
            Ok(i) => i.min(m - 1),
            Err(i) => i.saturating_sub(1).min(m - 1),
        };
        let h = t - p.t[i];
        (s, sd, sdd, self.area[i] + p.s[i] * h + p.x[i].sqrt() * h * h / 2.0 + p.u[i] * h * h * h / 6.0)
    }

    /// s_w, ṡ_w, s̈_w at t ∈ [0, T + w].
    fn smoothed(&self, t: f64, w: f64) -> (f64, f64, f64) {
        let (a, b) = (self.at(t - w), self.at(t));
        (((b.3 - a.3) / w).clamp(0.0, 1.0), (b.0 - a.0) / w, (b.1 - a.1) / w)
    }
}

/// The box-smoothed, stretched retiming of `profile` (module docs) with window `window` [s],
/// sampled every `dt`, every limit of `opts` re-verified at every sample (torques with `model` in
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
    let (mut q, mut dq, mut ddq) = ([0.0; MAX_DOF], [0.0; MAX_DOF], [0.0; MAX_DOF]);
    let mut data = Data::new(model);
    let mut abc = [[0.0; MAX_DOF]; 3];
    // The λ² the smoothed motion needs at its time τ to meet every limit there.
    let mut need = |tau: f64| -> Result<f64, ToppraError> {
        let (s, sd, sdd) = integrated.smoothed(tau, window);
        path.eval(s, &mut q, &mut dq, &mut ddq);
        let mut l2 = 0.0f64;
        for j in 0..n {
            let v = (dq[j] * sd).abs() / opts.velocity[j];
            let acc = (dq[j] * sdd + ddq[j] * sd * sd).abs() / opts.acceleration[j];
            l2 = l2.max(v * v).max(acc);
        }
        if let Some(effort) = &opts.effort {
            torque_coefficients(model, &mut data, env, &q[..n], &dq[..n], &ddq[..n], &mut abc)?;
            for j in 0..n {
                // (a s̈ + b ṡ²)/λ² + c within ±τ: λ² ≥ d/(τ − c) for d > 0, ≥ −d/(τ + c) for d < 0.
                let d = abc[0][j] * sdd + abc[1][j] * sd * sd;
                let room = if d > 0.0 { effort[j] - abc[2][j] } else { effort[j] + abc[2][j] };
                if d != 0.0 && room > 0.0 {
                    l2 = l2.max(d.abs() / room);
                }
            }
        }
        Ok(l2)
    };
    // The stretch: the largest need at the samples the stretched motion is stored at, which move
    // with λ — so iterate (λ only grows; two or three rounds in practice).
    let mut lambda2 = 1.0f64;
    let mut settled = false;
    for _ in 0..STRETCH_ROUNDS {
        let duration = lambda2.sqrt() * span;
        let steps = (duration / dt).ceil().max(1.0) as usize;
        let mut worst = 0.0f64;
        for k in 0..=steps {
            worst = worst.max(need((k as f64 * dt).min(duration) / lambda2.sqrt())?);
        }
        if worst <= lambda2 {
            settled = true;
            break;
        }
        lambda2 = worst * (1.0 + 1e-12);
    }
    if !settled {
        return Err(ToppraError::Input(format!(
            "window: the time stretch did not settle in {STRETCH_ROUNDS} rounds (last λ = {}); try a smaller dt",
            lambda2.sqrt()
        )));
    }
    let stretch = lambda2.sqrt();
    // The stretched motion, sampled every dt.
    let duration = stretch * span;
    let steps = (duration / dt).ceil().max(1.0) as usize;
    let mut traj = JointTrajectory::new(n);
    let (mut qd, mut qdd) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
    for k in 0..=steps {
        let t = (k as f64 * dt).min(duration);
        let (s, sd, sdd) = integrated.smoothed(t / stretch, window);
        let (sd, sdd) = (sd / stretch, sdd / lambda2);
        path.eval(s, &mut q, &mut dq, &mut ddq);
        for j in 0..n {
            qd[j] = dq[j] * sd;
            qdd[j] = dq[j] * sdd + ddq[j] * sd * sd;
        }
        traj.push(t, &q[..n], &qd[..n], &qdd[..n]);
    }
    let mut peak_jerk = 0.0f64;
    for k in 1..traj.len() {
        let h = traj.t[k] - traj.t[k - 1];
        if h > 0.0 {
            for j in 0..n {
                peak_jerk = peak_jerk.max((traj.qdd(k)[j] - traj.qdd(k - 1)[j]).abs() / h);
            }
        }
    }
    Ok(SmoothTiming {
        trajectory: traj,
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
