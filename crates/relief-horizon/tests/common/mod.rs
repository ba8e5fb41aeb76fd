//! Fields and helpers shared by relief-horizon's tests and benchmark.
#![allow(dead_code)]

use relief_field::HeightField;
use relief_field::procedural::SplitMix64;

pub mod validate;

/// A smooth periodic field: a sum of `waves` plane waves with integer frequencies up to
/// `max_freq` cycles per tile (so it tiles seamlessly), normalised to `[0, 1]`.
pub fn waves(w: u32, h: u32, waves: usize, max_freq: u32, seed: u64) -> HeightField {
    let mut rng = SplitMix64::new(seed);
    let params: Vec<(f32, f32, f32, f32)> = (0..waves)
        .map(|_| {
            let fx = (rng.f32() * (2 * max_freq + 1) as f32).floor() - max_freq as f32;
            let fy = (rng.f32() * (2 * max_freq + 1) as f32).floor() - max_freq as f32;
            let fy = if fx == 0.0 && fy == 0.0 { 1.0 } else { fy };
            let amp = 1.0 / (fx * fx + fy * fy).sqrt();
            (fx, fy, rng.f32() * std::f32::consts::TAU, amp)
        })
        .collect();
    let mut data = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        for i in 0..w {
            let (u, v) = ((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            let z: f32 = params
                .iter()
                .map(|&(fx, fy, ph, a)| a * (std::f32::consts::TAU * (fx * u + fy * v) + ph).sin())
                .sum();
            data.push(z);
        }
    }
    HeightField::new_normalized(w, h, data).unwrap()
}

/// White noise heights in `[0, 1]`.
pub fn noise(w: u32, h: u32, seed: u64) -> HeightField {
    let mut rng = SplitMix64::new(seed);
    HeightField::from_fn(w, h, |_, _| rng.f32()).unwrap()
}
