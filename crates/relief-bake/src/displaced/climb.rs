//! The horizon search on the displaced mesh: the climb of rays and the walks along the cut of
//! the azimuth's plane (see the parent module's docs).

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::sync::atomic::Ordering;

use glam::{DVec3, Vec3};
use relief_truth::Triangulation;
use relief_truth::horizon::{HIGHEST_DEG, LOWEST_DEG};

use super::{DisplacedMesh, MAX_WALK, NONE};

/// The plane of one azimuth through the receiver `o` (normal `m = d x n`), and the elevations
/// seen from `o` in the `(d, n)` frame; only points within `reach` of `o` along `d` (the
/// horizontal distance in the tangent plane) count.
struct Cut<'a> {
    mesh: &'a Triangulation,
    o: DVec3,
    m: DVec3,
    d: DVec3,
    n: DVec3,
    reach: f64,
}

impl Cut<'_> {
    /// Vertex `v` relative to the receiver.
    fn at(&self, v: u32) -> DVec3 {
        self.mesh.positions[v as usize].as_dvec3() - self.o
    }

    /// Which side of the plane vertex `v` is on (on it counts as the positive side, the same in
    /// every triangle that shares it).
    fn side(&self, v: u32) -> bool {
        self.at(v).dot(self.m) >= 0.0
    }

    /// Where the edge `v w` (its ends on opposite sides) crosses the plane, relative to `o`.
    fn crossing(&self, v: u32, w: u32) -> DVec3 {
        let (p, q) = (self.at(v), self.at(w));
        let (sp, sq) = (p.dot(self.m), q.dot(self.m));
        p + (q - p) * (sp / (sp - sq))
    }

    /// Whether the crossing of edge `v w` lies within the reach.
    fn within(&self, v: u32, w: u32) -> bool {
        self.reach == f64::INFINITY || self.crossing(v, w).dot(self.d) <= self.reach
    }

    /// The elevation (unwrapped about `e`) of the point of the cut's piece from edge `a b`'s
    /// crossing (within the reach) to edge `x y`'s (beyond it) at the reach itself.
    fn at_reach(&self, a: u32, b: u32, x: u32, y: u32, e: f64) -> f64 {
        let (p, q) = (self.crossing(a, b), self.crossing(x, y));
        let (dp, dq) = (p.dot(self.d), q.dot(self.d));
        let t = if dq > dp { ((self.reach - dp) / (dq - dp)).clamp(0.0, 1.0) } else { 0.0 };
        self.elevation_of(p + (q - p) * t, e)
    }

    /// The elevation of the point where the edge `v w` (its ends on opposite sides) crosses the
    /// plane, unwrapped into `(e - pi, e + pi]`.
    fn elevation(&self, v: u32, w: u32, e: f64) -> f64 {
        self.elevation_of(self.crossing(v, w), e)
    }

    /// The elevation of point `x` (relative to `o`) in the `(d, n)` frame, unwrapped into
    /// `(e - pi, e + pi]`.
    fn elevation_of(&self, x: DVec3, e: f64) -> f64 {
        let mut delta = x.dot(self.n).atan2(x.dot(self.d)) - e;
        if delta > PI {
            delta -= TAU;
        } else if delta <= -PI {
            delta += TAU;
        }
        e + delta
    }
}

impl DisplacedMesh {
    /// The horizon (radians) from `o` (receiver vertex `v`) along `d`, normal `n`, over the
    /// surface within `reach` (world units, horizontal: along `d`; infinite for the whole mesh);
    /// the ray at the search's ceiling is cast first when `zenith` says to.
    pub(super) fn climb(&self, o: Vec3, d: Vec3, n: Vec3, v: u32, zenith: bool, reach: f32) -> f32 {
        const STEP: f32 = 2e-6;
        let (lowest, highest) = (LOWEST_DEG.to_radians(), HIGHEST_DEG.to_radians());
        let (dd, nd) = (d.as_dvec3(), n.as_dvec3());
        let cut = Cut { mesh: self.scene.mesh(), o: o.as_dvec3(), m: dd.cross(nd), d: dd, n: nd, reach: f64::from(reach) };
        // A ray at elevation `e` leaves the reach at `reach / cos(e)`.
        let tmax = |e: f32| if reach == f32::INFINITY { f32::INFINITY } else { reach / e.cos().max(1e-6) };
        // Straight up first, as relief-truth's bisection does: where something blocks the sky
        // around the normal (the far side of a torus's hole, a deep pit) the horizon is at its
        // ceiling, even where lower rays escape beneath the blocker.
        if zenith {
            let (sh, ch) = highest.sin_cos();
            self.rays.fetch_add(1, Ordering::Relaxed);
            if self.scene.occluded(o, d * ch + n * sh, tmax(highest)) {
                return highest;
            }
        }
        let mut e = lowest;
        // The receiver's own ridge, walked from its vertex: it saves the first ray.
        if let Some(top) = self.walk_from_vertex(&cut, v) {
            let next = (top as f32).max(e) + STEP;
            if next >= highest {
                return highest;
            }
            e = next;
        }
        let mut rays = 0u64;
        let result = loop {
            if rays >= 64 {
                // Far more ridges than a climb meets: finish by bisection.
                break self.bisect(o, d, n, e, highest, &mut rays, &tmax);
            }
            let (se, ce) = e.sin_cos();
            rays += 1;
            // Any blocking triangle will do: the walk finds the top of its ridge.
            let Some(hit) = self.scene.any_hit(o, d * ce + n * se, tmax(e)) else {
                break e;
            };
            let next = (self.walk(&cut, hit, f64::from(e)) as f32).max(e) + STEP;
            if next >= highest {
                break highest;
            }
            e = next;
        };
        self.rays.fetch_add(rays, Ordering::Relaxed);
        result
    }

    /// From the triangle `t0` that a ray at elevation `e` hit, follows the cut upward across
    /// neighbouring triangles while its elevation keeps rising, and returns the highest
    /// elevation reached (radians): the top of the ridge the ray ran into, a proven lower bound
    /// of the horizon. The cut is a polyline whose vertices are where it crosses triangle edges;
    /// the elevation along a straight piece is monotone, so its maxima are at those vertices.
    fn walk(&self, cut: &Cut<'_>, t0: u32, e: f64) -> f64 {
        let tri = cut.mesh.triangles[t0 as usize];
        let mut up: Option<(usize, f64)> = None;
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if cut.side(a) != cut.side(b) && cut.within(a, b) {
                let x = cut.elevation(a, b, e);
                if up.is_none_or(|u| x > u.1) {
                    up = Some((k, x));
                }
            }
        }
        match up {
            Some((edge, best)) => self.walk_on(cut, t0, edge, best, e),
            None => e,
        }
    }

    /// The walk starting at the receiver's vertex `v` itself (on the plane): from the incident
    /// triangle whose opposite edge the cut crosses ahead of `v`. `None` where no incident
    /// triangle has one (a boundary or a degenerate fan).
    fn walk_from_vertex(&self, cut: &Cut<'_>, v: u32) -> Option<f64> {
        let pv = cut.at(v);
        let range = self.fan_start[v as usize] as usize..self.fan_start[v as usize + 1] as usize;
        // Seen from just above v, the first piece of the cut starts straight below.
        let e = -FRAC_PI_2;
        for &t in &self.fan[range] {
            let tri = cut.mesh.triangles[t as usize];
            let Some(k) = (0..3).find(|&k| tri[k] == v) else { continue };
            let edge = (k + 1) % 3;
            let (a, b) = (tri[edge], tri[(edge + 1) % 3]);
            if cut.side(a) == cut.side(b) {
                continue;
            }
            let (p, q) = (cut.at(a), cut.at(b));
            let (sp, sq) = (p.dot(cut.m), q.dot(cut.m));
            if (p + (q - p) * (sp / (sp - sq)) - pv).dot(cut.d) <= 0.0 || !cut.within(a, b) {
                continue;
            }
            return Some(self.walk_on(cut, t, edge, cut.elevation(a, b, e), e));
        }
        None
    }

    /// The walk's loop: from triangle `cur`, whose cut leaves across `edge` at elevation `best`.
    fn walk_on(&self, cut: &Cut<'_>, mut cur: u32, mut edge: usize, mut best: f64, e: f64) -> f64 {
        let mut tri = cut.mesh.triangles[cur as usize];
        for _ in 0..MAX_WALK {
            let next = self.neighbours[cur as usize][edge];
            if next == NONE {
                break;
            }
            let (a, b) = (tri[edge], tri[(edge + 1) % 3]);
            let nt = cut.mesh.triangles[next as usize];
            let Some(shared) = (0..3).find(|&k| {
                let (x, y) = (nt[k], nt[(k + 1) % 3]);
                (x == a && y == b) || (x == b && y == a)
            }) else {
                break;
            };
            // The cut enters across the shared edge and leaves across the one other edge whose
            // ends lie on opposite sides.
            let third = nt[(shared + 2) % 3];
            let exit = if cut.side(nt[(shared + 1) % 3]) != cut.side(third) { (shared + 1) % 3 } else { (shared + 2) % 3 };
            let (x, y) = (nt[exit], nt[(exit + 1) % 3]);
            if cut.side(x) == cut.side(y) {
                break;
            }
            if !cut.within(x, y) {
                // The piece leaves the reach inside this triangle: its last point within is
                // where it crosses the reach.
                best = best.max(cut.at_reach(a, b, x, y, e));
                break;
            }
            let here = cut.elevation(x, y, e);
            if here < best {
                break;
            }
            best = here;
            cur = next;
            edge = exit;
            tri = nt;
        }
        best
    }

    /// The horizon between `lo` (blocked) and `hi` by bisection on shadow rays, each as long as
    /// `tmax` of its elevation allows.
    #[allow(clippy::too_many_arguments)]
    fn bisect(&self, o: Vec3, d: Vec3, n: Vec3, mut lo: f32, mut hi: f32, rays: &mut u64, tmax: &dyn Fn(f32) -> f32) -> f32 {
        let dir = |e: f32| {
            let (se, ce) = e.sin_cos();
            d * ce + n * se
        };
        *rays += 1;
        if self.scene.occluded(o, dir(hi), tmax(hi)) {
            return hi;
        }
        for _ in 0..22 {
            let mid = 0.5 * (lo + hi);
            *rays += 1;
            if self.scene.occluded(o, dir(mid), tmax(mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }
}
