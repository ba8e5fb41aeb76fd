//! Height fields from rasters: the channel, depth and range options.

use std::path::Path;

use relief_field::HeightField;

use super::{Raster, read_raster};
use crate::{IoError, Limits};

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
    if raster.channels == 1 && opts.channel != HeightChannel::Alpha {
        // A gray raster's samples are the heights as they are (every channel but alpha picks
        // its one value): they become the field without a second buffer (4 GiB at 32768²).
        raster.check()?;
        let (w, h) = (raster.width, raster.height);
        return heights_from_values(path, w, h, raster.data, opts);
    }
    height_from_raster(path, &raster, opts)
}

/// Picks a texel's height from its channel values.
type Pick = Box<dyn Fn(&[f32]) -> f32>;

/// Turns a raster already read from `path` into heights, as [`read_height`] does.
///
/// # Errors
/// As [`read_height`], minus the reading.
pub fn height_from_raster(path: &Path, raster: &Raster, opts: &HeightReadOptions) -> Result<HeightField, IoError> {
    raster.check()?;
    let c = usize::from(raster.channels);
    let gray = c <= 2;
    let pick: Pick = match (opts.channel, gray) {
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
    let data: Vec<f32> = raster.data.chunks_exact(c).map(&pick).collect();
    heights_from_values(path, raster.width, raster.height, data, opts)
}

/// The checks and range rule of [`height_from_raster`] on the picked heights, row-major from the
/// bottom row, into the field.
fn heights_from_values(path: &Path, width: u32, height: u32, mut data: Vec<f32>, opts: &HeightReadOptions) -> Result<HeightField, IoError> {
    let w = width as usize;
    let top_row = |k: usize| (k % w) as u32;
    let file_y = |k: usize| height - 1 - (k / w) as u32;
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
        HeightRange::Normalize => HeightField::new_normalized(width, height, data)?,
        _ => HeightField::new(width, height, data)?,
    };
    Ok(if opts.depth { field.to_inverted() } else { field })
}
