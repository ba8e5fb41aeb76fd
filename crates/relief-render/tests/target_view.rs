//! Drawing into a caller's texture view (a window's swapchain): the same picture as the
//! offscreen path when the target is sRGB, in either channel order, and a frame time.

mod common;

use common::scenes;
use relief_render::{Renderer, RgbaImage};

/// Draws into a fresh `format` texture through `render_to_view`, copying it out in the `after`
/// hook, and returns RGBA bytes.
fn draw_into(r: &Renderer, scene: &relief_render::Scene, format: wgpu::TextureFormat, w: u32, h: u32) -> (Vec<u8>, relief_render::FrameTime) {
    let dev = r.device();
    let tex = dev.create_texture(&wgpu::TextureDescriptor {
        label: Some("swapchain stand-in"),
        size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let padded = (w * 4).div_ceil(256) * 256;
    let buf = dev.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: u64::from(padded * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let view = tex.create_view(&Default::default());
    let mut hooked = false;
    let time = r
        .render_to_view(scene, &view, format, w, h, |enc| {
            hooked = true;
            enc.copy_texture_to_buffer(
                tex.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &buf,
                    layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(h) },
                },
                wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            );
        })
        .expect("render_to_view");
    assert!(hooked, "the after hook ran");
    let slice = buf.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    dev.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let data = slice.get_mapped_range().unwrap();
    let bgra = matches!(format, wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb);
    let mut out = Vec::with_capacity((w * h * 4) as usize);
    for row in data.chunks_exact(padded as usize) {
        for p in row[..(w * 4) as usize].chunks_exact(4) {
            out.extend_from_slice(&if bgra { [p[2], p[1], p[0], p[3]] } else { [p[0], p[1], p[2], p[3]] });
        }
    }
    (out, time)
}

fn max_diff(a: &[u8], b: &[u8]) -> u8 {
    a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0)
}

#[test]
fn a_view_of_an_srgb_format_shows_the_offscreen_picture() {
    let Some(r) = common::renderer("render_to_view") else { return };
    let scene = scenes::bumpy_sphere(&r, &scenes::bumpy_material(32, 0.02));
    let (w, h) = (48, 40);
    let offscreen: RgbaImage = r.render(&scene, w, h).unwrap();
    for format in [wgpu::TextureFormat::Bgra8UnormSrgb, wgpu::TextureFormat::Rgba8UnormSrgb] {
        let (px, time) = draw_into(&r, &scene, format, w, h);
        let d = max_diff(&px, offscreen.as_bytes());
        assert!(d <= 1, "{format:?} differs from the offscreen picture by up to {d} codes");
        assert!(time.cpu_ms.is_finite() && time.cpu_ms >= 0.0 && time.wait_ms.is_finite() && time.wait_ms >= 0.0, "{time:?}");
        assert!(time.gpu_ms.is_none_or(|g| g.is_finite() && g >= 0.0), "{time:?}");
    }
    // A linear target stores linear values: the sphere's mid-tones come out much darker. This is
    // why a window draws through an sRGB view.
    let (linear, _) = draw_into(&r, &scene, wgpu::TextureFormat::Bgra8Unorm, w, h);
    let d = max_diff(&linear, offscreen.as_bytes());
    assert!(d > 40, "a linear target should differ clearly, differs by {d}");
}

#[test]
fn with_timestamps_the_frame_time_is_the_gpus_own() {
    let Some(probe) = common::renderer("render_to_view timestamps") else { return };
    drop(probe);
    let r = Renderer::new(&relief_render::RendererOptions { timestamps: true, ..Default::default() }).unwrap();
    let scene = scenes::bumpy_sphere(&r, &scenes::bumpy_material(32, 0.02));
    let (px, time) = draw_into(&r, &scene, wgpu::TextureFormat::Bgra8UnormSrgb, 40, 40);
    eprintln!("timestamps: {}, frame {time:?}", r.has_timestamps());
    assert_eq!(time.gpu_ms.is_some(), r.has_timestamps(), "{time:?}");
    assert!(time.gpu_ms.is_none_or(|g| g.is_finite() && g >= 0.0), "{time:?}");
    // Timing changes nothing in the picture.
    let plain = r.render(&scene, 40, 40).unwrap();
    assert!(max_diff(&px, plain.as_bytes()) <= 1);
}
