//! Linear rasters in and out of PNG, JPEG and OpenEXR files, and height fields read from them.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, Write};
use std::path::Path;

use image::{DynamicImage, ExtendedColorType, ImageDecoder, ImageEncoder};
use relief_field::HeightField;

use crate::{IoError, Limits, write_atomic};

/// How the values of a [`Raster`] are stored in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// 8 bits per channel, `round(v * 255)` of `v` clamped into `[0, 1]` (PNG).
    U8,
    /// 16 bits per channel, `round(v * 65535)` of `v` clamped into `[0, 1]` (PNG).
    U16,
    /// 32-bit floats, values as they are (OpenEXR).
    F32,
}

impl std::fmt::Display for Encoding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Encoding::U8 => "8-bit",
            Encoding::U16 => "16-bit",
            Encoding::F32 => "32-bit float",
        })
    }
}

/// A linear raster: row-major, row 0 at `v = 0`, the **bottom** of the picture (relief's UV
/// convention; files store their top row first and are flipped on the way in and out), with
/// `channels` interleaved values per texel.
///
/// Values read from integer formats lie in `[0, 1]`; they are never sRGB-decoded, because every
/// raster relief handles (heights, normals, horizons) is data, not colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    /// Texels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Values per texel, 1 to 4 (gray, gray + alpha, RGB, RGBA).
    pub channels: u8,
    /// `width * height * channels` values, `data[(j * width + i) * channels + c]`.
    pub data: Vec<f32>,
}

impl Raster {
    /// A raster of zeros.
    ///
    /// # Errors
    /// [`IoError::BadRaster`] for a zero size or a channel count outside `1..=4`.
    pub fn new(width: u32, height: u32, channels: u8) -> Result<Self, IoError> {
        let n = shape_len(width, height, channels)?;
        Ok(Self { width, height, channels, data: vec![0.0; n] })
    }

    /// Wraps existing values.
    ///
    /// # Errors
    /// [`IoError::BadRaster`] for a zero size, a channel count outside `1..=4`, or a data length
    /// other than `width * height * channels`.
    pub fn from_data(width: u32, height: u32, channels: u8, data: Vec<f32>) -> Result<Self, IoError> {
        let r = Self { width, height, channels, data };
        r.check()?;
        Ok(r)
    }

    /// The one-channel raster of a height field's values.
    #[must_use]
    pub fn from_height(field: &HeightField) -> Self {
        Self { width: field.width(), height: field.height(), channels: 1, data: field.as_slice().to_vec() }
    }

    /// The values of texel `(i, j)` (row `j` counted from the bottom), or `None` outside.
    #[must_use]
    pub fn texel(&self, i: u32, j: u32) -> Option<&[f32]> {
        if i >= self.width || j >= self.height {
            return None;
        }
        let c = usize::from(self.channels);
        let k = (j as usize * self.width as usize + i as usize) * c;
        self.data.get(k..k + c)
    }

    /// Checks that the fields agree with each other.
    ///
    /// # Errors
    /// [`IoError::BadRaster`] saying what is wrong.
    pub fn check(&self) -> Result<(), IoError> {
        let n = shape_len(self.width, self.height, self.channels)?;
        if self.data.len() != n {
            return Err(IoError::BadRaster(format!(
                "a {}x{} raster with {} channels needs {n} values, got {}",
                self.width,
                self.height,
                self.channels,
                self.data.len()
            )));
        }
        Ok(())
    }

    /// The same raster with its rows in the opposite order.
    fn flipped(mut self) -> Self {
        flip_rows(&mut self.data, self.width as usize * usize::from(self.channels));
        self
    }
}

fn shape_len(width: u32, height: u32, channels: u8) -> Result<usize, IoError> {
    if width == 0 || height == 0 {
        return Err(IoError::BadRaster(format!("a raster needs at least one texel, got {width}x{height}")));
    }
    if !(1..=4).contains(&channels) {
        return Err(IoError::BadRaster(format!("a raster has 1 to 4 channels, got {channels}")));
    }
    usize::try_from(u64::from(width) * u64::from(height) * u64::from(channels))
        .map_err(|_| IoError::BadRaster(format!("a {width}x{height} raster does not fit in memory")))
}

/// Reverses the order of rows of `row_len` values each.
fn flip_rows<T>(data: &mut [T], row_len: usize) {
    if row_len == 0 {
        return;
    }
    let rows = data.len() / row_len;
    for j in 0..rows / 2 {
        let (top, bottom) = data.split_at_mut((rows - 1 - j) * row_len);
        top[j * row_len..(j + 1) * row_len].swap_with_slice(&mut bottom[..row_len]);
    }
}

/// The file formats relief reads, told apart by their first bytes, not their names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Png,
    Jpeg,
    Exr,
}

fn sniff(path: &Path, file: &mut File) -> Result<Format, IoError> {
    let mut magic = [0u8; 8];
    let mut got = 0;
    while got < magic.len() {
        match file.read(&mut magic[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(source) => return Err(IoError::Io { path: path.to_path_buf(), source }),
        }
    }
    file.rewind().map_err(|source| IoError::Io { path: path.to_path_buf(), source })?;
    let m = &magic[..got];
    if m.starts_with(b"\x89PNG\r\n\x1a\n") {
        Ok(Format::Png)
    } else if m.starts_with(&[0xff, 0xd8, 0xff]) {
        Ok(Format::Jpeg)
    } else if m.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        Ok(Format::Exr)
    } else if got == 0 {
        Err(IoError::Decode { path: path.to_path_buf(), cause: "the file is empty".into() })
    } else {
        Err(IoError::UnsupportedFormat { path: path.to_path_buf() })
    }
}

/// Reads a PNG (8 or 16 bits per channel), JPEG or OpenEXR file into a linear [`Raster`], row 0 at
/// the bottom of the picture.
///
/// Integer formats give values in `[0, 1]` (`byte / 255`, `word / 65535`), never sRGB-decoded.
/// EXR channels are read as 32-bit floats as they are, in the order R, G, B, A (or Y, A for a
/// luminance file; any other channel names in their stored order); NaN and infinities are kept here
/// and refused by [`read_height`]. The format is told by the file's first bytes.
///
/// The image's size is checked against `limits` from its header, before any pixel memory is
/// allocated.
///
/// # Errors
/// [`IoError::Io`] when the file cannot be opened or read, [`IoError::UnsupportedFormat`],
/// [`IoError::TooLarge`], [`IoError::Decode`] for a malformed or truncated file.
pub fn read_raster(path: &Path, limits: &Limits) -> Result<Raster, IoError> {
    let mut file = File::open(path).map_err(|source| IoError::Io { path: path.to_path_buf(), source })?;
    match sniff(path, &mut file)? {
        Format::Exr => read_exr(path, file, limits),
        format => read_image(path, file, format, limits),
    }
}

fn check_limits(path: &Path, width: u64, height: u64, channels: u64, limits: &Limits) -> Result<(), IoError> {
    let bytes = width.saturating_mul(height).saturating_mul(channels).saturating_mul(4);
    if width > u64::from(limits.max_width) || height > u64::from(limits.max_height) || bytes > limits.max_bytes {
        return Err(IoError::TooLarge { path: path.to_path_buf(), width, height, limits: limits.clone() });
    }
    if width == 0 || height == 0 {
        return Err(IoError::Decode { path: path.to_path_buf(), cause: format!("the image is {width}x{height}") });
    }
    Ok(())
}

fn decode_error(path: &Path, e: image::ImageError) -> IoError {
    match e {
        image::ImageError::Limits(_) => IoError::Decode {
            path: path.to_path_buf(),
            cause: format!("the image is larger than the decoder may allocate ({e})"),
        },
        image::ImageError::IoError(source) if source.kind() != std::io::ErrorKind::UnexpectedEof => {
            IoError::Io { path: path.to_path_buf(), source }
        }
        other => IoError::Decode { path: path.to_path_buf(), cause: other.to_string() },
    }
}

fn read_image(path: &Path, file: File, format: Format, limits: &Limits) -> Result<Raster, IoError> {
    let mut reader = image::ImageReader::new(BufReader::new(file));
    reader.set_format(match format {
        Format::Png => image::ImageFormat::Png,
        _ => image::ImageFormat::Jpeg,
    });
    let mut il = image::Limits::default();
    il.max_image_width = Some(limits.max_width);
    il.max_image_height = Some(limits.max_height);
    il.max_alloc = Some(limits.max_bytes);
    reader.limits(il);
    let decoder = reader.into_decoder().map_err(|e| match e {
        // The decoder refuses a size over the limits from the header alone; say which limit.
        image::ImageError::Limits(_) => IoError::TooLarge {
            path: path.to_path_buf(),
            width: 0,
            height: 0,
            limits: limits.clone(),
        },
        e => decode_error(path, e),
    })?;
    let (w, h) = decoder.dimensions();
    let channels = decoder.color_type().channel_count();
    check_limits(path, w.into(), h.into(), channels.into(), limits)?;
    let img = DynamicImage::from_decoder(decoder).map_err(|e| decode_error(path, e))?;
    let (width, height) = (img.width(), img.height());
    let (channels, data): (u8, Vec<f32>) = match img {
        DynamicImage::ImageLuma8(b) => (1, b.into_raw().into_iter().map(unorm8).collect()),
        DynamicImage::ImageLumaA8(b) => (2, b.into_raw().into_iter().map(unorm8).collect()),
        DynamicImage::ImageRgb8(b) => (3, b.into_raw().into_iter().map(unorm8).collect()),
        DynamicImage::ImageRgba8(b) => (4, b.into_raw().into_iter().map(unorm8).collect()),
        DynamicImage::ImageLuma16(b) => (1, b.into_raw().into_iter().map(unorm16).collect()),
        DynamicImage::ImageLumaA16(b) => (2, b.into_raw().into_iter().map(unorm16).collect()),
        DynamicImage::ImageRgb16(b) => (3, b.into_raw().into_iter().map(unorm16).collect()),
        DynamicImage::ImageRgba16(b) => (4, b.into_raw().into_iter().map(unorm16).collect()),
        DynamicImage::ImageRgb32F(b) => (3, b.into_raw()),
        DynamicImage::ImageRgba32F(b) => (4, b.into_raw()),
        other => {
            let c = other.color().channel_count();
            let data = match c {
                1 | 3 => other.to_rgb32f().into_raw(),
                _ => other.to_rgba32f().into_raw(),
            };
            (if c <= 3 { 3 } else { 4 }, data)
        }
    };
    Ok(Raster::from_data(width, height, channels, data)?.flipped())
}

fn unorm8(v: u8) -> f32 {
    f32::from(v) / 255.0
}

fn unorm16(v: u16) -> f32 {
    f32::from(v) / 65535.0
}

fn read_exr(path: &Path, file: File, limits: &Limits) -> Result<Raster, IoError> {
    use exr::prelude::*;
    let exr_err = |e: exr::error::Error| match e {
        exr::error::Error::Io(source) if source.kind() != std::io::ErrorKind::UnexpectedEof => {
            IoError::Io { path: path.to_path_buf(), source }
        }
        other => IoError::Decode { path: path.to_path_buf(), cause: format!("not a readable OpenEXR file: {other}") },
    };
    // The header first, so that a file claiming a huge size is refused before pixels are read.
    let mut buffered = BufReader::new(file);
    let meta = MetaData::read_from_buffered(&mut buffered, false).map_err(exr_err)?;
    let header = meta
        .headers
        .first()
        .ok_or_else(|| IoError::Decode { path: path.to_path_buf(), cause: "the OpenEXR file has no layer".into() })?;
    if header.deep {
        return Err(IoError::Decode { path: path.to_path_buf(), cause: "deep OpenEXR data is not supported".into() });
    }
    let size = header.layer_size;
    let channel_count = header.channels.list.len().clamp(1, 4) as u64;
    check_limits(path, size.0 as u64, size.1 as u64, channel_count, limits)?;
    buffered.rewind().map_err(|source| IoError::Io { path: path.to_path_buf(), source })?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(buffered)
        .map_err(exr_err)?;
    let layer = image.layer_data;
    let (w, h) = (layer.size.0, layer.size.1);
    check_limits(path, w as u64, h as u64, channel_count, limits)?;
    let list = &layer.channel_data.list;
    let find = |name: &str| list.iter().position(|c| c.name.eq_case_insensitive(name));
    let order: Vec<usize> = match (find("R"), find("G"), find("B"), find("Y"), find("A")) {
        (Some(r), Some(g), Some(b), _, a) => [Some(r), Some(g), Some(b), a].into_iter().flatten().collect(),
        (Some(r), Some(g), None, _, _) => vec![r, g],
        (_, _, _, Some(y), a) => [Some(y), a].into_iter().flatten().collect(),
        _ => (0..list.len().min(4)).collect(),
    };
    if order.is_empty() {
        return Err(IoError::Decode { path: path.to_path_buf(), cause: "the OpenEXR layer has no channels".into() });
    }
    let c = order.len();
    let mut data = vec![0.0f32; w * h * c];
    for (k, &ch) in order.iter().enumerate() {
        let samples = &list[ch].sample_data;
        if samples.len() != w * h {
            return Err(IoError::Decode { path: path.to_path_buf(), cause: "an OpenEXR channel is incomplete".into() });
        }
        for (t, v) in samples.values_as_f32().enumerate() {
            data[t * c + k] = v;
        }
    }
    let (w, h) = (u32::try_from(w).unwrap_or(u32::MAX), u32::try_from(h).unwrap_or(u32::MAX));
    Ok(Raster::from_data(w, h, c as u8, data)?.flipped())
}

/// Which values of an image become heights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum HeightChannel {
    /// Rec. 709 luminance `0.2126 R + 0.7152 G + 0.0722 B` of the linear values (the gray value
    /// itself for a gray image). Alpha is ignored.
    #[default]
    Luminance,
    /// The red channel (the gray value of a gray image).
    Red,
    /// The green channel (the gray value of a gray image).
    Green,
    /// The blue channel (the gray value of a gray image).
    Blue,
    /// The alpha channel; an image without one is refused.
    Alpha,
}

impl std::fmt::Display for HeightChannel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            HeightChannel::Luminance => "luminance",
            HeightChannel::Red => "red",
            HeightChannel::Green => "green",
            HeightChannel::Blue => "blue",
            HeightChannel::Alpha => "alpha",
        })
    }
}

/// What [`read_height`] does with float values outside `[0, 1]` (only OpenEXR files have them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum HeightRange {
    /// Refuse the file, naming the first offending pixel.
    #[default]
    Reject,
    /// Clamp every value into `[0, 1]`.
    Clamp,
    /// Map the smallest value to 0 and the largest to 1 (a constant field becomes 0); applied to
    /// every file, integer formats included, when chosen.
    Normalize,
}

/// Options of [`read_height`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HeightReadOptions {
    /// Which values become heights.
    pub channel: HeightChannel,
    /// The file is a depth map (white = deep): heights are `1 - value`, after range handling.
    pub depth: bool,
    /// What to do with values outside `[0, 1]`.
    pub range: HeightRange,
    /// Size limits for decoding.
    pub limits: Limits,
}

/// Reads a height field (relief's convention: row 0 at the bottom, white = high) from a PNG, JPEG
/// or OpenEXR file.
///
/// # Errors
/// Those of [`read_raster`], and [`IoError::MissingChannel`], [`IoError::NotFinite`] for a NaN or
/// infinite value, [`IoError::OutOfRange`] for a value outside `[0, 1]` under
/// [`HeightRange::Reject`]. Pixel positions in messages are counted from the file's top-left
/// corner, as image viewers show them.
pub fn read_height(path: &Path, opts: &HeightReadOptions) -> Result<HeightField, IoError> {
    let raster = read_raster(path, &opts.limits)?;
    height_from_raster(path, &raster, opts)
}

/// Turns a raster already read from `path` into heights, as [`read_height`] does.
///
/// # Errors
/// As [`read_height`], minus the reading.
pub fn height_from_raster(path: &Path, raster: &Raster, opts: &HeightReadOptions) -> Result<HeightField, IoError> {
    raster.check()?;
    let c = usize::from(raster.channels);
    let gray = c <= 2;
    let pick: Box<dyn Fn(&[f32]) -> f32> = match (opts.channel, gray) {
        (HeightChannel::Alpha, _) if c == 2 || c == 4 => Box::new(move |t: &[f32]| t[c - 1]),
        (HeightChannel::Alpha, _) => {
            return Err(IoError::MissingChannel { path: path.to_path_buf(), channel: opts.channel });
        }
        (_, true) => Box::new(|t: &[f32]| t[0]),
        (HeightChannel::Luminance, false) => {
            Box::new(|t: &[f32]| 0.2126 * t[0] + 0.7152 * t[1] + 0.0722 * t[2])
        }
        (HeightChannel::Red, false) => Box::new(|t: &[f32]| t[0]),
        (HeightChannel::Green, false) => Box::new(|t: &[f32]| t[1]),
        (HeightChannel::Blue, false) if c >= 3 => Box::new(|t: &[f32]| t[2]),
        (HeightChannel::Blue, false) => {
            return Err(IoError::MissingChannel { path: path.to_path_buf(), channel: opts.channel });
        }
    };
    let w = raster.width as usize;
    let top_row = |k: usize| (k % w) as u32;
    let file_y = |k: usize| raster.height - 1 - (k / w) as u32;
    let mut data: Vec<f32> = raster.data.chunks_exact(c).map(|t| pick(t)).collect();
    for (k, &value) in data.iter().enumerate() {
        if !value.is_finite() {
            return Err(IoError::NotFinite { path: path.to_path_buf(), x: top_row(k), y: file_y(k), value });
        }
    }
    match opts.range {
        HeightRange::Reject => {
            // Luminance of values in [0, 1] can round a hair past 1.
            for (k, value) in data.iter_mut().enumerate() {
                if (-1e-6..=1.0 + 1e-6).contains(value) {
                    *value = value.clamp(0.0, 1.0);
                } else {
                    return Err(IoError::OutOfRange {
                        path: path.to_path_buf(),
                        x: top_row(k),
                        y: file_y(k),
                        value: *value,
                    });
                }
            }
        }
        HeightRange::Clamp => data.iter_mut().for_each(|v| *v = v.clamp(0.0, 1.0)),
        HeightRange::Normalize => {}
    }
    let field = match opts.range {
        HeightRange::Normalize => HeightField::new_normalized(raster.width, raster.height, data)?,
        _ => HeightField::new(raster.width, raster.height, data)?,
    };
    Ok(if opts.depth { field.to_inverted() } else { field })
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
pub fn write_raster(path: &Path, raster: &Raster, encoding: Encoding) -> Result<(), IoError> {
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
        Format::Png => write_png(path, raster, &top_first, encoding),
        _ => write_exr(path, raster, &top_first),
    }
}

fn write_png(path: &Path, raster: &Raster, values: &[f32], encoding: Encoding) -> Result<(), IoError> {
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
    write_atomic(path, |file| {
        let mut out = BufWriter::new(file);
        image::codecs::png::PngEncoder::new(&mut out)
            .write_image(&bytes, raster.width, raster.height, color)
            .map_err(std::io::Error::other)?;
        out.flush()
    })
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
    let layer = Layer::new(
        (raster.width as usize, raster.height as usize),
        LayerAttributes::default(),
        exr::prelude::Encoding::FAST_LOSSLESS,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ensure_not_input;
    use std::path::PathBuf;

    /// A fresh folder under the system temp dir, removed when dropped.
    struct TempDir(PathBuf);
    impl TempDir {
        fn new(tag: &str) -> Self {
            static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
            let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let p = std::env::temp_dir().join(format!("relief-io-{tag}-{}-{n}", std::process::id()));
            let _ = std::fs::remove_dir_all(&p);
            std::fs::create_dir_all(&p).unwrap();
            Self(p)
        }
        fn join(&self, name: &str) -> PathBuf {
            self.0.join(name)
        }
        fn entries(&self) -> Vec<String> {
            let mut v: Vec<String> = std::fs::read_dir(&self.0)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        }
    }
    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// A raster whose values are distinct and exactly representable in 8 bits.
    fn ramp(width: u32, height: u32, channels: u8) -> Raster {
        let n = (width * height * u32::from(channels)) as usize;
        let data = (0..n).map(|k| ((k * 37 + 11) % 256) as f32 / 255.0).collect();
        Raster::from_data(width, height, channels, data).unwrap()
    }

    #[test]
    fn round_trips_every_encoding_and_channel_count() {
        let dir = TempDir::new("round");
        for channels in 1..=4u8 {
            let r = ramp(5, 3, channels);
            for (name, enc) in [("a.png", Encoding::U8), ("b.png", Encoding::U16), ("c.exr", Encoding::F32)] {
                let p = dir.join(&format!("{channels}{name}"));
                write_raster(&p, &r, enc).unwrap();
                let back = read_raster(&p, &Limits::default()).unwrap();
                assert_eq!((back.width, back.height, back.channels), (5, 3, channels), "{name}");
                // Values are multiples of 1/255: exact in U8, and within f32 rounding in U16.
                for (a, b) in r.data.iter().zip(&back.data) {
                    assert!((a - b).abs() < 1e-6, "{name} {channels}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn u16_and_f32_keep_fine_values() {
        let dir = TempDir::new("fine");
        let r = Raster::from_data(4, 1, 1, vec![0.0, 1.0 / 65535.0, 0.123_456_7, 1.0]).unwrap();
        let p16 = dir.join("x.png");
        write_raster(&p16, &r, Encoding::U16).unwrap();
        let b = read_raster(&p16, &Limits::default()).unwrap();
        assert_eq!(b.data[1], 1.0 / 65535.0);
        assert!((b.data[2] - 0.123_456_7).abs() <= 0.5 / 65535.0);
        let pexr = dir.join("x.exr");
        let wild = Raster::from_data(2, 1, 2, vec![-3.5, 1e-9, 7.25, 1e20]).unwrap();
        write_raster(&pexr, &wild, Encoding::F32).unwrap();
        assert_eq!(read_raster(&pexr, &Limits::default()).unwrap(), wild);
        // U8 rounds to nearest and clamps.
        let p8 = dir.join("y.png");
        let r8 = Raster::from_data(4, 1, 1, vec![0.5, 0.501_96, -1.0, 2.0]).unwrap();
        write_raster(&p8, &r8, Encoding::U8).unwrap();
        let b8 = read_raster(&p8, &Limits::default()).unwrap();
        assert_eq!(b8.data, vec![128.0 / 255.0, 128.0 / 255.0, 0.0, 1.0]);
    }

    #[test]
    fn rows_are_flipped_so_the_file_top_is_v_one() {
        let dir = TempDir::new("flip");
        // Row 0 (v = 0) low, the rest high.
        let field = HeightField::from_fn(3, 4, |_, j| if j == 0 { 0.0 } else { 1.0 }).unwrap();
        let p = dir.join("h.png");
        write_raster(&p, &Raster::from_height(&field), Encoding::U8).unwrap();
        // Decode with image directly: the file's LAST row is the low one.
        let img = image::open(&p).unwrap().to_luma8();
        assert_eq!(img.get_pixel(0, 3).0, [0]);
        assert_eq!(img.get_pixel(0, 0).0, [255]);
        let back = read_height(&p, &HeightReadOptions::default()).unwrap();
        assert_eq!(back, field);
        // The same for EXR.
        let pe = dir.join("h.exr");
        write_raster(&pe, &Raster::from_height(&field), Encoding::F32).unwrap();
        assert_eq!(read_height(&pe, &HeightReadOptions::default()).unwrap(), field);
    }

    #[test]
    fn heights_channels_depth_and_ranges() {
        let dir = TempDir::new("height");
        let r = Raster::from_data(2, 1, 4, vec![1.0, 0.0, 0.0, 0.25, 0.0, 1.0, 0.5, 0.75]).unwrap();
        let p = dir.join("c.png");
        write_raster(&p, &r, Encoding::U16).unwrap();
        let opts = |channel| HeightReadOptions { channel, ..Default::default() };
        let lum = read_height(&p, &opts(HeightChannel::Luminance)).unwrap();
        assert!((lum.as_slice()[0] - 0.2126).abs() < 1e-4);
        assert!((lum.as_slice()[1] - (0.7152 + 0.0361)).abs() < 1e-4);
        assert_eq!(read_height(&p, &opts(HeightChannel::Green)).unwrap().as_slice(), &[0.0, 1.0]);
        let a = read_height(&p, &opts(HeightChannel::Alpha)).unwrap();
        assert!((a.as_slice()[1] - 0.75).abs() < 1e-4);
        let depth = read_height(&p, &HeightReadOptions { channel: HeightChannel::Red, depth: true, ..Default::default() })
            .unwrap();
        assert_eq!(depth.as_slice(), &[0.0, 1.0]);
        // Gray without alpha: the alpha channel is missing.
        let g = dir.join("g.png");
        write_raster(&g, &ramp(2, 2, 1), Encoding::U8).unwrap();
        assert!(matches!(read_height(&g, &opts(HeightChannel::Alpha)), Err(IoError::MissingChannel { .. })));
        assert_eq!(read_height(&g, &opts(HeightChannel::Blue)).unwrap().as_slice(), &ramp(2, 2, 1).data[..]);

        // EXR out of range: refused by default, clamped or normalised on request.
        let e = dir.join("e.exr");
        write_raster(&e, &Raster::from_data(3, 1, 1, vec![-1.0, 0.5, 3.0]).unwrap(), Encoding::F32).unwrap();
        let err = read_height(&e, &HeightReadOptions::default()).unwrap_err();
        assert!(matches!(err, IoError::OutOfRange { x: 0, y: 0, .. }), "{err}");
        assert!(err.to_string().contains("e.exr"));
        let range = |range| HeightReadOptions { range, ..Default::default() };
        assert_eq!(read_height(&e, &range(HeightRange::Clamp)).unwrap().as_slice(), &[0.0, 0.5, 1.0]);
        assert_eq!(read_height(&e, &range(HeightRange::Normalize)).unwrap().as_slice(), &[0.0, 0.375, 1.0]);
    }

    #[test]
    fn nan_and_infinity_in_exr_are_refused() {
        let dir = TempDir::new("nan");
        // write_raster refuses non-finite values itself, so build the file with exr directly.
        use exr::prelude::{AnyChannel, AnyChannels, FlatSamples, Image, Layer, LayerAttributes, SmallVec, WritableImage};
        for bad in [f32::NAN, f32::INFINITY] {
            let p = dir.join("n.exr");
            let ch = AnyChannel::new("Y", FlatSamples::F32(vec![0.5, bad, 0.5, 0.5]));
            let mut list = SmallVec::new();
            list.push(ch);
            Image::from_layer(Layer::new((2, 2), LayerAttributes::default(), exr::prelude::Encoding::UNCOMPRESSED, AnyChannels::sort(list)))
                .write()
                .to_file(&p)
                .unwrap();
            let err = read_height(&p, &HeightReadOptions { range: HeightRange::Clamp, ..Default::default() }).unwrap_err();
            // Pixel (1, 0) from the top-left is the second value stored.
            assert!(matches!(err, IoError::NotFinite { x: 1, y: 0, .. }), "{err}");
        }
        let r = Raster::from_data(1, 1, 1, vec![f32::NAN]).unwrap();
        assert!(matches!(write_raster(&dir.join("w.exr"), &r, Encoding::F32), Err(IoError::NotFinite { .. })));
        assert!(dir.entries().iter().all(|e| !e.starts_with(".w.exr")) && !dir.join("w.exr").exists());
    }

    #[test]
    fn limits_refuse_a_huge_header_without_allocating() {
        let dir = TempDir::new("limits");
        // A PNG header that claims 100000 x 100000 RGBA pixels, followed by nothing.
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        let mut ihdr = b"IHDR".to_vec();
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&100_000u32.to_be_bytes());
        ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
        png.extend_from_slice(&13u32.to_be_bytes());
        png.extend_from_slice(&ihdr);
        png.extend_from_slice(&crc32(&ihdr).to_be_bytes());
        let p = dir.join("huge.png");
        std::fs::write(&p, &png).unwrap();
        let err = read_raster(&p, &Limits::default()).unwrap_err();
        assert!(matches!(err, IoError::TooLarge { .. }), "{err}");
        assert!(err.to_string().contains("huge.png") && err.to_string().contains("larger than allowed"));

        // Small limits refuse real files too, PNG and EXR alike, from the header.
        let tight = Limits { max_width: 4, max_height: 4, max_bytes: 1 << 20 };
        for name in ["s.png", "s.exr"] {
            let q = dir.join(name);
            let enc = if name.ends_with("png") { Encoding::U8 } else { Encoding::F32 };
            write_raster(&q, &ramp(5, 2, 3), enc).unwrap();
            assert!(matches!(read_raster(&q, &tight), Err(IoError::TooLarge { .. })), "{name}");
            let bytes = Limits { max_bytes: 10, ..Limits::default() };
            assert!(matches!(read_raster(&q, &bytes), Err(IoError::TooLarge { .. })), "{name}");
            assert!(read_raster(&q, &Limits::default()).is_ok());
        }
    }

    /// PNG's CRC-32, so the test's hand-made header is well formed.
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }

    #[test]
    fn truncated_and_foreign_files_give_errors() {
        let dir = TempDir::new("trunc");
        for (name, enc) in [("t.png", Encoding::U16), ("t.exr", Encoding::F32)] {
            let p = dir.join(name);
            write_raster(&p, &ramp(64, 64, 3), enc).unwrap();
            let full = std::fs::read(&p).unwrap();
            for cut in [full.len() / 2, 40, 9] {
                let q = dir.join(&format!("cut{cut}{name}"));
                std::fs::write(&q, &full[..cut]).unwrap();
                let err = read_raster(&q, &Limits::default()).unwrap_err();
                assert!(
                    matches!(err, IoError::Decode { .. } | IoError::Io { .. }),
                    "{name} cut at {cut}: {err}"
                );
                assert!(!err.to_string().contains('\n'));
            }
        }
        let j = dir.join("t.jpg");
        std::fs::write(&j, [0xff, 0xd8, 0xff, 0xe0, 0, 16]).unwrap();
        assert!(read_raster(&j, &Limits::default()).is_err());
        let t = dir.join("t.txt");
        std::fs::write(&t, b"hello there").unwrap();
        assert!(matches!(read_raster(&t, &Limits::default()), Err(IoError::UnsupportedFormat { .. })));
        let e = dir.join("empty.png");
        std::fs::write(&e, b"").unwrap();
        assert!(matches!(read_raster(&e, &Limits::default()), Err(IoError::Decode { .. })));
        assert!(matches!(read_raster(&dir.join("missing.png"), &Limits::default()), Err(IoError::Io { .. })));
    }

    #[test]
    fn jpeg_reads_as_linear_values() {
        let dir = TempDir::new("jpeg");
        let p = dir.join("g.jpg");
        let img = image::GrayImage::from_fn(16, 16, |_, y| image::Luma([if y < 8 { 200 } else { 50 }]));
        img.save(&p).unwrap();
        let r = read_raster(&p, &Limits::default()).unwrap();
        assert_eq!(r.channels, 1);
        // The file's top rows (200) are the raster's last rows; no sRGB decoding (200/255 = 0.784).
        let top = r.texel(0, 15).unwrap()[0];
        let bottom = r.texel(0, 0).unwrap()[0];
        assert!((top - 200.0 / 255.0).abs() < 0.03 && (bottom - 50.0 / 255.0).abs() < 0.03, "{top} {bottom}");
    }

    #[test]
    fn mismatched_formats_are_refused_before_writing() {
        let dir = TempDir::new("mismatch");
        let r = ramp(2, 2, 3);
        assert!(matches!(write_raster(&dir.join("a.png"), &r, Encoding::F32), Err(IoError::EncodingMismatch { .. })));
        assert!(matches!(write_raster(&dir.join("a.exr"), &r, Encoding::U8), Err(IoError::EncodingMismatch { .. })));
        assert!(matches!(write_raster(&dir.join("a.tif"), &r, Encoding::U8), Err(IoError::UnknownExtension { .. })));
        assert!(matches!(write_raster(&dir.join("noext"), &r, Encoding::U8), Err(IoError::UnknownExtension { .. })));
        let bad = Raster { width: 2, height: 2, channels: 3, data: vec![0.0; 5] };
        assert!(matches!(write_raster(&dir.join("b.png"), &bad, Encoding::U8), Err(IoError::BadRaster(_))));
        assert!(Raster::new(0, 1, 1).is_err() && Raster::new(1, 1, 5).is_err());
        assert!(dir.entries().is_empty(), "{:?}", dir.entries());
    }

    #[test]
    fn failed_writes_leave_no_file_and_no_temp() {
        let dir = TempDir::new("atomic");
        let p = dir.join("out.png");
        let err = write_atomic(&p, |f| {
            f.write_all(b"half")?;
            Err(std::io::Error::other("disk on fire"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("disk on fire") && err.to_string().contains("out.png"));
        assert!(dir.entries().is_empty(), "{:?}", dir.entries());
        // An existing file keeps its content when a rewrite fails.
        std::fs::write(&p, b"old").unwrap();
        assert!(write_atomic(&p, |_| Err(std::io::Error::other("no"))).is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(dir.entries(), vec!["out.png".to_string()]);
        // A panic inside the writer removes the temp file too.
        let q = dir.join("panic.png");
        let caught = std::panic::catch_unwind(|| {
            let _ = write_atomic(&q, |_| panic!("boom"));
        });
        assert!(caught.is_err());
        assert_eq!(dir.entries(), vec!["out.png".to_string()]);
        // A folder that does not exist is an error naming the file.
        let missing = dir.join("no/such/dir/x.png");
        assert!(matches!(write_raster(&missing, &ramp(1, 1, 1), Encoding::U8), Err(IoError::Io { .. })));
        // A success replaces the content whole.
        write_atomic(&p, |f| f.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        assert_eq!(dir.entries(), vec!["out.png".to_string()]);
    }

    #[test]
    fn output_equal_to_input_is_refused() {
        let dir = TempDir::new("same");
        let a = dir.join("a.png");
        std::fs::write(&a, b"x").unwrap();
        let dotted = dir.0.join(".").join("a.png");
        assert!(matches!(ensure_not_input(&dotted, &[&a]), Err(IoError::OutputIsInput { .. })));
        assert!(ensure_not_input(&dir.join("b.png"), &[&a]).is_ok());
        assert!(ensure_not_input(&dir.join("b.png"), &[&dir.join("missing.png")]).is_ok());
        #[cfg(unix)]
        {
            let link = dir.join("link.png");
            std::os::unix::fs::symlink(&a, &link).unwrap();
            assert!(ensure_not_input(&link, &[&a]).is_err());
            let hard = dir.join("hard.png");
            std::fs::hard_link(&a, &hard).unwrap();
            assert!(ensure_not_input(&hard, &[&a]).is_err());
        }
    }
}
