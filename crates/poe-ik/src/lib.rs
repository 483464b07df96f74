//! # poe-ik
//!
//! Inverse kinematics and trajectory generation on top of [`poe_core`]: time scaling (Eq.
//! 3.13–3.15), joint-space, screw and Cartesian straight lines (Eq. 3.7–3.12), Bézier paths with
//! least-squares fitting and MAAPE (Eq. 3.20), Newton–Raphson IK (Eq. 3.18–3.19) and IK along a
//! trajectory, and the computed-torque simulation of §3.2.5.
//!
//! Conventions are poe-core's: twist (ω, v), SI units, poses in the space frame {s}.

pub mod bezier;
pub mod ik;
pub mod time_scaling;
