//! Mesh-exact horizon maps: the plane against the sweep bake, the sphere against relief-truth's
//! ray-traced validation (relief-horizon's own harness), the torus and the multi-island mesh.

mod common;
#[rustfmt::skip]
#[path = "../../relief-horizon/tests/common/mod.rs"]
mod hcommon;

use relief_bake::atlas::{Atlas, AtlasOptions};
use relief_bake::horizon::{MeshHorizonOptions, bake, bake_ao, bake_horizon};
use relief_bake::{BakeError, DisplacedMesh, WorldScale};
use relief_field::{Edge, HeightField, Surface};
use relief_horizon::{Directions, HorizonOptions, bake_sweep};
use relief_tangent::shapes;
use relief_field::procedural::SplitMix64;
use relief_horizon::shadow;
use relief_truth::horizon::{HIGHEST_DEG, score};
use relief_truth::{SphereMapping, TorusMapping};
use relief_truth::horizon::HorizonTruth;

/// Waves that fall to 0 at the border (so the clamped border of the flat bake, extruded outward,
/// rises above no receiver: beyond the border the flat bake and the mesh agree up to the clamp
/// of negative horizons).
fn windowed(n: u32) -> HeightField {
    let f = hcommon::waves(n, n, 6, 3, 11);
    HeightField::from_fn(n, n, |i, j| {
        let (u, v) = ((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
        f.texel(i as i64, j as i64, Edge::Clamp)
            * (std::f32::consts::PI * u).sin()
            * (std::f32::consts::PI * v).sin()
    })
    .unwrap()
}

#[test]
fn plane_agrees_with_the_sweep_bake() {
    let n = 32;
    let surface = Surface::new(windowed(n), 0.03, Edge::Clamp).unwrap();
    let mesh = common::split(&shapes::plane(1, 1));
    let baked = bake(&mesh, &surface, &MeshHorizonOptions::default()).unwrap();
    assert_eq!(baked.scale_range, (1.0, 1.0));
    let sweep = bake_sweep(&surface, &HorizonOptions::new(Directions::Eight));
    let truth = HorizonTruth::flat(&surface, 22).unwrap();
    // Beyond the border the sweep and the truth see the clamped border extruded outward, the mesh
    // nothing (its boundary): compare what a UNORM texture keeps (alpha >= 0), away from the border
    // (whose diagonal views run over the extrusion).
    let unorm = |deg: f32| deg.max(0.0);
    let (mut mesh_sweep, mut sweep_truth, mut mesh_truth) = (Vec::new(), Vec::new(), Vec::new());
    for j in 3..n - 3 {
        for i in 3..n - 3 {
            for k in 0..8 {
                let (c, s) = Directions::Eight.direction(k);
                let t = unorm(truth.true_horizon_at(i, j, (s as f32).atan2(c as f32)));
                let (m, w) = (
                    unorm(baked.map.alpha_degrees(i, j, k)),
                    unorm(sweep.alpha_degrees(i, j, k)),
                );
                mesh_sweep.push((m - w).abs());
                sweep_truth.push((w - t).abs());
                mesh_truth.push((m - t).abs());
            }
        }
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let max = |v: &[f32]| v.iter().copied().fold(0.0f32, f32::max);
    println!(
        "mesh-sweep {} / {}, sweep-truth {} / {}, mesh-truth {} / {}",
        mean(&mesh_sweep),
        max(&mesh_sweep),
        mean(&sweep_truth),
        max(&sweep_truth),
        mean(&mesh_truth),
        max(&mesh_truth)
    );
    // The mesh bake is the triangulated surface's horizon (the truth's, to the bisection), and
    // differs from the sweep by no more than the sweep's own error (its chord across the cells'
    // split along the anti-diagonal).
    // (The worst texel, a few hundredths of a degree, still sees the truth's extruded border far
    // away at a grazing angle.)
    assert!(
        mean(&mesh_truth) < 0.001 && max(&mesh_truth) < 0.05,
        "{}",
        max(&mesh_truth)
    );
    assert!(mean(&mesh_sweep) <= mean(&sweep_truth) + 0.001);
    assert!(max(&mesh_sweep) <= max(&sweep_truth) + 0.01);
}

#[test]
fn sphere_is_exact_at_the_stored_azimuths_and_within_the_goal_by_latitude() {
    let n = 32;
    let surface = Surface::new(hcommon::waves(n, n, 6, 3, 11), 0.03, Edge::Wrap).unwrap();
    let m = SphereMapping::UNIT_EQUATOR;
    let mesh = common::truth_sphere(n, n, m.radius, m.repeat_u);
    // The truth displaces by the amplitude in world units: one UV unit is one unit of length at
    // the equator of this mapping.
    let opts = MeshHorizonOptions {
        scale: WorldScale::Fixed(1.0),
        ..MeshHorizonOptions::default()
    };
    let baked = bake(&mesh, &surface, &opts).unwrap();
    assert!(baked.map.as_slice().iter().all(|v| v.is_finite()));
    // At the stored azimuths the bake is the displaced mesh's horizon, in every row, the pole
    // rows included.
    let truth = HorizonTruth::sphere(&surface, m, 22).unwrap();
    for j in [0, 1, n / 2, n - 2, n - 1] {
        for i in (0..n).step_by(3) {
            for k in 0..8 {
                let (c, s) = Directions::Eight.direction(k);
                let t = truth.true_horizon_at(i, j, (s as f32).atan2(c as f32));
                let a = baked.map.alpha_degrees(i, j, k);
                assert!(
                    (a - t).abs() < 0.01,
                    "texel ({i}, {j}) direction {k}: {a} vs {t}"
                );
            }
        }
    }
    // Between them, linear interpolation over 8 azimuths meets the goal below 70° of latitude;
    // nearer the poles the layout squeezes the texture along u by 1 / cos(latitude), the horizon
    // turns faster with the azimuth, and 16 azimuths are needed (see the bench's table).
    let flat = bake_sweep(&surface, &HorizonOptions::new(Directions::Eight));
    for band in [(0.0, 20.0), (20.0, 45.0), (45.0, 70.0)] {
        let mesh_s = hcommon::validate::validate_sphere(&surface, &baked.map, band, 400, 9).score;
        let flat_s = hcommon::validate::validate_sphere(&surface, &flat, band, 400, 9).score;
        assert!(mesh_s.mean_err <= 0.5, "{band:?}: {mesh_s:?}");
        assert!(mesh_s.mismatch_outside_band < 0.01, "{band:?}: {mesh_s:?}");
        assert!(
            mesh_s.mean_err < flat_s.mean_err / 5.0,
            "{band:?}: {mesh_s:?} vs {flat_s:?}"
        );
    }
    let sixteen = bake(
        &mesh,
        &surface,
        &MeshHorizonOptions {
            directions: Directions::Sixteen,
            ..opts
        },
    )
    .unwrap();
    let polar =
        hcommon::validate::validate_sphere(&surface, &sixteen.map, (70.0, 90.0), 400, 9).score;
    assert!(
        polar.mean_err <= 0.6 && polar.mismatch_outside_band < 0.01,
        "{polar:?}"
    );
    // Three horizons per interval, the stored values their least-squares lerp: better in every
    // band, and most where the horizon turns fastest (the poles).
    let fitted = bake(&mesh, &surface, &MeshHorizonOptions { azimuth_samples: 3, ..opts }).unwrap();
    for band in [(0.0, 45.0), (70.0, 90.0)] {
        let exact = hcommon::validate::validate_sphere(&surface, &baked.map, band, 400, 9).score;
        let fit = hcommon::validate::validate_sphere(&surface, &fitted.map, band, 400, 9).score;
        assert!(fit.mean_err < 0.85 * exact.mean_err, "{band:?}: fitted {fit:?} vs exact {exact:?}");
        assert!(fit.mismatch_outside_band <= exact.mismatch_outside_band, "{band:?}: {fit:?} vs {exact:?}");
    }
}

#[test]
fn torus_is_exact_at_the_stored_azimuths_and_within_the_goal_on_its_outer_half() {
    let n = 32;
    let surface = Surface::new(hcommon::waves(n, n, 6, 3, 11), 0.03, Edge::Wrap).unwrap();
    let m = TorusMapping::UNIT_OUTER_EQUATOR;
    let mesh = common::truth_torus(n, n, m.major, m.minor, m.repeat_u);
    let opts = MeshHorizonOptions { scale: WorldScale::Fixed(1.0), ..MeshHorizonOptions::default() };
    let baked = bake(&mesh, &surface, &opts).unwrap();
    let truth = HorizonTruth::torus(&surface, m, 22).unwrap();
    for j in [0, n / 4, n / 2, n - 1] {
        for i in (0..n).step_by(5) {
            for k in 0..8 {
                let (c, s) = Directions::Eight.direction(k);
                let t = truth.true_horizon_at(i, j, (s as f32).atan2(c as f32));
                let a = baked.map.alpha_degrees(i, j, k);
                assert!((a - t).abs() < 0.01, "texel ({i}, {j}) direction {k}: {a} vs {t}");
            }
        }
    }
    let flat = bake_sweep(&surface, &HorizonOptions::new(Directions::Eight));
    let scored = |map: &relief_horizon::HorizonMap, band| {
        let samples = truth.samples_between_latitudes(band, 400, &mut SplitMix64::new(9));
        println!("{band:?}: {} of {} samples see the sky blocked overhead", samples.iter().filter(|s| s.true_horizon >= HIGHEST_DEG).count(), samples.len());
        score(&samples, |i, j| map.sin_alpha(i, j), |s, light| shadow(s, light, 0.0) == 1.0)
    };
    // The outer (convex) half meets the goal. On the inner half the tube's far side, across the
    // hole, blocks the sky above the normal for some azimuths and not for their neighbours:
    // there the horizon jumps to its ceiling between two stored azimuths and visibility is not
    // monotone in elevation, which no interpolated horizon map follows (exact at the stored
    // azimuths, checked above); the mesh bake still beats the flat one there.
    let (outer, outer_flat) = (scored(&baked.map, (45.0, 90.0)), scored(&flat, (45.0, 90.0)));
    println!("outer: mesh {outer:?}\n       flat {outer_flat:?}");
    assert!(outer.mean_err <= 0.5 && outer.mismatch_outside_band < 0.01, "{outer:?}");
    assert!(outer.mean_err < outer_flat.mean_err / 3.0, "{outer:?} vs {outer_flat:?}");
    let (inner, inner_flat) = (scored(&baked.map, (0.0, 45.0)), scored(&flat, (0.0, 45.0)));
    println!("inner: mesh {inner:?}\n       flat {inner_flat:?}");
    assert!(inner.mean_err < inner_flat.mean_err && inner.mismatch < inner_flat.mismatch, "{inner:?} vs {inner_flat:?}");
}

#[test]
fn torus_and_islands_bake_finite_maps_and_ao() {
    let n = 24;
    let surface = Surface::new(hcommon::waves(n, n, 6, 3, 5), 0.02, Edge::Wrap).unwrap();
    for mesh in [
        common::split(&shapes::torus(16, 8, false)),
        common::split(&common::islands()),
    ] {
        let atlas = Atlas::new(&mesh, &AtlasOptions::new(n, n)).unwrap();
        let d = DisplacedMesh::new(&mesh, &surface, &atlas, WorldScale::PerIsland).unwrap();
        let map = bake_horizon(&d, Directions::Eight).unwrap();
        let ao = bake_ao(&d, 8);
        assert!(
            map.as_slice()
                .iter()
                .all(|v| v.is_finite() && (-1.0..=1.0).contains(v))
        );
        assert!(ao.iter().all(|v| (0.0..=1.0).contains(v)));
        // Every covered texel got a horizon; the horizon map's own AO of these horizons is the
        // AO bake's (same azimuths, same integral).
        for (a, b) in map.ambient_occlusion().iter().zip(&ao) {
            assert!((a - b).abs() < 1e-5, "{a} {b}");
        }
        assert!(d.rays() > 0);
    }
}

#[test]
fn scales_gutter_values_and_bad_input() {
    let n = 40;
    let surface = Surface::new(hcommon::waves(n, n, 6, 3, 5), 0.02, Edge::Wrap).unwrap();
    let mesh = common::split(&common::islands());
    let atlas = Atlas::new(&mesh, &AtlasOptions::new(n, n)).unwrap();
    // Islands A and B: 1 unit of length over 0.4 UV units; C and D: over 0.3.
    let per_island = DisplacedMesh::new(&mesh, &surface, &atlas, WorldScale::PerIsland).unwrap();
    let (lo, hi) = per_island.scale_range();
    assert!(
        (lo - 2.5).abs() < 1e-4 && (hi - 1.0 / 0.3).abs() < 1e-4,
        "{lo} {hi}"
    );
    let per_mesh = DisplacedMesh::new(&mesh, &surface, &atlas, WorldScale::PerMesh).unwrap();
    let expect = (4.0f32 / (2.0 * 0.16 + 2.0 * 0.09)).sqrt();
    assert!((per_mesh.scale_range().0 - expect).abs() < 1e-4);
    // Gutter texels carry their source's values.
    let map = bake_horizon(&per_mesh, Directions::Eight).unwrap();
    let mut gutter = 0;
    for j in 0..n {
        for i in 0..n {
            let Some(s) = atlas.sample(i, j).filter(|s| s.gutter) else {
                continue;
            };
            gutter += 1;
            assert_eq!(
                map.sin_alpha(i, j),
                map.sin_alpha(s.source % n, s.source / n)
            );
        }
    }
    assert!(gutter > 0);
    // Bad input.
    let small = Atlas::new(&mesh, &AtlasOptions::new(8, 8)).unwrap();
    assert!(matches!(
        DisplacedMesh::new(&mesh, &surface, &small, WorldScale::PerMesh),
        Err(BakeError::SizeMismatch { .. })
    ));
    for s in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert!(matches!(
            DisplacedMesh::new(&mesh, &surface, &atlas, WorldScale::Fixed(s)),
            Err(BakeError::BadScale(_))
        ));
    }
    let mut no_uv = mesh.clone();
    no_uv.mesh.uvs.clear();
    assert!(matches!(
        bake(&no_uv, &surface, &MeshHorizonOptions::default()),
        Err(BakeError::Atlas(_))
    ));
    // A flat surface on a plane: every horizon is the plane's own (0) or below.
    let flat = Surface::new(HeightField::flat(8, 8, 0.5).unwrap(), 0.1, Edge::Clamp).unwrap();
    let baked = bake(
        &common::split(&shapes::plane(2, 2)),
        &flat,
        &MeshHorizonOptions {
            ao_azimuths: Some(8),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        baked.map.as_slice().iter().all(|&v| v <= 1e-4),
        "{:?}",
        baked.map.as_slice()
    );
    assert!(baked.ao.unwrap().iter().all(|&v| (v - 1.0).abs() < 1e-6));
}

#[test]
fn a_search_distance_on_a_plane_is_the_flat_bakes() {
    let n = 32;
    let surface = Surface::new(windowed(n), 0.03, Edge::Clamp).unwrap();
    let mesh = common::split(&shapes::plane(1, 1));
    let whole = bake(&mesh, &surface, &MeshHorizonOptions::default()).unwrap().map;
    // Far enough to take in the whole plane: the same bake.
    let far = MeshHorizonOptions { max_distance: Some(2.0), ..MeshHorizonOptions::default() };
    assert_eq!(bake(&mesh, &surface, &far).unwrap().map.as_slice(), whole.as_slice());
    // Four texels: against the sweep with the same limit, away from the border (where the sweep
    // sees the clamped border extruded and the mesh nothing).
    let t = 4.0 / n as f32;
    let near = bake(&mesh, &surface, &MeshHorizonOptions { max_distance: Some(t), ..MeshHorizonOptions::default() }).unwrap().map;
    let sweep = bake_sweep(&surface, &HorizonOptions::new(Directions::Eight).try_with_max_distance(t).unwrap());
    let (mut diffs, mut lower) = (Vec::new(), 0usize);
    for j in 5..n - 5 {
        for i in 5..n - 5 {
            for k in 0..8 {
                let (m, w, a) = (near.alpha_degrees(i, j, k), sweep.alpha_degrees(i, j, k), whole.alpha_degrees(i, j, k));
                assert!(m.is_finite());
                // A limited search never sees more than the whole one.
                assert!(m <= a + 1e-3, "texel ({i}, {j}) direction {k}: {m} > {a}");
                lower += usize::from(m < a - 0.5);
                // The axis directions' limit is a whole number of samples for the sweep too.
                if k % 2 == 0 {
                    diffs.push((m - w).abs());
                }
            }
        }
    }
    let mean = diffs.iter().sum::<f32>() / diffs.len() as f32;
    let max = diffs.iter().copied().fold(0.0f32, f32::max);
    println!("limited mesh vs sweep on the axes: mean {mean}°, max {max}°; {lower} horizons lowered");
    assert!(mean < 0.1 && max < 1.0, "mean {mean} max {max}");
    assert!(lower > 100, "the limit cuts far ridges off: {lower}");
    // Bad distances are typed errors.
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let o = MeshHorizonOptions { max_distance: Some(bad), ..MeshHorizonOptions::default() };
        assert!(matches!(bake(&mesh, &surface, &o), Err(BakeError::MaxDistance(_))), "{bad}");
    }
}
