//! Horizon: D = 4, 8, 16 with both bakers, against shadow rays traced with obvhs (relief-truth).

use relief_field::procedural::{Rocks, SplitMix64};
use relief_field::{Edge, Surface};
use relief_horizon::{Directions, HorizonMap, HorizonOptions, Method, bake, shadow};
use relief_truth::horizon::{HorizonTruth, mean_true_horizon, score};

use crate::Config;
use crate::chart::{Chart, Point};
use crate::report::{Markdown, median_per_call, sig};

/// Amplitude of the test surface, UV units: tall enough that many texels are shadowed.
pub const AMPLITUDE: f32 = 0.05;
/// Bisection steps per true horizon: ~2e-4 degrees.
const HALVINGS: u32 = 20;

/// One bake measured.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonRow {
    /// Directions, 4, 8 or 16.
    pub directions: u32,
    /// `sweep` or `march`.
    pub method: &'static str,
    /// Bake time in milliseconds (median of batches, one thread).
    pub bake_ms: f64,
    /// Mean |map horizon - true horizon| at random azimuths, degrees.
    pub mean_err_deg: f64,
    /// 95th percentile of that error, degrees.
    pub p95_err_deg: f64,
    /// Share of random lights where the map's lit/shadowed verdict differs from the shadow ray.
    pub mismatch: f64,
}

/// One GPU storage format of the 8-direction sweep map, measured at level 0.
#[derive(Debug, Clone, PartialEq)]
pub struct FormatRow {
    /// The format's name (`rgba8`, `rgba16`, `float`).
    pub format: &'static str,
    /// Bytes per texel for 8 directions (two RGBA textures).
    pub bytes_per_texel: u32,
    /// Largest |quantised - float| sin(alpha).
    pub max_sin_err: f64,
    /// Share of (texel, light) pairs on a grid of lights (64 azimuths x 16 elevations in
    /// 1.5–46.5°, off the degenerate 0°) whose hard-shadow verdict differs from the float map's.
    pub mismatch_vs_float: f64,
    /// Shadow mismatch against the ray-traced lights (as [`HorizonRow::mismatch`]).
    pub mismatch_vs_rays: f64,
    /// Mean horizon error against the ray-traced horizons, degrees.
    pub mean_err_deg: f64,
}

/// What the section measured.
#[derive(Debug, Clone)]
pub struct HorizonStudy {
    /// Field size.
    pub size: u32,
    /// Random (texel, azimuth, elevation) samples.
    pub samples: usize,
    /// Mean true horizon over the samples, degrees.
    pub mean_true_deg: f64,
    /// The bakes.
    pub rows: Vec<HorizonRow>,
    /// The renderer's storage formats of the 8-direction sweep map.
    pub formats: Vec<FormatRow>,
}

/// Bakes and scores every direction count with both bakers.
#[must_use]
pub fn measure(cfg: &Config) -> HorizonStudy {
    let n = cfg.horizon_size;
    let field = Rocks::default().generate(n, n).unwrap_or_else(|_| relief_field::HeightField::flat(1, 1, 0.0).expect("1x1"));
    let surface = Surface::new(field, AMPLITUDE, Edge::Wrap).expect("a positive amplitude is valid");
    let mut rows = Vec::new();
    let Ok(truth) = HorizonTruth::flat(&surface, HALVINGS) else {
        return HorizonStudy { size: n, samples: 0, mean_true_deg: 0.0, rows, formats: Vec::new() };
    };
    // Traced once; every bake is scored at the same samples.
    let samples = truth.samples(cfg.horizon_samples, &mut SplitMix64::new(cfg.seed));
    for d in [Directions::Four, Directions::Eight, Directions::Sixteen] {
        for (name, method) in [("sweep", Method::Sweep), ("march", Method::March)] {
            let opts = HorizonOptions::new(d);
            let map: HorizonMap = bake(&surface, &opts, method);
            let secs = median_per_call(cfg.reps, cfg.batch_secs, || {
                std::hint::black_box(bake(&surface, &opts, method));
            });
            let s = score(&samples, |i, j| map.sin_alpha(i, j), |sins, light| shadow(sins, light, 0.0) == 1.0);
            rows.push(HorizonRow {
                directions: d.count(),
                method: name,
                bake_ms: secs * 1e3,
                mean_err_deg: s.mean_err,
                p95_err_deg: s.p95_err,
                mismatch: s.mismatch,
            });
        }
    }
    let map = bake(&surface, &HorizonOptions::new(Directions::Eight), Method::Sweep);
    let mut formats = Vec::new();
    for f in relief_render::HorizonFormat::ALL {
        let q = f.quantised(&map);
        let max_sin_err = map.as_slice().iter().zip(q.as_slice()).map(|(a, b)| f64::from((a - b).abs())).fold(0.0, f64::max);
        let s = score(&samples, |i, j| q.sin_alpha(i, j), |sins, light| shadow(sins, light, 0.0) == 1.0);
        let (mut differ, mut total) = (0u64, 0u64);
        for j in 0..map.height() {
            for i in 0..map.width() {
                let (a, b) = (map.sin_alpha(i, j), q.sin_alpha(i, j));
                for az in 0..64 {
                    for el in 0..16 {
                        let (phi, theta) = ((az as f32 * 5.625).to_radians(), ((el as f32 + 0.5) * 3.0).to_radians());
                        let light = glam::Vec3::new(theta.cos() * phi.cos(), theta.cos() * phi.sin(), theta.sin());
                        total += 1;
                        differ += u64::from(shadow(a, light, 0.0) != shadow(b, light, 0.0));
                    }
                }
            }
        }
        let bytes_per_texel = match f {
            relief_render::HorizonFormat::Unorm8 => 8,
            relief_render::HorizonFormat::Unorm16 | relief_render::HorizonFormat::Float => 16,
        };
        formats.push(FormatRow {
            format: f.name(),
            bytes_per_texel,
            max_sin_err,
            mismatch_vs_float: differ as f64 / total.max(1) as f64,
            mismatch_vs_rays: s.mismatch,
            mean_err_deg: s.mean_err,
        });
    }
    HorizonStudy { size: n, samples: samples.len(), mean_true_deg: mean_true_horizon(&samples), rows, formats }
}

/// The chart: bake time against the mean horizon error.
#[must_use]
pub fn chart(study: &HorizonStudy) -> Chart {
    Chart {
        file: "horizon.png".into(),
        title: format!("Horizon maps on rocks {}^2: error vs bake time", study.size),
        x_label: "bake time (ms, one thread)".into(),
        y_label: "mean horizon error vs ray tracing (degrees)".into(),
        log_x: true,
        log_y: false,
        points: study
            .rows
            .iter()
            .map(|r| Point { series: r.method.into(), label: format!("D={} {}", r.directions, r.method), x: r.bake_ms, y: r.mean_err_deg })
            .collect(),
        pareto: true,
        lines: false,
    }
}

/// Writes the section.
pub fn write(md: &mut Markdown, study: &HorizonStudy) {
    md.section("Horizon");
    md.para(&format!(
        "relief-field's `Rocks` (default parameters), {}^2 texels, amplitude {AMPLITUDE} UV, tiled. Ground truth: the displaced \
         mesh of relief-truth (one ring of tiled neighbours) in an obvhs BVH; the true horizon at a random texel and azimuth is \
         found by bisection on shadow rays, and a random light 0–45° above the tangent plane is lit or shadowed by one shadow \
         ray. {} random samples (seeded), the same for every bake; mean true horizon {}°. *Mismatch* is the share of lights whose \
         hard-shadow verdict from the map (relief-horizon's `shadow`, interpolating between stored azimuths) differs from the ray.",
        study.size,
        study.samples,
        sig(study.mean_true_deg, 3)
    ));
    md.image("horizon chart", "horizon.png");
    let rows: Vec<Vec<String>> = study
        .rows
        .iter()
        .map(|r| {
            vec![
                r.directions.to_string(),
                r.method.into(),
                sig(r.bake_ms, 3),
                sig(r.mean_err_deg, 3),
                sig(r.p95_err_deg, 3),
                format!("{:.2}%", 100.0 * r.mismatch),
            ]
        })
        .collect();
    md.table(&["D", "baker", "bake (ms, one thread)", "mean error (deg)", "p95 error (deg)", "shadow mismatch"], &rows);
    md.subsection("GPU storage formats (8 directions, sweep)");
    md.para(
        "The renderer stores sin(alpha) with its sign: `rgba8` and `rgba16` hold `(sin(alpha) + 1) / 2` in UNORM textures (the \
         default is `rgba8`), `float` holds it in `Rgba16Float`; the f32 map (32 bytes a texel for 8 directions) is the reference. \
         Level 0 as the texture holds it (relief-render's `HorizonFormat::quantise`), hard shadows. Mismatch against the float map \
         is over every texel and a grid of 64 azimuths x 16 elevations (1.5° to 46.5° in steps of 3°); against the rays as in the table above.",
    );
    let rows: Vec<Vec<String>> = study
        .formats
        .iter()
        .map(|r| {
            vec![
                r.format.into(),
                r.bytes_per_texel.to_string(),
                sig(r.max_sin_err, 3),
                format!("{:.3}%", 100.0 * r.mismatch_vs_float),
                format!("{:.2}%", 100.0 * r.mismatch_vs_rays),
                sig(r.mean_err_deg, 3),
            ]
        })
        .collect();
    md.table(&["format", "bytes/texel", "max sin error", "mismatch vs float map", "mismatch vs rays", "mean error (deg)"], &rows);
}
