//! The texel atlas of a mesh's UV layout.
//!
//! [`Atlas::new`] rasterises every triangle of `mesh.mesh.triangulated()` (quads split the way
//! MikkTSpace and the renderer split them) in UV space at texel centres, and stores for each
//! covered texel a [`TexelSample`]: the triangle, the barycentrics of the texel centre and the
//! attributes interpolated with them exactly as a rasteriser interpolates vertex outputs:
//! position, the vertex normal *unnormalised*, the tangent's xyz unnormalised and its sign (the
//! MikkTSpace pixel-shader recipe rebuilds the bitangent from these per pixel).
//!
//! # Coverage rule
//!
//! A texel centre belongs to a triangle when it is inside it, or on one of its edges and the tie
//! rule gives it that edge. The edge functions are evaluated in texel coordinates (`u * width`,
//! `v * height`, in f64) with the edge's endpoints taken in a canonical order (the smaller UV
//! first), so two triangles that share an edge in UV compute the same value with opposite signs,
//! and the tie rule (an edge running up, or running horizontally toward `-u`, owns its centres in
//! the counter-clockwise triangle) hands a centre on a shared edge to exactly one of them. It is
//! the top-left rule of GPU rasterisers, watertight: no texel of a shared edge is lost or claimed
//! twice. Clockwise (mirrored) UV triangles are turned around first.
//!
//! Consequently a texel claimed by a second triangle is an *overlap*: two islands (or two parts
//! of one) on the same UVs, including a layout that repeats (UVs outside `[0, 1]` wrap into the
//! atlas, texel `(i mod width, j mod height)`). The first triangle (in triangle order) keeps the
//! texel; [`AtlasReport::overlapping_texels`] counts them and [`Atlas::check_overlaps`] turns
//! them into an error for a caller that needs a one-to-one layout. Triangles whose UV area is zero
//! cover nothing and are listed in [`AtlasReport::zero_area_triangles`].
//!
//! # Gutter
//!
//! Texels within [`AtlasOptions::gutter`] texels (8-neighbour steps) of a covered texel and
//! covered by none take the sample of the nearest covered texel (the first reached by a
//! breadth-first dilation), re-evaluated at the point of that texel's triangle nearest to their
//! own centre, marked [`TexelSample::gutter`]. The default of 8 texels keeps the three finest mip
//! levels free of background: a texel of mip level `m` averages `2^m` texels across, and a
//! bilinear read of it reaches half a texel further, so a gutter of `g` texels protects every
//! level `m` with `2^m (1 + 1/2) <= g`, `m <= 2` for 8 (with the minification a renderer reaches
//! on a model seen at a normal distance). Dilation stops at the atlas's border (it does not wrap).
use glam::{DVec2, Vec2, Vec3, Vec4};
use relief_tangent::{SplitMesh, TangentError};

/// The size of the atlas and its gutter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AtlasOptions {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Texels of dilation around the islands (see the module docs for the default's reason).
    pub gutter: u32,
}

impl AtlasOptions {
    /// The default gutter, in texels.
    pub const DEFAULT_GUTTER: u32 = 8;

    /// A `width` x `height` atlas with the default gutter.
    #[must_use]
    pub const fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            gutter: Self::DEFAULT_GUTTER,
        }
    }
}

/// What the atlas knows about one texel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TexelSample {
    /// The triangle (index into `mesh.triangulated()` divided by 3).
    pub triangle: u32,
    /// Barycentrics of the texel centre in that triangle (corners in the triangulated order); for
    /// gutter texels, of the triangle's point nearest to the texel centre.
    pub barycentric: Vec3,
    /// The UV the attributes were interpolated at, in the triangle's own UV coordinates (outside
    /// `[0, 1]` where the layout repeats).
    pub uv: Vec2,
    /// Interpolated position, object space.
    pub position: Vec3,
    /// Interpolated vertex normal, not normalised (as the rasteriser interpolates it).
    pub normal: Vec3,
    /// Interpolated tangent xyz, not normalised; `w` is the triangle's sign (MikkTSpace gives all
    /// corners of a triangle the same one; corner 0's is taken).
    pub tangent: Vec4,
    /// True for a gutter texel (dilated, not covered).
    pub gutter: bool,
    /// The covered texel this sample comes from, `j * width + i`: the texel itself when covered,
    /// the dilation's source for a gutter texel.
    pub source: u32,
}

/// What rasterising the layout found.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct AtlasReport {
    /// Texels covered by a triangle.
    pub covered: usize,
    /// Gutter texels.
    pub gutter: usize,
    /// Covered texels that a second triangle (not a neighbour across a shared edge) also covers:
    /// overlapping islands or repeating UVs.
    pub overlapping_texels: usize,
    /// Triangles with zero UV area (indices into `mesh.triangulated()` / 3).
    pub zero_area_triangles: Vec<u32>,
}

/// Why an atlas could not be built, or a check failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AtlasError {
    /// Width or height is zero.
    #[error("an atlas needs at least one texel, got {width}x{height}")]
    ZeroSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// More texels than the atlas allows.
    #[error("a {width}x{height} atlas is larger than {max} texels")]
    TooLarge {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The limit.
        max: u64,
    },
    /// The mesh has no UVs (or fewer than positions).
    #[error("the mesh has {positions} positions but {uvs} UVs: an atlas needs a UV per vertex")]
    NoUvs {
        /// Positions.
        positions: usize,
        /// UVs.
        uvs: usize,
    },
    /// The mesh has no normals (or fewer than positions).
    #[error(
        "the mesh has {positions} positions but {normals} normals: an atlas needs a normal per vertex"
    )]
    NoNormals {
        /// Positions.
        positions: usize,
        /// Normals.
        normals: usize,
    },
    /// The tangents do not match the vertices.
    #[error("the mesh has {positions} positions but {tangents} tangents")]
    Tangents {
        /// Positions.
        positions: usize,
        /// Tangents.
        tangents: usize,
    },
    /// A tangent is NaN or infinite.
    #[error("vertex {0} has a non-finite tangent")]
    NonFiniteTangent(usize),
    /// The mesh itself is invalid (indices, face layout, non-finite attributes).
    #[error("the mesh is invalid")]
    Mesh(#[source] TangentError),
    /// Islands overlap ([`Atlas::check_overlaps`]).
    #[error("{texels} texels are covered by more than one triangle (overlapping or repeating UVs)")]
    Overlapping {
        /// Overlapping texels.
        texels: usize,
    },
    /// Triangles with zero UV area ([`Atlas::check_overlaps`]).
    #[error("{count} triangles have zero UV area (the first is triangle {first})")]
    ZeroArea {
        /// How many.
        count: usize,
        /// The first one.
        first: u32,
    },
}

/// The largest atlas, in texels (2^28: a 16384^2 atlas).
pub const MAX_TEXELS: u64 = 1 << 28;

/// A mesh's UV layout rasterised at texel centres (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Atlas {
    width: u32,
    height: u32,
    samples: Vec<Option<TexelSample>>,
    /// Per covered texel, its texel coordinates in its triangle's own UV tile (not wrapped).
    pub(crate) unwrapped: Vec<[i64; 2]>,
    report: AtlasReport,
}

impl Atlas {
    /// Rasterises `mesh` (its triangulated faces, its tangents) into a `width` x `height` atlas
    /// with a gutter.
    ///
    /// # Errors
    /// [`AtlasError::ZeroSize`], [`AtlasError::TooLarge`], [`AtlasError::NoUvs`],
    /// [`AtlasError::NoNormals`], [`AtlasError::Tangents`], [`AtlasError::NonFiniteTangent`] or
    /// [`AtlasError::Mesh`]. Overlaps and zero-area triangles are reported, not errors.
    pub fn new(mesh: &SplitMesh, options: &AtlasOptions) -> Result<Self, AtlasError> {
        let (w, h) = (options.width, options.height);
        check(mesh, options)?;
        let corners = Corners::new(mesh);
        let mut samples: Vec<Option<TexelSample>> = vec![None; w as usize * h as usize];
        // The texel coordinates (unwrapped, in the triangle's own UV tile) of each covered texel.
        let mut unwrapped: Vec<[i64; 2]> = vec![[0, 0]; samples.len()];
        let mut overlap = vec![false; samples.len()];
        let mut report = AtlasReport::default();
        for t in 0..corners.count() {
            let uv = corners.uvs(t);
            let covered = raster(uv, w, h, |i, j, bary| {
                let at = wrap(j, h) * w as usize + wrap(i, w);
                if samples[at].is_some() {
                    overlap[at] = true;
                    return;
                }
                let mut s = corners.sample(t, bary);
                s.source = at as u32;
                samples[at] = Some(s);
                unwrapped[at] = [i, j];
            });
            if !covered {
                report.zero_area_triangles.push(t as u32);
            }
        }
        report.covered = samples.iter().filter(|s| s.is_some()).count();
        report.overlapping_texels = overlap.iter().filter(|&&o| o).count();
        report.gutter = dilate(&mut samples, &unwrapped, &corners, w, h, options.gutter);
        Ok(Self {
            width: w,
            height: h,
            samples,
            unwrapped,
            report,
        })
    }

    /// Columns.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Rows.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The sample of texel `(i, j)`: `None` outside every island and its gutter, or outside the
    /// atlas.
    #[must_use]
    pub fn sample(&self, i: u32, j: u32) -> Option<&TexelSample> {
        if i >= self.width || j >= self.height {
            return None;
        }
        self.samples[j as usize * self.width as usize + i as usize].as_ref()
    }

    /// Every texel's sample, row-major (`j * width + i`), row 0 at `v = 0`.
    #[must_use]
    pub fn samples(&self) -> &[Option<TexelSample>] {
        &self.samples
    }

    /// What rasterising found.
    #[must_use]
    pub fn report(&self) -> &AtlasReport {
        &self.report
    }

    /// Fails when the layout is not one-to-one: islands overlap (or UVs repeat), or a triangle
    /// has zero UV area.
    ///
    /// # Errors
    /// [`AtlasError::Overlapping`] or [`AtlasError::ZeroArea`].
    pub fn check_overlaps(&self) -> Result<(), AtlasError> {
        if self.report.overlapping_texels > 0 {
            return Err(AtlasError::Overlapping {
                texels: self.report.overlapping_texels,
            });
        }
        if let Some(&first) = self.report.zero_area_triangles.first() {
            return Err(AtlasError::ZeroArea {
                count: self.report.zero_area_triangles.len(),
                first,
            });
        }
        Ok(())
    }
}

fn check(mesh: &SplitMesh, options: &AtlasOptions) -> Result<(), AtlasError> {
    let (w, h) = (options.width, options.height);
    if w == 0 || h == 0 {
        return Err(AtlasError::ZeroSize {
            width: w,
            height: h,
        });
    }
    if u64::from(w) * u64::from(h) > MAX_TEXELS {
        return Err(AtlasError::TooLarge {
            width: w,
            height: h,
            max: MAX_TEXELS,
        });
    }
    let m = &mesh.mesh;
    let n = m.positions.len();
    if m.uvs.len() != n || (n > 0 && m.uvs.is_empty()) {
        return Err(AtlasError::NoUvs {
            positions: n,
            uvs: m.uvs.len(),
        });
    }
    if m.normals.len() != n {
        return Err(AtlasError::NoNormals {
            positions: n,
            normals: m.normals.len(),
        });
    }
    if mesh.tangents.len() != n {
        return Err(AtlasError::Tangents {
            positions: n,
            tangents: mesh.tangents.len(),
        });
    }
    m.validate().map_err(AtlasError::Mesh)?;
    if let Some(v) = mesh
        .tangents
        .iter()
        .position(|t| !t.iter().all(|c| c.is_finite()))
    {
        return Err(AtlasError::NonFiniteTangent(v));
    }
    Ok(())
}

/// `k` wrapped into `0..n`.
pub(crate) fn wrap(k: i64, n: u32) -> usize {
    k.rem_euclid(i64::from(n)) as usize
}

/// The triangulated mesh's corners and their attributes.
pub(crate) struct Corners<'m> {
    mesh: &'m SplitMesh,
    tris: Vec<u32>,
}

impl<'m> Corners<'m> {
    pub(crate) fn new(mesh: &'m SplitMesh) -> Self {
        Self {
            mesh,
            tris: mesh.mesh.triangulated(),
        }
    }

    /// Triangles.
    pub(crate) fn count(&self) -> usize {
        self.tris.len() / 3
    }

    /// The vertex indices of triangle `t`.
    pub(crate) fn vertices(&self, t: usize) -> [u32; 3] {
        [self.tris[3 * t], self.tris[3 * t + 1], self.tris[3 * t + 2]]
    }

    /// The UVs of triangle `t`.
    pub(crate) fn uvs(&self, t: usize) -> [Vec2; 3] {
        self.vertices(t)
            .map(|v| Vec2::from(self.mesh.mesh.uvs[v as usize]))
    }

    /// The attributes of triangle `t` interpolated with `bary` (the gutter flag false, the
    /// source 0: the caller sets them).
    pub(crate) fn sample(&self, t: usize, bary: Vec3) -> TexelSample {
        let v = self.vertices(t);
        let m = &self.mesh.mesh;
        let lerp3 = |a: &[[f32; 3]]| {
            Vec3::from(a[v[0] as usize]) * bary.x
                + Vec3::from(a[v[1] as usize]) * bary.y
                + Vec3::from(a[v[2] as usize]) * bary.z
        };
        let uv = v.map(|k| Vec2::from(m.uvs[k as usize]));
        let tan = v.map(|k| Vec4::from(self.mesh.tangents[k as usize]));
        let txyz =
            tan[0].truncate() * bary.x + tan[1].truncate() * bary.y + tan[2].truncate() * bary.z;
        let sign = if tan[0].w < 0.0 { -1.0 } else { 1.0 };
        TexelSample {
            triangle: t as u32,
            barycentric: bary,
            uv: uv[0] * bary.x + uv[1] * bary.y + uv[2] * bary.z,
            position: lerp3(&m.positions),
            normal: lerp3(&m.normals),
            tangent: txyz.extend(sign),
            gutter: false,
            source: 0,
        }
    }
}

/// The edge function of the edge `a -> b` at `p`, positive on its left, computed with the edge's
/// endpoints in canonical order so that the edge `b -> a` gives exactly the negated value.
fn edge(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    let (lo, hi, sign) = if (a.x, a.y) <= (b.x, b.y) {
        (a, b, 1.0)
    } else {
        (b, a, -1.0)
    };
    sign * ((hi.x - lo.x) * (p.y - lo.y) - (hi.y - lo.y) * (p.x - lo.x))
}

/// Whether the counter-clockwise triangle owns the centres exactly on its edge `a -> b`: the
/// edge runs up, or horizontally toward `-u`. The reversed edge gets the opposite answer.
fn owns(a: DVec2, b: DVec2) -> bool {
    let d = b - a;
    d.y > 0.0 || (d.y == 0.0 && d.x < 0.0)
}

/// Calls `visit(i, j, barycentrics)` for every texel centre `(i + 0.5, j + 0.5)` (in texel
/// coordinates `u * w`, `v * h`, not wrapped) that the triangle with UVs `uv` covers by the tie
/// rule of the module docs. False (and nothing visited) when its UV area is zero or not finite.
pub(crate) fn raster(uv: [Vec2; 3], w: u32, h: u32, mut visit: impl FnMut(i64, i64, Vec3)) -> bool {
    let scale = DVec2::new(f64::from(w), f64::from(h));
    let mut p = uv.map(|c| c.as_dvec2() * scale);
    let mut order = [0usize, 1, 2];
    let area = edge(p[0], p[1], p[2]);
    if area == 0.0 || !area.is_finite() {
        return false;
    }
    if area < 0.0 {
        p.swap(1, 2);
        order.swap(1, 2);
    }
    let lo = p[0].min(p[1]).min(p[2]);
    let hi = p[0].max(p[1]).max(p[2]);
    // Centres at k + 0.5 within [lo, hi].
    let first = |x: f64| (x - 0.5).ceil() as i64;
    let last = |x: f64| (x - 0.5).floor() as i64;
    let own = [owns(p[1], p[2]), owns(p[2], p[0]), owns(p[0], p[1])];
    for j in first(lo.y)..=last(hi.y) {
        for i in first(lo.x)..=last(hi.x) {
            let c = DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
            // e[k] is the edge opposite corner k: its barycentric weight.
            let e = [
                edge(p[1], p[2], c),
                edge(p[2], p[0], c),
                edge(p[0], p[1], c),
            ];
            if (0..3).all(|k| e[k] > 0.0 || (e[k] == 0.0 && own[k])) {
                let sum = e[0] + e[1] + e[2];
                let mut bary = [0.0f32; 3];
                for k in 0..3 {
                    bary[order[k]] = (e[k] / sum) as f32;
                }
                visit(i, j, Vec3::from(bary));
            }
        }
    }
    true
}

/// Barycentrics of the point of triangle `uv` nearest to `p` (all in the same UV units).
pub(crate) fn nearest_in_triangle(uv: [Vec2; 3], p: Vec2) -> Vec3 {
    let [a, b, c] = uv.map(|v| v.as_dvec2());
    let p = p.as_dvec2();
    let cross = |u: DVec2, v: DVec2| u.x * v.y - u.y * v.x;
    let area = cross(b - a, c - a);
    if area.abs() > 0.0 {
        let l = [
            cross(c - b, p - b) / area,
            cross(a - c, p - c) / area,
            cross(b - a, p - a) / area,
        ];
        if l.iter().all(|&x| x >= 0.0) {
            return Vec3::new(l[0] as f32, l[1] as f32, l[2] as f32);
        }
    }
    // Outside (or degenerate): the nearest point of the three edges.
    let mut best = (f64::INFINITY, Vec3::X);
    for (k0, k1) in [(0usize, 1usize), (1, 2), (2, 0)] {
        let (s, e) = ([a, b, c][k0], [a, b, c][k1]);
        let d = e - s;
        let len2 = d.length_squared();
        let t = if len2 > 0.0 {
            ((p - s).dot(d) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let dist = (s + d * t - p).length_squared();
        if dist < best.0 {
            let mut l = [0.0f32; 3];
            l[k0] = (1.0 - t) as f32;
            l[k1] += t as f32;
            best = (dist, Vec3::from(l));
        }
    }
    best.1
}

/// Dilates the covered samples outward by `gutter` texels (8-neighbour breadth-first, not
/// wrapping); returns how many gutter texels it made.
fn dilate(
    samples: &mut [Option<TexelSample>],
    unwrapped: &[[i64; 2]],
    corners: &Corners<'_>,
    w: u32,
    h: u32,
    gutter: u32,
) -> usize {
    let (wi, hi) = (i64::from(w), i64::from(h));
    // source[k] = the covered texel texel k copies, for every texel reached so far.
    let mut source: Vec<u32> = samples
        .iter()
        .enumerate()
        .map(|(k, s)| if s.is_some() { k as u32 } else { u32::MAX })
        .collect();
    let mut front: Vec<usize> = (0..samples.len())
        .filter(|&k| samples[k].is_some())
        .collect();
    let mut made = 0;
    for _ in 0..gutter {
        let mut next = Vec::new();
        for &k in &front {
            let (i, j) = ((k % w as usize) as i64, (k / w as usize) as i64);
            for dj in -1..=1 {
                for di in -1..=1 {
                    let (ni, nj) = (i + di, j + dj);
                    if ni < 0 || nj < 0 || ni >= wi || nj >= hi {
                        continue;
                    }
                    let n = (nj * wi + ni) as usize;
                    if source[n] == u32::MAX {
                        source[n] = source[k];
                        next.push(n);
                    }
                }
            }
        }
        for &n in &next {
            let src = source[n] as usize;
            let s = samples[src].expect("a dilation source is covered");
            let (si, sj) = ((src % w as usize) as i64, (src / w as usize) as i64);
            let (ni, nj) = ((n % w as usize) as i64, (n / w as usize) as i64);
            // The gutter centre in the source triangle's own UV tile.
            let [ui, uj] = unwrapped[src];
            let centre = Vec2::new(
                ((ui + ni - si) as f64 + 0.5) as f32 / w as f32,
                ((uj + nj - sj) as f64 + 0.5) as f32 / h as f32,
            );
            let t = s.triangle as usize;
            let bary = nearest_in_triangle(corners.uvs(t), centre);
            let mut g = corners.sample(t, bary);
            g.gutter = true;
            g.source = src as u32;
            samples[n] = Some(g);
            made += 1;
        }
        if next.is_empty() {
            break;
        }
        front = next;
    }
    made
}
