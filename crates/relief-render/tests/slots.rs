//! The glTF material model's mesh side on rendered pixels, against the CPU twins in
//! `relief_render::twin`: each texture read at its own UV set through its own transform
//! (`slot_uv`, `slot_delta`, `second_set_shift` under parallax), the normal texture's transform
//! undone on its normals (`unrotate_normal`), alpha mask and blend (`mask_discards`,
//! `alpha_output`), vertex colours and double-sided materials. Each test also shows it can fail
//! (the wrong convention predicts other pixels).

mod common;

use glam::{Mat4, Vec2, Vec3};
use relief_field::{Edge, Surface};
use relief_render::twin::{self, srgb_encode};
use relief_render::{
    AlphaMode, Camera, ColorMap, DrawMesh, Filter, Light, Lights, Material, Renderer, Scene, Technique, TextureSampler, TextureSlot, UvTransform,
};

const SIZE: u32 = 64;

/// Ambient 1 and no lights: a pixel is its base colour (times texture and vertex colour).
fn flat_lights() -> Lights {
    Lights { ambient: Vec3::ONE, lights: vec![] }
}

fn scene(r: &Renderer, mesh: &DrawMesh, m: &Material, eye: Vec3) -> Scene {
    let mut s = Scene::new(Camera::looking_at(eye, Vec3::ZERO), flat_lights());
    s.add(r.upload_mesh(mesh).unwrap(), r.upload_material(m).unwrap(), Mat4::IDENTITY);
    s
}

/// 8x8 texels, each its own colour (sRGB bytes), alpha rising with the column.
fn texels() -> ColorMap {
    let t = (0..64u32).map(|k| [(k % 8 * 32 + 8) as u8, (k / 8 * 32 + 8) as u8, 160, (k % 8 * 32 + 16) as u8]).collect();
    ColorMap::new(8, 8, t).unwrap()
}

/// The texel a nearest sampler with wrapping returns at `uv`.
fn nearest(map: &ColorMap, uv: Vec2) -> [u8; 4] {
    let (w, h) = map.size();
    let i = Edge::Wrap.resolve((uv.x * w as f32).floor() as i64, w);
    let j = Edge::Wrap.resolve((uv.y * h as f32).floor() as i64, h);
    map.texels()[(j * w + i) as usize]
}

/// The second UV set of the test plane: an affine function of the first, so the CPU knows it at
/// every pixel from the probe's UV.
fn uv1_of(uv: Vec2) -> Vec2 {
    Vec2::new(0.5 * uv.y + 0.2, 1.3 * uv.x - 0.1)
}

fn plane_with_second_uvs() -> DrawMesh {
    let m = DrawMesh::plane();
    let uv1 = m.vertices().iter().map(|v| uv1_of(Vec2::from(v.uv)).to_array()).collect();
    m.with_second_uvs(uv1).unwrap()
}

fn nearest_sampler() -> TextureSampler {
    TextureSampler { wrap_u: Some(Edge::Wrap), wrap_v: Some(Edge::Wrap), mag_filter: Filter::Nearest, min_filter: Filter::Nearest, mipmap_filter: None }
}

/// The share of covered pixels whose colour is more than 2 levels off `expect(hit, entry)`.
fn mismatch(r: &Renderer, s: &Scene, expect: &dyn Fn(Vec2, Vec2) -> [u8; 4]) -> (f32, usize) {
    let img = r.render(s, SIZE, SIZE).unwrap();
    let probe = r.render_probe(s, SIZE, SIZE).unwrap();
    let (mut bad, mut covered) = (0, 0);
    for (k, p) in probe.texels.iter().enumerate() {
        if !p.covered {
            continue;
        }
        covered += 1;
        let got = img.pixel(k as u32 % SIZE, k as u32 / SIZE);
        let want = expect(p.hit_uv, p.entry_uv);
        if (0..3).any(|c| (i32::from(got[c]) - i32::from(want[c])).abs() > 2) {
            bad += 1;
        }
    }
    (bad as f32 / covered.max(1) as f32, covered)
}

#[test]
fn each_texture_reads_its_own_uv_set_through_its_own_transform() {
    let Some(r) = common::renderer("texture slots") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    let map = texels();
    let slot = TextureSlot { uv_set: 1, transform: UvTransform::from_khr([0.1, 0.2], 0.5, [1.5, 0.75]), sampler: nearest_sampler() };
    let mut m = Material { albedo: Vec3::ONE, albedo_map: Some(map.clone()), technique: Technique::None, ..Material::default() };
    m.slots.base_color = slot;
    let mesh = plane_with_second_uvs();
    let opaque = |t: [u8; 4]| [t[0], t[1], t[2], 255];
    // Without parallax: the texel at the transformed second UV of the pixel.
    let s = scene(&r, &mesh, &m, Vec3::new(0.3, -0.2, 3.0));
    let (bad, covered) = mismatch(&r, &s, &|_, uv| opaque(nearest(&map, twin::slot_uv(&slot, uv, uv1_of(uv)))));
    assert!(covered > 1000 && bad < 0.03, "{bad} of {covered} pixels off the twin");
    // The test can fail: the first UV set, or no transform, predicts other pixels.
    let (wrong_set, _) = mismatch(&r, &s, &|_, uv| opaque(nearest(&map, slot.transform.apply(uv))));
    let (untransformed, _) = mismatch(&r, &s, &|_, uv| opaque(nearest(&map, uv1_of(uv))));
    assert!(wrong_set > 0.5 && untransformed > 0.5, "{wrong_set} {untransformed}");

    // With parallax: the hit moves the first UV set; the second follows it (second_set_shift),
    // so the texel is the one at the transformed second UV of the hit.
    let field = relief_parallax::test_surfaces::bricks(32);
    let parallax = Material { height: Some(Surface::new(field, 0.08, Edge::Wrap).unwrap()), technique: Technique::Offset, ..m.clone() };
    let s = scene(&r, &mesh, &parallax, Vec3::new(1.2, -0.9, 2.2));
    let (bad, covered) = mismatch(&r, &s, &|hit, _| opaque(nearest(&map, twin::slot_uv(&slot, hit, uv1_of(hit)))));
    assert!(covered > 1000 && bad < 0.04, "parallax: {bad} of {covered} pixels off the twin");
    let (unshifted, _) = mismatch(&r, &s, &|_, uv| opaque(nearest(&map, twin::slot_uv(&slot, uv, uv1_of(uv)))));
    assert!(unshifted > 0.2, "the shift matters: {unshifted}");
}

#[test]
fn the_second_sets_shift_follows_an_affine_map_exactly() {
    // For uv1 = A uv0 + b, d(uv1)/d(uv0) = A whatever the screen derivatives are.
    let a = glam::Mat2::from_cols(Vec2::new(0.0, 1.3), Vec2::new(0.5, 0.0));
    let (d0x, d0y) = (Vec2::new(0.02, 0.005), Vec2::new(-0.003, 0.017));
    let delta = Vec2::new(0.04, -0.07);
    let got = twin::second_set_shift(delta, d0x, d0y, a * d0x, a * d0y);
    assert!((got - a * delta).length() < 1e-6, "{got} vs {}", a * delta);
    assert_eq!(twin::second_set_shift(delta, Vec2::ZERO, Vec2::ZERO, d0x, d0y), Vec2::ZERO);
    // slot_delta is the transform's linear part: a shift of the UV moves the transformed UV by it.
    let slot = TextureSlot { transform: UvTransform::from_khr([0.3, -0.1], 1.1, [2.0, 0.5]), ..TextureSlot::default() };
    let p = Vec2::new(0.3, 0.8);
    let moved = twin::slot_uv(&slot, p + delta, p) - twin::slot_uv(&slot, p, p);
    assert!((moved - twin::slot_delta(&slot, delta, Vec2::ZERO)).length() < 1e-6);
}

#[test]
fn the_normal_textures_rotation_is_undone_on_its_normals() {
    let Some(r) = common::renderer("normal rotation") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    // Every texel leans towards the texture's +u.
    let texel = Vec3::new(0.5, 0.0, 0.866_025_4);
    let map = relief_normal::NormalMap::new(4, 4, vec![texel; 16]).unwrap();
    let mut m = Material { normal_map: Some(map), ..Material::default() };
    // glTF's rotation by a quarter turn: the texture's +u lies along the mesh's -v.
    m.slots.normal.transform = UvTransform::from_khr([0.0, 0.0], std::f32::consts::FRAC_PI_2, [1.0, 1.0]);
    let s = scene(&r, &DrawMesh::plane(), &m, Vec3::new(0.0, 0.0, 3.0));
    let frame = r.render_frame(&s, SIZE, SIZE).unwrap();
    // The plane's frame is the world's: tangent +x, bitangent +y, normal +z.
    let want = twin::unrotate_normal(&m, texel.normalize()).normalize();
    assert!((want - Vec3::new(0.0, -0.5, 0.866)).length() < 1e-3, "{want}");
    let covered: Vec<_> = frame.texels.iter().filter(|t| t.covered).collect();
    assert!(covered.len() > 1000);
    let worst = covered.iter().map(|t| (t.normal - want).length()).fold(0.0f32, f32::max);
    assert!(worst < 2e-3, "worst synced normal {worst} off {want}");
    // Unrotated, the normal would lean along +x: far from what is drawn.
    assert!(covered.iter().all(|t| (t.normal - texel.normalize()).length() > 0.5));
}

/// The colour target's byte for a linear value (alpha 1 over the background).
fn over(front: Vec3, alpha: f32, back: Vec3) -> [u8; 3] {
    let c = front * alpha + back * (1.0 - alpha);
    [srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z)]
}

#[test]
fn blended_surfaces_cover_what_lies_behind_them_back_to_front() {
    let Some(r) = common::renderer("alpha blend") else { return };
    let (near_c, far_c) = (Vec3::new(0.9, 0.2, 0.1), Vec3::new(0.1, 0.8, 0.2));
    let blend = |c: Vec3, a: f32| Material { albedo: c, opacity: a, alpha_mode: AlphaMode::Blend, technique: Technique::None, ..Material::default() };
    let (near, far) = (blend(near_c, 0.4), blend(far_c, 0.7));
    let plane = r.upload_mesh(&DrawMesh::plane()).unwrap();
    let mut s = Scene::new(Camera::looking_at(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO), flat_lights());
    let bg = s.background;
    // Added near first: the renderer must still draw the far one first.
    s.add(plane.clone(), r.upload_material(&near).unwrap(), Mat4::from_translation(Vec3::new(0.0, 0.0, 0.5)));
    s.add(plane, r.upload_material(&far).unwrap(), Mat4::IDENTITY);
    let img = r.render(&s, SIZE, SIZE).unwrap();
    let p = img.pixel(SIZE / 2, SIZE / 2);
    // The twin: premultiplied output, blended with One, OneMinusSrcAlpha in linear light.
    let behind = twin::alpha_output(&far, far_c, 0.7).truncate() + bg * (1.0 - 0.7);
    let want = twin::alpha_output(&near, near_c, 0.4).truncate() + behind * (1.0 - 0.4);
    let want = [srgb_encode(want.x), srgb_encode(want.y), srgb_encode(want.z)];
    assert!((0..3).all(|c| (i32::from(p[c]) - i32::from(want[c])).abs() <= 1), "{p:?} vs {want:?}");
    assert_eq!(p[3], 255, "the picture stays opaque");
    // The same as alpha * front + (1 - alpha) * back, twice; the other order differs.
    let far_over_bg = far_c * 0.7 + bg * 0.3;
    assert_eq!(over(near_c, 0.4, far_over_bg), want);
    let wrong = over(far_c, 0.7, near_c * 0.4 + bg * 0.6);
    assert!((0..3).any(|c| (i32::from(p[c]) - i32::from(wrong[c])).abs() > 10), "{p:?} vs wrong order {wrong:?}");
}

#[test]
fn masked_fragments_below_the_cutoff_are_cut_away() {
    let Some(r) = common::renderer("alpha mask") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    let map = texels();
    // Texture alpha (column i: (32 i + 16) / 255) times a vertex colour alpha of 0.8.
    let mut m = Material {
        albedo: Vec3::ONE,
        albedo_map: Some(map.clone()),
        alpha_mode: AlphaMode::Mask { cutoff: 0.5 },
        technique: Technique::None,
        ..Material::default()
    };
    m.slots.base_color.sampler = nearest_sampler();
    let plane = DrawMesh::plane();
    let n = plane.vertices().len();
    let mesh = plane.with_colors(vec![[1.0, 1.0, 1.0, 0.8]; n]).unwrap();
    let s = scene(&r, &mesh, &m, Vec3::new(0.0, 0.0, 3.0));
    // Where the surface is cut away the probe sees nothing either, so predict from an opaque
    // twin of the same plane.
    let uv_probe = r.render_probe(&scene(&r, &DrawMesh::plane(), &Material::default(), Vec3::new(0.0, 0.0, 3.0)), SIZE, SIZE).unwrap();
    let img = r.render(&s, SIZE, SIZE).unwrap();
    let bg = s.background;
    let bg = [srgb_encode(bg.x), srgb_encode(bg.y), srgb_encode(bg.z)];
    let (mut bad, mut cut, mut kept) = (0, 0, 0);
    for (k, p) in uv_probe.texels.iter().enumerate() {
        if !p.covered {
            continue;
        }
        let t = nearest(&map, p.entry_uv);
        let alpha = f32::from(t[3]) / 255.0 * 0.8;
        let got = img.pixel(k as u32 % SIZE, k as u32 / SIZE);
        assert_eq!(got[3], 255);
        let want = if twin::mask_discards(&m, alpha) {
            cut += 1;
            bg
        } else {
            kept += 1;
            [t[0], t[1], t[2]]
        };
        if (0..3).any(|c| (i32::from(got[c]) - i32::from(want[c])).abs() > 2) {
            bad += 1;
        }
    }
    let total = cut + kept;
    assert!(cut > total / 4 && kept > total / 4, "cut {cut}, kept {kept}");
    assert!((bad as f32) < 0.03 * total as f32, "{bad} of {total} pixels off the twin");
    // The verdict moves with the cutoff and the vertex alpha: at 0.8 x alpha, columns 0..4 go.
    assert!(twin::mask_discards(&m, 0.8 * 144.0 / 255.0) && !twin::mask_discards(&m, 0.8 * 176.0 / 255.0));
    assert!(!twin::mask_discards(&Material::default(), 0.0), "opaque materials discard nothing");
}

#[test]
fn vertex_colours_multiply_the_base_colour() {
    let Some(r) = common::renderer("vertex colours") else { return };
    let plane = DrawMesh::plane();
    // Red on the left edge (x = -1), blue on the right.
    let colors = plane.vertices().iter().map(|v| if v.position[0] < 0.0 { [1.0, 0.0, 0.0, 1.0] } else { [0.0, 0.0, 1.0, 1.0] }).collect();
    let mesh = plane.with_colors(colors).unwrap();
    let m = Material { albedo: Vec3::new(0.5, 1.0, 0.8), technique: Technique::None, ..Material::default() };
    let s = scene(&r, &mesh, &m, Vec3::new(0.0, 0.0, 2.4));
    let img = r.render(&s, SIZE, SIZE).unwrap();
    let probe = |x: u32| img.pixel(x, SIZE / 2);
    // At the centre the colour is halfway: albedo * (0.5, 0, 0.5).
    let c = probe(SIZE / 2);
    let want = [srgb_encode(0.25), 0, srgb_encode(0.4)];
    assert!((0..3).all(|k| (i32::from(c[k]) - i32::from(want[k])).abs() <= 6), "{c:?} vs {want:?}");
    // Left red, right blue, no green anywhere.
    let (l, rr) = (probe(SIZE / 2 - 18), probe(SIZE / 2 + 18));
    assert!(l[0] > l[2] + 40 && rr[2] > rr[0] + 40 && l[1] == 0 && rr[1] == 0, "{l:?} {rr:?}");
    // A mesh without colours draws the base colour itself.
    let plain = r.render(&scene(&r, &DrawMesh::plane(), &m, Vec3::new(0.0, 0.0, 2.4)), SIZE, SIZE).unwrap().pixel(SIZE / 2, SIZE / 2);
    let want = [srgb_encode(0.5), srgb_encode(1.0), srgb_encode(0.8)];
    assert!((0..3).all(|k| (i32::from(plain[k]) - i32::from(want[k])).abs() <= 1), "{plain:?} vs {want:?}");
}

#[test]
fn double_sided_materials_shade_back_faces_with_the_normal_turned_over() {
    let Some(r) = common::renderer("double sided") else { return };
    // Seen from behind (-z), lit from the eye's side.
    let lights = Lights { ambient: Vec3::splat(0.05), lights: vec![Light::Directional { towards: Vec3::new(0.0, 0.0, -1.0), color: Vec3::ONE }] };
    let draw = |m: &Material, lights: &Lights| {
        let mut s = Scene::new(Camera::looking_at(Vec3::new(0.0, 0.0, -3.0), Vec3::ZERO), lights.clone());
        s.add(r.upload_mesh(&DrawMesh::plane()).unwrap(), r.upload_material(m).unwrap(), Mat4::IDENTITY);
        let bg = s.background;
        (r.render(&s, SIZE, SIZE).unwrap().pixel(SIZE / 2, SIZE / 2), [srgb_encode(bg.x), srgb_encode(bg.y), srgb_encode(bg.z)])
    };
    let single = Material { technique: Technique::None, ..Material::default() };
    let double = Material { double_sided: true, ..single.clone() };
    let (p, bg) = draw(&single, &lights);
    assert_eq!(&p[..3], &bg, "a single-sided plane's back face is culled");
    let (p, _) = draw(&double, &lights);
    // The back face's normal is -z, towards the light and the eye: Blinn-Phong head on.
    let want = twin::blinn_phong(&double, double.albedo, Vec3::splat(0.05), Vec3::Z, Vec3::Z, Vec3::Z, Vec3::ONE, 1.0);
    assert!((0..3).all(|k| (i32::from(p[k]) - i32::from(want[k])).abs() <= 2), "{p:?} vs {want:?}");
    // Lit from the front side only, the back face gets ambient alone.
    let front_lit = Lights { lights: vec![Light::Directional { towards: Vec3::Z, color: Vec3::ONE }], ..lights };
    let (p, _) = draw(&double, &front_lit);
    let ambient = srgb_encode(0.8 * 0.05);
    assert!((0..3).all(|k| (i32::from(p[k]) - i32::from(ambient)).abs() <= 2), "{p:?} vs ambient {ambient}");
}

#[test]
fn a_back_faces_normal_map_turns_over_with_its_whole_frame() {
    let Some(r) = common::renderer("double-sided frame") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    let texel = Vec3::new(0.5, 0.0, 0.866_025_4);
    let map = relief_normal::NormalMap::new(4, 4, vec![texel; 16]).unwrap();
    let m = Material { normal_map: Some(map), double_sided: true, ..Material::default() };
    let frame = |eye: Vec3| r.render_frame(&scene(&r, &DrawMesh::plane(), &m, eye), SIZE, SIZE).unwrap();
    // From the front the synced normal is the texel in the world frame (T +x, B +y, N +z); from
    // behind, glTF's back face turns T, B and N over: the whole normal is turned over.
    for (eye, want) in [(Vec3::new(0.0, 0.0, 3.0), texel.normalize()), (Vec3::new(0.0, 0.0, -3.0), -texel.normalize())] {
        let f = frame(eye);
        let covered: Vec<_> = f.texels.iter().filter(|t| t.covered).collect();
        assert!(covered.len() > 1000, "{eye}: {} pixels", covered.len());
        let worst = covered.iter().map(|t| (t.normal - want).length()).fold(0.0f32, f32::max);
        assert!(worst < 2e-3, "seen from {eye}: worst {worst} off {want}");
    }
}
