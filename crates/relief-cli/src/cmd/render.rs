//! `relief render SCENE -o OUT.png [--size WxH] [--technique T] [--shadows KIND] [--depth-offset]
//! [--silhouette] [--fade S,E] [--mip-steps] [--parallax-shadows] [--horizon-format F]`: plan a
//! scene, bake what the cache lacks, draw it on the GPU (or Mesa's software rasteriser) and write
//! the picture. A `.glb` or `.gltf` instead of a scene is drawn with its own materials
//! (`cmd::model`), `--height-map MATERIAL=FILE` naming heights for them.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use relief_render::{Renderer, RendererOptions};
use relief_scene::{Albedo, Baked, Cache, HeightSource, Outcome, Plan, Purpose, Scene, Shadows, StageBakers};

use crate::cmd::plan::{cache_arg, technique_arg, with_technique_arg};
use crate::error::{CliError, CliResult};

/// Arguments of `relief render`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (TOML), or a glTF model (.glb, .gltf) to draw with its own materials.
    pub scene: PathBuf,
    /// The PNG to write (written whole or not at all).
    #[arg(short = 'o', long = "output", value_name = "OUT.png")]
    pub output: PathBuf,
    /// Picture size, e.g. 640x360 [default: the scene's].
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Draw with this technique instead of the scene's (none, normal, offset, offset-limited,
    /// steep, pom, relief, secant, cone, relaxed-cone, maxmip, slope, slope-limited,
    /// slope-iterated, curved-relief).
    #[arg(long)]
    pub technique: Option<String>,
    /// Self-shadowing instead of the scene's: none, parallax, or horizon (8 directions).
    #[arg(long, value_name = "KIND")]
    pub shadows: Option<String>,
    /// For a glTF model: the height map of one of its materials, by name or index (repeatable;
    /// heights are otherwise read from the material's extras or rebuilt from its normal map).
    #[arg(long = "height-map", value_name = "MATERIAL=FILE")]
    pub height_maps: Vec<String>,
    /// The bake cache [default: $RELIEF_CACHE, else the user's cache folder /relief].
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Renderer switches on top of the scene's.
    #[command(flatten)]
    pub flags: crate::cmd::render_flags::RenderFlags,
}

/// Parses `WxH` (both sides 1..=16384), or a usage error.
pub fn size_arg(text: &str) -> Result<(u32, u32), CliError> {
    let bad = || CliError::usage(format!("--size wants WxH, e.g. 640x360, got `{text}`"));
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        return Err(CliError::usage(format!("--size {w}x{h}: each side must be in 1..=16384")));
    }
    Ok((w, h))
}

/// The renderer on the adapter the environment selects; a missing adapter is one line saying
/// what to install (the renderer's own message).
pub fn renderer() -> Result<Renderer, CliError> {
    Renderer::new(&RendererOptions::default()).map_err(CliError::failed)
}

/// Runs `plan`, taking bakes from `cache` where they are. On a terminal a spinner names the bake
/// in progress; otherwise nothing is printed here.
pub fn bake(plan: &Plan, cache: &Cache) -> Result<Baked, CliError> {
    let pending: Vec<usize> = (0..plan.bakes.len()).filter(|&i| !plan.bakes[i].cached).collect();
    let bar = (std::io::stderr().is_terminal() && !pending.is_empty()).then(|| {
        let bar = indicatif::ProgressBar::new(pending.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{spinner} baking {pos}/{len} {msg} ({elapsed})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
        );
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        bar
    });
    let mut next = pending.iter().map(|&i| plan.bakes[i].product.to_string());
    if let Some(b) = &bar {
        b.set_message(next.next().unwrap_or_default());
    }
    let run = relief_scene::execute(plan, cache, &StageBakers, &mut |_, outcome| {
        if let (Some(b), Outcome::Baked) = (&bar, outcome) {
            b.inc(1);
            b.set_message(next.next().unwrap_or_default());
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    run.map_err(CliError::failed)
}

/// "baked: a, b; cached: c" for the summary line.
pub fn bake_summary(plan: &Plan, run: &Baked) -> String {
    let list = |want: Outcome| {
        let names: Vec<String> = plan
            .bakes
            .iter()
            .zip(&run.outcomes)
            .filter(|(_, o)| **o == want)
            .map(|(b, _)| b.product.to_string())
            .collect();
        if names.is_empty() { "nothing".to_string() } else { names.join(", ") }
    };
    format!("baked {}; from the cache {}", list(Outcome::Baked), list(Outcome::Cached))
}

/// Files a scene reads, which no output may replace.
pub fn scene_inputs(scene: &Scene, scene_file: &Path) -> Vec<PathBuf> {
    let mut inputs = vec![scene_file.to_path_buf()];
    if let HeightSource::File(p) = &scene.material.height {
        inputs.push(p.clone());
    }
    if let Albedo::Texture(p) = &scene.material.albedo {
        inputs.push(p.clone());
    }
    if let Some(n) = &scene.material.normal_map {
        inputs.push(n.path.clone());
    }
    if let relief_scene::MeshSource::Gltf { info, .. } = &scene.mesh {
        inputs.extend(info.files.iter().cloned());
    }
    inputs
}

/// `--shadows KIND`: the scene file's defaults for each kind (softness 0.05, 8 directions).
pub fn shadows_arg(text: &str) -> Result<Shadows, CliError> {
    match text {
        "none" => Ok(Shadows::None),
        "parallax" => Ok(Shadows::Parallax { softness: 0.05 }),
        "horizon" => Ok(Shadows::Horizon { directions: 8, softness: 0.05, max_distance: None, azimuth_samples: 1 }),
        _ => Err(CliError::usage(format!("--shadows `{text}` is not one of none, parallax, horizon"))),
    }
}

/// Runs `relief render`.
pub fn run(args: Args) -> CliResult {
    let shadows = args.shadows.as_deref().map(shadows_arg).transpose()?;
    if crate::cmd::model::is_model(&args.scene) {
        let opts = crate::cmd::model::ModelArgs {
            technique: args.technique.as_deref(),
            shadows,
            height_maps: &args.height_maps,
            flags: &args.flags,
            cache: args.cache,
        };
        return crate::cmd::model::render(&args.scene, &args.output, args.size.as_deref(), opts);
    }
    if !args.height_maps.is_empty() {
        return Err(CliError::usage("--height-map names a glTF model's material; a scene names its heights in [material] or [materials.NAME]"));
    }
    let technique = args.technique.as_deref().map(technique_arg).transpose()?;
    let size = args.size.as_deref().map(size_arg).transpose()?;
    let mut scene = Scene::load(&args.scene).map_err(CliError::failed)?;
    if let Some(s) = shadows {
        scene.shadows = s;
    }
    // A shadows override is checked against the technique as a technique override is.
    let technique = if shadows.is_some() { Some(technique.unwrap_or(scene.technique)) } else { technique };
    let scene = with_technique_arg(scene, technique)?;
    let scene = args.flags.apply(scene)?;
    if scene.model_materials.is_some() {
        // [materials] tables: the glTF mesh with its own materials, under the scene's settings.
        let model = relief_scene::Model::from_scene(&scene).map_err(|e| match e {
            relief_scene::SceneError::Conflict { .. } => CliError::usage(e),
            e => CliError::failed(e),
        })?;
        for note in &model.notes {
            eprintln!("relief: {}: {note}", args.scene.display());
        }
        return crate::cmd::model::draw(model, std::slice::from_ref(&args.scene), &args.output, size, args.cache);
    }
    let (width, height) = size.unwrap_or(scene.size);
    let inputs = scene_inputs(&scene, &args.scene);
    let refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    relief_io::ensure_not_input(&args.output, &refs).map_err(CliError::failed)?;

    let start = Instant::now();
    // The adapter first: without one there is no point baking.
    let renderer = renderer()?;
    let cache = cache_arg(args.cache)?;
    let plan = Plan::new(&scene, &cache, Purpose::Render).map_err(CliError::failed)?;
    let run = bake(&plan, &cache)?;
    let prepared = relief_scene::render::prepare(&scene, &plan, 0, &run).map_err(CliError::failed)?;
    let image = prepared.render(&renderer, width, height).map_err(CliError::failed)?;
    image.write_png(&args.output).map_err(CliError::failed)?;
    println!(
        "relief render: {} {width}x{height} `{}` on {} in {:.2} s; {}",
        args.output.display(),
        scene.technique,
        renderer.adapter_info().summary(),
        start.elapsed().as_secs_f64(),
        bake_summary(&plan, &run)
    );
    Ok(())
}
