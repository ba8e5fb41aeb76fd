//! Horizon maps of scenes whose mesh is not a plane are baked on the mesh (relief-bake): the
//! recipe names the mesh, the key covers it (and leaves plane scenes' keys alone), and the run
//! gives a map the flat bake would not.

use std::path::{Path, PathBuf};

use relief_field::{Edge, Surface};
use relief_horizon::{Directions, HorizonOptions};
use relief_scene::{Cache, Plan, Product, ProductData, Purpose, Recipe, Scene, StageBakers, execute};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-mesh-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scene(dir: &Path, primitive: &str, uv_scale: f32) -> Scene {
    let text = format!(
        "[mesh]\nprimitive = \"{primitive}\"\n[material]\namplitude = 0.03\nuv_scale = {uv_scale}\n[material.procedural]\nsize = 16\n\
         bricks = {{ columns = 2, rows = 4 }}\n[technique]\nname = \"normal\"\n[shadows]\nkind = \"horizon\"\n"
    );
    Scene::from_toml(&text, &dir.join("scene.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn horizon_bake(plan: &Plan) -> &relief_scene::Bake {
    plan.bakes.iter().find(|b| matches!(b.product, Product::HorizonMaps { .. })).unwrap()
}

#[test]
fn non_plane_meshes_bake_their_horizons_on_the_mesh() {
    let d = dir("plan");
    let cache = Cache::new(d.join("cache"));
    let plane = Plan::new(&scene(&d, "plane", 1.0), &cache, Purpose::Render).unwrap();
    assert!(matches!(horizon_bake(&plane).recipe, Recipe::HorizonMaps { .. }));
    let mut keys = vec![horizon_bake(&plane).key];
    for (primitive, uv_scale) in [("sphere", 1.0), ("torus", 1.0), ("cube", 1.0), ("sphere", 2.0)] {
        let plan = Plan::new(&scene(&d, primitive, uv_scale), &cache, Purpose::Render).unwrap();
        let bake = horizon_bake(&plan);
        assert!(matches!(bake.recipe, Recipe::MeshHorizonMaps { .. }), "{primitive}");
        assert!(bake.reason.contains("mesh"));
        // Same heights, other mesh (or UV scale): another key.
        assert!(!keys.contains(&bake.key), "{primitive} {uv_scale}");
        keys.push(bake.key);
    }
}

#[test]
fn a_sphere_scene_runs_the_mesh_bake() {
    let d = dir("run");
    let cache = Cache::new(d.join("cache"));
    let s = scene(&d, "sphere", 1.0);
    let plan = Plan::new(&s, &cache, Purpose::Render).unwrap();
    let baked = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
    let at = plan.bakes.iter().position(|b| matches!(b.product, Product::HorizonMaps { .. })).unwrap();
    let ProductData::HorizonMap(map) = &baked.products[at] else { panic!("not a horizon map") };
    let ProductData::Height(field) = &baked.products[0] else { panic!("not the heights") };
    assert_eq!((map.width(), map.height()), field.size());
    assert!(map.as_slice().iter().all(|v| v.is_finite()));
    // On a sphere the surface falls away: the mesh bake sees lower horizons than the flat bake.
    let flat = relief_horizon::bake_sweep(&Surface::new(field.clone(), 0.03, Edge::Wrap).unwrap(), &HorizonOptions::new(Directions::Eight));
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    assert!(mean(map.as_slice()) < mean(flat.as_slice()), "{} vs {}", mean(map.as_slice()), mean(flat.as_slice()));
    // A second run reads it from the cache, bit for bit.
    let again = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
    assert_eq!(again.products[at], baked.products[at]);
}

#[test]
fn azimuth_samples_fit_the_mesh_bake_under_their_own_key() {
    let d = dir("fit");
    let cache = Cache::new(d.join("cache"));
    let with = |extra: &str| {
        let text = format!(
            "[mesh]\nprimitive = \"sphere\"\n[material]\namplitude = 0.03\n[material.procedural]\nsize = 16\n\
             bricks = {{ columns = 2, rows = 4 }}\n[technique]\nname = \"normal\"\n[shadows]\nkind = \"horizon\"\n{extra}"
        );
        Scene::from_toml(&text, &d.join("scene.toml"))
    };
    let plan = |s: &Scene| Plan::new(s, &cache, Purpose::Render).unwrap();
    let (exact, one, three) = (with("").unwrap(), with("azimuth_samples = 1\n").unwrap(), with("azimuth_samples = 3\n").unwrap());
    assert!(matches!(three.shadows, relief_scene::Shadows::Horizon { azimuth_samples: 3, .. }), "{:?}", three.shadows);
    let (pe, p1, p3) = (plan(&exact), plan(&one), plan(&three));
    // 1 is the exact bake (same key); a fit is another product.
    assert_eq!(horizon_bake(&pe).key, horizon_bake(&p1).key);
    assert_ne!(horizon_bake(&pe).key, horizon_bake(&p3).key);
    let map = |p: &Plan| {
        let baked = execute(p, &cache, &StageBakers, &mut |_, _| {}).unwrap();
        let at = p.bakes.iter().position(|b| matches!(b.product, Product::HorizonMaps { .. })).unwrap();
        let ProductData::HorizonMap(m) = &baked.products[at] else { panic!("not a horizon map") };
        m.as_slice().to_vec()
    };
    let (a, b) = (map(&pe), map(&p3));
    assert!(b.iter().all(|v| v.is_finite() && (-1.0..=1.0).contains(v)));
    assert!(a.iter().zip(&b).any(|(x, y)| (x - y).abs() > 1e-4), "the fit moves stored values");
    for (bad, says) in [("azimuth_samples = 0\n", "1 to 16"), ("azimuth_samples = 17\n", "1 to 16")] {
        let e = with(bad).unwrap_err().to_string();
        assert!(e.contains(says), "{e}");
    }
    // A search distance reaches the mesh bake too: its own key, horizons no higher.
    let near = with("max_distance = 0.05\n").unwrap();
    let pn = plan(&near);
    assert!(matches!(horizon_bake(&pn).recipe, Recipe::MeshHorizonMaps { max_distance: Some(_), .. }));
    assert_ne!(horizon_bake(&pn).key, horizon_bake(&pe).key);
    let c = map(&pn);
    assert!(c.iter().zip(&a).all(|(n, e)| *n <= *e + 1e-5));
    assert!(c.iter().zip(&a).any(|(n, e)| *n < *e - 1e-3), "the limit cuts something off");
    let text = "[mesh]\nprimitive = \"sphere\"\n[material]\namplitude = 0.03\n[material.procedural]\nsize = 16\n\
                bricks = { columns = 2, rows = 4 }\n[technique]\nname = \"normal\"\n[shadows]\nkind = \"parallax\"\nazimuth_samples = 3\n";
    let e = Scene::from_toml(text, &d.join("scene.toml")).unwrap_err().to_string();
    assert!(e.contains("kind = \"horizon\""), "{e}");
}
