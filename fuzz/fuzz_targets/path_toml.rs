//! The path file (`poe plan --path`): `poe_io::task::parse` for the Sawyer.
//!
//! Oracle: no panic (overflow checks and debug assertions are on), and either a clean error
//! that names the file, or a task that can be planned: 1..=MAX_SAMPLES finite, increasing sample
//! times, one start joint per joint, and a finite desired pose at the first, middle and last
//! sample.
#![no_main]

use libfuzzer_sys::fuzz_target;
use poe_ik::path::time_scaling::MAX_SAMPLES;
use std::sync::OnceLock;

static MODEL: OnceLock<poe_core::Model> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    // Path files are read with `read_to_string`: anything else is refused before parsing.
    let Ok(text) = std::str::from_utf8(data) else { return };
    let model = MODEL.get_or_init(poe_core::robots::sawyer);
    match poe_io::task::parse(text, "fuzz.toml", model) {
        Err(e) => assert!(e.0.starts_with("fuzz.toml: "), "the message does not name the file: {e}"),
        Ok(task) => {
            let t = &task.times;
            assert!(!t.is_empty() && t.len() <= MAX_SAMPLES, "{} samples", t.len());
            assert!(t.iter().all(|x| x.is_finite()) && t.windows(2).all(|w| w[0] < w[1]), "bad sample times");
            assert_eq!(task.start_joints.len(), model.dof());
            for k in [0, t.len() / 2, t.len() - 1] {
                let s = task.trajectory.sample(t[k]);
                let p = s.pose.translation;
                assert!(p.iter().all(|x| x.is_finite()), "accepted task has a non-finite pose at t = {}: {p:?}", t[k]);
            }
        }
    }
});
