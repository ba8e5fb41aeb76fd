//! Plain fans: the umbrella test, and the gathered evaluation for fans no chunk summed.

use super::*;

/// Whether the fan `entries` is plain in shape (see the module docs): one manifold umbrella of
/// triangles of one handedness, none group-with-any. Returns its handedness `w`, or `None`
/// when the fan needs [`general_fan`].
pub(super) fn plain_umbrella(tris: &Tris, entries: &[u32]) -> Option<f32> {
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
pub(super) struct PlainBatch {
    /// Per corner: the vertex normal, the triangle's frame and the two edges leaving the vertex.
    src: [[f32; BATCH]; 15],
    s: [[f32; BATCH]; 3],
    t: [[f32; BATCH]; 3],
    angle: [f32; BATCH],
}

impl PlainBatch {
    pub(super) fn new() -> Box<Self> {
        Box::new(PlainBatch {
            src: [[0.0; BATCH]; 15],
            s: [[0.0; BATCH]; 3],
            t: [[0.0; BATCH]; 3],
            angle: [0.0; BATCH],
        })
    }

    /// Writes the frames of the plain fans `fans` (vertex, handedness) into `frame`, indexed
    /// from vertex `first`; a fan whose frames turn out exactly opposite goes to `general`.
    pub(super) fn run(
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
                    let tangent = group_tangent(sum, Vec3::from(ctx.mesh.normals[v as usize]));
                    frame[v as usize - first] = [tangent.x, tangent.y, tangent.z, w];
                } else {
                    general.push(v);
                }
                lo = hi;
            }
        }
    }
}
