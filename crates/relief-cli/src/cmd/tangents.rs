//! `relief tangents`: add MikkTSpace tangents to a glTF or GLB file.

use std::path::PathBuf;

use relief_io::gltf::{GltfError, GltfFile, PrimitiveAction, TangentOptions};
use relief_tangent::Method;

use crate::error::{CliError, CliResult};

/// Which tangent algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// MikkTSpace, exactly as bakers compute it (splits vertices at mirrored seams).
    Mikktspace,
    /// Per-vertex accumulation: faster, never splits, not exact at UV seams.
    Fast,
}

/// Arguments of `relief tangents`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The input .gltf or .glb.
    pub input: PathBuf,
    /// The output .gltf (buffer embedded) or .glb; never the input.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The tangent algorithm.
    #[arg(long, value_enum, default_value = "mikktspace")]
    pub method: MethodArg,
    /// Keep the tangents a primitive already has (where it also has normals).
    #[arg(long)]
    pub keep_existing: bool,
    /// Give every triangle primitive tangents, not only those with a normal texture.
    #[arg(long)]
    pub all: bool,
}

/// Runs `relief tangents`.
pub fn run(args: Args) -> CliResult {
    relief_io::ensure_not_input(&args.output, &[&args.input]).map_err(CliError::failed)?;
    let ext = args.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("gltf" | "glb")) {
        return Err(CliError::usage(format!("{}: the output must end in .gltf or .glb", args.output.display())));
    }
    let in_err = |e: GltfError| match e {
        GltfError::Io(e) => CliError::failed(e),
        GltfError::Parse { .. } => CliError::failed(e),
        other => CliError::file(&args.input, other),
    };
    let mut file = GltfFile::read(&args.input).map_err(in_err)?;
    let options = TangentOptions {
        method: match args.method {
            MethodArg::Mikktspace => Method::MikkTSpace,
            MethodArg::Fast => Method::Fast,
        },
        keep_existing: args.keep_existing,
        all_primitives: args.all,
    };
    let reports = file.add_tangents(options).map_err(in_err)?;
    file.write(&args.output).map_err(|e| match e {
        GltfError::Io(e) => CliError::failed(e),
        other => CliError::file(&args.output, other),
    })?;
    for r in &reports {
        let name = r.name.as_deref().map(|n| format!(" \"{n}\"")).unwrap_or_default();
        let what = match r.action {
            PrimitiveAction::Generated => format!(
                "{} -> {} vertices, {} corners fell back",
                r.vertices_before, r.vertices_after, r.fallback_corners
            ),
            PrimitiveAction::KeptExisting => format!("{} vertices, kept its own tangents", r.vertices_before),
            PrimitiveAction::Skipped(why) => format!("{} vertices, skipped ({why})", r.vertices_before),
        };
        println!("mesh {}{name} primitive {}: {what}", r.mesh, r.primitive);
    }
    if !reports.iter().any(|r| r.action == PrimitiveAction::Generated) {
        println!("no primitive needed tangents (none has a normal texture; use --all for every primitive)");
    }
    Ok(())
}
