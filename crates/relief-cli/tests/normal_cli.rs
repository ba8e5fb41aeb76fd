//! `relief normal` and `relief height`, run as the built program on PNG and EXR files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use relief_field::HeightField;
use relief_io::{Encoding, Limits, Raster, read_raster, write_raster};

/// A fresh folder under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("relief-normal-cli-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    fn names(&self) -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(&self.0).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn relief(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_relief")).args(args).output().expect("the relief binary runs")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A Gaussian bump in the middle of a `n x n` field.
fn bump(n: u32) -> HeightField {
    HeightField::from_fn(n, n, |i, j| {
        let (u, v) = ((i as f32 + 0.5) / n as f32 - 0.5, (j as f32 + 0.5) / n as f32 - 0.5);
        (-(u * u + v * v) / (2.0 * 0.15 * 0.15)).exp()
    })
    .unwrap()
}

fn assert_fails(out: &Output, code: i32, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("relief: ") && err.contains(needle), "{err}");
    assert!(!err.contains("panicked") && !err.contains("internal error"), "{err}");
}

#[test]
fn bump_upper_side_is_green_under_y_up_and_dark_under_y_down() {
    let dir = TempDir::new("green");
    let input = dir.join("bump.png");
    write_raster(&input, &Raster::from_height(&bump(32)), Encoding::U16).unwrap();
    for (flag, upper_bright) in [(None, true), (Some("--y-down"), false)] {
        let out = dir.join("n.png");
        let mut args = vec!["normal", s(&input), "-o", s(&out), "--amplitude", "0.1"];
        args.extend(flag);
        let r = relief(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let map = read_raster(&out, &Limits::default()).unwrap();
        assert_eq!((map.width, map.height, map.channels), (32, 32, 3));
        // Raster row 24 is above the centre (the picture's top is v = 1), row 8 below.
        let (upper, lower) = (map.texel(16, 24).unwrap()[1], map.texel(16, 8).unwrap()[1]);
        let mid = 128.0 / 255.0;
        assert_eq!(upper > mid + 0.05, upper_bright, "{flag:?}: upper green {upper}");
        assert_eq!(lower < mid - 0.05, upper_bright, "{flag:?}: lower green {lower}");
        // The corner lies in the bump's far tail: flat to within one code of (128, 128, 255)
        // (exact flatness at amplitude 0 is relief-normal's own test).
        let corner = map.texel(0, 0).unwrap();
        for (got, want) in corner.iter().zip([128.0 / 255.0, 128.0 / 255.0, 1.0]) {
            assert!((got - want).abs() <= 1.01 / 255.0, "{flag:?}: corner {corner:?}");
        }
    }
}

#[test]
fn every_format_and_filter_writes_a_file_and_height_inverts_it() {
    let dir = TempDir::new("formats");
    let field = bump(40);
    let input = dir.join("h.exr");
    write_raster(&input, &Raster::from_height(&field), Encoding::F32).unwrap();
    for (format, ext) in [("png8", "png"), ("png16", "png"), ("exr", "exr"), ("rg8", "png"), ("rg16", "png")] {
        for filter in ["central", "sobel3", "sobel5", "scharr", "prewitt"] {
            let out = dir.join(&format!("n-{format}-{filter}.{ext}"));
            let r = relief(&["normal", s(&input), "-o", s(&out), "--format", format, "--filter", filter, "--amplitude", "0.05"]);
            assert!(r.status.success(), "{format} {filter}: {}", String::from_utf8_lossy(&r.stderr));
            assert!(out.exists());
        }
        // Back to heights, and compare with the original up to a constant.
        let normal = dir.join(&format!("n-{format}-central.{ext}"));
        let back = dir.join(&format!("h-{format}.png"));
        let r = relief(&["height", s(&normal), "-o", s(&back)]);
        assert!(r.status.success(), "{format}: {}", String::from_utf8_lossy(&r.stderr));
        let stdout = String::from_utf8_lossy(&r.stdout);
        assert!(stdout.contains("amplitude"), "{stdout}");
        let h = read_raster(&back, &Limits::default()).unwrap();
        assert_eq!(h.channels, 1);
        // The recovered peak is the bump's centre, whatever the encoding.
        let peak = h.data.iter().enumerate().fold((0, f32::MIN), |b, (k, &v)| if v > b.1 { (k, v) } else { b }).0;
        let (pi, pj) = ((peak % 40) as i32, (peak / 40) as i32);
        assert!((pi - 20).abs() <= 2 && (pj - 20).abs() <= 2, "{format}: peak at ({pi}, {pj})");
        // With 16-bit or float slopes the shape comes back closely (8-bit slopes carry a bias of
        // 1/255 at flat texels, which integrates into a tilt, so they are held only to the peak).
        if !format.ends_with('8') {
            let (lo, hi) = field.min_max();
            let rms = (h
                .data
                .iter()
                .zip(field.as_slice())
                .map(|(a, b)| (f64::from(*a) - f64::from((b - lo) / (hi - lo))).powi(2))
                .sum::<f64>()
                / h.data.len() as f64)
                .sqrt();
            assert!(rms < 0.04, "{format}: rms {rms}");
        }
    }
}

#[test]
fn mips_are_written() {
    let dir = TempDir::new("mips");
    let input = dir.join("h.png");
    write_raster(&input, &Raster::from_height(&bump(20)), Encoding::U8).unwrap();
    let mips = dir.join("mips");
    let r = relief(&["normal", s(&input), "-o", s(&dir.join("n.png")), "--mips", s(&mips), "--edge", "wrap", "--depth"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let names: Vec<String> = std::fs::read_dir(&mips).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    // 20 -> 10 -> 5 -> 2 -> 1: four levels, each a normal map and its Toksvig length.
    assert_eq!(names.len(), 8, "{names:?}");
    let top = read_raster(&mips.join("n-mip4-length.png"), &Limits::default()).unwrap();
    assert_eq!((top.width, top.height), (1, 1));
    assert!(top.data[0] < 1.0 && top.data[0] > 0.5, "{}", top.data[0]);
}

#[test]
fn bad_inputs_fail_with_one_line_and_write_nothing() {
    let dir = TempDir::new("bad");
    let garbage = dir.join("garbage.png");
    std::fs::write(&garbage, b"\x89PNG\r\n\x1a\nthis is not a png").unwrap();
    let out = dir.join("out.png");
    assert_fails(&relief(&["normal", s(&garbage), "-o", s(&out)]), 1, "garbage.png");
    assert_fails(&relief(&["height", s(&garbage), "-o", s(&out)]), 1, "garbage.png");
    assert_fails(&relief(&["normal", s(&dir.join("missing.png")), "-o", s(&out)]), 1, "missing.png");

    // A header that claims 100000 x 100000 pixels is refused, not allocated.
    let mut png = b"\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR".to_vec();
    png.extend_from_slice(&100_000u32.to_be_bytes());
    png.extend_from_slice(&100_000u32.to_be_bytes());
    png.extend_from_slice(&[16, 0, 0, 0, 0]);
    png.extend_from_slice(&[0, 0, 0, 0]);
    let huge = dir.join("huge.png");
    std::fs::write(&huge, &png).unwrap();
    let r = relief(&["normal", s(&huge), "-o", s(&out)]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("huge.png"));

    // A float height out of range, and a NaN.
    let wild = dir.join("wild.exr");
    write_raster(&wild, &Raster::from_data(2, 1, 1, vec![0.5, 7.0]).unwrap(), Encoding::F32).unwrap();
    assert_fails(&relief(&["normal", s(&wild), "-o", s(&out)]), 1, "outside [0, 1]");
    assert!(relief(&["normal", s(&wild), "-o", s(&out), "--range", "normalize"]).status.success());
    std::fs::remove_file(&out).unwrap();

    // A gray image is not a normal map.
    let gray = dir.join("gray.png");
    write_raster(&gray, &Raster::from_height(&bump(4)), Encoding::U8).unwrap();
    assert_fails(&relief(&["height", s(&gray), "-o", s(&out)]), 1, "gray.png");

    // Usage errors: exit 2.
    assert_fails(&relief(&["normal", s(&gray), "-o", s(&dir.join("o.png")), "--format", "exr"]), 2, "o.png");
    assert_fails(&relief(&["normal", s(&gray), "-o", s(&dir.join("o.tif"))]), 2, "o.tif");
    assert_fails(&relief(&["normal", s(&gray), "-o", s(&dir.join("o.png")), "--amplitude", "-1"]), 2, "amplitude");
    assert_eq!(relief(&["normal", s(&gray), "--filter", "gauss", "-o", "x.png"]).status.code(), Some(2));

    let mut names = dir.names();
    names.retain(|n| n != "garbage.png" && n != "huge.png" && n != "wild.exr" && n != "gray.png");
    assert!(names.is_empty(), "left behind: {names:?}");
}

#[test]
fn output_equal_to_input_is_refused() {
    let dir = TempDir::new("same");
    let input = dir.join("h.png");
    write_raster(&input, &Raster::from_height(&bump(8)), Encoding::U8).unwrap();
    let before = std::fs::read(&input).unwrap();
    let same = dir.0.join(".").join("h.png");
    assert_fails(&relief(&["normal", s(&input), "-o", s(&same)]), 1, "also an input");
    assert_fails(&relief(&["height", s(&input), "-o", s(&input)]), 1, "also an input");
    assert_eq!(std::fs::read(&input).unwrap(), before);
    assert_eq!(dir.names(), vec!["h.png".to_string()]);
}

#[test]
fn timings_name_every_step_with_its_share_on_one_line() {
    let dir = TempDir::new("timings");
    let input = dir.join("bump.png");
    write_raster(&input, &Raster::from_height(&bump(32)), Encoding::U16).unwrap();
    let (out, mips) = (dir.join("n.png"), dir.join("mips"));
    let r = relief(&["normal", s(&input), "-o", s(&out), "--timings", "--mips", s(&mips)]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let steps = ["decode", "filter", "mips", "encode", "write"];
    let at: Vec<usize> = steps.iter().map(|s| err.find(&format!("{s} ")).unwrap_or_else(|| panic!("{s}: {err}"))).collect();
    assert!(at.windows(2).all(|w| w[0] < w[1]), "in order: {err}");
    // The shares are whole percents that add up to about 100.
    let shares: u32 = err.split('(').skip(1).map(|p| p.split('%').next().unwrap().parse::<u32>().unwrap()).sum();
    assert!((97..=103).contains(&shares), "{shares}: {err}");
    assert!(err.contains("total "), "{err}");
    // Without the flag, nothing is printed.
    let r = relief(&["normal", s(&input), "-o", s(&out)]);
    assert!(r.status.success() && r.stderr.is_empty(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn one_thread_writes_the_same_files_as_all() {
    let dir = TempDir::new("threads");
    let input = dir.join("bump.png");
    write_raster(&input, &Raster::from_height(&bump(48)), Encoding::U16).unwrap();
    for format in ["png8", "rg16"] {
        let (a, b) = (dir.join(&format!("a-{format}.png")), dir.join(&format!("b-{format}.png")));
        for (out, extra) in [(&a, None), (&b, Some("--single-thread"))] {
            let mut args = vec!["normal", s(&input), "-o", s(out), "--format", format];
            args.extend(extra);
            let r = relief(&args);
            assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        }
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "{format}");
    }
}
