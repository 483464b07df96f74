//! `Robot.from_urdf` / `from_urdf_str`: keyword arguments → `poe_io::robot::LoadOptions`, and
//! the load (conversion only: the loading is poe-io's).

use super::Robot;
use crate::errors::{self, guard};
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The load options of the keyword arguments.
pub fn options(lock: Option<BTreeMap<String, f64>>, package_paths: Option<Vec<PathBuf>>) -> poe_io::robot::LoadOptions {
    poe_io::robot::LoadOptions {
        lock: lock.unwrap_or_default().into_iter().collect(),
        package_paths: package_paths.unwrap_or_default(),
    }
}

/// A URDF file, read with the GIL released.
pub fn from_file(
    py: Python<'_>,
    path: &Path,
    base: Option<&str>,
    tip: Option<&str>,
    options: poe_io::robot::LoadOptions,
) -> PyResult<Robot> {
    guard(|| {
        let r = py
            .detach(|| poe_io::robot::load_urdf_file_with(path, base, tip, &options))
            .map_err(|e| errors::urdf(&e))?;
        Ok(Robot::new(r))
    })
}

/// URDF text.
pub fn from_text(
    text: &str,
    base: Option<&str>,
    tip: Option<&str>,
    options: poe_io::robot::LoadOptions,
) -> PyResult<Robot> {
    guard(|| {
        let r = poe_io::robot::load_urdf_str_with(text, base, tip, &options).map_err(|e| errors::urdf(&e))?;
        Ok(Robot::new(r))
    })
}
