//! `relief bake-normals`: a normal map of a detailed (high-poly) model, baked into the UV layout
//! and MikkTSpace frame of its low-poly version (relief-bake's `normals`).

use std::path::{Path, PathBuf};

use glam::{Mat3, Vec3, Vec4};
use relief_io::gltf::{GltfError, GltfFile, probe};
use relief_normal::YConvention;
use relief_tangent::{Faces, Mesh, Method, SplitMesh, tangent_mesh};

use crate::cmd::normal::{FormatArg, output_format, to_raster};
use crate::error::{CliError, CliResult};

/// Arguments of `relief bake-normals`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The low-poly model (.gltf or .glb) whose UV layout and tangent frame the map is for; its
    /// tangents are used where it has them, MikkTSpace's where not.
    pub low: PathBuf,
    /// The high-poly model (.gltf or .glb) whose normals are baked, in the same place as the low.
    pub high: PathBuf,
    /// Where to write the normal map (.png or .exr).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Texels across and down.
    #[arg(long, default_value_t = 1024)]
    pub size: u32,
    /// Texels of gutter (dilation) around the UV islands.
    #[arg(long, default_value_t = relief_bake::atlas::AtlasOptions::DEFAULT_GUTTER)]
    pub gutter: u32,
    /// How far from the low surface, both ways along its normal, the high surface is searched
    /// (model units); by default 5% of the low model's bounding-box diagonal.
    // allow_hyphen_values: a negative value must reach the one-line check, not clap's usage dump.
    #[arg(long, allow_hyphen_values = true)]
    pub max_distance: Option<f32>,
    /// Write DirectX-style normals (green points down the picture); the default is OpenGL/glTF.
    #[arg(long)]
    pub y_down: bool,
    /// Output encoding; by default png8 for .png and exr for .exr.
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
}

/// Every primitive of the file's scene in one mesh, in the scene's space (node transforms
/// applied), with each primitive's tangents (the file's, else MikkTSpace's) when `tangents`.
fn read_model(path: &Path, tangents: bool) -> Result<SplitMesh, CliError> {
    let err = |e: GltfError| match e {
        GltfError::Io(e) => CliError::failed(e),
        GltfError::Parse { .. } | GltfError::NoMesh { .. } => CliError::failed(e),
        other => CliError::file(path, other),
    };
    // The file's own description first: a mesh without normals or UVs is refused by name
    // (relief-io would make flat normals up, and the bake is of the normals).
    let info = probe(path).map_err(err)?;
    for p in &info.primitives {
        if !p.has_normal {
            return Err(CliError::file(path, format!("{} has no NORMAL: a normal bake needs the model's normals", p.describe())));
        }
        if !p.has_uv {
            // The low model's UV layout is the map's; relief-io reads a high model's meshes
            // with their UVs too (it cannot read one without yet).
            let why = if tangents { "the map is baked into its UV layout" } else { "relief reads models with UVs only" };
            return Err(CliError::file(path, format!("{} has no TEXCOORD_0 UVs: {why}", p.describe())));
        }
    }
    let file = GltfFile::read(path).map_err(err)?;
    let mut out = SplitMesh { mesh: Mesh { faces: Faces::Triangles, ..Mesh::default() }, tangents: Vec::new(), source: Vec::new(), fallback_corners: 0 };
    for instance in file.mesh_instances().map_err(err)? {
        let count = file.json().meshes.get(instance.mesh).map_or(0, |m| m.primitives.len());
        for primitive in 0..count {
            let (mesh, _) = file.primitive_mesh(instance.mesh, primitive).map_err(err)?;
            let split = if !tangents {
                let n = mesh.positions.len();
                SplitMesh { mesh, tangents: vec![[1.0, 0.0, 0.0, 1.0]; n], source: (0..n as u32).collect(), fallback_corners: 0 }
            } else if let Some(t) = file.primitive_tangents(instance.mesh, primitive).map_err(err)?.filter(|t| t.len() == mesh.positions.len()) {
                let n = mesh.positions.len();
                SplitMesh { mesh, tangents: t, source: (0..n as u32).collect(), fallback_corners: 0 }
            } else {
                tangent_mesh(&mesh, Method::MikkTSpace).map_err(|e| CliError::file(path, e))?
            };
            append(&mut out, &split, instance.transform);
        }
    }
    Ok(out)
}

/// Appends `part` placed by `transform`, its normal and tangent transformed as the renderer's
/// vertex stage does (the transform's scale taken out, so their lengths stay the file's).
fn append(out: &mut SplitMesh, part: &SplitMesh, transform: glam::Mat4) {
    let lin = Mat3::from_mat4(transform);
    let det = lin.determinant();
    let s = det.abs().cbrt();
    let s = if s > 1e-12 && s < 1e12 { s } else { 1.0 };
    let normal = if det != 0.0 { lin.inverse().transpose() * s } else { Mat3::IDENTITY };
    let flip = if det < 0.0 { -1.0 } else { 1.0 };
    let base = out.mesh.positions.len() as u32;
    let m = &part.mesh;
    out.mesh.positions.extend(m.positions.iter().map(|&p| transform.transform_point3(Vec3::from(p)).to_array()));
    out.mesh.normals.extend(m.normals.iter().map(|&n| (normal * Vec3::from(n)).to_array()));
    out.mesh.uvs.extend_from_slice(&m.uvs);
    out.mesh.indices.extend(m.triangulated().iter().map(|i| i + base));
    out.tangents.extend(part.tangents.iter().map(|&t| {
        let t = Vec4::from(t);
        (lin * t.truncate() / s).extend(t.w * flip).to_array()
    }));
    out.source.extend((0..m.positions.len() as u32).map(|i| i + base));
}

/// Runs `relief bake-normals`.
pub fn run(args: Args) -> CliResult {
    let format = output_format(&args.output, args.format)?;
    if args.size == 0 || args.size > 16384 {
        return Err(CliError::usage(format!("--size must be 1 to 16384, got {}", args.size)));
    }
    if let Some(d) = args.max_distance
        && !(d.is_finite() && d > 0.0)
    {
        return Err(CliError::usage(format!("--max-distance must be finite and > 0, got {d}")));
    }
    relief_io::ensure_not_input(&args.output, &[&args.low, &args.high]).map_err(CliError::failed)?;
    let low = read_model(&args.low, true)?;
    let high = read_model(&args.high, false)?.mesh;
    let options = relief_bake::normals::NormalBakeOptions {
        atlas: relief_bake::atlas::AtlasOptions { width: args.size, height: args.size, gutter: args.gutter },
        max_distance: args.max_distance,
    };
    let baked = relief_bake::normals::bake(&low, &high, &options).map_err(|e| match e {
        relief_bake::normals::NormalBakeError::Low(_) => CliError::file(&args.low, e),
        relief_bake::normals::NormalBakeError::HighNoNormals { .. }
        | relief_bake::normals::NormalBakeError::HighEmpty
        | relief_bake::normals::NormalBakeError::HighMesh(_)
        | relief_bake::normals::NormalBakeError::Scene(_) => CliError::file(&args.high, e),
        other => CliError::failed(other),
    })?;
    let y = if args.y_down { YConvention::Down } else { YConvention::Up };
    let (raster, enc) = to_raster(&baked.map, format, y)?;
    let write = relief_io::WriteOptions::default();
    relief_io::write_raster_with(&args.output, &raster, enc, &write).map_err(CliError::failed)?;
    let r = &baked.report;
    println!(
        "baked {} texels of {}x{} ({} covered, {} gutter): {} missed the high mesh within {} (filled flat), {} overlapping texels, {} degenerate frames",
        r.texels, args.size, args.size, r.atlas.covered, r.atlas.gutter, r.misses, r.max_distance, r.atlas.overlapping_texels, r.degenerate_frames
    );
    Ok(())
}
