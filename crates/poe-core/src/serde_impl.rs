//! Serde forms of the core types (feature `serde`), chosen to be readable and hand-editable:
//! - a [`Name`] is a plain string (at most [`Name::CAPACITY`] bytes; a longer one is an error);
//! - a [`Pose`] is `{"rotation": [[r11, r12, r13], [r21, …], […]], "translation": [x, y, z]}`,
//!   rotation rows first (either key may be left out: identity, zero);
//! - a link's 3×3 inertia is written as rows too; twists and vectors are flat arrays (ω, v);
//! - a [`Model`] is its spec: `joints` (all of the tree, a mimic joint with its `mimic`), `links`,
//!   `tool_home`, `tool_name`, the extra `frames` added with [`Model::add_frame`] (the link CG
//!   frames are derived from the links, so they are not written) and, for a tree only, `parents`
//!   and `tool_link` (left out, they default to the serial chain: parents `[0, 1, …]`, the tool
//!   on the last link, so older documents read as before). Reading rebuilds it through
//!   [`Model::new_tree`], [`Model::set_tool_name`] and [`Model::add_frame`], so every check of
//!   construction applies and a bad document is a serde error carrying the model error's
//!   message, never an invalid model.

use crate::model::{Frame, Joint, Link, Model};
use crate::name::Name;
use crate::se3::Pose;
use alloc::vec::Vec;
use core::fmt;
use nalgebra::Vector3;
use serde::de::{self, Deserializer, Visitor};
use serde::ser::{SerializeStruct, Serializer};
use serde::{Deserialize, Serialize};

impl Serialize for Name {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for Name {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct NameVisitor;
        impl Visitor<'_> for NameVisitor {
            type Value = Name;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "a name of at most {} bytes", Name::CAPACITY)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Name, E> {
                if v.len() > Name::CAPACITY {
                    return Err(E::invalid_length(v.len(), &self));
                }
                Ok(Name::new(v))
            }
        }
        d.deserialize_str(NameVisitor)
    }
}

use crate::serde_rows::{from_rows, rows};

impl Serialize for Pose {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("Pose", 2)?;
        st.serialize_field("rotation", &rows(&self.rotation))?;
        let p = &self.translation;
        st.serialize_field("translation", &[p.x, p.y, p.z])?;
        st.end()
    }
}

const IDENTITY_ROWS: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn identity_rows() -> [[f64; 3]; 3] {
    IDENTITY_ROWS
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename = "Pose")]
struct PoseSpec {
    #[serde(default = "identity_rows")]
    rotation: [[f64; 3]; 3],
    #[serde(default)]
    translation: [f64; 3],
}

impl<'de> Deserialize<'de> for Pose {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let spec = PoseSpec::deserialize(d)?;
        let [x, y, z] = spec.translation;
        Ok(Pose::new(from_rows(&spec.rotation), Vector3::new(x, y, z)))
    }
}

/// What a model is written as (borrowing, so writing does not allocate).
#[derive(Serialize)]
#[serde(rename = "Model")]
struct ModelSpecRef<'a> {
    joints: &'a [Joint],
    links: &'a [Link],
    tool_home: &'a Pose,
    tool_name: &'a str,
    frames: &'a [Frame],
    #[serde(skip_serializing_if = "Option::is_none")]
    parents: Option<&'a [usize]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tool_link: Option<usize>,
}

impl Serialize for Model {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let nj = self.joint_count();
        let chain = self.parents().iter().enumerate().all(|(i, &p)| p == i) && self.tool_link() == nj;
        ModelSpecRef {
            joints: self.all_joints(),
            links: self.links(),
            tool_home: self.tool_home(),
            tool_name: self.tool_name(),
            // Frames 0..joint_count are the link CG frames that construction derives from the links.
            frames: &self.frames()[nj..],
            parents: (!chain).then(|| self.parents()),
            tool_link: (!chain).then(|| self.tool_link()),
        }
        .serialize(s)
    }
}

fn default_tool_name() -> Name {
    Name::new("tool")
}

/// What a model is read from.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename = "Model")]
struct ModelSpec {
    joints: Vec<Joint>,
    links: Vec<Link>,
    #[serde(default)]
    tool_home: Pose,
    #[serde(default = "default_tool_name")]
    tool_name: Name,
    #[serde(default)]
    frames: Vec<Frame>,
    #[serde(default)]
    parents: Option<Vec<usize>>,
    #[serde(default)]
    tool_link: Option<usize>,
}

impl<'de> Deserialize<'de> for Model {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let spec = ModelSpec::deserialize(d)?;
        let n = spec.joints.len();
        let parents: Vec<usize> = spec.parents.unwrap_or_else(|| (0..n).collect());
        let tool_link = spec.tool_link.unwrap_or(n);
        let mut model = Model::new_tree(&spec.joints, &parents, &spec.links, spec.tool_home, tool_link)
            .map_err(|e| de::Error::custom(format_args!("invalid model: {e}")))?;
        model.set_tool_name(spec.tool_name.as_str());
        for f in &spec.frames {
            model
                .add_frame(f.name.as_str(), f.link, f.home)
                .map_err(|e| de::Error::custom(format_args!("invalid model: frame \"{}\": {e}", f.name)))?;
        }
        Ok(model)
    }
}
