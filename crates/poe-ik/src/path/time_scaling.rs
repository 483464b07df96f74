//! Polynomial time scalings s(t): [0, t_f] → [0, 1] (Eq. 3.13–3.15), uniform sample times, and the
//! joint-space straight line run by a time scaling (Eq. 3.7, 3.11, 3.12).
//!
//! A trajectory is a path θ(s) (or T(s)) and a time scaling s(t) (§3.2.1, §4.1.1; Modern Robotics
//! §9.1–9.2). The chain rule gives θ̇ = θ'(s) ṡ and θ̈ = θ''(s) ṡ² + θ'(s) s̈, so s must be twice
//! differentiable for the dynamics to be defined, and s̈(0) = s̈(t_f) = 0 keeps the jerk finite.
//!
//! Units: t and t_f in seconds; s is dimensionless, ṡ in 1/s, s̈ in 1/s², s⃛ in 1/s³.

/// Largest number of samples [`sample_times`] will produce: the hard ceiling. Larger requests are
/// refused with [`TimingError::TooManySamples`] before allocating (10⁷ samples = 80 MB of times,
/// and every sample of a 7-joint trajectory costs far more downstream); the planner's default
/// limit is far lower ([`crate::planner::DEFAULT_MAX_SAMPLES`], raised by `--max-samples`).
pub const MAX_SAMPLES: usize = 10_000_000;

/// Relative tolerance under which `duration` counts as a whole multiple of `dt` in
/// [`sample_times`]: |k·dt − duration| < `SAMPLE_TIME_REL_TOL`·duration. It absorbs the rounding
/// of decimal steps (0.01 is not representable, and 10.0/0.01 = 1000.0000000000001 in binary), so
/// that no sliver interval of length ~1e-14 s appears at the end.
pub const SAMPLE_TIME_REL_TOL: f64 = 1.0e-9;

/// A polynomial point-to-point time scaling, rest to rest.
///
/// With τ = t/t_f ∈ [0, 1]:
/// - [`TimeScaling::Cubic`]: s = 3τ² − 2τ³ (Modern Robotics Eq. 9.5). ṡ(0) = ṡ(t_f) = 0, but s̈
///   jumps from 0 to ±6/t_f² at the ends (infinite jerk there).
/// - [`TimeScaling::Quintic`]: s = 10τ³ − 15τ⁴ + 6τ⁵ (Eq. 3.15, from Eq. 3.13 under the
///   constraints of Eq. 3.14; Modern Robotics Eq. 9.6–9.7). ṡ and s̈ vanish at both ends, so the
///   jerk stays finite — the finite-jerk scaling the dissertation uses throughout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeScaling {
    /// s = 3τ² − 2τ³.
    Cubic,
    /// s = 10τ³ − 15τ⁴ + 6τ⁵ (Eq. 3.15).
    Quintic,
}

/// The value of a time scaling and its first three time derivatives at one instant.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalingSample {
    /// s ∈ [0, 1] (dimensionless).
    pub s: f64,
    /// ṡ = ds/dt [1/s].
    pub sd: f64,
    /// s̈ = d²s/dt² [1/s²].
    pub sdd: f64,
    /// s⃛ = d³s/dt³ [1/s³] (the jerk of s).
    pub sddd: f64,
}

impl ScalingSample {
    /// At rest at s: ṡ = s̈ = s⃛ = 0.
    pub const fn at_rest(s: f64) -> Self {
        ScalingSample { s, sd: 0.0, sdd: 0.0, sddd: 0.0 }
    }

    const NAN: ScalingSample = ScalingSample { s: f64::NAN, sd: f64::NAN, sdd: f64::NAN, sddd: f64::NAN };
}

impl TimeScaling {
    /// s(t) and its time derivatives for a motion of duration t_f = `duration` [s].
    ///
    /// With τ = t/t_f, on 0 ≤ t ≤ t_f:
    /// - Quintic (Eq. 3.15): s = 10τ³ − 15τ⁴ + 6τ⁵, ṡ = 30τ²(1 − τ)²/t_f,
    ///   s̈ = 60τ(1 − τ)(1 − 2τ)/t_f², s⃛ = 60(1 − 6τ + 6τ²)/t_f³;
    /// - Cubic (MR Eq. 9.5): s = 3τ² − 2τ³, ṡ = 6τ(1 − τ)/t_f, s̈ = 6(1 − 2τ)/t_f², s⃛ = −12/t_f³.
    ///
    /// The factored forms make s(0) = 0, s(t_f) = 1 and the vanishing derivatives at the ends exact
    /// in floating point. Outside [0, t_f] the motion is at rest: s = 0 with zero derivatives for
    /// t < 0, and s = 1 with zero derivatives for t > t_f (so t is effectively clamped, and the
    /// derivatives that jump at the ends — s⃛ for both, s̈ for the cubic — take their one-sided
    /// interior values at t = 0 and t = t_f exactly).
    ///
    /// A NaN `t`, or a `duration` that is not positive and finite, gives a sample of NaNs (this
    /// never panics; use [`TimeScaling::try_eval`] to get an error instead).
    ///
    /// ```
    /// use approx::assert_relative_eq;
    /// use poe_ik::path::time_scaling::TimeScaling;
    /// // Modern Robotics, QuinticTimeScaling(Tf = 2, t = 0.6).
    /// let x = TimeScaling::Quintic.eval(0.6, 2.0);
    /// assert_relative_eq!(x.s, 0.16308, epsilon = 1.0e-12);
    /// assert_eq!(TimeScaling::Quintic.eval(2.0, 2.0).sdd, 0.0);
    /// ```
    pub fn eval(&self, t: f64, duration: f64) -> ScalingSample {
        if !(duration > 0.0 && duration.is_finite()) || t.is_nan() {
            return ScalingSample::NAN;
        }
        if t < 0.0 {
            return ScalingSample::at_rest(0.0);
        }
        if t > duration {
            return ScalingSample::at_rest(1.0);
        }
        let tau = t / duration;
        let one_minus = 1.0 - tau;
        let (s, ds, dds, ddds) = match self {
            TimeScaling::Quintic => (
                tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau)),
                30.0 * tau * tau * one_minus * one_minus,
                60.0 * tau * one_minus * (1.0 - 2.0 * tau),
                60.0 * (1.0 + tau * (-6.0 + 6.0 * tau)),
            ),
            TimeScaling::Cubic => {
                (tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * one_minus, 6.0 * (1.0 - 2.0 * tau), -12.0)
            }
        };
        let inv = 1.0 / duration;
        // The polynomials round to at most a few ulps above 1 just before t_f; keep s ∈ [0, 1].
        let s = s.min(1.0);
        ScalingSample { s, sd: ds * inv, sdd: dds * inv * inv, sddd: ddds * inv * inv * inv }
    }

    /// [`TimeScaling::eval`], refusing a non-finite `t` or a `duration` that is not positive and
    /// finite. (±∞ for `t` is refused too, although `eval` would give the rest state.)
    ///
    /// # Errors
    /// [`TimingError::InvalidDuration`] or [`TimingError::InvalidTime`].
    pub fn try_eval(&self, t: f64, duration: f64) -> Result<ScalingSample, TimingError> {
        check_duration(duration)?;
        if !t.is_finite() {
            return Err(TimingError::InvalidTime { t });
        }
        Ok(self.eval(t, duration))
    }

    /// max ṡ over [0, t_f] [1/s], reached at t_f/2: 15/(8 t_f) for the quintic, 3/(2 t_f) for the
    /// cubic (Modern Robotics §9.2.2.1). A joint line of amplitude |Δθ| then peaks at |Δθ|·max ṡ,
    /// which is how t_f is chosen against velocity limits (§3.2.1: "t_f is set to be large enough").
    pub fn peak_sd(&self, duration: f64) -> f64 {
        match self {
            TimeScaling::Quintic => 15.0 / (8.0 * duration),
            TimeScaling::Cubic => 1.5 / duration,
        }
    }

    /// max |s̈| over [0, t_f] [1/s²]: 10/(√3 t_f²) for the quintic (at τ = 1/2 ± √3/6), 6/t_f² for the
    /// cubic (at the ends).
    pub fn peak_sdd(&self, duration: f64) -> f64 {
        match self {
            TimeScaling::Quintic => 10.0 / (3.0_f64.sqrt() * duration * duration),
            TimeScaling::Cubic => 6.0 / (duration * duration),
        }
    }
}

/// Why a timing request was refused. Every message names the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// The duration t_f is zero, negative, NaN or infinite.
    #[error("duration must be {}, got {duration}", requirement(.duration))]
    InvalidDuration { duration: f64 },
    /// The time step is zero, negative, NaN or infinite.
    #[error("dt must be {}, got {dt}", requirement(.dt))]
    InvalidStep { dt: f64 },
    /// A time is NaN or infinite.
    #[error("time must be finite, got {t}")]
    InvalidTime { t: f64 },
    /// The step is longer than the whole motion.
    #[error("dt = {dt} s is longer than the duration {duration} s")]
    StepExceedsDuration { dt: f64, duration: f64 },
    /// duration/dt would give more than [`MAX_SAMPLES`] samples.
    #[error("duration {duration} s with dt = {dt} s needs {samples} samples, more than the limit of {max}")]
    TooManySamples { duration: f64, dt: f64, samples: u64, max: usize },
    /// Joint vectors of different lengths.
    #[error("wrong size for {what}: expected {expected} values, got {got}")]
    SizeMismatch { what: &'static str, expected: usize, got: usize },
    /// An input contained NaN or ±∞ at `index`.
    #[error("{what}[{index}] is not a finite number, got {value}")]
    NonFinite { what: &'static str, index: usize, value: f64 },
}

/// "positive" for finite values (the complaint is the sign), "finite" otherwise.
fn requirement(x: &f64) -> &'static str {
    if x.is_finite() { "positive" } else { "finite" }
}

fn check_duration(duration: f64) -> Result<(), TimingError> {
    if duration > 0.0 && duration.is_finite() { Ok(()) } else { Err(TimingError::InvalidDuration { duration }) }
}

/// Sample times 0, dt, 2dt, … ending exactly at `duration` [s].
///
/// If `duration` is a whole multiple k·dt of the step (within [`SAMPLE_TIME_REL_TOL`] relative),
/// the result has k + 1 samples and its last one is `duration` itself (10.0 s at 0.01 s gives 1001
/// samples ending at exactly 10.0). Otherwise the last interval is shorter than `dt`. Times are
/// computed as i·dt, not accumulated, so they carry no drift. In the notation of Eq. 3.21 there are
/// N = t_f/Δt steps and N + 1 samples t_0 = 0, …, t_N = t_f.
///
/// ```
/// use poe_ik::path::time_scaling::sample_times;
/// let t = sample_times(10.0, 0.01).unwrap();
/// assert_eq!(t.len(), 1001);
/// assert_eq!(t[1000], 10.0);
/// assert_eq!(sample_times(1.0, 0.3).unwrap(), vec![0.0, 0.3, 0.6, 0.8999999999999999, 1.0]);
/// ```
///
/// # Errors
/// [`TimingError::InvalidDuration`] / [`TimingError::InvalidStep`] if either is not positive and
/// finite, [`TimingError::StepExceedsDuration`] if dt > duration, and
/// [`TimingError::TooManySamples`] past [`MAX_SAMPLES`] (checked before allocating).
pub fn sample_times(duration: f64, dt: f64) -> Result<Vec<f64>, TimingError> {
    check_duration(duration)?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(TimingError::InvalidStep { dt });
    }
    let tol = SAMPLE_TIME_REL_TOL * duration;
    if dt > duration + tol {
        return Err(TimingError::StepExceedsDuration { dt, duration });
    }
    let ratio = duration / dt;
    // Number of intervals. `ratio` may be huge (1e300); check it as a float before any cast.
    let nearest = ratio.round();
    let intervals = if nearest >= 1.0 && (nearest * dt - duration).abs() < tol { nearest } else { ratio.floor() + 1.0 };
    let samples = intervals + 1.0;
    if samples > MAX_SAMPLES as f64 {
        // `as` saturates at u64::MAX for absurd requests.
        return Err(TimingError::TooManySamples { duration, dt, samples: samples as u64, max: MAX_SAMPLES });
    }
    let intervals = intervals as usize;
    let mut times = Vec::with_capacity(intervals + 1);
    times.extend((0..intervals).map(|i| i as f64 * dt));
    times.push(duration);
    Ok(times)
}

/// The joint-space straight line θ(s) = θ_start + s(θ_end − θ_start) (Eq. 3.7) and its time
/// derivatives θ̇ = (θ_end − θ_start)ṡ (Eq. 3.11) and θ̈ = (θ_end − θ_start)s̈ (Eq. 3.12), written
/// into `q` [rad], `qd` [rad/s] and `qdd` [rad/s²]. All slices have the same length (the number
/// of joints; metres for prismatic joints). Never allocates.
///
/// ```
/// use poe_ik::path::time_scaling::{TimeScaling, joint_line_into};
/// let x = TimeScaling::Quintic.eval(1.0, 2.0); // mid-motion: s = 1/2, ṡ = 15/16
/// let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
/// joint_line_into(&[0.0, 1.0], &[2.0, 1.0], &x, &mut q, &mut qd, &mut qdd).unwrap();
/// assert_eq!(q, [1.0, 1.0]);
/// assert_eq!(qd, [2.0 * 15.0 / 16.0, 0.0]);
/// ```
///
/// # Errors
/// [`TimingError::SizeMismatch`] if the lengths differ, [`TimingError::NonFinite`] if `start` or
/// `end` holds NaN or ±∞. The outputs are untouched on error.
pub fn joint_line_into(
    start: &[f64],
    end: &[f64],
    sample: &ScalingSample,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) -> Result<(), TimingError> {
    let n = start.len();
    for (what, len) in [("end joints", end.len()), ("q", q.len()), ("qd", qd.len()), ("qdd", qdd.len())] {
        if len != n {
            return Err(TimingError::SizeMismatch { what, expected: n, got: len });
        }
    }
    for (what, x) in [("start joints", start), ("end joints", end)] {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(TimingError::NonFinite { what, index, value });
        }
    }
    for i in 0..n {
        let delta = end[i] - start[i];
        q[i] = start[i] + sample.s * delta;
        qd[i] = delta * sample.sd;
        qdd[i] = delta * sample.sdd;
    }
    Ok(())
}

/// Joint positions, velocities and accelerations (θ, θ̇, θ̈) at one instant, one entry per joint.
pub type JointState = (Vec<f64>, Vec<f64>, Vec<f64>);

/// [`joint_line_into`] returning fresh vectors (θ, θ̇, θ̈) (Eq. 3.7, 3.11, 3.12).
///
/// # Errors
/// As [`joint_line_into`].
pub fn joint_line(start: &[f64], end: &[f64], sample: &ScalingSample) -> Result<JointState, TimingError> {
    let n = start.len();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    joint_line_into(start, end, sample, &mut q, &mut qd, &mut qdd)?;
    Ok((q, qd, qdd))
}
