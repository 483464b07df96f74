//! `poe`: Product-of-Exponentials kinematics and dynamics of serial robot arms on the command
//! line. This file only parses the command line, runs the chosen command and turns the outcome
//! into an exit code; it is the only place that sets one.
//!
//! Exit codes: 0 on success (and for `--help` / `--version`), 2 for any bad input (clap usage
//! errors, malformed numbers, wrong vector lengths, unreadable or invalid URDF files).

mod args;
mod cli;
mod commands;
mod output;
mod robot;

use clap::Parser;
use std::io::{self, Write};
use std::process::ExitCode;

/// Exit code for every kind of bad input, the same as clap's usage errors.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code when the output could not be written (other than a closed pipe).
const EXIT_IO: u8 = 1;

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // `--help` and `--version` also come through here, on stdout with exit code 0.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(EXIT_BAD_INPUT));
        }
    };
    let report = match commands::dispatch(&cli.context(), cli.command) {
        Ok(report) => report,
        Err(e) => {
            let _ = writeln!(io::stderr(), "error: {e:#}");
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    let mut stderr = io::stderr().lock();
    for note in &report.notes {
        let _ = writeln!(stderr, "note: {note}");
    }
    let mut stdout = io::stdout().lock();
    match stdout.write_all(report.stdout.as_bytes()).and_then(|()| stdout.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        // `poe model | head` closes the pipe early; that is not an error.
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(stderr, "error: cannot write the output: {e}");
            ExitCode::from(EXIT_IO)
        }
    }
}
