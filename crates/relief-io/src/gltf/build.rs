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
    /// Give it a material with a normal texture (image `normal.png`, UV set 0).
    pub normal_texture: bool,
    /// How to store the indices.
    pub indices: IndexFormat,
    /// Write `NORMAL`.
    pub normals: bool,
    /// Write `TEXCOORD_0`.
    pub uvs: bool,
}

impl<'a> PrimitiveSpec<'a> {
    /// A normal-mapped primitive with normals, UVs and 32-bit indices.
    pub fn new(mesh: &'a Mesh) -> Self {
        Self { mesh, normal_texture: true, indices: IndexFormat::U32, normals: true, uvs: true }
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
        let material = root.push(json::Material {
            normal_texture: Some(json::material::NormalTexture {
                index: texture,
                scale: 1.0,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            ..Default::default()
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
                material: spec.normal_texture.then_some(material),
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
