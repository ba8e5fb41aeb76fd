//! The texel atlas: coverage by the tie rule, interpolation, overlaps, zero-area triangles,
//! gutter and bad input.

mod common;

use glam::{Vec2, Vec3};
use relief_bake::atlas::{Atlas, AtlasError, AtlasOptions, TexelSample};
use relief_tangent::{Faces, Mesh, shapes};

fn finite(s: &TexelSample) -> bool {
    s.position.is_finite()
        && s.normal.is_finite()
        && s.tangent.is_finite()
        && s.barycentric.is_finite()
        && s.uv.is_finite()
}

fn all_finite(a: &Atlas) -> bool {
    a.samples().iter().flatten().all(finite)
}

#[test]
fn plane_covers_every_texel_once_and_maps_uv_to_position() {
    // 2x2 quads on a 3x3 atlas puts texel centres exactly on the shared edges (u = 0.5 is the
    // centre of column 1), and the quads' diagonals pass through centres on larger atlases.
    for (quads, size) in [(2, 3), (4, 32), (3, 17)] {
        let mesh = common::split(&shapes::plane(quads, quads));
        let atlas = Atlas::new(&mesh, &AtlasOptions::new(size, size)).unwrap();
        let r = atlas.report();
        assert_eq!(r.covered, (size * size) as usize, "{quads} quads, {size}^2");
        assert_eq!((r.gutter, r.overlapping_texels), (0, 0));
        assert!(r.zero_area_triangles.is_empty());
        atlas.check_overlaps().unwrap();
        for j in 0..size {
            for i in 0..size {
                let s = atlas.sample(i, j).unwrap();
                let uv = Vec2::new(
                    (i as f32 + 0.5) / size as f32,
                    (j as f32 + 0.5) / size as f32,
                );
                assert!((s.uv - uv).abs().max_element() < 1e-6);
                assert!(
                    (s.position - (uv - 0.5).extend(0.0)).abs().max_element() < 1e-6,
                    "{s:?}"
                );
                assert!((s.normal - Vec3::Z).abs().max_element() < 1e-6);
                assert!(
                    (s.tangent - glam::Vec4::new(1.0, 0.0, 0.0, 1.0))
                        .abs()
                        .max_element()
                        < 1e-6
                );
                assert!(!s.gutter && s.source == j * size + i);
                assert!(
                    (s.barycentric.element_sum() - 1.0).abs() < 1e-6
                        && s.barycentric.min_element() >= 0.0
                );
            }
        }
    }
}

#[test]
fn uv_sphere_has_no_overlap_and_its_gutter_fills_the_pole_gaps() {
    let mesh = common::split(&shapes::uv_sphere(16, 8));
    let atlas = Atlas::new(&mesh, &AtlasOptions::new(64, 32)).unwrap();
    let r = atlas.report();
    assert_eq!(r.overlapping_texels, 0);
    assert!(r.zero_area_triangles.is_empty());
    // The pole fans leave zig-zag gaps along v = 0 and v = 1; the gutter closes them.
    assert!(r.gutter > 0 && r.covered + r.gutter == 64 * 32, "{r:?}");
    assert!(all_finite(&atlas));
    for s in atlas.samples().iter().flatten() {
        let len = s.position.length();
        // Inside the unit sphere by at most the chord sag of a 16 x 8 sphere.
        assert!(len <= 1.0 + 1e-5 && len > 0.9, "{s:?}");
        assert!(s.normal.dot(s.position) > 0.0 && s.tangent.w == 1.0);
    }
}

#[test]
fn torus_covers_the_square_and_its_mirrored_half_overlaps() {
    let plain = Atlas::new(
        &common::split(&shapes::torus(12, 8, false)),
        &AtlasOptions::new(48, 32),
    )
    .unwrap();
    assert_eq!(plain.report().covered, 48 * 32);
    assert_eq!(plain.report().overlapping_texels, 0);
    assert!(all_finite(&plain));
    // The mirrored half maps u back onto the first half: every texel of u < 0.5 is used twice.
    let mirrored = Atlas::new(
        &common::split(&shapes::torus(12, 8, true)),
        &AtlasOptions::new(48, 32),
    )
    .unwrap();
    let r = mirrored.report();
    assert!(r.overlapping_texels >= 23 * 32, "{r:?}");
    assert!(matches!(
        mirrored.check_overlaps(),
        Err(AtlasError::Overlapping { .. })
    ));
}

#[test]
fn islands_with_a_seam_and_an_overlap_are_reported() {
    let mesh = common::split(&common::islands());
    let size = 40;
    let atlas = Atlas::new(&mesh, &AtlasOptions::new(size, size)).unwrap();
    let r = atlas.report().clone();
    // C (0.3..0.6 x 0.5..0.8) and D (0.35..0.65 x 0.6..0.9) share 0.35..0.6 x 0.6..0.8 of UV:
    // 10 x 8 texels of 1/40.
    assert_eq!(r.overlapping_texels, 10 * 8, "{r:?}");
    assert!(matches!(
        atlas.check_overlaps(),
        Err(AtlasError::Overlapping { texels: 80 })
    ));
    // Islands: A and B 16 x 16 texels each, C 12 x 12, D 12 x 12 less the overlap.
    assert_eq!(r.covered, 2 * 256 + 144 + 144 - 80);
    assert!(r.gutter > 0);
    // A's texels map UV to position by its own scale (2.5 per UV unit), B's are shifted by 1 in x.
    let a = atlas.sample(4, 4).unwrap();
    assert!(
        (a.position - Vec3::new((4.5 / 40.0 - 0.05) * 2.5, (4.5 / 40.0 - 0.05) * 2.5, 0.0))
            .length()
            < 1e-5
    );
    let b = atlas.sample(24, 4).unwrap();
    assert!((b.position.x - (1.0 + (24.5 / 40.0 - 0.55) * 2.5)).abs() < 1e-5);
    // The overlap keeps the first island's (C's, triangle order) sample.
    let c = atlas.sample(18, 28).unwrap();
    assert!(c.position.x >= 2.0 && c.position.x <= 3.0, "{c:?}");
    assert!(all_finite(&atlas));
}

#[test]
fn zero_area_uv_triangles_are_reported() {
    let mut mesh = shapes::plane(1, 1);
    mesh.indices = mesh.triangulated();
    mesh.faces = Faces::Triangles;
    // A third triangle whose UVs are collinear (a sliver folded onto one line of the layout).
    let base = mesh.positions.len() as u32;
    for (p, uv) in [
        ([0.0, 0.0, 1.0], [0.1, 0.1]),
        ([1.0, 0.0, 1.0], [0.5, 0.5]),
        ([0.0, 1.0, 1.0], [0.9, 0.9]),
    ] {
        mesh.positions.push(p);
        mesh.normals.push([0.0, 0.0, 1.0]);
        mesh.uvs.push(uv);
    }
    mesh.indices.extend_from_slice(&[base, base + 1, base + 2]);
    let atlas = Atlas::new(&common::split(&mesh), &AtlasOptions::new(8, 8)).unwrap();
    assert_eq!(atlas.report().zero_area_triangles, vec![2]);
    assert_eq!(atlas.report().covered, 64);
    assert_eq!(
        atlas.check_overlaps(),
        Err(AtlasError::ZeroArea { count: 1, first: 2 })
    );
}

#[test]
fn gutter_texels_are_marked_and_lie_on_their_source_triangle() {
    let mesh = common::split(&common::islands());
    let atlas = Atlas::new(
        &mesh,
        &AtlasOptions {
            width: 40,
            height: 40,
            gutter: 2,
        },
    )
    .unwrap();
    let none = Atlas::new(
        &mesh,
        &AtlasOptions {
            width: 40,
            height: 40,
            gutter: 0,
        },
    )
    .unwrap();
    assert_eq!(none.report().gutter, 0);
    assert_eq!(none.report().covered, atlas.report().covered);
    let mut gutter = 0;
    for j in 0..40 {
        for i in 0..40 {
            match (atlas.sample(i, j), none.sample(i, j)) {
                (Some(g), None) => {
                    gutter += 1;
                    assert!(g.gutter);
                    assert!(
                        g.barycentric.min_element() >= 0.0
                            && (g.barycentric.element_sum() - 1.0).abs() < 1e-5
                    );
                    let src = atlas.samples()[g.source as usize].unwrap();
                    assert!(!src.gutter && src.triangle == g.triangle);
                    let (si, sj) = (g.source % 40, g.source / 40);
                    assert!(si.abs_diff(i) <= 2 && sj.abs_diff(j) <= 2);
                    // Island A's gutter (its 32 triangles come first) lies on A's square (0..1).
                    if g.triangle < 32 {
                        assert!(
                            g.position.x >= -1e-6
                                && g.position.x <= 1.0 + 1e-6
                                && g.position.y <= 1.0 + 1e-6,
                            "{i} {j} {g:?}"
                        );
                    }
                }
                (Some(c), Some(n)) => assert_eq!(c, n),
                (None, Some(_)) => panic!("a covered texel lost"),
                (None, None) => {}
            }
        }
    }
    assert_eq!(gutter, atlas.report().gutter);
    assert!(gutter > 0);
    assert!(all_finite(&atlas));
}

#[test]
fn bad_input_is_an_error() {
    let good = common::split(&shapes::plane(1, 1));
    assert!(matches!(
        Atlas::new(&good, &AtlasOptions::new(0, 4)),
        Err(AtlasError::ZeroSize { .. })
    ));
    assert!(matches!(
        Atlas::new(&good, &AtlasOptions::new(1 << 15, 1 << 15)),
        Err(AtlasError::TooLarge { .. })
    ));
    let mut no_uv = good.clone();
    no_uv.mesh.uvs.clear();
    assert!(matches!(
        Atlas::new(&no_uv, &AtlasOptions::new(4, 4)),
        Err(AtlasError::NoUvs { .. })
    ));
    let mut no_normals = good.clone();
    no_normals.mesh.normals.clear();
    assert!(matches!(
        Atlas::new(&no_normals, &AtlasOptions::new(4, 4)),
        Err(AtlasError::NoNormals { .. })
    ));
    let mut nan = good.clone();
    nan.mesh.positions[0][1] = f32::NAN;
    assert!(matches!(
        Atlas::new(&nan, &AtlasOptions::new(4, 4)),
        Err(AtlasError::Mesh(_))
    ));
    let mut bad_tangent = good.clone();
    bad_tangent.tangents[1][0] = f32::INFINITY;
    assert!(matches!(
        Atlas::new(&bad_tangent, &AtlasOptions::new(4, 4)),
        Err(AtlasError::NonFiniteTangent(1))
    ));
    let mut short = good;
    short.tangents.pop();
    assert!(matches!(
        Atlas::new(&short, &AtlasOptions::new(4, 4)),
        Err(AtlasError::Tangents { .. })
    ));
    // An empty mesh is a valid, empty atlas.
    let empty = Atlas::new(
        &relief_tangent::SplitMesh::default(),
        &AtlasOptions::new(4, 4),
    )
    .unwrap();
    assert_eq!(empty.report().covered, 0);
    let _ = Mesh::default();
}
