//! `relief height`: a normal map back to a height map, by integrating its slopes.

use std::path::PathBuf;

use relief_field::Edge;
use relief_io::{Encoding, Limits, Raster};
use relief_normal::{InverseOptions, NormalMap, Threads, YConvention};

use crate::cmd::args::edge_arg;
use crate::cmd::normal::extension;
use crate::error::{CliError, CliResult};

/// Arguments of `relief height`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The tangent-space normal map (PNG, JPEG or OpenEXR). PNG/JPEG values are read as 2v - 1, EXR
    /// values as signed components; a map with two channels, or a blue channel that is 0
    /// everywhere, is an RG map whose z is rebuilt.
    pub input: PathBuf,
    /// Where to write the heights (.png or .exr).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The map is DirectX-style (green points down the picture).
    #[arg(long)]
    pub y_down: bool,
    /// Boundary: wrap for a tiling map (periodic), clamp or mirror for none.
    #[arg(long, value_parser = edge_arg, default_value = "clamp")]
    pub edge: Edge,
    /// Height of white in UV units: heights are written as z / amplitude. By default the heights
    /// are stretched to [0, 1] and the amplitude that reproduces the normals is printed.
    #[arg(long)]
    pub amplitude: Option<f32>,
    /// Output encoding; by default png16 for .png and exr for .exr.
    #[arg(long, value_enum)]
    pub format: Option<HeightFormat>,
    /// Run on one thread.
    #[arg(long)]
    pub single_thread: bool,
}

/// `--format` of `relief height`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum HeightFormat {
    /// Gray, 8 bits (.png).
    Png8,
    /// Gray, 16 bits (.png).
    Png16,
    /// One 32-bit float channel Y (.exr).
    Exr,
}

/// Runs `relief height`.
pub fn run(args: Args) -> CliResult {
    let ext = extension(&args.output);
    let encoding = match (ext.as_str(), args.format) {
        ("png", None | Some(HeightFormat::Png16)) => Encoding::U16,
        ("png", Some(HeightFormat::Png8)) => Encoding::U8,
        ("exr", None | Some(HeightFormat::Exr)) => Encoding::F32,
        ("png" | "exr", Some(_)) => {
            return Err(CliError::usage(format!("{}: --format does not fit a .{ext} file", args.output.display())));
        }
        _ => return Err(CliError::usage(format!("{}: the output must end in .png or .exr", args.output.display()))),
    };
    if let Some(a) = args.amplitude {
        if !(a.is_finite() && a > 0.0) {
            return Err(CliError::usage(format!("--amplitude must be finite and > 0, got {a}")));
        }
    }
    relief_io::ensure_not_input(&args.output, &[&args.input]).map_err(CliError::failed)?;
    let raster = relief_io::read_raster(&args.input, &Limits::default()).map_err(CliError::failed)?;
    let y = if args.y_down { YConvention::Down } else { YConvention::Up };
    let c = usize::from(raster.channels);
    if c < 2 {
        return Err(CliError::file(&args.input, "a normal map needs at least two channels, this image is gray"));
    }
    let rg = c == 2 || raster.data.chunks_exact(c).all(|t| t[2] == 0.0);
    let data: Vec<f32> =
        if rg && c > 2 { raster.data.chunks_exact(c).flat_map(|t| [t[0], t[1]]).collect() } else { raster.data.clone() };
    let channels = if rg { 2 } else { raster.channels };
    let decoded = if extension(&args.input) == "exr" {
        NormalMap::from_signed(raster.width, raster.height, channels, &data, y)
    } else {
        NormalMap::from_unorm(raster.width, raster.height, channels, &data, y)
    };
    let map = decoded.map_err(|e| CliError::file(&args.input, e))?;
    let threads = if args.single_thread { Threads::Single } else { Threads::All };
    let opts = InverseOptions { edge: args.edge, threads, ..Default::default() };
    let integrated = relief_normal::height_from_normals(&map, &opts).map_err(|e| CliError::file(&args.input, e))?;
    let (field, amplitude) = integrated.to_field(args.amplitude).map_err(|e| CliError::file(&args.input, e))?;
    relief_io::write_raster(&args.output, &Raster::from_height(&field), encoding).map_err(CliError::failed)?;
    println!(
        "wrote {}: {}x{} heights; amplitude {amplitude} reproduces the normals",
        args.output.display(),
        field.width(),
        field.height()
    );
    Ok(())
}
