//! `poe plan`: a joint trajectory that moves the tool along a Cartesian task. The flags become a
//! [`PlanRequest`], [`poe_ik::planner::plan`] plans it, and the outputs are written; the wheel's
//! `poe_py.plan` builds the same request.

use super::plan_view::{failure, json, strict_failed, text};
use crate::args::{CsaSolverArg, Method};
use crate::artifacts::{Artifacts, LIBRARY, OutputArgs, load_obstacles, path_value, put};
use crate::cli::Context;
use crate::defaults::{NO_TASK, default_task};
use crate::output::{Report, short};
use crate::progress;
use crate::robot::{RobotArgs, RobotUx};
use crate::task::TaskArgs;
use crate::timing::RetimeArgs;
use anyhow::{Result, anyhow, bail};
use clap::Args;
use poe_ik::planner::{self, PlanError, PlanRequest, RequestError};
use poe_io::mcap::McapMeta;
use serde_json::{Map, Value};
use std::path::PathBuf;

/// Plan a joint trajectory along a Cartesian task and check it against the robot's limits
///
/// The task is a straight line (--to x,y,z[,roll,pitch,yaw] from the tool pose at --start-joints,
/// over --duration with samples every --dt, quintic time scaling) or a path file (--path, a
/// Bézier curve or a line with its orientation law and timing). Each sample is solved by IK,
/// warm-started from the previous one; θ̇ and θ̈ come exactly from the task's twist
/// (--derivatives exact) or from the dissertation's Bézier fit of θ(t) (--derivatives bezier),
/// and the torques τ = RNEA(θ, θ̇, θ̈) with gravity −9.81 m/s² along z.
///
/// Prints the tracking errors, the joint-limit margin, peak joint speeds and torques against the
/// limits, and the compute time. A task the IK cannot follow (out of reach, a configuration jump,
/// a singular Jacobian) fails with exit code 1, naming the sample, its time and the residual.
/// Without --to or --path, poe plan runs the default SI-PoE scenario (the thesis's three spheres);
/// --method csa and dqn without a task plan the Bézier demo path with 101 waypoints.
///
/// --method csa [--solver pso|q|dqn] (chapter 4) fits the end orientation whose constant-screw
/// motion is closest to the task's Bézier path (fitness E of Eq. 4.12 over 100 samples) and plans
/// that screw motion by NR IK; JSON adds "solver", "csa_angles_rad", "fitness", "start_fitness",
/// "iterations", "evaluations", "converged", "fit_time_s" and "max_bezier_deviation_m".
/// --method dqn (chapter 6) plans every sample as a DQN-IK waypoint (goal fitness 0.005); JSON
/// adds "actions", "gradient_steps", "greedy_actions", "greedy_improving_actions",
/// "max_fitness", "joint_action_counts" and "top_actions" (the MCAP file also has the whole
/// 3ⁿ-entry "action_histogram").
///
/// The default start θ = 0 (the Sawyer's home posture) is singular: the arm is stretched out,
/// and the exact minimum-norm accelerations of a path that starts there are unbounded in the
/// first samples. Every plan stores the derivatives of its own positions: there a cubic spline's
/// ("rates": {"source": "spline", "note": where and why}); --derivatives bezier stores the
/// dissertation's Bézier fit instead (positions included).
///
/// --obstacles FILE reads an obstacle file (TOML: spheres, boxes, capsules, cylinders, half-spaces;
/// see assets/scenarios/thesis_spheres.toml) and draws it on /obstacles in the MCAP file. --method
/// nr does NOT avoid obstacles (it warns so); obstacle avoidance is SI-PoE's job.
///
/// JSON: {"schema_version", "method", "robot", "derivatives", "samples", "duration_s", "max_position_error_m",
/// "mean_position_error_m", "max_orientation_error_rad" (null for position-only paths),
/// "min_joint_limit_margin" (rad or m), "peak_joint_speed" [n] (rad/s), "peak_speed_ratio",
/// "peak_torque" [n] (N·m), "peak_torque_ratio", "within_limits", "compute_time_s",
/// "final_joints" [n], "first_limit_violation" (the first sample outside the limits: {"sample", "t",
/// "joint" (1-based), "joint_name", "quantity" ("position", "velocity" or "effort"), "value",
/// "limit", "unit"}, or null when within them; see --strict-limits), "bezier_maape" [n] (Eq. 3.20, in [0, π/2]) with --derivatives bezier,
/// "min_clearance_m" (to the obstacles, null without), "min_self_clearance_m" and
/// "min_self_clearance_at" {"distance_m", "sample", "fraction", "parts", "links"} (the closest
/// pair of the arm's own parts that may collide; < 0 is a self-collision; null without such
/// pairs), the method's own keys (si-poe: "mode", "margin_m", "self_margin_m", "min_clearance_at", "min_virtual_point_distance_m", "backtracks", "smoothing" {"window_s", "rejected", "peak_jerk_before", "peak_jerk", "max_adjustment", "max_position_error_m"},
/// "total_iterations", "total_evaluations", "max_step_speed_ratio"),
/// "timing" ("fixed" or "optimal"), "retiming" (null with fixed timing; else {"input_duration_s",
/// "optimal_duration_s", "duration_s", "slowdown", "jerk_window_s", "stretch", "peak_jerk",
/// "max_jerk", "grid_points", "limits" {"velocity", "acceleration", "effort"} (used, after the
/// scales; null entries: none), "unconstrained", "peak_ratios" {"velocity", "acceleration",
/// "effort"}, "active" [{"s_from", "s_to", "t_from", "t_to", "quantity", "joint", "joint_name"}]
/// (the binding constraint along the path), "compute_time_s"}), "obstacles" (the file, or
/// null) and "outputs" {"mcap", "mcap_bytes", "mcap_messages", "csv",
/// "report", "report_bytes", "html", "html_bytes"} (null where not written)}. Ratios are peak / limit (≤ 1 is within
/// the limit).
///
/// --csv FILE writes every sample: t,q1..qn,qd1..qdn,qdd1..qddn,tau1..taun,x,y,z (SI units; x,y,z
/// the tool position reached, in {s}). -o FILE.mcap writes the plan for Foxglove and ROS 2 (topics
/// below), --report FILE.svg a figure of θ, θ̇, θ̈, τ against their limits and the tool position
/// error over time. Output files are written only when planning succeeds, and atomically (no
/// partial file is left behind); their directories are checked before planning.
#[derive(Args, Debug)]
#[command(after_help = PLAN_EXAMPLES, after_long_help = concat!("Examples:\n  poe plan --to 0.6,0.3,0.6\n  \
poe plan --to 0.7,0.2,0.6,3.1416,0,0 --duration 5 --dt 0.005 --json\n  \
poe plan --path assets/paths/bezier_demo.toml -o plan.mcap --csv plan.csv --report plan.svg\n  \
poe plan --path assets/paths/thesis_line.toml --derivatives bezier --bezier-order 9\n  \
poe inspect plan.mcap", crate::mcap_help!()))]
pub struct PlanCommand {
    /// Planning method [default: nr with a task; si-poe on the default scenario without one;
    /// csa and dqn without a task plan the Bézier demo path at 100 segments].
    #[arg(long, value_enum)]
    pub method: Option<Method>,

    /// The algorithm exactly as published. With --method si-poe: virtual-point collisions, Eq. 5.6
    /// fitness, moving-average filter, instead of the default mode (real link geometry, refinement
    /// to 0.1 mm, swept checks between waypoints). With --method dqn: Table 6.1 (δθ = 0.0025°,
    /// θ-only state, uniform exploration, a gradient step per action; slow), instead of the
    /// practical setting (adaptive δθ, FK look-ahead exploration, one gradient step per 4 actions).
    #[arg(long)]
    pub faithful: bool,

    /// With --method csa: the solver that fits the screw (§4.2) [default: pso].
    #[arg(long, value_enum, value_name = "SOLVER")]
    pub solver: Option<CsaSolverArg>,

    /// Seed of the stochastic methods (si-poe, csa, dqn); nr is deterministic and ignores it.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,

    /// With --method si-poe: the clearance kept between two of the arm's own parts that may
    /// collide [m] (default 0.01). The pairs checked are every pair of links on different bodies
    /// except the allowed ones (--srdf, else adjacent links and the pairs in contact at θ = 0).
    #[arg(long, value_name = "M")]
    pub self_margin: Option<f64>,

    /// With --method si-poe: keep the arm clear of itself by --self-margin (the default for URDF
    /// robots; the built-in Sawyer's dissertation scenarios ignore self-collision unless this is
    /// given).
    #[arg(long, conflicts_with = "no_self_collision")]
    pub self_collision: bool,

    /// With --method si-poe: do not avoid self-collision (the built-in Sawyer's default; every
    /// plan still reports "min_self_clearance_m").
    #[arg(long)]
    pub no_self_collision: bool,

    /// With --method si-poe: the time scale [s] of the smoothing stage (default 0.2; 0 = off).
    /// The solved postures are smoothed with a jerk penalty over this window, projected back onto
    /// the path (to 1e-9 m), re-checked for clearance between samples and given cubic-spline
    /// rates; a window that fails a check is halved up to 3 times, else the postures are kept.
    /// The JSON's "smoothing" says which window was used and the peak jerk before and after.
    #[arg(long, value_name = "S")]
    pub smoothing_window: Option<f64>,

    /// Obstacle file (TOML) to draw in the MCAP file; --method nr does not avoid them.
    #[arg(long, value_name = "FILE")]
    pub obstacles: Option<PathBuf>,

    /// Refuse a plan that leaves the robot's limits (a position outside [lower, upper], |θ̇| above
    /// the velocity limit or |τ| above the effort limit at any sample): exit code 1 naming the
    /// first such sample, its time, the joint, the quantity, its value and the limit, and no
    /// output file is written. Without it such a plan is written and reported NOT EXECUTABLE.
    #[arg(long)]
    pub strict_limits: bool,

    /// How the plan is timed: fixed (the task's --duration and --dt, as the dissertation) or
    /// optimal (the planned joint path retimed as fast as the limits allow: TOPP-RA under the
    /// velocity, acceleration and effort limits, then a jerk stage that makes the accelerations
    /// continuous; the samples keep about the task's count) [default: fixed].
    #[arg(long, value_enum, value_name = "TIMING")]
    pub timing: Option<TimingArg>,

    #[command(flatten)]
    pub retime: RetimeArgs,

    #[command(flatten)]
    pub task: TaskArgs,

    #[command(flatten)]
    pub robot: RobotArgs,

    #[command(flatten)]
    pub output: OutputArgs,
}

/// `--timing`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TimingArg {
    /// The task's own clock.
    Fixed,
    /// Time-optimal under the limits, with bounded jerk.
    Optimal,
}

impl TimingArg {
    pub fn as_str(self) -> &'static str {
        match self {
            TimingArg::Fixed => "fixed",
            TimingArg::Optimal => "optimal",
        }
    }
}

const PLAN_EXAMPLES: &str = "Examples:\n  poe plan --to 0.6,0.3,0.6\n  \
poe plan --to 0.7,0.2,0.6,3.1416,0,0 --duration 5 --dt 0.005 --json\n  \
poe plan --path assets/paths/bezier_demo.toml -o plan.mcap --csv plan.csv --report plan.svg\n  \
poe plan --path assets/paths/thesis_line.toml --derivatives bezier --bezier-order 9\n  \
poe inspect plan.mcap\n(--help shows the MCAP topics)";

/// A library request error as the CLI reports it: the flag it concerns, bad input (exit 2).
pub fn flag_error(e: &RequestError) -> anyhow::Error {
    anyhow!("--{}: {}", e.argument.replace('_', "-"), e.message)
}

pub fn dispatch(ctx: &Context, cmd: &PlanCommand) -> Result<Report> {
    cmd.output.check(&[
        ("--path", cmd.task.path.as_deref()),
        ("--obstacles", cmd.obstacles.as_deref()),
        ("--urdf", cmd.robot.urdf.as_deref()),
    ])?;
    let robot = cmd.robot.load_for_dynamics()?;
    let rates = cmd.task.rates()?;
    let mut scene = load_obstacles(cmd.obstacles.as_deref())?;
    let given = cmd.task.load(&robot)?;
    let choice = cmd.method.unwrap_or(if given.is_some() { Method::Nr } else { Method::SiPoe });
    let method = planner::Method::from_choice(choice.as_str(), cmd.faithful, cmd.solver.map(CsaSolverArg::as_str))
        .map_err(|e| flag_error(&e))?;
    let method = with_self_collision_flags(cmd, method)?;
    if given.is_none() && cmd.task.start_joints.is_some() {
        bail!("--start-joints needs a task (--to or --path): the default paths start at their own posture");
    }
    let task = match given {
        Some(t) => t,
        None if choice == Method::Nr => bail!("{NO_TASK}"),
        None => default_task(choice.as_str(), &robot, &cmd.task, &mut scene)?,
    };
    let mut warnings = Vec::new();
    if let (Some(file), false) = (&cmd.obstacles, method.avoids_obstacles()) {
        warnings.push(format!(
            "--method {} ignores obstacles: the obstacles of {} are drawn in the MCAP file (and their clearance \
             reported) but not avoided",
            choice.as_str(),
            file.display()
        ));
    }
    let mut request = PlanRequest::new(task.task.clone(), method).with_rates(rates).with_seed(cmd.seed.unwrap_or(0));
    request.scene = scene;
    request.limits = cmd.task.limits();
    request.strict_limits = cmd.strict_limits;
    request.timing = planner::Timing::from_choice(cmd.timing.map_or("fixed", TimingArg::as_str), &cmd.retime.choice())
        .map_err(|e| flag_error(&e))?;
    let planned = if choice == Method::Dqn {
        let bar = progress::Bar::start(ctx, request.task.times.len().saturating_sub(1) as u64, "planning (dqn)");
        let mut on_progress = |p: planner::Progress| bar.set(p.done as u64, p.status);
        planner::plan_observed(&robot, &request, Some(&mut on_progress))
    } else {
        progress::run(ctx, &format!("planning ({})", choice.as_str()), || planner::plan(&robot, &request))
    }
    .map_err(|e| match e {
        PlanError::LimitsExceeded { violation, .. } => {
            strict_failed(ctx.json, "plan", &violation, robot.notes_for(ctx.json), cmd.output.to_stdout())
        }
        e => failure(e),
    })?;
    let mut notes = robot.notes_for(ctx.json);
    if cmd.seed.is_some() && !request.method.is_stochastic() {
        notes.push(format!("--seed is ignored: --method {} is deterministic", choice.as_str()));
    }
    let mut meta = McapMeta::for_robot(&robot, LIBRARY);
    meta.seed = request.method.is_stochastic().then_some(request.seed);
    meta.options = Value::Object(options(cmd, choice));
    meta.request = serde_json::to_value(&request).unwrap_or(Value::Null);
    meta.extra_metrics = planned.mcap_metrics();
    let m = &planned.plan.metrics;
    let title = format!(
        "poe plan: {}, method {}, {} samples over {} s ({})",
        robot.name,
        choice.as_str(),
        m.samples,
        short(m.duration_s),
        task.source
    );
    let artifacts = Artifacts {
        robot: &robot,
        plan: &planned.plan,
        scene: request.scene.as_ref(),
        meta,
        clearance: planned.clearance.as_deref(),
        title,
    };
    let written = cmd.output.write(ctx, &artifacts)?;
    let obstacles = path_value(&cmd.obstacles).unwrap_or(Value::Null);
    Ok(Report::new(
        ctx.json,
        || text(&robot, &task, &request, &planned, &written),
        || json(&planned, obstacles, &written),
        notes,
    )
    .with_warnings(warnings)
    .stdout_taken(cmd.output.to_stdout()))
}

/// --self-margin, --(no-)self-collision and --smoothing-window into SI-PoE's options (refused for
/// other methods).
fn with_self_collision_flags(cmd: &PlanCommand, method: planner::Method) -> Result<planner::Method> {
    if cmd.self_margin.is_none() && !cmd.no_self_collision && !cmd.self_collision && cmd.smoothing_window.is_none() {
        return Ok(method);
    }
    match method {
        planner::Method::SiPoe(mut o) => {
            if let Some(m) = cmd.self_margin {
                if !(m >= 0.0 && m.is_finite()) {
                    bail!("--self-margin: must be non-negative and finite, got {m}");
                }
                o.self_margin = m;
            }
            if cmd.self_collision || cmd.no_self_collision {
                o.self_collision = Some(cmd.self_collision);
            }
            if let Some(w) = cmd.smoothing_window {
                if !(w >= 0.0 && w.is_finite()) {
                    bail!("--smoothing-window: must be non-negative and finite, got {w}");
                }
                o.smoothing_window = w;
            }
            Ok(planner::Method::SiPoe(o))
        }
        other => {
            let flag = match (cmd.self_margin, cmd.self_collision, cmd.no_self_collision) {
                (Some(_), _, _) => "--self-margin",
                (None, true, _) => "--self-collision",
                (None, false, true) => "--no-self-collision",
                (None, false, false) => "--smoothing-window",
            };
            bail!("{flag}: applies to method si-poe only, not {}", other.name())
        }
    }
}

/// Every flag as given (and the method), for the MCAP `poe` metadata.
fn options(cmd: &PlanCommand, method: Method) -> Map<String, Value> {
    let mut o = Map::new();
    o.insert("command".into(), "plan".into());
    o.insert("method".into(), method.as_str().into());
    if cmd.faithful {
        o.insert("faithful".into(), true.into());
    }
    if cmd.strict_limits {
        o.insert("strict_limits".into(), true.into());
    }
    put(&mut o, "seed", cmd.seed.map(Value::from));
    put(&mut o, "timing", cmd.timing.map(|t| Value::from(t.as_str())));
    cmd.retime.options(&mut o);
    put(&mut o, "solver", cmd.solver.map(|s| Value::from(s.as_str())));
    put(&mut o, "obstacles", path_value(&cmd.obstacles));
    put(&mut o, "self_margin", cmd.self_margin.map(Value::from));
    put(&mut o, "smoothing_window", cmd.smoothing_window.map(Value::from));
    if cmd.self_collision || cmd.no_self_collision {
        o.insert("self_collision".into(), cmd.self_collision.into());
    }
    cmd.task.options(&mut o);
    cmd.robot.options(&mut o);
    o
}
