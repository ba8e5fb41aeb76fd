//! The background baker: plans a scene, takes what it can from the cache, bakes the rest and
//! prepares the renderer's material, on its own thread, so that the window keeps drawing the
//! maps it has meanwhile. A glTF model ([`Baker::spawn_for`]) is baked per material, each part
//! drawn with its own.

use std::sync::mpsc;
use std::thread;

use relief_scene::render::{Prepared, prepare};
use relief_render::Material;
use relief_scene::{Cache, Model, Outcome, Plan, Purpose, Scene, StageBakers, error_chain, execute};

/// A model's materials: each of [`Prepared::meshes`] is drawn with `materials[of_mesh[i]]`.
#[derive(Debug, Clone)]
pub struct PartMaterials {
    /// One per glTF material the parts use.
    pub materials: Vec<Material>,
    /// For each mesh, the index of its material.
    pub of_mesh: Vec<usize>,
}

/// What the baker reports.
#[derive(Debug)]
pub enum Update {
    /// Work on request `generation` began; `what` lists the bakes the cache lacked (empty when
    /// everything was cached).
    Baking {
        /// The request.
        generation: u64,
        /// Products being baked, e.g. `horizon maps, cone map`.
        what: String,
    },
    /// Request `generation` is done.
    Ready {
        /// The request.
        generation: u64,
        /// The scene it was for.
        scene: Box<Scene>,
        /// The prepared meshes and material, or why not.
        result: Result<Box<Prepared>, String>,
        /// How many bakes ran and how many came from the cache.
        baked: usize,
        /// Bakes taken from the cache.
        cached: usize,
        /// A model's per-part materials; `None` for a scene (every mesh with
        /// [`Prepared::material`]).
        parts: Option<PartMaterials>,
    },
}

/// The baker thread. Requests queue; one that is overtaken by a newer one before it starts is
/// skipped, so a burst of key presses bakes only the last setting.
#[derive(Debug)]
pub struct Baker {
    tx: Option<mpsc::Sender<(u64, Scene)>>,
    thread: Option<thread::JoinHandle<()>>,
}

impl Baker {
    /// Starts the thread. `report` is called on it with every [`Update`].
    #[must_use]
    pub fn spawn(cache: Cache, report: impl Fn(Update) + Send + 'static) -> Baker {
        Baker::spawn_for(cache, None, report)
    }

    /// Starts the thread for `model` (each part with its own material, the requested scene's
    /// technique, shadows, switches and amplitude applied to it), or for scenes where `None`.
    #[must_use]
    pub fn spawn_for(cache: Cache, model: Option<Model>, report: impl Fn(Update) + Send + 'static) -> Baker {
        let (tx, rx) = mpsc::channel::<(u64, Scene)>();
        let thread = thread::Builder::new()
            .name("relief-view baker".into())
            .spawn(move || {
                while let Ok(mut job) = rx.recv() {
                    while let Ok(newer) = rx.try_recv() {
                        job = newer;
                    }
                    let (generation, scene) = job;
                    let update = match &model {
                        Some(m) => bake_model(generation, scene, m, &cache, &report),
                        None => bake(generation, scene, &cache, &report),
                    };
                    report(update);
                }
            })
            .ok();
        Baker { tx: Some(tx), thread }
    }

    /// Asks for `scene` under the number `generation` (larger is newer). Returns at once.
    pub fn request(&self, generation: u64, scene: Scene) {
        if let Some(tx) = &self.tx {
            // A send fails only when the thread is gone; the window then keeps its old maps.
            let _ = tx.send((generation, scene));
        }
    }

    /// Whether the thread could be started.
    #[must_use]
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }
}

impl Drop for Baker {
    fn drop(&mut self) {
        // Closing the channel ends the thread after its current bake. It is not joined: closing
        // the window must not wait for a long bake, and the cache writes atomically, so a bake
        // cut short by the process ending leaves nothing half-written.
        self.tx = None;
        drop(self.thread.take());
    }
}

fn bake(generation: u64, scene: Scene, cache: &Cache, report: &impl Fn(Update)) -> Update {
    let fail = |scene: Scene, e: String| Update::Ready { generation, scene: Box::new(scene), result: Err(e), baked: 0, cached: 0, parts: None };
    let plan = match Plan::new(&scene, cache, Purpose::Render) {
        Ok(p) => p,
        Err(e) => return fail(scene, error_chain(&e)),
    };
    let pending: Vec<String> = plan
        .bakes
        .iter()
        .filter(|b| !b.cached)
        .map(|b| b.product.to_string())
        .collect();
    report(Update::Baking { generation, what: pending.join(", ") });
    let run = match execute(&plan, cache, &StageBakers, &mut |_, _| {}) {
        Ok(r) => r,
        Err(e) => return fail(scene, error_chain(&e)),
    };
    let count = |o: Outcome| run.outcomes.iter().filter(|x| **x == o).count();
    let (baked, cached) = (count(Outcome::Baked), count(Outcome::Cached));
    let result = prepare(&scene, &plan, 0, &run).map(Box::new).map_err(|e| error_chain(&e));
    Update::Ready { generation, scene: Box::new(scene), result, baked, cached, parts: None }
}

/// `model` under the viewer's settings: the technique, shadows, step counts and switches of
/// `scene`, every material's amplitude scaled by the scene's amplitude over the default one (the
/// amplitude keys scale the whole model's relief).
fn model_under(model: &Model, scene: &Scene) -> Result<Model, String> {
    let mut m = model.clone();
    let gain = scene.material.amplitude / relief_scene::model_height::DEFAULT_AMPLITUDE;
    m.reliefs.iter_mut().for_each(|r| r.amplitude = (r.amplitude * gain).clamp(0.0, 1.0));
    (m.scene.params, m.scene.options) = (scene.params, scene.options);
    let m = m.with_technique(scene.technique).map_err(|e| error_chain(&e))?;
    m.with_shadows(scene.shadows).map_err(|e| error_chain(&e))
}

fn bake_model(generation: u64, scene: Scene, model: &Model, cache: &Cache, report: &impl Fn(Update)) -> Update {
    let fail = |scene: Scene, e: String| Update::Ready { generation, scene: Box::new(scene), result: Err(e), baked: 0, cached: 0, parts: None };
    let mut m = match model_under(model, &scene) {
        Ok(m) => m,
        Err(e) => return fail(scene, e),
    };
    let plan = match m.plan(cache) {
        Ok(p) => p,
        Err(e) => return fail(scene, error_chain(&e)),
    };
    let pending: Vec<String> = plan.bakes.iter().filter(|b| !b.cached).map(|b| b.product.to_string()).collect();
    report(Update::Baking { generation, what: pending.join(", ") });
    let run = match execute(&plan, cache, &StageBakers, &mut |_, _| {}) {
        Ok(r) => r,
        Err(e) => return fail(scene, error_chain(&e)),
    };
    if let Err(e) = m.use_bakes(&plan, &run) {
        return fail(scene, error_chain(&e));
    }
    let (baked, cached) = (run.baked(), run.cached());
    // Parts of one glTF material share one material (and one upload).
    let mut keys: Vec<Option<usize>> = Vec::new();
    let mut parts = PartMaterials { materials: Vec::new(), of_mesh: Vec::new() };
    for p in &m.parts {
        let k = match keys.iter().position(|k| *k == p.gltf_material.index) {
            Some(k) => k,
            None => {
                keys.push(p.gltf_material.index);
                parts.materials.push(p.material.clone());
                keys.len() - 1
            }
        };
        parts.of_mesh.push(k);
    }
    let Some(first) = parts.materials.first().cloned() else { return fail(scene, "the model has no parts".into()) };
    let prepared = Prepared {
        meshes: m.parts.iter().map(|p| (p.mesh.clone(), p.transform)).collect(),
        material: first,
        camera: scene.camera,
        lights: scene.lights.clone(),
    };
    Update::Ready { generation, scene: Box::new(scene), result: Ok(Box::new(prepared)), baked, cached, parts: Some(parts) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;
    use std::time::Duration;

    fn scene(amplitude: f32) -> Scene {
        let text = format!(
            "[mesh]\nprimitive = \"plane\"\n[material]\namplitude = {amplitude}\n[material.procedural]\nsize = 16\n\
             bumps = {{ columns = 2, rows = 2 }}\n[technique]\nname = \"pom\"\n[shadows]\nkind = \"horizon\"\ndirections = 4\n"
        );
        Scene::from_toml(&text, Path::new("worker.toml")).unwrap()
    }

    fn ready(rx: &mpsc::Receiver<Update>) -> (u64, Result<Box<Prepared>, String>, usize, usize) {
        loop {
            match rx.recv_timeout(Duration::from_secs(300)).expect("the baker answers") {
                Update::Ready { generation, result, baked, cached, .. } => return (generation, result, baked, cached),
                Update::Baking { .. } => {}
            }
        }
    }

    #[test]
    fn bakes_in_the_background_then_takes_the_cache_and_rebakes_on_a_new_amplitude() {
        let dir = std::env::temp_dir().join(format!("relief-view-worker-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (tx, rx) = mpsc::channel();
        let baker = Baker::spawn(Cache::new(&dir), move |u| {
            let _ = tx.send(u);
        });
        assert!(baker.is_running());
        baker.request(1, scene(0.02));
        let (g, result, baked, _) = ready(&rx);
        assert_eq!(g, 1);
        let prepared = result.expect("prepared");
        assert!(prepared.material.horizon_map.is_some() && prepared.material.height.is_some());
        assert!(baked > 0, "a fresh cache bakes");
        // The same scene again: everything from the cache.
        baker.request(2, scene(0.02));
        let (g, result, baked, cached) = ready(&rx);
        assert_eq!((g, baked), (2, 0));
        assert!(cached > 0 && result.is_ok());
        // A new amplitude: the horizon maps (and normal map) depend on it and are baked again,
        // the height field is not.
        baker.request(3, scene(0.04));
        let (g, result, baked, cached) = ready(&rx);
        assert_eq!(g, 3);
        assert!(baked >= 1 && cached >= 1, "baked {baked}, cached {cached}");
        let m = result.unwrap().material;
        assert!((m.height.as_ref().unwrap().amplitude() - 0.04).abs() < 1e-7);
        drop(baker);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Two quads: `plain` (no maps) and `ridged` (a normal texture of ridges along u).
    fn two_material_model(dir: &Path) -> Model {
        use relief_io::gltf::{ImageSource, json};
        let texels = (0..16 * 16).map(|k| if (k % 16) / 4 % 2 == 0 { [166, 128, 244, 255] } else { [89, 128, 244, 255] }).collect();
        let plain = json::Material { name: Some("plain".into()), ..Default::default() };
        let ridged = json::Material {
            name: Some("ridged".into()),
            normal_texture: Some(json::material::NormalTexture {
                // The one texture.
                index: json::Index::new(0),
                scale: 1.0,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            ..Default::default()
        };
        let f = relief_testkit::gltf::two_quads(plain, ridged, vec![ImageSource::Embedded { width: 16, height: 16, texels }]);
        let path = dir.join("two.glb");
        f.write(&path).unwrap();
        Model::load(&path).unwrap()
    }

    #[test]
    fn a_model_bakes_per_material_and_each_part_keeps_its_own() {
        let dir = std::env::temp_dir().join(format!("relief-view-worker-model-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let model = two_material_model(&dir);
        // The ridged material's depth: the relief its normal map describes.
        let depth = model.reliefs[1].amplitude;
        assert!(depth > 0.01 && depth != relief_scene::model_height::DEFAULT_AMPLITUDE, "{depth}");
        let mut scene = Scene { model_materials: Some(Vec::new()), ..model.scene.clone() };
        scene.technique = relief_render::Technique::Occlusion;
        scene.shadows = relief_scene::Shadows::Horizon { directions: 4, softness: 0.05, max_distance: None, azimuth_samples: 1 };
        let (tx, rx) = mpsc::channel();
        let baker = Baker::spawn_for(Cache::new(dir.join("cache")), Some(model), move |u| {
            let _ = tx.send(u);
        });
        let parts = |rx: &mpsc::Receiver<Update>| loop {
            match rx.recv_timeout(Duration::from_secs(300)).expect("the baker answers") {
                Update::Ready { result, baked, parts, .. } => return (result.map(|p| p.meshes.len()), baked, parts),
                Update::Baking { .. } => {}
            }
        };
        baker.request(1, scene.clone());
        let (meshes, baked, p) = parts(&rx);
        assert_eq!(meshes, Ok(2));
        assert!(baked > 0);
        let p = p.expect("per-part materials");
        assert_eq!((p.materials.len(), p.of_mesh.clone()), (2, vec![0, 1]));
        let (plain, ridged) = (&p.materials[0], &p.materials[1]);
        // The ridged part traces heights rebuilt from its normal map and is shadowed; the plain
        // one has nothing to trace and stays flat.
        assert_eq!(ridged.technique, relief_render::Technique::Occlusion);
        assert!(ridged.height.is_some() && ridged.horizon_map.is_some() && ridged.normal_map.is_some());
        assert_eq!(plain.technique, relief_render::Technique::None);
        assert!(plain.height.is_none() && plain.normal_map.is_none());
        // Again: all from the cache. Twice the amplitude: the horizon maps are baked again.
        baker.request(2, scene.clone());
        assert_eq!(parts(&rx).1, 0);
        scene.material.amplitude *= 2.0;
        baker.request(3, scene);
        let (_, baked, p) = parts(&rx);
        assert!(baked >= 1);
        let h = p.unwrap().materials[1].height.clone().unwrap();
        assert!((h.amplitude() - 2.0 * depth).abs() < 1e-6);
        drop(baker);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
