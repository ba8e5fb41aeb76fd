//! Broken and extreme glTF materials: missing, corrupt and lying textures are one clear error
//! naming the material and the image; numbers beyond every sane range still make a material the
//! renderer accepts, with nothing infinite or NaN in it. Through relief-io (the material as the
//! file states it) and relief-scene's `Model::load` (what `relief render model.glb` draws).
//! The same documents are inputs of the `gltf_material` fuzz body (`fuzz_replay.rs`).

use relief_io::gltf::{GltfFile, MAX_TRANSFORM};
use relief_scene::{Model, error_chain};

use crate::corpus::{MaterialSpec, TempDir, gltf_with_material, png_bad_crc, png_claiming, png_ramp, write};

/// A small valid PNG (an 8x8 gray ramp) as a data-URI image.
fn ramp_image() -> String {
    MaterialSpec::data_uri_image(&png_ramp(8))
}

fn with_transform(material: &str) -> MaterialSpec {
    let mut m = MaterialSpec::one(material, &ramp_image(), None);
    m.extensions_used = r#"["KHR_texture_transform"]"#.into();
    m
}

/// Every document of the corpus, by name: the broken ones first, then the extreme ones.
pub fn documents() -> Vec<(&'static str, Vec<u8>)> {
    let normal = r#"{"normalTexture":{"index":0}}"#;
    let bad = |image: String| gltf_with_material(&MaterialSpec::one(normal, &image, None));
    let mut sampler_out = MaterialSpec::one(normal, &ramp_image(), None);
    sampler_out.textures = r#"[{"source":0,"sampler":4}]"#.into();
    let mut image_out = MaterialSpec::one(normal, &ramp_image(), None);
    image_out.textures = r#"[{"source":9}]"#.into();
    vec![
        ("missing-external-image", gltf_with_material(&MaterialSpec::default())),
        ("corrupt-embedded-image", bad(MaterialSpec::data_uri_image(&png_bad_crc()))),
        ("text-as-image", bad(MaterialSpec::data_uri_image(b"not an image at all"))),
        ("bad-base64-image", bad(r#"{"uri":"data:image/png;base64,@@@@"}"#.into())),
        ("huge-image-claim", bad(MaterialSpec::data_uri_image(&png_claiming(100_000, 100_000)))),
        ("texture-index-out-of-range", gltf_with_material(&MaterialSpec::one(r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":7}}}"#, &ramp_image(), None))),
        ("image-index-out-of-range", gltf_with_material(&image_out)),
        ("sampler-index-out-of-range", gltf_with_material(&sampler_out)),
        (
            "infinite-transform",
            gltf_with_material(&with_transform(
                r#"{"pbrMetallicRoughness":{"baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"offset":[1e30,-1e39],"rotation":1e39,"scale":[1e39,-1e39]}}}}}"#,
            )),
        ),
        (
            "factors-out-of-range",
            gltf_with_material(&MaterialSpec::one(
                r#"{"pbrMetallicRoughness":{"baseColorFactor":[2,-1,1e39,5],"metallicFactor":7,"roughnessFactor":-3,"baseColorTexture":{"index":0}},
                   "normalTexture":{"index":0,"scale":1e39},"occlusionTexture":{"index":0,"strength":-5},
                   "emissiveFactor":[1e39,-2,0.5],"alphaMode":"MASK","alphaCutoff":-1}"#,
                &ramp_image(),
                Some(r#"{"wrapS":33648,"wrapT":33071,"magFilter":9728,"minFilter":9987}"#),
            )),
        ),
        (
            "sampler-modes-outside-the-spec",
            gltf_with_material(&MaterialSpec::one(normal, &ramp_image(), Some(r#"{"wrapS":1,"wrapT":99999,"magFilter":3,"minFilter":12345}"#))),
        ),
        ("uv-set-out-of-range", gltf_with_material(&MaterialSpec::one(r#"{"normalTexture":{"index":0,"texCoord":5}}"#, &ramp_image(), None))),
    ]
}

fn document(name: &str) -> Vec<u8> {
    documents().into_iter().find(|(n, _)| *n == name).map(|(_, b)| b).unwrap_or_else(|| panic!("no corpus document {name}"))
}

/// Loads the document `name` as a model alone in a fresh folder; the folder must hold only the
/// input afterwards.
fn load(name: &str) -> (TempDir, std::path::PathBuf, Result<Model, relief_scene::SceneError>) {
    let d = TempDir::new(&format!("material-{name}"));
    let p = write(&d.0, "model.gltf", &document(name));
    let r = Model::load(&p);
    assert_eq!(d.names(), vec!["model.gltf".to_string()], "{name}: nothing written");
    (d, p, r)
}

/// Loads `name`, which must fail with one line naming the model file and containing `needles`.
fn refused(name: &str, needles: &[&str]) {
    let (_d, p, r) = load(name);
    let e = r.err().unwrap_or_else(|| panic!("{name}: a broken material is refused"));
    let msg = error_chain(&e);
    let line = msg.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(line.contains(&p.display().to_string()), "{name}: names the file: {line}");
    for n in needles {
        assert!(line.contains(n), "{name}: says {n:?}: {line}");
    }
}

#[test]
fn a_missing_external_texture_names_the_image_file_and_the_material() {
    refused("missing-external-image", &["normal.png", "material 0"]);
}

#[test]
fn a_corrupt_or_foreign_embedded_texture_names_the_image_and_the_material() {
    for name in ["corrupt-embedded-image", "text-as-image", "bad-base64-image"] {
        refused(name, &["material 0", "image 0"]);
    }
}

#[test]
fn a_texture_claiming_a_huge_size_is_refused_before_it_is_decoded() {
    // 100000^2 RGBA would be 40 GB; the limit refuses it from the header.
    refused("huge-image-claim", &["material 0"]);
}

#[test]
fn indices_outside_the_file_and_modes_outside_the_spec_are_refused() {
    for name in ["texture-index-out-of-range", "image-index-out-of-range", "sampler-index-out-of-range", "sampler-modes-outside-the-spec"] {
        let (_d, p, r) = load(name);
        let e = r.err().unwrap_or_else(|| panic!("{name}: refused"));
        let line = error_chain(&e);
        assert!(line.contains(&p.display().to_string()), "{name}: {line}");
        assert_eq!(line.split_whitespace().collect::<Vec<_>>().join(" ").lines().count(), 1);
    }
}

#[test]
fn texture_transforms_beyond_f32_are_held_finite() {
    let bytes = document("infinite-transform");
    let file = GltfFile::from_slice(&bytes, None).expect("the document reads");
    let g = file.primitive_material(0, 0).expect("the material reads");
    let t = g.base_color_texture.as_ref().and_then(|t| t.transform).expect("the transform is read");
    // 1e39 is infinite as f32: the default; 1e30 is finite: held at the bound.
    assert_eq!(t.offset, [MAX_TRANSFORM, 0.0]);
    assert_eq!(t.rotation, 0.0);
    assert_eq!(t.scale, [1.0, 1.0]);
    let (_d, _p, r) = load("infinite-transform");
    let model = r.expect("an extreme transform still opens");
    for part in &model.parts {
        part.material.validate().expect("a material the renderer accepts");
        assert!(part.mesh.vertices().iter().all(|v| v.uv.iter().all(|c| c.is_finite())));
    }
}

#[test]
fn factors_out_of_every_range_make_a_finite_material() {
    let (_d, _p, r) = load("factors-out-of-range");
    let model = r.expect("out-of-range factors still open");
    for part in &model.parts {
        let m = &part.material;
        m.validate().expect("a material the renderer accepts");
        assert!(m.albedo.is_finite(), "{:?}", m.albedo);
        if let Some(n) = &m.normal_map {
            assert!(n.as_slice().iter().all(|v| v.is_finite() && (v.length() - 1.0).abs() < 1e-3), "unit normals");
        }
    }
}

#[test]
fn a_texture_on_a_uv_set_the_mesh_lacks_opens_with_a_note_or_a_clear_error() {
    let (_d, p, r) = load("uv-set-out-of-range");
    match r {
        Ok(model) => assert!(!model.parts.is_empty()),
        Err(e) => {
            let line = error_chain(&e);
            assert!(line.contains(&p.display().to_string()) && line.contains("TEXCOORD_5"), "{line}");
        }
    }
}
