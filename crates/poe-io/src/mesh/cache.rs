//! The hull cache: in-process and on disk, keyed by the mesh file's contents.
//!
//! Key: SipHash-1-3 (128 bit, fixed key) of the file's bytes, the byte length, the three scale
//! factors' bits and [`FORMAT_VERSION`] (bumped whenever the hull a file gives could change: the
//! loader, the hull algorithm, the entry layout). Two files with the same bytes share an entry
//! wherever they are.
//!
//! Disk: `$POE_CACHE_DIR`, else `$XDG_CACHE_HOME/poe`, else `$HOME/.cache/poe`; one file
//! `hulls/<key>.hull` per mesh: magic, version, mesh vertex count, hull vertex count, the
//! vertices as little-endian f64, then a CRC-32 of all of that. An entry that is missing,
//! truncated, of another version or with a bad CRC is recomputed and rewritten; writes go to a
//! temporary file renamed into place (atomic on one file system); a cache directory that cannot
//! be created or written is not an error (the hull is just not stored).

use nalgebra::Vector3;
use poe_ik::collision::HullPoints;
use siphasher::sip128::{Hasher128, SipHasher13};
use std::collections::HashMap;
use std::hash::Hasher;
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

/// Version of the cached hulls (see the module docs).
pub const FORMAT_VERSION: u32 = 1;

const MAGIC: &[u8; 8] = b"POEHULL\0";

/// A cache key (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Key(u128);

impl Key {
    /// The key of a file's `bytes` loaded with `scale`.
    pub fn new(bytes: &[u8], scale: [f64; 3]) -> Key {
        let mut h = SipHasher13::new_with_keys(0x706f_655f_6875_6c6c, 0x2331_365f_6d65_7368);
        h.write(bytes);
        h.write_u64(bytes.len() as u64);
        for s in scale {
            h.write_u64(s.to_bits());
        }
        h.write_u32(FORMAT_VERSION);
        Key(h.finish128().as_u128())
    }

    fn file_name(&self) -> String {
        format!("{:032x}.hull", self.0)
    }
}

type Entry = (HullPoints, usize);

fn memory() -> &'static Mutex<HashMap<Key, Entry>> {
    static MEMORY: OnceLock<Mutex<HashMap<Key, Entry>>> = OnceLock::new();
    MEMORY.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The cache directory (see the module docs), or `None` if no variable gives one.
pub fn cache_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    var("POE_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("poe")))
        .or_else(|| var("HOME").map(|d| d.join(".cache").join("poe")))
}

fn entry_path(key: &Key) -> Option<PathBuf> {
    Some(cache_dir()?.join("hulls").join(key.file_name()))
}

/// The cached hull and mesh vertex count for `key`: from memory, else from disk (then kept in
/// memory).
pub fn get(key: &Key) -> Option<Entry> {
    if let Some(e) = memory().lock().ok()?.get(key) {
        return Some(e.clone());
    }
    let bytes = std::fs::read(entry_path(key)?).ok()?;
    let e = decode(&bytes)?;
    if let Ok(mut m) = memory().lock() {
        m.insert(*key, e.clone());
    }
    Some(e)
}

/// Stores a hull in memory and, if possible, on disk.
pub fn put(key: &Key, hull: &HullPoints, mesh_vertices: usize) {
    if let Ok(mut m) = memory().lock() {
        m.insert(*key, (hull.clone(), mesh_vertices));
    }
    let Some(path) = entry_path(key) else { return };
    let _ = write_atomic(&path, &encode(hull, mesh_vertices));
}

/// Empties the in-process cache (the disk cache is kept), e.g. to time a load from disk.
pub fn clear_memory() {
    if let Ok(mut m) = memory().lock() {
        m.clear();
    }
}

fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().ok_or(std::io::ErrorKind::NotFound)?;
    std::fs::create_dir_all(dir)?;
    let tmp =
        dir.join(format!(".{}.{}.tmp", path.file_name().unwrap_or_default().to_string_lossy(), std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

fn encode(hull: &HullPoints, mesh_vertices: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(28 + hull.len() * 24);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(mesh_vertices as u64).to_le_bytes());
    out.extend_from_slice(&(hull.len() as u32).to_le_bytes());
    for v in hull.iter() {
        for x in v.iter() {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn decode(b: &[u8]) -> Option<Entry> {
    let (body, crc) = b.split_at_checked(b.len().checked_sub(4)?)?;
    if crc32fast::hash(body).to_le_bytes() != crc[..] || body.len() < 24 || &body[..8] != MAGIC {
        return None;
    }
    let u32_at = |i: usize| u32::from_le_bytes(body[i..i + 4].try_into().unwrap_or_default());
    if u32_at(8) != FORMAT_VERSION {
        return None;
    }
    let mesh_vertices = u64::from_le_bytes(body[12..20].try_into().ok()?) as usize;
    let n = u32_at(20) as usize;
    let data = &body[24..];
    if data.len() != n.checked_mul(24)? {
        return None;
    }
    let f = |i: usize| f64::from_le_bytes(data[i * 8..i * 8 + 8].try_into().unwrap_or_default());
    let pts: Vec<Vector3<f64>> = (0..n).map(|k| Vector3::new(f(3 * k), f(3 * k + 1), f(3 * k + 2))).collect();
    let hull = HullPoints::new(pts);
    let valid = poe_ik::collision::PartShape::ConvexHull { vertices: hull.clone() }.is_valid();
    valid.then_some((hull, mesh_vertices))
}
