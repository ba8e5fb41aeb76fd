//! A horizon map packed into its RGBA textures and read back is the same map.

use relief_field::{Edge, HeightField, Surface};
use relief_horizon::{Directions, HorizonMap, HorizonOptions, Method, TextureRange};

#[test]
fn a_map_round_trips_through_its_signed_textures() {
    let (w, h) = (9, 6);
    let data = (0..w * h).map(|k| ((k * 13 % 7) as f32) / 6.0).collect();
    let surface = Surface::new(HeightField::new(w, h, data).unwrap(), 0.05, Edge::Wrap).unwrap();
    for directions in [Directions::Four, Directions::Eight, Directions::Sixteen] {
        let map = relief_horizon::bake(&surface, &HorizonOptions::new(directions), Method::Sweep);
        let textures: Vec<Vec<f32>> =
            (0..directions.textures()).map(|i| map.texture(i, TextureRange::Signed).unwrap()).collect();
        let refs: Vec<&[f32]> = textures.iter().map(Vec::as_slice).collect();
        assert_eq!(HorizonMap::from_textures(w, h, directions, &refs).unwrap(), map, "{directions:?}");
        // One texture short, or one of the wrong length, is refused.
        assert!(HorizonMap::from_textures(w, h, directions, &refs[1..]).is_err());
        let short = &refs[0][..4];
        let mut bad = refs.clone();
        bad[0] = short;
        assert!(HorizonMap::from_textures(w, h, directions, &bad).is_err());
    }
}
