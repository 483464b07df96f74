//! `poe jacobian`: the space or body Jacobian.

use crate::args::{Frame, Values, expect_len, parse_list};
use crate::cli::Context;
use crate::commands::core_error;
use crate::output::{Report, WIDTH, cell, json_matrix, tuple};
use crate::robot::{Robot, RobotArgs, RobotUx};
use anyhow::Result;
use clap::Args;
use nalgebra::DMatrix;
use poe_core::Data;
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The space or body Jacobian J(θ) ∈ ℝ^{6×n}: column i is joint i's screw axis at θ, rows (ω, v)
///
/// --frame space gives J_s (Eq. 1.11), with V_s = J_s θ̇ the spatial twist of the tool in {s};
/// --frame body gives J_b = Ad_{T_sb⁻¹} J_s, with V_b = J_b θ̇ the tool's twist in the tool frame.
/// Rows 1-3 are ω (rad/s per unit joint rate), rows 4-6 are v (m/s per unit joint rate).
///
/// JSON: {"frame": "space"|"body", "J": 6 rows of n numbers}.
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  poe jacobian --joints 0,0,0,0,0,0,0\n  poe jacobian --joints=-0.1,0.2,0,0.5,0,0,0 --frame body --json"
)]
pub struct JacobianCommand {
    /// Joint positions θ_1..θ_n, comma-separated, in rad (m for prismatic joints).
    #[arg(long, value_name = "q1,..,qn", value_parser = parse_list, allow_hyphen_values = true)]
    pub joints: Values,

    /// Space Jacobian J_s (twists in {s}) or body Jacobian J_b (twists in the tool frame).
    #[arg(long, value_enum, default_value_t = Frame::Space)]
    pub frame: Frame,

    #[command(flatten)]
    pub robot: RobotArgs,
}

pub fn dispatch(ctx: &Context, cmd: &JacobianCommand) -> Result<Report> {
    let robot = cmd.robot.load()?;
    let q = &cmd.joints.0;
    expect_len("--joints", q, robot.dof(), &robot.name)?;
    let model = &robot.model;
    let mut data = Data::new(model);
    let view = match cmd.frame {
        Frame::Space => model.jacobian_space(&mut data, q),
        Frame::Body => model.jacobian_body(&mut data, q),
    }
    .map_err(|e| core_error("--joints", e))?;
    let j = DMatrix::from_fn(6, view.ncols(), |r, c| view[(r, c)]);
    Ok(Report::new(
        ctx.json,
        || text(&robot, cmd, &j),
        || json!({"frame": cmd.frame.as_str(), "J": json_matrix(&j)}) as Value,
        robot.notes_for(ctx.json),
    ))
}

fn text(robot: &Robot, cmd: &JacobianCommand, j: &DMatrix<f64>) -> String {
    let unit = if robot.all_revolute() { "rad" } else { "rad or m" };
    let (name, seen) = match cmd.frame {
        Frame::Space => ("Space Jacobian J_s", "twists in {s}"),
        Frame::Body => ("Body Jacobian J_b", "twists in the tool frame"),
    };
    let mut out = String::new();
    let _ = writeln!(out, "Robot: {}", robot.describe());
    let _ = writeln!(out, "θ = {} {unit}", tuple(&cmd.joints.0));
    let _ = writeln!(out, "\n{name} (6 × {}; rows (ω, v), {seen}; column i = joint i):", robot.dof());
    let _ = writeln!(out, "  (per unit joint rate: ω rows in rad/s, v rows in m/s)");
    let header: String = (1..=robot.dof()).map(|i| format!("{:>WIDTH$}", format!("θ{i}"))).collect();
    let _ = writeln!(out, "  {:<8}{header}", "");
    let labels = ["ωx", "ωy", "ωz", "vx", "vy", "vz"];
    for (r, label) in labels.iter().enumerate() {
        let cells: String = (0..j.ncols()).map(|c| cell(j[(r, c)])).collect();
        let _ = writeln!(out, "  {:<8}{cells}", label);
    }
    let names: Vec<String> =
        robot.joint_names.iter().enumerate().map(|(i, name)| format!("θ{} = {name}", i + 1)).collect();
    let _ = writeln!(out, "  ({})", names.join(", "));
    out
}
