//! The three orthographic views at the top of the `--report` figure: the arm's collision
//! geometry at the start, at the closest approach to an obstacle (when the plan has obstacles)
//! and at the end, among the obstacles, with the desired (dashed) and achieved (solid) tool path
//! and the closest pair of points with its distance.
//!
//! - Top view: the x–y plane seen from above (looking along −z): x right, y up.
//! - Front view: the x–z plane seen from −y (looking along +y): x right, z up.
//! - Side view: the y–z plane seen from +x (looking along −x): y right, z up.
//!
//! Every part and obstacle is convex, so its silhouette is the 2-D convex hull of its projected
//! outline: a sphere is a circle (exact), a capsule the hull of its two end circles, a cylinder
//! the hull of its two rim circles, a box the hull of its 8 corners, a mesh hull the hull of its
//! vertices. The silhouettes are filled flat with a darker outline; each arm is one group
//! (start light, end dark, closest approach orange, each with its own opacity) whose parts are
//! painted back to front by the depth of their centre along the view direction (painter's
//! algorithm per part). The obstacles are painted over the arms, translucent and back to front,
//! so a link behind or inside one still shows; the one of the closest pair is outlined in red.
//! A half-space is drawn where it is seen edge-on (its boundary line and its solid side), and
//! nowhere else (the legend says so).
//!
//! The closest approach is the sample with the smallest clearance (the report's per-sample
//! curve) and its witness points (`CollisionChecker::clearance`). For an SI-PoE plan it is refined
//! on the joint-space segments between samples, as SI-PoE's report checks them, so the distance
//! drawn is the plan's `min_clearance_m` for every method.
//!
//! All three views share one scale and one extent (a cube that fits the arm at the three
//! instants, the obstacles and both tool paths), so lengths compare across views. The SVG is
//! written by hand (plotters cannot attach ids): each view is a `<g id="view-top">` (…`front`,
//! `side`) whose `data-px-per-m` and `data-origin-px` give the mapping from metres to pixels
//! (x_px = origin_x + s·u, y_px = origin_y − s·v), and the paths, obstacles and the closest pair
//! have ids (`top-path-achieved`, `top-obstacle-0`, `top-closest-pair`, …) for tests and tools.
//! The output depends only on the plan (same plan, same bytes).

use crate::report::Figure;
use nalgebra::Vector3;
use poe_core::{Data, Pose};
use poe_ik::collision::{Clearance, CollisionChecker, PartShape, Scene, Shape};
use std::fmt::Write;

/// View titles, in drawing order (the tests look for them in the SVG).
pub const VIEW_TITLES: [&str; 3] = ["Top view", "Front view", "Side view"];

/// Height of the views block [px]: title, plot square, axis labels and the legend.
pub const HEIGHT: u32 = CAPTION + SIDE + 48 + LEGEND;
/// Side of a view's square plot area [px].
const SIDE: u32 = 384;
/// Height of a view's title line [px].
const CAPTION: u32 = 34;
/// Height of the legend under the views [px].
const LEGEND: u32 = 58;
/// Left edge of the first view's plot area and the distance between views [px].
const LEFT: f64 = 78.0;
const PITCH: f64 = 455.0;
/// Points per circle of a capsule's or cylinder's outline.
const RIM: usize = 32;
/// A tool path keeps a point only if it is this far [px] from the last one kept (and the ends).
const PATH_STEP_PX: f64 = 0.75;
/// The joint-space step of the search for the closest posture between samples [m of travel]:
/// SI-PoE's default check step, so the distance found is the one its report gives.
const SWEEP_TRAVEL: f64 = 0.002;
/// A half-space is drawn in a view when its normal is this close to the view plane.
const EDGE_ON: f64 = 1e-6;

/// One orthographic view: the world axes drawn right and up (both positive) and the direction it
/// looks along.
struct View {
    id: &'static str,
    /// What follows the title ([`VIEW_TITLES`]): the plane and the direction.
    detail: &'static str,
    right: usize,
    up: usize,
    look: [f64; 3],
}

const AXES: [&str; 3] = ["x", "y", "z"];

const VIEWS: [View; 3] = [
    View { id: "top", detail: "x–y, looking down −z", right: 0, up: 1, look: [0.0, 0.0, -1.0] },
    View { id: "front", detail: "x–z, looking along +y", right: 0, up: 2, look: [0.0, 1.0, 0.0] },
    View { id: "side", detail: "y–z, looking along −x", right: 1, up: 2, look: [-1.0, 0.0, 0.0] },
];

impl View {
    fn uv(&self, p: &Vector3<f64>) -> [f64; 2] {
        [p[self.right], p[self.up]]
    }

    fn depth(&self, p: &Vector3<f64>) -> f64 {
        self.look[0] * p.x + self.look[1] * p.y + self.look[2] * p.z
    }
}

/// What a convex solid projects from, in {s}.
#[derive(Clone, Debug, PartialEq)]
pub enum Outline {
    /// A ball: a circle in every view.
    Ball { center: Vector3<f64>, radius: f64 },
    /// The hull of two balls (a capsule).
    Capsule { a: Vector3<f64>, b: Vector3<f64>, radius: f64 },
    /// The hull of points (a box's corners, a cylinder's rims, a mesh hull's vertices).
    Points(Vec<Vector3<f64>>),
}

/// A silhouette in a view's (u, v) coordinates [m].
#[derive(Clone, Debug, PartialEq)]
pub enum Silhouette {
    Circle {
        center: [f64; 2],
        radius: f64,
    },
    /// A convex polygon, counter-clockwise (fewer than 3 points for a degenerate solid).
    Polygon(Vec<[f64; 2]>),
}

/// The outline of `shape` placed at `pose`.
pub fn part_outline(shape: &PartShape, pose: &Pose) -> Outline {
    let at = |x: f64, y: f64, z: f64| pose.transform_point(&Vector3::new(x, y, z));
    match *shape {
        PartShape::Sphere { radius } => Outline::Ball { center: pose.translation, radius },
        PartShape::Capsule { radius, half_length } => {
            Outline::Capsule { a: at(0.0, 0.0, -half_length), b: at(0.0, 0.0, half_length), radius }
        }
        PartShape::Cylinder { radius, half_length } => Outline::Points(
            (0..2 * RIM)
                .map(|i| {
                    let a = std::f64::consts::TAU * (i % RIM) as f64 / RIM as f64;
                    let z = if i < RIM { -half_length } else { half_length };
                    at(radius * a.cos(), radius * a.sin(), z)
                })
                .collect(),
        ),
        PartShape::Cuboid { half_extents: h } => Outline::Points(
            (0..8)
                .map(|i| {
                    let s = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
                    at(s(1) * h.x, s(2) * h.y, s(4) * h.z)
                })
                .collect(),
        ),
        PartShape::ConvexHull { ref vertices } => {
            Outline::Points(vertices.iter().map(|v| pose.transform_point(v)).collect())
        }
    }
}

/// The outline of an obstacle; `None` for a half-space (unbounded).
pub fn obstacle_outline(shape: &Shape, pose: &Pose) -> Option<Outline> {
    let part = match *shape {
        Shape::Sphere { radius } => PartShape::Sphere { radius },
        Shape::Cuboid { half_extents } => PartShape::Cuboid { half_extents },
        Shape::Capsule { radius, half_length } => PartShape::Capsule { radius, half_length },
        Shape::Cylinder { radius, half_length } => PartShape::Cylinder { radius, half_length },
        Shape::HalfSpace => return None,
    };
    Some(part_outline(&part, pose))
}

impl Outline {
    /// The corners of the axis-aligned box around the solid, in {s}.
    fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        let r = Vector3::repeat;
        match self {
            Outline::Ball { center, radius } => (center - r(*radius), center + r(*radius)),
            Outline::Capsule { a, b, radius } => (a.inf(b) - r(*radius), a.sup(b) + r(*radius)),
            Outline::Points(p) => {
                p.iter().fold((r(f64::INFINITY), r(f64::NEG_INFINITY)), |(lo, hi), x| (lo.inf(x), hi.sup(x)))
            }
        }
    }

    fn center(&self) -> Vector3<f64> {
        match self {
            Outline::Ball { center, .. } => *center,
            Outline::Capsule { a, b, .. } => (a + b) / 2.0,
            Outline::Points(p) => p.iter().sum::<Vector3<f64>>() / p.len().max(1) as f64,
        }
    }

    /// The silhouette in `view`.
    fn project(&self, view: &View) -> Silhouette {
        match self {
            Outline::Ball { center, radius } => Silhouette::Circle { center: view.uv(center), radius: *radius },
            Outline::Capsule { a, b, radius } => {
                let (a, b) = (view.uv(a), view.uv(b));
                if (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9 {
                    return Silhouette::Circle { center: a, radius: *radius };
                }
                let ring = |c: [f64; 2]| {
                    (0..RIM).map(move |i| {
                        let t = std::f64::consts::TAU * i as f64 / RIM as f64;
                        [c[0] + radius * t.cos(), c[1] + radius * t.sin()]
                    })
                };
                Silhouette::Polygon(convex_hull(ring(a).chain(ring(b)).collect()))
            }
            Outline::Points(p) => Silhouette::Polygon(convex_hull(p.iter().map(|x| view.uv(x)).collect())),
        }
    }
}

/// The convex hull of 2-D points, counter-clockwise from the lowest-leftmost point, without
/// collinear points (Andrew's monotone chain). Non-finite points are dropped.
pub fn convex_hull(mut points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    points.retain(|p| p[0].is_finite() && p[1].is_finite());
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross =
        |o: &[f64; 2], a: &[f64; 2], b: &[f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * points.len());
    for pass in 0..2 {
        let start = hull.len();
        let ordered: Box<dyn Iterator<Item = &[f64; 2]>> =
            if pass == 0 { Box::new(points.iter()) } else { Box::new(points.iter().rev()) };
        for p in ordered {
            while hull.len() >= start + 2 && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0 {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

/// The closest approach to the obstacles: where, when and the witness points.
pub struct Closest {
    pub t: f64,
    pub q: Vec<f64>,
    pub clearance: Clearance,
}

/// The posture of the plan closest to the obstacles: the sample with the smallest clearance;
/// for SI-PoE (whose reported minimum includes the segments between samples), refined on the
/// joint-space segments where the clearance can dip lower, by the same swept check. `None`
/// without obstacles.
fn closest(checker: &CollisionChecker, data: &mut Data, fig: &Figure, per_sample: &[f64]) -> Option<Closest> {
    let tr = &fig.plan.trajectory;
    let k = (0..per_sample.len().min(tr.len())).min_by(|&a, &b| per_sample[a].total_cmp(&per_sample[b]))?;
    let mut best = Closest { t: tr.t[k], q: tr.q(k).to_vec(), clearance: checker.clearance(data, tr.q(k))? };
    if fig.plan.method == "si-poe" {
        for k in 1..per_sample.len().min(tr.len()) {
            let (q0, q1) = (tr.q(k - 1), tr.q(k));
            // Within the segment no point moves more than the travel bound from either end.
            let floor = (per_sample[k - 1] + per_sample[k] - checker.travel_bound(q0, q1)) / 2.0;
            if floor >= best.clearance.distance {
                continue;
            }
            if let Some((c, s)) = checker.swept_clearance(data, q0, q1, SWEEP_TRAVEL)
                && c.distance < best.clearance.distance
            {
                let q = q0.iter().zip(q1).map(|(a, b)| a + s * (b - a)).collect();
                best = Closest { t: tr.t[k - 1] + s * (tr.t[k] - tr.t[k - 1]), q, clearance: c };
            }
        }
    }
    Some(best)
}

/// How the arm is drawn at the start, the end and the closest approach (painted in this order):
/// (legend label, class, fill, stroke, group opacity).
type ArmStyle = (&'static str, &'static str, &'static str, &'static str, f64);
const ARM_STYLES: [ArmStyle; 3] = [
    ("start", "arm-start", "#b9cde3", "#5d7fa6", 0.5),
    ("end", "arm-end", "#2f5f8f", "#152f4a", 0.7),
    ("closest approach", "arm-closest", "#f0953a", "#8f4a0b", 0.75),
];
const OBSTACLE_FILL: &str = r##"fill="#9e9ac8" fill-opacity="0.42""##;
const DESIRED_STYLE: &str = r##"stroke="#111" stroke-width="1.3" stroke-dasharray="6 4""##;
const ACHIEVED_STYLE: &str = r##"stroke="#1a9641" stroke-width="2.4""##;

/// One arm drawn at one instant.
struct Instant {
    label: String,
    style: &'static ArmStyle,
    parts: Vec<Outline>,
}

/// Everything the three views draw, in {s}.
struct Scene3d {
    instants: Vec<Instant>,
    obstacles: Vec<(usize, Outline)>,
    /// Half-spaces: (index, boundary point, outward normal).
    half_spaces: Vec<(usize, Vector3<f64>, Vector3<f64>)>,
    desired: Vec<Vector3<f64>>,
    achieved: Vec<Vector3<f64>>,
    closest: Option<Closest>,
    margin: f64,
}

fn collect(fig: &Figure) -> Scene3d {
    let robot = fig.robot;
    let empty = Scene::default();
    let scene = fig.scene.unwrap_or(&empty);
    let checker = CollisionChecker::new(&robot.model, &robot.geometry, scene);
    let mut data = Data::new(&robot.model);
    let tr = &fig.plan.trajectory;
    let computed: Vec<f64>;
    let per_sample = match fig.clearance {
        Some((c, _)) => c,
        None if scene.obstacles.is_empty() => &[],
        None => {
            computed = (0..tr.len())
                .map(|k| checker.clearance(&mut data, tr.q(k)).map_or(f64::INFINITY, |c| c.distance))
                .collect();
            &computed
        }
    };
    let closest = closest(&checker, &mut data, fig, per_sample);
    let mut poses = Vec::new();
    let mut arm = |q: &[f64]| -> Vec<Outline> {
        checker.part_poses(&mut data, q, &mut poses);
        robot.geometry.parts.iter().zip(&poses).map(|(p, pose)| part_outline(&p.shape, pose)).collect()
    };
    let mut instants = Vec::new();
    if !tr.is_empty() {
        let last = tr.len() - 1;
        let c = closest.as_ref();
        let postures = [Some((tr.t[0], tr.q(0))), Some((tr.t[last], tr.q(last))), c.map(|c| (c.t, &c.q[..]))];
        for ((t, q), style) in postures.into_iter().zip(&ARM_STYLES).filter_map(|(p, s)| Some((p?, s))) {
            instants.push(Instant { label: format!("{}, t = {} s", style.0, fmt_num(t, 2)), style, parts: arm(q) });
        }
    }
    let mut obstacles = Vec::new();
    let mut half_spaces = Vec::new();
    for (i, o) in scene.obstacles.iter().enumerate() {
        match obstacle_outline(&o.shape, &o.pose) {
            Some(outline) => obstacles.push((i, outline)),
            None => half_spaces.push((i, o.pose.translation, o.pose.rotation.column(2).into_owned())),
        }
    }
    Scene3d {
        instants,
        obstacles,
        half_spaces,
        desired: fig.plan.desired.iter().map(|p| p.translation).collect(),
        achieved: fig.plan.achieved.iter().map(|p| p.translation).collect(),
        closest,
        margin: scene.margin,
    }
}

/// The shared extent: centre and half side [m] of the cube that fits everything drawn.
fn extent(s: &Scene3d) -> (Vector3<f64>, f64) {
    let r = Vector3::repeat;
    let mut lo = r(f64::INFINITY);
    let mut hi = r(f64::NEG_INFINITY);
    let outlines = s.instants.iter().flat_map(|i| &i.parts).chain(s.obstacles.iter().map(|(_, o)| o));
    for (a, b) in outlines.map(Outline::bounds) {
        (lo, hi) = (lo.inf(&a), hi.sup(&b));
    }
    for p in s.desired.iter().chain(&s.achieved).filter(|p| p.iter().all(|x| x.is_finite())) {
        (lo, hi) = (lo.inf(p), hi.sup(p));
    }
    if !(lo.iter().chain(hi.iter()).all(|x| x.is_finite())) {
        return (Vector3::zeros(), 1.0);
    }
    let half = ((hi - lo).max() / 2.0 * 1.06).max(0.05);
    ((lo + hi) / 2.0, half)
}

/// `x` with `decimals` decimals, without a "-0".
fn fmt_num(x: f64, decimals: usize) -> String {
    let s = format!("{:.*}", decimals, x);
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// A length in mm with at most one decimal: "20 mm", "24.4 mm".
fn mm(x_m: f64) -> String {
    let s = fmt_num(x_m * 1e3, 1);
    format!("{} mm", s.strip_suffix(".0").unwrap_or(&s))
}

/// A view's mapping from (u, v) [m] to pixels.
struct Frame {
    x0: f64,
    y0: f64,
    lo: [f64; 2],
    scale: f64,
}

impl Frame {
    fn px(&self, uv: [f64; 2]) -> (f64, f64) {
        (self.x0 + (uv[0] - self.lo[0]) * self.scale, self.y0 + SIDE as f64 - (uv[1] - self.lo[1]) * self.scale)
    }
}

fn points_attr(pts: impl IntoIterator<Item = (f64, f64)>) -> String {
    let mut s = String::new();
    for (x, y) in pts {
        let _ = write!(s, "{}{:.1},{:.1}", if s.is_empty() { "" } else { " " }, x, y);
    }
    s
}

fn silhouette_svg(out: &mut String, frame: &Frame, sil: &Silhouette, attrs: &str) {
    match sil {
        Silhouette::Circle { center, radius } => {
            let (x, y) = frame.px(*center);
            let _ = writeln!(out, r#"<circle {attrs} cx="{x:.1}" cy="{y:.1}" r="{:.1}"/>"#, radius * frame.scale);
        }
        Silhouette::Polygon(p) => {
            let _ = writeln!(out, r#"<polygon {attrs} points="{}"/>"#, points_attr(p.iter().map(|q| frame.px(*q))));
        }
    }
}

/// A tool path as pixels, keeping the ends and the points at least [`PATH_STEP_PX`] apart.
fn path_px(frame: &Frame, view: &View, path: &[Vector3<f64>]) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> =
        path.iter().filter(|p| p.iter().all(|x| x.is_finite())).map(|p| frame.px(view.uv(p))).collect();
    let mut kept: Vec<(f64, f64)> = Vec::with_capacity(pts.len());
    for (i, p) in pts.iter().enumerate() {
        let far = kept.last().is_none_or(|q: &(f64, f64)| (p.0 - q.0).hypot(p.1 - q.1) >= PATH_STEP_PX);
        if far || i + 1 == pts.len() {
            kept.push(*p);
        }
    }
    kept
}

/// A tick step of 1, 2 or 5 × 10^k giving about `n` ticks over `span` (> 0), and its decimals.
fn tick_step(span: f64, n: f64) -> (f64, usize) {
    let e = (span / n).log10().floor() as i32;
    let steps = [1.0, 2.0, 5.0, 10.0].map(|m| (m * 10f64.powi(e), if m < 10.0 { -e } else { -e - 1 }));
    let off = |s: f64| (span / s - n).abs();
    let (step, d) = steps.into_iter().min_by(|a, b| off(a.0).total_cmp(&off(b.0))).unwrap_or((1.0, 0));
    (step, d.max(0) as usize)
}

/// The half-plane `n·(p − p0) ≤ 0` of the square [lo, lo + side]², as a polygon (Sutherland–Hodgman).
fn clip_square(lo: [f64; 2], side: f64, p0: [f64; 2], n: [f64; 2]) -> Vec<[f64; 2]> {
    let sq = [lo, [lo[0] + side, lo[1]], [lo[0] + side, lo[1] + side], [lo[0], lo[1] + side]];
    let f = |p: &[f64; 2]| n[0] * (p[0] - p0[0]) + n[1] * (p[1] - p0[1]);
    let mut out = Vec::new();
    for i in 0..4 {
        let (a, b) = (sq[i], sq[(i + 1) % 4]);
        let (fa, fb) = (f(&a), f(&b));
        if fa <= 0.0 {
            out.push(a);
        }
        if (fa < 0.0) != (fb < 0.0) && fa != fb {
            let s = fa / (fa - fb);
            out.push([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]);
        }
    }
    out
}

/// The views block as SVG elements, its top at `top` [px].
pub fn svg(fig: &Figure, top: u32) -> String {
    let s = collect(fig);
    let (center, half) = extent(&s);
    let scale = SIDE as f64 / (2.0 * half);
    let mut out = String::new();
    let _ = writeln!(out, r#"<g id="views" font-family="sans-serif">"#);
    let mut half_space_hidden = false;
    for (vi, view) in VIEWS.iter().enumerate() {
        let lo = [center[view.right] - half, center[view.up] - half];
        let frame = Frame { x0: LEFT + vi as f64 * PITCH, y0: (top + CAPTION) as f64, lo, scale };
        let (ox, oy) = frame.px([0.0, 0.0]);
        let _ = writeln!(
            out,
            r#"<g id="view-{}" data-axes="{}{}" data-px-per-m="{scale:.4}" data-origin-px="{ox:.3},{oy:.3}">"#,
            view.id, AXES[view.right], AXES[view.up]
        );
        draw_axes(&mut out, &frame, view, &format!("{} ({})", VIEW_TITLES[vi], view.detail), half);
        let _ = writeln!(
            out,
            r#"<clipPath id="clip-{0}"><rect x="{1:.1}" y="{2:.1}" width="{SIDE}" height="{SIDE}"/></clipPath><g clip-path="url(#clip-{0})">"#,
            view.id, frame.x0, frame.y0
        );
        // The obstacle of the closest pair is outlined in red.
        let near = s.closest.as_ref().map(|c| c.clearance.obstacle);
        for (i, p0, n) in &s.half_spaces {
            if view.depth(n).abs() > EDGE_ON {
                half_space_hidden = true;
                continue;
            }
            let (n2, p2) = (view.uv(n), view.uv(p0));
            let poly = clip_square(lo, 2.0 * half, p2, n2);
            if poly.is_empty() {
                continue;
            }
            let on: Vec<(f64, f64)> = (poly.iter())
                .filter(|p| (n2[0] * (p[0] - p2[0]) + n2[1] * (p[1] - p2[1])).abs() < 1e-9 * (1.0 + half))
                .map(|p| frame.px(*p))
                .collect();
            let attrs = format!(
                r##"id="{}-half-space-{i}" class="obstacle half-space" fill="#e6e0d4" stroke="none""##,
                view.id
            );
            silhouette_svg(&mut out, &frame, &Silhouette::Polygon(poly), &attrs);
            // The boundary: the clipped polygon's edge on the line.
            if on.len() >= 2 {
                let _ = writeln!(
                    out,
                    r##"<polyline fill="none" stroke="{}" stroke-width="2" points="{}"/>"##,
                    if near == Some(*i) { "#b22222" } else { "#8a7d62" },
                    points_attr(on)
                );
            }
        }
        for inst in &s.instants {
            let mut order: Vec<(f64, &Outline)> = inst.parts.iter().map(|o| (view.depth(&o.center()), o)).collect();
            order.sort_by(|a, b| b.0.total_cmp(&a.0));
            let _ = writeln!(
                out,
                r#"<g class="arm {}" opacity="{}" fill="{}" stroke="{}" stroke-width="1.2" stroke-linejoin="round">"#,
                inst.style.1, inst.style.4, inst.style.2, inst.style.3
            );
            for (_, o) in order {
                silhouette_svg(&mut out, &frame, &o.project(view), "");
            }
            let _ = writeln!(out, "</g>");
        }
        let mut order: Vec<&(usize, Outline)> = s.obstacles.iter().collect();
        order.sort_by(|a, b| view.depth(&b.1.center()).total_cmp(&view.depth(&a.1.center())).then(a.0.cmp(&b.0)));
        for (i, o) in order {
            let stroke = if near == Some(*i) {
                r##"stroke="#b22222" stroke-width="2""##
            } else {
                r##"stroke="#54278f" stroke-width="1.3""##
            };
            let attrs = format!(r##"id="{}-obstacle-{i}" class="obstacle" {OBSTACLE_FILL} {stroke}"##, view.id);
            silhouette_svg(&mut out, &frame, &o.project(view), &attrs);
        }
        for (name, path, style) in [("achieved", &s.achieved, ACHIEVED_STYLE), ("desired", &s.desired, DESIRED_STYLE)] {
            let pts = path_px(&frame, view, path);
            let _ = writeln!(
                out,
                r#"<polyline id="{}-path-{name}" class="tool-path {name}" fill="none" {style} stroke-linejoin="round" points="{}"/>"#,
                view.id,
                points_attr(pts.iter().copied())
            );
            // Where the tool starts (open) and ends (filled).
            if let (true, Some(first), Some(last)) = (name == "achieved", pts.first(), pts.last()) {
                let ring = |(x, y): (f64, f64), fill: &str| {
                    format!(
                        r##"<circle cx="{x:.1}" cy="{y:.1}" r="3.6" fill="{fill}" stroke="#111" stroke-width="1.3"/>"##
                    )
                };
                let _ = writeln!(out, "{}\n{}", ring(*first, "#fff"), ring(*last, "#111"));
            }
        }
        let _ = writeln!(out, "</g>");
        if let Some(c) = &s.closest {
            let (a, b) =
                (frame.px(view.uv(&c.clearance.point_on_link)), frame.px(view.uv(&c.clearance.point_on_obstacle)));
            let label = mm(c.clearance.distance);
            let _ = writeln!(
                out,
                r##"<g id="{}-closest-pair" class="closest-pair" data-distance-m="{:e}" stroke="#d7191c" fill="#d7191c">"##,
                view.id, c.clearance.distance
            );
            let _ = writeln!(out, "{}", pair_svg(a, b));
            // The label beside the segment: to its right, or to its left near the right edge.
            let (mx, my) = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
            let right = mx < frame.x0 + SIDE as f64 * 0.75;
            let (tx, anchor) = if right { (mx + 9.0, "start") } else { (mx - 9.0, "end") };
            let _ = writeln!(
                out,
                r##"<text id="{}-closest-distance" x="{tx:.1}" y="{:.1}" font-size="13" font-weight="bold" text-anchor="{anchor}" stroke="#fff" stroke-width="3.5" stroke-linejoin="round" paint-order="stroke">{label}</text>"##,
                view.id,
                my - 6.0
            );
            let _ = writeln!(out, "</g>");
        }
        let _ = writeln!(out, "</g>");
    }
    draw_legend(&mut out, &s, top + CAPTION + SIDE + 48, half_space_hidden);
    let _ = writeln!(out, "</g>");
    out
}

/// The frame, grid, ticks, tick labels, axis names and title of one view.
fn draw_axes(out: &mut String, frame: &Frame, view: &View, title: &str, half: f64) {
    let side = SIDE as f64;
    let (x0, y0) = (frame.x0, frame.y0);
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-size="16" text-anchor="middle" class="view-title">{}</text>"#,
        x0 + side / 2.0,
        y0 - 12.0,
        title
    );
    let _ = writeln!(
        out,
        r##"<rect x="{x0:.1}" y="{y0:.1}" width="{side}" height="{side}" fill="#fcfcfc" stroke="none"/>"##
    );
    let (step, decimals) = tick_step(2.0 * half, 5.0);
    let mut grid = String::new();
    let mut labels = String::new();
    for axis in 0..2 {
        let lo = frame.lo[axis];
        let mut k = (lo / step).ceil();
        while k * step <= lo + 2.0 * half + 1e-12 {
            let value = k * step;
            let text = fmt_num(value, decimals);
            if axis == 0 {
                let (x, _) = frame.px([value, frame.lo[1]]);
                let _ = write!(grid, "M{x:.1} {y0:.1}V{:.1}", y0 + side);
                let _ = writeln!(
                    labels,
                    r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle">{text}</text>"#,
                    y0 + side + 16.0
                );
            } else {
                let (_, y) = frame.px([frame.lo[0], value]);
                let _ = write!(grid, "M{x0:.1} {y:.1}H{:.1}", x0 + side);
                let _ =
                    writeln!(labels, r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{text}</text>"#, x0 - 6.0, y + 4.0);
            }
            k += 1.0;
        }
    }
    let _ = writeln!(out, r##"<path d="{grid}" fill="none" stroke="#e4e4e4" stroke-width="1"/>"##);
    let _ = writeln!(out, r##"<g font-size="11" fill="#333">{labels}</g>"##);
    let _ = writeln!(
        out,
        r##"<rect x="{x0:.1}" y="{y0:.1}" width="{side}" height="{side}" fill="none" stroke="#777" stroke-width="1"/>"##
    );
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" font-size="13" text-anchor="middle">{} [m]</text>"#,
        x0 + side / 2.0,
        y0 + side + 36.0,
        AXES[view.right]
    );
    let (lx, ly) = (x0 - 48.0, y0 + side / 2.0);
    let _ = writeln!(
        out,
        r#"<text x="{lx:.1}" y="{ly:.1}" font-size="13" text-anchor="middle" transform="rotate(-90 {lx:.1} {ly:.1})">{} [m]</text>"#,
        AXES[view.up]
    );
}

/// The legend under the views: the instants, the paths, the obstacles and the closest pair.
fn draw_legend(out: &mut String, s: &Scene3d, top: u32, half_space_hidden: bool) {
    let _ = writeln!(out, r#"<g id="views-legend" font-size="13">"#);
    let y = top as f64 + 14.0;
    let mut x = LEFT;
    for inst in &s.instants {
        let swatch = format!(
            r#"<rect x="{x:.1}" y="{:.1}" width="26" height="13" rx="3" fill="{}" stroke="{}" opacity="{}"/>"#,
            y - 6.5,
            inst.style.2,
            inst.style.3,
            inst.style.4
        );
        legend_entry(out, &swatch, &inst.label, &mut x, y);
    }
    let line =
        |x: f64, style: &str| format!(r#"<line x1="{x:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" {style}/>"#, x + 26.0);
    legend_entry(out, &line(x, DESIRED_STYLE), "desired tool path", &mut x, y);
    legend_entry(out, &line(x, ACHIEVED_STYLE), "achieved tool path (○ start, ● end)", &mut x, y);
    // Second line: obstacles and the closest pair.
    let y2 = y + 24.0;
    let mut x = LEFT;
    if !s.obstacles.is_empty() || !s.half_spaces.is_empty() {
        let swatch = format!(
            r##"<circle cx="{:.1}" cy="{y2:.1}" r="7" {OBSTACLE_FILL} stroke="#54278f" stroke-width="1.3"/>"##,
            x + 13.0
        );
        let mut label = format!("obstacles ({} margin)", mm(s.margin));
        if half_space_hidden {
            label.push_str("; half-spaces drawn only where seen edge-on");
        }
        legend_entry(out, &swatch, &label, &mut x, y2);
    } else {
        legend_entry(out, "", "no obstacles", &mut x, y2);
    }
    if let Some(c) = &s.closest {
        let swatch = format!(r##"<g fill="#d7191c" stroke="#d7191c">{}</g>"##, pair_svg((x + 2.0, y2), (x + 24.0, y2)));
        let d = c.clearance.distance;
        let label = format!(
            "closest pair, arm–obstacle (outlined red): {}{}",
            mm(d),
            if d < 0.0 { ", penetrating" } else { "" }
        );
        legend_entry(out, &swatch, &label, &mut x, y2);
    }
    let _ = writeln!(out, "</g>");
}

/// The closest pair: a line between the two points, a dot on each.
fn pair_svg(a: (f64, f64), b: (f64, f64)) -> String {
    let dot = |p: (f64, f64)| format!(r#"<circle cx="{:.1}" cy="{:.1}" r="2.6" stroke="none"/>"#, p.0, p.1);
    let line = format!(r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke-width="2"/>"#, a.0, a.1, b.0, b.1);
    format!("{line}{}{}", dot(a), dot(b))
}

/// One legend entry: its swatch (26 px wide at `x`) and its label; moves `x` past it.
fn legend_entry(out: &mut String, swatch: &str, label: &str, x: &mut f64, y: f64) {
    let _ = writeln!(out, "{swatch}");
    let _ = writeln!(out, r#"<text x="{:.1}" y="{:.1}">{label}</text>"#, *x + 34.0, y + 4.5);
    *x += 34.0 + crate::report::text_width(label, 16.0) as f64 + 26.0;
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    fn extent_2d(sil: &Silhouette) -> [f64; 4] {
        match sil {
            Silhouette::Circle { center, radius } => {
                [center[0] - radius, center[0] + radius, center[1] - radius, center[1] + radius]
            }
            Silhouette::Polygon(p) => {
                p.iter().fold([f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY], |e, q| {
                    [e[0].min(q[0]), e[1].max(q[0]), e[2].min(q[1]), e[3].max(q[1])]
                })
            }
        }
    }

    fn close(a: [f64; 4], b: [f64; 4], tol: f64) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn a_sphere_and_a_box_project_to_their_extents() {
        let ball =
            obstacle_outline(&Shape::Sphere { radius: 0.1 }, &Pose::from_translation(Vector3::new(0.5, -0.2, 0.3)));
        let ball = ball.unwrap();
        assert_eq!(ball.project(&VIEWS[0]), Silhouette::Circle { center: [0.5, -0.2], radius: 0.1 });
        assert_eq!(ball.project(&VIEWS[2]), Silhouette::Circle { center: [-0.2, 0.3], radius: 0.1 });
        // A 0.2 × 0.4 × 0.6 box at (1, 2, 3) turned 90° about z: x and y extents swap.
        let rz = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let pose = Pose::new(rz, Vector3::new(1.0, 2.0, 3.0));
        let cuboid = obstacle_outline(&Shape::Cuboid { half_extents: Vector3::new(0.1, 0.2, 0.3) }, &pose).unwrap();
        let top = cuboid.project(&VIEWS[0]);
        assert!(close(extent_2d(&top), [0.8, 1.2, 1.9, 2.1], 1e-12), "{top:?}");
        assert!(matches!(&top, Silhouette::Polygon(p) if p.len() == 4), "{top:?}");
        assert!(close(extent_2d(&cuboid.project(&VIEWS[1])), [0.8, 1.2, 2.7, 3.3], 1e-12));
        assert!(close(extent_2d(&cuboid.project(&VIEWS[2])), [1.9, 2.1, 2.7, 3.3], 1e-12));
        // A vertical cylinder: a circle from above (a 32-gon), a rectangle from the front.
        let cyl = part_outline(&PartShape::Cylinder { radius: 0.05, half_length: 0.2 }, &Pose::IDENTITY);
        assert!(close(extent_2d(&cyl.project(&VIEWS[0])), [-0.05, 0.05, -0.05, 0.05], 1e-12));
        assert!(close(extent_2d(&cyl.project(&VIEWS[1])), [-0.05, 0.05, -0.2, 0.2], 1e-12));
        assert!(matches!(cyl.project(&VIEWS[1]), Silhouette::Polygon(p) if p.len() == 4));
        // A capsule along x seen from above: the hull of its end circles.
        let rx = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
        let cap = part_outline(&PartShape::Capsule { radius: 0.1, half_length: 0.3 }, &Pose::new(rx, Vector3::zeros()));
        assert!(close(extent_2d(&cap.project(&VIEWS[0])), [-0.4, 0.4, -0.1, 0.1], 1e-12));
        assert_eq!(cap.project(&VIEWS[2]), Silhouette::Circle { center: [0.0, 0.0], radius: 0.1 });
        // Depth: the top view looks down, so higher is nearer (painted later).
        assert!(VIEWS[0].depth(&Vector3::new(0.0, 0.0, 1.0)) < VIEWS[0].depth(&Vector3::zeros()));
    }

    #[test]
    fn hulls_drop_inner_and_collinear_points() {
        let pts =
            vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [1.0, 1.0], [f64::NAN, 0.0], [0.0, 0.0]];
        assert_eq!(convex_hull(pts), vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]);
        assert_eq!(convex_hull(vec![[1.0, 1.0], [1.0, 1.0]]), vec![[1.0, 1.0]]);
    }

    #[test]
    fn half_spaces_clip_the_square_and_ticks_are_round() {
        // The floor z ≤ 0.25 seen from the front: the lower quarter of the unit square.
        let poly = clip_square([0.0, 0.0], 1.0, [0.0, 0.25], [0.0, 1.0]);
        assert!(close(extent_2d(&Silhouette::Polygon(poly)), [0.0, 1.0, 0.0, 0.25], 1e-12));
        assert!(clip_square([0.0, 0.0], 1.0, [0.0, -1.0], [0.0, 1.0]).is_empty());
        for (span, step, decimals) in [(1.1, 0.2, 1), (0.9, 0.2, 1), (0.3, 0.05, 2), (3.0, 0.5, 1), (40.0, 10.0, 0)] {
            let (s, d) = tick_step(span, 5.0);
            assert!((s - step).abs() < 1e-12 && d == decimals, "{span}: {s} {d}");
        }
        assert_eq!(fmt_num(-0.0001, 2), "0.00");
        assert_eq!(fmt_num(-0.25, 2), "-0.25");
    }
}
