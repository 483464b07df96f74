//! Time scalings (Eq. 3.13–3.15, MR Eq. 9.5), sample times and the joint-space line (Eq. 3.7,
//! 3.11, 3.12).

use approx::assert_relative_eq;
use poe_ik::path::time_scaling::MAX_SAMPLES;
use poe_ik::path::time_scaling::ScalingSample;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::TimingError;
use poe_ik::path::time_scaling::joint_line;
use poe_ik::path::time_scaling::joint_line_into;
use poe_ik::path::time_scaling::sample_times;
use proptest::prelude::*;

const BOTH: [TimeScaling; 2] = [TimeScaling::Cubic, TimeScaling::Quintic];

#[test]
fn boundary_values_are_exact() {
    for tf in [0.3, 1.0, 2.0, 10.0, 37.5] {
        for sc in BOTH {
            let a = sc.eval(0.0, tf);
            let b = sc.eval(tf, tf);
            assert_eq!((a.s, a.sd), (0.0, 0.0), "{sc:?} start, tf = {tf}");
            assert_eq!((b.s, b.sd), (1.0, 0.0), "{sc:?} end, tf = {tf}");
        }
        // Eq. 3.14: the quintic also starts and ends with zero acceleration, exactly.
        let a = TimeScaling::Quintic.eval(0.0, tf);
        let b = TimeScaling::Quintic.eval(tf, tf);
        assert_eq!((a.sdd, b.sdd), (0.0, 0.0));
        // The cubic does not: s̈ = ±6/t_f² at the ends (one-sided).
        assert_relative_eq!(TimeScaling::Cubic.eval(0.0, tf).sdd, 6.0 / (tf * tf), max_relative = 1e-15);
        assert_relative_eq!(TimeScaling::Cubic.eval(tf, tf).sdd, -6.0 / (tf * tf), max_relative = 1e-15);
    }
}

#[test]
fn rest_outside_the_motion() {
    for sc in BOTH {
        assert_eq!(sc.eval(-0.1, 2.0), ScalingSample::at_rest(0.0));
        assert_eq!(sc.eval(-1e300, 2.0), ScalingSample::at_rest(0.0));
        assert_eq!(sc.eval(2.0 + 1e-12, 2.0), ScalingSample::at_rest(1.0));
        assert_eq!(sc.eval(f64::INFINITY, 2.0), ScalingSample::at_rest(1.0));
    }
}

#[test]
fn invalid_inputs_give_nan_or_errors() {
    for sc in BOTH {
        for (t, tf) in [(f64::NAN, 1.0), (0.5, 0.0), (0.5, -1.0), (0.5, f64::NAN), (0.5, f64::INFINITY)] {
            let x = sc.eval(t, tf);
            assert!(x.s.is_nan() && x.sd.is_nan() && x.sdd.is_nan() && x.sddd.is_nan(), "{sc:?} t={t} tf={tf}");
        }
        assert_eq!(sc.try_eval(0.5, 0.0), Err(TimingError::InvalidDuration { duration: 0.0 }));
        assert!(matches!(sc.try_eval(f64::NAN, 1.0), Err(TimingError::InvalidTime { .. })));
        assert_eq!(sc.try_eval(0.5, 1.0), Ok(sc.eval(0.5, 1.0)));
    }
    assert_eq!(TimingError::InvalidDuration { duration: -2.0 }.to_string(), "duration must be positive, got -2");
    assert_eq!(TimingError::InvalidDuration { duration: f64::NAN }.to_string(), "duration must be finite, got NaN");
}

#[test]
fn golden_modern_robotics() {
    // MR core.py docstrings: QuinticTimeScaling(2, 0.6) = 0.16308, CubicTimeScaling(2, 0.6) = 0.216.
    assert_relative_eq!(TimeScaling::Quintic.eval(0.6, 2.0).s, 0.16308, epsilon = 1e-14);
    assert_relative_eq!(TimeScaling::Cubic.eval(0.6, 2.0).s, 0.216, epsilon = 1e-14);
}

#[test]
fn symmetric_about_the_midpoint() {
    for sc in BOTH {
        for tf in [1.0, 3.0, 10.0] {
            assert_relative_eq!(sc.eval(tf / 2.0, tf).s, 0.5, epsilon = 1e-15);
            for k in 1..50 {
                let t = tf * k as f64 / 100.0;
                let (a, b) = (sc.eval(t, tf), sc.eval(tf - t, tf));
                assert_relative_eq!(a.s, 1.0 - b.s, epsilon = 1e-14);
                assert_relative_eq!(a.sd, b.sd, epsilon = 1e-13);
                assert_relative_eq!(a.sdd, -b.sdd, epsilon = 1e-12);
            }
        }
    }
}

#[test]
fn peak_velocity_and_acceleration() {
    let tf = 4.0;
    // Closed forms (MR §9.2.2.1): quintic ṡ_max = 15/(8 t_f), cubic 3/(2 t_f), both at t_f/2.
    assert_relative_eq!(TimeScaling::Quintic.eval(tf / 2.0, tf).sd, 15.0 / (8.0 * tf), max_relative = 1e-15);
    assert_relative_eq!(TimeScaling::Cubic.eval(tf / 2.0, tf).sd, 3.0 / (2.0 * tf), max_relative = 1e-15);
    for sc in BOTH {
        let n = 100_000;
        let (mut vmax, mut amax) = (0.0_f64, 0.0_f64);
        for k in 0..=n {
            let x = sc.eval(tf * k as f64 / n as f64, tf);
            assert!(x.s >= 0.0 && x.s <= 1.0, "{sc:?}: s = {} out of [0, 1]", x.s);
            assert!(x.sd >= 0.0, "{sc:?}: s is not monotone (ṡ = {})", x.sd);
            vmax = vmax.max(x.sd);
            amax = amax.max(x.sdd.abs());
        }
        assert_relative_eq!(vmax, sc.peak_sd(tf), max_relative = 1e-12);
        // The quintic's s̈ peak is between grid points; a 1e-5 grid resolves it to ~1e-9.
        assert_relative_eq!(amax, sc.peak_sdd(tf), max_relative = 1e-8);
    }
}

/// Central differences in τ = t/t_f with h = 1e-5·t_f: truncation h²/6·f‴ ≈ 1e-9 of the
/// derivative's scale (the polynomials have O(10–100) coefficients), rounding ε/h ≈ 2e-11; so 1e-7
/// of the scale is a safe bound. The second difference of s uses h = 1e-4·t_f (rounding
/// 4ε/h² ≈ 1e-7, truncation h²/12·s⁗ ≈ 3e-7, against 1e-4).
#[test]
fn derivatives_match_central_differences() {
    for sc in BOTH {
        for tf in [0.5, 2.0, 10.0] {
            let h = 1e-5 * tf;
            let h2 = 1e-4 * tf;
            let scale_v = sc.peak_sd(tf);
            let scale_a = sc.peak_sdd(tf);
            let scale_j = 60.0 / (tf * tf * tf);
            for k in 1..200 {
                let t = tf * k as f64 / 200.0;
                let (m, x, p) = (sc.eval(t - h, tf), sc.eval(t, tf), sc.eval(t + h, tf));
                let sd_fd = (p.s - m.s) / (2.0 * h);
                let sdd_fd = (p.sd - m.sd) / (2.0 * h);
                let sddd_fd = (p.sdd - m.sdd) / (2.0 * h);
                assert!((sd_fd - x.sd).abs() < 1e-7 * scale_v, "{sc:?} ṡ at t={t}: {sd_fd} vs {}", x.sd);
                assert!((sdd_fd - x.sdd).abs() < 1e-7 * scale_a, "{sc:?} s̈ at t={t}: {sdd_fd} vs {}", x.sdd);
                assert!((sddd_fd - x.sddd).abs() < 1e-7 * scale_j, "{sc:?} s⃛ at t={t}: {sddd_fd} vs {}", x.sddd);
                // Second difference of s for s̈ directly.
                let (m2, p2) = (sc.eval(t - h2, tf), sc.eval(t + h2, tf));
                let sdd_fd2 = (p2.s - 2.0 * x.s + m2.s) / (h2 * h2);
                assert!((sdd_fd2 - x.sdd).abs() < 1e-4 * scale_a, "{sc:?} s̈ from s at t={t}");
            }
        }
    }
}

#[test]
fn quintic_jerk_is_finite_and_matches_closed_form() {
    let tf = 2.0;
    // s⃛(0) = s⃛(t_f) = 60/t_f³, s⃛(t_f/2) = −30/t_f³.
    assert_relative_eq!(TimeScaling::Quintic.eval(0.0, tf).sddd, 60.0 / 8.0, max_relative = 1e-15);
    assert_relative_eq!(TimeScaling::Quintic.eval(tf, tf).sddd, 60.0 / 8.0, max_relative = 1e-15);
    assert_relative_eq!(TimeScaling::Quintic.eval(1.0, tf).sddd, -30.0 / 8.0, max_relative = 1e-15);
    assert_eq!(TimeScaling::Cubic.eval(0.7, tf).sddd, -12.0 / 8.0);
}

#[test]
fn serde_names() {
    // The scalings appear in config files as "cubic" / "quintic".
    #[derive(serde::Deserialize)]
    struct Cfg {
        scaling: TimeScaling,
    }
    let c: Cfg = toml::from_str("scaling = \"quintic\"").unwrap();
    assert_eq!(c.scaling, TimeScaling::Quintic);
    let c: Cfg = toml::from_str("scaling = \"cubic\"").unwrap();
    assert_eq!(c.scaling, TimeScaling::Cubic);
}

#[test]
fn sample_times_exact_multiples() {
    let t = sample_times(10.0, 0.01).unwrap();
    assert_eq!(t.len(), 1001);
    assert_eq!(t[0], 0.0);
    assert_eq!(*t.last().unwrap(), 10.0);
    assert_eq!(t[500], 500.0 * 0.01);
    assert!(t.windows(2).all(|w| w[1] > w[0]));
    // The last interval is a full step (no sliver), within rounding.
    assert_relative_eq!(t[1000] - t[999], 0.01, max_relative = 1e-9);

    assert_eq!(sample_times(1.0, 0.1).unwrap().len(), 11);
    assert_eq!(sample_times(0.3, 0.1).unwrap(), vec![0.0, 0.1, 0.2, 0.3]);
    assert_eq!(sample_times(2.0, 2.0).unwrap(), vec![0.0, 2.0]);
    // dt a hair above the duration (0.1·3 rounds up) is still one whole step.
    assert_eq!(sample_times(0.3, 0.1 * 3.0).unwrap(), vec![0.0, 0.3]);
    assert_eq!(sample_times(5.0, 0.001).unwrap().len(), 5001);
}

#[test]
fn sample_times_short_last_interval() {
    let t = sample_times(1.0, 0.3).unwrap();
    assert_eq!(t.len(), 5);
    assert_eq!(t[3], 3.0 * 0.3);
    assert_eq!(t[4], 1.0);
    let t = sample_times(1.05, 0.5).unwrap();
    assert_eq!(t, vec![0.0, 0.5, 1.0, 1.05]);
}

#[test]
fn sample_times_errors() {
    assert_eq!(sample_times(1.0, -0.01), Err(TimingError::InvalidStep { dt: -0.01 }));
    assert_eq!(sample_times(1.0, -0.01).unwrap_err().to_string(), "dt must be positive, got -0.01");
    assert_eq!(sample_times(1.0, 0.0), Err(TimingError::InvalidStep { dt: 0.0 }));
    assert!(matches!(sample_times(1.0, f64::NAN), Err(TimingError::InvalidStep { dt }) if dt.is_nan()));
    assert_eq!(sample_times(1.0, f64::NAN).unwrap_err().to_string(), "dt must be finite, got NaN");
    assert_eq!(sample_times(1.0, f64::INFINITY), Err(TimingError::InvalidStep { dt: f64::INFINITY }));
    assert_eq!(sample_times(0.0, 0.1), Err(TimingError::InvalidDuration { duration: 0.0 }));
    assert_eq!(sample_times(-1.0, 0.1), Err(TimingError::InvalidDuration { duration: -1.0 }));
    assert!(matches!(sample_times(f64::NAN, 0.1), Err(TimingError::InvalidDuration { .. })));
    assert!(matches!(sample_times(f64::INFINITY, 0.1), Err(TimingError::InvalidDuration { .. })));
    assert_eq!(sample_times(1.0, 1.5), Err(TimingError::StepExceedsDuration { dt: 1.5, duration: 1.0 }));
    let e = sample_times(1.0, 1.5).unwrap_err().to_string();
    assert!(e.contains("1.5") && e.contains('1'), "{e}");
}

#[test]
fn sample_times_refuses_too_many() {
    // Exactly MAX_SAMPLES is allowed, one more is not.
    let dt = 1.0 / (MAX_SAMPLES - 1) as f64;
    assert_eq!(sample_times(1.0, dt).unwrap().len(), MAX_SAMPLES);
    let dt = 1.0 / MAX_SAMPLES as f64;
    assert_eq!(
        sample_times(1.0, dt),
        Err(TimingError::TooManySamples { duration: 1.0, dt, samples: MAX_SAMPLES as u64 + 1, max: MAX_SAMPLES })
    );
    // Absurd requests fail fast instead of allocating.
    assert!(matches!(sample_times(1e300, 1e-300), Err(TimingError::TooManySamples { samples: u64::MAX, .. })));
    assert!(matches!(sample_times(1e9, 1e-3), Err(TimingError::TooManySamples { .. })));
    let msg = sample_times(1e9, 1e-3).unwrap_err().to_string();
    assert!(msg.contains("1000000"), "{msg}");
}

proptest! {
    #[test]
    fn sample_times_properties(duration in 1e-3..1e3_f64, steps in 1.0..5000.0_f64) {
        let dt = duration / steps;
        let t = sample_times(duration, dt).unwrap();
        prop_assert_eq!(t[0], 0.0);
        prop_assert_eq!(*t.last().unwrap(), duration);
        prop_assert!(t.windows(2).all(|w| w[1] > w[0]));
        // All but the last interval are dt; the last is in (0, dt].
        for w in t.windows(2).take(t.len() - 2) {
            prop_assert!((w[1] - w[0] - dt).abs() < 1e-9 * duration);
        }
        let last = t[t.len() - 1] - t[t.len() - 2];
        prop_assert!(last > 0.0 && last <= dt * (1.0 + 1e-9));
        prop_assert_eq!(t.len(), (steps - 1e-9 * steps).ceil() as usize + 1);
    }

    #[test]
    fn scaling_stays_in_unit_interval(t in -1.0..3.0_f64, tf in 0.01..10.0_f64) {
        for sc in BOTH {
            let x = sc.eval(t * tf, tf);
            prop_assert!((0.0..=1.0).contains(&x.s));
            prop_assert!(x.sd >= 0.0 && x.sd <= sc.peak_sd(tf) * (1.0 + 1e-12));
        }
    }
}

#[test]
fn joint_line_endpoints_and_rates() {
    let start = [0.0, -1.0, 0.5, 2.0];
    let end = [1.0, 1.0, 0.5, -2.0];
    let tf = 3.0;
    let sc = TimeScaling::Quintic;
    let (q, qd, qdd) = joint_line(&start, &end, &sc.eval(0.0, tf)).unwrap();
    assert_eq!(q, start.to_vec());
    assert_eq!(qd, vec![0.0; 4]);
    assert_eq!(qdd, vec![0.0; 4]);
    let (q, qd, qdd) = joint_line(&start, &end, &sc.eval(tf, tf)).unwrap();
    assert_eq!(q, end.to_vec());
    assert_eq!(qd, vec![0.0; 4]);
    assert_eq!(qdd, vec![0.0; 4]);
    // Mid-motion: θ = (θ₀ + θ₁)/2, θ̇ = Δθ·15/(8t_f).
    let (q, qd, _) = joint_line(&start, &end, &sc.eval(tf / 2.0, tf)).unwrap();
    for i in 0..4 {
        assert_relative_eq!(q[i], 0.5 * (start[i] + end[i]), epsilon = 1e-15);
        assert_relative_eq!(qd[i], (end[i] - start[i]) * 15.0 / (8.0 * tf), epsilon = 1e-15);
    }
}

/// θ̇ and θ̈ from Eq. 3.11–3.12 against central differences of θ(t) (same error budget as above).
#[test]
fn joint_line_rates_match_finite_differences() {
    let start = [0.3, -1.2, 2.0];
    let end = [-0.7, 0.4, 2.5];
    let tf = 2.5;
    let h = 1e-5;
    for sc in BOTH {
        for k in 1..100 {
            let t = tf * k as f64 / 100.0;
            let (qm, _, _) = joint_line(&start, &end, &sc.eval(t - h, tf)).unwrap();
            let (qp, _, _) = joint_line(&start, &end, &sc.eval(t + h, tf)).unwrap();
            let (q, qd, qdd) = joint_line(&start, &end, &sc.eval(t, tf)).unwrap();
            for i in 0..3 {
                let v = (qp[i] - qm[i]) / (2.0 * h);
                let a = (qp[i] - 2.0 * q[i] + qm[i]) / (h * h);
                assert!((v - qd[i]).abs() < 1e-8, "{sc:?} joint {i} t={t}: {v} vs {}", qd[i]);
                assert!((a - qdd[i]).abs() < 1e-4, "{sc:?} joint {i} t={t}: {a} vs {}", qdd[i]);
            }
        }
    }
}

#[test]
fn joint_line_into_checks_sizes() {
    let x = TimeScaling::Cubic.eval(0.5, 1.0);
    let (mut q, mut qd, mut qdd) = ([9.0; 2], [9.0; 2], [9.0; 3]);
    assert_eq!(
        joint_line_into(&[0.0, 1.0], &[1.0, 2.0], &x, &mut q, &mut qd, &mut qdd),
        Err(TimingError::SizeMismatch { what: "qdd", expected: 2, got: 3 })
    );
    assert_eq!(q, [9.0; 2], "outputs untouched on error");
    assert_eq!(
        joint_line(&[0.0, 1.0], &[1.0], &x),
        Err(TimingError::SizeMismatch { what: "end joints", expected: 2, got: 1 })
    );
    assert!(matches!(
        joint_line(&[0.0, f64::NAN], &[1.0, 2.0], &x),
        Err(TimingError::NonFinite { what: "start joints", index: 1, .. })
    ));
    let (q, qd, qdd) = joint_line(&[], &[], &x).unwrap();
    assert!(q.is_empty() && qd.is_empty() && qdd.is_empty());
}

/// The doc examples of time_scaling.rs, run here too.
#[test]
fn doc_examples() {
    let x = TimeScaling::Quintic.eval(0.6, 2.0);
    assert_relative_eq!(x.s, 0.16308, epsilon = 1.0e-12);
    assert_eq!(TimeScaling::Quintic.eval(2.0, 2.0).sdd, 0.0);

    let t = sample_times(10.0, 0.01).unwrap();
    assert_eq!(t.len(), 1001);
    assert_eq!(t[1000], 10.0);
    assert_eq!(sample_times(1.0, 0.3).unwrap(), vec![0.0, 0.3, 0.6, 0.8999999999999999, 1.0]);

    let x = TimeScaling::Quintic.eval(1.0, 2.0);
    let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    joint_line_into(&[0.0, 1.0], &[2.0, 1.0], &x, &mut q, &mut qd, &mut qdd).unwrap();
    assert_eq!(q, [1.0, 1.0]);
    assert_eq!(qd, [2.0 * 15.0 / 16.0, 0.0]);
}
