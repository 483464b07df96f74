//! `poe`: Product-of-Exponentials kinematics and dynamics of serial robot arms on the command
//! line. This file only parses the command line, runs the chosen command and turns the outcome
//! into an exit code; it is the only place that sets one.
//!
//! Exit codes: 0 on success (and for `--help` / `--version`); 1 when a command ran but could not
//! do its job (IK did not converge, planning or the simulation failed: an
//! [`output::Failed`] error, whose message names the sample and the residual) or stdout could
//! not be written; 2 for any bad input (clap usage errors, malformed numbers, wrong vector
//! lengths, unreadable or invalid URDF, path and obstacle files, methods that are not available,
//! output files that cannot be written, files that `poe inspect` cannot read).

mod args;
mod artifacts;
mod cli;
mod commands;
mod defaults;
mod output;
mod progress;
mod report;
mod report_views;
mod robot;
mod task;
mod timing;
mod transaction;
mod usage_error;

use clap::{CommandFactory, Parser};
use output::{Failed, Report};
use std::io::{self, Write};
use std::process::ExitCode;

/// Exit code for every kind of bad input, the same as clap's usage errors.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code when a command ran but failed (IK, planning, simulation).
const EXIT_FAILED: u8 = 1;
/// Exit code when the output could not be written (other than a closed pipe).
const EXIT_IO: u8 = 1;

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // `--help` and `--version` also come through here, on stdout with exit code 0; usage
            // errors get poe's one-line format.
            let command = cli::Cli::command();
            let names: Vec<&str> = command.get_subcommands().map(|c| c.get_name()).filter(|n| *n != "help").collect();
            let given = std::env::args().skip(1).find(|a| names.contains(&a.as_str()));
            match usage_error::one_line(&e, &names, given.as_deref()) {
                None => {
                    let _ = e.print();
                    return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(EXIT_BAD_INPUT));
                }
                Some(message) => {
                    let _ = writeln!(io::stderr(), "{message}");
                    return ExitCode::from(EXIT_BAD_INPUT);
                }
            }
        }
    };
    let ctx = cli.context();
    match commands::dispatch(&ctx, cli.command) {
        Ok(report) => ExitCode::from(print(&report, ctx.quiet)),
        Err(e) => match e.downcast::<Failed>() {
            Ok(failed) => {
                // What the command still has to say (e.g. the best IK solution as JSON), then why
                // it failed.
                let _ = print(&failed.report, ctx.quiet);
                let _ = writeln!(io::stderr(), "error: {}", failed.message);
                ExitCode::from(EXIT_FAILED)
            }
            Err(e) => {
                let _ = writeln!(io::stderr(), "error: {e:#}");
                ExitCode::from(EXIT_BAD_INPUT)
            }
        },
    }
}

/// Prints the warnings and (unless `quiet`) the notes on stderr and the output on stdout; returns
/// the exit code.
fn print(report: &Report, quiet: bool) -> u8 {
    let mut stderr = io::stderr().lock();
    for warning in &report.warnings {
        let _ = writeln!(stderr, "warning: {warning}");
    }
    for note in report.notes.iter().filter(|_| !quiet) {
        let _ = writeln!(stderr, "note: {note}");
    }
    if report.stdout_taken {
        let _ = stderr.write_all(report.stdout.as_bytes());
        return 0;
    }
    let mut stdout = io::stdout().lock();
    match stdout.write_all(report.stdout.as_bytes()).and_then(|()| stdout.flush()) {
        Ok(()) => 0,
        // `poe model | head` closes the pipe early; that is not an error.
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => 0,
        Err(e) => {
            let _ = writeln!(stderr, "error: cannot write the output: {e}");
            EXIT_IO
        }
    }
}
