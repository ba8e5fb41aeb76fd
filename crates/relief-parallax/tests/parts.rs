//! The baked maps rebuild from their parts (as a cache reads them back), and parts that do not
//! make a map are refused with a typed error.

use relief_field::{Edge, HeightField};
use relief_parallax::{ConeMap, MapKind, MinMaxPyramid, ParallaxError, RelaxedConeMap, test_surfaces};

const EDGES: [Edge; 3] = [Edge::Clamp, Edge::Wrap, Edge::Mirror];

fn fields() -> Vec<HeightField> {
    vec![test_surfaces::bricks(16), test_surfaces::noise(5, 3), HeightField::new(1, 1, vec![0.5]).unwrap()]
}

#[test]
fn every_map_rebuilds_from_its_parts() {
    for field in fields() {
        for edge in EDGES {
            let pyramid = MinMaxPyramid::new(&field, edge, MapKind::Height);
            let (w, h) = pyramid.field_size();
            assert_eq!((w, h), field.size());
            let again = MinMaxPyramid::from_levels(w, h, pyramid.edge(), pyramid.levels().to_vec()).unwrap();
            assert_eq!(again, pyramid, "{edge:?}");

            let cones = ConeMap::bake_with(&pyramid, &field, MapKind::Height);
            let (fw, fh) = cones.field_size();
            let again = ConeMap::from_parts(fw, fh, cones.edge(), cones.as_slice().to_vec()).unwrap();
            assert_eq!(again, cones, "{edge:?}");

            let relaxed = RelaxedConeMap::bake(&field, edge, MapKind::Height);
            let (rw, rh) = relaxed.size();
            let again = RelaxedConeMap::from_parts(rw, rh, relaxed.edge(), relaxed.as_slice().to_vec()).unwrap();
            assert_eq!(again, relaxed, "{edge:?}");
        }
    }
}

fn is_bad_map(r: Result<impl std::fmt::Debug, ParallaxError>) -> bool {
    matches!(r, Err(ParallaxError::BadMap { .. }))
}

#[test]
fn parts_that_make_no_map_are_refused() {
    let field = test_surfaces::bricks(8);
    // Wrap: 8 x 8 entries; Clamp: 9 x 9.
    let cones = ConeMap::bake(&field, Edge::Wrap, MapKind::Height).as_slice().to_vec();
    assert!(ConeMap::from_parts(8, 8, Edge::Wrap, cones.clone()).is_ok());
    assert!(is_bad_map(ConeMap::from_parts(8, 8, Edge::Clamp, cones.clone())), "the clamped layout has 9x9 entries");
    assert!(is_bad_map(ConeMap::from_parts(0, 8, Edge::Wrap, vec![])));
    for bad in [[-1.0, 0.5], [f32::NAN, 0.5], [2e6, 0.5], [1.0, f32::INFINITY]] {
        let mut data = cones.clone();
        data[3] = bad;
        assert!(is_bad_map(ConeMap::from_parts(8, 8, Edge::Wrap, data)), "{bad:?}");
    }

    let ratios = RelaxedConeMap::bake(&field, Edge::Wrap, MapKind::Height).as_slice().to_vec();
    assert!(is_bad_map(RelaxedConeMap::from_parts(8, 7, Edge::Wrap, ratios.clone())));
    let mut negative = ratios;
    negative[0] = -0.5;
    assert!(is_bad_map(RelaxedConeMap::from_parts(8, 8, Edge::Wrap, negative)));

    let levels = MinMaxPyramid::new(&field, Edge::Clamp, MapKind::Height).levels().to_vec();
    assert!(MinMaxPyramid::from_levels(8, 8, Edge::Clamp, levels.clone()).is_ok());
    assert!(is_bad_map(MinMaxPyramid::from_levels(8, 8, Edge::Wrap, levels.clone())), "9x9 entries are not the wrapped layout");
    assert!(is_bad_map(MinMaxPyramid::from_levels(8, 8, Edge::Clamp, levels[..levels.len() - 1].to_vec())), "no top");
    assert!(is_bad_map(MinMaxPyramid::from_levels(8, 8, Edge::Clamp, vec![])));
    let mut extra = levels.clone();
    extra.push(extra.last().unwrap().clone());
    assert!(is_bad_map(MinMaxPyramid::from_levels(8, 8, Edge::Clamp, extra)), "a level above the top");
    let mut swapped = levels.clone();
    swapped[1].min[0] = swapped[1].max[0] + 0.1;
    assert!(is_bad_map(MinMaxPyramid::from_levels(8, 8, Edge::Clamp, swapped)));
    let mut short = levels;
    short[0].max.pop();
    assert!(is_bad_map(MinMaxPyramid::from_levels(8, 8, Edge::Clamp, short)));
}
