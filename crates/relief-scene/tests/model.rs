//! A glTF model with no scene file: the default camera frames it, each primitive gets its own
//! material (base colour factor and texture, normal map with its scale), a missing texture is an
//! error naming the file and the material. The GPU tests are skipped, with a message, without an
//! adapter (a failure under `RELIEF_REQUIRE_GPU=1`).

use std::path::PathBuf;

use glam::{Vec3, Vec4Swizzles};
use relief_io::gltf::{GltfFile, ImageSource, PrimitiveSpec, json};
use relief_render::{Renderer, Technique};
use relief_scene::{Model, Scene, SceneError, error_chain};
use relief_testkit::gltf::{quad, two_quads};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-model-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

use relief_testkit::renderer;

fn pbr(factor: [f32; 4], texture: Option<usize>) -> json::material::PbrMetallicRoughness {
    json::material::PbrMetallicRoughness {
        base_color_factor: json::material::PbrBaseColorFactor(factor),
        base_color_texture: texture.map(|t| json::texture::Info {
            index: json::Index::new(t as u32),
            tex_coord: 0,
            extensions: None,
            extras: Default::default(),
        }),
        metallic_factor: json::material::StrengthFactor(0.0),
        ..Default::default()
    }
}

fn named(name: &str, pbr: json::material::PbrMetallicRoughness) -> json::Material {
    json::Material { name: Some(name.into()), pbr_metallic_roughness: pbr, ..Default::default() }
}

#[test]
fn the_default_camera_frames_every_placed_vertex() {
    let d = dir("frame");
    let path = d.join("m.glb");
    let mut f = two_quads(named("a", pbr([1.0; 4], None)), named("b", pbr([1.0; 4], None)), vec![]);
    // Move the whole model far from the origin and scale it: the framing must follow the bounds.
    let root = f.json_mut();
    root.nodes[0].translation = Some([10.0, -4.0, 3.0]);
    root.nodes[0].scale = Some([5.0, 5.0, 5.0]);
    f.write(&path).unwrap();
    let scene = Scene::from_gltf(&path).unwrap();
    let cam = scene.camera;
    let (w, h) = scene.size;
    let vp = cam.view_projection(w, h);
    let model = Model::load(&path).unwrap();
    assert_eq!(model.scene.camera, cam);
    let mut seen = 0;
    for part in &model.parts {
        for v in part.mesh.vertices() {
            let p = part.transform.transform_point3(Vec3::from(v.position));
            let clip = vp * p.extend(1.0);
            let ndc = clip.xyz() / clip.w;
            assert!(clip.w > 0.0 && ndc.x.abs() < 1.0 && ndc.y.abs() < 1.0 && (0.0..1.0).contains(&ndc.z), "{p} -> {ndc}");
            let dist = (p - cam.eye).length();
            assert!(cam.near < dist && dist < cam.far);
            seen += 1;
        }
    }
    assert_eq!(seen, 8);
    // The view is diagonal: the eye is off every axis through the target.
    let dir = (cam.eye - cam.target).normalize();
    assert!(dir.x > 0.3 && dir.y > 0.2 && dir.z > 0.3, "{dir}");
    assert_eq!(scene.lights.lights.len(), 2);
    assert!(scene.lights.ambient.max_element() > 0.0);
}

#[test]
fn each_primitive_gets_its_own_material() {
    let d = dir("materials");
    let path = d.join("m.glb");
    // The right quad's normal texture is tilted along +x: (255, 128, 255) is about (1, 0, 1).
    let mut right = named("blue", pbr([0.2, 0.3, 1.0, 1.0], Some(0)));
    right.normal_texture = Some(json::material::NormalTexture {
        index: json::Index::new(1),
        scale: 0.5,
        tex_coord: 0,
        extensions: None,
        extras: Default::default(),
    });
    right.occlusion_texture = Some(json::material::OcclusionTexture {
        index: json::Index::new(1),
        strength: json::material::StrengthFactor(0.5),
        tex_coord: 0,
        extensions: None,
        extras: Default::default(),
    });
    let mut f = two_quads(
        named("red", pbr([1.0, 0.0, 0.0, 1.0], None)),
        right,
        vec![
            ImageSource::Embedded { width: 1, height: 1, texels: vec![[10, 200, 30, 255]] },
            ImageSource::Embedded { width: 2, height: 2, texels: vec![[255, 128, 255, 255]; 4] },
        ],
    );
    f.json_mut().extensions_used = vec!["KHR_materials_sheen".into()];
    f.write(&path).unwrap();
    let model = Model::load(&path).unwrap();
    assert_eq!(model.parts.len(), 2);
    let (l, r) = (&model.parts[0].material, &model.parts[1].material);
    assert_eq!(l.albedo, Vec3::new(1.0, 0.0, 0.0));
    assert!(l.albedo_map.is_none() && l.normal_map.is_none());
    assert_eq!((l.technique, r.technique), (Technique::None, Technique::Normal));
    assert_eq!(r.albedo, Vec3::new(0.2, 0.3, 1.0));
    // The texture's bytes stay sRGB: the renderer uploads them as an sRGB texture.
    assert_eq!(r.albedo_map.as_ref().unwrap().texels(), [[10, 200, 30, 255]]);
    // scale 0.5 on x and y before renormalising: (0.5, 0.0039 * 0.5, 1) / |..|.
    let n = r.normal_map.as_ref().unwrap().as_slice()[0];
    let c = |b: f32| 2.0 * b / 255.0 - 1.0;
    let want = Vec3::new(c(255.0) * 0.5, c(128.0) * 0.5, c(255.0)).normalize();
    assert!((n - want).length() < 1e-5, "{n} vs {want}");
    // A 2x2 map has one mip level below it.
    assert_eq!(r.normal_mips.len(), 1);
    assert_eq!(model.scene.technique, Technique::Normal);
    assert_eq!(model.unsupported_extensions, ["KHR_materials_sheen"]);
    // The occlusion texture is drawn (its red channel, linear, at strength 0.5), so no note.
    assert_eq!(r.occlusion_strength, 0.5);
    assert!(r.occlusion_map.as_ref().is_some_and(|m| !m.is_srgb() && m.texels()[0] == [255, 128, 255, 255]));
    assert!(model.notes.iter().all(|n| !n.contains("occlusionTexture")), "{:?}", model.notes);
    assert_eq!((l.shading, r.shading), (relief_render::Shading::Pbr, relief_render::Shading::Pbr));
    // A technique that traces heights reaches the normal-mapped part (its heights rebuilt from
    // the map); the red part has nothing to trace and stays as it is, said in the notes.
    let pom = model.clone().with_technique(Technique::Occlusion).unwrap();
    assert!(pom.notes.iter().any(|n| n.contains("\"red\"") && n.contains("technique `pom`")), "{:?}", pom.notes);
    assert!(!pom.notes.iter().any(|n| n.contains("\"blue\"") && n.contains("technique")), "{:?}", pom.notes);
    let flat = model.with_technique(Technique::None).unwrap();
    assert!(flat.parts.iter().all(|p| p.material.technique == Technique::None));
}

#[test]
fn a_missing_texture_names_the_file_and_the_material() {
    let d = dir("missing");
    let path = d.join("m.gltf");
    let f = two_quads(
        named("red", pbr([1.0, 0.0, 0.0, 1.0], None)),
        named("painted", pbr([1.0; 4], Some(0))),
        vec![ImageSource::Uri("paint.png".into())],
    );
    f.write(&path).unwrap();
    let e = Model::load(&path).unwrap_err();
    let line = error_chain(&e);
    assert!(matches!(e, SceneError::BadFile { ref file, .. } if file == &path), "{line}");
    assert!(line.contains("m.gltf") && line.contains("\"painted\"") && line.contains("paint.png"), "{line}");
    assert!(!line.contains('\n'));
    // With the file there, it loads.
    let png = relief_io::gltf::encode_png(1, 1, &[[255, 255, 255, 255]]).unwrap();
    std::fs::write(d.join("paint.png"), png).unwrap();
    assert!(Model::load(&path).is_ok());
}

/// Mean colour of the pixels that differ from the background, over columns `xs`.
fn mean_lit(image: &relief_render::RgbaImage, xs: std::ops::Range<u32>) -> (Vec3, usize) {
    let bg = image.pixel(0, 0);
    let mut sum = Vec3::ZERO;
    let mut n = 0;
    for y in 0..image.height() {
        for x in xs.clone() {
            let p = image.pixel(x, y);
            if p != bg {
                sum += Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32);
                n += 1;
            }
        }
    }
    (sum / n.max(1) as f32, n)
}

#[test]
fn a_base_colour_texture_is_decoded_from_srgb() {
    let Some(renderer) = renderer("a_base_colour_texture_is_decoded_from_srgb") else { return };
    let d = dir("srgb");
    // One model whose quads are linear grey 0.5 by factor; one whose quads are white times an
    // sRGB texture of 188 (linear 0.5029). Decoded as sRGB they draw alike; read as linear
    // (0.737) the textured one would be far brighter.
    let grey = pbr([0.5, 0.5, 0.5, 1.0], None);
    let by_factor = two_quads(named("a", grey.clone()), named("b", grey), vec![]);
    let tex = pbr([1.0; 4], Some(0));
    let by_texture = two_quads(
        named("a", tex.clone()),
        named("b", tex),
        vec![ImageSource::Embedded { width: 1, height: 1, texels: vec![[188, 188, 188, 255]] }],
    );
    let draw = |f: &GltfFile, name: &str| {
        let path = d.join(name);
        f.write(&path).unwrap();
        Model::load(&path).unwrap().render(&renderer, 96, 64).unwrap()
    };
    let (a, b) = (draw(&by_factor, "factor.glb"), draw(&by_texture, "texture.glb"));
    let (ma, na) = mean_lit(&a, 0..96);
    let (mb, nb) = mean_lit(&b, 0..96);
    eprintln!("factor {ma} ({na} px), texture {mb} ({nb} px) on {}", renderer.adapter_info().summary());
    assert!(na > 500 && na == nb, "{na} vs {nb}");
    assert!((ma - mb).abs().max_element() < 2.0, "{ma} vs {mb}");
}

#[test]
fn the_left_and_right_primitives_show_their_colours() {
    let Some(renderer) = renderer("the_left_and_right_primitives_show_their_colours") else { return };
    let d = dir("colours");
    let path = d.join("m.glb");
    let f = two_quads(named("red", pbr([1.0, 0.0, 0.0, 1.0], None)), named("blue", pbr([0.0, 0.0, 1.0, 1.0], None)), vec![]);
    f.write(&path).unwrap();
    let image = Model::load(&path).unwrap().render(&renderer, 96, 64).unwrap();
    let (left, nl) = mean_lit(&image, 0..40);
    let (right, nr) = mean_lit(&image, 56..96);
    assert!(nl > 100 && nr > 100, "{nl} {nr}");
    assert!(left.x > 3.0 * left.z.max(1.0) && right.z > 3.0 * right.x.max(1.0), "left {left}, right {right}");
}

/// One half of the mirrored-UV square: x in `[x0, x0 + 1]`, y in `[-1, 1]`, facing +z; `u`
/// grows along +x (`mirrored`: along -x), `v` along +y.
fn half(x0: f32, mirrored: bool) -> relief_tangent::Mesh {
    let xs = [x0, x0 + 1.0, x0 + 1.0, x0];
    let ys = [-1.0, -1.0, 1.0, 1.0];
    let us = if mirrored { [1.0, 0.0, 0.0, 1.0] } else { [0.0, 1.0, 1.0, 0.0] };
    let vs = [0.0, 0.0, 1.0, 1.0];
    relief_tangent::Mesh {
        positions: (0..4).map(|k| [xs[k], ys[k], 0.0]).collect(),
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: (0..4).map(|k| [us[k], vs[k]]).collect(),
        indices: vec![0, 1, 2, 0, 2, 3],
        faces: relief_tangent::Faces::Triangles,
    }
}

/// How the mirrored-UV asset states its tangents.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Tangents {
    /// No `TANGENT`: relief computes MikkTSpace.
    Computed,
    /// The exact frames: `(1, 0, 0, 1)` on the plain half, `(-1, 0, 0, -1)` on the mirrored one.
    Given,
    /// As given, with w negated on both halves.
    NegatedW,
    /// As given, with w negated on the mirrored half only.
    NegatedMirroredW,
}

/// In the spirit of Khronos's NormalTangentMirrorTest: a square whose right half has mirrored
/// UVs (u runs right to left), both halves wearing one normal map that tilts every normal up the
/// image (+v, here world +y). Lit from above, both halves must be equally bright and brighter
/// than without the map. The left half is red, the right one green, to tell them apart on
/// screen. Returns (left red, right green, the same without the normal map), 0..255 means.
fn mirrored_levels(renderer: &Renderer, d: &std::path::Path, tangents: Tangents) -> (f32, f32, f32) {
    let (a, b) = (half(-1.0, false), half(0.0, true));
    let (ta, tb): (Vec<[f32; 4]>, Vec<[f32; 4]>) = match tangents {
        Tangents::Computed | Tangents::Given => (vec![[1.0, 0.0, 0.0, 1.0]; 4], vec![[-1.0, 0.0, 0.0, -1.0]; 4]),
        Tangents::NegatedW => (vec![[1.0, 0.0, 0.0, -1.0]; 4], vec![[-1.0, 0.0, 0.0, 1.0]; 4]),
        Tangents::NegatedMirroredW => (vec![[1.0, 0.0, 0.0, 1.0]; 4], vec![[-1.0, 0.0, 0.0, 1.0]; 4]),
    };
    let given = tangents != Tangents::Computed;
    let spec = |m, t| PrimitiveSpec { normal_texture: false, tangents: given.then_some(t), ..PrimitiveSpec::new(m) };
    let draw = |normal_mapped: bool, name: &str| -> relief_render::RgbaImage {
        let mut f = GltfFile::from_primitives(&[spec(&a, &ta[..]), spec(&b, &tb[..])]);
        // (0, 0.5, 0.87): tilted up the image, the same texel everywhere.
        let tex = f.add_texture(ImageSource::Embedded { width: 2, height: 2, texels: vec![[128, 191, 238, 255]; 4] }, None).unwrap();
        for (prim, colour) in [(0, [1.0, 0.0, 0.0, 1.0]), (1, [0.0, 1.0, 0.0, 1.0])] {
            let mut m = named(if prim == 0 { "plain" } else { "mirrored" }, pbr(colour, None));
            m.normal_texture = normal_mapped.then(|| json::material::NormalTexture {
                index: json::Index::new(tex as u32),
                scale: 1.0,
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            });
            let k = f.add_material(m);
            f.set_material(0, prim, Some(k));
        }
        let path = d.join(name);
        f.write(&path).unwrap();
        let mut model = Model::load(&path).unwrap();
        // Diffuse only, one light from above and in front: every pixel of a half is lit alike.
        model.scene.lights = relief_render::Lights {
            ambient: Vec3::ZERO,
            lights: vec![relief_render::Light::Directional { towards: Vec3::new(0.0, 1.0, 1.0), color: Vec3::ONE }],
        };
        // (Blinn-Phong with no specular: glTF's BRDF always has a specular layer.)
        model.parts.iter_mut().for_each(|p| {
            p.material.shading = relief_render::Shading::BlinnPhong;
            p.material.specular = Vec3::ZERO;
        });
        model.render(renderer, 96, 64).unwrap()
    };
    let mean = |img: &relief_render::RgbaImage| {
        let (mut r, mut nr, mut g, mut ng) = (0.0, 0, 0.0, 0);
        for y in 0..img.height() {
            for x in 0..img.width() {
                let p = img.pixel(x, y);
                if p[0] > 40 && p[1] < 20 {
                    r += p[0] as f32;
                    nr += 1;
                } else if p[1] > 40 && p[0] < 20 {
                    g += p[1] as f32;
                    ng += 1;
                }
            }
        }
        assert!(nr > 200 && ng > 200, "{tangents:?}: {nr} red and {ng} green pixels");
        (r / nr as f32, g / ng as f32)
    };
    let (left, right) = mean(&draw(true, &format!("mirror-{tangents:?}.glb")));
    let (flat_l, flat_r) = mean(&draw(false, &format!("flat-{tangents:?}.glb")));
    assert!((flat_l - flat_r).abs() < 1.5, "{flat_l} {flat_r}");
    (left, right, flat_l)
}

/// The lit side is the same on both halves, and it is the side the map tilts toward.
fn mirror_holds(left: f32, right: f32, flat: f32) -> bool {
    (left - right).abs() < 2.0 && left > flat + 15.0 && right > flat + 15.0
}

#[test]
fn mirrored_uvs_keep_the_normal_map_lit_side() {
    let Some(renderer) = renderer("mirrored_uvs_keep_the_normal_map_lit_side") else { return };
    let d = dir("mirror");
    for t in [Tangents::Computed, Tangents::Given, Tangents::NegatedW, Tangents::NegatedMirroredW] {
        let (l, r, flat) = mirrored_levels(&renderer, &d, t);
        eprintln!("{t:?}: left {l:.1}, right {r:.1}, without the map {flat:.1}");
        let ok = matches!(t, Tangents::Computed | Tangents::Given);
        assert_eq!(mirror_holds(l, r, flat), ok, "{t:?}: left {l}, right {r}, flat {flat}");
    }
}

#[test]
fn model_meshes_are_the_renderers_gltf_meshes() {
    let d = dir("same-mesh");
    let (a, b) = (half(-1.0, false), half(0.0, true));
    let (ta, tb) = (vec![[1.0, 0.0, 0.0, 1.0]; 4], vec![[-1.0, 0.0, 0.0, -1.0]; 4]);
    for given in [false, true] {
        let spec = |m, t| PrimitiveSpec { tangents: given.then_some(t), ..PrimitiveSpec::new(m) };
        let path = d.join(format!("m-{given}.glb"));
        let mut f = GltfFile::from_primitives(&[spec(&a, &ta[..]), spec(&b, &tb[..])]);
        // No material: the loader's UV set and tangent rule alone.
        f.set_material(0, 0, None);
        f.set_material(0, 1, None);
        f.write(&path).unwrap();
        let model = Model::load(&path).unwrap();
        for part in &model.parts {
            let want = relief_render::DrawMesh::from_gltf(&path, part.mesh_index, part.primitive).unwrap();
            assert_eq!(part.mesh, want, "given tangents: {given}");
        }
    }
}

/// A square with UVs 0..1 and material `m` using texture 0 as its base colour, `transform` on it.
fn transformed_square(d: &std::path::Path, name: &str, transform: Option<&str>, texels: Vec<[u8; 4]>, uvs: bool) -> PathBuf {
    let sq = quad(0.0);
    let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, uvs, ..PrimitiveSpec::new(&sq) }]);
    let width = texels.len() as u32;
    f.add_texture(ImageSource::Embedded { width, height: 1, texels }, Some((json::texture::WrappingMode::ClampToEdge, json::texture::WrappingMode::ClampToEdge)))
        .unwrap();
    let mut p = pbr([1.0; 4], Some(0));
    if let (Some(t), Some(info)) = (transform, p.base_color_texture.as_mut()) {
        info.extensions = Some(json::extensions::texture::Info {
            texture_transform: Some(json::deserialize::from_str(t).unwrap()),
            others: Default::default(),
        });
    }
    let k = f.add_material(named("moved", p));
    f.set_material(0, 0, Some(k));
    f.json_mut().extensions_used = vec!["KHR_texture_transform".into()];
    let path = d.join(name);
    f.write(&path).unwrap();
    path
}

#[test]
fn a_texture_transform_moves_the_uvs_as_the_extension_says() {
    let d = dir("transform-uvs");
    let t = r#"{"offset":[0.5,0.25],"rotation":0.4,"scale":[0.5,2.0]}"#;
    let plain = Model::load(&transformed_square(&d, "plain.glb", None, vec![[255; 4]], true)).unwrap();
    let moved = Model::load(&transformed_square(&d, "moved.glb", Some(t), vec![[255; 4]], true)).unwrap();
    assert!(moved.unsupported_extensions.is_empty(), "{:?}", moved.unsupported_extensions);
    let (s, c) = 0.4f32.sin_cos();
    // The mesh keeps the file's UVs (so its tangents stay the file's); the base colour's texture
    // slot moves them, as the extension says.
    let slot = moved.parts[0].material.slots.base_color;
    for (p, m) in plain.parts[0].mesh.vertices().iter().zip(moved.parts[0].mesh.vertices()) {
        assert_eq!(p.position, m.position);
        assert_eq!(p.uv, m.uv);
        // In glTF's UVs (v down): scale, rotate by the extension's matrix, offset.
        let (x, y) = (p.uv[0] * 0.5, (1.0 - p.uv[1]) * 2.0);
        let want = [c * x + s * y + 0.5, 1.0 - (-s * x + c * y + 0.25)];
        let got = relief_render::twin::slot_uv(&slot, glam::Vec2::from(m.uv), glam::Vec2::ZERO);
        assert!((got.x - want[0]).abs() < 1e-5 && (got.y - want[1]).abs() < 1e-5, "{got} vs {want:?}");
    }
    assert!(moved.notes.iter().all(|n| !n.contains("texture_transform")), "{:?}", moved.notes);
}

#[test]
fn a_primitive_without_uvs_is_drawn_untextured() {
    let d = dir("no-uvs");
    let model = Model::load(&transformed_square(&d, "bare.glb", None, vec![[255, 0, 0, 255]], false)).unwrap();
    assert_eq!(model.parts.len(), 1);
    assert!(model.parts[0].material.albedo_map.is_none());
    assert!(model.notes.iter().any(|n| n.contains("no texture coordinates")), "{:?}", model.notes);
}

#[test]
fn a_texture_transform_picks_the_part_of_the_texture_it_names() {
    let Some(renderer) = renderer("a_texture_transform_picks_the_part_of_the_texture_it_names") else { return };
    let d = dir("transform-gpu");
    // Red on the left half of the image, blue on the right; the transform maps the square's UVs
    // onto the right half (u' = 0.5 u + 0.5), so the square shows (almost) only blue.
    let texels = vec![[255, 0, 0, 255], [255, 0, 0, 255], [0, 0, 255, 255], [0, 0, 255, 255]];
    // (red-dominant, blue-dominant) pixel counts.
    let draw = |name: &str, t: Option<&str>| {
        let model = Model::load(&transformed_square(&d, name, t, texels.clone(), true)).unwrap();
        let img = model.render(&renderer, 96, 64).unwrap();
        let px: Vec<[u8; 4]> = (0..96 * 64).map(|k| img.pixel(k % 96, k / 96)).collect();
        let red = px.iter().filter(|p| p[0] > 60 && u32::from(p[0]) > 2 * u32::from(p[2])).count();
        let blue = px.iter().filter(|p| p[2] > 60 && u32::from(p[2]) > 2 * u32::from(p[0])).count();
        (red, blue)
    };
    let plain = draw("plain.glb", None);
    let moved = draw("moved.glb", Some(r#"{"offset":[0.5,0.0],"scale":[0.5,1.0]}"#));
    eprintln!("(red, blue) pixels: without the transform {plain:?}, with it {moved:?}");
    assert!(plain.0 > 200 && plain.1 > 200, "{plain:?}");
    assert!(moved.0 * 20 < moved.1 && moved.1 > plain.1 + plain.0 / 2, "{moved:?}");
}

#[test]
fn a_line_primitive_is_skipped_and_said() {
    let d = dir("lines");
    let path = d.join("m.glb");
    let mut f = two_quads(named("a", pbr([1.0; 4], None)), named("b", pbr([1.0; 4], None)), vec![]);
    f.json_mut().meshes[0].primitives[1].mode = json::validation::Checked::Valid(json::mesh::Mode::Lines);
    f.write(&path).unwrap();
    let model = Model::load(&path).unwrap();
    assert_eq!(model.parts.len(), 1);
    assert!(model.notes.iter().any(|n| n.contains("primitive 1: points or lines")), "{:?}", model.notes);
    // Only lines: nothing to draw is an error naming the file.
    f.json_mut().meshes[0].primitives[0].mode = json::validation::Checked::Valid(json::mesh::Mode::Lines);
    f.write(&path).unwrap();
    let e = Model::load(&path).unwrap_err();
    assert!(error_chain(&e).contains("m.glb") && error_chain(&e).contains("no triangles"), "{}", error_chain(&e));
    assert!(Scene::from_gltf(&path).is_err());
}

#[test]
fn the_top_of_the_image_shows_at_the_top_of_the_model() {
    let Some(renderer) = renderer("the_top_of_the_image_shows_at_the_top_of_the_model") else { return };
    let d = dir("upright");
    // Written by relief-io's raster writer (not the glTF builder): the file's top row is red,
    // its bottom row blue. glTF puts the image's top-left at UV (0, 0), the quad's top edge.
    let mut r = relief_io::Raster::new(1, 2, 3).unwrap();
    r.data = vec![0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
    relief_io::write_raster(&d.join("upright.png"), &r, relief_io::Encoding::U8).unwrap();
    let sq = quad(0.0);
    let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&sq) }]);
    let t = f.add_texture(ImageSource::Uri("upright.png".into()), None).unwrap();
    let k = f.add_material(named("upright", pbr([1.0; 4], Some(t))));
    f.set_material(0, 0, Some(k));
    f.write(&d.join("m.gltf")).unwrap();
    let img = Model::load(&d.join("m.gltf")).unwrap().render(&renderer, 64, 64).unwrap();
    let (mut red, mut blue) = ((0.0, 0), (0.0, 0));
    for y in 0..64 {
        for x in 0..64 {
            let p = img.pixel(x, y);
            if p[0] > 60 && u32::from(p[0]) > 2 * u32::from(p[2]) {
                red = (red.0 + y as f32, red.1 + 1);
            } else if p[2] > 60 && u32::from(p[2]) > 2 * u32::from(p[0]) {
                blue = (blue.0 + y as f32, blue.1 + 1);
            }
        }
    }
    assert!(red.1 > 100 && blue.1 > 100, "{red:?} {blue:?}");
    let (ry, by) = (red.0 / red.1 as f32, blue.0 / blue.1 as f32);
    // Picture rows grow downwards: red (the image's top) sits above blue.
    assert!(ry + 5.0 < by, "red at row {ry}, blue at row {by}");
}

/// A unit quad facing +Z, corners (0,0) (1,0) (0,1) (1,1) in that order, as a `.gltf` with an
/// external buffer, drawn in glTF `mode` (4 list, 5 strip, 6 fan) with `indices`.
fn quad_in_mode(d: &std::path::Path, name: &str, mode: u32, indices: &[u32]) -> std::path::PathBuf {
    let pos = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
    let mut bin: Vec<u8> = pos.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
    bin.extend([[0.0f32, 0.0, 1.0]; 4].iter().flatten().flat_map(|v| v.to_le_bytes()));
    // glTF UVs, v down the image.
    bin.extend([[0.0f32, 1.0], [1.0, 1.0], [0.0, 0.0], [1.0, 0.0]].iter().flatten().flat_map(|v| v.to_le_bytes()));
    let ix = bin.len();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    std::fs::write(d.join(format!("{name}.bin")), &bin).unwrap();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.9,0.5,0.2,1],"metallicFactor":0}}}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3,"material":0,"mode":{mode}}}]}}],
"buffers":[{{"byteLength":{},"uri":"{name}.bin"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":48}},{{"buffer":0,"byteOffset":96,"byteLength":32}},{{"buffer":0,"byteOffset":{ix},"byteLength":{}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},{{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"}},
{{"bufferView":2,"componentType":5126,"count":4,"type":"VEC2"}},{{"bufferView":3,"componentType":5125,"count":{},"type":"SCALAR"}}]}}"#,
        bin.len(),
        indices.len() * 4,
        indices.len()
    );
    let path = d.join(format!("{name}.gltf"));
    std::fs::write(&path, json).unwrap();
    path
}

#[test]
fn triangle_strips_and_fans_draw_as_the_lists_they_stand_for() {
    let Some(renderer) = renderer("triangle_strips_and_fans_draw_as_the_lists_they_stand_for") else { return };
    let d = dir("strips");
    let draw = |name: &str, mode: u32, indices: &[u32]| {
        let model = Model::load(&quad_in_mode(&d, name, mode, indices)).unwrap();
        assert!(model.notes.is_empty(), "{name}: {:?}", model.notes);
        model.render(&renderer, 64, 64).unwrap()
    };
    // The same two counter-clockwise triangles: listed, as a strip (its second triangle's
    // winding restored by glTF's rule) and as a fan around corner 0.
    let list = draw("list", 4, &[0, 1, 2, 1, 3, 2]);
    let strip = draw("strip", 5, &[0, 1, 2, 3]);
    let fan = draw("fan", 6, &[0, 1, 3, 2]);
    let bg = list.pixel(0, 0);
    let covered = |img: &relief_render::RgbaImage| (0..64 * 64).filter(|&k| img.pixel(k % 64, k / 64) != bg).count();
    let n = covered(&list);
    assert!(n > 400, "the quad covers {n} pixels");
    for (what, img) in [("strip", &strip), ("fan", &fan)] {
        assert_eq!(covered(img), n, "{what}: every pixel of the quad, both triangles facing the eye");
        let worst = (0..64 * 64).map(|k| (0..3).map(|c| i32::from(img.pixel(k % 64, k / 64)[c]).abs_diff(i32::from(list.pixel(k % 64, k / 64)[c]))).max().unwrap()).max().unwrap();
        assert!(worst <= 2, "{what}: {worst} codes from the list");
    }
    // The strip's odd triangle taken as written, (v1, v2, v3), faces away and is culled.
    let naive = draw("naive", 4, &[0, 1, 2, 1, 2, 3]);
    assert!(covered(&naive) < n * 3 / 4, "{} of {n}", covered(&naive));
}
