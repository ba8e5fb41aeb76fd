//! Horizon maps against ray-traced shadows (relief-truth's `horizon`, on obvhs): shared by the
//! validation tests and the benchmark's table.
#![allow(dead_code)]

use relief_field::Surface;
use relief_field::procedural::SplitMix64;
use relief_horizon::{HorizonMap, shadow};
use relief_truth::SphereMapping;
use relief_truth::horizon::{HorizonSample, HorizonScore, HorizonTruth, score};

/// Bisection steps per true horizon: ~4e-5 degrees.
const HALVINGS: u32 = 22;

/// What one validation run measured.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    /// At random (texel, azimuth, elevation in 0..45°) samples.
    pub score: HorizonScore,
    /// At the stored azimuths only (bake error, no interpolation): mean error, degrees.
    pub stored_mean_err: f32,
    /// Largest error at a stored azimuth.
    pub stored_max_err: f32,
}

/// `map` scored at `samples` with its hard-shadow verdict (relief-horizon's `shadow`).
fn scored(map: &HorizonMap, samples: &[HorizonSample]) -> HorizonScore {
    score(samples, |i, j| map.sin_alpha(i, j), |s, light| shadow(s, light, 0.0) == 1.0)
}

/// Flat surface: `map` (baked from `surface`) against the ray-traced mesh of `surface` with one
/// ring of neighbours, at `samples` random samples, plus `stored` random texels at every stored
/// azimuth.
pub fn validate_flat(surface: &Surface, map: &HorizonMap, samples: usize, stored: usize, seed: u64) -> Stats {
    let truth = HorizonTruth::flat(surface, HALVINGS).unwrap();
    let mut rng = SplitMix64::new(seed);
    let score = scored(map, &truth.samples(samples, &mut rng));
    let (w, h) = surface.field.size();
    let d = map.directions();
    let mut errs = Vec::new();
    for _ in 0..stored {
        let (i, j) = ((rng.f32() * w as f32) as u32 % w, (rng.f32() * h as f32) as u32 % h);
        for k in 0..d.count() {
            // Exactly the stored azimuth, from exactly above the vertex: the edge-slip case.
            let (c, s) = d.direction(k);
            let phi = (s as f32).atan2(c as f32);
            errs.push((map.alpha_degrees(i, j, k) - truth.true_horizon_at(i, j, phi)).abs());
        }
    }
    Stats {
        score,
        stored_mean_err: errs.iter().sum::<f32>() / errs.len().max(1) as f32,
        stored_max_err: errs.iter().copied().fold(0.0, f32::max),
    }
}

/// Curved surface: `surface` wrapped around a sphere by [`SphereMapping::UNIT_EQUATOR`] (one UV
/// unit = one unit of length at the equator), ray-traced, against the flat bake `map` used in
/// each vertex's tangent frame. Samples receivers with latitude in `lat.0..lat.1` degrees.
pub fn validate_sphere(surface: &Surface, map: &HorizonMap, lat: (f32, f32), samples: usize, seed: u64) -> Stats {
    let truth = HorizonTruth::sphere(surface, SphereMapping::UNIT_EQUATOR, HALVINGS).unwrap();
    let samples = truth.samples_between_latitudes(lat, samples, &mut SplitMix64::new(seed));
    Stats { score: scored(map, &samples), ..Stats::default() }
}
