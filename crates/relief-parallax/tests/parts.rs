//! Maps rebuilt from their stored parts are the maps that were stored, and bad parts are refused.

use relief_field::{Edge, HeightField};
use relief_parallax::cone::{ConeMap, RelaxedConeMap};
use relief_parallax::pyramid::{Level, MinMaxPyramid};
use relief_parallax::{MapKind, ParallaxError};

fn field() -> HeightField {
    let (w, h) = (7, 5);
    let data = (0..w * h).map(|k| ((k * 37 % 11) as f32) / 10.0).collect();
    HeightField::new(w, h, data).unwrap()
}

#[test]
fn every_map_round_trips_through_its_parts_under_every_edge() {
    let f = field();
    for edge in [Edge::Clamp, Edge::Wrap, Edge::Mirror] {
        let cone = ConeMap::bake(&f, edge, MapKind::Height);
        assert_eq!(ConeMap::from_parts(f.size(), edge, cone.as_slice().to_vec()).unwrap(), cone, "{edge:?}");
        let relaxed = RelaxedConeMap::bake(&f, edge, MapKind::Height);
        let (w, h) = relaxed.size();
        assert_eq!(RelaxedConeMap::from_parts(w, h, edge, relaxed.as_slice().to_vec()).unwrap(), relaxed);
        let pyramid = MinMaxPyramid::new(&f, edge, MapKind::Height);
        assert_eq!(MinMaxPyramid::from_levels(f.size(), edge, pyramid.levels().to_vec()).unwrap(), pyramid);
    }
}

#[test]
fn parts_that_do_not_fit_are_refused() {
    let f = field();
    let cone = ConeMap::bake(&f, Edge::Wrap, MapKind::Height);
    let bad = |r: Result<ConeMap, ParallaxError>| assert!(matches!(r, Err(ParallaxError::BadParts { .. })));
    // The wrap layout has w x h entries; clamp needs (w + 1) x (h + 1).
    bad(ConeMap::from_parts(f.size(), Edge::Clamp, cone.as_slice().to_vec()));
    let mut nan = cone.as_slice().to_vec();
    nan[3][0] = f32::NAN;
    bad(ConeMap::from_parts(f.size(), Edge::Wrap, nan));
    let mut negative = cone.as_slice().to_vec();
    negative[0][0] = -1.0;
    bad(ConeMap::from_parts(f.size(), Edge::Wrap, negative));
    bad(ConeMap::from_parts((0, 5), Edge::Wrap, vec![]));
    assert!(RelaxedConeMap::from_parts(2, 2, Edge::Wrap, vec![1.0; 3]).is_err());
    assert!(RelaxedConeMap::from_parts(1, 1, Edge::Wrap, vec![f32::INFINITY]).is_err());

    let pyramid = MinMaxPyramid::new(&f, Edge::Wrap, MapKind::Height);
    let mut levels = pyramid.levels().to_vec();
    assert!(MinMaxPyramid::from_levels(f.size(), Edge::Wrap, levels[..levels.len() - 1].to_vec()).is_err(), "cut short");
    levels[0].min[2] = levels[0].max[2] + 0.5;
    assert!(MinMaxPyramid::from_levels(f.size(), Edge::Wrap, levels).is_err(), "min above max");
    let one = Level { width: 1, height: 1, min: vec![0.0], max: vec![1.0] };
    assert!(MinMaxPyramid::from_levels(f.size(), Edge::Wrap, vec![one]).is_err(), "level 0 of the wrong size");
}
