//! The retiming flags shared by `poe plan --timing optimal` and `poe retime` (issue #18), and
//! the text lines that describe a retiming. The flags become the library's
//! [`poe_ik::planner::RetimeChoice`]; the library checks them (the wheel passes the same).

use crate::args::{Values, parse_list, parse_positive};
use crate::output::{short, tuple};
use clap::Args;
use poe_ik::planner::RetimeChoice;
use poe_ik::planner::timing::{DEFAULT_MAX_ACCELERATION, RetimeMetrics};
use serde_json::{Map, Value};

/// The limits and settings of a time-optimal retiming.
#[derive(Args, Clone, Debug, Default)]
#[command(next_help_heading = "Retiming (--timing optimal, poe retime)")]
pub struct RetimeArgs {
    /// Acceleration limit [rad/s² or m/s²]: one value for every joint or one per joint
    /// (a1,...,an). URDFs and the built-in model carry none; default 10 on every joint.
    #[arg(long, value_name = "A[,A...]", value_parser = parse_list, allow_hyphen_values = true)]
    pub max_acceleration: Option<Values>,

    /// Factor in (0, 1] on the model's velocity limits [default: 1].
    #[arg(long, value_name = "F")]
    pub velocity_scale: Option<f64>,

    /// Factor in (0, 1] on the acceleration limits [default: 1].
    #[arg(long, value_name = "F")]
    pub acceleration_scale: Option<f64>,

    /// Factor in (0, 1] on the model's effort limits [default: 1].
    #[arg(long, value_name = "F")]
    pub effort_scale: Option<f64>,

    /// Do not impose the effort limits (velocity and acceleration limits only; the reported
    /// torques are still computed).
    #[arg(long)]
    pub no_effort_limits: bool,

    /// Grid points of TOPP-RA in the path parameter [default: 201].
    #[arg(long, value_name = "N")]
    pub grid_points: Option<usize>,

    /// Bound on every joint's jerk [rad/s³ or m/s³]: the jerk stage takes the smallest smoothing
    /// window that meets it (else a window of 5 % of the time-optimal duration).
    #[arg(long, value_name = "J", value_parser = parse_positive)]
    pub max_jerk: Option<f64>,
}

impl RetimeArgs {
    /// The library's choice (defaults where a flag is absent).
    pub fn choice(&self) -> RetimeChoice {
        RetimeChoice {
            max_acceleration: self.max_acceleration.as_ref().map(|v| v.0.clone()),
            velocity_scale: self.velocity_scale,
            acceleration_scale: self.acceleration_scale,
            effort_scale: self.effort_scale,
            effort_limits: self.no_effort_limits.then_some(false),
            grid_points: self.grid_points,
            max_jerk: self.max_jerk,
        }
    }

    /// The flags as given, for the MCAP `poe` metadata.
    pub fn options(&self, o: &mut Map<String, Value>) {
        let c = self.choice();
        let mut put = |k: &str, v: Option<Value>| {
            if let Some(v) = v {
                o.insert(k.into(), v);
            }
        };
        put("max_acceleration", c.max_acceleration.map(Value::from));
        put("velocity_scale", c.velocity_scale.map(Value::from));
        put("acceleration_scale", c.acceleration_scale.map(Value::from));
        put("effort_scale", c.effort_scale.map(Value::from));
        put("effort_limits", c.effort_limits.map(Value::from));
        put("grid_points", c.grid_points.map(Value::from));
        put("max_jerk", c.max_jerk.map(Value::from));
    }
}

/// The text lines of a retiming: durations, the jerk stage, the limits and what binds.
pub fn describe(r: &RetimeMetrics, joint_names: &[String]) -> Vec<String> {
    let mut lines = Vec::new();
    let input = r.input_duration_s.map(|d| format!(" (the input took {} s)", short(d))).unwrap_or_default();
    lines.push(format!(
        "Timing: optimal — {} s; time-optimal {} s (TOPP-RA, {} grid points){input}",
        short(r.duration_s),
        short(r.optimal_duration_s),
        r.grid_points
    ));
    let bound = r.max_jerk.map(|j| format!(" (bound {})", short(j))).unwrap_or_default();
    lines.push(format!(
        "  jerk stage: window {} s, stretch {:.4}, slowdown {:.1} %, peak jerk {} rad/s³{bound}",
        short(r.jerk_window_s),
        r.stretch,
        100.0 * r.slowdown,
        short(r.peak_jerk)
    ));
    let acc = &r.limits.acceleration;
    let acc = if acc.windows(2).all(|w| w[0] == w[1]) { short(acc[0]) } else { tuple(acc) };
    let effort = if r.limits.effort.is_some() { "model effort limits" } else { "no effort limits" };
    let ratios = &r.peak_ratios;
    let e = ratios.effort.map(|e| format!(", effort {:.0} %", 100.0 * e)).unwrap_or_default();
    lines.push(format!(
        "  limits: model velocity, acceleration {acc} (default {}), {effort}; peaks: velocity {:.0} %, acceleration {:.0} %{e}",
        short(DEFAULT_MAX_ACCELERATION),
        100.0 * ratios.velocity,
        100.0 * ratios.acceleration
    ));
    if !r.unconstrained.is_empty() {
        lines.push(format!("  no usable limit in the model (not constrained): {}", r.unconstrained.join(", ")));
    }
    // The binding constraints, longest runs first (at most five).
    let mut runs: Vec<_> = r.active.iter().collect();
    runs.sort_by(|a, b| (b.s_to - b.s_from).total_cmp(&(a.s_to - a.s_from)));
    let parts: Vec<String> = runs
        .iter()
        .take(5)
        .map(|a| {
            let who = a.joint.map(|j| format!(" of {}", joint_names.get(j - 1).map_or("?", String::as_str)));
            format!("{}{} on s {:.2}–{:.2}", a.quantity, who.unwrap_or_default(), a.s_from, a.s_to)
        })
        .collect();
    lines.push(format!("  binding: {}", parts.join("; ")));
    lines
}
