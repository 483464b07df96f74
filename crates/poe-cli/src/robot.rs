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

    /// Load the serial chain from this URDF file instead (`-`: read it from stdin, e.g.
    /// `xacro robot.urdf.xacro | poe fk --urdf - …`). Revolute, continuous and prismatic joints
    /// become PoE joints; fixed joints are folded into their links; movable joints off the chain
    /// are locked (see --lock) and their links' mass merged onto the chain.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,

    /// URDF link that is the space frame {s} [default: the URDF's root link].
    #[arg(long, value_name = "LINK", requires = "urdf")]
    pub base: Option<String>,

    /// URDF link that is the tool frame {b} [default: the end of the longest chain].
    #[arg(long, value_name = "LINK", requires = "urdf")]
    pub tip: Option<String>,

    /// Lock the URDF joint JOINT (off the chain) at VALUE [rad or m] instead of 0; repeatable,
    /// or a comma list: --lock finger_1=0.02,head_pan=0.3. The locked subtree's mass is merged
    /// onto the chain link it hangs from; the notes say how much.
    #[arg(long, value_name = "JOINT=VALUE", requires = "urdf", value_delimiter = ',', value_parser = parse_lock)]
    pub lock: Vec<(String, f64)>,

    /// Where `package://PKG/...` mesh URIs of the URDF are looked for (repeatable): DIR is the
    /// package PKG itself (by name or package.xml) or contains PKG/. Then ROS_PACKAGE_PATH, then
    /// the URDF's directory tree. Meshes become convex hulls; one that is not found or not
    /// readable becomes a capsule, with a note naming the file.
    #[arg(long = "package-path", value_name = "DIR", requires = "urdf")]
    pub package_path: Vec<std::path::PathBuf>,
    /// SRDF file whose <disable_collisions link1= link2=> pairs are the link pairs never checked
    /// for self-collision (e.g. example-robot-data's srdf/ files) [default: adjacent links plus
    /// the pairs in contact at θ = 0 clamped into the limits]. Pairs naming links the chain does
    /// not have are ignored with a note.
    #[arg(long, value_name = "FILE", requires = "urdf")]
    pub srdf: Option<PathBuf>,
}

/// `JOINT=VALUE` of `--lock`.
fn parse_lock(s: &str) -> std::result::Result<(String, f64), String> {
    let (joint, value) = s.split_once('=').ok_or_else(|| format!("'{s}' is not JOINT=VALUE"))?;
    let joint = joint.trim();
    if joint.is_empty() {
        return Err(format!("'{s}' names no joint (expected JOINT=VALUE)"));
    }
    let v: f64 = value.trim().parse().map_err(|_| format!("'{}' in '{s}' is not a number", value.trim()))?;
    if !v.is_finite() {
        return Err(format!("'{}' in '{s}' is not a finite number", value.trim()));
    }
    Ok((joint.to_string(), v))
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
                if let Some(srdf) = &self.srdf {
                    options.insert("srdf".into(), srdf.display().to_string().into());
                }
                if !self.lock.is_empty() {
                    let lock: Map<String, Value> =
                        self.lock.iter().map(|(j, v)| (j.clone(), Value::from(*v))).collect();
                    options.insert("lock".into(), Value::Object(lock));
                }
                if !self.package_path.is_empty() {
                    let dirs: Vec<Value> = self.package_path.iter().map(|d| d.display().to_string().into()).collect();
                    options.insert("package_paths".into(), Value::Array(dirs));
                }
            }
        }
    }

    /// [`RobotArgs::load`] for a command that needs the dynamics (`dynamics`, `simulate`,
    /// `plan`'s torques): a URDF link loaded for kinematics only is refused at once, naming it.
    ///
    /// # Errors
    /// As [`RobotArgs::load`], or a link whose inertial data is unusable.
    pub fn load_for_dynamics(&self) -> Result<Robot> {
        let robot = self.load()?;
        robot.model.check_dynamics().map_err(|e| match &self.urdf {
            Some(path) => anyhow!("--urdf {}: {e}", path.display()),
            None => anyhow!("{e}"),
        })?;
        Ok(robot)
    }

    /// The library's URDF load options from the flags.
    pub fn load_options(&self) -> poe_io::robot::LoadOptions {
        poe_io::robot::LoadOptions {
            lock: self.lock.clone(),
            package_paths: self.package_path.clone(),
            srdf: self.srdf.clone(),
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
        poe_io::robot::load_urdf_file_with(path, self.base.as_deref(), self.tip.as_deref(), &self.load_options())
            .map_err(|e| {
                let flag = match &e {
                    UrdfError::UnknownJoint { .. } | UrdfError::BadLock { .. } => "--",
                    UrdfError::UnknownLink { link, .. } if self.tip.as_deref() == Some(link.as_str()) => "--tip: ",
                    UrdfError::UnknownLink { link, .. } if self.base.as_deref() == Some(link.as_str()) => "--base: ",
                    UrdfError::Io { .. } => "",
                    UrdfError::Srdf { .. } => "--srdf: ",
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
    /// The robot's notes: on stderr in text mode, the `"notes"` array of JSON output
    /// ([`crate::output::Report::new`]).
    fn notes_for(&self, json: bool) -> Vec<String>;
}

impl RobotUx for Robot {
    fn joint_units(&self, i: usize) -> JointUnits {
        match self.model.joints()[i].kind {
            JointKind::Revolute => JointUnits { position: "rad", velocity: "rad/s", effort: "N·m" },
            JointKind::Prismatic => JointUnits { position: "m", velocity: "m/s", effort: "N" },
        }
    }

    fn notes_for(&self, _json: bool) -> Vec<String> {
        self.notes.clone()
    }
}

/// Units of one joint's quantities.
#[derive(Clone, Copy, Debug)]
pub struct JointUnits {
    pub position: &'static str,
    pub velocity: &'static str,
    pub effort: &'static str,
}
