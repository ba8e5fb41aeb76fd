//! Curved relief mapping (after Oliveira and Policarpo, "An Efficient Representation for Surface
//! Details", UFRGS RP-351, 2005): relief mapping on a surface that is not flat.
//!
//! Per-pixel parallax assumes the polygon is a plane. On a curved surface the drawn polygon
//! (relief's top reference plane, `z = amplitude`) is, near the fragment, the quadric
//! `z = amplitude - (a x^2 + b y^2)` in the fragment's tangent frame, with `x, y` the offset from
//! the fragment in UV units along `+u, +v` and `(a, b)` the surface's [`Quadric`] there (from the
//! normal curvatures: `a = k_u s_u^2 / 2` for curvature `k_u` and `s_u` world units per UV unit).
//! The relief hangs from that curved top: the surface under the ray at `x, y` is at depth
//! `amplitude * (1 - h(o + (x, y)))` below the curved top.
//!
//! With the ray's parameter `t` as in relief mapping (`uv = o - delta t`, `t = 1` one amplitude
//! below the tangent plane), the ray's level above the relief's floor, in units of the amplitude,
//! is `1 - t + Q t^2` with `Q = (a delta_x^2 + b delta_y^2) / amplitude`. On a convex surface
//! (`Q > 0`) the ray may rise out of the relief again before meeting it: at `t = 1 / Q` it
//! leaves the top. That fragment sees past the object's edge and is **discarded** ([`Hit::discarded`]),
//! which is what gives the silhouette. The search therefore runs over `t` in `[0, T]`, `T` the
//! first `t` where the level reaches the floor (`2 / (1 + sqrt(1 - 4 Q))` when `4 Q <= 1`; a hit
//! is certain by then) or else the exit `1 / Q`; the layers of relief mapping's linear search
//! are spread over that range and the bracket is refined by the same bisection.
//!
//! Below a curved surface the texels also close in (or spread out): displaced along converging
//! normals, a UV offset at depth `d` under the top spans `1 - k d` of its width at the top, for
//! normal curvature `k`. So the ray's UV at height `z` below the tangent plane is
//! `o + (x / (1 + k_u z), y / (1 + k_v z))` (exact on a sphere to first order in the offset; the
//! denominator is kept at least 0.1, past which the ray would have reached the centre of
//! curvature). [`Quadric::curvature`] carries `(k_u, k_v)`; a renderer that knows only the
//! quadric assumes an isometric UV mapping, `k = 2 a` ([`Quadric::isometric`]).
//!
//! As a [`Technique`](crate::Technique) ([`Technique::CurvedRelief`](crate::Technique::CurvedRelief)),
//! which knows no quadric, it traces the plane: relief mapping. With a zero quadric this is relief
//! mapping exactly ([`Technique::Relief`](crate::Technique::Relief)).
//! The top reference plane is assumed whatever [`Options::reference`](crate::Options) says.

use glam::Vec2;

use crate::{Estimate, Fragment, Hit, RaySetup, Sampler, Tracer, layer_count, mip_layers};

/// The drawn surface near a fragment: `a x^2 + b y^2` below its tangent plane, `x, y` in UV units
/// along `+u, +v` (units of height, the amplitude's, per square UV unit), and its normal
/// curvatures along `+u, +v` (per unit of height). Negative values curve toward the normal
/// (concave); a saddle has one of each sign.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Quadric {
    /// The drop along `+u`.
    pub a: f32,
    /// The drop along `+v`.
    pub b: f32,
    /// Normal curvatures `(k_u, k_v)`, for how texels close in with depth.
    pub curvature: Vec2,
}

impl Quadric {
    /// A plane.
    pub const FLAT: Self = Self { a: 0.0, b: 0.0, curvature: Vec2::ZERO };

    /// The quadric of a surface with normal curvatures `k` (per unit of height, along `+u` and
    /// `+v`) and `stretch` units of height per UV unit.
    #[must_use]
    pub fn from_curvature(k: Vec2, stretch: Vec2) -> Self {
        let q = 0.5 * k * stretch * stretch;
        Self { a: q.x, b: q.y, curvature: k }
    }

    /// The quadric `(a, b)` of a surface whose UV mapping is isometric (one UV unit is one unit
    /// of height): curvatures `(2 a, 2 b)`. What a renderer with only per-vertex `(a, b)` uses.
    #[must_use]
    pub fn isometric(a: f32, b: f32) -> Self {
        Self { a, b, curvature: Vec2::new(2.0 * a, 2.0 * b) }
    }

    /// Non-finite coefficients read as zero (a plane), so no input can make the search NaN.
    fn sanitized(self) -> Self {
        let f = |v: f32| if v.is_finite() { v } else { 0.0 };
        Self { a: f(self.a), b: f(self.b), curvature: Vec2::new(f(self.curvature.x), f(self.curvature.y)) }
    }
}

/// Parameters of [`Tracer::trace_curved`]: relief mapping's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CurvedRelief {
    /// Layers at normal incidence.
    pub min_layers: u32,
    /// Layers at grazing incidence.
    pub max_layers: u32,
    /// Bisection steps.
    pub binary_steps: u32,
}

impl Default for CurvedRelief {
    /// Relief mapping's usual 8 to 32 layers and 5 halvings.
    fn default() -> Self {
        Self { min_layers: 8, max_layers: 32, binary_steps: 5 }
    }
}

/// The end of the search: where the ray reaches the floor, else where it leaves the top; and
/// whether it leaves.
pub(crate) fn search_range(q: f32) -> (f32, bool) {
    let disc = 1.0 - 4.0 * q;
    if disc >= 0.0 {
        // The smaller root of 1 - t + q t^2 = 0 in a form that stays exact as q -> 0.
        (2.0 / (1.0 + disc.sqrt()), false)
    } else {
        (1.0 / q, true)
    }
}

impl Tracer<'_> {
    /// Traces `frag` over the surface curved as `quadric` near it (see the module docs): relief
    /// mapping with `params`, the ray's level taken against the curved top, and the fragment
    /// discarded when the ray leaves the relief without meeting it. Distance fading and
    /// mip-chosen layers apply as for [`Technique::Relief`](crate::Technique::Relief).
    #[must_use]
    pub fn trace_curved(&self, frag: Fragment, quadric: Quadric, params: CurvedRelief) -> Hit {
        let ray = RaySetup::new(frag, self.surface.amplitude(), &self.options);
        let fade = self.fade_weight(frag.distance);
        if fade >= 1.0 {
            return self.finish(&ray, Estimate::at_polygon(&self.options), 0.0);
        }
        let (est, leaves) = curved(&self.sampler(), &ray, quadric, params);
        let mut hit = self.finish(&ray, est, fade);
        // A faded fragment is drawn toward the polygon point: only an unfaded one is discarded.
        if leaves && fade == 0.0 {
            hit.discarded = true;
        }
        hit
    }
}

/// The search itself (the shader's `trace_curved`): the estimate, and whether the ray left the
/// relief without meeting it.
pub(crate) fn curved(s: &Sampler<'_>, ray: &RaySetup, quadric: Quadric, params: CurvedRelief) -> (Estimate, bool) {
    let q = quadric.sanitized();
    let a = ray.amplitude;
    let big_q = if a > 0.0 { (q.a * ray.delta.x * ray.delta.x + q.b * ray.delta.y * ray.delta.y) / a } else { 0.0 };
    let big_q = if big_q.is_finite() { big_q } else { 0.0 };
    let (end, leaves) = search_range(big_q);
    // The UV at t: the tangent-plane offset widened where the texels close in (module docs).
    let at = |t: f32| {
        let z = -a * t;
        let spread = (Vec2::ONE + q.curvature * z).max(Vec2::splat(0.1));
        ray.origin - ray.delta * t / spread
    };
    let level = |t: f32| 1.0 - t + big_q * t * t;
    let gap = |t: f32| level(t) - s.h(at(t));
    let n = mip_layers(layer_count(params.min_layers, params.max_layers, ray.eye.z), ray.layer_shift).max(1);
    let mut samples = 1;
    let (mut lo, mut hi) = (0.0f32, f32::NAN);
    if gap(0.0) <= 0.0 {
        hi = 0.0;
    } else {
        for i in 1..=n {
            let t = end * i as f32 / n as f32;
            samples += 1;
            if gap(t) <= 0.0 {
                hi = t;
                break;
            }
            lo = t;
        }
    }
    if hi.is_nan() {
        // No layer met the relief. If the ray leaves the top, the fragment shows what lies
        // behind; otherwise (floating-point at the floor) the floor is the hit.
        if leaves {
            return (Estimate { uv: ray.origin, height: 1.0, samples, exhausted: false }, true);
        }
        return (Estimate { uv: at(end), height: 0.0, samples, exhausted: true }, false);
    }
    if hi == 0.0 {
        return (Estimate { uv: ray.origin, height: level(0.0), samples, exhausted: false }, false);
    }
    for _ in 0..params.binary_steps.min(64) {
        let m = 0.5 * (lo + hi);
        samples += 1;
        if gap(m) <= 0.0 {
            hi = m;
        } else {
            lo = m;
        }
    }
    let t = 0.5 * (lo + hi);
    // The hit's depth below the tangent plane's top, in units of the amplitude.
    (Estimate { uv: at(t), height: 1.0 - t, samples, exhausted: false }, false)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Options, Technique};
    use glam::Vec3;
    use relief_field::{Edge, HeightField, Surface};

    fn surface() -> Surface {
        let f = HeightField::from_fn(32, 32, |i, j| 0.5 + 0.5 * ((i as f32 * 0.7).sin() * (j as f32 * 0.45).cos())).unwrap();
        Surface::new(f, 0.05, Edge::Wrap).unwrap()
    }

    #[test]
    fn a_flat_quadric_is_relief_mapping() {
        let s = surface();
        let tr = Tracer::new(&s, Options::default()).unwrap();
        let p = CurvedRelief::default();
        for theta in [0.0, 30.0, 60.0, 80.0, 89.0] {
            let f = Fragment::new(Vec2::new(0.3, 0.6), Fragment::eye_from_angles(theta, 20.0));
            let curved = tr.trace_curved(f, Quadric::FLAT, p);
            let relief = tr.trace(Technique::Relief { min_layers: p.min_layers, max_layers: p.max_layers, binary_steps: p.binary_steps }, f).unwrap();
            assert!((curved.uv - relief.uv).length() < 1e-6, "{theta}: {:?} vs {:?}", curved.uv, relief.uv);
            assert!(!curved.discarded);
        }
    }

    #[test]
    fn a_convex_surface_discards_rays_that_leave_it_and_bends_the_others_down() {
        // A floor-only relief (h = 0 everywhere): on the plane every ray lands one amplitude down.
        let f = HeightField::flat(16, 16, 0.0).unwrap();
        let s = Surface::new(f, 0.05, Edge::Wrap).unwrap();
        let tr = Tracer::new(&s, Options::default()).unwrap();
        let p = CurvedRelief { min_layers: 64, max_layers: 64, binary_steps: 20 };
        let sphere = Quadric { a: 1.5, b: 1.5, curvature: Vec2::ZERO };
        // At 45 degrees: Q = a delta^2 / A = 1.5 * 0.05 = 0.075, the floor is reached at
        // t = 2 / (1 + sqrt(0.7)), further than on the plane (t = 1).
        let f45 = Fragment::new(Vec2::splat(0.5), Fragment::eye_from_angles(45.0, 0.0));
        let hit = tr.trace_curved(f45, sphere, p);
        let t = 2.0 / (1.0 + 0.7f32.sqrt());
        assert!(!hit.discarded);
        assert!((hit.uv.x - (0.5 - 0.05 * t)).abs() < 1e-4, "{:?} vs {}", hit.uv, 0.5 - 0.05 * t);
        // At 80 degrees Q > 1/4: the ray leaves the top before reaching the floor.
        let f80 = Fragment::new(Vec2::splat(0.5), Fragment::eye_from_angles(80.0, 0.0));
        assert!(tr.trace_curved(f80, sphere, p).discarded);
        // A concave surface rises to meet the ray sooner.
        let bowl = tr.trace_curved(f45, Quadric { a: -1.5, b: -1.5, curvature: Vec2::ZERO }, p);
        assert!(!bowl.discarded && bowl.uv.x > 0.5 - 0.05, "{:?}", bowl.uv);
        // Texels close in under a convex top: the same ray reaches further in UV.
        let closing = tr.trace_curved(f45, Quadric::isometric(1.5, 1.5), p);
        let spread = 1.0 - 3.0 * 0.05 * t;
        assert!((closing.uv.x - (0.5 - 0.05 * t / spread)).abs() < 1e-4, "{:?}", closing.uv);
    }

    #[test]
    fn extremes_stay_finite() {
        let s = surface();
        let tr = Tracer::new(&s, Options::default()).unwrap();
        let q = |a: f32, b: f32, k: f32| Quadric { a, b, curvature: Vec2::splat(k) };
        for q in [q(f32::NAN, 1.0, 0.0), q(f32::INFINITY, -f32::INFINITY, f32::NAN), q(1e30, -1e30, 1e30), q(-1e30, -1e30, -1e30), q(0.0, 0.0, 1e30)] {
            for eye in [Vec3::Z, Vec3::X, Vec3::new(1.0, 1.0, 1e-9), Vec3::NAN, Vec3::ZERO] {
                let h = tr.trace_curved(Fragment::new(Vec2::new(0.2, 0.9), eye), q, CurvedRelief::default());
                assert!(h.uv.is_finite() && h.depth.is_finite() && h.distance.is_finite(), "{q:?} {eye}: {h:?}");
            }
        }
    }
}
