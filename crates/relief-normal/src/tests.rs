//! Unit tests of the height-to-normal stage.

use glam::{Vec2, Vec3};
use relief_field::{Edge, HeightField, Surface};

use crate::analytic::{Analytic, table_fields};
use crate::*;

const EDGES: [Edge; 3] = [Edge::Clamp, Edge::Wrap, Edge::Mirror];

fn opts(filter: Filter) -> NormalOptions {
    NormalOptions { filter, ..Default::default() }
}

/// A deterministic pseudo-random field.
fn noise(w: u32, h: u32, seed: u32) -> HeightField {
    HeightField::from_fn(w, h, |i, j| {
        let mut x = i.wrapping_mul(0x9e37_79b1) ^ j.wrapping_mul(0x85eb_ca6b) ^ seed.wrapping_mul(0xc2b2_ae35);
        x ^= x >> 15;
        x = x.wrapping_mul(0x2c1b_3c6d);
        x ^= x >> 12;
        (x & 0xffff) as f32 / 65535.0
    })
    .unwrap()
}

fn assert_unit(map: &NormalMap, what: &str) {
    for n in map.as_slice() {
        assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-5 && n.z >= 0.0, "{what}: {n:?}");
    }
}

#[test]
fn lecture_cross_product() {
    // cross((1, 0, d_x), (0, 1, d_y)) = (-d_x, -d_y, 1).
    let (dx, dy) = (0.3f32, -1.7f32);
    let c = Vec3::new(1.0, 0.0, dx).cross(Vec3::new(0.0, 1.0, dy));
    assert!((normal_from_slopes(dx, dy) - c.normalize()).length() < 1e-6);
    assert_eq!(normal_from_slopes(0.0, 0.0), Vec3::Z);
    assert_eq!(normal_from_slopes(-0.0, -0.0).to_array(), [0.0, 0.0, 1.0]);
    for s in [f32::MAX, f32::MIN, f32::INFINITY, f32::NAN, 1e30] {
        let n = normal_from_slopes(s, s);
        assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-5, "{s}: {n:?}");
    }
}

#[test]
fn ramps_give_their_exact_slope_with_every_filter() {
    // h = (2i + 3j) / 100 on a 12x10 field: dh/di = 0.02, dh/dj = 0.03 per texel.
    let field = HeightField::from_fn(12, 10, |i, j| (2 * i + 3 * j) as f32 / 100.0).unwrap();
    let surface = Surface::new(field, 0.5, Edge::Clamp).unwrap();
    let s = surface.scale_factor();
    let exact = Vec2::new(s.x * 0.02, s.y * 0.03);
    for filter in Filter::ALL {
        let d = slopes(&surface, &opts(filter));
        let r = filter.radius() as usize;
        for j in r..10 - r {
            for i in r..12 - r {
                let got = d[j * 12 + i];
                assert!((got - exact).abs().max_element() < 1e-5, "{filter} ({i}, {j}): {got} vs {exact}");
            }
        }
        let n = normal_map(&surface, &opts(filter)).normal(5, 5);
        assert!((n - normal_from_slopes(exact.x, exact.y)).length() < 1e-6, "{filter}");
    }
}

#[test]
fn central_difference_is_the_lectures_formula() {
    let field = noise(9, 7, 1);
    let surface = Surface::new(field.clone(), 0.1, Edge::Wrap).unwrap();
    let s = surface.scale_factor();
    let d = slopes(&surface, &opts(Filter::Central));
    for j in 0..7i64 {
        for i in 0..9i64 {
            let dx = s.x / 2.0 * (field.texel(i + 1, j, Edge::Wrap) - field.texel(i - 1, j, Edge::Wrap));
            let dy = s.y / 2.0 * (field.texel(i, j + 1, Edge::Wrap) - field.texel(i, j - 1, Edge::Wrap));
            let got = d[(j * 9 + i) as usize];
            assert!((got - Vec2::new(dx, dy)).abs().max_element() < 1e-6, "({i}, {j})");
        }
    }
}

#[test]
fn sobel_matches_a_direct_3x3_convolution() {
    let field = noise(11, 6, 2);
    for edge in EDGES {
        let surface = Surface::new(field.clone(), 0.05, edge).unwrap();
        let s = surface.scale_factor();
        let d = slopes(&surface, &opts(Filter::Sobel3));
        for j in 0..6i64 {
            for i in 0..11i64 {
                let t = |di: i64, dj: i64| field.texel(i + di, j + dj, edge);
                let gx = (t(1, -1) + 2.0 * t(1, 0) + t(1, 1) - t(-1, -1) - 2.0 * t(-1, 0) - t(-1, 1)) / 8.0;
                let gy = (t(-1, 1) + 2.0 * t(0, 1) + t(1, 1) - t(-1, -1) - 2.0 * t(0, -1) - t(1, -1)) / 8.0;
                let got = d[(j * 11 + i) as usize];
                assert!((got - Vec2::new(s.x * gx, s.y * gy)).abs().max_element() < 1e-5, "{edge:?} ({i}, {j})");
            }
        }
    }
}

#[test]
fn zero_amplitude_is_exactly_flat() {
    let field = noise(13, 5, 3);
    for edge in EDGES {
        let surface = Surface::new(field.clone(), 0.0, edge).unwrap();
        for filter in Filter::ALL {
            for depth in [false, true] {
                let map = normal_map(&surface, &NormalOptions { filter, depth, threads: Threads::Single });
                assert!(map.as_slice().iter().all(|n| n.to_array() == [0.0, 0.0, 1.0]), "{filter} {edge:?}");
                let rgb = map.encode(NormalEncoding::Rgb8, YConvention::Up);
                let EncodedNormals::U8 { data, .. } = rgb else { unreachable!() };
                assert!(data.chunks_exact(3).all(|t| t == [128, 128, 255]));
            }
        }
    }
}

#[test]
fn huge_amplitude_gives_unit_normals() {
    let field = noise(17, 9, 4);
    for amplitude in [1e6, 1e30, f32::MAX] {
        for edge in EDGES {
            let surface = Surface::new(field.clone(), amplitude, edge).unwrap();
            for filter in Filter::ALL {
                let map = normal_map(&surface, &opts(filter));
                assert_unit(&map, &format!("{amplitude} {filter} {edge:?}"));
                for d in slopes(&surface, &opts(filter)) {
                    assert!(d.is_finite());
                }
            }
        }
    }
}

#[test]
fn tiny_fields() {
    for (w, h) in [(1, 1), (1, 7), (7, 1), (2, 2), (2, 1), (3, 2)] {
        let field = noise(w, h, 5);
        for edge in EDGES {
            let surface = Surface::new(field.clone(), 0.3, edge).unwrap();
            for filter in Filter::ALL {
                let map = normal_map(&surface, &opts(filter));
                assert_eq!((map.width(), map.height()), (w, h));
                assert_unit(&map, &format!("{w}x{h} {filter} {edge:?}"));
                for level in map.mip_chain() {
                    assert_unit(&level.normals, "mip");
                }
                let back = height_from_normals(&map, &InverseOptions { edge, ..Default::default() }).unwrap();
                assert!(back.z.iter().all(|z| z.is_finite() && *z >= 0.0));
            }
        }
        // One texel has no neighbours: flat whatever the edge.
        if (w, h) == (1, 1) {
            let s = Surface::new(HeightField::flat(1, 1, 0.7).unwrap(), 5.0, Edge::Clamp).unwrap();
            assert_eq!(normal_map(&s, &opts(Filter::Sobel5)).normal(0, 0), Vec3::Z);
        }
    }
}

#[test]
fn wrap_tiles_without_a_seam_on_odd_sizes() {
    // Rolling the field by k columns and rows must roll its normal map exactly: then column 0
    // is computed from column w-1 exactly as any interior column is from its neighbour.
    let (w, h) = (37u32, 23u32);
    let field = noise(w, h, 6);
    let (ki, kj) = (5u32, 11u32);
    let rolled = HeightField::from_fn(w, h, |i, j| field.get((i + ki) % w, (j + kj) % h).unwrap()).unwrap();
    for filter in Filter::ALL {
        let a = normal_map(&Surface::new(field.clone(), 0.02, Edge::Wrap).unwrap(), &opts(filter));
        let b = normal_map(&Surface::new(rolled.clone(), 0.02, Edge::Wrap).unwrap(), &opts(filter));
        for j in 0..h {
            for i in 0..w {
                let (x, y) = ((i + ki) % w, (j + kj) % h);
                assert!((a.normal(x, y) - b.normal(i, j)).length() < 1e-6, "{filter} ({i}, {j})");
            }
        }
    }
}

#[test]
fn upper_side_of_a_bump_is_green_under_y_up() {
    let field = Analytic::Gaussian { sigma: 0.15 }.field(32, 32);
    let surface = Surface::new(field, 0.1, Edge::Clamp).unwrap();
    let map = normal_map(&surface, &opts(Filter::Sobel3));
    // Row 24 is above the centre (larger v), row 8 below.
    let (upper, lower) = (map.normal(16, 24), map.normal(16, 8));
    assert!(upper.y > 0.1 && lower.y < -0.1, "{upper} {lower}");
    let green = |y: YConvention, j: u32| {
        let EncodedNormals::U8 { data, .. } = map.encode(NormalEncoding::Rgb8, y) else { unreachable!() };
        data[(j as usize * 32 + 16) * 3 + 1]
    };
    assert!(green(YConvention::Up, 24) > 140 && green(YConvention::Up, 8) < 116);
    assert!(green(YConvention::Down, 24) < 116 && green(YConvention::Down, 8) > 140);
    // Depth input inverts the bump.
    let dmap = normal_map(&surface, &NormalOptions { depth: true, ..opts(Filter::Sobel3) });
    assert!(dmap.normal(16, 24).y < -0.1);
}

#[test]
fn single_and_all_threads_agree() {
    let field = noise(300, 97, 7);
    let surface = Surface::new(field, 0.01, Edge::Mirror).unwrap();
    for filter in Filter::ALL {
        let a = normal_map(&surface, &NormalOptions { filter, depth: false, threads: Threads::Single });
        let b = normal_map(&surface, &NormalOptions { filter, depth: false, threads: Threads::All });
        assert_eq!(a, b, "{filter}");
    }
}

#[test]
fn encodings_round_trip() {
    let field = noise(19, 13, 8);
    let map = normal_map(&Surface::new(field, 0.05, Edge::Wrap).unwrap(), &opts(Filter::Scharr3));
    // Worst angle after a round trip, in degrees, measured: RGB8 0.32, RG8 1.9 (z from small
    // x, y is ill-conditioned near the horizon), RGB16 0.0013.
    for (enc, bound) in [
        (NormalEncoding::Rgb8, 0.5),
        (NormalEncoding::Rgb16, 0.005),
        (NormalEncoding::Rgba32F, 1e-3),
        (NormalEncoding::Rg8, 2.5),
        (NormalEncoding::Rg16, 0.05),
    ] {
        for y in [YConvention::Up, YConvention::Down] {
            let e = map.encode(enc, y);
            assert_eq!(e.channels(), enc.channels());
            let back = NormalMap::decode(19, 13, &e, y).unwrap();
            let worst = map
                .as_slice()
                .iter()
                .zip(back.as_slice())
                .map(|(a, b)| {
                    let (a, b) = (a.as_dvec3(), b.as_dvec3());
                    a.cross(b).length().atan2(a.dot(b)).to_degrees()
                })
                .fold(0.0, f64::max);
            assert!(worst < bound, "{enc:?} {y:?}: {worst}");
        }
    }
    // Y- stores -y; decoding as Y+ sees the mirror image.
    let up = map.encode(NormalEncoding::Rgba32F, YConvention::Up).to_f32();
    let down = map.encode(NormalEncoding::Rgba32F, YConvention::Down).to_f32();
    assert!(up.chunks_exact(4).zip(down.chunks_exact(4)).all(|(a, b)| a[1] == -b[1] && a[0] == b[0]));
    // Flat RGB16 is (32768, 32768, 65535).
    let flat = NormalMap::flat(1, 1).unwrap().encode(NormalEncoding::Rgb16, YConvention::Up);
    assert_eq!(flat, EncodedNormals::U16 { channels: 3, data: vec![32768, 32768, 65535] });
    // Bad input is an error, not a panic.
    assert!(NormalMap::from_unorm(2, 2, 3, &[0.5; 11], YConvention::Up).is_err());
    assert!(NormalMap::from_unorm(1, 1, 1, &[0.5], YConvention::Up).is_err());
    assert!(NormalMap::from_signed(1, 1, 3, &[f32::NAN, 0.0, 1.0], YConvention::Up).is_err());
    assert_eq!(NormalMap::from_signed(1, 1, 3, &[0.0; 3], YConvention::Up).unwrap().normal(0, 0), Vec3::Z);
    assert!(NormalMap::new(0, 1, vec![]).is_err() && NormalMap::flat(0, 3).is_err());
}

#[test]
fn mips_average_renormalise_and_keep_the_lost_length() {
    // Columns alternate between two normals tilted 60 degrees apart.
    let a = Vec3::new(0.5, 0.0, 0.75f32.sqrt());
    let b = Vec3::new(-0.5, 0.0, 0.75f32.sqrt());
    let normals: Vec<Vec3> = (0..5 * 3).map(|k| if k % 2 == 0 { a } else { b }).collect();
    let map = NormalMap::new(5, 3, normals).unwrap();
    let chain = map.mip_chain();
    let sizes: Vec<(u32, u32)> = chain.iter().map(|l| (l.normals.width(), l.normals.height())).collect();
    assert_eq!(sizes, vec![(5, 3), (2, 1), (1, 1)]);
    assert!(chain[0].length.iter().all(|&l| l == 1.0));
    // Level 2 is the mean of all 15: 8 a and 7 b.
    let mean = (a * 8.0 + b * 7.0) / 15.0;
    let top = &chain[2];
    assert!((top.normals.normal(0, 0) - mean.normalize()).length() < 1e-6);
    assert!((top.length[0] - mean.length()).abs() < 1e-6);
    assert!(top.toksvig_variance(0) > 0.0 && top.toksvig_factor(0, 64.0) < 1.0);
    // A flat map keeps length 1 and Toksvig factor 1 at every level.
    for level in NormalMap::flat(6, 6).unwrap().mip_chain() {
        assert!(level.length.iter().all(|&l| (l - 1.0).abs() < 1e-6));
        assert!((level.toksvig_factor(0, 100.0) - 1.0).abs() < 1e-5);
    }
}

#[test]
fn mip_levels_rebuild_from_their_parts() {
    let map = NormalMap::new(5, 3, (0..15).map(|k| Vec3::new(k as f32 * 0.1 - 0.7, 0.2, 1.0)).collect()).unwrap();
    for level in map.mip_chain() {
        let again = MipLevel::new(level.normals.clone(), level.length.clone()).unwrap();
        assert_eq!(again, level);
    }
    let one = NormalMap::flat(2, 2).unwrap();
    assert!(matches!(MipLevel::new(one.clone(), vec![1.0; 3]), Err(NormalError::Shape { .. })));
    for bad in [f32::NAN, -0.1, 1.5] {
        let err = MipLevel::new(one.clone(), vec![1.0, bad, 1.0, 1.0]).expect_err("out of [0, 1]");
        assert!(matches!(err, NormalError::BadMipLength { index: 1, value } if value.to_bits() == bad.to_bits()), "{err}");
    }
    assert!(MipLevel::new(one, vec![0.0, 1.0, 0.5, 1.0]).is_ok());
}

/// RMS of `a - b` after removing each one's mean.
fn rms_up_to_constant(a: &[f32], b: &[f32]) -> f64 {
    let ma = a.iter().map(|&x| f64::from(x)).sum::<f64>() / a.len() as f64;
    let mb = b.iter().map(|&x| f64::from(x)).sum::<f64>() / b.len() as f64;
    let s: f64 = a.iter().zip(b).map(|(&x, &y)| (f64::from(x) - ma - (f64::from(y) - mb)).powi(2)).sum();
    (s / a.len() as f64).sqrt()
}

#[test]
fn inverse_recovers_the_field_up_to_a_constant() {
    // Measured RMS error relative to the field's span (1): gaussian/clamp 5.5e-4, sin/wrap 1.7e-3,
    // ramp/clamp 1.4e-3 (the clamped border halves the central difference there).
    for (field, edge, bound) in [
        (Analytic::Gaussian { sigma: 0.12 }.field(96, 80), Edge::Clamp, 8e-4),
        (Analytic::SinSin { frequency: 2.0 }.field(90, 70), Edge::Wrap, 2.5e-3),
        (Analytic::Ramp.field(40, 33), Edge::Clamp, 2e-3),
    ] {
        let amplitude = 0.05;
        let surface = Surface::new(field.clone(), amplitude, edge).unwrap();
        let map = normal_map(&surface, &opts(Filter::Central));
        let back = height_from_normals(&map, &InverseOptions { edge, ..Default::default() }).unwrap();
        let h: Vec<f32> = back.z.iter().map(|z| z / amplitude).collect();
        let err = rms_up_to_constant(&h, field.as_slice());
        println!("INV {edge:?} rms {err} iterations {}", back.iterations);
        assert!(err < bound, "{edge:?}: rms {err} ({} iterations, residual {})", back.iterations, back.residual);
        let (f, a) = back.to_field(None).unwrap();
        assert!((a / amplitude - 1.0).abs() < 0.05 && f.min_max().1 == 1.0, "{a}");
        assert!(back.to_field(Some(a * 0.5)).is_err() && back.to_field(Some(f32::NAN)).is_err());
    }
    // A flat map integrates to a flat zero field.
    let flat = height_from_normals(&NormalMap::flat(7, 5).unwrap(), &InverseOptions::default()).unwrap();
    assert!(flat.z.iter().all(|&z| z == 0.0));
    assert_eq!(flat.to_field(None).unwrap().1, 0.0);
    assert!(height_from_normals(&NormalMap::flat(2, 2).unwrap(), &InverseOptions { tolerance: 0.0, ..Default::default() }).is_err());
}

#[test]
fn filter_names_parse() {
    for f in Filter::ALL {
        assert_eq!(f.name().parse::<Filter>().unwrap(), f);
    }
    assert!("gauss".parse::<Filter>().is_err());
}

/// Measured RMS and max angle error (degrees) at 256^2, amplitude 0.05, two-texel margin, in the
/// order of `table_fields()` x `Filter::ALL`.
const MEASURED_256: [[(f64, f64); 5]; 6] = [
    [(0.0006, 0.0010), (0.0016, 0.0023), (0.0035, 0.0049), (0.0013, 0.0019), (0.0019, 0.0027)],
    [(0.0331, 0.0416), (0.0826, 0.1037), (0.1814, 0.2276), (0.0702, 0.0881), (0.0991, 0.1244)],
    [(0.6346, 0.6988), (1.5986, 1.7587), (3.5633, 3.9118), (1.3529, 1.4889), (1.9313, 2.1240)],
    [(0.0024, 0.0105), (0.0034, 0.0151), (0.0079, 0.0347), (0.0031, 0.0136), (0.0038, 0.0170)],
    [(0.2688, 3.5291), (0.2882, 3.5352), (0.3442, 4.1297), (0.2819, 3.5330), (0.2979, 3.5381)],
    [(0.0, 0.0); 5],
];

#[test]
fn accuracy_on_analytic_fields_at_256() {
    for (fi, field) in table_fields().into_iter().enumerate() {
        let surface = Surface::new(field.field(256, 256), 0.05, field.edge()).unwrap();
        for (k, filter) in Filter::ALL.into_iter().enumerate() {
            let map = normal_map(&surface, &opts(filter));
            let (rms, max) = field.angle_error(&surface, &map, 2);
            let (mr, mm) = MEASURED_256[fi][k];
            // A little above the measured value, so a regression fails.
            assert!(rms <= mr * 1.1 + 2e-4, "{} {filter}: rms {rms} (measured {mr})", field.name());
            assert!(max <= mm * 1.1 + 2e-4, "{} {filter}: max {max} (measured {mm})", field.name());
        }
    }
}

#[test]
fn normal_map_into_equals_normal_map_whatever_the_map_held() {
    // One map reused across sizes (larger, smaller, 1x1) and every filter and edge: the result is
    // bit for bit what a fresh `normal_map` gives, so reuse can never leak an older field.
    let mut map = NormalMap::flat(40, 33).unwrap();
    for (k, (w, h)) in [(37u32, 29u32), (64, 1), (5, 7), (1, 1), (40, 33)].into_iter().enumerate() {
        for filter in Filter::ALL {
            for edge in EDGES {
                let surface = Surface::new(noise(w, h, k as u32), 0.3, edge).unwrap();
                for threads in [Threads::Single, Threads::All] {
                    let o = NormalOptions { filter, depth: k % 2 == 1, threads };
                    normal_map_into(&surface, &o, &mut map);
                    let fresh = normal_map(&surface, &o);
                    assert_eq!((map.width(), map.height()), (w, h));
                    let same = map.as_slice().iter().zip(fresh.as_slice()).all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits));
                    assert!(same && map.as_slice().len() == fresh.as_slice().len(), "{filter} {edge:?} {w}x{h}");
                }
            }
        }
    }
}

#[test]
fn stored_normals_are_kept_bit_for_bit_and_checked() {
    // Renormalising a unit vector can move its last bits: a map read back from storage keeps them.
    let n = Vec3::new(0.3, -0.2, 0.9).normalize();
    let wobble = Vec3::new(n.x, n.y, f32::from_bits(n.z.to_bits() + 1));
    let map = NormalMap::from_stored(2, 1, vec![n, wobble]).unwrap();
    assert_eq!(map.as_slice()[1].to_array().map(f32::to_bits), wobble.to_array().map(f32::to_bits));
    assert!(matches!(NormalMap::from_stored(1, 1, vec![Vec3::new(0.0, 0.0, 2.0)]), Err(NormalError::NotUnit { .. })));
    assert!(matches!(NormalMap::from_stored(1, 1, vec![Vec3::NAN]), Err(NormalError::NotFinite { .. })));
    assert!(matches!(NormalMap::from_stored(2, 2, vec![Vec3::Z]), Err(NormalError::Shape { .. })));
}

#[test]
fn a_fresh_map_is_the_reused_one_bit_for_bit() {
    // normal_map starts from zeroed memory, normal_map_into from whatever the buffer held.
    let surface = Surface::new(noise(37, 11, 5), 0.3, Edge::Wrap).unwrap();
    for filter in Filter::ALL {
        let o = opts(filter);
        let fresh = normal_map(&surface, &o);
        let mut reused = NormalMap::new(3, 2, vec![Vec3::X; 6]).unwrap();
        normal_map_into(&surface, &o, &mut reused);
        let bits = |m: &NormalMap| m.as_slice().iter().flat_map(|v| v.to_array().map(f32::to_bits)).collect::<Vec<_>>();
        assert_eq!((fresh.width(), fresh.height()), (37, 11));
        assert_eq!(bits(&fresh), bits(&reused), "{filter:?}");
    }
}

#[test]
fn integer_encodings_are_each_normal_quantised_in_order_across_chunks() {
    // 200 x 100 texels: more than one of the encoder's blocks.
    let (w, h) = (200u32, 100u32);
    let normals: Vec<Vec3> = (0..w * h)
        .map(|k| Vec3::new((k as f32 * 0.37).sin(), (k as f32 * 0.11).cos(), 0.5 + (k % 7) as f32 * 0.1).normalize())
        .collect();
    let map = NormalMap::new(w, h, normals).unwrap();
    let normals = map.as_slice();
    for y in [YConvention::Up, YConvention::Down] {
        let s = if y == YConvention::Down { -1.0 } else { 1.0 };
        let q = |c: f32, max: f32| ((c.clamp(-1.0, 1.0) + 1.0) * 0.5 * max).round();
        let comps = |n: &Vec3| [n.x, n.y * s + 0.0, n.z];
        for (enc, c) in [(NormalEncoding::Rgb8, 3), (NormalEncoding::Rg8, 2), (NormalEncoding::Rgb16, 3), (NormalEncoding::Rg16, 2)] {
            let want8: Vec<u8> = normals.iter().flat_map(|n| comps(n).into_iter().take(c).map(|v| q(v, 255.0) as u8)).collect();
            let want16: Vec<u16> = normals.iter().flat_map(|n| comps(n).into_iter().take(c).map(|v| q(v, 65535.0) as u16)).collect();
            match map.encode(enc, y) {
                EncodedNormals::U8 { channels, data } => assert_eq!((channels as usize, data), (c, want8), "{enc:?}"),
                EncodedNormals::U16 { channels, data } => assert_eq!((channels as usize, data), (c, want16), "{enc:?}"),
                other => panic!("{enc:?}: {other:?}"),
            }
        }
    }
}

#[test]
fn strips_are_the_whole_maps_rows_bit_for_bit() {
    // Odd sizes, strips that cut through the filter's reach at both borders, every filter, edge,
    // depth flag and thread count.
    for (w, h) in [(7u32, 9u32), (13, 5), (1, 4)] {
        for edge in EDGES {
            let surface = Surface::new(noise(w, h, w * 31 + h), 0.3, edge).unwrap();
            for filter in Filter::ALL {
                for depth in [false, true] {
                    for threads in [Threads::Single, Threads::All] {
                        let o = NormalOptions { filter, depth, threads };
                        let whole = normal_map(&surface, &o);
                        for step in [1u32, 2, 3, h] {
                            let mut rows = Vec::new();
                            for start in (0..h).step_by(step as usize) {
                                let strip = normal_map_rows(&surface, &o, start..start + step);
                                assert_eq!((strip.width(), strip.height()), (w, step.min(h - start)));
                                rows.extend_from_slice(strip.as_slice());
                            }
                            let same = rows.len() == whole.as_slice().len()
                                && rows.iter().zip(whole.as_slice()).all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits));
                            assert!(same, "{w}x{h} {edge:?} {filter} depth {depth} {threads:?} strips of {step}");
                        }
                    }
                }
            }
            let past = normal_map_rows(&surface, &NormalOptions::default(), h + 2..h + 5);
            assert_eq!((past.width(), past.height(), past.as_slice().len()), (w, 0, 0));
        }
    }
}
