//! `poe simulate`: the plant under computed-torque control, or with no control at all.

use crate::args::{parse_fraction, parse_non_negative};
use crate::artifacts::{Artifacts, LIBRARY, OutputArgs, Written, load_obstacles, path_value, put};
use crate::cli::Context;
use crate::output::{Failed, Report, json_num, json_vec, mm, sci, short, tuple};
use crate::progress;
use crate::robot::{Robot, RobotArgs};
use crate::task::{LoadedTask, Planned, Rates, TaskArgs, plan_nr, thesis_task};
use anyhow::{Result, anyhow, bail};
use clap::builder::RangedU64ValueParser;
use clap::{Args, ValueEnum};
use nalgebra::Vector3;
use poe_core::{Data, Environment};
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::plan::Plan;
use poe_ik::plan::first_non_finite;
use poe_ik::sim::Gains;
use poe_ik::sim::Simulation;
use poe_ik::sim::perturbed_model;
use poe_ik::sim::simulate_computed_torque;
use poe_ik::sim::simulate_open_loop;
use poe_io::mcap::McapMeta;
use serde_json::{Map, Value, json};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Viscous friction of the open-loop experiment (§3.1.2) [N·m·s/rad].
pub const OPEN_LOOP_FRICTION: f64 = 0.05;

/// What drives the joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Controller {
    /// Computed torque (Eq. 3.22–3.23) tracking the Newton–Raphson plan of the task.
    Ctc,
    /// No controller: zero torque, the arm moves under gravity and friction (§3.1.2).
    None,
}

impl Controller {
    fn as_str(self) -> &'static str {
        match self {
            Controller::Ctc => "ctc",
            Controller::None => "none",
        }
    }
}

/// Simulate the arm under computed-torque control of a planned task, or with zero torque
///
/// The plant is the robot's forward dynamics (gravity −9.81 m/s² along z, viscous friction
/// --friction, no joint limits), integrated by RK4 with --substeps steps per sample, the torque
/// held over each sample period.
///
/// --controller ctc plans the task as `poe plan --method nr` does (same task flags) and tracks
/// it with τ = M̃(θ)(θ̈_d + K_p e + K_i ∫e dt + K_d ė) + h̃(θ, θ̇), e = θ_d − θ (Eq. 3.22–3.23),
/// k_p = 50, k_i = 20, k_d = 10. M̃ and h̃ come from the exact model, or with --uncertainty from one
/// whose relative link frames M_{i−1,i} and gravity are randomly scaled by up to ±FRACTION
/// (seeded by --seed), as in the dissertation. Without --to or --path it runs the dissertation's
/// closed-loop case (assets/paths/thesis_line.toml, built in): the straight line from the home
/// pose M_s7 to T(t_f) of Eq. 3.17; add --derivatives bezier as the dissertation does (the
/// home posture is singular, so exact accelerations are unbounded at t = 0).
///
/// --controller none applies zero torque from --start-joints at rest over the sample times
/// (the dissertation's §3.1.2 experiment: `poe simulate --controller none`, 10 s, dt 0.01 s,
/// η = 0.05). With a task (--to/--path) the errors are against its NR plan; without, against
/// the start posture (the drift).
///
/// The errors are the plant's against the reference: max over samples and joints of
/// |θ_sim − θ_ref| and max over samples of ‖p(θ_sim) − p_d‖. A simulation whose state becomes
/// NaN or infinite fails with "simulation diverged" and exit code 1; so does a plan that fails.
///
/// JSON: {"controller", "robot", "reference", "derivatives", "uncertainty", "seed", "friction",
/// "substeps", "gains", "samples", "duration_s", "max_joint_error_deg", "max_joint_error_at"
/// {sample, t, joint}, "max_position_error_m", "max_position_error_at" {sample, t}, "max_torque"
/// [n] (N·m), "max_torque_ratio" (of the effort limits), "final_joints" [n], "plan" (the
/// reference plan's metrics, as `poe plan --json`, or null), "bezier_maape",
/// "simulation_time_s"}.
///
/// JSON also has "obstacles" (the file, or null) and "outputs" {"mcap", "mcap_bytes",
/// "mcap_messages", "csv", "report", "report_bytes"} (null where not written).
///
/// --csv FILE writes the simulated samples with the header of `poe plan --csv`:
/// t,q1..qn,qd1..qdn,qdd1..qddn,tau1..taun,x,y,z (the plant's θ, θ̇, θ̈, the applied torque and
/// the tool position reached). -o FILE.mcap writes the same samples as a plan file (method
/// simulate-ctc or simulate-none: /joint_states carries the plant's θ, θ̇ and the applied τ,
/// /desired_path the reference tool path), --report FILE.svg the figure of `poe plan --report`
/// for the simulated motion. --obstacles FILE only draws the obstacles in the MCAP file (the
/// simulation ignores them). Output files are written atomically and only on success.
#[derive(Args, Debug)]
#[command(after_help = SIMULATE_EXAMPLES, after_long_help = concat!("Examples:\n  \
poe simulate --controller ctc --derivatives bezier\n  \
poe simulate --controller ctc --path assets/paths/thesis_line.toml --derivatives bezier --uncertainty 0.02 --seed 3 --json\n  \
poe simulate --controller ctc --to 0.6,0.3,0.6 --csv ctc.csv -o ctc.mcap --report ctc.svg\n  \
poe simulate --controller none --duration 10 --dt 0.01", crate::mcap_help!()))]
pub struct SimulateCommand {
    /// The controller: ctc (computed torque along the planned task) or none (zero torque).
    #[arg(long, value_enum)]
    pub controller: Controller,

    /// Model uncertainty of the controller (ctc only): every component of the relative link frame
    /// positions and of gravity is scaled by 1 + u, u uniform in [−FRACTION, FRACTION] (0.02 is
    /// the dissertation's ±2 %) [default: 0, the exact model].
    #[arg(long, value_name = "FRACTION", value_parser = parse_fraction, allow_hyphen_values = true)]
    pub uncertainty: Option<f64>,

    /// Seed of the random perturbation of --uncertainty.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,

    /// Viscous friction coefficient η ≥ 0 of the plant at every joint (τ_fr = −η θ̇), in
    /// N·m·s/rad [default: 0 for ctc, 0.05 for none (§3.1.2)].
    #[arg(long, value_name = "ETA", value_parser = parse_non_negative, allow_hyphen_values = true)]
    pub friction: Option<f64>,

    /// RK4 steps per sample period.
    #[arg(long, value_name = "K", default_value_t = 2, value_parser = RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub substeps: usize,

    /// Obstacle file (TOML) to draw in the MCAP file; the simulation ignores obstacles.
    #[arg(long, value_name = "FILE")]
    pub obstacles: Option<PathBuf>,

    #[command(flatten)]
    pub task: TaskArgs,

    #[command(flatten)]
    pub robot: RobotArgs,

    #[command(flatten)]
    pub output: OutputArgs,
}

const SIMULATE_EXAMPLES: &str = "Examples:\n  poe simulate --controller ctc --derivatives bezier\n  \
poe simulate --controller ctc --path assets/paths/thesis_line.toml --derivatives bezier --uncertainty 0.02 --seed 3 --json\n  \
poe simulate --controller ctc --to 0.6,0.3,0.6 --csv ctc.csv -o ctc.mcap --report ctc.svg\n  \
poe simulate --controller none --duration 10 --dt 0.01\n(--help shows the MCAP topics)";

/// What the simulation was compared with.
enum Reference {
    /// The NR plan of a task.
    Plan(Box<PlannedTask>),
    /// The start posture (--controller none without a task).
    StartPosture,
}

/// A task and its NR plan.
struct PlannedTask {
    task: LoadedTask,
    planned: Planned,
}

/// A finished simulation and its errors against the reference.
struct Outcome {
    reference: Reference,
    sim: Simulation,
    env: Environment,
    uncertainty: f64,
    /// max |θ_sim − θ_ref| [rad], at (sample, joint).
    max_joint_error: (f64, usize, usize),
    /// max ‖p(θ_sim) − p_d‖ [m], at sample.
    max_position_error: (f64, usize),
    max_torque: Vec<f64>,
    time_s: f64,
}

pub fn dispatch(ctx: &Context, cmd: &SimulateCommand) -> Result<Report> {
    cmd.output.check()?;
    let robot = cmd.robot.load()?;
    let scene = load_obstacles(cmd.obstacles.as_deref())?;
    let model = &robot.model;
    let friction = cmd.friction.unwrap_or(match cmd.controller {
        Controller::Ctc => 0.0,
        Controller::None => OPEN_LOOP_FRICTION,
    });
    let env = Environment { friction, ..Environment::default() };
    let n = robot.dof();
    let (reference, sim, uncertainty, time_s) = match cmd.controller {
        Controller::Ctc => {
            let rates = cmd.task.rates()?;
            let task = match cmd.task.load(&robot)? {
                Some(task) => task,
                None if cmd.task.has_timing_flags() => bail!(
                    "--duration, --dt and --start-joints need --to: the built-in thesis case that --controller ctc \
                     runs without a task has its own (see assets/paths/thesis_line.toml)"
                ),
                None => thesis_task(&robot)?,
            };
            let planned = progress::run(ctx, "planning the reference (nr)", || plan_nr(&robot, &task.task, rates))?;
            let uncertainty = cmd.uncertainty.unwrap_or(0.0);
            let (ctrl_model, ctrl_gravity) = if uncertainty > 0.0 {
                perturbed_model(model, &env.gravity, uncertainty, cmd.seed)
                    .map_err(|e| anyhow!("--uncertainty {uncertainty}: cannot perturb the model: {e}"))?
            } else {
                (model.clone(), env.gravity)
            };
            let start = Instant::now();
            let sim = progress::run(ctx, "simulating (computed torque)", || {
                simulate_computed_torque(
                    model,
                    &env,
                    &ctrl_model,
                    &ctrl_gravity,
                    &planned.plan.trajectory,
                    &Gains::default(),
                    cmd.substeps,
                )
            })
            .map_err(diverged)?;
            (Reference::Plan(Box::new(PlannedTask { task, planned })), sim, uncertainty, start.elapsed().as_secs_f64())
        }
        Controller::None => {
            if cmd.uncertainty.is_some_and(|u| u > 0.0) {
                bail!("--uncertainty perturbs the controller's model; --controller none has no controller");
            }
            if cmd.task.has_rate_flags() {
                bail!(
                    "--derivatives and --bezier-order set the reference rates of --controller ctc; none uses no rates"
                );
            }
            let (reference, q0, times) = match cmd.task.load(&robot)? {
                Some(task) => {
                    let planned = progress::run(ctx, "planning the reference (nr)", || {
                        plan_nr(&robot, &task.task, Rates::Exact)
                    })?;
                    let (q0, times) = (task.task.start_joints.clone(), task.task.times.clone());
                    (Reference::Plan(Box::new(PlannedTask { task, planned })), q0, times)
                }
                None => (Reference::StartPosture, cmd.task.start_joints(&robot)?, cmd.task.times()?),
            };
            let zeros = vec![0.0; n];
            let start = Instant::now();
            let sim = progress::run(ctx, "simulating (zero torque)", || {
                simulate_open_loop(model, &env, &q0, &zeros, &zeros, &times, cmd.substeps)
            })
            .map_err(diverged)?;
            (reference, sim, 0.0, start.elapsed().as_secs_f64())
        }
    };
    let outcome = evaluate(&robot, reference, sim, env, uncertainty, time_s)?;
    let mut notes = robot.notes_for(ctx.json);
    if let (Controller::Ctc, Reference::Plan(p)) = (cmd.controller, &outcome.reference) {
        let m = &p.planned.plan.metrics;
        if !m.within_limits {
            notes.push(format!(
                "the reference is outside the robot's limits (peak speed {:.0} %, peak torque {:.0} % of the limits); \
                 if the path starts at a singular posture such as the home θ = 0, use --derivatives bezier or a bent start",
                m.peak_speed_ratio * 100.0,
                m.peak_torque_ratio * 100.0
            ));
        }
    }
    let mut warnings = Vec::new();
    if let Some(file) = &cmd.obstacles {
        warnings.push(format!(
            "the simulation ignores obstacles: the obstacles of {} are drawn in the MCAP file only",
            file.display()
        ));
    }
    let written = if cmd.output.any() {
        let plan = simulated_plan(&robot, cmd, &outcome)?;
        let mut meta = McapMeta::new(&robot.name, LIBRARY);
        meta.seed = (cmd.controller == Controller::Ctc && outcome.uncertainty > 0.0).then_some(cmd.seed);
        meta.options = Value::Object(options(cmd));
        meta.extra_metrics.insert("max_joint_error_rad".into(), json_num(outcome.max_joint_error.0));
        meta.extra_metrics.insert("simulation_time_s".into(), json_num(outcome.time_s));
        let title = format!(
            "poe simulate: {}, controller {}, {} samples over {} s",
            robot.name,
            cmd.controller.as_str(),
            plan.metrics.samples,
            short(plan.metrics.duration_s)
        );
        cmd.output.write(
            ctx,
            &Artifacts { robot: &robot, plan: &plan, scene: scene.as_ref(), meta, clearance: None, title },
        )?
    } else {
        cmd.output.nothing_written()
    };
    Ok(Report::new(ctx.json, || text(&robot, cmd, &outcome, &written), || json(&robot, cmd, &outcome, &written), notes)
        .with_warnings(warnings))
}

/// Every flag as given, for the MCAP `poe` metadata.
fn options(cmd: &SimulateCommand) -> Map<String, Value> {
    let mut o = Map::new();
    o.insert("command".into(), "simulate".into());
    o.insert("controller".into(), cmd.controller.as_str().into());
    put(&mut o, "uncertainty", cmd.uncertainty.map(Value::from));
    o.insert("seed".into(), cmd.seed.into());
    put(&mut o, "friction", cmd.friction.map(Value::from));
    o.insert("substeps".into(), cmd.substeps.into());
    put(&mut o, "obstacles", path_value(&cmd.obstacles));
    cmd.task.options(&mut o);
    cmd.robot.options(&mut o);
    o
}

/// The simulated motion as a plan (method `simulate-ctc` / `simulate-none`): the plant's θ, θ̇,
/// θ̈ and the applied torque, against the reference tool path (the task's, or the start pose held
/// still), with [`Plan::evaluate`]'s metrics for that torque.
fn simulated_plan(robot: &Robot, cmd: &SimulateCommand, out: &Outcome) -> Result<Plan> {
    let model = &robot.model;
    let states = &out.sim.states;
    let (desired, tracked) = match &out.reference {
        Reference::Plan(p) => (p.planned.samples.clone(), p.task.task.trajectory.orientation.tracks_orientation()),
        Reference::StartPosture => {
            let mut data = Data::new(model);
            let q0 = if states.is_empty() { vec![0.0; robot.dof()] } else { states.q(0).to_vec() };
            let start = model.fk_space(&mut data, &q0).map_err(|e| anyhow!("--start-joints: {e}"))?;
            let duration = states.t.last().copied().unwrap_or(0.0).max(f64::MIN_POSITIVE);
            let hold = CartesianTrajectory::line(&start, &start, duration, TimeScaling::Quintic);
            (hold.sample_times(&states.t), true)
        }
    };
    if desired.len() != states.len() {
        return Err(Failed::new(format!(
            "cannot store the simulation: {} simulated samples against {} reference samples",
            states.len(),
            desired.len()
        ))
        .into());
    }
    let method = format!("simulate-{}", cmd.controller.as_str());
    let mut plan = Plan::evaluate(
        model,
        poe_ik::plan::Label { method: &method, joint_names: robot.joint_names.clone(), compute_time_s: out.time_s },
        states.clone(),
        &desired,
        &out.env,
        tracked,
    )
    .map_err(|e| Failed::new(format!("cannot store the simulation: {e}")))?;
    // The effort is the torque the plant was driven with, not inverse dynamics of its motion.
    plan.tau.clone_from(&out.sim.tau);
    let m = &mut plan.metrics;
    m.peak_torque.clone_from(&out.max_torque);
    m.peak_torque_ratio = torque_ratio(robot, &out.max_torque);
    m.within_limits =
        m.min_joint_limit_margin.is_none_or(|x| x >= 0.0) && m.peak_speed_ratio <= 1.0 && m.peak_torque_ratio <= 1.0;
    Ok(plan)
}

/// A simulation error: with checked inputs, only a state that became NaN/∞ or a mass matrix
/// that stopped being positive definite can get here.
fn diverged(e: impl std::fmt::Display) -> anyhow::Error {
    Failed::new(format!("simulation diverged: {e} (the integration blew up; try a smaller --dt or more --substeps)"))
        .into()
}

/// Checks the simulation for non-finite values and computes its errors against the reference.
fn evaluate(
    robot: &Robot,
    reference: Reference,
    sim: Simulation,
    env: Environment,
    uncertainty: f64,
    time_s: f64,
) -> Result<Outcome> {
    let model = &robot.model;
    let n = robot.dof();
    let states = &sim.states;
    let len = states.len();
    let mut data = Data::new(model);
    // The reference joints (N × n) and tool positions at the samples.
    let (ref_q, desired): (Vec<f64>, Vec<Vector3<f64>>) = match &reference {
        Reference::Plan(p) => {
            (p.planned.plan.trajectory.q.clone(), p.planned.samples.iter().map(|s| s.pose.translation).collect())
        }
        Reference::StartPosture => {
            let q0 = if len > 0 { states.q(0).to_vec() } else { vec![0.0; n] };
            let p0 = model.fk_space(&mut data, &q0).map_err(|e| anyhow!("--start-joints: {e}"))?.translation;
            (q0.repeat(len), vec![p0; len])
        }
    };
    let mut max_joint_error = (0.0f64, 0, 0);
    let mut max_position_error = (0.0f64, 0);
    let mut max_torque = vec![0.0f64; n];
    let bad = first_non_finite(states, Some(&sim.tau));
    for k in 0..bad.map_or(len, |(k, _)| k) {
        for i in 0..n {
            let e = (states.q(k)[i] - ref_q[k * n + i]).abs();
            if e > max_joint_error.0 {
                max_joint_error = (e, k, i);
            }
            max_torque[i] = max_torque[i].max(sim.tau[k * n + i].abs());
        }
        let p = model.fk_space(&mut data, states.q(k)).map_err(diverged)?.translation;
        let e = (p - desired[k]).norm();
        if e > max_position_error.0 {
            max_position_error = (e, k);
        }
    }
    if let Some((k, what)) = bad {
        return Err(Failed::new(format!(
            "simulation diverged at sample {k} (t = {:.3} s): {what} is not finite; up to then the max joint error \
             was {:.4}° and the max position error {:.4} mm",
            states.t[k],
            max_joint_error.0.to_degrees(),
            max_position_error.0 * 1e3
        ))
        .into());
    }
    Ok(Outcome { reference, sim, env, uncertainty, max_joint_error, max_position_error, max_torque, time_s })
}

fn final_joints(states: &JointTrajectory) -> &[f64] {
    if states.is_empty() { &[] } else { states.q(states.len() - 1) }
}

fn json(robot: &Robot, cmd: &SimulateCommand, out: &Outcome, written: &Written) -> Value {
    let states = &out.sim.states;
    let (je, jk, ji) = out.max_joint_error;
    let (pe, pk) = out.max_position_error;
    let t = |k: usize| json_num(states.t.get(k).copied().unwrap_or(0.0));
    let ctc = cmd.controller == Controller::Ctc;
    let (reference, derivatives, plan, maape) = match &out.reference {
        Reference::Plan(p) => (
            "nr plan",
            if ctc { Value::from(p.planned.rates.as_str()) } else { Value::Null },
            serde_json::to_value(&p.planned.plan.metrics).unwrap_or(Value::Null),
            p.planned.bezier_maape.as_ref().map_or(Value::Null, |m| json_vec(m.iter().copied())),
        ),
        Reference::StartPosture => ("start posture", Value::Null, Value::Null, Value::Null),
    };
    let gains = Gains::default();
    json!({
        "controller": cmd.controller.as_str(),
        "robot": robot.name,
        "reference": reference,
        "derivatives": derivatives,
        "uncertainty": out.uncertainty,
        "seed": if ctc { Value::from(cmd.seed) } else { Value::Null },
        "friction": out.env.friction,
        "substeps": cmd.substeps,
        "gains": if ctc { json!({"kp": gains.kp, "ki": gains.ki, "kd": gains.kd}) } else { Value::Null },
        "samples": states.len(),
        "duration_s": json_num(states.t.last().copied().unwrap_or(0.0) - states.t.first().copied().unwrap_or(0.0)),
        "max_joint_error_deg": json_num(je.to_degrees()),
        "max_joint_error_at": {"sample": jk, "t": t(jk), "joint": ji + 1},
        "max_position_error_m": json_num(pe),
        "max_position_error_at": {"sample": pk, "t": t(pk)},
        "max_torque": json_vec(out.max_torque.iter().copied()),
        "max_torque_ratio": json_num(torque_ratio(robot, &out.max_torque)),
        "final_joints": json_vec(final_joints(states).iter().copied()),
        "plan": plan,
        "bezier_maape": maape,
        "simulation_time_s": out.time_s,
        "obstacles": path_value(&cmd.obstacles),
        "outputs": written.json,
    })
}

fn torque_ratio(robot: &Robot, max_torque: &[f64]) -> f64 {
    max_torque.iter().zip(robot.model.joints()).map(|(t, j)| t / j.limits.effort).fold(0.0, f64::max)
}

fn text(robot: &Robot, cmd: &SimulateCommand, out: &Outcome, written: &Written) -> String {
    let states = &out.sim.states;
    let unit = if robot.all_revolute() { "rad" } else { "rad or m" };
    let mut o = String::new();
    let _ = writeln!(o, "Robot: {}", robot.describe());
    match &out.reference {
        Reference::Plan(p) => {
            let _ = writeln!(o, "Task: {}", p.task.describe());
            let m = &p.planned.plan.metrics;
            let _ = writeln!(
                o,
                "Reference: NR plan (max position error {} mm, computed in {:.1} ms); joint rates: {}",
                mm(m.max_position_error_m),
                m.compute_time_s * 1e3,
                p.planned.rates.describe()
            );
        }
        Reference::StartPosture => {
            let _ = writeln!(
                o,
                "Reference: the start posture θ₀ = {} {unit} (no task given: the errors are the drift from it)",
                tuple(states.q(0))
            );
        }
    }
    match cmd.controller {
        Controller::Ctc => {
            let g = Gains::default();
            let _ = writeln!(
                o,
                "Controller: computed torque τ = M̃(θ)(θ̈_d + K_p e + K_i ∫e dt + K_d ė) + h̃(θ, θ̇) (Eq. 3.22–3.23), \
                 k_p = {}, k_i = {}, k_d = {}",
                short(g.kp),
                short(g.ki),
                short(g.kd)
            );
            if out.uncertainty > 0.0 {
                let _ = writeln!(
                    o,
                    "Controller model: relative link frames M_(i-1,i) and gravity scaled by up to ±{} % (seed {})",
                    short(out.uncertainty * 100.0),
                    cmd.seed
                );
            } else {
                let _ = writeln!(o, "Controller model: exact (the plant's)");
            }
        }
        Controller::None => {
            let _ = writeln!(o, "Controller: none (zero torque; the arm moves under gravity, §3.1.2)");
        }
    }
    let gr = out.env.gravity;
    let _ = writeln!(
        o,
        "Plant: RK4, {} substeps per sample; gravity {} m/s²; viscous friction η = {} N·m·s/rad",
        cmd.substeps,
        tuple(&[gr.x, gr.y, gr.z]),
        short(out.env.friction)
    );

    let (je, jk, ji) = out.max_joint_error;
    let (pe, pk) = out.max_position_error;
    let duration = states.t.last().copied().unwrap_or(0.0);
    let _ =
        writeln!(o, "\nTracking error against the reference ({} samples over {} s):", states.len(), short(duration));
    let _ = writeln!(
        o,
        "  max joint error     {}° (joint {} at t = {} s)",
        sci(je.to_degrees()),
        ji + 1,
        short(states.t.get(jk).copied().unwrap_or(0.0))
    );
    let _ = writeln!(
        o,
        "  max position error  {} mm (at t = {} s)",
        mm(pe),
        short(states.t.get(pk).copied().unwrap_or(0.0))
    );

    let w = robot.joint_names.iter().map(|s| s.chars().count()).max().unwrap_or(0).max(5);
    let _ = writeln!(o, "\nPer joint:");
    let _ = writeln!(o, "  {:>2}  {:<w$}  {:>12} {:>10}  {:>12}", "#", "joint", "max |τ|", "limit", "final θ");
    let last = final_joints(states);
    for (i, name) in robot.joint_names.iter().enumerate() {
        let lim = robot.model.joints()[i].limits.effort;
        let lim = if lim.is_finite() { short(lim) } else { "none".to_string() };
        let _ = writeln!(
            o,
            "  {:>2}  {name:<w$}  {:>12} {lim:>10}  {:>12}",
            i + 1,
            format!("{:.3}", out.max_torque[i]),
            format!("{:.4}", last[i])
        );
    }
    let units = if robot.all_revolute() { "(N·m; rad)" } else { "(N·m or N; rad or m)" };
    let _ = writeln!(o, "  {units}");
    let _ = writeln!(o, "\nSimulation time: {:.1} ms", out.time_s * 1e3);
    for line in &written.lines {
        let _ = writeln!(o, "{line}");
    }
    o
}
