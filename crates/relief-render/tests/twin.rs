//! Every parallax and horizon shader function held to its CPU twin: a flat quad is rendered at
//! several view angles, the CPU twin is evaluated for every pixel with the entry UV and view
//! vector the shader saw, and the hit UVs (and light visibilities) are compared; then the shaded
//! image is compared by FLIP with a CPU shading of the CPU hits.

mod common;

use common::twin;
use glam::{Mat4, Vec3};
use relief_field::{Edge, Surface};
use relief_parallax::Fragment;
use relief_render::{Camera, Light, Lights, Material, DrawMesh, Renderer, RgbaImage, Scene, Technique};

const SIZE: u32 = 48;

/// Eyes around the plane: straight down, 45° and 70° from the normal, at different azimuths.
fn eyes() -> [Vec3; 3] {
    let at = |theta: f32, phi: f32| {
        let (t, p) = (theta.to_radians(), phi.to_radians());
        Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos()) * 2.6
    };
    [at(0.0, 0.0), at(45.0, 30.0), at(70.0, 200.0)]
}

fn scene(r: &Renderer, material: &Material, eye: Vec3, light: Vec3) -> Scene {
    let mut s = Scene::new(
        Camera { up: if eye.x.abs() + eye.y.abs() < 1e-3 { Vec3::Y } else { Vec3::Z }, ..Camera::looking_at(eye, Vec3::ZERO) },
        Lights { ambient: Vec3::splat(0.1), lights: vec![Light::Directional { towards: light, color: Vec3::ONE }] },
    );
    s.add(r.upload_mesh(&DrawMesh::plane()).unwrap(), r.upload_material(material).unwrap(), Mat4::IDENTITY);
    s
}

/// Per-pixel agreement of one render with the CPU twin.
struct Agreement {
    pixels: usize,
    /// Pixels whose hit differs by more than `tol` texels.
    off: usize,
    worst: f32,
    /// Pixels whose light visibility differs from the CPU twin's by more than 0.02.
    vis_off: usize,
    /// Largest difference between the shader's and the camera's view of entry UV and view vector.
    plumbing: f32,
}

/// Compares hit UVs (in texels of the field) and builds the CPU-shaded twin image.
fn compare(
    r: &Renderer,
    s: &Scene,
    m: &Material,
    surface: &Surface,
    tech: Technique,
    light: Vec3,
    tol: f32,
) -> (Agreement, RgbaImage) {
    let mut tracer = twin::tracer(surface);
    // The slope techniques read the material's normal map (mip 0, filtered as the heights are):
    // the twin reads the same normals, and shades with them as the shader does.
    let slopes = m.normal_map.as_ref().map(|n| relief_parallax::SlopeMap::new(n.width(), n.height(), n.as_slice().to_vec()).unwrap());
    if let Some(map) = &slopes {
        tracer.set_slope_map(map.clone());
    }
    let cpu = tech.cpu(&m.parallax).expect("a parallax technique");
    let probe = r.render_probe(s, SIZE, SIZE).unwrap();
    let mut a = Agreement { pixels: 0, off: 0, worst: 0.0, vis_off: 0, plumbing: 0.0 };
    let mut cpu_image = vec![0u8; (SIZE * SIZE * 4) as usize];
    let bg = s.background;
    let w = surface.field.width() as f32;
    for (k, p) in probe.texels.iter().enumerate() {
        let (x, y) = (k as u32 % SIZE, k as u32 / SIZE);
        let px = &mut cpu_image[k * 4..k * 4 + 4];
        if !p.covered {
            px.copy_from_slice(&[twin::srgb(bg.x), twin::srgb(bg.y), twin::srgb(bg.z), 255]);
            continue;
        }
        // Plumbing: the camera's own ray through this pixel meets the plane z = 0 at uv, and
        // sees it from -dir.
        let (o, d) = s.camera.pixel_ray(x, y, SIZE, SIZE);
        let hit = o + d * (-o.z / d.z);
        let uv = glam::Vec2::new(hit.x + 1.0, hit.y + 1.0) * 0.5;
        a.plumbing = a.plumbing.max((uv - p.entry_uv).abs().max_element()).max((-d - p.view).abs().max_element());
        let h = tracer.trace(cpu, Fragment::new(p.entry_uv, p.view)).unwrap();
        let err = (h.uv - p.hit_uv).length() * w;
        a.pixels += 1;
        a.worst = a.worst.max(err);
        if err > tol {
            a.off += 1;
        }
        let mut visibility = 1.0;
        if m.parallax.self_shadow {
            let params = relief_parallax::ShadowParams {
                min_layers: m.parallax.shadow_min_steps,
                max_layers: m.parallax.shadow_max_steps,
                hardness: m.parallax.shadow_hardness,
            };
            visibility = tracer.shadow(&h, light.normalize(), params).visibility;
            if (visibility - p.visibility).abs() > 0.02 {
                a.vis_off += 1;
            }
        }
        let albedo = m.albedo_map.as_ref().map_or(m.albedo, |c| m.albedo * twin::sample_color(c, h.uv, surface.edge));
        let n = slopes.as_ref().map_or(Vec3::Z, |map| map.sample(h.uv, surface.edge));
        let shade = twin::blinn_phong(m, albedo, Vec3::splat(0.1), n, light, p.view, Vec3::ONE, visibility);
        px.copy_from_slice(&shade);
    }
    (a, RgbaImage::new(SIZE, SIZE, cpu_image).unwrap())
}

#[test]
fn the_pairs_name_every_parallax_technique_once() {
    let listed = twin::techniques();
    let all: Vec<Technique> = Technique::ALL.into_iter().filter(|t| t.is_parallax()).collect();
    assert_eq!(listed.len(), all.len(), "{listed:?}");
    for t in all {
        assert_eq!(listed.iter().filter(|l| **l == t).count(), 1, "{t:?} in {listed:?}");
    }
}

#[test]
fn every_parallax_technique_matches_its_cpu_twin() {
    let Some(r) = common::renderer("parallax twin") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    let tag = r.adapter_info().file_tag();
    for (name, field, edge) in [
        ("waves", relief_parallax::test_surfaces::waves(32), Edge::Wrap),
        ("bricks", relief_parallax::test_surfaces::bricks(32), Edge::Clamp),
    ] {
        let surface = Surface::new(field, 0.06, edge).unwrap();
        let tracer = twin::tracer(&surface);
        for tech in twin::techniques() {
            let slope = matches!(tech, Technique::Slope | Technique::SlopeLimited | Technique::SlopeIterated);
            let base = Material {
                height: Some(surface.clone()),
                // The slope techniques are held to their twin with a relief's own normal map (the
                // rest without one, shading with the polygon's normal).
                normal_map: slope.then(|| common::scenes::lecture_normals(&surface.field, surface.amplitude())),
                albedo: Vec3::ONE,
                albedo_map: Some(twin::height_colors(&surface.field)),
                technique: tech,
                parallax: relief_render::ParallaxParams { self_shadow: true, ..Default::default() },
                ..Material::default()
            };
            let material = twin::with_maps(base, &tracer);
            let light = Vec3::new(0.3, 0.5, 0.8);
            for eye in eyes() {
                let s = scene(&r, &material, eye, light);
                let (a, cpu_image) = compare(&r, &s, &material, &surface, tech, light, 0.05);
                let gpu_image = r.render(&s, SIZE, SIZE).unwrap();
                let (flip, _) = common::flip(&cpu_image, &gpu_image);
                eprintln!(
                    "twin {name} {:<15} eye {eye:.2}: {} px, {} off by > 0.05 texel, worst {:.4} texel, {} shadow off, plumbing {:.2e}, FLIP mean {:.4} p99 {:.4}",
                    tech.name(),
                    a.pixels,
                    a.off,
                    a.worst,
                    a.vis_off,
                    a.plumbing,
                    flip.mean,
                    flip.p99
                );
                assert!(a.vis_off * 100 <= a.pixels, "[{tag}] {name} {}: {} pixels' self-shadowing differs from the twin", tech.name(), a.vis_off);
                assert!(flip.mean < 0.02 && flip.p99 < 0.2, "[{tag}] {name} {} eye {eye}: shaded image FLIP mean {} p99 {}", tech.name(), flip.mean, flip.p99);
                assert!(a.pixels > 300, "{name} {}: the plane covers {} pixels", tech.name(), a.pixels);
                assert!(a.plumbing < 2e-3, "{name} {}: the shader's entry UV / view differ from the camera's by {}", tech.name(), a.plumbing);
                // Float rounding can flip a layer test where the ray grazes a layer point exactly;
                // allow one pixel in a hundred to land elsewhere.
                assert!(a.off * 100 <= a.pixels, "[{tag}] {name} {} eye {eye}: {} of {} pixels off (worst {} texels)", tech.name(), a.off, a.pixels, a.worst);
            }
        }
    }
}

#[test]
fn horizon_shadows_match_their_cpu_twin() {
    let Some(r) = common::renderer("horizon twin") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    let tag = r.adapter_info().file_tag();
    let field = relief_parallax::test_surfaces::bricks(32);
    let surface = Surface::new(field, 0.05, Edge::Wrap).unwrap();
    let map = relief_horizon::bake_sweep(&surface, &relief_horizon::HorizonOptions::new(relief_horizon::Directions::Eight));
    let softness = 0.05;
    // Every storage format: the twin reads the values the texture holds (quantised as the upload
    // quantises them) and filters them as the sampler does at level 0.
    for format in relief_render::HorizonFormat::ALL {
        let material = Material {
            horizon_map: Some(map.clone()),
            horizon_format: format,
            horizon_softness: softness,
            height: None,
            edge: Edge::Wrap,
            ..Material::default()
        };
        if let Err(e) = r.upload_material(&material) {
            // Rgba16Unorm is an optional feature; the others must upload.
            assert_eq!(format, relief_render::HorizonFormat::Unorm16, "{e}");
            eprintln!("horizon twin: {} skipped on [{tag}]: {e}", format.name());
            continue;
        }
        let levels = relief_render::twin::horizon_levels(&map, format);
        // The sampler filters a unorm texture in its own fixed point (lavapipe: the 8-bit result
        // of an 8-bit texture), so the twin allows one code of the format either way: the
        // shader's visibility must lie between the twin's with every value one code higher and
        // one code lower (visibility falls as the horizon rises), give or take 0.02.
        // (A texture read without the 2 v - 1 decoding, or a lost sign, is off everywhere.)
        let code = match format {
            relief_render::HorizonFormat::Unorm8 => 2.0 / 255.0,
            relief_render::HorizonFormat::Unorm16 => 2.0 / 65535.0,
            relief_render::HorizonFormat::Float => 1.0 / 2048.0,
        };
        // Three light elevations (high, low, grazing) from different azimuths.
        let mut any_shadow = 0;
        for light in [Vec3::new(0.3, 0.2, 0.9), Vec3::new(-0.8, 0.4, 0.35), Vec3::new(0.2, -0.9, 0.12)] {
            for eye in eyes() {
                let s = scene(&r, &material, eye, light);
                let probe = r.render_probe(&s, SIZE, SIZE).unwrap();
                let (mut n, mut off, mut worst, mut shadowed) = (0usize, 0usize, 0f32, 0usize);
                let mut values = [0f32; 8];
                // The sampler's level of detail from the pixel quad's UV differences (the shader's
                // dpdx / dpdy of the entry UV, which the probe returns per pixel).
                let at = |x: u32, y: u32| &probe.texels[(y * SIZE + x) as usize];
                for (k, p) in probe.texels.iter().enumerate() {
                    let (x, y) = (k as u32 % SIZE, k as u32 / SIZE);
                    let quad = [at(x & !1, y), at(x | 1, y), at(x, y & !1), at(x, y | 1)];
                    if !p.covered || quad.iter().any(|q| !q.covered) {
                        continue;
                    }
                    let texels = glam::Vec2::new(map.width() as f32, map.height() as f32);
                    let dx = (quad[1].entry_uv - quad[0].entry_uv) * texels;
                    let dy = (quad[3].entry_uv - quad[2].entry_uv) * texels;
                    let lod = 0.5 * dx.length_squared().max(dy.length_squared()).max(1e-30).log2();
                    relief_render::twin::horizon_sample(&levels, p.entry_uv, Edge::Wrap, lod, &mut values);
                    let cpu = relief_horizon::shadow(&values, light.normalize(), softness);
                    // The adapter's level of detail is its own approximation of the same
                    // quantity (per quad, an approximate log2): allow half a level either way.
                    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                    for l in [lod - 0.5, lod, lod + 0.5] {
                        let mut v = [0f32; 8];
                        relief_render::twin::horizon_sample(&levels, p.entry_uv, Edge::Wrap, l, &mut v);
                        let shifted = |by: f32| relief_horizon::shadow(&v.map(|x| (x + by).clamp(-1.0, 1.0)), light.normalize(), softness);
                        lo = lo.min(shifted(code));
                        hi = hi.max(shifted(-code));
                    }
                    let d = (lo - p.visibility).max(p.visibility - hi).max(0.0);
                    n += 1;
                    worst = worst.max(d);
                    if d > 0.02 {
                        off += 1;
                    }
                    if cpu < 0.5 {
                        shadowed += 1;
                    }
                }
                eprintln!("horizon twin {} light {light:.2} eye {eye:.2}: {n} px, {shadowed} shadowed, {off} off by > 0.02 beyond a code, worst {worst:.4}", format.name());
                assert!(n > 300);
                assert!(off * 100 <= n, "[{tag}] {} light {light}: {off} of {n} pixels differ from relief-horizon's shadow (worst {worst})", format.name());
                any_shadow += shadowed;
            }
        }
        assert!(any_shadow > 100, "the low lights must actually cast horizon shadows ({any_shadow} pixels)");
    }
}

/// Distance fading and the mip-chosen layer count, held to relief-parallax's `Options::fade` and
/// `Options::mip_steps`: the twin gets each pixel's distance from the camera to the plane point
/// and its level of detail from the pixel quad's UV differences (the adapter's own estimate may
/// differ by a rounding step, so a pixel matches if either neighbouring level's layer count
/// gives the shader's hit).
#[test]
fn fading_and_mip_steps_match_their_cpu_twin() {
    let Some(r) = common::renderer("fade and mip twin") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    let tag = r.adapter_info().file_tag();
    let surface = Surface::new(relief_parallax::test_surfaces::waves(64), 0.06, Edge::Wrap).unwrap();
    let fade = relief_parallax::Fade { start: 2.4, end: 3.1 };
    for (fade, mip_steps) in [(Some(fade), false), (None, true)] {
        let material = Material {
            height: Some(surface.clone()),
            technique: Technique::Occlusion,
            parallax: relief_render::ParallaxParams { fade, mip_steps, ..Default::default() },
            ..Material::default()
        };
        let cpu = material.technique.cpu(&material.parallax).unwrap();
        let tracer = |lod_shift: bool| {
            let mut t = relief_parallax::Tracer::new(&surface, relief_parallax::Options { fade, mip_steps: mip_steps && lod_shift, ..Default::default() }).unwrap();
            t.prepare_all();
            t
        };
        let (with, flat) = (tracer(true), tracer(false));
        for eye in eyes() {
            let s = scene(&r, &material, eye, Vec3::new(0.3, 0.5, 0.8));
            let probe = r.render_probe(&s, SIZE, SIZE).unwrap();
            let at = |x: u32, y: u32| &probe.texels[(y * SIZE + x) as usize];
            let (mut n, mut off, mut faded, mut shifted) = (0usize, 0usize, 0usize, 0usize);
            for (k, p) in probe.texels.iter().enumerate() {
                let (x, y) = (k as u32 % SIZE, k as u32 / SIZE);
                let quad = [at(x & !1, y), at(x | 1, y), at(x, y & !1), at(x, y | 1)];
                if !p.covered || quad.iter().any(|q| !q.covered) {
                    continue;
                }
                // The plane point of the entry UV (the plane spans [-1, 1]^2 at z = 0).
                let world = Vec3::new(p.entry_uv.x * 2.0 - 1.0, p.entry_uv.y * 2.0 - 1.0, 0.0);
                let distance = (s.camera.eye - world).length();
                let size = glam::Vec2::splat(64.0);
                let (dx, dy) = ((quad[1].entry_uv - quad[0].entry_uv) * size, (quad[3].entry_uv - quad[2].entry_uv) * size);
                let lod = 0.5 * dx.length_squared().max(dy.length_squared()).max(1e-30).log2();
                let matches = |lod: f32| {
                    let h = with.trace(cpu, Fragment { uv: p.entry_uv, eye: p.view, distance, lod }).unwrap();
                    (h.uv - p.hit_uv).length() * 64.0 <= 0.05
                };
                n += 1;
                if !(matches(lod) || matches(lod - 0.25) || matches(lod + 0.25)) {
                    off += 1;
                }
                // What the options changed here, against the plain technique.
                let plain = flat.trace(cpu, Fragment { uv: p.entry_uv, eye: p.view, distance: 0.0, lod: 0.0 }).unwrap();
                if (plain.uv - p.hit_uv).length() * 64.0 > 0.05 {
                    if fade.is_some() { faded += 1 } else { shifted += 1 }
                }
            }
            eprintln!("fade/mip twin fade {:?} mip {mip_steps} eye {eye:.2}: {n} px, {off} off, {faded} faded, {shifted} on fewer layers", fade.is_some());
            assert!(n > 300);
            assert!(off * 100 <= n, "[{tag}] fade {:?} mip {mip_steps} eye {eye}: {off} of {n} pixels differ from the twin", fade.is_some());
            if eye.z < 2.0 && fade.is_some() {
                assert!(faded > 50, "the fade must change the far pixels ({faded})");
            }
            if eye.z < 1.0 && mip_steps {
                // At 70 degrees the far rows reach level 1: there the layers halve (and a shader
                // that ignored mip_steps would be off by these pixels, over the 1% allowed).
                assert!(shifted > 20, "the mip-chosen count must change the grazing pixels ({shifted})");
            }
        }
    }
}

/// One triangle whose vertex normals and tangents the frame test chooses freely (non-unit,
/// zero, along each other), drawn with `model`.
struct FrameCase {
    name: &'static str,
    normals: [Vec3; 3],
    tangents: [glam::Vec4; 3],
    model: Mat4,
    eye: Vec3,
    /// Whether the interpolated frame is well formed (the recipe's own vectors), or degenerate
    /// (the orthonormal fallback) at every pixel.
    synced: bool,
}

/// rounds to the nearest f16, as the normal map's upload does (for normal-range values).
fn f16_round(x: f32) -> f32 {
    let b = x.to_bits();
    f32::from_bits((b + 0x0fff + ((b >> 13) & 1)) & !0x1fff)
}

#[test]
fn the_pixel_frame_matches_its_cpu_twin() {
    use glam::{Mat3, Vec4};
    use relief_render::twin::{pixel_frame, synced_normal};
    let Some(r) = common::renderer("frame twin") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    let tag = r.adapter_info().file_tag();
    // A constant normal map whose texel the f16 texture holds exactly (its length is 1 within
    // 1e-4, as a stored map's must be), tilted in x and y.
    let texel = Vec3::new(0.375, -0.25, f16_round((1.0f32 - 0.375 * 0.375 - 0.25 * 0.25).sqrt()));
    let map = relief_normal::NormalMap::from_stored(4, 4, vec![texel; 16]).unwrap();
    let nt = texel.normalize();
    let material = r.upload_material(&Material { normal_map: Some(map), ..Material::default() }).unwrap();
    let bent = [Vec3::new(0.2, 0.1, 1.5), Vec3::new(-0.5, 0.3, 0.7), Vec3::new(0.1, -0.6, 1.1)];
    let skewed = |w: f32| [Vec4::new(1.3, 0.2, 0.1, w), Vec4::new(0.6, -0.4, 0.2, w), Vec4::new(0.9, 0.5, -0.3, w)];
    let cases = [
        FrameCase { name: "unnormalised", normals: bent, tangents: skewed(1.0), model: Mat4::IDENTITY, eye: Vec3::new(0.0, 0.0, 3.0), synced: true },
        FrameCase {
            name: "sign -1, rotated and scaled by 3",
            normals: bent,
            tangents: skewed(-1.0),
            model: Mat4::from_rotation_z(0.4) * Mat4::from_scale(Vec3::splat(3.0)),
            eye: Vec3::new(0.0, 0.0, 9.0),
            synced: true,
        },
        FrameCase {
            name: "mirrored by the model",
            normals: bent,
            tangents: skewed(1.0),
            model: Mat4::from_rotation_x(0.3) * Mat4::from_scale(Vec3::new(-2.0, 2.0, 2.0)),
            // The mirror turns the triangle's winding: its front face looks down -z.
            eye: Vec3::new(0.0, 0.0, -6.0),
            synced: true,
        },
        FrameCase { name: "zero normals", normals: [Vec3::ZERO; 3], tangents: [Vec4::new(1.0, 0.0, 0.0, 1.0); 3], model: Mat4::IDENTITY, eye: Vec3::new(0.0, 0.0, 3.0), synced: false },
        FrameCase {
            name: "tangent along the normal",
            normals: [Vec3::new(0.0, 0.0, 2.0); 3],
            tangents: [Vec4::new(0.0, 0.0, 1.0, 1.0); 3],
            model: Mat4::IDENTITY,
            eye: Vec3::new(0.0, 0.0, 3.0),
            synced: false,
        },
        FrameCase { name: "zero tangents", normals: bent, tangents: [Vec4::ZERO; 3], model: Mat4::IDENTITY, eye: Vec3::new(0.0, 0.0, 3.0), synced: false },
    ];
    for c in &cases {
        let positions = [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.2, 0.0)];
        let uvs = [glam::Vec2::new(0.0, 0.0), glam::Vec2::new(1.0, 0.0), glam::Vec2::new(0.5, 1.0)];
        let mesh = DrawMesh::from_attributes(&positions, &c.normals, &c.tangents, &uvs, vec![0, 1, 2]).unwrap();
        let mut s = Scene::new(Camera::looking_at(c.eye, Vec3::ZERO), Lights::default());
        s.add(r.upload_mesh(&mesh).unwrap(), material.clone(), c.model);
        let frame = r.render_frame(&s, SIZE, SIZE).unwrap();
        // The vertex stage's vectors, as vs_main transforms them: the scale taken out.
        let lin = Mat3::from_mat4(c.model);
        let scale = lin.determinant().abs().cbrt();
        let handedness = if lin.determinant() < 0.0 { -1.0 } else { 1.0 };
        let normals = c.normals.map(|n| lin.inverse().transpose() * n * scale);
        let tangents = c.tangents.map(|t| lin * t.truncate() / scale);
        let sign = if c.tangents[0].w < 0.0 { -handedness } else { handedness };
        // Where the three normals are independent, the interpolated normal gives the pixel's
        // barycentrics, and with them its tangent; else the case's tangents are all one.
        let basis = Mat3::from_cols(normals[0], normals[1], normals[2]);
        let independent = basis.determinant().abs() > 1e-3;
        assert!(independent || tangents.iter().all(|t| *t == tangents[0]), "{}: cannot know the tangent", c.name);
        let (mut n, mut worst, mut worst_bary) = (0usize, 0f32, 0f32);
        for p in frame.texels.iter().filter(|p| p.covered) {
            n += 1;
            let vt = if independent {
                let b = basis.inverse() * p.vertex_normal;
                worst_bary = worst_bary.max((b.x + b.y + b.z - 1.0).abs()).max((-b.min_element()).max(0.0));
                tangents[0] * b.x + tangents[1] * b.y + tangents[2] * b.z
            } else {
                tangents[0]
            };
            assert_eq!(p.sign, sign, "[{tag}] {}: the pixel's sign", c.name);
            let f = pixel_frame(p.vertex_normal, vt, p.sign);
            assert_eq!(f.synced, c.synced, "[{tag}] {}: vN {} vT {vt}", c.name, p.vertex_normal);
            let cpu = synced_normal(&f, nt);
            assert!(p.normal.is_finite() && (p.normal.length() - 1.0).abs() < 1e-4, "[{tag}] {}: shader normal {}", c.name, p.normal);
            worst = worst.max((cpu - p.normal).abs().max_element());
        }
        eprintln!("frame twin {:<32}: {n} px, worst |n - twin| {worst:.2e}, barycentric slack {worst_bary:.2e}", c.name);
        assert!(n > 200, "[{tag}] {}: the triangle covers {n} pixels", c.name);
        // The barycentrics from the interpolated normal sum to 1 and stay in the triangle only
        // if the vertex stage handed over exactly the vectors above (scale removed, unnormalised).
        assert!(worst_bary < 2e-3, "[{tag}] {}: the interpolated normals are not the vertex normals' blend ({worst_bary})", c.name);
        assert!(worst < 1e-4, "[{tag}] {}: the shader's synced normal is {worst} from the CPU twin's", c.name);
    }
}

/// glTF's metallic-roughness BRDF (`brdf_pbr`, `pbr_ambient`) held to its CPU twin: a plane
/// shaded with `Shading::Pbr` from three eyes and two lights (one putting the highlight in view),
/// every pixel shaded on the CPU from the view vector the shader saw, for dielectrics and metals,
/// smooth (roughness 0: the clamped alpha) to rough.
#[test]
fn pbr_shading_matches_its_cpu_twin() {
    let Some(r) = common::renderer("pbr twin") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    let tag = r.adapter_info().file_tag();
    let base = Vec3::new(0.8, 0.5, 0.3);
    let emissive = Vec3::new(0.02, 0.0, 0.05);
    for (metallic, roughness) in [(0.0, 0.5), (1.0, 0.2), (0.5, 1.0), (0.0, 0.0), (1.0, 0.7)] {
        let material = Material { shading: relief_render::Shading::Pbr, albedo: base, metallic, roughness, emissive, ..Material::default() };
        let mut lit = 0usize;
        for light in [Vec3::new(0.3, 0.5, 0.8), Vec3::new(0.05, -0.1, 1.0)] {
            for eye in eyes() {
                let s = scene(&r, &material, eye, light);
                let probe = r.render_probe(&s, SIZE, SIZE).unwrap();
                let gpu = r.render(&s, SIZE, SIZE).unwrap();
                let (mut n, mut off, mut worst) = (0usize, 0usize, 0i32);
                for (k, p) in probe.texels.iter().enumerate() {
                    if !p.covered {
                        continue;
                    }
                    let cpu = twin::pbr(base, metallic, roughness, Vec3::splat(0.1), 1.0, emissive, Vec3::Z, light, p.view, Vec3::ONE, 1.0);
                    let (x, y) = (k as u32 % SIZE, k as u32 / SIZE);
                    let g = gpu.pixel(x, y);
                    let d = (0..3).map(|c| (i32::from(g[c]) - i32::from(cpu[c])).abs()).max().unwrap_or(0);
                    n += 1;
                    worst = worst.max(d);
                    if d > 1 {
                        off += 1;
                    }
                    // Brighter than the ambient and emission alone: the light is seen.
                    if cpu[0] > 120 {
                        lit += 1;
                    }
                }
                eprintln!("pbr twin metallic {metallic} roughness {roughness} light {light:.2} eye {eye:.2}: {n} px, {off} off by > 1, worst {worst}");
                assert!(n > 300, "the plane covers {n} pixels");
                assert!(off * 100 <= n && worst <= 4, "[{tag}] metallic {metallic} roughness {roughness} light {light} eye {eye}: {off} of {n} pixels off by > 1 (worst {worst})");
            }
        }
        assert!(lit > 100, "metallic {metallic} roughness {roughness}: {lit} pixels lit");
    }
}
