//! The parallax options by their effect on rendered pixels: depth offset lets a sphere show in
//! the mortar of a POM brick plane and hides it under the bricks; silhouette discard lets the
//! background through where a grazing cube face's relief falls below the polygon's edge. Each
//! test renders with the option off as well and asserts the difference.

mod common;

use glam::{Mat4, Vec2, Vec3};
use relief_field::{Edge, Surface};
use relief_parallax::{Fragment, Options, Tracer};
use relief_render::{Camera, DrawMesh, Light, Lights, Material, ParallaxParams, Renderer, RgbaImage, Scene, Technique};

const SIZE: u32 = 96;
const AMPLITUDE: f32 = 0.05;

fn lights() -> Lights {
    Lights { ambient: Vec3::splat(0.6), lights: vec![Light::Directional { towards: Vec3::new(0.2, 0.3, 1.0), color: Vec3::splat(0.4) }] }
}

fn red(img: &RgbaImage, x: u32, y: u32) -> bool {
    let p = &img.as_bytes()[((y * SIZE + x) * 4) as usize..][..3];
    u32::from(p[0]) > 2 * u32::from(p[1]) + 20 && u32::from(p[0]) > 2 * u32::from(p[2]) + 20
}

/// A POM brick plane (z = 0, the bricks' tops; the mortar 2 a (1 - 0.1) world units below) and a
/// red sphere whose cap rises between the mortar floor and the bricks' tops, seen from above.
fn brick_plane_and_sphere(r: &Renderer, surface: &Surface, depth_offset: bool) -> (Scene, Material) {
    let plane = Material {
        height: Some(surface.clone()),
        albedo: Vec3::splat(0.8),
        technique: Technique::Occlusion,
        parallax: ParallaxParams { depth_offset, ..Default::default() },
        ..Material::default()
    };
    let sphere = Material { albedo: Vec3::new(1.0, 0.0, 0.0), specular: Vec3::ZERO, technique: Technique::None, ..Material::default() };
    let mut s = Scene::new(Camera::looking_at(Vec3::new(0.0, 0.0, 2.6), Vec3::ZERO), lights());
    s.add(r.upload_mesh(&DrawMesh::plane()).unwrap(), r.upload_material(&plane).unwrap(), Mat4::IDENTITY);
    // Radius 2, top at z = -0.03: inside the 0.09-deep mortar near its top, below the bricks.
    let transform = Mat4::from_translation(Vec3::new(0.0, 0.0, -2.03)) * Mat4::from_scale(Vec3::splat(2.0));
    s.add(r.upload_mesh(&DrawMesh::uv_sphere(96, 48)).unwrap(), r.upload_material(&sphere).unwrap(), transform);
    (s, plane)
}

#[test]
fn depth_offset_hides_the_sphere_under_the_bricks_and_shows_it_in_the_mortar() {
    let Some(r) = common::renderer("depth offset") else { return };
    let surface = Surface::new(relief_parallax::test_surfaces::bricks(32), AMPLITUDE, Edge::Wrap).unwrap();
    let mut tracer = Tracer::new(&surface, Options::default()).unwrap();
    tracer.prepare_all();
    let (scene, plane) = brick_plane_and_sphere(&r, &surface, true);
    let cpu = plane.technique.cpu(&plane.parallax).unwrap();
    let with = r.render(&scene, SIZE, SIZE).unwrap();
    let without = r.render(&brick_plane_and_sphere(&r, &surface, false).0, SIZE, SIZE).unwrap();
    // Classify each pixel by where the POM hit lies against the sphere under it (the CPU twin's
    // hit, in world units below the plane: UV units times 2).
    let (mut visible, mut hidden) = (Vec::new(), Vec::new());
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (o, d) = scene.camera.pixel_ray(x, y, SIZE, SIZE);
            let p = o + d * (-o.z / d.z);
            if p.x.abs() > 0.95 || p.y.abs() > 0.95 {
                continue;
            }
            let uv = Vec2::new(p.x + 1.0, p.y + 1.0) * 0.5;
            let hit = tracer.trace(cpu, Fragment::new(uv, -d)).unwrap();
            let hit_z = -2.0 * hit.depth;
            // The sphere's surface under the hit, if any (centre (0, 0, -2.03), radius 2).
            let rho2 = p.x * p.x + p.y * p.y;
            if rho2 >= 4.0 {
                continue;
            }
            let sphere_z = -2.03 + (4.0 - rho2).sqrt();
            if sphere_z > hit_z + 0.01 {
                visible.push((x, y));
            } else if sphere_z < hit_z - 0.01 {
                hidden.push((x, y));
            }
        }
    }
    assert!(visible.len() > 100 && hidden.len() > 100, "{} mortar and {} brick pixels over the sphere", visible.len(), hidden.len());
    let share = |img: &RgbaImage, px: &[(u32, u32)]| px.iter().filter(|&&(x, y)| red(img, x, y)).count() as f32 / px.len() as f32;
    let (shown, covered) = (share(&with, &visible), share(&with, &hidden));
    let shown_without = share(&without, &visible);
    eprintln!(
        "depth offset: sphere seen in {:.1}% of {} mortar pixels ({:.1}% without the depth write), in {:.1}% of {} brick pixels",
        100.0 * shown,
        visible.len(),
        100.0 * shown_without,
        100.0 * covered,
        hidden.len()
    );
    assert!(shown > 0.9, "with depth offset the sphere shows in the mortar: {shown}");
    assert!(covered < 0.05, "with depth offset the bricks hide the sphere: {covered}");
    // Without the corrected depth the plane's own depth (its top) hides the whole cap.
    assert!(shown_without < 0.05, "without depth offset the sphere is hidden everywhere: {shown_without}");
    assert!(shown - shown_without > 0.85);
}

/// The cube, its faces POM-mapped over a relief whose floor lies below the polygon, seen at a
/// grazing angle to its top face.
fn grazing_cube(r: &Renderer, silhouette: bool) -> Scene {
    let field = relief_field::HeightField::from_fn(16, 16, |i, j| if (i / 4 + j / 4) % 2 == 0 { 0.9 } else { 0.2 }).unwrap();
    let m = Material {
        height: Some(Surface::new(field, 0.08, Edge::Clamp).unwrap()),
        albedo: Vec3::new(0.9, 0.9, 0.2),
        technique: Technique::Occlusion,
        parallax: ParallaxParams { silhouette, ..Default::default() },
        ..Material::default()
    };
    // About 80 degrees from the top face's normal, looking along -z.
    let eye = Vec3::new(0.3, 1.0 + 4.0 * 10f32.to_radians().tan(), 5.0);
    let mut s = Scene::new(Camera::looking_at(eye, Vec3::new(0.0, 0.9, 0.0)), lights());
    s.add(r.upload_mesh(&DrawMesh::cube()).unwrap(), r.upload_material(&m).unwrap(), Mat4::IDENTITY);
    s
}

#[test]
fn silhouette_discard_lets_the_background_through_at_a_grazing_edge() {
    let Some(r) = common::renderer("silhouette") else { return };
    let (on, off) = (grazing_cube(&r, true), grazing_cube(&r, false));
    let bg = on.background;
    let bg = [relief_render::twin::srgb_encode(bg.x), relief_render::twin::srgb_encode(bg.y), relief_render::twin::srgb_encode(bg.z)];
    let (a, b) = (r.render(&on, SIZE, SIZE).unwrap(), r.render(&off, SIZE, SIZE).unwrap());
    let is_bg = |img: &RgbaImage, k: usize| img.as_bytes()[k * 4..k * 4 + 3] == bg;
    let footprint: Vec<usize> = (0..(SIZE * SIZE) as usize).filter(|&k| !is_bg(&b, k)).collect();
    let through = footprint.iter().filter(|&&k| is_bg(&a, k)).count();
    let gained = (0..(SIZE * SIZE) as usize).filter(|&k| is_bg(&b, k) && !is_bg(&a, k)).count();
    eprintln!("silhouette: {} cube pixels without discard, {through} of them show the background with it", footprint.len());
    assert!(footprint.len() > 1000, "the cube covers {} pixels", footprint.len());
    assert!(through > 40, "with silhouette discard the background shows through: {through} pixels");
    assert!(through * 4 < footprint.len(), "only near the edges: {through} of {}", footprint.len());
    assert_eq!(gained, 0, "discard only removes fragments");
    // Where the background shows, the hit left the face's UV square: the top face's far edge
    // (the upper rows of the cube's footprint), not its middle.
    let top_row = footprint.iter().map(|&k| k / SIZE as usize).min().unwrap();
    let rows: Vec<usize> = footprint.iter().filter(|&&k| is_bg(&a, k)).map(|&k| k / SIZE as usize).collect();
    let near_top = rows.iter().filter(|&&y| y < top_row + 12).count();
    assert!(near_top * 2 > rows.len(), "{near_top} of {} discarded pixels within 12 rows of the far edge (row {top_row})", rows.len());
}

/// Parallax self-shadowing and horizon shadows together: the first light's visibility is the
/// product of the two, pixel by pixel, and each of them darkens pixels the other leaves lit (so
/// neither is silently dropped when both are on).
#[test]
fn parallax_shadows_and_horizon_shadows_combine() {
    let Some(r) = common::renderer("combined shadows") else { return };
    if !common::probe_supported(&r) {
        return;
    }
    let surface = Surface::new(relief_parallax::test_surfaces::bricks(32), AMPLITUDE, Edge::Wrap).unwrap();
    let horizons = relief_horizon::bake_sweep(&surface, &relief_horizon::HorizonOptions::new(relief_horizon::Directions::Eight));
    let light = Vec3::new(-0.8, 0.4, 0.3);
    let probe = |self_shadow: bool, horizon: bool| {
        let m = Material {
            height: Some(surface.clone()),
            technique: Technique::Occlusion,
            parallax: ParallaxParams { self_shadow, ..Default::default() },
            horizon_map: horizon.then(|| horizons.clone()),
            ..Material::default()
        };
        let lights = Lights { ambient: Vec3::splat(0.1), lights: vec![Light::Directional { towards: light, color: Vec3::ONE }] };
        let mut s = Scene::new(Camera { up: Vec3::Z, ..Camera::looking_at(Vec3::new(1.2, -1.2, 2.0), Vec3::ZERO) }, lights);
        s.add(r.upload_mesh(&DrawMesh::plane()).unwrap(), r.upload_material(&m).unwrap(), Mat4::IDENTITY);
        r.render_probe(&s, SIZE, SIZE).unwrap()
    };
    let (parallax, horizon, both) = (probe(true, false), probe(false, true), probe(true, true));
    let (mut n, mut only_parallax, mut only_horizon, mut off) = (0, 0, 0, 0);
    for ((a, b), c) in parallax.texels.iter().zip(&horizon.texels).zip(&both.texels) {
        if !(a.covered && b.covered && c.covered) {
            continue;
        }
        n += 1;
        only_parallax += usize::from(a.visibility < 0.5 && b.visibility > 0.99);
        only_horizon += usize::from(b.visibility < 0.5 && a.visibility > 0.99);
        off += usize::from((c.visibility - a.visibility * b.visibility).abs() > 2e-3);
    }
    eprintln!("combined shadows: {n} px; dark by parallax only {only_parallax}, by horizon only {only_horizon}; {off} off the product");
    assert!(n > 1000, "the plane covers {n} pixels");
    assert!(only_parallax > 0 && only_horizon > 0, "each shadow must darken pixels the other leaves lit ({only_parallax}, {only_horizon})");
    assert_eq!(off, 0, "the combined visibility is the product of the two");
}

/// Curved relief mapping on a bumpy sphere seen at its limb: where the ray through the drawn
/// sphere leaves the relief, the pixel is discarded and the background shows, inside the
/// polygon's outline; plain relief mapping covers the whole outline.
#[test]
fn curved_relief_lets_the_background_through_at_the_limb() {
    let Some(r) = common::renderer("curved relief") else { return };
    let surface = Surface::new(relief_parallax::test_surfaces::waves(64), 0.04, Edge::Wrap).unwrap();
    let render = |technique: Technique| {
        let m = Material {
            height: Some(surface.clone()),
            albedo: Vec3::splat(0.8),
            technique,
            parallax: ParallaxParams { min_steps: 16, max_steps: 64, refine_steps: 6, ..Default::default() },
            ..Material::default()
        };
        // The sphere's right limb, from the side.
        let mut s = Scene::new(Camera::looking_at(Vec3::new(0.0, 0.0, 3.2), Vec3::new(0.8, 0.0, 0.0)), lights());
        s.add(r.upload_mesh(&DrawMesh::uv_sphere(96, 48)).unwrap(), r.upload_material(&m).unwrap(), Mat4::IDENTITY);
        let bg = s.background;
        (r.render(&s, SIZE, SIZE).unwrap(), bg)
    };
    let (curved, bg) = render(Technique::CurvedRelief);
    let (flat, _) = render(Technique::Relief);
    let background = |img: &RgbaImage| {
        let px = |x: u32, y: u32| &img.as_bytes()[((y * SIZE + x) * 4) as usize..][..3];
        let want = [bg.x, bg.y, bg.z].map(relief_render::twin::srgb_encode);
        (0..SIZE * SIZE).filter(|k| px(k % SIZE, k / SIZE).iter().zip(&want).all(|(a, b)| a.abs_diff(*b) <= 1)).count()
    };
    let (b_curved, b_flat) = (background(&curved), background(&flat));
    if let Some(dir) = std::env::var_os("RELIEF_KEEP_IMAGES") {
        let _ = curved.write_png(&std::path::Path::new(&dir).join("curved-limb.png"));
        let _ = flat.write_png(&std::path::Path::new(&dir).join("relief-limb.png"));
    }
    eprintln!("curved relief at the limb: {b_curved} background pixels, plain relief {b_flat}");
    // Every pixel plain relief draws is inside the polygon outline; curved relief draws fewer.
    assert!(b_curved > b_flat + 20, "curved relief must discard at the limb ({b_curved} vs {b_flat})");
    // And only near the limb: the sphere's middle stays drawn.
    assert!(b_curved < b_flat + (SIZE * SIZE / 4) as usize, "{b_curved} vs {b_flat}");
}
