//! CPU twins of the shader's shading, for tests and studies that hold a rendered picture to a
//! CPU one: the sRGB transfer of the colour target and `relief.wgsl`'s Blinn-Phong.

use glam::Vec3;

use crate::Material;

/// The linear-to-sRGB transfer of the render target, to 8 bits (`x` clamped to `[0, 1]`).
#[must_use]
pub fn srgb_encode(x: f32) -> u8 {
    let x = x.clamp(0.0, 1.0);
    let s = if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

/// An sRGB byte to linear, as the sampler of an sRGB texture decodes it.
#[must_use]
pub fn srgb_decode(b: u8) -> f32 {
    let s = f32::from(b) / 255.0;
    if s <= 0.04045 { s / 12.92 } else { ((s + 0.055) / 1.055).powf(2.4) }
}

/// `relief.wgsl`'s Blinn-Phong for one directional light in tangent space, as the sRGB pixel
/// the colour target stores: `albedo * ambient + (albedo * max(n.l, 0) + specular * pow(n.h,
/// shininess)) * light * facing * visibility`, where `facing` fades the light out as it sinks
/// below the polygon (`l.z` from 0.1 to 0).
#[allow(clippy::too_many_arguments)]
#[must_use]
pub fn blinn_phong(m: &Material, albedo: Vec3, ambient: Vec3, n: Vec3, l: Vec3, v: Vec3, light: Vec3, visibility: f32) -> [u8; 4] {
    let l = l.normalize();
    let facing = (l.z * 10.0).clamp(0.0, 1.0);
    let diffuse = n.dot(l).max(0.0);
    let h = (l + v).normalize_or(n);
    let spec = if diffuse > 0.0 { n.dot(h).max(1e-8).powf(m.shininess) } else { 0.0 };
    let c = albedo * ambient + (albedo * diffuse + m.specular * spec) * light * facing * visibility;
    [srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z), 255]
}

/// The horizon map as the GPU holds it in `format`: its mip chain (2x2 means of `sin(alpha)`),
/// every level quantised as the upload quantises it ([`crate::HorizonFormat::quantise`]), level 0
/// first.
#[must_use]
pub fn horizon_levels(map: &relief_horizon::HorizonMap, format: crate::HorizonFormat) -> Vec<relief_horizon::HorizonMap> {
    crate::texels::horizon_mips(map)
        .into_iter()
        .filter_map(|(w, h, v)| {
            let q = v.iter().map(|&s| format.quantise(s)).collect();
            relief_horizon::HorizonMap::from_sin_alpha(w, h, map.directions(), q).ok()
        })
        .collect()
}

/// The sampler's trilinear read of [`horizon_levels`] at `uv` with level of detail `lod` (`log2`
/// of the level-0 texels a pixel spans): bilinear in level `floor(lod)` and the next, blended by
/// the fraction; level 0 alone for `lod <= 0`, the last level past it. Writes one value per
/// direction into `out` (at least that long).
pub fn horizon_sample(levels: &[relief_horizon::HorizonMap], uv: glam::Vec2, edge: relief_field::Edge, lod: f32, out: &mut [f32]) {
    let Some(first) = levels.first() else { return };
    let d = first.directions().count() as usize;
    let last = (levels.len() - 1) as f32;
    let lod = if lod.is_finite() { lod.clamp(0.0, last) } else { 0.0 };
    let l0 = lod.floor();
    let f = lod - l0;
    levels[l0 as usize].sample_bilinear(uv, edge, out);
    if f > 0.0 && (l0 as usize) < levels.len() - 1 {
        let mut next = vec![0f32; d];
        levels[l0 as usize + 1].sample_bilinear(uv, edge, &mut next);
        for (o, n) in out.iter_mut().zip(next) {
            *o += (n - *o) * f;
        }
    }
}
