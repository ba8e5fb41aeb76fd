//! Tangent generation speed against two peers, in one process: bevy_mikktspace 1.0 (the C
//! original's arithmetic) and meshoptimizer 1.3 (`meshopt_generateTangents` through the `meshopt`
//! crate). This crate's MikkTSpace runs against meshoptimizer's MikkTSpace-compatible mode (one
//! thread and all threads), and the fast method against meshoptimizer's default mode, its peer
//! in quality. Shapes: UV spheres of 10k, 100k and 1M triangles and mirrored tori of 100k and 1M
//! (triangulated along MikkTSpace's diagonal beforehand, so every peer gets the same triangles).
//!
//! Before divan runs, `main` prints the table measured in this run: the median of interleaved
//! runs per column, the ratios, and per corner the worst angle of meshoptimizer's compatible mode
//! from this crate's MikkTSpace and of this crate's from bevy_mikktspace. Then the angular
//! difference of the fast method from MikkTSpace on small test shapes.

use std::time::Instant;

use meshopt::TangentOptions;
use relief_tangent::{Faces, Method, Mesh, generate, shapes};

struct Peer<'a> {
    mesh: &'a Mesh,
    out: Vec<[f32; 4]>,
}

impl bevy_mikktspace::Geometry for Peer<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.mesh.indices[face * 3 + vert] as usize]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.mesh.indices[face * 3 + vert] as usize]
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.uvs[self.mesh.indices[face * 3 + vert] as usize]
    }
    fn set_tangent(&mut self, ts: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        self.out[face * 3 + vert] = ts.unwrap_or_default().tangent_encoded();
    }
}

fn bevy(mesh: &Mesh) -> Vec<[f32; 4]> {
    assert_eq!(mesh.faces, Faces::Triangles);
    let mut p = Peer { mesh, out: vec![[0.0; 4]; mesh.indices.len()] };
    bevy_mikktspace::generate_tangents(&mut p).unwrap();
    p.out
}

fn meshopt(mesh: &Mesh, options: TangentOptions) -> Vec<[f32; 4]> {
    meshopt::generate_tangents(Some(&mesh.indices), &mesh.positions, &mesh.normals, &mesh.uvs, options)
}

/// (label, mesh) of the timed shapes, all [`Faces::Triangles`].
fn meshes() -> Vec<(&'static str, Mesh)> {
    let torus = |s, r| {
        let m = shapes::torus(s, r, true);
        Mesh { indices: m.triangulated(), faces: Faces::Triangles, ..m }
    };
    vec![
        ("sphere 10k", shapes::uv_sphere(100, 51)),
        ("sphere 100k", shapes::uv_sphere(320, 157)),
        ("sphere 1M", shapes::uv_sphere(1000, 501)),
        ("torus 100k", torus(320, 156)),
        ("torus 1M", torus(1000, 500)),
    ]
}

fn seconds(f: &dyn Fn()) -> f64 {
    let t = Instant::now();
    f();
    t.elapsed().as_secs_f64()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn angle_deg(a: [f32; 4], b: [f32; 4]) -> f64 {
    let a = glam::DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let b = glam::DVec3::new(b[0] as f64, b[1] as f64, b[2] as f64);
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// The worst angle per corner between `a` and `b`, and how many corners differ in handedness.
fn agreement(a: &[[f32; 4]], b: &[[f32; 4]]) -> (f64, usize) {
    let worst = a.iter().zip(b).map(|(a, b)| angle_deg(*a, *b)).fold(0.0, f64::max);
    (worst, a.iter().zip(b).filter(|(a, b)| a[3] != b[3]).count())
}

fn tables() {
    let threads = rayon::current_num_threads();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    println!("\nTangent generation, million triangles per second (median of interleaved runs, this run; {threads} threads)");
    println!(
        "{:>12} {:>6} {:>8} {:>8} {:>8} | {:>8} {:>8} {:>8} | {:>7} {:>7} {:>7} {:>7} {:>7} | {:>9} {:>9}",
        "shape", "bevy", "mo comp", "mikk 1", "mikk N", "mo def", "fast 1", "fast N",
        "1/mo", "N/mo", "1/bevy", "f1/mo", "fN/mo", "° mo-mikk", "° mikk-bv"
    );
    for (label, m) in meshes() {
        let tris = (m.indices.len() / 3) as f64;
        // Interleaved, so a noisy spell on this shared machine hits every column alike; bevy
        // (ten times slower) runs fewer times.
        let reps = if tris < 50e3 { 21 } else if tris < 500e3 { 9 } else { 5 };
        let mut t: [Vec<f64>; 7] = Default::default();
        // One-thread runs are timed inside the one-thread pool, so the hand-over to it is not
        // counted against them. meshoptimizer runs on the calling thread (it has no threads).
        let single = |f: &(dyn Fn() + Sync)| pool.install(|| seconds(f));
        for rep in 0..reps {
            let runs: [&dyn Fn() -> f64; 7] = [
                &|| if rep < reps.min(5) { seconds(&|| { std::hint::black_box(bevy(&m)); }) } else { f64::NAN },
                &|| seconds(&|| { std::hint::black_box(meshopt(&m, TangentOptions::Compatible)); }),
                &|| single(&|| { std::hint::black_box(generate(&m, Method::MikkTSpace).unwrap()); }),
                &|| seconds(&|| { std::hint::black_box(generate(&m, Method::MikkTSpace).unwrap()); }),
                &|| seconds(&|| { std::hint::black_box(meshopt(&m, TangentOptions::None)); }),
                &|| single(&|| { std::hint::black_box(generate(&m, Method::Fast).unwrap()); }),
                &|| seconds(&|| { std::hint::black_box(generate(&m, Method::Fast).unwrap()); }),
            ];
            for (times, run) in t.iter_mut().zip(runs) {
                let s = run();
                if !s.is_nan() {
                    times.push(s);
                }
            }
        }
        let [bv, mo, mikk1, mikk, mod_, fast1, fast] = t.map(median);
        let mt = |s: f64| tris / s / 1e6;
        // What the timed runs computed, compared per corner.
        let ours = generate(&m, Method::MikkTSpace).unwrap().corners;
        let ours1 = pool.install(|| generate(&m, Method::MikkTSpace).unwrap()).corners;
        assert_eq!(ours, ours1, "the thread count changed the answer");
        let (mo_deg, mo_flips) = agreement(&meshopt(&m, TangentOptions::Compatible), &ours);
        let (bv_deg, bv_flips) = agreement(&bevy(&m), &ours);
        let flips = |n: usize| if n == 0 { String::new() } else { format!(" ({n} w)") };
        println!(
            "{:>12} {:>6.2} {:>8.2} {:>8.2} {:>8.2} | {:>8.2} {:>8.2} {:>8.2} | {:>6.2}x {:>6.2}x {:>6.1}x {:>6.2}x {:>6.2}x | {:>9.1e}{} {:>9.1e}{}",
            label, mt(bv), mt(mo), mt(mikk1), mt(mikk), mt(mod_), mt(fast1), mt(fast),
            mo / mikk1, mo / mikk, bv / mikk1, mod_ / fast1, mod_ / fast,
            mo_deg, flips(mo_flips), bv_deg, flips(bv_flips)
        );
    }
    println!("(mo comp / mo def: meshoptimizer's compatible / default mode; mikk, fast: relief on 1 or N threads;");
    println!(" ratios are speed over the peer; ° = worst angle per corner between the two, degrees)");

    println!("\nFast method vs MikkTSpace, angle between tangents per face corner (degrees)");
    println!("{:>18} {:>10} {:>10} {:>10} {:>12}", "shape", "mean", "p99", "max", "w differs");
    for (name, m) in [
        ("uv sphere 32x16", shapes::uv_sphere(32, 16)),
        ("cube", shapes::cube()),
        ("cylinder 24x4", shapes::cylinder(24, 4)),
        ("torus 32x16", shapes::torus(32, 16, false)),
        ("torus mirrored", shapes::torus(32, 16, true)),
    ] {
        let a = generate(&m, Method::Fast).unwrap().corners;
        let b = generate(&m, Method::MikkTSpace).unwrap().corners;
        let mut d: Vec<f64> = a.iter().zip(&b).map(|(a, b)| angle_deg(*a, *b)).collect();
        let flips = a.iter().zip(&b).filter(|(a, b)| a[3] != b[3]).count();
        d.sort_by(f64::total_cmp);
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let p99 = d[(d.len() * 99 / 100).min(d.len() - 1)];
        println!("{:>18} {:>10.4} {:>10.4} {:>10.4} {:>7} of {}", name, mean, p99, d[d.len() - 1], flips, d.len());
    }
    println!();
}

fn main() {
    // `RELIEF_TANGENT_TABLE_ONLY=1` prints the table and skips divan's own runs.
    tables();
    if std::env::var_os("RELIEF_TANGENT_TABLE_ONLY").is_none() {
        divan::main();
    }
}

fn mesh(i: usize) -> Mesh {
    meshes().swap_remove(i).1
}

#[divan::bench(args = [0, 1, 2, 4], sample_count = 5, sample_size = 1)]
fn meshopt_compatible(bencher: divan::Bencher, i: usize) {
    let m = mesh(i);
    bencher
        .counter(divan::counter::ItemsCount::new(m.indices.len() / 3))
        .bench(|| meshopt(&m, TangentOptions::Compatible));
}

#[divan::bench(args = [0, 1, 2, 4], sample_count = 5, sample_size = 1)]
fn mikktspace_one_thread(bencher: divan::Bencher, i: usize) {
    let m = mesh(i);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    bencher
        .counter(divan::counter::ItemsCount::new(m.indices.len() / 3))
        .bench(|| pool.install(|| generate(&m, Method::MikkTSpace).unwrap()));
}

#[divan::bench(args = [0, 1, 2, 4], sample_count = 5, sample_size = 1)]
fn mikktspace_all_threads(bencher: divan::Bencher, i: usize) {
    let m = mesh(i);
    bencher
        .counter(divan::counter::ItemsCount::new(m.indices.len() / 3))
        .bench(|| generate(&m, Method::MikkTSpace).unwrap());
}

#[divan::bench(args = [0, 1, 2, 4], sample_count = 5, sample_size = 1)]
fn fast(bencher: divan::Bencher, i: usize) {
    let m = mesh(i);
    bencher
        .counter(divan::counter::ItemsCount::new(m.indices.len() / 3))
        .bench(|| generate(&m, Method::Fast).unwrap());
}
