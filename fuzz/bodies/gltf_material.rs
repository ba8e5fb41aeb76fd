//! The body of the `gltf_material` fuzz target, shared with the workspace's replay test
//! (`tests/integration/fuzz_replay.rs`), which runs it on the seeds and saved crashes with the
//! stable toolchain, so CI checks them even where cargo-fuzz cannot run.
//!
//! Any bytes as a glTF or GLB document through every primitive's material, its textures decoded,
//! and the whole model opened as `relief render model.glb` opens it (relief-scene's
//! `Model::load`, which makes the renderer's materials). Nothing may panic, and what comes out
//! must hold the documented invariants: every factor and transform finite, every decoded image
//! its stated size, every material one the renderer accepts.

use relief_io::Limits;
use relief_io::gltf::{GltfFile, GltfMaterial, TextureRef};

/// Small limits: a fuzz input may claim any image size, and decoding is not what is tested.
fn limits() -> Limits {
    Limits { max_width: 512, max_height: 512, max_bytes: 16 << 20 }
}

fn textures(g: &GltfMaterial) -> impl Iterator<Item = &TextureRef> {
    [&g.base_color_texture, &g.metallic_roughness_texture, &g.normal_texture, &g.occlusion_texture, &g.emissive_texture]
        .into_iter()
        .flatten()
}

fn check_material(g: &GltfMaterial) {
    let factors = g.base_color_factor.iter().chain(&g.emissive_factor).chain([&g.metallic_factor, &g.roughness_factor, &g.normal_scale, &g.occlusion_strength]);
    for v in factors {
        assert!(v.is_finite(), "a factor of {} is {v}", g.describe());
    }
    for t in textures(g) {
        if let Some(tr) = t.transform {
            let parts = tr.offset.iter().chain(&tr.scale).chain([&tr.rotation]);
            assert!(parts.clone().all(|v| v.is_finite()), "{}: texture transform {tr:?}", g.describe());
            let uv = tr.apply([0.5, 0.5]);
            assert!(uv.iter().all(|v| v.is_finite()), "{}: texture transform {tr:?} maps the centre to {uv:?}", g.describe());
        }
    }
}

/// Runs one input.
pub fn gltf_material(data: &[u8]) {
    // No base folder: external buffers and images are not looked up.
    let Ok(file) = GltfFile::from_slice(data, None) else { return };
    for (m, mesh) in file.json().meshes.iter().enumerate() {
        for p in 0..mesh.primitives.len() {
            let Ok(g) = file.primitive_material(m, p) else { continue };
            check_material(&g);
            for t in textures(&g) {
                if let Ok(img) = file.texture_image(&g, t, None, &limits()) {
                    assert_eq!(img.texels.len() as u64, u64::from(img.width) * u64::from(img.height));
                    assert!(img.width > 0 && img.height > 0);
                }
            }
        }
    }
    // The whole model, as the program opens it: from a file, since Model::load reads paths.
    let dir = std::env::temp_dir().join(format!("relief-fuzz-material-{}", std::process::id()));
    if std::fs::create_dir_all(&dir).is_err() {
        return;
    }
    let glb = data.starts_with(b"glTF");
    let path = dir.join(if glb { "input.glb" } else { "input.gltf" });
    if std::fs::write(&path, data).is_err() {
        return;
    }
    if let Ok(model) = relief_scene::Model::load(&path) {
        for part in &model.parts {
            part.material.validate().expect("Model::load makes materials the renderer accepts");
            check_material(&part.gltf_material);
            for v in part.mesh.vertices() {
                assert!(v.uv.iter().all(|c| c.is_finite()), "a UV of {} is not finite: {:?}", part.gltf_material.describe(), v.uv);
            }
        }
    }
}
