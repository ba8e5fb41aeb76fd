//! The ground truth: the exact first intersection of the view ray with the bilinear surface.
//!
//! Independent of every other technique (no pyramid, no cones, none of their code): a 2D DDA walks
//! the cells the ray's footprint crosses, from the depth where the ray comes down to the field's
//! maximum, in `f64`. In each cell the gap `G(s) = h(x(s), y(s)) - z(s)` along the ray is exactly a
//! quadratic (the bilinear patch restricted to a line), so it is recovered from three evaluations
//! (`s = 0`, the middle and the end of the cell's stretch of ray), solved in closed form with the
//! cancellation-free root pair, and the smallest root is polished by bisection on the exact patch.
//! A cell whose highest corner is under the ray's lowest point over it is skipped without a solve.

use crate::{EXACT_MAX_CELLS, Estimate, RaySetup, Sampler};

pub(crate) fn exact(s: &Sampler<'_>, ray: &RaySetup, field_max: f32) -> Estimate {
    let (w, h) = (f64::from(s.field.width()), f64::from(s.field.height()));
    let sx = f64::from(ray.start.x) * w - 0.5;
    let sy = f64::from(ray.start.y) * h - 0.5;
    let dx = -f64::from(ray.delta.x) * w;
    let dy = -f64::from(ray.delta.y) * h;
    // Above the field's maximum nothing can be hit: start where the ray comes down to it.
    let mut t = (1.0 - f64::from(field_max)).clamp(0.0, 1.0);
    let floor_dir = |x: f64, d: f64| if d < 0.0 { x.ceil() - 1.0 } else { x.floor() };
    let mut ix = floor_dir(sx + t * dx, dx) as i64;
    let mut iy = floor_dir(sy + t * dy, dy) as i64;
    // Every cell the footprint crosses, but never more than the cap (see `EXACT_MAX_CELLS`).
    let cells = (dx.abs() + dy.abs()).ceil() as u64 + 8;
    let budget = cells.min(EXACT_MAX_CELLS);
    let mut samples = 0u32;
    for _ in 0..budget {
        let nx = if dx > 0.0 {
            ((ix + 1) as f64 - sx) / dx
        } else if dx < 0.0 {
            (ix as f64 - sx) / dx
        } else {
            f64::INFINITY
        };
        let ny = if dy > 0.0 {
            ((iy + 1) as f64 - sy) / dy
        } else if dy < 0.0 {
            (iy as f64 - sy) / dy
        } else {
            f64::INFINITY
        };
        let t_out = nx.min(ny).min(1.0).max(t);
        let c = [
            f64::from(s.texel(ix, iy)),
            f64::from(s.texel(ix + 1, iy)),
            f64::from(s.texel(ix, iy + 1)),
            f64::from(s.texel(ix + 1, iy + 1)),
        ];
        samples = samples.saturating_add(4);
        let top = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if top >= 1.0 - t_out {
            if let Some(th) = solve(&c, ix, iy, (sx, sy, dx, dy), t, t_out) {
                return Estimate::at_t(ray, th as f32, samples);
            }
        }
        if t_out >= 1.0 {
            t = 1.0;
            break;
        }
        if nx <= ny {
            ix += if dx > 0.0 { 1 } else { -1 };
        } else {
            iy += if dy > 0.0 { 1 } else { -1 };
        }
        t = t_out;
    }
    if t < 1.0 {
        // Out of cells: the ray is still above the surface at `t`, its last safe point.
        let mut e = Estimate::at_t(ray, t as f32, samples);
        e.exhausted = true;
        return e;
    }
    // At t = 1 the ray is at the bottom of the relief, never above the surface.
    Estimate::at_t(ray, 1.0, samples)
}

/// The gap between surface and ray at `t`, in the cell `(ix, iy)`.
fn gap(c: &[f64; 4], ix: i64, iy: i64, (sx, sy, dx, dy): (f64, f64, f64, f64), t: f64) -> f64 {
    let u = sx + t * dx - ix as f64;
    let v = sy + t * dy - iy as f64;
    let bottom = c[0] + (c[1] - c[0]) * u;
    let top = c[2] + (c[3] - c[2]) * u;
    (bottom + (top - bottom) * v) - (1.0 - t)
}

fn solve(c: &[f64; 4], ix: i64, iy: i64, ray: (f64, f64, f64, f64), t0: f64, t1: f64) -> Option<f64> {
    let g = |t: f64| gap(c, ix, iy, ray, t);
    let g0 = g(t0);
    if g0 >= 0.0 {
        return Some(t0);
    }
    let len = t1 - t0;
    let g1 = g(t1);
    if len <= 0.0 {
        return (g1 >= 0.0).then_some(t1);
    }
    let gm = g(t0 + 0.5 * len);
    // G(s) = a + b s + c s^2 with s in [0, 1] over the stretch.
    let a = g0;
    let b = 4.0 * gm - 3.0 * g0 - g1;
    let cc = 2.0 * (g0 - 2.0 * gm + g1);
    let mut root: Option<f64> = None;
    let mut take = |r: f64| {
        if r.is_finite() && (0.0..=1.0).contains(&r) && root.is_none_or(|x| r < x) {
            root = Some(r);
        }
    };
    if cc.abs() <= 1e-14 * (a.abs() + b.abs() + 1e-300) {
        if b != 0.0 {
            take(-a / b);
        }
    } else {
        let disc = b * b - 4.0 * a * cc;
        if disc >= 0.0 {
            let q = -0.5 * (b + disc.sqrt().copysign(b));
            take(q / cc);
            if q != 0.0 {
                take(a / q);
            }
        }
    }
    let mut hi = match root {
        Some(r) => t0 + r * len,
        None if g1 >= 0.0 => t1,
        None => return None,
    };
    // Polish: the root lies where g changes sign; bisection on the exact patch from below.
    let mut lo = t0.max(hi - 1e-6 * len.max(1e-12));
    if g(lo) >= 0.0 {
        lo = t0;
    }
    if g(hi) < 0.0 {
        // Rounding put the closed-form root just short: move to the end of a sign change.
        let mut h2 = hi;
        let step = 1e-9 * len.max(1e-12);
        for _ in 0..64 {
            h2 = (h2 + step).min(t1);
            if g(h2) >= 0.0 {
                break;
            }
        }
        if g(h2) < 0.0 {
            return None;
        }
        hi = h2;
    }
    for _ in 0..60 {
        let m = 0.5 * (lo + hi);
        if g(m) >= 0.0 {
            hi = m;
        } else {
            lo = m;
        }
    }
    Some(hi)
}
