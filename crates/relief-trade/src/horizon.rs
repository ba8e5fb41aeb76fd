//! Horizon: D = 4, 8, 16 with both bakers, against shadow rays traced with obvhs (relief-truth).

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use relief_field::procedural::Rocks;
use relief_field::{Edge, Surface};
use relief_horizon::{Directions, HorizonMap, HorizonOptions, Method, bake, shadow};
use relief_truth::{Scene, height_mesh};

use crate::chart::{Chart, Point};
use crate::report::{Markdown, median_per_call, sig};
use crate::{Config, Rng};

/// Amplitude of the test surface, UV units: tall enough that many texels are shadowed.
pub const AMPLITUDE: f32 = 0.05;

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

/// The true horizon elevation in degrees from `origin` at azimuth `phi` (radians): the lowest
/// elevation whose ray escapes, by bisection on shadow rays.
fn true_alpha(scene: &Scene, origin: Vec3, phi: f32) -> f32 {
    let dir = |e: f32| {
        let (se, ce) = e.to_radians().sin_cos();
        Vec3::new(ce * phi.cos(), ce * phi.sin(), se)
    };
    let (mut lo, mut hi) = (-80.0f32, 89.5f32);
    if scene.occluded(origin, dir(hi), f32::INFINITY) {
        return hi;
    }
    if !scene.occluded(origin, dir(lo), f32::INFINITY) {
        return lo;
    }
    for _ in 0..20 {
        let mid = 0.5 * (lo + hi);
        if scene.occluded(origin, dir(mid), f32::INFINITY) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The map's horizon at azimuth `phi` (radians), interpolated between the stored directions as
/// the shader does.
fn map_alpha(sins: &[f32], phi: f32) -> f32 {
    let d = sins.len();
    if d == 0 {
        return -90.0;
    }
    let s = phi.sin().atan2(phi.cos()) * (d as f32 / std::f32::consts::TAU);
    let f0 = s.floor();
    let k0 = (f0 as i64).rem_euclid(d as i64) as usize;
    let hs = sins[k0] + (sins[(k0 + 1) % d] - sins[k0]) * (s - f0);
    hs.clamp(-1.0, 1.0).asin().to_degrees()
}

struct Sample {
    i: u32,
    j: u32,
    phi: f32,
    light: Vec3,
    alpha: f32,
    ray_lit: bool,
}

/// Bakes and scores every direction count with both bakers.
#[must_use]
pub fn measure(cfg: &Config) -> HorizonStudy {
    let n = cfg.horizon_size;
    let field = Rocks::default().generate(n, n).unwrap_or_else(|_| relief_field::HeightField::flat(1, 1, 0.0).expect("1x1"));
    let surface = Surface::new(field, AMPLITUDE, Edge::Wrap).expect("a positive amplitude is valid");
    let (w, h) = surface.field.size();
    let mut rows = Vec::new();
    let Ok(scene) = Scene::new(height_mesh(&surface, 1)) else {
        return HorizonStudy { size: n, samples: 0, mean_true_deg: 0.0, rows };
    };
    let mut rng = Rng::new(cfg.seed);
    let picks: Vec<(u32, u32, f32, f32)> = (0..cfg.horizon_samples)
        .map(|_| {
            let i = (rng.f32() * w as f32) as u32 % w;
            let j = (rng.f32() * h as f32) as u32 % h;
            (i, j, rng.f32() * std::f32::consts::TAU, rng.f32() * 45.0)
        })
        .collect();
    let texel = 1.0 / w.max(h) as f32;
    let samples: Vec<Sample> = picks
        .par_iter()
        .map(|&(i, j, phi, e)| {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            // Lifted 1e-4 texel off the vertex so a ray does not start inside its own triangles.
            let o = uv.extend(surface.texel_height(i64::from(i), i64::from(j))) + Vec3::Z * (1e-4 * texel);
            let (se, ce) = e.to_radians().sin_cos();
            let light = Vec3::new(ce * phi.cos(), ce * phi.sin(), se);
            Sample { i, j, phi, light, alpha: true_alpha(&scene, o, phi), ray_lit: !scene.occluded(o, light, f32::INFINITY) }
        })
        .collect();
    let ns = samples.len().max(1) as f64;
    let mean_true = samples.iter().map(|s| f64::from(s.alpha)).sum::<f64>() / ns;
    for d in [Directions::Four, Directions::Eight, Directions::Sixteen] {
        for (name, method) in [("sweep", Method::Sweep), ("march", Method::March)] {
            let opts = HorizonOptions::new(d);
            let map: HorizonMap = bake(&surface, &opts, method);
            let secs = median_per_call(cfg.reps, cfg.batch_secs, || {
                std::hint::black_box(bake(&surface, &opts, method));
            });
            let mut errs: Vec<f64> = Vec::with_capacity(samples.len());
            let mut mismatch = 0usize;
            for s in &samples {
                let sins = map.sin_alpha(s.i, s.j);
                errs.push(f64::from((map_alpha(sins, s.phi) - s.alpha).abs()));
                let map_lit = shadow(sins, s.light, 0.0) == 1.0;
                mismatch += usize::from(map_lit != s.ray_lit);
            }
            errs.sort_by(f64::total_cmp);
            rows.push(HorizonRow {
                directions: d.count(),
                method: name,
                bake_ms: secs * 1e3,
                mean_err_deg: errs.iter().sum::<f64>() / ns,
                p95_err_deg: errs.get(errs.len() * 95 / 100).copied().unwrap_or(0.0),
                mismatch: mismatch as f64 / ns,
            });
        }
    }
    HorizonStudy { size: n, samples: samples.len(), mean_true_deg: mean_true, rows }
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
