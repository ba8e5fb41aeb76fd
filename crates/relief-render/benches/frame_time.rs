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
    println!("{:<16} {:>10} {:>10}", "technique", "ms", "vs normal");
    let mut base = None;
    for tech in Technique::ALL {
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
}
