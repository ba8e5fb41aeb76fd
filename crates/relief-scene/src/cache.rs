//! The on-disk bake cache: one file per product, named by its kind and [`Key`].
//!
//! A cached product is a list of float maps stored losslessly in a small binary format (magic
//! `RLFC`, a version, the key, each map's size and channel count, little-endian `f32` values and
//! an FNV-1a checksum). Entries are written atomically (a temporary file renamed into place), so
//! an interrupted bake leaves either the whole entry or none; an entry that fails its checks on
//! reading counts as absent and is baked again.
//!
//! # Size limit
//! A cache holds at most [`Cache::limit`] bytes of entries ([`Cache::DEFAULT_LIMIT`] unless
//! `$RELIEF_CACHE_LIMIT` or [`Cache::with_limit`] says otherwise). Reading an entry marks it used
//! (its modification time is set to now); storing one evicts the least recently used entries until
//! the folder fits again, never the entry just stored. Only relief's own entry files
//! (`*.rlf`) are ever counted or removed: anything else in the folder is left alone, and the
//! temporary files of a store in progress (perhaps another process's) belong to that store. Eviction is only a loss of time: an evicted product is baked again when
//! a scene next needs it.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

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

/// A folder of cached bakes, with a size limit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cache {
    dir: PathBuf,
    limit: Option<u64>,
}

/// How much a cache folder holds: its entries and their bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CacheUsage {
    /// Entry files.
    pub entries: usize,
    /// Their total size in bytes.
    pub bytes: u64,
}

/// A cache size limit that could not be read (see [`parse_size`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not a size: give bytes, or a number with K, M, G or T (powers of 1024), or `none`")]
pub struct SizeError(pub String);

/// Reads a size such as `2G`, `500M`, `1.5G`, `4096` (bytes) or `none` (no limit, `None`).
///
/// # Errors
/// [`SizeError`] for anything else (negative, not finite, an unknown unit).
pub fn parse_size(text: &str) -> Result<Option<u64>, SizeError> {
    let t = text.trim();
    if t.eq_ignore_ascii_case("none") || t.eq_ignore_ascii_case("unlimited") {
        return Ok(None);
    }
    let err = || SizeError(text.to_string());
    let (num, unit) = match t.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => t.split_at(i),
        None => (t, ""),
    };
    let scale: f64 = match unit.trim().to_ascii_uppercase().trim_end_matches("IB").trim_end_matches('B') {
        "" => 1.0,
        "K" => 1024.0,
        "M" => 1024.0 * 1024.0,
        "G" => 1024.0 * 1024.0 * 1024.0,
        "T" => 1024.0 * 1024.0 * 1024.0 * 1024.0,
        _ => return Err(err()),
    };
    let value: f64 = num.trim().parse().map_err(|_| err())?;
    let bytes = value * scale;
    if !bytes.is_finite() || bytes < 0.0 || bytes > u64::MAX as f64 {
        return Err(err());
    }
    Ok(Some(bytes.round() as u64))
}

impl Cache {
    /// The limit a cache has unless told otherwise: 4 GiB, a few hundred of the products a 2048^2
    /// scene bakes, small beside a disk.
    pub const DEFAULT_LIMIT: u64 = 4 << 30;

    /// A cache in `dir` (created when the first entry is stored), with the limit
    /// `$RELIEF_CACHE_LIMIT` gives (see [`parse_size`]) or else [`Cache::DEFAULT_LIMIT`]. An
    /// unreadable `$RELIEF_CACHE_LIMIT` is ignored here; programs check it with
    /// [`Cache::limit_from_env`] to report it.
    #[must_use]
    pub fn new(dir: impl Into<PathBuf>) -> Cache {
        let limit = Cache::limit_from_env().unwrap_or(Some(Cache::DEFAULT_LIMIT));
        Cache { dir: dir.into(), limit }
    }

    /// The limit `$RELIEF_CACHE_LIMIT` asks for: [`Cache::DEFAULT_LIMIT`] when unset or empty,
    /// `None` for `none`.
    ///
    /// # Errors
    /// [`SizeError`] when the variable is set but is not a size.
    pub fn limit_from_env() -> Result<Option<u64>, SizeError> {
        match std::env::var("RELIEF_CACHE_LIMIT") {
            Ok(v) if !v.trim().is_empty() => parse_size(&v),
            Ok(_) | Err(std::env::VarError::NotPresent) => Ok(Some(Cache::DEFAULT_LIMIT)),
            Err(std::env::VarError::NotUnicode(v)) => Err(SizeError(v.to_string_lossy().into_owned())),
        }
    }

    /// The same cache with another size limit (`None`: unlimited).
    #[must_use]
    pub fn with_limit(mut self, limit: Option<u64>) -> Cache {
        self.limit = limit;
        self
    }

    /// The size limit in bytes (`None`: unlimited).
    #[must_use]
    pub fn limit(&self) -> Option<u64> {
        self.limit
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

    /// Reads an entry and marks it used; `None` when it is absent or damaged (the caller bakes it
    /// again).
    #[must_use]
    pub fn load(&self, kind: &str, key: Key) -> Option<Vec<Map>> {
        let path = self.entry_path(kind, key);
        let bytes = std::fs::read(&path).ok()?;
        let maps = decode(&bytes, key)?;
        // Recency is the file's modification time; failing to set it only makes eviction less apt.
        if let Ok(f) = std::fs::File::options().append(true).open(&path) {
            let _ = f.set_modified(SystemTime::now());
        }
        Some(maps)
    }

    /// Stores an entry, atomically, then evicts the least recently used other entries until the
    /// cache fits its limit.
    ///
    /// # Errors
    /// [`SceneError::Cache`] when the folder or file cannot be written, or an entry to evict cannot
    /// be removed.
    pub fn store(&self, kind: &str, key: Key, maps: &[Map]) -> Result<(), SceneError> {
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| SceneError::Cache { path: self.dir.clone(), source: e.into() })?;
        let path = self.entry_path(kind, key);
        let bytes = encode(key, maps);
        relief_io::write_atomic(&path, |f| f.write_all(&bytes))
            .map_err(|e| SceneError::Cache { path: path.clone(), source: e.into() })?;
        if let Some(limit) = self.limit {
            self.evict_to(limit, Some(&path))?;
        }
        Ok(())
    }

    /// What the folder holds now (zero when it does not exist).
    ///
    /// # Errors
    /// [`SceneError::Cache`] when the folder exists but cannot be read.
    pub fn usage(&self) -> Result<CacheUsage, SceneError> {
        let entries = self.entries()?;
        Ok(CacheUsage { entries: entries.len(), bytes: entries.iter().map(|e| e.bytes).sum() })
    }

    /// Removes every entry (and nothing else in the folder); returns what was removed.
    ///
    /// # Errors
    /// [`SceneError::Cache`] when the folder or an entry cannot be read or removed.
    pub fn clear(&self) -> Result<CacheUsage, SceneError> {
        self.evict_to(0, None)
    }

    /// Evicts least recently used entries, except `keep`, until at most `limit` bytes remain;
    /// returns what was removed.
    ///
    /// # Errors
    /// [`SceneError::Cache`] when the folder or an entry cannot be read or removed.
    pub fn evict_to(&self, limit: u64, keep: Option<&Path>) -> Result<CacheUsage, SceneError> {
        let mut entries = self.entries()?;
        let mut total: u64 = entries.iter().map(|e| e.bytes).sum();
        let mut removed = CacheUsage::default();
        if total <= limit {
            return Ok(removed);
        }
        // Oldest use first; the path breaks ties so eviction does not depend on directory order.
        entries.sort_by(|a, b| a.used.cmp(&b.used).then_with(|| a.path.cmp(&b.path)));
        for e in entries {
            if total <= limit {
                break;
            }
            if keep == Some(e.path.as_path()) {
                continue;
            }
            match std::fs::remove_file(&e.path) {
                Ok(()) => {}
                // Another process evicted it first: it is gone either way.
                Err(err) if err.kind() == std::io::ErrorKind::NotFound => {}
                Err(err) => return Err(SceneError::Cache { path: e.path, source: err.into() }),
            }
            total -= e.bytes;
            removed.entries += 1;
            removed.bytes += e.bytes;
        }
        Ok(removed)
    }

    /// relief's entry files in the folder.
    fn entries(&self) -> Result<Vec<Entry>, SceneError> {
        let read = match std::fs::read_dir(&self.dir) {
            Ok(r) => r,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(e) => return Err(SceneError::Cache { path: self.dir.clone(), source: e.into() }),
        };
        let mut out = Vec::new();
        for item in read {
            let item = item.map_err(|e| SceneError::Cache { path: self.dir.clone(), source: e.into() })?;
            let path = item.path();
            let name = item.file_name();
            let name = name.to_string_lossy();
            if !name.ends_with(".rlf") || name.starts_with('.') {
                continue;
            }
            // A file that vanished meanwhile (another process's eviction) is simply not counted.
            let Ok(meta) = item.metadata() else { continue };
            if !meta.is_file() {
                continue;
            }
            let used = meta.modified().unwrap_or(SystemTime::UNIX_EPOCH);
            out.push(Entry { path, bytes: meta.len(), used });
        }
        Ok(out)
    }
}

/// One file of the cache, as eviction sees it.
struct Entry {
    path: PathBuf,
    bytes: u64,
    used: SystemTime,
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

    fn entry(cache: &Cache, n: u64) -> PathBuf {
        // 256 floats: every entry has the same size, 1 KiB of payload.
        let maps = vec![Map::new(16, 16, 1, vec![n as f32; 256]).unwrap()];
        cache.store("height", Key(n), &maps).unwrap();
        cache.entry_path("height", Key(n))
    }

    fn age(path: &Path, seconds_ago: u64) {
        let t = SystemTime::now() - std::time::Duration::from_secs(seconds_ago);
        std::fs::File::options().append(true).open(path).unwrap().set_modified(t).unwrap();
    }

    #[test]
    fn the_least_recently_used_entries_go_first_and_only_entries_go() {
        let dir = std::env::temp_dir().join(format!("relief-scene-cache-lru-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let unlimited = Cache::new(&dir).with_limit(None);
        let paths: Vec<PathBuf> = (0..4).map(|n| entry(&unlimited, n)).collect();
        let one = std::fs::metadata(&paths[0]).unwrap().len();
        // Entry 0 is the oldest store but was read last; entry 1 is the least recently used.
        for (k, p) in paths.iter().enumerate() {
            age(p, 1000 - 100 * k as u64);
        }
        age(&paths[1], 2000);
        assert!(unlimited.load("height", Key(0)).is_some());
        // Not ours: never counted, never removed.
        std::fs::write(dir.join("notes.txt"), vec![b'x'; 10 * one as usize]).unwrap();
        assert_eq!(unlimited.usage().unwrap(), CacheUsage { entries: 4, bytes: 4 * one });

        // Room for three: storing a fifth evicts the two least recently used (1, then 2).
        let small = Cache::new(&dir).with_limit(Some(3 * one));
        let fifth = entry(&small, 4);
        let left = |n: u64| small.entry_path("height", Key(n)).is_file();
        assert_eq!((left(0), left(1), left(2), left(3), fifth.is_file()), (true, false, false, true, true));
        assert_eq!(small.usage().unwrap(), CacheUsage { entries: 3, bytes: 3 * one });
        // A limit below one entry still keeps the one just stored.
        let tiny = Cache::new(&dir).with_limit(Some(1));
        entry(&tiny, 5);
        assert_eq!(tiny.usage().unwrap().entries, 1);
        assert!(tiny.entry_path("height", Key(5)).is_file());
        // Clearing removes the entries and nothing else.
        assert_eq!(tiny.clear().unwrap(), CacheUsage { entries: 1, bytes: one });
        assert_eq!(tiny.usage().unwrap(), CacheUsage::default());
        assert!(dir.join("notes.txt").is_file());
        let _ = std::fs::remove_dir_all(&dir);
        // A folder that does not exist holds nothing and clears to nothing.
        assert_eq!(tiny.usage().unwrap(), CacheUsage::default());
        assert_eq!(tiny.clear().unwrap(), CacheUsage::default());
    }

    #[test]
    fn sizes_read_as_people_write_them() {
        assert_eq!(parse_size("4096"), Ok(Some(4096)));
        assert_eq!(parse_size("2G"), Ok(Some(2 << 30)));
        assert_eq!(parse_size("500M"), Ok(Some(500 << 20)));
        assert_eq!(parse_size("1.5 GiB"), Ok(Some(3 << 29)));
        assert_eq!(parse_size("64kb"), Ok(Some(64 << 10)));
        assert_eq!(parse_size("none"), Ok(None));
        for bad in ["", "-1G", "2X", "G", "inf", "NaN", "1e400"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn maps_check_their_shape() {
        assert!(Map::new(2, 2, 1, vec![0.0; 3]).is_err());
        assert!(Map::new(0, 2, 1, vec![]).is_err());
    }
}
