//! `relief bake (SCENE | HEIGHT --technique T) -o DIR`: exactly the maps a technique needs, as
//! PNG and EXR files engines load, with `manifest.json` stating what each file holds.
//!
//! With `--gltf`, also `model.glb`: the mesh with its tangents and a glTF material showing the
//! baked normal map (and the albedo), the other maps listed in the material's `extras`.
//!
//! Everything is baked (or read from the cache) before the first file is written; each file is
//! written atomically and the manifest last, so a folder with a manifest is complete.

use std::path::PathBuf;

use relief_field::Edge;
use relief_scene::{Albedo, ExportOptions, HeightSource, MeshSource, Plan, Purpose, Scene, Shadows, StageBakers};

use crate::cmd::args::edge_arg;
use crate::cmd::plan::{cache_arg, technique_arg, with_technique_arg};
use crate::error::{CliError, CliResult};

/// Self-shadowing to bake for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ShadowsArg {
    /// No self-shadowing.
    None,
    /// Parallax soft shadows (traced at run time: no extra map).
    Parallax,
    /// Horizon maps and an ambient-occlusion map.
    Horizon,
}

/// Arguments of `relief bake`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A scene file (.toml), or a height map (PNG, JPEG or EXR; white = high) with --technique.
    pub input: PathBuf,
    /// Output folder (created if needed).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
    /// The technique to bake for (required with a height map; overrides a scene's).
    #[arg(long)]
    pub technique: Option<String>,
    /// Height map only: height of a white texel in UV units (1 = as tall as the texture is wide).
    #[arg(long)]
    pub amplitude: Option<f32>,
    /// Height map only: reads past the border (clamp, wrap or mirror).
    #[arg(long, value_parser = edge_arg)]
    pub edge: Option<Edge>,
    /// Height map only: the file stores depth (white = deep).
    #[arg(long)]
    pub depth: bool,
    /// Height map only: self-shadowing to bake for.
    #[arg(long, value_enum)]
    pub shadows: Option<ShadowsArg>,
    /// Height map only: horizon directions, 4, 8 or 16.
    #[arg(long)]
    pub directions: Option<u32>,
    /// Write a DirectX-style (Y-) normal map instead of OpenGL/glTF's Y+.
    #[arg(long)]
    pub y_down: bool,
    /// Also write model.glb: the mesh with its tangents, a material with the albedo and the baked
    /// normal map, the other maps listed in the material's extras.
    #[arg(long)]
    pub gltf: bool,
    /// The bake cache [default: $RELIEF_CACHE, else the user's cache folder /relief].
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
}

fn is_scene(path: &std::path::Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

/// Refuses an output folder that cannot be made (its nearest existing ancestor is not a folder)
/// before anything is baked.
fn check_output_folder(dir: &std::path::Path) -> CliResult {
    let mut p = dir;
    loop {
        if p.exists() {
            return if p.is_dir() { Ok(()) } else { Err(CliError::file(dir, format!("cannot be made: {} is not a folder", p.display()))) };
        }
        match p.parent() {
            Some(q) if !q.as_os_str().is_empty() => p = q,
            _ => return Ok(()),
        }
    }
}

/// Runs `relief bake`.
pub fn run(args: Args) -> CliResult {
    let technique = args.technique.as_deref().map(technique_arg).transpose()?;
    let scene = if is_scene(&args.input) {
        let height_only = args.amplitude.is_some()
            || args.edge.is_some()
            || args.depth
            || args.shadows.is_some()
            || args.directions.is_some();
        if height_only {
            return Err(CliError::usage(
                "--amplitude, --edge, --depth, --shadows and --directions describe a height map; a scene file sets them itself",
            ));
        }
        with_technique_arg(Scene::load(&args.input).map_err(CliError::failed)?, technique)?
    } else {
        let Some(technique) = technique else {
            return Err(CliError::usage("a height map needs --technique T (or pass a scene file)"));
        };
        if !args.input.is_file() {
            return Err(CliError::file(&args.input, "no such file"));
        }
        let directions = args.directions.unwrap_or(8);
        if ![4, 8, 16].contains(&directions) {
            return Err(CliError::usage(format!("--directions must be 4, 8 or 16, got {directions}")));
        }
        let shadows = match args.shadows.unwrap_or(ShadowsArg::None) {
            ShadowsArg::None => {
                if args.directions.is_some() {
                    return Err(CliError::usage("--directions needs --shadows horizon"));
                }
                Shadows::None
            }
            ShadowsArg::Parallax => Shadows::Parallax { softness: 0.05 },
            ShadowsArg::Horizon => Shadows::Horizon { directions, softness: 0.05, max_distance: None, azimuth_samples: 1 },
        };
        let edge = args.edge.unwrap_or(Edge::Wrap);
        let amplitude = args.amplitude.unwrap_or(0.05);
        Scene::for_height(HeightSource::File(args.input.clone()), technique, shadows, amplitude, edge, args.depth)
            .map_err(CliError::usage)?
    };

    // Never overwrite an input with an output.
    let mut inputs = vec![args.input.clone()];
    if let HeightSource::File(p) = &scene.material.height {
        inputs.push(p.clone());
    }
    if let MeshSource::Gltf { info, .. } = &scene.mesh {
        inputs.extend(info.files.iter().cloned());
    }
    if let Albedo::Texture(p) = &scene.material.albedo {
        inputs.push(p.clone());
    }
    if let Some(n) = &scene.material.normal_map {
        inputs.push(n.path.clone());
    }
    let glb = args.gltf.then_some(relief_scene::export::GLB);
    for name in ["height.png", "normal.png", "manifest.json", "ao.png"].into_iter().chain(glb) {
        let out = args.output.join(name);
        let refs: Vec<&std::path::Path> = inputs.iter().map(PathBuf::as_path).collect();
        relief_io::ensure_not_input(&out, &refs).map_err(CliError::failed)?;
    }

    check_output_folder(&args.output)?;
    let cache = cache_arg(args.cache)?;
    let plan = Plan::new(&scene, &cache, Purpose::Export).map_err(CliError::failed)?;
    if args.gltf {
        // Before baking: a scene that cannot have a .glb is refused with nothing done.
        relief_scene::export::check_gltf(&scene, &plan, 0, &args.output).map_err(CliError::failed)?;
    }
    // Tangents belong in the mesh, not in a map folder: `relief tangents` writes them into the
    // glTF (and --gltf's model.glb has them).
    let tangent_frame = scene.technique.is_tangent_space() || scene.shadows != Shadows::None;
    if tangent_frame && !scene.mesh.has_tangents() && !args.gltf {
        eprintln!("  note: the mesh has no tangents; `relief tangents` adds them to the glTF (not a map, so not written here)");
    }
    let baked = relief_scene::execute(&plan, &cache, &StageBakers, &mut |bake, outcome| {
        let what = match outcome {
            relief_scene::Outcome::Baked => "baked  ",
            relief_scene::Outcome::Cached => "cached ",
        };
        eprintln!("  {what} {}", bake.product);
    })
    .map_err(CliError::failed)?;
    let options = ExportOptions { y_down: args.y_down, gltf: args.gltf };
    let manifest = relief_scene::export_with(&scene, &plan, 0, &baked, &args.output, options).map_err(CliError::failed)?;
    for f in &manifest.files {
        println!("{}  {} {}x{} {} [{}]", args.output.join(&f.file).display(), f.map, f.width, f.height, f.encoding, f.channels.join(", "));
    }
    if let Some(g) = &manifest.gltf {
        println!("{}  glTF binary: mesh with tangents, material with the maps", args.output.join(g).display());
    }
    println!(
        "relief bake: {} for `{}`: {} file(s){} and manifest.json in {} ({} baked, {} from the cache)",
        args.input.display(),
        scene.technique,
        manifest.files.len(),
        if manifest.gltf.is_some() { ", model.glb" } else { "" },
        args.output.display(),
        baked.baked(),
        baked.cached()
    );
    Ok(())
}
