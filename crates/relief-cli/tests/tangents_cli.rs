//! `relief tangents` end to end: report lines, written tangents, errors, no partial output.

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::{Command, Output};

use relief_io::gltf::{GltfFile, PrimitiveSpec};
use relief_tangent::{Method, shapes};

fn relief(args: &[&OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().expect("relief runs")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-tangents-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn os(s: &str) -> &OsStr {
    s.as_ref()
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn adds_tangents_and_reports_splits() {
    let d = dir("ok");
    let input = d.join("in.glb");
    let torus = shapes::torus(8, 4, true);
    let cube = shapes::cube();
    GltfFile::from_primitives(&[PrimitiveSpec::new(&torus), PrimitiveSpec::new(&cube)]).write(&input).unwrap();
    // The meshes as the program reads them.
    let written = GltfFile::read(&input).unwrap();
    let read = |p| written.primitive_mesh(0, p).unwrap().0;
    for (out_name, method) in [("out.glb", "mikktspace"), ("out.gltf", "fast")] {
        let output = d.join(out_name);
        let o = relief(&[os("tangents"), input.as_os_str(), os("-o"), output.as_os_str(), os("--method"), os(method)]);
        let (stdout, stderr) = text(&o);
        assert!(o.status.success(), "{stderr}");
        let lines: Vec<&str> = stdout.lines().collect();
        assert_eq!(lines.len(), 2, "{stdout}");
        let n = torus.positions.len();
        let after = if method == "mikktspace" { n + 5 } else { n };
        // The fallback counts the library gives for the meshes as the program reads them (the
        // fast method falls back at the mirror seam's vertex whose tangents cancel in the plane).
        let lib_method = if method == "fast" { Method::Fast } else { Method::MikkTSpace };
        let fell_back = |p| relief_tangent::generate(&read(p), lib_method).unwrap().fallback_corners;
        let (torus_fell, cube_fell) = (fell_back(0), fell_back(1));
        assert_eq!(torus_fell, if method == "fast" { 2 } else { 0 });
        assert_eq!(cube_fell, 0);
        assert_eq!(lines[0], format!("mesh 0 \"relief\" primitive 0: {n} -> {after} vertices, {torus_fell} corners fell back"));
        assert_eq!(lines[1], "mesh 0 \"relief\" primitive 1: 24 -> 24 vertices, 0 corners fell back");
        let back = GltfFile::read(&output).unwrap();
        let (mesh, _) = back.primitive_mesh(0, 0).unwrap();
        let t = back.primitive_tangents(0, 0).unwrap().unwrap();
        assert_eq!(t.len(), after);
        // The same tangents the library gives for the mesh as read back.
        let lib = relief_tangent::tangent_mesh(&mesh, lib_method).unwrap();
        assert_eq!(lib.tangents, t);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn keep_existing_keeps_tangents() {
    let d = dir("keep");
    let input = d.join("in.glb");
    let mid = d.join("mid.glb");
    let out = d.join("out.glb");
    GltfFile::from_primitives(&[PrimitiveSpec::new(&shapes::plane(1, 1))]).write(&input).unwrap();
    assert!(relief(&[os("tangents"), input.as_os_str(), os("-o"), mid.as_os_str()]).status.success());
    let o = relief(&[os("tangents"), mid.as_os_str(), os("-o"), out.as_os_str(), os("--keep-existing")]);
    let (stdout, _) = text(&o);
    assert!(o.status.success());
    assert!(stdout.contains("kept its own tangents"), "{stdout}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn errors_are_one_line_and_write_nothing() {
    let d = dir("err");
    let input = d.join("in.glb");
    let cube = shapes::cube();
    GltfFile::from_primitives(&[PrimitiveSpec { uvs: false, ..PrimitiveSpec::new(&cube) }]).write(&input).unwrap();
    let out = d.join("out.glb");
    let o = relief(&[os("tangents"), input.as_os_str(), os("-o"), out.as_os_str()]);
    let (_, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("relief: ") && stderr.contains("primitive 0") && stderr.contains("TEXCOORD_0"), "{stderr}");
    assert!(!out.exists());

    let mut nan = cube.clone();
    nan.positions[0][0] = f32::INFINITY;
    GltfFile::from_primitives(&[PrimitiveSpec::new(&nan)]).write(&input).unwrap();
    let o = relief(&[os("tangents"), input.as_os_str(), os("-o"), out.as_os_str()]);
    let (_, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    // Refused either by relief's own check or, first, by the glTF parser (POSITION's max bound is
    // infinite): one line naming the file and the cause either way.
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("in.glb") && (stderr.contains("non-finite position") || stderr.contains("POSITION")), "{stderr}");
    assert!(!out.exists());

    // Output = input is refused; the input is untouched.
    let before = std::fs::read(&input).unwrap();
    let o = relief(&[os("tangents"), input.as_os_str(), os("-o"), input.as_os_str()]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read(&input).unwrap(), before);

    let garbage = d.join("garbage.glb");
    std::fs::write(&garbage, b"not a gltf").unwrap();
    let o = relief(&[os("tangents"), garbage.as_os_str(), os("-o"), out.as_os_str()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).1.starts_with("relief: "));

    let o = relief(&[os("tangents"), input.as_os_str(), os("-o"), d.join("out.obj").as_os_str()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
    std::fs::remove_dir_all(&d).unwrap();
}
