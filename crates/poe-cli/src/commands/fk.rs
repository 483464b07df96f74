//! `poe fk`: forward kinematics by the product of exponentials.

use crate::args::{Frame, Values, expect_len, parse_list};
use crate::cli::Context;
use crate::commands::core_error;
use crate::output::{Report, json_pose, pose_text, tuple};
use crate::robot::{Robot, RobotArgs, RobotUx};
use anyhow::Result;
use clap::Args;
use poe_core::{Data, Pose};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// Forward kinematics: the tool pose T_sb(θ), a 4×4 homogeneous matrix in {s}
///
/// --frame space evaluates the space form T = e^{[S_1]θ_1} ⋯ e^{[S_n]θ_n} M (Eq. 1.7); --frame
/// body the body form T = M e^{[B_1]θ_1} ⋯ e^{[B_n]θ_n} (Eq. 1.8). Both give the same pose by
/// different algorithms. --all-frames adds the pose in {s} of every named frame (link CG frames,
/// virtual points, URDF link frames; see `poe model`).
///
/// JSON: {"T": 4×4 rows} plus, with --all-frames, "frames": [{"name", "link", "T"}, ...], and
/// for a model with mimic joints "all_joints": {"name": [...], "position": [...]}, every joint's
/// position (θ = multiplier·θ_master + offset for a mimic joint; the wheel's
/// Robot.expand_positions).
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  poe fk --joints 0,0,0,0,0,0,0\n  poe fk --joints -0.1,0.2,0,0.5,0,0,0 --frame body --json\n  \
poe fk --joints \"0.1, 0, -0.2, 0, 0, 0, 0\" --all-frames"
)]
pub struct FkCommand {
    /// Joint positions θ_1..θ_n, comma-separated, in rad (m for prismatic joints), e.g.
    /// 0.1,0,-0.2,0,0,0,0.
    #[arg(long, value_name = "q1,..,qn", value_parser = parse_list, allow_hyphen_values = true)]
    pub joints: Values,

    /// Which PoE product computes the tool pose: space (Eq. 1.7) or body (Eq. 1.8). The result
    /// is the same pose in {s} either way.
    #[arg(long, value_enum, default_value_t = Frame::Space)]
    pub frame: Frame,

    /// Also print the pose in {s} of every named frame of the model.
    #[arg(long)]
    pub all_frames: bool,

    #[command(flatten)]
    pub robot: RobotArgs,
}

/// The pose of one named frame.
struct NamedPose {
    name: String,
    link: usize,
    t: Pose,
}

pub fn dispatch(ctx: &Context, cmd: &FkCommand) -> Result<Report> {
    let robot = cmd.robot.load()?;
    let q = &cmd.joints.0;
    expect_len("--joints", q, robot.dof(), &robot.name)?;
    let model = &robot.model;
    let mut data = Data::new(model);
    let t = match cmd.frame {
        Frame::Space => model.fk_space(&mut data, q),
        Frame::Body => model.fk_body(q),
    }
    .map_err(|e| core_error("--joints", e))?;
    let frames = if cmd.all_frames {
        model.fk_all(&mut data, q).map_err(|e| core_error("--joints", e))?;
        model
            .frames()
            .iter()
            .zip(data.frame_poses())
            .map(|(f, t)| NamedPose { name: f.name.as_str().to_string(), link: f.link, t: *t })
            .collect()
    } else {
        Vec::new()
    };
    let mut all = vec![0.0; model.joint_count()];
    model.expand_positions(q, &mut all).map_err(|e| core_error("--joints", e))?;
    Ok(Report::new(
        ctx.json,
        || text(&robot, cmd, &t, &frames, &all),
        || json(&robot, cmd, &t, &frames, &all),
        robot.notes_for(ctx.json),
    ))
}

fn json(robot: &Robot, cmd: &FkCommand, t: &Pose, frames: &[NamedPose], all: &[f64]) -> Value {
    let mut v = json!({ "T": json_pose(t) });
    if all.len() > robot.dof() {
        v["all_joints"] = json!({ "name": robot.all_joint_names(), "position": all });
    }
    if cmd.all_frames {
        v["frames"] =
            frames.iter().map(|f| json!({"name": f.name, "link": f.link, "T": json_pose(&f.t)})).collect::<Value>();
    }
    v
}

fn text(robot: &Robot, cmd: &FkCommand, t: &Pose, frames: &[NamedPose], all: &[f64]) -> String {
    let model = &robot.model;
    let unit = if robot.all_revolute() { "rad" } else { "rad or m" };
    let (form, eq) = match cmd.frame {
        Frame::Space => ("space", "Eq. 1.7"),
        Frame::Body => ("body", "Eq. 1.8"),
    };
    let mut out = String::new();
    let _ = writeln!(out, "Robot: {}", robot.describe());
    let _ = writeln!(out, "θ = {} {unit}", tuple(&cmd.joints.0));
    let _ = writeln!(
        out,
        "\nTool pose T_sb (frame \"{}\" in {{s}}; {form}-form PoE, {eq}; position in m):",
        model.tool_name()
    );
    out.push_str(&pose_text(t, "  "));
    let p = t.translation;
    let _ = writeln!(out, "  position: {} m", tuple(&[p.x, p.y, p.z]));
    let mimics = robot.mimic_joints();
    if !mimics.is_empty() {
        let _ = writeln!(out, "\nMimic joints (θ = multiplier·θ_master + offset; not degrees of freedom):");
        let names = robot.all_joint_names();
        for (name, master, a, b) in &mimics {
            let value = names.iter().position(|n| n == name).map_or(f64::NAN, |i| all[i]);
            let _ = writeln!(out, "  {name} = {a}·{master} + {b} = {value}");
        }
    }
    if cmd.all_frames {
        let _ = writeln!(out, "\nFrame poses T_sj in {{s}} ({} frames; position in m):", frames.len());
        for f in frames {
            let on = if f.link == 0 { "the base".to_string() } else { format!("link {}", f.link) };
            let _ = writeln!(out, "  {} (on {on}):", f.name);
            out.push_str(&pose_text(&f.t, "    "));
        }
    }
    out
}
