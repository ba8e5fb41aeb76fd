//! MikkTSpace-exact tangent frames for indexed triangle (and quad) meshes, written from the
//! algorithm.
//!
//! A normal map stores its normals in *tangent space*: +x along the texture's u axis, +y along
//! its v axis, +z out of the surface. To apply such a map to a mesh, every vertex needs the same
//! tangent frame the map was baked with. The de-facto standard is MikkTSpace (Blender,
//! Substance, xNormal, Unity, Unreal, and glTF when a file carries no tangents). This crate
//! computes it:
//!
//! - [`Method::MikkTSpace`] is the algorithm itself (welding, per-triangle tangents from UV
//!   derivatives, per-vertex groups that never join across a handedness flip, angle-weighted
//!   averaging projected onto the normal, degenerate triangles inheriting from neighbours). Per
//!   face corner it gives the reference implementation's answer (checked against
//!   `bevy_mikktspace` 1.0 in this crate's tests): bit for bit once both take the corner angles
//!   from the same `acos`, well within 0.01 degree of its stock arithmetic, with the same
//!   handedness; where the reference's tangent leaves the normal's plane it is laid back on it
//!   (see Conventions); and, at the one vertex whose edges the C original's sort leaves out of
//!   order, as that sort means to be (see below).
//! - [`Method::Fast`] accumulates per-vertex tangents and orthogonalises them (Gram-Schmidt). It
//!   never splits a vertex, so it is wrong at mirrored UV seams; use it when speed matters more
//!   than matching a baker.
//!
//! # Conventions
//! UVs are in relief's convention: v grows *up* the picture (OpenGL style, the convention
//! MikkTSpace was written for). With it, the bitangent is `cross(normal, tangent.xyz) * w` and
//! points the way a normal map's green channel does. Files whose UV origin is the top-left corner
//! (glTF) must be converted with `v = 1 - v` before they come here (relief-io does this).
//!
//! Normals are used as given and should be unit length (glTF requires it). Every tangent is
//! perpendicular to its corner's normal (within 1e-5 of the plane). MikkTSpace projects each
//! corner's tangent onto the normal's plane and then averages, and its answer is kept bit for bit
//! wherever it is on that plane; it leaves it in three places, and there [`Method::MikkTSpace`]
//! lays it back (projects again and renormalises): where the projected tangents around a vertex
//! nearly cancel (their rounding then outweighs the sum; 0.016 degrees off in a random soup), at
//! the lone corner of a quad whose other half is degenerate (it copies a neighbour's frame, whose
//! normal may differ; 7.5 degrees off in a random grid), and where a normal is not unit length.
//! There, and only there, the result differs from the reference's by the reference's own angle
//! to the plane.
//!
//! # Against the C original
//! The C original (and `bevy_mikktspace`, unless its `corrected-edge-sorting` feature is on)
//! sorts the mesh's edges with a quicksort that leaves the edges whose lower welded vertex comes
//! last out of order (mmikk/MikkTSpace issue 5), so some of them miss their partner and a group
//! at that one vertex may split. This crate pairs every edge as the algorithm means to: the
//! triangles on an edge pair in triangle order, each with the first later one that runs the edge
//! the other way and is not yet paired, so on an edge shared by three or more triangles some stay
//! unpaired, as in the reference. Everywhere but at that last vertex the result is the C
//! original's; the tests show it by giving the reference a far-away guard triangle that takes
//! the last place.
//!
//! # Fallbacks
//! Where MikkTSpace gives no usable frame (a zero-UV-area or collinear triangle with no good
//! neighbour, a sliver whose corner angles are zero), this crate returns a *fallback*: the world
//! axis least aligned with the normal (+X, or +Y when the normal is within about 25 degrees of
//! ±X), made perpendicular to the normal and normalised, with `w = +1`; for a zero normal it is
//! (1, 0, 0, +1). A fallback tangent is always finite, unit length and perpendicular to the
//! normal; [`Tangents::fallback_corners`] says how many face corners got one.
//!
//! # Example
//! ```
//! use relief_tangent::{shapes, Method};
//! let mesh = shapes::uv_sphere(16, 8);
//! let split = relief_tangent::tangent_mesh(&mesh, Method::MikkTSpace).unwrap();
//! assert_eq!(split.tangents.len(), split.mesh.positions.len());
//! assert_eq!(split.fallback_corners, 0);
//! ```
#![deny(missing_docs)]

pub mod curvature;
mod fast;
mod mikktspace;
pub mod shapes;

use glam::Vec3;

/// How the faces of a [`Mesh`] are laid out in [`Mesh::indices`].
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Faces {
    /// Every three indices are one triangle.
    #[default]
    Triangles,
    /// Every four indices are one quad (split by MikkTSpace's rule, see [`Mesh::triangulated`]).
    Quads,
    /// One entry per face, each 3 (triangle) or 4 (quad); the indices follow in that order.
    Mixed(Vec<u8>),
}

/// An indexed mesh of triangles and quads with one normal and one UV per vertex.
///
/// Corner `k` of the mesh is `indices[k]`; faces take their corners in order (see [`Faces`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals, unit length, one per position.
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates, one per position, in relief's convention (v up).
    pub uvs: Vec<[f32; 2]>,
    /// Vertex indices of the face corners, faces one after another.
    pub indices: Vec<u32>,
    /// How `indices` divides into faces.
    pub faces: Faces,
}

/// Which tangent algorithm to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// MikkTSpace, exactly: the frames bakers use. Splits vertices where one vertex gets two frames.
    #[default]
    MikkTSpace,
    /// Per-vertex accumulation plus Gram-Schmidt; no splitting, so not exact at UV seams.
    Fast,
}

/// Why a mesh cannot be given tangents.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TangentError {
    /// The attribute arrays have different lengths.
    #[error("mesh has {positions} positions but {normals} normals and {uvs} UVs")]
    LengthMismatch {
        /// Number of positions.
        positions: usize,
        /// Number of normals.
        normals: usize,
        /// Number of UVs.
        uvs: usize,
    },
    /// An index points past the last vertex.
    #[error("index {index} at corner {corner} is out of range ({vertices} vertices)")]
    IndexOutOfRange {
        /// The corner (position in `indices`).
        corner: usize,
        /// The index found there.
        index: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// The number of indices does not match the face layout.
    #[error("{indices} indices do not make whole faces ({expected} expected)")]
    IndexCount {
        /// Number of indices given.
        indices: usize,
        /// Number the face layout needs.
        expected: usize,
    },
    /// A face that is neither a triangle nor a quad.
    #[error("face {face} has {size} corners; only triangles and quads are supported")]
    FaceSize {
        /// The face.
        face: usize,
        /// Its corner count.
        size: u8,
    },
    /// A NaN or infinite value in an attribute.
    #[error("vertex {vertex} has a non-finite {attribute}")]
    NonFinite {
        /// "position", "normal" or "uv".
        attribute: &'static str,
        /// The vertex.
        vertex: usize,
    },
    /// More vertices than 32-bit indices can address.
    #[error("mesh is too large ({0} vertices)")]
    TooLarge(usize),
}

/// Tangents per face corner, as the algorithm produced them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tangents {
    /// One `[x, y, z, w]` per corner (parallel to [`Mesh::indices`]): xyz unit length and
    /// perpendicular to the corner's normal, `w` = +1 or -1, the handedness (bitangent =
    /// `cross(normal, xyz) * w`).
    pub corners: Vec<[f32; 4]>,
    /// How many corners got the documented fallback because the algorithm gave no frame.
    pub fallback_corners: usize,
}

/// A mesh re-indexed so every vertex has one tangent: vertices split where corners disagree.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SplitMesh {
    /// The re-indexed mesh (same faces and layout; vertices `0..n` are the input's, extra copies
    /// follow).
    pub mesh: Mesh,
    /// One tangent per vertex of [`SplitMesh::mesh`].
    pub tangents: Vec<[f32; 4]>,
    /// For every vertex of [`SplitMesh::mesh`], the input vertex it copies (identity for the first
    /// `n`); use it to split any other attribute the same way.
    pub source: Vec<u32>,
    /// How many corners fell back (see [`Tangents::fallback_corners`]).
    pub fallback_corners: usize,
}

impl Mesh {
    /// Number of faces.
    pub fn face_count(&self) -> usize {
        match &self.faces {
            Faces::Triangles => self.indices.len() / 3,
            Faces::Quads => self.indices.len() / 4,
            Faces::Mixed(sizes) => sizes.len(),
        }
    }

    /// Checks lengths, face sizes, index ranges and finiteness.
    pub fn validate(&self) -> Result<(), TangentError> {
        let n = self.positions.len();
        if self.normals.len() != n || self.uvs.len() != n {
            return Err(TangentError::LengthMismatch {
                positions: n,
                normals: self.normals.len(),
                uvs: self.uvs.len(),
            });
        }
        if n > u32::MAX as usize {
            return Err(TangentError::TooLarge(n));
        }
        let expected = match &self.faces {
            Faces::Triangles => self.indices.len().div_ceil(3) * 3,
            Faces::Quads => self.indices.len().div_ceil(4) * 4,
            Faces::Mixed(sizes) => {
                let mut sum = 0usize;
                for (face, &size) in sizes.iter().enumerate() {
                    if size != 3 && size != 4 {
                        return Err(TangentError::FaceSize { face, size });
                    }
                    sum += size as usize;
                }
                sum
            }
        };
        if expected != self.indices.len() {
            return Err(TangentError::IndexCount {
                indices: self.indices.len(),
                expected,
            });
        }
        // The fast scan first (a maximum, which vectorises), the position only on failure.
        let max = self.indices.iter().fold(0u32, |m, &i| m.max(i));
        if let Some((corner, &index)) = (max as usize >= n)
            .then(|| self.indices.iter().enumerate().find(|(_, i)| **i as usize >= n))
            .flatten()
        {
            return Err(TangentError::IndexOutOfRange {
                corner,
                index,
                vertices: n,
            });
        }
        // Likewise: whether all are finite, without early exits (so it vectorises), then where.
        let finite = |a: &[f32]| a.iter().fold(true, |ok, x| ok & x.is_finite());
        if finite(self.positions.as_flattened())
            && finite(self.normals.as_flattened())
            && finite(self.uvs.as_flattened())
        {
            return Ok(());
        }
        let bad3 = |v: &[f32; 3]| !(v[0].is_finite() && v[1].is_finite() && v[2].is_finite());
        if let Some(vertex) = self.positions.iter().position(bad3) {
            return Err(TangentError::NonFinite {
                attribute: "position",
                vertex,
            });
        }
        if let Some(vertex) = self.normals.iter().position(bad3) {
            return Err(TangentError::NonFinite {
                attribute: "normal",
                vertex,
            });
        }
        if let Some(vertex) = self
            .uvs
            .iter()
            .position(|v| !(v[0].is_finite() && v[1].is_finite()))
        {
            return Err(TangentError::NonFinite {
                attribute: "uv",
                vertex,
            });
        }
        Ok(())
    }

    /// Calls `f(face, first_corner, size)` for every face.
    fn for_each_face(&self, mut f: impl FnMut(usize, usize, usize)) {
        match &self.faces {
            Faces::Triangles => (0..self.indices.len() / 3).for_each(|i| f(i, 3 * i, 3)),
            Faces::Quads => (0..self.indices.len() / 4).for_each(|i| f(i, 4 * i, 4)),
            Faces::Mixed(sizes) => {
                let mut start = 0;
                for (i, &s) in sizes.iter().enumerate() {
                    f(i, start, s as usize);
                    start += s as usize;
                }
            }
        }
    }

    /// The faces as triangles, quads split along the diagonal MikkTSpace uses (the shorter UV
    /// diagonal; on a tie, the shorter position diagonal). Render with these triangles, or the
    /// interpolated frames will not match the baker's. The mesh must be valid.
    pub fn triangulated(&self) -> Vec<u32> {
        let mut out = Vec::with_capacity(self.indices.len() * 3 / 2);
        self.for_each_face(|_, start, size| {
            let c = &self.indices[start..start + size];
            if size == 3 {
                out.extend_from_slice(c);
            } else {
                for half in mikktspace::quad_halves(self, c) {
                    out.extend(half.iter().map(|&k| c[k as usize]));
                }
            }
        });
        out
    }
}

/// Computes tangents per face corner with `method`.
pub fn generate(mesh: &Mesh, method: Method) -> Result<Tangents, TangentError> {
    mesh.validate()?;
    let (mut corners, known_usable) = match method {
        Method::MikkTSpace => mikktspace::generate(mesh),
        Method::Fast => (fast::generate(mesh), false),
    };
    // w = 0 marks a corner the algorithm gave no frame.
    let fall_back = |corners: &mut [[f32; 4]], indices: &[u32]| -> usize {
        // Almost every block is all usable: checked without early exits first (it vectorises).
        if corners.iter().fold(true, |ok, t| ok & usable(*t)) {
            return 0;
        }
        let mut count = 0;
        for (t, &v) in corners.iter_mut().zip(indices) {
            if !usable(*t) {
                *t = fallback_tangent_v(Vec3::from(mesh.normals[v as usize]));
                count += 1;
            }
        }
        count
    };
    let fallback_corners = if known_usable {
        0
    } else if corners.len() >= 1 << 16 {
        use rayon::prelude::*;
        const CHUNK: usize = 1 << 14;
        corners
            .par_chunks_mut(CHUNK)
            .zip(mesh.indices.par_chunks(CHUNK))
            .map(|(c, i)| fall_back(c, i))
            .sum()
    } else {
        fall_back(&mut corners, &mesh.indices)
    };
    Ok(Tangents {
        corners,
        fallback_corners,
    })
}

/// Computes tangents with `method` and splits vertices where corners disagree.
pub fn tangent_mesh(mesh: &Mesh, method: Method) -> Result<SplitMesh, TangentError> {
    let t = generate(mesh, method)?;
    Ok(split(mesh, &t))
}

/// Whether a produced tangent is usable as it is: finite, unit length, w = ±1 (a NaN or
/// infinite component fails the length test).
#[inline(always)]
pub(crate) fn usable(t: [f32; 4]) -> bool {
    let v = Vec3::new(t[0], t[1], t[2]);
    ((v.length_squared() - 1.0).abs() < 1e-3) & ((t[3] == 1.0) | (t[3] == -1.0))
}

/// `t` (unit length, or zero) laid on the plane of the normal `n`: returned bit for bit when it
/// is within 1e-5 of the plane (where the reference's answer is a frame, it stands), else
/// projected again, at most twice (the second pass removes what rounding left of the first),
/// and renormalised. Zero where no direction is left (the caller then falls back). A zero
/// normal has no plane: `t` stands.
#[inline(always)]
pub(crate) fn onto_plane(t: Vec3, n: Vec3) -> Vec3 {
    let d = t.dot(n);
    if d * d <= 1e-10 * n.length_squared() {
        return t;
    }
    project_again(t, n)
}

#[cold]
#[inline(never)]
fn project_again(mut t: Vec3, n: Vec3) -> Vec3 {
    let nn = n.length_squared();
    for _ in 0..2 {
        t -= n * (t.dot(n) / nn);
        let len = t.length();
        if !(len > 1e-6) || !len.is_finite() {
            return Vec3::ZERO;
        }
        t /= len;
        let d = t.dot(n);
        if d * d <= 1e-10 * nn {
            return t;
        }
    }
    Vec3::ZERO
}

/// The documented fallback frame for normal `n`: the world axis least aligned with it, made
/// perpendicular to it, w = +1.
pub fn fallback_tangent(n: [f32; 3]) -> [f32; 4] {
    fallback_tangent_v(Vec3::from(n))
}

fn fallback_tangent_v(n: Vec3) -> [f32; 4] {
    let len = n.length();
    if !(len > 1e-20) || !len.is_finite() {
        return [1.0, 0.0, 0.0, 1.0];
    }
    let n = n / len;
    let axis = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let t = (axis - n * n.dot(axis)).normalize();
    [t.x, t.y, t.z, 1.0]
}

/// Splits the vertices of `mesh` so every vertex has one tangent from `tangents`.
///
/// The first `n` vertices keep their place and take the tangent of their first corner; each
/// further frame of the same vertex becomes a new vertex at the end. A vertex no corner uses gets
/// the fallback tangent.
pub fn split(mesh: &Mesh, tangents: &Tangents) -> SplitMesh {
    let n = mesh.positions.len();
    const NONE: u32 = u32::MAX;
    let mut out_tangents: Vec<[f32; 4]> = vec![[0.0; 4]; n];
    let mut used = vec![false; n];
    // Chain of extra copies per vertex, so lookups need no allocation per vertex.
    let mut next_copy: Vec<u32> = vec![NONE; n];
    let mut source: Vec<u32> = (0..n as u32).collect();
    let mut indices = Vec::with_capacity(mesh.indices.len());
    let same = |a: &[f32; 4], b: &[f32; 4]| a.map(f32::to_bits) == b.map(f32::to_bits);
    for (k, &v) in mesh.indices.iter().enumerate() {
        let t = tangents.corners[k];
        let vi = v as usize;
        if !used[vi] {
            used[vi] = true;
            out_tangents[vi] = t;
            indices.push(v);
            continue;
        }
        let mut cur = v;
        loop {
            if same(&out_tangents[cur as usize], &t) {
                indices.push(cur);
                break;
            }
            let nx = next_copy[cur as usize];
            if nx == NONE {
                let new = out_tangents.len() as u32;
                out_tangents.push(t);
                next_copy.push(NONE);
                source.push(v);
                next_copy[cur as usize] = new;
                indices.push(new);
                break;
            }
            cur = nx;
        }
    }
    for i in 0..n {
        if !used[i] {
            out_tangents[i] = fallback_tangent(mesh.normals[i]);
        }
    }
    let pick = |src: &[[f32; 3]]| source.iter().map(|&s| src[s as usize]).collect::<Vec<_>>();
    let out_mesh = Mesh {
        positions: pick(&mesh.positions),
        normals: pick(&mesh.normals),
        uvs: source.iter().map(|&s| mesh.uvs[s as usize]).collect(),
        indices,
        faces: mesh.faces.clone(),
    };
    SplitMesh {
        mesh: out_mesh,
        tangents: out_tangents,
        source,
        fallback_corners: tangents.fallback_corners,
    }
}

#[cfg(test)]
mod tests;
