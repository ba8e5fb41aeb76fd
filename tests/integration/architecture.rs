//! ARCHITECTURE.md's invariants, checked against the real manifests and sources. The layer table
//! is read from ARCHITECTURE.md itself, so the document and the check cannot drift apart.

use std::collections::{BTreeMap, BTreeSet};

use relief_tests::{metadata, project_root};

/// (package, normal dependencies it may have). An engine team must be able to vendor each
/// algorithm crate with nothing but glam and the field crate (rayon and thiserror are allowed: they
/// add no I/O and no GPU; so is libc for relief-normal on Linux, one `madvise` for huge pages).
const ALGORITHM_CRATES: &[(&str, &[&str])] = &[
    ("relief-field", &["glam", "thiserror"]),
    ("relief-normal", &["relief-field", "glam", "rayon", "thiserror", "libc"]),
    ("relief-tangent", &["glam", "thiserror", "rayon"]),
    ("relief-parallax", &["relief-field", "glam", "thiserror", "rayon"]),
    ("relief-horizon", &["relief-field", "glam", "rayon", "thiserror"]),
];

/// Crates that must never appear as a normal dependency of an algorithm crate.
const HEAVY: &[&str] = &["wgpu", "image", "gltf", "exr", "obvhs", "naga"];

/// Calls that bake a map. The renderer takes every map as input, so none may appear in its
/// sources (it may compute a mesh's tangents at load, which is mesh import, not a map).
const BAKES: &[&str] = &[
    "relief_normal::normal_map",
    "normal_map_into(",
    ".mip_chain(",
    "ConeMap::bake",
    "RelaxedConeMap::bake",
    "MinMaxPyramid::new(",
    "relief_horizon::bake",
    "bake_sweep(",
    "bake_march(",
    "height_from_normals(",
];

/// Normal (not dev, not build) dependencies of each workspace package.
fn workspace_deps(meta: &serde_json::Value) -> BTreeMap<String, BTreeSet<String>> {
    meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter(|d| d["kind"].is_null())
                .map(|d| d["name"].as_str().expect("name").to_string())
                .collect();
            (p["name"].as_str().expect("name").to_string(), deps)
        })
        .collect()
}

/// ARCHITECTURE.md's layer table: rows `| N | `crate`, `crate` | ... |` under `## Layers`.
fn layers(doc: &str) -> BTreeMap<String, u32> {
    let section = doc.split("\n## Layers").nth(1).expect("ARCHITECTURE.md has a `## Layers` section");
    let section = section.split("\n## ").next().unwrap_or(section);
    let mut out = BTreeMap::new();
    for line in section.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let Some(layer) = cells.get(1).and_then(|c| c.parse::<u32>().ok()) else { continue };
        for name in cells.get(2).expect("a crates column").split(',') {
            let name = name.trim().trim_matches('`');
            assert!(out.insert(name.to_string(), layer).is_none(), "{name} is in two layers");
        }
    }
    out
}

/// The dependencies between workspace crates that do not point to a lower layer.
fn upward_edges(deps: &BTreeMap<String, BTreeSet<String>>, layers: &BTreeMap<String, u32>) -> Vec<String> {
    let mut bad = Vec::new();
    for (package, ds) in deps {
        for d in ds.iter().filter(|d| deps.contains_key(*d)) {
            let (lp, ld) = (layers[package], layers[d]);
            if ld >= lp {
                bad.push(format!("{package} (layer {lp}) depends on {d} (layer {ld})"));
            }
        }
    }
    bad
}

#[test]
fn every_crate_sits_in_a_layer_and_depends_only_downward() {
    let deps = workspace_deps(&metadata());
    let doc = std::fs::read_to_string(project_root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let layers = layers(&doc);
    let members: BTreeSet<&String> = deps.keys().collect();
    let listed: BTreeSet<&String> = layers.keys().collect();
    assert_eq!(members, listed, "ARCHITECTURE.md's layer table must list exactly the workspace's crates");
    let bad = upward_edges(&deps, &layers);
    assert!(bad.is_empty(), "dependencies against the layers of ARCHITECTURE.md:\n{}", bad.join("\n"));
}

#[test]
fn algorithm_crates_depend_on_glam_and_the_field_crate_only() {
    let deps = workspace_deps(&metadata());
    for (package, allowed) in ALGORITHM_CRATES {
        let ds = deps.get(*package).unwrap_or_else(|| panic!("{package} is a workspace member"));
        for dep in ds {
            assert!(allowed.contains(&dep.as_str()), "{package} depends on {dep}; algorithm crates may depend only on {allowed:?}");
            assert!(!HEAVY.contains(&dep.as_str()), "{package} depends on {dep}");
        }
    }
}

fn rust_sources(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.expect("dir entry").path();
        if path.is_dir() {
            rust_sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn bake_calls(source: &str) -> Vec<&'static str> {
    BAKES.iter().copied().filter(|b| source.contains(b)).collect()
}

#[test]
fn the_renderer_bakes_nothing() {
    let mut files = Vec::new();
    rust_sources(&project_root().join("crates/relief-render/src"), &mut files);
    assert!(files.len() > 5, "relief-render has sources");
    for f in files {
        let text = std::fs::read_to_string(&f).expect("readable source");
        let calls = bake_calls(&text);
        assert!(calls.is_empty(), "{} bakes ({calls:?}): the renderer takes baked maps as input", f.display());
    }
}

#[test]
fn the_checks_themselves_catch_a_violation() {
    // A check that cannot fail proves nothing: feed each a fake violation.
    let fake = serde_json::json!({"packages": [
        {"name": "relief-normal", "dependencies": [{"name": "relief-render", "kind": null}, {"name": "proptest", "kind": "dev"}]},
        {"name": "relief-render", "dependencies": [{"name": "relief-normal", "kind": null}]},
    ]});
    let deps = workspace_deps(&fake);
    assert!(deps["relief-normal"].contains("relief-render") && !deps["relief-normal"].contains("proptest"));
    let layers = layers("# x\n## Layers\n\n| layer | crates |\n|---|---|\n| 1 | `relief-normal` |\n| 3 | `relief-render` |\n## Next\n| 9 | `not-a-layer` |\n");
    assert_eq!(layers.len(), 2, "{layers:?}");
    assert_eq!(upward_edges(&deps, &layers), ["relief-normal (layer 1) depends on relief-render (layer 3)"]);
    assert_eq!(bake_calls("let c = ConeMap::bake(&f, e, k);"), ["ConeMap::bake"]);
    assert!(bake_calls("ConeMap::from_parts(size, edge, data)").is_empty());
}
