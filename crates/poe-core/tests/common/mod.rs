//! Shared test fixtures: a seeded RNG, random chains and configurations, and comparison helpers.
#![allow(dead_code, clippy::needless_range_loop)]

use nalgebra::{Matrix3, Matrix4, Vector3};
use poe_core::{Joint, JointLimits, Link, Model, Pose, Twist};

/// SplitMix64: small, seeded, reproducible.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
    pub fn unit_vector(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.uniform(-1.0, 1.0), self.uniform(-1.0, 1.0), self.uniform(-1.0, 1.0));
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
    pub fn rotation(&mut self) -> Matrix3<f64> {
        let axis = self.unit_vector();
        let angle = self.uniform(-3.1, 3.1);
        poe_core::so3::exp3_axis_angle(&axis, angle)
    }
    pub fn pose(&mut self, scale: f64) -> Pose {
        Pose::new(
            self.rotation(),
            Vector3::new(self.uniform(-scale, scale), self.uniform(-scale, scale), self.uniform(-scale, scale)),
        )
    }
    /// A random positive-definite inertia tensor satisfying the triangle inequality.
    pub fn inertia(&mut self) -> Matrix3<f64> {
        let a = self.uniform(0.01, 0.1);
        let b = self.uniform(0.01, 0.1);
        let c = self.uniform((a - b).abs() + 1e-3, a + b - 1e-3);
        let r = self.rotation();
        r * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * r.transpose()
    }
}

/// A random serial chain of `n` joints (revolute, or prismatic where `prismatic(i)`), with random
/// axes, CG frames and inertias, links spread along ~0.3 m each.
pub fn random_chain(rng: &mut Rng, n: usize, prismatic: impl Fn(usize) -> bool) -> Model {
    let mut joints = Vec::new();
    let mut links = Vec::new();
    let mut point = Vector3::zeros();
    for i in 0..n {
        point += Vector3::new(rng.uniform(-0.1, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.3));
        let w = rng.unit_vector();
        let screw = if prismatic(i) {
            Twist::new(0.0, 0.0, 0.0, w.x, w.y, w.z)
        } else {
            let v = -w.cross(&point);
            Twist::new(w.x, w.y, w.z, v.x, v.y, v.z)
        };
        let lim = JointLimits { lower: -3.0, upper: 3.0, velocity: 2.0, effort: 100.0 };
        joints.push(
            if prismatic(i) {
                Joint::prismatic(&format!("j{i}"), screw)
            } else {
                Joint::revolute(&format!("j{i}"), screw)
            }
            .with_limits(lim),
        );
        let cg = Pose::new(
            rng.rotation(),
            point + Vector3::new(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)),
        );
        links.push(Link::new(&format!("l{i}"), rng.uniform(0.5, 5.0), cg, rng.inertia()));
    }
    let tool = Pose::new(rng.rotation(), point + Vector3::new(0.1, 0.0, 0.05));
    Model::new(&joints, &links, tool).expect("random chain is valid")
}

pub fn max_abs_diff4(a: &Matrix4<f64>, b: &Matrix4<f64>) -> f64 {
    (a - b).abs().max()
}

pub fn max_abs(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Eq. 1.7 evaluated literally: e^{[S_1]θ_1} ⋯ e^{[S_n]θ_n} M with general exponentials.
pub fn literal_space_poe(model: &Model, q: &[f64], m: &Pose, upto: usize) -> Pose {
    let mut t = Pose::IDENTITY;
    for i in 0..upto {
        t = t.mul(&poe_core::se3::exp6(&model.space_screw(i), q[i]));
    }
    t.mul(m)
}

/// max |a − b| relative to 1 + max |b|: the comparison for quantities whose size grows with the
/// chain (torques, inertias), where summation order alone moves the last bits.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let scale = 1.0 + b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    max_abs(a, b) / scale
}

/// A random kinematic tree with `parents` (joint i hangs from link parents[i] ∈ 0..=i), revolute
/// joints (prismatic where `prismatic(i)`), joints `(i, master, multiplier, offset)` of `mimics`
/// made mimic joints, the tool on link `tool_link`. Returns (the mimic model, the same tree with
/// every joint independent, `None` when that has more than MAX_DOF degrees of freedom).
pub fn random_tree(
    rng: &mut Rng,
    parents: &[usize],
    prismatic: impl Fn(usize) -> bool,
    mimics: &[(usize, usize, f64, f64)],
    tool_link: usize,
) -> (Model, Option<Model>) {
    let mut joints: Vec<Joint> = Vec::new();
    let mut links = Vec::new();
    let mut points: Vec<Vector3<f64>> = Vec::new();
    for (i, &p) in parents.iter().enumerate() {
        let base = if p == 0 { Vector3::zeros() } else { points[p - 1] };
        let point = base + Vector3::new(rng.uniform(-0.1, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.3));
        points.push(point);
        let w = rng.unit_vector();
        let lim = JointLimits { lower: -3.0, upper: 3.0, velocity: 2.0, effort: 100.0 };
        let j = if prismatic(i) {
            Joint::prismatic(&format!("j{i}"), Twist::new(0.0, 0.0, 0.0, w.x, w.y, w.z))
        } else {
            let v = -w.cross(&point);
            Joint::revolute(&format!("j{i}"), Twist::new(w.x, w.y, w.z, v.x, v.y, v.z))
        };
        joints.push(j.with_limits(lim));
        let cg = Pose::new(
            rng.rotation(),
            point + Vector3::new(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)),
        );
        links.push(Link::new(&format!("l{i}"), rng.uniform(0.5, 5.0), cg, rng.inertia()));
    }
    let at = if tool_link == 0 { Vector3::zeros() } else { points[tool_link - 1] };
    let tool = Pose::new(rng.rotation(), at + Vector3::new(0.1, 0.0, 0.05));
    let full = Model::new_tree(&joints, parents, &links, tool, tool_link).ok();
    for &(i, master, mult, off) in mimics {
        joints[i] = joints[i].with_mimic(master, mult, off);
    }
    let mimic = Model::new_tree(&joints, parents, &links, tool, tool_link).expect("random mimic tree is valid");
    (mimic, full)
}

/// The coupling matrix G (joint_count × dof) of `model` and the offsets, θ_full = Gθ + offsets,
/// written down from the joints' `mimic` specs alone (DoF k = the k-th joint without one).
pub fn coupling_matrix(model: &Model) -> (nalgebra::DMatrix<f64>, Vec<f64>) {
    let joints = model.all_joints();
    let independent: Vec<usize> = (0..joints.len()).filter(|&i| joints[i].mimic.is_none()).collect();
    let mut g = nalgebra::DMatrix::zeros(joints.len(), independent.len());
    let mut off = vec![0.0; joints.len()];
    for (i, j) in joints.iter().enumerate() {
        match j.mimic {
            None => g[(i, independent.iter().position(|&x| x == i).unwrap())] = 1.0,
            Some(m) => {
                g[(i, independent.iter().position(|&x| x == m.master).unwrap())] = m.multiplier;
                off[i] = m.offset;
            }
        }
    }
    (g, off)
}

/// A random serial chain whose joint axes are all ±x, ±y or ±z at θ = 0, as on most arms, so
/// every joint placement relabels axes ([`poe_core::placement`]); CG frames and inertias random.
pub fn axis_aligned_chain(rng: &mut Rng, n: usize, prismatic: impl Fn(usize) -> bool) -> Model {
    let mut joints = Vec::new();
    let mut links = Vec::new();
    let mut point = Vector3::zeros();
    for i in 0..n {
        point += Vector3::new(rng.uniform(-0.1, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.3));
        let k = (rng.next_u64() % 6) as usize;
        let mut w = Vector3::zeros();
        w[k % 3] = if k < 3 { 1.0 } else { -1.0 };
        let lim = JointLimits { lower: -3.0, upper: 3.0, velocity: 2.0, effort: 100.0 };
        let joint = if prismatic(i) {
            Joint::prismatic(&format!("j{i}"), Twist::new(0.0, 0.0, 0.0, w.x, w.y, w.z))
        } else {
            let v = -w.cross(&point);
            Joint::revolute(&format!("j{i}"), Twist::new(w.x, w.y, w.z, v.x, v.y, v.z))
        };
        joints.push(joint.with_limits(lim));
        let cg = Pose::new(rng.rotation(), point + Vector3::new(rng.uniform(-0.1, 0.1), 0.05, rng.uniform(-0.1, 0.1)));
        links.push(Link::new(&format!("l{i}"), rng.uniform(0.5, 5.0), cg, rng.inertia()));
    }
    let tool =
        Pose::new(Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0), point + Vector3::new(0.1, 0.0, 0.05));
    Model::new(&joints, &links, tool).expect("axis-aligned chain is valid")
}

/// Central differences of FK by the body-screw product (`fk_body`, which uses no joint frames):
/// column i of J_s is log(T(θ+h e_i)T(θ−h e_i)⁻¹)/(2h) up to O(h²); of J_b,
/// log(T(θ−h e_i)⁻¹T(θ+h e_i))/(2h). With h = 1e-6 the error is ~1e-10 (truncation h² plus
/// rounding ε/h): compare to 1e-7.
pub fn fd_jacobians(model: &Model, q: &[f64]) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
    use poe_core::se3::log6;
    let n = q.len();
    let h = 1e-6;
    let (mut js, mut jb) = (nalgebra::DMatrix::zeros(6, n), nalgebra::DMatrix::zeros(6, n));
    for i in 0..n {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[i] += h;
        qm[i] -= h;
        let tp = model.fk_body(&qp).unwrap();
        let tm = model.fk_body(&qm).unwrap();
        js.set_column(i, &(log6(&tp.mul(&tm.inverse())) / (2.0 * h)));
        jb.set_column(i, &(log6(&tm.inv_mul(&tp)) / (2.0 * h)));
    }
    (js, jb)
}

/// The largest relative error (`rel_err`) between the columns of `mass_matrix(q)` and the
/// thesis's column-by-column RNEA (Eq. 3.1: θ̇ = 0, g = 0, F_tip = 0, θ̈ = e_c gives column c).
pub fn crba_vs_rnea_columns(model: &Model, q: &[f64]) -> f64 {
    let n = q.len();
    let mut data = poe_core::Data::new(model);
    let m = model.mass_matrix(&mut data, q).unwrap().into_owned();
    let z = vec![0.0; n];
    let mut worst = 0.0f64;
    for c in 0..n {
        let mut e = z.clone();
        e[c] = 1.0;
        let col = model.rnea(&mut data, q, &z, &e, &poe_core::Environment::NONE).unwrap().to_vec();
        let got: Vec<f64> = (0..n).map(|r| m[(r, c)]).collect();
        worst = worst.max(rel_err(&got, &col));
    }
    worst
}
