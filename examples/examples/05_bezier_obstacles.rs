//! Step 5: a Bézier path round obstacles with SI-PoE.
//!
//! Teaches: reading a path file and an obstacle file (poe-io: `task::read`, `obstacles::read`),
//! and `Method::SiPoe`: particle-swarm IK per waypoint (Eq. 5.6–5.13) on the robot's collision
//! geometry (the Sawyer's URDF primitives), refined to 0.1 mm, with swept checks between
//! waypoints (chapter 5). The same request with any other method plans the path without
//! avoiding the spheres; the façade reports the clearance either way.
//! Checks: SI-PoE keeps the required clearance over the whole motion; the seed makes it
//! reproducible bit for bit.
//!
//! Run: cargo run -p poe-examples --example 05_bezier_obstacles

use poe_ik::Robot;
use poe_ik::planner::{self, Method, MethodMetrics, PlanRequest};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenarios");
    let robot = Robot::sawyer();
    // The thesis's three spheres (§5.3) and a Bézier path round them.
    let task = poe_io::task::read(&assets.join("thesis_path.toml"), &robot.model)?;
    let scene = poe_io::obstacles::read(&assets.join("thesis_spheres.toml"))?;
    let margin = scene.margin;
    let request = PlanRequest::new(task, Method::from_choice("si-poe", false, None)?).with_scene(scene).with_seed(7);
    let planned = planner::plan(&robot, &request)?;

    let m = &planned.metrics;
    let clearance = m.min_clearance_m.ok_or("a scene gives a clearance")?;
    println!("si-poe: {} waypoints, max position error {:.2e} m", m.plan.samples, m.plan.max_position_error_m);
    println!("min clearance to the spheres {clearance:.4} m (margin {margin} m)");
    if let MethodMetrics::SiPoe(s) = &m.method_metrics {
        println!(
            "mode {:?}: {} swarm iterations, {} fitness evaluations",
            s.mode, s.total_iterations, s.total_evaluations
        );
    }

    // Checks: collision-free with the margin, and the same seed gives the same plan.
    assert!(clearance >= margin, "SI-PoE came within {clearance} m of an obstacle");
    let again = planner::plan(&robot, &request)?;
    assert_eq!(again.plan.trajectory, planned.plan.trajectory, "same request, another plan");
    println!("ok: the path avoids the spheres by {clearance:.4} m, reproducibly");
    Ok(())
}
