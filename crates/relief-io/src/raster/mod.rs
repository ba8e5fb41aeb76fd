//! Linear rasters in and out of PNG, JPEG and OpenEXR files, and height fields read from them:
//! the raster type here, decoding in `decode`, heights in `height`, encoding in `encode`.

use relief_field::HeightField;

use crate::IoError;

mod decode;
mod encode;
mod height;

pub use decode::read_raster;
pub use encode::{
    PngCompression, PngSamples, WriteOptions, write_png_samples, write_png_samples_top_first, write_raster, write_raster_with,
};
pub use height::{HeightChannel, HeightRange, HeightReadOptions, height_from_raster, read_height};

#[cfg(test)]
mod tests;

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
