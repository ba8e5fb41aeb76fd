//! The extremes the parallax issue lists, as tests: no shift at normal incidence, grazing and
//! backfacing views, zero and huge amplitude, a 1x1 field, a flat field, and a one-texel spike.

use glam::{Vec2, Vec3};
use relief_field::{Edge, HeightField, Surface};
use relief_parallax::{
    Fade, Fragment, MapKind, Options, ParallaxError, ReferencePlane, ShadowParams, Technique, Tracer,
    layer_count, test_surfaces,
};

/// Every technique, with budgets large enough for the exact ones to converge.
fn all_techniques() -> Vec<Technique> {
    Technique::ALL
        .into_iter()
        .map(|t| match t {
            Technique::Cone { .. } => Technique::Cone { max_steps: 1 << 16 },
            Technique::MaxMip { .. } => Technique::MaxMip { max_steps: 1 << 16 },
            t => t,
        })
        .collect()
}

fn prepared<'a>(s: &'a Surface, o: Options) -> Tracer<'a> {
    let mut t = Tracer::new(s, o).unwrap();
    t.prepare_all();
    t
}

/// How close a technique must come to a plane hit: the layered searches stop within their last
/// bracket (one layer, halved per bisection), the rest are exact up to rounding.
fn plane_tolerance(t: Technique, shift: f32, view_z: f32) -> f32 {
    let tol = match t {
        Technique::Steep { layers } => shift / layers as f32,
        Technique::Relief { min_layers, max_layers, binary_steps }
        | Technique::CurvedRelief { min_layers, max_layers, binary_steps } => {
            shift / layer_count(min_layers, max_layers, view_z) as f32 / (1u32 << binary_steps) as f32
        }
        Technique::RelaxedCone { binary_steps, .. } => shift / (1u32 << binary_steps) as f32,
        _ => 0.0,
    };
    tol + 1e-5
}

fn texels(a: Vec2, b: Vec2, w: u32, h: u32) -> f32 {
    ((a - b) * Vec2::new(w as f32, h as f32)).length()
}

fn assert_sane(hit: &relief_parallax::Hit, o: Vec2, bound: f32, what: &str) {
    assert!(hit.uv.is_finite(), "{what}: uv {:?}", hit.uv);
    assert!(hit.depth.is_finite() && hit.distance.is_finite(), "{what}: depth {hit:?}");
    assert!((0.0..=1.0).contains(&hit.height), "{what}: height {}", hit.height);
    let shift = (hit.uv - o).length();
    assert!(shift <= bound * 1.0001 + 1e-5, "{what}: shift {shift} > bound {bound}");
}

#[test]
fn normal_incidence_shifts_nothing() {
    let s = Surface::new(test_surfaces::noise(16, 3), 0.2, Edge::Wrap).unwrap();
    let tr = prepared(&s, Options::default());
    for t in all_techniques() {
        for o in [Vec2::new(0.1, 0.2), Vec2::new(0.77, 0.5)] {
            let hit = tr.trace(t, Fragment::new(o, Vec3::Z)).unwrap();
            assert_eq!(hit.uv, o, "{}", t.name());
        }
    }
}

#[test]
fn grazing_and_backfacing_views_stay_finite_and_bounded() {
    let a = 0.1;
    for edge in [Edge::Wrap, Edge::Clamp, Edge::Mirror] {
        let s = Surface::new(test_surfaces::bricks(16), a, edge).unwrap();
        let opts = Options::default();
        let tr = prepared(&s, opts);
        for eye in [
            Vec3::new(1.0, 0.0, 1e-6),
            Vec3::new(0.6, 0.8, 0.0),
            Vec3::new(-0.3, 0.5, -0.8),
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(f32::NAN, 1.0, 0.0),
            Vec3::ZERO,
        ] {
            // The clamp: e_z' >= min_view_z, e_xy at most 1 after normalising.
            let bound = a / opts.min_view_z;
            for t in all_techniques() {
                let o = Vec2::new(0.4, 0.6);
                let hit = tr.trace(t, Fragment::new(o, eye)).unwrap();
                assert_sane(&hit, o, bound, &format!("{} {edge:?} {eye:?}", t.name()));
            }
        }
    }
}

#[test]
fn zero_amplitude_is_the_identity() {
    let s = Surface::new(test_surfaces::waves(8), 0.0, Edge::Clamp).unwrap();
    let tr = prepared(&s, Options::default());
    for t in all_techniques() {
        let o = Vec2::new(0.3, 0.9);
        let hit = tr.trace(t, Fragment::new(o, Vec3::new(0.9, 0.1, 0.05))).unwrap();
        assert_eq!(hit.uv, o, "{}", t.name());
        assert_eq!(hit.depth, 0.0, "{}", t.name());
    }
}

#[test]
fn huge_amplitude_stays_finite_and_exact_methods_agree() {
    let s = Surface::new(test_surfaces::noise(8, 1), 50.0, Edge::Wrap).unwrap();
    let tr = prepared(&s, Options::default());
    let eye = Fragment::eye_from_angles(45.0, 20.0);
    let o = Vec2::new(0.5, 0.5);
    let exact = tr.exact(Fragment::new(o, eye));
    for t in all_techniques() {
        let hit = tr.trace(t, Fragment::new(o, eye)).unwrap();
        assert_sane(&hit, o, 50.0 / eye.z, t.name());
        if t.is_exact() {
            assert!(texels(hit.uv, exact.uv, 8, 8) < 1e-3 * 50.0, "{}: {:?} vs {:?}", t.name(), hit.uv, exact.uv);
        }
    }
}

#[test]
fn one_by_one_field_is_flat_and_exact() {
    for edge in [Edge::Wrap, Edge::Clamp, Edge::Mirror] {
        let s = Surface::new(HeightField::flat(1, 1, 0.25).unwrap(), 0.1, edge).unwrap();
        let tr = prepared(&s, Options::default());
        let eye = Fragment::eye_from_angles(60.0, 30.0);
        let o = Vec2::new(0.5, 0.5);
        let expect = o - Vec2::new(eye.x, eye.y) * (0.1 / eye.z) * 0.75;
        for t in all_techniques() {
            let hit = tr.trace(t, Fragment::new(o, eye)).unwrap();
            assert!(hit.uv.is_finite());
            if !matches!(t, Technique::OffsetLimited | Technique::SlopeLimited) {
                let tol = plane_tolerance(t, (0.1 / eye.z) * Vec2::new(eye.x, eye.y).length(), eye.z);
                assert!((hit.uv - expect).length() < tol, "{} {edge:?}: {:?} vs {expect:?}", t.name(), hit.uv);
            }
        }
    }
}

#[test]
fn flat_field_every_technique_finds_the_plane() {
    let c = 0.4f32;
    let s = Surface::new(HeightField::flat(8, 8, c).unwrap(), 0.05, Edge::Wrap).unwrap();
    let tr = prepared(&s, Options::default());
    let eye = Fragment::eye_from_angles(50.0, 120.0);
    let o = Vec2::new(0.3, 0.3);
    let exy = Vec2::new(eye.x, eye.y);
    let exact = o - exy * (0.05 / eye.z) * (1.0 - c);
    for t in all_techniques() {
        let hit = tr.trace(t, Fragment::new(o, eye)).unwrap();
        let expect = match t {
            // Welsh drops the division by e_z: a shorter shift by design (and so does the slope
            // form's practical equation, whose n_z is 1 on a flat field).
            Technique::OffsetLimited | Technique::SlopeLimited => o - exy * 0.05 * (1.0 - c),
            _ => exact,
        };
        let tol = plane_tolerance(t, (exy * (0.05 / eye.z)).length(), eye.z);
        assert!((hit.uv - expect).length() <= tol, "{}: {:?} vs {expect:?}", t.name(), hit.uv);
        assert!(hit.samples > 0, "{}", t.name());
    }
}

/// The one-texel spike: a ray that passes over the spike's centre between two layers of a 4-layer
/// search (`t = 0.625`, layers at 0.5 and 0.75, each 1.1 texels from the centre: outside the
/// spike's footprint, whose bilinear skirt is one texel wide). The exact methods (max-mip, cone
/// stepping with its cone map, the ground truth) hit its flank; the single-sample methods
/// (offset, offset limiting) and every 4-layer search (steep, POM, relief, secant: the
/// refinements only refine the bracket the linear search found, on the floor) miss it. With 64
/// layers steep finds it again.
#[test]
fn spike_is_hit_by_the_exact_methods_only() {
    let n = 32;
    let a = 0.1;
    let s = Surface::new(test_surfaces::spike(n), a, Edge::Clamp).unwrap();
    let tr = prepared(&s, Options::default());
    let eye = Fragment::eye_from_angles(70.0, 0.0);
    let delta = a * eye.x / eye.z;
    let spike_u = (n / 2) as f32 / n as f32 + 0.5 / n as f32;
    // At t = 0.625 the ray passes over the spike's centre: it hits the flank just before.
    let o = Vec2::new(spike_u + 0.625 * delta, spike_u);
    let frag = Fragment::new(o, eye);
    let exact = tr.exact(frag);
    assert!(exact.height > 0.3, "the exact hit is on the spike: {exact:?}");
    let few = 4;
    let cases = [
        (Technique::Offset, false),
        (Technique::OffsetLimited, false),
        (Technique::Steep { layers: few }, false),
        (Technique::Occlusion { min_layers: few, max_layers: few }, false),
        (Technique::Relief { min_layers: few, max_layers: few, binary_steps: 6 }, false),
        (Technique::Secant { min_layers: few, max_layers: few, secant_steps: 3 }, false),
        (Technique::Steep { layers: 64 }, true),
        (Technique::Cone { max_steps: 256 }, true),
        (Technique::MaxMip { max_steps: 256 }, true),
        (Technique::Exact, true),
    ];
    for (t, hits) in cases {
        let hit = tr.trace(t, frag).unwrap();
        let err = texels(hit.uv, exact.uv, n, n);
        if hits {
            assert!(err < if t.is_exact() { 1e-3 } else { 1.0 }, "{} should hit the spike: {err} texels off", t.name());
        } else {
            assert!(err > 1.0, "{} was expected to miss the spike but is {err} texels off", t.name());
        }
    }
}

#[test]
fn depth_maps_trace_like_the_inverted_height_map() {
    let f = test_surfaces::noise(16, 9);
    let hs = Surface::new(f.clone(), 0.08, Edge::Wrap).unwrap();
    let ds = Surface::new(f.to_inverted(), 0.08, Edge::Wrap).unwrap();
    let th = prepared(&hs, Options::default());
    let td = prepared(&ds, Options { map: MapKind::Depth, ..Options::default() });
    let frag = Fragment::new(Vec2::new(0.2, 0.7), Fragment::eye_from_angles(55.0, 200.0));
    for t in all_techniques() {
        let (a, b) = (th.trace(t, frag).unwrap(), td.trace(t, frag).unwrap());
        assert!(texels(a.uv, b.uv, 16, 16) < 0.05, "{}: {:?} vs {:?}", t.name(), a.uv, b.uv);
    }
}

#[test]
fn bottom_reference_plane_lifts_the_relief_above_the_polygon() {
    let c = 0.5;
    let s = Surface::new(HeightField::flat(4, 4, c).unwrap(), 0.1, Edge::Wrap).unwrap();
    let tr = prepared(&s, Options { reference: ReferencePlane::Bottom, ..Options::default() });
    let eye = Fragment::eye_from_angles(45.0, 0.0);
    let o = Vec2::new(0.5, 0.5);
    // The lecture's full equation with n = +z (Kaneko): p = o + h * amplitude * e_xy / e_z, toward the eye.
    let expect = o + Vec2::new(eye.x, eye.y) * (0.1 * c / eye.z);
    for t in [Technique::Offset, Technique::OCCLUSION, Technique::MAX_MIP, Technique::CONE, Technique::Exact] {
        let hit = tr.trace(t, Fragment::new(o, eye)).unwrap();
        assert!((hit.uv - expect).length() < 1e-5, "{}: {:?}", t.name(), hit.uv);
        assert!((hit.depth + 0.05).abs() < 1e-6, "in front of the polygon: {}", hit.depth);
    }
}

#[test]
fn discard_marks_hits_outside_the_unit_square() {
    let s = Surface::new(HeightField::flat(4, 4, 0.0).unwrap(), 0.2, Edge::Clamp).unwrap();
    let tr = prepared(&s, Options { discard_outside: true, ..Options::default() });
    let eye = Fragment::eye_from_angles(60.0, 0.0);
    let inside = tr.trace(Technique::Exact, Fragment::new(Vec2::new(0.9, 0.5), eye)).unwrap();
    let outside = tr.trace(Technique::Exact, Fragment::new(Vec2::new(0.1, 0.5), eye)).unwrap();
    assert!(!inside.discarded && inside.uv.x >= 0.0);
    assert!(outside.discarded && outside.uv.x < 0.0, "{outside:?}");
}

#[test]
fn fading_blends_to_plain_normal_mapping() {
    let s = Surface::new(HeightField::flat(4, 4, 0.0).unwrap(), 0.2, Edge::Wrap).unwrap();
    let fade = Fade { start: 10.0, end: 20.0 };
    let tr = prepared(&s, Options { fade: Some(fade), ..Options::default() });
    let eye = Fragment::eye_from_angles(45.0, 0.0);
    let o = Vec2::new(0.5, 0.5);
    let at = |d: f32| tr.trace(Technique::OCCLUSION, Fragment { uv: o, eye, distance: d, lod: 0.0 }).unwrap();
    let (near, mid, far) = (at(1.0), at(15.0), at(50.0));
    assert!((near.uv.x - (0.5 - 0.2)).abs() < 1e-5);
    assert!((mid.uv.x - (0.5 - 0.1)).abs() < 1e-5);
    assert_eq!(far.uv, o);
    assert_eq!(far.samples, 0);
    assert!(matches!(
        Tracer::new(&s, Options { fade: Some(Fade { start: 5.0, end: 5.0 }), ..Options::default() }),
        Err(ParallaxError::BadFade { .. })
    ));
}

#[test]
fn bad_options_and_missing_maps_are_errors() {
    let s = Surface::new(HeightField::flat(2, 2, 0.5).unwrap(), 0.1, Edge::Wrap).unwrap();
    for z in [0.0, -1.0, 2.0, f32::NAN] {
        assert!(matches!(
            Tracer::new(&s, Options { min_view_z: z, ..Options::default() }),
            Err(ParallaxError::BadMinViewZ(_))
        ));
    }
    let tr = Tracer::new(&s, Options::default()).unwrap();
    let f = Fragment::new(Vec2::splat(0.5), Vec3::new(0.5, 0.0, 0.8));
    for t in [Technique::CONE, Technique::RELAXED_CONE, Technique::MAX_MIP] {
        assert!(matches!(tr.trace(t, f), Err(ParallaxError::MissingMap(_))), "{}", t.name());
        assert_eq!(tr.trace_or_exact(t, f), tr.exact(f));
    }
}

#[test]
fn layer_count_follows_the_view_angle() {
    assert_eq!(layer_count(8, 50, 1.0), 8);
    assert_eq!(layer_count(8, 50, 0.0), 50);
    assert_eq!(layer_count(50, 8, 0.5), 29);
    assert_eq!(layer_count(0, 0, 0.3), 1);
    assert_eq!(layer_count(8, u32::MAX, f32::NAN), 8);
}

#[test]
fn names_round_trip() {
    for (name, all) in Technique::NAMES.into_iter().zip(Technique::ALL) {
        let t = Technique::from_name(name, None).unwrap();
        assert_eq!(t.name(), name);
        assert_eq!(t, all, "ALL holds every technique with its defaults, in the order of NAMES");
        assert_eq!(Technique::from_name(name, Some(12)).unwrap().name(), name);
    }
    assert!(Technique::from_name("pom2", None).is_none());
}

#[test]
fn soft_shadows() {
    // A pit next to a wall: lit from across the wall it is in shadow, from overhead it is lit.
    let f = HeightField::from_fn(16, 16, |i, _| if (6..10).contains(&i) { 1.0 } else { 0.0 }).unwrap();
    let s = Surface::new(f, 0.1, Edge::Wrap).unwrap();
    let tr = prepared(&s, Options::default());
    let hit = tr.exact(Fragment::new(Vec2::new(11.5 / 16.0, 0.5), Vec3::Z));
    assert!(hit.height < 0.01);
    let p = ShadowParams::default();
    let toward_wall = Fragment::eye_from_angles(60.0, 180.0);
    let away = Fragment::eye_from_angles(60.0, 0.0);
    let shaded = tr.shadow(&hit, toward_wall, p);
    assert!(shaded.visibility < 0.5 && shaded.samples > 0, "{shaded:?}");
    assert_eq!(tr.shadow(&hit, Vec3::Z, p).visibility, 1.0);
    assert_eq!(tr.shadow(&hit, away, p).visibility, 1.0);
    assert_eq!(tr.shadow(&hit, Vec3::new(1.0, 0.0, -0.1), p).visibility, 0.0);
    let grazing = tr.shadow(&hit, Vec3::new(-1.0, 0.0, 0.0), p);
    assert!(grazing.visibility.is_finite() && (0.0..=1.0).contains(&grazing.visibility));
}

#[test]
fn exact_tracing_of_an_absurd_amplitude_stops_at_its_cell_cap() {
    // The horizon_parallax fuzz target's timeout (fuzz/regressions/horizon_parallax/): a 1x2
    // field at amplitude 1e6 seen at a grazing angle. Looking along u over the low row (height
    // 0.2, constant along u), the ray comes down from 0.9 by about 1e-7 per cell: some 10^7 cells.
    let field = HeightField::new(1, 2, vec![0.2, 0.9]).unwrap();
    for edge in [Edge::Clamp, Edge::Wrap, Edge::Mirror] {
        let s = Surface::new(field.clone(), 1e6, edge).unwrap();
        let t = prepared(&s, Options::default());
        let frag = Fragment::new(Vec2::new(0.3, 0.25), Vec3::new(1.0, 0.0, 0.02));
        let hit = t.trace(Technique::Exact, frag).unwrap();
        assert!(hit.uv.is_finite() && hit.height.is_finite() && hit.depth.is_finite(), "{edge:?}: {hit:?}");
        // The cap is reached, and said so; the point returned is still above the surface.
        assert!(hit.exhausted, "{edge:?}: {hit:?}");
        assert!(hit.height > 0.2, "{edge:?}: {hit:?}");
        assert!(u64::from(hit.samples) <= 4 * relief_parallax::EXACT_MAX_CELLS + 16, "{edge:?}: {} samples", hit.samples);
    }
    // A footprint under the cap is traced to the end as before: never flagged.
    let s = Surface::new(field, 50.0, Edge::Wrap).unwrap();
    let t = prepared(&s, Options::default());
    let hit = t.trace(Technique::Exact, Fragment::new(Vec2::new(0.3, 0.25), Vec3::new(1.0, 0.0, 0.02))).unwrap();
    assert!(!hit.exhausted && (hit.height - 0.2).abs() < 1e-4, "{hit:?}");
}

#[test]
fn mip_steps_halve_the_layers_per_mip_level_and_only_when_asked() {
    assert_eq!(relief_parallax::mip_layers(32, 0), 32);
    assert_eq!(relief_parallax::mip_layers(32, 2), 8);
    assert_eq!(relief_parallax::mip_layers(32, 9), 1);
    assert_eq!(relief_parallax::mip_layers(32, 99), 1);
    let s = Surface::new(test_surfaces::waves(32), 0.05, Edge::Wrap).unwrap();
    let eye = Fragment::eye_from_angles(60.0, 10.0);
    let far = Fragment { uv: Vec2::new(0.3, 0.6), eye, distance: 0.0, lod: 2.7 };
    let on = prepared(&s, Options { mip_steps: true, ..Options::default() });
    let off = prepared(&s, Options::default());
    let t = Technique::Steep { layers: 32 };
    // A march stops at the first layer under the surface: count the layers by the hit's t.
    let (a, b) = (on.trace(t, far).unwrap(), off.trace(t, far).unwrap());
    let layer = |h: f32, n: f32| ((1.0 - h) * n).round() / n;
    assert!(((1.0 - a.height) - layer(a.height, 8.0)).abs() < 1e-5, "on a 8-layer grid: {a:?}");
    assert!(a.samples <= 9 && b.samples > a.samples, "{} vs {}", a.samples, b.samples);
    // At lod < 1 nothing changes.
    let near = Fragment { lod: 0.9, ..far };
    assert_eq!(on.trace(Technique::OCCLUSION, near).unwrap(), off.trace(Technique::OCCLUSION, near).unwrap());
}
