//! Mesh files → vertices, by the `mesh-loader` crate (pure Rust: STL ASCII/binary, OBJ, COLLADA
//! with `<unit meter>` and node transforms; the format is chosen by extension, any case, or by
//! content).

use super::MeshError;
use std::path::Path;

/// Every vertex of every mesh in the file (in the file's frame, COLLADA units and node
/// transforms applied) \[m\], widened from f32 without rounding.
///
/// # Errors
/// [`MeshError::Unreadable`] with the parser's message (also if the parser panics, which is
/// caught: a malformed file must never bring the loader down).
pub fn vertices(bytes: &[u8], path: &Path) -> Result<Vec<[f64; 3]>, MeshError> {
    let unreadable = |reason: String| MeshError::Unreadable { path: path.to_path_buf(), reason };
    // The format is detected from the extension; mesh-loader's detection is case-sensitive, so
    // give it a lower-case name (".DAE", ".STL" are common in URDF packages).
    let lower = path.to_string_lossy().to_lowercase();
    let (bytes, unit) = if lower.ends_with(".dae") { collada_unit(bytes) } else { (bytes.into(), 1.0) };
    let loader = mesh_loader::Loader::default();
    let parse = |b: &[u8]| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| loader.load_from_slice(b, &lower)))
            .map_err(|_| unreadable("the mesh parser failed (malformed file)".to_string()))?
            .map_err(|e| unreadable(e.to_string()))
    };
    let scene = match parse(&bytes) {
        // A binary STL whose 80-byte header starts with "solid" (some exporters write one;
        // tiago_pro's base_link_tc.stl) is taken for ASCII: if its size is exactly that of a
        // binary STL of the count it declares, read it as binary (header blanked), as assimp does.
        Err(e) if lower.ends_with(".stl") && is_binary_stl_size(&bytes) => {
            let mut b = bytes.to_vec();
            b[..5].fill(0);
            parse(&b).map_err(|_| e)?
        }
        r => r?,
    };
    let out: Vec<[f64; 3]> = scene
        .meshes
        .iter()
        .flat_map(|m| m.vertices.iter().map(|v| [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])]))
        .map(|v| if unit == 1.0 { v } else { [v[0] * unit, v[1] * unit, v[2] * unit] })
        .collect();
    Ok(out)
}

/// Whether `b` is 84 + 50·n bytes long, n being the triangle count at bytes 80..84.
fn is_binary_stl_size(b: &[u8]) -> bool {
    b.len() >= 84 && {
        let n = u32::from_le_bytes([b[80], b[81], b[82], b[83]]) as usize;
        n.checked_mul(50).and_then(|x| x.checked_add(84)) == Some(b.len())
    }
}

/// COLLADA's `<asset><unit meter="u">` as assimp (and so Pinocchio/coal) applies it: a scale of
/// the whole scene, after every node transform (world = S(u) · node transforms · v; a node
/// translated by t is at u·t). mesh-loader 0.1.13 scales the vertices but not the node
/// translations, so the unit is taken out here (the attribute rewritten to 1) and applied to
/// the loaded vertices. Returns the bytes to parse and u (1 when absent or unparsable).
fn collada_unit(bytes: &[u8]) -> (std::borrow::Cow<'_, [u8]>, f64) {
    let Ok(text) = std::str::from_utf8(bytes) else { return (bytes.into(), 1.0) };
    let Some(start) = text.find("<unit") else { return (bytes.into(), 1.0) };
    let Some(len) = text[start..].find('>') else { return (bytes.into(), 1.0) };
    let tag = &text[start..start + len];
    let Some(m) = tag.find("meter=") else { return (bytes.into(), 1.0) };
    let Some(&q @ (b'"' | b'\'')) = tag.as_bytes().get(m + 6) else { return (bytes.into(), 1.0) };
    let Some(end) = tag[m + 7..].find(char::from(q)) else { return (bytes.into(), 1.0) };
    let value = tag[m + 7..m + 7 + end].trim();
    let Ok(unit) = value.parse::<f64>() else { return (bytes.into(), 1.0) };
    if !unit.is_finite() || unit <= 0.0 || unit == 1.0 {
        return (bytes.into(), 1.0);
    }
    let (a, b) = (start + m + 7, start + m + 7 + end);
    let mut out = String::with_capacity(text.len());
    out.push_str(&text[..a]);
    out.push('1');
    out.push_str(&text[b..]);
    (out.into_bytes().into(), unit)
}
