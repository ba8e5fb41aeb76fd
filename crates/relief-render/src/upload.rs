//! Uploads: meshes into vertex and index buffers, materials into textures and a sampler.

use std::sync::Arc;

use crate::gpu::Renderer;
use crate::material::{ColorMap, Filter, HorizonFormat, Material, Shading, TextureSampler, TextureSlot};
use crate::texels::{f16_bits, horizon_mips};
use crate::mesh::DrawMesh;
use crate::pipeline::FeatureSet;
use crate::resources::{Level, create_texture};
use crate::technique::Technique;
use crate::RenderError;
use relief_field::Edge;

/// A mesh on the GPU, ready to be added to a [`crate::Scene`]. Cheap to clone.
#[derive(Debug, Clone)]
pub struct GpuMesh {
    pub(crate) vertices: wgpu::Buffer,
    pub(crate) indices: wgpu::Buffer,
    pub(crate) count: u32,
    /// The vertex colours and second UVs, for a mesh that has either (else the renderer's one
    /// default element, per instance).
    pub(crate) extra: Option<wgpu::Buffer>,
    /// The centre of the object-space bounding box (for sorting blended objects).
    pub(crate) centre: glam::Vec3,
}

/// A material on the GPU: its textures, sampler and parameters. Cheap to clone.
#[derive(Debug, Clone)]
pub struct GpuMaterial {
    pub(crate) inner: Arc<MaterialInner>,
}

#[derive(Debug)]
pub(crate) struct MaterialInner {
    pub features: FeatureSet,
    pub params: Material,
    pub albedo: Option<wgpu::TextureView>,
    /// glTF's metallic-roughness (uploaded under `Shading::Pbr` only), occlusion and emissive maps.
    pub metallic_roughness: Option<wgpu::TextureView>,
    pub occlusion: Option<wgpu::TextureView>,
    pub emissive: Option<wgpu::TextureView>,
    pub normal: Option<wgpu::TextureView>,
    pub height: Option<wgpu::TextureView>,
    pub cone: Option<wgpu::TextureView>,
    /// The pyramid atlas and its level count.
    pub pyramid: Option<(wgpu::TextureView, u32)>,
    /// The horizon layers, the direction count and the shader's encoding of the format.
    pub horizon: Option<(wgpu::TextureView, u32, u32)>,
    pub sampler: wgpu::Sampler,
    /// One sampler per texture slot, in [`crate::TextureSlots::all`]'s order.
    pub slot_samplers: [wgpu::Sampler; 5],
}

impl GpuMaterial {
    /// The pipeline features this material uses.
    #[must_use]
    pub fn features(&self) -> FeatureSet {
        self.inner.features
    }
}

/// The bytes of one mip level of horizon texture layers in `format`: layer `t`, channel `c` of
/// texel `(i, j)` holds direction `4 t + c`, layers one after the other.
fn horizon_level_bytes(format: HorizonFormat, w: u32, h: u32, d: usize, values: &[f32]) -> Vec<u8> {
    let layers = d / 4;
    let mut out = Vec::new();
    for t in 0..layers {
        for texel in 0..(w * h) as usize {
            for c in 0..4 {
                let s = values[texel * d + 4 * t + c].clamp(-1.0, 1.0);
                match format {
                    HorizonFormat::Unorm8 => out.push(((s + 1.0) * 0.5 * 255.0).round() as u8),
                    HorizonFormat::Unorm16 => out.extend_from_slice(&(((s + 1.0) * 0.5 * 65535.0).round() as u16).to_ne_bytes()),
                    HorizonFormat::Float => out.extend_from_slice(&f16_bits(s).to_ne_bytes()),
                }
            }
        }
    }
    out
}

/// The shader's `horizon_encoding` for a format (its `HORIZON_*` constants).
pub(crate) fn horizon_encoding(format: HorizonFormat) -> u32 {
    match format {
        HorizonFormat::Unorm8 | HorizonFormat::Unorm16 => 1,
        HorizonFormat::Float => 0,
    }
}

fn address_mode(edge: Edge) -> wgpu::AddressMode {
    match edge {
        Edge::Clamp => wgpu::AddressMode::ClampToEdge,
        Edge::Wrap => wgpu::AddressMode::Repeat,
        Edge::Mirror => wgpu::AddressMode::MirrorRepeat,
    }
}

fn filter_mode(f: Filter) -> wgpu::FilterMode {
    match f {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    }
}

/// A texture slot's sampler; `edge` stands in for the wraps it leaves to the material.
fn slot_sampler(dev: &wgpu::Device, s: &TextureSampler, edge: Edge) -> wgpu::Sampler {
    dev.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("texture slot"),
        address_mode_u: address_mode(s.wrap_u.unwrap_or(edge)),
        address_mode_v: address_mode(s.wrap_v.unwrap_or(edge)),
        mag_filter: filter_mode(s.mag_filter),
        min_filter: filter_mode(s.min_filter),
        mipmap_filter: match s.mipmap_filter {
            Some(Filter::Linear) => wgpu::MipmapFilterMode::Linear,
            Some(Filter::Nearest) | None => wgpu::MipmapFilterMode::Nearest,
        },
        // No mipmapping: level 0 only, whatever levels the texture has.
        lod_max_clamp: if s.mipmap_filter.is_some() { 32.0 } else { 0.0 },
        ..Default::default()
    })
}

/// The mip chain of a colour map, level 0 first: each coarser texel the mean of the (up to) 2x2
/// texels above it in linear light (alpha linear), encoded back to sRGB for an sRGB map (a
/// linear map is averaged as it is stored); level `k` is
/// `max(1, w >> k) x max(1, h >> k)`.
pub(crate) fn color_mips(map: &ColorMap) -> Vec<(u32, u32, Vec<[u8; 4]>)> {
    use crate::twin::{srgb_decode, srgb_encode};
    // A linear map (metallic-roughness, occlusion) is averaged as it is stored.
    let srgb = map.is_srgb();
    let decode = |c: u8| if srgb { srgb_decode(c) } else { f32::from(c) / 255.0 };
    let encode = |v: f32| if srgb { srgb_encode(v) } else { (v.clamp(0.0, 1.0) * 255.0).round() as u8 };
    let (w, h) = map.size();
    let mut out = vec![(w, h, map.texels().to_vec())];
    let mut linear: Vec<[f32; 4]> = map.texels().iter().map(|t| [decode(t[0]), decode(t[1]), decode(t[2]), f32::from(t[3]) / 255.0]).collect();
    let (mut cw, mut ch) = (w, h);
    while cw > 1 || ch > 1 {
        let (nw, nh) = ((cw / 2).max(1), (ch / 2).max(1));
        let mut next = vec![[0f32; 4]; (nw * nh) as usize];
        for j in 0..nh {
            for i in 0..nw {
                let mut sum = [0f32; 4];
                let mut n = 0.0;
                for (x, y) in [(2 * i, 2 * j), (2 * i + 1, 2 * j), (2 * i, 2 * j + 1), (2 * i + 1, 2 * j + 1)] {
                    if x < cw && y < ch {
                        let t = linear[(y * cw + x) as usize];
                        sum.iter_mut().zip(t).for_each(|(s, v)| *s += v);
                        n += 1.0;
                    }
                }
                next[(j * nw + i) as usize] = sum.map(|s| s / n);
            }
        }
        let bytes = next.iter().map(|t| [encode(t[0]), encode(t[1]), encode(t[2]), (t[3].clamp(0.0, 1.0) * 255.0).round() as u8]).collect();
        out.push((nw, nh, bytes));
        linear = next;
        (cw, ch) = (nw, nh);
    }
    out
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
    pub fn upload_mesh(&self, mesh: &DrawMesh) -> Result<GpuMesh, RenderError> {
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
        let extras = mesh.extras();
        self.scoped("mesh upload", || GpuMesh {
            extra: extras.as_ref().map(|e| {
                self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("vertex colours and second UVs"),
                    contents: bytemuck::cast_slice(e),
                    usage: wgpu::BufferUsages::VERTEX,
                })
            }),
            centre: mesh.bounds_centre(),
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
        // The metallic-roughness map is read by the PBR shading only.
        let metallic_roughness_map = m.metallic_roughness_map.as_ref().filter(|_| m.shading == Shading::Pbr);
        for (what, map) in [
            ("albedo map", m.albedo_map.as_ref()),
            ("metallic-roughness map", metallic_roughness_map),
            ("occlusion map", m.occlusion_map.as_ref()),
            ("emissive map", m.emissive_map.as_ref()),
        ] {
            if let Some(a) = map {
                check_map(self, what, a.size().0, a.size().1)?;
            }
        }
        // `Technique::None` draws with the mesh's normals: its normal map is not even uploaded.
        let normal_map = m.normal_map.as_ref().filter(|_| m.technique.uses_normal_map());
        if let Some(n) = normal_map {
            check_map(self, "normal map", n.width(), n.height())?;
        }
        if let Some(s) = &m.height {
            check_map(self, "height field", s.field.width(), s.field.height())?;
        }
        if let Some(p) = &m.min_max_pyramid {
            check_map(self, "min-max pyramid (all levels stacked)", p.levels()[0].width, p.levels().iter().map(|l| l.height).sum())?;
        }
        // relief-horizon's RGBA packing (layer t, channel c holds direction 4 t + c), quantised
        // into the material's format with sin(alpha)'s sign kept, and a mip chain.
        let horizon_format = m.horizon_format;
        if m.horizon_map.is_some() && horizon_format == HorizonFormat::Unorm16 && !dev.features().contains(wgpu::Features::TEXTURE_FORMAT_16BIT_NORM) {
            return Err(RenderError::invalid("horizon map", "the rgba16 format needs the adapter's TEXTURE_FORMAT_16BIT_NORM feature"));
        }
        let horizon_layers = m.horizon_map.as_ref().map(|hm| {
            let d = hm.directions().count() as usize;
            let levels: Vec<(u32, u32, Vec<u8>)> =
                horizon_mips(hm).into_iter().map(|(w, h, v)| (w, h, horizon_level_bytes(horizon_format, w, h, d, &v))).collect();
            (hm, levels)
        });
        if let Some(hm) = &m.horizon_map {
            check_map(self, "horizon map", hm.width(), hm.height())?;
        }
        let inner = self.scoped("material upload", || {
            // glTF's images carry no mips: make them where the slot's sampler filters between
            // mips. An sRGB map is decoded to linear by the sampler; a linear one is read as it is.
            let color = |label: &str, a: &ColorMap, slot: &TextureSlot| {
                let chain = if slot.sampler.mipmap_filter.is_some() { color_mips(a) } else { vec![(a.size().0, a.size().1, a.texels().to_vec())] };
                let levels: Vec<Level<'_>> = chain.iter().map(|(w, h, t)| Level { width: *w, height: *h, bytes: bytemuck::cast_slice(t) }).collect();
                let format = if a.is_srgb() { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm };
                d2(create_texture(dev, q, label, format, 1, &levels))
            };
            let albedo = m.albedo_map.as_ref().map(|a| color("albedo", a, &m.slots.base_color));
            let metallic_roughness = metallic_roughness_map.map(|a| color("metallic-roughness", a, &m.slots.metallic_roughness));
            let occlusion = m.occlusion_map.as_ref().map(|a| color("occlusion", a, &m.slots.occlusion));
            let emissive = m.emissive_map.as_ref().map(|a| color("emissive", a, &m.slots.emissive));
            let normal = normal_map.map(|n| {
                let (w, h) = (n.width(), n.height());
                let texel = |v: glam::Vec3| [f16_bits(v.x), f16_bits(v.y), f16_bits(v.z), f16_bits(1.0)];
                // Coarser levels hold the unnormalised mean (direction times length): its
                // shortening is the variance Toksvig's factor reads.
                let data: Vec<Vec<u16>> = std::iter::once(n.as_slice().iter().flat_map(|&v| texel(v)).collect())
                    .chain(m.normal_mips.iter().map(|l| l.normals.as_slice().iter().zip(&l.length).flat_map(|(&v, &len)| texel(v * len)).collect()))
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
                Technique::Cone => m.cone_map.as_ref().map(|c| {
                    (c.size().0, c.size().1, c.as_slice().iter().map(|&[r, t]| [r.min(1e6), t, 0.0, 0.0]).collect())
                }),
                Technique::RelaxedCone => m.relaxed_cone_map.as_ref().map(|c| {
                    (c.size().0, c.size().1, c.as_slice().iter().map(|&r| [r.min(1e6), 0.0, 0.0, 0.0]).collect())
                }),
                _ => None,
            };
            let cone = cone_data.map(|(w, h, data)| {
                d2(create_texture(dev, q, "cone", wgpu::TextureFormat::Rgba32Float, 1, &[Level { width: w, height: h, bytes: bytemuck::cast_slice(&data) }]))
            });
            // The pyramid's levels halve by ceil(n / 2), which mip levels do not: stack them in
            // one atlas instead, level k starting at row `pyramid_rows[k]`.
            let pyramid = m.min_max_pyramid.as_ref().map(|p| {
                let w0 = p.levels()[0].width;
                let rows: u32 = p.levels().iter().map(|l| l.height).sum();
                let mut data = vec![[0f32; 4]; (w0 * rows) as usize];
                let mut row = 0;
                for l in p.levels() {
                    for y in 0..l.height {
                        for x in 0..l.width {
                            let e = (y * l.width + x) as usize;
                            data[((row + y) * w0 + x) as usize] = [l.min[e], l.max[e], 0.0, 0.0];
                        }
                    }
                    row += l.height;
                }
                let level = Level { width: w0, height: rows, bytes: bytemuck::cast_slice(&data) };
                (d2(create_texture(dev, q, "pyramid", wgpu::TextureFormat::Rgba32Float, 1, &[level])), p.levels().len() as u32)
            });
            let horizon = horizon_layers.as_ref().map(|(hm, levels)| {
                let layers = hm.directions().textures() as u32;
                let format = match horizon_format {
                    HorizonFormat::Unorm8 => wgpu::TextureFormat::Rgba8Unorm,
                    HorizonFormat::Unorm16 => wgpu::TextureFormat::Rgba16Unorm,
                    HorizonFormat::Float => wgpu::TextureFormat::Rgba16Float,
                };
                let levels: Vec<Level<'_>> = levels.iter().map(|(w, h, bytes)| Level { width: *w, height: *h, bytes }).collect();
                let tex = create_texture(dev, q, "horizon", format, layers, &levels);
                let view = tex.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2Array), ..Default::default() });
                (view, hm.directions().count(), horizon_encoding(horizon_format))
            });
            let mode = address_mode(m.effective_edge());
            // The horizon map always has mips, so a material with one filters between them.
            let has_mips = (normal_map.is_some() && !m.normal_mips.is_empty()) || m.horizon_map.is_some();
            let sampler = dev.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("maps"),
                address_mode_u: mode,
                address_mode_v: mode,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter: if has_mips { wgpu::MipmapFilterMode::Linear } else { wgpu::MipmapFilterMode::Nearest },
                ..Default::default()
            });
            let edge = m.effective_edge();
            let slot_samplers = m.slots.all().map(|s| slot_sampler(dev, &s.sampler, edge));
            MaterialInner {
                features: FeatureSet::of(m),
                params: m.clone(),
                albedo,
                metallic_roughness,
                occlusion,
                emissive,
                normal,
                height,
                cone,
                pyramid,
                horizon,
                sampler,
                slot_samplers,
            }
        })?;
        Ok(GpuMaterial { inner: Arc::new(inner) })
    }
}

#[cfg(test)]
mod tests {
    use super::horizon_level_bytes;
    use crate::texels::{f16_bits, f16_to_f32, horizon_mips};
    use crate::material::HorizonFormat;
    use relief_horizon::{Directions, HorizonMap};

    #[test]
    fn colour_mips_are_means_in_linear_light() {
        use crate::twin::{srgb_decode, srgb_encode};
        // 3x2 texels: black and white columns, and alpha 0 / 1; odd width.
        let t = vec![[0, 0, 0, 0], [255, 255, 255, 255], [255, 0, 0, 255], [0, 0, 0, 0], [255, 255, 255, 255], [255, 0, 0, 255]];
        let map = crate::ColorMap::new(3, 2, t).unwrap();
        let mips = super::color_mips(&map);
        assert_eq!(mips.iter().map(|(w, h, _)| (*w, *h)).collect::<Vec<_>>(), [(3, 2), (1, 1)]);
        // Level 1 covers texels (0..2, 0..2): half black, half white in linear light is 0.5,
        // sRGB 188, not the 128 a mean of the bytes would give.
        let p = mips[1].2[0];
        assert_eq!(p, [srgb_encode(0.5), srgb_encode(0.5), srgb_encode(0.5), 128]);
        assert!((srgb_decode(p[0]) - 0.5).abs() < 3e-3);
    }

    #[test]
    fn half_floats_decode_what_they_encode() {
        for x in [0.0f32, 1.0, -1.0, 0.5, -0.3333, 1e-5, 0.7] {
            let y = f16_to_f32(f16_bits(x));
            assert!((x - y).abs() <= x.abs() * 1e-3 + 1e-7, "{x} -> {y}");
        }
    }

    #[test]
    fn horizon_mips_are_the_means_and_keep_the_sign() {
        // 3x2 texels, 4 directions: odd width, negative values.
        let v: Vec<f32> = (0..24).map(|k| (k as f32 - 12.0) / 13.0).collect();
        let map = HorizonMap::from_sin_alpha(3, 2, Directions::Four, v.clone()).unwrap();
        let mips = horizon_mips(&map);
        assert_eq!(mips.iter().map(|(w, h, _)| (*w, *h)).collect::<Vec<_>>(), [(3, 2), (1, 1)]);
        for k in 0..4 {
            // Level 1 texel (0, 0) covers texels (0..2, 0..2).
            let mean = (v[k] + v[4 + k] + v[12 + k] + v[16 + k]) / 4.0;
            assert!((mips[1].2[k] - mean).abs() < 1e-6);
        }
        assert!(mips[0].2[0] < 0.0);
        // 8-bit: (s + 1) / 2 rounded; the twin's quantise decodes the same code.
        let bytes = horizon_level_bytes(HorizonFormat::Unorm8, 3, 2, 4, &mips[0].2);
        assert_eq!(bytes.len(), 24);
        for (b, s) in bytes.iter().zip(&v) {
            let back = f32::from(*b) / 255.0 * 2.0 - 1.0;
            assert!((back - HorizonFormat::Unorm8.quantise(*s)).abs() < 1e-6 && (back - s).abs() <= 1.0 / 255.0 + 1e-6);
        }
        assert!(HorizonFormat::Unorm8.quantise(-0.5) < 0.0, "a horizon below the tangent plane stays below it");
    }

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
