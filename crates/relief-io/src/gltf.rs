//! glTF 2.0 in and out: read meshes (glTF or GLB) for tangent generation, write them back with
//! `TANGENT` added.
//!
//! # Conventions
//! * **UVs.** glTF puts the UV origin at the image's top-left; relief's v grows up the picture.
//!   Reading converts `v = 1 - v_gltf`, so MikkTSpace runs in its own convention and the written
//!   `w` satisfies glTF's rule `bitangent = cross(normal, tangent.xyz) * w` with the bitangent
//!   pointing the way the normal map's green channel does (up the image). A quad in the XY plane
//!   facing +Z, with u along +X and v_gltf growing along -Y, gets TANGENT (1, 0, 0, 1).
//! * **Missing normals.** As the glTF spec says, a primitive without `NORMAL` gets flat normals
//!   (its vertices are split per triangle, and the flat `NORMAL` is written so every reader sees
//!   the normals the tangents were made for) and any supplied `TANGENT` is ignored.
//! * **UV set.** Tangents follow the UV set of the primitive's normal texture (`texCoord`,
//!   usually `TEXCOORD_0`).
//!
//! # Writing
//! [`GltfFile::write`] writes `.glb` (one BIN chunk) or `.gltf` (its one buffer embedded as a
//! base64 data URI, so the write is a single atomic file). Every buffer of the input is kept, so
//! images, animations and skins stored in buffers survive; nodes, materials, textures, other
//! attributes and extensions the `gltf` crate knows are kept as they were. Where a primitive's
//! vertices are split, every one of its attributes (and morph target) is split the same way into
//! new accessors. Relative image URIs are written unchanged: keep the output beside the input's
//! images.

use std::path::{Path, PathBuf};

use ::gltf::json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::validation::{Checked, USize64};
use relief_tangent::{Faces, Method, Mesh, TangentError};

use crate::{IoError, write_atomic};

/// The most bytes one accessor may decode to (4 GiB); a larger claim is refused as malformed
/// before anything is allocated.
const MAX_ACCESSOR_BYTES: usize = 1 << 32;

/// Why a glTF file could not be read, converted or written.
#[derive(Debug, thiserror::Error)]
pub enum GltfError {
    /// The file could not be read or written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// The file is not valid glTF (or one of its buffers cannot be loaded).
    #[error("{}: not a valid glTF/GLB file: {cause}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        cause: String,
    },
    /// A primitive's data is malformed (accessor out of its buffer, wrong type...).
    #[error("{prim}: {cause}")]
    Malformed {
        /// The primitive, as `mesh M ("name") primitive P`.
        prim: String,
        /// What is wrong.
        cause: String,
    },
    /// A primitive chosen for tangents has no UVs.
    #[error("{prim}: has no TEXCOORD_{set}; tangents need UVs")]
    NoUvs {
        /// The primitive.
        prim: String,
        /// The UV set looked for.
        set: u32,
    },
    /// Tangent generation refused the primitive (NaN or infinite data, bad indices).
    #[error("{prim}: {source}")]
    Tangent {
        /// The primitive.
        prim: String,
        /// The cause.
        source: TangentError,
    },
    /// The output's extension is neither `.gltf` nor `.glb`.
    #[error("{}: unknown output format (use .gltf or .glb)", path.display())]
    UnknownExtension {
        /// The output.
        path: PathBuf,
    },
}

/// What to do with each primitive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TangentOptions {
    /// The tangent algorithm.
    pub method: Method,
    /// Keep a primitive's own `TANGENT` where it has one (and has `NORMAL`).
    pub keep_existing: bool,
    /// Give every triangle primitive tangents, not only those whose material has a normal texture.
    pub all_primitives: bool,
}

/// What happened to one primitive.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PrimitiveAction {
    /// Tangents were generated and written.
    Generated,
    /// The primitive kept its own tangents (`keep_existing`).
    KeptExisting,
    /// Left as it was, with the reason.
    Skipped(&'static str),
}

/// One line of the report [`GltfFile::add_tangents`] returns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrimitiveReport {
    /// Mesh index.
    pub mesh: usize,
    /// Primitive index within the mesh.
    pub primitive: usize,
    /// The mesh's name, if any.
    pub name: Option<String>,
    /// Vertices before.
    pub vertices_before: usize,
    /// Vertices after splitting.
    pub vertices_after: usize,
    /// Face corners that got the fallback tangent.
    pub fallback_corners: usize,
    /// What was done.
    pub action: PrimitiveAction,
}

/// A glTF document with its buffers loaded, ready to be changed and written.
#[derive(Debug, Clone)]
pub struct GltfFile {
    root: json::Root,
    buffers: Vec<Vec<u8>>,
}

/// An accessor's elements, unpacked: `count` elements of `size` bytes each.
struct Raw {
    bytes: Vec<u8>,
    size: usize,
    count: usize,
    comp: ComponentType,
    n: usize,
    normalized: bool,
}

impl Raw {
    /// Component `c` of element `i`, as f32 (normalised integers mapped as glTF says).
    fn get(&self, i: usize, c: usize) -> f32 {
        let o = i * self.size + c * self.comp.size();
        let b = &self.bytes[o..o + self.comp.size()];
        let (v, max) = match self.comp {
            ComponentType::F32 => return f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            ComponentType::U8 => (b[0] as f32, 255.0),
            ComponentType::I8 => ((b[0] as i8) as f32, 127.0),
            ComponentType::U16 => (u16::from_le_bytes([b[0], b[1]]) as f32, 65535.0),
            ComponentType::I16 => (i16::from_le_bytes([b[0], b[1]]) as f32, 32767.0),
            ComponentType::U32 => (u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32, 1.0),
        };
        if self.normalized { (v / max).max(-1.0) } else { v }
    }
    fn index(&self, i: usize) -> u32 {
        let o = i * self.size;
        let b = &self.bytes[o..];
        match self.comp {
            ComponentType::U8 | ComponentType::I8 => b[0] as u32,
            ComponentType::U16 | ComponentType::I16 => u16::from_le_bytes([b[0], b[1]]) as u32,
            _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        }
    }
}

fn prim_name(root: &json::Root, mesh: usize, prim: usize) -> String {
    match root.meshes.get(mesh).and_then(|m| m.name.as_deref()) {
        Some(n) => format!("mesh {mesh} (\"{n}\") primitive {prim}"),
        None => format!("mesh {mesh} primitive {prim}"),
    }
}

/// Refuses a GLB whose header declares a total length shorter than the header itself: gltf 1.4
/// subtracts the 12 header bytes from it unchecked, which panics under overflow checks (found by
/// the `gltf_tangents` fuzz target).
fn check_glb_header(bytes: &[u8]) -> Result<(), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let Some(length) = bytes.get(8..12) else {
        return Err(format!("the GLB header is cut off ({} of 12 bytes)", bytes.len()));
    };
    let length = u32::from_le_bytes([length[0], length[1], length[2], length[3]]);
    if length < 12 {
        return Err(format!("the GLB header declares a total length of {length} bytes, less than the header's 12"));
    }
    Ok(())
}

/// The document as JSON. gltf-json 1.4 leaves a scene's empty `nodes` out when it writes but
/// requires the field when it reads, so a document with an empty scene would not read back (found
/// by the `gltf_tangents` fuzz target); it is written as `[]`, as such an input had it.
fn json_bytes(root: &json::Root, pretty: bool) -> Result<Vec<u8>, String> {
    let mut v = json::serialize::to_value(root).map_err(|e| e.to_string())?;
    if let Some(scenes) = v.get_mut("scenes").and_then(json::Value::as_array_mut) {
        for scene in scenes.iter_mut().filter_map(json::Value::as_object_mut) {
            scene.entry("nodes").or_insert_with(|| json::Value::Array(Vec::new()));
        }
    }
    let bytes = if pretty { json::serialize::to_vec_pretty(&v) } else { json::serialize::to_vec(&v) };
    bytes.map_err(|e| e.to_string())
}

/// gltf 1.4's buffer import percent-decodes a relative URI and unwraps the result as UTF-8, so a
/// URI such as `%FF` panics there: refuse it first.
fn check_buffer_uris(root: &json::Root) -> Result<(), String> {
    for (k, b) in root.buffers.iter().enumerate() {
        let Some(uri) = b.uri.as_deref() else { continue };
        if uri.contains(':') {
            continue;
        }
        let bytes = uri.as_bytes();
        let hex = |c: u8| (c as char).to_digit(16);
        let mut decoded = Vec::with_capacity(bytes.len());
        let mut i = 0;
        while i < bytes.len() {
            match (bytes[i], bytes.get(i + 1).and_then(|&c| hex(c)), bytes.get(i + 2).and_then(|&c| hex(c))) {
                (b'%', Some(hi), Some(lo)) => {
                    decoded.push((hi * 16 + lo) as u8);
                    i += 3;
                }
                (c, _, _) => {
                    decoded.push(c);
                    i += 1;
                }
            }
        }
        if std::str::from_utf8(&decoded).is_err() {
            return Err(format!("buffer {k}: its URI is not UTF-8 once percent-decoded"));
        }
    }
    Ok(())
}

/// Refuses a primitive whose `POSITION` names an accessor that does not exist: gltf-json 1.4's
/// validation indexes the accessor list with it unchecked and panics (found by the
/// `gltf_tangents` fuzz target).
fn check_position_indices(root: &json::Root) -> Result<(), String> {
    let positions = json::validation::Checked::Valid(json::mesh::Semantic::Positions);
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim.attributes.get(&positions)
                && a.value() >= root.accessors.len()
            {
                return Err(format!(
                    "mesh {m} primitive {p}: POSITION names accessor {}, but there are {}",
                    a.value(),
                    root.accessors.len()
                ));
            }
        }
    }
    Ok(())
}

impl GltfFile {
    /// Reads a `.gltf` (with its external or embedded buffers) or `.glb` file.
    pub fn read(path: &Path) -> Result<Self, GltfError> {
        let bytes = std::fs::read(path)
            .map_err(|source| IoError::Io { path: path.to_path_buf(), source })?;
        let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
        Self::from_slice(&bytes, base).map_err(|cause| GltfError::Parse { path: path.to_path_buf(), cause })
    }

    /// Parses glTF or GLB bytes; external buffers are looked up relative to `base`.
    pub fn from_slice(bytes: &[u8], base: Option<&Path>) -> Result<Self, String> {
        check_glb_header(bytes)?;
        let g = ::gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| e.to_string())?;
        let root = g.document.into_json();
        check_position_indices(&root)?;
        check_buffer_uris(&root)?;
        let document = ::gltf::Document::from_json(root).map_err(|e| e.to_string())?;
        let data = ::gltf::import_buffers(&document, base, g.blob).map_err(|e| e.to_string())?;
        let buffers = data.into_iter().map(|d| d.0).collect();
        Ok(Self { root: document.into_json(), buffers })
    }

    /// The document (read-only).
    pub fn json(&self) -> &json::Root {
        &self.root
    }

    fn raw(&self, prim: &str, acc: json::Index<json::Accessor>) -> Result<Raw, GltfError> {
        let bad = |cause: String| GltfError::Malformed { prim: prim.to_string(), cause };
        let a = self.root.accessors.get(acc.value()).ok_or_else(|| bad(format!("no accessor {}", acc.value())))?;
        let (Checked::Valid(GenericComponentType(comp)), Checked::Valid(ty)) = (&a.component_type, &a.type_) else {
            return Err(bad(format!("accessor {} has an invalid type", acc.value())));
        };
        let (comp, n) = (*comp, ty.multiplicity());
        let size = comp.size() * n;
        let count = a.count.0 as usize;
        // A file's claimed count must not decide how much memory is taken: cap accessors with no
        // buffer view (all zeros), and check views against their real length before copying.
        let total = count
            .checked_mul(size)
            .filter(|&t| t <= MAX_ACCESSOR_BYTES)
            .ok_or_else(|| bad(format!("accessor {} claims {count} elements, too many", acc.value())))?;
        let mut bytes;
        let view_slice = |view: json::Index<json::buffer::View>, offset: u64, elem: usize, count: usize| -> Result<(Vec<u8>, usize), GltfError> {
            let v = self.root.buffer_views.get(view.value()).ok_or_else(|| bad(format!("no buffer view {}", view.value())))?;
            let buf = self.buffers.get(v.buffer.value()).ok_or_else(|| bad(format!("no buffer {}", v.buffer.value())))?;
            let start = v.byte_offset.map_or(0, |o| o.0) as usize;
            let len = v.byte_length.0 as usize;
            let data = buf.get(start..start.saturating_add(len)).ok_or_else(|| bad(format!("buffer view {} lies outside its buffer", view.value())))?;
            let stride = v.byte_stride.map_or(elem, |s| s.0);
            let past = || bad(format!("accessor {} reads past its buffer view", acc.value()));
            if count > 0 {
                let end = (count - 1)
                    .checked_mul(stride)
                    .and_then(|x| x.checked_add(usize::try_from(offset).ok()?))
                    .and_then(|x| x.checked_add(elem))
                    .ok_or_else(past)?;
                if end > data.len() {
                    return Err(past());
                }
            }
            let mut out = vec![0u8; count * elem];
            for i in 0..count {
                let o = offset as usize + i * stride;
                let src = data.get(o..o + elem).ok_or_else(|| bad(format!("accessor {} reads past its buffer view", acc.value())))?;
                out[i * elem..(i + 1) * elem].copy_from_slice(src);
            }
            Ok((out, stride))
        };
        if let Some(view) = a.buffer_view {
            bytes = view_slice(view, a.byte_offset.map_or(0, |o| o.0), size, count)?.0;
        } else {
            bytes = vec![0u8; total];
        }
        if let Some(sparse) = &a.sparse {
            let k = sparse.count.0 as usize;
            let Checked::Valid(json::accessor::IndexComponentType(ic)) = sparse.indices.component_type else {
                return Err(bad("sparse indices have an invalid type".into()));
            };
            let (ib, _) = view_slice(sparse.indices.buffer_view, sparse.indices.byte_offset.0, ic.size(), k)?;
            let (vb, _) = view_slice(sparse.values.buffer_view, sparse.values.byte_offset.0, size, k)?;
            let idx = Raw { bytes: ib, size: ic.size(), count: k, comp: ic, n: 1, normalized: false };
            for j in 0..k {
                let i = idx.index(j) as usize;
                if i >= count {
                    return Err(bad("sparse index out of range".into()));
                }
                bytes[i * size..(i + 1) * size].copy_from_slice(&vb[j * size..(j + 1) * size]);
            }
        }
        Ok(Raw { bytes, size, count, comp, n, normalized: a.normalized })
    }

    fn normal_uv_set(&self, p: &json::mesh::Primitive) -> (bool, u32) {
        match p.material.and_then(|m| self.root.materials.get(m.value())).and_then(|m| m.normal_texture.as_ref()) {
            Some(t) => (true, t.tex_coord),
            None => (false, 0),
        }
    }

    /// The mesh of one primitive in relief's conventions (v up; flat normals where `NORMAL` is
    /// missing, the vertices then split per corner), with the vertex of the file each vertex
    /// comes from. Only triangle-list primitives are supported.
    pub fn primitive_mesh(&self, mesh: usize, primitive: usize) -> Result<(Mesh, Vec<u32>), GltfError> {
        let name = prim_name(&self.root, mesh, primitive);
        let bad = |cause: &str| GltfError::Malformed { prim: name.clone(), cause: cause.to_string() };
        let p = self.root.meshes.get(mesh).and_then(|m| m.primitives.get(primitive)).ok_or_else(|| bad("no such primitive"))?;
        if p.mode != Checked::Valid(json::mesh::Mode::Triangles) {
            return Err(bad("not a triangle list"));
        }
        let attr = |s: json::mesh::Semantic| p.attributes.get(&Checked::Valid(s)).copied();
        let pos = self.raw(&name, attr(json::mesh::Semantic::Positions).ok_or_else(|| bad("has no POSITION"))?)?;
        if pos.comp != ComponentType::F32 || pos.n != 3 {
            return Err(bad("POSITION is not float VEC3"));
        }
        let set = self.normal_uv_set(p).1;
        let uv = attr(json::mesh::Semantic::TexCoords(set)).ok_or_else(|| GltfError::NoUvs { prim: name.clone(), set })?;
        let uv = self.raw(&name, uv)?;
        let nv = pos.count;
        if uv.count != nv || uv.n != 2 {
            return Err(bad("TEXCOORD does not match POSITION"));
        }
        let indices: Vec<u32> = match p.indices {
            Some(i) => {
                let r = self.raw(&name, i)?;
                if r.n != 1 || !matches!(r.comp, ComponentType::U8 | ComponentType::U16 | ComponentType::U32) {
                    return Err(bad("indices are not unsigned scalars"));
                }
                (0..r.count).map(|k| r.index(k)).collect()
            }
            None => (0..nv as u32).collect(),
        };
        let indices = indices[..indices.len() / 3 * 3].to_vec();
        if let Some(&i) = indices.iter().find(|&&i| i as usize >= nv) {
            return Err(bad(&format!("index {i} is out of range ({nv} vertices)")));
        }
        let positions: Vec<[f32; 3]> = (0..nv).map(|i| [pos.get(i, 0), pos.get(i, 1), pos.get(i, 2)]).collect();
        let uvs: Vec<[f32; 2]> = (0..nv).map(|i| [uv.get(i, 0), 1.0 - uv.get(i, 1)]).collect();
        match attr(json::mesh::Semantic::Normals) {
            Some(n) => {
                let n = self.raw(&name, n)?;
                if n.count != nv || n.n != 3 {
                    return Err(bad("NORMAL does not match POSITION"));
                }
                let normals = (0..nv).map(|i| [n.get(i, 0), n.get(i, 1), n.get(i, 2)]).collect();
                Ok((Mesh { positions, normals, uvs, indices, faces: Faces::Triangles }, (0..nv as u32).collect()))
            }
            None => {
                // Flat normals: every corner becomes its own vertex.
                let mut m = Mesh::default();
                for t in indices.chunks_exact(3) {
                    let p = [t[0], t[1], t[2]].map(|i| glam::Vec3::from(positions[i as usize]));
                    let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or(glam::Vec3::Z);
                    for &i in t {
                        m.positions.push(positions[i as usize]);
                        m.normals.push(n.to_array());
                        m.uvs.push(uvs[i as usize]);
                    }
                }
                m.indices = (0..indices.len() as u32).collect();
                Ok((m, indices))
            }
        }
    }

    /// Adds tangents to the chosen primitives (see [`TangentOptions`]), splitting vertices as
    /// needed, and reports per primitive. Nothing is changed if any chosen primitive fails.
    pub fn add_tangents(&mut self, options: TangentOptions) -> Result<Vec<PrimitiveReport>, GltfError> {
        let mut reports = Vec::new();
        let mut new = self.clone();
        let mut bin: Vec<u8> = Vec::new();
        for mi in 0..self.root.meshes.len() {
            for pi in 0..self.root.meshes[mi].primitives.len() {
                let p = &self.root.meshes[mi].primitives[pi];
                let name = self.root.meshes[mi].name.clone();
                let attr = |s| p.attributes.get(&Checked::Valid(s)).copied();
                let before = attr(json::mesh::Semantic::Positions)
                    .and_then(|a| self.root.accessors.get(a.value()))
                    .map_or(0, |a| a.count.0 as usize);
                let mut report = PrimitiveReport {
                    mesh: mi,
                    primitive: pi,
                    name,
                    vertices_before: before,
                    vertices_after: before,
                    fallback_corners: 0,
                    action: PrimitiveAction::Generated,
                };
                let (has_normal_map, _) = self.normal_uv_set(p);
                let has_normal = attr(json::mesh::Semantic::Normals).is_some();
                if !(has_normal_map || options.all_primitives) {
                    report.action = PrimitiveAction::Skipped("no normal texture");
                } else if p.mode != Checked::Valid(json::mesh::Mode::Triangles) {
                    report.action = PrimitiveAction::Skipped("not a triangle list");
                } else if options.keep_existing && has_normal && attr(json::mesh::Semantic::Tangents).is_some() {
                    report.action = PrimitiveAction::KeptExisting;
                } else {
                    let prim = prim_name(&self.root, mi, pi);
                    let (mesh, source0) = self.primitive_mesh(mi, pi)?;
                    let split = relief_tangent::tangent_mesh(&mesh, options.method)
                        .map_err(|source| GltfError::Tangent { prim: prim.clone(), source })?;
                    let source: Vec<u32> = split.source.iter().map(|&s| source0[s as usize]).collect();
                    report.vertices_after = source.len();
                    report.fallback_corners = split.fallback_corners;
                    new.rewrite_primitive(&prim, mi, pi, &source, &split, !has_normal, &mut bin)?;
                }
                reports.push(report);
            }
        }
        if !bin.is_empty() {
            new.buffers.push(bin);
            new.root.buffers.push(json::Buffer {
                byte_length: USize64(new.buffers.last().map_or(0, |b| b.len()) as u64),
                name: None,
                uri: None,
                extensions: None,
                extras: Default::default(),
            });
        }
        *self = new;
        Ok(reports)
    }

    /// Replaces one primitive's accessors by split copies plus TANGENT (and flat NORMAL), their
    /// data appended to `bin` (the new buffer, pushed after every primitive is done).
    fn rewrite_primitive(
        &mut self,
        prim: &str,
        mi: usize,
        pi: usize,
        source: &[u32],
        split: &relief_tangent::SplitMesh,
        flat_normals: bool,
        bin: &mut Vec<u8>,
    ) -> Result<(), GltfError> {
        let new_buffer = json::Index::new(self.root.buffers.len() as u32);
        let p = self.root.meshes[mi].primitives[pi].clone();
        let mut attributes = std::collections::BTreeMap::new();
        for (sem, &acc) in &p.attributes {
            if *sem == Checked::Valid(json::mesh::Semantic::Tangents) {
                continue;
            }
            if flat_normals && *sem == Checked::Valid(json::mesh::Semantic::Normals) {
                continue;
            }
            let idx = self.split_accessor(prim, acc, source, new_buffer, bin)?;
            attributes.insert(sem.clone(), idx);
        }
        let f32s = |v: &mut Vec<u8>, xs: &[f32]| xs.iter().for_each(|x| v.extend_from_slice(&x.to_le_bytes()));
        let mut tb = Vec::with_capacity(split.tangents.len() * 16);
        split.tangents.iter().for_each(|t| f32s(&mut tb, t));
        let t = self.push_accessor(bin, new_buffer, tb, split.tangents.len(), ComponentType::F32, Type::Vec4, false, Some(34962));
        attributes.insert(Checked::Valid(json::mesh::Semantic::Tangents), t);
        if flat_normals {
            let mut nb = Vec::with_capacity(split.mesh.normals.len() * 12);
            split.mesh.normals.iter().for_each(|n| f32s(&mut nb, n));
            let n = self.push_accessor(bin, new_buffer, nb, split.mesh.normals.len(), ComponentType::F32, Type::Vec3, false, Some(34962));
            attributes.insert(Checked::Valid(json::mesh::Semantic::Normals), n);
        }
        let targets = match &p.targets {
            Some(targets) => {
                let mut out = Vec::new();
                for t in targets {
                    let mut t2 = t.clone();
                    let mut sp = |a: Option<json::Index<json::Accessor>>| -> Result<_, GltfError> {
                        a.map(|a| self.split_accessor(prim, a, source, new_buffer, bin)).transpose()
                    };
                    t2.positions = sp(t.positions)?;
                    t2.normals = sp(t.normals)?;
                    t2.tangents = sp(t.tangents)?;
                    out.push(t2);
                }
                Some(out)
            }
            None => None,
        };
        let nv = source.len();
        let (ib, comp) = if nv <= u16::MAX as usize {
            (split.mesh.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect::<Vec<u8>>(), ComponentType::U16)
        } else {
            (split.mesh.indices.iter().flat_map(|&i| i.to_le_bytes()).collect(), ComponentType::U32)
        };
        let indices = self.push_accessor(bin, new_buffer, ib, split.mesh.indices.len(), comp, Type::Scalar, false, Some(34963));
        let p = &mut self.root.meshes[mi].primitives[pi];
        p.attributes = attributes;
        p.targets = targets;
        p.indices = Some(indices);
        Ok(())
    }

    /// A copy of accessor `acc` with element `i` taken from source element `source[i]`.
    fn split_accessor(
        &mut self,
        prim: &str,
        acc: json::Index<json::Accessor>,
        source: &[u32],
        buffer: json::Index<json::Buffer>,
        bin: &mut Vec<u8>,
    ) -> Result<json::Index<json::Accessor>, GltfError> {
        let raw = self.raw(prim, acc)?;
        let mut bytes = Vec::with_capacity(source.len() * raw.size);
        for &s in source {
            let s = s as usize;
            if s >= raw.count {
                return Err(GltfError::Malformed { prim: prim.to_string(), cause: format!("accessor {} is shorter than POSITION", acc.value()) });
            }
            bytes.extend_from_slice(&raw.bytes[s * raw.size..(s + 1) * raw.size]);
        }
        let old = self.root.accessors[acc.value()].clone();
        let Checked::Valid(ty) = old.type_ else { unreachable!("checked in raw") };
        let new = self.push_accessor(bin, buffer, bytes, source.len(), raw.comp, ty, raw.normalized, Some(34962));
        let a = &mut self.root.accessors[new.value()];
        // Splitting only repeats values, so the old bounds still hold.
        a.min = old.min;
        a.max = old.max;
        a.name = old.name;
        Ok(new)
    }

    /// Appends packed elements (padded to 4-byte strides, as glTF wants for vertex attributes) as
    /// a new view and accessor.
    #[allow(clippy::too_many_arguments)]
    fn push_accessor(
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
        while bin.len() % 4 != 0 {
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

    /// The document with all buffers merged into one (views re-pointed), and that buffer's bytes.
    fn merged(&self) -> (json::Root, Vec<u8>) {
        let mut root = self.root.clone();
        let mut data = Vec::new();
        let mut offsets = Vec::new();
        for b in &self.buffers {
            while data.len() % 8 != 0 {
                data.push(0);
            }
            offsets.push(data.len() as u64);
            data.extend_from_slice(b);
        }
        while data.len() % 4 != 0 {
            data.push(0);
        }
        for v in &mut root.buffer_views {
            let o = offsets.get(v.buffer.value()).copied().unwrap_or(0);
            v.byte_offset = Some(USize64(v.byte_offset.map_or(0, |x| x.0) + o));
            v.buffer = json::Index::new(0);
        }
        root.buffers = if data.is_empty() {
            Vec::new()
        } else {
            vec![json::Buffer {
                byte_length: USize64(data.len() as u64),
                name: None,
                uri: None,
                extensions: None,
                extras: Default::default(),
            }]
        };
        (root, data)
    }

    /// The file as bytes: GLB when `glb`, else glTF JSON with the buffer as a data URI.
    pub fn to_bytes(&self, glb: bool) -> Result<Vec<u8>, String> {
        let (mut root, data) = self.merged();
        if glb {
            let json = json_bytes(&root, false)?;
            let g = ::gltf::binary::Glb {
                header: ::gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
                json: json.into(),
                bin: (!data.is_empty()).then(|| data.into()),
            };
            g.to_vec().map_err(|e| e.to_string())
        } else {
            if let Some(b) = root.buffers.first_mut() {
                b.uri = Some(format!("data:application/octet-stream;base64,{}", base64(&data)));
            }
            json_bytes(&root, true)
        }
    }

    /// Writes `.glb` or `.gltf` (by the extension) atomically.
    pub fn write(&self, path: &Path) -> Result<(), GltfError> {
        let glb = match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("glb") => true,
            Some("gltf") => false,
            _ => return Err(GltfError::UnknownExtension { path: path.to_path_buf() }),
        };
        let bytes = self.to_bytes(glb).map_err(|cause| GltfError::Parse { path: path.to_path_buf(), cause })?;
        write_atomic(path, |f| std::io::Write::write_all(f, &bytes))?;
        Ok(())
    }
}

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

    /// The tangents of one primitive as the file stores them (`TANGENT`), if it has them.
    pub fn primitive_tangents(&self, mesh: usize, primitive: usize) -> Result<Option<Vec<[f32; 4]>>, GltfError> {
        let name = prim_name(&self.root, mesh, primitive);
        let p = self.root.meshes.get(mesh).and_then(|m| m.primitives.get(primitive));
        let Some(acc) = p.and_then(|p| p.attributes.get(&Checked::Valid(json::mesh::Semantic::Tangents))) else {
            return Ok(None);
        };
        let r = self.raw(&name, *acc)?;
        Ok(Some((0..r.count).map(|i| [r.get(i, 0), r.get(i, 1), r.get(i, 2), r.get(i, 3)]).collect()))
    }
}

/// One placement of a mesh by the file's scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshInstance {
    /// Index of the mesh in the file.
    pub mesh: usize,
    /// Object to world: the node matrices (or translation * rotation * scale) from the scene's
    /// root down to the node holding the mesh, in glTF's axes (+y up, metres).
    pub transform: glam::Mat4,
}

impl GltfFile {
    /// Where the file's scene places its meshes: one instance per node that holds a mesh, under
    /// the root nodes of the default scene (`scene`, else the first of `scenes`). A file without
    /// scenes places every mesh once at the identity, as viewers do.
    ///
    /// # Errors
    /// [`GltfError::Malformed`] for a node reached twice (a cycle, or two parents), a node index
    /// past the node list, or a transform that is not finite.
    pub fn mesh_instances(&self) -> Result<Vec<MeshInstance>, GltfError> {
        let root = &self.root;
        let scene = root.scene.map(|s| s.value()).or(if root.scenes.is_empty() { None } else { Some(0) });
        let Some(scene) = scene.and_then(|s| root.scenes.get(s)) else {
            return Ok((0..root.meshes.len()).map(|mesh| MeshInstance { mesh, transform: glam::Mat4::IDENTITY }).collect());
        };
        let bad = |node: usize, cause: &str| GltfError::Malformed { prim: format!("node {node}"), cause: cause.into() };
        let mut out = Vec::new();
        // Depth first with an explicit stack. glTF gives a node at most one parent, so a node
        // reached twice (a cycle, or a shared child that could blow up exponentially) is refused.
        let mut stack: Vec<(usize, glam::Mat4)> = scene.nodes.iter().rev().map(|n| (n.value(), glam::Mat4::IDENTITY)).collect();
        let mut seen = vec![false; root.nodes.len()];
        while let Some((n, parent)) = stack.pop() {
            match seen.get_mut(n) {
                None => return Err(bad(n, "does not exist")),
                Some(true) => return Err(bad(n, "is reached twice (a node has at most one parent)")),
                Some(s) => *s = true,
            }
            let node = &root.nodes[n];
            let local = match node.matrix {
                Some(m) => glam::Mat4::from_cols_array(&m),
                None => glam::Mat4::from_scale_rotation_translation(
                    glam::Vec3::from_array(node.scale.unwrap_or([1.0; 3])),
                    glam::Quat::from_array(node.rotation.map_or([0.0, 0.0, 0.0, 1.0], |r| r.0)).normalize(),
                    glam::Vec3::from_array(node.translation.unwrap_or([0.0; 3])),
                ),
            };
            let world = parent * local;
            if !world.is_finite() {
                return Err(bad(n, "has a transform that is not finite"));
            }
            if let Some(mesh) = node.mesh {
                out.push(MeshInstance { mesh: mesh.value(), transform: world });
            }
            for c in node.children.iter().flatten().rev() {
                stack.push((c.value(), world));
            }
        }
        Ok(out)
    }
}

/// Standard base64 with padding (RFC 4648), for data URIs.
fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        s.push(A[(n >> 18) as usize & 63] as char);
        s.push(A[(n >> 12) as usize & 63] as char);
        s.push(if c.len() > 1 { A[(n >> 6) as usize & 63] as char } else { '=' });
        s.push(if c.len() > 2 { A[n as usize & 63] as char } else { '=' });
    }
    s
}


#[cfg(test)]
mod tests {
    use super::*;
    use relief_tangent::shapes;

    #[test]
    fn position_naming_a_missing_accessor_is_an_error_not_a_panic() {
        // The gltf_tangents fuzz target's second crash (fuzz/regressions/gltf_tangents/), reduced:
        // POSITION names accessor 5 of 1.
        let doc = r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":5}}]}],
            "buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],
            "bufferViews":[{"buffer":0,"byteLength":12}],
            "accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}]}"#;
        let e = GltfFile::from_slice(doc.as_bytes(), None).err().expect("refused");
        assert_eq!(e, "mesh 0 primitive 0: POSITION names accessor 5, but there are 1");
        // With POSITION in range the same document reads (it needs no buffer).
        let ok = doc.replace(r#""POSITION":5"#, r#""POSITION":0"#);
        let r = GltfFile::from_slice(ok.as_bytes(), None);
        assert!(r.is_ok(), "{:?}", r.err());
    }

    #[test]
    fn a_document_with_an_empty_scene_reads_back_after_writing() {
        // The gltf_tangents fuzz target's third crash (fuzz/regressions/gltf_tangents/), reduced.
        let doc = r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[]}]}"#;
        let f = GltfFile::from_slice(doc.as_bytes(), None).expect("reads");
        for glb in [true, false] {
            let bytes = f.to_bytes(glb).expect("writes");
            let back = GltfFile::from_slice(&bytes, None).expect("reads back");
            assert_eq!(back.json().scenes.len(), 1);
        }
    }

    #[test]
    fn buffer_uris_that_are_not_utf8_once_decoded_are_errors_not_panics() {
        // The gltf_tangents fuzz target's fourth crash (fuzz/regressions/gltf_tangents/), reduced:
        // a relative buffer URI holding `%AA`, which gltf 1.4's import unwraps as UTF-8.
        for (uri, ok) in [("a%AAb.bin", false), ("%FF", false), ("a%C3%A9.bin", true), ("100%.bin", true)] {
            let doc = format!(r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":4,"uri":"{uri}"}}]}}"#);
            match GltfFile::from_slice(doc.as_bytes(), None) {
                Err(e) if !ok => assert!(e.contains("not UTF-8"), "{uri}: {e}"),
                // A valid name still cannot be read from a slice without a folder: an error, not
                // the UTF-8 one.
                Err(e) => assert!(!e.contains("not UTF-8"), "{uri}: {e}"),
                Ok(_) => panic!("{uri}: a relative buffer read without a base folder"),
            }
        }
    }

    #[test]
    fn glb_header_shorter_than_itself_is_an_error_not_a_panic() {
        // The gltf_tangents fuzz target's crash input (fuzz/regressions/gltf_tangents/), and its
        // smallest forms: a declared total length under 12 bytes, or a header cut off.
        let found: &[u8] = b"glTF\x02\xde\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00 \x04\x00\x00l\x03\x00\x00JON{\"a2.0\"},\"sceneF\x00\x00\x00\x00";
        for (bytes, says) in [
            (found.to_vec(), "total length of 0 bytes"),
            ([&b"glTF"[..], &2u32.to_le_bytes(), &11u32.to_le_bytes()].concat(), "total length of 11 bytes"),
            (b"glTF\x02\x00".to_vec(), "cut off (6 of 12 bytes)"),
        ] {
            let e = GltfFile::from_slice(&bytes, None).err().expect("refused");
            assert!(e.contains(says), "{e}");
        }
    }

    /// A file whose accessor claims far more elements than its buffer holds, with and without a
    /// buffer view: refused as malformed, and nothing the size of the claim is allocated.
    #[test]
    fn lying_accessor_counts_are_refused_before_allocating() {
        for view in [r#""bufferView":0,"#, ""] {
            let doc = format!(
                r#"{{"asset":{{"version":"2.0"}},
                "buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{zeros}"}}],
                "bufferViews":[{{"buffer":0,"byteLength":36}}],
                "accessors":[{{{view}"componentType":5126,"count":1000000000000000,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}}],
                "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}]}}"#,
                zeros = "A".repeat(48)
            );
            match GltfFile::from_slice(doc.as_bytes(), None) {
                Ok(file) => {
                    let err = file.primitive_mesh(0, 0).unwrap_err().to_string();
                    assert!(err.contains("accessor 0"), "{err}");
                }
                // The gltf crate itself demands a buffer view here: refused at parse, also fine.
                Err(e) => assert!(view.is_empty(), "the file with a view must parse: {e}"),
            }
        }
    }

    /// A document with one mesh (a single triangle) and the given nodes and scenes JSON.
    fn with_nodes(nodes: &str, scenes: &str) -> GltfFile {
        GltfFile::from_slice(with_nodes_doc(nodes, scenes).as_bytes(), None).unwrap()
    }

    fn with_nodes_doc(nodes: &str, scenes: &str) -> String {
        format!(
            r#"{{"asset":{{"version":"2.0"}},{scenes}"nodes":{nodes},
            "buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{zeros}"}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}]}}"#,
            zeros = "A".repeat(48)
        )
    }

    #[test]
    fn mesh_instances_compose_node_transforms_from_the_root_down() {
        use glam::{Mat4, Quat, Vec3};
        let f = with_nodes(
            r#"[{"translation":[1,2,3],"children":[1]},
                {"rotation":[0,0.7071068,0,0.7071068],"scale":[2,2,2],"children":[2],"mesh":0},
                {"matrix":[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1],"mesh":0},
                {"mesh":0}]"#,
            r#""scene":0,"scenes":[{"nodes":[0]}],"#,
        );
        let got = f.mesh_instances().unwrap();
        let parent = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
        let child = parent * Mat4::from_scale_rotation_translation(Vec3::splat(2.0), Quat::from_rotation_y(std::f32::consts::FRAC_PI_2), Vec3::ZERO);
        let grandchild = child * Mat4::from_translation(Vec3::new(0.0, 0.0, 5.0));
        assert_eq!(got.len(), 2, "node 3 is in no scene: {got:?}");
        assert!(got[0].transform.abs_diff_eq(child, 1e-5), "{:?}", got[0]);
        assert!(got[1].transform.abs_diff_eq(grandchild, 1e-5), "{:?}", got[1]);
        // The grandchild's origin: 5 along the child's z, which the quarter turn about y sends
        // to +x, scaled by 2, then moved by the parent.
        assert!(got[1].transform.transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(11.0, 2.0, 3.0), 1e-4));
    }

    #[test]
    fn mesh_instances_without_scenes_place_each_mesh_once_and_refuse_bad_hierarchies() {
        let f = with_nodes("[]", "");
        assert_eq!(f.mesh_instances().unwrap(), vec![MeshInstance { mesh: 0, transform: glam::Mat4::IDENTITY }]);
        for (nodes, why) in [
            (r#"[{"children":[1]},{"children":[0],"mesh":0}]"#, "reached twice"),
            (r#"[{"children":[2]},{"children":[2]},{"mesh":0}]"#, "reached twice"),
            (r#"[{"translation":[3e38,0,0],"children":[1]},{"translation":[3e38,0,0],"mesh":0}]"#, "not finite"),
        ] {
            let scenes = if why == "reached twice" && nodes.contains(r#"{"children":[2]},{"children":[2]}"#) { r#""scenes":[{"nodes":[0,1]}],"# } else { r#""scenes":[{"nodes":[0]}],"# };
            match GltfFile::from_slice(with_nodes_doc(nodes, scenes).as_bytes(), None) {
                Ok(f) => {
                    let err = f.mesh_instances().unwrap_err().to_string();
                    assert!(err.contains(why), "{nodes}: {err}");
                }
                // The gltf crate's own validation may refuse the hierarchy first: also fine.
                Err(e) => assert!(!e.is_empty()),
            }
        }
    }

    fn reparse(f: &GltfFile, glb: bool) -> GltfFile {
        let bytes = f.to_bytes(glb).unwrap();
        // The gltf crate validates the document on the way in.
        GltfFile::from_slice(&bytes, None).unwrap()
    }

    /// bevy_mikktspace on the raw glTF data (v down), w negated: the glTF handedness rule.
    struct Peer<'a> {
        p: &'a [[f32; 3]],
        n: &'a [[f32; 3]],
        uv: &'a [[f32; 2]],
        idx: &'a [u32],
        out: Vec<Option<[f32; 4]>>,
    }
    impl bevy_mikktspace::Geometry for Peer<'_> {
        fn num_faces(&self) -> usize {
            self.idx.len() / 3
        }
        fn num_vertices_of_face(&self, _: usize) -> usize {
            3
        }
        fn position(&self, f: usize, v: usize) -> [f32; 3] {
            self.p[self.idx[f * 3 + v] as usize]
        }
        fn normal(&self, f: usize, v: usize) -> [f32; 3] {
            self.n[self.idx[f * 3 + v] as usize]
        }
        fn tex_coord(&self, f: usize, v: usize) -> [f32; 2] {
            self.uv[self.idx[f * 3 + v] as usize]
        }
        fn set_tangent(&mut self, t: Option<bevy_mikktspace::TangentSpace>, f: usize, v: usize) {
            self.out[f * 3 + v] = t.map(|t| {
                let e = t.tangent_encoded();
                [e[0], e[1], e[2], -e[3]]
            });
        }
    }

    fn angle_deg(a: [f32; 4], b: [f32; 4]) -> f64 {
        let a = glam::DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        let b = glam::DVec3::new(b[0] as f64, b[1] as f64, b[2] as f64);
        a.cross(b).length().atan2(a.dot(b)).to_degrees()
    }

    #[test]
    fn handedness_quad_gets_tangent_plus_x_plus_one() {
        // Hand-written, not through from_primitives: u along +X, v_gltf growing along -Y.
        let p: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let uv: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
        let mut bin = Vec::new();
        p.iter().flatten().for_each(|x| bin.extend_from_slice(&x.to_le_bytes()));
        [[0.0f32, 0.0, 1.0]; 4].iter().flatten().for_each(|x| bin.extend_from_slice(&x.to_le_bytes()));
        uv.iter().flatten().for_each(|x| bin.extend_from_slice(&x.to_le_bytes()));
        [0u16, 1, 2, 0, 2, 3].iter().for_each(|i| bin.extend_from_slice(&i.to_le_bytes()));
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
            "images":[{{"uri":"n.png"}}],"textures":[{{"source":0}}],"materials":[{{"normalTexture":{{"index":0}}}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3,"material":0}}]}}],
            "buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{b64}"}}],
            "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":48}},
              {{"buffer":0,"byteOffset":96,"byteLength":32}},{{"buffer":0,"byteOffset":128,"byteLength":12}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
              {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"}},
              {{"bufferView":2,"componentType":5126,"count":4,"type":"VEC2"}},
              {{"bufferView":3,"componentType":5123,"count":6,"type":"SCALAR"}}]}}"#,
            len = bin.len(),
            b64 = base64(&bin)
        );
        let mut f = GltfFile::from_slice(json.as_bytes(), None).unwrap();
        let r = f.add_tangents(TangentOptions::default()).unwrap();
        assert_eq!(r[0].action, PrimitiveAction::Generated);
        assert_eq!((r[0].vertices_before, r[0].vertices_after, r[0].fallback_corners), (4, 4, 0));
        for glb in [true, false] {
            let back = reparse(&f, glb);
            let t = back.primitive_tangents(0, 0).unwrap().unwrap();
            assert_eq!(t, vec![[1.0, 0.0, 0.0, 1.0]; 4]);
        }
    }

    #[test]
    fn tangents_match_bevy_with_the_gltf_rule_and_split_every_attribute() {
        let torus = shapes::torus(12, 6, true);
        let sphere = shapes::uv_sphere(12, 6);
        let cube = shapes::cube();
        let cyl = shapes::cylinder(8, 2);
        let specs = [
            PrimitiveSpec::new(&torus),
            PrimitiveSpec { indices: IndexFormat::U16, ..PrimitiveSpec::new(&sphere) },
            PrimitiveSpec { indices: IndexFormat::None, ..PrimitiveSpec::new(&cube) },
            PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&cyl) },
        ];
        let mut f = reparse(&GltfFile::from_primitives(&specs), true);
        let before: Vec<_> = (0..4).map(|i| f.primitive_mesh(0, i).unwrap().0).collect();
        let r = f.add_tangents(TangentOptions::default()).unwrap();
        assert_eq!(r.len(), 4);
        assert_eq!(r[3].action, PrimitiveAction::Skipped("no normal texture"));
        // The mirrored torus splits its mirror-line column; the others need no split.
        assert_eq!(r[0].vertices_after, r[0].vertices_before + 7);
        assert_eq!(r[1].vertices_after, r[1].vertices_before);
        let back = reparse(&f, true);
        assert!(back.primitive_tangents(0, 3).unwrap().is_none());
        for i in 0..3 {
            let (m, _) = back.primitive_mesh(0, i).unwrap();
            let t = back.primitive_tangents(0, i).unwrap().unwrap();
            assert_eq!(t.len(), m.positions.len());
            // Same triangles, same corner attributes as before the split.
            assert_eq!(m.indices.len(), before[i].indices.len());
            for (k, &v) in m.indices.iter().enumerate() {
                let o = before[i].indices[k] as usize;
                assert_eq!(m.positions[v as usize], before[i].positions[o]);
                assert_eq!(m.uvs[v as usize], before[i].uvs[o]);
            }
            let raw_uv: Vec<[f32; 2]> = before[i].uvs.iter().map(|u| [u[0], 1.0 - u[1]]).collect();
            let mut peer = Peer {
                p: &before[i].positions,
                n: &before[i].normals,
                uv: &raw_uv,
                idx: &before[i].indices,
                out: vec![None; before[i].indices.len()],
            };
            bevy_mikktspace::generate_tangents(&mut peer).unwrap();
            for (k, &v) in m.indices.iter().enumerate() {
                let ours = t[v as usize];
                let theirs = peer.out[k].unwrap();
                assert!(angle_deg(ours, theirs) < 0.01, "prim {i} corner {k}: {ours:?} vs {theirs:?}");
                assert_eq!(ours[3], theirs[3], "prim {i} corner {k}");
            }
        }
    }

    #[test]
    fn missing_normals_become_flat_and_supplied_tangents_are_ignored() {
        let m = shapes::uv_sphere(8, 4);
        let mut f = reparse(&GltfFile::from_primitives(&[PrimitiveSpec { normals: false, ..PrimitiveSpec::new(&m) }]), true);
        let corners = m.triangulated().len();
        let r = f.add_tangents(TangentOptions { keep_existing: true, ..Default::default() }).unwrap();
        assert_eq!(r[0].action, PrimitiveAction::Generated);
        assert_eq!(r[0].vertices_after, corners);
        let back = reparse(&f, false);
        let (mesh, _) = back.primitive_mesh(0, 0).unwrap();
        let t = back.primitive_tangents(0, 0).unwrap().unwrap();
        for tri in mesh.indices.chunks_exact(3) {
            let n = [tri[0], tri[1], tri[2]].map(|i| mesh.normals[i as usize]);
            assert!(n[0] == n[1] && n[1] == n[2], "flat normals");
            for &i in tri {
                let (tv, nv) = (glam::Vec3::from_slice(&t[i as usize][..3]), glam::Vec3::from(mesh.normals[i as usize]));
                assert!((tv.length() - 1.0).abs() < 1e-4 && tv.dot(nv).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn keep_existing_keeps_and_default_replaces() {
        let m = shapes::plane(2, 2);
        let mut f = reparse(&GltfFile::from_primitives(&[PrimitiveSpec::new(&m)]), true);
        f.add_tangents(TangentOptions::default()).unwrap();
        let once = reparse(&f, true);
        let mut kept = once.clone();
        let r = kept.add_tangents(TangentOptions { keep_existing: true, ..Default::default() }).unwrap();
        assert_eq!(r[0].action, PrimitiveAction::KeptExisting);
        assert_eq!(kept.json().accessors.len(), once.json().accessors.len());
        let mut again = once.clone();
        let r = again.add_tangents(TangentOptions { method: Method::Fast, ..Default::default() }).unwrap();
        assert_eq!(r[0].action, PrimitiveAction::Generated);
        assert_eq!(reparse(&again, true).primitive_tangents(0, 0).unwrap().unwrap(), vec![[1.0, 0.0, 0.0, 1.0]; 9]);
    }

    #[test]
    fn bad_primitives_give_clear_errors() {
        let m = shapes::cube();
        let mut f = reparse(&GltfFile::from_primitives(&[PrimitiveSpec::new(&m), PrimitiveSpec { uvs: false, ..PrimitiveSpec::new(&m) }]), true);
        let e = f.add_tangents(TangentOptions::default()).unwrap_err().to_string();
        assert!(e.contains("mesh 0 (\"relief\") primitive 1") && e.contains("TEXCOORD_0"), "{e}");
        // Nothing changed on failure.
        assert!(f.primitive_tangents(0, 0).unwrap().is_none());

        let mut bad = m.clone();
        bad.positions[3][1] = f32::NAN;
        let mut f = reparse(&GltfFile::from_primitives(&[PrimitiveSpec::new(&bad)]), true);
        let e = f.add_tangents(TangentOptions::default()).unwrap_err().to_string();
        assert!(e.contains("primitive 0") && e.contains("non-finite position"), "{e}");

        assert!(GltfFile::from_slice(b"not gltf", None).is_err());
        let path = std::env::temp_dir().join(format!("relief-gltf-test-{}.obj", std::process::id()));
        assert!(matches!(GltfFile::from_primitives(&[]).write(&path), Err(GltfError::UnknownExtension { .. })));
    }

    #[test]
    fn writes_atomically_and_reads_back_from_disk() {
        let d = std::env::temp_dir().join(format!("relief-gltf-test-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let m = shapes::torus(6, 4, true);
        let mut f = GltfFile::from_primitives(&[PrimitiveSpec::new(&m)]);
        f.add_tangents(TangentOptions::default()).unwrap();
        for name in ["t.glb", "t.gltf"] {
            let p = d.join(name);
            f.write(&p).unwrap();
            let back = GltfFile::read(&p).unwrap();
            assert!(back.primitive_tangents(0, 0).unwrap().is_some());
        }
        assert!(matches!(GltfFile::read(&d.join("missing.glb")), Err(GltfError::Io(_))));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn base64_is_standard() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }
}
