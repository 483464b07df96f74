//! # poe-io
//!
//! The file formats that the `poe` CLI and the `poe_py` wheel share, written once:
//!
//! - [`urdf`]: a serial chain from a URDF file into a PoE [`poe_core::Model`] (and back out), with
//!   the links' `<collision>` elements as a [`poe_ik::collision::RobotGeometry`];
//! - [`task`]: the path file (TOML) into a [`poe_ik::path::task::Task`];
//! - [`obstacles`]: the obstacle file (TOML) into a [`poe_ik::collision::Scene`];
//! - [`mcap`]: plan files for Foxglove and ROS 2, written atomically, and their readers and text
//!   summary (`poe inspect`);
//! - [`csv`]: the plan as CSV;
//! - [`toml_error`]: one-line TOML messages with line and column, and did-you-mean hints;
//! - [`input`]: bounded reading of every input file (size caps, no devices, XML depth);
//! - [`robot`]: a [`poe_ik::Robot`] from a URDF, with its collision geometry (or a noted
//!   capsule fallback).
//!
//! Everything here allocates and touches files; the algorithms in `poe-ik` and the math in
//! `poe-core` do neither, so an embedded user of the IK crate compiles no TOML, MCAP or zstd code.

pub mod batch;
pub mod csv;
pub mod input;
pub mod mcap;
pub mod mesh;
pub mod obstacles;
pub mod robot;
pub mod shapes;
pub mod task;
pub mod toml_error;
pub mod urdf;
pub mod view;
