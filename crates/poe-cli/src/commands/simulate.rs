//! `poe simulate`: the plant under computed-torque control, or with no control at all.

use super::plan::flag_error;
use crate::args::{parse_fraction, parse_non_negative};
use crate::artifacts::{Artifacts, LIBRARY, OutputArgs, Written, load_obstacles, path_value, put};
use crate::cli::Context;
use crate::output::{Failed, Report, mm, sci, short, tuple};
use crate::progress;
use crate::robot::{Robot, RobotArgs, RobotUx};
use crate::task::{LoadedTask, TaskArgs, describe_rates, thesis_task};
use anyhow::{Result, anyhow, bail};
use clap::builder::RangedU64ValueParser;
use clap::{Args, ValueEnum};
use poe_ik::planner::{self, SimError, SimReference, SimRequest, Simulated};
use poe_ik::sim::{Gains, IntegralStart, UncertaintyModel};
use poe_io::mcap::McapMeta;
use serde_json::{Map, Value};
use std::fmt::Write as _;
use std::path::PathBuf;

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
        self.to_library().as_str()
    }

    fn to_library(self) -> planner::Controller {
        match self {
            Controller::Ctc => planner::Controller::Ctc,
            Controller::None => planner::Controller::None,
        }
    }
}

/// How --uncertainty composes the perturbed relative frames (poe_ik::sim::UncertaintyModel).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UncertaintyRule {
    /// Each link's CG frame is its parent's true CG frame times the perturbed relative frame: the
    /// error stays in that link's CG location.
    PerLink,
    /// The perturbed relative frames composed down the chain (Modern Robotics' Mlist): the
    /// errors accumulate towards the tool.
    Chained,
}

impl UncertaintyRule {
    fn to_library(self) -> UncertaintyModel {
        match self {
            UncertaintyRule::PerLink => UncertaintyModel::PerLink,
            UncertaintyRule::Chained => UncertaintyModel::Chained,
        }
    }
}

/// Where the PID's integral term starts (poe_ik::sim::IntegralStart).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Integral {
    /// Where a controller that has held the start posture has integrated to: the first torque is
    /// the plant's inverse dynamics of the first reference sample (zero with an exact model).
    Settled,
    /// Zero: the controller is switched on at t = 0.
    Zero,
}

impl Integral {
    fn to_library(self) -> IntegralStart {
        match self {
            Integral::Settled => IntegralStart::Settled,
            Integral::Zero => IntegralStart::Zero,
        }
    }
}

/// Simulate the arm under computed-torque control of a planned task, or with zero torque
///
/// The plant is the robot's forward dynamics (gravity −9.81 m/s² along z, viscous friction
/// --friction, no joint limits), integrated by RK4 with --substeps steps per control period, the
/// torque held over each control period (--control-period, 1 ms by default; 0: each sample period).
///
/// --controller ctc plans the task as `poe plan --method nr` does (same task flags) and tracks
/// it with τ = M̃(θ)(θ̈_d + K_p e + K_i ∫e dt + K_d ė) + h̃(θ, θ̇), e = θ_d − θ (Eq. 3.22–3.23),
/// k_p = 50, k_i = 20, k_d = 10. M̃ and h̃ come from the exact model, or with --uncertainty from one
/// whose relative link frames M_{i−1,i} and gravity are randomly scaled by up to ±FRACTION
/// (seeded by --seed), as in the dissertation. Without --to or --path it runs the dissertation's
/// closed-loop case (assets/paths/thesis_line.toml, built in): the straight line from the home
/// pose M_s7 to T(t_f) of Eq. 3.17. The home posture is singular, so the exact minimum-norm
/// accelerations are unbounded at t = 0; the plan's references are then those of a cubic spline
/// through its positions (the JSON's "plan" → "rates" says so), or with --derivatives bezier the
/// dissertation's Bézier fit.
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
/// JSON: {"controller", "robot", "reference", "derivatives", "uncertainty", "seed",
/// "uncertainty_model" (per-link or chained; null without uncertainty), "integral_start"
/// (settled or zero; null for none), "friction", "substeps", "control_period_s" and
/// "control_steps" (the controller's period as run and its updates per sample; null for none), "gains", "samples", "duration_s", "max_joint_error_deg", "max_joint_error_at"
/// {sample, t, joint}, "max_position_error_m", "max_position_error_at" {sample, t}, "max_torque"
/// [n] (N·m, applied: clipped with --saturate), "max_torque_ratio" (of the effort limits),
/// "saturate", "max_commanded_torque" [n] (before clipping), "saturated_samples",
/// "saturated_joints" [1-based], "reference_first_limit_violation" (as `poe plan --json`'s
/// "first_limit_violation", for the reference plan), "final_joints" [n], "plan" (the
/// reference plan's metrics, as `poe plan --json`, or null), "bezier_maape",
/// "simulation_time_s"}.
///
/// JSON also has "obstacles" (the file, or null) and "outputs" {"mcap", "mcap_bytes",
/// "mcap_messages", "csv", "report", "report_bytes", "html", "html_bytes"} (null where not written).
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

    /// How --uncertainty composes the perturbed relative frames M_(i-1,i): per-link (each CG
    /// frame from its parent's true CG frame, the error stays in that link) or chained (composed
    /// down the chain as Modern Robotics' Mlist, so the errors accumulate towards the tool: on
    /// the Sawyer the wrist's CG then moves as far as it is from joint 7's axis). Needs
    /// --uncertainty.
    #[arg(long, value_enum, value_name = "RULE", default_value = "per-link")]
    pub uncertainty_model: UncertaintyRule,

    /// Where the PID's integral term starts (ctc only): settled (where a controller that has held
    /// the start posture has integrated to, so a model error does not act as a step at t = 0;
    /// zero with an exact model) or zero (the controller switched on at t = 0).
    #[arg(long, value_enum, value_name = "START", default_value = "settled")]
    pub integral_start: Integral,

    /// Viscous friction coefficient η ≥ 0 of the plant at every joint (τ_fr = −η θ̇), in
    /// N·m·s/rad [default: 0 for ctc, 0.05 for none (§3.1.2)].
    #[arg(long, value_name = "ETA", value_parser = parse_non_negative, allow_hyphen_values = true)]
    pub friction: Option<f64>,

    /// RK4 steps per control period.
    #[arg(long, value_name = "K", default_value_t = 2, value_parser = RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub substeps: usize,

    /// With --controller ctc: the controller's period [s] [default: 0.001, the Sawyer's 1 kHz
    /// joint control]. It runs ⌈dt / PERIOD⌉ times per sample period dt of the plan, following the
    /// quintic Hermite curve through the samples' θ, θ̇, θ̈ between them; 0 runs it once per sample
    /// with the torque held over the whole sample (the thesis's and Modern Robotics'
    /// SimulateControl).
    #[arg(long, value_name = "PERIOD", value_parser = parse_non_negative)]
    pub control_period: Option<f64>,

    /// Obstacle file (TOML) to draw in the MCAP file; the simulation ignores obstacles.
    #[arg(long, value_name = "FILE")]
    pub obstacles: Option<PathBuf>,

    /// Saturated actuators (ctc only): the commanded torque is clipped per joint to ± its effort
    /// limit at every sample before the plant integrates it, as a real arm's drives would (joints
    /// without an effort limit are not clipped). The errors, "max_torque" and the outputs are
    /// then those of the clipped torque; "saturated_samples" and "saturated_joints" say where.
    #[arg(long)]
    pub saturate: bool,

    /// Refuse a reference plan that leaves the robot's limits (position, velocity or effort, as
    /// `poe plan --strict-limits`): exit code 1 naming the first violation, nothing simulated and
    /// no output file written.
    #[arg(long)]
    pub strict_limits: bool,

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

pub fn dispatch(ctx: &Context, cmd: &SimulateCommand) -> Result<Report> {
    cmd.output.check(&[
        ("--path", cmd.task.path.as_deref()),
        ("--obstacles", cmd.obstacles.as_deref()),
        ("--urdf", cmd.robot.urdf.as_deref()),
    ])?;
    let robot = cmd.robot.load_for_dynamics()?;
    let scene = load_obstacles(cmd.obstacles.as_deref())?;
    let rates = cmd.task.rates()?;
    let given = cmd.task.load(&robot)?;
    let reference = match (cmd.controller, given) {
        (_, Some(task)) => (SimReference::Task { task: task.task.clone() }, Some(task)),
        (Controller::Ctc, None) if cmd.task.has_timing_flags() => bail!(
            "--duration, --dt and --start-joints need --to: the built-in thesis case that --controller ctc \
             runs without a task has its own (see assets/paths/thesis_line.toml)"
        ),
        (Controller::Ctc, None) => {
            let task = thesis_task(&robot)?;
            (SimReference::Task { task: task.task.clone() }, Some(task))
        }
        (Controller::None, None) => {
            let hold = SimReference::Hold { start_joints: cmd.task.start_joints(&robot)?, times: cmd.task.times()? };
            (hold, None)
        }
    };
    let (reference, task) = reference;
    let mut request = SimRequest::new(cmd.controller.to_library(), reference);
    request.rates = rates;
    request.limits = cmd.task.limits();
    request.uncertainty = cmd.uncertainty.unwrap_or(0.0);
    request.seed = cmd.seed;
    request.uncertainty_model = cmd.uncertainty_model.to_library();
    request.integral_start = cmd.integral_start.to_library();
    request.friction = cmd.friction;
    request.substeps = cmd.substeps;
    request.control_period =
        planner::control_period_choice(request.controller, cmd.control_period).map_err(|e| flag_error(&e))?;
    request.saturate = cmd.saturate;
    request.strict_limits = cmd.strict_limits;
    let label = match cmd.controller {
        Controller::Ctc => "planning the reference (nr) and simulating (computed torque)",
        Controller::None => "simulating (zero torque)",
    };
    let out = progress::run(ctx, label, || planner::simulate(&robot, &request)).map_err(|e| match e {
        SimError::Request(r) => flag_error(&r),
        SimError::Reference(e) if e.is_input() => anyhow!("{e}"),
        SimError::LimitsExceeded { violation, .. } => super::plan_view::strict_failed(
            ctx.json,
            "reference plan",
            &violation,
            robot.notes_for(ctx.json),
            cmd.output.to_stdout(),
        ),
        SimError::Diverged(_) => {
            Failed::new(format!("{e} (the integration blew up; try a smaller --dt or more --substeps)")).into()
        }
        e => Failed::new(e.to_string()).into(),
    })?;
    let mut notes = robot.notes_for(ctx.json);
    if let (Controller::Ctc, Some(p)) = (cmd.controller, &out.metrics.plan)
        && !p.within_limits
    {
        notes.push(format!(
            "the reference is outside the robot's limits (peak speed {:.0} %, peak torque {:.0} % of the limits); \
             the rates are the derivatives of the planned positions (\"rates\" in the JSON), so the task itself \
             is too fast or too heavy for the arm: a longer --duration lowers both",
            p.peak_speed_ratio * 100.0,
            p.peak_torque_ratio * 100.0
        ));
    }
    let mut warnings = Vec::new();
    if let Some(file) = &cmd.obstacles {
        warnings.push(format!(
            "the simulation ignores obstacles: the obstacles of {} are drawn in the MCAP file only",
            file.display()
        ));
    }
    let mut meta = McapMeta::for_robot(&robot, LIBRARY);
    meta.seed = (cmd.controller == Controller::Ctc && request.uncertainty > 0.0).then_some(cmd.seed);
    meta.options = Value::Object(options(cmd));
    meta.request = serde_json::to_value(&request).unwrap_or(Value::Null);
    meta.extra_metrics = out.metrics.to_json();
    let title = format!(
        "poe simulate: {}, controller {}, {} samples over {} s",
        robot.name,
        cmd.controller.as_str(),
        out.plan.metrics.samples,
        short(out.plan.metrics.duration_s)
    );
    let artifacts = Artifacts { robot: &robot, plan: &out.plan, scene: scene.as_ref(), meta, clearance: None, title };
    let written = cmd.output.write(ctx, &artifacts)?;
    let json = || {
        let mut v = out.metrics.to_json();
        v.insert("obstacles".into(), path_value(&cmd.obstacles).unwrap_or(Value::Null));
        v.insert("outputs".into(), written.json.clone());
        Value::Object(v)
    };
    Ok(Report::new(ctx.json, || text(&robot, cmd, task.as_ref(), &out, &written), json, notes)
        .with_warnings(warnings)
        .stdout_taken(cmd.output.to_stdout()))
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
    if let Some(p) = cmd.control_period {
        o.insert("control_period".into(), p.into());
    }
    if cmd.uncertainty_model != UncertaintyRule::PerLink {
        o.insert("uncertainty_model".into(), "chained".into());
    }
    if cmd.integral_start != Integral::Settled {
        o.insert("integral_start".into(), "zero".into());
    }
    if cmd.saturate {
        o.insert("saturate".into(), true.into());
    }
    if cmd.strict_limits {
        o.insert("strict_limits".into(), true.into());
    }
    put(&mut o, "obstacles", path_value(&cmd.obstacles));
    cmd.task.options(&mut o);
    cmd.robot.options(&mut o);
    o
}

fn text(robot: &Robot, cmd: &SimulateCommand, task: Option<&LoadedTask>, out: &Simulated, written: &Written) -> String {
    let states = &out.simulation.states;
    let m = &out.metrics;
    let unit = if robot.all_revolute() { "rad" } else { "rad or m" };
    let mut o = String::new();
    let _ = writeln!(o, "Robot: {}", robot.describe());
    match (task, &m.plan) {
        (Some(task), Some(p)) => {
            let _ = writeln!(o, "Task: {}", task.describe());
            let _ = writeln!(
                o,
                "Reference: NR plan (max position error {} mm, computed in {:.1} ms); joint rates: {}",
                mm(p.max_position_error_m),
                p.compute_time_s * 1e3,
                describe_rates(cmd.task.rates().unwrap_or_default(), p.rates.as_ref())
            );
            if let Some(v) = &m.reference_first_limit_violation {
                let _ = writeln!(o, "{}", super::plan_view::not_executable_reference(v));
            }
        }
        _ => {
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
            if let (Some(period), Some(steps)) = (m.control_period_s, m.control_steps) {
                let rate = if steps == 1 {
                    "once per sample, the torque held over it (the thesis's sample-and-hold)".to_string()
                } else {
                    format!("{steps} updates per sample along the quintic Hermite reference between samples")
                };
                let _ = writeln!(o, "Control period: {} ms ({rate})", short(period * 1e3));
            }
            if m.uncertainty > 0.0 {
                let _ = writeln!(
                    o,
                    "Controller model: relative link frames M_(i-1,i) and gravity scaled by up to ±{} % (seed {}; {})",
                    short(m.uncertainty * 100.0),
                    cmd.seed,
                    match cmd.uncertainty_model {
                        UncertaintyRule::PerLink => "per link: each CG frame from its parent's true one",
                        UncertaintyRule::Chained => "chained: the errors accumulate down the chain",
                    }
                );
            } else {
                let _ = writeln!(o, "Controller model: exact (the plant's)");
            }
            let _ = writeln!(
                o,
                "Integral term: {}",
                match cmd.integral_start {
                    Integral::Settled => "starts settled (as after holding the start posture)",
                    Integral::Zero => "starts at zero (the controller switched on at t = 0)",
                }
            );
        }
        Controller::None => {
            let _ = writeln!(o, "Controller: none (zero torque; the arm moves under gravity, §3.1.2)");
        }
    }
    if cmd.controller == Controller::Ctc {
        let _ = writeln!(o, "{}", describe_saturation(m));
    }
    let gr = poe_core::Environment::default().gravity;
    let _ = writeln!(
        o,
        "Plant: RK4, {} substeps per control period; gravity {} m/s²; viscous friction η = {} N·m·s/rad",
        cmd.substeps,
        tuple(&[gr.x, gr.y, gr.z]),
        short(m.friction)
    );

    let (je, jk, ji) =
        (m.max_joint_error_deg.to_radians(), m.max_joint_error_at.sample, m.max_joint_error_at.joint.unwrap_or(1) - 1);
    let (pe, pk) = (m.max_position_error_m, m.max_position_error_at.sample);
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
    let _ = writeln!(
        o,
        "  {:>2}  {:<w$}  {:>12} {:>10}  {:>12}{}",
        "#",
        "joint",
        "max |τ|",
        "limit",
        "final θ",
        if m.saturate { "  commanded |τ|" } else { "" }
    );
    let last = &m.final_joints;
    for (i, name) in robot.joint_names.iter().enumerate() {
        let lim = robot.model.joints()[i].limits.effort;
        let lim = if lim.is_finite() { short(lim) } else { "none".to_string() };
        let commanded = if m.saturate { format!("  {:>14.3}", m.max_commanded_torque[i]) } else { String::new() };
        let _ = writeln!(
            o,
            "  {:>2}  {name:<w$}  {:>12} {lim:>10}  {:>12}{commanded}",
            i + 1,
            format!("{:.3}", m.max_torque[i]),
            format!("{:.4}", last[i])
        );
    }
    let units = if robot.all_revolute() { "(N·m; rad)" } else { "(N·m or N; rad or m)" };
    let _ = writeln!(o, "  {units}");
    let _ = writeln!(o, "\nSimulation time: {:.1} ms", m.simulation_time_s * 1e3);
    for line in &written.lines {
        let _ = writeln!(o, "{line}");
    }
    o
}

/// The actuator line of the text output: ideal, or saturated and where the torque was clipped.
fn describe_saturation(m: &planner::SimMetrics) -> String {
    if !m.saturate {
        return "Actuators: ideal (any torque is applied; --saturate clips it to the effort limits)".to_string();
    }
    if m.saturated_samples == 0 {
        return "Actuators: saturated at the effort limits (--saturate); the torque was never clipped".to_string();
    }
    let joints: Vec<String> = m.saturated_joints.iter().map(usize::to_string).collect();
    format!(
        "Actuators: saturated at the effort limits (--saturate): TORQUE CLIPPED at {} of {} samples (joints {}); \
         max |τ| below is the applied, clipped torque",
        m.saturated_samples,
        m.samples,
        joints.join(", ")
    )
}
