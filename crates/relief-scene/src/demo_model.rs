//! The demo's glTF asset: a torus of procedural bricks with every texture a glTF material has
//! (base colour, metallic-roughness, normal, occlusion) and its height map named in the
//! material's `extras`, as an artist's tool would hand relief a model. `relief demo` writes it
//! and draws it through [`Model`](crate::Model) with parallax and horizon shadows, the path
//! `relief render bricks.glb --technique pom --shadows horizon` takes.

use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_field::procedural::Bricks;
use relief_field::{Edge, Surface};
use relief_horizon::{Directions, HorizonOptions, Method};
use relief_io::gltf::{GltfFile, ImageSource, PrimitiveSpec, json};
use relief_normal::NormalOptions;
use relief_tangent::shapes;

use crate::SceneError;

/// The asset's file name.
pub const BRICK_MODEL: &str = "bricks.glb";
/// Its height map's file name, beside it (named in the material's extras).
pub const BRICK_HEIGHTS: &str = "bricks_height.png";
/// The relief's depth, in UV units of one brick tile.
pub const BRICK_AMPLITUDE: f32 = 0.04;
/// Tiles of the brick texture around the torus's big and small circles.
const TILES: [f32; 2] = [6.0, 2.0];
const SIZE: u32 = 256;

fn failed(path: &Path, e: impl Into<crate::Cause>) -> SceneError {
    SceneError::BadFile { file: path.to_path_buf(), source: e.into() }
}

fn texture_info(index: usize) -> json::texture::Info {
    json::texture::Info { index: json::Index::new(index as u32), tex_coord: 0, extensions: None, extras: Default::default() }
}

/// Writes [`BRICK_MODEL`] and [`BRICK_HEIGHTS`] into `dir` (which must exist) and returns the
/// model's path.
///
/// # Errors
/// [`SceneError::BadFile`] naming the file that cannot be written.
pub fn write_brick_model(dir: &Path) -> Result<PathBuf, SceneError> {
    let bricks = Bricks { columns: 4, rows: 8, mortar: 0.12, mortar_depth: 0.7, bevel: 0.15, jitter: 0.15, seed: 1 };
    let heights_path = dir.join(BRICK_HEIGHTS);
    let field = bricks.generate(SIZE, SIZE).map_err(|e| failed(&heights_path, e))?;
    let surface = Surface::new(field, BRICK_AMPLITUDE, Edge::Wrap).map_err(|e| failed(&heights_path, e))?;
    let h = surface.field.as_slice();
    let raster = relief_io::Raster { width: SIZE, height: SIZE, channels: 1, data: h.to_vec() };
    relief_io::write_raster(&heights_path, &raster, relief_io::Encoding::U16).map_err(|e| failed(&heights_path, e))?;

    // The textures an artist would paint or bake, all from the one height field.
    let normals = relief_normal::normal_map(&surface, &NormalOptions::default());
    let ao = relief_horizon::bake(&surface, &HorizonOptions::new(Directions::Eight), Method::Sweep).ambient_occlusion();
    let mortar = |h: f32| ((0.45 - h) / 0.2).clamp(0.0, 1.0);
    let byte = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    let base_color: Vec<[u8; 4]> = h
        .iter()
        .map(|&h| {
            // sRGB bytes: a red brick, darker where lower, grey mortar.
            let brick = Vec3::new(0.62, 0.27, 0.19) * (0.75 + 0.25 * h);
            let c = brick.lerp(Vec3::new(0.58, 0.56, 0.52), mortar(h));
            [byte(c.x), byte(c.y), byte(c.z), 255]
        })
        .collect();
    let metallic_roughness: Vec<[u8; 4]> = h.iter().map(|&h| [0, byte(0.65 + 0.3 * mortar(h)), 0, 255]).collect();
    let occlusion: Vec<[u8; 4]> = ao.iter().map(|&a| [byte(a), byte(a), byte(a), 255]).collect();
    // relief's tangent space is glTF's (+Y, OpenGL), so the map is written as it is.
    let normal: Vec<[u8; 4]> = normals.as_slice().iter().map(|n| [byte(n.x * 0.5 + 0.5), byte(n.y * 0.5 + 0.5), byte(n.z * 0.5 + 0.5), 255]).collect();

    let mut mesh = shapes::torus(96, 48, false);
    mesh.uvs.iter_mut().for_each(|uv| *uv = [uv[0] * TILES[0], uv[1] * TILES[1]]);
    let model_path = dir.join(BRICK_MODEL);
    let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&mesh) }]);
    let repeat = Some((json::texture::WrappingMode::Repeat, json::texture::WrappingMode::Repeat));
    let mut texture = |texels: Vec<[u8; 4]>| f.add_texture(ImageSource::Embedded { width: SIZE, height: SIZE, texels }, repeat);
    let (bc, mr, n, oc) = (texture(base_color), texture(metallic_roughness), texture(normal), texture(occlusion));
    let [bc, mr, n, oc] = [bc, mr, n, oc].map(|t| t.map_err(|e| failed(&model_path, e)));
    let (bc, mr, n, oc) = (bc?, mr?, n?, oc?);
    let extras = serde_json::json!({ "relief": { "height_map": BRICK_HEIGHTS, "amplitude": BRICK_AMPLITUDE, "depth": false } });
    let material = json::Material {
        name: Some("Bricks".into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_texture: Some(texture_info(bc)),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(1.0),
            metallic_roughness_texture: Some(texture_info(mr)),
            ..Default::default()
        },
        normal_texture: Some(json::material::NormalTexture { index: json::Index::new(n as u32), scale: 1.0, tex_coord: 0, extensions: None, extras: Default::default() }),
        occlusion_texture: Some(json::material::OcclusionTexture {
            index: json::Index::new(oc as u32),
            strength: json::material::StrengthFactor(1.0),
            tex_coord: 0,
            extensions: None,
            extras: Default::default(),
        }),
        ..Default::default()
    };
    let index = f.add_material(material);
    f.set_material_extras(index, &extras).map_err(|e| failed(&model_path, e))?;
    f.set_material(0, 0, Some(index));
    f.write(&model_path).map_err(|e| failed(&model_path, e))?;
    Ok(model_path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_brick_model_opens_with_its_materials_and_heights() {
        let dir = std::env::temp_dir().join(format!("relief-demo-model-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = write_brick_model(&dir).unwrap();
        let model = crate::Model::load(&path).unwrap();
        assert!(model.notes.is_empty(), "{:?}", model.notes);
        let m = &model.parts[0].material;
        assert!(m.albedo_map.is_some() && m.normal_map.is_some() && m.metallic_roughness_map.is_some() && m.occlusion_map.is_some());
        let relief = model.parts[0].gltf_material.relief.as_ref().expect("the extras name the height map");
        assert_eq!(relief.amplitude, Some(BRICK_AMPLITUDE));
        let pom = model.with_technique(relief_render::Technique::Occlusion).unwrap();
        assert!(pom.notes.is_empty(), "{:?}", pom.notes);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
