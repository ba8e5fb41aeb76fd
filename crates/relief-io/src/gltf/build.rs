//! Building documents: relief's meshes as a glTF document ([`GltfFile::from_primitives`]), and
//! the accessor appender the tangent stage shares.

use ::gltf::json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::validation::{Checked, USize64};
use relief_tangent::Mesh;

use super::GltfFile;

/// How [`GltfFile::from_primitives`] stores a primitive's indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IndexFormat {
    /// No index accessor: every corner is its own vertex.
    None,
    /// Unsigned 16-bit indices.
    U16,
    /// Unsigned 32-bit indices.
    #[default]
    U32,
}

/// One primitive for [`GltfFile::from_primitives`].
#[derive(Debug, Clone, Copy)]
pub struct PrimitiveSpec<'a> {
    /// The mesh (relief's UV convention; quads are split as MikkTSpace splits them).
    pub mesh: &'a Mesh,
    /// Give it a material with a normal texture (image `normal.png`, UV set 0); a document none of
    /// whose primitives asks for it has no material, texture or image.
    pub normal_texture: bool,
    /// How to store the indices.
    pub indices: IndexFormat,
    /// Write `NORMAL`.
    pub normals: bool,
    /// Write `TEXCOORD_0`.
    pub uvs: bool,
    /// Write these as `TANGENT` (one per vertex of `mesh`, glTF's convention: the bitangent
    /// `cross(normal, xyz) * w` points up the image, relief's `+v`); written only with `normals`
    /// and when there is one per vertex.
    pub tangents: Option<&'a [[f32; 4]]>,
}

impl<'a> PrimitiveSpec<'a> {
    /// A normal-mapped primitive with normals, UVs and 32-bit indices.
    pub fn new(mesh: &'a Mesh) -> Self {
        Self { mesh, normal_texture: true, indices: IndexFormat::U32, normals: true, uvs: true, tangents: None }
    }
}

impl GltfFile {
    /// A document with one node and one mesh holding `prims` (UVs converted to glTF's
    /// `v = 1 - v`): for tests, demos and handing relief's shapes to other tools.
    pub fn from_primitives(prims: &[PrimitiveSpec]) -> Self {
        let mut root = json::Root {
            asset: json::Asset { generator: Some("relief".into()), ..Default::default() },
            ..Default::default()
        };
        let mut f = GltfFile { root: json::Root::default(), buffers: vec![Vec::new()] };
        let buffer = json::Index::new(0);
        let mut bin = Vec::new();
        // The shared normal-mapped material, only when some primitive uses it (so that indices
        // of textures and materials a caller adds to a plain file start at 0).
        let material = prims.iter().any(|p| p.normal_texture).then(|| {
            let image = root.push(json::Image {
                buffer_view: None,
                mime_type: None,
                name: None,
                uri: Some("normal.png".into()),
                extensions: None,
                extras: Default::default(),
            });
            let texture = root.push(json::Texture {
                name: None,
                sampler: None,
                source: image,
                extensions: None,
                extras: Default::default(),
            });
            root.push(json::Material {
                normal_texture: Some(json::material::NormalTexture {
                    index: texture,
                    scale: 1.0,
                    tex_coord: 0,
                    extensions: None,
                    extras: Default::default(),
                }),
                ..Default::default()
            })
        });
        f.root = root;
        let mut primitives = Vec::new();
        for spec in prims {
            let m = spec.mesh;
            let tris = m.triangulated();
            let corners: Vec<u32> = match spec.indices {
                IndexFormat::None => tris.clone(),
                _ => (0..m.positions.len() as u32).collect(),
            };
            let f32s = |xs: &mut Vec<u8>, v: &[f32]| v.iter().for_each(|x| xs.extend_from_slice(&x.to_le_bytes()));
            let mut attributes = std::collections::BTreeMap::new();
            let mut pb = Vec::new();
            corners.iter().for_each(|&i| f32s(&mut pb, &m.positions[i as usize]));
            let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            for &i in &corners {
                for k in 0..3 {
                    lo[k] = lo[k].min(m.positions[i as usize][k]);
                    hi[k] = hi[k].max(m.positions[i as usize][k]);
                }
            }
            let pa = f.push_accessor(&mut bin, buffer, pb, corners.len(), ComponentType::F32, Type::Vec3, false, Some(34962));
            if !corners.is_empty() {
                f.root.accessors[pa.value()].min = Some(json::serialize::to_value(lo).unwrap_or_default());
                f.root.accessors[pa.value()].max = Some(json::serialize::to_value(hi).unwrap_or_default());
            }
            attributes.insert(Checked::Valid(json::mesh::Semantic::Positions), pa);
            if spec.normals {
                let mut nb = Vec::new();
                corners.iter().for_each(|&i| f32s(&mut nb, &m.normals[i as usize]));
                let na = f.push_accessor(&mut bin, buffer, nb, corners.len(), ComponentType::F32, Type::Vec3, false, Some(34962));
                attributes.insert(Checked::Valid(json::mesh::Semantic::Normals), na);
            }
            if let Some(t) = spec.tangents.filter(|t| spec.normals && t.len() == m.positions.len()) {
                let mut tb = Vec::new();
                corners.iter().for_each(|&i| f32s(&mut tb, &t[i as usize]));
                let ta = f.push_accessor(&mut bin, buffer, tb, corners.len(), ComponentType::F32, Type::Vec4, false, Some(34962));
                attributes.insert(Checked::Valid(json::mesh::Semantic::Tangents), ta);
            }
            if spec.uvs {
                let mut ub = Vec::new();
                corners.iter().for_each(|&i| {
                    let uv = m.uvs[i as usize];
                    f32s(&mut ub, &[uv[0], 1.0 - uv[1]])
                });
                let ua = f.push_accessor(&mut bin, buffer, ub, corners.len(), ComponentType::F32, Type::Vec2, false, Some(34962));
                attributes.insert(Checked::Valid(json::mesh::Semantic::TexCoords(0)), ua);
            }
            let indices = match spec.indices {
                IndexFormat::None => None,
                IndexFormat::U16 => {
                    let b = tris.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect();
                    Some(f.push_accessor(&mut bin, buffer, b, tris.len(), ComponentType::U16, Type::Scalar, false, Some(34963)))
                }
                IndexFormat::U32 => {
                    let b = tris.iter().flat_map(|&i| i.to_le_bytes()).collect();
                    Some(f.push_accessor(&mut bin, buffer, b, tris.len(), ComponentType::U32, Type::Scalar, false, Some(34963)))
                }
            };
            primitives.push(json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices,
                material: material.filter(|_| spec.normal_texture),
                mode: Checked::Valid(json::mesh::Mode::Triangles),
                targets: None,
            });
        }
        let mesh = f.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some("relief".into()),
            primitives,
            weights: None,
        });
        let node = f.root.push(json::Node { mesh: Some(mesh), ..Default::default() });
        let scene = f.root.push(json::Scene {
            extensions: None,
            extras: Default::default(),
            name: None,
            nodes: vec![node],
        });
        f.root.scene = Some(scene);
        f.root.buffers.push(json::Buffer {
            byte_length: USize64(bin.len() as u64),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        f.buffers[0] = bin;
        f
    }

    /// Appends packed elements (padded to 4-byte strides, as glTF wants for vertex attributes) as
    /// a new view and accessor.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn push_accessor(
        &mut self,
        bin: &mut Vec<u8>,
        buffer: json::Index<json::Buffer>,
        bytes: Vec<u8>,
        count: usize,
        comp: ComponentType,
        ty: Type,
        normalized: bool,
        target: Option<u32>,
    ) -> json::Index<json::Accessor> {
        let elem = comp.size() * ty.multiplicity();
        let is_index = target == Some(34963);
        let stride = if is_index { elem } else { elem.div_ceil(4) * 4 };
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let offset = bin.len();
        if stride == elem {
            bin.extend_from_slice(&bytes);
        } else {
            for e in bytes.chunks_exact(elem) {
                bin.extend_from_slice(e);
                bin.extend(std::iter::repeat_n(0u8, stride - elem));
            }
        }
        let view = json::buffer::View {
            buffer,
            byte_length: USize64((bin.len() - offset) as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: (stride != elem).then_some(json::buffer::Stride(stride)),
            name: None,
            target: target.map(|t| {
                Checked::Valid(if t == 34963 { json::buffer::Target::ElementArrayBuffer } else { json::buffer::Target::ArrayBuffer })
            }),
            extensions: None,
            extras: Default::default(),
        };
        let view = self.root.push(view);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Checked::Valid(GenericComponentType(comp)),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(ty),
            min: None,
            max: None,
            name: None,
            normalized,
            sparse: None,
        })
    }
}

/// Where an image added by [`GltfFile::add_texture`] is stored.
#[derive(Debug, Clone, PartialEq)]
pub enum ImageSource {
    /// RGBA8 texels (row-major, row 0 at `v = 0`, relief's convention), written as a PNG into a
    /// buffer view of the file.
    Embedded {
        /// Width in texels.
        width: u32,
        /// Height in texels.
        height: u32,
        /// The texels.
        texels: Vec<[u8; 4]>,
    },
    /// Encoded image bytes (PNG or JPEG, or anything at all, to test a corrupt image) as a
    /// base64 data URI.
    DataUri(Vec<u8>),
    /// An external file, the URI as written (relative to the glTF file's folder).
    Uri(String),
}

/// `texels` (row 0 at `v = 0`) as PNG bytes, rows flipped to the image's top-first order.
///
/// # Errors
/// [`IoError::Decode`](crate::IoError::Decode) naming `(generated image)` when the texel count is not `width * height`.
pub fn encode_png(width: u32, height: u32, texels: &[[u8; 4]]) -> Result<Vec<u8>, crate::IoError> {
    let bad = |cause: String| crate::IoError::Decode { path: "(generated image)".into(), cause };
    if width == 0 || u64::from(width) * u64::from(height) != texels.len() as u64 {
        return Err(bad(format!("{width}x{height} needs {} texels, got {}", u64::from(width) * u64::from(height), texels.len())));
    }
    let rows: Vec<u8> = texels.chunks_exact(width as usize).rev().flatten().flatten().copied().collect();
    let img = image::RgbaImage::from_raw(width, height, rows).ok_or_else(|| bad("the texels do not fill the image".into()))?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).map_err(|e| bad(e.to_string()))?;
    Ok(out.into_inner())
}

impl GltfFile {
    /// The document, to change (tests and tools that build files: add materials, extensions...).
    /// Indices into buffers must stay valid; [`GltfFile::write`] does not check them again.
    pub fn json_mut(&mut self) -> &mut json::Root {
        &mut self.root
    }

    /// Adds an image and a texture showing it (with a new sampler when `sampler` is given:
    /// `(wrapS, wrapT)` as glTF's wrapping modes), and returns the texture's index.
    ///
    /// # Errors
    /// As [`encode_png`], for an embedded image.
    pub fn add_texture(
        &mut self,
        image: ImageSource,
        sampler: Option<(json::texture::WrappingMode, json::texture::WrappingMode)>,
    ) -> Result<usize, crate::IoError> {
        let (uri, buffer_view, mime_type) = match image {
            ImageSource::Uri(u) => (Some(u), None, None),
            ImageSource::DataUri(bytes) => (Some(format!("data:image/png;base64,{}", super::write::base64(&bytes))), None, None),
            ImageSource::Embedded { width, height, texels } => {
                let png = encode_png(width, height, &texels)?;
                if self.buffers.is_empty() {
                    self.buffers.push(Vec::new());
                    self.root.buffers.push(json::Buffer {
                        byte_length: USize64(0),
                        name: None,
                        uri: None,
                        extensions: None,
                        extras: Default::default(),
                    });
                }
                let bin = &mut self.buffers[0];
                while !bin.len().is_multiple_of(4) {
                    bin.push(0);
                }
                let offset = bin.len();
                bin.extend_from_slice(&png);
                let len = bin.len() as u64;
                self.root.buffers[0].byte_length = USize64(len);
                let view = self.root.push(json::buffer::View {
                    buffer: json::Index::new(0),
                    byte_length: USize64(png.len() as u64),
                    byte_offset: Some(USize64(offset as u64)),
                    byte_stride: None,
                    name: None,
                    target: None,
                    extensions: None,
                    extras: Default::default(),
                });
                (None, Some(view), Some(json::image::MimeType("image/png".into())))
            }
        };
        let source = self.root.push(json::Image { buffer_view, mime_type, name: None, uri, extensions: None, extras: Default::default() });
        let sampler = sampler.map(|(s, t)| {
            self.root.push(json::texture::Sampler {
                mag_filter: None,
                min_filter: None,
                name: None,
                wrap_s: Checked::Valid(s),
                wrap_t: Checked::Valid(t),
                extensions: None,
                extras: Default::default(),
            })
        });
        let texture = self.root.push(json::Texture { name: None, sampler, source, extensions: None, extras: Default::default() });
        Ok(texture.value())
    }

    /// Adds `COLOR_0` to a primitive: one linear colour per vertex of the file (its `POSITION`
    /// count), stored as `comp` (`F32`, or normalised `U8` / `U16`), `VEC4` with `rgba`, else
    /// `VEC3` (alpha dropped). Does nothing where there is no such primitive.
    pub fn add_colors(&mut self, mesh: usize, primitive: usize, colors: &[[f32; 4]], comp: ComponentType, rgba: bool) {
        let n = if rgba { 4 } else { 3 };
        let mut bytes = Vec::new();
        for c in colors {
            for &x in &c[..n] {
                match comp {
                    ComponentType::U8 => bytes.push((x.clamp(0.0, 1.0) * 255.0).round() as u8),
                    ComponentType::U16 => bytes.extend_from_slice(&((x.clamp(0.0, 1.0) * 65535.0).round() as u16).to_le_bytes()),
                    _ => bytes.extend_from_slice(&x.to_le_bytes()),
                }
            }
        }
        let comp = if matches!(comp, ComponentType::U8 | ComponentType::U16) { comp } else { ComponentType::F32 };
        let ty = if rgba { Type::Vec4 } else { Type::Vec3 };
        self.add_attribute(mesh, primitive, json::mesh::Semantic::Colors(0), bytes, colors.len(), comp, ty, comp != ComponentType::F32);
    }

    /// Adds (or replaces) `TEXCOORD_<set>` of a primitive: one UV per vertex of the file, given
    /// in relief's convention (`v` up) and stored as glTF's (`1 - v`), as floats. Does nothing
    /// where there is no such primitive.
    pub fn add_uvs(&mut self, mesh: usize, primitive: usize, set: u32, uvs: &[[f32; 2]]) {
        let bytes = uvs.iter().flat_map(|uv| [uv[0], 1.0 - uv[1]]).flat_map(f32::to_le_bytes).collect();
        self.add_attribute(mesh, primitive, json::mesh::Semantic::TexCoords(set), bytes, uvs.len(), ComponentType::F32, Type::Vec2, false);
    }

    #[allow(clippy::too_many_arguments)]
    fn add_attribute(
        &mut self,
        mesh: usize,
        primitive: usize,
        semantic: json::mesh::Semantic,
        bytes: Vec<u8>,
        count: usize,
        comp: ComponentType,
        ty: Type,
        normalized: bool,
    ) {
        if self.root.meshes.get(mesh).and_then(|m| m.primitives.get(primitive)).is_none() {
            return;
        }
        if self.buffers.is_empty() {
            self.buffers.push(Vec::new());
            self.root.buffers.push(json::Buffer { byte_length: USize64(0), name: None, uri: None, extensions: None, extras: Default::default() });
        }
        let mut bin = std::mem::take(&mut self.buffers[0]);
        let acc = self.push_accessor(&mut bin, json::Index::new(0), bytes, count, comp, ty, normalized, Some(34962));
        self.root.buffers[0].byte_length = USize64(bin.len() as u64);
        self.buffers[0] = bin;
        self.root.meshes[mesh].primitives[primitive].attributes.insert(Checked::Valid(semantic), acc);
    }

    /// Adds a material and returns its index.
    pub fn add_material(&mut self, material: json::Material) -> usize {
        self.root.push(material).value()
    }

    /// Sets the `extras` of material `material` to `value` (glTF's place for application data
    /// the format has no slot for; readers keep or ignore it). Does nothing where there is no
    /// such material.
    ///
    /// # Errors
    /// [`GltfError::Encode`](crate::gltf::GltfError::Encode) (with no path) when `value` cannot
    /// be serialised.
    pub fn set_material_extras(&mut self, material: usize, value: &json::Value) -> Result<(), crate::gltf::GltfError> {
        let encode = |e| crate::gltf::GltfError::Encode { path: None, source: super::EncodeError::Json(e) };
        let raw = json::serialize::to_string(value).and_then(json::extras::RawValue::from_string).map_err(encode)?;
        if let Some(m) = self.root.materials.get_mut(material) {
            m.extras = Some(raw);
        }
        Ok(())
    }

    /// Draws primitive `primitive` of mesh `mesh` with material `material` (`None`: glTF's
    /// default material). Does nothing where there is no such primitive.
    pub fn set_material(&mut self, mesh: usize, primitive: usize, material: Option<usize>) {
        if let Some(p) = self.root.meshes.get_mut(mesh).and_then(|m| m.primitives.get_mut(primitive)) {
            p.material = material.map(|m| json::Index::new(m as u32));
        }
    }
}

#[cfg(test)]
mod extras_tests {
    use super::*;

    #[test]
    fn material_extras_are_written_and_read_back() {
        let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&relief_tangent::shapes::plane(1, 1)) }]);
        let m = f.add_material(json::Material::default());
        let value: json::Value = json::deserialize::from_str(r#"{"relief": {"files": [{"file": "height.png", "amplitude": 0.05}]}}"#).unwrap();
        f.set_material_extras(m, &value).unwrap();
        // No such material: nothing happens.
        f.set_material_extras(7, &value).unwrap();
        let back = GltfFile::from_slice(&f.to_bytes(true).unwrap(), None).unwrap();
        let raw = back.json().materials[0].extras.as_ref().expect("extras");
        assert_eq!(json::deserialize::from_str::<json::Value>(raw.get()).unwrap(), value);
        assert_eq!(back.json().materials.len(), 1);
    }
}
