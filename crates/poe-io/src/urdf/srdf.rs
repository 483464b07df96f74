//! The SRDF (MoveIt's Semantic Robot Description Format) as far as self-collision needs it: the
//! `<disable_collisions link1="…" link2="…" reason="…"/>` elements under `<robot>`, which name
//! the pairs of URDF links that are never checked against each other (issue #16 item 2). The
//! rest of the file (groups, states, end effectors, virtual joints) is not read.
//!
//! The file is read bounded ([`crate::input::read_text`]: the size cap of every text input), its
//! nesting depth checked before parsing ([`crate::input::check_xml_depth`]), and parsed by
//! roxmltree without DTDs and with the URDF reader's node limit. Errors name the line and the
//! element. A pair naming a link the loaded robot does not have (a link off the chain, another
//! arm of the same SRDF) is not an error: [`allowed_collisions`] leaves it out with a note.

use super::xml::MAX_XML_NODES;
use crate::input::{check_xml_depth, read_text};
use poe_ik::collision::{AllowedCollisions, AllowedSource};
use roxmltree::{Document, ParsingOptions};
use std::path::Path;

/// One `<disable_collisions>` element.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DisabledPair {
    pub link1: String,
    pub link2: String,
    /// The `reason` attribute ("Adjacent", "Never", "Default", …), if given.
    pub reason: Option<String>,
    /// Line of the element in the file.
    pub line: usize,
}

/// What poe reads of an SRDF.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Srdf {
    /// The `<robot name>` attribute ("" without one).
    pub robot_name: String,
    /// The `<disable_collisions>` elements, in file order.
    pub disabled: Vec<DisabledPair>,
}

/// Parses SRDF text.
///
/// # Errors
/// A message with the line: not XML (roxmltree's error, with line and column), nested deeper
/// than [`crate::input::MAX_XML_DEPTH`], a root element other than `<robot>`, or a
/// `<disable_collisions>` without a non-empty `link1` / `link2`.
pub fn parse_srdf(text: &str) -> Result<Srdf, String> {
    check_xml_depth(text)?;
    let options = ParsingOptions { allow_dtd: false, nodes_limit: MAX_XML_NODES, ..ParsingOptions::default() };
    let doc = Document::parse_with_options(text, options).map_err(|e| {
        let p = e.pos();
        format!("is not well-formed XML at line {}, column {}: {e}", p.row, p.col)
    })?;
    let root = doc.root_element();
    let line = |n: roxmltree::Node| doc.text_pos_at(n.range().start).row as usize;
    if root.tag_name().name() != "robot" {
        return Err(format!(
            "line {}: the root element is <{}>, not <robot>: this is not an SRDF",
            line(root),
            root.tag_name().name()
        ));
    }
    let mut disabled = Vec::new();
    for n in root.children().filter(|n| n.is_element() && n.tag_name().name() == "disable_collisions") {
        let attr = |a: &str| {
            n.attribute(a).map(str::trim).filter(|s| !s.is_empty()).map(str::to_string).ok_or_else(|| {
                format!(
                    "line {}: <disable_collisions> has no {a} attribute (expected link1=\"…\" link2=\"…\")",
                    line(n)
                )
            })
        };
        disabled.push(DisabledPair {
            link1: attr("link1")?,
            link2: attr("link2")?,
            reason: n.attribute("reason").map(str::to_string),
            line: line(n),
        });
    }
    Ok(Srdf { robot_name: root.attribute("name").unwrap_or("").to_string(), disabled })
}

/// Reads and parses the SRDF file `path` (`-` is standard input).
///
/// # Errors
/// "cannot read SRDF file …" or the parse error of [`parse_srdf`], prefixed with the path.
pub fn read_srdf(path: &Path) -> Result<Srdf, String> {
    let text = read_text(path).map_err(|e| format!("cannot read SRDF file {}: {e}", path.display()))?;
    parse_srdf(&text).map_err(|e| format!("SRDF file {} {e}", path.display()))
}

/// The allowed pairs of `srdf` among the links in `known` (the loaded robot's link and part
/// names), with the source `path`, and a note listing the pairs left out because they name
/// another link (none if all are known).
pub fn allowed_collisions(srdf: &Srdf, known: &[String], path: Option<String>) -> (AllowedCollisions, Vec<String>) {
    let has = |l: &str| known.iter().any(|k| k == l);
    let (mut pairs, mut unknown) = (Vec::new(), Vec::new());
    for d in &srdf.disabled {
        if has(&d.link1) && has(&d.link2) {
            pairs.push((d.link1.as_str(), d.link2.as_str()));
        } else {
            let missing = if has(&d.link1) { &d.link2 } else { &d.link1 };
            unknown.push(format!("'{missing}' (line {})", d.line));
        }
    }
    let mut notes = Vec::new();
    if !unknown.is_empty() {
        const SHOWN: usize = 8;
        let more = if unknown.len() > SHOWN { format!(", and {} more", unknown.len() - SHOWN) } else { String::new() };
        notes.push(format!(
            "SRDF: {} <disable_collisions> pairs name a link the loaded robot does not have, ignored: {}{more}",
            unknown.len(),
            unknown[..unknown.len().min(SHOWN)].join(", ")
        ));
    }
    (AllowedCollisions::from_pairs(AllowedSource::Srdf { path }, &pairs), notes)
}
