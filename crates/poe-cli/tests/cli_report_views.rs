//! The 3-D views of `poe plan --report FILE.svg` (top, front and side), checked on the SVG the
//! real binary writes: the titles, one outline per obstacle in each view, the closest pair and
//! its distance against `--json`'s min_clearance_m, and the tool path's ends against the CSV's
//! tool positions through each view's mapping (`data-px-per-m`, `data-origin-px`).

mod common;

use common::poe_in;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

const BEZIER_DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/paths/bezier_demo.toml");
const VIEWS: [(&str, &str); 3] = [("top", "Top view"), ("front", "Front view"), ("side", "Side view")];

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("poe-cli-report-views-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `poe plan ARGS --report r.svg --csv p.csv --json` in `dir`: the SVG, the CSV rows and the
/// JSON output.
fn plan(dir: &Path, args: &[&str]) -> (String, Vec<Vec<f64>>, Value) {
    let all = [&["plan"], args, &["--report", "r.svg", "--csv", "p.csv", "--json"]].concat();
    let out = poe_in(dir, &all, None);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).expect("--json output is not JSON");
    let csv = fs::read_to_string(dir.join("p.csv")).unwrap();
    let rows = csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    (fs::read_to_string(dir.join("r.svg")).unwrap(), rows, json)
}

/// The part of the SVG that draws view `id` (up to the next view or the legend).
fn view<'a>(svg: &'a str, id: &str) -> &'a str {
    let start = svg.find(&format!(r#"<g id="view-{id}""#)).unwrap_or_else(|| panic!("no view {id}"));
    let rest = &svg[start + 1..];
    let end = [rest.find(r#"<g id="view-"#), rest.find(r#"<g id="views-legend""#)].into_iter().flatten().min();
    &svg[start..start + 1 + end.unwrap_or(rest.len())]
}

/// The start tag of the element with `id`, and the text up to the next tag.
fn element<'a>(svg: &'a str, id: &str) -> Option<(&'a str, &'a str)> {
    let at = svg.find(&format!(r#"id="{id}""#))?;
    let open = svg[..at].rfind('<')?;
    let close = at + svg[at..].find('>')?;
    let text = &svg[close + 1..];
    Some((&svg[open..=close], &text[..text.find('<').unwrap_or(text.len())]))
}

fn attr<'a>(tag: &'a str, name: &str) -> &'a str {
    let key = format!(r#" {name}=""#);
    let at = tag.find(&key).unwrap_or_else(|| panic!("no {name} in {tag}")) + key.len();
    &tag[at..at + tag[at..].find('"').unwrap()]
}

fn numbers(s: &str) -> Vec<f64> {
    s.split([',', ' ']).filter(|x| !x.is_empty()).map(|x| x.parse().unwrap()).collect()
}

/// A view's mapping: (axis indices right and up, px per m, origin px).
fn mapping(v: &str) -> ([usize; 2], f64, [f64; 2]) {
    let tag = &v[..v.find('>').unwrap()];
    let axes: Vec<usize> = attr(tag, "data-axes").chars().map(|c| "xyz".find(c).unwrap()).collect();
    let origin = numbers(attr(tag, "data-origin-px"));
    ([axes[0], axes[1]], attr(tag, "data-px-per-m").parse().unwrap(), [origin[0], origin[1]])
}

/// Checks that every view's achieved tool path starts and ends where the CSV's tool positions
/// map to, and returns the mappings.
fn check_paths(svg: &str, rows: &[Vec<f64>]) -> Vec<([usize; 2], f64, [f64; 2])> {
    let tool = |row: &Vec<f64>| [row[row.len() - 3], row[row.len() - 2], row[row.len() - 1]];
    let (first, last) = (tool(&rows[0]), tool(&rows[rows.len() - 1]));
    let mut maps = Vec::new();
    for (id, title) in VIEWS {
        assert!(svg.contains(&format!(">{title} (")), "no title {title:?}");
        let v = view(svg, id);
        let (axes, s, o) = mapping(v);
        assert!(s > 50.0 && s < 5000.0, "{id}: {s} px/m");
        let px = |p: [f64; 3]| [o[0] + s * p[axes[0]], o[1] - s * p[axes[1]]];
        for name in ["achieved", "desired"] {
            let (tag, _) = element(v, &format!("{id}-path-{name}")).unwrap_or_else(|| panic!("no {id} {name} path"));
            let pts = numbers(attr(tag, "points"));
            assert!(pts.len() >= 4, "{id} {name}: {pts:?}");
            if name == "achieved" {
                let (a, b) = (px(first), px(last));
                let n = pts.len();
                for (got, want) in [([pts[0], pts[1]], a), ([pts[n - 2], pts[n - 1]], b)] {
                    let d = (got[0] - want[0]).hypot(got[1] - want[1]);
                    assert!(d < 0.15, "{id}: path end at {got:?}, the tool maps to {want:?}");
                }
            }
        }
        maps.push((axes, s, o));
    }
    // One scale for all three views, and the axes as the titles say.
    assert!(maps.iter().all(|m| (m.1 - maps[0].1).abs() < 1e-9));
    assert_eq!(maps.iter().map(|m| m.0).collect::<Vec<_>>(), [[0, 1], [0, 2], [1, 2]]);
    maps
}

/// The closest pair in each view: the distance text [mm] and the data-distance-m.
fn closest_pairs(svg: &str) -> Vec<(f64, f64)> {
    VIEWS
        .iter()
        .map(|(id, _)| {
            let v = view(svg, id);
            let (pair, _) = element(v, &format!("{id}-closest-pair")).expect("no closest pair");
            let (_, text) = element(v, &format!("{id}-closest-distance")).expect("no distance text");
            let mm: f64 = text.trim().strip_suffix(" mm").expect(text).parse().unwrap();
            (mm, attr(pair, "data-distance-m").parse().unwrap())
        })
        .collect()
}

#[test]
fn the_default_plan_is_drawn_in_three_views_with_its_closest_pair() {
    let dir = scratch("default");
    let (svg, rows, json) = plan(&dir, &[]);
    let maps = check_paths(&svg, &rows);
    // The dissertation's three spheres (assets/scenarios/thesis_spheres.toml), one circle each
    // in each view, where the mapping puts them.
    let spheres = [([0.5, 0.0, 0.35], 0.1), ([0.6, -0.13, 0.4], 0.1), ([0.5, 0.0, 0.0], 0.2)];
    for ((id, _), (axes, s, o)) in VIEWS.iter().zip(&maps) {
        let v = view(&svg, id);
        assert_eq!(v.matches(r#"class="obstacle""#).count(), 3, "{id}");
        for (i, (c, r)) in spheres.iter().enumerate() {
            let (tag, _) = element(v, &format!("{id}-obstacle-{i}")).unwrap();
            assert!(tag.starts_with("<circle"), "{tag}");
            let at = |name: &str| attr(tag, name).parse::<f64>().unwrap();
            assert!((at("cx") - (o[0] + s * c[axes[0]])).abs() < 0.06, "{id} {i}: {tag}");
            assert!((at("cy") - (o[1] - s * c[axes[1]])).abs() < 0.06, "{id} {i}: {tag}");
            assert!((at("r") - s * r).abs() < 0.06, "{id} {i}: {tag}");
        }
        for class in ["arm arm-start", "arm arm-end", "arm arm-closest"] {
            assert_eq!(v.matches(&format!(r#"class="{class}""#)).count(), 1, "{id}: {class}");
        }
    }
    // The closest pair is the plan's minimum clearance (SI-PoE's, between samples too).
    let min = json["min_clearance_m"].as_f64().unwrap();
    for (mm, m) in closest_pairs(&svg) {
        assert!((mm - min * 1e3).abs() <= 0.1, "{mm} mm drawn, min_clearance_m = {min}");
        assert!((m - min).abs() <= 1e-4, "{m} m drawn, min_clearance_m = {min}");
    }
    let legend = &svg[svg.find(r#"<g id="views-legend""#).unwrap()..];
    assert!(legend.contains("closest approach, t = ") && legend.contains("20 mm margin"), "{legend}");
    resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).expect("SVG is not well formed");
    // Same plan, same bytes.
    let (again, _, _) = plan(&dir, &[]);
    assert!(again == svg, "the report differs between two runs of the same plan");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_plan_without_obstacles_is_drawn_without_a_closest_pair() {
    let dir = scratch("free");
    let (svg, rows, json) = plan(&dir, &["--path", BEZIER_DEMO]);
    assert!(json["min_clearance_m"].is_null(), "{}", json["min_clearance_m"]);
    check_paths(&svg, &rows);
    for (id, _) in VIEWS {
        let v = view(&svg, id);
        assert!(!v.contains("obstacle") && !v.contains("closest"), "{id}");
        assert!(v.contains(r#"class="arm arm-start""#) && v.contains(r#"class="arm arm-end""#), "{id}");
        // The Sawyer's 13 collision parts at each instant.
        assert!(v.matches("<circle").count() + v.matches("<polygon").count() >= 2 * 13, "{id}");
    }
    assert!(svg.contains(">no obstacles<"));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn boxes_capsules_cylinders_and_a_floor_are_outlined() {
    let dir = scratch("shapes");
    fs::write(
        dir.join("o.toml"),
        "margin = 0.01\n\
         [[obstacle]]\nshape = \"box\"\ncenter = [0.75, -0.1, 0.45]\nhalf_extents = [0.05, 0.08, 0.1]\nrpy = [0.0, 0.0, 0.4]\n\
         [[obstacle]]\nshape = \"capsule\"\ncenter = [0.4, 0.45, 0.3]\nradius = 0.05\nhalf_length = 0.15\n\
         [[obstacle]]\nshape = \"cylinder\"\ncenter = [0.35, -0.35, 0.2]\nradius = 0.06\nhalf_length = 0.2\n\
         [[obstacle]]\nshape = \"half_space\"\npoint = [0.0, 0.0, -0.05]\nnormal = [0.0, 0.0, 1.0]\n",
    )
    .unwrap();
    let (svg, rows, json) = plan(&dir, &["--path", BEZIER_DEMO, "--obstacles", "o.toml"]);
    check_paths(&svg, &rows);
    for (id, _) in VIEWS {
        let v = view(&svg, id);
        for i in 0..3 {
            let (tag, _) = element(v, &format!("{id}-obstacle-{i}")).unwrap_or_else(|| panic!("{id}: no obstacle {i}"));
            // A vertical capsule seen from above is a circle; the rest are hulls.
            let circle = id == "top" && i == 1;
            assert!(tag.starts_with(if circle { "<circle" } else { "<polygon" }), "{tag}");
        }
        // The floor is seen edge-on from the front and the side, face-on from above.
        assert_eq!(element(v, &format!("{id}-half-space-3")).is_some(), id != "top", "{id}");
    }
    assert!(svg.contains("half-spaces drawn only where seen edge-on"));
    // NR does not avoid them; the closest pair is the sample nearest to them, as --json says.
    let min = json["min_clearance_m"].as_f64().unwrap();
    for (mm, m) in closest_pairs(&svg) {
        assert!((mm - min * 1e3).abs() <= 0.1 && (m - min).abs() <= 1e-4, "{mm} mm drawn, min_clearance_m = {min}");
    }
    let _ = fs::remove_dir_all(&dir);
}
