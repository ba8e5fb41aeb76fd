//! What every draw shares: the target formats, the bind group layout, the shader module,
//! placeholder textures for absent maps, and texture creation.

use crate::pipeline::SHADER_SOURCE;
use crate::uniforms::Uniforms;

/// The offscreen colour target.
pub(crate) const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
pub(crate) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
// The probe's f32s travel as their bits in a uint target: every adapter renders Rgba32Uint
// (GLES 3.0 included, where Rgba32Float is not renderable), and the bits come back exact.
pub(crate) const PROBE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
/// The clear value of an uncovered probe texel: the bits of -1.0f32 (as a uint clear colour).
pub(crate) const PROBE_UNCOVERED: f64 = 3_212_836_864.0;

/// The bind group layout, the shader module and placeholder textures for absent maps.
pub(crate) struct Resources {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline_layout: wgpu::PipelineLayout,
    pub module: wgpu::ShaderModule,
    pub dummy_filterable: wgpu::TextureView,
    pub dummy_float: wgpu::TextureView,
    pub dummy_array: wgpu::TextureView,
    /// One [`crate::mesh::VertexExtra::DEFAULT`], read per instance by meshes without colours or
    /// a second UV set (so that they carry no second buffer of their own).
    pub default_extra: wgpu::Buffer,
}

/// The first of the texture slots' sampler bindings (base colour, normal, metallic-roughness,
/// occlusion, emissive: 11 to 15).
pub(crate) const SLOT_SAMPLER_BINDING: u32 = 11;

fn texture_entry(binding: u32, filterable: bool, dim: wgpu::TextureViewDimension) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: dim,
            multisampled: false,
        },
        count: None,
    }
}

fn sampler_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    }
}

/// One level of texel bytes.
pub(crate) struct Level<'a> {
    pub width: u32,
    pub height: u32,
    pub bytes: &'a [u8],
}

/// A sampled texture of `layers` layers holding `levels` (level 0 first; each level's bytes hold
/// every layer, layer after layer).
pub(crate) fn create_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    format: wgpu::TextureFormat,
    layers: u32,
    levels: &[Level<'_>],
) -> wgpu::Texture {
    let texel = format.block_copy_size(None).unwrap_or(4);
    let tex = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: levels[0].width, height: levels[0].height, depth_or_array_layers: layers },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (k, l) in levels.iter().enumerate() {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: &tex, mip_level: k as u32, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            l.bytes,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(l.width * texel), rows_per_image: Some(l.height) },
            wgpu::Extent3d { width: l.width, height: l.height, depth_or_array_layers: layers },
        );
    }
    tex
}

/// A `width x height` render target of `format` that can be copied out.
pub(crate) fn render_target(device: &wgpu::Device, format: wgpu::TextureFormat, width: u32, height: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("target"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

impl Resources {
    pub(crate) fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Self {
        use wgpu::TextureViewDimension::{D2, D2Array};
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("relief"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<Uniforms>() as u64),
                    },
                    count: None,
                },
                texture_entry(1, true, D2),
                texture_entry(2, true, D2),
                texture_entry(3, false, D2),
                texture_entry(4, false, D2),
                texture_entry(5, false, D2),
                // Horizon maps are sampled with the filtering sampler (their formats all filter).
                texture_entry(6, true, D2Array),
                sampler_entry(7),
                sampler_entry(SLOT_SAMPLER_BINDING),
                sampler_entry(SLOT_SAMPLER_BINDING + 1),
                sampler_entry(SLOT_SAMPLER_BINDING + 2),
                sampler_entry(SLOT_SAMPLER_BINDING + 3),
                sampler_entry(SLOT_SAMPLER_BINDING + 4),
                // glTF's metallic-roughness, occlusion and emissive maps.
                texture_entry(8, true, D2),
                texture_entry(9, true, D2),
                texture_entry(10, true, D2),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("relief"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("relief.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER_SOURCE.into()),
        });
        let white = [255u8; 4];
        let zero = [0u8; 16];
        let view = |t: wgpu::Texture, dim| t.create_view(&wgpu::TextureViewDescriptor { dimension: Some(dim), ..Default::default() });
        fn one(bytes: &[u8]) -> [Level<'_>; 1] {
            [Level { width: 1, height: 1, bytes }]
        }
        use wgpu::util::DeviceExt;
        let default_extra = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("default vertex colour and second UV"),
            contents: bytemuck::bytes_of(&crate::mesh::VertexExtra::DEFAULT),
            usage: wgpu::BufferUsages::VERTEX,
        });
        Self {
            default_extra,
            dummy_filterable: view(create_texture(device, queue, "dummy", wgpu::TextureFormat::Rgba8Unorm, 1, &one(&white)), D2),
            dummy_float: view(create_texture(device, queue, "dummy", wgpu::TextureFormat::Rgba32Float, 1, &one(&zero)), D2),
            dummy_array: view(create_texture(device, queue, "dummy", wgpu::TextureFormat::Rgba8Unorm, 1, &one(&white)), D2Array),
            layout,
            pipeline_layout,
            module,
        }
    }
}
