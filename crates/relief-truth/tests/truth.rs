//! The meshes and the ray queries, including the edge-slip pitfall.

use glam::{Vec2, Vec3};
use relief_field::{Edge, HeightField, Surface};
use relief_truth::{Triangulation, Scene, SphereMapping, TorusMapping, TruthError, displaced_sphere, displaced_torus, height_mesh};

fn bumpy(w: u32, h: u32) -> HeightField {
    HeightField::from_fn(w, h, |i, j| {
        0.5 + 0.25 * ((i as f32 * 0.9).sin() + (j as f32 * 1.3 + 0.4).cos())
    })
    .unwrap()
}

#[test]
fn the_height_mesh_puts_a_vertex_on_every_texel_centre_and_tiles_with_wrap() {
    let s = Surface::new(bumpy(5, 3), 0.2, Edge::Wrap).unwrap();
    let m = height_mesh(&s, 1);
    assert_eq!(m.positions.len(), 15 * 9);
    assert_eq!(m.triangles.len(), 2 * 14 * 8);
    let at = |i: i64, j: i64| m.positions[((j + 3) * 15 + (i + 5)) as usize];
    for j in -3..6i64 {
        for i in -5..10i64 {
            let p = at(i, j);
            assert!((p.x - (i as f32 + 0.5) / 5.0).abs() < 1e-6);
            assert!((p.y - (j as f32 + 0.5) / 3.0).abs() < 1e-6);
            assert_eq!(p.z, s.texel_height(i.rem_euclid(5), j.rem_euclid(3)));
        }
    }
    // Clamp extrudes the border instead.
    let c = height_mesh(&Surface::new(bumpy(5, 3), 0.2, Edge::Clamp).unwrap(), 1);
    assert_eq!(c.positions[0].z, 0.2 * bumpy(5, 3).get(0, 0).unwrap());
    // Every triangle faces +z (counter-clockwise seen from above).
    for t in &m.triangles {
        let [a, b, cc] = t.map(|v| m.positions[v as usize]);
        assert!((b - a).cross(cc - a).z > 0.0);
    }
}

#[test]
fn first_hit_lands_on_the_surface_with_its_uv_and_normal() {
    let s = Surface::new(bumpy(8, 8), 0.1, Edge::Clamp).unwrap();
    let scene = Scene::new(height_mesh(&s, 0)).unwrap();
    let mut n = 0;
    for j in 0..7 {
        for i in 0..7 {
            // Straight down onto texel centres: the mesh vertex itself.
            let uv = Vec2::new((i as f32 + 0.5) / 8.0, (j as f32 + 0.5) / 8.0);
            let hit = scene.first_hit(uv.extend(1.0), -Vec3::Z).unwrap();
            assert!((hit.position.z - s.texel_height(i, j)).abs() < 1e-5);
            assert!((hit.t - (1.0 - s.texel_height(i, j))).abs() < 1e-5);
            assert!((hit.uv - uv).length() < 1e-5);
            assert!(hit.normal.z > 0.0 && (hit.normal.length() - 1.0).abs() < 1e-5);
            // A slanted ray into a cell: the hit lies on the ray and inside the mesh's cover.
            let o = Vec3::new(uv.x + 0.3 / 8.0, uv.y + 0.6 / 8.0, 0.5);
            let d = Vec3::new(0.1, -0.05, -1.0);
            let hit = scene.first_hit(o, d).unwrap();
            assert!((o + d.normalize() * hit.t - hit.position).length() < 1e-5);
            assert!((hit.uv - hit.position.truncate()).length() < 1e-5);
            n += 1;
        }
    }
    assert_eq!(n, 49);
    // Up and away from the surface: nothing.
    assert!(scene.first_hit(Vec3::new(0.5, 0.5, 0.5), Vec3::Z).is_none());
}

#[test]
fn shadow_rays_along_grid_axes_and_diagonals_from_vertices_never_slip_through() {
    // The edge-slip pitfall: rays from a vertex exactly along a shared edge. On a flat field every
    // ray below the plane must be blocked by the triangles around its own vertex; on a ridge field
    // every ray toward the ridge below its top must be blocked.
    let flat = Surface::new(HeightField::flat(16, 16, 0.5).unwrap(), 0.3, Edge::Wrap).unwrap();
    let scene = Scene::new(height_mesh(&flat, 1)).unwrap();
    let lift = 1e-4 / 16.0;
    let mut blocked = 0;
    for j in 0..16 {
        for i in 0..16 {
            let p = Vec3::new((i as f32 + 0.5) / 16.0, (j as f32 + 0.5) / 16.0, 0.15 + lift);
            for k in 0..8 {
                let a = k as f32 * std::f32::consts::FRAC_PI_4;
                let (c, s) = (a.cos(), a.sin());
                // Exact axis components, as a baker's directions are.
                let (c, s) = (if c.abs() < 1e-6 { 0.0 } else { c }, if s.abs() < 1e-6 { 0.0 } else { s });
                for el in [-0.5f32, -5.0, -45.0, -89.0] {
                    let e = el.to_radians();
                    let d = Vec3::new(c * e.cos(), s * e.cos(), e.sin());
                    assert!(scene.occluded(p, d, f32::INFINITY), "({i},{j}) k {k} el {el}");
                    blocked += 1;
                }
                let d = Vec3::new(c * 0.9, s * 0.9, 0.1);
                assert!(!scene.occluded(p, d, f32::INFINITY), "({i},{j}) k {k} above");
            }
        }
    }
    assert_eq!(blocked, 16 * 16 * 8 * 4);

    // A ridge along v at column 8, seen from column 4 exactly along +u: the ray grazes the
    // shared edges of every cell it crosses.
    let ridge = HeightField::from_fn(16, 16, |i, _| if i == 8 { 1.0 } else { 0.0 }).unwrap();
    let s = Surface::new(ridge, 0.25, Edge::Clamp).unwrap();
    let scene = Scene::new(height_mesh(&s, 1)).unwrap();
    let top = (0.25f32 / (4.0 / 16.0)).atan();
    for j in 0..16 {
        let p = Vec3::new(4.5 / 16.0, (j as f32 + 0.5) / 16.0, lift);
        for (e, shadowed) in [(top - 0.01, true), (top + 0.01, false)] {
            let d = Vec3::new(e.cos(), 0.0, e.sin());
            assert_eq!(scene.occluded(p, d, f32::INFINITY), shadowed, "row {j} e {e}");
            // any_hit agrees, and what it names is on the ridge (a vertex in column 8).
            let hit = scene.any_hit(p, d, f32::INFINITY);
            assert_eq!(hit.is_some(), shadowed, "row {j} e {e}");
            if let Some(t) = hit {
                let tri = scene.mesh().triangles[t as usize];
                assert!(tri.iter().any(|&v| (scene.mesh().positions[v as usize].z - 0.25).abs() < 1e-6), "{tri:?}");
            }
        }
        // Along the diagonal toward the ridge as well.
        let e = (0.25f32 / (4.0 * 2f32.sqrt() / 16.0)).atan() - 0.01;
        let d = Vec3::new(e.cos() * std::f32::consts::FRAC_1_SQRT_2, e.cos() * std::f32::consts::FRAC_1_SQRT_2, e.sin());
        if j < 12 {
            assert!(scene.occluded(p, d, f32::INFINITY), "row {j} diagonal");
        }
    }
}

#[test]
fn tmax_limits_the_shadow_ray() {
    let ridge = HeightField::from_fn(16, 4, |i, _| if i == 8 { 1.0 } else { 0.0 }).unwrap();
    let s = Surface::new(ridge, 0.25, Edge::Clamp).unwrap();
    let scene = Scene::new(height_mesh(&s, 0)).unwrap();
    let p = Vec3::new(4.5 / 16.0, 1.5 / 4.0, 1e-5);
    let d = Vec3::new(1.0, 0.0, 0.2);
    assert!(scene.occluded(p, d, f32::INFINITY));
    assert!(!scene.occluded(p, d, 0.1));
}

#[test]
fn the_sphere_is_displaced_along_its_normals() {
    let field = bumpy(16, 8);
    let s = Surface::new(field.clone(), 0.05, Edge::Wrap).unwrap();
    let map = SphereMapping::UNIT_EQUATOR;
    let mesh = displaced_sphere(&s, map);
    assert_eq!(mesh.positions.len(), 32 * 8 + 2);
    for j in 0..8u32 {
        for i in 0..32u32 {
            let p = mesh.positions[(j * 32 + i) as usize];
            let want = map.radius + 0.05 * field.get(i % 16, j).unwrap();
            assert!((p.length() - want).abs() < 1e-5);
        }
    }
    let scene = Scene::new(mesh).unwrap();
    // From outside toward the centre: the hit is on the outside, facing out.
    for k in 0..20 {
        let a = k as f32 * 0.3;
        let dir = Vec3::new(a.cos() * 0.8, a.sin() * 0.8, (k as f32 * 0.1 - 1.0) * 0.5).normalize();
        let hit = scene.first_hit(dir * 2.0, -dir).unwrap();
        let r = hit.position.length();
        // Flat triangles cut inside the vertices' sphere by the chord sag (cos 11.25° here).
        assert!(r > map.radius * 0.97 && r < map.radius + 0.05 + 1e-4, "{r}");
        assert!(hit.normal.dot(dir) > 0.0, "outward");
    }
    // The tangent frame is right-handed and orthonormal.
    let (t, b, n) = map.frame(Vec2::new(0.3, 0.6));
    assert!((t.cross(b) - n).length() < 1e-6 && t.dot(b).abs() < 1e-6);
}

#[test]
fn the_torus_is_displaced_along_its_normals_and_closed() {
    let field = bumpy(16, 8);
    let s = Surface::new(field.clone(), 0.05, Edge::Wrap).unwrap();
    let map = TorusMapping::UNIT_OUTER_EQUATOR;
    let mesh = displaced_torus(&s, map);
    assert_eq!(mesh.positions.len(), 64 * 8);
    for j in 0..8u32 {
        for i in 0..64u32 {
            let p = mesh.positions[(j * 64 + i) as usize];
            // Distance from the tube's centre line: the tube radius plus the displacement.
            let axis = Vec3::new(p.x, p.y, 0.0).normalize() * map.major;
            let want = map.minor + 0.05 * field.get(i % 16, j).unwrap();
            assert!(((p - axis).length() - want).abs() < 1e-5);
        }
    }
    // Closed: every edge is shared by exactly two triangles.
    let mut edges = std::collections::HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
            *edges.entry((a, b)).or_insert(0) += 1;
        }
    }
    assert!(edges.values().all(|&c| c == 2));
    let (t, b, n) = map.frame(Vec2::new(0.3, 0.6));
    assert!((t.cross(b) - n).length() < 1e-6 && t.dot(b).abs() < 1e-6);
    // From outside, toward the axis at the tube's height: the outer wall, facing out.
    let scene = Scene::new(mesh).unwrap();
    let hit = scene.first_hit(Vec3::new(2.0, 0.0, 0.0), -Vec3::X).unwrap();
    assert!(hit.normal.x > 0.9 && (hit.position.x - (map.major + map.minor)).abs() < 0.06);
}

#[test]
fn bad_meshes_and_rays_are_refused_without_panics() {
    let bad = Triangulation {
        positions: vec![Vec3::ZERO; 3],
        uvs: vec![Vec2::ZERO; 3],
        triangles: vec![[0, 1, 3]],
    };
    assert!(matches!(Scene::new(bad), Err(TruthError::BadIndex { vertex: 3, .. })));
    let nan = Triangulation { positions: vec![Vec3::NAN; 3], uvs: vec![Vec2::ZERO; 3], triangles: vec![[0, 1, 2]] };
    assert!(matches!(Scene::new(nan), Err(TruthError::NotFinite(0))));
    let short = Triangulation { positions: vec![Vec3::ZERO; 3], uvs: vec![], triangles: vec![] };
    assert!(matches!(Scene::new(short), Err(TruthError::LengthMismatch { .. })));
    let empty = Scene::new(Triangulation::default()).unwrap();
    assert!(!empty.occluded(Vec3::ZERO, Vec3::Z, 1.0));
    assert!(empty.first_hit(Vec3::ZERO, Vec3::Z).is_none());

    // A one-texel field has no cell: ring 0 is a lone vertex, ring 1 a 3x3 patch.
    let one = Surface::new(HeightField::flat(1, 1, 1.0).unwrap(), 1.0, Edge::Wrap).unwrap();
    assert!(height_mesh(&one, 0).triangles.is_empty());
    let scene = Scene::new(height_mesh(&one, 1)).unwrap();
    assert!(scene.first_hit(Vec3::new(0.5, 0.5, 2.0), -Vec3::Z).is_some());
    for (o, d, t) in [
        (Vec3::new(0.5, 0.5, 2.0), Vec3::ZERO, 1.0),
        (Vec3::NAN, -Vec3::Z, 1.0),
        (Vec3::new(0.5, 0.5, 2.0), Vec3::new(0.0, 0.0, f32::NEG_INFINITY), 1.0),
        (Vec3::new(0.5, 0.5, 2.0), -Vec3::Z, f32::NAN),
        (Vec3::new(0.5, 0.5, 2.0), -Vec3::Z, -1.0),
    ] {
        assert!(!scene.occluded(o, d, t));
    }
    assert!(scene.first_hit(Vec3::new(0.5, 0.5, 2.0), Vec3::new(0.0, 0.0, 1e-40)).is_none());
    assert!(scene.occluded(Vec3::new(0.5, 0.5, 2.0), Vec3::new(0.0, 0.0, -1e-40), f32::INFINITY));
}
