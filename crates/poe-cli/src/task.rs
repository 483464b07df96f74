//! The task flags shared by `poe plan` and `poe simulate` (where the tool goes, when, and how the
//! joint rates are made), and the Newton–Raphson planning pipeline both run.

use crate::args::{PoseSpec, Values, expect_len, parse_list, parse_pose, parse_positive};
use crate::output::tuple;
use crate::robot::Robot;
use anyhow::{Result, anyhow, bail};
use clap::builder::RangedU64ValueParser;
use clap::{Args, ValueEnum};
use poe_core::so3::rotation_to_rpy;
use poe_ik::path::cartesian::OrientationLaw;
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::consistent::RatesReport;
use poe_ik::path::task::Task;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::{MAX_SAMPLES, sample_times};
use poe_ik::planner::{Limits, MAX_CONTROL_POINTS, MAX_OBSTACLES};
use serde_json::{Map, Value};
use std::path::PathBuf;

/// t_f when neither `--duration` nor a path file gives one [s].
pub const DEFAULT_DURATION: f64 = 10.0;
/// Sample period when neither `--dt` nor a path file gives one [s].
pub const DEFAULT_DT: f64 = 0.01;
/// Order of the Bézier fit of θ(t) with `--derivatives bezier` (the dissertation's choice).
pub const DEFAULT_BEZIER_ORDER: usize = poe_ik::planner::DEFAULT_BEZIER_ORDER;

/// The dissertation's closed-loop case (§3.2.5): the straight line from the home pose M_s7
/// (Eq. 3.16) to T(t_f) of Eq. 3.17, t_f = 10 s, dt = 0.01 s. Built in for the Sawyer.
pub const THESIS_LINE: &str = include_str!("../../../assets/paths/thesis_line.toml");
/// How the built-in thesis case is named in messages.
pub const THESIS_LINE_ORIGIN: &str = "built-in thesis case (assets/paths/thesis_line.toml)";

/// How θ̇ and θ̈ of a planned trajectory are computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Derivatives {
    /// Exactly, from the task's twist V and its derivative V̇: θ̇ = J†V and θ̈ = d/dt(J†V)
    /// = J†(V̇ − J̇θ̇) plus its null-space term.
    Exact,
    /// As the dissertation (§3.2.4): each joint's θ(t) is fitted by a least-squares Bézier curve
    /// of order --bezier-order, and θ̇, θ̈ are the curve's derivatives (MAAPE of the fit reported).
    Bezier,
}

pub use poe_ik::planner::Rates;

/// The rate method for the text output.
pub fn describe_rates(rates: Rates, report: Option<&RatesReport>) -> String {
    let asked = match rates {
        Rates::Exact => "exact (θ̇ = J†V, θ̈ = d/dt(J†V) from V and V̇)".to_string(),
        Rates::Bezier { order } => {
            format!("Bézier fit of θ(t), order {order} (§3.2.4); the fitted curves are the stored positions")
        }
    };
    match report {
        Some(r) if r.source == "spline" => format!(
            "a cubic spline through the solved positions, instead of the {}: {}",
            if matches!(rates, Rates::Exact) { "method's own rates" } else { "asked ones" },
            r.note.as_deref().unwrap_or("they are not the positions' derivatives")
        ),
        Some(r) if r.source == "method" => match (r.velocity_mismatch, r.acceleration_mismatch) {
            (Some(v), Some(a)) => format!(
                "{asked}; the derivatives of the positions to {:.2} % (θ̇) and {:.2} % (θ̈) of the peak",
                100.0 * v,
                100.0 * a
            ),
            _ => asked,
        },
        _ => asked,
    }
}

/// Where the tool goes and when: a straight line (--to) or a path file (--path).
#[derive(Args, Clone, Debug)]
#[command(next_help_heading = "Task")]
pub struct TaskArgs {
    /// Straight Cartesian line (Eq. 3.10) from the tool pose at --start-joints to the position
    /// x,y,z [m]. With roll,pitch,yaw [rad] (R = Rz(yaw)·Ry(pitch)·Rx(roll), fixed axes, as URDF)
    /// the orientation is slerped to it; without, the start orientation is kept. Quintic time
    /// scaling over --duration.
    #[arg(long, value_name = "x,y,z[,roll,pitch,yaw]", value_parser = parse_pose, allow_hyphen_values = true,
          conflicts_with = "path")]
    pub to: Option<PoseSpec>,

    /// Path file (TOML): a Bézier curve or a line, its orientation law, duration, dt and start
    /// joints (see assets/paths/*.toml). Not together with --duration, --dt or --start-joints,
    /// which the file gives.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["duration", "dt", "start_joints"])]
    pub path: Option<PathBuf>,

    /// Duration t_f of the motion, in s [default: 10].
    #[arg(long, value_name = "S", value_parser = parse_positive, allow_hyphen_values = true)]
    pub duration: Option<f64>,

    /// Sample period, in s; samples at 0, dt, 2dt, …, t_f [default: 0.01]. At most --max-samples
    /// samples (duration / dt + 1) are planned; more are refused.
    #[arg(long, value_name = "S", value_parser = parse_positive, allow_hyphen_values = true)]
    pub dt: Option<f64>,

    /// Joint positions θ at t = 0, comma-separated, in rad (m for prismatic joints)
    /// [default: all zeros, the home posture].
    #[arg(long, value_name = "q1,..,qn", value_parser = parse_list, allow_hyphen_values = true)]
    pub start_joints: Option<Values>,

    /// How the joint velocities and accelerations are computed [default: exact].
    #[arg(long, value_enum)]
    pub derivatives: Option<Derivatives>,

    /// Order of the Bézier fit of θ(t), with --derivatives bezier [default: 9].
    #[arg(long, value_name = "K", value_parser = RangedU64ValueParser::<usize>::new().range(1..=30))]
    pub bezier_order: Option<usize>,

    /// Most samples a task may have; a longer one is refused before planning [default: 250000;
    /// at most 10000000]. The README's "Limits" lists what a plan of that size costs.
    #[arg(long, value_name = "N", value_parser = RangedU64ValueParser::<usize>::new().range(1..=MAX_SAMPLES as u64))]
    pub max_samples: Option<usize>,

    /// Most obstacles the obstacle file may have [default: 1000; at most 1000000].
    #[arg(long, value_name = "N", value_parser = RangedU64ValueParser::<usize>::new().range(1..=MAX_OBSTACLES as u64))]
    pub max_obstacles: Option<usize>,

    /// Most control points a Bézier path may have [default: 100; at most 10000].
    #[arg(long, value_name = "N",
          value_parser = RangedU64ValueParser::<usize>::new().range(1..=MAX_CONTROL_POINTS as u64))]
    pub max_control_points: Option<usize>,
}

/// A task ready to plan, and how to describe it.
pub struct LoadedTask {
    pub task: Task,
    /// Where it came from: "--to", "path file FILE" or the built-in thesis case.
    pub source: String,
}

impl TaskArgs {
    /// The task flags as given, for the options recorded in an MCAP file.
    pub fn options(&self, options: &mut Map<String, Value>) {
        use crate::artifacts::{numbers, path_value, put};
        put(
            options,
            "to",
            self.to.map(|to| {
                let mut v = to.position.to_vec();
                if let Some(rpy) = to.rpy {
                    v.extend(rpy);
                }
                numbers(&v)
            }),
        );
        put(options, "path", path_value(&self.path));
        put(options, "duration", self.duration.map(Value::from));
        put(options, "dt", self.dt.map(Value::from));
        put(options, "start_joints", self.start_joints.as_ref().map(|Values(q)| numbers(q)));
        put(
            options,
            "derivatives",
            self.derivatives.map(|d| {
                Value::from(match d {
                    Derivatives::Exact => "exact",
                    Derivatives::Bezier => "bezier",
                })
            }),
        );
        put(options, "bezier_order", self.bezier_order.map(Value::from));
        put(options, "max_samples", self.max_samples.map(Value::from));
        put(options, "max_obstacles", self.max_obstacles.map(Value::from));
        put(options, "max_control_points", self.max_control_points.map(Value::from));
    }

    /// The size limits: the flags given, the library's defaults for the others.
    pub fn limits(&self) -> Limits {
        let d = Limits::default();
        Limits {
            max_samples: self.max_samples.unwrap_or(d.max_samples),
            max_obstacles: self.max_obstacles.unwrap_or(d.max_obstacles),
            max_control_points: self.max_control_points.unwrap_or(d.max_control_points),
        }
    }

    /// Whether --duration, --dt or --start-joints was given.
    pub fn has_timing_flags(&self) -> bool {
        self.duration.is_some() || self.dt.is_some() || self.start_joints.is_some()
    }

    /// The rate method, checking that --bezier-order comes with --derivatives bezier.
    pub fn rates(&self) -> Result<Rates> {
        match (self.derivatives.unwrap_or(Derivatives::Exact), self.bezier_order) {
            (Derivatives::Exact, Some(_)) => bail!("--bezier-order needs --derivatives bezier"),
            (Derivatives::Exact, None) => Ok(Rates::Exact),
            (Derivatives::Bezier, order) => Ok(Rates::Bezier { order: order.unwrap_or(DEFAULT_BEZIER_ORDER) }),
        }
    }

    /// θ at t = 0 from --start-joints (checked against the robot), or zeros.
    pub fn start_joints(&self, robot: &Robot) -> Result<Vec<f64>> {
        match &self.start_joints {
            Some(Values(q)) => {
                expect_len("--start-joints", q, robot.dof(), &robot.name)?;
                Ok(q.clone())
            }
            None => Ok(vec![0.0; robot.dof()]),
        }
    }

    /// The sample times from --duration and --dt (or their defaults).
    pub fn times(&self) -> Result<Vec<f64>> {
        flag_times(self.duration.unwrap_or(DEFAULT_DURATION), self.dt.unwrap_or(DEFAULT_DT))
    }

    /// The task of --to or --path, or `None` when neither was given.
    ///
    /// # Errors
    /// Bad input: a wrong --start-joints length, bad timing, an unreadable or invalid path file.
    pub fn load(&self, robot: &Robot) -> Result<Option<LoadedTask>> {
        let model = &robot.model;
        if let Some(to) = &self.to {
            let q0 = self.start_joints(robot)?;
            // Check the timing first, for a message that names the flags.
            self.times()?;
            let (duration, dt) = (self.duration.unwrap_or(DEFAULT_DURATION), self.dt.unwrap_or(DEFAULT_DT));
            let task = Task::line(model, &q0, to.position, to.rpy, duration, dt).map_err(|e| anyhow!("--to: {e}"))?;
            return Ok(Some(LoadedTask { task, source: "--to".to_string() }));
        }
        if let Some(path) = &self.path {
            let task = poe_io::task::read(path, model).map_err(|e| anyhow!("--path: {}", e.0))?;
            return Ok(Some(LoadedTask { task, source: format!("path file {}", path.display()) }));
        }
        Ok(None)
    }
}

/// Sample times 0, dt, …, t_f for the --duration and --dt values in force; the error names both.
pub fn flag_times(duration: f64, dt: f64) -> Result<Vec<f64>> {
    sample_times(duration, dt).map_err(|e| anyhow!("--duration {duration} / --dt {dt}: {e}"))
}

/// The dissertation's closed-loop case, for the built-in Sawyer only.
pub fn thesis_task(robot: &Robot) -> Result<LoadedTask> {
    if robot.built_in_kind() != Some(poe_ik::robot::BuiltIn::Sawyer) {
        bail!("the built-in thesis case is for the built-in Sawyer; give the task with --to or --path");
    }
    let task = poe_io::task::parse(THESIS_LINE, THESIS_LINE_ORIGIN, &robot.model).map_err(|e| anyhow!("{e}"))?;
    Ok(LoadedTask { task, source: THESIS_LINE_ORIGIN.to_string() })
}

fn xyz(p: &nalgebra::Vector3<f64>) -> String {
    tuple(&[p.x, p.y, p.z])
}

impl LoadedTask {
    /// One or two lines describing the path, orientation law and timing.
    pub fn describe(&self) -> String {
        let traj = &self.task.trajectory;
        let path = match &traj.path {
            PathLaw::Line { from, to } => format!("straight line from {} to {} m", xyz(from), xyz(to)),
            PathLaw::Bezier(b) => {
                let last = b.control_point(b.order());
                format!("Bézier curve of order {} from {} to {} m", b.order(), tuple(b.control_point(0)), tuple(last))
            }
            PathLaw::Screw { .. } => "constant-screw motion".to_string(),
        };
        let orientation = match &traj.orientation {
            OrientationLaw::Fixed(_) => "orientation kept".to_string(),
            OrientationLaw::Slerp { to, .. } => {
                let (r, p, y) = rotation_to_rpy(to);
                format!("orientation slerped to roll, pitch, yaw = {} rad", tuple(&[r, p, y]))
            }
            OrientationLaw::Free(_) => "position only (orientation free)".to_string(),
        };
        let scaling = match traj.scaling {
            TimeScaling::Cubic => "cubic",
            TimeScaling::Quintic => "quintic",
        };
        let times = &self.task.times;
        let dt = if times.len() > 1 { times[1] - times[0] } else { traj.duration };
        format!(
            "{path}, {orientation}\n      ({}; {scaling} time scaling, t_f = {} s, dt = {} s, {} samples, from θ = {})",
            self.source,
            crate::output::short(traj.duration),
            crate::output::short(dt),
            times.len(),
            tuple(&self.task.start_joints)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_case_parses_and_ends_at_eq_3_17() {
        let model = poe_core::robots::sawyer();
        let task = poe_io::task::parse(THESIS_LINE, THESIS_LINE_ORIGIN, &model).unwrap();
        assert_eq!(task.times.len(), 1001);
        let end = task.trajectory.end_pose();
        #[rustfmt::skip]
        let r = nalgebra::Matrix3::new(-0.8192, 0.0, 0.5736, 0.0, -1.0, 0.0, 0.5736, 0.0, 0.8192);
        assert!((end.rotation - r).abs().max() < 1e-4, "{}", end.rotation);
        assert!((end.translation - nalgebra::Vector3::new(0.6001, 0.1517, 1.0584)).norm() < 1e-12);
        assert!((task.trajectory.start_pose().translation - model.tool_home().translation).norm() < 1e-12);
    }
}
