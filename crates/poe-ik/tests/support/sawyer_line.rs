//! The joint path the TOPP-RA tests retime: the Sawyer's NR plan of a 5 s quintic Cartesian line
//! from a bent posture (0.2 m back, 0.15 m left, 0.2 m up), 1001 samples, as a [`JointPath`].

use nalgebra::Vector3;
use poe_core::{Data, Model, Pose};
use poe_ik::ik::tracking::{TrackingOptions, track};
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::time_scaling::{TimeScaling, sample_times};
use poe_ik::path::toppra::JointPath;

pub const BENT: [f64; 7] = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];

pub fn line_path(model: &Model) -> JointPath {
    let a = model.fk_space(&mut Data::new(model), &BENT).unwrap();
    let b = Pose::new(a.rotation, a.translation + Vector3::new(-0.2, 0.15, 0.2));
    let traj = CartesianTrajectory::line(&a, &b, 5.0, TimeScaling::Quintic);
    let (plan, _) =
        track(model, &traj, &sample_times(5.0, 0.005).unwrap(), &BENT, &TrackingOptions::default()).unwrap();
    JointPath::through(&plan.q, 7).unwrap()
}
