//! `relief cache`: what the bake cache holds and its limit; `--trim SIZE` evicts the least
//! recently used entries down to a size, `--clear` removes every entry. Only relief's entry files
//! are ever removed.

use std::path::PathBuf;

use relief_scene::{CacheUsage, parse_size};

use crate::cmd::plan::cache_arg;
use crate::error::{CliError, CliResult};

/// Arguments of `relief cache`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The bake cache [default: $RELIEF_CACHE, else the user's cache folder /relief].
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Evict the least recently used entries until at most SIZE remain (e.g. 500M, 2G).
    #[arg(long, value_name = "SIZE", conflicts_with = "clear")]
    pub trim: Option<String>,
    /// Remove every entry.
    #[arg(long)]
    pub clear: bool,
}

/// Runs `relief cache`.
pub fn run(args: Args) -> CliResult {
    let trim = match args.trim.as_deref().map(parse_size).transpose() {
        Ok(t) => t,
        Err(e) => return Err(CliError::usage(format!("--trim: {e}"))),
    };
    let cache = cache_arg(args.cache)?;
    let dir = cache.dir().display().to_string();
    let removed = if args.clear {
        Some(cache.clear().map_err(CliError::failed)?)
    } else if let Some(Some(size)) = trim {
        Some(cache.evict_to(size, None).map_err(CliError::failed)?)
    } else {
        None
    };
    let now = cache.usage().map_err(CliError::failed)?;
    let limit = cache.limit().map_or_else(|| "no limit".to_string(), |l| format!("limit {}", size(l)));
    if let Some(r) = removed {
        println!("relief cache: removed {} from {dir}", entries(r));
    }
    println!("relief cache: {dir}: {} ({limit})", entries(now));
    Ok(())
}

fn entries(u: CacheUsage) -> String {
    format!("{} entr{}, {}", u.entries, if u.entries == 1 { "y" } else { "ies" }, size(u.bytes))
}

/// Bytes in the largest binary unit that keeps the number at or above 1.
fn size(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 { format!("{bytes} B") } else { format!("{v:.1} {}", UNITS[u]) }
}
