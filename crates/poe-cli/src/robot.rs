//! Robot selection, shared by every command: the built-in Sawyer or a chain from a URDF file.

use anyhow::{Result, anyhow};
use clap::{Args, ValueEnum};
use poe_core::JointKind;
use poe_io::urdf::UrdfError;
use serde_json::{Map, Value};
use std::path::PathBuf;

/// Built-in robot models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BuiltIn {
    /// The 7-DoF Rethink Sawyer of the dissertation (tool frame = link-7 CG frame).
    Sawyer,
}

/// Flags that choose the robot; flattened into every subcommand.
#[derive(Args, Clone, Debug)]
#[command(next_help_heading = "Robot")]
pub struct RobotArgs {
    /// Built-in robot model to use.
    #[arg(long, value_enum, default_value_t = BuiltIn::Sawyer, conflicts_with = "urdf")]
    pub robot: BuiltIn,

    /// Load the serial chain from this URDF file instead. Revolute, continuous and prismatic
    /// joints become PoE joints; fixed joints are folded into their links.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,

    /// URDF link that is the space frame {s} [default: the URDF's root link].
    #[arg(long, value_name = "LINK", requires = "urdf")]
    pub base: Option<String>,

    /// URDF link that is the tool frame {b} [default: the end of the longest chain].
    #[arg(long, value_name = "LINK", requires = "urdf")]
    pub tip: Option<String>,
}

/// The one robot type of the library (model, names, origin, collision geometry).
pub use poe_ik::Robot;

impl RobotArgs {
    /// The robot flags as given, for the options recorded in an MCAP file.
    pub fn options(&self, options: &mut Map<String, Value>) {
        match &self.urdf {
            None => {
                let name = match self.robot {
                    BuiltIn::Sawyer => "sawyer",
                };
                options.insert("robot".into(), name.into());
            }
            Some(path) => {
                options.insert("urdf".into(), path.display().to_string().into());
                if let Some(base) = &self.base {
                    options.insert("base".into(), base.clone().into());
                }
                if let Some(tip) = &self.tip {
                    options.insert("tip".into(), tip.clone().into());
                }
            }
        }
    }

    /// Builds or loads the selected robot.
    ///
    /// # Errors
    /// An unreadable or invalid URDF file, or a `--base` / `--tip` link it does not have; the
    /// message names the flag or file.
    pub fn load(&self) -> Result<Robot> {
        let Some(path) = &self.urdf else {
            return Ok(match self.robot {
                BuiltIn::Sawyer => Robot::sawyer(),
            });
        };
        poe_io::robot::load_urdf_file(path, self.base.as_deref(), self.tip.as_deref()).map_err(|e| {
            let flag = match &e {
                UrdfError::UnknownLink { link, .. } if self.tip.as_deref() == Some(link.as_str()) => "--tip: ",
                UrdfError::UnknownLink { link, .. } if self.base.as_deref() == Some(link.as_str()) => "--base: ",
                UrdfError::Io { .. } => "",
                _ => return anyhow!("--urdf {}: {e}", path.display()),
            };
            anyhow!("{flag}{e}")
        })
    }
}

/// What the terminal shows of a robot beyond the library's fields.
pub trait RobotUx {
    /// Units of joint i's position, velocity and effort.
    fn joint_units(&self, i: usize) -> JointUnits;
    /// Notes to print on stderr: only in text mode, JSON output carries them itself if at all.
    fn notes_for(&self, json: bool) -> Vec<String>;
}

impl RobotUx for Robot {
    fn joint_units(&self, i: usize) -> JointUnits {
        match self.model.joints()[i].kind {
            JointKind::Revolute => JointUnits { position: "rad", velocity: "rad/s", effort: "N·m" },
            JointKind::Prismatic => JointUnits { position: "m", velocity: "m/s", effort: "N" },
        }
    }

    fn notes_for(&self, json: bool) -> Vec<String> {
        if json { Vec::new() } else { self.notes.clone() }
    }
}

/// Units of one joint's quantities.
#[derive(Clone, Copy, Debug)]
pub struct JointUnits {
    pub position: &'static str,
    pub velocity: &'static str,
    pub effort: &'static str,
}
