//! Horizon maps for self-shadowing: exact linear-time bakes, RGBA packing and the shader's CPU twin.
//!
//! Bump and parallax mapping make a flat polygon *look* rough, but the relief never shadows
//! itself. A horizon map stores, for every texel and a few azimuths in the tangent plane, how high
//! the relief rises above that texel's horizon; at run time a light below that horizon is in
//! shadow (Max 1988; Sloan and Cohen 2000).
//!
//! The surface model (texel centres, `v` up, heights in `[0, 1]`, `z = amplitude * h` in UV units,
//! [`Edge`](relief_field::Edge) rules) is `relief-field`'s; this crate does not restate it.
//!
//! # Definition
//!
//! For a texel centre `p` and the azimuth `phi_k = 2 pi k / D` (`k = 0..D`), measured in the
//! tangent plane from `+u` toward `+v` (so `phi = 90°` is `+v`), let `d = (cos phi_k, sin phi_k)`
//! in **UV units** and `H` the physical surface height. The horizon elevation is
//!
//! ```text
//! alpha_k(p) = max over 0 < t <= T of atan((H(p + t d) - H(p)) / t)
//! ```
//!
//! where `T` is [`HorizonOptions::max_distance`] (or no limit). Distances are in UV units, so on a
//! non-square field the same azimuth crosses texels of different sizes along `u` and `v`.
//!
//! **How `H` is read along the ray.** In texel coordinates the ray advances by
//! `(w cos phi, h sin phi)` per UV unit. Its *major axis* is the one with the larger component;
//! the ray is sampled where it crosses the texel-centre lines of that axis (one sample per texel
//! along the major axis), and each sample is relief-field's bilinear surface there, which on a
//! texel-centre line is the linear blend of the two texels it lies between. Between samples the
//! profile is the straight chord. For the axis directions (and the diagonals of a square field)
//! every sample is a texel centre and the chord is exactly the bilinear surface along the axis;
//! along a diagonal the bilinear surface bows between corners by at most a quarter of the cell's
//! twist `|h00 + h11 - h01 - h10| / 4`, which the chord ignores (as the two-triangle mesh of
//! `relief-truth` does along its split diagonal).
//!
//! **Where the ray ends.**
//! * [`Edge::Clamp`](relief_field::Edge::Clamp): beyond the border the surface is the border
//!   extruded outward; the ray is sampled until both of its texel coordinates are past the border
//!   (from there on the surface is one constant height), but at most `width + height` samples past
//!   the major-axis border.
//! * [`Edge::Wrap`](relief_field::Edge::Wrap): the ray is sampled for `max(width, height)` texels
//!   along its major axis, which is at least one full period for the axis directions and for the
//!   diagonals of a square field, so those horizons are exact on the tiled surface. For other
//!   azimuths an occluder farther away than that is ignored.
//! * [`Edge::Mirror`](relief_field::Edge::Mirror): as `Wrap`, with twice the reach (the period of
//!   a mirrored tiling is twice the field).
//! * With no distance limit the far surface always reaches up to the base plane of `p` in the
//!   limit (the clamped plane is infinite; a tiled surface comes back to `p`'s height), so
//!   `alpha >= 0`. With a limit, `alpha` may be negative (a peak sees below its base plane), and a
//!   limit shorter than one sample step leaves nothing to occlude: `alpha = -90°`.
//!
//! # Encoding
//!
//! The map stores `sin(alpha)` per texel and direction: a shader compares it with the
//! tangent-space light's `z` directly, with no trigonometry (`lit <=> l.z >= sin alpha`), and the
//! same numbers give the ambient-occlusion integral `1 - (1 / 2 pi) ∫ sin² alpha dphi` without a
//! conversion. (A slope `tan alpha` would rescale with the amplitude without a rebake, but it is
//! unbounded and does not fit a UNORM texture.) See [`HorizonMap`].
//!
//! # Packing
//!
//! `D = 4, 8, 16` directions ([`Directions`]) go into `D / 4` RGBA textures: texture `t`, channel
//! `c` (R = 0, G = 1, B = 2, A = 3) holds direction `k = 4 t + c`, azimuth `360° * k / D`. With 8
//! directions, texture 0 is RGBA = 0°, 45°, 90°, 135° and texture 1 is 180°, 225°, 270°, 315°
//! (Lengyel's layout). [`HorizonMap::texture`] returns one texture as RGBA floats, either signed
//! (`[-1, 1]`, for float formats) or clamped to `[0, 1]` for 8- and 16-bit UNORM formats; the clamp
//! only changes verdicts for lights below the base plane.
//!
//! # Bakers
//!
//! * [`Method::March`]: the reference. From every texel, every direction, every sample along the
//!   ray: `O(D N L)` for `N` texels and rays `L` samples long.
//! * [`Method::Sweep`]: Timonen and Westerholm's (2010) line sweep. Each direction is cut into
//!   parallel lines one texel apart; a line is swept from its far end backward, keeping the upper
//!   convex hull of the samples ahead on a stack, so every sample is pushed once and popped at most
//!   once: linear in the texels. For the axis directions and the diagonals of a square field the
//!   lines run through texel centres and the result is the march's, exactly (to rounding). For
//!   other azimuths each texel is assigned to the nearest line (at most half a texel off, across
//!   the direction): its first 8 samples are taken on its own ray, exactly as the march takes
//!   them, and the occluders beyond are the samples of that line ("resampled along lines"), found
//!   by a binary search on the hull from the texel's own height. Measured against the march on
//!   smooth fields: below 0.03° on average, below 1° at the worst texel. A distance limit is
//!   handled exactly, by cutting each line into blocks of the limit's length and combining a
//!   suffix hull within the texel's block with a prefix hull of the next block.
//!
//! # Evaluation
//!
//! [`shadow`] is the CPU twin of the shader (the lecture's lerp between the two nearest stored
//! directions, compared with the light's elevation, softened by a smoothstep band);
//! [`HorizonMap::ambient_occlusion`] integrates the same interpolated horizon over the azimuth.
//!
//! # Example
//!
//! ```
//! use relief_field::{Edge, HeightField, Surface};
//! use relief_horizon::{bake, shadow, Directions, HorizonOptions, Method};
//!
//! // A wall at column 4 of an 8x8 field; texel (2, 3) looks at it along +u.
//! let field = HeightField::from_fn(8, 8, |i, _| if i == 4 { 1.0 } else { 0.0 }).unwrap();
//! let surface = Surface::new(field, 0.25, Edge::Clamp).unwrap();
//! let map = bake(&surface, &HorizonOptions::new(Directions::Eight), Method::Sweep);
//! let s = map.sin_alpha(2, 3);
//! // The wall is 0.25 UV units high and 2 texels (0.25 UV units) away: 45°.
//! assert!((s[0] - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-5);
//! // A light low in the +u direction is shadowed, the same light from -u is not.
//! assert_eq!(shadow(s, glam::Vec3::new(1.0, 0.0, 0.5), 0.0), 0.0);
//! assert_eq!(shadow(s, glam::Vec3::new(-1.0, 0.0, 0.5), 0.0), 1.0);
//! ```
#![deny(missing_docs)]

mod bake;
mod eval;

pub use bake::{bake, bake_direction, bake_march, bake_sweep, bake_with_progress, march_rows};
pub use eval::{shadow, smoothstep};

use relief_field::Edge;

/// Why a horizon map could not be baked or built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HorizonError {
    /// The number of directions is not 4, 8 or 16.
    #[error("a horizon map has 4, 8 or 16 directions, got {0}")]
    BadDirections(u32),
    /// The maximum distance is not a finite number above 0.
    #[error("the maximum horizon distance must be finite and > 0, got {0}")]
    BadMaxDistance(f32),
    /// The data handed to [`HorizonMap::from_sin_alpha`] does not fit the size.
    #[error("a {width}x{height} horizon map with {directions} directions needs {expected} values, got {actual}")]
    LengthMismatch {
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
        /// Directions.
        directions: u32,
        /// `width * height * directions`.
        expected: u64,
        /// Values given.
        actual: usize,
    },
    /// A value handed to [`HorizonMap::from_sin_alpha`] is not finite or outside `[-1, 1]`.
    #[error("sin(alpha) value {value} at index {index} is not in [-1, 1]")]
    BadValue {
        /// Index into the data.
        index: usize,
        /// The value.
        value: f32,
    },
    /// A texture index past `directions / 4`.
    #[error("texture {index} does not exist: a map with {directions} directions has {} textures", directions / 4)]
    NoSuchTexture {
        /// The index asked for.
        index: usize,
        /// Directions of the map.
        directions: u32,
    },
    /// A direction handed to [`bake_direction`] past the direction count.
    #[error("direction {index} does not exist: the map has {directions} directions")]
    NoSuchDirection {
        /// The index asked for.
        index: u32,
        /// Directions of the map.
        directions: u32,
    },
    /// A row handed to [`march_rows`] is not in the field.
    #[error("row {row} is outside a field of {height} rows")]
    NoSuchRow {
        /// The row asked for.
        row: u32,
        /// Rows of the field.
        height: u32,
    },
}

/// How many azimuths a horizon map stores: the lecture's 4 or 8, or 16 for quality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Directions {
    /// 0°, 90°, 180°, 270°: one RGBA texture.
    Four,
    /// Every 45°: two RGBA textures.
    #[default]
    Eight,
    /// Every 22.5°: four RGBA textures.
    Sixteen,
}

impl Directions {
    /// The count, 4, 8 or 16.
    #[must_use]
    pub const fn count(self) -> u32 {
        match self {
            Directions::Four => 4,
            Directions::Eight => 8,
            Directions::Sixteen => 16,
        }
    }

    /// The number of RGBA textures the map packs into, `count / 4`.
    #[must_use]
    pub const fn textures(self) -> usize {
        self.count() as usize / 4
    }

    /// The count as a `Directions`.
    ///
    /// # Errors
    /// [`HorizonError::BadDirections`] unless `n` is 4, 8 or 16.
    pub const fn try_from_count(n: u32) -> Result<Self, HorizonError> {
        match n {
            4 => Ok(Directions::Four),
            8 => Ok(Directions::Eight),
            16 => Ok(Directions::Sixteen),
            _ => Err(HorizonError::BadDirections(n)),
        }
    }

    /// The azimuth of direction `k`, `2 pi k / count`, in radians from `+u` toward `+v`.
    #[must_use]
    pub fn azimuth(self, k: u32) -> f32 {
        std::f32::consts::TAU * k as f32 / self.count() as f32
    }

    /// The unit direction `(cos, sin)` of direction `k` in UV space. Multiples of 45° are exact
    /// (so the axis directions have an exact zero component).
    #[must_use]
    pub fn direction(self, k: u32) -> (f64, f64) {
        unit_direction(k % self.count(), self.count())
    }
}

/// `(cos, sin)` of `2 pi k / n`, with the octants exact.
pub(crate) fn unit_direction(k: u32, n: u32) -> (f64, f64) {
    const H: f64 = std::f64::consts::FRAC_1_SQRT_2;
    const OCT: [(f64, f64); 8] =
        [(1.0, 0.0), (H, H), (0.0, 1.0), (-H, H), (-1.0, 0.0), (-H, -H), (0.0, -1.0), (H, -H)];
    if (8 * k) % n == 0 {
        return OCT[(8 * k / n) as usize];
    }
    let a = std::f64::consts::TAU * f64::from(k) / f64::from(n);
    (a.cos(), a.sin())
}

/// What to bake.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HorizonOptions {
    /// How many azimuths.
    pub directions: Directions,
    /// Look for occluders only up to this distance, in UV units (`None`: as far as the edge rule
    /// allows, see the crate docs).
    max_distance: Option<f32>,
}

impl HorizonOptions {
    /// `directions` azimuths, no distance limit.
    #[must_use]
    pub const fn new(directions: Directions) -> Self {
        Self { directions, max_distance: None }
    }

    /// The same options with occluders searched only up to `distance` UV units away.
    ///
    /// # Errors
    /// [`HorizonError::BadMaxDistance`] unless `distance` is finite and above 0.
    pub fn try_with_max_distance(self, distance: f32) -> Result<Self, HorizonError> {
        if !distance.is_finite() || distance <= 0.0 {
            return Err(HorizonError::BadMaxDistance(distance));
        }
        Ok(Self { max_distance: Some(distance), ..self })
    }

    /// The distance limit, in UV units, if any.
    #[must_use]
    pub const fn max_distance(&self) -> Option<f32> {
        self.max_distance
    }
}

/// Which baker to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// Timonen and Westerholm's convex-hull line sweep: linear time, all threads.
    #[default]
    Sweep,
    /// Brute-force ray marching from every texel: the reference.
    March,
}

/// Signed or clamped texture values, see [`HorizonMap::texture`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TextureRange {
    /// `sin(alpha)` as it is, in `[-1, 1]`: for float textures.
    Signed,
    /// `max(sin(alpha), 0)`, in `[0, 1]`: for 8- and 16-bit UNORM textures.
    #[default]
    Unorm,
}

/// A baked horizon map: `sin(alpha)` for every texel and direction (see the crate docs).
///
/// Values are stored texel by texel, the directions of one texel together:
/// `index = (j * width + i) * directions + k`, row 0 at `v = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonMap {
    width: u32,
    height: u32,
    directions: Directions,
    sin_alpha: Vec<f32>,
}

impl HorizonMap {
    /// Wraps stored values (for example a map read back from textures).
    ///
    /// # Errors
    /// [`HorizonError::LengthMismatch`] or [`HorizonError::BadValue`].
    pub fn from_sin_alpha(
        width: u32,
        height: u32,
        directions: Directions,
        sin_alpha: Vec<f32>,
    ) -> Result<Self, HorizonError> {
        let expected = u64::from(width) * u64::from(height) * u64::from(directions.count());
        if width == 0 || height == 0 || sin_alpha.len() as u64 != expected {
            return Err(HorizonError::LengthMismatch {
                width,
                height,
                directions: directions.count(),
                expected,
                actual: sin_alpha.len(),
            });
        }
        if let Some((index, &value)) =
            sin_alpha.iter().enumerate().find(|(_, v)| !(-1.0..=1.0).contains(*v))
        {
            return Err(HorizonError::BadValue { index, value });
        }
        Ok(Self { width, height, directions, sin_alpha })
    }

    /// Rebuilds a map from its RGBA textures as [`HorizonMap::texture`] gives them with
    /// [`TextureRange::Signed`] (texture `t`, channel `c` holding direction `4 t + c`): one
    /// texture per four directions, so 1, 2 or 4 of them.
    ///
    /// # Errors
    /// [`HorizonError::BadDirections`] for another number of textures,
    /// [`HorizonError::LengthMismatch`] when a texture does not hold `width * height * 4` values,
    /// [`HorizonError::BadValue`] for a value outside `[-1, 1]` (its index into the stored map).
    pub fn from_textures(width: u32, height: u32, textures: &[Vec<f32>]) -> Result<Self, HorizonError> {
        let directions = Directions::try_from_count(4 * textures.len() as u32)?;
        let texels = width as usize * height as usize;
        let d = directions.count() as usize;
        if width == 0 || height == 0 || textures.iter().any(|t| t.len() != texels * 4) {
            return Err(HorizonError::LengthMismatch {
                width,
                height,
                directions: directions.count(),
                expected: u64::from(width) * u64::from(height) * u64::from(directions.count()),
                actual: textures.iter().map(Vec::len).sum(),
            });
        }
        let mut sin_alpha = vec![0.0; texels * d];
        for (index, texture) in textures.iter().enumerate() {
            for (texel, rgba) in texture.chunks_exact(4).enumerate() {
                sin_alpha[texel * d + 4 * index..texel * d + 4 * index + 4].copy_from_slice(rgba);
            }
        }
        Self::from_sin_alpha(width, height, directions, sin_alpha)
    }

    /// Columns.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Rows.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The stored azimuths.
    #[must_use]
    pub fn directions(&self) -> Directions {
        self.directions
    }

    /// All values, `(j * width + i) * directions + k`.
    #[must_use]
    pub fn as_slice(&self) -> &[f32] {
        &self.sin_alpha
    }

    /// `sin(alpha_k)` of texel `(i, j)` for every `k`.
    ///
    /// # Panics
    /// If `(i, j)` is outside the map.
    #[must_use]
    pub fn sin_alpha(&self, i: u32, j: u32) -> &[f32] {
        assert!(i < self.width && j < self.height, "texel ({i}, {j}) outside the map");
        let d = self.directions.count() as usize;
        let at = (j as usize * self.width as usize + i as usize) * d;
        &self.sin_alpha[at..at + d]
    }

    /// The horizon elevation `alpha_k` of texel `(i, j)` in degrees.
    #[must_use]
    pub fn alpha_degrees(&self, i: u32, j: u32, k: u32) -> f32 {
        let s = self.sin_alpha(i, j)[(k % self.directions.count()) as usize];
        s.clamp(-1.0, 1.0).asin().to_degrees()
    }

    /// The values of texel `(i, j)` read with `edge` for indices outside the map, the way a shader
    /// with that address mode fetches them (`textureLoad` after wrapping or clamping).
    #[must_use]
    pub fn fetch(&self, i: i64, j: i64, edge: Edge) -> &[f32] {
        self.sin_alpha(edge.resolve(i, self.width), edge.resolve(j, self.height))
    }

    /// The values at `uv`, every channel filtered bilinearly between texel centres exactly as
    /// relief-field filters heights (`HeightField::sample_bilinear`): the result of a linear
    /// sampler with address mode `edge`. Writes `directions` values into `out`.
    ///
    /// # Panics
    /// If `out` is shorter than the number of directions.
    pub fn sample_bilinear(&self, uv: glam::Vec2, edge: Edge, out: &mut [f32]) {
        let d = self.directions.count() as usize;
        let ((i, j), (tx, ty)) = relief_field::bilinear_footprint(uv, self.width, self.height);
        let (a, b) = (self.fetch(i, j, edge), self.fetch(i + 1, j, edge));
        let (c, e) = (self.fetch(i, j + 1, edge), self.fetch(i + 1, j + 1, edge));
        for k in 0..d {
            let lo = a[k] + (b[k] - a[k]) * tx;
            let hi = c[k] + (e[k] - c[k]) * tx;
            out[k] = lo + (hi - lo) * ty;
        }
    }

    /// Texture `index` (`0..directions / 4`) as RGBA floats, row-major, row 0 at `v = 0`: channel
    /// `c` of texel `(i, j)` at `(j * width + i) * 4 + c` holds direction `4 * index + c`.
    ///
    /// # Errors
    /// [`HorizonError::NoSuchTexture`] for an index past the last texture.
    pub fn texture(&self, index: usize, range: TextureRange) -> Result<Vec<f32>, HorizonError> {
        if index >= self.directions.textures() {
            return Err(HorizonError::NoSuchTexture { index, directions: self.directions.count() });
        }
        let d = self.directions.count() as usize;
        let mut out = Vec::with_capacity(self.width as usize * self.height as usize * 4);
        for texel in self.sin_alpha.chunks_exact(d) {
            for &v in &texel[4 * index..4 * index + 4] {
                out.push(match range {
                    TextureRange::Signed => v,
                    TextureRange::Unorm => v.max(0.0),
                });
            }
        }
        Ok(out)
    }

    /// The azimuth in degrees held by channel `channel` (0 = R .. 3 = A) of texture `texture`.
    #[must_use]
    pub fn channel_azimuth_degrees(directions: Directions, texture: usize, channel: usize) -> f32 {
        360.0 * (4 * texture + channel) as f32 / directions.count() as f32
    }

    /// Cosine-weighted ambient visibility per texel, `1 - (1 / 2 pi) ∫ sin²(alpha(phi)) dphi` with
    /// `alpha` clamped to `>= 0` and `sin(alpha(phi))` interpolated linearly between the stored
    /// directions exactly as [`shadow`] interpolates it, so the integral over each 1/D of the
    /// circle is `(a² + a b + b²) / 3` for neighbouring values `a`, `b`. Row-major, row 0 at
    /// `v = 0`, values in `[0, 1]` (1 = open sky).
    #[must_use]
    pub fn ambient_occlusion(&self) -> Vec<f32> {
        let d = self.directions.count() as usize;
        self.sin_alpha
            .chunks_exact(d)
            .map(|s| {
                let mut sum = 0.0f32;
                for k in 0..d {
                    let a = s[k].clamp(0.0, 1.0);
                    let b = s[(k + 1) % d].clamp(0.0, 1.0);
                    sum += (a * a + a * b + b * b) / 3.0;
                }
                (1.0 - sum / d as f32).clamp(0.0, 1.0)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use relief_field::{Edge, HeightField, Surface};

    use super::*;

    #[test]
    fn a_map_rebuilds_from_its_textures() {
        let field = HeightField::from_fn(7, 5, |i, j| ((i * 3 + j * 5) % 7) as f32 / 7.0).unwrap();
        let surface = Surface::new(field, 0.05, Edge::Wrap).unwrap();
        for d in [Directions::Four, Directions::Eight, Directions::Sixteen] {
            let map = bake_sweep(&surface, &HorizonOptions::new(d));
            let textures: Vec<Vec<f32>> = (0..d.textures()).map(|k| map.texture(k, TextureRange::Signed).unwrap()).collect();
            assert_eq!(HorizonMap::from_textures(7, 5, &textures).unwrap(), map, "{d:?}");
        }
        let one = vec![0.25f32; 2 * 2 * 4];
        assert!(HorizonMap::from_textures(2, 2, std::slice::from_ref(&one)).is_ok());
        assert_eq!(HorizonMap::from_textures(2, 2, &[one.clone(), one.clone(), one.clone()]), Err(HorizonError::BadDirections(12)));
        assert_eq!(HorizonMap::from_textures(2, 2, &[]), Err(HorizonError::BadDirections(0)));
        assert!(matches!(HorizonMap::from_textures(2, 2, &[one[..12].to_vec()]), Err(HorizonError::LengthMismatch { .. })));
        assert!(matches!(HorizonMap::from_textures(0, 2, &[vec![]]), Err(HorizonError::LengthMismatch { .. })));
        let mut high = one;
        high[5] = 1.5;
        assert_eq!(HorizonMap::from_textures(2, 2, &[high]), Err(HorizonError::BadValue { index: 5, value: 1.5 }));
    }
}
