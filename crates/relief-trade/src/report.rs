//! The Markdown report: headings, tables, the machine it ran on, and timing helpers.

use std::fmt::Write as _;
use std::time::Instant;

/// A Markdown document being written, section by section.
#[derive(Debug, Default, Clone)]
pub struct Markdown {
    text: String,
}

impl Markdown {
    /// The text so far.
    #[must_use]
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// A `## ` heading.
    pub fn section(&mut self, title: &str) {
        let _ = write!(self.text, "\n## {title}\n\n");
    }

    /// A `### ` heading.
    pub fn subsection(&mut self, title: &str) {
        let _ = write!(self.text, "\n### {title}\n\n");
    }

    /// A paragraph (a blank line follows).
    pub fn para(&mut self, text: &str) {
        let _ = write!(self.text, "{text}\n\n");
    }

    /// A chart image by file name, relative to the report.
    pub fn image(&mut self, alt: &str, file: &str) {
        let _ = write!(self.text, "![{alt}]({file})\n\n");
    }

    /// A table with a header row.
    pub fn table(&mut self, header: &[&str], rows: &[Vec<String>]) {
        let _ = writeln!(self.text, "| {} |", header.join(" | "));
        let _ = writeln!(self.text, "|{}|", header.iter().map(|_| "---").collect::<Vec<_>>().join("|"));
        for r in rows {
            let _ = writeln!(self.text, "| {} |", r.join(" | "));
        }
        self.text.push('\n');
    }

    /// A table folded into a `<details>` block (for long raw tables).
    pub fn folded_table(&mut self, summary: &str, header: &[&str], rows: &[Vec<String>]) {
        let _ = write!(self.text, "<details><summary>{summary}</summary>\n\n");
        self.table(header, rows);
        self.text.push_str("</details>\n\n");
    }

    /// Raw text, as it is.
    pub fn raw(&mut self, text: &str) {
        self.text.push_str(text);
    }
}

/// The machine a study ran on.
#[derive(Debug, Clone)]
pub struct Machine {
    /// CPU model from /proc/cpuinfo, or "unknown".
    pub cpu: String,
    /// Logical cores the process may use.
    pub cores: usize,
    /// Rayon's worker threads.
    pub threads: usize,
    /// The OS, as Rust names it.
    pub os: &'static str,
}

impl Machine {
    /// The machine this process runs on.
    #[must_use]
    pub fn detect() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split_once(':'))
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        Self {
            cpu,
            cores: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
            threads: rayon::current_num_threads(),
            os: std::env::consts::OS,
        }
    }
}

/// Today's date and time in UTC, `YYYY-MM-DD HH:MM UTC`, from the system clock.
#[must_use]
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Howard Hinnant's civil-from-days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02} UTC", rem / 3600, (rem % 3600) / 60)
}

/// The median wall time of `reps` runs of `f`, in seconds (at least one run).
pub fn median_secs(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// The median time of one call of `f`, in seconds: `f` is run in batches lasting at least
/// `batch_secs` (one call first, to size the batch), so that calls far shorter than the
/// scheduler's time slice are not drowned in noise; the median of `reps` batches, divided by the
/// batch's length.
///
/// Runs on a private one-thread rayon pool: on a shared machine a parallel run waits for its
/// most descheduled worker, which made multi-thread timings swing tenfold; one thread is steady
/// and is the per-core cost.
pub fn median_per_call(reps: usize, batch_secs: f64, f: impl FnMut() + Send) -> f64 {
    static POOL: std::sync::OnceLock<Option<rayon::ThreadPool>> = std::sync::OnceLock::new();
    let pool = POOL.get_or_init(|| rayon::ThreadPoolBuilder::new().num_threads(1).build().ok());
    match pool {
        Some(p) => p.install(|| batched(reps, batch_secs, f)),
        None => batched(reps, batch_secs, f),
    }
}

fn batched(reps: usize, batch_secs: f64, mut f: impl FnMut()) -> f64 {
    let s = Instant::now();
    f();
    let once = s.elapsed().as_secs_f64().max(1e-9);
    let n = ((batch_secs / once).ceil() as usize).clamp(1, 100_000);
    median_secs(reps, || {
        for _ in 0..n {
            f();
        }
    }) / n as f64
}

/// A number with `digits` significant digits, without an exponent for everyday magnitudes.
#[must_use]
pub fn sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..=6).contains(&mag) {
        return format!("{v:.*e}", digits.saturating_sub(1));
    }
    let decimals = (digits as i32 - 1 - mag).max(0) as usize;
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig_formats() {
        assert_eq!(sig(0.012345, 3), "0.0123");
        assert_eq!(sig(1234.6, 3), "1235");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(sig(f64::NAN, 3), "n/a");
        assert_eq!(sig(1.5e-7, 2), "1.5e-7");
    }

    #[test]
    fn date_is_plausible() {
        let d = utc_now();
        assert!(d.ends_with(" UTC") && d.len() == 20, "{d}");
        assert!(d.starts_with("20"), "{d}");
    }
}
