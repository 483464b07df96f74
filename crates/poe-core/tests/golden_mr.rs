//! Golden tests against the independent oracle `modern_robotics` (MR, the Python package of Lynch &
//! Park's *Modern Robotics*), whose conventions poe-core shares: twist (ω, v), wrench (m, f),
//! G = diag(I_b, m·1) in a CG frame, SI units.
//!
//! The numbers live in `tests/golden/*.json` and are produced by `tests/golden/gen_mr_golden.py`
//! (`python3 gen_mr_golden.py --check` re-derives them from MR and compares). Each test here is
//! one MR function family; it runs poe-core on every case of every robot and requires
//! max |poe − MR| ≤ 1e-10 · max(1, max |MR|) on every entry of each output. Docstring examples are also compared with the values MR
//! prints in its docstrings (8 decimals) to 1e-7.
//!
//! How MR's chains map onto a [`Model`]:
//! - link CG frames in {s} at home are M_si = M_01 M_12 ⋯ M_{i−1,i}; the tool home pose is
//!   M_sn M_{n,n+1}; the mass and rotational inertia come from G_i = diag(I_i, m_i·1);
//! - a revolute screw axis S with ‖ω‖ = k ≠ 1 (MR's 3-link docstring arm has k = √2 for joint 1)
//!   is k times a unit screw: MR's joint at θ is poe's unit joint at kθ, and MR's torque is k
//!   times poe's. [`Chain`] applies that change of variable (k = 1 for every other robot);
//! - MR's FKinSpace/JacobianSpace docstring chains have screw joints of non-zero pitch, which a
//!   [`Model`] rejects by design (only zero-pitch revolute and prismatic joints); for those the
//!   kinematics are checked with poe-core's SE(3) primitives (`exp6`, `Pose::adjoint`) composed as
//!   in the PoE formula, and a separate test checks the rejection.

use nalgebra::{DMatrix, Dim, Matrix, Matrix3, Matrix4, Vector3, storage::RawStorage};
use poe_core::se3::{ad, exp6, hat6, log6, vee6};
use poe_core::so3::{exp3, hat, log3, vee};
use poe_core::{Data, Environment, Error, Joint, Link, Model, Pose, Twist, Wrench, robots};
use serde_json::Value;
use std::path::PathBuf;

/// Required max |poe − MR| on every number.
const TOL: f64 = 1e-10;
/// Required max |poe − value printed in MR's docstring| (printed with 8 decimals).
const PRINTED_TOL: f64 = 1e-7;

const ROBOT_FILES: [&str; 3] = ["mr_sawyer.json", "mr_textbook.json", "mr_random6.json"];

// ---------------------------------------------------------------------------------------------
// JSON helpers
// ---------------------------------------------------------------------------------------------

fn golden(name: &str) -> Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests").join("golden").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!("cannot read {}: {e} (regenerate with tests/golden/gen_mr_golden.py)", path.display())
    });
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: invalid JSON: {e}", path.display()))
}

fn arr(v: &Value) -> &[Value] {
    v.as_array().unwrap_or_else(|| panic!("expected a JSON array, got {v}"))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("expected a number, got {v}"))
}

fn vector(v: &Value) -> Vec<f64> {
    arr(v).iter().map(num).collect()
}

/// A JSON matrix (list of rows) or vector (as a column).
fn matrix(v: &Value) -> DMatrix<f64> {
    let rows = arr(v);
    if rows.iter().all(Value::is_number) {
        return DMatrix::from_column_slice(rows.len(), 1, &vector(v));
    }
    let nr = rows.len();
    let nc = arr(&rows[0]).len();
    for r in rows {
        assert_eq!(arr(r).len(), nc, "ragged matrix in golden file");
    }
    DMatrix::from_fn(nr, nc, |i, j| num(&arr(&rows[i])[j]))
}

fn mat4(v: &Value) -> Matrix4<f64> {
    let m = matrix(v);
    assert_eq!(m.shape(), (4, 4), "expected a 4x4 matrix");
    Matrix4::from_fn(|i, j| m[(i, j)])
}

fn mat3(v: &Value) -> Matrix3<f64> {
    let m = matrix(v);
    assert_eq!(m.shape(), (3, 3), "expected a 3x3 matrix");
    Matrix3::from_fn(|i, j| m[(i, j)])
}

fn pose(v: &Value) -> Pose {
    Pose::from_matrix_unchecked(&mat4(v))
}

/// The columns of a 6×n JSON matrix (MR's Slist / Blist).
fn screws(v: &Value) -> Vec<Twist> {
    let m = matrix(v);
    assert_eq!(m.nrows(), 6, "a screw list has 6 rows");
    (0..m.ncols()).map(|j| Twist::from_fn(|i, _| m[(i, j)])).collect()
}

fn dm<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

fn col(x: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(x.len(), 1, x)
}

/// A vector on one line, a matrix one row per line, every number with 17 significant digits.
fn fmt_mat(m: &DMatrix<f64>) -> String {
    let row = |i: usize| -> String {
        let r: Vec<String> = (0..m.ncols()).map(|j| format!("{:.16e}", m[(i, j)])).collect();
        r.join(", ")
    };
    if m.ncols() == 1 {
        let r: Vec<String> = (0..m.nrows()).map(|i| format!("{:.16e}", m[(i, 0)])).collect();
        format!("[{}]", r.join(", "))
    } else {
        let rows: Vec<String> = (0..m.nrows()).map(|i| format!("[{}]", row(i))).collect();
        format!("[{}]", rows.join(",\n              "))
    }
}

// ---------------------------------------------------------------------------------------------
// Comparison bookkeeping
// ---------------------------------------------------------------------------------------------

/// Collects every comparison of one test, reports all failures at the end.
struct Checker {
    family: &'static str,
    comparisons: usize,
    numbers: usize,
    max_diff: f64,
    max_printed_diff: f64,
    /// Where `max_diff` occurred, with both values (printed with `--nocapture`).
    worst: String,
    failures: Vec<String>,
}

impl Checker {
    fn new(family: &'static str) -> Self {
        Checker {
            family,
            comparisons: 0,
            numbers: 0,
            max_diff: 0.0,
            max_printed_diff: 0.0,
            worst: String::new(),
            failures: Vec::new(),
        }
    }

    /// max |expected − got| ≤ tol, entry by entry (NaN fails).
    fn check(&mut self, ctx: &str, quantity: &str, expected: &DMatrix<f64>, got: &DMatrix<f64>, tol: f64) {
        self.comparisons += 1;
        if expected.shape() != got.shape() {
            self.failures.push(format!(
                "{ctx}: {quantity}: shape {:?} expected, got {:?}\n  expected {}\n  got      {}",
                expected.shape(),
                got.shape(),
                fmt_mat(expected),
                fmt_mat(got)
            ));
            return;
        }
        let mut worst = (0.0_f64, 0, 0);
        for i in 0..expected.nrows() {
            for j in 0..expected.ncols() {
                let d = (expected[(i, j)] - got[(i, j)]).abs();
                let d = if d.is_nan() { f64::INFINITY } else { d };
                if d > worst.0 {
                    worst = (d, i, j);
                }
            }
        }
        self.numbers += expected.len();
        if tol == PRINTED_TOL {
            self.max_printed_diff = self.max_printed_diff.max(worst.0);
        } else if worst.0 > self.max_diff || self.worst.is_empty() {
            self.max_diff = worst.0;
            self.worst = format!(
                "{ctx}: {quantity}, entry ({}, {})\n  expected {}\n  got      {}",
                worst.1,
                worst.2,
                fmt_mat(expected),
                fmt_mat(got)
            );
        }
        // Relative above magnitude 1: forward dynamics of the ill-conditioned Sawyer mass matrix
        // (cond ≈ 1e4) returns accelerations of ~3e3 rad/s², where 1e-10 absolute is below the
        // rounding both packages incur (verified against a 40-digit solve of MR's own M and b).
        let scale = if tol == PRINTED_TOL { 1.0 } else { expected.iter().fold(1.0_f64, |m, x| m.max(x.abs())) };
        let tol = tol * scale;
        if worst.0 > tol {
            self.failures.push(format!(
                "{ctx}: {quantity}: max |diff| = {:.3e} > {tol:e} at ({}, {})\n  expected {}\n  got      {}",
                worst.0,
                worst.1,
                worst.2,
                fmt_mat(expected),
                fmt_mat(got)
            ));
        }
    }

    fn finish(self) {
        println!(
            "{}: {} comparisons, {} numbers, max |poe - MR| = {:.2e} (tol {TOL:e}), max |poe - printed| = {:.2e}",
            self.family, self.comparisons, self.numbers, self.max_diff, self.max_printed_diff
        );
        println!("  largest |poe - MR| at {}", self.worst);
        assert!(self.comparisons > 0, "{}: nothing was compared", self.family);
        if !self.failures.is_empty() {
            let shown: Vec<&str> = self.failures.iter().take(25).map(String::as_str).collect();
            panic!(
                "{}: {} of {} comparisons failed:\n{}{}",
                self.family,
                self.failures.len(),
                self.comparisons,
                shown.join("\n"),
                if self.failures.len() > 25 { "\n..." } else { "" }
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Robots
// ---------------------------------------------------------------------------------------------

/// One MR case's inputs (absent ones are zero).
struct Inputs {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    g: Vector3<f64>,
    f_tip: Wrench,
    tau: Vec<f64>,
}

impl Inputs {
    fn from_json(v: &Value, n: usize) -> Inputs {
        let get = |k: &str, len: usize| -> Vec<f64> {
            let x = v.get(k).map(vector).unwrap_or_else(|| vec![0.0; len]);
            assert_eq!(x.len(), len, "input {k} has the wrong length");
            x
        };
        Inputs {
            q: get("thetalist", n),
            qd: get("dthetalist", n),
            qdd: get("ddthetalist", n),
            g: Vector3::from_row_slice(&get("g", 3)),
            f_tip: Wrench::from_row_slice(&get("Ftip", 6)),
            tau: get("taulist", n),
        }
    }

    fn env(&self) -> Environment {
        Environment { gravity: self.g, f_tip: self.f_tip, friction: 0.0 }
    }
}

/// A poe-core model of an MR chain, with the per-joint scale k_i of MR's screw axes (S_i = k_i Ŝ_i
/// with Ŝ_i the unit screw of the model; k = 1 unless MR's axis is not unit).
struct Chain {
    label: String,
    model: Model,
    k: Vec<f64>,
}

impl Chain {
    fn scaled(&self, x: &[f64]) -> Vec<f64> {
        x.iter().zip(&self.k).map(|(a, k)| a * k).collect()
    }
    fn unscaled(&self, x: &[f64]) -> Vec<f64> {
        x.iter().zip(&self.k).map(|(a, k)| a / k).collect()
    }
    fn scale_columns(&self, mut j: DMatrix<f64>) -> DMatrix<f64> {
        for (c, k) in self.k.iter().enumerate() {
            j.column_mut(c).scale_mut(*k);
        }
        j
    }
    fn data(&self) -> Data {
        Data::new(&self.model)
    }
    fn ctx<T, E: std::fmt::Debug>(&self, what: &str, r: Result<T, E>) -> T {
        r.unwrap_or_else(|e| panic!("{}: {what} failed: {e:?}", self.label))
    }

    fn fk_space(&self, d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let t = self.ctx("fk_space", self.model.fk_space(d, &self.scaled(&x.q)));
        dm(&t.to_homogeneous())
    }
    fn fk_body(&self, _d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let t = self.ctx("fk_body", self.model.fk_body(&self.scaled(&x.q)));
        dm(&t.to_homogeneous())
    }
    fn jacobian_space(&self, d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let j = dm(&self.ctx("jacobian_space", self.model.jacobian_space(d, &self.scaled(&x.q))));
        self.scale_columns(j)
    }
    fn jacobian_body(&self, d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let j = dm(&self.ctx("jacobian_body", self.model.jacobian_body(d, &self.scaled(&x.q))));
        self.scale_columns(j)
    }
    /// τ_MR = k ∘ τ_poe(kθ, kθ̇, kθ̈).
    fn rnea(&self, d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let (q, qd, qdd) = (self.scaled(&x.q), self.scaled(&x.qd), self.scaled(&x.qdd));
        let tau = self.ctx("rnea", self.model.rnea(d, &q, &qd, &qdd, &x.env())).to_vec();
        col(&self.scaled(&tau))
    }
    /// M_MR = K M_poe K.
    fn mass_matrix(&self, d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let m = dm(&self.ctx("mass_matrix", self.model.mass_matrix(d, &self.scaled(&x.q))));
        let k = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&self.k));
        &k * m * &k
    }
    fn velocity_torques(&self, d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let (q, qd) = (self.scaled(&x.q), self.scaled(&x.qd));
        let tau = self.ctx("velocity_torques", self.model.velocity_torques(d, &q, &qd)).to_vec();
        col(&self.scaled(&tau))
    }
    fn gravity_torques(&self, d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let tau = self.ctx("gravity_torques", self.model.gravity_torques(d, &self.scaled(&x.q), &x.g)).to_vec();
        col(&self.scaled(&tau))
    }
    fn tip_torques(&self, d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let tau = self.ctx("tip_torques", self.model.tip_torques(d, &self.scaled(&x.q), &x.f_tip)).to_vec();
        col(&self.scaled(&tau))
    }
    /// θ̈_MR = θ̈_poe(kθ, kθ̇, τ/k) / k.
    fn forward_dynamics(&self, d: &mut Data, x: &Inputs) -> DMatrix<f64> {
        let (q, qd, tau) = (self.scaled(&x.q), self.scaled(&x.qd), self.unscaled(&x.tau));
        let qdd = self.ctx("forward_dynamics", self.model.forward_dynamics(d, &q, &qd, &tau, &x.env())).to_vec();
        col(&self.unscaled(&qdd))
    }
}

/// The PoE kinematics of an MR chain evaluated with poe-core's SE(3) primitives only.
#[derive(Clone)]
struct Kin {
    slist: Vec<Twist>,
    blist: Vec<Twist>,
    m: Option<Pose>,
}

impl Kin {
    /// The kinematic data of a docstring example (its own inputs, falling back to the robot's).
    fn with_inputs(&self, inputs: &Value) -> Kin {
        Kin {
            slist: inputs.get("Slist").map(screws).unwrap_or_else(|| self.slist.clone()),
            blist: inputs.get("Blist").map(screws).unwrap_or_else(|| self.blist.clone()),
            m: inputs.get("M").map(pose).or(self.m),
        }
    }
    /// e^{[S_1]θ_1} ⋯ e^{[S_n]θ_n} M.
    fn fk_space(&self, x: &Inputs) -> Option<DMatrix<f64>> {
        let mut t = Pose::IDENTITY;
        for (s, q) in self.slist.iter().zip(&x.q) {
            t = t.mul(&exp6(s, *q));
        }
        Some(dm(&t.mul(self.m.as_ref()?).to_homogeneous()))
    }
    /// M e^{[B_1]θ_1} ⋯ e^{[B_n]θ_n}.
    fn fk_body(&self, x: &Inputs) -> Option<DMatrix<f64>> {
        let mut t = *self.m.as_ref()?;
        for (b, q) in self.blist.iter().zip(&x.q) {
            t = t.mul(&exp6(b, *q));
        }
        Some(dm(&t.to_homogeneous()))
    }
    /// J_s,i = Ad_{e^{[S_1]θ_1} ⋯ e^{[S_{i−1}]θ_{i−1}}} S_i.
    fn jacobian_space(&self, x: &Inputs) -> Option<DMatrix<f64>> {
        let n = self.slist.len();
        let mut j = DMatrix::zeros(6, n);
        let mut t = Pose::IDENTITY;
        for i in 0..n {
            j.set_column(i, &(t.adjoint() * self.slist[i]));
            t = t.mul(&exp6(&self.slist[i], x.q[i]));
        }
        Some(j)
    }
    /// J_b,i = Ad_{e^{−[B_n]θ_n} ⋯ e^{−[B_{i+1}]θ_{i+1}}} B_i.
    fn jacobian_body(&self, x: &Inputs) -> Option<DMatrix<f64>> {
        let n = self.blist.len();
        let mut j = DMatrix::zeros(6, n);
        let mut t = Pose::IDENTITY;
        for i in (0..n).rev() {
            j.set_column(i, &(t.adjoint() * self.blist[i]));
            t = t.mul(&exp6(&self.blist[i], -x.q[i]));
        }
        Some(j)
    }
}

struct Robot {
    label: String,
    n: usize,
    kin: Kin,
    chains: Vec<Chain>,
    cases: Vec<Value>,
    docstring: Vec<Value>,
    model_json: Value,
}

/// Joints of an MR screw list: unit revolute (ω ≠ 0) or prismatic (ω = 0) axes and their scales.
fn joints_of(slist: &[Twist]) -> (Vec<Joint>, Vec<f64>) {
    let mut joints = Vec::new();
    let mut k = Vec::new();
    for (i, s) in slist.iter().enumerate() {
        let w = s.fixed_rows::<3>(0).norm();
        let name = format!("j{}", i + 1);
        if w > 0.0 {
            joints.push(Joint::revolute(&name, s / w));
            k.push(w);
        } else {
            let v = s.fixed_rows::<3>(3).norm();
            joints.push(Joint::prismatic(&name, s / v));
            k.push(v);
        }
    }
    (joints, k)
}

/// A poe-core model from MR's (Slist, Mlist, Glist): CG frames M_si = M_01 ⋯ M_{i−1,i},
/// tool M_sn M_{n,n+1}, m_i and I_i read off G_i = diag(I_i, m_i·1).
fn model_from_mr(label: &str, model: &Value) -> Option<Chain> {
    let slist = screws(&model["Slist"]);
    let mlist: Vec<Pose> = arr(model.get("Mlist")?).iter().map(pose).collect();
    let glist: Vec<DMatrix<f64>> = arr(model.get("Glist")?).iter().map(matrix).collect();
    let n = slist.len();
    assert_eq!(mlist.len(), n + 1, "{label}: Mlist has n + 1 frames");
    assert_eq!(glist.len(), n, "{label}: Glist has n inertias");
    let (joints, k) = joints_of(&slist);
    let mut links = Vec::new();
    let mut t = Pose::IDENTITY;
    for i in 0..n {
        t = t.mul(&mlist[i]);
        let g = &glist[i];
        let mass = g[(3, 3)];
        for r in 0..6 {
            for c in 0..6 {
                let expect = if r >= 3 && c >= 3 {
                    if r == c { mass } else { 0.0 }
                } else if r < 3 && c < 3 {
                    g[(r, c)]
                } else {
                    0.0
                };
                assert_eq!(g[(r, c)], expect, "{label}: G_{} is not diag(I, m 1)", i + 1);
            }
        }
        let inertia = Matrix3::from_fn(|r, c| g[(r, c)]);
        links.push(Link::new(&format!("l{}", i + 1), mass, t, inertia));
    }
    let tool = t.mul(&mlist[n]);
    let model =
        Model::new(&joints, &links, tool).unwrap_or_else(|e| panic!("{label}: poe-core rejects MR's model: {e}"));
    Some(Chain { label: format!("{label} (model from MR form)"), model, k })
}

fn robots_in(file: &str) -> Vec<Robot> {
    let root = golden(file);
    let mut out = Vec::new();
    for r in arr(&root["robots"]) {
        let name = r["name"].as_str().expect("robot name");
        let label = format!("{file}/{name}");
        let model = &r["model"];
        let n = model["n"].as_u64().expect("n") as usize;
        let kin = Kin { slist: screws(&model["Slist"]), blist: screws(&model["Blist"]), m: model.get("M").map(pose) };
        assert_eq!(kin.slist.len(), n, "{label}: Slist has n columns");
        let mut chains: Vec<Chain> = model_from_mr(&label, model).into_iter().collect();
        if name == "sawyer" {
            chains.push(Chain {
                label: format!("{label} (poe_core::robots::sawyer())"),
                model: robots::sawyer(),
                k: vec![1.0; n],
            });
        }
        out.push(Robot {
            label,
            n,
            kin,
            chains,
            cases: arr(&r["cases"]).to_vec(),
            docstring: arr(&r["docstring"]).to_vec(),
            model_json: model.clone(),
        });
    }
    out
}

fn all_robots() -> Vec<Robot> {
    ROBOT_FILES.iter().flat_map(|f| robots_in(f)).collect()
}

fn case_ctx(robot: &Robot, case: &Value, i: usize) -> String {
    let idx = case.get("index").and_then(Value::as_u64).unwrap_or(i as u64);
    format!("{} case {idx}", robot.label)
}

type ChainFn = fn(&Chain, &mut Data, &Inputs) -> DMatrix<f64>;
type KinFn = fn(&Kin, &Inputs) -> Option<DMatrix<f64>>;

/// Compares poe-core with MR's `mr_key` output on every case and docstring example of every
/// robot: through each poe-core model of the robot (`model_fn`) and, for kinematics, through the
/// SE(3) primitives (`kin_fn`).
fn run_family(family: &'static str, mr_key: &str, model_fn: ChainFn, kin_fn: Option<KinFn>) {
    let mut ck = Checker::new(family);
    for robot in all_robots() {
        let mut datas: Vec<Data> = robot.chains.iter().map(Chain::data).collect();
        for (i, case) in robot.cases.iter().enumerate() {
            let Some(expected) = case.get(mr_key) else { continue };
            let expected = matrix(expected);
            let ctx = case_ctx(&robot, case, i);
            let x = Inputs::from_json(case, robot.n);
            for (chain, data) in robot.chains.iter().zip(&mut datas) {
                let got = model_fn(chain, data, &x);
                ck.check(&format!("{ctx} [{}]", chain.label), mr_key, &expected, &got, TOL);
            }
            if let Some(got) = kin_fn.and_then(|f| f(&robot.kin, &x)) {
                ck.check(&format!("{ctx} [SE(3) primitives]"), mr_key, &expected, &got, TOL);
            }
        }
        for d in &robot.docstring {
            if d["function"].as_str() != Some(mr_key) {
                continue;
            }
            let ctx = format!("{} docstring {mr_key}", robot.label);
            let x = Inputs::from_json(&d["inputs"], robot.n);
            let (mr, printed) = (matrix(&d["mr"]), matrix(&d["printed"]));
            let mut results = Vec::new();
            for (chain, data) in robot.chains.iter().zip(&mut datas) {
                results.push((chain.label.clone(), model_fn(chain, data, &x)));
            }
            if let Some(got) = kin_fn.and_then(|f| f(&robot.kin.with_inputs(&d["inputs"]), &x)) {
                results.push(("SE(3) primitives".to_string(), got));
            }
            assert!(!results.is_empty(), "{ctx}: no poe-core evaluation available");
            for (label, got) in results {
                ck.check(&format!("{ctx} [{label}]"), "MR value", &mr, &got, TOL);
                ck.check(&format!("{ctx} [{label}]"), "docstring printed value", &printed, &got, PRINTED_TOL);
            }
        }
    }
    ck.finish();
}

// ---------------------------------------------------------------------------------------------
// Kinematics and dynamics, one test per MR function
// ---------------------------------------------------------------------------------------------

#[test]
fn fk_space() {
    run_family("fk_space (FKinSpace)", "FKinSpace", Chain::fk_space, Some(Kin::fk_space));
}

#[test]
fn fk_body() {
    run_family("fk_body (FKinBody)", "FKinBody", Chain::fk_body, Some(Kin::fk_body));
    // The model's body screws are MR's Blist = Ad(M⁻¹) Slist (up to the joint scales).
    let mut ck = Checker::new("fk_body: body screws vs MR Blist");
    for robot in all_robots() {
        let blist = matrix(&robot.model_json["Blist"]);
        for chain in &robot.chains {
            let got = DMatrix::from_fn(6, robot.n, |r, c| chain.model.body_screw(c)[r] * chain.k[c]);
            ck.check(&chain.label, "Blist", &blist, &got, TOL);
        }
    }
    ck.finish();
}

#[test]
fn jacobian_space() {
    run_family("jacobian_space (JacobianSpace)", "JacobianSpace", Chain::jacobian_space, Some(Kin::jacobian_space));
}

#[test]
fn jacobian_body() {
    run_family("jacobian_body (JacobianBody)", "JacobianBody", Chain::jacobian_body, Some(Kin::jacobian_body));
}

#[test]
fn rnea() {
    run_family("rnea (InverseDynamics)", "InverseDynamics", Chain::rnea, None);
}

#[test]
fn mass_matrix() {
    run_family("mass_matrix (MassMatrix)", "MassMatrix", Chain::mass_matrix, None);
}

#[test]
fn velocity_torques() {
    run_family("velocity_torques (VelQuadraticForces)", "VelQuadraticForces", Chain::velocity_torques, None);
}

#[test]
fn gravity_torques() {
    run_family("gravity_torques (GravityForces)", "GravityForces", Chain::gravity_torques, None);
}

#[test]
fn tip_torques() {
    run_family("tip_torques (EndEffectorForces)", "EndEffectorForces", Chain::tip_torques, None);
}

#[test]
fn forward_dynamics() {
    run_family("forward_dynamics (ForwardDynamics)", "ForwardDynamics", Chain::forward_dynamics, None);
}

// ---------------------------------------------------------------------------------------------
// SE(3) / SO(3) maps
// ---------------------------------------------------------------------------------------------

fn se3_cases(key: &str) -> Vec<Value> {
    arr(&golden("mr_se3.json")[key]).to_vec()
}

fn se3_docstring(function: &str) -> (Value, DMatrix<f64>, DMatrix<f64>) {
    let root = golden("mr_se3.json");
    let d = arr(&root["docstring"])
        .iter()
        .find(|d| d["function"].as_str() == Some(function))
        .unwrap_or_else(|| panic!("mr_se3.json has no {function} docstring case"))
        .clone();
    let (mr, printed) = (matrix(&d["mr"]), matrix(&d["printed"]));
    (d["inputs"].clone(), mr, printed)
}

fn check_docstring(ck: &mut Checker, function: &str, mr: &DMatrix<f64>, printed: &DMatrix<f64>, got: &DMatrix<f64>) {
    let ctx = format!("mr_se3.json docstring {function}");
    ck.check(&ctx, "MR value", mr, got, TOL);
    ck.check(&ctx, "docstring printed value", printed, got, PRINTED_TOL);
}

#[test]
fn exp6_matrix_exp6() {
    let mut ck = Checker::new("exp6 (MatrixExp6)");
    for (i, c) in se3_cases("exp6").iter().enumerate() {
        let v = Twist::from_row_slice(&vector(&c["V"]));
        let got = dm(&exp6(&v, 1.0).to_homogeneous());
        ck.check(&format!("mr_se3.json exp6 case {i}"), "MatrixExp6(VecTose3(V))", &matrix(&c["T"]), &got, TOL);
    }
    let (inputs, mr, printed) = se3_docstring("MatrixExp6");
    let v = vee6(&mat4(&inputs["se3mat"]));
    check_docstring(&mut ck, "MatrixExp6", &mr, &printed, &dm(&exp6(&v, 1.0).to_homogeneous()));
    ck.finish();
}

#[test]
fn log6_matrix_log6() {
    let mut ck = Checker::new("log6 (MatrixLog6)");
    for (i, c) in se3_cases("log6").iter().enumerate() {
        let got = col(log6(&pose(&c["T"])).as_slice());
        ck.check(&format!("mr_se3.json log6 case {i}"), "se3ToVec(MatrixLog6(T))", &matrix(&c["V"]), &got, TOL);
    }
    let (inputs, mr, printed) = se3_docstring("MatrixLog6");
    let got = dm(&hat6(&log6(&pose(&inputs["T"]))));
    check_docstring(&mut ck, "MatrixLog6", &mr, &printed, &got);
    ck.finish();
}

#[test]
fn exp3_matrix_exp3() {
    let mut ck = Checker::new("exp3 (MatrixExp3)");
    for (i, c) in se3_cases("exp3").iter().enumerate() {
        let w = Vector3::from_row_slice(&vector(&c["omega"]));
        ck.check(
            &format!("mr_se3.json exp3 case {i}"),
            "MatrixExp3(VecToso3(w))",
            &matrix(&c["R"]),
            &dm(&exp3(&w)),
            TOL,
        );
    }
    let (inputs, mr, printed) = se3_docstring("MatrixExp3");
    let w = vee(&mat3(&inputs["so3mat"]));
    check_docstring(&mut ck, "MatrixExp3", &mr, &printed, &dm(&exp3(&w)));
    ck.finish();
}

#[test]
fn log3_matrix_log3() {
    let mut ck = Checker::new("log3 (MatrixLog3)");
    for (i, c) in se3_cases("log3").iter().enumerate() {
        let got = col(log3(&mat3(&c["R"])).as_slice());
        ck.check(&format!("mr_se3.json log3 case {i}"), "so3ToVec(MatrixLog3(R))", &matrix(&c["omega"]), &got, TOL);
    }
    let (inputs, mr, printed) = se3_docstring("MatrixLog3");
    check_docstring(&mut ck, "MatrixLog3", &mr, &printed, &dm(&hat(&log3(&mat3(&inputs["R"])))));
    ck.finish();
}

#[test]
fn adjoint() {
    let mut ck = Checker::new("adjoint (Adjoint)");
    for (i, c) in se3_cases("adjoint").iter().enumerate() {
        let got = dm(&pose(&c["T"]).adjoint());
        ck.check(&format!("mr_se3.json adjoint case {i}"), "Adjoint(T)", &matrix(&c["AdT"]), &got, TOL);
    }
    let (inputs, mr, printed) = se3_docstring("Adjoint");
    check_docstring(&mut ck, "Adjoint", &mr, &printed, &dm(&pose(&inputs["T"]).adjoint()));
    ck.finish();
}

#[test]
fn ad_lie_bracket() {
    let mut ck = Checker::new("ad (ad)");
    for (i, c) in se3_cases("ad").iter().enumerate() {
        let v = Twist::from_row_slice(&vector(&c["V"]));
        ck.check(&format!("mr_se3.json ad case {i}"), "ad(V)", &matrix(&c["adV"]), &dm(&ad(&v)), TOL);
    }
    let (inputs, mr, printed) = se3_docstring("ad");
    let v = Twist::from_row_slice(&vector(&inputs["V"]));
    check_docstring(&mut ck, "ad", &mr, &printed, &dm(&ad(&v)));
    ck.finish();
}

// ---------------------------------------------------------------------------------------------
// The golden data itself and how it maps onto poe-core
// ---------------------------------------------------------------------------------------------

/// Every file holds what the generator is meant to write (guards against truncated files).
#[test]
fn golden_files_are_complete() {
    let robots = all_robots();
    let names: Vec<&str> = robots.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(
        names,
        [
            "mr_sawyer.json/sawyer",
            "mr_textbook.json/mr_3link_arm",
            "mr_textbook.json/mr_fk_3joint",
            "mr_textbook.json/mr_jacobian_4joint",
            "mr_random6.json/random6"
        ]
    );
    for r in &robots {
        assert!(r.cases.len() >= 20, "{}: {} cases", r.label, r.cases.len());
        let dynamic = r.model_json.get("Mlist").is_some();
        assert_eq!(!r.chains.is_empty(), dynamic, "{}: a poe-core model exactly when MR has Mlist/Glist", r.label);
        for c in &r.cases {
            let keys: &[&str] = if dynamic {
                &[
                    "FKinSpace",
                    "FKinBody",
                    "JacobianSpace",
                    "JacobianBody",
                    "InverseDynamics",
                    "MassMatrix",
                    "VelQuadraticForces",
                    "GravityForces",
                    "EndEffectorForces",
                    "ForwardDynamics",
                ]
            } else if r.kin.m.is_some() {
                &["FKinSpace", "FKinBody", "JacobianSpace", "JacobianBody"]
            } else {
                &["JacobianSpace", "JacobianBody"]
            };
            for k in keys {
                assert!(c.get(*k).is_some(), "{}: a case lacks {k}", r.label);
            }
        }
    }
    let docs: usize = robots.iter().map(|r| r.docstring.len()).sum();
    assert_eq!(docs, 10, "docstring examples of FKinSpace/FKinBody/JacobianSpace/JacobianBody and the 6 dynamics");
    let se3 = golden("mr_se3.json");
    for k in ["exp6", "log6", "exp3", "log3", "adjoint", "ad"] {
        assert!(arr(&se3[k]).len() >= 20, "mr_se3.json: {k}");
    }
    assert_eq!(arr(&se3["docstring"]).len(), 6);
}

/// The built-in Sawyer is exactly the dissertation model the golden file was made from.
#[test]
fn sawyer_builtin_matches_golden_model() {
    let robots = robots_in("mr_sawyer.json");
    let chains = &robots[0].chains;
    let (from_mr, builtin) = (&chains[0].model, &chains[1].model);
    let mut ck = Checker::new("robots::sawyer() vs mr_sawyer.json model");
    let p = |t: &Pose| dm(&t.to_homogeneous());
    ck.check("sawyer", "tool home M", &p(from_mr.tool_home()), &p(builtin.tool_home()), 1e-15);
    for i in 0..7 {
        let ctx = format!("sawyer joint/link {}", i + 1);
        ck.check(&ctx, "S_i", &dm(&from_mr.space_screw(i)), &dm(&builtin.space_screw(i)), 0.0);
        let (a, b) = (&from_mr.links()[i], &builtin.links()[i]);
        ck.check(&ctx, "mass", &col(&[a.mass]), &col(&[b.mass]), 0.0);
        // x / 1000 (MR form) and x * 1e-3 (robots.rs) may differ by an ulp.
        ck.check(&ctx, "inertia", &dm(&a.inertia), &dm(&b.inertia), 1e-17);
        ck.check(&ctx, "CG frame M_si", &p(&a.cg_home), &p(&b.cg_home), 1e-15);
    }
    for i in 0..=7 {
        let mlist = pose(&arr(&robots[0].model_json["Mlist"])[i]);
        ck.check(
            "sawyer",
            &format!("M_{i},{} (relative_cg_home)", i + 1),
            &p(&mlist),
            &p(&builtin.relative_cg_home(i)),
            1e-15,
        );
    }
    ck.finish();
}

/// MR's docstring chains that a poe-core `Model` cannot represent are rejected with the right
/// error (the tests above then use the SE(3) primitives or a change of joint variable).
#[test]
fn non_representable_mr_chains_are_rejected() {
    for robot in all_robots() {
        let (joints, k) = joints_of(&robot.kin.slist);
        let links: Vec<Link> = (0..robot.n).map(|i| Link::massless(&format!("l{i}"), Pose::IDENTITY)).collect();
        let tool = robot.kin.m.unwrap_or(Pose::IDENTITY);
        let unit = Model::new(&joints, &links, tool);
        match robot.label.as_str() {
            // Joint 3 is a screw of pitch ω·v = (0,0,−1)·(−6,0,−0.1) = 0.1.
            "mr_textbook.json/mr_fk_3joint" => {
                assert!(
                    matches!(unit, Err(Error::NonZeroPitch { joint: 2, pitch }) if (pitch - 0.1).abs() < 1e-15),
                    "{}: {unit:?}",
                    robot.label
                );
            }
            // Joint 1 is (0,0,1 | 0,0.2,0.2): pitch 0.2.
            "mr_textbook.json/mr_jacobian_4joint" => {
                assert!(
                    matches!(unit, Err(Error::NonZeroPitch { joint: 0, pitch }) if (pitch - 0.2).abs() < 1e-15),
                    "{}: {unit:?}",
                    robot.label
                );
            }
            "mr_textbook.json/mr_3link_arm" => {
                // As unit screws the chain is fine; MR's raw axis 1 has |ω| = √2 and is refused.
                assert!(unit.is_ok(), "{}: {unit:?}", robot.label);
                assert!((k[0] - 2f64.sqrt()).abs() < 1e-15 && k[1] == 1.0 && k[2] == 1.0, "{k:?}");
                let raw: Vec<Joint> = robot.kin.slist.iter().map(|s| Joint::revolute("raw", *s)).collect();
                let r = Model::new(&raw, &links, tool);
                assert!(
                    matches!(r, Err(Error::NotUnitAxis { joint: 0, norm }) if (norm - 2f64.sqrt()).abs() < 1e-15),
                    "{}: {r:?}",
                    robot.label
                );
            }
            _ => {
                assert!(unit.is_ok(), "{}: {unit:?}", robot.label);
                assert!(k.iter().all(|&k| (k - 1.0).abs() < 1e-15), "{}: {k:?}", robot.label);
            }
        }
    }
}
