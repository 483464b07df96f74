//! The learners of chapters 2, 4 and 6, written on flat `f64` buffers with no ML framework:
//!
//! - [`mlp`]: a dense ReLU network with He initialisation, batched forward/backward passes, Adam /
//!   RMSProp / SGD and gradient clipping (the "gradient threshold" of Tables 4.1 and 6.1);
//! - [`replay`]: the preallocated experience replay ring buffer (§6.2.2);
//! - [`dqn`]: deep Q-learning with a soft-updated target network and ε-greedy exploration
//!   (Eq. 2.3 / 6.4);
//! - [`tabular`]: the Q-table update of Eq. 2.2 / 6.3.
//!
//! Both learners act on an [`RlEnvironment`]; the tabular one also needs [`DiscreteState`]. All
//! randomness comes from [`crate::rng::SplitMix64`] seeds, so runs are reproducible.

pub mod dqn;
pub mod mlp;
pub mod replay;
pub mod tabular;

pub use dqn::{DqnAgent, DqnConfig, Loss};
pub use mlp::{Clip, Mlp, Optimizer};
pub use replay::ReplayBuffer;
pub use tabular::{TabularQ, TabularStep};

use crate::rng::SplitMix64;

/// A learner configuration that cannot work.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LearnError {
    #[error("invalid learner configuration: {0}")]
    Config(String),
}

/// ε-greedy exploration with multiplicative decay: ε₀ = `start`, then after each training step
/// ε ← max(`min`, ε(1 − `decay`)) (the schedule of MATLAB's toolbox, which the thesis used, with its
/// defaults ε₀ = 1, ε_min = 0.01, decay = 0.005).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Epsilon {
    pub start: f64,
    pub min: f64,
    pub decay: f64,
}

impl Default for Epsilon {
    fn default() -> Self {
        Epsilon { start: 1.0, min: 0.01, decay: 0.005 }
    }
}

impl Epsilon {
    /// The value after one more decay step.
    pub fn next(&self, eps: f64) -> f64 {
        if eps > self.min { (eps * (1.0 - self.decay)).max(self.min) } else { eps }
    }

    /// The value after `k` decay steps from `start`.
    pub fn after(&self, k: u64) -> f64 {
        (self.start * (1.0 - self.decay).powf(k as f64)).max(self.min.min(self.start))
    }

    pub(crate) fn validate(&self) -> Result<(), LearnError> {
        let unit = |x: f64| x.is_finite() && (0.0..=1.0).contains(&x);
        if unit(self.start) && unit(self.min) && unit(self.decay) && self.min <= self.start {
            Ok(())
        } else {
            Err(LearnError::Config(format!(
                "epsilon schedule {self:?}: start, min and decay must be in [0, 1] with min ≤ start"
            )))
        }
    }
}

/// The outcome of one action.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    pub reward: f64,
    /// The episode ended (goal reached or failed); no future reward is bootstrapped from here.
    pub done: bool,
}

/// A Markov decision process {S, A, R, T} (§6.2) seen by an agent: a continuous observation of
/// fixed width and a finite set of actions.
pub trait RlEnvironment {
    /// Width of the observation.
    fn state_dim(&self) -> usize;
    /// Number of discrete actions.
    fn n_actions(&self) -> usize;
    /// Writes the current observation into `out` (`state_dim` long).
    fn observe(&self, out: &mut [f64]);
    /// Applies an action (the transition T) and returns its reward R.
    fn step(&mut self, action: usize) -> Step;
    /// Starts a new episode.
    fn reset(&mut self, rng: &mut SplitMix64);
}

/// An environment whose states are also numbered, for the tabular learner.
pub trait DiscreteState: RlEnvironment {
    fn n_states(&self) -> usize;
    /// The current state's number in [0, n_states).
    fn state_index(&self) -> usize;
}

/// Runs one ε-greedy tabular Q-learning episode of at most `max_steps` steps from `env.reset`;
/// returns (steps taken, total reward).
pub fn q_learning_episode<E: DiscreteState>(
    env: &mut E,
    q: &mut TabularQ,
    eps: f64,
    alpha: f64,
    gamma: f64,
    max_steps: usize,
    rng: &mut SplitMix64,
) -> (usize, f64) {
    env.reset(rng);
    let mut total = 0.0;
    for k in 0..max_steps {
        let s = env.state_index();
        let a = q.epsilon_greedy(s, eps, rng);
        let st = env.step(a);
        total += st.reward;
        q.update(&TabularStep { s, a, reward: st.reward, s_next: env.state_index(), done: st.done }, alpha, gamma);
        if st.done {
            return (k + 1, total);
        }
    }
    (max_steps, total)
}

/// Runs one DQN episode of at most `max_steps` steps from `env.reset(agent.rng())`, training as
/// the agent's configuration says; returns (steps taken, total reward).
pub fn dqn_episode<E: RlEnvironment>(env: &mut E, agent: &mut DqnAgent, max_steps: usize) -> (usize, f64) {
    env.reset(agent.rng());
    let d = env.state_dim();
    let mut s = vec![0.0; d];
    let mut s2 = vec![0.0; d];
    env.observe(&mut s);
    let mut total = 0.0;
    for k in 0..max_steps {
        let a = agent.act(&s);
        let st = env.step(a);
        env.observe(&mut s2);
        total += st.reward;
        agent.observe(&s, a, st.reward, &s2, st.done);
        if st.done {
            return (k + 1, total);
        }
        std::mem::swap(&mut s, &mut s2);
    }
    (max_steps, total)
}
