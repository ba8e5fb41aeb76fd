//! Height maps to normal maps: the lecture's slopes and cross product, the usual filters,
//! encodings, mip chains and the inverse.
//!
//! A height field describes a surface `z = amplitude * h(u, v)` (the conventions of
//! `relief-field`: `+x = +u`, `+y = +v`, `+z` out of the surface, row 0 at `v = 0`, the bottom of
//! the picture). Bump mapping needs that surface's normal at every texel. This crate
//!
//! * estimates the slopes `d_x = dz/du`, `d_y = dz/dv` with one of five [`Filter`]s (the lecture's
//!   central difference, Sobel 3x3 and 5x5, Scharr 3x3, Prewitt 3x3), every one normalised so that
//!   a linear ramp gives its exact slope;
//! * turns slopes into unit normals `m = normalize(-d_x, -d_y, 1)` ([`normal_from_slopes`]);
//! * encodes them as RGB8, RGB16, RGBA32F or two-channel RG8/RG16 with z reconstructed, under the
//!   Y+ (OpenGL, glTF) or Y- (DirectX) convention ([`NormalMap::encode`], [`NormalMap::decode`]);
//! * builds a mip chain that averages in float, renormalises and keeps the lost length per texel
//!   for Toksvig's gloss correction ([`NormalMap::mip_chain`]);
//! * and goes back: integrates a normal map's slopes into a height field
//!   ([`height_from_normals`]).
//!
//! Work is spread over rows with rayon; [`Threads::Single`] keeps everything on the calling thread.
//!
//! # Slopes in the physical model
//!
//! With `s = amplitude * width` (the lecture's scale factor, `Surface::scale_factor`), a height
//! step of `Δh` between neighbouring texels is a rise of `s * Δh` per texel-width run, so the
//! lecture's `d_x = (s / 2) [h(i+1, j) - h(i-1, j)]` is `dz/du` in UV units. Along `v` the factor
//! is `amplitude * height`.
//!
//! # Example
//!
//! ```
//! use relief_field::{Edge, HeightField, Surface};
//! use relief_normal::{normal_map, Filter, NormalEncoding, NormalOptions, YConvention};
//!
//! // A ramp rising along +u: its normal leans towards -x.
//! let field = HeightField::from_fn(8, 8, |i, _| i as f32 / 7.0).unwrap();
//! let surface = Surface::new(field, 1.0 / 8.0, Edge::Clamp).unwrap();
//! let map = normal_map(&surface, &NormalOptions { filter: Filter::Sobel3, ..Default::default() });
//! let n = map.normal(4, 4);
//! let slope: f32 = 1.0 / 7.0; // dz/du = amplitude * width * dh/di
//! assert!((n.x - (-slope / (1.0 + slope * slope).sqrt())).abs() < 1e-6);
//! let rgb = map.encode(NormalEncoding::Rgb8, YConvention::Up);
//! assert_eq!(rgb.channels(), 3);
//! ```
#![deny(missing_docs)]

pub mod analytic;
mod encode;
mod filter;
mod inverse;
mod mip;

pub use encode::{EncodedNormals, NormalEncoding, YConvention};
pub use filter::{Filter, NormalOptions, Threads, normal_map, normal_map_into, normal_map_rows, normal_map_single, slopes};
pub use inverse::{Integrated, InverseOptions, height_from_normals};
pub use mip::MipLevel;

use glam::Vec3;

/// Why a normal map could not be built, decoded or integrated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NormalError {
    /// Width or height is zero, or the data length does not match the size.
    #[error("a {width}x{height} normal map with {channels} channels needs {expected} values, got {actual}")]
    Shape {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Channels per texel.
        channels: u8,
        /// Values needed.
        expected: u64,
        /// Values given.
        actual: usize,
    },
    /// A channel count the encoding cannot have.
    #[error("a normal map has 2, 3 or 4 channels, got {0}")]
    Channels(u8),
    /// A value is NaN or infinite.
    #[error("normal at texel ({i}, {j}) is not finite")]
    NotFinite {
        /// Column.
        i: u32,
        /// Row (from `v = 0`).
        j: u32,
    },
    /// A stored normal is not of unit length (see [`NormalMap::from_stored`]).
    #[error("normal at texel ({i}, {j}) has length {length}, not 1")]
    NotUnit {
        /// Column.
        i: u32,
        /// Row (from `v = 0`).
        j: u32,
        /// Its length.
        length: f32,
    },
    /// An option is out of its range.
    #[error("{0}")]
    BadOption(String),
    /// A mip level's mean-normal length is not a number in `[0, 1]`.
    #[error("mip level length {value} at texel {index} is not in [0, 1]")]
    BadMipLength {
        /// Index into the lengths.
        index: usize,
        /// The value.
        value: f32,
    },
    /// The integrated heights do not form a height field.
    #[error(transparent)]
    Field(#[from] relief_field::FieldError),
}

/// Unit tangent-space normals, one per texel, row-major, row 0 at `v = 0` (Y+ convention: `+y =
/// +v`; the Y- convention exists only in encoded maps).
#[derive(Debug, Clone, PartialEq)]
pub struct NormalMap {
    width: u32,
    height: u32,
    normals: Vec<Vec3>,
}

impl NormalMap {
    /// Wraps unit normals, row-major.
    ///
    /// Every vector is renormalised; a zero vector becomes `(0, 0, 1)`.
    ///
    /// # Errors
    /// [`NormalError::Shape`] or [`NormalError::NotFinite`].
    pub fn new(width: u32, height: u32, mut normals: Vec<Vec3>) -> Result<Self, NormalError> {
        check_shape(width, height, 3, normals.len() * 3)?;
        for (k, n) in normals.iter_mut().enumerate() {
            if !n.is_finite() {
                let (i, j) = ((k % width as usize) as u32, (k / width as usize) as u32);
                return Err(NormalError::NotFinite { i, j });
            }
            *n = safe_normalize(*n);
        }
        Ok(Self { width, height, normals })
    }

    /// Wraps unit normals exactly as given, bit for bit (for a map read back from storage, where
    /// renormalising would move the last bits of what was stored).
    ///
    /// # Errors
    /// [`NormalError::Shape`], [`NormalError::NotFinite`], or [`NormalError::NotUnit`] for a
    /// vector whose length is not 1 within `1e-4`.
    pub fn from_stored(width: u32, height: u32, normals: Vec<Vec3>) -> Result<Self, NormalError> {
        check_shape(width, height, 3, normals.len() * 3)?;
        for (k, n) in normals.iter().enumerate() {
            let (i, j) = ((k % width as usize) as u32, (k / width as usize) as u32);
            if !n.is_finite() {
                return Err(NormalError::NotFinite { i, j });
            }
            if (n.length() - 1.0).abs() > 1e-4 {
                return Err(NormalError::NotUnit { i, j, length: n.length() });
            }
        }
        Ok(Self { width, height, normals })
    }

    /// A map of flat normals `(0, 0, 1)`.
    ///
    /// # Errors
    /// [`NormalError::Shape`] for a zero size.
    pub fn flat(width: u32, height: u32) -> Result<Self, NormalError> {
        let n = check_shape(width, height, 1, (u64::from(width) * u64::from(height)) as usize)?;
        Ok(Self { width, height, normals: vec![Vec3::Z; n] })
    }

    /// Texels per row.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Rows.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The normals, row-major, row 0 at `v = 0`.
    #[must_use]
    pub fn as_slice(&self) -> &[Vec3] {
        &self.normals
    }

    /// The normal of texel `(i, j)`.
    ///
    /// # Panics
    /// If the texel is outside the map.
    #[must_use]
    pub fn normal(&self, i: u32, j: u32) -> Vec3 {
        assert!(i < self.width && j < self.height, "texel ({i}, {j}) outside a {}x{} map", self.width, self.height);
        self.normals[j as usize * self.width as usize + i as usize]
    }
}

/// Checks that `len` values of `channels` fill a `width x height` map.
fn check_shape(width: u32, height: u32, channels: u8, len: usize) -> Result<usize, NormalError> {
    let texels = u64::from(width) * u64::from(height);
    let expected = texels * u64::from(channels);
    if width == 0 || height == 0 || expected != len as u64 {
        return Err(NormalError::Shape { width, height, channels, expected, actual: len });
    }
    Ok(texels as usize)
}

/// Normalises `n`; a zero (or vanishingly short) vector gives `(0, 0, 1)`, and huge components
/// are scaled first so that the squared length cannot overflow.
#[must_use]
fn safe_normalize(n: Vec3) -> Vec3 {
    let m = n.abs().max_element();
    if !(m > 0.0) || !m.is_finite() {
        return Vec3::Z;
    }
    let v = n / m;
    v / v.length()
}

/// The lecture's normal from two slopes: `m = normalize(cross(u_x, u_y))` with the surface's
/// tangent vectors `u_x = (1, 0, d_x)` and `u_y = (0, 1, d_y)`, which is
/// `normalize(-d_x, -d_y, 1)`.
///
/// The lecture writes `u_y = (1, 0, d_y)`; that is a typo: both tangents would then lie in the
/// `xz`-plane's direction `(1, 0, *)`, and their cross product `(0, d_x - d_y, 0)` is not a normal
/// of the surface at all (it is horizontal, and zero on a flat field). `u_y` runs along `v`, so
/// it is `(0, 1, d_y)`.
///
/// Slopes of any finite size give a unit normal without NaN: beyond `1e18` a slope is clamped,
/// which changes the normal by less than `f32` can show. `d_x = d_y = 0` gives exactly
/// `(0, 0, 1)`.
///
/// ```
/// use relief_normal::normal_from_slopes;
/// assert_eq!(normal_from_slopes(0.0, 0.0), glam::Vec3::Z);
/// let n = normal_from_slopes(1.0, 0.0); // rising along +u: leans to -x
/// assert!((n - glam::Vec3::new(-1.0, 0.0, 1.0).normalize()).length() < 1e-6);
/// ```
#[inline]
#[must_use]
pub fn normal_from_slopes(d_x: f32, d_y: f32) -> Vec3 {
    // NaN slopes (impossible from a valid field) are treated as flat rather than propagated.
    let x = if d_x.is_nan() { 0.0 } else { (-d_x).clamp(-SLOPE_MAX, SLOPE_MAX) } + 0.0;
    let y = if d_y.is_nan() { 0.0 } else { (-d_y).clamp(-SLOPE_MAX, SLOPE_MAX) } + 0.0;
    let inv = 1.0 / (x * x + y * y + 1.0).sqrt();
    Vec3::new(x * inv, y * inv, inv)
}

/// The largest slope magnitude kept: its square (and the sum of two) stays far from `f32::MAX`.
pub(crate) const SLOPE_MAX: f32 = 1e18;

#[cfg(test)]
mod tests;
