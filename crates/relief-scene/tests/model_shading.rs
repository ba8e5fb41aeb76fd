//! The shading side of a glTF model's materials, drawn: base colour sRGB decode, occlusion
//! strength, emission, and glTF's metallic-roughness BRDF on metals and dielectrics, smooth and
//! rough. Each is a small golden image (`tests/golden/model-*.png`, FLIP, relief-render's golden
//! harness) and a numeric probe that holds from glTF's convention, so that a bless cannot hide a
//! wrong one. Assets are made by the test with relief-io's glTF builder. GPU tests skip, with a
//! message, without an adapter (a failure under `RELIEF_REQUIRE_GPU=1`).
//!
//! References: `RELIEF_BLESS=1 cargo test -p relief-scene --test model_shading` rewrites them; a
//! missing one fails under `CI`, and is written (loudly) elsewhere.

#[path = "../../relief-render/tests/common/mod.rs"]
mod common;

use std::path::PathBuf;

use common::Check;
use glam::Vec3;
use relief_io::gltf::{GltfFile, ImageSource, PrimitiveSpec, json};
use relief_render::twin::{pbr, pbr_ambient, srgb_decode, srgb_encode};
use relief_render::{Camera, Light, Lights, RgbaImage};
use relief_scene::Model;
use relief_tangent::shapes;
use relief_testkit::gltf::two_quads;

const SIZE: u32 = 96;
/// relief-render's limits for lit goldens, which hold across lavapipe and llvmpipe-GL.
const LIT: &[Check] = &[Check::Mean(0.01), Check::Percentile { percentile: 0.99, threshold: 0.15 }];

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-shading-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn info(texture: usize) -> json::texture::Info {
    json::texture::Info { index: json::Index::new(texture as u32), tex_coord: 0, extensions: None, extras: Default::default() }
}

/// A material with base colour `base` (times texture `base_texture`), metalness and roughness.
fn material(name: &str, base: [f32; 4], base_texture: Option<usize>, metallic: f32, roughness: f32) -> json::Material {
    json::Material {
        name: Some(name.into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(base),
            base_color_texture: base_texture.map(info),
            metallic_factor: json::material::StrengthFactor(metallic),
            roughness_factor: json::material::StrengthFactor(roughness),
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The model written to `d/name`, loaded, seen head-on from +Z and lit by `lights`.
fn load(d: &std::path::Path, name: &str, f: &GltfFile, lights: Lights) -> Model {
    let path = d.join(name);
    f.write(&path).unwrap();
    let mut model = Model::load(&path).unwrap();
    model.scene.camera = Camera::looking_at(Vec3::new(0.0, 0.0, 3.2), Vec3::ZERO);
    model.scene.lights = lights;
    model
}

fn ambient_only(a: f32) -> Lights {
    Lights { ambient: Vec3::splat(a), lights: Vec::new() }
}

/// The pixels of the left (x < SIZE / 2) or right half that show a quad, not the background.
fn covered(img: &RgbaImage, right: bool) -> Vec<(u32, u32, [u8; 4])> {
    let bg = img.pixel(0, 0);
    let xs = if right { SIZE / 2..SIZE } else { 0..SIZE / 2 };
    let mut out = Vec::new();
    for y in 0..img.height() {
        for x in xs.clone() {
            let p = img.pixel(x, y);
            if p != bg {
                out.push((x, y, p));
            }
        }
    }
    out
}

/// The mean of `covered` pixels' RGB codes.
fn mean(px: &[(u32, u32, [u8; 4])]) -> Vec3 {
    let sum: Vec3 = px.iter().map(|(_, _, p)| Vec3::new(f32::from(p[0]), f32::from(p[1]), f32::from(p[2]))).sum();
    sum / px.len().max(1) as f32
}

fn codes(c: Vec3) -> Vec3 {
    Vec3::new(f32::from(srgb_encode(c.x)), f32::from(srgb_encode(c.y)), f32::from(srgb_encode(c.z)))
}

fn linear(p: [u8; 4]) -> Vec3 {
    Vec3::new(srgb_decode(p[0]), srgb_decode(p[1]), srgb_decode(p[2]))
}

/// A light from above the camera, mirror-symmetric in x (so the two quads see mirrored light).
fn key_light() -> Lights {
    Lights { ambient: Vec3::splat(0.3), lights: vec![Light::Directional { towards: Vec3::new(0.0, 0.5, 1.0), color: Vec3::splat(0.8) }] }
}

#[test]
fn a_base_colour_texel_of_srgb_188_decodes_to_linear_half() {
    let Some(r) = common::renderer("model base colour sRGB") else { return };
    let d = dir("srgb");
    // Left: white times an sRGB texel (188, 64, 255); right: the factor (0.5, 0.05, 1) alone.
    let texel = [188u8, 64, 255, 255];
    let f = two_quads(
        material("texture", [1.0; 4], Some(0), 0.0, 0.6),
        material("factor", [0.5, 0.05, 1.0, 1.0], None, 0.0, 0.6),
        vec![ImageSource::Embedded { width: 1, height: 1, texels: vec![texel] }],
    );
    let golden = load(&d, "lit.glb", &f, key_light()).render(&r, SIZE, SIZE).unwrap();
    common::assert_golden("model-base-colour-srgb", &r.adapter_info().file_tag(), &golden, LIT);
    // Under an ambient term of 1 alone a dielectric shows pbr_ambient(base) = 0.96 base + 0.04.
    let flat = load(&d, "flat.glb", &f, ambient_only(1.0)).render(&r, SIZE, SIZE).unwrap();
    let (left, right) = (covered(&flat, false), covered(&flat, true));
    assert!(left.len() > 1000 && left.len() == right.len(), "{} {}", left.len(), right.len());
    let decoded = Vec3::new(srgb_decode(texel[0]), srgb_decode(texel[1]), srgb_decode(texel[2]));
    assert!((decoded.x - 0.5).abs() < 0.003, "sRGB 188 is linear {}", decoded.x);
    let want = codes(pbr_ambient(decoded, 0.0));
    let (ml, mr) = (mean(&left), mean(&right));
    eprintln!("base colour: texture {ml}, factor {mr}, expected {want} on {}", r.adapter_info().summary());
    assert!((ml - want).abs().max_element() <= 0.6, "texture {ml} vs {want}");
    // The factor (0.5, 0.05, 1) is within a code of the decoded texel.
    assert!((mr - ml).abs().max_element() <= 1.0, "factor {mr} vs texture {ml}");
    // Read as linear (188 / 255 = 0.737) the texel would be far brighter.
    let raw = codes(pbr_ambient(Vec3::new(188.0, 64.0, 255.0) / 255.0, 0.0));
    assert!(raw.x - ml.x > 30.0 && raw.y - ml.y > 40.0, "{raw} vs {ml}");
}

#[test]
fn occlusion_scales_the_ambient_term_by_its_strength() {
    let Some(r) = common::renderer("model occlusion") else { return };
    let d = dir("occlusion");
    // Both quads grey 0.8 with an occlusion texel R = 128 (linear 0.502: occlusion is linear
    // data); the left at strength 1, the right at strength 0.
    let occluded = |name: &str, strength: Option<f32>| {
        let mut m = material(name, [0.8, 0.8, 0.8, 1.0], None, 0.0, 0.5);
        m.occlusion_texture = strength.map(|s| json::material::OcclusionTexture {
            index: json::Index::new(0),
            strength: json::material::StrengthFactor(s),
            tex_coord: 0,
            extensions: None,
            extras: Default::default(),
        });
        m
    };
    let texture = || vec![ImageSource::Embedded { width: 1, height: 1, texels: vec![[128, 255, 255, 255]] }];
    let f = two_quads(occluded("full", Some(1.0)), occluded("none", Some(0.0)), texture());
    let lit = load(&d, "lit.glb", &f, key_light()).render(&r, SIZE, SIZE).unwrap();
    common::assert_golden("model-occlusion", &r.adapter_info().file_tag(), &lit, LIT);
    let o = 128.0 / 255.0;
    let ambient = pbr_ambient(Vec3::splat(0.8), 0.0);
    // Ambient alone: strength 1 multiplies by R, strength 0 by 1.
    let flat = load(&d, "flat.glb", &f, ambient_only(1.0)).render(&r, SIZE, SIZE).unwrap();
    let (ml, mr) = (mean(&covered(&flat, false)), mean(&covered(&flat, true)));
    eprintln!("occlusion, ambient only: strength 1 {ml}, strength 0 {mr} on {}", r.adapter_info().summary());
    assert!((ml - codes(ambient * o)).abs().max_element() <= 0.6, "{ml} vs {}", codes(ambient * o));
    assert!((mr - codes(ambient)).abs().max_element() <= 0.6, "{mr} vs {}", codes(ambient));
    let ratio = srgb_decode(ml.x.round() as u8) / srgb_decode(mr.x.round() as u8);
    assert!((ratio - o).abs() < 0.01, "the occluded ambient is {ratio} of the open one, not {o}");
    // Strength 0 draws as no occlusion texture at all, pixel for pixel.
    let bare = two_quads(occluded("full", Some(1.0)), occluded("none", None), texture());
    let without = load(&d, "bare.glb", &bare, key_light()).render(&r, SIZE, SIZE).unwrap();
    assert_eq!(covered(&lit, true), covered(&without, true), "strength 0 must change nothing");
    // Lit: the quads mirror each other, and occlusion takes only from the ambient term, so every
    // pixel of the right quad is its left mirror image plus (1 - R) * ambient * 0.3, in linear.
    let gap = ambient * (1.0 - o) * 0.3;
    let mut worst = 0f32;
    let left = covered(&lit, false);
    let bg = lit.pixel(0, 0);
    for &(x, y, p) in &left {
        let q = lit.pixel(SIZE - 1 - x, y);
        // The rasteriser's tie rule is not mirror-symmetric at the quads' edges.
        if q == bg {
            continue;
        }
        let diff = linear(q) - linear(p);
        worst = worst.max((diff - gap).abs().max_element());
    }
    eprintln!("occlusion, lit: right - mirrored left differs from {gap} by at most {worst}");
    assert!(left.len() > 1000 && worst < 0.012, "the direct light is occluded too: {worst}");
}

#[test]
fn emission_adds_its_colour_with_no_light_at_all() {
    let Some(r) = common::renderer("model emission") else { return };
    let d = dir("emissive");
    // Black dielectrics: the left emits (1, 0, 0); the right (1, 1, 1) times an sRGB texel
    // (188, 64, 0).
    let mut left = material("red", [0.0, 0.0, 0.0, 1.0], None, 0.0, 0.5);
    left.emissive_factor = json::material::EmissiveFactor([1.0, 0.0, 0.0]);
    let mut right = material("textured", [0.0, 0.0, 0.0, 1.0], None, 0.0, 0.5);
    right.emissive_factor = json::material::EmissiveFactor([1.0, 1.0, 1.0]);
    right.emissive_texture = Some(info(0));
    let texel = [188u8, 64, 0, 255];
    let f = two_quads(left, right, vec![ImageSource::Embedded { width: 1, height: 1, texels: vec![texel] }]);
    let lit = load(&d, "lit.glb", &f, key_light()).render(&r, SIZE, SIZE).unwrap();
    common::assert_golden("model-emissive", &r.adapter_info().file_tag(), &lit, LIT);
    let dark = load(&d, "dark.glb", &f, ambient_only(0.0)).render(&r, SIZE, SIZE).unwrap();
    let (l, rt) = (covered(&dark, false), covered(&dark, true));
    eprintln!("emission, unlit: left {}, right {} on {}", mean(&l), mean(&rt), r.adapter_info().summary());
    assert!(l.len() > 1000 && rt.len() == l.len());
    assert!(l.iter().all(|(_, _, p)| p[..3] == [255, 0, 0]), "emissive (1, 0, 0) shows as sRGB (255, 0, 0)");
    // The texel decoded by the sampler, times 1, encoded by the target: the texel again.
    assert!(rt.iter().all(|(_, _, p)| (0..3).all(|c| p[c].abs_diff(texel[c]) <= 1)), "{}", mean(&rt));
    // Light only adds to emission (the black dielectric's highlight), never takes from it.
    for (x, y, p) in covered(&lit, false) {
        assert!(p[0] == 255 && p[1] == p[2], "({x}, {y}): {p:?}");
    }
}

/// The spheres of the PBR picture: (centre, metallic, roughness).
const SPHERES: [(Vec3, f32, f32); 4] = [
    (Vec3::new(-1.1, 1.1, 0.0), 0.0, 0.2),
    (Vec3::new(1.1, 1.1, 0.0), 0.0, 0.8),
    (Vec3::new(-1.1, -1.1, 0.0), 1.0, 0.2),
    (Vec3::new(1.1, -1.1, 0.0), 1.0, 0.8),
];

#[test]
fn metals_and_dielectrics_smooth_and_rough_follow_the_brdf() {
    let Some(r) = common::renderer("model pbr spheres") else { return };
    let d = dir("pbr");
    let base = [0.9, 0.6, 0.2, 1.0];
    let meshes: Vec<relief_tangent::Mesh> = SPHERES
        .iter()
        .map(|(c, _, _)| {
            let mut m = shapes::uv_sphere(64, 32);
            m.positions.iter_mut().for_each(|p| *p = (Vec3::from(*p) + *c).to_array());
            m
        })
        .collect();
    let specs: Vec<PrimitiveSpec> = meshes.iter().map(|m| PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(m) }).collect();
    let mut f = GltfFile::from_primitives(&specs);
    for (k, (_, m, ro)) in SPHERES.iter().enumerate() {
        let mat = f.add_material(material(&format!("m{m} r{ro}"), base, None, *m, *ro));
        f.set_material(0, k, Some(mat));
    }
    let towards = Vec3::new(0.5, 0.6, 1.0).normalize();
    let lights = Lights { ambient: Vec3::splat(0.1), lights: vec![Light::Directional { towards, color: Vec3::ONE }] };
    let path = d.join("spheres.glb");
    f.write(&path).unwrap();
    let mut model = Model::load(&path).unwrap();
    let camera = Camera::looking_at(Vec3::new(0.0, 0.0, 7.0), Vec3::ZERO);
    model.scene.camera = camera;
    model.scene.lights = lights;
    assert!(model.parts.iter().all(|p| p.material.shading == relief_render::Shading::Pbr));
    let img = model.render(&r, SIZE, SIZE).unwrap();
    common::assert_golden("model-pbr-spheres", &r.adapter_info().file_tag(), &img, LIT);
    // Every pixel well inside a sphere, shaded on the CPU with the analytic sphere's normal:
    // the sphere's mean must match the twin's within a code and a half.
    let base = Vec3::new(base[0], base[1], base[2]);
    let mut brightest = [(0u8, [0u8; 4]); 4];
    for (k, &(c, metallic, roughness)) in SPHERES.iter().enumerate() {
        let (mut gpu, mut cpu, mut n) = (Vec3::ZERO, Vec3::ZERO, 0);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let (o, dir) = camera.pixel_ray(x, y, SIZE, SIZE);
                // |o + t dir - c| = 1.
                let oc = o - c;
                let b = oc.dot(dir);
                let disc = b * b - (oc.length_squared() - 1.0);
                if disc <= 0.0 {
                    continue;
                }
                let p = o + dir * (-b - disc.sqrt());
                let normal = (p - c).normalize();
                let v = -dir;
                let px = img.pixel(x, y);
                if px[0] > brightest[k].0 {
                    brightest[k] = (px[0], px);
                }
                // Away from the silhouette, where the tessellated outline and the sphere agree.
                if normal.dot(v) < 0.35 {
                    continue;
                }
                // The BRDF is isotropic: any frame around the normal is the tangent frame.
                let t = normal.any_orthonormal_vector();
                let bt = normal.cross(t);
                let local = |w: Vec3| Vec3::new(w.dot(t), w.dot(bt), w.dot(normal));
                let shade = pbr(base, metallic, roughness, Vec3::splat(0.1), 1.0, Vec3::ZERO, Vec3::Z, local(towards), local(v), Vec3::ONE, 1.0);
                gpu += Vec3::new(f32::from(px[0]), f32::from(px[1]), f32::from(px[2]));
                cpu += Vec3::new(f32::from(shade[0]), f32::from(shade[1]), f32::from(shade[2]));
                n += 1;
            }
        }
        let (gpu, cpu) = (gpu / n as f32, cpu / n as f32);
        eprintln!("sphere metallic {metallic} roughness {roughness}: {n} px, mean {gpu} vs twin {cpu}, brightest {:?}", brightest[k].1);
        assert!(n > 200, "{n} pixels");
        assert!((gpu - cpu).abs().max_element() < 1.5, "metallic {metallic} roughness {roughness}: {gpu} vs the twin's {cpu}");
    }
    // What the picture must show besides: a smooth highlight is brighter than a rough one, on
    // the metals (their red saturates when smooth) and on the dielectrics' white Fresnel layer
    // (seen in blue, where the orange base is dark).
    let (smooth_dielectric, rough_dielectric, smooth_metal, rough_metal) = (brightest[0].1, brightest[1].1, brightest[2].1, brightest[3].1);
    assert!(linear(smooth_metal).x > linear(rough_metal).x * 1.3, "{smooth_metal:?} vs {rough_metal:?}");
    assert!(linear(smooth_dielectric).z > linear(rough_dielectric).z * 1.2, "{smooth_dielectric:?} vs {rough_dielectric:?}");
}
