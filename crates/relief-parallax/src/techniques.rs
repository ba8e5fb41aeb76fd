//! The map-free techniques: offset, offset limiting and the layered searches. Each is the plain
//! `f32` loop its [`Technique`](crate::Technique) doc states.

use crate::{Estimate, Options, RaySetup, ReferencePlane, Sampler, layer_count, mip_layers};

pub(crate) fn offset(s: &Sampler<'_>, ray: &RaySetup, _options: &Options) -> Estimate {
    let h0 = s.h(ray.origin);
    // start - delta (1 - h0) is o - delta (1 - h0) on the top plane and o + delta h0 on the bottom.
    Estimate { uv: ray.start - ray.delta * (1.0 - h0), height: h0, samples: 1, exhausted: false }
}

pub(crate) fn offset_limited(s: &Sampler<'_>, ray: &RaySetup, options: &Options) -> Estimate {
    let h0 = s.h(ray.origin);
    let exy = glam::Vec2::new(ray.eye.x, ray.eye.y) * ray.amplitude;
    let uv = match options.reference {
        ReferencePlane::Top => ray.origin - exy * (1.0 - h0),
        ReferencePlane::Bottom => ray.origin + exy * h0,
    };
    Estimate { uv, height: h0, samples: 1, exhausted: false }
}

/// The linear search's result: the first layer `i` at or under the surface, with the layer
/// before it.
pub(crate) struct Linear {
    pub i: u32,
    pub t_prev: f32,
    pub g_prev: f32,
    pub t: f32,
    pub g: f32,
    pub samples: u32,
}

pub(crate) fn linear_search(s: &Sampler<'_>, ray: &RaySetup, n: u32) -> Linear {
    let n = n.max(1);
    let mut t = 0.0f32;
    let mut g = 1.0 - s.h(ray.start);
    let mut out = Linear { i: 0, t_prev: 0.0, g_prev: g, t, g, samples: 1 };
    if g <= 0.0 {
        return out;
    }
    let nf = n as f32;
    for i in 1..=n {
        let (tp, gp) = (t, g);
        t = i as f32 / nf;
        g = (1.0 - t) - s.h(ray.at(t));
        out = Linear { i, t_prev: tp, g_prev: gp, t, g, samples: out.samples + 1 };
        if g <= 0.0 {
            break;
        }
    }
    out
}

pub(crate) fn steep(s: &Sampler<'_>, ray: &RaySetup, layers: u32) -> Estimate {
    let lin = linear_search(s, ray, mip_layers(layers.clamp(1, crate::MAX_LAYERS), ray.layer_shift));
    Estimate::at_t(ray, lin.t, lin.samples)
}

pub(crate) fn occlusion(s: &Sampler<'_>, ray: &RaySetup, min: u32, max: u32) -> Estimate {
    let lin = linear_search(s, ray, mip_layers(layer_count(min, max, ray.eye.z), ray.layer_shift));
    if lin.i == 0 {
        return Estimate::at_t(ray, 0.0, lin.samples);
    }
    let t = lin.t_prev + (lin.t - lin.t_prev) * (lin.g_prev / (lin.g_prev - lin.g));
    Estimate::at_t(ray, t, lin.samples)
}

pub(crate) fn relief(s: &Sampler<'_>, ray: &RaySetup, min: u32, max: u32, binary: u32) -> Estimate {
    let lin = linear_search(s, ray, mip_layers(layer_count(min, max, ray.eye.z), ray.layer_shift));
    if lin.i == 0 {
        return Estimate::at_t(ray, 0.0, lin.samples);
    }
    bisect(s, ray, (lin.t_prev, lin.t), binary, lin.samples)
}

/// The binary search of relief mapping and relaxed cone stepping (the shader's `bisect`): at
/// most 64 of `steps` halvings of `[lo, hi]`, `lo` above the surface and `hi` at or below it,
/// each one sample more than the `samples` taken before.
pub(crate) fn bisect(s: &Sampler<'_>, ray: &RaySetup, (mut lo, mut hi): (f32, f32), steps: u32, samples: u32) -> Estimate {
    let mut samples = samples;
    for _ in 0..steps.min(64) {
        let m = 0.5 * (lo + hi);
        samples += 1;
        if (1.0 - m) - s.h(ray.at(m)) <= 0.0 {
            hi = m;
        } else {
            lo = m;
        }
    }
    Estimate::at_t(ray, 0.5 * (lo + hi), samples)
}

pub(crate) fn secant(s: &Sampler<'_>, ray: &RaySetup, min: u32, max: u32, steps: u32) -> Estimate {
    let lin = linear_search(s, ray, mip_layers(layer_count(min, max, ray.eye.z), ray.layer_shift));
    if lin.i == 0 {
        return Estimate::at_t(ray, 0.0, lin.samples);
    }
    let (mut t0, mut g0, mut t1, mut g1) = (lin.t_prev, lin.g_prev, lin.t, lin.g);
    let mut samples = lin.samples;
    for _ in 0..steps.min(64) {
        let m = t0 + (t1 - t0) * (g0 / (g0 - g1));
        samples += 1;
        let gm = (1.0 - m) - s.h(ray.at(m));
        if gm > 0.0 {
            t0 = m;
            g0 = gm;
        } else {
            t1 = m;
            g1 = gm;
        }
    }
    let t = t0 + (t1 - t0) * (g0 / (g0 - g1));
    Estimate::at_t(ray, t, samples)
}
