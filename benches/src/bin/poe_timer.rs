//! poe's side of `benches/compare_pinocchio.sh`. Not a criterion bench: a plain timer whose loop
//! is the same as the C++ one (`benches/cpp/pin_timer.cpp`), so the two are comparable.
//!
//! ```text
//! poe_timer dump  DIR        write DIR/inputs.txt (seeded Sawyer inputs: check + timing sets)
//!                            and DIR/poe_model.txt (the Sawyer as a Pinocchio joint tree, built
//!                            from poe's numbers: the fallback when there is no URDF)
//! poe_timer check DIR        write DIR/poe_values.txt: FK, Jacobians, RNEA, M, FD at the
//!                            check inputs, twists in (ω, v) order
//! poe_timer time  DIR MS     print `<op> <ns per call>` for each op, ~MS ms of timing per op
//! poe_timer count DIR OP N   N calls of OP, inputs cycled (for callgrind's instruction counts:
//!                            benches/count_instructions.sh)
//! poe_timer profile MS       print `profile <part> <ns per call>`: FK taken apart (benches/
//!                            README.md, "Where the cycles go"), on the built-in Sawyer
//! ```
//!
//! The model is the built-in Sawyer, or with `POE_TIMER_URDF` (and `POE_TIMER_TIP`, optionally
//! `POE_TIMER_BASE`) set, that URDF's chain from the base (default: its root) to the tip, every
//! other joint locked at 0 (`benches/compare_pinocchio.sh` with `POE_MODEL=urdf`).
//!
//! Timing: per op, the batch size is doubled until one batch takes ≥ MS/`BATCHES` ms, then
//! `BATCHES` batches are timed and the median ns per call is printed. Each call takes the next
//! of the `N_TIME` timing inputs, cyclically, as the C++ timer does.

use poe_benches::{N_INPUTS, SEED, State, sawyer, states};
use poe_core::{Data, Environment, JointKind, Model, Pose};
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Inputs whose results are compared with Pinocchio before timing.
const N_CHECK: usize = 8;
/// Inputs cycled through while timing.
const N_TIME: usize = N_INPUTS;
const BATCHES: usize = 21;
const OPS: [&str; 6] = ["fk", "jacobian", "rnea", "crba", "aba", "jacobian_body"];

fn fmt(out: &mut String, xs: impl IntoIterator<Item = f64>) {
    for x in xs {
        write!(out, " {x:.17e}").unwrap();
    }
}

fn pose_numbers(t: &Pose) -> Vec<f64> {
    let r = &t.rotation;
    let mut v: Vec<f64> = (0..3).flat_map(|i| (0..3).map(move |j| r[(i, j)])).collect();
    v.extend(t.translation.iter());
    v
}

fn all_inputs(model: &Model) -> (Vec<State>, Vec<State>) {
    let mut check = vec![];
    // q = 0 plus seeded states.
    let mut zero = states(model, 1, 0)[0];
    zero.q = [0.0; poe_core::MAX_DOF];
    check.push(zero);
    check.extend(states(model, N_CHECK - 1, SEED ^ 0xC4EC));
    (check, states(model, N_TIME, SEED))
}

/// The model timed: the built-in Sawyer, or the URDF chain named by the environment.
fn model() -> Model {
    let Ok(urdf) = std::env::var("POE_TIMER_URDF") else {
        let model = sawyer().model;
        eprintln!("poe_timer: built-in Sawyer, dof {}", model.dof());
        return model;
    };
    let tip = std::env::var("POE_TIMER_TIP").expect("POE_TIMER_TIP (the tip link) with POE_TIMER_URDF");
    let base = std::env::var("POE_TIMER_BASE").ok().filter(|b| !b.is_empty());
    let robot = poe_io::robot::load_urdf_file(Path::new(&urdf), base.as_deref(), Some(&tip))
        .unwrap_or_else(|e| panic!("{urdf}: {e}"));
    eprintln!("poe_timer: {urdf}, dof {}", robot.model.dof());
    robot.model
}

fn dump(dir: &Path) {
    let model = model();
    let n = model.dof();
    let (check, time) = all_inputs(&model);
    let mut s = format!("inputs {n} {} {}\n", check.len(), time.len());
    for st in check.iter().chain(&time) {
        let mut line = String::new();
        fmt(&mut line, st.q().iter().copied());
        fmt(&mut line, st.qd().iter().copied());
        fmt(&mut line, st.qdd().iter().copied());
        fmt(&mut line, st.tau().iter().copied());
        s.push_str(line.trim_start());
        s.push('\n');
    }
    std::fs::write(dir.join("inputs.txt"), s).unwrap();
    std::fs::write(dir.join("poe_model.txt"), pinocchio_tree(&model)).unwrap();
}

/// The model as a Pinocchio joint tree from poe's own numbers: joint i's frame has identity
/// rotation and its origin at the point of the axis closest to {s}'s origin (for a prismatic
/// joint, the previous joint's origin); the body inertia is the link's, about its CG, in those
/// axes; a frame "tool" on the last joint at M.
fn pinocchio_tree(model: &Model) -> String {
    let mut out = String::from("pinmodel 1\n");
    let mut prev = nalgebra::Vector3::zeros();
    let mut last = Pose::IDENTITY;
    for (i, (j, l)) in model.joints().iter().zip(model.links()).enumerate() {
        let (w, v) = (j.screw.fixed_rows::<3>(0), j.screw.fixed_rows::<3>(3));
        let (kind, axis, origin) = match j.kind {
            JointKind::Revolute => ('R', w.into_owned(), w.cross(&v)),
            JointKind::Prismatic => ('P', v.into_owned(), prev),
        };
        let ty = match (axis.x, axis.y, axis.z) {
            (1.0, 0.0, 0.0) => format!("{kind}X"),
            (0.0, 1.0, 0.0) => format!("{kind}Y"),
            (0.0, 0.0, 1.0) => format!("{kind}Z"),
            _ => format!("{kind}U"),
        };
        let world = Pose::from_translation(origin);
        let placement = last.inv_mul(&world);
        let lever = l.cg_home.translation - origin;
        let r = &l.cg_home.rotation;
        let i_c = r * l.inertia * r.transpose();
        let mut line = format!("joint {ty}");
        fmt(&mut line, axis.iter().copied());
        write!(line, " {i}").unwrap();
        fmt(&mut line, pose_numbers(&placement));
        fmt(&mut line, [l.mass]);
        fmt(&mut line, lever.iter().copied());
        fmt(&mut line, (0..3).flat_map(|a| (0..3).map(move |b| i_c[(a, b)])));
        out.push_str(&line);
        out.push('\n');
        prev = origin;
        last = world;
    }
    let tool = last.inv_mul(model.tool_home());
    let mut line = format!("frame tool {}", model.dof());
    fmt(&mut line, pose_numbers(&tool));
    out.push_str(&line);
    out.push('\n');
    out
}

fn check(dir: &Path) {
    let model = model();
    let n = model.dof();
    let env = Environment::default();
    let mut d = Data::new(&model);
    let (check, _) = all_inputs(&model);
    let mut out = format!("values {n} {}\n", check.len());
    for s in &check {
        let mut line = String::new();
        let t = model.fk_space(&mut d, s.q()).unwrap();
        fmt(&mut line, pose_numbers(&t));
        for body in [false, true] {
            let j = if body {
                model.jacobian_body(&mut d, s.q()).unwrap()
            } else {
                model.jacobian_space(&mut d, s.q()).unwrap()
            };
            fmt(&mut line, (0..6).flat_map(|r| (0..n).map(move |c| j[(r, c)])));
        }
        let tau = model.rnea(&mut d, s.q(), s.qd(), s.qdd(), &env).unwrap();
        fmt(&mut line, tau.iter().copied());
        let m = model.mass_matrix(&mut d, s.q()).unwrap();
        fmt(&mut line, (0..n).flat_map(|r| (0..n).map(move |c| m[(r, c)])));
        let qdd = model.forward_dynamics(&mut d, s.q(), s.qd(), s.tau(), &env).unwrap();
        fmt(&mut line, qdd.iter().copied());
        out.push_str(line.trim_start());
        out.push('\n');
    }
    std::fs::write(dir.join("poe_values.txt"), out).unwrap();
}

// The timed calls, kept out of line as Pinocchio's benchmark does (PINOCCHIO_DONT_INLINE).
#[inline(never)]
fn call_fk(m: &Model, d: &mut Data, s: &State) {
    black_box(m.fk_space(d, s.q()).unwrap());
}
#[inline(never)]
fn call_jacobian(m: &Model, d: &mut Data, s: &State) {
    black_box(m.jacobian_space(d, s.q()).unwrap());
}
#[inline(never)]
fn call_jacobian_body(m: &Model, d: &mut Data, s: &State) {
    black_box(m.jacobian_body(d, s.q()).unwrap());
}
#[inline(never)]
fn call_rnea(m: &Model, d: &mut Data, s: &State, env: &Environment) {
    black_box(m.rnea(d, s.q(), s.qd(), s.qdd(), env).unwrap());
}
#[inline(never)]
fn call_crba(m: &Model, d: &mut Data, s: &State) {
    black_box(m.mass_matrix(d, s.q()).unwrap());
}
#[inline(never)]
fn call_aba(m: &Model, d: &mut Data, s: &State, env: &Environment) {
    black_box(m.forward_dynamics(d, s.q(), s.qd(), s.tau(), env).unwrap());
}

/// Median ns per call of `f` over `BATCHES` batches, ~`target_ms` in all.
fn measure(target_ms: f64, xs: &[State], mut f: impl FnMut(&State)) -> f64 {
    let mut k = 0usize;
    let mut batch = |count: usize| {
        let start = Instant::now();
        for _ in 0..count {
            f(&xs[k]);
            k += 1;
            if k == xs.len() {
                k = 0;
            }
        }
        start.elapsed().as_secs_f64()
    };
    let per_batch = target_ms * 1e-3 / BATCHES as f64;
    let mut count = 16;
    while batch(count) < per_batch && count < (1 << 30) {
        count *= 2;
    }
    let mut ns: Vec<f64> = (0..BATCHES).map(|_| batch(count) * 1e9 / count as f64).collect();
    ns.sort_by(f64::total_cmp);
    ns[BATCHES / 2]
}

fn time(target_ms: f64) {
    let model = model();
    let env = Environment::default();
    let mut d = Data::new(&model);
    let (_, xs) = all_inputs(&model);
    let m = &model;
    for op in OPS {
        let ns = match op {
            "fk" => measure(target_ms, &xs, |s| call_fk(m, &mut d, s)),
            "jacobian" => measure(target_ms, &xs, |s| call_jacobian(m, &mut d, s)),
            "jacobian_body" => measure(target_ms, &xs, |s| call_jacobian_body(m, &mut d, s)),
            "rnea" => measure(target_ms, &xs, |s| call_rnea(m, &mut d, s, &env)),
            "crba" => measure(target_ms, &xs, |s| call_crba(m, &mut d, s)),
            "aba" => measure(target_ms, &xs, |s| call_aba(m, &mut d, s, &env)),
            _ => unreachable!(),
        };
        println!("{op} {ns:.2}");
    }
}

/// One timed part of [`profile`].
type Part<'a> = dyn FnMut(&State) + 'a;

/// FK taken apart: the trig alone (std's two calls per joint, poe's one branch-free pass), the
/// chain of pose products alone (fixed sin/cos), the input check, and the whole call.
fn profile(target_ms: f64) {
    let model = sawyer().model;
    let n = model.dof();
    let mut d = Data::new(&model);
    let (_, xs) = all_inputs(&model);
    let m = &model;
    let parts: [(&str, &mut Part<'_>); 6] = [
        ("sincos_std", &mut |s: &State| {
            let mut acc = 0.0;
            for &x in s.q() {
                acc += black_box(x).sin() + black_box(x).cos();
            }
            black_box(acc);
        }),
        ("sincos_poe", &mut |s: &State| {
            let mut acc = 0.0;
            for &x in s.q() {
                let (a, b) = poe_core::lanes::sincos::sin_cos(black_box(x));
                acc += a + b;
            }
            black_box(acc);
        }),
        ("sincos_poe_slice", &mut |s: &State| {
            let (mut a, mut b) = ([0.0; poe_core::MAX_DOF], [0.0; poe_core::MAX_DOF]);
            poe_core::lanes::sincos::sin_cos_slice(black_box(s.q()), &mut a[..n], &mut b[..n]);
            black_box((a, b));
        }),
        ("pose_chain", &mut |s: &State| {
            // n dependent pose products T ← T·X_i with X_i the joint's home transform turned by
            // a constant: the product chain FK runs, without any trig.
            let mut t = Pose::IDENTITY;
            let x = black_box(Pose::new(
                nalgebra::Matrix3::new(0.6, -0.8, 0.0, 0.8, 0.6, 0.0, 0.0, 0.0, 1.0),
                nalgebra::Vector3::new(s.q()[0], 0.1, 0.2),
            ));
            for _ in 0..n {
                t = t.mul(&x);
            }
            black_box(t);
        }),
        ("input_check", &mut |s: &State| {
            black_box(poe_core::first_non_finite(black_box(s.q())));
        }),
        ("fk", &mut |s: &State| call_fk(m, &mut d, s)),
    ];
    for (name, f) in parts {
        let ns = measure(target_ms, &xs, f);
        println!("profile {name} {ns:.2}");
    }
}

/// One batch call over all the timing inputs (`count` mode: instructions per batch of 256).
#[inline(never)]
fn call_batch(m: &Model, op: &str, xs: &[State], env: &Environment) {
    let n = m.dof();
    let flat = |f: fn(&State) -> &[f64]| xs.iter().flat_map(|s| f(s).iter().copied()).collect::<Vec<f64>>();
    let (q, qd, qdd) = (flat(State::q), flat(State::qd), flat(State::qdd));
    let mut out = vec![0.0; xs.len() * 6 * n.max(6)];
    let mut poses = vec![Pose::IDENTITY; xs.len()];
    match op {
        "fk_batch" => m.fk_batch(&q, &mut poses).unwrap(),
        "jacobian_batch" => m.jacobian_batch(&q, &mut out[..xs.len() * 6 * n]).unwrap(),
        "rnea_batch" => m.rnea_batch(&q, &qd, &qdd, env, &mut out[..xs.len() * n]).unwrap(),
        _ => m.mass_matrix_batch(&q, &mut out[..xs.len() * n * n]).unwrap(),
    }
    black_box((out, poses));
}

#[inline(never)]
fn call_sincos_std(s: &State) {
    for &x in s.q() {
        black_box((x.sin(), x.cos()));
    }
}
#[inline(never)]
fn call_sincos_poe(s: &State) {
    for &x in s.q() {
        black_box(poe_core::lanes::sincos::sin_cos(x));
    }
}

/// N calls of one op, for `valgrind --tool=callgrind --toggle-collect='*call_OP*'`.
fn count(op: &str, n: usize) {
    let model = model();
    let env = Environment::default();
    let mut d = Data::new(&model);
    let (_, xs) = all_inputs(&model);
    let m = &model;
    for i in 0..n {
        let s = &xs[i % xs.len()];
        match op {
            "fk" => call_fk(m, &mut d, s),
            "jacobian" => call_jacobian(m, &mut d, s),
            "jacobian_body" => call_jacobian_body(m, &mut d, s),
            "rnea" => call_rnea(m, &mut d, s, &env),
            "crba" => call_crba(m, &mut d, s),
            "aba" => call_aba(m, &mut d, s, &env),
            "fk_batch" | "rnea_batch" | "jacobian_batch" | "crba_batch" => call_batch(m, op, &xs, &env),
            "sincos_std" => call_sincos_std(s),
            "sincos_poe" => call_sincos_poe(s),
            _ => panic!("unknown op {op}"),
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("count") {
        let n = args.get(4).and_then(|s| s.parse().ok()).expect("poe_timer count DIR OP N");
        return count(&args[3], n);
    }
    if args.get(1).map(String::as_str) == Some("profile") {
        return profile(args.get(2).and_then(|s| s.parse().ok()).unwrap_or(300.0));
    }
    let usage = "usage: poe_timer dump DIR | check DIR | time DIR MS";
    let dir = PathBuf::from(args.get(2).expect(usage));
    match args.get(1).map(String::as_str) {
        Some("dump") => dump(&dir),
        Some("check") => check(&dir),
        Some("time") => time(args.get(3).and_then(|s| s.parse().ok()).expect(usage)),
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    }
}
