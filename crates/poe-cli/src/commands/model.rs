//! `poe model`: everything the PoE formulation knows about the selected robot.

use crate::cli::Context;
use crate::output::{Report, json_matrix, json_num, json_pose, json_vec, matrix_text, num, pose_text, row};
use crate::robot::{Robot, RobotArgs, RobotUx};
use anyhow::Result;
use clap::Args;
use poe_core::JointKind;
use serde_json::{Value, json};
use std::fmt::Write as _;

/// Show the robot model: joints, limits, screw axes, home poses, masses, inertias, frames
///
/// Prints the joints (kind and position, velocity and effort limits), the space screw axes S_i
/// and body screw axes B_i = Ad_{M⁻¹} S_i as (ω, v), the tool home pose M (4×4, in {s} at θ = 0),
/// each link's mass, CG frame home pose and rotational inertia about the CG (in the CG frame's
/// axes), and the names of the frames that `poe fk --all-frames` reports.
///
/// JSON keys: robot, source, base, tip, dof, joints [{name, kind, limits {lower, upper, velocity,
/// effort}}], S (n rows of 6), B (n rows of 6), M (4×4), tool, links [{name, mass, cg_home (4×4),
/// inertia (3×3)}], frames (names), notes. Missing limits are null (unlimited).
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  poe model\n  poe model --json\n  poe model --urdf assets/sawyer.urdf --tip tool")]
pub struct ModelCommand {
    #[command(flatten)]
    pub robot: RobotArgs,
}

pub fn dispatch(ctx: &Context, cmd: &ModelCommand) -> Result<Report> {
    let robot = cmd.robot.load()?;
    Ok(Report::new(ctx.json, || text(&robot), || json(&robot), robot.notes_for(ctx.json)))
}

fn kind_name(kind: JointKind) -> &'static str {
    match kind {
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
    }
}

fn json(robot: &Robot) -> Value {
    let m = &robot.model;
    let n = m.dof();
    let joints: Vec<Value> = m
        .joints()
        .iter()
        .zip(&robot.joint_names)
        .map(|(j, name)| {
            json!({
                "name": name,
                "kind": kind_name(j.kind),
                "limits": {
                    "lower": json_num(j.limits.lower),
                    "upper": json_num(j.limits.upper),
                    "velocity": json_num(j.limits.velocity),
                    "effort": json_num(j.limits.effort),
                },
            })
        })
        .collect();
    let links: Vec<Value> = m
        .links()
        .iter()
        .map(|l| {
            json!({
                "name": l.name.as_str(),
                "mass": json_num(l.mass),
                "cg_home": json_pose(&l.cg_home),
                "inertia": json_matrix(&l.inertia),
            })
        })
        .collect();
    let mut v = json!({
        "robot": robot.name,
        "source": robot.source.describe(),
        "base": robot.base,
        "tip": robot.tip,
        "dof": n,
        "joints": joints,
        "S": (0..n).map(|i| json_vec(m.space_screw(i).iter().copied())).collect::<Vec<_>>(),
        "B": (0..n).map(|i| json_vec(m.body_screw(i).iter().copied())).collect::<Vec<_>>(),
        "M": json_pose(m.tool_home()),
        "tool": m.tool_name(),
        "links": links,
        "frames": m.frames().iter().map(|f| f.name.as_str()).collect::<Vec<_>>(),
        "notes": robot.notes,
        "shapes": serde_json::to_value(poe_io::shapes::shapes(robot)).unwrap_or_default(),
    });
    // A tree or mimic model: every joint, its parent link and its coupling (the wheel's
    // Robot.all_joint_names and Robot.mimic_joints).
    if !m.is_serial() {
        let names = robot.all_joint_names();
        v["all_joints"] = m
            .all_joints()
            .iter()
            .enumerate()
            .map(|(i, j)| {
                json!({
                    "name": names[i],
                    "kind": kind_name(j.kind),
                    "parent_link": m.parent(i),
                    "mimic": j.mimic.map(|c| json!({
                        "master": names[c.master],
                        "multiplier": c.multiplier,
                        "offset": c.offset,
                    })),
                })
            })
            .collect::<Value>();
        v["tool_link"] = json!(m.tool_link());
    }
    v
}

fn limit(x: f64, unit: &str) -> String {
    if x.is_infinite() { "unlimited".to_string() } else { format!("{} {unit}", num(x)) }
}

fn text(robot: &Robot) -> String {
    let m = &robot.model;
    let w = robot.joint_names.iter().map(|s| s.chars().count()).max().unwrap_or(0).max(5);
    let mut out = String::new();
    let _ = writeln!(out, "Robot: {}", robot.describe());
    let _ = writeln!(out, "Conventions: twists (ω, v); SI units; poses in the space frame {{s}} at θ = 0.");

    let _ = writeln!(out, "\nJoints:");
    let _ = writeln!(
        out,
        "  {:>2}  {:<w$}  {:<9}  {:>17}  {:>17}  {:>18}  {:>16}",
        "#", "name", "kind", "lower", "upper", "max velocity", "max effort"
    );
    for (i, (j, name)) in m.joints().iter().zip(&robot.joint_names).enumerate() {
        let u = robot.joint_units(i);
        let _ = writeln!(
            out,
            "  {:>2}  {name:<w$}  {:<9}  {:>17}  {:>17}  {:>18}  {:>16}",
            i + 1,
            kind_name(j.kind),
            limit(j.limits.lower, u.position),
            limit(j.limits.upper, u.position),
            limit(j.limits.velocity, u.velocity),
            limit(j.limits.effort, u.effort),
        );
    }

    let _ = writeln!(out, "\nSpace screw axes S_i = (ω, v) in {{s}} at θ = 0 (ω unitless, v in m; prismatic: (0, v̂)):");
    for (i, name) in robot.joint_names.iter().enumerate() {
        let _ = writeln!(out, "  S{:<2} {name:<w$}  {}", i + 1, row(m.space_screw(i).iter().copied()));
    }
    let _ = writeln!(out, "\nBody screw axes B_i = Ad_{{M⁻¹}} S_i = (ω, v) in the tool frame at θ = 0:");
    for (i, name) in robot.joint_names.iter().enumerate() {
        let _ = writeln!(out, "  B{:<2} {name:<w$}  {}", i + 1, row(m.body_screw(i).iter().copied()));
    }

    let mimics = robot.mimic_joints();
    if !mimics.is_empty() {
        let _ = writeln!(out, "\nMimic joints (θ = multiplier·θ_master + offset; not degrees of freedom):");
        for (name, master, a, b) in &mimics {
            let _ = writeln!(out, "  {name} = {a}·{master} + {b}");
        }
    }

    let _ = writeln!(out, "\nTool home pose M (frame \"{}\" in {{s}} at θ = 0; position in m):", m.tool_name());
    out.push_str(&pose_text(m.tool_home(), "  "));

    let _ = writeln!(out, "\nLinks (link i moves with joint i; total mass {} kg):", num(m.total_mass()));
    for (i, l) in m.links().iter().enumerate() {
        let _ = writeln!(out, "  {:>2}  {}: mass {} kg", i + 1, l.name, num(l.mass));
        let _ = writeln!(out, "      CG frame home pose M_s{} (in {{s}}; position in m):", i + 1);
        out.push_str(&pose_text(&l.cg_home, "        "));
        let _ = writeln!(out, "      inertia about the CG, in the CG frame's axes [kg·m²]:");
        out.push_str(&matrix_text(&l.inertia, "        "));
    }

    let _ = writeln!(out, "\nFrames (poses reported by `poe fk --all-frames`):");
    for (k, f) in m.frames().iter().enumerate() {
        let on = if f.link == 0 { "the base".to_string() } else { format!("link {}", f.link) };
        let _ = writeln!(out, "  {:>2}  {:<24} on {on}", k + 1, f.name.as_str());
    }
    if m.frames().is_empty() {
        let _ = writeln!(out, "  (none)");
    }
    out
}
