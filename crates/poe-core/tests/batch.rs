//! Batches (poe_core::batch) against the scalar calls, configuration by configuration: the
//! contract of 1e-14 relative to the largest entry of each result, on the Sawyer, a chain with
//! prismatic joints, and a tree with mimic joints on and off the tool's path (and the largest
//! tree, 32 joints); bits independent of N, of the position in the batch and of the code path
//! (AVX-512, AVX2 and baseline, where the CPU has them); size and finiteness errors.

mod common;
use common::{Rng, random_chain, random_tree};
use poe_core::batch::Simd;
use poe_core::{Data, Environment, Error, Model, Pose, Wrench, robots};

const TOL: f64 = 1e-14;

fn models() -> Vec<(&'static str, Model)> {
    let mut rng = Rng(7);
    let (tree, _) =
        random_tree(&mut rng, &[0, 1, 2, 2, 3, 5, 1, 7], |i| i == 4, &[(3, 2, -1.0, 0.05), (7, 1, 0.6, 0.0)], 6);
    let parents: Vec<usize> = (0..poe_core::MAX_JOINTS).map(|i| if i % 2 == 1 { i } else { i / 2 }).collect();
    let mimics: Vec<(usize, usize, f64, f64)> = (16..poe_core::MAX_JOINTS).map(|i| (i, i - 16, 0.5, 0.1)).collect();
    let (big, _) = random_tree(&mut rng, &parents, |i| i % 7 == 3, &mimics, poe_core::MAX_JOINTS);
    vec![
        ("sawyer", robots::sawyer()),
        ("chain with prismatic joints", random_chain(&mut rng, 9, |i| i % 3 == 1)),
        ("one joint", random_chain(&mut rng, 1, |_| false)),
        ("mimic tree", tree),
        ("32-joint tree", big),
    ]
}

/// Row-major (N, n) inputs: θ, θ̇, θ̈; one configuration has an angle beyond sin/cos's fast range.
fn inputs(model: &Model, count: usize, rng: &mut Rng) -> [Vec<f64>; 3] {
    let n = model.dof();
    let mut q = rng.vec(count * n, -3.0, 3.0);
    if count > 5 {
        q[5 * n] = 2.5e5;
    }
    [q, rng.vec(count * n, -2.0, 2.0), rng.vec(count * n, -3.0, 3.0)]
}

fn pose_numbers(p: &Pose) -> Vec<f64> {
    p.rotation.iter().chain(p.translation.iter()).copied().collect()
}

/// max |a − b| / max |b| (or the absolute gap when b is all zeros).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let gap = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale > 0.0 { gap / scale } else { gap }
}

fn env() -> Environment {
    Environment {
        gravity: nalgebra::Vector3::new(0.3, -1.2, -9.81),
        f_tip: Wrench::new(0.4, -0.2, 0.1, 3.0, -1.0, 2.0),
        friction: 0.07,
    }
}

/// Every batch result of `model` at `count` configurations, on the code path `simd`.
struct Results {
    poses: Vec<Pose>,
    jac: Vec<f64>,
    tau: Vec<f64>,
    mass: Vec<f64>,
}

fn batch(model: &Model, simd: Simd, x: &[Vec<f64>; 3]) -> Results {
    let n = model.dof();
    let count = x[0].len() / n;
    let mut r = Results {
        poses: vec![Pose::IDENTITY; count],
        jac: vec![0.0; count * 6 * n],
        tau: vec![0.0; count * n],
        mass: vec![0.0; count * n * n],
    };
    model.fk_batch_with(simd, &x[0], &mut r.poses).unwrap();
    model.jacobian_batch_with(simd, &x[0], &mut r.jac).unwrap();
    model.rnea_batch_with(simd, &x[0], &x[1], &x[2], &env(), &mut r.tau).unwrap();
    model.mass_matrix_batch_with(simd, &x[0], &mut r.mass).unwrap();
    r
}

#[test]
fn batches_equal_the_scalar_calls() {
    let mut rng = Rng(11);
    for (name, model) in models() {
        let n = model.dof();
        let count = 23; // two whole lane sets of eight and a partial one
        let x = inputs(&model, count, &mut rng);
        let r = batch(&model, poe_core::batch::simd(), &x);
        let mut d = Data::new(&model);
        let mut worst = [0.0f64; 4];
        for k in 0..count {
            let (q, qd, qdd) = (&x[0][k * n..(k + 1) * n], &x[1][k * n..(k + 1) * n], &x[2][k * n..(k + 1) * n]);
            let t = model.fk_space(&mut d, q).unwrap();
            worst[0] = worst[0].max(rel(&pose_numbers(&r.poses[k]), &pose_numbers(&t)));
            let j = model.jacobian_space(&mut d, q).unwrap();
            let rows: Vec<f64> = (0..6).flat_map(|a| (0..n).map(move |b| (a, b))).map(|(a, b)| j[(a, b)]).collect();
            worst[1] = worst[1].max(rel(&r.jac[k * 6 * n..(k + 1) * 6 * n], &rows));
            let tau = model.rnea(&mut d, q, qd, qdd, &env()).unwrap().to_vec();
            worst[2] = worst[2].max(rel(&r.tau[k * n..(k + 1) * n], &tau));
            let m = model.mass_matrix(&mut d, q).unwrap();
            let rows: Vec<f64> = (0..n).flat_map(|a| (0..n).map(move |b| (a, b))).map(|(a, b)| m[(a, b)]).collect();
            worst[3] = worst[3].max(rel(&r.mass[k * n * n..(k + 1) * n * n], &rows));
        }
        for (op, w) in ["fk", "jacobian", "rnea", "mass matrix"].iter().zip(worst) {
            assert!(w <= TOL, "{name}: {op} differs from the scalar call by {w:e} (relative)");
        }
    }
}

fn bits(r: &Results) -> Vec<u64> {
    let mut v: Vec<u64> = r.poses.iter().flat_map(pose_numbers).map(f64::to_bits).collect();
    v.extend(r.jac.iter().chain(&r.tau).chain(&r.mass).map(|x| x.to_bits()));
    v
}

#[test]
fn bits_do_not_depend_on_the_code_path_or_on_the_other_configurations() {
    let mut rng = Rng(12);
    for (name, model) in models() {
        let n = model.dof();
        let x = inputs(&model, 13, &mut rng);
        let a = batch(&model, Simd::Avx512, &x);
        for other in [Simd::Avx2, Simd::Baseline] {
            let b = batch(&model, other, &x);
            assert!(bits(&a) == bits(&b), "{name}: the AVX-512 (if present) and the {other:?} code differ");
        }
        assert!(bits(&a) == bits(&batch(&model, Simd::Avx512, &x)), "{name}: two runs differ");
        // Configuration 6 alone, and in another lane position of a shifted batch.
        let one: [Vec<f64>; 3] = [0, 1, 2].map(|i| x[i][6 * n..7 * n].to_vec());
        let alone = batch(&model, poe_core::batch::simd(), &one);
        let shifted: [Vec<f64>; 3] = [0, 1, 2].map(|i| x[i][n..].to_vec());
        let shifted = batch(&model, poe_core::batch::simd(), &shifted);
        for r in [&alone, &shifted] {
            let k = if std::ptr::eq(r, &alone) { 0 } else { 5 };
            assert_eq!(pose_numbers(&r.poses[k]), pose_numbers(&a.poses[6]), "{name}: fk");
            assert_eq!(r.jac[k * 6 * n..(k + 1) * 6 * n], a.jac[6 * 6 * n..7 * 6 * n], "{name}: jacobian");
            assert_eq!(r.tau[k * n..(k + 1) * n], a.tau[6 * n..7 * n], "{name}: rnea");
            assert_eq!(r.mass[k * n * n..(k + 1) * n * n], a.mass[6 * n * n..7 * n * n], "{name}: mass");
        }
    }
}

#[test]
fn bad_batches_are_errors_naming_the_input() {
    let model = robots::sawyer();
    let mut poses = vec![Pose::IDENTITY; 2];
    let mut q = vec![0.1; 14];
    assert!(matches!(
        model.fk_batch(&q[..13], &mut poses),
        Err(Error::SizeMismatch { what: "joint positions (batch)", .. })
    ));
    assert!(matches!(model.fk_batch(&q, &mut poses[..1]), Err(Error::SizeMismatch { what: "batch poses", .. })));
    q[9] = f64::NAN;
    assert!(matches!(model.fk_batch(&q, &mut poses), Err(Error::NonFinite { index: 9, .. })));
    let e = model.jacobian_batch(&q, &mut vec![0.0; 2 * 42]).unwrap_err();
    assert!(e.to_string().contains("joint positions"), "{e}");
    q[9] = 0.2;
    let mut tau = vec![0.0; 14];
    let qd = vec![0.0; 14];
    let mut qdd = vec![0.0; 14];
    qdd[13] = f64::INFINITY;
    assert!(matches!(
        model.rnea_batch(&q, &qd, &qdd, &Environment::default(), &mut tau),
        Err(Error::NonFinite { what: "joint accelerations (batch)", index: 13 })
    ));
    assert!(matches!(
        model.rnea_batch(&q, &qd[..7], &qdd, &Environment::default(), &mut tau),
        Err(Error::SizeMismatch { what: "joint velocities (batch)", .. })
    ));
    assert!(matches!(model.mass_matrix_batch(&q, &mut vec![0.0; 97]), Err(Error::SizeMismatch { .. })));
    // Overflowing inputs give an error, not infinities.
    let huge = vec![1e200; 14];
    assert!(matches!(
        model.rnea_batch(&q, &huge, &qd, &Environment::default(), &mut tau),
        Err(Error::NonFiniteResult { .. })
    ));
    // An empty batch is fine.
    model.fk_batch(&[], &mut []).unwrap();
    model.rnea_batch(&[], &[], &[], &Environment::default(), &mut []).unwrap();
}
