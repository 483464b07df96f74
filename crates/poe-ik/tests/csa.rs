//! Tests of the constant-screw-axis fitting of ch. 4 (`poe_ik::planners::csa`).
//!
//! The fitness is recomputed here from scratch (de Casteljau, the quintic polynomial, nalgebra's
//! axis-angle logarithm and a Taylor-series matrix exponential of the 4×4 twist), so it does not
//! share code with the module. Learner budgets are cut down so each test stays within a few
//! seconds in debug builds; the full-budget figures are in `examples/csa_compare.rs`.

use nalgebra::{Matrix3, Matrix4, Rotation3, Vector3};
use poe_core::se3::Pose;
use poe_core::so3::{rot_x, rot_y, rot_z};
use poe_core::{Data, robots::sawyer};
use poe_ik::path::bezier::Bezier;
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::task::Task;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::planners::csa::*;
use std::f64::consts::PI;

// An allocation counter (per thread, so parallel tests do not disturb each other).
#[path = "../../poe-core/tests/common/alloc_counter.rs"]
mod alloc_counter;
use alloc_counter::allocations;

// ---- fixtures ------------------------------------------------------------------------------

/// The Bézier demo path file and the Sawyer tool pose at its start joints.
fn demo() -> (Pose, Bezier) {
    let model = sawyer();
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");
    let task = poe_io::task::read(std::path::Path::new(file), &model).expect("demo path file");
    let mut data = Data::new(&model);
    let t_start = model.fk_space(&mut data, &task.start_joints).unwrap();
    let PathLaw::Bezier(b) = task.trajectory.path else { panic!("the demo path is a Bézier") };
    (t_start, b)
}

/// A start pose with a general rotation, away from the identity.
fn tilted_start() -> Pose {
    let r = Rotation3::from_euler_angles(0.4, -0.9, 2.2).into_inner();
    Pose::new(r, Vector3::new(0.5, -0.2, 0.3))
}

fn path_from(start: &Vector3<f64>, rest: &[[f64; 3]]) -> Bezier {
    let mut pts = vec![[start.x, start.y, start.z]];
    pts.extend_from_slice(rest);
    Bezier::from_points3(&pts).unwrap()
}

// ---- an independent fitness ----------------------------------------------------------------

fn de_casteljau(points: &[Vector3<f64>], u: f64) -> Vector3<f64> {
    let mut p = points.to_vec();
    for r in 1..p.len() {
        for i in 0..p.len() - r {
            p[i] = p[i] * (1.0 - u) + p[i + 1] * u;
        }
    }
    p[0]
}

fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// exp of a 4×4 matrix: Taylor series of X/2¹⁰, then ten squarings.
fn expm4(x: &Matrix4<f64>) -> Matrix4<f64> {
    let y = x / 1024.0;
    let mut term = Matrix4::identity();
    let mut sum = Matrix4::identity();
    for k in 1..25 {
        term = term * y / k as f64;
        sum += term;
    }
    for _ in 0..10 {
        sum = sum * sum;
    }
    sum
}

/// [log(T)] as a 4×4 matrix for a rotation angle in (0, π): ω from nalgebra's axis-angle and
/// v = G(θ)⁻¹p, G(θ) = Iθ + (1 − cos θ)[ω̂] + (θ − sin θ)[ω̂]² (Modern Robotics Eq. 3.88–3.92).
fn logm4(r: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix4<f64> {
    // The skew part of R is ω̂ sin θ: exact to O(θ³) for tiny angles, which nalgebra's
    // `scaled_axis` rounds to zero.
    let w_small = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) * 0.5;
    let w = if w_small.norm() < 1e-6 { w_small } else { Rotation3::from_matrix_unchecked(*r).scaled_axis() };
    let theta = w.norm();
    let mut m = Matrix4::zeros();
    if theta < 1e-6 {
        // G⁻¹ = 1 − [ω]/2 + O(θ²): the closed form cancels catastrophically here.
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&w));
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&(p - skew(&w) * p * 0.5));
        return m;
    }
    let k = skew(&(w / theta));
    let g = Matrix3::identity() * theta + k * (1.0 - theta.cos()) + k * k * (theta - theta.sin());
    let v = g.try_inverse().unwrap() * p * theta;
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&w));
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&v);
    m
}

fn rx(t: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, t.cos(), -t.sin(), 0.0, t.sin(), t.cos())
}
fn ry(t: f64) -> Matrix3<f64> {
    Matrix3::new(t.cos(), 0.0, t.sin(), 0.0, 1.0, 0.0, -t.sin(), 0.0, t.cos())
}
fn rz(t: f64) -> Matrix3<f64> {
    Matrix3::new(t.cos(), -t.sin(), 0.0, t.sin(), t.cos(), 0.0, 0.0, 0.0, 1.0)
}

/// CSA positions at the quintic samples, by Eq. 4.2 with matrix log/exp.
fn csa_positions_independent(t_start: &Pose, p_end: &Vector3<f64>, angles: &[f64; 3], n: usize) -> Vec<Vector3<f64>> {
    let r_rel = rx(angles[0]) * ry(angles[1]) * rz(angles[2]);
    let t0 = t_start.to_homogeneous();
    let d = t_start.rotation.transpose() * (p_end - t_start.translation);
    let l = logm4(&r_rel, &d);
    (0..n)
        .map(|k| {
            let tau = k as f64 / (n - 1) as f64;
            let s = 10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5);
            let t = t0 * expm4(&(l * s));
            Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)])
        })
        .collect()
}

fn fitness_independent(t_start: &Pose, path: &[Vector3<f64>], angles: &[f64; 3], n: usize) -> f64 {
    let p_end = path[path.len() - 1];
    let csa = csa_positions_independent(t_start, &p_end, angles, n);
    let mut sum = 0.0;
    for (k, p) in csa.iter().enumerate() {
        let tau = k as f64 / (n - 1) as f64;
        let s = 10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5);
        sum += (p - de_casteljau(path, s)).norm_squared();
    }
    sum.sqrt()
}

// ---- the problem and E -----------------------------------------------------------------------

#[test]
fn fitness_matches_an_independent_computation() {
    let t_start = tilted_start();
    let p0 = t_start.translation;
    let rest = [[0.7, 0.0, 0.5], [0.6, 0.3, 0.6], [0.3, 0.35, 0.4], [0.2, 0.1, 0.2]];
    let path = path_from(&p0, &rest);
    let pts: Vec<Vector3<f64>> = path.control_points().map(|p| Vector3::new(p[0], p[1], p[2])).collect();
    for n in [2, 7, 100] {
        let options = CsaProblemOptions { samples: n, ..CsaProblemOptions::default() };
        let problem = CsaProblem::with_options(t_start, path.clone(), &options).unwrap();
        for angles in [[0.0, 0.0, 0.0], [0.3, -0.5, 1.1], [-1.2, 0.4, -0.7], [2.0, 1.0, 0.2], [1e-9, 0.0, -2e-9]] {
            let mine = fitness_independent(&t_start, &pts, &angles, n);
            let theirs = problem.fitness(&angles);
            assert!((mine - theirs).abs() <= 1e-10 * mine.max(1e-3), "n = {n}, θ = {angles:?}: {mine} vs {theirs}");
            // The reported points and poses agree with the same computation.
            let csa = csa_positions_independent(&t_start, &pts[pts.len() - 1], &angles, n);
            for (a, b) in csa.iter().zip(problem.csa_points(&angles)) {
                assert!((a - b).norm() < 1e-12, "θ = {angles:?}: {a} vs {b}");
            }
            let s = problem.sample_params()[n / 2];
            let pose = problem.pose_at(&angles, s);
            assert!((pose.translation - csa[n / 2]).norm() < 1e-12);
        }
    }
}

#[test]
fn the_fitness_evaluation_does_not_allocate() {
    let (t_start, path) = demo();
    let problem = CsaProblem::new(t_start, path).unwrap();
    let before = allocations();
    let mut sum = 0.0;
    for i in 0..50 {
        sum += problem.fitness(&[0.01 * i as f64, -0.3, 0.7]);
    }
    assert_eq!(allocations(), before, "fitness allocated");
    assert!(sum.is_finite());
}

#[test]
fn fitness_is_periodic_and_sees_only_the_rotation() {
    let (t_start, path) = demo();
    let problem = CsaProblem::new(t_start, path).unwrap();
    let a = [0.4, -0.8, 1.3];
    let e = problem.fitness(&a);
    for i in 0..3 {
        let mut b = a;
        b[i] += 2.0 * PI;
        assert!((problem.fitness(&b) - e).abs() < 1e-12);
    }
    let twin = [a[0] + PI, PI - a[1], a[2] - PI];
    assert!((problem.fitness(&twin) - e).abs() < 1e-12);
    let c = canonical_angles(&twin);
    for i in 0..3 {
        assert!((c[i] - a[i]).abs() < 1e-12, "{c:?} vs {a:?}");
    }
}

#[test]
fn end_rotation_is_eq_4_4_to_4_7() {
    let t_start = tilted_start();
    let path = path_from(&t_start.translation, &[[0.7, 0.0, 0.5], [0.6, 0.3, 0.6]]);
    let problem = CsaProblem::new(t_start, path).unwrap();
    for (a, b, c) in [(0.3, -0.5, 1.1), (-2.5, 1.4, 3.0), (0.0, PI / 2.0, 0.7)] {
        assert!((rot_x(a) - rx(a)).norm() < 1e-15);
        assert!((rot_y(b) - ry(b)).norm() < 1e-15);
        assert!((rot_z(c) - rz(c)).norm() < 1e-15);
        // R_x, R_y, R_z are right-handed rotations about x, y, z.
        assert!((rot_x(a) - Rotation3::from_axis_angle(&Vector3::x_axis(), a).into_inner()).norm() < 1e-15);
        assert!((rot_y(b) - Rotation3::from_axis_angle(&Vector3::y_axis(), b).into_inner()).norm() < 1e-15);
        assert!((rot_z(c) - Rotation3::from_axis_angle(&Vector3::z_axis(), c).into_inner()).norm() < 1e-15);
        let r_end = problem.end_rotation(&[a, b, c]);
        assert!((r_end - t_start.rotation * rx(a) * ry(b) * rz(c)).norm() < 1e-14);
        let t_end = problem.end_pose(&[a, b, c]);
        assert_eq!(t_end.translation, *problem.p_end());
        // Eq. 4.2 reaches T_end at s = 1 and starts at T_start.
        let at_end = problem.pose_at(&[a, b, c], 1.0);
        assert!((at_end.rotation - r_end).norm() < 1e-12 && (at_end.translation - t_end.translation).norm() < 1e-12);
        let at_start = problem.pose_at(&[a, b, c], 0.0);
        assert!((at_start.to_homogeneous() - t_start.to_homogeneous()).norm() < 1e-15);
        // The XYZ decomposition inverts it (gimbal lock included).
        let back = xyz_rotation(&xyz_angles(&xyz_rotation(&[a, b, c])));
        assert!((back - xyz_rotation(&[a, b, c])).norm() < 1e-12);
    }
}

#[test]
fn direction_guess_satisfies_eq_4_11() {
    let t_start = tilted_start();
    let p0 = t_start.translation;
    // First segment (0.2, 0.1, 0.1), last segment of the same length in another direction: 4.11
    // can hold exactly.
    let v1 = Vector3::new(0.2, 0.1, 0.1);
    let v2 = Vector3::new(-0.1, 0.1, -0.2);
    let p1 = p0 + v1;
    let p3 = Vector3::new(0.9, 0.4, 0.2);
    let p2 = p3 - v2;
    let path = Bezier::from_points3(&[p0.into(), p1.into(), p2.into(), p3.into()]).unwrap();
    let problem = CsaProblem::new(t_start, path).unwrap();
    let g = problem.direction_guess();
    let r_end = problem.end_rotation(&g.angles_rad);
    let lhs = t_start.rotation.transpose() * v1; // Eq. 4.8
    let rhs = r_end.transpose() * v2; // Eq. 4.9
    assert!((lhs - rhs).norm() < 1e-14, "Eq. 4.11 residual {}", (lhs - rhs).norm());
    assert!(g.residual_m < 1e-14 && g.min_residual_m < 1e-14 && g.direction_residual < 1e-14);
    assert!((g.fitness - problem.fitness(&g.angles_rad)).abs() == 0.0);

    // Unequal lengths: only the directions can match, and the residual is the least possible.
    let path = path_from(&p0, &[[0.7, 0.0, 0.5], [0.6, 0.3, 0.6], [0.3, 0.35, 0.4]]);
    let problem = CsaProblem::new(t_start, path.clone()).unwrap();
    let g = problem.direction_guess();
    let pts: Vec<Vector3<f64>> = path.control_points().map(|p| Vector3::new(p[0], p[1], p[2])).collect();
    let (v1, v2) = (pts[1] - pts[0], pts[3] - pts[2]);
    let a = t_start.rotation.transpose() * v1;
    let b = problem.end_rotation(&g.angles_rad).transpose() * v2;
    assert!((a.normalize() - b.normalize()).norm() < 1e-12);
    assert!((g.residual_m - (v1.norm() - v2.norm()).abs()).abs() < 1e-12);
    assert!((g.residual_m - g.min_residual_m).abs() < 1e-12);
    // The minimal rotation: its angle is the angle between the two directions.
    let r_rel = xyz_rotation(&g.angles_rad);
    let angle = Rotation3::from_matrix_unchecked(r_rel).angle();
    let between = (t_start.rotation.transpose() * v1).angle(&(t_start.rotation.transpose() * v2));
    assert!((angle - between).abs() < 1e-12);

    // Parallel and opposite end segments.
    let par = Bezier::from_points3(&[p0.into(), (p0 + v1).into(), (p0 + 3.0 * v1).into()]).unwrap();
    let g = CsaProblem::new(t_start, par).unwrap().direction_guess();
    assert!(Rotation3::from_matrix_unchecked(xyz_rotation(&g.angles_rad)).angle() < 1e-12);
    let opp = Bezier::from_points3(&[
        p0.into(),
        (p0 + v1).into(),
        (p0 + 2.0 * v1 + Vector3::z()).into(),
        (p0 + Vector3::z()).into(),
    ])
    .unwrap();
    let problem = CsaProblem::new(t_start, opp).unwrap();
    let g = problem.direction_guess();
    assert!(
        g.direction_residual < 1e-12
            && (Rotation3::from_matrix_unchecked(xyz_rotation(&g.angles_rad)).angle() - PI).abs() < 1e-9
    );
}

// ---- E = 0 on a path that is itself a CSA motion --------------------------------------------

/// A Bézier of order 14 least-squares fitted to the CSA motion of `angles` (sampled at the same
/// quintic s as the problem), and its problem.
fn csa_sampled_problem(angles: [f64; 3]) -> (CsaProblem, f64) {
    let t_start = tilted_start();
    let p_end = t_start.translation + Vector3::new(-0.25, 0.35, 0.15);
    let u: Vec<f64> = (0..=300).map(|k| k as f64 / 300.0).collect();
    let pts: Vec<[f64; 3]> = {
        let probe = CsaProblem::with_options(
            t_start,
            path_from(&t_start.translation, &[p_end.into()]),
            &CsaProblemOptions { end_position: Some(p_end), ..CsaProblemOptions::default() },
        )
        .unwrap();
        u.iter().map(|&s| probe.pose_at(&angles, s).translation.into()).collect()
    };
    let mut path = Bezier::fit(&u, &pts, 14).unwrap();
    // Pin the ends so that the path starts exactly at T_start.
    let mut flat = path.as_flat().to_vec();
    flat[..3].copy_from_slice(t_start.translation.as_slice());
    let m = flat.len();
    flat[m - 3..].copy_from_slice(p_end.as_slice());
    path = Bezier::from_flat(3, flat).unwrap();
    let problem = CsaProblem::new(t_start, path).unwrap();
    let e = problem.fitness(&angles);
    (problem, e)
}

#[test]
fn fitness_is_zero_on_a_csa_path_and_the_solvers_find_it() {
    // A straight path is the pure translation θ = 0 exactly.
    let t_start = tilted_start();
    let line = path_from(&t_start.translation, &[[0.9, 0.1, 0.6]]);
    let problem = CsaProblem::new(t_start, line).unwrap();
    assert!(problem.fitness(&[0.0; 3]) < 1e-15);
    let pso = fit_pso(&problem, &PsoOptions::default(), 1).unwrap();
    assert!(pso.fitness < 1e-4, "PSO on a line: E = {}", pso.fitness);

    // A helix: the CSA motion of known angles, fitted by an order-14 Bézier.
    let truth = [0.6, -0.4, 0.9];
    let (problem, e_truth) = csa_sampled_problem(truth);
    assert!(e_truth < 1e-8, "the fitted Bézier misses its CSA motion by E = {e_truth}");
    assert!(problem.fitness(&[0.6, -0.4, 0.95]) > 1e-3);

    let reference = reference_optimum(&problem, &ReferenceOptions::default()).unwrap();
    assert!(reference.fitness < 1e-8, "reference E = {}", reference.fitness);
    for i in 0..3 {
        assert!((reference.angles_rad[i] - truth[i]).abs() < 1e-6, "{:?} vs {truth:?}", reference.angles_rad);
    }
    let pso = fit_pso(&problem, &PsoOptions::default(), 3).unwrap();
    assert!(pso.fitness < 1e-3, "PSO E = {}", pso.fitness);

    // Q-learning from the Eq. 4.11 guess, with δθ = 0.1° it gets within ~E(θ* ± 0.05°).
    let mut q = QLearningOptions::default();
    q.run.start = CsaStart::DirectionGuess;
    let fit = fit_q_learning(&problem, &q, 5).unwrap();
    assert!(
        fit.fitness < 0.02 && fit.fitness < 0.1 * fit.start_fitness,
        "Q-learning E = {} from {}",
        fit.fitness,
        fit.start_fitness
    );
}

// ---- PSO -------------------------------------------------------------------------------------

#[test]
fn pso_is_deterministic_per_seed_and_beats_the_guess() {
    let (t_start, path) = demo();
    let problem = CsaProblem::new(t_start, path).unwrap();
    let o = PsoOptions::default();
    let a = fit_pso(&problem, &o, 42).unwrap();
    let b = fit_pso(&problem, &o, 42).unwrap();
    assert_eq!(
        (a.angles_rad, a.fitness, &a.history, a.iterations),
        (b.angles_rad, b.fitness, &b.history, b.iterations)
    );
    let c = fit_pso(&problem, &o, 43).unwrap();
    assert_ne!(a.history, c.history, "another seed, another swarm");
    assert_eq!(a.evaluations, 125 * (a.iterations + 1));
    assert_eq!(a.history.len(), a.iterations + 1);
    assert!(a.history.windows(2).all(|w| w[1] <= w[0]), "best-so-far never rises");
    assert!(a.converged && a.iterations < 200);
    let guess = problem.direction_guess();
    for fit in [&a, &c] {
        assert!(fit.fitness <= guess.fitness, "PSO {} vs guess {}", fit.fitness, guess.fitness);
        assert_eq!(fit.solver, CsaMethod::Pso);
        assert!((fit.fitness - problem.fitness(&fit.angles_rad)).abs() < 1e-15);
    }
    // Eq. 4.15 with c1 = 2, c2 = 2.5.
    assert_eq!(poe_ik::pso::constriction(2.0, 2.5), Some(0.5));
}

#[test]
fn pso_gap_to_the_reference_is_small_on_the_demo_path() {
    let (t_start, path) = demo();
    let problem = CsaProblem::new(t_start, path).unwrap();
    let reference = reference_optimum(&problem, &ReferenceOptions::default()).unwrap();
    let guess = problem.direction_guess();
    assert!(reference.fitness <= guess.fitness);
    for seed in 0..3 {
        let fit = fit_pso(&problem, &PsoOptions::default(), seed).unwrap();
        let gap = fit.gap(&reference);
        assert!(gap > -1e-9, "PSO beat the reference by {gap}: the reference is not optimal");
        assert!(gap < 1e-4 * reference.fitness.max(1e-3) + 1e-6, "seed {seed}: gap {gap}");
    }
}

#[test]
fn parallel_pso_is_bit_identical_to_serial() {
    let (t_start, path) = demo();
    let problem = CsaProblem::new(t_start, path).unwrap();
    for per_dim in [false, true] {
        let serial = PsoOptions { random_per_dimension: per_dim, ..PsoOptions::default() };
        let parallel = PsoOptions { parallel: true, ..serial.clone() };
        let (a, b) = (fit_pso(&problem, &serial, 11).unwrap(), fit_pso(&problem, &parallel, 11).unwrap());
        assert_eq!((a.angles_rad, &a.history), (b.angles_rad, &b.history));
    }
}

/// Regression: on this path the optimum lies on the half-turn surface (rotation angle of
/// R_start⁻¹R_end = π), where E jumps between the two screws. A reference polished in the XYZ
/// angles stalled 6.4e-3 m above it and PSO "beat" the reference.
#[test]
fn reference_finds_an_optimum_on_the_half_turn_surface() {
    let (t_start, _) = demo();
    let p = t_start.translation;
    let path = path_from(
        &p,
        &[[0.85, 0.35, 0.35], [0.75, 0.35, 0.60], [0.65, -0.10, 0.60], [0.55, -0.20, 0.40], [0.60, -0.05, 0.30]],
    );
    let problem = CsaProblem::new(t_start, path).unwrap();
    let reference = reference_optimum(&problem, &ReferenceOptions::default()).unwrap();
    let angle = poe_core::so3::rotation_angle(&xyz_rotation(&reference.angles_rad));
    assert!(PI - angle < 1e-6, "the optimum is at a half turn, got {angle}");
    let pso = fit_pso(&problem, &PsoOptions::default(), 0).unwrap();
    assert!(pso.gap(&reference) > -1e-9, "PSO {} below the reference {}", pso.fitness, reference.fitness);
    assert!(reference.fitness < 0.5834, "E_ref = {}", reference.fitness);
}

// ---- Q-learning and DQN ------------------------------------------------------------------------

#[test]
fn q_learning_reduces_e_and_is_deterministic() {
    let (t_start, path) = demo();
    let problem = CsaProblem::new(t_start, path).unwrap();
    let mut o = QLearningOptions::default();
    o.run.max_iterations = 3000;
    let a = fit_q_learning(&problem, &o, 9).unwrap();
    let b = fit_q_learning(&problem, &o, 9).unwrap();
    assert_eq!((a.angles_rad, &a.history), (b.angles_rad, &b.history));
    assert!(a.fitness < a.start_fitness, "E {} from {}", a.fitness, a.start_fitness);
    assert!(a.iterations <= 3000 && a.history.len() == a.iterations + 1);
    assert_eq!(a.solver, CsaMethod::QLearning);
    let c = fit_q_learning(&problem, &o, 10).unwrap();
    assert_ne!(a.start_fitness, c.start_fitness, "the seed draws the initial θ");
    // From the guess, start_fitness is the guess's E.
    o.run.start = CsaStart::DirectionGuess;
    let d = fit_q_learning(&problem, &o, 9).unwrap();
    assert_eq!(d.start_fitness, problem.direction_guess().fitness);
    assert!(d.fitness < d.start_fitness);
}

#[test]
fn dqn_reduces_e_and_is_deterministic() {
    let (t_start, path) = demo();
    let problem = CsaProblem::new(t_start, path).unwrap();
    let mut o = DqnOptions::default();
    o.run.max_iterations = 400;
    o.run.start = CsaStart::Given([1.0, -0.5, 0.5]);
    let a = fit_dqn(&problem, &o, 4).unwrap();
    let b = fit_dqn(&problem, &o, 4).unwrap();
    assert_eq!((a.angles_rad, &a.history), (b.angles_rad, &b.history));
    assert!(a.fitness < a.start_fitness, "E {} from {}", a.fitness, a.start_fitness);
    assert_eq!(a.solver, CsaMethod::Dqn);
    assert_eq!(a.start_fitness, problem.fitness(&[1.0, -0.5, 0.5]));
    let c = fit_dqn(&problem, &o, 5).unwrap();
    assert_ne!(a.history, c.history);
}

#[test]
fn action_table_has_27_moves() {
    let mut seen = std::collections::HashSet::new();
    for a in 0..CSA_ACTIONS {
        let d = action_delta(a);
        assert!(d.iter().all(|x| [-1.0, 0.0, 1.0].contains(x)));
        seen.insert(d.map(|x| x as i8));
    }
    assert_eq!(seen.len(), 27);
    assert_eq!(action_delta(13), [0.0; 3]);
}

// ---- trajectory ------------------------------------------------------------------------------

#[test]
fn a_fit_becomes_the_screw_trajectory() {
    let (t_start, path) = demo();
    let problem = CsaProblem::new(t_start, path).unwrap();
    let fit = fit(&problem, CsaSolver::Pso, &CsaOptions::default(), 0).unwrap();
    let traj = fit.trajectory(&problem, 10.0, TimeScaling::Quintic).unwrap();
    let PathLaw::Screw { from, to } = &traj.path else { panic!("a screw path") };
    assert_eq!(*from, t_start);
    assert_eq!(*to, problem.end_pose(&fit.angles_rad));
    // Sampled on the problem's time grid, the trajectory passes through the fitted CSA points.
    let pts = problem.csa_points(&fit.angles_rad);
    let n = problem.samples();
    for k in [0, 17, n / 2, n - 1] {
        let t = 10.0 * k as f64 / (n - 1) as f64;
        let sample = traj.sample(t);
        assert!((sample.pose.translation - pts[k]).norm() < 1e-12, "sample {k}");
    }
    assert!(problem.trajectory(&fit.angles_rad, 0.0, TimeScaling::Quintic).is_err());
}

// ---- bad inputs --------------------------------------------------------------------------------

#[test]
fn bad_inputs_are_errors() {
    let (t_start, path) = demo();
    let mut nan = t_start;
    nan.translation.x = f64::NAN;
    assert!(matches!(CsaProblem::new(nan, path.clone()), Err(CsaError::NonFinite { .. })));
    let mut skewed = t_start;
    skewed.rotation[(0, 0)] += 0.1;
    assert!(matches!(CsaProblem::new(skewed, path.clone()), Err(CsaError::NotARotation { .. })));
    let flat = Bezier::from_points3(&[[0.0; 3]]).unwrap();
    assert!(matches!(CsaProblem::new(Pose::IDENTITY, flat), Err(CsaError::DegeneratePath)));
    let same = Bezier::from_points3(&[[0.0; 3], [0.0; 3], [0.0; 3]]).unwrap();
    assert!(matches!(CsaProblem::new(Pose::IDENTITY, same), Err(CsaError::DegeneratePath)));
    let planar = Bezier::new(&[[0.0, 0.0], [1.0, 0.0]]).unwrap();
    assert!(matches!(CsaProblem::new(Pose::IDENTITY, planar), Err(CsaError::PathDimension { dim: 2 })));
    let one = CsaProblemOptions { samples: 1, ..CsaProblemOptions::default() };
    assert!(matches!(
        CsaProblem::with_options(t_start, path.clone(), &one),
        Err(CsaError::TooFewSamples { samples: 1 })
    ));
    assert!(matches!(CsaProblem::new(Pose::IDENTITY, path.clone()), Err(CsaError::StartMismatch { .. })));
    let bad_end =
        CsaProblemOptions { end_position: Some(Vector3::new(f64::NAN, 0.0, 0.0)), ..CsaProblemOptions::default() };
    assert!(matches!(CsaProblem::with_options(t_start, path.clone(), &bad_end), Err(CsaError::NonFinite { .. })));
    let e = CsaProblem::new(Pose::IDENTITY, path.clone()).unwrap_err();
    assert!(e.to_string().contains("first control point"), "{e}");

    let problem = CsaProblem::new(t_start, path).unwrap();
    let weak = PsoOptions { c1: 1.0, c2: 1.0, ..PsoOptions::default() };
    assert!(matches!(fit_pso(&problem, &weak, 0), Err(CsaError::InvalidOption { what: "c1 + c2", .. })));
    assert!(fit_pso(&problem, &PsoOptions { constriction: false, ..weak }, 0).is_ok());
    let mut q = QLearningOptions { alpha: f64::NAN, ..QLearningOptions::default() };
    assert!(matches!(fit_q_learning(&problem, &q, 0), Err(CsaError::InvalidOption { what: "alpha", .. })));
    q.alpha = 0.5;
    q.run.window = 1;
    assert!(matches!(fit_q_learning(&problem, &q, 0), Err(CsaError::InvalidOption { what: "window", .. })));
    q.run.window = 500;
    q.epsilon.decay = 2.0;
    assert!(matches!(fit_q_learning(&problem, &q, 0), Err(CsaError::Learner(_))));
    let mut d = DqnOptions::default();
    d.agent.batch_size = 0;
    assert!(matches!(fit_dqn(&problem, &d, 0), Err(CsaError::Learner(_))));
    assert!(matches!(
        reference_optimum(&problem, &ReferenceOptions { grid: [1, 5, 5], ..ReferenceOptions::default() }),
        Err(CsaError::InvalidOption { .. })
    ));
}

#[test]
fn csa_plan_fits_then_tracks_the_screw_and_rejects_lines() {
    use poe_ik::plan::NrOptions;
    use poe_ik::planners::csa::CsaOptions;
    use poe_ik::planners::csa::CsaPlanError;
    use poe_ik::planners::csa::CsaSolver;
    use poe_ik::planners::csa::plan;
    let options = CsaOptions::default();
    let pso_request = || FitRequest { solver: CsaSolver::Pso, options: &options, seed: 1 };
    let model = poe_core::robots::sawyer();
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");
    let mut task = poe_io::task::read(std::path::Path::new(demo), &model).unwrap();
    task.times = (0..=50).map(|k| task.trajectory.duration * k as f64 / 50.0).collect();
    let names: Vec<String> = model.joints().iter().map(|j| j.name.as_str().to_string()).collect();
    let env = poe_core::Environment::default();
    let cp = plan(&model, names.clone(), &task, &env, &pso_request(), &NrOptions::default()).unwrap();
    let p = &cp.planned.plan;
    assert_eq!(p.method, "csa");
    assert!(p.metrics.compute_time_s >= cp.fit.compute_time_s);
    assert!(p.metrics.max_position_error_m < 1e-6, "NR tracks the screw motion exactly");
    // The last sample is the Bézier's end point (the CSA ends at p_end) and the first its start.
    let last = p.achieved.last().unwrap().translation;
    let b = match &task.trajectory.path {
        PathLaw::Bezier(b) => b.clone(),
        _ => unreachable!(),
    };
    let end = b.control_point(b.order());
    assert!((last - Vector3::new(end[0], end[1], end[2])).norm() < 1e-6);
    // The deviation from the path, recomputed here, is positive (no screw fits this curve exactly).
    let dev = p
        .achieved
        .iter()
        .zip(&cp.planned.samples)
        .map(|(a, s)| {
            let q = b.eval(s.scaling.s);
            (a.translation - Vector3::new(q[0], q[1], q[2])).norm()
        })
        .fold(0.0, f64::max);
    assert!((dev - cp.max_bezier_deviation_m).abs() < 1e-12 && dev > 1e-3);
    // A straight line is not a CSA fitting problem.
    let line = Task::line(&model, &task.start_joints, [0.7, 0.2, 0.5], None, 2.0, 0.1).unwrap();
    let err = plan(&model, names, &line, &env, &pso_request(), &NrOptions::default()).unwrap_err();
    assert!(matches!(err, CsaPlanError::NotBezier(_)), "{err}");
    assert!(err.to_string().contains("straight line"));
}
