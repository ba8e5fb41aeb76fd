//! Materials: colours, the stages' baked maps and the parallax technique with its parameters.

use glam::Vec3;
use relief_field::{Edge, Surface};
use relief_horizon::HorizonMap;
use relief_normal::{MipLevel, NormalMap};
use relief_parallax::{ConeMap, MinMaxPyramid, RelaxedConeMap};

use crate::RenderError;
use crate::technique::{ParallaxParams, Technique};

fn check_size(what: &'static str, width: u32, height: u32, len: usize) -> Result<(), RenderError> {
    if width == 0 || height == 0 {
        return Err(RenderError::invalid(what, format!("size {width}x{height} has no texels")));
    }
    let n = u64::from(width) * u64::from(height);
    if n != len as u64 {
        return Err(RenderError::invalid(what, format!("{width}x{height} needs {n} texels, got {len}")));
    }
    Ok(())
}

/// An 8-bit RGBA texture, row 0 at `v = 0`: sRGB-encoded colour (albedo, emission), decoded to
/// linear by the GPU's sampler, or linear data (metallic-roughness, occlusion), read as it is.
#[derive(Debug, Clone, PartialEq)]
pub struct ColorMap {
    width: u32,
    height: u32,
    texels: Vec<[u8; 4]>,
    srgb: bool,
}

impl ColorMap {
    /// Wraps sRGB-encoded RGBA texels, row-major, row 0 at `v = 0` (the bottom of the picture).
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a zero size or a wrong texel count.
    pub fn new(width: u32, height: u32, texels: Vec<[u8; 4]>) -> Result<Self, RenderError> {
        check_size("color map", width, height, texels.len())?;
        Ok(Self { width, height, texels, srgb: true })
    }
    /// Wraps linear RGBA texels (byte `b` reads as `b / 255`), row-major, row 0 at `v = 0`: data
    /// such as glTF's metallic-roughness and occlusion textures.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] for a zero size or a wrong texel count.
    pub fn linear(width: u32, height: u32, texels: Vec<[u8; 4]>) -> Result<Self, RenderError> {
        check_size("color map", width, height, texels.len())?;
        Ok(Self { width, height, texels, srgb: false })
    }
    /// Whether the texels are sRGB-encoded ([`ColorMap::new`]) rather than linear
    /// ([`ColorMap::linear`]).
    #[must_use]
    pub fn is_srgb(&self) -> bool {
        self.srgb
    }
    /// `(width, height)`.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    /// The texels.
    #[must_use]
    pub fn texels(&self) -> &[[u8; 4]] {
        &self.texels
    }
}

/// How horizon maps go to the GPU. Every format holds `sin(alpha)` in `[-1, 1]` with its sign
/// (a horizon below the tangent plane stays negative), carries a mip chain (2x2 means of
/// `sin(alpha)`) and is filtered by the sampler, trilinear; the lecture's one or two ordinary
/// RGBA textures per 4 or 8 directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum HorizonFormat {
    /// `Rgba8Unorm` holding `(sin(alpha) + 1) / 2` (steps of 2/255 in `sin(alpha)`): the default.
    #[default]
    Unorm8,
    /// `Rgba16Unorm` holding `(sin(alpha) + 1) / 2` (steps of 2/65535); needs the adapter's
    /// `TEXTURE_FORMAT_16BIT_NORM` feature.
    Unorm16,
    /// `Rgba16Float` holding `sin(alpha)` (11-bit mantissa; `Rgba32Float` does not filter in
    /// core WebGPU).
    Float,
}

impl HorizonFormat {
    /// Every format.
    pub const ALL: [HorizonFormat; 3] = [HorizonFormat::Unorm8, HorizonFormat::Unorm16, HorizonFormat::Float];

    /// The name scene files and the command line use: `rgba8`, `rgba16`, `float`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            HorizonFormat::Unorm8 => "rgba8",
            HorizonFormat::Unorm16 => "rgba16",
            HorizonFormat::Float => "float",
        }
    }

    /// The format called `name` ([`HorizonFormat::name`]).
    #[must_use]
    pub fn from_name(name: &str) -> Option<HorizonFormat> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    /// `sin(alpha)` as the texture gives it back after the shader's decoding: the value the CPU
    /// twin filters (`2 q / (2^n - 1) - 1` of the rounded unorm code `q`, or the half float).
    #[must_use]
    pub fn quantise(self, sin_alpha: f32) -> f32 {
        let s = if sin_alpha.is_finite() { sin_alpha.clamp(-1.0, 1.0) } else { 0.0 };
        match self {
            HorizonFormat::Unorm8 | HorizonFormat::Unorm16 => {
                let max = if self == HorizonFormat::Unorm8 { 255.0 } else { 65535.0 };
                let q = ((s + 1.0) * 0.5 * max).round();
                q / max * 2.0 - 1.0
            }
            HorizonFormat::Float => crate::texels::f16_to_f32(crate::texels::f16_bits(s)),
        }
    }

    /// `map` with every value [`HorizonFormat::quantise`]d: level 0 of what the GPU holds, for
    /// the CPU twin (relief-horizon's `sample_bilinear` and `shadow` on it are the shader's
    /// sampling where it reads level 0).
    #[must_use]
    pub fn quantised(self, map: &HorizonMap) -> HorizonMap {
        let values = map.as_slice().iter().map(|&v| self.quantise(v)).collect();
        // Same size and count, every value in [-1, 1]: from_sin_alpha cannot refuse it.
        HorizonMap::from_sin_alpha(map.width(), map.height(), map.directions(), values).unwrap_or_else(|_| map.clone())
    }
}

/// How a material's alpha (its [`Material::opacity`] times the base colour texture's alpha
/// times the vertex colour's alpha) is used, as glTF's `alphaMode`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AlphaMode {
    /// Alpha is ignored: the surface is opaque.
    #[default]
    Opaque,
    /// Fragments whose alpha is below `cutoff` are discarded; the rest are drawn opaque.
    Mask {
        /// glTF's `alphaCutoff` (0.5 by default).
        cutoff: f32,
    },
    /// The surface is blended over what lies behind it (premultiplied alpha: `alpha * colour +
    /// (1 - alpha) * behind`, in linear light), drawn after every opaque object, objects sorted
    /// back to front by the distance of their world-space bounds' centre to the eye; it tests
    /// depth but does not write it.
    Blend,
}

/// A texture filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// The nearest texel (or mip level).
    Nearest,
    /// Linear interpolation between texels (or mip levels).
    #[default]
    Linear,
}

/// How one texture is sampled: its wrap modes and filters (glTF's sampler).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TextureSampler {
    /// How `u` outside `[0, 1]` reads; `None`: the material's edge rule
    /// ([`Material::effective_edge`]).
    pub wrap_u: Option<Edge>,
    /// How `v` outside `[0, 1]` reads; `None`: the material's edge rule.
    pub wrap_v: Option<Edge>,
    /// The magnification filter.
    pub mag_filter: Filter,
    /// The minification filter within a mip level.
    pub min_filter: Filter,
    /// The filter between mip levels; `None` reads level 0 only. A base colour texture gets a
    /// mip chain (2x2 means in linear light, re-encoded to sRGB) only when this is `Some`; a
    /// normal map's levels are [`Material::normal_mips`].
    pub mipmap_filter: Option<Filter>,
}

impl Default for TextureSampler {
    /// The material's edge rule, linear filters, linear between mip levels.
    fn default() -> Self {
        Self { wrap_u: None, wrap_v: None, mag_filter: Filter::Linear, min_filter: Filter::Linear, mipmap_filter: Some(Filter::Linear) }
    }
}

/// An affine map of texture coordinates in relief's UV convention (`v` up):
/// `t = (m[0][0] u + m[0][1] v + m[0][2], m[1][0] u + m[1][1] v + m[1][2])`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvTransform {
    /// The two rows of the 2x3 matrix.
    pub m: [[f32; 3]; 2],
}

impl Default for UvTransform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl UvTransform {
    /// The identity.
    pub const IDENTITY: UvTransform = UvTransform { m: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] };

    /// glTF's `KHR_texture_transform` (`translation * rotation * scale`, stated on glTF's UVs,
    /// `v` down the image) as a map of relief's UVs (`v` up): the conversion `v -> 1 - v` before
    /// and after folded into one affine map.
    #[must_use]
    pub fn from_khr(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Self {
        let (s, c) = rotation.sin_cos();
        // glTF: t = K uv + o with K = [[c sx, s sy], [-s sx, c sy]].
        let k = [[c * scale[0], s * scale[1]], [-s * scale[0], c * scale[1]]];
        Self {
            m: [
                [k[0][0], -k[0][1], k[0][1] + offset[0]],
                [-k[1][0], k[1][1], 1.0 - k[1][1] - offset[1]],
            ],
        }
    }

    /// The transformed UV.
    #[must_use]
    pub fn apply(&self, uv: glam::Vec2) -> glam::Vec2 {
        let m = &self.m;
        glam::Vec2::new(m[0][0] * uv.x + m[0][1] * uv.y + m[0][2], m[1][0] * uv.x + m[1][1] * uv.y + m[1][2])
    }

    /// The linear part, as a matrix acting on UV offsets (column-major `glam::Mat2`).
    #[must_use]
    pub fn linear(&self) -> glam::Mat2 {
        let m = &self.m;
        glam::Mat2::from_cols(glam::Vec2::new(m[0][0], m[1][0]), glam::Vec2::new(m[0][1], m[1][1]))
    }

    /// What turns a tangent-space normal's `xy`, read from a normal texture sampled through this
    /// transform, into the mesh's UV axes (where the tangent frame lies): the transpose of the
    /// linear part (normals transform as gradients) divided by `sqrt(|det|)`, so that a rotation
    /// is undone exactly, a uniform scale leaves the bumps' strength alone and a mirror mirrors
    /// them; the identity where the map is degenerate or not finite.
    #[must_use]
    pub fn normal_rotation(&self) -> glam::Mat2 {
        let l = self.linear();
        let det = l.determinant();
        let r = l.transpose() / det.abs().sqrt();
        if det.abs() > 1e-12 && r.is_finite() { r } else { glam::Mat2::IDENTITY }
    }

    fn is_finite(&self) -> bool {
        self.m.iter().flatten().all(|x| x.is_finite())
    }
}

/// How one texture of a material is read: which of the mesh's UV sets, through which transform,
/// with which sampler.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TextureSlot {
    /// 0: the mesh's UVs ([`crate::Vertex::uv`], the set its tangents and the height field
    /// belong to); 1: its second set ([`DrawMesh::second_uvs`](crate::DrawMesh::second_uvs),
    /// `(0, 0)` on a mesh without one).
    pub uv_set: u32,
    /// The texture transform.
    pub transform: UvTransform,
    /// The sampler.
    pub sampler: TextureSampler,
}

/// The [`TextureSlot`] of each texture a material can have (glTF's five).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureSlots {
    /// Of [`Material::albedo_map`] (glTF's base colour texture).
    pub base_color: TextureSlot,
    /// Of [`Material::normal_map`]. Its transform's rotation is undone on the normals read
    /// ([`UvTransform::normal_rotation`]); its UV set should be 0, the set the tangents belong to.
    pub normal: TextureSlot,
    /// Of the metallic-roughness texture.
    pub metallic_roughness: TextureSlot,
    /// Of the occlusion texture.
    pub occlusion: TextureSlot,
    /// Of the emissive texture.
    pub emissive: TextureSlot,
}

impl Default for TextureSlots {
    /// Every texture on UV set 0, untransformed, with the material's edge rule; the base colour
    /// at level 0 only (relief's own albedo maps are drawn as they always were), the others
    /// filtered between their mip levels where they have them.
    fn default() -> Self {
        let plain = TextureSlot::default();
        let level0 = TextureSlot { sampler: TextureSampler { mipmap_filter: None, ..TextureSampler::default() }, ..plain };
        Self { base_color: level0, normal: plain, metallic_roughness: plain, occlusion: plain, emissive: plain }
    }
}

impl TextureSlots {
    /// The slots in the shader's order (base colour, normal, metallic-roughness, occlusion,
    /// emissive).
    #[must_use]
    pub fn all(&self) -> [&TextureSlot; 5] {
        [&self.base_color, &self.normal, &self.metallic_roughness, &self.occlusion, &self.emissive]
    }
}

/// Everything a surface looks like: Blinn-Phong colours plus optional baked maps.
/// How a material reflects light.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Shading {
    /// The lecture's Blinn-Phong: [`Material::albedo`], [`Material::specular`] and
    /// [`Material::shininess`]; the default, and every procedural scene's.
    #[default]
    BlinnPhong,
    /// glTF 2.0's metallic-roughness BRDF (its specification's Appendix B: GGX distribution,
    /// height-correlated Smith-GGX visibility, Schlick Fresnel, `fresnel_mix` of a Lambertian
    /// base and `conductor_fresnel`): [`Material::albedo`] as the base colour,
    /// [`Material::metallic`] and [`Material::roughness`] ([`crate::twin::brdf_pbr`] states the
    /// conventions). A light's colour means what it means under Blinn-Phong, the light a white
    /// Lambertian surface facing it reflects, so the BRDF is lit by `pi` times it; the ambient
    /// term is reflected as [`crate::twin::pbr_ambient`] says, scaled by the occlusion map.
    /// Toksvig's widening does not apply.
    Pbr,
}

impl Shading {
    /// Every shading model.
    pub const ALL: [Shading; 2] = [Shading::BlinnPhong, Shading::Pbr];

    /// The name scene files use: `blinn-phong`, `pbr`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Shading::BlinnPhong => "blinn-phong",
            Shading::Pbr => "pbr",
        }
    }

    /// The shading called `name` ([`Shading::name`]).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Shading> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The shader's `SHADING` override for this model (its `SHADING_*` constants).
    #[must_use]
    pub fn shader_constant(self) -> u32 {
        match self {
            Shading::BlinnPhong => 0,
            Shading::Pbr => 1,
        }
    }
}

impl std::fmt::Display for Shading {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything a surface looks like: Blinn-Phong colours or glTF's metallic-roughness
/// parameters, plus optional baked maps.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// How the surface reflects light.
    pub shading: Shading,
    /// Linear albedo colour (the base colour under [`Shading::Pbr`]), multiplied with the albedo
    /// map when there is one.
    pub albedo: Vec3,
    /// An sRGB albedo texture.
    pub albedo_map: Option<ColorMap>,
    /// Linear specular colour ([`Shading::BlinnPhong`] only).
    pub specular: Vec3,
    /// Blinn-Phong specular exponent ([`Shading::BlinnPhong`] only).
    pub shininess: f32,
    /// Metalness in `[0, 1]` ([`Shading::Pbr`] only; glTF's `metallicFactor`, default 1),
    /// multiplied with the metallic-roughness map's blue channel.
    pub metallic: f32,
    /// Perceptual roughness in `[0, 1]` ([`Shading::Pbr`] only; glTF's `roughnessFactor`,
    /// default 1), multiplied with the metallic-roughness map's green channel; the BRDF's
    /// `alpha = roughness^2`, at least [`crate::twin::MIN_ALPHA`].
    pub roughness: f32,
    /// glTF's `metallicRoughnessTexture` ([`Shading::Pbr`] only): linear, G roughness, B metalness.
    pub metallic_roughness_map: Option<ColorMap>,
    /// glTF's `occlusionTexture`: linear, its R channel the ambient (indirect) light's occlusion.
    pub occlusion_map: Option<ColorMap>,
    /// The occlusion map's strength in `[0, 1]`: the ambient term is scaled by
    /// `1 + strength * (R - 1)` (glTF's `occlusionTexture.strength`).
    pub occlusion_strength: f32,
    /// Linear emitted colour (glTF's `emissiveFactor`), multiplied with the emissive map, added
    /// after lighting and unaffected by shadows.
    pub emissive: Vec3,
    /// glTF's `emissiveTexture` (sRGB).
    pub emissive_map: Option<ColorMap>,
    /// Tangent-space normal map (level 0 of its mip chain); [`Technique::None`] leaves it out.
    pub normal_map: Option<NormalMap>,
    /// The normal map's coarser mip levels, level 1 first, as relief-normal's
    /// `NormalMap::mip_chain` makes them (without its level 0, the map itself); empty for a map
    /// without mips. Level `k` is `max(1, width >> k) x max(1, height >> k)`.
    pub normal_mips: Vec<MipLevel>,
    /// Widen the highlight by the normal map's mip variance (Toksvig) when it has mips
    /// ([`Shading::BlinnPhong`] only).
    pub toksvig: bool,
    /// The height field with its amplitude (UV units) and edge rule, for parallax.
    pub height: Option<Surface>,
    /// The exact cone map, for [`Technique::Cone`].
    pub cone_map: Option<ConeMap>,
    /// The relaxed cone map, for [`Technique::RelaxedCone`].
    pub relaxed_cone_map: Option<RelaxedConeMap>,
    /// The min-max pyramid, for [`Technique::MaxMip`].
    pub min_max_pyramid: Option<MinMaxPyramid>,
    /// The horizon map, for horizon-mapped self-shadowing.
    pub horizon_map: Option<HorizonMap>,
    /// How the horizon map is stored on the GPU.
    pub horizon_format: HorizonFormat,
    /// Horizon shadow softness: the half-width of the penumbra band in units of `sin(elevation)`
    /// (relief-horizon's `softness`); 0 is a hard shadow.
    pub horizon_softness: f32,
    /// How the view ray finds the relief.
    pub technique: Technique,
    /// Parameters of the parallax family.
    pub parallax: ParallaxParams,
    /// How UVs outside `[0, 1]` read every map (when there is no height field; otherwise the
    /// surface's own edge rule is used).
    pub edge: Edge,
    /// The base colour's alpha (glTF's `baseColorFactor[3]`), multiplied with the base colour
    /// texture's and the vertex colour's alpha; used as [`Material::alpha_mode`] says.
    pub opacity: f32,
    /// How alpha is used.
    pub alpha_mode: AlphaMode,
    /// Draw back faces too (no culling), shaded with the normal and tangent frame flipped, as
    /// glTF's `doubleSided`; single-sided materials cull back faces.
    pub double_sided: bool,
    /// How each texture is read: UV set, transform, sampler.
    pub slots: TextureSlots,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            shading: Shading::BlinnPhong,
            albedo: Vec3::splat(0.8),
            albedo_map: None,
            specular: Vec3::splat(0.5),
            shininess: 64.0,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_map: None,
            occlusion_map: None,
            occlusion_strength: 1.0,
            emissive: Vec3::ZERO,
            emissive_map: None,
            normal_map: None,
            normal_mips: Vec::new(),
            toksvig: true,
            height: None,
            cone_map: None,
            relaxed_cone_map: None,
            min_max_pyramid: None,
            horizon_map: None,
            horizon_format: HorizonFormat::default(),
            horizon_softness: 0.05,
            technique: Technique::Normal,
            parallax: ParallaxParams::default(),
            edge: Edge::Wrap,
            opacity: 1.0,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
            slots: TextureSlots::default(),
        }
    }
}

impl Material {
    /// The edge rule in force: the height surface's, else [`Material::edge`].
    #[must_use]
    pub fn effective_edge(&self) -> Edge {
        self.height.as_ref().map_or(self.edge, |s| s.edge)
    }

    /// Checks that the maps the technique needs are present and the numbers are sane.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] naming what is missing or wrong.
    pub fn validate(&self) -> Result<(), RenderError> {
        if !self.albedo.is_finite() || !self.specular.is_finite() {
            return Err(RenderError::invalid("material", "colours must be finite"));
        }
        if !self.shininess.is_finite() || self.shininess < 0.0 {
            return Err(RenderError::invalid("material", format!("shininess {} must be >= 0", self.shininess)));
        }
        if !(self.opacity.is_finite() && (0.0..=1.0).contains(&self.opacity)) {
            return Err(RenderError::invalid("material", format!("opacity {} must be in [0, 1]", self.opacity)));
        }
        if let AlphaMode::Mask { cutoff } = self.alpha_mode
            && !cutoff.is_finite()
        {
            return Err(RenderError::invalid("material", "alpha cutoff must be finite"));
        }
        for (name, slot) in ["base colour", "normal", "metallic-roughness", "occlusion", "emissive"].into_iter().zip(self.slots.all()) {
            if slot.uv_set > 1 {
                return Err(RenderError::invalid("material", format!("the {name} texture's UV set {} is not 0 or 1", slot.uv_set)));
            }
            if !slot.transform.is_finite() {
                return Err(RenderError::invalid("material", format!("the {name} texture's transform is not finite")));
            }
        }
        for (what, x) in [("metallic", self.metallic), ("roughness", self.roughness), ("occlusion strength", self.occlusion_strength)] {
            if !(0.0..=1.0).contains(&x) {
                return Err(RenderError::invalid("material", format!("{what} {x} must be in [0, 1]")));
            }
        }
        if !self.emissive.is_finite() || self.emissive.min_element() < 0.0 {
            return Err(RenderError::invalid("material", format!("emissive {} must be finite and >= 0", self.emissive)));
        }
        if !self.horizon_softness.is_finite() || self.horizon_softness < 0.0 {
            return Err(RenderError::invalid("material", "horizon softness must be finite and >= 0"));
        }
        let t = self.technique;
        if t.is_parallax() && self.height.is_none() {
            return Err(RenderError::invalid("material", format!("technique `{}` needs a height field", t.name())));
        }
        if t == Technique::Cone && self.cone_map.is_none() {
            return Err(RenderError::invalid("material", format!("technique `{t}` needs an exact cone map")));
        }
        if t == Technique::RelaxedCone && self.relaxed_cone_map.is_none() {
            return Err(RenderError::invalid("material", format!("technique `{t}` needs a relaxed cone map")));
        }
        if t.needs_min_max() && self.min_max_pyramid.is_none() {
            return Err(RenderError::invalid("material", format!("technique `{t}` needs a min-max pyramid")));
        }
        self.validate_normal_mips()?;
        if let Some(p) = &self.min_max_pyramid {
            // The shader holds the first row of at most 16 levels.
            if p.levels().len() > 16 {
                return Err(RenderError::invalid("min-max pyramid", format!("{} levels, at most 16", p.levels().len())));
            }
        }
        let p = &self.parallax;
        if p.max_steps == 0 || p.min_steps == 0 || p.max_steps > 4096 || p.min_steps > 4096 {
            return Err(RenderError::invalid("material", "parallax steps must be in 1..=4096"));
        }
        if p.refine_steps > 64 || p.budget > 65536 {
            return Err(RenderError::invalid("material", "refine steps <= 64 and budget <= 65536"));
        }
        if p.shadow_min_steps == 0 || p.shadow_max_steps > 4096 || !(p.shadow_hardness.is_finite() && p.shadow_hardness >= 0.0) {
            return Err(RenderError::invalid("material", "shadow steps in 1..=4096, hardness finite and >= 0"));
        }
        if let Some(f) = p.fade
            && !(f.start.is_finite() && f.end.is_finite() && f.start >= 0.0 && f.start < f.end)
        {
            return Err(RenderError::invalid("material", format!("parallax fade {}..{} needs finite 0 <= start < end", f.start, f.end)));
        }
        Ok(())
    }

    /// Each mip level has its level's size and one finite length per texel.
    fn validate_normal_mips(&self) -> Result<(), RenderError> {
        let Some(map) = &self.normal_map else {
            return if self.normal_mips.is_empty() { Ok(()) } else { Err(RenderError::invalid("normal map", "mip levels without a normal map")) };
        };
        let (w, h) = (map.width(), map.height());
        let levels = 32 - w.max(h).leading_zeros();
        if self.normal_mips.len() as u32 >= levels {
            return Err(RenderError::invalid("normal map", format!("{} mip levels below level 0, at most {}", self.normal_mips.len(), levels - 1)));
        }
        for (k, level) in (1..).zip(&self.normal_mips) {
            let (lw, lh) = ((w >> k).max(1), (h >> k).max(1));
            let n = &level.normals;
            if (n.width(), n.height()) != (lw, lh) || level.length.len() != n.as_slice().len() {
                return Err(RenderError::invalid(
                    "normal map",
                    format!("mip level {k} is {}x{} with {} lengths, needs {lw}x{lh}", n.width(), n.height(), level.length.len()),
                ));
            }
            if let Some(i) = level.length.iter().position(|l| !l.is_finite()) {
                return Err(RenderError::invalid("normal map", format!("mip level {k} texel {i} has a length that is not finite")));
            }
        }
        Ok(())
    }
}
