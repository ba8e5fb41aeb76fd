//! Small scenes and maps shared by the tests.

use glam::{Mat4, Vec3};
use relief_field::procedural::{Bumps, Generator};
use relief_field::{Edge, HeightField, Surface};
use relief_normal::NormalMap;
use relief_render::{Camera, DrawMesh, Lights, Material, Renderer, Scene};

/// The lecture's bumps on a `size x size` field.
pub fn bumps(size: u32) -> HeightField {
    Generator::Bumps(Bumps::default()).generate(size, size).expect("bumps")
}

/// The lecture's normal map of `field`: central differences with slope gain `s` per texel,
/// `m = normalize(cross((1, 0, d_x), (0, 1, d_y)))`, wrapped at the edges.
pub fn lecture_normals(field: &HeightField, amplitude: f32) -> NormalMap {
    let (w, h) = field.size();
    let (sx, sy) = (amplitude * w as f32, amplitude * h as f32);
    let mut n = Vec::with_capacity((w * h) as usize);
    for j in 0..h as i64 {
        for i in 0..w as i64 {
            let dx = sx / 2.0 * (field.texel(i + 1, j, Edge::Wrap) - field.texel(i - 1, j, Edge::Wrap));
            let dy = sy / 2.0 * (field.texel(i, j + 1, Edge::Wrap) - field.texel(i, j - 1, Edge::Wrap));
            n.push(Vec3::new(1.0, 0.0, dx).cross(Vec3::new(0.0, 1.0, dy)).normalize());
        }
    }
    NormalMap::new(w, h, n).expect("normal map")
}

/// The bumpy sphere of the lecture, camera on +z.
pub fn bumpy_sphere(r: &Renderer, material: &Material) -> Scene {
    let mesh = r.upload_mesh(&DrawMesh::uv_sphere(64, 32)).unwrap();
    let mat = r.upload_material(material).unwrap();
    let mut scene = Scene::new(Camera::looking_at(Vec3::new(0.0, 0.0, 3.2), Vec3::ZERO), Lights::directional(Vec3::new(-1.0, 1.0, 1.2)));
    scene.add(mesh, mat, Mat4::IDENTITY);
    scene
}

/// A normal-mapped material from the bumps.
pub fn bumpy_material(size: u32, amplitude: f32) -> Material {
    let field = bumps(size);
    Material { normal_map: Some(lecture_normals(&field, amplitude)), height: None, ..Material::default() }
}

/// The plane (`z = 0`, facing +z, side 2) seen from `eye`.
pub fn plane_scene(r: &Renderer, material: &Material, eye: Vec3, lights: Lights) -> Scene {
    let mesh = r.upload_mesh(&DrawMesh::plane()).unwrap();
    let mat = r.upload_material(material).unwrap();
    let mut scene = Scene::new(Camera::looking_at(eye, Vec3::ZERO), lights);
    scene.add(mesh, mat, Mat4::IDENTITY);
    scene
}

/// A parallax material on the bumps, tiled.
pub fn parallax_material(size: u32, amplitude: f32) -> Material {
    let field = bumps(size);
    let normal = lecture_normals(&field, amplitude);
    Material {
        normal_map: Some(normal),
        height: Some(Surface::new(field, amplitude, Edge::Wrap).unwrap()),
        ..Material::default()
    }
}
