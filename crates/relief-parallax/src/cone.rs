//! Cone maps and cone stepping: exact cones (Dummer 2006, made correct under the bilinear
//! surface) and relaxed cones (Policarpo & Oliveira, GPU Gems 3 ch. 18).
//!
//! Units: a cone ratio `c` is UV distance per unit of normalised height (`h` in `[0, 1]`), so a
//! ray at height `z` above a cone's apex height may move `c * z` in UV before it can meet the
//! surface. Along the view ray the UV moves `r = |delta|` per unit of `t` (see the crate docs), so
//! a cone step is `tau = c * gap / (r + c)` in `t`. Ratios are capped at [`CONE_CAP`].
//!
//! # Exact cones ([`ConeMap`])
//!
//! Classic cone maps put the apex at a texel centre and ignore what the bilinear surface does
//! between centres, so a ray can pass through the surface where the interpolated relief rises
//! (Bán et al. 2024). Here the cones belong to the *cells* of the bilinear surface (the cell
//! layout of [`MinMaxPyramid`]), and the apex is the cell's top `H_C` (the maximum of its four
//! corners, which bounds the patch). The cone ratio of cell `C` is a proven lower bound of
//! `inf_q dist(q, C) / (h(q) - H_C)` over every surface point `q` higher than `H_C`:
//! * for each of the 8 neighbouring cells `R` with top above `H_C`: `1 / L_R`, where `L_R` bounds
//!   the slope of `R`'s patch (`sqrt(gu^2 + gv^2)`, `gu = max(|h10 - h00|, |h11 - h01|) * width`,
//!   `gv = max(|h01 - h00|, |h11 - h10|) * height`): the surface leaves `C`'s boundary, which is at
//!   most `H_C`, no faster than that;
//! * for every other cell `R`: `dist(R, C) / (max_R - H_C)`, found by a hierarchical search of the
//!   pyramid that skips every node whose bound `dist(node, C) / (max_node - H_C)` cannot beat the
//!   best ratio so far (instead of the O(N^4) brute force). Tiled layouts measure distances on the
//!   torus.
//!
//! So no point of the surface lies inside the cone of apex height `H_C` over any point of `C`,
//! and stepping by it never skips a surface.
//!
//! The map stores `(ratio, top)` per cell entry (two channels).
//!
//! ## The loop ([`Technique::Cone`](crate::Technique::Cone))
//!
//! In cell coordinates (as for maximum mipmaps) with `t = 0` and the cell `(ix, iy)` holding the
//! ray, each iteration (at most `max_steps`) takes the cell's range and `t_exit`, fetches
//! `(c, H)` (one sample) and, with `z = 1 - t`:
//! * if `z > H`: `ta = t + c (z - H) / (r + c)` (the cone step), `tb = min(t + (z - H), t_exit)`
//!   (inside the cell the surface is below `H`; `ta = t` when `r + c = 0`),
//!   `tn = min(max(ta, tb), 1)`. If `tn < t_exit` the ray reaches height `H` inside the cell:
//!   `t = tn` and the cell is solved at once (next item). If `ta <= t_exit` the ray leaves the cell:
//!   `t = t_exit`, and the cell steps across the exit axis. Otherwise the cone jumped past the
//!   cell: `t = ta` and the cell is recomputed from the position.
//! * else (or after reaching `H` inside the cell): solve the cell exactly on `[t, min(t_exit, 1)]` (four texel fetches); a root is the hit.
//!   Otherwise `t = t_exit` and the cell steps across the exit axis; if `t_exit >= 1` the hit is
//!   `t = 1`.
//!
//! Every step is either a proven-safe cone step or one cell of a DDA, so the loop ends at the
//! exact first intersection when the budget suffices; otherwise it returns its last (safe) point
//! with [`Hit::exhausted`](crate::Hit::exhausted).
//!
//! # Relaxed cones ([`RelaxedConeMap`])
//!
//! A relaxed cone (one ratio per texel, apex at the texel centre at its height) may contain
//! surface, as long as any ray reaching the apex from inside the cone crosses into the surface at
//! most once on the way: the step may then land inside the relief, but never past a whole
//! feature, and a bisection finds the crossing. The baker checks this per texel along 16
//! directions (azimuth `2 pi m / 16`), sampling the bilinear surface every half texel out to the
//! larger side of the map or 32 texels, whichever is less: with `q(r) = (h(p + r d) - h_p) / r`, a line of rise `k` per UV unit is
//! wrong exactly when some earlier sample lies under it and a later one over it, i.e. `k` in
//! `(min_{a<b} q_a, q_b)` for some `b`; the smallest `k >= 0` outside every such interval gives
//! the ratio `1 / k`. This is the published generator's rule evaluated on the bilinear surface
//! with sampled directions: approximate, and like every relaxed cone map it can miss features that
//! fall between the samples.
//!
//! ## The loop ([`Technique::RelaxedCone`](crate::Technique::RelaxedCone))
//!
//! `t_above = 0`, `t = 0`. Up to `cone_steps` times: sample `h = h(uv(t))` and the ratio `c` of the
//! texel holding `uv(t)` (`floor(u * width)`, `floor(v * height)`, resolved by the edge rule): two
//! samples. Let `g = (1 - t) - h`. If `g <= 0`, stop: the crossing is in `[t_above, t]`. Else
//! `t_above = t`, `t = min(t + c g / (r + c), 1)` (`t + g` when `r + c = 0`). Then, if the ray got under the surface,
//! `binary_steps` bisections of `[t_above, t]` exactly as in
//! [`Technique::Relief`](crate::Technique::Relief), the hit at the midpoint; if it never did, the
//! hit is `t_above` and [`Hit::exhausted`](crate::Hit::exhausted) is set.

use glam::Vec2;
use rayon::prelude::*;
use relief_field::{Edge, HeightField};

use crate::cells::{Axis, CellExit, CellRay, cell_exit, exit_t, step_cell};
use crate::pyramid::MinMaxPyramid;
use crate::techniques::bisect;
use crate::{Estimate, MapKind, ParallaxError, RaySetup, Sampler};

/// The largest cone ratio stored (UV units per unit height): wider cones step no further in
/// practice, and a finite cap keeps the shader arithmetic finite.
pub const CONE_CAP: f32 = 1.0e6;

/// Exact cones per cell of the bilinear surface: `(ratio, top)` per entry (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ConeMap {
    width: u32,
    height: u32,
    /// `(ratio, top)` per entry, row-major.
    data: Vec<[f32; 2]>,
    ax: Axis,
    ay: Axis,
}

impl ConeMap {
    /// Bakes the exact cone map of `field` (read as `map`) under `edge`.
    #[must_use]
    pub fn bake(field: &HeightField, edge: Edge, map: MapKind) -> Self {
        Self::bake_with(&MinMaxPyramid::new(field, edge, map), field, map)
    }

    /// Bakes with an existing pyramid of the same field, edge and map kind.
    #[must_use]
    pub fn bake_with(pyramid: &MinMaxPyramid, field: &HeightField, map: MapKind) -> Self {
        let (ax, ay) = pyramid.axes();
        let s = Sampler { field, edge: ax.edge, depth_map: map == MapKind::Depth };
        let (ew, eh) = (ax.entries(), ay.entries());
        let l0 = &pyramid.levels()[0];
        let corners = |cx: i64, cy: i64| [s.texel(cx, cy), s.texel(cx + 1, cy), s.texel(cx, cy + 1), s.texel(cx + 1, cy + 1)];
        let (fw, fh) = (field.width() as f64, field.height() as f64);
        let slope = |cx: i64, cy: i64| -> f64 {
            let [a, b, c, d] = corners(cx, cy).map(f64::from);
            let gu = (b - a).abs().max((d - c).abs()) * fw;
            let gv = (c - a).abs().max((d - b).abs()) * fh;
            (gu * gu + gv * gv).sqrt()
        };
        let data: Vec<[f32; 2]> = (0..ew * eh)
            .into_par_iter()
            .map(|idx| {
                let (ex, ey) = (idx % ew, idx / ew);
                let (cx, cy) = (ax.cell_of_entry(ex), ay.cell_of_entry(ey));
                let top = l0.max[idx as usize];
                let mut best = f64::from(CONE_CAP);
                // Neighbours: the surface rises from C's boundary at most at R's slope.
                for (ox, oy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                    let (rx, ry) = (ax.canonical(cx + ox), ay.canonical(cy + oy));
                    let e = (ay.entry(ry) * ew + ax.entry(rx)) as usize;
                    if l0.max[e] > top {
                        let l = slope(rx, ry);
                        if l > 0.0 {
                            best = best.min(1.0 / l);
                        }
                    }
                }
                let (cxr, cyr) = (ax.node_range(cx, 0), ay.node_range(cy, 0));
                // Hierarchical search over the pyramid for everything farther away.
                let levels = pyramid.levels();
                let mut stack = vec![(levels.len() - 1, 0u32, 0u32)];
                while let Some((k, nx, ny)) = stack.pop() {
                    let l = &levels[k];
                    let m = l.max[(ny * l.width + nx) as usize];
                    if m <= top {
                        continue;
                    }
                    let gx = gap(&ax, cxr, node_cells(&ax, nx, k as u32));
                    let gy = gap(&ay, cyr, node_cells(&ay, ny, k as u32));
                    if k == 0 && gx == 0 && gy == 0 {
                        continue; // C itself or a neighbour: handled above.
                    }
                    let dist = ((gx as f64 / fw).powi(2) + (gy as f64 / fh).powi(2)).sqrt();
                    let bound = dist / f64::from(m - top);
                    if bound >= best {
                        continue;
                    }
                    if k == 0 {
                        best = bound;
                        continue;
                    }
                    let child = &levels[k - 1];
                    for (sx, sy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (cx2, cy2) = (2 * nx + sx, 2 * ny + sy);
                        if cx2 < child.width && cy2 < child.height {
                            stack.push((k - 1, cx2, cy2));
                        }
                    }
                }
                [best as f32, top]
            })
            .collect();
        Self { width: ew, height: eh, data, ax, ay }
    }

    /// A cone map from its parts, e.g. as a cache read it back: `(ratio, top)` per entry of a
    /// `width x height` field's cell layout under `edge`, row-major, as [`ConeMap::as_slice`]
    /// gives them.
    ///
    /// # Errors
    /// [`ParallaxError::BadMap`] for a zero-sized field, a count other than the layout's entries,
    /// a ratio that is negative, above [`CONE_CAP`] or not a number, or a top that is not finite.
    pub fn from_parts(width: u32, height: u32, edge: Edge, data: Vec<[f32; 2]>) -> Result<Self, ParallaxError> {
        let bad = |reason: String| ParallaxError::BadMap { map: "cone map", reason };
        let (Some(ax), Some(ay)) = (Axis::of(width, edge), Axis::of(height, edge)) else {
            return Err(bad(format!("a {width}x{height} field has no cells")));
        };
        let (ew, eh) = (ax.entries(), ay.entries());
        if data.len() as u64 != u64::from(ew) * u64::from(eh) {
            return Err(bad(format!("{} entries, the layout has {ew}x{eh}", data.len())));
        }
        if let Some(e) = data.iter().position(|&[r, top]| !((0.0..=CONE_CAP).contains(&r) && top.is_finite())) {
            return Err(bad(format!("entry {e} is (ratio {}, top {})", data[e][0], data[e][1])));
        }
        Ok(Self { width: ew, height: eh, data, ax, ay })
    }

    /// Entries along `u` and `v` (the cell layout of [`MinMaxPyramid`]).
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// `(width, height)` of the field the layout was built for, in texels.
    #[must_use]
    pub fn field_size(&self) -> (u32, u32) {
        (self.ax.n, self.ay.n)
    }

    /// The edge rule the layout was built for.
    #[must_use]
    pub fn edge(&self) -> Edge {
        self.ax.edge
    }

    /// `(ratio, top)` per entry, row-major.
    #[must_use]
    pub fn as_slice(&self) -> &[[f32; 2]] {
        &self.data
    }

    #[inline]
    fn fetch(&self, ix: i64, iy: i64) -> [f32; 2] {
        self.data[(self.ay.entry(iy) * self.width + self.ax.entry(ix)) as usize]
    }

    pub(crate) fn trace(&self, s: &Sampler<'_>, ray: &RaySetup, max_steps: u32) -> Estimate {
        let (ax, ay) = (self.ax, self.ay);
        let cr = CellRay::new(ray, ax.n, ay.n);
        let r = ray.delta.length();
        let mut t = 0.0f32;
        let (mut ix, mut iy) = cr.cell(0.0);
        ix = ax.canonical(ix);
        iy = ay.canonical(iy);
        let mut samples = 0u32;
        for _ in 0..max_steps {
            let (xr, yr) = (ax.node_range(ix, 0), ay.node_range(iy, 0));
            let tx = exit_t(cr.sx, cr.dx, xr.0, xr.1);
            let ty = exit_t(cr.sy, cr.dy, yr.0, yr.1);
            let t_exit = tx.min(ty);
            let [c, top] = self.fetch(ix, iy);
            samples += 1;
            let z = 1.0 - t;
            if z > top {
                let ta = if r + c > 0.0 { t + c * (z - top) / (r + c) } else { t };
                let tb = (t + (z - top)).min(t_exit);
                let tn = ta.max(tb).min(1.0);
                if tn < t_exit {
                    // The ray reaches the cell's top inside the cell: solve it right away (going
                    // round the loop again could creep towards the top forever in rounding).
                    t = tn.max(t);
                } else if ta <= t_exit {
                    t = t_exit.max(t);
                    (ix, iy) = step_cell(&cr, t, tx <= ty, xr, yr);
                    ix = ax.canonical(ix);
                    iy = ay.canonical(iy);
                    continue;
                } else {
                    t = ta.min(1.0).max(t);
                    let (cx, cy) = cr.cell(t);
                    ix = ax.canonical(cx);
                    iy = ay.canonical(cy);
                    continue;
                }
            }
            match cell_exit(s, &cr, (ax, ay), (ix, iy), t, t_exit, tx <= ty, (xr, yr), true, &mut samples) {
                CellExit::Hit(th) => return Estimate::at_t(ray, th, samples),
                CellExit::Next { t: tn, cell } => (t, (ix, iy)) = (tn, cell),
            }
        }
        let mut e = Estimate::at_t(ray, t, samples);
        e.exhausted = true;
        e
    }
}

/// The cell range `[lo, hi)` of pyramid node `n` at level `k` (tile 0 for tiled layouts).
fn node_cells(a: &Axis, n: u32, k: u32) -> (i64, i64) {
    let rep = a.cell_of_entry((n << k).min(a.entries() - 1));
    a.node_range(rep, k)
}

/// The gap in cells between two cell ranges (0 when they touch or overlap), on the torus for tiled
/// layouts.
fn gap(a: &Axis, (lo1, hi1): (i64, i64), (lo2, hi2): (i64, i64)) -> i64 {
    let one = |s: i64| 0i64.max(lo2 + s - hi1).max(lo1 - (hi2 + s));
    match a.period() {
        None => one(0),
        Some(p) => one(-p).min(one(0)).min(one(p)),
    }
}

/// Relaxed cones, one ratio per texel (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RelaxedConeMap {
    width: u32,
    height: u32,
    edge: Edge,
    ratio: Vec<f32>,
}

/// Directions the relaxed-cone baker checks.
pub const RELAXED_DIRECTIONS: u32 = 16;

impl RelaxedConeMap {
    /// Bakes the relaxed cone map of `field` (read as `map`) under `edge`.
    #[must_use]
    pub fn bake(field: &HeightField, edge: Edge, map: MapKind) -> Self {
        let s = Sampler { field, edge, depth_map: map == MapKind::Depth };
        let (w, h) = field.size();
        let texel = Vec2::new(1.0 / w as f32, 1.0 / h as f32);
        // Out to the larger side of the map, at most 32 texels: a bound on the bake's cost, which
        // stays linear in the texel count (farther features can be missed: relaxed cones are
        // approximate anyway).
        let steps = 2 * w.max(h).min(32);
        let dirs: Vec<Vec2> = (0..RELAXED_DIRECTIONS)
            .map(|m| {
                let a = std::f32::consts::TAU * m as f32 / RELAXED_DIRECTIONS as f32;
                Vec2::new(a.cos(), a.sin())
            })
            .collect();
        // Half a texel of the finer axis per sample.
        let step = 0.5 * texel.x.min(texel.y);
        let ratio = (0..w * h)
            .into_par_iter()
            .map(|idx| {
                let (i, j) = (idx % w, idx / w);
                let p = Vec2::new((i as f32 + 0.5) * texel.x, (j as f32 + 0.5) * texel.y);
                let hp = s.texel(i64::from(i), i64::from(j));
                let mut k_max = 0.0f32;
                let mut spans: Vec<(f32, f32)> = Vec::with_capacity(steps as usize);
                for d in &dirs {
                    spans.clear();
                    let mut prefix_min = f32::INFINITY;
                    for n in 1..=steps {
                        let r = step * n as f32;
                        let q = (s.h(p + *d * r) - hp) / r;
                        if prefix_min < q {
                            spans.push((prefix_min, q));
                        }
                        prefix_min = prefix_min.min(q);
                    }
                    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let mut k = 0.0f32;
                    for &(lo, hi) in &spans {
                        if lo >= k {
                            break;
                        }
                        if hi > k {
                            k = hi;
                        }
                    }
                    k_max = k_max.max(k);
                }
                if k_max > 0.0 { (1.0 / k_max).min(CONE_CAP) } else { CONE_CAP }
            })
            .collect();
        Self { width: w, height: h, edge, ratio }
    }

    /// A relaxed cone map from its parts, e.g. as a cache read it back: one ratio per texel of a
    /// `width x height` field, row-major, read with `edge`, as [`RelaxedConeMap::as_slice`] gives
    /// them.
    ///
    /// # Errors
    /// [`ParallaxError::BadMap`] for a zero size, a count other than `width * height`, or a ratio
    /// that is negative, above [`CONE_CAP`] or not a number.
    pub fn from_parts(width: u32, height: u32, edge: Edge, ratio: Vec<f32>) -> Result<Self, ParallaxError> {
        let bad = |reason: String| ParallaxError::BadMap { map: "relaxed cone map", reason };
        if width == 0 || height == 0 || ratio.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(bad(format!("{} ratios for {width}x{height} texels", ratio.len())));
        }
        if let Some(i) = ratio.iter().position(|r| !(0.0..=CONE_CAP).contains(r)) {
            return Err(bad(format!("texel {i} has ratio {}", ratio[i])));
        }
        Ok(Self { width, height, edge, ratio })
    }

    /// `(width, height)`: one ratio per texel.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The edge rule the map is read with.
    #[must_use]
    pub fn edge(&self) -> Edge {
        self.edge
    }

    /// The ratios, row-major.
    #[must_use]
    pub fn as_slice(&self) -> &[f32] {
        &self.ratio
    }

    #[inline]
    fn fetch(&self, uv: Vec2) -> f32 {
        let fx = (uv.x * self.width as f32).floor();
        let fy = (uv.y * self.height as f32).floor();
        let i = self.edge.resolve((fx as f64).clamp(-1e15, 1e15) as i64, self.width);
        let j = self.edge.resolve((fy as f64).clamp(-1e15, 1e15) as i64, self.height);
        self.ratio[(j * self.width + i) as usize]
    }

    pub(crate) fn trace(&self, s: &Sampler<'_>, ray: &RaySetup, cone_steps: u32, binary_steps: u32) -> Estimate {
        let r = ray.delta.length();
        let (mut t_above, mut t) = (0.0f32, 0.0f32);
        let mut samples = 0u32;
        let mut under = false;
        for _ in 0..cone_steps {
            let uv = ray.at(t);
            let h = s.h(uv);
            let c = self.fetch(uv);
            samples += 2;
            let g = (1.0 - t) - h;
            if g <= 0.0 {
                under = true;
                break;
            }
            t_above = t;
            t = if r + c > 0.0 { (t + c * g / (r + c)).min(1.0) } else { (t + g).min(1.0) };
        }
        if !under {
            let mut e = Estimate::at_t(ray, t_above, samples);
            e.exhausted = true;
            return e;
        }
        if t == 0.0 {
            return Estimate::at_t(ray, 0.0, samples);
        }
        bisect(s, ray, (t_above, t), binary_steps, samples)
    }
}
