//! Procedural height fields: surfaces that need no file.
//!
//! Every generator here is a pure function of its parameters and a seed: the same parameters give
//! the same heights, bit for bit, on every machine and every run (the randomness is a small
//! integer hash written here, not a library generator whose stream could change). All of them are
//! defined in UV space (see the crate docs), evaluated at texel centres, and **tile**: with integer
//! repeat counts the field's column `width` continues column 0, so they are meant to be read with
//! [`Edge::Wrap`](crate::Edge::Wrap).
//!
//! | generator | what it is |
//! |---|---|
//! | [`Bricks`] | running-bond bricks with recessed mortar, bevelled edges and per-brick height jitter |
//! | [`Noise`] | tiling value noise summed over octaves (fBm) |
//! | [`Rocks`] | tiling cellular (Worley) stones with cracks between them, roughened by fBm |
//! | [`Bumps`] | a grid of smooth round bumps: the lecture's bumpy sphere |
//! | [`Waves`] | sine waves, `sin * sin` or a sum, with integer frequencies |
//!
//! The hash is SplitMix64's; [`SplitMix64`] is the same hash as a seeded stream, for whoever needs
//! random samples that never change (the workspace's tests, benchmarks and trade study draw theirs
//! from it).
//!
//! Parameters outside their documented range are clamped into it (a NaN becomes the default), so
//! a generator never returns NaN, infinity or a value outside `[0, 1]`; the only error is a zero
//! size.
//!
//! ```
//! use relief_field::procedural::{Bricks, Generator};
//!
//! let bricks = Bricks { columns: 4, rows: 8, ..Bricks::default() };
//! let field = Generator::Bricks(bricks).generate(128, 128).unwrap();
//! assert_eq!(field.size(), (128, 128));
//! // Deterministic: a second run gives the same heights.
//! assert_eq!(field, Generator::Bricks(bricks).generate(128, 128).unwrap());
//! ```

use crate::{FieldError, HeightField};

use std::f32::consts::TAU;

/// SplitMix64's increment (the golden ratio in 64 bits).
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's step and finaliser: a well-mixed 64-bit hash of `z` (the generator's output for
/// the state `z`).
#[inline]
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(GOLDEN_GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The top 24 bits of `h` as a float in `[0, 1)`: every value exact in `f32`.
#[inline]
fn unit_f32(h: u64) -> f32 {
    (h >> 40) as f32 / (1u64 << 24) as f32
}

/// A hash of a lattice point and a seed, as a float in `[0, 1)`.
#[inline]
fn lattice(x: u32, y: u32, seed: u64, salt: u64) -> f32 {
    unit_f32(mix(seed ^ mix((u64::from(x) << 32 | u64::from(y)) ^ salt.wrapping_mul(0xA24B_AED4_963E_E407))))
}

/// SplitMix64 (Steele, Lea and Flood 2014): a small seeded generator whose stream is fixed by its
/// definition, so random samples (test inputs, study samples, lattice values) are the same on
/// every machine and in every version. Not for cryptography.
///
/// ```
/// use relief_field::procedural::SplitMix64;
///
/// let mut rng = SplitMix64::new(0);
/// // The reference implementation's first output for seed 0.
/// assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
/// let x = rng.f32();
/// assert!((0.0..1.0).contains(&x));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose first output is the hash of `seed + gamma`.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let z = self.state;
        self.state = z.wrapping_add(GOLDEN_GAMMA);
        mix(z)
    }

    /// A uniform float in `[0, 1)`: the top 24 bits of [`next_u64`](Self::next_u64), so every
    /// value is a multiple of `2^-24`.
    pub fn f32(&mut self) -> f32 {
        unit_f32(self.next_u64())
    }
}

/// A finite float inside `[lo, hi]`, or `default` when `v` is NaN.
#[inline]
fn sane(v: f32, lo: f32, hi: f32, default: f32) -> f32 {
    if v.is_nan() { default } else { v.clamp(lo, hi) }
}

#[inline]
fn smoothstep(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Evaluates `f(u, v)` at every texel centre.
fn sample(width: u32, height: u32, f: impl Fn(f32, f32) -> f32) -> Result<HeightField, FieldError> {
    let (w, h) = (width as f32, height as f32);
    HeightField::from_fn(width, height, |i, j| {
        f((i as f32 + 0.5) / w, (j as f32 + 0.5) / h)
    })
}

/// Any of the generators, so that a scene can name one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Generator {
    /// [`Bricks`].
    Bricks(Bricks),
    /// [`Noise`].
    Noise(Noise),
    /// [`Rocks`].
    Rocks(Rocks),
    /// [`Bumps`].
    Bumps(Bumps),
    /// [`Waves`].
    Waves(Waves),
}

impl Generator {
    /// A `width` x `height` field of this generator.
    ///
    /// # Errors
    /// [`FieldError::ZeroSize`] when either size is zero.
    pub fn generate(&self, width: u32, height: u32) -> Result<HeightField, FieldError> {
        match self {
            Generator::Bricks(g) => g.generate(width, height),
            Generator::Noise(g) => g.generate(width, height),
            Generator::Rocks(g) => g.generate(width, height),
            Generator::Bumps(g) => g.generate(width, height),
            Generator::Waves(g) => g.generate(width, height),
        }
    }

    /// The generator's name as a scene file writes it (`"bricks"`, `"noise"`, ...).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Generator::Bricks(_) => "bricks",
            Generator::Noise(_) => "noise",
            Generator::Rocks(_) => "rocks",
            Generator::Bumps(_) => "bumps",
            Generator::Waves(_) => "waves",
        }
    }
}

/// Running-bond bricks: `columns` bricks across and `rows` courses up the texture, every other
/// course shifted by half a brick, separated by mortar joints sunk below the brick faces.
///
/// Heights: a brick face is at `1 - jitter * r` (with `r` a per-brick random number in `[0, 1)`),
/// the mortar at `1 - mortar_depth`; across the bevel the height rises smoothly (smoothstep) from
/// the mortar to the face. Tiles when `rows` is even (odd counts still work, with a seam at the
/// top and bottom edge where the offset courses meet).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bricks {
    /// Bricks per course, along `u`. At least 1.
    pub columns: u32,
    /// Courses, along `v`. At least 1; even for a seamless tile.
    pub rows: u32,
    /// Width of a mortar joint as a fraction of a course's height, in `[0, 1]`.
    pub mortar: f32,
    /// How far the mortar lies below the brick faces, in height units, in `[0, 1]`.
    pub mortar_depth: f32,
    /// Width of the bevel from the mortar up to the face, as a fraction of a course's height, in
    /// `[0, 1]`. 0 gives vertical brick sides.
    pub bevel: f32,
    /// Largest random lowering of a brick face, in height units, in `[0, 1]`.
    pub jitter: f32,
    /// Seed of the per-brick jitter.
    pub seed: u64,
}

impl Default for Bricks {
    fn default() -> Self {
        Self {
            columns: 4,
            rows: 8,
            mortar: 0.1,
            mortar_depth: 0.6,
            bevel: 0.1,
            jitter: 0.1,
            seed: 0,
        }
    }
}

impl Bricks {
    /// A `width` x `height` field of these bricks.
    ///
    /// # Errors
    /// [`FieldError::ZeroSize`] when either size is zero.
    pub fn generate(&self, width: u32, height: u32) -> Result<HeightField, FieldError> {
        let d = Bricks::default();
        let columns = self.columns.max(1);
        let rows = self.rows.max(1);
        let mortar = sane(self.mortar, 0.0, 1.0, d.mortar);
        let depth = sane(self.mortar_depth, 0.0, 1.0, d.mortar_depth);
        let bevel = sane(self.bevel, 0.0, 1.0, d.bevel);
        let jitter = sane(self.jitter, 0.0, 1.0, d.jitter);
        let seed = self.seed;
        // Distances are measured in units of one course's height, so that joints are equally
        // wide along u and v whatever the brick count.
        let aspect = rows as f32 / columns as f32; // brick length in course heights
        sample(width, height, |u, v| {
            let y = v * rows as f32;
            let row = (y.floor() as i64).clamp(0, i64::from(rows) - 1) as u32;
            let shift = if row % 2 == 1 { 0.5 } else { 0.0 };
            let x = u * columns as f32 + shift;
            let col = x.floor();
            let fx = x - col;
            let fy = y - y.floor();
            let col = (col as i64).rem_euclid(i64::from(columns)) as u32;
            let dx = fx.min(1.0 - fx) * aspect;
            let dy = fy.min(1.0 - fy);
            let edge = dx.min(dy); // distance to the nearest joint centre line
            let face = 1.0 - jitter * lattice(col, row, seed, 1);
            let floor = 1.0 - depth;
            let inner = edge - mortar * 0.5;
            if inner <= 0.0 {
                floor.min(face)
            } else if bevel <= 0.0 {
                face
            } else {
                let t = smoothstep(inner / bevel);
                floor + (face - floor) * t
            }
        })
    }
}

/// Tiling value noise summed over octaves (fractional Brownian motion).
///
/// Octave `k` is value noise on a lattice of `frequency * 2^k` cells across the texture, with
/// random values at the lattice points (hashed from the seed) joined by quintic interpolation; its
/// weight is `gain^k`. The sum is rescaled so that its smallest and largest value become 0 and 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise {
    /// Lattice cells across the texture in the first octave. At least 1.
    pub frequency: u32,
    /// Number of octaves, 1 to 16.
    pub octaves: u32,
    /// Weight ratio between successive octaves, in `[0, 1]` (0.5 is classic fBm).
    pub gain: f32,
    /// Seed of the lattice values.
    pub seed: u64,
}

impl Default for Noise {
    fn default() -> Self {
        Self {
            frequency: 4,
            octaves: 5,
            gain: 0.5,
            seed: 0,
        }
    }
}

/// One octave of tiling value noise at `(u, v)` with `cells` lattice cells across, in `[0, 1]`.
fn value_noise(u: f32, v: f32, cells: u32, seed: u64, octave: u64) -> f32 {
    let x = u * cells as f32;
    let y = v * cells as f32;
    let (x0, y0) = (x.floor(), y.floor());
    let fade = |t: f32| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let (tx, ty) = (fade(x - x0), fade(y - y0));
    let n = i64::from(cells);
    let ix = (x0 as i64).rem_euclid(n) as u32;
    let iy = (y0 as i64).rem_euclid(n) as u32;
    let ix1 = (ix + 1) % cells;
    let iy1 = (iy + 1) % cells;
    let a = lattice(ix, iy, seed, octave);
    let b = lattice(ix1, iy, seed, octave);
    let c = lattice(ix, iy1, seed, octave);
    let d = lattice(ix1, iy1, seed, octave);
    let ab = a + (b - a) * tx;
    let cd = c + (d - c) * tx;
    ab + (cd - ab) * ty
}

fn fbm(u: f32, v: f32, frequency: u32, octaves: u32, gain: f32, seed: u64) -> f32 {
    let mut sum = 0.0;
    let mut weight = 1.0;
    let mut total = 0.0;
    let mut cells = frequency;
    for k in 0..octaves {
        sum += weight * value_noise(u, v, cells, seed, 16 + u64::from(k));
        total += weight;
        weight *= gain;
        cells = cells.saturating_mul(2).min(1 << 20);
    }
    if total > 0.0 { sum / total } else { 0.0 }
}

impl Noise {
    /// A `width` x `height` field of this noise.
    ///
    /// # Errors
    /// [`FieldError::ZeroSize`] when either size is zero.
    pub fn generate(&self, width: u32, height: u32) -> Result<HeightField, FieldError> {
        let d = Noise::default();
        let frequency = self.frequency.clamp(1, 1 << 16);
        let octaves = self.octaves.clamp(1, 16);
        let gain = sane(self.gain, 0.0, 1.0, d.gain);
        let seed = self.seed;
        let raw = sample(width, height, |u, v| fbm(u, v, frequency, octaves, gain, seed))?;
        HeightField::new_normalized(width, height, raw.into_vec())
    }
}

/// Tiling cellular stones: a jittered grid of `cells` x `cells` feature points, each the centre
/// of a stone (Worley noise). A stone's height rises with the distance to the crack between it and
/// its nearest neighbour (`F2 - F1`), capped to a rounded top, lowered by a per-stone random
/// amount, and roughened with fBm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rocks {
    /// Stones across the texture (and up it). At least 1.
    pub cells: u32,
    /// How wide the rounded shoulder of a stone is, as a fraction of a cell, in `(0, 1]`.
    pub roundness: f32,
    /// Largest random lowering of a stone, in height units, in `[0, 1]`.
    pub jitter: f32,
    /// Weight of the fBm roughness added on top, in `[0, 1]`.
    pub roughness: f32,
    /// Seed of the feature points, stone heights and roughness.
    pub seed: u64,
}

impl Default for Rocks {
    fn default() -> Self {
        Self {
            cells: 6,
            roundness: 0.35,
            jitter: 0.3,
            roughness: 0.15,
            seed: 0,
        }
    }
}

impl Rocks {
    /// A `width` x `height` field of these stones.
    ///
    /// # Errors
    /// [`FieldError::ZeroSize`] when either size is zero.
    pub fn generate(&self, width: u32, height: u32) -> Result<HeightField, FieldError> {
        let d = Rocks::default();
        let cells = self.cells.clamp(1, 1 << 12);
        let roundness = sane(self.roundness, 1e-3, 1.0, d.roundness);
        let jitter = sane(self.jitter, 0.0, 1.0, d.jitter);
        let roughness = sane(self.roughness, 0.0, 1.0, d.roughness);
        let seed = self.seed;
        let n = cells as f32;
        let raw = sample(width, height, |u, v| {
            let (x, y) = (u * n, v * n);
            let (cx, cy) = (x.floor() as i64, y.floor() as i64);
            let (mut f1, mut f2, mut owner) = (f32::INFINITY, f32::INFINITY, (0u32, 0u32));
            for oy in -1..=1 {
                for ox in -1..=1 {
                    let gx = (cx + ox).rem_euclid(i64::from(cells)) as u32;
                    let gy = (cy + oy).rem_euclid(i64::from(cells)) as u32;
                    let px = (cx + ox) as f32 + 0.1 + 0.8 * lattice(gx, gy, seed, 2);
                    let py = (cy + oy) as f32 + 0.1 + 0.8 * lattice(gx, gy, seed, 3);
                    let dist = ((px - x).powi(2) + (py - y).powi(2)).sqrt();
                    if dist < f1 {
                        f2 = f1;
                        f1 = dist;
                        owner = (gx, gy);
                    } else if dist < f2 {
                        f2 = dist;
                    }
                }
            }
            let crack = ((f2 - f1) / roundness).min(1.0);
            // A quarter-circle shoulder: steep at the crack, flat on top.
            let dome = (1.0 - (1.0 - crack).powi(2)).max(0.0).sqrt();
            let top = 1.0 - jitter * lattice(owner.0, owner.1, seed, 4);
            let detail = fbm(u, v, cells * 4, 4, 0.5, seed ^ 0x5EED);
            dome * top * (1.0 - roughness) + roughness * detail * dome
        })?;
        HeightField::new_normalized(width, height, raw.into_vec())
    }
}

/// A grid of smooth round bumps, `columns` x `rows` of them, one per cell: the lecture's bumpy
/// sphere, whose texture is a field of bumps.
///
/// Each bump is `0.5 + 0.5 cos(pi r / radius)` inside `radius` (measured in cells, so bumps are
/// round when cells are square in UV) and 0 outside; its centre is moved off the cell centre by up
/// to `jitter` of the free space, from the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bumps {
    /// Bumps along `u`. At least 1.
    pub columns: u32,
    /// Bumps along `v`. At least 1.
    pub rows: u32,
    /// Bump radius as a fraction of a cell, in `(0, 0.5]` (0.5 makes neighbours touch).
    pub radius: f32,
    /// How far a bump may wander from its cell centre, as a fraction of the free space, `[0, 1]`.
    pub jitter: f32,
    /// Seed of the jitter.
    pub seed: u64,
}

impl Default for Bumps {
    fn default() -> Self {
        Self {
            columns: 8,
            rows: 8,
            radius: 0.4,
            jitter: 0.0,
            seed: 0,
        }
    }
}

impl Bumps {
    /// A `width` x `height` field of these bumps.
    ///
    /// # Errors
    /// [`FieldError::ZeroSize`] when either size is zero.
    pub fn generate(&self, width: u32, height: u32) -> Result<HeightField, FieldError> {
        let d = Bumps::default();
        let columns = self.columns.clamp(1, 1 << 16);
        let rows = self.rows.clamp(1, 1 << 16);
        let radius = sane(self.radius, 1e-3, 0.5, d.radius);
        let jitter = sane(self.jitter, 0.0, 1.0, d.jitter);
        let free = 0.5 - radius;
        let seed = self.seed;
        sample(width, height, |u, v| {
            let (x, y) = (u * columns as f32, v * rows as f32);
            let (ci, cj) = (x.floor(), y.floor());
            let (gi, gj) = (
                (ci as i64).rem_euclid(i64::from(columns)) as u32,
                (cj as i64).rem_euclid(i64::from(rows)) as u32,
            );
            let ox = (lattice(gi, gj, seed, 5) * 2.0 - 1.0) * free * jitter;
            let oy = (lattice(gi, gj, seed, 6) * 2.0 - 1.0) * free * jitter;
            let dx = x - ci - 0.5 - ox;
            let dy = y - cj - 0.5 - oy;
            let r = (dx * dx + dy * dy).sqrt();
            if r >= radius {
                0.0
            } else {
                0.5 + 0.5 * (std::f32::consts::PI * r / radius).cos()
            }
        })
    }
}

/// How [`Waves`] combines its two directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WaveShape {
    /// `0.5 + 0.5 sin(2 pi f_u u) sin(2 pi f_v v)`: an egg-crate of bumps and dips (0 along `v`
    /// gives a flat field of 0.5).
    #[default]
    Product,
    /// `0.5 + 0.25 (sin(2 pi f_u u) + sin(2 pi f_v v))`: crossing ridges; one frequency 0 gives
    /// parallel waves.
    Sum,
}

/// Sine waves with integer frequencies (so they tile), the analytic test surface.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Waves {
    /// Periods across the texture along `u`.
    pub frequency_u: u32,
    /// Periods up the texture along `v`.
    pub frequency_v: u32,
    /// How the two directions combine.
    pub shape: WaveShape,
}

impl Waves {
    /// A `width` x `height` field of these waves.
    ///
    /// # Errors
    /// [`FieldError::ZeroSize`] when either size is zero.
    pub fn generate(&self, width: u32, height: u32) -> Result<HeightField, FieldError> {
        let fu = self.frequency_u.min(1 << 20) as f32;
        let fv = self.frequency_v.min(1 << 20) as f32;
        let shape = self.shape;
        sample(width, height, |u, v| {
            // f64 phases: large frequencies times u would lose the period in f32.
            let a = (f64::from(TAU) * f64::from(fu) * f64::from(u)).sin() as f32;
            let b = (f64::from(TAU) * f64::from(fv) * f64::from(v)).sin() as f32;
            match shape {
                WaveShape::Product => 0.5 + 0.5 * a * b,
                WaveShape::Sum => 0.5 + 0.25 * (a + b),
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Edge;

    fn all() -> Vec<Generator> {
        vec![
            Generator::Bricks(Bricks::default()),
            Generator::Noise(Noise::default()),
            Generator::Rocks(Rocks::default()),
            Generator::Bumps(Bumps {
                jitter: 0.5,
                seed: 3,
                ..Bumps::default()
            }),
            Generator::Waves(Waves {
                frequency_u: 3,
                frequency_v: 2,
                shape: WaveShape::Product,
            }),
            Generator::Waves(Waves {
                frequency_u: 3,
                frequency_v: 0,
                shape: WaveShape::Sum,
            }),
        ]
    }

    #[test]
    fn splitmix64_is_the_reference_stream() {
        // Vigna's splitmix64.c from seed 0, and from the trade study's seed: the stream the
        // workspace's samples were drawn from before this type existed.
        let three = |seed| {
            let mut rng = SplitMix64::new(seed);
            [rng.next_u64(), rng.next_u64(), rng.next_u64()]
        };
        assert_eq!(three(0), [0xE220_A839_7B1D_CDAF, 0x6E78_9E6A_A1B9_65F4, 0x06C4_5D18_8009_454F]);
        assert_eq!(three(0x7EAD_E5EE_D), [0x4A2C_3EF7_E8E0_B64C, 0x1B82_69E4_3F4C_161E, 0xEA80_C0A6_FA0F_E17D]);
        let mut rng = SplitMix64::new(0);
        assert_eq!(rng.f32(), (0xE220_A839_7B1D_CDAFu64 >> 40) as f32 / 16_777_216.0);
        assert!((0..1000).all(|_| (0.0..1.0).contains(&rng.f32())));
    }

    #[test]
    fn deterministic_bounded_and_not_flat() {
        for g in all() {
            let a = g.generate(64, 48).unwrap();
            let b = g.generate(64, 48).unwrap();
            assert_eq!(a, b, "{}", g.name());
            let (lo, hi) = a.min_max();
            assert!(lo >= 0.0 && hi <= 1.0, "{}", g.name());
            assert!(hi - lo > 0.3, "{} spans only {lo}..{hi}", g.name());
        }
    }

    #[test]
    fn seeds_change_random_generators_only() {
        let n0 = Noise::default().generate(32, 32).unwrap();
        let n1 = Noise {
            seed: 1,
            ..Noise::default()
        }
        .generate(32, 32)
        .unwrap();
        assert_ne!(n0, n1);
        let r0 = Rocks::default().generate(32, 32).unwrap();
        let r1 = Rocks {
            seed: 9,
            ..Rocks::default()
        }
        .generate(32, 32)
        .unwrap();
        assert_ne!(r0, r1);
    }

    /// With Wrap, the jump from the last column to the first is no larger than a jump inside.
    #[test]
    fn generators_tile() {
        for g in all() {
            let f = g.generate(64, 64).unwrap();
            let inner = (0..64)
                .flat_map(|j| (0..63).map(move |i| (i, j)))
                .map(|(i, j)| (f.texel(i + 1, j, Edge::Wrap) - f.texel(i, j, Edge::Wrap)).abs())
                .fold(0.0f32, f32::max);
            for j in 0..64 {
                let seam = (f.texel(64, j, Edge::Wrap) - f.texel(63, j, Edge::Wrap)).abs();
                assert!(seam <= inner + 1e-5, "{} u-seam {seam} > {inner}", g.name());
            }
            let inner_v = (0..63)
                .flat_map(|j| (0..64).map(move |i| (i, j)))
                .map(|(i, j)| (f.texel(i, j + 1, Edge::Wrap) - f.texel(i, j, Edge::Wrap)).abs())
                .fold(0.0f32, f32::max);
            for i in 0..64 {
                let seam = (f.texel(i, 64, Edge::Wrap) - f.texel(i, 63, Edge::Wrap)).abs();
                assert!(seam <= inner_v + 1e-5, "{} v-seam {seam} > {inner_v}", g.name());
            }
        }
    }

    #[test]
    fn bricks_have_faces_and_mortar() {
        let b = Bricks {
            columns: 2,
            rows: 2,
            mortar: 0.2,
            mortar_depth: 0.5,
            bevel: 0.0,
            jitter: 0.0,
            seed: 0,
        };
        let f = b.generate(64, 64).unwrap();
        // Centre of the bottom-left brick: a face at 1.
        assert_eq!(f.get(16, 16), Some(1.0));
        // On the horizontal joint between the courses (v = 0.5): mortar at 1 - depth.
        assert_eq!(f.get(10, 32), Some(0.5));
        // The second course is shifted by half a brick: u = 0.5 is a face there, a joint below.
        assert_eq!(f.get(32, 48), Some(1.0));
        assert_eq!(f.get(0, 16), Some(0.5));
    }

    #[test]
    fn bumps_peak_at_cell_centres() {
        let f = Bumps {
            columns: 2,
            rows: 2,
            radius: 0.4,
            jitter: 0.0,
            seed: 0,
        }
        .generate(40, 40)
        .unwrap();
        // Texel centres nearest the cell centre (u = 0.25) reach close to 1; cell corners are 0.
        assert!(f.get(9, 9).unwrap() > 0.95);
        assert_eq!(f.get(0, 0), Some(0.0));
        assert_eq!(f.get(20, 20), Some(0.0));
    }

    #[test]
    fn waves_match_their_formula() {
        let w = Waves {
            frequency_u: 1,
            frequency_v: 1,
            shape: WaveShape::Product,
        };
        let f = w.generate(4, 4).unwrap();
        // Texel (0, 0) at uv (1/8, 1/8): 0.5 + 0.5 sin(pi/4)^2 = 0.75.
        assert!((f.get(0, 0).unwrap() - 0.75).abs() < 1e-6);
    }

    #[test]
    fn extremes_give_finite_fields() {
        let nasty = [
            Generator::Bricks(Bricks {
                columns: 0,
                rows: 0,
                mortar: f32::NAN,
                mortar_depth: 9.0,
                bevel: -1.0,
                jitter: f32::INFINITY,
                seed: u64::MAX,
            }),
            Generator::Noise(Noise {
                frequency: 0,
                octaves: 1000,
                gain: f32::NAN,
                seed: 1,
            }),
            Generator::Rocks(Rocks {
                cells: 0,
                roundness: 0.0,
                jitter: f32::NAN,
                roughness: 7.0,
                seed: 2,
            }),
            Generator::Bumps(Bumps {
                columns: 0,
                rows: u32::MAX,
                radius: f32::NAN,
                jitter: -3.0,
                seed: 0,
            }),
            Generator::Waves(Waves {
                frequency_u: u32::MAX,
                frequency_v: u32::MAX,
                shape: WaveShape::Sum,
            }),
        ];
        for g in nasty {
            for (w, h) in [(1, 1), (1, 7), (5, 1), (33, 17)] {
                let f = g.generate(w, h).unwrap();
                assert!(
                    f.as_slice()
                        .iter()
                        .all(|h| h.is_finite() && (0.0..=1.0).contains(h)),
                    "{}",
                    g.name()
                );
            }
            assert!(matches!(g.generate(0, 4), Err(FieldError::ZeroSize { .. })));
        }
    }
}
