//! The renderer end to end: plumbing, sizes, meshes, lighting extremes, errors.

mod common;

use common::scenes;
use glam::{Mat4, Vec3};
use relief_normal::NormalMap;
use relief_render::{ColorMap, DrawMesh, Light, Lights, Material, RenderError, Renderer, RendererOptions, Scene};

fn covered(img: &relief_render::RgbaImage, background: [u8; 4]) -> usize {
    img.as_bytes().chunks_exact(4).filter(|p| *p != background).count()
}

#[test]
fn a_missing_adapter_is_a_clear_error() {
    let opts = RendererOptions { adapter_name: Some("no-such-adapter-7f3a".into()), ..Default::default() };
    let err = Renderer::new(&opts).expect_err("no adapter has that name");
    let msg = err.to_string();
    assert!(matches!(err, RenderError::NoAdapter { .. }), "{msg}");
    assert!(msg.contains("mesa-vulkan-drivers") && msg.contains("WGPU_BACKEND=gl"), "{msg}");
    assert!(msg.contains("no-such-adapter-7f3a"), "{msg}");
}

#[test]
fn renders_every_size_from_one_pixel_up_with_padded_rows() {
    let Some(r) = common::renderer("sizes") else { return };
    let scene = scenes::bumpy_sphere(&r, &Material::default());
    // 1x1: the one pixel looks at the sphere's centre.
    let one = r.render(&scene, 1, 1).unwrap();
    assert_eq!((one.width(), one.height(), one.as_bytes().len()), (1, 1, 4));
    assert!(one.pixel(0, 0)[0] > 30, "the centre of the lit sphere is not dark: {:?}", one.pixel(0, 0));
    // 67 x 33: 268 bytes per row, padded to 512 in the copy; an unpadding bug shears the image.
    let odd = r.render(&scene, 67, 33).unwrap();
    let bg = odd.pixel(0, 0);
    let row = |y: u32| (0..67).filter(|&x| odd.pixel(x, y) != bg).collect::<Vec<_>>();
    let mid = row(16);
    assert!(!mid.is_empty());
    let centre = (mid[0] + mid[mid.len() - 1]) as f32 / 2.0;
    assert!((centre - 33.0).abs() <= 1.0, "sphere centred at x = {centre}, expected 33");
    // Symmetric top and bottom rows: the sphere is centred vertically too.
    assert_eq!(row(5).len(), row(27).len());
    // Sizes the device cannot hold are errors, not panics.
    assert!(matches!(r.render(&scene, 0, 10), Err(RenderError::BadSize { .. })));
    let too_big = r.max_render_size() + 1;
    assert!(matches!(r.render(&scene, too_big, 1), Err(RenderError::BadSize { .. })));
}

#[test]
fn renders_4096_squared() {
    let Some(r) = common::renderer("4096") else { return };
    if r.max_render_size() < 4096 {
        eprintln!("SKIPPED 4096: the device's limit is {}", r.max_render_size());
        return;
    }
    let mat = Material::default();
    let scene = scenes::plane_scene(&r, &mat, Vec3::new(0.0, 0.0, 2.0), Lights::directional(Vec3::Z));
    let img = r.render(&scene, 4096, 4096).unwrap();
    assert_eq!(img.as_bytes().len(), 4096 * 4096 * 4);
    // The plane fills the middle; the corners see the background.
    let c = img.pixel(2048, 2048);
    assert!(c[0] > 100, "{c:?}");
    assert_ne!(img.pixel(0, 0), c);
    assert_eq!(img.pixel(2048, 100), img.pixel(2048, 3995), "symmetric about the middle row");
}

#[test]
fn every_built_in_mesh_renders_with_a_normal_map() {
    let Some(r) = common::renderer("meshes") else { return };
    let mat = r.upload_material(&scenes::bumpy_material(64, 0.02)).unwrap();
    for (name, mesh) in [
        ("sphere", DrawMesh::uv_sphere(32, 16)),
        ("plane", DrawMesh::plane()),
        ("cube", DrawMesh::cube()),
        ("torus", DrawMesh::torus(32, 16, false)),
    ] {
        let mut scene = Scene::new(
            relief_render::Camera::looking_at(Vec3::new(1.5, 2.0, 3.5), Vec3::ZERO),
            Lights::default(),
        );
        scene.add(r.upload_mesh(&mesh).unwrap(), mat.clone(), Mat4::IDENTITY);
        let img = r.render(&scene, 64, 64).unwrap();
        let bg = img.pixel(0, 0);
        assert!(covered(&img, bg) > 200, "{name} covers {} pixels", covered(&img, bg));
    }
}

/// Shaded pixel values of a plane under `lights`, seen from straight above.
fn plane_render(r: &Renderer, mat: &Material, lights: Lights) -> relief_render::RgbaImage {
    let scene = scenes::plane_scene(r, mat, Vec3::new(0.0, 0.0, 2.5), lights);
    r.render(&scene, 32, 32).unwrap()
}

#[test]
fn lights_at_and_below_the_horizon_leave_only_ambient() {
    let Some(r) = common::renderer("horizon light") else { return };
    let mat = scenes::bumpy_material(32, 0.05);
    let ambient_only = plane_render(&r, &mat, Lights { ambient: Vec3::splat(0.2), lights: vec![] });
    for towards in [Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 0.5, -0.3), Vec3::new(0.0, 0.0, -1.0)] {
        let lights = Lights { ambient: Vec3::splat(0.2), lights: vec![Light::Directional { towards, color: Vec3::ONE }] };
        let img = plane_render(&r, &mat, lights);
        assert_eq!(img, ambient_only, "light towards {towards} is at or below the horizon");
    }
    // And just above the horizon the light does arrive (the check above can fail).
    let lights = Lights { ambient: Vec3::splat(0.2), lights: vec![Light::Directional { towards: Vec3::new(1.0, 0.0, 0.3), color: Vec3::ONE }] };
    assert_ne!(plane_render(&r, &mat, lights), ambient_only);
}

#[test]
fn one_texel_maps_and_degenerate_values_render() {
    let Some(r) = common::renderer("1x1 maps") else { return };
    let tilted = Vec3::new(0.6, 0.0, 0.8);
    let mat = Material {
        albedo_map: Some(ColorMap::new(1, 1, vec![[200, 100, 50, 255]]).unwrap()),
        normal_map: Some(NormalMap::new(1, 1, vec![tilted]).unwrap()),
        ..Material::default()
    };
    let lights = Lights { ambient: Vec3::ZERO, lights: vec![Light::Directional { towards: tilted, color: Vec3::ONE }] };
    let img = plane_render(&r, &mat, lights.clone());
    let c = img.pixel(16, 16);
    // The light falls along the (single) mapped normal: full diffuse of the texel's colour.
    assert!(c[0] > c[1] && c[1] > c[2], "{c:?}");
    // A zero normal, a zero shininess and a huge one stay finite (a NaN would read back as 0).
    let weird = Material {
        normal_map: Some(NormalMap::new(1, 1, vec![Vec3::ZERO]).unwrap()),
        shininess: 0.0,
        ..Material::default()
    };
    let flat = plane_render(&r, &Material { shininess: 0.0, ..Material::default() }, lights.clone());
    assert_eq!(plane_render(&r, &weird, lights.clone()), flat, "a zero normal reads as +z");
    let shiny = Material { shininess: 1e30, ..Material::default() };
    let img = plane_render(&r, &shiny, lights);
    assert!(img.pixel(16, 16)[0] > 0);
}

#[test]
fn mirrored_uvs_do_not_flip_the_normal_map() {
    let Some(r) = common::renderer("mirrored") else { return };
    // Normals leaning towards +v: on both halves of the mirrored plane +v is world +y, so a light
    // from +y must brighten both halves equally. A bitangent that ignored the tangent's sign
    // would point the mirrored half's normals to -y and darken it.
    let lean = Vec3::new(0.0, 0.5, 0.8).normalize();
    let mat = Material { normal_map: Some(NormalMap::new(4, 4, vec![lean; 16]).unwrap()), specular: Vec3::ZERO, ..Material::default() };
    let mesh = r.upload_mesh(&DrawMesh::mirrored_plane()).unwrap();
    let mut scene = Scene::new(
        relief_render::Camera::looking_at(Vec3::new(0.0, 0.0, 2.5), Vec3::ZERO),
        Lights { ambient: Vec3::ZERO, lights: vec![Light::Directional { towards: Vec3::new(0.0, 1.0, 0.4), color: Vec3::ONE }] },
    );
    scene.add(mesh, r.upload_material(&mat).unwrap(), Mat4::IDENTITY);
    let img = r.render(&scene, 64, 64).unwrap();
    let mean = |x0: u32, x1: u32| {
        let mut s = 0u32;
        for y in 24..40 {
            for x in x0..x1 {
                s += u32::from(img.pixel(x, y)[0]);
            }
        }
        s as f32 / (16 * (x1 - x0)) as f32
    };
    let (left, right) = (mean(20, 30), mean(34, 44));
    assert!((left - right).abs() <= 1.0, "left {left} right {right}");
    // Flat normals under the same light are darker: the lean is really applied.
    let flat = Material { specular: Vec3::ZERO, ..Material::default() };
    let mut s2 = Scene::new(scene.camera, scene.lights.clone());
    s2.add(r.upload_mesh(&DrawMesh::mirrored_plane()).unwrap(), r.upload_material(&flat).unwrap(), Mat4::IDENTITY);
    let flat_img = r.render(&s2, 64, 64).unwrap();
    assert!(f32::from(flat_img.pixel(40, 32)[0]) + 10.0 < right, "flat {:?} vs leaning {right}", flat_img.pixel(40, 32));
}

#[test]
fn a_camera_in_the_plane_of_the_surface_sees_nothing_wrong() {
    let Some(r) = common::renderer("grazing camera") else { return };
    let mat = scenes::bumpy_material(32, 0.05);
    // Exactly edge-on: the plane has no area on screen.
    let scene = scenes::plane_scene(&r, &mat, Vec3::new(0.0, -3.0, 0.0), Lights::default());
    let img = r.render(&scene, 32, 32).unwrap();
    let bg = img.pixel(0, 0);
    assert!(covered(&img, bg) <= 32, "an edge-on plane covers at most a line");
    // Nearly edge-on (0.5 degrees): it renders, lit, with no black (NaN) pixels inside.
    let eye = Vec3::new(0.0, -3.0, 3.0 * 0.5f32.to_radians().tan());
    let scene = scenes::plane_scene(&r, &mat, eye, Lights::directional(Vec3::new(0.0, -1.0, 1.0)));
    let img = r.render(&scene, 64, 64).unwrap();
    for p in img.as_bytes().chunks_exact(4) {
        if p != bg {
            assert!(p[0] > 0, "a black pixel on the lit plane: {p:?}");
        }
    }
}

#[test]
fn a_device_too_small_for_the_pipeline_is_a_clear_error() {
    let Some(_) = common::renderer("small device") else { return };
    // Six sampled textures per stage are needed; ask for a device that allows two.
    let limits = relief_render::wgpu::Limits { max_sampled_textures_per_shader_stage: 2, ..relief_render::wgpu::Limits::downlevel_webgl2_defaults() };
    let err = Renderer::new(&RendererOptions { limits: Some(limits), ..Default::default() }).expect_err("too small");
    let msg = err.to_string();
    assert!(matches!(err, RenderError::Pipeline { .. } | RenderError::Device { .. }), "{msg}");
    eprintln!("small device: {msg}");
}

#[test]
fn materials_missing_their_maps_are_refused() {
    let Some(r) = common::renderer("material checks") else { return };
    let m = Material { technique: relief_render::Technique::Occlusion, ..Material::default() };
    assert!(matches!(r.upload_material(&m), Err(RenderError::Invalid { .. })));
    let m = Material { shininess: f32::NAN, ..Material::default() };
    assert!(matches!(r.upload_material(&m), Err(RenderError::Invalid { .. })));
}

#[cfg(feature = "io")]
#[test]
fn a_failed_write_names_the_file_and_keeps_the_cause() {
    use std::error::Error as _;
    let img = relief_render::RgbaImage::new(2, 2, vec![128; 16]).unwrap();
    let path = common::diff_dir().join(format!("no-such-folder-{}", std::process::id())).join("a.png");
    let err = img.write_png(&path).expect_err("the folder does not exist");
    let RenderError::Write { path: named, source } = &err else { panic!("{err}") };
    assert_eq!(named, &path);
    assert_eq!(source.kind(), std::io::ErrorKind::NotFound, "{source}");
    // The chain prints the cause once: the message names the file, the source says why.
    let cause = err.source().expect("a source").to_string();
    assert!(err.to_string().contains(&path.display().to_string()) && !err.to_string().contains(&cause), "{err} / {cause}");
}

#[test]
fn technique_none_ignores_the_normal_map() {
    let Some(r) = common::renderer("technique none") else { return };
    let bumpy = scenes::bumpy_material(32, 0.05);
    let lights = Lights::directional(Vec3::new(0.5, 0.3, 1.0));
    let none = Material { technique: relief_render::Technique::None, ..bumpy.clone() };
    let smooth = Material { normal_map: None, ..bumpy.clone() };
    assert_eq!(relief_render::FeatureSet::of(&none), relief_render::FeatureSet { technique: relief_render::Technique::None, ..relief_render::FeatureSet::of(&smooth) });
    let drawn = plane_render(&r, &none, lights.clone());
    assert_eq!(drawn, plane_render(&r, &smooth, lights.clone()), "`none` draws the mesh's normals");
    // And the normal map does show under `normal` (the check above can fail).
    assert_ne!(drawn, plane_render(&r, &bumpy, lights));
}

#[test]
fn toksvig_reads_the_normal_maps_mip_chain() {
    let Some(r) = common::renderer("toksvig") else { return };
    let base = scenes::bumpy_material(64, 0.05);
    let chain = base.normal_map.as_ref().unwrap().mip_chain();
    let with_mips = Material { normal_mips: chain[1..].to_vec(), shininess: 200.0, ..base.clone() };
    assert!(relief_render::FeatureSet::of(&with_mips).toksvig);
    assert!(!relief_render::FeatureSet::of(&Material { toksvig: false, ..with_mips.clone() }).toksvig);
    assert!(!relief_render::FeatureSet::of(&Material { normal_mips: Vec::new(), ..with_mips.clone() }).toksvig);
    // A level of the wrong size is refused.
    let wrong = Material { normal_mips: chain[2..].to_vec(), ..with_mips.clone() };
    assert!(matches!(r.upload_material(&wrong), Err(RenderError::Invalid { .. })));
    // Seen from afar the bumps are minified: the mip levels' shortened means widen and dim the
    // highlight, which the same mips without Toksvig do not.
    let far = |m: &Material| {
        let scene = scenes::plane_scene(&r, m, Vec3::new(0.0, 0.0, 40.0), Lights::directional(Vec3::new(0.0, 0.0, 1.0)));
        r.render(&scene, 32, 32).unwrap()
    };
    let on = far(&with_mips);
    let off = far(&Material { toksvig: false, ..with_mips });
    assert_ne!(on, off, "Toksvig changes nothing");
    let centre = |img: &relief_render::RgbaImage| img.pixel(16, 16)[0];
    assert!(centre(&on) < centre(&off), "the highlight's peak is dimmer with Toksvig: {} vs {}", centre(&on), centre(&off));
}
