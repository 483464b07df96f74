//! The dissertation's sinusoidal torque test (Table 3.1, Fig. 3.17) as a regression case: θ_i =
//! sin t / cos t alternating, with exact derivatives, through RNEA on the built-in Sawyer,
//! against `modern_robotics.InverseDynamics` on the same numbers (`golden/mr_table31.json`).

use poe_core::{Data, Environment, robots};
use serde_json::Value;

fn vec(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn table_3_1_torques_match_modern_robotics() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/mr_table31.json")).unwrap();
    let golden: Value = serde_json::from_str(&text).unwrap();
    let model = robots::sawyer();
    let mut data = Data::new(&model);
    let cases = golden["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 101);
    let mut worst = 0.0f64;
    let mut peak = [0.0f64; 7];
    for c in cases {
        let t = c["t"].as_f64().unwrap();
        // The inputs are the table's functions: recompute them here rather than trusting the file.
        let q: Vec<f64> = (0..7).map(|i| if i % 2 == 0 { t.sin() } else { t.cos() }).collect();
        let qd: Vec<f64> = (0..7).map(|i| if i % 2 == 0 { t.cos() } else { -t.sin() }).collect();
        let qdd: Vec<f64> = (0..7).map(|i| if i % 2 == 0 { -t.sin() } else { -t.cos() }).collect();
        let d = poe_core_max_diff(&q, &vec(&c["thetalist"]));
        assert!(d < 1e-14, "t = {t}: inputs differ by {d}"); // numpy vs Rust sin/cos: a few ulp
        let tau = model.rnea(&mut data, &q, &qd, &qdd, &Environment::default()).unwrap();
        let expected = vec(&c["InverseDynamics"]);
        worst = worst.max(poe_core_max_diff(tau, &expected));
        for i in 0..7 {
            peak[i] = peak[i].max(tau[i].abs());
        }
    }
    assert!(worst < 1e-10, "max |poe − MR| = {worst}");
    // Joint 2 carries the largest torque along the sinusoids, as in Fig. 3.17.
    assert!(peak.iter().enumerate().all(|(i, p)| i == 1 || *p < peak[1]), "{peak:?}");
}

fn poe_core_max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}
