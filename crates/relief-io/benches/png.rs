//! PNG compression levels: the time to write a normal map and the size it takes, for the choice
//! of relief's default (`PngCompression::Fast`). Ratios within one run are what count.

use std::time::{Duration, Instant};

use relief_io::{Encoding, PngCompression, Raster, WriteOptions, write_raster_with};

/// Two 1024² RGB normal maps, encoded as relief writes them (`n * 0.5 + 0.5`), from procedural
/// heights by central differences: smooth bricks (large flat faces, which deflate well) and
/// rocks with noise (detail everywhere, as in scanned or sculpted maps).
fn normal_maps(size: u32) -> Vec<(&'static str, Raster)> {
    use relief_field::procedural::{Bricks, Rocks};
    let fields = [
        ("bricks", Bricks::default().generate(size, size).expect("bricks")),
        ("rocks", Rocks::default().generate(size, size).expect("rocks")),
    ];
    fields
        .into_iter()
        .map(|(name, f)| {
            let at = |i: i64, j: i64| f.get(i.rem_euclid(i64::from(size)) as u32, j.rem_euclid(i64::from(size)) as u32).unwrap_or(0.0);
            let s = 0.03 * size as f32;
            let data = (0..i64::from(size * size))
                .flat_map(|k| {
                    let (i, j) = (k % i64::from(size), k / i64::from(size));
                    let (dx, dy) = (s * 0.5 * (at(i + 1, j) - at(i - 1, j)), s * 0.5 * (at(i, j + 1) - at(i, j - 1)));
                    let t = 1.0 / (dx * dx + dy * dy + 1.0).sqrt();
                    [-dx * t * 0.5 + 0.5, -dy * t * 0.5 + 0.5, t * 0.5 + 0.5]
                })
                .collect();
            (name, Raster::from_data(size, size, 3, data).expect("size * size texels"))
        })
        .collect()
}

fn best_of(runs: usize, mut f: impl FnMut()) -> Duration {
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn table() {
    let dir = std::env::temp_dir().join(format!("relief-io-png-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    println!("\nPNG levels, 1024x1024 RGB8 normal maps, best of 5:");
    for (name, raster) in normal_maps(1024) {
        let mut fast = None;
        for level in PngCompression::ALL {
            let path = dir.join(format!("{name}-{}.png", level.name()));
            let opts = WriteOptions { png: level };
            let t = best_of(5, || write_raster_with(&path, &raster, Encoding::U8, &opts).expect("written"));
            let size = std::fs::metadata(&path).expect("written").len();
            let (t0, s0) = *fast.get_or_insert((t, size));
            println!(
                "{name:<7} {:<9} {:7.1} ms  {:8} bytes  time {:4.2}x fast's, size {:4.2}x fast's",
                level.name(),
                t.as_secs_f64() * 1e3,
                size,
                t.as_secs_f64() / t0.as_secs_f64(),
                size as f64 / s0 as f64
            );
        }
    }
    println!();
    let _ = std::fs::remove_dir_all(&dir);
}

fn main() {
    table();
    divan::main();
}

#[divan::bench(args = PngCompression::ALL.map(|l| l.name()), sample_count = 5, sample_size = 1)]
fn write_rocks_normal_map(bencher: divan::Bencher, level: &str) {
    let level = PngCompression::ALL.into_iter().find(|l| l.name() == level).expect("a level");
    let (_, raster) = normal_maps(1024).remove(1);
    let path = std::env::temp_dir().join(format!("relief-io-png-bench-{}-{}.png", std::process::id(), level.name()));
    let opts = WriteOptions { png: level };
    bencher.bench(|| write_raster_with(&path, &raster, Encoding::U8, &opts).expect("written"));
    let _ = std::fs::remove_file(&path);
}
