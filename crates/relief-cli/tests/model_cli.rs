//! `relief render model.glb`: a glTF model with no scene file, drawn with its own materials, as
//! the user runs it. Rendering tests are skipped, with a message, without a graphics adapter.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use relief_io::gltf::{GltfFile, ImageSource, PrimitiveSpec, json};
use relief_tangent::shapes;
use relief_testkit::gltf::two_quads;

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

/// One unit quad with material `wall`: a checker base colour and, with `normal`, a normal texture of
/// ridges along u (so its heights can be rebuilt).
fn wall(normal: bool) -> GltfFile {
    let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&shapes::plane(1, 1)) }]);
    // A 4x4 checker: parallax moves its edges.
    let checker = (0..16u32).map(|k| if (k % 4 + k / 4) % 2 == 0 { [230, 230, 230, 255] } else { [60, 60, 60, 255] }).collect();
    f.add_texture(ImageSource::Embedded { width: 4, height: 4, texels: checker }, None).unwrap();
    let mut m = material("wall", [1.0; 4], Some(0));
    if normal {
        // Slopes +-0.3 in u, alternating every 8 texels: a triangle wave of ridges.
        let texels = (0..32 * 32).map(|k| if (k % 32) / 8 % 2 == 0 { [166, 128, 244, 255] } else { [89, 128, 244, 255] }).collect();
        let t = f.add_texture(ImageSource::Embedded { width: 32, height: 32, texels }, None).unwrap();
        m.normal_texture = Some(json::material::NormalTexture {
            index: json::Index::new(t as u32),
            scale: 1.0,
            tex_coord: 0,
            extensions: None,
            extras: Default::default(),
        });
    }
    let k = f.add_material(m);
    f.set_material(0, 0, Some(k));
    f
}

#[test]
fn parallax_and_horizon_shadows_on_a_normal_mapped_model_bake_once() {
    let d = dir("pom");
    let model = d.join("wall.glb");
    wall(true).write(&model).unwrap();
    let cache = d.join("cache");
    let draw = |out: &Path, extra: &[&str]| {
        let mut a = vec!["render", s(&model), "-o", s(out), "--size", "64x64", "--cache", s(&cache)];
        a.extend_from_slice(extra);
        relief(&a)
    };
    let normal = d.join("normal.png");
    let o = draw(&normal, &["--technique", "normal"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    if !o.status.success() && stderr.contains("no graphics adapter") {
        relief_testkit::skip(&format!("SKIPPED parallax_and_horizon_shadows_on_a_normal_mapped_model_bake_once: {}", stderr.trim()));
        return;
    }
    assert!(o.status.success(), "{stderr}");
    let pom = d.join("pom.png");
    let o = draw(&pom, &["--technique", "pom", "--shadows", "horizon"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("`pom`") && stdout.contains("baked height field") && stdout.contains("horizon maps"), "{stdout}");
    // The same again: every bake from the cache.
    let o = draw(&d.join("again.png"), &["--technique", "pom", "--shadows", "horizon"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && stdout.contains("baked nothing"), "{stdout}");
    assert_eq!(std::fs::read(&pom).unwrap(), std::fs::read(d.join("again.png")).unwrap());
    // Parallax and shadows change the picture.
    let (a, b) = (
        relief_io::read_raster(&normal, &relief_io::Limits::default()).unwrap(),
        relief_io::read_raster(&pom, &relief_io::Limits::default()).unwrap(),
    );
    let changed = a.data.chunks(4).zip(b.data.chunks(4)).filter(|(x, y)| x.iter().zip(*y).any(|(p, q)| (p - q).abs() > 2.5 / 255.0)).count();
    let drawn = a.data.chunks(4).filter(|x| *x != &a.data[..4]).count();
    eprintln!("pom with horizon shadows changes {changed} of the model's {drawn} pixels");
    assert!(changed * 4 > drawn, "{changed} of {drawn}");
}

#[test]
fn height_map_flag_names_a_material_and_its_file() {
    let d = dir("height-flag");
    let model = d.join("plain.glb");
    wall(false).write(&model).unwrap();
    let out = d.join("out.png");
    let cache = d.join("cache");
    // A missing file: one line naming the file and the material, exit 1.
    let missing = d.join("gone.png");
    let flag = format!("wall={}", s(&missing));
    let o = relief(&["render", s(&model), "-o", s(&out), "--technique", "pom", "--height-map", &flag, "--cache", s(&cache)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("gone.png") && stderr.contains("\"wall\""), "{stderr}");
    // No such material, or no `=`: usage errors.
    let o = relief(&["render", s(&model), "-o", s(&out), "--height-map", "brick=h.png"]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let o = relief(&["render", s(&model), "-o", s(&out), "--height-map", "h.png"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
    // With the file there, pom draws (by name or by index).
    let png = relief_io::gltf::encode_png(2, 1, &[[0, 0, 0, 255], [255, 255, 255, 255]]).unwrap();
    std::fs::write(&missing, png).unwrap();
    for key in ["wall", "0"] {
        let flag = format!("{key}={}", s(&missing));
        let o = relief(&["render", s(&model), "-o", s(&out), "--size", "32x32", "--technique", "pom", "--height-map", &flag, "--cache", s(&cache)]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        if !o.status.success() && stderr.contains("no graphics adapter") {
            relief_testkit::skip(&format!("SKIPPED height_map_flag_names_a_material_and_its_file: {}", stderr.trim()));
            return;
        }
        assert!(o.status.success(), "{stderr}");
        assert!(String::from_utf8_lossy(&o.stdout).contains("`pom`"));
    }
}

#[test]
fn a_scene_with_materials_tables_draws_the_models_own_materials() {
    let d = dir("scene-materials");
    wall(false).write(&d.join("wall.glb")).unwrap();
    let png = relief_io::gltf::encode_png(2, 1, &[[0, 0, 0, 255], [255, 255, 255, 255]]).unwrap();
    std::fs::write(d.join("h.png"), png).unwrap();
    let scene = d.join("s.toml");
    let write = |tables: &str| {
        std::fs::write(&scene, format!("[mesh]\ngltf = \"wall.glb\"\n{tables}[technique]\nname = \"pom\"\n[output]\nsize = [48, 32]\n")).unwrap();
    };
    let out = d.join("out.png");
    let cache = d.join("cache");
    // Without [materials], `pom` needs the scene's [material] heights: refused as before.
    write("");
    let o = relief(&["render", s(&scene), "-o", s(&out), "--cache", s(&cache)]);
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
    // A table naming a material that is not in the file: a usage error naming both.
    write("[materials.brick]\nheight_map = \"h.png\"\n");
    let o = relief(&["render", s(&scene), "-o", s(&out), "--cache", s(&cache)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("\"brick\"") && stderr.contains("\"wall\""), "{stderr}");
    write("[materials.wall]\nheight_map = \"h.png\"\namplitude = 0.04\n");
    let o = relief(&["render", s(&scene), "-o", s(&out), "--cache", s(&cache)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    if !o.status.success() && stderr.contains("no graphics adapter") {
        relief_testkit::skip(&format!("SKIPPED a_scene_with_materials_tables_draws_the_models_own_materials: {}", stderr.trim()));
        return;
    }
    assert!(o.status.success(), "{stderr}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("48x32 `pom` 1 part(s)") && stdout.contains("baked height field"), "{stdout}");
    // The scene file and the height map are inputs: neither may be the output.
    for input in [&scene, &d.join("h.png")] {
        let o = relief(&["render", s(&scene), "-o", s(input), "--cache", s(&cache)]);
        assert!(!o.status.success());
    }
    assert!(std::fs::read_to_string(&scene).unwrap().contains("[materials.wall]"));
}
