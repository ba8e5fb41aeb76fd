//! `relief parallax`: trace one fragment at every texel centre of a height map with one parallax
//! technique, write where each landed, and score it against the exact intersection.

use std::path::{Path, PathBuf};

use glam::Vec2;
use rayon::prelude::*;
use relief_field::{Edge, Surface};
use relief_io::{Encoding, HeightReadOptions, Raster};
use relief_parallax::{Fragment, Hit, MapKind, Options, Technique, Tracer};

use crate::cmd::args::edge_arg;
use crate::error::{CliError, CliResult};

/// Arguments of `relief parallax`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Height map (PNG, JPEG or OpenEXR; white = high unless --depth).
    pub height: PathBuf,
    /// Technique: offset, limit, slope, slope-limit, slope-iter, steep, pom, relief, secant, cone,
    /// relaxed, maxmip or exact (the slope forms read the central-difference normal of the map).
    #[arg(long, short = 't')]
    pub technique: String,
    /// Main step count: layers (steep), maximum layers (pom, relief, secant; the minimum is a
    /// quarter of it), cone steps (relaxed), plane steps (slope-iter) or iteration budget (cone,
    /// maxmip).
    #[arg(long)]
    pub steps: Option<u32>,
    /// View direction THETA,PHI in degrees: THETA from the normal in [0, 90), PHI from +u toward +v.
    #[arg(long, allow_hyphen_values = true, value_name = "THETA,PHI")]
    pub view: String,
    /// Relief height in UV units (1 = as tall as the texture is wide).
    #[arg(long, default_value_t = 0.05)]
    pub amplitude: f32,
    /// Reads past the border.
    #[arg(long, value_parser = edge_arg, default_value = "wrap")]
    pub edge: Edge,
    /// The map is a depth map (white = deep).
    #[arg(long)]
    pub depth: bool,
    /// Output: OpenEXR with two float channels, the hit's u and v (unwrapped).
    #[arg(long, short = 'o', value_name = "HITS.exr")]
    pub output: PathBuf,
    /// Also draw the UV error in texels as a colour-mapped PNG with a scale bar along the bottom.
    #[arg(long, value_name = "ERR.png")]
    pub error_map: Option<PathBuf>,
}

fn has_ext(p: &Path, ext: &str) -> bool {
    p.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn parse_view(s: &str) -> Result<(f32, f32), CliError> {
    let bad = || CliError::usage(format!("--view takes THETA,PHI in degrees (e.g. 60,30), got '{s}'"));
    let (a, b) = s.split_once(',').ok_or_else(bad)?;
    let theta: f32 = a.trim().parse().map_err(|_| bad())?;
    let phi: f32 = b.trim().parse().map_err(|_| bad())?;
    if !phi.is_finite() {
        return Err(bad());
    }
    if !(theta.is_finite() && (0.0..90.0).contains(&theta)) {
        return Err(CliError::usage(format!("--view: THETA must be in [0, 90) degrees, got {a}")));
    }
    Ok((theta, phi))
}

/// Runs `relief parallax`.
pub fn run(args: Args) -> CliResult {
    let technique = Technique::from_name(&args.technique, args.steps).ok_or_else(|| {
        CliError::usage(format!(
            "unknown technique '{}' (one of: {})",
            args.technique,
            Technique::NAMES.join(", ")
        ))
    })?;
    let (theta, phi) = parse_view(&args.view)?;
    if !(args.amplitude.is_finite() && args.amplitude >= 0.0) {
        return Err(CliError::usage(format!("--amplitude must be finite and >= 0, got {}", args.amplitude)));
    }
    if !has_ext(&args.output, "exr") {
        return Err(CliError::usage(format!("-o must name an .exr file, got {}", args.output.display())));
    }
    if let Some(e) = &args.error_map {
        if !has_ext(e, "png") {
            return Err(CliError::usage(format!("--error-map must name a .png file, got {}", e.display())));
        }
        if e == &args.output {
            return Err(CliError::usage("--error-map and -o name the same file"));
        }
        relief_io::ensure_not_input(e, &[args.height.as_path()]).map_err(CliError::failed)?;
    }
    relief_io::ensure_not_input(&args.output, &[args.height.as_path()]).map_err(CliError::failed)?;

    // relief-io's errors already name the file, so they go out as they are.
    // Read the values as they are and let the tracer read them as depths, as a shader would.
    let field = relief_io::read_height(&args.height, &HeightReadOptions::default())
        .map_err(CliError::failed)?;
    let (w, h) = field.size();
    let surface = Surface::new(field, args.amplitude, args.edge).map_err(CliError::failed)?;
    let options = Options { map: if args.depth { MapKind::Depth } else { MapKind::Height }, ..Options::default() };
    let mut tracer = Tracer::new(&surface, options).map_err(CliError::failed)?;
    tracer.prepare(technique);
    let eye = Fragment::eye_from_angles(theta, phi);

    let results: Vec<(Hit, Hit)> = (0..w * h)
        .into_par_iter()
        .map(|k| {
            let (i, j) = (k % w, k / w);
            let uv = Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            let frag = Fragment::new(uv, eye);
            let exact = tracer.exact(frag);
            let hit = if technique == Technique::Exact { Ok(exact) } else { tracer.trace(technique, frag) };
            hit.map(|hit| (hit, exact))
        })
        .collect::<Result<_, _>>()
        .map_err(CliError::failed)?;

    let scale = Vec2::new(w as f32, h as f32);
    let errors: Vec<f32> = results.iter().map(|(a, b)| ((a.uv - b.uv) * scale).length()).collect();
    let n = errors.len().max(1) as f64;
    let mean = errors.iter().map(|&e| f64::from(e)).sum::<f64>() / n;
    let max = errors.iter().copied().fold(0.0f32, f32::max);
    let over = errors.iter().filter(|&&e| e > 1.0).count() as f64 / n;
    let samples = results.iter().map(|(a, _)| f64::from(a.samples)).sum::<f64>() / n;

    let hits = Raster::from_data(w, h, 2, results.iter().flat_map(|(a, _)| [a.uv.x, a.uv.y]).collect())
        .map_err(CliError::failed)?;
    // Render the error map before writing anything, so nothing is half done when a write fails.
    let err_png = args.error_map.as_ref().map(|p| (p, error_map(w, h, &errors, max)));
    relief_io::write_raster(&args.output, &hits, Encoding::F32).map_err(CliError::failed)?;
    let mut scale_note = String::new();
    if let Some((p, (raster, top))) = err_png {
        relief_io::write_raster(p, &raster, Encoding::U8).map_err(CliError::failed)?;
        scale_note = format!("; error map {} (scale bar 0..{top} texels)", p.display());
    }
    println!(
        "{}: {w}x{h} fragments at theta {theta}, phi {phi}: mean error {mean:.4} texels, max {max:.4}, \
         {:.2}% over 1 texel, {samples:.1} samples per fragment; wrote {}{scale_note}",
        technique.name(),
        100.0 * over,
        args.output.display()
    );
    Ok(())
}

/// The smallest "nice" number (1, 2 or 5 times a power of ten) at least `x`, and at least 1.
fn nice_ceiling(x: f32) -> f32 {
    let x = if x.is_finite() { x.max(1.0) } else { 1.0 };
    let p = 10f32.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&v| v >= x * 0.9999).unwrap_or(10.0 * p)
}

/// A perceptually ordered ramp from dark blue through teal, green and yellow to red.
fn colour(s: f32) -> [f32; 3] {
    const STOPS: [[f32; 3]; 5] =
        [[0.05, 0.03, 0.35], [0.0, 0.45, 0.6], [0.2, 0.7, 0.3], [0.95, 0.85, 0.1], [0.85, 0.1, 0.05]];
    let s = if s.is_finite() { s.clamp(0.0, 1.0) } else { 1.0 } * (STOPS.len() - 1) as f32;
    let k = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - k as f32;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f]
}

/// The error map: the `w x h` errors coloured from 0 to the scale top, above a scale bar (the
/// ramp from 0 at the left to the top at the right, with a white tick at every tenth of the
/// scale on maps at least 21 texels wide) separated by a black gap. Returns the raster and the scale top in texels.
fn error_map(w: u32, h: u32, errors: &[f32], max: f32) -> (Raster, f32) {
    let top = nice_ceiling(max);
    let bar = (h / 12).max(6);
    let gap = 2;
    let total_h = h + bar + gap;
    let mut data = vec![0.0f32; (w * total_h * 3) as usize];
    let mut put = |i: u32, j: u32, c: [f32; 3]| {
        let k = ((j * w + i) * 3) as usize;
        data[k..k + 3].copy_from_slice(&c);
    };
    for j in 0..h {
        for i in 0..w {
            put(i, j + bar + gap, colour(errors[(j * w + i) as usize] / top));
        }
    }
    let ticks: Vec<u32> = (0..=10).map(|m| ((m * (w - 1)) as f32 / 10.0).round() as u32).collect();
    for i in 0..w {
        let s = if w > 1 { i as f32 / (w - 1) as f32 } else { 0.0 };
        let on_tick = w >= 21 && ticks.contains(&i);
        for j in 0..bar {
            put(i, j, if on_tick && j < bar / 3 { [1.0, 1.0, 1.0] } else { colour(s) });
        }
    }
    (Raster { width: w, height: total_h, channels: 3, data }, top)
}
