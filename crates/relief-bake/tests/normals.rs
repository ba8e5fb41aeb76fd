//! The high -> low normal bake: a plane against itself is flat, known tilts come out in the
//! low frame (mirrored UVs included), the sampler inverts the renderer's CPU twin exactly, and
//! bad input is an error or a count.

mod common;

use glam::{Quat, Vec3};
use relief_bake::atlas::AtlasError;
use relief_bake::normals::{NormalBakeError, NormalBakeOptions, PixelFrame, bake};
use relief_normal::{EncodedNormals, NormalEncoding, YConvention};
use relief_tangent::{Mesh, shapes};

fn rgb8(map: &relief_normal::NormalMap) -> Vec<u8> {
    match map.encode(NormalEncoding::Rgb8, YConvention::Up) {
        EncodedNormals::U8 { data, .. } => data,
        other => panic!("RGB8 encodes to bytes, not {other:?}"),
    }
}

/// `mesh` rotated by `q` (positions and normals).
fn rotated(mesh: &Mesh, q: Quat) -> Mesh {
    let mut m = mesh.clone();
    for p in &mut m.positions {
        *p = (q * Vec3::from(*p)).to_array();
    }
    for n in &mut m.normals {
        *n = (q * Vec3::from(*n)).to_array();
    }
    m
}

#[test]
fn a_plane_baked_against_itself_is_exactly_flat() {
    for (quads, size) in [(1, 16), (4, 32), (3, 17)] {
        let plane = shapes::plane(quads, quads);
        let low = common::split(&plane);
        let b = bake(&low, &plane, &NormalBakeOptions::new(size, size)).unwrap();
        assert_eq!(b.report.misses, 0);
        assert_eq!(b.report.atlas.covered, (size * size) as usize);
        assert_eq!(b.report.texels, (size * size) as usize);
        let bytes = rgb8(&b.map);
        for (k, px) in bytes.chunks_exact(3).enumerate() {
            assert_eq!(px, [128, 128, 255], "{quads} quads, {size}^2, texel {k}");
        }
    }
}

#[test]
fn a_tilted_high_surface_comes_out_in_the_low_frame_and_mirrored_uvs_flip_x() {
    // The high plane: the low plane turned 20 degrees about +Y, so its normal leans toward +X
    // and every low texel's ray meets it (the turn keeps it within the distance).
    let angle = 20f32.to_radians();
    let q = Quat::from_rotation_y(angle);
    let high = rotated(&shapes::plane(8, 8), q);
    let want = q * Vec3::Z;
    let options = NormalBakeOptions { max_distance: Some(0.5), ..NormalBakeOptions::new(16, 16) };
    let low = common::split(&shapes::plane(2, 2));
    let b = bake(&low, &high, &options).unwrap();
    assert_eq!(b.report.misses, 0);
    for n in b.map.as_slice() {
        assert!((*n - want).abs().max_element() < 1e-5, "{n} vs {want}");
    }
    // Mirrored: u runs along -X, MikkTSpace gives the tangent -X with sign -1 (the bitangent
    // stays +Y), so the lean toward +X is a lean toward -u.
    let mut mirrored = shapes::plane(2, 2);
    for uv in &mut mirrored.uvs {
        uv[0] = 1.0 - uv[0];
    }
    // Mirroring the UVs turns the UV winding; the atlas turns clockwise triangles around.
    let low = common::split(&mirrored);
    assert!(low.tangents.iter().all(|t| t[3] < 0.0), "{:?}", low.tangents);
    let b = bake(&low, &high, &options).unwrap();
    assert_eq!(b.report.misses, 0);
    for n in b.map.as_slice() {
        assert!((*n - Vec3::new(-want.x, want.y, want.z)).abs().max_element() < 1e-5, "{n}");
    }
}

#[test]
fn the_sampler_inverts_the_renderers_frame_and_matches_its_twin() {
    // A small deterministic generator: frames of every kind, normal maps that lean anywhere.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        ((state >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    };
    let mut worst = 0f32;
    for k in 0..4000 {
        let mut v3 = || Vec3::new(next(), next(), next());
        let (mut vn, mut vt, n) = (v3(), v3(), v3().normalize_or(Vec3::Z));
        // A fifth of them degenerate: zero, parallel or huge.
        match k % 10 {
            0 => vn = Vec3::ZERO,
            1 => vt = vn * 0.5,
            2 => vt = Vec3::ZERO,
            3 => vn *= 1e12,
            _ => {}
        }
        let w = if k % 3 == 0 { -1.0 } else { 1.0 };
        let ours = PixelFrame::new(vn, vt, w);
        let twin = relief_render::twin::pixel_frame(vn, vt, w);
        assert_eq!((ours.t, ours.b, ours.n, ours.synced), (twin.t, twin.b, twin.n, twin.synced), "vN {vn} vT {vt} w {w}");
        assert_eq!(ours.unit_normal, twin.ortho_normal);
        // Baked into the frame, then applied by the renderer's recipe: the normal comes back,
        // where the map can hold it (nt.z < 0 is below the surface; still exact).
        let nt = ours.to_tangent(n);
        assert!(nt.is_finite() && (nt.length() - 1.0).abs() < 1e-5);
        let back = relief_render::twin::synced_normal(&twin, nt);
        // Frames close to degenerate amplify rounding; judge them by their conditioning.
        let (t, b, m) = (twin.t.normalize(), twin.b.normalize(), twin.n.normalize());
        let volume = t.cross(b).dot(m).abs();
        if volume > 0.05 {
            worst = worst.max((back - n).abs().max_element() * volume);
        }
    }
    assert!(worst < 1e-5, "the round trip is off by {worst}");
}

#[test]
fn rays_that_find_nothing_are_counted_and_flat() {
    let plane = shapes::plane(2, 2);
    let far: Mesh = {
        let mut m = plane.clone();
        for p in &mut m.positions {
            p[2] += 10.0;
        }
        m
    };
    let low = common::split(&plane);
    let b = bake(&low, &far, &NormalBakeOptions::new(8, 8)).unwrap();
    assert_eq!((b.report.misses, b.report.texels), (64, 64));
    assert!(b.map.as_slice().iter().all(|n| *n == Vec3::Z));
    // Within a long enough distance it is found (both ways: the high plane behind the low one).
    let mut behind = far.clone();
    for p in &mut behind.positions {
        p[2] = -0.25;
    }
    let b = bake(&low, &behind, &NormalBakeOptions { max_distance: Some(0.3), ..NormalBakeOptions::new(8, 8) }).unwrap();
    assert_eq!(b.report.misses, 0);
}

#[test]
fn bad_meshes_and_distances_are_errors() {
    let plane = shapes::plane(2, 2);
    let low = common::split(&plane);
    let options = NormalBakeOptions::new(8, 8);
    let mut no_uvs = low.clone();
    no_uvs.mesh.uvs.clear();
    assert!(matches!(bake(&no_uvs, &plane, &options), Err(NormalBakeError::Low(AtlasError::NoUvs { .. }))));
    let mut no_normals = low.clone();
    no_normals.mesh.normals.clear();
    assert!(matches!(bake(&no_normals, &plane, &options), Err(NormalBakeError::Low(AtlasError::NoNormals { .. }))));
    let mut high = plane.clone();
    high.normals.clear();
    let e = bake(&low, &high, &options).unwrap_err();
    assert!(matches!(e, NormalBakeError::HighNoNormals { positions: 9, normals: 0 }), "{e}");
    assert!(e.to_string().contains("high-poly"), "{e}");
    let empty = Mesh { positions: Vec::new(), normals: Vec::new(), uvs: Vec::new(), indices: Vec::new(), faces: plane.faces.clone() };
    assert!(matches!(bake(&low, &empty, &options), Err(NormalBakeError::HighEmpty)));
    for d in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert!(matches!(bake(&low, &plane, &NormalBakeOptions { max_distance: Some(d), ..options }), Err(NormalBakeError::BadDistance(_))), "{d}");
    }
}

#[test]
fn overlapping_islands_are_reported() {
    // Two copies of the plane on the same UVs: every texel is claimed twice.
    let mut twice = shapes::plane(1, 1);
    let n = twice.positions.len() as u32;
    let copy = twice.clone();
    twice.positions.extend(copy.positions.iter().map(|p| [p[0] + 2.0, p[1], p[2]]));
    twice.normals.extend_from_slice(&copy.normals);
    twice.uvs.extend_from_slice(&copy.uvs);
    twice.indices.extend(copy.indices.iter().map(|i| i + n));
    let low = common::split(&twice);
    let b = bake(&low, &twice, &NormalBakeOptions::new(8, 8)).unwrap();
    assert_eq!(b.report.atlas.overlapping_texels, 64);
    assert_eq!(b.report.misses, 0);
}
