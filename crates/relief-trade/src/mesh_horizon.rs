//! Horizon maps on a curved mesh: the flat tangent-plane bake (relief-horizon's sweep) beside the
//! mesh-exact bake (relief-bake) on a bumpy sphere, by latitude band, against relief-truth's
//! ray-traced horizons and shadow rays over the analytically displaced sphere.

#[allow(clippy::all)]
#[path = "../../relief-bake/tests/common/mod.rs"]
mod bake_common;

use std::time::Instant;

use relief_bake::WorldScale;
use relief_bake::horizon::{MeshHorizonOptions, bake as bake_on_mesh};
use relief_field::procedural::{Rocks, SplitMix64};
use relief_field::{Edge, Surface};
use relief_horizon::{Directions, HorizonMap, HorizonOptions, bake_sweep, shadow};
use relief_truth::SphereMapping;
use relief_truth::horizon::{HorizonScore, HorizonTruth, score};

use crate::Config;
use crate::report::{Markdown, sig};

/// The sphere's amplitude (UV units; one UV unit is one unit of length at the equator).
pub const AMPLITUDE: f32 = 0.03;
/// Latitude bands, degrees.
pub const BANDS: [(f32, f32); 3] = [(0.0, 45.0), (45.0, 70.0), (70.0, 90.0)];

/// One band of one bake.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshHorizonRow {
    /// Stored azimuths.
    pub directions: u32,
    /// Latitude band, degrees.
    pub band: (f32, f32),
    /// The flat bake's score.
    pub flat: HorizonScore,
    /// The mesh bake's score.
    pub mesh: HorizonScore,
    /// The mesh bake fitted to three horizons per interval (`azimuth_samples = 3`).
    pub fitted: HorizonScore,
}

/// The study.
#[derive(Debug, Clone)]
pub struct MeshHorizonStudy {
    /// Field size (square).
    pub size: u32,
    /// Samples per band.
    pub samples: usize,
    /// Rows.
    pub rows: Vec<MeshHorizonRow>,
    /// Bake times (flat sweep, mesh bake, fitted mesh bake) per direction count, milliseconds,
    /// both threads.
    pub times_ms: Vec<(u32, f64, f64, f64)>,
}

/// Runs it: the trade study's rocks at its horizon size on the unit-equator sphere.
#[must_use]
pub fn measure(cfg: &Config) -> MeshHorizonStudy {
    let n = cfg.horizon_size.max(8);
    let mut out = MeshHorizonStudy { size: n, samples: cfg.horizon_samples, rows: Vec::new(), times_ms: Vec::new() };
    let Ok(field) = Rocks::default().generate(n, n) else { return out };
    let Ok(surface) = Surface::new(field, AMPLITUDE, Edge::Wrap) else { return out };
    let m = SphereMapping::UNIT_EQUATOR;
    let base = bake_common::truth_sphere(n, n, m.radius, m.repeat_u);
    let Ok(truth) = HorizonTruth::sphere(&surface, m, 20) else { return out };
    let directions: &[Directions] = if cfg.quick { &[Directions::Eight] } else { &[Directions::Eight, Directions::Sixteen] };
    for &d in directions {
        let t0 = Instant::now();
        let flat = bake_sweep(&surface, &HorizonOptions::new(d));
        let t1 = Instant::now();
        // The truth displaces by the amplitude in world units: scale 1, as relief-bake's bench.
        let opts = MeshHorizonOptions { directions: d, scale: WorldScale::Fixed(1.0), ..MeshHorizonOptions::default() };
        let Ok(meshed) = bake_on_mesh(&base, &surface, &opts) else { continue };
        let t2 = Instant::now();
        let Ok(fitted) = bake_on_mesh(&base, &surface, &MeshHorizonOptions { azimuth_samples: 3, ..opts }) else { continue };
        let t3 = Instant::now();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        out.times_ms.push((d.count(), ms(t0, t1), ms(t1, t2), ms(t2, t3)));
        for (k, &band) in BANDS.iter().enumerate() {
            let samples = truth.samples_between_latitudes(band, cfg.horizon_samples, &mut SplitMix64::new(cfg.seed ^ k as u64));
            let sc = |map: &HorizonMap| score(&samples, |i, j| map.sin_alpha(i, j), |v, l| shadow(v, l, 0.0) == 1.0);
            out.rows.push(MeshHorizonRow { directions: d.count(), band, flat: sc(&flat), mesh: sc(&meshed.map), fitted: sc(&fitted.map) });
        }
    }
    out
}

/// Writes the subsection (inside the horizon section).
pub fn write(md: &mut Markdown, study: &MeshHorizonStudy) {
    md.subsection("Horizon maps on a curved mesh");
    md.para(&format!(
        "The same rocks, {0}^2, amplitude {AMPLITUDE}, on a sphere (radius 1/π, the field twice around; one UV unit is one \
         unit of length at the equator). *flat*: relief-horizon's sweep, which assumes the texture lies on a plane; *mesh*: \
         relief-bake's bake on the mesh displaced along its normals (a {0}^2-texel base sphere, one vertex per texel). Both \
         scored by relief-truth against the analytically displaced sphere: true horizons by bisection on shadow rays, and \
         the lit/shadowed verdict of one shadow ray; {1} samples per band. *fit 3*: the mesh bake with three horizons \
         traced per interval between stored azimuths and the stored values their least-squares lerp (the shader's \
         interpolation). Mean and p95 error in degrees; *wrong* is the share of wrong verdicts, *wrong >2°* among lights \
         more than 2° from the true horizon.",
        study.size, study.samples
    ));
    let rows: Vec<Vec<String>> = study
        .rows
        .iter()
        .map(|r| {
            vec![
                format!("{:.0}–{:.0}°", r.band.0, r.band.1),
                r.directions.to_string(),
                format!("{} / {}", sig(r.flat.mean_err, 3), sig(r.flat.p95_err, 3)),
                format!("{:.2}% / {:.2}%", 100.0 * r.flat.mismatch, 100.0 * r.flat.mismatch_outside_band),
                format!("{} / {}", sig(r.mesh.mean_err, 3), sig(r.mesh.p95_err, 3)),
                format!("{:.2}% / {:.2}%", 100.0 * r.mesh.mismatch, 100.0 * r.mesh.mismatch_outside_band),
                format!("{} / {:.2}%", sig(r.fitted.mean_err, 3), 100.0 * r.fitted.mismatch_outside_band),
            ]
        })
        .collect();
    md.table(&["latitude", "D", "flat mean / p95 °", "flat wrong / wrong >2°", "mesh mean / p95 °", "mesh wrong / wrong >2°", "fit 3 mean ° / wrong >2°"], &rows);
    let times: Vec<String> = study
        .times_ms
        .iter()
        .map(|(d, f, m, q)| format!("D = {d}: flat sweep {} ms, mesh bake {} ms, fitted {} ms", sig(*f, 3), sig(*m, 3), sig(*q, 3)))
        .collect();
    md.para(&format!("Bake times, one run, all threads: {}.", times.join("; ")));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mesh bake is the better one in every band, by a wide margin away from the poles.
    #[test]
    fn the_mesh_bake_beats_the_flat_bake_on_the_sphere() {
        let cfg = Config { horizon_size: 32, horizon_samples: 300, ..Config::tiny() };
        let s = measure(&cfg);
        assert_eq!(s.rows.len(), BANDS.len());
        for r in &s.rows {
            eprintln!("{:?}: flat {:.2} deg, mesh {:.2} deg", r.band, r.flat.mean_err, r.mesh.mean_err);
            assert!(r.mesh.mean_err < r.flat.mean_err, "{r:?}");
            assert!(r.fitted.mean_err <= r.mesh.mean_err * 1.05, "{r:?}");
        }
        assert!(s.rows[0].mesh.mean_err * 4.0 < s.rows[0].flat.mean_err, "{:?}", s.rows[0]);
    }
}
