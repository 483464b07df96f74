//! What `poe plan` prints: the text report, the JSON document (the library's typed metrics plus
//! the CLI's "obstacles" and "outputs"), and how a planning failure is reported.

use crate::artifacts::Written;
use crate::output::{Failed, Report, mm, num, sci, short, tuple};
use crate::robot::Robot;
use crate::task::{LoadedTask, describe_rates};
use poe_ik::plan::{FinishError, Plan};
use poe_ik::planner::{self, MethodMetrics, PlanError, PlanRequest, Planned};
use poe_ik::planners::csa::CsaPlanError;
use poe_ik::planners::dqn_ik::{DqnIkOptions, Exploration, StepRule};
use poe_ik::planners::si_poe::Mode;
use serde_json::Value;
use std::fmt::Write as _;

/// `poe plan --json`: the plan's [`poe_ik::planner::Metrics`], the obstacle file and the outputs.
pub fn json(planned: &Planned, obstacles: Value, written: &Written) -> Value {
    let mut v = planned.metrics.to_json();
    v.insert("obstacles".into(), obstacles);
    v.insert("outputs".into(), written.json.clone());
    Value::Object(v)
}

/// A planning failure: bad input (exit 2) naming the flag where there is one, else [`Failed`]
/// (exit 1) with the sample, time and residual.
pub fn failure(e: PlanError) -> anyhow::Error {
    match &e {
        PlanError::Request(r) => super::plan::flag_error(r),
        PlanError::Finish(FinishError::Bezier { order, source })
        | PlanError::Csa(CsaPlanError::Plan(FinishError::Bezier { order, source })) => {
            anyhow::anyhow!("--bezier-order {order}: {source}")
        }
        PlanError::Csa(CsaPlanError::NotBezier(_)) => anyhow::anyhow!(
            "--method csa: {e} (give a path file with a [bezier] section, or no task for the demo path)"
        ),
        PlanError::Csa(CsaPlanError::Csa(_)) => anyhow::anyhow!("--method csa: {e}"),
        PlanError::LimitsExceeded { violation, .. } => strict_failed(false, "plan", violation, Vec::new(), false),
        _ if e.is_input() => anyhow::anyhow!("{e}"),
        _ => Failed::new(format!("planning failed: {e}")).into(),
    }
}

/// The message of `--strict-limits` refusing a plan: what, where, and that nothing was written.
pub fn strict_refusal(what: &str, v: &planner::LimitViolation) -> String {
    format!(
        "--strict-limits: the {what} is not executable as is: {v}; nothing was written (without --strict-limits \
         it is written and reported)"
    )
}

/// `--strict-limits` refusing the `what` ("plan" or "reference plan"): [`Failed`] (exit code 1)
/// with [`strict_refusal`]'s message and no file written. With --json, stdout carries
/// {"schema_version", "error" (the message), "reason": "limits_exceeded", "first_limit_violation"
/// (as in `poe plan --json`), "notes"} for scripts (on stderr when `-o -` took stdout).
pub fn strict_failed(
    json: bool,
    what: &str,
    v: &planner::LimitViolation,
    notes: Vec<String>,
    stdout_taken: bool,
) -> anyhow::Error {
    let message = strict_refusal(what, v);
    let value = || {
        serde_json::json!({
            "schema_version": planner::SCHEMA_VERSION,
            "error": message,
            "reason": "limits_exceeded",
            "first_limit_violation": v,
        })
    };
    let report = Report::new(json, String::new, value, notes).stdout_taken(stdout_taken);
    Failed { message, report }.into()
}

/// The plain statement that a plan is outside the limits, printed without --strict-limits.
pub fn not_executable(v: &planner::LimitViolation, written: &Written, what: &str) -> String {
    let written = if written.lines.is_empty() { String::new() } else { format!("the {what} was written anyway — ") };
    format!("NOT EXECUTABLE AS IS: {v}; {written}rerun with --strict-limits to refuse it")
}

/// The plain statement that a simulation's reference plan is outside the limits.
pub fn not_executable_reference(v: &planner::LimitViolation) -> String {
    format!(
        "NOT EXECUTABLE AS IS: the reference plan's {v}; it was simulated anyway — rerun with --strict-limits to refuse it"
    )
}

/// SI-PoE's smoothing line: the window used (or that none passed) and the peak jerk.
fn describe_smoothing(s: &poe_ik::planners::si_poe::SmoothingReport) -> String {
    let rejected: Vec<String> = s.rejected.iter().map(|r| format!("{} s: {}", short(r.window_s), r.reason)).collect();
    let rejected = if rejected.is_empty() { String::new() } else { format!("; rejected {}", rejected.join("; ")) };
    match s.window_s {
        Some(w) => format!(
            "Smoothing: window {} s, peak jerk {} → {} rad/s³, postures moved ≤ {} rad, back on the path to {} mm{rejected}",
            short(w),
            short(s.peak_jerk_before),
            short(s.peak_jerk),
            short(s.max_adjustment),
            mm(s.max_position_error_m)
        ),
        None => format!(
            "Smoothing: no window passed the checks, the solved postures are kept (peak jerk {} rad/s³){rejected}",
            short(s.peak_jerk_before)
        ),
    }
}

/// One line naming the method and its mode, and the method's own result lines.
fn describe_method(method: &planner::Method, metrics: &MethodMetrics) -> (String, Vec<String>) {
    match (method, metrics) {
        (planner::Method::SiPoe(o), m) => {
            let mode = match o.mode {
                Mode::Faithful => "faithful mode, virtual points",
                Mode::Default => "default mode, link geometry",
            };
            let smoothing = match m {
                MethodMetrics::SiPoe(p) => p.smoothing.as_ref().map(describe_smoothing),
                _ => None,
            };
            (format!("si-poe (swarm-intelligence PoE IK, ch. 5; {mode})"), smoothing.into_iter().collect())
        }
        (planner::Method::Csa(_), MethodMetrics::Csa(c)) => {
            let a = c.csa_angles_rad.map(f64::to_degrees);
            let cap = if c.converged { "converged" } else { "stopped at its iteration cap" };
            let details = vec![
                format!(
                    "CSA: θ = ({}, {}, {})°, fitness E = {} m over {} samples (from {} m), {} iterations, {cap}, fitted in {:.1} ms",
                    short(a[0]),
                    short(a[1]),
                    short(a[2]),
                    short(c.fitness),
                    c.fitness_samples,
                    short(c.start_fitness),
                    c.iterations,
                    c.fit_time_s * 1e3
                ),
                format!("CSA: the screw motion runs at most {} mm from the Bézier path", mm(c.max_bezier_deviation_m)),
            ];
            (format!("csa (constant screw axis fitted by {}, ch. 4; then NR IK)", c.solver), details)
        }
        (planner::Method::DqnIk(o), MethodMetrics::DqnIk(d)) => (
            describe_dqn(o),
            vec![
                format!(
                    "DQN: {} actions ({} by the network, {} of them lowered the fitness), {} gradient steps, ε now {:.3}",
                    d.actions, d.greedy_actions, d.greedy_improving_actions, d.gradient_steps, d.final_epsilon
                ),
                format!(
                    "DQN: every waypoint within fitness {} (max {:.5}); per joint −/0/+ action counts {}",
                    short(d.goal_fitness),
                    d.max_fitness,
                    d.joint_action_counts
                        .iter()
                        .map(|c| format!("{}/{}/{}", c[0], c[1], c[2]))
                        .collect::<Vec<_>>()
                        .join(" ")
                ),
            ],
        ),
        _ => ("nr (Newton–Raphson IK per sample, Eq. 3.18–3.19)".to_string(), Vec::new()),
    }
}

fn describe_dqn(o: &DqnIkOptions) -> String {
    let step = match o.step {
        StepRule::Fixed { step_rad } => format!("δθ = {}°", short(step_rad.to_degrees())),
        StepRule::Adaptive { min_rad, max_rad, .. } => {
            format!("adaptive δθ {}°..{}°", short(min_rad.to_degrees()), short(max_rad.to_degrees()))
        }
    };
    let explore = match o.exploration {
        Exploration::Uniform => "uniform exploration",
        Exploration::LookAhead { .. } => "FK look-ahead exploration",
    };
    let mode = if o.label() == "faithful" { "faithful, Table 6.1" } else { "practical" };
    format!("dqn (deep Q-learning IK, ch. 6; {mode}: {step}, {explore})")
}

fn final_joints(plan: &Plan) -> &[f64] {
    let t = &plan.trajectory;
    if t.is_empty() { &[] } else { t.q(t.len() - 1) }
}

/// `part` as a percentage of `whole` ("-" when the limit is missing).
fn percent(part: f64, whole: f64) -> String {
    if whole.is_finite() && whole > 0.0 { format!("{:.0} %", 100.0 * part / whole) } else { "-".to_string() }
}

fn limit(x: f64) -> String {
    if x.is_finite() { short(x) } else { "none".to_string() }
}

/// The text output of `poe plan`.
pub fn text(robot: &Robot, task: &LoadedTask, request: &PlanRequest, planned: &Planned, written: &Written) -> String {
    let plan = &planned.plan;
    let m = &plan.metrics;
    let mut o = String::new();
    let _ = writeln!(o, "Robot: {}", robot.describe());
    let _ = writeln!(o, "Task: {}", task.describe());
    let (description, details) = describe_method(&request.method, &planned.metrics.method_metrics);
    let _ = writeln!(o, "Method: {description}");
    for line in &details {
        let _ = writeln!(o, "{line}");
    }
    if !matches!(request.method, planner::Method::DqnIk(_)) {
        let smoothed = matches!(&planned.metrics.method_metrics,
            MethodMetrics::SiPoe(p) if p.smoothing.as_ref().is_some_and(|s| s.window_s.is_some()));
        if smoothed && matches!(request.rates, planner::Rates::Exact) {
            let _ =
                writeln!(o, "Joint rates: those of a cubic spline through the smoothed postures (their derivatives)");
        } else {
            let _ = writeln!(o, "Joint rates: {}", describe_rates(request.rates, m.rates.as_ref()));
        }
    }
    if let Some(r) = &planned.metrics.retiming {
        for line in crate::timing::describe(r, &robot.joint_names) {
            let _ = writeln!(o, "{line}");
        }
    }
    if let Some(scene) = &request.scene {
        let avoided = if request.method.avoids_obstacles() { "" } else { "; drawn in the MCAP file, not avoided" };
        let clearance =
            planned.metrics.min_clearance_m.map(|c| format!("; min clearance {} mm", mm(c))).unwrap_or_default();
        let _ =
            writeln!(o, "Obstacles: {} (margin {} m{avoided}{clearance})", scene.obstacles.len(), short(scene.margin));
    }
    if let Some(c) = &planned.metrics.min_self_clearance_at {
        let state = if c.distance_m < 0.0 { "; IN SELF-COLLISION" } else { "" };
        let _ = writeln!(
            o,
            "Self-clearance: min {} mm between {} and {} at sample {}{state}",
            mm(c.distance_m),
            c.parts[0],
            c.parts[1],
            c.sample
        );
    }

    let _ = writeln!(o, "\nTracking ({} samples over {} s):", m.samples, short(m.duration_s));
    let _ = writeln!(
        o,
        "  position error      max {} mm, mean {} mm",
        mm(m.max_position_error_m),
        mm(m.mean_position_error_m)
    );
    match m.max_orientation_error_rad {
        Some(e) => {
            let _ = writeln!(o, "  orientation error   max {} rad ({}°)", sci(e), sci(e.to_degrees()));
        }
        None => {
            let _ = writeln!(o, "  orientation error   not tracked (position-only path)");
        }
    }
    match m.min_joint_limit_margin {
        Some(margin) => {
            let state = if margin >= 0.0 { "inside the limits" } else { "VIOLATES a limit" };
            let unit = if robot.all_revolute() { "rad" } else { "rad or m" };
            let _ = writeln!(
                o,
                "  joint-limit margin  {} {unit} (closest approach to a position limit; {state})",
                num(margin)
            );
        }
        None => {
            let _ = writeln!(o, "  joint-limit margin  no position limits");
        }
    }

    let w = robot.joint_names.iter().map(|s| s.chars().count()).max().unwrap_or(0).max(5);
    let _ = writeln!(o, "\nPer joint (peak |θ̇| and |τ| against the velocity and effort limits):");
    let _ = writeln!(
        o,
        "  {:>2}  {:<w$}  {:>12} {:>10} {:>6}  {:>12} {:>10} {:>6}{}",
        "#",
        "joint",
        "peak speed",
        "limit",
        "",
        "peak torque",
        "limit",
        "",
        if planned.metrics.bezier_maape.is_some() { "    MAAPE" } else { "" }
    );
    for (i, name) in robot.joint_names.iter().enumerate() {
        let lim = &robot.model.joints()[i].limits;
        let (speed, torque) = (m.peak_joint_speed[i], m.peak_torque[i]);
        let maape = planned.metrics.bezier_maape.as_ref().map(|e| format!("  {:.1e}", e[i])).unwrap_or_default();
        let _ = writeln!(
            o,
            "  {:>2}  {name:<w$}  {:>12} {:>10} {:>6}  {:>12} {:>10} {:>6}{maape}",
            i + 1,
            format!("{:.4}", speed),
            limit(lim.velocity),
            percent(speed, lim.velocity),
            format!("{:.3}", torque),
            limit(lim.effort),
            percent(torque, lim.effort),
        );
    }
    let units = if robot.all_revolute() { "(rad/s and N·m)" } else { "(rad/s or m/s, N·m or N by joint kind)" };
    let _ = writeln!(o, "  {units}");
    if planned.metrics.bezier_maape.is_some() {
        let _ = writeln!(o, "  MAAPE: mean arctangent absolute percentage error of the Bézier fit of θ(t) (Eq. 3.20)");
    }
    let verdict = if m.within_limits {
        "yes".to_string()
    } else {
        format!(
            "NO (peak speed {} and torque {} of the limits)",
            percent(m.peak_speed_ratio, 1.0),
            percent(m.peak_torque_ratio, 1.0)
        )
    };
    let _ = writeln!(o, "\nWithin limits: {verdict}");
    if let Some(v) = &planned.metrics.first_limit_violation {
        let _ = writeln!(o, "{}", not_executable(v, written, "plan"));
    }
    let unit = if robot.all_revolute() { "rad" } else { "rad or m" };
    let _ = writeln!(o, "Final θ = {} {unit}", tuple(final_joints(plan)));
    let _ = writeln!(o, "Compute time: {:.1} ms", m.compute_time_s * 1e3);
    for line in &written.lines {
        let _ = writeln!(o, "{line}");
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(percent(0.5, 2.0), "25 %");
        assert_eq!(percent(0.5, f64::INFINITY), "-");
    }
}
