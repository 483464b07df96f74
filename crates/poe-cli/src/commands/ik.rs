//! `poe ik`: inverse kinematics by damped Newton–Raphson.

use crate::args::{PoseSpec, Values, expect_len, parse_list, parse_pose, parse_pose_matrix};
use crate::cli::Context;
use crate::output::{Failed, Report, json_num, json_pose, json_vec, pose_text, sci, tuple};
use crate::robot::{Robot, RobotArgs, RobotUx};
use anyhow::{Result, anyhow};
use clap::Args;
use nalgebra::Vector3;
use poe_core::so3::rpy_to_rotation;
use poe_core::{Data, Pose};
use poe_ik::ik::{IkError, IkOptions, IkSolution, IkTask, ik};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// Inverse kinematics: joint positions θ with T_sb(θ) = T_sd, by Newton–Raphson (Eq. 3.18–3.19)
///
/// The target tool pose T_sd (in {s}) is --pose x,y,z[,roll,pitch,yaw] or --pose-matrix (16
/// numbers). Without roll,pitch,yaw the target orientation is the tool orientation at
/// --seed-joints (so `--pose x,y,z` moves the tool to x,y,z keeping the seed's orientation),
/// unless --position-only, which leaves the orientation free.
///
/// The solver is damped least squares with joint limits respected, starting from the seed, with
/// up to 20 random restarts within the limits. Converged means position error ≤ 1e-6 m and
/// rotation error ≤ 1e-6 rad. A target that is not reached (out of reach, or not found) is
/// reported on stderr with the residual of the best iterate, and the command exits with code 1
/// (with --json, the best iterate is still printed, with "converged": false).
///
/// JSON: {"joints": [n], "converged", "iterations", "attempts", "error_omega" (rad), "error_v"
/// (m), "position_only", "T" (the tool pose reached, 4×4)}.
#[derive(Args, Debug)]
#[command(
    group = clap::ArgGroup::new("target").required(true).args(["pose", "pose_matrix"]),
    after_help = "Examples:\n  poe ik --pose 0.6,0.3,0.5\n  poe ik --pose 0.7,0.2,0.6,3.1416,0,0 --json\n  \
poe ik --pose 0.5,-0.2,0.4 --position-only\n  \
poe ik --pose-matrix -0.8192,0,0.5736,0.6001,0,-1,0,0.1517,0.5736,0,0.8192,1.0584,0,0,0,1"
)]
pub struct IkCommand {
    /// Target tool position x,y,z in {s} [m], optionally followed by the target orientation as
    /// roll,pitch,yaw [rad] (R = Rz(yaw)·Ry(pitch)·Rx(roll), fixed axes, as URDF). Without them
    /// the target orientation is the tool's at --seed-joints.
    #[arg(long, value_name = "x,y,z[,roll,pitch,yaw]", value_parser = parse_pose, allow_hyphen_values = true)]
    pub pose: Option<PoseSpec>,

    /// Target tool pose T_sd as a 4×4 homogeneous matrix, 16 numbers row by row (r11,r12,r13,x,
    /// r21,..,0,0,0,1; position in m). Must be a rigid transform to 1e-3 (e.g. a rotation typed
    /// with 4 decimals); the rotation is orthonormalised.
    #[arg(long, value_name = "r11,..,r44", value_parser = parse_pose_matrix, allow_hyphen_values = true)]
    pub pose_matrix: Option<Pose>,

    /// Initial guess θ⁰, comma-separated, in rad (m for prismatic joints) [default: all zeros].
    #[arg(long, value_name = "q1,..,qn", value_parser = parse_list, allow_hyphen_values = true)]
    pub seed_joints: Option<Values>,

    /// Match the tool position only; the orientation is free (and reported, not checked).
    #[arg(long)]
    pub position_only: bool,

    #[command(flatten)]
    pub robot: RobotArgs,
}

pub fn dispatch(ctx: &Context, cmd: &IkCommand) -> Result<Report> {
    let robot = cmd.robot.load()?;
    let model = &robot.model;
    let seed = match &cmd.seed_joints {
        Some(Values(q)) => {
            expect_len("--seed-joints", q, robot.dof(), &robot.name)?;
            q.clone()
        }
        None => vec![0.0; robot.dof()],
    };
    let mut data = Data::new(model);
    let at_seed = model.fk_space(&mut data, &seed).map_err(|e| anyhow!("--seed-joints: {e}"))?;
    let (target, orientation) = match (&cmd.pose, &cmd.pose_matrix) {
        (Some(PoseSpec { position, rpy: Some([r, p, y]) }), _) => {
            (Pose::new(rpy_to_rotation(*r, *p, *y), Vector3::from(*position)), Orientation::Given)
        }
        (Some(PoseSpec { position, rpy: None }), _) => {
            (Pose::new(at_seed.rotation, Vector3::from(*position)), Orientation::FromSeed)
        }
        (None, Some(t)) => (*t, Orientation::Given),
        (None, None) => unreachable!("clap requires --pose or --pose-matrix"),
    };
    let orientation = if cmd.position_only { Orientation::Free } else { orientation };
    let opts =
        IkOptions { task: if cmd.position_only { IkTask::PositionOnly } else { IkTask::Full }, ..IkOptions::default() };
    let (solution, failure) = match ik(model, &mut data, &target, &seed, &opts) {
        Ok(s) => (s, None),
        Err(IkError::NotConverged { best }) => {
            let message = IkError::NotConverged { best: best.clone() }.to_string();
            (best, Some(message))
        }
        Err(e @ (IkError::Input(_) | IkError::InvalidTarget | IkError::InvalidOptions(_))) => return Err(e.into()),
    };
    let reached = model.fk_space(&mut data, &solution.joints).map_err(|e| anyhow!("ik: {e}"))?;
    let out = Outcome { target, orientation, solution, reached, position_only: cmd.position_only };
    let report = Report::new(ctx.json, || text(&robot, &seed, &out), || json(&out), robot.notes_for(ctx.json));
    match failure {
        None => Ok(report),
        Some(message) => {
            let stdout = if ctx.json { report.stdout } else { String::new() };
            Err(Failed {
                message: format!("{message} (target position {})", position(&target)),
                report: Report { stdout, notes: report.notes, warnings: report.warnings, stdout_taken: false },
            }
            .into())
        }
    }
}

/// Where the target orientation came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Orientation {
    /// --pose with roll,pitch,yaw, or --pose-matrix.
    Given,
    /// The tool orientation at the seed joints.
    FromSeed,
    /// --position-only.
    Free,
}

struct Outcome {
    target: Pose,
    orientation: Orientation,
    solution: IkSolution,
    reached: Pose,
    position_only: bool,
}

fn position(t: &Pose) -> String {
    let p = t.translation;
    format!("{} m", tuple(&[p.x, p.y, p.z]))
}

fn json(out: &Outcome) -> Value {
    let s = &out.solution;
    json!({
        "joints": json_vec(s.joints.iter().copied()),
        "converged": s.converged,
        "iterations": s.iterations,
        "attempts": s.attempts,
        "error_omega": json_num(s.error_omega),
        "error_v": json_num(s.error_v),
        "position_only": out.position_only,
        "T": json_pose(&out.reached),
    })
}

fn text(robot: &Robot, seed: &[f64], out: &Outcome) -> String {
    let s = &out.solution;
    let unit = if robot.all_revolute() { "rad" } else { "rad or m" };
    let mut o = String::new();
    let _ = writeln!(o, "Robot: {}", robot.describe());
    let _ = writeln!(o, "Seed θ⁰ = {} {unit}", tuple(seed));
    let what = match out.orientation {
        Orientation::Given => "Target pose T_sd in {s} (position in m):",
        Orientation::FromSeed => "Target pose T_sd in {s} (position in m; orientation: the tool's at the seed):",
        Orientation::Free => "Target position in {s} (orientation free: --position-only):",
    };
    let _ = writeln!(o, "\n{what}");
    if out.orientation == Orientation::Free {
        let _ = writeln!(o, "  position: {}", position(&out.target));
    } else {
        o.push_str(&pose_text(&out.target, "  "));
    }
    let status = if s.converged { "converged" } else { "NOT converged" };
    let _ = writeln!(
        o,
        "\nSolution ({status} after {} iterations, {} attempt{}):",
        s.iterations,
        s.attempts,
        if s.attempts == 1 { "" } else { "s" }
    );
    let _ = writeln!(o, "  θ = {} {unit}", tuple(&s.joints));
    let check = if out.position_only { " (not checked)" } else { "" };
    let _ = writeln!(o, "  position error ‖p − p_d‖ = {} m", sci(s.error_v));
    let _ = writeln!(o, "  rotation error angle(RᵀR_d) = {} rad{check}", sci(s.error_omega));
    let _ = writeln!(o, "\nTool pose reached T_sb(θ) (in {{s}}; position in m):");
    o.push_str(&pose_text(&out.reached, "  "));
    o
}
