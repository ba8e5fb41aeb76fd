//! Slope filters and the height-to-normal pass.

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use relief_field::{Edge, HeightField, Surface};

use crate::{NormalMap, SLOPE_MAX};

/// How slopes are estimated from neighbouring texels. Each is separable: a derivative kernel across
/// the slope's axis times a smoothing kernel along the other, normalised so that the derivative of
/// a linear ramp is its exact slope and the smoothing sums to 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// The lecture's central difference, `d_x = (s / 2) [h(i+1, j) - h(i-1, j)]`: no smoothing.
    Central,
    /// Sobel 3x3: derivative `[-1, 0, 1] / 2`, smoothing `[1, 2, 1] / 4`.
    #[default]
    Sobel3,
    /// Sobel 5x5: derivative `[-1, -2, 0, 2, 1] / 8`, smoothing `[1, 4, 6, 4, 1] / 16`.
    Sobel5,
    /// Scharr 3x3: derivative `[-1, 0, 1] / 2`, smoothing `[3, 10, 3] / 16` (the most
    /// rotation-invariant of the 3x3 kernels).
    Scharr3,
    /// Prewitt 3x3: derivative `[-1, 0, 1] / 2`, smoothing `[1, 1, 1] / 3`.
    Prewitt3,
}

impl Filter {
    /// Every filter, in the order of the docs.
    pub const ALL: [Filter; 5] = [Filter::Central, Filter::Sobel3, Filter::Sobel5, Filter::Scharr3, Filter::Prewitt3];

    /// The name the command line uses: `central`, `sobel3`, `sobel5`, `scharr`, `prewitt`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Filter::Central => "central",
            Filter::Sobel3 => "sobel3",
            Filter::Sobel5 => "sobel5",
            Filter::Scharr3 => "scharr",
            Filter::Prewitt3 => "prewitt",
        }
    }

    /// How many texels beyond the centre the kernel reads (1 or 2).
    #[must_use]
    pub fn radius(self) -> usize {
        if self == Filter::Sobel5 { 2 } else { 1 }
    }

    /// Taps of a radius-1 filter: the derivative weight of `h(i+1) - h(i-1)`, and the smoothing
    /// weights of the centre and of each side.
    fn taps1(self) -> Taps<1> {
        let (centre, side) = match self {
            Filter::Central => (1.0, 0.0),
            Filter::Scharr3 => (10.0 / 16.0, 3.0 / 16.0),
            Filter::Prewitt3 => (1.0 / 3.0, 1.0 / 3.0),
            _ => (0.5, 0.25),
        };
        Taps { deriv: [0.5], centre, side: [side] }
    }
}

/// A symmetric separable kernel of radius `R`: the derivative is
/// `sum_m deriv[m-1] (h(i+m) - h(i-m))` (antisymmetric, so a constant field gives exactly 0), the
/// smoothing `centre h(i) + sum_m side[m-1] (h(i+m) + h(i-m))`.
#[derive(Clone, Copy)]
struct Taps<const R: usize> {
    deriv: [f32; R],
    centre: f32,
    side: [f32; R],
}

/// Sobel 5x5: derivative `[-1, -2, 0, 2, 1] / 8`, smoothing `[1, 4, 6, 4, 1] / 16`.
const SOBEL5: Taps<2> = Taps { deriv: [0.25, 0.125], centre: 0.375, side: [0.25, 0.0625] };

impl std::fmt::Display for Filter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Filter {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Filter::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("unknown filter {s:?} (central, sobel3, sobel5, scharr, prewitt)"))
    }
}

/// Whether work is spread over rayon's threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Threads {
    /// Everything on the calling thread.
    Single,
    /// Rows spread over rayon's global pool.
    #[default]
    All,
}

/// Options of [`normal_map`] and [`slopes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct NormalOptions {
    /// The slope filter.
    pub filter: Filter,
    /// The field holds depths (white = deep): slopes are negated, as if `h` were `1 - h`.
    pub depth: bool,
    /// Single thread or all.
    pub threads: Threads,
}

/// The normal of every texel of `surface`: slopes by `opts.filter`, with reads past the border
/// answered by `surface.edge`, scaled by the physical `s = amplitude * width` (and `* height`
/// along `v`), then [`normal_from_slopes`](crate::normal_from_slopes).
///
/// Never fails and never gives NaN: a zero amplitude gives exactly `(0, 0, 1)` everywhere; a huge
/// one gives unit normals lying almost flat.
#[must_use]
pub fn normal_map(surface: &Surface, opts: &NormalOptions) -> NormalMap {
    let (w, h) = surface.field.size();
    // A zeroed buffer of the right length: the pass below finds nothing to resize, and the
    // buffer's pages are first touched by the threads that write them, not filled serially first.
    let mut map = NormalMap { width: w, height: h, normals: zeroed_vec3s(w as usize * h as usize) };
    normal_map_into(surface, opts, &mut map);
    map
}

/// `n` zero vectors, from zeroed memory: a large request is served by fresh zero pages that the
/// operating system maps in when they are first written, so nothing is filled up front.
fn zeroed_vec3s(n: usize) -> Vec<Vec3> {
    // `vec![0.0; k]` asks the allocator for zeroed memory (no fill loop).
    let floats = std::mem::ManuallyDrop::new(vec![0.0f32; 3 * n]);
    const { assert!(std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4) };
    if floats.capacity() != 3 * n {
        // Not the exact allocation `from_raw_parts` needs: take the plain path.
        drop(std::mem::ManuallyDrop::into_inner(floats));
        return vec![Vec3::ZERO; n];
    }
    advise_huge_pages(&floats);
    let ptr = floats.as_ptr().cast_mut().cast::<Vec3>();
    // SAFETY: the allocation holds 3n f32 = n Vec3 (glam's Vec3 is three f32, `repr(C)`, size 12
    // and align 4, checked above), every bit pattern of zeroes is a valid Vec3, and the layout
    // (12n bytes, align 4) is the one the allocation was made with, so the Vec may free it.
    unsafe { Vec::from_raw_parts(ptr, n, n) }
}

/// Asks Linux to back `buf`'s untouched pages with 2 MiB pages. A fresh 4096² map is 200 MB: in
/// 4 KiB pages that is 49,152 page faults, which made `normal_map` 2-3x slower than
/// [`normal_map_into`] with a reused buffer; in huge pages it is under a hundred, each zeroed by
/// the kernel in one go. Only the 2 MiB-aligned interior is advised (the advice covers whole
/// pages of the allocation, never memory beside it); it changes no contents, and where
/// transparent huge pages are off, or on other systems, it is a no-op and the map is the same.
fn advise_huge_pages(buf: &[f32]) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let start = buf.as_ptr() as usize;
        let end = start + std::mem::size_of_val(buf);
        let (first, last) = (start.next_multiple_of(HUGE), end / HUGE * HUGE);
        if last > first {
            // SAFETY: [first, last) lies inside `buf`'s allocation, which this thread owns;
            // MADV_HUGEPAGE only changes how its not yet faulted pages are backed, never what they
            // hold, so no Rust-visible memory changes. A refusal (EINVAL where THP is compiled
            // out) leaves the small pages: the result is ignored on purpose.
            unsafe {
                libc::madvise(first as *mut libc::c_void, last - first, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = buf;
}

/// [`normal_map`] written into `map`, reusing its buffer: no allocation (and none of the page
/// faults a fresh 4096^2 buffer costs) when `map` already holds as many texels, as it does when an
/// editor or a baker recomputes the normals of one field after each change of amplitude or
/// filter. `map` takes `surface`'s size whatever it held before.
pub fn normal_map_into(surface: &Surface, opts: &NormalOptions, map: &mut NormalMap) {
    let (w, h) = surface.field.size();
    map.width = w;
    map.height = h;
    map.normals.resize(w as usize * h as usize, Vec3::Z);
    run(surface, opts, 0, &mut map.normals, emit_normals);
}

/// Rows `rows` of [`normal_map`]'s map, bit for bit, as a map of `rows.len()` rows (its row 0 is
/// row `rows.start` of the whole): a strip, so that a map too large to hold as `Vec3`s (3 GiB at
/// 16384²) can be filtered and encoded a strip at a time. Rows past the field's height are left
/// out (an empty range, or one wholly past the end, gives a map of no rows: `width` x 0).
#[must_use]
pub fn normal_map_rows(surface: &Surface, opts: &NormalOptions, rows: std::ops::Range<u32>) -> NormalMap {
    let (w, h) = surface.field.size();
    let (start, end) = (rows.start.min(h), rows.end.min(h));
    let n = end.saturating_sub(start);
    let mut normals = zeroed_vec3s(w as usize * n as usize);
    run(surface, opts, start as usize, &mut normals, emit_normals);
    NormalMap { width: w, height: n, normals }
}

/// Negated slopes into unit normals, a row at a time.
fn emit_normals(gx: &[f32], gy: &[f32], out: &mut [Vec3]) {
    // Zipped slices, so this vectorises (square roots and divisions four at a time, then
    // the interleaved stores).
    for ((o, &x), &y) in out.iter_mut().zip(gx).zip(gy) {
        let t = 1.0 / (x * x + y * y + 1.0).sqrt();
        *o = Vec3::new(x * t, y * t, t);
    }
}

/// The physical slopes `(dz/du, dz/dv)` of every texel, as [`normal_map`] estimates them
/// (row-major, row 0 at `v = 0`). The normal of a texel is `normalize(-d_x, -d_y, 1)`.
#[must_use]
pub fn slopes(surface: &Surface, opts: &NormalOptions) -> Vec<Vec2> {
    let mut out = vec![Vec2::ZERO; surface.field.as_slice().len()];
    run(surface, opts, 0, &mut out, |gx, gy, out| {
        for ((o, &x), &y) in out.iter_mut().zip(gx).zip(gy) {
            *o = Vec2::new(-x + 0.0, -y + 0.0);
        }
    });
    out
}

/// The scale factor, signed for depth and capped so that squared slopes cannot overflow.
fn scale(surface: &Surface, depth: bool) -> Vec2 {
    let mut s = surface.scale_factor();
    let m = s.max_element();
    // A cap of both axes by the same factor keeps the direction of the slope.
    if !(m <= SLOPE_MAX) {
        s = if m.is_finite() {
            s * (SLOPE_MAX / m)
        } else {
            let (w, h) = surface.field.size();
            Vec2::new(w as f32, h as f32) * (SLOPE_MAX / w.max(h) as f32)
        };
    }
    if depth { -s } else { s }
}


/// Runs the filter over every row and turns each row's negated slopes into `T`s with
/// `emit(gx, gy, out)` (`gx[i], gy[i] = (-d_x, -d_y)` of texel `i`, `out` the row of the output),
/// written over `out` (one `T` per texel, row-major), whose row 0 is row `first` of the field.
fn run<T: Copy + Send>(surface: &Surface, opts: &NormalOptions, first: usize, out: &mut [T], emit: impl Fn(&[f32], &[f32], &mut [T]) + Sync) {
    let field = &surface.field;
    let w = field.width() as usize;
    let h = out.len() / w;
    debug_assert_eq!(out.len(), w * h);
    debug_assert!(first + h <= field.height() as usize);
    if h == 0 {
        return;
    }
    let s = scale(surface, opts.depth);
    let edge = surface.edge;
    let filter = opts.filter;
    // About 16k texels per task: enough to amortise rayon, small enough to balance.
    let rows_per_task = (16_384 / w).clamp(1, h);
    let task = |scratch: &mut Scratch, (t, chunk): (usize, &mut [T])| {
        for (r, row) in chunk.chunks_exact_mut(w).enumerate() {
            let j = first + t * rows_per_task + r;
            if filter == Filter::Sobel5 {
                filter_row::<2, T>(field, edge, j, SOBEL5, s, scratch, row, &emit);
            } else {
                filter_row::<1, T>(field, edge, j, filter.taps1(), s, scratch, row, &emit);
            }
        }
    };
    match opts.threads {
        Threads::Single => {
            let mut scratch = Scratch::default();
            out.chunks_mut(w * rows_per_task).enumerate().for_each(|c| task(&mut scratch, c));
        }
        Threads::All => {
            out.par_chunks_mut(w * rows_per_task).enumerate().for_each_init(Scratch::default, task);
        }
    }
}

/// Per-task buffers for one row: the column-filtered values, padded by the kernel radius, and the
/// row's two slopes before `emit`.
#[derive(Default)]
struct Scratch {
    smooth: Vec<f32>,
    deriv: Vec<f32>,
    gx: Vec<f32>,
    gy: Vec<f32>,
}

/// Filters row `j` of `field` with a radius-`R` separable kernel into `out` (one `T` per texel).
///
/// First the rows `j - R ..= j + R` (resolved by `edge`, so no per-texel branch) are combined per
/// column; then the padded row is combined across columns; then `emit` turns the slopes into
/// texels. Every loop runs over slices of exactly `w` elements, indexed by the loop counter alone,
/// so the bounds checks fold away and the loops vectorise; only the `R` pad texels at each end
/// look at `edge`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn filter_row<const R: usize, T>(
    field: &HeightField,
    edge: Edge,
    j: usize,
    taps: Taps<R>,
    s: Vec2,
    scratch: &mut Scratch,
    out: &mut [T],
    emit: &impl Fn(&[f32], &[f32], &mut [T]),
) {
    let w = field.width() as usize;
    let h = field.height();
    let row = |o: i64| &field.row(edge.resolve(j as i64 + o, h))[..w];
    let mid = row(0);
    let above: [&[f32]; R] = std::array::from_fn(|m| row(m as i64 + 1));
    let below: [&[f32]; R] = std::array::from_fn(|m| row(-(m as i64) - 1));
    let padded = w + 2 * R;
    scratch.smooth.resize(padded, 0.0);
    scratch.deriv.resize(padded, 0.0);
    scratch.gx.resize(w, 0.0);
    scratch.gy.resize(w, 0.0);
    let Scratch { smooth, deriv, gx, gy } = scratch;
    let (smooth, deriv) = (&mut smooth[..padded], &mut deriv[..padded]);
    {
        let (sc, dc) = (&mut smooth[R..R + w], &mut deriv[R..R + w]);
        if R == 1 {
            // The 3x3 filters in one fused pass (the common case, and the one the bandwidth
            // goal is set for).
            let (centre, side, d) = (taps.centre, taps.side[0], taps.deriv[0]);
            for ((((a, b), &c), &up), &down) in sc.iter_mut().zip(dc.iter_mut()).zip(mid).zip(above[0]).zip(below[0]) {
                *a = centre * c + side * (up + down);
                *b = 0.0 + d * (up - down);
            }
        } else {
            column_taps(taps, mid, &above, &below, sc, dc);
        }
    }
    for p in 1..=R {
        let left = R + edge.resolve(-(p as i64), w as u32) as usize;
        let right = R + edge.resolve((w - 1 + p) as i64, w as u32) as usize;
        smooth[R - p] = smooth[left];
        deriv[R - p] = deriv[left];
        smooth[R + w - 1 + p] = smooth[right];
        deriv[R + w - 1 + p] = deriv[right];
    }
    // The padded rows seen through windows of exactly `w`: `*_left[m][i]` is texel `i - m - 1`.
    let (smooth, deriv) = (&smooth[..padded], &deriv[..padded]);
    let smooth_left: [&[f32]; R] = std::array::from_fn(|m| &smooth[R - m - 1..][..w]);
    let smooth_right: [&[f32]; R] = std::array::from_fn(|m| &smooth[R + m + 1..][..w]);
    let deriv_left: [&[f32]; R] = std::array::from_fn(|m| &deriv[R - m - 1..][..w]);
    let deriv_right: [&[f32]; R] = std::array::from_fn(|m| &deriv[R + m + 1..][..w]);
    let deriv_mid = &deriv[R..][..w];
    let (gx, gy) = (&mut gx[..w], &mut gy[..w]);
    let (nsx, nsy) = (-s.x, -s.y);
    if R == 1 {
        let (centre, side, d) = (taps.centre, taps.side[0], taps.deriv[0]);
        let (sl, sr, dl, dr) = (smooth_left[0], smooth_right[0], deriv_left[0], deriv_right[0]);
        for ((((((x, y), &sl), &sr), &dl), &dr), &dm) in gx.iter_mut().zip(gy.iter_mut()).zip(sl).zip(sr).zip(dl).zip(dr).zip(deriv_mid) {
            // `+ 0.0` turns the -0.0 of a zero slope into +0.0, so a flat field is exactly
            // (0, 0, 1).
            *x = nsx * (0.0 + d * (sr - sl)) + 0.0;
            *y = nsy * (centre * dm + side * (dr + dl)) + 0.0;
        }
    } else {
        row_taps(taps, deriv_mid, &smooth_left, &smooth_right, &deriv_left, &deriv_right, gx, gy);
        for (x, y) in gx.iter_mut().zip(gy.iter_mut()) {
            *x = nsx * *x + 0.0;
            *y = nsy * *y + 0.0;
        }
    }
    emit(gx, gy, &mut out[..w]);
}

/// The column pass of a radius-`R` kernel, one pass per tap over whole rows (zipped slices, no
/// indexing, so each vectorises); the sums keep the order `centre + side[0] + side[1]` of a
/// per-texel loop.
fn column_taps<const R: usize>(taps: Taps<R>, mid: &[f32], above: &[&[f32]; R], below: &[&[f32]; R], sc: &mut [f32], dc: &mut [f32]) {
    for (a, &c) in sc.iter_mut().zip(mid) {
        *a = taps.centre * c;
    }
    dc.fill(0.0);
    for m in 0..R {
        let (side, d) = (taps.side[m], taps.deriv[m]);
        for (((a, b), &up), &down) in sc.iter_mut().zip(dc.iter_mut()).zip(above[m]).zip(below[m]) {
            *a += side * (up + down);
            *b += d * (up - down);
        }
    }
}

/// The row pass of a radius-`R` kernel over the padded column sums, one pass per tap.
#[allow(clippy::too_many_arguments)]
fn row_taps<const R: usize>(
    taps: Taps<R>,
    deriv_mid: &[f32],
    smooth_left: &[&[f32]; R],
    smooth_right: &[&[f32]; R],
    deriv_left: &[&[f32]; R],
    deriv_right: &[&[f32]; R],
    gx: &mut [f32],
    gy: &mut [f32],
) {
    gx.fill(0.0);
    for (y, &d) in gy.iter_mut().zip(deriv_mid) {
        *y = taps.centre * d;
    }
    for m in 0..R {
        let (d, side) = (taps.deriv[m], taps.side[m]);
        for ((x, &r), &l) in gx.iter_mut().zip(smooth_right[m]).zip(smooth_left[m]) {
            *x += d * (r - l);
        }
        for ((y, &r), &l) in gy.iter_mut().zip(deriv_right[m]).zip(deriv_left[m]) {
            *y += side * (r + l);
        }
    }
}


/// [`normal_map`] on the calling thread only.
#[must_use]
pub fn normal_map_single(surface: &Surface, filter: Filter) -> NormalMap {
    normal_map(surface, &NormalOptions { filter, depth: false, threads: Threads::Single })
}
