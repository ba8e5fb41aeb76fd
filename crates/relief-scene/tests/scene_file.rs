//! The scene file: what it accepts, and the errors it gives (with line and column).

use std::path::{Path, PathBuf};

use relief_field::Edge;
use relief_field::procedural::Generator;
use relief_render::{Light, Technique};
use relief_scene::{Albedo, HeightSource, MeshSource, Primitive, Scene, SceneError, Shadows};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-scene-file-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn parse(dir: &Path, text: &str) -> Result<Scene, SceneError> {
    Scene::from_toml(text, &dir.join("scene.toml"))
}

/// (line, column, message) of an error that must carry a position.
fn position(e: &SceneError) -> (usize, usize, String) {
    match e {
        SceneError::Syntax { line, column, message, .. } | SceneError::Invalid { line, column, message, .. } => {
            (*line, *column, message.clone())
        }
        SceneError::MissingFile { line, column, .. } => (*line, *column, e.to_string()),
        other => panic!("expected an error with a position, got {other:?}"),
    }
}

const FULL: &str = r#"
[output]
size = [320, 200]

[camera]
eye = [0.0, 1.0, 2.0]
target = [0.0, 0.0, 0.0]
fov = 50

[mesh]
primitive = "plane"

[material]
albedo = [0.7, 0.3, 0.2]
amplitude = 0.04
edge = "clamp"

[material.procedural]
size = 64
bricks = { columns = 2, rows = 4, mortar = 0.2, seed = 5 }

[technique]
name = "pom"
min_steps = 4
max_steps = 16

[shadows]
kind = "horizon"
directions = 16
softness = 0.1

[[light]]
kind = "directional"
direction = [0.0, -1.0, 0.0]
intensity = 2.0

[[light]]
kind = "point"
position = [1.0, 2.0, 3.0]
color = [1.0, 0.5, 0.25]
"#;

#[test]
fn a_full_scene_reads_as_written() {
    let s = parse(&dir("full"), FULL).unwrap();
    assert_eq!(s.size, (320, 200));
    assert_eq!(s.camera.fov_y, 50f32.to_radians());
    assert_eq!(s.mesh, MeshSource::Primitive(Primitive::Plane));
    assert_eq!(s.material.albedo, Albedo::Color(glam::Vec3::new(0.7, 0.3, 0.2)));
    assert_eq!(s.material.amplitude, 0.04);
    assert_eq!(s.material.edge, Edge::Clamp);
    match &s.material.height {
        HeightSource::Procedural { generator: Generator::Bricks(b), size: 64 } => {
            assert_eq!((b.columns, b.rows, b.mortar, b.seed), (2, 4, 0.2, 5));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(s.technique, Technique::Occlusion);
    assert_eq!((s.params.min_steps, s.params.max_steps), (4, 16));
    assert_eq!(s.shadows, Shadows::Horizon { directions: 16, softness: 0.1, max_distance: None, azimuth_samples: 1 });
    assert_eq!(s.lights.lights.len(), 2);
    // The renderer's terms: towards the light, the intensity folded into the colour.
    assert_eq!(s.lights.lights[0], Light::Directional { towards: glam::Vec3::Y, color: glam::Vec3::splat(2.0) });
    assert!(matches!(s.lights.lights[1], Light::Point { .. }));
}

#[test]
fn an_empty_scene_is_the_smooth_sphere() {
    let s = parse(&dir("empty"), "").unwrap();
    assert_eq!(s.mesh, MeshSource::Primitive(Primitive::Sphere));
    assert_eq!(s.technique, Technique::None);
    assert_eq!(s.shadows, Shadows::None);
    assert_eq!(s.lights.lights.len(), 1);
}

#[test]
fn unknown_keys_are_refused_with_their_line_and_column() {
    let text = "[material]\namplitude = 0.1\n  ampltude = 0.2\n";
    let e = parse(&dir("unknown"), text).unwrap_err();
    let (line, column, message) = position(&e);
    assert_eq!((line, column), (3, 3), "{e}");
    assert!(message.contains("ampltude"), "{message}");
    assert!(e.to_string().starts_with(&format!("{}:3:3:", dir("unknown").join("scene.toml").display())), "{e}");

    let e = parse(&dir("unknown2"), "[lights]\nkind = \"point\"\n").unwrap_err();
    assert_eq!(position(&e).0, 1, "{e}");
    assert!(e.to_string().contains("lights"), "{e}");
}

#[test]
fn wrong_types_are_refused_with_their_line_and_column() {
    let e = parse(&dir("types"), "[output]\nsize = [64, \"tall\"]\n").unwrap_err();
    let (line, column, message) = position(&e);
    assert_eq!((line, column), (2, 13), "{e}");
    assert!(message.contains("string"), "{message}");
    let e = parse(&dir("types2"), "[material]\namplitude = \"big\"\n").unwrap_err();
    assert_eq!(position(&e).0, 2);
}

#[test]
fn bad_values_point_at_the_value() {
    for (text, line, column, needle) in [
        ("[technique]\nname = \"pom2\"\n", 2, 8, "`relaxed-cone`"),
        ("[technique]\nname = \"steep\"\nrefine_steps = 3\n", 3, 16, "reads only steps"),
        ("[technique]\nname = \"offset\"\nsteps = 3\n", 3, 9, "takes no step counts"),
        ("[technique]\nname = \"pom\"\nmin_steps = 40\nmax_steps = 10\n", 3, 13, "exceeds"),
        ("[material]\nheight_map = \"x.png\"\n[material.procedural]\nsize = 8\nwaves = {}\n", 3, 1, "not both"),
        ("[shadows]\nkind = \"horizon\"\ndirections = 6\n", 3, 14, "4, 8 or 16"),
        ("[material]\namplitude = -1\n", 2, 13, ">= 0"),
        ("[camera]\neye = [0, 0, 0]\n", 2, 7, "same point"),
        ("[camera]\nfov = 180\n", 2, 7, "(0, 180)"),
        ("[output]\nsize = [0, 10]\n", 2, 8, "1..=16384"),
        ("[[light]]\nkind = \"spot\"\n", 2, 8, "`directional`"),
        ("[[light]]\nkind = \"point\"\ndirection = [0, 1, 0]\n", 3, 13, "position"),
        ("[material.procedural]\nsize = 8\n", 1, 1, "exactly one generator"),
        ("[mesh]\nprimitive = \"teapot\"\n", 2, 13, "`sphere`"),
    ] {
        let e = parse(&dir("values"), text).unwrap_err();
        let (l, c, message) = position(&e);
        assert_eq!((l, c), (line, column), "{text:?}: {e}");
        assert!(message.contains(needle), "{text:?}: {message}");
    }
}

#[test]
fn missing_files_are_named() {
    let d = dir("missing");
    let e = parse(&d, "[material]\nheight_map = \"textures/none.png\"\n").unwrap_err();
    match &e {
        SceneError::MissingFile { line, column, key, file, .. } => {
            assert_eq!((*line, *column), (2, 14));
            assert_eq!(key, "material.height_map");
            assert_eq!(file, &d.join("textures/none.png"));
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("none.png"), "{e}");
    let e = parse(&d, "[mesh]\ngltf = \"rock.glb\"\n").unwrap_err();
    assert!(matches!(e, SceneError::MissingFile { .. }), "{e}");
}

#[test]
fn paths_resolve_against_the_scene_folder() {
    let d = dir("relative");
    std::fs::create_dir_all(d.join("maps")).unwrap();
    std::fs::write(d.join("maps/h.png"), b"not really a png").unwrap();
    let s = parse(&d, "[material]\nheight_map = \"maps/h.png\"\ndepth = true\n").unwrap();
    assert_eq!(s.material.height, HeightSource::File(d.join("maps/h.png")));
    assert!(s.material.depth);
    // With heights and no [technique], lighting normal-maps.
    assert_eq!(s.technique, Technique::Normal);
}

#[test]
fn horizon_shadows_without_a_height_map_are_explained() {
    let text = "[technique]\nname = \"none\"\n\n[shadows]\nkind = \"horizon\"\n";
    let e = parse(&dir("hz"), text).unwrap_err();
    let (line, column, message) = position(&e);
    assert_eq!((line, column), (5, 8), "{e}");
    assert!(message.contains("horizon shadows") && message.contains("height map"), "{message}");

    let e = parse(&dir("px"), "[technique]\nname = \"relief\"\n").unwrap_err();
    let (line, _, message) = position(&e);
    assert_eq!(line, 2);
    assert!(message.contains("traces a height map"), "{message}");
}

#[test]
fn a_tangent_space_technique_on_a_mesh_without_uvs_is_explained() {
    let d = dir("nouv");
    std::fs::write(
        d.join("blob.gltf"),
        br#"{"asset":{"version":"2.0"},"meshes":[{"name":"Blob","primitives":[{"attributes":{"POSITION":0,"NORMAL":1}}]}]}"#,
    )
    .unwrap();
    let text = "[mesh]\ngltf = \"blob.gltf\"\n[material.procedural]\nsize = 8\nnoise = {}\n[technique]\nname = \"normal\"\n";
    let e = parse(&d, text).unwrap_err();
    let (line, column, message) = position(&e);
    assert_eq!((line, column), (7, 8), "{e}");
    assert!(message.contains("TEXCOORD_0") && message.contains("'Blob'"), "{message}");
    // Without a tangent-space technique the same mesh is fine.
    let ok = parse(&d, "[mesh]\ngltf = \"blob.gltf\"\n[technique]\nname = \"none\"\n").unwrap();
    assert!(!ok.mesh.has_uv());
    // And the command-line override is checked the same way.
    let e = ok.with_technique(Technique::Occlusion).unwrap_err();
    assert!(e.to_string().contains("TEXCOORD_0"), "{e}");
}

#[test]
fn every_generator_and_technique_name_is_accepted() {
    let d = dir("names");
    for g in ["bricks = {}", "noise = { octaves = 3 }", "rocks = { cells = 3 }", "bumps = { radius = 0.3 }", "waves = { shape = \"sum\" }"] {
        for t in Technique::ALL {
            let text = format!("[material.procedural]\nsize = 16\n{g}\n[technique]\nname = \"{}\"\n", t.name());
            let s = parse(&d, &text).unwrap_or_else(|e| panic!("{g} {t}: {e}"));
            assert_eq!(s.technique, t);
        }
    }
}

#[test]
fn reading_a_scene_that_is_not_there_names_it() {
    let p = dir("absent").join("nothing.toml");
    let e = Scene::load(&p).unwrap_err();
    assert!(matches!(e, SceneError::Read { .. }));
    assert!(e.to_string().contains("nothing.toml"), "{e}");
}

const OPTIONS: &str = r#"
[mesh]
primitive = "plane"

[material.procedural]
size = 32
bricks = {}

[technique]
name = "pom"
depth_offset = true
silhouette = true
fade = [4.0, 9.5]
mip_steps = true

[shadows]
kind = "horizon"
parallax = true
format = "rgba16"
"#;

#[test]
fn render_options_are_read_and_default_off() {
    let s = parse(&dir("options"), OPTIONS).unwrap();
    let o = s.options;
    assert!(o.depth_offset && o.silhouette && o.mip_steps && o.parallax_shadows);
    assert_eq!(o.fade, Some((4.0, 9.5)));
    assert_eq!(o.horizon_format, relief_render::HorizonFormat::Unorm16);
    let plain = parse(&dir("options-off"), "[mesh]\nprimitive = \"plane\"\n[material.procedural]\nsize = 32\nbricks = {}\n[technique]\nname = \"pom\"\n").unwrap();
    assert_eq!(plain.options, relief_scene::RenderOptions::default());
    assert_eq!(plain.options.horizon_format, relief_render::HorizonFormat::Unorm8);
}

#[test]
fn render_options_refuse_what_cannot_apply() {
    let d = dir("options-bad");
    for (from, to, says) in [
        ("fade = [4.0, 9.5]", "fade = [9.0, 2.0]", "start < end"),
        ("kind = \"horizon\"", "kind = \"parallax\"", "shadows.parallax"),
        ("format = \"rgba16\"", "format = \"rgba4\"", "shadows.format"),
    ] {
        let text = OPTIONS.replace(from, to);
        let e = parse(&d, &text).expect_err(to);
        let (line, _, message) = position(&e);
        assert!(message.contains(says) && line > 1, "{to}: {message}");
    }
}

#[test]
fn shading_is_blinn_phong_unless_pbr_is_asked_for() {
    let d = dir("shading");
    let plain = parse(&d, "[material]\nalbedo = [0.5, 0.5, 0.5]\n").unwrap();
    assert_eq!(plain.material.shading, relief_render::Shading::BlinnPhong);
    let pbr = parse(&d, "[material]\nalbedo = [0.5, 0.5, 0.5]\nshading = \"pbr\"\n").unwrap();
    assert_eq!(pbr.material.shading, relief_render::Shading::Pbr);
    // Procedural defaults: a dielectric of medium roughness.
    assert_eq!((pbr.material.metallic, pbr.material.roughness), (0.0, 0.5));
    let metal = parse(&d, "[material]\nshading = \"pbr\"\nmetallic = 1.0\nroughness = 0.25\n").unwrap();
    assert_eq!((metal.material.metallic, metal.material.roughness), (1.0, 0.25));
    assert_eq!(parse(&d, "[material]\nshading = \"blinn-phong\"\n").unwrap().material, Scene::from_toml("", &d.join("s.toml")).unwrap().material);
    // The renderer's material follows, and the plan's variant says which model it compiles.
    let cache = relief_scene::Cache::new(d.join("cache"));
    let plan = relief_scene::Plan::new(&metal, &cache, relief_scene::Purpose::Render).unwrap();
    assert!(plan.variants.iter().all(|v| v.pbr) && plan.variants[0].to_string().starts_with("pbr"), "{}", plan.variants[0]);
    for (text, line, column, needle) in [
        ("[material]\nshading = \"phong\"\n", 2, 11, "`pbr`"),
        ("[material]\nshading = \"pbr\"\nmetallic = 1.5\n", 3, 12, "[0, 1]"),
        ("[material]\nshading = \"pbr\"\nroughness = -0.1\n", 3, 13, "[0, 1]"),
        ("[material]\nmetallic = 0.5\n", 2, 12, "shading = \"pbr\" only"),
        ("[material]\nshading = \"pbr\"\nshininess = 8\n", 3, 13, "shading = \"blinn-phong\" only"),
    ] {
        let e = parse(&d, text).unwrap_err();
        let (l, c, message) = position(&e);
        assert_eq!((l, c), (line, column), "{text:?}: {e}");
        assert!(message.contains(needle), "{text:?}: {message}");
    }
}

#[test]
fn shading_changes_no_bake() {
    // The shading model is drawn, not baked: the same material's bakes keep their cache keys.
    let d = dir("shading-keys");
    let rest = "[material.procedural]\nsize = 16\nbumps = { columns = 2, rows = 2 }\n[technique]\nname = \"pom\"\n[shadows]\nkind = \"horizon\"\n";
    let base = format!("[material]\namplitude = 0.05\n{rest}");
    let pbr = format!("[material]\namplitude = 0.05\nshading = \"pbr\"\nroughness = 0.3\n{rest}");
    let cache = relief_scene::Cache::new(d.join("cache"));
    let keys = |text: &str| {
        let scene = parse(&d, text).unwrap();
        let plan = relief_scene::Plan::new(&scene, &cache, relief_scene::Purpose::Render).unwrap();
        plan.bakes.iter().map(|b| b.key).collect::<Vec<_>>()
    };
    let plain = keys(&base);
    assert!(plain.len() >= 3, "{plain:?}");
    assert_eq!(keys(&pbr), plain);
}
