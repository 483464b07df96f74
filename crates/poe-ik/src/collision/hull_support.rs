//! A fast exact support map for a convex hull: hill climbing over the hull's vertex graph.
//!
//! parry's `ConvexPolyhedron` answers a support query (the vertex maximising ⟨d, v⟩) by a
//! linear scan over all vertices; GJK/EPA call it a few times per iteration, which made a
//! clearance query on a mesh arm (Panda: 1168 hull vertices) ~20× slower than on primitives.
//!
//! [`HullSupport`] keeps parry's polyhedron (for the closed forms: point projection, shapes) and
//! the vertex adjacency of its triangulation (both ends of every edge, built once). A query
//! starts at the best of a few precomputed start vertices (the support vertices of
//! [`START_DIRECTIONS`] generic directions) and moves to the neighbour with the largest
//! ⟨d, v⟩ while that is strictly larger. Strict increase makes it terminate (no vertex is
//! visited twice); it stops at a vertex no neighbour improves on. For a convex polytope such a
//! local maximum of a linear function over the edge graph is the global one (the argument of
//! the simplex method). Points of the triangulation that are not extreme (inside a face or on an
//! edge, left by coplanar merging) could be weak local maxima only inside the face of minimum
//! ⟨d, ·⟩ when d is its inward normal; the walk never reaches that face, because it starts at
//! an extreme vertex (a unique maximiser of a generic direction) and only goes strictly up.
//! Ties at the maximum return any maximiser (the value is the same as the scan's).
//!
//! Thread-safe and deterministic: queries read only immutable data (no warm start), and
//! allocation-free.

use parry3d_f64::glamx::DVec3;
use parry3d_f64::shape::{ConvexPolyhedron, SupportMap};

/// The number of precomputed start directions (points of a golden-angle spiral on the sphere).
pub const START_DIRECTIONS: usize = 16;

/// A convex hull with a hill-climbing support map (see the module docs).
#[derive(Clone, Debug)]
pub struct HullSupport {
    poly: ConvexPolyhedron,
    /// Neighbours of vertex i: `adjacency[offsets[i]..offsets[i + 1]]`.
    offsets: Vec<u32>,
    adjacency: Vec<u32>,
    starts: [u32; START_DIRECTIONS],
    /// Some vertex has no edge (never seen in parry's hulls): use the linear scan.
    scan_only: bool,
}

/// Index of the first vertex maximising ⟨d, v⟩ (the linear scan, as parry's).
fn scan(d: DVec3, pts: &[DVec3]) -> usize {
    let mut best = 0;
    let mut bv = f64::NEG_INFINITY;
    for (i, p) in pts.iter().enumerate() {
        let v = d.dot(*p);
        if v > bv {
            best = i;
            bv = v;
        }
    }
    best
}

impl HullSupport {
    /// The convex hull of `points` (parry's `ConvexPolyhedron::from_convex_hull`) with its
    /// vertex graph, or `None` if parry cannot build the hull (e.g. all points coplanar).
    pub fn from_points(points: &[DVec3]) -> Option<HullSupport> {
        ConvexPolyhedron::from_convex_hull(points).map(HullSupport::new)
    }

    /// Builds the vertex graph of `poly` (both ends of each of its triangulation's edges).
    pub fn new(poly: ConvexPolyhedron) -> HullSupport {
        let n = poly.points().len();
        let mut degree = vec![0u32; n + 1];
        for e in poly.edges() {
            degree[e.vertices[0] as usize + 1] += 1;
            degree[e.vertices[1] as usize + 1] += 1;
        }
        let scan_only = n == 0 || degree[1..].contains(&0);
        let mut offsets = degree;
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut adjacency = vec![0u32; offsets[n] as usize];
        for e in poly.edges() {
            let [a, b] = e.vertices;
            adjacency[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            adjacency[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        let mut starts = [0u32; START_DIRECTIONS];
        if n > 0 {
            // Golden-angle spiral: generic directions, so each maximiser is unique (extreme).
            let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
            for (k, s) in starts.iter_mut().enumerate() {
                let z = 1.0 - (2.0 * k as f64 + 1.0) / START_DIRECTIONS as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = golden * k as f64 + 0.1234567;
                *s = scan(DVec3::new(r * phi.cos(), r * phi.sin(), z), poly.points()) as u32;
            }
        }
        HullSupport { poly, offsets, adjacency, starts, scan_only }
    }

    /// parry's polyhedron (for point projection and the `Shape` closed forms).
    pub fn polyhedron(&self) -> &ConvexPolyhedron {
        &self.poly
    }

    /// The index (into `polyhedron().points()`) of a vertex maximising ⟨d, v⟩.
    pub fn support_index(&self, d: DVec3) -> usize {
        let pts = self.poly.points();
        if self.scan_only {
            return scan(d, pts);
        }
        let mut best = self.starts[0] as usize;
        let mut bv = d.dot(pts[best]);
        for &s in &self.starts[1..] {
            let v = d.dot(pts[s as usize]);
            if v > bv {
                best = s as usize;
                bv = v;
            }
        }
        loop {
            let mut next = best;
            let (lo, hi) = (self.offsets[best] as usize, self.offsets[best + 1] as usize);
            for &j in &self.adjacency[lo..hi] {
                let v = d.dot(pts[j as usize]);
                if v > bv {
                    next = j as usize;
                    bv = v;
                }
            }
            if next == best {
                return best;
            }
            best = next;
        }
    }
}

impl SupportMap for HullSupport {
    #[inline]
    fn local_support_point(&self, dir: DVec3) -> DVec3 {
        self.poly.points()[self.support_index(dir)]
    }
}
