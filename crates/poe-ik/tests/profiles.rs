//! Joint-space profiles and post-processing (`poe_ik::path::profiles`): the §5.3 moving average
//! and finite-difference rates, the QPFJ finite-jerk profile (Eq. 5.14–5.16) and its via-point
//! sewing.

use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::profiles::{Sewing, finite_difference_rates, moving_average, qpfj, qpfj_sew, qpfj_trajectory};
use poe_ik::path::time_scaling::sample_times;

#[test]
fn moving_average_keeps_constants_lines_and_the_ends() {
    let n = 3;
    let len = 40;
    let constant: Vec<f64> = (0..len).flat_map(|_| [1.5, -0.25, 3.0]).collect();
    for w in [1, 3, 5, 9] {
        let f = moving_average(&constant, n, w);
        assert!(f.iter().zip(&constant).all(|(a, b)| (a - b).abs() < 1e-14));
    }
    let line: Vec<f64> = (0..len).flat_map(|k| [0.1 * k as f64, 2.0 - 0.03 * k as f64, 7.0]).collect();
    for w in [3, 5, 7] {
        let f = moving_average(&line, n, w);
        assert!(f.iter().zip(&line).all(|(a, b)| (a - b).abs() < 1e-12), "window {w}");
    }
    // A spike is spread over the window (5 samples, a fifth each); the ends are kept.
    let mut spike = vec![0.0; 11];
    spike[5] = 5.0;
    let f = moving_average(&spike, 1, 5);
    assert_eq!(f[5], 1.0);
    assert_eq!(f[3..8], [1.0; 5]);
    assert_eq!((f[0], f[10]), (0.0, 0.0));
}

#[test]
fn finite_differences_are_exact_for_quadratics_on_uneven_grids() {
    let t = [0.0, 0.1, 0.25, 0.3, 0.55, 0.6, 1.0];
    let q: Vec<f64> = t.iter().map(|t| 2.0 - 3.0 * t + 4.0 * t * t).collect();
    let (qd, qdd) = finite_difference_rates(&t, &q, 1);
    for k in 1..t.len() - 1 {
        assert!((qd[k] - (-3.0 + 8.0 * t[k])).abs() < 1e-12);
        assert!((qdd[k] - 8.0).abs() < 1e-9);
    }
}

#[test]
fn qpfj_meets_its_boundary_conditions_and_derivatives() {
    let start = [0.2, -1.0, 0.5];
    let end = [1.2, 0.5, 0.5];
    let t_end = 3.0;
    let (q0, qd0, qdd0) = qpfj(&start, &end, t_end, 0.0);
    let (q1, qd1, qdd1) = qpfj(&start, &end, t_end, t_end);
    assert_eq!(q0, start.to_vec());
    assert!(q1.iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-15));
    assert!(qd0.iter().chain(&qdd0).chain(&qd1).chain(&qdd1).all(|x| x.abs() < 1e-15));
    // Eq. 5.14 with θ_start = 0: θ_end(10τ³ − 15τ⁴ + 6τ⁵).
    let (q, qd, qdd) = qpfj(&[0.0], &[2.0], t_end, 1.0);
    let tau: f64 = 1.0 / 3.0;
    assert!((q[0] - 2.0 * (10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5))).abs() < 1e-14);
    // Eq. 5.15–5.16 against central differences.
    let h = 1e-5;
    let (qp, qdp, _) = qpfj(&[0.0], &[2.0], t_end, 1.0 + h);
    let (qm, qdm, _) = qpfj(&[0.0], &[2.0], t_end, 1.0 - h);
    assert!(((qp[0] - qm[0]) / (2.0 * h) - qd[0]).abs() < 1e-8);
    assert!(((qdp[0] - qdm[0]) / (2.0 * h) - qdd[0]).abs() < 1e-7);
    // Symmetric: half-way at t_end/2, peak speed 15/8·Δθ/t_end there.
    let (qm, qdm, _) = qpfj(&start, &end, t_end, t_end / 2.0);
    assert!((qm[1] - (-0.25)).abs() < 1e-14 && (qdm[1] - 1.875 * 1.5 / t_end).abs() < 1e-14);
    let traj = qpfj_trajectory(&start, &end, &sample_times(3.0, 0.5).unwrap());
    assert_eq!(traj.len(), 7);
    assert_eq!(traj.q(6), q1.as_slice());
}

#[test]
fn sewing_passes_the_via_points_with_the_chosen_continuity() {
    // A smooth joint trajectory with its exact rates.
    let times = sample_times(4.0, 0.01).unwrap();
    let mut jt = JointTrajectory::new(2);
    for &t in &times {
        jt.push(t, &[t.sin(), 0.3 * t * t], &[t.cos(), 0.6 * t], &[-t.sin(), 0.6]);
    }
    let via = [100, 200, 300];
    for sewing in [Sewing::RestToRest, Sewing::Matched] {
        let s = qpfj_sew(&jt, &via, sewing).unwrap();
        assert_eq!(s.len(), jt.len());
        assert_eq!(s.t, jt.t);
        for &k in via.iter().chain(&[0, 400]) {
            for i in 0..2 {
                assert!((s.q(k)[i] - jt.q(k)[i]).abs() < 1e-12, "{sewing:?} via {k}");
                let (v, a) = match sewing {
                    Sewing::RestToRest => (0.0, 0.0),
                    Sewing::Matched => (jt.qd(k)[i], jt.qdd(k)[i]),
                };
                assert!((s.qd(k)[i] - v).abs() < 1e-9 && (s.qdd(k)[i] - a).abs() < 1e-9, "{sewing:?} via {k}");
            }
        }
        // θ̇ and θ̈ are the derivatives of θ inside every piece (central differences).
        for k in 1..s.len() - 1 {
            if via.contains(&k) {
                continue;
            }
            for i in 0..2 {
                // O(dt²θ⃛/6): θ⃛ ≤ 60Δθ/T³ ≈ 60 rad/s³ for a 1 s rest-to-rest piece.
                let fd = (s.q(k + 1)[i] - s.q(k - 1)[i]) / 0.02;
                assert!((fd - s.qd(k)[i]).abs() < 2e-3, "{sewing:?} sample {k}: {fd} vs {}", s.qd(k)[i]);
            }
        }
    }
    // Matched pieces follow the original closely; rest-to-rest ones stop at every via point.
    let m = qpfj_sew(&jt, &via, Sewing::Matched).unwrap();
    let r = qpfj_sew(&jt, &via, Sewing::RestToRest).unwrap();
    let dev = |s: &JointTrajectory| (0..s.len()).map(|k| (s.q(k)[0] - jt.q(k)[0]).abs()).fold(0.0, f64::max);
    assert!(dev(&m) < 1e-3 && dev(&r) > 1e-2, "{} {}", dev(&m), dev(&r));
    assert!(qpfj_sew(&jt, &[401], Sewing::Matched).is_err());
}
