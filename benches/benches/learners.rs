//! Learners family (issue #8): DQN-IK (ch. 6), the DQN training step and forward pass of its
//! 7→128→256→2187 network (Fig. 6.1), the pieces a training step is made of, and the CSA fits
//! of ch. 4.
//!
//! Bench ids:
//! - `dqn_ik/practical_30wp`: `poe_ik::planners::dqn_ik::plan` with `DqnIkOptions::default()` (seed 0) on
//!   the Bézier demo path (`assets/paths/bezier_demo.toml`) resampled to 30 waypoints
//!   (t_k = 10 s · k/29), from the path's start joints;
//! - `dqn_ik_parts/lookahead_2187`: what one look-ahead exploration costs there: FK (Eq. 6.1) and
//!   the Eq. 6.8 fitness ‖log(T(θ)⁻¹T_d)‖ for all 3⁷ actions of δθ = 0.01 rad around a posture;
//! - `dqn_train/{7,13}-128-256-2187_b64`: one `DqnAgent::train()` (minibatch 64, Table 6.1
//!   defaults: Adam, per-tensor clipping at 1, τ = 1e-3) with a replay buffer of 10 000 seeded
//!   random transitions; 7 inputs is the faithful θ-only state, 13 the practical θ + pose error;
//! - `dqn_train_parts/…`: the parts of that step on the same network — `target_forward_b64`
//!   (`Mlp::forward` of 64 next states, for max Q(s′)), `online_sparse_b64` (hidden layers
//!   forward, the 64 taken outputs and `backward_sparse`), `clip_gradient`, `adam_step`
//!   (`OptimizerState::step` over all 596 k parameters) and `soft_update` (θ′ ← τθ + (1 − τ)θ′,
//!   the loop `train()` runs);
//! - `mlp_forward/single_7-128-256-2187`: `Mlp::predict` of one state (the greedy action's cost);
//! - `csa/{pso,q_learning,dqn,reference}`: the CSA fits of ch. 4 (`fit_pso`, `fit_q_learning`,
//!   `fit_dqn` with the thesis's defaults, seed 0, and `reference_optimum`) on the demo path's
//!   Bézier curve from the tool pose at its start joints, n = 100 samples;
//! - `csa_parts/fitness_e`: one evaluation of E (Eq. 4.12) there.
//!
//! Whole plans and fits are slow (0.1–1 s), so `dqn_ik` and `csa` take 10 flat samples (one call
//! each) in 8–10 s per bench. Run: `cargo bench -p poe-benches --bench learners` (≈ 1.5 min).

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use poe_benches::{Rng, sawyer};
use poe_core::se3::log6;
use poe_core::{Data, Model};
use poe_ik::learn::mlp::{OptimizerState, clip_gradient};
use poe_ik::learn::{DqnAgent, DqnConfig, Mlp};
use poe_ik::path::cartesian::PathLaw;
use poe_ik::path::cartesian::TaskSample;
use poe_ik::planners::csa::CsaProblem;
use poe_ik::planners::csa::DqnOptions;
use poe_ik::planners::csa::PsoOptions;
use poe_ik::planners::csa::QLearningOptions;
use poe_ik::planners::csa::ReferenceOptions;
use poe_ik::planners::csa::fit_dqn;
use poe_ik::planners::csa::fit_pso;
use poe_ik::planners::csa::fit_q_learning;
use poe_ik::planners::csa::reference_optimum;
use poe_ik::planners::dqn_ik;
use poe_ik::planners::dqn_ik::DqnIkOptions;
use poe_ik::rng::SplitMix64;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

/// Seed of the random transitions and network weights.
const LEARN_SEED: u64 = 0x1EA2_2E25;
/// Actions of the Sawyer's DQN-IK (3⁷).
const ACTIONS: usize = 2187;
const BATCH: usize = 64;

/// The Bézier demo path with `waypoints` samples over its 10 s (waypoint 0 = the start posture),
/// and its start joints.
fn demo_path(model: &Model, waypoints: usize) -> (Vec<TaskSample>, Vec<f64>) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/paths/bezier_demo.toml");
    let task = poe_io::task::read(&path, model).expect("bezier_demo.toml");
    let times: Vec<f64> =
        (0..waypoints).map(|k| task.trajectory.duration * k as f64 / (waypoints - 1) as f64).collect();
    (task.trajectory.sample_times(&times), task.start_joints)
}

/// A DQN agent for `state_dim` inputs and 2187 actions with `capacity` seeded random transitions
/// (states uniform in ±1, rewards in ±15 ≈ ±mπ/2, 1 % terminal).
fn filled_agent(state_dim: usize, capacity: usize) -> DqnAgent {
    let cfg = DqnConfig { replay_capacity: capacity, ..DqnConfig::default() };
    let mut agent = DqnAgent::new(state_dim, ACTIONS, cfg, LEARN_SEED).expect("agent");
    let mut rng = Rng::new(LEARN_SEED ^ state_dim as u64);
    let mut s = vec![0.0; state_dim];
    let mut s2 = vec![0.0; state_dim];
    for _ in 0..capacity {
        s.iter_mut().for_each(|x| *x = rng.uniform(-1.0, 1.0));
        s2.iter_mut().for_each(|x| *x = rng.uniform(-1.0, 1.0));
        let a = (rng.next_u64() % ACTIONS as u64) as usize;
        agent.remember(&s, a, rng.uniform(-15.0, 15.0), &s2, rng.unit() < 0.01);
    }
    agent
}

fn bench_dqn_ik(c: &mut Criterion) {
    let robot = sawyer();
    let model = &robot.model;
    let mut g = c.benchmark_group("dqn_ik");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10));
    let (samples, start) = demo_path(model, 30);
    let opts = DqnIkOptions::default();
    g.bench_function("practical_30wp", |b| {
        b.iter(|| {
            let p = dqn_ik::plan(model, black_box(&samples), &start, &opts, None).expect("practical DQN-IK");
            assert!(p.report.max_position_error_m <= 0.005);
            p
        })
    });
    g.finish();

    // One look-ahead: all 3⁷ neighbours of the path's start posture against waypoint 30 of the
    // 101-waypoint path, as `dqn_ik::plan` evaluates them (joint limits clamped).
    let mut g = c.benchmark_group("dqn_ik_parts");
    let (far, _) = demo_path(model, 101);
    let desired = far[30].pose;
    let limits: Vec<(f64, f64)> = model.joints().iter().map(|j| (j.limits.lower, j.limits.upper)).collect();
    let mut data = Data::new(model);
    let mut q_try = vec![0.0; 7];
    let delta = 0.01;
    g.bench_function("lookahead_2187", |b| {
        b.iter(|| {
            let mut best = (f64::INFINITY, 0);
            for a in 0..ACTIONS {
                let mut code = a;
                for i in 0..7 {
                    let d = (code % 3) as f64 - 1.0;
                    code /= 3;
                    q_try[i] = (start[i] + d * delta).clamp(limits[i].0, limits[i].1);
                }
                let t = model.fk_space(&mut data, black_box(&q_try)).expect("fk");
                let f = log6(&t.inv_mul(&desired)).norm();
                if f < best.0 {
                    best = (f, a);
                }
            }
            best
        })
    });
    g.finish();
}

fn bench_dqn_train(c: &mut Criterion) {
    let mut g = c.benchmark_group("dqn_train");
    for dim in [7usize, 13] {
        let mut agent = filled_agent(dim, 10_000);
        g.bench_function(format!("{dim}-128-256-2187_b64"), |b| b.iter(|| agent.train().expect("replay is full")));
    }
    g.finish();

    // The parts of one step on the 7→128→256→2187 network.
    let mut g = c.benchmark_group("dqn_train_parts");
    g.measurement_time(Duration::from_secs(3));
    let mut rng = SplitMix64::new(LEARN_SEED);
    let online = Mlp::new(&[7, 128, 256, ACTIONS], &mut rng).expect("network");
    let mut target = online.clone();
    let mut ws = online.workspace(BATCH);
    ws.input_mut().iter_mut().for_each(|x| *x = rng.sym(1.0));
    g.bench_function("target_forward_b64", |b| {
        b.iter(|| {
            online.forward(black_box(&mut ws));
            ws.output()[0]
        })
    });
    let mut grad = vec![0.0; online.n_params()];
    let picks: Vec<(usize, f64)> = (0..BATCH).map(|_| (rng.below(ACTIONS), rng.sym(0.1))).collect();
    g.bench_function("online_sparse_b64", |b| {
        b.iter(|| {
            online.forward_hidden(black_box(&mut ws));
            let y: f64 = picks.iter().enumerate().map(|(row, &(a, _))| online.output_at(&ws, row, a)).sum();
            online.backward_sparse(&mut ws, &picks, &mut grad);
            y
        })
    });
    g.bench_function("clip_gradient", |b| {
        b.iter(|| clip_gradient(&online, black_box(&mut grad), 1.0, poe_ik::learn::Clip::PerTensor))
    });
    let mut params = online.params().to_vec();
    let mut opt = OptimizerState::new(poe_ik::learn::Optimizer::ADAM, params.len());
    g.bench_function("adam_step", |b| b.iter(|| opt.step(black_box(&mut params), &grad, 1e-3)));
    let tau = 1e-3;
    g.bench_function("soft_update", |b| {
        b.iter(|| {
            for (t, &o) in target.params_mut().iter_mut().zip(black_box(online.params())) {
                *t = tau * o + (1.0 - tau) * *t;
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("mlp_forward");
    let mut ws1 = online.workspace(1);
    let x: Vec<f64> = (0..7).map(|_| rng.sym(1.0)).collect();
    let mut out = vec![0.0; ACTIONS];
    g.bench_function("single_7-128-256-2187", |b| {
        b.iter(|| {
            online.predict(black_box(&x), &mut ws1, &mut out);
            out[0]
        })
    });
    g.finish();
}

fn bench_csa(c: &mut Criterion) {
    let robot = sawyer();
    let model = &robot.model;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../assets/paths/bezier_demo.toml");
    let task = poe_io::task::read(&path, model).expect("bezier_demo.toml");
    let PathLaw::Bezier(bezier) = task.trajectory.path.clone() else { panic!("the demo path is a Bézier curve") };
    let t_start = model.fk_space(&mut Data::new(model), &task.start_joints).expect("fk");
    let problem = CsaProblem::new(t_start, bezier).expect("CSA problem");
    let mut g = c.benchmark_group("csa");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(8));
    let (pso, q, dqn, refo) =
        (PsoOptions::default(), QLearningOptions::default(), DqnOptions::default(), ReferenceOptions::default());
    g.bench_function("pso", |b| b.iter(|| fit_pso(black_box(&problem), &pso, 0).expect("PSO")));
    g.bench_function("q_learning", |b| b.iter(|| fit_q_learning(black_box(&problem), &q, 0).expect("Q-learning")));
    g.bench_function("dqn", |b| b.iter(|| fit_dqn(black_box(&problem), &dqn, 0).expect("DQN")));
    g.bench_function("reference", |b| b.iter(|| reference_optimum(black_box(&problem), &refo).expect("reference")));
    g.finish();
    let mut g = c.benchmark_group("csa_parts");
    let angles = [0.3, -0.2, 0.1];
    g.bench_function("fitness_e", |b| b.iter(|| problem.fitness(black_box(&angles))));
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(poe_benches::WARM_UP)
        .measurement_time(poe_benches::MEASUREMENT);
    targets = bench_dqn_ik, bench_dqn_train, bench_csa
}
criterion_main!(benches);
