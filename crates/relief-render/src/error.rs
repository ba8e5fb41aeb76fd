//! The renderer's one error type.

/// Why the renderer could not do what was asked.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No graphics adapter was found (or none matched `WGPU_BACKEND` / `WGPU_ADAPTER_NAME`).
    #[error(
        "no graphics adapter found{detail}; on Linux without a GPU install Mesa's software \
         rasterisers (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers libvulkan1`), or use \
         llvmpipe through EGL with WGPU_BACKEND=gl"
    )]
    NoAdapter {
        /// What was looked for, e.g. ` for WGPU_BACKEND=vulkan`.
        detail: String,
    },
    /// The adapter refused to create a device.
    #[error("the adapter `{adapter}` could not create a device: {message}")]
    Device {
        /// Adapter name.
        adapter: String,
        /// The driver's message.
        message: String,
    },
    /// The device could not create a pipeline (shader compilation, limits, formats...).
    #[error("could not create the `{variant}` pipeline on `{adapter}`: {message}")]
    Pipeline {
        /// Which pipeline variant.
        variant: String,
        /// Adapter name.
        adapter: String,
        /// The validation message from wgpu.
        message: String,
    },
    /// A GPU operation failed (out of memory, validation).
    #[error("GPU error during {during}: {message}")]
    Gpu {
        /// What was being done.
        during: &'static str,
        /// The message from wgpu.
        message: String,
    },
    /// The device was lost (a driver reset, or [`wgpu::Device::destroy`]). Every later call on
    /// this renderer fails the same way at once; a new [`crate::Renderer`] is the way on.
    #[error("the device was lost during {during} ({reason})")]
    DeviceLost {
        /// What was being done.
        during: &'static str,
        /// wgpu's reason and message.
        reason: String,
    },
    /// The render size is zero or larger than the device allows.
    #[error("render size {width}x{height} is outside 1x1..={max}x{max} on this device")]
    BadSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// The device's largest texture side.
        max: u32,
    },
    /// A mesh, map or scene value is inconsistent or not finite.
    #[error("invalid {what}: {why}")]
    Invalid {
        /// What was invalid (`mesh`, `normal map`...).
        what: &'static str,
        /// Why.
        why: String,
    },
    /// Writing an image file failed.
    #[error("could not write {path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
}

impl RenderError {
    pub(crate) fn invalid(what: &'static str, why: impl Into<String>) -> Self {
        Self::Invalid { what, why: why.into() }
    }
}
