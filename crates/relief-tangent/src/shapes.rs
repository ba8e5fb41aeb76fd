//! Test and demo shapes with exact normals and UVs in relief's convention (v up).
//!
//! Every shape is deterministic (same arguments, same bits), wound counter-clockwise seen from
//! outside (the side the normals point to), and laid out so that on every face the UV frame is
//! right-handed: `cross(normal, d position / du)` points along `d position / dv`, so MikkTSpace
//! gives `w = +1` everywhere except on the deliberately mirrored half of
//! [`torus`] with `mirrored = true`.
//!
//! Shapes wrap around the +Y axis; u grows the way a right-handed turn about +Y goes, from +X
//! towards -Z, and v grows towards +Y (or across the tube of the torus). Seams repeat their
//! column of vertices with u = 0 and u = 1, so the seam is a hard UV seam (same position and
//! normal, different UV).

use std::f32::consts::{PI, TAU};

use crate::{Faces, Mesh};

fn push(m: &mut Mesh, p: [f32; 3], n: [f32; 3], uv: [f32; 2]) {
    m.positions.push(p);
    m.normals.push(n);
    m.uvs.push(uv);
}

/// Quads of a `(cols + 1) x (rows + 1)` vertex grid starting at vertex `base`, row-major with u
/// across a row: corners (u, v), (u+1, v), (u+1, v+1), (u, v+1).
fn grid_quads(indices: &mut Vec<u32>, base: u32, cols: u32, rows: u32) {
    for j in 0..rows {
        for i in 0..cols {
            let a = base + j * (cols + 1) + i;
            let b = a + cols + 1;
            indices.extend_from_slice(&[a, a + 1, b + 1, b]);
        }
    }
}

/// The lecture's UV sphere: radius 1 about the origin, poles on ±Y, `sectors` columns around
/// (at least 3) and `stacks` rows from the south pole (v = 0) to the north pole (v = 1, at
/// least 2). Triangles only: each pole is a fan of triangles whose pole vertex sits at the
/// middle u of its column (so no triangle is degenerate); the rows between are quads split along
/// the diagonal MikkTSpace would choose. u = 0 at +X, growing towards -Z.
pub fn uv_sphere(sectors: u32, stacks: u32) -> Mesh {
    let (sectors, stacks) = (sectors.max(3), stacks.max(2));
    let mut m = Mesh::default();
    let point = |u: f32, v: f32| {
        let (theta, phi) = (u * TAU, v * PI);
        let r = phi.sin();
        [r * theta.cos(), -phi.cos(), -r * theta.sin()]
    };
    // Pole rows: one vertex per column at mid-u; inner rows: sectors + 1 vertices (seam repeated).
    for i in 0..sectors {
        let u = (i as f32 + 0.5) / sectors as f32;
        push(&mut m, [0.0, -1.0, 0.0], [0.0, -1.0, 0.0], [u, 0.0]);
    }
    let ring0 = m.positions.len() as u32;
    for j in 1..stacks {
        let v = j as f32 / stacks as f32;
        for i in 0..=sectors {
            let u = i as f32 / sectors as f32;
            let p = point(u, v);
            push(&mut m, p, p, [u, v]);
        }
    }
    let north = m.positions.len() as u32;
    for i in 0..sectors {
        let u = (i as f32 + 0.5) / sectors as f32;
        push(&mut m, [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [u, 1.0]);
    }
    let row = |j: u32| ring0 + (j - 1) * (sectors + 1);
    for i in 0..sectors {
        m.indices
            .extend_from_slice(&[i, row(1) + i + 1, row(1) + i]);
    }
    for j in 1..stacks - 1 {
        for i in 0..sectors {
            let a = row(j) + i;
            let b = row(j + 1) + i;
            m.indices.extend_from_slice(&[a, a + 1, b + 1, a, b + 1, b]);
        }
    }
    for i in 0..sectors {
        let r = row(stacks - 1);
        m.indices.extend_from_slice(&[r + i, r + i + 1, north + i]);
    }
    m.faces = Faces::Triangles;
    m
}

/// A unit square in the XY plane about the origin, facing +Z, cut into `cols x rows` quads
/// ([`Faces::Quads`]); u runs along +X and v along +Y, both 0 to 1. MikkTSpace gives
/// (1, 0, 0, +1) everywhere.
pub fn plane(cols: u32, rows: u32) -> Mesh {
    let (cols, rows) = (cols.max(1), rows.max(1));
    let mut m = Mesh::default();
    for j in 0..=rows {
        for i in 0..=cols {
            let (u, v) = (i as f32 / cols as f32, j as f32 / rows as f32);
            push(&mut m, [u - 0.5, v - 0.5, 0.0], [0.0, 0.0, 1.0], [u, v]);
        }
    }
    grid_quads(&mut m.indices, 0, cols, rows);
    m.faces = Faces::Quads;
    m
}

/// A unit cube about the origin: six quads ([`Faces::Quads`]) of four vertices each (24 in all),
/// each face's UVs covering 0..1 with v up the face as seen from outside (on ±Y faces, v points
/// towards -Z on top and +Z on the bottom).
pub fn cube() -> Mesh {
    // (normal, u direction, v direction) with u x v = normal.
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ];
    let mut m = Mesh::default();
    for (f, (n, t, b)) in faces.iter().enumerate() {
        for (u, v) in [(0.0f32, 0.0f32), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            let p = [0, 1, 2].map(|k| 0.5 * n[k] + (u - 0.5) * t[k] + (v - 0.5) * b[k]);
            push(&mut m, p, *n, [u, v]);
        }
        let a = 4 * f as u32;
        m.indices.extend_from_slice(&[a, a + 1, a + 2, a + 3]);
    }
    m.faces = Faces::Quads;
    m
}

/// A torus about the +Y axis, major radius 1, tube radius 0.35, `sectors` quads around (at
/// least 3) and `rings` around the tube (at least 3), [`Faces::Quads`]. u goes around the axis
/// and v around the tube (v = 0 on the outer equator, growing upwards).
///
/// With `mirrored`, the second half (u past 0.5) maps its u back as `1 - u`, the way artists
/// mirror a texture across a symmetric model: the UVs flip handedness there (MikkTSpace gives
/// `w = -1` on that half) and the two mirror lines (u = 0.5 and u = 0/1) are where vertices must
/// split.
pub fn torus(sectors: u32, rings: u32, mirrored: bool) -> Mesh {
    let (sectors, rings) = (sectors.max(3), rings.max(3));
    let (big, small) = (1.0f32, 0.35f32);
    let mut m = Mesh::default();
    for j in 0..=rings {
        let v = j as f32 / rings as f32;
        let phi = v * TAU;
        for i in 0..=sectors {
            let u = i as f32 / sectors as f32;
            let theta = u * TAU;
            let n = [phi.cos() * theta.cos(), phi.sin(), -phi.cos() * theta.sin()];
            let c = [big * theta.cos(), 0.0, -big * theta.sin()];
            let p = [0, 1, 2].map(|k| c[k] + small * n[k]);
            let tu = if mirrored && 2 * i > sectors {
                1.0 - u
            } else {
                u
            };
            push(&mut m, p, n, [tu, v]);
        }
    }
    grid_quads(&mut m.indices, 0, sectors, rings);
    m.faces = Faces::Quads;
    m
}

/// An open cylinder (no caps) about the +Y axis, radius 0.5, from y = -0.5 to 0.5, `sectors`
/// quads around (at least 3) and `stacks` up (at least 1), [`Faces::Quads`]. u goes around, v
/// up; the column at u = 0 is repeated at u = 1, a hard UV seam.
pub fn cylinder(sectors: u32, stacks: u32) -> Mesh {
    let (sectors, stacks) = (sectors.max(3), stacks.max(1));
    let mut m = Mesh::default();
    for j in 0..=stacks {
        let v = j as f32 / stacks as f32;
        for i in 0..=sectors {
            let u = i as f32 / sectors as f32;
            let theta = u * TAU;
            let n = [theta.cos(), 0.0, -theta.sin()];
            push(&mut m, [0.5 * n[0], v - 0.5, 0.5 * n[2]], n, [u, v]);
        }
    }
    grid_quads(&mut m.indices, 0, sectors, stacks);
    m.faces = Faces::Quads;
    m
}
