//! Progress on stderr for the steps that can take over a second (planning, simulating, writing
//! the output files).
//!
//! The planners and the simulation run as one library call each, so what is shown is a spinner
//! with the step's name and the elapsed time, not a bar. It draws only when stderr is a terminal
//! (indicatif's stderr target is hidden otherwise, so a redirected run or CI log gets nothing),
//! never with `-q/--quiet`, and it is cleared before anything is printed: stdout (text or
//! `--json`) never sees it.

use crate::cli::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::time::Duration;

/// How often the spinner redraws.
const TICK: Duration = Duration::from_millis(120);

/// A spinner on stderr, cleared when dropped.
pub struct Spinner {
    bar: ProgressBar,
}

impl Spinner {
    /// Starts a spinner showing `message`, or a hidden one with `-q` (and, by indicatif, when
    /// stderr is not a terminal).
    pub fn start(ctx: &Context, message: &str) -> Spinner {
        let target = if ctx.quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        let bar = ProgressBar::with_draw_target(None, target);
        if !bar.is_hidden() {
            if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} ({elapsed})") {
                bar.set_style(style);
            }
            bar.set_message(message.to_string());
            bar.enable_steady_tick(TICK);
        }
        Spinner { bar }
    }

    /// Whether it draws anything (false with `-q` or when stderr is not a terminal).
    #[cfg(test)]
    pub fn is_visible(&self) -> bool {
        !self.bar.is_hidden()
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// A bar over a known number of steps (DQN-IK's waypoints), hidden like the spinner.
pub struct Bar {
    bar: ProgressBar,
}

impl Bar {
    /// Starts a bar of `len` steps labelled `message`.
    pub fn start(ctx: &Context, len: u64, message: &str) -> Bar {
        let target = if ctx.quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        let bar = ProgressBar::with_draw_target(Some(len), target);
        if !bar.is_hidden() {
            if let Ok(style) = ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed})") {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix(message.to_string());
            bar.enable_steady_tick(TICK);
        }
        Bar { bar }
    }

    /// Moves to step `pos` with a status message.
    pub fn set(&self, pos: u64, message: String) {
        if !self.bar.is_hidden() {
            self.bar.set_position(pos);
            self.bar.set_message(message);
        }
    }

    /// Whether it draws anything.
    #[cfg(test)]
    pub fn is_visible(&self) -> bool {
        !self.bar.is_hidden()
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// Runs `f` with a spinner showing `message`.
pub fn run<T>(ctx: &Context, message: &str, f: impl FnOnce() -> T) -> T {
    let _spinner = Spinner::start(ctx, message);
    f()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quiet_hides_the_spinner() {
        let ctx = Context { json: false, quiet: true };
        assert!(!Spinner::start(&ctx, "planning").is_visible());
        assert_eq!(run(&ctx, "planning", || 42), 42);
        let bar = Bar::start(&ctx, 10, "dqn");
        bar.set(3, "fitness 0.004".into());
        assert!(!bar.is_visible());
    }
}
