//! The DQN fit (§4.2, Table 4.1: 3→24→48→27).

use super::CsaError;
use super::env::{AgentRun, CsaEnv, Tracker};
use super::env::{CSA_ACTIONS, INITIAL};
use super::problem::{CsaFit, CsaMethod, CsaProblem};
use crate::learn::{DqnAgent, DqnConfig, RlEnvironment};
use std::time::Instant;

/// DQN options; `Default` is §4.2 and Table 4.1.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DqnOptions {
    /// The agent: hidden layers [24, 48] (3 → 24 → 48 → 27 with ReLU), learning rate 0.1 (the
    /// thesis suggests 0.7 to converge faster), Adam, discount 0.9, gradient threshold 1,
    /// minibatch 64, target smooth factor τ = 1e-3, ε from 1.0 with MATLAB's decay.
    pub agent: DqnConfig,
    /// Feed θ/π to the network instead of θ in degrees (false: degrees in [−180, 180], not
    /// normalised, as §4.2 says).
    pub normalize_state: bool,
    /// Step size, rewards, start and stopping rule.
    pub run: AgentRun,
}

impl Default for DqnOptions {
    fn default() -> Self {
        DqnOptions {
            agent: DqnConfig { hidden: vec![24, 48], learning_rate: 0.1, ..DqnConfig::default() },
            normalize_state: false,
            run: AgentRun::default(),
        }
    }
}

/// Fits θ by deep Q-learning (§4.2, Table 4.1, on [`DqnAgent`]): the observation is θ, the
/// 3 → 24 → 48 → 27 ReLU network values the 27 actions of [`super::fit_q_learning`], and every step is
/// stored in the replay buffer and followed by one minibatch update with a soft target network.
/// Same rewards and stopping rule as Q-learning; one episode (the thesis trains "in one epoch
/// with multiple iterations"), no terminal transitions. Returns the best θ visited.
/// Deterministic for a given `seed` (network initialisation, initial θ, exploration, minibatches).
///
/// # Errors
/// [`CsaError::InvalidOption`] for bad run options, [`CsaError::Learner`] for a bad agent
/// configuration.
pub fn fit_dqn(problem: &CsaProblem, options: &DqnOptions, seed: u64) -> Result<CsaFit, CsaError> {
    let o = options;
    o.run.validate()?;
    let start = Instant::now();
    let mut agent = DqnAgent::new(3, CSA_ACTIONS, o.agent.clone(), seed)?;
    let mut env =
        CsaEnv { problem, run: &o.run, theta: [0.0; 3], e: 0.0, state: INITIAL, normalize: o.normalize_state };
    env.reset(agent.rng());
    let mut tracker = Tracker::new(env.theta, env.e, &o.run);
    let (mut s, mut s2) = ([0.0; 3], [0.0; 3]);
    env.observe(&mut s);
    let mut iterations = 0;
    let mut converged = false;
    while iterations < o.run.max_iterations {
        crate::budget::check()?;
        iterations += 1;
        let a = agent.act(&s);
        let st = env.step(a);
        env.observe(&mut s2);
        agent.observe(&s, a, st.reward, &s2, false);
        s = s2;
        converged = tracker.record(env.theta, env.e);
        if converged {
            break;
        }
    }
    Ok(tracker.finish(problem, iterations, converged, start, CsaMethod::Dqn))
}
