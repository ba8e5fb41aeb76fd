//! Peak memory of relief's stages on large inputs, as `cargo xtask bench` reports it: the
//! `relief normal` and `relief horizon` commands themselves on 16-bit height maps of 8192², 16384²
//! and 32768² (the table #19 asks for), a 16384² height map through the whole-map library path
//! (`normal_map`, then encode: what `relief normal` did before it filtered by strips), and a
//! 5M-triangle mesh through MikkTSpace tangents (the library alone, and `relief tangents`' GLB
//! read, tangents, write).
//!
//! Each case runs in a fresh child process: the library cases in this binary again (with
//! `RELIEF_PEAK_CASE` set), which prints its own `VmHWM` (peak resident set, from
//! `/proc/self/status`) when the case is done; the command cases in the `relief` binary, whose
//! peak resident set `wait4` reports to a fresh process of this binary that starts it. One case's
//! allocations cannot hide another's, and the input
//! files are written by the parent, so their making is not counted. The goal is to stay well
//! under a 24 GiB machine.
//!
//! The command cases need the release binary: `cargo build --release -p relief-cli` (or name one
//! in `RELIEF_BIN`); without it they say so and measure nothing.
//!
//! Sizes: `RELIEF_PEAK_SIZES` (the command cases' height-map sides, default `8192,16384,32768`),
//! `RELIEF_PEAK_SIZE` (the library case's side, default 16384) and `RELIEF_PEAK_TRIANGLES`
//! (default 5 000 000). A filter argument runs only the cases whose name contains it. Linux only
//! (procfs); elsewhere it says so and measures nothing.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use relief_field::{Edge, HeightField, Surface};
use relief_io::gltf::{GltfFile, PrimitiveSpec, TangentOptions};
use relief_io::{HeightReadOptions, PngSamples};
use relief_normal::{EncodedNormals, Filter, NormalEncoding, NormalOptions, Threads, YConvention};
use relief_tangent::{Faces, Mesh, Method};

const CASES: &[(&str, &str)] = &[
    ("baseline", "an empty case: the process's own start-up"),
    ("normal-png16", "the whole-map library path: 16-bit PNG -> normal_map (Sobel 3) -> encode -> 8-bit PNG"),
    ("relief-normal", "`relief normal h.png -o n.png`: Sobel 3, 8-bit RGB PNG, by strips"),
    ("relief-horizon", "`relief horizon h.png -o hz`: 8 directions, sweep, two 8-bit RGBA PNGs, by direction"),
    ("strips-32k", "relief normal's strip path, decode limits raised to 32768² (the command stops at 16384²)"),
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
    let sizes: Vec<u32> = std::env::var("RELIEF_PEAK_SIZES")
        .ok()
        .map(|v| v.split(',').filter_map(|s| s.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![8192, 16384, 32768]);
    let mut table: Vec<(&str, u32, String)> = Vec::new();
    for (name, what) in chosen {
        if let Some(command) = name.strip_prefix("relief-") {
            let Some(bin) = relief_bin() else {
                println!("{name:<14} no relief binary: `cargo build --release -p relief-cli` (or set RELIEF_BIN); not measured");
                continue;
            };
            for &n in &sizes {
                let height = dir.join(format!("height-{n}.png"));
                if !height.exists() {
                    write_height_png(&height, n);
                }
                let cell = measure_command(&bin, command, &height, &dir);
                let input = format!("{n}x{n} 16-bit height map");
                match &cell {
                    Ok((kib, secs, steps)) => {
                        println!("{name:<14} {input:<34} {:>6.0} MiB {secs:>7.1} s  {what}", *kib as f64 / 1024.0);
                        if let Some(steps) = steps {
                            println!("{:<14} steps: {steps}", "");
                        }
                    }
                    Err(e) => println!("{name:<14} {input:<34} FAILED: {e}"),
                }
                table.push((command, n, match cell {
                    Ok((kib, secs, _)) => format!("{:.0} MiB, {secs:.1} s", kib as f64 / 1024.0),
                    // The decoders' default limit (16384²) refuses larger files from the header.
                    Err(e) if e.contains("larger than allowed") => "refused (decode limit)".into(),
                    Err(_) => "failed".into(),
                }));
            }
            continue;
        }
        let input = match *name {
            "normal-png16" => {
                let p = dir.join(format!("height-{side}.png"));
                if !p.exists() {
                    write_height_png(&p, side);
                }
                format!("{side}x{side} height map")
            }
            "strips-32k" => {
                let p = dir.join("height-32768.png");
                if !p.exists() {
                    write_height_png(&p, 32768);
                }
                "32768x32768 height map".to_string()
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
    if !table.is_empty() {
        println!();
        println!("relief's commands on 16-bit height maps: peak resident set and wall time");
        let mut header = format!("{:<16}", "command");
        for n in &sizes {
            header.push_str(&format!(" | {:>20}", format!("{n}²")));
        }
        println!("{header}");
        for command in ["normal", "horizon"] {
            let cells: Vec<&(&str, u32, String)> = table.iter().filter(|c| c.0 == command).collect();
            if cells.is_empty() {
                continue;
            }
            let mut line = format!("{:<16}", format!("relief {command}"));
            for n in &sizes {
                let cell = cells.iter().find(|c| c.1 == *n).map_or("-", |c| c.2.as_str());
                line.push_str(&format!(" | {cell:>20}"));
            }
            println!("{line}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The release `relief` binary: `RELIEF_BIN`, or the one beside this bench's own folder
/// (`target/release/relief` for `target/release/deps/peak_memory-*`).
fn relief_bin() -> Option<PathBuf> {
    if let Some(bin) = std::env::var_os("RELIEF_BIN") {
        return Some(PathBuf::from(bin));
    }
    let exe = std::env::current_exe().ok()?;
    let bin = exe.parent()?.parent()?.join(format!("relief{}", std::env::consts::EXE_SUFFIX));
    bin.exists().then_some(bin)
}

/// [`run_command`] from a fresh process of this binary (`RELIEF_PEAK_CASE=command`): a child's
/// peak resident set as `wait4` reports it starts from its parent's own high-water mark at the
/// fork (Linux carries it over the fork and the exec), and this parent has written gigabytes of
/// height maps; the fresh process has only its start-up's few MiB.
fn measure_command(bin: &Path, command: &str, height: &Path, dir: &Path) -> Result<(u64, f64, Option<String>), String> {
    let out = Command::new(std::env::current_exe().map_err(|e| e.to_string())?)
        .env("RELIEF_PEAK_CASE", "command")
        .env("RELIEF_BIN", bin)
        .env("RELIEF_PEAK_COMMAND", command)
        .env("RELIEF_PEAK_HEIGHT", height)
        .env("RELIEF_PEAK_DIR", dir)
        .output()
        .map_err(|e| e.to_string())?;
    let text = String::from_utf8_lossy(&out.stdout);
    let field = |key: &str| text.lines().find_map(|l| l.strip_prefix(key)).map(str::trim).map(String::from);
    if let Some(e) = field("error:") {
        return Err(e);
    }
    match (field("peak_kib:").and_then(|k| k.parse().ok()), field("seconds:").and_then(|s| s.parse().ok())) {
        (Some(kib), Some(secs)) => Ok((kib, secs, field("steps:"))),
        _ => Err(format!("{}: {}", out.status, String::from_utf8_lossy(&out.stderr).trim())),
    }
}

/// Runs `relief normal` or `relief horizon` on `height` into `dir`: its peak resident set in KiB
/// (from `wait4`), its wall time, and `relief normal --timings`' step line. The outputs are
/// removed afterwards (a 32768² set is gigabytes).
fn run_command(bin: &Path, command: &str, height: &Path, dir: &Path) -> Result<(u64, f64, Option<String>), String> {
    let out = dir.join("out");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).map_err(|e| e.to_string())?;
    let mut cmd = Command::new(bin);
    match command {
        "normal" => cmd.arg("normal").arg(height).arg("-o").arg(out.join("normal.png")).arg("--timings"),
        _ => cmd.arg("horizon").arg(height).arg("-o").arg(out.join("hz")).args(["--directions", "8"]),
    };
    cmd.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped());
    let t = Instant::now();
    let mut child = cmd.spawn().map_err(|e| format!("{}: {e}", bin.display()))?;
    // Read stderr before waiting (a full pipe would block the child), then reap it with wait4,
    // which alone reports the child's own peak resident set.
    let mut err = String::new();
    if let Some(mut pipe) = child.stderr.take() {
        use std::io::Read;
        let _ = pipe.read_to_string(&mut err);
    }
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: `rusage` is plain data that wait4 fills; `pid` is our own unreaped child (std's
    // `Child` is never waited on after this, and dropping it does not wait or kill).
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let got = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    let secs = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&out);
    if got != pid {
        return Err(format!("wait4: {}", std::io::Error::last_os_error()));
    }
    if !(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0) {
        return Err(format!("exit status {status}: {}", err.trim()));
    }
    // Linux reports ru_maxrss in KiB.
    let steps = err.lines().find_map(|l| l.strip_prefix("relief normal: ")).map(String::from);
    Ok((usage.ru_maxrss as u64, secs, steps))
}

/// A smooth 16-bit height map of `side²`, written by relief-io from its samples (2 GiB at
/// 32768², not the 4 GiB of a float raster and its copies).
fn write_height_png(path: &Path, side: u32) {
    let n = side as usize;
    // The same field as ever, `0.5 + 0.25 sin(40 x) cos(33 y)`, from a row and a column table.
    let sx: Vec<f32> = (0..n).map(|i| (40.0 * (i as f32 / n as f32)).sin()).collect();
    let cy: Vec<f32> = (0..n).map(|j| (33.0 * (j as f32 / n as f32)).cos()).collect();
    let mut data = vec![0u16; n * n];
    for (row, &c) in data.chunks_exact_mut(n).zip(&cy) {
        for (v, &s) in row.iter_mut().zip(&sx) {
            *v = ((0.5 + 0.25 * s * c).clamp(0.0, 1.0) * 65535.0).round() as u16;
        }
    }
    let options = relief_io::WriteOptions::default();
    relief_io::write_png_samples(path, side, side, 1, PngSamples::U16(&data), &options).expect("write the height map");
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
    if case == "command" {
        // The intermediate process of `measure_command`.
        let var = |k: &str| std::env::var_os(k).map(PathBuf::from).unwrap_or_else(|| panic!("{k}"));
        let command = std::env::var("RELIEF_PEAK_COMMAND").expect("RELIEF_PEAK_COMMAND");
        match run_command(&var("RELIEF_BIN"), &command, &var("RELIEF_PEAK_HEIGHT"), &var("RELIEF_PEAK_DIR")) {
            Ok((kib, secs, steps)) => {
                println!("peak_kib: {kib}");
                println!("seconds: {secs:.1}");
                if let Some(steps) = steps {
                    println!("steps: {steps}");
                }
            }
            Err(e) => println!("error: {e}"),
        }
        return;
    }
    let dir = PathBuf::from(std::env::var_os("RELIEF_PEAK_DIR").expect("RELIEF_PEAK_DIR"));
    let cells: u32 = std::env::var("RELIEF_PEAK_CELLS").ok().and_then(|v| v.parse().ok()).unwrap_or(1);
    let side = env_or("RELIEF_PEAK_SIZE", 16384);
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
            let field: HeightField = relief_io::read_height(&dir.join(format!("height-{side}.png")), &HeightReadOptions::default()).expect("read");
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
        "strips-32k" => {
            // `relief normal`'s PNG path (Sobel 3, clamp, Y+, 8-bit) as the command runs it, with
            // limits that let a 32768² file in.
            let mut steps: Vec<(&str, f64)> = Vec::new();
            let mut clock = Instant::now();
            let limits = relief_io::Limits { max_width: 32768, max_height: 32768, max_bytes: 16 << 30 };
            let read = HeightReadOptions { limits, ..Default::default() };
            let field = relief_io::read_height(&dir.join("height-32768.png"), &read).expect("read");
            let surface = Surface::new(field, 0.02, Edge::Clamp).expect("surface");
            steps.push(("decode", clock.elapsed().as_secs_f64()));
            clock = Instant::now();
            let (w, h) = surface.field.size();
            let opts = NormalOptions { filter: Filter::Sobel3, depth: false, threads: Threads::All };
            let row = w as usize * 3;
            let mut samples = vec![0u8; row * h as usize];
            let rows = ((1usize << 20) / w as usize).max(1) as u32;
            for start in (0..h).step_by(rows as usize) {
                let strip = relief_normal::normal_map_rows(&surface, &opts, start..start + rows);
                let EncodedNormals::U8 { data, .. } = strip.encode(NormalEncoding::Rgb8, YConvention::Up) else { panic!("8-bit") };
                for (r, src) in data.chunks_exact(row).enumerate() {
                    let file_row = (h - 1 - start) as usize - r;
                    samples[file_row * row..][..row].copy_from_slice(src);
                }
            }
            drop(surface);
            steps.push(("filter+encode", clock.elapsed().as_secs_f64()));
            clock = Instant::now();
            let options = relief_io::WriteOptions::default();
            relief_io::write_png_samples_top_first(&dir.join("normal.png"), w, h, 3, PngSamples::U8(&samples), &options).expect("write");
            let _ = std::fs::remove_file(dir.join("normal.png"));
            steps.push(("write", clock.elapsed().as_secs_f64()));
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
