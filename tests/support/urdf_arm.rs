//! A minimal two-link arm URDF (`two_link_arm.urdf`) and its edits, shared by the hostile-URDF
//! tables of poe-io (`urdf_hostile.rs`) and of the CLI (`cli_corpus_urdf.rs`), which include
//! this file with `#[path]`. The line numbers the tables expect are those of that file.
#![allow(dead_code)] // each includer uses its own part

/// The arm: `base` → j1 (revolute about z) → `l1` → j2 (revolute about y) → `l2`.
pub const ARM: &str = include_str!("two_link_arm.urdf");

/// `ARM` with `from` replaced by `to` (which must occur).
pub fn arm(from: &str, to: &str) -> String {
    assert!(ARM.contains(from), "{from}");
    ARM.replacen(from, to, 1)
}

/// `ARM` with `extra` inserted before `</robot>` (so it starts at line 20).
pub fn arm_plus(extra: &str) -> String {
    ARM.replace("</robot>", &format!("{extra}\n</robot>"))
}
