//! `[material] normal_from_mesh`: a scene's normal map baked from a detailed mesh onto the scene's
//! own mesh (relief-bake's high -> low bake), planned, keyed by both meshes and cached like every
//! other product, in a render and in an export.

use std::path::{Path, PathBuf};

use relief_io::gltf::{GltfFile, PrimitiveSpec};
use relief_scene::{Cache, Plan, Product, ProductData, Purpose, Recipe, Scene, StageBakers, execute};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-nfm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A detailed unit sphere, its vertex normals tilted toward `+x` by `tilt` (0: the sphere's own).
fn high_sphere(path: &Path, tilt: f32) {
    let mut m = relief_tangent::shapes::uv_sphere(96, 48);
    for n in &mut m.normals {
        let v = glam::Vec3::from(*n) + glam::Vec3::X * tilt;
        *n = v.normalize().to_array();
    }
    GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&m) }]).write(path).unwrap();
}

fn scene(dir: &Path, extra: &str) -> Result<Scene, relief_scene::SceneError> {
    let text = format!(
        "[mesh]\nprimitive = \"sphere\"\n[material]\nnormal_from_mesh = \"high.glb\"\nnormal_size = 32\n{extra}[technique]\nname = \"normal\"\n"
    );
    Scene::from_toml(&text, &dir.join("scene.toml"))
}

fn normal_bake(plan: &Plan) -> &relief_scene::Bake {
    plan.bakes.iter().find(|b| b.product == Product::NormalMap).expect("a normal-map bake")
}

/// Mean angle of the map's normals from +Z, degrees.
fn mean_tilt(plan: &Plan, cache: &Cache) -> f64 {
    let run = execute(plan, cache, &StageBakers, &mut |_, _| {}).unwrap();
    let k = plan.bakes.iter().position(|b| b.product == Product::NormalMap).unwrap();
    let Some(ProductData::NormalMap(map)) = run.get(k) else { panic!("not a normal map") };
    assert_eq!((map.width(), map.height()), (32, 32));
    let a: f64 = map.as_slice().iter().map(|n| f64::from(n.z.clamp(-1.0, 1.0).acos().to_degrees())).sum();
    a / map.as_slice().len() as f64
}

#[test]
fn the_normal_map_is_baked_from_the_detailed_mesh_and_keyed_by_it() {
    let d = dir("plan");
    high_sphere(&d.join("high.glb"), 0.0);
    let cache = Cache::new(d.join("cache"));
    let s = scene(&d, "").unwrap();
    let plan = Plan::new(&s, &cache, Purpose::Render).unwrap();
    let bake = normal_bake(&plan);
    assert!(matches!(bake.recipe, Recipe::NormalFromMesh { size: 32, .. }), "{:?}", bake.recipe);
    // No heights are baked for it, and the render takes its mip chain from it.
    assert!(plan.bakes.iter().all(|b| b.product != Product::Height));
    assert!(plan.bakes.iter().any(|b| b.product == Product::NormalMips));
    // The same sphere, finer: the map is flat to a fraction of a degree.
    let flat = mean_tilt(&plan, &cache);
    eprintln!("normal_from_mesh: the fine sphere on the 64x32 sphere: mean {flat:.3} degrees from +Z");
    assert!(flat < 1.0, "{flat}");
    // A second plan finds it cached.
    assert!(normal_bake(&Plan::new(&s, &cache, Purpose::Render).unwrap()).cached);
    // Another detailed mesh is another bake, and the map follows its normals.
    high_sphere(&d.join("high.glb"), 0.3);
    let plan2 = Plan::new(&scene(&d, "").unwrap(), &cache, Purpose::Render).unwrap();
    assert_ne!(normal_bake(&plan2).key, bake.key);
    assert!(!normal_bake(&plan2).cached);
    let tilted = mean_tilt(&plan2, &cache);
    eprintln!("normal_from_mesh: normals tilted by 0.3 along +x: mean {tilted:.3} degrees from +Z");
    assert!(tilted > 10.0 * flat.max(0.5), "{tilted} vs {flat}");
    // An export writes it too.
    let export = Plan::new(&scene(&d, "").unwrap(), &cache, Purpose::Export).unwrap();
    assert!(matches!(normal_bake(&export).recipe, Recipe::NormalFromMesh { .. }));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_normal_from_mesh_keys_are_clear_errors() {
    let d = dir("bad");
    // Missing file: names the key and the file.
    let e = scene(&d, "").unwrap_err().to_string();
    assert!(e.contains("normal_from_mesh") && e.contains("high.glb"), "{e}");
    high_sphere(&d.join("high.glb"), 0.0);
    std::fs::write(d.join("n.png"), b"").unwrap();
    let e = scene(&d, "normal_map = \"n.png\"\n").unwrap_err().to_string();
    assert!(e.contains("not both"), "{e}");
    let e = Scene::from_toml("[material]\nnormal_size = 8\n", &d.join("scene.toml")).unwrap_err().to_string();
    assert!(e.contains("normal_from_mesh"), "{e}");
    let text = "[mesh]\nprimitive = \"sphere\"\n[material]\nnormal_from_mesh = \"high.glb\"\nnormal_size = 0\n";
    assert!(Scene::from_toml(text, &d.join("scene.toml")).unwrap_err().to_string().contains("normal_size"));
    // A file that is not a glTF fails at the bake, with the file named by the planner's key.
    std::fs::write(d.join("high.glb"), b"not a glb").unwrap();
    let s = scene(&d, "").unwrap();
    let cache = Cache::new(d.join("cache"));
    let plan = Plan::new(&s, &cache, Purpose::Render).unwrap();
    assert!(execute(&plan, &cache, &StageBakers, &mut |_, _| {}).is_err());
    let _ = std::fs::remove_dir_all(&d);
}
