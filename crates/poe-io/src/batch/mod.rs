//! `poe batch` and `poe_py.batch`'s files (#21): the task file (JSONL), the output directory
//! (per-task MCAP plans, records and trajectory parts; the summary and the consolidated
//! trajectory table, both Parquet) and resuming a batch.

pub mod outdir;
pub mod parquet;
pub mod session;
pub mod spec;
