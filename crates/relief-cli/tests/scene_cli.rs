//! `relief plan` and `relief bake`, run as the user runs them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn relief(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().expect("relief runs")
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-cli-scene-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn plan_prints_bakes_then_shows_them_cached_after_a_bake() {
    let d = dir("plan");
    let cache = d.join("cache");
    let scene = scenes().join("rocks-horizon.toml");
    // A render: heights, normal map and its mip chain, horizon maps.
    let o = relief(&["plan", s(&scene), "--cache", s(&cache)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("bakes: 4 (4 to bake, 0 cached)"), "{out}");
    assert!(out.contains("horizon maps (8 directions)") && out.contains("normal map mip chain"), "{out}");
    assert!(!out.contains("ambient occlusion"), "a render reads the horizon maps, not an AO map: {out}");
    assert!(out.contains("pipeline variants: 1") && out.contains("relief+horizon8"), "{out}");
    // `relief bake`'s files: the AO map instead of the mip chain.
    let o = relief(&["plan", s(&scene), "--export", "--cache", s(&cache)]);
    let (out, _) = text(&o);
    assert!(out.contains("bakes: 4 (4 to bake, 0 cached)") && out.contains("ambient occlusion map"), "{out}");
    assert!(!out.contains("mip chain"), "{out}");
    // Planning bakes nothing.
    assert!(!cache.exists() || std::fs::read_dir(&cache).unwrap().next().is_none());

    let o = relief(&["bake", s(&scene), "-o", s(&d.join("out")), "--cache", s(&cache)]);
    assert!(o.status.success(), "{}", text(&o).1);
    let o = relief(&["plan", s(&scene), "--export", "--cache", s(&cache)]);
    let (out, _) = text(&o);
    assert!(out.contains("bakes: 4 (0 to bake, 4 cached)"), "{out}");
    // A render shares the three maps and bakes only the mip chain.
    let o = relief(&["plan", s(&scene), "--cache", s(&cache)]);
    let (out, _) = text(&o);
    assert!(out.contains("bakes: 4 (1 to bake, 3 cached)"), "{out}");
    // A second bake takes everything from the cache.
    let o = relief(&["bake", s(&scene), "-o", s(&d.join("out2")), "--cache", s(&cache)]);
    let (out, _) = text(&o);
    assert!(out.contains("(0 baked, 4 from the cache)"), "{out}");
}

#[test]
fn bake_from_a_height_map_writes_exactly_the_technique_maps_and_a_manifest() {
    let d = dir("height");
    let h = d.join("h.png");
    let field = relief_field::procedural::Bricks::default().generate(32, 32).unwrap();
    relief_io::write_raster(&h, &relief_io::Raster::from_height(&field), relief_io::Encoding::U16).unwrap();
    for (technique, extra, files) in [
        ("normal", vec![], vec!["normal.png"]),
        ("pom", vec![], vec!["height.png", "normal.png"]),
        ("cone", vec![], vec!["height.png", "normal.png", "cone.exr"]),
        ("normal", vec!["--shadows", "horizon", "--directions", "4"], vec!["normal.png", "horizon_0.png", "ao.png"]),
    ] {
        let out = d.join(format!("out-{technique}-{}", extra.len()));
        let cache = d.join("cache");
        let mut args = vec!["bake", s(&h), "--technique", technique, "-o", s(&out), "--cache", s(&cache)];
        args.extend(extra.iter().copied());
        let o = relief(&args);
        assert!(o.status.success(), "{technique}: {}", text(&o).1);
        let m = relief_scene::Manifest::read(&out.join("manifest.json")).unwrap();
        let names: Vec<&str> = m.files.iter().map(|f| f.file.as_str()).collect();
        assert_eq!(names, files, "{technique}");
        for f in &m.files {
            let r = relief_io::read_raster(&out.join(&f.file), &relief_io::Limits::default()).unwrap();
            assert_eq!((r.width, r.height, usize::from(r.channels)), (f.width, f.height, f.channels.len()), "{}", f.file);
        }
    }
}

#[test]
fn bad_input_gets_one_line_and_the_right_status() {
    let d = dir("bad");
    std::fs::write(d.join("typo.toml"), "[material]\namplitude = 0.1\nampltude = 0.2\n").unwrap();
    let o = relief(&["plan", s(&d.join("typo.toml")), "--cache", s(&d.join("c"))]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("relief: ") && err.contains("typo.toml:3:1:") && err.contains("ampltude"), "{err}");

    let o = relief(&["plan", s(&scenes().join("bumpy-sphere.toml")), "--technique", "pomm"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("unknown technique `pomm`"));

    std::fs::write(d.join("h.png"), b"x").unwrap();
    let o = relief(&["bake", s(&d.join("h.png")), "-o", s(&d.join("out"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--technique"));

    // A broken height map: exit 1, one line naming it, nothing written.
    let o = relief(&["bake", s(&d.join("h.png")), "--technique", "normal", "-o", s(&d.join("out")), "--cache", s(&d.join("c"))]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().filter(|l| l.starts_with("relief: ")).count(), 1, "{err}");
    assert!(err.contains("h.png"), "{err}");
    assert!(!d.join("out").join("manifest.json").exists());
}

#[test]
fn bake_of_a_gltf_scene_without_tangents_writes_the_maps_and_points_to_relief_tangents() {
    let d = dir("gltf");
    std::fs::write(
        d.join("quad.gltf"),
        br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}}]}]}"#,
    )
    .unwrap();
    std::fs::write(
        d.join("scene.toml"),
        "[mesh]\ngltf = \"quad.gltf\"\n[material.procedural]\nsize = 16\nwaves = {}\n[technique]\nname = \"pom\"\n",
    )
    .unwrap();
    // Tangents are no bake: the plan says where they come from.
    let o = relief(&["plan", s(&d.join("scene.toml")), "--cache", s(&d.join("c"))]);
    let (out, _) = text(&o);
    assert!(out.contains("tangents: quad.gltf has none") && out.contains("MikkTSpace"), "{out}");
    assert!(out.contains("bakes: 3 "), "heights, normal map, mip chain: {out}");
    let o = relief(&["bake", s(&d.join("scene.toml")), "-o", s(&d.join("out")), "--cache", s(&d.join("c"))]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("relief tangents"), "{err}");
    let m = relief_scene::Manifest::read(&d.join("out/manifest.json")).unwrap();
    let names: Vec<&str> = m.files.iter().map(|f| f.file.as_str()).collect();
    assert_eq!(names, ["height.png", "normal.png"], "{out}");
}

#[test]
fn cache_shows_trims_and_clears_only_its_entries() {
    let d = dir("cache");
    let cache = d.join("cache");
    let scene = scenes().join("rocks-horizon.toml");
    // An empty (absent) cache is shown, not an error.
    let o = relief(&["cache", "--cache", s(&cache)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("0 entries, 0 B"), "{out}");
    let o = relief(&["bake", s(&scene), "-o", s(&d.join("out")), "--cache", s(&cache)]);
    assert!(o.status.success(), "{}", text(&o).1);
    std::fs::write(cache.join("mine.txt"), b"not relief's").unwrap();
    let entries = || std::fs::read_dir(&cache).unwrap().filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "rlf")).count();
    let baked = entries();
    assert!(baked >= 3, "{baked}");
    let o = relief(&["cache", "--cache", s(&cache)]);
    let (out, _) = text(&o);
    assert!(out.contains(&format!("{baked} entries")) && out.contains("limit 4.0 GiB"), "{out}");
    // Trimming to one byte keeps nothing; the stranger's file stays.
    let o = relief(&["cache", "--cache", s(&cache), "--trim", "1"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains(&format!("removed {baked} entries")), "{out}");
    assert_eq!(entries(), 0);
    assert!(cache.join("mine.txt").is_file());
    // A second bake fills it again; --clear empties it.
    assert!(relief(&["bake", s(&scene), "-o", s(&d.join("out2")), "--cache", s(&cache)]).status.success());
    assert_eq!(entries(), baked);
    let o = relief(&["cache", "--cache", s(&cache), "--clear"]);
    assert!(o.status.success() && text(&o).0.contains("0 entries, 0 B"), "{:?}", text(&o));
    assert!(cache.join("mine.txt").is_file());
    // Bad sizes are usage errors (exit 2), one line, and remove nothing.
    assert!(relief(&["bake", s(&scene), "-o", s(&d.join("out3")), "--cache", s(&cache)]).status.success());
    let o = relief(&["cache", "--cache", s(&cache), "--trim", "lots"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(text(&o).1.trim().lines().count(), 1, "{}", text(&o).1);
    assert_eq!(entries(), baked);
    let o = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(["plan", s(&scene), "--cache", s(&cache)])
        .env("RELIEF_CACHE_LIMIT", "2X")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
    assert!(text(&o).1.contains("RELIEF_CACHE_LIMIT"), "{}", text(&o).1);
    // A limit in the environment is obeyed by the bakes themselves: room for one entry.
    assert!(relief(&["cache", "--cache", s(&cache), "--clear"]).status.success());
    let o = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(["bake", s(&scene), "-o", s(&d.join("out4")), "--cache", s(&cache)])
        .env("RELIEF_CACHE_LIMIT", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o).1);
    assert_eq!(entries(), 1);
    let _ = std::fs::remove_dir_all(&d);
}
