//! Parallax ground truth on curved surfaces: the field wrapped around a sphere or a torus,
//! displaced along the normals and ray-traced, so that per-pixel parallax (which assumes the
//! surface is locally flat) can be scored where it is not.
//!
//! **The model.** [`Curved`] is the undisplaced base surface with its UV mapping. Relief's
//! parallax techniques put the polygon at the *top* of the relief (relief-parallax's
//! `ReferencePlane::Top`): the surface the renderer draws is the base lifted by the full
//! amplitude, and the relief is carved into it, down to the base. [`CurvedTruth`] builds both as
//! triangles (one vertex per texel centre) and traces:
//!
//! * a *view sample* is a point `o` on the drawn shell at a UV, and a direction toward the eye at
//!   angle `theta` from the shell's normal (azimuth `phi` in its tangent frame);
//! * the *truth* is where the ray from the eye through `o` first meets the displaced relief: its
//!   UV, or nothing when the ray passes through the relief's slab and out again (a silhouette:
//!   the renderer should show what lies behind);
//! * the *eye vector* a per-pixel technique is given is the one a renderer computes at `o`: the
//!   world direction in the tangent frame `(T, B, N)` at `o`, each tangent component divided by
//!   the world length of one UV unit along it on the drawn shell ([`Curved::stretch`]), so that
//!   on a plane this is
//!   exactly the flat study's eye and what remains on a curved surface is the curvature.
//!
//! Nothing here knows a technique: the scores are UV distances, computed by the caller.

use glam::{Vec2, Vec3};
use relief_field::Surface;
use relief_field::procedural::SplitMix64;

use crate::{Scene, SphereMapping, TorusMapping, Triangulation, TruthError};

/// A base surface a field is wrapped around.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Curved {
    /// A sphere ([`crate::displaced_sphere`]'s mapping: longitude along `u`, latitude along `v`).
    Sphere(SphereMapping),
    /// A torus ([`crate::displaced_torus`]'s mapping: `u` around the axis, `v` once around the
    /// tube from the outer equator).
    Torus(TorusMapping),
}

impl Curved {
    /// The surface's name (`"sphere"`, `"torus"`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Curved::Sphere(_) => "sphere",
            Curved::Torus(_) => "torus",
        }
    }

    /// The orthonormal tangent frame `(T, B, N)` at `uv`.
    #[must_use]
    pub fn frame(&self, uv: Vec2) -> (Vec3, Vec3, Vec3) {
        match self {
            Curved::Sphere(m) => m.frame(uv),
            Curved::Torus(m) => {
                let (th, ph) = m.angles(uv);
                let (st, ct) = th.sin_cos();
                let (sp, cp) = ph.sin_cos();
                (Vec3::new(-st, ct, 0.0), Vec3::new(-sp * ct, -sp * st, cp), Vec3::new(cp * ct, cp * st, sp))
            }
        }
    }

    /// The point at `uv` lifted `displacement` along the normal.
    #[must_use]
    pub fn position(&self, uv: Vec2, displacement: f32) -> Vec3 {
        match self {
            Curved::Sphere(m) => m.position(uv, displacement),
            Curved::Torus(m) => {
                let (th, _) = m.angles(uv);
                let n = self.frame(uv).2;
                let core = Vec3::new(th.cos(), th.sin(), 0.0) * m.major;
                core + n * (m.minor + displacement)
            }
        }
    }

    /// World length of one UV unit along `u` and along `v` at `uv` on the surface lifted
    /// `displacement` along the normal (the drawn shell at `displacement = amplitude`).
    #[must_use]
    pub fn stretch(&self, uv: Vec2, displacement: f32) -> Vec2 {
        use std::f32::consts::{PI, TAU};
        match self {
            Curved::Sphere(m) => {
                let (_, lat) = m.angles(uv);
                let r = m.radius + displacement;
                Vec2::new(r * lat.cos() * TAU / m.repeat_u.max(1) as f32, r * PI)
            }
            Curved::Torus(m) => {
                let (_, ph) = m.angles(uv);
                let r = m.minor + displacement;
                Vec2::new((m.major + r * ph.cos()) * TAU / m.repeat_u.max(1) as f32, r * TAU)
            }
        }
    }

    /// The normal curvatures along `+u` and `+v` (the principal directions of both surfaces) at
    /// `uv` on the surface lifted `displacement`, in inverse world units: positive where the
    /// surface curves away from its normal (convex), negative where it curves toward it.
    #[must_use]
    pub fn curvature(&self, uv: Vec2, displacement: f32) -> Vec2 {
        match self {
            Curved::Sphere(m) => Vec2::splat(1.0 / (m.radius + displacement)),
            Curved::Torus(m) => {
                let (_, ph) = m.angles(uv);
                let r = m.minor + displacement;
                Vec2::new(ph.cos() / (m.major + r * ph.cos()), 1.0 / r)
            }
        }
    }

    /// The surface lifted `displacement` near `uv`, as the quadric a curvature-aware technique
    /// uses: in the tangent plane at `uv`, with `x, y` in UV units along `+u, +v`, the surface lies
    /// `a x^2 + b y^2` below the plane (`(a, b)`, world units per square UV unit; negative:
    /// above, concave).
    #[must_use]
    pub fn quadric(&self, uv: Vec2, displacement: f32) -> Vec2 {
        let k = self.curvature(uv, displacement);
        let s = self.stretch(uv, displacement);
        0.5 * k * s * s
    }

    /// How far the surface reaches from the origin (for placing an eye outside it).
    fn reach(&self, amplitude: f32) -> f32 {
        match self {
            Curved::Sphere(m) => m.radius + amplitude,
            Curved::Torus(m) => m.major + m.minor + amplitude,
        }
    }

    /// The field's UV period along `u` and `v` (the UV range the surface covers).
    fn uv_range(&self) -> Vec2 {
        match self {
            Curved::Sphere(m) => Vec2::new(m.repeat_u.max(1) as f32, 1.0),
            Curved::Torus(m) => Vec2::new(m.repeat_u.max(1) as f32, 1.0),
        }
    }

    /// The field wrapped around the surface, texel centres displaced by `amplitude * h` along
    /// the normal; `flat = Some(d)` displaces every vertex by `d` instead (the drawn shell).
    ///
    /// Unlike [`crate::displaced_sphere`] (built for shadow rays, which need no UVs), the closing column
    /// and row repeat the first ones' positions bit for bit (so the mesh stays watertight) with
    /// UVs continued past the period, and the sphere's pole fans get a pole vertex per column at
    /// `v = 0` or `1`: every hit's interpolated UV is then the one of the texels it lies between.
    fn triangulate(&self, surface: &Surface, flat: Option<f32>) -> Triangulation {
        let (w, h) = surface.field.size();
        let range = self.uv_range();
        let cols = i64::from(w) * range.x as i64;
        let rows = i64::from(h) * range.y as i64;
        let closed_v = matches!(self, Curved::Torus(_));
        let grid_rows = if closed_v { rows + 1 } else { rows };
        let mut mesh = Triangulation::default();
        let uv_of = |i: i64, j: i64| Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
        for j in 0..grid_rows {
            for i in 0..=cols {
                let (iw, jw) = (i.rem_euclid(cols), j.rem_euclid(rows));
                let d = flat.unwrap_or_else(|| surface.texel_height(iw, jw));
                mesh.positions.push(self.position(uv_of(iw, jw), d));
                mesh.uvs.push(uv_of(i, j));
            }
        }
        let at = |i: i64, j: i64| (j * (cols + 1) + i) as u32;
        for j in 0..grid_rows - 1 {
            for i in 0..cols {
                let (v00, v10, v01, v11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
                mesh.triangles.push([v00, v10, v11]);
                mesh.triangles.push([v00, v11, v01]);
            }
        }
        if let Curved::Sphere(m) = self {
            // Each pole is displaced by the mean of the ring it closes, as displaced_sphere does.
            let ring = |j: i64| -> f32 {
                let sum: f64 = (0..cols).map(|i| f64::from(flat.unwrap_or_else(|| surface.texel_height(i, j)))).sum();
                (sum / cols as f64) as f32
            };
            for (j, v, z) in [(0, 0.0, -1.0), (rows - 1, 1.0, 1.0)] {
                let pole = Vec3::new(0.0, 0.0, z * (m.radius + ring(j)));
                for i in 0..cols {
                    let p = mesh.positions.len() as u32;
                    mesh.positions.push(pole);
                    mesh.uvs.push(Vec2::new((i as f32 + 1.0) / w as f32, v));
                    let t = if z < 0.0 { [at(i, j), p, at(i + 1, j)] } else { [at(i, j), at(i + 1, j), p] };
                    mesh.triangles.push(t);
                }
            }
        }
        mesh
    }
}

/// One view of the curved surface: a fragment on the drawn shell, the eye vector a renderer
/// computes there, and where the ray truly lands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvedSample {
    /// The fragment's UV on the drawn shell.
    pub uv: Vec2,
    /// The tangent-space direction toward the eye a per-pixel technique is given (normalised, see
    /// the module docs).
    pub eye: Vec3,
    /// The angle between the eye and the shell's normal at the fragment, degrees.
    pub theta: f32,
    /// The UV where the ray through the fragment first meets the relief, or `None` when it leaves
    /// the relief's slab without meeting it (a silhouette).
    pub truth: Option<Vec2>,
    /// The drawn shell's normal curvatures along `+u, +v` at the fragment ([`Curved::curvature`]):
    /// what a curvature-aware technique is told of the surface (renderers derive it per vertex).
    pub curvature: Vec2,
    /// The drawn shell's world length per UV unit at the fragment ([`Curved::stretch`]).
    pub stretch: Vec2,
}

/// A displaced curved surface and its drawn shell, ready for view samples.
pub struct CurvedTruth {
    base: Curved,
    amplitude: f32,
    size: (u32, u32),
    relief: Scene,
    shell: Scene,
}

impl std::fmt::Debug for CurvedTruth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CurvedTruth").field("base", &self.base).field("amplitude", &self.amplitude).finish()
    }
}

impl CurvedTruth {
    /// Builds the displaced relief and the drawn shell of `surface` on `base`.
    ///
    /// # Errors
    /// [`TruthError::NotFinite`] when the mapping makes a position that is not finite.
    pub fn new(surface: &Surface, base: Curved) -> Result<Self, TruthError> {
        let relief = Scene::new(base.triangulate(surface, None))?;
        let shell = Scene::new(base.triangulate(surface, Some(surface.amplitude())))?;
        Ok(Self { base, amplitude: surface.amplitude(), size: surface.field.size(), relief, shell })
    }

    /// The base surface.
    #[must_use]
    pub fn base(&self) -> Curved {
        self.base
    }

    /// The view of the fragment at `uv` from `theta` degrees off its normal, azimuth `phi`
    /// degrees from `+u`; `None` when another part of the surface hides the fragment from that
    /// eye (the torus's inner side).
    #[must_use]
    pub fn sample(&self, uv: Vec2, theta: f32, phi: f32) -> Option<CurvedSample> {
        let (t, b, n) = self.base.frame(uv);
        let (st, ct) = theta.to_radians().sin_cos();
        let (sp, cp) = phi.to_radians().sin_cos();
        self.sample_toward(uv, (t * (st * cp) + b * (st * sp) + n * ct).normalize())
    }

    /// The view of the fragment at `uv` from the world direction `toward_eye` (unit, on the
    /// normal's side); `None` when another part of the surface hides it, or for a direction
    /// below the tangent plane.
    #[must_use]
    pub fn sample_toward(&self, uv: Vec2, toward_eye: Vec3) -> Option<CurvedSample> {
        let (t, b, n) = self.base.frame(uv);
        let toward_eye = toward_eye.try_normalize()?;
        let ct = toward_eye.dot(n);
        if !(ct > 0.0) {
            return None;
        }
        let theta = ct.min(1.0).acos().to_degrees();
        let o = self.base.position(uv, self.amplitude);
        let far = 4.0 * self.base.reach(self.amplitude);
        let eye = o + toward_eye * far;
        let texel = 1.0 / self.size.0.max(self.size.1) as f32;
        // The drawn shell is a polyhedron through texel centres: a chord's sag moves its crossing
        // a little, even at grazing angles far less than two texels, so "first" is judged so.
        if let Some(front) = self.shell.first_hit(eye, -toward_eye) {
            if front.t < far - 2.0 * texel {
                return None;
            }
        }
        let s = self.base.stretch(uv, self.amplitude);
        let e = Vec3::new(toward_eye.dot(t) / s.x, toward_eye.dot(b) / s.y, toward_eye.dot(n));
        let truth = self.relief.first_hit(eye, -toward_eye).and_then(|h| {
            // A hit on another part of the surface (through a silhouette) is not this fragment's.
            let d = wrapped(h.uv - uv);
            (d.length() < 0.25).then_some(uv + d)
        });
        Some(CurvedSample {
            uv,
            eye: e.normalize(),
            theta,
            truth,
            curvature: self.base.curvature(uv, self.amplitude),
            stretch: s,
        })
    }

    /// A camera ray: where it first meets the drawn shell (its UV), the view a per-pixel
    /// technique gets there, and in `truth` the UV of the ray's own first hit on the relief
    /// (`None`: the ray shows the background); `None` when the ray misses the shell.
    #[must_use]
    pub fn pixel(&self, origin: Vec3, direction: Vec3) -> Option<CurvedSample> {
        let d = direction.try_normalize()?;
        let hit = self.shell.first_hit(origin, d)?;
        let uv = hit.uv;
        let mut s = self.sample_toward(uv, -d).unwrap_or(CurvedSample {
            uv,
            eye: Vec3::Z,
            theta: 90.0,
            truth: None,
            curvature: self.base.curvature(uv, self.amplitude),
            stretch: self.base.stretch(uv, self.amplitude),
        });
        // What this very ray shows: its first hit on the relief, wherever that is (past the
        // fragment's own silhouette it may be another part of the surface, or nothing).
        s.truth = self.relief.first_hit(origin, d).map(|h| h.uv);
        Some(s)
    }

    /// `count` seeded samples at `theta` degrees, uniform in UV over `v` in `v_range` (fractions of
    /// the surface's `v` extent), random azimuth; hidden fragments are skipped, so fewer may come
    /// back.
    #[must_use]
    pub fn samples(&self, theta: f32, count: usize, v_range: (f32, f32), rng: &mut SplitMix64) -> Vec<CurvedSample> {
        let range = self.base.uv_range();
        let mut out = Vec::with_capacity(count);
        for _ in 0..count {
            let u = rng.f32() * range.x;
            let v = (v_range.0 + rng.f32() * (v_range.1 - v_range.0)) * range.y;
            let phi = rng.f32() * 360.0;
            if let Some(s) = self.sample(Vec2::new(u, v), theta, phi) {
                out.push(s);
            }
        }
        out
    }
}

/// `d` with each component brought into `[-1/2, 1/2]` modulo the field's period 1 (the field
/// tiles with period 1 in UV, whatever the mapping's repeat).
fn wrapped(d: Vec2) -> Vec2 {
    d - d.round()
}

/// The distance in texels of a `width x height` field between two UVs of a tiling field (the
/// shortest way round).
#[must_use]
pub fn wrapped_texel_error(a: Vec2, b: Vec2, width: u32, height: u32) -> f64 {
    let d = wrapped(a - b);
    f64::from((d * Vec2::new(width as f32, height as f32)).length())
}

#[cfg(test)]
mod tests {
    use super::*;
    use relief_field::{Edge, HeightField};

    fn flat_surface(amplitude: f32) -> Surface {
        Surface::new(HeightField::flat(32, 32, 0.5).unwrap(), amplitude, Edge::Wrap).unwrap()
    }

    #[test]
    fn frames_are_right_handed_and_stretch_matches_the_positions() {
        for base in [Curved::Sphere(SphereMapping::UNIT_EQUATOR), Curved::Torus(TorusMapping::UNIT_OUTER_EQUATOR)] {
            for uv in [Vec2::new(0.1, 0.3), Vec2::new(1.7, 0.55), Vec2::new(0.4, 0.9)] {
                let (t, b, n) = base.frame(uv);
                assert!((t.cross(b) - n).length() < 1e-5, "{base:?} {uv}");
                let h = 1e-3;
                let du = (base.position(uv + Vec2::new(h, 0.0), 0.0) - base.position(uv - Vec2::new(h, 0.0), 0.0)) / (2.0 * h);
                let dv = (base.position(uv + Vec2::new(0.0, h), 0.0) - base.position(uv - Vec2::new(0.0, h), 0.0)) / (2.0 * h);
                let s = base.stretch(uv, 0.0);
                assert!((du.length() - s.x).abs() < 2e-3 && (dv.length() - s.y).abs() < 2e-3, "{base:?} {uv}: {du} {dv} {s}");
                assert!(du.normalize().dot(t) > 0.9999 && dv.normalize().dot(b) > 0.9999);
            }
        }
        // The unit mappings are isometric at their equators.
        let s = Curved::Sphere(SphereMapping::UNIT_EQUATOR).stretch(Vec2::new(0.3, 0.5), 0.0);
        assert!((s - Vec2::ONE).length() < 1e-5, "{s}");
        let s = Curved::Torus(TorusMapping::UNIT_OUTER_EQUATOR).stretch(Vec2::new(0.3, 0.0), 0.0);
        assert!((s - Vec2::ONE).length() < 1e-5, "{s}");
        // The quadric holds the surface: a step of 0.02 UV along u drops the sphere's equator by
        // about a x^2 below its tangent plane.
        let base = Curved::Sphere(SphereMapping::UNIT_EQUATOR);
        let (uv, x) = (Vec2::new(0.3, 0.5), 0.02);
        let n = base.frame(uv).2;
        let drop = (base.position(uv, 0.0) - base.position(uv + Vec2::new(x, 0.0), 0.0)).dot(n);
        let q = base.quadric(uv, 0.0);
        assert!((drop - q.x * x * x).abs() < 1e-3 * drop, "{drop} vs {}", q.x * x * x);
        // The torus's inner equator is a saddle.
        let q = Curved::Torus(TorusMapping::UNIT_OUTER_EQUATOR).quadric(Vec2::new(0.3, 0.5), 0.0);
        assert!(q.x < 0.0 && q.y > 0.0, "{q}");
    }

    #[test]
    fn a_head_on_view_lands_where_it_looks_and_a_grazing_view_misses_the_relief() {
        // A flat field at half height: the relief is a smooth shell 0.02 below the drawn one.
        for base in [Curved::Sphere(SphereMapping::UNIT_EQUATOR), Curved::Torus(TorusMapping::UNIT_OUTER_EQUATOR)] {
            let truth = CurvedTruth::new(&flat_surface(0.04), base).unwrap();
            // The sphere's equator is at v = 1/2, the torus's outer equator at v = 0.
            let uv = Vec2::new(0.6, if base.name() == "sphere" { 0.5 } else { 0.0 });
            let s = truth.sample(uv, 0.0, 0.0).unwrap();
            assert!((s.eye - Vec3::Z).length() < 1e-4, "{:?}", s.eye);
            let hit = s.truth.unwrap();
            assert!(wrapped_texel_error(hit, uv, 32, 32) < 0.05, "{base:?}: {hit} vs {uv}");
            // At 30 degrees on the outer equator, the ray drops 0.02 and travels about
            // 0.02 tan 30 (a bit more, the surface curves away) along its azimuth.
            let s = truth.sample(uv, 30.0, 0.0).unwrap();
            let d = wrapped(s.truth.unwrap() - uv);
            assert!(d.x < -0.011 && d.x > -0.016 && d.y.abs() < 1e-3, "{base:?}: {d}");
            // Nearly tangent, the ray crosses the thin slab above the shell's curve and leaves it.
            let s = truth.sample(uv, 89.0, 0.0).unwrap();
            assert_eq!(s.truth, None, "{base:?}");
        }
    }

    #[test]
    fn the_torus_hides_its_inside_from_some_eyes() {
        let truth = CurvedTruth::new(&flat_surface(0.01), Curved::Torus(TorusMapping::UNIT_OUTER_EQUATOR)).unwrap();
        let mut rng = SplitMix64::new(3);
        let all = 400;
        let got = truth.samples(70.0, all, (0.0, 1.0), &mut rng);
        assert!(got.len() < all && got.len() > all / 2, "{}", got.len());
        assert!(got.iter().all(|s| s.eye.is_finite() && s.uv.is_finite()));
    }
}
