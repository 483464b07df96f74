//! The obstacle file (`poe plan --obstacles`): `poe_io::obstacles::parse`.
//!
//! Oracle: no panic, and either a clean error that names the file, or a scene whose margin is
//! finite and ≥ 0, whose shapes have finite positive sizes and finite poses, and whose signed
//! distance to a point is not NaN.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::Vector3;
use poe_ik::collision::Shape;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match poe_io::obstacles::parse(text, "fuzz.toml") {
        Err(e) => assert!(e.0.starts_with("fuzz.toml: "), "the message does not name the file: {e}"),
        Ok(scene) => {
            assert!(scene.margin.is_finite() && scene.margin >= 0.0, "margin {}", scene.margin);
            for o in &scene.obstacles {
                let positive = |x: f64| x.is_finite() && x > 0.0;
                let ok = match o.shape {
                    Shape::Sphere { radius } => positive(radius),
                    Shape::Cuboid { half_extents } => half_extents.iter().all(|x| positive(*x)),
                    Shape::Capsule { radius, half_length } | Shape::Cylinder { radius, half_length } => {
                        positive(radius) && positive(half_length)
                    }
                    Shape::HalfSpace => true,
                };
                assert!(ok, "{}: bad size {:?}", o.name, o.shape);
                let m = o.pose.to_homogeneous();
                assert!(m.iter().all(|x| x.is_finite()), "{}: non-finite pose", o.name);
                let d = o.signed_distance(&Vector3::new(0.1, -0.2, 0.3));
                assert!(!d.is_nan(), "{}: signed distance is NaN", o.name);
            }
        }
    }
});
