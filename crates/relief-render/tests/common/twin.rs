//! The shader's CPU twins: the list of pairs the twin tests hold equal, bridges from the CPU
//! crates (relief-parallax, relief-horizon) to the renderer's materials, and relief-render's CPU
//! Blinn-Phong (`relief_render::twin`) under the names the tests use.

use glam::Vec3;
use relief_field::Surface;
use relief_parallax::{Options, Tracer};
use relief_render::{Material, Technique};

/// Which twin test holds a pair equal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeldBy {
    /// `every_parallax_technique_matches_its_cpu_twin`, for this technique: its hit UVs per pixel.
    Technique(Technique),
    /// The same test through every technique that calls the function (hit UVs and self-shadowing).
    Parallax,
    /// `horizon_shadows_match_their_cpu_twin`: the light's visibility per pixel.
    Horizon,
    /// The parallax twin test's shaded images, by FLIP against the CPU's Blinn-Phong.
    Shading,
    /// `the_pixel_frame_matches_its_cpu_twin`: the synced normal per pixel (`render_frame`).
    Frame,
    /// `tests/slots.rs`: rendered pixels (texture slots, alpha) or synced normals (the normal
    /// texture's rotation) against the twins in `relief_render::twin`.
    Slots,
    /// `pbr_shading_matches_its_cpu_twin`: the shaded pixels of glTF's BRDF against
    /// `relief_render::twin::pbr`.
    Pbr,
}

/// One WGSL function of `shaders/relief.wgsl` and its CPU twin, as the shader names it
/// (`// twin: <cpu>` above the function).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// The WGSL function.
    pub wgsl: &'static str,
    /// The CPU twin's path, `<crate>::<module>::<item>` where it is defined.
    pub cpu: &'static str,
    /// The test that holds the two equal.
    pub held_by: HeldBy,
}

const fn pair(wgsl: &'static str, cpu: &'static str, held_by: HeldBy) -> Pair {
    Pair { wgsl, cpu, held_by }
}

/// Every shader function with a CPU twin (`tests/shaders.rs` checks this list against the
/// shader's comments, both ways).
pub const PAIRS: &[Pair] = {
    use HeldBy::{Frame, Horizon, Parallax, Pbr, Shading, Slots};
    const fn tech(t: Technique) -> HeldBy {
        HeldBy::Technique(t)
    }
    &[
        pair("resolve", "relief_field::Edge::resolve", Parallax),
        pair("height_texel", "relief_field::HeightField::texel", Parallax),
        pair("bilinear_coords", "relief_field::HeightField::sample_bilinear", Parallax),
        pair("height_at", "relief_field::HeightField::sample_bilinear", Parallax),
        pair("ray_setup", "relief_parallax::RaySetup::new", Parallax),
        pair("ray_at", "relief_parallax::RaySetup::at", Parallax),
        pair("layer_count", "relief_parallax::layer_count", Parallax),
        pair("at_t", "relief_parallax::Estimate::at_t", Parallax),
        pair("linear_search", "relief_parallax::techniques::linear_search", Parallax),
        pair("trace_offset", "relief_parallax::techniques::offset", tech(Technique::Offset)),
        pair("trace_offset_limited", "relief_parallax::techniques::offset_limited", tech(Technique::OffsetLimited)),
        pair("slope_normal", "relief_parallax::slope::SlopeMap::sample", Parallax),
        pair("plane_factor", "relief_parallax::slope::plane_factor", Parallax),
        pair("trace_slope_iterated", "relief_parallax::slope::iterated", tech(Technique::SlopeIterated)),
        pair("trace_slope", "relief_parallax::slope::slope", tech(Technique::Slope)),
        pair("trace_slope_limited", "relief_parallax::slope::slope_limited", tech(Technique::SlopeLimited)),
        pair("curved_range", "relief_parallax::curved::search_range", Parallax),
        pair("trace_curved", "relief_parallax::curved::curved", tech(Technique::CurvedRelief)),
        pair("mip_layers", "relief_parallax::mip_layers", Parallax),
        pair("trace_steep", "relief_parallax::techniques::steep", tech(Technique::Steep)),
        pair("trace_occlusion", "relief_parallax::techniques::occlusion", tech(Technique::Occlusion)),
        pair("bisect", "relief_parallax::techniques::bisect", Parallax),
        pair("trace_relief", "relief_parallax::techniques::relief", tech(Technique::Relief)),
        pair("trace_secant", "relief_parallax::techniques::secant", tech(Technique::Secant)),
        pair("relaxed_ratio", "relief_parallax::cone::RelaxedConeMap::fetch", Parallax),
        pair("trace_relaxed_cone", "relief_parallax::cone::RelaxedConeMap::trace", tech(Technique::RelaxedCone)),
        pair("ax_period", "relief_parallax::cells::Axis::period", Parallax),
        pair("ax_entries", "relief_parallax::cells::Axis::entries", Parallax),
        pair("ax_canonical", "relief_parallax::cells::Axis::canonical", Parallax),
        pair("ax_entry", "relief_parallax::cells::Axis::entry", Parallax),
        pair("ax_entries_at", "relief_parallax::cells::Axis::entries_at", Parallax),
        pair("ax_node_range", "relief_parallax::cells::Axis::node_range", Parallax),
        pair("cell_index", "relief_parallax::cells::cell_index", Parallax),
        pair("exit_t", "relief_parallax::cells::exit_t", Parallax),
        pair("cell_ray", "relief_parallax::cells::CellRay::new", Parallax),
        pair("cell_at", "relief_parallax::cells::CellRay::cell", Parallax),
        pair("clamp_into", "relief_parallax::cells::clamp_into", Parallax),
        pair("step_cell", "relief_parallax::cells::step_cell", Parallax),
        pair("solve_cell", "relief_parallax::cells::solve_cell", Parallax),
        pair("cell_exit", "relief_parallax::cells::cell_exit", Parallax),
        pair("pyramid_max", "relief_parallax::pyramid::MinMaxPyramid::max_at", Parallax),
        pair("trace_max_mip", "relief_parallax::pyramid::MinMaxPyramid::trace", tech(Technique::MaxMip)),
        pair("trace_cone", "relief_parallax::cone::ConeMap::trace", tech(Technique::Cone)),
        pair("trace", "relief_parallax::Tracer::try_trace", Parallax),
        pair("parallax_shadow", "relief_parallax::shadow::soft_shadow", Parallax),
        pair("horizon_value", "relief_horizon::HorizonMap::sample_bilinear", Horizon),
        pair("horizon_shadow", "relief_horizon::eval::shadow", Horizon),
        pair("shade", "relief_render::twin::blinn_phong", Shading),
        pair("brdf_pbr", "relief_render::twin::brdf_pbr", Pbr),
        pair("pbr_ambient", "relief_render::twin::pbr_ambient", Pbr),
        pair("pixel_frame", "relief_render::twin::pixel_frame", Frame),
        pair("synced_normal", "relief_render::twin::synced_normal", Frame),
        pair("slot_uv", "relief_render::twin::slot_uv", Slots),
        pair("slot_delta", "relief_render::twin::slot_delta", Slots),
        pair("second_set_shift", "relief_render::twin::second_set_shift", Slots),
        pair("unrotate_normal", "relief_render::twin::unrotate_normal", Slots),
        pair("alpha_output", "relief_render::twin::alpha_output", Slots),
        pair("mask_discards", "relief_render::twin::mask_discards", Slots),
    ]
};

/// The techniques whose trace functions the pairs list, in the list's order: what the parallax
/// twin test runs.
pub fn techniques() -> Vec<Technique> {
    PAIRS
        .iter()
        .filter_map(|p| match p.held_by {
            HeldBy::Technique(t) => Some(t),
            _ => None,
        })
        .collect()
}

/// A tracer over `surface` with every map baked.
pub fn tracer(surface: &Surface) -> Tracer<'_> {
    let mut t = Tracer::new(surface, Options::default()).expect("default options");
    t.prepare_all();
    t
}

/// Hands the tracer's baked maps to a material.
pub fn with_maps(mut m: Material, tracer: &Tracer<'_>) -> Material {
    m.min_max_pyramid = tracer.pyramid().cloned();
    m.cone_map = tracer.cone_map().cloned();
    m.relaxed_cone_map = tracer.relaxed_cone_map().cloned();
    m
}

// Each test binary uses some of these (as with the rest of `common`).
#[allow(unused_imports)]
pub use relief_render::twin::{blinn_phong, pbr, srgb_decode as linear, srgb_encode as srgb};

// Not every test binary that includes this module colours by height.
#[allow(unused_imports)]
pub use relief_testkit::height_colors;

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
