//! `relief parallax` end to end: the hit file, the printed score, the error map, and errors.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::Vec2;
use relief_field::{Edge, HeightField, Surface};
use relief_io::{Encoding, Limits, Raster, read_raster, write_raster};
use relief_parallax::{Fragment, Options, Technique, Tracer};

fn relief(args: &[&OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().expect("relief runs")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-parallax-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn os(s: &str) -> &OsStr {
    s.as_ref()
}

/// A 16x12 field of ridges, written as a float EXR so it reads back bit for bit.
fn ridges() -> HeightField {
    HeightField::from_fn(16, 12, |i, j| if (i + j / 3) % 5 < 2 { 0.9 } else { 0.2 + 0.05 * j as f32 })
        .unwrap()
}

fn write_input(path: &Path, f: &HeightField) {
    write_raster(path, &Raster::from_height(f), Encoding::F32).unwrap();
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn writes_unwrapped_hits_equal_to_the_library_and_prints_the_score() {
    let d = dir("ok");
    let input = d.join("ridges.exr");
    let field = ridges();
    write_input(&input, &field);
    let hits = d.join("hits.exr");
    let err = d.join("err.png");
    let out = relief(&[
        os("parallax"),
        input.as_os_str(),
        os("--technique"),
        os("pom"),
        os("--steps"),
        os("12"),
        os("--view"),
        os("60,-30"),
        os("--amplitude"),
        os("0.1"),
        os("--edge"),
        os("clamp"),
        os("-o"),
        hits.as_os_str(),
        os("--error-map"),
        err.as_os_str(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let line = stdout(&out);
    assert_eq!(line.lines().count(), 1, "{line}");
    assert!(line.contains("mean error") && line.contains("over 1 texel") && line.contains("samples per fragment"), "{line}");

    let r = read_raster(&hits, &Limits::default()).unwrap();
    assert_eq!((r.width, r.height, r.channels), (16, 12, 2));
    let s = Surface::new(field, 0.1, Edge::Clamp).unwrap();
    let tr = Tracer::new(&s, Options::default()).unwrap();
    let eye = Fragment::eye_from_angles(60.0, -30.0);
    let pom = Technique::Occlusion { min_layers: 3, max_layers: 12 };
    let mut outside = 0;
    for j in 0..12u32 {
        for i in 0..16u32 {
            let uv = Vec2::new((i as f32 + 0.5) / 16.0, (j as f32 + 0.5) / 12.0);
            let want = tr.trace(pom, Fragment::new(uv, eye)).unwrap().uv;
            let t = r.texel(i, j).unwrap();
            assert!((t[0] - want.x).abs() < 1e-6 && (t[1] - want.y).abs() < 1e-6, "({i}, {j}): {t:?} vs {want:?}");
            outside += usize::from(!(0.0..=1.0).contains(&t[0]) || !(0.0..=1.0).contains(&t[1]));
        }
    }
    // Near the left and top borders the hits leave the tile and keep their offset.
    assert!(outside > 0);

    let e = read_raster(&err, &Limits::default()).unwrap();
    assert_eq!((e.width, e.channels), (16, 3));
    assert!(e.height > 12, "the scale bar sits under the map");
}

#[test]
fn exact_scores_zero_error() {
    let d = dir("exact");
    let input = d.join("ridges.exr");
    write_input(&input, &ridges());
    let hits = d.join("hits.exr");
    let out = relief(&[
        os("parallax"),
        input.as_os_str(),
        os("-t"),
        os("exact"),
        os("--view"),
        os("45,90"),
        os("-o"),
        hits.as_os_str(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("mean error 0.0000 texels, max 0.0000, 0.00% over 1 texel"), "{}", stdout(&out));
}

#[test]
fn depth_maps_give_the_hits_of_the_inverted_height_map() {
    let d = dir("depth");
    let (hin, din) = (d.join("h.exr"), d.join("d.exr"));
    write_input(&hin, &ridges());
    write_input(&din, &ridges().to_inverted());
    let (ho, dout) = (d.join("ho.exr"), d.join("do.exr"));
    for (input, output, depth) in [(&hin, &ho, false), (&din, &dout, true)] {
        let mut args = vec![os("parallax"), input.as_os_str(), os("-t"), os("maxmip"), os("--view"), os("50,10"), os("-o"), output.as_os_str()];
        if depth {
            args.push(os("--depth"));
        }
        let out = relief(&args);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let (a, b) = (read_raster(&ho, &Limits::default()).unwrap(), read_raster(&dout, &Limits::default()).unwrap());
    for (x, y) in a.data.iter().zip(&b.data) {
        assert!((x - y).abs() < 1e-4, "{x} vs {y}");
    }
}

#[test]
fn bad_arguments_get_one_line_and_exit_2_and_write_nothing() {
    let d = dir("bad");
    let input = d.join("ridges.exr");
    write_input(&input, &ridges());
    let hits = d.join("hits.exr");
    for (tech, view) in [("pom", "90,0"), ("pom", "-1,0"), ("pom", "nan,0"), ("pom", "45"), ("pom2", "45,0"), ("", "30,0")] {
        let out = relief(&[os("parallax"), input.as_os_str(), os("-t"), os(tech), os("--view"), os(view), os("-o"), hits.as_os_str()]);
        assert_eq!(out.status.code(), Some(2), "{tech} {view}: {}", stderr(&out));
        let e = stderr(&out);
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.starts_with("relief: "), "{e}");
        assert!(!hits.exists());
    }
    let out = relief(&[os("parallax"), input.as_os_str(), os("-t"), os("pom"), os("--view"), os("30,0"), os("-o"), d.join("hits.png").as_os_str()]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
}

#[test]
fn a_missing_or_broken_input_exits_1_and_writes_nothing() {
    let d = dir("missing");
    let hits = d.join("hits.exr");
    let out = relief(&[os("parallax"), d.join("nope.png").as_os_str(), os("-t"), os("pom"), os("--view"), os("30,0"), os("-o"), hits.as_os_str()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert_eq!(stderr(&out).lines().count(), 1);
    let junk = d.join("junk.png");
    std::fs::write(&junk, b"not a png").unwrap();
    let out = relief(&[os("parallax"), junk.as_os_str(), os("-t"), os("pom"), os("--view"), os("30,0"), os("-o"), hits.as_os_str()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(!hits.exists());
}
