//! Property tests: for random fields, edges, amplitudes and rays (including grazing and
//! backfacing ones), every technique's hit is finite and within the UV range its options allow,
//! and the exact methods (cone stepping, maximum mipmaps) match the ground truth within 1e-3 texel.

use glam::{Vec2, Vec3};
use proptest::prelude::*;
use relief_field::{Edge, HeightField, Surface};
use relief_parallax::{Fragment, Options, ReferencePlane, Technique, Tracer};

fn edge() -> impl Strategy<Value = Edge> {
    prop_oneof![Just(Edge::Wrap), Just(Edge::Clamp), Just(Edge::Mirror)]
}

fn field() -> impl Strategy<Value = HeightField> {
    (1u32..10, 1u32..10).prop_flat_map(|(w, h)| {
        prop::collection::vec(0.0f32..=1.0, (w * h) as usize)
            .prop_map(move |d| HeightField::new(w, h, d).unwrap())
    })
}

const TECHNIQUES: [Technique; 10] = [
    Technique::Offset,
    Technique::OffsetLimited,
    Technique::Steep { layers: 7 },
    Technique::Occlusion { min_layers: 3, max_layers: 20 },
    Technique::Relief { min_layers: 3, max_layers: 20, binary_steps: 5 },
    Technique::Secant { min_layers: 3, max_layers: 20, secant_steps: 3 },
    Technique::Cone { max_steps: 1 << 16 },
    Technique::RelaxedCone { cone_steps: 16, binary_steps: 6 },
    Technique::MaxMip { max_steps: 1 << 16 },
    Technique::Exact,
];

/// 256 cases, or `PROPTEST_CASES` for a long soak.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(256)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn every_technique_is_finite_and_in_range(
        f in field(),
        edge in edge(),
        amplitude in prop_oneof![Just(0.0f32), 0.0f32..0.3, 1.0f32..5.0],
        (ex, ey, ez) in (-1.0f32..1.0, -1.0f32..1.0, prop_oneof![-1.0f32..1.0, Just(0.0), Just(1e-6)]),
        (ou, ov) in (-0.5f32..1.5, -0.5f32..1.5),
        bottom in any::<bool>(),
        discard in any::<bool>(),
    ) {
        let s = Surface::new(f, amplitude, edge).unwrap();
        let opts = Options {
            reference: if bottom { ReferencePlane::Bottom } else { ReferencePlane::Top },
            discard_outside: discard,
            ..Options::default()
        };
        let mut tr = Tracer::new(&s, opts).unwrap();
        tr.prepare_all();
        let o = Vec2::new(ou, ov);
        let frag = Fragment::new(o, Vec3::new(ex, ey, ez));
        // The most any ray can move: amplitude * |e_xy| / min_view_z, twice for the bottom plane's
        // entry point.
        let bound = amplitude / opts.min_view_z * if bottom { 2.0 } else { 1.0 };
        for t in TECHNIQUES {
            let hit = tr.trace(t, frag).unwrap();
            prop_assert!(hit.uv.is_finite() && hit.depth.is_finite() && hit.distance.is_finite(), "{}: {hit:?}", t.name());
            prop_assert!((0.0..=1.0).contains(&hit.height), "{}: {hit:?}", t.name());
            prop_assert!((hit.uv - o).length() <= bound * 1.0001 + 1e-5, "{}: {hit:?}", t.name());
            let outside = !(0.0..=1.0).contains(&hit.uv.x) || !(0.0..=1.0).contains(&hit.uv.y);
            prop_assert_eq!(hit.discarded, discard && outside, "{}", t.name());
        }
    }

    #[test]
    fn exact_methods_match_the_ground_truth(
        f in field(),
        edge in edge(),
        amplitude in 0.0f32..0.5,
        (theta, phi) in (0.0f32..87.0, 0.0f32..360.0),
        (ou, ov) in (-0.2f32..1.2, -0.2f32..1.2),
    ) {
        let (w, h) = f.size();
        let s = Surface::new(f, amplitude, edge).unwrap();
        let mut tr = Tracer::new(&s, Options::default()).unwrap();
        tr.prepare_all();
        let frag = Fragment::new(Vec2::new(ou, ov), Fragment::eye_from_angles(theta, phi));
        let exact = tr.exact(frag);
        for t in [Technique::Cone { max_steps: 1 << 16 }, Technique::MaxMip { max_steps: 1 << 16 }] {
            let hit = tr.trace(t, frag).unwrap();
            let err = ((hit.uv - exact.uv) * Vec2::new(w as f32, h as f32)).length();
            prop_assert!(err < 1e-3, "{}: {err} texels off ({hit:?} vs {exact:?})", t.name());
            prop_assert!(!hit.exhausted);
        }
    }
}
