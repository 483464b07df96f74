//! Experience replay (§6.2.2: "the agent will store its experience in the so-called Experience
//! Buffer … to sample small batches of the {S, A, R, T} tuple"): a preallocated ring buffer of
//! transitions (s, a, r, s′, done). Once full, each new transition overwrites the oldest.

use crate::learn::LearnError;
use crate::rng::SplitMix64;

/// A fixed-capacity ring buffer of transitions with states of one width.
#[derive(Clone, Debug)]
pub struct ReplayBuffer {
    capacity: usize,
    state_dim: usize,
    len: usize,
    head: usize,
    pushed: u64,
    s: Vec<f64>,
    s_next: Vec<f64>,
    a: Vec<u32>,
    r: Vec<f64>,
    done: Vec<bool>,
}

/// One stored transition, borrowed from the buffer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition<'a> {
    pub state: &'a [f64],
    pub action: usize,
    pub reward: f64,
    pub next_state: &'a [f64],
    pub done: bool,
}

impl ReplayBuffer {
    /// An empty buffer for `capacity` transitions of `state_dim`-wide states; all memory is
    /// allocated here.
    pub fn new(capacity: usize, state_dim: usize) -> Result<Self, LearnError> {
        if capacity == 0 || state_dim == 0 {
            return Err(LearnError::Config(format!(
                "replay buffer needs capacity > 0 and state width > 0, got {capacity} and {state_dim}"
            )));
        }
        if capacity.saturating_mul(state_dim) > 1 << 28 {
            return Err(LearnError::Config(format!(
                "replay buffer of {capacity} × {state_dim} values is over the 2^28 limit"
            )));
        }
        Ok(ReplayBuffer {
            capacity,
            state_dim,
            len: 0,
            head: 0,
            pushed: 0,
            s: vec![0.0; capacity * state_dim],
            s_next: vec![0.0; capacity * state_dim],
            a: vec![0; capacity],
            r: vec![0.0; capacity],
            done: vec![false; capacity],
        })
    }

    /// Maximum number of transitions held.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Transitions held now (≤ capacity).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Transitions pushed since creation (including overwritten ones).
    pub fn pushed(&self) -> u64 {
        self.pushed
    }

    /// Width of the stored states.
    pub fn state_dim(&self) -> usize {
        self.state_dim
    }

    /// Stores a transition, overwriting the oldest when full. Panics if a state has the wrong
    /// width (a programming error of the caller, not bad user input).
    pub fn push(&mut self, state: &[f64], action: usize, reward: f64, next_state: &[f64], done: bool) {
        let d = self.state_dim;
        assert!(state.len() == d && next_state.len() == d, "replay: state width {} != {d}", state.len());
        let i = self.head;
        self.s[i * d..(i + 1) * d].copy_from_slice(state);
        self.s_next[i * d..(i + 1) * d].copy_from_slice(next_state);
        self.a[i] = action as u32;
        self.r[i] = reward;
        self.done[i] = done;
        self.head = (self.head + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        self.pushed += 1;
    }

    /// The i-th oldest transition held (0 = oldest), or None past the end.
    pub fn get(&self, i: usize) -> Option<Transition<'_>> {
        if i >= self.len {
            return None;
        }
        let slot = (self.head + self.capacity - self.len + i) % self.capacity;
        Some(self.slot(slot))
    }

    fn slot(&self, j: usize) -> Transition<'_> {
        let d = self.state_dim;
        Transition {
            state: &self.s[j * d..(j + 1) * d],
            action: self.a[j] as usize,
            reward: self.r[j],
            next_state: &self.s_next[j * d..(j + 1) * d],
            done: self.done[j],
        }
    }

    /// Fills `out` with uniformly drawn indices (with replacement) into [0, len); `out` is left
    /// untouched when the buffer is empty.
    pub fn sample_indices(&self, rng: &mut SplitMix64, out: &mut [usize]) {
        if self.len == 0 {
            return;
        }
        for o in out.iter_mut() {
            *o = rng.below(self.len);
        }
    }
}
