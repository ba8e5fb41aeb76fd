//! `relief view`: a window on a relief scene. Turn the object and the light and switch between
//! bump, parallax and horizon mapping live, to watch their artifacts (swimming, layer steps,
//! missing self-shadows) appear and vanish, and what each costs per frame.
//!
//! The window draws with [`relief_render`] into its swapchain (through an sRGB view, so that it
//! shows exactly the picture `relief render` writes) and gets its maps from [`relief_scene`]'s
//! planner and on-disk cache. A change that needs new maps (a technique with a cone map, horizon
//! shadows, a new amplitude) is planned and baked on a background thread; the window keeps
//! drawing the maps it has until the new ones are uploaded. A glTF model
//! ([`ViewOptions::model`]) is drawn with each part's own material; the keys change its
//! technique, shadows and amplitude for every material that has (or can rebuild) heights.
//!
//! # Controls
//!
//! | input | does |
//! |---|---|
//! | left drag, wheel, `z` / `x` | orbit the camera about its target, zoom |
//! | right drag, arrow keys | move the light (azimuth, elevation) |
//! | `t` / `T` | next / previous technique: none, normal, offset, offset-limited, steep, POM, relief, secant, cone, relaxed-cone, maxmip, slope, slope-limited, slope-iterated |
//! | `[` `]` / `{` `}` | halve / double the linear-search steps; one refinement step less / more |
//! | `-` / `=` | amplitude down / up (rebakes the maps that depend on it) |
//! | `h` / `p` | horizon-map shadows / parallax shadows on or off |
//! | `b` / `u` | parallax self-shadowing on top of horizon shadows on or off / next horizon storage (rgba8, rgba16, float) |
//! | `d` / `s` | depth offset (the hit's depth written) / silhouette discard on or off |
//! | `g` / `m` | distance fading of parallax / layer count by the height map's mip level on or off |
//! | `c`, `F12` | save a screenshot (`relief-view-NNN.png`, written atomically) |
//! | `r` | camera and light back to the scene's |
//! | `f` | redraw continuously, to watch the frame time |
//! | `o` / `F1`, `?` | status line / key help on or off |
//! | `q`, `Esc` | quit |
//!
//! The status line and the title bar show the technique and its parameters, the amplitude, the
//! shadows, the light, the frame time (GPU timestamps where the adapter has them, else submit to
//! finish) and the adapter.
//!
//! # Example
//!
//! ```no_run
//! use relief_view::{ViewOptions, run};
//! let scene = relief_scene::Scene::load("scenes/bumpy-sphere.toml".as_ref())?;
//! run(ViewOptions::new(scene, "bumpy-sphere.toml"))?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! With no display (no `DISPLAY`), [`run`] returns [`ViewError::NoDisplay`] at once. Only X11 is
//! supported (run under Xvfb for a virtual display; Mesa's lavapipe presents to it).
#![deny(missing_docs)]

mod app;
pub mod overlay;
pub mod state;
pub mod worker;

use std::path::PathBuf;

use relief_render::{RenderError, RendererOptions};
use relief_scene::{Cache, Scene};

pub use state::{Action, Effect, ViewState};

/// Why the viewer could not run.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// There is no display to open a window on.
    #[error("no display: {0}")]
    NoDisplay(String),
    /// The window could not be created.
    #[error("could not open a window: {0}")]
    Window(String),
    /// The window's surface could not be created or drawn.
    #[error("cannot draw into the window: {0}")]
    Surface(String),
    /// The renderer failed (no adapter that can present, a lost device).
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// What to show and how.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// The scene, as loaded and checked.
    pub scene: Scene,
    /// A name for the title bar (usually the scene file's).
    pub title: String,
    /// Window size in pixels; `None` takes the scene's output size.
    pub size: Option<(u32, u32)>,
    /// The bake cache.
    pub cache: Cache,
    /// Where screenshots go.
    pub screenshots: PathBuf,
    /// Adapter choice.
    pub renderer: RendererOptions,
    /// Print a line on stdout when the window opens, when maps are ready and when a new setting
    /// is first on screen (`relief view: showing ...`), for scripts and tests.
    pub echo: bool,
    /// A glTF model to draw with its own materials, each part with its own (`scene` then gives
    /// the camera, lights, technique, shadows and switches the keys change, and its amplitude
    /// scales every material's); `None` draws `scene`'s meshes with its one material.
    pub model: Option<relief_scene::Model>,
}

impl ViewOptions {
    /// Defaults: the scene's size, the default cache, screenshots in the current folder, GPU
    /// timestamps where the adapter has them, lines on stdout.
    #[must_use]
    pub fn new(scene: Scene, title: impl Into<String>) -> Self {
        Self {
            scene,
            title: title.into(),
            size: None,
            cache: Cache::new(Cache::default_dir()),
            screenshots: PathBuf::from("."),
            // GPU timestamps where the adapter has them: the frame time is then the GPU's own.
            renderer: RendererOptions { timestamps: true, ..RendererOptions::default() },
            echo: true,
            model: None,
        }
    }
}

/// Opens the window and runs until it is closed. Must be called on the main thread, once per
/// process (winit's rule).
///
/// # Errors
/// [`ViewError::NoDisplay`] without a display, [`ViewError::Window`] or [`ViewError::Surface`]
/// when the window cannot be made or drawn, [`ViewError::Render`] when no adapter can present to
/// it or the device is lost.
pub fn run(options: ViewOptions) -> Result<(), ViewError> {
    if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        return Err(ViewError::NoDisplay(
            "DISPLAY is not set; relief view needs an X11 display (for a virtual one: xvfb-run relief view ...)".into(),
        ));
    }
    let event_loop = winit::event_loop::EventLoop::<worker::Update>::with_user_event()
        .build()
        .map_err(|e| ViewError::NoDisplay(e.to_string()))?;
    event_loop.set_control_flow(winit::event_loop::ControlFlow::Wait);
    let mut app = app::App::new(options, event_loop.create_proxy());
    let ran = event_loop.run_app(&mut app);
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    ran.map_err(|e| ViewError::Window(e.to_string()))
}
