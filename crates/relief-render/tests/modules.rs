//! The crate's own shape: no module imports another in a circle, and no Rust source file is over
//! 800 lines (the module list and its drawing are in the crate docs).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Each module of `src/` with the crate modules it names as `crate::<module>`.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(&src).expect("src/") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "rs") {
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            files.insert(name, std::fs::read_to_string(&path).expect("source"));
        }
    }
    let modules: BTreeSet<String> = files.keys().filter(|m| *m != "lib").cloned().collect();
    files
        .iter()
        .filter(|(m, _)| *m != "lib")
        .map(|(m, text)| {
            let mut uses = BTreeSet::new();
            for (at, _) in text.match_indices("crate::") {
                let word: String = text[at + 7..].chars().take_while(|c| c.is_ascii_lowercase() || *c == '_').collect();
                if modules.contains(&word) && word != *m {
                    uses.insert(word);
                }
            }
            (m.clone(), uses)
        })
        .collect()
}

#[test]
fn no_module_imports_another_in_a_circle() {
    let graph = imports();
    assert!(graph.len() > 10, "read {} modules", graph.len());
    // Kahn's algorithm: peel off modules that import nothing left; a circle is what remains.
    let mut left = graph.clone();
    while let Some(leaf) = left.iter().find(|(_, uses)| uses.iter().all(|u| !left.contains_key(u))).map(|(m, _)| m.clone()) {
        left.remove(&leaf);
    }
    assert!(left.is_empty(), "modules in an import circle: {left:?}");
    // The check can fail: a graph with a circle is caught.
    let mut circle = graph;
    circle.get_mut("gpu").unwrap().insert("draw".into());
    let mut left = circle;
    while let Some(leaf) = left.iter().find(|(_, uses)| uses.iter().all(|u| !left.contains_key(u))).map(|(m, _)| m.clone()) {
        left.remove(&leaf);
    }
    assert!(left.contains_key("gpu") && left.contains_key("draw"), "{left:?}");
}

#[test]
fn no_rust_source_file_is_over_800_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "tests", "tests/common", "benches"] {
        for entry in std::fs::read_dir(root.join(dir)).expect("folder") {
            let path = entry.expect("entry").path();
            if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    assert!(files.len() > 20, "read {} files", files.len());
    for f in files {
        let lines = std::fs::read_to_string(&f).expect("source").lines().count();
        assert!(lines <= 800, "{} has {lines} lines", f.display());
    }
}
