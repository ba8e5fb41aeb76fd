//! `relief horizon`: bake horizon maps (self-shadowing) from a height map.
//!
//! Writes `PREFIX_0.png`, `PREFIX_1.png`, ... (one RGBA texture per four directions, `.exr` for
//! `--format exr`), each texel holding `sin(alpha)` of its horizon elevation per azimuth, and
//! prints which channel of which file holds which azimuth.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use relief_field::{Edge, Surface};
use relief_horizon::{Directions, HorizonMap, HorizonOptions, Method, TextureRange};
use relief_io::{Encoding, HeightReadOptions, Raster};

use crate::cmd::args::edge_arg;
use crate::error::{CliError, CliResult};

/// Which baker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Exact convex-hull line sweep, linear time (default).
    Sweep,
    /// Brute-force ray march: the slow reference.
    March,
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// 8-bit RGBA PNG, `max(sin alpha, 0)`.
    Png8,
    /// 16-bit RGBA PNG, `max(sin alpha, 0)`.
    Png16,
    /// 32-bit float RGBA OpenEXR, signed `sin alpha`.
    Exr,
}

/// Arguments of `relief horizon`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The height map (PNG, JPEG or EXR; white = high).
    pub height: PathBuf,
    /// Output prefix: writes PREFIX_0.png, PREFIX_1.png, ... (.exr with --format exr).
    #[arg(short = 'o', long = "output", value_name = "PREFIX")]
    pub output: PathBuf,
    /// Number of azimuths: 4, 8 or 16 (one RGBA texture per four).
    #[arg(long, default_value_t = 8)]
    pub directions: u32,
    /// Height of a white texel in UV units (1 = as tall as the texture is wide).
    // A negative value must reach the check below (one line, exit 2), not clap's usage dump.
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub amplitude: f32,
    /// Reads past the border.
    #[arg(long, value_parser = edge_arg, default_value = "wrap")]
    pub edge: Edge,
    /// Look for occluders only this far away, in UV units (with --mesh: horizontally, along the
    /// azimuth, turned into world units by the world scale).
    #[arg(long, value_name = "T")]
    pub max_distance: Option<f32>,
    /// Which baker.
    #[arg(long, value_enum, default_value_t = MethodArg::Sweep)]
    pub method: MethodArg,
    /// Texture format.
    #[arg(long, value_enum, default_value_t = FormatArg::Png8)]
    pub format: FormatArg,
    /// Also write the ambient-occlusion map (one channel) to this file.
    #[arg(long, value_name = "OUT")]
    pub ao: Option<PathBuf>,
    /// Bake on this mesh (a glTF/GLB file, or sphere, torus, cube, plane) displaced by the
    /// heights, instead of on the flat plane.
    #[arg(long, value_name = "MODEL")]
    pub mesh: Option<String>,
    /// With --mesh: world units per UV unit for the amplitude: `mesh` (sqrt of the mesh's world
    /// area over its UV area), `island` (the same per UV island) or a number.
    #[arg(long, value_parser = crate::cmd::mesh_horizon::world_scale_arg, default_value = "mesh", requires = "mesh")]
    pub world_scale: relief_bake::WorldScale,
    /// With --mesh: horizons traced per interval between stored azimuths, the stored values
    /// fitted to them (least squares of the shader's lerp); 1 stores the traced horizons. Costs
    /// N times the rays; 3 helps where the UV layout is stretched (a UV sphere's poles).
    #[arg(long, value_name = "N", default_value_t = relief_bake::horizon::MeshHorizonOptions::DEFAULT_AZIMUTH_SAMPLES, value_parser = clap::value_parser!(u32).range(1..=16), requires = "mesh")]
    pub azimuth_samples: u32,
}

/// `PREFIX_t.ext`.
fn texture_path(prefix: &Path, t: usize, ext: &str) -> PathBuf {
    let mut name = prefix.as_os_str().to_owned();
    name.push(format!("_{t}.{ext}"));
    PathBuf::from(name)
}

/// Where a bake goes: one texture per four directions, and the ambient-occlusion map if asked.
struct Files<'a> {
    textures: &'a [PathBuf],
    ao: Option<&'a Path>,
    encoding: Encoding,
    range: TextureRange,
}

/// Writes a whole baked map (the mesh bake's, which is not made by directions): encoded
/// first, so that a failure to encode writes nothing.
fn write_map(map: &HorizonMap, mesh_ao: Option<Vec<f32>>, files: &Files<'_>) -> CliResult {
    let (w, h) = (map.width(), map.height());
    let mut rasters = Vec::with_capacity(files.textures.len() + 1);
    for t in 0..files.textures.len() {
        let data = map.texture(t, files.range).map_err(CliError::failed)?;
        rasters.push(Raster::from_data(w, h, 4, data).map_err(CliError::failed)?);
    }
    let ao = match files.ao {
        Some(_) => {
            let visibility = mesh_ao.unwrap_or_else(|| map.ambient_occlusion());
            Some(Raster::from_data(w, h, 1, visibility).map_err(CliError::failed)?)
        }
        None => None,
    };
    let mut jobs: Vec<(&Path, &Raster)> =
        files.textures.iter().map(PathBuf::as_path).zip(rasters.iter()).collect();
    if let (Some(path), Some(raster)) = (files.ao, &ao) {
        jobs.push((path, raster));
    }
    let mut written = Vec::new();
    for (path, raster) in jobs {
        written.push(path);
        relief_io::write_raster(path, raster, files.encoding).map_err(|e| undo(&written, path, e))?;
    }
    Ok(())
}

/// A failed write: each file is written atomically; also take back the ones of this set already
/// written (all of `written` but the last, the one that failed), so a failed run leaves no half
/// set of textures behind.
fn undo(written: &[&Path], path: &Path, e: relief_io::IoError) -> CliError {
    for done in &written[..written.len().saturating_sub(1)] {
        let _ = std::fs::remove_file(done);
    }
    CliError::file(path, e)
}

/// One texture's samples in the file's order (top row first, RGBA).
enum Texture {
    /// 8-bit PNG.
    U8(Vec<u8>),
    /// 16-bit PNG.
    U16(Vec<u16>),
    /// EXR floats, in a raster (row 0 at `v = 0`, as relief-io's raster writer takes it).
    F32(Vec<f32>),
}

/// Bakes the flat plane's map a direction at a time ([`relief_horizon::bake_direction`]) and
/// packs each direction straight into its texture's channel, writing each texture as soon as its
/// four directions are in: one direction's `f32` plane and one texture are held, never the whole
/// map (8.6 GB of floats at 16384² with 8 directions). The ambient occlusion, when asked, is
/// summed direction by direction in the order [`HorizonMap::ambient_occlusion`] sums it, so the
/// files are those [`write_map`] writes for the whole map, byte for byte.
fn bake_and_write(
    surface: &Surface,
    options: &HorizonOptions,
    method: Method,
    files: &Files<'_>,
    progress: &(dyn Fn(u32, u32) + Sync),
) -> CliResult {
    use rayon::prelude::*;
    let (w, h) = surface.field.size();
    let (wu, hu) = (w as usize, h as usize);
    let d = options.directions.count();
    // The AO integral's running sum, the first direction (it closes the circle) and the last.
    let mut ao: Option<(Vec<f32>, Vec<f32>, Vec<f32>)> = None;
    let term = |sum: &mut [f32], a: &[f32], b: &[f32]| {
        sum.par_iter_mut().zip(a.par_iter().zip(b.par_iter())).with_min_len(1 << 14).for_each(|(s, (&a, &b))| {
            let (a, b) = (a.clamp(0.0, 1.0), b.clamp(0.0, 1.0));
            *s += (a * a + a * b + b * b) / 3.0;
        });
    };
    let mut written: Vec<&Path> = Vec::new();
    for (t, path) in files.textures.iter().enumerate() {
        let n = wu * hu * 4;
        let mut texture = match files.encoding {
            Encoding::U8 => Texture::U8(vec![0; n]),
            Encoding::U16 => Texture::U16(vec![0; n]),
            _ => Texture::F32(vec![0.0; n]),
        };
        for c in 0..4 {
            let k = 4 * t as u32 + c;
            let plane = relief_horizon::bake_direction(surface, options, method, k).map_err(|e| {
                // Cannot happen (k < d), but a set is never left half written.
                for done in &written {
                    let _ = std::fs::remove_file(done);
                }
                CliError::failed(e)
            })?;
            progress(k + 1, d);
            let range = files.range;
            let value = move |v: f32| match range {
                TextureRange::Signed => v,
                TextureRange::Unorm => v.max(0.0),
            };
            let c = c as usize;
            // File row `r` is field row `h - 1 - r` for the PNGs; the EXR raster keeps v = 0 first.
            match &mut texture {
                Texture::U8(out) => out.par_chunks_mut(wu * 4).enumerate().for_each(|(r, row)| {
                    let src = &plane[(hu - 1 - r) * wu..][..wu];
                    for (o, &v) in row.chunks_exact_mut(4).zip(src) {
                        o[c] = (value(v).clamp(0.0, 1.0) * 255.0).round() as u8;
                    }
                }),
                Texture::U16(out) => out.par_chunks_mut(wu * 4).enumerate().for_each(|(r, row)| {
                    let src = &plane[(hu - 1 - r) * wu..][..wu];
                    for (o, &v) in row.chunks_exact_mut(4).zip(src) {
                        o[c] = (value(v).clamp(0.0, 1.0) * 65535.0).round() as u16;
                    }
                }),
                Texture::F32(out) => out.par_chunks_mut(wu * 4).zip(plane.par_chunks(wu)).for_each(|(row, src)| {
                    for (o, &v) in row.chunks_exact_mut(4).zip(src) {
                        o[c] = value(v);
                    }
                }),
            }
            if files.ao.is_some() {
                ao = Some(match ao.take() {
                    None => (vec![0.0; wu * hu], plane.clone(), plane),
                    Some((mut sum, first, last)) => {
                        term(&mut sum, &last, &plane);
                        (sum, first, plane)
                    }
                });
            }
        }
        written.push(path);
        let write = relief_io::WriteOptions::default();
        let result = match texture {
            Texture::U8(s) => relief_io::write_png_samples_top_first(path, w, h, 4, relief_io::PngSamples::U8(&s), &write),
            Texture::U16(s) => relief_io::write_png_samples_top_first(path, w, h, 4, relief_io::PngSamples::U16(&s), &write),
            Texture::F32(data) => {
                Raster::from_data(w, h, 4, data).and_then(|raster| relief_io::write_raster(path, &raster, files.encoding))
            }
        };
        result.map_err(|e| undo(&written, path, e))?;
    }
    if let (Some(path), Some((mut sum, first, last))) = (files.ao, ao) {
        term(&mut sum, &last, &first);
        drop((first, last));
        let visibility: Vec<f32> = sum.into_iter().map(|s| (1.0 - s / d as f32).clamp(0.0, 1.0)).collect();
        written.push(path);
        let raster = Raster::from_data(w, h, 1, visibility).map_err(CliError::failed)?;
        relief_io::write_raster(path, &raster, files.encoding).map_err(|e| undo(&written, path, e))?;
    }
    Ok(())
}

/// Runs `relief horizon`.
pub fn run(args: Args) -> CliResult {
    let directions = Directions::try_from_count(args.directions).map_err(CliError::usage)?;
    let mut options = HorizonOptions::new(directions);
    if let Some(t) = args.max_distance {
        options = options.try_with_max_distance(t).map_err(CliError::usage)?;
    }
    let (ext, encoding, range) = match args.format {
        FormatArg::Png8 => ("png", Encoding::U8, TextureRange::Unorm),
        FormatArg::Png16 => ("png", Encoding::U16, TextureRange::Unorm),
        FormatArg::Exr => ("exr", Encoding::F32, TextureRange::Signed),
    };
    let outputs: Vec<PathBuf> =
        (0..directions.textures()).map(|t| texture_path(&args.output, t, ext)).collect();
    let mut all_outputs: Vec<&Path> = outputs.iter().map(PathBuf::as_path).collect();
    if let Some(ao) = &args.ao {
        all_outputs.push(ao);
    }
    let mesh = args.mesh.as_deref().map(crate::cmd::mesh_horizon::mesh_source).transpose()?;
    if mesh.is_some() && args.method != MethodArg::Sweep {
        return Err(CliError::usage("--mesh bakes on the mesh with its own search: --method does not apply"));
    }
    let mut inputs: Vec<&Path> = vec![&args.height];
    if let Some(m) = &mesh {
        inputs.extend(crate::cmd::mesh_horizon::mesh_files(m));
    }
    for out in &all_outputs {
        relief_io::ensure_not_input(out, &inputs).map_err(|e| CliError::file(out, e))?;
    }
    for (n, a) in all_outputs.iter().enumerate() {
        if all_outputs[..n].contains(a) {
            return Err(CliError::usage(format!("{} is named twice as an output", a.display())));
        }
    }

    let field = relief_io::read_height(&args.height, &HeightReadOptions::default())
        .map_err(|e| CliError::file(&args.height, e))?;
    let surface = Surface::new(field, args.amplitude, args.edge).map_err(CliError::usage)?;
    let method = match args.method {
        MethodArg::Sweep => Method::Sweep,
        MethodArg::March => Method::March,
    };

    // A progress bar only where someone watches (stderr a terminal) and the bake is large.
    let (w, h) = surface.field.size();
    let bar = (std::io::stderr().is_terminal() && u64::from(w) * u64::from(h) >= 1 << 20).then(|| {
        let bar = indicatif::ProgressBar::new(u64::from(directions.count()));
        bar.set_style(
            indicatif::ProgressStyle::with_template("{spinner} horizon {msg} {bar:30} {pos}/{len} directions ({elapsed}, about {eta} left)")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_message(format!("{w}x{h}"));
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        bar
    });
    let progress = |done: u32, _total: u32| {
        if let Some(b) = &bar {
            b.set_position(u64::from(done));
        }
    };
    let files = Files { textures: &outputs, ao: args.ao.as_deref(), encoding, range };
    match &mesh {
        Some(m) => {
            let options = relief_bake::horizon::MeshHorizonOptions {
                directions,
                scale: args.world_scale,
                ao_azimuths: args.ao.is_some().then_some(16),
                azimuth_samples: args.azimuth_samples,
                max_distance: options.max_distance(),
                ..relief_bake::horizon::MeshHorizonOptions::default()
            };
            let baked = crate::cmd::mesh_horizon::bake(m, &surface, &options)?;
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            write_map(&baked.map, baked.ao, &files)?;
        }
        None => bake_and_write(&surface, &options, method, &files, &progress)?,
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }

    for (t, path) in outputs.iter().enumerate() {
        let az: Vec<String> = ["R", "G", "B", "A"]
            .iter()
            .enumerate()
            .map(|(c, name)| {
                format!("{name}={}°", HorizonMap::channel_azimuth_degrees(directions, t, c))
            })
            .collect();
        println!("{}: sin(horizon elevation) at azimuth {}", path.display(), az.join(" "));
    }
    println!("azimuth from +u toward +v; a light is lit where its tangent-space z >= the value");
    if let Some(path) = &args.ao {
        println!("{}: ambient occlusion (1 = open sky)", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use relief_field::HeightField;
    use relief_horizon::Directions;

    use super::*;

    #[test]
    fn a_bake_by_directions_writes_the_whole_maps_files_byte_for_byte() {
        let dir = std::env::temp_dir().join(format!("relief-horizon-streamed-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let field = HeightField::from_fn(13, 9, |i, j| (((i * 5 + j * 7 + i * j) % 11) as f32 / 11.0).powi(2)).unwrap();
        for (edge, directions, limit, method) in [
            (Edge::Wrap, Directions::Eight, None, Method::Sweep),
            (Edge::Clamp, Directions::Four, Some(0.2), Method::Sweep),
            (Edge::Mirror, Directions::Sixteen, None, Method::Sweep),
            (Edge::Clamp, Directions::Eight, None, Method::March),
            (Edge::Wrap, Directions::Four, Some(0.4), Method::March),
        ] {
            let surface = Surface::new(field.clone(), 0.1, edge).unwrap();
            let mut options = HorizonOptions::new(directions);
            if let Some(t) = limit {
                options = options.try_with_max_distance(t).unwrap();
            }
            for (ext, encoding, range) in
                [("png", Encoding::U8, TextureRange::Unorm), ("png", Encoding::U16, TextureRange::Unorm), ("exr", Encoding::F32, TextureRange::Signed)]
            {
                for with_ao in [false, true] {
                    let set = |name: &str| -> (Vec<PathBuf>, PathBuf) {
                        let textures = (0..directions.textures()).map(|t| texture_path(&dir.join(name), t, ext)).collect();
                        (textures, dir.join(format!("{name}-ao.{ext}")))
                    };
                    let ((whole, whole_ao), (streamed, streamed_ao)) = (set("whole"), set("streamed"));
                    let map = relief_horizon::bake(&surface, &options, method);
                    write_map(&map, None, &Files { textures: &whole, ao: with_ao.then_some(whole_ao.as_path()), encoding, range }).unwrap();
                    let calls = std::sync::atomic::AtomicU32::new(0);
                    let progress = |done: u32, total: u32| {
                        assert_eq!((done, total), (calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1, directions.count()));
                    };
                    let files = Files { textures: &streamed, ao: with_ao.then_some(streamed_ao.as_path()), encoding, range };
                    bake_and_write(&surface, &options, method, &files, &progress).unwrap();
                    assert_eq!(calls.into_inner(), directions.count());
                    let what = format!("{edge:?} {directions:?} {limit:?} {method:?} {encoding:?} ao {with_ao}");
                    for (a, b) in whole.iter().zip(&streamed) {
                        assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap(), "{what}: {}", b.display());
                    }
                    if with_ao {
                        assert_eq!(std::fs::read(&whole_ao).unwrap(), std::fs::read(&streamed_ao).unwrap(), "{what}: ao");
                        std::fs::remove_file(&whole_ao).unwrap();
                        std::fs::remove_file(&streamed_ao).unwrap();
                    }
                }
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
