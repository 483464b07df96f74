//! poe-ik on tree models with mimic joints (poe_core::Model::new_tree): the collision checker's
//! swept-motion bound covers every part point, the fallback capsules follow the tree, and the
//! controller's perturbed model keeps the tree.

use nalgebra::{Matrix3, Vector3};
use poe_core::{Data, Environment, Joint, JointLimits, Link, Model, Pose, Twist};
use poe_ik::collision::{CollisionChecker, Part, PartShape, RobotGeometry, Scene};
use poe_ik::rng::SplitMix64;
use poe_ik::sim::{UncertaintyModel, perturbed_model};

type Rng = SplitMix64;

/// A random unit direction (rejection sampling in the unit ball, away from its centre).
fn direction(rng: &mut Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        if v.norm() > 0.2 && v.norm() <= 1.0 {
            return v.normalize();
        }
    }
}

/// A tree: 0 ← base, 1 on link 1, 2 on link 2, 3 on link 2 (mimics 2, ×−1), 4 prismatic on link
/// 3, 5 on link 5, 6 on link 1 (mimics 1, ×0.6 + 0.2), 7 on link 7; the tool on link 6.
fn tree(rng: &mut Rng) -> Model {
    let parents = [0, 1, 2, 2, 3, 5, 1, 7];
    let mut joints = Vec::new();
    let mut links = Vec::new();
    let mut points: Vec<Vector3<f64>> = Vec::new();
    for (i, &p) in parents.iter().enumerate() {
        let base = if p == 0 { Vector3::zeros() } else { points[p - 1] };
        let point = base + Vector3::new(rng.uniform(0.0, 0.25), rng.uniform(-0.15, 0.15), rng.uniform(0.0, 0.25));
        points.push(point);
        let w = direction(rng);
        let mut j = if i == 4 {
            Joint::prismatic(&format!("j{i}"), Twist::new(0.0, 0.0, 0.0, w.x, w.y, w.z))
        } else {
            let v = -w.cross(&point);
            Joint::revolute(&format!("j{i}"), Twist::new(w.x, w.y, w.z, v.x, v.y, v.z))
        }
        .with_limits(JointLimits { lower: -2.0, upper: 2.0, velocity: 2.0, effort: 50.0 });
        if i == 3 {
            j = j.with_mimic(2, -1.0, 0.0);
        }
        if i == 6 {
            j = j.with_mimic(1, 0.6, 0.2);
        }
        joints.push(j);
        let cg = Pose::from_translation(point + Vector3::new(0.03, -0.02, 0.05));
        links.push(Link::new(&format!("l{i}"), rng.uniform(0.5, 2.0), cg, Matrix3::from_diagonal_element(0.01)));
    }
    let tool = Pose::from_translation(points[5] + Vector3::new(0.1, 0.0, 0.05));
    Model::new_tree(&joints, &parents, &links, tool, 6).unwrap()
}

#[test]
fn the_travel_bound_covers_every_part_point_on_a_mimic_tree() {
    let mut rng = Rng::new(41);
    let model = tree(&mut rng);
    assert!(!model.is_serial());
    let nj = model.joint_count();
    // A sphere on every link (and the base), near its CG.
    let parts: Vec<Part> = (0..=nj)
        .map(|link| {
            let at = if link == 0 { Vector3::zeros() } else { model.links()[link - 1].cg_home.translation };
            Part {
                name: format!("p{link}"),
                link,
                home: Pose::from_translation(at + Vector3::new(0.02, 0.01, -0.03)),
                shape: PartShape::Sphere { radius: 0.04 },
            }
        })
        .collect();
    let geometry = RobotGeometry { parts: parts.clone() };
    let checker = CollisionChecker::new(&model, &geometry, &Scene::default());
    // The oracle: each part's sample points as frames of the model, moved by its FK.
    let mut probe = model.clone();
    let mut samples = Vec::new();
    for p in &parts {
        // Five points per part (the model holds 64 frames: 8 CG frames + 9 parts × 5).
        for d in [Vector3::zeros(), Vector3::x(), -Vector3::y(), Vector3::z(), -Vector3::z()] {
            let home = Pose::from_translation(p.home.translation + d * 0.04);
            samples.push(probe.add_frame("s", p.link, home).unwrap());
        }
    }
    let mut data = Data::new(&probe);
    let n = model.dof();
    let (mut worst_ratio, mut tightest): (f64, f64) = (0.0, f64::INFINITY);
    for _ in 0..8 {
        let q0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.2, 1.2)).collect();
        let q1: Vec<f64> = q0.iter().map(|x| x + rng.uniform(-0.6, 0.6)).collect();
        let bound = checker.travel_bound(&q0, &q1);
        let mut length = vec![0.0; samples.len()];
        let mut prev: Option<Vec<Vector3<f64>>> = None;
        for i in 0..=300 {
            let t = i as f64 / 300.0;
            let q: Vec<f64> = (0..n).map(|k| q0[k] + t * (q1[k] - q0[k])).collect();
            probe.fk_all(&mut data, &q).unwrap();
            let now: Vec<Vector3<f64>> = samples.iter().map(|&f| data.frame_poses()[f].translation).collect();
            if let Some(pp) = &prev {
                for (k, (a, b)) in now.iter().zip(pp).enumerate() {
                    length[k] += (a - b).norm();
                }
            }
            prev = Some(now);
        }
        let longest = length.iter().fold(0.0f64, |a, b| a.max(*b));
        assert!(longest <= bound + 1e-12, "a point travelled {longest} > bound {bound}");
        worst_ratio = worst_ratio.max(longest / bound);
        tightest = tightest.min(bound / longest);
    }
    println!("tree travel bound: longest path / bound ≤ {worst_ratio:.3}, bound / longest ≥ {tightest:.2}");
    assert!(tightest < 20.0, "the bound is not absurdly loose: {tightest}");
}

#[test]
fn fallback_capsules_follow_the_tree() {
    let mut rng = Rng::new(42);
    let model = tree(&mut rng);
    let g = RobotGeometry::capsules_along_chain(&model, 0.03);
    assert_eq!(g.parts.len(), model.joint_count());
    assert_eq!(g.parts.iter().map(|p| p.link).collect::<Vec<_>>(), (1..=model.joint_count()).collect::<Vec<_>>());
    let anchors = poe_ik::collision::chain_anchors(&model);
    assert_eq!(anchors.len(), model.joint_count() + 1);
    // Each anchor lies on its joint's axis at home.
    for (k, a) in anchors[..model.joint_count()].iter().enumerate() {
        let j = model.joint_home(k);
        let z = j.rotation.column(2).into_owned();
        let d = a - j.translation;
        let off_axis =
            if model.all_joints()[k].kind == poe_core::JointKind::Revolute { (d - z * z.dot(&d)).norm() } else { 0.0 };
        assert!(off_axis < 1e-12, "anchor {k} is {off_axis} m off its axis");
    }
    // Link 6 carries the tool: its capsule ends at the tool origin; link 7 (joint 6, a branch
    // with child 7) ends at joint 7's anchor; the leaf link 8 is a sphere at its anchor.
    let end = |p: &Part| match p.shape {
        PartShape::Capsule { half_length, .. } => {
            let (a, b) = (
                p.home.translation + p.home.rotation.column(2) * half_length,
                p.home.translation - p.home.rotation.column(2) * half_length,
            );
            (a, b)
        }
        _ => (p.home.translation, p.home.translation),
    };
    let tool = model.tool_home().translation;
    let (a, b) = end(&g.parts[5]);
    assert!((a - tool).norm() < 1e-12 || (b - tool).norm() < 1e-12);
    let (a, b) = end(&g.parts[6]);
    assert!((a - anchors[7]).norm() < 1e-12 || (b - anchors[7]).norm() < 1e-12);
    assert!(matches!(g.parts[7].shape, PartShape::Sphere { .. }));
}

#[test]
fn the_perturbed_model_keeps_the_tree() {
    let mut rng = Rng::new(43);
    let model = tree(&mut rng);
    let g = Vector3::new(0.0, 0.0, -9.81);
    let (same, g0) = perturbed_model(&model, &g, 0.0, 7, UncertaintyModel::PerLink).unwrap();
    assert_eq!((same.dof(), same.joint_count(), same.parents(), same.tool_link()), (6, 8, model.parents(), 6));
    assert_eq!(g0, g);
    let (pert, _) = perturbed_model(&model, &g, 0.02, 7, UncertaintyModel::PerLink).unwrap();
    let n = model.dof();
    let q: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let (mut d1, mut d2, mut d3) = (Data::new(&model), Data::new(&same), Data::new(&pert));
    let env = Environment::default();
    let t1 = model.rnea(&mut d1, &q, &qd, &qd, &env).unwrap().to_vec();
    let t2 = same.rnea(&mut d2, &q, &qd, &qd, &env).unwrap().to_vec();
    let t3 = pert.rnea(&mut d3, &q, &qd, &qd, &env).unwrap().to_vec();
    let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(diff(&t1, &t2) < 1e-12, "{}", diff(&t1, &t2));
    // ±2 % of the CG offsets moves the torques, but not by much.
    let d = diff(&t1, &t3);
    let scale = t1.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(d > 1e-6 && d < 0.1 * scale, "{d} vs {scale}");
}
