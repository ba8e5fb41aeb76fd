//! Rendered images: shaded RGBA8 pictures and the per-pixel probe of the CPU-twin tests.

#[cfg(feature = "io")]
use std::path::Path;

use glam::{Vec2, Vec3};

use crate::RenderError;

/// A rendered picture: sRGB-encoded RGBA8, first row at the **top** (as on screen and in files).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbaImage {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
}

impl RgbaImage {
    /// Wraps `width * height * 4` bytes, top row first.
    ///
    /// # Errors
    /// [`RenderError::Invalid`] on a zero size or a wrong length.
    pub fn new(width: u32, height: u32, pixels: Vec<u8>) -> Result<Self, RenderError> {
        if width == 0 || height == 0 || pixels.len() as u64 != u64::from(width) * u64::from(height) * 4 {
            return Err(RenderError::invalid("image", format!("{width}x{height} with {} bytes", pixels.len())));
        }
        Ok(Self { width, height, pixels })
    }
    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }
    /// The bytes, RGBA, top row first.
    #[must_use]
    pub fn as_bytes(&self) -> &[u8] {
        &self.pixels
    }
    /// Gives the bytes back.
    #[must_use]
    pub fn into_bytes(self) -> Vec<u8> {
        self.pixels
    }
    /// Pixel `(x, y)`, `y = 0` at the top.
    ///
    /// # Panics
    /// Outside the image.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}x{}", self.width, self.height);
        let k = (y as usize * self.width as usize + x as usize) * 4;
        [self.pixels[k], self.pixels[k + 1], self.pixels[k + 2], self.pixels[k + 3]]
    }

    #[cfg(feature = "io")]
    /// Writes an 8-bit RGBA PNG through relief-io (atomically: no partial file on failure).
    ///
    /// # Errors
    /// [`RenderError::Write`].
    pub fn write_png(&self, path: &Path) -> Result<(), RenderError> {
        // relief-io's rasters keep row 0 at the bottom and flip on write; hand it rows bottom first.
        let w = self.width as usize * 4;
        let mut data = Vec::with_capacity(self.pixels.len());
        for row in self.pixels.chunks_exact(w).rev() {
            data.extend(row.iter().map(|&b| f32::from(b) / 255.0));
        }
        // The operating system's error is the cause as it is; relief-io's other refusals (which an
        // image of consistent size does not meet) travel wrapped in one.
        let write_error = |e: relief_io::IoError| RenderError::Write {
            path: path.to_path_buf(),
            source: match e {
                relief_io::IoError::Io { source, .. } => source,
                other => std::io::Error::other(other),
            },
        };
        let raster = relief_io::Raster::from_data(self.width, self.height, 4, data).map_err(write_error)?;
        relief_io::write_raster(path, &raster, relief_io::Encoding::U8).map_err(write_error)
    }
}

/// What the shader saw and answered at one pixel (see [`ProbeImage`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeTexel {
    /// Whether any geometry covered the pixel.
    pub covered: bool,
    /// The UV where the view ray met the relief (the technique's answer).
    pub hit_uv: Vec2,
    /// The interpolated mesh UV at the pixel (where the ray entered the polygon).
    pub entry_uv: Vec2,
    /// The tangent-space view vector (surface to eye, unit length).
    pub view: Vec3,
    /// The visibility of the scene's first light (1 lit, 0 shadowed) from self-shadowing and
    /// horizon mapping.
    pub visibility: f32,
}

/// The per-pixel probe of a scene ([`crate::Renderer::render_probe`]), first row at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` texels, top row first.
    pub texels: Vec<ProbeTexel>,
}

/// The tangent frame at one pixel (see [`FrameImage`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTexel {
    /// Whether any geometry covered the pixel.
    pub covered: bool,
    /// The synced normal in world space: the normal map's level 0 at the pixel's UV through
    /// mikktspace.h's recipe (the vertex normal, normalised, without a normal map).
    pub normal: Vec3,
    /// The tangent sign the pixel used (the model's handedness applied), ±1.
    pub sign: f32,
    /// The interpolated vertex normal the fragment stage saw, world space, not normalised.
    pub vertex_normal: Vec3,
}

/// The per-pixel tangent frame of a scene ([`crate::Renderer::render_frame`]), first row at the
/// top: what the twin test of `relief.wgsl`'s `pixel_frame` reads.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` texels, top row first.
    pub texels: Vec<FrameTexel>,
}
