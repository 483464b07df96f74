//! `timing` optimal in the plan façade and the retiming of a joint path (issue #18 item 3):
//! durations against TOPP-RA called directly on the same path, every limit re-checked at every
//! stored sample by an independent RNEA call, the desired tool states' chain rule against finite
//! differences of their own poses, the errors (options named, infeasible limits naming the
//! input's time and the joint), and the request documents.

use poe_core::{Data, Environment};
use poe_ik::Robot;
use poe_ik::path::task::Task;
use poe_ik::path::toppra::{JointPath, ToppraOptions, toppra};
use poe_ik::planner::{
    self, Method, PlanError, PlanRequest, RequestError, RetimeChoice, RetimeError, RetimeOptions, RetimeRequest, Timing,
};

const BENT: [f64; 7] = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];

fn line_request(robot: &Robot, duration: f64) -> PlanRequest {
    let task = Task::line(&robot.model, &BENT, [0.6, 0.3, 0.6], None, duration, 0.01).unwrap();
    PlanRequest::new(task, Method::from_choice("nr", false, None).unwrap())
}

fn optimal(o: RetimeOptions) -> Timing {
    Timing::Optimal(o)
}

/// Every stored sample within the limits used (velocity, acceleration from the stored rates,
/// effort by a fresh RNEA call), to 1e-9 relative.
fn assert_within(robot: &Robot, planned: &planner::Planned) {
    let r = planned.metrics.retiming.as_ref().unwrap();
    let t = &planned.plan.trajectory;
    let model = &robot.model;
    let mut data = Data::new(model);
    let env = Environment::default();
    for k in 0..t.len() {
        let tau = model.rnea(&mut data, t.q(k), t.qd(k), t.qdd(k), &env).unwrap().to_vec();
        for j in 0..t.dof {
            assert!(t.qd(k)[j].abs() <= r.limits.velocity[j] * (1.0 + 1e-9), "velocity {k} {j}");
            assert!(t.qdd(k)[j].abs() <= r.limits.acceleration[j] * (1.0 + 1e-9), "acceleration {k} {j}");
            if let Some(e) = &r.limits.effort {
                assert!(tau[j].abs() <= e[j] * (1.0 + 1e-9), "effort {k} {j}: {} > {}", tau[j], e[j]);
            }
        }
    }
    assert!(r.peak_ratios.velocity <= 1.0 + 1e-9 && r.peak_ratios.acceleration <= 1.0 + 1e-9);
}

#[test]
fn an_optimal_plan_is_toppra_on_the_planned_path_then_the_stated_slowdown() {
    let robot = Robot::sawyer();
    let fixed = planner::plan(&robot, &line_request(&robot, 10.0)).unwrap();
    let request = PlanRequest { timing: optimal(RetimeOptions::default()), ..line_request(&robot, 10.0) };
    let planned = planner::plan(&robot, &request).unwrap();
    let r = planned.metrics.retiming.clone().unwrap();
    // TOPP-RA called directly on the fixed plan's positions, with the same limits.
    let path = JointPath::through(&fixed.plan.trajectory.q, 7).unwrap();
    let o = ToppraOptions::from_model(&robot.model, &[10.0; 7], true, [1.0; 3]);
    let direct = toppra(&robot.model, &Environment::default(), &path, &o).unwrap();
    assert!((r.optimal_duration_s - direct.duration()).abs() <= 1e-12 * direct.duration());
    assert_eq!(planned.metrics.timing, "optimal");
    assert_eq!(fixed.metrics.timing, "fixed");
    assert!(fixed.metrics.retiming.is_none());
    // The plan's duration is the jerk stage's, about 5 % over the optimum, far below the 10 s typed.
    let d = planned.plan.metrics.duration_s;
    assert!((d - r.duration_s).abs() < 1e-12 && d < 3.0, "{d}");
    assert!(r.slowdown > 0.0 && r.slowdown < 0.08, "{}", r.slowdown);
    assert_eq!(r.input_duration_s, Some(10.0));
    assert_within(&robot, &planned);
    // Where the path goes is unchanged: same ends, at rest, tool errors of the fixed plan's order.
    let (t, f) = (&planned.plan.trajectory, &fixed.plan.trajectory);
    assert_eq!(t.q(0), f.q(0));
    for (a, b) in t.q(t.len() - 1).iter().zip(f.q(f.len() - 1)) {
        assert!((a - b).abs() < 1e-12);
    }
    assert!(t.qd(0).iter().chain(t.qd(t.len() - 1)).all(|v| v.abs() < 1e-12));
    assert!(planned.plan.metrics.max_position_error_m < fixed.plan.metrics.max_position_error_m + 1e-5);
    // The input's sample count (1001), uniform in time: no short last step (whose Δt would make
    // finite-difference jerks and ROS time stamps meaningless).
    assert_eq!(t.len(), 1001);
    let h = d / 1000.0;
    assert!(t.t.windows(2).all(|w| ((w[1] - w[0]) - h).abs() < 1e-9 * h), "not uniform");
    // Within the limits, or outside them only in position (which no timing changes).
    let v = &planned.metrics.first_limit_violation;
    assert!(v.as_ref().is_none_or(|v| v.quantity == planner::Quantity::Position), "{v:?}");
    // Something binds on every segment; runs cover s from 0 to 1 in order.
    assert_eq!(r.active.first().unwrap().s_from, 0.0);
    assert_eq!(r.active.last().unwrap().s_to, 1.0);
    assert!(r.active.windows(2).all(|w| w[0].s_to == w[1].s_from));
    assert_eq!(planned.plan.metrics.rates.as_ref().unwrap().source, "retimed");
}

#[test]
fn the_desired_states_follow_the_new_clock() {
    let robot = Robot::sawyer();
    let request = PlanRequest { timing: optimal(RetimeOptions::default()), ..line_request(&robot, 10.0) };
    let planned = planner::plan(&robot, &request).unwrap();
    let d = &planned.samples;
    assert_eq!(d.len(), planned.plan.trajectory.len());
    // Central differences of the desired positions against the stored desired linear velocity,
    // and of that velocity against the stored acceleration.
    let mut worst = (0.0f64, 0.0f64);
    let peak = d.iter().map(|s| s.p_dot.norm()).fold(0.0, f64::max);
    let peak_acc = d.iter().map(|s| s.p_ddot.norm()).fold(0.0, f64::max);
    for k in 1..d.len() - 1 {
        let h = d[k + 1].t - d[k - 1].t;
        let v = (d[k + 1].pose.translation - d[k - 1].pose.translation) / h;
        let a = (d[k + 1].p_dot - d[k - 1].p_dot) / h;
        worst.0 = worst.0.max((v - d[k].p_dot).norm() / peak);
        worst.1 = worst.1.max((a - d[k].p_ddot).norm() / peak_acc);
    }
    assert!(peak > 0.1, "the retimed line moves fast: {peak}");
    // Measured: 1.9e-5 and 1.2e-2 (the input's samples are 10 ms apart; h² and h terms).
    assert!(worst.0 < 1e-4 && worst.1 < 2e-2, "{worst:?}");
    // The achieved tool tracks the desired one sample by sample.
    for (s, a) in d.iter().zip(&planned.plan.achieved) {
        assert!((s.pose.translation - a.translation).norm() < 1e-3);
    }
}

#[test]
fn a_jerk_bound_is_met_and_scales_slow_the_motion() {
    let robot = Robot::sawyer();
    let base =
        planner::plan(&robot, &PlanRequest { timing: optimal(RetimeOptions::default()), ..line_request(&robot, 5.0) })
            .unwrap();
    let b = base.metrics.retiming.as_ref().unwrap();
    let bound = b.peak_jerk / 4.0;
    let o = RetimeOptions { max_jerk: Some(bound), ..RetimeOptions::default() };
    let jerk = planner::plan(&robot, &PlanRequest { timing: optimal(o), ..line_request(&robot, 5.0) }).unwrap();
    let j = jerk.metrics.retiming.as_ref().unwrap();
    assert!(j.peak_jerk <= bound && j.max_jerk == Some(bound));
    assert!(jerk.plan.metrics.peak_jerk.iter().all(|p| *p <= bound * (1.0 + 1e-9)));
    assert!(j.duration_s > b.duration_s);
    // Half the velocity and acceleration: the optimum is slower, and the limits used halve.
    let o = RetimeOptions { velocity_scale: 0.5, acceleration_scale: 0.5, ..RetimeOptions::default() };
    let slow = planner::plan(&robot, &PlanRequest { timing: optimal(o), ..line_request(&robot, 5.0) }).unwrap();
    let s = slow.metrics.retiming.as_ref().unwrap();
    assert!(s.optimal_duration_s > 1.3 * b.optimal_duration_s, "{} vs {}", s.optimal_duration_s, b.optimal_duration_s);
    for (x, y) in s.limits.velocity.iter().zip(&b.limits.velocity) {
        assert!((x - 0.5 * y).abs() < 1e-12);
    }
    assert_within(&robot, &slow);
    // Per-joint accelerations are taken as given.
    let per = vec![2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
    let o = RetimeOptions { max_acceleration: per.clone(), ..RetimeOptions::default() };
    let p = planner::plan(&robot, &PlanRequest { timing: optimal(o), ..line_request(&robot, 5.0) }).unwrap();
    assert_eq!(p.metrics.retiming.as_ref().unwrap().limits.acceleration, per);
    assert_within(&robot, &p);
}

#[test]
fn effort_limits_that_gravity_alone_exceeds_name_the_input_time_and_joint() {
    let robot = Robot::sawyer();
    let o = RetimeOptions { effort_scale: 0.05, ..RetimeOptions::default() };
    let e = planner::plan(&robot, &PlanRequest { timing: optimal(o), ..line_request(&robot, 10.0) }).unwrap_err();
    assert!(!e.is_input(), "{e}");
    let PlanError::Retime(RetimeError::Infeasible { t, joint, joint_name, quantity, .. }) = &e else { panic!("{e}") };
    assert_eq!(*quantity, poe_ik::path::toppra::Quantity::Effort);
    let t = t.unwrap();
    assert!((0.0..=10.0).contains(&t), "{t}");
    assert_eq!(joint_name, &robot.joint_names[joint - 1]);
    let msg = e.to_string();
    assert!(msg.contains("s of the input") && msg.contains(joint_name.as_str()) && msg.contains("effort"), "{msg}");
    // Without effort limits the same plan retimes.
    let o = RetimeOptions { effort_scale: 0.05, effort_limits: false, ..RetimeOptions::default() };
    let ok = planner::plan(&robot, &PlanRequest { timing: optimal(o), ..line_request(&robot, 10.0) }).unwrap();
    assert!(ok.metrics.retiming.unwrap().limits.effort.is_none());
}

#[test]
fn options_are_checked_and_named() {
    let robot = Robot::sawyer();
    let bad = |o: RetimeOptions| -> String {
        match planner::plan(&robot, &PlanRequest { timing: optimal(o), ..line_request(&robot, 2.0) }) {
            Err(PlanError::Request(RequestError { argument, .. })) => argument,
            other => panic!("{other:?}"),
        }
    };
    let d = RetimeOptions::default;
    assert_eq!(bad(RetimeOptions { velocity_scale: 0.0, ..d() }), "velocity_scale");
    assert_eq!(bad(RetimeOptions { acceleration_scale: 1.5, ..d() }), "acceleration_scale");
    assert_eq!(bad(RetimeOptions { effort_scale: f64::NAN, ..d() }), "effort_scale");
    assert_eq!(bad(RetimeOptions { max_acceleration: vec![1.0, 2.0], ..d() }), "max_acceleration");
    assert_eq!(bad(RetimeOptions { max_acceleration: vec![f64::NAN], ..d() }), "max_acceleration");
    assert_eq!(bad(RetimeOptions { max_acceleration: vec![-1.0], ..d() }), "max_acceleration");
    assert_eq!(bad(RetimeOptions { grid_points: 1, ..d() }), "grid_points");
    assert_eq!(bad(RetimeOptions { max_jerk: Some(0.0), ..d() }), "max_jerk");
    // A face's choice: options only with "optimal", names checked.
    let some = RetimeChoice { max_jerk: Some(10.0), ..RetimeChoice::default() };
    assert_eq!(Timing::from_choice("fixed", &some).unwrap_err().argument, "max_jerk");
    assert_eq!(Timing::from_choice("fast", &RetimeChoice::default()).unwrap_err().argument, "timing");
    assert_eq!(Timing::from_choice("fixed", &RetimeChoice::default()).unwrap(), Timing::Fixed);
    let Timing::Optimal(o) = Timing::from_choice("optimal", &some).unwrap() else { panic!() };
    assert_eq!(o, RetimeOptions { max_jerk: Some(10.0), ..RetimeOptions::default() });
}

#[test]
fn requests_without_timing_are_fixed_and_optimal_ones_round_trip() {
    let robot = Robot::sawyer();
    let request = line_request(&robot, 2.0);
    let mut doc = serde_json::to_value(&request).unwrap();
    assert_eq!(doc["timing"], serde_json::json!({"kind": "fixed"}));
    doc.as_object_mut().unwrap().remove("timing");
    let back: PlanRequest = serde_json::from_value(doc).unwrap();
    assert_eq!(back.timing, Timing::Fixed);
    let o = RetimeOptions { max_acceleration: vec![4.0], max_jerk: Some(50.0), ..RetimeOptions::default() };
    let request = PlanRequest { timing: optimal(o), ..request };
    let text = serde_json::to_string(&request).unwrap();
    assert_eq!(serde_json::from_str::<PlanRequest>(&text).unwrap(), request);
    let wrong = text.replace("\"max_jerk\"", "\"max_jerks\"");
    assert!(serde_json::from_str::<PlanRequest>(&wrong).unwrap_err().to_string().contains("max_jerks"));
}

#[test]
fn strict_limits_refuse_the_fixed_plan_and_accept_its_optimal_retiming() {
    let robot = Robot::sawyer();
    let fast = PlanRequest { strict_limits: true, ..line_request(&robot, 0.3) };
    assert!(matches!(planner::plan(&robot, &fast), Err(PlanError::LimitsExceeded { .. })));
    let retimed = planner::plan(&robot, &PlanRequest { timing: optimal(RetimeOptions::default()), ..fast }).unwrap();
    assert!(retimed.plan.metrics.within_limits);
    assert!(retimed.plan.metrics.duration_s > 0.3);
}

/// A joint path of the Sawyer: a smooth curve through random-looking but fixed postures.
fn waypoints(n_samples: usize) -> Vec<f64> {
    (0..n_samples)
        .flat_map(|k| {
            let u = k as f64 / (n_samples - 1) as f64;
            (0..7)
                .map(move |j| BENT[j] + 0.6 * (u * (1.0 + j as f64 * 0.3)).sin() * if j % 2 == 0 { 1.0 } else { -0.5 })
        })
        .collect()
}

#[test]
fn a_joint_path_retimes_with_or_without_times() {
    let robot = Robot::sawyer();
    let q = waypoints(50);
    let plain = planner::retime(&robot, &RetimeRequest::new(q.clone(), None)).unwrap();
    assert_eq!(plain.metrics.method, "retime");
    assert_eq!(plain.metrics.timing, "optimal");
    let r = plain.metrics.retiming.as_ref().unwrap();
    assert_eq!(r.input_duration_s, None);
    assert_within(&robot, &plain);
    // The stored positions at the start and the end are the waypoints'.
    let t = &plain.plan.trajectory;
    assert_eq!(t.q(0), &q[..7]);
    assert!(t.q(t.len() - 1).iter().zip(&q[q.len() - 7..]).all(|(a, b)| (a - b).abs() < 1e-12));
    // Times change only what is reported, not the motion.
    let times: Vec<f64> = (0..50).map(|k| 0.1 * k as f64).collect();
    let timed = planner::retime(&robot, &RetimeRequest::new(q.clone(), Some(times))).unwrap();
    assert_eq!(timed.plan.trajectory, plain.plan.trajectory);
    assert_eq!(timed.metrics.retiming.as_ref().unwrap().input_duration_s, Some(4.9));
    // The spline between waypoints stays near the tool poses of the waypoints.
    assert!(plain.plan.metrics.max_position_error_m < 2e-4, "{}", plain.plan.metrics.max_position_error_m);
}

#[test]
fn bad_joint_paths_are_named() {
    let robot = Robot::sawyer();
    let arg = |req: RetimeRequest| match planner::retime(&robot, &req) {
        Err(PlanError::Request(e)) => e.argument,
        other => panic!("{other:?}"),
    };
    assert_eq!(arg(RetimeRequest::new(vec![0.0; 13], None)), "q_path");
    assert_eq!(arg(RetimeRequest::new(vec![0.0; 7], None)), "q_path");
    let mut q = waypoints(5);
    q[9] = f64::NAN;
    assert_eq!(arg(RetimeRequest::new(q, None)), "q_path");
    assert_eq!(arg(RetimeRequest::new(waypoints(5), Some(vec![0.0, 1.0, 1.0, 2.0, 3.0]))), "times");
    assert_eq!(arg(RetimeRequest::new(waypoints(5), Some(vec![0.0, 1.0]))), "times");
    let mut req = RetimeRequest::new(waypoints(5), None);
    req.options.velocity_scale = 2.0;
    assert_eq!(arg(req), "velocity_scale");
    // A path that does not move is an input error of the retiming.
    let still = planner::retime(&robot, &RetimeRequest::new(BENT.repeat(4), None)).unwrap_err();
    assert!(still.is_input() && still.to_string().contains("does not move"), "{still}");
}
