//! # poe-core
//!
//! Product-of-Exponentials kinematics and Newton–Euler dynamics of serial chains, after Lynch &
//! Park, *Modern Robotics* (2017) and the dissertation this project implements (PoE methods for a
//! 7-DoF Rethink Sawyer; equation numbers in the docs refer to it).
//!
//! Conventions: twist V = (ω, v), wrench F = (m, f), spatial inertia G = diag(I_b, m·1) in a CG
//! frame; SI units (m, rad, kg, s, N, N·m); `t_ab` is frame b seen from frame a.
//!
//! Design:
//! - [`Model`] is a validated, immutable chain (1 to [`MAX_DOF`] joints, revolute or prismatic);
//!   [`Data`] holds all scratch. Every hot path — FK, Jacobians, RNEA, mass matrix, forward
//!   dynamics, integrators — writes into a `&mut Data` and **never allocates** (a test runs them
//!   under a counting allocator).
//! - `#![no_std]`-capable: disable the default `std` feature and enable `libm`. Reading robots
//!   from files (URDF) lives in the `poe-io` crate; computing on the loaded model never allocates.
//! - Feature `serde`: `Serialize`/`Deserialize` for [`Model`] (as a readable spec, rebuilt and
//!   validated on reading), [`Pose`], [`Joint`], [`JointLimits`], [`Link`], [`Frame`], [`Name`]
//!   and [`Environment`]; [`serde_f64`] writes ±∞ (e.g. "no limit") as `"inf"`/`"-inf"`.
//! - Inputs from outside (slices) are checked for size and finiteness on every call and give an
//!   [`Error`] value, never a panic.
//!
//! ```
//! use poe_core::{Data, Environment, robots};
//! let model = robots::sawyer();
//! let mut data = Data::new(&model);
//! let q = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.7];
//! let t_sb = model.fk_space(&mut data, &q).unwrap();
//! let t_body = model.fk_body(&q).unwrap();
//! assert!((t_sb.translation - t_body.translation).norm() < 1e-12);
//! let tau = model.rnea(&mut data, &q, &[0.0; 7], &[0.0; 7], &Environment::default()).unwrap();
//! assert_eq!(tau.len(), 7);
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is deliberate throughout: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

// The serde forms read models from specs with vectors; nothing else allocates.
#[cfg(feature = "serde")]
extern crate alloc;

pub mod batch;
mod data;
pub mod dls;
mod error;
mod fk;
mod forward_dynamics;
mod inertia;
mod integrate;
mod jacobian;
pub mod lanes;
mod mass_matrix;
mod math;
mod model;
mod name;
pub mod placement;
mod rnea;
pub mod robots;
pub mod se3;
#[cfg(feature = "serde")]
pub mod serde_f64;
#[cfg(feature = "serde")]
mod serde_impl;
#[cfg(feature = "serde")]
pub mod serde_rows;
pub mod so3;
pub mod tolerance;

pub use data::{Data, JacobianView, MassMatrixView};
pub use error::{Error, Result, first_non_finite};
pub use inertia::SpatialInertia;
pub use model::{
    Frame, Joint, JointKind, JointLimits, Link, MAX_DOF, MAX_FRAMES, MAX_JOINTS, Mimic, Model, check_inertia,
    triangle_excess,
};
pub use name::Name;
pub use rnea::Environment;
pub use se3::{Pose, Twist, Wrench};
