//! The triangle pass: quads split as the reference splits them, each triangle's welded corners,
//! flags and first-order frame, and each corner's share added to its fan's sums.

use std::sync::atomic::AtomicU32;
use std::sync::atomic::Ordering::Relaxed;

use super::*;

/// Which mesh corners make up each triangle of the quad-split mesh.
pub(super) enum Layout {
    /// Triangle `t` is corners `3t..3t + 3`.
    Triangles,
    /// Triangles `2q` and `2q + 1` are the halves of quad `q`, split along `diagonal[q]`.
    Quads(Vec<u8>),
    /// Per triangle: its face's first corner, and [`WHOLE`] or `diagonal * 2 + half`.
    Mixed(Vec<(u32, u8)>),
}

impl Layout {
    pub(super) fn new(mesh: &Mesh) -> Self {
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

    /// The face start and shape code of triangle `t`.
    #[inline]
    pub(super) fn shape(&self, t: usize) -> (u32, u8) {
        match self {
            Layout::Triangles => (3 * t as u32, WHOLE),
            Layout::Quads(d) => (4 * (t as u32 >> 1), d[t >> 1] * 2 + (t & 1) as u8),
            Layout::Mixed(s) => s[t],
        }
    }

    /// The mesh corners of triangle `t`, in the reference's order.
    #[inline]
    pub(super) fn corners(&self, t: usize) -> [u32; 3] {
        let (s, code) = self.shape(t);
        if code == WHOLE {
            [s, s + 1, s + 2]
        } else {
            HALVES[code as usize >> 1][code as usize & 1].map(|i| s + i as u32)
        }
    }

    /// For a quad half: the quad corner it lacks.
    pub(super) fn lacks(&self, t: usize) -> u32 {
        let (s, code) = self.shape(t);
        s + HALF_LACKS[code as usize >> 1][code as usize & 1] as u32
    }
}

/// The quad-split mesh: per triangle its welded vertices, flags and first-order frame.
pub(super) struct Tris {
    pub(super) layout: Layout,
    /// Welded vertex ids of the corners.
    pub(super) w: Vec<[u32; 3]>,
    pub(super) flags: Vec<u8>,
    /// Normalised first-order tangent and bitangent, signed by orientation.
    pub(super) st: Vec<[f32; 6]>,
}

impl Tris {
    pub(super) fn len(&self) -> usize {
        self.flags.len()
    }

    /// The first-order frame of triangle `t`: kept, or (after a pass that did not keep them)
    /// computed again from the same inputs, so the same bits.
    pub(super) fn frame(&self, mesh: &Mesh, t: usize) -> [f32; 6] {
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
pub(super) fn triangle_frame(p: [[f32; 3]; 3], tx: [[f32; 2]; 3]) -> (u32, [f32; 6]) {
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

/// How the triangle pass is cut and where the corners' shares go (see [`generate_with`]).
#[derive(Clone, Copy)]
pub(super) struct Shares<'a> {
    /// Triangles per chunk (even, so no quad straddles two); chunks run side by side.
    pub(super) chunk: usize,
    pub(super) parallel: bool,
    /// The fan sums to add shares to; none: keep the triangle frames for [`PlainBatch`].
    pub(super) sums: Option<&'a [FanSums]>,
    /// Per welded vertex, the one chunk holding all its triangles (or [`SHARED`]); none: one
    /// chunk holds everything.
    pub(super) owner: Option<&'a [u32]>,
    /// Whether to run the AVX2 build of the pass (only where [`avx2`] says the CPU has it).
    pub(super) avx2: bool,
}

/// [`Shares::owner`] of a vertex whose triangles lie in more than one chunk.
pub(super) const SHARED: u32 = NONE - 1;

/// [`Shares::owner`] for chunks of `chunk` triangles (a quad split over two chunks shares its
/// vertices).
pub(super) fn owners(mesh: &Mesh, weld: &[u32], chunk: usize) -> Vec<u32> {
    // Corners per chunk, where whole chunks are runs of corners (no face straddles two).
    let corners = match mesh.faces {
        Faces::Triangles => 3 * chunk,
        Faces::Quads => 2 * chunk,
        Faces::Mixed(_) => 0,
    };
    if corners > 0 {
        // Side by side, exactly: each chunk stores its number at its vertices (some chunk's
        // store stays), then every chunk that finds another's number there marks the vertex
        // shared. Plain stores; only a vertex that two chunks touch can be marked.
        let n = mesh.positions.len();
        let owner: Vec<AtomicU32> =
            (0..n).into_par_iter().with_min_len(1 << 14).map(|_| AtomicU32::new(NONE)).collect();
        let at = |i: &u32| &owner[weld[*i as usize] as usize];
        mesh.indices.par_chunks(corners).enumerate().for_each(|(c, ix)| {
            ix.iter().for_each(|i| at(i).store(c as u32, Relaxed));
        });
        mesh.indices.par_chunks(corners).enumerate().for_each(|(c, ix)| {
            for o in ix.iter().map(at) {
                if o.load(Relaxed) != c as u32 {
                    o.store(SHARED, Relaxed);
                }
            }
        });
        return owner.into_iter().map(AtomicU32::into_inner).collect();
    }
    owners_in_order(mesh, weld, chunk)
}

/// [`owners`] face by face, for any layout.
fn owners_in_order(mesh: &Mesh, weld: &[u32], chunk: usize) -> Vec<u32> {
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

/// Splits faces into triangles and computes each triangle's welded corners, flags and frame,
/// and adds corner shares to fan sums as `shares` says.
pub(super) fn triangles(mesh: &Mesh, weld: &[u32], shares: Shares) -> Tris {
    let mut layout = Layout::new(mesh);
    let count = triangle_count(mesh);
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
    let avx2 = shares.avx2;
    let pass = Pass { mesh, weld, shares, layout: &layout, quads, keep };
    let per_chunk = |chunk: usize, w: &mut [[u32; 3]], f: &mut [u8], st: &mut [[f32; 6]], diag: &mut [u8]| {
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: `avx2()` found the CPU has AVX2.
            return unsafe { pass_chunk_avx2(&pass, chunk, w, f, st, diag) };
        }
        pass_chunk(&pass, chunk, w, f, st, diag)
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

/// Whether the triangle pass may take its AVX2 build (see [`pass_chunk_avx2`]).
pub(super) fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// What every chunk of the triangle pass reads.
#[derive(Clone, Copy)]
struct Pass<'a> {
    mesh: &'a Mesh,
    weld: &'a [u32],
    shares: Shares<'a>,
    layout: &'a Layout,
    /// Whether the faces are quads (the pass chooses their diagonals).
    quads: bool,
    /// Whether to keep the triangle frames (no fan is summed here).
    keep: bool,
}

/// [`pass_chunk`] compiled for AVX2: eight lanes where the default x86-64 target has four. Same
/// operations in the same order (Rust never fuses a multiply and an add on its own), so the same
/// bits; tested against the default build.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pass_chunk_avx2(p: &Pass, chunk: usize, w: &mut [[u32; 3]], f: &mut [u8], st: &mut [[f32; 6]], diag: &mut [u8]) {
    pass_chunk(p, chunk, w, f, st, diag)
}

/// Chunk `chunk` of the triangle pass: its triangles' welded corners `w`, flags `f`, frames `st`
/// (when kept) and quad diagonals `diag`, and its corners' shares added to the fans it owns.
#[inline(always)]
fn pass_chunk(p: &Pass, chunk: usize, w: &mut [[u32; 3]], f: &mut [u8], st: &mut [[f32; 6]], diag: &mut [u8]) {
    let Pass { mesh, weld, shares, layout, quads, keep } = *p;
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
}

/// A fan's running sums, added in fan order by the triangle pass: the projected tangents `s`
/// (for the frame and the sub-group bound), the normalised projected bitangents `t` (for the
/// bound) and the angle-weighted tangent. Atomics only so chunks can run side by side: each
/// vertex is added to by one chunk only (its owner), so relaxed loads and stores, plain moves,
/// do; the order of the additions is triangle order, as in one thread.
#[derive(Default)]
pub(super) struct FanSums([AtomicU32; 9]);

impl FanSums {
    #[inline(always)]
    pub(super) fn add(&self, s: [f32; 3], t: [f32; 3], angle: f32) {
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

    pub(super) fn get(&self, i: usize) -> Vec3 {
        Vec3::from([0, 1, 2].map(|c| f32::from_bits(self.0[i + c].load(Relaxed))))
    }

    /// The angle-weighted sum of the projected tangents.
    pub(super) fn weighted(&self) -> Vec3 {
        self.get(6)
    }

    /// Whether no two of the fan's `k` frames can be exactly opposite, the only way the
    /// reference's sub-group test (threshold cos = -1) splits a group. Two opposite unit
    /// vectors cancel, so then the sum of all `k` is at most `k - 2` long (plus rounding, far
    /// below the margin); zero vectors only shorten it.
    pub(super) fn no_opposites(&self, k: usize) -> bool {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{torus, uv_sphere};
    use crate::tests::random_mesh;

    #[test]
    fn owners_side_by_side_are_the_owners_in_order() {
        let mut meshes = vec![uv_sphere(24, 12), torus(16, 8, true)];
        meshes.extend((0..8).map(|seed| random_mesh(seed, 9, 7)));
        for m in &meshes {
            let weld = super::super::weld::weld(m);
            for chunk in [2, 8, 50, 1000] {
                let order = owners_in_order(m, &weld, chunk);
                assert_eq!(owners(m, &weld, chunk), order, "{chunk}");
                if chunk == 8 {
                    assert!(order.contains(&SHARED));
                }
            }
        }
    }
}
