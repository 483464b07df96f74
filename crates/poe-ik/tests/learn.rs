//! The learners against independent checks: central finite differences for the MLP gradients,
//! the ring buffer's bounds, Q-learning on a chain MDP whose optimal Q-values are known in closed
//! form, DQN learning that chain's optimal policy, seeded determinism and configuration errors.

use poe_ik::learn::mlp::{Clip, Mlp, Optimizer, OptimizerState, clip_gradient};
use poe_ik::learn::{
    DiscreteState, DqnAgent, DqnConfig, Epsilon, LearnError, Loss, ReplayBuffer, RlEnvironment, Step, TabularQ,
    TabularStep, dqn_episode, q_learning_episode,
};
use poe_ik::rng::SplitMix64;

/// L = Σ_rows Σ_j c_j y_j² / 2 for fixed weights c, so ∂L/∂y = c ⊙ y.
fn loss_and_grad(net: &Mlp, x: &[f64], batch: usize, c: &[f64]) -> (f64, Vec<f64>) {
    let mut ws = net.workspace(batch);
    ws.input_mut().copy_from_slice(x);
    net.forward(&mut ws);
    let y = ws.output().to_vec();
    let no = net.output_dim();
    let mut l = 0.0;
    let og = ws.output_grad_mut();
    for (i, &v) in y.iter().enumerate() {
        l += 0.5 * c[i % no] * v * v;
        og[i] = c[i % no] * v;
    }
    let mut g = vec![0.0; net.n_params()];
    net.backward(&mut ws, &mut g);
    (l, g)
}

#[test]
fn mlp_gradient_matches_central_differences() {
    let mut rng = SplitMix64::new(7);
    for sizes in [&[3usize, 24, 48, 27][..], &[7, 13, 5], &[2, 3]] {
        let mut net = Mlp::new(sizes, &mut rng).unwrap();
        // Nonzero biases so that the bias gradients are exercised off the ReLU kinks' symmetric point.
        for p in net.params_mut().iter_mut() {
            *p += 0.05 * rng.sym(1.0);
        }
        let batch = 5;
        let x: Vec<f64> = (0..batch * sizes[0]).map(|_| rng.sym(2.0)).collect();
        let c: Vec<f64> = (0..net.output_dim()).map(|_| rng.uniform(0.5, 1.5)).collect();
        let (_, g) = loss_and_grad(&net, &x, batch, &c);
        let h = 1e-6;
        let mut worst = 0.0f64;
        // Every parameter of the small nets, a strided subset of the big one.
        let stride = if net.n_params() > 500 { 37 } else { 1 };
        for i in (0..net.n_params()).step_by(stride) {
            let p0 = net.params()[i];
            net.params_mut()[i] = p0 + h;
            let (lp, _) = loss_and_grad(&net, &x, batch, &c);
            net.params_mut()[i] = p0 - h;
            let (lm, _) = loss_and_grad(&net, &x, batch, &c);
            net.params_mut()[i] = p0;
            let fd = (lp - lm) / (2.0 * h);
            worst = worst.max((fd - g[i]).abs() / (1.0 + fd.abs()));
        }
        assert!(worst < 1e-6, "{sizes:?}: worst relative gradient error {worst:e}");
    }
}

#[test]
fn mlp_forward_is_the_textbook_formula() {
    // A 2→2→1 network set by hand: y = w2·relu(W1 x + b1) + b2.
    let mut rng = SplitMix64::new(1);
    let mut net = Mlp::new(&[2, 2, 1], &mut rng).unwrap();
    // Layout: W1 (row-major 2×2), b1, W2 (1×2), b2.
    net.params_mut().copy_from_slice(&[1.0, -2.0, 0.5, 0.25, 0.1, -3.0, 2.0, -1.0, 0.3]);
    let mut ws = net.workspace(2);
    ws.input_mut().copy_from_slice(&[1.0, 2.0, -1.0, 4.0]);
    net.forward(&mut ws);
    let f = |x0: f64, x1: f64| {
        let h0 = (1.0 * x0 - 2.0 * x1 + 0.1).max(0.0);
        let h1 = (0.5 * x0 + 0.25 * x1 - 3.0).max(0.0);
        2.0 * h0 - 1.0 * h1 + 0.3
    };
    assert_eq!(ws.output(), &[f(1.0, 2.0), f(-1.0, 4.0)]);
    assert_eq!(net.n_params(), 9);
}

#[test]
fn he_initialisation_has_the_right_spread() {
    let mut rng = SplitMix64::new(3);
    let net = Mlp::new(&[256, 2187], &mut rng).unwrap();
    let w = &net.params()[..256 * 2187];
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    let var = w.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / w.len() as f64;
    assert!(mean.abs() < 2e-3, "mean {mean}");
    assert!((var / (2.0 / 256.0) - 1.0).abs() < 0.02, "variance {var} vs 2/256");
    assert!(net.params()[256 * 2187..].iter().all(|&b| b == 0.0), "biases start at zero");
}

#[test]
fn optimizers_minimise_a_quadratic() {
    // f(p) = Σ (p_i − i)², ∇f = 2(p − i).
    for (opt, lr, iters) in
        [(Optimizer::Sgd, 0.1, 200), (Optimizer::ADAM, 0.05, 2000), (Optimizer::RMSPROP, 0.01, 3000)]
    {
        let mut p = vec![5.0; 4];
        let mut st = OptimizerState::new(opt, 4);
        for _ in 0..iters {
            let g: Vec<f64> = p.iter().enumerate().map(|(i, &x)| 2.0 * (x - i as f64)).collect();
            st.step(&mut p, &g, lr);
        }
        for (i, &x) in p.iter().enumerate() {
            assert!((x - i as f64).abs() < 0.05, "{opt:?}: p[{i}] = {x}");
        }
    }
    // Adam's first step is lr·sign(g) (bias correction), whatever the gradient scale.
    let mut p = vec![0.0, 0.0];
    let mut st = OptimizerState::new(Optimizer::ADAM, 2);
    st.step(&mut p, &[1e-3, -50.0], 0.1);
    assert!((p[0] + 0.1).abs() < 1e-6 && (p[1] - 0.1).abs() < 1e-6, "{p:?}");
}

#[test]
fn gradient_clipping_caps_each_tensor_or_the_whole() {
    let mut rng = SplitMix64::new(5);
    let net = Mlp::new(&[3, 4, 2], &mut rng).unwrap();
    let big: Vec<f64> = (0..net.n_params()).map(|i| (i as f64 + 1.0) * 0.7).collect();
    let mut g = big.clone();
    let before = clip_gradient(&net, &mut g, 1.0, Clip::Global);
    assert!(before > 1.0);
    let after = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((after - 1.0).abs() < 1e-12, "global norm after clipping {after}");
    let mut g = big.clone();
    clip_gradient(&net, &mut g, 1.0, Clip::PerTensor);
    let ranges: Vec<_> = net.tensors().collect();
    assert_eq!(ranges.len(), 4);
    assert_eq!(ranges.iter().map(|r| r.len()).sum::<usize>(), net.n_params());
    for r in ranges {
        let n = g[r.clone()].iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(n <= 1.0 + 1e-12, "tensor {r:?} norm {n}");
        // Directions are kept.
        let k = g[r.start] / big[r.start];
        assert!(g[r.clone()].iter().zip(&big[r]).all(|(a, b)| (a - k * b).abs() < 1e-12));
    }
    // Small gradients are untouched.
    let mut small = vec![1e-3; net.n_params()];
    clip_gradient(&net, &mut small, 1.0, Clip::PerTensor);
    assert!(small.iter().all(|&x| x == 1e-3));
}

#[test]
fn replay_buffer_is_a_bounded_ring() {
    let mut rb = ReplayBuffer::new(3, 2).unwrap();
    assert!(rb.is_empty());
    let mut rng = SplitMix64::new(9);
    let mut idx = [usize::MAX; 4];
    rb.sample_indices(&mut rng, &mut idx);
    assert_eq!(idx, [usize::MAX; 4], "sampling an empty buffer leaves the indices alone");
    for k in 0..5 {
        let s = [k as f64, -(k as f64)];
        rb.push(&s, k, k as f64 * 10.0, &[k as f64 + 1.0, 0.0], k == 4);
        assert_eq!(rb.len(), (k + 1).min(3));
    }
    assert_eq!(rb.pushed(), 5);
    assert_eq!(rb.capacity(), 3);
    // The oldest two were overwritten: 2, 3, 4 remain, oldest first.
    for (i, k) in [2usize, 3, 4].into_iter().enumerate() {
        let t = rb.get(i).unwrap();
        assert_eq!(t.state, &[k as f64, -(k as f64)]);
        assert_eq!((t.action, t.reward, t.done), (k, k as f64 * 10.0, k == 4));
        assert_eq!(t.next_state, &[k as f64 + 1.0, 0.0]);
    }
    assert!(rb.get(3).is_none());
    let mut idx = [0usize; 1000];
    rb.sample_indices(&mut rng, &mut idx);
    assert!(idx.iter().all(|&i| i < 3));
    for v in 0..3 {
        let n = idx.iter().filter(|&&i| i == v).count();
        assert!((250..420).contains(&n), "index {v} drawn {n} times of 1000");
    }
    assert!(matches!(ReplayBuffer::new(0, 2), Err(LearnError::Config(_))));
    assert!(matches!(ReplayBuffer::new(1 << 20, 1 << 10), Err(LearnError::Config(_))));
}

/// A chain of N states; action 1 moves right, action 0 left (clamped at 0). Reaching state N−1
/// gives reward 1 and ends the episode; every other step gives 0. With discount γ the optimal
/// values are known in closed form ([`chain_optimum`]).
struct Chain {
    n: usize,
    s: usize,
}

impl RlEnvironment for Chain {
    fn state_dim(&self) -> usize {
        self.n
    }
    fn n_actions(&self) -> usize {
        2
    }
    fn observe(&self, out: &mut [f64]) {
        out.fill(0.0);
        out[self.s] = 1.0; // one-hot
    }
    fn step(&mut self, a: usize) -> Step {
        self.s = if a == 1 { self.s + 1 } else { self.s.saturating_sub(1) };
        let done = self.s == self.n - 1;
        Step { reward: if done { 1.0 } else { 0.0 }, done }
    }
    fn reset(&mut self, rng: &mut SplitMix64) {
        self.s = rng.below(self.n - 1);
    }
}

impl DiscreteState for Chain {
    fn n_states(&self) -> usize {
        self.n
    }
    fn state_index(&self) -> usize {
        self.s
    }
}

fn chain_optimum(n: usize, gamma: f64) -> Vec<[f64; 2]> {
    // V*(s) = γ^(n−2−s) for s < n−1 (move right every step; the last step earns 1), V*(n−1) = 0.
    // Q*(s, right) = 1 when s+1 is the goal, else γV*(s+1); Q*(s, left) = γV*(max(s−1, 0)).
    let v = |s: usize| if s >= n - 1 { 0.0 } else { gamma.powi((n - 2 - s) as i32) };
    (0..n - 1)
        .map(|s| {
            let right = if s + 1 == n - 1 { 1.0 } else { gamma * v(s + 1) };
            let left = gamma * v(s.saturating_sub(1));
            [left, right]
        })
        .collect()
}

#[test]
fn tabular_q_learning_converges_to_the_chain_optimum() {
    let (n, gamma) = (6, 0.8);
    let mut env = Chain { n, s: 0 };
    let mut q = TabularQ::new(n, 2, 0.0).unwrap();
    let mut rng = SplitMix64::new(11);
    for _ in 0..4000 {
        q_learning_episode(&mut env, &mut q, 0.5, 0.2, gamma, 100, &mut rng);
    }
    let opt = chain_optimum(n, gamma);
    for s in 0..n - 1 {
        for a in 0..2 {
            assert!((q.q(s, a) - opt[s][a]).abs() < 1e-3, "Q({s},{a}) = {} vs {}", q.q(s, a), opt[s][a]);
        }
        assert_eq!(q.greedy(s), 1, "the optimal policy moves right");
    }
    // One update by hand (Eq. 6.3).
    let mut t = TabularQ::new(2, 2, 0.0).unwrap();
    let step = |s, a, reward, s_next, done| TabularStep { s, a, reward, s_next, done };
    t.update(&step(1, 0, 0.0, 0, false), 1.0, 0.5); // leaves zeros
    t.update(&step(0, 1, 1.0, 1, true), 0.5, 0.9);
    assert_eq!(t.q(0, 1), 0.5);
    let td = t.update(&step(1, 1, 2.0, 0, false), 0.25, 0.9);
    assert!((td - (2.0 + 0.9 * 0.5)).abs() < 1e-15);
    assert!((t.q(1, 1) - 0.25 * 2.45).abs() < 1e-15);
    assert!(TabularQ::new(0, 3, 0.0).is_err() && TabularQ::new(3, 3, f64::NAN).is_err());
}

fn small_dqn_config() -> DqnConfig {
    DqnConfig {
        hidden: vec![32, 32],
        learning_rate: 1e-3,
        target_smooth: 0.01,
        replay_capacity: 5000,
        warmup: 64,
        epsilon: Epsilon { start: 1.0, min: 0.1, decay: 0.002 },
        ..DqnConfig::default()
    }
}

#[test]
fn dqn_learns_the_chain_policy_and_values() {
    let (n, gamma) = (6, 0.9);
    let mut env = Chain { n, s: 0 };
    let cfg = DqnConfig { discount: gamma, ..small_dqn_config() };
    let mut agent = DqnAgent::new(n, 2, cfg, 42).unwrap();
    for _ in 0..600 {
        dqn_episode(&mut env, &mut agent, 50);
    }
    assert!(agent.train_steps() > 1000);
    let opt = chain_optimum(n, gamma);
    let mut obs = vec![0.0; n];
    for s in 0..n - 1 {
        env.s = s;
        env.observe(&mut obs);
        assert_eq!(agent.greedy(&obs), 1, "state {s}: the learned policy moves right");
        let q = agent.q_values(&obs).to_vec();
        assert!((q[1] - opt[s][1]).abs() < 0.1, "Q({s}, right) = {} vs {}", q[1], opt[s][1]);
    }
    assert!(agent.epsilon() < 0.2);
}

#[test]
fn dqn_is_deterministic_per_seed_and_seeds_differ() {
    let run = |seed: u64, loss: Loss, double_dqn: bool| {
        let mut env = Chain { n: 5, s: 0 };
        let cfg = DqnConfig { loss, double_dqn, ..small_dqn_config() };
        let mut agent = DqnAgent::new(5, 2, cfg, seed).unwrap();
        for _ in 0..40 {
            dqn_episode(&mut env, &mut agent, 30);
        }
        (agent.online().params().to_vec(), agent.target().params().to_vec(), agent.last_loss())
    };
    for (loss, dd) in [(Loss::Squared, false), (Loss::Huber, true)] {
        let a = run(1, loss, dd);
        assert_eq!(a, run(1, loss, dd), "{loss:?}: same seed, same networks bit for bit");
        assert_ne!(a.0, run(2, loss, dd).0, "{loss:?}: another seed gives another network");
        assert!(a.2.is_some_and(f64::is_finite));
    }
}

#[test]
fn soft_target_update_moves_by_tau() {
    let cfg = DqnConfig { hidden: vec![4], warmup: 1, batch_size: 2, target_smooth: 0.25, ..DqnConfig::default() };
    let mut agent = DqnAgent::new(2, 3, cfg, 3).unwrap();
    let before_target = agent.target().params().to_vec();
    assert_eq!(before_target, agent.online().params(), "the target starts as a copy");
    agent.observe(&[0.5, -0.5], 1, 1.0, &[0.0, 0.0], true);
    let online = agent.online().params().to_vec();
    let target = agent.target().params().to_vec();
    for i in 0..online.len() {
        let expect = 0.25 * online[i] + 0.75 * before_target[i];
        assert!((target[i] - expect).abs() < 1e-15);
    }
    assert_eq!(agent.train_steps(), 1);
    assert!((agent.epsilon() - 0.995).abs() < 1e-15, "ε decays once per training step");
}

#[test]
fn bad_configurations_are_named() {
    let cases: Vec<(DqnConfig, &str)> = vec![
        (DqnConfig { learning_rate: f64::NAN, ..DqnConfig::default() }, "learning_rate"),
        (DqnConfig { learning_rate: 0.0, ..DqnConfig::default() }, "learning_rate"),
        (DqnConfig { discount: 1.5, ..DqnConfig::default() }, "discount"),
        (DqnConfig { batch_size: 0, ..DqnConfig::default() }, "batch_size"),
        (DqnConfig { target_smooth: 0.0, ..DqnConfig::default() }, "target_smooth"),
        (DqnConfig { train_every: 0, ..DqnConfig::default() }, "train_every"),
        (DqnConfig { hidden: vec![8, 0], ..DqnConfig::default() }, "hidden"),
        (DqnConfig { grad_threshold: -1.0, ..DqnConfig::default() }, "grad_threshold"),
        (DqnConfig { epsilon: Epsilon { start: 0.1, min: 0.5, decay: 0.1 }, ..DqnConfig::default() }, "epsilon"),
        (
            DqnConfig { optimizer: Optimizer::Adam { beta1: 1.0, beta2: 0.9, eps: 1e-8 }, ..DqnConfig::default() },
            "optimizer",
        ),
    ];
    for (cfg, word) in cases {
        let e = DqnAgent::new(3, 4, cfg, 0).unwrap_err().to_string();
        assert!(e.contains(word), "{e:?} should name {word}");
    }
    assert!(DqnAgent::new(0, 4, DqnConfig::default(), 0).is_err());
    assert!(Mlp::new(&[3], &mut SplitMix64::new(0)).is_err());
    assert!(Mlp::new(&[3, 0, 2], &mut SplitMix64::new(0)).is_err());
}

#[test]
fn epsilon_schedule() {
    let e = Epsilon::default();
    let mut x = e.start;
    for _ in 0..100 {
        x = e.next(x);
    }
    assert!((x - e.after(100)).abs() < 1e-12);
    assert!((x - 0.995f64.powi(100)).abs() < 1e-12);
    for _ in 0..10_000 {
        x = e.next(x);
    }
    assert_eq!(x, 0.01);
}

#[test]
fn sparse_output_backward_equals_the_dense_one() {
    let mut rng = SplitMix64::new(21);
    for sizes in [&[13usize, 128, 256, 2187][..], &[3, 24, 48, 27], &[4, 6]] {
        let mut net = Mlp::new(sizes, &mut rng).unwrap();
        for p in net.params_mut().iter_mut() {
            *p += 0.01 * rng.sym(1.0);
        }
        let batch = 7;
        let x: Vec<f64> = (0..batch * sizes[0]).map(|_| rng.sym(1.0)).collect();
        let no = net.output_dim();
        let picks: Vec<(usize, f64)> = (0..batch).map(|_| (rng.below(no), rng.sym(1.0))).collect();
        // Dense: a one-hot output gradient per row.
        let mut ws = net.workspace(batch);
        ws.input_mut().copy_from_slice(&x);
        net.forward(&mut ws);
        let y = ws.output().to_vec();
        let og = ws.output_grad_mut();
        og.fill(0.0);
        for (r, &(j, g)) in picks.iter().enumerate() {
            og[r * no + j] = g;
        }
        let mut dense = vec![0.0; net.n_params()];
        net.backward(&mut ws, &mut dense);
        // Sparse.
        let mut ws2 = net.workspace(batch);
        ws2.input_mut().copy_from_slice(&x);
        net.forward_hidden(&mut ws2);
        for (r, &(j, _)) in picks.iter().enumerate() {
            assert!((net.output_at(&ws2, r, j) - y[r * no + j]).abs() < 1e-12);
        }
        let mut sparse = vec![1.0; net.n_params()];
        net.backward_sparse(&mut ws2, &picks, &mut sparse);
        let worst = dense.iter().zip(&sparse).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-12, "{sizes:?}: sparse and dense gradients differ by {worst:e}");
    }
}

#[test]
fn single_row_forward_equals_the_batched_one() {
    // Batch 1 takes a dot-product path, larger batches the GEMM: both must agree.
    let mut rng = SplitMix64::new(33);
    for sizes in [&[13usize, 128, 256, 2187][..], &[3, 24, 48, 27], &[5, 3]] {
        let net = Mlp::new(sizes, &mut rng).unwrap();
        let batch = 3;
        let x: Vec<f64> = (0..batch * sizes[0]).map(|_| rng.sym(1.0)).collect();
        let mut ws = net.workspace(batch);
        ws.input_mut().copy_from_slice(&x);
        net.forward(&mut ws);
        let no = net.output_dim();
        let mut one = net.workspace(1);
        let mut out = vec![0.0; no];
        for r in 0..batch {
            net.predict(&x[r * sizes[0]..(r + 1) * sizes[0]], &mut one, &mut out);
            let worst =
                out.iter().zip(&ws.output()[r * no..(r + 1) * no]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-12, "{sizes:?} row {r}: {worst:e}");
        }
    }
}
