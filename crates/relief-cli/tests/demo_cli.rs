//! `relief demo -o DIR`: every tile and the contact sheet are PNGs of the expected size, normal
//! mapping changes the sphere, and parallax changes the brick plane. Without a graphics adapter
//! the program must fail with the renderer's one-line message, and the test then says it skipped
//! (or fails, under `RELIEF_REQUIRE_GPU=1`).

use std::path::{Path, PathBuf};
use std::process::Command;

const TILES: [&str; 10] = [
    "01-sphere-smooth",
    "02-sphere-normal",
    "03-bricks-none",
    "04-bricks-offset-limited",
    "05-bricks-pom",
    "06-bricks-relief",
    "07-bricks-maxmip",
    "08-bricks-horizon",
    "09-sphere-silhouette",
    "10-gltf-model",
];

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("relief-demo-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn read(path: &Path) -> relief_io::Raster {
    relief_io::read_raster(path, &relief_io::Limits::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Mean absolute difference per channel value, in 0..=1.
fn mean_diff(a: &relief_io::Raster, b: &relief_io::Raster) -> f32 {
    assert_eq!((a.width, a.height, a.channels), (b.width, b.height, b.channels));
    a.data.iter().zip(&b.data).map(|(x, y)| (x - y).abs()).sum::<f32>() / a.data.len() as f32
}

#[test]
fn demo_writes_tiles_sheet_and_plan() {
    let out = temp("out");
    let cache = temp("cache");
    let result = Command::new(env!("CARGO_BIN_EXE_relief"))
        .args(["demo", "-o"])
        .arg(&out)
        .arg("--cache")
        .arg(&cache)
        .output()
        .expect("relief runs");
    let stdout = String::from_utf8_lossy(&result.stdout);
    let stderr = String::from_utf8_lossy(&result.stderr);
    if !result.status.success() {
        // The one acceptable failure: no adapter, reported in one line with what to install.
        assert_eq!(result.status.code(), Some(1), "stderr: {stderr}");
        assert!(stderr.contains("no graphics adapter") && stderr.contains("mesa-vulkan-drivers"), "stderr: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "stderr: {stderr}");
        assert!(!out.join("contact-sheet.png").exists());
        relief_testkit::skip(&format!("SKIPPED demo_writes_tiles_sheet_and_plan: {}", stderr.trim()));
        return;
    }
    assert!(stdout.contains("rendering on"), "stdout: {stdout}");
    assert!(stdout.contains(&out.display().to_string()), "stdout: {stdout}");

    let tiles: Vec<relief_io::Raster> = TILES.iter().map(|t| read(&out.join(format!("{t}.png")))).collect();
    for (name, t) in TILES.iter().zip(&tiles) {
        assert_eq!((t.width, t.height), (256, 256), "{name}");
    }
    let sheet = read(&out.join("contact-sheet.png"));
    // 4 columns and 3 rows of 256 px tiles with 4 px gaps.
    assert_eq!((sheet.width, sheet.height), (4 * 256 + 5 * 4, 3 * 256 + 4 * 4));
    let plan = std::fs::read_to_string(out.join("plan.txt")).expect("plan.txt");
    assert!(plan.contains("pipeline variants") && plan.contains("horizon maps (8 directions)"), "{plan}");
    assert!(plan.contains("min-max pyramid"), "{plan}");

    let smooth_vs_bumps = mean_diff(&tiles[0], &tiles[1]);
    eprintln!("sphere: normal mapping changes {smooth_vs_bumps:.4} per channel on average");
    assert!(smooth_vs_bumps > 0.003, "the normal-mapped sphere looks like the smooth one ({smooth_vs_bumps})");
    for k in 3..7 {
        let d = mean_diff(&tiles[2], &tiles[k]);
        eprintln!("{}: differs from no parallax by {d:.4}", TILES[k]);
        assert!(d > 0.003, "{} looks like the no-parallax tile ({d})", TILES[k]);
    }
    let shadow = mean_diff(&tiles[5], &tiles[7]);
    assert!(shadow > 0.003, "horizon shadows change nothing ({shadow})");
    // The glTF model tile: the torus drawn (a good share of the tile is not the background),
    // and the model and its height map written beside the tiles, opening with its materials.
    let m = &tiles[9];
    let bg: Vec<f32> = m.data[..4].to_vec();
    let drawn = m.data.chunks_exact(4).filter(|p| p.iter().zip(&bg).any(|(a, b)| (a - b).abs() > 0.02)).count();
    assert!(drawn > 256 * 256 / 10, "the model covers {drawn} pixels");
    let model = relief_scene::Model::load(&out.join("bricks.glb")).expect("the demo's model opens");
    assert!(model.parts[0].gltf_material.relief.is_some() && out.join("bricks_height.png").is_file());

    // A second run bakes nothing: everything comes from the cache.
    let again = Command::new(env!("CARGO_BIN_EXE_relief")).args(["demo", "-o"]).arg(&out).arg("--cache").arg(&cache).output().unwrap();
    assert!(again.status.success());
    let again = String::from_utf8_lossy(&again.stdout);
    assert!(again.contains("baked nothing"), "{again}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&cache);
}

#[test]
fn render_rejects_bad_size_in_one_line() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/bumpy-sphere.toml");
    let out = temp("bad-size").join("x.png");
    for size in ["0x10", "ax3", "640"] {
        let r = Command::new(env!("CARGO_BIN_EXE_relief"))
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .args(["--size", size])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{size}: {stderr}");
        assert!(stderr.starts_with("relief: ") && stderr.trim().lines().count() == 1, "{stderr}");
        assert!(!out.exists());
    }
}

#[test]
fn render_refuses_to_overwrite_its_scene() {
    let dir = temp("overwrite");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(&scene, "[mesh]\nprimitive = \"sphere\"\n[technique]\nname = \"none\"\n").unwrap();
    let r = Command::new(env!("CARGO_BIN_EXE_relief")).arg("render").arg(&scene).arg("-o").arg(&scene).output().unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("relief: "), "{stderr}");
    assert!(std::fs::read_to_string(&scene).unwrap().contains("sphere"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn render_writes_a_scene_then_hits_the_cache() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/bumpy-sphere.toml");
    let dir = temp("render");
    let cache = dir.join("cache");
    let out = dir.join("sphere.png");
    let run = || {
        Command::new(env!("CARGO_BIN_EXE_relief"))
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .args(["--size", "96x64", "--cache"])
            .arg(&cache)
            .output()
            .unwrap()
    };
    let first = run();
    let stderr = String::from_utf8_lossy(&first.stderr);
    if !first.status.success() && stderr.contains("no graphics adapter") {
        relief_testkit::skip(&format!("SKIPPED render_writes_a_scene_then_hits_the_cache: {}", stderr.trim()));
        return;
    }
    assert!(first.status.success(), "{stderr}");
    let line = String::from_utf8_lossy(&first.stdout);
    assert!(line.contains("96x64") && line.contains("baked height field, normal map"), "{line}");
    let img = read(&out);
    assert_eq!((img.width, img.height), (96, 64));
    let second = run();
    assert!(second.status.success());
    let line = String::from_utf8_lossy(&second.stdout);
    assert!(line.contains("baked nothing; from the cache height field, normal map"), "{line}");
    let _ = std::fs::remove_dir_all(&dir);
}
