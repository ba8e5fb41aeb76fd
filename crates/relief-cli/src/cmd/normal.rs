//! `relief normal`: a height (or depth) map to a normal map.

use std::path::{Path, PathBuf};

use relief_field::{Edge, Surface};
use relief_io::{Encoding, HeightChannel, HeightRange, HeightReadOptions, PngCompression, Raster};
use relief_normal::{Filter, NormalEncoding, NormalMap, NormalOptions, Threads, YConvention};

use crate::cmd::args::edge_arg;
use crate::error::{CliError, CliResult};

/// Arguments of `relief normal`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The height map (PNG 8/16-bit, JPEG or OpenEXR; white = high unless --depth).
    pub input: PathBuf,
    /// Where to write the normal map (.png or .exr).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Slope filter: central, sobel3, sobel5, scharr or prewitt (relief-normal's names, which
    /// scene files use too).
    #[arg(long, value_parser = filter_arg, default_value = "sobel3")]
    pub filter: Filter,
    /// How texels beyond the border are read (wrap for tiling textures).
    #[arg(long, value_parser = edge_arg, default_value = "clamp")]
    pub edge: Edge,
    /// Height of white in UV units (1.0 = as tall as the texture is wide); the slope gain per
    /// texel, the lecture's s, is amplitude * width.
    // allow_hyphen_values: a negative value must reach the one-line check, not clap's usage dump.
    #[arg(long, default_value_t = 0.02, allow_hyphen_values = true)]
    pub amplitude: f32,
    /// Write DirectX-style normals (green points down the picture); the default is OpenGL/glTF.
    #[arg(long)]
    pub y_down: bool,
    /// The input is a depth map (white = deep).
    #[arg(long)]
    pub depth: bool,
    /// Output encoding; by default png8 for .png and exr for .exr.
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Which image channel holds the heights.
    #[arg(long, value_enum, default_value_t = ChannelArg::Luminance)]
    pub channel: ChannelArg,
    /// What to do with float heights outside [0, 1].
    #[arg(long, value_enum, default_value_t = RangeArg::Reject)]
    pub range: RangeArg,
    /// Also write the mip chain (levels 1.. and their Toksvig lengths) into this folder.
    #[arg(long)]
    pub mips: Option<PathBuf>,
    /// Run on one thread.
    #[arg(long)]
    pub single_thread: bool,
    /// PNG compression: fast (default: quick to write), balanced, or best (smallest files). The
    /// pixels are the same at every level.
    #[arg(long, value_parser = png_compression_arg, default_value = "fast")]
    pub png_compression: PngCompression,
    /// Print how long each step took (decode, filter, encode and write; mips when asked) and its
    /// share of the whole, on one line to stderr.
    #[arg(long)]
    pub timings: bool,
}

/// Wall time per step of one run, for `--timings`.
#[derive(Default)]
struct Timings(Vec<(&'static str, f64)>);

impl Timings {
    /// Records the time since `since` as step `name` and restarts the clock.
    fn step(&mut self, name: &'static str, since: &mut std::time::Instant) {
        self.0.push((name, since.elapsed().as_secs_f64()));
        *since = std::time::Instant::now();
    }

    /// `decode 12.3 ms (40%), ...; total 30.1 ms`.
    fn line(&self) -> String {
        let total: f64 = self.0.iter().map(|s| s.1).sum();
        let parts: Vec<String> = self
            .0
            .iter()
            .map(|&(name, t)| format!("{name} {:.1} ms ({:.0}%)", t * 1e3, 100.0 * t / total.max(f64::MIN_POSITIVE)))
            .collect();
        format!("relief normal: {}; total {:.1} ms", parts.join(", "), total * 1e3)
    }
}

/// `--png-compression`: a level by relief-io's name for it.
fn png_compression_arg(name: &str) -> Result<PngCompression, String> {
    PngCompression::ALL.into_iter().find(|c| c.name() == name).ok_or_else(|| {
        let names: Vec<&str> = PngCompression::ALL.iter().map(|c| c.name()).collect();
        format!("`{name}` is not one of {}", names.join(", "))
    })
}

/// `--filter`: a filter by relief-normal's name for it.
fn filter_arg(name: &str) -> Result<Filter, String> {
    Filter::ALL.into_iter().find(|f| f.name() == name).ok_or_else(|| {
        let names: Vec<&str> = Filter::ALL.iter().map(|f| f.name()).collect();
        format!("`{name}` is not one of {}", names.join(", "))
    })
}

/// `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// RGB, 8 bits per channel (.png).
    Png8,
    /// RGB, 16 bits per channel (.png).
    Png16,
    /// RGBA, 32-bit float, signed components (.exr).
    Exr,
    /// x and y in red and green, 8 bits, blue 0 (.png); z is rebuilt by the reader.
    Rg8,
    /// x and y in red and green, 16 bits, blue 0 (.png).
    Rg16,
}

/// `--channel`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum ChannelArg {
    /// Rec. 709 luminance of the linear values.
    Luminance,
    /// Red.
    Red,
    /// Green.
    Green,
    /// Blue.
    Blue,
    /// Alpha.
    Alpha,
}

/// `--range`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum RangeArg {
    /// Refuse the file.
    Reject,
    /// Clamp into [0, 1].
    Clamp,
    /// Map the lowest value to 0 and the highest to 1.
    Normalize,
}

/// The file extension, lower-cased.
pub(crate) fn extension(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default()
}

/// The format `--format` or the extension implies, refusing a mismatch (a usage error).
pub(crate) fn output_format(path: &Path, format: Option<FormatArg>) -> Result<FormatArg, CliError> {
    let ext = extension(path);
    match (ext.as_str(), format) {
        ("png", None) => Ok(FormatArg::Png8),
        ("exr", None) => Ok(FormatArg::Exr),
        ("png", Some(f @ (FormatArg::Png8 | FormatArg::Png16 | FormatArg::Rg8 | FormatArg::Rg16)))
        | ("exr", Some(f @ FormatArg::Exr)) => Ok(f),
        ("png" | "exr", Some(f)) => Err(CliError::usage(format!(
            "{}: --format {} does not fit a .{ext} file",
            path.display(),
            clap::ValueEnum::to_possible_value(&f).map(|v| v.get_name().to_string()).unwrap_or_default()
        ))),
        _ => Err(CliError::usage(format!("{}: the output must end in .png or .exr", path.display()))),
    }
}

/// Encodes a normal map as a raster `relief-io` writes, with its file encoding.
pub(crate) fn to_raster(map: &NormalMap, format: FormatArg, y: YConvention) -> Result<(Raster, Encoding), CliError> {
    let (enc, file_enc) = match format {
        FormatArg::Png8 => (NormalEncoding::Rgb8, Encoding::U8),
        FormatArg::Png16 => (NormalEncoding::Rgb16, Encoding::U16),
        FormatArg::Exr => (NormalEncoding::Rgba32F, Encoding::F32),
        FormatArg::Rg8 => (NormalEncoding::Rg8, Encoding::U8),
        FormatArg::Rg16 => (NormalEncoding::Rg16, Encoding::U16),
    };
    let encoded = map.encode(enc, y);
    let mut values = encoded.to_f32();
    let mut channels = encoded.channels();
    if channels == 2 {
        // A two-channel PNG would be gray + alpha; RG maps go out as RGB with blue 0.
        values = values.chunks_exact(2).flat_map(|t| [t[0], t[1], 0.0]).collect();
        channels = 3;
    }
    let raster = Raster::from_data(map.width(), map.height(), channels, values).map_err(CliError::failed)?;
    Ok((raster, file_enc))
}

/// A normal map encoded for its file: PNG samples as they are, or an EXR raster.
enum Encoded {
    /// 8-bit samples (RGB).
    Png8(Vec<u8>),
    /// 16-bit samples (RGB).
    Png16(Vec<u16>),
    /// Float RGBA.
    Exr(Raster),
}

/// Encodes a normal map for its file; PNG maps stay integers (the float raster would take 12
/// bytes per texel for 3). Two-channel maps go out as RGB with blue 0.
fn encode_for_file(map: &NormalMap, format: FormatArg, y: YConvention) -> Result<Encoded, CliError> {
    Ok(match format {
        FormatArg::Exr => Encoded::Exr(to_raster(map, format, y)?.0),
        FormatArg::Png8 | FormatArg::Rg8 => {
            let enc = if format == FormatArg::Png8 { NormalEncoding::Rgb8 } else { NormalEncoding::Rg8 };
            match map.encode(enc, y) {
                relief_normal::EncodedNormals::U8 { channels: 2, data } => {
                    Encoded::Png8(data.chunks_exact(2).flat_map(|t| [t[0], t[1], 0]).collect())
                }
                relief_normal::EncodedNormals::U8 { data, .. } => Encoded::Png8(data),
                _ => return Err(CliError::failed("an 8-bit normal encoding gave other samples")),
            }
        }
        FormatArg::Png16 | FormatArg::Rg16 => {
            let enc = if format == FormatArg::Png16 { NormalEncoding::Rgb16 } else { NormalEncoding::Rg16 };
            match map.encode(enc, y) {
                relief_normal::EncodedNormals::U16 { channels: 2, data } => {
                    Encoded::Png16(data.chunks_exact(2).flat_map(|t| [t[0], t[1], 0]).collect())
                }
                relief_normal::EncodedNormals::U16 { data, .. } => Encoded::Png16(data),
                _ => return Err(CliError::failed("a 16-bit normal encoding gave other samples")),
            }
        }
    })
}

/// Writes what [`encode_for_file`] made.
fn write_encoded(path: &Path, map: &NormalMap, encoded: &Encoded, write: &relief_io::WriteOptions) -> CliResult {
    let (w, h) = (map.width(), map.height());
    let png = |samples| relief_io::write_png_samples(path, w, h, 3, samples, write);
    match encoded {
        Encoded::Png8(data) => png(relief_io::PngSamples::U8(data)),
        Encoded::Png16(data) => png(relief_io::PngSamples::U16(data)),
        Encoded::Exr(raster) => relief_io::write_raster_with(path, raster, Encoding::F32, write),
    }
    .map_err(CliError::failed)
}

/// A PNG normal map's samples in the file's order (top row first, RGB), made by strips, and the
/// time its filtering and its encoding took.
struct PngStrips {
    width: u32,
    height: u32,
    samples: StripSamples,
    filter: f64,
    encode: f64,
}

/// The samples of [`PngStrips`].
enum StripSamples {
    /// 8 bits.
    U8(Vec<u8>),
    /// 16 bits.
    U16(Vec<u16>),
}

impl PngStrips {
    /// Writes the file (atomically, as every relief-io writer).
    fn write(&self, path: &Path, write: &relief_io::WriteOptions) -> CliResult {
        let samples = match &self.samples {
            StripSamples::U8(d) => relief_io::PngSamples::U8(d),
            StripSamples::U16(d) => relief_io::PngSamples::U16(d),
        };
        relief_io::write_png_samples_top_first(path, self.width, self.height, 3, samples, write).map_err(CliError::failed)
    }
}

/// Texels filtered per strip: a few MiB of normals, many rows for rayon to share out.
const STRIP_TEXELS: usize = 1 << 20;

/// The PNG file's samples of `surface`'s normal map (any PNG `format`), filtered and encoded a
/// strip of rows at a time with [`relief_normal::normal_map_rows`]: sample for sample what
/// [`encode_for_file`] gives for the whole map, rows in the file's order.
fn png_by_strips(surface: &Surface, opts: &NormalOptions, format: FormatArg, y: YConvention) -> Result<PngStrips, CliError> {
    let (w, h) = surface.field.size();
    let enc = match format {
        FormatArg::Png8 => NormalEncoding::Rgb8,
        FormatArg::Rg8 => NormalEncoding::Rg8,
        FormatArg::Png16 => NormalEncoding::Rgb16,
        FormatArg::Rg16 => NormalEncoding::Rg16,
        FormatArg::Exr => return Err(CliError::failed("an EXR normal map is not written by strips")),
    };
    let row = w as usize * 3;
    let total = row * h as usize;
    let mut samples = if matches!(enc, NormalEncoding::Rgb8 | NormalEncoding::Rg8) {
        StripSamples::U8(vec![0; total])
    } else {
        StripSamples::U16(vec![0; total])
    };
    let rows = (STRIP_TEXELS / w as usize).clamp(1, h as usize) as u32;
    let (mut filter, mut encode) = (0.0, 0.0);
    for start in (0..h).step_by(rows as usize) {
        let clock = std::time::Instant::now();
        let strip = relief_normal::normal_map_rows(surface, opts, start..start + rows);
        filter += clock.elapsed().as_secs_f64();
        let clock = std::time::Instant::now();
        // Field row j is the file's row h - 1 - j (the file's top is v = 1).
        let file_row = |r: usize| (h - 1 - start) as usize - r;
        match (strip.encode(enc, y), &mut samples) {
            (relief_normal::EncodedNormals::U8 { channels, data }, StripSamples::U8(out)) => {
                place_rows(&data, usize::from(channels), w as usize, out, file_row);
            }
            (relief_normal::EncodedNormals::U16 { channels, data }, StripSamples::U16(out)) => {
                place_rows(&data, usize::from(channels), w as usize, out, file_row);
            }
            _ => return Err(CliError::failed("a normal encoding gave other samples than its format's")),
        }
        encode += clock.elapsed().as_secs_f64();
    }
    Ok(PngStrips { width: w, height: h, samples, filter, encode })
}

/// Copies a strip's encoded rows (`channels` = 2 or 3 per texel) into the RGB file rows
/// `file_row(r)` of `out`; two-channel maps get blue 0, as [`encode_for_file`] writes them.
fn place_rows<T: Copy + Default>(data: &[T], channels: usize, w: usize, out: &mut [T], file_row: impl Fn(usize) -> usize) {
    for (r, src) in data.chunks_exact(w * channels).enumerate() {
        let dst = &mut out[file_row(r) * w * 3..][..w * 3];
        if channels == 3 {
            dst.copy_from_slice(src);
        } else {
            for (d, s) in dst.chunks_exact_mut(3).zip(src.chunks_exact(channels)) {
                d[0] = s[0];
                d[1] = s[1];
                d[2] = T::default();
            }
        }
    }
}

/// Runs `relief normal`.
pub fn run(args: Args) -> CliResult {
    let format = output_format(&args.output, args.format)?;
    if !(args.amplitude.is_finite() && args.amplitude >= 0.0) {
        return Err(CliError::usage(format!("--amplitude must be finite and >= 0, got {}", args.amplitude)));
    }
    relief_io::ensure_not_input(&args.output, &[&args.input]).map_err(CliError::failed)?;
    let opts = HeightReadOptions {
        channel: match args.channel {
            ChannelArg::Luminance => HeightChannel::Luminance,
            ChannelArg::Red => HeightChannel::Red,
            ChannelArg::Green => HeightChannel::Green,
            ChannelArg::Blue => HeightChannel::Blue,
            ChannelArg::Alpha => HeightChannel::Alpha,
        },
        depth: false,
        range: match args.range {
            RangeArg::Reject => HeightRange::Reject,
            RangeArg::Clamp => HeightRange::Clamp,
            RangeArg::Normalize => HeightRange::Normalize,
        },
        ..Default::default()
    };
    let (mut timings, mut clock) = (Timings::default(), std::time::Instant::now());
    let field = relief_io::read_height(&args.input, &opts).map_err(CliError::failed)?;
    let surface = Surface::new(field, args.amplitude, args.edge).map_err(CliError::usage)?;
    timings.step("decode", &mut clock);
    let filter = args.filter;
    let threads = if args.single_thread { Threads::Single } else { Threads::All };
    let y = if args.y_down { YConvention::Down } else { YConvention::Up };
    // The encoders run on rayon's threads: with --single-thread, on a pool of one.
    let one = args
        .single_thread
        .then(|| rayon::ThreadPoolBuilder::new().num_threads(1).build())
        .transpose()
        .map_err(CliError::failed)?;
    let encode = |m: &NormalMap| match &one {
        Some(pool) => pool.install(|| encode_for_file(m, format, y)),
        None => encode_for_file(m, format, y),
    };
    let normal_opts = NormalOptions { filter, depth: args.depth, threads };
    let write = relief_io::WriteOptions { png: args.png_compression };
    if args.mips.is_none() && format != FormatArg::Exr {
        // PNG without mips: filtered and encoded a strip at a time into the file's samples, never
        // holding the map as floats (3 GiB at 16384²); the same file as the whole map's.
        let strips = match &one {
            Some(pool) => pool.install(|| png_by_strips(&surface, &normal_opts, format, y)),
            None => png_by_strips(&surface, &normal_opts, format, y),
        }?;
        drop(surface);
        timings.0.push(("filter", strips.filter));
        timings.0.push(("encode", strips.encode));
        clock = std::time::Instant::now();
        strips.write(&args.output, &write)?;
        timings.step("write", &mut clock);
        if args.timings {
            eprintln!("{}", timings.line());
        }
        return Ok(());
    }
    let map = relief_normal::normal_map(&surface, &normal_opts);
    drop(surface);
    timings.step("filter", &mut clock);

    if let Some(dir) = &args.mips {
        std::fs::create_dir_all(dir).map_err(|e| CliError::file(dir, e))?;
        let ext = extension(&args.output);
        let stem = args.output.file_stem().and_then(|s| s.to_str()).unwrap_or("normal").to_string();
        for (k, level) in map.mip_chain().iter().enumerate().skip(1) {
            let normal_path = dir.join(format!("{stem}-mip{k}.{ext}"));
            let length_path = dir.join(format!("{stem}-mip{k}-length.{ext}"));
            relief_io::ensure_not_input(&normal_path, &[&args.input]).map_err(CliError::failed)?;
            relief_io::ensure_not_input(&length_path, &[&args.input]).map_err(CliError::failed)?;
            write_encoded(&normal_path, &level.normals, &encode(&level.normals)?, &write)?;
            let lengths =
                Raster::from_data(level.normals.width(), level.normals.height(), 1, level.length.clone())
                    .map_err(CliError::failed)?;
            let len_enc = if ext == "exr" { Encoding::F32 } else { Encoding::U16 };
            relief_io::write_raster_with(&length_path, &lengths, len_enc, &write).map_err(CliError::failed)?;
        }
        timings.step("mips", &mut clock);
    }
    let encoded = encode(&map)?;
    timings.step("encode", &mut clock);
    write_encoded(&args.output, &map, &encoded, &write)?;
    timings.step("write", &mut clock);
    if args.timings {
        eprintln!("{}", timings.line());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use relief_field::HeightField;

    use super::*;

    #[test]
    fn strips_write_the_whole_maps_png_byte_for_byte() {
        let dir = std::env::temp_dir().join(format!("relief-normal-strips-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (whole_path, strips_path) = (dir.join("whole.png"), dir.join("strips.png"));
        // A small map is one strip (the placement across strips is the next test's): every PNG
        // format, filter, edge, flag and compression level, compared as files.
        let field = HeightField::from_fn(23, 17, |i, j| (((i * 7 + j * 11 + i * j) % 19) as f32 / 19.0).powi(2)).unwrap();
        for edge in [Edge::Clamp, Edge::Wrap, Edge::Mirror] {
            let surface = Surface::new(field.clone(), 0.05, edge).unwrap();
            for format in [FormatArg::Png8, FormatArg::Png16, FormatArg::Rg8, FormatArg::Rg16] {
                for filter in Filter::ALL {
                    for (depth, y, threads) in [
                        (false, YConvention::Up, Threads::All),
                        (true, YConvention::Down, Threads::Single),
                        (false, YConvention::Down, Threads::All),
                    ] {
                        let opts = NormalOptions { filter, depth, threads };
                        for png in PngCompression::ALL {
                            let write = relief_io::WriteOptions { png };
                            let map = relief_normal::normal_map(&surface, &opts);
                            write_encoded(&whole_path, &map, &encode_for_file(&map, format, y).unwrap(), &write).unwrap();
                            png_by_strips(&surface, &opts, format, y).unwrap().write(&strips_path, &write).unwrap();
                            assert_eq!(
                                std::fs::read(&whole_path).unwrap(),
                                std::fs::read(&strips_path).unwrap(),
                                "{edge:?} {format:?} {filter} depth {depth} {y:?} {threads:?} {png:?}"
                            );
                        }
                    }
                }
            }
        }
        assert!(png_by_strips(&Surface::new(field, 0.05, Edge::Clamp).unwrap(), &NormalOptions::default(), FormatArg::Exr, YConvention::Up).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn rows_land_in_the_files_order_across_strips() {
        // Several strips (one row each at this width): the row placement across strip borders.
        let w = STRIP_TEXELS as u32;
        let field = HeightField::from_fn(w, 3, |i, j| ((i % 5) as f32 * 0.1 + j as f32 * 0.2).min(1.0)).unwrap();
        let surface = Surface::new(field, 0.01, Edge::Wrap).unwrap();
        let opts = NormalOptions::default();
        let strips = png_by_strips(&surface, &opts, FormatArg::Rg8, YConvention::Up).unwrap();
        let map = relief_normal::normal_map(&surface, &opts);
        let Encoded::Png8(whole) = encode_for_file(&map, FormatArg::Rg8, YConvention::Up).unwrap() else { panic!("8-bit") };
        let StripSamples::U8(got) = strips.samples else { panic!("8-bit") };
        let row = w as usize * 3;
        let flipped: Vec<u8> = whole.rchunks_exact(row).flatten().copied().collect();
        assert!(got == flipped, "the strips' rows are the whole map's, top row first");
    }
}
