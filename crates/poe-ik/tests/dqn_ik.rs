//! DQN-IK (ch. 6): accuracy on a short Bézier path, the fitness functions (Eq. 6.5–6.8) and the
//! reward (Eq. 6.9) against hand computations, seeded determinism, two seeds giving two joint
//! trajectories (Fig. 6.2/6.5), the action histogram's bookkeeping, and errors.

use nalgebra::Vector3;
use poe_core::robots::sawyer;
use poe_core::se3::Pose;
use poe_core::so3::exp3;
use poe_core::{Data, Environment};
use poe_ik::path::bezier::Bezier;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::cartesian::OrientationLaw;
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::cartesian::TaskSample;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::planners::dqn_ik;
use poe_ik::planners::dqn_ik::DqnIkError;
use poe_ik::planners::dqn_ik::DqnIkOptions;
use poe_ik::planners::dqn_ik::Fitness;
use poe_ik::planners::dqn_ik::StepRule;
use poe_ik::planners::dqn_ik::action_signs;
use poe_ik::planners::dqn_ik::reward;

const START: [f64; 7] = [0.0, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];

/// A 30-waypoint, 12 cm Bézier path from the tool pose at START, orientation fixed.
fn short_path() -> Vec<TaskSample> {
    path_with(30)
}

/// The same path with `n` waypoints.
fn path_with(n: usize) -> Vec<TaskSample> {
    let model = sawyer();
    let mut data = Data::new(&model);
    let t0 = model.fk_space(&mut data, &START).unwrap();
    let p0 = t0.translation;
    let b = Bezier::from_points3(&[
        [p0.x, p0.y, p0.z],
        [p0.x - 0.03, p0.y + 0.05, p0.z + 0.03],
        [p0.x - 0.06, p0.y + 0.06, p0.z + 0.08],
        [p0.x - 0.08, p0.y + 0.04, p0.z + 0.06],
    ])
    .unwrap();
    let traj = CartesianTrajectory {
        path: PathLaw::Bezier(b),
        orientation: OrientationLaw::Fixed(t0.rotation),
        duration: 3.0,
        scaling: TimeScaling::Quintic,
    };
    let times: Vec<f64> = (0..n).map(|k| 3.0 * k as f64 / (n - 1) as f64).collect();
    traj.sample_times(&times)
}

fn tool(q: &[f64]) -> Pose {
    let model = sawyer();
    let mut data = Data::new(&model);
    model.fk_space(&mut data, q).unwrap()
}

#[test]
fn practical_dqn_ik_tracks_a_short_path_within_the_goal() {
    let model = sawyer();
    let samples = short_path();
    let opts = DqnIkOptions { seed: 3, ..DqnIkOptions::default() };
    let plan = dqn_ik::plan(&model, &samples, &START, &opts, None).unwrap();
    assert_eq!(plan.trajectory.t.len(), samples.len());
    let r = &plan.report;
    assert!(r.steps > 0, "the path needs actions");
    // Recomputed here from the returned joints, not taken from the report.
    for (k, s) in samples.iter().enumerate() {
        let q = &plan.trajectory.q[k * 7..(k + 1) * 7];
        let t = tool(q);
        let e = (t.translation - s.pose.translation).norm();
        assert!(e <= 0.005, "waypoint {k}: tool error {e} m over 5 mm");
        let f = poe_core::se3::log6(&t.inv_mul(&s.pose)).norm();
        assert!(f <= opts.goal_fitness + 1e-12, "waypoint {k}: fitness {f}");
        for (i, j) in model.joints().iter().enumerate() {
            assert!(q[i] >= j.limits.lower && q[i] <= j.limits.upper, "waypoint {k}: joint {i} outside its limits");
        }
    }
    assert!(r.max_position_error_m <= 0.005);
    // Bookkeeping: the histogram counts every action once, each joint once per action.
    assert_eq!(r.action_counts.iter().sum::<u64>(), r.steps);
    for c in &r.joint_action_counts {
        assert_eq!(c.iter().sum::<u64>(), r.steps);
    }
    assert_eq!(r.waypoints.iter().map(|w| w.steps as u64).sum::<u64>(), r.steps);
    let top = r.top_actions(3);
    assert!(!top.is_empty() && top.windows(2).all(|w| w[0].2 >= w[1].2));
    for (a, signs, count) in top {
        assert_eq!(count, r.action_counts[a]);
        assert_eq!(signs, action_signs(a, 7));
    }
    // The plan evaluates like any other method.
    let p = plan.evaluate(&model, &Environment::default()).unwrap();
    assert_eq!(p.method, "dqn");
    assert!(p.metrics.max_position_error_m <= 0.005);
}

#[test]
fn dqn_ik_is_deterministic_per_seed_and_two_seeds_find_two_solutions() {
    let model = sawyer();
    let samples = short_path();
    let run = |seed| {
        let opts = DqnIkOptions { seed, ..DqnIkOptions::default() };
        dqn_ik::plan(&model, &samples, &START, &opts, None).unwrap()
    };
    let a = run(1);
    assert_eq!(a.trajectory.q, run(1).trajectory.q, "same seed, same joints bit for bit");
    // Among a few seeds, at least one pair of solutions differs visibly in joint space while both
    // track the same tool path (the redundancy the thesis shows in Fig. 6.2 / 6.5).
    let plans: Vec<_> = (1..=4).map(run).collect();
    let mut widest = 0.0f64;
    for i in 0..plans.len() {
        for j in i + 1..plans.len() {
            let d = plans[i]
                .trajectory
                .q
                .iter()
                .zip(&plans[j].trajectory.q)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            widest = widest.max(d);
        }
    }
    eprintln!("widest joint difference between seeds: {widest:.4} rad");
    assert!(widest > 0.01, "the seeds' joint trajectories differ by at most {widest} rad");
    for p in &plans {
        assert!(p.report.max_position_error_m <= 0.005);
    }
}

#[test]
fn fitness_functions_match_hand_computations() {
    let r = exp3(&Vector3::new(0.1, -0.2, 0.3));
    let base = Pose { rotation: r, translation: Vector3::new(0.5, 0.1, 0.3) };
    // Pure translation d: Eq. 6.5 = ‖d‖, 6.6 = |Σd|, 6.7 = 6.8 = ‖Rᵀd‖ = ‖d‖.
    let d = Vector3::new(0.003, -0.004, 0.012);
    let moved = Pose { rotation: r, translation: base.translation + d };
    assert!((Fitness::Position.eval(&base, &moved) - d.norm()).abs() < 1e-15);
    assert!((Fitness::PositionSum.eval(&base, &moved) - d.sum().abs()).abs() < 1e-15);
    assert!((Fitness::LogLinear.eval(&base, &moved) - d.norm()).abs() < 1e-12);
    assert!((Fitness::Log.eval(&base, &moved) - d.norm()).abs() < 1e-12);
    // Pure rotation by φ about a body axis at the same origin: Eq. 6.8 = φ, positions equal.
    let phi = 0.07;
    let turned = Pose { rotation: r * exp3(&(Vector3::new(0.0, 0.6, 0.8) * phi)), translation: base.translation };
    assert!((Fitness::Log.eval(&base, &turned) - phi).abs() < 1e-12);
    assert!(Fitness::Position.eval(&base, &turned) == 0.0);
    assert!(Fitness::LogLinear.eval(&base, &turned) < 1e-12);
    assert!(Fitness::Log.tracks_orientation() && !Fitness::Position.tracks_orientation());
}

#[test]
fn reward_is_the_arctan_of_eq_6_9() {
    let (fg, m) = (0.005, 10.0);
    assert_eq!(reward(0.01, 0.01, fg, m), 0.0);
    // f_prev − f = f_g gives m·arctan(π/2).
    assert!((reward(0.010, 0.005, fg, m) - 10.0 * (std::f64::consts::FRAC_PI_2).atan()).abs() < 1e-12);
    assert!(reward(0.005, 0.010, fg, m) < 0.0);
    assert!((reward(0.005, 0.010, fg, m) + reward(0.010, 0.005, fg, m)).abs() < 1e-12, "odd in the change");
    assert!(reward(1.0, 0.0, fg, m) < m * std::f64::consts::FRAC_PI_2, "bounded by mπ/2");
}

#[test]
fn action_codes_cover_every_sign_combination() {
    let mut seen = std::collections::HashSet::new();
    for a in 0..3usize.pow(7) {
        let s = action_signs(a, 7);
        assert!(s.iter().all(|&x| (-1..=1).contains(&x)));
        // Re-encode independently: Σ (s_j + 1)·3^j.
        let back: usize = s.iter().enumerate().map(|(j, &x)| (x + 1) as usize * 3usize.pow(j as u32)).sum();
        assert_eq!(back, a);
        seen.insert(s);
    }
    assert_eq!(seen.len(), 2187);
    assert_eq!(action_signs(1093, 7), vec![0; 7], "the middle action holds every joint");
}

#[test]
fn faithful_options_are_table_6_1() {
    let f = DqnIkOptions::faithful();
    assert_eq!(f.step, StepRule::Fixed { step_rad: 0.0025f64.to_radians() });
    assert_eq!(f.goal_fitness, 0.005);
    assert_eq!(f.magnification, 10.0);
    assert_eq!(f.fitness, Fitness::Log);
    assert_eq!(f.dqn.hidden, vec![128, 256]);
    assert_eq!((f.dqn.learning_rate, f.dqn.discount, f.dqn.grad_threshold), (0.01, 0.9, 1.0));
    assert_eq!((f.dqn.batch_size, f.dqn.target_smooth, f.dqn.train_every), (64, 1e-3, 1));
    assert!(!f.observe_error);
    // The mode label of the metrics ignores the seed and names anything else "custom".
    assert_eq!(DqnIkOptions { seed: 9, ..DqnIkOptions::faithful() }.label(), "faithful");
    assert_eq!(DqnIkOptions { seed: 9, ..DqnIkOptions::default() }.label(), "default");
    assert_eq!(DqnIkOptions { goal_fitness: 0.001, ..DqnIkOptions::default() }.label(), "custom");
}

#[test]
fn bad_inputs_are_named_and_budget_exhaustion_returns_the_partial_plan() {
    let model = sawyer();
    let samples = short_path();
    let opts = DqnIkOptions::default();
    let err = |r: Result<dqn_ik::DqnIkPlan, DqnIkError>| r.unwrap_err().to_string();
    assert!(err(dqn_ik::plan(&model, &samples, &START[..6], &opts, None)).contains("6 joints"));
    let mut nan = START;
    nan[2] = f64::NAN;
    assert!(err(dqn_ik::plan(&model, &samples, &nan, &opts, None)).contains("joint 3"));
    assert!(err(dqn_ik::plan(&model, &[], &START, &opts, None)).contains("no waypoints"));
    let far = [0.5, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];
    assert!(err(dqn_ik::plan(&model, &samples, &far, &opts, None)).contains("start posture"));
    for (o, word) in [
        (DqnIkOptions { goal_fitness: 0.0, ..opts.clone() }, "goal_fitness"),
        (DqnIkOptions { magnification: f64::NAN, ..opts.clone() }, "magnification"),
        (DqnIkOptions { step: StepRule::Fixed { step_rad: -1.0 }, ..opts.clone() }, "step_rad"),
        (DqnIkOptions { max_steps_per_waypoint: 0, ..opts.clone() }, "max_steps_per_waypoint"),
        (DqnIkOptions { smooth_window: 0, ..opts.clone() }, "smooth_window"),
    ] {
        let e = err(dqn_ik::plan(&model, &samples, &START, &o, None));
        assert!(e.contains(word), "{e:?} should name {word}");
    }
    // One tiny action per waypoint cannot keep up: the error names the waypoint, the partial plan
    // holds the waypoints before it.
    let starved =
        DqnIkOptions { step: StepRule::Fixed { step_rad: 1e-6 }, max_steps_per_waypoint: 1, ..DqnIkOptions::default() };
    match dqn_ik::plan(&model, &samples, &START, &starved, None) {
        Err(DqnIkError::NotConverged { waypoint, partial, steps, best, goal, .. }) => {
            assert!(waypoint >= 1 && steps == 1 && best > goal);
            assert_eq!(partial.trajectory.t.len(), waypoint);
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn the_default_setting_lets_the_network_choose_most_actions() {
    // The practical setting is still DQN: after the warm-up the network picks most actions, and
    // most of its picks lower the fitness (measured, not assumed). On the 52 cm demo path (51
    // waypoints) there are enough actions for ε to decay within the run.
    let model = sawyer();
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");
    let task = poe_io::task::read(std::path::Path::new(demo), &model).unwrap();
    let times: Vec<f64> = (0..=50).map(|k| task.trajectory.duration * k as f64 / 50.0).collect();
    let samples = task.trajectory.sample_times(&times);
    let plan =
        dqn_ik::plan(&model, &samples, &START, &DqnIkOptions { seed: 2, ..DqnIkOptions::default() }, None).unwrap();
    let r = &plan.report;
    assert!(r.greedy_steps * 2 > r.steps, "the network chose {} of {} actions", r.greedy_steps, r.steps);
    assert!(
        r.greedy_improved * 2 > r.greedy_steps,
        "{} of {} greedy actions lowered the fitness",
        r.greedy_improved,
        r.greedy_steps
    );
    // One gradient step per action once the replay holds a minibatch (warm-up 64).
    assert_eq!(r.train_steps, r.steps.saturating_sub(63));
}
