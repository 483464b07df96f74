//! Robot selection, shared by every command: the built-in Sawyer or a chain from a URDF file.

use anyhow::{Result, anyhow};
use clap::{Args, ValueEnum};
use poe_core::{JointKind, Model, robots};
use poe_io::urdf::{self, UrdfError};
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

/// A loaded robot: the model plus the names and notes the commands print.
#[derive(Clone, Debug)]
pub struct Robot {
    pub model: Model,
    /// Robot name, e.g. "sawyer".
    pub name: String,
    /// Where it came from: "built-in" or the URDF path.
    pub source: String,
    /// Base and tip links of a URDF chain (`None` for built-in robots).
    pub base: Option<String>,
    pub tip: Option<String>,
    /// One name per joint, in chain order.
    pub joint_names: Vec<String>,
    /// What the URDF loader decided that the user may want to know.
    pub notes: Vec<String>,
}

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
                BuiltIn::Sawyer => Robot::built_in("sawyer", robots::sawyer()),
            });
        };
        let loaded = load_urdf(path, self.base.as_deref(), self.tip.as_deref())?.map_err(|e| {
            let flag = match &e {
                UrdfError::UnknownLink { link, .. } if self.tip.as_deref() == Some(link.as_str()) => "--tip: ",
                UrdfError::UnknownLink { link, .. } if self.base.as_deref() == Some(link.as_str()) => "--base: ",
                UrdfError::Io { .. } => "",
                _ => return anyhow!("--urdf {}: {e}", path.display()),
            };
            anyhow!("{flag}{e}")
        })?;
        let name = if loaded.robot_name.is_empty() { path.display().to_string() } else { loaded.robot_name };
        Ok(Robot {
            model: loaded.model,
            name,
            source: path.display().to_string(),
            base: Some(loaded.base),
            tip: Some(loaded.tip),
            joint_names: loaded.joint_names,
            notes: loaded.notes,
        })
    }
}

/// `urdf::load_file`, with a panic inside the XML parser turned into a bad-input error.
///
/// urdf-rs 0.10 (through RustyXML 0.3) panics on some malformed XML instead of returning an error:
/// fuzzing found `<i xmlns=" ":=""/>` ("No namespace prefix bound", in urdf-rs's
/// `sort_link_joint`). Until poe-core guards its loader, the CLI catches that panic here (with a
/// silent panic hook, so no backtrace is printed) and reports the file as invalid, exit code 2.
fn load_urdf(
    path: &std::path::Path,
    base: Option<&str>,
    tip: Option<&str>,
) -> Result<Result<urdf::LoadedUrdf, UrdfError>> {
    use std::sync::{Arc, Mutex};
    let message = Arc::new(Mutex::new(String::new()));
    let previous = std::panic::take_hook();
    let sink = Arc::clone(&message);
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let text = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string());
        if let Ok(mut m) = sink.lock() {
            *m = text;
        }
    }));
    let result = std::panic::catch_unwind(|| urdf::load_file(path, base, tip));
    std::panic::set_hook(previous);
    result.map_err(|_| {
        let why = message.lock().map(|m| m.clone()).unwrap_or_default();
        anyhow!("--urdf {}: invalid URDF: the XML parser failed ({why})", path.display())
    })
}

impl Robot {
    fn built_in(name: &str, model: Model) -> Robot {
        let joint_names = model.joints().iter().map(|j| j.name.as_str().to_string()).collect();
        Robot {
            model,
            name: name.to_string(),
            source: "built-in".to_string(),
            base: None,
            tip: None,
            joint_names,
            notes: Vec::new(),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// One line describing the robot, e.g. "sawyer (built-in, 7 joints)".
    pub fn describe(&self) -> String {
        match (&self.base, &self.tip) {
            (Some(b), Some(t)) => format!("{} ({}: {b} → {t}, {} joints)", self.name, self.source, self.dof()),
            _ => format!("{} ({}, {} joints)", self.name, self.source, self.dof()),
        }
    }

    /// Units of joint i's position, velocity, effort and acceleration.
    pub fn joint_units(&self, i: usize) -> JointUnits {
        match self.model.joints()[i].kind {
            JointKind::Revolute => JointUnits { position: "rad", velocity: "rad/s", effort: "N·m" },
            JointKind::Prismatic => JointUnits { position: "m", velocity: "m/s", effort: "N" },
        }
    }

    /// Whether every joint is revolute (so one unit fits the whole vector).
    pub fn all_revolute(&self) -> bool {
        self.model.joints().iter().all(|j| j.kind == JointKind::Revolute)
    }

    /// Notes to print on stderr: only in text mode, JSON output carries them itself if at all.
    pub fn notes_for(&self, json: bool) -> Vec<String> {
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
