//! `Robot.from_urdf` / `from_urdf_str`: keyword arguments → `poe_io::robot::LoadOptions`, and
//! the load (conversion only: the loading is poe-io's).

use super::Robot;
use crate::errors::{self, guard};
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The load options of the keyword arguments.
pub fn options(
    lock: Option<BTreeMap<String, f64>>,
    package_paths: Option<Vec<PathBuf>>,
    srdf: Option<PathBuf>,
) -> poe_io::robot::LoadOptions {
    poe_io::robot::LoadOptions {
        lock: lock.unwrap_or_default().into_iter().collect(),
        package_paths: package_paths.unwrap_or_default(),
        srdf,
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

/// `Robot.shapes()`: the library's listing, as Python dicts (through JSON).
pub fn shapes<'py>(py: Python<'py>, robot: &poe_ik::Robot) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(&poe_io::shapes::shapes(robot)).unwrap_or_else(|_| "[]".into());
    py.import("json")?.call_method1("loads", (text,))
}

/// `Robot.shape_hull(i)`: a hull part's vertices and face planes in {s} at θ = 0.
pub fn shape_hull<'py>(
    py: Python<'py>,
    robot: &poe_ik::Robot,
    i: usize,
) -> PyResult<Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>> {
    let Some(part) = robot.geometry.parts.get(i) else {
        return Err(pyo3::exceptions::PyIndexError::new_err(format!("part {i} of {}", robot.geometry.parts.len())));
    };
    let poe_ik::collision::PartShape::ConvexHull { vertices } = &part.shape else { return Ok(None) };
    let world: Vec<nalgebra::Vector3<f64>> = vertices.iter().map(|v| part.home.transform_point(v)).collect();
    let v: Vec<Vec<f64>> = world.iter().map(|p| vec![p.x, p.y, p.z]).collect();
    let planes: Vec<Vec<f64>> = poe_io::shapes::hull_planes(&world).iter().map(|p| p.to_vec()).collect();
    let np = py.import("numpy")?;
    Ok(Some((np.call_method1("array", (v,))?, np.call_method1("array", (planes,))?)))
}
