//! GPU timestamps around the scene pass, and what a frame cost.

use crate::gpu::Renderer;
use crate::RenderError;

/// What one frame of [`Renderer::render_to_view`] cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTime {
    /// CPU time to record the frame (uniforms, bind groups, pipeline look-up, commands), ms;
    /// the first frame of a feature set also pays for compiling its pipeline.
    pub cpu_ms: f64,
    /// Wall time from submit until the GPU finished, ms: the GPU's cost plus scheduling.
    pub wait_ms: f64,
    /// The scene pass alone as the GPU's timestamps measured it, ms, where the adapter has
    /// timestamp queries and [`crate::RendererOptions::timestamps`] asked for them.
    pub gpu_ms: Option<f64>,
}

/// Two timestamps, at the beginning and the end of the scene pass, with the buffers that carry
/// them back to the CPU.
pub(crate) struct Timestamps {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
}

impl Timestamps {
    /// The query set and buffers, where the renderer uses timestamps.
    pub(crate) fn new(r: &Renderer) -> Option<Self> {
        if !r.timestamps {
            return None;
        }
        let queries = r.device.create_query_set(&wgpu::QuerySetDescriptor { label: Some("frame timestamps"), ty: wgpu::QueryType::Timestamp, count: 2 });
        let usage = [wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ];
        let [resolve, read] = usage.map(|usage| {
            r.device.create_buffer(&wgpu::BufferDescriptor { label: Some("frame timestamps"), size: 16, usage, mapped_at_creation: false })
        });
        Some(Self { queries, resolve, read })
    }

    /// The scene pass's timestamp writes.
    pub(crate) fn pass_writes(&self) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(0),
            end_of_pass_write_index: Some(1),
        }
    }

    /// Records the copy of the two timestamps into the mappable buffer (after the pass).
    pub(crate) fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.queries, 0..2, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.read, 0, 16);
    }

    /// Waits for the submitted frame (the outer error) and reads the pass's GPU time in ms (the
    /// inner error, when the read-back cannot be mapped).
    pub(crate) fn read_ms(&self, r: &Renderer, during: &'static str) -> Result<Result<f64, RenderError>, RenderError> {
        let slice = self.read.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        r.wait(during)?;
        Ok(slice.get_mapped_range().map_err(|e| RenderError::Gpu { during, message: e.to_string() }).map(|v| {
            let t: &[u64] = bytemuck::cast_slice(&v);
            t[1].saturating_sub(t[0]) as f64 * f64::from(r.timestamp_period) * 1e-6
        }))
    }
}
