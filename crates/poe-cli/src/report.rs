//! `--report FILE.svg`: the figures a user checks a plan with, drawn by plotters' SVG backend
//! (no system fonts: text is written as SVG `<text>` elements and the viewer picks the font).
//!
//! At the top, three orthographic views of the arm among the obstacles with the tool path
//! ([`crate::report_views`]). Below them panels, each against time t [s], one colour per joint
//! (the legend is at the top):
//! - joint angles θ with the position limits as dashed lines,
//! - joint velocities θ̇ with ± the velocity limits as dashed lines,
//! - joint accelerations θ̈ (the models carry no acceleration limits),
//! - joint torques τ with ± the effort limits as dashed lines,
//! - the tool position error ‖p(θ) − p_d‖ [mm],
//! - the minimum clearance to the obstacles [mm] with the required margin as a dashed line, when
//!   the planner computed one (SI-PoE).
//!
//! Limits that are infinite (a continuous joint, a URDF without `<limit>`) are not drawn. The y
//! range covers the curves and the finite limits, so the margin to each limit is visible.

use crate::report_views;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use poe_core::JointKind;
use poe_ik::Robot;
use poe_ik::collision::Scene;
use poe_ik::plan::Plan;

/// Width of the figure [px].
pub const WIDTH: u32 = 1400;
/// Height of one row of panels [px].
const PANEL_HEIGHT: u32 = 340;
/// Height of the title line [px].
const TITLE_HEIGHT: u32 = 44;
/// Height of one line of the legend [px].
const LEGEND_LINE: u32 = 24;
/// Time slices per curve: a curve keeps at most the lowest and highest sample of each (about 2
/// points per pixel column of a panel), which looks the same and keeps the peaks.
const BUCKETS: usize = 320;
/// Font family written into the SVG (resolved by the viewer).
const FONT: &str = "sans-serif";

/// Panel titles, in drawing order (the tests look for them in the SVG).
pub const TITLES: [&str; 6] = [
    "Joint angles",
    "Joint velocities",
    "Joint accelerations",
    "Joint torques",
    "Tool position error",
    "Minimum clearance",
];

/// What the figure shows.
pub struct Figure<'a> {
    /// The line above the panels, e.g. "poe plan: sawyer, method nr, 1001 samples".
    pub title: String,
    /// The robot: its model (limits) and collision geometry (the views).
    pub robot: &'a Robot,
    pub plan: &'a Plan,
    /// The obstacles the views draw (and the closest approach to them), when the plan has any.
    pub scene: Option<&'a Scene>,
    /// Minimum clearance per sample [m] and the required margin [m], when the planner computed
    /// one.
    pub clearance: Option<(&'a [f64], f64)>,
}

/// One curve: colour and points.
struct Curve {
    color: RGBColor,
    points: Vec<(f64, f64)>,
}

/// A horizontal dashed line at `y`.
struct Limit {
    color: RGBColor,
    y: f64,
}

struct Panel {
    title: String,
    unit: String,
    curves: Vec<Curve>,
    limits: Vec<Limit>,
}

fn joint_color(i: usize) -> RGBColor {
    let (r, g, b) = Palette99::pick(i).rgb();
    RGBColor(r, g, b)
}

const ERROR_COLOR: RGBColor = RGBColor(31, 119, 180);
const LIMIT_COLOR: RGBColor = RGBColor(214, 39, 40);

/// Renders the figure as an SVG document.
///
/// # Errors
/// Only if plotters fails to draw (it writes into a string, so this does not happen in practice).
pub fn svg(fig: &Figure) -> Result<String> {
    let panels = panels(fig);
    let names: Vec<String> = fig.plan.joint_names.clone();
    let legend_lines = legend_layout(&names).last().map_or(1, |e| e.line + 1);
    let header = TITLE_HEIGHT + LEGEND_LINE * legend_lines as u32 + 8;
    let rows = panels.len().div_ceil(2) as u32;
    let height = header + report_views::HEIGHT + rows * PANEL_HEIGHT;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (WIDTH, height)).into_drawing_area();
        let draw = |e: &dyn std::fmt::Display| anyhow!("cannot draw the report: {e}");
        root.fill(&WHITE).map_err(|e| draw(&e))?;
        let (top, rest) = root.split_vertically(header);
        let (_views, body) = rest.split_vertically(report_views::HEIGHT);
        draw_header(&top, &fig.title, &names).map_err(|e| draw(&e))?;
        let areas = body.split_evenly((rows as usize, 2));
        for (area, panel) in areas.iter().zip(&panels) {
            draw_panel(area, panel).map_err(|e| draw(&e))?;
        }
        root.present().map_err(|e| draw(&e))?;
    }
    // The views are written by hand (with ids and data attributes plotters cannot emit), into
    // the space left for them.
    let end = out.rfind("</svg>").ok_or_else(|| anyhow!("cannot draw the report: no </svg>"))?;
    out.insert_str(end, &report_views::svg(fig, header));
    Ok(out)
}

fn panels(fig: &Figure) -> Vec<Panel> {
    let plan = fig.plan;
    let tr = &plan.trajectory;
    let n = tr.dof;
    let joints = fig.robot.model.joints();
    let all_revolute = joints.iter().all(|j| j.kind == JointKind::Revolute);
    let unit = |rev: &str, pri: &str| if all_revolute { rev.to_string() } else { format!("{rev} or {pri}") };
    let per_joint = |value: &dyn Fn(usize, usize) -> f64| -> Vec<Curve> {
        (0..n)
            .map(|i| Curve { color: joint_color(i), points: (0..tr.len()).map(|k| (tr.t[k], value(k, i))).collect() })
            .collect()
    };
    let limits = |value: &dyn Fn(usize) -> [f64; 2]| -> Vec<Limit> {
        (0..n).flat_map(|i| value(i).map(|y| Limit { color: joint_color(i), y })).filter(|l| l.y.is_finite()).collect()
    };
    let mut panels = vec![
        Panel {
            title: TITLES[0].to_string(),
            unit: unit("θ [rad]", "m"),
            curves: per_joint(&|k, i| tr.q(k)[i]),
            limits: limits(&|i| [joints[i].limits.lower, joints[i].limits.upper]),
        },
        Panel {
            title: TITLES[1].to_string(),
            unit: unit("θ̇ [rad/s]", "m/s"),
            curves: per_joint(&|k, i| tr.qd(k)[i]),
            limits: limits(&|i| [-joints[i].limits.velocity, joints[i].limits.velocity]),
        },
        Panel {
            title: TITLES[2].to_string(),
            unit: unit("θ̈ [rad/s²]", "m/s²"),
            curves: per_joint(&|k, i| tr.qdd(k)[i]),
            limits: Vec::new(),
        },
        Panel {
            title: TITLES[3].to_string(),
            unit: unit("τ [N·m]", "N"),
            curves: per_joint(&|k, i| plan.tau(k)[i]),
            limits: limits(&|i| [-joints[i].limits.effort, joints[i].limits.effort]),
        },
        Panel {
            title: TITLES[4].to_string(),
            unit: "‖p − p_d‖ [mm]".to_string(),
            curves: vec![Curve {
                color: ERROR_COLOR,
                points: (0..tr.len())
                    .map(|k| {
                        let e = match (plan.achieved.get(k), plan.desired.get(k)) {
                            (Some(a), Some(d)) => (a.translation - d.translation).norm() * 1e3,
                            _ => f64::NAN,
                        };
                        (tr.t[k], e)
                    })
                    .collect(),
            }],
            limits: Vec::new(),
        },
    ];
    if let Some((clearance, margin)) = fig.clearance {
        panels.push(Panel {
            title: TITLES[5].to_string(),
            unit: "clearance [mm]".to_string(),
            curves: vec![Curve {
                color: ERROR_COLOR,
                points: tr.t.iter().zip(clearance).map(|(t, c)| (*t, c * 1e3)).collect(),
            }],
            limits: vec![Limit { color: LIMIT_COLOR, y: margin * 1e3 }, Limit { color: RGBColor(0, 0, 0), y: 0.0 }],
        });
    }
    panels
}

/// Where a legend entry goes: its line and x position.
struct LegendEntry {
    line: usize,
    x: i32,
}

/// Estimated width of `text` at `size` px (plotters' own estimate without a font backend).
pub(crate) fn text_width(text: &str, size: f64) -> i32 {
    (size / 1.24 / 1.24 * 0.7 * text.chars().count() as f64).round() as i32
}

fn legend_layout(names: &[String]) -> Vec<LegendEntry> {
    let mut entries = Vec::with_capacity(names.len() + 1);
    let (mut line, mut x) = (0usize, 20i32);
    let labels = names.iter().map(String::as_str).chain(std::iter::once("limit"));
    for name in labels {
        let w = 34 + text_width(name, 15.0) + 24;
        if x + w > WIDTH as i32 - 20 && x > 20 {
            line += 1;
            x = 20;
        }
        entries.push(LegendEntry { line, x });
        x += w;
    }
    entries
}

fn draw_header<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    names: &[String],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    area.draw(&Text::new(title.to_string(), (20, 12), (FONT, 22).into_font().color(&BLACK)))?;
    let layout = legend_layout(names);
    for (i, entry) in layout.iter().enumerate() {
        let y = TITLE_HEIGHT as i32 + entry.line as i32 * LEGEND_LINE as i32 + 8;
        let (x0, x1) = (entry.x, entry.x + 28);
        if i < names.len() {
            let style = joint_color(i).stroke_width(3);
            area.draw(&PathElement::new(vec![(x0, y), (x1, y)], style))?;
            area.draw(&Text::new(names[i].clone(), (x1 + 6, y - 8), (FONT, 15).into_font().color(&BLACK)))?;
        } else {
            let style = RGBColor(90, 90, 90).stroke_width(1);
            for s in (x0..x1).step_by(10) {
                area.draw(&PathElement::new(vec![(s, y), ((s + 6).min(x1), y)], style))?;
            }
            let label = "limit (dashed)";
            area.draw(&Text::new(label, (x1 + 6, y - 8), (FONT, 15).into_font().color(&BLACK)))?;
        }
    }
    Ok(())
}

/// The y range covering every finite value and limit, padded by 5 %.
fn y_range(panel: &Panel) -> (f64, f64) {
    let values = panel.curves.iter().flat_map(|c| c.points.iter().map(|p| p.1)).chain(panel.limits.iter().map(|l| l.y));
    let (lo, hi) =
        values.filter(|y| y.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| (lo.min(y), hi.max(y)));
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let t = panel.curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)).filter(|t| t.is_finite());
    let (t0, t1) = t.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| (a.min(t), b.max(t)));
    let (t0, t1) = if t0.is_finite() && t1 > t0 { (t0, t1) } else { (0.0, 1.0) };
    let (lo, hi) = y_range(panel);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 19))
        .margin(12)
        .margin_right(30)
        .x_label_area_size(38)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(panel.unit.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .y_label_formatter(&|v| tick_label(*v, hi - lo))
        .draw()?;
    for limit in &panel.limits {
        chart.draw_series(DashedLineSeries::new(
            vec![(t0, limit.y), (t1, limit.y)],
            8,
            6,
            limit.color.mix(0.85).stroke_width(1),
        ))?;
    }
    for curve in &panel.curves {
        // A non-finite value (never in a checked plan) breaks the curve instead of the range.
        for run in curve.points.split(|p| !p.1.is_finite()).filter(|r| !r.is_empty()) {
            chart.draw_series(LineSeries::new(decimate(run, BUCKETS), curve.color.stroke_width(2)))?;
        }
    }
    Ok(())
}

/// A y tick label of `v` on an axis spanning `span`: enough decimals to tell about ten ticks
/// apart (at least one), or scientific notation below a span of 0.01 (e.g. a position error of
/// nanometres); never "-0".
fn tick_label(v: f64, span: f64) -> String {
    if span < 1e-2 {
        return if v == 0.0 { "0".to_string() } else { format!("{v:.1e}") };
    }
    let decimals = (-(span / 10.0).log10()).ceil().clamp(1.0, 4.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') { s[1..].to_string() } else { s }
}

/// The points of `points` (in time order) that draw the same curve at `buckets` time slices: the
/// first and the last, and the lowest and highest of each slice, in time order.
fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets + 2 {
        return points.to_vec();
    }
    let (t0, t1) = (points[0].0, points[points.len() - 1].0);
    let width = (t1 - t0) / buckets as f64;
    let mut out = vec![points[0]];
    let mut start = 1;
    while start < points.len() - 1 {
        let slice = ((points[start].0 - t0) / width).floor();
        let mut end = start + 1;
        while end < points.len() - 1 && ((points[end].0 - t0) / width).floor() == slice {
            end += 1;
        }
        let run = &points[start..end];
        let lo = run.iter().enumerate().min_by(|a, b| a.1.1.total_cmp(&b.1.1)).map_or(0, |(i, _)| i);
        let hi = run.iter().enumerate().max_by(|a, b| a.1.1.total_cmp(&b.1.1)).map_or(0, |(i, _)| i);
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(run[a]);
        if b != a {
            out.push(run[b]);
        }
        start = end;
    }
    out.push(points[points.len() - 1]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn y_ranges_are_never_empty() {
        let flat = Panel {
            title: String::new(),
            unit: String::new(),
            curves: vec![Curve { color: ERROR_COLOR, points: vec![(0.0, 0.0), (1.0, 0.0)] }],
            limits: Vec::new(),
        };
        assert_eq!(y_range(&flat), (-1.0, 1.0));
        let limited = Panel {
            title: String::new(),
            unit: String::new(),
            curves: vec![Curve { color: ERROR_COLOR, points: vec![(0.0, 0.5), (1.0, f64::NAN)] }],
            limits: vec![Limit { color: LIMIT_COLOR, y: -1.5 }, Limit { color: LIMIT_COLOR, y: f64::INFINITY }],
        };
        let (lo, hi) = y_range(&limited);
        assert!(lo < -1.5 && hi > 0.5 && hi.is_finite(), "{lo} {hi}");
    }

    #[test]
    fn tick_labels_tell_ticks_apart() {
        assert_eq!(tick_label(80.0, 180.0), "80.0");
        assert_eq!(tick_label(0.25, 0.6), "0.25");
        assert_eq!(tick_label(-0.0001, 0.6), "0.00");
        assert_eq!(tick_label(2.5e-7, 1e-6), "2.5e-7");
        assert_eq!(tick_label(0.0, 1e-6), "0");
    }

    #[test]
    fn decimation_keeps_the_ends_and_the_peaks() {
        let points: Vec<(f64, f64)> = (0..10_001).map(|k| (k as f64 * 1e-3, (k as f64 * 1e-2).sin())).collect();
        let d = decimate(&points, 100);
        assert!(d.len() <= 202 && d.len() > 100, "{}", d.len());
        assert_eq!((d[0], d[d.len() - 1]), (points[0], points[10_000]));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        let peak = |p: &[(f64, f64)]| p.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(peak(&d), peak(&points));
        let short = &points[..50];
        assert_eq!(decimate(short, 100), short.to_vec());
    }

    /// A short plan of the Sawyer swinging joint 1, with a made-up clearance curve.
    fn figure_svg(clearance: Option<(&[f64], f64)>) -> String {
        use poe_ik::path::cartesian::CartesianTrajectory;
        use poe_ik::path::joint::JointTrajectory;
        use poe_ik::path::time_scaling::TimeScaling;
        let robot = Robot::sawyer();
        let model = &robot.model;
        let mut traj = JointTrajectory::new(7);
        let times: Vec<f64> = (0..=50).map(|k| k as f64 * 0.02).collect();
        for &t in &times {
            let q = [0.3 * t, -0.3, 0.0, 0.6, 0.0, -0.3, 0.0];
            traj.push(t, &q, &[0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], &[0.0; 7]);
        }
        let mut data = poe_core::Data::new(model);
        let start = model.fk_space(&mut data, traj.q(0)).unwrap();
        let hold = CartesianTrajectory::line(&start, &start, 1.0, TimeScaling::Quintic).sample_times(&times);
        let env = poe_core::Environment::default();
        let names = poe_core::robots::SAWYER_JOINT_NAMES.map(String::from).to_vec();
        let plan = Plan::evaluate(
            model,
            poe_ik::plan::Label { method: "test", joint_names: names, compute_time_s: 0.0 },
            traj,
            &hold,
            &env,
            true,
        )
        .unwrap();
        svg(&Figure { title: "test".into(), robot: &robot, plan: &plan, scene: None, clearance }).unwrap()
    }

    #[test]
    fn the_clearance_panel_is_drawn_only_when_given() {
        let clearance: Vec<f64> = (0..=50).map(|k| 0.05 + 0.001 * k as f64).collect();
        let with = figure_svg(Some((&clearance, 0.02)));
        for title in TITLES {
            assert!(with.contains(title), "no {title}");
        }
        if let Ok(path) = std::env::var("POE_KEEP_REPORT_SVG") {
            std::fs::write(path, &with).unwrap();
        }
        let without = figure_svg(None);
        assert!(!without.contains(TITLES[5]));
        for svg in [&with, &without] {
            let tree = resvg::usvg::Tree::from_str(svg, &resvg::usvg::Options::default()).expect("not well formed");
            assert!(tree.size().height() >= 3.0 * PANEL_HEIGHT as f32);
        }
    }

    #[test]
    fn long_legends_wrap() {
        let names: Vec<String> = (0..40).map(|i| format!("a_rather_long_joint_name_{i}")).collect();
        let layout = legend_layout(&names);
        assert!(layout.last().unwrap().line > 0);
        assert!(layout.iter().all(|e| e.x >= 20 && e.x < WIDTH as i32));
    }
}
