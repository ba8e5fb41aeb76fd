//! `export` writes exactly the maps a technique needs, and its manifest reads back and describes
//! the files as they are.

use std::path::{Path, PathBuf};


use relief_io::{Limits, read_raster};
use relief_scene::{Cache, Manifest, Plan, Purpose, Scene, StageBakers, execute, export};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-manifest-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bake(d: &Path, technique: &str, shadows: &str, y_down: bool) -> (Manifest, PathBuf) {
    let text = format!(
        "[mesh]\nprimitive = \"plane\"\n[material]\namplitude = 0.05\n[material.procedural]\nsize = 24\n\
         bricks = {{ columns = 2, rows = 4 }}\n[technique]\nname = \"{technique}\"\n{shadows}"
    );
    let scene = Scene::from_toml(&text, &d.join("scene.toml")).unwrap();
    let cache = Cache::new(d.join("cache"));
    let plan = Plan::new(&scene, &cache, Purpose::Export).unwrap();
    let baked = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
    let out = d.join(format!("out-{technique}"));
    let manifest = export(&scene, &plan, 0, &baked, &out, y_down).unwrap();
    (manifest, out)
}

fn names(m: &Manifest) -> Vec<&str> {
    m.files.iter().map(|f| f.file.as_str()).collect()
}

#[test]
fn each_technique_exports_exactly_its_maps() {
    let d = dir("exactly");
    let (m, _) = bake(&d, "normal", "", false);
    assert_eq!(names(&m), vec!["normal.png"]);
    let (m, _) = bake(&d, "pom", "", false);
    assert_eq!(names(&m), vec!["height.png", "normal.png"]);
    let (m, _) = bake(&d, "cone", "", false);
    assert_eq!(names(&m), vec!["height.png", "normal.png", "cone.exr"]);
    let (m, _) = bake(&d, "relaxed-cone", "", false);
    assert_eq!(names(&m), vec!["height.png", "normal.png", "relaxed-cone.exr"]);
    let (m, _) = bake(&d, "maxmip", "", false);
    // 24 -> 12 -> 6 -> 3 -> 2 -> 1 entries (Wrap: one entry per cell).
    assert_eq!(
        names(&m),
        vec!["height.png", "normal.png", "minmax_0.exr", "minmax_1.exr", "minmax_2.exr", "minmax_3.exr", "minmax_4.exr", "minmax_5.exr"]
    );
    let (m, _) = bake(&d, "normal", "[shadows]\nkind = \"horizon\"\ndirections = 8\n", false);
    assert_eq!(names(&m), vec!["normal.png", "horizon_0.png", "horizon_1.png", "ao.png"]);
    let (m, _) = bake(&d, "none", "", false);
    assert!(m.files.is_empty());
}

#[test]
fn the_manifest_reads_back_and_matches_the_files() {
    let d = dir("readback");
    let (written, out) = bake(&d, "cone", "[shadows]\nkind = \"horizon\"\ndirections = 8\n", false);
    let m = Manifest::read(&out.join("manifest.json")).unwrap();
    assert_eq!(m, written);
    assert_eq!(m.technique, "cone");
    assert_eq!(m.conventions.normal_y, "Y+");
    assert_eq!(m.conventions.height_or_depth, "height");
    assert_eq!(m.conventions.amplitude, 0.05);
    assert_eq!(m.conventions.address_mode, "repeat");
    assert!(!m.conventions.srgb);
    for f in &m.files {
        let path = out.join(&f.file);
        assert!(path.is_file(), "{} is listed but missing", f.file);
        let r = read_raster(&path, &Limits::default()).unwrap();
        assert_eq!((r.width, r.height), (f.width, f.height), "{}", f.file);
        assert_eq!(usize::from(r.channels), f.channels.len(), "{}", f.file);
        let expect = if f.file.ends_with(".png") { ["png-unorm8", "png-unorm16"].contains(&f.encoding.as_str()) } else { f.encoding == "exr-f32" };
        assert!(expect, "{}: {}", f.file, f.encoding);
        // PNG values decode into the stated range.
        if f.map == "normal" {
            for t in r.data.chunks_exact(3) {
                let n = glam::Vec3::new(t[0], t[1], t[2]) * 2.0 - 1.0;
                assert!((n.length() - 1.0).abs() < 0.02, "{}: {n}", f.file);
                assert!(n.z > 0.0);
            }
        } else if f.map == "cone" {
            assert!(r.data.iter().all(|v| *v >= f.value_range[0] && *v <= f.value_range[1]));
        } else {
            assert!(r.data.iter().all(|v| (f.value_range[0]..=f.value_range[1]).contains(v)), "{}", f.file);
        }
        if f.map == "horizon" {
            let az = f.azimuths_degrees.as_ref().expect("horizon files state their azimuths");
            let i = f.level.unwrap() as f32;
            assert_eq!(az, &[0.0, 45.0, 90.0, 135.0].map(|a| a + 180.0 * i).to_vec());
        }
    }
    // Nothing but the listed files and the manifest.
    let mut on_disk: Vec<String> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    on_disk.sort();
    let mut listed: Vec<String> = m.files.iter().map(|f| f.file.clone()).chain(["manifest.json".to_string()]).collect();
    listed.sort();
    assert_eq!(on_disk, listed);
}

#[test]
fn a_y_down_export_flips_green_and_says_so() {
    let d = dir("ydown");
    let (up, out_up) = bake(&d, "normal", "", false);
    let up_r = read_raster(&out_up.join("normal.png"), &Limits::default()).unwrap();
    let d2 = dir("ydown2");
    let (down, out_down) = bake(&d2, "normal", "", true);
    let down_r = read_raster(&out_down.join("normal.png"), &Limits::default()).unwrap();
    assert_eq!((up.conventions.normal_y.as_str(), down.conventions.normal_y.as_str()), ("Y+", "Y-"));
    let mut differs = false;
    for (a, b) in up_r.data.chunks_exact(3).zip(down_r.data.chunks_exact(3)) {
        assert!((a[0] - b[0]).abs() < 1e-6 && (a[2] - b[2]).abs() < 1e-6);
        // 8-bit green: g and 1 - g agree within one step.
        assert!((a[1] + b[1] - 1.0).abs() <= 1.0 / 255.0 + 1e-6, "{} {}", a[1], b[1]);
        differs |= (a[1] - b[1]).abs() > 0.1;
    }
    assert!(differs, "the bricks have slopes along v");
}

#[test]
fn the_manifest_records_the_render_settings() {
    let d = dir("settings");
    // The keys after `name` belong to [technique] until [shadows] opens.
    let extra = "depth_offset = true\nfade = [1.0, 2.5]\n[shadows]\nkind = \"horizon\"\ndirections = 4\nparallax = true\nformat = \"float\"\n";
    let (written, out) = bake(&d, "pom", extra, false);
    let m = Manifest::read(&out.join("manifest.json")).unwrap();
    assert_eq!(m, written);
    let r = m.render.expect("render settings");
    assert_eq!(r.shadows, "horizon+parallax");
    assert!(r.depth_offset && !r.silhouette && !r.mip_steps);
    assert_eq!(r.fade, Some([1.0, 2.5]));
    assert_eq!(r.horizon_format, "float");
    let (plain, _) = bake(&d, "normal", "", false);
    let r = plain.render.expect("render settings");
    assert_eq!((r.shadows.as_str(), r.depth_offset, r.fade, r.horizon_format.as_str()), ("none", false, None, "rgba8"));
}
