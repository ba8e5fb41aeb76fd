//! `relief horizon --mesh`: horizon and AO maps baked on a built-in shape and on a GLB file with
//! several UV islands, and the errors.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use relief_io::gltf::{GltfFile, PrimitiveSpec};
use relief_io::{Encoding, Limits, Raster, read_raster, write_raster};
use relief_tangent::{Faces, Mesh};

fn relief(args: &[&OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().expect("relief runs")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-mesh-horizon-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn os(s: &str) -> &OsStr {
    s.as_ref()
}

/// A 16x16 height map of soft bumps.
fn bumps(path: &Path) {
    let data = (0..16 * 16)
        .map(|k| {
            let (i, j) = ((k % 16) as f32, (k / 16) as f32);
            0.5 + 0.5 * (i * 0.8).sin() * (j * 0.6).cos()
        })
        .collect();
    write_raster(path, &Raster::from_data(16, 16, 1, data).unwrap(), Encoding::U16).unwrap();
}

/// Two flat islands meeting at a seam: x in 0..1 at UV 0.05..0.45, x in 1..2 at UV 0.55..0.95.
fn islands() -> Mesh {
    let mut m = Mesh::default();
    for (x0, u0) in [(0.0f32, 0.05f32), (1.0, 0.55)] {
        let base = m.positions.len() as u32;
        for j in 0..=2 {
            for i in 0..=2 {
                let (s, t) = (i as f32 / 2.0, j as f32 / 2.0);
                m.positions.push([x0 + s, t, 0.0]);
                m.normals.push([0.0, 0.0, 1.0]);
                m.uvs.push([u0 + 0.4 * s, 0.05 + 0.4 * t]);
            }
        }
        for j in 0..2 {
            for i in 0..2 {
                let a = base + j * 3 + i;
                m.indices.extend_from_slice(&[a, a + 1, a + 4, a, a + 4, a + 3]);
            }
        }
    }
    m.faces = Faces::Triangles;
    m
}

fn read(path: &Path) -> Raster {
    read_raster(path, &Limits::default()).unwrap()
}

#[test]
fn bakes_on_a_shape_and_on_a_glb_with_islands() {
    let d = dir("ok");
    let height = d.join("h.png");
    bumps(&height);
    let glb = d.join("islands.glb");
    GltfFile::from_primitives(&[PrimitiveSpec::new(&islands())]).write(&glb).unwrap();
    for (mesh, name) in [("sphere", "sphere"), (glb.to_str().unwrap(), "glb")] {
        let prefix = d.join(name);
        let ao = d.join(format!("{name}-ao.exr"));
        let out = relief(&[
            os("horizon"),
            height.as_os_str(),
            os("--mesh"),
            os(mesh),
            os("-o"),
            prefix.as_os_str(),
            os("--amplitude"),
            os("0.05"),
            os("--format"),
            os("exr"),
            os("--ao"),
            ao.as_os_str(),
        ]);
        assert!(out.status.success(), "{mesh}: {}", String::from_utf8_lossy(&out.stderr));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("_0.exr: sin(horizon elevation) at azimuth R=0°"), "{stdout}");
        for t in 0..2 {
            let r = read(&d.join(format!("{name}_{t}.exr")));
            assert_eq!((r.width, r.height, r.channels), (16, 16, 4));
            assert!(r.data.iter().all(|v| v.is_finite() && (-1.0..=1.0).contains(v)));
        }
        let a = read(&ao);
        assert!(a.data.iter().all(|v| (0.0..=1.0).contains(v)));
        assert!(a.data.iter().any(|&v| v < 0.999), "{name}: the bumps occlude somewhere");
    }
}

#[test]
fn bad_meshes_and_flags_fail_in_one_line() {
    let d = dir("bad");
    let height = d.join("h.png");
    bumps(&height);
    let prefix = d.join("hz");
    let run = |extra: &[&OsStr]| {
        let mut args = vec![os("horizon"), height.as_os_str(), os("-o"), prefix.as_os_str()];
        args.extend_from_slice(extra);
        relief(&args)
    };
    let missing = d.join("missing.glb");
    for (extra, code) in [
        (vec![os("--mesh"), missing.as_os_str()], 1),
        (vec![os("--mesh"), os("sphere"), os("--method"), os("march")], 2),
        (vec![os("--mesh"), os("sphere"), os("--max-distance"), os("0")], 2),
        (vec![os("--world-scale"), os("2")], 2),
        (vec![os("--azimuth-samples"), os("3")], 2),
        (vec![os("--mesh"), os("sphere"), os("--azimuth-samples"), os("0")], 2),
        (vec![os("--mesh"), os("sphere"), os("--world-scale"), os("-1")], 2),
    ] {
        let out = run(&extra);
        assert_eq!(out.status.code(), Some(code), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
        let err = String::from_utf8_lossy(&out.stderr);
        if code == 1 {
            assert_eq!(err.trim().lines().count(), 1, "{err}");
        }
    }
    assert!(!d.join("hz_0.png").exists());
}

#[test]
fn azimuth_samples_and_a_search_distance_reach_the_mesh_bake() {
    let d = dir("fit");
    let height = d.join("h.png");
    bumps(&height);
    // Both textures of a sphere bake with `extra` flags, as one list of values.
    let bake = |name: &str, extra: &[&str]| {
        let prefix = d.join(name);
        let mut args = vec![os("horizon"), height.as_os_str(), os("--mesh"), os("sphere"), os("-o"), prefix.as_os_str()];
        args.extend(["--amplitude", "0.05", "--format", "exr"].map(os));
        args.extend(extra.iter().map(|a| os(a)));
        let out = relief(&args);
        assert!(out.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&out.stderr));
        (0..2).flat_map(|t| read(&d.join(format!("{name}_{t}.exr"))).data).collect::<Vec<f32>>()
    };
    let exact = bake("s1", &["--azimuth-samples", "1"]);
    let fitted = bake("s3", &["--azimuth-samples", "3"]);
    assert!(fitted.iter().all(|v| v.is_finite() && (-1.0..=1.0).contains(v)));
    let changed = exact.iter().zip(&fitted).filter(|(a, b)| (*a - *b).abs() > 1e-4).count();
    assert!(changed > exact.len() / 10, "the fit moves the stored values: {changed} of {}", exact.len());
    // A short search distance lowers horizons, never raises them.
    let near = bake("near", &["--max-distance", "0.05"]);
    assert!(near.iter().zip(&exact).all(|(n, e)| *n <= *e + 1e-5));
    assert!(near.iter().zip(&exact).any(|(n, e)| *n < *e - 1e-3), "the limit cuts something off");
}
