//! GPU resources, uploads, pipelines, the draw and the read-back.

use std::sync::Arc;

use glam::{Mat4, Vec4};

use crate::gpu::Renderer;
use crate::image::{ProbeImage, ProbeTexel, RgbaImage};
use crate::material::Material;
use crate::mesh::{Mesh, Vertex};
use crate::pipeline::{FeatureSet, Pass, PipelineKey, SHADER_SOURCE};
use crate::scene::{Light, Lights, Scene};
use crate::RenderError;
use relief_field::Edge;

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
// The probe's f32s travel as their bits in a uint target: every adapter renders Rgba32Uint
// (GLES 3.0 included, where Rgba32Float is not renderable), and the bits come back exact.
const PROBE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
/// The clear value of an uncovered probe texel: the bits of -1.0f32 (as a uint clear colour).
const PROBE_UNCOVERED: f64 = 3_212_836_864.0;

/// The longest the renderer waits for the GPU to finish a frame or a read-back before it gives
/// up with [`RenderError::Gpu`]: far beyond any frame on a software rasteriser, short enough that
/// a device that stopped answering is an error, not a hang.
pub const GPU_WAIT: std::time::Duration = std::time::Duration::from_secs(60);

/// What one frame of [`Renderer::render_to_view`] cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTime {
    /// CPU time to record the frame (uniforms, bind groups, pipeline look-up, commands), ms;
    /// the first frame of a feature set also pays for compiling its pipeline.
    pub cpu_ms: f64,
    /// Wall time from submit until the GPU finished, ms: the GPU's cost plus scheduling.
    pub wait_ms: f64,
    /// The scene pass alone as the GPU's timestamps measured it, ms, where the adapter has
    /// timestamp queries and [`crate::RendererOptions::timestamps`] asked for them.
    pub gpu_ms: Option<f64>,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuLight {
    pos_dir: [f32; 4],
    color: [f32; 4],
}

/// Mirrors `Uniforms` in relief.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    view_proj: [f32; 16],
    model: [f32; 16],
    normal_matrix: [f32; 16],
    camera_pos: [f32; 4],
    ambient: [f32; 4],
    albedo: [f32; 4],
    specular: [f32; 4],
    relief: [f32; 4],
    steps: [u32; 4],
    shadow: [u32; 4],
    info: [u32; 4],
    pyramid_rows: [[u32; 4]; 4],
    lights: [GpuLight; 8],
}

/// The bind group layout, the shader module and placeholder textures for absent maps.
pub(crate) struct Resources {
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    dummy_filterable: wgpu::TextureView,
    dummy_float: wgpu::TextureView,
    dummy_array: wgpu::TextureView,
}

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

/// One level of texel bytes.
struct Level<'a> {
    width: u32,
    height: u32,
    bytes: &'a [u8],
}

fn create_texture(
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
                texture_entry(6, false, D2Array),
                wgpu::BindGroupLayoutEntry {
                    binding: 7,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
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
        Self {
            dummy_filterable: view(create_texture(device, queue, "dummy", wgpu::TextureFormat::Rgba8Unorm, 1, &one(&white)), D2),
            dummy_float: view(create_texture(device, queue, "dummy", wgpu::TextureFormat::Rgba32Float, 1, &one(&zero)), D2),
            dummy_array: view(create_texture(device, queue, "dummy", wgpu::TextureFormat::Rgba32Float, 1, &one(&zero)), D2Array),
            layout,
            pipeline_layout,
            module,
        }
    }
}

/// A mesh on the GPU, ready to be added to a [`Scene`]. Cheap to clone.
#[derive(Debug, Clone)]
pub struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

/// A material on the GPU: its textures, sampler and parameters. Cheap to clone.
#[derive(Debug, Clone)]
pub struct GpuMaterial {
    inner: Arc<MaterialInner>,
}

#[derive(Debug)]
struct MaterialInner {
    features: FeatureSet,
    params: Material,
    albedo: Option<wgpu::TextureView>,
    normal: Option<wgpu::TextureView>,
    height: Option<wgpu::TextureView>,
    cone: Option<wgpu::TextureView>,
    pyramid: Option<(wgpu::TextureView, u32)>,
    horizon: Option<(wgpu::TextureView, u32)>,
    sampler: wgpu::Sampler,
}

impl GpuMaterial {
    /// The pipeline features this material uses.
    #[must_use]
    pub fn features(&self) -> FeatureSet {
        self.inner.features
    }
}

/// IEEE half-precision bits of `x` (round to nearest even), for Rgba16Float uploads.
fn f16_bits(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let mant = b & 0x7f_ffff;
    if exp == 0xff {
        return sign | 0x7c00 | if mant != 0 { 0x200 } else { 0 };
    }
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    if e <= 0 {
        if e < -10 {
            return sign;
        }
        let m = mant | 0x80_0000;
        let shift = (14 - e) as u32;
        let half = 1u32 << (shift - 1);
        let r = m >> shift;
        let rem = m & ((1 << shift) - 1);
        let r = if rem > half || (rem == half && r & 1 == 1) { r + 1 } else { r };
        return sign | r as u16;
    }
    let r = (e as u32) << 10 | (mant >> 13);
    let rem = mant & 0x1fff;
    let r = if rem > 0x1000 || (rem == 0x1000 && r & 1 == 1) { r + 1 } else { r };
    sign | r as u16
}

fn address_mode(edge: Edge) -> wgpu::AddressMode {
    match edge {
        Edge::Clamp => wgpu::AddressMode::ClampToEdge,
        Edge::Wrap => wgpu::AddressMode::Repeat,
        Edge::Mirror => wgpu::AddressMode::MirrorRepeat,
    }
}

fn edge_index(edge: Edge) -> u32 {
    match edge {
        Edge::Clamp => 0,
        Edge::Wrap => 1,
        Edge::Mirror => 2,
    }
}

fn check_map(r: &Renderer, what: &'static str, w: u32, h: u32) -> Result<(), RenderError> {
    if w > r.max_size || h > r.max_size {
        return Err(RenderError::invalid(what, format!("{w}x{h} exceeds the device's {} texel limit", r.max_size)));
    }
    Ok(())
}

impl Renderer {
    /// Uploads a mesh.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a mesh larger than the device's largest buffer;
    /// [`RenderError::Gpu`] when the device runs out of memory; [`RenderError::DeviceLost`] when it
    /// is lost.
    pub fn upload_mesh(&self, mesh: &Mesh) -> Result<GpuMesh, RenderError> {
        use wgpu::util::DeviceExt;
        // wgpu panics when it cannot map a buffer it refused to create, so a mesh larger than the
        // device's buffers is refused here, as an error.
        let max = self.device.limits().max_buffer_size;
        let vertex_bytes = std::mem::size_of_val(mesh.vertices()) as u64;
        let index_bytes = std::mem::size_of_val(mesh.indices()) as u64;
        if vertex_bytes.max(index_bytes) > max {
            return Err(RenderError::invalid(
                "mesh",
                format!("{vertex_bytes} vertex bytes and {index_bytes} index bytes exceed the device's {max}-byte buffers"),
            ));
        }
        self.scoped("mesh upload", || GpuMesh {
            vertices: self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("vertices"),
                contents: bytemuck::cast_slice(mesh.vertices()),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("indices"),
                contents: bytemuck::cast_slice(mesh.indices()),
                usage: wgpu::BufferUsages::INDEX,
            }),
            count: mesh.indices().len() as u32,
        })
    }

    /// Checks a material and uploads its maps.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] from [`Material::validate`] or for a map larger than the device
    /// allows; [`RenderError::Gpu`] when the device runs out of memory; [`RenderError::DeviceLost`]
    /// when it is lost.
    pub fn upload_material(&self, m: &Material) -> Result<GpuMaterial, RenderError> {
        m.validate()?;
        let dev = &self.device;
        let q = &self.queue;
        let d2 = |t: wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        if let Some(a) = &m.albedo_map {
            check_map(self, "albedo map", a.size().0, a.size().1)?;
        }
        if let Some(n) = &m.normal_map {
            check_map(self, "normal map", n.size().0, n.size().1)?;
        }
        if let Some(s) = &m.height {
            check_map(self, "height field", s.field.width(), s.field.height())?;
        }
        if let Some(p) = &m.min_max_pyramid {
            check_map(self, "min-max pyramid (all levels stacked)", p.levels()[0].0, p.levels().iter().map(|l| l.1).sum())?;
        }
        let inner = self.scoped("material upload", || {
            let albedo = m.albedo_map.as_ref().map(|a| {
                let (w, h) = a.size();
                let bytes: &[u8] = bytemuck::cast_slice(a.texels());
                d2(create_texture(dev, q, "albedo", wgpu::TextureFormat::Rgba8UnormSrgb, 1, &[Level { width: w, height: h, bytes }]))
            });
            let normal = m.normal_map.as_ref().map(|n| {
                let (w, h) = n.size();
                let data: Vec<Vec<u16>> = n
                    .levels()
                    .iter()
                    .map(|l| l.iter().flat_map(|v| [f16_bits(v.x), f16_bits(v.y), f16_bits(v.z), f16_bits(1.0)]).collect())
                    .collect();
                let levels: Vec<Level<'_>> = data
                    .iter()
                    .enumerate()
                    .map(|(k, d)| Level { width: (w >> k).max(1), height: (h >> k).max(1), bytes: bytemuck::cast_slice(d) })
                    .collect();
                d2(create_texture(dev, q, "normal", wgpu::TextureFormat::Rgba16Float, 1, &levels))
            });
            let height = m.height.as_ref().map(|s| {
                let f = &s.field;
                let data: Vec<[f32; 4]> = f.as_slice().iter().map(|&h| [h, 0.0, 0.0, 0.0]).collect();
                let level = Level { width: f.width(), height: f.height(), bytes: bytemuck::cast_slice(&data) };
                d2(create_texture(dev, q, "height", wgpu::TextureFormat::Rgba32Float, 1, &[level]))
            });
            // One cone binding: the exact map (ratio, top) or the relaxed one (ratio), whichever
            // the technique reads.
            let cone_data: Option<(u32, u32, Vec<[f32; 4]>)> = match m.technique {
                crate::Technique::Cone => m.cone_map.as_ref().map(|c| {
                    (c.size().0, c.size().1, c.data().iter().map(|&[r, t]| [r.min(1e6), t, 0.0, 0.0]).collect())
                }),
                crate::Technique::RelaxedCone => m.relaxed_cone_map.as_ref().map(|c| {
                    (c.size().0, c.size().1, c.ratios().iter().map(|&r| [r.min(1e6), 0.0, 0.0, 0.0]).collect())
                }),
                _ => None,
            };
            let cone = cone_data.map(|(w, h, data)| {
                d2(create_texture(dev, q, "cone", wgpu::TextureFormat::Rgba32Float, 1, &[Level { width: w, height: h, bytes: bytemuck::cast_slice(&data) }]))
            });
            // The pyramid's levels halve by ceil(n / 2), which mip levels do not: stack them in
            // one atlas instead, level k starting at row `pyramid_rows[k]`.
            let pyramid = m.min_max_pyramid.as_ref().map(|p| {
                let w0 = p.levels()[0].0;
                let rows: u32 = p.levels().iter().map(|l| l.1).sum();
                let mut data = vec![[0f32; 4]; (w0 * rows) as usize];
                let mut row = 0;
                for (w, h, t) in p.levels() {
                    for y in 0..*h {
                        for x in 0..*w {
                            let v = t[(y * w + x) as usize];
                            data[((row + y) * w0 + x) as usize] = [v.x, v.y, 0.0, 0.0];
                        }
                    }
                    row += h;
                }
                let level = Level { width: w0, height: rows, bytes: bytemuck::cast_slice(&data) };
                (d2(create_texture(dev, q, "pyramid", wgpu::TextureFormat::Rgba32Float, 1, &[level])), p.levels().len() as u32)
            });
            let horizon = m.horizon_maps.as_ref().map(|hm| {
                let (w, h) = hm.size();
                let dirs = hm.azimuths() as usize;
                let layers = dirs.div_ceil(4);
                // Layer t, channel c holds direction 4 t + c (relief-horizon's packing).
                let mut data = vec![0f32; layers * w as usize * h as usize * 4];
                for (texel, vals) in hm.data().chunks_exact(dirs).enumerate() {
                    for (k, v) in vals.iter().enumerate() {
                        data[((k / 4) * (w as usize * h as usize) + texel) * 4 + k % 4] = *v;
                    }
                }
                let tex = create_texture(dev, q, "horizon", wgpu::TextureFormat::Rgba32Float, layers as u32, &[Level { width: w, height: h, bytes: bytemuck::cast_slice(&data) }]);
                (tex.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2Array), ..Default::default() }), hm.azimuths())
            });
            let mode = address_mode(m.effective_edge());
            let has_mips = m.normal_map.as_ref().is_some_and(|n| n.levels().len() > 1);
            let sampler = dev.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("maps"),
                address_mode_u: mode,
                address_mode_v: mode,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter: if has_mips { wgpu::MipmapFilterMode::Linear } else { wgpu::MipmapFilterMode::Nearest },
                ..Default::default()
            });
            MaterialInner { features: FeatureSet::of(m), params: m.clone(), albedo, normal, height, cone, pyramid, horizon, sampler }
        })?;
        Ok(GpuMaterial { inner: Arc::new(inner) })
    }

    fn pipeline(&self, key: PipelineKey, color_format: wgpu::TextureFormat) -> Result<wgpu::RenderPipeline, RenderError> {
        let format = if key.pass == Pass::Probe { PROBE_FORMAT } else { color_format };
        let mut cache = self.pipelines.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(p) = cache.get(&(key, format)) {
            return Ok(p.clone());
        }
        let constants = key.features.constants();
        let (entry, targets): (&str, Vec<Option<wgpu::ColorTargetState>>) = match key.pass {
            Pass::Color => (key.features.fragment_entry(), vec![Some(format.into())]),
            Pass::Probe => ("fs_probe", vec![Some(PROBE_FORMAT.into()), Some(PROBE_FORMAT.into())]),
        };
        let name = match key.pass {
            Pass::Color => key.features.name(),
            Pass::Probe => format!("{}+probe", key.features.name()),
        };
        let vertex_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2],
        };
        let opts = wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
        let pipeline = self
            .scoped("pipeline creation", || {
                self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(&name),
                    layout: Some(&self.res.pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &self.res.module,
                        entry_point: Some("vs_main"),
                        compilation_options: opts.clone(),
                        buffers: &[Some(vertex_layout)],
                    },
                    primitive: wgpu::PrimitiveState { cull_mode: Some(wgpu::Face::Back), ..Default::default() },
                    depth_stencil: Some(wgpu::DepthStencilState {
                        format: DEPTH_FORMAT,
                        depth_write_enabled: Some(true),
                        depth_compare: Some(wgpu::CompareFunction::Less),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &self.res.module,
                        entry_point: Some(entry),
                        compilation_options: opts.clone(),
                        targets: &targets,
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            })
            .map_err(|e| RenderError::Pipeline {
                variant: name.clone(),
                adapter: self.info.name.clone(),
                message: match e {
                    RenderError::Gpu { message, .. } => message,
                    other => other.to_string(),
                },
            })?;
        cache.insert((key, format), pipeline.clone());
        Ok(pipeline)
    }

    fn uniforms(&self, scene: &Scene, transform: Mat4, m: &MaterialInner, width: u32, height: u32) -> Uniforms {
        let finite_or = |m: Mat4, d: Mat4| if m.is_finite() { m } else { d };
        let model = finite_or(transform, Mat4::IDENTITY);
        let normal_matrix = finite_or(model.inverse().transpose(), Mat4::IDENTITY);
        let handedness = if model.determinant() < 0.0 { -1.0 } else { 1.0 };
        let p = &m.params;
        let Lights { ambient, lights } = &scene.lights;
        let mut gl = [GpuLight { pos_dir: [0.0; 4], color: [0.0; 4] }; 8];
        let mut count = 0;
        for l in lights.iter().take(8) {
            let (pd, c) = match *l {
                Light::Directional { towards, color } => (towards.extend(0.0), color),
                Light::Point { position, color } => (position.extend(1.0), color),
            };
            if pd.is_finite() && c.is_finite() {
                gl[count] = GpuLight { pos_dir: pd.to_array(), color: c.extend(0.0).to_array() };
                count += 1;
            }
        }
        let amplitude = p.height.as_ref().map_or(0.0, relief_field::Surface::amplitude);
        let eye = if scene.camera.eye.is_finite() { scene.camera.eye } else { glam::Vec3::ZERO };
        let clean = |v: glam::Vec3| if v.is_finite() { v } else { glam::Vec3::ZERO };
        Uniforms {
            view_proj: finite_or(scene.camera.view_projection(width, height), Mat4::IDENTITY).to_cols_array(),
            model: model.to_cols_array(),
            normal_matrix: normal_matrix.to_cols_array(),
            camera_pos: eye.extend(1.0).to_array(),
            ambient: clean(*ambient).extend(0.0).to_array(),
            albedo: p.albedo.extend(1.0).to_array(),
            specular: p.specular.extend(p.shininess).to_array(),
            relief: Vec4::new(amplitude, p.horizon_softness, handedness, p.parallax.shadow_hardness).to_array(),
            steps: [p.parallax.min_steps, p.parallax.max_steps, p.parallax.refine_steps, p.parallax.budget],
            shadow: [p.parallax.shadow_min_steps, p.parallax.shadow_max_steps, 0, 0],
            info: [
                count as u32,
                edge_index(p.effective_edge()),
                m.pyramid.as_ref().map_or(0, |p| p.1),
                m.horizon.as_ref().map_or(0, |h| h.1),
            ],
            pyramid_rows: {
                let mut rows = [[0u32; 4]; 4];
                if let Some(pyr) = &p.min_max_pyramid {
                    let mut row = 0;
                    for (k, l) in pyr.levels().iter().enumerate().take(16) {
                        rows[k / 4][k % 4] = row;
                        row += l.1;
                    }
                }
                rows
            },
            lights: gl,
        }
    }

    fn encode_scene(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        pass_kind: Pass,
        color_format: wgpu::TextureFormat,
        color_views: &[&wgpu::TextureView],
        width: u32,
        height: u32,
        timestamps: Option<&wgpu::QuerySet>,
    ) -> Result<(), RenderError> {
        use wgpu::util::DeviceExt;
        let mut draws = Vec::new();
        for obj in &scene.objects {
            let m = &obj.material.inner;
            let pipeline = self.pipeline(PipelineKey { features: m.features, pass: pass_kind }, color_format)?;
            let u = self.uniforms(scene, obj.transform, m, width, height);
            let buffer = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("uniforms"),
                contents: bytemuck::bytes_of(&u),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let r = &self.res;
            let pick = |v: &Option<wgpu::TextureView>, d: &wgpu::TextureView| v.as_ref().unwrap_or(d).clone();
            let views = [
                pick(&m.albedo, &r.dummy_filterable),
                pick(&m.normal, &r.dummy_filterable),
                pick(&m.height, &r.dummy_float),
                pick(&m.cone, &r.dummy_float),
                m.pyramid.as_ref().map_or_else(|| r.dummy_float.clone(), |p| p.0.clone()),
                m.horizon.as_ref().map_or_else(|| r.dummy_array.clone(), |h| h.0.clone()),
            ];
            let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }];
            for (k, v) in views.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry { binding: k as u32 + 1, resource: wgpu::BindingResource::TextureView(v) });
            }
            entries.push(wgpu::BindGroupEntry { binding: 7, resource: wgpu::BindingResource::Sampler(&m.sampler) });
            let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("draw"), layout: &r.layout, entries: &entries });
            draws.push((pipeline, bind, obj.mesh.clone()));
        }
        let bg = scene.background;
        let clear = match pass_kind {
            Pass::Color => wgpu::Color { r: f64::from(bg.x), g: f64::from(bg.y), b: f64::from(bg.z), a: 1.0 },
            Pass::Probe => wgpu::Color { r: 0.0, g: 0.0, b: 0.0, a: PROBE_UNCOVERED },
        };
        let attachments: Vec<Option<wgpu::RenderPassColorAttachment<'_>>> = color_views
            .iter()
            .map(|v| {
                Some(wgpu::RenderPassColorAttachment {
                    view: v,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
                })
            })
            .collect();
        let depth = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("depth"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let depth_view = depth.create_view(&Default::default());
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &attachments,
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps.map(|q| wgpu::RenderPassTimestampWrites {
                query_set: q,
                beginning_of_pass_write_index: Some(0),
                end_of_pass_write_index: Some(1),
            }),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        for (pipeline, bind, mesh) in &draws {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.count, 0, 0..1);
        }
        Ok(())
    }

    fn target(&self, format: wgpu::TextureFormat, width: u32, height: u32) -> wgpu::Texture {
        self.device.create_texture(&wgpu::TextureDescriptor {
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

    /// Copies textures into one mappable buffer each, waits, and returns their rows unpadded.
    fn read_back(&self, mut encoder: wgpu::CommandEncoder, textures: &[&wgpu::Texture], texel: u32) -> Result<Vec<Vec<u8>>, RenderError> {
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

    /// Waits for the submitted work, at most [`GPU_WAIT`]: a device that stops answering (lost,
    /// hung) gives an error instead of a hang.
    fn wait(&self, during: &'static str) -> Result<(), RenderError> {
        self.check_alive(during)?;
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(GPU_WAIT) })
            .map_err(|e| RenderError::Gpu { during, message: e.to_string() })?;
        self.check_alive(during)
    }

    /// Draws the scene into `target`, a `width x height` view of `format` that the caller owns,
    /// typically a window's swapchain image, then runs `after` on the same command encoder (an
    /// overlay pass, say), submits, and waits for the GPU, so that the returned [`FrameTime`]
    /// is the frame's whole cost.
    ///
    /// The picture equals [`Renderer::render`]'s when `format` is an sRGB format
    /// (`Bgra8UnormSrgb`, `Rgba8UnormSrgb`): the shader writes linear colour and the target
    /// encodes it, as the offscreen target does. A swapchain without an sRGB format can still be
    /// drawn through an sRGB *view* of it (the surface configuration's `view_formats`).
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn render_to_view(
        &self,
        scene: &Scene,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
        after: impl FnOnce(&mut wgpu::CommandEncoder),
    ) -> Result<FrameTime, RenderError> {
        self.check_size(width, height)?;
        let start = std::time::Instant::now();
        let stamps = self.timestamps.then(|| {
            let qs = self.device.create_query_set(&wgpu::QuerySetDescriptor { label: None, ty: wgpu::QueryType::Timestamp, count: 2 });
            let usage = [wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ];
            let [resolve, read] = usage.map(|usage| {
                self.device.create_buffer(&wgpu::BufferDescriptor { label: Some("frame timestamps"), size: 16, usage, mapped_at_creation: false })
            });
            (qs, resolve, read)
        });
        let submitted = self.scoped("render", || -> Result<std::time::Instant, RenderError> {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            self.encode_scene(&mut encoder, scene, Pass::Color, format, &[target], width, height, stamps.as_ref().map(|s| &s.0))?;
            if let Some((qs, resolve, read)) = &stamps {
                encoder.resolve_query_set(qs, 0..2, resolve, 0);
                encoder.copy_buffer_to_buffer(resolve, 0, read, 0, 16);
            }
            after(&mut encoder);
            let submitted = std::time::Instant::now();
            self.queue.submit([encoder.finish()]);
            Ok(submitted)
        })??;
        let mut gpu_ms = None;
        if let Some((_, _, read)) = &stamps {
            let slice = read.slice(..);
            slice.map_async(wgpu::MapMode::Read, |_| {});
            self.wait("frame timing")?;
            if let Ok(v) = slice.get_mapped_range() {
                let t: &[u64] = bytemuck::cast_slice(&v);
                gpu_ms = Some(t[1].saturating_sub(t[0]) as f64 * f64::from(self.timestamp_period) * 1e-6);
            }
        } else {
            self.wait("waiting for the frame")?;
        }
        let done = std::time::Instant::now();
        Ok(FrameTime {
            cpu_ms: (submitted - start).as_secs_f64() * 1e3,
            wait_ms: (done - submitted).as_secs_f64() * 1e3,
            gpu_ms,
        })
    }

    /// Renders the scene into a `width x height` picture.
    ///
    /// # Errors
    /// [`RenderError::BadSize`] outside `1..=max_render_size()`; [`RenderError::Pipeline`] when a
    /// variant cannot be built on this device; [`RenderError::Gpu`] for device failures;
    /// [`RenderError::DeviceLost`] when the device is lost.
    pub fn render(&self, scene: &Scene, width: u32, height: u32) -> Result<RgbaImage, RenderError> {
        self.check_size(width, height)?;
        let target = self.target(COLOR_FORMAT, width, height);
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
        self.check_size(width, height)?;
        let a = self.target(PROBE_FORMAT, width, height);
        let b = self.target(PROBE_FORMAT, width, height);
        let (va, vb) = (a.create_view(&Default::default()), b.create_view(&Default::default()));
        let planes = self.scoped("probe render", || {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            self.encode_scene(&mut encoder, scene, Pass::Probe, PROBE_FORMAT, &[&va, &vb], width, height, None)?;
            self.read_back(encoder, &[&a, &b], 16)
        })??;
        let fa: &[f32] = bytemuck::cast_slice(&planes[0]);
        let fb: &[f32] = bytemuck::cast_slice(&planes[1]);
        let texels = fa
            .chunks_exact(4)
            .zip(fb.chunks_exact(4))
            .map(|(p, q)| ProbeTexel {
                covered: q[3] >= 0.0,
                hit_uv: glam::Vec2::new(p[0], p[1]),
                entry_uv: glam::Vec2::new(p[2], p[3]),
                view: glam::Vec3::new(q[0], q[1], q[2]),
                visibility: q[3],
            })
            .collect();
        Ok(ProbeImage { width, height, texels })
    }

    /// Renders `frames` frames of the scene at `width x height` and returns the median frame time
    /// in milliseconds, measured by GPU timestamps when [`Renderer::has_timestamps`], else by the
    /// wall clock around submit and wait.
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn time_frames(&self, scene: &Scene, width: u32, height: u32, frames: u32) -> Result<f64, RenderError> {
        self.check_alive("timing")?;
        self.check_size(width, height)?;
        let target = self.target(COLOR_FORMAT, width, height);
        let view = target.create_view(&Default::default());
        let mut times = Vec::new();
        for _ in 0..frames.max(1) {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            if self.timestamps {
                let qs = self.device.create_query_set(&wgpu::QuerySetDescriptor { label: None, ty: wgpu::QueryType::Timestamp, count: 2 });
                let resolve = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: None,
                    size: 16,
                    usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                });
                let read = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: None,
                    size: 16,
                    usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    mapped_at_creation: false,
                });
                self.encode_scene(&mut encoder, scene, Pass::Color, COLOR_FORMAT, &[&view], width, height, Some(&qs))?;
                encoder.resolve_query_set(&qs, 0..2, &resolve, 0);
                encoder.copy_buffer_to_buffer(&resolve, 0, &read, 0, 16);
                self.queue.submit([encoder.finish()]);
                let slice = read.slice(..);
                slice.map_async(wgpu::MapMode::Read, |_| {});
                self.wait("timing")?;
                let v = slice.get_mapped_range().map_err(|e| RenderError::Gpu { during: "timing", message: e.to_string() })?;
                let t: &[u64] = bytemuck::cast_slice(&v);
                times.push(t[1].saturating_sub(t[0]) as f64 * f64::from(self.timestamp_period) * 1e-6);
            } else {
                self.encode_scene(&mut encoder, scene, Pass::Color, COLOR_FORMAT, &[&view], width, height, None)?;
                let start = std::time::Instant::now();
                self.queue.submit([encoder.finish()]);
                self.wait("timing")?;
                times.push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
        times.sort_by(f64::total_cmp);
        Ok(times[times.len() / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::f16_bits;

    #[test]
    fn half_floats_round_trip_known_values() {
        assert_eq!(f16_bits(0.0), 0);
        assert_eq!(f16_bits(1.0), 0x3c00);
        assert_eq!(f16_bits(-2.0), 0xc000);
        assert_eq!(f16_bits(0.5), 0x3800);
        assert_eq!(f16_bits(65504.0), 0x7bff);
        assert_eq!(f16_bits(1e6), 0x7c00);
        assert_eq!(f16_bits(f32::NAN) & 0x7c00, 0x7c00);
        assert_eq!(f16_bits(6.0e-8), 0x0001);
        assert_eq!(f16_bits(0.333_333_34), 0x3555);
    }
}
