//! SI-PoE (dissertation ch. 5): the structure of Table 5.1, collision freedom of the default mode
//! on randomised obstacle sets checked by an independent distance computation (points sampled
//! on the link primitives, posed by the PoE product, against `Obstacle::signed_distance` — not
//! the planner's parry checker), the 0.1 mm accuracy and the limits, determinism across rayon
//! thread counts, infeasible tasks reported by waypoint, and the post-processing functions
//! (moving average, finite differences, QPFJ and its sewing).

use nalgebra::{Matrix3, Vector3};
use poe_core::se3::exp6;
use poe_core::so3::rpy_to_rotation;
use poe_core::{Data, Model, Pose, robots};
use poe_ik::collision::Obstacle;
use poe_ik::collision::Scene;
use poe_ik::collision::Shape;
use poe_ik::collision::{CollisionChecker, Part, PartShape, RobotGeometry};
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::ik::tracking::track;
use poe_ik::path::bezier::Bezier;
use poe_ik::path::cartesian::CartesianTrajectory;
use poe_ik::path::cartesian::OrientationLaw;
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::joint::JointTrajectory;
use poe_ik::path::profiles::finite_difference_rates;
use poe_ik::path::task::Task;
use poe_ik::path::time_scaling::TimeScaling;
use poe_ik::path::time_scaling::sample_times;
use poe_ik::planners::si_poe::Init;
use poe_ik::planners::si_poe::Mode;
use poe_ik::planners::si_poe::SiPoeError;
use poe_ik::planners::si_poe::SiPoeOptions;
use poe_ik::planners::si_poe::SiPoePlan;
use poe_ik::planners::si_poe::plan;
use poe_ik::planners::si_poe::plan_many;
use poe_ik::planners::si_poe::plan_with_checker;

/// A bent posture with the tool at (0.528, 0.545, 0.317) m, 19 cm clear of the thesis spheres.
const START: [f64; 7] = [0.6, -0.8, 0.0, 1.6, 0.0, -0.8, 0.0];
/// Another bent posture on the other side (tool at about (0.47, −0.41, 0.42) m).
const START_B: [f64; 7] = [-0.5, -0.6, 0.3, 1.2, 0.2, -0.6, 0.0];

/// Bézier paths from a start posture's tool position through the given control points.
fn paths() -> Vec<([f64; 7], Vec<[f64; 3]>)> {
    vec![
        (START, vec![[0.75, 0.35, 0.6], [0.8, 0.0, 0.65], [0.75, -0.3, 0.55]]),
        (START, vec![[0.6, 0.5, 0.6], [0.4, 0.4, 0.6]]),
        (START_B, vec![[0.5, -0.5, 0.6], [0.3, -0.6, 0.3]]),
    ]
}

/// Position-only Bézier task from the tool position at `q0` (orientation free, quintic scaling).
fn bezier_task(model: &Model, q0: &[f64], rest: &[[f64; 3]], duration: f64) -> CartesianTrajectory {
    let t0 = model.fk_space(&mut Data::new(model), q0).unwrap();
    let p = t0.translation;
    let mut pts = vec![[p.x, p.y, p.z]];
    pts.extend_from_slice(rest);
    CartesianTrajectory {
        path: PathLaw::Bezier(Bezier::from_points3(&pts).unwrap()),
        orientation: OrientationLaw::Free(t0.rotation),
        duration,
        scaling: TimeScaling::Quintic,
    }
}

fn thesis_scene(margin: f64) -> Scene {
    Scene { margin, ..Scene::thesis_spheres() }
}

/// Max and mean tool position error of a joint trajectory against its task, by plain FK.
fn tool_errors(model: &Model, p: &SiPoePlan) -> (f64, f64) {
    let mut data = Data::new(model);
    let mut errs = Vec::new();
    for k in 0..p.trajectory.len() {
        let t = model.fk_space(&mut data, p.trajectory.q(k)).unwrap();
        errs.push((t.translation - p.samples[k].pose.translation).norm());
    }
    (errs.iter().cloned().fold(0.0, f64::max), errs.iter().sum::<f64>() / errs.len() as f64)
}

// -------------------------------------------------------------------------------------------
// The independent clearance oracle.

/// Points on the surface of a part (spacing ≈ h) and on its core (centre, axis or centre
/// lines), in the part frame. The core points catch an obstacle wholly inside a part.
fn part_points(shape: &PartShape, h: f64) -> Vec<Vector3<f64>> {
    fn ring(r: f64, z: f64, h: f64, out: &mut Vec<Vector3<f64>>) {
        let m = ((std::f64::consts::TAU * r / h).ceil() as usize).max(6);
        for i in 0..m {
            let a = std::f64::consts::TAU * i as f64 / m as f64;
            out.push(Vector3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    fn sphere(r: f64, h: f64, out: &mut Vec<Vector3<f64>>) {
        // Fibonacci lattice: equal-area points.
        let m = ((4.0 * std::f64::consts::PI * r * r / (h * h)).ceil() as usize).max(12);
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        for i in 0..m {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / m as f64;
            let rho = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            out.push(Vector3::new(r * rho * a.cos(), r * rho * a.sin(), r * z));
        }
    }
    let steps = |len: f64| ((len / h).ceil() as usize).max(1);
    let mut out = Vec::new();
    match *shape {
        PartShape::Sphere { radius } => {
            sphere(radius, h, &mut out);
            out.push(Vector3::zeros());
        }
        PartShape::Capsule { radius, half_length } => {
            let m = steps(2.0 * half_length);
            for i in 0..=m {
                let z = -half_length + 2.0 * half_length * i as f64 / m as f64;
                ring(radius, z, h, &mut out);
                out.push(Vector3::new(0.0, 0.0, z));
            }
            let mut caps = Vec::new();
            sphere(radius, h, &mut caps);
            out.extend(caps.iter().map(|p| p + Vector3::new(0.0, 0.0, half_length.copysign(p.z))));
        }
        PartShape::Cylinder { radius, half_length } => {
            let m = steps(2.0 * half_length);
            for i in 0..=m {
                let z = -half_length + 2.0 * half_length * i as f64 / m as f64;
                ring(radius, z, h, &mut out);
                out.push(Vector3::new(0.0, 0.0, z));
            }
            let rings = steps(radius);
            for j in 1..rings {
                let r = radius * j as f64 / rings as f64;
                ring(r, half_length, h, &mut out);
                ring(r, -half_length, h, &mut out);
            }
        }
        // The vertices only (no hull parts in these tests' geometries).
        PartShape::ConvexHull { ref vertices } => out.extend(vertices.iter().copied()),
        PartShape::Cuboid { half_extents: e } => {
            for axis in 0..3 {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let (mu, mv) = (steps(2.0 * e[u]), steps(2.0 * e[v]));
                for side in [-1.0, 1.0] {
                    for i in 0..=mu {
                        for j in 0..=mv {
                            let mut p = Vector3::zeros();
                            p[axis] = side * e[axis];
                            p[u] = -e[u] + 2.0 * e[u] * i as f64 / mu as f64;
                            p[v] = -e[v] + 2.0 * e[v] * j as f64 / mv as f64;
                            out.push(p);
                        }
                    }
                }
            }
            out.push(Vector3::zeros());
        }
    }
    out
}

/// The oracle: parts posed by the product of exponentials T = e^{[S_1]θ_1}⋯e^{[S_L]θ_L}·M_part
/// (Eq. 5.9), min over sampled part points and obstacles of the exact signed distance.
struct Oracle {
    parts: Vec<(usize, Pose, Vec<Vector3<f64>>, f64)>,
    obstacles: Vec<Obstacle>,
}

impl Oracle {
    const SPACING: f64 = 0.005;

    fn new(model: &Model, geometry: &RobotGeometry, scene: &Scene) -> Oracle {
        let parts = geometry
            .parts
            .iter()
            .filter(|p: &&Part| p.link <= model.dof())
            .map(|p| (p.link, p.home, part_points(&p.shape, Self::SPACING), p.shape.bounding_radius()))
            .collect();
        Oracle { parts, obstacles: scene.obstacles.clone() }
    }

    fn bound(o: &Obstacle) -> Option<f64> {
        match o.shape {
            Shape::Sphere { radius } => Some(radius),
            Shape::Cuboid { half_extents } => Some(half_extents.norm()),
            Shape::Capsule { radius, half_length } => Some(radius + half_length),
            Shape::Cylinder { radius, half_length } => Some(radius.hypot(half_length)),
            Shape::HalfSpace => None,
        }
    }

    /// Sampled clearance at q: an upper bound on the true clearance within Oracle::SPACING.
    fn clearance(&self, model: &Model, q: &[f64]) -> f64 {
        let mut chain = vec![Pose::IDENTITY];
        for k in 0..model.dof() {
            let next = chain[k].mul(&exp6(&model.space_screw(k), q[k]));
            chain.push(next);
        }
        let mut best = f64::INFINITY;
        for (link, home, pts, bound) in &self.parts {
            let t = chain[*link].mul(home);
            for o in &self.obstacles {
                // Skip pairs whose bounding balls are farther apart than the best so far.
                if let Some(b) = Self::bound(o)
                    && (t.translation - o.pose.translation).norm() - bound - b > best
                {
                    continue;
                }
                for p in pts {
                    best = best.min(o.signed_distance(&t.transform_point(p)));
                }
            }
        }
        best
    }
}

/// The oracle agrees with the planner's checker to within the sampling spacing (sampled ≥ exact).
#[test]
fn the_oracle_agrees_with_the_checker() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let scene = Scene {
        margin: 0.0,
        obstacles: vec![
            Obstacle::sphere("s", Vector3::new(0.5, 0.1, 0.45), 0.05),
            Obstacle {
                name: "b".into(),
                shape: Shape::Cuboid { half_extents: Vector3::new(0.04, 0.03, 0.05) },
                pose: Pose::new(rpy_to_rotation(0.3, -0.2, 0.5), Vector3::new(0.35, 0.3, 0.5)),
            },
        ],
    };
    let oracle = Oracle::new(&model, &geometry, &scene);
    let checker = CollisionChecker::new(&model, &geometry, &scene);
    let mut data = Data::new(&model);
    let mut rng = Rng(7);
    let mut separated = 0;
    for _ in 0..40 {
        let q: Vec<f64> = START.iter().map(|x| x + rng.uniform(-0.6, 0.6)).collect();
        let exact = checker.clearance(&mut data, &q).unwrap().distance;
        let sampled = oracle.clearance(&model, &q);
        // Separated: the sampled distance bounds the exact one from above, within the spacing.
        // Penetrating, the two measure different things (the checker: −depth of the smallest
        // separating translation; the oracle: the deepest sampled point), but both are < 0.
        if exact > 0.0 {
            assert!(
                sampled >= exact - 1e-9 && sampled <= exact + Oracle::SPACING,
                "q {q:?}: sampled {sampled} vs checker {exact}"
            );
            separated += 1;
        } else {
            assert!(sampled < Oracle::SPACING, "q {q:?}: sampled {sampled} vs checker {exact}");
        }
    }
    assert!(separated >= 5, "only {separated} separated postures");
}

/// SplitMix64 for the test's own random choices.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

// -------------------------------------------------------------------------------------------
// Table 5.1: structured vs random initial swarm, same iteration budget.

/// Pooled mean tool error of the faithful mode over the three paths and `seeds` seeds, for both
/// initialisations, with the fitness goal at 0 so that every waypoint gets the full 20
/// iterations (Table 5.1: "both methods were not able to meet the fitness criterion") and no
/// moving average (the comparison is of the swarm's own answers).
fn pooled_errors(dt: f64, seeds: u64) -> (f64, f64) {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let scene = thesis_scene(0.0);
    let times = sample_times(10.0, dt).unwrap();
    let mut sums = [0.0; 2];
    let mut count = 0;
    for (q0, rest) in paths() {
        let traj = bezier_task(&model, &q0, &rest, 10.0);
        for seed in 0..seeds {
            for (j, init) in [Init::Structured, Init::Random].into_iter().enumerate() {
                let opts =
                    SiPoeOptions { init, seed, fitness_goal: 0.0, filter_window: Some(1), ..SiPoeOptions::faithful() };
                let p = plan(&model, &geometry, &scene, &traj, &times, &q0, &opts).unwrap();
                assert!(p.report.waypoints.iter().all(|w| w.iterations == 20));
                sums[j] += tool_errors(&model, &p).1;
            }
            count += 1;
        }
    }
    (sums[0] / count as f64, sums[1] / count as f64)
}

/// Table 5.1, "1 point IK": one waypoint far from the previous solution (the path's end, 10 s
/// away). Particles ±1 rad on one joint reach it; θ_p + U[−0.01, 0.01] does not in 20 iterations.
/// Measured: 17 mm vs 150 mm pooled mean (the mean includes the exact t = 0 sample).
#[test]
fn table_5_1_structured_init_beats_random_for_one_point() {
    let (structured, random) = pooled_errors(10.0, 4);
    assert!(structured < 0.3 * random, "structured {structured} m, random {random} m");
}

/// Table 5.1, "Trajectory IK": along a path with waypoints 1 s apart the structured swarm is at
/// least as accurate as the random one in the same number of iterations (measured 1.5 mm vs
/// 6.6 mm). On densely sampled paths (0.1 s) the order reverses in our runs (0.31 vs 0.20 mm):
/// the previous solution is then already within the random swarm's reach; see the next test.
#[test]
fn table_5_1_structured_init_at_least_as_accurate_along_a_path() {
    let (structured, random) = pooled_errors(1.0, 3);
    assert!(structured <= random, "structured {structured} m, random {random} m");
}

/// On a densely sampled path the initialisation hardly matters: both stay sub-millimetre.
#[test]
fn on_dense_paths_both_initialisations_are_sub_millimetre() {
    let (structured, random) = pooled_errors(0.1, 1);
    assert!(structured < 1e-3 && random < 1e-3, "structured {structured} m, random {random} m");
    assert!(structured < 3.0 * random && random < 3.0 * structured);
}

// -------------------------------------------------------------------------------------------
// The faithful mode.

#[test]
fn faithful_mode_keeps_the_virtual_points_out_and_filtering_smooths() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let scene = thesis_scene(0.0);
    let (q0, rest) = paths().remove(0);
    let traj = bezier_task(&model, &q0, &rest, 10.0);
    let times = sample_times(10.0, 0.1).unwrap();
    let raw = SiPoeOptions { filter_window: Some(1), ..SiPoeOptions::faithful() };
    let p = plan(&model, &geometry, &scene, &traj, &times, &q0, &raw).unwrap();
    assert_eq!(p.trajectory.len(), times.len());
    // Eq. 5.10 at every sample: the 8 points (7 CGs + tool) stay outside the spheres.
    assert!(p.report.min_virtual_point_distance_m.unwrap() >= 0.0);
    // The swarm's own accuracy: millimetres, as in §5.3 (the thesis reports 4–13 mm).
    assert!(p.report.max_position_error_m < 0.02, "{}", p.report.max_position_error_m);
    // The real geometry is reported too (it may well penetrate: points are not links).
    assert!(p.report.min_clearance.is_some());
    // Filtering (window 5) leaves a trajectory with smaller second differences.
    let f = plan(&model, &geometry, &scene, &traj, &times, &q0, &SiPoeOptions::faithful()).unwrap();
    let roughness = |j: &JointTrajectory| -> f64 {
        (1..j.len() - 1)
            .map(|k| (0..7).map(|i| (j.q(k + 1)[i] - 2.0 * j.q(k)[i] + j.q(k - 1)[i]).abs()).sum::<f64>())
            .sum()
    };
    assert!(roughness(&f.trajectory) < roughness(&p.trajectory));
    assert_eq!(f.report.unfiltered_max_position_error_m, Some(p.report.max_position_error_m));
    // Rates are finite differences of the filtered positions.
    let (qd, _) = finite_difference_rates(&f.trajectory.t, &f.trajectory.q, 7);
    assert_eq!(qd, f.trajectory.qd);
}

// -------------------------------------------------------------------------------------------
// The default mode: collision freedom, accuracy, limits.

/// Checks a default-mode plan with the oracle at every sample and at 3 points of every segment,
/// the tool error at every sample, and the joint position and velocity limits. Returns the
/// oracle's minimum clearance.
fn check_default_plan(model: &Model, oracle: &Oracle, margin: f64, p: &SiPoePlan) -> f64 {
    let j = &p.trajectory;
    let mut min = f64::INFINITY;
    for k in 0..j.len() {
        let fractions: &[f64] = if k + 1 < j.len() { &[0.0, 0.25, 0.5, 0.75] } else { &[0.0] };
        for &s in fractions {
            let q: Vec<f64> = (0..7)
                .map(|i| if s == 0.0 { j.q(k)[i] } else { j.q(k)[i] + s * (j.q(k + 1)[i] - j.q(k)[i]) })
                .collect();
            let d = oracle.clearance(model, &q);
            assert!(d >= margin, "sample {k} + {s}: independent clearance {d} < margin {margin}");
            min = min.min(d);
        }
        assert!(model.within_limits(j.q(k)), "sample {k} outside the position limits");
        if k > 0 {
            let dt = j.t[k] - j.t[k - 1];
            for i in 0..7 {
                let speed = (j.q(k)[i] - j.q(k - 1)[i]).abs() / dt;
                assert!(
                    speed <= model.joints()[i].limits.velocity * (1.0 + 1e-9),
                    "sample {k} joint {i}: {speed} rad/s"
                );
            }
        }
    }
    let (max_err, _) = tool_errors(model, p);
    assert!(max_err <= 1e-4, "tool error {max_err} m");
    assert!((p.report.max_position_error_m - max_err).abs() < 1e-12);
    min
}

/// A sphere or a box on a link of the NR solution, with the desired tool path at least
/// `tool_clear` away, or `None` if this draw does not qualify.
fn obstacle_on_nr_path(
    rng: &mut Rng,
    model: &Model,
    geometry: &RobotGeometry,
    nr: &JointTrajectory,
    desired: &[Vector3<f64>],
    tool_clear: f64,
) -> Option<Obstacle> {
    let k = 10 + (rng.next() * (nr.len() - 20) as f64) as usize;
    // Elbow and forearm parts (links 3–5).
    let candidates: Vec<&Part> = geometry.parts.iter().filter(|p| (3..=5).contains(&p.link)).collect();
    let part = candidates[(rng.next() * candidates.len() as f64) as usize % candidates.len()];
    let mut chain = Pose::IDENTITY;
    for i in 0..part.link {
        chain = chain.mul(&exp6(&model.space_screw(i), nr.q(k)[i]));
    }
    let c = chain.mul(&part.home).translation
        + Vector3::new(rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03));
    let o = if rng.next() < 0.5 {
        Obstacle::sphere("random sphere", c, rng.uniform(0.03, 0.06))
    } else {
        let e = Vector3::new(rng.uniform(0.025, 0.05), rng.uniform(0.025, 0.05), rng.uniform(0.025, 0.05));
        let r = rpy_to_rotation(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        Obstacle { name: "random box".into(), shape: Shape::Cuboid { half_extents: e }, pose: Pose::new(r, c) }
    };
    if !desired.iter().all(|p| o.signed_distance(p) >= tool_clear) {
        return None;
    }
    // The start posture must be clear by 3 cm (a robot cannot start in collision).
    let alone = Oracle::new(model, geometry, &Scene { margin: 0.0, obstacles: vec![o.clone()] });
    (alone.clearance(model, nr.q(0)) >= 0.05).then_some(o)
}

/// Randomised obstacle sets placed on the links of the plain NR solution (so NR collides), away
/// from the tool path: the default mode plans every one collision-free by the oracle, at 0.1 mm.
#[test]
fn default_mode_is_collision_free_on_random_obstacles() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let margin = 0.02;
    let times = sample_times(10.0, 0.1).unwrap();
    let mut rng = Rng(2024);
    let mut planned = 0;
    for (case, (q0, rest)) in paths().into_iter().enumerate() {
        let traj = bezier_task(&model, &q0, &rest, 10.0);
        let (nr, samples) = track(&model, &traj, &times, &q0, &TrackingOptions::default()).unwrap();
        let desired: Vec<Vector3<f64>> = samples.iter().map(|s| s.pose.translation).collect();
        for set in 0..3 {
            let count = 1 + set;
            let mut obstacles = Vec::new();
            while obstacles.len() < count {
                if let Some(o) = obstacle_on_nr_path(&mut rng, &model, &geometry, &nr, &desired, 0.15) {
                    obstacles.push(o);
                }
            }
            let scene = Scene { margin, obstacles };
            let oracle = Oracle::new(&model, &geometry, &scene);
            let nr_min = (0..nr.len()).map(|k| oracle.clearance(&model, nr.q(k))).fold(f64::INFINITY, f64::min);
            assert!(nr_min < margin, "case {case} set {set}: NR alone would not hit ({nr_min})");
            let opts = SiPoeOptions { seed: 100 + set as u64, ..SiPoeOptions::default() };
            let p = plan(&model, &geometry, &scene, &traj, &times, &q0, &opts)
                .unwrap_or_else(|e| panic!("case {case} set {set}: {e}"));
            let min = check_default_plan(&model, &oracle, margin, &p);
            // The report's minimum (the checker, samples and sub-steps) is the true minimum the
            // oracle bounds from above.
            let reported = p.report.min_clearance.unwrap().distance_m;
            assert!(reported >= margin && reported <= min + 1e-9, "reported {reported}, oracle {min}");
            planned += 1;
        }
    }
    assert_eq!(planned, 9);
}

/// The thesis's spheres with a path that NR alone drives the forearm into.
#[test]
fn default_mode_avoids_the_thesis_spheres_where_nr_collides() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let scene = thesis_scene(0.02);
    let oracle = Oracle::new(&model, &geometry, &scene);
    let (q0, rest) = paths().remove(0);
    let traj = bezier_task(&model, &q0, &rest, 10.0);
    let times = sample_times(10.0, 0.1).unwrap();
    let (nr, _) = track(&model, &traj, &times, &q0, &TrackingOptions::default()).unwrap();
    let nr_min = (0..nr.len()).map(|k| oracle.clearance(&model, nr.q(k))).fold(f64::INFINITY, f64::min);
    assert!(nr_min < 0.02);
    let p = plan(&model, &geometry, &scene, &traj, &times, &q0, &SiPoeOptions::default()).unwrap();
    check_default_plan(&model, &oracle, 0.02, &p);
    // As a Plan: torques by RNEA, every speed and torque within the Sawyer's limits.
    let metrics = p.evaluate(&model, &poe_core::Environment::default()).unwrap().metrics;
    assert!(metrics.within_limits, "{metrics:?}");
    assert_eq!(metrics.max_position_error_m, p.report.max_position_error_m);
    // Most waypoints need no swarm: the refined predictor, pushed away from the spheres in the
    // null space, already meets the fitness goal.
    let swarmed = p.report.waypoints.iter().filter(|w| w.iterations > 0).count();
    assert!(swarmed < times.len() / 4, "{swarmed} waypoints needed the swarm");
    // And the plan is not the NR one: where NR collides, the arm has moved in its null space.
    let k = (0..nr.len())
        .min_by(|&a, &b| oracle.clearance(&model, nr.q(a)).total_cmp(&oracle.clearance(&model, nr.q(b))))
        .unwrap();
    let moved = (0..7).map(|i| (p.trajectory.q(k)[i] - nr.q(k)[i]).abs()).fold(0.0, f64::max);
    assert!(moved > 0.05, "sample {k}: the plan is within {moved} rad of NR");
}

/// With σ_R > 0 and a fixed-orientation path the refinement tracks the full pose: 0.1 mm and
/// 1 mrad, collision-free; the faithful swarm alone gets neither.
#[test]
fn orientation_is_tracked_when_sigma_r_is_positive() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let scene = thesis_scene(0.02);
    let oracle = Oracle::new(&model, &geometry, &scene);
    let (q0, rest) = paths().remove(1);
    let mut traj = bezier_task(&model, &q0, &rest, 5.0);
    let r0 = model.fk_space(&mut Data::new(&model), &q0).unwrap().rotation;
    traj.orientation = OrientationLaw::Fixed(r0);
    let times = sample_times(5.0, 0.1).unwrap();
    let opts = SiPoeOptions { sigma_r: 0.5, ..SiPoeOptions::default() };
    let p = plan(&model, &geometry, &scene, &traj, &times, &q0, &opts).unwrap();
    assert!(p.report.orientation_tracked);
    check_default_plan(&model, &oracle, 0.02, &p);
    let mut data = Data::new(&model);
    for k in 0..p.trajectory.len() {
        let t = model.fk_space(&mut data, p.trajectory.q(k)).unwrap();
        let angle = poe_core::so3::rotation_angle(&(t.rotation.transpose() * r0));
        assert!(angle <= 1e-3, "sample {k}: {angle} rad");
    }
    assert!(p.report.max_orientation_error_rad <= 1e-3);
    // σ_R = 0 on the same path: position only, the orientation drifts.
    let free = plan(&model, &geometry, &scene, &traj, &times, &q0, &SiPoeOptions::default()).unwrap();
    assert!(!free.report.orientation_tracked && free.report.max_orientation_error_rad > 1e-2);
}

/// Points interpolated between the CG points (§5.1) close the gaps of the 8-point test: a 3 cm
/// sphere on the segment between two CG points of the plan, 7 cm from either, is invisible to
/// the plain faithful mode, and avoided with 4 points per segment.
#[test]
fn interpolated_virtual_points_close_the_gaps() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let (q0, rest) = paths().remove(0);
    let traj = bezier_task(&model, &q0, &rest, 10.0);
    let times = sample_times(10.0, 0.1).unwrap();
    let raw = SiPoeOptions { filter_window: Some(1), ..SiPoeOptions::faithful() };
    let free = plan(&model, &geometry, &Scene::default(), &traj, &times, &q0, &raw).unwrap();
    let mut data = Data::new(&model);
    model.fk_all(&mut data, free.trajectory.q(50)).unwrap();
    let (a, b) = (data.frame_poses()[2].translation, data.frame_poses()[3].translation);
    assert!((b - a).norm() > 0.14);
    let scene = Scene { margin: 0.0, obstacles: vec![Obstacle::sphere("gap", (a + b) / 2.0, 0.03)] };
    // Independently: CG points by FK of the frames, the tool, and `m` points per segment.
    let gap_distance = |p: &SiPoePlan, m: usize| -> f64 {
        let mut data = Data::new(&model);
        let mut best = f64::INFINITY;
        for k in 0..p.trajectory.len() {
            model.fk_all(&mut data, p.trajectory.q(k)).unwrap();
            let mut pts: Vec<Vector3<f64>> = data.frame_poses().iter().map(|f| f.translation).collect();
            pts.push(data.tool_pose().translation);
            for w in pts.windows(2) {
                for j in 0..=m + 1 {
                    let x = w[0] + (w[1] - w[0]) * (j as f64 / (m + 1) as f64);
                    best = best.min(scene.point_distance(&x).unwrap().0);
                }
            }
        }
        best
    };
    let plain = plan(&model, &geometry, &scene, &traj, &times, &q0, &raw).unwrap();
    assert!(plain.report.min_virtual_point_distance_m.unwrap() >= 0.0);
    assert!(gap_distance(&plain, 4) < 0.0, "the 8 points alone kept the segments out");
    let dense = SiPoeOptions { interpolation: 4, ..raw };
    let p = plan(&model, &geometry, &scene, &traj, &times, &q0, &dense).unwrap();
    assert!(gap_distance(&p, 4) >= 0.0);
    assert!((p.report.min_virtual_point_distance_m.unwrap() - gap_distance(&p, 4)).abs() < 1e-12);
}

/// Without the smoothing stage θ̇ is the exact task rate (J_p θ̇ = ṗ_d) plus self-motion, θ̈ the
/// true derivative of θ̇; with it (the default) θ̇ is a cubic spline's through the smoothed
/// postures, which are back on the path, so J_p θ̇ = ṗ_d to O(Δt²).
#[test]
fn default_mode_rates_reproduce_the_task_velocity() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let (q0, rest) = paths().remove(1);
    let traj = bezier_task(&model, &q0, &rest, 5.0);
    let times = sample_times(5.0, 0.02).unwrap();
    let smoothed = plan(&model, &geometry, &Scene::default(), &traj, &times, &q0, &SiPoeOptions::default()).unwrap();
    assert!(smoothed.report.smoothing.as_ref().unwrap().window_s.is_some());
    let peak = smoothed.samples.iter().map(|s| s.p_dot.norm()).fold(0.0, f64::max);
    let mut data = Data::new(&model);
    for k in 0..smoothed.trajectory.len() {
        let e = (tool_velocity(&model, &mut data, &smoothed.trajectory, k) - smoothed.samples[k].p_dot).norm();
        // Largest near the end (2.3e-3 of the peak at sample 246 of 250), where the spline's end
        // slopes are one-sided differences; O(Δt²) at Δt = 0.02 s.
        assert!(e < 3e-3 * peak, "smoothed, sample {k}: {e} vs peak {peak}");
    }
    let raw = SiPoeOptions { smoothing_window: 0.0, ..SiPoeOptions::default() };
    let p = plan(&model, &geometry, &Scene::default(), &traj, &times, &q0, &raw).unwrap();
    let j = &p.trajectory;
    let mut data = Data::new(&model);
    for k in 0..j.len() {
        let v = tool_velocity(&model, &mut data, j, k);
        assert!((v - p.samples[k].p_dot).norm() < 1e-6, "sample {k}: {}", (v - p.samples[k].p_dot).norm());
        if k > 0 && k + 1 < j.len() {
            for i in 0..7 {
                // Central differences of θ̇ at dt = 0.02 s: O(dt²) of the scale.
                let fd = (j.qd(k + 1)[i] - j.qd(k - 1)[i]) / 0.04;
                assert!((fd - j.qdd(k)[i]).abs() < 2e-2, "sample {k} joint {i}: {fd} vs {}", j.qdd(k)[i]);
            }
        }
    }
    assert!(j.qd(0).iter().all(|x| x.abs() < 1e-6));
}

/// ṗ of the tool point at sample k: J_p θ̇ with J_p = J_v − [p]J_ω.
fn tool_velocity(model: &Model, data: &mut Data, j: &JointTrajectory, k: usize) -> Vector3<f64> {
    let js = model.jacobian_space(data, j.q(k)).unwrap().into_owned();
    let pt = data.tool_pose().translation;
    let mut v = Vector3::zeros();
    for i in 0..7 {
        let w = Vector3::new(js[(0, i)], js[(1, i)], js[(2, i)]);
        let lin = Vector3::new(js[(3, i)], js[(4, i)], js[(5, i)]);
        v += (lin + w.cross(&pt)) * j.qd(k)[i];
    }
    v
}

// -------------------------------------------------------------------------------------------
// Determinism.

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
}

#[test]
fn same_seed_gives_the_same_trajectory_with_one_or_two_threads() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let scene = thesis_scene(0.02);
    let (q0, rest) = paths().remove(0);
    let traj = bezier_task(&model, &q0, &rest, 10.0);
    let times = sample_times(10.0, 0.2).unwrap();
    // The default mode without the warm start runs the swarm at every waypoint.
    let cold = SiPoeOptions { warm_start: false, ..SiPoeOptions::default() };
    for base in [SiPoeOptions::faithful(), SiPoeOptions::default(), cold] {
        // Force the parallel path for the 15-particle swarm.
        let opts = SiPoeOptions { seed: 42, parallel_min_particles: 0, ..base };
        let one = in_pool(1, || plan(&model, &geometry, &scene, &traj, &times, &q0, &opts).unwrap());
        let two = in_pool(2, || plan(&model, &geometry, &scene, &traj, &times, &q0, &opts).unwrap());
        let serial = SiPoeOptions { parallel: false, ..opts.clone() };
        let three = in_pool(2, || plan(&model, &geometry, &scene, &traj, &times, &q0, &serial).unwrap());
        for other in [&two, &three] {
            assert_eq!(one.trajectory, other.trajectory, "{:?}", opts.mode);
            assert_eq!(one.report.waypoints, other.report.waypoints);
        }
        // And the seed matters where the swarm runs.
        let other_seed = SiPoeOptions { seed: 43, ..opts.clone() };
        let diff = plan(&model, &geometry, &scene, &traj, &times, &q0, &other_seed).unwrap();
        if opts.mode == Mode::Faithful || !opts.warm_start {
            assert!(one.report.total_iterations > 0);
            assert_ne!(one.trajectory.q, diff.trajectory.q);
        }
    }
}

#[test]
fn plan_many_matches_one_by_one() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let scene = thesis_scene(0.02);
    let tasks: Vec<Task> = paths()
        .into_iter()
        .map(|(q0, rest)| Task {
            trajectory: bezier_task(&model, &q0, &rest, 5.0),
            times: sample_times(5.0, 0.1).unwrap(),
            start_joints: q0.to_vec(),
        })
        .collect();
    let opts = SiPoeOptions::default();
    let many = plan_many(&model, &geometry, &scene, &tasks, &opts);
    assert_eq!(many.len(), 3);
    for (t, r) in tasks.iter().zip(&many) {
        let single = plan(&model, &geometry, &scene, &t.trajectory, &t.times, &t.start_joints, &opts);
        match (r, single) {
            (Ok(a), Ok(b)) => assert_eq!(a.trajectory, b.trajectory),
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
            (a, b) => panic!("plan_many {:?} vs plan {:?}", a.is_ok(), b.is_ok()),
        }
    }
}

// -------------------------------------------------------------------------------------------
// Infeasible tasks.

#[test]
fn a_waypoint_inside_a_sphere_is_named() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let (q0, rest) = paths().remove(0);
    let traj = bezier_task(&model, &q0, &rest, 10.0);
    let times = sample_times(10.0, 0.1).unwrap();
    let centre = traj.sample(6.0).pose.translation;
    let scene = Scene { margin: 0.01, obstacles: vec![Obstacle::sphere("on the path", centre, 0.03)] };
    let first = times.iter().position(|&t| (traj.sample(t).pose.translation - centre).norm() < 0.04).unwrap();
    for opts in [SiPoeOptions::default(), SiPoeOptions::faithful()] {
        let err = plan(&model, &geometry, &scene, &traj, &times, &q0, &opts).unwrap_err();
        match &err {
            SiPoeError::WaypointInObstacle { waypoint, t, obstacle, distance, .. } => {
                assert_eq!(*waypoint, first);
                assert_eq!(*t, times[first]);
                assert_eq!(*obstacle, 0);
                assert!(*distance < 0.01);
            }
            e => panic!("expected WaypointInObstacle, got {e}"),
        }
        let msg = err.to_string();
        assert!(msg.contains(&format!("waypoint {first}")) && msg.contains("on the path"), "{msg}");
        assert_eq!(err.partial().unwrap().trajectory.len(), 0);
    }
}

#[test]
fn an_unreachable_waypoint_is_named_with_the_partial_plan() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    // From the start straight out to 1.6 m, beyond the Sawyer's ~1.1 m reach.
    let traj = bezier_task(&model, &START, &[[1.6, 0.5, 0.3]], 5.0);
    let times = sample_times(5.0, 0.1).unwrap();
    let no_speed_limit = SiPoeOptions { velocity_limits: false, ..SiPoeOptions::default() };
    let err = plan(&model, &geometry, &Scene::default(), &traj, &times, &START, &no_speed_limit).unwrap_err();
    let SiPoeError::OutOfReach { waypoint, position_error, .. } = &err else {
        panic!("expected OutOfReach, got {err}")
    };
    assert!(*waypoint > 0 && *position_error > 1e-3);
    let partial = err.partial().unwrap();
    assert_eq!(partial.trajectory.len(), *waypoint);
    assert!(err.to_string().contains(&format!("waypoint {waypoint}")));
    // Everything before the failure is valid.
    assert!(partial.report.max_position_error_m <= 1e-4);
    // The reach really ends there: the desired point is more than 1 m from the shoulder.
    let shoulder = Vector3::new(0.081, 0.05, 0.317);
    assert!((partial_sample(&traj, &times, *waypoint) - shoulder).norm() > 1.0);
    // With the velocity limits (the default) the arm runs out of joint speed first: stretching
    // out toward the workspace boundary, the joint rates of a steady tool speed blow up.
    let err = plan(&model, &geometry, &Scene::default(), &traj, &times, &START, &SiPoeOptions::default()).unwrap_err();
    let SiPoeError::VelocityLimit { waypoint: w, joint, speed, limit, .. } = &err else {
        panic!("expected VelocityLimit, got {err}")
    };
    assert!(*w <= *waypoint && speed > limit && *limit == model.joints()[*joint].limits.velocity);
}

fn partial_sample(traj: &CartesianTrajectory, times: &[f64], k: usize) -> Vector3<f64> {
    traj.sample(times[k]).pose.translation
}

#[test]
fn a_hole_too_small_for_the_wrist_is_reported_as_no_collision_free_posture() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    // The tool moves 27 cm along +y (hand first) through a 6 cm square hole in a plate at
    // y = 0.68 m: the tool point (the link-7 CG) fits, the hand and wrist primitives (radii
    // 3.5–6 cm) do not.
    let traj = bezier_task(&model, &START, &[[0.528, 0.815, 0.317]], 5.0);
    let times = sample_times(5.0, 0.1).unwrap();
    let hole = Vector3::new(traj.sample(0.0).pose.translation.x, 0.68, traj.sample(0.0).pose.translation.z);
    let slab = |d: Vector3<f64>, e: Vector3<f64>| Obstacle {
        name: "plate".into(),
        shape: Shape::Cuboid { half_extents: e },
        pose: Pose::new(Matrix3::identity(), hole + d),
    };
    // A 6 cm hole in a frame 8 cm wide (outer size 22 cm), 2 cm thick.
    let (w, f, t) = (0.03, 0.08, 0.01);
    let scene = Scene {
        margin: 0.0,
        obstacles: vec![
            slab(Vector3::new(-(w + f / 2.0), 0.0, 0.0), Vector3::new(f / 2.0, t, w + f)),
            slab(Vector3::new(w + f / 2.0, 0.0, 0.0), Vector3::new(f / 2.0, t, w + f)),
            slab(Vector3::new(0.0, 0.0, w + f / 2.0), Vector3::new(w, t, f / 2.0)),
            slab(Vector3::new(0.0, 0.0, -(w + f / 2.0)), Vector3::new(w, t, f / 2.0)),
        ],
    };
    let checker = CollisionChecker::new(&model, &geometry, &scene);
    let c0 = checker.clearance(&mut Data::new(&model), &START).unwrap();
    assert!(c0.distance > 0.02, "the start posture is clear: {c0:?}");
    // The tool path itself passes the hole (so the up-front check does not fire).
    assert!(times.iter().all(|&t| scene.point_distance(&traj.sample(t).pose.translation).unwrap().0 > 0.0));
    let err = plan(&model, &geometry, &scene, &traj, &times, &START, &SiPoeOptions::default()).unwrap_err();
    let waypoint = match &err {
        SiPoeError::NoCollisionFreePosture { waypoint, .. } | SiPoeError::SweptCollision { waypoint, .. } => *waypoint,
        e => panic!("expected NoCollisionFreePosture or SweptCollision, got {e}"),
    };
    assert!(waypoint > 0);
    assert_eq!(err.partial().unwrap().trajectory.len(), waypoint);
    assert!(err.to_string().contains(&format!("{waypoint} (t = ")), "{err}");
    // The posture it stopped at is clear; the tool is within 15 cm of the plate by then.
    let partial = err.partial().unwrap();
    assert!(partial.report.min_clearance.unwrap().distance_m >= 0.0);
    assert!((traj.sample(times[waypoint]).pose.translation.y - 0.68).abs() < 0.15);
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let traj = bezier_task(&model, &START, &[[0.6, 0.5, 0.6]], 2.0);
    let times = sample_times(2.0, 0.1).unwrap();
    let s = Scene::default();
    let bad = |o: SiPoeOptions, q: &[f64], t: &[f64]| {
        matches!(plan(&model, &geometry, &s, &traj, t, q, &o), Err(SiPoeError::InvalidInput(_)))
    };
    assert!(bad(SiPoeOptions::default(), &START[..6], &times));
    assert!(bad(SiPoeOptions::default(), &[9.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], &times));
    assert!(bad(SiPoeOptions::default(), &START, &[]));
    assert!(bad(SiPoeOptions::default(), &START, &[0.0, 0.2, 0.1]));
    assert!(bad(SiPoeOptions { sigma_j: Some(vec![0.01; 6]), ..SiPoeOptions::default() }, &START, &times));
    assert!(bad(SiPoeOptions { c1: 2.0, c2: 2.0, ..SiPoeOptions::default() }, &START, &times));
    assert!(bad(SiPoeOptions { particles: Some(0), ..SiPoeOptions::default() }, &START, &times));
    assert!(bad(SiPoeOptions { eps_position: 0.0, ..SiPoeOptions::default() }, &START, &times));
    // c1 + c2 ≤ 4 is fine with an explicit constriction.
    let ok = SiPoeOptions { c1: 1.5, c2: 1.5, constriction: Some(0.7), ..SiPoeOptions::faithful() };
    assert!(plan(&model, &geometry, &s, &traj, &times, &START, &ok).is_ok());
}

// -------------------------------------------------------------------------------------------
// The shipped scenario (assets/scenarios), when present.

#[test]
fn the_default_scenario_plans_collision_free() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios");
    let (obs, path) = (root.join("thesis_spheres.toml"), root.join("thesis_path.toml"));
    if !obs.exists() || !path.exists() {
        eprintln!("skipped: {} or {} missing", obs.display(), path.display());
        return;
    }
    let model = robots::sawyer();
    let geometry = RobotGeometry::sawyer();
    let scene = poe_io::obstacles::read(&obs).unwrap();
    let task = poe_io::task::read(&path, &model).unwrap();
    let p =
        plan(&model, &geometry, &scene, &task.trajectory, &task.times, &task.start_joints, &SiPoeOptions::default())
            .unwrap();
    let oracle = Oracle::new(&model, &geometry, &scene);
    check_default_plan(&model, &oracle, scene.margin, &p);
    assert!(p.report.min_clearance.unwrap().distance_m >= scene.margin);
}

// -------------------------------------------------------------------------------------------
// Allocation: SI-PoE's per-iteration path (swarm updates, refinement steps) uses no heap.

#[path = "../../poe-core/tests/common/alloc_counter.rs"]
mod alloc_counter;

#[test]
fn refinement_and_swarm_iterations_do_not_allocate() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenarios");
    let model = robots::sawyer();
    let scene = poe_io::obstacles::read(&root.join("thesis_spheres.toml")).unwrap();
    let task = poe_io::task::read(&root.join("thesis_path.toml"), &model).unwrap();
    let checker = CollisionChecker::new(&model, &RobotGeometry::sawyer(), &scene);
    // Serial, so that every allocation happens on this thread; cold start and no fitness goal, so
    // that the swarm runs exactly `max_iterations` updates at every waypoint before the refinement.
    let measure = |swarm_iterations: usize, refine_iterations: usize| {
        let opts = SiPoeOptions {
            parallel: false,
            warm_start: false,
            fitness_goal: 0.0,
            max_iterations: swarm_iterations,
            refine_max_iterations: refine_iterations,
            // The smoothing stage runs once per plan after the waypoint loop (and allocates per
            // sample for its projections); this test counts the loop's.
            smoothing_window: 0.0,
            ..SiPoeOptions::default()
        };
        let run =
            || plan_with_checker(&model, &checker, &scene, &task.trajectory, &task.times, &task.start_joints, &opts);
        run().unwrap(); // sizes the thread's collision (EPA) buffers once
        let (used, p) = alloc_counter::count_allocations(run);
        let p = p.unwrap();
        let refine: usize = p.report.waypoints.iter().map(|w| w.refine_iterations).sum();
        (used, p.report.total_iterations, refine, p.report.waypoints.len())
    };
    let (a, swarm_a, refine_a, waypoints) = measure(10, 5);
    let (b, swarm_b, refine_b, _) = measure(40, 40);
    // Four times the swarm updates (4040 vs 1010) and more refinement steps, the same allocations:
    // what is left is per waypoint (the swarm's particles and ranking, the rates) and per plan.
    // Before the stack kernels each refinement step made about 20 heap allocations.
    assert_eq!((swarm_a, swarm_b), (10 * waypoints, 40 * waypoints));
    assert!(refine_b > refine_a, "{refine_a} vs {refine_b} refinement steps");
    assert_eq!(a, b, "allocations: {a} with {swarm_a} + {refine_a} steps, {b} with {swarm_b} + {refine_b}");
    assert!(a <= 12 * waypoints + 100, "{a} allocations for {waypoints} waypoints");
}
