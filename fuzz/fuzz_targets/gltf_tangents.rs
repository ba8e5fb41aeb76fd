//! Any bytes as a glTF or GLB document through loading, MikkTSpace and fast tangent generation on
//! every primitive, and writing back, as `relief tangents --all` runs them.
#![no_main]

use libfuzzer_sys::fuzz_target;
use relief_io::gltf::{GltfFile, TangentOptions};
use relief_tangent::Method;

fuzz_target!(|data: &[u8]| {
    // No base folder: external buffers are not looked up, so the input is the whole world.
    let Ok(file) = GltfFile::from_slice(data, None) else { return };
    for method in [Method::MikkTSpace, Method::Fast] {
        let mut f = file.clone();
        let opts = TangentOptions { method, keep_existing: false, all_primitives: true };
        if f.add_tangents(opts).is_err() {
            continue;
        }
        let glb = f.to_bytes(true).expect("a document relief changed can be written");
        // What relief writes, relief reads.
        GltfFile::from_slice(&glb, None).expect("relief's own GLB reads back");
    }
});
