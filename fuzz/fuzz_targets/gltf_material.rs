//! Any bytes as a glTF or GLB document through its materials and textures and `Model::load`, as
//! `relief render model.glb` opens it (the body is shared with the stable replay test).
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../bodies/gltf_material.rs"]
mod body;

fuzz_target!(|data: &[u8]| body::gltf_material(data));
