//! Shared helpers of relief-render's tests: an adapter or a clear skip, FLIP image comparison
//! against golden references, and small scenes.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use relief_render::{Renderer, RendererOptions, RgbaImage};
use relief_testkit::Flip;

pub mod scenes;
pub mod twin;

/// The renderer on the adapter the environment selects, or `None` (with a clear message) when
/// the machine has none: those tests are then skipped, not failed, except under
/// `RELIEF_REQUIRE_GPU=1` (CI), where that is a failure.
pub fn renderer(test: &str) -> Option<Renderer> {
    match Renderer::new(&RendererOptions::default()) {
        Ok(r) => {
            eprintln!("{test}: rendering on {}", r.adapter_info().summary());
            Some(r)
        }
        Err(e @ relief_render::RenderError::NoAdapter { .. }) => {
            relief_testkit::skip(&format!("SKIPPED {test}: no graphics adapter ({e})"));
            None
        }
        Err(e) => panic!("{test}: renderer creation failed: {e}"),
    }
}

/// The workspace root (the crate lives at `crates/relief-render`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Where failing comparisons put their images.
pub fn diff_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| workspace_root().join("target"), PathBuf::from);
    target.join("golden-diff")
}

/// One acceptance rule of a FLIP comparison (the pattern of wgpu's own image tests).
#[derive(Debug, Clone, Copy)]
pub enum Check {
    /// The mean FLIP error must not exceed this.
    Mean(f32),
    /// The given percentile (0..1) of the FLIP errors must not exceed `threshold`.
    Percentile { percentile: f32, threshold: f32 },
}

/// FLIP statistics of one comparison.
#[derive(Debug, Clone, Copy)]
pub struct FlipStats {
    pub mean: f32,
    pub p95: f32,
    pub p99: f32,
    pub max: f32,
}

/// FLIP of `test` against `reference` (same size), with the error map as an RGBA picture.
pub fn flip(reference: &RgbaImage, test: &RgbaImage) -> (FlipStats, Vec<u8>) {
    let mut f = Flip::compare(reference, test).unwrap_or_else(|e| panic!("{e}"));
    let stats = FlipStats { mean: f.mean(), p95: f.percentile(0.95), p99: f.percentile(0.99), max: f.max() };
    (stats, f.error_rgba())
}

/// Evaluates the checks; `Err` lists the ones that failed.
pub fn evaluate(stats: &FlipStats, reference: &RgbaImage, test: &RgbaImage, checks: &[Check]) -> Result<(), String> {
    assert!(!checks.is_empty(), "a comparison with no checks proves nothing");
    let mut f = Flip::compare(reference, test).map_err(|e| e.to_string())?;
    let mut failed = Vec::new();
    for c in checks {
        match *c {
            Check::Mean(t) => {
                if stats.mean > t {
                    failed.push(format!("mean {:.5} > {t}", stats.mean));
                }
            }
            Check::Percentile { percentile, threshold } => {
                let v = f.percentile(percentile);
                if v > threshold {
                    failed.push(format!("p{} {v:.5} > {threshold}", percentile * 100.0));
                }
            }
        }
    }
    if failed.is_empty() { Ok(()) } else { Err(failed.join(", ")) }
}

fn read_png(path: &Path) -> Result<RgbaImage, String> {
    let r = relief_io::read_raster(path, &relief_io::Limits::default()).map_err(|e| e.to_string())?;
    if r.channels != 4 {
        return Err(format!("{} has {} channels, expected RGBA", path.display(), r.channels));
    }
    // relief-io keeps row 0 at the bottom; pictures are top row first.
    let row = r.width as usize * 4;
    let mut bytes = Vec::with_capacity(r.data.len());
    for chunk in r.data.chunks_exact(row).rev() {
        bytes.extend(chunk.iter().map(|v| (v * 255.0).round() as u8));
    }
    RgbaImage::new(r.width, r.height, bytes).map_err(|e| e.to_string())
}

/// Compares `actual` with `tests/golden/<name>.png` under `checks`.
///
/// * `RELIEF_BLESS=1` rewrites the reference (`cargo xtask bless`).
/// * A missing reference fails when `CI` is set; elsewhere it is written, loudly.
/// * On failure the actual image and the FLIP difference image are written under
///   `target/golden-diff/` and named in the panic message.
pub fn assert_golden(name: &str, tag: &str, actual: &RgbaImage, checks: &[Check]) {
    let golden = workspace_root().join("tests/golden").join(format!("{name}.png"));
    if std::env::var_os("RELIEF_BLESS").is_some_and(|v| v == "1") {
        actual.write_png(&golden).expect("write golden image");
        eprintln!("{name}: blessed {}", golden.display());
        return;
    }
    if !golden.exists() {
        if std::env::var_os("CI").is_some() {
            panic!("{name}: reference {} is missing; run `cargo xtask bless` and commit it", golden.display());
        }
        actual.write_png(&golden).expect("write golden image");
        eprintln!("{name}: NOTE: no reference existed; wrote {} (commit it)", golden.display());
        return;
    }
    let reference = read_png(&golden).unwrap_or_else(|e| panic!("{name}: cannot read the reference: {e}"));
    let same_size = (reference.width(), reference.height()) == (actual.width(), actual.height());
    let (stats, diff) = if same_size { flip(&reference, actual) } else { (FlipStats { mean: 1.0, p95: 1.0, p99: 1.0, max: 1.0 }, Vec::new()) };
    eprintln!(
        "{name} [{tag}]: FLIP mean {:.5} p95 {:.5} p99 {:.5} max {:.5}",
        stats.mean, stats.p95, stats.p99, stats.max
    );
    let verdict = if same_size { evaluate(&stats, &reference, actual, checks) } else { Err("size differs".into()) };
    if let Err(why) = verdict {
        let dir = diff_dir();
        std::fs::create_dir_all(&dir).expect("create the diff folder");
        let a = dir.join(format!("{name}-{tag}-actual.png"));
        actual.write_png(&a).expect("write actual");
        let mut msg = format!("{name}: {why}; actual image: {}", a.display());
        if same_size {
            let d = dir.join(format!("{name}-{tag}-difference.png"));
            RgbaImage::new(actual.width(), actual.height(), diff).unwrap().write_png(&d).expect("write difference");
            msg += &format!(", FLIP difference: {}", d.display());
        }
        panic!("{msg}");
    }
}

/// Whether the adapter can render the 32-bit float probe targets the CPU-twin tests read; GL
/// adapters without renderable float formats cannot (the renderer says so with a typed error).
/// Both of CI's software paths can, so there a skip is a failure (`RELIEF_REQUIRE_GPU=1`).
pub fn probe_supported(r: &Renderer) -> bool {
    let m = relief_render::Material::default();
    let s = scenes::plane_scene(r, &m, glam::Vec3::new(0.0, 0.0, 2.0), relief_render::Lights::default());
    match r.render_probe(&s, 4, 4) {
        Ok(_) => true,
        Err(e @ relief_render::RenderError::Pipeline { .. }) if e.to_string().contains("not renderable") => {
            relief_testkit::skip(&format!("SKIPPED: {} cannot render the probe targets ({e})", r.adapter_info().summary()));
            false
        }
        Err(e) => panic!("probe render failed: {e}"),
    }
}
