//! Mesh URIs → files: `package://PKG/rest`, `file://` and relative paths.

use super::MeshError;
use std::path::{Path, PathBuf};

/// Where a URDF's mesh URIs are resolved from.
#[derive(Debug, Clone, Default)]
pub struct MeshContext {
    /// The URDF's directory (relative paths and the directory-tree search start there); `None`
    /// for URDF text, which uses the working directory instead.
    pub urdf_dir: Option<PathBuf>,
    /// `--package-path DIR` / `package_paths=`: each DIR is a package itself (its directory name
    /// or its package.xml `<name>` is PKG) or contains PKG/.
    pub package_paths: Vec<PathBuf>,
    /// The `ROS_PACKAGE_PATH` entries (colon-separated), searched after `package_paths`.
    pub ros_package_path: Vec<PathBuf>,
}

impl MeshContext {
    /// A context for a URDF in `urdf_dir` (None: the working directory) with `package_paths`,
    /// and `ROS_PACKAGE_PATH` from the environment.
    pub fn new(urdf_dir: Option<PathBuf>, package_paths: Vec<PathBuf>) -> MeshContext {
        let ros = std::env::var_os("ROS_PACKAGE_PATH")
            .map(|v| std::env::split_paths(&v).filter(|p| !p.as_os_str().is_empty()).collect())
            .unwrap_or_default();
        MeshContext { urdf_dir, package_paths, ros_package_path: ros }
    }

    fn base_dir(&self) -> PathBuf {
        match &self.urdf_dir {
            Some(d) if !d.as_os_str().is_empty() => d.clone(),
            _ => std::env::current_dir().unwrap_or_else(|_| PathBuf::from(".")),
        }
    }
}

/// The `<name>` of `dir/package.xml`, if any.
fn package_xml_name(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("package.xml")).ok()?;
    let doc = roxmltree::Document::parse(&text).ok()?;
    let name = doc.root_element().children().find(|n| n.has_tag_name("name"))?.text()?.trim().to_string();
    Some(name)
}

/// Whether `dir` is the package `pkg` (by directory name or package.xml).
fn is_package(dir: &Path, pkg: &str) -> bool {
    dir.file_name().is_some_and(|n| n == pkg) || package_xml_name(dir).is_some_and(|n| n == pkg)
}

/// The file `uri` names.
///
/// `package://PKG/rest` is looked for, in this order, under each `package_paths` entry, then each
/// `ROS_PACKAGE_PATH` entry (a DIR that is PKG gives DIR/rest, else DIR/PKG/rest), then up the
/// URDF's directory tree (each ancestor A, nearest first: A/rest when A is PKG, else A/PKG/rest).
/// `file://PATH` is PATH; any other `scheme://` is refused; a plain path is relative to the
/// URDF's directory (or the working directory for URDF text).
///
/// # Errors
/// [`MeshError::NotFound`] with every candidate tried; [`MeshError::UnsupportedUri`].
pub fn resolve(uri: &str, ctx: &MeshContext) -> Result<PathBuf, MeshError> {
    let mut searched = Vec::new();
    let try_path = |p: PathBuf, searched: &mut Vec<PathBuf>| -> Option<PathBuf> {
        if p.is_file() {
            Some(p)
        } else {
            searched.push(p);
            None
        }
    };
    if let Some(rest) = uri.strip_prefix("package://") {
        let (pkg, rel) = rest.split_once('/').unwrap_or((rest, ""));
        let dirs = ctx.package_paths.iter().chain(ctx.ros_package_path.iter());
        for dir in dirs {
            let cand = if is_package(dir, pkg) { dir.join(rel) } else { dir.join(pkg).join(rel) };
            if let Some(p) = try_path(cand, &mut searched) {
                return Ok(p);
            }
        }
        let base = ctx.base_dir();
        for a in base.ancestors() {
            let cand = if is_package(a, pkg) { a.join(rel) } else { a.join(pkg).join(rel) };
            if let Some(p) = try_path(cand, &mut searched) {
                return Ok(p);
            }
        }
        return Err(MeshError::NotFound { uri: uri.to_string(), searched });
    }
    if let Some(path) = uri.strip_prefix("file://") {
        return try_path(PathBuf::from(path), &mut searched)
            .ok_or_else(|| MeshError::NotFound { uri: uri.to_string(), searched });
    }
    if uri.contains("://") {
        return Err(MeshError::UnsupportedUri { uri: uri.to_string() });
    }
    let p = Path::new(uri);
    let cand = if p.is_absolute() { p.to_path_buf() } else { ctx.base_dir().join(p) };
    try_path(cand, &mut searched).ok_or_else(|| MeshError::NotFound { uri: uri.to_string(), searched })
}
