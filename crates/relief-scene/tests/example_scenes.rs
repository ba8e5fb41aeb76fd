//! Every example scene under the workspace's `scenes/` loads, and plans what its technique needs.

use std::path::PathBuf;

use relief_scene::{Cache, Plan, Product, Purpose, Scene, Shadows};

fn scenes() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_example_scene_loads_and_plans() {
    let files = scenes();
    assert!(files.len() >= 5, "scenes/ holds {} scene files", files.len());
    let cache = Cache::new(std::env::temp_dir().join(format!("relief-scene-examples-{}", std::process::id())));
    for f in &files {
        let scene = Scene::load(f).unwrap_or_else(|e| panic!("{e}"));
        for purpose in [Purpose::Render, Purpose::Export] {
        let plan = Plan::new(&scene, &cache, purpose).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert_eq!(plan.variants.len(), 1, "{}", f.display());
        let has = |p: &dyn Fn(&Product) -> bool| plan.bakes.iter().any(|b| p(&b.product));
        assert_eq!(has(&|p| *p == Product::NormalMap), scene.technique.uses_normal_map(), "{}", f.display());
        assert_eq!(
            has(&|p| matches!(p, Product::HorizonMaps { .. })),
            matches!(scene.shadows, Shadows::Horizon { .. }),
            "{}",
            f.display()
        );
        assert_eq!(has(&|p| matches!(p, Product::ConeMap { .. })), scene.technique.needs_cone_map());
        assert_eq!(has(&|p| *p == Product::MinMaxPyramid), scene.technique.needs_min_max());
        assert_eq!(has(&|p| *p == Product::NormalMips), purpose == Purpose::Render && scene.technique.uses_normal_map());
        assert_eq!(
            has(&|p| *p == Product::AmbientOcclusion),
            purpose == Purpose::Export && matches!(scene.shadows, Shadows::Horizon { .. })
        );
        }
    }
}
