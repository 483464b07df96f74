//! Kinematic trees and mimic joints: a mimic model against the same tree with every joint
//! independent (J = J_full G, J̇ = J̇_full G, τ = Gᵀτ_full, M = GᵀM_full G at θ_full = Gθ + offsets),
//! finite differences (FK vs J, J vs J̇, potential vs gravity torques, the power identity),
//! forward ∘ inverse dynamics, a massless branch that changes nothing, construction errors, and
//! Pinocchio 4's own mimic model of tests/golden/mimic_arm.urdf (golden numbers written by
//! tests/golden/gen_mimic_golden.py).

mod common;
use common::{Rng, coupling_matrix, random_chain, random_tree};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use poe_core::se3::log6;
use poe_core::{Data, Environment, Error, Joint, JointKind, Link, MAX_DOF, MAX_JOINTS, Model, Pose, Twist, Wrench};

fn dm(rows: usize, cols: usize, f: impl Fn(usize, usize) -> f64) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, f)
}

/// max |a − b| / (1 + max |b|).
fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    (a - b).abs().max() / (1.0 + b.abs().max())
}

fn col(x: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(x.len(), 1, x)
}

fn jac(model: &Model, data: &mut Data, q: &[f64], body: bool) -> DMatrix<f64> {
    let j = if body { model.jacobian_body(data, q) } else { model.jacobian_space(data, q) }.unwrap();
    dm(6, j.ncols(), |r, c| j[(r, c)])
}

fn jac_dot(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], body: bool) -> DMatrix<f64> {
    let j = if body { model.jacobian_dot_body(data, q, qd) } else { model.jacobian_dot_space(data, q, qd) }.unwrap();
    dm(6, j.ncols(), |r, c| j[(r, c)])
}

fn mass(model: &Model, data: &mut Data, q: &[f64]) -> DMatrix<f64> {
    let m = model.mass_matrix(data, q).unwrap();
    dm(m.nrows(), m.ncols(), |r, c| m[(r, c)])
}

fn pose_mat(p: &Pose) -> DMatrix<f64> {
    let h = p.to_homogeneous();
    dm(4, 4, |r, c| h[(r, c)])
}

/// Checks every identity between a mimic model and the same tree with independent joints at a
/// few seeded states; returns the largest relative disagreement seen.
fn check_against_full(mimic: &Model, full: &Model, rng: &mut Rng) -> f64 {
    let (g, off) = coupling_matrix(mimic);
    let (n, nj) = (mimic.dof(), mimic.joint_count());
    assert_eq!(full.dof(), nj);
    assert_eq!(g.shape(), (nj, n));
    let (mut dm_, mut df) = (Data::new(mimic), Data::new(full));
    let env = Environment {
        gravity: Vector3::new(0.3, -1.2, -9.81),
        f_tip: Wrench::new(0.4, -0.2, 0.1, 3.0, -1.0, 2.0),
        friction: 0.0,
    };
    let mut worst: f64 = 0.0;
    for _ in 0..4 {
        let (q, qd, qdd) = (rng.vec(n, -1.5, 1.5), rng.vec(n, -1.0, 1.0), rng.vec(n, -1.0, 1.0));
        let qf: Vec<f64> = (&g * col(&q)).iter().zip(&off).map(|(x, o)| x + o).collect();
        let qdf: Vec<f64> = (&g * col(&qd)).iter().copied().collect();
        let qddf: Vec<f64> = (&g * col(&qdd)).iter().copied().collect();
        let mut expanded = vec![0.0; nj];
        mimic.expand_positions(&q, &mut expanded).unwrap();
        worst = worst.max(rel(&col(&expanded), &col(&qf)));
        // FK: tool (space and body forms) and every frame.
        let t = mimic.fk_space(&mut dm_, &q).unwrap();
        let tf = full.fk_space(&mut df, &qf).unwrap();
        worst = worst.max(rel(&pose_mat(&t), &pose_mat(&tf)));
        worst = worst.max(rel(&pose_mat(&mimic.fk_body(&q).unwrap()), &pose_mat(&tf)));
        mimic.fk_all(&mut dm_, &q).unwrap();
        full.fk_all(&mut df, &qf).unwrap();
        for (a, b) in dm_.frame_poses().iter().zip(df.frame_poses()) {
            worst = worst.max(rel(&pose_mat(a), &pose_mat(b)));
        }
        // Jacobians and their rates: J = J_full G.
        for body in [false, true] {
            worst = worst.max(rel(&jac(mimic, &mut dm_, &q, body), &(jac(full, &mut df, &qf, body) * &g)));
            let jd = jac_dot(mimic, &mut dm_, &q, &qd, body);
            worst = worst.max(rel(&jd, &(jac_dot(full, &mut df, &qf, &qdf, body) * &g)));
        }
        // Dynamics: τ = Gᵀτ_full, M = GᵀM_full G, and the other torque functions.
        let tau = col(mimic.rnea(&mut dm_, &q, &qd, &qdd, &env).unwrap());
        let tau_f = col(full.rnea(&mut df, &qf, &qdf, &qddf, &env).unwrap());
        worst = worst.max(rel(&tau, &(g.transpose() * &tau_f)));
        let b = col(mimic.bias(&mut dm_, &q, &qd, &env).unwrap());
        worst = worst.max(rel(&b, &(g.transpose() * col(full.bias(&mut df, &qf, &qdf, &env).unwrap()))));
        let gr = col(mimic.gravity_torques(&mut dm_, &q, &env.gravity).unwrap());
        let gr_f = col(full.gravity_torques(&mut df, &qf, &env.gravity).unwrap());
        worst = worst.max(rel(&gr, &(g.transpose() * gr_f)));
        let tip = col(mimic.tip_torques(&mut dm_, &q, &env.f_tip).unwrap());
        worst = worst.max(rel(&tip, &(g.transpose() * col(full.tip_torques(&mut df, &qf, &env.f_tip).unwrap()))));
        // J_bᵀ F_tip is the tip torque of the coupled model too.
        worst = worst.max(rel(&tip, &(jac(mimic, &mut dm_, &q, true).transpose() * col(env.f_tip.as_slice()))));
        let vel = col(mimic.velocity_torques(&mut dm_, &q, &qd).unwrap());
        worst = worst.max(rel(&vel, &(g.transpose() * col(full.velocity_torques(&mut df, &qf, &qdf).unwrap()))));
        let m = mass(mimic, &mut dm_, &q);
        worst = worst.max(rel(&m, &(g.transpose() * mass(full, &mut df, &qf) * &g)));
        // Forward dynamics inverts RNEA with the coupled M.
        let tau_v: Vec<f64> = tau.iter().copied().collect();
        let back = col(mimic.forward_dynamics(&mut dm_, &q, &qd, &tau_v, &env).unwrap());
        worst = worst.max(rel(&back, &col(&qdd)));
        // Energy: kinetic ½θ̇ᵀMθ̇ with the coupled M, potential of every link.
        let (k, p) = mimic.energy(&mut dm_, &q, &qd, &env.gravity).unwrap();
        let (kf, pf) = full.energy(&mut df, &qf, &qdf, &env.gravity).unwrap();
        worst = worst.max((k - kf).abs() / (1.0 + kf.abs())).max((p - pf).abs() / (1.0 + pf.abs()));
    }
    worst
}

#[test]
fn on_chain_mimic_equals_the_full_chain_times_g() {
    let mut rng = Rng(151);
    let full = random_chain(&mut rng, 7, |i| i == 4);
    // Joint 3 mimics joint 1 (revolute of revolute), joint 5 mimics the prismatic joint 4.
    let mut joints = full.all_joints().to_vec();
    joints[3] = joints[3].with_mimic(1, -0.8, 0.3);
    joints[5] = joints[5].with_mimic(4, 2.5, -0.2);
    let mimic = Model::new(&joints, full.links(), *full.tool_home()).unwrap();
    assert_eq!((mimic.dof(), mimic.joint_count()), (5, 7));
    assert!(!mimic.is_serial() && full.is_serial());
    assert_eq!(mimic.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["j0", "j1", "j2", "j4", "j6"]);
    assert_eq!((mimic.dof_index(3), mimic.dof_index(4), mimic.dof_joint(3)), (None, Some(3), 4));
    let worst = check_against_full(&mimic, &full, &mut rng);
    println!("on-chain mimic vs full chain × G: worst relative disagreement {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn tree_with_mimic_branches_equals_the_full_tree_times_g() {
    let mut rng = Rng(152);
    // 0 ← base; 1 on link 1; 2 on link 2; 3 on link 2 (sibling of 2); 4 on link 3; 5 on link 5;
    // 6 on link 1 (a second branch); 7 on link 7. Tool on link 6 (after joint 5).
    let parents = [0, 1, 2, 2, 3, 5, 1, 7];
    let mimics = [(3, 2, -1.0, 0.05), (7, 1, 0.6, 0.0), (6, 0, 1.3, -0.4)];
    let (mimic, full) = random_tree(&mut rng, &parents, |i| i == 4 || i == 7, &mimics, 6);
    let full = full.unwrap();
    assert_eq!((mimic.dof(), mimic.joint_count(), mimic.tool_link()), (5, 8, 6));
    let worst = check_against_full(&mimic, &full, &mut rng);
    println!("tree with mimic branches vs full tree × G: worst relative disagreement {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
    // The full tree on its own: a tool on a branch, independent joints (G = 1).
    let worst_full = check_against_full(&full, &full, &mut rng);
    assert!(worst_full < 1e-13, "{worst_full}");
}

#[test]
fn moves_and_point_jacobian_follow_the_tree() {
    let mut rng = Rng(153);
    let parents = [0, 1, 2, 2, 3, 5, 1, 7];
    let mimics = [(3, 2, -1.0, 0.05), (7, 1, 0.6, 0.0)];
    let (m, _) = random_tree(&mut rng, &parents, |i| i == 4, &mimics, 6);
    // DoFs: 0 = j0, 1 = j1, 2 = j2, 3 = j4, 4 = j5, 5 = j6. Link 4 (after j3) rides on j0, j1 and
    // j3, which mimics j2: DoFs 0, 1, 2. Link 8 (after j7) rides on j0, j6 and j7 (mimics j1).
    let moving = |link: usize| (0..m.dof()).filter(|&k| m.moves(k, link)).collect::<Vec<_>>();
    assert_eq!(moving(4), [0, 1, 2]);
    assert_eq!(moving(8), [0, 1, 5]);
    assert_eq!(moving(6), [0, 1, 2, 3, 4]);
    assert_eq!(moving(0), Vec::<usize>::new());
    // ṗ of a point on every link, by finite differences of FK, against the point Jacobian.
    let mut data = Data::new(&m);
    let n = m.dof();
    let q = rng.vec(n, -1.0, 1.0);
    let p_home = Vector3::new(0.1, -0.2, 0.3);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for link in 0..=m.joint_count() {
        let k_frame = m.frames().len();
        let mut mm = m.clone();
        let idx = mm.add_frame("probe", link, Pose::from_translation(p_home)).unwrap();
        assert_eq!(idx, k_frame);
        let mut d2 = Data::new(&mm);
        let p = mm.fk_frame(&mut d2, &q, idx).unwrap().translation;
        mm.jacobian_space(&mut data, &q).unwrap();
        for k in 0..n {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += h;
            qm[k] -= h;
            let fd = (mm.fk_frame(&mut d2, &qp, idx).unwrap().translation
                - mm.fk_frame(&mut d2, &qm, idx).unwrap().translation)
                / (2.0 * h);
            let an = mm.point_jacobian_column(&data, k, link, &p);
            worst = worst.max((fd - an).norm());
            if !mm.moves(k, link) {
                assert_eq!(an, Vector3::zeros());
                assert!(fd.norm() < 1e-9, "DoF {k} moves link {link}: {fd}");
            }
        }
    }
    println!("point Jacobian vs central differences over all links: {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn tree_finite_differences_fk_jdot_gravity_and_power() {
    let mut rng = Rng(154);
    let parents = [0, 1, 2, 3, 3, 5, 2];
    let mimics = [(4, 3, 0.7, 0.2), (6, 1, -1.2, 0.0)];
    let (m, _) = random_tree(&mut rng, &parents, |i| i == 2 || i == 5, &mimics, 6);
    let n = m.dof();
    let mut data = Data::new(&m);
    let g = Vector3::new(0.0, 0.0, -9.81);
    let h = 1e-6;
    let (mut e_j, mut e_jd, mut e_g, mut e_p, mut e_m) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..3 {
        let (q, qd, qdd) = (rng.vec(n, -1.5, 1.5), rng.vec(n, -1.0, 1.0), rng.vec(n, -1.0, 1.0));
        let js = jac(&m, &mut data, &q, false);
        let jdot = jac_dot(&m, &mut data, &q, &qd, false);
        let t0 = m.fk_space(&mut data, &q).unwrap();
        let (mut jd_fd, mut j_fd) = (DMatrix::zeros(6, n), DMatrix::zeros(6, n));
        for k in 0..n {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += h;
            qm[k] -= h;
            // Space twist of the tool: log(T(q + h e_k) T(q)⁻¹) / h, centred.
            let tp = m.fk_space(&mut data, &qp).unwrap();
            let tm = m.fk_space(&mut data, &qm).unwrap();
            let tw = (log6(&tp.mul(&t0.inverse())) - log6(&tm.mul(&t0.inverse()))) / (2.0 * h);
            j_fd.set_column(k, &DVector::from_column_slice(tw.as_slice()));
            // Gravity torque = ∂V/∂θ_k of the potential energy.
            let (_, vp) = m.energy(&mut data, &qp, &qd, &g).unwrap();
            let (_, vm) = m.energy(&mut data, &qm, &qd, &g).unwrap();
            let gk = m.gravity_torques(&mut data, &q, &g).unwrap()[k];
            e_g = e_g.max(((vp - vm) / (2.0 * h) - gk).abs() / (1.0 + gk.abs()));
        }
        // J̇ = d/dt J along θ̇: (J(q + hθ̇) − J(q − hθ̇)) / 2h.
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        jd_fd += (jac(&m, &mut data, &qp, false) - jac(&m, &mut data, &qm, false)) / (2.0 * h);
        e_j = e_j.max(rel(&js, &j_fd));
        e_jd = e_jd.max(rel(&jdot, &jd_fd));
        // ∂τ/∂θ̈ = M (RNEA is affine in θ̈).
        let env = Environment::gravity(g);
        let base = col(m.rnea(&mut data, &q, &qd, &vec![0.0; n], &env).unwrap());
        let mut m_rnea = DMatrix::zeros(n, n);
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let tk = col(m.rnea(&mut data, &q, &qd, &e, &env).unwrap());
            m_rnea.set_column(k, &(tk - &base).column(0));
        }
        e_m = e_m.max(rel(&m_rnea, &mass(&m, &mut data, &q)));
        // Power: θ̇ᵀ(τ − g(θ)) = d/dt ½θ̇ᵀMθ̇ along θ(t) = θ + tθ̇ + ½t²θ̈, θ̇(t) = θ̇ + tθ̈.
        let tau = col(m.rnea(&mut data, &q, &qd, &qdd, &env).unwrap());
        let grav = col(m.gravity_torques(&mut data, &q, &g).unwrap());
        let power = (col(&qd).transpose() * (tau - grav))[(0, 0)];
        let ke = |data: &mut Data, t: f64| {
            let qt: Vec<f64> = (0..n).map(|i| q[i] + t * qd[i] + 0.5 * t * t * qdd[i]).collect();
            let vt: Vec<f64> = (0..n).map(|i| qd[i] + t * qdd[i]).collect();
            m.energy(data, &qt, &vt, &g).unwrap().0
        };
        let dke = (ke(&mut data, 1e-5) - ke(&mut data, -1e-5)) / 2e-5;
        e_p = e_p.max((power - dke).abs() / (1.0 + power.abs()));
    }
    println!("tree FD: J {e_j:.1e}, J̇ {e_jd:.1e}, gravity {e_g:.1e}, power {e_p:.1e}, ∂τ/∂θ̈ vs M {e_m:.1e}");
    assert!(e_j < 1e-8 && e_jd < 1e-7 && e_g < 1e-7 && e_p < 1e-7, "{e_j} {e_jd} {e_g} {e_p}");
    assert!(e_m < 1e-12, "{e_m}");
}

#[test]
fn a_massless_mimic_branch_changes_nothing() {
    // A chain, and the same chain with a massless two-joint mimic branch hanging off link 2:
    // FK, Jacobians and dynamics of the tool are those of the chain alone.
    let mut rng = Rng(155);
    let chain = random_chain(&mut rng, 5, |i| i == 3);
    let mut joints: Vec<Joint> = chain.all_joints().to_vec();
    let mut links: Vec<Link> = chain.links().to_vec();
    let axis = rng.unit_vector();
    let (pt, v) = (Vector3::new(0.2, 0.1, 0.3), -axis.cross(&Vector3::new(0.2, 0.1, 0.3)));
    joints.insert(2, Joint::revolute("b0", Twist::new(axis.x, axis.y, axis.z, v.x, v.y, v.z)).with_mimic(1, 0.5, 0.2));
    links.insert(2, Link::massless("b0", Pose::from_translation(pt)));
    joints.insert(3, Joint::prismatic("b1", Twist::new(0.0, 0.0, 0.0, 0.0, 1.0, 0.0)).with_mimic(0, -2.0, 0.0));
    links.insert(3, Link::massless("b1", Pose::from_translation(pt)));
    // b0 hangs from link 2 (after chain joint 1), b1 from b0's link; chain joints 2..5 now sit
    // at indices 4..7, joint 2 on link 2 again.
    let parents = [0, 1, 2, 3, 2, 5, 6];
    let tree = Model::new_tree(&joints, &parents, &links, *chain.tool_home(), 7).unwrap();
    assert_eq!((tree.dof(), tree.joint_count()), (5, 7));
    let (mut dt, mut dc) = (Data::new(&tree), Data::new(&chain));
    let env = Environment { friction: 0.3, ..Environment::default() };
    let mut worst: f64 = 0.0;
    for _ in 0..3 {
        let (q, qd, qdd) = (rng.vec(5, -1.5, 1.5), rng.vec(5, -1.0, 1.0), rng.vec(5, -1.0, 1.0));
        worst = worst.max(rel(
            &pose_mat(&tree.fk_space(&mut dt, &q).unwrap()),
            &pose_mat(&chain.fk_space(&mut dc, &q).unwrap()),
        ));
        worst = worst.max(rel(&jac(&tree, &mut dt, &q, true), &jac(&chain, &mut dc, &q, true)));
        worst = worst.max(rel(&jac_dot(&tree, &mut dt, &q, &qd, false), &jac_dot(&chain, &mut dc, &q, &qd, false)));
        let a = col(tree.rnea(&mut dt, &q, &qd, &qdd, &env).unwrap());
        worst = worst.max(rel(&a, &col(chain.rnea(&mut dc, &q, &qd, &qdd, &env).unwrap())));
        worst = worst.max(rel(&mass(&tree, &mut dt, &q), &mass(&chain, &mut dc, &q)));
    }
    println!("massless mimic branch vs plain chain: {worst:.2e}");
    assert!(worst < 1e-13, "{worst}");
}

#[test]
fn friction_acts_on_each_degree_of_freedom() {
    let mut rng = Rng(156);
    let (m, _) = random_tree(&mut rng, &[0, 1, 2, 2], |_| false, &[(3, 2, -1.0, 0.0)], 3);
    let mut data = Data::new(&m);
    let (q, qd, qdd) = (rng.vec(3, -1.0, 1.0), rng.vec(3, -1.0, 1.0), rng.vec(3, -1.0, 1.0));
    let t0 = m.rnea(&mut data, &q, &qd, &qdd, &Environment::default()).unwrap().to_vec();
    let env = Environment { friction: 0.7, ..Environment::default() };
    let t1 = m.rnea(&mut data, &q, &qd, &qdd, &env).unwrap().to_vec();
    for k in 0..3 {
        assert!((t1[k] - t0[k] - 0.7 * qd[k]).abs() < 1e-12);
    }
}

#[test]
fn pinocchio_mimic_model_golden() {
    let doc: serde_json::Value =
        serde_json::from_str(include_str!("golden/mimic_arm.json")).expect("golden/mimic_arm.json parses");
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let vec_of = |v: &serde_json::Value| v.as_array().unwrap().iter().map(f).collect::<Vec<f64>>();
    let mat_of = |v: &serde_json::Value| {
        let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vec_of).collect();
        dm(rows.len(), rows[0].len(), |r, c| rows[r][c])
    };
    let spec = &doc["model"];
    let (mut joints, mut links, mut parents) = (Vec::new(), Vec::new(), Vec::new());
    for (i, j) in spec["joints"].as_array().unwrap().iter().enumerate() {
        let s = vec_of(&j["screw"]);
        let screw = Twist::new(s[0], s[1], s[2], s[3], s[4], s[5]);
        let name = j["name"].as_str().unwrap();
        let mut joint = match j["kind"].as_str().unwrap() {
            "revolute" => Joint::revolute(name, screw),
            _ => Joint::prismatic(name, screw),
        };
        if let Some(mm) = j["mimic"].as_array() {
            joint = joint.with_mimic(mm[0].as_u64().unwrap() as usize, f(&mm[1]), f(&mm[2]));
        }
        joints.push(joint);
        parents.push(j["parent"].as_u64().unwrap() as usize);
        let l = &spec["links"][i];
        let r = mat_of(&l["cg_rotation"]);
        let t = vec_of(&l["cg_translation"]);
        let inertia = mat_of(&l["inertia"]);
        let cg = Pose::new(Matrix3::from_fn(|a, b| r[(a, b)]), Vector3::new(t[0], t[1], t[2]));
        links.push(Link::new(name, f(&l["mass"]), cg, Matrix3::from_fn(|a, b| inertia[(a, b)])));
    }
    let tr = mat_of(&spec["tool"]["rotation"]);
    let tt = vec_of(&spec["tool"]["translation"]);
    let tool = Pose::new(Matrix3::from_fn(|a, b| tr[(a, b)]), Vector3::new(tt[0], tt[1], tt[2]));
    let tool_link = spec["tool"]["link"].as_u64().unwrap() as usize;
    let model = Model::new_tree(&joints, &parents, &links, tool, tool_link).unwrap();
    assert_eq!((model.dof(), model.joint_count()), (4, 6));
    assert_eq!(model.all_joints()[2].kind, JointKind::Revolute);
    let mut data = Data::new(&model);
    let env = Environment::default();
    let mut worst: [f64; 8] = [0.0; 8];
    for case in doc["cases"].as_array().unwrap() {
        let (q, v, a, tau) = (vec_of(&case["q"]), vec_of(&case["v"]), vec_of(&case["a"]), vec_of(&case["tau"]));
        let mut full = vec![0.0; 6];
        model.expand_positions(&q, &mut full).unwrap();
        worst[0] = worst[0].max(rel(&col(&full), &col(&vec_of(&case["q_full"]))));
        let t = model.fk_space(&mut data, &q).unwrap();
        worst[1] = worst[1].max(rel(&pose_mat(&t), &mat_of(&case["T"])));
        worst[2] = worst[2].max(rel(&jac(&model, &mut data, &q, false), &mat_of(&case["Js"])));
        worst[3] = worst[3].max(rel(&jac(&model, &mut data, &q, true), &mat_of(&case["Jb"])));
        worst[4] =
            worst[4].max(rel(&col(model.rnea(&mut data, &q, &v, &a, &env).unwrap()), &col(&vec_of(&case["rnea"]))));
        worst[5] = worst[5].max(rel(&mass(&model, &mut data, &q), &mat_of(&case["M"])));
        let qdd = col(model.forward_dynamics(&mut data, &q, &v, &tau, &env).unwrap());
        worst[6] = worst[6].max(rel(&qdd, &col(&vec_of(&case["aba"]))));
        worst[7] = worst[7].max(rel(&pose_mat(&model.fk_body(&q).unwrap()), &mat_of(&case["T"])));
    }
    println!("vs Pinocchio's mimic model (q_full, T, Js, Jb, rnea, M, fd, fk_body): {worst:?}");
    assert!(worst.iter().all(|&e| e < 1e-12), "{worst:?}");
}

#[test]
fn construction_errors_name_the_problem() {
    let p = Pose::IDENTITY;
    let rz = |name: &str| Joint::revolute(name, Twist::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0));
    let l = |name: &str| Link::new(name, 1.0, p, Matrix3::identity() * 0.01);
    let js = [rz("a"), rz("b"), rz("c")];
    let ls = [l("a"), l("b"), l("c")];
    assert_eq!(Model::new_tree(&js, &[0, 2, 1], &ls, p, 3).unwrap_err(), Error::BadParent { joint: 1, parent: 2 });
    assert!(matches!(Model::new_tree(&js, &[0, 1], &ls, p, 3), Err(Error::SizeMismatch { what: "parents", .. })));
    assert_eq!(Model::new_tree(&js, &[0, 1, 2], &ls, p, 4).unwrap_err(), Error::NoSuchLink { link: 4 });
    let bad = |j: usize, m: Joint| {
        let mut js = js;
        js[j] = m;
        Model::new(&js, &ls, p).unwrap_err()
    };
    assert!(matches!(bad(2, rz("c").with_mimic(3, 1.0, 0.0)), Error::BadMimic { joint: 2, master: 3, .. }));
    assert!(matches!(bad(2, rz("c").with_mimic(2, 1.0, 0.0)), Error::BadMimic { joint: 2, master: 2, .. }));
    assert!(matches!(bad(1, rz("b").with_mimic(0, f64::NAN, 0.0)), Error::BadMimic { joint: 1, .. }));
    let mut chain = js;
    chain[1] = rz("b").with_mimic(0, 1.0, 0.0);
    chain[2] = rz("c").with_mimic(1, 1.0, 0.0);
    let e = Model::new(&chain, &ls, p).unwrap_err();
    assert!(matches!(e, Error::BadMimic { joint: 2, master: 1, .. }));
    assert!(e.to_string().contains("itself a mimic"), "{e}");
    // Capacity: joints beyond MAX_JOINTS; more than MAX_DOF independent joints among them.
    let many_j = vec![rz("x"); MAX_JOINTS + 1];
    let many_l = vec![l("x"); MAX_JOINTS + 1];
    assert_eq!(
        Model::new(&many_j, &many_l, p).unwrap_err(),
        Error::TooManyJoints { joints: MAX_JOINTS + 1, max: MAX_JOINTS }
    );
    let mut mixed = vec![rz("x"); MAX_JOINTS];
    for (i, j) in mixed.iter_mut().enumerate().skip(MAX_DOF) {
        *j = j.with_mimic(i % MAX_DOF, 1.0, 0.0);
    }
    let m = Model::new(&mixed, &many_l[..MAX_JOINTS], p).unwrap();
    assert_eq!((m.dof(), m.joint_count()), (MAX_DOF, MAX_JOINTS));
    mixed[MAX_DOF] = rz("x");
    assert_eq!(
        Model::new(&mixed, &many_l[..MAX_JOINTS], p).unwrap_err(),
        Error::DofOutOfRange { dof: MAX_DOF + 1, max: MAX_DOF }
    );
    // expand_positions checks both sizes.
    let m = Model::new(&chain[..2], &ls[..2], p).unwrap();
    assert!(matches!(m.expand_positions(&[0.0, 0.0], &mut [0.0; 2]), Err(Error::SizeMismatch { .. })));
    assert!(matches!(m.expand_positions(&[0.0], &mut [0.0; 3]), Err(Error::SizeMismatch { .. })));
    assert!(matches!(m.expand_positions(&[f64::NAN], &mut [0.0; 2]), Err(Error::NonFinite { .. })));
    let mut out = [0.0; 2];
    m.expand_positions(&[0.25], &mut out).unwrap();
    assert_eq!(out, [0.25, 0.25]);
}

#[cfg(feature = "serde")]
#[test]
fn a_tree_model_round_trips_through_json() {
    let mut rng = Rng(157);
    let (m, _) = random_tree(&mut rng, &[0, 1, 2, 2, 1], |i| i == 3, &[(3, 2, -1.0, 0.05), (4, 0, 0.5, 0.0)], 3);
    let json = serde_json::to_string(&m).unwrap();
    assert!(json.contains("\"parents\"") && json.contains("\"tool_link\"") && json.contains("\"mimic\""));
    let back: Model = serde_json::from_str(&json).unwrap();
    assert_eq!(back.parents(), m.parents());
    assert_eq!(back.tool_link(), m.tool_link());
    for (a, b) in back.all_joints().iter().zip(m.all_joints()) {
        // Construction re-normalises the axes, which may move a last bit.
        assert!((a.screw - b.screw).abs().max() < 1e-15);
        assert_eq!((a.name, a.kind, a.limits, a.mimic), (b.name, b.kind, b.limits, b.mimic));
    }
    let (mut d1, mut d2) = (Data::new(&m), Data::new(&back));
    let q = rng.vec(m.dof(), -1.0, 1.0);
    let (t1, t2) = (m.fk_space(&mut d1, &q).unwrap(), back.fk_space(&mut d2, &q).unwrap());
    assert!((t1.to_homogeneous() - t2.to_homogeneous()).abs().max() < 1e-14);
    // A chain without mimic joints writes neither key (older readers keep working).
    let chain = random_chain(&mut rng, 3, |_| false);
    let cj = serde_json::to_string(&chain).unwrap();
    assert!(!cj.contains("parents") && !cj.contains("tool_link") && !cj.contains("mimic"));
}
