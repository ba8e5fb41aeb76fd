//! Golden images: scenes rendered and compared with `tests/golden/*.png` by FLIP.
//!
//! `cargo xtask bless` (RELIEF_BLESS=1) rewrites the references after a deliberate change. A
//! failing comparison writes the actual image and the FLIP difference image under
//! `target/golden-diff/` and names them. The thresholds hold across lavapipe and llvmpipe-GL;
//! real GPUs filter textures with fewer bits, which the percentile allows for.

mod common;

use common::{Check, scenes};

/// FLIP limits for lit renders: the mean catches a global change, the 99th percentile a local
/// one, while rasteriser and filtering differences between adapters stay under both.
const LIT: &[Check] = &[Check::Mean(0.01), Check::Percentile { percentile: 0.99, threshold: 0.15 }];

#[test]
fn golden_bumpy_sphere_normal_mapping() {
    let Some(r) = common::renderer("golden sphere") else { return };
    let scene = scenes::bumpy_sphere(&r, &scenes::bumpy_material(128, 0.02));
    let img = r.render(&scene, 128, 128).unwrap();
    common::assert_golden("bumpy-sphere-normal", &r.adapter_info().file_tag(), &img, LIT);
}

#[test]
fn golden_smooth_sphere_blinn_phong() {
    let Some(r) = common::renderer("golden smooth sphere") else { return };
    let scene = scenes::bumpy_sphere(&r, &relief_render::Material::default());
    let img = r.render(&scene, 96, 96).unwrap();
    common::assert_golden("smooth-sphere", &r.adapter_info().file_tag(), &img, LIT);
}

#[test]
fn golden_comparison_itself_catches_a_change() {
    // A comparison that cannot fail proves nothing: the same picture passes, a picture with a
    // bright patch fails both the mean and the percentile.
    let (w, h) = (64u32, 64u32);
    let base: Vec<u8> = (0..w * h).flat_map(|k| [(k % 64 * 4) as u8, (k / 64 * 4) as u8, 90, 255]).collect();
    let a = relief_render::RgbaImage::new(w, h, base.clone()).unwrap();
    let (same, _) = common::flip(&a, &a);
    assert!(common::evaluate(&same, &a, &a, LIT).is_ok());
    assert!(same.mean < 1e-6, "identical images: FLIP mean {}", same.mean);
    let mut changed = base;
    for y in 10..40 {
        for x in 10..40 {
            let k = ((y * w + x) * 4) as usize;
            changed[k..k + 3].copy_from_slice(&[255, 255, 255]);
        }
    }
    let b = relief_render::RgbaImage::new(w, h, changed).unwrap();
    let (stats, _) = common::flip(&a, &b);
    let err = common::evaluate(&stats, &a, &b, LIT).expect_err("a white patch must fail");
    assert!(err.contains("mean") && err.contains("p99"), "{err}");
}

use common::twin as twin_maps;
use glam::{Mat4, Vec3};
use relief_field::{Edge, Surface};
use relief_render::{Camera, Light, Lights, Material, DrawMesh, Scene, Technique};

fn plane_scene(r: &relief_render::Renderer, m: &Material, eye: Vec3, light: Vec3) -> Scene {
    let mut s = Scene::new(
        Camera { up: Vec3::Z, ..Camera::looking_at(eye, Vec3::new(0.0, 0.2, 0.0)) },
        Lights { ambient: Vec3::splat(0.1), lights: vec![Light::Directional { towards: light, color: Vec3::ONE }] },
    );
    s.add(r.upload_mesh(&DrawMesh::plane()).unwrap(), r.upload_material(m).unwrap(), Mat4::IDENTITY);
    s
}

#[test]
fn golden_grazing_plane_every_parallax_technique() {
    let Some(r) = common::renderer("golden parallax") else { return };
    let field = relief_parallax::test_surfaces::bricks(64);
    let surface = Surface::new(field, 0.04, Edge::Wrap).unwrap();
    let tracer = twin_maps::tracer(&surface);
    let normals = scenes::lecture_normals(&surface.field, 0.04);
    // 75° from the normal: grazing enough that the techniques differ visibly.
    let eye = Vec3::new(0.0, -2.4, 0.65);
    for tech in Technique::ALL.into_iter().filter(|t| t.is_parallax()) {
        let m = twin_maps::with_maps(
            Material {
                height: Some(surface.clone()),
                normal_map: Some(normals.clone()),
                albedo_map: Some(twin_maps::height_colors(&surface.field)),
                albedo: Vec3::ONE,
                technique: tech,
                parallax: relief_render::ParallaxParams { self_shadow: true, depth_offset: true, ..Default::default() },
                ..Material::default()
            },
            &tracer,
        );
        let img = r.render(&plane_scene(&r, &m, eye, Vec3::new(0.4, 0.6, 0.5)), 128, 96).unwrap();
        common::assert_golden(&format!("grazing-plane-{}", tech.name()), &r.adapter_info().file_tag(), &img, LIT);
    }
}

#[test]
fn golden_horizon_shadows_three_light_angles() {
    let Some(r) = common::renderer("golden horizon") else { return };
    let field = relief_parallax::test_surfaces::bricks(64);
    let surface = Surface::new(field, 0.05, Edge::Wrap).unwrap();
    let map = relief_horizon::bake_sweep(&surface, &relief_horizon::HorizonOptions::new(relief_horizon::Directions::Eight));
    let m = Material {
        normal_map: Some(scenes::lecture_normals(&surface.field, 0.05)),
        horizon_map: Some(map),
        horizon_softness: 0.04,
        ..Material::default()
    };
    for (name, elevation) in [("high", 60f32), ("low", 25.0), ("grazing", 8.0)] {
        let e = elevation.to_radians();
        let light = Vec3::new(e.cos() * 0.8, e.cos() * 0.6, e.sin());
        let img = r.render(&plane_scene(&r, &m, Vec3::new(0.0, -1.2, 2.2), light), 96, 96).unwrap();
        common::assert_golden(&format!("horizon-{name}"), &r.adapter_info().file_tag(), &img, LIT);
    }
}
