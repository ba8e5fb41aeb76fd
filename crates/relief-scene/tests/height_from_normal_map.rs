//! `[material] height = "from-normal-map"`: a material with a normal map and no height map gets
//! heights integrated from the map (relief-normal's inverse), so parallax, cones and horizons work
//! on it; the heights follow the true field the map was made from.

use std::path::{Path, PathBuf};

use relief_field::procedural::Bumps;
use relief_field::{Edge, Surface};
use relief_normal::{Filter, NormalOptions, Threads, normal_map};
use relief_scene::{Cache, Plan, Product, ProductData, Purpose, Recipe, Scene, StageBakers, execute};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-hfn-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The bumps' normal map (amplitude 0.05, tiling) as a 16-bit PNG, with the field it came from.
fn write_normal_map(path: &Path) -> relief_field::HeightField {
    let field = Bumps::default().generate(64, 64).unwrap();
    let surface = Surface::new(field.clone(), 0.05, Edge::Wrap).unwrap();
    let map = normal_map(&surface, &NormalOptions { filter: Filter::Central, depth: false, threads: Threads::All });
    let data = map.as_slice().iter().flat_map(|n| [0.5 * n.x + 0.5, 0.5 * n.y + 0.5, 0.5 * n.z + 0.5]).collect();
    let raster = relief_io::Raster { width: 64, height: 64, channels: 3, data };
    relief_io::write_raster(path, &raster, relief_io::Encoding::U16).unwrap();
    field
}

fn scene(dir: &Path, material: &str, technique: &str) -> Result<Scene, relief_scene::SceneError> {
    let text = format!("[material]\n{material}amplitude = 0.05\n[technique]\nname = \"{technique}\"\n");
    Scene::from_toml(&text, &dir.join("scene.toml"))
}

#[test]
fn heights_from_the_normal_map_follow_the_field_it_came_from() {
    let d = dir("run");
    let truth = write_normal_map(&d.join("n.png"));
    let cache = Cache::new(d.join("cache"));
    let s = scene(&d, "normal_map = \"n.png\"\nheight = \"from-normal-map\"\n", "pom").unwrap();
    let plan = Plan::new(&s, &cache, Purpose::Render).unwrap();
    let k = plan.bakes.iter().position(|b| b.product == Product::Height).expect("a height bake");
    assert!(matches!(plan.bakes[k].recipe, Recipe::HeightFromNormals { .. }), "{:?}", plan.bakes[k].recipe);
    // The lighting keeps the supplied map: no normal map is baked from the rebuilt heights.
    assert!(plan.bakes.iter().all(|b| !matches!(b.recipe, Recipe::NormalMap { .. })));
    let run = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
    let Some(ProductData::Height(h)) = run.get(k) else { panic!("not heights") };
    // Both in [0, 1]: the rebuilt field against the true one, each shifted to its mean.
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let (a, b) = (h.as_slice(), truth.as_slice());
    let (ma, mb) = (mean(a), mean(b));
    let err = a.iter().zip(b).map(|(x, y)| ((x - ma) - (y - mb)).abs()).sum::<f32>() / a.len() as f32;
    eprintln!("height from normal map: mean |difference| {err:.4} of the height range");
    assert!(err < 0.05, "{err}");
    // A flat map read as the field would not pass: the check can fail.
    let flat_err = b.iter().map(|y| (y - mb).abs()).sum::<f32>() / b.len() as f32;
    assert!(flat_err > 4.0 * err, "{flat_err} vs {err}");
    // Cached: a second plan bakes nothing new for it.
    assert!(Plan::new(&s, &cache, Purpose::Render).unwrap().bakes[k].cached);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn from_normal_map_needs_a_normal_map_and_no_other_heights() {
    let d = dir("bad");
    write_normal_map(&d.join("n.png"));
    let e = scene(&d, "height = \"from-normal-map\"\n", "pom").unwrap_err().to_string();
    assert!(e.contains("normal_map"), "{e}");
    std::fs::copy(d.join("n.png"), d.join("h.png")).unwrap();
    let e = scene(&d, "normal_map = \"n.png\"\nheight_map = \"h.png\"\nheight = \"from-normal-map\"\n", "pom").unwrap_err().to_string();
    assert!(e.contains("from-normal-map"), "{e}");
    let e = scene(&d, "normal_map = \"n.png\"\nheight = \"from-the-sky\"\n", "pom").unwrap_err().to_string();
    assert!(e.contains("material.height"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}
