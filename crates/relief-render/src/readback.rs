//! Offscreen renders read back to the CPU: the shaded picture and the CPU-twin probe.

use crate::gpu::Renderer;
use crate::image::{FrameImage, FrameTexel, ProbeImage, ProbeTexel, RgbaImage};
use crate::pipeline::Pass;
use crate::resources::{COLOR_FORMAT, PROBE_FORMAT, render_target};
use crate::scene::Scene;
use crate::RenderError;

impl Renderer {
    /// Renders the scene into a `width x height` picture.
    ///
    /// # Errors
    /// [`RenderError::BadSize`] outside `1..=max_render_size()`; [`RenderError::Pipeline`] when a
    /// variant cannot be built on this device; [`RenderError::Gpu`] for device failures;
    /// [`RenderError::DeviceLost`] when the device is lost.
    pub fn render(&self, scene: &Scene, width: u32, height: u32) -> Result<RgbaImage, RenderError> {
        self.check_size(width, height)?;
        let target = render_target(&self.device, COLOR_FORMAT, width, height);
        let view = target.create_view(&Default::default());
        let bytes = self.scoped("render", || {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            self.encode_scene(&mut encoder, scene, Pass::Color, COLOR_FORMAT, &[&view], width, height, None)?;
            self.read_back(encoder, &[&target], 4)
        })??;
        RgbaImage::new(width, height, bytes.into_iter().next().unwrap_or_default())
    }

    /// Renders what the shader sees and answers at every pixel: entry UV, tangent-space view
    /// vector, hit UV and the first light's visibility, in 32-bit floats. This is what the CPU
    /// twins are compared with.
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn render_probe(&self, scene: &Scene, width: u32, height: u32) -> Result<ProbeImage, RenderError> {
        let texels = self.render_float_planes(scene, Pass::Probe, "probe render", width, height, |p, q| ProbeTexel {
            covered: q[3] >= 0.0,
            hit_uv: glam::Vec2::new(p[0], p[1]),
            entry_uv: glam::Vec2::new(p[2], p[3]),
            view: glam::Vec3::new(q[0], q[1], q[2]),
            visibility: q[3],
        })?;
        Ok(ProbeImage { width, height, texels })
    }

    /// Renders the tangent frame at every pixel: the interpolated vertex normal, the tangent sign
    /// and the synced normal of the normal map's level 0 (`relief.wgsl`'s `fs_frame`), in 32-bit
    /// floats, for the twin test of the shader's frame.
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn render_frame(&self, scene: &Scene, width: u32, height: u32) -> Result<FrameImage, RenderError> {
        let texels = self.render_float_planes(scene, Pass::Frame, "frame render", width, height, |p, q| FrameTexel {
            covered: q[3] >= 0.0,
            normal: glam::Vec3::new(p[0], p[1], p[2]),
            sign: p[3],
            vertex_normal: glam::Vec3::new(q[0], q[1], q[2]),
        })?;
        Ok(FrameImage { width, height, texels })
    }

    /// Renders `pass` into two `PROBE_FORMAT` targets (four f32 each) and reads them back, one
    /// texel of each per pixel, turned into `T` by `texel`.
    fn render_float_planes<T>(
        &self,
        scene: &Scene,
        pass: Pass,
        label: &'static str,
        width: u32,
        height: u32,
        texel: impl Fn(&[f32], &[f32]) -> T,
    ) -> Result<Vec<T>, RenderError> {
        self.check_size(width, height)?;
        let a = render_target(&self.device, PROBE_FORMAT, width, height);
        let b = render_target(&self.device, PROBE_FORMAT, width, height);
        let (va, vb) = (a.create_view(&Default::default()), b.create_view(&Default::default()));
        let planes = self.scoped(label, || {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            self.encode_scene(&mut encoder, scene, pass, PROBE_FORMAT, &[&va, &vb], width, height, None)?;
            self.read_back(encoder, &[&a, &b], 16)
        })??;
        let fa: &[f32] = bytemuck::cast_slice(&planes[0]);
        let fb: &[f32] = bytemuck::cast_slice(&planes[1]);
        Ok(fa.chunks_exact(4).zip(fb.chunks_exact(4)).map(|(p, q)| texel(p, q)).collect())
    }

    /// Copies textures into one mappable buffer each, waits, and returns their rows unpadded.
    pub(crate) fn read_back(&self, mut encoder: wgpu::CommandEncoder, textures: &[&wgpu::Texture], texel: u32) -> Result<Vec<Vec<u8>>, RenderError> {
        let (width, height) = (textures[0].width(), textures[0].height());
        let unpadded = width * texel;
        let padded = unpadded.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffers: Vec<wgpu::Buffer> = textures
            .iter()
            .map(|t| {
                let b = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size: u64::from(padded) * u64::from(height),
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                });
                encoder.copy_texture_to_buffer(
                    t.as_image_copy(),
                    wgpu::TexelCopyBufferInfo {
                        buffer: &b,
                        layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(padded), rows_per_image: Some(height) },
                    },
                    wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                );
                b
            })
            .collect();
        self.queue.submit([encoder.finish()]);
        let mut out = Vec::new();
        for b in &buffers {
            let slice = b.slice(..);
            let (tx, rx) = std::sync::mpsc::channel();
            slice.map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
            self.wait("waiting for the frame")?;
            rx.recv()
                .map_err(|e| RenderError::Gpu { during: "read-back", message: e.to_string() })?
                .map_err(|e| RenderError::Gpu { during: "read-back", message: e.to_string() })?;
            let view = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Gpu { during: "read-back", message: e.to_string() })?;
            let mut bytes = Vec::with_capacity((unpadded * height) as usize);
            for row in view.chunks_exact(padded as usize) {
                bytes.extend_from_slice(&row[..unpadded as usize]);
            }
            drop(view);
            b.unmap();
            out.push(bytes);
        }
        Ok(out)
    }
}
