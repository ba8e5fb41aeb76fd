//! Atomic writes: a temporary file in the target folder, synced, then renamed over the target.

use std::fs::{self, File, OpenOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::IoError;

/// Distinguishes temporary files of one process that write to the same folder at once.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Removes the temporary file unless the write succeeded and it was renamed.
struct TempGuard {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if self.armed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Writes a file so that `path` either keeps its old content (or stays absent) or holds the
/// complete new content, never a half-written file.
///
/// `write` fills a fresh temporary file created in the same folder as `path` (so the final rename
/// cannot cross file systems); the file is then synced to disk and renamed onto `path`. If `write`
/// fails, or a panic unwinds through it, the temporary file is removed and `path` is untouched.
///
/// # Errors
/// [`IoError::Io`] naming `path`, when the folder cannot be written, `write` fails, or the sync or
/// rename fails.
///
/// # Example
/// ```
/// use std::io::Write;
/// let path = std::env::temp_dir().join(format!("relief-io-doc-{}.txt", std::process::id()));
/// relief_io::write_atomic(&path, |f| f.write_all(b"hello")).unwrap();
/// assert_eq!(std::fs::read(&path).unwrap(), b"hello");
/// std::fs::remove_file(&path).unwrap();
/// ```
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut File) -> std::io::Result<()>,
) -> Result<(), IoError> {
    let io = |source: std::io::Error| IoError::Io { path: path.to_path_buf(), source };
    let name = path.file_name().ok_or_else(|| {
        io(std::io::Error::new(std::io::ErrorKind::InvalidInput, "the output path names no file"))
    })?;
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(name);
    temp_name.push(format!(".{}-{n}.tmp", std::process::id()));
    let temp = folder.join(temp_name);

    let mut file = OpenOptions::new().write(true).create_new(true).open(&temp).map_err(io)?;
    let mut guard = TempGuard { path: temp, armed: true };
    write(&mut file).map_err(io)?;
    file.sync_all().map_err(io)?;
    drop(file);
    fs::rename(&guard.path, path).map_err(io)?;
    guard.armed = false;
    // Make the rename itself durable where the platform allows syncing a folder; failing to do
    // so loses nothing already written, so it is not an error.
    #[cfg(unix)]
    if let Ok(dir) = File::open(&folder) {
        let _ = dir.sync_all();
    }
    Ok(())
}

/// Refuses an `output` that is one of the `inputs`: the same path after resolving `.`/`..` and
/// symbolic links, or (on Unix) the same file reached through a hard link.
///
/// Inputs that do not exist are ignored. An output that does not exist yet is compared through its
/// canonical folder.
///
/// # Errors
/// [`IoError::OutputIsInput`] naming the output.
///
/// # Example
/// ```
/// use std::path::Path;
/// let input = std::env::temp_dir().join(format!("relief-io-doc-in-{}.png", std::process::id()));
/// std::fs::write(&input, b"x").unwrap();
/// let same = input.parent().unwrap().join(".").join(input.file_name().unwrap());
/// assert!(relief_io::ensure_not_input(&same, &[&input]).is_err());
/// assert!(relief_io::ensure_not_input(Path::new("elsewhere.png"), &[&input]).is_ok());
/// std::fs::remove_file(&input).unwrap();
/// ```
pub fn ensure_not_input(output: &Path, inputs: &[&Path]) -> Result<(), IoError> {
    let out = canonical_target(output);
    let out_meta = fs::metadata(output).ok();
    for input in inputs {
        let Ok(inp) = fs::canonicalize(input) else { continue };
        let same_path = out.as_ref().is_some_and(|o| *o == inp);
        let same_file = match (&out_meta, fs::metadata(input)) {
            (Some(a), Ok(b)) => same_inode(a, &b),
            _ => false,
        };
        if same_path || same_file {
            return Err(IoError::OutputIsInput { path: output.to_path_buf() });
        }
    }
    Ok(())
}

/// The canonical path a write to `path` would land on, whether or not the file exists yet.
fn canonical_target(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = fs::canonicalize(path) {
        return Some(p);
    }
    let name = path.file_name()?;
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Some(fs::canonicalize(folder).ok()?.join(name))
}

#[cfg(unix)]
fn same_inode(a: &fs::Metadata, b: &fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_inode(_a: &fs::Metadata, _b: &fs::Metadata) -> bool {
    false
}
