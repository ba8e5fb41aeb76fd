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
    /// Look for occluders only this far away, in UV units.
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
}

/// `PREFIX_t.ext`.
fn texture_path(prefix: &Path, t: usize, ext: &str) -> PathBuf {
    let mut name = prefix.as_os_str().to_owned();
    name.push(format!("_{t}.{ext}"));
    PathBuf::from(name)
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
    if mesh.is_some() && (args.max_distance.is_some() || args.method != MethodArg::Sweep) {
        return Err(CliError::usage("--mesh searches the whole mesh: --max-distance and --method do not apply"));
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
    let (map, mesh_ao) = match &mesh {
        Some(m) => {
            let baked = crate::cmd::mesh_horizon::bake(m, &surface, directions, args.world_scale, args.ao.is_some())?;
            (baked.map, baked.ao)
        }
        None => (relief_horizon::bake_with_progress(&surface, &options, method, &progress), None),
    };
    if let Some(b) = bar {
        b.finish_and_clear();
    }

    // Encode everything first, so that a failure writes nothing.
    let mut rasters = Vec::with_capacity(outputs.len() + 1);
    for t in 0..directions.textures() {
        let data = map.texture(t, range).map_err(CliError::failed)?;
        rasters.push(Raster::from_data(w, h, 4, data).map_err(CliError::failed)?);
    }
    let ao = match &args.ao {
        Some(_) => {
            let visibility = mesh_ao.unwrap_or_else(|| map.ambient_occlusion());
            Some(Raster::from_data(w, h, 1, visibility).map_err(CliError::failed)?)
        }
        None => None,
    };
    let mut jobs: Vec<(&Path, &Raster)> =
        outputs.iter().map(PathBuf::as_path).zip(rasters.iter()).collect();
    if let (Some(path), Some(raster)) = (&args.ao, &ao) {
        jobs.push((path, raster));
    }
    for (n, (path, raster)) in jobs.iter().enumerate() {
        if let Err(e) = relief_io::write_raster(path, raster, encoding) {
            // Each file is written atomically; also take back the ones of this set already
            // written, so a failed run leaves no half set of textures behind.
            for (done, _) in &jobs[..n] {
                let _ = std::fs::remove_file(done);
            }
            return Err(CliError::file(path, e));
        }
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
