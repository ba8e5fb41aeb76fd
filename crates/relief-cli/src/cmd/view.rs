//! `relief view [SCENE] [--size WxH] [--technique T]`: the scene in a window, to orbit, move the
//! light and switch techniques live (see relief-view's docs for the keys). Without a scene it
//! shows the demo's bumpy sphere.

use std::path::{Path, PathBuf};

use relief_scene::Scene;

use crate::cmd::plan::{cache_arg, technique_arg, with_technique_arg};
use crate::cmd::render::size_arg;
use crate::error::{CliError, CliResult};

/// Arguments of `relief view`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (TOML), or a glTF model (.glb, .gltf) framed by a default camera and
    /// lights [default: the demo's normal-mapped bumpy sphere].
    pub scene: Option<PathBuf>,
    /// Window size, e.g. 800x600 [default: the scene's].
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Start with this technique instead of the scene's (none, normal, offset, offset-limited,
    /// steep, pom, relief, secant, cone, relaxed-cone, maxmip, slope, slope-limited,
    /// slope-iterated, curved-relief).
    #[arg(long)]
    pub technique: Option<String>,
    /// The bake cache [default: $RELIEF_CACHE, else the user's cache folder /relief].
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Where the screenshot key (c) writes its PNGs.
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub screenshots: PathBuf,
}

/// The demo's tile of the normal-mapped sphere.
const DEMO_TILE: &str = "02-sphere-normal";

fn demo_sphere() -> Result<Scene, CliError> {
    let tile = crate::cmd::demo::tiles()
        .into_iter()
        .find(|t| t.file == DEMO_TILE)
        .ok_or_else(|| CliError::failed(format!("the demo has no tile {DEMO_TILE}")))?;
    Scene::from_toml(&tile.toml, Path::new("(demo sphere)")).map_err(CliError::failed)
}

/// Runs `relief view`.
pub fn run(args: Args) -> CliResult {
    let technique = args.technique.as_deref().map(technique_arg).transpose()?;
    let size = args.size.as_deref().map(size_arg).transpose()?;
    let mut model = None;
    let (scene, title) = match &args.scene {
        Some(path) => {
            let scene = if crate::cmd::model::is_model(path) {
                let (scene, m) = crate::cmd::model::view_model(path)?;
                model = Some(m);
                scene
            } else {
                let scene = Scene::load(path).map_err(CliError::failed)?;
                if scene.model_materials.is_some() {
                    // [materials] tables: the glTF mesh with its own materials.
                    let m = relief_scene::Model::from_scene(&scene).map_err(CliError::failed)?;
                    let scene = crate::cmd::model::view_scene_of(&m);
                    model = Some(m);
                    scene
                } else {
                    scene
                }
            };
            let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
            (scene, name)
        }
        None => (demo_sphere()?, "demo sphere".to_string()),
    };
    let mut options = relief_view::ViewOptions::new(with_technique_arg(scene, technique)?, title);
    options.model = model;
    options.size = size;
    options.cache = cache_arg(args.cache)?;
    options.screenshots = args.screenshots;
    relief_view::run(options).map_err(CliError::failed)
}
