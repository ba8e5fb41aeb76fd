//! Arbitrary small normal maps (any vectors, zero and huge ones included) through the
//! normal-to-height inverse and back to a height field: no panic, no NaN or infinity out.
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use relief_field::Edge;
use relief_normal::{InverseOptions, NormalMap, Threads};

fuzz_target!(|data: &[u8]| {
    let Some((&dims, rest)) = data.split_first() else { return };
    let (w, h) = (u32::from(dims & 7) + 1, u32::from(dims >> 3 & 7) + 1);
    let floats: Vec<f32> = rest.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    let normals: Vec<Vec3> = (0..(w * h) as usize)
        .map(|k| floats.get(3 * k..3 * k + 3).map_or(Vec3::Z, |v| Vec3::new(v[0], v[1], v[2])))
        .collect();
    let Ok(map) = NormalMap::new(w, h, normals) else { return };
    let edge = [Edge::Clamp, Edge::Wrap, Edge::Mirror][usize::from(dims >> 6) % 3];
    let opts = InverseOptions { edge, tolerance: 1e-4, max_iterations: 200, threads: Threads::Single };
    let Ok(z) = relief_normal::height_from_normals(&map, &opts) else { return };
    assert!(z.z.iter().all(|v| v.is_finite()) && z.residual.is_finite(), "non-finite heights");
    if let Ok((field, a)) = z.to_field(None) {
        assert!(a.is_finite() && field.as_slice().iter().all(|v| (0.0..=1.0).contains(v)));
    }
});
