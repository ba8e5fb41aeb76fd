//! The uniform block's memory layout, mirrored from `Uniforms` in `shaders/relief.wgsl` (a test
//! below holds every member's offset to naga's layout of the WGSL).

use relief_field::Edge;

/// One light as the shader reads it.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct GpuLight {
    /// xyz: the direction towards the light (w = 0) or its position (w = 1).
    pub pos_dir: [f32; 4],
    /// rgb: linear intensity.
    pub color: [f32; 4],
}

/// Mirrors `Uniforms` in relief.wgsl, member for member (see the WGSL for what each means).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Uniforms {
    pub view_proj: [f32; 16],
    pub model: [f32; 16],
    pub normal_matrix: [f32; 16],
    pub camera_pos: [f32; 4],
    pub ambient: [f32; 4],
    pub albedo: [f32; 4],
    pub specular: [f32; 3],
    pub shininess: f32,
    pub amplitude: f32,
    pub horizon_softness: f32,
    pub handedness: f32,
    pub shadow_hardness: f32,
    pub min_steps: u32,
    pub max_steps: u32,
    pub refine_steps: u32,
    pub budget: u32,
    pub shadow_min_steps: u32,
    pub shadow_max_steps: u32,
    pub light_count: u32,
    pub edge: u32,
    pub pyramid_levels: u32,
    pub horizon_directions: u32,
    /// WGSL aligns the array below to 16 bytes; Rust needs the gap spelled out.
    pub _pad: [u32; 2],
    pub pyramid_rows: [[u32; 4]; 4],
    pub lights: [GpuLight; 8],
    pub fade: [f32; 2],
    pub mip_steps: u32,
    pub horizon_encoding: u32,
    pub slots: [GpuSlot; 5],
    pub normal_rotation: [f32; 4],
    pub alpha_cutoff: f32,
    /// WGSL aligns the vec3 below to 16 bytes.
    pub _pad_tail: [f32; 3],
    pub emissive: [f32; 3],
    pub metallic: f32,
    pub roughness: f32,
    pub occlusion_strength: f32,
    /// The WGSL struct's size rounds up to its 16-byte alignment.
    pub _pad_end: [u32; 2],
}

/// One texture slot as the shader reads it: the rows of its UV transform (relief's `v` up) and,
/// in `u[3]`, its UV set.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct GpuSlot {
    pub u: [f32; 4],
    pub v: [f32; 4],
}

impl GpuSlot {
    pub(crate) fn of(s: &crate::material::TextureSlot) -> Self {
        let m = s.transform.m;
        Self { u: [m[0][0], m[0][1], m[0][2], s.uv_set as f32], v: [m[1][0], m[1][1], m[1][2], 0.0] }
    }
}

/// The shader's number for an edge rule (its `EDGE_*` constants).
pub(crate) fn edge_index(edge: Edge) -> u32 {
    match edge {
        Edge::Clamp => 0,
        Edge::Wrap => 1,
        Edge::Mirror => 2,
    }
}

#[cfg(test)]
mod tests {
    use std::mem::{offset_of, size_of};

    use super::{GpuLight, GpuSlot, Uniforms, edge_index};
    use relief_field::Edge;

    /// naga's layout of the WGSL struct `name`: `(member, offset)` and the struct's size.
    fn wgsl_layout(name: &str) -> (Vec<(String, usize)>, usize) {
        let module = naga::front::wgsl::parse_str(crate::SHADER_SOURCE).expect("the shader parses");
        let ty = module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("no struct {name}"));
        let naga::TypeInner::Struct { members, span } = &ty.1.inner else { panic!("{name} is not a struct") };
        (members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize)).collect(), *span as usize)
    }

    #[test]
    fn the_uniform_block_matches_the_wgsl_member_for_member() {
        let rust = [
            ("view_proj", offset_of!(Uniforms, view_proj)),
            ("model", offset_of!(Uniforms, model)),
            ("normal_matrix", offset_of!(Uniforms, normal_matrix)),
            ("camera_pos", offset_of!(Uniforms, camera_pos)),
            ("ambient", offset_of!(Uniforms, ambient)),
            ("albedo", offset_of!(Uniforms, albedo)),
            ("specular", offset_of!(Uniforms, specular)),
            ("shininess", offset_of!(Uniforms, shininess)),
            ("amplitude", offset_of!(Uniforms, amplitude)),
            ("horizon_softness", offset_of!(Uniforms, horizon_softness)),
            ("handedness", offset_of!(Uniforms, handedness)),
            ("shadow_hardness", offset_of!(Uniforms, shadow_hardness)),
            ("min_steps", offset_of!(Uniforms, min_steps)),
            ("max_steps", offset_of!(Uniforms, max_steps)),
            ("refine_steps", offset_of!(Uniforms, refine_steps)),
            ("budget", offset_of!(Uniforms, budget)),
            ("shadow_min_steps", offset_of!(Uniforms, shadow_min_steps)),
            ("shadow_max_steps", offset_of!(Uniforms, shadow_max_steps)),
            ("light_count", offset_of!(Uniforms, light_count)),
            ("edge", offset_of!(Uniforms, edge)),
            ("pyramid_levels", offset_of!(Uniforms, pyramid_levels)),
            ("horizon_directions", offset_of!(Uniforms, horizon_directions)),
            ("pyramid_rows", offset_of!(Uniforms, pyramid_rows)),
            ("lights", offset_of!(Uniforms, lights)),
            ("fade", offset_of!(Uniforms, fade)),
            ("mip_steps", offset_of!(Uniforms, mip_steps)),
            ("horizon_encoding", offset_of!(Uniforms, horizon_encoding)),
            ("slots", offset_of!(Uniforms, slots)),
            ("normal_rotation", offset_of!(Uniforms, normal_rotation)),
            ("alpha_cutoff", offset_of!(Uniforms, alpha_cutoff)),
            ("emissive", offset_of!(Uniforms, emissive)),
            ("metallic", offset_of!(Uniforms, metallic)),
            ("roughness", offset_of!(Uniforms, roughness)),
            ("occlusion_strength", offset_of!(Uniforms, occlusion_strength)),
        ];
        let (wgsl, span) = wgsl_layout("Uniforms");
        let rust: Vec<(String, usize)> = rust.iter().map(|(n, o)| ((*n).to_string(), *o)).collect();
        assert_eq!(wgsl, rust);
        assert_eq!(span, size_of::<Uniforms>());
        let (light, span) = wgsl_layout("Light");
        assert_eq!(light, [("pos_dir".to_string(), offset_of!(GpuLight, pos_dir)), ("color".to_string(), offset_of!(GpuLight, color))]);
        assert_eq!(span, size_of::<GpuLight>());
        let (slot, span) = wgsl_layout("TexSlot");
        assert_eq!(slot, [("u".to_string(), offset_of!(GpuSlot, u)), ("v".to_string(), offset_of!(GpuSlot, v))]);
        assert_eq!(span, size_of::<GpuSlot>());
    }

    #[test]
    fn shading_numbers_are_the_shaders_constants() {
        let module = naga::front::wgsl::parse_str(crate::SHADER_SOURCE).expect("the shader parses");
        for (name, shading) in [("SHADING_BLINN_PHONG", crate::Shading::BlinnPhong), ("SHADING_PBR", crate::Shading::Pbr)] {
            let (_, c) = module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("no const {name}"));
            let naga::Expression::Literal(naga::Literal::U32(v)) = module.global_expressions[c.init] else { panic!("{name} is not a u32 literal") };
            assert_eq!(v, shading.shader_constant(), "{name}");
        }
    }

    #[test]
    fn edge_numbers_are_the_shaders_constants() {
        let module = naga::front::wgsl::parse_str(crate::SHADER_SOURCE).expect("the shader parses");
        for (name, edge) in [("EDGE_CLAMP", Edge::Clamp), ("EDGE_WRAP", Edge::Wrap), ("EDGE_MIRROR", Edge::Mirror)] {
            let (_, c) = module.constants.iter().find(|(_, c)| c.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("no const {name}"));
            let naga::Expression::Literal(naga::Literal::U32(v)) = module.global_expressions[c.init] else { panic!("{name} is not a u32 literal") };
            assert_eq!(v, edge_index(edge), "{name}");
        }
    }
}
