//! Fragments per second per technique, and (printed first) the accuracy table: every technique on
//! every test surface over view angles 0..89.9 degrees, scored against the ground truth.
//!
//! `cargo bench -p relief-parallax` (or `cargo xtask bench`).

use std::sync::LazyLock;

use glam::{Vec2, Vec3};
use relief_field::{Edge, Surface};
use relief_parallax::{Fragment, Options, Technique, Tracer, format_table, sweep, test_surfaces};

const N: u32 = 128;
const AMPLITUDE: f32 = 0.05;

static SURFACE: LazyLock<Surface> =
    LazyLock::new(|| Surface::new(test_surfaces::noise(N, 7), AMPLITUDE, Edge::Wrap).expect("valid surface"));

static TRACER: LazyLock<Tracer<'static>> = LazyLock::new(|| {
    let mut t = Tracer::new(&SURFACE, Options::default()).expect("valid options");
    t.prepare_all();
    t
});

/// 4096 fragments spread over the tile, all seen at 60 degrees.
static FRAGMENTS: LazyLock<Vec<Fragment>> = LazyLock::new(|| {
    let eye: Vec3 = Fragment::eye_from_angles(60.0, 30.0);
    (0..4096u32)
        .map(|k| {
            let (i, j) = (k % 64, k / 64);
            Fragment::new(Vec2::new((i as f32 + 0.37) / 64.0, (j as f32 + 0.61) / 64.0), eye)
        })
        .collect()
});

fn main() {
    print_accuracy_table();
    divan::main();
}

fn print_accuracy_table() {
    let n = 64;
    let surfaces: Vec<(&str, Surface)> = test_surfaces::all(n)
        .into_iter()
        .map(|(name, f)| (name, Surface::new(f, AMPLITUDE, Edge::Wrap).expect("valid surface")))
        .collect();
    let thetas = [0.0, 30.0, 60.0, 75.0, 85.0, 89.9];
    let start = std::time::Instant::now();
    match sweep(&surfaces, &Technique::ALL, &thetas, 30.0, 1, Options::default()) {
        Ok(rows) => {
            println!(
                "Parallax accuracy against the exact bilinear intersection: {n}x{n} fields, amplitude {AMPLITUDE}, \
                 wrap, phi 30, every texel centre (UV error in texels; >1tx = share off by more than a texel)"
            );
            print!("{}", format_table(&rows));
            println!("(table computed in {:.1} s)\n", start.elapsed().as_secs_f64());
        }
        Err(e) => println!("accuracy table failed: {e}"),
    }
}

#[divan::bench(args = Technique::NAMES)]
fn fragments(bencher: divan::Bencher, name: &str) {
    let technique = Technique::ALL.iter().copied().find(|t| t.name() == name).expect("known technique");
    let tracer = &*TRACER;
    let frags = &*FRAGMENTS;
    bencher.counter(divan::counter::ItemsCount::new(frags.len())).bench(|| {
        let mut acc = 0.0f32;
        for f in frags {
            let hit = tracer.trace(technique, *f).expect("maps prepared");
            acc += hit.uv.x + hit.uv.y;
        }
        divan::black_box(acc)
    });
}

#[divan::bench(args = ["pyramid", "cone", "relaxed"])]
fn bake(bencher: divan::Bencher, what: &str) {
    let field = test_surfaces::noise(64, 7);
    bencher.bench(|| match what {
        "pyramid" => {
            divan::black_box(relief_parallax::MinMaxPyramid::new(&field, Edge::Wrap, Default::default()));
        }
        "cone" => {
            divan::black_box(relief_parallax::ConeMap::bake(&field, Edge::Wrap, Default::default()));
        }
        _ => {
            divan::black_box(relief_parallax::RelaxedConeMap::bake(&field, Edge::Wrap, Default::default()));
        }
    });
}
