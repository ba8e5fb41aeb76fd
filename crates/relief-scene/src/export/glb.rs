//! The `.glb` beside an export's maps (`relief bake --gltf`): the scene's mesh as relief draws
//! it, tangents included, with a glTF material that shows the baked normal map, so that Blender,
//! three.js or an engine's importer opens what relief baked. The relief maps glTF has no slot
//! for (height, cones, horizons, AO) are listed in the material's `extras`, built from the
//! manifest's own entries.
//!
//! # What the file holds
//! * **Mesh**: every mesh the scene draws ([`crate::render::meshes`]: the built-in shape, or each
//!   placed primitive of the scene's glTF file; the material's `uv_scale` applied to the UVs),
//!   one primitive each, its object-to-world transform applied to the vertices (positions by the
//!   transform, normals by its inverse transpose, tangents by its linear part; a mirroring
//!   transform also reverses the winding and the tangents' `w`), so the file needs no node
//!   hierarchy and no node matrix that would have to decompose into TRS. Attributes `POSITION`
//!   (with its bounds), `NORMAL`, `TEXCOORD_0` (glTF's `v` down the image: relief-io converts)
//!   and `TANGENT`: the tangents relief draws with (MikkTSpace's, or the scene's glTF file's
//!   own where it has them), in glTF's convention (`bitangent = cross(normal, xyz) * w`, up the
//!   image: relief's `+v`). 32-bit indices.
//! * **Material** (`"relief"`): `baseColorFactor` the scene's albedo (linear RGB, alpha 1);
//!   `baseColorTexture` its albedo image, embedded as the 8-bit sRGB texels relief draws;
//!   `normalTexture` the baked normal map, embedded as linear 8-bit RGB, `+Y` as glTF requires
//!   (the texels of the export's `normal.png` when that is `+Y`), `scale` 1;
//!   `metallicFactor` 0 and `roughnessFactor` [`roughness_from_shininess`] of the Blinn-Phong
//!   exponent. Every texture samples with the material's edge rule as wrap mode (repeat,
//!   clamp-to-edge, mirrored-repeat) in both directions.
//! * **`extras`** of the material: `{"relief": {...}}` with relief's own reading keys
//!   (`height_map`: the exported height file where there is one, `amplitude`, `depth` false:
//!   what relief-io's `GltfMaterial` reads back for parallax), then
//!   `manifest` (the manifest's file name), `technique`, and the manifest's own `conventions`,
//!   `render` and `files` serialised
//!   as they are in the manifest (file names relative to the manifest's folder, which is the
//!   `.glb`'s), plus `blinn_phong` (`specular`, `shininess`: relief's own shading, which glTF's
//!   core material cannot state).
//!
//! The textures glTF's material shows are embedded, so the `.glb` opens alone (a viewer that is
//! handed one file, a drag and drop); the maps listed in `extras` are the files beside it.

use std::path::Path;

use glam::{Mat3, Mat4, Vec3};
use relief_field::Edge;
use relief_io::gltf::{GltfFile, ImageSource, PrimitiveSpec, json};
use relief_normal::NormalMap;
use relief_render::{DrawMesh, Material};
use relief_tangent::{Faces, Mesh};

use super::Manifest;
use crate::bake::Baked;
use crate::plan::SceneMaps;
use crate::{Scene, SceneError};

/// The `.glb`'s file name inside the output folder.
pub const GLB: &str = "model.glb";

/// glTF's `roughnessFactor` for a Blinn-Phong exponent: `(2 / (shininess + 2))^(1/4)`.
///
/// Blinn-Phong's exponent `s` and Beckmann's slope width `m` describe nearly the same highlight
/// when `s = 2 / m^2 - 2` (Walter et al. 2007, "Microfacet models for refraction", the
/// Phong-Beckmann correspondence), and GGX's width `alpha` is close to Beckmann's `m` for the
/// same highlight; glTF's BRDF takes `alpha = roughness^2`. So `alpha = sqrt(2 / (s + 2))` and
/// `roughness = sqrt(alpha)`: relief's default exponent 32 gives 0.49. A negative or NaN exponent
/// counts as 0 (roughness 1); an infinite one gives 0.
#[must_use]
pub fn roughness_from_shininess(shininess: f32) -> f32 {
    (2.0 / (shininess.max(0.0) + 2.0)).sqrt().sqrt()
}

/// Whether scene `index` of `plan` can have a `.glb` in `dir` (a baked normal map for its
/// material), checked before anything is baked or written.
///
/// # Errors
/// [`SceneError::Conflict`] naming the `.glb` when the plan bakes no normal map (technique
/// `none`, or the scene supplies its own map).
pub fn check_gltf(scene: &Scene, plan: &crate::Plan, index: usize, dir: &Path) -> Result<(), SceneError> {
    check(scene, &plan.scenes.get(index).copied().unwrap_or_default(), &dir.join(GLB))
}

fn check(scene: &Scene, maps: &SceneMaps, path: &Path) -> Result<(), SceneError> {
    if maps.normal.is_some() {
        return Ok(());
    }
    let why = if scene.material.normal_map.is_some() {
        "the scene supplies its own normal map, and a glTF export shows the baked one (remove `normal_map`)"
    } else {
        "technique `none` bakes no normal map (choose `normal` or a parallax technique)"
    };
    Err(SceneError::Conflict { message: format!("{}: {why}", path.display()) })
}

/// What the `.glb` is made of, gathered before the export writes anything, so that a scene that
/// cannot give one fails with nothing written.
pub(super) struct Glb {
    /// One primitive per drawn mesh, in world space, with its tangents.
    prims: Vec<(Mesh, Vec<[f32; 4]>)>,
    /// What relief draws the scene with (albedo, its map, Blinn-Phong, edge rule).
    material: Material,
}

fn write_error(path: &Path, source: impl Into<crate::Cause>) -> SceneError {
    SceneError::Write { path: path.to_path_buf(), source: source.into() }
}

impl Glb {
    /// The mesh and material of `scene` as the export's plan `maps` and `baked` give them;
    /// `path` is the `.glb` (for messages).
    ///
    /// # Errors
    /// [`SceneError::Conflict`] when the plan bakes no normal map (technique `none`, or the
    /// scene supplies its own map); [`SceneError::Write`] naming `path` when a mesh cannot be
    /// loaded or placed, or the albedo image cannot be read.
    pub(super) fn gather(scene: &Scene, maps: &SceneMaps, baked: &Baked, path: &Path) -> Result<Glb, SceneError> {
        check(scene, maps, path)?;
        let meshes = crate::render::meshes(scene).map_err(|e| write_error(path, e))?;
        let material = crate::render::material(scene, maps, baked).map_err(|e| write_error(path, e))?;
        let prims = meshes
            .iter()
            .enumerate()
            .map(|(i, (m, t))| placed(m, *t).map_err(|why| write_error(path, format!("mesh {i}: {why}"))))
            .collect::<Result<_, _>>()?;
        Ok(Glb { prims, material })
    }

    /// Writes the file to `path` (atomically), the material's normal texture `normal` (the
    /// export's own normal map), the `extras` from `manifest`.
    ///
    /// # Errors
    /// [`SceneError::Write`] naming `path`.
    pub(super) fn write(&self, manifest: &Manifest, normal: &NormalMap, path: &Path) -> Result<(), SceneError> {
        let bad = |e: relief_io::gltf::GltfError| write_error(path, e);
        let specs: Vec<PrimitiveSpec> = self
            .prims
            .iter()
            .map(|(m, t)| PrimitiveSpec { normal_texture: false, tangents: Some(t), ..PrimitiveSpec::new(m) })
            .collect();
        let mut f = GltfFile::from_primitives(&specs);
        let m = &self.material;
        let wrap = match m.edge {
            Edge::Wrap => json::texture::WrappingMode::Repeat,
            Edge::Clamp => json::texture::WrappingMode::ClampToEdge,
            Edge::Mirror => json::texture::WrappingMode::MirroredRepeat,
        };
        let normal_image = ImageSource::Embedded { width: normal.width(), height: normal.height(), texels: normal_texels(normal) };
        let normal_texture = f.add_texture(normal_image, Some((wrap, wrap))).map_err(|e| write_error(path, e))?;
        let base_texture = match &m.albedo_map {
            Some(c) => {
                let (width, height) = c.size();
                let image = ImageSource::Embedded { width, height, texels: c.texels().to_vec() };
                Some(f.add_texture(image, Some((wrap, wrap))).map_err(|e| write_error(path, e))?)
            }
            None => None,
        };
        let index = |i: usize| json::Index::new(i as u32);
        let material = f.add_material(json::Material {
            name: Some("relief".into()),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor([m.albedo.x, m.albedo.y, m.albedo.z, 1.0]),
                base_color_texture: base_texture.map(|t| json::texture::Info {
                    index: index(t),
                    tex_coord: 0,
                    extensions: None,
                    extras: Default::default(),
                }),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(roughness_from_shininess(m.shininess)),
                ..Default::default()
            },
            normal_texture: Some(json::material::NormalTexture {
                index: index(normal_texture),
                scale: 1.0,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            ..Default::default()
        });
        let extras = extras(manifest, m).map_err(|e| write_error(path, e))?;
        f.set_material_extras(material, &extras).map_err(bad)?;
        for p in 0..self.prims.len() {
            f.set_material(0, p, Some(material));
        }
        f.write(path).map_err(bad)
    }
}

/// The material's `extras`: the manifest's own data, and relief's shading.
fn extras(manifest: &Manifest, m: &Material) -> Result<json::Value, serde_json::Error> {
    #[derive(serde::Serialize)]
    struct BlinnPhong {
        specular: f32,
        shininess: f32,
    }
    #[derive(serde::Serialize)]
    struct Relief<'a> {
        #[serde(skip_serializing_if = "Option::is_none")]
        height_map: Option<&'a str>,
        #[serde(skip_serializing_if = "Option::is_none")]
        amplitude: Option<f32>,
        depth: bool,
        manifest: &'a str,
        generator: &'a str,
        technique: &'a str,
        conventions: &'a super::Conventions,
        #[serde(skip_serializing_if = "Option::is_none")]
        render: Option<&'a super::RenderSettings>,
        files: &'a [super::FileEntry],
        blinn_phong: BlinnPhong,
    }
    #[derive(serde::Serialize)]
    struct Extras<'a> {
        relief: Relief<'a>,
    }
    let extras = Extras {
        relief: Relief {
            height_map: manifest.files.iter().find(|f| f.map == "height").map(|f| f.file.as_str()),
            amplitude: Some(manifest.conventions.amplitude),
            // The export's height file always stores heights (white = high).
            depth: false,
            manifest: super::MANIFEST,
            generator: &manifest.generator,
            technique: &manifest.technique,
            conventions: &manifest.conventions,
            render: manifest.render.as_ref(),
            files: &manifest.files,
            blinn_phong: BlinnPhong { specular: m.specular.x, shininess: m.shininess },
        },
    };
    // Through the text, so that each f32 reads as the manifest writes it (0.05, not the f64
    // 0.05000000074505806 a direct conversion gives).
    serde_json::from_str(&serde_json::to_string(&extras)?)
}

/// A normal map as `+Y` RGBA8 texels, row 0 at `v = 0`: `(n + 1) / 2` rounded to 8 bits, as
/// the export's `normal.png` (relief-io's 8-bit encoding).
fn normal_texels(n: &NormalMap) -> Vec<[u8; 4]> {
    let byte = |x: f32| ((x * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8;
    n.as_slice().iter().map(|v| [byte(v.x), byte(v.y), byte(v.z), 255]).collect()
}

/// One drawn mesh with its transform applied: a world-space mesh (triangles) and its tangents.
fn placed(draw: &DrawMesh, t: Mat4) -> Result<(Mesh, Vec<[f32; 4]>), String> {
    let lin = Mat3::from_mat4(t);
    let det = lin.determinant();
    if !det.is_finite() || det.abs() < 1e-20 || !t.is_finite() {
        return Err(format!("its transform is singular or not finite (determinant {det})"));
    }
    let normal_matrix = lin.inverse().transpose();
    // A mirroring transform turns the triangles' front faces away and the bitangent over.
    let mirror = if det < 0.0 { -1.0 } else { 1.0 };
    let mut mesh = Mesh { faces: Faces::Triangles, ..Mesh::default() };
    let mut tangents = Vec::with_capacity(draw.vertices().len());
    for v in draw.vertices() {
        mesh.positions.push(t.transform_point3(Vec3::from(v.position)).to_array());
        let n = (normal_matrix * Vec3::from(v.normal)).try_normalize().unwrap_or(Vec3::Z);
        mesh.normals.push(n.to_array());
        let w = if v.tangent[3] < 0.0 { -mirror } else { mirror };
        let tangent = match (lin * Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2])).try_normalize() {
            Some(x) => [x.x, x.y, x.z, w],
            None => relief_tangent::fallback_tangent(n.to_array()),
        };
        tangents.push(tangent);
        mesh.uvs.push(v.uv);
    }
    mesh.indices = draw.indices().to_vec();
    if mirror < 0.0 {
        mesh.indices.chunks_exact_mut(3).for_each(|tri| tri.swap(1, 2));
    }
    Ok((mesh, tangents))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mirroring transform keeps front faces facing the normals and the bitangent where the
    /// transform takes it.
    #[test]
    fn a_mirrored_placement_reverses_the_winding_and_w() {
        let plane = DrawMesh::plane();
        for (t, w) in [(Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)), -1.0), (Mat4::from_rotation_x(0.7) * Mat4::from_scale(Vec3::splat(0.5)), 1.0)] {
            let (mesh, tangents) = placed(&plane, t).unwrap();
            let lin = Mat3::from_mat4(t);
            for (k, v) in plane.vertices().iter().enumerate() {
                let (n, tan) = (Vec3::from(mesh.normals[k]), tangents[k]);
                assert_eq!(tan[3], w * v.tangent[3]);
                let bitangent = n.cross(Vec3::new(tan[0], tan[1], tan[2])) * tan[3];
                let want = (lin * Vec3::from(v.normal).cross(Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2])) * v.tangent[3]).normalize();
                assert!((bitangent - want).length() < 1e-5, "{bitangent} vs {want}");
            }
            for tri in mesh.indices.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|i| Vec3::from(mesh.positions[tri[i] as usize]));
                assert!((b - a).cross(c - a).dot(Vec3::from(mesh.normals[tri[0] as usize])) > 0.0);
            }
        }
        assert!(placed(&plane, Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0))).is_err());
    }

    #[test]
    fn roughness_follows_the_beckmann_correspondence() {
        // alpha = roughness^2 = sqrt(2 / (s + 2)): s = 2 gives alpha = 1/sqrt(2).
        assert!((roughness_from_shininess(2.0).powi(2) - 0.5f32.sqrt()).abs() < 1e-6);
        assert_eq!(roughness_from_shininess(0.0), 1.0);
        assert_eq!(roughness_from_shininess(-3.0), 1.0);
        assert_eq!(roughness_from_shininess(f32::NAN), 1.0);
        assert_eq!(roughness_from_shininess(f32::INFINITY), 0.0);
        assert!(roughness_from_shininess(1000.0) < roughness_from_shininess(32.0));
    }
}
