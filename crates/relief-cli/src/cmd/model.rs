//! `relief render model.glb` and `relief view model.glb`: a glTF model opened with no scene file
//! (relief-scene's `Model`: a default camera and lights, every primitive with its own material).
//! The extension decides: `.glb` and `.gltf` are models, anything else is a scene file.

use std::path::{Path, PathBuf};
use std::time::Instant;

use relief_scene::{HeightOverride, MaterialKey, Model, SceneError, Shadows};

use crate::cmd::plan::{cache_arg, technique_arg};
use crate::cmd::render::{bake, bake_summary, renderer, size_arg};
use crate::error::{CliError, CliResult};

/// Whether `path` names a glTF model (`.glb` or `.gltf`, any case) rather than a scene file.
pub fn is_model(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"))
}

/// What `relief render MODEL` takes beyond the picture: the technique, shadows, heights named
/// for materials, the renderer switches and the cache.
#[derive(Debug)]
pub struct ModelArgs<'a> {
    /// `--technique`.
    pub technique: Option<&'a str>,
    /// `--shadows`.
    pub shadows: Option<Shadows>,
    /// `--height-map MATERIAL=FILE`, each.
    pub height_maps: &'a [String],
    /// The renderer switches.
    pub flags: &'a crate::cmd::render_flags::RenderFlags,
    /// `--cache`.
    pub cache: Option<PathBuf>,
}

/// `MATERIAL=FILE`: a material's name (or index, all digits) and its height map.
pub fn height_map_arg(text: &str) -> Result<HeightOverride, CliError> {
    let (k, f) = text
        .split_once('=')
        .filter(|(k, f)| !k.is_empty() && !f.is_empty())
        .ok_or_else(|| CliError::usage(format!("--height-map wants MATERIAL=FILE (a material's name or index), got `{text}`")))?;
    Ok(HeightOverride { material: MaterialKey::parse(k), height_map: Some(PathBuf::from(f)), depth: false, amplitude: None })
}

/// Loads the model with the heights, technique, shadows and switches asked for, and says once on
/// stderr which of its extensions relief does not read and what of its materials is not drawn.
pub fn load(path: &Path, args: &ModelArgs<'_>) -> Result<Model, CliError> {
    let technique = args.technique.map(technique_arg).transpose()?;
    let heights = args.height_maps.iter().map(|h| height_map_arg(h)).collect::<Result<Vec<_>, _>>()?;
    let mut model = Model::load(path).map_err(CliError::failed)?;
    if !heights.is_empty() {
        model = model.with_heights(&heights).map_err(|e| match e {
            SceneError::Conflict { .. } => CliError::usage(e),
            e => CliError::failed(e),
        })?;
    }
    if let Some(t) = technique {
        model = model.with_technique(t).map_err(CliError::usage)?;
    }
    if let Some(s) = args.shadows {
        model.scene.shadows = s;
    }
    model.scene = args.flags.apply(model.scene)?;
    let shadows = model.scene.shadows;
    model = model.with_shadows(shadows).map_err(CliError::usage)?;
    if !model.unsupported_extensions.is_empty() {
        eprintln!("relief: {} uses extensions relief does not read: {}", path.display(), model.unsupported_extensions.join(", "));
    }
    for note in &model.notes {
        eprintln!("relief: {}: {note}", path.display());
    }
    Ok(model)
}

/// What `relief view MODEL` shows: the model, each part with its own material, and the scene
/// the viewer's keys change (the model's framing camera and lights, its technique), which lets
/// every technique be asked for (the model says per part what it can trace).
pub fn view_model(path: &Path) -> Result<(relief_scene::Scene, Model), CliError> {
    let args = ModelArgs { technique: None, shadows: None, height_maps: &[], flags: &Default::default(), cache: None };
    let model = load(path, &args)?;
    Ok((view_scene_of(&model), model))
}

/// The viewer's scene for `model`: its own, marked as drawing the model's materials.
pub fn view_scene_of(model: &Model) -> relief_scene::Scene {
    relief_scene::Scene { model_materials: Some(Vec::new()), ..model.scene.clone() }
}

/// `relief render MODEL -o OUT.png [--size WxH] [--technique T] [--shadows KIND]
/// [--height-map MATERIAL=FILE]...`: every material's bakes planned and taken from the cache
/// where they are.
pub fn render(path: &Path, output: &Path, size: Option<&str>, args: ModelArgs<'_>) -> CliResult {
    let size = size.map(size_arg).transpose()?;
    let model = load(path, &args)?;
    draw(model, &[], output, size, args.cache)
}

/// Bakes what the model's materials need (from the cache where it can), draws it and writes
/// the picture; `also` are more files no output may replace (a scene file).
pub fn draw(mut model: Model, also: &[PathBuf], output: &Path, size: Option<(u32, u32)>, cache: Option<PathBuf>) -> CliResult {
    let (width, height) = size.unwrap_or(model.scene.size);
    let refs: Vec<&Path> = model.files.iter().chain(also).map(PathBuf::as_path).collect();
    relief_io::ensure_not_input(output, &refs).map_err(CliError::failed)?;
    let start = Instant::now();
    let renderer = renderer()?;
    let cache = cache_arg(cache)?;
    let plan = model.plan(&cache).map_err(CliError::failed)?;
    let run = bake(&plan, &cache)?;
    model.use_bakes(&plan, &run).map_err(CliError::failed)?;
    let image = model.render(&renderer, width, height).map_err(CliError::failed)?;
    image.write_png(output).map_err(CliError::failed)?;
    println!(
        "relief render: {} {width}x{height} `{}` {} part(s) on {} in {:.2} s; {}",
        output.display(),
        model.scene.technique,
        model.parts.len(),
        renderer.adapter_info().summary(),
        start.elapsed().as_secs_f64(),
        bake_summary(&plan, &run)
    );
    Ok(())
}
