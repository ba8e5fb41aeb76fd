//! The renderer's one error type.
//!
//! A message never repeats the text of its own [`std::error::Error::source`]: a program that
//! prints the chain prints each cause once.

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
    #[error("could not write {}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why: the operating system's error, or the encoder's wrapped in one.
        #[source]
        source: std::io::Error,
    },
    /// A glTF file could not be loaded as a mesh.
    #[cfg(feature = "io")]
    #[error("cannot load a glTF mesh")]
    Gltf {
        /// The file.
        path: PathBuf,
        /// Why (relief-io's error, which names the file).
        #[source]
        source: relief_io::gltf::GltfError,
    },
}

use std::path::PathBuf;

impl RenderError {
    pub(crate) fn invalid(what: &'static str, why: impl Into<String>) -> Self {
        Self::Invalid { what, why: why.into() }
    }
}

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use super::RenderError;

    /// One value of every variant.
    fn every_variant() -> Vec<RenderError> {
        vec![
            RenderError::NoAdapter { detail: " for WGPU_BACKEND=vulkan".into() },
            RenderError::Device { adapter: "llvmpipe".into(), message: "limits".into() },
            RenderError::Pipeline { variant: "pom".into(), adapter: "llvmpipe".into(), message: "too many textures".into() },
            RenderError::Gpu { during: "render", message: "out of memory".into() },
            RenderError::DeviceLost { during: "render", reason: "destroyed".into() },
            RenderError::BadSize { width: 0, height: 1, max: 8192 },
            RenderError::invalid("mesh", "no triangles"),
            RenderError::Write {
                path: "out/a.png".into(),
                source: std::io::Error::new(std::io::ErrorKind::PermissionDenied, "permission denied (os error 13)"),
            },
            #[cfg(feature = "io")]
            RenderError::Gltf {
                path: "rock.glb".into(),
                source: relief_io::gltf::GltfError::NoMesh { path: "rock.glb".into() },
            },
        ]
    }

    #[test]
    fn no_message_repeats_its_source() {
        let all = every_variant();
        assert!(all.iter().any(|e| e.source().is_some()), "the check below must see a source");
        for e in &all {
            let own = e.to_string();
            assert!(!own.is_empty());
            if let Some(source) = e.source() {
                let cause = source.to_string();
                assert!(!own.contains(&cause), "`{own}` repeats its source `{cause}`");
            }
        }
    }

    #[test]
    fn errors_cross_threads() {
        fn send_sync<T: Send + Sync + 'static>() {}
        send_sync::<RenderError>();
    }
}
