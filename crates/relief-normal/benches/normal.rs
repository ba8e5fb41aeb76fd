//! Benchmarks of the height-to-normal pass, with the accuracy table and the bandwidth ratio.
//!
//! Before divan runs, `main` prints
//! * the accuracy table: RMS and max angle (degrees) between each filter's normals and the exact
//!   normals of analytic fields, at 256^2 and 2048^2;
//! * the throughput table: MPixel/s of each filter on 4096^2, one thread and all threads, next to
//!   a plain pass that reads the same f32 heights and writes the same 12 bytes per texel, timed in
//!   the same run (best of several), and the ratio filter / plain pass. Each filter is timed twice:
//!   `normal_map_into` writing into a reused map (the same conditions as the plain pass, whose
//!   output buffer is reused too), and `normal_map`, which also pays for a fresh 200 MB buffer and
//!   its page faults.

use std::hint::black_box;
use std::time::{Duration, Instant};

use glam::Vec3;
use rayon::prelude::*;
use relief_field::{Edge, HeightField, Surface};
use relief_normal::analytic::table_fields;
use relief_normal::{Filter, NormalOptions, Threads, normal_map, normal_map_into};

const SIZE: u32 = 4096;

fn big_surface() -> Surface {
    let field = HeightField::from_fn(SIZE, SIZE, |i, j| {
        let (u, v) = (i as f32 / SIZE as f32, j as f32 / SIZE as f32);
        0.5 + 0.25 * (40.0 * u).sin() * (33.0 * v).cos() + 0.2 * ((i ^ j) & 7) as f32 / 7.0
    })
    .unwrap();
    Surface::new(field, 0.01, Edge::Wrap).unwrap()
}

/// The bandwidth bound: read every height once and write one `Vec3` per texel.
fn plain_pass(heights: &[f32], out: &mut [Vec3], w: usize, threads: Threads) {
    let row = |(src, dst): (&[f32], &mut [Vec3])| {
        for (d, &h) in dst.iter_mut().zip(src) {
            *d = Vec3::new(h, h, h);
        }
    };
    let rows = (16_384 / w).max(1) * w;
    match threads {
        Threads::Single => heights.chunks(rows).zip(out.chunks_mut(rows)).for_each(row),
        Threads::All => heights.par_chunks(rows).zip(out.par_chunks_mut(rows)).for_each(row),
    }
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

fn accuracy_table() {
    println!("Accuracy: angle between each filter's normal and the analytic normal (degrees), amplitude 0.05,");
    println!("texels at least 2 from the border; sin*sin with Wrap, the rest with Clamp.");
    for size in [256u32, 2048] {
        println!("\n{size}x{size}          {:>16} {:>16} {:>16} {:>16} {:>16}", "central", "sobel3", "sobel5", "scharr", "prewitt");
        println!("{:<18}{}", "field", " rms / max       ".repeat(5));
        for field in table_fields() {
            let surface = Surface::new(field.field(size, size), 0.05, field.edge()).unwrap();
            let mut line = format!("{:<18}", field.name());
            for filter in Filter::ALL {
                let map = normal_map(&surface, &NormalOptions { filter, ..Default::default() });
                let (rms, max) = field.angle_error(&surface, &map, 2);
                line += &format!(" {rms:>7.4}/{max:<8.4}");
            }
            println!("{line}");
        }
    }
}

fn throughput_table() {
    let surface = big_surface();
    let n = (SIZE as usize) * (SIZE as usize);
    let mp = n as f64 / 1e6;
    let mut out = vec![Vec3::ZERO; n];
    println!(
        "\nThroughput on {SIZE}x{SIZE} ({} threads), best of 5; plain pass = read f32 heights, write 12 bytes per texel",
        rayon::current_num_threads()
    );
    for threads in [Threads::Single, Threads::All] {
        let plain = best_of(5, || plain_pass(surface.field.as_slice(), black_box(&mut out), SIZE as usize, threads));
        let plain_rate = mp / plain.as_secs_f64();
        println!("{threads:?}: plain pass {plain_rate:8.1} MPixel/s");
        let mut map = normal_map(&surface, &NormalOptions::default());
        for filter in Filter::ALL {
            let opts = NormalOptions { filter, depth: false, threads };
            let reused = best_of(5, || normal_map_into(&surface, &opts, black_box(&mut map)));
            let fresh = best_of(5, || {
                black_box(normal_map(&surface, &opts));
            });
            let (reused, fresh) = (mp / reused.as_secs_f64(), mp / fresh.as_secs_f64());
            println!(
                "{threads:?}: {:<8} {reused:8.1} MPixel/s = {:5.1}% of the plain pass (reused map); {fresh:8.1} MPixel/s = {:5.1}% (fresh map); reused/fresh {:4.2}x",
                filter.name(),
                100.0 * reused / plain_rate,
                100.0 * fresh / plain_rate,
                reused / fresh
            );
        }
    }
    println!();
}

fn main() {
    accuracy_table();
    throughput_table();
    divan::main();
}

#[divan::bench(args = Filter::ALL, sample_count = 5, sample_size = 1)]
fn filter_all_threads(bencher: divan::Bencher, filter: Filter) {
    let surface = big_surface();
    bencher
        .counter(divan::counter::ItemsCount::new(SIZE as usize * SIZE as usize))
        .bench(|| normal_map(&surface, &NormalOptions { filter, depth: false, threads: Threads::All }));
}

#[divan::bench(args = Filter::ALL, sample_count = 5, sample_size = 1)]
fn filter_into_reused_all_threads(bencher: divan::Bencher, filter: Filter) {
    let surface = big_surface();
    let opts = NormalOptions { filter, depth: false, threads: Threads::All };
    let mut map = normal_map(&surface, &opts);
    bencher
        .counter(divan::counter::ItemsCount::new(SIZE as usize * SIZE as usize))
        .bench_local(|| normal_map_into(&surface, &opts, black_box(&mut map)));
}

#[divan::bench(args = Filter::ALL, sample_count = 3, sample_size = 1)]
fn filter_one_thread(bencher: divan::Bencher, filter: Filter) {
    let surface = big_surface();
    bencher
        .counter(divan::counter::ItemsCount::new(SIZE as usize * SIZE as usize))
        .bench(|| normal_map(&surface, &NormalOptions { filter, depth: false, threads: Threads::Single }));
}

#[divan::bench(args = [false, true], sample_count = 5, sample_size = 1)]
fn plain_same_bytes(bencher: divan::Bencher, all_threads: bool) {
    let threads = if all_threads { Threads::All } else { Threads::Single };
    let surface = big_surface();
    let mut out = vec![Vec3::ZERO; SIZE as usize * SIZE as usize];
    bencher
        .counter(divan::counter::ItemsCount::new(SIZE as usize * SIZE as usize))
        .bench_local(|| plain_pass(surface.field.as_slice(), black_box(&mut out), SIZE as usize, threads));
}
