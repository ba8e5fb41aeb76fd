//! The window: winit events in, frames out.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Mat4;
use relief_render::{FrameTime, GpuMaterial, GpuMesh, Renderer};
use relief_scene::Scene;
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoopProxy};
use winit::window::{Window, WindowId};

use crate::overlay::Overlay;
use crate::state::{Action, Effect, ViewState};
use crate::worker::{Baker, Update};
use crate::{ViewError, ViewOptions};

/// Radians of orbit per pixel dragged.
const ORBIT_PER_PIXEL: f32 = 0.01;
/// Degrees the light moves per pixel dragged.
const LIGHT_PER_PIXEL: f32 = 0.4;
/// How often the title bar and a continuously redrawn status line change.
const TEXT_PERIOD: Duration = Duration::from_millis(250);

struct Gpu {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    renderer: Renderer,
    config: wgpu::SurfaceConfiguration,
    view_format: wgpu::TextureFormat,
    overlay: Overlay,
}

pub(crate) struct App {
    options: ViewOptions,
    state: ViewState,
    proxy: EventLoopProxy<Update>,
    baker: Option<Baker>,
    gpu: Option<Gpu>,
    meshes: Vec<(GpuMesh, Mat4)>,
    material: Option<GpuMaterial>,
    /// A model's materials, one per glTF material, and which one each mesh is drawn with
    /// (empty for a scene: every mesh with `material`).
    part_materials: Vec<GpuMaterial>,
    of_mesh: Vec<usize>,
    /// The settings the uploaded material shows, and their request number.
    shown: Option<(u64, Scene)>,
    requested: u64,
    announced: u64,
    baking: Option<String>,
    frame: Option<FrameTime>,
    frame_ms: Option<f64>,
    text_at: Instant,
    status: Option<String>,
    drag: Option<MouseButton>,
    /// The size of the last frame presented, to say when a resize reached the screen.
    presented: Option<(u32, u32)>,
    cursor: Option<PhysicalPosition<f64>>,
    pub(crate) error: Option<ViewError>,
}

impl App {
    pub(crate) fn new(options: ViewOptions, proxy: EventLoopProxy<Update>) -> Self {
        let state = ViewState::new(options.scene.clone());
        Self {
            options,
            state,
            proxy,
            baker: None,
            gpu: None,
            meshes: Vec::new(),
            material: None,
            part_materials: Vec::new(),
            of_mesh: Vec::new(),
            shown: None,
            requested: 0,
            announced: 0,
            baking: None,
            frame: None,
            frame_ms: None,
            text_at: Instant::now() - TEXT_PERIOD,
            status: None,
            drag: None,
            presented: None,
            cursor: None,
            error: None,
        }
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: ViewError) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<(), ViewError> {
        let (w, h) = self.options.size.unwrap_or(self.options.scene.size);
        let attributes = Window::default_attributes()
            .with_title(format!("relief view: {}", self.options.title))
            .with_inner_size(PhysicalSize::new(w.max(1), h.max(1)));
        let window = Arc::new(event_loop.create_window(attributes).map_err(|e| ViewError::Window(e.to_string()))?);
        let desc = Renderer::instance_descriptor(&self.options.renderer).with_display_handle(Box::new(event_loop.owned_display_handle()));
        let instance = wgpu::Instance::new(desc);
        let surface = instance.create_surface(Arc::clone(&window)).map_err(|e| ViewError::Surface(e.to_string()))?;
        let renderer = Renderer::for_surface(&instance, &surface, &self.options.renderer)?;
        let caps = surface.get_capabilities(renderer.adapter());
        // Draw through an sRGB view, as the offscreen path does, so both give the same picture.
        use wgpu::TextureFormat::{Bgra8Unorm, Bgra8UnormSrgb, Rgba8Unorm, Rgba8UnormSrgb};
        let format = [Bgra8UnormSrgb, Rgba8UnormSrgb, Bgra8Unorm, Rgba8Unorm]
            .into_iter()
            .find(|f| caps.formats.contains(f))
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| ViewError::Surface(format!("{} offers no format for this window", renderer.adapter_info().name)))?;
        let view_format = format.add_srgb_suffix();
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.width,
            height: size.height,
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: if view_format == format { Vec::new() } else { vec![view_format] },
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        if size.width > 0 && size.height > 0 {
            surface.configure(renderer.device(), &config);
        }
        let overlay = Overlay::new(renderer.device(), view_format);
        if self.options.echo {
            println!("relief view: opened {}x{} on {}", size.width, size.height, renderer.adapter_info().summary());
        }
        self.gpu = Some(Gpu { window, surface, renderer, config, view_format, overlay });
        let proxy = self.proxy.clone();
        let baker = Baker::spawn_for(self.options.cache.clone(), self.options.model.clone(), move |u| {
            // Fails only once the event loop is gone; the update is then moot.
            let _ = proxy.send_event(u);
        });
        self.baker = Some(baker);
        self.rebuild();
        Ok(())
    }

    fn rebuild(&mut self) {
        self.requested += 1;
        self.baking = Some(String::new());
        if let Some(b) = &self.baker {
            b.request(self.requested, self.state.scene.clone());
        }
    }

    fn redraw(&self) {
        if let Some(g) = &self.gpu {
            g.window.request_redraw();
        }
    }

    fn act(&mut self, event_loop: &ActiveEventLoop, action: Action) {
        match self.state.apply(action) {
            Effect::Nothing => {}
            Effect::Redraw => self.redraw(),
            Effect::Rebuild => {
                self.rebuild();
                self.redraw();
            }
            Effect::Screenshot => self.screenshot(),
            Effect::Quit => event_loop.exit(),
        }
    }

    fn scene(&self) -> relief_render::Scene {
        let mut scene = relief_render::Scene::new(self.state.camera(), self.state.lights());
        if let Some(m) = &self.material {
            for (i, (mesh, transform)) in self.meshes.iter().enumerate() {
                let material = self.of_mesh.get(i).and_then(|&k| self.part_materials.get(k)).unwrap_or(m);
                scene.add(mesh.clone(), material.clone(), *transform);
            }
        }
        scene
    }

    fn screenshot(&mut self) {
        let Some(g) = &self.gpu else { return };
        let (w, h) = (g.config.width, g.config.height);
        if w == 0 || h == 0 {
            return;
        }
        let dir = &self.options.screenshots;
        let path: PathBuf = (1..10_000)
            .map(|n| dir.join(format!("relief-view-{n:03}.png")))
            .find(|p| !p.exists())
            .unwrap_or_else(|| dir.join("relief-view.png"));
        let saved = g.renderer.render(&self.scene(), w, h).and_then(|img| img.write_png(&path));
        match saved {
            Ok(()) => {
                println!("relief view: saved {} ({w}x{h}, {})", path.display(), self.state.technique_line());
                self.state.notice = Some(format!("saved {}", path.display()));
            }
            Err(e) => self.state.notice = Some(format!("screenshot failed: {e}")),
        }
        self.redraw();
    }

    fn on_update(&mut self, event_loop: &ActiveEventLoop, update: Update) {
        match update {
            Update::Baking { generation, what } => {
                if generation == self.requested {
                    self.baking = Some(what);
                    self.redraw();
                }
            }
            Update::Ready { generation, scene, result, baked, cached, parts } => {
                if self.shown.as_ref().is_some_and(|s| s.0 > generation) {
                    return;
                }
                if generation == self.requested {
                    self.baking = None;
                }
                let Some(g) = &self.gpu else { return };
                let uploaded = result.and_then(|p| {
                    if self.meshes.is_empty() {
                        self.meshes = p
                            .meshes
                            .iter()
                            .map(|(m, t)| g.renderer.upload_mesh(m).map(|gm| (gm, *t)))
                            .collect::<Result<_, _>>()
                            .map_err(|e| relief_scene::error_chain(&e))?;
                    }
                    let own = match &parts {
                        Some(parts) => parts
                            .materials
                            .iter()
                            .map(|m| g.renderer.upload_material(m))
                            .collect::<Result<Vec<_>, _>>()
                            .map_err(|e| relief_scene::error_chain(&e))?,
                        None => Vec::new(),
                    };
                    g.renderer.upload_material(&p.material).map(|m| (m, own)).map_err(|e| relief_scene::error_chain(&e))
                });
                match uploaded {
                    Ok((m, own)) => {
                        self.material = Some(m);
                        self.part_materials = own;
                        self.of_mesh = parts.map(|p| p.of_mesh).unwrap_or_default();
                        self.shown = Some((generation, *scene));
                        if self.options.echo && generation == self.requested {
                            println!("relief view: maps ready for {} (baked {baked}, from the cache {cached})", self.state.technique_line());
                        }
                    }
                    Err(e) => {
                        if g.renderer.lost_reason().is_some() {
                            self.fail(event_loop, ViewError::Surface(e));
                            return;
                        }
                        self.state.notice = Some(e);
                        // Show the request as answered, so the window does not wait for it.
                        self.shown = Some((generation, self.shown.take().map_or(*scene, |s| s.1)));
                    }
                }
                self.redraw();
            }
        }
    }

    fn status_line(&self, adapter: &str) -> String {
        let mut s = format!("{}  {}", self.state.technique_line(), self.state.params_line());
        if let Some(ms) = self.frame_ms {
            s += &format!("  {ms:.1} ms");
            if let Some(gpu) = self.frame.and_then(|f| f.gpu_ms) {
                s += &format!(" (gpu {gpu:.1})");
            }
        }
        s += &format!("  {adapter}");
        if let Some(what) = &self.baking {
            s += &if what.is_empty() { "  loading maps".to_string() } else { format!("  baking {what}") };
        }
        if let Some(n) = &self.state.notice {
            s += &format!("  ! {n}");
        }
        s
    }

    fn draw(&mut self, event_loop: &ActiveEventLoop) {
        let scene = self.scene();
        let Some(g) = &mut self.gpu else { return };
        let (w, h) = (g.config.width, g.config.height);
        // Minimised (or not yet sized): nothing to draw into.
        if w == 0 || h == 0 {
            return;
        }
        // Text changes at most every TEXT_PERIOD while redrawing continuously, so that the frame
        // time stays readable and the overlay is not uploaded every frame.
        let now = Instant::now();
        if self.status.is_none() || !self.state.continuous || now - self.text_at >= TEXT_PERIOD {
            self.text_at = now;
            let mut title = format!("relief view: {} - {}", self.options.title, self.state.technique_line());
            if let Some(ms) = self.frame_ms {
                title += &format!(" - {ms:.1} ms");
            }
            g.window.set_title(&title);
            let adapter = g.renderer.adapter_info().name.clone();
            self.status = Some(self.status_line(&adapter));
        }
        let status = self.status.clone().filter(|_| self.state.overlay);
        let Some(g) = &mut self.gpu else { return };
        g.overlay.update(g.renderer.device(), g.renderer.queue(), w, h, status, self.state.help);
        let frame = match g.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                g.surface.configure(g.renderer.device(), &g.config);
                g.window.request_redraw();
                return;
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return,
            wgpu::CurrentSurfaceTexture::Validation => {
                let e = ViewError::Surface("the swapchain refused a frame".into());
                self.fail(event_loop, e);
                return;
            }
        };
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor { format: Some(g.view_format), ..Default::default() });
        let overlay = &g.overlay;
        let result = g.renderer.render_to_view(&scene, &view, g.view_format, w, h, |enc| overlay.encode(enc, &view));
        match result {
            Ok(t) => {
                g.renderer.queue().present(frame);
                let ms = t.cpu_ms + t.wait_ms;
                self.frame = Some(t);
                self.frame_ms = Some(self.frame_ms.map_or(ms, |old| 0.8 * old + 0.2 * ms));
            }
            Err(e) => {
                drop(frame);
                if g.renderer.lost_reason().is_some() {
                    self.fail(event_loop, e.into());
                    return;
                }
                // A variant this device cannot build: say so and draw without the material.
                self.state.notice = Some(e.to_string());
                self.material = None;
                self.part_materials.clear();
                g.window.request_redraw();
                return;
            }
        }
        if self.options.echo && self.presented != Some((w, h)) {
            println!("relief view: frame at {w}x{h}");
        }
        self.presented = Some((w, h));
        if self.options.echo
            && self.baking.is_none()
            && self.announced < self.requested
            && self.shown.as_ref().is_some_and(|s| s.0 == self.requested)
        {
            self.announced = self.requested;
            println!(
                "relief view: showing {} ({}) {}x{} overlay {} on {}",
                self.state.technique_line(),
                self.state.params_line(),
                w,
                h,
                if self.state.overlay || self.state.help { "on" } else { "off" },
                g.renderer.adapter_info().summary()
            );
        }
        if self.state.continuous {
            g.window.request_redraw();
        }
    }
}

impl ApplicationHandler<Update> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_some() {
            return;
        }
        if let Err(e) = self.open(event_loop) {
            self.fail(event_loop, e);
        }
    }

    fn user_event(&mut self, event_loop: &ActiveEventLoop, update: Update) {
        self.on_update(event_loop, update);
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(g) = &mut self.gpu {
                    g.config.width = size.width;
                    g.config.height = size.height;
                    if size.width > 0 && size.height > 0 {
                        g.surface.configure(g.renderer.device(), &g.config);
                        g.window.request_redraw();
                    }
                }
            }
            WindowEvent::RedrawRequested => self.draw(event_loop),
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                if let Some(a) = crate::state::action_for_key(&event.logical_key) {
                    self.act(event_loop, a);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = (state == ElementState::Pressed && matches!(button, MouseButton::Left | MouseButton::Right)).then_some(button);
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (Some(button), Some(last)) = (self.drag, self.cursor) {
                    let (dx, dy) = ((position.x - last.x) as f32, (position.y - last.y) as f32);
                    if button == MouseButton::Left {
                        // The object follows the hand: drag right turns it right, so the eye goes left.
                        self.act(event_loop, Action::Orbit { yaw: -dx * ORBIT_PER_PIXEL, pitch: dy * ORBIT_PER_PIXEL });
                    } else {
                        self.act(event_loop, Action::LightAzimuth(dx * LIGHT_PER_PIXEL));
                        self.act(event_loop, Action::LightElevation(-dy * LIGHT_PER_PIXEL));
                    }
                }
                self.cursor = Some(position);
            }
            WindowEvent::CursorLeft { .. } => self.cursor = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.act(event_loop, Action::Zoom(0.9f32.powf(lines)));
            }
            _ => {}
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        // Drop the surface before the window it draws into, and stop the baker.
        self.baker = None;
        self.material = None;
        self.part_materials.clear();
        self.meshes.clear();
        self.gpu = None;
    }
}
