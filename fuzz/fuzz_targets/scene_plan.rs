//! Any text as a scene file through parsing, checking and planning, as `relief plan` runs it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use relief_scene::{Cache, Plan, Purpose, Scene};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    // A folder with nothing in it: every file a scene names is missing, so the checks run and
    // nothing large is read.
    let dir = std::env::temp_dir().join(format!("relief-fuzz-scene-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let Ok(scene) = Scene::from_toml(text, &dir.join("fuzz.toml")) else { return };
    // Keep procedural bakes small: planning hashes but does not bake, yet the size is checked.
    let cache = Cache::new(dir.join("cache"));
    // Both purposes, as `relief render` and `relief bake` plan.
    let _ = Plan::new(&scene, &cache, Purpose::Render);
    let _ = Plan::new(&scene, &cache, Purpose::Export);
});
