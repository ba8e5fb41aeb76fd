//! Tangent generation speed: this crate's MikkTSpace (all threads and one thread), the fast
//! method, and bevy_mikktspace 1.0 as the peer, on tori of about 10k, 100k and 1M triangles.
//!
//! Before divan runs, `main` prints one table measured in this run (the best of interleaved runs
//! per column), with the speed ratio to bevy_mikktspace and the worst angle between this crate's
//! MikkTSpace and bevy_mikktspace's per corner, and the angular difference of the fast method
//! from MikkTSpace on the test shapes.

use std::time::Instant;

use relief_tangent::{Faces, Method, Mesh, generate, shapes};

struct Peer<'a> {
    mesh: &'a Mesh,
    out: Vec<[f32; 4]>,
}

impl bevy_mikktspace::Geometry for Peer<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 4
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        4
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.mesh.indices[face * 4 + vert] as usize]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.mesh.indices[face * 4 + vert] as usize]
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.mesh.uvs[self.mesh.indices[face * 4 + vert] as usize]
    }
    fn set_tangent(&mut self, ts: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        self.out[face * 4 + vert] = ts.unwrap_or_default().tangent_encoded();
    }
}

fn peer(mesh: &Mesh) -> Vec<[f32; 4]> {
    assert_eq!(mesh.faces, Faces::Quads);
    let mut p = Peer { mesh, out: vec![[0.0; 4]; mesh.indices.len()] };
    bevy_mikktspace::generate_tangents(&mut p).unwrap();
    p.out
}

/// (label, sectors, rings): quads = sectors * rings, triangles twice that.
const SIZES: [(&str, u32, u32); 3] = [("10k", 100, 50), ("100k", 320, 156), ("1M", 1000, 500)];

fn mesh(i: usize) -> Mesh {
    let (_, s, r) = SIZES[i];
    shapes::torus(s, r, true)
}

fn seconds(f: &dyn Fn()) -> f64 {
    let t = Instant::now();
    f();
    t.elapsed().as_secs_f64()
}

fn angle_deg(a: [f32; 4], b: [f32; 4]) -> f64 {
    let a = glam::DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let b = glam::DVec3::new(b[0] as f64, b[1] as f64, b[2] as f64);
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

fn tables() {
    let threads = rayon::current_num_threads();
    println!("\nTangent generation, million triangles per second (best of interleaved runs, this run; {threads} threads)");
    println!("{:>6} {:>12} {:>12} {:>12} {:>12} {:>12} {:>10} {:>10} {:>14}", "tris", "bevy 1.0", "mikk 1 thr", "mikk all", "fast 1 thr", "fast all", "1thr/bevy", "all/bevy", "max ° vs bevy");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    for (i, (label, _, _)) in SIZES.iter().enumerate() {
        let m = mesh(i);
        let tris = (m.indices.len() / 2) as f64;
        // Interleaved, so a noisy spell on this shared machine hits every column alike; the
        // best of each column counts.
        let reps = [15, 7, 3][i];
        let mut t = [f64::INFINITY; 5];
        // One-thread runs are timed inside the one-thread pool, so the hand-over to it is not
        // counted against them.
        let single = |f: &(dyn Fn() + Sync)| pool.install(|| seconds(f));
        for _ in 0..reps {
            let runs: [&dyn Fn() -> f64; 5] = [
                &|| seconds(&|| {
                    std::hint::black_box(peer(&m));
                }),
                &|| single(&|| {
                    std::hint::black_box(generate(&m, Method::MikkTSpace).unwrap());
                }),
                &|| seconds(&|| {
                    std::hint::black_box(generate(&m, Method::MikkTSpace).unwrap());
                }),
                &|| single(&|| {
                    std::hint::black_box(generate(&m, Method::Fast).unwrap());
                }),
                &|| seconds(&|| {
                    std::hint::black_box(generate(&m, Method::Fast).unwrap());
                }),
            ];
            for (best, run) in t.iter_mut().zip(runs) {
                *best = best.min(run());
            }
        }
        let [bevy, mikk1, mikk, fast1, fast] = t;
        let mt = |s: f64| tris / s / 1e6;
        // What the timed runs computed, compared: the worst angle per corner, both thread
        // counts, and handedness mismatches (there should be none).
        let theirs = peer(&m);
        let ours = [pool.install(|| generate(&m, Method::MikkTSpace).unwrap()), generate(&m, Method::MikkTSpace).unwrap()];
        let worst = ours.iter().flat_map(|o| o.corners.iter().zip(&theirs)).map(|(a, b)| angle_deg(*a, *b)).fold(0.0, f64::max);
        let flips = ours.iter().flat_map(|o| o.corners.iter().zip(&theirs)).filter(|(a, b)| a[3] != b[3]).count();
        println!(
            "{:>6} {:>12.2} {:>12.2} {:>12.2} {:>12.2} {:>12.2} {:>9.1}x {:>9.1}x {:>10.1e} {}",
            label, mt(bevy), mt(mikk1), mt(mikk), mt(fast1), mt(fast), bevy / mikk1, bevy / mikk, worst,
            if flips == 0 { "same w".to_string() } else { format!("{flips} w differ") }
        );
    }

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
    tables();
    divan::main();
}

#[divan::bench(args = [0, 1, 2], sample_count = 3, sample_size = 1)]
fn bevy_mikktspace(bencher: divan::Bencher, i: usize) {
    let m = mesh(i);
    bencher.counter(divan::counter::ItemsCount::new(m.indices.len() / 2)).bench(|| peer(&m));
}

#[divan::bench(args = [0, 1, 2], sample_count = 5, sample_size = 1)]
fn mikktspace_one_thread(bencher: divan::Bencher, i: usize) {
    let m = mesh(i);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    bencher
        .counter(divan::counter::ItemsCount::new(m.indices.len() / 2))
        .bench(|| pool.install(|| generate(&m, Method::MikkTSpace).unwrap()));
}

#[divan::bench(args = [0, 1, 2], sample_count = 5, sample_size = 1)]
fn mikktspace_all_threads(bencher: divan::Bencher, i: usize) {
    let m = mesh(i);
    bencher
        .counter(divan::counter::ItemsCount::new(m.indices.len() / 2))
        .bench(|| generate(&m, Method::MikkTSpace).unwrap());
}

#[divan::bench(args = [0, 1, 2], sample_count = 5, sample_size = 1)]
fn fast(bencher: divan::Bencher, i: usize) {
    let m = mesh(i);
    bencher
        .counter(divan::counter::ItemsCount::new(m.indices.len() / 2))
        .bench(|| generate(&m, Method::Fast).unwrap());
}
