//! Atomic writes: a temporary file in the target folder, synced, then renamed over the target.
//!
//! A process killed outright (SIGKILL, power loss) runs no destructor, so its temporary file
//! stays. Each temporary file is therefore named after its owner, `.<name>.relief-<pid>-<start>-<n>.tmp`
//! (`<start>` is the process's start time, so a reused pid is not mistaken for the owner), and
//! every write removes the temporary files in its folder whose owner is gone.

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
    let io = |source: std::io::Error| IoError::write(path, source);
    let name = path.file_name().ok_or_else(|| {
        io(std::io::Error::new(std::io::ErrorKind::InvalidInput, "the output path names no file"))
    })?;
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    remove_stale_temps(&folder);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(name);
    temp_name.push(format!(".relief-{}-{}-{n}.tmp", std::process::id(), own_start_time().unwrap_or(0)));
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

/// The owner `(pid, start time)` a temporary file's name records, if it is one of ours.
fn temp_owner(name: &str) -> Option<(u32, u64)> {
    let stem = name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let (_, tag) = stem.rsplit_once(".relief-")?;
    let mut parts = tag.split('-');
    let pid = parts.next()?.parse().ok()?;
    let start = parts.next()?.parse().ok()?;
    let _n: u64 = parts.next()?.parse().ok()?;
    parts.next().is_none().then_some((pid, start))
}

/// When process `pid` started, in clock ticks since boot (field 22 of `/proc/<pid>/stat`); `None`
/// where there is no such process or no procfs.
fn start_time(pid: u32) -> Option<u64> {
    let stat = fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) may hold spaces and parentheses; the fields after it do not.
    let rest = stat.get(stat.rfind(')')? + 1..)?;
    rest.split_whitespace().nth(19)?.parse().ok()
}

fn own_start_time() -> Option<u64> {
    start_time(std::process::id())
}

/// Removes the temporary files in `folder` left by writers that no longer run. Only where
/// procfs can tell whether the owner lives (Linux); elsewhere nothing is removed. Best effort:
/// a file that cannot be removed (or a folder that cannot be listed) is left as it is.
fn remove_stale_temps(folder: &Path) {
    if own_start_time().is_none() {
        return;
    }
    let Ok(entries) = fs::read_dir(folder) else { return };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some((pid, start)) = name.to_str().and_then(temp_owner) else { continue };
        if start_time(pid) != Some(start) {
            let _ = fs::remove_file(entry.path());
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_names_record_their_owner() {
        assert_eq!(temp_owner(".out.png.relief-42-1234-0.tmp"), Some((42, 1234)));
        // Names with dots and dashes of their own.
        assert_eq!(temp_owner(".a.relief-b-c.png.relief-7-8-9.tmp"), Some((7, 8)));
        for other in ["out.png", ".out.png.tmp", ".out.png.42-0.tmp", "x.relief-1-2-3.tmp", ".o.relief-1-2.tmp", ".o.relief-1-2-3-4.tmp"] {
            assert_eq!(temp_owner(other), None, "{other}");
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn temps_of_dead_writers_are_removed_and_live_ones_kept() {
        let dir = std::env::temp_dir().join(format!("relief-io-stale-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let me = std::process::id();
        let start = own_start_time().expect("procfs on Linux");
        // A writer with our pid but another start time: a pid reused after a kill.
        let stale = format!(".out.png.relief-{me}-{}-0.tmp", start + 1);
        // A writer that has exited (its pid may live on as another process: start time differs).
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead_pid = child.id();
        child.wait().unwrap();
        let dead = format!(".h.exr.relief-{dead_pid}-{}-3.tmp", start.wrapping_sub(1));
        // This process, writing now: kept. And files that are not relief's: kept.
        let live = format!(".other.png.relief-{me}-{start}-99.tmp");
        for n in [&stale, &dead, &live, &".hidden".to_string(), &"out.png.tmp".to_string()] {
            fs::write(dir.join(n), b"x").unwrap();
        }
        write_atomic(&dir.join("out.png"), |f| std::io::Write::write_all(f, b"new")).unwrap();
        let mut names: Vec<String> =
            fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        let mut want = vec![live.clone(), ".hidden".to_string(), "out.png".to_string(), "out.png.tmp".to_string()];
        want.sort();
        assert_eq!(names, want);
        fs::remove_dir_all(&dir).unwrap();
    }
}
