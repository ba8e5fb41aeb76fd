//! glTF meshes through relief-io render as the built-in meshes they were written from: with
//! the file's own `TANGENT`s, and with MikkTSpace tangents made on load where the file has none.
//! This holds relief-io's UV flip (glTF's `v = 1 - v`) and tangent `w` to the renderer's
//! convention, on a mirrored torus too, whose mirrored half has `w = -1`.
#![cfg(feature = "io")]

mod common;

use glam::{Mat4, Vec3};
use relief_io::gltf::{GltfFile, PrimitiveSpec, TangentOptions};
use relief_render::{Camera, Lights, Material, DrawMesh, Renderer, RgbaImage, Scene};

const SIZE: u32 = 96;

fn render(r: &Renderer, mesh: &DrawMesh, material: &Material) -> RgbaImage {
    let mut scene = Scene::new(
        Camera::looking_at(Vec3::new(0.4, 1.6, 2.6), Vec3::ZERO),
        Lights::directional(Vec3::new(-1.0, 1.0, 1.2)),
    );
    scene.add(r.upload_mesh(mesh).unwrap(), r.upload_material(material).unwrap(), Mat4::IDENTITY);
    r.render(&scene, SIZE, SIZE).unwrap()
}

#[test]
fn gltf_meshes_render_as_the_built_in_meshes() {
    let Some(r) = common::renderer("glTF meshes") else { return };
    let dir = common::diff_dir().join(format!("gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let material = common::scenes::bumpy_material(64, 0.02);
    // The control: the same normal map with its green channel negated (a Y- map read as Y+, or
    // a lost tangent w) must be told apart, so the comparison below can fail.
    let flipped = {
        let n = material.normal_map.as_ref().unwrap();
        let negated: Vec<Vec3> = n.as_slice().iter().map(|v| Vec3::new(v.x, -v.y, v.z)).collect();
        Material { normal_map: Some(relief_normal::NormalMap::new(n.width(), n.height(), negated).unwrap()), ..material.clone() }
    };
    for (name, shape, built_in) in [
        ("sphere", relief_tangent::shapes::uv_sphere(48, 24), DrawMesh::uv_sphere(48, 24)),
        ("mirrored torus", relief_tangent::shapes::torus(48, 24, true), DrawMesh::torus(48, 24, true)),
    ] {
        let reference = render(&r, &built_in, &material);
        let bare = GltfFile::from_primitives(&[PrimitiveSpec::new(&shape)]);
        let mut tangents = bare.clone();
        let report = tangents.add_tangents(TangentOptions::default()).unwrap();
        assert!(report.iter().all(|p| p.action == relief_io::gltf::PrimitiveAction::Generated), "{name}: {report:?}");
        for (file, doc) in [("bare.glb", &bare), ("tangents.gltf", &tangents)] {
            let path = dir.join(format!("{}-{file}", name.replace(' ', "-")));
            doc.write(&path).unwrap();
            let mesh = DrawMesh::from_gltf(&path, 0, 0).unwrap();
            let image = render(&r, &mesh, &material);
            let (flip, _) = common::flip(&reference, &image);
            eprintln!("glTF {name} ({file}): FLIP mean {:.5} p99 {:.4} against the built-in mesh", flip.mean, flip.p99);
            assert!(flip.mean < 0.005 && flip.p99 < 0.05, "{name} {file}: FLIP mean {} p99 {}", flip.mean, flip.p99);
            let wrong = render(&r, &mesh, &flipped);
            let (bad, _) = common::flip(&reference, &wrong);
            eprintln!("glTF {name} ({file}): with the green channel negated, FLIP mean {:.4}", bad.mean);
            assert!(bad.mean > 4.0 * flip.mean.max(0.002), "{name} {file}: a flipped normal map is not told apart (FLIP mean {} vs {})", bad.mean, flip.mean);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
