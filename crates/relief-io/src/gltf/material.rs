//! Materials: a primitive's glTF 2.0 material as a typed value ([`GltfMaterial`]), and the
//! texture images it names, decoded ([`GltfFile::texture_image`]).
//!
//! Everything a viewer needs is read, even where relief's renderer does not draw it yet
//! (metallic-roughness, occlusion, alpha blending, `KHR_texture_transform`): the value says what
//! the file says, and the renderer's side decides what it can show.
//!
//! # Conventions
//! * **Images** come out as RGBA8 with row 0 at `v = 0` (the bottom of the picture, relief's
//!   convention; glTF's image origin is its top-left, and reading turns `v_gltf` into
//!   `1 - v_gltf`, so flipping the rows keeps every texel at the UV it had). The bytes are kept as
//!   stored: a base colour or emissive texture stays sRGB-encoded (the renderer uploads it as an
//!   sRGB texture, so the GPU decodes it to linear), the other textures are linear data.
//! * **Texture transforms** ([`TextureTransform`]) are in glTF's own UV convention (origin at the
//!   image's top-left), as the extension states them.
//! * **Default material.** A primitive without a material gets glTF's default one (white, fully
//!   metallic and rough, opaque, single-sided); its [`GltfMaterial::index`] is `None`.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use ::gltf::json;
use json::validation::Checked;
use relief_field::Edge;

use super::{GltfError, GltfFile, prim_name};
use crate::{IoError, Limits};

/// The extensions relief reads; any other one the file uses is listed by
/// [`GltfFile::unsupported_extensions`].
pub const SUPPORTED_EXTENSIONS: &[&str] = &["KHR_texture_transform"];

/// How a material's alpha is used (glTF's `alphaMode` with its `alphaCutoff`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored.
    Opaque,
    /// Fragments with alpha below `cutoff` are discarded, the rest are opaque.
    Mask {
        /// glTF's `alphaCutoff` (0.5 when the file gives none).
        cutoff: f32,
    },
    /// Alpha blends the surface over what lies behind it.
    Blend,
}

/// A texture's sampler: its wrap modes and filters (glTF's defaults where it has none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampler {
    /// How `u` outside `[0, 1]` reads (`wrapS`): repeat is [`Edge::Wrap`], mirrored repeat
    /// [`Edge::Mirror`], clamp to edge [`Edge::Clamp`].
    pub wrap_s: Edge,
    /// How `v` outside `[0, 1]` reads (`wrapT`).
    pub wrap_t: Edge,
    /// The magnification filter, if the file states one.
    pub mag_filter: Option<json::texture::MagFilter>,
    /// The minification filter, if the file states one.
    pub min_filter: Option<json::texture::MinFilter>,
}

impl Default for Sampler {
    /// glTF's default sampler: repeat in both directions, filters up to the viewer.
    fn default() -> Self {
        Self { wrap_s: Edge::Wrap, wrap_t: Edge::Wrap, mag_filter: None, min_filter: None }
    }
}

/// `KHR_texture_transform` on one texture reference, in glTF's UV convention. Every part is
/// finite: a non-finite one takes the extension's default (offset 0, rotation 0, scale 1), and
/// offsets and scales are held within `±`[`MAX_TRANSFORM`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureTransform {
    /// The UV offset.
    pub offset: [f32; 2],
    /// Rotation in radians, counter-clockwise in UV space.
    pub rotation: f32,
    /// The UV scale.
    pub scale: [f32; 2],
    /// A UV set that replaces the reference's `texCoord`, if given.
    pub tex_coord: Option<u32>,
}

impl TextureTransform {
    /// Applies the transform to a UV in glTF's convention: `translation * rotation * scale`, the
    /// extension's matrix (with its sign convention for the rotation).
    #[must_use]
    pub fn apply(&self, uv: [f32; 2]) -> [f32; 2] {
        let (s, c) = self.rotation.sin_cos();
        let (x, y) = (uv[0] * self.scale[0], uv[1] * self.scale[1]);
        [c * x + s * y + self.offset[0], -s * x + c * y + self.offset[1]]
    }
}

/// A material's reference to a texture: which texture and image, which UV set, its sampler and
/// texture transform.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureRef {
    /// The texture's index in the file.
    pub texture: usize,
    /// The image the texture shows (its `source`).
    pub image: usize,
    /// The UV set (`texCoord`) as the reference states it.
    pub tex_coord: u32,
    /// The texture's sampler.
    pub sampler: Sampler,
    /// Its `KHR_texture_transform`, if any.
    pub transform: Option<TextureTransform>,
}

impl TextureRef {
    /// The UV set in force: the transform's `texCoord` override, else the reference's.
    #[must_use]
    pub fn uv_set(&self) -> u32 {
        self.transform.and_then(|t| t.tex_coord).unwrap_or(self.tex_coord)
    }
}

/// A primitive's material, as its glTF file states it.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfMaterial {
    /// The material's index; `None` for glTF's default material.
    pub index: Option<usize>,
    /// Its name, if it has one.
    pub name: Option<String>,
    /// Linear RGBA multiplied with the base colour texture.
    pub base_color_factor: [f32; 4],
    /// The base colour texture (sRGB).
    pub base_color_texture: Option<TextureRef>,
    /// Metalness (multiplied with the metallic-roughness texture's blue channel).
    pub metallic_factor: f32,
    /// Roughness (multiplied with the metallic-roughness texture's green channel).
    pub roughness_factor: f32,
    /// The metallic-roughness texture (linear; B metalness, G roughness).
    pub metallic_roughness_texture: Option<TextureRef>,
    /// The tangent-space normal texture (OpenGL convention: green up the image).
    pub normal_texture: Option<TextureRef>,
    /// The normal texture's `scale`, applied to the sampled normal's x and y.
    pub normal_scale: f32,
    /// The occlusion texture (linear, red channel).
    pub occlusion_texture: Option<TextureRef>,
    /// The occlusion's `strength`: `1 + strength * (sampled - 1)`.
    pub occlusion_strength: f32,
    /// Linear emitted colour, multiplied with the emissive texture.
    pub emissive_factor: [f32; 3],
    /// The emissive texture (sRGB).
    pub emissive_texture: Option<TextureRef>,
    /// How alpha is used.
    pub alpha_mode: AlphaMode,
    /// Whether back faces are drawn (lit with the normal flipped).
    pub double_sided: bool,
    /// relief's own keys in the material's `extras` (`"extras": {"relief": {...}}`), if any.
    pub relief: Option<ReliefExtras>,
}

/// relief's keys in a glTF material's `extras`, under `"relief"` (glTF has no height-map slot):
///
/// ```json
/// "extras": { "relief": { "height_map": "bricks_h.png", "amplitude": 0.02, "depth": false } }
/// ```
///
/// * `height_map`: an image file (PNG, JPEG, EXR) of the material's heights, a URI relative to
///   the glTF file's folder, laid out like the material's other textures (the same UVs);
/// * `amplitude`: the displacement of a height of 1, in UV units (relief-field's convention),
///   finite and >= 0 (as a scene's `amplitude`);
/// * `depth`: `true` when the image stores depth (white = deep) rather than height.
///
/// Other keys under `"relief"` are ignored (a later relief may write more); keys outside it are
/// the file's own business.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReliefExtras {
    /// The height map's URI as written (percent-encoded characters decoded).
    pub height_map: Option<String>,
    /// Displacement of a height of 1 in UV units, when stated.
    pub amplitude: Option<f32>,
    /// The image stores depth.
    pub depth: bool,
}

impl ReliefExtras {
    /// relief's keys from a material's `extras` text: `Ok(None)` without a `"relief"` object.
    ///
    /// # Errors
    /// A message when `"relief"` is there but its keys have the wrong types or values.
    pub fn parse(extras: &str) -> Result<Option<ReliefExtras>, String> {
        let v: json::Value = json::deserialize::from_str(extras).map_err(|e| format!("extras are not JSON: {e}"))?;
        let Some(r) = v.get("relief") else { return Ok(None) };
        let r = r.as_object().ok_or("extras.relief must be an object")?;
        let height_map = match r.get("height_map") {
            None => None,
            Some(json::Value::String(s)) => Some(percent_decode(s).ok_or("extras.relief.height_map is not a valid URI")?),
            Some(_) => return Err("extras.relief.height_map must be a string (a URI relative to the glTF file)".into()),
        };
        let amplitude = match r.get("amplitude") {
            None => None,
            Some(a) => match a.as_f64() {
                // As a scene's amplitude: any finite depth, however tall.
                Some(a) if a >= 0.0 && a <= f64::from(f32::MAX) => Some(a as f32),
                _ => return Err(format!("extras.relief.amplitude must be a finite number >= 0 (UV units), got {a}")),
            },
        };
        let depth = match r.get("depth") {
            None => false,
            Some(json::Value::Bool(b)) => *b,
            Some(d) => return Err(format!("extras.relief.depth must be true or false, got {d}")),
        };
        Ok(Some(ReliefExtras { height_map, amplitude, depth }))
    }
}

impl Default for GltfMaterial {
    /// glTF's default material.
    fn default() -> Self {
        Self {
            index: None,
            name: None,
            base_color_factor: [1.0; 4],
            base_color_texture: None,
            metallic_factor: 1.0,
            roughness_factor: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            occlusion_texture: None,
            occlusion_strength: 1.0,
            emissive_factor: [0.0; 3],
            emissive_texture: None,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
            relief: None,
        }
    }
}

impl GltfMaterial {
    /// `material M ("name")`, or `the default material`, for messages.
    #[must_use]
    pub fn describe(&self) -> String {
        describe(self.index, self.name.as_deref())
    }
}

fn describe(index: Option<usize>, name: Option<&str>) -> String {
    match (index, name) {
        (None, _) => "the default material".to_string(),
        (Some(i), Some(n)) => format!("material {i} (\"{n}\")"),
        (Some(i), None) => format!("material {i}"),
    }
}

/// A decoded texture image: RGBA8 as stored (sRGB or linear as the slot says), row 0 at `v = 0`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TextureImage {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major texels, row 0 at the bottom of the picture.
    pub texels: Vec<[u8; 4]>,
}

/// Why an image could not be loaded: the source of [`GltfError::Texture`].
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    /// An external image file cannot be read or decoded (the error names the file).
    #[error(transparent)]
    File(IoError),
    /// An image stored in the file (a buffer view or a data URI) cannot be decoded.
    #[error("image {image} (embedded): {cause}")]
    Embedded {
        /// The image's index.
        image: usize,
        /// What is wrong.
        cause: String,
    },
    /// The texture or image index is not in the file, or the image has no data.
    #[error("{cause}")]
    Malformed {
        /// What is wrong.
        cause: String,
    },
}

fn edge(mode: &Checked<json::texture::WrappingMode>) -> Edge {
    use json::texture::WrappingMode;
    match mode {
        Checked::Valid(WrappingMode::ClampToEdge) => Edge::Clamp,
        Checked::Valid(WrappingMode::MirroredRepeat) => Edge::Mirror,
        // Repeat is glTF's default, and what a reader does with an invalid mode.
        _ => Edge::Wrap,
    }
}

/// `KHR_texture_transform` from an extension object's fields (the parsed one on
/// `textureInfo`, the raw JSON on normal and occlusion textures, which gltf-json leaves untyped).
fn transform_from_value(v: &json::Value) -> Option<TextureTransform> {
    let t: json::extensions::texture::TextureTransform = json::deserialize::from_value(v.clone()).ok()?;
    Some(typed_transform(&t))
}

/// The largest offset or scale relief takes from a texture transform. JSON numbers beyond f32's
/// range read as infinities, and even finite ones near it overflow once they multiply a UV; a
/// million repeats across a texture already shows a constant colour, so nothing is lost.
pub const MAX_TRANSFORM: f32 = 1e6;

fn typed_transform(t: &json::extensions::texture::TextureTransform) -> TextureTransform {
    // Non-finite parts take the extension's defaults; the rest are held within MAX_TRANSFORM.
    let part = |v: f32, default: f32| if v.is_finite() { v.clamp(-MAX_TRANSFORM, MAX_TRANSFORM) } else { default };
    TextureTransform {
        offset: t.offset.0.map(|v| part(v, 0.0)),
        rotation: if t.rotation.0.is_finite() { t.rotation.0 } else { 0.0 },
        scale: t.scale.0.map(|v| part(v, 1.0)),
        tex_coord: t.tex_coord,
    }
}

/// Decoded image bytes as RGBA8, rows flipped to relief's convention, under `limits`.
fn decode_rgba8(bytes: &[u8], limits: &Limits) -> Result<TextureImage, String> {
    let mut reader = image::ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| e.to_string())?;
    if reader.format().is_none() {
        return Err("not a PNG or JPEG image".into());
    }
    let mut il = image::Limits::default();
    il.max_image_width = Some(limits.max_width);
    il.max_image_height = Some(limits.max_height);
    il.max_alloc = Some(limits.max_bytes);
    reader.limits(il);
    let img = reader.decode().map_err(|e| e.to_string())?.into_rgba8();
    let (width, height) = img.dimensions();
    if width == 0 || height == 0 {
        return Err(format!("the image is {width}x{height}"));
    }
    let rows: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    let w = width as usize;
    let texels = rows.chunks_exact(w).rev().flatten().copied().collect();
    Ok(TextureImage { width, height, texels })
}

/// Standard base64 (padding optional, no whitespace), as data URIs carry it.
fn base64_decode(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let body = text.trim_end_matches('=').as_bytes();
    if body.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(body.len() * 3 / 4);
    for chunk in body.chunks(4) {
        let mut acc = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            acc |= value(c)? << (18 - 6 * k);
        }
        let n = chunk.len() - 1;
        out.extend_from_slice(&acc.to_be_bytes()[1..1 + n]);
    }
    Some(out)
}

/// A relative URI percent-decoded, or `None` when the result is not UTF-8.
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let hex = |c: u8| (c as char).to_digit(16);
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match (bytes[i], bytes.get(i + 1).and_then(|&c| hex(c)), bytes.get(i + 2).and_then(|&c| hex(c))) {
            (b'%', Some(hi), Some(lo)) => {
                out.push((hi * 16 + lo) as u8);
                i += 3;
            }
            (c, _, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok()
}

impl GltfFile {
    /// The extensions the file uses (`extensionsUsed`) that relief does not read, in the file's
    /// order, each once. A viewer lists them; they are never a failure (a file that *requires*
    /// an unknown extension is refused when it is read).
    #[must_use]
    pub fn unsupported_extensions(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for e in &self.root.extensions_used {
            if !SUPPORTED_EXTENSIONS.contains(&e.as_str()) && !out.contains(e) {
                out.push(e.clone());
            }
        }
        out
    }

    /// Whether a primitive has vertex colours (`COLOR_0`).
    #[must_use]
    pub fn primitive_has_colors(&self, mesh: usize, primitive: usize) -> bool {
        self.root
            .meshes
            .get(mesh)
            .and_then(|m| m.primitives.get(primitive))
            .is_some_and(|p| p.attributes.contains_key(&Checked::Valid(json::mesh::Semantic::Colors(0))))
    }

    /// The material one primitive is drawn with (glTF's default material where it names none).
    ///
    /// # Errors
    /// [`GltfError::Malformed`] when the primitive does not exist, or its material or a texture
    /// it references is not in the file.
    pub fn primitive_material(&self, mesh: usize, primitive: usize) -> Result<GltfMaterial, GltfError> {
        let name = prim_name(&self.root, mesh, primitive);
        let bad = |cause: String| GltfError::Malformed { prim: name.clone(), cause };
        let p = self
            .root
            .meshes
            .get(mesh)
            .and_then(|m| m.primitives.get(primitive))
            .ok_or_else(|| bad("no such primitive".into()))?;
        let Some(index) = p.material else { return Ok(GltfMaterial::default()) };
        let index = index.value();
        let m = self.root.materials.get(index).ok_or_else(|| bad(format!("names material {index}, which is not in the file")))?;
        let what = describe(Some(index), m.name.as_deref());
        let pbr = &m.pbr_metallic_roughness;
        let info = |t: &Option<json::texture::Info>| -> Result<Option<TextureRef>, GltfError> {
            t.as_ref()
                .map(|t| {
                    let transform = t.extensions.as_ref().and_then(|e| e.texture_transform.as_ref()).map(typed_transform);
                    self.texture_ref(&what, t.index.value(), t.tex_coord, transform)
                })
                .transpose()
        };
        let raw_transform = |others: Option<&json::Value>| others.and_then(transform_from_value);
        let normal_texture = m
            .normal_texture
            .as_ref()
            .map(|t| {
                let tr = raw_transform(t.extensions.as_ref().and_then(|e| e.others.get("KHR_texture_transform")));
                self.texture_ref(&what, t.index.value(), t.tex_coord, tr)
            })
            .transpose()?;
        let occlusion_texture = m
            .occlusion_texture
            .as_ref()
            .map(|t| {
                let tr = raw_transform(t.extensions.as_ref().and_then(|e| e.others.get("KHR_texture_transform")));
                self.texture_ref(&what, t.index.value(), t.tex_coord, tr)
            })
            .transpose()?;
        let alpha_mode = match m.alpha_mode {
            Checked::Valid(json::material::AlphaMode::Mask) => {
                AlphaMode::Mask { cutoff: m.alpha_cutoff.map_or(0.5, |c| c.0) }
            }
            Checked::Valid(json::material::AlphaMode::Blend) => AlphaMode::Blend,
            _ => AlphaMode::Opaque,
        };
        let finite = |v: f32, d: f32| if v.is_finite() { v } else { d };
        let relief = match &m.extras {
            Some(raw) => ReliefExtras::parse(raw.get()).map_err(|e| bad(format!("{what}: {e}")))?,
            None => None,
        };
        Ok(GltfMaterial {
            index: Some(index),
            name: m.name.clone(),
            base_color_factor: pbr.base_color_factor.0.map(|v| finite(v, 1.0)),
            base_color_texture: info(&pbr.base_color_texture)?,
            metallic_factor: finite(pbr.metallic_factor.0, 1.0),
            roughness_factor: finite(pbr.roughness_factor.0, 1.0),
            metallic_roughness_texture: info(&pbr.metallic_roughness_texture)?,
            normal_texture,
            normal_scale: finite(m.normal_texture.as_ref().map_or(1.0, |t| t.scale), 1.0),
            occlusion_texture,
            occlusion_strength: finite(m.occlusion_texture.as_ref().map_or(1.0, |t| t.strength.0), 1.0),
            emissive_factor: m.emissive_factor.0.map(|v| finite(v, 0.0)),
            emissive_texture: info(&m.emissive_texture)?,
            alpha_mode,
            double_sided: m.double_sided,
            relief,
        })
    }

    fn texture_ref(
        &self,
        material: &str,
        texture: usize,
        tex_coord: u32,
        transform: Option<TextureTransform>,
    ) -> Result<TextureRef, GltfError> {
        let bad = |cause: String| GltfError::Malformed { prim: material.to_string(), cause };
        let t = self.root.textures.get(texture).ok_or_else(|| bad(format!("names texture {texture}, which is not in the file")))?;
        let sampler = match t.sampler {
            None => Sampler::default(),
            Some(s) => {
                let s = self
                    .root
                    .samplers
                    .get(s.value())
                    .ok_or_else(|| bad(format!("texture {texture} names sampler {}, which is not in the file", s.value())))?;
                Sampler {
                    wrap_s: edge(&s.wrap_s),
                    wrap_t: edge(&s.wrap_t),
                    mag_filter: s.mag_filter.and_then(|f| if let Checked::Valid(f) = f { Some(f) } else { None }),
                    min_filter: s.min_filter.and_then(|f| if let Checked::Valid(f) = f { Some(f) } else { None }),
                }
            }
        };
        Ok(TextureRef { texture, image: t.source.value(), tex_coord, sampler, transform })
    }

    /// Decodes the image a material's texture shows: from its buffer view, a data URI, or an
    /// external file resolved against `base` (the glTF file's folder), under `limits`.
    ///
    /// # Errors
    /// [`GltfError::Texture`] naming the material and, through its source, the image file (or
    /// the embedded image) and why it cannot be loaded.
    pub fn texture_image(
        &self,
        material: &GltfMaterial,
        texture: &TextureRef,
        base: Option<&Path>,
        limits: &Limits,
    ) -> Result<TextureImage, GltfError> {
        self.image(texture.image, base, limits)
            .map_err(|source| GltfError::Texture { material: material.describe(), texture: texture.texture, source })
    }

    /// The external file image `index` is read from (its relative URI, percent-decoded, resolved
    /// against `base`); `None` for an embedded image or a bad index.
    #[must_use]
    pub fn image_path(&self, index: usize, base: Option<&Path>) -> Option<PathBuf> {
        let img = self.root.images.get(index)?;
        if img.buffer_view.is_some() {
            return None;
        }
        let uri = img.uri.as_deref().filter(|u| !u.starts_with("data:"))?;
        let rel = percent_decode(uri)?;
        Some(base.map_or_else(|| PathBuf::from(&rel), |b| b.join(&rel)))
    }

    fn image(&self, index: usize, base: Option<&Path>, limits: &Limits) -> Result<TextureImage, TextureError> {
        let img = self
            .root
            .images
            .get(index)
            .ok_or_else(|| TextureError::Malformed { cause: format!("image {index} is not in the file") })?;
        let embedded = |cause: String| TextureError::Embedded { image: index, cause };
        if let Some(view) = img.buffer_view {
            let v = self.root.buffer_views.get(view.value()).ok_or_else(|| embedded(format!("no buffer view {}", view.value())))?;
            let buffer = self.buffers.get(v.buffer.value()).ok_or_else(|| embedded("its buffer is not loaded".into()))?;
            let start = v.byte_offset.map_or(0, |o| o.0) as usize;
            let bytes = usize::try_from(v.byte_length.0)
                .ok()
                .and_then(|len| buffer.get(start..start.checked_add(len)?))
                .ok_or_else(|| embedded("its buffer view reads past its buffer".into()))?;
            return decode_rgba8(bytes, limits).map_err(embedded);
        }
        let uri = img.uri.as_deref().ok_or_else(|| TextureError::Malformed { cause: format!("image {index} has neither a URI nor a buffer view") })?;
        if let Some(rest) = uri.strip_prefix("data:") {
            let data = rest.split_once(";base64,").map(|(_, d)| d).ok_or_else(|| embedded("its data URI is not base64".into()))?;
            let bytes = base64_decode(data).ok_or_else(|| embedded("its data URI is not valid base64".into()))?;
            return decode_rgba8(&bytes, limits).map_err(embedded);
        }
        let path = self
            .image_path(index, base)
            .ok_or_else(|| TextureError::Malformed { cause: format!("image {index}: its URI is not UTF-8 once percent-decoded") })?;
        let bytes = std::fs::read(&path).map_err(|source| TextureError::File(IoError::read(&path, source)))?;
        decode_rgba8(&bytes, limits).map_err(|cause| TextureError::File(IoError::Decode { path, cause }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_the_writer() {
        for len in 0..10u8 {
            let data: Vec<u8> = (0..len).map(|i| i.wrapping_mul(37).wrapping_add(5)).collect();
            assert_eq!(base64_decode(&super::super::write::base64(&data)).as_deref(), Some(&data[..]));
        }
        assert_eq!(base64_decode("a"), None);
        assert_eq!(base64_decode("a*=="), None);
    }

    #[test]
    fn texture_transform_is_translation_rotation_scale() {
        let t = TextureTransform { offset: [0.5, 0.25], rotation: std::f32::consts::FRAC_PI_2, scale: [2.0, 3.0], tex_coord: None };
        // Scale (1, 1) -> (2, 3); the extension's rotation matrix [c s; -s c] at 90 degrees sends
        // (2, 3) to (3, -2); then the offset.
        let [u, v] = t.apply([1.0, 1.0]);
        assert!((u - 3.5).abs() < 1e-6 && (v + 1.75).abs() < 1e-6, "{u} {v}");
    }

    use ::gltf::json::texture::WrappingMode;
    use relief_tangent::shapes;

    use crate::gltf::{ImageSource, PrimitiveSpec};

    fn info(texture: usize, tex_coord: u32) -> json::texture::Info {
        json::texture::Info { index: json::Index::new(texture as u32), tex_coord, extensions: None, extras: Default::default() }
    }

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("relief-io-material-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// A plane with one material that sets every field to a value other than its default.
    fn full_material() -> GltfFile {
        let mesh = shapes::plane(1, 1);
        let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&mesh) }]);
        // Row 0 (v = 0) red then green; row 1 blue then white.
        let texels = vec![[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255], [255, 255, 255, 128]];
        let color = f
            .add_texture(ImageSource::Embedded { width: 2, height: 2, texels }, Some((WrappingMode::ClampToEdge, WrappingMode::MirroredRepeat)))
            .unwrap();
        let normal = f.add_texture(ImageSource::Embedded { width: 1, height: 1, texels: vec![[128, 128, 255, 255]] }, None).unwrap();
        let mut base = info(color, 0);
        base.extensions = Some(json::extensions::texture::Info {
            texture_transform: Some(json::extensions::texture::TextureTransform {
                offset: json::extensions::texture::TextureTransformOffset([0.25, 0.5]),
                rotation: json::extensions::texture::TextureTransformRotation(0.3),
                scale: json::extensions::texture::TextureTransformScale([2.0, 4.0]),
                tex_coord: Some(1),
                extras: Default::default(),
            }),
            others: Default::default(),
        });
        let mut normal_ext = json::extensions::material::NormalTexture::default();
        normal_ext.others.insert(
            "KHR_texture_transform".into(),
            json::deserialize::from_str(r#"{"offset":[0.5,0.0],"rotation":1.5,"scale":[3.0,3.0]}"#).unwrap(),
        );
        let m = f.add_material(json::Material {
            name: Some("full".into()),
            alpha_cutoff: Some(json::material::AlphaCutoff(0.3)),
            alpha_mode: Checked::Valid(json::material::AlphaMode::Mask),
            double_sided: true,
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor([0.5, 0.25, 1.0, 0.75]),
                base_color_texture: Some(base),
                metallic_factor: json::material::StrengthFactor(0.2),
                roughness_factor: json::material::StrengthFactor(0.7),
                metallic_roughness_texture: Some(info(normal, 0)),
                ..Default::default()
            },
            normal_texture: Some(json::material::NormalTexture {
                index: json::Index::new(normal as u32),
                scale: 0.5,
                tex_coord: 1,
                extensions: Some(normal_ext),
                extras: Default::default(),
            }),
            occlusion_texture: Some(json::material::OcclusionTexture {
                index: json::Index::new(normal as u32),
                strength: json::material::StrengthFactor(0.3),
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            emissive_texture: Some(info(color, 0)),
            emissive_factor: json::material::EmissiveFactor([1.0, 0.5, 0.0]),
            ..Default::default()
        });
        f.set_material(0, 0, Some(m));
        f.json_mut().extensions_used = vec!["KHR_texture_transform".into(), "KHR_materials_clearcoat".into(), "KHR_materials_clearcoat".into()];
        f
    }

    #[test]
    fn every_material_field_survives_a_glb() {
        let bytes = full_material().to_bytes(true).unwrap();
        let f = GltfFile::from_slice(&bytes, None).unwrap();
        let m = f.primitive_material(0, 0).unwrap();
        assert_eq!(m.describe(), format!("material {} (\"full\")", m.index.unwrap()));
        assert_eq!(m.base_color_factor, [0.5, 0.25, 1.0, 0.75]);
        assert_eq!((m.metallic_factor, m.roughness_factor), (0.2, 0.7));
        assert_eq!(m.alpha_mode, AlphaMode::Mask { cutoff: 0.3 });
        assert!(m.double_sided);
        assert_eq!(m.emissive_factor, [1.0, 0.5, 0.0]);
        assert_eq!((m.normal_scale, m.occlusion_strength), (0.5, 0.3));
        let base = m.base_color_texture.as_ref().unwrap();
        assert_eq!((base.sampler.wrap_s, base.sampler.wrap_t), (Edge::Clamp, Edge::Mirror));
        assert_eq!(base.transform, Some(TextureTransform { offset: [0.25, 0.5], rotation: 0.3, scale: [2.0, 4.0], tex_coord: Some(1) }));
        assert_eq!((base.tex_coord, base.uv_set()), (0, 1));
        let normal = m.normal_texture.as_ref().unwrap();
        assert_eq!(normal.transform, Some(TextureTransform { offset: [0.5, 0.0], rotation: 1.5, scale: [3.0, 3.0], tex_coord: None }));
        assert_eq!((normal.uv_set(), normal.sampler), (1, Sampler::default()));
        assert!(m.occlusion_texture.is_some() && m.metallic_roughness_texture.is_some() && m.emissive_texture.is_some());
        assert_eq!(f.unsupported_extensions(), ["KHR_materials_clearcoat"]);
        assert!(!f.primitive_has_colors(0, 0));
        // The embedded image decodes with row 0 at v = 0, bytes as stored (sRGB untouched).
        let img = f.texture_image(&m, base, None, &Limits::default()).unwrap();
        assert_eq!((img.width, img.height), (2, 2));
        assert_eq!(img.texels, [[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255], [255, 255, 255, 128]]);
    }

    #[test]
    fn relief_extras_survive_a_glb_and_bad_ones_name_the_material() {
        let mesh = shapes::plane(1, 1);
        let with = |extras: &str| {
            let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&mesh) }]);
            let raw = json::extras::RawValue::from_string(extras.to_string()).unwrap();
            let m = f.add_material(json::Material { name: Some("brick".into()), extras: Some(raw), ..Default::default() });
            f.set_material(0, 0, Some(m));
            GltfFile::from_slice(&f.to_bytes(true).unwrap(), None).unwrap().primitive_material(0, 0)
        };
        let m = with(r#"{"relief": {"height_map": "h%20x.png", "amplitude": 0.02, "depth": true, "later": 1}, "other": 2}"#).unwrap();
        assert_eq!(m.relief, Some(ReliefExtras { height_map: Some("h x.png".into()), amplitude: Some(0.02), depth: true }));
        assert_eq!(with(r#"{"author": "someone"}"#).unwrap().relief, None);
        for bad in [r#"{"relief": 3}"#, r#"{"relief": {"height_map": 4}}"#, r#"{"relief": {"amplitude": -1}}"#, r#"{"relief": {"depth": "yes"}}"#] {
            let e = with(bad).unwrap_err().to_string();
            assert!(e.contains("material") && e.contains("\"brick\"") && e.contains("extras.relief"), "{bad}: {e}");
        }
    }

    #[test]
    fn no_material_is_the_default_one() {
        let mesh = shapes::plane(1, 1);
        let f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&mesh) }]);
        let m = f.primitive_material(0, 0).unwrap();
        assert_eq!(m, GltfMaterial::default());
        assert_eq!(m.describe(), "the default material");
        assert!(f.primitive_material(0, 1).is_err());
    }

    #[test]
    fn external_images_load_and_a_missing_one_names_file_and_material() {
        let d = dir("external");
        let mesh = shapes::plane(1, 1);
        let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&mesh) }]);
        let png = crate::gltf::encode_png(1, 2, &[[10, 20, 30, 255], [40, 50, 60, 255]]).unwrap();
        std::fs::write(d.join("tex a.png"), png).unwrap();
        let there = f.add_texture(ImageSource::Uri("tex%20a.png".into()), None).unwrap();
        let missing = f.add_texture(ImageSource::Uri("missing.png".into()), None).unwrap();
        let corrupt = f.add_texture(ImageSource::DataUri(b"not an image".to_vec()), None).unwrap();
        let pbr = |t| json::material::PbrMetallicRoughness { base_color_texture: Some(info(t, 0)), ..Default::default() };
        let materials: Vec<usize> = [(there, "there"), (missing, "lost"), (corrupt, "broken")]
            .into_iter()
            .map(|(t, name)| f.add_material(json::Material { name: Some(name.into()), pbr_metallic_roughness: pbr(t), ..Default::default() }))
            .collect();
        f.write(&d.join("m.gltf")).unwrap();
        let f = GltfFile::read(&d.join("m.gltf")).unwrap();
        let load = |k: usize| {
            let mut g = f.clone();
            g.set_material(0, 0, Some(materials[k]));
            let m = g.primitive_material(0, 0).unwrap();
            g.texture_image(&m, m.base_color_texture.as_ref().unwrap(), Some(&d), &Limits::default())
        };
        let img = load(0).unwrap();
        assert_eq!(img.texels, [[10, 20, 30, 255], [40, 50, 60, 255]]);
        let e = load(1).unwrap_err();
        let line = chain(&e);
        assert!(matches!(&e, GltfError::Texture { source: TextureError::File(IoError::Io { path, .. }), .. } if path.ends_with("missing.png")));
        let head = format!("material {} (\"lost\"): texture {missing} cannot be loaded: ", materials[1]);
        assert!(line.starts_with(&head) && line.contains("missing.png"), "{line}");
        let e = load(2).unwrap_err();
        assert!(matches!(&e, GltfError::Texture { source: TextureError::Embedded { .. }, .. }), "{}", chain(&e));
        assert!(chain(&e).starts_with(&format!("material {} (\"broken\")", materials[2])), "{}", chain(&e));
        std::fs::remove_dir_all(&d).ok();
    }

    fn chain(e: &dyn std::error::Error) -> String {
        let mut s = e.to_string();
        let mut c = e.source();
        while let Some(x) = c {
            s = format!("{s}: {x}");
            c = x.source();
        }
        s
    }
}
