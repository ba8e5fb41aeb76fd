//! Triangle meshes with UVs, normals and tangents, and the built-in shapes.

use glam::{Vec2, Vec3, Vec4};

use crate::RenderError;

/// One vertex as the GPU reads it: position, normal, tangent (`w` = handedness, ±1) and UV.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Unit tangent along `+u`, and in `w` the sign that makes `cross(N, T) * w` the bitangent
    /// along `+v`.
    pub tangent: [f32; 4],
    /// Texture coordinate, `v` up (relief's convention).
    pub uv: [f32; 2],
    /// The surface's curvature at the vertex for curved relief mapping: it lies `q[0] du^2 +
    /// q[1] dv^2` below the vertex's tangent plane at a UV offset `(du, dv)`, in object units
    /// ([`relief_tangent::curvature::vertex_quadrics`]). Zero on a plane.
    pub quadric: [f32; 2],
}

/// The optional per-vertex attributes, as the second vertex buffer holds them (only meshes that
/// have a vertex colour or a second UV set carry one; the others read one default element).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct VertexExtra {
    /// Linear RGBA, multiplying the base colour (1 where the mesh has no colours).
    pub color: [f32; 4],
    /// The second UV set, `v` up (0 where the mesh has none).
    pub uv1: [f32; 2],
}

impl VertexExtra {
    /// What a mesh without the attributes reads.
    pub(crate) const DEFAULT: VertexExtra = VertexExtra { color: [1.0; 4], uv1: [0.0; 2] };
}

/// An indexed triangle mesh as the renderer draws it: one vertex list with tangents, triangles
/// only (counter-clockwise front faces), and optionally vertex colours and a second UV set.
/// Uploaded, it is a [`crate::GpuMesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct DrawMesh {
    vertices: Vec<Vertex>,
    indices: Vec<u32>,
    colors: Option<Vec<[f32; 4]>>,
    second_uvs: Option<Vec<[f32; 2]>>,
}

impl DrawMesh {
    /// Checks and wraps vertices and triangle indices.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for no triangles, an index count not a multiple of 3, an index
    /// out of range, or a non-finite attribute.
    pub fn new(vertices: Vec<Vertex>, indices: Vec<u32>) -> Result<Self, RenderError> {
        if indices.is_empty() || !indices.len().is_multiple_of(3) {
            return Err(RenderError::invalid("mesh", format!("{} indices is not a whole number of triangles", indices.len())));
        }
        if let Some(i) = indices.iter().find(|&&i| i as usize >= vertices.len()) {
            return Err(RenderError::invalid("mesh", format!("index {i} but only {} vertices", vertices.len())));
        }
        let finite = |v: &Vertex| {
            v.position.iter().chain(&v.normal).chain(&v.tangent).chain(&v.uv).chain(&v.quadric).all(|x| x.is_finite())
        };
        if let Some(k) = vertices.iter().position(|v| !finite(v)) {
            return Err(RenderError::invalid("mesh", format!("vertex {k} is not finite")));
        }
        Ok(Self { vertices, indices, colors: None, second_uvs: None })
    }

    /// The mesh with vertex colours (linear RGBA, one per vertex, glTF's `COLOR_0`): they
    /// multiply the material's base colour and its alpha.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a count other than the vertex count or a colour that is not
    /// finite.
    pub fn with_colors(mut self, colors: Vec<[f32; 4]>) -> Result<Self, RenderError> {
        self.check_per_vertex(&colors, "colour", "colours")?;
        self.colors = Some(colors);
        Ok(self)
    }

    /// The mesh with a second UV set (relief's convention, `v` up; one per vertex), which
    /// textures on UV set 1 read.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a count other than the vertex count or a UV that is not
    /// finite.
    pub fn with_second_uvs(mut self, uvs: Vec<[f32; 2]>) -> Result<Self, RenderError> {
        self.check_per_vertex(&uvs, "second UV", "second UVs")?;
        self.second_uvs = Some(uvs);
        Ok(self)
    }

    /// An extra vertex attribute must have one finite value per vertex (`one` and `many` name
    /// it in messages).
    fn check_per_vertex<const N: usize>(&self, values: &[[f32; N]], one: &str, many: &str) -> Result<(), RenderError> {
        if values.len() != self.vertices.len() {
            return Err(RenderError::invalid("mesh", format!("{} {many} for {} vertices", values.len(), self.vertices.len())));
        }
        if let Some(k) = values.iter().position(|c| !c.iter().all(|x| x.is_finite())) {
            return Err(RenderError::invalid("mesh", format!("{one} {k} is not finite")));
        }
        Ok(())
    }

    /// The same mesh with every triangle's winding reversed: for a mirroring model matrix
    /// (negative determinant), under which glTF's front faces turn clockwise on screen while the
    /// renderer takes counter-clockwise ones as front faces (culling, `doubleSided`'s back faces).
    #[must_use]
    pub fn with_winding_reversed(mut self) -> Self {
        self.indices.chunks_exact_mut(3).for_each(|t| t.swap(1, 2));
        self
    }

    /// The vertex colours, if the mesh has them.
    #[must_use]
    pub fn colors(&self) -> Option<&[[f32; 4]]> {
        self.colors.as_deref()
    }

    /// The second UV set, if the mesh has one.
    #[must_use]
    pub fn second_uvs(&self) -> Option<&[[f32; 2]]> {
        self.second_uvs.as_deref()
    }

    /// The second vertex buffer's elements: `None` for a mesh with neither colours nor a second
    /// UV set (it reads one default element instead).
    pub(crate) fn extras(&self) -> Option<Vec<VertexExtra>> {
        if self.colors.is_none() && self.second_uvs.is_none() {
            return None;
        }
        Some(
            (0..self.vertices.len())
                .map(|k| VertexExtra {
                    color: self.colors.as_ref().map_or(VertexExtra::DEFAULT.color, |c| c[k]),
                    uv1: self.second_uvs.as_ref().map_or(VertexExtra::DEFAULT.uv1, |u| u[k]),
                })
                .collect(),
        )
    }

    /// The centre of the vertices' bounding box (the origin for a mesh without finite ones).
    pub(crate) fn bounds_centre(&self) -> Vec3 {
        let (lo, hi) = self.vertices.iter().fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), v| {
            let p = Vec3::from_array(v.position);
            (lo.min(p), hi.max(p))
        });
        if lo.cmple(hi).all() { (lo + hi) * 0.5 } else { Vec3::ZERO }
    }

    /// Builds a mesh from separate attribute arrays (glTF style). Tangents are `[x, y, z, w]`.
    ///
    /// # Errors
    /// As [`DrawMesh::new`], and when the arrays differ in length.
    pub fn from_attributes(
        positions: &[Vec3],
        normals: &[Vec3],
        tangents: &[Vec4],
        uvs: &[Vec2],
        indices: Vec<u32>,
    ) -> Result<Self, RenderError> {
        let n = positions.len();
        if normals.len() != n || tangents.len() != n || uvs.len() != n {
            return Err(RenderError::invalid("mesh", "attribute arrays differ in length"));
        }
        let vertices = (0..n)
            .map(|k| Vertex {
                position: positions[k].to_array(),
                normal: normals[k].to_array(),
                tangent: tangents[k].to_array(),
                uv: uvs[k].to_array(),
                quadric: [0.0; 2],
            })
            .collect();
        Self::new(vertices, indices)
    }

    /// The vertices.
    #[must_use]
    pub fn vertices(&self) -> &[Vertex] {
        &self.vertices
    }

    /// The triangle indices.
    #[must_use]
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Gives a relief-tangent mesh (triangles and quads, v up) MikkTSpace tangents, splitting
    /// vertices where the frames differ, and triangulates it the way MikkTSpace does (so the
    /// interpolated frames match a baker's).
    ///
    /// # Errors
    /// [`RenderError::Invalid`] when relief-tangent rejects the mesh.
    pub fn from_tangent_mesh(mesh: &relief_tangent::Mesh) -> Result<Self, RenderError> {
        Self::from_tangent_mesh_mapped(mesh).map(|(m, _)| m)
    }

    /// As [`DrawMesh::from_tangent_mesh`], with the vertex of `mesh` each vertex copies (to split
    /// other per-vertex attributes, such as colours or a second UV set, the same way).
    ///
    /// # Errors
    /// As [`DrawMesh::from_tangent_mesh`].
    pub fn from_tangent_mesh_mapped(mesh: &relief_tangent::Mesh) -> Result<(Self, Vec<u32>), RenderError> {
        let split = relief_tangent::tangent_mesh(mesh, relief_tangent::Method::MikkTSpace)
            .map_err(|e| RenderError::invalid("mesh", e.to_string()))?;
        Ok((Self::from_split(&split.mesh, &split.tangents)?, split.source))
    }

    /// Uses tangents given per vertex (glTF's `TANGENT`), triangulating quads as MikkTSpace does.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] when the counts differ or the mesh is invalid.
    pub fn from_tangent_mesh_with_tangents(mesh: &relief_tangent::Mesh, tangents: &[[f32; 4]]) -> Result<Self, RenderError> {
        mesh.validate().map_err(|e| RenderError::invalid("mesh", e.to_string()))?;
        Self::from_split(mesh, tangents)
    }

    /// Loads one primitive of a glTF file through relief-io (UVs converted to relief's `v` up).
    /// The file's own `TANGENT`s are used when it has them (glTF's bitangent `cross(N, T) * w`
    /// points up the image, which is relief's `+v`); otherwise MikkTSpace computes them.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] naming the file when it cannot be read or the primitive is not a
    /// usable triangle list.
    #[cfg(feature = "io")]
    pub fn from_gltf(path: &std::path::Path, mesh: usize, primitive: usize) -> Result<Self, RenderError> {
        let bad = |source| RenderError::Gltf { path: path.to_path_buf(), source };
        let file = relief_io::gltf::GltfFile::read(path).map_err(bad)?;
        let (m, source) = file.primitive_mesh(mesh, primitive).map_err(bad)?;
        match file.primitive_tangents(mesh, primitive).map_err(bad)? {
            Some(t) => {
                let per_vertex: Option<Vec<[f32; 4]>> = source.iter().map(|&k| t.get(k as usize).copied()).collect();
                let per_vertex = per_vertex.ok_or_else(|| {
                    RenderError::invalid("glTF mesh", format!("{}: TANGENT is shorter than the vertices", path.display()))
                })?;
                Self::from_tangent_mesh_with_tangents(&m, &per_vertex)
            }
            None => Self::from_tangent_mesh(&m),
        }
    }

    fn from_split(mesh: &relief_tangent::Mesh, tangents: &[[f32; 4]]) -> Result<Self, RenderError> {
        if tangents.len() != mesh.positions.len() {
            return Err(RenderError::invalid("mesh", "one tangent per vertex is needed"));
        }
        let quadrics = relief_tangent::curvature::vertex_quadrics(mesh);
        let vertices = (0..mesh.positions.len())
            .map(|k| Vertex {
                position: mesh.positions[k],
                normal: mesh.normals[k],
                tangent: tangents[k],
                uv: mesh.uvs[k],
                quadric: quadrics.get(k).copied().unwrap_or([0.0; 2]),
            })
            .collect();
        Self::new(vertices, mesh.triangulated())
    }

    fn shape(mesh: &relief_tangent::Mesh, scale: f32) -> Self {
        let mut m = Self::from_tangent_mesh(mesh).expect("relief-tangent's shapes are valid");
        for v in &mut m.vertices {
            v.position = v.position.map(|x| x * scale);
            // A drop per square UV unit grows with the size.
            v.quadric = v.quadric.map(|x| x * scale);
        }
        m
    }

    /// The lecture's sphere: radius 1 about the origin, poles on `±y`, `u` around (from `+x`
    /// towards `-z`), `v` from the south pole (0) to the north pole (1); MikkTSpace tangents.
    /// `segments` and `rings` are clamped to at least 3 and 2.
    #[must_use]
    pub fn uv_sphere(segments: u32, rings: u32) -> Self {
        Self::shape(&relief_tangent::shapes::uv_sphere(segments, rings), 1.0)
    }

    /// A square of side 2 in the `xy` plane facing `+z`, `u` along `+x`, `v` along `+y`: its
    /// tangent frame is the world frame.
    #[must_use]
    pub fn plane() -> Self {
        Self::shape(&relief_tangent::shapes::plane(1, 1), 2.0)
    }

    /// A cube of side 2 centred at the origin, each face carrying the whole UV square.
    #[must_use]
    pub fn cube() -> Self {
        Self::shape(&relief_tangent::shapes::cube(), 2.0)
    }

    /// A torus about the `y` axis, ring radius 1 and tube radius 0.35; `u` around the ring, `v`
    /// around the tube. With `mirrored`, the second half maps `u` back (`1 - u`), as artists
    /// mirror a texture over a symmetric model: MikkTSpace gives `w = -1` there.
    #[must_use]
    pub fn torus(segments: u32, sides: u32, mirrored: bool) -> Self {
        Self::shape(&relief_tangent::shapes::torus(segments, sides, mirrored), 1.0)
    }

    /// A plane of side 2 (as [`DrawMesh::plane`]) whose left half (`x < 0`) mirrors the right half's
    /// UVs: `u` runs from 0 at the centre to 1 at both outer edges, so MikkTSpace gives the left
    /// half a tangent along `-x` with `w = -1`, which exercises the bitangent sign.
    #[must_use]
    pub fn mirrored_plane() -> Self {
        let mut m = relief_tangent::Mesh::default();
        for side in [1.0f32, -1.0] {
            let base = m.positions.len() as u32;
            for (u, v) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                m.positions.push([side * u, 2.0 * v - 1.0, 0.0]);
                m.normals.push([0.0, 0.0, 1.0]);
                m.uvs.push([u, v]);
            }
            // Counter-clockwise seen from +z on both halves.
            if side > 0.0 {
                m.indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
            } else {
                m.indices.extend_from_slice(&[base, base + 2, base + 1, base, base + 3, base + 2]);
            }
        }
        Self::shape(&m, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_frames(m: &DrawMesh) {
        for v in m.vertices() {
            let n = Vec3::from_array(v.normal);
            let t = Vec4::from_array(v.tangent);
            assert!((n.length() - 1.0).abs() < 1e-4, "normal {n}");
            assert!((t.truncate().length() - 1.0).abs() < 1e-4, "tangent {t}");
            assert!(n.dot(t.truncate()).abs() < 1e-4, "tangent not orthogonal: {n} {t}");
            assert!(t.w == 1.0 || t.w == -1.0);
        }
        for tri in m.indices().chunks_exact(3) {
            let p = |k: u32| Vec3::from_array(m.vertices()[k as usize].position);
            let geo = (p(tri[1]) - p(tri[0])).cross(p(tri[2]) - p(tri[0]));
            let nsum: Vec3 = tri.iter().map(|&k| Vec3::from_array(m.vertices()[k as usize].normal)).sum();
            assert!(geo.dot(nsum) > 0.0, "triangle {tri:?} is clockwise");
        }
    }

    /// The tangent must point along +u and the bitangent cross(N, T) * w along +v, measured from
    /// the triangles' own UV gradients.
    fn check_uv_alignment(m: &DrawMesh) {
        for tri in m.indices().chunks_exact(3) {
            let v = |k: u32| m.vertices()[k as usize];
            let (a, b, c) = (v(tri[0]), v(tri[1]), v(tri[2]));
            let (e1, e2) = (Vec3::from_array(b.position) - Vec3::from_array(a.position), Vec3::from_array(c.position) - Vec3::from_array(a.position));
            let (d1, d2) = (Vec2::from_array(b.uv) - Vec2::from_array(a.uv), Vec2::from_array(c.uv) - Vec2::from_array(a.uv));
            let det = d1.x * d2.y - d2.x * d1.y;
            if det.abs() < 1e-9 {
                continue;
            }
            let dpdu = (e1 * d2.y - e2 * d1.y) / det;
            let dpdv = (e2 * d1.x - e1 * d2.x) / det;
            let t = Vec4::from_array(a.tangent);
            let bt = Vec3::from_array(a.normal).cross(t.truncate()) * t.w;
            assert!(t.truncate().dot(dpdu) > 0.0, "tangent against +u");
            assert!(bt.dot(dpdv) > 0.0, "bitangent against +v");
        }
    }

    #[test]
    fn built_in_shapes_have_consistent_frames_and_winding() {
        for (name, m) in [
            ("sphere", DrawMesh::uv_sphere(24, 12)),
            ("plane", DrawMesh::plane()),
            ("mirrored", DrawMesh::mirrored_plane()),
            ("cube", DrawMesh::cube()),
            ("torus", DrawMesh::torus(24, 12, false)),
            ("mirrored torus", DrawMesh::torus(24, 12, true)),
        ] {
            assert!(!m.indices().is_empty(), "{name}");
            check_frames(&m);
            check_uv_alignment(&m);
        }
    }

    #[test]
    fn mirrored_plane_has_both_handednesses() {
        let m = DrawMesh::mirrored_plane();
        let ws: Vec<f32> = m.vertices().iter().map(|v| v.tangent[3]).collect();
        assert!(ws.contains(&1.0) && ws.contains(&-1.0));
    }

    #[test]
    fn rejects_bad_meshes() {
        let v = DrawMesh::plane().vertices().to_vec();
        assert!(DrawMesh::new(v.clone(), vec![0, 1]).is_err());
        assert!(DrawMesh::new(v.clone(), vec![0, 1, 99]).is_err());
        let mut bad = v.clone();
        bad[0].uv[0] = f32::NAN;
        assert!(DrawMesh::new(bad, vec![0, 1, 2]).is_err());
        assert!(DrawMesh::new(v, vec![0, 1, 2]).is_ok());
    }
}
