//! Frame time per technique: a 1920x1080 render of the same scene (a bumpy plane seen at 55°,
//! filling the view), with GPU timestamp queries where the adapter has them, else wall time
//! around submit and wait. Printed with the adapter's name and as a ratio to plain normal mapping,
//! the only number that means something on a software rasteriser.

use glam::{Mat4, Vec3};
use relief_field::{Edge, Surface};
use relief_normal::NormalMap;
use relief_parallax::{Options, Tracer};
use relief_render::{Camera, DrawMesh, Light, Lights, Material, ParallaxParams, Renderer, RendererOptions, Scene, Technique};

fn main() {
    let renderer = match Renderer::new(&RendererOptions { timestamps: true, ..Default::default() }) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("frame_time: SKIPPED, no adapter: {e}");
            return;
        }
    };
    let info = renderer.adapter_info();
    let (w, h) = (1920, 1080);
    let frames = if info.is_software() { 3 } else { 30 };
    let field = relief_field::procedural::Generator::Bumps(Default::default()).generate(256, 256).expect("bumps");
    let surface = Surface::new(field, 0.03, Edge::Wrap).expect("surface");
    let mut tracer = Tracer::new(&surface, Options::default()).expect("tracer");
    tracer.prepare_all();
    let normals = {
        let (fw, fh) = surface.field.size();
        let s = 0.03 * fw as f32;
        let n = (0..fh as i64)
            .flat_map(|j| (0..fw as i64).map(move |i| (i, j)))
            .map(|(i, j)| {
                let f = &surface.field;
                let dx = s / 2.0 * (f.texel(i + 1, j, Edge::Wrap) - f.texel(i - 1, j, Edge::Wrap));
                let dy = s / 2.0 * (f.texel(i, j + 1, Edge::Wrap) - f.texel(i, j - 1, Edge::Wrap));
                Vec3::new(-dx, -dy, 1.0).normalize()
            })
            .collect();
        NormalMap::new(fw, fh, n).expect("normals")
    };
    let pyramid = tracer.pyramid().cloned();
    let cones = tracer.cone_map().cloned();
    let relaxed = tracer.relaxed_cone_map().cloned();
    let mesh = renderer.upload_mesh(&DrawMesh::plane()).expect("mesh");
    // The plane tiled 4 times (a scaled transform keeps UVs in 0..1; the height field wraps).
    let camera = Camera { up: Vec3::Z, ..Camera::looking_at(Vec3::new(0.0, -0.9, 0.65), Vec3::new(0.0, 0.15, 0.0)) };
    let lights = Lights { ambient: Vec3::splat(0.1), lights: vec![Light::Directional { towards: Vec3::new(0.4, 0.6, 0.5), color: Vec3::ONE }] };
    println!("frame_time: {w}x{h}, {frames} frames per technique, on {}", info.summary());
    println!(
        "frame_time: timing by {}",
        if renderer.has_timestamps() { "GPU timestamp queries" } else { "wall clock around submit and wait" }
    );
    if info.is_software() {
        println!("frame_time: software adapter: absolute times are CPU times; compare the ratios");
    }
    // RELIEF_FRAME_TIME=far runs only the far-plane table (the options' savings).
    let far_only = std::env::var("RELIEF_FRAME_TIME").is_ok_and(|v| v == "far");
    println!("{:<16} {:>10} {:>10}", "technique", "ms", "vs normal");
    let mut base = None;
    for tech in Technique::ALL.into_iter().filter(|_| !far_only) {
        let m = Material {
            normal_map: Some(normals.clone()),
            height: tech.is_parallax().then(|| surface.clone()),
            technique: tech,
            min_max_pyramid: pyramid.clone(),
            cone_map: cones.clone(),
            relaxed_cone_map: relaxed.clone(),
            parallax: ParallaxParams::default(),
            ..Material::default()
        };
        let material = renderer.upload_material(&m).expect("material");
        let mut scene = Scene::new(camera, lights.clone());
        scene.add(mesh.clone(), material, Mat4::from_scale(Vec3::new(1.0, 1.0, 1.0)));
        // One untimed frame compiles the pipeline and warms caches.
        renderer.time_frames(&scene, w, h, 1).expect("warm-up");
        let ms = renderer.time_frames(&scene, w, h, frames).expect("frame");
        let b = *base.get_or_insert(ms);
        println!("{:<16} {:>10.3} {:>9.2}x", tech.name(), ms, ms / b);
    }
    // Half the size in each direction: seven interleaved rounds in the time of two.
    far_plane(&renderer, &surface, &normals, (w / 2, h / 2), frames);
}

/// A plane 16 units across (the map tiled once a unit) seen from 0.6 above it, out to its far edge: the distance fade and
/// the mip-chosen step count against the same technique without them (normal mapping first, the
/// floor; its ratio column is 1).
/// Interleaved rounds of the far-plane table (each row keeps its fastest).
const ROUNDS: usize = 7;

fn far_plane(renderer: &Renderer, surface: &Surface, normals: &NormalMap, (w, h): (u32, u32), frames: u32) {
    // The map tiled 16 times over the plane (one tile a world unit, as a ground texture is), so
    // that distance raises its mip level as it would in a real scene.
    let plane = DrawMesh::plane();
    let tiled: Vec<relief_render::Vertex> = plane.vertices().iter().map(|v| relief_render::Vertex { uv: [v.uv[0] * 16.0, v.uv[1] * 16.0], ..*v }).collect();
    let mesh = renderer.upload_mesh(&DrawMesh::new(tiled, plane.indices().to_vec()).expect("tiled plane")).expect("mesh");
    let camera = Camera { up: Vec3::Z, far: 100.0, ..Camera::looking_at(Vec3::new(0.0, -7.5, 0.6), Vec3::new(0.0, 0.0, 0.0)) };
    let lights = Lights { ambient: Vec3::splat(0.1), lights: vec![Light::Directional { towards: Vec3::new(0.4, 0.6, 0.5), color: Vec3::ONE }] };
    println!("frame_time: far plane (16 x 16 units, eye 0.6 above its near edge), {w}x{h}, fastest of {ROUNDS} interleaved rounds, ratio to the same technique without the option");
    println!("{:<16} {:<22} {:>10} {:>10}", "technique", "option", "ms", "ratio");
    let fade = Some(relief_parallax::Fade { start: 1.5, end: 3.0 });
    let options: [(&str, Option<relief_parallax::Fade>, bool); 4] =
        [("none", None, false), ("fade 1.5..3", fade, false), ("mip steps", None, true), ("fade + mip steps", fade, true)];
    for tech in [Technique::Occlusion, Technique::Relief] {
        // Normal mapping first: the floor any saving approaches.
        let rows: Vec<(&str, Technique, Option<relief_parallax::Fade>, bool)> = std::iter::once(("normal mapping (floor)", Technique::Normal, None, false))
            .chain(options.iter().map(|&(name, fade, mip)| (name, tech, fade, mip)))
            .collect();
        let scenes: Vec<Scene> = rows
            .iter()
            .map(|&(_, t, fade, mip_steps)| {
                let m = Material {
                    normal_map: Some(normals.clone()),
                    height: t.is_parallax().then(|| surface.clone()),
                    technique: t,
                    parallax: ParallaxParams { fade, mip_steps, ..ParallaxParams::default() },
                    ..Material::default()
                };
                let material = renderer.upload_material(&m).expect("material");
                let mut scene = Scene::new(camera, lights.clone());
                scene.add(mesh.clone(), material, Mat4::from_scale(Vec3::new(8.0, 8.0, 1.0)));
                renderer.time_frames(&scene, w, h, 1).expect("warm-up");
                scene
            })
            .collect();
        // Rounds over all rows, interleaved, keeping each row's fastest: a shared machine's load
        // moves between rows less than between runs.
        let mut best = vec![f64::INFINITY; rows.len()];
        for _ in 0..ROUNDS {
            for (k, scene) in scenes.iter().enumerate() {
                best[k] = best[k].min(renderer.time_frames(scene, w, h, frames).expect("frame"));
            }
        }
        for (k, &(name, t, _, _)) in rows.iter().enumerate() {
            // The ratio is to the technique without options (row 1); the floor's to itself.
            let b = if k == 0 { best[0] } else { best[1] };
            println!("{:<16} {:<22} {:>10.3} {:>9.2}x", t.name(), name, best[k], best[k] / b);
        }
    }
}
