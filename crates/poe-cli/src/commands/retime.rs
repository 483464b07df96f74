//! `poe retime JOINTS.csv`: a user's joint path retimed as fast as the robot's limits allow
//! (issue #18). The CSV becomes a [`RetimeRequest`], [`poe_ik::planner::retime`] retimes it, and
//! the outputs are those of `poe plan`; the wheel's `poe_py.retime` builds the same request.

use super::plan_view::{failure, not_executable, strict_failed};
use crate::artifacts::{Artifacts, LIBRARY, OutputArgs, path_value};
use crate::cli::Context;
use crate::output::{Report, mm, short, tuple};
use crate::progress;
use crate::robot::{RobotArgs, RobotUx};
use crate::timing::{RetimeArgs, describe};
use anyhow::{Result, anyhow};
use clap::Args;
use poe_ik::planner::{self, PlanError, Planned, RetimeRequest};
use poe_io::mcap::McapMeta;
use serde_json::{Map, Value};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Retime a joint path as fast as the robot's limits allow (TOPP-RA, then a jerk stage)
///
/// JOINTS.csv holds one waypoint per row: n joint positions, or t and n positions, or a header
/// row naming the columns (t or time; q1..qn or the joint names) — a `poe plan --csv` file is
/// read as it is. `#` comments and blank lines are skipped. The waypoints become a chord-length
/// cubic spline θ(s); TOPP-RA (reachability analysis over --grid-points in s) finds the
/// time-optimal s(t) under the model's velocity limits, --max-acceleration and the model's effort
/// limits (τ = a s̈ + b ṡ² + c from RNEA along the path, gravity −9.81 m/s² along z), each
/// scaled by its --*-scale; the jerk stage box-smooths s(t) so that the accelerations are
/// continuous (smallest window meeting --max-jerk, else 5 % of the optimal duration), stretches it
/// until every limit holds at every stored sample again, and states the slowdown. The input's
/// times, if any, only name where an infeasible limit is and give "input_duration_s"; the motion
/// starts and ends at rest.
///
/// Limits that cannot be met (e.g. gravity alone above a scaled effort limit) fail with exit
/// code 1, naming s, the input's time (or waypoint), the joint and the limit.
///
/// JSON: the `poe plan --json` document of the retimed path (method "retime", "timing":
/// "optimal", "retiming" as in `poe plan --help`; the position error is how far the tool strays
/// from the waypoints' tool poses between them) plus "input" (the file) and "outputs".
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  poe plan --to 0.6,0.3,0.6 --csv plan.csv && poe retime plan.csv\n  \
poe retime waypoints.csv --max-acceleration 5 --effort-scale 0.8 --max-jerk 200 -o fast.mcap --json")]
pub struct RetimeCommand {
    /// The joint path (CSV; `-` for standard input).
    #[arg(value_name = "JOINTS.csv")]
    pub joints: PathBuf,

    #[command(flatten)]
    pub retime: RetimeArgs,

    /// Refuse a retimed path outside the robot's limits (a waypoint outside its position limits,
    /// which no timing changes): exit code 1 and no output file.
    #[arg(long)]
    pub strict_limits: bool,

    #[command(flatten)]
    pub robot: RobotArgs,

    #[command(flatten)]
    pub output: OutputArgs,
}

pub fn dispatch(ctx: &Context, cmd: &RetimeCommand) -> Result<Report> {
    cmd.output.check(&[("JOINTS.csv", Some(&cmd.joints)), ("--urdf", cmd.robot.urdf.as_deref())])?;
    let robot = cmd.robot.load_for_dynamics()?;
    let shown = cmd.joints.display();
    let csv = poe_io::input::read_text(&cmd.joints).map_err(|e| anyhow!("{shown}: {e}"))?;
    let file = poe_io::csv::read_joint_path(&csv, &robot.joint_names).map_err(|e| anyhow!("{shown}: {e}"))?;
    let mut request = RetimeRequest::new(file.q, file.times);
    request.options = cmd.retime.choice().options();
    request.strict_limits = cmd.strict_limits;
    let waypoints = request.q.len() / robot.dof();
    let planned = progress::run(ctx, "retiming", || planner::retime(&robot, &request)).map_err(|e| match e {
        PlanError::Request(r) if matches!(r.argument.as_str(), "q_path" | "times") => {
            anyhow!("{shown}: {}", r.message)
        }
        PlanError::LimitsExceeded { violation, .. } => {
            strict_failed(ctx.json, "retimed path", &violation, robot.notes_for(ctx.json), cmd.output.to_stdout())
        }
        e => failure(e),
    })?;
    let mut meta = McapMeta::for_robot(&robot, LIBRARY);
    let mut options = Map::new();
    options.insert("command".into(), "retime".into());
    options.insert("joints".into(), path_value(&Some(cmd.joints.clone())).unwrap_or(Value::Null));
    cmd.retime.options(&mut options);
    cmd.robot.options(&mut options);
    meta.options = Value::Object(options);
    meta.request = serde_json::to_value(&request).unwrap_or(Value::Null);
    meta.extra_metrics = planned.mcap_metrics();
    let m = &planned.plan.metrics;
    let title = format!(
        "poe retime: {}, {waypoints} waypoints of {shown}, {} samples over {} s",
        robot.name,
        m.samples,
        short(m.duration_s)
    );
    let artifacts = Artifacts { robot: &robot, plan: &planned.plan, scene: None, meta, clearance: None, title };
    let written = cmd.output.write(ctx, &artifacts)?;
    let input = path_value(&Some(cmd.joints.clone())).unwrap_or(Value::Null);
    Ok(Report::new(
        ctx.json,
        || text(&robot, &shown.to_string(), waypoints, &planned, &written),
        || {
            let mut v = planned.metrics.to_json();
            v.insert("input".into(), input.clone());
            v.insert("outputs".into(), written.json.clone());
            Value::Object(v)
        },
        robot.notes_for(ctx.json),
    )
    .stdout_taken(cmd.output.to_stdout()))
}

fn text(
    robot: &crate::robot::Robot,
    input: &str,
    waypoints: usize,
    planned: &Planned,
    written: &crate::artifacts::Written,
) -> String {
    let m = &planned.plan.metrics;
    let mut o = String::new();
    let _ = writeln!(o, "Robot: {}", robot.describe());
    let _ = writeln!(o, "Input: {input}, {waypoints} waypoints");
    if let Some(r) = &planned.metrics.retiming {
        for line in describe(r, &robot.joint_names) {
            let _ = writeln!(o, "{line}");
        }
    }
    let _ = writeln!(o, "\nRetimed: {} samples over {} s", m.samples, short(m.duration_s));
    let _ = writeln!(
        o,
        "  tool off the waypoints' poses between them: max {} mm, mean {} mm",
        mm(m.max_position_error_m),
        mm(m.mean_position_error_m)
    );
    let _ = writeln!(
        o,
        "  peak speed {:.0} %, peak torque {:.0} % of the model's limits",
        100.0 * m.peak_speed_ratio,
        100.0 * m.peak_torque_ratio
    );
    let _ = writeln!(o, "Within limits: {}", if m.within_limits { "yes" } else { "NO" });
    if let Some(v) = &planned.metrics.first_limit_violation {
        let _ = writeln!(o, "{}", not_executable(v, written, "retimed path"));
    }
    let t = &planned.plan.trajectory;
    let _ = writeln!(o, "Final θ = {}", tuple(t.q(t.len() - 1)));
    let _ = writeln!(o, "Compute time: {:.2} ms", m.compute_time_s * 1e3);
    for line in &written.lines {
        let _ = writeln!(o, "{line}");
    }
    o
}
