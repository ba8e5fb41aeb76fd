//! The mesh side of a glTF model's materials, drawn: alpha mask and blend, KHR_texture_transform
//! (offset, rotation and scale together), two UV sets, vertex colours and doubleSided. Each is a
//! small golden image (`tests/golden/model-*.png`, FLIP) and a numeric probe computed from glTF's
//! convention, so that a bless cannot hide a wrong one. Assets are made by the test with
//! relief-io's glTF builder. GPU tests skip, with a message, without an adapter (a failure under
//! `RELIEF_REQUIRE_GPU=1`).
//!
//! References: `RELIEF_BLESS=1 cargo test -p relief-scene --test model_geometry` rewrites them; a
//! missing one fails under `CI`, and is written (loudly) elsewhere.

#[path = "../../relief-render/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};

use common::Check;

use glam::{Vec2, Vec3};
use relief_io::gltf::json::accessor::ComponentType;
use relief_io::gltf::{GltfFile, ImageSource, PrimitiveSpec, TextureTransform, json};
use relief_render::twin::{srgb_decode, srgb_encode};
use relief_render::{Lights, Renderer, RgbaImage};
use relief_scene::Model;
use relief_tangent::shapes;

const SIZE: u32 = 96;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-geometry-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

use relief_testkit::renderer;

/// relief-render's limits for lit goldens, which hold across lavapipe and llvmpipe-GL.
const LIT: &[Check] = &[Check::Mean(0.01), Check::Percentile { percentile: 0.99, threshold: 0.15 }];

/// Compares with `tests/golden/<name>.png` by relief-render's golden harness.
fn assert_golden(name: &str, r: &Renderer, actual: &RgbaImage) {
    common::assert_golden(name, &r.adapter_info().file_tag(), actual, LIT);
}

/// A unit quad in the XY plane facing +Z (UVs 0..1, v up), moved by `d`.
fn quad(d: Vec3) -> relief_tangent::Mesh {
    let mut m = shapes::plane(1, 1);
    m.positions.iter_mut().for_each(|p| *p = (Vec3::from(*p) + d).to_array());
    m
}

fn pbr(factor: [f32; 4], texture: Option<(usize, u32)>) -> json::material::PbrMetallicRoughness {
    json::material::PbrMetallicRoughness {
        base_color_factor: json::material::PbrBaseColorFactor(factor),
        base_color_texture: texture.map(|(t, set)| json::texture::Info {
            index: json::Index::new(t as u32),
            tex_coord: set,
            extensions: None,
            extras: Default::default(),
        }),
        metallic_factor: json::material::StrengthFactor(0.0),
        ..Default::default()
    }
}

fn material(pbr: json::material::PbrMetallicRoughness) -> json::Material {
    json::Material { pbr_metallic_roughness: pbr, ..Default::default() }
}

/// A file of these primitives (no normal textures), primitive `k` drawn with `materials[k]`.
fn file(meshes: &[relief_tangent::Mesh], materials: Vec<json::Material>, textures: Vec<ImageSource>) -> GltfFile {
    let specs: Vec<PrimitiveSpec> = meshes.iter().map(|m| PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(m) }).collect();
    let mut f = GltfFile::from_primitives(&specs);
    for t in textures {
        f.add_texture(t, None).unwrap();
    }
    for (k, m) in materials.into_iter().enumerate() {
        let index = f.add_material(m);
        f.set_material(0, k, Some(index));
    }
    f
}

/// Sets every sampler of the file to nearest filtering (so a pixel shows one texel).
fn nearest(f: &mut GltfFile) {
    let root = f.json_mut();
    root.samplers = vec![json::texture::Sampler {
        mag_filter: Some(json::validation::Checked::Valid(json::texture::MagFilter::Nearest)),
        min_filter: Some(json::validation::Checked::Valid(json::texture::MinFilter::Nearest)),
        ..Default::default()
    }];
    for t in &mut root.textures {
        t.sampler = Some(json::Index::new(0));
    }
}

fn load(d: &Path, name: &str, f: &GltfFile) -> Model {
    let path = d.join(name);
    f.write(&path).unwrap();
    Model::load(&path).unwrap()
}

/// Unlit: ambient 1 and no lights, shaded with Blinn-Phong (whose ambient term is the base
/// colour; glTF's BRDF adds its Fresnel reflectance), so a pixel is its base colour (what the
/// probes compute).
fn unlit(mut m: Model) -> Model {
    m.scene.lights = Lights { ambient: Vec3::ONE, lights: vec![] };
    for p in &mut m.parts {
        p.material.shading = relief_render::Shading::BlinnPhong;
    }
    m
}

/// The pixel a world point lands on, through the model's default camera.
fn pixel_of(m: &Model, p: Vec3) -> (u32, u32) {
    let clip = m.scene.camera.view_projection(SIZE, SIZE) * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    (((ndc.x + 1.0) * 0.5 * SIZE as f32) as u32, ((1.0 - ndc.y) * 0.5 * SIZE as f32) as u32)
}

fn linear(p: [u8; 4]) -> Vec3 {
    Vec3::new(srgb_decode(p[0]), srgb_decode(p[1]), srgb_decode(p[2]))
}

fn close(got: [u8; 4], want: [u8; 3], tolerance: i32) -> bool {
    (0..3).all(|c| (i32::from(got[c]) - i32::from(want[c])).abs() <= tolerance)
}

fn background(img: &RgbaImage) -> [u8; 4] {
    img.pixel(0, 0)
}

/// The quad points (u, v in relief's convention) at the centres of a `n x n` grid, inset.
fn grid(n: u32) -> Vec<Vec2> {
    (0..n * n).map(|k| Vec2::new((k % n) as f32 + 0.5, (k / n) as f32 + 0.5) / n as f32).collect()
}

/// 4x4 texels, each its own opaque colour; row 0 at the image's bottom (relief's rows).
fn palette() -> Vec<[u8; 4]> {
    (0..16u32).map(|k| [(k % 4 * 70 + 20) as u8, (k / 4 * 70 + 20) as u8, (200 - k * 10) as u8, 255]).collect()
}

/// The palette texel glTF's nearest sampler returns at glTF UV `t` (v down the image), wrapping.
fn palette_at(t: [f32; 2]) -> Option<[u8; 3]> {
    let (x, y) = (t[0] * 4.0, t[1] * 4.0);
    // Too near a texel edge to call.
    if (x - x.round()).abs() < 0.15 || (y - y.round()).abs() < 0.15 {
        return None;
    }
    let i = (x.floor() as i32).rem_euclid(4) as usize;
    // glTF's row 0 is the image's top: relief's row 3.
    let j = 3 - (y.floor() as i32).rem_euclid(4) as usize;
    let p = palette()[j * 4 + i];
    Some([p[0], p[1], p[2]])
}

/// Probes a textured unit quad at the origin at grid points against `expect(uv)`, glTF UV in,
/// texel out; returns (points called, points off).
fn probe_texels(m: &Model, img: &RgbaImage, expect: &dyn Fn(Vec2) -> Option<[u8; 3]>) -> (usize, usize) {
    let (mut called, mut off) = (0, 0);
    for uv in grid(8) {
        let Some(want) = expect(uv) else { continue };
        let (x, y) = pixel_of(m, Vec3::new(uv.x - 0.5, uv.y - 0.5, 0.0));
        called += 1;
        if !close(img.pixel(x, y), want, 2) {
            off += 1;
        }
    }
    (called, off)
}

#[test]
fn model_texture_transform_offsets_rotates_and_scales_the_base_colour() {
    let Some(r) = renderer("texture transform") else { return };
    let d = dir("transform");
    let t = r#"{"offset":[0.25,-0.4],"rotation":0.7,"scale":[1.5,0.8]}"#;
    let mut info = pbr([1.0; 4], Some((0, 0)));
    info.base_color_texture.as_mut().unwrap().extensions = Some(json::extensions::texture::Info {
        texture_transform: Some(json::deserialize::from_str(t).unwrap()),
        others: Default::default(),
    });
    let mut f = file(&[quad(Vec3::ZERO)], vec![material(info)], vec![ImageSource::Embedded { width: 4, height: 4, texels: palette() }]);
    f.json_mut().extensions_used = vec!["KHR_texture_transform".into()];
    nearest(&mut f);
    let m = unlit(load(&d, "moved.glb", &f));
    let img = m.render(&r, SIZE, SIZE).unwrap();
    // glTF's convention, by relief-io's reading of the extension (its matrix, on glTF's UVs).
    let khr = TextureTransform { offset: [0.25, -0.4], rotation: 0.7, scale: [1.5, 0.8], tex_coord: None };
    let (called, off) = probe_texels(&m, &img, &|uv| palette_at(khr.apply([uv.x, 1.0 - uv.y])));
    assert!(called >= 24 && off == 0, "{off} of {called} probes off");
    // The probe can fail: without the transform, or with the rotation's sign turned, the texels
    // differ.
    let (_, plain) = probe_texels(&m, &img, &|uv| palette_at([uv.x, 1.0 - uv.y]));
    let turned = TextureTransform { rotation: -0.7, ..khr };
    let (_, wrong) = probe_texels(&m, &img, &|uv| palette_at(turned.apply([uv.x, 1.0 - uv.y])));
    assert!(plain > called / 2 && wrong > called / 2, "untransformed {plain}, turned {wrong} of {called}");
    assert_golden("model-texture-transform", &r, &img);
}

#[test]
fn model_two_uv_sets_each_texture_reads_its_own() {
    let Some(r) = renderer("two uv sets") else { return };
    let d = dir("two-sets");
    let q = quad(Vec3::ZERO);
    // TEXCOORD_1: the first set turned a quarter and doubled, so the texture repeats twice.
    let uv1: Vec<[f32; 2]> = q.uvs.iter().map(|uv| [2.0 * uv[1], 1.0 - uv[0]]).collect();
    let mut f = file(std::slice::from_ref(&q), vec![material(pbr([1.0; 4], Some((0, 1))))], vec![ImageSource::Embedded { width: 4, height: 4, texels: palette() }]);
    f.add_uvs(0, 0, 1, &uv1);
    nearest(&mut f);
    let m = unlit(load(&d, "two.glb", &f));
    assert!(m.parts[0].mesh.second_uvs().is_some() && m.parts[0].material.slots.base_color.uv_set == 1);
    assert!(m.notes.is_empty(), "{:?}", m.notes);
    let img = m.render(&r, SIZE, SIZE).unwrap();
    let set1 = |uv: Vec2| [2.0 * uv.y, uv.x];
    let (called, off) = probe_texels(&m, &img, &|uv| {
        let t = set1(uv);
        palette_at([t[0], t[1]])
    });
    assert!(called >= 24 && off == 0, "{off} of {called} probes off");
    // Read through TEXCOORD_0 instead, the texels differ.
    let (_, wrong) = probe_texels(&m, &img, &|uv| palette_at([uv.x, 1.0 - uv.y]));
    assert!(wrong > called / 2, "{wrong} of {called}");
    assert_golden("model-two-uv-sets", &r, &img);
}

#[test]
fn model_vertex_colours_multiply_the_base_colour() {
    let Some(r) = renderer("vertex colours") else { return };
    let d = dir("colours");
    let q = quad(Vec3::ZERO);
    // A colour linear in the UV, so any triangulation interpolates it exactly: (u, v, 1 - u).
    let colors: Vec<[f32; 4]> = q.uvs.iter().map(|uv| [uv[0], uv[1], 1.0 - uv[0], 1.0]).collect();
    let factor = [1.0, 0.8, 0.6, 1.0];
    let mut f = file(&[q], vec![material(pbr(factor, None))], vec![]);
    f.add_colors(0, 0, &colors, ComponentType::U16, false);
    let m = unlit(load(&d, "colours.glb", &f));
    assert!(m.parts[0].mesh.colors().is_some() && m.notes.is_empty(), "{:?}", m.notes);
    let img = m.render(&r, SIZE, SIZE).unwrap();
    let mut probed = 0;
    for uv in grid(5) {
        let want = Vec3::new(uv.x * factor[0], uv.y * factor[1], (1.0 - uv.x) * factor[2]);
        let (x, y) = pixel_of(&m, Vec3::new(uv.x - 0.5, uv.y - 0.5, 0.0));
        let got = linear(img.pixel(x, y));
        // Within a pixel's step of the interpolated colour (the quad spans ~50 pixels).
        assert!((got - want).abs().max_element() < 0.035, "uv {uv}: {got} vs {want}");
        probed += 1;
    }
    assert_eq!(probed, 25);
    assert_golden("model-vertex-colours", &r, &img);
}

/// Two quads side by side (left `x < 0`, right `x > 0`) with materials `left` and `right`.
fn side_by_side(left: json::Material, right: json::Material, textures: Vec<ImageSource>, flip: bool) -> GltfFile {
    let mut quads = [quad(Vec3::new(-0.6, 0.0, 0.0)), quad(Vec3::new(0.6, 0.0, 0.0))];
    if flip {
        // Facing -Z: the winding and the normals turned.
        for q in &mut quads {
            q.indices.chunks_exact_mut(4).for_each(<[u32]>::reverse);
            q.normals.iter_mut().for_each(|n| n[2] = -n[2]);
        }
    }
    file(&quads, vec![left, right], textures)
}

/// Pixels that are not the background in columns `xs`, and their mean linear colour.
fn lit(img: &RgbaImage, xs: std::ops::Range<u32>) -> (usize, Vec3) {
    let bg = background(img);
    let mut n = 0;
    let mut sum = Vec3::ZERO;
    for y in 0..img.height() {
        for x in xs.clone() {
            if img.pixel(x, y) != bg {
                n += 1;
                sum += linear(img.pixel(x, y));
            }
        }
    }
    (n, sum / n.max(1) as f32)
}

#[test]
fn model_alpha_mask_cuts_away_what_is_below_the_cutoff() {
    let Some(r) = renderer("alpha mask") else { return };
    let d = dir("mask");
    // alpha = factor 0.8 x texture: left 0.8 x 140/255 = 0.44 (cut), right 0.8 x 180/255 = 0.56.
    let textures = || {
        vec![
            ImageSource::Embedded { width: 1, height: 1, texels: vec![[230, 90, 40, 140]] },
            ImageSource::Embedded { width: 1, height: 1, texels: vec![[40, 160, 230, 180]] },
        ]
    };
    let masked = |t: usize, mode: json::material::AlphaMode| json::Material {
        alpha_mode: json::validation::Checked::Valid(mode),
        alpha_cutoff: None,
        ..material(pbr([1.0, 1.0, 1.0, 0.8], Some((t, 0))))
    };
    use json::material::AlphaMode::{Mask, Opaque};
    let m = load(&d, "mask.glb", &side_by_side(masked(0, Mask), masked(1, Mask), textures(), false));
    let o = load(&d, "opaque.glb", &side_by_side(masked(0, Opaque), masked(1, Opaque), textures(), false));
    assert!(m.notes.is_empty(), "{:?}", m.notes);
    let (img, opaque) = (m.render(&r, SIZE, SIZE).unwrap(), o.render(&r, SIZE, SIZE).unwrap());
    // Probe: the cut quad leaves the background; the kept one draws exactly as if opaque, alpha 1.
    assert_eq!(lit(&img, 0..40).0, 0, "the left quad (alpha 0.44) is cut away");
    let (kept, mean) = lit(&img, 56..96);
    let (want_n, want) = lit(&opaque, 56..96);
    assert!(kept > 300 && kept == want_n && (mean - want).abs().max_element() < 1e-6, "{kept} vs {want_n}: {mean} vs {want}");
    assert!(lit(&opaque, 0..40).0 > 300, "opaque, the left quad draws");
    assert!(img.as_bytes().chunks_exact(4).all(|p| p[3] == 255));
    assert_golden("model-alpha-mask", &r, &img);
}

#[test]
fn model_alpha_blend_is_alpha_front_plus_one_minus_alpha_back() {
    let Some(r) = renderer("alpha blend") else { return };
    let d = dir("blend");
    // A wide opaque blue quad behind, a red one in front: factor alpha 0.8 x texture 160/255.
    let front = quad(Vec3::new(0.0, 0.0, 0.3));
    let mut back = quad(Vec3::ZERO);
    back.positions.iter_mut().for_each(|p| *p = [p[0] * 2.0, p[1] * 2.0, -0.3]);
    let make = |mode: json::material::AlphaMode, with_front: bool| {
        let red = json::Material {
            alpha_mode: json::validation::Checked::Valid(mode),
            ..material(pbr([1.0, 1.0, 1.0, 0.8], Some((0, 0))))
        };
        let blue = material(pbr([0.1, 0.2, 0.9, 1.0], None));
        let texture = vec![ImageSource::Embedded { width: 1, height: 1, texels: vec![[240, 60, 30, 160]] }];
        if with_front { file(&[front.clone(), back.clone()], vec![red, blue], texture) } else { file(&[back.clone()], vec![blue], vec![]) }
    };
    use json::material::AlphaMode::{Blend, Opaque};
    let blended = unlit(load(&d, "blend.glb", &make(Blend, true)));
    assert!(blended.notes.is_empty(), "{:?}", blended.notes);
    let img = blended.render(&r, SIZE, SIZE).unwrap();
    // The same camera for the references: the blended model's.
    let with_camera = |mut m: Model| {
        m.scene.camera = blended.scene.camera;
        unlit(m).render(&r, SIZE, SIZE).unwrap()
    };
    let front_opaque = with_camera(load(&d, "opaque.glb", &make(Opaque, true)));
    let back_only = with_camera(load(&d, "back.glb", &make(Opaque, false)));
    // Probe: wherever the front quad is, blended = alpha front + (1 - alpha) back, in linear light.
    let alpha = 0.8 * 160.0 / 255.0;
    let front_px = with_camera(load(&d, "front-only.glb", &file(std::slice::from_ref(&front), vec![material(pbr([1.0; 4], None))], vec![])));
    let (mut probed, mut worst) = (0, 0.0f32);
    for k in 0..(SIZE * SIZE) {
        let (x, y) = (k % SIZE, k / SIZE);
        if front_px.pixel(x, y) == background(&front_px) {
            continue;
        }
        let want = linear(front_opaque.pixel(x, y)) * alpha + linear(back_only.pixel(x, y)) * (1.0 - alpha);
        let want = [srgb_encode(want.x), srgb_encode(want.y), srgb_encode(want.z)];
        let got = img.pixel(x, y);
        worst = worst.max((0..3).map(|c| (f32::from(got[c]) - f32::from(want[c])).abs()).fold(0.0, f32::max));
        assert_eq!(got[3], 255);
        probed += 1;
    }
    assert!(probed > 500 && worst <= 2.0, "{probed} pixels, worst {worst} levels off alpha front + (1 - alpha) back");
    // Where only the back quad is, it shows as it is.
    let behind_only = (0..SIZE * SIZE).filter(|k| front_px.pixel(k % SIZE, k / SIZE) == background(&front_px)).collect::<Vec<_>>();
    assert!(behind_only.iter().all(|k| img.pixel(k % SIZE, k / SIZE) == back_only.pixel(k % SIZE, k / SIZE)));
    assert_golden("model-alpha-blend", &r, &img);
}

#[test]
fn model_double_sided_draws_back_faces_with_the_normal_turned_over() {
    let Some(r) = renderer("double sided") else { return };
    let d = dir("double");
    let mat = |double_sided: bool| json::Material { double_sided, ..material(pbr([0.9, 0.7, 0.3, 1.0], None)) };
    // Both quads face away from the default camera: it sees their back faces, lit by the rig.
    let m = load(&d, "double.glb", &side_by_side(mat(false), mat(true), vec![], true));
    assert!(m.notes.is_empty(), "{:?}", m.notes);
    let img = m.render(&r, SIZE, SIZE).unwrap();
    // Probe: the single-sided quad is culled; the double-sided one looks exactly like the same
    // quad facing the camera (its normal turned over is the front face's normal).
    assert_eq!(lit(&img, 0..40).0, 0, "a single-sided back face is culled");
    let mut front = load(&d, "front.glb", &side_by_side(mat(false), mat(false), vec![], false));
    front.scene.camera = m.scene.camera;
    let facing = front.render(&r, SIZE, SIZE).unwrap();
    let ((n, mean), (want_n, want)) = (lit(&img, 56..96), lit(&facing, 56..96));
    assert!(n > 300 && n == want_n && (mean - want).abs().max_element() < 2e-3, "{n} vs {want_n}: {mean} vs {want}");
    // And it is lit by the key light, not only the ambient term.
    assert!(mean.x > 0.9 * 0.12 * 2.0, "{mean}");
    assert_golden("model-double-sided", &r, &img);
}

#[test]
fn a_mirroring_node_keeps_its_front_faces() {
    let Some(r) = renderer("mirroring node") else { return };
    let d = dir("mirror");
    let mut f = file(&[quad(Vec3::ZERO)], vec![material(pbr([0.9, 0.7, 0.3, 1.0], None))], vec![]);
    let plain = load(&d, "plain.glb", &f).render(&r, SIZE, SIZE).unwrap();
    // Mirrored in x, the quad (symmetric about x = 0, normal +z) is the same surface: glTF's
    // winding rule keeps its front face towards +z, so it draws exactly as before.
    f.json_mut().nodes[0].scale = Some([-1.0, 1.0, 1.0]);
    let m = load(&d, "mirrored.glb", &f);
    let mirrored = m.render(&r, SIZE, SIZE).unwrap();
    let ((n, mean), (want_n, want)) = (lit(&mirrored, 0..SIZE), lit(&plain, 0..SIZE));
    assert!(n > 500 && n == want_n && (mean - want).abs().max_element() < 2e-3, "{n} vs {want_n}: {mean} vs {want}");
    // Without the rule the renderer would cull it: the winding the file states, under the mirror.
    let mut unturned = m.clone();
    unturned.parts[0].mesh = unturned.parts[0].mesh.clone().with_winding_reversed();
    assert_eq!(lit(&unturned.render(&r, SIZE, SIZE).unwrap(), 0..SIZE).0, 0);
}
