//! Normal maps baked from a detailed mesh onto a low-poly one (the "synced" workflow of xNormal,
//! Blender's bake and Substance's baker).
//!
//! For every texel of the low mesh's [`Atlas`] (covered and gutter), a ray along the texel's
//! interpolated low normal, both ways from the texel's surface point and within
//! [`NormalBakeOptions::max_distance`], finds the nearest point of the high mesh (relief-truth's
//! watertight [`Scene`]). The high normal there (the hit triangle's vertex normals interpolated
//! at the hit and normalised) is written in the low texel's tangent frame with the exact inverse
//! of the renderer's transform: mikktspace.h's "sampler" recipe from its header comment, on the
//! interpolated, unnormalised `vN` and `vT` the atlas holds, with the bitangent rebuilt as the
//! shader rebuilds it, `vB = sign * cross(vN, vT)` ([`PixelFrame`]):
//!
//! ```text
//! r0 = cross(vB, vN), r1 = cross(vN, vT), r2 = cross(vT, vB), sign = dot(vT, r0) < 0 ? -1 : 1
//! nt = normalize(sign * (dot(n, r0), dot(n, r1), dot(n, r2)))
//! ```
//!
//! so that `relief.wgsl`'s `normalize(nt.x * vT + nt.y * vB + nt.z * vN)` gives `n` back. Where
//! the frame is degenerate (a zero normal or tangent, a tangent along the normal) the shader
//! uses an orthonormal frame instead, and so does the bake ([`PixelFrame::new`] is the same rule
//! as `relief_render::twin::pixel_frame`; a test holds the two equal).
//!
//! Texels whose rays find nothing within the distance (*misses*) get the low normal itself,
//! `(0, 0, 1)`, and are counted in the report. Texels outside every island and its gutter are
//! `(0, 0, 1)` too. Both meshes are taken in the same object space (no node transforms).
use glam::Vec3;
use rayon::prelude::*;
use relief_normal::NormalMap;
use relief_tangent::{Mesh, SplitMesh};
use relief_truth::{Scene, Triangulation, TruthError};

use crate::atlas::{Atlas, AtlasError, AtlasOptions, AtlasReport, TexelSample};

/// What to bake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalBakeOptions {
    /// The atlas: size of the map and its gutter.
    pub atlas: AtlasOptions,
    /// How far from the low surface, either way along its normal, the high surface is searched
    /// (object units); `None`: [`NormalBakeOptions::DEFAULT_DISTANCE`] of the low mesh's bounding
    /// box diagonal.
    pub max_distance: Option<f32>,
}

impl NormalBakeOptions {
    /// The default search distance, as a fraction of the low mesh's bounding-box diagonal: 5%,
    /// enough for a low-poly cage of a smooth model (a 12 x 6 sphere's faces lie up to 7% of the
    /// radius, 2% of the diagonal, inside the sphere) without reaching across thin parts.
    pub const DEFAULT_DISTANCE: f32 = 0.05;

    /// A `width` x `height` map with the default gutter and distance.
    #[must_use]
    pub const fn new(width: u32, height: u32) -> Self {
        Self { atlas: AtlasOptions::new(width, height), max_distance: None }
    }
}

/// What a bake found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NormalBakeReport {
    /// The low mesh's atlas report (covered and gutter texels, overlapping islands, zero-area
    /// UV triangles).
    pub atlas: AtlasReport,
    /// Texels baked (covered and gutter): one ray pair each.
    pub texels: usize,
    /// Baked texels whose rays met no high surface within the distance (filled with `(0, 0, 1)`).
    pub misses: usize,
    /// Baked texels whose tangent frame was degenerate (the orthonormal fallback frame used).
    pub degenerate_frames: usize,
    /// The search distance used, object units.
    pub max_distance: f32,
}

/// A baked map and its report.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalBake {
    /// The tangent-space normal map, row 0 at `v = 0` (encode it with relief-normal, Y+ or Y-).
    pub map: NormalMap,
    /// What the bake found.
    pub report: NormalBakeReport,
}

/// Why a bake could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NormalBakeError {
    /// The low mesh's atlas could not be built (no UVs, no normals, bad tangents, bad size).
    #[error("the low-poly mesh")]
    Low(#[source] AtlasError),
    /// The high mesh has no normals (or fewer than positions).
    #[error("the high-poly mesh has {positions} positions but {normals} normals: its normals are what is baked")]
    HighNoNormals {
        /// Positions.
        positions: usize,
        /// Normals.
        normals: usize,
    },
    /// The high mesh has no triangles.
    #[error("the high-poly mesh has no triangles")]
    HighEmpty,
    /// The high mesh is invalid (indices, faces, non-finite attributes).
    #[error("the high-poly mesh is invalid")]
    HighMesh(#[source] relief_tangent::TangentError),
    /// The high mesh's ray-query scene could not be built.
    #[error("the high-poly mesh cannot be ray traced")]
    Scene(#[source] TruthError),
    /// The map could not be made (a size relief-normal refuses).
    #[error("the baked map")]
    Map(#[source] relief_normal::NormalError),
    /// The search distance is not a positive finite number.
    #[error("the search distance must be positive and finite, got {0}")]
    BadDistance(f32),
}

/// A pixel's tangent frame as `relief.wgsl`'s `pixel_frame` builds it (the same rule as
/// `relief_render::twin::pixel_frame`, which this crate cannot depend on: both sit in layer 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelFrame {
    /// The recipe's `vT` (the interpolated tangent, or the orthonormal tangent where degenerate).
    pub t: Vec3,
    /// The recipe's `vB = sign * cross(vN, vT)` (or the orthonormal bitangent).
    pub b: Vec3,
    /// The recipe's `vN` (the interpolated normal, or its unit direction).
    pub n: Vec3,
    /// The unit normal (`+Z` for a zero normal).
    pub unit_normal: Vec3,
    /// Whether `t, b, n` are the interpolated vectors (else the orthonormal fallback).
    pub synced: bool,
}

/// A normalisation that cannot overflow, or `fallback` for a zero or non-finite vector.
fn unit(v: Vec3, fallback: Vec3) -> Vec3 {
    let m = v.abs().max_element();
    if !(m > 1e-20 && m <= f32::MAX) {
        return fallback;
    }
    let u = v / m;
    u / u.length()
}

impl PixelFrame {
    /// The frame of interpolated normal `vn`, tangent `vt` and sign `w` (negative: -1, else +1):
    /// the recipe's own vectors where `vt` has a direction across `vn` (sine above 1e-4) and both
    /// are in `(1e-20, 1e9)` in their largest component; else the orthonormal frame around `vn`
    /// (`+Z` if zero) with a tangent made up across it.
    #[must_use]
    pub fn new(vn: Vec3, vt: Vec3, w: f32) -> Self {
        let sign = if w < 0.0 { -1.0 } else { 1.0 };
        let on = unit(vn, Vec3::Z);
        let tp = vt - on * on.dot(vt);
        let (mn, mt) = (vn.abs().max_element(), vt.abs().max_element());
        let in_range = mn > 1e-20 && mn < 1e9 && mt > 1e-20 && mt < 1e9;
        let across = in_range && tp.length() > 1e-4 * vt.length();
        let a = if on.x.abs() > 0.9 { Vec3::Y } else { Vec3::X };
        let made_up = unit(a - on * on.dot(a), Vec3::X);
        let ot = if across { unit(tp, made_up) } else { made_up };
        if across {
            Self { t: vt, b: sign * vn.cross(vt), n: vn, unit_normal: on, synced: true }
        } else {
            Self { t: ot, b: sign * on.cross(ot), n: on, unit_normal: on, synced: false }
        }
    }

    /// The frame of an atlas texel.
    #[must_use]
    pub fn of(sample: &TexelSample) -> Self {
        Self::new(sample.normal, sample.tangent.truncate(), sample.tangent.w)
    }

    /// mikktspace.h's sampler: the object-space unit normal `n` as the tangent-space normal that
    /// the renderer's `normalize(nt.x * vT + nt.y * vB + nt.z * vN)` turns back into `n`;
    /// `(0, 0, 1)` where `n` is (numerically) in no direction of the frame.
    #[must_use]
    pub fn to_tangent(&self, n: Vec3) -> Vec3 {
        let (t, b, vn) = (self.t, self.b, self.n);
        let (r0, r1, r2) = (b.cross(vn), vn.cross(t), t.cross(b));
        let sign = if t.dot(r0) < 0.0 { -1.0 } else { 1.0 };
        unit(sign * Vec3::new(n.dot(r0), n.dot(r1), n.dot(r2)), Vec3::Z)
    }
}

/// The high mesh as the bake queries it: its triangles in a ray-query scene and its normals.
struct High {
    scene: Scene,
    normals: Vec<Vec3>,
}

impl High {
    fn new(high: &Mesh) -> Result<Self, NormalBakeError> {
        let n = high.positions.len();
        if high.normals.len() != n {
            return Err(NormalBakeError::HighNoNormals { positions: n, normals: high.normals.len() });
        }
        high.validate().map_err(NormalBakeError::HighMesh)?;
        let tris = high.triangulated();
        if tris.is_empty() {
            return Err(NormalBakeError::HighEmpty);
        }
        let mesh = Triangulation {
            positions: high.positions.iter().map(|&p| Vec3::from(p)).collect(),
            // The scene wants a UV per vertex; the bake reads none.
            uvs: vec![glam::Vec2::ZERO; n],
            triangles: tris.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        };
        let scene = Scene::new(mesh).map_err(NormalBakeError::Scene)?;
        Ok(Self { scene, normals: high.normals.iter().map(|&v| Vec3::from(v)).collect() })
    }

    /// The high surface nearest to `p` along `±d` within `max` (and the distance): rays start a
    /// hair (`lift`) behind `p` each way, so a surface through `p` itself is found.
    fn nearest(&self, p: Vec3, d: Vec3, max: f32, lift: f32) -> Option<Vec3> {
        let forward = self.scene.first_hit(p - d * lift, d).map(|h| (h.t - lift, h)).filter(|(t, _)| *t <= max);
        let backward = self.scene.first_hit(p + d * lift, -d).map(|h| (h.t - lift, h)).filter(|(t, _)| *t <= max);
        let (_, hit) = match (forward, backward) {
            (Some(f), Some(b)) => {
                if b.0 < f.0 {
                    b
                } else {
                    f
                }
            }
            (Some(h), None) | (None, Some(h)) => h,
            (None, None) => return None,
        };
        let tri = self.scene.mesh().triangles[hit.triangle as usize];
        let [a, b, c] = tri.map(|v| self.scene.mesh().positions[v as usize]);
        let bary = barycentric(a, b, c, hit.position);
        let [na, nb, nc] = tri.map(|v| self.normals[v as usize]);
        Some(unit(na * bary.x + nb * bary.y + nc * bary.z, hit.normal))
    }
}

/// Barycentrics of `p` (on or near the triangle's plane) in triangle `(a, b, c)`, clamped into it.
fn barycentric(a: Vec3, b: Vec3, c: Vec3, p: Vec3) -> Vec3 {
    let (e0, e1, ep) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
    let (d20, d21) = (ep.dot(e0), ep.dot(e1));
    let den = d00 * d11 - d01 * d01;
    if !(den > 0.0) {
        return Vec3::new(1.0, 0.0, 0.0);
    }
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    let q = Vec3::new(1.0 - v - w, v, w).max(Vec3::ZERO);
    q / (q.x + q.y + q.z)
}

/// The low triangle's geometric normal (corners in the triangulated order), for a texel whose
/// interpolated normal is zero.
fn face_normal(low: &SplitMesh, tris: &[u32], t: u32) -> Vec3 {
    let p = |k: usize| Vec3::from(low.mesh.positions[tris[3 * t as usize + k] as usize]);
    unit((p(1) - p(0)).cross(p(2) - p(0)), Vec3::Z)
}

/// Bakes the normals of `high` into the UV layout of `low` (see the module docs).
///
/// # Errors
/// [`NormalBakeError::Low`] when the low mesh has no UVs or normals (or bad tangents, or a bad
/// size); [`NormalBakeError::HighNoNormals`], [`NormalBakeError::HighEmpty`],
/// [`NormalBakeError::HighMesh`] or [`NormalBakeError::Scene`] for the high mesh;
/// [`NormalBakeError::BadDistance`]; [`NormalBakeError::Map`]. Overlapping islands are not an error: the atlas keeps the
/// first triangle of each texel, and the report counts them.
pub fn bake(low: &SplitMesh, high: &Mesh, options: &NormalBakeOptions) -> Result<NormalBake, NormalBakeError> {
    let atlas = Atlas::new(low, &options.atlas).map_err(NormalBakeError::Low)?;
    let high = High::new(high)?;
    let (lo, hi) = low.mesh.positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
        (lo.min(Vec3::from(p)), hi.max(Vec3::from(p)))
    });
    let diagonal = if lo.is_finite() { (hi - lo).length() } else { 0.0 };
    let max_distance = options.max_distance.unwrap_or(NormalBakeOptions::DEFAULT_DISTANCE * diagonal);
    if !(max_distance > 0.0 && max_distance.is_finite()) {
        return Err(NormalBakeError::BadDistance(max_distance));
    }
    // A millionth of the larger mesh's extent: well above relief-truth's own near limit, well
    // below any detail a map of at most 16384 texels resolves.
    let low_extent = if lo.is_finite() { lo.abs().max(hi.abs()).max_element() } else { 0.0 };
    let extent = high.scene.mesh().positions.iter().fold(low_extent, |m, p| m.max(p.abs().max_element()));
    let lift = (extent * 1e-6).max(1e-12);
    let tris = low.mesh.triangulated();
    struct Texel {
        normal: Vec3,
        baked: bool,
        miss: bool,
        degenerate: bool,
    }
    let texels: Vec<Texel> = atlas
        .samples()
        .par_iter()
        .map(|s| {
            let Some(s) = s else { return Texel { normal: Vec3::Z, baked: false, miss: false, degenerate: false } };
            let frame = PixelFrame::of(s);
            let dir = if s.normal.abs().max_element() > 1e-20 { frame.unit_normal } else { face_normal(low, &tris, s.triangle) };
            match high.nearest(s.position, dir, max_distance, lift) {
                Some(n) => Texel { normal: frame.to_tangent(n), baked: true, miss: false, degenerate: !frame.synced },
                None => Texel { normal: Vec3::Z, baked: true, miss: true, degenerate: !frame.synced },
            }
        })
        .collect();
    let report = NormalBakeReport {
        atlas: atlas.report().clone(),
        texels: texels.iter().filter(|t| t.baked).count(),
        misses: texels.iter().filter(|t| t.miss).count(),
        degenerate_frames: texels.iter().filter(|t| t.degenerate).count(),
        max_distance,
    };
    let map = NormalMap::new(atlas.width(), atlas.height(), texels.into_iter().map(|t| t.normal).collect()).map_err(NormalBakeError::Map)?;
    Ok(NormalBake { map, report })
}
