//! The min-max pyramid over the bilinear surface's cells and the maximum-mipmap traversal (Tevs,
//! Ihrke & Seidel 2008) that never misses a surface.
//!
//! # The pyramid
//!
//! Level 0 has one entry per distinct cell (the cell layout: `Wrap` `w x h` entries, `Mirror`
//! `2w x 2h`, `Clamp` `(w + 1) x (h + 1)`, entry `(ex, ey)` for cell `(ex - 1, ey - 1)` under
//! `Clamp`, `(ex, ey)` otherwise). An entry holds the minimum and maximum of the cell's four corner
//! texels: a bilinear patch never leaves the range of its corners, so these bound the surface over
//! the cell exactly. Level `k + 1` has `ceil(n / 2)` entries per axis, each the min and max of its
//! (up to) four children. The top level is `1 x 1`.
//!
//! A level-`k` node covers cells `[n 2^k, (n + 1) 2^k)` of its tile (clipped to the period) for
//! tiled layouts; under `Clamp` it covers entries `[n 2^k, (n + 1) 2^k)`, i.e. cells one lower, and
//! the first and last nodes reach to infinity.
//!
//! # The traversal ([`Technique::MaxMip`](crate::Technique::MaxMip))
//!
//! In cell coordinates the ray is `x(t) = sx + t dx` (`sx = start.x * w - 0.5`,
//! `dx = -delta.x * w`, the same for `y`), height `1 - t`. State: `t = 0`, `level = top`, the cell
//! `(ix, iy)` holding the ray (on a boundary, the cell the ray enters: `ceil(x) - 1` when `dx < 0`,
//! `floor(x)` otherwise). Each iteration (at most `max_steps`):
//! 1. Take the level's node holding `(ix, iy)`, its cell range, and `t_exit`, the smallest `t`
//!    where the ray leaves that range (per axis `(hi - sx) / dx` or `(lo - sx) / dx`); fetch its
//!    maximum `H` (one sample).
//! 2. If `1 - t > H` (ray above the node): if `t_plane = 1 - H < t_exit`, move to `t = t_plane`
//!    (recompute the cell, clamped into the node) and descend one level; at level 0, go straight
//!    to the cell solve of step 3 (looping again could creep towards `H` in rounding). Else
//!    move to `t = t_exit`, step the cell across the exit axis (the other axis recomputed and
//!    clamped into the node) and ascend one level (up to the top).
//! 3. Else, above level 0, descend one level. At level 0, solve the cell exactly on
//!    `[t, min(t_exit, 1)]` (four texel fetches; see the cell solve in the crate source): a root is
//!    the hit. Otherwise move to `t_exit`, step the cell, ascend one level.
//! 4. If `t_exit >= 1` when leaving a node, the hit is at `t = 1`.
//!
//! If the budget runs out, the hit is the last `t` (a point above the surface) and
//! [`Hit::exhausted`](crate::Hit::exhausted) is set.

use relief_field::{Edge, HeightField};

use crate::cells::{Axis, CellRay, FAR, exit_t, solve_cell};
use crate::{Estimate, MapKind, ParallaxError, RaySetup, Sampler};

/// One level of a [`MinMaxPyramid`].
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// Entries along `u`.
    pub width: u32,
    /// Entries along `v`.
    pub height: u32,
    /// Minimum height per entry, row-major.
    pub min: Vec<f32>,
    /// Maximum height per entry, row-major.
    pub max: Vec<f32>,
}

/// Min and max heights of the bilinear surface per cell, and per block of `2^k x 2^k` cells.
#[derive(Debug, Clone, PartialEq)]
pub struct MinMaxPyramid {
    levels: Vec<Level>,
    ax: Axis,
    ay: Axis,
}

impl MinMaxPyramid {
    /// Builds the pyramid of `field` (read as `map`) under `edge`'s cell layout.
    #[must_use]
    pub fn new(field: &HeightField, edge: Edge, map: MapKind) -> Self {
        let s = Sampler { field, edge, depth_map: map == MapKind::Depth };
        let ax = Axis { n: field.width(), edge };
        let ay = Axis { n: field.height(), edge };
        let (ew, eh) = (ax.entries(), ay.entries());
        let mut min = Vec::with_capacity((ew * eh) as usize);
        let mut max = Vec::with_capacity((ew * eh) as usize);
        for ey in 0..eh {
            let cy = ay.cell_of_entry(ey);
            for ex in 0..ew {
                let cx = ax.cell_of_entry(ex);
                let c = [s.texel(cx, cy), s.texel(cx + 1, cy), s.texel(cx, cy + 1), s.texel(cx + 1, cy + 1)];
                min.push(c.iter().copied().fold(f32::INFINITY, f32::min));
                max.push(c.iter().copied().fold(f32::NEG_INFINITY, f32::max));
            }
        }
        let mut levels = vec![Level { width: ew, height: eh, min, max }];
        while levels.last().is_some_and(|l| l.width > 1 || l.height > 1) {
            let prev = levels.last().expect("nonempty");
            let (w, h) = (prev.width.div_ceil(2), prev.height.div_ceil(2));
            let mut min = vec![f32::INFINITY; (w * h) as usize];
            let mut max = vec![f32::NEG_INFINITY; (w * h) as usize];
            for y in 0..prev.height {
                for x in 0..prev.width {
                    let src = (y * prev.width + x) as usize;
                    let dst = ((y / 2) * w + x / 2) as usize;
                    min[dst] = min[dst].min(prev.min[src]);
                    max[dst] = max[dst].max(prev.max[src]);
                }
            }
            levels.push(Level { width: w, height: h, min, max });
        }
        Self { levels, ax, ay }
    }

    /// Rebuilds a pyramid from stored levels (as [`MinMaxPyramid::levels`] gave them) for a field
    /// of `field_size` texels under `edge`: the inverse of storing it, for caches.
    ///
    /// # Errors
    /// [`ParallaxError::BadParts`] when level 0 is not the cell layout's size, a level is not
    /// half the one below (rounding up) or the chain does not end at `1 x 1`, or a value is not
    /// finite or has `min > max`.
    pub fn from_levels(field_size: (u32, u32), edge: Edge, levels: Vec<Level>) -> Result<Self, ParallaxError> {
        let bad = |reason: String| ParallaxError::BadParts { map: "min-max pyramid", reason };
        let (ax, ay) = (Axis { n: field_size.0, edge }, Axis { n: field_size.1, edge });
        let mut want = (ax.entries(), ay.entries());
        if field_size.0 == 0 || field_size.1 == 0 || levels.is_empty() {
            return Err(bad(format!("no levels for a {}x{} field", field_size.0, field_size.1)));
        }
        for (k, l) in levels.iter().enumerate() {
            let n = u64::from(l.width) * u64::from(l.height);
            if (l.width, l.height) != want || l.min.len() as u64 != n || l.max.len() as u64 != n {
                return Err(bad(format!("level {k} is {}x{} with {} values, expected {}x{}", l.width, l.height, l.min.len(), want.0, want.1)));
            }
            if let Some(i) = (0..l.min.len()).find(|&i| !(l.min[i].is_finite() && l.max[i].is_finite() && l.min[i] <= l.max[i])) {
                return Err(bad(format!("level {k} entry {i} holds ({}, {})", l.min[i], l.max[i])));
            }
            want = (want.0.div_ceil(2), want.1.div_ceil(2));
        }
        let last = levels.last().expect("checked nonempty");
        if (last.width, last.height) != (1, 1) {
            return Err(bad(format!("the chain ends at {}x{}, not 1x1", last.width, last.height)));
        }
        Ok(Self { levels, ax, ay })
    }

    /// The levels, finest first.
    #[must_use]
    pub fn levels(&self) -> &[Level] {
        &self.levels
    }

    /// The edge rule the layout was built for.
    #[must_use]
    pub fn edge(&self) -> Edge {
        self.ax.edge
    }

    pub(crate) fn axes(&self) -> (Axis, Axis) {
        (self.ax, self.ay)
    }

    /// Maximum of the level-`k` node holding cell `(ix, iy)`.
    #[inline]
    pub(crate) fn max_at(&self, k: usize, ix: i64, iy: i64) -> f32 {
        let l = &self.levels[k];
        let nx = (self.ax.entry(ix) >> k).min(l.width - 1);
        let ny = (self.ay.entry(iy) >> k).min(l.height - 1);
        l.max[(ny * l.width + nx) as usize]
    }

    pub(crate) fn trace(&self, s: &Sampler<'_>, ray: &RaySetup, max_steps: u32) -> Estimate {
        let (ax, ay) = (self.ax, self.ay);
        let cr = CellRay::new(ray, ax.n, ay.n);
        let top = self.levels.len() - 1;
        let mut level = top;
        let mut t = 0.0f32;
        let (mut ix, mut iy) = cr.cell(0.0);
        ix = ax.canonical(ix);
        iy = ay.canonical(iy);
        let mut samples = 0u32;
        for _ in 0..max_steps {
            let (xlo, xhi) = ax.node_range(ix, level as u32);
            let (ylo, yhi) = ay.node_range(iy, level as u32);
            let tx = exit_t(cr.sx, cr.dx, xlo, xhi);
            let ty = exit_t(cr.sy, cr.dy, ylo, yhi);
            let t_exit = tx.min(ty);
            let hmax = self.max_at(level, ix, iy);
            samples += 1;
            let z = 1.0 - t;
            let below = if z > hmax {
                let t_plane = 1.0 - hmax;
                if t_plane < t_exit {
                    t = t_plane.max(t);
                    if level == 0 {
                        // At the cell's top inside the cell: solve now rather than loop again.
                        true
                    } else {
                        let (cx, cy) = cr.cell(t);
                        ix = ax.canonical(clamp_into(cx, xlo, xhi));
                        iy = ay.canonical(clamp_into(cy, ylo, yhi));
                        level -= 1;
                        continue;
                    }
                } else {
                    false
                }
            } else if level > 0 {
                level -= 1;
                continue;
            } else {
                true
            };
            if below {
                let corners = [s.texel(ix, iy), s.texel(ix + 1, iy), s.texel(ix, iy + 1), s.texel(ix + 1, iy + 1)];
                samples += 4;
                if let Some(th) = solve_cell(&cr, ix, iy, corners, t, t_exit.min(1.0)) {
                    return Estimate::at_t(ray, th, samples);
                }
            }
            if t_exit >= 1.0 {
                return Estimate::at_t(ray, 1.0, samples);
            }
            t = t_exit.max(t);
            (ix, iy) = step_cell(&cr, t, tx <= ty, (xlo, xhi), (ylo, yhi));
            ix = ax.canonical(ix);
            iy = ay.canonical(iy);
            level = (level + 1).min(top);
        }
        let mut e = Estimate::at_t(ray, t, samples);
        e.exhausted = true;
        e
    }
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

