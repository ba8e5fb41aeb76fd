//! `relief plan SCENE`: print what rendering a scene (or, with `--export`, baking its files) would
//! bake, what is already cached, and which pipeline variants it would compile, without doing any
//! of it.

use std::path::PathBuf;

use relief_render::Technique;
use relief_scene::{Cache, MeshSource, Plan, Purpose, Scene};

use crate::error::{CliError, CliResult};

/// Arguments of `relief plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Plan with this technique instead of the scene's (none, normal, offset, offset-limited,
    /// steep, pom, relief, secant, cone, relaxed-cone, maxmip, slope, slope-limited,
    /// slope-iterated, curved-relief).
    #[arg(long)]
    pub technique: Option<String>,
    /// The bake cache [default: $RELIEF_CACHE, else the user's cache folder /relief].
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Plan `relief bake`'s files (with the ambient-occlusion map, without mip chains) instead of
    /// a render.
    #[arg(long)]
    pub export: bool,
}

/// A technique named on the command line, or a usage error listing the names.
pub fn technique_arg(name: &str) -> Result<Technique, CliError> {
    Technique::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Technique::ALL.iter().map(|t| t.name()).collect();
        CliError::usage(format!("unknown technique `{name}`; choose one of {}", names.join(", ")))
    })
}

/// `scene` drawn with `technique` where the command line named one (parsed by [`technique_arg`]
/// before any file is read, so a bad name is a usage error first).
pub fn with_technique_arg(scene: Scene, technique: Option<Technique>) -> Result<Scene, CliError> {
    match technique {
        Some(t) => scene.with_technique(t).map_err(CliError::usage),
        None => Ok(scene),
    }
}

/// The cache folder: the flag, else the default; its size limit from `$RELIEF_CACHE_LIMIT`, else
/// the default (a bad value is a usage error, so a typo never means "unlimited").
pub fn cache_arg(dir: Option<PathBuf>) -> Result<Cache, CliError> {
    let limit = Cache::limit_from_env().map_err(|e| CliError::usage(format!("RELIEF_CACHE_LIMIT: {e}")))?;
    Ok(Cache::new(dir.unwrap_or_else(Cache::default_dir)).with_limit(limit))
}

/// Runs `relief plan`.
pub fn run(args: Args) -> CliResult {
    let technique = args.technique.as_deref().map(technique_arg).transpose()?;
    let scene = with_technique_arg(Scene::load(&args.scene).map_err(CliError::failed)?, technique)?;
    let cache = cache_arg(args.cache)?;
    let purpose = if args.export { Purpose::Export } else { Purpose::Render };
    let plan = Plan::new(&scene, &cache, purpose).map_err(CliError::failed)?;
    println!(
        "scene {}: {} on a {}, {}x{}",
        args.scene.display(),
        scene.technique,
        match &scene.mesh {
            MeshSource::Primitive(p) => p.name().to_string(),
            MeshSource::Gltf { path, .. } => path.display().to_string(),
        },
        scene.size.0,
        scene.size.1
    );
    println!("cache {}", cache.dir().display());
    let tangent_frame = scene.technique.is_tangent_space() || scene.shadows != relief_scene::Shadows::None;
    if let MeshSource::Gltf { path, .. } = &scene.mesh
        && tangent_frame
        && !scene.mesh.has_tangents()
    {
        let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
        println!(
            "tangents: {name} has none; the renderer computes MikkTSpace tangents when it loads the mesh \
             (`relief tangents` writes them into the file)"
        );
    }
    print!("{plan}");
    Ok(())
}
