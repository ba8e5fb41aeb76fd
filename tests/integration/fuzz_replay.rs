//! The fuzz targets whose bodies live in `fuzz/bodies/` run here on their seeds and saved
//! crashes (`fuzz/seeds/<target>/`, `fuzz/regressions/<target>/`) and on the bad-input corpus,
//! with the stable toolchain: CI checks every saved input even where cargo-fuzz cannot run.

use std::path::{Path, PathBuf};

use crate::corpus;

#[path = "../../fuzz/bodies/gltf_material.rs"]
mod gltf_material;

/// Every file saved for `target`, seeds and regressions (none is an error: the seeds must exist).
fn saved_inputs(target: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz");
    let mut out = Vec::new();
    for kind in ["seeds", "regressions"] {
        if let Ok(dir) = std::fs::read_dir(root.join(kind).join(target)) {
            out.extend(dir.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()));
        }
    }
    out.sort();
    out
}

#[test]
fn gltf_material_replays_its_seeds_and_crashes() {
    let inputs = saved_inputs("gltf_material");
    assert!(inputs.len() >= 4, "fuzz/seeds/gltf_material/ holds the target's seeds: found {inputs:?}");
    for path in inputs {
        let bytes = std::fs::read(&path).expect("a saved input reads");
        gltf_material::gltf_material(&bytes);
    }
}

#[test]
fn gltf_material_holds_on_the_bad_material_corpus() {
    for (name, bytes) in crate::bad_materials::documents() {
        eprintln!("gltf_material on {name}");
        gltf_material::gltf_material(&bytes);
    }
    // And on the older glTF corpus.
    gltf_material::gltf_material(&corpus::glb(&corpus::MeshSpec::quad()));
    gltf_material::gltf_material(&corpus::glb_accessor_outside());
    gltf_material::gltf_material(&corpus::gltf_accessor_outside());
}
