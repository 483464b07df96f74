//! `poe view FILE.mcap -o plan.html`: one self-contained HTML page that animates a plan in 3D
//! (three.js r111, inlined) with plots of θ, θ̇ and τ beside it.
//!
//! The page is made from the plan file alone, so whatever it draws is in the file: the link
//! poses from `/tf`, the link shapes from `/robot_geometry` (in the link frames of `/tf`), the
//! obstacles from `/obstacles`, the desired tool path from `/desired_path`, the tool path from
//! `/tool_pose`, the clearance and the closest pair from `/clearance`, θ, θ̇, τ from
//! `/joint_states`, and the joint limits from the `robot.urdf` attachment. [`view_data`] gathers
//! them into one JSON object (`POE_DATA`, layout [`FORMAT`]); [`render_html`] puts it into the
//! page with the vendored scripts (`crates/poe-io/vendor/three`, MIT). The page loads nothing
//! at view time.
//!
//! **Decimation.** A plan of more than [`MAX_FRAMES`] samples is shown at [`MAX_FRAMES`] samples
//! spread evenly over it (the first and the last included); the desired path keeps up to
//! [`MAX_PATH_POINTS`] points.

mod data;

pub use data::view_data;

use crate::mcap::McapError;
use serde_json::Value;
use std::path::Path;

/// Most animation frames a page holds (samples beyond are decimated evenly).
pub const MAX_FRAMES: usize = 600;
/// Most points of the desired tool path drawn.
pub const MAX_PATH_POINTS: usize = 4000;
/// The layout of `POE_DATA`.
pub const FORMAT: &str = "poe-view/1";

const PAGE: &str = include_str!("page.html");
const STYLE: &str = include_str!("viewer.css");
const VIEWER: &str = include_str!("viewer.js");
const THREE: &str = include_str!("../../vendor/three/three.min.js");
const ORBIT: &str = include_str!("../../vendor/three/OrbitControls.js");

/// Text safe inside an HTML element.
fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The page for `data` (from [`view_data`]): the template with the style, the scripts and
/// `const POE_DATA = …;` in place of its placeholder lines.
pub fn render_html(data: &Value) -> String {
    let title = data.get("title").and_then(Value::as_str).unwrap_or("poe plan");
    // `</` could close the script element early; `<\/` is the same JSON string.
    let json = serde_json::to_string(data).unwrap_or_else(|_| "null".to_string()).replace("</", "<\\/");
    let mut out = String::with_capacity(PAGE.len() + THREE.len() + ORBIT.len() + VIEWER.len() + json.len() + 64);
    for line in PAGE.split_inclusive('\n') {
        match line.trim() {
            "/*POE:STYLE*/" => out.push_str(STYLE),
            "/*POE:THREE*/" => out.push_str(THREE),
            "/*POE:ORBIT*/" => out.push_str(ORBIT),
            "/*POE:VIEWER*/" => out.push_str(VIEWER),
            "/*POE:DATA*/" => {
                out.push_str("const POE_DATA = ");
                out.push_str(&json);
                out.push(';');
            }
            _ => {
                out.push_str(&line.replace("{{TITLE}}", &html_escape(title)));
                continue;
            }
        }
        out.push('\n');
    }
    out
}

/// The page of the plan file held in `buf` (`origin` names it in messages).
///
/// # Errors
/// As [`view_data`].
pub fn html_of_bytes(buf: &[u8], origin: &Path) -> Result<String, McapError> {
    Ok(render_html(&view_data(buf, origin)?))
}

/// Writes `html` to `path` atomically: a temporary file beside it, synced, then renamed over it;
/// on error nothing is left at `path` (an existing file is kept) and the temporary file is
/// removed.
///
/// # Errors
/// [`McapError::Write`] naming the file and the OS reason.
pub fn write_html(path: &Path, html: &str) -> Result<(), McapError> {
    use std::io::Write;
    let fail = |message: String| McapError::Write { path: path.to_path_buf(), message };
    let name = path.file_name().ok_or_else(|| fail("the path has no file name".to_string()))?;
    let mut tmp_name = name.to_os_string();
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(html.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(e.to_string())
    })
}
