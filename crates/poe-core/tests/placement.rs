//! Joint placements that relabel axes (poe_core::placement): detection and snapping, the
//! arithmetic-free products against the general ones, and every algorithm that takes the fast
//! path (FK, both Jacobians, the mass matrix) against an independent one on chains whose axes
//! are all ±x, ±y, ±z (the Sawyer's kind), with revolute and prismatic joints.

mod common;
use common::{Rng, axis_aligned_chain, crba_vs_rnea_columns, fd_jacobians};
use nalgebra::{DMatrix, Matrix3, Vector3};
use poe_core::placement::{AxisMap, SNAP};
use poe_core::{Data, Joint, Link, Model, Pose, Twist, robots};

/// All 48 signed permutation matrices.
fn signed_permutations() -> Vec<Matrix3<f64>> {
    let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    let mut out = Vec::new();
    for p in perms {
        for signs in 0..8 {
            let mut m = Matrix3::zeros();
            for j in 0..3 {
                m[(p[j], j)] = if signs & (1 << j) != 0 { -1.0 } else { 1.0 };
            }
            out.push(m);
        }
    }
    out
}

#[test]
fn detects_every_signed_permutation_and_nothing_else() {
    for m in signed_permutations() {
        let a = AxisMap::detect(&m).expect("a signed permutation");
        assert_eq!(a.matrix(), m);
        for j in 0..3 {
            assert_eq!(m[(a.row[j].index(), j)], a.sign[j]);
        }
    }
    let mut rng = Rng(3);
    for _ in 0..100 {
        assert!(AxisMap::detect(&rng.rotation()).is_none());
    }
    // Two entries in one row, a zero column, an entry off by more than SNAP, a NaN.
    let two = Matrix3::new(1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let zero = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0);
    let mut off = Matrix3::identity();
    off[(0, 1)] = 4.0 * SNAP;
    let mut nan = Matrix3::identity();
    nan[(2, 2)] = f64::NAN;
    for m in [two, zero, off, nan] {
        assert!(AxisMap::detect(&m).is_none(), "{m}");
    }
    // Rounding noise of an rpy of π/2 is snapped.
    let (s, c) = std::f64::consts::FRAC_PI_2.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c);
    assert!(c != 0.0 && c.abs() < SNAP);
    assert_eq!(AxisMap::detect(&rx).unwrap().matrix(), Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0));
}

#[test]
fn products_equal_the_general_ones() {
    let mut rng = Rng(5);
    for m in signed_permutations() {
        let a = AxisMap::detect(&m).unwrap();
        let r = rng.rotation();
        // A product with exact 0 and ±1 entries is exact: the same numbers (up to signed zeros).
        assert_eq!(a.right_mul(&r), r * m);
        let v = Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        assert_eq!(a.apply(&v), m * v);
        // place_turn = T · (A, x) · Rot_z(θ), to rounding.
        let t = rng.pose(1.0);
        let x = Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        let theta = rng.uniform(-3.0, 3.0);
        let (s, c) = theta.sin_cos();
        let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let want = t.mul(&Pose::new(m, x)).mul(&Pose::new(rz, Vector3::zeros()));
        let got = a.place_turn(&t, &x, s, c);
        assert!((got.rotation - want.rotation).abs().max() < 1e-15);
        assert!((got.translation - want.translation).abs().max() < 1e-15);
    }
}

#[test]
fn the_sawyer_and_a_urdf_style_chain_take_the_fast_path() {
    let sawyer = robots::sawyer();
    for i in 0..7 {
        assert!(sawyer.joint_placement_axes(i).is_some(), "joint {i}");
    }
    assert!(sawyer.tool_placement_axes().is_some());
    // Axes with the rounding noise of rpy = ±π/2 (what a URDF gives): snapped, and the stored
    // placement is exact.
    let e = 6.123233995736766e-17;
    let axes = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(e, 1.0, -e), Vector3::new(1.0, -e, e)];
    let mut joints = Vec::new();
    let mut links = Vec::new();
    for (i, w) in axes.iter().enumerate() {
        let w = w.normalize();
        let p = Vector3::new(0.1 * i as f64, 0.0, 0.3);
        let v = -w.cross(&p);
        joints.push(Joint::revolute(&format!("j{i}"), Twist::new(w.x, w.y, w.z, v.x, v.y, v.z)));
        links.push(Link::new(&format!("l{i}"), 1.0, Pose::from_translation(p), Matrix3::identity() * 0.01));
    }
    let model = Model::new(&joints, &links, Pose::from_translation(Vector3::new(0.4, 0.0, 0.3))).unwrap();
    for i in 0..3 {
        let a = model.joint_placement_axes(i).expect("snapped");
        assert_eq!(model.joint_relative_home(i).rotation, a.matrix());
    }
    // The snapped model and its body-screw FK (no placements involved) agree.
    let mut data = Data::new(&model);
    let q = [0.4, -1.1, 2.0];
    let t = model.fk_space(&mut data, &q).unwrap();
    let b = model.fk_body(&q).unwrap();
    assert!((t.rotation - b.rotation).abs().max() < 1e-14);
    assert!((t.translation - b.translation).abs().max() < 1e-14);
    // A tilted axis is a general placement.
    let mut tilted = joints.clone();
    let w = Vector3::new(0.3, 1.0, 0.0).normalize();
    tilted[1] = Joint::revolute("j1", Twist::new(w.x, w.y, w.z, 0.0, 0.0, 0.0));
    let model = Model::new(&tilted, &links, Pose::IDENTITY).unwrap();
    assert!(model.joint_placement_axes(1).is_none());
}

#[test]
fn fast_paths_agree_with_independent_algorithms_on_axis_aligned_chains() {
    let mut rng = Rng(11);
    for case in 0..40 {
        let n = 1 + case % 12;
        let model = axis_aligned_chain(&mut rng, n, |i| i % 3 == 1);
        for i in 1..n {
            assert!(model.joint_placement_axes(i).is_some());
        }
        let mut data = Data::new(&model);
        let q = rng.vec(n, -3.0, 3.0);
        // FK: joint frames through the relabelling vs the body-screw product of exponentials.
        let t = model.fk_space(&mut data, &q).unwrap();
        let b = model.fk_body(&q).unwrap();
        assert!((t.rotation - b.rotation).abs().max() < 1e-13, "case {case}: fk");
        assert!((t.translation - b.translation).abs().max() < 1e-13, "case {case}: fk");
        // Jacobians against finite differences, and J_s = Ad_T J_b.
        let (fs, fb) = fd_jacobians(&model, &q);
        let js = model.jacobian_space(&mut data, &q).unwrap().into_owned();
        let jb = model.jacobian_body(&mut data, &q).unwrap().into_owned();
        assert!((&js - &fs).abs().max() < 1e-7, "case {case}: space jacobian");
        assert!((&jb - &fb).abs().max() < 1e-7, "case {case}: body jacobian");
        let ad = t.adjoint();
        let mapped = DMatrix::from_fn(6, n, |r, c| (0..6).map(|k| ad[(r, k)] * jb[(k, c)]).sum::<f64>());
        assert!((&js - mapped).abs().max() < 1e-12, "case {case}: J_s = Ad J_b");
        // The mass matrix (space-frame CRBA) against column-by-column RNEA (Eq. 3.1), which
        // recurses through the relative transforms instead.
        let err = crba_vs_rnea_columns(&model, &q);
        assert!(err < 1e-13, "case {case}: mass matrix vs RNEA columns: {err}");
    }
}
