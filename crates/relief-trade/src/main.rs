//! `relief-trade [--quick] [--out DIR]`: runs the trade study and writes REPORT.md and charts.

use std::path::PathBuf;
use std::process::ExitCode;

fn workspace_root() -> PathBuf {
    // crates/relief-trade -> the workspace root.
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn main() -> ExitCode {
    let mut quick = false;
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--out" => match args.next() {
                Some(d) => out = Some(PathBuf::from(d)),
                None => {
                    eprintln!("relief-trade: --out needs a folder");
                    return ExitCode::from(2);
                }
            },
            "-h" | "--help" => {
                println!("relief-trade [--quick] [--out DIR]\n\nRuns the speed/accuracy study and writes DIR/REPORT.md and PNG charts (default DIR: target/trade under the workspace root).");
                return ExitCode::SUCCESS;
            }
            other => {
                eprintln!("relief-trade: unknown argument {other:?} (try --help)");
                return ExitCode::from(2);
            }
        }
    }
    let out = out.unwrap_or_else(|| workspace_root().join("target/trade"));
    let cfg = if quick { relief_trade::Config::quick() } else { relief_trade::Config::full() };
    let command = format!(
        "cargo run{} -p relief-trade --{}",
        if cfg!(debug_assertions) { "" } else { " --release" },
        std::env::args().skip(1).map(|a| format!(" {a}")).collect::<String>()
    );
    let start = std::time::Instant::now();
    match relief_trade::run(&cfg, &out, &command) {
        Ok(_) => {
            eprintln!("relief-trade: wrote {} in {:.1} s", out.join("REPORT.md").display(), start.elapsed().as_secs_f64());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("relief: {e}");
            ExitCode::from(1)
        }
    }
}
