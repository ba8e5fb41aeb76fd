//! The cells of the bilinear surface as the shader-side tracers (cone stepping, maximum mipmaps)
//! walk them, and the exact `f32` ray/patch solve inside one cell.
//!
//! Cell coordinates: `x = u * width - 0.5`, so texel centre `i` sits at `x = i` and cell `i` is
//! `[i, i + 1)`, the bilinear patch over texels `i` and `i + 1` (resolved by the edge rule).
//! Baked maps (pyramid, cones) store one entry per distinct cell:
//! * `Wrap`: `width` entries, entry `i mod width`, tiled.
//! * `Mirror`: `2 * width` entries, entry `i mod 2 width`, tiled (the mirrored pair is the period).
//! * `Clamp`: `width + 1` entries, entry `clamp(i, -1, width - 1) + 1`. Cell `-1` stretches to
//!   `-inf` and cell `width - 1` to `+inf`: beyond the border the surface is constant along that
//!   axis, which the clamped corners give exactly.

use relief_field::Edge;

use crate::Sampler;

/// Stands in for an infinite cell bound (kept finite so the arithmetic stays finite).
pub(crate) const FAR: i64 = 1 << 40;

/// One axis of the cell layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Axis {
    /// Texels along this axis.
    pub n: u32,
    pub edge: Edge,
}

impl Axis {
    /// The axis of `n` texels under `edge`: refused for `n = 0`, which no field has.
    pub fn of(n: u32, edge: Edge) -> Option<Self> {
        (n > 0).then_some(Self { n, edge })
    }

    /// Number of map entries along this axis.
    pub fn entries(&self) -> u32 {
        match self.edge {
            Edge::Clamp => self.n + 1,
            Edge::Wrap => self.n,
            Edge::Mirror => 2 * self.n,
        }
    }

    /// The period in cells, for tiled layouts.
    pub fn period(&self) -> Option<i64> {
        match self.edge {
            Edge::Clamp => None,
            Edge::Wrap => Some(i64::from(self.n)),
            Edge::Mirror => Some(2 * i64::from(self.n)),
        }
    }

    /// Brings a cell index into its canonical range (clamped layouts only: all cells beyond a
    /// border are the same cell).
    pub fn canonical(&self, i: i64) -> i64 {
        match self.edge {
            Edge::Clamp => i.clamp(-1, i64::from(self.n) - 1),
            _ => i,
        }
    }

    /// The map entry of cell `i`.
    pub fn entry(&self, i: i64) -> u32 {
        match self.period() {
            None => (i.clamp(-1, i64::from(self.n) - 1) + 1) as u32,
            Some(p) => i.rem_euclid(p) as u32,
        }
    }

    /// A representative cell of entry `e`.
    pub fn cell_of_entry(&self, e: u32) -> i64 {
        match self.edge {
            Edge::Clamp => i64::from(e) - 1,
            _ => i64::from(e),
        }
    }

    /// Entries at pyramid level `k`.
    pub fn entries_at(&self, k: u32) -> u32 {
        let mut n = self.entries();
        for _ in 0..k {
            n = n.div_ceil(2);
        }
        n
    }

    /// The cell range `[lo, hi)` of the level-`k` node holding cell `i` (in the tile of `i`).
    pub fn node_range(&self, i: i64, k: u32) -> (i64, i64) {
        let size = 1i64 << k;
        match self.period() {
            None => {
                let e = i64::from(self.entry(i));
                let node = e >> k;
                let last = i64::from(self.entries_at(k)) - 1;
                let lo = if node == 0 { -FAR } else { node * size - 1 };
                let hi = if node >= last { FAR } else { (node + 1) * size - 1 };
                (lo, hi)
            }
            Some(p) => {
                let tile = i.div_euclid(p);
                let local = i - tile * p;
                let node = local >> k;
                (tile * p + node * size, tile * p + ((node + 1) * size).min(p))
            }
        }
    }
}

/// The index of the cell holding coordinate `x` for a ray moving with `dx`: on a boundary, the
/// cell the ray is about to enter.
#[inline]
pub(crate) fn cell_index(x: f32, dx: f32) -> i64 {
    let c = if dx < 0.0 { x.ceil() - 1.0 } else { x.floor() };
    (c as f64).clamp(-(FAR as f64), FAR as f64) as i64
}

/// The `t` where a ray `x(t) = sx + t dx` leaves `[lo, hi)`, or a huge value if it never does.
#[inline]
pub(crate) fn exit_t(sx: f32, dx: f32, lo: i64, hi: i64) -> f32 {
    if dx > 0.0 {
        (hi as f32 - sx) / dx
    } else if dx < 0.0 {
        (lo as f32 - sx) / dx
    } else {
        f32::MAX
    }
}

/// A ray in cell coordinates: `x(t) = sx + t dx`, `y(t) = sy + t dy`, height `1 - t`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CellRay {
    pub sx: f32,
    pub sy: f32,
    pub dx: f32,
    pub dy: f32,
}

impl CellRay {
    pub fn new(ray: &crate::RaySetup, w: u32, h: u32) -> Self {
        let (w, h) = (w as f32, h as f32);
        Self {
            sx: ray.start.x * w - 0.5,
            sy: ray.start.y * h - 0.5,
            dx: -ray.delta.x * w,
            dy: -ray.delta.y * h,
        }
    }

    /// The cell at `t`.
    pub fn cell(&self, t: f32) -> (i64, i64) {
        (cell_index(self.sx + t * self.dx, self.dx), cell_index(self.sy + t * self.dy, self.dy))
    }
}

/// The smallest `t` in `[t0, t1]` where the ray is at or under the bilinear patch of cell
/// `(ix, iy)` with corners `h00, h10, h01, h11` (heights in `[0, 1]`), or `None`.
///
/// With `tx = x(t) - ix`, `ty = y(t) - iy` the patch is `h = h00 + e1 tx + e2 ty + k tx ty`
/// (`e1 = h10 - h00`, `e2 = h01 - h00`, `k = h00 - h10 - h01 + h11`), and the gap
/// `g(s) = h - (1 - t0 - s)` along `s = t - t0` is the quadratic `A + B s + C s^2`. The solve
/// works in the local `s` so that nothing large cancels, takes the stable root pair
/// `q = -(B + sign(B) sqrt(B^2 - 4AC)) / 2`, roots `q / C` and `A / q`, and keeps the smallest in
/// `[0, t1 - t0]`; when rounding loses a root that `g(t1 - t0) >= 0` proves exists, it returns the
/// bracket's end.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_cell(
    ray: &CellRay,
    ix: i64,
    iy: i64,
    corners: [f32; 4],
    t0: f32,
    t1: f32,
) -> Option<f32> {
    let [h00, h10, h01, h11] = corners;
    let e1 = h10 - h00;
    let e2 = h01 - h00;
    let k = h00 - h10 - h01 + h11;
    let px = (ray.sx + t0 * ray.dx) - ix as f32;
    let py = (ray.sy + t0 * ray.dy) - iy as f32;
    let (qx, qy) = (ray.dx, ray.dy);
    let a = h00 + e1 * px + e2 * py + k * px * py - (1.0 - t0);
    if a >= 0.0 {
        return Some(t0);
    }
    let s1 = (t1 - t0).max(0.0);
    let b = e1 * qx + e2 * qy + k * (px * qy + py * qx) + 1.0;
    let c = k * qx * qy;
    let g = |s: f32| a + s * (b + s * c);
    let mut best = f32::INFINITY;
    if c == 0.0 {
        if b > 0.0 {
            best = -a / b;
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let q = -0.5 * (b + disc.sqrt().copysign(b));
            for r in [q / c, if q != 0.0 { a / q } else { f32::INFINITY }] {
                if r.is_finite() && r >= 0.0 && r < best {
                    best = r;
                }
            }
        }
    }
    if best <= s1 {
        return Some(t0 + best);
    }
    if g(s1) >= 0.0 {
        return Some(t0 + s1);
    }
    None
}

/// Clamps a cell index into the node range `[lo, hi)`.
#[inline]
pub(crate) fn clamp_into(c: i64, lo: i64, hi: i64) -> i64 {
    c.clamp(lo, (hi - 1).max(lo))
}

/// The cell entered when the ray leaves the node `x in [xlo, xhi)`, `y in [ylo, yhi)` at `t` across
/// the x side (`across_x`) or the y side.
pub(crate) fn step_cell(
    cr: &CellRay,
    t: f32,
    across_x: bool,
    (xlo, xhi): (i64, i64),
    (ylo, yhi): (i64, i64),
) -> (i64, i64) {
    let (cx, cy) = cr.cell(t);
    if across_x {
        let ix = if cr.dx > 0.0 { xhi } else { xlo - 1 };
        (ix.clamp(-FAR, FAR), clamp_into(cy, ylo, yhi))
    } else {
        let iy = if cr.dy > 0.0 { yhi } else { ylo - 1 };
        (clamp_into(cx, xlo, xhi), iy.clamp(-FAR, FAR))
    }
}

/// Where a cell-walking iteration goes next (see [`cell_exit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum CellExit {
    /// The hit, at this ray parameter.
    Hit(f32),
    /// No hit here: the ray goes on at `t` in `cell` (canonical).
    Next {
        /// Where the ray leaves the node.
        t: f32,
        /// The cell it enters.
        cell: (i64, i64),
    },
}

/// The tail of an iteration of cone stepping and maximum-mipmap tracing, once the ray is in cell
/// `(ix, iy)` at `t` inside the node `(x range, y range)` that it leaves at `t_exit` (across the x
/// side when `across_x`). With `solve`, the cell is solved exactly on `[t, min(t_exit, 1)]` (four
/// texel fetches, counted in `samples`) and its root is the hit. Otherwise, or without a root, the
/// ray leaves the node: the hit is `t = 1` if `t_exit >= 1`; else the ray goes on at
/// `max(t_exit, t)` in the cell across the exit side.
#[allow(clippy::too_many_arguments)]
pub(crate) fn cell_exit(
    s: &Sampler<'_>,
    cr: &CellRay,
    (ax, ay): (Axis, Axis),
    (ix, iy): (i64, i64),
    t: f32,
    t_exit: f32,
    across_x: bool,
    (xr, yr): ((i64, i64), (i64, i64)),
    solve: bool,
    samples: &mut u32,
) -> CellExit {
    if solve {
        let corners = [s.texel(ix, iy), s.texel(ix + 1, iy), s.texel(ix, iy + 1), s.texel(ix + 1, iy + 1)];
        *samples += 4;
        if let Some(th) = solve_cell(cr, ix, iy, corners, t, t_exit.min(1.0)) {
            return CellExit::Hit(th);
        }
    }
    if t_exit >= 1.0 {
        return CellExit::Hit(1.0);
    }
    let t = t_exit.max(t);
    let (nx, ny) = step_cell(cr, t, across_x, xr, yr);
    CellExit::Next { t, cell: (ax.canonical(nx), ay.canonical(ny)) }
}
