//! The output files of `poe plan` and `poe simulate` (-o FILE.mcap, --csv FILE, --report
//! FILE.svg) and the obstacle file they draw (--obstacles FILE).
//!
//! The output paths are checked before any work is done (their directory exists, they are not
//! directories, no two name the same file), so a typo costs no planning time. Files are written
//! only after the command succeeded, each atomically (a temporary file renamed into place); if
//! one of them still fails, the ones this run already wrote are removed again, so a failed run
//! leaves none of its outputs behind.

use crate::cli::Context;
use crate::output::{Failed, json_num};
use crate::progress::Spinner;
use crate::report::{self, Figure};
use crate::robot::Robot;
use crate::transaction::Transaction;
use anyhow::{Result, anyhow, bail};
use clap::Args;
use poe_ik::collision::Scene;
use poe_ik::plan::Plan;
use poe_io::mcap::McapError;
use poe_io::mcap::McapMeta;
use poe_io::mcap::write_plan_to;
use serde_json::{Map, Value, json};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// MCAP header library of the files the CLI writes.
pub const LIBRARY: &str = concat!("poe-cli/", env!("CARGO_PKG_VERSION"));

/// The topics of an MCAP file, for `--help` (the layout is documented in `poe_io::mcap`).
#[macro_export]
macro_rules! mcap_help {
    () => {
        "\n\nMCAP file (-o FILE.mcap): layout poe-mcap/1, zstd-compressed chunks, header library
poe-cli/<version>; log time = trajectory time (t = 0 s is log time 0). Topics:
  /joint_states       sensor_msgs/msg/JointState (ros2msg/cdr), one per sample: name, position,
                      velocity, effort = τ; header.stamp = t
  /joint_trajectory   trajectory_msgs/msg/JointTrajectory (ros2msg/cdr), once: every sample as a
                      point, to replay on a robot
  /robot_description  std_msgs/msg/String (ros2msg/cdr), once: the URDF
  /tf                 foxglove.FrameTransforms (jsonschema/json), one per sample: world → base →
                      each link → the tool, so Foxglove's 3D panel shows the arm moving
  /tool_pose          foxglove.PoseInFrame (jsonschema/json), one per sample: the tool pose reached
  /desired_path       foxglove.PosesInFrame (jsonschema/json), once: the desired tool path
  /obstacles          foxglove.SceneUpdate (jsonschema/json), once, with --obstacles
  /robot_geometry     foxglove.SceneUpdate (jsonschema/json), once: the link collision shapes,
                      frame-locked on the /tf link frames (the arm, even without meshes)
  /clearance          poe.Clearance (jsonschema/json), one per sample, with --obstacles: the
                      distance to the nearest obstacle, the margin, the closest pair of points
  /closest_pair       foxglove.SceneUpdate (jsonschema/json), one per sample, with --obstacles:
                      the closest pair as a line labelled with its distance
The JSON schemas are Foxglove's official files, embedded unchanged; the URDF has <visual> and
<collision> elements. A Foxglove layout for these topics: assets/foxglove/poe-plan.json.
Attachment robot.urdf; metadata records 'poe' (robot, method, seed, options = the flags as given,
joint names, samples, dt) and 'metrics' (errors, limits, compute time). `poe inspect FILE.mcap`
prints them."
    };
}

/// The output-file flags.
#[derive(Args, Clone, Debug, Default)]
#[command(next_help_heading = "Output files (written atomically, only on success)")]
pub struct OutputArgs {
    /// Write the trajectory as an MCAP file for Foxglove and ROS 2 tools (topics below); check it
    /// with `poe inspect FILE.mcap`. `-o -` writes it to standard output (not a terminal), and
    /// what poe would print there (text or --json) goes to stderr instead.
    #[arg(short = 'o', long = "out", value_name = "FILE.mcap")]
    pub out: Option<PathBuf>,

    /// Write every sample as CSV: t,q1..qn,qd1..qdn,qdd1..qddn,tau1..taun,x,y,z.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,

    /// Draw the plan as an SVG figure (no fonts needed): top, front and side views of the arm at
    /// the start, the closest approach to an obstacle and the end, with the obstacles, the
    /// desired and achieved tool paths and the closest pair marked with its distance; then joint
    /// angles, velocities, accelerations and torques against their limits, the tool position
    /// error and the clearance over time.
    #[arg(long, value_name = "FILE.svg")]
    pub report: Option<PathBuf>,

    /// Write a self-contained HTML page that animates the plan in 3D (the arm, the obstacles,
    /// the tool paths, the clearance) with plots of θ, θ̇, τ: the page `poe view FILE.mcap`
    /// makes of the -o file, made here without one.
    #[arg(long, value_name = "FILE.html")]
    pub html: Option<PathBuf>,
}

/// What goes into the output files.
pub struct Artifacts<'a> {
    pub robot: &'a Robot,
    pub plan: &'a Plan,
    /// Obstacles for `/obstacles`.
    pub scene: Option<&'a Scene>,
    pub meta: McapMeta,
    /// Minimum clearance per sample [m], for the report (SI-PoE).
    pub clearance: Option<&'a [f64]>,
    /// The report's title line.
    pub title: String,
}

/// What was written: lines for the text output and an object for JSON.
#[derive(Debug, Default)]
pub struct Written {
    pub lines: Vec<String>,
    pub json: Value,
}

impl OutputArgs {
    fn files(&self) -> impl Iterator<Item = (&'static str, &PathBuf)> {
        [("-o", &self.out), ("--csv", &self.csv), ("--report", &self.report), ("--html", &self.html)]
            .into_iter()
            .filter_map(|(flag, p)| p.as_ref().map(|p| (flag, p)))
    }

    /// Checks the output paths before any work: each names a file (not a directory) in an
    /// existing directory, and no two name the same file.
    ///
    /// # Errors
    /// Bad input, naming the flag and the path.
    pub fn check(&self, inputs: &[(&str, Option<&Path>)]) -> Result<()> {
        let mut seen: Vec<(&str, PathBuf)> = Vec::new();
        for (flag, path) in self.files() {
            if crate::transaction::is_stdout(path) {
                if flag != "-o" {
                    bail!("{flag} -: only -o can write to standard output; give {flag} a file name");
                }
                if std::io::IsTerminal::is_terminal(&std::io::stdout()) {
                    bail!(
                        "-o -: standard output is a terminal; redirect it to a file or a pipe (e.g. -o - | mcap info -)"
                    );
                }
                continue;
            }
            let Some(name) = path.file_name() else {
                bail!("{flag} {}: not a file name", path.display());
            };
            // Path drops a trailing '/': "x.csv/" names a directory, not a file.
            if path.as_os_str().as_encoded_bytes().ends_with(b"/") {
                bail!("{flag} {}: ends with '/', which names a directory, not a file", path.display());
            }
            if path.is_dir() {
                bail!("{flag} {}: is a directory, not a file", path.display());
            }
            let dir = match path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            if !dir.is_dir() {
                bail!(
                    "{flag} {}: cannot write the file: the directory {} does not exist",
                    path.display(),
                    dir.display()
                );
            }
            if let Err(e) = writable(dir) {
                bail!("{flag} {}: cannot write in the directory {}: {e}", path.display(), dir.display());
            }
            let key = fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf()).join(name);
            if let Some((other, _)) = seen.iter().find(|(_, k)| *k == key) {
                bail!("{other} and {flag} name the same file {}", path.display());
            }
            for (input_flag, input) in inputs.iter().filter_map(|(f, p)| p.map(|p| (f, p))) {
                if same_file(path, input) {
                    bail!("{flag} {}: is the {input_flag} file; writing it would destroy the input", path.display());
                }
            }
            seen.push((flag, key));
        }
        Ok(())
    }

    /// Whether any output file was asked for.
    pub fn any(&self) -> bool {
        self.files().next().is_some()
    }

    /// Whether the MCAP goes to standard output (`-o -`), so the report must not.
    pub fn to_stdout(&self) -> bool {
        self.out.as_deref().is_some_and(crate::transaction::is_stdout)
    }

    /// What [`OutputArgs::write`] reports when no file was asked for.
    pub fn nothing_written(&self) -> Written {
        Written { lines: Vec::new(), json: self.json(None, None) }
    }

    /// Writes the requested files; on any failure removes the ones already written by this call.
    ///
    /// # Errors
    /// [`Failed`] if the plan cannot be stored (not finite, inconsistent), bad input (exit code 2)
    /// if a file cannot be written; the message names the flag and the file.
    pub fn write(&self, ctx: &Context, a: &Artifacts) -> Result<Written> {
        if !self.any() {
            return Ok(self.nothing_written());
        }
        let _spinner = Spinner::start(ctx, "writing the output files");
        // Render first: nothing is on disk yet if that fails.
        let svg = match &self.report {
            Some(_) => Some(report::svg(&Figure {
                title: a.title.clone(),
                robot: a.robot,
                plan: a.plan,
                scene: a.scene,
                clearance: a.clearance.map(|c| (c, a.scene.map_or(0.0, |s| s.margin))),
            })?),
            None => None,
        };
        // The page is made from the plan file's bytes, as `poe view` makes it from the file.
        let html = match &self.html {
            Some(path) => {
                let bytes = poe_io::mcap::plan_bytes(path, &a.robot.model, a.plan, a.scene, &a.meta)
                    .map_err(mcap_write_error)?;
                Some(poe_io::view::html_of_bytes(&bytes, path).map_err(|e| Failed::new(format!("--html: {e}")))?)
            }
            None => None,
        };
        // Stage every file, then move them all into place: a failure anywhere leaves every file
        // that was there before as it was (crate::transaction).
        let mut tx = Transaction::default();
        let mut lines = Vec::new();
        let mut mcap = None;
        if let Some(path) = &self.out {
            tx.stage("-o", path, |f| {
                mcap =
                    Some(write_plan_to(f, path, &a.robot.model, a.plan, a.scene, &a.meta).map_err(mcap_write_error)?);
                Ok(())
            })?;
        }
        if let Some(path) = &self.csv {
            tx.stage("--csv", path, |f| write_synced("--csv", path, f, |w| poe_io::csv::write_plan(a.plan, w)))?;
        }
        if let (Some(path), Some(svg)) = (&self.report, &svg) {
            tx.stage("--report", path, |f| write_synced("--report", path, f, |w| w.write_all(svg.as_bytes())))?;
        }
        if let (Some(path), Some(html)) = (&self.html, &html) {
            tx.stage("--html", path, |f| write_synced("--html", path, f, |w| w.write_all(html.as_bytes())))?;
        }
        tx.commit()?;
        if let (Some(path), Some(w)) = (&self.out, &mcap) {
            let to = if self.to_stdout() { "standard output".to_string() } else { path.display().to_string() };
            lines.push(format!("MCAP written to {to} ({} bytes, {} messages)", w.bytes, w.messages));
        }
        if let Some(path) = &self.csv {
            lines.push(format!("CSV written to {}", path.display()));
        }
        if let (Some(path), Some(svg)) = (&self.report, &svg) {
            lines.push(format!("Report written to {} ({} bytes)", path.display(), svg.len()));
        }
        if let (Some(path), Some(html)) = (&self.html, &html) {
            lines.push(format!("Page written to {} ({} bytes)", path.display(), html.len()));
        }
        let mut json = self.json(mcap.map(|w| (w.bytes, w.messages)), svg.as_ref().map(String::len));
        json["html_bytes"] = json!(html.as_ref().map(String::len));
        Ok(Written { lines, json })
    }

    /// `{"mcap": path or null, "mcap_bytes", "mcap_messages", "csv", "report", "report_bytes",
    /// "html", "html_bytes"}`.
    fn json(&self, mcap: Option<(u64, u64)>, svg: Option<usize>) -> Value {
        let path = |p: &Option<PathBuf>| p.as_ref().map_or(Value::Null, |p| Value::from(p.display().to_string()));
        json!({
            "mcap": path(&self.out),
            "mcap_bytes": mcap.map(|m| m.0),
            "mcap_messages": mcap.map(|m| m.1),
            "csv": path(&self.csv),
            "report": path(&self.report),
            "report_bytes": svg,
            "html": path(&self.html),
            "html_bytes": null,
        })
    }
}

/// Whether this process may create files in `dir` (access(2) with W_OK | X_OK: a read-only file
/// system or a directory without write permission says so before planning, in the OS's words).
fn writable(dir: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes()).map_err(std::io::Error::other)?;
    // SAFETY: `c` is a valid NUL-terminated path for the duration of the call.
    if unsafe { libc::access(c.as_ptr(), libc::W_OK | libc::X_OK) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Whether `a` and `b` are the same file: the same device and inode (after following links), or
/// the same canonical path.
pub(crate) fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if let (Ok(x), Ok(y)) = (fs::metadata(a), fs::metadata(b)) {
        return x.dev() == y.dev() && x.ino() == y.ino();
    }
    matches!((fs::canonicalize(a), fs::canonicalize(b)), (Ok(x), Ok(y)) if x == y)
}

/// Fills `file` through a buffer and syncs it; the error names the flag and the file.
fn write_synced(
    flag: &str,
    path: &Path,
    file: fs::File,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let result = (|| -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(file);
        write(&mut w)?;
        w.into_inner().map_err(std::io::IntoInnerError::into_error)?.sync_all()
    })();
    result.map_err(|e| anyhow!("{flag} {}: cannot write the file: {e}", path.display()))
}

fn mcap_write_error(e: McapError) -> anyhow::Error {
    match e {
        McapError::InvalidPlan { .. } => Failed::new(format!("-o: {e}")).into(),
        e => anyhow!("-o: {e}"),
    }
}

/// Reads and checks `--obstacles FILE`.
///
/// # Errors
/// Bad input: the file cannot be read or is not a valid obstacle file (the message names the
/// file, the obstacle and the field, with a did-you-mean for unknown keys).
pub fn load_obstacles(path: Option<&Path>) -> Result<Option<Scene>> {
    let Some(path) = path else { return Ok(None) };
    poe_io::obstacles::read(path).map(Some).map_err(|e| anyhow!("--obstacles: {}", e.0))
}

/// `key` = `value` into `options` when the flag was given.
pub fn put(options: &mut Map<String, Value>, key: &str, value: Option<Value>) {
    if let Some(v) = value {
        options.insert(key.to_string(), v);
    }
}

/// A path as a JSON string.
pub fn path_value(p: &Option<PathBuf>) -> Option<Value> {
    p.as_ref().map(|p| Value::from(p.display().to_string()))
}

/// Numbers as a JSON array.
pub fn numbers(xs: &[f64]) -> Value {
    Value::Array(xs.iter().map(|x| json_num(*x)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outputs(out: Option<&Path>, csv: Option<&Path>, report: Option<&Path>) -> OutputArgs {
        OutputArgs {
            out: out.map(Path::to_path_buf),
            csv: csv.map(Path::to_path_buf),
            report: report.map(Path::to_path_buf),
            html: None,
        }
    }

    #[test]
    fn output_paths_are_checked_before_the_work() {
        let dir = std::env::temp_dir().join(format!("poe-cli-artifacts-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        assert!(outputs(Some(&dir.join("a.mcap")), Some(&dir.join("a.csv")), None).check(&[]).is_ok());
        assert!(OutputArgs::default().check(&[]).is_ok());
        let e = outputs(Some(&dir.join("no/such/a.mcap")), None, None).check(&[]).unwrap_err().to_string();
        assert!(e.starts_with("-o ") && e.contains("does not exist"), "{e}");
        let e = outputs(None, None, Some(&dir)).check(&[]).unwrap_err().to_string();
        assert!(e.starts_with("--report ") && e.contains("is a directory"), "{e}");
        let e = outputs(Some(&dir.join("x")), Some(&dir.join("x")), None).check(&[]).unwrap_err().to_string();
        assert!(e.contains("-o and --csv name the same file"), "{e}");
        let e = outputs(None, Some(Path::new("/")), None).check(&[]).unwrap_err().to_string();
        assert!(e.starts_with("--csv /"), "{e}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
