//! `poe plan`: a joint trajectory that moves the tool along a Cartesian task.

use crate::artifacts::{Artifacts, LIBRARY, OutputArgs, Written, load_obstacles, path_value, put};
use crate::cli::Context;
use crate::output::{Failed, Report, json_vec, mm, num, sci, short, tuple};
use crate::progress;
use crate::robot::{Robot, RobotArgs};
use crate::task::{LoadedTask, Rates, TaskArgs, flag_times, plan_nr};
use anyhow::{Result, anyhow, bail};
use clap::{Args, ValueEnum};
use poe_ik::collision::Scene;
use poe_ik::collision::{CollisionChecker, RobotGeometry};
use poe_ik::path::task::Task;
use poe_ik::plan::Plan;
use poe_ik::planners::si_poe;
use poe_ik::planners::si_poe::SiPoeOptions;
use poe_io::mcap::McapMeta;
use serde_json::{Map, Value};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Planning methods of the dissertation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Newton–Raphson IK at every sample (Eq. 3.18–3.19), warm-started from the previous one,
    /// with configuration jumps refused (chapter 3).
    Nr,
    /// Swarm-intelligence PoE IK with obstacle avoidance (chapter 5): real link geometry,
    /// refinement and swept checks (or --faithful for the published algorithm).
    #[value(name = "si-poe")]
    SiPoe,
    /// Constant-screw-axis trajectory (chapter 4): the end orientation whose screw motion
    /// T(s) = T₀exp(log(T₀⁻¹T₁)s) is closest to the Bézier path (Eq. 4.12) is fitted by --solver
    /// pso|q|dqn, then the screw motion is planned by NR IK.
    Csa,
    /// Deep Q-learning IK (chapter 6): a DQN agent moves the joints by ±δθ until each waypoint's
    /// fitness ‖log(T⁻¹T_d)‖ is within 0.005 (or --faithful for Table 6.1's setting).
    Dqn,
}

/// The CSA solvers of §4.2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CsaSolverArg {
    /// Particle swarm from a 5×5×5 grid over ±90° with constriction (Eq. 4.13–4.15).
    Pso,
    /// Tabular Q-learning, 27 actions of ±0.1° (α = 1.1, γ = 0.8).
    Q,
    /// Deep Q-network 3→24→48→27 (Table 4.1).
    Dqn,
}

impl Method {
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Nr => "nr",
            Method::SiPoe => "si-poe",
            Method::Csa => "csa",
            Method::Dqn => "dqn",
        }
    }
}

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
/// and the exact accelerations of a path that starts there are unbounded in the first samples
/// (so are the torques: see "within limits"). Start slightly bent, e.g. --start-joints
/// 0,-0.3,0,0.6,0,-0.3,0, or use --derivatives bezier as the dissertation does.
///
/// --obstacles FILE reads an obstacle file (TOML: spheres, boxes, capsules, cylinders, half-spaces;
/// see assets/scenarios/thesis_spheres.toml) and draws it on /obstacles in the MCAP file. --method
/// nr does NOT avoid obstacles (it warns so); obstacle avoidance is SI-PoE's job.
///
/// JSON: {"method", "robot", "derivatives", "samples", "duration_s", "max_position_error_m",
/// "mean_position_error_m", "max_orientation_error_rad" (null for position-only paths),
/// "min_joint_limit_margin" (rad or m), "peak_joint_speed" [n] (rad/s), "peak_speed_ratio",
/// "peak_torque" [n] (N·m), "peak_torque_ratio", "within_limits", "compute_time_s",
/// "final_joints" [n], "bezier_maape" [n] (Eq. 3.20, in [0, π/2]) with --derivatives bezier,
/// "obstacles" (the file, or null) and "outputs" {"mcap", "mcap_bytes", "mcap_messages", "csv",
/// "report", "report_bytes"} (null where not written)}. Ratios are peak / limit (≤ 1 is within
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

    /// Obstacle file (TOML) to draw in the MCAP file; --method nr does not avoid them.
    #[arg(long, value_name = "FILE")]
    pub obstacles: Option<PathBuf>,

    #[command(flatten)]
    pub task: TaskArgs,

    #[command(flatten)]
    pub robot: RobotArgs,

    #[command(flatten)]
    pub output: OutputArgs,
}

const PLAN_EXAMPLES: &str = "Examples:\n  poe plan --to 0.6,0.3,0.6\n  \
poe plan --to 0.7,0.2,0.6,3.1416,0,0 --duration 5 --dt 0.005 --json\n  \
poe plan --path assets/paths/bezier_demo.toml -o plan.mcap --csv plan.csv --report plan.svg\n  \
poe plan --path assets/paths/thesis_line.toml --derivatives bezier --bezier-order 9\n  \
poe inspect plan.mcap\n(--help shows the MCAP topics)";

/// The message for `poe plan --method nr` without --to or --path.
pub const NO_TASK: &str = "no task given: use --to or --path (without a task, poe plan runs the default SI-PoE scenario with --method si-poe)";

/// The default SI-PoE scenario (assets/scenarios): the thesis's three spheres and a Bézier path
/// round them from a raised start posture (the home posture collides with sphere 1).
const DEFAULT_PATH: &str = include_str!("../../../../assets/scenarios/thesis_path.toml");
const DEFAULT_OBSTACLES: &str = include_str!("../../../../assets/scenarios/thesis_spheres.toml");
/// The learners' default task (--method csa and dqn without a task): the Bézier demo path, with
/// 100 segments (the dissertation's 100-point paths of §6.3) unless --dt says otherwise.
const DEFAULT_LEARNER_PATH: &str = include_str!("../../../../assets/paths/bezier_demo.toml");
const DEFAULT_LEARNER_ORIGIN: &str = "assets/paths/bezier_demo.toml";
/// Waypoint intervals of the learners' default task.
const DEFAULT_LEARNER_SEGMENTS: usize = 100;

/// What a planning method produced. A new method is one arm in [`dispatch`] that fills this in.
pub struct Planned {
    pub plan: Plan,
    /// How θ̇ and θ̈ were computed (NR), for the text and JSON output.
    pub rates: Option<Rates>,
    /// MAAPE of the Bézier fit per joint (NR with --derivatives bezier).
    pub bezier_maape: Option<Vec<f64>>,
    /// Metrics beyond [`poe_ik::plan::PlanMetrics`] (e.g. `min_clearance_m`), for the MCAP
    /// `metrics` record.
    pub extra_metrics: Map<String, Value>,
    /// Minimum clearance to the obstacles per sample [m], for the report.
    pub clearance: Option<Vec<f64>>,
    /// The obstacles to draw: the --obstacles file, or a method's own scenario.
    pub scene: Option<Scene>,
    /// One line describing the method for the text output.
    pub description: String,
    /// The seed the method used, if it is stochastic.
    pub seed: Option<u64>,
    /// Metrics for the MCAP `metrics` record only (too long for the terminal or `--json`, e.g.
    /// DQN-IK's 3ⁿ-entry action histogram).
    pub mcap_metrics: Map<String, Value>,
    /// Extra lines for the text output, after the method line.
    pub details: Vec<String>,
}

/// `--method csa`: fit the constant-screw-axis motion closest to the task's Bézier path, then
/// plan it by NR IK (with the task's times, start and rate method).
fn plan_csa(
    ctx: &Context,
    cmd: &PlanCommand,
    robot: &Robot,
    task: &Task,
    rates: Rates,
    scene: Option<Scene>,
) -> Result<Planned> {
    use poe_ik::planners::csa;
    use poe_ik::planners::csa::CsaOptions;
    use poe_ik::planners::csa::CsaPlanError;
    use poe_ik::planners::csa::CsaSolver;
    let solver = match cmd.solver.unwrap_or(CsaSolverArg::Pso) {
        CsaSolverArg::Pso => CsaSolver::Pso,
        CsaSolverArg::Q => CsaSolver::QLearning,
        CsaSolverArg::Dqn => CsaSolver::Dqn,
    };
    let seed = cmd.seed.unwrap_or(0);
    let nr_opts = poe_ik::plan::NrOptions {
        tracking: poe_ik::ik::tracking::TrackingOptions::default(),
        bezier_order: match rates {
            Rates::Exact => None,
            Rates::Bezier { order } => Some(order),
        },
    };
    let env = poe_core::Environment::default();
    let names = robot.joint_names.clone();
    let cp = progress::run(ctx, "fitting and planning the screw (csa)", || {
        let options = CsaOptions::default();
        csa::plan(&robot.model, names, task, &env, &csa::FitRequest { solver, options: &options, seed }, &nr_opts)
    })
    .map_err(|e| match e {
        CsaPlanError::NotBezier(_) => {
            anyhow!("--method csa: {e} (give a path file with a [bezier] section, or no task for the demo path)")
        }
        CsaPlanError::Csa(e) => anyhow!("--method csa: {e}"),
        CsaPlanError::Plan(e) => crate::task::plan_error(e),
    })?;
    let extra = cp.metrics();
    let csa::CsaPlanned { fit: fitted, planned: nr, fitness_samples, max_bezier_deviation_m: deviation } = cp;
    let plan = nr.plan;
    let a = fitted.angles_rad.map(f64::to_degrees);
    let details = vec![
        format!(
            "CSA: θ = ({}, {}, {})°, fitness E = {} m over {} samples (from {} m), {} iterations, {}, fitted in {:.1} ms",
            short(a[0]),
            short(a[1]),
            short(a[2]),
            short(fitted.fitness),
            fitness_samples,
            short(fitted.start_fitness),
            fitted.iterations,
            if fitted.converged { "converged" } else { "stopped at its iteration cap" },
            fitted.compute_time_s * 1e3
        ),
        format!("CSA: the screw motion runs at most {} mm from the Bézier path", mm(deviation)),
    ];
    Ok(Planned {
        plan,
        rates: Some(rates),
        bezier_maape: nr.bezier_maape,
        extra_metrics: extra,
        clearance: None,
        scene,
        description: format!("csa (constant screw axis fitted by {}, ch. 4; then NR IK)", fitted.solver.name()),
        seed: Some(seed),
        mcap_metrics: Map::new(),
        details,
    })
}

/// `--method dqn`: DQN-IK along the task's samples (every sample is a waypoint).
fn plan_dqn(ctx: &Context, cmd: &PlanCommand, robot: &Robot, task: &Task, scene: Option<Scene>) -> Result<Planned> {
    use poe_ik::planners::dqn_ik;
    use poe_ik::planners::dqn_ik::DqnIkOptions;
    use poe_ik::planners::dqn_ik::Exploration;
    use poe_ik::planners::dqn_ik::StepRule;
    let mut opts = if cmd.faithful { DqnIkOptions::faithful() } else { DqnIkOptions::default() };
    if let Some(seed) = cmd.seed {
        opts.seed = seed;
    }
    let model = &robot.model;
    let samples = task.trajectory.sample_times(&task.times);
    let bar = progress::Bar::start(ctx, samples.len().saturating_sub(1) as u64, "planning (dqn)");
    let mut on_waypoint = |p: dqn_ik::Progress| {
        bar.set(p.waypoint as u64, format!("{} actions, fitness {:.4}, ε {:.2}", p.steps, p.fitness, p.epsilon));
    };
    let result = dqn_ik::plan(model, &samples, &task.start_joints, &opts, Some(&mut on_waypoint));
    drop(bar);
    let dp = result.map_err(|e| Failed::new(format!("planning failed: {e}")))?;
    let mut plan = dp.evaluate(model, &poe_core::Environment::default()).map_err(|e| anyhow!("{e}"))?;
    plan.joint_names = robot.joint_names.clone();
    let r = &dp.report;
    let mut extra = r.metrics(&opts);
    // The whole 3ⁿ-entry histogram goes to the MCAP file only (too long for the terminal / --json).
    let mut mcap_metrics = Map::new();
    if let Some(h) = extra.remove("action_histogram") {
        mcap_metrics.insert("action_histogram".into(), h);
    }
    let step = match opts.step {
        StepRule::Fixed { step_rad } => format!("δθ = {}°", short(step_rad.to_degrees())),
        StepRule::Adaptive { min_rad, max_rad, .. } => {
            format!("adaptive δθ {}°..{}°", short(min_rad.to_degrees()), short(max_rad.to_degrees()))
        }
    };
    let explore = match opts.exploration {
        Exploration::Uniform => "uniform exploration".to_string(),
        Exploration::LookAhead { .. } => "FK look-ahead exploration".to_string(),
    };
    let mode = if cmd.faithful { "faithful, Table 6.1" } else { "practical" };
    let details = vec![
        format!(
            "DQN: {} actions ({} by the network, {} of them lowered the fitness), {} gradient steps, ε now {:.3}",
            r.steps, r.greedy_steps, r.greedy_improved, r.train_steps, r.final_epsilon
        ),
        format!(
            "DQN: every waypoint within fitness {} (max {:.5}); per joint −/0/+ action counts {}",
            short(opts.goal_fitness),
            r.max_fitness,
            r.joint_action_counts.iter().map(|c| format!("{}/{}/{}", c[0], c[1], c[2])).collect::<Vec<_>>().join(" ")
        ),
    ];
    Ok(Planned {
        plan,
        rates: None,
        bezier_maape: None,
        extra_metrics: extra,
        clearance: None,
        scene,
        description: format!("dqn (deep Q-learning IK, ch. 6; {mode}: {step}, {explore})"),
        seed: Some(opts.seed),
        mcap_metrics,
        details,
    })
}

/// Applies `--duration` (the default path runs over t_f = that instead of its file's) and the
/// sample times `times(t_f)` (from `--dt`, or the default path's own sampling) to a default path.
fn retime(task: &mut Task, duration: Option<f64>, times: impl Fn(f64) -> Result<Vec<f64>>) -> Result<()> {
    let tf = duration.unwrap_or(task.trajectory.duration);
    task.times = times(tf)?;
    task.trajectory.duration = tf;
    Ok(())
}

pub fn dispatch(ctx: &Context, cmd: &PlanCommand) -> Result<Report> {
    cmd.output.check()?;
    let robot = cmd.robot.load()?;
    let rates = cmd.task.rates()?;
    let mut scene = load_obstacles(cmd.obstacles.as_deref())?;
    let given = cmd.task.load(&robot)?;
    let method = cmd.method.unwrap_or(if given.is_some() { Method::Nr } else { Method::SiPoe });
    if cmd.faithful && !matches!(method, Method::SiPoe | Method::Dqn) {
        bail!("--faithful applies to --method si-poe and dqn only");
    }
    if cmd.solver.is_some() && method != Method::Csa {
        bail!("--solver applies to --method csa only");
    }
    if given.is_none() && cmd.task.start_joints.is_some() {
        bail!("--start-joints needs a task (--to or --path): the default paths start at their own posture");
    }
    let task = match given {
        Some(t) => t,
        None if method == Method::SiPoe && robot.source == "built-in" => {
            if scene.is_none() {
                scene = Some(
                    poe_io::obstacles::parse(DEFAULT_OBSTACLES, "assets/scenarios/thesis_spheres.toml")
                        .map_err(|e| anyhow!("{e}"))?,
                );
            }
            let mut task = poe_io::task::parse(DEFAULT_PATH, "assets/scenarios/thesis_path.toml", &robot.model)
                .map_err(|e| anyhow!("{e}"))?;
            if cmd.task.duration.is_some() || cmd.task.dt.is_some() {
                let file_dt = task.times[1] - task.times[0];
                retime(&mut task, cmd.task.duration, |tf| flag_times(tf, cmd.task.dt.unwrap_or(file_dt)))?;
            }
            LoadedTask { task, source: "the default scenario (assets/scenarios: thesis spheres)".to_string() }
        }
        None if matches!(method, Method::Dqn | Method::Csa) && robot.source == "built-in" => {
            let mut task = poe_io::task::parse(DEFAULT_LEARNER_PATH, DEFAULT_LEARNER_ORIGIN, &robot.model)
                .map_err(|e| anyhow!("{e}"))?;
            retime(&mut task, cmd.task.duration, |tf| match cmd.task.dt {
                Some(dt) => flag_times(tf, dt),
                None => Ok((0..=DEFAULT_LEARNER_SEGMENTS)
                    .map(|k| tf * k as f64 / DEFAULT_LEARNER_SEGMENTS as f64)
                    .collect()),
            })?;
            LoadedTask { task, source: format!("the learners' default path ({DEFAULT_LEARNER_ORIGIN})") }
        }
        None => bail!("{NO_TASK}"),
    };
    let mut warnings = Vec::new();
    let planned = match method {
        Method::Nr => {
            if let Some(file) = &cmd.obstacles {
                warnings.push(format!(
                    "--method nr ignores obstacles: the obstacles of {} are drawn in the MCAP file but not avoided",
                    file.display()
                ));
            }
            let nr = progress::run(ctx, "planning (nr)", || plan_nr(&robot, &task.task, rates))?;
            let mut extra_metrics = Map::new();
            if let Some(maape) = &nr.bezier_maape {
                extra_metrics.insert("bezier_maape".into(), json_vec(maape.iter().copied()));
            }
            Planned {
                plan: nr.plan,
                rates: Some(nr.rates),
                bezier_maape: nr.bezier_maape,
                extra_metrics,
                clearance: None,
                scene,
                description: "nr (Newton–Raphson IK per sample, Eq. 3.18–3.19)".to_string(),
                seed: None,
                mcap_metrics: Map::new(),
                details: Vec::new(),
            }
        }
        Method::SiPoe => {
            if cmd.task.has_rate_flags() {
                bail!("--derivatives and --bezier-order apply to --method nr only");
            }
            let scene = scene.unwrap_or_default();
            let geometry = if robot.source == "built-in" {
                RobotGeometry::sawyer()
            } else {
                warnings.push("URDF robot: SI-PoE uses 5 cm capsules along the chain as the link geometry".to_string());
                RobotGeometry::capsules_along_chain(&robot.model, 0.05)
            };
            let mut opts = if cmd.faithful { SiPoeOptions::faithful() } else { SiPoeOptions::default() };
            if let Some(seed) = cmd.seed {
                opts.seed = seed;
            }
            let t = &task.task;
            let model = &robot.model;
            let sp = progress::run(ctx, "planning (si-poe)", || {
                si_poe::plan(model, &geometry, &scene, &t.trajectory, &t.times, &t.start_joints, &opts)
            })
            .map_err(|e| Failed::new(format!("planning failed: {e}")))?;
            let mut plan = sp.evaluate(model, &poe_core::Environment::default()).map_err(|e| anyhow!("{e}"))?;
            plan.joint_names = robot.joint_names.clone();
            let rep = &sp.report;
            let mut extra_metrics = Map::new();
            let min_clear = rep.min_clearance.as_ref().map(|c| c.distance_m);
            extra_metrics.insert("min_clearance_m".into(), min_clear.map_or(Value::Null, Value::from));
            if let Ok(v) = serde_json::to_value(rep.min_clearance) {
                extra_metrics.insert("min_clearance_at".into(), v);
            }
            extra_metrics.insert("margin_m".into(), Value::from(rep.margin_m));
            extra_metrics.insert("mode".into(), Value::from(if cmd.faithful { "faithful" } else { "default" }));
            extra_metrics.insert("swarm_iterations".into(), Value::from(rep.total_iterations));
            // Per-sample clearance of the planned postures, for the report figure.
            let clearance = if scene.obstacles.is_empty() {
                None
            } else {
                let checker = CollisionChecker::new(model, &geometry, &scene);
                let mut data = poe_core::Data::new(model);
                Some(
                    (0..plan.trajectory.len())
                        .map(|k| {
                            checker.clearance(&mut data, plan.trajectory.q(k)).map_or(f64::INFINITY, |c| c.distance)
                        })
                        .collect(),
                )
            };
            let mode = if cmd.faithful { "faithful mode, virtual points" } else { "default mode, link geometry" };
            Planned {
                plan,
                rates: None,
                bezier_maape: None,
                extra_metrics,
                clearance,
                scene: Some(scene),
                description: format!("si-poe (swarm-intelligence PoE IK, ch. 5; {mode})"),
                seed: Some(opts.seed),
                mcap_metrics: Map::new(),
                details: Vec::new(),
            }
        }
        Method::Dqn => {
            if cmd.task.has_rate_flags() {
                bail!("--derivatives and --bezier-order apply to --method nr only");
            }
            if let Some(file) = &cmd.obstacles {
                warnings.push(format!(
                    "--method dqn ignores obstacles: the obstacles of {} are drawn in the MCAP file but not avoided",
                    file.display()
                ));
            }
            plan_dqn(ctx, cmd, &robot, &task.task, scene)?
        }
        Method::Csa => {
            if let Some(file) = &cmd.obstacles {
                warnings.push(format!(
                    "--method csa ignores obstacles: the obstacles of {} are drawn in the MCAP file but not avoided",
                    file.display()
                ));
            }
            plan_csa(ctx, cmd, &robot, &task.task, rates, scene)?
        }
    };
    let mut notes = robot.notes_for(ctx.json);
    if cmd.seed.is_some() && planned.seed.is_none() {
        notes.push(format!("--seed is ignored: --method {} is deterministic", method.as_str()));
    }
    let mut meta = McapMeta::new(&robot.name, LIBRARY);
    meta.seed = planned.seed;
    meta.options = Value::Object(options(cmd, method));
    meta.extra_metrics = planned.extra_metrics.clone();
    meta.extra_metrics.extend(planned.mcap_metrics.clone());
    let m = &planned.plan.metrics;
    let written = cmd.output.write(
        ctx,
        &Artifacts {
            robot: &robot,
            plan: &planned.plan,
            scene: planned.scene.as_ref(),
            meta,
            clearance: planned.clearance.as_deref(),
            title: format!(
                "poe plan: {}, method {}, {} samples over {} s ({})",
                robot.name,
                method.as_str(),
                m.samples,
                short(m.duration_s),
                task.source
            ),
        },
    )?;
    Ok(Report::new(
        ctx.json,
        || text(&robot, &task, &planned, &written),
        || json(&robot, cmd, method, &planned, &written),
        notes,
    )
    .with_warnings(warnings))
}

/// Every flag as given (and the method), for the MCAP `poe` metadata.
fn options(cmd: &PlanCommand, method: Method) -> Map<String, Value> {
    let mut o = Map::new();
    o.insert("command".into(), "plan".into());
    o.insert("method".into(), method.as_str().into());
    if cmd.faithful {
        o.insert("faithful".into(), true.into());
    }
    put(&mut o, "seed", cmd.seed.map(Value::from));
    put(
        &mut o,
        "solver",
        cmd.solver.map(|s| {
            Value::from(match s {
                CsaSolverArg::Pso => "pso",
                CsaSolverArg::Q => "q",
                CsaSolverArg::Dqn => "dqn",
            })
        }),
    );
    put(&mut o, "obstacles", path_value(&cmd.obstacles));
    cmd.task.options(&mut o);
    cmd.robot.options(&mut o);
    o
}

fn final_joints(plan: &Plan) -> &[f64] {
    let t = &plan.trajectory;
    if t.is_empty() { &[] } else { t.q(t.len() - 1) }
}

fn json(robot: &Robot, cmd: &PlanCommand, method: Method, planned: &Planned, written: &Written) -> Value {
    let mut v = Map::new();
    v.insert("method".into(), method.as_str().into());
    v.insert("robot".into(), robot.name.clone().into());
    v.insert("derivatives".into(), planned.rates.map_or(Value::Null, |r| r.as_str().into()));
    if let Ok(Value::Object(metrics)) = serde_json::to_value(&planned.plan.metrics) {
        v.extend(metrics);
    }
    v.insert("final_joints".into(), json_vec(final_joints(&planned.plan).iter().copied()));
    if let Some(maape) = &planned.bezier_maape {
        v.insert("bezier_maape".into(), json_vec(maape.iter().copied()));
    }
    for (k, x) in &planned.extra_metrics {
        v.entry(k.clone()).or_insert_with(|| x.clone());
    }
    v.insert("obstacles".into(), path_value(&cmd.obstacles).unwrap_or(Value::Null));
    v.insert("outputs".into(), written.json.clone());
    Value::Object(v)
}

/// `part` as a percentage of `whole` ("-" when the limit is missing).
fn percent(part: f64, whole: f64) -> String {
    if whole.is_finite() && whole > 0.0 { format!("{:.0} %", 100.0 * part / whole) } else { "-".to_string() }
}

fn limit(x: f64) -> String {
    if x.is_finite() { short(x) } else { "none".to_string() }
}

fn text(robot: &Robot, task: &LoadedTask, planned: &Planned, written: &Written) -> String {
    let plan = &planned.plan;
    let m = &plan.metrics;
    let mut o = String::new();
    let _ = writeln!(o, "Robot: {}", robot.describe());
    let _ = writeln!(o, "Task: {}", task.describe());
    let _ = writeln!(o, "Method: {}", planned.description);
    for line in &planned.details {
        let _ = writeln!(o, "{line}");
    }
    if let Some(rates) = planned.rates {
        let _ = writeln!(o, "Joint rates: {}", rates.describe());
    }
    if let Some(scene) = &planned.scene {
        let avoided = if planned.clearance.is_some() { "" } else { "; drawn in the MCAP file, not avoided" };
        let _ = writeln!(o, "Obstacles: {} (margin {} m{avoided})", scene.obstacles.len(), short(scene.margin));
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
        if planned.bezier_maape.is_some() { "    MAAPE" } else { "" }
    );
    for (i, name) in robot.joint_names.iter().enumerate() {
        let lim = &robot.model.joints()[i].limits;
        let (speed, torque) = (m.peak_joint_speed[i], m.peak_torque[i]);
        let maape = planned.bezier_maape.as_ref().map(|e| format!("  {:.1e}", e[i])).unwrap_or_default();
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
    if planned.bezier_maape.is_some() {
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
