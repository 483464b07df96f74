//! The planning methods of the dissertation, one folder or file each; none imports another.
//!
//! | module | method | chapter |
//! |---|---|---|
//! | [`nr`] | Newton–Raphson IK at every sample, exact or Bézier-fitted rates | 3 |
//! | [`si_poe`] | multi-objective particle-swarm IK with obstacle avoidance | 5 |
//! | [`csa`] | constant-screw-axis motion fitted to a Bézier path (PSO, Q-learning, DQN), then NR | 4 |
//! | [`dqn_ik`] | deep Q-learning IK along a path | 6 |

pub mod csa;
pub mod dqn_ik;
pub mod nr;
pub mod si_poe;
