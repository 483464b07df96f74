//! # poe-ik
//!
//! Inverse kinematics and trajectory generation on top of [`poe_core`]: time scaling (Eq.
//! 3.13–3.15), joint-space, screw and Cartesian straight lines (Eq. 3.7–3.12), Bézier paths with
//! least-squares fitting and MAAPE (Eq. 3.20), Newton–Raphson IK (Eq. 3.18–3.19) and IK along a
//! trajectory with exact joint rates, the computed-torque and open-loop simulations of §3.1 and
//! §3.2.5, SI-PoE (ch. 5), the learners of ch. 2/4/6 ([`learn`]), and the plan and path-file types that
//! the CLI and the Python wheel share.
//!
//! Conventions are poe-core's: twist (ω, v), SI units, poses in the space frame {s}.
#![allow(clippy::too_many_arguments)]

pub mod bezier;
pub mod collision;
pub mod control;
pub mod csa;
pub mod dqn_ik;
pub mod ik;
pub mod learn;
pub mod mcap_io;
pub mod obstacles;
pub mod plan;
pub mod rng;
pub mod si_poe;
pub mod task_file;
pub mod time_scaling;
pub mod tracking;
pub mod trajectory;
