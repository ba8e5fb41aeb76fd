//! The uniform block's memory layout, mirrored from `Uniforms` in `shaders/relief.wgsl`.

/// One light as the shader reads it.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct GpuLight {
    pub pos_dir: [f32; 4],
    pub color: [f32; 4],
}

/// Mirrors `Uniforms` in relief.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Uniforms {
    pub view_proj: [f32; 16],
    pub model: [f32; 16],
    pub normal_matrix: [f32; 16],
    pub camera_pos: [f32; 4],
    pub ambient: [f32; 4],
    pub albedo: [f32; 4],
    pub specular: [f32; 4],
    pub relief: [f32; 4],
    pub steps: [u32; 4],
    pub shadow: [u32; 4],
    pub info: [u32; 4],
    pub pyramid_rows: [[u32; 4]; 4],
    pub lights: [GpuLight; 8],
}
