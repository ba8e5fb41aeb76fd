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

/// The horizon map of `mesh` at the stored azimuths of `directions`.
///
/// # Errors
/// [`BakeError::Horizon`] only if a value left `[-1, 1]` (it cannot: sines of searched angles).
pub fn bake_horizon(mesh: &DisplacedMesh, directions: Directions) -> Result<HorizonMap, BakeError> {
    let values = per_texel(mesh, directions.count(), |v| v.sin());
    HorizonMap::from_sin_alpha(mesh.width(), mesh.height(), directions, values)
        .map_err(BakeError::Horizon)
}

/// Ambient visibility per atlas texel (row-major, row 0 at `v = 0`, 1 = open sky) from the
/// horizons at `azimuths` evenly spaced azimuths (at least 1; 16 is a good default).
#[must_use]
pub fn bake_ao(mesh: &DisplacedMesh, azimuths: u32) -> Vec<f32> {
    let d = azimuths.max(1) as usize;
    let s = per_texel(mesh, d as u32, |v| v.sin().max(0.0));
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

/// `d` values per texel, `f(horizon)` at azimuths `2 pi k / d`, gutter texels copied from
/// their sources, 0 where there is none.
fn per_texel(mesh: &DisplacedMesh, d: u32, f: impl Fn(f32) -> f32 + Sync) -> Vec<f32> {
    let (w, h) = (mesh.width() as usize, mesh.height() as usize);
    let du = d as usize;
    let azimuth = |k: u32| {
        // The octants exact, as relief-horizon's directions are.
        match Directions::try_from_count(d) {
            Ok(dirs) => {
                let (c, s) = dirs.direction(k);
                (s as f32).atan2(c as f32)
            }
            Err(_) => std::f32::consts::TAU * k as f32 / d as f32,
        }
    };
    let azimuths: Vec<f32> = (0..d).map(azimuth).collect();
    let mut out = vec![0.0f32; w * h * du];
    out.par_chunks_mut(w * du).enumerate().for_each(|(j, row)| {
        for (i, texel) in row.chunks_exact_mut(du).enumerate() {
            if mesh.horizons(j * w + i, &azimuths, texel) {
                for v in texel.iter_mut() {
                    *v = f(*v).clamp(-1.0, 1.0);
                }
            }
        }
    });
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
}

impl Default for MeshHorizonOptions {
    fn default() -> Self {
        Self {
            directions: Directions::Eight,
            scale: WorldScale::PerMesh,
            gutter: AtlasOptions::DEFAULT_GUTTER,
            ao_azimuths: None,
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
/// [`BakeError::Atlas`] for a mesh the atlas refuses, or the errors of [`DisplacedMesh::new`].
pub fn bake(
    mesh: &SplitMesh,
    surface: &Surface,
    options: &MeshHorizonOptions,
) -> Result<MeshHorizon, BakeError> {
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
    let map = bake_horizon(&displaced, options.directions)?;
    let ao = options.ao_azimuths.map(|n| bake_ao(&displaced, n));
    Ok(MeshHorizon {
        map,
        ao,
        atlas: atlas.report().clone(),
        triangles: displaced.triangles(),
        rays: displaced.rays(),
        scale_range: displaced.scale_range(),
    })
}
