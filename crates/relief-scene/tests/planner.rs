//! The planner's choices, the cache, and runs with counting bakers and with the real stages.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use relief_field::{HeightField, Surface};
use relief_scene::{
    Bakers, Cache, Map, NormalFilter, Outcome, Plan, Product, Scene, StageBakers, Technique, execute,
};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-plan-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scene(dir: &Path, text: &str) -> Scene {
    Scene::from_toml(text, &dir.join("scene.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn bricks(technique: &str, shadows: &str, amplitude: f32) -> String {
    format!(
        "[mesh]\nprimitive = \"plane\"\n[material]\namplitude = {amplitude}\n[material.procedural]\nsize = 16\n\
         bricks = {{ columns = 2, rows = 4 }}\n[technique]\nname = \"{technique}\"\n{shadows}"
    )
}

fn products(plan: &Plan) -> Vec<Product> {
    plan.bakes.iter().map(|b| b.product).collect()
}

/// Bakers that make tiny stand-in maps and count their calls, so that the planner and cache are
/// tested apart from the stages.
#[derive(Default)]
struct Counting {
    calls: RefCell<BTreeMap<&'static str, usize>>,
}

impl Counting {
    fn hit(&self, name: &'static str) {
        *self.calls.borrow_mut().entry(name).or_default() += 1;
    }
    fn count(&self, name: &str) -> usize {
        self.calls.borrow().get(name).copied().unwrap_or(0)
    }
    fn total(&self) -> usize {
        self.calls.borrow().values().sum()
    }
}

fn one(surface: &Surface, channels: u32, v: f32) -> Map {
    let (w, h) = surface.field.size();
    Map::new(w, h, channels, vec![v; (w * h * channels) as usize]).unwrap()
}

impl Bakers for Counting {
    fn height_file(&self, _path: &Path, _depth: bool) -> Result<HeightField, String> {
        self.hit("height_file");
        HeightField::flat(4, 4, 0.5).map_err(|e| e.to_string())
    }
    fn normal_map(&self, surface: &Surface, _filter: NormalFilter) -> Result<Map, String> {
        self.hit("normal");
        Ok(one(surface, 3, surface.amplitude()))
    }
    fn cone_map(&self, surface: &Surface, _relaxed: bool) -> Result<Map, String> {
        self.hit("cone");
        Ok(one(surface, 2, 1.0))
    }
    fn min_max(&self, surface: &Surface) -> Result<Vec<Map>, String> {
        self.hit("minmax");
        Ok(vec![one(surface, 2, 0.5)])
    }
    fn horizon(&self, surface: &Surface, directions: u32, _max: Option<f32>) -> Result<Vec<Map>, String> {
        self.hit("horizon");
        Ok((0..directions / 4).map(|_| one(surface, 4, 0.1)).collect())
    }
    fn ambient_occlusion(&self, horizon: &[Map]) -> Result<Map, String> {
        self.hit("ao");
        let m = &horizon[0];
        Map::new(m.width, m.height, 1, vec![0.9; (m.width * m.height) as usize]).map_err(|e| e.to_string())
    }
    fn tangents(&self, _files: &[PathBuf]) -> Result<Vec<Map>, String> {
        self.hit("tangents");
        Map::new(3, 1, 4, [1.0, 0.0, 0.0, 1.0].repeat(3)).map(|m| vec![m]).map_err(|e| e.to_string())
    }
}

#[test]
fn each_technique_bakes_exactly_what_it_reads() {
    let d = dir("techniques");
    let cache = Cache::new(d.join("cache"));
    for t in Technique::ALL {
        let plan = Plan::new(&scene(&d, &bricks(t.name(), "", 0.05)), &cache).unwrap();
        let got = products(&plan);
        let want: Vec<Product> = match t {
            Technique::None => vec![],
            Technique::Normal => vec![Product::Height, Product::NormalMap],
            Technique::Cone => vec![Product::Height, Product::NormalMap, Product::ConeMap { relaxed: false }],
            Technique::RelaxedCone => vec![Product::Height, Product::NormalMap, Product::ConeMap { relaxed: true }],
            Technique::MaxMip => vec![Product::Height, Product::NormalMap, Product::MinMaxPyramid],
            _ => vec![Product::Height, Product::NormalMap],
        };
        assert_eq!(got, want, "{t}");
        // The renderer gets the height texture only where it traces it.
        assert_eq!(plan.scenes[0].height.is_some(), t.is_parallax(), "{t}");
        assert_eq!(plan.variants.len(), 1);
        assert_eq!(plan.variants[0].parallax, t.is_parallax().then_some(t));
    }
}

#[test]
fn a_scene_without_shadows_bakes_no_horizon_map() {
    let d = dir("noshadow");
    let cache = Cache::new(d.join("cache"));
    let plan = Plan::new(&scene(&d, &bricks("pom", "", 0.05)), &cache).unwrap();
    assert!(!products(&plan).iter().any(|p| matches!(p, Product::HorizonMaps { .. } | Product::AmbientOcclusion)));
    let parallax = Plan::new(&scene(&d, &bricks("pom", "[shadows]\nkind = \"parallax\"\n", 0.05)), &cache).unwrap();
    assert!(!products(&parallax).iter().any(|p| matches!(p, Product::HorizonMaps { .. })));
    assert!(parallax.variants[0].parallax_shadows);
    // Horizon shadows bake exactly the directions asked for, and their AO.
    let hz = Plan::new(&scene(&d, &bricks("normal", "[shadows]\nkind = \"horizon\"\ndirections = 4\n", 0.05)), &cache).unwrap();
    assert_eq!(
        products(&hz),
        vec![Product::Height, Product::NormalMap, Product::HorizonMaps { directions: 4 }, Product::AmbientOcclusion]
    );
    assert_eq!(hz.variants[0].horizon_directions, Some(4));
}

#[test]
fn a_supplied_normal_map_is_not_baked() {
    let d = dir("supplied");
    std::fs::write(d.join("n.png"), b"stand-in").unwrap();
    let cache = Cache::new(d.join("cache"));
    let s = scene(&d, "[material]\nnormal_map = \"n.png\"\n[technique]\nname = \"normal\"\n");
    let plan = Plan::new(&s, &cache).unwrap();
    assert!(plan.bakes.is_empty(), "{plan}");
    assert!(plan.variants[0].normal_map);
    // With heights as well, POM bakes the height field but still no normal map.
    let s = scene(
        &d,
        "[material]\nnormal_map = \"n.png\"\nnormal_y = \"down\"\n[material.procedural]\nsize = 8\nnoise = {}\n[technique]\nname = \"pom\"\n",
    );
    assert_eq!(products(&Plan::new(&s, &cache).unwrap()), vec![Product::Height]);
}

#[test]
fn tangents_only_for_meshes_without_them_under_tangent_space_lighting() {
    let d = dir("tangents");
    let cache = Cache::new(d.join("cache"));
    let gltf = |name: &str, attrs: &str| {
        let json = format!(r#"{{"asset":{{"version":"2.0"}},"meshes":[{{"primitives":[{{"attributes":{{{attrs}}}}}]}}]}}"#);
        std::fs::write(d.join(name), json).unwrap();
    };
    gltf("bare.gltf", r#""POSITION":0,"NORMAL":1,"TEXCOORD_0":2"#);
    gltf("full.gltf", r#""POSITION":0,"NORMAL":1,"TEXCOORD_0":2,"TANGENT":3"#);
    let with = |mesh: &str, t: &str| {
        let text = format!("[mesh]\ngltf = \"{mesh}\"\n[material.procedural]\nsize = 8\nwaves = {{}}\n[technique]\nname = \"{t}\"\n");
        products(&Plan::new(&scene(&d, &text), &cache).unwrap())
    };
    assert!(with("bare.gltf", "normal").contains(&Product::Tangents));
    assert!(!with("full.gltf", "normal").contains(&Product::Tangents));
    assert!(!with("bare.gltf", "none").contains(&Product::Tangents));

    // Exporting maps leaves the tangents out and still bakes every map.
    let s = scene(&d, "[mesh]\ngltf = \"bare.gltf\"\n[material.procedural]\nsize = 8\nwaves = {}\n[technique]\nname = \"pom\"\n");
    let plan = Plan::new(&s, &cache).unwrap();
    let bakers = Counting::default();
    let run = relief_scene::execute_except(&plan, &cache, &bakers, &|b| b.product == Product::Tangents, &mut |_, _| {}).unwrap();
    assert_eq!(run.outcomes, vec![Outcome::Baked, Outcome::Baked, Outcome::Skipped]);
    assert_eq!((bakers.count("tangents"), bakers.count("normal")), (0, 1));
    assert!(run.maps[2].is_empty());
}

#[test]
fn a_second_run_bakes_nothing() {
    let d = dir("second");
    let cache = Cache::new(d.join("cache"));
    let s = scene(&d, &bricks("maxmip", "[shadows]\nkind = \"horizon\"\n", 0.05));
    let bakers = Counting::default();
    let first = Plan::new(&s, &cache).unwrap();
    assert_eq!(first.to_bake(), first.bakes.len());
    let mut heard = vec![];
    let run = execute(&first, &cache, &bakers, &mut |b, o| heard.push((b.product, o))).unwrap();
    assert_eq!(run.baked(), 5);
    assert_eq!(heard.len(), 5);
    assert_eq!((bakers.count("normal"), bakers.count("minmax"), bakers.count("horizon"), bakers.count("ao")), (1, 1, 1, 1));
    let calls = bakers.total();

    let second = Plan::new(&s, &cache).unwrap();
    assert_eq!(second.to_bake(), 0, "{second}");
    let again = execute(&second, &cache, &bakers, &mut |_, o| assert_eq!(o, Outcome::Cached)).unwrap();
    assert_eq!((again.baked(), again.cached()), (0, 5));
    assert_eq!(bakers.total(), calls, "the second run called a baker");
    assert_eq!(again.maps, run.maps, "the cache gives back what was baked");
}

#[test]
fn a_changed_amplitude_rebakes_only_what_depends_on_it() {
    let d = dir("amplitude");
    let cache = Cache::new(d.join("cache"));
    let bakers = Counting::default();
    let a = scene(&d, &bricks("cone", "[shadows]\nkind = \"horizon\"\n", 0.05));
    execute(&Plan::new(&a, &cache).unwrap(), &cache, &bakers, &mut |_, _| {}).unwrap();
    let b = scene(&d, &bricks("cone", "[shadows]\nkind = \"horizon\"\n", 0.08));
    let plan = Plan::new(&b, &cache).unwrap();
    let state: Vec<(Product, bool)> = plan.bakes.iter().map(|x| (x.product, x.cached)).collect();
    assert_eq!(
        state,
        vec![
            (Product::Height, true),
            (Product::NormalMap, false),
            (Product::ConeMap { relaxed: false }, true),
            (Product::HorizonMaps { directions: 8 }, false),
            (Product::AmbientOcclusion, false),
        ]
    );
    for x in &plan.bakes {
        assert_eq!(x.cached, !x.product.depends_on_amplitude(), "{}", x.product);
    }
    let before = (bakers.count("cone"), bakers.count("normal"));
    let run = execute(&plan, &cache, &bakers, &mut |_, _| {}).unwrap();
    assert_eq!(run.baked(), 3);
    assert_eq!((bakers.count("cone"), bakers.count("normal")), (before.0, before.1 + 1));
}

#[test]
fn runtime_parameters_rebake_nothing_and_bake_parameters_rebake_their_map() {
    let d = dir("params");
    let cache = Cache::new(d.join("cache"));
    let bakers = Counting::default();
    let base = bricks("pom", "[shadows]\nkind = \"horizon\"\nsoftness = 0.05\n", 0.05);
    execute(&Plan::new(&scene(&d, &base), &cache).unwrap(), &cache, &bakers, &mut |_, _| {}).unwrap();
    // Softness, step counts, lights and camera are shader inputs, not bake inputs.
    let soft = base.replace("softness = 0.05", "softness = 0.2").replace("name = \"pom\"", "name = \"pom\"\nmax_steps = 64");
    assert_eq!(Plan::new(&scene(&d, &soft), &cache).unwrap().to_bake(), 0);
    // More directions: only the horizon maps and AO.
    let more = base.replace("softness = 0.05", "directions = 16");
    let plan = Plan::new(&scene(&d, &more), &cache).unwrap();
    let uncached: Vec<Product> = plan.bakes.iter().filter(|b| !b.cached).map(|b| b.product).collect();
    assert_eq!(uncached, vec![Product::HorizonMaps { directions: 16 }, Product::AmbientOcclusion]);
    // Another seed: a new height field, so everything.
    let seed = base.replace("rows = 4", "rows = 4, seed = 9");
    assert_eq!(Plan::new(&scene(&d, &seed), &cache).unwrap().to_bake(), 4);
}

#[test]
fn a_changed_height_file_rebakes_and_a_damaged_entry_is_baked_again() {
    let d = dir("file");
    let cache = Cache::new(d.join("cache"));
    let bakers = Counting::default();
    std::fs::write(d.join("h.png"), b"version one").unwrap();
    let s = scene(&d, "[material]\nheight_map = \"h.png\"\n[technique]\nname = \"normal\"\n");
    let plan = Plan::new(&s, &cache).unwrap();
    execute(&plan, &cache, &bakers, &mut |_, _| {}).unwrap();
    assert_eq!(bakers.count("height_file"), 1);
    assert_eq!(Plan::new(&s, &cache).unwrap().to_bake(), 0);
    std::fs::write(d.join("h.png"), b"version two").unwrap();
    assert_eq!(Plan::new(&s, &cache).unwrap().to_bake(), 2);
    // Damage the cached normal map of the first version's plan: the run bakes it again.
    let normal = &plan.bakes[1];
    std::fs::write(cache.entry_path(normal.product.kind(), normal.key), b"RLFC broken").unwrap();
    let run = execute(&plan, &cache, &bakers, &mut |_, _| {}).unwrap();
    assert_eq!(run.outcomes, vec![Outcome::Cached, Outcome::Baked]);
}

#[test]
fn scenes_share_bakes_and_variants() {
    let d = dir("share");
    let cache = Cache::new(d.join("cache"));
    let scenes: Vec<Scene> = ["pom", "relief", "pom"].iter().map(|t| scene(&d, &bricks(t, "", 0.05))).collect();
    let plan = Plan::for_scenes(&scenes, &cache).unwrap();
    // One height field and one normal map serve all three; two feature sets.
    assert_eq!(products(&plan), vec![Product::Height, Product::NormalMap]);
    assert_eq!(plan.variants.len(), 2);
    assert_eq!(plan.scenes[0].variant, plan.scenes[2].variant);
    assert_ne!(plan.scenes[0].variant, plan.scenes[1].variant);
    let text = plan.to_string();
    assert!(text.contains("pipeline variants: 2") && text.contains("normal map"), "{text}");
}

#[test]
fn keys_do_not_change_between_runs_or_versions() {
    // Pinned: the key of a fixed procedural height field. If this changes, every user's cache
    // misses once; change it only together with a Product version bump.
    let d = dir("pinned");
    let plan = Plan::new(&scene(&d, &bricks("pom", "", 0.05)), &Cache::new(d.join("cache"))).unwrap();
    assert_eq!(plan.bakes[0].key.to_string(), PINNED_HEIGHT_KEY);
}

const PINNED_HEIGHT_KEY: &str = "695924f42e598fd0";

#[test]
fn the_real_stages_bake_and_cache_every_map() {
    let d = dir("stages");
    let cache = Cache::new(d.join("cache"));
    for (t, shadows) in [("relaxed-cone", ""), ("cone", ""), ("maxmip", ""), ("none", "[shadows]\nkind = \"horizon\"\n")] {
        // Tall bricks, so that the mortar is visibly shadowed.
        let s = scene(&d, &bricks(t, shadows, 0.3));
        let plan = Plan::new(&s, &cache).unwrap();
        let bakes = plan;
        let run = execute(&bakes, &cache, &StageBakers, &mut |_, _| {}).unwrap_or_else(|e| panic!("{t}: {e}"));
        for (b, maps) in bakes.bakes.iter().zip(&run.maps) {
            for m in maps {
                assert!(m.data.iter().all(|v| v.is_finite()), "{}", b.product);
            }
            match b.product {
                Product::HorizonMaps { directions } => {
                    assert_eq!(maps.len() as u32, directions / 4);
                    assert!(maps.iter().all(|m| m.channels == 4 && m.width == 16));
                }
                Product::AmbientOcclusion => {
                    assert!(maps[0].data.iter().all(|v| (0.0..=1.0).contains(v)));
                    // Bricks shadow their mortar: some texels see less than the whole sky.
                    assert!(maps[0].data.iter().any(|v| *v < 0.99));
                }
                Product::MinMaxPyramid => {
                    assert_eq!((maps.last().unwrap().width, maps.last().unwrap().height), (1, 1));
                    assert!(maps.iter().all(|m| m.channels == 2));
                }
                Product::ConeMap { relaxed } => assert_eq!(maps[0].channels, if relaxed { 1 } else { 2 }),
                Product::NormalMap => {
                    assert_eq!(maps[0].channels, 3);
                    for n in maps[0].data.chunks_exact(3) {
                        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                        assert!((len - 1.0).abs() < 1e-4 && n[2] > 0.0);
                    }
                }
                _ => {}
            }
        }
        let again = execute(&bakes, &cache, &StageBakers, &mut |_, _| {}).unwrap();
        assert_eq!(again.baked(), 0);
    }
}
