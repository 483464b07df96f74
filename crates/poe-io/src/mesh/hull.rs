//! The convex hull of a mesh's vertices (parry's `try_convex_hull`, quickhull).

use nalgebra::Vector3;
use parry3d_f64::glamx::DVec3;

/// The vertices of the convex hull of `points` \[m\], or `None` if they are not finite or span
/// no volume (fewer than 4, or all in one plane). Every returned vertex is one of `points`, so
/// the hull is exactly the convex hull of the input (it contains every input point).
pub fn convex_hull(points: &[[f64; 3]]) -> Option<Vec<Vector3<f64>>> {
    if points.len() < 4 || points.iter().any(|p| !p.iter().all(|x| x.is_finite())) {
        return None;
    }
    // Deduplicate exactly equal points (STL repeats every vertex per facet).
    let mut pts: Vec<[f64; 3]> = points.to_vec();
    pts.sort_by(|a, b| {
        a.iter().zip(b).map(|(x, y)| x.total_cmp(y)).find(|o| o.is_ne()).unwrap_or(std::cmp::Ordering::Equal)
    });
    pts.dedup();
    let dv: Vec<DVec3> = pts.iter().map(|p| DVec3::new(p[0], p[1], p[2])).collect();
    let (verts, faces) = std::panic::catch_unwind(|| parry3d_f64::transformation::try_convex_hull(&dv)).ok()?.ok()?;
    if faces.len() < 4 {
        return None;
    }
    let hull: Vec<Vector3<f64>> = verts.iter().map(|v| Vector3::new(v.x, v.y, v.z)).collect();
    let shape = poe_ik::collision::PartShape::ConvexHull { vertices: poe_ik::collision::HullPoints::new(hull.clone()) };
    shape.is_valid().then_some(hull)
}

/// The triangles of the convex hull of `points` (outward-facing, counter-clockwise seen from
/// outside), for drawing a hull part; `None` as for [`convex_hull`].
pub fn hull_triangles(points: &[Vector3<f64>]) -> Option<Vec<[Vector3<f64>; 3]>> {
    if points.len() < 4 || points.iter().any(|p| !p.iter().all(|x| x.is_finite())) {
        return None;
    }
    let dv: Vec<DVec3> = points.iter().map(|p| DVec3::new(p.x, p.y, p.z)).collect();
    let (verts, faces) = std::panic::catch_unwind(|| parry3d_f64::transformation::try_convex_hull(&dv)).ok()?.ok()?;
    let v = |i: u32| verts.get(i as usize).map(|p| Vector3::new(p.x, p.y, p.z));
    let triangles: Option<Vec<_>> = faces.iter().map(|f| Some([v(f[0])?, v(f[1])?, v(f[2])?])).collect();
    triangles.filter(|t| t.len() >= 4)
}
