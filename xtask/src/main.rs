//! `cargo xtask`: every relief workflow behind one command that needs only cargo.
//!
//! * `cargo xtask test`    every test of the workspace, and naga validation of every shader.
//! * `cargo xtask bench`   the benchmarks (release), with their tables.
//! * `cargo xtask shaders` parse and validate every `.wgsl` under `shaders/` with naga.
//! * `cargo xtask bless`   rewrite the golden images after a deliberate change.
//! * `cargo xtask trade`   the speed/accuracy trade study (release): `target/trade/REPORT.md`.
//! * `cargo xtask fuzz`    the cargo-fuzz targets for `--seconds N` each (nightly + cargo-fuzz).
//!
//! With `RELIEF_REQUIRE_GPU=1` (CI sets it) a test that would skip for want of a graphics adapter
//! or Xvfb fails instead, and so does `test` when Xvfb is missing.

mod fuzz;
mod shaders;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let task = args.first().map(String::as_str).unwrap_or("help");
    let rest = &args[args.len().min(1)..];
    let result = match task {
        "test" => test(rest),
        "bench" => bench(rest),
        "shaders" => shaders::validate_all(&project_root()).map(|n| println!("xtask: {n} shader files valid")),
        "bless" => bless(rest),
        "trade" => trade(rest),
        "fuzz" => fuzz::main(rest),
        "help" | "--help" | "-h" => {
            print_help();
            Ok(())
        }
        other => Err(format!("unknown task `{other}`; try `cargo xtask help`")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

fn print_help() {
    println!(
        "cargo xtask <task>\n\n\
         test     run every test (unit, doc, integration, image-diff) and validate the shaders\n\
         bench    run the benchmarks in release and print their tables [-- filter]\n\
         shaders  parse and validate every .wgsl under shaders/ with naga\n\
         bless    rewrite the golden images under tests/golden/ from the current renderer\n\
         trade    the speed/accuracy trade study: target/trade/REPORT.md and charts [--quick]\n\
         fuzz     every cargo-fuzz target for N seconds [--seconds N] [TARGET...] (nightly, cargo-fuzz)"
    );
}

/// The workspace root: xtask lives one level below it.
pub fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(project_root());
    c
}

fn run(step: &str, mut cmd: Command) -> Result<(), String> {
    println!("xtask: == {step}");
    let status = cmd.status().map_err(|e| format!("{step}: could not start: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("{step} failed ({status})")) }
}

fn test(rest: &[String]) -> Result<(), String> {
    let mut ran = Vec::new();
    let n = shaders::validate_all(&project_root())?;
    ran.push(format!("naga validated {n} shader files"));

    let mut unit = cargo();
    unit.args(["test", "--workspace", "--lib", "--bins", "--tests"]).args(rest);
    run("unit and integration tests", unit)?;
    ran.push("cargo test --workspace --lib --bins --tests".into());

    // The renderer's tests run once more on the other software path, so both stay green: the
    // first pass takes the default adapter (lavapipe where Vulkan is installed), this one GL.
    let mut gl = cargo();
    gl.env("WGPU_BACKEND", "gl").args(["test", "--package", "relief-render", "--lib", "--tests"]);
    run("renderer tests on GL (llvmpipe through EGL)", gl)?;
    ran.push("WGPU_BACKEND=gl cargo test -p relief-render".into());
    // The glTF model tests (materials, slots, alpha, shading, heights, the glb export) likewise.
    let mut models = cargo();
    models.env("WGPU_BACKEND", "gl").args(["test", "--package", "relief-scene"]);
    for t in ["model", "model_geometry", "model_shading", "model_height", "export_gltf"] {
        models.args(["--test", t]);
    }
    run("glTF model tests on GL (llvmpipe through EGL)", models)?;
    ran.push("WGPU_BACKEND=gl cargo test -p relief-scene --test model* --test export_gltf".into());

    // The viewer end to end under Xvfb: the workspace pass above ran it on the default adapter
    // (or it printed SKIP); here once more on GL, and loudly skipped without Xvfb (a failure
    // under RELIEF_REQUIRE_GPU=1).
    if on_path("Xvfb") {
        let mut view = cargo();
        view.env("WGPU_BACKEND", "gl").args(["test", "--package", "relief-view", "--test", "xvfb"]);
        run("viewer under Xvfb on GL", view)?;
        ran.push("WGPU_BACKEND=gl cargo test -p relief-view --test xvfb (viewer under Xvfb)".into());
    } else {
        let why = "SKIPPED viewer under Xvfb: Xvfb is not on PATH (Debian: apt-get install xvfb; .ci/run installs it)";
        if relief_testkit::gpu_required() {
            return Err(format!("{why} [{}=1: a skip is a failure]", relief_testkit::REQUIRE_GPU));
        }
        println!("xtask: {why}");
        ran.push(why.into());
    }

    // The renderer embeds shaders/ and relief-scene the demo's scenes/ through symlinks; a
    // published crate must still carry them.
    for (package, file) in [("relief-render", "shaders/relief.wgsl"), ("relief-scene", "scenes/demo/bricks.toml")] {
        let out = cargo()
            .args(["package", "--package", package, "--list", "--allow-dirty", "--offline"])
            .output()
            .map_err(|e| format!("cargo package: {e}"))?;
        let list = String::from_utf8_lossy(&out.stdout);
        if !out.status.success() || !list.lines().any(|l| l.trim() == file) {
            return Err(format!(
                "`cargo package -p {package} --list` does not carry {file}:\n{list}{}",
                String::from_utf8_lossy(&out.stderr)
            ));
        }
        ran.push(format!("cargo package -p {package} --list carries {file}"));
    }

    let mut doc = cargo();
    doc.args(["test", "--workspace", "--doc"]);
    run("doc tests", doc)?;
    ran.push("cargo test --workspace --doc".into());

    // The trade study must not rot: its quick form runs here, in the test build's profile.
    let mut quick = cargo();
    quick.args(["run", "--package", "relief-trade", "--", "--quick"]);
    run("trade study (--quick)", quick)?;
    ran.push("cargo run -p relief-trade -- --quick".into());

    // A short fuzz run of every target where the tools exist; said plainly when it cannot run.
    ran.push(fuzz_smoke()?);

    println!("xtask: ran:");
    for r in &ran {
        println!("xtask:   {r}");
    }
    Ok(())
}

/// Every fuzz target for `RELIEF_FUZZ_SECONDS` (default 15) seconds, after replaying the saved
/// crash inputs; skipped, with the reason, without nightly or cargo-fuzz or when set to 0.
fn fuzz_smoke() -> Result<String, String> {
    let seconds = match std::env::var("RELIEF_FUZZ_SECONDS") {
        Ok(v) => v.parse::<u64>().map_err(|_| format!("RELIEF_FUZZ_SECONDS={v}: not a whole number"))?,
        Err(_) => 15,
    };
    let skip = |why: &str| {
        println!("xtask: == fuzz: SKIPPED: {why}");
        Ok(format!("fuzz targets: SKIPPED ({why})"))
    };
    if seconds == 0 {
        return skip("RELIEF_FUZZ_SECONDS=0");
    }
    if let Err(why) = fuzz::tools() {
        return skip(&why);
    }
    fuzz::build()?;
    let mut ran = Vec::new();
    for t in fuzz::targets()? {
        println!("xtask: == fuzz {t} for {seconds} s");
        ran.push(fuzz::run(&t, seconds)?);
    }
    fuzz::summary(&ran);
    let execs: u64 = ran.iter().map(|r| r.execs).sum();
    Ok(format!("cargo fuzz run: {} targets x {seconds} s, {execs} execs, no crash", ran.len()))
}

fn bench(rest: &[String]) -> Result<(), String> {
    let mut b = cargo();
    b.args(["bench", "--workspace"]).args(rest);
    run("benchmarks (release)", b)
}

fn trade(rest: &[String]) -> Result<(), String> {
    let mut t = cargo();
    t.args(["run", "--release", "--package", "relief-trade", "--"]).args(rest);
    run("trade study", t)
}

fn bless(_rest: &[String]) -> Result<(), String> {
    let mut t = cargo();
    t.env("RELIEF_BLESS", "1").args(["test", "--package", "relief-render", "--test", "golden", "golden"]);
    run("rewrite golden images", t)?;
    // The glTF model goldens (tests/golden/model-*.png) are drawn through relief-scene's Model.
    let mut m = cargo();
    m.env("RELIEF_BLESS", "1").args(["test", "--package", "relief-scene", "--test", "model_geometry", "--test", "model_shading"]);
    run("rewrite the model golden images", m)
}

/// Whether `program` is an executable file in a folder of `PATH`.
fn on_path(program: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| std::env::split_paths(&paths).any(|d| d.join(program).is_file()))
}
