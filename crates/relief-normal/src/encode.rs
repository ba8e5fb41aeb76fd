//! Normal maps as numbers in files: RGB8, RGB16, RGBA32F, RG8, RG16; Y+ and Y-.

use glam::Vec3;

use crate::{NormalError, NormalMap, check_shape, safe_normalize};

/// Which way the green channel points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum YConvention {
    /// Y+ (OpenGL, glTF, Blender, Unity): green grows with `+v`, up the picture. The default, and
    /// relief's tangent-space convention.
    #[default]
    Up,
    /// Y- (DirectX, Unreal, 3ds Max): green grows down the picture; the stored `y` is `-n.y`.
    Down,
}

impl YConvention {
    fn sign(self) -> f32 {
        match self {
            YConvention::Up => 1.0,
            YConvention::Down => -1.0,
        }
    }
}

/// How normals are stored.
///
/// Integer encodings map a component `c` in `[-1, 1]` to `round((c + 1) / 2 * max)` (round half
/// away from zero), so the flat normal `(0, 0, 1)` is RGB8 `(128, 128, 255)`, the lecture's
/// `(0.5, 0.5, 1.0)`: `127.5` rounds up. Decoding is `2 * value / max - 1`, as shaders do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NormalEncoding {
    /// Three bytes per texel.
    #[default]
    Rgb8,
    /// Three 16-bit words per texel.
    Rgb16,
    /// Four floats per texel: the signed components `x, y, z` as they are, and alpha 1.
    Rgba32F,
    /// Two bytes per texel, `x` and `y`; the decoder rebuilds `z = sqrt(1 - x^2 - y^2)` (BC5 style).
    Rg8,
    /// Two 16-bit words per texel, as [`NormalEncoding::Rg8`].
    Rg16,
}

impl NormalEncoding {
    /// Values per texel.
    #[must_use]
    pub fn channels(self) -> u8 {
        match self {
            NormalEncoding::Rgb8 | NormalEncoding::Rgb16 => 3,
            NormalEncoding::Rgba32F => 4,
            NormalEncoding::Rg8 | NormalEncoding::Rg16 => 2,
        }
    }
}

/// Encoded normals, row-major, row 0 at `v = 0`, channels interleaved.
#[derive(Debug, Clone, PartialEq)]
pub enum EncodedNormals {
    /// Bytes ([`NormalEncoding::Rgb8`], [`NormalEncoding::Rg8`]).
    U8 {
        /// Values per texel (2 or 3).
        channels: u8,
        /// The bytes.
        data: Vec<u8>,
    },
    /// 16-bit words ([`NormalEncoding::Rgb16`], [`NormalEncoding::Rg16`]).
    U16 {
        /// Values per texel (2 or 3).
        channels: u8,
        /// The words.
        data: Vec<u16>,
    },
    /// Signed floats ([`NormalEncoding::Rgba32F`]).
    F32 {
        /// Values per texel (4).
        channels: u8,
        /// The floats.
        data: Vec<f32>,
    },
}

impl EncodedNormals {
    /// Values per texel.
    #[must_use]
    pub fn channels(&self) -> u8 {
        match self {
            EncodedNormals::U8 { channels, .. }
            | EncodedNormals::U16 { channels, .. }
            | EncodedNormals::F32 { channels, .. } => *channels,
        }
    }

    /// The values as `f32`: integers divided by their maximum (so in `[0, 1]`, what an image
    /// writer quantises back exactly), floats as they are.
    #[must_use]
    pub fn to_f32(&self) -> Vec<f32> {
        match self {
            EncodedNormals::U8 { data, .. } => data.iter().map(|&b| f32::from(b) / 255.0).collect(),
            EncodedNormals::U16 { data, .. } => data.iter().map(|&b| f32::from(b) / 65535.0).collect(),
            EncodedNormals::F32 { data, .. } => data.clone(),
        }
    }
}

fn quantise(c: f32, max: f32) -> f32 {
    ((c.clamp(-1.0, 1.0) + 1.0) * 0.5 * max).round()
}

impl NormalMap {
    /// Encodes the normals (see [`NormalEncoding`] for the rounding) under convention `y`.
    #[must_use]
    pub fn encode(&self, encoding: NormalEncoding, y: YConvention) -> EncodedNormals {
        let sy = y.sign();
        let channels = encoding.channels();
        let comps = |n: &Vec3| [n.x, n.y * sy + 0.0, n.z];
        match encoding {
            NormalEncoding::Rgb8 | NormalEncoding::Rg8 => {
                EncodedNormals::U8 { channels, data: self.quantised(channels, |c| quantise(c, 255.0) as u8, &comps) }
            }
            NormalEncoding::Rgb16 | NormalEncoding::Rg16 => {
                EncodedNormals::U16 { channels, data: self.quantised(channels, |c| quantise(c, 65535.0) as u16, &comps) }
            }
            NormalEncoding::Rgba32F => EncodedNormals::F32 {
                channels,
                data: self.normals.iter().flat_map(|n| { let [x, y, z] = comps(n); [x, y, z, 1.0] }).collect(),
            },
        }
    }

    /// The first `channels` components of every normal through `q`, texels side by side on all
    /// threads (into zeroed memory the threads fault in themselves).
    fn quantised<T: Copy + Default + Send + Sync>(
        &self,
        channels: u8,
        q: impl Fn(f32) -> T + Sync,
        comps: &(impl Fn(&Vec3) -> [f32; 3] + Sync),
    ) -> Vec<T> {
        use rayon::prelude::*;
        const TEXELS: usize = 1 << 14;
        let c = usize::from(channels);
        let mut data = vec![T::default(); self.normals.len() * c];
        data.par_chunks_mut(TEXELS * c).zip(self.normals.par_chunks(TEXELS)).for_each(|(out, normals)| {
            for (o, n) in out.chunks_exact_mut(c).zip(normals) {
                for (o, v) in o.iter_mut().zip(comps(n)) {
                    *o = q(v);
                }
            }
        });
        data
    }

    /// Decodes what [`NormalMap::encode`] wrote (or any map in one of those layouts).
    ///
    /// # Errors
    /// As [`NormalMap::from_unorm`] and [`NormalMap::from_signed`].
    pub fn decode(width: u32, height: u32, encoded: &EncodedNormals, y: YConvention) -> Result<Self, NormalError> {
        match encoded {
            EncodedNormals::F32 { channels, data } => Self::from_signed(width, height, *channels, data, y),
            other => Self::from_unorm(width, height, other.channels(), &other.to_f32(), y),
        }
    }

    /// Reads normals stored as values in `[0, 1]` (an 8- or 16-bit image read as `value / max`),
    /// `c = 2 v - 1`. Two channels are `x, y` with `z` rebuilt; with three or four, the fourth
    /// (alpha) is ignored. Every normal is renormalised; `z` below 0 is kept (the map says the
    /// surface overhangs), and a zero vector becomes `(0, 0, 1)`.
    ///
    /// # Errors
    /// [`NormalError::Channels`], [`NormalError::Shape`], [`NormalError::NotFinite`].
    pub fn from_unorm(width: u32, height: u32, channels: u8, data: &[f32], y: YConvention) -> Result<Self, NormalError> {
        Self::from_components(width, height, channels, data, y, |v| 2.0 * v - 1.0)
    }

    /// Reads normals stored as signed components (a float image), as [`NormalMap::from_unorm`]
    /// does otherwise.
    ///
    /// # Errors
    /// As [`NormalMap::from_unorm`].
    pub fn from_signed(width: u32, height: u32, channels: u8, data: &[f32], y: YConvention) -> Result<Self, NormalError> {
        Self::from_components(width, height, channels, data, y, |v| v)
    }

    fn from_components(
        width: u32,
        height: u32,
        channels: u8,
        data: &[f32],
        y: YConvention,
        map: impl Fn(f32) -> f32,
    ) -> Result<Self, NormalError> {
        if !(2..=4).contains(&channels) {
            return Err(NormalError::Channels(channels));
        }
        check_shape(width, height, channels, data.len())?;
        let c = usize::from(channels);
        let sy = y.sign();
        let mut normals = Vec::with_capacity(data.len() / c);
        for (k, t) in data.chunks_exact(c).enumerate() {
            if t.iter().take(3).any(|v| !v.is_finite()) {
                let (i, j) = ((k % width as usize) as u32, (k / width as usize) as u32);
                return Err(NormalError::NotFinite { i, j });
            }
            let (nx, ny) = (map(t[0]), map(t[1]) * sy + 0.0);
            let nz = if c == 2 { (1.0 - nx * nx - ny * ny).max(0.0).sqrt() } else { map(t[2]) };
            normals.push(safe_normalize(Vec3::new(nx, ny, nz)));
        }
        Ok(Self { width, height, normals })
    }
}
