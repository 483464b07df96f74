//! Step 6: a robot from a URDF file, checked against the built-in Sawyer.
//!
//! Teaches: `poe_io::urdf::load_file(path, base, tip)` turns a URDF chain into the same `Model`
//! the earlier steps used: for each movable joint the space screw S_i = (Ra, −Ra × p) from its
//! frame at θ = 0 (MR §4.1.3; the PoE form of Eq. 1.7, 1.13–1.14), fixed joints folded in, the tip
//! link as the tool. `assets/sawyer.urdf` is the built-in model written out by poe, so the two
//! must agree: screw axes, tool home pose M (Eq. 1.15), masses, CG frames and inertias, limits,
//! and hence FK and RNEA (Eq. 1.1). (For another URDF of the Sawyer, e.g. the official one with
//! its `right_hand` flange as the tip, the tool frames differ: see the README.)
//! Checks: that agreement, at a bent posture.
//!
//! Run (from any directory): cargo run -p poe-examples --example 06_urdf

use poe_core::{Data, Environment, robots};
use poe_io::urdf::load_file;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The path from this package's directory (fixed at compile time), not from the cwd.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/sawyer.urdf");
    let loaded = load_file(&path, None, None)?; // None, None: root link to the end of the longest chain
    let urdf = &loaded.model;
    println!(
        "{}: robot '{}', base '{}', tip '{}', {} joints",
        path.display(),
        loaded.robot_name,
        loaded.base,
        loaded.tip,
        urdf.dof()
    );
    for (name, joint) in loaded.joint_names.iter().zip(urdf.joints()) {
        let l = joint.limits;
        println!(
            "  {name}: {:?}, [{:+.4}, {:+.4}] rad, |qd| <= {} rad/s, |tau| <= {} N m",
            joint.kind, l.lower, l.upper, l.velocity, l.effort
        );
    }
    let links: Vec<&str> = urdf.links().iter().map(|l| l.name.as_str()).collect();
    let frames: Vec<&str> = urdf.frames().iter().map(|f| f.name.as_str()).collect();
    println!("links: {links:?}\nframes: {frames:?}\nnotes: {:?}", loaded.notes);

    // FK of the tool and of every link CG frame, on both models.
    let sawyer = robots::sawyer();
    let (mut d_urdf, mut d_saw) = (Data::new(urdf), Data::new(&sawyer));
    let q = [0.3, -0.6, 0.2, 1.1, -0.4, 0.7, 0.5];
    urdf.fk_all(&mut d_urdf, &q)?;
    sawyer.fk_all(&mut d_saw, &q)?;
    let t_sb = d_urdf.tool_pose().to_homogeneous();
    print!("T_sb of the URDF model at q = {q:?}:{t_sb:.4}");
    let mut gap_fk = (t_sb - d_saw.tool_pose().to_homogeneous()).abs().max();
    // Frames 0..dof are the link CG frames in both; the URDF model adds one frame per URDF link after them.
    for (a, b) in d_urdf.frame_poses().iter().zip(d_saw.frame_poses()).take(urdf.dof()) {
        gap_fk = gap_fk.max((a.to_homogeneous() - b.to_homogeneous()).abs().max());
    }

    // What crates/poe-io/tests/urdf.rs compares: screws, M, masses, limits, and RNEA.
    let gap_screw = (0..urdf.dof()).map(|i| (urdf.space_screw(i) - sawyer.space_screw(i)).norm()).fold(0.0, f64::max);
    let gap_m = (urdf.tool_home().to_homogeneous() - sawyer.tool_home().to_homogeneous()).abs().max();
    let gap_mass = (urdf.total_mass() - sawyer.total_mass()).abs();
    let same_limits = urdf.joints().iter().zip(sawyer.joints()).all(|(a, b)| a.limits == b.limits);
    let (qd, qdd, env) =
        ([0.5, -0.2, 0.3, 0.1, -0.4, 0.25, 0.6], [1.0, 0.5, -0.8, 0.3, 2.0, -1.5, 0.7], Environment::default());
    let tau_urdf = urdf.rnea(&mut d_urdf, &q, &qd, &qdd, &env)?.to_vec();
    let tau_saw = sawyer.rnea(&mut d_saw, &q, &qd, &qdd, &env)?;
    let gap_tau = tau_urdf.iter().zip(tau_saw).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    println!(
        "URDF vs built-in: FK {gap_fk:.1e}, screws {gap_screw:.1e}, M {gap_m:.1e}, mass {gap_mass:.1e} kg, limits equal: {same_limits}, RNEA {gap_tau:.1e} N m"
    );

    assert!(gap_fk < 1e-12 && gap_screw < 1e-12 && gap_m < 1e-12 && gap_mass < 1e-12, "the URDF model differs");
    assert!(same_limits && gap_tau < 1e-10, "the URDF model's limits or dynamics differ");
    println!("ok: the URDF model is the built-in Sawyer");
    Ok(())
}
