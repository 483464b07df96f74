//! The position-aware URDF reader: XML text → urdf-rs's own types ([`urdf_rs::Robot`], `Link`,
//! `Joint`, …) plus a side table of where each link and joint is in the text ([`Positions`]).
//!
//! 1. [`outline`] scans the tags once, without recursion (quote-aware; comments, CDATA,
//!    processing instructions and declarations skipped), refuses a nesting deeper than
//!    [`MAX_XML_DEPTH`] with its line, and keeps the open elements (so a truncated document can
//!    say which element it ends in).
//! 2. roxmltree parses the text into a flat node vector (no recursion on depth; DTDs refused, so
//!    no entity expansion: a "billion laughs" document is an error at once).
//! 3. [`read`] walks the fixed shape of a URDF (robot → link/joint → their children) and builds
//!    the urdf-rs values, checking every number where it is read: each error names the element,
//!    the attribute, the link or joint and the line.
//!
//! Defaults follow the URDF specification (<https://wiki.ros.org/urdf/XML>, and urdf-rs 0.10 for
//! the versioned rules): a missing `<origin>` is the identity, a missing `<axis>` is (1, 0, 0),
//! a missing `<limit>` or limit attribute is 0 before URDF 1.2 and unlimited (±∞) from 1.2 on;
//! `quat_xyzw` on `<origin>` is read from URDF 1.1 on. Elements outside the URDF vocabulary
//! (`<gazebo>`, `<transmission>`, `xacro:` elements, …) are ignored, as ROS does.

use super::UrdfError;
use crate::input::MAX_XML_DEPTH;
use roxmltree::{Document, Node, ParsingOptions};

/// Most XML nodes (elements, texts, comments) read from one document: a URDF of a few hundred
/// links has ~10⁴; 4·10⁶ bounds the tree's memory (≈ 60 bytes a node) for a hostile 64 MiB file.
pub const MAX_XML_NODES: u32 = 4_000_000;

/// A place in the text: 1-based line and column (in characters).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Pos {
    pub line: usize,
    pub column: usize,
}

/// Where the links and joints of a [`urdf_rs::Robot`] are in the text (same indices).
#[derive(Clone, Debug, Default)]
pub struct Positions {
    /// The `<robot>` element.
    pub robot: Pos,
    /// Each `<link>` element.
    pub links: Vec<Pos>,
    /// Each link's `<inertial>` element, if it has one (same indices as `links`).
    pub inertials: Vec<Option<Pos>>,
    /// Each `<joint>` element and its parts.
    pub joints: Vec<JointPos>,
    /// Some element of the document is in the xacro namespace (an unexpanded xacro file).
    pub xacro: bool,
}

/// Where a `<joint>` and its `<parent>`, `<child>` and `<mimic>` elements are.
#[derive(Clone, Copy, Debug, Default)]
pub struct JointPos {
    pub at: Pos,
    pub parent: Pos,
    pub child: Pos,
    pub mimic: Option<Pos>,
}

/// An element still open at the end of the scan: its name and line.
pub(crate) type Open = (String, usize);

/// Scans the tags of `text` without recursion; the elements left open at its end.
///
/// # Errors
/// An element nested deeper than [`MAX_XML_DEPTH`], with its line.
pub(crate) fn outline(text: &str) -> Result<Vec<Open>, String> {
    let b = text.as_bytes();
    let mut stack: Vec<Open> = Vec::new();
    let (mut i, mut line, mut counted) = (0usize, 1usize, 0usize);
    let mut line_at = |to: usize| {
        line += b[counted..to].iter().filter(|&&c| c == b'\n').count();
        counted = to;
        line
    };
    let find =
        |from: usize, end: &[u8]| b[from..].windows(end.len()).position(|w| w == end).map(|p| from + p + end.len());
    while let Some(off) = b[i..].iter().position(|&c| c == b'<') {
        i += off;
        let rest = &b[i..];
        let next = if rest.starts_with(b"<!--") {
            find(i + 4, b"-->")
        } else if rest.starts_with(b"<![CDATA[") {
            find(i + 9, b"]]>")
        } else if rest.starts_with(b"<?") {
            find(i + 2, b"?>")
        } else if rest.starts_with(b"<!") {
            find(i + 2, b">")
        } else {
            let closing = rest.starts_with(b"</");
            let start = i + 1 + usize::from(closing);
            let name_len = b[start..]
                .iter()
                .position(|&c| c.is_ascii_whitespace() || c == b'>' || c == b'/')
                .unwrap_or(b.len() - start);
            let name = String::from_utf8_lossy(&b[start..start + name_len]).into_owned();
            // The tag ends at the first '>' outside quotes.
            let (mut j, mut quote) = (start + name_len, None);
            while j < b.len() {
                match (quote, b[j]) {
                    (None, q @ (b'"' | b'\'')) => quote = Some(q),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            if j == b.len() {
                // An unterminated tag: it is open if it is a start tag.
                if !closing {
                    stack.push((name, line_at(i)));
                }
                return Ok(stack);
            }
            if closing {
                stack.pop();
            } else if b[j - 1] != b'/' {
                let l = line_at(i);
                if stack.len() == MAX_XML_DEPTH {
                    return Err(format!("elements nested deeper than {MAX_XML_DEPTH} levels (line {l})"));
                }
                stack.push((name, l));
            }
            Some(j + 1)
        };
        match next {
            Some(n) => i = n,
            None => return Ok(stack),
        }
    }
    Ok(stack)
}

/// Line starts of a text, for byte offset → line and column.
struct Lines<'a> {
    text: &'a str,
    starts: Vec<usize>,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        let starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        Lines { text, starts }
    }
    fn pos(&self, offset: usize) -> Pos {
        let line = self.starts.partition_point(|&s| s <= offset).max(1);
        let start = self.starts[line - 1];
        let column = 1 + self.text.get(start..offset).map_or(0, |s| s.chars().count());
        Pos { line, column }
    }
}

/// A value shown in a message: at most 40 characters.
fn shown(v: &str) -> String {
    let mut s: String = v.chars().take(40).collect();
    if v.chars().count() > 40 {
        s.push('…');
    }
    s
}

/// The reader: the document, its line table and the URDF version.
struct Reader<'a, 'input> {
    lines: Lines<'a>,
    ns: Option<&'a str>,
    version: (u32, u32),
    /// What the lenient reading decided (a cosmetic element ignored, with its line).
    notes: std::cell::RefCell<Vec<String>>,
    /// Lines of the `<texture>` elements without `filename` (one note lists them all).
    textures: std::cell::RefCell<Vec<usize>>,
    _doc: std::marker::PhantomData<&'input ()>,
}

type R<T> = Result<T, UrdfError>;

fn parse_error(message: String) -> UrdfError {
    UrdfError::Parse { message }
}

impl<'a, 'input: 'a> Reader<'a, 'input> {
    fn at(&self, n: Node) -> Pos {
        self.lines.pos(n.range().start)
    }
    fn line(&self, n: Node) -> usize {
        self.at(n).line
    }
    /// A URDF element: in no namespace, or in the `<robot>` element's default one.
    fn is(&self, n: &Node, tag: &str) -> bool {
        n.is_element() && n.tag_name().name() == tag && n.tag_name().namespace() == self.ns
    }
    fn children<'n>(&self, n: Node<'n, 'input>, tag: &'n str) -> impl Iterator<Item = Node<'n, 'input>> + 'n
    where
        'a: 'n,
    {
        let ns = self.ns;
        n.children().filter(move |c| c.is_element() && c.tag_name().name() == tag && c.tag_name().namespace() == ns)
    }
    /// The one `<tag>` child of `n`, if any; two are an error.
    fn child<'n>(&self, n: Node<'n, 'input>, tag: &'n str, owner: &str) -> R<Option<Node<'n, 'input>>>
    where
        'a: 'n,
    {
        let mut it = self.children(n, tag);
        let first = it.next();
        if let (Some(f), Some(s)) = (first, it.next()) {
            return Err(parse_error(format!(
                "{owner} has two <{tag}> elements (lines {} and {})",
                self.line(f),
                self.line(s)
            )));
        }
        Ok(first)
    }
    fn required<'n>(&self, n: Node<'n, 'input>, tag: &'n str, owner: &str) -> R<Node<'n, 'input>>
    where
        'a: 'n,
    {
        self.child(n, tag, owner)?
            .ok_or_else(|| parse_error(format!("{owner} (line {}) has no <{tag}> element", self.line(n))))
    }
    fn attr_str(&self, n: Node<'_, 'input>, name: &str, owner: &str) -> R<String> {
        n.attribute(name).map(str::to_string).ok_or_else(|| {
            parse_error(format!("{owner}: <{}> at line {} has no {name} attribute", n.tag_name().name(), self.line(n)))
        })
    }
    /// `name="…"` of `n` as numbers (exactly `count` of them when given); `None` when absent.
    fn numbers(&self, n: Node<'_, 'input>, name: &str, count: usize, owner: &str, finite: bool) -> R<Option<Vec<f64>>> {
        let Some(v) = n.attribute(name) else { return Ok(None) };
        let el = || format!("{owner}: <{} {name}=\"{}\"> at line {}", n.tag_name().name(), shown(v), self.line(n));
        let mut out = Vec::with_capacity(count);
        for tok in v.split_whitespace() {
            let x: f64 = tok.parse().map_err(|_| parse_error(format!("{}: '{}' is not a number", el(), shown(tok))))?;
            if x.is_nan() || (finite && x.is_infinite()) {
                return Err(UrdfError::NonFinite { what: el() });
            }
            out.push(x);
        }
        if out.len() != count {
            let what = if count == 1 { "a number".to_string() } else { format!("{count} numbers") };
            return Err(parse_error(format!("{}: expected {what}, found {}", el(), out.len())));
        }
        Ok(Some(out))
    }
    fn num(&self, n: Node<'_, 'input>, name: &str, owner: &str) -> R<Option<f64>> {
        Ok(self.numbers(n, name, 1, owner, true)?.map(|v| v[0]))
    }
    fn num_req(&self, n: Node<'_, 'input>, name: &str, owner: &str) -> R<f64> {
        self.num(n, name, owner)?.ok_or_else(|| {
            parse_error(format!("{owner}: <{}> at line {} has no {name} attribute", n.tag_name().name(), self.line(n)))
        })
    }
    fn vec3(&self, n: Node<'_, 'input>, name: &str, owner: &str) -> R<Option<urdf_rs::Vec3>> {
        Ok(self.numbers(n, name, 3, owner, true)?.map(|v| urdf_rs::Vec3([v[0], v[1], v[2]])))
    }

    fn origin(&self, parent: Node<'_, 'input>, owner: &str) -> R<urdf_rs::Pose> {
        let Some(o) = self.child(parent, "origin", owner)? else { return Ok(urdf_rs::Pose::default()) };
        let xyz = self.vec3(o, "xyz", owner)?.unwrap_or_default();
        let mut rpy = self.vec3(o, "rpy", owner)?;
        if self.version >= (1, 1)
            && let Some(q) = self.numbers(o, "quat_xyzw", 4, owner, true)?
        {
            if rpy.is_some() {
                return Err(parse_error(format!(
                    "{owner}: <origin> at line {} has both rpy and quat_xyzw",
                    self.line(o)
                )));
            }
            rpy = Some(urdf_rs::Vec3(quaternion_to_rpy([q[0], q[1], q[2], q[3]])));
        }
        Ok(urdf_rs::Pose { xyz, rpy: rpy.unwrap_or_default() })
    }

    fn geometry(&self, parent: Node<'_, 'input>, owner: &str) -> R<urdf_rs::Geometry> {
        let g = self.required(parent, "geometry", owner)?;
        let positive = |n: Node<'_, 'input>, name: &str, xs: &[f64]| -> R<()> {
            if self.version >= (1, 2) && !xs.iter().all(|&x| x > 0.0) {
                return Err(parse_error(format!(
                    "{owner}: <{} {name}> at line {} must be positive (URDF 1.2)",
                    n.tag_name().name(),
                    self.line(n)
                )));
            }
            Ok(())
        };
        for s in g.children().filter(|c| c.is_element() && c.tag_name().namespace() == self.ns) {
            let geometry = match s.tag_name().name() {
                "box" => {
                    let size = self.vec3(s, "size", owner)?.ok_or_else(|| self.missing(s, "size", owner))?;
                    positive(s, "size", &size.0)?;
                    urdf_rs::Geometry::Box { size }
                }
                "sphere" => {
                    let radius = self.num_req(s, "radius", owner)?;
                    positive(s, "radius", &[radius])?;
                    urdf_rs::Geometry::Sphere { radius }
                }
                tag @ ("cylinder" | "capsule") => {
                    let radius = self.num_req(s, "radius", owner)?;
                    let length = self.num_req(s, "length", owner)?;
                    positive(s, "radius and length", &[radius, length])?;
                    if tag == "cylinder" {
                        urdf_rs::Geometry::Cylinder { radius, length }
                    } else {
                        urdf_rs::Geometry::Capsule { radius, length }
                    }
                }
                "mesh" => urdf_rs::Geometry::Mesh {
                    filename: self.attr_str(s, "filename", owner)?,
                    scale: self.vec3(s, "scale", owner)?,
                },
                _ => continue,
            };
            return Ok(geometry);
        }
        Err(parse_error(format!(
            "{owner}: <geometry> at line {} has no <box>, <cylinder>, <capsule>, <sphere> or <mesh>",
            self.line(g)
        )))
    }

    fn missing(&self, n: Node<'_, 'input>, name: &str, owner: &str) -> UrdfError {
        parse_error(format!("{owner}: <{}> at line {} has no {name} attribute", n.tag_name().name(), self.line(n)))
    }

    /// Notes that a cosmetic element was ignored, and why.
    fn ignored(&self, what: &str, e: UrdfError) {
        self.notes.borrow_mut().push(format!("{what} ignored (cosmetic, as urdfdom does): {e}"));
    }

    /// A `<material>`: cosmetic, so never an error (urdfdom is as lenient): a malformed
    /// `<color>` or a `<texture>` without `filename` is left out, with a note naming its line.
    fn material(&self, m: Node<'_, 'input>, owner: &str) -> urdf_rs::Material {
        let color = self.children(m, "color").next().and_then(|c| {
            let read =
                self.numbers(c, "rgba", 4, owner, true).and_then(|v| v.ok_or_else(|| self.missing(c, "rgba", owner)));
            match read {
                Ok(v) => Some(urdf_rs::Color { rgba: urdf_rs::Vec4([v[0], v[1], v[2], v[3]]) }),
                Err(e) => {
                    self.ignored(&format!("{owner}: <color> at line {}", self.line(c)), e);
                    None
                }
            }
        });
        let texture = self.children(m, "texture").next().and_then(|t| match t.attribute("filename") {
            Some(f) => Some(urdf_rs::Texture { filename: f.to_string() }),
            None => {
                self.textures.borrow_mut().push(self.line(t));
                None
            }
        });
        urdf_rs::Material { name: m.attribute("name").unwrap_or_default().to_string(), color, texture }
    }

    /// A `<visual>`: cosmetic, so a malformed one is left out with a note instead of failing the
    /// model.
    fn visual(&self, v: Node<'_, 'input>, owner: &str) -> Option<urdf_rs::Visual> {
        let read = || -> R<urdf_rs::Visual> {
            Ok(urdf_rs::Visual {
                name: v.attribute("name").map(str::to_string),
                origin: self.origin(v, owner)?,
                geometry: self.geometry(v, owner)?,
                material: self.children(v, "material").next().map(|m| self.material(m, owner)),
            })
        };
        match read() {
            Ok(visual) => Some(visual),
            Err(e) => {
                self.ignored(&format!("{owner}: <visual> at line {}", self.line(v)), e);
                None
            }
        }
    }

    fn link(&self, l: Node<'_, 'input>) -> R<urdf_rs::Link> {
        let name = l
            .attribute("name")
            .ok_or_else(|| parse_error(format!("the <link> element at line {} has no name attribute", self.line(l))))?
            .to_string();
        let owner = format!("link '{name}'");
        let inertial = match self.child(l, "inertial", &owner)? {
            None => urdf_rs::Inertial::default(),
            Some(i) => {
                let origin = self.origin(i, &owner)?;
                let m = self.required(i, "mass", &owner)?;
                // A negative mass or moment is read as written: the loader loads such a link
                // for kinematics only and the dynamics refuse it, naming the link and line.
                let value = self.num_req(m, "value", &owner)?;
                let t = self.required(i, "inertia", &owner)?;
                let mut v = [0.0; 6];
                for (k, a) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"].iter().enumerate() {
                    v[k] = self.num_req(t, a, &owner)?;
                }
                let [ixx, ixy, ixz, iyy, iyz, izz] = v;
                urdf_rs::Inertial {
                    origin,
                    mass: urdf_rs::Mass { value },
                    inertia: urdf_rs::Inertia { ixx, ixy, ixz, iyy, iyz, izz },
                }
            }
        };
        let visual = self.children(l, "visual").filter_map(|v| self.visual(v, &owner)).collect();
        let mut collision = Vec::new();
        for c in self.children(l, "collision") {
            collision.push(urdf_rs::Collision {
                name: c.attribute("name").map(str::to_string),
                origin: self.origin(c, &owner)?,
                geometry: self.geometry(c, &owner)?,
            });
        }
        Ok(urdf_rs::Link { name, inertial, visual, collision })
    }

    fn joint(&self, j: Node<'_, 'input>) -> R<(urdf_rs::Joint, JointPos)> {
        let line = self.line(j);
        let name = j
            .attribute("name")
            .ok_or_else(|| parse_error(format!("the <joint> element at line {line} has no name attribute")))?
            .to_string();
        let owner = format!("joint '{name}'");
        use urdf_rs::JointType as T;
        let kinds = [
            ("revolute", T::Revolute),
            ("continuous", T::Continuous),
            ("prismatic", T::Prismatic),
            ("fixed", T::Fixed),
            ("floating", T::Floating),
            ("planar", T::Planar),
            ("spherical", T::Spherical),
        ];
        let type_name =
            j.attribute("type").ok_or_else(|| parse_error(format!("{owner} (line {line}) has no type attribute")))?;
        let joint_type = kinds.iter().find(|(k, _)| *k == type_name).map(|(_, t)| t.clone()).ok_or_else(|| {
            let names: Vec<String> = kinds.iter().take(6).map(|(k, _)| k.to_string()).collect();
            let hint = super::closest(type_name, &names).map(|b| format!(" (did you mean '{b}'?)")).unwrap_or_default();
            parse_error(format!(
                "{owner} (line {line}) has the unknown type '{}'{hint}; URDF joint types: {}",
                shown(type_name),
                names.join(", ")
            ))
        })?;
        let link_of = |tag: &str| -> R<(String, Pos)> {
            let n = self.required(j, tag, &owner)?;
            Ok((self.attr_str(n, "link", &owner)?, self.at(n)))
        };
        let (parent, parent_at) = link_of("parent")?;
        let (child, child_at) = link_of("child")?;
        let axis = match self.child(j, "axis", &owner)? {
            Some(a) => urdf_rs::Axis { xyz: self.vec3(a, "xyz", &owner)?.unwrap_or(urdf_rs::Vec3([1.0, 0.0, 0.0])) },
            None => urdf_rs::Axis::default(),
        };
        let v12 = self.version >= (1, 2);
        let unset = if v12 { f64::INFINITY } else { 0.0 };
        let mut limit = urdf_rs::JointLimit {
            lower: -unset,
            upper: unset,
            effort: unset,
            velocity: unset,
            ..urdf_rs::JointLimit::default()
        };
        if let Some(l) = self.child(j, "limit", &owner)? {
            // Limits may be infinite (URDF 1.2 writes "unlimited" that way), never NaN.
            let get = |a: &str| self.numbers(l, a, 1, &owner, false).map(|v| v.map(|v| v[0]));
            limit.lower = get("lower")?.unwrap_or(limit.lower);
            limit.upper = get("upper")?.unwrap_or(limit.upper);
            limit.effort = get("effort")?.unwrap_or(limit.effort);
            limit.velocity = get("velocity")?.unwrap_or(limit.velocity);
            if v12 {
                limit.acceleration = get("acceleration")?.unwrap_or(f64::INFINITY);
                limit.deceleration = get("deceleration")?.unwrap_or(limit.acceleration);
                limit.jerk = get("jerk")?.unwrap_or(f64::INFINITY);
            }
            let l_line = self.line(l);
            for (a, x) in [("velocity", limit.velocity), ("effort", limit.effort)] {
                if x < 0.0 {
                    return Err(parse_error(format!(
                        "{owner}: <limit {a}=\"{x}\"> at line {l_line} is negative (0 or no attribute means unlimited)"
                    )));
                }
            }
            if matches!(joint_type, T::Revolute | T::Prismatic) && limit.lower > limit.upper {
                return Err(parse_error(format!(
                    "{owner}: <limit> at line {l_line} has lower = {} above upper = {}",
                    limit.lower, limit.upper
                )));
            }
        }
        let (mimic, mimic_at) = match self.child(j, "mimic", &owner)? {
            Some(m) => (
                Some(urdf_rs::Mimic {
                    joint: self.attr_str(m, "joint", &owner)?,
                    multiplier: self.num(m, "multiplier", &owner)?,
                    offset: self.num(m, "offset", &owner)?,
                }),
                Some(self.at(m)),
            ),
            None => (None, None),
        };
        let calibration = match self.child(j, "calibration", &owner)? {
            Some(c) => Some(urdf_rs::Calibration {
                rising: self.num(c, "rising", &owner)?,
                falling: self.num(c, "falling", &owner)?,
            }),
            None => None,
        };
        let dynamics = match self.child(j, "dynamics", &owner)? {
            Some(d) => Some(urdf_rs::Dynamics {
                damping: self.num(d, "damping", &owner)?.unwrap_or(0.0),
                friction: self.num(d, "friction", &owner)?.unwrap_or(0.0),
            }),
            None => None,
        };
        let safety_controller = match self.child(j, "safety_controller", &owner)? {
            Some(s) => Some(urdf_rs::SafetyController {
                soft_lower_limit: self.num(s, "soft_lower_limit", &owner)?.unwrap_or(0.0),
                soft_upper_limit: self.num(s, "soft_upper_limit", &owner)?.unwrap_or(0.0),
                k_position: self.num(s, "k_position", &owner)?.unwrap_or(0.0),
                k_velocity: self.num_req(s, "k_velocity", &owner)?,
            }),
            None => None,
        };
        let joint = urdf_rs::Joint {
            name,
            joint_type,
            origin: self.origin(j, &owner)?,
            parent: urdf_rs::LinkName { link: parent },
            child: urdf_rs::LinkName { link: child },
            axis,
            limit,
            calibration,
            dynamics,
            mimic,
            safety_controller,
        };
        Ok((joint, JointPos { at: self.at(j), parent: parent_at, child: child_at, mimic: mimic_at }))
    }
}

/// Converts a quaternion (x, y, z, w) to roll, pitch, yaw as urdfdom (and urdf-rs) do.
fn quaternion_to_rpy([x, y, z, w]: [f64; 4]) -> [f64; 3] {
    let norm = (x * x + y * y + z * z + w * w).sqrt();
    let [x, y, z, w] = if norm > 0.0 { [x / norm, y / norm, z / norm, w / norm] } else { [0.0, 0.0, 0.0, 1.0] };
    let sin_pitch = -2.0 * (x * z - w * y);
    if sin_pitch <= -0.99999 {
        [0.0, -std::f64::consts::FRAC_PI_2, 2.0 * x.atan2(-y)]
    } else if sin_pitch >= 0.99999 {
        [0.0, std::f64::consts::FRAC_PI_2, 2.0 * (-x).atan2(y)]
    } else {
        let (sqx, sqy, sqz, sqw) = (x * x, y * y, z * z, w * w);
        [
            (2.0 * (y * z + w * x)).atan2(sqw - sqx - sqy + sqz),
            sin_pitch.asin(),
            (2.0 * (x * y + w * z)).atan2(sqw + sqx - sqy - sqz),
        ]
    }
}

/// A document that ends too early: in which element.
fn truncated(text: &str) -> String {
    match outline(text) {
        Err(depth) => depth,
        Ok(open) => match open.last() {
            Some((name, line)) => format!("ends before the <{}> element opened at line {line} is closed", shown(name)),
            None => "ends in the middle of an XML construct".to_string(),
        },
    }
}

/// The XML error of roxmltree in the user's words, with line and column.
fn xml_error(text: &str, e: &roxmltree::Error) -> UrdfError {
    use roxmltree::Error as E;
    let p = e.pos();
    let at = format!("line {}, column {}", p.row, p.col);
    let lines = Lines::new(text);
    let end = lines.pos(text.len());
    let at_end = (p.row as usize, p.col as usize) >= (end.line, end.column);
    let first = text.trim_start();
    let message = match e {
        _ if !first.starts_with('<') => {
            let start = lines.pos(text.len() - first.len());
            let c: String = first.chars().take(1).flat_map(char::escape_debug).collect();
            format!("is not XML: it starts with '{c}' at line {}, column {}, not with '<'", start.line, start.column)
        }
        E::NoRootNode => "is not XML: it has no element".to_string(),
        _ if at_end => truncated(text),
        E::UnclosedRootNode | E::UnexpectedEndOfStream => truncated(text),
        E::NodesLimitReached => format!("has more than {MAX_XML_NODES} XML nodes"),
        E::DtdDetected => {
            let line = text.find("<!DOCTYPE").map_or(1, |i| lines.pos(i).line);
            format!(
                "has a <!DOCTYPE> declaration at line {line}: URDF does not use one, and poe expands no XML entities"
            )
        }
        E::UnknownNamespace(prefix, _) => format!(
            "uses the namespace prefix '{prefix}:' at {at} without declaring it (xmlns:{prefix}=\"…\"){}",
            if prefix == "xacro" { "; a xacro file must be expanded with xacro first" } else { "" }
        ),
        E::UnexpectedCloseTag(expected, actual, _) => {
            format!("is not well-formed XML: </{actual}> at {at} closes the <{expected}> element")
        }
        E::UnknownEntityReference(name, _) => {
            format!("is not well-formed XML: unknown entity reference '&{name};' at {at}")
        }
        other => {
            // roxmltree's own words, without its "at L:C" (given as line and column here).
            let words = other.to_string();
            let suffix = format!(" at {}", p);
            let words = words.strip_suffix(&suffix).map(str::to_string).unwrap_or(words);
            format!("is not well-formed XML: {words} at {at}")
        }
    };
    UrdfError::Parse { message }
}

/// Reads a URDF document into urdf-rs's types and the positions of its links and joints, and
/// the notes of the read (a `<robot>` without a name).
///
/// # Errors
/// The text is empty, nested too deeply, not well-formed XML, has no `<robot>` root, or an
/// element or number of the URDF vocabulary is wrong: each message says where.
pub(crate) fn read(text: &str) -> Result<(urdf_rs::Robot, Positions, Vec<String>), UrdfError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(parse_error("is empty".to_string()));
    }
    outline(text).map_err(parse_error)?;
    let options = ParsingOptions { allow_dtd: false, nodes_limit: MAX_XML_NODES, ..ParsingOptions::default() };
    let doc = Document::parse_with_options(text, options).map_err(|e| xml_error(text, &e))?;
    let root = doc.root_element();
    let lines = Lines::new(text);
    let root_at = lines.pos(root.range().start);
    if root.tag_name().name() != "robot" {
        return Err(parse_error(format!(
            "has no <robot> element (the root element is <{}> at line {})",
            shown(root.tag_name().name()),
            root_at.line
        )));
    }
    let version = root
        .attribute("version")
        .and_then(|v| {
            let (major, minor) = v.trim().split_once('.')?;
            Some((major.parse().ok()?, minor.parse().ok()?))
        })
        .unwrap_or((1, 0));
    let reader = Reader {
        lines,
        ns: root.tag_name().namespace(),
        version,
        notes: std::cell::RefCell::new(Vec::new()),
        textures: std::cell::RefCell::new(Vec::new()),
        _doc: std::marker::PhantomData,
    };
    let mut robot = urdf_rs::Robot {
        name: root.attribute("name").unwrap_or_default().to_string(),
        version: root.attribute("version").map(str::to_string),
        links: Vec::new(),
        joints: Vec::new(),
        materials: Vec::new(),
    };
    let mut notes = Vec::new();
    if root.attribute("name").is_none() {
        notes.push(format!("the <robot> element (line {}) has no name attribute", root_at.line));
    }
    let mut pos = Positions { robot: root_at, ..Positions::default() };
    const XACRO: &str = "http://www.ros.org/wiki/xacro";
    pos.xacro = root.descendants().any(|n| n.is_element() && n.tag_name().namespace() == Some(XACRO))
        || root.namespaces().any(|ns| ns.name() == Some("xacro"));
    for n in root.children() {
        if reader.is(&n, "link") {
            robot.links.push(reader.link(n)?);
            pos.links.push(reader.at(n));
            pos.inertials.push(reader.children(n, "inertial").next().map(|i| reader.at(i)));
        } else if reader.is(&n, "joint") {
            let (j, p) = reader.joint(n)?;
            robot.joints.push(j);
            pos.joints.push(p);
        } else if reader.is(&n, "material") {
            robot.materials.push(reader.material(n, "the robot"));
        }
    }
    notes.extend(reader.notes.into_inner());
    let textures = reader.textures.into_inner();
    if !textures.is_empty() {
        let shown: Vec<String> = textures.iter().take(8).map(usize::to_string).collect();
        let more = if textures.len() > 8 { format!(", … ({} in all)", textures.len()) } else { String::new() };
        notes.push(format!(
            "<texture> without filename ignored (cosmetic, as urdfdom does) at line{} {}{more}",
            if textures.len() == 1 { "" } else { "s" },
            shown.join(", ")
        ));
    }
    Ok((robot, pos, notes))
}
