//! Parallax and horizon shadows on a glTF model's own materials: heights named from outside
//! (`Model::with_heights`), in the material's extras, or rebuilt from its normal map; every
//! material's bakes planned and cached like a scene's. The GPU tests are skipped, with a
//! message, without an adapter (a failure under `RELIEF_REQUIRE_GPU=1`).

use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_field::procedural::Bumps;
use relief_field::{Edge, Surface};
use relief_io::gltf::{GltfFile, ImageSource, PrimitiveSpec, json};
use relief_normal::{Filter, NormalOptions, Threads};
use relief_render::{Camera, Light, Lights, RgbaImage, Technique};
use relief_scene::{Cache, HeightOverride, MaterialKey, Model, ModelHeight, Product, Recipe, SceneError, Shadows, StageBakers, error_chain};
use relief_tangent::shapes;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-model-height-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

use relief_testkit::renderer;

/// A 16-bit grey height PNG (row 0 at v = 0, relief's convention; relief-io flips the file).
fn write_height(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> f32) {
    let data = (0..h).flat_map(|j| (0..w).map(move |i| (i, j))).map(|(i, j)| f(i, j)).collect();
    relief_io::write_raster(path, &relief_io::Raster { width: w, height: h, channels: 1, data }, relief_io::Encoding::U16).unwrap();
}

fn texture(index: usize) -> json::texture::Info {
    json::texture::Info { index: json::Index::new(index as u32), tex_coord: 0, extensions: None, extras: Default::default() }
}

fn normal_texture(index: usize) -> json::material::NormalTexture {
    json::material::NormalTexture { index: json::Index::new(index as u32), scale: 1.0, tex_coord: 0, extensions: None, extras: Default::default() }
}

/// One unit quad in the XY plane facing +Z (u along +x, v along +y, one UV unit per world unit)
/// with one material drawing texture 0 as its base colour; `normal` adds texture 1 as its normal
/// texture; `extras` are the material's.
fn quad(textures: Vec<ImageSource>, normal: bool, extras: Option<&str>) -> GltfFile {
    let mesh = shapes::plane(1, 1);
    let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&mesh) }]);
    for t in textures {
        f.add_texture(t, None).unwrap();
    }
    let m = f.add_material(json::Material {
        name: Some("wall".into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_texture: Some(texture(0)),
            metallic_factor: json::material::StrengthFactor(0.0),
            ..Default::default()
        },
        normal_texture: normal.then(|| normal_texture(1)),
        extras: extras.map(|e| json::extras::RawValue::from_string(e.to_string()).unwrap()),
        ..Default::default()
    });
    f.set_material(0, 0, Some(m));
    f
}

/// A 64x1 base colour: red for u < 0.5, blue beyond.
fn red_blue() -> ImageSource {
    let texels = (0..64).map(|i| if i < 32 { [255, 0, 0, 255] } else { [0, 0, 255, 255] }).collect();
    ImageSource::Embedded { width: 64, height: 1, texels }
}

/// An 8x8 checker of light and dark grey.
fn checker() -> ImageSource {
    let texels = (0..64u32).map(|k| if ((k % 8) + (k / 8)) % 2 == 0 { [230, 230, 230, 255] } else { [60, 60, 60, 255] }).collect();
    ImageSource::Embedded { width: 8, height: 8, texels }
}

/// A camera on `eye` looking at the quad's centre, one white light along `towards`, a dim ambient.
fn stage(mut model: Model, eye: Vec3, towards: Vec3) -> Model {
    model.scene.camera = Camera::looking_at(eye, Vec3::ZERO);
    model.scene.lights = Lights { ambient: Vec3::splat(0.05), lights: vec![Light::Directional { towards: towards.normalize(), color: Vec3::ONE }] };
    model
}

fn mean_abs_diff(a: &RgbaImage, b: &RgbaImage) -> f32 {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    a.iter().zip(b).map(|(&x, &y)| (f32::from(x) - f32::from(y)).abs()).sum::<f32>() / a.len() as f32
}

/// The column (with sub-pixel interpolation) along row `y` where red gives way to blue.
fn red_blue_edge(image: &RgbaImage, y: u32) -> f32 {
    let d = |x: u32| {
        let p = image.pixel(x, y);
        f32::from(p[0]) - f32::from(p[2])
    };
    for x in 1..image.width() {
        let (a, b) = (d(x - 1), d(x));
        if a > 0.0 && b <= 0.0 {
            return (x - 1) as f32 + a / (a - b) + 0.5;
        }
    }
    panic!("no red-blue edge on row {y}");
}

/// The pixel column where the camera sees the world point `p`.
fn column(cam: &Camera, w: u32, h: u32, p: Vec3) -> f32 {
    let clip = cam.view_projection(w, h) * p.extend(1.0);
    (clip.x / clip.w * 0.5 + 0.5) * w as f32
}

#[test]
fn a_named_height_map_shifts_the_picture_by_the_offset_equation() {
    let Some(renderer) = renderer("a_named_height_map_shifts_the_picture_by_the_offset_equation") else { return };
    let d = dir("shift");
    let path = d.join("m.glb");
    quad(vec![red_blue()], false, None).write(&path).unwrap();
    // All texels at height 0: the whole texture lies `amplitude` below the quad.
    write_height(&d.join("deep.png"), 16, 16, |_, _| 0.0);
    let amplitude = 0.2;
    let over = HeightOverride { material: MaterialKey::Name("wall".into()), height_map: Some(d.join("deep.png")), depth: false, amplitude: Some(amplitude) };
    let (w, h) = (128, 96);
    let eye = Vec3::new(0.8, 0.0, 1.6);
    let cache = Cache::new(d.join("cache"));
    let flat = stage(Model::load(&path).unwrap(), eye, Vec3::Z);
    let flat_image = flat.render(&renderer, w, h).unwrap();
    let mut pom = stage(Model::load(&path).unwrap().with_heights(&[over]).unwrap().with_technique(Technique::Occlusion).unwrap(), eye, Vec3::Z);
    pom.bake(&cache, &StageBakers).unwrap();
    assert_eq!(pom.parts[0].material.technique, Technique::Occlusion);
    let pom_image = pom.render(&renderer, w, h).unwrap();
    let (e0, e1) = (red_blue_edge(&flat_image, h / 2), red_blue_edge(&pom_image, h / 2));
    // The lecture's offset: the ray from the eye through the quad's point x meets the floor
    // `amplitude` below at x - amplitude (e - x)_x / e_z. The edge (u = 0.5, x = 0) shows where
    // that is 0: x = amplitude e_x / (e_z + amplitude), toward the eye.
    let cam = pom.scene.camera;
    let x = amplitude * eye.x / (eye.z + amplitude);
    let (want0, want1) = (column(&cam, w, h, Vec3::ZERO), column(&cam, w, h, Vec3::new(x, 0.0, 0.0)));
    eprintln!("edge at column {e0:.2} flat (want {want0:.2}), {e1:.2} with pom (want {want1:.2}) on {}", renderer.adapter_info().summary());
    assert!((e0 - want0).abs() < 1.0, "{e0} vs {want0}");
    assert!(want1 - want0 > 5.0, "the probe must see a shift of several pixels");
    assert!((e1 - want1).abs() < 1.0, "{e1} vs {want1}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The bumps field (tiling) and its normal map as an embedded 8-bit texture, amplitude 0.05.
fn bumps_normal_texture() -> (relief_field::HeightField, ImageSource) {
    let field = Bumps::default().generate(64, 64).unwrap();
    let surface = Surface::new(field.clone(), 0.05, Edge::Wrap).unwrap();
    let map = relief_normal::normal_map(&surface, &NormalOptions { filter: Filter::Central, depth: false, threads: Threads::All });
    let byte = |c: f32| ((0.5 * c + 0.5) * 255.0).round().clamp(0.0, 255.0) as u8;
    let texels = map.as_slice().iter().map(|n| [byte(n.x), byte(n.y), byte(n.z), 255]).collect();
    (field, ImageSource::Embedded { width: 64, height: 64, texels })
}

#[test]
fn heights_rebuilt_from_the_normal_map_parallax_like_the_true_ones_and_cache() {
    let Some(renderer) = renderer("heights_rebuilt_from_the_normal_map_parallax_like_the_true_ones_and_cache") else { return };
    let d = dir("rebuilt");
    let path = d.join("m.glb");
    let (field, normals) = bumps_normal_texture();
    quad(vec![checker(), normals], true, None).write(&path).unwrap();
    let lo = field.as_slice().iter().copied().fold(f32::INFINITY, f32::min);
    let hi = field.as_slice().iter().copied().fold(f32::NEG_INFINITY, f32::max);
    // The true heights, scaled to [0, 1] as the rebuilt ones are, at the depth the map was made with.
    write_height(&d.join("true.png"), 64, 64, |i, j| (field.as_slice()[(j * 64 + i) as usize] - lo) / (hi - lo));
    let eye = Vec3::new(0.9, 0.5, 1.3);
    let light = Vec3::new(-0.4, 0.3, 1.0);
    let loaded = Model::load(&path).unwrap();
    assert_eq!(loaded.reliefs.len(), 1);
    assert_eq!(loaded.reliefs[0].height, ModelHeight::FromNormalMap);
    // The depth the map was made with, (hi - lo) * 0.05 UV units, found again from the map.
    let amplitude = (hi - lo) * 0.05;
    let found = loaded.reliefs[0].amplitude;
    eprintln!("relief of the normal map: {found:.5} UV units, true {amplitude:.5}");
    assert!((found - amplitude).abs() < 0.2 * amplitude, "{found} vs {amplitude}");
    let normal = stage(loaded.clone(), eye, light).render(&renderer, 96, 96).unwrap();
    let cache = Cache::new(d.join("cache"));
    let mut rebuilt = stage(loaded.clone().with_technique(Technique::Occlusion).unwrap(), eye, light);
    let (plan, run) = rebuilt.bake(&cache, &StageBakers).unwrap();
    // Heights integrated from the material's own texture; no normal map baked (it has its own).
    assert!(plan.bakes.iter().any(|b| matches!(b.recipe, Recipe::HeightFromModelNormals { .. })), "{plan}");
    assert!(plan.bakes.iter().all(|b| b.product != Product::NormalMap), "{plan}");
    assert!(run.baked() > 0);
    let rebuilt_image = rebuilt.render(&renderer, 96, 96).unwrap();
    let over = HeightOverride { material: MaterialKey::Index(0), height_map: Some(d.join("true.png")), depth: false, amplitude: Some(amplitude) };
    let mut truth = stage(loaded.clone().with_heights(&[over]).unwrap().with_technique(Technique::Occlusion).unwrap(), eye, light);
    truth.bake(&cache, &StageBakers).unwrap();
    let truth_image = truth.render(&renderer, 96, 96).unwrap();
    // Twice as deep as the map says: the check below can fail.
    let mut too_deep = stage(loaded, eye, light);
    too_deep.reliefs[0].amplitude = 2.0 * amplitude;
    let mut too_deep = too_deep.with_technique(Technique::Occlusion).unwrap();
    too_deep.bake(&cache, &StageBakers).unwrap();
    let too_deep = mean_abs_diff(&too_deep.render(&renderer, 96, 96).unwrap(), &truth_image);
    let (shift, error) = (mean_abs_diff(&normal, &truth_image), mean_abs_diff(&rebuilt_image, &truth_image));
    eprintln!(
        "pom with the true heights vs normal mapping: {shift:.2}; with the rebuilt heights: {error:.2}; rebuilt twice as deep: {too_deep:.2} (mean |byte| difference) on {}",
        renderer.adapter_info().summary()
    );
    // Parallax moves the picture, and the rebuilt heights at the map's own depth move it as
    // the true ones do.
    assert!(shift > 2.0, "{shift}");
    assert!(error < 0.35 * shift, "{error} vs {shift}");
    assert!(too_deep > 3.0 * error, "{too_deep} vs {error}");
    assert!(mean_abs_diff(&rebuilt_image, &normal) > 0.5 * shift);
    // A second render bakes nothing: every bake comes from the cache.
    let mut again = stage(Model::load(&path).unwrap().with_technique(Technique::Occlusion).unwrap(), eye, light);
    let plan2 = again.plan(&cache).unwrap();
    assert_eq!(plan2.to_bake(), 0, "{plan2}");
    let run2 = relief_scene::execute(&plan2, &cache, &StageBakers, &mut |_, _| {}).unwrap();
    assert_eq!((run2.baked(), run2.cached()), (0, plan2.bakes.len()));
    again.use_bakes(&plan2, &run2).unwrap();
    assert_eq!(again.render(&renderer, 96, 96).unwrap().as_bytes(), rebuilt_image.as_bytes());
    let _ = std::fs::remove_dir_all(&d);
}

/// Mean brightness (sum of RGB) of the quad's pixels over surface `u` in `us`, row `y`..
fn brightness(image: &RgbaImage, cam: &Camera, us: std::ops::Range<f32>) -> f32 {
    let (w, h) = (image.width(), image.height());
    let (x0, x1) = (column(cam, w, h, Vec3::new(us.start - 0.5, 0.0, 0.0)), column(cam, w, h, Vec3::new(us.end - 0.5, 0.0, 0.0)));
    let (mut sum, mut n) = (0.0, 0);
    for y in h / 3..2 * h / 3 {
        for x in x0.ceil() as u32..x1.floor() as u32 {
            let p = image.pixel(x, y);
            sum += f32::from(p[0]) + f32::from(p[1]) + f32::from(p[2]);
            n += 1;
        }
    }
    assert!(n > 20, "{us:?}: {n} pixels");
    sum / n as f32
}

#[test]
fn horizon_shadows_from_extras_heights_darken_behind_the_wall() {
    let Some(renderer) = renderer("horizon_shadows_from_extras_heights_darken_behind_the_wall") else { return };
    let d = dir("horizon");
    // A wall: u < 0.5 high, beyond it a floor `amplitude` below, lit along -u at a low angle.
    write_height(&d.join("wall h.png"), 64, 64, |i, _| if i < 32 { 1.0 } else { 0.0 });
    let grey = ImageSource::Embedded { width: 1, height: 1, texels: vec![[200, 200, 200, 255]] };
    let path = d.join("m.gltf");
    quad(vec![grey], false, Some(r#"{"relief": {"height_map": "wall%20h.png", "amplitude": 0.05}}"#)).write(&path).unwrap();
    let model = Model::load(&path).unwrap();
    assert_eq!(model.reliefs[0].height, ModelHeight::File { path: d.join("wall h.png"), depth: false });
    assert_eq!(model.reliefs[0].amplitude, 0.05);
    assert!(model.files.contains(&d.join("wall h.png")));
    // The light's elevation: tan = 0.25, so the wall's shadow reaches 0.05 / 0.25 = 0.2 past it.
    let light = Vec3::new(-1.0, 0.0, 0.25);
    let eye = Vec3::new(0.0, 0.0, 1.6);
    let cache = Cache::new(d.join("cache"));
    let mut lit = stage(model.clone().with_technique(Technique::Normal).unwrap(), eye, light);
    lit.bake(&cache, &StageBakers).unwrap();
    let shadows = Shadows::Horizon { directions: 8, softness: 0.02, max_distance: None, azimuth_samples: 1 };
    let mut shadowed = stage(model.with_technique(Technique::Normal).unwrap().with_shadows(shadows).unwrap(), eye, light);
    let (plan, _) = shadowed.bake(&cache, &StageBakers).unwrap();
    assert!(plan.bakes.iter().any(|b| matches!(b.recipe, Recipe::HorizonMaps { directions: 8, .. })), "{plan}");
    assert!(shadowed.parts[0].material.horizon_map.is_some());
    let cam = lit.scene.camera;
    let (a, b) = (lit.render(&renderer, 96, 96).unwrap(), shadowed.render(&renderer, 96, 96).unwrap());
    let ratio = |us: std::ops::Range<f32>| brightness(&b, &cam, us.clone()) / brightness(&a, &cam, us);
    let (top, behind, far) = (ratio(0.1..0.4), ratio(0.56..0.66), ratio(0.8..0.95));
    eprintln!("shadowed / lit: wall top {top:.3}, behind the wall {behind:.3}, far floor {far:.3} on {}", renderer.adapter_info().summary());
    assert!(behind < 0.6, "{behind}");
    assert!(top > 0.95 && far > 0.95, "{top} {far}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_missing_height_map_names_the_file_and_the_material() {
    let d = dir("missing");
    let grey = ImageSource::Embedded { width: 1, height: 1, texels: vec![[200, 200, 200, 255]] };
    let path = d.join("m.gltf");
    quad(vec![grey.clone()], false, Some(r#"{"relief": {"height_map": "gone.png"}}"#)).write(&path).unwrap();
    let e = Model::load(&path).unwrap_err();
    let line = error_chain(&e);
    assert!(line.contains("gone.png") && line.contains("\"wall\"") && !line.contains('\n'), "{line}");
    let path = d.join("plain.glb");
    quad(vec![grey], false, None).write(&path).unwrap();
    let model = Model::load(&path).unwrap();
    assert_eq!(model.reliefs[0].height, ModelHeight::None);
    let over = |k: MaterialKey, f: &str| HeightOverride { material: k, height_map: Some(d.join(f)), depth: false, amplitude: None };
    let line = error_chain(&model.clone().with_heights(&[over(MaterialKey::Name("wall".into()), "lost.png")]).unwrap_err());
    assert!(line.contains("lost.png") && line.contains("\"wall\""), "{line}");
    let line = error_chain(&model.clone().with_heights(&[over(MaterialKey::parse("brick"), "lost.png")]).unwrap_err());
    assert!(line.contains("no material \"brick\"") && line.contains("\"wall\""), "{line}");
    // Nothing to trace: parallax and shadows are refused with what to do.
    assert!(matches!(model.clone().with_technique(Technique::Occlusion), Err(SceneError::Conflict { .. })));
    let shadows = Shadows::Horizon { directions: 8, softness: 0.02, max_distance: None, azimuth_samples: 1 };
    assert!(matches!(model.with_shadows(shadows), Err(SceneError::Conflict { .. })));
    assert_eq!(MaterialKey::parse("3"), MaterialKey::Index(3));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_scene_names_heights_for_the_models_own_materials() {
    let d = dir("scene");
    quad(vec![red_blue()], false, None).write(&d.join("m.glb")).unwrap();
    write_height(&d.join("deep.png"), 16, 16, |_, _| 0.0);
    let scene = |tables: &str| {
        let text = format!(
            "[mesh]\ngltf = \"m.glb\"\n{tables}\n[technique]\nname = \"pom\"\n[camera]\neye = [0.8, 0.0, 1.6]\ntarget = [0.0, 0.0, 0.0]\n[output]\nsize = [64, 48]\n"
        );
        relief_scene::Scene::from_toml(&text, &d.join("s.toml"))
    };
    let s = scene("[materials.\"wall\"]\nheight_map = \"deep.png\"\namplitude = 0.2\n").unwrap();
    let over = s.model_materials.clone().unwrap();
    assert_eq!(over, [HeightOverride { material: MaterialKey::Name("wall".into()), height_map: Some(d.join("deep.png")), depth: false, amplitude: Some(0.2) }]);
    let model = Model::from_scene(&s).unwrap();
    assert_eq!(model.reliefs[0].height, ModelHeight::File { path: d.join("deep.png"), depth: false });
    assert_eq!((model.reliefs[0].amplitude, model.scene.technique, model.scene.size), (0.2, Technique::Occlusion, (64, 48)));
    assert_eq!(model.scene.camera.eye, Vec3::new(0.8, 0.0, 1.6));
    // By index, the same material.
    let s0 = scene("[materials.0]\nheight_map = \"deep.png\"\namplitude = 0.2\n").unwrap();
    assert_eq!(Model::from_scene(&s0).unwrap().reliefs, model.reliefs);
    // What is refused: a missing file (with its line), an unknown material, one [material] as
    // well, [materials] on a built-in mesh, depth without a height map.
    let e = scene("[materials.wall]\nheight_map = \"gone.png\"\n").unwrap_err().to_string();
    assert!(e.contains("s.toml:4:") && e.contains("gone.png") && e.contains("materials.\"wall\".height_map"), "{e}");
    let e = error_chain(&Model::from_scene(&scene("[materials.brick]\nheight_map = \"deep.png\"\n").unwrap()).unwrap_err());
    assert!(e.contains("s.toml") && e.contains("no material \"brick\"") && e.contains("\"wall\""), "{e}");
    assert!(scene("[material]\nalbedo = [1.0, 1.0, 1.0]\n[materials.wall]\n").unwrap_err().to_string().contains("[materials]"));
    let text = "[mesh]\nprimitive = \"plane\"\n[materials.wall]\nheight_map = \"deep.png\"\n";
    assert!(relief_scene::Scene::from_toml(text, &d.join("s.toml")).unwrap_err().to_string().contains("gltf"));
    assert!(scene("[materials.wall]\ndepth = true\n").unwrap_err().to_string().contains("depth"));
    // No [materials]: the whole mesh with the scene's one material, as before.
    let plain = relief_scene::Scene::from_toml("[mesh]\ngltf = \"m.glb\"\n", &d.join("s.toml")).unwrap();
    assert_eq!(plain.model_materials, None);
    assert!(matches!(Model::from_scene(&plain), Err(SceneError::Conflict { .. })));
    // Drawn, the scene's model shows the same shift as the one set up in code.
    if let Some(renderer) = renderer("a_scene_names_heights_for_the_models_own_materials") {
        let cache = Cache::new(d.join("cache"));
        let mut from_scene = model;
        from_scene.bake(&cache, &StageBakers).unwrap();
        let over = HeightOverride { material: MaterialKey::Index(0), height_map: Some(d.join("deep.png")), depth: false, amplitude: Some(0.2) };
        let mut by_hand = Model::load(&d.join("m.glb")).unwrap().with_heights(&[over]).unwrap().with_technique(Technique::Occlusion).unwrap();
        (by_hand.scene.camera, by_hand.scene.lights) = (from_scene.scene.camera, from_scene.scene.lights.clone());
        let (plan, run) = by_hand.bake(&cache, &StageBakers).unwrap();
        assert_eq!((plan.to_bake(), run.baked()), (0, 0), "{plan}");
        assert_eq!(from_scene.render(&renderer, 64, 48).unwrap().as_bytes(), by_hand.render(&renderer, 64, 48).unwrap().as_bytes());
    }
    let _ = std::fs::remove_dir_all(&d);
}
