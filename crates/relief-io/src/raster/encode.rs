//! Encoding rasters as PNG and OpenEXR files, written atomically.

use std::io::{BufWriter, Write};
use std::path::Path;

use image::{ExtendedColorType, ImageEncoder};

use super::{Encoding, Format, Raster, flip_rows, shape_len};
use crate::{IoError, write_atomic};

/// How hard the PNG encoder compresses: the pixels are the same at every level, only the file's
/// size and the time to write it change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum PngCompression {
    /// Fast deflate: much quicker to write, somewhat larger files (the default: a baker's maps
    /// are usually rewritten more often than they are shipped).
    #[default]
    Fast,
    /// The encoder's balanced default.
    Balanced,
    /// The smallest files, slowest to write.
    Best,
}

impl PngCompression {
    /// Every level.
    pub const ALL: [PngCompression; 3] = [PngCompression::Fast, PngCompression::Balanced, PngCompression::Best];

    /// The level's name on the command line: `fast`, `balanced`, `best`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            PngCompression::Fast => "fast",
            PngCompression::Balanced => "balanced",
            PngCompression::Best => "best",
        }
    }

    fn image(self) -> image::codecs::png::CompressionType {
        use image::codecs::png::CompressionType;
        match self {
            PngCompression::Fast => CompressionType::Fast,
            PngCompression::Balanced => CompressionType::Default,
            PngCompression::Best => CompressionType::Best,
        }
    }
}

/// Options of [`write_raster_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct WriteOptions {
    /// PNG compression (EXR files are always losslessly compressed the same way).
    pub png: PngCompression,
}

/// Writes a [`Raster`] to `path` with the default [`WriteOptions`]; see [`write_raster_with`].
///
/// # Errors
/// As [`write_raster_with`].
pub fn write_raster(path: &Path, raster: &Raster, encoding: Encoding) -> Result<(), IoError> {
    write_raster_with(path, raster, encoding, &WriteOptions::default())
}

/// Writes a [`Raster`] to `path`, atomically (see [`write_atomic`]), flipping its rows so that the
/// file's top row is `v = 1`.
///
/// The format follows the extension: `.png` takes [`Encoding::U8`] or [`Encoding::U16`] (1
/// channel = gray, 2 = gray + alpha, 3 = RGB, 4 = RGBA; values clamped into `[0, 1]` and rounded to
/// nearest, written as they are: no gamma or sRGB chunk, no conversion); `.exr` takes
/// [`Encoding::F32`] (channels named Y; R, G; R, G, B; R, G, B, A; lossless
/// compression). Any other pairing is refused before anything is written.
///
/// # Errors
/// [`IoError::BadRaster`], [`IoError::NotFinite`] for a NaN or infinite value,
/// [`IoError::UnknownExtension`], [`IoError::EncodingMismatch`], [`IoError::Io`].
pub fn write_raster_with(path: &Path, raster: &Raster, encoding: Encoding, options: &WriteOptions) -> Result<(), IoError> {
    raster.check()?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .ok_or_else(|| IoError::UnknownExtension { path: path.to_path_buf() })?;
    let format = match ext.as_str() {
        "png" => Format::Png,
        "exr" => Format::Exr,
        _ => return Err(IoError::UnknownExtension { path: path.to_path_buf() }),
    };
    match (format, encoding) {
        (Format::Png, Encoding::U8 | Encoding::U16) | (Format::Exr, Encoding::F32) => {}
        _ => return Err(IoError::EncodingMismatch { path: path.to_path_buf(), encoding }),
    }
    let c = usize::from(raster.channels);
    let w = raster.width as usize;
    if let Some(k) = raster.data.iter().position(|v| !v.is_finite()) {
        let t = k / c;
        return Err(IoError::NotFinite {
            path: path.to_path_buf(),
            x: (t % w) as u32,
            y: raster.height - 1 - (t / w) as u32,
            value: raster.data[k],
        });
    }
    let mut top_first = raster.data.clone();
    flip_rows(&mut top_first, w * c);
    match format {
        Format::Png => write_png(path, raster, &top_first, encoding, options.png),
        _ => write_exr(path, raster, &top_first),
    }
}

/// Integer samples for [`write_png_samples`]: row-major, row 0 at `v = 0` (the bottom of the
/// picture), channels interleaved.
#[derive(Debug, Clone, Copy)]
pub enum PngSamples<'a> {
    /// 8 bits per sample.
    U8(&'a [u8]),
    /// 16 bits per sample.
    U16(&'a [u16]),
}

/// Writes integer samples to a PNG file at `path` as they are (atomically, rows flipped so the
/// file's top row is `v = 1`): the file [`write_raster_with`] writes for a raster of these values
/// over 255 (or 65535) with [`Encoding::U8`] (or [`Encoding::U16`]), without the float raster in
/// between (12 bytes per RGB texel instead of 3).
///
/// # Errors
/// [`IoError::BadRaster`] when the sample count does not fit `width x height x channels` (1 to
/// 4), [`IoError::UnknownExtension`] unless `path` ends in `.png`, [`IoError::Io`].
pub fn write_png_samples(
    path: &Path,
    width: u32,
    height: u32,
    channels: u8,
    samples: PngSamples<'_>,
    options: &WriteOptions,
) -> Result<(), IoError> {
    let color = check_png_samples(path, width, height, channels, samples)?;
    let row = width as usize * usize::from(channels);
    // The file's rows, top (v = 1) first, as the encoder takes them.
    let bytes: Vec<u8> = match samples {
        PngSamples::U8(s) => s.rchunks_exact(row).flatten().copied().collect(),
        // Native-endian words, as in `write_png`.
        PngSamples::U16(s) => s.rchunks_exact(row).flatten().flat_map(|v| v.to_ne_bytes()).collect(),
    };
    encode_png(path, width, height, &bytes, color, options.png)
}

/// [`write_png_samples`] for samples already in the file's order (the top row, `v = 1`, first):
/// the same file, with no flipped copy of the samples in between, so an image can be written
/// from the one buffer it was built in (a 16384² RGBA8 texture is 1 GiB; the copy would double
/// it).
///
/// # Errors
/// As [`write_png_samples`].
pub fn write_png_samples_top_first(
    path: &Path,
    width: u32,
    height: u32,
    channels: u8,
    samples: PngSamples<'_>,
    options: &WriteOptions,
) -> Result<(), IoError> {
    let color = check_png_samples(path, width, height, channels, samples)?;
    let bytes: &[u8] = match samples {
        PngSamples::U8(s) => s,
        // Native-endian words, as the encoder takes them (it writes PNG's big-endian itself).
        PngSamples::U16(s) => bytemuck::cast_slice(s),
    };
    encode_png(path, width, height, bytes, color, options.png)
}

/// Checks the sample count and the extension for the PNG writers; the encoder's colour type.
fn check_png_samples(path: &Path, width: u32, height: u32, channels: u8, samples: PngSamples<'_>) -> Result<ExtendedColorType, IoError> {
    let n = shape_len(width, height, channels)?;
    let got = match samples {
        PngSamples::U8(s) => s.len(),
        PngSamples::U16(s) => s.len(),
    };
    if got != n {
        return Err(IoError::BadRaster(format!(
            "a {width}x{height} image with {channels} channels needs {n} samples, got {got}"
        )));
    }
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if ext.as_deref() != Some("png") {
        return Err(IoError::UnknownExtension { path: path.to_path_buf() });
    }
    let c = usize::from(channels) - 1;
    Ok(match samples {
        PngSamples::U8(_) => [ExtendedColorType::L8, ExtendedColorType::La8, ExtendedColorType::Rgb8, ExtendedColorType::Rgba8][c],
        PngSamples::U16(_) => [ExtendedColorType::L16, ExtendedColorType::La16, ExtendedColorType::Rgb16, ExtendedColorType::Rgba16][c],
    })
}

fn encode_png(path: &Path, width: u32, height: u32, bytes: &[u8], color: ExtendedColorType, level: PngCompression) -> Result<(), IoError> {
    write_atomic(path, |file| {
        let mut out = BufWriter::new(file);
        let filter = image::codecs::png::FilterType::Adaptive;
        image::codecs::png::PngEncoder::new_with_quality(&mut out, level.image(), filter)
            .write_image(bytes, width, height, color)
            .map_err(std::io::Error::other)?;
        out.flush()
    })
}

fn write_png(path: &Path, raster: &Raster, values: &[f32], encoding: Encoding, level: PngCompression) -> Result<(), IoError> {
    let (bytes, color) = match encoding {
        Encoding::U8 => {
            let b: Vec<u8> = values.iter().map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
            let color = [ExtendedColorType::L8, ExtendedColorType::La8, ExtendedColorType::Rgb8, ExtendedColorType::Rgba8]
                [usize::from(raster.channels) - 1];
            (b, color)
        }
        _ => {
            // The encoder takes native-endian words and writes PNG's big-endian itself.
            let b: Vec<u8> = values
                .iter()
                .flat_map(|v| ((v.clamp(0.0, 1.0) * 65535.0).round() as u16).to_ne_bytes())
                .collect();
            let color = [ExtendedColorType::L16, ExtendedColorType::La16, ExtendedColorType::Rgb16, ExtendedColorType::Rgba16]
                [usize::from(raster.channels) - 1];
            (b, color)
        }
    };
    encode_png(path, raster.width, raster.height, &bytes, color, level)
}

fn write_exr(path: &Path, raster: &Raster, values: &[f32]) -> Result<(), IoError> {
    use exr::prelude::{AnyChannel, AnyChannels, FlatSamples, Image, Layer, LayerAttributes, SmallVec, WritableImage};
    let c = usize::from(raster.channels);
    let names: &[&str] = match c {
        1 => &["Y"],
        2 => &["R", "G"],
        3 => &["R", "G", "B"],
        _ => &["R", "G", "B", "A"],
    };
    let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let samples: Vec<f32> = values.iter().skip(k).step_by(c).copied().collect();
            AnyChannel::new(*name, FlatSamples::F32(samples))
        })
        .collect();
    // FAST_LOSSLESS leaves the line order unspecified, and the parallel compressor then writes
    // the tiles as they finish: the same image gave different bytes run to run. Increasing order
    // sorts them first, so one image is one file.
    let encoding = exr::prelude::Encoding {
        line_order: exr::prelude::LineOrder::Increasing,
        ..exr::prelude::Encoding::FAST_LOSSLESS
    };
    let layer = Layer::new(
        (raster.width as usize, raster.height as usize),
        LayerAttributes::default(),
        encoding,
        AnyChannels::sort(list),
    );
    let image = Image::from_layer(layer);
    write_atomic(path, |file| {
        let out = BufWriter::new(file);
        image.write().to_buffered(out).map_err(|e| match e {
            exr::error::Error::Io(io) => io,
            other => std::io::Error::other(other.to_string()),
        })
    })
}
