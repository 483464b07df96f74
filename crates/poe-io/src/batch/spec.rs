//! The task file of `poe batch` and `poe_py.batch` (#21): JSON Lines, one task per line.
//!
//! ```json
//! {"id": "reach-1", "method": "si-poe", "seed": 7, "path": "paths/reach.toml", "obstacles": "obs.toml"}
//! {"id": "line-2", "robot": {"urdf": "arm.urdf", "tip": "tool0"}, "method": "nr",
//!  "path": {"duration": 2.0, "dt": 0.05, "orientation": "free", "line": {"to": [0.5, 0.1, 0.4]}}}
//! ```
//! (each task on one line in the file). Keys:
//! - `id` (required): unique in the file; letters, digits, `-`, `_` and `.` (it names the task's
//!   output files);
//! - `robot`: `"sawyer"` (the default; the built-in robots by name) or `{"urdf": FILE, "base":
//!   LINK, "tip": LINK, "lock": {"JOINT": value, …}, "srdf": FILE, "package_paths": [DIR, …]}`
//!   (as `poe plan --urdf … --base … --tip … --lock … --srdf … --package-path …`);
//! - `path` (required): a path file (TOML, as `poe plan --path`) or the same keys inline as a
//!   JSON object;
//! - `obstacles`: an obstacle file (TOML, as `poe plan --obstacles`) or the same keys inline
//!   (`{"margin": 0.02, "obstacle": [{"shape": "sphere", "center": [x, y, z], "radius": r}]}`);
//! - `method` (`"nr"`, the default as for `poe plan` with a task; `"si-poe"`, `"csa"`, `"dqn"`),
//!   `seed` (default 0), `solver` (csa), `faithful`, `derivatives` (`"exact"` | `"bezier"`),
//!   `bezier_order`, `timing` (`"fixed"` | `"optimal"`, with the default retiming), and
//!   `strict_limits`, as `poe plan`'s flags of the same names;
//! - `options`: the method's options by name, as the wheel's `NrOptions`, `SiPoeOptions`,
//!   `CsaOptions` and `DqnIkOptions` take them (`{"particles": 40, "margin": 0.03}`; nested
//!   options as objects), checked by [`poe_ik::planner::overrides`].
//!
//! Relative file names are relative to the task file's directory. Unknown keys, a duplicate id
//! and every error of the path and obstacle files are errors naming the line (inline path and
//! obstacle errors name the field, without TOML line numbers).

use crate::robot::LoadOptions;
use poe_ik::Robot;
use poe_ik::batch::{BatchTask, GeneratedPath, GeneratedTask};
use poe_ik::collision::{Scene, Shape};
use poe_ik::planner::{Method, PlanRequest, Rates, RetimeChoice, Timing};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A task file problem; the message names the file and line.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SpecError(pub String);

/// A file, or its content inline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Source {
    File(String),
    Inline(Map<String, Value>),
}

/// The robot of a task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RobotSpec {
    /// A built-in robot by name ("sawyer").
    BuiltIn(String),
    /// A chain from a URDF.
    Urdf(UrdfSpec),
}

impl Default for RobotSpec {
    fn default() -> Self {
        RobotSpec::BuiltIn("sawyer".into())
    }
}

/// `{"urdf": FILE, …}`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfSpec {
    pub urdf: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<String>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub lock: BTreeMap<String, f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub srdf: Option<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub package_paths: Vec<String>,
}

fn is_default<T: Default + PartialEq>(x: &T) -> bool {
    *x == T::default()
}

fn nr() -> String {
    "nr".into()
}

fn exact() -> String {
    "exact".into()
}

fn is_exact(s: &str) -> bool {
    s == "exact"
}

fn fixed() -> String {
    "fixed".into()
}

fn is_fixed(s: &str) -> bool {
    s == "fixed"
}

/// One line of a task file (module docs: the keys).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    pub id: String,
    #[serde(default, skip_serializing_if = "is_default")]
    pub robot: RobotSpec,
    #[serde(default = "nr")]
    pub method: String,
    #[serde(default, skip_serializing_if = "is_default")]
    pub seed: u64,
    pub path: Source,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Source>,
    #[serde(default, skip_serializing_if = "Map::is_empty")]
    pub options: Map<String, Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<String>,
    #[serde(default, skip_serializing_if = "is_default")]
    pub faithful: bool,
    #[serde(default = "exact", skip_serializing_if = "is_exact")]
    pub derivatives: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bezier_order: Option<usize>,
    #[serde(default = "fixed", skip_serializing_if = "is_fixed")]
    pub timing: String,
    #[serde(default, skip_serializing_if = "is_default")]
    pub strict_limits: bool,
}

/// A task file: its tasks and the directory relative names resolve against.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskFile {
    /// The file as given (for messages).
    pub origin: String,
    pub base_dir: PathBuf,
    pub tasks: Vec<TaskSpec>,
}

/// Most tasks in one file.
pub const MAX_TASKS: usize = 10_000_000;

/// Parses the text of a task file: one JSON object per non-blank line (`#` comments allowed).
///
/// # Errors
/// A line that is not a task (the message names the line and the key), a bad id, a duplicate
/// id, or no task at all.
pub fn parse(text: &str, origin: &str, base_dir: &Path) -> Result<TaskFile, SpecError> {
    let mut tasks = Vec::new();
    let mut ids = HashSet::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = format!("{origin} line {}", i + 1);
        let spec: TaskSpec = serde_json::from_str(line).map_err(|e| SpecError(format!("{at}: {}", json_reason(&e))))?;
        check_id(&spec.id).map_err(|m| SpecError(format!("{at}: id: {m}")))?;
        if !ids.insert(spec.id.clone()) {
            return Err(SpecError(format!("{at}: id {:?} is used by an earlier task", spec.id)));
        }
        if tasks.len() == MAX_TASKS {
            return Err(SpecError(format!("{at}: more than {MAX_TASKS} tasks")));
        }
        tasks.push(spec);
    }
    if tasks.is_empty() {
        return Err(SpecError(format!("{origin}: no task (one JSON object per line)")));
    }
    Ok(TaskFile { origin: origin.to_string(), base_dir: base_dir.to_path_buf(), tasks })
}

/// Reads and parses a task file.
///
/// # Errors
/// As [`parse`], and an unreadable file.
pub fn read(path: &Path) -> Result<TaskFile, SpecError> {
    let text = crate::input::read_text(path)
        .map_err(|e| SpecError(format!("cannot read task file {}: {e}", path.display())))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, &path.display().to_string(), &base)
}

/// The line of a task file for `task`: one JSON object, keys in the documented order.
pub fn to_line(task: &TaskSpec) -> String {
    serde_json::to_string(task).unwrap_or_default()
}

fn json_reason(e: &serde_json::Error) -> String {
    let m = e.to_string();
    // serde_json ends with " at line 1 column N": the column is the useful part on one line.
    match m.rfind(" at line 1 column ") {
        Some(i) => format!("{} (column {})", &m[..i], &m[i + " at line 1 column ".len()..]),
        None => m,
    }
}

fn check_id(id: &str) -> Result<(), String> {
    if id.is_empty() || id.len() > 128 {
        return Err(format!("must be 1 to 128 characters, got {}", id.len()));
    }
    if id.starts_with('.') || !id.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')) {
        return Err(format!("{id:?}: use letters, digits, '-', '_' and '.' (not first)"));
    }
    Ok(())
}

/// Loads robots once per distinct robot spec.
#[derive(Default)]
pub struct Robots {
    cache: HashMap<String, Arc<Robot>>,
}

impl Robots {
    /// The robot of `spec` (relative files against `base_dir`), loaded on first use.
    ///
    /// # Errors
    /// An unknown built-in name, or the URDF's error.
    pub fn get(&mut self, spec: &RobotSpec, base_dir: &Path) -> Result<Arc<Robot>, String> {
        let key = serde_json::to_string(spec).unwrap_or_default();
        if let Some(r) = self.cache.get(&key) {
            return Ok(r.clone());
        }
        let robot = match spec {
            RobotSpec::BuiltIn(name) => match name.as_str() {
                "sawyer" => Robot::sawyer(),
                other => return Err(format!("robot: unknown built-in robot {other:?} (the built-in robots: sawyer)")),
            },
            RobotSpec::Urdf(u) => {
                let options = LoadOptions {
                    lock: u.lock.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                    package_paths: u.package_paths.iter().map(|p| base_dir.join(p)).collect(),
                    srdf: u.srdf.as_ref().map(|p| base_dir.join(p)),
                };
                let path = base_dir.join(&u.urdf);
                let robot = crate::robot::load_urdf_file_with(&path, u.base.as_deref(), u.tip.as_deref(), &options)
                    .map_err(|e| format!("robot: {e}"))?;
                robot.model.check_dynamics().map_err(|e| format!("robot: {}: {e}", path.display()))?;
                robot
            }
        };
        let robot = Arc::new(robot);
        self.cache.insert(key, robot.clone());
        Ok(robot)
    }
}

impl TaskFile {
    /// Every task as a planner request, with its robot; `Err` entries keep the batch going
    /// (the task is recorded as an error with the message, which names the line).
    pub fn resolve(&self, robots: &mut Robots) -> Vec<Result<BatchTask, String>> {
        self.tasks
            .iter()
            .map(|t| resolve_one(t, &self.base_dir, robots).map_err(|m| format!("{} task {}: {m}", self.origin, t.id)))
            .collect()
    }
}

/// One task as a [`BatchTask`].
///
/// # Errors
/// The first problem, naming the key.
pub fn resolve_one(spec: &TaskSpec, base_dir: &Path, robots: &mut Robots) -> Result<BatchTask, String> {
    let robot = robots.get(&spec.robot, base_dir)?;
    let model = &robot.model;
    let task = match &spec.path {
        Source::File(f) => crate::task::read(&base_dir.join(f), model).map_err(|e| format!("path: {e}"))?,
        Source::Inline(m) => {
            let text = toml_text(m).map_err(|e| format!("path: {e}"))?;
            crate::task::parse(&text, "path", model).map_err(|e| strip_position(&e.to_string()))?
        }
    };
    let scene = match &spec.obstacles {
        None => None,
        Some(Source::File(f)) => {
            Some(crate::obstacles::read(&base_dir.join(f)).map_err(|e| format!("obstacles: {e}"))?)
        }
        Some(Source::Inline(m)) => {
            let text = toml_text(m).map_err(|e| format!("obstacles: {e}"))?;
            Some(crate::obstacles::parse(&text, "obstacles").map_err(|e| strip_position(&e.to_string()))?)
        }
    };
    let method = Method::from_choice(&spec.method, spec.faithful, spec.solver.as_deref())
        .and_then(|m| m.with_overrides(&spec.options))
        .map_err(|e| e.to_string())?;
    let rates = Rates::from_choice(&spec.derivatives, spec.bezier_order).map_err(|e| e.to_string())?;
    let timing = Timing::from_choice(&spec.timing, &RetimeChoice::default()).map_err(|e| e.to_string())?;
    let mut request = PlanRequest::new(task, method).with_rates(rates).with_seed(spec.seed);
    request.scene = scene;
    request.timing = timing;
    request.strict_limits = spec.strict_limits;
    Ok(BatchTask { id: spec.id.clone(), robot, request })
}

/// The TOML text of an inline JSON object (nulls dropped: TOML has none).
fn toml_text(m: &Map<String, Value>) -> Result<String, String> {
    let v = strip_nulls(Value::Object(m.clone()));
    toml::to_string(&v).map_err(|e| format!("cannot read the inline table: {e}"))
}

fn strip_nulls(v: Value) -> Value {
    match v {
        Value::Object(m) => {
            Value::Object(m.into_iter().filter(|(_, v)| !v.is_null()).map(|(k, v)| (k, strip_nulls(v))).collect())
        }
        Value::Array(a) => Value::Array(a.into_iter().map(strip_nulls).collect()),
        other => other,
    }
}

/// `message` without a trailing " at line L, column C" (positions in the synthesized TOML of an
/// inline table mean nothing to the user).
fn strip_position(message: &str) -> String {
    if let Some(i) = message.rfind(" at line ") {
        let tail = &message[i + " at line ".len()..];
        let ok = tail.split_once(", column ").is_some_and(|(l, c)| {
            !l.is_empty()
                && !c.is_empty()
                && l.bytes().all(|b| b.is_ascii_digit())
                && c.bytes().all(|b| b.is_ascii_digit())
        });
        if ok {
            return message[..i].to_string();
        }
    }
    message.to_string()
}

/// A generated task as a task-file line: its path and obstacles inline, for `robot`.
pub fn from_generated(g: &GeneratedTask, robot: &RobotSpec) -> TaskSpec {
    let mut path = Map::new();
    path.insert("duration".into(), g.duration.into());
    path.insert("dt".into(), g.dt.into());
    path.insert("start_joints".into(), g.start_joints.clone().into());
    path.insert("orientation".into(), "free".into());
    match &g.path {
        GeneratedPath::Line { to } => {
            path.insert("line".into(), serde_json::json!({ "to": to }));
        }
        GeneratedPath::Bezier { control_points } => {
            path.insert("bezier".into(), serde_json::json!({ "control_points": control_points }));
        }
    }
    let obstacles = (!g.scene.obstacles.is_empty()).then(|| Source::Inline(scene_json(&g.scene)));
    TaskSpec {
        id: g.id.clone(),
        robot: robot.clone(),
        method: g.method.clone(),
        seed: g.seed,
        path: Source::Inline(path),
        obstacles,
        options: Map::new(),
        solver: None,
        faithful: false,
        derivatives: exact(),
        bezier_order: None,
        timing: fixed(),
        strict_limits: false,
    }
}

/// A scene of spheres and boxes (the generator's shapes; others as the obstacle file writes
/// them) in the obstacle file's keys.
fn scene_json(scene: &Scene) -> Map<String, Value> {
    let obstacles: Vec<Value> = scene
        .obstacles
        .iter()
        .map(|o| {
            let c = o.pose.translation;
            let (r, p, y) = poe_core::so3::rotation_to_rpy(&o.pose.rotation);
            let rpy = [r, p, y];
            let mut m = Map::new();
            m.insert("name".into(), o.name.clone().into());
            m.insert("center".into(), serde_json::json!([c.x, c.y, c.z]));
            if rpy.iter().any(|a| *a != 0.0) {
                m.insert("rpy".into(), serde_json::json!(rpy));
            }
            match o.shape {
                Shape::Sphere { radius } => {
                    m.insert("shape".into(), "sphere".into());
                    m.insert("radius".into(), radius.into());
                }
                Shape::Cuboid { half_extents: h } => {
                    m.insert("shape".into(), "box".into());
                    m.insert("half_extents".into(), serde_json::json!([h.x, h.y, h.z]));
                }
                Shape::Capsule { radius, half_length } | Shape::Cylinder { radius, half_length } => {
                    let kind = if matches!(o.shape, Shape::Capsule { .. }) { "capsule" } else { "cylinder" };
                    m.insert("shape".into(), kind.into());
                    m.insert("radius".into(), radius.into());
                    m.insert("half_length".into(), half_length.into());
                }
                Shape::HalfSpace => {
                    let n = o.pose.rotation.column(2);
                    m.remove("center");
                    m.remove("rpy");
                    m.insert("shape".into(), "half_space".into());
                    m.insert("point".into(), serde_json::json!([c.x, c.y, c.z]));
                    m.insert("normal".into(), serde_json::json!([n.x, n.y, n.z]));
                }
            }
            Value::Object(m)
        })
        .collect();
    let mut m = Map::new();
    m.insert("margin".into(), scene.margin.into());
    m.insert("obstacle".into(), Value::Array(obstacles));
    m
}
