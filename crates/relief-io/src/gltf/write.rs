//! Writing: the document with its buffers merged into one, as GLB or as glTF with the buffer
//! embedded, written atomically.

use std::path::Path;

use ::gltf::json;
use json::validation::USize64;

use super::{EncodeError, GltfError, GltfFile};
use crate::write_atomic;

/// The document as JSON. gltf-json 1.4 leaves a scene's empty `nodes` out when it writes but
/// requires the field when it reads, so a document with an empty scene would not read back (found
/// by the `gltf_tangents` fuzz target); it is written as `[]`, as such an input had it.
fn json_bytes(root: &json::Root, pretty: bool) -> Result<Vec<u8>, EncodeError> {
    let mut v = json::serialize::to_value(root).map_err(EncodeError::Json)?;
    if let Some(scenes) = v.get_mut("scenes").and_then(json::Value::as_array_mut) {
        for scene in scenes.iter_mut().filter_map(json::Value::as_object_mut) {
            scene.entry("nodes").or_insert_with(|| json::Value::Array(Vec::new()));
        }
    }
    let bytes = if pretty { json::serialize::to_vec_pretty(&v) } else { json::serialize::to_vec(&v) };
    bytes.map_err(EncodeError::Json)
}

impl GltfFile {
    /// The document with all buffers merged into one (views re-pointed), and that buffer's bytes.
    fn merged(&self) -> (json::Root, Vec<u8>) {
        let mut root = self.root.clone();
        let mut data = Vec::new();
        let mut offsets = Vec::new();
        for b in &self.buffers {
            while !data.len().is_multiple_of(8) {
                data.push(0);
            }
            offsets.push(data.len() as u64);
            data.extend_from_slice(b);
        }
        while !data.len().is_multiple_of(4) {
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
    ///
    /// # Errors
    /// [`GltfError::Encode`] (with no path) when the JSON or the GLB container cannot be made.
    pub fn to_bytes(&self, glb: bool) -> Result<Vec<u8>, GltfError> {
        self.encode(glb).map_err(|source| GltfError::Encode { path: None, source })
    }

    fn encode(&self, glb: bool) -> Result<Vec<u8>, EncodeError> {
        let (mut root, data) = self.merged();
        if glb {
            let json = json_bytes(&root, false)?;
            let g = ::gltf::binary::Glb {
                header: ::gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
                json: json.into(),
                bin: (!data.is_empty()).then(|| data.into()),
            };
            g.to_vec().map_err(EncodeError::Glb)
        } else {
            if let Some(b) = root.buffers.first_mut() {
                b.uri = Some(format!("data:application/octet-stream;base64,{}", base64(&data)));
            }
            json_bytes(&root, true)
        }
    }

    /// Writes `.glb` or `.gltf` (by the extension) atomically.
    ///
    /// # Errors
    /// [`GltfError::UnknownExtension`] for another extension, [`GltfError::Encode`] naming the
    /// output, [`GltfError::Io`] when it cannot be written.
    pub fn write(&self, path: &Path) -> Result<(), GltfError> {
        let glb = match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("glb") => true,
            Some("gltf") => false,
            _ => return Err(GltfError::UnknownExtension { path: path.to_path_buf() }),
        };
        let bytes = self.encode(glb).map_err(|source| GltfError::Encode { path: Some(path.to_path_buf()), source })?;
        write_atomic(path, |f| std::io::Write::write_all(f, &bytes))?;
        Ok(())
    }
}

/// Standard base64 with padding (RFC 4648), for data URIs.
pub(super) fn base64(data: &[u8]) -> String {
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
