//! TOPP-RA and its jerk stage (issue #18) on the comparison set of `benches/retime_vs_toppra.py`:
//! the NR plan of `assets/paths/bezier_demo.toml`, the dissertation's line
//! (`assets/paths/thesis_line.toml`), the SI-PoE plan round the thesis's three spheres, and 10
//! random NR lines of the Sawyer (seeded). For each path it writes `DIR/NAME.csv` — one row per
//! waypoint kept: its chord-length s, then its n joint positions — and `DIR/NAME.profile.csv`,
//! poe's profile with the effort limits (per grid point: s, ṡ², s̈ of the segment that starts
//! there), and prints one JSON line: the durations and median times of
//!
//! - `toppra()` with velocity + acceleration limits, and with 0.6 of the effort limits too (the
//!   constraint rows — with torques, three RNEA calls per grid point — and both passes; not the
//!   spline through the waypoints), 201 grid points, the Sawyer's velocity limits, 10 rad/s²;
//! - the whole retiming stage as `--timing optimal` runs it, `toppra()` then the jerk stage
//!   (`smooth_timing`, window 5 % of the optimum, one stored sample per input waypoint: the
//!   smoothing, the stretch with every limit re-checked at every sample, the sampled trajectory),
//!   with and without the effort limits.
//!
//! `cargo run --release -p poe-ik --example retime_demo -- DIR`
use poe_core::{Data, Environment};
use poe_ik::Robot;
use poe_ik::path::smooth_timing::smooth_timing;
use poe_ik::path::task::Task;
use poe_ik::path::toppra::{JointPath, Profile, ToppraOptions, toppra};
use poe_ik::plan::{NrOptions, track_task};
use poe_ik::planner::{self, Method, PlanRequest};
use poe_ik::rng::SplitMix64;
use std::path::Path;
use std::time::Instant;

/// The factor on the Sawyer's effort limits in the torque-limited runs: at 1 they bind on none
/// of the paths (peak torques 0.42–0.88 of the limits), at 0.6 on some.
const EFFORT_SCALE: f64 = 0.6;

/// Repetitions of each timed call (the median is printed).
const REPEATS: usize = 101;

fn median_ms(mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..REPEATS)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[REPEATS / 2] * 1e3
}

fn rows(values: impl Iterator<Item = Vec<f64>>) -> String {
    values.map(|r| r.iter().map(|x| format!("{x:.17e}")).collect::<Vec<_>>().join(",") + "\n").collect()
}

/// Writes the path's knots and poe's torque-limited profile, and prints the path's JSON line.
fn report(robot: &Robot, name: &str, q: &[f64], dir: &Path) {
    let (model, n, env) = (&robot.model, robot.dof(), Environment::default());
    let path = JointPath::through(q, n).expect("path");
    let waypoints = q.len() / n;
    let knots = path
        .knots()
        .iter()
        .zip(path.sources())
        .map(|(s, &k)| std::iter::once(*s).chain(q[k * n..(k + 1) * n].iter().copied()).collect::<Vec<f64>>());
    std::fs::write(dir.join(format!("{name}.csv")), rows(knots)).expect("write the knots");
    let mut fields = vec![format!("\"name\": {name:?}"), format!("\"waypoints\": {waypoints}")];
    fields.push(format!("\"knots\": {}", path.knots().len()));
    for (label, torque) in [("velocity_acceleration", false), ("with_torque", true)] {
        let o = ToppraOptions::from_model(model, &vec![10.0; n], torque, [1.0, 1.0, EFFORT_SCALE]);
        let profile = match toppra(model, &env, &path, &o) {
            Ok(p) => p,
            Err(e) => {
                fields.push(format!("\"{label}_error\": {:?}", e.to_string()));
                continue;
            }
        };
        let ms = median_ms(|| {
            std::hint::black_box(toppra(model, &env, &path, &o).expect("retiming"));
        });
        let w = 0.05 * profile.duration();
        let dt = (profile.duration() + w) / (waypoints - 1) as f64;
        let smooth = smooth_timing(model, &env, &path, &profile, &o, w, dt).expect("jerk stage");
        let stage_ms = median_ms(|| {
            let p = toppra(model, &env, &path, &o).expect("retiming");
            let w = 0.05 * p.duration();
            let dt = (p.duration() + w) / (waypoints - 1) as f64;
            std::hint::black_box(smooth_timing(model, &env, &path, &p, &o, w, dt).expect("jerk stage"));
        });
        fields.push(format!("\"{label}_duration_s\": {}", profile.duration()));
        fields.push(format!("\"{label}_median_ms\": {ms}"));
        fields.push(format!("\"{label}_smoothed_duration_s\": {}", smooth.duration_s));
        fields.push(format!("\"{label}_smoothed_samples\": {}", smooth.trajectory.len()));
        fields.push(format!("\"{label}_stage_median_ms\": {stage_ms}"));
        if torque {
            std::fs::write(dir.join(format!("{name}.profile.csv")), rows(profile_rows(&profile))).expect("profile");
        }
    }
    fields.push(format!("\"grid_points\": {}", poe_ik::path::toppra::DEFAULT_GRID_POINTS));
    fields.push(format!("\"effort_scale\": {EFFORT_SCALE}"));
    println!("{{{}}}", fields.join(", "));
}

fn profile_rows(p: &Profile) -> impl Iterator<Item = Vec<f64>> + '_ {
    (0..p.s.len()).map(|i| vec![p.s[i], p.x[i], p.u.get(i).copied().unwrap_or(f64::NAN)])
}

fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "retime_paths".into()));
    std::fs::create_dir_all(&dir).expect("the output directory");
    let robot = Robot::sawyer();
    let model = &robot.model;
    let env = Environment::default();
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    for (name, file) in [("demo-bezier", "paths/bezier_demo.toml"), ("thesis-line", "paths/thesis_line.toml")] {
        let task = poe_io::task::read(&assets.join(file), model).expect("path file");
        let nr = track_task(model, "nr", robot.joint_names.clone(), &task, &env, &NrOptions::default()).expect("plan");
        report(&robot, name, &nr.plan.trajectory.q, &dir);
    }
    let task = poe_io::task::read(&assets.join("scenarios/thesis_path.toml"), model).expect("scenario path");
    let scene = poe_io::obstacles::read(&assets.join("scenarios/thesis_spheres.toml")).expect("obstacles");
    let request = PlanRequest::new(task, Method::from_choice("si-poe", false, None).unwrap()).with_scene(scene);
    let si = planner::plan(&robot, &request).expect("SI-PoE plan");
    report(&robot, "si-poe-spheres", &si.plan.trajectory.q, &dir);
    // Ten random NR lines: a start near a bent posture, 0.1–0.25 m away, 10 s at 10 ms.
    let bent = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];
    let mut rng = SplitMix64::new(18);
    let mut done = 0;
    while done < 10 {
        let start: Vec<f64> = bent.iter().map(|b| b + rng.sym(0.4)).collect();
        let p = model.fk_space(&mut Data::new(model), &start).expect("fk").translation;
        let r = rng.uniform(0.1, 0.25);
        let dir3 = nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize() * r;
        let to = [p.x + dir3.x, p.y + dir3.y, p.z + dir3.z];
        let Ok(task) = Task::line(model, &start, to, None, 10.0, 0.01) else { continue };
        let Ok(nr) = track_task(model, "nr", robot.joint_names.clone(), &task, &env, &NrOptions::default()) else {
            continue;
        };
        done += 1;
        report(&robot, &format!("random-nr-{done}"), &nr.plan.trajectory.q, &dir);
    }
}
