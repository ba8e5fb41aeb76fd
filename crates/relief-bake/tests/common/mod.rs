//! Meshes shared by relief-bake's tests and benchmark.
#![allow(dead_code)]

use relief_tangent::{Faces, Mesh, Method, SplitMesh, tangent_mesh};

/// MikkTSpace tangents for `mesh`.
pub fn split(mesh: &Mesh) -> SplitMesh {
    tangent_mesh(mesh, Method::MikkTSpace).unwrap()
}

/// A flat square patch, positions `origin + (x, y, 0)` for `x, y` in `0..size`, its UVs the
/// rectangle `uv0..uv1`, `n x n` quads as triangles (normal +Z).
fn patch(m: &mut Mesh, origin: [f32; 2], size: f32, uv0: [f32; 2], uv1: [f32; 2], n: u32) {
    let base = m.positions.len() as u32;
    for j in 0..=n {
        for i in 0..=n {
            let (s, t) = (i as f32 / n as f32, j as f32 / n as f32);
            m.positions
                .push([origin[0] + s * size, origin[1] + t * size, 0.0]);
            m.normals.push([0.0, 0.0, 1.0]);
            m.uvs.push([
                uv0[0] + s * (uv1[0] - uv0[0]),
                uv0[1] + t * (uv1[1] - uv0[1]),
            ]);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = base + j * (n + 1) + i;
            let b = a + n + 1;
            m.indices.extend_from_slice(&[a, a + 1, b + 1, a, b + 1, b]);
        }
    }
}

/// A glTF-like flat mesh of three islands: A (positions x in 0..1) at UV 0.05..0.45 x
/// 0.05..0.45, B (x in 1..2, sharing A's right edge in space: a UV seam) at 0.55..0.95 x
/// 0.05..0.45, and C (x in 2..3) at 0.3..0.6 x 0.5..0.8, plus D (x in 3..4) whose UVs
/// 0.35..0.65 x 0.6..0.9 overlap C's. Positions span the plane z = 0, UV scale 2.5 units per UV
/// unit on A and B.
pub fn islands() -> Mesh {
    let mut m = Mesh::default();
    patch(&mut m, [0.0, 0.0], 1.0, [0.05, 0.05], [0.45, 0.45], 4);
    patch(&mut m, [1.0, 0.0], 1.0, [0.55, 0.05], [0.95, 0.45], 4);
    patch(&mut m, [2.0, 0.0], 1.0, [0.3, 0.5], [0.6, 0.8], 3);
    patch(&mut m, [3.0, 0.0], 1.0, [0.35, 0.6], [0.65, 0.9], 3);
    m.faces = Faces::Triangles;
    m
}

/// The base mesh of relief-truth's displaced sphere for a `w x h` field (its own construction,
/// not relief-truth's code): radius `radius`, the field `repeat_u` times around, z up; one vertex
/// per texel centre `((i + 0.5) / w, (j + 0.5) / h)` for `i` in `0..=repeat_u * w` (the seam
/// column repeated at the end) and `j` in `0..h`, cells split along `+u +v`, a fan of triangles
/// to a pole vertex per column at each pole. Normals are the sphere's, tangents point east
/// (`+u`), w = +1: the frame relief-truth measures in.
pub fn truth_sphere(w: u32, h: u32, radius: f32, repeat_u: u32) -> SplitMesh {
    use std::f32::consts::{PI, TAU};
    let cols = repeat_u * w + 1;
    let mut m = Mesh::default();
    let mut tangents = Vec::new();
    let mut vertex = |m: &mut Mesh, u: f32, v: f32| {
        let (lon, lat) = (TAU * u / repeat_u as f32, PI * (v - 0.5));
        let (so, co) = lon.sin_cos();
        let (sa, ca) = lat.sin_cos();
        let n = [ca * co, ca * so, sa];
        m.positions.push(n.map(|c| c * radius));
        m.normals.push(n);
        m.uvs.push([u, v]);
        tangents.push([-so, co, 0.0, 1.0]);
    };
    for j in 0..h {
        for i in 0..cols {
            vertex(
                &mut m,
                (i as f32 + 0.5) / w as f32,
                (j as f32 + 0.5) / h as f32,
            );
        }
    }
    let poles = m.positions.len() as u32;
    for (k, v) in [0.0f32, 1.0].into_iter().enumerate() {
        for i in 0..cols - 1 {
            vertex(&mut m, (i as f32 + 1.0) / w as f32, v);
            // Exactly on the axis (cos(+-pi/2) is not 0 in f32).
            let p = m.positions.len() - 1;
            m.positions[p] = [0.0, 0.0, if k == 0 { -radius } else { radius }];
            m.normals[p] = [0.0, 0.0, if k == 0 { -1.0 } else { 1.0 }];
        }
    }
    let at = |i: u32, j: u32| j * cols + i;
    for j in 0..h - 1 {
        for i in 0..cols - 1 {
            let (v00, v10, v01, v11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            m.indices.extend_from_slice(&[v00, v10, v11, v00, v11, v01]);
        }
    }
    for i in 0..cols - 1 {
        m.indices
            .extend_from_slice(&[at(i, 0), poles + i, at(i + 1, 0)]);
        m.indices
            .extend_from_slice(&[at(i, h - 1), at(i + 1, h - 1), poles + cols - 1 + i]);
    }
    m.faces = Faces::Triangles;
    let n = m.positions.len() as u32;
    SplitMesh {
        mesh: m,
        tangents,
        source: (0..n).collect(),
        fallback_corners: 0,
    }
}

/// The base mesh of relief-truth's displaced torus for a `w x h` field (its own construction):
/// about the z axis, radii `major` and `minor`, the field `repeat_u` times around; one vertex per
/// texel centre for `i` in `0..=repeat_u * w` and `j` in `0..=h` (both seams repeated at the
/// end), cells split along `+u +v`. Normals are the tube's, tangents point along `+u`, w = +1.
pub fn truth_torus(w: u32, h: u32, major: f32, minor: f32, repeat_u: u32) -> SplitMesh {
    use std::f32::consts::TAU;
    let (cols, rows) = (repeat_u * w + 1, h + 1);
    let mut m = Mesh::default();
    let mut tangents = Vec::new();
    for j in 0..rows {
        for i in 0..cols {
            let (u, v) = ((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32);
            let (st, ct) = (TAU * u / repeat_u as f32).sin_cos();
            let (sp, cp) = (TAU * v).sin_cos();
            let n = [cp * ct, cp * st, sp];
            m.positions.push([major * ct + minor * n[0], major * st + minor * n[1], minor * n[2]]);
            m.normals.push(n);
            m.uvs.push([u, v]);
            tangents.push([-st, ct, 0.0, 1.0]);
        }
    }
    for j in 0..rows - 1 {
        for i in 0..cols - 1 {
            let (v00, v10) = (j * cols + i, j * cols + i + 1);
            let (v01, v11) = (v00 + cols, v10 + cols);
            m.indices.extend_from_slice(&[v00, v10, v11, v00, v11, v01]);
        }
    }
    m.faces = Faces::Triangles;
    let n = m.positions.len() as u32;
    SplitMesh { mesh: m, tangents, source: (0..n).collect(), fallback_corners: 0 }
}
