//! `relief demo [-o DIR]`: the lecture's story with no input files. The smooth Blinn-Phong sphere,
//! the same sphere normal-mapped, a brick plane at a grazing angle with no parallax, offset
//! limiting, parallax occlusion, relief and maximum-mipmap tracing, then horizon-mapped
//! self-shadowing under a low light, and last the lecture's question answered: a glTF model (a
//! brick torus with its own materials, written beside the tiles as `bricks.glb`) drawn with
//! parallax occlusion mapping and horizon shadows on its curved surface. Writes every tile, a
//! labelled contact sheet and the plan.

use std::path::{Path, PathBuf};
use std::time::Instant;

use relief_render::{RgbaImage, font};
use relief_scene::demo_model::{BRICK_HEIGHTS, BRICK_MODEL, write_brick_model};
use relief_scene::{Model, Plan, Scene, Shadows, demo};

use crate::cmd::plan::cache_arg;
use crate::cmd::render::{bake, bake_summary, renderer};
use crate::error::{CliError, CliResult};

/// Arguments of `relief demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder, created if needed [default: relief-demo/ in the current directory].
    #[arg(short = 'o', long = "output", value_name = "DIR", default_value = "relief-demo")]
    pub output: PathBuf,
    /// Side of each square tile in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(16..=2048))]
    pub tile: u32,
    /// The bake cache [default: $RELIEF_CACHE, else the user's cache folder /relief].
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
}

/// One tile of the story: its file stem, its label and its scene.
pub struct Tile {
    /// File name without `.png`, e.g. `03-bricks-none`.
    pub file: &'static str,
    /// The label drawn on the contact sheet.
    pub label: &'static str,
    /// The scene text (TOML): one of relief-scene's demo scenes with a technique.
    pub toml: String,
}

// About 14 degrees above the surface, from the side: long self-shadows.
const LOW_LIGHT: &str = r#"
[[light]]
kind = "directional"
direction = [-0.95, -0.25, -0.2]
intensity = 1.4
"#;

/// The tiles of the demo, in the lecture's order.
#[must_use]
pub fn tiles() -> Vec<Tile> {
    let sphere = |name: &str| demo::with_technique(demo::SPHERE, name, "", "");
    let pom = "min_steps = 8\nmax_steps = 32\n";
    let relief = "min_steps = 8\nmax_steps = 32\nrefine_steps = 6\n";
    let horizon = format!("[shadows]\nkind = \"horizon\"\ndirections = 8\nsoftness = 0.04\n{LOW_LIGHT}");
    vec![
        Tile { file: "01-sphere-smooth", label: "Blinn-Phong", toml: sphere("none") },
        Tile { file: "02-sphere-normal", label: "normal map", toml: sphere("normal") },
        Tile { file: "03-bricks-none", label: "no parallax", toml: demo::bricks("normal", "") },
        Tile { file: "04-bricks-offset-limited", label: "offset limit", toml: demo::bricks("offset-limited", "") },
        Tile { file: "05-bricks-pom", label: "POM", toml: demo::bricks("pom", pom) },
        Tile { file: "06-bricks-relief", label: "relief", toml: demo::bricks("relief", relief) },
        Tile { file: "07-bricks-maxmip", label: "max mipmap", toml: demo::bricks("maxmip", "steps = 96\n") },
        Tile {
            file: "08-bricks-horizon",
            label: "horizon shadow",
            toml: demo::with_technique(demo::BRICKS, "relief", relief, &horizon),
        },
        Tile { file: "09-sphere-silhouette", label: "curved relief", toml: silhouette(relief) },
    ]
}

/// The bumpy sphere's limb, its bumps deeper, with curved relief mapping: where the view ray
/// leaves the relief the background shows, so the silhouette is bumpy.
fn silhouette(keys: &str) -> String {
    let base = demo::SPHERE
        .replace("eye = [0.0, 0.0, 3.2]\ntarget = [0.0, 0.0, 0.0]", "eye = [0.0, 0.0, 2.6]\ntarget = [0.85, 0.0, 0.0]")
        .replace("amplitude = 0.008", "amplitude = 0.03");
    demo::with_technique(&base, "curved-relief", keys, "")
}

/// The glTF model's tile: its file stem and label (drawn after the scene tiles).
pub const MODEL_TILE: (&str, &str) = ("10-gltf-model", "glTF + POM");

/// The demo's glTF model, written to a folder of its own, opened as `relief render` opens a
/// model and given parallax occlusion mapping and horizon shadows from the heights its
/// material's extras name; its bakes planned and taken from the cache like the scenes'.
fn model_tile(renderer: &relief_render::Renderer, cache: &relief_scene::Cache, asset_dir: &Path, tile: u32) -> Result<(RgbaImage, String), CliError> {
    std::fs::create_dir_all(asset_dir).map_err(|e| CliError::file(asset_dir, e))?;
    let path = write_brick_model(asset_dir).map_err(CliError::failed)?;
    let model = Model::load(&path).map_err(CliError::failed)?;
    let mut model = model
        .with_technique(relief_render::Technique::Occlusion)
        .and_then(|m| m.with_shadows(Shadows::Horizon { directions: 8, softness: 0.04, max_distance: None, azimuth_samples: 1 }))
        .map_err(CliError::failed)?;
    let plan = model.plan(cache).map_err(CliError::failed)?;
    let run = bake(&plan, cache)?;
    model.use_bakes(&plan, &run).map_err(CliError::failed)?;
    let image = model.render(renderer, tile, tile).map_err(CliError::failed)?;
    Ok((image, bake_summary(&plan, &run)))
}

/// The name of the contact sheet in the output folder.
pub const SHEET: &str = "contact-sheet.png";
/// The name of the plan in the output folder.
pub const PLAN: &str = "plan.txt";

const COLUMNS: u32 = 4;
const GAP: u32 = 4;

/// Lays tiles out `COLUMNS` across with a gap and draws each label on a dark band at its foot.
fn contact_sheet(images: &[(&str, RgbaImage)], tile: u32) -> Result<RgbaImage, CliError> {
    let rows = (images.len() as u32).div_ceil(COLUMNS).max(1);
    let (w, h) = (COLUMNS * tile + (COLUMNS + 1) * GAP, rows * tile + (rows + 1) * GAP);
    let mut px = vec![0u8; (w * h * 4) as usize];
    for p in px.chunks_exact_mut(4) {
        p.copy_from_slice(&[24, 24, 24, 255]);
    }
    let scale = (tile / 128).max(1);
    let band = font::GLYPH_H * scale + 4 * scale;
    for (k, (label, img)) in images.iter().enumerate() {
        let (cx, cy) = (k as u32 % COLUMNS, k as u32 / COLUMNS);
        let (x0, y0) = (GAP + cx * (tile + GAP), GAP + cy * (tile + GAP));
        for y in 0..img.height().min(tile) {
            for x in 0..img.width().min(tile) {
                let mut c = img.pixel(x, y);
                // Darken the label band so white text reads on any tile.
                if y >= tile.saturating_sub(band) {
                    c = [c[0] / 3, c[1] / 3, c[2] / 3, 255];
                }
                let i = (((y0 + y) * w + x0 + x) * 4) as usize;
                px[i..i + 4].copy_from_slice(&c);
            }
        }
        let text_w = font::text_width(label, scale);
        let tx = i64::from(x0) + (i64::from(tile) - i64::from(text_w)) / 2;
        let ty = i64::from(y0 + tile - band + 2 * scale);
        font::draw_text(&mut px, w, tx, ty, &label.to_uppercase(), scale, [240, 240, 240, 255]);
    }
    RgbaImage::new(w, h, px).map_err(CliError::failed)
}

fn write_png(img: &RgbaImage, path: &Path) -> Result<(), CliError> {
    img.write_png(path).map_err(CliError::failed)
}

/// Runs `relief demo`.
pub fn run(args: Args) -> CliResult {
    let start = Instant::now();
    let tiles = tiles();
    let scenes: Vec<Scene> = tiles
        .iter()
        .map(|t| Scene::from_toml(&t.toml, Path::new(&format!("(demo {})", t.file))))
        .collect::<Result<_, _>>()
        .map_err(CliError::failed)?;
    let renderer = renderer()?;
    let adapter = renderer.adapter_info().summary();
    println!("relief demo: rendering on {adapter}");
    let cache = cache_arg(args.cache)?;
    // One plan for the whole story, so the brick tiles share their height field and maps.
    let plan = Plan::for_scenes(&scenes, &cache, relief_scene::Purpose::Render).map_err(CliError::failed)?;
    let run = bake(&plan, &cache)?;

    let mut images = Vec::with_capacity(tiles.len());
    for (k, (tile, scene)) in tiles.iter().zip(&scenes).enumerate() {
        let prepared = relief_scene::render::prepare(scene, &plan, k, &run).map_err(CliError::failed)?;
        let image = prepared.render(&renderer, args.tile, args.tile).map_err(CliError::failed)?;
        images.push((tile.label, image));
    }
    // The model is written to a scratch folder first: nothing lands in the output folder until
    // everything is rendered.
    let asset_dir = std::env::temp_dir().join(format!("relief-demo-model-{}", std::process::id()));
    let model = model_tile(&renderer, &cache, &asset_dir, args.tile);
    let (model_image, model_summary) = match model {
        Ok(m) => m,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&asset_dir);
            return Err(e);
        }
    };
    images.push((MODEL_TILE.1, model_image));
    let sheet = contact_sheet(&images, args.tile)?;

    // Everything is rendered before the first file is written.
    std::fs::create_dir_all(&args.output).map_err(|e| CliError::file(&args.output, e))?;
    let stems = tiles.iter().map(|t| t.file).chain([MODEL_TILE.0]);
    for (stem, (_, image)) in stems.zip(&images) {
        write_png(image, &args.output.join(format!("{stem}.png")))?;
    }
    // The model and its height map, to open again: `relief render bricks.glb ...`.
    for name in [BRICK_MODEL, BRICK_HEIGHTS] {
        let (from, to) = (asset_dir.join(name), args.output.join(name));
        let bytes = std::fs::read(&from).map_err(|e| CliError::file(&from, e))?;
        relief_io::write_atomic(&to, |f| std::io::Write::write_all(f, &bytes)).map_err(CliError::failed)?;
    }
    let _ = std::fs::remove_dir_all(&asset_dir);
    let mut text = format!("relief demo on {adapter}, tiles {0}x{0}\ncache {1}\n", args.tile, cache.dir().display());
    for (k, (tile, maps)) in tiles.iter().zip(&plan.scenes).enumerate() {
        let scene = &scenes[k];
        text += &format!("scene {}: `{}` {} (variant [{}])\n", tile.file, scene.technique, tile.label, maps.variant);
    }
    text += &plan.to_string();
    text += &format!("this run: {}\n", bake_summary(&plan, &run));
    text += &format!("tile {}: {BRICK_MODEL} with `pom` and horizon shadows; this run: {model_summary}\n", MODEL_TILE.0);
    let plan_path = args.output.join(PLAN);
    relief_io::write_atomic(&plan_path, |f| std::io::Write::write_all(f, text.as_bytes()))
        .map_err(CliError::failed)?;
    write_png(&sheet, &args.output.join(SHEET))?;
    println!(
        "relief demo: {} tiles, {} and {} in {} ({:.2} s; {}; the model {})",
        images.len(),
        SHEET,
        PLAN,
        args.output.display(),
        start.elapsed().as_secs_f64(),
        bake_summary(&plan, &run),
        model_summary
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_silhouette_tile_sees_the_limb_of_deeper_bumps() {
        let tiles = tiles();
        let tile = tiles.iter().find(|t| t.file == "09-sphere-silhouette").expect("the tile");
        let scene = relief_scene::Scene::from_toml(&tile.toml, std::path::Path::new("(demo)")).unwrap();
        assert_eq!(scene.technique, relief_render::Technique::CurvedRelief);
        assert!((scene.material.amplitude - 0.03).abs() < 1e-6, "{}", scene.material.amplitude);
        assert!((scene.camera.target.x - 0.85).abs() < 1e-6, "{:?}", scene.camera.target);
    }
}
