//! The scene file's format, as serde reads it. Every table rejects unknown keys; values keep their
//! spans so that the checks can point at them.

use serde::Deserialize;
use toml::Spanned;

pub(super) type S<T> = Spanned<T>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScene {
    pub(super) mesh: Option<S<RawMesh>>,
    pub(super) material: Option<S<RawMaterial>>,
    pub(super) materials: Option<S<std::collections::BTreeMap<String, S<RawModelMaterial>>>>,
    pub(super) technique: Option<S<RawTechnique>>,
    pub(super) shadows: Option<S<RawShadows>>,
    #[serde(default)]
    pub(super) light: Vec<S<RawLight>>,
    pub(super) camera: Option<RawCamera>,
    pub(super) output: Option<RawOutput>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMesh {
    pub(super) primitive: Option<S<String>>,
    pub(super) gltf: Option<S<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMaterial {
    pub(super) albedo: Option<S<[f32; 3]>>,
    pub(super) albedo_texture: Option<S<String>>,
    pub(super) height_map: Option<S<String>>,
    pub(super) height: Option<S<String>>,
    pub(super) procedural: Option<S<RawProcedural>>,
    pub(super) depth: Option<bool>,
    pub(super) amplitude: Option<S<f32>>,
    pub(super) edge: Option<S<String>>,
    pub(super) normal_map: Option<S<String>>,
    pub(super) normal_from_mesh: Option<S<String>>,
    pub(super) normal_size: Option<S<u32>>,
    pub(super) normal_y: Option<S<String>>,
    pub(super) normal_filter: Option<S<String>>,
    pub(super) specular: Option<S<f32>>,
    pub(super) shininess: Option<S<f32>>,
    pub(super) shading: Option<S<String>>,
    pub(super) metallic: Option<S<f32>>,
    pub(super) roughness: Option<S<f32>>,
    pub(super) uv_scale: Option<S<f32>>,
}

/// `[materials."NAME"]` / `[materials.INDEX]`: one of a glTF mesh's own materials.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawModelMaterial {
    pub(super) height_map: Option<S<String>>,
    pub(super) depth: Option<bool>,
    pub(super) amplitude: Option<S<f32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawProcedural {
    pub(super) size: Option<S<u32>>,
    pub(super) bricks: Option<RawBricks>,
    pub(super) noise: Option<RawNoise>,
    pub(super) rocks: Option<RawRocks>,
    pub(super) bumps: Option<RawBumps>,
    pub(super) waves: Option<RawWaves>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBricks {
    pub(super) columns: Option<u32>,
    pub(super) rows: Option<u32>,
    pub(super) mortar: Option<S<f32>>,
    pub(super) mortar_depth: Option<S<f32>>,
    pub(super) bevel: Option<S<f32>>,
    pub(super) jitter: Option<S<f32>>,
    pub(super) seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawNoise {
    pub(super) frequency: Option<u32>,
    pub(super) octaves: Option<S<u32>>,
    pub(super) gain: Option<S<f32>>,
    pub(super) seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRocks {
    pub(super) cells: Option<u32>,
    pub(super) roundness: Option<S<f32>>,
    pub(super) jitter: Option<S<f32>>,
    pub(super) roughness: Option<S<f32>>,
    pub(super) seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBumps {
    pub(super) columns: Option<u32>,
    pub(super) rows: Option<u32>,
    pub(super) radius: Option<S<f32>>,
    pub(super) jitter: Option<S<f32>>,
    pub(super) seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWaves {
    pub(super) frequency_u: Option<u32>,
    pub(super) frequency_v: Option<u32>,
    pub(super) shape: Option<S<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTechnique {
    pub(super) name: S<String>,
    pub(super) steps: Option<S<u32>>,
    pub(super) min_steps: Option<S<u32>>,
    pub(super) max_steps: Option<S<u32>>,
    pub(super) refine_steps: Option<S<u32>>,
    pub(super) depth_offset: Option<bool>,
    pub(super) silhouette: Option<bool>,
    pub(super) fade: Option<S<[f32; 2]>>,
    pub(super) mip_steps: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawShadows {
    pub(super) kind: S<String>,
    pub(super) directions: Option<S<u32>>,
    pub(super) softness: Option<S<f32>>,
    pub(super) max_distance: Option<S<f32>>,
    pub(super) parallax: Option<S<bool>>,
    pub(super) format: Option<S<String>>,
    pub(super) azimuth_samples: Option<S<u32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLight {
    pub(super) kind: S<String>,
    pub(super) direction: Option<S<[f32; 3]>>,
    pub(super) position: Option<S<[f32; 3]>>,
    pub(super) color: Option<S<[f32; 3]>>,
    pub(super) intensity: Option<S<f32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCamera {
    pub(super) eye: Option<S<[f32; 3]>>,
    pub(super) target: Option<S<[f32; 3]>>,
    pub(super) up: Option<S<[f32; 3]>>,
    pub(super) fov: Option<S<f32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawOutput {
    pub(super) size: Option<S<[u32; 2]>>,
}

