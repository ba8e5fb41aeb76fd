use std::path::{Path, PathBuf};

use relief_tangent::{Method, shapes};

use super::write::base64;
use super::*;
use crate::chain::chain;
use crate::{FileOp, IoError};

#[test]
fn position_naming_a_missing_accessor_is_an_error_not_a_panic() {
    // The gltf_tangents fuzz target's second crash (fuzz/regressions/gltf_tangents/), reduced:
    // POSITION names accessor 5 of 1.
    let doc = r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":5}}]}],
        "buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],
        "bufferViews":[{"buffer":0,"byteLength":12}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}]}"#;
    let e = GltfFile::from_slice(doc.as_bytes(), None).expect_err("refused");
    assert!(
        matches!(
            e,
            GltfError::Parse {
                path: None,
                source: ParseError::PositionAccessor { mesh: 0, primitive: 0, accessor: 5, accessors: 1 }
            }
        ),
        "{e:?}"
    );
    assert_eq!(chain(&e), "not a valid glTF/GLB file: mesh 0 primitive 0: POSITION names accessor 5, but there are 1");
    // With POSITION in range the same document reads (it needs no buffer).
    let ok = doc.replace(r#""POSITION":5"#, r#""POSITION":0"#);
    let r = GltfFile::from_slice(ok.as_bytes(), None);
    assert!(r.is_ok(), "{:?}", r.err());
}

#[test]
fn a_document_with_an_empty_scene_reads_back_after_writing() {
    // The gltf_tangents fuzz target's third crash (fuzz/regressions/gltf_tangents/), reduced.
    let doc = r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[]}]}"#;
    let f = GltfFile::from_slice(doc.as_bytes(), None).expect("reads");
    for glb in [true, false] {
        let bytes = f.to_bytes(glb).expect("writes");
        let back = GltfFile::from_slice(&bytes, None).expect("reads back");
        assert_eq!(back.json().scenes.len(), 1);
    }
}

#[test]
fn buffer_uris_that_are_not_utf8_once_decoded_are_errors_not_panics() {
    // The gltf_tangents fuzz target's fourth crash (fuzz/regressions/gltf_tangents/), reduced:
    // a relative buffer URI holding `%AA`, which gltf 1.4's import unwraps as UTF-8.
    for (uri, ok) in [("a%AAb.bin", false), ("%FF", false), ("a%C3%A9.bin", true), ("100%.bin", true)] {
        let doc = format!(r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":4,"uri":"{uri}"}}]}}"#);
        match GltfFile::from_slice(doc.as_bytes(), None) {
            Err(e) if !ok => {
                assert!(matches!(e, GltfError::Parse { source: ParseError::BufferUri { buffer: 0 }, .. }), "{uri}: {e:?}");
                assert!(chain(&e).contains("buffer 0: its URI is not UTF-8"), "{uri}: {}", chain(&e));
            }
            // A valid name still cannot be read from a slice without a folder: an error, not
            // the UTF-8 one.
            Err(e) => assert!(matches!(e, GltfError::Parse { source: ParseError::Buffers(_), .. }), "{uri}: {e:?}"),
            Ok(_) => panic!("{uri}: a relative buffer read without a base folder"),
        }
    }
}

#[test]
fn glb_header_shorter_than_itself_is_an_error_not_a_panic() {
    // The gltf_tangents fuzz target's crash input (fuzz/regressions/gltf_tangents/), and its
    // smallest forms: a declared total length under 12 bytes, or a header cut off.
    let found: &[u8] = b"glTF\x02\xde\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00 \x04\x00\x00l\x03\x00\x00JON{\"a2.0\"},\"sceneF\x00\x00\x00\x00";
    for (bytes, says) in [
        (found.to_vec(), "total length of 0 bytes"),
        ([&b"glTF"[..], &2u32.to_le_bytes(), &11u32.to_le_bytes()].concat(), "total length of 11 bytes"),
        (b"glTF\x02\x00".to_vec(), "cut off (6 of 12 bytes)"),
    ] {
        let e = GltfFile::from_slice(&bytes, None).expect_err("refused");
        let source = match &e {
            GltfError::Parse { path: None, source: s @ (ParseError::GlbLength { .. } | ParseError::GlbHeaderCut { .. }) } => s,
            other => panic!("{other:?}"),
        };
        assert!(source.to_string().contains(says), "{source}");
        assert!(chain(&e).starts_with("not a valid glTF/GLB file: the GLB header"), "{}", chain(&e));
    }
}

/// A file whose accessor claims far more elements than its buffer holds, with and without a
/// buffer view: refused as malformed, and nothing the size of the claim is allocated.
#[test]
fn lying_accessor_counts_are_refused_before_allocating() {
    for view in [r#""bufferView":0,"#, ""] {
        let doc = format!(
            r#"{{"asset":{{"version":"2.0"}},
            "buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{zeros}"}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}],
            "accessors":[{{{view}"componentType":5126,"count":1000000000000000,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}]}}"#,
            zeros = "A".repeat(48)
        );
        match GltfFile::from_slice(doc.as_bytes(), None) {
            Ok(file) => {
                let err = file.primitive_mesh(0, 0).unwrap_err().to_string();
                assert!(err.contains("accessor 0"), "{err}");
            }
            // The gltf crate itself demands a buffer view here: refused at parse, also fine.
            Err(e) => assert!(view.is_empty(), "the file with a view must parse: {e}"),
        }
    }
}

/// A document with one mesh (a single triangle) and the given nodes and scenes JSON.
fn with_nodes(nodes: &str, scenes: &str) -> GltfFile {
    GltfFile::from_slice(with_nodes_doc(nodes, scenes).as_bytes(), None).unwrap()
}

fn with_nodes_doc(nodes: &str, scenes: &str) -> String {
    format!(
        r#"{{"asset":{{"version":"2.0"}},{scenes}"nodes":{nodes},
        "buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{zeros}"}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}]}}"#,
        zeros = "A".repeat(48)
    )
}

#[test]
fn mesh_instances_compose_node_transforms_from_the_root_down() {
    use glam::{Mat4, Quat, Vec3};
    let f = with_nodes(
        r#"[{"translation":[1,2,3],"children":[1]},
            {"rotation":[0,0.7071068,0,0.7071068],"scale":[2,2,2],"children":[2],"mesh":0},
            {"matrix":[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1],"mesh":0},
            {"mesh":0}]"#,
        r#""scene":0,"scenes":[{"nodes":[0]}],"#,
    );
    let got = f.mesh_instances().unwrap();
    let parent = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
    let child = parent * Mat4::from_scale_rotation_translation(Vec3::splat(2.0), Quat::from_rotation_y(std::f32::consts::FRAC_PI_2), Vec3::ZERO);
    let grandchild = child * Mat4::from_translation(Vec3::new(0.0, 0.0, 5.0));
    assert_eq!(got.len(), 2, "node 3 is in no scene: {got:?}");
    assert!(got[0].transform.abs_diff_eq(child, 1e-5), "{:?}", got[0]);
    assert!(got[1].transform.abs_diff_eq(grandchild, 1e-5), "{:?}", got[1]);
    // The grandchild's origin: 5 along the child's z, which the quarter turn about y sends
    // to +x, scaled by 2, then moved by the parent.
    assert!(got[1].transform.transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(11.0, 2.0, 3.0), 1e-4));
}

#[test]
fn mesh_instances_without_scenes_place_each_mesh_once_and_refuse_bad_hierarchies() {
    let f = with_nodes("[]", "");
    assert_eq!(f.mesh_instances().unwrap(), vec![MeshInstance { mesh: 0, transform: glam::Mat4::IDENTITY }]);
    for (nodes, why) in [
        (r#"[{"children":[1]},{"children":[0],"mesh":0}]"#, "reached twice"),
        (r#"[{"children":[2]},{"children":[2]},{"mesh":0}]"#, "reached twice"),
        (r#"[{"translation":[3e38,0,0],"children":[1]},{"translation":[3e38,0,0],"mesh":0}]"#, "not finite"),
    ] {
        let scenes = if why == "reached twice" && nodes.contains(r#"{"children":[2]},{"children":[2]}"#) { r#""scenes":[{"nodes":[0,1]}],"# } else { r#""scenes":[{"nodes":[0]}],"# };
        match GltfFile::from_slice(with_nodes_doc(nodes, scenes).as_bytes(), None) {
            Ok(f) => {
                let err = f.mesh_instances().unwrap_err().to_string();
                assert!(err.contains(why), "{nodes}: {err}");
            }
            // The gltf crate's own validation may refuse the hierarchy first: also fine.
            Err(e) => assert!(matches!(e, GltfError::Parse { source: ParseError::Invalid(_), .. }), "{nodes}: {e:?}"),
        }
    }
}

fn reparse(f: &GltfFile, glb: bool) -> GltfFile {
    let bytes = f.to_bytes(glb).unwrap();
    // The gltf crate validates the document on the way in.
    GltfFile::from_slice(&bytes, None).unwrap()
}

/// bevy_mikktspace on the raw glTF data (v down), w negated: the glTF handedness rule.
struct Peer<'a> {
    p: &'a [[f32; 3]],
    n: &'a [[f32; 3]],
    uv: &'a [[f32; 2]],
    idx: &'a [u32],
    out: Vec<Option<[f32; 4]>>,
}
impl bevy_mikktspace::Geometry for Peer<'_> {
    fn num_faces(&self) -> usize {
        self.idx.len() / 3
    }
    fn num_vertices_of_face(&self, _: usize) -> usize {
        3
    }
    fn position(&self, f: usize, v: usize) -> [f32; 3] {
        self.p[self.idx[f * 3 + v] as usize]
    }
    fn normal(&self, f: usize, v: usize) -> [f32; 3] {
        self.n[self.idx[f * 3 + v] as usize]
    }
    fn tex_coord(&self, f: usize, v: usize) -> [f32; 2] {
        self.uv[self.idx[f * 3 + v] as usize]
    }
    fn set_tangent(&mut self, t: Option<bevy_mikktspace::TangentSpace>, f: usize, v: usize) {
        self.out[f * 3 + v] = t.map(|t| {
            let e = t.tangent_encoded();
            [e[0], e[1], e[2], -e[3]]
        });
    }
}

fn angle_deg(a: [f32; 4], b: [f32; 4]) -> f64 {
    let a = glam::DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let b = glam::DVec3::new(b[0] as f64, b[1] as f64, b[2] as f64);
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

#[test]
fn handedness_quad_gets_tangent_plus_x_plus_one() {
    // Hand-written, not through from_primitives: u along +X, v_gltf growing along -Y.
    let p: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let uv: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let mut bin = Vec::new();
    p.iter().flatten().for_each(|x| bin.extend_from_slice(&x.to_le_bytes()));
    [[0.0f32, 0.0, 1.0]; 4].iter().flatten().for_each(|x| bin.extend_from_slice(&x.to_le_bytes()));
    uv.iter().flatten().for_each(|x| bin.extend_from_slice(&x.to_le_bytes()));
    [0u16, 1, 2, 0, 2, 3].iter().for_each(|i| bin.extend_from_slice(&i.to_le_bytes()));
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
        "images":[{{"uri":"n.png"}}],"textures":[{{"source":0}}],"materials":[{{"normalTexture":{{"index":0}}}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3,"material":0}}]}}],
        "buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{b64}"}}],
        "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":48}},
          {{"buffer":0,"byteOffset":96,"byteLength":32}},{{"buffer":0,"byteOffset":128,"byteLength":12}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
          {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"}},
          {{"bufferView":2,"componentType":5126,"count":4,"type":"VEC2"}},
          {{"bufferView":3,"componentType":5123,"count":6,"type":"SCALAR"}}]}}"#,
        len = bin.len(),
        b64 = base64(&bin)
    );
    let mut f = GltfFile::from_slice(json.as_bytes(), None).unwrap();
    let r = f.add_tangents(TangentOptions::default()).unwrap();
    assert_eq!(r[0].action, PrimitiveAction::Generated);
    assert_eq!((r[0].vertices_before, r[0].vertices_after, r[0].fallback_corners), (4, 4, 0));
    for glb in [true, false] {
        let back = reparse(&f, glb);
        let t = back.primitive_tangents(0, 0).unwrap().unwrap();
        assert_eq!(t, vec![[1.0, 0.0, 0.0, 1.0]; 4]);
    }
}

#[test]
fn tangents_match_bevy_with_the_gltf_rule_and_split_every_attribute() {
    let torus = shapes::torus(12, 6, true);
    let sphere = shapes::uv_sphere(12, 6);
    let cube = shapes::cube();
    let cyl = shapes::cylinder(8, 2);
    let specs = [
        PrimitiveSpec::new(&torus),
        PrimitiveSpec { indices: IndexFormat::U16, ..PrimitiveSpec::new(&sphere) },
        PrimitiveSpec { indices: IndexFormat::None, ..PrimitiveSpec::new(&cube) },
        PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&cyl) },
    ];
    let mut f = reparse(&GltfFile::from_primitives(&specs), true);
    let before: Vec<_> = (0..4).map(|i| f.primitive_mesh(0, i).unwrap().0).collect();
    let r = f.add_tangents(TangentOptions::default()).unwrap();
    assert_eq!(r.len(), 4);
    assert_eq!(r[3].action, PrimitiveAction::Skipped("no normal texture"));
    // The mirrored torus splits its mirror-line column; the others need no split.
    assert_eq!(r[0].vertices_after, r[0].vertices_before + 7);
    assert_eq!(r[1].vertices_after, r[1].vertices_before);
    let back = reparse(&f, true);
    assert!(back.primitive_tangents(0, 3).unwrap().is_none());
    for i in 0..3 {
        let (m, _) = back.primitive_mesh(0, i).unwrap();
        let t = back.primitive_tangents(0, i).unwrap().unwrap();
        assert_eq!(t.len(), m.positions.len());
        // Same triangles, same corner attributes as before the split.
        assert_eq!(m.indices.len(), before[i].indices.len());
        for (k, &v) in m.indices.iter().enumerate() {
            let o = before[i].indices[k] as usize;
            assert_eq!(m.positions[v as usize], before[i].positions[o]);
            assert_eq!(m.uvs[v as usize], before[i].uvs[o]);
        }
        let raw_uv: Vec<[f32; 2]> = before[i].uvs.iter().map(|u| [u[0], 1.0 - u[1]]).collect();
        let mut peer = Peer {
            p: &before[i].positions,
            n: &before[i].normals,
            uv: &raw_uv,
            idx: &before[i].indices,
            out: vec![None; before[i].indices.len()],
        };
        bevy_mikktspace::generate_tangents(&mut peer).unwrap();
        for (k, &v) in m.indices.iter().enumerate() {
            let ours = t[v as usize];
            let theirs = peer.out[k].unwrap();
            assert!(angle_deg(ours, theirs) < 0.01, "prim {i} corner {k}: {ours:?} vs {theirs:?}");
            assert_eq!(ours[3], theirs[3], "prim {i} corner {k}");
        }
    }
}

#[test]
fn missing_normals_become_flat_and_supplied_tangents_are_ignored() {
    let m = shapes::uv_sphere(8, 4);
    let mut f = reparse(&GltfFile::from_primitives(&[PrimitiveSpec { normals: false, ..PrimitiveSpec::new(&m) }]), true);
    let corners = m.triangulated().len();
    let r = f.add_tangents(TangentOptions { keep_existing: true, ..Default::default() }).unwrap();
    assert_eq!(r[0].action, PrimitiveAction::Generated);
    assert_eq!(r[0].vertices_after, corners);
    let back = reparse(&f, false);
    let (mesh, _) = back.primitive_mesh(0, 0).unwrap();
    let t = back.primitive_tangents(0, 0).unwrap().unwrap();
    for tri in mesh.indices.chunks_exact(3) {
        let n = [tri[0], tri[1], tri[2]].map(|i| mesh.normals[i as usize]);
        assert!(n[0] == n[1] && n[1] == n[2], "flat normals");
        for &i in tri {
            let (tv, nv) = (glam::Vec3::from_slice(&t[i as usize][..3]), glam::Vec3::from(mesh.normals[i as usize]));
            assert!((tv.length() - 1.0).abs() < 1e-4 && tv.dot(nv).abs() < 1e-4);
        }
    }
}

#[test]
fn keep_existing_keeps_and_default_replaces() {
    let m = shapes::plane(2, 2);
    let mut f = reparse(&GltfFile::from_primitives(&[PrimitiveSpec::new(&m)]), true);
    f.add_tangents(TangentOptions::default()).unwrap();
    let once = reparse(&f, true);
    let mut kept = once.clone();
    let r = kept.add_tangents(TangentOptions { keep_existing: true, ..Default::default() }).unwrap();
    assert_eq!(r[0].action, PrimitiveAction::KeptExisting);
    assert_eq!(kept.json().accessors.len(), once.json().accessors.len());
    let mut again = once.clone();
    let r = again.add_tangents(TangentOptions { method: Method::Fast, ..Default::default() }).unwrap();
    assert_eq!(r[0].action, PrimitiveAction::Generated);
    assert_eq!(reparse(&again, true).primitive_tangents(0, 0).unwrap().unwrap(), vec![[1.0, 0.0, 0.0, 1.0]; 9]);
}

#[test]
fn bad_primitives_give_clear_errors() {
    let m = shapes::cube();
    let mut f = reparse(&GltfFile::from_primitives(&[PrimitiveSpec::new(&m), PrimitiveSpec { uvs: false, ..PrimitiveSpec::new(&m) }]), true);
    let e = f.add_tangents(TangentOptions::default()).unwrap_err().to_string();
    assert!(e.contains("mesh 0 (\"relief\") primitive 1") && e.contains("TEXCOORD_0"), "{e}");
    // Nothing changed on failure.
    assert!(f.primitive_tangents(0, 0).unwrap().is_none());

    let mut bad = m.clone();
    bad.positions[3][1] = f32::NAN;
    let mut f = reparse(&GltfFile::from_primitives(&[PrimitiveSpec::new(&bad)]), true);
    let e = f.add_tangents(TangentOptions::default()).unwrap_err();
    assert!(matches!(e, GltfError::Tangent { .. }), "{e:?}");
    // The message names the primitive; the tangent stage's reason is its source, said once.
    let (message, all) = (e.to_string(), chain(&e));
    assert!(message.starts_with("mesh 0 (\"relief\") primitive 0") && !message.contains("non-finite"), "{message}");
    assert!(all.contains("non-finite position"), "{all}");

    let e = GltfFile::from_slice(b"not gltf", None).expect_err("refused");
    assert!(matches!(e, GltfError::Parse { path: None, source: ParseError::Syntax(_) }), "{e:?}");
    let path = std::env::temp_dir().join(format!("relief-gltf-test-{}.obj", std::process::id()));
    assert!(matches!(GltfFile::from_primitives(&[]).write(&path), Err(GltfError::UnknownExtension { .. })));
}

#[test]
fn writes_atomically_and_reads_back_from_disk() {
    let d = std::env::temp_dir().join(format!("relief-gltf-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let m = shapes::torus(6, 4, true);
    let mut f = GltfFile::from_primitives(&[PrimitiveSpec::new(&m)]);
    f.add_tangents(TangentOptions::default()).unwrap();
    for name in ["t.glb", "t.gltf"] {
        let p = d.join(name);
        f.write(&p).unwrap();
        let back = GltfFile::read(&p).unwrap();
        assert!(back.primitive_tangents(0, 0).unwrap().is_some());
    }
    let e = GltfFile::read(&d.join("missing.glb")).expect_err("refused");
    assert!(matches!(e, GltfError::Io(IoError::Io { op: FileOp::Read, .. })), "{e:?}");
    assert!(e.to_string().ends_with("missing.glb: cannot read"), "{e}");
    // The file that is not glTF is named, the parser's reason follows once.
    let junk = d.join("junk.gltf");
    std::fs::write(&junk, b"{not json").unwrap();
    let e = GltfFile::read(&junk).expect_err("refused");
    assert!(matches!(&e, GltfError::Parse { path: Some(p), source: ParseError::Syntax(_) } if *p == junk), "{e:?}");
    let all = chain(&e);
    assert!(all.starts_with(&format!("{}: not a valid glTF/GLB file: ", junk.display())) && all.contains("line 1"), "{all}");
    // A buffer file that is missing: the file, then the buffer, then the system's reason.
    let nobuf = d.join("nobuf.gltf");
    std::fs::write(&nobuf, br#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"absent.bin"}]}"#).unwrap();
    let e = GltfFile::read(&nobuf).expect_err("refused");
    assert!(matches!(e, GltfError::Parse { source: ParseError::Buffers(_), .. }), "{e:?}");
    assert!(chain(&e).contains("not a valid glTF/GLB file: a buffer cannot be loaded: "), "{}", chain(&e));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn base64_is_standard() {
    assert_eq!(base64(b""), "");
    assert_eq!(base64(b"f"), "Zg==");
    assert_eq!(base64(b"fo"), "Zm8=");
    assert_eq!(base64(b"foobar"), "Zm9vYmFy");
}

// probe: the planner's look at a file, from its JSON alone.

fn probe_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-io-probe-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// A GLB holding `json` as its one chunk.
fn glb_of(json: &[u8]) -> Vec<u8> {
    let mut glb = b"glTF".to_vec();
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(20 + json.len() as u32).to_le_bytes());
    glb.extend_from_slice(&(json.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(json);
    glb
}

#[test]
fn probe_reads_attributes_from_gltf_and_glb() {
    let dir = probe_dir("attrs");
    // Accessors 0 to 3 do not exist: the probe reads no accessor, so it does not mind.
    let json = br#"{"asset":{"version":"2.0"},"buffers":[{"uri":"m.bin","byteLength":4},
        {"uri":"data:application/octet-stream;base64,AAAAAA==","byteLength":4}],
        "meshes":[{"name":"Rock","primitives":[
          {"attributes":{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},
          {"attributes":{"POSITION":0,"TANGENT":3}},
          {"attributes":{"POSITION":0,"NORMAL":1,"TANGENT":3,"TEXCOORD_1":2}}]},
          {"primitives":[{"attributes":{"POSITION":0}}]}]}"#;
    let p = write_file(&dir, "m.gltf", json);
    let info = probe(&p).unwrap();
    let flags: Vec<_> = info.primitives.iter().map(|q| (q.mesh, q.primitive, q.has_uv, q.has_normal, q.has_tangent)).collect();
    // TANGENT without NORMAL does not count (glTF 2.0, 3.7.2.1); TEXCOORD_1 is not TEXCOORD_0.
    assert_eq!(
        flags,
        vec![(0, 0, true, true, false), (0, 1, false, false, false), (0, 2, false, true, true), (1, 0, false, false, false)]
    );
    assert!(!info.all_have_uv() && !info.all_have_tangents());
    // The external buffer beside the file; the data URI is part of the file itself.
    assert_eq!(info.files, vec![p.clone(), dir.join("m.bin")]);
    assert_eq!(info.primitives[1].describe(), "mesh 0 ('Rock') primitive 1");
    assert_eq!(info.primitives[3].describe(), "mesh 1 primitive 0");
    assert_eq!(info.primitives[3].name, "");

    let g = write_file(&dir, "m.glb", &glb_of(json));
    let from_glb = probe(&g).unwrap();
    assert_eq!(from_glb.primitives, info.primitives);
    assert_eq!(from_glb.files, vec![g.clone(), dir.join("m.bin")]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn probe_agrees_with_the_loader_on_relief_written_files() {
    let dir = probe_dir("written");
    let m = shapes::cube();
    let f = GltfFile::from_primitives(&[PrimitiveSpec::new(&m), PrimitiveSpec { uvs: false, normals: false, ..PrimitiveSpec::new(&m) }]);
    for name in ["a.glb", "a.gltf"] {
        let p = dir.join(name);
        f.write(&p).unwrap();
        let info = probe(&p).unwrap();
        assert_eq!(info.primitives.len(), 2);
        assert!(!info.all_have_uv() && !info.all_have_tangents(), "{name}");
        let [a, b] = [&info.primitives[0], &info.primitives[1]];
        assert!(a.has_uv && a.has_normal && !b.has_uv && !b.has_normal, "{name}: {info:?}");
        // One embedded buffer (GLB's BIN chunk, or a data URI): the file alone holds the mesh.
        assert_eq!(info.files, vec![p.clone()], "{name}");
    }
    // After the tangent stage both count: the primitive without normals got flat NORMAL
    // written with its TANGENT.
    let mut g = GltfFile::from_primitives(&[PrimitiveSpec::new(&m), PrimitiveSpec { normals: false, ..PrimitiveSpec::new(&m) }]);
    g.add_tangents(TangentOptions::default()).unwrap();
    let p = dir.join("t.glb");
    g.write(&p).unwrap();
    let info = probe(&p).unwrap();
    assert!(info.all_have_uv() && info.all_have_tangents(), "{info:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn probe_refuses_what_is_not_a_mesh_with_typed_errors() {
    let dir = probe_dir("bad");
    let glb_with_bin_first = b"glTF\x02\0\0\0\x18\0\0\0\x04\0\0\0BIN\0\0\0\0\0".to_vec();
    let mut cut = glb_of(br#"{"asset":{"version":"2.0"},"meshes":[]}"#);
    cut.truncate(30);
    let mut chunk_past_end = glb_of(br#"{"asset":{"version":"2.0"}}"#);
    chunk_past_end[12..16].copy_from_slice(&1000u32.to_le_bytes());
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("a.gltf", b"not json".to_vec(), "syntax"),
        ("b.gltf", br#"{"asset":{"version":"2.0"}}"#.to_vec(), "no mesh"),
        ("e.gltf", br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[]}]}"#.to_vec(), "no mesh"),
        ("c.glb", b"glTFxxxxyyyyzzzzBIN\0".to_vec(), "syntax"),
        ("d.glb", b"glTF\x02\0\0\0\0\0\0\0\xff\xff\0\0JSON{}".to_vec(), "length"),
        ("f.glb", b"glTF\x02\0".to_vec(), "cut"),
        ("g.glb", glb_with_bin_first, "syntax"),
        ("h.glb", cut, "syntax"),
        ("i.glb", chunk_past_end, "syntax"),
    ];
    for (name, bytes, kind) in cases {
        let p = write_file(&dir, name, &bytes);
        let e = probe(&p).err().unwrap_or_else(|| panic!("{name}: accepted"));
        let ok = match (&e, kind) {
            (GltfError::Parse { path: Some(q), source: ParseError::Syntax(_) }, "syntax") => *q == p,
            (GltfError::Parse { path: Some(q), source: ParseError::GlbLength { length: 0 } }, "length") => *q == p,
            (GltfError::Parse { path: Some(q), source: ParseError::GlbHeaderCut { len: 6 } }, "cut") => *q == p,
            (GltfError::NoMesh { path: q }, "no mesh") => *q == p,
            _ => false,
        };
        assert!(ok, "{name}: {e:?}");
        // One line that names the file, each cause said once.
        let all = chain(&e);
        assert!(all.starts_with(&p.display().to_string()) && !all.contains('\n'), "{name}: {all}");
    }
    let missing = dir.join("none.gltf");
    let e = probe(&missing).expect_err("refused");
    assert!(matches!(&e, GltfError::Io(IoError::Io { path, op: FileOp::Read, .. }) if *path == missing), "{e:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vertex_colours_and_a_second_uv_set_read_back_per_vertex() {
    use json::accessor::ComponentType;
    let plane = shapes::plane(1, 1);
    let n = plane.positions.len();
    let colors: Vec<[f32; 4]> = (0..n).map(|k| [k as f32 / n as f32, 0.5, 1.0, 0.25]).collect();
    let uv1: Vec<[f32; 2]> = (0..n).map(|k| [0.1 * k as f32, 1.0 - 0.2 * k as f32]).collect();
    let dir = std::env::temp_dir().join(format!("relief-io-colors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (comp, rgba, tolerance) in [(ComponentType::F32, true, 1e-7), (ComponentType::U8, true, 0.5 / 255.0 + 1e-6), (ComponentType::U16, false, 0.5 / 65535.0 + 1e-6)] {
        let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&plane) }]);
        assert_eq!(f.primitive_colors(0, 0).unwrap(), None);
        f.add_colors(0, 0, &colors, comp, rgba);
        f.add_uvs(0, 0, 1, &uv1);
        let path = dir.join(format!("c-{comp:?}.glb"));
        f.write(&path).unwrap();
        let back = GltfFile::read(&path).unwrap();
        let got = back.primitive_colors(0, 0).unwrap().expect("COLOR_0");
        assert_eq!(got.len(), n);
        for (g, c) in got.iter().zip(&colors) {
            for k in 0..3 {
                assert!((g[k] - c[k]).abs() <= tolerance, "{comp:?}: {g:?} vs {c:?}");
            }
            // VEC3 colours are opaque.
            assert!((g[3] - if rgba { c[3] } else { 1.0 }).abs() <= tolerance, "{comp:?}: alpha {}", g[3]);
        }
        let uv = back.primitive_uvs(0, 0, 1).unwrap().expect("TEXCOORD_1");
        assert!(uv.iter().zip(&uv1).all(|(a, b)| (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6), "{uv:?}");
        // The first set reads as it always did, and a set the file lacks is None.
        let first = back.primitive_uvs(0, 0, 0).unwrap().unwrap();
        assert!(first.iter().zip(&plane.uvs).all(|(a, b)| (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6));
        assert_eq!(back.primitive_uvs(0, 0, 2).unwrap(), None);
        assert!(back.primitive_has_colors(0, 0));
    }
    // A colour type glTF does not allow (signed bytes) is a clear error, not a guess.
    let mut f = GltfFile::from_primitives(&[PrimitiveSpec { normal_texture: false, ..PrimitiveSpec::new(&plane) }]);
    f.add_colors(0, 0, &colors, ComponentType::U8, true);
    let acc = f.json().meshes[0].primitives[0].attributes[&json::validation::Checked::Valid(json::mesh::Semantic::Colors(0))];
    f.json_mut().accessors[acc.value()].component_type = json::validation::Checked::Valid(json::accessor::GenericComponentType(ComponentType::I8));
    let e = f.primitive_colors(0, 0).expect_err("signed colours");
    assert!(chain(&e).contains("COLOR_0"), "{}", chain(&e));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn strips_and_fans_become_the_triangle_lists_gltf_defines() {
    use ::gltf::json::mesh::Mode;
    use super::read::triangle_list;
    // glTF 2.0, 3.7.2.1: strip triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2}), fan (v_{i+1}, v_{i+2}, v_0).
    assert_eq!(triangle_list(Mode::TriangleStrip, &[10, 11, 12, 13, 14]), [10, 11, 12, 11, 13, 12, 12, 13, 14]);
    assert_eq!(triangle_list(Mode::TriangleFan, &[10, 11, 12, 13]), [11, 12, 10, 12, 13, 10]);
    assert_eq!(triangle_list(Mode::Triangles, &[1, 2, 3, 4]), [1, 2, 3]);
    for mode in [Mode::TriangleStrip, Mode::TriangleFan, Mode::Triangles] {
        assert!(triangle_list(mode, &[1, 2]).is_empty());
        assert!(triangle_list(mode, &[]).is_empty());
    }
}
