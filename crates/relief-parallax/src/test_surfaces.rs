//! Deterministic test surfaces for scoring the techniques: analytic waves, a procedural brick
//! pattern, tiling value noise and a single-texel spike. Every one is a pure function of its
//! arguments, so a table made today can be made again.

use relief_field::HeightField;
use relief_field::procedural::SplitMix64;

/// Smooth waves: `0.5 + 0.25 sin(4 pi x) cos(6 pi y) + 0.25 sin(2 pi (x + y))` at texel centres
/// `x = (i + 0.5) / n`; tiles seamlessly.
#[must_use]
pub fn waves(n: u32) -> HeightField {
    let n = n.max(1);
    let tau = std::f32::consts::TAU;
    HeightField::from_fn(n, n, |i, j| {
        let (x, y) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
        0.5 + 0.25 * (2.0 * tau * x).sin() * (3.0 * tau * y).cos() + 0.25 * (tau * (x + y)).sin()
    })
    .expect("n >= 1 and finite values")
}

/// Bricks: 4 bricks per row and 8 rows, alternate rows shifted by half a brick; faces at 0.85,
/// one-texel mortar lines at 0.1 and (for bricks of at least 4 texels) a one-texel bevel at 0.5
/// around every face. Tiles when `n`
/// is a multiple of 8.
#[must_use]
pub fn bricks(n: u32) -> HeightField {
    let n = n.max(1);
    let bw = (n / 4).max(1);
    let bh = (n / 8).max(1);
    HeightField::from_fn(n, n, |i, j| {
        let row = j / bh;
        let shift = if row % 2 == 1 { bw / 2 } else { 0 };
        let x = (i + shift) % bw;
        let y = j % bh;
        if x == 0 || y == 0 {
            0.1
        } else if bw > 3 && bh > 3 && (x == 1 || x == bw - 1 || y == 1 || y == bh - 1) {
            0.5
        } else {
            0.85
        }
    })
    .expect("n >= 1 and finite values")
}

/// Tiling value noise: two octaves (an 8x8 and a 16x16 lattice, the second at half weight) of
/// seeded random lattice values with smoothstep interpolation, normalised to `[0, 1]`.
#[must_use]
pub fn noise(n: u32, seed: u64) -> HeightField {
    let n = n.max(1);
    let lattice = |cells: u32, salt: u64| -> Vec<f32> {
        let mut rng = SplitMix64::new(seed ^ salt.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        (0..cells * cells).map(|_| rng.f32()).collect()
    };
    let octave = |vals: &[f32], cells: u32, x: f32, y: f32| -> f32 {
        let (fx, fy) = (x * cells as f32, y * cells as f32);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let (sx, sy) = (tx * tx * (3.0 - 2.0 * tx), ty * ty * (3.0 - 2.0 * ty));
        let at = |a: i64, b: i64| {
            let (a, b) = (a.rem_euclid(i64::from(cells)) as u32, b.rem_euclid(i64::from(cells)) as u32);
            vals[(b * cells + a) as usize]
        };
        let (i, j) = (x0 as i64, y0 as i64);
        let bottom = at(i, j) + (at(i + 1, j) - at(i, j)) * sx;
        let top = at(i, j + 1) + (at(i + 1, j + 1) - at(i, j + 1)) * sx;
        bottom + (top - bottom) * sy
    };
    let (l8, l16) = (lattice(8, 1), lattice(16, 2));
    let mut data = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            data.push(octave(&l8, 8, x, y) + 0.5 * octave(&l16, 16, x, y));
        }
    }
    HeightField::new_normalized(n, n, data).expect("finite values")
}

/// A flat field at 0 with one texel at 1, at `(n / 2, n / 2)`: the thinnest feature there is.
#[must_use]
pub fn spike(n: u32) -> HeightField {
    let n = n.max(1);
    HeightField::from_fn(n, n, |i, j| if i == n / 2 && j == n / 2 { 1.0 } else { 0.0 })
        .expect("n >= 1 and finite values")
}

/// The four test surfaces at size `n`, named.
#[must_use]
pub fn all(n: u32) -> Vec<(&'static str, HeightField)> {
    vec![("waves", waves(n)), ("bricks", bricks(n)), ("noise", noise(n, 7)), ("spike", spike(n))]
}
