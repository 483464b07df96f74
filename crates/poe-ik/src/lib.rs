//! # poe-ik
//!
//! Inverse kinematics and trajectory generation on top of [`poe_core`], in folders that follow
//! the dissertation:
//!
//! - [`ik`]: Newton–Raphson IK of one pose (Eq. 3.18–3.19), exact joint rates along a task
//!   ([`ik::rates`]) and IK along a sampled trajectory ([`ik::tracking`], §3.2.3–3.2.4).
//! - [`path`]: what a task is made of — Bézier curves with least-squares fitting and MAAPE
//!   (Eq. 3.20), time scaling (Eq. 3.13–3.15), Cartesian trajectories (Eq. 3.7–3.12), the
//!   [`path::task::Task`] every planner takes, the [`path::joint::JointTrajectory`] every stage
//!   passes along, and joint profiles (QPFJ Eq. 5.14–5.16, moving average, finite differences,
//!   Bézier-fitted rates).
//! - [`planners`]: the methods — [`planners::nr`] (ch. 3), [`planners::si_poe`] (ch. 5),
//!   [`planners::csa`] (ch. 4) and [`planners::dqn_ik`] (ch. 6). No planner imports another.
//! - [`pso`]: the one particle-swarm update law and constriction factor (Eq. 4.13–4.15 =
//!   Eq. 5.11–5.13) that SI-PoE and CSA share.
//! - [`collision`]: obstacles, the arm's collision geometry and parry3d clearance queries.
//! - [`learn`]: the MLP, replay buffer, DQN and tabular Q-learning of ch. 2/4/6.
//! - [`sim`]: the computed-torque and open-loop simulations of §3.1 and §3.2.5.
//! - [`plan`]: the evaluated [`plan::Plan`] (torques, poses, metrics) all planners return.
//! - [`robot`]: the one [`Robot`] type (model, names, origin, collision geometry).
//! - [`planner`]: the façade both faces call — [`planner::plan`] for every method by a
//!   serializable [`planner::PlanRequest`], typed [`planner::Metrics`], and
//!   [`planner::simulate`].
//!
//! File formats (task and obstacle TOML, MCAP, CSV, URDF) are in `poe-io`, not here.
//! Conventions are poe-core's: twist (ω, v), SI units, poses in the space frame {s}.

pub mod batch;
pub mod budget;
pub mod collision;
pub mod display;
pub mod ik;
pub mod learn;
pub mod path;
pub mod plan;
pub mod planner;
pub mod planners;
pub mod pso;
pub mod rng;
pub mod robot;
pub mod sim;

pub use robot::Robot;
