//! Shared fixtures for poe's benchmarks: robots and seeded, deterministic inputs.
//!
//! Every bench family (`benches/benches/*.rs`) and the Pinocchio comparison timer
//! (`src/bin/poe_timer.rs`) take their robots and inputs from here, so that a figure measured by
//! one is reproducible by another and from one run to the next. Nothing here is random at run
//! time: every generator takes an explicit seed.
//!
//! # Robots
//! - [`sawyer`]: the built-in 7-DoF Rethink Sawyer (`poe_core::robots::sawyer`).
//! - [`ur5`]: the Universal Robots UR5 exactly as in *Modern Robotics*' dynamics exercises
//!   (`Mlist`, `Glist`, `Slist`).
//! - [`random_chain`]: a seeded random serial chain of revolute joints, built with
//!   [`Model::new`] (random axis directions and positions, masses, inertias, CG frames).
//!   [`CHAIN_DOFS`] lists the sizes the core family measures (3, 6, 12, 16).
//!
//! # Inputs
//! [`states`] gives seeded (θ, θ̇, θ̈, τ) samples for a model; benches cycle through a fixed
//! set of them with [`Cycle`] so that no single input is special (Pinocchio's benchmark does the
//! same with a vector of random configurations).
//!
//! # Adding a bench family
//! 1. Create `benches/benches/<family>.rs` and add to `benches/Cargo.toml`:
//!    `[[bench]] name = "<family>"` and `harness = false`.
//! 2. In it, take robots from [`core_robots`] (or [`sawyer`], [`random_chain`]) and inputs from
//!    [`states`] with a seed of your own, and pass every input through `std::hint::black_box`.
//!    Reuse one `Data` per robot (the path callers use), never create it inside the timed loop:
//!
//! ```ignore
//! use criterion::{Criterion, criterion_group, criterion_main};
//! use poe_benches::{Cycle, core_robots, states};
//! use poe_core::Data;
//! use std::hint::black_box;
//!
//! fn ik(c: &mut Criterion) {
//!     let mut g = c.benchmark_group("ik");
//!     for r in core_robots() {
//!         let inputs = states(&r.model, 256, 0x1c);
//!         let mut data = Data::new(&r.model);
//!         let mut cyc = Cycle::new(&inputs);
//!         g.bench_function(&r.name, |b| b.iter(|| {
//!             let s = cyc.next();
//!             black_box(r.model.fk_space(&mut data, black_box(s.q())).unwrap())
//!         }));
//!     }
//!     g.finish();
//! }
//! criterion_group! {
//!     name = benches;
//!     config = Criterion::default()
//!         .warm_up_time(poe_benches::WARM_UP)
//!         .measurement_time(poe_benches::MEASUREMENT);
//!     targets = ik
//! }
//! criterion_main!(benches);
//! ```
//! 3. If a subset of it should guard against regressions, add its filter to `benches/regress.sh`.

use nalgebra::{Matrix3, Vector3};
use poe_core::{Joint, Link, MAX_DOF, Model, Pose, Twist};
use std::f64::consts::PI;

/// The seed of the core family's inputs; other families pick their own.
pub const SEED: u64 = 0x5EED_0003;

/// The random chain sizes the core family measures.
pub const CHAIN_DOFS: [usize; 4] = [3, 6, 12, 16];

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, fast, seedable generator, good enough for
/// benchmark inputs and fully deterministic across platforms.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in [lo, hi).
    /// `count` joint vectors of `model` uniform within its limits (±π where a bound is missing).
    pub fn joints_within_limits(&mut self, model: &Model, count: usize) -> Vec<Vec<f64>> {
        let bound = |x: f64, d: f64| if x.is_finite() { x } else { d };
        (0..count)
            .map(|_| {
                model
                    .joints()
                    .iter()
                    .map(|j| self.uniform(bound(j.limits.lower, -PI), bound(j.limits.upper, PI)))
                    .collect()
            })
            .collect()
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// A uniformly distributed unit vector.
    pub fn unit_vector(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.uniform(-1.0, 1.0), self.uniform(-1.0, 1.0), self.uniform(-1.0, 1.0));
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
    /// A uniformly distributed rotation (from a unit quaternion).
    pub fn rotation(&mut self) -> Matrix3<f64> {
        let (u1, u2, u3) = (self.unit(), self.unit(), self.unit());
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        let (w, x) = (a * (2.0 * PI * u2).sin(), a * (2.0 * PI * u2).cos());
        let (y, z) = (b * (2.0 * PI * u3).sin(), b * (2.0 * PI * u3).cos());
        Matrix3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        )
    }
}

/// A named robot model for a bench.
#[derive(Clone, Debug)]
pub struct Robot {
    /// Short name, used as the criterion benchmark id ("sawyer", "ur5", "chain6", …).
    pub name: String,
    pub model: Model,
}

/// The built-in Sawyer (7 revolute joints).
pub fn sawyer() -> Robot {
    Robot { name: "sawyer".into(), model: poe_core::robots::sawyer() }
}

fn pose(rows: [[f64; 4]; 3]) -> Pose {
    Pose::new(
        Matrix3::new(
            rows[0][0], rows[0][1], rows[0][2], rows[1][0], rows[1][1], rows[1][2], rows[2][0], rows[2][1], rows[2][2],
        ),
        Vector3::new(rows[0][3], rows[1][3], rows[2][3]),
    )
}

/// The UR5 of *Modern Robotics*' dynamics exercises: `Mlist` (M01 … M67), `Glist` (diagonal
/// spatial inertias in the CG frames) and `Slist`, as printed there.
pub fn ur5() -> Robot {
    let m_rel = [
        pose([[1., 0., 0., 0.], [0., 1., 0., 0.], [0., 0., 1., 0.089159]]),
        pose([[0., 0., 1., 0.28], [0., 1., 0., 0.13585], [-1., 0., 0., 0.]]),
        pose([[1., 0., 0., 0.], [0., 1., 0., -0.1197], [0., 0., 1., 0.395]]),
        pose([[0., 0., 1., 0.], [0., 1., 0., 0.], [-1., 0., 0., 0.14225]]),
        pose([[1., 0., 0., 0.], [0., 1., 0., 0.093], [0., 0., 1., 0.]]),
        pose([[1., 0., 0., 0.], [0., 1., 0., 0.], [0., 0., 1., 0.09465]]),
        pose([[1., 0., 0., 0.], [0., 0., 1., 0.0823], [0., -1., 0., 0.]]),
    ];
    // (Ixx, Iyy, Izz, m).
    let g = [
        [0.010267495893, 0.010267495893, 0.00666, 3.7],
        [0.22689067591, 0.22689067591, 0.0151074, 8.393],
        [0.049443313556, 0.049443313556, 0.004095, 2.275],
        [0.111172755531, 0.111172755531, 0.21942, 1.219],
        [0.111172755531, 0.111172755531, 0.21942, 1.219],
        [0.0171364731454, 0.0171364731454, 0.033822, 0.1879],
    ];
    let s: [[f64; 6]; 6] = [
        [0., 0., 1., 0., 0., 0.],
        [0., 1., 0., -0.089159, 0., 0.],
        [0., 1., 0., -0.089159, 0., 0.425],
        [0., 1., 0., -0.089159, 0., 0.81725],
        [0., 0., -1., -0.10915, 0.81725, 0.],
        [0., 1., 0., 0.005491, 0., 0.81725],
    ];
    let names = ["j1", "j2", "j3", "j4", "j5", "j6"];
    let mut joints = Vec::new();
    let mut links = Vec::new();
    let mut t = Pose::IDENTITY;
    for i in 0..6 {
        t = t.mul(&m_rel[i]);
        joints.push(Joint::revolute(names[i], Twist::from_row_slice(&s[i])));
        let [ixx, iyy, izz, m] = g[i];
        links.push(Link::new(names[i], m, t, Matrix3::from_diagonal(&Vector3::new(ixx, iyy, izz))));
    }
    let tool = t.mul(&m_rel[6]);
    Robot { name: "ur5".into(), model: Model::new(&joints, &links, tool).expect("MR UR5 parameters are valid") }
}

/// A random serial chain of `dof` revolute joints, deterministic in `seed`.
///
/// Joint i's axis has a random direction and passes through a point 0.1–0.3 m from the previous
/// one; link i has a mass of 0.5–5 kg, its CG 2–10 cm from the joint, a random CG frame
/// orientation and the inertia of a solid ellipsoid with semi-axes of 2–15 cm (so the
/// triangle inequality holds). Positions are unlimited.
///
/// # Panics
/// If `dof` is 0 or above [`MAX_DOF`].
pub fn random_chain(dof: usize, seed: u64) -> Model {
    assert!((1..=MAX_DOF).contains(&dof), "dof must be in 1..={MAX_DOF}");
    let mut rng = Rng::new(seed ^ (dof as u64).wrapping_mul(0xA24B_AED4_963E_E407));
    let mut joints = Vec::with_capacity(dof);
    let mut links = Vec::with_capacity(dof);
    let mut p = Vector3::zeros();
    for i in 0..dof {
        if i > 0 {
            p += rng.unit_vector() * rng.uniform(0.1, 0.3);
        }
        let w = rng.unit_vector();
        let v = p.cross(&w); // v = −ω × p
        let name = format!("j{i}");
        joints.push(Joint::revolute(&name, Twist::new(w.x, w.y, w.z, v.x, v.y, v.z)));
        let mass = rng.uniform(0.5, 5.0);
        let (a, b, c) = (rng.uniform(0.02, 0.15), rng.uniform(0.02, 0.15), rng.uniform(0.02, 0.15));
        let inertia = Matrix3::from_diagonal(&Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b)) * (mass / 5.0);
        let cg = Pose::new(rng.rotation(), p + rng.unit_vector() * rng.uniform(0.02, 0.1));
        links.push(Link::new(&format!("l{i}"), mass, cg, inertia));
    }
    let tool = Pose::new(rng.rotation(), p + rng.unit_vector() * 0.1);
    Model::new(&joints, &links, tool).expect("random chains are valid by construction")
}

/// A [`random_chain`] with the bench id "chain{dof}".
pub fn chain(dof: usize) -> Robot {
    Robot { name: format!("chain{dof}"), model: random_chain(dof, SEED) }
}

/// The robots of the core family: the Sawyer, the MR UR5 and the chains of [`CHAIN_DOFS`].
pub fn core_robots() -> Vec<Robot> {
    let mut v = vec![sawyer(), ur5()];
    v.extend(CHAIN_DOFS.iter().map(|&n| chain(n)));
    v
}

/// One input sample: joint positions, velocities, accelerations and torques (first `dof()`
/// entries used), stored inline so a `Vec<State>` is contiguous.
#[derive(Clone, Copy, Debug)]
pub struct State {
    n: usize,
    pub q: [f64; MAX_DOF],
    pub qd: [f64; MAX_DOF],
    pub qdd: [f64; MAX_DOF],
    pub tau: [f64; MAX_DOF],
}

impl State {
    pub fn dof(&self) -> usize {
        self.n
    }
    pub fn q(&self) -> &[f64] {
        &self.q[..self.n]
    }
    pub fn qd(&self) -> &[f64] {
        &self.qd[..self.n]
    }
    pub fn qdd(&self) -> &[f64] {
        &self.qdd[..self.n]
    }
    pub fn tau(&self) -> &[f64] {
        &self.tau[..self.n]
    }
}

/// `count` seeded samples for `model`: θ uniform within the joint limits (within [−π, π] where a
/// joint has none), θ̇ and θ̈ uniform in [−1, 1] rad/s(²), τ uniform in [−5, 5] N·m.
pub fn states(model: &Model, count: usize, seed: u64) -> Vec<State> {
    let mut rng = Rng::new(seed);
    let n = model.dof();
    (0..count)
        .map(|_| {
            let mut s = State { n, q: [0.0; MAX_DOF], qd: [0.0; MAX_DOF], qdd: [0.0; MAX_DOF], tau: [0.0; MAX_DOF] };
            for (i, j) in model.joints().iter().enumerate() {
                let lo = j.limits.lower.max(-PI);
                let hi = j.limits.upper.min(PI);
                s.q[i] = rng.uniform(lo, hi);
                s.qd[i] = rng.uniform(-1.0, 1.0);
                s.qdd[i] = rng.uniform(-1.0, 1.0);
                s.tau[i] = rng.uniform(-5.0, 5.0);
            }
            s
        })
        .collect()
}

/// Cycles through a slice of inputs, one per timed call (the slice length should be a power of
/// two for the cheapest wrap-around, e.g. 256).
pub struct Cycle<'a, T> {
    items: &'a [T],
    i: usize,
}

impl<'a, T> Cycle<'a, T> {
    /// # Panics
    /// If `items` is empty.
    pub fn new(items: &'a [T]) -> Self {
        assert!(!items.is_empty(), "Cycle needs at least one item");
        Cycle { items, i: 0 }
    }
    /// The next item, wrapping around at the end.
    #[inline(always)]
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> &'a T {
        let it = &self.items[self.i];
        self.i += 1;
        if self.i == self.items.len() {
            self.i = 0;
        }
        it
    }
}

/// Default criterion warm-up per benchmark (short: the machine is shared; override with
/// `-- --warm-up-time S`).
pub const WARM_UP: std::time::Duration = std::time::Duration::from_secs(1);
/// Default criterion measurement time per benchmark (override with `-- --measurement-time S`).
pub const MEASUREMENT: std::time::Duration = std::time::Duration::from_secs(2);

/// Number of pre-generated inputs a timed loop cycles through.
pub const N_INPUTS: usize = 256;

#[cfg(test)]
mod tests {
    use super::*;
    use poe_core::{Data, Environment};

    #[test]
    fn fixtures_are_valid_and_deterministic() {
        for r in core_robots() {
            let a = states(&r.model, 8, 1);
            let b = states(&r.model, 8, 1);
            assert_eq!(a[7].q, b[7].q);
            let mut d = Data::new(&r.model);
            for s in &a {
                r.model.forward_dynamics(&mut d, s.q(), s.qd(), s.tau(), &Environment::default()).unwrap();
            }
        }
        let c1 = random_chain(6, 7);
        let c2 = random_chain(6, 7);
        assert_eq!(c1.space_screw(5), c2.space_screw(5));
    }

    #[test]
    fn cycle_wraps() {
        let v = [1, 2, 3];
        let mut c = Cycle::new(&v);
        let got: Vec<i32> = (0..5).map(|_| *c.next()).collect();
        assert_eq!(got, [1, 2, 3, 1, 2]);
    }
}
