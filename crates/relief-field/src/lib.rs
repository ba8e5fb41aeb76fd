//! The one surface model every stage of relief shares.
//!
//! Bump (normal) mapping, parallax mapping and horizon mapping all pretend that a flat polygon
//! carries a relief. They only agree with each other, and with a ground truth, if they agree on
//! *which* relief. This crate is that agreement: a [`HeightField`] of texels, an [`Edge`] rule for
//! reading past its border, and a [`Surface`] that gives the heights a physical size.
//!
//! # Conventions
//!
//! These are stated here once; every other relief crate refers to them.
//!
//! * **UV space.** The field covers the unit square of UV space. Texel `(i, j)` has its centre at
//!   `((i + 0.5) / width, (j + 0.5) / height)`. `u` grows with the column `i`, `v` grows with the
//!   row `j`. Row 0 is at the *bottom* of the picture (v up, as in OpenGL and in the lecture): an
//!   image file, whose first row is its top, is flipped when it is read or written, and that flip
//!   happens in relief's I/O layer (`relief-io`), never here.
//! * **Tangent space.** `+x = +u`, `+y = +v`, `+z` points out of the surface. A right-handed frame.
//!   glTF stores UVs with a top-left origin (`v_gltf = 1 - v`); that sign change, too, is made at
//!   the I/O layer.
//! * **Height, not depth.** A texel value of 1 is high (white = high). A *depth* map is the inverse
//!   (`h = 1 - d`); [`HeightField::to_inverted`] converts one into the other.
//! * **Linear data.** Heights are linear values in `[0, 1]`, never sRGB-encoded.
//! * **The physical surface.** A height `h` displaces the surface by `h * amplitude` along `+z`, in
//!   UV units, so `amplitude = 1.0` makes a height of 1 as tall as the texture is wide. The lecture's
//!   *scale factor* `s`, the slope gain per texel in `d_x = (s / 2) [h(i+1, j) - h(i-1, j)]`, is
//!   `s = amplitude * width` along `u` and `amplitude * height` along `v` (see
//!   [`Surface::scale_factor`]). Tools that offer a "strength" slider (GIMP's normalmap plug-in,
//!   AwesomeBump, Materialize) multiply slopes per texel, so their strength *is* `s`.
//! * **The continuous surface** between texel centres is the bilinear interpolation of the four
//!   nearest texels ([`HeightField::sample_bilinear`]). Ground truths (exact parallax tracing,
//!   ray-traced shadows) use exactly this surface.
//!
//! # Example
//!
//! ```
//! use relief_field::{Edge, HeightField, Surface};
//! use glam::Vec2;
//!
//! let field = HeightField::from_fn(4, 4, |i, _j| i as f32 / 3.0).unwrap();
//! assert_eq!(field.texel(5, 0, Edge::Clamp), 1.0);
//! assert_eq!(field.texel(4, 0, Edge::Wrap), 0.0);
//!
//! let surface = Surface::new(field, 0.05, Edge::Clamp).unwrap();
//! assert_eq!(surface.scale_factor().x, 0.05 * 4.0);
//! let z = surface.height_at(Vec2::new(0.5, 0.5));
//! assert!((z - 0.05 * 0.5).abs() < 1e-6);
//! ```
#![deny(missing_docs)]

use glam::Vec2;

pub mod procedural;

/// Why a [`HeightField`] or [`Surface`] could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FieldError {
    /// Width or height is zero.
    #[error("a height field needs at least one texel, got {width}x{height}")]
    ZeroSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// `width * height` does not fit in memory addressing, or does not match the data length.
    #[error("a {width}x{height} height field needs {expected} texels, got {actual}")]
    LengthMismatch {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// `width * height`.
        expected: u64,
        /// The number of values given.
        actual: usize,
    },
    /// A height is NaN or infinite.
    #[error("height at texel ({i}, {j}) is not finite ({value})")]
    NotFinite {
        /// Column.
        i: u32,
        /// Row.
        j: u32,
        /// The offending value.
        value: f32,
    },
    /// A height lies outside `[0, 1]`.
    #[error("height at texel ({i}, {j}) is {value}, outside [0, 1]")]
    OutOfRange {
        /// Column.
        i: u32,
        /// Row.
        j: u32,
        /// The offending value.
        value: f32,
    },
    /// The amplitude of a [`Surface`] is negative, NaN or infinite.
    #[error("amplitude must be finite and >= 0, got {0}")]
    BadAmplitude(f32),
}

/// How texel reads beyond the border of a field are answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Edge {
    /// Repeat the border texel (`GL_CLAMP_TO_EDGE`).
    #[default]
    Clamp,
    /// Tile the field (`GL_REPEAT`): column `width` is column 0.
    Wrap,
    /// Tile the field with every other copy mirrored (`GL_MIRRORED_REPEAT`): column `-1` is column 0,
    /// column `width` is column `width - 1`.
    Mirror,
}

impl Edge {
    /// Every edge rule.
    pub const ALL: [Edge; 3] = [Edge::Clamp, Edge::Wrap, Edge::Mirror];

    /// The rule's name in scene files, on the command line and in bake keys: `clamp`, `wrap`,
    /// `mirror`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Edge::Clamp => "clamp",
            Edge::Wrap => "wrap",
            Edge::Mirror => "mirror",
        }
    }

    /// The rule named `name` ([`Edge::name`]'s spelling).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Edge> {
        Edge::ALL.into_iter().find(|e| e.name() == name)
    }

    /// Maps any texel index onto `0..len` under this edge rule. `len` must be at least 1.
    #[inline]
    #[must_use]
    pub fn resolve(self, index: i64, len: u32) -> u32 {
        let n = i64::from(len.max(1));
        let r = match self {
            Edge::Clamp => index.clamp(0, n - 1),
            Edge::Wrap => index.rem_euclid(n),
            Edge::Mirror => {
                let m = index.rem_euclid(2 * n);
                if m >= n { 2 * n - 1 - m } else { m }
            }
        };
        r as u32
    }

    /// Maps a UV coordinate into the field's unit square under this edge rule: `Clamp` clamps to
    /// `[0, 1]`, `Wrap` takes the fractional part, `Mirror` folds. Non-finite input gives 0.
    #[inline]
    #[must_use]
    pub fn resolve_uv(self, t: f32) -> f32 {
        if !t.is_finite() {
            return 0.0;
        }
        match self {
            Edge::Clamp => t.clamp(0.0, 1.0),
            Edge::Wrap => t - t.floor(),
            Edge::Mirror => {
                let m = t.rem_euclid(2.0);
                if m > 1.0 { 2.0 - m } else { m }
            }
        }
    }
}

/// A rectangle of linear heights in `[0, 1]`, stored row-major, row 0 at `v = 0` (see the crate
/// docs for every convention).
///
/// A `HeightField` always holds at least one texel and only finite values in `[0, 1]`; every
/// constructor checks that, so no stage downstream has to.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightField {
    width: u32,
    height: u32,
    data: Vec<f32>,
}

/// [`checked_len`], and that `len` values are exactly one per texel.
fn check_data_len(width: u32, height: u32, len: usize) -> Result<(), FieldError> {
    let n = checked_len(width, height)?;
    if len != n {
        return Err(FieldError::LengthMismatch { width, height, expected: n as u64, actual: len });
    }
    Ok(())
}

fn checked_len(width: u32, height: u32) -> Result<usize, FieldError> {
    if width == 0 || height == 0 {
        return Err(FieldError::ZeroSize { width, height });
    }
    let n = u64::from(width) * u64::from(height);
    usize::try_from(n).map_err(|_| FieldError::LengthMismatch {
        width,
        height,
        expected: n,
        actual: 0,
    })
}

/// Where a bilinear read at `uv` falls on a `width` x `height` grid of texel centres (at
/// `(i + 0.5) / width`): the texel `(i, j)` of the four it blends, and the weights `(tx, ty)` in
/// `[0, 1)` of its neighbours `i + 1` and `j + 1` (indices not yet resolved by an [`Edge`]
/// rule). Non-finite coordinates read as 0. [`HeightField::sample_bilinear`] filters with it,
/// and so does every other map that must filter exactly as the heights are.
#[inline]
#[must_use]
pub fn bilinear_footprint(uv: Vec2, width: u32, height: u32) -> ((i64, i64), (f32, f32)) {
    let fu = if uv.x.is_finite() { uv.x } else { 0.0 };
    let fv = if uv.y.is_finite() { uv.y } else { 0.0 };
    // Keep the texel index in a range where f32 -> i64 is exact enough and cannot overflow.
    let x = (f64::from(fu) * f64::from(width) - 0.5).clamp(-1e12, 1e12);
    let y = (f64::from(fv) * f64::from(height) - 0.5).clamp(-1e12, 1e12);
    let (x0, y0) = (x.floor(), y.floor());
    ((x0 as i64, y0 as i64), ((x - x0) as f32, (y - y0) as f32))
}

impl HeightField {
    /// Builds a field from row-major heights (`data[j * width + i]`).
    ///
    /// # Errors
    /// [`FieldError::ZeroSize`], [`FieldError::LengthMismatch`], [`FieldError::NotFinite`] or
    /// [`FieldError::OutOfRange`].
    pub fn new(width: u32, height: u32, data: Vec<f32>) -> Result<Self, FieldError> {
        check_data_len(width, height, data.len())?;
        for (k, &value) in data.iter().enumerate() {
            let (i, j) = ((k % width as usize) as u32, (k / width as usize) as u32);
            if !value.is_finite() {
                return Err(FieldError::NotFinite { i, j, value });
            }
            if !(0.0..=1.0).contains(&value) {
                return Err(FieldError::OutOfRange { i, j, value });
            }
        }
        Ok(Self { width, height, data })
    }

    /// Builds a field from any finite values by mapping their minimum to 0 and maximum to 1. A
    /// constant input becomes a flat field of 0.
    ///
    /// # Errors
    /// As [`HeightField::new`], except that out-of-range values are accepted.
    pub fn new_normalized(width: u32, height: u32, mut data: Vec<f32>) -> Result<Self, FieldError> {
        check_data_len(width, height, data.len())?;
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for (k, &value) in data.iter().enumerate() {
            if !value.is_finite() {
                let (i, j) = ((k % width as usize) as u32, (k / width as usize) as u32);
                return Err(FieldError::NotFinite { i, j, value });
            }
            lo = lo.min(value);
            hi = hi.max(value);
        }
        let span = f64::from(hi) - f64::from(lo);
        for value in &mut data {
            *value = if span > 0.0 {
                ((f64::from(*value) - f64::from(lo)) / span).clamp(0.0, 1.0) as f32
            } else {
                0.0
            };
        }
        Ok(Self { width, height, data })
    }

    /// Builds a field by evaluating `f(i, j)` at every texel, clamping the result into `[0, 1]`.
    ///
    /// # Errors
    /// [`FieldError::ZeroSize`], or [`FieldError::NotFinite`] where `f` returns NaN or infinity.
    pub fn from_fn(
        width: u32,
        height: u32,
        mut f: impl FnMut(u32, u32) -> f32,
    ) -> Result<Self, FieldError> {
        let n = checked_len(width, height)?;
        let mut data = Vec::with_capacity(n);
        for j in 0..height {
            for i in 0..width {
                let value = f(i, j);
                if !value.is_finite() {
                    return Err(FieldError::NotFinite { i, j, value });
                }
                data.push(value.clamp(0.0, 1.0));
            }
        }
        Ok(Self { width, height, data })
    }

    /// A field of one constant height (clamped into `[0, 1]`, NaN taken as 0).
    ///
    /// # Errors
    /// [`FieldError::ZeroSize`].
    pub fn flat(width: u32, height: u32, value: f32) -> Result<Self, FieldError> {
        let v = if value.is_nan() { 0.0 } else { value.clamp(0.0, 1.0) };
        Self::from_fn(width, height, |_, _| v)
    }

    /// Number of columns (texels along `u`).
    #[inline]
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Number of rows (texels along `v`).
    #[inline]
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// `(width, height)`.
    #[inline]
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The heights, row-major, row 0 at `v = 0`.
    #[inline]
    #[must_use]
    pub fn as_slice(&self) -> &[f32] {
        &self.data
    }

    /// Gives the heights back.
    #[must_use]
    pub fn into_vec(self) -> Vec<f32> {
        self.data
    }

    /// One row of heights.
    ///
    /// # Panics
    /// If `j >= height`.
    #[inline]
    #[must_use]
    pub fn row(&self, j: u32) -> &[f32] {
        let w = self.width as usize;
        &self.data[j as usize * w..(j as usize + 1) * w]
    }

    /// The height of texel `(i, j)`, or `None` outside the field.
    #[inline]
    #[must_use]
    pub fn get(&self, i: u32, j: u32) -> Option<f32> {
        (i < self.width && j < self.height)
            .then(|| self.data[j as usize * self.width as usize + i as usize])
    }

    /// The height of texel `(i, j)` for any integer indices, resolved by `edge`.
    #[inline]
    #[must_use]
    pub fn texel(&self, i: i64, j: i64, edge: Edge) -> f32 {
        let x = edge.resolve(i, self.width) as usize;
        let y = edge.resolve(j, self.height) as usize;
        self.data[y * self.width as usize + x]
    }

    /// The bilinear surface at `uv` (texel centres at `(i + 0.5) / width`), with reads beyond the
    /// border resolved by `edge`. This is the continuous surface every relief stage shares.
    /// Non-finite coordinates are read as 0.
    #[inline]
    #[must_use]
    pub fn sample_bilinear(&self, uv: Vec2, edge: Edge) -> f32 {
        let ((i, j), (tx, ty)) = bilinear_footprint(uv, self.width, self.height);
        let h00 = self.texel(i, j, edge);
        let h10 = self.texel(i + 1, j, edge);
        let h01 = self.texel(i, j + 1, edge);
        let h11 = self.texel(i + 1, j + 1, edge);
        let a = h00 + (h10 - h00) * tx;
        let b = h01 + (h11 - h01) * tx;
        a + (b - a) * ty
    }

    /// The smallest and largest height.
    #[must_use]
    pub fn min_max(&self) -> (f32, f32) {
        self.data
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &h| (lo.min(h), hi.max(h)))
    }

    /// The same field with every height `h` replaced by `1 - h`: turns a depth map into a height
    /// map and back.
    #[must_use]
    pub fn to_inverted(&self) -> Self {
        Self {
            width: self.width,
            height: self.height,
            data: self.data.iter().map(|h| 1.0 - h).collect(),
        }
    }

    /// The same field with its rows in the opposite order, for I/O layers whose images store the
    /// top row first.
    #[must_use]
    pub fn flipped_rows(&self) -> Self {
        let w = self.width as usize;
        let mut data = Vec::with_capacity(self.data.len());
        for row in self.data.chunks_exact(w).rev() {
            data.extend_from_slice(row);
        }
        Self { width: self.width, height: self.height, data }
    }
}

/// A [`HeightField`] given a physical size and an edge rule: the relief every stage renders,
/// traces or bakes.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// The heights.
    pub field: HeightField,
    /// Displacement of a height of 1, in UV units (1.0 = the texture's width). At least 0.
    amplitude: f32,
    /// How reads beyond the border are answered.
    pub edge: Edge,
}

impl Surface {
    /// Gives `field` a physical `amplitude` (UV units per unit height) and an `edge` rule.
    ///
    /// # Errors
    /// [`FieldError::BadAmplitude`] for a negative, NaN or infinite amplitude.
    pub fn new(field: HeightField, amplitude: f32, edge: Edge) -> Result<Self, FieldError> {
        if !amplitude.is_finite() || amplitude < 0.0 {
            return Err(FieldError::BadAmplitude(amplitude));
        }
        Ok(Self { field, amplitude, edge })
    }

    /// Displacement of a height of 1, in UV units.
    #[inline]
    #[must_use]
    pub fn amplitude(&self) -> f32 {
        self.amplitude
    }

    /// The lecture's scale factor `s` along `u` (x) and `v` (y): the height difference, in texels
    /// of that axis, made by a unit step of `h`. `s = amplitude * width` along `u`.
    #[inline]
    #[must_use]
    pub fn scale_factor(&self) -> Vec2 {
        Vec2::new(
            self.amplitude * self.field.width as f32,
            self.amplitude * self.field.height as f32,
        )
    }

    /// The height of the physical surface at `uv`, in UV units: `amplitude * h(uv)`.
    #[inline]
    #[must_use]
    pub fn height_at(&self, uv: Vec2) -> f32 {
        self.amplitude * self.field.sample_bilinear(uv, self.edge)
    }

    /// The physical height of texel `(i, j)`, in UV units.
    #[inline]
    #[must_use]
    pub fn texel_height(&self, i: i64, j: i64) -> f32 {
        self.amplitude * self.field.texel(i, j, self.edge)
    }

    /// The size of one texel in UV units, `(1 / width, 1 / height)`.
    #[inline]
    #[must_use]
    pub fn texel_size(&self) -> Vec2 {
        Vec2::new(1.0 / self.field.width as f32, 1.0 / self.field.height as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_names_round_trip_and_are_the_scene_files() {
        assert_eq!(Edge::ALL.map(Edge::name), ["clamp", "wrap", "mirror"]);
        for e in Edge::ALL {
            assert_eq!(Edge::from_name(e.name()), Some(e));
        }
        assert_eq!(Edge::from_name("repeat"), None);
    }

    #[test]
    fn rejects_bad_fields() {
        assert!(matches!(HeightField::new(0, 3, vec![]), Err(FieldError::ZeroSize { .. })));
        assert!(matches!(
            HeightField::new(2, 2, vec![0.0; 3]),
            Err(FieldError::LengthMismatch { .. })
        ));
        assert_eq!(
            HeightField::new(2, 1, vec![0.0, f32::NAN]).unwrap_err().to_string().contains("(1, 0)"),
            true
        );
        assert!(matches!(
            HeightField::new(1, 1, vec![f32::INFINITY]),
            Err(FieldError::NotFinite { .. })
        ));
        assert!(matches!(HeightField::new(1, 1, vec![1.5]), Err(FieldError::OutOfRange { .. })));
        assert!(matches!(
            HeightField::from_fn(1, 1, |_, _| f32::NAN),
            Err(FieldError::NotFinite { .. })
        ));
        let f = HeightField::flat(1, 1, 0.5).unwrap();
        assert!(Surface::new(f.clone(), -1.0, Edge::Clamp).is_err());
        assert!(Surface::new(f, f32::NAN, Edge::Clamp).is_err());
    }

    #[test]
    fn normalizes_any_finite_range() {
        let f = HeightField::new_normalized(3, 1, vec![-2.0, 0.0, 2.0]).unwrap();
        assert_eq!(f.as_slice(), &[0.0, 0.5, 1.0]);
        let c = HeightField::new_normalized(2, 1, vec![7.0, 7.0]).unwrap();
        assert_eq!(c.as_slice(), &[0.0, 0.0]);
    }

    #[test]
    fn edge_rules() {
        for (edge, expect) in [
            (Edge::Clamp, [0, 0, 0, 0, 1, 2, 2]),
            (Edge::Wrap, [0, 1, 2, 0, 1, 2, 0]),
            (Edge::Mirror, [2, 1, 0, 0, 1, 2, 2]),
        ] {
            let got: Vec<u32> = (-3..4).map(|i| edge.resolve(i, 3)).collect();
            assert_eq!(got, expect, "{edge:?}");
        }
        assert_eq!(Edge::Wrap.resolve(i64::MIN, 7), i64::MIN.rem_euclid(7) as u32);
        assert_eq!(Edge::Wrap.resolve_uv(1.25), 0.25);
        assert_eq!(Edge::Mirror.resolve_uv(1.25), 0.75);
        assert_eq!(Edge::Clamp.resolve_uv(f32::NAN), 0.0);
    }

    #[test]
    fn bilinear_hits_texel_centres_and_interpolates() {
        let f = HeightField::new(2, 2, vec![0.0, 1.0, 0.5, 0.25]).unwrap();
        let c = |i: f32, j: f32| Vec2::new((i + 0.5) / 2.0, (j + 0.5) / 2.0);
        assert_eq!(f.sample_bilinear(c(0.0, 0.0), Edge::Clamp), 0.0);
        assert_eq!(f.sample_bilinear(c(1.0, 0.0), Edge::Clamp), 1.0);
        assert_eq!(f.sample_bilinear(c(0.0, 1.0), Edge::Clamp), 0.5);
        assert_eq!(f.sample_bilinear(c(1.0, 1.0), Edge::Clamp), 0.25);
        assert!((f.sample_bilinear(c(0.5, 0.0), Edge::Clamp) - 0.5).abs() < 1e-6);
        // Wrap: halfway between the last column and the first.
        assert!((f.sample_bilinear(Vec2::new(1.0, 0.25), Edge::Wrap) - 0.5).abs() < 1e-6);
        // Clamp: beyond the border the border texel repeats.
        assert_eq!(f.sample_bilinear(Vec2::new(5.0, 0.25), Edge::Clamp), 1.0);
        assert!(f.sample_bilinear(Vec2::new(f32::NAN, f32::INFINITY), Edge::Wrap).is_finite());
        assert!(f.sample_bilinear(Vec2::new(1e30, -1e30), Edge::Mirror).is_finite());
    }

    #[test]
    fn physical_scale() {
        let f = HeightField::flat(8, 4, 1.0).unwrap();
        let s = Surface::new(f, 0.1, Edge::Wrap).unwrap();
        assert_eq!(s.scale_factor(), Vec2::new(0.8, 0.4));
        assert!((s.height_at(Vec2::new(0.3, 0.7)) - 0.1).abs() < 1e-7);
        assert_eq!(s.texel_size(), Vec2::new(0.125, 0.25));
    }

    #[test]
    fn inversion_and_flip() {
        let f = HeightField::new(1, 2, vec![0.25, 1.0]).unwrap();
        assert_eq!(f.to_inverted().as_slice(), &[0.75, 0.0]);
        assert_eq!(f.flipped_rows().as_slice(), &[1.0, 0.25]);
        assert_eq!(f.row(1), &[1.0]);
        assert_eq!(f.get(0, 2), None);
    }
}
