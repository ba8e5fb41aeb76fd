//! Bake speed (sweep vs march) and the validation table against ray-traced shadows.
//!
//! `main` first prints, from single timed runs in one process: the sweep/march ratio on a
//! 2048² field with 8 directions (the full-range march is quadratic per line, many minutes at
//! 2048² on 2 cores, so it is timed on 32 evenly spaced rows and scaled: under Wrap every row
//! costs the same), and the accuracy table (per D: mean and p95 horizon error,
//! lit/shadowed mismatch overall and outside a ±2° band) on flat fields and on a sphere. Then
//! divan measures both bakers on smaller fields. `RELIEF_BENCH_SIZE` changes the ratio's size.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use common::validate::{Stats, validate_flat, validate_sphere};
use relief_field::{Edge, Surface};
use relief_horizon::{Directions, HorizonOptions, Method, bake};

fn surface(n: u32) -> Surface {
    Surface::new(common::waves(n, n, 8, 6, 42), 0.02, Edge::Wrap).unwrap()
}

fn row(name: &str, d: Directions, s: &Stats) {
    println!(
        "| {name:<26} | {:>2} | {:>6.2} | {:>6.2} | {:>7.2} | {:>11.3} | {:>7.3} | {:>7.3} | {:>5.1} |",
        d.count(),
        s.score.mean_err,
        s.score.p95_err,
        100.0 * s.score.mismatch,
        100.0 * s.score.mismatch_outside_band,
        s.stored_mean_err,
        s.stored_max_err,
        s.score.mean_true,
    );
}

fn ratio() {
    let n: u32 = std::env::var("RELIEF_BENCH_SIZE").ok().and_then(|s| s.parse().ok()).unwrap_or(2048);
    let s = surface(n);
    let o = HorizonOptions::new(Directions::Eight);
    let threads = rayon::current_num_threads();
    let t = Instant::now();
    let sweep = bake(&s, &o, Method::Sweep);
    let t_sweep = t.elapsed().as_secs_f64();
    // The full-range march under Wrap costs the same for every row (each ray looks one period
    // ahead), so it is timed on 32 evenly spaced rows and scaled to the whole field; those rows
    // are also the ones compared with the sweep.
    let sample = n.min(32);
    let rows: Vec<u32> = (0..sample).map(|k| k * n / sample).collect();
    let t = Instant::now();
    let march = relief_horizon::march_rows(&s, &o, &rows).expect("rows inside the field");
    let t_rows = t.elapsed().as_secs_f64();
    let t_march = t_rows * f64::from(n) / f64::from(sample);
    let per_row = n as usize * 8;
    let diff = rows
        .iter()
        .enumerate()
        .flat_map(|(k, &j)| march[k * per_row..][..per_row].iter().zip(&sweep.as_slice()[j as usize * per_row..][..per_row]))
        .map(|(a, b)| (a.asin() - b.asin()).abs().to_degrees())
        .fold(0.0f32, f32::max);
    let how = if sample == n { "marched whole".to_string() } else { format!("marched on {sample} of {n} rows ({t_rows:.1} s), scaled") };
    println!(
        "horizon bake {n}x{n}, 8 directions, wrap, {threads} threads: sweep {t_sweep:.3} s, march {t_march:.1} s ({how}), \
         march/sweep = {:.0}x, largest difference on the marched rows {diff:.2e} degrees",
        t_march / t_sweep
    );
}

fn table() {
    println!();
    println!("Horizon maps vs ray-traced shadows (obvhs mesh, watertight rays); 4000 samples per row,");
    println!("lights 0..45° elevation, uniform azimuth; 'stored' = error at the stored azimuths only.");
    println!("| field                      |  D | mean ° |  p95 ° | mism. % | mism. % >2° | stored ° | max ° | mean α° |");
    println!("|----------------------------|----|--------|--------|---------|-------------|----------|-------|---------|");
    let fields = [
        ("smooth 96² wrap", Surface::new(common::waves(96, 96, 6, 3, 11), 0.03, Edge::Wrap).unwrap()),
        ("rough 96² clamp", Surface::new(common::waves(96, 96, 12, 10, 5), 0.02, Edge::Clamp).unwrap()),
        ("steep 96² wrap", Surface::new(common::waves(96, 96, 12, 10, 5), 0.06, Edge::Wrap).unwrap()),
    ];
    for (name, s) in &fields {
        for d in [Directions::Four, Directions::Eight, Directions::Sixteen] {
            let map = bake(s, &HorizonOptions::new(d), Method::Sweep);
            row(name, d, &validate_flat(s, &map, 4000, 100, 7));
        }
    }
    println!();
    println!("Sphere (field displaced along the normals, radius 1/pi, two tiles around: one UV unit = one");
    println!("unit of length at the equator), flat tangent-plane bake vs ray-traced, by latitude band:");
    println!("| latitude                   |  D | mean ° |  p95 ° | mism. % | mism. % >2° |        |       | mean α° |");
    let s = Surface::new(common::waves(64, 64, 6, 3, 11), 0.03, Edge::Wrap).unwrap();
    for d in [Directions::Eight, Directions::Sixteen] {
        let map = bake(&s, &HorizonOptions::new(d), Method::Sweep);
        for band in [(0.0, 20.0), (20.0, 45.0), (45.0, 70.0), (70.0, 90.0)] {
            let st = validate_sphere(&s, &map, band, 3000, 9);
            row(&format!("sphere |lat| {:.0}..{:.0}°", band.0, band.1), d, &st);
        }
    }
    println!();
}

fn main() {
    ratio();
    table();
    divan::main();
}

/// The sweep on growing fields, 8 directions.
#[divan::bench(args = [256, 512, 1024, 2048], sample_count = 5)]
fn sweep(bencher: divan::Bencher, n: u32) {
    let s = surface(n);
    let o = HorizonOptions::new(Directions::Eight);
    bencher.bench(|| bake(&s, &o, Method::Sweep));
}

/// The reference march (quadratic per texel row: kept small here; the 2048² run is timed above).
#[divan::bench(args = [128, 256, 512], sample_count = 2)]
fn march(bencher: divan::Bencher, n: u32) {
    let s = surface(n);
    let o = HorizonOptions::new(Directions::Eight);
    bencher.bench(|| bake(&s, &o, Method::March));
}
