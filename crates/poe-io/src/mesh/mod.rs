//! URDF collision meshes → convex collision shapes (#16, item 1).
//!
//! A `<collision><geometry><mesh filename=… scale=…/>` becomes one [`PartShape::ConvexHull`]
//! (`poe_ik::collision`): the URI is resolved to a file ([`resolve`]), the file is read as STL
//! (ASCII or binary), Wavefront OBJ or COLLADA (`.dae`, with its `<unit meter>` and node
//! transforms, by the `mesh-loader` crate: [`load`]), every vertex is multiplied by the URDF
//! `scale` (per axis) and the convex hull of all of them is taken ([`hull`]). Hulls are cached by
//! the file's contents ([`cache`]).
//!
//! **One hull per mesh, always (no convex decomposition).** The safety argument of the clearance
//! is that every shape contains the mesh, so poe's distance to an obstacle is ≤ the distance of
//! the true mesh: the convex hull of the mesh's vertices is the smallest convex set that contains
//! the mesh, so this holds exactly (the vertices are kept as read, f32 widened to f64 without
//! rounding, and no vertex is dropped except those strictly inside the hull). A decomposition
//! (parry's VHACD) would be tighter on concave links but is not used: its parts are built from a
//! voxelisation and need not contain every mesh vertex, so each part would have to be grown or
//! checked, and it costs far more than a hull per mesh on the first load. The price is that a
//! concave mesh (e.g. a U-shaped gripper) is filled in; poe then reports a clearance smaller
//! than the mesh's (never larger).

pub mod cache;
pub mod hull;
pub mod load;
pub mod resolve;

pub use resolve::{MeshContext, resolve};

use poe_ik::collision::HullPoints;
use std::path::PathBuf;

/// Why a mesh gave no hull (the part falls back to a capsule, with this as the note).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The URI names no existing file; `searched` lists every place tried.
    #[error("mesh '{uri}' not found (searched: {})", searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    NotFound { uri: String, searched: Vec<PathBuf> },
    /// A URI scheme poe does not read (only `package://`, `file://` and plain paths).
    #[error("mesh '{uri}': unsupported URI scheme")]
    UnsupportedUri { uri: String },
    /// The file exists but could not be read or parsed.
    #[error("mesh file '{}' could not be read: {reason}", path.display())]
    Unreadable { path: PathBuf, reason: String },
    /// The file parsed but its vertices span no volume (fewer than 4, flat, or not finite).
    #[error("mesh file '{}' has no volume ({vertices} vertices)", path.display())]
    NoVolume { path: PathBuf, vertices: usize },
}

/// A mesh turned into a convex hull.
#[derive(Debug, Clone)]
pub struct MeshHull {
    /// The file it was read from.
    pub path: PathBuf,
    /// The hull's vertices in the collision frame (scale applied) \[m\].
    pub vertices: HullPoints,
    /// How many vertices the mesh itself has (after scaling, before the hull).
    pub mesh_vertices: usize,
}

/// Resolves `uri`, reads the mesh and returns its convex hull with `scale` applied, through the
/// cache.
///
/// # Errors
/// [`MeshError`]: not found (with the places searched), unreadable (the parser's message) or
/// without volume. Never panics on malformed files.
pub fn load_hull(uri: &str, scale: [f64; 3], ctx: &MeshContext) -> Result<MeshHull, MeshError> {
    let path = resolve(uri, ctx)?;
    let bytes =
        std::fs::read(&path).map_err(|e| MeshError::Unreadable { path: path.clone(), reason: e.to_string() })?;
    let key = cache::Key::new(&bytes, scale);
    if let Some((vertices, mesh_vertices)) = cache::get(&key) {
        return Ok(MeshHull { path, vertices, mesh_vertices });
    }
    let points = load::vertices(&bytes, &path)?;
    let scaled: Vec<[f64; 3]> = points.iter().map(|p| [p[0] * scale[0], p[1] * scale[1], p[2] * scale[2]]).collect();
    let mesh_vertices = scaled.len();
    let vertices =
        hull::convex_hull(&scaled).ok_or(MeshError::NoVolume { path: path.clone(), vertices: mesh_vertices })?;
    let vertices = HullPoints::new(vertices);
    cache::put(&key, &vertices, mesh_vertices);
    Ok(MeshHull { path, vertices, mesh_vertices })
}
