//! Mip chains of normal maps that keep what averaging loses (Toksvig).

use glam::Vec3;

use crate::{NormalError, NormalMap, check_shape, safe_normalize};

/// One level of a normal map's mip chain.
///
/// `normals` holds the renormalised mean normal of each texel's footprint in level 0; `length`
/// holds the length `|N_a|` of the unnormalised mean, in `(0, 1]`: 1 where all the normals
/// agreed, shorter where the footprint was bumpy. A renderer widens its highlight by that much
/// ([`MipLevel::toksvig_variance`], [`MipLevel::toksvig_factor`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MipLevel {
    /// The renormalised normals of this level.
    pub normals: NormalMap,
    /// `|N_a|` per texel, row-major like the normals.
    pub length: Vec<f32>,
}

impl MipLevel {
    /// A level from its parts, e.g. as a cache read it back: `length` holds one value in `[0, 1]`
    /// per texel of `normals`.
    ///
    /// # Errors
    /// [`NormalError::Shape`] when the lengths do not match the normals' size,
    /// [`NormalError::BadMipLength`] for a value outside `[0, 1]` (or not a number).
    pub fn new(normals: NormalMap, length: Vec<f32>) -> Result<Self, NormalError> {
        check_shape(normals.width, normals.height, 1, length.len())?;
        if let Some((index, &value)) = length.iter().enumerate().find(|(_, v)| !(0.0..=1.0).contains(*v)) {
            return Err(NormalError::BadMipLength { index, value });
        }
        Ok(Self { normals, length })
    }

    /// Toksvig's variance of the normal directions of texel `k`, `σ² = (1 - |N_a|) / |N_a|`.
    ///
    /// # Panics
    /// If `k` is outside the level.
    #[must_use]
    pub fn toksvig_variance(&self, k: usize) -> f32 {
        let a = self.length[k].max(1e-6);
        (1.0 - a) / a
    }

    /// Toksvig's factor for a Blinn-Phong exponent `power` at texel `k`,
    /// `f = |N_a| / (|N_a| + power (1 - |N_a|))`: multiply the exponent by it. 1 where the
    /// footprint was flat.
    ///
    /// # Panics
    /// If `k` is outside the level.
    #[must_use]
    pub fn toksvig_factor(&self, k: usize, power: f32) -> f32 {
        let a = self.length[k].max(1e-6);
        let p = if power.is_finite() { power.max(0.0) } else { 0.0 };
        a / (a + p * (1.0 - a))
    }
}

impl NormalMap {
    /// The mip chain: level 0 is this map (lengths 1), each next level halves each side (rounding
    /// down, never below 1) until `1 x 1`.
    ///
    /// Every texel of level `k + 1` is the float average of the **unnormalised** means of the
    /// level-`k` texels it covers (2 or 3 per axis, so odd sizes lose no texel), each weighted by
    /// the level-0 texels behind it; that equals the mean of all level-0 normals in its footprint.
    /// The mean's length is kept as [`MipLevel::length`], the direction renormalised.
    #[must_use]
    pub fn mip_chain(&self) -> Vec<MipLevel> {
        let mut levels = vec![MipLevel { normals: self.clone(), length: vec![1.0; self.normals.len()] }];
        // Unnormalised means and their weights (level-0 texels summed) of the current level.
        let (mut w, mut h) = (self.width as usize, self.height as usize);
        let mut mean: Vec<Vec3> = self.normals.clone();
        let mut weight: Vec<f32> = vec![1.0; mean.len()];
        while w > 1 || h > 1 {
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let mut next = vec![Vec3::ZERO; nw * nh];
            let mut next_w = vec![0.0f32; nw * nh];
            for j in 0..nh {
                let (y0, y1) = (j * h / nh, (j + 1) * h / nh);
                for i in 0..nw {
                    let (x0, x1) = (i * w / nw, (i + 1) * w / nw);
                    let mut sum = Vec3::ZERO;
                    let mut wsum = 0.0;
                    for y in y0..y1 {
                        for x in x0..x1 {
                            let k = y * w + x;
                            sum += mean[k] * weight[k];
                            wsum += weight[k];
                        }
                    }
                    next[j * nw + i] = sum / wsum;
                    next_w[j * nw + i] = wsum;
                }
            }
            let length: Vec<f32> = next.iter().map(|n| n.length().clamp(0.0, 1.0)).collect();
            let normals = NormalMap {
                width: nw as u32,
                height: nh as u32,
                normals: next.iter().map(|&n| safe_normalize(n)).collect(),
            };
            levels.push(MipLevel { normals, length });
            mean = next;
            weight = next_w;
            (w, h) = (nw, nh);
        }
        levels
    }
}
