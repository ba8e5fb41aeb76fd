//! Parallax mapping with slope information: the lecture's equations with the surface normal `n`
//! read at the fragment, not fixed at `+z`.
//!
//! The lecture approximates the relief near `o` by its tangent plane at the surface point
//! `(o, amplitude h(o))` with normal `n`, and intersects the view ray with that plane:
//! `p = o + (n_z h / (n . v)) v`, and in practice (dropping `n . v`, as offset limiting drops
//! `v_z`) `p_xy = n_z h v_xy`. With `n = (0, 0, 1)` the two are Kaneko's offset mapping and
//! Welsh's offset limiting. Reading `n` from the normal map at `o` is "parallax mapping with
//! slope information" (Szirmay-Kalos and Umenhoffer, "Displacement Mapping on the GPU: State of
//! the Art", Computer Graphics Forum 27(6), 2008, after Premecz, "Iterative parallax mapping with
//! slope information", CESCG 2006); repeating the plane step from the point found is its iterated
//! form.
//!
//! In the crate's ray parameter (`uv(t) = start - t delta`, ray height `1 - t`, `g = (1 - t) -
//! h`), the plane step from the ray point at `t` with `h = h(uv(t))`, `n = n(uv(t))` is
//!
//! ```text
//! t' = t + g * w,   w = n_z e_z' / max(n . e', min_view_z)
//! ```
//!
//! (`e'` the clamped eye, so `w = 1` for `n = +z`: the step is the fixed-point step of iterative
//! parallax mapping, and from `t = 0` it is offset mapping). The first sample is at `o` itself:
//! `t0 = 0` on the top plane, `t0 = 1` on the bottom plane (the polygon, where the lecture's `h`
//! is read), so that [`Technique::Slope`](crate::Technique::Slope) on a flat normal map is
//! [`Technique::Offset`](crate::Technique::Offset) exactly in UV.

use glam::{Vec2, Vec3};
use relief_field::{Edge, Surface, bilinear_footprint};

use crate::{Estimate, MapKind, Options, ParallaxError, RaySetup, ReferencePlane, Sampler};

/// Tangent-space unit normals per texel (row-major, row 0 at `v = 0`, relief-field's layout), as a
/// normal map holds them: what the slope techniques read at `o`. Sampled as the shader samples
/// its normal map for them: a bilinear blend of the four texels around `uv` (the height field's
/// footprint, [`bilinear_footprint`]), with the surface's edge rule, then normalised.
#[derive(Debug, Clone, PartialEq)]
pub struct SlopeMap {
    width: u32,
    height: u32,
    normals: Vec<Vec3>,
}

impl SlopeMap {
    /// Wraps `width x height` normals (`normals[j * width + i]`). They need not be unit: a
    /// sample is normalised after filtering.
    ///
    /// # Errors
    /// [`ParallaxError::BadMap`] for a zero size, a wrong count or a non-finite normal.
    pub fn new(width: u32, height: u32, normals: Vec<Vec3>) -> Result<Self, ParallaxError> {
        let bad = |reason: String| ParallaxError::BadMap { map: "slope map", reason };
        if width == 0 || height == 0 {
            return Err(bad(format!("size {width}x{height} has no texels")));
        }
        if normals.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(bad(format!("{width}x{height} needs {} normals, got {}", u64::from(width) * u64::from(height), normals.len())));
        }
        if let Some(k) = normals.iter().position(|n| !n.is_finite()) {
            return Err(bad(format!("normal {k} is not finite")));
        }
        Ok(Self { width, height, normals })
    }

    /// The lecture's normal map of `surface`: central differences
    /// `d_x = (s_u / 2) [h(i+1, j) - h(i-1, j)]` (`s_u = amplitude * width`, likewise along `v`)
    /// and `n = normalize(-d_x, -d_y, 1)`, neighbours resolved by the surface's edge rule
    /// (relief-normal's `Filter::Central`, computed here so this crate needs no other stage).
    /// For a [`MapKind::Depth`] field the heights are `1 - d`, so the slopes change sign.
    #[must_use]
    pub fn from_surface(surface: &Surface, kind: MapKind) -> Self {
        let f = &surface.field;
        let (w, h) = f.size();
        let s = surface.scale_factor();
        let e = surface.edge;
        let sign = if kind == MapKind::Depth { -1.0 } else { 1.0 };
        let normals = (0..h as i64)
            .flat_map(|j| {
                (0..w as i64).map(move |i| {
                    let dx = sign * 0.5 * s.x * (f.texel(i + 1, j, e) - f.texel(i - 1, j, e));
                    let dy = sign * 0.5 * s.y * (f.texel(i, j + 1, e) - f.texel(i, j - 1, e));
                    let n = Vec3::new(-dx, -dy, 1.0);
                    let l = n.length();
                    if l.is_finite() && l > 0.0 { n / l } else { Vec3::Z }
                })
            })
            .collect();
        Self { width: w, height: h, normals }
    }

    /// `(width, height)`.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The normals, row-major.
    #[must_use]
    pub fn as_slice(&self) -> &[Vec3] {
        &self.normals
    }

    /// The normal of texel `(i, j)`, indices resolved by `edge`.
    #[must_use]
    pub fn texel(&self, i: i64, j: i64, edge: Edge) -> Vec3 {
        let x = edge.resolve(i, self.width) as usize;
        let y = edge.resolve(j, self.height) as usize;
        self.normals[y * self.width as usize + x]
    }

    /// The unit normal at `uv`: the bilinear blend, normalised (`+z` where the blend vanishes).
    #[must_use]
    pub fn sample(&self, uv: Vec2, edge: Edge) -> Vec3 {
        let ((i, j), (tx, ty)) = bilinear_footprint(uv, self.width, self.height);
        let a = self.texel(i, j, edge);
        let b = self.texel(i + 1, j, edge);
        let c = self.texel(i, j + 1, edge);
        let d = self.texel(i + 1, j + 1, edge);
        let lo = a + (b - a) * tx;
        let hi = c + (d - c) * tx;
        safe_unit(lo + (hi - lo) * ty)
    }
}

/// `v / |v|`, or `+z` for a vector too short (the shader's `safe_normalize(v, +z)`).
fn safe_unit(v: Vec3) -> Vec3 {
    let l = v.length();
    if l > 1e-20 && l.is_finite() { v / l } else { Vec3::Z }
}

/// The normal the slope techniques read at `uv`: the map's, or `+z` without one.
fn normal_at(map: Option<&SlopeMap>, edge: Edge, uv: Vec2) -> Vec3 {
    map.map_or(Vec3::Z, |m| m.sample(uv, edge))
}

/// The plane step's factor `w = n_z e_z' / max(n . e', min_view_z)` (see the module docs).
pub(crate) fn plane_factor(n: Vec3, ray: &RaySetup, options: &Options) -> f32 {
    let floor = if options.min_view_z.is_finite() && options.min_view_z > 0.0 { options.min_view_z.min(1.0) } else { crate::DEFAULT_MIN_VIEW_Z };
    n.z * ray.eye.z / n.dot(ray.eye).max(floor)
}

/// Where the slope techniques take their first sample: `o`, at `t = 0` (top plane) or `t = 1`
/// (bottom plane).
fn first_t(options: &Options) -> f32 {
    match options.reference {
        ReferencePlane::Top => 0.0,
        ReferencePlane::Bottom => 1.0,
    }
}

/// The lecture's `p = o + (n_z h / (n . v)) v` with `n` read at `o`: one plane step from `o`.
/// Two samples (height and normal).
pub(crate) fn slope(s: &Sampler<'_>, map: Option<&SlopeMap>, ray: &RaySetup, options: &Options) -> Estimate {
    iterated(s, map, ray, options, 1)
}

/// The practical form `p_xy = n_z h v_xy` with `n` read at `o`: top plane
/// `uv = o - amplitude (1 - h0) n_z e_xy`, bottom plane `uv = o + amplitude h0 n_z e_xy` (offset
/// limiting scaled by `n_z`). Height reported: `h0`, as offset limiting reports it. Two samples.
pub(crate) fn slope_limited(s: &Sampler<'_>, map: Option<&SlopeMap>, ray: &RaySetup, options: &Options) -> Estimate {
    let h0 = s.h(ray.origin);
    let n = normal_at(map, s.edge, ray.origin);
    let exy = Vec2::new(ray.eye.x, ray.eye.y) * (ray.amplitude * n.z);
    let uv = match options.reference {
        ReferencePlane::Top => ray.origin - exy * (1.0 - h0),
        ReferencePlane::Bottom => ray.origin + exy * h0,
    };
    Estimate { uv, height: h0, samples: 2, exhausted: false }
}

/// Premecz's iterated form: `steps` plane steps (at least 1, at most 64) from `o`,
/// `t <- clamp(t + g w, 0, 1)` with `h` and `n` read at each step's point. Two samples a step.
pub(crate) fn iterated(s: &Sampler<'_>, map: Option<&SlopeMap>, ray: &RaySetup, options: &Options, steps: u32) -> Estimate {
    let mut t = first_t(options);
    let mut samples = 0;
    for _ in 0..steps.clamp(1, 64) {
        let uv = ray.at(t);
        let g = (1.0 - t) - s.h(uv);
        let w = plane_factor(normal_at(map, s.edge, uv), ray, options);
        samples += 2;
        let next = t + g * w;
        t = if next.is_finite() { next.clamp(0.0, 1.0) } else { t };
    }
    Estimate::at_t(ray, t, samples)
}

#[cfg(test)]
mod tests {
    use glam::{Vec2, Vec3};
    use relief_field::{Edge, HeightField, Surface};

    use super::SlopeMap;
    use crate::{Fragment, MapKind, Options, ReferencePlane, Technique, Tracer};

    /// A ramp `h = u` under amplitude `a`: a plane `z = a u` whose exact normal is known.
    fn ramp(a: f32) -> Surface {
        Surface::new(HeightField::from_fn(32, 32, |i, _| (i as f32 + 0.5) / 32.0).unwrap(), a, Edge::Clamp).unwrap()
    }

    #[test]
    fn a_flat_slope_map_gives_offset_and_offset_limiting_exactly() {
        let s = Surface::new(crate::test_surfaces::noise(16, 3), 0.07, Edge::Wrap).unwrap();
        for reference in [ReferencePlane::Top, ReferencePlane::Bottom] {
            let mut tr = Tracer::new(&s, Options { reference, ..Options::default() }).unwrap();
            tr.set_slope_map(SlopeMap::new(1, 1, vec![Vec3::Z]).unwrap());
            for (k, theta) in [0.0f32, 30.0, 60.0, 85.0].into_iter().enumerate() {
                let f = Fragment::new(Vec2::new(0.13 * k as f32, 0.61), Fragment::eye_from_angles(theta, 40.0 * k as f32));
                let (a, b) = (tr.trace(Technique::Slope, f).unwrap(), tr.trace(Technique::Offset, f).unwrap());
                assert_eq!(a.uv, b.uv, "{reference:?} {theta}");
                let (a, b) = (tr.trace(Technique::SlopeLimited, f).unwrap(), tr.trace(Technique::OffsetLimited, f).unwrap());
                assert_eq!(a.uv, b.uv, "{reference:?} {theta}");
                assert_eq!(a.samples, 2);
            }
        }
    }

    #[test]
    fn on_a_tilted_plane_the_slope_step_is_exact_and_offset_is_not() {
        // On a plane the tangent plane at o *is* the surface, so one slope step lands on the ray's
        // true hit, wherever the eye looks from; offset mapping (n = +z) does not.
        let s = ramp(0.05);
        let mut tr = Tracer::new(&s, Options::default()).unwrap();
        tr.prepare_all();
        let n = tr.slope_map().unwrap().sample(Vec2::new(0.5, 0.5), Edge::Clamp);
        let expect = Vec3::new(-0.05, 0.0, 1.0).normalize();
        assert!((n - expect).length() < 1e-5, "{n} vs {expect}");
        for (theta, phi) in [(45.0, 0.0), (70.0, 180.0), (70.0, 90.0), (60.0, 30.0)] {
            let f = Fragment::new(Vec2::new(0.5, 0.5), Fragment::eye_from_angles(theta, phi));
            let exact = tr.exact(f);
            let slope = tr.trace(Technique::Slope, f).unwrap();
            let iter = tr.trace(Technique::SLOPE_ITERATED, f).unwrap();
            let offset = tr.trace(Technique::Offset, f).unwrap();
            let texels = |v: Vec2| ((v - exact.uv) * 32.0).length();
            assert!(texels(slope.uv) < 1e-3, "{theta} {phi}: slope {} texels off", texels(slope.uv));
            assert!(texels(iter.uv) < 1e-3, "{theta} {phi}: iterated {} texels off", texels(iter.uv));
            if phi == 0.0 || phi == 180.0 {
                assert!(texels(offset.uv) > 0.01, "{theta} {phi}: offset happens to be exact");
            }
        }
    }

    #[test]
    fn iterating_converges_on_a_curved_relief() {
        let s = Surface::new(crate::test_surfaces::waves(32), 0.04, Edge::Wrap).unwrap();
        let mut tr = Tracer::new(&s, Options::default()).unwrap();
        tr.prepare_all();
        let (mut one, mut many, mut n) = (0.0f32, 0.0f32, 0);
        for k in 0..64 {
            let f = Fragment::new(Vec2::new(k as f32 / 64.0, 0.37), Fragment::eye_from_angles(45.0, 20.0));
            let exact = tr.exact(f);
            one += (tr.trace(Technique::Slope, f).unwrap().uv - exact.uv).length();
            many += (tr.trace(Technique::SlopeIterated { steps: 8 }, f).unwrap().uv - exact.uv).length();
            n += 1;
        }
        assert!(n == 64 && many < 0.5 * one, "8 steps {many} vs 1 step {one}");
    }

    #[test]
    fn depth_maps_read_their_slopes_inverted() {
        let f = crate::test_surfaces::noise(8, 2);
        let a = SlopeMap::from_surface(&Surface::new(f.clone(), 0.1, Edge::Wrap).unwrap(), MapKind::Height);
        let b = SlopeMap::from_surface(&Surface::new(f.to_inverted(), 0.1, Edge::Wrap).unwrap(), MapKind::Depth);
        for (x, y) in a.as_slice().iter().zip(b.as_slice()) {
            assert!((*x - *y).length() < 1e-6);
        }
    }

    #[test]
    fn bad_maps_are_refused_and_extreme_views_stay_finite() {
        assert!(SlopeMap::new(0, 1, vec![]).is_err());
        assert!(SlopeMap::new(2, 1, vec![Vec3::Z]).is_err());
        assert!(SlopeMap::new(1, 1, vec![Vec3::NAN]).is_err());
        // A normal facing away from the eye, and a zero normal (read as +z).
        let s = ramp(0.5);
        for normal in [Vec3::new(-1.0, 0.0, 0.05), Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0)] {
            let mut tr = Tracer::new(&s, Options::default()).unwrap();
            tr.set_slope_map(SlopeMap::new(1, 1, vec![normal]).unwrap());
            for eye in [Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.3, 0.1, -1.0), Vec3::Z, Vec3::new(1.0, 0.0, 1e-4)] {
                for t in [Technique::Slope, Technique::SlopeLimited, Technique::SLOPE_ITERATED] {
                    let h = tr.trace(t, Fragment::new(Vec2::splat(0.5), eye)).unwrap();
                    assert!(h.uv.is_finite() && h.height.is_finite() && h.depth.is_finite(), "{normal} {eye} {t:?}: {h:?}");
                }
            }
        }
        // Without a map the slope techniques say so.
        let tr = Tracer::new(&s, Options::default()).unwrap();
        assert!(tr.trace(Technique::Slope, Fragment::new(Vec2::ZERO, Vec3::Z)).is_err());
    }
}
