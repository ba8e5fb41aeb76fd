//! Soft self-shadowing along the light direction, as in Tatarchuk's parallax occlusion mapping
//! and its common GLSL form: march from the hit toward the light and darken by the deepest
//! weighted blocker.
//!
//! # The loop
//!
//! With the light direction `l` normalised (a zero or non-finite `l` is read as `(0, 0, 1)`):
//! * If `l_z <= 0` the light is under the horizon: visibility 0, no sample.
//! * If the hit height `h0 >= 1` nothing can rise above it: visibility 1, no sample.
//! * Otherwise `l_z' = max(l_z, min_view_z)`, `n` layers by the same angle rule as the layered
//!   techniques ([`layer_count`](crate::layer_count)`(min_layers, max_layers, l_z')`),
//!   `dz = (1 - h0) / n`, `duv = amplitude * l_xy / l_z' * dz`. For `i = 1..=n`: one sample
//!   `h_i = h(uv0 + duv * i)` at ray height `z_i = h0 + dz * i`, and the blocker weight
//!   `w_i = (h_i - z_i) * (1 - i / n)` (near blockers weigh more, which softens the shadow).
//! * Visibility `= 1 - clamp(hardness * max(0, max_i w_i), 0, 1)`.

use glam::{Vec2, Vec3};

use crate::{Options, Sampler, layer_count};

/// Parameters of [`Tracer::shadow`](crate::Tracer::shadow). All `Copy`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadowParams {
    /// Layers with the light overhead.
    pub min_layers: u32,
    /// Layers with the light at the horizon.
    pub max_layers: u32,
    /// Gain on the blocker weight: higher is harder and darker.
    pub hardness: f32,
}

impl Default for ShadowParams {
    fn default() -> Self {
        Self { min_layers: 8, max_layers: 32, hardness: 8.0 }
    }
}

/// How much light reaches a hit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Shadow {
    /// 1 = fully lit, 0 = fully shadowed.
    pub visibility: f32,
    /// Texture samples taken.
    pub samples: u32,
}

pub(crate) fn soft_shadow(
    s: &Sampler<'_>,
    amplitude: f32,
    options: &Options,
    uv0: Vec2,
    h0: f32,
    light: Vec3,
    p: ShadowParams,
) -> Shadow {
    let len = light.length();
    let l = if light.is_finite() && len > 0.0 && len.is_finite() { light / len } else { Vec3::Z };
    if l.z <= 0.0 {
        return Shadow { visibility: 0.0, samples: 0 };
    }
    let h0 = if h0.is_finite() { h0.clamp(0.0, 1.0) } else { 1.0 };
    if h0 >= 1.0 {
        return Shadow { visibility: 1.0, samples: 0 };
    }
    let uv0 = if uv0.is_finite() { uv0 } else { Vec2::ZERO };
    let amplitude = if amplitude.is_finite() { amplitude.max(0.0) } else { 0.0 };
    let min_z = if options.min_view_z.is_finite() && options.min_view_z > 0.0 { options.min_view_z.min(1.0) } else { crate::DEFAULT_MIN_VIEW_Z };
    let lz = l.z.max(min_z);
    let n = layer_count(p.min_layers, p.max_layers, lz);
    let nf = n as f32;
    let dz = (1.0 - h0) / nf;
    let duv = Vec2::new(l.x, l.y) * (amplitude / lz * dz);
    let mut worst = 0.0f32;
    for i in 1..=n {
        let fi = i as f32;
        let z = h0 + dz * fi;
        let h = s.h(uv0 + duv * fi);
        worst = worst.max((h - z) * (1.0 - fi / nf));
    }
    let hardness = if p.hardness.is_finite() { p.hardness.max(0.0) } else { 0.0 };
    Shadow { visibility: 1.0 - (hardness * worst).clamp(0.0, 1.0), samples: n }
}
