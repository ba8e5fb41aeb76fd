//! Mesh-exact horizon maps and ambient occlusion over the displaced mesh.
//!
//! [`bake_horizon`] asks a [`DisplacedMesh`] for the horizon of every covered atlas texel at the
//! map's `D` azimuths (`2 pi k / D` in the texel's tangent frame, relief-horizon's directions) and
//! stores `sin(alpha)` in a [`HorizonMap`] of the atlas's size, so the renderer reads it exactly as
//! it reads a flat bake (same encoding, same packing). Gutter texels take their source texel's
//! values; texels outside every island and gutter get 0 (a flat horizon; nothing samples them).
//!
//! [`bake_ao`] integrates the same horizon queries, at its own number of azimuths, into the
//! cosine-weighted ambient visibility `1 - (1 / 2 pi) ∫ sin²(max(alpha, 0)) dphi`, with
//! `sin(alpha)` linear between the azimuths exactly as [`HorizonMap::ambient_occlusion`] does it,
//! so the two can be compared number for number.
//!
//! [`bake`] does both from a mesh and a surface (atlas, displaced mesh, maps).
use rayon::prelude::*;
use relief_field::Surface;
use relief_horizon::{Directions, HorizonMap};
use relief_tangent::SplitMesh;

use crate::atlas::{Atlas, AtlasOptions, AtlasReport};
use crate::displaced::{BakeError, DisplacedMesh, WorldScale};

/// The horizon map of `mesh` at the stored azimuths of `directions`: the traced horizon at each
/// stored azimuth exactly ([`bake_horizon_fitted`] with one sample per interval).
///
/// # Errors
/// [`BakeError::Horizon`] only if a value left `[-1, 1]` (it cannot: sines of searched angles).
pub fn bake_horizon(mesh: &DisplacedMesh, directions: Directions) -> Result<HorizonMap, BakeError> {
    bake_horizon_fitted(mesh, directions, 1, None)
}

/// The horizon map of `mesh` whose lerp between stored azimuths (the shader's interpolation, see
/// [`relief_horizon::shadow`]) best fits the horizon traced at `samples` evenly spaced azimuths in
/// every interval (the stored azimuth itself among them), in the least-squares sense on
/// `sin(alpha)`. With `samples = 1` (or 0) the stored values are the traced horizons themselves.
/// `max_distance` limits the search as [`DisplacedMesh::horizons_within`] does (`None`: the
/// whole mesh).
///
/// Why: where the mesh's UV layout is stretched (a UV sphere near its poles squeezes `u` by
/// `cos(latitude)`), the field seen in the tangent frame is stretched too, and the horizon as a
/// function of azimuth has narrow notches between the stored azimuths; the exact values at the
/// nodes then lerp a wide ramp through each notch, wrong over the whole interval. The fitted
/// values put the error where the notch is. Cost: `samples` times the horizon queries.
///
/// # Errors
/// [`BakeError::Horizon`] only if a value left `[-1, 1]` (it cannot: fitted values are clamped).
pub fn bake_horizon_fitted(
    mesh: &DisplacedMesh,
    directions: Directions,
    samples: u32,
    max_distance: Option<f32>,
) -> Result<HorizonMap, BakeError> {
    let d = directions.count();
    let s = samples.max(1);
    let fit = LerpFit::new(d as usize, s as usize);
    let values = per_texel(mesh, d, s, max_distance, |dense, out| {
        for v in dense.iter_mut() {
            *v = v.sin();
        }
        fit.solve(dense, out);
        for v in out.iter_mut() {
            *v = v.clamp(-1.0, 1.0);
        }
    });
    HorizonMap::from_sin_alpha(mesh.width(), mesh.height(), directions, values)
        .map_err(BakeError::Horizon)
}

/// Ambient visibility per atlas texel (row-major, row 0 at `v = 0`, 1 = open sky) from the
/// horizons at `azimuths` evenly spaced azimuths (at least 1; 16 is a good default).
#[must_use]
pub fn bake_ao(mesh: &DisplacedMesh, azimuths: u32) -> Vec<f32> {
    bake_ao_within(mesh, azimuths, None)
}

/// [`bake_ao`] from horizons searched within `max_distance` (UV units, see
/// [`DisplacedMesh::horizons_within`]).
#[must_use]
pub fn bake_ao_within(mesh: &DisplacedMesh, azimuths: u32, max_distance: Option<f32>) -> Vec<f32> {
    let d = azimuths.max(1) as usize;
    let s = per_texel(mesh, d as u32, 1, max_distance, |dense, out| {
        for (o, v) in out.iter_mut().zip(dense.iter()) {
            *o = v.sin().clamp(0.0, 1.0);
        }
    });
    s.chunks_exact(d)
        .map(|s| {
            let sum: f32 = (0..d)
                .map(|k| {
                    (s[k] * s[k] + s[k] * s[(k + 1) % d] + s[(k + 1) % d] * s[(k + 1) % d]) / 3.0
                })
                .sum();
            (1.0 - sum / d as f32).clamp(0.0, 1.0)
        })
        .collect()
}

/// The least-squares fit of a periodic piecewise-linear function with `d` nodes to `s` evenly
/// spaced samples per interval (sample `k s + m` at `t = m / s` of interval `k`): the normal
/// equations `a c_k + b (c_(k-1) + c_(k+1)) = r_k` are circulant, so their inverse is one row `g`,
/// computed once.
struct LerpFit {
    d: usize,
    s: usize,
    g: Vec<f64>,
}

impl LerpFit {
    fn new(d: usize, s: usize) -> Self {
        let (mut a, mut b) = (0.0f64, 0.0f64);
        for m in 0..s {
            let t = m as f64 / s as f64;
            a += (1.0 - t) * (1.0 - t) + t * t;
            b += t * (1.0 - t);
        }
        // The circulant matrix, dense (d is at most 16), inverted by Gauss-Jordan; `a > 2 b`, so
        // it is strictly diagonally dominant and needs no pivoting.
        let mut m = vec![0.0f64; d * d];
        for k in 0..d {
            m[k * d + k] += a;
            m[k * d + (k + 1) % d] += b;
            m[k * d + (k + d - 1) % d] += b;
        }
        let mut inv = vec![0.0f64; d * d];
        for k in 0..d {
            inv[k * d + k] = 1.0;
        }
        for p in 0..d {
            let pivot = m[p * d + p];
            for c in 0..d {
                m[p * d + c] /= pivot;
                inv[p * d + c] /= pivot;
            }
            for r in 0..d {
                let f = m[r * d + p];
                if r != p && f != 0.0 {
                    for c in 0..d {
                        m[r * d + c] -= f * m[p * d + c];
                        inv[r * d + c] -= f * inv[p * d + c];
                    }
                }
            }
        }
        Self { d, s, g: inv[..d].to_vec() }
    }

    /// The `d` node values from `d s` samples.
    fn solve(&self, samples: &[f32], out: &mut [f32]) {
        let (d, s) = (self.d, self.s);
        if s == 1 {
            out.copy_from_slice(&samples[..d]);
            return;
        }
        let mut r = [0.0f64; 64];
        for k in 0..d {
            for m in 0..s {
                let t = m as f64 / s as f64;
                let y = f64::from(samples[k * s + m]);
                r[k] += (1.0 - t) * y;
                r[(k + 1) % d] += t * y;
            }
        }
        for (k, o) in out.iter_mut().enumerate() {
            *o = (0..d).map(|j| self.g[(j + d - k) % d] * r[j]).sum::<f64>() as f32;
        }
    }
}

/// `d` values per texel from the horizons at `d s` azimuths (`2 pi i / (d s)`, the stored ones
/// exactly as relief-horizon's directions are), reduced by `reduce(dense, texel)`; gutter texels
/// copied from their sources, 0 where there is none.
fn per_texel(
    mesh: &DisplacedMesh,
    d: u32,
    s: u32,
    max_distance: Option<f32>,
    reduce: impl Fn(&mut [f32], &mut [f32]) + Sync,
) -> Vec<f32> {
    let (w, h) = (mesh.width() as usize, mesh.height() as usize);
    let du = d as usize;
    let dense = du * s as usize;
    let azimuth = |i: usize| {
        // The stored octants exact, as relief-horizon's directions are.
        match Directions::try_from_count(d) {
            Ok(dirs) if i.is_multiple_of(s as usize) => {
                let (c, s) = dirs.direction((i / s as usize) as u32);
                (s as f32).atan2(c as f32)
            }
            _ => std::f32::consts::TAU * i as f32 / dense as f32,
        }
    };
    let azimuths: Vec<f32> = (0..dense).map(azimuth).collect();
    let mut out = vec![0.0f32; w * h * du];
    out.par_chunks_mut(w * du).enumerate().for_each_init(
        || vec![0.0f32; dense],
        |buf, (j, row)| {
            for (i, texel) in row.chunks_exact_mut(du).enumerate() {
                if mesh.horizons_within(j * w + i, &azimuths, max_distance, buf) {
                    reduce(buf, texel);
                }
            }
        },
    );
    for j in 0..h {
        for i in 0..w {
            if let Some(src) = mesh.source(i as u32, j as u32) {
                let (src, dst) = (src as usize, j * w + i);
                if src != dst {
                    out.copy_within(src * du..(src + 1) * du, dst * du);
                }
            }
        }
    }
    out
}

/// What [`bake`] makes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshHorizonOptions {
    /// Stored azimuths.
    pub directions: Directions,
    /// How the amplitude becomes world units.
    pub scale: WorldScale,
    /// The atlas's gutter, texels.
    pub gutter: u32,
    /// Also an AO map from this many azimuths.
    pub ao_azimuths: Option<u32>,
    /// Horizons traced per interval between stored azimuths, fitted by
    /// [`bake_horizon_fitted`]; 1 stores the traced horizons themselves.
    pub azimuth_samples: u32,
    /// Look for occluders only this far away (UV units, horizontal, turned into world units by
    /// the texel's island scale: see [`DisplacedMesh::horizons_within`]); `None` searches the
    /// whole mesh. On a plane spanning the texture this is relief-horizon's `max_distance`.
    pub max_distance: Option<f32>,
}

impl MeshHorizonOptions {
    /// The default of [`azimuth_samples`](Self::azimuth_samples).
    pub const DEFAULT_AZIMUTH_SAMPLES: u32 = 1;
}

impl Default for MeshHorizonOptions {
    fn default() -> Self {
        Self {
            directions: Directions::Eight,
            scale: WorldScale::PerMesh,
            gutter: AtlasOptions::DEFAULT_GUTTER,
            ao_azimuths: None,
            azimuth_samples: Self::DEFAULT_AZIMUTH_SAMPLES,
            max_distance: None,
        }
    }
}

/// A mesh horizon bake's products and figures.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshHorizon {
    /// The horizon map, the field's size.
    pub map: HorizonMap,
    /// The AO map, if asked for.
    pub ao: Option<Vec<f32>>,
    /// What the atlas found (overlaps, zero-area triangles, coverage).
    pub atlas: AtlasReport,
    /// Triangles of the displaced surface.
    pub triangles: usize,
    /// Rays cast.
    pub rays: u64,
    /// The UV-to-world scales used (smallest, largest).
    pub scale_range: (f32, f32),
}

/// Bakes `surface` on `mesh`: the atlas at the field's size, the displaced mesh, the horizon map
/// and (if asked) the AO map.
///
/// # Errors
/// [`BakeError::MaxDistance`] for a `max_distance` that is not finite and above 0,
/// [`BakeError::Atlas`] for a mesh the atlas refuses, or the errors of [`DisplacedMesh::new`].
pub fn bake(
    mesh: &SplitMesh,
    surface: &Surface,
    options: &MeshHorizonOptions,
) -> Result<MeshHorizon, BakeError> {
    if let Some(t) = options.max_distance {
        if !(t.is_finite() && t > 0.0) {
            return Err(BakeError::MaxDistance(t));
        }
    }
    let (w, h) = surface.field.size();
    let atlas = Atlas::new(
        mesh,
        &AtlasOptions {
            width: w,
            height: h,
            gutter: options.gutter,
        },
    )
    .map_err(BakeError::Atlas)?;
    let displaced = DisplacedMesh::new(mesh, surface, &atlas, options.scale)?;
    let map = bake_horizon_fitted(&displaced, options.directions, options.azimuth_samples, options.max_distance)?;
    let ao = options.ao_azimuths.map(|n| bake_ao_within(&displaced, n, options.max_distance));
    Ok(MeshHorizon {
        map,
        ao,
        atlas: atlas.report().clone(),
        triangles: displaced.triangles(),
        rays: displaced.rays(),
        scale_range: displaced.scale_range(),
    })
}

#[cfg(test)]
mod tests {
    use super::LerpFit;

    /// The shader's lerp of node values `c` at azimuth parameter `x` in `[0, d)`.
    fn lerp(c: &[f32], x: f64) -> f64 {
        let d = c.len();
        let (k, t) = (x.floor() as usize % d, x - x.floor());
        f64::from(c[k]) * (1.0 - t) + f64::from(c[(k + 1) % d]) * t
    }

    #[test]
    fn one_sample_per_interval_keeps_the_samples() {
        let fit = LerpFit::new(8, 1);
        let y: Vec<f32> = (0..8).map(|k| (k as f32 * 0.7).sin()).collect();
        let mut c = [0.0f32; 8];
        fit.solve(&y, &mut c);
        assert_eq!(c.to_vec(), y);
    }

    #[test]
    fn a_piecewise_linear_horizon_is_fitted_exactly() {
        for (d, s) in [(4usize, 3usize), (8, 2), (8, 4), (16, 3)] {
            let nodes: Vec<f32> = (0..d).map(|k| 0.3 * ((k * 7 % 5) as f32) - 0.4).collect();
            let y: Vec<f32> = (0..d * s).map(|i| lerp(&nodes, i as f64 / s as f64) as f32).collect();
            let mut c = vec![0.0f32; d];
            LerpFit::new(d, s).solve(&y, &mut c);
            for (a, b) in c.iter().zip(&nodes) {
                assert!((a - b).abs() < 1e-5, "d {d} s {s}: {c:?} vs {nodes:?}");
            }
        }
    }

    #[test]
    fn a_narrow_notch_costs_less_fitted_than_sampled() {
        // High everywhere but a notch 1/10 of an interval wide at a stored azimuth: the pole
        // texels of a UV sphere look like this.
        let (d, s) = (8usize, 4usize);
        let truth = |x: f64| if (x - 2.0).abs() < 0.05 { 0.0 } else { 0.6 };
        let y: Vec<f32> = (0..d * s).map(|i| truth(i as f64 / s as f64) as f32).collect();
        let exact: Vec<f32> = (0..d).map(|k| truth(k as f64) as f32).collect();
        let mut fitted = vec![0.0f32; d];
        LerpFit::new(d, s).solve(&y, &mut fitted);
        let err = |c: &[f32]| {
            let n = 8000;
            (0..n).map(|i| (lerp(c, i as f64 * d as f64 / n as f64) - truth(i as f64 * d as f64 / n as f64)).abs()).sum::<f64>() / n as f64
        };
        let (e_exact, e_fit) = (err(&exact), err(&fitted));
        assert!(e_fit < 0.6 * e_exact, "fitted {e_fit} vs exact nodes {e_exact}");
    }
}
