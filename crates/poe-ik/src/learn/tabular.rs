//! Tabular Q-learning (Eq. 2.2 / 6.3): Q(s, a) ← Q(s, a) + α(R + γ max_a′ Q(s′, a′) − Q(s, a)),
//! with max_a′ Q(s′, ·) taken as 0 after a terminal transition.

use crate::learn::LearnError;
use crate::rng::SplitMix64;

/// A dense Q-table of n_states × n_actions values.
#[derive(Clone, Debug, PartialEq)]
pub struct TabularQ {
    n_states: usize,
    n_actions: usize,
    q: Vec<f64>,
}

impl TabularQ {
    /// A table with every entry `init`.
    pub fn new(n_states: usize, n_actions: usize, init: f64) -> Result<Self, LearnError> {
        if n_states == 0 || n_actions == 0 || n_states.saturating_mul(n_actions) > 1 << 28 {
            return Err(LearnError::Config(format!(
                "Q-table of {n_states} states × {n_actions} actions: both must be positive and the table ≤ 2^28"
            )));
        }
        if !init.is_finite() {
            return Err(LearnError::Config(format!("Q-table initial value {init} is not finite")));
        }
        Ok(TabularQ { n_states, n_actions, q: vec![init; n_states * n_actions] })
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Q(s, a).
    pub fn q(&self, s: usize, a: usize) -> f64 {
        self.q[s * self.n_actions + a]
    }

    /// The row Q(s, ·).
    pub fn row(&self, s: usize) -> &[f64] {
        &self.q[s * self.n_actions..(s + 1) * self.n_actions]
    }

    /// The greedy action argmax_a Q(s, a) (the lowest index on ties).
    pub fn greedy(&self, s: usize) -> usize {
        argmax(self.row(s))
    }

    /// ε-greedy: a uniformly random action with probability ε, the greedy one otherwise.
    pub fn epsilon_greedy(&self, s: usize, eps: f64, rng: &mut SplitMix64) -> usize {
        if rng.unit() < eps { rng.below(self.n_actions) } else { self.greedy(s) }
    }

    /// One Q-learning update (Eq. 6.3) of Q(s, a) for the transition `t` with learning rate
    /// `alpha` and discount `gamma`; returns the TD error R + γ max Q(s′, ·) − Q(s, a).
    pub fn update(&mut self, t: &TabularStep, alpha: f64, gamma: f64) -> f64 {
        let future = if t.done { 0.0 } else { self.row(t.s_next).iter().copied().fold(f64::NEG_INFINITY, f64::max) };
        let i = t.s * self.n_actions + t.a;
        let td = t.reward + gamma * future - self.q[i];
        self.q[i] += alpha * td;
        td
    }
}

/// One observed transition of a discrete environment: state `s`, action `a`, reward, next state
/// and whether the episode ended there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TabularStep {
    /// State index s.
    pub s: usize,
    /// Action index a.
    pub a: usize,
    /// Reward R.
    pub reward: f64,
    /// Next state index s′.
    pub s_next: usize,
    /// The episode ended at s′ (no future value).
    pub done: bool,
}

/// Index of the largest value (the first on ties; NaN never wins).
pub fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] || v[best].is_nan() {
            best = i;
        }
    }
    best
}
