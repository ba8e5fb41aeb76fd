//! Bridges from the CPU crates (relief-parallax, relief-horizon) to the renderer's materials,
//! and relief-render's CPU Blinn-Phong (`relief_render::twin`) under the names the tests use.

use glam::{Vec2, Vec3};
use relief_field::Surface;
use relief_parallax::{Options, Tracer};
use relief_render::{ConeMap, HorizonMaps, Material, MinMaxPyramid, ParallaxParams, RelaxedConeMap, Technique};

/// The relief-parallax technique the shader runs for `t` with `p`.
pub fn cpu_technique(t: Technique, p: &ParallaxParams) -> Option<relief_parallax::Technique> {
    use relief_parallax::Technique as C;
    Some(match t {
        Technique::NormalMapping => return None,
        Technique::Offset => C::Offset,
        Technique::OffsetLimiting => C::OffsetLimited,
        Technique::Steep => C::Steep { layers: p.max_steps },
        Technique::Occlusion => C::Occlusion { min_layers: p.min_steps, max_layers: p.max_steps },
        Technique::Relief => C::Relief { min_layers: p.min_steps, max_layers: p.max_steps, binary_steps: p.refine_steps },
        Technique::Secant => C::Secant { min_layers: p.min_steps, max_layers: p.max_steps, secant_steps: p.refine_steps },
        Technique::Cone => C::Cone { max_steps: p.budget },
        Technique::RelaxedCone => C::RelaxedCone { cone_steps: p.max_steps, binary_steps: p.refine_steps },
        Technique::MaximumMipmap => C::MaxMip { max_steps: p.budget },
    })
}

/// A tracer over `surface` with every map baked.
pub fn tracer(surface: &Surface) -> Tracer<'_> {
    let mut t = Tracer::new(surface, Options::default()).expect("default options");
    t.prepare_all();
    t
}

/// Hands the tracer's baked maps to a material.
pub fn with_maps(mut m: Material, tracer: &Tracer<'_>) -> Material {
    if let Some(p) = tracer.pyramid() {
        let levels = p
            .levels()
            .iter()
            .map(|l| (l.width, l.height, l.min.iter().zip(&l.max).map(|(a, b)| Vec2::new(*a, *b)).collect()))
            .collect();
        m.min_max_pyramid = Some(MinMaxPyramid::new(levels).expect("pyramid"));
    }
    if let Some(c) = tracer.cone_map() {
        let (w, h) = c.size();
        m.cone_map = Some(ConeMap::new(w, h, c.as_slice().to_vec()).expect("cone map"));
    }
    if let Some(c) = tracer.relaxed_cone_map() {
        let (w, h) = c.size();
        m.relaxed_cone_map = Some(RelaxedConeMap::new(w, h, c.as_slice().to_vec()).expect("relaxed cone map"));
    }
    m
}

/// A horizon map as the renderer takes it.
pub fn horizon_maps(map: &relief_horizon::HorizonMap) -> HorizonMaps {
    HorizonMaps::new(map.width(), map.height(), map.directions().count(), map.as_slice().to_vec()).expect("horizon")
}

// Each test binary uses some of these (as with the rest of `common`).
#[allow(unused_imports)]
pub use relief_render::twin::{blinn_phong, srgb_decode as linear, srgb_encode as srgb};

/// An sRGB albedo texture that colours the relief by height, so a shaded image shows where the
/// view ray landed.
pub fn height_colors(field: &relief_field::HeightField) -> relief_render::ColorMap {
    let texels = field
        .as_slice()
        .iter()
        .map(|h| [(40.0 + 215.0 * h) as u8, (200.0 - 120.0 * h) as u8, (255.0 * (1.0 - h)) as u8, 255])
        .collect();
    relief_render::ColorMap::new(field.width(), field.height(), texels).expect("colour map")
}

/// What a linear sampler with address mode `edge` returns from `map` at `uv` (sRGB decoded, then
/// filtered between texel centres).
pub fn sample_color(map: &relief_render::ColorMap, uv: glam::Vec2, edge: relief_field::Edge) -> Vec3 {
    let (w, h) = map.size();
    let x = uv.x * w as f32 - 0.5;
    let y = uv.y * h as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (tx, ty) = (x - x0, y - y0);
    let at = |i: i64, j: i64| {
        let t = map.texels()[(edge.resolve(j, h) * w + edge.resolve(i, w)) as usize];
        Vec3::new(linear(t[0]), linear(t[1]), linear(t[2]))
    };
    let (i, j) = (x0 as i64, y0 as i64);
    let a = at(i, j).lerp(at(i + 1, j), tx);
    let b = at(i, j + 1).lerp(at(i + 1, j + 1), tx);
    a.lerp(b, ty)
}
