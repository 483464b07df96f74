//! Plans: torques by RNEA, metrics against the task and the limits, the CSV layout, and the NR
//! pipeline `plan_nr` with its errors.

use nalgebra::Vector3;
use poe_core::{Data, Environment, Pose, robots};
use poe_ik::ik::tracking::TrackingError;
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::profiles::bezier_rates;
use poe_ik::path::task::Task;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;
use poe_ik::plan::FinishError;
use poe_ik::plan::NrOptions;
use poe_ik::plan::Plan;
use poe_ik::plan::Solved;
use poe_ik::plan::first_non_finite;
use poe_ik::planners::nr::plan_nr;
use std::time::Instant;

const BENT: [f64; 7] = [0.0, -0.4, 0.0, 0.9, 0.0, -0.5, 0.0];

fn plan(duration: f64) -> Plan {
    let model = robots::sawyer();
    let a = model.fk_space(&mut Data::new(&model), &BENT).unwrap();
    let b = Pose::new(a.rotation, a.translation + Vector3::new(-0.2, 0.15, 0.2));
    let traj = CartesianTrajectory::line(&a, &b, duration, TimeScaling::Quintic);
    let (jt, samples) =
        track(&model, &traj, &sample_times(duration, 0.01).unwrap(), &BENT, &TrackingOptions::default()).unwrap();
    let names = model.joints().iter().map(|j| j.name.to_string()).collect();
    Plan::evaluate(
        &model,
        poe_ik::plan::Label { method: "nr", joint_names: names, compute_time_s: 0.0 },
        jt,
        &samples,
        &Environment::default(),
        true,
    )
    .unwrap()
}

#[test]
fn metrics_are_computed_from_the_plan() {
    let model = robots::sawyer();
    let p = plan(5.0);
    let m = &p.metrics;
    assert_eq!(m.samples, 501);
    assert_eq!(m.duration_s, 5.0);
    assert!(m.max_position_error_m <= 1e-6 && m.mean_position_error_m <= m.max_position_error_m);
    assert!(m.max_orientation_error_rad.unwrap() <= 1e-6);
    // Torques are RNEA of the plan's states.
    let mut data = Data::new(&model);
    let k = 250;
    let t = p.trajectory.q(k);
    let tau = model.rnea(&mut data, t, p.trajectory.qd(k), p.trajectory.qdd(k), &Environment::default()).unwrap();
    assert_eq!(tau, p.tau(k));
    // Peaks and ratios.
    let peak1 = (0..m.samples).map(|k| p.tau(k)[1].abs()).fold(0.0, f64::max);
    assert_eq!(m.peak_torque[1], peak1);
    assert!(
        (m.peak_torque_ratio - (0..7).map(|i| m.peak_torque[i] / model.joints()[i].limits.effort).fold(0.0, f64::max))
            .abs()
            < 1e-15
    );
    assert!(m.within_limits);
    // A faster plan needs more speed.
    assert!(plan(1.0).metrics.peak_speed_ratio > 4.0 * m.peak_speed_ratio);
}

#[test]
fn csv_has_the_documented_layout() {
    let p = plan(1.0);
    let mut out = Vec::new();
    poe_io::csv::write_plan(&p, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let expected: Vec<String> = std::iter::once("t".to_string())
        .chain(["q", "qd", "qdd", "tau"].iter().flat_map(|p| (1..=7).map(move |i| format!("{p}{i}"))))
        .chain(["x", "y", "z"].map(String::from))
        .collect();
    assert_eq!(header, expected.join(","));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 101);
    assert!(rows.iter().all(|r| r.len() == 1 + 4 * 7 + 3));
    assert_eq!(rows[100][0], 1.0);
    assert_eq!(rows[37][1..8], *p.trajectory.q(37));
    let last = p.achieved[100].translation;
    assert_eq!(rows[100][29..32], [last.x, last.y, last.z]);
}

/// A 1 s line from the bent posture, as a task (101 samples).
fn line_task(to_offset: [f64; 3]) -> (poe_core::Model, Task) {
    let model = robots::sawyer();
    let a = model.fk_space(&mut Data::new(&model), &BENT).unwrap().translation;
    let to = [a.x + to_offset[0], a.y + to_offset[1], a.z + to_offset[2]];
    let task = Task::line(&model, &BENT, to, None, 1.0, 0.01).unwrap();
    (model, task)
}

fn names(model: &poe_core::Model) -> Vec<String> {
    model.joints().iter().map(|j| j.name.to_string()).collect()
}

/// plan_nr is track → (Bézier rates) → Plan::evaluate, with nothing else changed.
#[test]
fn plan_nr_is_tracking_then_rates_then_evaluation() {
    let (model, task) = line_task([-0.2, 0.15, 0.2]);
    let env = Environment::default();
    let tracking = TrackingOptions::default();
    let (jt, samples) = track(&model, &task.trajectory, &task.times, &task.start_joints, &tracking).unwrap();
    let by_hand = Plan::evaluate(
        &model,
        poe_ik::plan::Label { method: "nr", joint_names: names(&model), compute_time_s: 0.0 },
        jt.clone(),
        &samples,
        &env,
        true,
    )
    .unwrap();

    let exact = plan_nr(&model, names(&model), &task, &env, &NrOptions::default()).unwrap();
    assert_eq!(exact.bezier_maape, None);
    assert_eq!(exact.samples, samples);
    let mut plan = exact.plan;
    assert!(plan.metrics.compute_time_s > 0.0);
    plan.metrics.compute_time_s = 0.0;
    // Away from singularities NR's exact rates are the positions' derivatives and are kept.
    assert_eq!(plan.metrics.rates.take().map(|r| r.source), Some("method"));
    assert_eq!(plan, by_hand);
    assert!(plan.metrics.max_position_error_m <= 1e-6);

    let opts = NrOptions { tracking, bezier_order: Some(7) };
    let fitted = plan_nr(&model, names(&model), &task, &env, &opts).unwrap();
    let (rates, maape) = bezier_rates(&jt, 7).unwrap();
    assert_eq!(fitted.bezier_maape.as_deref(), Some(&maape[..]));
    assert_eq!(fitted.plan.trajectory, rates);
    assert_eq!(fitted.plan.method, "nr");
    // A different environment gives different torques on the same motion.
    let heavy = Environment { gravity: Vector3::new(0.0, 0.0, -20.0), ..Environment::default() };
    let other = plan_nr(&model, names(&model), &task, &heavy, &NrOptions::default()).unwrap();
    assert_eq!(other.plan.trajectory, plan.trajectory);
    assert_ne!(other.plan.tau, plan.tau);
}

#[test]
fn plan_nr_errors_say_what_failed_and_keep_the_partial_plan() {
    let env = Environment::default();
    let opts = NrOptions::default();
    // Out of reach: tracking stops at a sample (here a configuration jump as the arm stretches
    // out); bad input it is not.
    let (model, task) = line_task([1.5, 0.0, 0.0]);
    let e = plan_nr(&model, names(&model), &task, &env, &opts).unwrap_err();
    assert!(matches!(e, FinishError::Tracking(TrackingError::Ik { .. } | TrackingError::Jump { .. })), "{e}");
    assert!(!e.is_input());
    let k = e.partial().unwrap().len();
    assert!(k > 0 && e.to_string().contains(&format!(" at sample {k} (t = ")), "{e}");

    // Start joints of the wrong length: bad input, no partial plan.
    let (model, mut task) = line_task([-0.1, 0.0, 0.0]);
    task.start_joints.truncate(3);
    let e = plan_nr(&model, names(&model), &task, &env, &opts).unwrap_err();
    assert!(matches!(e, FinishError::Tracking(TrackingError::Input(_))) && e.is_input(), "{e:?}");
    assert!(e.partial().is_none() && e.to_string().starts_with("start joints: "), "{e}");

    // A Bézier order the samples cannot support.
    let (model, task) = line_task([-0.1, 0.0, 0.0]);
    let short = Task { times: task.times[..5].to_vec(), ..task };
    let e = plan_nr(&model, names(&model), &short, &env, &NrOptions { bezier_order: Some(9), ..opts }).unwrap_err();
    assert!(matches!(e, FinishError::Bezier { order: 9, .. }) && e.is_input(), "{e:?}");
    assert_eq!(
        e.to_string(),
        "Bézier order 9: an order-9 fit needs at least 10 samples (one per control point), got 5"
    );
}

/// The checks after the rates. A method's non-finite or absurd θ̇ (a singularity) at a sample
/// of a finite path is replaced by the derivatives of the positions, the report naming the
/// sample; with no spline to fit (a single sample), non-finite θ̇ and non-finite torques stop
/// the plan at the bad sample.
#[test]
fn non_finite_rates_and_torques_are_refused_at_their_sample() {
    let (model, task) = line_task([-0.2, 0.15, 0.2]);
    let env = Environment::default();
    let (jt, samples) =
        track(&model, &task.trajectory, &task.times, &task.start_joints, &TrackingOptions::default()).unwrap();
    let solved = |jt: JointTrajectory| Solved { trajectory: jt, samples: samples.clone(), orientation_tracked: true };

    for bad_value in [f64::NAN, 1e200] {
        let mut bad = jt.clone();
        bad.qd[40 * 7 + 3] = bad_value;
        let ok = solved(bad).finish(&model, "nr", names(&model), &env, None, Instant::now()).unwrap();
        let r = ok.plan.metrics.rates.as_ref().unwrap();
        assert_eq!(r.source, "spline");
        assert_eq!((r.mismatch_at.unwrap().sample, r.mismatch_at.unwrap().joint), (40, Some(4)), "{r:?}");
        assert!(r.note.as_deref().unwrap().contains("sample 40"), "{r:?}");
        assert!((ok.plan.trajectory.qd(40)[3] - jt.qd(40)[3]).abs() < 1e-3 * jt.qd(40)[3].abs().max(1e-3));
    }

    let one = |qd: f64| {
        let mut t = JointTrajectory::new(7);
        let mut rates = jt.qd(40).to_vec();
        rates[3] = qd;
        t.push(jt.t[40], jt.q(40), &rates, jt.qdd(40));
        Solved { trajectory: t, samples: vec![samples[40]], orientation_tracked: true }
    };
    let e = one(f64::NAN).finish(&model, "nr", names(&model), &env, None, Instant::now()).unwrap_err();
    assert!(matches!(e, FinishError::NonFiniteRates { sample: 0, what: "θ̇", .. }), "{e:?}");
    assert_eq!(e.partial().unwrap().len(), 0);
    assert_eq!(e.to_string(), "θ̇ is not finite at sample 0 (t = 0.400 s); the path passes through a singularity");

    // Finite but huge rates: RNEA's velocity products overflow to ±∞.
    let e = one(1e200).finish(&model, "nr", names(&model), &env, None, Instant::now()).unwrap_err();
    assert!(matches!(e, FinishError::NonFiniteTorque { sample: 0, .. }), "{e:?}");
    assert_eq!(e.to_string(), "the torque is not finite at sample 0 (t = 0.400 s)");

    // The good trajectory, under another method's label.
    let ok = solved(jt).finish(&model, "si-poe", names(&model), &env, None, Instant::now()).unwrap();
    assert_eq!(ok.plan.method, "si-poe");
}

#[test]
fn non_finite_samples_are_found() {
    let mut traj = JointTrajectory::new(2);
    traj.push(0.0, &[0.0, 0.0], &[0.0, 0.0], &[0.0, 0.0]);
    traj.push(0.1, &[0.0, 0.0], &[0.0, f64::NAN], &[0.0, 0.0]);
    assert_eq!(first_non_finite(&traj, None), Some((1, "θ̇")));
    let tau = [0.0, f64::INFINITY, 0.0, 0.0];
    assert_eq!(first_non_finite(&traj, Some(&tau)), Some((0, "τ")));
    traj.q[2] = f64::NEG_INFINITY;
    assert_eq!(first_non_finite(&traj, None), Some((1, "θ")));
}
