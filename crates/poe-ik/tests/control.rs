//! Closed- and open-loop simulation: computed torque tracks exactly with an exact model, the
//! thesis's closed-loop case is reproduced, uncertainty is seeded and bounded, and the open-loop
//! run is poe-core's RK4 integration of the zero-torque arm.

use nalgebra::{Matrix4, Vector3};
use poe_core::{Data, Environment, Model, Pose, robots};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::cartesian::TaskSample;
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::profiles::bezier_rates;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;
use poe_ik::sim::CtcOptions;
use poe_ik::sim::UncertaintyModel;
use poe_ik::sim::perturbed_model;
use poe_ik::sim::simulate_computed_torque;
use poe_ik::sim::simulate_open_loop;

const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);
const BENT: [f64; 7] = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];

/// (max joint error [deg], max tool position error [m]) of a simulation against its reference.
fn errors(model: &Model, sim: &JointTrajectory, reference: &JointTrajectory, samples: &[TaskSample]) -> (f64, f64) {
    let mut data = Data::new(model);
    let (mut ej, mut ep) = (0.0f64, 0.0f64);
    for k in 0..reference.len() {
        for i in 0..model.dof() {
            ej = ej.max((sim.q(k)[i] - reference.q(k)[i]).abs());
        }
        let p = model.fk_space(&mut data, sim.q(k)).unwrap().translation;
        ep = ep.max((p - samples[k].pose.translation).norm());
    }
    (ej.to_degrees(), ep)
}

fn bent_line(model: &Model) -> (JointTrajectory, Vec<TaskSample>) {
    let a = model.fk_space(&mut Data::new(model), &BENT).unwrap();
    let b = Pose::new(a.rotation, a.translation + Vector3::new(-0.2, 0.15, 0.2));
    let traj = CartesianTrajectory::line(&a, &b, 5.0, TimeScaling::Quintic);
    track(model, &traj, &sample_times(5.0, 0.01).unwrap(), &BENT, &TrackingOptions::default()).unwrap()
}

/// The dissertation's closed-loop case: from M_s7 (Eq. 3.16, θ = 0) along a straight line to
/// T(t_f = 10) of Eq. 3.17, dt = 0.01, quintic scaling.
fn thesis_case(model: &Model) -> (JointTrajectory, Vec<TaskSample>) {
    #[rustfmt::skip]
    let m = Matrix4::new(-0.8192, 0.0, 0.5736, 0.6001, 0.0, -1.0, 0.0, 0.1517, 0.5736, 0.0, 0.8192, 1.0584, 0.0, 0.0, 0.0, 1.0);
    let end = Pose::from_matrix_unchecked(&m);
    // The printed matrix is orthonormal to 4 d.p.; project it onto SO(3).
    let end = Pose::new(poe_core::so3::project_to_so3(&end.rotation).unwrap(), end.translation);
    let traj = CartesianTrajectory::line(model.tool_home(), &end, 10.0, TimeScaling::Quintic);
    track(model, &traj, &sample_times(10.0, 0.01).unwrap(), &[0.0; 7], &TrackingOptions::default()).unwrap()
}

#[test]
fn computed_torque_with_an_exact_model_tracks_exact_references() {
    // With exact θ̈_d the closed loop is e'' + k_d e' + k_p e + k_i ∫e = 0 from e(0) = 0: only the
    // zero-order hold of τ over each 10 ms control period disturbs it (measured 0.041°, 0.12 mm).
    let model = robots::sawyer();
    let (reference, samples) = bent_line(&model);
    let sim = simulate_computed_torque(&model, &Environment::default(), &model, &G, &reference, &CtcOptions::default())
        .unwrap();
    let (ej, ep) = errors(&model, &sim.states, &reference, &samples);
    assert!(ej < 0.08 && ep < 2.5e-4, "joint {ej}°, position {ep} m");
    assert_eq!(sim.tau.len(), reference.len() * 7);
}

#[test]
fn thesis_closed_loop_case_is_reproduced() {
    // Thesis (Figs. 3.11-3.12): max joint error 0.2°, position errors ~2 mm peaking at 6 mm.
    // θ = 0 is singular (the arm is stretched), so exact θ̈_d is unbounded as t → 0; the thesis
    // differentiates Bézier fits of θ(t) (§3.2.4), and so do we here (order 9). Measured:
    // 0.17° and 0.26 mm.
    let model = robots::sawyer();
    let (exact, samples) = thesis_case(&model);
    let (reference, maape) = bezier_rates(&exact, 9).unwrap();
    assert!(maape.iter().all(|m| *m < 0.05), "{maape:?}");
    let sim = simulate_computed_torque(&model, &Environment::default(), &model, &G, &reference, &CtcOptions::default())
        .unwrap();
    let (ej, ep) = errors(&model, &sim.states, &reference, &samples);
    assert!(ej < 0.3 && ep < 1e-3, "joint {ej}°, position {ep} m");
    // The plan itself meets the IK tolerance everywhere.
    let mut data = Data::new(&model);
    for k in 0..exact.len() {
        let p = model.fk_space(&mut data, exact.q(k)).unwrap().translation;
        assert!((p - samples[k].pose.translation).norm() < 1.001e-6);
    }
}

#[test]
fn uncertainty_is_seeded_bounded_and_hurts_the_light_wrist_most() {
    let model = robots::sawyer();
    let (a, ga) = perturbed_model(&model, &G, 0.02, 3, UncertaintyModel::Chained).unwrap();
    let (b, _) = perturbed_model(&model, &G, 0.02, 3, UncertaintyModel::Chained).unwrap();
    let (c, gc) = perturbed_model(&model, &G, 0.02, 4, UncertaintyModel::Chained).unwrap();
    assert_eq!(a.links()[3].cg_home, b.links()[3].cg_home);
    assert_ne!(a.links()[3].cg_home, c.links()[3].cg_home);
    assert!(ga != gc && (ga - G).norm() <= 0.02 * G.norm() + 1e-12);
    for i in 0..=7 {
        let (p, q) = (model.relative_cg_home(i).translation, a.relative_cg_home(i).translation);
        for k in 0..3 {
            assert!((q[k] - p[k]).abs() <= 0.02 * p[k].abs() + 1e-12, "frame {i} axis {k}");
        }
    }
    let (reference, samples) = bent_line(&model);
    let exact =
        simulate_computed_torque(&model, &Environment::default(), &model, &G, &reference, &CtcOptions::default())
            .unwrap();
    let perturbed =
        simulate_computed_torque(&model, &Environment::default(), &a, &ga, &reference, &CtcOptions::default()).unwrap();
    let (e0, _) = errors(&model, &exact.states, &reference, &samples);
    let (e1, p1) = errors(&model, &perturbed.states, &reference, &samples);
    assert!(e1 > 10.0 * e0, "{e0}° vs {e1}°");
    // A 2 % error in where the controller thinks the link-7 CG is becomes a gravity torque it
    // does not cancel on the 3.6e-4 kg·m² wrist, so joint 7 errs by degrees while the tool stays
    // within centimetres (the thesis: "errors are the largest for the joints closest to the
    // end-effector").
    assert!(e1 < 45.0 && p1 < 0.03, "{e1}°, {p1} m");
}

#[test]
fn open_loop_is_rk4_of_the_zero_torque_arm() {
    // §3.1.2: θ(0) = 0, τ = 0, η = 0.05, 10 s at 0.01 s: joint 2 falls toward +90°.
    let model = robots::sawyer();
    let env = Environment { friction: 0.05, ..Environment::default() };
    let times = sample_times(10.0, 0.01).unwrap();
    let sim = simulate_open_loop(&model, &env, &[0.0; 7], &[0.0; 7], &[0.0; 7], &times, 1).unwrap();
    let mut data = Data::new(&model);
    let (mut q, mut qd) = ([0.0; 7], [0.0; 7]);
    for k in 1..times.len() {
        model.rk4_step(&mut data, &mut q, &mut qd, &[0.0; 7], &env, times[k] - times[k - 1]).unwrap();
        assert_eq!(sim.states.q(k), &q[..], "sample {k}");
    }
    assert!(sim.states.q(500)[1] > 0.5);
}

#[test]
fn a_failing_simulation_names_the_sample_and_keeps_what_ran() {
    let model = robots::sawyer();
    let (mut reference, _) = bent_line(&model);
    reference.qdd[5 * 7 + 2] = f64::NAN;
    let err = simulate_computed_torque(
        &model,
        &Environment::default(),
        &model,
        &G,
        &reference,
        &CtcOptions { substeps: 1, ..CtcOptions::default() },
    )
    .unwrap_err();
    assert_eq!(err.step, 5);
    assert_eq!(err.partial.states.len(), 5);
    assert!(err.to_string().starts_with("at sample 5 (t = 0.050 s)"), "{err}");
}

/// #17 item 3: the dissertation's closed-loop case as `poe simulate --controller ctc` runs it with
/// no flags — the NR plan of assets/paths/thesis_line.toml from the singular θ = 0, its rates made
/// consistent by the plan's spline stage — tracks to the thesis's bounds (Fig. 3.11–3.12: joint
/// errors ≤ 0.2°, tool ≤ 6 mm) with reference torques within the effort limits. Before the stage
/// the references were the unbounded exact rates at θ = 0: 333° and 1.28 m.
#[test]
fn the_thesis_closed_loop_case_tracks_to_its_bounds_by_default() {
    use poe_ik::Robot;
    use poe_ik::planner::{self, Controller, SimReference, SimRequest};
    let robot = Robot::sawyer();
    let file = format!("{}/../../assets/paths/thesis_line.toml", env!("CARGO_MANIFEST_DIR"));
    let task = poe_io::task::read(std::path::Path::new(&file), &robot.model).unwrap();
    let s = planner::simulate(&robot, &SimRequest::new(Controller::Ctc, SimReference::Task { task })).unwrap();
    let m = &s.metrics;
    assert!(m.max_joint_error_deg <= 0.2, "{}", m.max_joint_error_deg);
    assert!(m.max_position_error_m <= 6e-3, "{}", m.max_position_error_m);
    let plan = m.plan.as_ref().unwrap();
    assert_eq!(plan.rates.as_ref().unwrap().source, "spline");
    assert!(
        plan.peak_torque_ratio < 1.0 && m.max_torque_ratio < 1.0,
        "{} {}",
        plan.peak_torque_ratio,
        m.max_torque_ratio
    );
}

/// The thesis's closed-loop case with the ±2 % uncertainty, `seed`, `rule` and `start`, through the
/// façade as `poe simulate --controller ctc --uncertainty 0.02` runs it.
fn thesis_with_uncertainty(
    seed: u64,
    rule: UncertaintyModel,
    start: poe_ik::sim::IntegralStart,
) -> poe_ik::planner::SimMetrics {
    use poe_ik::Robot;
    use poe_ik::planner::{self, Controller, SimReference, SimRequest};
    let robot = Robot::sawyer();
    let file = format!("{}/../../assets/paths/thesis_line.toml", env!("CARGO_MANIFEST_DIR"));
    let task = poe_io::task::read(std::path::Path::new(&file), &robot.model).unwrap();
    let mut request = SimRequest::new(Controller::Ctc, SimReference::Task { task });
    (request.uncertainty, request.seed, request.uncertainty_model, request.integral_start) = (0.02, seed, rule, start);
    planner::simulate(&robot, &request).unwrap().metrics
}

/// #17 target: with the ±2 % uncertainty every seed 1–10 keeps the tool within 10 mm with
/// reference torques within the effort limits, on the defaults (per-link perturbation, settled
/// integral). Each default matters: the chained composition with a zero integral start (what
/// `--uncertainty 0.02` did before) left 10 mm on seeds 1, 3, 5, 8 and 10 (34.9 mm on seed 8).
#[test]
fn the_thesis_closed_loop_case_with_uncertainty_keeps_the_tool_within_10_mm() {
    use poe_ik::sim::IntegralStart;
    for seed in 1..=10 {
        let m = thesis_with_uncertainty(seed, UncertaintyModel::PerLink, IntegralStart::Settled);
        assert!(m.max_position_error_m <= 10e-3, "seed {seed}: {} m", m.max_position_error_m);
        let plan = m.plan.as_ref().unwrap();
        assert!(plan.peak_torque_ratio < 1.0, "seed {seed}: {}", plan.peak_torque_ratio);
        assert_eq!((m.uncertainty_model, m.integral_start), (Some("per-link"), Some("settled")));
    }
    let old = thesis_with_uncertainty(8, UncertaintyModel::Chained, IntegralStart::Zero);
    assert!(old.max_position_error_m > 30e-3, "{}", old.max_position_error_m);
    let chained = thesis_with_uncertainty(8, UncertaintyModel::Chained, IntegralStart::Settled);
    let cold = thesis_with_uncertainty(8, UncertaintyModel::PerLink, IntegralStart::Zero);
    assert!(chained.max_position_error_m > 10e-3 && cold.max_position_error_m > 10e-3);
}

/// The per-link rule moves each CG frame from its parent's *true* CG frame by the same u the
/// chained rule draws (one seed, one set of draws), so only the composition differs; chained
/// errors accumulate down the chain.
#[test]
fn the_two_uncertainty_rules_draw_the_same_changes_and_differ_in_composition() {
    let model = robots::sawyer();
    let (chained, gc) = perturbed_model(&model, &G, 0.02, 5, UncertaintyModel::Chained).unwrap();
    let (local, gl) = perturbed_model(&model, &G, 0.02, 5, UncertaintyModel::PerLink).unwrap();
    assert_eq!(gc, gl);
    let true_cg = |i: usize| if i == 0 { Pose::IDENTITY } else { model.links()[i - 1].cg_home };
    let (mut far_chained, mut far_local) = (0.0f64, 0.0f64);
    for i in 0..7 {
        let rel_true = model.relative_cg_home(i).translation;
        let rel_local = true_cg(i).inv_mul(&local.links()[i].cg_home).translation;
        let rel_chained = chained.relative_cg_home(i).translation;
        for c in 0..3 {
            assert!((rel_local[c] - rel_chained[c]).abs() < 1e-15, "link {i} axis {c}");
            assert!((rel_local[c] - rel_true[c]).abs() <= 0.02 * rel_true[c].abs() + 1e-15);
        }
        let moved = |m: &Model| (m.links()[i].cg_home.translation - model.links()[i].cg_home.translation).norm();
        let bound = 0.02 * rel_true.abs().sum();
        assert!(moved(&local) <= bound + 1e-15, "link {i}");
        far_chained = far_chained.max(moved(&chained));
        far_local = far_local.max(moved(&local));
    }
    assert!(far_chained > 2.0 * far_local, "{far_chained} vs {far_local}");
}

/// A settled integral makes the controller's first torque the plant's inverse dynamics of the
/// reference's first sample: the perturbed controller starts the plant on θ̈_d(0), a zero
/// integral does not; with an exact model both starts agree.
#[test]
fn a_settled_integral_starts_the_plant_on_the_reference() {
    use poe_ik::sim::IntegralStart;
    let model = robots::sawyer();
    let (reference, _) = bent_line(&model);
    let (ctrl, g) = perturbed_model(&model, &G, 0.02, 8, UncertaintyModel::PerLink).unwrap();
    let env = Environment::default();
    let run = |c: &Model, g: &Vector3<f64>, integral_start| {
        let o = CtcOptions { integral_start, ..CtcOptions::default() };
        simulate_computed_torque(&model, &env, c, g, &reference, &o).unwrap()
    };
    let gap = |s: &poe_ik::sim::Simulation| {
        (0..7).map(|i| (s.states.qdd(0)[i] - reference.qdd(0)[i]).abs()).fold(0.0, f64::max)
    };
    let (settled, zero) = (run(&ctrl, &g, IntegralStart::Settled), run(&ctrl, &g, IntegralStart::Zero));
    assert!(gap(&settled) < 1e-9, "{}", gap(&settled));
    assert!(gap(&zero) > 1e-2, "{}", gap(&zero));
    let (a, b) = (run(&model, &G, IntegralStart::Settled), run(&model, &G, IntegralStart::Zero));
    let d = (0..a.states.q.len()).map(|k| (a.states.q[k] - b.states.q[k]).abs()).fold(0.0, f64::max);
    assert!(d < 1e-12, "{d}");
}
