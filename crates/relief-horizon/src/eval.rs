//! The shader's CPU twin: plain f32 arithmetic that a WGSL port reproduces step by step.

use glam::Vec3;

/// WGSL's `smoothstep(e0, e1, x)` for `e0 < e1`: `t = clamp((x - e0) / (e1 - e0), 0, 1)`,
/// `t * t * (3 - 2 t)`.
#[inline]
#[must_use]
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The light factor in `[0, 1]` (1 = lit) for one texel's stored `sin(alpha)` values and a light.
///
/// `sin_alpha` holds the `D` values of one texel in direction order (`D = sin_alpha.len()`, 4, 8
/// or 16: the channels of the `D / 4` textures, texture `t` channel `c` = direction `4 t + c`);
/// `light` points from the surface toward the light in tangent space (`+x = +u`, `+y = +v`,
/// `+z` out), any length. `softness` is the half-width of the penumbra band in units of
/// `sin(elevation)`; 0 gives a hard shadow.
///
/// The exact steps, in f32 (a WGSL port does the same, in this order):
///
/// 1. `m = max(|l.x|, |l.y|, |l.z|)`. If `m` is not finite or not above 0, return 1 (no light
///    direction, no shadow). Otherwise `l = l / m` and `lz = l.z / length(l)`, the sine of the
///    light's elevation above the tangent plane.
/// 2. `s = atan2(l.y, l.x) * (D / (2 pi))`, the azimuth in units of the direction spacing, in
///    `(-D/2, D/2]`; when `l.x == 0` and `l.y == 0` (light straight overhead) `s = 0`.
/// 3. `f0 = floor(s)`, `f = s - f0`, `k0 = f0 mod D` (Euclidean, so in `0..D`),
///    `k1 = (k0 + 1) mod D`, and `hs = h[k0] + (h[k1] - h[k0]) * f`: the lecture's lerp between
///    the two nearest stored directions.
/// 4. A NaN or negative `softness` counts as 0. With `softness > 0` the factor is
///    `smoothstep(hs - softness, hs + softness, lz)` (see [`smoothstep`]); with 0 it is
///    `lz >= hs ? 1 : 0`.
///
/// The texel values themselves come from `textureLoad` at the texel (see
/// [`HorizonMap::fetch`](crate::HorizonMap::fetch)) or from a linear sampler at the fragment's UV
/// (see [`HorizonMap::sample_bilinear`](crate::HorizonMap::sample_bilinear)); the formula above is
/// applied after the fetch. An empty slice returns 1.
#[must_use]
pub fn shadow(sin_alpha: &[f32], light: Vec3, softness: f32) -> f32 {
    let d = sin_alpha.len();
    if d == 0 {
        return 1.0;
    }
    let m = light.x.abs().max(light.y.abs()).max(light.z.abs());
    if !m.is_finite() || m <= 0.0 {
        return 1.0;
    }
    let l = light / m;
    let lz = l.z / l.length();
    let s = if l.x == 0.0 && l.y == 0.0 {
        0.0
    } else {
        l.y.atan2(l.x) * (d as f32 / std::f32::consts::TAU)
    };
    let f0 = s.floor();
    let f = s - f0;
    let k0 = (f0 as i64).rem_euclid(d as i64) as usize;
    let k1 = (k0 + 1) % d;
    let hs = sin_alpha[k0] + (sin_alpha[k1] - sin_alpha[k0]) * f;
    let k = if softness > 0.0 { softness } else { 0.0 };
    if k > 0.0 {
        smoothstep(hs - k, hs + k, lz)
    } else if lz >= hs {
        1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lerps_between_the_two_nearest_directions() {
        // Eight directions; only 45° has a horizon.
        let mut h = [0.0f32; 8];
        h[1] = 0.5;
        // Light at azimuth 22.5° sees the mean of 0° and 45°: 0.25.
        let az = 22.5f32.to_radians();
        let just_above = Vec3::new(az.cos(), az.sin(), 0.0).normalize() * 0.96 + Vec3::Z * 0.27;
        let below = Vec3::new(az.cos() * 0.98, az.sin() * 0.98, 0.2);
        assert_eq!(shadow(&h, just_above, 0.0), 1.0);
        assert_eq!(shadow(&h, below, 0.0), 0.0);
        // From the opposite side there is no horizon at all.
        assert_eq!(shadow(&h, Vec3::new(-1.0, -0.4, 0.01), 0.0), 1.0);
        // Just below 360° wraps onto direction 7 and 0.
        h[7] = 0.8;
        assert_eq!(shadow(&h, Vec3::new(1.0, -1e-3, 0.3), 0.0), 1.0);
        assert_eq!(shadow(&h, Vec3::new(1.0, -0.41, 0.3), 0.0), 0.0);
    }

    #[test]
    fn softness_is_a_symmetric_smoothstep() {
        let h = [0.3f32; 4];
        let at = |lz: f32| shadow(&h, Vec3::new((1.0 - lz * lz).sqrt(), 0.0, lz), 0.1);
        assert!((at(0.3) - 0.5).abs() < 1e-3);
        assert_eq!(at(0.45), 1.0);
        assert_eq!(at(0.15), 0.0);
        assert!(at(0.25) < at(0.35));
        assert_eq!(shadow(&h, Vec3::new(1.0, 0.0, 0.5), f32::NAN), 1.0);
        assert_eq!(shadow(&h, Vec3::new(1.0, 0.0, 0.3), f32::NAN), 0.0);
    }

    #[test]
    fn degenerate_lights_never_give_nan() {
        let h = [0.2f32; 16];
        for l in [
            Vec3::ZERO,
            Vec3::splat(f32::NAN),
            Vec3::new(f32::INFINITY, 0.0, 1.0),
            Vec3::new(1e38, 1e38, 1e38),
            Vec3::new(1e-40, 0.0, 0.0),
            Vec3::Z,
            -Vec3::Z,
        ] {
            for soft in [0.0, 0.05, 1e30, -1.0] {
                let v = shadow(&h, l, soft);
                assert!((0.0..=1.0).contains(&v), "{l:?} {soft} -> {v}");
            }
        }
        assert_eq!(shadow(&h, Vec3::Z, 0.0), 1.0);
        assert_eq!(shadow(&h, -Vec3::Z, 0.0), 0.0);
        assert_eq!(shadow(&h, Vec3::new(1e38, 1e38, 1e38), 0.0), 1.0);
        assert_eq!(shadow(&[], Vec3::X, 0.0), 1.0);
    }
}
