//! `relief render model.glb` and `relief view model.glb`: a glTF model opened with no scene file
//! (relief-scene's `Model`: a default camera and lights, every primitive with its own material).
//! The extension decides: `.glb` and `.gltf` are models, anything else is a scene file.

use std::path::{Path, PathBuf};
use std::time::Instant;

use relief_scene::Model;

use crate::cmd::plan::technique_arg;
use crate::cmd::render::{renderer, size_arg};
use crate::error::{CliError, CliResult};

/// Whether `path` names a glTF model (`.glb` or `.gltf`, any case) rather than a scene file.
pub fn is_model(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"))
}

/// Loads the model, with `--technique` applied, and says once on stderr which of its extensions
/// relief does not read and what of its materials is not drawn yet.
pub fn load(path: &Path, technique: Option<&str>) -> Result<Model, CliError> {
    let technique = technique.map(technique_arg).transpose()?;
    let mut model = Model::load(path).map_err(CliError::failed)?;
    if let Some(t) = technique {
        model = model.with_technique(t).map_err(CliError::usage)?;
    }
    if !model.unsupported_extensions.is_empty() {
        eprintln!("relief: {} uses extensions relief does not read: {}", path.display(), model.unsupported_extensions.join(", "));
    }
    for note in &model.notes {
        eprintln!("relief: {}: {note}", path.display());
    }
    Ok(model)
}

/// The scene `relief view MODEL` shows: the model framed by the default camera and lights.
/// relief-view draws one material for the whole scene, so the model's own materials are not
/// shown there yet; a line on stderr says so (and lists the extensions relief does not read).
pub fn view_scene(path: &Path) -> Result<relief_scene::Scene, CliError> {
    let scene = relief_scene::Scene::from_gltf(path).map_err(CliError::failed)?;
    let file = relief_io::gltf::GltfFile::read(path).map_err(CliError::failed)?;
    let unsupported = file.unsupported_extensions();
    if !unsupported.is_empty() {
        eprintln!("relief: {} uses extensions relief does not read: {}", path.display(), unsupported.join(", "));
    }
    eprintln!(
        "relief: {}: the viewer draws a model with one grey material for now; `relief render` draws its own materials",
        path.display()
    );
    Ok(scene)
}

/// `relief render MODEL -o OUT.png [--size WxH] [--technique T]`.
pub fn render(path: &Path, output: &Path, size: Option<&str>, technique: Option<&str>) -> CliResult {
    let size = size.map(size_arg).transpose()?;
    let model = load(path, technique)?;
    let (width, height) = size.unwrap_or(model.scene.size);
    let refs: Vec<&Path> = model.files.iter().map(PathBuf::as_path).collect();
    relief_io::ensure_not_input(output, &refs).map_err(CliError::failed)?;
    let start = Instant::now();
    let renderer = renderer()?;
    let image = model.render(&renderer, width, height).map_err(CliError::failed)?;
    image.write_png(output).map_err(CliError::failed)?;
    println!(
        "relief render: {} {width}x{height} `{}` {} part(s) on {} in {:.2} s",
        output.display(),
        model.scene.technique,
        model.parts.len(),
        renderer.adapter_info().summary(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
