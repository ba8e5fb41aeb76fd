//! `relief render model.glb`: a glTF model with no scene file, drawn with its own materials, as
//! the user runs it. Rendering tests are skipped, with a message, without a graphics adapter.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use relief_io::gltf::{GltfFile, ImageSource, PrimitiveSpec, json};
use relief_tangent::shapes;

fn relief(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().expect("relief runs")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-cli-model-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn material(name: &str, factor: [f32; 4], texture: Option<usize>) -> json::Material {
    json::Material {
        name: Some(name.into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(factor),
            base_color_texture: texture.map(|t| json::texture::Info {
                index: json::Index::new(t as u32),
                tex_coord: 0,
                extensions: None,
                extras: Default::default(),
            }),
            metallic_factor: json::material::StrengthFactor(0.0),
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Two unit quads facing +Z, side by side along x, with materials `left` and `right`.
fn two_quads(left: json::Material, right: json::Material, textures: Vec<ImageSource>) -> GltfFile {
    let quad = |dx: f32| {
        let mut m = shapes::plane(1, 1);
        m.positions.iter_mut().for_each(|p| p[0] += dx);
        m
    };
    let (a, b) = (quad(-0.6), quad(0.6));
    let spec = |m| PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(m) };
    let mut f = GltfFile::from_primitives(&[spec(&a), spec(&b)]);
    for t in textures {
        f.add_texture(t, None).unwrap();
    }
    let (l, r) = (f.add_material(left), f.add_material(right));
    f.set_material(0, 0, Some(l));
    f.set_material(0, 1, Some(r));
    f
}

/// Mean RGB (0..1) of the pixels in columns `xs` that differ from the corner (the background),
/// and how many there are.
fn mean_lit(r: &relief_io::Raster, xs: std::ops::Range<u32>) -> ([f32; 3], usize) {
    let bg = r.texel(0, 0).unwrap().to_vec();
    let (mut sum, mut n) = ([0.0f32; 3], 0);
    for j in 0..r.height {
        for i in xs.clone() {
            let t = r.texel(i, j).unwrap();
            if t != bg.as_slice() {
                (0..3).for_each(|c| sum[c] += t[c]);
                n += 1;
            }
        }
    }
    (sum.map(|v| v / n.max(1) as f32), n)
}

#[test]
fn render_draws_each_primitive_in_its_own_base_colour() {
    let d = dir("colours");
    let model = d.join("two.glb");
    // The right quad is white times an embedded blue texture; the left one red by its factor.
    let mut f = two_quads(
        material("red", [1.0, 0.0, 0.0, 1.0], None),
        material("blue", [1.0; 4], Some(0)),
        vec![ImageSource::Embedded { width: 2, height: 2, texels: vec![[0, 0, 255, 255]; 4] }],
    );
    f.json_mut().extensions_used = vec!["KHR_materials_sheen".into()];
    f.write(&model).unwrap();
    let out = d.join("out.png");
    let o = relief(&["render", s(&model), "-o", s(&out), "--size", "96x64"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    if !o.status.success() && stderr.contains("no graphics adapter") {
        relief_testkit::skip(&format!("SKIPPED render_draws_each_primitive_in_its_own_base_colour: {}", stderr.trim()));
        return;
    }
    assert!(o.status.success(), "{stderr}");
    // The unsupported extension is named once.
    assert_eq!(stderr.matches("KHR_materials_sheen").count(), 1, "{stderr}");
    let r = relief_io::read_raster(&out, &relief_io::Limits::default()).unwrap();
    assert_eq!((r.width, r.height), (96, 64));
    let (left, nl) = mean_lit(&r, 0..40);
    let (right, nr) = mean_lit(&r, 56..96);
    eprintln!("left {left:?} ({nl} px), right {right:?} ({nr} px)");
    assert!(nl > 100 && nr > 100, "{nl} {nr}");
    assert!(left[0] > 0.2 && left[0] > 4.0 * left[2] && left[0] > 4.0 * left[1], "left {left:?}");
    assert!(right[2] > 0.2 && right[2] > 4.0 * right[0] && right[2] > 4.0 * right[1], "right {right:?}");
}

#[test]
fn a_missing_texture_is_one_line_naming_file_and_material() {
    let d = dir("missing");
    let model = d.join("lost.gltf");
    two_quads(material("red", [1.0, 0.0, 0.0, 1.0], None), material("painted", [1.0; 4], Some(0)), vec![ImageSource::Uri("paint.png".into())])
        .write(&model)
        .unwrap();
    let out = d.join("out.png");
    let o = relief(&["render", s(&model), "-o", s(&out)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("lost.gltf") && stderr.contains("\"painted\"") && stderr.contains("paint.png"), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn a_tracing_technique_on_a_model_is_a_usage_error() {
    let d = dir("technique");
    let model = d.join("m.glb");
    two_quads(material("a", [1.0; 4], None), material("b", [1.0; 4], None), vec![]).write(&model).unwrap();
    let out = d.join("out.png");
    let o = relief(&["render", s(&model), "-o", s(&out), "--technique", "pom"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("height map") && stderr.contains("`normal`"), "{stderr}");
    assert!(!out.exists());
    // The model may not be overwritten by its own picture.
    let o = relief(&["render", s(&model), "-o", s(&model)]);
    assert!(!o.status.success());
    assert!(GltfFile::read(&model).is_ok());
}
