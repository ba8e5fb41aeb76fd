//! The general path: the reference's grouping, literally, for the fans that are not plain.

use super::*;

/// One fan, gathered into flat local arrays so the passes below touch each triangle once.
#[derive(Default)]
pub(super) struct Fan {
    /// Triangle of each fan position.
    tri: Vec<u32>,
    /// Output corner id of each fan position.
    pub(super) corner: Vec<u32>,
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
    pub(super) out: Vec<[f32; 4]>,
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
        // The reference pairs the triangles on each edge {v, x} in triangle order (fan order):
        // each one not yet paired takes the first later one that runs the edge the other way
        // and is not yet paired. The pairing is mutual, so on a non-manifold edge (three or more
        // triangles) some stay unpaired. Edges {v, nx} and {v, pv} of one triangle differ, so
        // handling both slots of each position in order is that greedy, edge by edge.
        for a in 0..k {
            if self.next[a] == NONE {
                // Across v -> nx: a later triangle running nx -> v (its previous vertex is nx).
                let x = self.nx[a];
                if let Some(b) = (a + 1..k).find(|&b| self.pv[b] == x && self.prev[b] == NONE) {
                    self.next[a] = b as u32;
                    self.prev[b] = a as u32;
                }
            }
            if self.prev[a] == NONE {
                let x = self.pv[a];
                if let Some(b) = (a + 1..k).find(|&b| self.nx[b] == x && self.next[b] == NONE) {
                    self.prev[a] = b as u32;
                    self.next[b] = a as u32;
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
/// vertex, laid on the normal's plane. The same operations in the same order as [`PlainBatch`].
fn evaluate(fan: &Fan, members: &[u32], n: Vec3) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for &m in members {
        let m = m as usize;
        if fan.flags[m] & GROUP_WITH_ANY != 0 {
            continue;
        }
        sum += fan.angle[m] * fan.s[m];
    }
    group_tangent(sum, n)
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
pub(super) fn general_fan(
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
            let s = evaluate(fan, &members, n);
            for &m in &members {
                out[m as usize] = [s.x, s.y, s.z, w];
            }
        } else {
            // Rare: frames exactly opposite within one group split it into sub-groups.
            for &a in &members {
                sub.clear();
                sub.extend(members.iter().copied().filter(|&b| joins(ctx, fan, a, b)));
                let s = evaluate(fan, &sub, n);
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
                let s = if sx == sy { sx } else { group_tangent(sx + sy, n) };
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
pub(super) fn group_with_any(tris: &mut Tris, fans: &Fans, nv: usize) -> (Vec<u32>, Vec<bool>) {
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
