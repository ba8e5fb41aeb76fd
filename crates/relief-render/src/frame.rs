//! Frames drawn into a caller's view (a window's swapchain) and frames timed offscreen.

use crate::gpu::Renderer;
use crate::pipeline::Pass;
use crate::resources::{COLOR_FORMAT, render_target};
use crate::scene::Scene;
use crate::timing::{FrameTime, Timestamps};
use crate::RenderError;

impl Renderer {
    /// Draws the scene into `target`, a `width x height` view of `format` that the caller owns,
    /// typically a window's swapchain image, then runs `after` on the same command encoder (an
    /// overlay pass, say), submits, and waits for the GPU, so that the returned [`FrameTime`]
    /// is the frame's whole cost.
    ///
    /// The picture equals [`Renderer::render`]'s when `format` is an sRGB format
    /// (`Bgra8UnormSrgb`, `Rgba8UnormSrgb`): the shader writes linear colour and the target
    /// encodes it, as the offscreen target does. A swapchain without an sRGB format can still be
    /// drawn through an sRGB *view* of it (the surface configuration's `view_formats`).
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn render_to_view(
        &self,
        scene: &Scene,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
        after: impl FnOnce(&mut wgpu::CommandEncoder),
    ) -> Result<FrameTime, RenderError> {
        self.check_size(width, height)?;
        let start = std::time::Instant::now();
        let stamps = Timestamps::new(self);
        let submitted = self.scoped("render", || -> Result<std::time::Instant, RenderError> {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            self.encode_scene(&mut encoder, scene, Pass::Color, format, &[target], width, height, stamps.as_ref())?;
            if let Some(s) = &stamps {
                s.resolve(&mut encoder);
            }
            after(&mut encoder);
            let submitted = std::time::Instant::now();
            self.queue.submit([encoder.finish()]);
            Ok(submitted)
        })??;
        let gpu_ms = match &stamps {
            // A read-back that cannot be mapped leaves the frame untimed, not failed.
            Some(s) => s.read_ms(self, "frame timing")?.ok(),
            None => {
                self.wait("waiting for the frame")?;
                None
            }
        };
        let done = std::time::Instant::now();
        Ok(FrameTime {
            cpu_ms: (submitted - start).as_secs_f64() * 1e3,
            wait_ms: (done - submitted).as_secs_f64() * 1e3,
            gpu_ms,
        })
    }

    /// Renders `frames` frames of the scene at `width x height` and returns the median frame time
    /// in milliseconds, measured by GPU timestamps when [`Renderer::has_timestamps`], else by the
    /// wall clock around submit and wait.
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn time_frames(&self, scene: &Scene, width: u32, height: u32, frames: u32) -> Result<f64, RenderError> {
        self.check_alive("timing")?;
        self.check_size(width, height)?;
        let target = render_target(&self.device, COLOR_FORMAT, width, height);
        let view = target.create_view(&Default::default());
        let mut times = Vec::new();
        for _ in 0..frames.max(1) {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            if let Some(s) = Timestamps::new(self) {
                self.encode_scene(&mut encoder, scene, Pass::Color, COLOR_FORMAT, &[&view], width, height, Some(&s))?;
                s.resolve(&mut encoder);
                self.queue.submit([encoder.finish()]);
                times.push(s.read_ms(self, "timing")??);
            } else {
                self.encode_scene(&mut encoder, scene, Pass::Color, COLOR_FORMAT, &[&view], width, height, None)?;
                let start = std::time::Instant::now();
                self.queue.submit([encoder.finish()]);
                self.wait("timing")?;
                times.push(start.elapsed().as_secs_f64() * 1e3);
            }
        }
        times.sort_by(f64::total_cmp);
        Ok(times[times.len() / 2])
    }
}
