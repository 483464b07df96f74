//! `poe dynamics`: inverse dynamics by recursive Newton–Euler, with the terms of Eq. 1.1.

use crate::args::{Values, expect_len, parse_list, parse_non_negative, parse_vec3, parse_wrench};
use crate::cli::Context;
use crate::commands::core_error;
use crate::output::{Report, WIDTH, cell, json_matrix, json_vec, matrix_text, short, tuple};
use crate::robot::{Robot, RobotArgs, RobotUx};
use anyhow::Result;
use clap::Args;
use nalgebra::{DMatrix, Vector3};
use poe_core::{Data, Environment, Wrench};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// Inverse dynamics τ = M(θ)θ̈ + h(θ, θ̇) (Eq. 1.1), with M(θ), the bias h and gravity torques
///
/// Prints the joint torques τ, the mass matrix M(θ) (by the composite-rigid-body algorithm), the
/// bias h(θ, θ̇) = τ at θ̈ = 0 (Coriolis, centripetal, gravity, friction η θ̇ and the tip wrench
/// term J_bᵀF_tip) and the gravity torques g(θ) alone. So τ = M θ̈ + bias. τ comes from
/// recursive Newton–Euler.
///
/// JSON: {"tau": [n], "mass_matrix": n × n, "bias": [n], "gravity": [n]}, SI units.
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  poe dynamics --joints 0,0,0,0,0,0,0\n  \
poe dynamics --joints 0,0.3,0,0,0,0,0 --velocities 0.1,0,0,0,0,0,0 --accelerations 1,0,0,0,0,0,0 --json\n  \
poe dynamics --joints 0,0,0,0,0,0,0 --gravity 0,0,0 --ftip 0,0,0,0,0,10 --friction 0.1")]
pub struct DynamicsCommand {
    /// Joint positions θ_1..θ_n, comma-separated, in rad (m for prismatic joints).
    #[arg(long, value_name = "q1,..,qn", value_parser = parse_list, allow_hyphen_values = true)]
    pub joints: Values,

    /// Joint velocities θ̇, comma-separated, in rad/s (m/s for prismatic joints) [default: 0].
    #[arg(long, value_name = "qd1,..,qdn", value_parser = parse_list, allow_hyphen_values = true)]
    pub velocities: Option<Values>,

    /// Joint accelerations θ̈, comma-separated, in rad/s² (m/s² for prismatic joints)
    /// [default: 0].
    #[arg(long, value_name = "qdd1,..,qddn", value_parser = parse_list, allow_hyphen_values = true)]
    pub accelerations: Option<Values>,

    /// Gravitational acceleration g in {s}, in m/s².
    #[arg(long, value_name = "gx,gy,gz", value_parser = parse_vec3, allow_hyphen_values = true,
          default_value = "0,0,-9.81")]
    pub gravity: [f64; 3],

    /// Wrench F_tip = (m, f) that the tool applies to the environment, in the tool frame: moment
    /// first [N·m], then force [N].
    #[arg(long, value_name = "mx,my,mz,fx,fy,fz", value_parser = parse_wrench, allow_hyphen_values = true,
          default_value = "0,0,0,0,0,0")]
    pub ftip: [f64; 6],

    /// Viscous friction coefficient η ≥ 0 at every joint (τ_fr = η θ̇ is added to τ), in N·m·s/rad.
    #[arg(long, value_name = "ETA", value_parser = parse_non_negative, allow_hyphen_values = true,
          default_value = "0")]
    pub friction: f64,

    #[command(flatten)]
    pub robot: RobotArgs,
}

/// Everything `poe dynamics` computes.
struct Dynamics {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
    bias: Vec<f64>,
    gravity: Vec<f64>,
    mass: DMatrix<f64>,
}

/// `values` if given (checked to have one entry per joint), else zeros.
fn joint_vector(flag: &str, values: Option<&Values>, robot: &Robot) -> Result<Vec<f64>> {
    match values {
        Some(Values(v)) => {
            expect_len(flag, v, robot.dof(), &robot.name)?;
            Ok(v.clone())
        }
        None => Ok(vec![0.0; robot.dof()]),
    }
}

pub fn dispatch(ctx: &Context, cmd: &DynamicsCommand) -> Result<Report> {
    let robot = cmd.robot.load_for_dynamics()?;
    expect_len("--joints", &cmd.joints.0, robot.dof(), &robot.name)?;
    let q = cmd.joints.0.clone();
    let qd = joint_vector("--velocities", cmd.velocities.as_ref(), &robot)?;
    let qdd = joint_vector("--accelerations", cmd.accelerations.as_ref(), &robot)?;
    let env =
        Environment { gravity: Vector3::from(cmd.gravity), f_tip: Wrench::from(cmd.ftip), friction: cmd.friction };
    let model = &robot.model;
    let mut data = Data::new(model);
    let err = |e| core_error("dynamics", e);
    let tau = model.rnea(&mut data, &q, &qd, &qdd, &env).map_err(err)?.to_vec();
    let bias = model.bias(&mut data, &q, &qd, &env).map_err(err)?.to_vec();
    let gravity = model.gravity_torques(&mut data, &q, &env.gravity).map_err(err)?.to_vec();
    let view = model.mass_matrix(&mut data, &q).map_err(err)?;
    let mass = DMatrix::from_fn(view.nrows(), view.ncols(), |r, c| view[(r, c)]);
    let d = Dynamics { q, qd, qdd, tau, bias, gravity, mass };
    Ok(Report::new(ctx.json, || text(&robot, cmd, &d), || json(&d), robot.notes_for(ctx.json)))
}

fn json(d: &Dynamics) -> Value {
    json!({
        "tau": json_vec(d.tau.iter().copied()),
        "mass_matrix": json_matrix(&d.mass),
        "bias": json_vec(d.bias.iter().copied()),
        "gravity": json_vec(d.gravity.iter().copied()),
    })
}

fn text(robot: &Robot, cmd: &DynamicsCommand, d: &Dynamics) -> String {
    let revolute = robot.all_revolute();
    let (pos, vel, acc) = if revolute {
        ("rad", "rad/s", "rad/s²")
    } else {
        ("rad or m by joint kind", "rad/s or m/s", "rad/s² or m/s²")
    };
    let mut out = String::new();
    let _ = writeln!(out, "Robot: {}", robot.describe());
    let _ = writeln!(out, "θ     = {} {pos}", tuple(&d.q));
    let _ = writeln!(out, "θ̇     = {} {vel}", tuple(&d.qd));
    let _ = writeln!(out, "θ̈     = {} {acc}", tuple(&d.qdd));
    let _ = writeln!(out, "g     = {} m/s² (in {{s}})", tuple(&cmd.gravity));
    let _ = writeln!(out, "F_tip = {} (N·m, N; in the tool frame)", tuple(&cmd.ftip));
    let _ = writeln!(out, "η     = {} N·m·s/rad", short(cmd.friction));

    let w = robot.joint_names.iter().map(|s| s.chars().count()).max().unwrap_or(0).max(5);
    if revolute {
        let _ = writeln!(out, "\nJoint torques [N·m]:");
    } else {
        let _ = writeln!(out, "\nJoint torques and forces [N·m for revolute, N for prismatic joints]:");
    }
    let _ = writeln!(out, "  {:>2}  {:<w$}{:>WIDTH$}{:>WIDTH$}{:>WIDTH$}", "#", "joint", "tau", "bias h", "gravity g");
    for (i, name) in robot.joint_names.iter().enumerate() {
        let unit = if revolute { String::new() } else { format!("  {}", robot.joint_units(i).effort) };
        let (tau, bias, gravity) = (cell(d.tau[i]), cell(d.bias[i]), cell(d.gravity[i]));
        let _ = writeln!(out, "  {:>2}  {name:<w$}{tau}{bias}{gravity}{unit}", i + 1);
    }
    let _ = writeln!(out, "  (tau = M θ̈ + bias; bias = tau at θ̈ = 0, incl. gravity, friction and F_tip)");
    let unit = if revolute { "kg·m²" } else { "kg·m², kg·m or kg by joint kinds" };
    let _ = writeln!(out, "\nMass matrix M(θ) [{unit}]:");
    out.push_str(&matrix_text(&d.mass, "  "));
    out
}
