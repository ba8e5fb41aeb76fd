//! The mesh a mesh bake runs on: a scene's mesh as one [`SplitMesh`] in its object frame, the
//! same triangles and MikkTSpace frames the renderer draws (built-in shapes at the renderer's
//! resolution; a glTF file's primitives placed where its nodes put them, with the file's own
//! tangents or MikkTSpace's), its UVs scaled by the material's `uv_scale`.
//!
//! A plane is the flat bake's own case (the stage bakes are exact there), so scenes on a plane
//! keep their flat bakes; every other mesh gets its horizon maps baked on the mesh
//! (relief-bake).

use glam::{Mat3, Mat4, Vec3};
use relief_tangent::{Faces, Method, SplitMesh};

use crate::bake::BakeError;
use crate::{MeshSource, Primitive};

/// Whether a scene on `mesh` bakes its horizon maps on the mesh (everything but the plane).
#[must_use]
pub fn bakes_on_mesh(mesh: &MeshSource) -> bool {
    !matches!(mesh, MeshSource::Primitive(Primitive::Plane))
}

/// The built-in shapes as the renderer draws them (relief-scene's `render::meshes`).
fn primitive(p: Primitive) -> relief_tangent::Mesh {
    use relief_tangent::shapes;
    match p {
        Primitive::Sphere => shapes::uv_sphere(64, 32),
        Primitive::Plane => shapes::plane(1, 1),
        Primitive::Cube => shapes::cube(),
        Primitive::Torus => shapes::torus(64, 32, false),
    }
}

/// `mesh` as one split mesh with its UVs scaled by `uv_scale` (see the module docs).
///
/// # Errors
/// [`BakeError::Gltf`] when the file cannot be read, [`BakeError::Tangent`] when a part is not a
/// valid mesh.
pub fn split_mesh(mesh: &MeshSource, uv_scale: f32) -> Result<SplitMesh, BakeError> {
    let mut out = match mesh {
        MeshSource::Primitive(p) => relief_tangent::tangent_mesh(&primitive(*p), Method::MikkTSpace)?,
        MeshSource::Gltf { path, info } => {
            let file = relief_io::gltf::GltfFile::read(path)?;
            let instances = file.mesh_instances()?;
            let mut all = SplitMesh { mesh: relief_tangent::Mesh { faces: Faces::Triangles, ..Default::default() }, ..Default::default() };
            for p in &info.primitives {
                let placed: Vec<Mat4> = instances.iter().filter(|i| i.mesh == p.mesh).map(|i| i.transform).collect();
                if placed.is_empty() {
                    continue;
                }
                let (m, source) = file.primitive_mesh(p.mesh, p.primitive)?;
                let part = match file.primitive_tangents(p.mesh, p.primitive)? {
                    Some(t) if source.iter().all(|&k| (k as usize) < t.len()) => {
                        m.validate()?;
                        let n = m.positions.len() as u32;
                        SplitMesh { tangents: source.iter().map(|&k| t[k as usize]).collect(), mesh: m, source: (0..n).collect(), fallback_corners: 0 }
                    }
                    _ => relief_tangent::tangent_mesh(&m, Method::MikkTSpace)?,
                };
                for t in placed {
                    append(&mut all, &part, t);
                }
            }
            all
        }
    };
    if uv_scale != 1.0 {
        for uv in &mut out.mesh.uvs {
            *uv = uv.map(|c| c * uv_scale);
        }
    }
    Ok(out)
}

/// Appends `part` placed by `t` (normals by its inverse transpose, tangents by its linear part).
fn append(all: &mut SplitMesh, part: &SplitMesh, t: Mat4) {
    let base = all.mesh.positions.len() as u32;
    let linear = Mat3::from_mat4(t);
    let normal = linear.inverse().transpose();
    let flip = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
    let m = &part.mesh;
    for k in 0..m.positions.len() {
        all.mesh.positions.push(t.transform_point3(Vec3::from(m.positions[k])).to_array());
        all.mesh.normals.push((normal * Vec3::from(m.normals[k])).normalize_or_zero().to_array());
        all.mesh.uvs.push(m.uvs[k]);
        let tan = part.tangents[k];
        let xyz = (linear * Vec3::new(tan[0], tan[1], tan[2])).normalize_or_zero();
        all.tangents.push([xyz.x, xyz.y, xyz.z, tan[3] * flip]);
        all.source.push(base + k as u32);
    }
    all.mesh.indices.extend(m.triangulated().iter().map(|&i| i + base));
    all.fallback_corners += part.fallback_corners;
}
