//! One module per subcommand, each with its clap `Args` struct and a `dispatch`.

pub mod batch;
pub mod dynamics;
pub mod fk;
pub mod ik;
pub mod inspect;
pub mod jacobian;
pub mod model;
pub mod plan;
pub mod plan_view;
pub mod retime;
pub mod simulate;
pub mod tasks;
pub mod view;

use crate::cli::{Command, Context};
use crate::output::Report;
use anyhow::Result;

/// Runs `command`; returns what to print, or the error to report: an [`crate::output::Failed`]
/// when the command ran but failed (exit code 1), anything else for bad input (exit code 2).
pub fn dispatch(ctx: &Context, command: Command) -> Result<Report> {
    match command {
        Command::Model(cmd) => model::dispatch(ctx, &cmd),
        Command::Fk(cmd) => fk::dispatch(ctx, &cmd),
        Command::Jacobian(cmd) => jacobian::dispatch(ctx, &cmd),
        Command::Dynamics(cmd) => dynamics::dispatch(ctx, &cmd),
        Command::Ik(cmd) => ik::dispatch(ctx, &cmd),
        Command::Plan(cmd) => plan::dispatch(ctx, &cmd),
        Command::Retime(cmd) => retime::dispatch(ctx, &cmd),
        Command::Simulate(cmd) => simulate::dispatch(ctx, &cmd),
        Command::Inspect(cmd) => inspect::dispatch(ctx, &cmd),
        Command::View(cmd) => view::dispatch(ctx, &cmd),
        Command::Tasks(cmd) => tasks::dispatch(ctx, &cmd),
        Command::Batch(cmd) => batch::dispatch(ctx, &cmd),
    }
}

/// Maps a poe-core error (only size or finiteness problems can reach here, since the CLI checks
/// its inputs first) into an error that names the command: a non-finite *result* from finite
/// inputs means the command ran and could not give an answer (exit code 1, #14 item 3), anything
/// else is bad input (exit code 2).
pub(crate) fn core_error(what: &str, e: poe_core::Error) -> anyhow::Error {
    match e {
        poe_core::Error::NonFiniteResult { .. } => crate::output::Failed::new(format!("{what}: {e}")).into(),
        e => anyhow::anyhow!("{what}: {e}"),
    }
}
