//! Fields and helpers shared by relief-horizon's tests and benchmark.
#![allow(dead_code)]

use relief_field::HeightField;

pub mod validate;

/// SplitMix64: deterministic numbers without a dependency.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A smooth periodic field: a sum of `waves` plane waves with integer frequencies up to
/// `max_freq` cycles per tile (so it tiles seamlessly), normalised to `[0, 1]`.
pub fn waves(w: u32, h: u32, waves: usize, max_freq: u32, seed: u64) -> HeightField {
    let mut rng = Rng(seed);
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
    let mut rng = Rng(seed);
    HeightField::from_fn(w, h, |_, _| rng.f32()).unwrap()
}
