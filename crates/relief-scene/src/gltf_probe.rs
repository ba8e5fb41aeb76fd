//! Just enough of glTF to plan: which primitives have UVs, normals and tangents, and which files
//! hold the mesh's bytes. Only the JSON is read (from `.gltf`, or from a `.glb`'s first chunk), so
//! planning never loads vertex buffers.

use std::path::{Path, PathBuf};

use crate::SceneError;

/// What the planner needs to know about one glTF primitive.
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

/// The parts of a glTF file the planner uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GltfInfo {
    /// Every primitive of every mesh.
    pub primitives: Vec<PrimitiveInfo>,
    /// The files that hold the mesh: the glTF itself and the external buffers it names.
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

fn bad(path: &Path, message: impl Into<String>) -> SceneError {
    SceneError::BadFile { file: path.to_path_buf(), source: message.into().into() }
}

/// Reads the JSON of a `.gltf` or `.glb` file and lists its primitives.
///
/// # Errors
/// [`SceneError::BadFile`] when the file cannot be read, is neither glTF JSON nor GLB, or has no
/// mesh.
pub fn probe(path: &Path) -> Result<GltfInfo, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| bad(path, format!("cannot read: {e}")))?;
    let json: &[u8] = if bytes.starts_with(b"glTF") {
        // GLB: 12-byte header, then chunk 0 (length, type "JSON", data).
        if bytes.len() < 20 || &bytes[16..20] != b"JSON" {
            return Err(bad(path, "a GLB file whose first chunk is not JSON"));
        }
        let len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
        bytes.get(20..20usize.saturating_add(len)).ok_or_else(|| bad(path, "a GLB file cut short"))?
    } else {
        &bytes
    };
    let doc: serde_json::Value =
        serde_json::from_slice(json).map_err(|e| bad(path, format!("not a glTF file: {e}")))?;
    let meshes = doc.get("meshes").and_then(|m| m.as_array()).filter(|m| !m.is_empty());
    let meshes = meshes.ok_or_else(|| bad(path, "the glTF file has no mesh"))?;
    let mut primitives = Vec::new();
    for (mi, mesh) in meshes.iter().enumerate() {
        let name = mesh.get("name").and_then(|n| n.as_str()).unwrap_or("").to_string();
        let prims = mesh.get("primitives").and_then(|p| p.as_array()).cloned().unwrap_or_default();
        for (pi, prim) in prims.iter().enumerate() {
            let attrs = prim.get("attributes");
            let has = |k: &str| attrs.and_then(|a| a.get(k)).is_some();
            let has_normal = has("NORMAL");
            primitives.push(PrimitiveInfo {
                mesh: mi,
                name: name.clone(),
                primitive: pi,
                has_uv: has("TEXCOORD_0"),
                has_normal,
                has_tangent: has_normal && has("TANGENT"),
            });
        }
    }
    if primitives.is_empty() {
        return Err(bad(path, "the glTF file's meshes have no primitives"));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut files = vec![path.to_path_buf()];
    for buffer in doc.get("buffers").and_then(|b| b.as_array()).into_iter().flatten() {
        if let Some(uri) = buffer.get("uri").and_then(|u| u.as_str()) {
            // Embedded data URIs are part of the JSON, hashed with the file itself.
            if !uri.starts_with("data:") {
                files.push(dir.join(uri));
            }
        }
    }
    Ok(GltfInfo { primitives, files })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("relief-scene-probe-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn reads_attributes_from_gltf_and_glb() {
        let dir = tmp("attrs");
        let json = br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"m.bin","byteLength":4}],
            "meshes":[{"name":"Rock","primitives":[
              {"attributes":{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},
              {"attributes":{"POSITION":0,"TANGENT":3}}]}]}"#;
        let p = write(&dir, "m.gltf", json);
        let info = probe(&p).unwrap();
        assert_eq!(info.primitives.len(), 2);
        assert!(info.primitives[0].has_uv && info.primitives[0].has_normal && !info.primitives[0].has_tangent);
        // TANGENT without NORMAL does not count (glTF 2.0, 3.7.2.1).
        assert!(!info.primitives[1].has_uv && !info.primitives[1].has_tangent);
        assert_eq!(info.files, vec![p.clone(), dir.join("m.bin")]);
        assert_eq!(info.primitives[1].describe(), "mesh 0 ('Rock') primitive 1");

        let mut glb = b"glTF".to_vec();
        glb.extend_from_slice(&2u32.to_le_bytes());
        glb.extend_from_slice(&(20 + json.len() as u32).to_le_bytes());
        glb.extend_from_slice(&(json.len() as u32).to_le_bytes());
        glb.extend_from_slice(b"JSON");
        glb.extend_from_slice(json);
        let g = write(&dir, "m.glb", &glb);
        assert_eq!(probe(&g).unwrap().primitives, info.primitives);
    }

    #[test]
    fn refuses_what_is_not_a_mesh() {
        let dir = tmp("bad");
        for (name, bytes) in [
            ("a.gltf", &b"not json"[..]),
            ("b.gltf", &br#"{"asset":{"version":"2.0"}}"#[..]),
            ("c.glb", &b"glTFxxxxyyyyzzzzBIN\0"[..]),
            ("d.glb", &b"glTF\x02\0\0\0\0\0\0\0\xff\xff\0\0JSON{}"[..]),
        ] {
            let p = write(&dir, name, bytes);
            assert!(matches!(probe(&p), Err(SceneError::BadFile { .. })), "{name}");
        }
        assert!(probe(&dir.join("none.gltf")).is_err());
    }
}
