//! The background baker: plans a scene, takes what it can from the cache, bakes the rest and
//! prepares the renderer's material, on its own thread, so that the window keeps drawing the
//! maps it has meanwhile.

use std::sync::mpsc;
use std::thread;

use relief_scene::render::{Prepared, prepare};
use relief_scene::{Cache, Outcome, Plan, Purpose, Scene, StageBakers, error_chain, execute};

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
        let (tx, rx) = mpsc::channel::<(u64, Scene)>();
        let thread = thread::Builder::new()
            .name("relief-view baker".into())
            .spawn(move || {
                while let Ok(mut job) = rx.recv() {
                    while let Ok(newer) = rx.try_recv() {
                        job = newer;
                    }
                    let (generation, scene) = job;
                    let update = bake(generation, scene, &cache, &report);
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
    let fail = |scene: Scene, e: String| Update::Ready { generation, scene: Box::new(scene), result: Err(e), baked: 0, cached: 0 };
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
    Update::Ready { generation, scene: Box::new(scene), result, baked, cached }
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
}
