//! Per-vertex accumulation with Gram-Schmidt: every triangle adds its UV-derivative tangent and
//! bitangent to its three vertices; each vertex then projects the sum onto its normal's plane.
//! No welding, no groups, no splitting: one frame per input vertex.

use glam::Vec3;
use rayon::prelude::*;

use crate::Mesh;

/// Runs the fast method; returns per-corner tangents, w = 0 where a corner got no frame.
pub(crate) fn generate(mesh: &Mesh) -> Vec<[f32; 4]> {
    let n = mesh.positions.len();
    let tris = mesh.triangulated();
    let mut sacc = vec![Vec3::ZERO; n];
    let mut tacc = vec![Vec3::ZERO; n];
    for c in tris.chunks_exact(3) {
        let [a, b, d] = [c[0] as usize, c[1] as usize, c[2] as usize];
        let p = [a, b, d].map(|i| Vec3::from(mesh.positions[i]));
        let uv = [a, b, d].map(|i| mesh.uvs[i]);
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let (du1, dv1) = (uv[1][0] - uv[0][0], uv[1][1] - uv[0][1]);
        let (du2, dv2) = (uv[2][0] - uv[0][0], uv[2][1] - uv[0][1]);
        let det = du1 * dv2 - du2 * dv1;
        if det == 0.0 || !det.is_finite() {
            continue;
        }
        // Dividing by the UV area weights each triangle by its 3D area over its UV area, the
        // classic (Lengyel) weighting.
        let r = 1.0 / det;
        let s = (e1 * dv2 - e2 * dv1) * r;
        let t = (e2 * du1 - e1 * du2) * r;
        if !(s.is_finite() && t.is_finite()) {
            continue;
        }
        for i in [a, b, d] {
            sacc[i] += s;
            tacc[i] += t;
        }
    }
    let per_vertex = |i: usize| -> [f32; 4] {
        let nrm = Vec3::from(mesh.normals[i]);
        // Gram-Schmidt against the unit normal, twice: where the sum lies close to the normal,
        // one pass leaves rounding that is large next to what remains; the second removes it.
        let unit = nrm.normalize_or_zero();
        let mut s = sacc[i];
        for _ in 0..2 {
            s -= unit * unit.dot(s);
        }
        let len = s.length();
        // Less than a millionth of the sum left: no direction worth trusting.
        if !(len > 1e-6 * sacc[i].length()) || !(len > 0.0) || !len.is_finite() {
            return [0.0; 4];
        }
        let s = s / len;
        let w = if nrm.cross(s).dot(tacc[i]) < 0.0 {
            -1.0
        } else {
            1.0
        };
        [s.x, s.y, s.z, w]
    };
    let per: Vec<[f32; 4]> = if n >= 50_000 {
        (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .map(per_vertex)
            .collect()
    } else {
        (0..n).map(per_vertex).collect()
    };
    mesh.indices.iter().map(|&v| per[v as usize]).collect()
}
