//! `cargo xtask fuzz`: the cargo-fuzz targets under `fuzz/`, each for a fixed time, with their
//! execution counts, and the crash inputs kept in `fuzz/regressions/` replayed first.
//!
//! cargo-fuzz needs a nightly toolchain (sanitizers) and the `cargo-fuzz` subcommand; where either
//! is missing, [`tools`] says which, and `cargo xtask test` skips its short fuzz run saying why.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use crate::project_root;

/// The outcome of one target's run.
pub struct Ran {
    /// The target's name.
    pub target: String,
    /// Wall-clock seconds the fuzzing itself took (not the build).
    pub seconds: f64,
    /// Inputs executed, as libFuzzer's final statistics count them.
    pub execs: u64,
    /// Regression inputs replayed before fuzzing.
    pub replayed: usize,
}

/// The fuzz targets, as `fuzz/Cargo.toml` names its `[[bin]]`s.
pub fn targets() -> Result<Vec<String>, String> {
    let manifest = project_root().join("fuzz/Cargo.toml");
    let text = std::fs::read_to_string(&manifest).map_err(|e| format!("{}: {e}", manifest.display()))?;
    let mut in_bin = false;
    let mut names = Vec::new();
    for line in text.lines().map(str::trim) {
        if line.starts_with('[') {
            in_bin = line == "[[bin]]";
        } else if in_bin && let Some(v) = line.strip_prefix("name") {
            let v = v.trim_start().trim_start_matches('=').trim().trim_matches('"');
            names.push(v.to_string());
        }
    }
    if names.is_empty() {
        return Err(format!("{} names no [[bin]] fuzz target", manifest.display()));
    }
    Ok(names)
}

/// A `cargo` that runs on the nightly toolchain (through rustup), in `fuzz/`.
fn nightly_cargo() -> Command {
    let mut c = Command::new("rustup");
    c.args(["run", "nightly", "cargo"]).current_dir(project_root().join("fuzz"));
    // The stable toolchain's settings of the outer `cargo xtask` must not leak into nightly.
    for var in ["CARGO", "RUSTC", "RUSTDOC", "RUSTC_WRAPPER", "CARGO_TARGET_DIR", "RUSTFLAGS"] {
        c.env_remove(var);
    }
    c
}

/// `Ok` where fuzzing can run here; otherwise why not.
pub fn tools() -> Result<(), String> {
    let ok = |mut c: Command| c.stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    let mut rustc = Command::new("rustup");
    rustc.args(["run", "nightly", "rustc", "--version"]);
    if !ok(rustc) {
        return Err("no nightly toolchain (rustup toolchain install nightly)".into());
    }
    let mut fuzz = nightly_cargo();
    fuzz.args(["fuzz", "--version"]);
    if !ok(fuzz) {
        return Err("cargo-fuzz is not installed (cargo install cargo-fuzz --locked)".into());
    }
    Ok(())
}

/// Where the fuzz builds, working corpora, crash artifacts and logs go: `<target>/fuzz/`, apart
/// from the workspace's own builds (sanitizer flags would otherwise rebuild everything).
fn work_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| project_root().join("target"), PathBuf::from);
    let target = if target.is_absolute() { target } else { project_root().join(target) };
    target.join("fuzz")
}

/// Builds every target once (release, debug assertions, AddressSanitizer: cargo-fuzz's default).
pub fn build() -> Result<(), String> {
    let dir = work_dir();
    let mut c = nightly_cargo();
    c.args(["fuzz", "build", "--target-dir"]).arg(dir.join("build"));
    println!("xtask: == build the fuzz targets (nightly, cargo-fuzz)");
    let t = Instant::now();
    let status = c.status().map_err(|e| format!("cargo fuzz build: could not start: {e}"))?;
    if !status.success() {
        return Err(format!("cargo fuzz build failed ({status})"));
    }
    println!("xtask: fuzz targets built in {:.0} s", t.elapsed().as_secs_f64());
    Ok(())
}

/// The files of a folder, sorted; none when it does not exist.
fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// Replays `fuzz/regressions/<target>/*` (each once), then fuzzes `target` for `seconds`, seeded
/// from `fuzz/seeds/<target>/`. A crash fails with the log's tail and where the input was saved.
pub fn run(target: &str, seconds: u64) -> Result<Ran, String> {
    let work = work_dir();
    let root = project_root();
    let corpus = work.join("corpus").join(target);
    let artifacts = work.join("artifacts").join(target);
    let logs = work.join("logs");
    for d in [&corpus, &artifacts, &logs] {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    let base = || {
        let mut c = nightly_cargo();
        c.args(["fuzz", "run", "--target-dir"]).arg(work.join("build")).arg(target);
        c
    };
    let libfuzzer_flags = |c: &mut Command| {
        // A slow input (10 s) or one that takes over 2 GiB is a bug, as a crash is.
        c.arg("--").arg("-timeout=10").arg("-rss_limit_mb=2048").arg("-print_final_stats=1");
        let mut prefix = artifacts.clone().into_os_string();
        prefix.push("/");
        let mut a = std::ffi::OsString::from("-artifact_prefix=");
        a.push(prefix);
        c.arg(a);
    };

    let regressions = files_in(&root.join("fuzz/regressions").join(target));
    if !regressions.is_empty() {
        let mut c = base();
        c.args(&regressions);
        libfuzzer_flags(&mut c);
        let log = logs.join(format!("{target}-regressions.log"));
        let (ok, _) = logged(c, &log)?;
        if !ok {
            return Err(format!("{target}: a regression input fails again; see {}\n{}", log.display(), tail(&log)));
        }
    }

    let mut c = base();
    c.arg(&corpus);
    let seeds = root.join("fuzz/seeds").join(target);
    if seeds.is_dir() {
        c.arg(&seeds);
    }
    libfuzzer_flags(&mut c);
    c.arg(format!("-max_total_time={seconds}"));
    let log = logs.join(format!("{target}.log"));
    let t = Instant::now();
    let (ok, execs) = logged(c, &log)?;
    let elapsed = t.elapsed().as_secs_f64();
    if !ok {
        return Err(format!(
            "{target}: crashed after {elapsed:.0} s; the input is in {}; log {}\n{}",
            artifacts.display(),
            log.display(),
            tail(&log)
        ));
    }
    Ok(Ran { target: target.into(), seconds: elapsed, execs: execs.unwrap_or(0), replayed: regressions.len() })
}

/// Runs `c` with its output in `log`; whether it succeeded and libFuzzer's executed-unit count.
fn logged(mut c: Command, log: &Path) -> Result<(bool, Option<u64>), String> {
    let file = std::fs::File::create(log).map_err(|e| format!("{}: {e}", log.display()))?;
    let err = file.try_clone().map_err(|e| format!("{}: {e}", log.display()))?;
    let status = c
        .stdout(Stdio::from(file))
        .stderr(Stdio::from(err))
        .status()
        .map_err(|e| format!("cargo fuzz run: could not start: {e}"))?;
    let execs = std::fs::File::open(log).ok().and_then(|f| {
        BufReader::new(f).lines().map_while(Result::ok).find_map(|l| {
            l.strip_prefix("stat::number_of_executed_units:").and_then(|v| v.trim().parse().ok())
        })
    });
    Ok((status.success(), execs))
}

/// The last 40 lines of a log.
fn tail(log: &Path) -> String {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(40)..].join("\n")
}

/// `cargo xtask fuzz [--seconds N] [TARGET...]`: every target (or those named) for N seconds
/// each (default 60), one after another.
pub fn main(rest: &[String]) -> Result<(), String> {
    let mut seconds = 60u64;
    let mut chosen = Vec::new();
    let mut args = rest.iter();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seconds" => {
                let v = args.next().ok_or("--seconds needs a number")?;
                seconds = v.parse().map_err(|_| format!("--seconds {v}: not a whole number of seconds"))?;
            }
            s if s.starts_with('-') => return Err(format!("unknown option {s}; usage: cargo xtask fuzz [--seconds N] [TARGET...]")),
            name => chosen.push(name.to_string()),
        }
    }
    let all = targets()?;
    if let Some(bad) = chosen.iter().find(|c| !all.contains(c)) {
        return Err(format!("no fuzz target `{bad}`; the targets are {}", all.join(", ")));
    }
    if chosen.is_empty() {
        chosen = all;
    }
    tools().map_err(|why| format!("cannot fuzz here: {why}"))?;
    build()?;
    let mut ran = Vec::new();
    for t in &chosen {
        println!("xtask: == fuzz {t} for {seconds} s");
        let r = run(t, seconds)?;
        println!("xtask: fuzz {t}: {:.0} s, {} execs, {} regression inputs replayed, no crash", r.seconds, r.execs, r.replayed);
        ran.push(r);
    }
    summary(&ran);
    Ok(())
}

/// One line per target.
pub fn summary(ran: &[Ran]) {
    println!("xtask: fuzzing, per target (seconds, executions):");
    for r in ran {
        println!("xtask:   {:<18} {:>6.0} s {:>12} execs", r.target, r.seconds, r.execs);
    }
}
