//! TOPP-RA (issue #18 item 1) on the NR plan of `assets/paths/bezier_demo.toml`: the plan's
//! 1001 joint positions as a path in s ∈ [0, 1], 201 grid points, the Sawyer's velocity limits,
//! 10 rad/s² on every joint, with and without its effort limits. Writes the path's knots to
//! `OUT.csv` (one row per waypoint kept: its chord-length s, then its n joint positions) for
//! `benches/retime_vs_toppra.py`, and prints one
//! JSON line: the durations and the median time of `toppra()` (setup of the constraint rows,
//! both passes; not the spline through the waypoints).
//!
//! `cargo run --release -p poe-ik --example retime_demo -- OUT.csv`
use poe_core::Environment;
use poe_ik::Robot;
use poe_ik::path::toppra::{JointPath, ToppraOptions, toppra};
use poe_ik::plan::{NrOptions, track_task};
use std::time::Instant;

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "bezier_demo_waypoints.csv".into());
    let robot = Robot::sawyer();
    let model = &robot.model;
    let file = format!("{}/../../assets/paths/bezier_demo.toml", env!("CARGO_MANIFEST_DIR"));
    let task = poe_io::task::read(std::path::Path::new(&file), model).expect("bezier_demo.toml");
    let env = Environment::default();
    let plan = track_task(model, "nr", robot.joint_names.clone(), &task, &env, &NrOptions::default()).expect("plan");
    let (q, n) = (&plan.plan.trajectory.q, robot.dof());
    let path = JointPath::through(q, n).expect("path");
    // The knots the path kept (all of them here: no waypoint repeats), each with its s.
    assert_eq!(path.knots().len(), q.len() / n, "a waypoint was dropped");
    let rows: Vec<String> = path
        .knots()
        .iter()
        .zip(q.chunks(n))
        .map(|(s, r)| std::iter::once(s).chain(r).map(|x| format!("{x:.17e}")).collect::<Vec<_>>().join(","))
        .collect();
    std::fs::write(&out, rows.join("\n") + "\n").expect("write the waypoints");
    let mut fields = vec![format!("\"waypoints\": {}", q.len() / n), format!("\"csv\": {out:?}")];
    for (name, torque) in [("velocity_acceleration", false), ("with_torque", true)] {
        let o = ToppraOptions::from_model(model, &vec![10.0; n], torque, [1.0; 3]);
        let profile = toppra(model, &env, &path, &o).expect("retiming");
        let mut times: Vec<f64> = (0..201)
            .map(|_| {
                let t0 = Instant::now();
                std::hint::black_box(toppra(model, &env, &path, &o).expect("retiming"));
                t0.elapsed().as_secs_f64()
            })
            .collect();
        times.sort_by(f64::total_cmp);
        fields.push(format!("\"{name}_duration_s\": {}", profile.duration()));
        fields.push(format!("\"{name}_median_ms\": {}", times[100] * 1e3));
        fields.push(format!("\"{name}_grid_points\": {}", o.grid_points));
    }
    println!("{{{}}}", fields.join(", "));
}
