//! The jerk stage after TOPP-RA (issue #18 item 2): every limit re-verified by full RNEA at every
//! sample, at rest with zero acceleration at both ends, θ̈ continuous, the slowdown stated (≈ w/T),
//! and a jerk bound met by the smallest window that meets it.

use poe_core::{Data, Environment, robots};
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::smooth_timing::{smooth_timing, with_max_jerk};
use poe_ik::path::toppra::{ToppraError, ToppraOptions, toppra};

#[path = "support/sawyer_line.rs"]
mod sawyer_line;
use sawyer_line::line_path;

fn largest_step(t: &JointTrajectory) -> f64 {
    (1..t.len()).flat_map(|k| (0..7).map(move |j| (t.qdd(k)[j] - t.qdd(k - 1)[j]).abs())).fold(0.0, f64::max)
}

#[test]
fn the_jerk_stage_keeps_the_limits_and_states_its_slowdown() {
    let model = robots::sawyer();
    let path = line_path(&model);
    let env = Environment::default();
    let o = ToppraOptions::from_model(&model, &[10.0; 7], true, [1.0, 1.0, 0.6]);
    let p = toppra(&model, &env, &path, &o).unwrap();
    let raw = p.sample(&path, 1e-3).unwrap();
    let raw_jerk = largest_step(&raw) / 1e-3;
    let w = p.duration() / 10.0;
    let st = smooth_timing(&model, &env, &path, &p, &o, w, 1e-3).unwrap();
    let tr = &st.trajectory;
    assert!(st.stretch >= 1.0 && st.stretch < 1.02, "{}", st.stretch);
    assert!((st.duration_s - st.stretch * (p.duration() + w)).abs() < 1e-12);
    assert!((st.slowdown - (st.duration_s - p.duration()) / p.duration()).abs() < 1e-12);
    assert!(st.slowdown > 0.1 && st.slowdown < 0.12, "{}", st.slowdown);
    assert!(st.peak_jerk < raw_jerk / 5.0, "{} vs {raw_jerk}", st.peak_jerk);
    assert!((tr.t[tr.len() - 1] - st.duration_s).abs() < 1e-12);
    let mut data = Data::new(&model);
    let last = tr.len() - 1;
    let effort = o.effort.as_ref().unwrap();
    for k in 0..=last {
        let tau = model.rnea(&mut data, tr.q(k), tr.qd(k), tr.qdd(k), &env).unwrap().to_vec();
        for j in 0..7 {
            assert!(tr.qd(k)[j].abs() <= o.velocity[j] * (1.0 + 1e-9), "sample {k} joint {j}");
            assert!(tr.qdd(k)[j].abs() <= o.acceleration[j] * (1.0 + 1e-9), "sample {k} joint {j}");
            assert!(tau[j].abs() <= effort[j] * (1.0 + 1e-9), "sample {k} joint {j}: {}", tau[j]);
        }
    }
    let (mut q0, mut q1, mut d, mut dd) = ([0.0; 7], [0.0; 7], [0.0; 7], [0.0; 7]);
    path.eval(0.0, &mut q0, &mut d, &mut dd);
    path.eval(1.0, &mut q1, &mut d, &mut dd);
    for j in 0..7 {
        assert!((tr.q(0)[j] - q0[j]).abs() < 1e-12 && (tr.q(last)[j] - q1[j]).abs() < 1e-9);
        for k in [0, last] {
            assert!(tr.qd(k)[j].abs() < 1e-9 && tr.qdd(k)[j].abs() < 1e-6, "sample {k} joint {j}");
        }
    }
    // θ̈ is continuous: halving the sample period halves its largest step (the raw profile's
    // steps are jumps, which do not shrink).
    let fine = smooth_timing(&model, &env, &path, &p, &o, w, 5e-4).unwrap().trajectory;
    assert!(largest_step(&fine) < 0.6 * largest_step(tr), "{} vs {}", largest_step(&fine), largest_step(tr));
    let raw_fine = p.sample(&path, 5e-4).unwrap();
    assert!(largest_step(&raw_fine) > 0.8 * largest_step(&raw));
}

#[test]
fn a_jerk_bound_is_met_by_the_smallest_window_that_meets_it() {
    let model = robots::sawyer();
    let path = line_path(&model);
    let env = Environment::default();
    let o = ToppraOptions::from_model(&model, &[10.0; 7], false, [1.0; 3]);
    let p = toppra(&model, &env, &path, &o).unwrap();
    let loose = smooth_timing(&model, &env, &path, &p, &o, p.duration() / 10.0, 1e-3).unwrap();
    let bound = loose.peak_jerk;
    let fit = with_max_jerk(&model, &env, &path, &p, &o, bound, 1e-3).unwrap();
    assert!(fit.peak_jerk <= bound && fit.window_s <= p.duration() / 10.0 * 1.6 + 1e-12, "{}", fit.window_s);
    // Half that window would not have met it (the smallest window tried that does).
    if fit.window_s > p.duration() / 100.0 * 1.5 {
        let half = smooth_timing(&model, &env, &path, &p, &o, fit.window_s / 2.0, 1e-3).unwrap();
        assert!(half.peak_jerk > bound);
    }
    assert!(
        matches!(with_max_jerk(&model, &env, &path, &p, &o, 1e-9, 1e-3), Err(ToppraError::Input(m)) if m.contains("lowest peak jerk"))
    );
    assert!(matches!(with_max_jerk(&model, &env, &path, &p, &o, -1.0, 1e-3), Err(ToppraError::Input(_))));
    assert!(
        matches!(smooth_timing(&model, &env, &path, &p, &o, 0.0, 1e-3), Err(ToppraError::Input(m)) if m.contains("window"))
    );
}
