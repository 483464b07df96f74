//! Self-collision (#16 item 2): the allowed pairs (default rule, Sawyer listing, Robot documents),
//! the self-clearance against a closed form on a folding 3R arm (tests/support/folding_arm.rs),
//! the refinement direction nᵀ(J_a − J_b) against finite differences, the swept check through a
//! crossing the endpoints do not see, and SI-PoE on a task whose plan self-collides unless it
//! avoids it.

#[path = "support/folding_arm.rs"]
mod folding_arm;

use folding_arm::{L, link1_link3};
use poe_core::{Data, Pose};
use poe_ik::Robot;
use poe_ik::collision::{AllowedCollisions, AllowedSource, CONTACT_TOLERANCE, CollisionChecker, Scene};
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::time_scaling::{TimeScaling, sample_times};
use poe_ik::planners::si_poe::{SiPoeOptions, plan_with_checker};

fn arm_checker() -> (poe_core::Model, CollisionChecker) {
    let (model, geometry) = (folding_arm::model(), folding_arm::geometry());
    let allowed = AllowedCollisions::default_rule(&model, &geometry);
    let checker = CollisionChecker::new(&model, &geometry, &Scene::default()).with_self_collision(&geometry, &allowed);
    (model, checker)
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn the_default_rule_allows_adjacent_links_and_checks_link1_against_link3() {
    let (model, geometry) = (folding_arm::model(), folding_arm::geometry());
    let allowed = AllowedCollisions::default_rule(&model, &geometry);
    assert_eq!(allowed.source, AllowedSource::Default { contact_tolerance_m: CONTACT_TOLERANCE });
    let pairs: Vec<[&str; 2]> = allowed.pairs.iter().map(|[a, b]| [a.as_str(), b.as_str()]).collect();
    assert_eq!(pairs, vec![["link1", "link2"], ["link2", "link3"]]);
    let (_, checker) = arm_checker();
    assert_eq!(checker.self_pair_names(), vec![("link1".to_string(), "link3".to_string())]);
    assert!(allowed.describe().starts_with("self-collision: 2 pairs allowed by the default rule"));
}

#[test]
fn self_clearance_matches_the_closed_form_separated_and_penetrating() {
    let (model, checker) = arm_checker();
    let mut data = Data::new(&model);
    let mut rng = Rng(7);
    let (mut inside, mut outside) = (0, 0);
    for _ in 0..2000 {
        let q = [rng.next() * 6.2 - 3.1, rng.next() * 6.2 - 3.1, rng.next() * 6.2 - 3.1];
        let c = checker.self_clearance(&mut data, &q).unwrap();
        let exact = link1_link3(&q);
        assert!((c.distance - exact).abs() < 1e-9, "q {q:?}: {} vs closed form {exact}", c.distance);
        if exact < 0.0 {
            inside += 1;
        } else {
            outside += 1;
            // Witness points |a − b| = d, along the normal from b to a.
            let gap = c.point_a - c.point_b;
            assert!((gap.norm() - c.distance).abs() < 1e-9);
            if c.distance > 1e-6 {
                assert!((gap.normalize() - c.normal).norm() < 1e-6);
            }
        }
    }
    assert!(inside > 20 && outside > 1000, "{inside} penetrating, {outside} separated samples");
}

#[test]
fn the_refinement_direction_is_the_gradient_of_the_self_clearance() {
    let (model, checker) = arm_checker();
    let mut data = Data::new(&model);
    let mut rng = Rng(11);
    let h = 1e-6;
    let mut checked = 0;
    while checked < 200 {
        let q = [rng.next() * 6.2 - 3.1, rng.next() * 6.2 - 3.1, rng.next() * 6.2 - 3.1];
        let c = checker.self_clearance(&mut data, &q).unwrap();
        if !(c.distance > 1e-3 && c.distance < 0.3) {
            continue;
        }
        // g_k = nᵀ(J_a(x_a) − J_b(x_b)) as refine.rs builds it.
        model.jacobian_space(&mut data, &q).unwrap();
        for k in 0..3 {
            let mut v = nalgebra::Vector3::zeros();
            if model.moves(k, c.link_a) {
                v += model.point_jacobian_column(&data, k, c.link_a, &c.point_a);
            }
            if model.moves(k, c.link_b) {
                v -= model.point_jacobian_column(&data, k, c.link_b, &c.point_b);
            }
            let g = c.normal.dot(&v);
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let fd = (checker.self_clearance(&mut data, &qp).unwrap().distance
                - checker.self_clearance(&mut data, &qm).unwrap().distance)
                / (2.0 * h);
            assert!((g - fd).abs() < 1e-5 * (1.0 + fd.abs()), "q {q:?} joint {k}: g {g} vs FD {fd}");
            model.jacobian_space(&mut data, &q).unwrap();
        }
        checked += 1;
    }
}

#[test]
fn the_swept_check_sees_a_crossing_that_both_ends_miss() {
    let (model, checker) = arm_checker();
    let mut data = Data::new(&model);
    // Link 3 swings over link 1: clear at both ends, crossing (−2 cm) in between.
    let (q0, q1) = ([0.0, 2.4, 1.3], [0.0, 2.4, 3.3]);
    let d0 = checker.self_clearance(&mut data, &q0).unwrap().distance;
    let d1 = checker.self_clearance(&mut data, &q1).unwrap().distance;
    assert!(d0 > 0.01 && d1 > 0.01, "ends: {d0}, {d1}");
    let true_min = (0..=20_000)
        .map(|i| {
            let s = i as f64 / 20_000.0;
            link1_link3(&[0.0, 2.4, 1.3 + 2.0 * s])
        })
        .fold(f64::INFINITY, f64::min);
    assert!((true_min - (folding_arm::DZ - 2.0 * folding_arm::R)).abs() < 1e-9);
    let max_travel = 0.002;
    let (c, s) = checker.swept_self_clearance_above(&mut data, &q0, &q1, max_travel, f64::INFINITY).unwrap();
    assert!(c.distance < 0.0 && s > 0.0 && s < 1.0, "swept {} at {s}", c.distance);
    assert!(
        c.distance >= true_min - 1e-12 && c.distance - 0.5 * max_travel <= true_min,
        "{} vs {true_min}",
        c.distance
    );
    // With a floor (the SI-PoE check) the verdict is the same: below the floor.
    let (f, _) = checker.swept_self_clearance_above(&mut data, &q0, &q1, max_travel, 0.012).unwrap();
    assert!(f.distance < 0.012 - 0.5 * max_travel);
    // The bound is twice the single-part travel bound, and covers every pair distance change.
    assert_eq!(checker.self_travel_bound(&q0, &q1), 2.0 * checker.travel_bound(&q0, &q1));
}

#[test]
fn si_poe_avoids_the_self_collision_that_the_plain_plan_runs_into() {
    let (model, checker) = arm_checker();
    let mut data = Data::new(&model);
    // Tool at (0.15, 0.25) with θ1 = 0, link 3 pointing back over link 1; the tool goes straight
    // down onto link 1's axis (any posture with θ1 = 0 puts link 3's capsule into link 1's
    // there): the joint term keeps θ1 near 0, the self-aware plan must turn it.
    let qs = [0.0, 1.0478265874077615, 2.126778479315439];
    let a = model.fk_space(&mut data, &qs).unwrap();
    assert!((a.translation - nalgebra::Vector3::new(0.15, 0.25, 0.0)).norm() < 1e-9);
    let end = nalgebra::Vector3::new(0.15, 0.0, 0.0);
    let traj = CartesianTrajectory::line(&a, &Pose::new(a.rotation, end), 2.0, TimeScaling::Quintic);
    let times = sample_times(2.0, 0.05).unwrap();
    let off = SiPoeOptions { self_collision: Some(false), ..SiPoeOptions::default() };
    let plain = plan_with_checker(&model, &checker, &Scene::default(), &traj, &times, &qs, &off).unwrap();
    let hit = plain.report.min_self_clearance.clone().unwrap();
    let nq = plain.trajectory.q.len();
    println!("plain end q {:?} hit {:?}", &plain.trajectory.q[nq - 3..], hit);
    assert!(hit.distance_m < 0.0, "the plain plan should self-collide, min {}", hit.distance_m);
    assert_eq!(hit.parts, ["link1".to_string(), "link3".to_string()]);
    assert_eq!(plain.report.self_margin_m, None);
    let on = SiPoeOptions::default();
    let aware = plan_with_checker(&model, &checker, &Scene::default(), &traj, &times, &qs, &on).unwrap();
    let min = aware.report.min_self_clearance.clone().unwrap();
    assert_eq!(aware.report.self_margin_m, Some(on.self_margin));
    assert!(min.distance_m >= on.self_margin - 0.5 * on.max_travel, "self-aware min {}", min.distance_m);
    assert!(aware.report.max_position_error_m <= 1e-4);
    // Independent check: the closed form on a fine resampling of the joint path.
    let q = &aware.trajectory.q;
    for k in 1..times.len() {
        for j in 0..=50 {
            let s = j as f64 / 50.0;
            let x: Vec<f64> = (0..3).map(|i| q[(k - 1) * 3 + i] + s * (q[k * 3 + i] - q[(k - 1) * 3 + i])).collect();
            assert!(link1_link3(&x) >= on.self_margin - on.max_travel, "segment {k} at {s}: {}", link1_link3(&x));
        }
    }
    let _ = L;
    println!("plain min {} self-aware min {}", hit.distance_m, min.distance_m);
}

#[test]
fn the_sawyer_default_rule_lists_its_allowed_pairs() {
    let r = Robot::sawyer();
    let a = &r.allowed_collisions;
    let names: Vec<String> = a.pairs.iter().map(|[x, y]| format!("{x}–{y}")).collect();
    assert_eq!(
        names,
        [
            "head–right_arm_base_link",
            "head–right_l1",
            "head–right_l1_2",
            "right_arm_base_link–right_l0",
            "right_arm_base_link–right_l1_2",
            "right_hand–right_l5",
            "right_l0–right_l1",
            "right_l0–right_l1_2",
            "right_l1–right_l2",
            "right_l1–right_l2_2",
            "right_l1_2–right_l2",
            "right_l1_2–right_l2_2",
            "right_l2–right_l3",
            "right_l2_2–right_l3",
            "right_l3–right_l4",
            "right_l3–right_l4_2",
            "right_l4–right_l5",
            "right_l4_2–right_l5",
            "right_l5–right_l6",
        ]
    );
    let checker = r.checker(&Scene::default());
    assert_eq!(checker.num_self_pairs(), 78 - 19 - 5, "13 parts: 78 pairs, 19 allowed, 5 on one body");
    assert!(a.describe().starts_with("self-collision: 19 pairs allowed by the default rule"));
    assert!(r.notes.is_empty(), "the built-in robot's fixed rule is not a note: {:?}", r.notes);
    // The reference posture is self-clear by the default margin.
    let mut data = Data::new(&r.model);
    let c = checker.self_clearance(&mut data, &[0.0; 7]).unwrap();
    assert!(c.distance > CONTACT_TOLERANCE, "{}", c.distance);
}

#[test]
fn robot_documents_keep_their_allowed_pairs_and_old_ones_get_the_default_rule() {
    let mut r = Robot::sawyer();
    r.set_allowed_collisions(AllowedCollisions::from_pairs(
        AllowedSource::Srdf { path: Some("x.srdf".into()) },
        &[("right_l0", "right_l4")],
    ));
    let json = serde_json::to_value(&r).unwrap();
    let back: Robot = serde_json::from_value(json.clone()).unwrap();
    assert_eq!(back.allowed_collisions, r.allowed_collisions);
    let mut old = json;
    old.as_object_mut().unwrap().remove("allowed_collisions");
    let back: Robot = serde_json::from_value(old).unwrap();
    assert_eq!(back.allowed_collisions, Robot::sawyer().allowed_collisions);
    // The SRDF note of the saved robot was replaced by the default rule's.
    assert_eq!(back.notes.iter().filter(|n| n.starts_with("self-collision:")).count(), 1);
    assert!(back.notes.iter().any(|n| n.contains("by the default rule")));
}
