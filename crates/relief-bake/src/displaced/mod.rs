//! The mesh displaced along its normals, built at texel resolution, and the horizon search on it.
//!
//! # The surface
//!
//! The surface is `P(uv) + normalize(N(uv)) * s * H(uv)`: the mesh's interpolated position and
//! normal, displaced by the surface's height (amplitude x height, in UV units) times the mesh's
//! UV-to-world scale `s` ([`WorldScale`]). It is built as triangles at the atlas's texel
//! resolution, island by island, in each island's own (unwrapped) UV coordinates:
//!
//! 1. Triangles are grouped into UV islands: two triangles are in one island when they share an
//!    edge in UV (the same two UV points), so a seam (same positions, different UVs) separates
//!    islands and so does an overlap or a repeat of the layout.
//! 2. Each island's triangles are rasterised at texel centres with the atlas's own rule (so the
//!    points are the atlas's samples, bit for bit); each covered centre becomes a vertex at
//!    `P + normalize(N) * s * texel_height(i, j)` (relief-field's texel, the edge rule reading
//!    texels of repeated tiles).
//! 3. Every texel next to a covered one (8 neighbours) and covered by none of the island gets a
//!    *border* vertex: the island's point nearest to its centre (clamped into the nearest of the
//!    neighbours' triangles, as the atlas's gutter is), displaced by the bilinear height there.
//!    So the island's surface reaches its boundary, and two islands meeting at a seam meet there
//!    (up to the chord of a texel) instead of leaving a strip open.
//! 4. Each texel cell whose four corners are vertices becomes two triangles split along its
//!    `+u +v` diagonal (relief-truth's split, the chord the horizon sweep takes along it); a cell
//!    with three gives the one triangle they make.
//!
//! Beyond the mesh boundary there is no surface (a texture's wrap mode makes none). Where the
//! layout repeats (UVs outside `[0, 1]`, or overlapping islands), every use is geometry (each
//! island is built in its own coordinates), and a texel's horizon is the one seen from its
//! *first use* (the atlas's sample: the first triangle in triangle order that covers it).
//!
//! # The search
//!
//! The horizon at a receiver `o` and azimuth `phi` in its frame `(t, b, n)` (the shader's: `n`
//! the normalised interpolated normal, `t` the tangent made perpendicular to it, `b = sign *
//! cross(n, t)`) is the lowest elevation whose ray escapes. It is found by *climbing* instead of a
//! bisection: a ray at elevation `e` that hits a triangle proves that the horizon is at least as
//! high as the ridge it ran into. The ridge's top is found without rays: the plane of the azimuth
//! (through `o`, spanned by the azimuth's direction and `n`) cuts the surface in a polyline, which
//! is followed from the hit triangle across its neighbours while its elevation seen from `o` keeps
//! rising (the elevation along each straight piece is monotone, so the top is a vertex of the
//! polyline). The next ray is cast just above that top; the first ray that escapes ends the climb.
//! Each ray is an any-hit query on relief-truth's watertight `Scene` (any blocking triangle
//! leads to its ridge); a climb takes one ray per
//! ridge it meets plus the escaping one (about 2 to 3) where a bisection takes 20 or more, and the
//! answer is exact for the triangles (to a step of 2e-6 radians above each ridge). A climb that
//! needs more than 64 rays finishes by bisection. Before climbing, a ray straight up (along the
//! normal, once per texel, then at the ceiling of each azimuth where that one is blocked) finds
//! a blocked sky, as across a torus's hole: the horizon is then at the search's ceiling, which is
//! what relief-truth's bisection reports there (visibility is not monotone in elevation; a map of
//! one elevation per azimuth cannot be exact for both the near surface and the far blocker).
//! Elevations are limited to relief-truth's search range, `LOWEST_DEG..HIGHEST_DEG`.
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

mod climb;

use glam::{Vec2, Vec3};
use relief_field::Surface;
use relief_tangent::SplitMesh;
use relief_truth::{Scene, Triangulation, TruthError};

use crate::atlas::{Atlas, Corners, nearest_in_triangle, raster};

/// How the amplitude (UV units) becomes world units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum WorldScale {
    /// One scale for the whole mesh: `sqrt(world area / UV area)` summed over its triangles of
    /// non-zero UV area. A plane spanning the texture gets 1, so its bake is the flat one.
    #[default]
    PerMesh,
    /// The same ratio measured on each UV island separately.
    PerIsland,
    /// A given number of world units per UV unit (above 0, finite).
    Fixed(f32),
}

/// Why a mesh bake failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BakeError {
    /// The atlas's size differs from the height field's.
    #[error(
        "the atlas is {atlas:?} texels but the height field is {field:?}: a mesh bake needs the field's size"
    )]
    SizeMismatch {
        /// Atlas width and height.
        atlas: (u32, u32),
        /// Field width and height.
        field: (u32, u32),
    },
    /// A fixed world scale that is not finite or not above 0.
    #[error("world scale {0} is not a finite number above 0")]
    BadScale(f32),
    /// A search distance that is not finite or not above 0.
    #[error("max distance {0} is not a finite number above 0")]
    MaxDistance(f32),
    /// The displaced surface could not be traced.
    #[error("the displaced mesh cannot be traced")]
    Trace(#[source] TruthError),
    /// The baked values are not a valid horizon map.
    #[error("the baked values are not a horizon map")]
    Horizon(#[source] relief_horizon::HorizonError),
    /// The atlas refused the mesh.
    #[error("the mesh has no usable atlas")]
    Atlas(#[source] crate::atlas::AtlasError),
    /// The mesh and the atlas disagree (the atlas was built from another mesh).
    #[error("the atlas names triangle {0}, which the mesh does not have")]
    AtlasMismatch(u32),
}

/// The displaced mesh of a [`SplitMesh`] and a [`Surface`] at the atlas's texel resolution, ready
/// for horizon queries from the atlas's texels (see the module docs).
pub struct DisplacedMesh {
    scene: Scene,
    /// Per atlas texel (covered ones only): the ray origin, the frame `(t, b, n)`, the displaced
    /// vertex and the UV-to-world scale of its island.
    receivers: Vec<Option<Receiver>>,
    /// Per atlas texel: the covered texel whose values it takes (itself, or a gutter's source).
    source: Vec<Option<u32>>,
    width: u32,
    height: u32,
    scale_range: (f32, f32),
    rays: AtomicU64,
    /// Per displaced triangle and edge `k` (corners `k`, `k + 1`): the triangle across it, NONE
    /// at a boundary or where more than two triangles share the edge.
    neighbours: Vec<[u32; 3]>,
    /// The triangles around each displaced vertex `v`: `fan[fan_start[v]..fan_start[v + 1]]`.
    fan_start: Vec<u32>,
    fan: Vec<u32>,
    times: (std::time::Duration, std::time::Duration),
}

impl std::fmt::Debug for DisplacedMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DisplacedMesh")
            .field("triangles", &self.triangles())
            .field("scale", &self.scale_range)
            .finish()
    }
}

/// A covered texel's ray origin, frame `(t, b, n)`, displaced vertex and UV-to-world scale.
type Receiver = (Vec3, [Vec3; 3], u32, f32);

const NONE: u32 = u32::MAX;

/// The most triangles one walk along a cut crosses.
const MAX_WALK: usize = 1 << 14;

/// Union-find root with path halving.
fn root(parent: &mut [u32], mut k: u32) -> u32 {
    while parent[k as usize] != k {
        parent[k as usize] = parent[parent[k as usize] as usize];
        k = parent[k as usize];
    }
    k
}

/// The island of every triangle (dense ids in order of first appearance; zero-area triangles
/// get their own).
fn islands(corners: &Corners<'_>) -> (Vec<u32>, u32) {
    let n = corners.count();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    let mut edges: HashMap<([u32; 2], [u32; 2]), u32> = HashMap::with_capacity(n * 2);
    for t in 0..n {
        let uv = corners.uvs(t).map(|p| [p.x.to_bits(), p.y.to_bits()]);
        for k in 0..3 {
            let (a, b) = (uv[k], uv[(k + 1) % 3]);
            let key = if a <= b { (a, b) } else { (b, a) };
            match edges.entry(key) {
                std::collections::hash_map::Entry::Occupied(e) => {
                    let (x, y) = (root(&mut parent, *e.get()), root(&mut parent, t as u32));
                    if x != y {
                        parent[x.max(y) as usize] = x.min(y);
                    }
                }
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(t as u32);
                }
            }
        }
    }
    let mut id = vec![NONE; n];
    let mut island = vec![0u32; n];
    let mut count = 0;
    for (t, slot) in island.iter_mut().enumerate() {
        let r = root(&mut parent, t as u32) as usize;
        if id[r] == NONE {
            id[r] = count;
            count += 1;
        }
        *slot = id[r];
    }
    (island, count)
}

/// `sqrt(world area / UV area)` per island (and for the whole mesh, last).
fn area_scales(corners: &Corners<'_>, mesh: &SplitMesh, island: &[u32], count: u32) -> Vec<f32> {
    let mut sums = vec![(0.0f64, 0.0f64); count as usize + 1];
    for (t, &isl) in island.iter().enumerate().take(corners.count()) {
        let [a, b, c] = corners
            .vertices(t)
            .map(|v| Vec3::from(mesh.mesh.positions[v as usize]).as_dvec3());
        let [p, q, r] = corners.uvs(t).map(|v| v.as_dvec2());
        let uv_area = ((q - p).perp_dot(r - p) * 0.5).abs();
        if uv_area > 0.0 {
            let world = (b - a).cross(c - a).length() * 0.5;
            for k in [isl as usize, count as usize] {
                sums[k].0 += world;
                sums[k].1 += uv_area;
            }
        }
    }
    sums.iter()
        .map(|&(w, u)| {
            if u > 0.0 && w > 0.0 {
                (w / u).sqrt() as f32
            } else {
                1.0
            }
        })
        .collect()
}

/// One island's texel grid: its box in unwrapped texel coordinates and a vertex index per cell.
struct Grid {
    i0: i64,
    j0: i64,
    cols: usize,
    rows: usize,
    /// Vertex index of each texel (NONE where there is none), row-major.
    vertex: Vec<u32>,
    /// The triangle that covers each texel (NONE where none does).
    owner: Vec<u32>,
}

impl Grid {
    fn at(&self, i: i64, j: i64) -> Option<usize> {
        let (x, y) = (i - self.i0, j - self.j0);
        (x >= 0 && y >= 0 && (x as usize) < self.cols && (y as usize) < self.rows)
            .then(|| y as usize * self.cols + x as usize)
    }
}

/// Step 3 of the module docs: a vertex for every texel next to a covered one of its island and
/// covered by none. Its point is the island's point nearest to the texel centre (over every
/// triangle of the island whose box reaches the texel); its height is the texel's own where the
/// centre lies on the island (a centre on a boundary edge the tie rule gave to no triangle), else
/// the nearest covered neighbour's (the island's own texels, never a texel across the texture).
/// Border points that land on one point of the mesh (a pole, where a whole row of UVs meets, or
/// an island's corner) become one vertex displaced by the mean height of their neighbours, so the
/// surface stays single-valued there.
fn border(
    grids: &mut [Grid],
    corners: &Corners<'_>,
    island: &[u32],
    scale_of: &dyn Fn(u32) -> f32,
    surface: &Surface,
    (w, h): (u32, u32),
    out: &mut Triangulation,
) {
    let (wf, hf) = (f64::from(w), f64::from(h));
    // Candidate triangles per border texel: (grid, texel, triangle), in triangle order.
    let is_border: Vec<Vec<bool>> = grids
        .iter()
        .map(|g| {
            (0..g.cols * g.rows)
                .map(|k| {
                    let (i, j) = (g.i0 + (k % g.cols) as i64, g.j0 + (k / g.cols) as i64);
                    g.owner[k] == NONE
                        && NEIGHBOURS.iter().any(|&(di, dj)| {
                            g.at(i + di, j + dj).is_some_and(|n| g.owner[n] != NONE)
                        })
                })
                .collect()
        })
        .collect();
    let mut candidates: Vec<(u32, u32, u32)> = Vec::new();
    for (t, &isl) in island.iter().enumerate().take(corners.count()) {
        let uv = corners.uvs(t);
        let [p, q, r] = uv.map(|c| c.as_dvec2());
        if (q - p).perp_dot(r - p) == 0.0 {
            continue;
        }
        let g = &grids[isl as usize];
        let (x0, x1) = (
            p.x.min(q.x).min(r.x) * wf - 0.5,
            p.x.max(q.x).max(r.x) * wf - 0.5,
        );
        let (y0, y1) = (
            p.y.min(q.y).min(r.y) * hf - 0.5,
            p.y.max(q.y).max(r.y) * hf - 0.5,
        );
        for j in y0.floor() as i64 - 1..=y1.ceil() as i64 + 1 {
            for i in x0.floor() as i64 - 1..=x1.ceil() as i64 + 1 {
                if let Some(k) = g.at(i, j).filter(|&k| is_border[isl as usize][k]) {
                    candidates.push((isl, k as u32, t as u32));
                }
            }
        }
    }
    candidates.sort_unstable();
    // Border points that share a mesh point: (island, position bits) -> (vertex, sources).
    let mut shared: HashMap<(u32, [u32; 3]), Shared> = HashMap::new();
    let mut start = 0;
    while start < candidates.len() {
        let (isl, k) = (candidates[start].0, candidates[start].1);
        let mut end = start;
        let g = &grids[isl as usize];
        let (i, j) = (
            g.i0 + (k as usize % g.cols) as i64,
            g.j0 + (k as usize / g.cols) as i64,
        );
        let centre = Vec2::new(
            ((i as f64 + 0.5) / wf) as f32,
            ((j as f64 + 0.5) / hf) as f32,
        );
        let mut best: Option<(f32, u32, Vec3)> = None;
        while end < candidates.len() && candidates[end].0 == isl && candidates[end].1 == k {
            let t = candidates[end].2;
            let uv = corners.uvs(t as usize);
            let bary = nearest_in_triangle(uv, centre);
            let p = uv[0] * bary.x + uv[1] * bary.y + uv[2] * bary.z;
            let d = ((p - centre) * Vec2::new(w as f32, h as f32)).length_squared();
            if best.is_none_or(|b| d < b.0) {
                best = Some((d, t, bary));
            }
            end += 1;
        }
        start = end;
        let Some((d, t, bary)) = best else { continue };
        let s = scale_of(isl);
        let smp = corners.sample(t as usize, bary);
        let vertex = out.positions.len() as u32;
        if d < 1e-10 {
            // The centre is on the island: a true surface point with its own height.
            out.positions.push(
                smp.position + smp.normal.normalize_or_zero() * (s * surface.texel_height(i, j)),
            );
            out.uvs.push(smp.uv);
            grids[isl as usize].vertex[k as usize] = vertex;
            continue;
        }
        let src = NEIGHBOURS
            .iter()
            .map(|&(di, dj)| (i + di, j + dj))
            .find(|&(a, b)| g.at(a, b).is_some_and(|n| g.owner[n] != NONE))
            .expect("a border texel has a covered neighbour");
        let key = (isl, smp.position.to_array().map(f32::to_bits));
        let entry = shared.entry(key).or_insert_with(|| {
            // Placed once the heights of all who share it are known.
            out.positions.push(smp.position);
            out.uvs.push(smp.uv);
            (vertex, smp.normal.normalize_or_zero(), s, Vec::new())
        });
        entry.3.push(src);
        grids[isl as usize].vertex[k as usize] = entry.0;
    }
    for (vertex, n, s, mut sources) in shared.into_values() {
        sources.sort_unstable();
        sources.dedup();
        let mean = sources
            .iter()
            .map(|&(i, j)| f64::from(surface.texel_height(i, j)))
            .sum::<f64>()
            / sources.len() as f64;
        out.positions[vertex as usize] += n * (s * mean as f32);
    }
}

/// The triangle across each edge of each triangle (see [`DisplacedMesh`]'s field).
fn neighbours(triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    use rayon::prelude::*;
    let mut half: Vec<(u64, u32)> = triangles
        .iter()
        .enumerate()
        .flat_map(|(t, v)| {
            (0..3).map(move |k| {
                let (a, b) = (v[k], v[(k + 1) % 3]);
                ((u64::from(a.min(b)) << 32) | u64::from(a.max(b)), (3 * t + k) as u32)
            })
        })
        .collect();
    half.par_sort_unstable();
    let mut out = vec![[NONE; 3]; triangles.len()];
    let mut start = 0;
    while start < half.len() {
        let mut end = start + 1;
        while end < half.len() && half[end].0 == half[start].0 {
            end += 1;
        }
        if end - start == 2 {
            let (x, y) = (half[start].1 as usize, half[start + 1].1 as usize);
            if x / 3 != y / 3 {
                out[x / 3][x % 3] = (y / 3) as u32;
                out[y / 3][y % 3] = (x / 3) as u32;
            }
        }
        start = end;
    }
    out
}

/// The triangles around every vertex, as offsets and a list.
fn fans(triangles: &[[u32; 3]], vertices: usize) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; vertices + 1];
    for t in triangles {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for k in 0..vertices {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut fan = vec![0u32; start[vertices] as usize];
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            fan[fill[v as usize] as usize] = t as u32;
            fill[v as usize] += 1;
        }
    }
    (start, fan)
}

/// Border points on one mesh point: the vertex, its unit normal, the island's scale and the
/// covered texels whose heights it averages.
type Shared = (u32, Vec3, f32, Vec<(i64, i64)>);

/// The 8 neighbours of a texel, the 4 edge neighbours first.
const NEIGHBOURS: [(i64, i64); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
    (-1, -1),
];

impl DisplacedMesh {
    /// Builds the displaced surface of `mesh` (the mesh `atlas` was built from) with `surface`'s
    /// heights, and the receivers at `atlas`'s texels.
    ///
    /// # Errors
    /// [`BakeError::SizeMismatch`] when the atlas and the field differ in size,
    /// [`BakeError::BadScale`], [`BakeError::AtlasMismatch`] or [`BakeError::Trace`].
    pub fn new(
        mesh: &SplitMesh,
        surface: &Surface,
        atlas: &Atlas,
        scale: WorldScale,
    ) -> Result<Self, BakeError> {
        let started = std::time::Instant::now();
        let (w, h) = (atlas.width(), atlas.height());
        if surface.field.size() != (w, h) {
            return Err(BakeError::SizeMismatch {
                atlas: (w, h),
                field: surface.field.size(),
            });
        }
        if let WorldScale::Fixed(s) = scale
            && (!s.is_finite() || s <= 0.0)
        {
            return Err(BakeError::BadScale(s));
        }
        let corners = Corners::new(mesh);
        if let Some(s) = atlas
            .samples()
            .iter()
            .flatten()
            .find(|s| s.triangle as usize >= corners.count())
        {
            return Err(BakeError::AtlasMismatch(s.triangle));
        }
        let (island, count) = islands(&corners);
        let scales = area_scales(&corners, mesh, &island, count);
        let scale_of = |isl: u32| match scale {
            WorldScale::PerMesh => scales[count as usize],
            WorldScale::PerIsland => scales[isl as usize],
            WorldScale::Fixed(s) => s,
        };
        let scale_range = (0..count)
            .map(scale_of)
            .fold((f32::INFINITY, 0.0f32), |(lo, hi), s| {
                (lo.min(s), hi.max(s))
            });

        // Island boxes, in unwrapped texel coordinates, one texel of margin for the border.
        let (wf, hf) = (f64::from(w), f64::from(h));
        let mut boxes = vec![(i64::MAX, i64::MAX, i64::MIN, i64::MIN); count as usize];
        for t in 0..corners.count() {
            let b = &mut boxes[island[t] as usize];
            for p in corners.uvs(t) {
                let (x, y) = (f64::from(p.x) * wf - 0.5, f64::from(p.y) * hf - 0.5);
                *b = (
                    b.0.min(x.floor() as i64 - 1),
                    b.1.min(y.floor() as i64 - 1),
                    b.2.max(x.ceil() as i64 + 1),
                    b.3.max(y.ceil() as i64 + 1),
                );
            }
        }
        let mut grids: Vec<Grid> = boxes
            .iter()
            .map(|&(i0, j0, i1, j1)| {
                let (cols, rows) = (
                    ((i1 - i0 + 1).max(0)) as usize,
                    ((j1 - j0 + 1).max(0)) as usize,
                );
                Grid {
                    i0,
                    j0,
                    cols,
                    rows,
                    vertex: vec![NONE; cols * rows],
                    owner: vec![NONE; cols * rows],
                }
            })
            .collect();

        let mut mesh_out = Triangulation::default();
        let displace =
            |p: Vec3, n: Vec3, s: f32, height: f32| p + n.normalize_or_zero() * (s * height);
        // 2. Covered texels, first triangle wins within an island.
        for t in 0..corners.count() {
            let g = &mut grids[island[t] as usize];
            let s = scale_of(island[t]);
            raster(corners.uvs(t), w, h, |i, j, bary| {
                let Some(k) = g.at(i, j) else { return };
                if g.owner[k] != NONE {
                    return;
                }
                g.owner[k] = t as u32;
                g.vertex[k] = mesh_out.positions.len() as u32;
                let smp = corners.sample(t, bary);
                mesh_out.positions.push(displace(
                    smp.position,
                    smp.normal,
                    s,
                    surface.texel_height(i, j),
                ));
                mesh_out.uvs.push(smp.uv);
            });
        }
        // 3. Border vertices around each island.
        border(
            &mut grids,
            &corners,
            &island,
            &scale_of,
            surface,
            (w, h),
            &mut mesh_out,
        );
        // 4. Cells.
        for g in &grids {
            for y in 0..g.rows.saturating_sub(1) {
                for x in 0..g.cols.saturating_sub(1) {
                    let k = y * g.cols + x;
                    let [v00, v10, v01, v11] = [
                        g.vertex[k],
                        g.vertex[k + 1],
                        g.vertex[k + g.cols],
                        g.vertex[k + g.cols + 1],
                    ];
                    match [v00, v10, v01, v11].iter().filter(|&&v| v == NONE).count() {
                        0 => {
                            mesh_out.triangles.push([v00, v10, v11]);
                            mesh_out.triangles.push([v00, v11, v01]);
                        }
                        1 => {
                            let tri = if v00 == NONE {
                                [v10, v11, v01]
                            } else if v10 == NONE {
                                [v00, v11, v01]
                            } else if v01 == NONE {
                                [v00, v10, v11]
                            } else {
                                [v00, v10, v01]
                            };
                            mesh_out.triangles.push(tri);
                        }
                        _ => {}
                    }
                }
            }
        }

        // Receivers: each covered atlas texel at its first use's vertex, lifted 1e-4 texel.
        let mut receivers = vec![None; w as usize * h as usize];
        let mut source = vec![None; w as usize * h as usize];
        for (k, smp) in atlas.samples().iter().enumerate() {
            let Some(smp) = smp else { continue };
            source[k] = Some(smp.source);
            if smp.gutter {
                continue;
            }
            let t = smp.triangle as usize;
            let g = &grids[island[t] as usize];
            let [i, j] = atlas.unwrapped[k];
            let Some(v) = g.at(i, j).map(|c| g.vertex[c]).filter(|&v| v != NONE) else {
                continue;
            };
            let n = smp.normal.normalize_or_zero();
            if n == Vec3::ZERO {
                continue;
            }
            let tan = smp.tangent.truncate();
            let mut t_axis = (tan - n * n.dot(tan)).normalize_or_zero();
            if t_axis == Vec3::ZERO {
                t_axis = Vec3::from_slice(&relief_tangent::fallback_tangent(n.to_array())[..3]);
            }
            let b_axis = n.cross(t_axis) * smp.tangent.w;
            let scale = scale_of(island[t]);
            let texel = scale / w.max(h) as f32;
            let origin = mesh_out.positions[v as usize] + n * (1e-4 * texel);
            receivers[k] = Some((origin, [t_axis, b_axis, n], v, scale));
        }
        let neighbours = neighbours(&mesh_out.triangles);
        let (fan_start, fan) = fans(&mesh_out.triangles, mesh_out.positions.len());
        let surface_time = started.elapsed();
        let scene = Scene::new(mesh_out).map_err(BakeError::Trace)?;
        let bvh_time = started.elapsed() - surface_time;
        Ok(Self {
            scene,
            receivers,
            source,
            width: w,
            height: h,
            scale_range,
            rays: AtomicU64::new(0),
            neighbours,
            fan_start,
            fan,
            times: (surface_time, bvh_time),
        })
    }

    /// Triangles of the displaced surface.
    #[must_use]
    pub fn triangles(&self) -> usize {
        self.scene.mesh().triangles.len()
    }

    /// The smallest and largest UV-to-world scale used (over the islands).
    #[must_use]
    pub fn scale_range(&self) -> (f32, f32) {
        self.scale_range
    }

    /// How long [`DisplacedMesh::new`] took to build the displaced triangles and then their BVH.
    #[must_use]
    pub fn build_times(&self) -> (std::time::Duration, std::time::Duration) {
        self.times
    }

    /// Rays cast so far by the searches.
    #[must_use]
    pub fn rays(&self) -> u64 {
        self.rays.load(Ordering::Relaxed)
    }

    /// Atlas columns.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Atlas rows.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The covered texel whose values texel `(i, j)` takes: itself, a gutter texel's source, or
    /// `None` outside every island and gutter.
    #[must_use]
    pub fn source(&self, i: u32, j: u32) -> Option<u32> {
        self.source[j as usize * self.width as usize + i as usize]
    }

    /// The horizon elevation, radians, from covered texel `k` (`j * width + i`) at azimuth
    /// `azimuth` (radians from its `t` toward its `b`); `None` for a texel that is not a receiver.
    #[must_use]
    pub fn horizon(&self, k: usize, azimuth: f32) -> Option<f32> {
        let (o, [t, b, n], v, _) = self.receivers.get(k).copied().flatten()?;
        let (sa, ca) = azimuth.sin_cos();
        Some(self.climb(o, t * ca + b * sa, n, v, true, f32::INFINITY))
    }

    /// The horizons of covered texel `k` at every azimuth of `azimuths` into `out` (radians),
    /// as [`horizon`](Self::horizon) gives them but with one ray along the normal for the texel
    /// first: only where that one is blocked are the azimuths' own rays at the search's ceiling
    /// cast (so a blocker that leaves the normal free but reaches within half a degree of it is
    /// not seen; it saves nearly a ray per horizon). False (and `out` untouched) for a texel that
    /// is not a receiver.
    pub fn horizons(&self, k: usize, azimuths: &[f32], out: &mut [f32]) -> bool {
        self.horizons_within(k, azimuths, None, out)
    }

    /// [`horizons`](Self::horizons) over the surface within `max_distance` of the texel (UV
    /// units, as relief-horizon's `HorizonOptions::max_distance`; `None` for the whole mesh):
    /// distances are horizontal, along the azimuth in the texel's tangent plane, and turned into
    /// world units by the texel's island scale, so on a plane spanning the texture this is the
    /// flat bake's limit. What lies straight above the texel is at no distance (the ray along the
    /// normal is unlimited).
    pub fn horizons_within(&self, k: usize, azimuths: &[f32], max_distance: Option<f32>, out: &mut [f32]) -> bool {
        let Some((o, [t, b, n], v, scale)) = self.receivers.get(k).copied().flatten() else { return false };
        let reach = max_distance.map_or(f32::INFINITY, |d| d * scale);
        self.rays.fetch_add(1, Ordering::Relaxed);
        let overhead = self.scene.occluded(o, n, f32::INFINITY);
        for (slot, &azimuth) in out.iter_mut().zip(azimuths) {
            let (sa, ca) = azimuth.sin_cos();
            *slot = self.climb(o, t * ca + b * sa, n, v, overhead, reach);
        }
        true
    }
}

