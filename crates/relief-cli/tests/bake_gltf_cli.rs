//! `relief bake SCENE -o DIR --gltf` as a user runs it: the maps, `model.glb` and the manifest,
//! listed; bad input (no baked normal map, an output folder that cannot be made, an output that
//! is the scene's own mesh) is one line and exit status 1, with nothing written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use relief_io::gltf::{GltfFile, PrimitiveSpec};

fn relief(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().expect("relief runs")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-bake-gltf-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn scene(d: &Path, mesh: &str, technique: &str) -> PathBuf {
    let path = d.join("scene.toml");
    let text = format!(
        "[mesh]\n{mesh}\n[material]\namplitude = 0.05\n[material.procedural]\nsize = 16\nbumps = {{ columns = 2, rows = 2 }}\n\
         [technique]\nname = \"{technique}\"\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// Exit status 1, one line `relief: ...` containing each of `needles`, no panic.
fn one_line(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("relief: ") && !err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "says {n:?}: {err}");
    }
}

fn names(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    v.sort();
    v
}

#[test]
fn bake_gltf_writes_and_lists_the_glb_beside_the_maps() {
    let d = dir("ok");
    let sc = scene(&d, "primitive = \"sphere\"", "pom");
    let out = d.join("out");
    let o = relief(&["bake", s(&sc), "-o", s(&out), "--gltf", "--cache", s(&d.join("c"))]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains(&format!("{}  glTF binary", out.join("model.glb").display())), "{stdout}");
    assert!(stdout.contains("2 file(s), model.glb and manifest.json"), "{stdout}");
    assert_eq!(names(&out), ["height.png", "manifest.json", "model.glb", "normal.png"]);
    let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["gltf"], "model.glb");
    let f = GltfFile::read(&out.join("model.glb")).unwrap();
    assert!(f.primitive_tangents(0, 0).unwrap().is_some());
    assert!(f.primitive_material(0, 0).unwrap().normal_texture.is_some());
    // Without --gltf: no glb, and the manifest says none.
    let o = relief(&["bake", s(&sc), "-o", s(&d.join("plain")), "--cache", s(&d.join("c"))]);
    assert!(o.status.success());
    assert_eq!(names(&d.join("plain")), ["height.png", "manifest.json", "normal.png"]);
}

#[test]
fn bake_gltf_refuses_bad_input_in_one_line_with_nothing_written() {
    // No baked normal map: refused before baking, no folder made.
    let d = dir("none");
    let sc = scene(&d, "primitive = \"plane\"", "none");
    let out = d.join("out");
    let o = relief(&["bake", s(&sc), "-o", s(&out), "--gltf", "--cache", s(&d.join("c"))]);
    one_line(&o, &["model.glb", "no normal map"]);
    assert!(!out.exists() && !d.join("c").exists(), "nothing baked or written: {:?}", names(&d));

    // An output folder that cannot be made (under a file).
    let d = dir("unwritable");
    let sc = scene(&d, "primitive = \"plane\"", "normal");
    std::fs::write(d.join("file"), b"x").unwrap();
    let out = d.join("file").join("out");
    let o = relief(&["bake", s(&sc), "-o", s(&out), "--gltf", "--cache", s(&d.join("c"))]);
    one_line(&o, &[s(&out)]);
    assert_eq!(std::fs::read(d.join("file")).unwrap(), b"x");

    // The scene's own mesh where the glb would go: refused, the mesh unchanged.
    let d = dir("input");
    std::fs::create_dir_all(d.join("out")).unwrap();
    let mesh = d.join("out").join("model.glb");
    GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&relief_tangent::shapes::plane(1, 1)) }])
        .write(&mesh)
        .unwrap();
    let before = std::fs::read(&mesh).unwrap();
    let sc = scene(&d, "gltf = \"out/model.glb\"", "normal");
    let o = relief(&["bake", s(&sc), "-o", s(&d.join("out")), "--gltf", "--cache", s(&d.join("c"))]);
    one_line(&o, &["model.glb"]);
    assert_eq!(std::fs::read(&mesh).unwrap(), before);
    assert_eq!(names(&d.join("out")), ["model.glb"]);
}
