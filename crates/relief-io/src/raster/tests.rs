use std::io::Write;
use std::path::PathBuf;

use relief_field::HeightField;

use super::*;
use crate::chain::chain;
use crate::{FileOp, IoError, Limits, ensure_not_input, write_atomic};

/// A fresh folder under the system temp dir, removed when dropped.
struct TempDir(PathBuf);
impl TempDir {
    fn new(tag: &str) -> Self {
        static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("relief-io-{tag}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    fn entries(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A raster whose values are distinct and exactly representable in 8 bits.
fn ramp(width: u32, height: u32, channels: u8) -> Raster {
    let n = (width * height * u32::from(channels)) as usize;
    let data = (0..n).map(|k| ((k * 37 + 11) % 256) as f32 / 255.0).collect();
    Raster::from_data(width, height, channels, data).unwrap()
}

#[test]
fn round_trips_every_encoding_and_channel_count() {
    let dir = TempDir::new("round");
    for channels in 1..=4u8 {
        let r = ramp(5, 3, channels);
        for (name, enc) in [("a.png", Encoding::U8), ("b.png", Encoding::U16), ("c.exr", Encoding::F32)] {
            let p = dir.join(&format!("{channels}{name}"));
            write_raster(&p, &r, enc).unwrap();
            let back = read_raster(&p, &Limits::default()).unwrap();
            assert_eq!((back.width, back.height, back.channels), (5, 3, channels), "{name}");
            // Values are multiples of 1/255: exact in U8, and within f32 rounding in U16.
            for (a, b) in r.data.iter().zip(&back.data) {
                assert!((a - b).abs() < 1e-6, "{name} {channels}: {a} vs {b}");
            }
        }
    }
}

#[test]
fn one_image_is_one_file_byte_for_byte() {
    // Many 64² tiles, compressed on several threads: the file must not depend on which finished
    // first (an EXR with unspecified line order did, run to run).
    let dir = TempDir::new("same");
    let n = 300u32;
    let data = (0..n * n * 4).map(|k| ((k as f32) * 0.618).fract()).collect();
    let r = Raster::from_data(n, n, 4, data).unwrap();
    for (name, enc) in [("a.exr", Encoding::F32), ("a.png", Encoding::U16)] {
        let files: Vec<Vec<u8>> = (0..4)
            .map(|k| {
                let p = dir.join(&format!("{k}{name}"));
                write_raster(&p, &r, enc).unwrap();
                std::fs::read(&p).unwrap()
            })
            .collect();
        assert!(files.windows(2).all(|w| w[0] == w[1]), "{name}: the same raster wrote different files");
        let back = read_raster(&dir.join(&format!("0{name}")), &Limits::default()).unwrap();
        assert_eq!(back.data.len(), r.data.len());
    }
}

#[test]
fn u16_and_f32_keep_fine_values() {
    let dir = TempDir::new("fine");
    let r = Raster::from_data(4, 1, 1, vec![0.0, 1.0 / 65535.0, 0.123_456_7, 1.0]).unwrap();
    let p16 = dir.join("x.png");
    write_raster(&p16, &r, Encoding::U16).unwrap();
    let b = read_raster(&p16, &Limits::default()).unwrap();
    assert_eq!(b.data[1], 1.0 / 65535.0);
    assert!((b.data[2] - 0.123_456_7).abs() <= 0.5 / 65535.0);
    let pexr = dir.join("x.exr");
    let wild = Raster::from_data(2, 1, 2, vec![-3.5, 1e-9, 7.25, 1e20]).unwrap();
    write_raster(&pexr, &wild, Encoding::F32).unwrap();
    assert_eq!(read_raster(&pexr, &Limits::default()).unwrap(), wild);
    // U8 rounds to nearest and clamps.
    let p8 = dir.join("y.png");
    let r8 = Raster::from_data(4, 1, 1, vec![0.5, 0.501_96, -1.0, 2.0]).unwrap();
    write_raster(&p8, &r8, Encoding::U8).unwrap();
    let b8 = read_raster(&p8, &Limits::default()).unwrap();
    assert_eq!(b8.data, vec![128.0 / 255.0, 128.0 / 255.0, 0.0, 1.0]);
}

#[test]
fn rows_are_flipped_so_the_file_top_is_v_one() {
    let dir = TempDir::new("flip");
    // Row 0 (v = 0) low, the rest high.
    let field = HeightField::from_fn(3, 4, |_, j| if j == 0 { 0.0 } else { 1.0 }).unwrap();
    let p = dir.join("h.png");
    write_raster(&p, &Raster::from_height(&field), Encoding::U8).unwrap();
    // Decode with image directly: the file's LAST row is the low one.
    let img = image::open(&p).unwrap().to_luma8();
    assert_eq!(img.get_pixel(0, 3).0, [0]);
    assert_eq!(img.get_pixel(0, 0).0, [255]);
    let back = read_height(&p, &HeightReadOptions::default()).unwrap();
    assert_eq!(back, field);
    // The same for EXR.
    let pe = dir.join("h.exr");
    write_raster(&pe, &Raster::from_height(&field), Encoding::F32).unwrap();
    assert_eq!(read_height(&pe, &HeightReadOptions::default()).unwrap(), field);
}

#[test]
fn heights_channels_depth_and_ranges() {
    let dir = TempDir::new("height");
    let r = Raster::from_data(2, 1, 4, vec![1.0, 0.0, 0.0, 0.25, 0.0, 1.0, 0.5, 0.75]).unwrap();
    let p = dir.join("c.png");
    write_raster(&p, &r, Encoding::U16).unwrap();
    let opts = |channel| HeightReadOptions { channel, ..Default::default() };
    let lum = read_height(&p, &opts(HeightChannel::Luminance)).unwrap();
    assert!((lum.as_slice()[0] - 0.2126).abs() < 1e-4);
    assert!((lum.as_slice()[1] - (0.7152 + 0.0361)).abs() < 1e-4);
    assert_eq!(read_height(&p, &opts(HeightChannel::Green)).unwrap().as_slice(), &[0.0, 1.0]);
    let a = read_height(&p, &opts(HeightChannel::Alpha)).unwrap();
    assert!((a.as_slice()[1] - 0.75).abs() < 1e-4);
    let depth = read_height(&p, &HeightReadOptions { channel: HeightChannel::Red, depth: true, ..Default::default() })
        .unwrap();
    assert_eq!(depth.as_slice(), &[0.0, 1.0]);
    // Gray without alpha: the alpha channel is missing.
    let g = dir.join("g.png");
    write_raster(&g, &ramp(2, 2, 1), Encoding::U8).unwrap();
    assert!(matches!(read_height(&g, &opts(HeightChannel::Alpha)), Err(IoError::MissingChannel { .. })));
    assert_eq!(read_height(&g, &opts(HeightChannel::Blue)).unwrap().as_slice(), &ramp(2, 2, 1).data[..]);

    // EXR out of range: refused by default, clamped or normalised on request.
    let e = dir.join("e.exr");
    write_raster(&e, &Raster::from_data(3, 1, 1, vec![-1.0, 0.5, 3.0]).unwrap(), Encoding::F32).unwrap();
    let err = read_height(&e, &HeightReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::OutOfRange { x: 0, y: 0, .. }), "{err}");
    assert!(err.to_string().contains("e.exr"));
    let range = |range| HeightReadOptions { range, ..Default::default() };
    assert_eq!(read_height(&e, &range(HeightRange::Clamp)).unwrap().as_slice(), &[0.0, 0.5, 1.0]);
    assert_eq!(read_height(&e, &range(HeightRange::Normalize)).unwrap().as_slice(), &[0.0, 0.375, 1.0]);
}

#[test]
fn gray_files_read_as_their_raster_reads() {
    // read_height takes a gray raster's samples as the field directly; the general path picks
    // them one by one: the same fields and the same errors, for every option.
    let dir = TempDir::new("gray");
    let png = dir.join("g.png");
    write_raster(&png, &ramp(5, 3, 1), Encoding::U16).unwrap();
    let exr = dir.join("g.exr");
    write_raster(&exr, &Raster::from_data(3, 2, 1, vec![-0.5, 0.25, 1.0, 0.0, 2.0, 0.75]).unwrap(), Encoding::F32).unwrap();
    let channels = [HeightChannel::Luminance, HeightChannel::Red, HeightChannel::Green, HeightChannel::Blue, HeightChannel::Alpha];
    for path in [&png, &exr] {
        for channel in channels {
            for range in [HeightRange::Reject, HeightRange::Clamp, HeightRange::Normalize] {
                for depth in [false, true] {
                    let opts = HeightReadOptions { channel, range, depth, ..Default::default() };
                    let direct = read_height(path, &opts);
                    let picked = height_from_raster(path, &read_raster(path, &opts.limits).unwrap(), &opts);
                    let what = format!("{} {channel:?} {range:?} {depth}", path.display());
                    match (direct, picked) {
                        (Ok(a), Ok(b)) => assert_eq!(a, b, "{what}"),
                        (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{what}"),
                        (a, b) => panic!("{what}: {a:?} against {b:?}"),
                    }
                }
            }
        }
    }
}

#[test]
fn nan_and_infinity_in_exr_are_refused() {
    let dir = TempDir::new("nan");
    // write_raster refuses non-finite values itself, so build the file with exr directly.
    use exr::prelude::{AnyChannel, AnyChannels, FlatSamples, Image, Layer, LayerAttributes, SmallVec, WritableImage};
    for bad in [f32::NAN, f32::INFINITY] {
        let p = dir.join("n.exr");
        let ch = AnyChannel::new("Y", FlatSamples::F32(vec![0.5, bad, 0.5, 0.5]));
        let mut list = SmallVec::new();
        list.push(ch);
        Image::from_layer(Layer::new((2, 2), LayerAttributes::default(), exr::prelude::Encoding::UNCOMPRESSED, AnyChannels::sort(list)))
            .write()
            .to_file(&p)
            .unwrap();
        let err = read_height(&p, &HeightReadOptions { range: HeightRange::Clamp, ..Default::default() }).unwrap_err();
        // Pixel (1, 0) from the top-left is the second value stored.
        assert!(matches!(err, IoError::NotFinite { x: 1, y: 0, .. }), "{err}");
    }
    let r = Raster::from_data(1, 1, 1, vec![f32::NAN]).unwrap();
    assert!(matches!(write_raster(&dir.join("w.exr"), &r, Encoding::F32), Err(IoError::NotFinite { .. })));
    assert!(dir.entries().iter().all(|e| !e.starts_with(".w.exr")) && !dir.join("w.exr").exists());
}

#[test]
fn limits_refuse_a_huge_header_without_allocating() {
    let dir = TempDir::new("limits");
    // A PNG header that claims 100000 x 100000 RGBA pixels, followed by nothing.
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
    png.extend_from_slice(&13u32.to_be_bytes());
    png.extend_from_slice(&ihdr);
    png.extend_from_slice(&crc32(&ihdr).to_be_bytes());
    let p = dir.join("huge.png");
    std::fs::write(&p, &png).unwrap();
    let err = read_raster(&p, &Limits::default()).unwrap_err();
    assert!(matches!(err, IoError::TooLarge { .. }), "{err}");
    assert!(err.to_string().contains("huge.png") && err.to_string().contains("larger than allowed"));

    // Small limits refuse real files too, PNG and EXR alike, from the header.
    let tight = Limits { max_width: 4, max_height: 4, max_bytes: 1 << 20 };
    for name in ["s.png", "s.exr"] {
        let q = dir.join(name);
        let enc = if name.ends_with("png") { Encoding::U8 } else { Encoding::F32 };
        write_raster(&q, &ramp(5, 2, 3), enc).unwrap();
        assert!(matches!(read_raster(&q, &tight), Err(IoError::TooLarge { .. })), "{name}");
        let bytes = Limits { max_bytes: 10, ..Limits::default() };
        assert!(matches!(read_raster(&q, &bytes), Err(IoError::TooLarge { .. })), "{name}");
        assert!(read_raster(&q, &Limits::default()).is_ok());
    }
}

/// PNG's CRC-32, so the test's hand-made header is well formed.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xffff_ffffu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xedb8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

#[test]
fn truncated_and_foreign_files_give_errors() {
    let dir = TempDir::new("trunc");
    for (name, enc) in [("t.png", Encoding::U16), ("t.exr", Encoding::F32)] {
        let p = dir.join(name);
        write_raster(&p, &ramp(64, 64, 3), enc).unwrap();
        let full = std::fs::read(&p).unwrap();
        for cut in [full.len() / 2, 40, 9] {
            let q = dir.join(&format!("cut{cut}{name}"));
            std::fs::write(&q, &full[..cut]).unwrap();
            let err = read_raster(&q, &Limits::default()).unwrap_err();
            assert!(
                matches!(err, IoError::Decode { .. } | IoError::Io { .. }),
                "{name} cut at {cut}: {err}"
            );
            assert!(!err.to_string().contains('\n'));
        }
    }
    let j = dir.join("t.jpg");
    std::fs::write(&j, [0xff, 0xd8, 0xff, 0xe0, 0, 16]).unwrap();
    assert!(read_raster(&j, &Limits::default()).is_err());
    let t = dir.join("t.txt");
    std::fs::write(&t, b"hello there").unwrap();
    assert!(matches!(read_raster(&t, &Limits::default()), Err(IoError::UnsupportedFormat { .. })));
    let e = dir.join("empty.png");
    std::fs::write(&e, b"").unwrap();
    assert!(matches!(read_raster(&e, &Limits::default()), Err(IoError::Decode { .. })));
    let err = read_raster(&dir.join("missing.png"), &Limits::default()).unwrap_err();
    assert!(matches!(&err, IoError::Io { op: FileOp::Read, source, .. } if source.kind() == std::io::ErrorKind::NotFound), "{err:?}");
    assert!(err.to_string().ends_with("missing.png: cannot read"), "{err}");
    assert!(chain(&err).starts_with(&format!("{}: cannot read: ", dir.join("missing.png").display())), "{}", chain(&err));
}

#[test]
fn jpeg_reads_as_linear_values() {
    let dir = TempDir::new("jpeg");
    let p = dir.join("g.jpg");
    let img = image::GrayImage::from_fn(16, 16, |_, y| image::Luma([if y < 8 { 200 } else { 50 }]));
    img.save(&p).unwrap();
    let r = read_raster(&p, &Limits::default()).unwrap();
    assert_eq!(r.channels, 1);
    // The file's top rows (200) are the raster's last rows; no sRGB decoding (200/255 = 0.784).
    let top = r.texel(0, 15).unwrap()[0];
    let bottom = r.texel(0, 0).unwrap()[0];
    assert!((top - 200.0 / 255.0).abs() < 0.03 && (bottom - 50.0 / 255.0).abs() < 0.03, "{top} {bottom}");
}

#[test]
fn mismatched_formats_are_refused_before_writing() {
    let dir = TempDir::new("mismatch");
    let r = ramp(2, 2, 3);
    assert!(matches!(write_raster(&dir.join("a.png"), &r, Encoding::F32), Err(IoError::EncodingMismatch { .. })));
    assert!(matches!(write_raster(&dir.join("a.exr"), &r, Encoding::U8), Err(IoError::EncodingMismatch { .. })));
    assert!(matches!(write_raster(&dir.join("a.tif"), &r, Encoding::U8), Err(IoError::UnknownExtension { .. })));
    assert!(matches!(write_raster(&dir.join("noext"), &r, Encoding::U8), Err(IoError::UnknownExtension { .. })));
    let bad = Raster { width: 2, height: 2, channels: 3, data: vec![0.0; 5] };
    assert!(matches!(write_raster(&dir.join("b.png"), &bad, Encoding::U8), Err(IoError::BadRaster(_))));
    assert!(Raster::new(0, 1, 1).is_err() && Raster::new(1, 1, 5).is_err());
    assert!(dir.entries().is_empty(), "{:?}", dir.entries());
}

#[test]
fn failed_writes_leave_no_file_and_no_temp() {
    let dir = TempDir::new("atomic");
    let p = dir.join("out.png");
    let err = write_atomic(&p, |f| {
        f.write_all(b"half")?;
        Err(std::io::Error::other("disk on fire"))
    })
    .unwrap_err();
    // The message names the file and the act; the writer's own error is the source, said once.
    assert!(matches!(err, IoError::Io { op: FileOp::Write, .. }), "{err:?}");
    assert!(err.to_string().ends_with("out.png: cannot write"), "{err}");
    assert!(chain(&err).ends_with("out.png: cannot write: disk on fire"), "{}", chain(&err));
    assert!(dir.entries().is_empty(), "{:?}", dir.entries());
    // An existing file keeps its content when a rewrite fails.
    std::fs::write(&p, b"old").unwrap();
    assert!(write_atomic(&p, |_| Err(std::io::Error::other("no"))).is_err());
    assert_eq!(std::fs::read(&p).unwrap(), b"old");
    assert_eq!(dir.entries(), vec!["out.png".to_string()]);
    // A panic inside the writer removes the temp file too.
    let q = dir.join("panic.png");
    let caught = std::panic::catch_unwind(|| {
        let _ = write_atomic(&q, |_| panic!("boom"));
    });
    assert!(caught.is_err());
    assert_eq!(dir.entries(), vec!["out.png".to_string()]);
    // A folder that does not exist is an error naming the file.
    let missing = dir.join("no/such/dir/x.png");
    assert!(matches!(write_raster(&missing, &ramp(1, 1, 1), Encoding::U8), Err(IoError::Io { .. })));
    // A success replaces the content whole.
    write_atomic(&p, |f| f.write_all(b"new")).unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"new");
    assert_eq!(dir.entries(), vec!["out.png".to_string()]);
}

#[test]
fn output_equal_to_input_is_refused() {
    let dir = TempDir::new("same");
    let a = dir.join("a.png");
    std::fs::write(&a, b"x").unwrap();
    let dotted = dir.0.join(".").join("a.png");
    assert!(matches!(ensure_not_input(&dotted, &[&a]), Err(IoError::OutputIsInput { .. })));
    assert!(ensure_not_input(&dir.join("b.png"), &[&a]).is_ok());
    assert!(ensure_not_input(&dir.join("b.png"), &[&dir.join("missing.png")]).is_ok());
    #[cfg(unix)]
    {
        let link = dir.join("link.png");
        std::os::unix::fs::symlink(&a, &link).unwrap();
        assert!(ensure_not_input(&link, &[&a]).is_err());
        let hard = dir.join("hard.png");
        std::fs::hard_link(&a, &hard).unwrap();
        assert!(ensure_not_input(&hard, &[&a]).is_err());
    }
}

#[test]
fn every_png_compression_level_writes_the_same_pixels() {
    // A smooth gradient with some texture: compressible, so the levels differ in size.
    let (w, h) = (64u32, 48u32);
    let data: Vec<f32> = (0..w * h * 3)
        .map(|k| {
            let t = k / 3;
            ((t % w) as f32 / w as f32 + 0.1 * ((k % 3) as f32) + 0.05 * ((t / w) % 5) as f32).fract()
        })
        .collect();
    let raster = Raster::from_data(w, h, 3, data).unwrap();
    let dir = std::env::temp_dir().join(format!("relief-io-png-levels-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut sizes = Vec::new();
    let mut decoded = Vec::new();
    for level in PngCompression::ALL {
        for encoding in [Encoding::U8, Encoding::U16] {
            let path = dir.join(format!("{}-{encoding:?}.png", level.name()));
            write_raster_with(&path, &raster, encoding, &WriteOptions { png: level }).unwrap();
            let back = read_raster(&path, &Limits::default()).unwrap();
            decoded.push((encoding, back.data));
            if encoding == Encoding::U8 {
                sizes.push(std::fs::metadata(&path).unwrap().len());
            }
        }
    }
    for (encoding, data) in &decoded {
        let first = &decoded.iter().find(|(e, _)| e == encoding).unwrap().1;
        assert_eq!(data, first, "{encoding:?}: the level changes the file, never the pixels");
    }
    assert!(sizes[2] <= sizes[0], "best ({}) is no larger than fast ({})", sizes[2], sizes[0]);
    // write_raster is the default options: fast.
    let path = dir.join("default.png");
    write_raster(&path, &raster, Encoding::U8).unwrap();
    assert_eq!(std::fs::metadata(&path).unwrap().len(), sizes[0]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn png_samples_write_the_file_the_raster_path_writes() {
    let dir = TempDir::new("samples");
    let (w, h) = (7u32, 5u32);
    for channels in 1..=4u8 {
        let n = (w * h) as usize * usize::from(channels);
        let bytes: Vec<u8> = (0..n).map(|k| (k * 37 % 256) as u8).collect();
        let words: Vec<u16> = (0..n).map(|k| (k * 4099 % 65536) as u16).collect();
        for (samples, encoding, values) in [
            (PngSamples::U8(&bytes), Encoding::U8, bytes.iter().map(|&b| f32::from(b) / 255.0).collect::<Vec<_>>()),
            (PngSamples::U16(&words), Encoding::U16, words.iter().map(|&b| f32::from(b) / 65535.0).collect()),
        ] {
            let (a, b) = (dir.join("samples.png"), dir.join("raster.png"));
            write_png_samples(&a, w, h, channels, samples, &WriteOptions::default()).unwrap();
            let raster = Raster::from_data(w, h, channels, values).unwrap();
            write_raster(&b, &raster, encoding).unwrap();
            assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "{channels} {encoding:?}");
        }
    }
    // Wrong counts and extensions are refused, nothing written.
    let short = write_png_samples(&dir.join("short.png"), w, h, 3, PngSamples::U8(&[0; 4]), &WriteOptions::default());
    assert!(matches!(short, Err(IoError::BadRaster(_))), "{short:?}");
    let exr = write_png_samples(&dir.join("x.exr"), 1, 1, 1, PngSamples::U8(&[0]), &WriteOptions::default());
    assert!(matches!(exr, Err(IoError::UnknownExtension { .. })), "{exr:?}");
    assert!(!dir.join("short.png").exists() && !dir.join("x.exr").exists());
}
