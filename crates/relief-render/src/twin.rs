//! CPU twins of the shader's shading, for tests and studies that hold a rendered picture to a
//! CPU one: the sRGB transfer of the colour target, `relief.wgsl`'s Blinn-Phong, glTF's
//! metallic-roughness BRDF ([`brdf_pbr`], [`pbr_ambient`], composed as the shader does by
//! [`pbr`]), and the pixel's tangent frame (mikktspace.h's pixel-shader recipe, [`pixel_frame`]
//! and [`synced_normal`]).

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

/// The smallest `alpha = roughness^2` the BRDF uses: `alpha = 0` makes the GGX distribution a
/// delta (glTF's Appendix B asks for a small positive clamp); at `1e-3` its peak `1 / (pi
/// alpha^2)` is about `3e5`, finite in f32.
pub const MIN_ALPHA: f32 = 1e-3;

/// `relief.wgsl`'s `brdf_pbr`: glTF 2.0's metallic-roughness BRDF exactly as its specification's
/// Appendix B writes it, times `max(n.l, 0)`, for unit `n`, `l` (towards the light), `v`
/// (towards the eye):
///
/// * `alpha = max(roughness^2, MIN_ALPHA)` (roughness and metalness clamped to `[0, 1]`);
/// * `D = alpha^2 X(n.h) / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2)` (Trowbridge-Reitz / GGX);
/// * `Vis = X(h.l) X(h.v) / (2 (|n.v| sqrt(alpha^2 + (1 - alpha^2) (n.l)^2) + |n.l|
///   sqrt(alpha^2 + (1 - alpha^2) (n.v)^2)))` (height-correlated Smith-GGX; its denominator
///   kept above `1e-12`, which only binds where `n.l` and `n.v` both vanish);
/// * `w = (1 - |v.h|)^5`; `dielectric = mix(base / pi, Vis D, 0.04 + 0.96 w)` (`fresnel_mix`
///   with ior 1.5); `metal = (base + (1 - base) w) Vis D` (`conductor_fresnel`);
/// * `mix(dielectric, metal, metallic) * n.l`, and zero where `n.l <= 0`.
///
/// Finite and `>= 0` for every finite input. The shader multiplies it by `pi` times the light's
/// colour: relief's light colour is what a white Lambertian surface facing it reflects.
#[must_use]
pub fn brdf_pbr(n: Vec3, l: Vec3, v: Vec3, base: Vec3, metallic: f32, roughness: f32) -> Vec3 {
    use std::f32::consts::PI;
    let nl_raw = n.dot(l);
    if !(nl_raw > 0.0) {
        return Vec3::ZERO;
    }
    let nl = nl_raw.min(1.0);
    let nv = n.dot(v).abs().min(1.0);
    let h = safe_normalize(l + v, n);
    let (nh, vh, hl) = (n.dot(h), v.dot(h), h.dot(l));
    let r = if roughness.is_nan() { 0.0 } else { roughness.clamp(0.0, 1.0) };
    let alpha = (r * r).max(MIN_ALPHA);
    let a2 = alpha * alpha;
    // (n.h)^2 (alpha^2 - 1) + 1, summed without cancelling where n.h -> 1.
    let dd = (1.0 - nh * nh) + nh * nh * a2;
    let d = if nh > 0.0 { a2 / (PI * dd * dd).max(1e-30) } else { 0.0 };
    let gv = nv * (a2 + (1.0 - a2) * nl * nl).sqrt();
    let gl = nl * (a2 + (1.0 - a2) * nv * nv).sqrt();
    let vis = if hl > 0.0 && vh > 0.0 { 1.0 / (2.0 * (gv + gl)).max(1e-12) } else { 0.0 };
    let specular = vis * d;
    let x = 1.0 - vh.abs().min(1.0);
    let x2 = x * x;
    let w = x2 * x2 * x;
    // WGSL's mix(a, b, t) is a (1 - t) + b t.
    let fr = 0.04 + (1.0 - 0.04) * w;
    let dielectric = base / PI * (1.0 - fr) + Vec3::splat(specular) * fr;
    let metal = (base + (Vec3::ONE - base) * w) * specular;
    let m = if metallic.is_nan() { 0.0 } else { metallic.clamp(0.0, 1.0) };
    (dielectric * (1.0 - m) + metal * m) * nl
}

/// `relief.wgsl`'s `pbr_ambient`: the reflectance of the ambient term under [`crate::Shading::Pbr`],
/// `c_diff (1 - f0) + f0` with `c_diff = base (1 - metallic)`, `f0 = mix(0.04, base,
/// metallic)`: a uniform environment reflected by the Lambertian part (less what the specular
/// layer takes) and by the specular lobe with its Fresnel at normal incidence (a dielectric
/// gives `0.96 base + 0.04`, a metal its base colour). The occlusion map scales it.
#[must_use]
pub fn pbr_ambient(base: Vec3, metallic: f32) -> Vec3 {
    let m = if metallic.is_nan() { 0.0 } else { metallic.clamp(0.0, 1.0) };
    let f0 = Vec3::splat(0.04) * (1.0 - m) + base * m;
    base * (1.0 - m) * (Vec3::ONE - f0) + f0
}

/// What `relief.wgsl`'s `shade` adds up under [`crate::Shading::Pbr`] for one directional light in
/// tangent space, as the sRGB pixel the colour target stores: `pbr_ambient(base, metallic) *
/// ambient * occlusion + pi * brdf_pbr(n, l, v, base, metallic, roughness) * light * facing *
/// visibility + emissive`, `facing` as in [`blinn_phong`]. `occlusion` is glTF's `1 + strength
/// * (R - 1)`; `metallic` and `roughness` are the factors times the map's channels.
#[allow(clippy::too_many_arguments)]
#[must_use]
pub fn pbr(base: Vec3, metallic: f32, roughness: f32, ambient: Vec3, occlusion: f32, emissive: Vec3, n: Vec3, l: Vec3, v: Vec3, light: Vec3, visibility: f32) -> [u8; 4] {
    let l = l.normalize();
    let facing = (l.z * 10.0).clamp(0.0, 1.0);
    let mut c = pbr_ambient(base, metallic) * ambient * occlusion;
    c += std::f32::consts::PI * brdf_pbr(n, l, v, base, metallic, roughness) * (light * facing * visibility);
    c += emissive.max(Vec3::ZERO);
    [srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z), 255]
}

/// The shader's `safe_normalize`: `v / |v|`, or `fallback` for a (near) zero `v`.
fn safe_normalize(v: Vec3, fallback: Vec3) -> Vec3 {
    let l = v.length();
    if l > 1e-20 { v / l } else { fallback }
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

    use super::{MIN_ALPHA, brdf_pbr, pbr_ambient, pixel_frame, synced_normal};

    const PI: f32 = std::f32::consts::PI;

    #[test]
    fn the_brdf_at_normal_incidence_is_the_appendixs_closed_form() {
        // l = v = n: h = n, w = 0, D = 1 / (pi alpha^2), Vis = 1 / 4.
        for r in [0.2f32, 0.5, 0.8, 1.0] {
            let alpha = r * r;
            let spec = 1.0 / (PI * alpha * alpha) / 4.0;
            let base = Vec3::new(0.9, 0.5, 0.1);
            let metal = brdf_pbr(Vec3::Z, Vec3::Z, Vec3::Z, base, 1.0, r);
            assert!((metal - base * spec).abs().max_element() <= 1e-5 * spec, "roughness {r}: {metal} vs {}", base * spec);
            let dielectric = brdf_pbr(Vec3::Z, Vec3::Z, Vec3::Z, base, 0.0, r);
            let want = base / PI * 0.96 + Vec3::splat(0.04 * spec);
            assert!((dielectric - want).abs().max_element() <= 1e-5 * want.max_element(), "roughness {r}: {dielectric} vs {want}");
            // Half metal: the mean of the two.
            let half = brdf_pbr(Vec3::Z, Vec3::Z, Vec3::Z, base, 0.5, r);
            assert!((half - (metal + dielectric) * 0.5).abs().max_element() <= 1e-5 * metal.max_element().max(want.max_element()));
        }
    }

    #[test]
    fn the_brdf_is_reciprocal_and_follows_the_light_below_the_surface() {
        let n = Vec3::Z;
        let base = Vec3::new(0.7, 0.6, 0.2);
        for (l, v) in [(Vec3::new(0.3, 0.1, 0.9), Vec3::new(-0.5, 0.2, 0.6)), (Vec3::new(0.9, 0.0, 0.2), Vec3::new(0.1, 0.8, 0.5))] {
            let (l, v) = (l.normalize(), v.normalize());
            for (m, r) in [(0.0, 0.3), (1.0, 0.6), (0.4, 1.0)] {
                // f(l, v) = f(v, l): brdf / n.l is symmetric.
                let a = brdf_pbr(n, l, v, base, m, r) / n.dot(l);
                let b = brdf_pbr(n, v, l, base, m, r) / n.dot(v);
                assert!((a - b).abs().max_element() <= 1e-5 * a.max_element(), "{a} vs {b}");
                assert_eq!(brdf_pbr(n, -l, v, base, m, r), Vec3::ZERO, "a light below the surface adds nothing");
            }
        }
    }

    #[test]
    fn rougher_spreads_the_highlight_and_metals_tint_it() {
        let n = Vec3::Z;
        let v = Vec3::new(0.4, 0.0, 1.0).normalize();
        let mirror = Vec3::new(-v.x, -v.y, v.z);
        let off = Vec3::new(-0.9, 0.3, 0.4).normalize();
        let white = Vec3::ONE;
        // At the mirror direction a smooth surface is brighter than a rough one; off it, dimmer.
        let peak = |r| brdf_pbr(n, mirror, v, white, 1.0, r).x;
        let tail = |r| brdf_pbr(n, off, v, white, 1.0, r).x;
        assert!(peak(0.2) > 10.0 * peak(0.8) && tail(0.2) < tail(0.8), "{} {} {} {}", peak(0.2), peak(0.8), tail(0.2), tail(0.8));
        // A metal's highlight takes its base colour; a dielectric's stays white.
        let gold = Vec3::new(1.0, 0.77, 0.34);
        let m = brdf_pbr(n, mirror, v, gold, 1.0, 0.3);
        let d = brdf_pbr(n, mirror, v, Vec3::ZERO, 0.0, 0.3);
        assert!(m.z < 0.5 * m.x && (d.x - d.z).abs() < 1e-6 && d.x > 0.0);
    }

    #[test]
    fn the_brdf_is_finite_and_non_negative_at_every_extreme() {
        let dirs = [
            Vec3::Z,
            Vec3::new(1.0, 0.0, 1e-7).normalize(),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.6, 0.0, -0.8),
            Vec3::new(-1.0, 0.0, 1e-6).normalize(),
            Vec3::new(0.3, 0.4, 0.866).normalize(),
            Vec3::new(-0.3, -0.4, 0.866).normalize(),
        ];
        let mut checked = 0;
        for &l in &dirs {
            for &v in &dirs {
                for m in [0.0, 0.5, 1.0, -3.0, 7.0] {
                    for r in [0.0, 1e-9, MIN_ALPHA.sqrt(), 0.2, 0.8, 1.0, 5.0, -1.0] {
                        for base in [Vec3::ZERO, Vec3::ONE, Vec3::new(0.2, 0.9, 0.5)] {
                            let f = brdf_pbr(Vec3::Z, l, v, base, m, r);
                            assert!(f.is_finite() && f.min_element() >= 0.0, "l {l} v {v} metallic {m} roughness {r}: {f}");
                            let a = pbr_ambient(base, m);
                            assert!(a.is_finite() && a.min_element() >= 0.0 && a.max_element() <= 1.0 + 1e-6);
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(checked > 5000);
        // Roughness 0 is the clamped alpha, not a delta.
        assert_eq!(brdf_pbr(Vec3::Z, Vec3::Z, Vec3::Z, Vec3::ONE, 1.0, 0.0), brdf_pbr(Vec3::Z, Vec3::Z, Vec3::Z, Vec3::ONE, 1.0, 0.01));
        assert!(brdf_pbr(Vec3::Z, Vec3::Z, Vec3::Z, Vec3::ONE, 1.0, 0.0).x < 1.0 / (PI * MIN_ALPHA * MIN_ALPHA));
        // Grazing light: n.l -> 0 takes the light's contribution to zero.
        let v = Vec3::new(0.2, 0.1, 0.9).normalize();
        let graze = brdf_pbr(Vec3::Z, Vec3::new(1.0, 0.0, 1e-6).normalize(), v, Vec3::ONE, 0.0, 0.5);
        assert!(graze.max_element() < 1e-4, "{graze}");
    }

    #[test]
    fn single_scattering_loses_energy_but_never_gains_it() {
        // A white furnace: a white metal's BRDF times cosine, integrated over the hemisphere,
        // is at most 1 (the appendix's single-scattering model loses some at high roughness).
        // At roughness 1, D = 1 / pi and Vis = 1 / (2 (n.l + n.v)), so the integral is
        // 1 - mu ln((1 + mu) / mu) for mu = n.v.
        let v = Vec3::new(0.5, 0.0, 0.866).normalize();
        for r in [0.3f32, 0.6, 1.0] {
            let (nt, np) = (400, 200);
            let mut e = 0.0f64;
            for i in 0..nt {
                // Uniform in cos(theta): d omega = d(cos) d(phi).
                let c = (i as f32 + 0.5) / nt as f32;
                let s = (1.0 - c * c).sqrt();
                for j in 0..np {
                    let phi = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
                    let l = Vec3::new(s * phi.cos(), s * phi.sin(), c);
                    e += f64::from(brdf_pbr(Vec3::Z, l, v, Vec3::ONE, 1.0, r).x);
                }
            }
            let e = e * f64::from(2.0 * PI) / f64::from((nt * np) as f32);
            assert!(e > 0.3 && e < 1.0, "roughness {r}: directional albedo {e}");
            if r == 1.0 {
                let mu = f64::from(v.z);
                let exact = 1.0 - mu * ((1.0 + mu) / mu).ln();
                assert!((e - exact).abs() < 1e-3, "{e} vs {exact}");
            } else {
                assert!(e > 0.7, "roughness {r}: directional albedo {e}");
            }
        }
    }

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
