//! ARCHITECTURE.md's invariants, checked against the real manifests.

use std::collections::BTreeSet;

use relief_tests::metadata;

/// (package, normal dependencies it may have). An engine team must be able to vendor each
/// algorithm crate with nothing but glam and the field crate (rayon and thiserror are allowed: they
/// add no I/O and no GPU).
const ALGORITHM_CRATES: &[(&str, &[&str])] = &[
    ("relief-field", &["glam", "thiserror"]),
    ("relief-normal", &["relief-field", "glam", "rayon", "thiserror"]),
    ("relief-tangent", &["glam", "thiserror", "rayon"]),
    ("relief-parallax", &["relief-field", "glam", "thiserror", "rayon"]),
    ("relief-horizon", &["relief-field", "glam", "rayon", "thiserror"]),
];

/// Crates that must never appear as a normal dependency of an algorithm crate.
const HEAVY: &[&str] = &["wgpu", "image", "gltf", "exr", "obvhs", "naga"];

fn normal_deps(meta: &serde_json::Value, package: &str) -> Option<BTreeSet<String>> {
    let pkg = meta["packages"].as_array()?.iter().find(|p| p["name"] == package)?;
    Some(
        pkg["dependencies"]
            .as_array()?
            .iter()
            .filter(|d| d["kind"].is_null())
            .map(|d| d["name"].as_str().unwrap().to_string())
            .collect(),
    )
}

#[test]
fn algorithm_crates_depend_on_glam_and_the_field_crate_only() {
    let meta = metadata();
    for (package, allowed) in ALGORITHM_CRATES {
        let deps = normal_deps(&meta, package).unwrap_or_else(|| panic!("{package} is a workspace member"));
        for dep in &deps {
            assert!(
                allowed.contains(&dep.as_str()),
                "{package} depends on {dep}; algorithm crates may depend only on {allowed:?}"
            );
            assert!(!HEAVY.contains(&dep.as_str()), "{package} depends on {dep}");
        }
    }
}

#[test]
fn the_renderer_bakes_nothing() {
    let meta = metadata();
    if let Some(deps) = normal_deps(&meta, "relief-render") {
        for baker in ["relief-normal", "relief-parallax", "relief-horizon"] {
            assert!(!deps.contains(baker), "relief-render must take baked maps as input, not depend on {baker}");
        }
    }
}

#[test]
fn the_checker_itself_catches_a_forbidden_dependency() {
    // A check that cannot fail proves nothing: feed it a fake manifest with a forbidden edge.
    let fake = serde_json::json!({"packages": [{"name": "relief-normal", "dependencies": [
        {"name": "wgpu", "kind": null}, {"name": "proptest", "kind": "dev"}]}]});
    let deps = normal_deps(&fake, "relief-normal").unwrap();
    assert!(deps.contains("wgpu") && !deps.contains("proptest"));
}
