//! Random task sets for fleets of plans (#21): reachable straight-line and Bézier tool paths from
//! random in-limit start postures, with random spheres and boxes near the path and clear of the
//! start posture. Reproducible: task `k` of seed `S` depends only on (S, k) and the options, so a
//! set of 50 is the first 50 of a set of 1 000.
//!
//! How a task is drawn (every random number from [`SplitMix64`] seeded by (S, k)):
//! 1. the start θ₀ and a goal θ₁ uniform within the joint limits shrunk by 10 % of their range
//!    on each side (a continuous joint: [−π, π]);
//! 2. the path: a straight line from the tool position at θ₀ to the tool position at θ₁, or a
//!    cubic Bézier whose control points are the tool positions at θ₀, at two perturbed points of
//!    the joint segment θ₀→θ₁ and at θ₁ (so the curve stays near positions the arm reaches);
//!    always a curve for CSA, which fits a screw motion to a Bézier path;
//!    position-only (orientation law "free"), quintic time scaling over a random duration;
//! 3. reachability: the task is kept only when the Newton–Raphson tracker follows it from θ₀
//!    (the ch. 3 planner, position-only); else the draw is repeated, up to [`MAX_ATTEMPTS`];
//! 4. obstacles: each a sphere or a box centred beside a random point of the path (offset
//!    perpendicular to it by its size plus 4–12 cm), kept when the start posture clears it by
//!    the scene margin plus 2 cm and every sampled tool position clears it by 2 cm; else redrawn.
//!
//! A fraction of deliberately infeasible tasks (for tests of failure handling): a line (for CSA
//! a straight Bézier), without obstacles, to a point 0.5 m beyond the farthest tool position of
//! 4096 random postures, which every method must refuse.

use crate::collision::{CollisionChecker, Obstacle, Scene, Shape};
use crate::path::bezier::Bezier;
use crate::path::cartesian::{CartesianTrajectory, OrientationLaw, PathLaw};
use crate::path::task::Task;
use crate::path::time_scaling::{TimeScaling, sample_times};
use crate::planner::{self, METHOD_NAMES, Method, PlanRequest};
use crate::rng::SplitMix64;
use crate::robot::Robot;
use nalgebra::Vector3;
use poe_core::{Data, Pose};

/// Draws per task before the generator gives up on it.
pub const MAX_ATTEMPTS: usize = 200;
/// Draws per obstacle before the generator gives up on it.
const MAX_OBSTACLE_ATTEMPTS: usize = 100;
/// Clearance every sampled tool position and the start posture keep from each obstacle [m].
const TOOL_CLEARANCE_M: f64 = 0.02;

/// What [`generate`] draws.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerateOptions {
    /// Number of tasks.
    pub count: usize,
    /// Seed of the whole set.
    pub seed: u64,
    /// Obstacles per task (spheres and boxes, half each on average).
    pub obstacles: usize,
    /// Methods, assigned to the tasks in turn (task k gets `methods[k % len]`).
    pub methods: Vec<String>,
    /// Range of the task durations [s], drawn uniformly.
    pub duration_s: (f64, f64),
    /// Sample period of every task [s].
    pub dt: f64,
    /// Fraction of tasks made deliberately infeasible (0 to 1).
    pub infeasible_fraction: f64,
    /// The scene margin of tasks with obstacles [m].
    pub margin_m: f64,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        GenerateOptions {
            count: 10,
            seed: 0,
            obstacles: 0,
            methods: vec!["si-poe".into()],
            duration_s: (2.0, 4.0),
            dt: 0.05,
            infeasible_fraction: 0.0,
            margin_m: 0.02,
        }
    }
}

/// A tool path of a generated task (positions in {s} [m]).
#[derive(Clone, Debug, PartialEq)]
pub enum GeneratedPath {
    /// A straight line from the start tool position to `to`.
    Line { to: [f64; 3] },
    /// A Bézier curve; the first control point is the start tool position.
    Bezier { control_points: Vec<[f64; 3]> },
}

/// One generated task, in the terms of a path file and an obstacle file.
#[derive(Clone, Debug, PartialEq)]
pub struct GeneratedTask {
    /// "task-00042" (index k, zero-padded to the width of the count).
    pub id: String,
    /// One of [`METHOD_NAMES`].
    pub method: String,
    /// The planner's seed (stochastic methods).
    pub seed: u64,
    /// θ₀, within the joint limits.
    pub start_joints: Vec<f64>,
    pub path: GeneratedPath,
    /// t_f [s] and the sample period [s].
    pub duration: f64,
    pub dt: f64,
    /// The obstacles (empty without).
    pub scene: Scene,
    /// Drawn to be infeasible (beyond reach).
    pub infeasible: bool,
}

impl GeneratedTask {
    /// The task as a planner takes it (position-only, quintic time scaling).
    ///
    /// # Errors
    /// The task's own checks (e.g. a dt that does not divide the duration).
    pub fn task(&self, robot: &Robot) -> Result<Task, String> {
        let model = &robot.model;
        let start = model.fk_space(&mut Data::new(model), &self.start_joints).map_err(|e| e.to_string())?;
        let path = match &self.path {
            GeneratedPath::Line { to } => PathLaw::Line { from: start.translation, to: Vector3::from(*to) },
            GeneratedPath::Bezier { control_points } => {
                PathLaw::Bezier(Bezier::from_points3(control_points).map_err(|e| e.to_string())?)
            }
        };
        let trajectory = CartesianTrajectory {
            path,
            orientation: OrientationLaw::Free(start.rotation),
            duration: self.duration,
            scaling: TimeScaling::Quintic,
        };
        let times = sample_times(self.duration, self.dt).map_err(|e| e.to_string())?;
        Ok(Task { trajectory, times, start_joints: self.start_joints.clone() })
    }
}

/// Why no task set could be generated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct GenerateError(pub String);

/// Draws `options.count` tasks for `robot` (module docs: how).
///
/// # Errors
/// Bad options (an unknown method, a non-positive dt or duration, a fraction outside [0, 1]),
/// or a task for which no reachable path (or no obstacle clear of the start) was found in
/// [`MAX_ATTEMPTS`] draws (named by its index).
pub fn generate(robot: &Robot, options: &GenerateOptions) -> Result<Vec<GeneratedTask>, GenerateError> {
    check(options)?;
    let width = options.count.saturating_sub(1).max(1).to_string().len().max(4);
    let reach_m = if options.infeasible_fraction > 0.0 { reach(robot) } else { 0.0 };
    (0..options.count).map(|k| one(robot, options, k, width, reach_m)).collect()
}

fn check(o: &GenerateOptions) -> Result<(), GenerateError> {
    let fail = |m: String| Err(GenerateError(m));
    if o.methods.is_empty() {
        return fail("methods: give at least one method".into());
    }
    if let Some(m) = o.methods.iter().find(|m| !METHOD_NAMES.contains(&m.as_str())) {
        return fail(format!("method {m:?} is not one of {}", METHOD_NAMES.join(", ")));
    }
    let (lo, hi) = o.duration_s;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
        return fail(format!("duration: need 0 < min <= max, got {lo} to {hi}"));
    }
    if !(o.dt.is_finite() && o.dt > 0.0 && o.dt <= lo) {
        return fail(format!("dt: must be positive and at most the shortest duration, got {}", o.dt));
    }
    if !(0.0..=1.0).contains(&o.infeasible_fraction) {
        return fail(format!("infeasible fraction: must be in [0, 1], got {}", o.infeasible_fraction));
    }
    if !(o.margin_m.is_finite() && o.margin_m >= 0.0) {
        return fail(format!("margin: must be non-negative, got {}", o.margin_m));
    }
    Ok(())
}

/// The generator of task `k`: SplitMix64 of the set's seed mixed with k (so every task has its
/// own stream, independent of the count).
fn task_rng(seed: u64, k: usize) -> SplitMix64 {
    let mut mix = SplitMix64::new(seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    SplitMix64::new(mix.next_u64())
}

fn one(
    robot: &Robot,
    o: &GenerateOptions,
    k: usize,
    width: usize,
    reach_m: f64,
) -> Result<GeneratedTask, GenerateError> {
    let mut rng = task_rng(o.seed, k);
    let method = o.methods[k % o.methods.len()].clone();
    let seed = rng.next_u64() >> 11; // ≤ 2⁵³: exact in JSON and in Python floats alike
    let infeasible = rng.unit() < o.infeasible_fraction;
    let id = format!("task-{k:0width$}");
    let model = &robot.model;
    let mut data = Data::new(model);
    for _ in 0..MAX_ATTEMPTS {
        let duration = quantised(rng.uniform(o.duration_s.0, o.duration_s.1), o.dt).max(o.dt);
        let q0 = random_joints(robot, &mut rng);
        let q1 = random_joints(robot, &mut rng);
        let p0 = tool(robot, &mut data, &q0)?;
        // CSA fits a screw motion to a Bézier path: its tasks are always curves.
        let curve = method == "csa" || rng.unit() < 0.5;
        let path = match (infeasible, curve) {
            (true, _) => {
                // Along the start position's bearing from the base, 0.5 m beyond the reach.
                let dir = if p0.norm() > 1e-6 { p0 / p0.norm() } else { Vector3::x() };
                let far = dir * (reach_m + 0.5);
                if curve {
                    let pts = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0].map(|s| (p0 + (far - p0) * s).into()).to_vec();
                    GeneratedPath::Bezier { control_points: pts }
                } else {
                    GeneratedPath::Line { to: far.into() }
                }
            }
            (false, false) => GeneratedPath::Line { to: tool(robot, &mut data, &q1)?.into() },
            (false, true) => {
                let mut pts = vec![p0.into()];
                for s in [1.0 / 3.0, 2.0 / 3.0] {
                    let q: Vec<f64> =
                        q0.iter().zip(&q1).map(|(a, b)| a + s * (b - a) + rng.sym(0.15 * (b - a).abs())).collect();
                    pts.push(tool(robot, &mut data, &clamped(robot, &q))?.into());
                }
                pts.push(tool(robot, &mut data, &q1)?.into());
                GeneratedPath::Bezier { control_points: pts }
            }
        };
        let mut t = GeneratedTask {
            id: id.clone(),
            method: method.clone(),
            seed,
            start_joints: q0,
            path,
            duration,
            dt: o.dt,
            scene: Scene::default(),
            infeasible,
        };
        let task = t.task(robot).map_err(|e| GenerateError(format!("{id}: {e}")))?;
        if !infeasible && !reachable(robot, &task) {
            continue;
        }
        if o.obstacles > 0 && !infeasible {
            match obstacles(robot, &task, o, &mut rng) {
                Some(scene) => t.scene = scene,
                None => continue,
            }
        }
        return Ok(t);
    }
    Err(GenerateError(format!(
        "{id}: no reachable path with obstacles clear of the start was found in {MAX_ATTEMPTS} draws"
    )))
}

/// θ uniform within the limits shrunk by 10 % of their range at each end ([−π, π] where a limit
/// is infinite).
fn random_joints(robot: &Robot, rng: &mut SplitMix64) -> Vec<f64> {
    robot
        .model
        .joints()
        .iter()
        .map(|j| {
            let (lo, hi) = finite_range(j.limits.lower, j.limits.upper);
            let pad = 0.1 * (hi - lo);
            rng.uniform(lo + pad, hi - pad)
        })
        .collect()
}

fn finite_range(lo: f64, hi: f64) -> (f64, f64) {
    if lo.is_finite() && hi.is_finite() { (lo, hi) } else { (-std::f64::consts::PI, std::f64::consts::PI) }
}

fn clamped(robot: &Robot, q: &[f64]) -> Vec<f64> {
    q.iter()
        .zip(robot.model.joints())
        .map(|(&x, j)| {
            let (lo, hi) = finite_range(j.limits.lower, j.limits.upper);
            x.clamp(lo, hi)
        })
        .collect()
}

fn tool(robot: &Robot, data: &mut Data, q: &[f64]) -> Result<Vector3<f64>, GenerateError> {
    let t: Pose = robot.model.fk_space(data, q).map_err(|e| GenerateError(e.to_string()))?;
    Ok(t.translation)
}

/// How far the tool gets from the base: the farthest tool position of 4096 seeded random
/// postures within the limits (an infeasible task aims 0.5 m beyond it).
fn reach(robot: &Robot) -> f64 {
    let mut rng = SplitMix64::new(0x5EAC);
    let mut data = Data::new(&robot.model);
    let mut best: f64 = 0.0;
    for _ in 0..4096 {
        let q: Vec<f64> = robot
            .model
            .joints()
            .iter()
            .map(|j| {
                let (lo, hi) = finite_range(j.limits.lower, j.limits.upper);
                rng.uniform(lo, hi)
            })
            .collect();
        if let Ok(p) = tool(robot, &mut data, &q) {
            best = best.max(p.norm());
        }
    }
    best
}

/// The NR planner follows the task (position-only) from its start.
fn reachable(robot: &Robot, task: &Task) -> bool {
    let request = PlanRequest::new(task.clone(), Method::Nr(Default::default()));
    planner::plan(robot, &request).is_ok()
}

/// `o.obstacles` spheres and boxes beside the path, clear of the start posture and of every
/// sampled tool position; `None` when one cannot be placed.
fn obstacles(robot: &Robot, task: &Task, o: &GenerateOptions, rng: &mut SplitMix64) -> Option<Scene> {
    let samples: Vec<Vector3<f64>> =
        task.trajectory.sample_times(&task.times).iter().map(|s| s.pose.translation).collect();
    let mut scene = Scene { margin: o.margin_m, obstacles: Vec::new() };
    let mut data = Data::new(&robot.model);
    for i in 0..o.obstacles {
        let mut placed = None;
        for _ in 0..MAX_OBSTACLE_ATTEMPTS {
            let j = rng.below(samples.len());
            let a = samples[j];
            let size = rng.uniform(0.03, 0.08);
            // A direction across the path: random, its part along the path removed.
            let mut dir = Vector3::new(rng.sym(1.0), rng.sym(1.0), rng.sym(1.0));
            let along = samples[(j + 1).min(samples.len() - 1)] - samples[j.saturating_sub(1)];
            if along.norm() > 1e-9 {
                let u = along / along.norm();
                dir -= u * u.dot(&dir);
            }
            if dir.norm() < 1e-6 {
                continue;
            }
            let center = a + dir / dir.norm() * (size * 3f64.sqrt() + rng.uniform(0.04, 0.12));
            let (name, shape) = if rng.unit() < 0.5 {
                (format!("sphere {}", i + 1), Shape::Sphere { radius: size })
            } else {
                (format!("box {}", i + 1), Shape::Cuboid { half_extents: Vector3::repeat(size) })
            };
            let candidate = Obstacle { name, shape, pose: Pose::from_translation(center) };
            if samples.iter().any(|p| candidate.signed_distance(p) < TOOL_CLEARANCE_M) {
                continue;
            }
            let one = Scene { margin: o.margin_m, obstacles: vec![candidate.clone()] };
            let checker = CollisionChecker::new(&robot.model, &robot.geometry, &one);
            let clear = checker
                .clearance(&mut data, &task.start_joints)
                .is_none_or(|c| c.distance > o.margin_m + TOOL_CLEARANCE_M);
            if clear {
                placed = Some(candidate);
                break;
            }
        }
        scene.obstacles.push(placed?);
    }
    Some(scene)
}

/// `x` rounded to a whole number of `dt` (so that dt divides the duration), then to 1e-9 s so
/// the file shows 3.65, not 3.6500000000000004.
fn quantised(x: f64, dt: f64) -> f64 {
    ((x / dt).round() * dt * 1e9).round() / 1e9
}
