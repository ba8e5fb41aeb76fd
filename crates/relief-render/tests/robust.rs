//! The renderer under failure: requests beyond the device's limits and a lost device give typed
//! errors, never a panic or a hang (issue 9, "limits under load").

mod common;

use std::sync::mpsc;
use std::time::Duration;

use common::scenes;
use relief_horizon::{Directions, HorizonMap};
use relief_render::{DrawMesh, GPU_WAIT, Material, RenderError, Renderer, RendererOptions};

/// A renderer whose device is asked for small limits, modelling a small GPU; `None` (with a
/// SKIP line) without an adapter.
fn small_device(test: &str, limits: impl FnOnce(&mut wgpu::Limits)) -> Option<Renderer> {
    let probe = common::renderer(test)?;
    let mut l = probe.device().limits();
    drop(probe);
    limits(&mut l);
    Some(Renderer::new(&RendererOptions { limits: Some(l), ..Default::default() }).expect("a device with lower limits"))
}

#[test]
fn a_render_or_map_beyond_the_texture_limit_is_refused() {
    let Some(r) = small_device("texture limit", |l| l.max_texture_dimension_2d = 256) else { return };
    assert_eq!(r.max_render_size(), 256);
    let scene = scenes::bumpy_sphere(&r, &scenes::bumpy_material(16, 0.02));
    let err = r.render(&scene, 257, 16).expect_err("257 px is over the limit");
    assert!(matches!(err, RenderError::BadSize { width: 257, height: 16, max: 256 }), "{err}");
    let err = r.render_to_view(&scene, &dummy_view(&r), wgpu::TextureFormat::Rgba8UnormSrgb, 16, 300, |_| {});
    assert!(matches!(err, Err(RenderError::BadSize { .. })), "{err:?}");
    // A 512-wide map on a 256-texel device: refused before anything is allocated.
    let err = r.upload_material(&scenes::parallax_material(512, 0.02)).expect_err("map over the limit");
    assert!(matches!(err, RenderError::Invalid { .. }) && err.to_string().contains("256"), "{err}");
    // And the device still works afterwards.
    assert_eq!(r.render(&scene, 32, 32).unwrap().width(), 32);
}

fn dummy_view(r: &Renderer) -> wgpu::TextureView {
    r.device()
        .create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: 16, height: 16, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

#[test]
fn a_mesh_beyond_the_buffer_limit_is_an_error_not_a_panic() {
    let Some(r) = small_device("buffer limit", |l| l.max_buffer_size = 1 << 20) else { return };
    // 257 x 129 vertices of 48 bytes: 1.6 MB, over the 1 MiB buffers.
    let big = DrawMesh::uv_sphere(256, 128);
    let err = r.upload_mesh(&big).expect_err("mesh over the buffer limit");
    assert!(matches!(err, RenderError::Invalid { what: "mesh", .. }), "{err}");
    assert!(r.upload_mesh(&DrawMesh::uv_sphere(16, 8)).is_ok());
}

#[test]
fn a_texture_the_device_cannot_create_is_caught_by_the_error_scope() {
    // 16 horizon directions are 4 array layers; this device allows 2. Nothing checks that before
    // wgpu does, so the error comes from the validation scope around the upload.
    let Some(r) = small_device("array layers", |l| l.max_texture_array_layers = 2) else { return };
    let (w, h) = (8, 8);
    let horizon = HorizonMap::from_sin_alpha(w, h, Directions::Sixteen, vec![0.1; (w * h * 16) as usize]).unwrap();
    let m = Material { horizon_map: Some(horizon), ..scenes::bumpy_material(8, 0.02) };
    let err = r.upload_material(&m).expect_err("4 layers on a 2-layer device");
    assert!(matches!(err, RenderError::Gpu { during: "material upload", .. }), "{err}");
    // Four directions fit in one layer.
    let ok = HorizonMap::from_sin_alpha(w, h, Directions::Four, vec![0.1; (w * h * 4) as usize]).unwrap();
    assert!(r.upload_material(&Material { horizon_map: Some(ok), ..scenes::bumpy_material(8, 0.02) }).is_ok());
}

#[test]
fn a_lost_device_gives_an_error_promptly_not_a_hang() {
    let Some(r) = common::renderer("lost device") else { return };
    let mat = scenes::bumpy_material(16, 0.02);
    let scene = scenes::bumpy_sphere(&r, &mat);
    assert!(r.render(&scene, 32, 32).is_ok());
    assert_eq!(r.lost_reason(), None);
    r.device().destroy();
    // On a thread, so that a hang fails the test instead of stalling the suite.
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let render = r.render(&scene, 32, 32).map(|_| ());
        let again = r.render(&scene, 32, 32).map(|_| ());
        let upload = r.upload_material(&mat).map(|_| ());
        let _ = tx.send((render, again, upload, r.lost_reason()));
    });
    let (render, again, upload, reason) =
        rx.recv_timeout(GPU_WAIT + Duration::from_secs(30)).expect("the renderer hung on a destroyed device");
    for (what, res) in [("render", render), ("second render", again), ("upload", upload)] {
        let err = res.expect_err(what);
        assert!(matches!(err, RenderError::DeviceLost { .. }), "{what}: {err}");
        assert!(err.to_string().starts_with("the device was lost during "), "{what}: {err}");
    }
    let reason = reason.expect("the device-lost callback ran");
    assert!(reason.contains("destroyed"), "{reason}");
}
