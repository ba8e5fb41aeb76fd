//! CPU twins of the shader's shading, for tests and studies that hold a rendered picture to a
//! CPU one: the sRGB transfer of the colour target, `relief.wgsl`'s Blinn-Phong, and the pixel's
//! tangent frame (mikktspace.h's pixel-shader recipe, [`pixel_frame`] and [`synced_normal`]).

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

/// The tangent frame of one pixel, as `relief.wgsl`'s `pixel_frame` builds it from the
/// interpolated vertex normal and tangent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelFrame {
    /// What mikktspace.h's recipe multiplies `nt.x` by: the interpolated, unnormalised tangent
    /// `vT` (or [`PixelFrame::ortho_tangent`] where the frame is degenerate).
    pub t: Vec3,
    /// `vB = sign * cross(vN, vT)`, rebuilt per pixel (or [`PixelFrame::ortho_bitangent`]).
    pub b: Vec3,
    /// The interpolated, unnormalised normal `vN` (or [`PixelFrame::ortho_normal`]).
    pub n: Vec3,
    /// The orthonormal frame the parallax techniques, horizon maps and lights use: the part of
    /// `vT` across `vN`, normalised (made up across the normal where there is none).
    pub ortho_tangent: Vec3,
    /// `sign * cross(ortho_normal, ortho_tangent)`: along `vB`.
    pub ortho_bitangent: Vec3,
    /// `vN` normalised (`+Z` where it is zero).
    pub ortho_normal: Vec3,
    /// Whether `t, b, n` are the interpolated vectors (`false`: the orthonormal fallback, for a
    /// zero or out-of-range `vN` or `vT`, or a `vT` within 1e-4 (its sine) of `vN`).
    pub synced: bool,
}

/// A normalisation that cannot overflow (the largest component is divided out first), or
/// `fallback` for a zero or non-finite vector; the shader's `unit`.
fn unit(v: Vec3, fallback: Vec3) -> Vec3 {
    let m = v.abs().max_element();
    if !(m > 1e-20 && m <= f32::MAX) {
        return fallback;
    }
    let u = v / m;
    u / u.length()
}

/// `relief.wgsl`'s `pixel_frame`: the frame of a pixel whose interpolated vertex normal is `vn`,
/// tangent `vt` and tangent sign `w` (negative: -1, else +1; the model's handedness already
/// applied), neither normalised, after mikktspace.h's header comment: the recipe uses `vT`, `vN`
/// and `vB = sign * cross(vN, vT)` as they are. Never NaN for finite input.
#[must_use]
pub fn pixel_frame(vn: Vec3, vt: Vec3, w: f32) -> PixelFrame {
    let sign = if w < 0.0 { -1.0 } else { 1.0 };
    let on = unit(vn, Vec3::Z);
    let tp = vt - on * on.dot(vt);
    let (mn, mt) = (vn.abs().max_element(), vt.abs().max_element());
    let in_range = mn > 1e-20 && mn < 1e9 && mt > 1e-20 && mt < 1e9;
    let across = in_range && tp.length() > 1e-4 * vt.length();
    let a = if on.x.abs() > 0.9 { Vec3::Y } else { Vec3::X };
    let made_up = unit(a - on * on.dot(a), Vec3::X);
    let ot = if across { unit(tp, made_up) } else { made_up };
    let ob = sign * on.cross(ot);
    let (t, b, n) = if across { (vt, sign * vn.cross(vt), vn) } else { (ot, ob, on) };
    PixelFrame { t, b, n, ortho_tangent: ot, ortho_bitangent: ob, ortho_normal: on, synced: across }
}

/// `relief.wgsl`'s `synced_normal`: the tangent-space normal `nt` (unit) in the frame's space,
/// `normalize(nt.x * vT + nt.y * vB + nt.z * vN)` (mikktspace.h's pixel-shader recipe), or the
/// frame's unit normal where that sum vanishes.
#[must_use]
pub fn synced_normal(frame: &PixelFrame, nt: Vec3) -> Vec3 {
    unit(nt.x * frame.t + nt.y * frame.b + nt.z * frame.n, frame.ortho_normal)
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

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::{pixel_frame, synced_normal};

    #[test]
    fn a_unit_orthonormal_frame_applies_the_normal_as_it_is() {
        let nt = Vec3::new(0.3, -0.4, 0.866).normalize();
        let f = pixel_frame(Vec3::Z, Vec3::X, 1.0);
        assert!(f.synced);
        assert!((synced_normal(&f, nt) - nt).abs().max_element() < 1e-6);
        // Sign -1 mirrors the bitangent only.
        let m = pixel_frame(Vec3::Z, Vec3::X, -1.0);
        assert_eq!(m.b, -Vec3::Y);
        assert!((synced_normal(&m, nt) - Vec3::new(nt.x, -nt.y, nt.z)).abs().max_element() < 1e-6);
    }

    #[test]
    fn the_recipe_uses_the_vectors_unnormalised() {
        // vT twice as long as vN: the map's x tilt counts double against its z (normalising
        // first would give the tangent-space normal back).
        let f = pixel_frame(Vec3::Z, 2.0 * Vec3::X, 1.0);
        assert_eq!(f.b, 2.0 * Vec3::Y);
        let n = synced_normal(&f, Vec3::new(0.6, 0.0, 0.8));
        assert!((n - Vec3::new(1.2, 0.0, 0.8).normalize()).abs().max_element() < 1e-6, "{n}");
        // The orthonormal frame is the Gram-Schmidt one: n along vN, t across it, b along vB.
        let g = pixel_frame(Vec3::new(0.0, 0.0, 0.5), Vec3::new(1.0, 0.0, 1.0), 1.0);
        assert!((g.ortho_tangent - Vec3::X).abs().max_element() < 1e-6);
        assert!((g.ortho_bitangent - Vec3::Y).abs().max_element() < 1e-6);
        assert!(g.b.normalize().dot(g.ortho_bitangent) > 0.999_999);
    }

    #[test]
    fn degenerate_frames_fall_back_to_an_orthonormal_one_and_never_nan() {
        let nt = Vec3::new(0.5, 0.5, 0.7).normalize();
        let huge = Vec3::splat(1e30);
        for (vn, vt) in [
            (Vec3::ZERO, Vec3::X),
            (Vec3::Z, Vec3::ZERO),
            (Vec3::ZERO, Vec3::ZERO),
            (Vec3::new(0.0, 0.0, 2.0), Vec3::new(0.0, 0.0, 1.0)),
            (Vec3::X, Vec3::new(-3.0, 1e-7, 0.0)),
            (huge, Vec3::X),
            (Vec3::Z, huge),
            (Vec3::splat(1e-30), Vec3::splat(1e-30)),
            (Vec3::splat(f32::MAX), Vec3::new(f32::MAX, -f32::MAX, 0.0)),
        ] {
            for w in [1.0, -1.0, 0.0] {
                let f = pixel_frame(vn, vt, w);
                assert!(!f.synced, "vN {vn} vT {vt}");
                let n = synced_normal(&f, nt);
                assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-5, "vN {vn} vT {vt}: {n}");
                // Orthonormal and right- (or, by the sign, left-) handed.
                let (t, b, m) = (f.ortho_tangent, f.ortho_bitangent, f.ortho_normal);
                for (x, y) in [(t, b), (b, m), (m, t)] {
                    assert!(x.dot(y).abs() < 1e-5 && (x.length() - 1.0).abs() < 1e-5, "vN {vn} vT {vt}: {t} {b} {m}");
                }
                assert!((t.cross(b).dot(m) - if w < 0.0 { -1.0 } else { 1.0 }).abs() < 1e-5);
            }
        }
        // A zero normal falls back to +Z, with a tangent along +X.
        let f = pixel_frame(Vec3::ZERO, Vec3::ZERO, 1.0);
        assert_eq!((f.ortho_normal, f.ortho_tangent), (Vec3::Z, Vec3::X));
        // And the recipe's sum can vanish (nt opposite the normal with a zero frame): the unit normal.
        let z = pixel_frame(Vec3::Z, Vec3::X, 1.0);
        assert_eq!(synced_normal(&z, Vec3::ZERO), Vec3::Z);
    }
}

/// `relief.wgsl`'s `slot_uv`: where a texture slot reads, its UV set's coordinate (`uv0`, the
/// mesh's UVs, or `uv1`, its second set) through its transform.
#[must_use]
pub fn slot_uv(slot: &crate::TextureSlot, uv0: glam::Vec2, uv1: glam::Vec2) -> glam::Vec2 {
    slot.transform.apply(if slot.uv_set == 1 { uv1 } else { uv0 })
}

/// `relief.wgsl`'s `slot_delta`: a shift (or screen derivative) of the slot's UV set through the
/// transform's linear part.
#[must_use]
pub fn slot_delta(slot: &crate::TextureSlot, d0: glam::Vec2, d1: glam::Vec2) -> glam::Vec2 {
    slot.transform.linear() * if slot.uv_set == 1 { d1 } else { d0 }
}

/// `relief.wgsl`'s `second_set_shift`: the second UV set's shift for a shift `delta` of the
/// first (the parallax hit's), `d(uv1)/d(uv0) delta` from the screen derivatives of both sets;
/// zero where the first set's derivatives are degenerate or the answer is not finite.
#[must_use]
pub fn second_set_shift(delta: glam::Vec2, d0x: glam::Vec2, d0y: glam::Vec2, d1x: glam::Vec2, d1y: glam::Vec2) -> glam::Vec2 {
    let det = d0x.x * d0y.y - d0y.x * d0x.y;
    if !(det.abs() > 1e-30) {
        return glam::Vec2::ZERO;
    }
    let a = (delta.x * d0y.y - delta.y * d0y.x) / det;
    let b = (d0x.x * delta.y - d0x.y * delta.x) / det;
    let out = d1x * a + d1y * b;
    if out.abs().cmplt(glam::Vec2::splat(f32::MAX)).all() { out } else { glam::Vec2::ZERO }
}

/// `relief.wgsl`'s `unrotate_normal`: a normal texel's direction with the normal slot's
/// transform undone in `xy` ([`crate::UvTransform::normal_rotation`]), not renormalised.
#[must_use]
pub fn unrotate_normal(m: &Material, nt: Vec3) -> Vec3 {
    let xy = m.slots.normal.transform.normal_rotation() * nt.truncate();
    xy.extend(nt.z)
}

/// `relief.wgsl`'s `alpha_output`: what the colour target receives for a shaded linear colour
/// and its alpha: `(colour, 1)` unless the material blends, then premultiplied `(alpha colour,
/// alpha)`, which the pipeline adds to `(1 - alpha)` times what lies behind.
#[must_use]
pub fn alpha_output(m: &Material, color: Vec3, alpha: f32) -> glam::Vec4 {
    if m.alpha_mode == crate::AlphaMode::Blend {
        let a = alpha.clamp(0.0, 1.0);
        (color * a).extend(a)
    } else {
        color.extend(1.0)
    }
}

/// `relief.wgsl`'s `mask_discards`: whether a masked material cuts a fragment of this alpha
/// away (alpha below the cutoff, or not a number).
#[must_use]
pub fn mask_discards(m: &Material, alpha: f32) -> bool {
    match m.alpha_mode {
        crate::AlphaMode::Mask { cutoff } => !(alpha >= cutoff),
        _ => false,
    }
}
