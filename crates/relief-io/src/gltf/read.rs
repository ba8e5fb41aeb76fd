//! Reading: bytes to a document with its buffers loaded (guarded against the inputs that make the
//! gltf crate panic), and one primitive's accessors to relief's [`Mesh`].

use std::borrow::Cow;
use std::path::Path;

use ::gltf::json;
use json::accessor::{ComponentType, GenericComponentType};
use json::validation::Checked;
use relief_tangent::{Faces, Mesh};

use super::{GltfError, GltfFile, MAX_ACCESSOR_BYTES, ParseError, prim_name};
use crate::IoError;

/// An accessor's elements, unpacked: `count` elements of `size` bytes each.
pub(super) struct Raw {
    pub(super) bytes: Vec<u8>,
    pub(super) size: usize,
    pub(super) count: usize,
    pub(super) comp: ComponentType,
    pub(super) n: usize,
    pub(super) normalized: bool,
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

/// Refuses a GLB whose header declares a total length shorter than the header itself: gltf 1.4
/// subtracts the 12 header bytes from it unchecked, which panics under overflow checks (found by
/// the `gltf_tangents` fuzz target).
fn check_glb_header(bytes: &[u8]) -> Result<(), ParseError> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let Some(length) = bytes.get(8..12) else {
        return Err(ParseError::GlbHeaderCut { len: bytes.len() });
    };
    let length = u32::from_le_bytes([length[0], length[1], length[2], length[3]]);
    if length < 12 {
        return Err(ParseError::GlbLength { length });
    }
    Ok(())
}

/// A document's JSON and its GLB's BIN chunk, if any.
pub(super) type Parsed<'a> = (json::Root, Option<Cow<'a, [u8]>>);

/// The document's JSON, unvalidated, and a GLB's BIN chunk (borrowed, not copied). The gltf
/// crate parses both the GLB container and the JSON; nothing outside `bytes` is read.
pub(super) fn parse_json(bytes: &[u8]) -> Result<Parsed<'_>, ParseError> {
    check_glb_header(bytes)?;
    if bytes.starts_with(b"glTF") {
        let glb = ::gltf::binary::Glb::from_slice(bytes).map_err(ParseError::Syntax)?;
        let root = json::deserialize::from_slice(&glb.json).map_err(|e| ParseError::Syntax(e.into()))?;
        Ok((root, glb.bin))
    } else {
        let root = json::deserialize::from_slice(bytes).map_err(|e| ParseError::Syntax(e.into()))?;
        Ok((root, None))
    }
}

/// gltf 1.4's buffer import percent-decodes a relative URI and unwraps the result as UTF-8, so a
/// URI such as `%FF` panics there: refuse it first.
fn check_buffer_uris(root: &json::Root) -> Result<(), ParseError> {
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
            return Err(ParseError::BufferUri { buffer: k });
        }
    }
    Ok(())
}

/// Refuses a primitive whose `POSITION` names an accessor that does not exist: gltf-json 1.4's
/// validation indexes the accessor list with it unchecked and panics (found by the
/// `gltf_tangents` fuzz target).
fn check_position_indices(root: &json::Root) -> Result<(), ParseError> {
    let positions = json::validation::Checked::Valid(json::mesh::Semantic::Positions);
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(a) = prim.attributes.get(&positions)
                && a.value() >= root.accessors.len()
            {
                return Err(ParseError::PositionAccessor {
                    mesh: m,
                    primitive: p,
                    accessor: a.value(),
                    accessors: root.accessors.len(),
                });
            }
        }
    }
    Ok(())
}

impl GltfFile {
    /// Reads a `.gltf` (with its external or embedded buffers) or `.glb` file.
    ///
    /// # Errors
    /// [`GltfError::Io`] when the file cannot be read, [`GltfError::Parse`] naming it when it is
    /// not valid glTF or a buffer cannot be loaded.
    pub fn read(path: &Path) -> Result<Self, GltfError> {
        let bytes = std::fs::read(path).map_err(|source| IoError::read(path, source))?;
        let base = path.parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p });
        Self::parse(&bytes, base).map_err(|source| GltfError::Parse { path: Some(path.to_path_buf()), source })
    }

    /// Parses glTF or GLB bytes; external buffers are looked up relative to `base`.
    ///
    /// # Errors
    /// [`GltfError::Parse`] (with no path) when the bytes are not valid glTF or a buffer cannot
    /// be loaded.
    pub fn from_slice(bytes: &[u8], base: Option<&Path>) -> Result<Self, GltfError> {
        Self::parse(bytes, base).map_err(|source| GltfError::Parse { path: None, source })
    }

    fn parse(bytes: &[u8], base: Option<&Path>) -> Result<Self, ParseError> {
        let (root, blob) = parse_json(bytes)?;
        check_position_indices(&root)?;
        check_buffer_uris(&root)?;
        let document = ::gltf::Document::from_json(root).map_err(ParseError::Invalid)?;
        let data = ::gltf::import_buffers(&document, base, blob.map(Cow::into_owned)).map_err(ParseError::Buffers)?;
        let buffers = data.into_iter().map(|d| d.0).collect();
        Ok(Self { root: document.into_json(), buffers })
    }

    pub(super) fn raw(&self, prim: &str, acc: json::Index<json::Accessor>) -> Result<Raw, GltfError> {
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

    pub(super) fn normal_uv_set(&self, p: &json::mesh::Primitive) -> (bool, u32) {
        match p.material.and_then(|m| self.root.materials.get(m.value())).and_then(|m| m.normal_texture.as_ref()) {
            Some(t) => (true, t.tex_coord),
            None => (false, 0),
        }
    }

    /// The mesh of one primitive in relief's conventions (v up; flat normals where `NORMAL` is
    /// missing, the vertices then split per corner), with the vertex of the file each vertex
    /// comes from. Triangle lists, strips and fans are read (strips and fans as the triangle
    /// lists glTF defines them to be); points and lines are refused.
    pub fn primitive_mesh(&self, mesh: usize, primitive: usize) -> Result<(Mesh, Vec<u32>), GltfError> {
        self.primitive_mesh_with(mesh, primitive, true).map(|(m, s, _)| (m, s))
    }

    /// As [`GltfFile::primitive_mesh`], but a primitive without the UV set gets `(0, 0)` at every
    /// vertex instead of an error (for drawing it untextured); the flag says whether it had UVs.
    pub fn primitive_mesh_or_blank_uvs(&self, mesh: usize, primitive: usize) -> Result<(Mesh, Vec<u32>, bool), GltfError> {
        self.primitive_mesh_with(mesh, primitive, false)
    }

    fn primitive_mesh_with(&self, mesh: usize, primitive: usize, need_uv: bool) -> Result<(Mesh, Vec<u32>, bool), GltfError> {
        let name = prim_name(&self.root, mesh, primitive);
        let bad = |cause: &str| GltfError::Malformed { prim: name.clone(), cause: cause.to_string() };
        let p = self.root.meshes.get(mesh).and_then(|m| m.primitives.get(primitive)).ok_or_else(|| bad("no such primitive"))?;
        let mode = match p.mode {
            Checked::Valid(m @ (json::mesh::Mode::Triangles | json::mesh::Mode::TriangleStrip | json::mesh::Mode::TriangleFan)) => m,
            _ => return Err(bad("not triangles (a list, strip or fan)")),
        };
        let attr = |s: json::mesh::Semantic| p.attributes.get(&Checked::Valid(s)).copied();
        let pos = self.raw(&name, attr(json::mesh::Semantic::Positions).ok_or_else(|| bad("has no POSITION"))?)?;
        if pos.comp != ComponentType::F32 || pos.n != 3 {
            return Err(bad("POSITION is not float VEC3"));
        }
        let set = self.normal_uv_set(p).1;
        let nv = pos.count;
        let uv = match attr(json::mesh::Semantic::TexCoords(set)) {
            Some(uv) => {
                let uv = self.raw(&name, uv)?;
                if uv.count != nv || uv.n != 2 {
                    return Err(bad("TEXCOORD does not match POSITION"));
                }
                Some(uv)
            }
            None if need_uv => return Err(GltfError::NoUvs { prim: name.clone(), set }),
            None => None,
        };
        let has_uv = uv.is_some();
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
        let indices = triangle_list(mode, &indices);
        if let Some(&i) = indices.iter().find(|&&i| i as usize >= nv) {
            return Err(bad(&format!("index {i} is out of range ({nv} vertices)")));
        }
        let positions: Vec<[f32; 3]> = (0..nv).map(|i| [pos.get(i, 0), pos.get(i, 1), pos.get(i, 2)]).collect();
        let uvs: Vec<[f32; 2]> = match &uv {
            Some(uv) => (0..nv).map(|i| [uv.get(i, 0), 1.0 - uv.get(i, 1)]).collect(),
            None => vec![[0.0, 0.0]; nv],
        };
        match attr(json::mesh::Semantic::Normals) {
            Some(n) => {
                let n = self.raw(&name, n)?;
                if n.count != nv || n.n != 3 {
                    return Err(bad("NORMAL does not match POSITION"));
                }
                let normals = (0..nv).map(|i| [n.get(i, 0), n.get(i, 1), n.get(i, 2)]).collect();
                Ok((Mesh { positions, normals, uvs, indices, faces: Faces::Triangles }, (0..nv as u32).collect(), has_uv))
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
                Ok((m, indices, has_uv))
            }
        }
    }

    /// The vertex colours of one primitive (`COLOR_0`) as linear RGBA, one per vertex of the file
    /// (index them with the vertex list [`GltfFile::primitive_mesh`] returns): `VEC3` gets alpha
    /// 1; float, or normalised unsigned byte or short, as glTF allows.
    ///
    /// # Errors
    /// [`GltfError::Malformed`] when the accessor does not match `POSITION` or has a type glTF
    /// does not allow for colours.
    pub fn primitive_colors(&self, mesh: usize, primitive: usize) -> Result<Option<Vec<[f32; 4]>>, GltfError> {
        let name = prim_name(&self.root, mesh, primitive);
        let bad = |cause: &str| GltfError::Malformed { prim: name.clone(), cause: cause.to_string() };
        let Some((r, count)) = self.attribute(mesh, primitive, json::mesh::Semantic::Colors(0))? else {
            return Ok(None);
        };
        let allowed = match r.comp {
            ComponentType::F32 => true,
            ComponentType::U8 | ComponentType::U16 => r.normalized,
            _ => false,
        };
        if r.count != count || !(r.n == 3 || r.n == 4) || !allowed {
            return Err(bad("COLOR_0 is not a float or normalised unsigned VEC3/VEC4 per POSITION"));
        }
        let finite = |x: f32| if x.is_finite() { x } else { 0.0 };
        Ok(Some((0..r.count).map(|i| [finite(r.get(i, 0)), finite(r.get(i, 1)), finite(r.get(i, 2)), if r.n == 4 { finite(r.get(i, 3)) } else { 1.0 }]).collect()))
    }

    /// The texture coordinates `TEXCOORD_<set>` of one primitive in relief's convention (`v` up:
    /// glTF's `1 - v`), one per vertex of the file, if it has the set; float, or normalised
    /// unsigned byte or short, as glTF allows.
    ///
    /// # Errors
    /// [`GltfError::Malformed`] when the accessor does not match `POSITION` or is not a `VEC2`.
    pub fn primitive_uvs(&self, mesh: usize, primitive: usize, set: u32) -> Result<Option<Vec<[f32; 2]>>, GltfError> {
        let name = prim_name(&self.root, mesh, primitive);
        let bad = |cause: &str| GltfError::Malformed { prim: name.clone(), cause: cause.to_string() };
        let Some((r, count)) = self.attribute(mesh, primitive, json::mesh::Semantic::TexCoords(set))? else {
            return Ok(None);
        };
        if r.count != count || r.n != 2 {
            return Err(bad(&format!("TEXCOORD_{set} does not match POSITION")));
        }
        let finite = |x: f32| if x.is_finite() { x } else { 0.0 };
        Ok(Some((0..r.count).map(|i| [finite(r.get(i, 0)), 1.0 - finite(r.get(i, 1))]).collect()))
    }

    /// One attribute's accessor of a primitive, unpacked, with the primitive's `POSITION` count.
    fn attribute(&self, mesh: usize, primitive: usize, semantic: json::mesh::Semantic) -> Result<Option<(Raw, usize)>, GltfError> {
        let name = prim_name(&self.root, mesh, primitive);
        let bad = |cause: &str| GltfError::Malformed { prim: name.clone(), cause: cause.to_string() };
        let p = self.root.meshes.get(mesh).and_then(|m| m.primitives.get(primitive)).ok_or_else(|| bad("no such primitive"))?;
        let Some(&acc) = p.attributes.get(&Checked::Valid(semantic)) else {
            return Ok(None);
        };
        let pos = p.attributes.get(&Checked::Valid(json::mesh::Semantic::Positions)).copied().ok_or_else(|| bad("has no POSITION"))?;
        let count = self.root.accessors.get(pos.value()).map_or(0, |a| a.count.0 as usize);
        Ok(Some((self.raw(&name, acc)?, count)))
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

/// The triangles of a primitive's vertex sequence as a list, glTF's rule for each mode (its
/// specification, 3.7.2.1): a list's trailing vertices that make no triangle are dropped; strip
/// triangle `i` is `(v_i, v_{i+1+i%2}, v_{i+2-i%2})`, which keeps every triangle's winding; fan
/// triangle `i` is `(v_{i+1}, v_{i+2}, v_0)`.
pub(super) fn triangle_list(mode: json::mesh::Mode, v: &[u32]) -> Vec<u32> {
    match mode {
        json::mesh::Mode::TriangleStrip => (0..v.len().saturating_sub(2)).flat_map(|i| [v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]]).collect(),
        json::mesh::Mode::TriangleFan => (0..v.len().saturating_sub(2)).flat_map(|i| [v[i + 1], v[i + 2], v[0]]).collect(),
        _ => v[..v.len() / 3 * 3].to_vec(),
    }
}
