//! `relief bake-normals` end to end: a plane baked against itself is flat, bad input is one line,
//! a non-zero exit and no output.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use relief_io::gltf::{GltfFile, PrimitiveSpec};
use relief_tangent::shapes;

fn relief(args: &[&OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().expect("relief runs")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-bake-normals-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn os(s: &str) -> &OsStr {
    s.as_ref()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Fails unless `o` failed with `code`, one line on stderr containing `needle`, and no `out`.
fn assert_refused(o: &Output, code: i32, needle: &str, out: &Path) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.starts_with("relief: ") && e.contains(needle), "{e}");
    assert!(!out.exists(), "{} was written", out.display());
}

#[test]
fn a_plane_baked_against_itself_is_flat() {
    let d = dir("ok");
    let (low, high, out) = (d.join("low.glb"), d.join("high.gltf"), d.join("normal.png"));
    GltfFile::from_primitives(&[PrimitiveSpec::new(&shapes::plane(2, 2))]).write(&low).unwrap();
    GltfFile::from_primitives(&[PrimitiveSpec::new(&shapes::plane(5, 5))]).write(&high).unwrap();
    let o = relief(&[os("bake-normals"), low.as_os_str(), high.as_os_str(), os("-o"), out.as_os_str(), os("--size"), os("16")]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    assert!(stdout.starts_with("baked 256 texels of 16x16 (256 covered, 0 gutter): 0 missed"), "{stdout}");
    let r = relief_io::read_raster(&out, &relief_io::Limits::default()).unwrap();
    assert_eq!((r.width, r.height, r.channels), (16, 16, 3));
    let bytes: Vec<u8> = r.data.iter().map(|v| (v * 255.0).round() as u8).collect();
    assert!(bytes.chunks_exact(3).all(|p| p == [128, 128, 255]), "{:?}", &bytes[..12]);
    // DirectX green and 16 bits: flat is flat either way.
    let out16 = d.join("normal16.png");
    let o = relief(&[os("bake-normals"), low.as_os_str(), high.as_os_str(), os("-o"), out16.as_os_str(), os("--size"), os("8"), os("--y-down"), os("--format"), os("png16")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = relief_io::read_raster(&out16, &relief_io::Limits::default()).unwrap();
    assert!(r.data.chunks_exact(3).all(|p| (p[0] * 65535.0).round() == 32768.0 && p[2] == 1.0), "{:?}", &r.data[..3]);
}

#[test]
fn bad_input_is_one_line_a_failure_and_no_output() {
    let d = dir("bad");
    let (good, out) = (d.join("good.glb"), d.join("normal.png"));
    let plane = shapes::plane(2, 2);
    GltfFile::from_primitives(&[PrimitiveSpec::new(&plane)]).write(&good).unwrap();
    let no_uvs = d.join("no-uvs.glb");
    GltfFile::from_primitives(&[PrimitiveSpec { uvs: false, normal_texture: false, ..PrimitiveSpec::new(&plane) }]).write(&no_uvs).unwrap();
    let no_normals = d.join("no-normals.glb");
    GltfFile::from_primitives(&[PrimitiveSpec { normals: false, ..PrimitiveSpec::new(&plane) }]).write(&no_normals).unwrap();
    let missing = d.join("missing.glb");
    let run = |low: &Path, high: &Path, extra: &[&str]| {
        let mut args = vec![os("bake-normals"), low.as_os_str(), high.as_os_str(), os("-o"), out.as_os_str(), os("--size"), os("8")];
        args.extend(extra.iter().map(|s| os(s)));
        relief(&args)
    };
    assert_refused(&run(&no_uvs, &good, &[]), 1, "no TEXCOORD_0", &out);
    assert_refused(&run(&good, &no_normals, &[]), 1, "no NORMAL", &out);
    assert_refused(&run(&no_normals, &good, &[]), 1, "no-normals.glb", &out);
    assert_refused(&run(&missing, &good, &[]), 1, "missing.glb", &out);
    assert_refused(&run(&good, &missing, &[]), 1, "missing.glb", &out);
    assert_refused(&run(&good, &good, &["--max-distance", "-1"]), 2, "--max-distance", &out);
    let o = relief(&[os("bake-normals"), good.as_os_str(), good.as_os_str(), os("-o"), out.as_os_str(), os("--size"), os("0")]);
    assert_refused(&o, 2, "--size", &out);
    // A high model out of reach is not an error: the misses are counted and filled flat.
    let far = d.join("far.glb");
    let mut lifted = plane.clone();
    for p in &mut lifted.positions {
        p[2] += 5.0;
    }
    GltfFile::from_primitives(&[PrimitiveSpec::new(&lifted)]).write(&far).unwrap();
    let o = run(&good, &far, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains(": 64 missed the high mesh"), "{}", String::from_utf8_lossy(&o.stdout));
}

#[test]
fn the_low_models_own_tangents_are_used_and_mikktspaces_are_the_same() {
    // A smooth sphere baked from a faceted one (a map that depends on the frame), once from a
    // file with MikkTSpace TANGENTs written in and once from one without (the program computes
    // them): the same map, texel for texel. With other tangents in the file (relief's fast
    // method) the map changes: the file's frame is the one used.
    let d = dir("tangents");
    let (plain, mikk, fast, high) = (d.join("low.glb"), d.join("low-mikk.glb"), d.join("low-fast.glb"), d.join("high.glb"));
    let sphere = shapes::uv_sphere(12, 6);
    GltfFile::from_primitives(&[PrimitiveSpec::new(&sphere)]).write(&plain).unwrap();
    // The faceted sphere: every triangle its own vertices with its face normal.
    let mut facets = relief_tangent::Mesh { faces: relief_tangent::Faces::Triangles, ..Default::default() };
    for c in sphere.triangulated().chunks_exact(3) {
        let p = [0, 1, 2].map(|k| glam::Vec3::from(sphere.positions[c[k] as usize]));
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        for &i in c {
            facets.indices.push(facets.positions.len() as u32);
            facets.positions.push(sphere.positions[i as usize]);
            facets.normals.push(n.to_array());
            facets.uvs.push(sphere.uvs[i as usize]);
        }
    }
    GltfFile::from_primitives(&[PrimitiveSpec::new(&facets)]).write(&high).unwrap();
    for (path, method) in [(&mikk, relief_tangent::Method::MikkTSpace), (&fast, relief_tangent::Method::Fast)] {
        let mut f = GltfFile::read(&plain).unwrap();
        f.add_tangents(relief_io::gltf::TangentOptions { method, keep_existing: false, all_primitives: true }).unwrap();
        f.write(path).unwrap();
    }
    let bake = |low: &Path, name: &str| {
        let out = d.join(name);
        let o = relief(&[os("bake-normals"), low.as_os_str(), high.as_os_str(), os("-o"), out.as_os_str(), os("--size"), os("32"), os("--format"), os("png16")]);
        assert!(o.status.success(), "{}", stderr(&o));
        relief_io::read_raster(&out, &relief_io::Limits::default()).unwrap().data
    };
    let a = bake(&plain, "a.png");
    assert!(a.chunks_exact(3).any(|p| (p[0] - 0.5).abs() > 0.05), "the faceted normals must lean in the map");
    assert_eq!(a, bake(&mikk, "b.png"));
    assert_ne!(a, bake(&fast, "c.png"));
}
