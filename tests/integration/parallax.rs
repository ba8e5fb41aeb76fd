//! The parallax stage's place in the workspace, checked from `cargo metadata`: its benchmark (which
//! prints the first accuracy table under `cargo xtask bench`) is a harness-less divan bench, its
//! property and extreme-case tests exist as test targets, and the `relief` program links it with
//! the I/O crate it reads and writes through.
//!
//! (The numeric cross-crate checks live in `crates/relief-parallax/tests/`, because this test
//! crate does not depend on relief-parallax.)

use relief_tests::{metadata, project_root};

fn package<'a>(meta: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    meta["packages"]
        .as_array()
        .and_then(|p| p.iter().find(|p| p["name"] == name))
        .unwrap_or_else(|| panic!("{name} is a workspace member"))
}

fn targets_of_kind(pkg: &serde_json::Value, kind: &str) -> Vec<String> {
    pkg["targets"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|t| t["kind"].as_array().is_some_and(|k| k.iter().any(|k| k == kind)))
        .map(|t| t["name"].as_str().unwrap_or_default().to_string())
        .collect()
}

#[test]
fn parallax_has_its_bench_and_its_extreme_and_property_tests() {
    let meta = metadata();
    let pkg = package(&meta, "relief-parallax");
    assert!(targets_of_kind(pkg, "bench").contains(&"parallax".to_string()));
    let tests = targets_of_kind(pkg, "test");
    for t in ["extremes", "properties"] {
        assert!(tests.contains(&t.to_string()), "relief-parallax lacks its {t} tests: {tests:?}");
    }
    let manifest = std::fs::read_to_string(project_root().join("crates/relief-parallax/Cargo.toml")).unwrap();
    let manifest: toml_lite::Table = toml_lite::parse(&manifest);
    assert_eq!(manifest.bench_harness("parallax"), Some(false), "divan benches need harness = false");
}

#[test]
fn the_program_links_parallax_through_io() {
    let meta = metadata();
    let deps: Vec<String> = package(&meta, "relief-cli")["dependencies"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|d| d["kind"].is_null())
        .map(|d| d["name"].as_str().unwrap_or_default().to_string())
        .collect();
    for d in ["relief-parallax", "relief-io", "relief-field"] {
        assert!(deps.contains(&d.to_string()), "relief-cli must depend on {d}: {deps:?}");
    }
}

/// Just enough TOML reading for `[[bench]]` tables (this test crate has no TOML parser).
mod toml_lite {
    /// The `[[bench]]` tables of a manifest: `(name, harness)`.
    pub struct Table(Vec<(String, Option<bool>)>);

    pub fn parse(text: &str) -> Table {
        let mut benches = Vec::new();
        let mut in_bench = false;
        for line in text.lines().map(str::trim) {
            if line.starts_with('[') {
                in_bench = line == "[[bench]]";
                if in_bench {
                    benches.push((String::new(), None));
                }
                continue;
            }
            if !in_bench {
                continue;
            }
            let Some((k, v)) = line.split_once('=') else { continue };
            let (k, v) = (k.trim(), v.trim());
            let last = benches.last_mut().expect("inside a [[bench]]");
            match k {
                "name" => last.0 = v.trim_matches('"').to_string(),
                "harness" => last.1 = v.parse().ok(),
                _ => {}
            }
        }
        Table(benches)
    }

    impl Table {
        pub fn bench_harness(&self, name: &str) -> Option<bool> {
            self.0.iter().find(|(n, _)| n == name).and_then(|(_, h)| *h)
        }
    }

    #[test]
    fn reads_harness_false_and_notices_its_absence() {
        let t = parse("[package]\nname = \"x\"\n[[bench]]\nname = \"a\"\nharness = false\n[[bench]]\nname = \"b\"\n");
        assert_eq!(t.bench_harness("a"), Some(false));
        assert_eq!(t.bench_harness("b"), None);
        assert_eq!(t.bench_harness("c"), None);
    }
}
