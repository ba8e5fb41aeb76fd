//! Welding: vertices with bit-identical attributes become one, the lowest index.

use std::sync::atomic::AtomicU32;
use std::sync::atomic::Ordering::Relaxed;

use super::*;

/// Welds vertices with bit-identical position, normal and UV (-0 counts as +0, as `==` does):
/// `weld[v]` is the lowest vertex index with the same attributes.
pub(super) fn weld(mesh: &Mesh) -> Vec<u32> {
    let n = mesh.positions.len();
    let threads = rayon::current_num_threads();
    // Parts side by side for the threads, and small enough that each part's table stays in a
    // core's cache (random probes into one large table miss it, and that was most of the time
    // of one large weld).
    let parts = if n < PARALLEL_MIN || threads == 1 { 1 } else { 2 * threads };
    let thread_bits = parts.next_power_of_two().trailing_zeros();
    let cache_bits = n.div_ceil(PART_VERTICES).next_power_of_two().trailing_zeros();
    weld_in_parts(mesh, thread_bits.max(cache_bits).min(6))
}

/// Vertices per weld part at most (as far as 64 parts allow): a table of 2^16 slots, 512 KiB.
const PART_VERTICES: usize = 1 << 15;

/// [`fn@weld`], in `2^bits` parts side by side (the same result for every `bits`).
pub(super) fn weld_in_parts(mesh: &Mesh, bits: u32) -> Vec<u32> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::torus;
    use crate::tests::random_mesh;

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
}
