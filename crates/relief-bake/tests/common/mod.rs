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
            m.positions.push([origin[0] + s * size, origin[1] + t * size, 0.0]);
            m.normals.push([0.0, 0.0, 1.0]);
            m.uvs.push([uv0[0] + s * (uv1[0] - uv0[0]), uv0[1] + t * (uv1[1] - uv0[1])]);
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
