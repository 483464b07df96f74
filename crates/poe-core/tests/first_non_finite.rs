//! `first_non_finite`, the scan behind every input check: the index of the first NaN or ±∞, by
//! blocks of eight, against the plain scan at every length and position.

use poe_core::first_non_finite;

fn plain(x: &[f64]) -> Option<usize> {
    x.iter().position(|v| !v.is_finite())
}

#[test]
fn every_length_and_position() {
    for len in 0..=40 {
        let clean: Vec<f64> = (0..len).map(|k| (k as f64 * 0.37).sin() * 1e300).collect();
        assert_eq!(first_non_finite(&clean), None, "len {len}");
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in 0..len {
                let mut x = clean.clone();
                x[at] = bad;
                assert_eq!(first_non_finite(&x), Some(at), "len {len}, {bad} at {at}");
                // A second bad entry later, in the same block or another: the first one counts.
                for later in at + 1..len {
                    let mut y = x.clone();
                    y[later] = f64::NAN;
                    assert_eq!(first_non_finite(&y), plain(&y), "len {len}, at {at} and {later}");
                }
            }
        }
    }
    // The largest finite magnitudes and subnormals are finite.
    assert_eq!(first_non_finite(&[f64::MAX, -f64::MAX, f64::MIN_POSITIVE / 2.0, -0.0, 0.0, 1.0, 2.0, 3.0, 4.0]), None);
}
