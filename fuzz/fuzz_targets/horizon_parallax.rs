//! Arbitrary small height fields, amplitudes, edge rules and rays through horizon baking (both
//! bakers) and every parallax technique: no panic, no hang, no NaN or infinity out.
#![no_main]

use glam::{Vec2, Vec3};
use libfuzzer_sys::fuzz_target;
use relief_field::{Edge, HeightField, Surface};
use relief_horizon::{Directions, HorizonOptions, Method};
use relief_parallax::{Fragment, Options, Technique, Tracer};

/// Reads the input front to back; past the end it yields zeros.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let (b, rest) = self.0.split_first().map_or((0, &[][..]), |(b, r)| (*b, r));
        self.0 = rest;
        b
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let (w, h) = (u32::from(b.u8() % 12) + 1, u32::from(b.u8() % 12) + 1);
    let edge = [Edge::Clamp, Edge::Wrap, Edge::Mirror][usize::from(b.u8() % 3)];
    // Amplitudes from 0 to huge, including exact zero.
    let amplitude = match b.u8() % 4 {
        0 => 0.0,
        1 => f32::from(b.u8()) / 255.0 * 0.2,
        2 => f32::from(b.u8()) * 10.0,
        _ => 1e6,
    };
    let heights: Vec<f32> = (0..w * h).map(|_| f32::from(b.u8()) / 255.0).collect();
    let Ok(field) = HeightField::new(w, h, heights) else { return };
    let Ok(surface) = Surface::new(field, amplitude, edge) else { return };

    let directions = [Directions::Four, Directions::Eight, Directions::Sixteen][usize::from(b.u8() % 3)];
    for method in [Method::Sweep, Method::March] {
        let map = relief_horizon::bake(&surface, &HorizonOptions::new(directions), method);
        assert!(map.as_slice().iter().all(|s| s.is_finite() && (-1.0..=1.0).contains(s)), "{method:?}: bad sin(alpha)");
        assert!(map.ambient_occlusion().iter().all(|a| a.is_finite()), "{method:?}: bad AO");
    }

    let Ok(mut tracer) = Tracer::new(&surface, Options::default()) else { return };
    tracer.prepare_all();
    // Every technique at its defaults, but steep at any layer count (0 and 1 included).
    let layers = u32::from(b.u8() % 70);
    let techniques = Technique::ALL.map(|t| if let Technique::Steep { .. } = t { Technique::Steep { layers } } else { t });
    for _ in 0..4 {
        // Any finite UV and any eye, grazing and backfacing ones included.
        let uv = Vec2::new(b.f32(), b.f32());
        let eye = Vec3::new(b.f32(), b.f32(), b.f32());
        if !(uv.is_finite() && eye.is_finite()) || uv.abs().max_element() > 1e6 {
            continue;
        }
        let frag = Fragment::new(uv, eye);
        for t in techniques {
            if let Ok(hit) = tracer.try_trace(t, frag) {
                assert!(hit.uv.is_finite() && hit.height.is_finite() && hit.depth.is_finite(), "{t:?} {frag:?}: {hit:?}");
            }
        }
    }
});
