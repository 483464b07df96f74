//! Fleets of plans (#21): random task sets ([`generate`]) and many plans on all local cores
//! ([`run`]). The task file (JSONL), the output directory and the CLI's `poe batch` and the
//! wheel's `poe_py.batch` are in `poe-io` and the faces; this folder is the algorithms.

pub mod generate;
pub mod run;

pub use generate::{GenerateError, GenerateOptions, GeneratedPath, GeneratedTask, generate};
pub use run::{BatchTask, Outcome, RunError, RunOptions, Status, classify, plan_one, run};
