//! The bakers against each other and against hand-computed horizons; the extremes.

mod common;

use glam::Vec3;
use relief_field::{Edge, HeightField, Surface};
use relief_horizon::{
    Directions, HorizonError, HorizonMap, HorizonOptions, Method, TextureRange, bake, shadow,
};

fn opts(d: Directions, max: Option<f32>) -> HorizonOptions {
    let o = HorizonOptions::new(d);
    match max {
        Some(t) => o.try_with_max_distance(t).unwrap(),
        None => o,
    }
}

/// Largest difference in degrees between two maps.
fn max_diff_deg(a: &HorizonMap, b: &HorizonMap) -> f32 {
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .map(|(x, y)| (x.asin().to_degrees() - y.asin().to_degrees()).abs())
        .fold(0.0, f32::max)
}

fn all_finite(m: &HorizonMap) -> bool {
    m.as_slice().iter().all(|v| v.is_finite() && (-1.0..=1.0).contains(v))
}

#[test]
fn sweep_equals_march_on_axis_and_diagonal_directions() {
    for (field, amp) in [
        (common::noise(23, 23, 1), 0.05),
        (common::waves(32, 32, 6, 4, 2), 0.1),
        (common::noise(17, 17, 3), 2.0),
    ] {
        for edge in [Edge::Clamp, Edge::Wrap, Edge::Mirror] {
            let s = Surface::new(field.clone(), amp, edge).unwrap();
            for d in [Directions::Four, Directions::Eight] {
                for max in [None, Some(0.05), Some(0.3), Some(5.0)] {
                    let o = opts(d, max);
                    let sweep = bake(&s, &o, Method::Sweep);
                    let march = bake(&s, &o, Method::March);
                    assert!(all_finite(&sweep) && all_finite(&march));
                    let diff = max_diff_deg(&sweep, &march);
                    assert!(diff <= 0.01, "{edge:?} {d:?} {max:?} amp {amp}: {diff}°");
                }
            }
        }
    }
}

#[test]
fn sweep_equals_march_on_axis_directions_of_non_square_fields() {
    for (w, h) in [(19, 7), (5, 30), (1, 9), (12, 1)] {
        let field = common::noise(w, h, u64::from(w * 100 + h));
        for edge in [Edge::Clamp, Edge::Wrap] {
            let s = Surface::new(field.clone(), 0.2, edge).unwrap();
            for max in [None, Some(0.4)] {
                let o = opts(Directions::Four, max);
                let diff = max_diff_deg(&bake(&s, &o, Method::Sweep), &bake(&s, &o, Method::March));
                assert!(diff <= 0.01, "{w}x{h} {edge:?} {max:?}: {diff}°");
            }
        }
    }
}

/// Directions that are not axes or diagonals are resampled along lines: a bounded difference,
/// measured here on smooth fields (observed, worst texel / mean: 40x40 clamp 0.79° / 0.009°,
/// wrap 0.86° / 0.019°; 36x20 clamp 0.76° / 0.008°, wrap 0.94° / 0.027°).
#[test]
fn resampled_directions_stay_close_to_the_march_on_smooth_fields() {
    for (field, bound) in [(common::waves(40, 40, 5, 3, 9), 1.2), (common::waves(36, 20, 5, 3, 4), 1.2)] {
        for edge in [Edge::Clamp, Edge::Wrap] {
            let s = Surface::new(field.clone(), 0.05, edge).unwrap();
            let o = opts(Directions::Sixteen, None);
            let (sweep, march) = (bake(&s, &o, Method::Sweep), bake(&s, &o, Method::March));
            let diff = max_diff_deg(&sweep, &march);
            let mean = sweep
                .as_slice()
                .iter()
                .zip(march.as_slice())
                .map(|(x, y)| (x.asin() - y.asin()).abs().to_degrees())
                .sum::<f32>()
                / sweep.as_slice().len() as f32;
            assert!(diff <= bound && mean < 0.05, "{edge:?}: max {diff}°, mean {mean}°");
        }
    }
}

#[test]
fn a_wall_gives_the_hand_computed_horizon() {
    // Column 6 is 1 high, the rest 0; amplitude 0.5 UV, texel 1/16 UV.
    let field = HeightField::from_fn(16, 4, |i, _| if i == 6 { 1.0 } else { 0.0 }).unwrap();
    let s = Surface::new(field, 0.5, Edge::Clamp).unwrap();
    let m = bake(&s, &opts(Directions::Four, None), Method::Sweep);
    for i in 0..6 {
        let dist = (6 - i) as f32 / 16.0;
        let want = (0.5f32 / dist).atan().sin();
        assert!((m.sin_alpha(i, 1)[0] - want).abs() < 1e-6, "texel {i}");
        // Looking away from the wall: open sky down to the base plane.
        assert_eq!(m.sin_alpha(i, 1)[2], 0.0);
    }
    // Along the wall (v) nothing rises.
    assert_eq!(m.sin_alpha(3, 1)[1], 0.0);
    // The wall's own top sees nothing above it either way.
    assert_eq!(m.sin_alpha(6, 2)[0], 0.0);
}

#[test]
fn a_flat_field_has_a_zero_horizon_everywhere() {
    for edge in [Edge::Clamp, Edge::Wrap] {
        let s = Surface::new(HeightField::flat(9, 6, 0.7).unwrap(), 0.3, edge).unwrap();
        for d in [Directions::Four, Directions::Eight, Directions::Sixteen] {
            for method in [Method::Sweep, Method::March] {
                let m = bake(&s, &opts(d, None), method);
                assert!(m.as_slice().iter().all(|&v| v == 0.0), "{edge:?} {d:?} {method:?}");
                // Lit for every light above the plane, shadowed for every light below it, and
                // a light exactly at the horizon counts as lit.
                let t = m.sin_alpha(4, 3);
                for az in 0..24 {
                    let a = az as f32 * 15f32.to_radians();
                    for el in [-30.0f32, -0.5, 0.5, 10.0, 89.9] {
                        let e = el.to_radians();
                        let l = Vec3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin());
                        assert_eq!(shadow(t, l, 0.0), if el > 0.0 { 1.0 } else { 0.0 });
                    }
                    assert_eq!(shadow(t, Vec3::new(a.cos(), a.sin(), 0.0), 0.0), 1.0);
                }
                assert_eq!(shadow(t, Vec3::Z, 0.0), 1.0);
            }
        }
    }
}

#[test]
fn a_single_spike_shadows_only_the_texels_that_see_it() {
    let (n, c) = (21u32, 10u32);
    let field = HeightField::from_fn(n, n, |i, j| if (i, j) == (c, c) { 1.0 } else { 0.0 }).unwrap();
    let s = Surface::new(field, 0.2, Edge::Clamp).unwrap();
    let m = bake(&s, &opts(Directions::Eight, None), Method::Sweep);
    for j in 0..n {
        for i in 0..n {
            let (di, dj) = (c as i32 - i as i32, c as i32 - j as i32);
            for k in 0..8u32 {
                let (dx, dy) = Directions::Eight.direction(k);
                let step = |x: f64| if x > 0.1 { 1 } else if x < -0.1 { -1 } else { 0 };
                let (dx, dy) = (step(dx), step(dy));
                // The spike lies on direction k's ray from (i, j) iff it is a positive multiple.
                let on_ray = (1..n as i32).any(|t| (dx * t, dy * t) == (di, dj));
                let v = m.sin_alpha(i, j)[k as usize];
                if on_ray {
                    let dist = ((di * di + dj * dj) as f32).sqrt() / n as f32;
                    let want = (0.2 / dist).atan().sin();
                    assert!((v - want).abs() < 1e-5, "({i},{j}) k {k}: {v} vs {want}");
                    // A light just below that elevation, from that direction, is shadowed.
                    let e = want.asin() - 0.01;
                    let (cx, cy) = Directions::Eight.direction(k);
                    let l = Vec3::new(e.cos() * cx as f32, e.cos() * cy as f32, e.sin());
                    assert_eq!(shadow(m.sin_alpha(i, j), l, 0.0), 0.0, "({i},{j}) k {k}");
                } else {
                    assert_eq!(v, 0.0, "({i},{j}) k {k}");
                }
            }
        }
    }
}

#[test]
fn zero_amplitude_and_one_texel_fields_are_flat() {
    let field = common::noise(13, 11, 5);
    for edge in [Edge::Clamp, Edge::Wrap, Edge::Mirror] {
        let s = Surface::new(field.clone(), 0.0, edge).unwrap();
        for method in [Method::Sweep, Method::March] {
            let m = bake(&s, &opts(Directions::Sixteen, None), method);
            assert!(m.as_slice().iter().all(|&v| v == 0.0), "{edge:?} {method:?}");
            // With a distance limit a flat surface is still exactly at the base plane.
            let m = bake(&s, &opts(Directions::Eight, Some(0.2)), method);
            assert!(m.as_slice().iter().all(|&v| v == 0.0), "{edge:?} {method:?}");
        }
        let one = Surface::new(HeightField::flat(1, 1, 0.6).unwrap(), 3.0, edge).unwrap();
        for d in [Directions::Four, Directions::Eight, Directions::Sixteen] {
            for method in [Method::Sweep, Method::March] {
                let m = bake(&one, &opts(d, None), method);
                assert_eq!(m.as_slice(), vec![0.0; d.count() as usize].as_slice());
                assert_eq!(m.ambient_occlusion(), vec![1.0]);
            }
        }
    }
}

#[test]
fn huge_amplitudes_and_tiny_distances_stay_finite() {
    let field = common::noise(9, 9, 8);
    for amp in [f32::MAX, 1e30, 1e-30, f32::MIN_POSITIVE] {
        for edge in [Edge::Clamp, Edge::Wrap] {
            let s = Surface::new(field.clone(), amp, edge).unwrap();
            for max in [None, Some(1e-30), Some(f32::MAX)] {
                for method in [Method::Sweep, Method::March] {
                    let m = bake(&s, &opts(Directions::Sixteen, max), method);
                    assert!(all_finite(&m), "{amp} {edge:?} {max:?} {method:?}");
                    assert!(m.ambient_occlusion().iter().all(|a| (0.0..=1.0).contains(a)));
                }
            }
        }
    }
    // A limit shorter than one texel leaves nothing to occlude.
    let s = Surface::new(field, 1.0, Edge::Clamp).unwrap();
    let m = bake(&s, &opts(Directions::Four, Some(1e-3)), Method::Sweep);
    assert!(m.as_slice().iter().all(|&v| v == -1.0));
}

#[test]
fn a_distance_limit_lets_a_peak_see_below_its_base_plane() {
    // A cone: texel (4, 4) is the peak; within a short limit everything is lower.
    let field = HeightField::from_fn(9, 9, |i, j| {
        1.0 - ((i as f32 - 4.0).abs().max((j as f32 - 4.0).abs())) / 4.0
    })
    .unwrap();
    let s = Surface::new(field, 0.1, Edge::Clamp).unwrap();
    let m = bake(&s, &opts(Directions::Four, Some(1.5 / 9.0)), Method::Sweep);
    let want = (-(0.1f32 / 4.0) / (1.0 / 9.0)).atan().sin();
    for v in m.sin_alpha(4, 4) {
        assert!((v - want).abs() < 1e-6, "{v} vs {want}");
    }
    // Unlimited, the clamped plane far away comes back to the base plane: alpha = 0.
    let m = bake(&s, &opts(Directions::Four, None), Method::Sweep);
    assert!(m.sin_alpha(4, 4).iter().all(|&v| v == 0.0));
}

#[test]
fn wrap_seams_are_invisible() {
    // Rolling a tiling field by half a tile moves its horizons with it, exactly on the axis and
    // diagonal directions.
    let (w, h) = (24u32, 24u32);
    let field = common::waves(w, h, 5, 3, 77);
    let rolled = HeightField::from_fn(w, h, |i, j| field.get((i + w / 2) % w, j).unwrap()).unwrap();
    let tiled = HeightField::from_fn(2 * w, h, |i, j| field.get(i % w, j).unwrap()).unwrap();
    let o = opts(Directions::Eight, None);
    let a = bake(&Surface::new(field, 0.08, Edge::Wrap).unwrap(), &o, Method::Sweep);
    let b = bake(&Surface::new(rolled, 0.08, Edge::Wrap).unwrap(), &o, Method::Sweep);
    let t = bake(&Surface::new(tiled, 0.16, Edge::Wrap).unwrap(), &o, Method::Sweep);
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (a.sin_alpha((i + w / 2) % w, j), b.sin_alpha(i, j));
            for k in 0..8 {
                assert!((x[k] - y[k]).abs() < 1e-6, "({i},{j}) k {k}");
            }
            // The field tiled twice along u (amplitude doubled to keep the physical size:
            // the UV square is twice as long in texels) has the same axis horizons on both
            // copies, across the seam.
            for k in [0usize, 4] {
                let (l, r) = (t.sin_alpha(i, j)[k], t.sin_alpha(i + w, j)[k]);
                assert!((l - r).abs() < 1e-6, "tiled ({i},{j}) k {k}");
            }
        }
    }
}

#[test]
fn packing_puts_direction_4t_plus_c_in_channel_c_of_texture_t() {
    let field = common::noise(5, 3, 2);
    let s = Surface::new(field, 0.3, Edge::Wrap).unwrap();
    let m = bake(&s, &opts(Directions::Sixteen, Some(0.3)), Method::Sweep);
    assert!(m.as_slice().iter().any(|&v| v < 0.0), "the limit makes some horizons negative");
    for t in 0..4 {
        let signed = m.texture(t, TextureRange::Signed).unwrap();
        let unorm = m.texture(t, TextureRange::Unorm).unwrap();
        assert_eq!(signed.len(), 5 * 3 * 4);
        for j in 0..3u32 {
            for i in 0..5u32 {
                for c in 0..4 {
                    let v = m.sin_alpha(i, j)[4 * t + c];
                    let at = ((j * 5 + i) * 4) as usize + c;
                    assert_eq!(signed[at], v);
                    assert_eq!(unorm[at], v.max(0.0));
                }
            }
        }
    }
    assert!(matches!(m.texture(4, TextureRange::Signed), Err(HorizonError::NoSuchTexture { .. })));
    assert_eq!(HorizonMap::channel_azimuth_degrees(Directions::Eight, 1, 2), 270.0);
    let back = HorizonMap::from_sin_alpha(5, 3, Directions::Sixteen, m.as_slice().to_vec()).unwrap();
    assert_eq!(back, m);
    assert!(HorizonMap::from_sin_alpha(5, 3, Directions::Four, vec![0.0; 59]).is_err());
    assert!(HorizonMap::from_sin_alpha(1, 1, Directions::Four, vec![0.0, 2.0, 0.0, 0.0]).is_err());
    assert!(HorizonMap::from_sin_alpha(1, 1, Directions::Four, vec![f32::NAN; 4]).is_err());
    assert!(Directions::try_from_count(6).is_err());
    assert!(HorizonOptions::new(Directions::Four).try_with_max_distance(0.0).is_err());
    assert!(HorizonOptions::new(Directions::Four).try_with_max_distance(f32::NAN).is_err());
}

#[test]
fn ambient_occlusion_is_one_in_the_open_and_lower_in_a_pit() {
    let field = HeightField::from_fn(15, 15, |i, j| if (i, j) == (7, 7) { 0.0 } else { 1.0 }).unwrap();
    let s = Surface::new(field, 0.1, Edge::Wrap).unwrap();
    let m = bake(&s, &opts(Directions::Eight, None), Method::Sweep);
    let ao = m.ambient_occlusion();
    // The pit's walls are one texel (1/15) away and 0.1 high: alpha = atan(1.5) on the axes.
    let pit = ao[7 * 15 + 7];
    assert!(pit < 0.7 && pit > 0.2, "{pit}");
    assert_eq!(ao[0], 1.0);
    // A uniform horizon alpha gives exactly 1 - sin² alpha.
    let uni = HorizonMap::from_sin_alpha(1, 1, Directions::Four, vec![0.5; 4]).unwrap();
    assert!((uni.ambient_occlusion()[0] - 0.75).abs() < 1e-6);
}

#[test]
fn sampling_and_fetching_follow_the_field_conventions() {
    let m = HorizonMap::from_sin_alpha(2, 1, Directions::Four, vec![0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.0, 0.0])
        .unwrap();
    assert_eq!(m.fetch(2, 0, Edge::Wrap), m.sin_alpha(0, 0));
    assert_eq!(m.fetch(2, 0, Edge::Clamp), m.sin_alpha(1, 0));
    let mut out = [0.0; 4];
    m.sample_bilinear(glam::Vec2::new(0.5, 0.5), Edge::Clamp, &mut out);
    assert_eq!(out, [0.5, 0.25, 0.0, 0.0]);
    m.sample_bilinear(glam::Vec2::new(f32::NAN, 0.5), Edge::Wrap, &mut out);
    assert!(out.iter().all(|v| v.is_finite()));
}

#[test]
fn progress_is_reported_per_direction() {
    let s = Surface::new(common::noise(4, 4, 1), 0.1, Edge::Wrap).unwrap();
    let seen = std::sync::Mutex::new(Vec::new());
    let _ = relief_horizon::bake_with_progress(&s, &opts(Directions::Eight, None), Method::Sweep, &|d, t| {
        seen.lock().unwrap().push((d, t));
    });
    assert_eq!(seen.into_inner().unwrap(), (1..=8).map(|d| (d, 8)).collect::<Vec<_>>());
}

#[test]
fn marching_some_rows_gives_those_rows_of_the_full_march() {
    let field = common::noise(19, 13, 5);
    for edge in [Edge::Clamp, Edge::Wrap, Edge::Mirror] {
        let s = Surface::new(field.clone(), 0.2, edge).unwrap();
        for d in [Directions::Four, Directions::Sixteen] {
            let o = opts(d, Some(0.4));
            let full = bake(&s, &o, Method::March);
            let rows = [12u32, 0, 7, 7];
            let part = relief_horizon::march_rows(&s, &o, &rows).unwrap();
            let per_row = 19 * d.count() as usize;
            assert_eq!(part.len(), rows.len() * per_row);
            for (n, &j) in rows.iter().enumerate() {
                let want = &full.as_slice()[j as usize * per_row..][..per_row];
                assert_eq!(&part[n * per_row..][..per_row], want, "{edge:?} {d:?} row {j}");
            }
        }
    }
    let s = Surface::new(field, 0.2, Edge::Wrap).unwrap();
    let o = opts(Directions::Four, None);
    assert_eq!(relief_horizon::march_rows(&s, &o, &[3, 13]), Err(HorizonError::NoSuchRow { row: 13, height: 13 }));
    assert_eq!(relief_horizon::march_rows(&s, &o, &[]), Ok(Vec::new()));
}
