//! Writing a PoE model as URDF ([`to_urdf`], [`to_urdf_with_geometry`]).

#[cfg(doc)]
use super::{load_str, robot_geometry};
use nalgebra::Vector3;
use poe_core::se3::Pose;
use poe_core::so3::rotation_to_rpy;
use poe_core::{JointKind, Model};
use poe_ik::collision::{Part, PartShape, RobotGeometry};
use poe_ik::display::{LinkShape, RobotDisplay, ShapeGeometry};

fn fmt_vec(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

fn fmt_origin(t: &Pose) -> String {
    let (r, p, y) = rotation_to_rpy(&t.rotation);
    format!("<origin xyz=\"{}\" rpy=\"{} {} {}\"/>", fmt_vec(&t.translation), r, p, y)
}

/// `s` as XML attribute text.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// Writes `model` as a URDF document named `robot_name`.
///
/// Link k's frame is poe's internal joint frame k (z along the joint axis, `<axis xyz="0 0 1"/>`),
/// each joint's origin is the home transform from its parent link's joint frame (the previous
/// one on a chain), the inertial of link k is its CG frame seen from joint frame k, and the tool
/// is a fixed child link of the tool's link named after [`Model::tool_name`]. Every joint of a
/// tree is written, a mimic joint with `<mimic joint=… multiplier=… offset=…/>`. Numbers are written in Rust's shortest round-trip form, so loading the
/// result with [`load_str`] reproduces the model to rounding (≈1e-15).
pub fn to_urdf(model: &Model, robot_name: &str) -> String {
    to_urdf_with_geometry(model, robot_name, &RobotGeometry::default())
}

/// [`to_urdf`] with `geometry`'s parts as `<collision>` elements of their links (spheres,
/// cylinders, capsules and boxes, origins in the link frames; a convex hull as its bounding box), so that loading the document with
/// [`load_str`] and [`robot_geometry`] gives the same geometry back (to rounding).
pub fn to_urdf_with_geometry(model: &Model, robot_name: &str, geometry: &RobotGeometry) -> String {
    write_urdf(model, robot_name, geometry, &RobotDisplay::default(), false)
}

/// The robot description a viewer draws (the `/robot_description` and `robot.urdf` of a plan
/// file): [`to_urdf`] with `<visual>` and `<collision>` elements on the links, in poe's link
/// frames (the frames of `/tf`).
///
/// - Visuals: `display.visuals` as the user's URDF wrote them (meshes by the same URI, scale
///   and colour); else its collision elements; else `geometry`'s parts (the built-in Sawyer's
///   primitives from the official URDF, in Sawyer red and dark grey).
/// - Collisions: `display.collisions` as written; else `geometry`'s parts.
///
/// A convex-hull part (read from a mesh) is written as its bounding box, as in
/// [`to_urdf_with_geometry`]; the plan file also draws it exactly, as a triangle list.
pub fn to_urdf_display(model: &Model, robot_name: &str, geometry: &RobotGeometry, display: &RobotDisplay) -> String {
    write_urdf(model, robot_name, geometry, display, true)
}

/// The colour a part of `geometry` is drawn in when the robot has no visuals of its own: the
/// fixed base and the head dark grey, the moving links Sawyer red (RGBA).
pub fn part_color(part: &Part) -> [f64; 4] {
    if part.link == 0 || part.name.contains("head") { [0.22, 0.23, 0.25, 1.0] } else { [0.72, 0.1, 0.1, 1.0] }
}

fn part_xml(p: &Part) -> (Pose, String) {
    match p.shape {
        // URDF has no hull primitive: its axis-aligned bounding box in the part frame, which
        // contains it (a conservative stand-in).
        PartShape::ConvexHull { ref vertices } => {
            let (lo, hi) = vertices
                .iter()
                .fold((Vector3::repeat(f64::INFINITY), Vector3::repeat(f64::NEG_INFINITY)), |(lo, hi), v| {
                    (lo.inf(v), hi.sup(v))
                });
            (p.home.mul(&Pose::from_translation((lo + hi) * 0.5)), format!("<box size=\"{}\"/>", fmt_vec(&(hi - lo))))
        }
        PartShape::Sphere { radius } => (p.home, format!("<sphere radius=\"{radius}\"/>")),
        PartShape::Cylinder { radius, half_length } => {
            (p.home, format!("<cylinder radius=\"{radius}\" length=\"{}\"/>", 2.0 * half_length))
        }
        PartShape::Capsule { radius, half_length } => {
            (p.home, format!("<capsule radius=\"{radius}\" length=\"{}\"/>", 2.0 * half_length))
        }
        PartShape::Cuboid { half_extents } => (p.home, format!("<box size=\"{}\"/>", fmt_vec(&(half_extents * 2.0)))),
    }
}

fn shape_xml(g: &ShapeGeometry) -> String {
    match g {
        ShapeGeometry::Sphere { radius } => format!("<sphere radius=\"{radius}\"/>"),
        ShapeGeometry::Box { half_extents } => format!("<box size=\"{}\"/>", fmt_vec(&(half_extents * 2.0))),
        ShapeGeometry::Cylinder { radius, length } => format!("<cylinder radius=\"{radius}\" length=\"{length}\"/>"),
        ShapeGeometry::Capsule { radius, length } => format!("<capsule radius=\"{radius}\" length=\"{length}\"/>"),
        ShapeGeometry::Mesh { filename, scale } => {
            format!("<mesh filename=\"{}\" scale=\"{} {} {}\"/>", esc(filename), scale[0], scale[1], scale[2])
        }
    }
}

/// One `<visual>` or `<collision>` element (`tag`) at `origin` (in the link frame).
fn element(tag: &str, name: &str, origin: &Pose, shape: &str, color: Option<[f64; 4]>, k: usize) -> String {
    let material = match color {
        Some([r, g, b, a]) if tag == "visual" => {
            format!("      <material name=\"poe_color_{k}\"><color rgba=\"{r} {g} {b} {a}\"/></material>\n")
        }
        _ => String::new(),
    };
    format!(
        "    <{tag} name=\"{}\">\n      {}\n      <geometry>{shape}</geometry>\n{material}    </{tag}>\n",
        esc(name),
        fmt_origin(origin)
    )
}

fn write_urdf(
    model: &Model,
    robot_name: &str,
    geometry: &RobotGeometry,
    display: &RobotDisplay,
    visuals: bool,
) -> String {
    let counter = std::cell::Cell::new(0usize);
    let collisions = |link: usize| -> String {
        let frame = if link == 0 { Pose::IDENTITY } else { *model.joint_home(link - 1) };
        let mut out = String::new();
        let mut push = |tag: &str, name: &str, home: &Pose, shape: String, color: Option<[f64; 4]>| {
            let k = counter.get();
            counter.set(k + 1);
            out.push_str(&element(tag, name, &frame.inv_mul(home), &shape, color, k));
        };
        let shapes = |list: &[LinkShape]| list.iter().filter(|s| s.link == link).cloned().collect::<Vec<_>>();
        let parts = || geometry.parts.iter().filter(|p| p.link == link);
        if visuals {
            let own = if display.visuals.is_empty() { &display.collisions } else { &display.visuals };
            if own.is_empty() {
                for p in parts() {
                    let (home, shape) = part_xml(p);
                    push("visual", &p.name, &home, shape, Some(part_color(p)));
                }
            } else {
                for s in shapes(own) {
                    push("visual", &s.name, &s.home, shape_xml(&s.geometry), s.color);
                }
            }
        }
        if display.collisions.is_empty() || !visuals {
            for p in parts() {
                let (home, shape) = part_xml(p);
                push("collision", &p.name, &home, shape, None);
            }
        } else {
            for s in shapes(&display.collisions) {
                push("collision", &s.name, &s.home, shape_xml(&s.geometry), None);
            }
        }
        out
    };
    let mut s = String::new();
    s.push_str(&format!(
        "<?xml version=\"1.0\"?>\n<!-- Written by poe-core {} from its PoE model. Twist order (w, v); SI units. -->\n",
        env!("CARGO_PKG_VERSION")
    ));
    s.push_str(&format!("<robot name=\"{}\">\n", esc(robot_name)));
    // Every link and joint gets a name of its own: the chain's names first (two model names
    // can be equal, as poe_core::Name keeps 63 bytes), then the base ("base") and the tool link
    // (the tool frame's name, which is the last link's when the tip follows a movable joint).
    let (link_names, base, tool) = {
        let mut used = std::collections::HashSet::new();
        let mut claim = |mut n: String, suffix: &str| {
            while !used.insert(n.clone()) {
                n.push_str(suffix);
            }
            n
        };
        let links: Vec<String> = model.links().iter().map(|l| claim(l.name.as_str().to_string(), "_1")).collect();
        let base = claim("base".to_string(), "_0");
        let tool = claim(model.tool_name().to_string(), "_tool");
        (links, base, tool)
    };
    let (joint_names, fixed) = {
        let mut used = std::collections::HashSet::new();
        let mut claim = |mut n: String, suffix: &str| {
            while !used.insert(n.clone()) {
                n.push_str(suffix);
            }
            n
        };
        let joints: Vec<String> = model.all_joints().iter().map(|j| claim(j.name.as_str().to_string(), "_1")).collect();
        let fixed = claim(format!("{tool}_fixed"), "_0");
        (joints, fixed)
    };
    match collisions(0).as_str() {
        "" => s.push_str(&format!("  <link name=\"{}\"/>\n", esc(&base))),
        c => s.push_str(&format!("  <link name=\"{}\">\n{c}  </link>\n", esc(&base))),
    }
    let link_name = |link: usize| if link == 0 { esc(&base) } else { esc(&link_names[link - 1]) };
    for (i, (joint, link)) in model.all_joints().iter().zip(model.links()).enumerate() {
        let parent = link_name(model.parent(i));
        let lname = esc(&link_names[i]);
        let cg = model.joint_home(i).inv_mul(&link.cg_home);
        s.push_str(&format!("  <link name=\"{lname}\">\n"));
        if link.mass > 0.0 {
            let it = &link.inertia;
            s.push_str(&format!(
                "    <inertial>\n      {}\n      <mass value=\"{}\"/>\n      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>\n",
                fmt_origin(&cg),
                link.mass,
                it[(0, 0)],
                it[(0, 1)],
                it[(0, 2)],
                it[(1, 1)],
                it[(1, 2)],
                it[(2, 2)]
            ));
        }
        s.push_str(&collisions(i + 1));
        s.push_str("  </link>\n");
        let kind = match joint.kind {
            JointKind::Revolute if joint.limits.lower.is_finite() || joint.limits.upper.is_finite() => "revolute",
            JointKind::Revolute => "continuous",
            JointKind::Prismatic => "prismatic",
        };
        let l = &joint.limits;
        let num = |x: f64| {
            if x.is_finite() {
                x.to_string()
            } else if x > 0.0 {
                "1e300".to_string()
            } else {
                "-1e300".to_string()
            }
        };
        // Unlimited velocity/effort are written as 0, which the loader reads back as unlimited.
        let rate = |x: f64| if x.is_finite() { x.to_string() } else { "0".to_string() };
        let position = if kind == "continuous" {
            String::new()
        } else {
            format!("lower=\"{}\" upper=\"{}\" ", num(l.lower), num(l.upper))
        };
        let mimic = match joint.mimic {
            Some(m) => format!(
                "    <mimic joint=\"{}\" multiplier=\"{}\" offset=\"{}\"/>\n",
                esc(&joint_names[m.master]),
                m.multiplier,
                m.offset
            ),
            None => String::new(),
        };
        s.push_str(&format!(
            "  <joint name=\"{}\" type=\"{kind}\">\n    {}\n    <parent link=\"{parent}\"/>\n    <child link=\"{lname}\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit {position}effort=\"{}\" velocity=\"{}\"/>\n{mimic}  </joint>\n",
            esc(&joint_names[i]),
            fmt_origin(model.joint_relative_home(i)),
            rate(l.effort),
            rate(l.velocity),
        ));
    }
    let parent = link_name(model.tool_link());
    let (tool, fixed) = (esc(&tool), esc(&fixed));
    s.push_str(&format!(
        "  <link name=\"{tool}\"/>\n  <joint name=\"{fixed}\" type=\"fixed\">\n    {}\n    <parent link=\"{parent}\"/>\n    <child link=\"{tool}\"/>\n  </joint>\n</robot>\n",
        fmt_origin(model.tool_in_joint())
    ));
    s
}
