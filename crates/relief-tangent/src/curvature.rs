//! The surface's curvature at each vertex, as a curvature-aware parallax technique reads it: the
//! quadric `a du^2 + b dv^2` by which the surface falls below the vertex's tangent plane at a UV
//! offset `(du, dv)` (Oliveira and Policarpo's curved relief mapping, 2005, fits the same
//! per-vertex coefficients).
//!
//! For vertex `i` with normal `n`, every neighbour `j` (a vertex sharing a face with it) gives one
//! sample: its UV offset `(du, dv)` and its drop `z = -n . (p_j - p_i)` below the tangent plane.
//! The coefficients `(a, c, b)` of `z = a du^2 + 2 c du dv + b dv^2` are fitted by least squares
//! over the samples, each divided by `du^2 + dv^2` so that near and far neighbours weigh alike
//! (this fits the normal curvature by direction). The cross term `c` is fitted (so it does not
//! bias `a` and `b`) but not returned: along principal directions aligned with `u` and `v`, as on
//! spheres, tori and cylinders from their usual parametrisation, it is zero.
//!
//! Units: world height per square UV unit, so the result is independent of any texture's size.
//! Positive coefficients: the surface curves away from its normal (convex); negative: toward it.
//! Vertices whose neighbours span only two UV directions (a corner of an open grid) are fitted
//! without the cross term; those with fewer fall back to the mean of their samples in both
//! coefficients, and to `(0, 0)` without samples; a mesh that fails [`Mesh::validate`] gives `(0, 0)` everywhere.
//! Every result is finite.

use crate::Mesh;

/// Per vertex of `mesh`, `[a, b]`: the surface lies `a du^2 + b dv^2` below the vertex's tangent
/// plane at UV offset `(du, dv)` (see the module docs).
#[must_use]
pub fn vertex_quadrics(mesh: &Mesh) -> Vec<[f32; 2]> {
    let n = mesh.positions.len();
    if mesh.validate().is_err() {
        return vec![[0.0, 0.0]; n];
    }
    // Normal equations per vertex: the 3x3 symmetric matrix (6 entries) and the right-hand side.
    let mut ata = vec![[0.0f64; 6]; n];
    let mut atb = vec![[0.0f64; 3]; n];
    let mut mean = vec![(0.0f64, 0usize); n];
    let tri = mesh.triangulated();
    let mut add = |i: usize, j: usize| {
        let (Some(p), Some(q), Some(ni), Some(ui), Some(uj)) =
            (mesh.positions.get(i), mesh.positions.get(j), mesh.normals.get(i), mesh.uvs.get(i), mesh.uvs.get(j))
        else {
            return;
        };
        let e = [f64::from(q[0] - p[0]), f64::from(q[1] - p[1]), f64::from(q[2] - p[2])];
        let nn = [f64::from(ni[0]), f64::from(ni[1]), f64::from(ni[2])];
        let len = (nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]).sqrt();
        let (du, dv) = (f64::from(uj[0] - ui[0]), f64::from(uj[1] - ui[1]));
        let r2 = du * du + dv * dv;
        if !(len > 0.0 && r2 > 1e-20 && len.is_finite() && r2.is_finite()) {
            return;
        }
        let z = -(nn[0] * e[0] + nn[1] * e[1] + nn[2] * e[2]) / len;
        let row = [du * du / r2, 2.0 * du * dv / r2, dv * dv / r2];
        let y = z / r2;
        if !y.is_finite() {
            return;
        }
        let m = &mut ata[i];
        m[0] += row[0] * row[0];
        m[1] += row[0] * row[1];
        m[2] += row[0] * row[2];
        m[3] += row[1] * row[1];
        m[4] += row[1] * row[2];
        m[5] += row[2] * row[2];
        for k in 0..3 {
            atb[i][k] += row[k] * y;
        }
        mean[i].0 += y;
        mean[i].1 += 1;
    };
    for t in tri.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        // Each directed edge once per face: a shared edge is counted by both faces, which weighs
        // every neighbour by the faces it shares, the same for every vertex.
        for (i, j) in [(a, b), (b, a), (b, c), (c, b), (c, a), (a, c)] {
            add(i, j);
        }
    }
    (0..n)
        .map(|i| {
            let m = ata[i];
            let (s, k) = mean[i];
            let fallback = if k > 0 { (s / k as f64) as f32 } else { 0.0 };
            let solved = solve3([[m[0], m[1], m[2]], [m[1], m[3], m[4]], [m[2], m[4], m[5]]], atb[i]);
            // Two directions only (a corner of an open grid): fit a and b without the cross term.
            let q = match solved {
                Some([a, _, b]) => [a as f32, b as f32],
                None => solve2([[m[0], m[2]], [m[2], m[5]]], [atb[i][0], atb[i][2]])
                    .map_or([fallback, fallback], |[a, b]| [a as f32, b as f32]),
            };
            if q.iter().all(|v| v.is_finite()) { q } else { [0.0, 0.0] }
        })
        .collect()
}

/// Solves the 2x2 system `m x = r`; `None` when `m` is near singular.
fn solve2(m: [[f64; 2]; 2], r: [f64; 2]) -> Option<[f64; 2]> {
    let d = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    if !(d.abs() > 1e-9 * scale * scale) {
        return None;
    }
    Some([(r[0] * m[1][1] - m[0][1] * r[1]) / d, (m[0][0] * r[1] - m[1][0] * r[0]) / d])
}

/// Solves `m x = r` by Cramer's rule; `None` when `m` is near singular (relative to its size).
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(m);
    let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    if !(d.abs() > 1e-9 * scale * scale * scale) {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut mk = m;
        for row in 0..3 {
            mk[row][k] = r[row];
        }
        *o = det(mk) / d;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;
    use std::f32::consts::PI;

    #[test]
    fn a_sphere_curves_as_its_uv_stretch_says_and_a_plane_not_at_all() {
        // Radius 1, u once around (2 pi cos(lat) per UV unit), v pole to pole (pi per UV unit):
        // a = (2 pi cos lat)^2 / 2, b = pi^2 / 2.
        let m = shapes::uv_sphere(96, 48);
        let q = vertex_quadrics(&m);
        for (k, uv) in m.uvs.iter().enumerate() {
            if (uv[1] - 0.5).abs() > 0.3 {
                continue;
            }
            let lat = PI * (uv[1] - 0.5);
            let (a, b) = (2.0 * (PI * lat.cos()).powi(2), PI * PI / 2.0);
            assert!((q[k][0] - a).abs() < 0.02 * a && (q[k][1] - b).abs() < 0.02 * b, "vertex {k} at {uv:?}: {:?} vs ({a}, {b})", q[k]);
        }
        let p = shapes::plane(8, 8);
        assert!(vertex_quadrics(&p).iter().all(|q| q[0].abs() < 1e-6 && q[1].abs() < 1e-6));
    }

    #[test]
    fn a_torus_is_a_saddle_inside_and_a_cylinder_curves_one_way() {
        let t = shapes::torus(96, 48, false);
        let q = vertex_quadrics(&t);
        let (convex, saddle) = q.iter().fold((0, 0), |(c, s), q| {
            (c + usize::from(q[0] > 0.0 && q[1] > 0.0), s + usize::from((q[0] > 0.0) != (q[1] > 0.0)))
        });
        assert!(convex > 0 && saddle > 0, "{convex} {saddle}");
        let c = shapes::cylinder(64, 4);
        let q = vertex_quadrics(&c);
        // Around the side: curved along u only (v runs along the axis). Caps may differ.
        let side: Vec<&[f32; 2]> = q.iter().zip(&c.normals).filter(|(_, n)| n[1].abs() < 1e-3).map(|(q, _)| q).collect();
        assert!(!side.is_empty());
        assert!(side.iter().all(|q| q[0] > 0.1 && q[1].abs() < 1e-3 * q[0].max(1.0)), "{side:?}");
    }

    #[test]
    fn broken_meshes_give_finite_quadrics() {
        // Degenerate but valid: a zero normal, two vertices sharing a UV, a huge coordinate.
        let mut m = shapes::uv_sphere(8, 4);
        m.normals[6] = [0.0, 0.0, 0.0];
        m.uvs[7] = m.uvs[8];
        m.positions[9] = [3e38, -3e38, 3e38];
        let q = vertex_quadrics(&m);
        assert_eq!(q.len(), m.positions.len());
        assert!(q.iter().flatten().all(|v| v.is_finite()), "{q:?}");
        // Invalid: flat everywhere, never a panic.
        m.positions[5] = [f32::NAN, 0.0, 0.0];
        m.indices.extend_from_slice(&[0, 1, 10_000]);
        assert!(vertex_quadrics(&m).iter().flatten().all(|v| *v == 0.0));
    }
}
