//! Horizon maps against ray-traced shadows (relief-truth, obvhs): shared by the validation tests
//! and the benchmark's table.
#![allow(dead_code)]

use glam::{Vec2, Vec3};
use relief_field::Surface;
use relief_horizon::{HorizonMap, shadow};
use relief_truth::{Scene, SphereMapping, displaced_sphere, height_mesh};

use super::Rng;

/// Lowest and highest elevation the bisection searches, degrees.
const LO: f32 = -80.0;
const HI: f32 = 89.5;

/// The true horizon elevation (degrees) from `origin` in the tangent frame `(t, b, n)` at
/// azimuth `phi`: the lowest elevation whose ray escapes, by bisection on `occluded` (seen from a
/// height field, rays above an escaping ray escape too). 22 halvings: ~4e-5 degrees.
pub fn true_alpha(scene: &Scene, origin: Vec3, frame: (Vec3, Vec3, Vec3), phi: f32) -> f32 {
    let dir = |e: f32| {
        let (se, ce) = e.to_radians().sin_cos();
        frame.0 * (ce * phi.cos()) + frame.1 * (ce * phi.sin()) + frame.2 * se
    };
    let (mut lo, mut hi) = (LO, HI);
    if scene.occluded(origin, dir(hi), f32::INFINITY) {
        return HI;
    }
    if !scene.occluded(origin, dir(lo), f32::INFINITY) {
        return LO;
    }
    for _ in 0..22 {
        let mid = 0.5 * (lo + hi);
        if scene.occluded(origin, dir(mid), f32::INFINITY) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The map's horizon at azimuth `phi` (degrees), interpolated exactly as `shadow` does.
pub fn map_alpha(sins: &[f32], phi: f32) -> f32 {
    let d = sins.len();
    let s = phi.sin().atan2(phi.cos()) * (d as f32 / std::f32::consts::TAU);
    let f0 = s.floor();
    let k0 = (f0 as i64).rem_euclid(d as i64) as usize;
    let hs = sins[k0] + (sins[(k0 + 1) % d] - sins[k0]) * (s - f0);
    hs.clamp(-1.0, 1.0).asin().to_degrees()
}

/// What one validation run measured.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    /// Random (texel, azimuth, elevation) samples.
    pub samples: usize,
    /// Mean and 95th percentile of |alpha_map - alpha_true|, degrees.
    pub mean_err: f32,
    /// 95th percentile.
    pub p95_err: f32,
    /// Share of samples whose lit/shadowed verdict differs from the shadow ray.
    pub mismatch: f32,
    /// The same among samples more than 2° from the true horizon.
    pub mismatch_outside_band: f32,
    /// Mean true horizon, degrees.
    pub mean_alpha: f32,
    /// At the stored azimuths only (bake error, no interpolation): mean and largest error.
    pub stored_mean_err: f32,
    /// Largest error at a stored azimuth.
    pub stored_max_err: f32,
}

fn summarise(mut errs: Vec<f32>, verdicts: &[(bool, bool, bool)], alphas: &[f32], stored: &[f32]) -> Stats {
    errs.sort_by(f32::total_cmp);
    let n = errs.len().max(1);
    let outside: Vec<_> = verdicts.iter().filter(|v| v.2).collect();
    Stats {
        samples: errs.len(),
        mean_err: errs.iter().sum::<f32>() / n as f32,
        p95_err: errs.get((errs.len() * 95) / 100).copied().unwrap_or(0.0),
        mismatch: verdicts.iter().filter(|v| v.0 != v.1).count() as f32 / n as f32,
        mismatch_outside_band: outside.iter().filter(|v| v.0 != v.1).count() as f32
            / outside.len().max(1) as f32,
        mean_alpha: alphas.iter().sum::<f32>() / alphas.len().max(1) as f32,
        stored_mean_err: stored.iter().sum::<f32>() / stored.len().max(1) as f32,
        stored_max_err: stored.iter().copied().fold(0.0, f32::max),
    }
}

/// A ray origin lifted off vertex `p` along `n`: 1e-4 texel, so a ray does not start inside the
/// triangles around it (an elevation bias below 0.01° at one texel).
fn lift(p: Vec3, n: Vec3, texel: f32) -> Vec3 {
    p + n * (1e-4 * texel)
}

/// Flat surface: `map` (baked from `surface`) against the ray-traced mesh of `surface` with one
/// ring of neighbours, at `samples` random (texel, azimuth, elevation in 0..45°) samples, plus
/// `stored` random texels at every stored azimuth.
pub fn validate_flat(surface: &Surface, map: &HorizonMap, samples: usize, stored: usize, seed: u64) -> Stats {
    let scene = Scene::new(height_mesh(surface, 1)).unwrap();
    let (w, h) = surface.field.size();
    let texel = 1.0 / w.max(h) as f32;
    let frame = (Vec3::X, Vec3::Y, Vec3::Z);
    let mut rng = Rng(seed);
    let origin = |i: u32, j: u32| {
        let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
        lift(uv.extend(surface.texel_height(i64::from(i), i64::from(j))), Vec3::Z, texel)
    };
    let (mut errs, mut verdicts, mut alphas) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..samples {
        let (i, j) = ((rng.f32() * w as f32) as u32 % w, (rng.f32() * h as f32) as u32 % h);
        let phi = rng.f32() * std::f32::consts::TAU;
        let e = rng.f32() * 45.0;
        let o = origin(i, j);
        let truth = true_alpha(&scene, o, frame, phi);
        let sins = map.sin_alpha(i, j);
        errs.push((map_alpha(sins, phi) - truth).abs());
        alphas.push(truth);
        let (se, ce) = e.to_radians().sin_cos();
        let l = Vec3::new(ce * phi.cos(), ce * phi.sin(), se);
        let map_lit = shadow(sins, l, 0.0) == 1.0;
        let ray_lit = !scene.occluded(o, l, f32::INFINITY);
        verdicts.push((map_lit, ray_lit, (e - truth).abs() > 2.0));
    }
    let mut stored_errs = Vec::new();
    let d = map.directions();
    for _ in 0..stored {
        let (i, j) = ((rng.f32() * w as f32) as u32 % w, (rng.f32() * h as f32) as u32 % h);
        for k in 0..d.count() {
            // Exactly the stored azimuth, from exactly above the vertex: the edge-slip case.
            let (c, s) = d.direction(k);
            let phi = (s as f32).atan2(c as f32);
            let truth = true_alpha(&scene, origin(i, j), frame, phi);
            stored_errs.push((map.alpha_degrees(i, j, k) - truth).abs());
        }
    }
    summarise(errs, &verdicts, &alphas, &stored_errs)
}

/// Curved surface: `surface` wrapped around a sphere by [`SphereMapping::UNIT_EQUATOR`] (one UV
/// unit = one unit of length at the equator), ray-traced, against the flat bake `map` used in
/// each vertex's tangent frame. Samples receivers with latitude in `lat_lo..lat_hi` degrees.
pub fn validate_sphere(
    surface: &Surface,
    map: &HorizonMap,
    lat: (f32, f32),
    samples: usize,
    seed: u64,
) -> Stats {
    let mapping = SphereMapping::UNIT_EQUATOR;
    let scene = Scene::new(displaced_sphere(surface, mapping)).unwrap();
    let (w, h) = surface.field.size();
    let texel = 1.0 / w.max(h) as f32;
    let mut rng = Rng(seed);
    let (mut errs, mut verdicts, mut alphas) = (Vec::new(), Vec::new(), Vec::new());
    // Rows whose latitude lies in the band.
    let rows: Vec<u32> = (0..h)
        .filter(|&j| {
            let l = (180.0 * ((j as f32 + 0.5) / h as f32 - 0.5)).abs();
            l >= lat.0 && l < lat.1
        })
        .collect();
    if rows.is_empty() {
        return Stats::default();
    }
    for _ in 0..samples {
        let i = (rng.f32() * (w * mapping.repeat_u) as f32) as u32 % (w * mapping.repeat_u);
        let j = rows[(rng.f32() * rows.len() as f32) as usize % rows.len()];
        let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
        let frame = mapping.frame(uv);
        let p = mapping.position(uv, surface.texel_height(i64::from(i), i64::from(j)));
        let o = lift(p, frame.2, texel);
        let phi = rng.f32() * std::f32::consts::TAU;
        let e = rng.f32() * 45.0;
        let truth = true_alpha(&scene, o, frame, phi);
        let sins = map.sin_alpha(i % w, j);
        errs.push((map_alpha(sins, phi) - truth).abs());
        alphas.push(truth);
        let (se, ce) = e.to_radians().sin_cos();
        let tangent_l = Vec3::new(ce * phi.cos(), ce * phi.sin(), se);
        let l = frame.0 * tangent_l.x + frame.1 * tangent_l.y + frame.2 * tangent_l.z;
        let map_lit = shadow(sins, tangent_l, 0.0) == 1.0;
        let ray_lit = !scene.occluded(o, l, f32::INFINITY);
        verdicts.push((map_lit, ray_lit, (e - truth).abs() > 2.0));
    }
    summarise(errs, &verdicts, &alphas, &[])
}
