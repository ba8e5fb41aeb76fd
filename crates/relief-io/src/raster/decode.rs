//! Decoding PNG, JPEG and OpenEXR files into rasters, under the size limits.

use std::fs::File;
use std::io::{BufReader, Read, Seek};
use std::path::Path;

use image::{DynamicImage, ImageDecoder};

use super::{Format, Raster};
use crate::{IoError, Limits};

fn sniff(path: &Path, file: &mut File) -> Result<Format, IoError> {
    let mut magic = [0u8; 8];
    let mut got = 0;
    while got < magic.len() {
        match file.read(&mut magic[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(source) => return Err(IoError::read(path, source)),
        }
    }
    file.rewind().map_err(|source| IoError::read(path, source))?;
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
/// and refused by [`read_height`](super::read_height). The format is told by the file's first bytes.
///
/// The image's size is checked against `limits` from its header, before any pixel memory is
/// allocated.
///
/// # Errors
/// [`IoError::Io`] when the file cannot be opened or read, [`IoError::UnsupportedFormat`],
/// [`IoError::TooLarge`], [`IoError::Decode`] for a malformed or truncated file.
pub fn read_raster(path: &Path, limits: &Limits) -> Result<Raster, IoError> {
    let mut file = File::open(path).map_err(|source| IoError::read(path, source))?;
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
            IoError::read(path, source)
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
            IoError::read(path, source)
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
    buffered.rewind().map_err(|source| IoError::read(path, source))?;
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
