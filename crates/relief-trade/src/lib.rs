//! The speed/accuracy trade study of relief.
//!
//! One run measures every stage of relief against ground truth and writes `REPORT.md` with PNG
//! charts: height to normal (each filter against the analytic normal, against speed), parallax
//! (every technique and step count, view angles 0 to 89 degrees, against the exact intersection,
//! with the engines' presets as points), parallax on a bumpy sphere and torus against their
//! ray-traced views, tangents (the fast method against MikkTSpace, with
//! bevy_mikktspace as the peer), horizon maps (both bakers against shadow rays traced with obvhs)
//! and a closing table of the cheapest setting that reaches each target error.
//!
//! Everything is deterministic (fixed seeds, fixed surfaces) except the timings, which are
//! medians of repeated runs on the machine named at the top of the report.
#![deny(missing_docs)]

pub mod chart;
pub mod curved;
pub mod horizon;
pub mod mesh_horizon;
pub mod normal;
pub mod parallax;
pub mod render;
pub mod report;
pub mod tangent;

use std::path::{Path, PathBuf};

use report::{Machine, Markdown, sig, utc_now};

/// Sizes and counts of one study.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The reduced study (`--quick`).
    pub quick: bool,
    /// Normal map sizes (square).
    pub normal_sizes: Vec<u32>,
    /// Parallax field size (square).
    pub parallax_size: u32,
    /// Every `parallax_stride`-th texel centre is a fragment.
    pub parallax_stride: u32,
    /// View angles from the normal, degrees.
    pub thetas: Vec<f32>,
    /// Timed torus for tangents: (sectors, rings).
    pub tangent_torus: (u32, u32),
    /// Horizon field size (square).
    pub horizon_size: u32,
    /// Random horizon samples.
    pub horizon_samples: usize,
    /// Runs per timing (the median is reported).
    pub reps: usize,
    /// Seed of every random choice.
    pub seed: u64,
    /// Shortest timed batch, seconds (calls are repeated until a batch lasts this long).
    pub batch_secs: f64,
}

impl Config {
    /// The full study: a few minutes in release on two cores.
    #[must_use]
    pub fn full() -> Self {
        Self {
            quick: false,
            normal_sizes: vec![256, 2048],
            parallax_size: 128,
            parallax_stride: 2,
            thetas: vec![0.0, 15.0, 30.0, 45.0, 60.0, 70.0, 75.0, 80.0, 85.0, 89.0],
            tangent_torus: (320, 156),
            horizon_size: 128,
            horizon_samples: 4000,
            reps: 5,
            seed: 0x7EAD_E5EE_D,
            batch_secs: 0.02,
        }
    }

    /// `--quick`: under a minute in the dev profile.
    #[must_use]
    pub fn quick() -> Self {
        Self {
            quick: true,
            normal_sizes: vec![256],
            parallax_size: 64,
            parallax_stride: 4,
            thetas: vec![0.0, 45.0, 70.0, 85.0, 89.0],
            tangent_torus: (100, 50),
            horizon_size: 48,
            horizon_samples: 400,
            reps: 3,
            batch_secs: 0.002,
            ..Self::full()
        }
    }

    /// The smallest study that still fills every section: for tests.
    #[must_use]
    pub fn tiny() -> Self {
        Self {
            normal_sizes: vec![32],
            parallax_size: 16,
            parallax_stride: 2,
            thetas: vec![0.0, 70.0, 89.0],
            tangent_torus: (16, 8),
            horizon_size: 16,
            horizon_samples: 60,
            reps: 1,
            batch_secs: 0.0,
            ..Self::quick()
        }
    }
}

/// Why a study could not be written.
#[derive(Debug)]
pub enum TradeError {
    /// Creating the folder or writing a file failed.
    Io(PathBuf, std::io::Error),
    /// A chart could not be drawn.
    Chart(String, String),
}

impl std::fmt::Display for TradeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TradeError::Io(p, e) => write!(f, "{}: {e}", p.display()),
            TradeError::Chart(file, e) => write!(f, "chart {file}: {e}"),
        }
    }
}

impl std::error::Error for TradeError {}

/// Everything one study measured.
#[derive(Debug, Clone)]
pub struct Study {
    /// Height to normal.
    pub normal: Vec<normal::NormalRow>,
    /// Parallax.
    pub parallax: parallax::ParallaxStudy,
    /// Parallax on curved surfaces.
    pub curved: curved::CurvedStudy,
    /// Tangents.
    pub tangent: tangent::TangentStudy,
    /// Horizon.
    pub horizon: horizon::HorizonStudy,
    /// Horizon maps on a curved mesh: flat bake against mesh bake.
    pub mesh_horizon: mesh_horizon::MeshHorizonStudy,
    /// Rendered images against the ray-traced ground truth.
    pub render: render::RenderStudy,
}

/// Runs every measurement of `cfg`, printing progress to stderr.
#[must_use]
pub fn measure(cfg: &Config) -> Study {
    eprintln!("relief-trade: height to normal");
    let normal = normal::measure(cfg);
    eprintln!("relief-trade: parallax");
    let parallax = parallax::measure(cfg);
    eprintln!("relief-trade: parallax on curved surfaces");
    let curved = curved::measure(cfg);
    eprintln!("relief-trade: tangents");
    let tangent = tangent::measure(cfg);
    eprintln!("relief-trade: horizon");
    let horizon = horizon::measure(cfg);
    eprintln!("relief-trade: horizon maps on a curved mesh");
    let mesh_horizon = mesh_horizon::measure(cfg);
    eprintln!("relief-trade: rendered images");
    let render = render::measure(cfg);
    Study { normal, parallax, curved, tangent, horizon, mesh_horizon, render }
}

/// One line of the closing table.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// The target, in words.
    pub target: String,
    /// The cheapest setting that reaches it, or `none of those measured`.
    pub cheapest: String,
    /// Its cost, in words.
    pub cost: String,
    /// What it reached.
    pub reached: String,
}

fn parallax_target(study: &parallax::ParallaxStudy, theta: f32, what: &str, ok: impl Fn(&parallax::AtAngle) -> bool, reached: impl Fn(&parallax::AtAngle) -> String) -> Target {
    let th = study.nearest_theta(theta);
    let mut hits: Vec<parallax::AtAngle> = study.at_angle(th).into_iter().filter(|a| ok(a)).collect();
    hits.sort_by(|a, b| a.samples.total_cmp(&b.samples).then(a.ns.total_cmp(&b.ns)));
    let target = format!("{what} at {th}° (every surface)");
    match hits.first() {
        Some(a) => Target {
            target,
            cheapest: study.settings[a.setting].label.clone(),
            cost: format!("{} samples/fragment, {} ns/fragment", sig(a.samples, 3), sig(a.ns, 3)),
            reached: reached(a),
        },
        None => Target { target, cheapest: "none of those measured".into(), cost: "-".into(), reached: "-".into() },
    }
}

/// The closing table: the cheapest technique and setting that reaches each target.
#[must_use]
pub fn closing(study: &Study) -> Vec<Target> {
    let p = &study.parallax;
    let mean = |a: &parallax::AtAngle| format!("worst surface mean {} texels, skipped {:.2}%", sig(a.worst_mean_texels, 3), 100.0 * a.skipped);
    let mut out = vec![
        parallax_target(p, 45.0, "mean UV error under half a texel", |a| a.worst_mean_texels < 0.5, mean),
        parallax_target(p, 70.0, "mean UV error under half a texel", |a| a.worst_mean_texels < 0.5, mean),
        parallax_target(p, 70.0, "mean UV error under 0.1 texel", |a| a.worst_mean_texels < 0.1, mean),
        parallax_target(p, 85.0, "mean UV error under half a texel", |a| a.worst_mean_texels < 0.5, mean),
        parallax_target(p, 70.0, "under 1% of fragments more than a texel off", |a| a.skipped < 0.01, mean),
        parallax_target(p, 89.0, "under 1% of fragments more than a texel off", |a| a.skipped < 0.01, mean),
    ];
    for &size in study.normal.iter().map(|r| r.size).collect::<std::collections::BTreeSet<_>>().iter() {
        for limit in [0.1, 0.01] {
            let target = format!("normals: RMS error under {limit}° on every field at {size}^2");
            let mut best: Option<(relief_normal::Filter, f64, f64)> = None;
            for f in relief_normal::Filter::ALL {
                let rows: Vec<&normal::NormalRow> = study.normal.iter().filter(|r| r.size == size && r.filter == f).collect();
                if rows.is_empty() || rows.iter().any(|r| r.rms_deg >= limit) {
                    continue;
                }
                let speed = rows.iter().map(|r| r.mpix_per_s).sum::<f64>() / rows.len() as f64;
                let worst = rows.iter().map(|r| r.rms_deg).fold(0.0, f64::max);
                if best.is_none_or(|b| speed > b.1) {
                    best = Some((f, speed, worst));
                }
            }
            out.push(match best {
                Some((f, speed, worst)) => Target {
                    target,
                    cheapest: f.name().into(),
                    cost: format!("{} MPixel/s", sig(speed, 3)),
                    reached: format!("worst RMS {}°", sig(worst, 3)),
                },
                None => Target { target, cheapest: "none of those measured".into(), cost: "-".into(), reached: "-".into() },
            });
        }
    }
    for limit in [0.05, 0.02] {
        let target = format!("horizon: shadow mismatch under {}%", 100.0 * limit);
        let mut hits: Vec<&horizon::HorizonRow> = study.horizon.rows.iter().filter(|r| r.mismatch < limit).collect();
        hits.sort_by(|a, b| a.bake_ms.total_cmp(&b.bake_ms));
        out.push(match hits.first() {
            Some(r) => Target {
                target,
                cheapest: format!("D={} {}", r.directions, r.method),
                cost: format!("{} ms bake at {}^2", sig(r.bake_ms, 3), study.horizon.size),
                reached: format!("mismatch {:.2}%, mean error {}°", 100.0 * r.mismatch, sig(r.mean_err_deg, 3)),
            },
            None => Target { target, cheapest: "none of those measured".into(), cost: "-".into(), reached: "-".into() },
        });
    }
    out
}

/// Every chart of the study.
#[must_use]
pub fn charts(study: &Study) -> Vec<chart::Chart> {
    let mut c = vec![normal::chart(&study.normal)];
    c.extend(parallax::charts(&study.parallax));
    c.push(tangent::chart(&study.tangent));
    c.push(horizon::chart(&study.horizon));
    c
}

/// The report's Markdown for `study`, made by `command` on this machine.
#[must_use]
pub fn report(study: &Study, cfg: &Config, command: &str) -> String {
    let m = Machine::detect();
    let mut md = Markdown::default();
    md.raw("# relief: the speed/accuracy trade study\n\n");
    md.para(&format!(
        "Generated by `{command}` on {} ({} study). Machine: {}, {} logical cores ({} rayon threads), {}. Adapter: {} \
         (*Rendered images* only). Seed {:#x}; every surface and sample is deterministic, \
         timings are medians of {} runs and vary with the machine's load.",
        utc_now(),
        if cfg.quick { "quick" } else { "full" },
        m.cpu,
        m.cores,
        m.threads,
        m.os,
        study.render.adapter.as_deref().unwrap_or("none"),
        cfg.seed,
        cfg.reps
    ));
    md.para(
        "Reproduce: `cargo run --release -p relief-trade` (the full study, into `target/trade/`), or add `--quick` for the \
         reduced one the tests run; `--out DIR` writes elsewhere.",
    );
    let charts = charts(study);
    md.section("Closing table");
    md.para("The cheapest measured setting that reaches each target (parallax cost: samples per fragment, then time).");
    let rows: Vec<Vec<String>> =
        closing(study).into_iter().map(|t| vec![t.target, t.cheapest, t.cost, t.reached]).collect();
    md.table(&["target", "cheapest setting", "cost", "reached"], &rows);
    normal::write(&mut md, &study.normal);
    let pc: Vec<chart::Chart> = charts.iter().filter(|c| c.file.starts_with("parallax")).cloned().collect();
    parallax::write(&mut md, &study.parallax, &pc);
    curved::write(&mut md, &study.curved, &study.parallax);
    tangent::write(&mut md, &study.tangent);
    horizon::write(&mut md, &study.horizon);
    mesh_horizon::write(&mut md, &study.mesh_horizon);
    render::write(&mut md, &study.render);
    md.as_str().to_string()
}

/// Runs the study of `cfg` and writes `REPORT.md` and the charts into `out`.
///
/// # Errors
/// [`TradeError`] when the folder or a file cannot be written.
pub fn run(cfg: &Config, out: &Path, command: &str) -> Result<Study, TradeError> {
    std::fs::create_dir_all(out).map_err(|e| TradeError::Io(out.to_path_buf(), e))?;
    let study = measure(cfg);
    for c in charts(&study) {
        chart::draw(&c, out).map_err(|e| TradeError::Chart(c.file.clone(), e))?;
    }
    if let Some(p) = &study.curved.pictures {
        for (file, image) in p.files() {
            let path = out.join(file);
            image.write_png(&path).map_err(|e| TradeError::Chart(file.to_string(), e.to_string()))?;
        }
    }
    let text = report(&study, cfg, command);
    // Written whole to a temporary name and renamed, so no reader sees half a report.
    let tmp = out.join("REPORT.md.tmp");
    std::fs::write(&tmp, text).map_err(|e| TradeError::Io(tmp.clone(), e))?;
    let dst = out.join("REPORT.md");
    std::fs::rename(&tmp, &dst).map_err(|e| TradeError::Io(dst, e))?;
    Ok(study)
}

#[cfg(test)]
mod tests;
