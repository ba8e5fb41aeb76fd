//! Ground truth by ray tracing with obvhs: displaced height-field meshes, shadow rays and hits.
//!
//! Tangent-space tricks (bump, parallax and horizon mapping) are approximations of a displaced
//! surface. This crate builds that surface as real triangles and traces rays against it with a
//! [`obvhs`] CwBvh, so the approximations can be measured.
//!
//! * [`height_mesh`] triangulates a [`Surface`] the way it is rendered as geometry: one vertex per
//!   texel centre at `((i + 0.5) / w, (j + 0.5) / h, amplitude * h_ij)` (relief-field's
//!   conventions, UV units), two triangles per cell. **Diagonal:** every cell is split along its
//!   `+u +v` diagonal, from texel `(i, j)` to `(i + 1, j + 1)`, so along that diagonal the mesh
//!   is the straight chord between texel centres (as the horizon baker's diagonal profile is).
//!   **Edges:** the field is surrounded by `ring` copies on every side, heights read with the
//!   surface's [`Edge`](relief_field::Edge) rule: for `Wrap` these are the tiled neighbours, for
//!   `Clamp` the border extruded outward. A ray leaving the outermost copy sees nothing.
//! * [`displaced_sphere`] wraps the field around a sphere and displaces it along the normals, for
//!   measuring where a flat tangent-plane assumption breaks on curved geometry.
//! * [`displaced_torus`] does the same around a torus (both curvatures: the outer half is
//!   convex, the inner half saddle-shaped).
//! * [`Scene`] holds a [`Triangulation`] and its BVH and answers [`Scene::occluded`] (shadow rays) and
//!   [`Scene::first_hit`].
//! * [`curved`] wraps the field around a sphere or a torus, ray-traces the view through each
//!   fragment of the drawn shell, and gives the UV a per-pixel parallax technique should find (or
//!   a silhouette), for scoring parallax where the surface is not flat.
//! * [`horizon`] finds true horizons by bisection on shadow rays and scores a baked horizon map
//!   (given as its `sin(alpha)` values, so no baker is a dependency) at seeded random samples.
//!
//! # Watertight rays
//!
//! obvhs's own triangle test (Möller–Trumbore) is not watertight: a ray that passes exactly
//! through an edge shared by two triangles can miss both. Shadow rays cast from a mesh vertex along
//! a grid axis or diagonal do exactly that (the *edge-slip* pitfall) and would report light where
//! there is none. [`Scene`] therefore intersects with the watertight test of Woop, Benthin and Wald
//! (2013), written here, and builds its BVH over boxes padded by a small margin so that flat,
//! zero-thickness triangles cannot be lost by the box test either.
//!
//! # Example
//!
//! ```
//! use glam::Vec3;
//! use relief_field::{Edge, HeightField, Surface};
//! use relief_truth::{height_mesh, Scene};
//!
//! let field = HeightField::from_fn(8, 8, |i, _| if i == 4 { 1.0 } else { 0.0 }).unwrap();
//! let surface = Surface::new(field, 0.25, Edge::Clamp).unwrap();
//! let scene = Scene::new(height_mesh(&surface, 1)).unwrap();
//! // From texel (2, 3), a light 30° up along +u is behind the 45° wall; along -u it is not.
//! let p = Vec3::new(2.5 / 8.0, 3.5 / 8.0, 1e-5);
//! let up = 30f32.to_radians();
//! assert!(scene.occluded(p, Vec3::new(up.cos(), 0.0, up.sin()), f32::INFINITY));
//! assert!(!scene.occluded(p, Vec3::new(-up.cos(), 0.0, up.sin()), f32::INFINITY));
//! let hit = scene.first_hit(Vec3::new(0.2, 0.5, 1.0), -Vec3::Z).unwrap();
//! assert!((hit.t - 1.0).abs() < 1e-5 && hit.normal.z > 0.99);
//! ```
#![deny(missing_docs)]

pub mod curved;
pub mod horizon;

use glam::{Vec2, Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::{Boundable, BvhBuildParams};
use relief_field::Surface;

/// Why a [`Scene`] could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TruthError {
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} uses vertex {vertex}, but the mesh has {vertices} vertices")]
    BadIndex {
        /// Triangle number.
        triangle: usize,
        /// The index it uses.
        vertex: u32,
        /// Vertex count.
        vertices: usize,
    },
    /// A position is NaN or infinite.
    #[error("vertex {0} has a position that is not finite")]
    NotFinite(usize),
    /// `positions` and `uvs` differ in length.
    #[error("the mesh has {positions} positions but {uvs} UVs")]
    LengthMismatch {
        /// Positions.
        positions: usize,
        /// UVs.
        uvs: usize,
    },
}

/// An indexed triangle mesh with a UV per vertex. Triangles wind counter-clockwise seen from the
/// side their [`Hit::normal`] points to.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Triangulation {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex UVs (relief-field's UV space; outside `[0, 1]` on tiled copies).
    pub uvs: Vec<Vec2>,
    /// Vertex indices, three per triangle.
    pub triangles: Vec<[u32; 3]>,
}

/// The triangulated [`Surface`] with `ring` copies of the field around it on every side (see the
/// crate docs for the vertex placement and the diagonal). `ring = 0` is the field alone.
///
/// Vertex `(i, j)` for `i` in `-ring * w .. (ring + 1) * w` (and likewise `j`) is at index
/// `(j + ring * h) * (2 ring + 1) w + (i + ring * w)`.
#[must_use]
pub fn height_mesh(surface: &Surface, ring: u32) -> Triangulation {
    let (w, h) = surface.field.size();
    let (w64, h64, r) = (i64::from(w), i64::from(h), i64::from(ring));
    let (cols, rows) = ((2 * r + 1) * w64, (2 * r + 1) * h64);
    let mut mesh = Triangulation::default();
    for j in -r * h64..(r + 1) * h64 {
        for i in -r * w64..(r + 1) * w64 {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            mesh.positions.push(uv.extend(surface.texel_height(i, j)));
            mesh.uvs.push(uv);
        }
    }
    let at = |i: i64, j: i64| (j * cols + i) as u32;
    for j in 0..rows - 1 {
        for i in 0..cols - 1 {
            let (v00, v10, v01, v11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            mesh.triangles.push([v00, v10, v11]);
            mesh.triangles.push([v00, v11, v01]);
        }
    }
    mesh
}

/// The frame `(east, north, out)` of a direction at azimuth `around` about +z and elevation `up`:
/// the sphere's frame at (longitude, latitude), and the torus's at (ring angle, tube angle).
fn angle_frame(around: f32, up: f32) -> (Vec3, Vec3, Vec3) {
    let (sa, ca) = around.sin_cos();
    let (su, cu) = up.sin_cos();
    (Vec3::new(-sa, ca, 0.0), Vec3::new(-su * ca, -su * sa, cu), Vec3::new(cu * ca, cu * sa, su))
}

/// How a field is wrapped around a sphere by [`displaced_sphere`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereMapping {
    /// Radius of the undisplaced sphere.
    pub radius: f32,
    /// How many times the field repeats around the equator (`u` runs over `0..repeat_u`).
    pub repeat_u: u32,
}

impl SphereMapping {
    /// The mapping whose equator has the field's own scale: with `radius = 1 / pi` and the field
    /// repeated twice around, one UV unit is one unit of length along both `u` and `v` at the
    /// equator, so a flat horizon bake of the same [`Surface`] applies there unchanged.
    pub const UNIT_EQUATOR: Self = Self { radius: std::f32::consts::FRAC_1_PI, repeat_u: 2 };

    /// Longitude and latitude (radians) of UV `(u, v)`: `lon = 2 pi u / repeat_u`,
    /// `lat = pi (v - 1/2)`.
    #[must_use]
    pub fn angles(&self, uv: Vec2) -> (f32, f32) {
        (
            std::f32::consts::TAU * uv.x / self.repeat_u.max(1) as f32,
            std::f32::consts::PI * (uv.y - 0.5),
        )
    }

    /// The tangent frame at `uv`: `(tangent, bitangent, normal)` = east (`+u`), north (`+v`),
    /// outward. Right-handed, like relief's tangent space.
    #[must_use]
    pub fn frame(&self, uv: Vec2) -> (Vec3, Vec3, Vec3) {
        let (lon, lat) = self.angles(uv);
        angle_frame(lon, lat)
    }

    /// The point at `uv` lifted `displacement` along the normal.
    #[must_use]
    pub fn position(&self, uv: Vec2, displacement: f32) -> Vec3 {
        self.frame(uv).2 * (self.radius + displacement)
    }
}

/// The field wrapped around a sphere by `mapping`, every texel centre displaced by
/// `amplitude * h` along the normal (the surface's amplitude, so heights keep their UV-unit size
/// where one UV unit is one unit of length). Two triangles per cell, the same `+u +v` diagonal
/// as [`height_mesh`], closed around the equator, with a fan to a vertex at each pole (displaced
/// by the mean of the ring it closes). Vertex `(i, j)`, `i < repeat_u * w`, is at index
/// `j * repeat_u * w + i`; the poles follow, south then north.
#[must_use]
pub fn displaced_sphere(surface: &Surface, mapping: SphereMapping) -> Triangulation {
    let (w, h) = surface.field.size();
    let cols = i64::from(w) * i64::from(mapping.repeat_u.max(1));
    let rows = i64::from(h);
    let mut mesh = Triangulation::default();
    for j in 0..rows {
        for i in 0..cols {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            mesh.positions.push(mapping.position(uv, surface.texel_height(i, j)));
            mesh.uvs.push(uv);
        }
    }
    let ring_mean = |j: i64| {
        (0..cols).map(|i| f64::from(surface.texel_height(i, j))).sum::<f64>() / cols as f64
    };
    let (south, north) = (mesh.positions.len() as u32, mesh.positions.len() as u32 + 1);
    let r = mapping.radius;
    mesh.positions.push(Vec3::new(0.0, 0.0, -(r + ring_mean(0) as f32)));
    mesh.uvs.push(Vec2::new(0.5, 0.0));
    mesh.positions.push(Vec3::new(0.0, 0.0, r + ring_mean(rows - 1) as f32));
    mesh.uvs.push(Vec2::new(0.5, 1.0));
    let at = |i: i64, j: i64| (j * cols + i.rem_euclid(cols)) as u32;
    for j in 0..rows - 1 {
        for i in 0..cols {
            let (v00, v10, v01, v11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            mesh.triangles.push([v00, v10, v11]);
            mesh.triangles.push([v00, v11, v01]);
        }
    }
    for i in 0..cols {
        mesh.triangles.push([at(i, 0), south, at(i + 1, 0)]);
        mesh.triangles.push([at(i, rows - 1), at(i + 1, rows - 1), north]);
    }
    mesh
}

/// How a field is wrapped around a torus by [`displaced_torus`]: about the z axis, `u` around
/// the axis (`repeat_u` times), `v` once around the tube from the outer equator (`v = 0`) up
/// over the top (`v = 1/4`) to the inner equator (`v = 1/2`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorusMapping {
    /// Distance from the axis to the tube's centre line.
    pub major: f32,
    /// The tube's radius.
    pub minor: f32,
    /// How many times the field repeats around the axis.
    pub repeat_u: u32,
}

impl TorusMapping {
    /// A tube of circumference 1 (one UV unit = one unit of length along `v`) whose outer
    /// equator is 4 long, with the field repeated 4 times around: one UV unit is one unit of
    /// length along both axes on the outer equator, half a unit along `u` on the inner one.
    pub const UNIT_OUTER_EQUATOR: Self = Self {
        major: 3.0 / std::f32::consts::TAU,
        minor: 1.0 / std::f32::consts::TAU,
        repeat_u: 4,
    };

    /// The angles around the axis and around the tube (radians) of UV `(u, v)`.
    #[must_use]
    pub fn angles(&self, uv: Vec2) -> (f32, f32) {
        (std::f32::consts::TAU * uv.x / self.repeat_u.max(1) as f32, std::f32::consts::TAU * uv.y)
    }

    /// The tangent frame at `uv`: `(tangent, bitangent, normal)` = along `+u`, along `+v`,
    /// outward. Right-handed, like relief's tangent space.
    #[must_use]
    pub fn frame(&self, uv: Vec2) -> (Vec3, Vec3, Vec3) {
        let (theta, phi) = self.angles(uv);
        angle_frame(theta, phi)
    }

    /// The point at `uv` lifted `displacement` along the normal.
    #[must_use]
    pub fn position(&self, uv: Vec2, displacement: f32) -> Vec3 {
        let (theta, _) = self.angles(uv);
        let (st, ct) = theta.sin_cos();
        Vec3::new(ct, st, 0.0) * self.major + self.frame(uv).2 * (self.minor + displacement)
    }
}

/// The field wrapped around a torus by `mapping`, every texel centre displaced by
/// `amplitude * h` along the normal; two triangles per cell split along `+u +v` as in
/// [`height_mesh`], closed around both circles. Vertex `(i, j)`, `i < repeat_u * w`, is at index
/// `j * repeat_u * w + i`.
#[must_use]
pub fn displaced_torus(surface: &Surface, mapping: TorusMapping) -> Triangulation {
    let (w, h) = surface.field.size();
    let cols = i64::from(w) * i64::from(mapping.repeat_u.max(1));
    let rows = i64::from(h);
    let mut mesh = Triangulation::default();
    for j in 0..rows {
        for i in 0..cols {
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            mesh.positions.push(mapping.position(uv, surface.texel_height(i, j)));
            mesh.uvs.push(uv);
        }
    }
    let at = |i: i64, j: i64| (j.rem_euclid(rows) * cols + i.rem_euclid(cols)) as u32;
    for j in 0..rows {
        for i in 0..cols {
            let (v00, v10, v01, v11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            mesh.triangles.push([v00, v10, v11]);
            mesh.triangles.push([v00, v11, v01]);
        }
    }
    mesh
}

/// Where a ray first meets the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (normalised) ray direction.
    pub t: f32,
    /// The point hit.
    pub position: Vec3,
    /// The triangle's geometric normal, on the side its vertices wind counter-clockwise.
    pub normal: Vec3,
    /// The UV at the hit, interpolated from the triangle's vertices.
    pub uv: Vec2,
    /// The triangle's index in [`Triangulation::triangles`].
    pub triangle: u32,
}

/// A triangle as the BVH sees it: its box padded so that flat triangles keep a volume.
struct Padded([Vec3A; 3], f32);

impl Boundable for Padded {
    fn aabb(&self) -> Aabb {
        let [a, b, c] = self.0;
        let pad = Vec3A::splat(self.1);
        Aabb::new(a.min(b).min(c) - pad, a.max(b).max(c) + pad)
    }
}

/// A mesh and its BVH, ready for rays. Rays are traced from `origin` toward `direction` (any
/// length, normalised inside) and meet triangles at `0 < t`; a caller casting from a point on the
/// surface lifts the origin off it first (for example by a ten-thousandth of a texel along the
/// normal, at least a millionth of the mesh's extent), so that the ray does not find the triangles
/// it starts on.
pub struct Scene {
    mesh: Triangulation,
    bvh: Option<CwBvh>,
    /// Triangle corners in BVH primitive order.
    corners: Vec<[Vec3A; 3]>,
    /// The triangulation's triangle index of each BVH primitive.
    ids: Vec<u32>,
    /// Scene units per mesh unit (a power of two).
    scale: f32,
}

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene").field("triangles", &self.mesh.triangles.len()).finish()
    }
}

impl Scene {
    /// Checks `mesh` and builds its BVH (obvhs `medium_build`).
    ///
    /// # Errors
    /// [`TruthError::BadIndex`], [`TruthError::NotFinite`] or [`TruthError::LengthMismatch`].
    pub fn new(mesh: Triangulation) -> Result<Self, TruthError> {
        if mesh.positions.len() != mesh.uvs.len() {
            return Err(TruthError::LengthMismatch {
                positions: mesh.positions.len(),
                uvs: mesh.uvs.len(),
            });
        }
        if let Some(v) = mesh.positions.iter().position(|p| !p.is_finite()) {
            return Err(TruthError::NotFinite(v));
        }
        for (triangle, t) in mesh.triangles.iter().enumerate() {
            if let Some(&vertex) = t.iter().find(|&&v| v as usize >= mesh.positions.len()) {
                return Err(TruthError::BadIndex { triangle, vertex, vertices: mesh.positions.len() });
            }
        }
        let extent = mesh.positions.iter().fold(0.0f32, |m, p| m.max(p.abs().max_element()));
        // obvhs's box test ignores everything closer than t = 1e-4 in scene units. Scaling by a
        // power of two (exact in f32) to an extent near 1024 puts that below the positions' own
        // precision, so near occluders (a shadow ray grazing its neighbour cell) are not lost.
        let scale = if extent > 0.0 { (1024.0 / extent).log2().round().clamp(-100.0, 100.0).exp2() } else { 1.0 };
        let pad = (extent * scale * 1e-5).max(1e-6);
        let prims: Vec<Padded> = mesh
            .triangles
            .iter()
            .map(|t| Padded(t.map(|v| Vec3A::from(mesh.positions[v as usize] * scale)), pad))
            .collect();
        if prims.is_empty() {
            return Ok(Self { mesh, bvh: None, corners: Vec::new(), ids: Vec::new(), scale });
        }
        // obvhs's `build_cwbvh`, without the self-check it runs in debug builds: that check uses an
        // absolute tolerance (1e-5) that the scaled coordinates' rounding can exceed.
        let p = BvhBuildParams::medium_build();
        let mut bvh2 = obvhs::ploc::PlocBuilder::with_capacity(prims.len()).build(
            p.ploc_search_distance,
            &prims,
            (0..prims.len() as u32).collect(),
            p.sort_precision,
            p.search_depth_threshold,
        );
        obvhs::bvh2::reinsertion::ReinsertionOptimizer::default().run(&mut bvh2, p.reinsertion_batch_ratio, None);
        let bvh = obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh(&bvh2, p.max_prims_per_leaf.clamp(1, 3), true, false);
        let ids = bvh.primitive_indices.clone();
        let corners = ids.iter().map(|&i| prims[i as usize].0).collect();
        Ok(Self { mesh, bvh: Some(bvh), corners, ids, scale })
    }

    /// The mesh.
    #[must_use]
    pub fn mesh(&self) -> &Triangulation {
        &self.mesh
    }

    /// Whether anything lies on the ray from `origin` toward `direction` at `0 < t < tmax` (t in
    /// units of the normalised direction): a shadow ray. A zero or non-finite direction, a
    /// non-finite origin or `tmax <= 0` (or NaN) hits nothing.
    #[must_use]
    pub fn occluded(&self, origin: Vec3, direction: Vec3, tmax: f32) -> bool {
        let Some((bvh, ray, pre)) = self.prepare(origin, direction, tmax) else { return false };
        !bvh.ray_traverse_miss(ray, |r, id| pre.intersect(&self.corners[id], r.tmax).0)
    }

    /// A triangle (index in [`Triangulation::triangles`]) that the ray from `origin` toward
    /// `direction` meets at `0 < t < tmax`, the first one the traversal finds (not necessarily
    /// the nearest), if any: a shadow ray that also says what blocked it. Same conventions as
    /// [`Scene::occluded`], which is true exactly when this is `Some`.
    #[must_use]
    pub fn any_hit(&self, origin: Vec3, direction: Vec3, tmax: f32) -> Option<u32> {
        let (bvh, ray, pre) = self.prepare(origin, direction, tmax)?;
        let mut found = None;
        let missed = bvh.ray_traverse_miss(ray, |r, id| {
            let t = pre.intersect(&self.corners[id], r.tmax).0;
            if t < r.tmax {
                found = Some(self.ids[id]);
            }
            t
        });
        if missed { None } else { found }
    }

    /// The nearest point where the ray from `origin` toward `direction` meets the mesh, if any.
    #[must_use]
    pub fn first_hit(&self, origin: Vec3, direction: Vec3) -> Option<Hit> {
        let (bvh, ray, pre) = self.prepare(origin, direction, f32::INFINITY)?;
        let mut hit = RayHit::none();
        if !bvh.ray_traverse(ray, &mut hit, |r, id| pre.intersect(&self.corners[id], r.tmax).0) {
            return None;
        }
        let id = hit.primitive_id as usize;
        let (t, bary) = pre.intersect(&self.corners[id], f32::INFINITY);
        if !t.is_finite() {
            return None;
        }
        let t = t / self.scale;
        let tri = self.mesh.triangles[self.ids[id] as usize];
        let [a, b, c] = tri.map(|v| self.mesh.positions[v as usize]);
        let [ua, ub, uc] = tri.map(|v| self.mesh.uvs[v as usize]);
        let normal = (b - a).cross(c - a).normalize_or_zero();
        Some(Hit {
            t,
            position: a * bary.x + b * bary.y + c * bary.z,
            normal,
            uv: ua * bary.x + ub * bary.y + uc * bary.z,
            triangle: self.ids[id],
        })
    }

    fn prepare(&self, origin: Vec3, direction: Vec3, tmax: f32) -> Option<(&CwBvh, Ray, Watertight)> {
        let bvh = self.bvh.as_ref()?;
        if !origin.is_finite() || !direction.is_finite() || tmax.is_nan() || tmax <= 0.0 {
            return None;
        }
        let m = direction.abs().max_element();
        if m <= 0.0 {
            return None;
        }
        // `+ 0.0` turns -0.0 into +0.0: obvhs picks a box's near side from the sign bit's
        // comparison (`d < 0`) but divides by the zero, so a -0.0 would test the wrong sides.
        let dir = (direction / m).normalize() + Vec3::ZERO;
        let origin = origin * self.scale;
        if !origin.is_finite() {
            return None;
        }
        let ray = Ray::new(Vec3A::from(origin), Vec3A::from(dir), 0.0, tmax * self.scale);
        Some((bvh, ray, Watertight::new(origin, dir)))
    }
}

/// The per-ray set-up of Woop, Benthin and Wald's watertight ray/triangle test (JCGT 2013).
struct Watertight {
    origin: Vec3,
    k: [usize; 3],
    shear: Vec3,
}

impl Watertight {
    fn new(origin: Vec3, dir: Vec3) -> Self {
        let d = dir.to_array();
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z { 0 } else if a.y >= a.z { 1 } else { 2 };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        // Keep the winding: swap when the dominant component is negative.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let shear = Vec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
        Self { origin, k: [kx, ky, kz], shear }
    }

    /// `(t, barycentrics of (v0, v1, v2))`, `t = INFINITY` on a miss or unless `0 < t < tmax`.
    fn intersect(&self, tri: &[Vec3A; 3], tmax: f32) -> (f32, Vec3) {
        const MISS: (f32, Vec3) = (f32::INFINITY, Vec3::ZERO);
        let [kx, ky, kz] = self.k;
        let rel = |v: Vec3A| (Vec3::from(v) - self.origin).to_array();
        let (a, b, c) = (rel(tri[0]), rel(tri[1]), rel(tri[2]));
        let s = self.shear;
        let (ax, ay) = (a[kx] - s.x * a[kz], a[ky] - s.y * a[kz]);
        let (bx, by) = (b[kx] - s.x * b[kz], b[ky] - s.y * b[kz]);
        let (cx, cy) = (c[kx] - s.x * c[kz], c[ky] - s.y * c[kz]);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            // On an edge in f32: decide it in f64, as the paper does.
            let e = |p: f32, q: f32, r: f32, t: f32| {
                (f64::from(p) * f64::from(q) - f64::from(r) * f64::from(t)) as f32
            };
            (u, v, w) = (e(cx, by, cy, bx), e(ax, cy, ay, cx), e(bx, ay, by, ax));
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return MISS;
        }
        let det = u + v + w;
        if det == 0.0 {
            return MISS;
        }
        let (az, bz, cz) = (s.z * a[kz], s.z * b[kz], s.z * c[kz]);
        let t = (u * az + v * bz + w * cz) / det;
        if !(t > 0.0 && t < tmax) {
            return MISS;
        }
        (t, Vec3::new(u, v, w) / det)
    }
}
