//! Deep Q-learning (§2.4.2, §4.2, §6.2; Mnih et al. 2015): a Q-network trained on minibatches from
//! an experience replay buffer against a slowly moving target network.
//!
//! Per training step, for a minibatch {(s_i, a_i, R_i, s′_i, done_i)} drawn uniformly from the
//! replay buffer:
//! - targets y_i = R_i + γ (1 − done_i) max_a′ Q(s′_i, a′ | θ′) from the target network θ′;
//! - loss L = (1/B) Σ_i ℓ(Q(s_i, a_i | θ) − y_i) with ℓ the square (Eq. 2.3 / 6.4) or the Huber
//!   function (δ = 1);
//! - gradient clipped to the gradient threshold (Table 4.1/6.1: 1), then one optimiser step;
//! - soft target update θ′ ← τθ + (1 − τ)θ′ with the target smooth factor τ (Table 4.1/6.1: 1e-3);
//! - ε ← max(ε_min, ε(1 − decay)) (ε-greedy exploration with decay, as MATLAB's toolbox does).
//!
//! Everything is seeded: the same seed, configuration and sequence of observations give the same
//! network bit for bit.

use crate::learn::mlp::{Clip, Mlp, Optimizer, OptimizerState, Workspace, clip_gradient};
use crate::learn::replay::ReplayBuffer;
use crate::learn::tabular::argmax;
use crate::learn::{Epsilon, LearnError};
use crate::rng::SplitMix64;

/// TD loss.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Loss {
    /// (y − Q)² (Eq. 2.3 / 6.4).
    Squared,
    /// Huber with δ = 1: quadratic within ±1, linear outside (robust to large TD errors).
    Huber,
}

/// DQN hyperparameters. [`DqnConfig::default`] is Table 6.1 / Table 4.1 apart from the layer sizes
/// and learning rate, which each use sets.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DqnConfig {
    /// Hidden layer widths (Fig. 6.1: [128, 256]; §4.2: [24, 48]).
    pub hidden: Vec<usize>,
    /// Optimiser step size (Table 6.1: 0.01; Table 4.1: 0.1).
    pub learning_rate: f64,
    pub optimizer: Optimizer,
    /// γ (Table 4.1/6.1: 0.9).
    pub discount: f64,
    /// Gradient threshold (Table 4.1/6.1: 1); `f64::INFINITY` (`"inf"` in a document) disables
    /// clipping.
    #[serde(with = "poe_core::serde_f64")]
    pub grad_threshold: f64,
    pub clip: Clip,
    /// Minibatch size (64).
    pub batch_size: usize,
    /// Target smooth factor τ (1e-3).
    pub target_smooth: f64,
    /// Transitions the replay buffer holds.
    pub replay_capacity: usize,
    /// Transitions stored before training starts (at least one minibatch).
    pub warmup: usize,
    /// Train once every this many observed transitions (1 = every step, as the thesis).
    pub train_every: usize,
    pub loss: Loss,
    /// Double DQN targets (action chosen by the online network, valued by the target network).
    pub double_dqn: bool,
    pub epsilon: Epsilon,
}

impl Default for DqnConfig {
    fn default() -> Self {
        DqnConfig {
            hidden: vec![128, 256],
            learning_rate: 0.01,
            optimizer: Optimizer::ADAM,
            discount: 0.9,
            grad_threshold: 1.0,
            clip: Clip::PerTensor,
            batch_size: 64,
            target_smooth: 1e-3,
            replay_capacity: 10_000,
            warmup: 64,
            train_every: 1,
            loss: Loss::Squared,
            double_dqn: false,
            epsilon: Epsilon::default(),
        }
    }
}

impl DqnConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), LearnError> {
        let bad = |what: &str, v: String| Err(LearnError::Config(format!("DQN {what} = {v}")));
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad("learning_rate must be finite and > 0, got", self.learning_rate.to_string());
        }
        if !(self.discount.is_finite() && (0.0..=1.0).contains(&self.discount)) {
            return bad("discount must be in [0, 1], got", self.discount.to_string());
        }
        if self.grad_threshold.is_nan() || self.grad_threshold <= 0.0 {
            return bad("grad_threshold must be > 0, got", self.grad_threshold.to_string());
        }
        if self.batch_size == 0 || self.batch_size > 65_536 {
            return bad("batch_size must be in 1..=65536, got", self.batch_size.to_string());
        }
        if !(self.target_smooth.is_finite() && self.target_smooth > 0.0 && self.target_smooth <= 1.0) {
            return bad("target_smooth must be in (0, 1], got", self.target_smooth.to_string());
        }
        if self.replay_capacity == 0 {
            return bad("replay_capacity must be > 0, got", "0".into());
        }
        if self.train_every == 0 {
            return bad("train_every must be ≥ 1, got", "0".into());
        }
        if self.hidden.contains(&0) {
            return bad("hidden layer widths must be > 0, got", format!("{:?}", self.hidden));
        }
        self.optimizer.validate()?;
        self.epsilon.validate()
    }
}

/// A DQN agent: online and target networks, optimiser state, replay buffer and exploration.
#[derive(Clone, Debug)]
pub struct DqnAgent {
    cfg: DqnConfig,
    online: Mlp,
    target: Mlp,
    opt: OptimizerState,
    replay: ReplayBuffer,
    rng: SplitMix64,
    eps: f64,
    observed: u64,
    train_steps: u64,
    last_loss: Option<f64>,
    // Scratch, sized once.
    act_ws: Workspace,
    q_buf: Vec<f64>,
    batch_ws: Workspace,
    next_ws: Workspace,
    next_online_ws: Workspace,
    grad: Vec<f64>,
    idx: Vec<usize>,
    y: Vec<f64>,
    picks: Vec<(usize, f64)>,
}

impl DqnAgent {
    /// A fresh agent for `state_dim`-wide observations and `n_actions` discrete actions.
    pub fn new(state_dim: usize, n_actions: usize, cfg: DqnConfig, seed: u64) -> Result<Self, LearnError> {
        cfg.validate()?;
        if state_dim == 0 || n_actions == 0 {
            return Err(LearnError::Config(format!(
                "DQN needs state width > 0 and actions > 0, got {state_dim} and {n_actions}"
            )));
        }
        let mut rng = SplitMix64::stream(seed, 0xD0);
        let mut sizes = vec![state_dim];
        sizes.extend_from_slice(&cfg.hidden);
        sizes.push(n_actions);
        let online = Mlp::new(&sizes, &mut rng)?;
        let target = online.clone();
        let b = cfg.batch_size;
        Ok(DqnAgent {
            opt: OptimizerState::new(cfg.optimizer, online.n_params()),
            replay: ReplayBuffer::new(cfg.replay_capacity, state_dim)?,
            act_ws: online.workspace(1),
            q_buf: vec![0.0; n_actions],
            batch_ws: online.workspace(b),
            next_ws: online.workspace(b),
            next_online_ws: online.workspace(if cfg.double_dqn { b } else { 1 }),
            grad: vec![0.0; online.n_params()],
            idx: vec![0; b],
            y: vec![0.0; b],
            picks: vec![(0, 0.0); b],
            eps: cfg.epsilon.start,
            rng,
            observed: 0,
            train_steps: 0,
            last_loss: None,
            online,
            target,
            cfg,
        })
    }

    pub fn config(&self) -> &DqnConfig {
        &self.cfg
    }

    pub fn state_dim(&self) -> usize {
        self.online.input_dim()
    }

    pub fn n_actions(&self) -> usize {
        self.online.output_dim()
    }

    /// The online network Q(·|θ).
    pub fn online(&self) -> &Mlp {
        &self.online
    }

    /// The target network Q(·|θ′).
    pub fn target(&self) -> &Mlp {
        &self.target
    }

    pub fn replay(&self) -> &ReplayBuffer {
        &self.replay
    }

    /// Current exploration probability ε.
    pub fn epsilon(&self) -> f64 {
        self.eps
    }

    /// Transitions observed so far.
    pub fn observed(&self) -> u64 {
        self.observed
    }

    /// Gradient steps taken so far.
    pub fn train_steps(&self) -> u64 {
        self.train_steps
    }

    /// Loss of the last gradient step.
    pub fn last_loss(&self) -> Option<f64> {
        self.last_loss
    }

    /// The agent's own generator (for exploration the caller draws, kept in the agent's stream so a
    /// seed fixes the whole run).
    pub fn rng(&mut self) -> &mut SplitMix64 {
        &mut self.rng
    }

    /// Q(state, ·) from the online network.
    pub fn q_values(&mut self, state: &[f64]) -> &[f64] {
        assert_eq!(state.len(), self.state_dim(), "DQN state width");
        self.online.predict(state, &mut self.act_ws, &mut self.q_buf);
        &self.q_buf
    }

    /// argmax_a Q(state, a).
    pub fn greedy(&mut self, state: &[f64]) -> usize {
        argmax(self.q_values(state))
    }

    /// ε-greedy action: uniform with probability ε, greedy otherwise.
    pub fn act(&mut self, state: &[f64]) -> usize {
        let n = self.n_actions();
        self.act_guided(state, |rng| rng.below(n))
    }

    /// ε-greedy with a caller-chosen exploration policy: with probability ε the action is
    /// `explore(rng)` (for example the best of all actions by a model look-ahead), otherwise greedy.
    /// DQN is off-policy, so the network learns from whichever policy produced the transitions.
    pub fn act_guided(&mut self, state: &[f64], explore: impl FnOnce(&mut SplitMix64) -> usize) -> usize {
        if self.rng.unit() < self.eps {
            let a = explore(&mut self.rng);
            assert!(a < self.n_actions(), "exploration action {a} out of range");
            a
        } else {
            self.greedy(state)
        }
    }

    /// Stores a transition without training.
    pub fn remember(&mut self, s: &[f64], a: usize, r: f64, s_next: &[f64], done: bool) {
        self.replay.push(s, a, r, s_next, done);
    }

    /// Stores a transition and, every `train_every` observations once `warmup` transitions are
    /// held, takes one gradient step. Returns the loss if a step was taken.
    pub fn observe(&mut self, s: &[f64], a: usize, r: f64, s_next: &[f64], done: bool) -> Option<f64> {
        self.remember(s, a, r, s_next, done);
        self.observed += 1;
        let due = self.observed.is_multiple_of(self.cfg.train_every as u64);
        if due && self.replay.len() >= self.cfg.warmup.max(1) { self.train() } else { None }
    }

    /// One gradient step on a minibatch from the replay buffer (None when it is empty).
    pub fn train(&mut self) -> Option<f64> {
        if self.replay.is_empty() {
            return None;
        }
        let b = self.cfg.batch_size;
        let d = self.state_dim();
        let na = self.n_actions();
        self.replay.sample_indices(&mut self.rng, &mut self.idx);
        // Targets from the target network.
        for (row, &i) in self.idx.iter().enumerate() {
            let tr = self.replay.get(i).expect("index below len");
            self.next_ws.input_mut()[row * d..(row + 1) * d].copy_from_slice(tr.next_state);
            self.batch_ws.input_mut()[row * d..(row + 1) * d].copy_from_slice(tr.state);
        }
        self.target.forward(&mut self.next_ws);
        if self.cfg.double_dqn {
            self.next_online_ws.input_mut().copy_from_slice(&self.next_ws.input_mut()[..]);
            self.online.forward(&mut self.next_online_ws);
        }
        for (row, &i) in self.idx.iter().enumerate() {
            let tr = self.replay.get(i).expect("index below len");
            let q_next = &self.next_ws.output()[row * na..(row + 1) * na];
            let future = if tr.done {
                0.0
            } else if self.cfg.double_dqn {
                let a_star = argmax(&self.next_online_ws.output()[row * na..(row + 1) * na]);
                q_next[a_star]
            } else {
                q_next.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            };
            self.y[row] = tr.reward + self.cfg.discount * future;
        }
        // Prediction and loss gradient on the taken actions only: the TD loss touches one output
        // per row, so the output layer is evaluated and differentiated at those entries alone.
        self.online.forward_hidden(&mut self.batch_ws);
        let mut loss = 0.0;
        let inv_b = 1.0 / b as f64;
        for row in 0..b {
            let a = self.replay.get(self.idx[row]).expect("index below len").action;
            let e = self.online.output_at(&self.batch_ws, row, a) - self.y[row];
            let (l, g) = match self.cfg.loss {
                Loss::Squared => (e * e, 2.0 * e),
                Loss::Huber => {
                    if e.abs() <= 1.0 {
                        (0.5 * e * e, e)
                    } else {
                        (e.abs() - 0.5, e.signum())
                    }
                }
            };
            loss += l * inv_b;
            self.picks[row] = (a, g * inv_b);
        }
        self.online.backward_sparse(&mut self.batch_ws, &self.picks, &mut self.grad);
        clip_gradient(&self.online, &mut self.grad, self.cfg.grad_threshold, self.cfg.clip);
        self.opt.step(self.online.params_mut(), &self.grad, self.cfg.learning_rate);
        let tau = self.cfg.target_smooth;
        for (t, &o) in self.target.params_mut().iter_mut().zip(self.online.params()) {
            *t = tau * o + (1.0 - tau) * *t;
        }
        self.eps = self.cfg.epsilon.next(self.eps);
        self.train_steps += 1;
        self.last_loss = Some(loss);
        Some(loss)
    }
}
