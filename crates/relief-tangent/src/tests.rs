//! Unit tests: agreement with bevy_mikktspace 1.0 per face corner, fallbacks, splitting, errors.

use super::*;
use crate::shapes::*;

/// The face-corner view bevy_mikktspace wants.
struct Oracle<'a> {
    mesh: &'a Mesh,
    starts: Vec<(usize, usize)>,
    out: Vec<Option<[f32; 4]>>,
}

impl<'a> Oracle<'a> {
    fn new(mesh: &'a Mesh) -> Self {
        let mut starts = Vec::new();
        mesh.for_each_face(|_, s, n| starts.push((s, n)));
        Self {
            mesh,
            starts,
            out: vec![None; mesh.indices.len()],
        }
    }
    fn v(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[self.starts[face].0 + vert] as usize
    }
}

impl<O: bevy_mikktspace::Ops> bevy_mikktspace::Geometry<O> for Oracle<'_> {
    fn num_faces(&self) -> usize {
        self.starts.len()
    }
    fn num_vertices_of_face(&self, face: usize) -> usize {
        self.starts[face].1
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.v(face, vert)]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.v(face, vert)]
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.uvs[self.v(face, vert)]
    }
    fn set_tangent(&mut self, ts: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        let k = self.starts[face].0 + vert;
        self.out[k] = ts.map(|t| t.tangent_encoded());
    }
}

/// bevy_mikktspace's answer per corner (None where it gives no usable frame).
pub(crate) fn oracle(mesh: &Mesh) -> Vec<Option<[f32; 4]>> {
    oracle_with::<bevy_mikktspace::StdOps>(mesh)
}

/// bevy_mikktspace with this crate's corner-angle `acos` (its one arithmetic difference).
struct OurAcos;

impl bevy_mikktspace::Ops for OurAcos {
    fn sqrt(x: f32) -> f32 {
        x.sqrt()
    }
    fn acos(x: f32) -> f32 {
        crate::mikktspace::acos(x)
    }
}

/// bevy_mikktspace's answer as it is byte for byte the C original's, with a guard face added
/// last and its corners dropped again.
///
/// The C original's edge sort leaves the edges whose lower welded vertex comes last out of
/// order, so some of them miss their partner (mmikk/MikkTSpace issue 5; this crate pairs them).
/// The guard, a lone triangle (or quad) of its own vertices far away, holds the last vertices,
/// so the only edge out of order is one of its own, which has no partner anyway: the rest of the
/// mesh is compared with the C original exactly.
fn oracle_with<O: bevy_mikktspace::Ops>(mesh: &Mesh) -> Vec<Option<[f32; 4]>> {
    let mut guarded = mesh.clone();
    let first = guarded.positions.len() as u32;
    let corners: &[([f32; 3], [f32; 2])] = &[
        ([1e6, 1e6, 1e6], [0.0, 0.0]),
        ([1e6 + 1.0, 1e6, 1e6], [1.0, 0.0]),
        ([1e6 + 1.0, 1e6 + 1.0, 1e6], [1.0, 1.0]),
        ([1e6, 1e6 + 1.0, 1e6], [0.0, 1.0]),
    ];
    let size = if guarded.faces == Faces::Quads { 4 } else { 3 };
    for (k, &(p, uv)) in corners[..size].iter().enumerate() {
        guarded.positions.push(p);
        guarded.normals.push([0.0, 0.0, 1.0]);
        guarded.uvs.push(uv);
        guarded.indices.push(first + k as u32);
    }
    if let Faces::Mixed(sizes) = &mut guarded.faces {
        sizes.push(3);
    }
    let mut o = Oracle::new(&guarded);
    bevy_mikktspace::generate_tangents::<_, O>(&mut o).unwrap();
    o.out
        .into_iter()
        .take(mesh.indices.len())
        .map(|t| t.filter(|t| usable(*t)))
        .collect()
}

fn angle_deg(a: [f32; 4], b: [f32; 4]) -> f64 {
    let a = glam::DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64).normalize();
    let b = glam::DVec3::new(b[0] as f64, b[1] as f64, b[2] as f64).normalize();
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// Checks agreement with bevy_mikktspace: within 0.01 degree of its stock arithmetic, and bit
/// for bit with this crate's `acos` put in (see [`assert_exact`]). Returns (worst angle in
/// degrees against the stock arithmetic, corners where it gave nothing).
fn assert_matches(name: &str, mesh: &Mesh) -> (f64, usize) {
    assert_exact(name, mesh);
    compare(name, mesh, &oracle(mesh), false)
}

/// Checks that ours is bevy_mikktspace's answer bit for bit once both take the corner angles
/// from the same `acos`. Rounding cannot hide a difference in grouping, pairing or handedness
/// here, even where a group's tangents nearly cancel and 1e-7 in a weight turns the sum.
fn assert_exact(name: &str, mesh: &Mesh) {
    compare(name, mesh, &oracle_with::<OurAcos>(mesh), true);
}

/// Compares per corner with the reference's answer laid on the corner's plane, as ours is
/// (`onto_plane`; it changes nothing where the reference is a frame). Where the reference left
/// the plane, a lone quad corner may be laid twice here (on its source's plane, then its own),
/// so there the bound is 0.01 degree even when `exact`.
fn compare(name: &str, mesh: &Mesh, theirs: &[Option<[f32; 4]>], exact: bool) -> (f64, usize) {
    let ours = generate(mesh, Method::MikkTSpace).unwrap();
    let mut worst = 0.0f64;
    let mut none = 0;
    for (k, (a, b)) in ours.corners.iter().zip(theirs).enumerate() {
        let n = glam::Vec3::from(mesh.normals[mesh.indices[k] as usize]);
        let laid = b.and_then(|b| {
            let t = crate::onto_plane(glam::Vec3::new(b[0], b[1], b[2]), n);
            (t != glam::Vec3::ZERO).then_some((b, [t.x, t.y, t.z, b[3]]))
        });
        match laid {
            Some((b, l)) => {
                let d = angle_deg(*a, l);
                assert!(
                    if exact && l == b { *a == l } else { d < 0.01 },
                    "{name}: corner {k}: ours {a:?} vs bevy {b:?} laid {l:?} ({d} deg)"
                );
                assert_eq!(a[3], b[3], "{name}: corner {k}: handedness differs");
                worst = worst.max(d);
            }
            None => {
                none += 1;
                assert_eq!(
                    *a,
                    fallback_tangent(mesh.normals[mesh.indices[k] as usize]),
                    "{name}: corner {k}"
                );
            }
        }
    }
    assert_eq!(ours.fallback_corners, none, "{name}: fallback count");
    (worst, none)
}

/// A seeded random grid mesh: jittered heights, jittered UVs with a mirrored region, duplicate
/// vertices, zero-UV-area and collapsed (degenerate) triangles, random triangle/quad mix.
pub(crate) fn random_mesh(seed: u64, cols: u32, rows: u32) -> Mesh {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut m = Mesh::default();
    let mirror_at = 0.3 + 0.4 * rnd();
    for j in 0..=rows {
        for i in 0..=cols {
            let (x, y) = (i as f32 / cols as f32, j as f32 / rows as f32);
            let z = 0.2 * (x * 7.0).sin() * (y * 5.0).cos() + 0.02 * rnd();
            let n = glam::Vec3::new(rnd() - 0.5, rnd() - 0.5, 2.0).normalize();
            let mut u = x + 0.3 * (rnd() - 0.5) / cols as f32;
            if x > mirror_at {
                u = 2.0 * mirror_at - u;
            }
            let v = y + 0.3 * (rnd() - 0.5) / rows as f32;
            m.positions.push([x, y, z]);
            m.normals.push(n.to_array());
            m.uvs.push([u, v]);
        }
    }
    let w = cols + 1;
    let n = m.positions.len();
    for _ in 0..n / 20 {
        // Zero UV area: a vertex takes its right neighbour's UV.
        let a = (rnd() * (n - 1) as f32) as usize;
        m.uvs[a] = m.uvs[a + 1];
    }
    for _ in 0..n / 40 {
        // Degenerate: a vertex moves onto its right neighbour.
        let a = (rnd() * (n - 1) as f32) as usize;
        m.positions[a] = m.positions[a + 1];
    }
    let mut sizes = Vec::new();
    for j in 0..rows {
        for i in 0..cols {
            let a = j * w + i;
            let mut q = [a, a + 1, a + w + 1, a + w];
            // Duplicate vertices: sometimes a corner points to an identical copy.
            for c in q.iter_mut() {
                if rnd() < 0.1 {
                    let v = *c as usize;
                    m.positions.push(m.positions[v]);
                    m.normals.push(m.normals[v]);
                    m.uvs.push(m.uvs[v]);
                    *c = m.positions.len() as u32 - 1;
                }
            }
            if rnd() < 0.5 {
                m.indices.extend_from_slice(&q);
                sizes.push(4);
            } else if rnd() < 0.5 {
                m.indices
                    .extend_from_slice(&[q[0], q[1], q[2], q[0], q[2], q[3]]);
                sizes.extend([3, 3]);
            } else {
                m.indices
                    .extend_from_slice(&[q[0], q[1], q[3], q[1], q[2], q[3]]);
                sizes.extend([3, 3]);
            }
        }
    }
    m.faces = Faces::Mixed(sizes);
    m
}

#[test]
fn matches_bevy_on_shapes() {
    for (name, mesh) in [
        ("sphere", uv_sphere(24, 12)),
        ("plane", plane(3, 2)),
        ("cube", cube()),
        ("torus", torus(16, 8, false)),
        ("torus mirrored", torus(16, 8, true)),
        ("torus mirrored odd", torus(15, 7, true)),
        ("cylinder", cylinder(12, 3)),
    ] {
        let (worst, none) = assert_matches(name, &mesh);
        assert_eq!(none, 0, "{name}");
        assert!(worst < 0.01);
    }
}

/// Two triangles of different UV directions touching at one vertex: two umbrellas there.
pub(crate) fn bowtie() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [-1.0, -1.0, 0.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 5],
        uvs: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 1.0]],
        indices: vec![0, 1, 2, 0, 3, 4],
        faces: Faces::Triangles,
    }
}

/// Three triangles on one edge (a non-manifold fin).
pub(crate) fn fin() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, -1.0, 0.0],
            [0.5, 0.0, 1.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 5],
        uvs: vec![[0.0, 0.0], [1.0, 0.0], [0.5, 1.0], [0.5, -1.0], [0.2, 0.7]],
        indices: vec![0, 1, 2, 1, 0, 3, 1, 0, 4],
        faces: Faces::Triangles,
    }
}

#[test]
fn matches_bevy_where_fans_are_not_one_umbrella() {
    let (worst, none) = assert_matches("bowtie", &bowtie());
    assert_eq!(none, 0);
    assert!(worst < 0.01);
    // The bowtie's two umbrellas keep their own frames at the shared vertex.
    let t = generate(&bowtie(), Method::MikkTSpace).unwrap();
    assert!(angle_deg(t.corners[0], t.corners[3]) > 10.0);
    assert_matches("fin", &fin());
}

#[test]
fn matches_bevy_on_triangulated_shapes() {
    for mesh in [cube(), torus(12, 6, true), cylinder(8, 2)] {
        let tri = Mesh {
            indices: mesh.triangulated(),
            faces: Faces::Triangles,
            ..mesh.clone()
        };
        assert_matches("triangulated", &tri);
    }
}

#[test]
fn matches_bevy_on_random_meshes() {
    let mut fallbacks = 0;
    for seed in 0..40 {
        let mesh = random_mesh(seed, 9, 7);
        mesh.validate().unwrap();
        fallbacks += assert_matches(&format!("random {seed}"), &mesh).1;
    }
    // The random set is meant to exercise the no-frame path too.
    assert!(fallbacks > 0);
}

#[test]
fn matches_bevy_on_non_indexed_mesh() {
    // Every corner its own vertex: only welding can join them.
    let m = torus(10, 6, true);
    let tris = m.triangulated();
    let soup = Mesh {
        positions: tris.iter().map(|&i| m.positions[i as usize]).collect(),
        normals: tris.iter().map(|&i| m.normals[i as usize]).collect(),
        uvs: tris.iter().map(|&i| m.uvs[i as usize]).collect(),
        indices: (0..tris.len() as u32).collect(),
        faces: Faces::Triangles,
    };
    assert_matches("soup", &soup);
    let indexed = generate(
        &Mesh {
            indices: tris,
            faces: Faces::Triangles,
            ..m
        },
        Method::MikkTSpace,
    )
    .unwrap();
    let soup_t = generate(&soup, Method::MikkTSpace).unwrap();
    assert_eq!(indexed.corners, soup_t.corners);
}

#[test]
fn large_mesh_parallel_path_matches_bevy() {
    // Above the parallel threshold.
    let mesh = torus(160, 80, true);
    assert!(mesh.indices.len() / 4 * 2 >= 20_000);
    assert_matches("big torus", &mesh);
}

#[test]
fn handedness_and_plane() {
    let t = generate(&plane(1, 1), Method::MikkTSpace).unwrap();
    for c in &t.corners {
        assert_eq!(*c, [1.0, 0.0, 0.0, 1.0]);
    }
    let mirrored = torus(8, 4, true);
    let t = generate(&mirrored, Method::MikkTSpace).unwrap();
    assert!(t.corners.iter().any(|c| c[3] == -1.0));
    assert!(t.corners.iter().any(|c| c[3] == 1.0));
}

#[test]
fn mirrored_torus_splits_at_mirror_lines_only() {
    let (sectors, rings) = (8, 4);
    let plain = tangent_mesh(&torus(sectors, rings, false), Method::MikkTSpace).unwrap();
    assert_eq!(plain.mesh.positions.len(), plain.tangents.len());
    // Unmirrored: the hard seam vertices are already separate; nothing splits.
    assert_eq!(
        plain.mesh.positions.len(),
        ((sectors + 1) * (rings + 1)) as usize
    );
    let m = tangent_mesh(&torus(sectors, rings, true), Method::MikkTSpace).unwrap();
    // The vertex column on the mirror line u = 0.5 gets a second frame per ring vertex.
    assert_eq!(
        m.mesh.positions.len(),
        ((sectors + 1) * (rings + 1) + (rings + 1)) as usize
    );
    // Every corner of the split mesh reads its own corner's tangent.
    let t = generate(&torus(sectors, rings, true), Method::MikkTSpace).unwrap();
    for (k, &v) in m.mesh.indices.iter().enumerate() {
        assert_eq!(m.tangents[v as usize], t.corners[k]);
        assert_eq!(
            m.mesh.positions[v as usize],
            m.mesh.positions[m.source[v as usize] as usize]
        );
    }
}

#[test]
fn fast_is_close_on_smooth_shapes_and_never_splits() {
    let mesh = uv_sphere(32, 16);
    let f = tangent_mesh(&mesh, Method::Fast).unwrap();
    assert_eq!(f.mesh.positions.len(), mesh.positions.len());
    let fast = generate(&mesh, Method::Fast).unwrap();
    let mikk = generate(&mesh, Method::MikkTSpace).unwrap();
    let worst = fast
        .corners
        .iter()
        .zip(&mikk.corners)
        .map(|(a, b)| angle_deg(*a, *b))
        .fold(0.0, f64::max);
    // A smooth sphere: the two agree within a few degrees (measured: see the bench report).
    assert!(worst < 5.0, "{worst}");
    for (a, b) in fast.corners.iter().zip(&mikk.corners) {
        assert_eq!(a[3], b[3]);
    }
}

fn tri_mesh(p: [[f32; 3]; 3], uv: [[f32; 2]; 3], n: [f32; 3]) -> Mesh {
    Mesh {
        positions: p.to_vec(),
        normals: vec![n; 3],
        uvs: uv.to_vec(),
        indices: vec![0, 1, 2],
        faces: Faces::Triangles,
    }
}

#[test]
fn isolated_bad_triangles_fall_back() {
    let cases = [
        // zero UV area
        tri_mesh(
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[0.5, 0.5]; 3],
            [0.0, 0.0, 1.0],
        ),
        // collinear positions
        tri_mesh(
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            [0.0, 0.0, 1.0],
        ),
        // zero area: two positions equal
        tri_mesh(
            [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            [1.0, 0.0, 0.0],
        ),
        // all positions equal, zero normal
        tri_mesh(
            [[1.0, 2.0, 3.0]; 3],
            [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            [0.0, 0.0, 0.0],
        ),
    ];
    for (i, m) in cases.iter().enumerate() {
        let t = generate(m, Method::MikkTSpace).unwrap();
        assert!(t.fallback_corners > 0, "case {i}");
        for (k, c) in t.corners.iter().enumerate() {
            check_frame(*c, m.normals[m.indices[k] as usize]);
        }
        assert_matches(&format!("bad {i}"), m);
        let f = generate(m, Method::Fast).unwrap();
        f.corners.iter().for_each(|c| check_frame(*c, m.normals[0]));
    }
}

pub(crate) fn check_frame(t: [f32; 4], n: [f32; 3]) {
    let v = glam::Vec3::new(t[0], t[1], t[2]);
    assert!(v.is_finite() && (v.length() - 1.0).abs() < 1e-4, "{t:?}");
    assert!(v.dot(glam::Vec3::from(n)).abs() < 1e-4, "{t:?} vs {n:?}");
    assert!(t[3] == 1.0 || t[3] == -1.0);
}

#[test]
fn fallback_frames_are_perpendicular() {
    for n in [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, -1.0],
        [0.6, 0.8, 0.0],
        [0.0, 0.0, 0.0],
        [1e-30, 0.0, 0.0],
    ] {
        let t = fallback_tangent(n);
        let nn = glam::Vec3::from(n).normalize_or_zero();
        check_frame(t, nn.to_array());
    }
}

#[test]
fn degenerate_triangle_inherits_from_neighbour() {
    // A plane with an extra zero-area triangle on one of its vertices.
    let mut m = plane(1, 1);
    m.faces = Faces::Mixed(vec![4, 3]);
    m.indices.extend_from_slice(&[0, 1, 1]);
    let t = generate(&m, Method::MikkTSpace).unwrap();
    assert_eq!(t.fallback_corners, 0);
    assert_eq!(t.corners[4], [1.0, 0.0, 0.0, 1.0]);
    assert_matches("degenerate neighbour", &m);
}

#[test]
fn errors_on_bad_input() {
    let good = plane(1, 1);
    let mut m = good.clone();
    m.positions[2][1] = f32::NAN;
    assert_eq!(
        generate(&m, Method::MikkTSpace),
        Err(TangentError::NonFinite {
            attribute: "position",
            vertex: 2
        })
    );
    let mut m = good.clone();
    m.positions[0][0] = f32::INFINITY;
    assert!(matches!(
        generate(&m, Method::Fast),
        Err(TangentError::NonFinite { .. })
    ));
    let mut m = good.clone();
    m.uvs[1][0] = f32::NEG_INFINITY;
    assert!(matches!(
        generate(&m, Method::MikkTSpace),
        Err(TangentError::NonFinite {
            attribute: "uv",
            ..
        })
    ));
    let mut m = good.clone();
    m.indices[3] = 99;
    assert!(matches!(
        generate(&m, Method::MikkTSpace),
        Err(TangentError::IndexOutOfRange { corner: 3, .. })
    ));
    let mut m = good.clone();
    m.indices.pop();
    assert!(matches!(
        generate(&m, Method::MikkTSpace),
        Err(TangentError::IndexCount { .. })
    ));
    let mut m = good.clone();
    m.faces = Faces::Mixed(vec![2, 2]);
    assert!(matches!(
        generate(&m, Method::MikkTSpace),
        Err(TangentError::FaceSize { face: 0, size: 2 })
    ));
    let mut m = good.clone();
    m.uvs.pop();
    assert!(matches!(
        generate(&m, Method::MikkTSpace),
        Err(TangentError::LengthMismatch { .. })
    ));
}

#[test]
fn empty_and_tiny_meshes() {
    let empty = Mesh::default();
    assert_eq!(
        generate(&empty, Method::MikkTSpace).unwrap().corners.len(),
        0
    );
    assert_eq!(
        tangent_mesh(&empty, Method::Fast).unwrap().tangents.len(),
        0
    );
    // A vertex nobody uses still gets a valid tangent.
    let mut m = plane(1, 1);
    m.positions.push([9.0, 9.0, 9.0]);
    m.normals.push([0.0, 1.0, 0.0]);
    m.uvs.push([0.0, 0.0]);
    let s = tangent_mesh(&m, Method::MikkTSpace).unwrap();
    check_frame(s.tangents[4], [0.0, 1.0, 0.0]);
}

#[test]
fn huge_and_tiny_scales_stay_finite() {
    for scale in [1e-18f32, 1e-6, 1e6, 1e18] {
        let mut m = torus(8, 4, true);
        m.positions
            .iter_mut()
            .for_each(|p| p.iter_mut().for_each(|x| *x *= scale));
        for method in [Method::MikkTSpace, Method::Fast] {
            let t = generate(&m, method).unwrap();
            for (k, c) in t.corners.iter().enumerate() {
                check_frame(*c, m.normals[m.indices[k] as usize]);
            }
        }
    }
}

/// The reference itself leaves the normal's plane in two places, and MikkTSpace lays its answer
/// back on the plane there (the crate docs say why): where a vertex's projected tangents nearly
/// cancel, and at the lone corner of a quad whose other half is degenerate.
#[test]
fn lays_the_references_frame_on_the_plane_where_it_leaves_it() {
    // Found by `random_soups_never_fail`: vertex 1's two triangles nearly cancel.
    let pts = [
        [0.46565422, 0.4989653, 0.69602686, -0.9262839, -0.09261555],
        [0.046964172, -0.783695, 0.3393225, -0.3568255, 0.5875539],
        [0.01290963, -0.9261314, -0.38199282, -0.26598525, 0.93379545],
        [0.071988724, -0.5713936, -0.22238557, 0.0, 0.56995755],
    ];
    let soup = soup(&pts, &[2, 1, 3, 1, 0, 3, 0, 1, 2]);
    // A random grid where a vertex moved onto its neighbour keeps its own normal.
    let grid = random_mesh(0, 9, 7);
    for (name, mesh, off) in [("soup", &soup, 1e-4), ("grid", &grid, 1e-2)] {
        let off_plane = |t: &[f32; 4], v: u32| {
            glam::Vec3::new(t[0], t[1], t[2]).dot(glam::Vec3::from(mesh.normals[v as usize])).abs()
        };
        let theirs = oracle(mesh);
        let worst = theirs
            .iter()
            .zip(&mesh.indices)
            .filter_map(|(t, &v)| Some(off_plane(&(*t)?, v)))
            .fold(0.0f32, f32::max);
        assert!(worst > off, "{name}: the reference stays on the plane ({worst})");
        // Ours is the reference's answer, laid on the plane.
        assert_matches(name, mesh);
        for method in [Method::MikkTSpace, Method::Fast] {
            let t = generate(mesh, method).unwrap();
            for (t, &v) in t.corners.iter().zip(&mesh.indices) {
                check_frame(*t, mesh.normals[v as usize]);
                assert!(off_plane(t, v) < 1e-5, "{name} {method:?}: {t:?} off by {}", off_plane(t, v));
            }
        }
    }
}

#[test]
fn non_manifold_edges_pair_in_triangle_order() {
    // Found by `random_soups_never_fail`: edge {2, 4} is run 4 -> 2 by triangles 3 and 6 and
    // 2 -> 4 by triangle 7. Triangle 3 pairs with 7 and 6 stays unpaired there, so the
    // zero-UV-area triangle 6 joins its groups only through its other edges.
    let pts = [
        [0.0, 0.0, 0.0, 0.34484193, 0.0],
        [0.0, 0.0, 0.0, 0.49472243, 0.0],
        [0.0, 0.0, -0.60927284, 0.0, 0.0],
        [0.0, 0.0, -0.73189265, 0.0, 0.29266268],
        [0.0, 0.44087872, 0.0, -0.8294555, 0.0],
    ];
    let idx = [
        0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 4, 2, 4, 4, 0, 3, 4, 2, 1, 4, 4, 3, 2, 1, 0, 4, 3, 2, 4,
    ];
    let mesh = soup(&pts, &idx);
    let (_, none) = assert_matches("non-manifold", &mesh);
    assert!(none < mesh.indices.len() / 2, "{none}");
    // The fin: three triangles on one edge.
    assert_matches("fin", &fin());
}

#[test]
fn fast_stays_on_the_plane_when_the_sum_lies_near_the_normal() {
    // The UV tangent is +X and the normal leans `lean` rad off +X, so one Gram-Schmidt pass
    // keeps only that fraction of the sum, and the sum's rounding with it.
    for lean in [1e-3f32, 1e-4, 3e-5, 1e-7] {
        let n = glam::Vec3::new(1.0, lean, 0.0).normalize().to_array();
        let mesh = tri_mesh(
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
            n,
        );
        let t = generate(&mesh, Method::Fast).unwrap();
        // Under a millionth of the sum left is no direction: the fallback.
        assert_eq!(t.fallback_corners, if lean < 1e-6 { 3 } else { 0 }, "lean {lean}");
        for c in &t.corners {
            check_frame(*c, n);
            let d = glam::Vec3::new(c[0], c[1], c[2]).dot(glam::Vec3::from(n));
            assert!(d.abs() < 1e-6, "lean {lean}: {c:?} leaves the plane by {d}");
        }
    }
}

/// A triangle soup: `pts` are position xyz and uv; normals lean off +Z through the position.
fn soup(pts: &[[f32; 5]], idx: &[u32]) -> Mesh {
    Mesh {
        positions: pts.iter().map(|p| [p[0], p[1], p[2]]).collect(),
        normals: pts
            .iter()
            .map(|p| glam::Vec3::new(p[0], p[1], p[2] + 3.0).normalize().to_array())
            .collect(),
        uvs: pts.iter().map(|p| [p[3], p[4]]).collect(),
        indices: idx.to_vec(),
        faces: Faces::Triangles,
    }
}

mod prop {
    use super::*;
    use proptest::prelude::*;

    /// 48 cases, or `PROPTEST_CASES` for a long soak.
    fn cases() -> u32 {
        std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(48)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(cases()))]
        #[test]
        fn random_meshes_match_the_reference_and_are_perpendicular(
            seed in any::<u64>(),
            cols in 1u32..6,
            rows in 1u32..6,
        ) {
            let m = random_mesh(seed, cols, rows);
            assert_exact("random", &m);
            for method in [Method::MikkTSpace, Method::Fast] {
                let s = tangent_mesh(&m, method).unwrap();
                for (t, n) in s.tangents.iter().zip(&s.mesh.normals) {
                    check_frame(*t, *n);
                }
            }
        }

        #[test]
        fn random_soups_never_fail(
            pts in proptest::collection::vec(proptest::array::uniform5(-1.0f32..1.0), 3..12),
            idx in proptest::collection::vec(0u32..100, 3..60),
        ) {
            let n = pts.len() as u32;
            let idx: Vec<u32> = idx.iter().take(idx.len() / 3 * 3).map(|&i| i % n).collect();
            let m = soup(&pts, &idx);
            assert_exact("soup", &m);
            for method in [Method::MikkTSpace, Method::Fast] {
                let s = tangent_mesh(&m, method).unwrap();
                for (t, n) in s.tangents.iter().zip(&s.mesh.normals) {
                    check_frame(*t, *n);
                }
            }
        }
    }
}
