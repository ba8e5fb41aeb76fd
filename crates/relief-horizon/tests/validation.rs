//! Horizon maps against ray-traced self-shadowing (relief-truth on obvhs), with the bounds
//! measured here. The full table, on larger fields, is printed by `cargo bench -p relief-horizon`.

mod common;

use common::validate::{Stats, validate_flat};
use relief_field::{Edge, Surface};
use relief_horizon::{Directions, HorizonOptions, Method, bake};

fn run(surface: &Surface, d: Directions, seed: u64) -> Stats {
    let map = bake(surface, &HorizonOptions::new(d), Method::Sweep);
    let s = validate_flat(surface, &map, 1500, 40, seed);
    eprintln!("{d:?}: {s:?}");
    s
}

/// A smooth tiling field (mean true horizon 3.3°): with 16 directions no verdict outside the ±2°
/// band differs from the shadow ray, and the error halves per doubling of D. Measured (mean / p95
/// error, mismatch outside the band): D=4 0.87° / 2.57° / 0.44%, D=8 0.50° / 1.54° / 0.07%,
/// D=16 0.26° / 0.87° / 0%; at the stored azimuths, largest error 0.006° (D=4), 2.5° (D=8),
/// 2.6° (D=16).
#[test]
fn smooth_field_matches_ray_traced_shadows() {
    let surface = Surface::new(common::waves(32, 32, 6, 3, 11), 0.04, Edge::Wrap).unwrap();
    let s4 = run(&surface, Directions::Four, 1);
    let s8 = run(&surface, Directions::Eight, 2);
    let s16 = run(&surface, Directions::Sixteen, 3);
    assert!(s16.score.mismatch_outside_band == 0.0, "{s16:?}");
    assert!(s8.score.mismatch_outside_band <= 0.005, "{s8:?}");
    assert!(s4.score.mean_err <= 1.0 && s8.score.mean_err <= 0.6 && s16.score.mean_err <= 0.32);
    assert!(s16.score.p95_err <= 1.0, "{s16:?}");
    assert!(s16.score.mean_err < s8.score.mean_err && s8.score.mean_err < s4.score.mean_err);
    // At the stored azimuths, rays leave exactly from a vertex along the grid (the edge-slip
    // case). On the axes the bake and the mesh are the same surface, so they must agree to the
    // bisection's precision; a ray slipping through a shared edge would show up as tens of
    // degrees. (Diagonals differ by the mesh's split, see relief-horizon's docs.)
    assert!(s4.stored_max_err <= 0.02, "{s4:?}");
    assert!(s8.stored_max_err <= 3.0 && s16.stored_max_err <= 3.0, "{s8:?} {s16:?}");
}

/// A clamped field with steeper, finer relief (mean true horizon 6.7°). Measured: D=8 1.01° /
/// 3.29° / 0.52%, D=16 0.63° / 2.50° / 0.15%.
#[test]
fn rough_clamped_field_matches_ray_traced_shadows() {
    let surface = Surface::new(common::waves(32, 32, 10, 8, 5), 0.05, Edge::Clamp).unwrap();
    let s8 = run(&surface, Directions::Eight, 4);
    let s16 = run(&surface, Directions::Sixteen, 5);
    assert!(s16.score.mismatch_outside_band <= 0.005, "{s16:?}");
    assert!(s8.score.mean_err <= 1.2 && s16.score.mean_err <= 0.75, "{s8:?} {s16:?}");
}

