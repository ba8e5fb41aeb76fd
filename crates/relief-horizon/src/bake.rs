//! The two bakers: brute-force ray marching (the reference) and the convex-hull line sweep.

use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;
use relief_field::{Edge, Surface};

use crate::{HorizonError, HorizonMap, HorizonOptions, Method};

/// Bakes a horizon map of `surface` with `method` (see the crate docs for the definition).
#[must_use]
pub fn bake(surface: &Surface, options: &HorizonOptions, method: Method) -> HorizonMap {
    bake_with_progress(surface, options, method, &|_, _| {})
}

/// [`bake`] with [`Method::Sweep`].
#[must_use]
pub fn bake_sweep(surface: &Surface, options: &HorizonOptions) -> HorizonMap {
    bake(surface, options, Method::Sweep)
}

/// [`bake`] with [`Method::March`].
#[must_use]
pub fn bake_march(surface: &Surface, options: &HorizonOptions) -> HorizonMap {
    bake(surface, options, Method::March)
}

/// [`bake`], calling `progress(done, total)` after each direction (`total` = the direction count),
/// from the calling thread.
#[must_use]
pub fn bake_with_progress(
    surface: &Surface,
    options: &HorizonOptions,
    method: Method,
    progress: &(dyn Fn(u32, u32) + Sync),
) -> HorizonMap {
    let (w, h) = surface.field.size();
    let d = options.directions.count();
    let n = w as usize * h as usize * d as usize;
    let sin_alpha = match method {
        Method::March => {
            let mut sin_alpha = vec![0.0f32; n];
            for k in 0..d {
                let dir = Dir::new(surface, options, k);
                march_direction(surface, &dir, &mut sin_alpha);
                progress(k + 1, d);
            }
            sin_alpha
        }
        Method::Sweep => {
            // Every value is stored by a sweep (each direction's lines cover every texel).
            let out: Vec<AtomicU32> =
                (0..n).into_par_iter().with_min_len(1 << 16).map(|_| AtomicU32::new(0)).collect();
            for k in 0..d {
                let dir = Dir::new(surface, options, k);
                sweep_direction(surface, &dir, &out);
                progress(k + 1, d);
            }
            // In place (the same size and alignment): no second map.
            out.into_iter().map(|a| f32::from_bits(a.into_inner())).collect()
        }
    };
    HorizonMap { width: w, height: h, directions: options.directions, sin_alpha }
}

/// Direction `k` (`0..directions`) of [`bake_with_progress`]'s map alone, bit for bit: its
/// `width * height` values of `sin(alpha_k)`, row-major, row 0 at `v = 0` (the map's
/// `as_slice()[texel * directions + k]`).
///
/// A whole map holds every direction as `f32` (8.6 GB at 16384² with 8 directions); baking one
/// direction at a time and packing it straight into its output (a texture channel, an
/// ambient-occlusion sum) needs one direction's plane at a time.
///
/// # Errors
/// [`HorizonError::NoSuchDirection`] for `k` at or past the direction count.
pub fn bake_direction(surface: &Surface, options: &HorizonOptions, method: Method, k: u32) -> Result<Vec<f32>, HorizonError> {
    let d = options.directions.count();
    if k >= d {
        return Err(HorizonError::NoSuchDirection { index: k, directions: d });
    }
    let (w, h) = surface.field.size();
    let n = w as usize * h as usize;
    // The direction's own geometry, stored as a map of one direction (stride 1, slot 0).
    let dir = Dir { k: 0, d: 1, ..Dir::new(surface, options, k) };
    Ok(match method {
        Method::March => {
            let mut plane = vec![0.0f32; n];
            march_direction(surface, &dir, &mut plane);
            plane
        }
        Method::Sweep => {
            let out: Vec<AtomicU32> =
                (0..n).into_par_iter().with_min_len(1 << 16).map(|_| AtomicU32::new(0)).collect();
            sweep_direction(surface, &dir, &out);
            out.into_iter().map(|a| f32::from_bits(a.into_inner())).collect()
        }
    })
}

/// One direction in texel space: the ray advances one texel along the major axis `a` per step
/// and `m_step` texels across it (`|m_step| <= 1`).
struct Dir {
    /// Where this direction's values go: `out[texel * d + k]`.
    k: usize,
    d: usize,
    /// The major axis is x (columns).
    along_x: bool,
    la: i64,
    lb: i64,
    /// Step sign along the major axis.
    s: i64,
    /// Lines `b = c + m_line * a`.
    m_line: f64,
    /// Across change per forward step, `m_line * s`.
    m_step: f64,
    /// Steps per UV unit: a slope per step times this is a slope in UV units.
    per_uv: f64,
    amplitude: f64,
    edge: Edge,
    /// Periodic edges: how many steps a ray looks ahead.
    reach: i64,
    /// Steps allowed by the distance limit.
    limit: Option<i64>,
}

impl Dir {
    fn new(surface: &Surface, options: &HorizonOptions, k: u32) -> Self {
        let (w, h) = surface.field.size();
        let (c, s) = options.directions.direction(k);
        let (dx, dy) = (f64::from(w) * c, f64::from(h) * s);
        let along_x = dx.abs() >= dy.abs();
        let (da, db, la, lb) =
            if along_x { (dx, dy, w, h) } else { (dy, dx, h, w) };
        let step = if da > 0.0 { 1 } else { -1 };
        let m_line = db / da;
        let per_uv = da.abs();
        let (la, lb) = (i64::from(la), i64::from(lb));
        let reach = match surface.edge {
            Edge::Mirror => 2 * la.max(lb),
            _ => la.max(lb),
        };
        let limit = options.max_distance().map(|t| (f64::from(t) * per_uv + 1e-9).floor() as i64);
        Dir {
            k: k as usize,
            d: options.directions.count() as usize,
            along_x,
            la,
            lb,
            s: step,
            m_line,
            m_step: m_line * step as f64,
            per_uv,
            amplitude: f64::from(surface.amplitude()),
            edge: surface.edge,
            reach,
            limit,
        }
    }

    /// Physical height at major index `a`, minor coordinate `b` (texel units): relief-field's
    /// bilinear surface on the texel-centre line `a`.
    #[inline(always)]
    fn sample(&self, surface: &Surface, a: i64, b: f64) -> f64 {
        let b0 = floor(b);
        let f = b - b0;
        let bi = b0 as i64;
        // Both texels inside the field (the common case): one index, the second a stride on.
        if (0..self.la).contains(&a) && (0..self.lb - 1).contains(&bi) {
            let (w, stride) = if self.along_x { (self.la, self.la) } else { (self.lb, 1) };
            let at = if self.along_x { bi * w + a } else { a * w + bi } as usize;
            let data = surface.field.as_slice();
            let t0 = f64::from(data[at]);
            let v = if f == 0.0 { t0 } else { t0 + (f64::from(data[at + stride as usize]) - t0) * f };
            return self.amplitude * v;
        }
        let t0 = f64::from(self.texel(surface, a, bi));
        let v = if f == 0.0 { t0 } else { t0 + (f64::from(self.texel(surface, a, bi + 1)) - t0) * f };
        self.amplitude * v
    }

    /// The field's texel at major index `a`, minor `b`, as `HeightField::texel` reads it, without
    /// its divisions in the common cases: inside the field, or one period out under Wrap.
    #[inline(always)]
    fn texel(&self, surface: &Surface, a: i64, b: i64) -> f32 {
        let (i, j, w, h) =
            if self.along_x { (a, b, self.la, self.lb) } else { (b, a, self.lb, self.la) };
        let (i, j) = (self.fold(i, w), self.fold(j, h));
        surface.field.as_slice()[(j * w + i) as usize]
    }

    /// `x` resolved by the edge rule into `0..n`.
    #[inline(always)]
    fn fold(&self, x: i64, n: i64) -> i64 {
        if (0..n).contains(&x) {
            return x;
        }
        if self.edge == Edge::Wrap {
            if (n..2 * n).contains(&x) {
                return x - n;
            }
            if (-n..0).contains(&x) {
                return x + n;
            }
        }
        i64::from(self.edge.resolve(x, n as u32))
    }

    #[inline]
    fn texel_index(&self, a: i64, b: i64) -> usize {
        let (i, j) = if self.along_x { (a, b) } else { (b, a) };
        let w = if self.along_x { self.la } else { self.lb };
        (j * w + i) as usize
    }

    /// Clamp edge: steps from `(a0, b0)` to the first sample past the border in both coordinates
    /// (from there the surface is constant), at most `la + lb` steps past the major-axis border.
    fn clamp_end(&self, a0: i64, b0: f64) -> i64 {
        let k_a = if self.s > 0 { self.la - a0 } else { a0 + 1 };
        let k_b = if self.m_step > 0.0 {
            ((self.lb - 1) as f64 - b0) / self.m_step
        } else if self.m_step < 0.0 {
            b0 / -self.m_step
        } else {
            f64::INFINITY
        };
        let cap = k_a + self.la + self.lb;
        let k_b = if k_b.is_finite() { (k_b.floor() as i64 + 1).min(cap) } else { cap };
        k_a.max(k_b)
    }

    /// Steps a ray from `(a0, b0)` may look ahead.
    fn ray_steps(&self, a0: i64, b0: f64) -> i64 {
        let edge = match self.edge {
            Edge::Clamp => self.clamp_end(a0, b0),
            _ => self.reach,
        };
        match self.limit {
            Some(t) => edge.min(t),
            None => edge,
        }
    }

    /// A maximum slope per step into `sin(alpha)`.
    #[inline]
    fn finish(&self, slope_step: f64) -> f32 {
        let mut slope = slope_step * self.per_uv;
        if self.limit.is_none() {
            // The far surface comes back up to the base plane (see the crate docs).
            slope = slope.max(0.0);
        }
        if slope.is_nan() {
            slope = 0.0;
        }
        // sin(atan(x)) without either call; past 1e150 x * x would overflow, and the answer
        // is +-1 in f32 long before that.
        let s = if slope.abs() < 1e150 { slope / (1.0 + slope * slope).sqrt() } else { slope.signum() };
        s as f32
    }
}

/// `x.floor()` for the finite coordinates here (well inside the i64 range), without the library
/// call the default x86-64 target makes for it (it has no rounding instruction).
#[inline]
fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

fn march_direction(surface: &Surface, dir: &Dir, out: &mut [f32]) {
    let w = surface.field.width() as usize;
    out.par_chunks_mut(w * dir.d).enumerate().for_each(|(j, row)| march_row(surface, dir, j, row));
}

/// Marches every texel of row `j` in `dir`, into `row` (`width * D` values, this direction's slot).
fn march_row(surface: &Surface, dir: &Dir, j: usize, row: &mut [f32]) {
    for i in 0..surface.field.width() as usize {
        let (a0, b0) = if dir.along_x { (i as i64, j as i64) } else { (j as i64, i as i64) };
        let h0 = dir.sample(surface, a0, b0 as f64);
        let steps = dir.ray_steps(a0, b0 as f64);
        let mut best = f64::NEG_INFINITY;
        for k in 1..=steps {
            let hk = dir.sample(surface, a0 + dir.s * k, b0 as f64 + dir.m_step * k as f64);
            let slope = (hk - h0) / k as f64;
            if slope > best {
                best = slope;
            }
        }
        row[i * dir.d + dir.k] = dir.finish(best);
    }
}

/// The reference march ([`Method::March`]) of the listed rows only: for each row of `rows`, in
/// order, its `width * D` values of `sin(alpha)`, laid out as in [`HorizonMap::as_slice`], equal
/// to those rows of [`bake_march`]'s map.
///
/// A full march is quadratic in the field's side; this checks a sweep of a map too large to march
/// whole, on a sample of its rows, and times the march per row.
///
/// # Errors
/// [`HorizonError::NoSuchRow`] for a row at or past the field's height (nothing is marched).
pub fn march_rows(surface: &Surface, options: &HorizonOptions, rows: &[u32]) -> Result<Vec<f32>, HorizonError> {
    let (w, h) = surface.field.size();
    if let Some(&row) = rows.iter().find(|&&r| r >= h) {
        return Err(HorizonError::NoSuchRow { row, height: h });
    }
    let d = options.directions.count();
    let mut out = vec![0.0f32; rows.len() * w as usize * d as usize];
    for k in 0..d {
        let dir = Dir::new(surface, options, k);
        out.par_chunks_mut(w as usize * d as usize)
            .zip(rows)
            .for_each(|(row, &j)| march_row(surface, &dir, j as usize, row));
    }
    Ok(out)
}

/// A texel on a line, seen from forward position `p` at its own height `h`, looking at the line's
/// samples beyond position `q` (`q = p` for a texel on the line; `q = p + NEAR` for one beside
/// it, whose nearest samples are taken on its own ray instead).
struct Receiver {
    p: usize,
    q: usize,
    h: f64,
    index: usize,
}

/// Samples a texel beside its line takes on its own ray before the line's samples take over: the
/// error of borrowing a neighbouring line's profile (at most half a texel across) falls off with
/// distance, so the near field, where it would be largest, is exact.
const NEAR: usize = 8;

#[derive(Default)]
struct Buffers {
    h: Vec<f64>,
    receivers: Vec<Receiver>,
    best: Vec<f64>,
    beside: Vec<Receiver>,
    best_beside: Vec<f64>,
    stack: Vec<Point>,
    hull: Vec<usize>,
    pending: Vec<(i64, i64, f64)>,
}

fn sweep_direction(surface: &Surface, dir: &Dir, out: &[AtomicU32]) {
    // Line c holds the texels (a, c + round(m_line a)); c spans every texel.
    // A diagonal of a square Wrap field without a distance limit closes on itself after one
    // period: line c and line c - lb are one cycle, swept once, one period ahead as every ray
    // looks (the pieces' longer profiles only repeated samples farther away, which are never
    // steeper than their nearer copies above the base plane, and below it the slope is clamped).
    let cycle = dir.edge == Edge::Wrap && dir.limit.is_none() && dir.la == dir.lb && dir.m_line.abs() == 1.0;
    let (lo, hi) = if cycle {
        (0, dir.lb - 1)
    } else {
        let ends = [0.0, dir.m_line * (dir.la - 1) as f64];
        let r = |x: f64| (x + 0.5).floor() as i64;
        (-r(ends[0].max(ends[1])), dir.lb - 1 - r(ends[0].min(ends[1])))
    };
    (lo..=hi).into_par_iter().for_each_init(Buffers::default, |buf, c| {
        sweep_line(surface, dir, c, cycle, buf);
        let on = buf.receivers.iter().zip(&buf.best);
        for (r, &best) in on.chain(buf.beside.iter().zip(&buf.best_beside)) {
            out[r.index * dir.d + dir.k].store(dir.finish(best).to_bits(), Ordering::Relaxed);
        }
    });
}

/// Sweeps line `c`; `cycle`: the whole wrapped diagonal through `(0, c)` (see [`sweep_direction`]).
fn sweep_line(surface: &Surface, dir: &Dir, c: i64, cycle: bool, buf: &mut Buffers) {
    buf.receivers.clear();
    buf.h.clear();
    buf.pending.clear();
    let mut a_back = None;
    let mut a_front = 0;
    // Receivers in forward order: a runs with the step sign.
    for step in 0..dir.la {
        let a = if dir.s > 0 { step } else { dir.la - 1 - step };
        let ma = dir.m_line * a as f64;
        let shift = floor(ma + 0.5);
        let mut b = c + shift as i64;
        if cycle {
            b = b.rem_euclid(dir.lb);
        } else if b < 0 || b >= dir.lb {
            continue;
        }
        a_back.get_or_insert(a);
        a_front = a;
        buf.pending.push((a, b, shift - ma));
    }
    let Some(a_back) = a_back else { return };
    let line_b = |a: i64| c as f64 + dir.m_line * a as f64;
    let span = (a_front - a_back) * dir.s;
    let n = match dir.edge {
        Edge::Clamp => dir.clamp_end(a_back, line_b(a_back)),
        _ => span + dir.limit.map_or(dir.reach, |t| t.min(dir.reach)),
    }
    .max(span)
        + 1;
    for q in 0..n {
        let a = a_back + dir.s * q;
        buf.h.push(dir.sample(surface, a, line_b(a)));
    }
    buf.beside.clear();
    buf.best_beside.clear();
    for &(a, b, delta) in &buf.pending {
        let p = ((a - a_back) * dir.s) as usize;
        let index = dir.texel_index(a, b);
        if delta == 0.0 {
            buf.receivers.push(Receiver { p, q: p, h: buf.h[p], index });
            continue;
        }
        // Beside the line: the near samples on the texel's own ray, exactly as the march takes them.
        let h0 = dir.sample(surface, a, b as f64);
        let steps = dir.ray_steps(a, b as f64);
        let mut near = f64::NEG_INFINITY;
        if steps >= NEAR as i64 {
            // The common case, the same arithmetic in the same order: the samples first, then
            // their slopes in one go (the divisions independent, so they vectorise), then the max.
            let mut hk = [0.0f64; NEAR];
            for (k, slot) in (1..).zip(hk.iter_mut()) {
                *slot = dir.sample(surface, a + dir.s * k, b as f64 + dir.m_step * k as f64);
            }
            let mut slopes = [0.0f64; NEAR];
            for (k, (slope, &hk)) in slopes.iter_mut().zip(&hk).enumerate() {
                *slope = (hk - h0) / (k + 1) as f64;
            }
            for &slope in &slopes {
                near = near.max(slope);
            }
        } else {
            for k in 1..=steps {
                let hk = dir.sample(surface, a + dir.s * k, b as f64 + dir.m_step * k as f64);
                near = near.max((hk - h0) / k as f64);
            }
        }
        buf.best_beside.push(near);
        buf.beside.push(Receiver { p, q: p + NEAR, h: h0, index });
    }
    buf.best.clear();
    buf.best.resize(buf.receivers.len(), f64::NEG_INFINITY);
    let window = match dir.edge {
        Edge::Clamp => dir.limit,
        _ => dir.limit.map(|t| t.min(dir.reach)),
    };
    // Those beside the line look at the line from NEAR samples on, up to the same window end.
    let n = buf.h.len();
    let far = buf.beside.iter().take_while(|r| r.q < n).count();
    let beside = &buf.beside[..far];
    match window {
        // No window: the hull of the samples ahead is the same for both kinds of receiver, so
        // one pass serves both.
        None => suffix_hulls(&buf.h, &buf.receivers, &mut buf.best, beside, &mut buf.best_beside, None, &mut buf.stack),
        Some(k) => {
            solve_windowed(&buf.h, &buf.receivers, true, k, &mut buf.stack, &mut buf.hull, &mut buf.best);
            solve_windowed(&buf.h, beside, false, k - NEAR as i64, &mut buf.stack, &mut buf.hull, &mut buf.best_beside);
        }
    }
}

/// The steepest slope per step from every receiver of one kind (`on_line`: the line's own, else
/// beside it) to the samples in its window, beyond `q` up to `q + window`.
fn solve_windowed(
    h: &[f64],
    recv: &[Receiver],
    on_line: bool,
    window: i64,
    stack: &mut Vec<Point>,
    hull: &mut Vec<usize>,
    best: &mut [f64],
) {
    if recv.is_empty() || window <= 0 {
        return;
    }
    let k = window as usize;
    if on_line {
        suffix_hulls(h, recv, best, &[], &mut [], Some(k), stack);
    } else {
        suffix_hulls(h, &[], &mut [], recv, best, Some(k), stack);
    }
    prefix_hulls(h, recv, k, hull, best);
}

/// A sample as the hulls hold it: its position (an integer, exact in f64) and height, side by side
/// so the hull tests read neither the profile nor convert an index.
type Point = (f64, f64);

/// The sample at position `q` of `h`.
#[inline]
fn point(h: &[f64], q: usize) -> Point {
    (q as f64, h[q])
}

/// `(hb - hp) / (qb - qp)` compared across two points b1, b2 seen from p: is slope to 2 >= slope
/// to 1? (Both lie ahead of p.) Positions are integers, so their differences are exact.
#[inline]
fn at_least_as_steep(p: f64, hp: f64, (x1, y1): Point, (x2, y2): Point) -> bool {
    (y2 - hp) * (x1 - p) >= (y1 - hp) * (x2 - p)
}

#[inline]
fn slope(p: f64, hp: f64, (x, y): Point) -> f64 {
    (y - hp) / (x - p)
}

/// The steepest slope from `(p, hp)` to the vertices `v(0..len)` of an upper convex hull, listed
/// from near to far; slopes along the hull rise then fall, so a binary search finds the top.
fn tangent(p: usize, hp: f64, len: usize, v: impl Fn(usize) -> Point) -> f64 {
    if len == 0 {
        return f64::NEG_INFINITY;
    }
    let p = p as f64;
    // The top is usually near (the next ridge): gallop out from the near end to bracket it, then
    // bisect the bracket.
    let (mut lo, mut hi) = (0, len - 1);
    let mut step = 1;
    while lo < hi {
        let probe = (lo + step - 1).min(hi - 1);
        if at_least_as_steep(p, hp, v(probe + 1), v(probe)) {
            hi = probe;
            break;
        }
        lo = probe + 1;
        step *= 2;
    }
    while lo < hi {
        let mid = (lo + hi) / 2;
        if !at_least_as_steep(p, hp, v(mid + 1), v(mid)) {
            // Strictly steeper further on: the top is beyond mid.
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    slope(p, hp, v(lo))
}

/// Timonen's sweep from the far end back: the stack is the upper hull of the samples ahead. It
/// serves the receivers on the line (`on`: the slope to the hull's first vertex once the sample
/// is pushed) and those beside it (`off`: a tangent query on the hull before), each list sorted by
/// `q`; the stack depends on the profile alone, so one pass serves both as two would. With
/// `block = Some(k)` the hull is restarted at the end of every block of `k` samples, so it only
/// holds the samples ahead within the receiver's block.
fn suffix_hulls(
    h: &[f64],
    on: &[Receiver],
    best_on: &mut [f64],
    off: &[Receiver],
    best_off: &mut [f64],
    block: Option<usize>,
    stack: &mut Vec<Point>,
) {
    stack.clear();
    let (mut r_on, mut r_off) = (on.len(), off.len());
    for q in (0..h.len()).rev() {
        if let Some(k) = block {
            if (q + 1) % k == 0 {
                stack.clear();
            }
        }
        if r_off > 0 && off[r_off - 1].q == q {
            r_off -= 1;
            let len = stack.len();
            let s = tangent(off[r_off].p, off[r_off].h, len, |x| stack[len - 1 - x]);
            best_off[r_off] = best_off[r_off].max(s);
        }
        // Pop what the new sample hides (Timonen's Algorithm 1), then push it.
        let (x, hp) = point(h, q);
        while stack.len() >= 2 {
            let (t1, t2) = (stack[stack.len() - 1], stack[stack.len() - 2]);
            if at_least_as_steep(x, hp, t1, t2) {
                stack.pop();
            } else {
                break;
            }
        }
        if r_on > 0 && on[r_on - 1].q == q {
            r_on -= 1;
            if let Some(&t) = stack.last() {
                best_on[r_on] = best_on[r_on].max(slope(x, hp, t));
            }
        }
        stack.push((x, hp));
    }
}

/// The part of a receiver's window that lies in the next block: the hull of a growing prefix of
/// that block, built forward, queried by binary search.
fn prefix_hulls(h: &[f64], recv: &[Receiver], k: usize, hull: &mut Vec<usize>, best: &mut [f64]) {
    let mut block = usize::MAX;
    let mut next = 0;
    for (i, r) in recv.iter().enumerate() {
        let b = r.q / k;
        if b != block {
            block = b;
            hull.clear();
            next = (b + 1) * k;
        }
        let last = (r.q + k).min(h.len() - 1);
        while next <= last {
            while hull.len() >= 2 {
                let (a, m) = (hull[hull.len() - 2], hull[hull.len() - 1]);
                // m on or below the chord a -> next: not on the upper hull.
                if (h[m] - h[a]) * (next - a) as f64 <= (h[next] - h[a]) * (m - a) as f64 {
                    hull.pop();
                } else {
                    break;
                }
            }
            hull.push(next);
            next += 1;
        }
        let s = tangent(r.p, r.h, hull.len(), |x| point(h, hull[x]));
        best[i] = best[i].max(s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Directions;

    /// Uniform numbers in [0, 1) from a xorshift generator seeded with `state`.
    fn xorshift(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Brute force over the same samples, for the 1D solvers.
    fn brute(h: &[f64], recv: &[Receiver], k: Option<usize>) -> Vec<f64> {
        recv.iter()
            .map(|r| {
                let end = k.map_or(h.len() - 1, |k| (r.q + k).min(h.len() - 1));
                (r.q + 1..=end).map(|q| slope(r.p as f64, r.h, point(h, q))).fold(f64::NEG_INFINITY, f64::max)
            })
            .collect()
    }

    #[test]
    fn hull_solvers_equal_brute_force_on_random_profiles() {
        let mut rnd = xorshift(0x9E37_79B9_7F4A_7C15);
        for trial in 0..400 {
            let n = 1 + (rnd() * 60.0) as usize;
            // Some profiles with plateaus and repeats, to exercise ties.
            let h: Vec<f64> =
                (0..n).map(|_| if trial % 3 == 0 { (rnd() * 4.0).floor() } else { rnd() }).collect();
            // At most one receiver per sample, on the line or beside it.
            let (mut on, mut off) = (Vec::new(), Vec::new());
            for q in 0..n {
                if rnd() < 0.7 {
                    let on_line = rnd() < 0.5;
                    let hr = if on_line { h[q] } else { rnd() * 1.5 - 0.2 };
                    let p = if on_line { q } else { q.saturating_sub((rnd() * 3.0) as usize) };
                    let list = if on_line { &mut on } else { &mut off };
                    list.push(Receiver { p, q, h: hr, index: list.len() });
                }
            }
            for k in [None, Some(1), Some(2), Some(3), Some(7), Some(100)] {
                let (mut best_on, mut best_off) = (vec![f64::NEG_INFINITY; on.len()], vec![f64::NEG_INFINITY; off.len()]);
                let (mut stack, mut hull) = (Vec::new(), Vec::new());
                suffix_hulls(&h, &on, &mut best_on, &off, &mut best_off, k, &mut stack);
                if let Some(k) = k {
                    prefix_hulls(&h, &on, k, &mut hull, &mut best_on);
                    prefix_hulls(&h, &off, k, &mut hull, &mut best_off);
                }
                for (kind, recv, best) in [("on", &on, &best_on), ("beside", &off, &best_off)] {
                    let want = brute(&h, recv, k);
                    for (i, (g, w)) in best.iter().zip(&want).enumerate() {
                        assert!(
                            g == w || (g - w).abs() < 1e-12,
                            "trial {trial} window {k:?} receiver {i} {kind}: got {g}, want {w}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn one_pass_for_both_kinds_equals_a_pass_each_bit_for_bit() {
        let mut rnd = xorshift(0x2545_F491_4F6C_DD1D);
        for trial in 0..400 {
            let n = 1 + (rnd() * 80.0) as usize;
            let h: Vec<f64> =
                (0..n).map(|_| if trial % 3 == 0 { (rnd() * 4.0).floor() } else { rnd() }).collect();
            // On the line at some samples, beside it NEAR samples on from others: both kinds
            // can meet at one sample.
            let on: Vec<Receiver> = (0..n)
                .filter(|_| rnd() < 0.3)
                .map(|q| Receiver { p: q, q, h: h[q], index: q })
                .collect();
            let mut off = Vec::new();
            for p in 0..n.saturating_sub(NEAR) {
                if rnd() < 0.7 {
                    off.push(Receiver { p, q: p + NEAR, h: rnd() * 1.5 - 0.2, index: p });
                }
            }
            let mut stack = Vec::new();
            let (mut a_on, mut a_off) = (vec![f64::NEG_INFINITY; on.len()], vec![-0.25; off.len()]);
            suffix_hulls(&h, &on, &mut a_on, &[], &mut [], None, &mut stack);
            suffix_hulls(&h, &[], &mut [], &off, &mut a_off, None, &mut stack);
            let (mut b_on, mut b_off) = (vec![f64::NEG_INFINITY; on.len()], vec![-0.25; off.len()]);
            suffix_hulls(&h, &on, &mut b_on, &off, &mut b_off, None, &mut stack);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a_on), bits(&b_on), "trial {trial}: on the line");
            assert_eq!(bits(&a_off), bits(&b_off), "trial {trial}: beside it");
        }
    }

    #[test]
    fn directions_are_exact_on_the_octants() {
        let d = Directions::Sixteen;
        assert_eq!(d.direction(4), (0.0, 1.0));
        assert_eq!(d.direction(8), (-1.0, 0.0));
        let (c, s) = d.direction(1);
        assert!((c - 22.5f64.to_radians().cos()).abs() < 1e-15 && s > 0.38);
    }

    #[test]
    fn one_direction_at_a_time_is_the_whole_maps_bit_for_bit() {
        use relief_field::HeightField;
        let field = HeightField::from_fn(11, 7, |i, j| ((i * 7 + j * 13 + i * j) % 17) as f32 / 17.0).unwrap();
        for edge in [Edge::Clamp, Edge::Wrap, Edge::Mirror] {
            let surface = Surface::new(field.clone(), 0.08, edge).unwrap();
            for d in [Directions::Four, Directions::Eight, Directions::Sixteen] {
                for options in [HorizonOptions::new(d), HorizonOptions::new(d).try_with_max_distance(0.3).unwrap()] {
                    for method in [Method::Sweep, Method::March] {
                        let map = bake(&surface, &options, method);
                        let n = d.count() as usize;
                        for k in 0..d.count() {
                            let plane = bake_direction(&surface, &options, method, k).unwrap();
                            let whole: Vec<u32> = map.as_slice().iter().skip(k as usize).step_by(n).map(|v| v.to_bits()).collect();
                            let one: Vec<u32> = plane.iter().map(|v| v.to_bits()).collect();
                            assert_eq!(one, whole, "{edge:?} {d:?} {options:?} {method:?} direction {k}");
                        }
                        assert_eq!(
                            bake_direction(&surface, &options, method, d.count()),
                            Err(HorizonError::NoSuchDirection { index: d.count(), directions: d.count() })
                        );
                    }
                }
            }
        }
        // A square wrapped field takes the diagonals' closed-cycle sweep.
        let square = Surface::new(HeightField::from_fn(8, 8, |i, j| ((i * 5 + j * 3) % 7) as f32 / 7.0).unwrap(), 0.1, Edge::Wrap).unwrap();
        let options = HorizonOptions::new(Directions::Eight);
        let map = bake(&square, &options, Method::Sweep);
        for k in 0..8 {
            let plane = bake_direction(&square, &options, Method::Sweep, k).unwrap();
            assert!(plane.iter().enumerate().all(|(t, v)| v.to_bits() == map.as_slice()[t * 8 + k as usize].to_bits()), "diagonal cycle {k}");
        }
    }
}
