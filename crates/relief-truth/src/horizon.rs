//! Horizon maps against ray-traced shadows: the true horizon at a texel by bisection on shadow
//! rays, seeded random (texel, azimuth, light) samples on a flat or sphere-wrapped surface, and
//! the score of a baked map over them.
//!
//! The map is read through its `sin(alpha)` values per texel and a closure giving its lit or
//! shadowed verdict, so this crate does not depend on the baker it measures (relief-horizon),
//! whose tests, benchmark and the trade study all score their maps here.
//!
//! ```
//! use relief_field::procedural::SplitMix64;
//! use relief_field::{Edge, HeightField, Surface};
//! use relief_truth::horizon::{HorizonTruth, interpolated_horizon, score};
//!
//! let field = HeightField::from_fn(8, 8, |i, j| ((i * 3 + j * 5) % 7) as f32 / 6.0).unwrap();
//! let surface = Surface::new(field, 0.05, Edge::Wrap).unwrap();
//! let truth = HorizonTruth::flat(&surface, 20).unwrap();
//! let samples = truth.samples(50, &mut SplitMix64::new(1));
//! // A "map" that claims a flat horizon everywhere, lit whenever the light is above the plane.
//! let flat = [0.0f32; 4];
//! assert_eq!(interpolated_horizon(&flat, 1.0), 0.0);
//! let s = score(&samples, |_, _| &flat[..], |_, light| light.z > 0.0);
//! assert_eq!(s.samples, 50);
//! assert!(s.mean_err > 0.0 && s.mean_true > 0.0);
//! ```

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use relief_field::Surface;
use relief_field::procedural::SplitMix64;

use crate::{Scene, SphereMapping, TorusMapping, TruthError, displaced_sphere, displaced_torus, height_mesh};

/// The lowest elevation the bisection searches, degrees: below it a texel's horizon reads as this.
pub const LOWEST_DEG: f32 = -80.0;
/// The highest elevation the bisection searches, degrees: above it a texel's horizon reads as this.
pub const HIGHEST_DEG: f32 = 89.5;
/// Samples whose light is within this many degrees of the true horizon are *in the band*, where
/// an interpolated map cannot be expected to give the ray's verdict.
pub const BAND_DEG: f32 = 2.0;

/// The true horizon elevation (degrees) seen from `origin` at azimuth `azimuth` (radians) in the
/// tangent frame `frame = (t, b, n)`: the lowest elevation whose ray escapes, by `halvings`
/// bisection steps on [`Scene::occluded`] between [`LOWEST_DEG`] and [`HIGHEST_DEG`] (seen from
/// a height field, rays above an escaping ray escape too). 20 halvings are ~2e-4 degrees.
#[must_use]
pub fn true_horizon(scene: &Scene, origin: Vec3, frame: (Vec3, Vec3, Vec3), azimuth: f32, halvings: u32) -> f32 {
    let dir = |e: f32| {
        let (se, ce) = e.to_radians().sin_cos();
        frame.0 * (ce * azimuth.cos()) + frame.1 * (ce * azimuth.sin()) + frame.2 * se
    };
    let (mut lo, mut hi) = (LOWEST_DEG, HIGHEST_DEG);
    if scene.occluded(origin, dir(hi), f32::INFINITY) {
        return HIGHEST_DEG;
    }
    if !scene.occluded(origin, dir(lo), f32::INFINITY) {
        return LOWEST_DEG;
    }
    for _ in 0..halvings {
        let mid = 0.5 * (lo + hi);
        if scene.occluded(origin, dir(mid), f32::INFINITY) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A map's horizon (degrees) at azimuth `azimuth` (radians) from one texel's `sin(alpha_k)`,
/// `k = 0..D` at azimuths `2 pi k / D`, interpolated linearly in `sin(alpha)` between the two
/// nearest stored azimuths, as the shader does. No directions: -90.
#[must_use]
pub fn interpolated_horizon(sin_alpha: &[f32], azimuth: f32) -> f32 {
    let d = sin_alpha.len();
    if d == 0 {
        return -90.0;
    }
    let s = azimuth.sin().atan2(azimuth.cos()) * (d as f32 / std::f32::consts::TAU);
    let f0 = s.floor();
    let k0 = (f0 as i64).rem_euclid(d as i64) as usize;
    let hs = sin_alpha[k0] + (sin_alpha[(k0 + 1) % d] - sin_alpha[k0]) * (s - f0);
    hs.clamp(-1.0, 1.0).asin().to_degrees()
}

/// One random sample: a receiving texel, an azimuth and a light, with the truth traced there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HorizonSample {
    /// The texel of the map that answers for the receiver.
    pub texel: (u32, u32),
    /// Azimuth in the tangent plane, radians from `+u` toward `+v`.
    pub azimuth: f32,
    /// The light's elevation above the tangent plane, degrees.
    pub elevation: f32,
    /// Towards the light in tangent space (unit length): what the map's verdict is asked about.
    pub light: Vec3,
    /// The true horizon at `azimuth`, degrees ([`true_horizon`]).
    pub true_horizon: f32,
    /// Whether the shadow ray toward the light escapes.
    pub ray_lit: bool,
}

impl HorizonSample {
    /// Whether the light is more than [`BAND_DEG`] from the true horizon.
    #[must_use]
    pub fn outside_band(&self) -> bool {
        (self.elevation - self.true_horizon).abs() > BAND_DEG
    }
}

/// How the surface is laid out in space.
#[derive(Debug, Clone, Copy)]
enum Layout {
    /// As the field lies, in UV units, with one ring of neighbours ([`height_mesh`]).
    Flat,
    /// Wrapped around a sphere ([`displaced_sphere`]).
    Sphere(SphereMapping),
    /// Wrapped around a torus ([`displaced_torus`]).
    Torus(TorusMapping),
}

/// A surface traced as triangles, answering where its true horizons are.
#[derive(Debug)]
pub struct HorizonTruth<'s> {
    surface: &'s Surface,
    scene: Scene,
    layout: Layout,
    halvings: u32,
}

impl<'s> HorizonTruth<'s> {
    /// The flat surface with one ring of neighbours read by its edge rule (what a flat bake
    /// sees), each true horizon found by `halvings` bisection steps.
    ///
    /// # Errors
    /// As [`Scene::new`] (a field is always a valid mesh, so in practice none).
    pub fn flat(surface: &'s Surface, halvings: u32) -> Result<Self, TruthError> {
        Ok(Self { surface, scene: Scene::new(height_mesh(surface, 1))?, layout: Layout::Flat, halvings })
    }

    /// The surface wrapped around a sphere by `mapping`, its horizons measured in each vertex's
    /// tangent frame, against a flat bake of the same surface.
    ///
    /// # Errors
    /// As [`Scene::new`].
    pub fn sphere(surface: &'s Surface, mapping: SphereMapping, halvings: u32) -> Result<Self, TruthError> {
        let scene = Scene::new(displaced_sphere(surface, mapping))?;
        Ok(Self { surface, scene, layout: Layout::Sphere(mapping), halvings })
    }

    /// The surface wrapped around a torus by `mapping`, its horizons measured in each vertex's
    /// tangent frame. [`samples_between_latitudes`](Self::samples_between_latitudes) reads the
    /// rows' "latitude" `180 |v - 1/2|` here as the angle from the inner equator: `0..45` is the
    /// inner (saddle-shaped) half of the tube, `45..90` the outer (convex) half.
    ///
    /// # Errors
    /// As [`Scene::new`].
    pub fn torus(surface: &'s Surface, mapping: TorusMapping, halvings: u32) -> Result<Self, TruthError> {
        let scene = Scene::new(displaced_torus(surface, mapping))?;
        Ok(Self { surface, scene, layout: Layout::Torus(mapping), halvings })
    }

    /// Columns the receivers run over: the field's width, times the repeats around a sphere.
    fn columns(&self) -> u32 {
        let w = self.surface.field.width();
        match self.layout {
            Layout::Flat => w,
            Layout::Sphere(m) => w * m.repeat_u,
            Layout::Torus(m) => w * m.repeat_u,
        }
    }

    /// The ray origin at vertex `(i, j)` and its tangent frame. The origin is lifted 1e-4 texel
    /// along the normal, so a ray does not start inside the triangles around it (an elevation
    /// bias below 0.01 degree at one texel).
    fn receiver(&self, i: u32, j: u32) -> (Vec3, (Vec3, Vec3, Vec3)) {
        let (w, h) = self.surface.field.size();
        let texel = 1.0 / w.max(h) as f32;
        let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
        let height = self.surface.texel_height(i64::from(i), i64::from(j));
        let (p, frame) = match self.layout {
            Layout::Flat => (uv.extend(height), (Vec3::X, Vec3::Y, Vec3::Z)),
            Layout::Sphere(m) => (m.position(uv, height), m.frame(uv)),
            Layout::Torus(m) => (m.position(uv, height), m.frame(uv)),
        };
        (p + frame.2 * (1e-4 * texel), frame)
    }

    /// The true horizon (degrees) from vertex `(i, j)` at azimuth `azimuth` (radians).
    #[must_use]
    pub fn true_horizon_at(&self, i: u32, j: u32, azimuth: f32) -> f32 {
        let (origin, frame) = self.receiver(i, j);
        true_horizon(&self.scene, origin, frame, azimuth, self.halvings)
    }

    /// `count` samples over the whole surface: for each, from `rng` in this order, a column, a
    /// row, an azimuth in `[0, 2 pi)` and a light elevation in `[0, 45)` degrees.
    #[must_use]
    pub fn samples(&self, count: usize, rng: &mut SplitMix64) -> Vec<HorizonSample> {
        self.samples_in_rows(&(0..self.surface.field.height()).collect::<Vec<_>>(), count, rng)
    }

    /// As [`samples`](Self::samples), on the rows whose latitude (`180 ((j + 0.5) / h - 0.5)`
    /// degrees, absolute) lies in `lo..hi`; none (and nothing drawn) when no row does.
    #[must_use]
    pub fn samples_between_latitudes(&self, (lo, hi): (f32, f32), count: usize, rng: &mut SplitMix64) -> Vec<HorizonSample> {
        let h = self.surface.field.height();
        let rows: Vec<u32> = (0..h)
            .filter(|&j| {
                let l = (180.0 * ((j as f32 + 0.5) / h as f32 - 0.5)).abs();
                l >= lo && l < hi
            })
            .collect();
        self.samples_in_rows(&rows, count, rng)
    }

    fn samples_in_rows(&self, rows: &[u32], count: usize, rng: &mut SplitMix64) -> Vec<HorizonSample> {
        if rows.is_empty() {
            return Vec::new();
        }
        let cols = self.columns();
        // Drawn in order first, traced in parallel after: the samples do not depend on threads.
        let picks: Vec<(u32, u32, f32, f32)> = (0..count)
            .map(|_| {
                let i = (rng.f32() * cols as f32) as u32 % cols;
                let j = rows[(rng.f32() * rows.len() as f32) as usize % rows.len()];
                (i, j, rng.f32() * std::f32::consts::TAU, rng.f32() * 45.0)
            })
            .collect();
        let w = self.surface.field.width();
        picks
            .par_iter()
            .map(|&(i, j, azimuth, elevation)| {
                let (origin, frame) = self.receiver(i, j);
                let (se, ce) = elevation.to_radians().sin_cos();
                let light = Vec3::new(ce * azimuth.cos(), ce * azimuth.sin(), se);
                let ray = match self.layout {
                    Layout::Flat => light,
                    Layout::Sphere(_) | Layout::Torus(_) => frame.0 * light.x + frame.1 * light.y + frame.2 * light.z,
                };
                HorizonSample {
                    texel: (i % w, j),
                    azimuth,
                    elevation,
                    light,
                    true_horizon: true_horizon(&self.scene, origin, frame, azimuth, self.halvings),
                    ray_lit: !self.scene.occluded(origin, ray, f32::INFINITY),
                }
            })
            .collect()
    }
}

/// A map's errors over a set of samples.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HorizonScore {
    /// Samples scored.
    pub samples: usize,
    /// Mean |interpolated horizon - true horizon|, degrees.
    pub mean_err: f64,
    /// 95th percentile of that error, degrees.
    pub p95_err: f64,
    /// Share of samples whose lit/shadowed verdict differs from the shadow ray.
    pub mismatch: f64,
    /// The same among the samples outside the band ([`HorizonSample::outside_band`]).
    pub mismatch_outside_band: f64,
    /// Mean true horizon, degrees.
    pub mean_true: f64,
}

/// Scores a map over `samples`: `sin_alpha(i, j)` is its values at a texel, `lit(values, light)`
/// its verdict for a tangent-space light there.
#[must_use]
pub fn score<'m>(
    samples: &[HorizonSample],
    sin_alpha: impl Fn(u32, u32) -> &'m [f32],
    lit: impl Fn(&[f32], Vec3) -> bool,
) -> HorizonScore {
    let n = samples.len().max(1) as f64;
    let mut errs = Vec::with_capacity(samples.len());
    let (mut mismatch, mut outside, mut mismatch_outside) = (0usize, 0usize, 0usize);
    for s in samples {
        let values = sin_alpha(s.texel.0, s.texel.1);
        errs.push(f64::from((interpolated_horizon(values, s.azimuth) - s.true_horizon).abs()));
        let wrong = lit(values, s.light) != s.ray_lit;
        mismatch += usize::from(wrong);
        if s.outside_band() {
            outside += 1;
            mismatch_outside += usize::from(wrong);
        }
    }
    errs.sort_by(f64::total_cmp);
    HorizonScore {
        samples: samples.len(),
        mean_err: errs.iter().sum::<f64>() / n,
        p95_err: errs.get(errs.len() * 95 / 100).copied().unwrap_or(0.0),
        mismatch: mismatch as f64 / n,
        mismatch_outside_band: mismatch_outside as f64 / outside.max(1) as f64,
        mean_true: mean_true_horizon(samples),
    }
}

/// The mean true horizon over `samples`, degrees (0 for none).
#[must_use]
pub fn mean_true_horizon(samples: &[HorizonSample]) -> f64 {
    samples.iter().map(|s| f64::from(s.true_horizon)).sum::<f64>() / samples.len().max(1) as f64
}
