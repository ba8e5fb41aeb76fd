//! The synced workflow on the renderer (relief-render, FLIP): coarse 12 x 6 and 16 x 8 UV spheres
//! and a fine 128 x 64 one, baked both ways.
//!
//! * A coarse sphere with smooth normals already has the fine sphere's normal at each of its
//!   points (on a unit sphere the interpolated vertex normal at `p` is `p` itself), so the map
//!   baked from the fine sphere is flat and changes nothing: what is left between the coarse and
//!   the fine pictures is geometry (a pixel sees the 12 x 6 surface up to 7% of the radius
//!   deeper), which no normal map changes: FLIP 0.0107 across the equator at 12 x 6, under the
//!   issue's 0.01 from 16 x 8 (held by the test). The figures are printed.
//! * On one geometry the map does all the work: the faceted coarse sphere wearing the map baked
//!   from the fine one renders like the smooth coarse sphere, and the smooth one wearing the map
//!   baked from the faceted one renders like the faceted one: the renderer undoes the bake, per
//!   pixel (the frame probe's normals) and in the picture.
//!
//! * The textbook case of a synced tangent basis: a cube with smoothed (corner-averaged) normals
//!   wearing the map baked from the hard-edged cube has the hard cube's normals at every pixel.
//!
//! The views are close enough that the sphere fills the picture (no background dilutes a mean,
//! no silhouette adds to it), and the lights come from near the eye, so that the shader's
//! polygon-plane term (which fades a light below the interpolated normal's plane, whatever the
//! map says) is 1 over the whole view for both normal sources.

use glam::{Mat4, Vec3};
use relief_bake::normals::{NormalBakeOptions, bake};
use relief_render::{Camera, DrawMesh, Light, Lights, Material, Renderer, RgbaImage, Scene};
use relief_tangent::{Faces, Mesh, Method, SplitMesh, shapes, tangent_mesh};
use relief_testkit::Flip;

const SIZE: u32 = 128;

fn renderer() -> Option<Renderer> {
    relief_testkit::renderer("synced sphere")
}

/// `mesh` with flat normals: every triangle its own three vertices with its face normal.
fn faceted(mesh: &Mesh) -> Mesh {
    let mut out = Mesh { faces: Faces::Triangles, ..Mesh::default() };
    for c in mesh.triangulated().chunks_exact(3) {
        let p = [0, 1, 2].map(|k| Vec3::from(mesh.positions[c[k] as usize]));
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        for &i in c {
            out.indices.push(out.positions.len() as u32);
            out.positions.push(mesh.positions[i as usize]);
            out.normals.push(n.to_array());
            out.uvs.push(mesh.uvs[i as usize]);
        }
    }
    out
}

fn split(mesh: &Mesh) -> SplitMesh {
    tangent_mesh(mesh, Method::MikkTSpace).unwrap()
}

fn draw(m: &SplitMesh) -> DrawMesh {
    DrawMesh::from_tangent_mesh_with_tangents(&m.mesh, &m.tangents).unwrap()
}

/// The two views: across the equator, and down onto the north pole's triangle fan; 1.9 radii
/// away, a 40 degree view stays inside the sphere's disk.
fn views() -> [(&'static str, Vec3); 2] {
    [("front", Vec3::new(0.3, 0.2, 1.0).normalize() * 1.9), ("north pole", Vec3::new(0.2, 1.0, 0.6).normalize() * 1.9)]
}

fn scene(r: &Renderer, mesh: &DrawMesh, material: &Material, eye: Vec3) -> Scene {
    let lights = Lights {
        ambient: Vec3::splat(0.08),
        lights: vec![
            Light::Directional { towards: (eye + Vec3::new(0.5, 0.4, 0.0)).normalize(), color: Vec3::splat(0.9) },
            Light::Point { position: eye * 1.5 + Vec3::new(-0.8, 0.3, 0.2), color: Vec3::splat(3.0) },
        ],
    };
    let camera = Camera { fov_y: 40f32.to_radians(), ..Camera::looking_at(eye, Vec3::ZERO) };
    let mut s = Scene::new(camera, lights);
    s.add(r.upload_mesh(mesh).unwrap(), r.upload_material(material).unwrap(), Mat4::IDENTITY);
    s
}

/// The picture; panics unless the sphere fills it.
fn render(r: &Renderer, mesh: &DrawMesh, material: &Material, eye: Vec3) -> RgbaImage {
    let s = scene(r, mesh, material, eye);
    let bg = s.background.to_array().map(relief_render::twin::srgb_encode);
    let img = r.render(&s, SIZE, SIZE).unwrap();
    assert!(img.as_bytes().chunks_exact(4).all(|p| p[..3] != bg), "the sphere must fill the view");
    img
}

/// The angle between two vectors in degrees, accurate near 0 (acos of a dot product is not).
fn angle(a: Vec3, b: Vec3) -> f32 {
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

fn flip(a: &RgbaImage, b: &RgbaImage) -> f32 {
    Flip::compare(a, b).unwrap().mean()
}

#[test]
fn the_coarse_sphere_wearing_the_fine_spheres_map_renders_as_the_coarse_geometry_allows() {
    let Some(r) = renderer() else { return };
    let tag = r.adapter_info().file_tag();
    let high = shapes::uv_sphere(128, 64);
    let fine = DrawMesh::from_tangent_mesh(&high).unwrap();
    // 12 x 6 (72 quads) and 16 x 8 (128 quads): the coarser one's geometry alone is just above
    // FLIP 0.01 from the fine sphere across the equator (0.0107 on lavapipe); 16 x 8 is the
    // coarse sphere of the proof.
    for (sectors, stacks, bound) in [(12, 6, None), (16, 8, Some(0.01))] {
        let low = split(&shapes::uv_sphere(sectors, stacks));
        let baked = bake(&low, &high, &NormalBakeOptions::new(512, 256)).unwrap();
        assert_eq!((baked.report.misses, baked.report.degenerate_frames), (0, 0), "{:?}", baked.report);
        let off = baked.map.as_slice().iter().map(|n| (*n - Vec3::Z).length()).fold(0f32, f32::max);
        assert!(off < 1e-5, "the map of a sphere onto a smooth sphere is flat, but a texel is {off} off");
        let coarse = draw(&low);
        let mapped = Material { normal_map: Some(baked.map), ..Material::default() };
        for (name, eye) in views() {
            let reference = render(&r, &fine, &Material::default(), eye);
            let with_map = render(&r, &coarse, &mapped, eye);
            let without = render(&r, &coarse, &Material::default(), eye);
            let (f, g, same) = (flip(&reference, &with_map), flip(&reference, &without), flip(&without, &with_map));
            eprintln!(
                "synced sphere [{tag}] {sectors}x{stacks} {name}: coarse + map vs fine sphere FLIP mean {f:.5}; coarse alone vs fine {g:.5}; coarse + map vs coarse alone {same:.5}"
            );
            // A flat map through the synced frame gives back the interpolated normal: the
            // picture is the coarse sphere's own.
            assert!(same < 1e-3, "[{tag}] {name}: the flat map changed the picture (FLIP {same})");
            if let Some(b) = bound {
                assert!(f < b, "[{tag}] {sectors}x{stacks} {name}: coarse + map vs fine sphere FLIP {f}");
            }
        }
    }
}

#[test]
fn on_one_geometry_the_renderer_undoes_the_bake() {
    let Some(r) = renderer() else { return };
    let tag = r.adapter_info().file_tag();
    let high = shapes::uv_sphere(128, 64);
    let smooth_mesh = shapes::uv_sphere(12, 6);
    let faceted_mesh = faceted(&smooth_mesh);
    let (smooth, flat) = (split(&smooth_mesh), split(&faceted_mesh));
    let options = NormalBakeOptions::new(512, 256);
    // The fine sphere's normals onto the faceted sphere; the faceted sphere's onto the smooth one.
    let rounding = bake(&flat, &high, &options).unwrap();
    let facets = bake(&smooth, &faceted_mesh, &options).unwrap();
    for b in [&rounding, &facets] {
        assert_eq!((b.report.misses, b.report.degenerate_frames), (0, 0), "{:?}", b.report);
    }
    let (smooth_draw, flat_draw) = (draw(&smooth), draw(&flat));
    let rounded = Material { normal_map: Some(rounding.map), ..Material::default() };
    let faceting = Material { normal_map: Some(facets.map), ..Material::default() };
    for (name, eye) in views() {
        let smooth_img = render(&r, &smooth_draw, &Material::default(), eye);
        let flat_img = render(&r, &flat_draw, &Material::default(), eye);
        let rounded_img = render(&r, &flat_draw, &rounded, eye);
        let faceted_img = render(&r, &smooth_draw, &faceting, eye);
        let (a, a0) = (flip(&smooth_img, &rounded_img), flip(&smooth_img, &flat_img));
        let b = flip(&flat_img, &faceted_img);
        eprintln!(
            "synced sphere [{tag}] {name}: faceted + map from the fine sphere vs smooth FLIP mean {a:.5} (faceted alone {a0:.5}); smooth + map from the faceted sphere vs faceted {b:.5}"
        );
        assert!(a < 0.01 && b < 0.01, "[{tag}] {name}: FLIP {a}, {b}");
        assert!(a0 > 3.0 * a, "[{tag}] {name}: the map must do the work ({a0} without it, {a} with it)");

        // Per pixel: the smooth sphere's synced normal through the faceted map is the facet's
        // normal. The probe's interpolated vertex normal is the surface point itself (unit
        // sphere), which names the facet.
        let probe = r.render_frame(&scene(&r, &smooth_draw, &faceting, eye), SIZE, SIZE).unwrap();
        let tris = smooth_mesh.triangulated();
        let corner = |t: usize, k: usize| Vec3::from(smooth_mesh.positions[tris[3 * t + k] as usize]);
        let mut angles = Vec::new();
        for p in probe.texels.iter().filter(|p| p.covered) {
            let q = p.vertex_normal;
            // The facet whose plane holds q and whose corners surround it (by the ray from the
            // centre: all three edge planes on q's side).
            let facet = (0..tris.len() / 3).find(|&t| {
                let [a, b, c] = [0, 1, 2].map(|k| corner(t, k));
                [a.cross(b), b.cross(c), c.cross(a)].iter().all(|e| e.dot(q) >= -1e-6)
            });
            let Some(t) = facet else { continue };
            let [a, b, c] = [0, 1, 2].map(|k| corner(t, k));
            let n = (b - a).cross(c - a).normalize();
            angles.push(angle(p.normal, n));
        }
        angles.sort_by(f32::total_cmp);
        let at = |f: f32| angles[((angles.len() - 1) as f32 * f) as usize];
        eprintln!("synced sphere [{tag}] {name}: synced normal vs facet normal, {} px: median {:.4} deg, p90 {:.4}, p99 {:.4}", angles.len(), at(0.5), at(0.9), at(0.99));
        assert!(angles.len() > (SIZE * SIZE) as usize * 9 / 10);
        // Within a texel of a facet's edge the bilinear map blends two facets; elsewhere the
        // synced frame gives the facet's normal back to the map's own precision.
        assert!(at(0.5) < 0.01 && at(0.9) < 0.2, "[{tag}] {name}: median {} p90 {} degrees", at(0.5), at(0.9));
    }
}

#[test]
fn a_smoothed_cube_wearing_the_hard_cubes_map_has_its_normals_at_every_pixel() {
    let Some(r) = renderer() else { return };
    let tag = r.adapter_info().file_tag();
    // The cube's six faces laid out on a 3 x 2 grid of the atlas, a margin around each.
    let mut hard = shapes::cube();
    for (k, uv) in hard.uvs.iter_mut().enumerate() {
        let f = (k / 4) as f32;
        let (col, row) = (f % 3.0, (f / 3.0).floor());
        *uv = [(col + 0.1 + 0.8 * uv[0]) / 3.0, (row + 0.1 + 0.8 * uv[1]) / 2.0];
    }
    // Smoothed: each corner's normal the average of its three faces', along the corner.
    let mut soft = hard.clone();
    for (n, p) in soft.normals.iter_mut().zip(&soft.positions) {
        *n = Vec3::from(*p).normalize().to_array();
    }
    let soft = split(&soft);
    let b = bake(&soft, &hard, &NormalBakeOptions::new(256, 256)).unwrap();
    assert_eq!((b.report.misses, b.report.degenerate_frames, b.report.atlas.overlapping_texels), (0, 0, 0), "{:?}", b.report);
    let mapped = Material { normal_map: Some(b.map), ..Material::default() };
    let mesh = draw(&soft);
    for eye in [Vec3::new(1.0, 0.8, 1.3), Vec3::new(-1.2, -0.7, 1.1)] {
        let eye = eye.normalize() * 3.0;
        let probe = r.render_frame(&scene(&r, &mesh, &mapped, eye), SIZE, SIZE).unwrap();
        let mut angles = Vec::new();
        for p in probe.texels.iter().filter(|p| p.covered) {
            // The face: the dominant axis of the interpolated corner normal (1/sqrt 3 along the
            // face's axis everywhere on it, less along the others).
            let v = p.vertex_normal;
            let a = v.abs();
            let face = if a.x >= a.y && a.x >= a.z {
                Vec3::X * v.x.signum()
            } else if a.y >= a.z {
                Vec3::Y * v.y.signum()
            } else {
                Vec3::Z * v.z.signum()
            };
            angles.push(angle(p.normal, face));
        }
        angles.sort_by(f32::total_cmp);
        let at = |f: f32| angles[((angles.len() - 1) as f32 * f) as usize];
        eprintln!("synced cube [{tag}] eye {eye:.2}: synced normal vs the hard face's, {} px: median {:.4} deg, p90 {:.4}, p99 {:.4}", angles.len(), at(0.5), at(0.9), at(0.99));
        assert!(angles.len() > 2000, "the cube covers {} pixels", angles.len());
        // The smoothed normals lean up to 55 degrees off the faces; the map turns them back to
        // the map's precision, except within a texel of an edge (bilinear blends two faces).
        assert!(at(0.5) < 0.01 && at(0.9) < 0.05, "[{tag}] median {} p90 {} degrees", at(0.5), at(0.9));
    }
}
