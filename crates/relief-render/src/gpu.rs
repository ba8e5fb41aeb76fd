//! Adapter choice and device creation.

use std::collections::HashMap;
use std::sync::Mutex;

use crate::RenderError;
use crate::render::Resources;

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

/// The headless renderer: one device, a pipeline cache, and the shared shader module.
pub struct Renderer {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    pub(crate) info: AdapterSummary,
    pub(crate) max_size: u32,
    pub(crate) timestamps: bool,
    pub(crate) timestamp_period: f32,
    pub(crate) res: Resources,
    pub(crate) pipelines: Mutex<HashMap<crate::pipeline::PipelineKey, wgpu::RenderPipeline>>,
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

    async fn new_async(options: &RendererOptions) -> Result<Self, RenderError> {
        let backends = options
            .backends
            .or_else(wgpu::Backends::from_env)
            .unwrap_or(wgpu::Backends::all());
        let wanted = options
            .adapter_name
            .clone()
            .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
            .filter(|s| !s.is_empty());
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let mut adapters = instance.enumerate_adapters(backends).await;
        if let Some(w) = &wanted {
            let w = w.to_lowercase();
            adapters.retain(|a| a.get_info().name.to_lowercase().contains(&w));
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
            return Err(RenderError::NoAdapter { detail });
        };
        let info = AdapterSummary::from_info(&adapter.get_info());
        let timestamps = options.timestamps && adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let limits = options.limits.clone().unwrap_or_else(|| adapter.limits());
        let mut required_features = wgpu::Features::empty();
        if timestamps {
            required_features |= wgpu::Features::TIMESTAMP_QUERY;
        }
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

    pub(crate) fn check_size(&self, width: u32, height: u32) -> Result<(), RenderError> {
        if width == 0 || height == 0 || width > self.max_size || height > self.max_size {
            return Err(RenderError::BadSize { width, height, max: self.max_size });
        }
        Ok(())
    }

    /// Runs `f` inside validation and out-of-memory error scopes and turns a captured error into
    /// a [`RenderError::Gpu`].
    pub(crate) fn scoped<T>(&self, during: &'static str, f: impl FnOnce() -> T) -> Result<T, RenderError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let val = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        let e1 = pollster::block_on(val.pop());
        let e2 = pollster::block_on(oom.pop());
        match e1.or(e2) {
            Some(e) => Err(RenderError::Gpu { during, message: e.to_string() }),
            None => Ok(out),
        }
    }
}
