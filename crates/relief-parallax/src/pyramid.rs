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

use crate::cells::{Axis, CellExit, CellRay, cell_exit, clamp_into, exit_t};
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

    /// A pyramid from its parts, e.g. as a cache read it back: the levels of a `width x height`
    /// field's cell layout under `edge`, finest first, as [`MinMaxPyramid::levels`] gives them.
    ///
    /// # Errors
    /// [`ParallaxError::BadMap`] for a zero-sized field, levels of other sizes than the layout's
    /// (level 0 one entry per cell, each next `ceil(n / 2)` per axis, up to `1 x 1`), a level whose
    /// `min` or `max` does not hold one value per entry, or a value that is not finite or a
    /// minimum above its maximum.
    pub fn from_levels(width: u32, height: u32, edge: Edge, levels: Vec<Level>) -> Result<Self, ParallaxError> {
        let bad = |reason: String| ParallaxError::BadMap { map: "min-max pyramid", reason };
        let (Some(ax), Some(ay)) = (Axis::of(width, edge), Axis::of(height, edge)) else {
            return Err(bad(format!("a {width}x{height} field has no cells")));
        };
        let (mut w, mut h) = (ax.entries(), ay.entries());
        for (k, l) in levels.iter().enumerate() {
            if (l.width, l.height) != (w, h) {
                return Err(bad(format!("level {k} is {}x{}, the layout's is {w}x{h}", l.width, l.height)));
            }
            let n = w as usize * h as usize;
            if l.min.len() != n || l.max.len() != n {
                return Err(bad(format!("level {k} holds {} minima and {} maxima for {n} entries", l.min.len(), l.max.len())));
            }
            if let Some(e) = (0..n).find(|&e| !(l.min[e].is_finite() && l.max[e].is_finite() && l.min[e] <= l.max[e])) {
                return Err(bad(format!("level {k} entry {e} has min {} and max {}", l.min[e], l.max[e])));
            }
            if (w, h) == (1, 1) && k + 1 < levels.len() {
                return Err(bad(format!("{} levels after the 1x1 top", levels.len() - k - 1)));
            }
            (w, h) = (w.div_ceil(2), h.div_ceil(2));
        }
        if levels.last().is_none_or(|l| (l.width, l.height) != (1, 1)) {
            return Err(bad(format!("{} levels do not reach the 1x1 top", levels.len())));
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

    /// `(width, height)` of the field the layout was built for, in texels.
    #[must_use]
    pub fn field_size(&self) -> (u32, u32) {
        (self.ax.n, self.ay.n)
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
            let node = ((xlo, xhi), (ylo, yhi));
            match cell_exit(s, &cr, (ax, ay), (ix, iy), t, t_exit, tx <= ty, node, below, &mut samples) {
                CellExit::Hit(th) => return Estimate::at_t(ray, th, samples),
                CellExit::Next { t: tn, cell } => (t, (ix, iy)) = (tn, cell),
            }
            level = (level + 1).min(top);
        }
        let mut e = Estimate::at_t(ray, t, samples);
        e.exhausted = true;
        e
    }
}
