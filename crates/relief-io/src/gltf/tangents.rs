//! The tangent stage's glTF in and out: choose the primitives, run relief-tangent on each, and
//! rewrite their accessors split where the tangents split vertices.

use ::gltf::json;
use json::accessor::{ComponentType, Type};
use json::validation::{Checked, USize64};
use relief_tangent::Method;

use super::{GltfError, GltfFile, prim_name};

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

impl GltfFile {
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
    #[allow(clippy::too_many_arguments)]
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
}
