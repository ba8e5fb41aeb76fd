//! Heights reconstructed from a normal map (relief-normal's inverse), as relief uses them when an
//! asset has a normal map but no height map: how far parallax hits and horizons land from those
//! of the true field. Run with `--nocapture` to see the figures.

use glam::Vec3;
use relief_field::procedural::{Bumps, Rocks};
use relief_field::{Edge, HeightField, Surface};
use relief_horizon::{Directions, HorizonOptions, bake_sweep};
use relief_normal::{Filter, InverseOptions, NormalMap, NormalOptions, Threads, height_from_normals, normal_map};
use relief_parallax::measure::texel_error;
use relief_parallax::{Fragment, Options, Technique, Tracer};

const SIZE: u32 = 96;
const AMPLITUDE: f32 = 0.05;

/// The field integrated from `map`, its tallest texel at the true field's top (heights from
/// normals are known up to a constant; the top is where the polygon lies).
fn reconstructed(map: &NormalMap, truth: &Surface) -> Surface {
    let opts = InverseOptions { edge: Edge::Wrap, ..InverseOptions::default() };
    let z = height_from_normals(map, &opts).unwrap();
    let top = z.relief();
    let (lo, hi) = truth.field.min_max();
    eprintln!("rebuilt relief {top:.5} UV units, true {:.5}", AMPLITUDE * (hi - lo));
    let true_top = truth.field.min_max().1;
    let data = z.z.iter().map(|&v| (true_top - (top - v) / AMPLITUDE).clamp(0.0, 1.0)).collect();
    Surface::new(HeightField::new(SIZE, SIZE, data).unwrap(), AMPLITUDE, Edge::Wrap).unwrap()
}

struct Errors {
    /// Mean texels between the exact hit on the reconstruction and on the truth, by view angle.
    exact_uv: Vec<f64>,
    /// Mean texels between POM on the reconstruction and the exact hit on the truth.
    pom_uv: Vec<f64>,
    /// POM on the true field against its own exact hit (the technique's own error).
    pom_on_truth_uv: Vec<f64>,
    /// Mean and 95th percentile of |alpha| differences of 8-direction horizons, degrees.
    horizon_mean: f64,
    horizon_p95: f64,
}

const ANGLES: [f32; 3] = [45.0, 70.0, 85.0];

fn measure(truth: &Surface, rebuilt: &Surface) -> Errors {
    let pom = Technique::Occlusion { min_layers: 16, max_layers: 64 };
    let t_true = Tracer::new(truth, Options::default()).unwrap();
    let t_rebuilt = Tracer::new(rebuilt, Options::default()).unwrap();
    let (mut exact_uv, mut pom_uv, mut pom_on_truth_uv) = (Vec::new(), Vec::new(), Vec::new());
    for theta in ANGLES {
        let eye = Fragment::eye_from_angles(theta, 30.0);
        let (mut e, mut p, mut q, mut n) = (0.0, 0.0, 0.0, 0.0);
        for j in (0..SIZE).step_by(3) {
            for i in (0..SIZE).step_by(3) {
                let uv = glam::Vec2::new((i as f32 + 0.5) / SIZE as f32, (j as f32 + 0.5) / SIZE as f32);
                let f = Fragment::new(uv, eye);
                let exact = t_true.exact(f).uv;
                e += texel_error(t_rebuilt.exact(f).uv, exact, SIZE, SIZE);
                p += texel_error(t_rebuilt.trace(pom, f).unwrap().uv, exact, SIZE, SIZE);
                q += texel_error(t_true.trace(pom, f).unwrap().uv, exact, SIZE, SIZE);
                n += 1.0;
            }
        }
        exact_uv.push(e / n);
        pom_uv.push(p / n);
        pom_on_truth_uv.push(q / n);
    }
    let opts = HorizonOptions::new(Directions::Eight);
    let (a, b) = (bake_sweep(truth, &opts), bake_sweep(rebuilt, &opts));
    let mut diffs = Vec::new();
    for j in 0..SIZE {
        for i in 0..SIZE {
            for k in 0..8 {
                diffs.push(f64::from((a.alpha_degrees(i, j, k) - b.alpha_degrees(i, j, k)).abs()));
            }
        }
    }
    diffs.sort_by(f64::total_cmp);
    let horizon_mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
    let horizon_p95 = diffs[diffs.len() * 95 / 100];
    Errors { exact_uv, pom_uv, pom_on_truth_uv, horizon_mean, horizon_p95 }
}

fn print(name: &str, e: &Errors) {
    eprintln!("{name}: horizon |d alpha| mean {:.3} deg, p95 {:.3} deg", e.horizon_mean, e.horizon_p95);
    for (k, theta) in ANGLES.iter().enumerate() {
        eprintln!(
            "{name}: {theta:>2} deg: exact hit on the rebuilt field {:.3} texels from the true hit; POM on it {:.3} (POM on the true field {:.3})",
            e.exact_uv[k], e.pom_uv[k], e.pom_on_truth_uv[k]
        );
    }
}

#[test]
fn heights_from_a_normal_map_trace_and_shadow_like_the_true_field() {
    for (name, field) in [
        ("bumps", Bumps::default().generate(SIZE, SIZE).unwrap()),
        ("rocks", Rocks::default().generate(SIZE, SIZE).unwrap()),
    ] {
        let truth = Surface::new(field, AMPLITUDE, Edge::Wrap).unwrap();
        let opts = NormalOptions { filter: Filter::Central, depth: false, threads: Threads::All };
        let map = normal_map(&truth, &opts);
        let e = measure(&truth, &reconstructed(&map, &truth));
        print(name, &e);
        // The bounds (measured: 0.31 / 0.48 / 0.24 texels and 1.24 degrees on bumps, 0.10 / 0.17 /
        // 0.57 texels and 2.73 degrees on rocks, whose steep crack walls a texel's slope cannot
        // hold: the rebuilt relief is 22% short there, 6% on bumps): the rebuilt field's exact hit
        // within 0.75 texel of the truth's up to 70 degrees and 1.5 texels at 85; POM on it no
        // worse than POM's own error plus that; horizons within 4 degrees on average.
        let (near, grazing) = (0.75, 1.5);
        for k in 0..2 {
            assert!(e.exact_uv[k] < near, "{name} at {} deg: {:.3} texels", ANGLES[k], e.exact_uv[k]);
            assert!(e.pom_uv[k] < e.pom_on_truth_uv[k] + near, "{name} at {} deg: POM {:.3}", ANGLES[k], e.pom_uv[k]);
        }
        assert!(e.exact_uv[2] < grazing, "{name} at 85 deg: {:.3} texels", e.exact_uv[2]);
        assert!(e.horizon_mean < 4.0, "{name}: horizon mean {:.3} deg", e.horizon_mean);

        // The check can fail: the same map read with the other Y convention (a DirectX map taken for
        // OpenGL) integrates into a different field, far outside those bounds.
        let flipped: Vec<Vec3> = map.as_slice().iter().map(|n| Vec3::new(n.x, -n.y, n.z)).collect();
        let wrong = measure(&truth, &reconstructed(&NormalMap::new(SIZE, SIZE, flipped).unwrap(), &truth));
        print(&format!("{name} (Y flipped)"), &wrong);
        assert!(wrong.exact_uv[1] > 2.0 * near && wrong.horizon_mean > 4.0, "{name}: a flipped map should not pass");
    }
}
