//! The dissertation's closed-loop case (§3.2.5): straight line from M_s7 (Eq. 3.16) to T(t_f = 10)
//! (Eq. 3.17), dt = 0.01 s, quintic scaling, computed-torque control (k_p 50, k_i 20, k_d 10),
//! with and without the ±2 % uncertainty. Prints the figures the README quotes.
//!
//! `cargo run --release -p poe-ik --example thesis_closed_loop`
use nalgebra::{Matrix4, Vector3};
use poe_core::{Data, Environment, Pose, robots};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::profiles::bezier_rates;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;
use poe_ik::sim::CtcOptions;
use poe_ik::sim::UncertaintyModel;
use poe_ik::sim::perturbed_model;
use poe_ik::sim::simulate_computed_torque;

fn main() {
    let model = robots::sawyer();
    #[rustfmt::skip]
    let m = Matrix4::new(-0.8192, 0.0, 0.5736, 0.6001, 0.0, -1.0, 0.0, 0.1517, 0.5736, 0.0, 0.8192, 1.0584, 0.0, 0.0, 0.0, 1.0);
    let end = Pose::from_matrix_unchecked(&m);
    let end = Pose::new(poe_core::so3::project_to_so3(&end.rotation).expect("rotation"), end.translation);
    let traj = CartesianTrajectory::line(model.tool_home(), &end, 10.0, TimeScaling::Quintic);
    let times = sample_times(10.0, 0.01).expect("times");
    let t0 = std::time::Instant::now();
    let (exact, samples) = track(&model, &traj, &times, &[0.0; 7], &TrackingOptions::default()).expect("plan");
    println!("NR plan: {} samples in {:.2} ms", exact.len(), t0.elapsed().as_secs_f64() * 1e3);
    let peak_qdd = (0..exact.len()).flat_map(|k| exact.qdd(k).to_vec()).fold(0.0f64, |a, b| a.max(b.abs()));
    println!(
        "exact rates: peak |qdd| = {peak_qdd:.1} rad/s^2 (theta = 0 is singular: exact qdd is unbounded as t -> 0)"
    );
    // Fig. 3.7: MAAPE of the Bézier fit of each joint's θ(t) against the fit order.
    println!("MAAPE [rad] per joint by Bezier order (Fig. 3.7):");
    for order in [3, 5, 7, 9, 11, 13] {
        let (_, m) = bezier_rates(&exact, order).expect("fit");
        println!("  order {order:2}: {m:.4?}");
    }
    let (reference, maape) = bezier_rates(&exact, 9).expect("fit");
    println!("Bezier order-9 rates, MAAPE per joint [rad]: {maape:.4?}");
    let g = Vector3::new(0.0, 0.0, -9.81);
    for (label, fraction) in [("exact model", 0.0), ("2 % uncertainty (seed 7)", 0.02)] {
        let (ctrl, cg) = if fraction > 0.0 {
            perturbed_model(&model, &g, fraction, 7, UncertaintyModel::PerLink).expect("model")
        } else {
            (model.clone(), g)
        };
        let sim =
            simulate_computed_torque(&model, &Environment::default(), &ctrl, &cg, &reference, &CtcOptions::default())
                .expect("sim");
        let mut data = Data::new(&model);
        let (mut ej, mut ep, mut tau) = (0.0f64, 0.0f64, [0.0f64; 7]);
        for k in 0..reference.len() {
            for i in 0..7 {
                ej = ej.max((sim.states.q(k)[i] - reference.q(k)[i]).abs());
                tau[i] = tau[i].max(sim.tau[k * 7 + i].abs());
            }
            let p = model.fk_space(&mut data, sim.states.q(k)).expect("fk").translation;
            ep = ep.max((p - samples[k].pose.translation).norm());
        }
        println!(
            "{label}: max joint error {:.3} deg, max tool position error {:.3} mm, peak |tau| {tau:.2?} N m",
            ej.to_degrees(),
            ep * 1e3
        );
    }
}
