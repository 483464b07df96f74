//! `view()`: the HTML page of a plan file, as `poe view FILE.mcap -o FILE.html`.

use crate::errors::{self, guard};
use poe_io::mcap::McapError;
use pyo3::exceptions::PyIOError;
use pyo3::prelude::*;
use std::path::PathBuf;

/// Writes the self-contained HTML page of the plan file `mcap_path` (from `Plan.to_mcap`,
/// `poe plan -o` or `poe simulate -o`) to `html_path`, atomically, as `poe view` does: the arm
/// animated in 3D among the obstacles with the tool paths and the clearance, and plots of θ,
/// θ̇, τ with their limits; everything drawn comes from the file. Returns the page's size in
/// bytes. Raises OSError when a file cannot be read or written, InvalidInputError for a file
/// that is not a poe plan file (not MCAP, truncated, damaged, or missing a channel).
#[pyfunction]
pub fn view(py: Python<'_>, mcap_path: PathBuf, html_path: PathBuf) -> PyResult<usize> {
    guard(|| {
        py.detach(|| -> Result<usize, McapError> {
            let buf = poe_io::mcap::read_file(&mcap_path)?;
            let html = poe_io::view::html_of_bytes(&buf, &mcap_path)?;
            poe_io::view::write_html(&html_path, &html)?;
            Ok(html.len())
        })
        .map_err(|e| match e {
            McapError::Read { .. } | McapError::Write { .. } => PyIOError::new_err(e.to_string()),
            _ => errors::invalid_input(e.to_string()),
        })
    })
}
