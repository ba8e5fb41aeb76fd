//! FLIP comparison and the height-coloured albedo.

use relief_field::HeightField;
use relief_render::{ColorMap, RenderError, Renderer, RendererOptions, RgbaImage};

/// The default renderer for the test `test`, or `None` (after [`skip`](crate::skip)) when the
/// machine has no graphics adapter: such a test is then skipped, not failed, except under
/// [`REQUIRE_GPU`](crate::REQUIRE_GPU), where that is a failure. Says which adapter renders.
///
/// # Panics
/// When the renderer cannot be made for any other reason.
#[must_use]
pub fn renderer(test: &str) -> Option<Renderer> {
    match Renderer::new(&RendererOptions::default()) {
        Ok(r) => {
            eprintln!("{test}: rendering on {}", r.adapter_info().summary());
            Some(r)
        }
        Err(e @ RenderError::NoAdapter { .. }) => {
            crate::skip(&format!("SKIPPED {test}: no graphics adapter ({e})"));
            None
        }
        Err(e) => panic!("{test}: renderer creation failed: {e}"),
    }
}

/// Two pictures of different sizes cannot be compared pixel by pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("image sizes differ: {reference:?} and {test:?}")]
pub struct SizeMismatch {
    /// The reference's (width, height).
    pub reference: (u32, u32),
    /// The tested picture's (width, height).
    pub test: (u32, u32),
}

/// The FLIP error (NVIDIA's perceptual difference, through `nv-flip`, at its default 67 pixels
/// per degree) of a picture against a reference: per pixel in `[0, 1]`, 0 where they look the
/// same, with its mean and percentiles. Alpha is ignored.
pub struct Flip {
    error: nv_flip::FlipImageFloat,
    pool: nv_flip::FlipPool,
}

impl std::fmt::Debug for Flip {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Flip").field("size", &(self.error.width(), self.error.height())).field("mean", &self.mean()).finish()
    }
}

fn rgb(img: &RgbaImage) -> Vec<u8> {
    img.as_bytes().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

impl Flip {
    /// Compares `test` with `reference`.
    ///
    /// # Errors
    /// [`SizeMismatch`] when their sizes differ.
    pub fn compare(reference: &RgbaImage, test: &RgbaImage) -> Result<Self, SizeMismatch> {
        let (w, h) = (reference.width(), reference.height());
        if (test.width(), test.height()) != (w, h) {
            return Err(SizeMismatch { reference: (w, h), test: (test.width(), test.height()) });
        }
        let error = nv_flip::flip(
            nv_flip::FlipImageRgb8::with_data(w, h, &rgb(reference)),
            nv_flip::FlipImageRgb8::with_data(w, h, &rgb(test)),
            nv_flip::DEFAULT_PIXELS_PER_DEGREE,
        );
        let pool = nv_flip::FlipPool::from_image(&error);
        Ok(Self { error, pool })
    }

    /// The mean error over the picture.
    #[must_use]
    pub fn mean(&self) -> f32 {
        self.pool.mean()
    }

    /// The `p` quantile (`0..=1`) of the per-pixel errors.
    pub fn percentile(&mut self, p: f32) -> f32 {
        self.pool.get_percentile(p, false)
    }

    /// The largest per-pixel error.
    #[must_use]
    pub fn max(&self) -> f32 {
        self.pool.max_value()
    }

    /// The error map as an RGBA picture (the magma colour scale: black is no difference), top
    /// row first, for writing beside a failed comparison.
    #[must_use]
    pub fn error_rgba(&self) -> Vec<u8> {
        let lut = self.error.apply_color_lut(&nv_flip::magma_lut()).to_vec();
        lut.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect()
    }
}

/// The sRGB colour of height `h` in `[0, 1]`: low blue, high red ([`height_colors`]' ramp).
#[must_use]
pub fn height_color(h: f32) -> [u8; 4] {
    [(40.0 + 215.0 * h) as u8, (200.0 - 120.0 * h) as u8, (255.0 * (1.0 - h)) as u8, 255]
}

/// An sRGB albedo texture that colours the relief by height (low blue, high red), so a shaded
/// picture shows where each view ray landed.
#[must_use]
pub fn height_colors(field: &HeightField) -> ColorMap {
    let texels = field.as_slice().iter().map(|&h| height_color(h)).collect();
    ColorMap::new(field.width(), field.height(), texels).expect("a colour per texel")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn picture(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> RgbaImage {
        RgbaImage::new(w, h, (0..w * h).flat_map(|k| f(k % w, k / w)).collect()).unwrap()
    }

    #[test]
    fn flip_is_zero_for_the_same_picture_and_large_for_a_different_one() {
        let a = picture(32, 24, |x, y| [(x * 8) as u8, (y * 10) as u8, 90, 255]);
        let same = Flip::compare(&a, &a).unwrap();
        assert!(same.mean() == 0.0 && same.max() < 1e-30, "{same:?}");
        let b = picture(32, 24, |x, y| if x < 16 { a.pixel(x, y) } else { [255, 255, 255, 255] });
        let mut diff = Flip::compare(&a, &b).unwrap();
        assert!(diff.mean() > 0.1 && diff.max() > 0.5, "{diff:?}");
        let (p10, p95) = (diff.percentile(0.1), diff.percentile(0.95));
        assert!(p10 < 0.5 * p95 && p95 > 0.3, "p10 {p10} p95 {p95}");
        let map = diff.error_rgba();
        assert_eq!(map.len(), 32 * 24 * 4);
        assert_eq!(&map[..4], &diff.error_rgba()[..4]);
        let err = Flip::compare(&a, &picture(8, 8, |_, _| [0; 4])).unwrap_err();
        assert_eq!(err, SizeMismatch { reference: (32, 24), test: (8, 8) });
    }

    #[test]
    fn height_colours_run_from_blue_to_red() {
        let field = HeightField::from_fn(2, 1, |i, _| i as f32).unwrap();
        let c = height_colors(&field);
        assert_eq!(c.texels(), &[[40, 200, 255, 255], [255, 80, 0, 255]]);
    }
}
