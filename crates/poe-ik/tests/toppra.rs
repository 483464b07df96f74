//! TOPP-RA (issue #18 item 1): the analytic bang-bang time of a single-joint move, every limit
//! respected at every grid point (torques by a full RNEA call, not the a, b, c decomposition),
//! a binding constraint on every segment, and clear errors for impossible requests.

use poe_core::{Data, Environment, Model, robots};
use poe_ik::path::toppra::{JointPath, Profile, Quantity, ToppraError, ToppraOptions, toppra};

#[path = "support/sawyer_line.rs"]
mod sawyer_line;
use sawyer_line::{BENT, line_path};

/// Joint 1 of the Sawyer from 0 to `l` along a straight joint path, the others held.
fn joint1_move(l: f64) -> JointPath {
    let q: Vec<f64> = (0..11)
        .flat_map(|k| {
            let mut p = BENT;
            p[0] = l * k as f64 / 10.0;
            p
        })
        .collect();
    JointPath::through(&q, 7).unwrap()
}

fn options(model: &Model, acceleration: f64, torque: bool) -> ToppraOptions {
    ToppraOptions::from_model(model, &[acceleration; 7], torque, [1.0; 3])
}

#[test]
fn a_single_joint_move_takes_the_bang_bang_time() {
    let model = robots::sawyer();
    let (v, a) = (model.joints()[0].limits.velocity, 2.0);
    // Long move: accelerate to v, cruise, brake: T = L/v + v/a. Short: T = 2√(L/a).
    for (l, exact) in [(2.0, 2.0 / v + v / a), (0.5, 2.0 * (0.5f64 / a).sqrt())] {
        let p = toppra(&model, &Environment::default(), &joint1_move(l), &options(&model, a, false)).unwrap();
        let rel = (p.duration() - exact) / exact;
        assert!(rel.abs() < 5e-3, "L = {l}: {} s vs {exact} s", p.duration());
        assert!(p.x[0] == 0.0 && p.x[p.x.len() - 1] == 0.0);
    }
}

/// Every limit at every grid point, by independent evaluation: θ̇ = θ′ṡ, θ̈ = θ′u + θ″ṡ² with the
/// segment's u (collocation), τ = RNEA(θ, θ̇, θ̈) with gravity.
fn check_limits(model: &Model, path: &JointPath, p: &Profile, o: &ToppraOptions) {
    let n = 7;
    let (mut q, mut dq, mut ddq) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    let mut data = Data::new(model);
    for i in 0..p.s.len() {
        path.eval(p.s[i], &mut q, &mut dq, &mut ddq);
        let sd = p.x[i].sqrt();
        let u = if i < p.u.len() { p.u[i] } else { 0.0 };
        let qd: Vec<f64> = (0..n).map(|j| dq[j] * sd).collect();
        let qdd: Vec<f64> = (0..n).map(|j| dq[j] * u + ddq[j] * p.x[i]).collect();
        for j in 0..n {
            assert!(qd[j].abs() <= o.velocity[j] * (1.0 + 1e-9), "grid {i} joint {j}: speed {}", qd[j]);
            if i < p.u.len() {
                assert!(qdd[j].abs() <= o.acceleration[j] * (1.0 + 1e-9), "grid {i} joint {j}: accel {}", qdd[j]);
            }
        }
        if let (Some(effort), true) = (&o.effort, i < p.u.len()) {
            let tau = model.rnea(&mut data, &q, &qd, &qdd, &Environment::default()).unwrap();
            for j in 0..n {
                assert!(tau[j].abs() <= effort[j] * (1.0 + 1e-9) + 1e-9, "grid {i} joint {j}: τ {}", tau[j]);
            }
        }
    }
}

#[test]
fn the_limits_hold_at_every_grid_point_and_one_binds_on_every_segment() {
    let model = robots::sawyer();
    let path = line_path(&model);
    let env = Environment::default();
    let free = options(&model, 10.0, false);
    let p = toppra(&model, &env, &path, &free).unwrap();
    check_limits(&model, &path, &p, &free);
    // Torque limits scaled down until they bind: a longer motion, still within every limit.
    let heavy = ToppraOptions::from_model(&model, &[10.0; 7], true, [1.0, 1.0, 0.45]);
    let pt = toppra(&model, &env, &path, &heavy).unwrap();
    check_limits(&model, &path, &pt, &heavy);
    assert!(pt.duration() > p.duration(), "{} vs {}", pt.duration(), p.duration());
    assert!(pt.active.iter().any(|a| a.quantity == Quantity::Effort));
    // Time-optimal: on every segment the named constraint is tight at (u_i, x_i).
    let (mut q, mut dq, mut ddq) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    let mut data = Data::new(&model);
    for (i, a) in pt.active.iter().enumerate() {
        path.eval(pt.s[i], &mut q, &mut dq, &mut ddq);
        let j = a.joint.wrapping_sub(1);
        let qd: Vec<f64> = (0..7).map(|k| dq[k] * pt.x[i].sqrt()).collect();
        let qdd: Vec<f64> = (0..7).map(|k| dq[k] * pt.u[i] + ddq[k] * pt.x[i]).collect();
        match a.quantity {
            Quantity::Acceleration => assert!((qdd[j].abs() - 10.0).abs() < 1e-7, "segment {i}: {}", qdd[j]),
            Quantity::Effort => {
                let tau = model.rnea(&mut data, &q, &qd, &qdd, &env).unwrap()[j];
                let lim = heavy.effort.as_ref().unwrap()[j];
                assert!((tau.abs() - lim).abs() < 1e-7 * lim, "segment {i}: τ {tau} vs {lim}");
            }
            Quantity::Controllability => {
                // Reaching K_{i+1} binds, not a limit: u_i is at most what the limits alone allow at
                // x_i (θ̈ and τ are affine in u: the largest u with every |θ̈_k| ≤ α, |τ_k| ≤ τ_k).
                let tau0 = model.rnea(&mut data, &q, &qd, &qdd, &env).unwrap().to_vec();
                let qdd1: Vec<f64> = (0..7).map(|k| qdd[k] + dq[k]).collect();
                let tau1 = model.rnea(&mut data, &q, &qd, &qdd1, &env).unwrap().to_vec();
                let mut room = f64::INFINITY;
                for k in 0..7 {
                    let lim = heavy.effort.as_ref().unwrap()[k];
                    let (da, dt) = (dq[k], tau1[k] - tau0[k]);
                    if da != 0.0 {
                        room = room.min(((if da > 0.0 { 10.0 } else { -10.0 }) - qdd[k]) / da);
                    }
                    if dt != 0.0 {
                        room = room.min(((if dt > 0.0 { lim } else { -lim }) - tau0[k]) / dt);
                    }
                }
                assert!(room >= -1e-9, "segment {i}: u exceeds the limits by {}", -room);
            }
            Quantity::Velocity => {
                // The segment ends on the velocity limit of the joint named.
                path.eval(pt.s[i + 1], &mut q, &mut dq, &mut ddq);
                let v = dq[j].abs() * pt.x[i + 1].sqrt();
                assert!((v - heavy.velocity[j]).abs() < 1e-7 * heavy.velocity[j], "segment {i}: {v}");
            }
        }
    }
}

#[test]
fn the_sampled_trajectory_is_the_profile() {
    let model = robots::sawyer();
    let path = line_path(&model);
    let o = options(&model, 10.0, true);
    let p = toppra(&model, &Environment::default(), &path, &o).unwrap();
    let traj = p.sample(&path, 0.001).unwrap();
    let last = traj.len() - 1;
    assert!((traj.t[last] - p.duration()).abs() < 1e-12);
    let (mut q0, mut q1, mut d, mut dd) = ([0.0; 7], [0.0; 7], [0.0; 7], [0.0; 7]);
    path.eval(0.0, &mut q0, &mut d, &mut dd);
    path.eval(1.0, &mut q1, &mut d, &mut dd);
    for j in 0..7 {
        assert!((traj.q(0)[j] - q0[j]).abs() < 1e-12 && (traj.q(last)[j] - q1[j]).abs() < 1e-9);
        assert!(traj.qd(0)[j].abs() < 1e-12 && traj.qd(last)[j].abs() < 1e-6, "joint {j}: {}", traj.qd(last)[j]);
    }
    // θ̇ is the derivative of θ: central differences at 1 ms agree to within what the jumps of
    // θ̈ at the grid points allow (s̈ is piecewise constant; a jump Δ inside the stencil costs at most |Δ| h / 2).
    let (h, mut worst, mut jump) = (1e-3, 0.0f64, 0.0f64);
    for k in 1..last - 1 {
        for j in 0..7 {
            let fd = (traj.q(k + 1)[j] - traj.q(k - 1)[j]) / (traj.t[k + 1] - traj.t[k - 1]);
            worst = worst.max((fd - traj.qd(k)[j]).abs());
            jump = jump.max((traj.qdd(k + 1)[j] - traj.qdd(k)[j]).abs());
        }
    }
    assert!(worst <= 0.5 * jump * h + 1e-5, "{worst} vs jumps of {jump}");
}

#[test]
fn impossible_requests_are_errors_that_name_the_problem() {
    let model = robots::sawyer();
    let path = line_path(&model);
    let env = Environment::default();
    // Effort limits far below what gravity alone needs at the shoulder.
    let weak = ToppraOptions::from_model(&model, &[10.0; 7], true, [1.0, 1.0, 0.05]);
    match toppra(&model, &env, &path, &weak) {
        Err(ToppraError::Infeasible { quantity: Quantity::Effort, joint, s, .. }) => {
            assert!((1..=7).contains(&joint) && (0.0..=1.0).contains(&s));
        }
        other => panic!("{other:?}"),
    }
    let mut short = options(&model, 10.0, false);
    short.velocity.pop();
    assert!(matches!(toppra(&model, &env, &path, &short), Err(ToppraError::Input(m)) if m.contains("velocity")));
    let mut zero = options(&model, 10.0, false);
    zero.acceleration[3] = 0.0;
    assert!(matches!(toppra(&model, &env, &path, &zero), Err(ToppraError::Input(m)) if m.contains("joint 4")));
    let mut fast_start = options(&model, 10.0, false);
    fast_start.start_speed = 100.0;
    assert!(
        matches!(toppra(&model, &env, &path, &fast_start), Err(ToppraError::Input(m)) if m.contains("start_speed"))
    );
    assert!(matches!(JointPath::through(&[0.0; 7], 7), Err(ToppraError::Input(_))));
    assert!(
        matches!(JointPath::through(&[0.0, f64::NAN, 1.0, 2.0], 1), Err(ToppraError::Input(m)) if m.contains("not finite"))
    );
    assert!(matches!(JointPath::through(&[0.5; 14], 7), Err(ToppraError::Input(m)) if m.contains("does not move")));
}

/// Between the grid points the limits hold to the collocation's O(1/m), not just at them: the
/// path is placed by chord length, so a plan whose own samples crowd at its rest start (θ′ → 0
/// in the plan's time, where an optimal s̈ blows up inside the first segment — 5× the
/// acceleration limit on the demo Bézier's NR plan, measured before the change) is retimed
/// within 4 % of every limit on 101 points and 2.5 % on 201, sampled every 0.1 ms.
#[test]
fn the_limits_hold_between_the_grid_points_to_the_discretization_error() {
    let model = robots::sawyer();
    let path = line_path(&model);
    let env = Environment::default();
    let mut over = Vec::new();
    for grid in [101, 201] {
        let mut o = options(&model, 10.0, true);
        o.grid_points = grid;
        let p = toppra(&model, &env, &path, &o).unwrap();
        let tr = p.sample(&path, 1e-4).unwrap();
        let mut data = Data::new(&model);
        let mut worst = 0.0f64;
        for k in 0..tr.len() {
            let tau = model.rnea(&mut data, tr.q(k), tr.qd(k), tr.qdd(k), &env).unwrap().to_vec();
            for j in 0..7 {
                worst = worst
                    .max(tr.qd(k)[j].abs() / o.velocity[j])
                    .max(tr.qdd(k)[j].abs() / o.acceleration[j])
                    .max(tau[j].abs() / o.effort.as_ref().unwrap()[j]);
            }
        }
        over.push(worst - 1.0);
    }
    assert!(over[0] < 0.04 && over[1] < 0.025 && over[1] < over[0], "{over:?}");
    assert!(path.knots().windows(2).all(|w| w[1] > w[0]) && path.knots()[path.knots().len() - 1] == 1.0);
}

#[test]
fn a_tip_wrench_counts_once_in_the_torque_limits() {
    // τ = a s̈ + b ṡ² + c with the wrench in c only: every grid point checked by a full RNEA call
    // with the wrench, and an effort-bound segment is tight.
    let model = robots::sawyer();
    let path = line_path(&model);
    let env = Environment { f_tip: poe_core::Wrench::new(0.0, 0.0, 0.0, 0.0, 0.0, 30.0), ..Environment::default() };
    let o = ToppraOptions::from_model(&model, &[10.0; 7], true, [1.0, 1.0, 0.5]);
    let p = toppra(&model, &env, &path, &o).unwrap();
    let free = toppra(&model, &Environment::default(), &path, &o).unwrap();
    assert!(p.duration() != free.duration(), "the wrench changes the optimum");
    let effort = o.effort.as_ref().unwrap();
    let (mut q, mut dq, mut ddq) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    let mut data = Data::new(&model);
    let mut tight = 0;
    for i in 0..p.u.len() {
        path.eval(p.s[i], &mut q, &mut dq, &mut ddq);
        let qd: Vec<f64> = (0..7).map(|j| dq[j] * p.x[i].sqrt()).collect();
        let qdd: Vec<f64> = (0..7).map(|j| dq[j] * p.u[i] + ddq[j] * p.x[i]).collect();
        let tau = model.rnea(&mut data, &q, &qd, &qdd, &env).unwrap();
        for j in 0..7 {
            assert!(tau[j].abs() <= effort[j] * (1.0 + 1e-9), "grid {i} joint {j}: {}", tau[j]);
        }
        if p.active[i].quantity == Quantity::Effort {
            let j = p.active[i].joint - 1;
            assert!((tau[j].abs() - effort[j]).abs() < 1e-7 * effort[j], "grid {i}: {} vs {}", tau[j], effort[j]);
            tight += 1;
        }
    }
    assert!(tight > 0, "an effort limit binds somewhere");
}

#[test]
fn a_start_speed_below_the_controllable_set_is_refused() {
    // Joint 1 over 0.1 rad at 2 rad/s², asked to end at 1 rad/s (ṡ = 10): from rest it would need
    // v²/2a = 0.25 rad of run-up, more than the path has.
    let model = robots::sawyer();
    let path = joint1_move(0.1);
    let mut o = options(&model, 2.0, false);
    o.end_speed = 10.0;
    let from_rest = toppra(&model, &Environment::default(), &path, &o).unwrap_err();
    assert!(
        matches!(&from_rest, ToppraError::Input(m) if m.contains("start_speed") && m.contains("below the smallest")),
        "{from_rest}"
    );
    // ẋ = 2 s̈ with |θ̈| = 0.1 |s̈| ≤ 2: x_end − x_0 ≤ 2·20·1, so ṡ₀ ≥ √(100 − 40) ≈ 7.75.
    let bound = (100.0f64 - 40.0).sqrt();
    o.start_speed = bound * 1.001;
    let p = toppra(&model, &Environment::default(), &path, &o).unwrap();
    assert!((p.x[p.x.len() - 1] - 100.0).abs() < 1e-6 * 100.0);
    o.start_speed = bound * 0.99;
    assert!(toppra(&model, &Environment::default(), &path, &o).is_err());
}
