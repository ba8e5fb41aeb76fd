//! Text over the picture: the status line at the foot and the key help, rasterised with the
//! built-in font into a window-sized RGBA texture and blended over the frame in a second pass.

use relief_render::font;

const SHADER: &str = r"
@group(0) @binding(0) var overlay: texture_2d<f32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle that covers the screen.
    let x = f32((i << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(i & 2u) * 2.0 - 1.0;
    return vec4<f32>(x, y, 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(overlay, vec2<i32>(p.xy), 0);
}
";

/// Text colour (linear RGB, opaque).
const INK: [u8; 4] = [235, 235, 235, 255];
/// Behind the text: black, about 60% opaque, so the text reads on any picture.
const BAND: [u8; 4] = [0, 0, 0, 150];

/// Font scale for a window `width` pixels wide: bigger text on big windows.
#[must_use]
pub fn scale_for(width: u32) -> u32 {
    if width >= 1200 { 2 } else { 1 }
}

/// Lays out the overlay of a `width x height` window: `status` in a band at the foot (if any),
/// `help` in a box at the top left (if any). RGBA8, row 0 at the top, alpha 0 where the picture
/// shows through.
#[must_use]
pub fn compose(width: u32, height: u32, status: Option<&str>, help: Option<&[&str]>) -> Vec<u8> {
    let mut px = vec![0u8; width as usize * height as usize * 4];
    let s = scale_for(width);
    let line = (font::GLYPH_H + 4) * s;
    let fill = |px: &mut [u8], x0: u32, y0: u32, x1: u32, y1: u32| {
        for y in y0.min(height)..y1.min(height) {
            for x in x0.min(width)..x1.min(width) {
                let i = (y as usize * width as usize + x as usize) * 4;
                px[i..i + 4].copy_from_slice(&BAND);
            }
        }
    };
    if let Some(text) = status {
        let y0 = height.saturating_sub(line);
        fill(&mut px, 0, y0, width, height);
        font::draw_text(&mut px, width, i64::from(3 * s), i64::from(y0 + 2 * s), text, s, INK);
    }
    if let Some(lines) = help {
        let w = lines.iter().map(|l| font::text_width(l, s)).max().unwrap_or(0) + 8 * s;
        fill(&mut px, 0, 0, w, line * lines.len() as u32 + 4 * s);
        for (k, l) in lines.iter().enumerate() {
            font::draw_text(&mut px, width, i64::from(4 * s), i64::from(4 * s + k as u32 * line), l, s, INK);
        }
    }
    px
}

/// The overlay's pipeline and texture.
pub(crate) struct Overlay {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    target: Option<(wgpu::Texture, wgpu::BindGroup)>,
    shown: Option<(u32, u32, Option<String>, bool)>,
    visible: bool,
}

impl Overlay {
    /// The pipeline for targets of `format`.
    pub(crate) fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("relief-view overlay"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("overlay"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("overlay"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("overlay"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState { module: &module, entry_point: Some("vs"), compilation_options: Default::default(), buffers: &[] },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self { pipeline, layout, target: None, shown: None, visible: false }
    }

    /// Makes the overlay show `status` and (if `help`) the key help on a `width x height`
    /// window; uploads only when something changed.
    pub(crate) fn update(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, width: u32, height: u32, status: Option<String>, help: bool) {
        self.visible = status.is_some() || help;
        let key = (width, height, status, help);
        if !self.visible || self.shown.as_ref() == Some(&key) {
            return;
        }
        let size = wgpu::Extent3d { width, height, depth_or_array_layers: 1 };
        if self.shown.as_ref().is_none_or(|s| (s.0, s.1) != (width, height)) {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("overlay"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("overlay"),
                layout: &self.layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) }],
            });
            self.target = Some((texture, bind));
        }
        let px = compose(width, height, key.2.as_deref(), key.3.then_some(crate::state::HELP));
        if let Some((texture, _)) = &self.target {
            queue.write_texture(
                texture.as_image_copy(),
                &px,
                wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(width * 4), rows_per_image: Some(height) },
                size,
            );
        }
        self.shown = Some(key);
    }

    /// Blends the overlay over `view` (nothing when it shows no text).
    pub(crate) fn encode(&self, encoder: &mut wgpu::CommandEncoder, view: &wgpu::TextureView) {
        let Some((_, bind)) = self.target.as_ref().filter(|_| self.visible) else { return };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("overlay"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bind, &[]);
        pass.draw(0..3, 0..1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn alpha(px: &[u8], w: u32, x: u32, y: u32) -> u8 {
        px[((y * w + x) * 4 + 3) as usize]
    }

    #[test]
    fn the_status_band_sits_at_the_foot_and_the_help_at_the_top_left() {
        let (w, h) = (200, 120);
        let px = compose(w, h, Some("POM 8-32"), None);
        assert_eq!(alpha(&px, w, 100, 0), 0, "the picture shows through above the band");
        assert_eq!(alpha(&px, w, 100, h - 1), BAND[3], "the band at the foot");
        let ink = px.chunks_exact(4).filter(|p| *p == INK).count();
        assert!(ink > 20, "text is drawn: {ink} pixels");
        let none = compose(w, h, None, None);
        assert!(none.iter().all(|&b| b == 0));
        let help = compose(w, h, None, Some(&["A", "B"]));
        assert_ne!(alpha(&help, w, 1, 1), 0, "help box top left");
        assert_eq!(alpha(&help, w, w - 1, h - 1), 0);
        // A tiny window: clipped, no panic.
        let tiny = compose(3, 2, Some("A LONG STATUS LINE"), Some(crate::state::HELP));
        assert_eq!(tiny.len(), 3 * 2 * 4);
    }
}
