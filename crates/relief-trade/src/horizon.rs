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
}

/// Bakes and scores every direction count with both bakers.
#[must_use]
pub fn measure(cfg: &Config) -> HorizonStudy {
    let n = cfg.horizon_size;
    let field = Rocks::default().generate(n, n).unwrap_or_else(|_| relief_field::HeightField::flat(1, 1, 0.0).expect("1x1"));
    let surface = Surface::new(field, AMPLITUDE, Edge::Wrap).expect("a positive amplitude is valid");
    let mut rows = Vec::new();
    let Ok(truth) = HorizonTruth::flat(&surface, HALVINGS) else {
        return HorizonStudy { size: n, samples: 0, mean_true_deg: 0.0, rows };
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
    HorizonStudy { size: n, samples: samples.len(), mean_true_deg: mean_true_horizon(&samples), rows }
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
}
