//! The parallax stage agrees with relief-field's surface model: the exact hit lies on
//! `Surface::height_at`, UVs follow the field's texel-centre convention, and the edge rules of
//! `Edge` decide what the ray meets past the border.

use glam::Vec2;
use relief_field::{Edge, HeightField, Surface};
use relief_parallax::{Fragment, Options, Technique, Tracer, test_surfaces};

#[test]
fn exact_hits_lie_on_the_fields_bilinear_surface() {
    for edge in [Edge::Wrap, Edge::Clamp, Edge::Mirror] {
        let s = Surface::new(test_surfaces::noise(24, 5), 0.07, edge).unwrap();
        let mut tr = Tracer::new(&s, Options::default()).unwrap();
        tr.prepare_all();
        for k in 0..200u32 {
            let uv = Vec2::new((k % 20) as f32 / 19.0, (k / 20) as f32 / 9.0);
            let eye = Fragment::eye_from_angles((k * 7 % 85) as f32, (k * 53 % 360) as f32);
            for t in [Technique::Exact, Technique::MAX_MIP, Technique::CONE] {
                let hit = tr.trace(t, Fragment::new(uv, eye)).unwrap();
                let z = s.height_at(hit.uv);
                assert!((z - 0.07 * hit.height).abs() < 1e-5, "{} {edge:?}: surface {z} vs hit {}", t.name(), 0.07 * hit.height);
                assert!((hit.depth - 0.07 * (1.0 - hit.height)).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn edge_rules_decide_what_lies_past_the_border() {
    // A field high at its last column only, seen from +u (the ray moves toward -u) from the first
    // texel centre, so the ray leaves the tile across u = 0.
    let f = HeightField::from_fn(8, 1, |i, _| if i == 7 { 1.0 } else { 0.0 }).unwrap();
    let eye = Fragment::eye_from_angles(80.0, 0.0);
    let frag = Fragment::new(Vec2::new(0.5 / 8.0, 0.5), eye);
    let land = |edge| {
        let s = Surface::new(f.clone(), 0.1, edge).unwrap();
        Tracer::new(&s, Options::default()).unwrap().exact(frag)
    };
    let (clamp, wrap) = (land(Edge::Clamp), land(Edge::Wrap));
    // Wrap puts the high last column just past u = 0 and the ray meets its flank; clamp repeats
    // the low first column, so the ray falls to the floor, keeping its offset past the tile.
    assert!(wrap.height > 0.5 && wrap.uv.x < 0.0, "{wrap:?}");
    assert!(clamp.height < 1e-6 && clamp.uv.x < wrap.uv.x, "{clamp:?}");
}
