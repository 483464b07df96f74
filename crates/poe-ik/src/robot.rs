//! [`Robot`]: the one robot type both faces use: a validated [`Model`], the names of its joints,
//! where it came from, and the collision geometry SI-PoE and the clearance checks use.
//!
//! Loading one from a URDF file is `poe_io::urdf::load_robot`; the built-in Sawyer is
//! [`Robot::sawyer`]; any other chain is [`Robot::from_model`]. A `Robot` serializes (serde) with
//! its resolved geometry and a `schema_version`, so a plan file or another process gets the
//! exact robot that was planned for.

use crate::collision::{AllowedCollisions, AllowedSource, CollisionChecker, MESH_CAPSULE_RADIUS, RobotGeometry, Scene};
use crate::display::RobotDisplay;
use poe_core::{JointKind, Model, robots};
use serde::{Deserialize, Serialize};

/// How the note of [`AllowedCollisions::describe`] starts.
const SELF_NOTE: &str = "self-collision: ";

/// Version of the serialized [`Robot`] document; bumped when a field changes meaning.
pub const ROBOT_SCHEMA_VERSION: u32 = 1;

/// The robots poe has built in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BuiltIn {
    /// The 7-DoF Rethink Sawyer of the dissertation ([`poe_core::robots::sawyer`]).
    Sawyer,
}

impl BuiltIn {
    /// Its name, e.g. "sawyer".
    pub fn name(self) -> &'static str {
        match self {
            BuiltIn::Sawyer => "sawyer",
        }
    }
}

/// Where a [`Robot`] came from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum RobotSource {
    /// A model poe has built in.
    BuiltIn { robot: BuiltIn },
    /// A URDF file (`path`), or URDF text (`path` is `None`).
    Urdf { path: Option<String> },
    /// A model built by the caller (e.g. from screw axes).
    Model,
}

impl RobotSource {
    /// "built-in", "urdf:PATH", "urdf:<string>" or "model", for messages.
    pub fn describe(&self) -> String {
        match self {
            RobotSource::BuiltIn { .. } => "built-in".to_string(),
            RobotSource::Urdf { path: Some(p) } => format!("urdf:{p}"),
            RobotSource::Urdf { path: None } => "urdf:<string>".to_string(),
            RobotSource::Model => "model".to_string(),
        }
    }
}

/// Where a [`Robot`]'s collision geometry came from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum GeometrySource {
    /// The built-in robot's own primitives (the Sawyer's URDF collision shapes).
    BuiltIn,
    /// The URDF's `<collision>` elements (meshes replaced by capsules, as the robot's notes say).
    UrdfCollision,
    /// No geometry was given: a capsule of `radius_m` along each link (a note says so).
    Capsules { radius_m: f64 },
}

/// A URDF joint off the chain, locked at `value` (rad or m) when the robot was loaded: its
/// subtree's mass is merged onto the chain (`poe_io::urdf`), and `/joint_states` reports it at
/// this value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LockedJoint {
    pub name: String,
    pub value: f64,
}

/// A serial robot: its model, names, origin and collision geometry.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "RobotDocument", into = "RobotDocument")]
pub struct Robot {
    /// The robot's name, e.g. "sawyer".
    pub name: String,
    /// The kinematic and dynamic model.
    pub model: Model,
    /// One name per joint, in chain order.
    pub joint_names: Vec<String>,
    /// Base and tip links of a URDF chain (`None` otherwise).
    pub base: Option<String>,
    pub tip: Option<String>,
    /// Where it came from.
    pub source: RobotSource,
    /// Link collision shapes (SI-PoE's obstacle avoidance, the clearance of every plan).
    pub geometry: RobotGeometry,
    /// Where `geometry` came from.
    pub geometry_source: GeometrySource,
    /// What the loader decided that the user may want to know (e.g. a capsule fallback).
    pub notes: Vec<String>,
    /// The URDF's movable joints off the chain and the values they are locked at (empty for
    /// other robots).
    pub locked: Vec<LockedJoint>,
    /// Where each of `geometry.parts` came from (same order), when the loader knows: the mesh
    /// file a hull was read from, or that a capsule stands in for a mesh. Empty when unknown
    /// (built-in robots, robots read back from a document: not serialized).
    pub part_sources: Vec<PartSource>,
    /// The pairs of parts never checked for self-collision and where they came from (an SRDF,
    /// or [`AllowedCollisions::default_rule`]); a document without it gets the default rule.
    pub allowed_collisions: AllowedCollisions,
    /// What a viewer draws for the links: the URDF's `<visual>` and `<collision>` elements as
    /// written (empty for the built-in robots and models built in code, which draw `geometry`).
    pub display: RobotDisplay,
}

/// Where one collision part of a [`Robot`] came from ([`Robot::part_sources`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PartSource {
    /// The mesh file (as resolved, or the URI when it was not found) the part was made from;
    /// `None` for a URDF primitive.
    pub mesh: Option<String>,
    /// The part is the capsule standing in for a mesh that could not be found or read.
    pub fallback: bool,
}

impl Robot {
    /// The built-in robot `which`.
    pub fn built_in(which: BuiltIn) -> Robot {
        let (model, geometry) = match which {
            BuiltIn::Sawyer => (robots::sawyer(), RobotGeometry::sawyer()),
        };
        let mut robot = Robot {
            name: which.name().to_string(),
            joint_names: joint_names_of(&model),
            model,
            base: None,
            tip: None,
            source: RobotSource::BuiltIn { robot: which },
            geometry,
            geometry_source: GeometrySource::BuiltIn,
            notes: Vec::new(),
            locked: Vec::new(),
            part_sources: Vec::new(),
            allowed_collisions: AllowedCollisions::from_pairs::<&str>(AllowedSource::Srdf { path: None }, &[]),
            display: RobotDisplay::default(),
        };
        // The built-in robot's rule is fixed (README "Self-collision" lists its 19 pairs): set
        // without a note, so that its commands print none.
        robot.allowed_collisions = AllowedCollisions::default_rule(&robot.model, &robot.geometry);
        robot
    }

    /// The 7-DoF Rethink Sawyer of the dissertation, with its URDF collision primitives.
    pub fn sawyer() -> Robot {
        Robot::built_in(BuiltIn::Sawyer)
    }

    /// A robot from a model the caller built: joint names from the model, and (having no
    /// collision shapes) a capsule of [`MESH_CAPSULE_RADIUS`] along each link, with a note.
    pub fn from_model(model: Model, name: &str) -> Robot {
        let mut robot = Robot {
            name: name.to_string(),
            joint_names: joint_names_of(&model),
            geometry: RobotGeometry::default(),
            model,
            base: None,
            tip: None,
            source: RobotSource::Model,
            geometry_source: GeometrySource::BuiltIn,
            notes: Vec::new(),
            locked: Vec::new(),
            part_sources: Vec::new(),
            allowed_collisions: AllowedCollisions::from_pairs::<&str>(AllowedSource::Srdf { path: None }, &[]),
            display: RobotDisplay::default(),
        };
        robot.use_capsules(MESH_CAPSULE_RADIUS);
        robot.use_default_allowed_collisions();
        robot
    }

    /// Sets the allowed self-collision pairs by the default rule on the current geometry
    /// ([`AllowedCollisions::default_rule`]) and notes them (replacing an earlier such note).
    pub fn use_default_allowed_collisions(&mut self) {
        let allowed = AllowedCollisions::default_rule(&self.model, &self.geometry);
        self.set_allowed_collisions(allowed);
    }

    /// Sets the allowed self-collision pairs and notes them (replacing an earlier such note).
    pub fn set_allowed_collisions(&mut self, allowed: AllowedCollisions) {
        self.notes.retain(|n| !n.starts_with(SELF_NOTE));
        self.notes.push(allowed.describe());
        self.allowed_collisions = allowed;
    }

    /// A collision checker for `scene` with this robot's geometry and self-collision pairs.
    pub fn checker(&self, scene: &Scene) -> CollisionChecker {
        CollisionChecker::new(&self.model, &self.geometry, scene)
            .with_self_collision(&self.geometry, &self.allowed_collisions)
    }

    /// Replaces the geometry by a capsule of `radius_m` along each link, and notes it.
    pub fn use_capsules(&mut self, radius_m: f64) {
        self.geometry = RobotGeometry::capsules_along_chain(&self.model, radius_m);
        self.part_sources.clear();
        self.geometry_source = GeometrySource::Capsules { radius_m };
        self.notes.push(format!(
            "no collision geometry: obstacle clearance uses a capsule of radius {} m along each link",
            radius_m
        ));
        if matches!(self.allowed_collisions.source, AllowedSource::Default { .. }) {
            self.use_default_allowed_collisions();
        }
    }

    /// Which built-in robot this is, if any.
    pub fn built_in_kind(&self) -> Option<BuiltIn> {
        match self.source {
            RobotSource::BuiltIn { robot } => Some(robot),
            _ => None,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Link names, in chain order (link i moves with joint i).
    pub fn link_names(&self) -> Vec<String> {
        self.model.links().iter().map(|l| l.name.as_str().to_string()).collect()
    }

    /// Names of every frame the model carries (link CG frames and added frames).
    pub fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.as_str().to_string()).collect()
    }

    /// The name of every joint of the model's tree, mimic joints included, in the model's joint
    /// order ([`Model::all_joints`]): a degree of freedom's name from `joint_names`, a mimic
    /// joint's from the model. For a chain without mimic joints, `joint_names` itself.
    pub fn all_joint_names(&self) -> Vec<String> {
        (0..self.model.joint_count())
            .map(|i| match self.model.dof_index(i) {
                Some(k) => self.joint_names.get(k).cloned().unwrap_or_default(),
                None => self.model.all_joints()[i].name.as_str().to_string(),
            })
            .collect()
    }

    /// The mimic joints: (name, master's name, multiplier, offset), θ = multiplier·θ_master +
    /// offset, in the model's joint order (empty without mimic joints).
    pub fn mimic_joints(&self) -> Vec<(String, String, f64, f64)> {
        let names = self.all_joint_names();
        self.model
            .all_joints()
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.mimic.map(|m| (names[i].clone(), names[m.master].clone(), m.multiplier, m.offset)))
            .collect()
    }

    /// Whether every joint is revolute (so one unit fits the whole joint vector).
    pub fn all_revolute(&self) -> bool {
        self.model.joints().iter().all(|j| j.kind == JointKind::Revolute)
    }

    /// One line describing the robot, e.g. "sawyer (built-in, 7 joints)".
    pub fn describe(&self) -> String {
        let source = self.source.describe();
        match (&self.base, &self.tip) {
            (Some(b), Some(t)) => format!("{} ({source}: {b} → {t}, {} joints)", self.name, self.dof()),
            _ => format!("{} ({source}, {} joints)", self.name, self.dof()),
        }
    }
}

fn joint_names_of(model: &Model) -> Vec<String> {
    model.joints().iter().map(|j| j.name.as_str().to_string()).collect()
}

/// The serialized form of a [`Robot`]: its fields and a `schema_version`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotDocument {
    schema_version: u32,
    name: String,
    source: RobotSource,
    base: Option<String>,
    tip: Option<String>,
    joint_names: Vec<String>,
    model: Model,
    geometry_source: GeometrySource,
    geometry: RobotGeometry,
    #[serde(default)]
    notes: Vec<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    locked: Vec<LockedJoint>,
    /// Absent in documents written before #16: the default rule is applied on load.
    #[serde(default)]
    allowed_collisions: Option<AllowedCollisions>,
    /// Absent in documents written before #19 and for robots without shapes of their own.
    #[serde(default, skip_serializing_if = "RobotDisplay::is_empty")]
    display: RobotDisplay,
}

impl From<Robot> for RobotDocument {
    fn from(r: Robot) -> Self {
        RobotDocument {
            schema_version: ROBOT_SCHEMA_VERSION,
            name: r.name,
            source: r.source,
            base: r.base,
            tip: r.tip,
            joint_names: r.joint_names,
            model: r.model,
            geometry_source: r.geometry_source,
            geometry: r.geometry,
            notes: r.notes,
            locked: r.locked,
            allowed_collisions: Some(r.allowed_collisions),
            display: r.display,
        }
    }
}

impl TryFrom<RobotDocument> for Robot {
    type Error = String;

    fn try_from(d: RobotDocument) -> Result<Self, String> {
        if d.schema_version != ROBOT_SCHEMA_VERSION {
            return Err(format!(
                "robot schema_version {} is not supported (this poe reads version {ROBOT_SCHEMA_VERSION})",
                d.schema_version
            ));
        }
        let n = d.model.dof();
        if d.joint_names.len() != n {
            return Err(format!("robot has {} joint names for {n} joints", d.joint_names.len()));
        }
        let links = d.model.joint_count();
        if let Some(p) = d.geometry.parts.iter().find(|p| p.link > links || !p.shape.is_valid()) {
            return Err(format!("robot geometry part '{}' is invalid or on link {} of {links}", p.name, p.link));
        }
        if let Some(s) = d.display.visuals.iter().chain(&d.display.collisions).find(|s| s.link > links) {
            return Err(format!("robot display shape of link '{}' is on body {} of {links}", s.name, s.link));
        }
        let mut robot = Robot {
            name: d.name,
            model: d.model,
            joint_names: d.joint_names,
            base: d.base,
            tip: d.tip,
            source: d.source,
            geometry: d.geometry,
            geometry_source: d.geometry_source,
            notes: d.notes,
            locked: d.locked,
            part_sources: Vec::new(),
            allowed_collisions: AllowedCollisions::from_pairs::<&str>(AllowedSource::Srdf { path: None }, &[]),
            display: d.display,
        };
        match d.allowed_collisions {
            Some(a) => robot.allowed_collisions = a,
            None => robot.use_default_allowed_collisions(),
        }
        Ok(robot)
    }
}
