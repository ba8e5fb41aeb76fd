//! Adapter choice and device creation.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::RenderError;
use crate::pipeline::PipelineKey;
use crate::resources::Resources;

/// The longest the renderer waits for the GPU to finish a frame or a read-back before it gives
/// up with [`RenderError::Gpu`]: far beyond any frame on a software rasteriser, short enough that
/// a device that stopped answering is an error, not a hang.
pub const GPU_WAIT: std::time::Duration = std::time::Duration::from_secs(60);

/// How to pick the adapter. The defaults follow the environment: `WGPU_BACKEND` and
/// `WGPU_ADAPTER_NAME`.
#[derive(Debug, Clone, Default)]
pub struct RendererOptions {
    /// Backends to consider. `None` reads `WGPU_BACKEND` (e.g. `vulkan`, `gl`), else all.
    pub backends: Option<wgpu::Backends>,
    /// A case-insensitive substring of the adapter name. `None` reads `WGPU_ADAPTER_NAME`.
    pub adapter_name: Option<String>,
    /// Ask for GPU timestamp queries when the adapter has them (used by the timing bench).
    pub timestamps: bool,
    /// Device limits to ask for instead of the adapter's own (all of them). Lower limits model
    /// a smaller device; [`Renderer::new`] then fails cleanly if the pipelines do not fit.
    pub limits: Option<wgpu::Limits>,
}

/// What rendered: the adapter's name, backend, kind and driver.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterSummary {
    /// The adapter's name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub name: String,
    /// `Vulkan`, `Gl`, `Metal`, `Dx12`.
    pub backend: String,
    /// `DiscreteGpu`, `IntegratedGpu`, `Cpu`...
    pub device_type: String,
    /// The driver's name and version, where the backend reports them.
    pub driver: String,
}

impl AdapterSummary {
    fn from_info(info: &wgpu::AdapterInfo) -> Self {
        let driver = [info.driver.as_str(), info.driver_info.as_str()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(" ");
        Self {
            name: info.name.clone(),
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver,
        }
    }

    /// One line: `name (backend, type, driver)`.
    #[must_use]
    pub fn summary(&self) -> String {
        if self.driver.is_empty() {
            format!("{} ({}, {})", self.name, self.backend, self.device_type)
        } else {
            format!("{} ({}, {}, {})", self.name, self.backend, self.device_type, self.driver)
        }
    }

    /// A short tag safe in file names, e.g. `vulkan-llvmpipe`.
    #[must_use]
    pub fn file_tag(&self) -> String {
        let word: String = self
            .name
            .split_whitespace()
            .next()
            .unwrap_or("adapter")
            .chars()
            .filter(|c| c.is_ascii_alphanumeric())
            .collect();
        format!("{}-{}", self.backend.to_lowercase(), word.to_lowercase())
    }

    /// True for Mesa's software rasterisers and other CPU adapters, whose absolute timings mean
    /// little.
    #[must_use]
    pub fn is_software(&self) -> bool {
        self.device_type == "Cpu" || self.name.to_lowercase().contains("llvmpipe")
    }
}

/// The renderer: one device, a pipeline cache, and the shared shader module. It draws offscreen
/// ([`Renderer::render`]) or into a texture view the caller owns, such as a window's swapchain
/// ([`Renderer::for_surface`], [`Renderer::render_to_view`]).
///
/// A lost device (a driver reset, or [`wgpu::Device::destroy`]) is noticed through wgpu's
/// device-lost callback: from then on every call returns [`RenderError::DeviceLost`] at once,
/// instead of waiting on a device that will never answer.
pub struct Renderer {
    pub(crate) adapter: wgpu::Adapter,
    pub(crate) lost: Arc<Mutex<Option<String>>>,
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    pub(crate) info: AdapterSummary,
    pub(crate) max_size: u32,
    pub(crate) timestamps: bool,
    pub(crate) timestamp_period: f32,
    pub(crate) res: Resources,
    /// Keyed by the colour target's format too: a window's swapchain format differs from the
    /// offscreen one.
    pub(crate) pipelines: Mutex<HashMap<(PipelineKey, wgpu::TextureFormat), wgpu::RenderPipeline>>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer").field("adapter", &self.info.summary()).finish_non_exhaustive()
    }
}

fn backend_rank(b: wgpu::Backend) -> u32 {
    match b {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        wgpu::Backend::Gl => 1,
        _ => 2,
    }
}

fn type_rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

impl Renderer {
    /// Picks an adapter (see [`RendererOptions`]), creates a device and prepares the shared
    /// resources.
    ///
    /// Real GPUs are preferred over software ones, and Vulkan/Metal/DX12 over GL.
    ///
    /// # Errors
    /// [`RenderError::NoAdapter`] when no adapter exists or none matches; its message says which
    /// packages to install. [`RenderError::Device`] when the adapter refuses a device.
    pub fn new(options: &RendererOptions) -> Result<Self, RenderError> {
        pollster::block_on(Self::new_async(options))
    }

    /// The instance descriptor [`Renderer::new`] uses: the backends of `options` (else
    /// `WGPU_BACKEND`, else all) and wgpu's other environment settings. A window adds its display
    /// handle (`with_display_handle`, which GL needs to present) before creating the instance it
    /// shares between its surface and [`Renderer::for_surface`].
    #[must_use]
    pub fn instance_descriptor(options: &RendererOptions) -> wgpu::InstanceDescriptor {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = Self::backends(options);
        desc
    }

    fn backends(options: &RendererOptions) -> wgpu::Backends {
        options.backends.or_else(wgpu::Backends::from_env).unwrap_or(wgpu::Backends::all())
    }

    /// Like [`Renderer::new`], but on an adapter that can present to `surface`, created from the
    /// same `instance` (see [`Renderer::instance_descriptor`]). Configure the surface with
    /// [`Renderer::adapter`] and [`Renderer::device`], and draw with [`Renderer::render_to_view`].
    ///
    /// # Errors
    /// As [`Renderer::new`]; [`RenderError::NoAdapter`] also when no adapter can present to the
    /// surface.
    pub fn for_surface(instance: &wgpu::Instance, surface: &wgpu::Surface<'_>, options: &RendererOptions) -> Result<Self, RenderError> {
        pollster::block_on(Self::on_instance(instance, Some(surface), options))
    }

    async fn new_async(options: &RendererOptions) -> Result<Self, RenderError> {
        let instance = wgpu::Instance::new(Self::instance_descriptor(options));
        Self::on_instance(&instance, None, options).await
    }

    async fn on_instance(
        instance: &wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
        options: &RendererOptions,
    ) -> Result<Self, RenderError> {
        let backends = Self::backends(options);
        let wanted = options
            .adapter_name
            .clone()
            .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
            .filter(|s| !s.is_empty());
        let mut adapters = instance.enumerate_adapters(backends).await;
        if let Some(w) = &wanted {
            let w = w.to_lowercase();
            adapters.retain(|a| a.get_info().name.to_lowercase().contains(&w));
        }
        if let Some(s) = surface {
            adapters.retain(|a| a.is_surface_supported(s));
        }
        adapters.sort_by_key(|a| {
            let i = a.get_info();
            (type_rank(i.device_type), backend_rank(i.backend))
        });
        let Some(adapter) = adapters.into_iter().next() else {
            let mut detail = String::new();
            if let Ok(b) = std::env::var("WGPU_BACKEND") {
                detail += &format!(" for WGPU_BACKEND={b}");
            }
            if let Some(w) = &wanted {
                detail += &format!(" matching adapter name `{w}`");
            }
            if surface.is_some() {
                detail += " that can present to this window";
            }
            return Err(RenderError::NoAdapter { detail });
        };
        let info = AdapterSummary::from_info(&adapter.get_info());
        let timestamps = options.timestamps && adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let limits = options.limits.clone().unwrap_or_else(|| adapter.limits());
        let mut required_features = wgpu::Features::empty();
        if timestamps {
            required_features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        // 16-bit unorm horizon maps, where the adapter has them (HorizonFormat::Unorm16).
        required_features |= adapter.features() & wgpu::Features::TEXTURE_FORMAT_16BIT_NORM;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("relief-render"),
                required_features,
                required_limits: limits.clone(),
                ..Default::default()
            })
            .await
            .map_err(|e| RenderError::Device { adapter: info.name.clone(), message: e.to_string() })?;
        // An uncaptured error must not abort the process: every operation that can fail runs in
        // an error scope, and this handler only keeps stray ones from panicking.
        device.on_uncaptured_error(std::sync::Arc::new(|e: wgpu::Error| {
            eprintln!("relief-render: uncaptured wgpu error: {e}");
        }));
        // A lost device never answers again: remember it, so that every later call fails at once.
        let lost = Arc::new(Mutex::new(None));
        let flag = Arc::clone(&lost);
        device.set_device_lost_callback(move |reason, message| {
            let why = match reason {
                wgpu::DeviceLostReason::Destroyed => "destroyed".to_string(),
                wgpu::DeviceLostReason::Unknown => "lost by the driver".to_string(),
            };
            let text = if message.is_empty() { why } else { format!("{why}: {message}") };
            *flag.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(text);
        });
        // The shared layout and shader module: a device too small for them fails here, with the
        // validation message, rather than at the first draw.
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let val = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let res = Resources::new(&device, &queue);
        let err = pollster::block_on(val.pop()).or(pollster::block_on(oom.pop()));
        if let Some(e) = err {
            return Err(RenderError::Pipeline {
                variant: "shared layout and shader module".into(),
                adapter: info.name.clone(),
                message: e.to_string(),
            });
        }
        let timestamp_period = queue.get_timestamp_period();
        Ok(Self {
            adapter,
            lost,
            max_size: limits.max_texture_dimension_2d,
            device,
            queue,
            info,
            timestamps,
            timestamp_period,
            res,
            pipelines: Mutex::new(HashMap::new()),
        })
    }

    /// Which adapter renders.
    #[must_use]
    pub fn adapter_info(&self) -> &AdapterSummary {
        &self.info
    }

    /// The largest render width and height this device accepts.
    #[must_use]
    pub fn max_render_size(&self) -> u32 {
        self.max_size
    }

    /// Whether GPU timestamp queries are in use ([`RendererOptions::timestamps`] and the
    /// adapter supports them).
    #[must_use]
    pub fn has_timestamps(&self) -> bool {
        self.timestamps
    }

    /// The wgpu device, for callers that add their own passes.
    #[must_use]
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The adapter the device came from (for a surface's capabilities).
    #[must_use]
    pub fn adapter(&self) -> &wgpu::Adapter {
        &self.adapter
    }

    /// The device's queue, for callers that submit their own work.
    #[must_use]
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// Why the device was lost, once it has been (see [`Renderer`]); `None` while it works.
    #[must_use]
    pub fn lost_reason(&self) -> Option<String> {
        self.lost.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone()
    }

    /// `Err` at once when the device is lost, so that no call waits on it.
    pub(crate) fn check_alive(&self, during: &'static str) -> Result<(), RenderError> {
        // A non-blocking poll lets wgpu notice a destroyed or lost device and call back now.
        let _ = self.device.poll(wgpu::PollType::Poll);
        match self.lost_reason() {
            Some(reason) => Err(RenderError::DeviceLost { during, reason }),
            None => Ok(()),
        }
    }

    pub(crate) fn check_size(&self, width: u32, height: u32) -> Result<(), RenderError> {
        if width == 0 || height == 0 || width > self.max_size || height > self.max_size {
            return Err(RenderError::BadSize { width, height, max: self.max_size });
        }
        Ok(())
    }

    /// Runs `f` inside validation and out-of-memory error scopes and turns a captured error into
    /// a [`RenderError::Gpu`].
    pub(crate) fn scoped<T>(&self, during: &'static str, f: impl FnOnce() -> T) -> Result<T, RenderError> {
        self.check_alive(during)?;
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let val = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        let e1 = pollster::block_on(val.pop());
        let e2 = pollster::block_on(oom.pop());
        // A device lost meanwhile reports no scoped error: its work just never happens.
        self.check_alive(during)?;
        match e1.or(e2) {
            Some(e) => Err(RenderError::Gpu { during, message: e.to_string() }),
            None => Ok(out),
        }
    }

    /// Waits for the submitted work, at most [`GPU_WAIT`]: a device that stops answering (lost,
    /// hung) gives an error instead of a hang.
    pub(crate) fn wait(&self, during: &'static str) -> Result<(), RenderError> {
        self.check_alive(during)?;
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(GPU_WAIT) })
            .map_err(|e| RenderError::Gpu { during, message: e.to_string() })?;
        self.check_alive(during)
    }
}
