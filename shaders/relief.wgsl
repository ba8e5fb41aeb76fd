// relief.wgsl: Blinn-Phong or glTF's metallic-roughness BRDF, with normal, parallax and horizon
// mapping, one module for every variant. The pipeline-overridable constants below select what a draw uses; every branch on them
// is constant after specialisation, so a normal-mapped draw carries no parallax or horizon code.
//
// Conventions (relief-field's): UV with v up; texture row j holds v = (j + 0.5) / height, so maps
// are sampled with the mesh's UV directly. Tangent space +x = +u, +y = +v, +z out. Heights in
// [0, 1], the physical surface at z = amplitude * h in UV units; the polygon lies at the top of
// the relief (z = amplitude) and view rays go down into it.
//
// Every function with a CPU twin names it in the line above it, `// twin: <crate>::<path>`, and
// the twin tests hold the two equal; the rest (entry points, plumbing) are listed with a reason
// in crates/relief-render/tests/shaders.rs, which checks both lists against this file.

// The techniques, as relief_render::Technique::shader_constant names them (a test there holds
// the two equal). Technique::None draws as normal mapping without its normal map.
const TECHNIQUE_NORMAL: u32 = 0u;
const TECHNIQUE_OFFSET: u32 = 1u;
const TECHNIQUE_OFFSET_LIMITED: u32 = 2u;
const TECHNIQUE_STEEP: u32 = 3u;
const TECHNIQUE_OCCLUSION: u32 = 4u;
const TECHNIQUE_RELIEF: u32 = 5u;
const TECHNIQUE_SECANT: u32 = 6u;
const TECHNIQUE_CONE: u32 = 7u;
const TECHNIQUE_RELAXED_CONE: u32 = 8u;
const TECHNIQUE_MAX_MIP: u32 = 9u;
const TECHNIQUE_SLOPE: u32 = 10u;
const TECHNIQUE_SLOPE_LIMITED: u32 = 11u;
const TECHNIQUE_SLOPE_ITERATED: u32 = 12u;
const TECHNIQUE_CURVED_RELIEF: u32 = 13u;

// One of the TECHNIQUE_* constants.
override TECHNIQUE: u32 = TECHNIQUE_NORMAL;
override HAS_ALBEDO_MAP: bool = false;
override HAS_NORMAL_MAP: bool = false;
override TOKSVIG: bool = false;
override SELF_SHADOW: bool = false;
override HORIZON: bool = false;
override SILHOUETTE: bool = false;
// One of the ALPHA_* constants (the material's alpha mode).
override ALPHA_MODE: u32 = ALPHA_OPAQUE;

const ALPHA_OPAQUE: u32 = 0u;
const ALPHA_MASK: u32 = 1u;
const ALPHA_BLEND: u32 = 2u;

// One texture slot: the rows of its UV transform (relief's UVs, v up: t = (dot(u.xy, uv) + u.z,
// dot(v.xy, uv) + v.z)), and in u.w its UV set (0: the mesh's UVs, 1: its second set).
struct TexSlot {
    u: vec4f,
    v: vec4f,
}

// The texture slots, as Uniforms::slots holds them.
const SLOT_BASE_COLOR: u32 = 0u;
const SLOT_NORMAL: u32 = 1u;
const SLOT_METALLIC_ROUGHNESS: u32 = 2u;
const SLOT_OCCLUSION: u32 = 3u;
const SLOT_EMISSIVE: u32 = 4u;
// One of the SHADING_* constants (relief_render::Shading::shader_constant; a test there holds
// the two equal): a Blinn-Phong draw carries no PBR code.
override SHADING: u32 = SHADING_BLINN_PHONG;
// glTF's metallicRoughnessTexture (SHADING_PBR only), occlusionTexture and emissiveTexture.
override HAS_METALLIC_ROUGHNESS_MAP: bool = false;
override HAS_OCCLUSION_MAP: bool = false;
override HAS_EMISSIVE_MAP: bool = false;

const SHADING_BLINN_PHONG: u32 = 0u;
const SHADING_PBR: u32 = 1u;

struct Light {
    // xyz: direction towards the light (w = 0) or position (w = 1).
    pos_dir: vec4f,
    color: vec4f,
}

// Mirrored by `Uniforms` in crates/relief-render/src/uniforms.rs (a test there compares the
// offsets naga gives every member with the Rust struct's).
struct Uniforms {
    view_proj: mat4x4f,
    model: mat4x4f,
    normal_matrix: mat4x4f,
    // xyz: the eye in world space.
    camera_pos: vec4f,
    // rgb: linear ambient light.
    ambient: vec4f,
    // rgb: linear albedo; a: the material's opacity (the base colour factor's alpha).
    albedo: vec4f,
    specular: vec3f,
    shininess: f32,
    // Of the relief, in UV units.
    amplitude: f32,
    // Half-width of the horizon shadow's penumbra, in units of sin(elevation).
    horizon_softness: f32,
    // Handedness of the model matrix (±1).
    handedness: f32,
    // Gain of parallax self-shadowing on the deepest blocker.
    shadow_hardness: f32,
    // Linear-search layers looking straight on and at grazing angles.
    min_steps: u32,
    max_steps: u32,
    // Bisection or secant steps.
    refine_steps: u32,
    // Iteration budget of cone stepping and maximum mipmaps.
    budget: u32,
    // Self-shadow layers with the light overhead and at the horizon.
    shadow_min_steps: u32,
    shadow_max_steps: u32,
    light_count: u32,
    // EDGE_CLAMP, EDGE_WRAP or EDGE_MIRROR.
    edge: u32,
    pyramid_levels: u32,
    horizon_directions: u32,
    // First atlas row of min-max pyramid level k at [k / 4][k % 4] (a uniform array's stride is
    // 16 bytes, so four rows share one element).
    pyramid_rows: array<vec4u, 4>,
    lights: array<Light, 8>,
    // Distance fading of the parallax shift: full nearer than x, none beyond y (off: y <= x).
    fade: vec2f,
    // 1: halve the layer count per mip level of the height map (relief_parallax::mip_layers).
    mip_steps: u32,
    // How horizon_tex holds sin(alpha): HORIZON_FLOAT (texel loads, filtered by hand) or
    // HORIZON_SIGNED_UNORM (2 v - 1 of a unorm texture, filtered by the sampler).
    horizon_encoding: u32,
    // The texture slots, SLOT_* order.
    slots: array<TexSlot, 5>,
    // Turns a normal texel's xy into the mesh's UV axes (the normal slot's transform undone):
    // a 2x2 matrix, columns xy and zw.
    normal_rotation: vec4f,
    // ALPHA_MASK: fragments with alpha below this are discarded.
    alpha_cutoff: f32,
    // Linear emission, added after lighting (times emissive_tex where HAS_EMISSIVE_MAP).
    emissive: vec3f,
    // glTF's metallicFactor and roughnessFactor (SHADING_PBR), times metallic_roughness_tex's B
    // and G where HAS_METALLIC_ROUGHNESS_MAP.
    metallic: f32,
    roughness: f32,
    // The occlusion map's strength: ambient * (1 + strength * (R - 1)).
    occlusion_strength: f32,
}

// The edge rules of relief_field::Edge, as `Uniforms::edge` holds them.
const EDGE_CLAMP: u32 = 0u;
const EDGE_WRAP: u32 = 1u;
const EDGE_MIRROR: u32 = 2u;

@group(0) @binding(0) var<uniform> U: Uniforms;
@group(0) @binding(1) var albedo_tex: texture_2d<f32>;
@group(0) @binding(2) var normal_tex: texture_2d<f32>;
@group(0) @binding(3) var height_tex: texture_2d<f32>;
@group(0) @binding(4) var cone_tex: texture_2d<f32>;
@group(0) @binding(5) var pyramid_tex: texture_2d<f32>;
@group(0) @binding(6) var horizon_tex: texture_2d_array<f32>;
@group(0) @binding(7) var map_sampler: sampler;
// Each texture slot's own sampler (wrap modes and filters), SLOT_* order.
@group(0) @binding(11) var base_color_sampler: sampler;
@group(0) @binding(12) var normal_sampler: sampler;
@group(0) @binding(13) var metallic_roughness_sampler: sampler;
@group(0) @binding(14) var occlusion_sampler: sampler;
@group(0) @binding(15) var emissive_sampler: sampler;
// Linear: G roughness, B metalness.
@group(0) @binding(8) var metallic_roughness_tex: texture_2d<f32>;
// Linear: R occlusion.
@group(0) @binding(9) var occlusion_tex: texture_2d<f32>;
// sRGB, decoded by the sampler.
@group(0) @binding(10) var emissive_tex: texture_2d<f32>;

struct VsIn {
    @location(0) position: vec3f,
    @location(1) normal: vec3f,
    @location(2) tangent: vec4f,
    @location(3) uv: vec2f,
    // The surface's per-vertex quadric (object units per square UV unit), for curved relief.
    @location(4) quadric: vec2f,
    // Linear RGBA multiplying the base colour, and the second UV set (a mesh without them reads
    // (1, 1, 1, 1) and (0, 0)).
    @location(5) color: vec4f,
    @location(6) uv1: vec2f,
}

struct VsOut {
    @builtin(position) clip: vec4f,
    @location(0) world: vec3f,
    // The model-transformed vertex normal and tangent, interpolated and NOT normalised (see
    // pixel_frame); w: the tangent's sign times the model's handedness.
    @location(1) normal: vec3f,
    @location(2) tangent: vec4f,
    @location(4) uv: vec2f,
    // The quadric in world units (the model's uniform scale applied), interpolated.
    @location(5) quadric: vec2f,
    @location(6) color: vec4f,
    @location(7) uv1: vec2f,
}

fn safe_normalize(v: vec3f, fallback: vec3f) -> vec3f {
    let l = length(v);
    return select(fallback, v / l, l > 1e-20);
}

@vertex
fn vs_main(v: VsIn) -> VsOut {
    var out: VsOut;
    let world = U.model * vec4f(v.position, 1.0);
    out.world = world.xyz;
    out.clip = U.view_proj * world;
    // The frame leaves the vertex stage unnormalised (mikktspace.h's recipe, see pixel_frame), so
    // the model's own scale must not reach it: for a similarity with scale s, the normal matrix
    // scales by 1/s and the model by s, and s = cbrt|det| turns both back into the one rotation.
    // The vectors then keep the lengths the mesh gave them, which is what a baker interpolates.
    let lin = mat3x3f(U.model[0].xyz, U.model[1].xyz, U.model[2].xyz);
    var s = pow(abs(determinant(lin)), 1.0 / 3.0);
    if !(s > 1e-12 && s < 1e12) {
        s = 1.0;
    }
    out.normal = (U.normal_matrix * vec4f(v.normal, 0.0)).xyz * s;
    // MikkTSpace's sign (w = +-1), times the model's handedness: a mirroring model flips
    // cross(N, T) against the mirrored bitangent.
    let w = select(1.0, -1.0, v.tangent.w < 0.0) * U.handedness;
    out.tangent = vec4f((U.model * vec4f(v.tangent.xyz, 0.0)).xyz / s, w);
    out.uv = v.uv;
    out.quadric = v.quadric * s;
    out.color = v.color;
    out.uv1 = v.uv1;
    return out;
}

// ---------------------------------------------------------------------------------------------
// Texture slots: each texture read at its own UV set through its own transform.

// Where slot `s` reads: its UV set's coordinate (uv0 or uv1) through its transform.
// twin: relief_render::twin::slot_uv
fn slot_uv(s: TexSlot, uv0: vec2f, uv1: vec2f) -> vec2f {
    let p = select(uv0, uv1, s.u.w > 0.5);
    return vec2f(s.u.x * p.x + s.u.y * p.y + s.u.z, s.v.x * p.x + s.v.y * p.y + s.v.z);
}

// A screen derivative of slot `s`'s coordinate, from those of the two UV sets (the transform's
// linear part).
// twin: relief_render::twin::slot_delta
fn slot_delta(s: TexSlot, d0: vec2f, d1: vec2f) -> vec2f {
    let d = select(d0, d1, s.u.w > 0.5);
    return vec2f(s.u.x * d.x + s.u.y * d.y, s.v.x * d.x + s.v.y * d.y);
}

// The second UV set's shift for a shift `delta` of the first (the parallax hit's), through the
// screen derivatives of both: d(uv1)/d(uv0) = [d1x d1y] [d0x d0y]^-1; no shift where the first
// set's derivatives are degenerate.
// twin: relief_render::twin::second_set_shift
fn second_set_shift(delta: vec2f, d0x: vec2f, d0y: vec2f, d1x: vec2f, d1y: vec2f) -> vec2f {
    let det = d0x.x * d0y.y - d0y.x * d0x.y;
    if !(abs(det) > 1e-30) {
        return vec2f(0.0);
    }
    // delta in the screen basis, then into the second set.
    let a = (delta.x * d0y.y - delta.y * d0y.x) / det;
    let b = (d0x.x * delta.y - d0x.y * delta.x) / det;
    let out = d1x * a + d1y * b;
    return select(vec2f(0.0), out, all(abs(out) < vec2f(F32_MAX)));
}

// A normal texel's tangent-space direction with the normal slot's transform undone in xy.
// twin: relief_render::twin::unrotate_normal
fn unrotate_normal(nt: vec3f) -> vec3f {
    let r = mat2x2f(U.normal_rotation.xy, U.normal_rotation.zw);
    return vec3f(r * nt.xy, nt.z);
}

// The colour target's value for a shaded colour and its alpha: alpha 1 unless blended, then
// premultiplied (the pipeline blends with One, OneMinusSrcAlpha).
// twin: relief_render::twin::alpha_output
fn alpha_output(color: vec3f, alpha: f32) -> vec4f {
    if ALPHA_MODE == ALPHA_BLEND {
        let a = clamp(alpha, 0.0, 1.0);
        return vec4f(color * a, a);
    }
    return vec4f(color, 1.0);
}

// Whether a masked material's fragment is cut away.
// twin: relief_render::twin::mask_discards
fn mask_discards(alpha: f32) -> bool {
    return ALPHA_MODE == ALPHA_MASK && !(alpha >= U.alpha_cutoff);
}

// ---------------------------------------------------------------------------------------------
// The tangent frame of a pixel: mikktspace.h's pixel-shader recipe (its header comment, "To avoid
// visual errors (distortions/unwanted hard edges in lighting), when using sampled normal maps, the
// normal map sampler must use the exact inverse of the pixel shader transformation"): the
// interpolated, unnormalised vertex normal vN and tangent vT are used directly, the bitangent is
// rebuilt per pixel as vB = sign * cross(vN, vT), and a tangent-space normal nt becomes
// normalize(nt.x * vT + nt.y * vB + nt.z * vN). A baker that inverts exactly this (relief-bake's
// sampler: rows cross(vB, vN), cross(vN, vT), cross(vT, vB)) is undone exactly here.
//
// The parallax techniques, horizon maps and the lighting work in an orthonormal tangent frame
// (the height field's UV axes are taken as orthonormal there): n_o along vN, t_o the part of vT
// across vN, b_o = sign * cross(n_o, t_o), which points along vB. It is the Gram-Schmidt frame of
// the same vectors, so the view ray, the lights and the synced normal all live in one frame.
// Degenerate inputs (a zero or huge vN, a zero vT or one along vN) take the orthonormal frame
// around n_o (Z where vN is zero) for the recipe too, with a tangent made up across n_o.

struct Frame {
    // What the recipe multiplies: vT, vB and vN (or the orthonormal frame where degenerate).
    t: vec3f,
    b: vec3f,
    n: vec3f,
    // The orthonormal frame.
    ot: vec3f,
    ob: vec3f,
    on: vec3f,
}

// A normalisation that cannot overflow: the largest component is divided out first.
fn unit(v: vec3f, fallback: vec3f) -> vec3f {
    let m = max(max(abs(v.x), abs(v.y)), abs(v.z));
    if !(m > 1e-20 && m <= F32_MAX) {
        return fallback;
    }
    let u = v / m;
    return u / length(u);
}

// twin: relief_render::twin::pixel_frame
fn pixel_frame(vn: vec3f, vt: vec3f, w: f32) -> Frame {
    let sign = select(1.0, -1.0, w < 0.0);
    var f: Frame;
    f.on = unit(vn, vec3f(0.0, 0.0, 1.0));
    let tp = vt - f.on * dot(f.on, vt);
    let mn = max(max(abs(vn.x), abs(vn.y)), abs(vn.z));
    let mt = max(max(abs(vt.x), abs(vt.y)), abs(vt.z));
    let in_range = mn > 1e-20 && mn < 1e9 && mt > 1e-20 && mt < 1e9;
    // sin of the angle between vT and vN above 1e-4: vT has a direction across vN.
    let across = in_range && length(tp) > 1e-4 * length(vt);
    let a = select(vec3f(1.0, 0.0, 0.0), vec3f(0.0, 1.0, 0.0), abs(f.on.x) > 0.9);
    let made_up = unit(a - f.on * dot(f.on, a), vec3f(1.0, 0.0, 0.0));
    f.ot = select(made_up, unit(tp, made_up), across);
    f.ob = sign * cross(f.on, f.ot);
    if across {
        f.t = vt;
        f.b = sign * cross(vn, vt);
        f.n = vn;
    } else {
        f.t = f.ot;
        f.b = f.ob;
        f.n = f.on;
    }
    return f;
}

// twin: relief_render::twin::synced_normal
fn synced_normal(f: Frame, nt: vec3f) -> vec3f {
    return unit(nt.x * f.t + nt.y * f.b + nt.z * f.n, f.on);
}

// ---------------------------------------------------------------------------------------------
// The height surface, read exactly as relief-field's HeightField::sample_bilinear with an Edge.

// twin: relief_field::Edge::resolve
fn resolve(i: i32, n: i32) -> i32 {
    switch U.edge {
        case EDGE_WRAP: {
            return ((i % n) + n) % n;
        }
        case EDGE_MIRROR: {
            let m = ((i % (2 * n)) + 2 * n) % (2 * n);
            return select(m, 2 * n - 1 - m, m >= n);
        }
        default: {
            return clamp(i, 0, n - 1);
        }
    }
}

// twin: relief_field::HeightField::texel
fn height_texel(i: i32, j: i32, size: vec2i) -> f32 {
    return textureLoad(height_tex, vec2i(resolve(i, size.x), resolve(j, size.y)), 0).r;
}

// twin: relief_field::HeightField::sample_bilinear
fn bilinear_coords(uv: vec2f, size: vec2i) -> vec4f {
    // Clamp far-off coordinates so the integer conversion stays exact and cannot overflow.
    let p = clamp(uv * vec2f(size) - 0.5, vec2f(-1e6), vec2f(1e6));
    let p0 = floor(p);
    return vec4f(p0, p - p0);
}

// The unit height h(uv) in [0, 1].
// twin: relief_field::HeightField::sample_bilinear
fn height_at(uv: vec2f) -> f32 {
    let size = vec2i(textureDimensions(height_tex, 0));
    let c = bilinear_coords(uv, size);
    let i = i32(c.x);
    let j = i32(c.y);
    let h00 = height_texel(i, j, size);
    let h10 = height_texel(i + 1, j, size);
    let h01 = height_texel(i, j + 1, size);
    let h11 = height_texel(i + 1, j + 1, size);
    let a = h00 + (h10 - h00) * c.z;
    let b = h01 + (h11 - h01) * c.z;
    return a + (b - a) * c.w;
}

// ---------------------------------------------------------------------------------------------
// Parallax: where the view ray meets the relief. A line-by-line port of relief-parallax (its
// crate docs state every loop); the names follow it. The polygon is the top of the relief.

const MIN_VIEW_Z: f32 = 1e-3;
const MAX_LAYERS: u32 = 4096u;
// relief-parallax's stand-in for an infinite cell bound is 2^40; i32 holds 2^30, as far from any
// cell a ray can reach in the budgets used.
const FAR: i32 = 1073741824;
const F32_MAX: f32 = 3.4028235e38;

struct Ray {
    origin: vec2f,
    eye: vec3f,
    start: vec2f,
    delta: vec2f,
    amplitude: f32,
    layer_shift: u32,
}

struct Hit {
    uv: vec2f,
    // Height of the hit in [0, 1] (1 = at the polygon).
    height: f32,
    // Distance from the polygon point to the hit along the view ray, UV units.
    travel: f32,
}

// twin: relief_parallax::RaySetup::new
fn ray_setup(uv: vec2f, e_in: vec3f, lod: f32) -> Ray {
    var r: Ray;
    let len = length(e_in);
    var e = vec3f(0.0, 0.0, 1.0);
    if len > 0.0 && len <= F32_MAX {
        e = e_in / len;
    }
    let ez = max(e.z, MIN_VIEW_Z);
    r.eye = vec3f(e.x, e.y, ez);
    r.amplitude = max(U.amplitude, 0.0);
    r.origin = uv;
    r.delta = e.xy * (r.amplitude / ez);
    r.start = uv;
    r.layer_shift = 0u;
    if U.mip_steps != 0u {
        r.layer_shift = u32(clamp(floor(lod), 0.0, 12.0));
    }
    return r;
}

// twin: relief_parallax::mip_layers
fn mip_layers(n: u32, shift: u32) -> u32 {
    return max(n >> min(shift, 12u), 1u);
}

// twin: relief_parallax::RaySetup::at
fn ray_at(r: Ray, t: f32) -> vec2f {
    return r.start - r.delta * t;
}

// twin: relief_parallax::layer_count
fn layer_count(min_layers: u32, max_layers: u32, view_z: f32) -> u32 {
    let lo = clamp(min(min_layers, max_layers), 1u, MAX_LAYERS);
    let hi = clamp(max(min_layers, max_layers), 1u, MAX_LAYERS);
    let ez = clamp(view_z, 0.0, 1.0);
    let n = floor(f32(hi) + (f32(lo) - f32(hi)) * ez + 0.5);
    return clamp(u32(n), lo, hi);
}

// Estimate::at_t: a hit at ray parameter t.
// twin: relief_parallax::Estimate::at_t
fn at_t(r: Ray, t_in: f32) -> Hit {
    let t = clamp(t_in, 0.0, 1.0);
    var h: Hit;
    h.uv = ray_at(r, t);
    h.height = 1.0 - t;
    return h;
}

struct Linear {
    i: u32,
    t_prev: f32,
    g_prev: f32,
    t: f32,
    g: f32,
}

// twin: relief_parallax::techniques::linear_search
fn linear_search(r: Ray, n_in: u32) -> Linear {
    let n = max(n_in, 1u);
    var t = 0.0;
    var g = 1.0 - height_at(r.start);
    var out = Linear(0u, 0.0, g, t, g);
    if g <= 0.0 {
        return out;
    }
    let nf = f32(n);
    for (var i = 1u; i <= n; i = i + 1u) {
        let tp = t;
        let gp = g;
        t = f32(i) / nf;
        g = (1.0 - t) - height_at(ray_at(r, t));
        out = Linear(i, tp, gp, t, g);
        if g <= 0.0 {
            break;
        }
    }
    return out;
}

// twin: relief_parallax::techniques::offset
fn trace_offset(r: Ray) -> Hit {
    let h0 = height_at(r.origin);
    var h: Hit;
    h.uv = r.start - r.delta * (1.0 - h0);
    h.height = h0;
    return h;
}

// twin: relief_parallax::techniques::offset_limited
fn trace_offset_limited(r: Ray) -> Hit {
    let h0 = height_at(r.origin);
    var h: Hit;
    h.uv = r.origin - r.eye.xy * r.amplitude * (1.0 - h0);
    h.height = h0;
    return h;
}

// --- Parallax with slope information (relief-parallax's slope.rs): the lecture's equations with
// n read from the normal map at the point, not fixed at +z.

// The normal map's mip 0, filtered exactly as the heights are (four loads) so that the CPU twin
// reads the same normal; +z without a normal map.
// twin: relief_parallax::slope::SlopeMap::sample
fn slope_normal(uv: vec2f) -> vec3f {
    if !HAS_NORMAL_MAP {
        return vec3f(0.0, 0.0, 1.0);
    }
    let size = vec2i(textureDimensions(normal_tex, 0));
    let c = bilinear_coords(uv, size);
    let i = i32(c.x);
    let j = i32(c.y);
    let a = textureLoad(normal_tex, vec2i(resolve(i, size.x), resolve(j, size.y)), 0).xyz;
    let b = textureLoad(normal_tex, vec2i(resolve(i + 1, size.x), resolve(j, size.y)), 0).xyz;
    let cc = textureLoad(normal_tex, vec2i(resolve(i, size.x), resolve(j + 1, size.y)), 0).xyz;
    let d = textureLoad(normal_tex, vec2i(resolve(i + 1, size.x), resolve(j + 1, size.y)), 0).xyz;
    let lo = a + (b - a) * c.z;
    let hi = cc + (d - cc) * c.z;
    return safe_normalize(lo + (hi - lo) * c.w, vec3f(0.0, 0.0, 1.0));
}

// w = n_z e_z' / max(n . e', min_view_z): the plane step's factor (1 for n = +z).
// twin: relief_parallax::slope::plane_factor
fn plane_factor(n: vec3f, r: Ray) -> f32 {
    return n.z * r.eye.z / max(dot(n, r.eye), MIN_VIEW_Z);
}

// t <- clamp(t + g w, 0, 1) from o (t = 0 on the top plane), h and n read at each point.
// twin: relief_parallax::slope::iterated
fn trace_slope_iterated(r: Ray, steps: u32) -> Hit {
    var t = 0.0;
    for (var k = 0u; k < clamp(steps, 1u, 64u); k = k + 1u) {
        let uv = ray_at(r, t);
        let g = (1.0 - t) - height_at(uv);
        let next = t + g * plane_factor(slope_normal(uv), r);
        t = clamp(next, 0.0, 1.0);
    }
    return at_t(r, t);
}

// The lecture's p = o + (n_z h / (n . v)) v: one plane step.
// twin: relief_parallax::slope::slope
fn trace_slope(r: Ray) -> Hit {
    return trace_slope_iterated(r, 1u);
}

// The lecture's practical p_xy = n_z h v_xy, n read at o.
// twin: relief_parallax::slope::slope_limited
fn trace_slope_limited(r: Ray) -> Hit {
    let h0 = height_at(r.origin);
    let n = slope_normal(r.origin);
    var h: Hit;
    h.uv = r.origin - r.eye.xy * (r.amplitude * n.z) * (1.0 - h0);
    h.height = h0;
    return h;
}

// twin: relief_parallax::techniques::steep
fn trace_steep(r: Ray) -> Hit {
    let lin = linear_search(r, mip_layers(clamp(U.max_steps, 1u, MAX_LAYERS), r.layer_shift));
    return at_t(r, lin.t);
}

// twin: relief_parallax::techniques::occlusion
fn trace_occlusion(r: Ray) -> Hit {
    let lin = linear_search(r, mip_layers(layer_count(U.min_steps, U.max_steps, r.eye.z), r.layer_shift));
    if lin.i == 0u {
        return at_t(r, 0.0);
    }
    return at_t(r, lin.t_prev + (lin.t - lin.t_prev) * (lin.g_prev / (lin.g_prev - lin.g)));
}

// twin: relief_parallax::techniques::bisect
fn bisect(r: Ray, lo_in: f32, hi_in: f32, steps: u32) -> f32 {
    var lo = lo_in;
    var hi = hi_in;
    for (var k = 0u; k < min(steps, 64u); k = k + 1u) {
        let m = 0.5 * (lo + hi);
        if (1.0 - m) - height_at(ray_at(r, m)) <= 0.0 {
            hi = m;
        } else {
            lo = m;
        }
    }
    return 0.5 * (lo + hi);
}

// twin: relief_parallax::techniques::relief
fn trace_relief(r: Ray) -> Hit {
    let lin = linear_search(r, mip_layers(layer_count(U.min_steps, U.max_steps, r.eye.z), r.layer_shift));
    if lin.i == 0u {
        return at_t(r, 0.0);
    }
    return at_t(r, bisect(r, lin.t_prev, lin.t, U.refine_steps));
}

// twin: relief_parallax::techniques::secant
fn trace_secant(r: Ray) -> Hit {
    let lin = linear_search(r, mip_layers(layer_count(U.min_steps, U.max_steps, r.eye.z), r.layer_shift));
    if lin.i == 0u {
        return at_t(r, 0.0);
    }
    var t0 = lin.t_prev;
    var g0 = lin.g_prev;
    var t1 = lin.t;
    var g1 = lin.g;
    for (var k = 0u; k < min(U.refine_steps, 64u); k = k + 1u) {
        let m = t0 + (t1 - t0) * (g0 / (g0 - g1));
        let gm = (1.0 - m) - height_at(ray_at(r, m));
        if gm > 0.0 {
            t0 = m;
            g0 = gm;
        } else {
            t1 = m;
            g1 = gm;
        }
    }
    return at_t(r, t0 + (t1 - t0) * (g0 / (g0 - g1)));
}

// twin: relief_parallax::cone::RelaxedConeMap::fetch
fn relaxed_ratio(uv: vec2f) -> f32 {
    let size = vec2i(textureDimensions(cone_tex, 0));
    let f = clamp(floor(uv * vec2f(size)), vec2f(-1e9), vec2f(1e9));
    return textureLoad(cone_tex, vec2i(resolve(i32(f.x), size.x), resolve(i32(f.y), size.y)), 0).r;
}

// twin: relief_parallax::cone::RelaxedConeMap::trace
fn trace_relaxed_cone(r: Ray) -> Hit {
    let rl = length(r.delta);
    var t_above = 0.0;
    var t = 0.0;
    var under = false;
    for (var k = 0u; k < U.max_steps; k = k + 1u) {
        let uv = ray_at(r, t);
        let h = height_at(uv);
        let c = relaxed_ratio(uv);
        let g = (1.0 - t) - h;
        if g <= 0.0 {
            under = true;
            break;
        }
        t_above = t;
        if rl + c > 0.0 {
            t = min(t + c * g / (rl + c), 1.0);
        } else {
            t = min(t + g, 1.0);
        }
    }
    if !under {
        return at_t(r, t_above);
    }
    if t == 0.0 {
        return at_t(r, 0.0);
    }
    return at_t(r, bisect(r, t_above, t, U.refine_steps));
}

// --- The cell layout of relief-parallax (cells.rs): cell i is [i, i + 1) in x = u * width - 0.5.

fn rem_e(a: i32, p: i32) -> i32 {
    let r = a % p;
    return select(r, r + p, r < 0);
}

// twin: relief_parallax::cells::Axis::period
fn ax_period(n: i32) -> i32 {
    switch U.edge {
        case EDGE_WRAP: { return n; }
        case EDGE_MIRROR: { return 2 * n; }
        default: { return 0; }
    }
}

// twin: relief_parallax::cells::Axis::entries
fn ax_entries(n: i32) -> i32 {
    switch U.edge {
        case EDGE_WRAP: { return n; }
        case EDGE_MIRROR: { return 2 * n; }
        default: { return n + 1; }
    }
}

// twin: relief_parallax::cells::Axis::canonical
fn ax_canonical(i: i32, n: i32) -> i32 {
    return select(i, clamp(i, -1, n - 1), U.edge == EDGE_CLAMP);
}

// twin: relief_parallax::cells::Axis::entry
fn ax_entry(i: i32, n: i32) -> i32 {
    let p = ax_period(n);
    if p == 0 {
        return clamp(i, -1, n - 1) + 1;
    }
    return rem_e(i, p);
}

// twin: relief_parallax::cells::Axis::entries_at
fn ax_entries_at(n: i32, k: u32) -> i32 {
    let m = ax_entries(n);
    return (m + (1 << k) - 1) >> k;
}

// twin: relief_parallax::cells::Axis::node_range
fn ax_node_range(i: i32, n: i32, k: u32) -> vec2i {
    let size = 1 << k;
    let p = ax_period(n);
    if p == 0 {
        let node = ax_entry(i, n) >> k;
        let last = ax_entries_at(n, k) - 1;
        let lo = select(node * size - 1, -FAR, node == 0);
        let hi = select((node + 1) * size - 1, FAR, node >= last);
        return vec2i(lo, hi);
    }
    let local = rem_e(i, p);
    let tile_start = i - local;
    let node = local >> k;
    return vec2i(tile_start + node * size, tile_start + min((node + 1) * size, p));
}

// twin: relief_parallax::cells::cell_index
fn cell_index(x: f32, dx: f32) -> i32 {
    let c = select(floor(x), ceil(x) - 1.0, dx < 0.0);
    return i32(clamp(c, -f32(FAR), f32(FAR)));
}

// twin: relief_parallax::cells::exit_t
fn exit_t(sx: f32, dx: f32, lo: i32, hi: i32) -> f32 {
    if dx > 0.0 {
        return (f32(hi) - sx) / dx;
    } else if dx < 0.0 {
        return (f32(lo) - sx) / dx;
    }
    return F32_MAX;
}

struct CellRay {
    s: vec2f,
    d: vec2f,
}

// twin: relief_parallax::cells::CellRay::new
fn cell_ray(r: Ray, size: vec2i) -> CellRay {
    let w = vec2f(size);
    return CellRay(r.start * w - 0.5, -r.delta * w);
}

// twin: relief_parallax::cells::CellRay::cell
fn cell_at(cr: CellRay, t: f32) -> vec2i {
    return vec2i(cell_index(cr.s.x + t * cr.d.x, cr.d.x), cell_index(cr.s.y + t * cr.d.y, cr.d.y));
}

// twin: relief_parallax::cells::clamp_into
fn clamp_into(c: i32, lo: i32, hi: i32) -> i32 {
    return clamp(c, lo, max(hi - 1, lo));
}

// twin: relief_parallax::cells::step_cell
fn step_cell(cr: CellRay, t: f32, across_x: bool, xr: vec2i, yr: vec2i) -> vec2i {
    let c = cell_at(cr, t);
    if across_x {
        let ix = select(xr.x - 1, xr.y, cr.d.x > 0.0);
        return vec2i(clamp(ix, -FAR, FAR), clamp_into(c.y, yr.x, yr.y));
    }
    let iy = select(yr.x - 1, yr.y, cr.d.y > 0.0);
    return vec2i(clamp_into(c.x, xr.x, xr.y), clamp(iy, -FAR, FAR));
}

// The smallest t in [t0, t1] where the ray is at or under the cell's bilinear patch, or -1.
// twin: relief_parallax::cells::solve_cell
fn solve_cell(cr: CellRay, cell: vec2i, size: vec2i, t0: f32, t1: f32) -> f32 {
    let h00 = height_texel(cell.x, cell.y, size);
    let h10 = height_texel(cell.x + 1, cell.y, size);
    let h01 = height_texel(cell.x, cell.y + 1, size);
    let h11 = height_texel(cell.x + 1, cell.y + 1, size);
    let e1 = h10 - h00;
    let e2 = h01 - h00;
    let k = h00 - h10 - h01 + h11;
    let px = (cr.s.x + t0 * cr.d.x) - f32(cell.x);
    let py = (cr.s.y + t0 * cr.d.y) - f32(cell.y);
    let qx = cr.d.x;
    let qy = cr.d.y;
    let a = h00 + e1 * px + e2 * py + k * px * py - (1.0 - t0);
    if a >= 0.0 {
        return t0;
    }
    let s1 = max(t1 - t0, 0.0);
    let b = e1 * qx + e2 * qy + k * (px * qy + py * qx) + 1.0;
    let c = k * qx * qy;
    var best = F32_MAX;
    if c == 0.0 {
        if b > 0.0 {
            best = -a / b;
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let sq = sqrt(disc);
            let q = -0.5 * (b + select(-sq, sq, b >= 0.0));
            let r0 = q / c;
            if r0 >= 0.0 && r0 < best && r0 <= F32_MAX {
                best = r0;
            }
            if q != 0.0 {
                let r1 = a / q;
                if r1 >= 0.0 && r1 < best && r1 <= F32_MAX {
                    best = r1;
                }
            }
        }
    }
    if best <= s1 {
        return t0 + best;
    }
    if a + s1 * (b + s1 * c) >= 0.0 {
        return t0 + s1;
    }
    return -1.0;
}

// Where a cell-walking iteration (cone stepping, maximum mipmaps) goes from cell `cell` at `t`,
// in the node `xr x yr` it leaves at `t_exit`: with `solve`, the cell's root in
// [t, min(t_exit, 1)] is the hit; else (or without one) t = 1 is the hit if the node reaches it,
// or the ray steps into the next cell at max(t_exit, t).
struct CellExit {
    done: bool,
    t: f32,
    cell: vec2i,
}

// twin: relief_parallax::cells::cell_exit
fn cell_exit(cr: CellRay, cell: vec2i, n: vec2i, t: f32, t_exit: f32, across_x: bool, xr: vec2i, yr: vec2i, solve: bool) -> CellExit {
    if solve {
        let th = solve_cell(cr, cell, n, t, min(t_exit, 1.0));
        if th >= 0.0 {
            return CellExit(true, th, cell);
        }
    }
    if t_exit >= 1.0 {
        return CellExit(true, 1.0, cell);
    }
    let tn = max(t_exit, t);
    let c = step_cell(cr, tn, across_x, xr, yr);
    return CellExit(false, tn, vec2i(ax_canonical(c.x, n.x), ax_canonical(c.y, n.y)));
}

// twin: relief_parallax::pyramid::MinMaxPyramid::max_at
fn pyramid_max(k: u32, ix: i32, iy: i32, n: vec2i) -> f32 {
    let lw = ax_entries_at(n.x, k);
    let lh = ax_entries_at(n.y, k);
    let nx = min(ax_entry(ix, n.x) >> k, lw - 1);
    let ny = min(ax_entry(iy, n.y) >> k, lh - 1);
    let row = i32(U.pyramid_rows[k / 4u][k % 4u]);
    return textureLoad(pyramid_tex, vec2i(nx, row + ny), 0).g;
}

// twin: relief_parallax::pyramid::MinMaxPyramid::trace
fn trace_max_mip(r: Ray) -> Hit {
    let n = vec2i(textureDimensions(height_tex, 0));
    let cr = cell_ray(r, n);
    let top = max(U.pyramid_levels, 1u) - 1u;
    var level = top;
    var t = 0.0;
    let c0 = cell_at(cr, 0.0);
    var ix = ax_canonical(c0.x, n.x);
    var iy = ax_canonical(c0.y, n.y);
    for (var iter = 0u; iter < U.budget; iter = iter + 1u) {
        let xr = ax_node_range(ix, n.x, level);
        let yr = ax_node_range(iy, n.y, level);
        let tx = exit_t(cr.s.x, cr.d.x, xr.x, xr.y);
        let ty = exit_t(cr.s.y, cr.d.y, yr.x, yr.y);
        let t_exit = min(tx, ty);
        let hmax = pyramid_max(level, ix, iy, n);
        let z = 1.0 - t;
        var below = false;
        if z > hmax {
            let t_plane = 1.0 - hmax;
            if t_plane < t_exit {
                t = max(t_plane, t);
                if level == 0u {
                    // At the cell's top inside the cell: solve now. Going round again would
                    // creep, since 1 - (1 - hmax) need not round back to hmax.
                    below = true;
                } else {
                    let c = cell_at(cr, t);
                    ix = ax_canonical(clamp_into(c.x, xr.x, xr.y), n.x);
                    iy = ax_canonical(clamp_into(c.y, yr.x, yr.y), n.y);
                    level = level - 1u;
                    continue;
                }
            }
        } else if level > 0u {
            level = level - 1u;
            continue;
        } else {
            below = true;
        }
        let next = cell_exit(cr, vec2i(ix, iy), n, t, t_exit, tx <= ty, xr, yr, below);
        if next.done {
            return at_t(r, next.t);
        }
        t = next.t;
        ix = next.cell.x;
        iy = next.cell.y;
        level = min(level + 1u, top);
    }
    return at_t(r, t);
}

// twin: relief_parallax::cone::ConeMap::trace
fn trace_cone(r: Ray) -> Hit {
    let n = vec2i(textureDimensions(height_tex, 0));
    let cr = cell_ray(r, n);
    let rl = length(r.delta);
    var t = 0.0;
    let c0 = cell_at(cr, 0.0);
    var ix = ax_canonical(c0.x, n.x);
    var iy = ax_canonical(c0.y, n.y);
    for (var iter = 0u; iter < U.budget; iter = iter + 1u) {
        let xr = ax_node_range(ix, n.x, 0u);
        let yr = ax_node_range(iy, n.y, 0u);
        let tx = exit_t(cr.s.x, cr.d.x, xr.x, xr.y);
        let ty = exit_t(cr.s.y, cr.d.y, yr.x, yr.y);
        let t_exit = min(tx, ty);
        let cone = textureLoad(cone_tex, vec2i(ax_entry(ix, n.x), ax_entry(iy, n.y)), 0);
        let c = cone.r;
        let top = cone.g;
        let z = 1.0 - t;
        if z > top {
            let ta = select(t, t + c * (z - top) / (rl + c), rl + c > 0.0);
            let tb = min(t + (z - top), t_exit);
            let tn = min(max(ta, tb), 1.0);
            if tn >= t_exit {
                if ta <= t_exit {
                    t = max(t_exit, t);
                    let cc = step_cell(cr, t, tx <= ty, xr, yr);
                    ix = ax_canonical(cc.x, n.x);
                    iy = ax_canonical(cc.y, n.y);
                } else {
                    t = max(min(ta, 1.0), t);
                    let cc = cell_at(cr, t);
                    ix = ax_canonical(cc.x, n.x);
                    iy = ax_canonical(cc.y, n.y);
                }
                continue;
            }
            // The ray reaches the cell's top inside the cell: solve it right away, as the CPU
            // twin does (going round again could creep towards the top in rounding).
            t = max(tn, t);
        }
        let next = cell_exit(cr, vec2i(ix, iy), n, t, t_exit, tx <= ty, xr, yr, true);
        if next.done {
            return at_t(r, next.t);
        }
        t = next.t;
        ix = next.cell.x;
        iy = next.cell.y;
    }
    return at_t(r, t);
}

// ---------------------------------------------------------------------------------------------
// Curved relief mapping (Oliveira & Policarpo 2005): relief mapping against the surface's local
// quadric. shade() sets curved_quadric before trace(): (a, b), the drop below the tangent plane
// per square UV unit along +u and +v in height units, and (k_u, k_v), the normal curvatures per
// height unit (2a, 2b: an isometric UV mapping). trace_curved sets curved_leaves when the ray
// rises out of the relief unmet: the pixel sees past the object's edge and is discarded.
var<private> curved_quadric: vec4f;
var<private> curved_leaves: bool;

// twin: relief_parallax::curved::search_range
fn curved_range(q: f32) -> vec2f {
    let disc = 1.0 - 4.0 * q;
    if disc >= 0.0 {
        return vec2f(2.0 / (1.0 + sqrt(disc)), 0.0);
    }
    return vec2f(1.0 / q, 1.0);
}

// The ray's UV at t: the tangent-plane offset widened where the texels close in with depth.
fn curved_uv(r: Ray, k: vec2f, t: f32) -> vec2f {
    let z = -r.amplitude * t;
    let spread = max(vec2f(1.0) + k * z, vec2f(0.1));
    return r.origin - r.delta * t / spread;
}

fn curved_gap(r: Ray, q: vec4f, big_q: f32, t: f32) -> f32 {
    return (1.0 - t + big_q * t * t) - height_at(curved_uv(r, q.zw, t));
}

// twin: relief_parallax::curved::curved
fn trace_curved(r: Ray) -> Hit {
    let q = curved_quadric;
    let a = r.amplitude;
    var big_q = 0.0;
    if a > 0.0 {
        big_q = (q.x * r.delta.x * r.delta.x + q.y * r.delta.y * r.delta.y) / a;
    }
    let range = curved_range(big_q);
    let end = range.x;
    let n = max(mip_layers(layer_count(U.min_steps, U.max_steps, r.eye.z), r.layer_shift), 1u);
    var lo = 0.0;
    var hi = 0.0;
    var found = false;
    if curved_gap(r, q, big_q, 0.0) <= 0.0 {
        found = true;
    } else {
        for (var i = 1u; i <= n; i = i + 1u) {
            let t = end * f32(i) / f32(n);
            if curved_gap(r, q, big_q, t) <= 0.0 {
                hi = t;
                found = true;
                break;
            }
            lo = t;
        }
    }
    var h: Hit;
    h.travel = 0.0;
    if !found {
        if range.y > 0.5 {
            curved_leaves = true;
            h.uv = r.origin;
            h.height = 1.0;
            return h;
        }
        h.uv = curved_uv(r, q.zw, end);
        h.height = 0.0;
        return h;
    }
    if hi == 0.0 {
        h.uv = r.origin;
        h.height = 1.0;
        return h;
    }
    for (var k = 0u; k < min(U.refine_steps, 64u); k = k + 1u) {
        let m = 0.5 * (lo + hi);
        if curved_gap(r, q, big_q, m) <= 0.0 {
            hi = m;
        } else {
            lo = m;
        }
    }
    let t = 0.5 * (lo + hi);
    h.uv = curved_uv(r, q.zw, t);
    h.height = 1.0 - t;
    return h;
}

// twin: relief_parallax::Tracer::try_trace
fn trace(uv0: vec2f, v: vec3f, distance: f32, lod: f32) -> Hit {
    let r = ray_setup(uv0, v, lod);
    var hit: Hit;
    // Tracer::fade_weight: beyond the fade's end no sample is taken at all.
    var fade = 0.0;
    if U.fade.y > U.fade.x {
        fade = clamp((distance - U.fade.x) / (U.fade.y - U.fade.x), 0.0, 1.0);
    }
    if fade >= 1.0 {
        hit.uv = uv0;
        hit.height = 1.0;
        hit.travel = 0.0;
        return hit;
    }
    switch TECHNIQUE {
        case TECHNIQUE_OFFSET: { hit = trace_offset(r); }
        case TECHNIQUE_OFFSET_LIMITED: { hit = trace_offset_limited(r); }
        case TECHNIQUE_STEEP: { hit = trace_steep(r); }
        case TECHNIQUE_OCCLUSION: { hit = trace_occlusion(r); }
        case TECHNIQUE_RELIEF: { hit = trace_relief(r); }
        case TECHNIQUE_SECANT: { hit = trace_secant(r); }
        case TECHNIQUE_CONE: { hit = trace_cone(r); }
        case TECHNIQUE_RELAXED_CONE: { hit = trace_relaxed_cone(r); }
        case TECHNIQUE_MAX_MIP: { hit = trace_max_mip(r); }
        case TECHNIQUE_SLOPE: { hit = trace_slope(r); }
        case TECHNIQUE_SLOPE_LIMITED: { hit = trace_slope_limited(r); }
        case TECHNIQUE_SLOPE_ITERATED: { hit = trace_slope_iterated(r, U.refine_steps); }
        case TECHNIQUE_CURVED_RELIEF: { hit = trace_curved(r); }
        default: { hit = at_t(r, 0.0); }
    }
    // Tracer::finish: faded toward the polygon point, then the depth below the polygon and the
    // distance along the ray to it. A faded fragment is drawn, never discarded (trace_curved).
    hit.height = clamp(hit.height, 0.0, 1.0);
    if fade > 0.0 {
        curved_leaves = false;
        hit.uv = hit.uv + (r.origin - hit.uv) * fade;
        hit.height = hit.height + (1.0 - hit.height) * fade;
    }
    hit.travel = r.amplitude * (1.0 - hit.height) / r.eye.z;
    return hit;
}

// The height map's mip level at this pixel (log2 of the texels its footprint spans), from the
// UV derivatives taken before any branch: what the mip-chosen step count reads.
fn height_lod(duv_dx: vec2f, duv_dy: vec2f) -> f32 {
    let size = vec2f(textureDimensions(height_tex, 0));
    let a = duv_dx * size;
    let b = duv_dy * size;
    return 0.5 * log2(max(max(dot(a, a), dot(b, b)), 1e-30));
}

// Parallax self-shadowing (relief-parallax's shadow.rs): 1 = lit, 0 = shadowed.
// twin: relief_parallax::shadow::soft_shadow
fn parallax_shadow(hit: Hit, light: vec3f) -> f32 {
    let len = length(light);
    var l = vec3f(0.0, 0.0, 1.0);
    if len > 0.0 && len <= F32_MAX {
        l = light / len;
    }
    if l.z <= 0.0 {
        return 0.0;
    }
    let h0 = clamp(hit.height, 0.0, 1.0);
    if h0 >= 1.0 {
        return 1.0;
    }
    let amplitude = max(U.amplitude, 0.0);
    let lz = max(l.z, MIN_VIEW_Z);
    let n = layer_count(U.shadow_min_steps, U.shadow_max_steps, lz);
    let nf = f32(n);
    let dz = (1.0 - h0) / nf;
    let duv = l.xy * (amplitude / lz * dz);
    var worst = 0.0;
    for (var i = 1u; i <= n; i = i + 1u) {
        let fi = f32(i);
        let z = h0 + dz * fi;
        let h = height_at(hit.uv + duv * fi);
        worst = max(worst, (h - z) * (1.0 - fi / nf));
    }
    let hardness = max(U.shadow_hardness, 0.0);
    return 1.0 - clamp(hardness * worst, 0.0, 1.0);
}

// --- Horizon mapping (relief-horizon's eval.rs `shadow`, after its bilinear `sample_bilinear`).

// The encodings of Uniforms::horizon_encoding.
const HORIZON_FLOAT: u32 = 0u;
const HORIZON_SIGNED_UNORM: u32 = 1u;

// sin(alpha) of direction k at uv, filtered by the sampler (bilinear, and trilinear between the
// map's mip levels by the pixel's UV derivatives); a unorm texture holds (sin(alpha) + 1) / 2.
// twin: relief_horizon::HorizonMap::sample_bilinear
fn horizon_value(uv: vec2f, k: u32, duv_dx: vec2f, duv_dy: vec2f) -> f32 {
    let v = textureSampleGrad(horizon_tex, map_sampler, uv, i32(k / 4u), duv_dx, duv_dy)[k % 4u];
    if U.horizon_encoding == HORIZON_SIGNED_UNORM {
        return 2.0 * v - 1.0;
    }
    return v;
}

// twin: relief_horizon::eval::shadow
fn horizon_shadow(uv: vec2f, light: vec3f, duv_dx: vec2f, duv_dy: vec2f) -> f32 {
    let d = U.horizon_directions;
    if d == 0u {
        return 1.0;
    }
    let m = max(max(abs(light.x), abs(light.y)), abs(light.z));
    if !(m > 0.0 && m <= F32_MAX) {
        return 1.0;
    }
    let l = light / m;
    let lz = l.z / length(l);
    var s = 0.0;
    if !(l.x == 0.0 && l.y == 0.0) {
        s = atan2(l.y, l.x) * (f32(d) / 6.2831853);
    }
    let f0 = floor(s);
    let f = s - f0;
    let k0 = u32(rem_e(i32(f0), i32(d)));
    let k1 = (k0 + 1u) % d;
    let h0 = horizon_value(uv, k0, duv_dx, duv_dy);
    let h1 = horizon_value(uv, k1, duv_dx, duv_dy);
    let hs = h0 + (h1 - h0) * f;
    let k = max(U.horizon_softness, 0.0);
    if k > 0.0 {
        return smoothstep(hs - k, hs + k, lz);
    }
    return select(0.0, 1.0, lz >= hs);
}

// ---------------------------------------------------------------------------------------------
// glTF 2.0's metallic-roughness BRDF, as its specification's Appendix B writes it.

const PI: f32 = 3.14159265358979;
// The smallest alpha = roughness^2: alpha = 0 makes D a delta (the appendix's note asks for a
// small positive clamp); 1e-3 keeps D <= 1 / (pi alpha^2) ~ 3e5, finite in f32.
const MIN_ALPHA: f32 = 1e-3;

// f(l, v) * max(n.l, 0) for unit n, l, v: the dielectric's fresnel_mix of a Lambertian base and
// the GGX layer, the metal's conductor_fresnel, mixed by metalness.
// twin: relief_render::twin::brdf_pbr
fn brdf_pbr(n: vec3f, l: vec3f, v: vec3f, base: vec3f, metallic: f32, roughness: f32) -> vec3f {
    let nl_raw = dot(n, l);
    if !(nl_raw > 0.0) {
        return vec3f(0.0);
    }
    let nl = min(nl_raw, 1.0);
    let nv = min(abs(dot(n, v)), 1.0);
    let h = safe_normalize(l + v, n);
    let nh = dot(n, h);
    let vh = dot(v, h);
    let hl = dot(h, l);
    let r = clamp(roughness, 0.0, 1.0);
    let alpha = max(r * r, MIN_ALPHA);
    let a2 = alpha * alpha;
    // Trowbridge-Reitz / GGX distribution.
    // (n.h)^2 (alpha^2 - 1) + 1, summed without cancelling where n.h -> 1.
    let dd = (1.0 - nh * nh) + nh * nh * a2;
    let d = select(0.0, a2 / max(PI * dd * dd, 1e-30), nh > 0.0);
    // Height-correlated Smith-GGX visibility (G / (4 |n.l| |n.v|)); its denominator vanishes
    // only where n.l and n.v both do.
    let gv = nv * sqrt(a2 + (1.0 - a2) * nl * nl);
    let gl = nl * sqrt(a2 + (1.0 - a2) * nv * nv);
    let vis = select(0.0, 1.0 / max(2.0 * (gv + gl), 1e-12), hl > 0.0 && vh > 0.0);
    let specular = vis * d;
    // Schlick's (1 - |v.h|)^5, multiplied out (pow(0, 5) is not defined everywhere).
    let x = 1.0 - min(abs(vh), 1.0);
    let x2 = x * x;
    let w = x2 * x2 * x;
    let dielectric = mix(base / PI, vec3f(specular), 0.04 + (1.0 - 0.04) * w);
    let metal = (base + (vec3f(1.0) - base) * w) * specular;
    return mix(dielectric, metal, clamp(metallic, 0.0, 1.0)) * nl;
}

// The ambient light's reflectance: a uniform environment reflected by the diffuse part and by
// the specular lobe with its Fresnel at normal incidence, c_diff * (1 - f0) + f0 (a dielectric
// 0.96 base + 0.04, a metal its base colour).
// twin: relief_render::twin::pbr_ambient
fn pbr_ambient(base: vec3f, metallic: f32) -> vec3f {
    let m = clamp(metallic, 0.0, 1.0);
    let f0 = mix(vec3f(0.04), base, m);
    return base * (1.0 - m) * (vec3f(1.0) - f0) + f0;
}

// ---------------------------------------------------------------------------------------------
// Blinn-Phong (or the BRDF above) over every light.

struct Shaded {
    color: vec4f,
    hit: Hit,
    view_t: vec3f,
    world_hit: vec3f,
    visibility: f32,
    outside: bool,
    // The surface's alpha: opacity x base colour texture alpha x vertex colour alpha.
    alpha: f32,
}

// twin: relief_render::twin::blinn_phong
fn shade(in: VsOut, front: bool) -> Shaded {
    // Derivatives first, in uniform control flow; every later sample uses them explicitly.
    let duv_dx = dpdx(in.uv);
    let duv_dy = dpdy(in.uv);
    let duv1_dx = dpdx(in.uv1);
    let duv1_dy = dpdy(in.uv1);
    let dp_dx = dpdx(in.world);
    let dp_dy = dpdy(in.world);

    // A back face (only a double-sided material's reach the fragment stage) is shaded with its
    // normal and its whole tangent frame turned over, as glTF says.
    let f = select(-1.0, 1.0, front);
    let frame = pixel_frame(in.normal * f, in.tangent.xyz * f, in.tangent.w * f);
    let n_geo = frame.on;
    let t_geo = frame.ot;
    let b_geo = frame.ob;

    let v_world = safe_normalize(U.camera_pos.xyz - in.world, n_geo);
    let v_t = vec3f(dot(v_world, t_geo), dot(v_world, b_geo), dot(v_world, n_geo));

    var hit: Hit;
    hit.uv = in.uv;
    hit.height = 1.0;
    hit.travel = 0.0;
    // UV units to world units: the world position of the hit, and the quadric in height units.
    let world_per_uv = sqrt(length(cross(dp_dx, dp_dy)) /
        max(abs(duv_dx.x * duv_dy.y - duv_dx.y * duv_dy.x), 1e-30));
    curved_leaves = false;
    if TECHNIQUE == TECHNIQUE_CURVED_RELIEF {
        let q_h = in.quadric / max(world_per_uv, 1e-30);
        curved_quadric = vec4f(q_h, 2.0 * q_h);
    }
    if TECHNIQUE != TECHNIQUE_NORMAL {
        hit = trace(in.uv, v_t, length(U.camera_pos.xyz - in.world), height_lod(duv_dx, duv_dy));
    }
    let world_hit = in.world - v_world * hit.travel * min(world_per_uv, 1e6);
    // Where the hit lies in the second UV set: the first set's shift carried over.
    var hit_uv1 = in.uv1;
    if TECHNIQUE != TECHNIQUE_NORMAL {
        hit_uv1 = in.uv1 + second_set_shift(hit.uv - in.uv, duv_dx, duv_dy, duv1_dx, duv1_dy);
    }

    var n_t = vec3f(0.0, 0.0, 1.0);
    var shininess = max(U.shininess, 0.0);
    var spec_scale = 1.0;
    if HAS_NORMAL_MAP {
        let ns = U.slots[SLOT_NORMAL];
        let raw = textureSampleGrad(normal_tex, normal_sampler, slot_uv(ns, hit.uv, hit_uv1),
            slot_delta(ns, duv_dx, duv1_dx), slot_delta(ns, duv_dy, duv1_dy)).xyz;
        let len = length(raw);
        // The slot's rotation undone (exactly raw where it is the identity).
        let q = unrotate_normal(raw);
        let lq = length(q);
        let nt = select(vec3f(0.0, 0.0, 1.0), q / lq, len > 1e-6 && lq > 1e-6);
        // The synced normal, in the orthonormal frame the lighting uses.
        let n_w = synced_normal(frame, nt);
        n_t = vec3f(dot(n_w, t_geo), dot(n_w, b_geo), dot(n_w, n_geo));
        if TOKSVIG {
            // Toksvig: a shortened average normal means spread normals; widen the lobe to match
            // and keep its energy.
            let l = clamp(len, 1e-4, 1.0);
            let ft = l / (l + shininess * (1.0 - l));
            spec_scale = (1.0 + ft * shininess) / (1.0 + shininess);
            shininess = ft * shininess;
        }
    }

    var albedo = U.albedo.rgb;
    var alpha = U.albedo.a;
    if HAS_ALBEDO_MAP {
        let bs = U.slots[SLOT_BASE_COLOR];
        let texel = textureSampleGrad(albedo_tex, base_color_sampler, slot_uv(bs, hit.uv, hit_uv1),
            slot_delta(bs, duv_dx, duv1_dx), slot_delta(bs, duv_dy, duv1_dy));
        albedo = albedo * texel.rgb;
        alpha = alpha * texel.a;
    }
    // Vertex colours multiply the base colour and its alpha.
    albedo = albedo * in.color.rgb;
    alpha = alpha * in.color.a;

    var metallic = U.metallic;
    var roughness = U.roughness;
    if SHADING == SHADING_PBR && HAS_METALLIC_ROUGHNESS_MAP {
        let ms = U.slots[SLOT_METALLIC_ROUGHNESS];
        let mr = textureSampleGrad(metallic_roughness_tex, metallic_roughness_sampler, slot_uv(ms, hit.uv, hit_uv1),
            slot_delta(ms, duv_dx, duv1_dx), slot_delta(ms, duv_dy, duv1_dy));
        roughness = roughness * mr.g;
        metallic = metallic * mr.b;
    }
    var color: vec3f;
    if SHADING == SHADING_PBR {
        color = pbr_ambient(albedo, metallic) * U.ambient.rgb;
    } else {
        color = albedo * U.ambient.rgb;
    }
    if HAS_OCCLUSION_MAP {
        // glTF: occlusion applies to indirect light only, here the ambient term.
        let os = U.slots[SLOT_OCCLUSION];
        let o = textureSampleGrad(occlusion_tex, occlusion_sampler, slot_uv(os, hit.uv, hit_uv1),
            slot_delta(os, duv_dx, duv1_dx), slot_delta(os, duv_dy, duv1_dy)).r;
        color = color * (1.0 + clamp(U.occlusion_strength, 0.0, 1.0) * (o - 1.0));
    }
    var first_visibility = 1.0;
    let count = min(U.light_count, 8u);
    for (var k = 0u; k < count; k = k + 1u) {
        let light = U.lights[k];
        var l_world: vec3f;
        var falloff = 1.0;
        if light.pos_dir.w > 0.5 {
            let d = light.pos_dir.xyz - world_hit;
            falloff = 1.0 / max(dot(d, d), 1e-8);
            l_world = safe_normalize(d, n_geo);
        } else {
            l_world = safe_normalize(light.pos_dir.xyz, n_geo);
        }
        let l_t = vec3f(dot(l_world, t_geo), dot(l_world, b_geo), dot(l_world, n_geo));
        // The polygon itself hides a light below its plane; a narrow band keeps the terminator soft.
        let facing = clamp(l_t.z * 10.0, 0.0, 1.0);
        var visibility = 1.0;
        if SELF_SHADOW {
            visibility = visibility * parallax_shadow(hit, l_t);
        }
        if HORIZON {
            visibility = visibility * horizon_shadow(hit.uv, l_t, duv_dx, duv_dy);
        }
        if k == 0u {
            first_visibility = visibility;
        }
        if SHADING == SHADING_PBR {
            // A light's colour is what a white Lambertian surface facing it reflects (as under
            // Blinn-Phong), so its irradiance is pi times the colour.
            let radiance = light.color.rgb * falloff * facing * visibility;
            color = color + PI * brdf_pbr(n_t, l_t, v_t, albedo, metallic, roughness) * radiance;
        } else {
            let diffuse = max(dot(n_t, l_t), 0.0);
            let h = safe_normalize(l_t + v_t, n_t);
            let spec = select(0.0, pow(max(dot(n_t, h), 1e-8), shininess) * spec_scale, diffuse > 0.0);
            let radiance = light.color.rgb * falloff * facing * visibility;
            color = color + (albedo * diffuse + U.specular * spec) * radiance;
        }
    }
    // Emission last: no light, shadow or occlusion changes it.
    var emissive = max(U.emissive, vec3f(0.0));
    if HAS_EMISSIVE_MAP {
        let es = U.slots[SLOT_EMISSIVE];
        emissive = emissive * textureSampleGrad(emissive_tex, emissive_sampler, slot_uv(es, hit.uv, hit_uv1),
            slot_delta(es, duv_dx, duv1_dx), slot_delta(es, duv_dy, duv1_dy)).rgb;
    }
    color = color + emissive;

    var s: Shaded;
    s.color = vec4f(clamp(color, vec3f(0.0), vec3f(1.0)), 1.0);
    s.alpha = alpha;
    s.hit = hit;
    s.view_t = v_t;
    s.world_hit = world_hit;
    s.visibility = first_visibility;
    s.outside = any(hit.uv < vec2f(0.0)) || any(hit.uv > vec2f(1.0));
    return s;
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4f {
    let s = shade(in, front);
    if (SILHOUETTE && s.outside) || (TECHNIQUE == TECHNIQUE_CURVED_RELIEF && curved_leaves) || mask_discards(s.alpha) {
        discard;
    }
    return alpha_output(s.color.rgb, s.alpha);
}

struct DepthOut {
    @location(0) color: vec4f,
    @builtin(frag_depth) depth: f32,
}

// As fs_main, and the hit's own depth goes to the depth buffer (depth offset).
@fragment
fn fs_depth(in: VsOut, @builtin(front_facing) front: bool) -> DepthOut {
    let s = shade(in, front);
    if (SILHOUETTE && s.outside) || (TECHNIQUE == TECHNIQUE_CURVED_RELIEF && curved_leaves) || mask_discards(s.alpha) {
        discard;
    }
    var out: DepthOut;
    out.color = alpha_output(s.color.rgb, s.alpha);
    let clip = U.view_proj * vec4f(s.world_hit, 1.0);
    out.depth = clamp(clip.z / max(clip.w, 1e-20), 0.0, 1.0);
    return out;
}

// The f32s as their bits: uint targets render on every adapter (GLES 3.0 cannot render f32).
struct ProbeOut {
    // hit uv, entry uv.
    @location(0) uv: vec4u,
    // tangent-space view vector, visibility of the first light.
    @location(1) view: vec4u,
}

// What the CPU twins need per pixel: the entry UV and view vector the shader saw, and its answer.
@fragment
fn fs_probe(in: VsOut, @builtin(front_facing) front: bool) -> ProbeOut {
    let s = shade(in, front);
    if mask_discards(s.alpha) {
        discard;
    }
    var out: ProbeOut;
    out.uv = bitcast<vec4u>(vec4f(s.hit.uv, in.uv));
    out.view = bitcast<vec4u>(vec4f(s.view_t, s.visibility));
    return out;
}

struct FrameOut {
    // The synced normal in world space, the pixel's sign.
    @location(0) normal: vec4u,
    // The interpolated vertex normal the fragment stage saw, 1 (covered).
    @location(1) vertex: vec4u,
}

// What the frame's twin test needs per pixel: the interpolated normal and sign, and the synced
// normal of the normal map's level 0 at the pixel's UV.
@fragment
fn fs_frame(in: VsOut, @builtin(front_facing) front: bool) -> FrameOut {
    let f = select(-1.0, 1.0, front);
    let frame = pixel_frame(in.normal * f, in.tangent.xyz * f, in.tangent.w * f);
    var nt = vec3f(0.0, 0.0, 1.0);
    if HAS_NORMAL_MAP {
        let raw = textureSampleLevel(normal_tex, normal_sampler, slot_uv(U.slots[SLOT_NORMAL], in.uv, in.uv1), 0.0).xyz;
        let q = unrotate_normal(raw);
        let lq = length(q);
        nt = select(vec3f(0.0, 0.0, 1.0), q / lq, length(raw) > 1e-6 && lq > 1e-6);
    }
    var out: FrameOut;
    out.normal = bitcast<vec4u>(vec4f(synced_normal(frame, nt), select(1.0, -1.0, in.tangent.w < 0.0)));
    out.vertex = bitcast<vec4u>(vec4f(in.normal, 1.0));
    return out;
}
