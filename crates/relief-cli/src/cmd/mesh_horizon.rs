//! `relief horizon HEIGHT --mesh MODEL.glb|SHAPE`: the horizon maps (and the AO map) baked on a
//! mesh displaced by the heights (relief-bake), instead of on the flat plane.
//!
//! The mesh is a glTF/GLB file (every primitive, placed where the file's nodes put it, with its
//! own tangents or MikkTSpace's) or a built-in shape (`sphere`, `torus`, `cube`, `plane`, the
//! renderer's own triangles), read by relief-scene's `mesh_bake` exactly as a scene's mesh is.

use std::path::{Path, PathBuf};

use relief_bake::WorldScale;
use relief_bake::horizon::{MeshHorizon, MeshHorizonOptions};
use relief_field::Surface;
use relief_scene::{MeshSource, Primitive};

use crate::error::CliError;

/// `--world-scale`: `mesh`, `island` or a number of world units per UV unit.
pub fn world_scale_arg(s: &str) -> Result<WorldScale, String> {
    match s {
        "mesh" => Ok(WorldScale::PerMesh),
        "island" => Ok(WorldScale::PerIsland),
        _ => match s.parse::<f32>() {
            Ok(v) if v.is_finite() && v > 0.0 => Ok(WorldScale::Fixed(v)),
            _ => Err(format!("`{s}` is not `mesh`, `island` or a number above 0")),
        },
    }
}

/// The mesh named by `--mesh`: a built-in shape's name, else a glTF or GLB file.
///
/// # Errors
/// The file cannot be probed.
pub fn mesh_source(name: &str) -> Result<MeshSource, CliError> {
    for p in [Primitive::Sphere, Primitive::Plane, Primitive::Cube, Primitive::Torus] {
        if name == p.name() {
            return Ok(MeshSource::Primitive(p));
        }
    }
    let path = PathBuf::from(name);
    let info = relief_io::gltf::probe(&path).map_err(|e| CliError::file(&path, e))?;
    if !info.all_have_uv() {
        return Err(CliError::file(&path, "a mesh bake needs texture coordinates on every primitive"));
    }
    Ok(MeshSource::Gltf { path, info })
}

/// The input files a mesh source reads (outputs must not overwrite them).
#[must_use]
pub fn mesh_files(mesh: &MeshSource) -> Vec<&Path> {
    match mesh {
        MeshSource::Primitive(_) => Vec::new(),
        MeshSource::Gltf { info, .. } => info.files.iter().map(PathBuf::as_path).collect(),
    }
}

/// Bakes `surface` on `mesh` with `options` (their AO azimuths, if any, give the AO map too).
///
/// # Errors
/// The mesh cannot be read, or the bake refuses it (no UVs or normals, a non-finite value).
pub fn bake(mesh: &MeshSource, surface: &Surface, options: &MeshHorizonOptions) -> Result<MeshHorizon, CliError> {
    let split = relief_scene::mesh_bake::split_mesh(mesh, 1.0).map_err(|e| match mesh {
        MeshSource::Gltf { path, .. } => CliError::file(path, e),
        MeshSource::Primitive(_) => CliError::failed(e),
    })?;
    let baked = relief_bake::horizon::bake(&split, surface, options).map_err(CliError::usage)?;
    let r = &baked.atlas;
    if r.overlapping_texels > 0 || !r.zero_area_triangles.is_empty() {
        // Reported, not refused: each texel takes its first use.
        eprintln!(
            "note: {} texels are used by more than one triangle (overlapping or repeating UVs: each takes its first use), \
             {} triangles have zero UV area",
            r.overlapping_texels,
            r.zero_area_triangles.len()
        );
    }
    Ok(baked)
}
