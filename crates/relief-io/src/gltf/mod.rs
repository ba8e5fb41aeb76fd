//! glTF 2.0 in and out: read meshes (glTF or GLB) for tangent generation, write them back with
//! `TANGENT` added, and [`probe`] a file's primitives from its JSON alone, for planning; read each
//! primitive's material ([`GltfFile::primitive_material`], a [`GltfMaterial`]) and decode the
//! texture images it names ([`GltfFile::texture_image`]).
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
//!
//! # Errors
//! Every failure is a [`GltfError`]. A message names the file (or, for a primitive's data, the
//! primitive) and what is wrong; the underlying cause, where there is one, is the error's
//! [`source`](std::error::Error::source), not repeated in the message.

use std::path::{Path, PathBuf};

/// The gltf crate's JSON types, which [`GltfFile::json`], [`GltfFile::json_mut`] and the material
/// builder take (re-exported so that callers name the very same types).
pub use ::gltf::json;
use relief_tangent::TangentError;

use crate::IoError;

mod build;
mod instances;
mod material;
mod probe;
mod read;
mod tangents;
mod write;

pub use build::{ImageSource, IndexFormat, PrimitiveSpec, encode_png};
pub use instances::MeshInstance;
pub use material::{
    AlphaMode, GltfMaterial, MAX_TRANSFORM, ReliefExtras, SUPPORTED_EXTENSIONS, Sampler, TextureError, TextureImage, TextureRef,
    TextureTransform,
};
pub use probe::{GltfInfo, PrimitiveInfo, probe};
pub use tangents::{PrimitiveAction, PrimitiveReport, TangentOptions};

#[cfg(test)]
mod tests;

/// Why a glTF file could not be read, converted or written.
#[derive(Debug, thiserror::Error)]
pub enum GltfError {
    /// The file could not be read or written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// The file (or, from [`GltfFile::from_slice`], the bytes) is not valid glTF, or one of its
    /// buffers cannot be loaded.
    #[error("{}not a valid glTF/GLB file", file_prefix(path.as_deref()))]
    Parse {
        /// The file; `None` for bytes handed to [`GltfFile::from_slice`].
        path: Option<PathBuf>,
        /// What is wrong.
        #[source]
        source: ParseError,
    },
    /// The document could not be turned into glTF or GLB bytes.
    #[error("{}cannot encode the document", file_prefix(path.as_deref()))]
    Encode {
        /// The output; `None` for [`GltfFile::to_bytes`].
        path: Option<PathBuf>,
        /// What failed.
        #[source]
        source: EncodeError,
    },
    /// The file is valid glTF but has no mesh primitive (what [`probe`] is asked about).
    #[error("{}: the glTF file has no mesh primitive", path.display())]
    NoMesh {
        /// The file.
        path: PathBuf,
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
    #[error("{prim}: cannot make its tangents")]
    Tangent {
        /// The primitive.
        prim: String,
        /// The cause.
        #[source]
        source: TangentError,
    },
    /// A texture a material uses cannot be loaded (a missing or corrupt image).
    #[error("{material}: texture {texture} cannot be loaded")]
    Texture {
        /// The material, as `material M ("name")`.
        material: String,
        /// The texture's index.
        texture: usize,
        /// Why (it names the image file, or the embedded image).
        #[source]
        source: TextureError,
    },
    /// The output's extension is neither `.gltf` nor `.glb`.
    #[error("{}: unknown output format (use .gltf or .glb)", path.display())]
    UnknownExtension {
        /// The output.
        path: PathBuf,
    },
}

/// `"file: "`, or nothing for bytes that came from no file.
fn file_prefix(path: Option<&Path>) -> String {
    path.map(|p| format!("{}: ", p.display())).unwrap_or_default()
}

/// Why bytes are not a glTF document relief can load: the source of [`GltfError::Parse`].
#[derive(Debug, thiserror::Error)]
pub enum ParseError {
    /// The bytes start like GLB but stop inside its 12-byte header.
    #[error("the GLB header is cut off ({len} of 12 bytes)")]
    GlbHeaderCut {
        /// How many bytes there are.
        len: usize,
    },
    /// The GLB header declares a total length shorter than the header itself.
    #[error("the GLB header declares a total length of {length} bytes, less than the header's 12")]
    GlbLength {
        /// The declared length.
        length: u32,
    },
    /// The gltf crate could not parse the GLB container or the JSON.
    #[error(transparent)]
    Syntax(::gltf::Error),
    /// A primitive's `POSITION` names an accessor past the accessor list.
    #[error("mesh {mesh} primitive {primitive}: POSITION names accessor {accessor}, but there are {accessors}")]
    PositionAccessor {
        /// Mesh index.
        mesh: usize,
        /// Primitive index within the mesh.
        primitive: usize,
        /// The accessor named.
        accessor: usize,
        /// How many accessors the document has.
        accessors: usize,
    },
    /// A relative buffer URI that is not UTF-8 once percent-decoded.
    #[error("buffer {buffer}: its URI is not UTF-8 once percent-decoded")]
    BufferUri {
        /// Buffer index.
        buffer: usize,
    },
    /// The document breaks glTF's rules (the gltf crate's validation).
    #[error(transparent)]
    Invalid(::gltf::Error),
    /// A buffer could not be loaded (a missing file, a bad data URI, a length that lies).
    #[error("a buffer cannot be loaded")]
    Buffers(#[source] ::gltf::Error),
}

/// Why a document could not be encoded: the source of [`GltfError::Encode`].
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    /// The JSON could not be serialised.
    #[error(transparent)]
    Json(json::Error),
    /// The GLB container could not be assembled.
    #[error(transparent)]
    Glb(::gltf::Error),
}

/// The most bytes one accessor may decode to (4 GiB); a larger claim is refused as malformed
/// before anything is allocated.
const MAX_ACCESSOR_BYTES: usize = 1 << 32;

/// A glTF document with its buffers loaded, ready to be changed and written.
#[derive(Debug, Clone)]
pub struct GltfFile {
    root: json::Root,
    buffers: Vec<Vec<u8>>,
}

impl GltfFile {
    /// The document (read-only).
    pub fn json(&self) -> &json::Root {
        &self.root
    }
}

/// `mesh M ("name") primitive P`, for messages.
fn prim_name(root: &json::Root, mesh: usize, prim: usize) -> String {
    match root.meshes.get(mesh).and_then(|m| m.name.as_deref()) {
        Some(n) => format!("mesh {mesh} (\"{n}\") primitive {prim}"),
        None => format!("mesh {mesh} primitive {prim}"),
    }
}
