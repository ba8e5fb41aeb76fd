//! `relief horizon` end to end: files, channel layout, errors.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use relief_io::{Encoding, Limits, Raster, read_raster, write_raster};

fn relief(args: &[&OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().expect("relief runs")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("relief-horizon-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 16x4 height map, black but for a white wall at column 6.
fn wall(path: &Path) {
    let data = (0..16 * 4).map(|k| if k % 16 == 6 { 1.0 } else { 0.0 }).collect();
    write_raster(path, &Raster::from_data(16, 4, 1, data).unwrap(), Encoding::U16).unwrap();
}

fn os(s: &str) -> &OsStr {
    s.as_ref()
}

#[test]
fn writes_one_rgba_texture_per_four_directions_and_names_the_channels() {
    let d = dir("ok");
    let input = d.join("wall.png");
    wall(&input);
    let prefix = d.join("hz");
    let ao = d.join("ao.png");
    let out = relief(&[
        os("horizon"),
        input.as_os_str(),
        os("-o"),
        prefix.as_os_str(),
        os("--directions"),
        os("8"),
        os("--amplitude"),
        os("0.5"),
        os("--edge"),
        os("clamp"),
        os("--format"),
        os("png16"),
        os("--ao"),
        ao.as_os_str(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("hz_0.png: sin(horizon elevation) at azimuth R=0° G=45° B=90° A=135°"),
        "{stdout}"
    );
    assert!(
        stdout.contains("hz_1.png: sin(horizon elevation) at azimuth R=180° G=225° B=270° A=315°"),
        "{stdout}"
    );
    let t0 = read_raster(&d.join("hz_0.png"), &Limits::default()).unwrap();
    assert_eq!((t0.width, t0.height, t0.channels), (16, 4, 4));
    // Texel (2, 1) faces the wall 4 texels (0.25 UV) away along +u, 0.5 UV high.
    let want = (0.5f32 / 0.25).atan().sin();
    let r = t0.data[(16 + 2) * 4];
    assert!((r - want).abs() < 1.0 / 65535.0 + 1e-6, "{r} vs {want}");
    // Along +v nothing rises.
    assert_eq!(t0.data[(16 + 2) * 4 + 2], 0.0);
    let t1 = read_raster(&d.join("hz_1.png"), &Limits::default()).unwrap();
    assert_eq!(t1.data[(16 + 2) * 4], 0.0, "-u sees no wall");
    let a = read_raster(&ao, &Limits::default()).unwrap();
    assert_eq!(a.channels, 1);
    assert!(a.data[16 + 5] < a.data[16 + 12], "next to the wall is more occluded than far from it");
    assert!(!d.join("hz_2.png").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn exr_keeps_negative_horizons_and_march_agrees_with_sweep() {
    let d = dir("exr");
    let input = d.join("wall.png");
    wall(&input);
    let run = |method: &str, prefix: &Path| {
        relief(&[
            os("horizon"),
            input.as_os_str(),
            os("-o"),
            prefix.as_os_str(),
            os("--directions"),
            os("4"),
            os("--max-distance"),
            os("0.1"),
            os("--method"),
            os(method),
            os("--format"),
            os("exr"),
        ])
    };
    let (a, b) = (d.join("sweep"), d.join("march"));
    assert!(run("sweep", &a).status.success());
    assert!(run("march", &b).status.success());
    let ra = read_raster(&d.join("sweep_0.exr"), &Limits::default()).unwrap();
    let rb = read_raster(&d.join("march_0.exr"), &Limits::default()).unwrap();
    assert_eq!(ra, rb);
    // The wall's top looks down on the floor within the limit: a negative horizon.
    assert!(ra.data[(16 + 6) * 4] < 0.0);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_arguments_and_inputs_give_one_line_and_write_nothing() {
    let d = dir("bad");
    let input = d.join("wall.png");
    wall(&input);
    let prefix = d.join("hz");
    for (args, code) in [
        (vec![os("--directions"), os("6")], 2),
        (vec![os("--max-distance"), os("0")], 2),
        (vec![os("--max-distance"), os("NaN")], 2),
        (vec![os("--amplitude"), os("-1")], 2),
    ] {
        let mut all = vec![os("horizon"), input.as_os_str(), os("-o"), prefix.as_os_str()];
        all.extend(args);
        let out = relief(&all);
        assert_eq!(out.status.code(), Some(code), "{:?}", String::from_utf8_lossy(&out.stderr));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("relief: ") && err.lines().count() == 1, "{err}");
    }
    let missing = d.join("missing.png");
    let out = relief(&[os("horizon"), missing.as_os_str(), os("-o"), prefix.as_os_str()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.png"));
    // The AO output may not overwrite the input.
    let out = relief(&[
        os("horizon"),
        input.as_os_str(),
        os("-o"),
        prefix.as_os_str(),
        os("--ao"),
        input.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!d.join("hz_0.png").exists() && !d.join("hz_1.png").exists());
    let _ = std::fs::remove_dir_all(&d);
}
