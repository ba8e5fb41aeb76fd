//! `export_with(.., gltf)`'s `model.glb`: it reads back with relief-io (the material's textures,
//! factors and extras, the mesh's MikkTSpace tangents, glTF's UV origin), passes a structural
//! check of the rules glTF's validator applies that are cheap to apply here, and opens in relief
//! (`Model::load`) with the look of the scene it was baked from: the same synced normal at every
//! pixel (the frame probe, which does not depend on the BRDF) and, shaded with the model's own
//! material, a FLIP-close picture. The GPU tests are skipped, with a message, without an adapter
//! (a failure under `RELIEF_REQUIRE_GPU=1`).

use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_io::gltf::{GltfFile, json};
use relief_io::{Limits, read_raster};
use relief_render::Renderer;
use relief_scene::export::{GLB, roughness_from_shininess};
use relief_scene::{Cache, ExportOptions, Manifest, Model, Plan, Purpose, Scene, SceneError, StageBakers, execute, export_with};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-export-gltf-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A scene file's text: `mesh` a primitive, bricks of more rows than columns (so that a flip of
/// u or v shows), `extra` appended.
fn scene_text(mesh: &str, technique: &str, material: &str, extra: &str) -> String {
    format!(
        "[mesh]\nprimitive = \"{mesh}\"\n[material]\namplitude = 0.05\n{material}\n[material.procedural]\nsize = 32\n\
         bricks = {{ columns = 2, rows = 3 }}\n[technique]\nname = \"{technique}\"\n{extra}"
    )
}

/// A 4x2 sRGB picture, every texel different, written as a PNG beside the scene.
fn albedo_png(d: &Path) -> PathBuf {
    let path = d.join("albedo.png");
    let texels: Vec<f32> = (0..8).flat_map(|k| [k as f32 / 7.0, 1.0 - k as f32 / 7.0, if k % 2 == 0 { 0.2 } else { 0.9 }]).collect();
    let r = relief_io::Raster::from_data(4, 2, 3, texels).unwrap();
    relief_io::write_raster(&path, &r, relief_io::Encoding::U8).unwrap();
    path
}

fn export(d: &Path, text: &str, options: ExportOptions) -> Result<(Scene, Manifest, PathBuf), SceneError> {
    let scene = Scene::from_toml(text, &d.join("scene.toml")).unwrap();
    let cache = Cache::new(d.join("cache"));
    let plan = Plan::new(&scene, &cache, Purpose::Export).unwrap();
    let baked = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
    let out = d.join("out");
    let manifest = export_with(&scene, &plan, 0, &baked, &out, options)?;
    Ok((scene, manifest, out))
}

const GLTF: ExportOptions = ExportOptions { y_down: false, gltf: true };

/// A GLB split into its JSON and its BIN chunk, the container's own rules checked: magic,
/// version 2, the declared length the file's, chunks 4-byte aligned, JSON then BIN.
fn glb_chunks(bytes: &[u8]) -> (json::Value, Vec<u8>) {
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(u32_at(4), 2, "GLB version");
    assert_eq!(u32_at(8), bytes.len(), "the header's length is the file's");
    let json_len = u32_at(12);
    assert_eq!(u32_at(16), 0x4E4F_534A, "the first chunk is JSON");
    assert_eq!(json_len % 4, 0);
    let doc: json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let b = 20 + json_len;
    let bin_len = u32_at(b);
    assert_eq!(u32_at(b + 4), 0x004E_4942, "the second chunk is BIN");
    assert_eq!(bin_len % 4, 0);
    assert_eq!(b + 8 + bin_len, bytes.len(), "nothing after the BIN chunk");
    (doc, bytes[b + 8..].to_vec())
}

fn num(v: &json::Value, key: &str) -> usize {
    v.get(key).and_then(json::Value::as_u64).unwrap_or(0) as usize
}

/// Accessor `a`'s elements as f64s (float and unsigned integer components), checked to lie in
/// its view and its view in the buffer.
fn accessor(doc: &json::Value, bin: &[u8], a: usize) -> Vec<Vec<f64>> {
    let acc = &doc["accessors"][a];
    let view = &doc["bufferViews"][num(acc, "bufferView")];
    let comp = acc["componentType"].as_u64().unwrap();
    let size = match comp {
        5126 | 5125 => 4,
        5123 => 2,
        5121 => 1,
        c => panic!("accessor {a}: component type {c}"),
    };
    let n = match acc["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        t => panic!("accessor {a}: type {t}"),
    };
    let (view_off, view_len) = (num(view, "byteOffset"), num(view, "byteLength"));
    let stride = view.get("byteStride").map_or(size * n, |s| s.as_u64().unwrap() as usize);
    if view.get("byteStride").is_some() {
        assert!(stride.is_multiple_of(4) && (4..=252).contains(&stride), "accessor {a}: byteStride {stride}");
    }
    let off = num(acc, "byteOffset");
    let count = num(acc, "count");
    assert!(count > 0, "accessor {a}: count 0");
    assert_eq!(off % size, 0, "accessor {a}: byteOffset not a multiple of the component size");
    assert_eq!((view_off + off) % size, 0, "accessor {a}: not aligned in the buffer");
    assert!(off + stride * (count - 1) + size * n <= view_len, "accessor {a}: past its view");
    assert!(view_off + view_len <= bin.len(), "accessor {a}'s view: past the buffer");
    (0..count)
        .map(|k| {
            (0..n)
                .map(|c| {
                    let o = view_off + off + k * stride + c * size;
                    let b = &bin[o..o + size];
                    match comp {
                        5126 => f64::from(f32::from_le_bytes(b.try_into().unwrap())),
                        5125 => f64::from(u32::from_le_bytes(b.try_into().unwrap())),
                        5123 => f64::from(u16::from_le_bytes(b.try_into().unwrap())),
                        _ => f64::from(b[0]),
                    }
                })
                .collect()
        })
        .collect()
}

/// The rules of the Khronos glTF validator that are cheap to check here, on a GLB: the gltf
/// crate's own validation (schema, every index in range), the container's rules, every buffer
/// view inside the buffer and the buffer inside the BIN chunk (at most 3 bytes of padding), every
/// accessor aligned and inside its view, `POSITION`'s `min`/`max` present and equal to the data's,
/// one count for all of a primitive's attributes, indices unsigned, below that count and in an
/// unstrided element-array view, `NORMAL` and `TANGENT.xyz` of unit length, `TANGENT.w` ±1,
/// every value finite, every embedded image a PNG named `image/png`. Returns the JSON and BIN.
fn check_structure(path: &Path) -> (json::Value, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    GltfFile::from_slice(&bytes, path.parent()).expect("the gltf crate validates it");
    let (doc, bin) = glb_chunks(&bytes);
    assert_eq!(doc["asset"]["version"], "2.0");
    let buffers = doc["buffers"].as_array().unwrap();
    assert_eq!(buffers.len(), 1);
    let declared = num(&buffers[0], "byteLength");
    assert!(declared <= bin.len() && bin.len() - declared < 4, "buffer {declared} bytes, BIN chunk {}", bin.len());
    assert!(buffers[0].get("uri").is_none(), "a GLB's buffer 0 is its BIN chunk");
    for (i, v) in doc["bufferViews"].as_array().unwrap().iter().enumerate() {
        assert!(num(v, "byteOffset") + num(v, "byteLength") <= declared, "view {i} past the buffer");
    }
    for mesh in doc["meshes"].as_array().unwrap() {
        for prim in mesh["primitives"].as_array().unwrap() {
            let attrs = prim["attributes"].as_object().unwrap();
            let data = |name: &str| accessor(&doc, &bin, attrs[name].as_u64().unwrap() as usize);
            let positions = data("POSITION");
            let count = positions.len();
            let acc = &doc["accessors"][attrs["POSITION"].as_u64().unwrap() as usize];
            for k in 0..3 {
                let lo = positions.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
                let hi = positions.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
                // Written from f32s, so the JSON's numbers are those f32s exactly.
                assert_eq!(acc["min"][k].as_f64().unwrap() as f32, lo as f32, "POSITION min");
                assert_eq!(acc["max"][k].as_f64().unwrap() as f32, hi as f32, "POSITION max");
            }
            for name in attrs.keys() {
                let d = data(name);
                assert_eq!(d.len(), count, "{name}: its count differs from POSITION's");
                assert!(d.iter().flatten().all(|x| x.is_finite()), "{name}: not finite");
                if name == "NORMAL" || name == "TANGENT" {
                    for e in &d {
                        let len = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
                        assert!((len - 1.0).abs() < 1e-4, "{name}: length {len}");
                        if name == "TANGENT" {
                            assert!(e[3] == 1.0 || e[3] == -1.0, "TANGENT.w {}", e[3]);
                        }
                    }
                }
            }
            let ia = prim["indices"].as_u64().expect("indexed") as usize;
            let iacc = &doc["accessors"][ia];
            assert!([5121, 5123, 5125].contains(&iacc["componentType"].as_u64().unwrap()));
            let iview = &doc["bufferViews"][num(iacc, "bufferView")];
            assert!(iview.get("byteStride").is_none());
            assert_eq!(iview["target"], 34963);
            let indices = accessor(&doc, &bin, ia);
            assert_eq!(indices.len() % 3, 0);
            assert!(indices.iter().all(|i| (i[0] as usize) < count), "an index past the vertices");
        }
    }
    for img in doc["images"].as_array().unwrap() {
        let v = &doc["bufferViews"][num(img, "bufferView")];
        assert_eq!(img["mimeType"], "image/png");
        let start = num(v, "byteOffset");
        assert_eq!(&bin[start..start + 8], b"\x89PNG\r\n\x1a\n");
    }
    (doc, bin)
}

/// The PNG chunk types of a file: a normal texture must carry no colour-space chunk that would
/// make a reader decode it as sRGB.
fn png_chunks(bytes: &[u8]) -> Vec<String> {
    let mut out = Vec::new();
    let mut o = 8;
    while o + 8 <= bytes.len() {
        let len = u32::from_be_bytes(bytes[o..o + 4].try_into().unwrap()) as usize;
        out.push(String::from_utf8_lossy(&bytes[o + 4..o + 8]).into_owned());
        o += 12 + len;
    }
    out
}

/// 8-bit texels of an image file as relief-io reads it (row 0 at v = 0), alpha 255 where absent.
fn file_texels(path: &Path) -> Vec<[u8; 4]> {
    let r = read_raster(path, &Limits::default()).unwrap();
    let b = |x: f32| (x * 255.0).round() as u8;
    r.data.chunks_exact(usize::from(r.channels)).map(|t| [b(t[0]), b(t[1]), b(t[2]), t.get(3).map_or(255, |a| b(*a))]).collect()
}

#[test]
fn the_glb_reads_back_with_its_material_tangents_and_extras() {
    let d = dir("readback");
    albedo_png(&d);
    let text = scene_text("sphere", "pom", "albedo_texture = \"albedo.png\"\nshininess = 32.0", "[shadows]\nkind = \"horizon\"\ndirections = 8\n");
    let (scene, manifest, out) = export(&d, &text, GLTF).unwrap();
    let path = out.join(GLB);
    assert_eq!(manifest.gltf.as_deref(), Some(GLB));
    assert_eq!(Manifest::read(&out.join("manifest.json")).unwrap(), manifest);
    let (doc, bin) = check_structure(&path);

    let file = GltfFile::read(&path).unwrap();
    assert_eq!(file.json().meshes.len(), 1);
    let g = file.primitive_material(0, 0).unwrap();
    assert_eq!(g.name.as_deref(), Some("relief"));
    // A textured albedo: factor 1, the texels relief draws (the scene's PNG, sRGB bytes as stored).
    assert_eq!(g.base_color_factor, [1.0; 4]);
    let base = g.base_color_texture.as_ref().expect("baseColorTexture");
    let base_img = file.texture_image(&g, base, Some(&out), &Limits::default()).unwrap();
    assert_eq!((base_img.width, base_img.height), (4, 2));
    assert_eq!(base_img.texels, file_texels(&d.join("albedo.png")));
    // The normal texture: normal.png's own texels (+Y), embedded, no colour-space chunk.
    let normal = g.normal_texture.as_ref().expect("normalTexture");
    assert_eq!(g.normal_scale, 1.0);
    let normal_img = file.texture_image(&g, normal, Some(&out), &Limits::default()).unwrap();
    assert_eq!(normal_img.texels, file_texels(&out.join("normal.png")));
    for png in [std::fs::read(out.join("normal.png")).unwrap(), {
        let view = &doc["bufferViews"][num(&doc["images"][normal.image], "bufferView")];
        bin[num(view, "byteOffset")..num(view, "byteOffset") + num(view, "byteLength")].to_vec()
    }] {
        let chunks = png_chunks(&png);
        assert!(chunks.contains(&"IHDR".to_string()) && chunks.contains(&"IEND".to_string()), "{chunks:?}");
        assert!(!chunks.iter().any(|c| ["sRGB", "gAMA", "iCCP", "cHRM"].contains(&c.as_str())), "{chunks:?}");
    }
    // Wrap edge rule: repeat both ways.
    assert_eq!((normal.sampler.wrap_s, normal.sampler.wrap_t), (relief_field::Edge::Wrap, relief_field::Edge::Wrap));
    // Metallic 0; roughness from the exponent 32: (2 / 34)^(1/4).
    assert_eq!(g.metallic_factor, 0.0);
    assert_eq!(g.roughness_factor, roughness_from_shininess(32.0));
    assert!((g.roughness_factor - 0.49248).abs() < 1e-4, "{}", g.roughness_factor);

    // The extras are the manifest's own entries and conventions, every file beside the glb.
    let raw = file.json().materials[0].extras.as_ref().expect("extras");
    let extras: json::Value = serde_json::from_str(raw.get()).unwrap();
    let relief = &extras["relief"];
    assert_eq!(relief["files"], as_value(&manifest.files));
    assert_eq!(relief["conventions"], as_value(&manifest.conventions));
    assert_eq!(relief["render"], as_value(&manifest.render));
    assert_eq!(relief["technique"], "pom");
    // The keys relief reads back for parallax (the height file, its amplitude, heights not depth).
    assert_eq!(relief["height_map"], "height.png");
    assert_eq!(relief["amplitude"], 0.05);
    assert_eq!(relief["depth"], false);
    assert_eq!(relief["manifest"], "manifest.json");
    assert_eq!(relief["blinn_phong"]["shininess"], 32.0);
    let listed: Vec<&str> = relief["files"].as_array().unwrap().iter().map(|f| f["file"].as_str().unwrap()).collect();
    assert_eq!(listed, ["height.png", "normal.png", "horizon_0.png", "horizon_1.png", "ao.png"]);
    for f in relief["files"].as_array().unwrap() {
        assert!(path.parent().unwrap().join(f["file"].as_str().unwrap()).is_file(), "{f}");
        assert!(["png-unorm8", "png-unorm16", "exr-f32"].contains(&f["encoding"].as_str().unwrap()), "{f}");
    }

    // TANGENT is there and is MikkTSpace's for the mesh as read back (per face corner).
    let (mesh, _) = file.primitive_mesh(0, 0).unwrap();
    let tangents = file.primitive_tangents(0, 0).unwrap().expect("TANGENT");
    assert_eq!(tangents.len(), mesh.positions.len());
    let mikk = relief_tangent::generate(&mesh, relief_tangent::Method::MikkTSpace).unwrap();
    let mut worst = 0.0f32;
    for (corner, &v) in mikk.corners.iter().zip(&mesh.indices) {
        let t = tangents[v as usize];
        assert_eq!(t[3], corner[3], "w at vertex {v}");
        worst = worst.max((Vec3::from_slice(&t[..3]) - Vec3::from_slice(&corner[..3])).length());
    }
    assert!(worst < 1e-4, "TANGENT differs from MikkTSpace's by {worst}");

    // UVs: the file stores glTF's v = 1 - v of the mesh relief draws; relief-io reads relief's v.
    let drawn = relief_scene::render::meshes(&scene).unwrap();
    let (draw, _) = &drawn[0];
    let prim = &doc["meshes"][0]["primitives"][0];
    let stored = accessor(&doc, &bin, prim["attributes"]["TEXCOORD_0"].as_u64().unwrap() as usize);
    assert_eq!(stored.len(), draw.vertices().len());
    for ((s, v), m) in stored.iter().zip(draw.vertices()).zip(&mesh.uvs) {
        assert_eq!(s[0] as f32, v.uv[0]);
        assert!((s[1] as f32 - (1.0 - v.uv[1])).abs() < 1e-6, "{s:?} vs {:?}", v.uv);
        assert!((m[1] - v.uv[1]).abs() < 1e-6 && m[0] == v.uv[0]);
    }
}

/// `x` as JSON through its text, as the export serialises it, so that f32s compare as the
/// manifest writes them.
fn as_value<T: serde::Serialize>(x: &T) -> json::Value {
    serde_json::from_str(&serde_json::to_string(x).unwrap()).unwrap()
}

#[test]
fn a_plane_glb_is_in_world_space_and_a_y_down_export_still_embeds_y_up() {
    let d = dir("plane");
    let text = scene_text("plane", "normal", "albedo = [0.6, 0.4, 0.2]\nedge = \"clamp\"\nshininess = 8.0", "");
    let (_, up, out) = export(&d, &text, GLTF).unwrap();
    let (doc, bin) = check_structure(&out.join(GLB));
    let file = GltfFile::read(&out.join(GLB)).unwrap();
    let g = file.primitive_material(0, 0).unwrap();
    assert_eq!(g.base_color_factor, [0.6, 0.4, 0.2, 1.0]);
    assert!(g.base_color_texture.is_none());
    assert_eq!(g.roughness_factor, roughness_from_shininess(8.0));
    let normal = g.normal_texture.clone().unwrap();
    assert_eq!(normal.sampler.wrap_s, relief_field::Edge::Clamp);
    let up_texels = file.texture_image(&g, &normal, None, &Limits::default()).unwrap().texels;
    assert_eq!(up.files.iter().map(|f| f.file.as_str()).collect::<Vec<_>>(), ["normal.png"]);
    let raw = file.json().materials[0].extras.as_ref().unwrap().get().to_string();
    let extras: json::Value = serde_json::from_str(&raw).unwrap();
    assert!(extras["relief"].get("height_map").is_none(), "technique normal exports no height file");
    // The scene's plane is a unit square in xz facing +y (the node transform is applied).
    let prim = &doc["meshes"][0]["primitives"][0];
    let attr = |n: &str| accessor(&doc, &bin, prim["attributes"][n].as_u64().unwrap() as usize);
    for p in attr("POSITION") {
        assert!(p[1].abs() < 1e-6 && (p[0].abs() - 0.5).abs() < 1e-6 && (p[2].abs() - 0.5).abs() < 1e-6, "{p:?}");
    }
    assert!(attr("NORMAL").iter().all(|n| (n[1] - 1.0).abs() < 1e-6));
    // u along +x, v (relief's, up the image) along -z: the tangent is +x, and w = +1.
    assert!(attr("TANGENT").iter().all(|t| (t[0] - 1.0).abs() < 1e-6 && t[3] == 1.0));
    // Front faces: the triangles wind counter-clockwise seen from +y.
    let pos = attr("POSITION");
    let idx = accessor(&doc, &bin, prim["indices"].as_u64().unwrap() as usize);
    for tri in idx.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| Vec3::from_array(pos[tri[k][0] as usize].iter().map(|x| *x as f32).collect::<Vec<_>>().try_into().unwrap()));
        assert!((b - a).cross(c - a).y > 0.0);
    }

    let d2 = dir("plane-ydown");
    let (_, down, out2) = export(&d2, &text, ExportOptions { y_down: true, gltf: true }).unwrap();
    assert_eq!(down.conventions.normal_y, "Y-");
    check_structure(&out2.join(GLB));
    let file2 = GltfFile::read(&out2.join(GLB)).unwrap();
    let g2 = file2.primitive_material(0, 0).unwrap();
    let down_texels = file2.texture_image(&g2, g2.normal_texture.as_ref().unwrap(), None, &Limits::default()).unwrap().texels;
    assert_eq!(down_texels, up_texels, "glTF's normal texture is +Y whatever the map files are");
    assert_ne!(file_texels(&out2.join("normal.png")), up_texels, "the file beside it is Y-");
}

#[test]
fn a_scene_without_a_baked_normal_map_is_refused_with_nothing_written() {
    for (name, text) in [
        ("none", scene_text("plane", "none", "", "")),
        ("own-map", scene_text("plane", "normal", "normal_map = \"n.png\"", "")),
    ] {
        let d = dir(name);
        let r = relief_io::Raster::from_data(2, 2, 3, [0.5, 0.5, 1.0].repeat(4)).unwrap();
        relief_io::write_raster(&d.join("n.png"), &r, relief_io::Encoding::U8).unwrap();
        let err = export(&d, &text, GLTF).expect_err(name);
        let line = relief_scene::error_chain(&err);
        assert!(matches!(err, SceneError::Conflict { .. }), "{line}");
        assert!(line.contains("model.glb") && line.contains("normal map"), "{line}");
        assert!(!d.join("out").exists(), "{name}: the output folder was made");
        // Without --gltf the same scene exports as before.
        export(&d, &text, ExportOptions::default()).unwrap();
    }
}

use relief_testkit::renderer;

/// Angles in degrees between the synced normals of two frame probes where both are covered,
/// and how many pixels only one covers.
fn normal_angles(a: &relief_render::FrameImage, b: &relief_render::FrameImage) -> (Vec<f32>, usize) {
    let mut angles = Vec::new();
    let mut only_one = 0;
    for (x, y) in a.texels.iter().zip(&b.texels) {
        match (x.covered, y.covered) {
            (true, true) => angles.push(x.normal.normalize().dot(y.normal.normalize()).clamp(-1.0, 1.0).acos().to_degrees()),
            (false, false) => {}
            _ => only_one += 1,
        }
    }
    angles.sort_by(f32::total_cmp);
    (angles, only_one)
}

fn frame(renderer: &Renderer, camera: relief_render::Camera, lights: &relief_render::Lights, parts: &[(&relief_render::DrawMesh, &relief_render::Material, glam::Mat4)], size: u32) -> relief_render::FrameImage {
    let mut s = relief_render::Scene::new(camera, lights.clone());
    for (mesh, material, t) in parts {
        s.add(renderer.upload_mesh(mesh).unwrap(), renderer.upload_material(material).unwrap(), *t);
    }
    renderer.render_frame(&s, size, size).unwrap()
}

#[test]
fn a_glb_written_by_the_export_opens_in_relief_with_the_same_look() {
    let Some(renderer) = renderer("a_glb_written_by_the_export_opens_in_relief_with_the_same_look") else { return };
    const SIZE: u32 = 96;
    let d = dir("look");
    albedo_png(&d);
    let text = scene_text(
        "sphere",
        "normal",
        "albedo_texture = \"albedo.png\"",
        "[camera]\neye = [1.6, 1.2, 2.2]\ntarget = [0.0, 0.0, 0.0]\n",
    );
    let (scene, _, out) = export(&d, &text, GLTF).unwrap();
    // The scene drawn the normal way: its render plan, its baked (float) maps.
    let cache = Cache::new(d.join("cache"));
    let plan = Plan::new(&scene, &cache, Purpose::Render).unwrap();
    let baked = execute(&plan, &cache, &StageBakers, &mut |_, _| {}).unwrap();
    let prepared = relief_scene::render::prepare(&scene, &plan, 0, &baked).unwrap();
    // The glb as relief opens it, from the scene's camera and lights.
    let mut model = Model::load(&out.join(GLB)).unwrap();
    assert_eq!(model.parts.len(), 1);
    model.scene.camera = scene.camera;
    model.scene.lights = scene.lights.clone();
    let part = &model.parts[0];
    assert_eq!(part.material.technique, relief_render::Technique::Normal);
    assert_eq!(part.material.edge, scene.material.edge);
    assert_eq!(part.material.albedo, prepared.material.albedo);
    assert_eq!(
        part.material.albedo_map.as_ref().map(|c| c.texels().to_vec()),
        prepared.material.albedo_map.as_ref().map(|c| c.texels().to_vec())
    );

    // 1. The synced normal per pixel (mesh, tangents, UVs and normal map together; no BRDF).
    let reference: Vec<_> = prepared.meshes.iter().map(|(m, t)| (m, &prepared.material, *t)).collect();
    let want = frame(&renderer, scene.camera, &scene.lights, &reference, SIZE);
    let got = frame(&renderer, scene.camera, &scene.lights, &[(&part.mesh, &part.material, part.transform)], SIZE);
    let (angles, only_one) = normal_angles(&want, &got);
    let mean = angles.iter().sum::<f32>() / angles.len() as f32;
    let p99 = angles[angles.len() * 99 / 100];
    let max = *angles.last().unwrap();
    eprintln!("adapter: {:?}", renderer.adapter_info());
    eprintln!("synced normals: {} pixels, mean {mean:.3} deg, p99 {p99:.3} deg, max {max:.3} deg, {only_one} covered by one only", angles.len());
    assert!(angles.len() > (SIZE * SIZE / 4) as usize, "the sphere fills the picture: {}", angles.len());
    assert!(mean < 0.5 && p99 < 1.5 && max < 5.0, "mean {mean} p99 {p99} max {max}");
    assert!(only_one <= 8, "{only_one}");
    // The bound can fail: the same glb with its normal map's green negated (a Y- map read as +Y).
    let mut flipped = part.material.clone();
    let n = flipped.normal_map.take().unwrap();
    let y_down: Vec<Vec3> = n.as_slice().iter().map(|v| Vec3::new(v.x, -v.y, v.z)).collect();
    flipped.normal_map = Some(relief_normal::NormalMap::new(n.width(), n.height(), y_down).unwrap());
    let wrong = frame(&renderer, scene.camera, &scene.lights, &[(&part.mesh, &flipped, part.transform)], SIZE);
    let (bad, _) = normal_angles(&want, &wrong);
    let bad_mean = bad.iter().sum::<f32>() / bad.len() as f32;
    eprintln!("with the green channel negated: mean {bad_mean:.3} deg");
    assert!(bad_mean > 4.0 * 0.5, "a flipped map must break the bound: {bad_mean}");

    // 2. The pictures, shaded alike: the scene's meshes and baked maps drawn with the model's own
    //    material (its shading, factors and sampler, whatever the model path makes of a glTF
    //    material), against Model::render. What differs is only where the mesh and maps came from.
    let mut material = part.material.clone();
    material.normal_map = prepared.material.normal_map.clone();
    material.normal_mips = prepared.material.normal_mips.clone();
    material.albedo_map = prepared.material.albedo_map.clone();
    material.albedo = prepared.material.albedo;
    let scene_look = relief_scene::render::Prepared { material, ..prepared.clone() }.render(&renderer, SIZE, SIZE).unwrap();
    let glb_look = model.render(&renderer, SIZE, SIZE).unwrap();
    let mut flip = relief_testkit::Flip::compare(&scene_look, &glb_look).unwrap();
    let (fmean, f99) = (flip.mean(), flip.percentile(0.99));
    eprintln!("FLIP scene vs glb: mean {fmean:.4}, p99 {f99:.4}, max {:.4}", flip.max());
    // What differs is the normal map's 8-bit file against the bake's floats (with the glb's own
    // maps on both sides: mean 0.0000, p99 0.0004); 0.0086 and 0.036 measured on lavapipe and GL.
    assert!(fmean < 0.015 && f99 < 0.08, "FLIP mean {fmean} p99 {f99}");
    // For the record, not a bound: the scene's own shading against the model path's (equal while
    // both are Blinn-Phong with the scene's default exponent; glTF's BRDF shades otherwise).
    let own = prepared.render(&renderer, SIZE, SIZE).unwrap();
    eprintln!("FLIP scene's own shading vs glb: mean {:.4}", relief_testkit::Flip::compare(&own, &glb_look).unwrap().mean());
}
