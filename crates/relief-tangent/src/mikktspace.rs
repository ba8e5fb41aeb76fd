//! MikkTSpace, restructured for speed but step for step the same decisions as the reference.
//!
//! The reference finds neighbours with one global edge sort and builds groups by recursion over
//! the whole mesh. Here, every group lives around one welded vertex, so the work is done per
//! vertex *fan* (the good triangles around it, in triangle order), in parallel. The one global
//! order dependency of the reference (the first group to reach a "group with any" triangle fixes
//! its handedness) is kept by a sequential pass, in the reference's seed order, over the few fans
//! that contain such triangles.

use glam::Vec3;
use rayon::prelude::*;

use crate::{Faces, Mesh};

const NONE: u32 = u32::MAX;
/// Below this many triangles threading costs more than it saves.
const PARALLEL_MIN: usize = 20_000;
/// Vertices per parallel work item.
const BLOCK: usize = 2048;

const DEGENERATE: u8 = 1;
const GROUP_WITH_ANY: u8 = 2;
const ORIENT: u8 = 4;
const QUAD_ONE_DEGENERATE: u8 = 8;
const QUAD_FIRST: u8 = 16;
const QUAD_SECOND: u8 = 32;

/// One triangle of the (quad-split) mesh.
#[derive(Clone, Copy)]
struct Tri {
    /// Corner ids (positions in `Mesh::indices`), in the reference's vertex order.
    c: [u32; 3],
    /// Welded vertex ids of the corners.
    w: [u32; 3],
    /// For the second half of a quad pair: the quad corner this half lacks.
    missing: u32,
    /// Normalised first-order tangent and bitangent, signed by orientation.
    s: Vec3,
    t: Vec3,
    flags: u8,
}

/// The reference's `normalize_or_zero`: only an all-zero (below `f32::MIN_POSITIVE`) vector stays.
#[inline]
fn nz(v: Vec3) -> Vec3 {
    let nzc = |x: f32| x.abs() > f32::MIN_POSITIVE;
    if nzc(v.x) || nzc(v.y) || nzc(v.z) { v * (v.dot(v).sqrt()).recip() } else { v }
}

#[inline]
fn not_zero(x: f32) -> bool {
    x.abs() > f32::MIN_POSITIVE
}

#[inline]
fn pos(mesh: &Mesh, corner: u32) -> Vec3 {
    Vec3::from(mesh.positions[mesh.indices[corner as usize] as usize])
}

#[inline]
fn uv(mesh: &Mesh, corner: u32) -> [f32; 2] {
    mesh.uvs[mesh.indices[corner as usize] as usize]
}

/// The two halves of quad `c` (its four vertex indices) as local corner numbers: the shorter UV
/// diagonal, or on a tie the shorter position diagonal (the 0-2 one when those tie as well).
pub(crate) fn quad_halves(mesh: &Mesh, c: &[u32]) -> [[u8; 3]; 2] {
    let tx = [0, 1, 2, 3].map(|i| mesh.uvs[c[i] as usize]);
    let l = [(2, 0), (3, 1)].map(|(a, b): (usize, usize)| {
        let d = [tx[a][0] - tx[b][0], tx[a][1] - tx[b][1]];
        d[0] * d[0] + d[1] * d[1]
    });
    let diag02 = match l[0].partial_cmp(&l[1]) {
        Some(std::cmp::Ordering::Less) => true,
        Some(std::cmp::Ordering::Greater) => false,
        _ => {
            let p = [0, 1, 2, 3].map(|i| Vec3::from(mesh.positions[c[i] as usize]));
            let d = [(2, 0), (3, 1)].map(|(a, b): (usize, usize)| (p[a] - p[b]).length_squared());
            d[1] >= d[0]
        }
    };
    if diag02 { [[0, 1, 2], [0, 2, 3]] } else { [[0, 1, 3], [1, 2, 3]] }
}

/// Welds vertices with bit-identical position, normal and UV (-0 counts as +0, as `==` does):
/// `weld[v]` is the lowest vertex index with the same attributes.
fn weld(mesh: &Mesh) -> Vec<u32> {
    let n = mesh.positions.len();
    let key = |v: usize| -> [u32; 8] {
        let p = mesh.positions[v];
        let q = mesh.normals[v];
        let t = mesh.uvs[v];
        // Adding 0.0 turns -0.0 into +0.0, so both weld as the reference's `==` does.
        [p[0], p[1], p[2], q[0], q[1], q[2], t[0], t[1]].map(|x| (x + 0.0).to_bits())
    };
    let hash = |k: &[u32; 8]| -> u64 {
        let mut h = 0x9E37_79B9_7F4A_7C15u64;
        for &x in k {
            h = (h ^ x as u64).wrapping_mul(0xFF51_AFD7_ED55_8CCD);
            h ^= h >> 29;
        }
        h
    };
    let cap = (2 * n).next_power_of_two().max(16);
    let mask = cap - 1;
    // Open addressing; stores vertex index + 1 (0 = empty).
    let mut table = vec![0u32; cap];
    let mut out = vec![0u32; n];
    for v in 0..n {
        let k = key(v);
        let mut slot = (hash(&k) as usize) & mask;
        loop {
            let e = table[slot];
            if e == 0 {
                table[slot] = v as u32 + 1;
                out[v] = v as u32;
                break;
            }
            if key(e as usize - 1) == k {
                out[v] = e - 1;
                break;
            }
            slot = (slot + 1) & mask;
        }
    }
    out
}

/// Splits faces into triangles and computes each triangle's first-order frame and flags.
fn triangles(mesh: &Mesh, weld: &[u32]) -> Vec<Tri> {
    let mut tris = Vec::with_capacity(mesh.indices.len() / 3 + mesh.indices.len() / 8);
    let blank = Tri { c: [0; 3], w: [0; 3], missing: NONE, s: Vec3::ZERO, t: Vec3::ZERO, flags: 0 };
    mesh.for_each_face(|_, start, size| {
        let s = start as u32;
        if size == 3 {
            tris.push(Tri { c: [s, s + 1, s + 2], ..blank });
        } else {
            let c = &mesh.indices[start..start + 4];
            let halves = quad_halves(mesh, c);
            let missing = |h: [u8; 3]| (0..4u8).find(|i| !h.contains(i)).unwrap_or(3) as u32;
            tris.push(Tri {
                c: halves[0].map(|i| s + i as u32),
                missing: s + missing(halves[0]),
                flags: QUAD_FIRST,
                ..blank
            });
            tris.push(Tri {
                c: halves[1].map(|i| s + i as u32),
                missing: s + missing(halves[1]),
                flags: QUAD_SECOND,
                ..blank
            });
        }
    });
    let per_tri = |tri: &mut Tri| {
        tri.w = tri.c.map(|c| weld[mesh.indices[c as usize] as usize]);
        let v = tri.c.map(|c| pos(mesh, c));
        let vr = v.map(|p| p.to_array());
        if vr[0] == vr[1] || vr[1] == vr[2] || vr[2] == vr[0] {
            tri.flags |= DEGENERATE;
            return;
        }
        let tx = tri.c.map(|c| uv(mesh, c));
        let d_tx = [1, 2].map(|k| [tx[k][0] - tx[0][0], tx[k][1] - tx[0][1]]);
        let d_v = [v[1] - v[0], v[2] - v[0]];
        let signed = d_tx[0][0] * d_tx[1][1] - d_tx[0][1] * d_tx[1][0];
        let area = signed.abs();
        let s = (d_tx[1][1] * d_v[0]) - (d_tx[0][1] * d_v[1]);
        let t = (-d_tx[1][0] * d_v[0]) + (d_tx[0][0] * d_v[1]);
        tri.flags |= GROUP_WITH_ANY;
        if signed > 0.0 {
            tri.flags |= ORIENT;
        }
        if not_zero(area) {
            let sign = if signed > 0.0 { 1.0f32 } else { -1.0 };
            tri.s = nz(s) * sign;
            tri.t = nz(t) * sign;
            if not_zero(s.length() / area) && not_zero(t.length() / area) {
                tri.flags &= !GROUP_WITH_ANY;
            }
        }
    };
    if tris.len() >= PARALLEL_MIN {
        tris.par_iter_mut().with_min_len(4096).for_each(per_tri);
    } else {
        tris.iter_mut().for_each(per_tri);
    }
    if !matches!(mesh.faces, Faces::Triangles) {
        let tex_area = |tri: &Tri| {
            let tx = tri.c.map(|c| uv(mesh, c));
            let d = [1, 2].map(|k| [tx[k][0] - tx[0][0], tx[k][1] - tx[0][1]]);
            (d[0][0] * d[1][1] - d[0][1] * d[1][0]).abs()
        };
        let mut i = 0;
        while i < tris.len() {
            if tris[i].flags & QUAD_FIRST == 0 {
                i += 1;
                continue;
            }
            let (fa, fb) = (tris[i].flags, tris[i + 1].flags);
            let (da, db) = (fa & DEGENERATE != 0, fb & DEGENERATE != 0);
            if da != db {
                tris[i].flags |= QUAD_ONE_DEGENERATE;
                tris[i + 1].flags |= QUAD_ONE_DEGENERATE;
            } else if !da && (fa & ORIENT) != (fb & ORIENT) {
                // Force one handedness on a quad: the half with the larger UV area wins.
                let a_wins = fb & GROUP_WITH_ANY != 0 || tex_area(&tris[i]) >= tex_area(&tris[i + 1]);
                let (src, dst) = if a_wins { (i, i + 1) } else { (i + 1, i) };
                let o = tris[src].flags & ORIENT;
                tris[dst].flags = (tris[dst].flags & !ORIENT) | o;
            }
            i += 2;
        }
    }
    tris
}

/// Per welded vertex, the good-triangle corners around it (`t * 3 + j`), in triangle order.
struct Fans {
    start: Vec<u32>,
    entry: Vec<u32>,
}

fn fans(tris: &[Tri], vertex_count: usize) -> Fans {
    let mut start = vec![0u32; vertex_count + 1];
    for tri in tris.iter().filter(|t| t.flags & DEGENERATE == 0) {
        for &w in &tri.w {
            start[w as usize + 1] += 1;
        }
    }
    for i in 0..vertex_count {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut entry = vec![0u32; start[vertex_count] as usize];
    for (t, tri) in tris.iter().enumerate().filter(|(_, t)| t.flags & DEGENERATE == 0) {
        for (j, &w) in tri.w.iter().enumerate() {
            let f = &mut fill[w as usize];
            entry[*f as usize] = t as u32 * 3 + j as u32;
            *f += 1;
        }
    }
    Fans { start, entry }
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
    /// First-order tangent / bitangent projected onto the normal's plane.
    s: Vec<Vec3>,
    t: Vec<Vec3>,
    stack: Vec<u32>,
    members: Vec<u32>,
    sub: Vec<u32>,
}

impl Fan {
    fn load(&mut self, tris: &[Tri], entries: &[u32]) {
        self.tri.clear();
        self.corner.clear();
        self.flags.clear();
        self.nx.clear();
        self.pv.clear();
        for &e in entries {
            let (t, j) = ((e / 3) as usize, (e % 3) as usize);
            let tri = &tris[t];
            self.tri.push(t as u32);
            self.corner.push(tri.c[j]);
            self.flags.push(tri.flags);
            self.nx.push(tri.w[(j + 1) % 3]);
            self.pv.push(tri.w[(j + 2) % 3]);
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

fn same_face(a: u32, b: u32, tris: &[Tri]) -> bool {
    if a == b {
        return true;
    }
    let (lo, hi) = (a.min(b), a.max(b));
    hi == lo + 1 && tris[lo as usize].flags & QUAD_FIRST != 0
}

/// Everything the per-fan passes read.
struct Ctx<'a> {
    mesh: &'a Mesh,
    tris: &'a [Tri],
    fans: &'a Fans,
}

/// Angle-weighted average of the projected first-order tangents of `members` at the fan's
/// vertex (normal `n`).
fn evaluate(ctx: &Ctx, fan: &Fan, members: &[u32], n: Vec3, p1: Vec3) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for &m in members {
        let m = m as usize;
        if fan.flags[m] & GROUP_WITH_ANY != 0 {
            continue;
        }
        let p0 = Vec3::from(ctx.mesh.positions[fan.nx[m] as usize]);
        let p2 = Vec3::from(ctx.mesh.positions[fan.pv[m] as usize]);
        let v = [p0 - p1, p2 - p1].map(|v| nz(v - n.dot(v) * n));
        let cos = v[0].dot(v[1]).clamp(-1.0, 1.0);
        // f32 acos: the reference uses f64, the weights differ by ~1e-7 relative, far below 0.01 degree.
        let angle = cos.acos();
        sum += angle * fan.s[m];
    }
    nz(sum)
}

/// Whether no two members' projected frames are exactly opposite, the only way the reference's
/// sub-group test (threshold cos = -1) can split a group. Cheap when all point into one
/// half-space; otherwise the exact pairwise test.
fn no_subgroups(ctx: &Ctx, fan: &Fan, members: &[u32]) -> bool {
    let mut ms = Vec3::ZERO;
    let mut mt = Vec3::ZERO;
    for &m in members {
        ms += fan.s[m as usize];
        mt += fan.t[m as usize];
    }
    // Every vector strictly inside one half-space (a margin of ~0.06 degree): no two opposite.
    // Squared and scale-free, so the bitangents need no normalising here.
    let inside = |x: Vec3, m: Vec3| {
        let d = x.dot(m);
        d > 0.0 && d * d > 1e-6 * x.length_squared() * m.length_squared()
    };
    if members.iter().all(|&m| inside(fan.s[m as usize], ms) && inside(fan.t[m as usize], mt)) {
        return true;
    }
    members.iter().all(|&a| members.iter().all(|&b| joins(ctx, fan, a, b)))
}

fn joins(ctx: &Ctx, fan: &Fan, a: u32, b: u32) -> bool {
    let (a, b) = (a as usize, b as usize);
    (fan.flags[a] | fan.flags[b]) & GROUP_WITH_ANY != 0
        || same_face(fan.tri[a], fan.tri[b], ctx.tris)
        || (fan.s[a].dot(fan.s[b]) > -1.0 && nz(fan.t[a]).dot(nz(fan.t[b])) > -1.0)
}

/// Groups (where `group[v]`) and evaluates every fan of vertices `v0..v1`, writing one
/// `[x, y, z, w]` per fan position into `out` (w = 0: no frame). `assigned` holds the labels the
/// sequential pass gave the other fans.
fn process_block(
    ctx: &Ctx,
    v0: usize,
    v1: usize,
    assigned: &mut [u32],
    out: &mut [[f32; 4]],
    group: &[bool],
    fan: &mut Fan,
) {
    let base = ctx.fans.start[v0] as usize;
    for v in v0..v1 {
        let (lo, hi) = (ctx.fans.start[v] as usize, ctx.fans.start[v + 1] as usize);
        if lo == hi {
            continue;
        }
        fan.load(ctx.tris, &ctx.fans.entry[lo..hi]);
        let k = hi - lo;
        let (lo, hi) = (lo - base, hi - base);
        fan.assigned.clear();
        let mut groups = 0u32;
        if group[v] {
            fan.assigned.resize(k, NONE);
            // Seeds in fan order = the reference's global seed order restricted to this vertex.
            for a in 0..k {
                if fan.assigned[a] != NONE || fan.flags[a] & GROUP_WITH_ANY != 0 {
                    continue;
                }
                let o = fan.flags[a] & ORIENT;
                let label = (groups << 1) | (o != 0) as u32;
                groups += 1;
                let tris = ctx.tris;
                fan.flood(a, label, |t| tris[t].flags & ORIENT == o);
            }
        } else {
            fan.assigned.extend_from_slice(&assigned[lo..hi]);
            groups = fan.assigned.iter().filter(|&&a| a != NONE).map(|a| (a >> 1) + 1).max().unwrap_or(0);
        }
        // The vertex's own position and normal (all fan corners weld to it).
        let p1 = Vec3::from(ctx.mesh.positions[v]);
        let n = Vec3::from(ctx.mesh.normals[v]);
        fan.s.clear();
        fan.t.clear();
        for b in 0..k {
            let tri = &ctx.tris[fan.tri[b] as usize];
            fan.s.push(nz(tri.s - n.dot(tri.s) * n));
            fan.t.push(tri.t - n.dot(tri.t) * n);
        }
        let out = &mut out[lo..hi];
        out.fill([0.0; 4]);
        let mut members = std::mem::take(&mut fan.members);
        let mut sub = std::mem::take(&mut fan.sub);
        for g in 0..groups {
            members.clear();
            let mut label = 0;
            if groups == 1 {
                for (b, &a) in fan.assigned.iter().enumerate() {
                    if a != NONE {
                        members.push(b as u32);
                        label = a;
                    }
                }
            } else {
                for (b, &a) in fan.assigned.iter().enumerate() {
                    if a != NONE && a >> 1 == g {
                        members.push(b as u32);
                        label = a;
                    }
                }
            }
            let w = if label & 1 != 0 { 1.0 } else { -1.0 };
            if no_subgroups(ctx, fan, &members) {
                let s = evaluate(ctx, fan, &members, n, p1);
                for &m in &members {
                    out[m as usize] = [s.x, s.y, s.z, w];
                }
            } else {
                // Rare: frames exactly opposite within one group split it into sub-groups.
                for &a in &members {
                    sub.clear();
                    sub.extend(members.iter().copied().filter(|&b| joins(ctx, fan, a, b)));
                    let s = evaluate(ctx, fan, &sub, n, p1);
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
                    let w = if fan.assigned[b] >> 1 >= fan.assigned[b - 1] >> 1 { y[3] } else { x[3] };
                    [s.x, s.y, s.z, w]
                }
                (true, false) => x,
                (false, _) => y,
            };
            out[b - 1] = z;
            out[b] = z;
        }
    }
}

/// Runs MikkTSpace; returns per-corner `[x, y, z, w]` and whether each corner got no frame.
pub(crate) fn generate(mesh: &Mesh) -> (Vec<[f32; 4]>, Vec<bool>) {
    let nv = mesh.positions.len();
    let weld = weld(mesh);
    let mut tris = triangles(mesh, &weld);
    let fans = fans(&tris, nv);
    let total = fans.entry.len();
    let parallel = tris.len() >= PARALLEL_MIN;

    // Vertices whose fan holds a group-with-any triangle are grouped sequentially, below.
    let mut group = vec![true; nv];
    let mut any_gwa = false;
    for tri in tris.iter().filter(|t| t.flags & (GROUP_WITH_ANY | DEGENERATE) == GROUP_WITH_ANY) {
        any_gwa = true;
        for &w in &tri.w {
            group[w as usize] = false;
        }
    }

    let mut assigned = vec![NONE; if any_gwa { total } else { 0 }];
    if any_gwa {
        // The reference's seed order: good triangles in order, corners in order.
        let mut fanpos = vec![NONE; tris.len() * 3];
        for (p, &e) in fans.entry.iter().enumerate() {
            fanpos[e as usize] = p as u32;
        }
        let mut counts = vec![0u32; nv];
        let mut reached = vec![false; tris.len()];
        let mut fan = Fan::default();
        for t in 0..tris.len() {
            let f = tris[t].flags;
            if f & (DEGENERATE | GROUP_WITH_ANY) != 0 {
                continue;
            }
            for j in 0..3 {
                let v = tris[t].w[j] as usize;
                if group[v] {
                    continue;
                }
                let (lo, hi) = (fans.start[v] as usize, fans.start[v + 1] as usize);
                let a = fanpos[t * 3 + j] as usize - lo;
                if assigned[lo + a] != NONE {
                    continue;
                }
                fan.load(&tris, &fans.entry[lo..hi]);
                fan.assigned.clear();
                fan.assigned.extend_from_slice(&assigned[lo..hi]);
                let o = f & ORIENT;
                let label = (counts[v] << 1) | (o != 0) as u32;
                counts[v] += 1;
                let tris_ref = &mut tris;
                fan.flood(a, label, |u| {
                    let tu = &mut tris_ref[u];
                    if tu.flags & GROUP_WITH_ANY != 0 && !reached[u] {
                        // The first group to reach it fixes its handedness.
                        tu.flags = (tu.flags & !ORIENT) | o;
                    }
                    let ok = tu.flags & ORIENT == o;
                    if ok {
                        reached[u] = true;
                    }
                    ok
                });
                assigned[lo..hi].copy_from_slice(&fan.assigned);
            }
        }
    }

    let mut fan_out = vec![[0.0f32; 4]; total];
    {
        let ctx = Ctx { mesh, tris: &tris, fans: &fans };
        let run = |(v0, v1, a, o): (usize, usize, &mut [u32], &mut [[f32; 4]])| {
            let mut fan = Fan::default();
            process_block(&ctx, v0, v1, a, o, &group, &mut fan);
        };
        let blocks = split_blocks(&fans, nv, &mut assigned, &mut fan_out);
        if parallel {
            blocks.into_par_iter().for_each(run);
        } else {
            blocks.into_iter().for_each(run);
        }
    }

    let mut out = vec![[0.0f32; 4]; mesh.indices.len()];
    for (p, &e) in fans.entry.iter().enumerate() {
        out[tris[(e / 3) as usize].c[(e % 3) as usize] as usize] = fan_out[p];
    }
    // Degenerate triangles copy the frame of the first good corner at the same welded vertex.
    for tri in tris.iter().filter(|t| t.flags & (DEGENERATE | QUAD_ONE_DEGENERATE) == DEGENERATE) {
        for j in 0..3 {
            let w = tri.w[j] as usize;
            let (a, b) = (fans.start[w] as usize, fans.start[w + 1] as usize);
            if a < b {
                let e = fans.entry[a];
                let src = tris[(e / 3) as usize].c[(e % 3) as usize];
                out[tri.c[j] as usize] = out[src as usize];
            }
        }
    }
    // A quad with one degenerate half: its lone corner copies the good half's corner at the same
    // position.
    for tri in tris.iter().filter(|t| t.flags & (DEGENERATE | QUAD_ONE_DEGENERATE) == QUAD_ONE_DEGENERATE) {
        let m = tri.missing;
        let pm = pos(mesh, m).to_array();
        if let Some(&src) = tri.c.iter().find(|&&c| pos(mesh, c).to_array() == pm) {
            out[m as usize] = out[src as usize];
        }
    }
    let missing = out.iter().map(|t| t[3] == 0.0).collect();
    (out, missing)
}

type Block<'a> = (usize, usize, &'a mut [u32], &'a mut [[f32; 4]]);

/// Cuts the fan-position arrays into per-block pieces of `BLOCK` vertices each (`a` may be empty:
/// then every block gets an empty piece).
fn split_blocks<'a>(
    fans: &Fans,
    nv: usize,
    mut a: &'a mut [u32],
    mut b: &'a mut [[f32; 4]],
) -> Vec<Block<'a>> {
    let mut blocks = Vec::with_capacity(nv / BLOCK + 1);
    let mut v0 = 0;
    while v0 < nv {
        let v1 = (v0 + BLOCK).min(nv);
        let len = (fans.start[v1] - fans.start[v0]) as usize;
        let la = if a.is_empty() { 0 } else { len };
        let (ha, ta) = std::mem::take(&mut a).split_at_mut(la);
        let (hb, tb) = std::mem::take(&mut b).split_at_mut(len);
        blocks.push((v0, v1, ha, hb));
        a = ta;
        b = tb;
        v0 = v1;
    }
    blocks
}
