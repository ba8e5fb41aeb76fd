//! Rendered images: each technique's GPU image (relief-render) scored by FLIP against a CPU
//! ray-traced ground truth of the same view, next to its frame time.
//!
//! The scene is the renderer's plane (side 2 in `xy`, facing `+z`, its tangent frame the world
//! frame) carrying bricks, tiled, seen from 65° off the normal under one low directional light.
//! The ground truth traces every pixel's camera ray against the displaced surface as real
//! triangles ([`relief_truth::height_mesh`], one ring of tiled neighbours, an obvhs BVH), in the
//! parallax stage's geometry: the polygon is the top of the relief, so a point `(u, v, z)` of the
//! mesh (UV units) lies at world `(2u - 1, 2v - 1, 2 (z - amplitude))`. It shades the hit with the
//! renderer's Blinn-Phong (the same albedo texture and normal map, sampled bilinearly at the hit's
//! UV), and casts a shadow ray toward the light for self-shadowing. The GPU renders each technique
//! with parallax self-shadowing on; plain normal mapping has none (the shader's shadows are a
//! parallax feature).

use glam::{Mat4, Vec2, Vec3};
use relief_field::{Edge, Surface};
use relief_parallax::{Options, Tracer};
use relief_render::twin::{blinn_phong, srgb_decode, srgb_encode};
use relief_render::{
    Camera, DrawMesh, Light, Lights, Material, ParallaxParams, Renderer, RendererOptions, RgbaImage, Scene, Technique,
};
use relief_testkit::{Flip, height_colors};

use crate::Config;
use crate::report::{Markdown, sig};

/// Relief depth of the scene, UV units.
const AMPLITUDE: f32 = 0.04;
/// Camera angle from the plane's normal, degrees.
const VIEW_DEG: f32 = 65.0;
/// Towards the light (normalised on use).
const LIGHT: Vec3 = Vec3::new(-0.55, 0.35, 0.45);

/// One technique's image against the ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderRow {
    /// The technique's name.
    pub technique: String,
    /// FLIP mean over the image.
    pub flip_mean: f32,
    /// FLIP 95th percentile.
    pub flip_p95: f32,
    /// Median frame time, ms (GPU timestamps where the adapter has them).
    pub frame_ms: f64,
}

/// The rendered-images section.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RenderStudy {
    /// The adapter that rendered, or `None` when there was none.
    pub adapter: Option<String>,
    /// Why nothing was rendered, when nothing was.
    pub skipped: Option<String>,
    /// Image side, pixels.
    pub size: u32,
    /// Frame-time image size, pixels.
    pub timed: (u32, u32),
    /// Whether frame times come from GPU timestamps.
    pub timestamps: bool,
    /// The adapter is a software rasteriser (absolute times are CPU times).
    pub software: bool,
    /// Pixels of the ground truth covered by the plane.
    pub covered: usize,
    /// One row per technique, plain normal mapping first.
    pub rows: Vec<RenderRow>,
}

/// Bilinear between texel centres, tiled, as the renderer's repeat sampler filters.
fn bilinear<T: Copy>(w: u32, h: u32, uv: Vec2, at: impl Fn(u32, u32) -> T, lerp: impl Fn(T, T, f32) -> T) -> T {
    let (x, y) = (uv.x * w as f32 - 0.5, uv.y * h as f32 - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (i, j) = (x0 as i64, y0 as i64);
    let f = |i: i64, j: i64| at(Edge::Wrap.resolve(i, w), Edge::Wrap.resolve(j, h));
    let a = lerp(f(i, j), f(i + 1, j), x - x0);
    let b = lerp(f(i, j + 1), f(i + 1, j + 1), x - x0);
    lerp(a, b, y - y0)
}

/// The ground truth of `scene`'s view of the plane: obvhs primary and shadow rays.
fn ground_truth(scene: &Scene, surface: &Surface, material: &Material, light: Vec3, size: u32) -> (RgbaImage, usize) {
    let truth = relief_truth::Scene::new(relief_truth::height_mesh(surface, 1)).expect("a finite mesh");
    let normals = material.normal_map.as_ref().expect("the scene has a normal map");
    let (nw, nh) = (normals.width(), normals.height());
    let level = normals.as_slice();
    let colors = material.albedo_map.as_ref().expect("the scene has an albedo map");
    let (cw, ch) = colors.size();
    let bg = scene.background;
    let mut pixels = vec![0u8; (size * size * 4) as usize];
    let mut covered = 0;
    for y in 0..size {
        for x in 0..size {
            let px = &mut pixels[((y * size + x) * 4) as usize..][..4];
            px.copy_from_slice(&[srgb_encode(bg.x), srgb_encode(bg.y), srgb_encode(bg.z), 255]);
            let (o, d) = scene.camera.pixel_ray(x, y, size, size);
            // The renderer draws only where the ray crosses the polygon (z = 0, |x|, |y| <= 1).
            if d.z >= 0.0 {
                continue;
            }
            let p = o + d * (-o.z / d.z);
            if p.x.abs() > 1.0 || p.y.abs() > 1.0 {
                continue;
            }
            covered += 1;
            // World to the mesh's UV space: x = 2u - 1, y = 2v - 1, z = 2 (z_uv - amplitude).
            let o_uv = Vec3::new((p.x + 1.0) * 0.5, (p.y + 1.0) * 0.5, AMPLITUDE + 1e-6);
            let Some(hit) = truth.first_hit(o_uv, d) else { continue };
            let n = bilinear(nw, nh, hit.uv, |i, j| level[(j * nw + i) as usize], |a, b, t| a.lerp(b, t)).normalize_or(Vec3::Z);
            let albedo = bilinear(cw, ch, hit.uv, |i, j| {
                let t = colors.texels()[(j * cw + i) as usize];
                Vec3::new(srgb_decode(t[0]), srgb_decode(t[1]), srgb_decode(t[2]))
            }, |a, b, t| a.lerp(b, t));
            let lifted = hit.position + hit.normal * 1e-5;
            let visibility = if truth.occluded(lifted, light, f32::INFINITY) { 0.0 } else { 1.0 };
            px.copy_from_slice(&blinn_phong(material, albedo * material.albedo, Vec3::splat(0.1), n, light, -d, Vec3::ONE, visibility));
        }
    }
    (RgbaImage::new(size, size, pixels).expect("size * size pixels"), covered)
}

/// Renders each technique and the ground truth (smaller under `--quick`). Without an adapter the
/// section says so and holds no rows.
#[must_use]
pub fn measure(cfg: &Config) -> RenderStudy {
    let renderer = match Renderer::new(&RendererOptions { timestamps: true, ..Default::default() }) {
        Ok(r) => r,
        Err(e) => return RenderStudy { skipped: Some(e.to_string()), ..Default::default() },
    };
    let info = renderer.adapter_info();
    let (size, timed, frames) = if cfg.quick { (96, (640, 360), 2) } else { (256, (1920, 1080), 5) };
    let field = relief_parallax::test_surfaces::bricks(64);
    let surface = Surface::new(field.clone(), AMPLITUDE, Edge::Wrap).expect("bricks are finite");
    let mut tracer = Tracer::new(&surface, Options::default()).expect("default options");
    tracer.prepare_all();
    let normals = relief_normal::normal_map(&surface, &relief_normal::NormalOptions { filter: relief_normal::Filter::Central, ..Default::default() });
    let base = Material {
        albedo: Vec3::ONE,
        albedo_map: Some(height_colors(&field)),
        normal_map: Some(normals),
        height: Some(surface.clone()),
        min_max_pyramid: tracer.pyramid().cloned(),
        cone_map: tracer.cone_map().cloned(),
        relaxed_cone_map: tracer.relaxed_cone_map().cloned(),
        parallax: ParallaxParams { self_shadow: true, ..Default::default() },
        edge: Edge::Wrap,
        ..Material::default()
    };
    let light = LIGHT.normalize();
    let t = VIEW_DEG.to_radians();
    let eye = Vec3::new(0.0, -t.sin(), t.cos()) * 2.2;
    let make = |m: &Material| -> Result<Scene, relief_render::RenderError> {
        let mut s = Scene::new(
            Camera { up: Vec3::Z, ..Camera::looking_at(eye, Vec3::ZERO) },
            Lights { ambient: Vec3::splat(0.1), lights: vec![Light::Directional { towards: light, color: Vec3::ONE }] },
        );
        s.add(renderer.upload_mesh(&DrawMesh::plane())?, renderer.upload_material(m)?, Mat4::IDENTITY);
        Ok(s)
    };
    let mut study = RenderStudy {
        adapter: Some(info.summary()),
        size,
        timed,
        timestamps: renderer.has_timestamps(),
        software: info.is_software(),
        ..Default::default()
    };
    let probe = match make(&base) {
        Ok(s) => s,
        Err(e) => return RenderStudy { skipped: Some(e.to_string()), ..study },
    };
    let (truth, covered) = ground_truth(&probe, &surface, &base, light, size);
    study.covered = covered;
    // Every technique that reads the maps (`none` draws the bare mesh, which the study does not score).
    for technique in Technique::ALL.into_iter().filter(|t| *t != Technique::None) {
        let m = Material { technique, ..base.clone() };
        let row = make(&m).and_then(|s| {
            let image = renderer.render(&s, size, size)?;
            let ms = renderer.time_frames(&s, timed.0, timed.1, frames)?;
            Ok((image, ms))
        });
        match row {
            Ok((image, frame_ms)) => {
                let mut flip = Flip::compare(&truth, &image).expect("the truth is rendered at the image's size");
                let (flip_mean, flip_p95) = (flip.mean(), flip.percentile(0.95));
                study.rows.push(RenderRow { technique: technique.name().to_string(), flip_mean, flip_p95, frame_ms });
            }
            Err(e) => {
                study.skipped = Some(format!("{}: {e}", technique.name()));
                break;
            }
        }
    }
    study
}

/// Writes the rendered-images section.
pub fn write(md: &mut Markdown, study: &RenderStudy) {
    md.section("Rendered images");
    let Some(adapter) = &study.adapter else {
        md.para(&format!(
            "Not measured: no graphics adapter ({}). Install Mesa's lavapipe (mesa-vulkan-drivers) to render on the CPU.",
            study.skipped.as_deref().unwrap_or("unknown reason")
        ));
        return;
    };
    md.para(&format!(
        "Each technique's GPU image ({s}x{s}, relief-render on {adapter}) against a CPU ray-traced ground truth of the same view: \
         bricks (amplitude {AMPLITUDE} UV), tiled on the renderer's plane seen {VIEW_DEG}° off its normal, one light {elev:.0}° up; the \
         truth traces the displaced surface as {tris} obvhs triangles, shades it with the renderer's Blinn-Phong and casts a shadow \
         ray per pixel ({covered} pixels on the plane). FLIP over the whole image (0 = identical); frame time of a {tw}x{th} render, \
         median of several, by {how}{soft}. Parallax techniques render with their soft self-shadowing, normal mapping with none.",
        s = study.size,
        elev = LIGHT.normalize().z.asin().to_degrees(),
        tris = 2 * 9 * 64 * 64,
        covered = study.covered,
        tw = study.timed.0,
        th = study.timed.1,
        how = if study.timestamps { "GPU timestamp queries" } else { "the wall clock around submit and wait" },
        soft = if study.software { "; a software rasteriser, so only the ratios to normal mapping mean something" } else { "" },
    ));
    let normal_ms = study.rows.first().map_or(f64::NAN, |r| r.frame_ms);
    let rows: Vec<Vec<String>> = study
        .rows
        .iter()
        .map(|r| {
            vec![
                r.technique.clone(),
                format!("{:.4}", r.flip_mean),
                format!("{:.4}", r.flip_p95),
                sig(r.frame_ms, 3),
                format!("{:.2}x", r.frame_ms / normal_ms),
            ]
        })
        .collect();
    md.table(&["technique", "FLIP mean", "FLIP p95", "frame ms", "vs normal mapping"], &rows);
    if let Some(why) = &study.skipped {
        md.para(&format!("Stopped early: {why}."));
    }
}
