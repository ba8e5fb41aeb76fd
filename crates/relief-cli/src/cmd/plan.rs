//! `relief plan SCENE`: print what rendering a scene would bake (and what is already cached) and
//! which pipeline variants it would compile, without doing any of it.

use std::path::PathBuf;

use relief_scene::{Cache, Plan, Scene, Technique};

use crate::error::{CliError, CliResult};

/// Arguments of `relief plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Plan with this technique instead of the scene's (none, normal, offset, offset-limited,
    /// steep, pom, relief, secant, cone, relaxed-cone, maxmip).
    #[arg(long)]
    pub technique: Option<String>,
    /// The bake cache [default: $RELIEF_CACHE, else the user's cache folder /relief].
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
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

/// The cache folder: the flag, else the default.
pub fn cache_arg(dir: Option<PathBuf>) -> Cache {
    Cache::new(dir.unwrap_or_else(Cache::default_dir))
}

/// Runs `relief plan`.
pub fn run(args: Args) -> CliResult {
    let technique = args.technique.as_deref().map(technique_arg).transpose()?;
    let scene = with_technique_arg(Scene::load(&args.scene).map_err(CliError::failed)?, technique)?;
    let cache = cache_arg(args.cache);
    let plan = Plan::new(&scene, &cache).map_err(CliError::failed)?;
    println!(
        "scene {}: {} on a {}, {}x{}",
        args.scene.display(),
        scene.technique,
        match &scene.mesh {
            relief_scene::Mesh::Primitive(p) => p.name().to_string(),
            relief_scene::Mesh::Gltf { path, .. } => path.display().to_string(),
        },
        scene.size.0,
        scene.size.1
    );
    println!("cache {}", cache.dir().display());
    print!("{plan}");
    Ok(())
}
