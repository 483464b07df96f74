//! `poe view`: the HTML page of a plan file (`poe_io::view`).

use crate::cli::Context;
use crate::output::Report;
use crate::transaction::Transaction;
use anyhow::{Result, anyhow, bail};
use clap::Args;
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;

/// Write a plan file as one self-contained HTML page that animates it in 3D
///
/// The page shows the arm's link shapes moving among the obstacles, the desired and the actual
/// tool path, the clearance (the arm shaded from green to red as it nears the margin, and the
/// closest pair of points with its distance), with play/pause (space), a time slider and camera
/// orbit (drag to turn, scroll to zoom, right-drag to pan), and plots of θ, θ̇ and τ with their
/// limits beside it. It needs no network: three.js r111 is inlined (MIT, vendored from
/// Debian's libjs-three), and everything it draws is read from FILE.mcap (the /tf link frames,
/// /robot_geometry, /obstacles, /desired_path, /tool_pose, /clearance, /joint_states and the
/// robot.urdf's limits). Plans of more than 600 samples are shown at 600 samples spread evenly
/// over them. Open the page with `#t=end` (or `#t=1.5`) after its name to start paused at that
/// time.
///
/// The file is verified as `poe inspect` does before anything is read; a file that is not a
/// poe plan file gives exit code 2 and nothing is written. The page is written atomically.
///
/// JSON: {"file", "html", "html_bytes", "samples", "frames"}.
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  poe plan -o plan.mcap && poe view plan.mcap -o plan.html\n  \
poe plan --path assets/paths/bezier_demo.toml --html plan.html")]
pub struct ViewCommand {
    /// The MCAP plan file (from `poe plan -o`, `poe simulate -o` or the wheel's `Plan.to_mcap`).
    #[arg(value_name = "FILE.mcap")]
    pub file: PathBuf,

    /// The HTML file to write.
    #[arg(short = 'o', long = "out", value_name = "FILE.html")]
    pub out: PathBuf,
}

pub fn dispatch(ctx: &Context, cmd: &ViewCommand) -> Result<Report> {
    if crate::transaction::is_stdout(&cmd.out) {
        bail!("-o -: give the page a file name");
    }
    if crate::artifacts::same_file(&cmd.out, &cmd.file) {
        bail!("-o {}: is the plan file; writing it would destroy the input", cmd.out.display());
    }
    if cmd.out.is_dir() {
        bail!("-o {}: is a directory, not a file", cmd.out.display());
    }
    let buf = poe_io::mcap::read_file(&cmd.file).map_err(|e| anyhow!("{e}"))?;
    let data = poe_io::view::view_data(&buf, &cmd.file).map_err(|e| anyhow!("{e}"))?;
    let html = poe_io::view::render_html(&data);
    let mut tx = Transaction::default();
    tx.stage("-o", &cmd.out, |mut f| {
        f.write_all(html.as_bytes()).and_then(|()| f.sync_all()).map_err(|e| anyhow!("-o {}: {e}", cmd.out.display()))
    })?;
    tx.commit()?;
    let samples = data["samples"].as_u64().unwrap_or(0);
    let frames = data["t"].as_array().map_or(0, Vec::len);
    let line = format!("Page written to {} ({} bytes; {frames} of {samples} samples)", cmd.out.display(), html.len());
    Ok(Report::new(
        ctx.json,
        || format!("{line}\n"),
        || {
            json!({"file": cmd.file.display().to_string(), "html": cmd.out.display().to_string(),
                "html_bytes": html.len(), "samples": samples, "frames": frames})
        },
        Vec::new(),
    ))
}
