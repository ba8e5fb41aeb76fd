//! MikkTSpace, restructured for speed but step for step the same decisions as the reference.
//!
//! The reference finds neighbours with one global edge sort and builds groups by recursion over
//! the whole mesh. Here, every group lives around one welded vertex, so the work is done per
//! vertex *fan* (the good triangles around it, in triangle order).
//!
//! Almost every fan is *plain*: one manifold umbrella (every edge into the vertex shared by at
//! most one other fan triangle, checked by [`plain_umbrella`]), all triangles of one
//! handedness, no frames exactly opposite. Then the reference makes the whole fan one group,
//! and its frame is the normalised angle-weighted sum of its corners' projected tangents, with
//! no graph search. Every other fan takes the general path ([`general_fan`]), a literal per-fan
//! transcription of the reference's grouping.
//!
//! Plain fans are summed one of two ways:
//! - sequentially (one thread, or a small mesh): the triangle pass computes every corner's
//!   share as it goes and adds it to its vertex's [`FanSums`]. Triangle order is fan order.
//! - in parallel: the triangle pass keeps each triangle's frame, and [`PlainBatch`] gathers each
//!   fan's corners afterwards, vertex blocks side by side.
//!
//! Both, and the general path, evaluate a corner with the same [`corner`] and sum in fan order,
//! so every path gives a plain fan the same bits (tested): the result does not depend on the
//! thread count.
//!
//! The one global order dependency of the reference (the first group to reach a "group with
//! any" triangle fixes its handedness) is kept by a sequential pass, in the reference's seed
//! order, over the few fans that contain such triangles.
//!
//! Memory is the other half of speed: fresh pages cost more than the arithmetic here, so the
//! per-triangle data is a few flat arrays (no per-corner copies) and the output is written once.

use std::sync::atomic::AtomicU32;
use std::sync::atomic::Ordering::Relaxed;

use glam::Vec3;
use rayon::prelude::*;

use crate::{Faces, Mesh};

const NONE: u32 = u32::MAX;
/// Below this many triangles threading costs more than it saves.
const PARALLEL_MIN: usize = 20_000;
/// Vertices per parallel work item.
const BLOCK: usize = 2048;
/// Largest fan the plain path takes (its lane arrays and bit masks); larger ones are rare.
const LANES: usize = 16;

const DEGENERATE: u8 = 1;
const GROUP_WITH_ANY: u8 = 2;
const ORIENT: u8 = 4;
const QUAD_ONE_DEGENERATE: u8 = 8;
const QUAD_FIRST: u8 = 16;
const QUAD_SECOND: u8 = 32;

/// The two ways to halve a quad (see [`quad_halves`]), as local corners.
const HALVES: [[[u8; 3]; 2]; 2] = [[[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]]];
/// The quad corner each half of [`HALVES`] lacks.
const HALF_LACKS: [[u8; 2]; 2] = [[3, 1], [2, 0]];
/// Shape code of a whole triangle face in [`Layout::Mixed`].
const WHOLE: u8 = 4;

/// The reference's `normalize_or_zero`: only an all-zero (below `f32::MIN_POSITIVE`) vector stays.
#[inline]
fn nz(v: Vec3) -> Vec3 {
    if not_zero(v.x) || not_zero(v.y) || not_zero(v.z) {
        v * (v.dot(v).sqrt()).recip()
    } else {
        v
    }
}

#[inline]
fn not_zero(x: f32) -> bool {
    x.abs() > f32::MIN_POSITIVE
}

/// `acos` on [-1, 1] without branches, so the fan loops vectorise: Abramowitz and Stegun 4.4.46,
/// |error| < 2e-8 rad before f32 rounding. The reference takes an f64 `acos` of the same f32
/// cosine; the corner weights differ by about 1e-7 relative, far below 0.01 degree.
#[inline(always)]
pub(crate) fn acos(x: f32) -> f32 {
    // The book's digits, more than f32 holds.
    #[allow(clippy::excessive_precision)]
    const C: [f32; 8] = [
        1.570_796_305_0,
        -0.214_598_801_6,
        0.088_978_987_4,
        -0.050_174_304_6,
        0.030_891_881_0,
        -0.017_088_125_6,
        0.006_670_090_1,
        -0.001_262_491_1,
    ];
    let a = x.abs();
    // Estrin's scheme: a short dependency chain, since the fan loops wait on it.
    let (a2, p01, p23, p45, p67) = (
        a * a,
        C[0] + C[1] * a,
        C[2] + C[3] * a,
        C[4] + C[5] * a,
        C[6] + C[7] * a,
    );
    let p = (p01 + p23 * a2) + (p45 + p67 * a2) * (a2 * a2);
    let r = (1.0 - a).sqrt() * p;
    if x < 0.0 { std::f32::consts::PI - r } else { r }
}

/// One fan corner's share, on plain lanes so the plain path's loop vectorises: the triangle's
/// first-order tangent `s` and bitangent `t` projected onto the plane of the vertex normal `n`
/// (`s` normalised, `t` not), and the angle at the corner between its two edges `e0` and `e1`
/// projected the same way. Both fan paths use it, so they agree bit for bit.
#[inline(always)]
fn corner(
    n: [f32; 3],
    s: [f32; 3],
    t: [f32; 3],
    e0: [f32; 3],
    e1: [f32; 3],
) -> ([f32; 3], [f32; 3], f32) {
    // `x - n.dot(x) * n`, evaluated as glam does.
    let project = |x: [f32; 3]| {
        let d = n[0] * x[0] + n[1] * x[1] + n[2] * x[2];
        [x[0] - d * n[0], x[1] - d * n[1], x[2] - d * n[2]]
    };
    let s = nz_lane(project(s));
    let t = project(t);
    let (u0, u1) = (nz_lane(project(e0)), nz_lane(project(e1)));
    let cos = u0[0] * u1[0] + u0[1] * u1[1] + u0[2] * u1[2];
    (s, t, acos(cos.clamp(-1.0, 1.0)))
}

/// [`nz`] on lanes, without branches: a kept vector is scaled by exactly 1.
#[inline(always)]
fn nz_lane([x, y, z]: [f32; 3]) -> [f32; 3] {
    let r = (x * x + y * y + z * z).sqrt().recip();
    let r = if not_zero(x) | not_zero(y) | not_zero(z) { r } else { 1.0 };
    [x * r, y * r, z * r]
}

/// The two halves of quad `c` (its four vertex indices) as local corner numbers: the shorter UV
/// diagonal, or on a tie the shorter position diagonal (the 0-2 one when those tie as well).
pub(crate) fn quad_halves(mesh: &Mesh, c: &[u32]) -> [[u8; 3]; 2] {
    HALVES[quad_diagonal(mesh, c) as usize]
}

/// 0 when quad `c` splits along its 0-2 diagonal, 1 along 1-3 (see [`quad_halves`]).
fn quad_diagonal(mesh: &Mesh, c: &[u32]) -> u8 {
    let tx = [0, 1, 2, 3].map(|i| mesh.uvs[c[i] as usize]);
    let l = [(2, 0), (3, 1)].map(|(a, b): (usize, usize)| {
        let d = [tx[a][0] - tx[b][0], tx[a][1] - tx[b][1]];
        d[0] * d[0] + d[1] * d[1]
    });
    // Both rules evaluated, no branch: the UV comparison is a coin toss on regular grids.
    let p = [0, 1, 2, 3].map(|i| Vec3::from(mesh.positions[c[i] as usize]));
    let d = [(2, 0), (3, 1)].map(|(a, b): (usize, usize)| (p[a] - p[b]).length_squared());
    let diag02 = (l[0] < l[1]) | (!(l[0] > l[1]) & (d[1] >= d[0]));
    (!diag02) as u8
}

/// Welds vertices with bit-identical position, normal and UV (-0 counts as +0, as `==` does):
/// `weld[v]` is the lowest vertex index with the same attributes.
fn weld(mesh: &Mesh) -> Vec<u32> {
    let threads = rayon::current_num_threads();
    let parts = if mesh.positions.len() < PARALLEL_MIN || threads == 1 { 1 } else { 2 * threads };
    weld_in_parts(mesh, parts.next_power_of_two().trailing_zeros().min(6))
}

/// [`weld`], in `2^bits` parts side by side (the same result for every `bits`).
fn weld_in_parts(mesh: &Mesh, bits: u32) -> Vec<u32> {
    let n = mesh.positions.len();
    let key = |v: usize| -> [u32; 8] {
        let p = mesh.positions[v];
        let q = mesh.normals[v];
        let t = mesh.uvs[v];
        // Adding 0.0 turns -0.0 into +0.0, so both weld as the reference's `==` does.
        [p[0], p[1], p[2], q[0], q[1], q[2], t[0], t[1]].map(|x| (x + 0.0).to_bits())
    };
    let hash = |v: usize| -> u64 {
        let mut h = 0x9E37_79B9_7F4A_7C15u64;
        for pair in key(v).chunks_exact(2) {
            let x = pair[0] as u64 | (pair[1] as u64) << 32;
            h = (h ^ x).wrapping_mul(0xFF51_AFD7_ED55_8CCD);
            h ^= h >> 31;
        }
        h
    };
    let same = |a: usize, b: usize| key(a) == key(b);
    if bits == 0 {
        let mut out = Vec::with_capacity(n);
        weld_among(0..n, hash, same, |_, w| out.push(w));
        return out;
    }
    // Equal vertices have equal hashes, so vertices split by the hash's top `bits` weld apart,
    // each part in index order (the lowest index still wins).
    let hashes: Vec<u64> = (0..n).into_par_iter().with_min_len(4096).map(hash).collect();
    let part = |v: usize| (hashes[v] >> (64 - bits)) as usize;
    let mut start = vec![0usize; (1 << bits) + 1];
    for v in 0..n {
        start[part(v) + 1] += 1;
    }
    for p in 0..1 << bits {
        start[p + 1] += start[p];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; n];
    for v in 0..n {
        let f = &mut fill[part(v)];
        order[*f] = v as u32;
        *f += 1;
    }
    // Each vertex is written by its own part only.
    let out: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(0)).collect();
    (0..1usize << bits).into_par_iter().for_each(|p| {
        let ids = order[start[p]..start[p + 1]].iter().map(|&v| v as usize);
        weld_among(ids, |v| hashes[v], same, |v, w| out[v].store(w, Relaxed));
    });
    out.into_iter().map(AtomicU32::into_inner).collect()
}

/// Welds the vertices `ids` (in increasing order) among themselves, calling `emit(v, lowest)`
/// with the lowest of them equal to each: one open-addressing table whose slots hold the hash's
/// high half over vertex index + 1 (0 = empty), so probing past other vertices rarely has to
/// fetch their attributes.
fn weld_among(
    ids: impl ExactSizeIterator<Item = usize>,
    hash: impl Fn(usize) -> u64,
    same: impl Fn(usize, usize) -> bool,
    mut emit: impl FnMut(usize, u32),
) {
    let cap = (2 * ids.len()).next_power_of_two().max(16);
    let mask = cap - 1;
    let mut table = vec![0u64; cap];
    // Hash a batch ahead and touch its slots first, so the cache misses of a batch overlap.
    const AHEAD: usize = 16;
    let mut batch = [(0usize, 0u64); AHEAD];
    let mut ids = ids.peekable();
    while ids.peek().is_some() {
        let mut m = 0;
        let mut touch = 0u64;
        for v in ids.by_ref().take(AHEAD) {
            let h = hash(v);
            batch[m] = (v, h);
            touch |= table[h as usize & mask];
            m += 1;
        }
        std::hint::black_box(touch);
        for &(v, h) in &batch[..m] {
            let tag = h >> 32 << 32;
            let mut slot = h as usize & mask;
            loop {
                let e = table[slot];
                if e == 0 {
                    table[slot] = tag | (v as u64 + 1);
                    emit(v, v as u32);
                    break;
                }
                let other = (e as u32 - 1) as usize;
                if e >> 32 << 32 == tag && same(other, v) {
                    emit(v, other as u32);
                    break;
                }
                slot = (slot + 1) & mask;
            }
        }
    }
}

/// Which mesh corners make up each triangle of the quad-split mesh.
enum Layout {
    /// Triangle `t` is corners `3t..3t + 3`.
    Triangles,
    /// Triangles `2q` and `2q + 1` are the halves of quad `q`, split along `diagonal[q]`.
    Quads(Vec<u8>),
    /// Per triangle: its face's first corner, and [`WHOLE`] or `diagonal * 2 + half`.
    Mixed(Vec<(u32, u8)>),
}

impl Layout {
    fn new(mesh: &Mesh) -> Self {
        match &mesh.faces {
            Faces::Triangles => Layout::Triangles,
            // The triangle pass fills in the diagonals (it reads the quads anyway).
            Faces::Quads => Layout::Quads(vec![0; mesh.indices.len() / 4]),
            Faces::Mixed(_) => {
                let mut tris = Vec::with_capacity(mesh.indices.len() / 2);
                mesh.for_each_face(|_, start, size| {
                    let s = start as u32;
                    if size == 3 {
                        tris.push((s, WHOLE));
                    } else {
                        let d = quad_diagonal(mesh, &mesh.indices[start..start + 4]);
                        tris.push((s, d * 2));
                        tris.push((s, d * 2 + 1));
                    }
                });
                Layout::Mixed(tris)
            }
        }
    }

    fn triangle_count(&self, mesh: &Mesh) -> usize {
        match self {
            Layout::Triangles => mesh.indices.len() / 3,
            Layout::Quads(d) => 2 * d.len(),
            Layout::Mixed(t) => t.len(),
        }
    }

    /// The face start and shape code of triangle `t`.
    #[inline]
    fn shape(&self, t: usize) -> (u32, u8) {
        match self {
            Layout::Triangles => (3 * t as u32, WHOLE),
            Layout::Quads(d) => (4 * (t as u32 >> 1), d[t >> 1] * 2 + (t & 1) as u8),
            Layout::Mixed(s) => s[t],
        }
    }

    /// The mesh corners of triangle `t`, in the reference's order.
    #[inline]
    fn corners(&self, t: usize) -> [u32; 3] {
        let (s, code) = self.shape(t);
        if code == WHOLE {
            [s, s + 1, s + 2]
        } else {
            HALVES[code as usize >> 1][code as usize & 1].map(|i| s + i as u32)
        }
    }

    /// For a quad half: the quad corner it lacks.
    fn lacks(&self, t: usize) -> u32 {
        let (s, code) = self.shape(t);
        s + HALF_LACKS[code as usize >> 1][code as usize & 1] as u32
    }
}

/// The quad-split mesh: per triangle its welded vertices, flags and first-order frame.
struct Tris {
    layout: Layout,
    /// Welded vertex ids of the corners.
    w: Vec<[u32; 3]>,
    flags: Vec<u8>,
    /// Normalised first-order tangent and bitangent, signed by orientation.
    st: Vec<[f32; 6]>,
}

impl Tris {
    fn len(&self) -> usize {
        self.flags.len()
    }

    /// The first-order frame of triangle `t`: kept, or (after a pass that did not keep them)
    /// computed again from the same inputs, so the same bits.
    fn frame(&self, mesh: &Mesh, t: usize) -> [f32; 6] {
        if let Some(st) = self.st.get(t) {
            return *st;
        }
        let w = self.w[t].map(|v| v as usize);
        triangle_frame(w.map(|v| mesh.positions[v]), w.map(|v| mesh.uvs[v])).1
    }
}

/// The flags and first-order frame (normalised tangent and bitangent, signed by orientation)
/// of one triangle from its corner positions `p` and UVs `tx`. Without branches: the triangle
/// pass runs it on lanes.
#[inline(always)]
fn triangle_frame(p: [[f32; 3]; 3], tx: [[f32; 2]; 3]) -> (u32, [f32; 6]) {
    let same = |a: [f32; 3], b: [f32; 3]| (a[0] == b[0]) & (a[1] == b[1]) & (a[2] == b[2]);
    let degenerate = same(p[0], p[1]) | same(p[1], p[2]) | same(p[2], p[0]);
    let d1 = [tx[1][0] - tx[0][0], tx[1][1] - tx[0][1]];
    let d2 = [tx[2][0] - tx[0][0], tx[2][1] - tx[0][1]];
    let v1 = [0, 1, 2].map(|c| p[1][c] - p[0][c]);
    let v2 = [0, 1, 2].map(|c| p[2][c] - p[0][c]);
    let signed = d1[0] * d2[1] - d1[1] * d2[0];
    let area = signed.abs();
    let s = [0, 1, 2].map(|c| (d2[1] * v1[c]) - (d1[1] * v2[c]));
    let t = [0, 1, 2].map(|c| (-d2[0] * v1[c]) + (d1[0] * v2[c]));
    let (ls, lt) = (
        (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt(),
        (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt(),
    );
    let sign = if signed > 0.0 { 1.0f32 } else { -1.0 };
    // `nz(x) * sign`, sharing the length.
    let unit = |x: [f32; 3], l: f32| {
        let r = if not_zero(x[0]) | not_zero(x[1]) | not_zero(x[2]) { l.recip() } else { 1.0 };
        x.map(|x| x * r * sign)
    };
    let (us, ut) = (unit(s, ls), unit(t, lt));
    let good = not_zero(area) & !degenerate;
    let st = [us[0], us[1], us[2], ut[0], ut[1], ut[2]].map(|x| if good { x } else { 0.0 });
    let gwa = !(not_zero(area) & not_zero(ls / area) & not_zero(lt / area));
    let flags = (gwa as u32 * GROUP_WITH_ANY as u32) | ((signed > 0.0) as u32 * ORIENT as u32);
    (if degenerate { DEGENERATE as u32 } else { flags }, st)
}

/// Splits faces into triangles and computes each triangle's welded corners, flags and frame.
/// How the triangle pass is cut and where the corners' shares go (see [`generate_with`]).
#[derive(Clone, Copy)]
struct Shares<'a> {
    /// Triangles per chunk (even, so no quad straddles two); chunks run side by side.
    chunk: usize,
    parallel: bool,
    /// The fan sums to add shares to; none: keep the triangle frames for [`PlainBatch`].
    sums: Option<&'a [FanSums]>,
    /// Per welded vertex, the one chunk holding all its triangles (or [`SHARED`]); none: one
    /// chunk holds everything.
    owner: Option<&'a [u32]>,
}

/// [`Shares::owner`] of a vertex whose triangles lie in more than one chunk.
const SHARED: u32 = NONE - 1;

/// [`Shares::owner`] for chunks of `chunk` triangles (a quad split over two chunks shares its
/// vertices).
fn owners(mesh: &Mesh, weld: &[u32], chunk: usize) -> Vec<u32> {
    let mut owner = vec![NONE; mesh.positions.len()];
    let mut t = 0;
    mesh.for_each_face(|_, start, size| {
        let (first, last) = (t / chunk, (t + size - 3) / chunk);
        let c = if first == last { first as u32 } else { SHARED };
        for &i in &mesh.indices[start..start + size] {
            let o = &mut owner[weld[i as usize] as usize];
            *o = if *o == NONE || *o == c { c } else { SHARED };
        }
        t += size - 2;
    });
    owner
}

fn triangles(mesh: &Mesh, weld: &[u32], shares: Shares) -> Tris {
    let mut layout = Layout::new(mesh);
    let count = layout.triangle_count(mesh);
    let mut w = vec![[0u32; 3]; count];
    let mut flags = vec![0u8; count];
    // Kept only when no fan is summed here: the few fans that are gathered otherwise (shared
    // between chunks, or general) compute their triangles' frames again.
    let keep = shares.sums.is_none();
    let mut st = vec![[0.0f32; 6]; if keep { count } else { 0 }];
    // Quads: this pass chooses each quad's diagonal, into `diag` (half a chunk per chunk).
    let mut diag = match &mut layout {
        Layout::Quads(d) => std::mem::take(d),
        _ => Vec::new(),
    };
    let quads = !diag.is_empty();
    let per_chunk = |chunk: usize, w: &mut [[u32; 3]], f: &mut [u8], st: &mut [[f32; 6]], diag: &mut [u8]| {
        let first = chunk * shares.chunk;
        // Lanes of triangles: gather, compute side by side, store.
        const L: usize = 8;
        for g in (0..w.len()).step_by(L) {
            let m = L.min(w.len() - g);
            // Per corner k: position, UV and normal, of the welded vertex (as the reference).
            let mut lane_p = [[[0.0f32; L]; 3]; 3];
            let mut lane_tx = [[[0.0f32; L]; 2]; 3];
            let mut lane_n = [[[0.0f32; L]; 3]; 3];
            let mut code = [WHOLE; L];
            for i in 0..m {
                let t = first + g + i;
                let c = if quads {
                    let (q, local) = (t / 2, (g + i) / 2);
                    if t.is_multiple_of(2) {
                        diag[local] = quad_diagonal(mesh, &mesh.indices[4 * q..4 * q + 4]);
                    }
                    code[i] = diag[local] * 2 + (t % 2) as u8;
                    HALVES[diag[local] as usize][t % 2].map(|k| 4 * q as u32 + k as u32)
                } else {
                    code[i] = layout.shape(t).1;
                    layout.corners(t)
                };
                let wt = c.map(|c| weld[mesh.indices[c as usize] as usize]);
                w[g + i] = wt;
                for k in 0..3 {
                    let v = wt[k] as usize;
                    let (p, tx) = (mesh.positions[v], mesh.uvs[v]);
                    (lane_p[k][0][i], lane_p[k][1][i], lane_p[k][2][i]) = (p[0], p[1], p[2]);
                    (lane_tx[k][0][i], lane_tx[k][1][i]) = (tx[0], tx[1]);
                    if shares.sums.is_some() {
                        let n = mesh.normals[v];
                        (lane_n[k][0][i], lane_n[k][1][i], lane_n[k][2][i]) = (n[0], n[1], n[2]);
                    }
                }
            }
            let mut lane_f = [0u32; L];
            let mut lane_st = [[0.0f32; L]; 6];
            let at = |a: &[[f32; L]; 3], i: usize| [a[0][i], a[1][i], a[2][i]];
            for i in 0..L {
                let p = [0, 1, 2].map(|k| at(&lane_p[k], i));
                let tx = [0, 1, 2].map(|k| [lane_tx[k][0][i], lane_tx[k][1][i]]);
                let (fl, frame) = triangle_frame(p, tx);
                lane_f[i] = fl;
                for c in 0..6 {
                    lane_st[c][i] = frame[c];
                }
            }
            for i in 0..m {
                let quad = match code[i] {
                    WHOLE => 0,
                    c if c & 1 == 0 => QUAD_FIRST,
                    _ => QUAD_SECOND,
                };
                f[g + i] = lane_f[i] as u8 | quad;
            }
            if keep {
                for i in 0..m {
                    st[g + i] = [0, 1, 2, 3, 4, 5].map(|c| lane_st[c][i]);
                }
            }
            let Some(sums) = shares.sums else {
                continue;
            };
            // Each corner's share, then added to its fan's sums in triangle order, which is the
            // fan order of `Fans`.
            let mut share = [[[0.0f32; L]; 7]; 3];
            for (j, share) in share.iter_mut().enumerate() {
                for i in 0..L {
                    let [p1, p0, p2] = [j, (j + 1) % 3, (j + 2) % 3].map(|k| at(&lane_p[k], i));
                    let sub = |a: [f32; 3], b: [f32; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
                    let s = [lane_st[0][i], lane_st[1][i], lane_st[2][i]];
                    let t = [lane_st[3][i], lane_st[4][i], lane_st[5][i]];
                    let (s, t, a) = corner(at(&lane_n[j], i), s, t, sub(p0, p1), sub(p2, p1));
                    let t = nz_lane(t);
                    for (c, x) in [s[0], s[1], s[2], t[0], t[1], t[2], a].into_iter().enumerate() {
                        share[c][i] = x;
                    }
                }
            }
            for i in (0..m).filter(|&i| lane_f[i] & DEGENERATE as u32 == 0) {
                for j in 0..3 {
                    let v = w[g + i][j] as usize;
                    // Only this chunk adds to a vertex it owns.
                    if shares.owner.is_none_or(|o| o[v] == chunk as u32) {
                        let x = |c: usize| share[j][c][i];
                        sums[v].add([x(0), x(1), x(2)], [x(3), x(4), x(5)], x(6));
                    }
                }
            }
        }
    };
    let size = shares.chunk;
    let diag_chunks: Vec<&mut [u8]> = if quads {
        diag.chunks_mut(size / 2).collect()
    } else {
        (0..count.div_ceil(size)).map(|_| &mut [][..]).collect()
    };
    let st_chunks: Vec<&mut [[f32; 6]]> = if keep {
        st.chunks_mut(size).collect()
    } else {
        (0..count.div_ceil(size)).map(|_| &mut [][..]).collect()
    };
    let chunks = w.chunks_mut(size).zip(flags.chunks_mut(size)).zip(st_chunks).zip(diag_chunks).enumerate();
    let run = |(i, (((w, f), st), d)): (usize, _)| per_chunk(i, w, f, st, d);
    if shares.parallel {
        chunks.collect::<Vec<_>>().into_par_iter().for_each(run);
    } else {
        chunks.for_each(run);
    }
    if quads {
        layout = Layout::Quads(diag);
    }
    let mut tris = Tris {
        layout,
        w,
        flags,
        st,
    };
    if !matches!(mesh.faces, Faces::Triangles) {
        orient_quads(mesh, &mut tris);
    }
    tris
}

/// A fan's running sums, added in fan order by the triangle pass: the projected tangents `s`
/// (for the frame and the sub-group bound), the normalised projected bitangents `t` (for the
/// bound) and the angle-weighted tangent. Atomics only so chunks can run side by side: each
/// vertex is added to by one chunk only (its owner), so relaxed loads and stores, plain moves,
/// do; the order of the additions is triangle order, as in one thread.
#[derive(Default)]
struct FanSums([AtomicU32; 9]);

impl FanSums {
    #[inline(always)]
    fn add(&self, s: [f32; 3], t: [f32; 3], angle: f32) {
        let add = |i: usize, x: f32| {
            let a = &self.0[i];
            a.store((f32::from_bits(a.load(Relaxed)) + x).to_bits(), Relaxed);
        };
        for c in 0..3 {
            add(c, s[c]);
            add(3 + c, t[c]);
            add(6 + c, angle * s[c]);
        }
    }

    fn get(&self, i: usize) -> Vec3 {
        Vec3::from([0, 1, 2].map(|c| f32::from_bits(self.0[i + c].load(Relaxed))))
    }

    /// The angle-weighted sum of the projected tangents.
    fn weighted(&self) -> Vec3 {
        self.get(6)
    }

    /// Whether no two of the fan's `k` frames can be exactly opposite, the only way the
    /// reference's sub-group test (threshold cos = -1) splits a group. Two opposite unit
    /// vectors cancel, so then the sum of all `k` is at most `k - 2` long (plus rounding, far
    /// below the margin); zero vectors only shorten it.
    fn no_opposites(&self, k: usize) -> bool {
        let bound = k as f32 - 2.0 + 0.01;
        let long = |v: Vec3| v.length_squared() > bound * bound;
        bound < 0.0 || (long(self.get(0)) && long(self.get(3)))
    }
}

/// The reference's quad rules: a quad with one degenerate half is marked, and a quad whose
/// halves disagree in handedness gets one, that of the half with the larger UV area.
fn orient_quads(mesh: &Mesh, tris: &mut Tris) {
    let tex_area = |t: usize| {
        let tx = tris
            .layout
            .corners(t)
            .map(|c| mesh.uvs[mesh.indices[c as usize] as usize]);
        let d = [1, 2].map(|k| [tx[k][0] - tx[0][0], tx[k][1] - tx[0][1]]);
        (d[0][0] * d[1][1] - d[0][1] * d[1][0]).abs()
    };
    let mut i = 0;
    while i + 1 < tris.len() {
        let (fa, fb) = (tris.flags[i], tris.flags[i + 1]);
        if fa & QUAD_FIRST == 0 {
            i += 1;
            continue;
        }
        let (da, db) = (fa & DEGENERATE != 0, fb & DEGENERATE != 0);
        if da != db {
            tris.flags[i] |= QUAD_ONE_DEGENERATE;
            tris.flags[i + 1] |= QUAD_ONE_DEGENERATE;
        } else if !da && (fa & ORIENT) != (fb & ORIENT) {
            let a_wins = fb & GROUP_WITH_ANY != 0 || tex_area(i) >= tex_area(i + 1);
            let (src, dst) = if a_wins { (i, i + 1) } else { (i + 1, i) };
            let o = tris.flags[src] & ORIENT;
            tris.flags[dst] = (tris.flags[dst] & !ORIENT) | o;
        }
        i += 2;
    }
}

/// Per welded vertex, the good-triangle corners around it (`t * 3 + j`), in triangle order.
struct Fans {
    start: Vec<u32>,
    entry: Vec<u32>,
}

impl Fans {
    fn of(&self, v: usize) -> &[u32] {
        &self.entry[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

fn fans(tris: &Tris, vertex_count: usize) -> Fans {
    let good = |t: &usize| tris.flags[*t] & DEGENERATE == 0;
    let mut start = vec![0u32; vertex_count + 1];
    for t in (0..tris.len()).filter(good) {
        for &w in &tris.w[t] {
            start[w as usize] += 1;
        }
    }
    // Each vertex's end, then filled backwards so the entries come out in triangle order.
    let mut sum = 0;
    for s in start.iter_mut() {
        sum += *s;
        *s = sum;
    }
    let mut entry = vec![0u32; sum as usize];
    for t in (0..tris.len()).rev().filter(good) {
        for j in (0..3).rev() {
            let s = &mut start[tris.w[t][j] as usize];
            *s -= 1;
            entry[*s as usize] = t as u32 * 3 + j as u32;
        }
    }
    start[vertex_count] = sum;
    Fans { start, entry }
}

/// Everything the per-fan passes read.
struct Ctx<'a> {
    mesh: &'a Mesh,
    tris: &'a Tris,
}

impl Ctx<'_> {
    #[inline]
    fn position(&self, v: u32) -> Vec3 {
        Vec3::from(self.mesh.positions[v as usize])
    }
}

/// Whether the fan `entries` is plain in shape (see the module docs): one manifold umbrella of
/// triangles of one handedness, none group-with-any. Returns its handedness `w`, or `None`
/// when the fan needs [`general_fan`].
fn plain_umbrella(tris: &Tris, entries: &[u32]) -> Option<f32> {
    let k = entries.len();
    if k > LANES {
        return None;
    }
    // Rim vertices after and before the fan's vertex in each triangle; padding never matches.
    let mut nx = [NONE; LANES];
    let mut pv = [NONE; LANES];
    let mut all = 0xFFu8;
    let mut any = 0u8;
    for ((nx, pv), &e) in nx.iter_mut().zip(&mut pv).zip(entries) {
        let t = (e / 3) as usize;
        let f = tris.flags[t];
        all &= f;
        any |= f;
        // The corner's successor and predecessor in its triangle.
        let w = tris.w[t];
        (*nx, *pv) = match e - 3 * t as u32 {
            0 => (w[1], w[2]),
            1 => (w[2], w[0]),
            _ => (w[0], w[1]),
        };
    }
    if any & GROUP_WITH_ANY != 0 || (all ^ any) & ORIENT != 0 {
        return None;
    }
    let w = if all & ORIENT != 0 { 1.0 } else { -1.0 };
    // The triangle across edge (v -> nx) runs it the other way: its previous vertex is nx.
    // A closed umbrella first: from corner 0, step to the first corner whose previous vertex is
    // this one's next. Coming back to 0 after exactly k steps makes that step a bijection, so
    // every edge has exactly one partner and the reference pairs them the same way.
    let first_with = |x: u32| pv[..k].iter().position(|&p| p == x).unwrap_or(LANES);
    let mut a = 0;
    for step in 1..=k {
        a = first_with(nx[a]);
        if a >= k || (a == 0) != (step == k) {
            break;
        }
        if step == k {
            return Some(w);
        }
    }
    // Otherwise (an open umbrella, or not one at all) plain means each such edge has at most
    // one partner. Per corner: how many partners after and before it, and (when one) which.
    let (mut n_after, mut after) = ([0u32; LANES], [0u32; LANES]);
    let (mut n_before, mut before) = ([0u32; LANES], [0u32; LANES]);
    for b in 0..k {
        let (p, q) = (pv[b], nx[b]);
        for a in 0..LANES {
            let (ea, eb) = (nx[a] == p, pv[a] == q);
            n_after[a] += ea as u32;
            after[a] += if ea { b as u32 } else { 0 };
            n_before[a] += eb as u32;
            before[a] += if eb { b as u32 } else { 0 };
        }
    }
    let mut ambiguous = false;
    for a in 0..LANES {
        ambiguous |= (n_after[a] > 1) | (n_before[a] > 1);
    }
    if ambiguous {
        return None;
    }
    // One umbrella: walking from the first corner forward, then backward, meets every corner.
    let walk = |count: &[u32; LANES], to: &[u32; LANES], reached: &mut usize| -> bool {
        let mut a = 0;
        while count[a] == 1 {
            a = to[a] as usize;
            if a == 0 {
                return true;
            }
            *reached += 1;
            if *reached > LANES {
                return false;
            }
        }
        false
    };
    let mut reached = 1;
    if !walk(&n_after, &after, &mut reached) {
        walk(&n_before, &before, &mut reached);
    }
    if reached != k {
        return None;
    }
    Some(w)
}

/// Corners the plain path evaluates side by side.
const BATCH: usize = 64;

/// The plain fans of a block, evaluated a batch of corners at a time: one long loop over the
/// corners of many fans (no padding, no branches between fans), then the per-fan sums.
struct PlainBatch {
    /// Per corner: the vertex normal, the triangle's frame and the two edges leaving the vertex.
    src: [[f32; BATCH]; 15],
    s: [[f32; BATCH]; 3],
    t: [[f32; BATCH]; 3],
    angle: [f32; BATCH],
}

impl PlainBatch {
    fn new() -> Box<Self> {
        Box::new(PlainBatch {
            src: [[0.0; BATCH]; 15],
            s: [[0.0; BATCH]; 3],
            t: [[0.0; BATCH]; 3],
            angle: [0.0; BATCH],
        })
    }

    /// Writes the frames of the plain fans `fans` (vertex, handedness) into `frame`, indexed
    /// from vertex `first`; a fan whose frames turn out exactly opposite goes to `general`.
    fn run(
        &mut self,
        ctx: &Ctx,
        all: &Fans,
        fans: &[(u32, f32)],
        frame: &mut [[f32; 4]],
        first: usize,
        general: &mut Vec<u32>,
    ) {
        let mut next = 0;
        while next < fans.len() {
            // Fill the batch with whole fans (a plain fan has at most LANES corners).
            let (from, mut used) = (next, 0);
            while next < fans.len() {
                let v = fans[next].0 as usize;
                let entries = all.of(v);
                if used + entries.len() > BATCH {
                    break;
                }
                let p1 = ctx.mesh.positions[v];
                let n = ctx.mesh.normals[v];
                for &e in entries {
                    let (t, j) = ((e / 3) as usize, (e % 3) as usize);
                    let w = ctx.tris.w[t];
                    let p0 = ctx.mesh.positions[w[(j + 1) % 3] as usize];
                    let p2 = ctx.mesh.positions[w[(j + 2) % 3] as usize];
                    let st = ctx.tris.frame(ctx.mesh, t);
                    let lane = [
                        n[0],
                        n[1],
                        n[2],
                        st[0],
                        st[1],
                        st[2],
                        st[3],
                        st[4],
                        st[5],
                        p0[0] - p1[0],
                        p0[1] - p1[1],
                        p0[2] - p1[2],
                        p2[0] - p1[0],
                        p2[1] - p1[1],
                        p2[2] - p1[2],
                    ];
                    for (c, x) in lane.into_iter().enumerate() {
                        self.src[c][used] = x;
                    }
                    used += 1;
                }
                next += 1;
            }
            // The corners, side by side.
            let lanes = used.next_multiple_of(4).min(BATCH);
            for i in 0..lanes {
                let lane = |c: usize| [self.src[c][i], self.src[c + 1][i], self.src[c + 2][i]];
                let (s, t, a) = corner(lane(0), lane(3), lane(6), lane(9), lane(12));
                (self.s[0][i], self.s[1][i], self.s[2][i]) = (s[0], s[1], s[2]);
                (self.t[0][i], self.t[1][i], self.t[2][i]) = (t[0], t[1], t[2]);
                self.angle[i] = a;
            }
            // Per fan: the sums, in fan order as the general path takes them.
            let lane = |a: &[[f32; BATCH]; 3], i: usize| Vec3::new(a[0][i], a[1][i], a[2][i]);
            let mut lo = 0;
            for &(v, w) in &fans[from..next] {
                let hi = lo + all.of(v as usize).len();
                let (mut ms, mut mt, mut sum) = (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO);
                for i in lo..hi {
                    ms += lane(&self.s, i);
                    mt += lane(&self.t, i);
                    sum += self.angle[i] * lane(&self.s, i);
                }
                if (lo..hi).all(|i| inside(lane(&self.s, i), ms) && inside(lane(&self.t, i), mt)) {
                    let tangent = nz(sum);
                    frame[v as usize - first] = [tangent.x, tangent.y, tangent.z, w];
                } else {
                    general.push(v);
                }
                lo = hi;
            }
        }
    }
}

/// Whether `x` lies strictly inside the half-space around `m` (a margin of ~0.06 degree).
/// Squared and scale-free, so neither vector needs normalising. If every frame of a group lies
/// inside one such half-space, no two are exactly opposite: the only way the reference's
/// sub-group test (threshold cos = -1) can split a group.
#[inline]
fn inside(x: Vec3, m: Vec3) -> bool {
    let d = x.dot(m);
    d > 0.0 && d * d > 1e-6 * x.length_squared() * m.length_squared()
}

/// One fan, gathered into flat local arrays so the passes below touch each triangle once.
#[derive(Default)]
struct Fan {
    /// Triangle of each fan position.
    tri: Vec<u32>,
    /// Output corner id of each fan position.
    corner: Vec<u32>,
    flags: Vec<u8>,
    /// Welded ids of the next and previous corner of the triangle.
    nx: Vec<u32>,
    pv: Vec<u32>,
    /// Neighbours (fan positions) across the edge into the vertex and out of it.
    prev: Vec<u32>,
    next: Vec<u32>,
    /// Group label per fan position: `id << 1 | orientation`, or NONE.
    assigned: Vec<u32>,
    /// First-order tangent / bitangent projected onto the normal's plane, and the corner angle.
    s: Vec<Vec3>,
    t: Vec<Vec3>,
    angle: Vec<f32>,
    stack: Vec<u32>,
    members: Vec<u32>,
    sub: Vec<u32>,
    out: Vec<[f32; 4]>,
}

impl Fan {
    fn load(&mut self, tris: &Tris, entries: &[u32]) {
        self.tri.clear();
        self.corner.clear();
        self.flags.clear();
        self.nx.clear();
        self.pv.clear();
        for &e in entries {
            let (t, j) = ((e / 3) as usize, (e % 3) as usize);
            self.tri.push(t as u32);
            self.corner.push(tris.layout.corners(t)[j]);
            self.flags.push(tris.flags[t]);
            self.nx.push(tris.w[t][(j + 1) % 3]);
            self.pv.push(tris.w[t][(j + 2) % 3]);
        }
        let k = entries.len();
        self.prev.clear();
        self.next.clear();
        self.prev.resize(k, NONE);
        self.next.resize(k, NONE);
        // The triangle across edge (v -> nx) runs it the other way: its previous vertex is nx.
        // First match in triangle order, as the reference's sorted edge list pairs them.
        for a in 0..k {
            let (nx, pv) = (self.nx[a], self.pv[a]);
            for b in 0..k {
                if self.next[a] == NONE && self.pv[b] == nx && b != a {
                    self.next[a] = b as u32;
                }
                if self.prev[a] == NONE && self.nx[b] == pv && b != a {
                    self.prev[a] = b as u32;
                }
            }
        }
    }

    /// Floods one group from `seed`; `accept(triangle)` says whether a triangle joins (and, for
    /// group-with-any triangles, fixes their handedness).
    fn flood(&mut self, seed: usize, label: u32, mut accept: impl FnMut(usize) -> bool) {
        self.assigned[seed] = label;
        self.stack.clear();
        self.stack.push(self.prev[seed]);
        self.stack.push(self.next[seed]);
        while let Some(b) = self.stack.pop() {
            if b == NONE {
                continue;
            }
            let b = b as usize;
            if self.assigned[b] != NONE || !accept(self.tri[b] as usize) {
                continue;
            }
            self.assigned[b] = label;
            self.stack.push(self.prev[b]);
            self.stack.push(self.next[b]);
        }
    }
}

fn same_face(a: u32, b: u32, tris: &Tris) -> bool {
    if a == b {
        return true;
    }
    let (lo, hi) = (a.min(b), a.max(b));
    hi == lo + 1 && tris.flags[lo as usize] & QUAD_FIRST != 0
}

/// Angle-weighted average of the projected first-order tangents of `members` at the fan's
/// vertex. The same operations in the same order as [`PlainBatch`].
fn evaluate(fan: &Fan, members: &[u32]) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for &m in members {
        let m = m as usize;
        if fan.flags[m] & GROUP_WITH_ANY != 0 {
            continue;
        }
        sum += fan.angle[m] * fan.s[m];
    }
    nz(sum)
}

/// Whether no two members' projected frames are exactly opposite (see [`inside`]); the exact
/// pairwise test when the cheap one cannot tell.
fn no_subgroups(ctx: &Ctx, fan: &Fan, members: &[u32]) -> bool {
    let mut ms = Vec3::ZERO;
    let mut mt = Vec3::ZERO;
    for &m in members {
        ms += fan.s[m as usize];
        mt += fan.t[m as usize];
    }
    if members
        .iter()
        .all(|&m| inside(fan.s[m as usize], ms) && inside(fan.t[m as usize], mt))
    {
        return true;
    }
    members
        .iter()
        .all(|&a| members.iter().all(|&b| joins(ctx, fan, a, b)))
}

fn joins(ctx: &Ctx, fan: &Fan, a: u32, b: u32) -> bool {
    let (a, b) = (a as usize, b as usize);
    (fan.flags[a] | fan.flags[b]) & GROUP_WITH_ANY != 0
        || same_face(fan.tri[a], fan.tri[b], ctx.tris)
        || (fan.s[a].dot(fan.s[b]) > -1.0 && nz(fan.t[a]).dot(nz(fan.t[b])) > -1.0)
}

/// Groups and evaluates the fan of vertex `v` the reference's way, leaving one `[x, y, z, w]`
/// per fan position in `fan.out` (w = 0: no frame). `assigned` holds the labels the sequential
/// pass gave this fan when `grouped_here` is false.
fn general_fan(
    ctx: &Ctx,
    v: usize,
    entries: &[u32],
    grouped_here: bool,
    assigned: &[u32],
    fan: &mut Fan,
) {
    fan.load(ctx.tris, entries);
    let k = entries.len();
    fan.assigned.clear();
    let mut groups = 0u32;
    if grouped_here {
        fan.assigned.resize(k, NONE);
        // Seeds in fan order = the reference's global seed order restricted to this vertex.
        for a in 0..k {
            if fan.assigned[a] != NONE || fan.flags[a] & GROUP_WITH_ANY != 0 {
                continue;
            }
            let o = fan.flags[a] & ORIENT;
            let label = (groups << 1) | (o != 0) as u32;
            groups += 1;
            let flags = &ctx.tris.flags;
            fan.flood(a, label, |t| flags[t] & ORIENT == o);
        }
    } else {
        fan.assigned.extend_from_slice(assigned);
        groups = fan
            .assigned
            .iter()
            .filter(|&&a| a != NONE)
            .map(|a| (a >> 1) + 1)
            .max()
            .unwrap_or(0);
    }
    let p1 = ctx.position(v as u32);
    let n = Vec3::from(ctx.mesh.normals[v]);
    fan.s.clear();
    fan.t.clear();
    fan.angle.clear();
    for b in 0..k {
        let [a0, a1, a2, b0, b1, b2] = ctx.tris.frame(ctx.mesh, fan.tri[b] as usize);
        let (ts, tt) = ([a0, a1, a2], [b0, b1, b2]);
        let e = [fan.nx[b], fan.pv[b]].map(|u| (ctx.position(u) - p1).to_array());
        let (s, t, a) = corner(n.to_array(), ts, tt, e[0], e[1]);
        fan.s.push(Vec3::from(s));
        fan.t.push(Vec3::from(t));
        fan.angle.push(a);
    }
    let mut out = std::mem::take(&mut fan.out);
    out.clear();
    out.resize(k, [0.0; 4]);
    let mut members = std::mem::take(&mut fan.members);
    let mut sub = std::mem::take(&mut fan.sub);
    for g in 0..groups {
        members.clear();
        let mut label = 0;
        for (b, &a) in fan.assigned.iter().enumerate() {
            if a != NONE && a >> 1 == g {
                members.push(b as u32);
                label = a;
            }
        }
        let w = if label & 1 != 0 { 1.0 } else { -1.0 };
        if no_subgroups(ctx, fan, &members) {
            let s = evaluate(fan, &members);
            for &m in &members {
                out[m as usize] = [s.x, s.y, s.z, w];
            }
        } else {
            // Rare: frames exactly opposite within one group split it into sub-groups.
            for &a in &members {
                sub.clear();
                sub.extend(members.iter().copied().filter(|&b| joins(ctx, fan, a, b)));
                let s = evaluate(fan, &sub);
                out[a as usize] = [s.x, s.y, s.z, w];
            }
        }
    }
    fan.members = members;
    fan.sub = sub;
    // Quad halves sharing an output corner combine (adjacent in the fan: halves are
    // consecutive triangles).
    for b in 1..k {
        if fan.corner[b - 1] != fan.corner[b] {
            continue;
        }
        let (x, y) = (out[b - 1], out[b]);
        let z = match (x[3] != 0.0, y[3] != 0.0) {
            (true, true) => {
                let (sx, sy) = (Vec3::new(x[0], x[1], x[2]), Vec3::new(y[0], y[1], y[2]));
                let s = if sx == sy { sx } else { nz(sx + sy) };
                // The later group's handedness wins, as in the reference.
                let w = if fan.assigned[b] >> 1 >= fan.assigned[b - 1] >> 1 {
                    y[3]
                } else {
                    x[3]
                };
                [s.x, s.y, s.z, w]
            }
            (true, false) => x,
            (false, _) => y,
        };
        out[b - 1] = z;
        out[b] = z;
    }
    fan.out = out;
}

/// The reference's grouping for the fans holding group-with-any triangles, sequentially in its
/// seed order (good triangles in order, corners in order). Returns the group label per fan
/// position (NONE elsewhere) and which vertices the per-fan pass may group itself.
fn group_with_any(tris: &mut Tris, fans: &Fans, nv: usize) -> (Vec<u32>, Vec<bool>) {
    let mut grouped_here = vec![true; nv];
    let mut any = false;
    for t in 0..tris.len() {
        if tris.flags[t] & (GROUP_WITH_ANY | DEGENERATE) == GROUP_WITH_ANY {
            any = true;
            for &w in &tris.w[t] {
                grouped_here[w as usize] = false;
            }
        }
    }
    if !any {
        return (Vec::new(), grouped_here);
    }
    let total = fans.entry.len();
    let mut assigned = vec![NONE; total];
    let mut fanpos = vec![NONE; tris.len() * 3];
    for (p, &e) in fans.entry.iter().enumerate() {
        fanpos[e as usize] = p as u32;
    }
    let mut counts = vec![0u32; nv];
    let mut reached = vec![false; tris.len()];
    let mut fan = Fan::default();
    for t in 0..tris.len() {
        let f = tris.flags[t];
        if f & (DEGENERATE | GROUP_WITH_ANY) != 0 {
            continue;
        }
        for j in 0..3 {
            let v = tris.w[t][j] as usize;
            if grouped_here[v] {
                continue;
            }
            let (lo, hi) = (fans.start[v] as usize, fans.start[v + 1] as usize);
            let a = fanpos[t * 3 + j] as usize - lo;
            if assigned[lo + a] != NONE {
                continue;
            }
            fan.load(tris, &fans.entry[lo..hi]);
            fan.assigned.clear();
            fan.assigned.extend_from_slice(&assigned[lo..hi]);
            let o = f & ORIENT;
            let label = (counts[v] << 1) | (o != 0) as u32;
            counts[v] += 1;
            let flags = &mut tris.flags;
            fan.flood(a, label, |u| {
                if flags[u] & GROUP_WITH_ANY != 0 && !reached[u] {
                    // The first group to reach it fixes its handedness.
                    flags[u] = (flags[u] & !ORIENT) | o;
                }
                let ok = flags[u] & ORIENT == o;
                if ok {
                    reached[u] = true;
                }
                ok
            });
            assigned[lo..hi].copy_from_slice(&fan.assigned);
        }
    }
    (assigned, grouped_here)
}

/// Runs MikkTSpace; returns per-corner `[x, y, z, w]`, w = 0 where a corner got no frame.
pub(crate) fn generate(mesh: &Mesh) -> Vec<[f32; 4]> {
    generate_with(mesh, true, None)
}

/// [`generate`]; `plain` = false sends every fan down the general path, and `chunk` overrides
/// how the triangle pass is cut: `Some(0)` adds no shares (every plain fan is gathered by
/// [`PlainBatch`]), `Some(n)` chunks of about n triangles, whose own fans are summed in the
/// pass. `None`: one chunk on one thread or for a small mesh, else a few per thread. For
/// tests: every choice gives the same bits.
pub(crate) fn generate_with(mesh: &Mesh, plain: bool, chunk: Option<usize>) -> Vec<[f32; 4]> {
    let nv = mesh.positions.len();
    let count = match &mesh.faces {
        Faces::Triangles => mesh.indices.len() / 3,
        Faces::Quads => mesh.indices.len() / 4 * 2,
        Faces::Mixed(sizes) => sizes.iter().map(|&k| k as usize - 2).sum(),
    };
    let threads = rayon::current_num_threads();
    let parallel = count >= PARALLEL_MIN && threads > 1;
    // Even, so no quad of a quad mesh straddles two chunks.
    let chunk = chunk
        .unwrap_or(if parallel { count.div_ceil(4 * threads).max(4096) } else { count })
        .next_multiple_of(2);
    let weld = weld(mesh);
    let sums: Vec<FanSums> =
        if chunk == 0 { Vec::new() } else { (0..nv).map(|_| FanSums::default()).collect() };
    let owner = (chunk > 0 && count > chunk).then(|| owners(mesh, &weld, chunk));
    let shares = Shares {
        chunk: chunk.max(2),
        parallel,
        sums: (chunk > 0).then_some(&sums[..]),
        owner: owner.as_deref(),
    };
    let mut tris = triangles(mesh, &weld, shares);
    drop(weld);
    let fans = fans(&tris, nv);
    let (assigned, grouped_here) = group_with_any(&mut tris, &fans, nv);
    let ctx = Ctx { mesh, tris: &tris };

    // Per vertex: the plain fan's frame, or zero (no fan, or see `general`).
    let mut frame = vec![[0.0f32; 4]; nv];
    // (corner, frame) of the fans that took the general path.
    let block = |(b, frame): (usize, &mut [[f32; 4]])| -> Vec<(u32, [f32; 4])> {
        let first = b * BLOCK;
        let mut plain_fans = Vec::with_capacity(frame.len());
        let mut others = Vec::new();
        for v in first..first + frame.len() {
            let entries = fans.of(v);
            if entries.is_empty() {
                continue;
            }
            match (plain && grouped_here[v]).then(|| plain_umbrella(&tris, entries)).flatten() {
                // The triangle pass summed this fan.
                Some(w) if shares.sums.is_some() && owner.as_ref().is_none_or(|o| o[v] != SHARED) => {
                    if sums[v].no_opposites(entries.len()) {
                        let tangent = nz(sums[v].weighted());
                        frame[v - first] = [tangent.x, tangent.y, tangent.z, w];
                    } else {
                        others.push(v as u32);
                    }
                }
                Some(w) => plain_fans.push((v as u32, w)),
                None => others.push(v as u32),
            }
        }
        if !plain_fans.is_empty() {
            PlainBatch::new().run(&ctx, &fans, &plain_fans, frame, first, &mut others);
        }
        let mut general = Vec::new();
        let mut fan = Fan::default();
        for v in others {
            let v = v as usize;
            let (lo, hi) = (fans.start[v] as usize, fans.start[v + 1] as usize);
            let a = if grouped_here[v] { &[][..] } else { &assigned[lo..hi] };
            general_fan(&ctx, v, fans.of(v), grouped_here[v], a, &mut fan);
            general.extend(fan.corner.iter().copied().zip(fan.out.iter().copied()));
        }
        general
    };
    let general: Vec<Vec<(u32, [f32; 4])>> = if parallel {
        frame.par_chunks_mut(BLOCK).enumerate().map(block).collect()
    } else {
        frame.chunks_mut(BLOCK).enumerate().map(block).collect()
    };

    // Every corner of a good triangle reads its vertex's frame.
    let mut out = vec![[0.0f32; 4]; mesh.indices.len()];
    let good = |t: usize| tris.flags[t] & DEGENERATE == 0;
    let read = |t: usize, j: usize| frame[tris.w[t][j] as usize];
    // Faces `first..` of a triangle or quad mesh, whose corners are `out`.
    let write = |first: usize, out: &mut [[f32; 4]]| match &tris.layout {
        Layout::Triangles => {
            for (i, face) in out.chunks_exact_mut(3).enumerate() {
                let t = first + i;
                if good(t) {
                    face.copy_from_slice(&[read(t, 0), read(t, 1), read(t, 2)]);
                }
            }
        }
        Layout::Quads(diag) => {
            for (i, face) in out.chunks_exact_mut(4).enumerate() {
                let q = first + i;
                for (h, half) in HALVES[diag[q] as usize].iter().enumerate() {
                    let t = 2 * q + h;
                    if good(t) {
                        for (j, &c) in half.iter().enumerate() {
                            face[c as usize] = read(t, j);
                        }
                    }
                }
            }
        }
        Layout::Mixed(_) => {
            for t in (0..tris.len()).filter(|&t| good(t)) {
                for (j, c) in tris.layout.corners(t).into_iter().enumerate() {
                    out[c as usize] = read(t, j);
                }
            }
        }
    };
    const FACES: usize = 4096;
    match &tris.layout {
        Layout::Triangles | Layout::Quads(_) if parallel => {
            let size = if matches!(tris.layout, Layout::Triangles) { 3 } else { 4 };
            out.par_chunks_mut(FACES * size).enumerate().for_each(|(i, out)| write(i * FACES, out));
        }
        _ => write(0, &mut out),
    }
    for (c, f) in general.into_iter().flatten() {
        out[c as usize] = f;
    }

    // Degenerate triangles copy the frame of the first good corner at the same welded vertex.
    for t in 0..tris.len() {
        if tris.flags[t] & (DEGENERATE | QUAD_ONE_DEGENERATE) != DEGENERATE {
            continue;
        }
        for (j, c) in tris.layout.corners(t).into_iter().enumerate() {
            if let Some(&e) = fans.of(tris.w[t][j] as usize).first() {
                let src = tris.layout.corners((e / 3) as usize)[(e % 3) as usize];
                out[c as usize] = out[src as usize];
            }
        }
    }
    // A quad with one degenerate half: its lone corner copies the good half's corner at the same
    // position.
    for t in 0..tris.len() {
        if tris.flags[t] & (DEGENERATE | QUAD_ONE_DEGENERATE) != QUAD_ONE_DEGENERATE {
            continue;
        }
        let m = tris.layout.lacks(t);
        let pm = mesh.positions[mesh.indices[m as usize] as usize];
        let corners = tris.layout.corners(t);
        if let Some(&src) = corners
            .iter()
            .find(|&&c| mesh.positions[mesh.indices[c as usize] as usize] == pm)
        {
            out[m as usize] = out[src as usize];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::*;
    use crate::tests::random_mesh;

    fn bits(t: &[[f32; 4]]) -> Vec<[u32; 4]> {
        t.iter().map(|t| t.map(f32::to_bits)).collect()
    }

    #[test]
    fn acos_is_within_a_microradian() {
        let worst = (0..=200_000)
            .map(|i| {
                let x = (i as f32 / 100_000.0 - 1.0).clamp(-1.0, 1.0);
                (acos(x) as f64 - (x as f64).acos()).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{worst}");
        assert_eq!(acos(1.0), 0.0);
        assert!((acos(-1.0) - std::f32::consts::PI).abs() < 1e-6);
        assert!(acos(f32::NAN).is_nan());
    }

    /// (fans that took the plain path, fans that did not).
    fn plain_count(mesh: &Mesh) -> (usize, usize) {
        let weld = weld(mesh);
        let shares = Shares { chunk: 2, parallel: false, sums: None, owner: None };
        let mut tris = triangles(mesh, &weld, shares);
        let nv = mesh.positions.len();
        let fans = fans(&tris, nv);
        let (_, grouped_here) = group_with_any(&mut tris, &fans, nv);
        let ctx = Ctx { mesh, tris: &tris };
        let (mut candidates, mut general) = (Vec::new(), Vec::new());
        for v in (0..nv).filter(|&v| !fans.of(v).is_empty()) {
            match grouped_here[v].then(|| plain_umbrella(&tris, fans.of(v))).flatten() {
                Some(w) => candidates.push((v as u32, w)),
                None => general.push(v as u32),
            }
        }
        let mut frame = vec![[0.0; 4]; nv];
        PlainBatch::new().run(&ctx, &fans, &candidates, &mut frame, 0, &mut general);
        let plain = candidates.iter().filter(|(v, _)| !general.contains(v)).count();
        let general = general.len();
        (plain, general)
    }

    #[test]
    fn plain_fans_get_the_general_paths_bits_sequential_or_parallel() {
        let mut meshes = vec![
            uv_sphere(24, 12),
            cube(),
            torus(16, 8, true),
            torus(15, 7, true),
            cylinder(12, 3),
            torus(160, 80, true),
        ];
        meshes.extend((0..40).map(|seed| random_mesh(seed, 9, 7)));
        let (mut plain, mut general) = (0, 0);
        for m in &meshes {
            let reference = bits(&generate_with(m, false, None));
            // Gathered, summed in one chunk, in small chunks (many shared fans), and as chosen.
            for chunk in [Some(0), Some(usize::MAX / 2), Some(8), Some(50), None] {
                assert_eq!(bits(&generate_with(m, true, chunk)), reference, "{chunk:?}");
            }
            let (p, g) = plain_count(m);
            plain += p;
            general += g;
        }
        // Both paths ran, and the plain one carried most fans.
        assert!(
            general > 0 && plain > 10 * general,
            "{plain} plain, {general} general"
        );
    }

    #[test]
    fn welding_in_parts_welds_the_same() {
        let mut meshes: Vec<Mesh> = (0..12).map(|seed| random_mesh(seed, 9, 7)).collect();
        // A soup: every corner its own vertex, so most vertices have equal twins.
        let m = torus(10, 6, true);
        let tris = m.triangulated();
        let pick = |a: &[[f32; 3]]| tris.iter().map(|&i| a[i as usize]).collect::<Vec<_>>();
        meshes.push(Mesh {
            positions: pick(&m.positions),
            normals: pick(&m.normals),
            uvs: tris.iter().map(|&i| m.uvs[i as usize]).collect(),
            indices: (0..tris.len() as u32).collect(),
            faces: Faces::Triangles,
        });
        for m in &meshes {
            let one = weld_in_parts(m, 0);
            assert!(one.iter().enumerate().any(|(v, &w)| w as usize != v));
            for bits in [1, 3, 6] {
                assert_eq!(weld_in_parts(m, bits), one);
            }
        }
    }

    #[test]
    fn only_the_mirror_line_leaves_the_plain_path() {
        let (sectors, rings) = (32, 16);
        let (plain, general) = plain_count(&torus(sectors, rings, true));
        // The column on the mirror line joins triangles of both handednesses.
        assert_eq!(general, (rings + 1) as usize);
        assert_eq!(plain + general, ((sectors + 1) * (rings + 1)) as usize);
    }

    #[test]
    fn fans_that_are_not_one_umbrella_take_the_general_path() {
        let bowtie = crate::tests::bowtie();
        assert_eq!(plain_count(&bowtie), (4, 1));
        let fin = crate::tests::fin();
        let (_, general) = plain_count(&fin);
        assert!(general >= 2, "{general}");
    }
}
