//! Files in and out for relief: height and normal images (PNG, JPEG, EXR), glTF meshes, atomic writes.
//!
//! relief-io depends on relief-tangent: [`relief_tangent::Mesh`] is the workspace's one mesh type,
//! which glTF primitives are read into, and [`gltf::GltfFile::add_tangents`] is the tangent
//! stage's glTF in and out (it runs relief-tangent on each primitive and writes `TANGENT` back).
//!
//! # Conventions at the file boundary
//!
//! * **Rows.** relief's rasters and height fields keep row 0 at `v = 0`, the *bottom* of the
//!   picture (see `relief-field`). Image files store their top row first, so every read and write
//!   here flips the rows: the file's top row is `v = 1`.
//! * **Linear data.** Heights and normals are data, never colour: 8- and 16-bit values become
//!   `byte / 255` and `word / 65535`, and are written back as `round(v * 255)` and
//!   `round(v * 65535)`, with no sRGB decoding or encoding and no gamma chunk.
//! * **Limits.** Every decoder runs under [`Limits`]: a file whose header claims more pixels than
//!   allowed is refused with [`IoError::TooLarge`] before pixel memory is allocated.
//! * **Atomic writes.** [`write_atomic`] (and so [`write_raster`]) writes a temporary file in the
//!   target folder, syncs it and renames it into place: an output is complete or absent.
//!   [`ensure_not_input`] refuses an output that would overwrite one of its inputs.
//!
//! # Example
//!
//! ```
//! use relief_io::{read_raster, write_raster, Encoding, Limits, Raster};
//!
//! let path = std::env::temp_dir().join(format!("relief-io-crate-doc-{}.png", std::process::id()));
//! // Row 0 (the bottom of the picture) is dark, row 1 (the top) bright.
//! let raster = Raster::from_data(1, 2, 1, vec![0.0, 1.0]).unwrap();
//! write_raster(&path, &raster, Encoding::U16).unwrap();
//! let back = read_raster(&path, &Limits::default()).unwrap();
//! assert_eq!(back, raster);
//! std::fs::remove_file(&path).unwrap();
//! ```
#![deny(missing_docs)]

use std::path::{Path, PathBuf};

mod atomic;
pub mod gltf;
mod raster;

pub use atomic::{ensure_not_input, write_atomic};
pub use raster::{
    Encoding, HeightChannel, HeightRange, HeightReadOptions, PngCompression, PngSamples, Raster, WriteOptions,
    height_from_raster, read_height, read_raster, write_png_samples, write_png_samples_top_first, write_raster, write_raster_with,
};

/// Largest image relief will decode. A file over any limit is refused from its header, before its
/// pixels are allocated.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Limits {
    /// Largest width, in pixels.
    pub max_width: u32,
    /// Largest height, in pixels.
    pub max_height: u32,
    /// Largest decoded size in bytes, counted as `width * height * channels * 4` (the `f32`
    /// raster relief keeps) and also handed to the decoder as its allocation limit.
    pub max_bytes: u64,
}

impl Default for Limits {
    /// 16384 x 16384 pixels and 4 GiB.
    fn default() -> Self {
        Self { max_width: 16384, max_height: 16384, max_bytes: 4 << 30 }
    }
}

/// Why a file could not be read or written. Every message is one line and names the file where
/// there is one; an underlying error (the operating system's, for [`IoError::Io`]) is the
/// [`source`](std::error::Error::source), not repeated in the message, so a program that prints
/// the chain prints each cause once.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system refused (missing file, no permission, full disk...).
    #[error("{}: cannot {op}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Whether it was being read or written.
        op: FileOp,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is neither PNG, JPEG nor OpenEXR.
    #[error("{}: not a PNG, JPEG or OpenEXR file", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// The file is malformed or truncated.
    #[error("{}: cannot decode: {cause}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        cause: String,
    },
    /// The image is larger than the [`Limits`] allow.
    #[error(
        "{}: image{} is larger than allowed ({}x{} pixels, {} bytes)",
        path.display(),
        if *width == 0 { String::new() } else { format!(" of {width}x{height}") },
        limits.max_width, limits.max_height, limits.max_bytes
    )]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Width claimed by the header (0 where the decoder did not say).
        width: u64,
        /// Height claimed by the header (0 where the decoder did not say).
        height: u64,
        /// The limits in force.
        limits: Limits,
    },
    /// A value is NaN or infinite.
    #[error("{}: value at pixel ({x}, {y}) from the top-left is not finite ({value})", path.display())]
    NotFinite {
        /// The file.
        path: PathBuf,
        /// Column from the left.
        x: u32,
        /// Row from the top.
        y: u32,
        /// The value.
        value: f32,
    },
    /// A height lies outside `[0, 1]` and the read was asked to refuse such values.
    #[error(
        "{}: height at pixel ({x}, {y}) from the top-left is {value}, outside [0, 1] (clamp or normalise it)",
        path.display()
    )]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// Column from the left.
        x: u32,
        /// Row from the top.
        y: u32,
        /// The value.
        value: f32,
    },
    /// The image has no such channel.
    #[error("{}: the image has no {channel} channel", path.display())]
    MissingChannel {
        /// The file.
        path: PathBuf,
        /// The channel asked for.
        channel: HeightChannel,
    },
    /// The output's extension names no format relief writes.
    #[error("{}: unknown output format (use .png or .exr)", path.display())]
    UnknownExtension {
        /// The file.
        path: PathBuf,
    },
    /// The encoding does not fit the output's format.
    #[error("{}: {encoding} data cannot be written to this format (.png takes 8 or 16 bits, .exr 32-bit float)", path.display())]
    EncodingMismatch {
        /// The file.
        path: PathBuf,
        /// The encoding asked for.
        encoding: Encoding,
    },
    /// The output is one of the inputs.
    #[error("{}: the output is also an input; refusing to overwrite it", path.display())]
    OutputIsInput {
        /// The output.
        path: PathBuf,
    },
    /// A raster's fields disagree (size, channels, data length).
    #[error("bad raster: {0}")]
    BadRaster(String),
    /// The values do not make a height field.
    #[error(transparent)]
    Field(#[from] relief_field::FieldError),
}

impl IoError {
    /// [`IoError::Io`] for a file being read.
    pub(crate) fn read(path: &Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), op: FileOp::Read, source }
    }

    /// [`IoError::Io`] for a file being written.
    pub(crate) fn write(path: &Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), op: FileOp::Write, source }
    }
}

/// What was being done to a file when the operating system refused ([`IoError::Io`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FileOp {
    /// Opening or reading it.
    Read,
    /// Creating, writing, syncing or renaming it (or its temporary file).
    Write,
}

impl std::fmt::Display for FileOp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FileOp::Read => "read",
            FileOp::Write => "write",
        })
    }
}

/// Test helpers for error chains.
#[cfg(test)]
pub(crate) mod chain {
    use std::error::Error;

    /// The message of `e` and of every source under it, joined by ": ", as a program that prints
    /// the chain shows it; and checks on the way down that no message repeats its source's.
    pub(crate) fn chain(e: &dyn Error) -> String {
        let mut out = e.to_string();
        let mut cur = e;
        while let Some(s) = cur.source() {
            let (outer, inner) = (cur.to_string(), s.to_string());
            assert!(!outer.contains(&inner), "the message {outer:?} repeats its source's {inner:?}");
            out.push_str(": ");
            out.push_str(&inner);
            cur = s;
        }
        out
    }
}
