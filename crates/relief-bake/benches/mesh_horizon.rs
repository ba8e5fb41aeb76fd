//! Mesh-exact horizon maps against the flat bake on the bumpy UV sphere, by latitude (scored by
//! relief-truth's ray-traced validation through relief-horizon's own harness), AO from mesh
//! horizons against AO from flat horizons, and the speed of a 1024^2, 8-direction bake on a
//! ~100k-triangle mesh.
#[path = "../tests/common/mod.rs"]
mod common;
#[rustfmt::skip]
#[path = "../../relief-horizon/tests/common/mod.rs"]
mod hcommon;

use std::time::Instant;

use relief_bake::atlas::{Atlas, AtlasOptions};
use relief_bake::horizon::{MeshHorizonOptions, bake, bake_ao, bake_horizon};
use relief_bake::{DisplacedMesh, WorldScale};
use relief_field::{Edge, Surface};
use relief_horizon::{Directions, HorizonMap, HorizonOptions, bake_sweep};
use relief_tangent::shapes;
use relief_field::procedural::SplitMix64;
use relief_horizon::shadow;
use relief_truth::horizon::{HorizonTruth, score};
use relief_truth::{SphereMapping, TorusMapping};

const BANDS: [(f32, f32); 6] = [(0.0, 20.0), (20.0, 45.0), (45.0, 70.0), (70.0, 80.0), (80.0, 90.0), (70.0, 90.0)];

fn sphere_surface(n: u32) -> Surface {
    Surface::new(hcommon::waves(n, n, 6, 3, 11), 0.03, Edge::Wrap).unwrap()
}

fn table() {
    let n = 64;
    let s = sphere_surface(n);
    let m = SphereMapping::UNIT_EQUATOR;
    let mesh = common::truth_sphere(n, n, m.radius, m.repeat_u);
    println!();
    println!("Bumpy UV sphere ({n}² waves, amplitude 0.03, radius 1/pi, two tiles around), flat tangent-plane");
    println!("bake vs mesh bake (relief-bake), against ray-traced shadows; 3000 samples per band:");
    println!("(mesh: the traced horizon stored at each azimuth; fit 3: three horizons per interval, the stored values");
    println!("their least-squares lerp, MeshHorizonOptions::azimuth_samples = 3)");
    println!("| latitude  |  D | flat mean ° | flat p95 ° | flat mism. % | flat >2° % | mesh mean ° | mesh p95 ° | mesh mism. % | mesh >2° % | fit 3 mean ° | fit 3 >2° % |");
    println!("|-----------|----|-------------|------------|--------------|------------|-------------|------------|--------------|------------|--------------|-------------|");
    for d in [Directions::Eight, Directions::Sixteen] {
        let flat = bake_sweep(&s, &HorizonOptions::new(d));
        let opts = MeshHorizonOptions { directions: d, scale: WorldScale::Fixed(1.0), ..MeshHorizonOptions::default() };
        let meshed = bake(&mesh, &s, &opts).unwrap().map;
        let fitted = bake(&mesh, &s, &MeshHorizonOptions { azimuth_samples: 3, ..opts }).unwrap().map;
        for band in BANDS {
            let f = hcommon::validate::validate_sphere(&s, &flat, band, 3000, 9).score;
            let g = hcommon::validate::validate_sphere(&s, &meshed, band, 3000, 9).score;
            let q = hcommon::validate::validate_sphere(&s, &fitted, band, 3000, 9).score;
            println!(
                "| {:>3.0}..{:<3.0}° | {:>2} | {:>11.2} | {:>10.2} | {:>12.2} | {:>10.2} | {:>11.2} | {:>10.2} | {:>12.2} | {:>10.2} | {:>12.2} | {:>11.2} |",
                band.0,
                band.1,
                d.count(),
                f.mean_err,
                f.p95_err,
                100.0 * f.mismatch,
                100.0 * f.mismatch_outside_band,
                g.mean_err,
                g.p95_err,
                100.0 * g.mismatch,
                100.0 * g.mismatch_outside_band,
                q.mean_err,
                100.0 * q.mismatch_outside_band
            );
        }
    }
    torus_table(&s);
    ao_table(&s, &mesh, m);
}

/// The same field on relief-truth's torus: its outer (convex) and inner (saddle) halves.
fn torus_table(s: &Surface) {
    let n = s.field.width();
    let m = TorusMapping::UNIT_OUTER_EQUATOR;
    let mesh = common::truth_torus(n, n, m.major, m.minor, m.repeat_u);
    let truth = HorizonTruth::torus(s, m, 22).unwrap();
    println!();
    println!("Torus (tube circumference 1, outer equator 4, the field 4 times around), same columns;");
    println!("inner half: some lights are blocked by the tube's far side across the hole:");
    println!("| half   |  D | flat mean ° | flat p95 ° | flat mism. % | flat >2° % | mesh mean ° | mesh p95 ° | mesh mism. % | mesh >2° % |");
    println!("|--------|----|-------------|------------|--------------|------------|-------------|------------|--------------|------------|");
    for d in [Directions::Eight, Directions::Sixteen] {
        let flat = bake_sweep(s, &HorizonOptions::new(d));
        let opts = MeshHorizonOptions { directions: d, scale: WorldScale::Fixed(1.0), ..MeshHorizonOptions::default() };
        let meshed = bake(&mesh, s, &opts).unwrap().map;
        for (name, band) in [("outer", (45.0, 90.0)), ("inner", (0.0, 45.0))] {
            let samples = truth.samples_between_latitudes(band, 3000, &mut SplitMix64::new(9));
            let sc = |map: &HorizonMap| score(&samples, |i, j| map.sin_alpha(i, j), |v, l| shadow(v, l, 0.0) == 1.0);
            let (f, g) = (sc(&flat), sc(&meshed));
            println!(
                "| {name:<6} | {:>2} | {:>11.2} | {:>10.2} | {:>12.2} | {:>10.2} | {:>11.2} | {:>10.2} | {:>12.2} | {:>10.2} |",
                d.count(),
                f.mean_err,
                f.p95_err,
                100.0 * f.mismatch,
                100.0 * f.mismatch_outside_band,
                g.mean_err,
                g.p95_err,
                100.0 * g.mismatch,
                100.0 * g.mismatch_outside_band
            );
        }
    }
}

/// AO against a truth integrated from relief-truth's traced horizons at 64 azimuths.
fn ao_table(s: &Surface, mesh: &relief_tangent::SplitMesh, m: SphereMapping) {
    let n = s.field.width();
    let truth = HorizonTruth::sphere(s, m, 22).unwrap();
    let flat = bake_sweep(s, &HorizonOptions::new(Directions::Eight)).ambient_occlusion();
    let atlas = Atlas::new(mesh, &AtlasOptions::new(n, n)).unwrap();
    let displaced = DisplacedMesh::new(mesh, s, &atlas, WorldScale::Fixed(1.0)).unwrap();
    let mesh8 = bake_horizon(&displaced, Directions::Eight).unwrap().ambient_occlusion();
    let mesh16 = bake_ao(&displaced, 16);
    println!();
    println!("Ambient visibility (1 - (1/2pi) ∫ sin² alpha⁺ dphi) on the same sphere, mean |error| against the");
    println!("integral of 64 traced horizons per texel (every 3rd column):");
    println!("| latitude  | flat horizons (8) | mesh horizon map (8) | mesh AO bake (16 azimuths) |");
    println!("|-----------|-------------------|----------------------|----------------------------|");
    for band in &BANDS[..5] {
        let (mut e, mut count) = ([0.0f64; 3], 0);
        for j in 0..n {
            let lat = (180.0 * ((j as f32 + 0.5) / n as f32 - 0.5)).abs();
            if lat < band.0 || lat >= band.1 {
                continue;
            }
            for i in (0..n).step_by(3) {
                let sines: Vec<f32> = (0..64)
                    .map(|k| truth.true_horizon_at(i, j, std::f32::consts::TAU * k as f32 / 64.0).to_radians().sin().max(0.0))
                    .collect();
                let sum: f32 = (0..64).map(|k| (sines[k] * sines[k] + sines[k] * sines[(k + 1) % 64] + sines[(k + 1) % 64].powi(2)) / 3.0).sum();
                let t = 1.0 - sum / 64.0;
                let at = (j * n + i) as usize;
                for (slot, v) in [flat[at], mesh8[at], mesh16[at]].into_iter().enumerate() {
                    e[slot] += f64::from((v - t).abs());
                }
                count += 1;
            }
        }
        let c = f64::from(count.max(1));
        println!("| {:>3.0}..{:<3.0}° | {:>17.4} | {:>20.4} | {:>26.4} |", band.0, band.1, e[0] / c, e[1] / c, e[2] / c);
    }
}

/// CPU seconds this process has used (all threads), from /proc (Linux); `None` elsewhere. On a
/// shared machine it tells what the bake costs when the wall clock also counts other work.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// The speed figure: a 1024^2 atlas, 8 directions, a ~100k-triangle UV sphere.
fn speed() {
    let n = 1024;
    let s = Surface::new(hcommon::waves(n, n, 8, 6, 42), 0.02, Edge::Wrap).unwrap();
    let mesh = common::split(&shapes::uv_sphere(316, 158));
    let tris = mesh.mesh.triangulated().len() / 3;
    let threads = rayon::current_num_threads();
    let t0 = Instant::now();
    let atlas = Atlas::new(&mesh, &AtlasOptions::new(n, n)).unwrap();
    let t_atlas = t0.elapsed().as_secs_f64();
    let displaced = DisplacedMesh::new(&mesh, &s, &atlas, WorldScale::PerMesh).unwrap();
    let (t_surface, t_bvh) = displaced.build_times();
    let (t1, c1) = (Instant::now(), cpu_seconds());
    let map: HorizonMap = bake_horizon(&displaced, Directions::Eight).unwrap();
    let t_trace = t1.elapsed().as_secs_f64();
    let cpu_trace = c1.zip(cpu_seconds()).map(|(a, b)| b - a);
    let total = t0.elapsed().as_secs_f64();
    let rays = displaced.rays();
    let queries = atlas.report().covered as f64 * 8.0;
    println!();
    println!(
        "mesh horizon bake {n}², 8 directions, uv_sphere with {tris} triangles ({} displaced), {threads} threads: \
         total {total:.1} s = atlas {t_atlas:.2} s + displaced surface {:.2} s + BVH {:.2} s + trace {t_trace:.1} s; \
         {rays} rays for {queries:.0} horizons ({:.2} per horizon), {:.2} M rays/s per thread; \
         the trace used {} CPU s ({} M rays per CPU second)",
        displaced.triangles(),
        t_surface.as_secs_f64(),
        t_bvh.as_secs_f64(),
        rays as f64 / queries,
        rays as f64 / t_trace / threads as f64 / 1e6,
        cpu_trace.map_or("?".to_string(), |c| format!("{c:.1}")),
        cpu_trace.map_or("?".to_string(), |c| format!("{:.2}", rays as f64 / c / 1e6)),
    );
    assert_eq!(map.width(), n);
}

fn main() {
    // MESH_HORIZON_SPEED_ONLY=1 skips the (slower) accuracy tables.
    if std::env::var_os("MESH_HORIZON_SPEED_ONLY").is_none() {
        table();
    }
    speed();
    divan::main();
}

/// A whole mesh bake (atlas, displaced mesh, 8 directions) of a 12k-triangle sphere.
#[divan::bench(args = [64, 128], sample_count = 3)]
fn mesh_bake(bencher: divan::Bencher, n: u32) {
    let s = sphere_surface(n);
    let mesh = common::split(&shapes::uv_sphere(96, 64));
    bencher.bench(|| bake(&mesh, &s, &MeshHorizonOptions::default()).unwrap());
}

/// The atlas alone.
#[divan::bench(args = [256, 1024], sample_count = 3)]
fn atlas(bencher: divan::Bencher, n: u32) {
    let mesh = common::split(&shapes::uv_sphere(96, 64));
    bencher.bench(|| Atlas::new(&mesh, &AtlasOptions::new(n, n)).unwrap());
}
