//! Plans outside the joint limits (#17 item 4) and saturated actuators (#17 item 3):
//! [`planner::first_violation`] against a brute-force scan of the stored θ, θ̇, τ and against
//! `within_limits`, the requests' `strict_limits` refusing exactly those plans, and
//! `SimRequest::saturate` clipping the applied torque to the effort limits (and changing nothing
//! when the torque stays within them).

use poe_core::Environment;
use poe_ik::Robot;
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::task::Task;
use poe_ik::plan::{Label, Plan};
use poe_ik::planner::{
    self, Controller, Method, PlanError, PlanRequest, Quantity, SimError, SimReference, SimRequest, first_violation,
};

const BENT: [f64; 7] = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];

/// The line of the README's examples from a bent start over `duration` s, dt 10 ms.
fn line(robot: &Robot, duration: f64) -> Task {
    Task::line(&robot.model, &BENT, [0.6, 0.3, 0.6], None, duration, 0.01).unwrap()
}

fn nr_request(robot: &Robot, duration: f64) -> PlanRequest {
    PlanRequest::new(line(robot, duration), Method::from_choice("nr", false, None).unwrap())
}

/// The first (sample, joint, quantity) outside the limits by a direct scan, in the documented
/// order (samples, then joints, then position, velocity, effort).
fn brute_force(robot: &Robot, plan: &Plan) -> Option<(usize, usize, Quantity)> {
    let t = &plan.trajectory;
    let n = t.dof;
    for k in 0..t.len() {
        for (i, j) in robot.model.joints().iter().enumerate() {
            let l = &j.limits;
            if !(l.lower..=l.upper).contains(&t.q(k)[i]) {
                return Some((k, i + 1, Quantity::Position));
            }
            if t.qd(k)[i].abs() > l.velocity {
                return Some((k, i + 1, Quantity::Velocity));
            }
            if plan.tau[k * n + i].abs() > l.effort {
                return Some((k, i + 1, Quantity::Effort));
            }
        }
    }
    None
}

#[test]
fn a_fast_line_exceeds_the_velocity_limit_first_where_a_scan_finds_it() {
    let robot = Robot::sawyer();
    let planned = planner::plan(&robot, &nr_request(&robot, 0.5)).unwrap();
    let m = &planned.metrics;
    assert!(!m.plan.within_limits);
    let v = m.first_limit_violation.clone().expect("a 0.5 s line is too fast for the Sawyer");
    assert_eq!(Some((v.sample, v.joint, v.quantity)), brute_force(&robot, &planned.plan));
    // The numbers are the plan's own: its θ̇ at that sample, the model's limit.
    let traj = &planned.plan.trajectory;
    assert_eq!(v.quantity, Quantity::Velocity);
    assert_eq!(v.value, traj.qd(v.sample)[v.joint - 1].abs());
    assert_eq!(v.limit, robot.model.joints()[v.joint - 1].limits.velocity);
    assert!(v.value > v.limit && v.sample > 0, "{v:?}");
    assert_eq!(
        (v.t, v.unit, v.joint_name.as_str()),
        (traj.t[v.sample], "rad/s", robot.joint_names[v.joint - 1].as_str())
    );
    let text = v.to_string();
    for part in [format!("joint {}", v.joint), "velocity".into(), format!("(sample {})", v.sample), "rad/s".into()] {
        assert!(text.contains(&part), "{text:?} lacks {part:?}");
    }
    // The JSON names every field.
    let json = m.to_json();
    let j = &json["first_limit_violation"];
    assert_eq!((j["sample"].as_u64(), j["quantity"].as_str()), (Some(v.sample as u64), Some("velocity")));
    for key in ["t", "joint", "joint_name", "value", "limit", "unit"] {
        assert!(!j[key].is_null(), "{key} missing in {j}");
    }
}

#[test]
fn a_slow_line_has_no_violation_and_strict_limits_changes_nothing() {
    let robot = Robot::sawyer();
    let request = nr_request(&robot, 4.0);
    let loose = planner::plan(&robot, &request).unwrap();
    assert!(loose.metrics.plan.within_limits);
    assert_eq!(loose.metrics.first_limit_violation, None);
    assert_eq!(loose.metrics.to_json()["first_limit_violation"], serde_json::Value::Null);
    let strict = planner::plan(&robot, &PlanRequest { strict_limits: true, ..request }).unwrap();
    assert_eq!(strict.plan.trajectory, loose.plan.trajectory);
    assert_eq!(strict.plan.tau, loose.plan.tau);
}

#[test]
fn strict_limits_refuses_the_plan_naming_the_same_violation() {
    let robot = Robot::sawyer();
    let request = nr_request(&robot, 0.5);
    let expected = planner::plan(&robot, &request).unwrap().metrics.first_limit_violation.unwrap();
    let e = planner::plan(&robot, &PlanRequest { strict_limits: true, ..request }).unwrap_err();
    let PlanError::LimitsExceeded { violation, plan } = &e else { panic!("expected LimitsExceeded, got {e:?}") };
    assert_eq!(violation, &expected);
    assert!(!e.is_input(), "an over-limit plan is infeasible, not bad input");
    let (sample, t, reason, partial) = e.at_sample().unwrap();
    assert_eq!((sample, t, reason), (expected.sample, expected.t, "limits_exceeded"));
    assert_eq!(partial.len(), plan.trajectory.len());
    assert!(e.to_string().contains(&expected.to_string()), "{e}");
}

/// A hand-made three-sample plan of joint values, rates and accelerations for `first_violation`'s
/// position and effort cases (NR keeps to the position limits on its own).
fn plan_of(robot: &Robot, q: &[[f64; 7]; 3], qdd: &[[f64; 7]; 3]) -> Plan {
    let mut t = JointTrajectory::new(7);
    for k in 0..3 {
        t.push(k as f64 * 0.1, &q[k], &[0.0; 7], &qdd[k]);
    }
    let model = &robot.model;
    let samples = poe_ik::path::cartesian::CartesianTrajectory::line(
        &model.fk_space(&mut poe_core::Data::new(model), &BENT).unwrap(),
        &model.fk_space(&mut poe_core::Data::new(model), &BENT).unwrap(),
        0.2,
        poe_ik::path::time_scaling::TimeScaling::Quintic,
    )
    .sample_times(&t.t);
    let label = Label { method: "test", joint_names: robot.joint_names.clone(), compute_time_s: 0.0 };
    Plan::evaluate(model, label, t, &samples, &Environment::default(), true).unwrap()
}

#[test]
fn positions_and_efforts_are_found_in_the_documented_order() {
    let robot = Robot::sawyer();
    let lim = robot.model.joints()[2].limits;
    let still = [BENT; 3];
    // Joint 3 past its upper limit at sample 1 and below its lower limit at sample 2.
    let mut q = still;
    q[1][2] = lim.upper + 0.01;
    q[2][2] = lim.lower - 0.01;
    let v = first_violation(&robot.model, &plan_of(&robot, &q, &[[0.0; 7]; 3])).unwrap();
    assert_eq!((v.sample, v.joint, v.quantity, v.value, v.limit), (1, 3, Quantity::Position, q[1][2], lim.upper));
    assert!(v.to_string().contains("above its upper limit"), "{v}");
    // An acceleration of 1000 rad/s² on joint 2 at sample 2 needs more than its effort limit, and
    // τ is what RNEA gave the plan; a position violation of joint 5 at the same sample comes
    // after it in joint order.
    let mut qdd = [[0.0; 7]; 3];
    qdd[2][1] = 1000.0;
    let mut q = still;
    q[2][4] = robot.model.joints()[4].limits.lower - 0.5;
    let plan = plan_of(&robot, &q, &qdd);
    let v = first_violation(&robot.model, &plan).unwrap();
    assert_eq!((v.sample, v.joint, v.quantity), (2, 2, Quantity::Effort));
    assert_eq!((v.value, v.limit, v.unit), (plan.tau[2 * 7 + 1].abs(), robot.model.joints()[1].limits.effort, "N·m"));
    assert_eq!(Some((v.sample, v.joint, v.quantity)), brute_force(&robot, &plan));
    // Holding still at the bent posture is within every limit.
    assert_eq!(first_violation(&robot.model, &plan_of(&robot, &still, &[[0.0; 7]; 3])), None);
}

#[test]
fn old_request_documents_without_the_new_keys_still_load() {
    let robot = Robot::sawyer();
    let mut v = serde_json::to_value(nr_request(&robot, 1.0)).unwrap();
    v.as_object_mut().unwrap().remove("strict_limits").unwrap();
    let r: PlanRequest = serde_json::from_value(v).unwrap();
    assert!(!r.strict_limits);
    let mut v =
        serde_json::to_value(SimRequest::new(Controller::Ctc, SimReference::Task { task: line(&robot, 1.0) })).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("saturate").unwrap();
    o.remove("strict_limits").unwrap();
    let r: SimRequest = serde_json::from_value(v).unwrap();
    assert!(!r.saturate && !r.strict_limits);
}

fn ctc(robot: &Robot, duration: f64, saturate: bool) -> SimRequest {
    let mut r = SimRequest::new(Controller::Ctc, SimReference::Task { task: line(robot, duration) });
    r.saturate = saturate;
    r
}

#[test]
fn saturated_actuators_apply_at_most_the_effort_limits_and_track_worse() {
    let robot = Robot::sawyer();
    // 0.3 s for the line: the commanded torque reaches about 1.7× the effort limits.
    let free = planner::simulate(&robot, &ctc(&robot, 0.3, false)).unwrap();
    let clipped = planner::simulate(&robot, &ctc(&robot, 0.3, true)).unwrap();
    assert!(free.metrics.max_torque_ratio > 1.2, "{}", free.metrics.max_torque_ratio);
    let n = robot.dof();
    let tau = &clipped.simulation.tau;
    assert_eq!(tau, &clipped.plan.tau, "the simulated plan records the applied torque");
    for (k, row) in tau.chunks(n).enumerate() {
        for (i, j) in robot.model.joints().iter().enumerate() {
            assert!(
                row[i].abs() <= j.limits.effort,
                "sample {k} joint {}: |τ| {} > {}",
                i + 1,
                row[i],
                j.limits.effort
            );
        }
    }
    let (f, c) = (&free.metrics, &clipped.metrics);
    assert!(c.saturate && !f.saturate);
    assert!(c.max_torque_ratio <= 1.0 && c.saturated_samples > 0 && !c.saturated_joints.is_empty());
    // The joints reported are those whose commanded torque exceeded the limit.
    let over: Vec<usize> =
        (0..n).filter(|&i| c.max_commanded_torque[i] > robot.model.joints()[i].limits.effort).map(|i| i + 1).collect();
    assert_eq!(c.saturated_joints, over);
    assert!(
        c.max_position_error_m > 2.0 * f.max_position_error_m,
        "{} vs {}",
        c.max_position_error_m,
        f.max_position_error_m
    );
    assert!(c.max_joint_error_deg > f.max_joint_error_deg);
    assert_eq!((f.saturated_samples, f.max_commanded_torque.clone()), (0, f.max_torque.clone()));
}

#[test]
fn within_the_limits_saturation_changes_nothing_bit_for_bit() {
    let robot = Robot::sawyer();
    let free = planner::simulate(&robot, &ctc(&robot, 3.0, false)).unwrap();
    let clipped = planner::simulate(&robot, &ctc(&robot, 3.0, true)).unwrap();
    assert!(free.metrics.max_torque_ratio < 1.0, "{}", free.metrics.max_torque_ratio);
    assert_eq!(clipped.metrics.saturated_samples, 0);
    assert_eq!(clipped.simulation.states, free.simulation.states);
    assert_eq!(clipped.simulation.tau, free.simulation.tau);
    let (f, c) = (&free.metrics, &clipped.metrics);
    assert_eq!(
        (c.max_joint_error_deg.to_bits(), c.max_position_error_m.to_bits(), &c.max_torque, &c.final_joints),
        (f.max_joint_error_deg.to_bits(), f.max_position_error_m.to_bits(), &f.max_torque, &f.final_joints)
    );
}

#[test]
fn strict_limits_refuses_a_simulation_of_an_over_limit_reference() {
    let robot = Robot::sawyer();
    let loose = planner::simulate(&robot, &ctc(&robot, 0.5, false)).unwrap();
    let expected = loose.metrics.reference_first_limit_violation.clone().expect("the 0.5 s line exceeds a limit");
    let strict = SimRequest { strict_limits: true, ..ctc(&robot, 0.5, false) };
    match planner::simulate(&robot, &strict) {
        Err(e @ SimError::LimitsExceeded { .. }) => {
            assert!(!e.is_input());
            let SimError::LimitsExceeded { violation, .. } = e else { unreachable!() };
            assert_eq!(violation, expected);
        }
        other => panic!("expected LimitsExceeded, got {other:?}"),
    }
    // A reference within the limits simulates as without the option.
    let ok = planner::simulate(&robot, &SimRequest { strict_limits: true, ..ctc(&robot, 3.0, false) }).unwrap();
    assert_eq!(ok.metrics.reference_first_limit_violation, None);
}

#[test]
fn saturation_needs_a_controller() {
    let robot = Robot::sawyer();
    let mut r =
        SimRequest::new(Controller::None, SimReference::Hold { start_joints: BENT.to_vec(), times: vec![0.0, 0.1] });
    r.saturate = true;
    match planner::simulate(&robot, &r) {
        Err(SimError::Request(e)) => assert_eq!(e.argument, "saturate"),
        other => panic!("expected a request error, got {other:?}"),
    }
}
