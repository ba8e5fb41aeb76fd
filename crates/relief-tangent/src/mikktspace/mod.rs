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
//! A plain fan is summed as the triangle pass goes: the pass computes every corner's share and
//! adds it to its vertex's [`FanSums`], in triangle order, which is fan order. With threads the
//! pass runs in chunks, and a vertex whose triangles all lie in one chunk is summed by that
//! chunk alone; the few fans two chunks share are gathered afterwards by [`PlainBatch`].
//!
//! Every path (one chunk, many, gathered, general) evaluates a corner with the same [`corner`]
//! and sums in fan order, so a plain fan gets the same bits on each (tested): the result does
//! not depend on the thread count.
//!
//! The one global order dependency of the reference (the first group to reach a "group with
//! any" triangle fixes its handedness) is kept by a sequential pass, in the reference's seed
//! order, over the few fans that contain such triangles.
//!
//! Memory is the other half of speed: fresh pages cost more than the arithmetic here, so the
//! per-triangle data is a few flat arrays (no per-corner copies) and the output is written once.
//!
//! In order: [`mod@weld`], [`mod@triangles`] (the triangle pass and the fan sums), the fan index
//! ([`Fans`]), [`plain`] and [`general`] fans, and the output in [`generate_with`].

use glam::Vec3;
use rayon::prelude::*;

use crate::{Faces, Mesh, onto_plane};

mod general;
mod plain;
mod triangles;
mod weld;

use general::{Fan, general_fan, group_with_any};
use plain::{PlainBatch, plain_umbrella};
use triangles::{FanSums, Layout, SHARED, Shares, Tris, avx2, owners, triangles};
use weld::weld;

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

/// A group's tangent from the sum of its members' shares: the reference's `nz(sum)`, laid on the
/// plane of the vertex normal `n` where it leaves it ([`onto_plane`]). The last step of every
/// path (summed in the pass, gathered, general), so they agree bit for bit.
#[inline]
fn group_tangent(sum: Vec3, n: Vec3) -> Vec3 {
    onto_plane(nz(sum), n)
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

/// How many triangles the faces of `mesh` split into.
fn triangle_count(mesh: &Mesh) -> usize {
    match &mesh.faces {
        Faces::Triangles => mesh.indices.len() / 3,
        Faces::Quads => mesh.indices.len() / 4 * 2,
        Faces::Mixed(sizes) => sizes.iter().map(|&k| k as usize - 2).sum(),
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

/// Whether `x` lies strictly inside the half-space around `m` (a margin of ~0.06 degree).
/// Squared and scale-free, so neither vector needs normalising. If every frame of a group lies
/// inside one such half-space, no two are exactly opposite: the only way the reference's
/// sub-group test (threshold cos = -1) can split a group.
#[inline]
fn inside(x: Vec3, m: Vec3) -> bool {
    let d = x.dot(m);
    d > 0.0 && d * d > 1e-6 * x.length_squared() * m.length_squared()
}

/// A corner a general fan gave its frame: (corner, frame).
type Listed = (u32, [f32; 4]);

/// Runs MikkTSpace; returns per-corner `[x, y, z, w]`, w = 0 where a corner got no frame, and
/// whether every corner is known usable as it is (then the caller's fallback scan has nothing
/// to do; `false` only means it must look).
pub(crate) fn generate(mesh: &Mesh) -> (Vec<[f32; 4]>, bool) {
    generate_simd(mesh, true, None, avx2())
}

/// [`generate`]; `plain` = false sends every fan down the general path, and `chunk` overrides
/// how the triangle pass is cut: `Some(0)` adds no shares (every plain fan is gathered by
/// [`PlainBatch`]), `Some(n)` chunks of about n triangles, whose own fans are summed in the
/// pass. `None`: one chunk on one thread or for a small mesh, else a few per thread. For
/// tests: every choice gives the same bits.
#[cfg(test)]
pub(crate) fn generate_with(mesh: &Mesh, plain: bool, chunk: Option<usize>) -> Vec<[f32; 4]> {
    generate_simd(mesh, plain, chunk, avx2()).0
}

/// [`generate_with`]; `simd` = false keeps the triangle pass on the default x86-64 build even
/// where the CPU has AVX2 (for tests: the same bits).
fn generate_simd(mesh: &Mesh, plain: bool, chunk: Option<usize>, simd: bool) -> (Vec<[f32; 4]>, bool) {
    let nv = mesh.positions.len();
    let count = triangle_count(mesh);
    let threads = rayon::current_num_threads();
    let parallel = count >= PARALLEL_MIN && threads > 1;
    // Even, so no quad of a quad mesh straddles two chunks.
    let chunk = chunk
        .unwrap_or(if parallel { count.div_ceil(4 * threads).max(4096) } else { count })
        .next_multiple_of(2);
    let weld = weld(mesh);
    let sums: Vec<FanSums> =
        if chunk == 0 {
            Vec::new()
        } else if parallel {
            // Fresh pages are faulted in by the threads side by side.
            (0..nv).into_par_iter().with_min_len(1 << 14).map(|_| FanSums::default()).collect()
        } else {
            (0..nv).map(|_| FanSums::default()).collect()
        };
    let owner = (chunk > 0 && count > chunk).then(|| owners(mesh, &weld, chunk));
    let shares = Shares {
        chunk: chunk.max(2),
        parallel,
        sums: (chunk > 0).then_some(&sums[..]),
        owner: owner.as_deref(),
        avx2: simd,
    };
    let mut tris = triangles(mesh, &weld, shares);
    drop(weld);
    let fans = fans(&tris, nv);
    let (assigned, grouped_here) = group_with_any(&mut tris, &fans, nv);
    let ctx = Ctx { mesh, tris: &tris };

    // Per vertex: the plain fan's frame, or zero (no fan, or see `general`).
    let mut frame = vec![[0.0f32; 4]; nv];
    // (corner, frame) of the fans that took the general path.
    // Also whether every frame it made is usable (a vertex's w is 0 where it has no plain frame:
    // no fan, or a general one, whose corners are checked as they are listed).
    let block = |(b, frame): (usize, &mut [[f32; 4]])| -> (Vec<Listed>, bool) {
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
                        let tangent = group_tangent(sums[v].weighted(), Vec3::from(mesh.normals[v]));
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
        let framed = frame.iter().filter(|f| f[3] != 0.0);
        let usable = framed.chain(general.iter().map(|g| &g.1)).fold(true, |ok, f| ok & crate::usable(*f));
        (general, usable)
    };
    let general: Vec<(Vec<Listed>, bool)> = if parallel {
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
    // Every corner of a good triangle was written a usable frame, unless a block says otherwise;
    // degenerate triangles (below) are not checked here.
    let mut usable = general.iter().all(|g| g.1);
    for (c, f) in general.into_iter().flat_map(|g| g.0) {
        out[c as usize] = f;
    }

    // Degenerate triangles copy the frame of the first good corner at the same welded vertex.
    for t in 0..tris.len() {
        if tris.flags[t] & (DEGENERATE | QUAD_ONE_DEGENERATE) != DEGENERATE {
            continue;
        }
        usable = false;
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
        usable = false;
        let m = tris.layout.lacks(t);
        let pm = mesh.positions[mesh.indices[m as usize] as usize];
        let corners = tris.layout.corners(t);
        if let Some(&src) = corners
            .iter()
            .find(|&&c| mesh.positions[mesh.indices[c as usize] as usize] == pm)
        {
            // The good half's frame, laid on this corner's plane (its normal may differ).
            let [x, y, z, w] = out[src as usize];
            let n = Vec3::from(mesh.normals[mesh.indices[m as usize] as usize]);
            let t = onto_plane(Vec3::new(x, y, z), n);
            out[m as usize] = [t.x, t.y, t.z, w];
        }
    }
    (out, usable)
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
        let shares = Shares { chunk: 2, parallel: false, sums: None, owner: None, avx2: false };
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
    fn known_usable_is_only_said_of_usable_corners() {
        let mut meshes = vec![uv_sphere(24, 12), cube(), torus(16, 8, true), cylinder(12, 3), torus(160, 80, true)];
        meshes.extend((0..40).map(|seed| random_mesh(seed, 9, 7)));
        meshes.extend([crate::tests::bowtie(), crate::tests::fin()]);
        let mut said = 0;
        for m in &meshes {
            let (corners, usable) = generate(m);
            if usable {
                said += 1;
                assert!(corners.iter().all(|t| crate::usable(*t)));
            }
        }
        // The smooth shapes are known usable, so their fallback scan is skipped.
        assert!(said >= 5, "{said}");
    }

    #[test]
    fn the_avx2_pass_gets_the_default_builds_bits() {
        if !avx2() {
            eprintln!("no AVX2 on this CPU: only the default build runs");
            return;
        }
        let mut meshes = vec![uv_sphere(24, 12), cube(), torus(15, 7, true), cylinder(12, 3)];
        meshes.extend((0..40).map(|seed| random_mesh(seed, 9, 7)));
        for m in &meshes {
            for chunk in [Some(0), Some(8), None] {
                assert_eq!(
                    bits(&generate_simd(m, true, chunk, true).0),
                    bits(&generate_simd(m, true, chunk, false).0),
                    "{chunk:?}"
                );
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
