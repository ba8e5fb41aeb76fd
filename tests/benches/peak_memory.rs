//! Peak memory of relief's stages on large inputs, as `cargo xtask bench` reports it: a 16384²
//! height map through `relief normal`'s steps, and a 5M-triangle mesh through MikkTSpace tangents
//! (the library alone, and `relief tangents`' GLB read, tangents, write).
//!
//! Each case runs in a fresh child process (this binary again, with `RELIEF_PEAK_CASE` set), which
//! prints its own `VmHWM` (peak resident set, from `/proc/self/status`) when the case is done: one
//! case's allocations cannot hide another's, and the input files are written by the parent, so
//! their making is not counted. The goal is to stay well under a 24 GiB machine.
//!
//! Sizes: `RELIEF_PEAK_SIZE` (height map side, default 16384) and `RELIEF_PEAK_TRIANGLES`
//! (default 5 000 000). A filter argument runs only the cases whose name contains it. Linux only
//! (procfs); elsewhere it says so and measures nothing. Horizon baking is not included: its
//! 16384² bake takes hours on a 2-core machine (see relief-horizon's own bench).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use relief_field::{Edge, HeightField, Surface};
use relief_io::gltf::{GltfFile, PrimitiveSpec, TangentOptions};
use relief_io::{Encoding, HeightReadOptions, PngSamples, Raster};
use relief_normal::{EncodedNormals, Filter, NormalEncoding, NormalOptions, Threads, YConvention};
use relief_tangent::{Faces, Mesh, Method};

const CASES: &[(&str, &str)] = &[
    ("baseline", "an empty case: the process's own start-up"),
    ("normal-png16", "relief normal: 16-bit PNG height map -> Sobel 3 -> 8-bit normal PNG"),
    ("mikktspace", "relief-tangent MikkTSpace + vertex split on an in-memory grid mesh"),
    ("tangents-glb", "relief tangents: read GLB -> MikkTSpace -> write GLB"),
];

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn main() {
    if let Ok(case) = std::env::var("RELIEF_PEAK_CASE") {
        child(&case);
        return;
    }
    if std::fs::read_to_string("/proc/self/status").is_err() {
        println!("peak_memory: no /proc/self/status here (not Linux); nothing measured");
        return;
    }
    // `cargo bench` passes `--bench`; anything else not starting with `-` filters the cases.
    let filters: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let chosen: Vec<_> = CASES.iter().filter(|(n, _)| filters.is_empty() || filters.iter().any(|f| n.contains(f.as_str()))).collect();
    if chosen.is_empty() {
        return;
    }
    let side = env_or("RELIEF_PEAK_SIZE", 16384) as u32;
    let triangles = env_or("RELIEF_PEAK_TRIANGLES", 5_000_000);
    // Grid of n x n vertices: 2 (n - 1)^2 triangles, the first size at or over the goal.
    let cells = ((triangles as f64 / 2.0).sqrt().ceil() as u32).max(1);
    let dir = std::env::temp_dir().join(format!("relief-peak-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp folder");

    println!("peak memory, one fresh process per case (VmHWM from /proc/self/status):");
    println!("{:<14} {:<34} {:>10} {:>9}  what", "case", "input", "peak RSS", "time");
    for (name, what) in chosen {
        let input = match *name {
            "normal-png16" => {
                let p = dir.join("height.png");
                if !p.exists() {
                    write_height_png(&p, side);
                }
                format!("{side}x{side} height map")
            }
            "tangents-glb" => {
                let p = dir.join("grid.glb");
                if !p.exists() {
                    let glb = GltfFile::from_primitives(&[PrimitiveSpec::new(&grid(cells))]);
                    glb.write(&p).expect("write the GLB input");
                }
                format!("{} triangles, {} vertices", 2 * u64::from(cells).pow(2), u64::from(cells + 1).pow(2))
            }
            "mikktspace" => format!("{} triangles, {} vertices", 2 * u64::from(cells).pow(2), u64::from(cells + 1).pow(2)),
            _ => String::new(),
        };
        let out = Command::new(std::env::current_exe().expect("own path"))
            .env("RELIEF_PEAK_CASE", name)
            .env("RELIEF_PEAK_DIR", &dir)
            .env("RELIEF_PEAK_CELLS", cells.to_string())
            .output()
            .expect("the case runs");
        let text = String::from_utf8_lossy(&out.stdout);
        let field = |key: &str| text.lines().find_map(|l| l.strip_prefix(key)).map(str::trim).map(String::from);
        match (out.status.success(), field("peak_kib:"), field("seconds:")) {
            (true, Some(kib), Some(secs)) => {
                let kib: f64 = kib.parse().unwrap_or(f64::NAN);
                println!("{name:<14} {input:<34} {:>6.0} MiB {secs:>7} s  {what}", kib / 1024.0);
                if let Some(steps) = field("steps:") {
                    println!("{:<14} steps: {steps}", "");
                }
            }
            _ => println!("{name:<14} {input:<34} FAILED ({}): {}", out.status, String::from_utf8_lossy(&out.stderr).trim()),
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A smooth 16-bit height map of `side²`, written by relief-io.
fn write_height_png(path: &Path, side: u32) {
    let n = side as usize;
    let data: Vec<f32> = (0..n * n)
        .map(|k| {
            let (x, y) = ((k % n) as f32 / n as f32, (k / n) as f32 / n as f32);
            0.5 + 0.25 * (40.0 * x).sin() * (33.0 * y).cos()
        })
        .collect();
    let raster = Raster::from_data(side, side, 1, data).expect("raster");
    relief_io::write_raster(path, &raster, Encoding::U16).expect("write the height map");
}

/// A wavy grid of `cells²` quads as `2 cells²` triangles, with normals and UVs.
fn grid(cells: u32) -> Mesh {
    let n = cells + 1;
    let mut m = Mesh { faces: Faces::Triangles, ..Default::default() };
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f32 / cells as f32, j as f32 / cells as f32);
            m.positions.push([u, v, 0.02 * (20.0 * u).sin() * (20.0 * v).cos()]);
            let (dx, dy) = (0.4 * (20.0 * u).cos() * (20.0 * v).cos(), -0.4 * (20.0 * u).sin() * (20.0 * v).sin());
            let len = (dx * dx + dy * dy + 1.0f32).sqrt();
            m.normals.push([-dx / len, -dy / len, 1.0 / len]);
            m.uvs.push([u, v]);
        }
    }
    for j in 0..cells {
        for i in 0..cells {
            let a = j * n + i;
            m.indices.extend_from_slice(&[a, a + 1, a + n + 1, a, a + n + 1, a + n]);
        }
    }
    m
}

/// Runs one case and prints its peak resident set and time.
fn child(case: &str) {
    let dir = PathBuf::from(std::env::var_os("RELIEF_PEAK_DIR").expect("RELIEF_PEAK_DIR"));
    let cells: u32 = std::env::var("RELIEF_PEAK_CELLS").ok().and_then(|v| v.parse().ok()).unwrap_or(1);
    let t = Instant::now();
    match case {
        "baseline" => {}
        "normal-png16" => {
            // `relief normal height.png -o normal.png` (Sobel 3, clamp, Y+, 8-bit), step by step,
            // each step timed (as `relief normal --timings` reports them).
            let mut steps: Vec<(&str, f64)> = Vec::new();
            let mut clock = Instant::now();
            let mut step = |name, clock: &mut Instant| {
                steps.push((name, clock.elapsed().as_secs_f64()));
                *clock = Instant::now();
            };
            let field: HeightField = relief_io::read_height(&dir.join("height.png"), &HeightReadOptions::default()).expect("read");
            let surface = Surface::new(field, 0.02, Edge::Clamp).expect("surface");
            step("decode", &mut clock);
            let map = relief_normal::normal_map(&surface, &NormalOptions { filter: Filter::Sobel3, depth: false, threads: Threads::All });
            drop(surface);
            step("filter", &mut clock);
            let (w, h) = (map.width(), map.height());
            let encoded = map.encode(NormalEncoding::Rgb8, YConvention::Up);
            drop(map);
            step("encode", &mut clock);
            let EncodedNormals::U8 { data, .. } = &encoded else { panic!("8-bit samples") };
            let options = relief_io::WriteOptions::default();
            relief_io::write_png_samples(&dir.join("normal.png"), w, h, 3, PngSamples::U8(data), &options).expect("write");
            step("write", &mut clock);
            let total: f64 = steps.iter().map(|s| s.1).sum();
            let parts: Vec<String> =
                steps.iter().map(|(n, t)| format!("{n} {t:.2} s ({:.0}%)", 100.0 * t / total)).collect();
            println!("steps: {}", parts.join(", "));
        }
        "mikktspace" => {
            let mesh = grid(cells);
            let split = relief_tangent::tangent_mesh(&mesh, Method::MikkTSpace).expect("tangents");
            assert_eq!(split.tangents.len(), split.mesh.positions.len());
        }
        "tangents-glb" => {
            let mut file = GltfFile::read(&dir.join("grid.glb")).expect("read");
            file.add_tangents(TangentOptions::default()).expect("tangents");
            file.write(&dir.join("out.glb")).expect("write");
        }
        other => panic!("no case {other}"),
    }
    let seconds = t.elapsed().as_secs_f64();
    let status = std::fs::read_to_string("/proc/self/status").expect("procfs");
    let kib = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .expect("VmHWM in /proc/self/status");
    println!("peak_kib: {kib}");
    println!("seconds: {seconds:.1}");
}
