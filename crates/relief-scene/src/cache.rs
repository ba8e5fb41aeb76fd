//! The on-disk bake cache: one file per product, named by its kind and [`Key`].
//!
//! A cached product is a list of float maps stored losslessly in a small binary format (magic
//! `RLFC`, a version, the key, each map's size and channel count, little-endian `f32` values and
//! an FNV-1a checksum). Entries are written atomically (a temporary file renamed into place), so
//! an interrupted bake leaves either the whole entry or none; an entry that fails its checks on
//! reading counts as absent and is baked again.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::SceneError;
use crate::hash::{Key, fnv1a};

const MAGIC: &[u8; 4] = b"RLFC";
const VERSION: u32 = 1;

/// One baked map: `width * height * channels` floats, row-major, row 0 at `v = 0` (relief-field's
/// convention), channels interleaved.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    /// Texels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Values per texel.
    pub channels: u32,
    /// The values.
    pub data: Vec<f32>,
}

impl Map {
    /// Wraps values, checking that their count matches the shape.
    ///
    /// # Errors
    /// [`SceneError::Bake`] when it does not, or when a size is zero.
    pub fn new(width: u32, height: u32, channels: u32, data: Vec<f32>) -> Result<Map, MapShapeError> {
        let n = u64::from(width) * u64::from(height) * u64::from(channels);
        if n == 0 || n != data.len() as u64 {
            return Err(MapShapeError { width, height, channels, values: data.len() });
        }
        Ok(Map { width, height, channels, data })
    }
}

/// Values that do not fill a map's shape (or a zero-sized shape).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("a {width}x{height}x{channels} map cannot hold {values} values")]
pub struct MapShapeError {
    /// Texels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Values per texel.
    pub channels: u32,
    /// Values given.
    pub values: usize,
}

/// A folder of cached bakes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cache {
    dir: PathBuf,
}

impl Cache {
    /// A cache in `dir` (created when the first entry is stored).
    #[must_use]
    pub fn new(dir: impl Into<PathBuf>) -> Cache {
        Cache { dir: dir.into() }
    }

    /// The default folder: `$RELIEF_CACHE`, else `$XDG_CACHE_HOME/relief`, else
    /// `$HOME/.cache/relief` (`%LOCALAPPDATA%\\relief` on Windows), else `.relief-cache` in the
    /// current folder.
    #[must_use]
    pub fn default_dir() -> PathBuf {
        let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
        if let Some(d) = var("RELIEF_CACHE") {
            return d;
        }
        if let Some(d) = var("XDG_CACHE_HOME") {
            return d.join("relief");
        }
        if let Some(d) = var("LOCALAPPDATA") {
            return d.join("relief");
        }
        if let Some(d) = var("HOME") {
            return d.join(".cache").join("relief");
        }
        PathBuf::from(".relief-cache")
    }

    /// The cache's folder.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where the entry for `kind` and `key` lives.
    #[must_use]
    pub fn entry_path(&self, kind: &str, key: Key) -> PathBuf {
        self.dir.join(format!("{kind}-{key}.rlf"))
    }

    /// Whether an entry is present (without reading its contents).
    #[must_use]
    pub fn contains(&self, kind: &str, key: Key) -> bool {
        self.entry_path(kind, key).is_file()
    }

    /// Reads an entry; `None` when it is absent or damaged (the caller bakes it again).
    #[must_use]
    pub fn load(&self, kind: &str, key: Key) -> Option<Vec<Map>> {
        let bytes = std::fs::read(self.entry_path(kind, key)).ok()?;
        decode(&bytes, key)
    }

    /// Stores an entry, atomically.
    ///
    /// # Errors
    /// [`SceneError::Cache`] when the folder or file cannot be written.
    pub fn store(&self, kind: &str, key: Key, maps: &[Map]) -> Result<(), SceneError> {
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| SceneError::Cache { path: self.dir.clone(), source: e.into() })?;
        let path = self.entry_path(kind, key);
        let bytes = encode(key, maps);
        relief_io::write_atomic(&path, |f| f.write_all(&bytes)).map_err(|e| SceneError::Cache { path, source: e.into() })
    }
}

fn encode(key: Key, maps: &[Map]) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&key.0.to_le_bytes());
    out.extend_from_slice(&(maps.len() as u32).to_le_bytes());
    for m in maps {
        for v in [m.width, m.height, m.channels] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    let start = out.len();
    for m in maps {
        for v in &m.data {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    let sum = fnv1a(&out[start..]);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

fn header_len(count: usize) -> usize {
    4 + 4 + 8 + 4 + 12 * count
}

fn decode(bytes: &[u8], key: Key) -> Option<Vec<Map>> {
    let mut rest = bytes;
    let mut take = |n: usize| -> Option<&[u8]> {
        if rest.len() < n {
            return None;
        }
        let (head, tail) = rest.split_at(n);
        rest = tail;
        Some(head)
    };
    if take(4)? != MAGIC {
        return None;
    }
    let u32_of = |s: &[u8]| u32::from_le_bytes([s[0], s[1], s[2], s[3]]);
    if u32_of(take(4)?) != VERSION {
        return None;
    }
    let stored = u64::from_le_bytes(take(8)?.try_into().ok()?);
    if stored != key.0 {
        return None;
    }
    let count = u32_of(take(4)?) as usize;
    if count > 4096 {
        return None;
    }
    let mut shapes = Vec::with_capacity(count);
    let mut total = 0usize;
    for _ in 0..count {
        let (w, h, c) = (u32_of(take(4)?), u32_of(take(4)?), u32_of(take(4)?));
        let n = (w as usize).checked_mul(h as usize)?.checked_mul(c as usize)?;
        total = total.checked_add(n)?;
        shapes.push((w, h, c, n));
    }
    // The payload must be exactly what the shapes claim, before anything is allocated for it.
    let payload = take(total.checked_mul(4)?)?;
    let sum = u64::from_le_bytes(take(8)?.try_into().ok()?);
    if !take(0)?.is_empty() || bytes.len() != header_len(count) + total * 4 + 8 {
        return None;
    }
    if fnv1a(payload) != sum {
        return None;
    }
    let mut values = payload.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let mut maps = Vec::with_capacity(count);
    for (w, h, c, n) in shapes {
        let data: Vec<f32> = values.by_ref().take(n).collect();
        if data.iter().any(|v| !v.is_finite()) {
            return None;
        }
        maps.push(Map::new(w, h, c, data).ok()?);
    }
    Some(maps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_round_trip_and_damage_is_a_miss() {
        let dir = std::env::temp_dir().join(format!("relief-scene-cache-{}", std::process::id()));
        let cache = Cache::new(&dir);
        let key = Key(0x1234_5678_9abc_def0);
        let maps = vec![
            Map::new(2, 1, 3, vec![0.0, 0.5, 1.0, -1.0, 2.0, 3.0]).unwrap(),
            Map::new(1, 1, 1, vec![0.25]).unwrap(),
        ];
        assert!(!cache.contains("normal", key));
        assert_eq!(cache.load("normal", key), None);
        cache.store("normal", key, &maps).unwrap();
        assert!(cache.contains("normal", key));
        assert_eq!(cache.load("normal", key), Some(maps.clone()));
        // Another key under the same name (a renamed file) is refused.
        let path = cache.entry_path("normal", key);
        let other = cache.entry_path("normal", Key(1));
        std::fs::copy(&path, &other).unwrap();
        assert_eq!(cache.load("normal", Key(1)), None);
        // A flipped payload byte fails the checksum; a cut file fails the length check.
        let mut bytes = std::fs::read(&path).unwrap();
        let mid = bytes.len() - 12;
        bytes[mid] ^= 0x40;
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(cache.load("normal", key), None);
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        assert_eq!(cache.load("normal", key), None);
        std::fs::write(&path, b"RLFC").unwrap();
        assert_eq!(cache.load("normal", key), None);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn maps_check_their_shape() {
        assert!(Map::new(2, 2, 1, vec![0.0; 3]).is_err());
        assert!(Map::new(0, 2, 1, vec![]).is_err());
    }
}
