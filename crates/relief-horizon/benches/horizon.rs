//! Bake speed (sweep vs march) and the validation table against ray-traced shadows.
//!
//! `main` first prints, from single timed runs in one process: the sweep/march ratio on a
//! 2048² field with 8 directions (the full-range march is quadratic per line, many minutes at
//! 2048² on 2 cores, so it is timed on 32 evenly spaced rows and scaled: under Wrap every row
//! costs the same), and the accuracy table (per D: mean and p95 horizon error,
//! lit/shadowed mismatch overall and outside a ±2° band) on flat fields and on a sphere. Then
//! divan measures both bakers on smaller fields. `RELIEF_BENCH_SIZE` changes the ratio's size.
//!
//! Before those, the sweep against a plain exact convex-hull sweep written here for comparison
//! ([`plain_sweep`]: one thread, one stack per line, one `atan` per output, only the 8 axis and
//! diagonal directions, whose lines run through texel centres), at 512² under Wrap: medians of
//! interleaved runs, relief's sweep on one thread and on all, and with 16 directions (half of
//! them other azimuths) per direction. `RELIEF_SWEEP_ONLY=1` prints only that table.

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

/// A plain exact sweep of a square Wrap surface in the 8 octant directions, into the map's layout
/// (texel-major, `sin(alpha)` per direction): per line of texel centres, the line twice over (one
/// period ahead, as relief's Wrap rays look), Timonen's hull stack from the far end back, and the
/// steepest slope to the hull's top per texel of the first period, through one `atan`.
fn plain_sweep(s: &Surface) -> Vec<f32> {
    let n = s.field.width() as usize;
    assert_eq!(s.field.height() as usize, n, "square fields only");
    let (data, amp) = (s.field.as_slice(), f64::from(s.amplitude()));
    let mut out = vec![0.0f32; n * n * 8];
    let (mut h, mut at, mut stack): (Vec<f64>, Vec<usize>, Vec<usize>) = (Vec::with_capacity(2 * n), Vec::with_capacity(2 * n), Vec::new());
    for k in 0..8u32 {
        let (c, sn) = Directions::Eight.direction(k);
        let step = |x: f64| if x > 0.1 { 1 } else if x < -0.1 { -1 } else { 0 };
        let (di, dj) = (step(c), step(sn));
        // Texel steps per UV unit along the ray (n for an axis, n / sqrt 2 for a diagonal).
        let per_uv = n as f64 * c.abs().max(sn.abs());
        for line in 0..n {
            // The line through (0, line) (rows) or (line, 0) (columns, and diagonals).
            let (mut i, mut j) = if dj == 0 { (0, line) } else { (line, 0) };
            h.clear();
            at.clear();
            for _ in 0..2 * n {
                let t = j * n + i;
                h.push(amp * f64::from(data[t]));
                at.push(t);
                i = (i as isize + di).rem_euclid(n as isize) as usize;
                j = (j as isize + dj).rem_euclid(n as isize) as usize;
            }
            stack.clear();
            for q in (0..2 * n).rev() {
                let hq = h[q];
                while stack.len() >= 2 {
                    let (t1, t2) = (stack[stack.len() - 1], stack[stack.len() - 2]);
                    // t2 (farther) at least as steep as t1 from q: t1 is hidden.
                    if (h[t2] - hq) * (t1 - q) as f64 >= (h[t1] - hq) * (t2 - q) as f64 {
                        stack.pop();
                    } else {
                        break;
                    }
                }
                if q < n {
                    let top = *stack.last().expect("a period of samples lies ahead");
                    let slope = ((h[top] - hq) / (top - q) as f64 * per_uv).max(0.0);
                    out[at[q] * 8 + k as usize] = slope.atan().sin() as f32;
                }
                stack.push(q);
            }
        }
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn sweep_vs_plain() {
    let n = 512;
    let s = surface(n);
    let (o8, o16) = (HorizonOptions::new(Directions::Eight), HorizonOptions::new(Directions::Sixteen));
    let threads = rayon::current_num_threads();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let time = |f: &dyn Fn()| {
        let t = Instant::now();
        f();
        t.elapsed().as_secs_f64()
    };
    let mut t: [Vec<f64>; 5] = Default::default();
    for _ in 0..7 {
        // Interleaved, so a noisy spell on this shared machine hits every column alike.
        t[0].push(time(&|| drop(std::hint::black_box(plain_sweep(&s)))));
        t[1].push(one.install(|| time(&|| drop(std::hint::black_box(bake(&s, &o8, Method::Sweep))))));
        t[2].push(time(&|| drop(std::hint::black_box(bake(&s, &o8, Method::Sweep)))));
        t[3].push(one.install(|| time(&|| drop(std::hint::black_box(bake(&s, &o16, Method::Sweep))))));
        t[4].push(time(&|| drop(std::hint::black_box(bake(&s, &o16, Method::Sweep)))));
    }
    let [plain, one8, all8, one16, all16] = t.map(median);
    let (ours, theirs) = (bake(&s, &o8, Method::Sweep), plain_sweep(&s));
    let differ = ours.as_slice().iter().zip(&theirs).filter(|(a, b)| a != b).count();
    let worst = ours.as_slice().iter().zip(&theirs).map(|(a, b)| (a.asin() - b.asin()).abs()).fold(0.0f32, f32::max);
    let ms = |x: f64| x * 1e3;
    println!("\nHorizon sweep vs a plain exact sweep, {n}x{n} wrap, medians of 7 interleaved runs ({threads} threads):");
    println!("| bake | directions | ms | per direction, ms | plain / this |");
    println!("|---|---|---|---|---|");
    println!("| plain sweep, 1 thread | 8 (axes, diagonals) | {:.1} | {:.2} | 1.00x |", ms(plain), ms(plain) / 8.0);
    println!("| relief sweep, 1 thread | 8 | {:.1} | {:.2} | {:.2}x |", ms(one8), ms(one8) / 8.0, plain / one8);
    println!("| relief sweep, {threads} threads | 8 | {:.1} | {:.2} | {:.2}x |", ms(all8), ms(all8) / 8.0, plain / all8);
    println!("| relief sweep, 1 thread | 16 (8 other azimuths) | {:.1} | {:.2} | {:.2}x per direction |", ms(one16), ms(one16) / 16.0, plain / 8.0 / (one16 / 16.0));
    println!("| relief sweep, {threads} threads | 16 | {:.1} | {:.2} | {:.2}x per direction |", ms(all16), ms(all16) / 16.0, plain / 8.0 / (all16 / 16.0));
    let (other1, other_all) = ((one16 - one8) / 8.0, (all16 - all8) / 8.0);
    println!("| relief sweep, 1 thread | the 8 other azimuths alone (16 less 8) | {:.1} | {:.2} | {:.2}x per direction |", ms(one16 - one8), ms(other1), plain / 8.0 / other1);
    println!("| relief sweep, {threads} threads | the 8 other azimuths alone | {:.1} | {:.2} | {:.2}x per direction |", ms(all16 - all8), ms(other_all), plain / 8.0 / other_all);
    println!("relief's 8-direction map against the plain sweep's: {differ} of {} values differ, worst {:.1e} degrees", theirs.len(), worst.to_degrees());
    println!();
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
    sweep_vs_plain();
    if std::env::var_os("RELIEF_SWEEP_ONLY").is_some() {
        return;
    }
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
