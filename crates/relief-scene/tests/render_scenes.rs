//! Every example scene in scenes/ plans, bakes and renders (small), and the pictures show
//! something: the mesh covers pixels and is lit. Skipped, with a message, without an adapter
//! (a failure under `RELIEF_REQUIRE_GPU=1`, as in CI).

use std::path::{Path, PathBuf};

use relief_scene::render::prepare;
use relief_scene::{Cache, Plan, Product, Purpose, Scene, StageBakers, execute};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

use relief_testkit::renderer;

fn temp_cache(name: &str) -> Cache {
    let dir = std::env::temp_dir().join(format!("relief-scene-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    Cache::new(dir)
}

#[test]
fn every_scene_renders() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .expect("scenes/ exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 3, "scenes/ holds {} scene files", files.len());
    let Some(renderer) = renderer("every_scene_renders") else { return };
    eprintln!("rendering on {}", renderer.adapter_info().summary());
    let cache = temp_cache("render-scenes");
    for file in &files {
        let scene = Scene::load(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let plan = Plan::new(&scene, &cache, Purpose::Render).unwrap();
        let run = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
        let prepared = prepare(&scene, &plan, 0, &run).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let image = prepared.render(&renderer, 64, 64).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        assert_eq!((image.width(), image.height()), (64, 64));
        // The background is a flat dark grey; the lit mesh must cover a good part of the frame and
        // show more than one shade.
        let bg = image.pixel(0, 0);
        let px: Vec<[u8; 4]> = (0..64 * 64).map(|k| image.pixel(k % 64, k / 64)).collect();
        let covered = px.iter().filter(|p| **p != bg).count();
        let brightest = px.iter().map(|p| p[0].max(p[1]).max(p[2])).max().unwrap_or(0);
        eprintln!("{}: {covered} of 4096 pixels covered, brightest {brightest}", file.display());
        assert!(covered > 400, "{}: only {covered} pixels differ from the background", file.display());
        let bg_level = bg[0].max(bg[1]).max(bg[2]);
        assert!(
            brightest > bg_level.saturating_add(20),
            "{}: the picture is dark (brightest {brightest}, background {bg_level})",
            file.display()
        );
    }
    let _ = std::fs::remove_dir_all(cache.dir());
}

/// The example scene `file`, planned and baked for a render in a fresh cache (removed after).
fn baked_for_render(file: &str, f: impl FnOnce(&Scene, &Plan, &relief_scene::Baked)) {
    let cache = temp_cache(file);
    let scene = Scene::load(&scenes_dir().join(file)).unwrap();
    let plan = Plan::new(&scene, &cache, Purpose::Render).unwrap();
    let run = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
    f(&scene, &plan, &run);
    let _ = std::fs::remove_dir_all(cache.dir());
}

#[test]
fn scene_normal_maps_carry_their_mip_chain() {
    // No adapter needed: the material is built on the CPU. Minified, a normal map without mips
    // aliases; with them each level is the unnormalised mean of the texels below it, shorter
    // than 1 where the bumps disagree, which the renderer's Toksvig correction reads.
    baked_for_render("bumpy-sphere.toml", |scene, plan, run| {
        let prepared = prepare(scene, plan, 0, run).unwrap();
        let map = prepared.material.normal_map.as_ref().expect("the normal technique has a normal map");
        let (w, h) = (map.width(), map.height());
        // The unnormalised mean of each level: the normal times its length.
        let means = |l: &relief_normal::MipLevel| -> Vec<glam::Vec3> {
            l.normals.as_slice().iter().zip(&l.length).map(|(n, len)| *n * *len).collect()
        };
        let mips = &prepared.material.normal_mips;
        assert_eq!(mips.len() as u32 + 1, 32 - w.max(h).leading_zeros(), "{w}x{h}: a full chain down to 1x1");
        assert_eq!(mips.last().unwrap().length.len(), 1);
        // Level 1 texel (0, 0) is the mean of level 0's top-left 2x2 block (even sizes: equal weights).
        assert!(w % 2 == 0 && h % 2 == 0, "{w}x{h}");
        let l0 = map.as_slice();
        let mean = (l0[0] + l0[1] + l0[w as usize] + l0[w as usize + 1]) / 4.0;
        let level1 = means(&mips[0]);
        assert!((level1[0] - mean).length() < 1e-5, "{:?} vs {mean:?}", level1[0]);
        let shortest = level1.iter().map(|n| n.length()).fold(1.0f32, f32::min);
        assert!(shortest < 0.999, "the bumps make some level-1 means shorter than 1 ({shortest})");
        assert!(mips.iter().flat_map(means).all(|n| n.is_finite() && n.length() <= 1.0 + 1e-5));
    });
}

#[test]
fn a_render_bakes_only_what_it_draws() {
    // The horizon scene's export carries an ambient-occlusion map; its render plan leaves it out
    // (the renderer reads the horizon maps themselves) and still prepares.
    baked_for_render("rocks-horizon.toml", |scene, plan, run| {
        assert_eq!(plan.scenes[0].ambient_occlusion, None);
        assert!(!plan.bakes.iter().any(|b| b.product == Product::AmbientOcclusion));
        assert_eq!(run.products.len(), plan.bakes.len());
        let prepared = prepare(scene, plan, 0, run).unwrap();
        assert!(prepared.material.horizon_map.is_some());
        let export = Plan::new(scene, &Cache::new(std::env::temp_dir()), Purpose::Export).unwrap();
        assert!(export.scenes[0].ambient_occlusion.is_some(), "the export plan keeps the AO map");
        assert!(matches!(prepare(scene, &export, 0, run), Err(relief_scene::render::RenderSceneError::NotForRender)));
    });
}

#[test]
fn gltf_meshes_go_where_the_files_nodes_place_them() {
    // A plane placed twice by the file's scene: once moved and turned, once under a scaled
    // parent. No renderer is needed to see where the meshes go.
    let dir = std::env::temp_dir().join(format!("relief-scene-nodes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let plane = relief_tangent::shapes::plane(1, 1);
    let file = relief_io::gltf::GltfFile::from_primitives(&[relief_io::gltf::PrimitiveSpec::new(&plane)]);
    let mut json: serde_json::Value = serde_json::from_slice(&file.to_bytes(false).unwrap()).unwrap();
    json["nodes"] = serde_json::json!([
        {"mesh": 0, "translation": [2.0, 0.0, 0.0], "rotation": [0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2, std::f32::consts::FRAC_1_SQRT_2]},
        {"scale": [3.0, 3.0, 3.0], "children": [2]},
        {"mesh": 0, "translation": [0.0, 1.0, 0.0]}
    ]);
    json["scenes"] = serde_json::json!([{"nodes": [0, 1]}]);
    json["scene"] = serde_json::json!(0);
    std::fs::write(dir.join("two.gltf"), serde_json::to_vec(&json).unwrap()).unwrap();
    let scene = Scene::from_toml("[mesh]\ngltf = \"two.gltf\"\n[material.procedural]\nsize = 8\nwaves = {}\n[technique]\nname = \"normal\"\n", &dir.join("scene.toml")).unwrap();
    let parts = relief_scene::render::meshes(&scene).unwrap();
    let origins: Vec<glam::Vec3> = parts.iter().map(|(_, t)| t.transform_point3(glam::Vec3::ZERO)).collect();
    assert_eq!(parts.len(), 2, "{origins:?}");
    assert!(origins[0].abs_diff_eq(glam::vec3(2.0, 0.0, 0.0), 1e-5), "{origins:?}");
    assert!(origins[1].abs_diff_eq(glam::vec3(0.0, 3.0, 0.0), 1e-5), "{origins:?}");
    // The quarter turn about z sends the first plane's +x to +y.
    assert!(parts[0].1.transform_vector3(glam::Vec3::X).abs_diff_eq(glam::Vec3::Y, 1e-5));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_pbr_scene_keeps_its_parallax_and_horizon_shadows() {
    // The same relief (POM, horizon shadows) under Blinn-Phong and under glTF's BRDF as a rough
    // and a smooth metal: the material carries the scene's shading, and each draws lit.
    let Some(renderer) = renderer("a_pbr_scene_keeps_its_parallax_and_horizon_shadows") else { return };
    let dir = std::env::temp_dir().join(format!("relief-scene-pbr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cache = temp_cache("pbr-scene");
    let rest = "[mesh]\nprimitive = \"plane\"\n[material.procedural]\nsize = 32\nbumps = { columns = 4, rows = 4 }\n[technique]\nname = \"pom\"\n[shadows]\nkind = \"horizon\"\n[camera]\neye = [0.0, 1.6, 2.6]\ntarget = [0.0, 0.0, 0.0]\n[[light]]\nkind = \"directional\"\ndirection = [-0.3, -0.6, -0.5]\n";
    let draw = |material: &str| {
        let scene = Scene::from_toml(&format!("[material]\nalbedo = [0.9, 0.6, 0.3]\n{material}{rest}"), &dir.join("s.toml")).unwrap();
        let plan = Plan::new(&scene, &cache, Purpose::Render).unwrap();
        let run = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
        let prepared = prepare(&scene, &plan, 0, &run).unwrap();
        (prepared.material.clone(), prepared.render(&renderer, 64, 64).unwrap())
    };
    let (blinn, b) = draw("");
    let (rough, r) = draw("shading = \"pbr\"\nmetallic = 1.0\nroughness = 0.8\n");
    let (smooth, s) = draw("shading = \"pbr\"\nmetallic = 1.0\nroughness = 0.2\n");
    assert_eq!(blinn.shading, relief_render::Shading::BlinnPhong);
    assert_eq!((rough.shading, rough.metallic, rough.roughness), (relief_render::Shading::Pbr, 1.0, 0.8));
    assert!(rough.horizon_map.is_some() && rough.technique == relief_render::Technique::Occlusion);
    assert_eq!(smooth.roughness, 0.2);
    let stats = |img: &relief_render::RgbaImage| {
        let bg = img.pixel(0, 0);
        let px: Vec<[u8; 4]> = (0..64 * 64).map(|k| img.pixel(k % 64, k / 64)).filter(|p| *p != bg).collect();
        let brightest = px.iter().map(|p| p[0]).max().unwrap_or(0);
        (px.len(), brightest)
    };
    let ((nb, _), (nr, br), (ns, bs)) = (stats(&b), stats(&r), stats(&s));
    eprintln!("pbr scene: blinn {nb} px, rough metal {nr} px brightest {br}, smooth metal {ns} px brightest {bs}");
    assert!(nb > 300 && nr == nb && ns == nb, "{nb} {nr} {ns}");
    assert!(b.as_bytes() != r.as_bytes() && r.as_bytes() != s.as_bytes());
    assert!(br > 60, "the rough metal is dark: {br}");
    let _ = std::fs::remove_dir_all(cache.dir());
    let _ = std::fs::remove_dir_all(&dir);
}
