//! The tabular Q-learning fit (§4.2, Eq. 2.2).

use super::CsaError;
use super::env::{AgentRun, CsaEnv, Tracker};
use super::env::{CSA_ACTIONS, FINAL, INITIAL};
use super::problem::check_option;
use super::problem::{CsaFit, CsaMethod, CsaProblem};
use crate::learn::DqnConfig;
use crate::learn::{DiscreteState, Epsilon, RlEnvironment, TabularQ, TabularStep};
use crate::rng::SplitMix64;
use std::time::Instant;

/// Q-learning options; `Default` is §4.2.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QLearningOptions {
    /// Learning rate α (1.1 as printed in §4.2; the update Q ← Q + α(target − Q) is stable for
    /// 0 < α < 2, where it over-relaxes: the error is multiplied by 1 − α = −0.1 each update).
    pub alpha: f64,
    /// Discount γ (0.8).
    pub gamma: f64,
    /// ε schedule: from 1.0, ε ← max(0.01, 0.995 ε) per step (the thesis gives only ε₀ = 1.0;
    /// this is the decay of MATLAB's toolbox, [`Epsilon::default`]).
    pub epsilon: Epsilon,
    /// Initial Q-table entries (0).
    pub q_init: f64,
    /// Step size, rewards, start and stopping rule.
    pub run: AgentRun,
}

impl Default for QLearningOptions {
    fn default() -> Self {
        QLearningOptions { alpha: 1.1, gamma: 0.8, epsilon: Epsilon::default(), q_init: 0.0, run: AgentRun::default() }
    }
}

/// Fits θ by tabular Q-learning (§4.2, Eq. 2.2 on [`TabularQ`]): 3 states (initial, transition,
/// final) × 27 actions (each angle −δθ, 0 or +δθ). Each step picks an ε-greedy action in the
/// current state, moves θ, and rewards `reward_improve` if E fell, `reward_worse` otherwise; the
/// state becomes "transition", or "final" (terminal, no bootstrap) on the last step. Stops when
/// var(E) over the last `window` steps < `variance_tol`, or after `max_iterations`. Returns the
/// best θ visited. Deterministic for a given `seed` (initial θ and exploration).
///
/// With a single non-terminal state the table cannot tell θ apart, so the policy it learns is
/// "repeat what just lowered E": a stochastic coordinate search with step δθ.
///
/// # Errors
/// [`CsaError::InvalidOption`] for a non-positive α or γ outside [0, 1], bad run options;
/// [`CsaError::Learner`] for a bad ε schedule.
pub fn fit_q_learning(problem: &CsaProblem, options: &QLearningOptions, seed: u64) -> Result<CsaFit, CsaError> {
    let o = options;
    check_option("alpha", o.alpha, o.alpha > 0.0 && o.alpha.is_finite(), "positive and finite")?;
    check_option("gamma", o.gamma, (0.0..=1.0).contains(&o.gamma), "in [0, 1]")?;
    o.run.validate()?;
    let mut q = TabularQ::new(3, CSA_ACTIONS, o.q_init)?;
    // TabularQ does not check the schedule; DqnConfig::validate does, through the same type.
    DqnConfig { epsilon: o.epsilon, ..DqnConfig::default() }.validate()?;
    let start = Instant::now();
    let mut rng = SplitMix64::new(seed);
    let mut env = CsaEnv { problem, run: &o.run, theta: [0.0; 3], e: 0.0, state: INITIAL, normalize: false };
    env.reset(&mut rng);
    let mut tracker = Tracker::new(env.theta, env.e, &o.run);
    let mut eps = o.epsilon.start;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < o.run.max_iterations {
        crate::budget::check()?;
        iterations += 1;
        let s = env.state_index();
        let a = q.epsilon_greedy(s, eps, &mut rng);
        let st = env.step(a);
        converged = tracker.record(env.theta, env.e);
        let last = converged || iterations == o.run.max_iterations;
        if last {
            env.state = FINAL;
        }
        q.update(&TabularStep { s, a, reward: st.reward, s_next: env.state_index(), done: last }, o.alpha, o.gamma);
        eps = o.epsilon.next(eps);
        if converged {
            break;
        }
    }
    Ok(tracker.finish(problem, iterations, converged, start, CsaMethod::QLearning))
}
