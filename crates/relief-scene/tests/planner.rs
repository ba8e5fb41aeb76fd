//! The planner's choices, the cache, and runs with counting bakers and with the real stages.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_field::{HeightField, Surface};
use relief_horizon::{Directions, HorizonMap};
use relief_normal::{Filter, MipLevel, NormalMap};
use relief_parallax::MapKind;
use relief_parallax::cone::{ConeMap, RelaxedConeMap};
use relief_parallax::pyramid::MinMaxPyramid;
use relief_scene::{
    AmbientOcclusionMap, BakeError, Bakers, Cache, Outcome, Plan, Product, ProductData, Purpose, Scene, StageBakers,
    execute,
};
use relief_render::Technique;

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

/// Stand-in maps of the right types and shapes: the planner and cache are tested apart from what
/// the stages compute.
impl Bakers for Counting {
    fn height_file(&self, _path: &Path, _depth: bool) -> Result<HeightField, BakeError> {
        self.hit("height_file");
        Ok(HeightField::flat(4, 4, 0.5)?)
    }
    fn normal_file(&self, _path: &Path, _y_down: bool) -> Result<NormalMap, BakeError> {
        self.hit("normal_file");
        Ok(NormalMap::flat(4, 4)?)
    }
    fn normal_map(&self, surface: &Surface, _filter: Filter) -> Result<NormalMap, BakeError> {
        self.hit("normal");
        let (w, h) = surface.field.size();
        // The amplitude shows in the map, so that a test can tell bakes of two amplitudes apart.
        Ok(NormalMap::new(w, h, vec![Vec3::new(surface.amplitude(), 0.0, 1.0); (w * h) as usize])?)
    }
    fn normal_mips(&self, map: &NormalMap) -> Result<Vec<MipLevel>, BakeError> {
        self.hit("mips");
        Ok(vec![MipLevel { normals: map.clone(), length: vec![1.0; map.as_slice().len()] }])
    }
    fn cone_map(&self, surface: &Surface) -> Result<ConeMap, BakeError> {
        self.hit("cone");
        Ok(ConeMap::bake(&HeightField::flat(surface.field.width(), surface.field.height(), 0.0)?, surface.edge, MapKind::Height))
    }
    fn relaxed_cone_map(&self, surface: &Surface) -> Result<RelaxedConeMap, BakeError> {
        self.hit("relaxed-cone");
        let (w, h) = surface.field.size();
        Ok(RelaxedConeMap::from_parts(w, h, surface.edge, vec![1.0; (w * h) as usize])?)
    }
    fn min_max(&self, surface: &Surface) -> Result<MinMaxPyramid, BakeError> {
        self.hit("minmax");
        Ok(MinMaxPyramid::new(&HeightField::flat(surface.field.width(), surface.field.height(), 0.5)?, surface.edge, MapKind::Height))
    }
    fn horizon(&self, surface: &Surface, directions: Directions, _max: Option<f32>) -> Result<HorizonMap, BakeError> {
        self.hit("horizon");
        let (w, h) = surface.field.size();
        Ok(HorizonMap::from_sin_alpha(w, h, directions, vec![0.1; (w * h * directions.count()) as usize])?)
    }
    fn ambient_occlusion(&self, horizon: &HorizonMap) -> Result<AmbientOcclusionMap, BakeError> {
        self.hit("ao");
        let (width, height) = (horizon.width(), horizon.height());
        Ok(AmbientOcclusionMap { width, height, visibility: vec![0.9; (width * height) as usize] })
    }
}

#[test]
fn each_technique_bakes_exactly_what_it_reads() {
    let d = dir("techniques");
    let cache = Cache::new(d.join("cache"));
    for t in Technique::ALL {
        let plan = Plan::new(&scene(&d, &bricks(t.name(), "", 0.05)), &cache, Purpose::Export).unwrap();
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
    let plan = Plan::new(&scene(&d, &bricks("pom", "", 0.05)), &cache, Purpose::Export).unwrap();
    assert!(!products(&plan).iter().any(|p| matches!(p, Product::HorizonMaps { .. } | Product::AmbientOcclusion)));
    let parallax = Plan::new(&scene(&d, &bricks("pom", "[shadows]\nkind = \"parallax\"\n", 0.05)), &cache, Purpose::Export).unwrap();
    assert!(!products(&parallax).iter().any(|p| matches!(p, Product::HorizonMaps { .. })));
    assert!(parallax.variants[0].parallax_shadows);
    // Horizon shadows bake exactly the directions asked for, and for an export their AO; a render
    // reads the horizon maps themselves, and filters the normal map through its mip chain.
    let text = bricks("normal", "[shadows]\nkind = \"horizon\"\ndirections = 4\n", 0.05);
    let hz = Plan::new(&scene(&d, &text), &cache, Purpose::Export).unwrap();
    assert_eq!(
        products(&hz),
        vec![Product::Height, Product::NormalMap, Product::HorizonMaps { directions: 4 }, Product::AmbientOcclusion]
    );
    assert_eq!(hz.variants[0].horizon_directions, Some(4));
    let render = Plan::new(&scene(&d, &text), &cache, Purpose::Render).unwrap();
    assert_eq!(
        products(&render),
        vec![Product::Height, Product::NormalMap, Product::HorizonMaps { directions: 4 }, Product::NormalMips]
    );
    assert_eq!(render.variants, hz.variants, "the purpose changes the bakes, not the shader");
}

#[test]
fn a_supplied_normal_map_is_not_baked() {
    let d = dir("supplied");
    std::fs::write(d.join("n.png"), b"stand-in").unwrap();
    let cache = Cache::new(d.join("cache"));
    let s = scene(&d, "[material]\nnormal_map = \"n.png\"\n[technique]\nname = \"normal\"\n");
    let plan = Plan::new(&s, &cache, Purpose::Export).unwrap();
    assert!(plan.bakes.is_empty(), "{plan}");
    assert!(plan.variants[0].normal_map);
    // A render decodes the scene's map into the plan, so that its mip chain is planned and
    // cached like a baked map's.
    let render = Plan::new(&s, &cache, Purpose::Render).unwrap();
    assert_eq!(products(&render), vec![Product::NormalMap, Product::NormalMips]);
    assert_eq!(render.scenes[0].normal, None, "nothing is baked from heights");
    assert_eq!(render.scenes[0].normal_mips, Some(1));
    // With heights as well, POM bakes the height field but still no normal map.
    let s = scene(
        &d,
        "[material]\nnormal_map = \"n.png\"\nnormal_y = \"down\"\n[material.procedural]\nsize = 8\nnoise = {}\n[technique]\nname = \"pom\"\n",
    );
    assert_eq!(products(&Plan::new(&s, &cache, Purpose::Export).unwrap()), vec![Product::Height]);
}

#[test]
fn meshes_without_tangents_plan_the_same_maps_as_meshes_with_them() {
    // Tangents are not a bake: the renderer computes MikkTSpace tangents where it loads a mesh
    // without them, and `relief tangents` writes them into a file.
    let d = dir("tangents");
    let cache = Cache::new(d.join("cache"));
    let gltf = |name: &str, attrs: &str| {
        let json = format!(r#"{{"asset":{{"version":"2.0"}},"meshes":[{{"primitives":[{{"attributes":{{{attrs}}}}}]}}]}}"#);
        std::fs::write(d.join(name), json).unwrap();
    };
    gltf("bare.gltf", r#""POSITION":0,"NORMAL":1,"TEXCOORD_0":2"#);
    gltf("full.gltf", r#""POSITION":0,"NORMAL":1,"TEXCOORD_0":2,"TANGENT":3"#);
    for purpose in [Purpose::Render, Purpose::Export] {
        let with = |mesh: &str, t: &str| {
            let text = format!("[mesh]\ngltf = \"{mesh}\"\n[material.procedural]\nsize = 8\nwaves = {{}}\n[technique]\nname = \"{t}\"\n");
            products(&Plan::new(&scene(&d, &text), &cache, purpose).unwrap())
        };
        assert_eq!(with("bare.gltf", "pom"), with("full.gltf", "pom"), "{purpose:?}");
        assert!(with("bare.gltf", "none").is_empty(), "{purpose:?}");
    }
    // A run of the export plan bakes every map once.
    let s = scene(&d, "[mesh]\ngltf = \"bare.gltf\"\n[material.procedural]\nsize = 8\nwaves = {}\n[technique]\nname = \"pom\"\n");
    let plan = Plan::new(&s, &cache, Purpose::Export).unwrap();
    let bakers = Counting::default();
    let run = execute(&plan, &cache, &bakers, &mut |_, _| {}).unwrap();
    assert_eq!(run.outcomes, vec![Outcome::Baked, Outcome::Baked]);
    assert_eq!((bakers.count("normal"), bakers.total()), (1, 1), "the procedural heights need no baker");
}

#[test]
fn a_render_plans_and_caches_the_mip_chain_of_baked_and_supplied_normal_maps() {
    let d = dir("mips");
    let cache = Cache::new(d.join("cache"));
    let bakers = Counting::default();
    let s = scene(&d, &bricks("pom", "", 0.05));
    let plan = Plan::new(&s, &cache, Purpose::Render).unwrap();
    assert_eq!(products(&plan), vec![Product::Height, Product::NormalMap, Product::NormalMips]);
    let run = execute(&plan, &cache, &bakers, &mut |_, _| {}).unwrap();
    assert_eq!((bakers.count("normal"), bakers.count("mips")), (1, 1));
    assert!(matches!(run.get(2), Some(ProductData::NormalMips(levels)) if !levels.is_empty()));
    let again = execute(&Plan::new(&s, &cache, Purpose::Render).unwrap(), &cache, &bakers, &mut |_, _| {}).unwrap();
    assert_eq!(again.cached(), 3);
    assert_eq!(bakers.count("mips"), 1, "the chain came from the cache");
    assert!(again.products == run.products, "the cache gives back what was baked, bit for bit");

    // A supplied map: decoded once, its chain cached; a changed file decodes again.
    std::fs::write(d.join("n.png"), b"first").unwrap();
    let s = scene(&d, "[material]\nnormal_map = \"n.png\"\n[technique]\nname = \"normal\"\n");
    execute(&Plan::new(&s, &cache, Purpose::Render).unwrap(), &cache, &bakers, &mut |_, _| {}).unwrap();
    assert_eq!((bakers.count("normal_file"), bakers.count("mips")), (1, 2));
    assert_eq!(Plan::new(&s, &cache, Purpose::Render).unwrap().to_bake(), 0);
    std::fs::write(d.join("n.png"), b"second").unwrap();
    assert_eq!(Plan::new(&s, &cache, Purpose::Render).unwrap().to_bake(), 2);
}

#[test]
fn a_second_run_bakes_nothing() {
    let d = dir("second");
    let cache = Cache::new(d.join("cache"));
    let s = scene(&d, &bricks("maxmip", "[shadows]\nkind = \"horizon\"\n", 0.05));
    let bakers = Counting::default();
    let first = Plan::new(&s, &cache, Purpose::Export).unwrap();
    assert_eq!(first.to_bake(), first.bakes.len());
    let mut heard = vec![];
    let run = execute(&first, &cache, &bakers, &mut |b, o| heard.push((b.product, o))).unwrap();
    assert_eq!(run.baked(), 5);
    assert_eq!(heard.len(), 5);
    assert_eq!((bakers.count("normal"), bakers.count("minmax"), bakers.count("horizon"), bakers.count("ao")), (1, 1, 1, 1));
    let calls = bakers.total();

    let second = Plan::new(&s, &cache, Purpose::Export).unwrap();
    assert_eq!(second.to_bake(), 0, "{second}");
    let again = execute(&second, &cache, &bakers, &mut |_, o| assert_eq!(o, Outcome::Cached)).unwrap();
    assert_eq!((again.baked(), again.cached()), (0, 5));
    assert_eq!(bakers.total(), calls, "the second run called a baker");
    assert!(again.products == run.products, "the cache gives back what was baked, bit for bit");
}

#[test]
fn a_changed_amplitude_rebakes_only_what_depends_on_it() {
    let d = dir("amplitude");
    let cache = Cache::new(d.join("cache"));
    let bakers = Counting::default();
    let a = scene(&d, &bricks("cone", "[shadows]\nkind = \"horizon\"\n", 0.05));
    execute(&Plan::new(&a, &cache, Purpose::Export).unwrap(), &cache, &bakers, &mut |_, _| {}).unwrap();
    let b = scene(&d, &bricks("cone", "[shadows]\nkind = \"horizon\"\n", 0.08));
    let plan = Plan::new(&b, &cache, Purpose::Export).unwrap();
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
    execute(&Plan::new(&scene(&d, &base), &cache, Purpose::Export).unwrap(), &cache, &bakers, &mut |_, _| {}).unwrap();
    // Softness, step counts, lights and camera are shader inputs, not bake inputs.
    let soft = base.replace("softness = 0.05", "softness = 0.2").replace("name = \"pom\"", "name = \"pom\"\nmax_steps = 64");
    assert_eq!(Plan::new(&scene(&d, &soft), &cache, Purpose::Export).unwrap().to_bake(), 0);
    // More directions: only the horizon maps and AO.
    let more = base.replace("softness = 0.05", "directions = 16");
    let plan = Plan::new(&scene(&d, &more), &cache, Purpose::Export).unwrap();
    let uncached: Vec<Product> = plan.bakes.iter().filter(|b| !b.cached).map(|b| b.product).collect();
    assert_eq!(uncached, vec![Product::HorizonMaps { directions: 16 }, Product::AmbientOcclusion]);
    // Another seed: a new height field, so everything.
    let seed = base.replace("rows = 4", "rows = 4, seed = 9");
    assert_eq!(Plan::new(&scene(&d, &seed), &cache, Purpose::Export).unwrap().to_bake(), 4);
}

#[test]
fn a_changed_height_file_rebakes_and_a_damaged_entry_is_baked_again() {
    let d = dir("file");
    let cache = Cache::new(d.join("cache"));
    let bakers = Counting::default();
    std::fs::write(d.join("h.png"), b"version one").unwrap();
    let s = scene(&d, "[material]\nheight_map = \"h.png\"\n[technique]\nname = \"normal\"\n");
    let plan = Plan::new(&s, &cache, Purpose::Export).unwrap();
    execute(&plan, &cache, &bakers, &mut |_, _| {}).unwrap();
    assert_eq!(bakers.count("height_file"), 1);
    assert_eq!(Plan::new(&s, &cache, Purpose::Export).unwrap().to_bake(), 0);
    std::fs::write(d.join("h.png"), b"version two").unwrap();
    assert_eq!(Plan::new(&s, &cache, Purpose::Export).unwrap().to_bake(), 2);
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
    let plan = Plan::for_scenes(&scenes, &cache, Purpose::Export).unwrap();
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
    let cache = Cache::new(d.join("cache"));
    for purpose in [Purpose::Render, Purpose::Export] {
        let plan = Plan::new(&scene(&d, &bricks("pom", "", 0.05)), &cache, purpose).unwrap();
        assert_eq!(plan.bakes[0].key.to_string(), PINNED_HEIGHT_KEY);
        assert_eq!(plan.bakes[1].key.to_string(), PINNED_NORMAL_KEY);
    }
}

const PINNED_HEIGHT_KEY: &str = "695924f42e598fd0";
const PINNED_NORMAL_KEY: &str = "23aa0a1297537ad3";

#[test]
fn the_real_stages_bake_and_cache_every_map() {
    let d = dir("stages");
    let cache = Cache::new(d.join("cache"));
    for (t, shadows) in [("relaxed-cone", ""), ("cone", ""), ("maxmip", ""), ("none", "[shadows]\nkind = \"horizon\"\n")] {
        for purpose in [Purpose::Render, Purpose::Export] {
            // Tall bricks, so that the mortar is visibly shadowed.
            let s = scene(&d, &bricks(t, shadows, 0.3));
            let plan = Plan::new(&s, &cache, purpose).unwrap();
            let run = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap_or_else(|e| panic!("{t}: {e}"));
            for (b, p) in plan.bakes.iter().zip(&run.products) {
                assert_eq!(p.product(), b.product);
                assert!(p.is_finite(), "{}", b.product);
                match p {
                    ProductData::HorizonMap(h) => assert_eq!((h.width(), h.directions().count()), (16, 8)),
                    ProductData::AmbientOcclusion(a) => {
                        assert!(a.visibility.iter().all(|v| (0.0..=1.0).contains(v)));
                        // Bricks shadow their mortar: some texels see less than the whole sky.
                        assert!(a.visibility.iter().any(|v| *v < 0.99));
                    }
                    ProductData::MinMaxPyramid(p) => {
                        let last = p.levels().last().unwrap();
                        assert_eq!((last.width, last.height), (1, 1));
                    }
                    ProductData::NormalMap(n) => {
                        assert!(n.as_slice().iter().all(|n| (n.length() - 1.0).abs() < 1e-4 && n.z > 0.0));
                    }
                    ProductData::NormalMips(levels) => {
                        let last = levels.last().unwrap();
                        assert_eq!((last.normals.width(), last.normals.height()), (1, 1));
                        // The bricks' normals disagree: the coarsest mean is shorter than 1.
                        assert!(last.length[0] < 0.999);
                    }
                    _ => {}
                }
            }
            // Read back from the cache, every product is the one that was baked.
            let again = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
            assert_eq!(again.baked(), 0);
            assert!(again.products == run.products, "{t} {purpose:?}: the cache gives back what was baked");
        }
    }
}
