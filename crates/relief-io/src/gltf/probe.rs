//! Just enough of a glTF file to plan with: which primitives have UVs, normals and tangents, and
//! which files hold the mesh's bytes. Only the JSON is parsed (a `.gltf`, or a `.glb`'s JSON
//! chunk); no buffer is decoded or loaded, external or embedded.

use std::path::{Path, PathBuf};

use ::gltf::json;
use json::mesh::Semantic;
use json::validation::Checked;

use super::{GltfError, read::parse_json};
use crate::IoError;

/// What a planner needs to know about one glTF primitive.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrimitiveInfo {
    /// Index of the mesh in the file.
    pub mesh: usize,
    /// The mesh's name, or `""`.
    pub name: String,
    /// Index of the primitive in its mesh.
    pub primitive: usize,
    /// Whether it has `TEXCOORD_0`.
    pub has_uv: bool,
    /// Whether it has `NORMAL`.
    pub has_normal: bool,
    /// Whether it has a `TANGENT` that counts: glTF says supplied tangents are ignored when
    /// `NORMAL` is missing, so this is false then.
    pub has_tangent: bool,
}

impl PrimitiveInfo {
    /// "mesh 0 ('Rock') primitive 1", for messages.
    #[must_use]
    pub fn describe(&self) -> String {
        if self.name.is_empty() {
            format!("mesh {} primitive {}", self.mesh, self.primitive)
        } else {
            format!("mesh {} ('{}') primitive {}", self.mesh, self.name, self.primitive)
        }
    }
}

/// The parts of a glTF file a planner uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GltfInfo {
    /// Every primitive of every mesh, in file order.
    pub primitives: Vec<PrimitiveInfo>,
    /// The files that hold the mesh: the glTF file itself, then the external buffers it names
    /// (URIs joined to the file's folder as written; data URIs are part of the file itself).
    pub files: Vec<PathBuf>,
}

impl GltfInfo {
    /// True when every primitive has UVs.
    #[must_use]
    pub fn all_have_uv(&self) -> bool {
        self.primitives.iter().all(|p| p.has_uv)
    }

    /// True when every primitive has usable tangents.
    #[must_use]
    pub fn all_have_tangents(&self) -> bool {
        self.primitives.iter().all(|p| p.has_tangent)
    }
}

/// Reads the JSON of a `.gltf` or `.glb` file and lists its primitives, without loading any
/// buffer. The document is not validated (an accessor index past the list is not noticed here):
/// [`super::GltfFile::read`] checks everything when the mesh is loaded.
///
/// # Errors
/// [`GltfError::Io`] when the file cannot be read, [`GltfError::Parse`] naming it when it is
/// neither glTF JSON nor GLB (a cut-off or lying GLB header included), [`GltfError::NoMesh`]
/// when no mesh has a primitive.
pub fn probe(path: &Path) -> Result<GltfInfo, GltfError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::read(path, source))?;
    let (root, _) =
        parse_json(&bytes).map_err(|source| GltfError::Parse { path: Some(path.to_path_buf()), source })?;
    let mut primitives = Vec::new();
    for (mi, mesh) in root.meshes.iter().enumerate() {
        let name = mesh.name.clone().unwrap_or_default();
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let has = |s: Semantic| prim.attributes.contains_key(&Checked::Valid(s));
            let has_normal = has(Semantic::Normals);
            primitives.push(PrimitiveInfo {
                mesh: mi,
                name: name.clone(),
                primitive: pi,
                has_uv: has(Semantic::TexCoords(0)),
                has_normal,
                has_tangent: has_normal && has(Semantic::Tangents),
            });
        }
    }
    if primitives.is_empty() {
        return Err(GltfError::NoMesh { path: path.to_path_buf() });
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut files = vec![path.to_path_buf()];
    for uri in root.buffers.iter().filter_map(|b| b.uri.as_deref()) {
        // Embedded data URIs are part of the JSON, and so of the file itself.
        if !uri.starts_with("data:") {
            files.push(dir.join(uri));
        }
    }
    Ok(GltfInfo { primitives, files })
}
