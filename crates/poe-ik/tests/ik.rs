//! Newton–Raphson IK (Eq. 3.18–3.19) on the Sawyer and on seeded random chains.
//!
//! Tolerances: the solver's own ε_ω = ε_v = 1e-6 (rad, m; `IkOptions::default()`). A returned
//! solution is checked against the target with an *independent* forward kinematics,
//! `Model::fk_body` (M·Π e^{[B_i]θ_i}, general matrix exponentials) rather than the joint-frame
//! product the solver iterates with; the two agree to ~1e-15, so the check uses the solver's
//! tolerance plus `FK_SLACK` = 1e-12 for that rounding. Joint limits are checked exactly
//! (`Model::within_limits`, no slack): the solver must return θ inside [lower, upper].

use approx::assert_relative_eq;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use poe_core::so3::{exp3, rotation_angle};
use poe_core::{Data, Error as CoreError, Joint, JointLimits, Link, Model, Pose, Twist, robots};
use poe_ik::ik::{
    IkError, IkFrame, IkOptions, IkSolution, IkTask, NULLSPACE_STEP_TOL, NullSpace, ik, ik_body, ik_space,
};
use proptest::prelude::*;

// Counts the heap allocations made by the current thread (other test threads are not counted).
#[path = "../../poe-core/tests/common/alloc_counter.rs"]
mod alloc_counter;
use alloc_counter::allocations;

/// Rounding allowance between the solver's FK and `fk_body` [m or rad].
const FK_SLACK: f64 = 1e-12;

/// SplitMix64, for seeded inputs.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn unit_vector(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.uniform(-1.0, 1.0), self.uniform(-1.0, 1.0), self.uniform(-1.0, 1.0));
            if v.norm() > 0.1 && v.norm() <= 1.0 {
                return v / v.norm();
            }
        }
    }
}

/// θ uniform within the limits (±π where a bound is missing).
fn random_joints(model: &Model, rng: &mut Rng) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| {
            let lo = if j.limits.lower.is_finite() { j.limits.lower } else { -std::f64::consts::PI };
            let hi = if j.limits.upper.is_finite() { j.limits.upper } else { std::f64::consts::PI };
            rng.uniform(lo, hi)
        })
        .collect()
}

/// A seeded random chain of revolute joints (axes in random directions through points 0.1–0.3 m
/// apart), each limited to ±`limit` rad (∞ for none).
fn random_chain(dof: usize, seed: u64, limit: f64) -> Model {
    let mut rng = Rng(seed);
    let mut p = Vector3::zeros();
    let mut joints = Vec::new();
    let mut links = Vec::new();
    for i in 0..dof {
        if i > 0 {
            p += rng.unit_vector() * rng.uniform(0.1, 0.3);
        }
        let w = rng.unit_vector();
        let v = p.cross(&w);
        let limits = JointLimits { lower: -limit, upper: limit, ..JointLimits::NONE };
        joints.push(Joint::revolute(&format!("j{i}"), Twist::new(w.x, w.y, w.z, v.x, v.y, v.z)).with_limits(limits));
        links.push(Link::new(&format!("l{i}"), 1.0, Pose::from_translation(p), Matrix3::identity() * 0.01));
    }
    let tool = Pose::new(exp3(&(rng.unit_vector() * 1.0)), p + rng.unit_vector() * 0.1);
    Model::new(&joints, &links, tool).unwrap()
}

/// (position error [m], rotation angle [rad]) of `fk_body(q)` against `target`.
fn pose_error(model: &Model, q: &[f64], target: &Pose) -> (f64, f64) {
    let t = model.fk_body(q).unwrap();
    ((t.translation - target.translation).norm(), rotation_angle(&(t.rotation.transpose() * target.rotation)))
}

/// The solution meets the full-pose tolerances of `opts` and the limits.
fn assert_solves(model: &Model, sol: &IkSolution, target: &Pose, opts: &IkOptions) {
    assert!(sol.converged);
    assert!(model.within_limits(&sol.joints), "outside limits: {:?}", sol.joints);
    let (ev, ew) = pose_error(model, &sol.joints, target);
    assert!(ev <= opts.eps_v + FK_SLACK, "position error {ev} m");
    assert!(ew <= opts.eps_omega + FK_SLACK, "rotation error {ew} rad");
    // The reported residuals are the achieved ones.
    assert!((sol.error_v - ev).abs() < 1e-9 && (sol.error_omega - ew).abs() < 1e-9);
}

fn sawyer_target(model: &Model, data: &mut Data, rng: &mut Rng) -> (Vec<f64>, Pose) {
    let q = random_joints(model, rng);
    let t = model.fk_space(data, &q).unwrap();
    (q, t)
}

#[test]
fn sawyer_round_trips_from_zero_seed() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let opts = IkOptions::default();
    let mut rng = Rng(41);
    for k in 0..200 {
        let (q, target) = sawyer_target(&model, &mut data, &mut rng);
        let sol = ik(&model, &mut data, &target, &[0.0; 7], &opts)
            .unwrap_or_else(|e| panic!("target {k} from θ = {q:?}: {e}"));
        assert_solves(&model, &sol, &target, &opts);
        assert!(sol.attempts <= opts.restarts + 1);
        assert!(sol.iterations <= sol.attempts * opts.max_iterations);
    }
}

#[test]
fn space_and_body_forms_both_converge() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let opts = IkOptions::default();
    let mut rng = Rng(7);
    for _ in 0..60 {
        let (_, target) = sawyer_target(&model, &mut data, &mut rng);
        let s = ik_space(&model, &mut data, &target, &[0.0; 7], &opts).unwrap();
        let b = ik_body(&model, &mut data, &target, &[0.0; 7], &opts).unwrap();
        assert_solves(&model, &s, &target, &opts);
        assert_solves(&model, &b, &target, &opts);
        let via_opts = ik(&model, &mut data, &target, &[0.0; 7], &IkOptions { frame: IkFrame::Body, ..opts.clone() });
        assert_eq!(via_opts.unwrap(), b);
    }
}

#[test]
fn near_solution_space_and_body_steps_agree() {
    // Undamped (λ → 0), the minimum-norm steps of the two forms coincide (module docs): from a
    // seed 1e-3 rad away both take the same iterates to the same joints.
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let q = [0.4, -0.7, 0.3, 1.2, -0.5, 0.8, 0.2];
    let target = model.fk_space(&mut data, &q).unwrap();
    let seed: Vec<f64> = q.iter().map(|x| x + 1e-3).collect();
    let opts = IkOptions { damping: 0.0, error_damping: 0.0, ..IkOptions::default() };
    let s = ik_space(&model, &mut data, &target, &seed, &opts).unwrap();
    let b = ik_body(&model, &mut data, &target, &seed, &opts).unwrap();
    assert_eq!(s.iterations, b.iterations);
    for (x, y) in s.joints.iter().zip(&b.joints) {
        assert_relative_eq!(x, y, epsilon = 1e-9);
    }
}

#[test]
fn random_chains_round_trip() {
    // 6-, 7- and 10-DoF random geometry, with and without limits, from θ = 0. The solver is
    // local with random restarts, so it is not complete: a target whose in-limit solutions are
    // hard to reach from random starts may need more than 20 restarts (seen on a 6-DoF chain
    // with ±2.8 rad limits). Required: every returned solution is valid, every failure is a
    // clean NotConverged inside the limits, and at least 97 % converge (measured: 300/300 here;
    // 3 of 300 other seeded targets of chain 6/5 were left unsolved after 20 restarts).
    let mut rng = Rng(99);
    for (dof, seed, limit) in [(6, 1, f64::INFINITY), (7, 2, 2.5), (7, 3, f64::INFINITY), (10, 4, 2.0), (6, 5, 2.8)] {
        let model = random_chain(dof, seed, limit);
        let mut data = Data::new(&model);
        let opts = IkOptions::default();
        let (count, mut ok) = (60, 0);
        for _ in 0..count {
            let q = random_joints(&model, &mut rng);
            let target = model.fk_space(&mut data, &q).unwrap();
            match ik(&model, &mut data, &target, &vec![0.0; dof], &opts) {
                Ok(sol) => {
                    assert_solves(&model, &sol, &target, &opts);
                    ok += 1;
                }
                Err(IkError::NotConverged { best }) => {
                    assert!(model.within_limits(&best.joints));
                    assert_eq!(best.attempts, opts.restarts + 1);
                }
                Err(e) => panic!("{e}"),
            }
        }
        assert!(ok * 100 >= count * 97, "chain {dof}/{seed}: {ok}/{count} converged");
        if !limit.is_finite() {
            assert_eq!(ok, count, "chain {dof}/{seed} without limits");
        }
    }
}

#[test]
fn position_only_ignores_orientation() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut rng = Rng(3);
    let opts = IkOptions { task: IkTask::PositionOnly, ..IkOptions::default() };
    for _ in 0..30 {
        let (_, t) = sawyer_target(&model, &mut data, &mut rng);
        // Same point, an arbitrary (random) orientation: only the point has to be reached.
        let target = Pose::new(exp3(&(rng.unit_vector() * rng.uniform(0.0, 3.0))), t.translation);
        let sol = ik(&model, &mut data, &target, &[0.0; 7], &opts).unwrap();
        assert!(model.within_limits(&sol.joints));
        let (ev, ew) = pose_error(&model, &sol.joints, &target);
        assert!(ev <= opts.eps_v + FK_SLACK);
        // The orientation error is reported as achieved, not driven to zero.
        assert!((sol.error_omega - ew).abs() < 1e-9);
    }
    // With a target orientation far from any the position-only solve reaches, the error shows.
    let target = Pose::new(exp3(&Vector3::new(0.0, 3.0, 0.0)), Vector3::new(0.6, 0.2, 0.5));
    let sol = ik(&model, &mut data, &target, &[0.0; 7], &opts).unwrap();
    assert!(sol.error_v <= opts.eps_v && sol.error_omega > 1e-3);
}

#[test]
fn weighted_task_converges_and_zero_weight_is_position_only() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut rng = Rng(5);
    for w in [0.1, 1.0] {
        let opts = IkOptions { task: IkTask::Weighted { orientation_weight: w }, ..IkOptions::default() };
        for _ in 0..30 {
            let (_, target) = sawyer_target(&model, &mut data, &mut rng);
            let sol = ik(&model, &mut data, &target, &[0.0; 7], &opts).unwrap();
            assert_solves(&model, &sol, &target, &opts);
        }
    }
    let (_, target) = sawyer_target(&model, &mut data, &mut rng);
    let w0 = IkOptions { task: IkTask::Weighted { orientation_weight: 0.0 }, ..IkOptions::default() };
    let po = IkOptions { task: IkTask::PositionOnly, ..IkOptions::default() };
    assert_eq!(
        ik(&model, &mut data, &target, &[0.0; 7], &w0).unwrap(),
        ik(&model, &mut data, &target, &[0.0; 7], &po).unwrap()
    );
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

#[test]
fn nullspace_returns_to_a_preferred_solution() {
    // θ* solves the task; seeded 0.3 rad away, the plain solve stops wherever it meets the
    // tolerances on the 1-D self-motion manifold, the null-space solve slides back to θ*.
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut rng = Rng(11);
    for _ in 0..20 {
        let q_star: Vec<f64> =
            model.joints().iter().map(|j| rng.uniform(0.5 * j.limits.lower, 0.5 * j.limits.upper)).collect();
        let target = model.fk_space(&mut data, &q_star).unwrap();
        let seed: Vec<f64> = q_star.iter().map(|x| x + rng.uniform(-0.3, 0.3)).collect();
        let plain = ik(&model, &mut data, &target, &seed, &IkOptions::default()).unwrap();
        let opts = IkOptions { nullspace: Some(NullSpace::new(q_star.clone(), 0.5)), ..IkOptions::default() };
        let ns = ik(&model, &mut data, &target, &seed, &opts).unwrap();
        assert_solves(&model, &ns, &target, &opts);
        let (d_plain, d_ns) = (distance(&plain.joints, &q_star), distance(&ns.joints, &q_star));
        // The refinement stops when ‖Δθ‖∞ < NULLSPACE_STEP_TOL, i.e. ~2 tolerances from θ*.
        assert!(d_ns < 20.0 * NULLSPACE_STEP_TOL, "null-space solve ended {d_ns} rad from θ*");
        assert!(d_plain > 10.0 * d_ns, "plain {d_plain}, null space {d_ns}");
    }
}

/// ‖(1 − J⁺J)(θ − θ_pref)‖∞ at θ: the gradient of ½‖θ − θ_pref‖² along the self-motion
/// manifold, zero at a local optimum of the secondary objective.
fn projected_gradient(model: &Model, data: &mut Data, q: &[f64], pref: &[f64]) -> f64 {
    let n = q.len();
    let j = model.jacobian_space(data, q).unwrap();
    let j = DMatrix::from_iterator(6, n, j.iter().cloned());
    let pinv = j.clone().pseudo_inverse(1e-12).unwrap();
    let null = DMatrix::identity(n, n) - pinv * j;
    let d = DVector::from_iterator(n, q.iter().zip(pref).map(|(a, b)| a - b));
    (null * d).amax()
}

#[test]
fn nullspace_mid_range_keeps_the_arm_nearer_mid_range() {
    // One redundant DoF: the self-motion manifold is a curve, and the null-space iteration slides
    // along it to a local minimum of ‖θ − θ_mid‖. Checked: (a) the task is met; (b) the result
    // is such a minimum, ‖(1 − J⁺J)(θ − θ_mid)‖∞ ≤ 1e-3 (the refinement stops when ‖Δθ‖∞ <
    // NULLSPACE_STEP_TOL = 1e-4 with gain 0.5, i.e. a projected gradient near 2e-4; 1e-3 leaves
    // room for the damping and the stall stop), in at least 90 % of the targets; (c) it is nearer
    // θ_mid than the plain solve in at least 80 % of them and on average. Not in every case: from
    // θ = 0 the two solves may end on different branches.
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let ns = NullSpace::mid_range(&model);
    let mid = ns.preferred.clone();
    assert_eq!(mid.len(), 7);
    assert_relative_eq!(mid[1], 0.5 * (-3.8095 + 2.2736), epsilon = 1e-12);
    assert_eq!(ns.gain, NullSpace::DEFAULT_GAIN);
    let opts = IkOptions { nullspace: Some(ns), ..IkOptions::default() };
    let mut rng = Rng(13);
    let (mut nearer, mut optimal, mut sum_plain, mut sum_ns) = (0, 0, 0.0, 0.0);
    let count = 40;
    for _ in 0..count {
        let (_, target) = sawyer_target(&model, &mut data, &mut rng);
        let plain = ik(&model, &mut data, &target, &[0.0; 7], &IkOptions::default()).unwrap();
        let with = ik(&model, &mut data, &target, &[0.0; 7], &opts).unwrap();
        assert_solves(&model, &with, &target, &opts);
        let (a, b) = (distance(&plain.joints, &mid), distance(&with.joints, &mid));
        sum_plain += a;
        sum_ns += b;
        if b <= a + 1e-9 {
            nearer += 1;
        }
        if projected_gradient(&model, &mut data, &with.joints, &mid) <= 1e-3 {
            optimal += 1;
        }
    }
    assert!(optimal >= count * 9 / 10, "local optimum in {optimal}/{count}");
    assert!(nearer >= count * 8 / 10, "nearer in {nearer}/{count}");
    assert!(sum_ns < sum_plain, "mean distance {} vs {}", sum_ns / count as f64, sum_plain / count as f64);
}

#[test]
fn unreachable_target_is_an_error_with_the_best_residual() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let opts = IkOptions::default();
    let target = Pose::from_translation(Vector3::new(3.0, 0.0, 0.3));
    let err = ik(&model, &mut data, &target, &[0.0; 7], &opts).unwrap_err();
    let IkError::NotConverged { best } = &err else { panic!("expected NotConverged, got {err:?}") };
    assert!(!best.converged);
    assert_eq!(best.attempts, opts.restarts + 1);
    // Stalled attempts are abandoned early: far fewer steps than the cap.
    assert!(best.iterations < best.attempts * opts.max_iterations / 2, "{} iterations", best.iterations);
    assert!(model.within_limits(&best.joints));
    // The Sawyer reaches about 1.2 m from the origin of {s}: the best is about 1.8 m short.
    let (ev, ew) = pose_error(&model, &best.joints, &target);
    assert_relative_eq!(best.error_v, ev, epsilon = 1e-9);
    assert_relative_eq!(best.error_omega, ew, epsilon = 1e-9);
    assert!(ev > 1.5 && ev < 2.1, "position error {ev}");
    let msg = err.to_string();
    assert!(msg.starts_with("IK did not converge after 21 attempts ("), "{msg}");
    // Residuals with 3 significant digits, e.g. "position error 1.83 m, rotation error 0.0123 rad".
    let shown: f64 = msg.split("position error ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!((shown - best.error_v).abs() <= 0.005 * best.error_v, "{msg}");
    assert!(msg.contains(" m, rotation error ") && msg.ends_with(" rad"), "{msg}");
    let small = IkError::NotConverged { best: IkSolution { error_v: 0.012345, error_omega: 2.1e-7, ..best.clone() } };
    assert!(small.to_string().ends_with("position error 0.0123 m, rotation error 2.10e-7 rad"), "{small}");

    // No restarts: one attempt only.
    let one = ik(&model, &mut data, &target, &[0.0; 7], &IkOptions { restarts: 0, ..opts.clone() });
    let Err(IkError::NotConverged { best }) = one else { panic!() };
    assert_eq!(best.attempts, 1);
}

#[test]
fn slightly_unreachable_orientation_reports_small_residual() {
    // Position reachable, but joint limits keep the wrist from the full orientation?  Use a pose
    // just beyond the stretched arm instead: 1 mm past the tool at θ = 0.
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let home = *model.tool_home();
    let dir = home.translation.normalize();
    let target = Pose::new(home.rotation, home.translation + dir * 0.05);
    match ik(&model, &mut data, &target, &[0.0; 7], &IkOptions::default()) {
        Ok(sol) => assert_solves(&model, &sol, &target, &IkOptions::default()),
        Err(IkError::NotConverged { best }) => {
            assert!(best.error_v.is_finite() && best.error_v < 0.06, "{best:?}");
            assert!(model.within_limits(&best.joints));
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn singular_stretched_pose_converges_or_errors_cleanly() {
    // θ = 0 is the Sawyer fully stretched along x: J loses rank (no radial motion). The target
    // FK(0) sits on the workspace boundary. From seeds around it and from far away the solver
    // must converge or return NotConverged, with finite numbers and no panic.
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let target = model.fk_space(&mut data, &[0.0; 7]).unwrap();
    let opts = IkOptions::default();
    // The seed is the answer: zero steps.
    let sol = ik(&model, &mut data, &target, &[0.0; 7], &opts).unwrap();
    assert_eq!((sol.iterations, sol.attempts), (0, 1));
    let mut rng = Rng(17);
    let mut converged = 0;
    for k in 0..20 {
        let seed: Vec<f64> =
            if k < 10 { (0..7).map(|_| rng.uniform(-0.05, 0.05)).collect() } else { random_joints(&model, &mut rng) };
        for frame in [IkFrame::Space, IkFrame::Body] {
            match ik(&model, &mut data, &target, &seed, &IkOptions { frame, ..opts.clone() }) {
                Ok(sol) => {
                    assert_solves(&model, &sol, &target, &opts);
                    converged += 1;
                }
                Err(IkError::NotConverged { best }) => {
                    assert!(best.error_v.is_finite() && best.error_omega.is_finite());
                    assert!(best.joints.iter().all(|x| x.is_finite()));
                }
                Err(e) => panic!("{e}"),
            }
        }
    }
    // Measured: all 40 converge (3–5 steps from the near seeds, ≤ 2 attempts from the random
    // ones); the damping keeps the steps bounded although J is singular at the answer.
    assert_eq!(converged, 40, "{converged}/40 converged");
    // Undamped pseudo-inverse (λ = 0) at the exactly singular seed must not produce NaN.
    let undamped = IkOptions { damping: 0.0, error_damping: 0.0, ..opts.clone() };
    let t2 = Pose::new(target.rotation, target.translation - Vector3::new(0.1, 0.0, 0.0));
    match ik(&model, &mut data, &t2, &[0.0; 7], &undamped) {
        Ok(sol) => assert_solves(&model, &sol, &t2, &undamped),
        Err(IkError::NotConverged { best }) => assert!(best.joints.iter().all(|x| x.is_finite())),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn bad_inputs_are_errors() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let target = model.fk_space(&mut data, &[0.1; 7]).unwrap();
    let opts = IkOptions::default();
    assert_eq!(
        ik(&model, &mut data, &target, &[0.0; 6], &opts),
        Err(IkError::Input(CoreError::SizeMismatch { what: "IK seed", expected: 7, got: 6 }))
    );
    let mut nan = [0.0; 7];
    nan[3] = f64::NAN;
    assert_eq!(
        ik(&model, &mut data, &target, &nan, &opts),
        Err(IkError::Input(CoreError::NonFinite { what: "IK seed", index: 3 }))
    );
    let mut inf = [0.0; 7];
    inf[0] = f64::INFINITY;
    assert!(matches!(ik(&model, &mut data, &target, &inf, &opts), Err(IkError::Input(_))));
    // A Data made for another model.
    let other = random_chain(3, 1, f64::INFINITY);
    let mut small = Data::new(&other);
    assert!(matches!(ik(&model, &mut small, &target, &[0.0; 7], &opts), Err(IkError::Input(_))));
    // Targets outside SE(3).
    let scaled = Pose::new(target.rotation * 2.0, target.translation);
    assert_eq!(ik(&model, &mut data, &scaled, &[0.0; 7], &opts), Err(IkError::InvalidTarget));
    let mut reflected = target;
    reflected.rotation.column_mut(0).neg_mut();
    assert_eq!(ik(&model, &mut data, &reflected, &[0.0; 7], &opts), Err(IkError::InvalidTarget));
    let nan_p = Pose::new(target.rotation, Vector3::new(f64::NAN, 0.0, 0.0));
    assert_eq!(ik(&model, &mut data, &nan_p, &[0.0; 7], &opts), Err(IkError::InvalidTarget));
    let mut nan_r = target;
    nan_r.rotation[(1, 1)] = f64::NAN;
    assert_eq!(ik(&model, &mut data, &nan_r, &[0.0; 7], &opts), Err(IkError::InvalidTarget));
    assert!(IkError::InvalidTarget.to_string().contains("not a rigid transform"));
}

#[test]
fn bad_options_are_errors() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let target = model.fk_space(&mut data, &[0.1; 7]).unwrap();
    let d = IkOptions::default;
    let bad = [
        ("eps_omega", IkOptions { eps_omega: 0.0, ..d() }),
        ("eps_v", IkOptions { eps_v: f64::NAN, ..d() }),
        ("max_step", IkOptions { max_step: -1.0, ..d() }),
        ("max_iterations", IkOptions { max_iterations: 0, ..d() }),
        ("damping", IkOptions { damping: -1e-3, ..d() }),
        ("error_damping", IkOptions { error_damping: f64::INFINITY, ..d() }),
        ("orientation_weight", IkOptions { task: IkTask::Weighted { orientation_weight: -1.0 }, ..d() }),
        ("nullspace.preferred", IkOptions { nullspace: Some(NullSpace::new(vec![0.0; 6], 0.5)), ..d() }),
        (
            "nullspace.preferred[2]",
            IkOptions { nullspace: Some(NullSpace::new(vec![0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0], 0.5)), ..d() },
        ),
        ("nullspace.gain", IkOptions { nullspace: Some(NullSpace::new(vec![0.0; 7], 1.5)), ..d() }),
    ];
    for (field, opts) in bad {
        match ik(&model, &mut data, &target, &[0.0; 7], &opts) {
            Err(IkError::InvalidOptions(msg)) => assert!(msg.contains(field), "{field}: {msg}"),
            other => panic!("{field}: expected InvalidOptions, got {other:?}"),
        }
    }
}

#[test]
fn deterministic_for_a_fixed_seed() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut rng = Rng(23);
    // Targets that need restarts exercise the restart generator; find a few by running.
    let opts = IkOptions::default();
    let mut with_restarts = 0;
    for _ in 0..80 {
        let (_, target) = sawyer_target(&model, &mut data, &mut rng);
        let a = ik(&model, &mut data, &target, &[0.0; 7], &opts);
        let b = ik(&model, &mut Data::new(&model), &target, &[0.0; 7], &opts);
        assert_eq!(a, b);
        if a.as_ref().is_ok_and(|s| s.attempts > 1) {
            with_restarts += 1;
        }
    }
    assert!(with_restarts > 0, "no target needed a restart; the generator went untested");
    // The unreachable target runs all 21 attempts: bit-identical twice, and a different seed
    // draws different restarts.
    let far = Pose::from_translation(Vector3::new(0.0, 0.0, 2.5));
    let a = ik(&model, &mut data, &far, &[0.0; 7], &opts);
    let b = ik(&model, &mut data, &far, &[0.0; 7], &opts);
    assert_eq!(a, b);
    let c = ik(&model, &mut data, &far, &[0.0; 7], &IkOptions { seed: 12345, ..opts.clone() });
    assert_ne!(a, c);
}

#[test]
fn limits_respected_even_from_a_seed_outside_them() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let opts = IkOptions::default();
    let mut rng = Rng(29);
    let outside = [10.0, -7.0, 3.5, -3.3, 9.0, -12.0, 6.0];
    assert!(!model.within_limits(&outside));
    for _ in 0..40 {
        let (_, target) = sawyer_target(&model, &mut data, &mut rng);
        let sol = ik(&model, &mut data, &target, &outside, &opts).unwrap();
        assert_solves(&model, &sol, &target, &opts);
    }
    // Tight limits on a random chain: the active set keeps every iterate inside.
    let model = random_chain(7, 31, 1.0);
    let mut data = Data::new(&model);
    let mut ok = 0;
    for _ in 0..40 {
        let q = random_joints(&model, &mut rng);
        let target = model.fk_space(&mut data, &q).unwrap();
        match ik(&model, &mut data, &target, &[3.0; 7], &opts) {
            Ok(sol) => {
                assert_solves(&model, &sol, &target, &opts);
                ok += 1;
            }
            Err(IkError::NotConverged { best }) => assert!(model.within_limits(&best.joints)),
            Err(e) => panic!("{e}"),
        }
    }
    assert!(ok >= 36, "{ok}/40");
}

#[test]
fn joints_held_at_their_bounds_are_released_when_the_step_moves_them_inward() {
    // A 7-DoF chain with ±1.2 rad limits (a range below 2π − max_step, so a joint at a bound
    // starts each step held there), seeded with every joint at its upper bound, and targets
    // that need every joint moved inward. Were a held joint never released, or released on
    // the wrong sign, no joint could move and the first attempt would stall.
    let model = random_chain(7, 41, 1.2);
    let mut data = Data::new(&model);
    let opts = IkOptions::default();
    let seed = [1.2; 7];
    let mut rng = Rng(43);
    for _ in 0..20 {
        let q: Vec<f64> = (0..7).map(|_| 1.2 - rng.uniform(0.05, 0.3)).collect();
        let target = model.fk_space(&mut data, &q).unwrap();
        let sol = ik(&model, &mut data, &target, &seed, &opts).unwrap();
        assert_solves(&model, &sol, &target, &opts);
        assert_eq!(sol.attempts, 1, "needed a restart from the seed at the bounds");
    }
}

#[test]
fn without_limits_solutions_may_leave_them() {
    // respect_limits = false is plain damped Newton: still converges, limits not enforced.
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let opts = IkOptions { respect_limits: false, ..IkOptions::default() };
    let mut rng = Rng(37);
    for _ in 0..30 {
        let (_, target) = sawyer_target(&model, &mut data, &mut rng);
        let sol = ik(&model, &mut data, &target, &[0.0; 7], &opts).unwrap();
        let (ev, ew) = pose_error(&model, &sol.joints, &target);
        assert!(ev <= opts.eps_v + FK_SLACK && ew <= opts.eps_omega + FK_SLACK);
    }
}

#[test]
fn tolerances_are_honoured_when_loose() {
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut rng = Rng(43);
    let (_, target) = sawyer_target(&model, &mut data, &mut rng);
    let loose = IkOptions { eps_omega: 1e-2, eps_v: 1e-3, ..IkOptions::default() };
    let tight = IkOptions::default();
    let a = ik(&model, &mut data, &target, &[0.0; 7], &loose).unwrap();
    let b = ik(&model, &mut data, &target, &[0.0; 7], &tight).unwrap();
    assert_solves(&model, &a, &target, &loose);
    assert!(a.iterations <= b.iterations);
}

#[test]
fn only_the_returned_vector_allocates() {
    // Converged, with restarts, with null space and limits, and NotConverged after 21 attempts:
    // one allocation each, the `joints` Vec of the result.
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let mut rng = Rng(47);
    let ns = IkOptions { nullspace: Some(NullSpace::mid_range(&model)), ..IkOptions::default() };
    let po = IkOptions { task: IkTask::PositionOnly, frame: IkFrame::Body, ..IkOptions::default() };
    let far = Pose::from_translation(Vector3::new(3.0, 0.0, 0.0));
    let mut restarted = false;
    for k in 0..40 {
        let (_, target) = sawyer_target(&model, &mut data, &mut rng);
        let target = if k == 0 { far } else { target };
        for opts in [&IkOptions::default(), &ns, &po] {
            let before = allocations();
            let r = ik(&model, &mut data, &target, &[0.0; 7], opts);
            let used = allocations() - before;
            assert_eq!(used, 1, "target {k}: {used} allocations");
            restarted |= match &r {
                Ok(s) => s.attempts > 1,
                Err(IkError::NotConverged { best }) => best.attempts > 1,
                Err(e) => panic!("{e}"),
            };
            drop(r);
        }
    }
    assert!(restarted);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// FK(θ) for θ anywhere within the Sawyer's limits is solved from θ = 0.
    #[test]
    fn sawyer_round_trip_prop(u in proptest::collection::vec(0.0f64..1.0, 7)) {
        let model = robots::sawyer();
        let mut data = Data::new(&model);
        let q: Vec<f64> = model.joints().iter().zip(&u).map(|(j, x)| j.limits.lower + x * (j.limits.upper - j.limits.lower)).collect();
        let target = model.fk_space(&mut data, &q).unwrap();
        let opts = IkOptions::default();
        let sol = ik(&model, &mut data, &target, &[0.0; 7], &opts);
        prop_assert!(sol.is_ok(), "θ = {:?}: {:?}", q, sol);
        assert_solves(&model, &sol.unwrap(), &target, &opts);
    }
}
