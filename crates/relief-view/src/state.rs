//! What the viewer shows, independent of any window: the scene's settings (technique, steps,
//! amplitude, shadows), the orbiting camera, the light, and which overlays are on. Input becomes
//! [`Action`]s; applying one says what the window must do about it ([`Effect`]).

use glam::{Mat3, Vec3};
use relief_render::{Light, Technique};
use relief_scene::{Scene, Shadows};
use winit::keyboard::{Key, NamedKey};

/// Degrees the light turns per arrow-key press.
pub const LIGHT_STEP_DEGREES: f32 = 5.0;
/// Amplitude factor per `=` / `-` press.
pub const AMPLITUDE_FACTOR: f32 = 1.25;
/// Amplitude range the keys keep to, in UV units.
pub const AMPLITUDE_RANGE: (f32, f32) = (1e-4, 0.5);
/// Largest linear-search step count the keys reach.
pub const MAX_STEPS: u32 = 1024;
/// Largest refinement step count the keys reach.
pub const MAX_REFINE: u32 = 16;
/// Horizon directions when the `H` key turns horizon shadows on.
pub const HORIZON_DIRECTIONS: u32 = 8;
/// Soft-band width used when a key turns shadows on.
pub const SHADOW_SOFTNESS: f32 = 0.05;

/// One thing the user asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// The next technique in the lecture's order (wrapping), skipping those the scene cannot show.
    NextTechnique,
    /// The previous technique.
    PreviousTechnique,
    /// Double the linear-search steps.
    MoreSteps,
    /// Halve the linear-search steps.
    FewerSteps,
    /// One more refinement step (relief, secant, relaxed cone).
    MoreRefine,
    /// One refinement step fewer.
    FewerRefine,
    /// Multiply the amplitude by [`AMPLITUDE_FACTOR`] (rebakes what depends on it).
    AmplitudeUp,
    /// Divide the amplitude by [`AMPLITUDE_FACTOR`].
    AmplitudeDown,
    /// Horizon-map shadows on or off (baked in the background).
    ToggleHorizon,
    /// Parallax (ray-marched) shadows on or off.
    ToggleParallaxShadows,
    /// Parallax self-shadowing on top of horizon shadows on or off (turns horizon shadows on).
    ToggleBothShadows,
    /// The parallax hit's depth written (depth offset) on or off.
    ToggleDepthOffset,
    /// Silhouette discard (hits outside the unit UV square) on or off.
    ToggleSilhouette,
    /// Distance fading of the parallax shift on or off ([`FADE_RANGE`] times the scene's camera
    /// distance).
    ToggleFade,
    /// The layer count chosen from the height map's mip level on or off.
    ToggleMipSteps,
    /// The next GPU storage of horizon maps (rgba8, rgba16, float).
    NextHorizonFormat,
    /// Turn the light about the world's up axis by this many degrees.
    LightAzimuth(f32),
    /// Raise the light by this many degrees.
    LightElevation(f32),
    /// Orbit the camera about its target: yaw and pitch in radians.
    Orbit {
        /// About the up axis, counter-clockwise seen from above (an eye on `+z` moves toward `+x`).
        yaw: f32,
        /// Positive raises the eye.
        pitch: f32,
    },
    /// Multiply the camera's distance to its target by this factor.
    Zoom(f32),
    /// Camera and light back to the scene's.
    ResetView,
    /// The key help on or off.
    ToggleHelp,
    /// The status line on or off (a clean picture).
    ToggleOverlay,
    /// Redraw continuously (to watch the frame time) or only on change.
    ToggleContinuous,
    /// Save the view as a PNG.
    Screenshot,
    /// Close the window.
    Quit,
}

/// What the window must do after an [`Action`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effect {
    /// Nothing changed.
    Nothing,
    /// Draw again (camera, light, overlay).
    Redraw,
    /// The scene's settings changed: plan, bake what the cache lacks and upload, in the background.
    Rebuild,
    /// Save a screenshot.
    Screenshot,
    /// Close.
    Quit,
}

/// Where [`Action::ToggleFade`] fades parallax out, in multiples of the loaded scene's distance
/// from the eye to the target.
pub const FADE_RANGE: (f32, f32) = (1.5, 4.0);

/// The key help, one line per binding, as the overlay shows it.
pub const HELP: &[&str] = &[
    "left drag: orbit   wheel, z/x: zoom",
    "right drag, arrows: move the light",
    "t / shift+t: next / previous technique",
    "[ ]: fewer / more steps   { }: refine steps",
    "- =: amplitude down / up (rebakes)",
    "h: horizon shadows   p: parallax shadows",
    "b: both shadows   u: horizon storage",
    "d: depth offset   s: silhouettes",
    "g: distance fade   m: steps by mip level",
    "c, f12: screenshot   r: reset view",
    "f: redraw continuously   o: status line",
    "f1, ?: this help   q, esc: quit",
];

/// The action a key press asks for, if any. `key` is winit's logical key (shift already applied:
/// shift+t arrives as `T`).
#[must_use]
pub fn action_for_key(key: &Key) -> Option<Action> {
    let step = LIGHT_STEP_DEGREES;
    match key {
        Key::Named(n) => match n {
            NamedKey::Escape => Some(Action::Quit),
            NamedKey::F1 => Some(Action::ToggleHelp),
            NamedKey::F12 => Some(Action::Screenshot),
            NamedKey::ArrowLeft => Some(Action::LightAzimuth(-step)),
            NamedKey::ArrowRight => Some(Action::LightAzimuth(step)),
            NamedKey::ArrowUp => Some(Action::LightElevation(step)),
            NamedKey::ArrowDown => Some(Action::LightElevation(-step)),
            _ => None,
        },
        Key::Character(c) => match c.as_str() {
            "t" => Some(Action::NextTechnique),
            "T" => Some(Action::PreviousTechnique),
            "[" => Some(Action::FewerSteps),
            "]" => Some(Action::MoreSteps),
            "{" => Some(Action::FewerRefine),
            "}" => Some(Action::MoreRefine),
            "-" | "_" => Some(Action::AmplitudeDown),
            "=" | "+" => Some(Action::AmplitudeUp),
            "h" | "H" => Some(Action::ToggleHorizon),
            "p" | "P" => Some(Action::ToggleParallaxShadows),
            "b" | "B" => Some(Action::ToggleBothShadows),
            "d" | "D" => Some(Action::ToggleDepthOffset),
            "s" | "S" => Some(Action::ToggleSilhouette),
            "g" | "G" => Some(Action::ToggleFade),
            "m" | "M" => Some(Action::ToggleMipSteps),
            "u" | "U" => Some(Action::NextHorizonFormat),
            "o" | "O" => Some(Action::ToggleOverlay),
            "f" | "F" => Some(Action::ToggleContinuous),
            "c" | "C" => Some(Action::Screenshot),
            "r" | "R" => Some(Action::ResetView),
            "z" | "Z" => Some(Action::Zoom(1.0 / 1.1)),
            "x" | "X" => Some(Action::Zoom(1.1)),
            "?" => Some(Action::ToggleHelp),
            "q" | "Q" => Some(Action::Quit),
            _ => None,
        },
        _ => None,
    }
}

/// The viewer's state.
#[derive(Debug, Clone)]
pub struct ViewState {
    /// The scene as the window shows it: the loaded scene with the user's technique, steps,
    /// amplitude and shadows.
    pub scene: Scene,
    loaded: Scene,
    /// Camera position (the scene's until the user orbits).
    pub eye: Vec3,
    /// Unit vector from the scene towards the first light (the scene's until the user moves it).
    pub light: Vec3,
    /// Key help shown.
    pub help: bool,
    /// Status line shown.
    pub overlay: bool,
    /// Redrawing every frame rather than on change.
    pub continuous: bool,
    /// The last refused change, shown on the status line until the next change.
    pub notice: Option<String>,
}

/// Azimuth (about +y, from +z towards +x) and elevation (above the xz plane) of a direction, in
/// degrees.
#[must_use]
pub fn azimuth_elevation(d: Vec3) -> (f32, f32) {
    let d = d.normalize_or(Vec3::Y);
    (d.x.atan2(d.z).to_degrees(), d.y.clamp(-1.0, 1.0).asin().to_degrees())
}

/// The unit direction of an azimuth and elevation in degrees (the inverse of
/// [`azimuth_elevation`]).
#[must_use]
pub fn direction(azimuth: f32, elevation: f32) -> Vec3 {
    let (a, e) = (azimuth.to_radians(), elevation.to_radians());
    Vec3::new(e.cos() * a.sin(), e.sin(), e.cos() * a.cos())
}

fn light_of(scene: &Scene) -> Vec3 {
    match scene.lights.lights.first() {
        Some(Light::Directional { towards, .. }) => towards.normalize_or(Vec3::Y),
        Some(Light::Point { position, .. }) => (*position - scene.camera.target).normalize_or(Vec3::Y),
        None => Vec3::Y,
    }
}

impl ViewState {
    /// The state for a freshly opened scene: its camera, its light, the status line on.
    #[must_use]
    pub fn new(scene: Scene) -> Self {
        Self {
            eye: scene.camera.eye,
            light: light_of(&scene),
            loaded: scene.clone(),
            scene,
            help: false,
            overlay: true,
            continuous: false,
            notice: None,
        }
    }

    /// The renderer's camera for this state.
    #[must_use]
    pub fn camera(&self) -> relief_render::Camera {
        relief_render::Camera { eye: self.eye, ..self.scene.camera }
    }

    /// The renderer's lights: the scene's, with the first one moved to [`ViewState::light`].
    #[must_use]
    pub fn lights(&self) -> relief_render::Lights {
        let mut lights = self.scene.lights.clone();
        if let Some(first) = lights.lights.first_mut() {
            match first {
                relief_render::Light::Directional { towards, .. } => *towards = self.light,
                relief_render::Light::Point { position, .. } => {
                    let target = self.scene.camera.target;
                    let dist = (*position - target).length();
                    *position = target + self.light * dist;
                }
            }
        }
        lights
    }

    /// Applies one action.
    pub fn apply(&mut self, action: Action) -> Effect {
        match action {
            Action::NextTechnique => self.cycle(1),
            Action::PreviousTechnique => self.cycle(Technique::ALL.len() - 1),
            Action::MoreSteps => self.steps(|s| (s * 2).min(MAX_STEPS)),
            Action::FewerSteps => self.steps(|s| (s / 2).max(1)),
            Action::MoreRefine => self.refine(|r| (r + 1).min(MAX_REFINE)),
            Action::FewerRefine => self.refine(|r| r.saturating_sub(1)),
            Action::AmplitudeUp => self.amplitude(AMPLITUDE_FACTOR),
            Action::AmplitudeDown => self.amplitude(1.0 / AMPLITUDE_FACTOR),
            Action::ToggleHorizon => self.shadows(match self.scene.shadows {
                Shadows::Horizon { .. } => Shadows::None,
                _ => Shadows::Horizon { directions: HORIZON_DIRECTIONS, softness: SHADOW_SOFTNESS, max_distance: None, azimuth_samples: 1 },
            }),
            Action::ToggleParallaxShadows => self.shadows(match self.scene.shadows {
                Shadows::Parallax { .. } => Shadows::None,
                _ => Shadows::Parallax { softness: SHADOW_SOFTNESS },
            }),
            Action::ToggleBothShadows => {
                let mut s = self.scene.clone();
                let both = matches!(s.shadows, Shadows::Horizon { .. }) && s.options.parallax_shadows;
                if !matches!(s.shadows, Shadows::Horizon { .. }) {
                    s.shadows = Shadows::Horizon { directions: HORIZON_DIRECTIONS, softness: SHADOW_SOFTNESS, max_distance: None, azimuth_samples: 1 };
                }
                s.options.parallax_shadows = !both;
                self.take(s)
            }
            Action::ToggleDepthOffset => self.option(|o| o.depth_offset = !o.depth_offset),
            Action::ToggleSilhouette => self.option(|o| o.silhouette = !o.silhouette),
            Action::ToggleMipSteps => self.option(|o| o.mip_steps = !o.mip_steps),
            Action::ToggleFade => {
                let base = (self.loaded.camera.eye - self.loaded.camera.target).length().max(1e-3);
                self.option(|o| o.fade = if o.fade.is_some() { None } else { Some((base * FADE_RANGE.0, base * FADE_RANGE.1)) })
            }
            Action::NextHorizonFormat => self.option(|o| {
                let all = relief_render::HorizonFormat::ALL;
                let k = all.iter().position(|f| *f == o.horizon_format).unwrap_or(0);
                o.horizon_format = all[(k + 1) % all.len()];
            }),
            Action::LightAzimuth(d) => {
                let (a, e) = azimuth_elevation(self.light);
                self.light = direction(a + d, e);
                Effect::Redraw
            }
            Action::LightElevation(d) => {
                let (a, e) = azimuth_elevation(self.light);
                self.light = direction(a, (e + d).clamp(-30.0, 89.0));
                Effect::Redraw
            }
            Action::Orbit { yaw, pitch } => self.orbit(yaw, pitch),
            Action::Zoom(f) => {
                let target = self.scene.camera.target;
                let offset = self.eye - target;
                let base = (self.loaded.camera.eye - target).length().max(1e-3);
                let d = (offset.length() * f).clamp(base * 0.05, base * 20.0);
                if !d.is_finite() {
                    return Effect::Nothing;
                }
                self.eye = target + offset.normalize_or(Vec3::Z) * d;
                Effect::Redraw
            }
            Action::ResetView => {
                self.eye = self.loaded.camera.eye;
                self.light = light_of(&self.loaded);
                Effect::Redraw
            }
            Action::ToggleHelp => {
                self.help = !self.help;
                Effect::Redraw
            }
            Action::ToggleOverlay => {
                self.overlay = !self.overlay;
                Effect::Redraw
            }
            Action::ToggleContinuous => {
                self.continuous = !self.continuous;
                Effect::Redraw
            }
            Action::Screenshot => Effect::Screenshot,
            Action::Quit => Effect::Quit,
        }
    }

    /// Takes `candidate` if the scene can be shown that way, else keeps the scene and says why.
    fn take(&mut self, candidate: Scene) -> Effect {
        match candidate.with_technique(candidate.technique) {
            Ok(s) if s == self.scene => Effect::Nothing,
            Ok(s) => {
                self.scene = s;
                self.notice = None;
                Effect::Rebuild
            }
            Err(e) => {
                self.notice = Some(e.to_string());
                Effect::Redraw
            }
        }
    }

    fn cycle(&mut self, by: usize) -> Effect {
        let all = Technique::ALL;
        let now = all.iter().position(|&t| t == self.scene.technique).unwrap_or(0);
        let mut skipped = Vec::new();
        for k in 1..all.len() {
            let t = all[(now + k * by) % all.len()];
            match self.scene.with_technique(t) {
                Ok(s) => {
                    self.scene = s;
                    self.notice = (!skipped.is_empty()).then(|| format!("skipped {} (not possible on this scene)", skipped.join(", ")));
                    return Effect::Rebuild;
                }
                Err(_) => skipped.push(t.name()),
            }
        }
        self.notice = Some("no other technique can show this scene".into());
        Effect::Redraw
    }

    fn steps(&mut self, f: impl Fn(u32) -> u32) -> Effect {
        let mut s = self.scene.clone();
        s.params.steps = f(s.params.steps);
        s.params.min_steps = f(s.params.min_steps);
        s.params.max_steps = f(s.params.max_steps).max(s.params.min_steps);
        self.take(s)
    }

    fn refine(&mut self, f: impl Fn(u32) -> u32) -> Effect {
        let mut s = self.scene.clone();
        s.params.refine_steps = f(s.params.refine_steps);
        self.take(s)
    }

    fn amplitude(&mut self, factor: f32) -> Effect {
        let mut s = self.scene.clone();
        let (lo, hi) = AMPLITUDE_RANGE;
        s.material.amplitude = (s.material.amplitude.max(lo) * factor).clamp(lo, hi);
        self.take(s)
    }

    fn option(&mut self, change: impl FnOnce(&mut relief_scene::RenderOptions)) -> Effect {
        let mut s = self.scene.clone();
        change(&mut s.options);
        self.take(s)
    }

    fn shadows(&mut self, shadows: Shadows) -> Effect {
        let mut s = self.scene.clone();
        s.shadows = shadows;
        self.take(s)
    }

    fn orbit(&mut self, yaw: f32, pitch: f32) -> Effect {
        if !(yaw.is_finite() && pitch.is_finite()) {
            return Effect::Nothing;
        }
        let target = self.scene.camera.target;
        let up = self.scene.camera.up.normalize_or(Vec3::Y);
        let offset = self.eye - target;
        let turned = Mat3::from_axis_angle(up, yaw) * offset;
        let right = turned.cross(up).normalize_or(Vec3::X);
        let raised = Mat3::from_axis_angle(right, pitch) * turned;
        // Stop short of the poles, where the view would flip about the up axis.
        let angle = raised.normalize_or(Vec3::Z).dot(up).clamp(-1.0, 1.0).acos();
        let next = if (5f32.to_radians()..=175f32.to_radians()).contains(&angle) { raised } else { turned };
        self.eye = target + next;
        Effect::Redraw
    }

    /// The technique and its parameters, e.g. `pom 8-32 steps`, `relief 8-32 +6`.
    #[must_use]
    pub fn technique_line(&self) -> String {
        let t = self.scene.technique;
        let p = &self.scene.params;
        let names = t.params();
        let mut s = t.name().to_string();
        if names.contains(&"min_steps") {
            s += &format!(" {}-{}", p.min_steps, p.max_steps);
        }
        if names.contains(&"steps") {
            s += &format!(" {}", p.steps);
        }
        if names.contains(&"refine_steps") {
            s += &format!(" +{}", p.refine_steps);
        }
        s
    }

    /// Amplitude, shadows and light, e.g. `amp 0.0100 horizon 8 light 45/30`.
    #[must_use]
    pub fn params_line(&self) -> String {
        let shadows = match self.scene.shadows {
            Shadows::None => "no shadows".to_string(),
            Shadows::Parallax { .. } => "parallax shadows".to_string(),
            Shadows::Horizon { directions, .. } if self.scene.options.parallax_shadows => {
                format!("horizon {directions} {}+parallax", self.scene.options.horizon_format.name())
            }
            Shadows::Horizon { directions, .. } => format!("horizon {directions} {}", self.scene.options.horizon_format.name()),
        };
        let o = &self.scene.options;
        let mut flags = String::new();
        for (on, name) in [(o.depth_offset, "  depth"), (o.silhouette, "  silhouette"), (o.fade.is_some(), "  fade"), (o.mip_steps, "  mip steps")] {
            if on {
                flags += name;
            }
        }
        let (a, e) = azimuth_elevation(self.light);
        format!("amp {:.4}  {shadows}  light {a:.0}/{e:.0}{flags}", self.scene.material.amplitude)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn sphere() -> Scene {
        let text = "[camera]\neye = [0.0, 0.0, 3.0]\n[mesh]\nprimitive = \"sphere\"\n[material]\namplitude = 0.01\n\
                    [material.procedural]\nsize = 16\nbumps = { columns = 4, rows = 2 }\n[technique]\nname = \"normal\"\n\
                    [[light]]\nkind = \"directional\"\ndirection = [-0.6, -0.5, -0.6]\n";
        Scene::from_toml(text, Path::new("sphere.toml")).unwrap()
    }

    #[test]
    fn every_technique_is_reached_in_order_and_back() {
        let mut s = ViewState::new(sphere());
        let mut seen = vec![s.scene.technique];
        for _ in 0..Technique::ALL.len() - 1 {
            assert_eq!(s.apply(Action::NextTechnique), Effect::Rebuild);
            seen.push(s.scene.technique);
        }
        let mut want = Technique::ALL.to_vec();
        want.rotate_left(1);
        assert_eq!(seen, want);
        assert_eq!(s.apply(Action::NextTechnique), Effect::Rebuild);
        assert_eq!(s.scene.technique, Technique::Normal, "wraps around");
        s.apply(Action::PreviousTechnique);
        assert_eq!(s.scene.technique, Technique::None);
    }

    #[test]
    fn techniques_the_scene_cannot_show_are_skipped_with_a_notice() {
        let text = "[mesh]\nprimitive = \"sphere\"\n[technique]\nname = \"none\"\n";
        let mut s = ViewState::new(Scene::from_toml(text, Path::new("flat.toml")).unwrap());
        // No heights and no normal map: nothing but `none` can be shown.
        assert_eq!(s.apply(Action::NextTechnique), Effect::Redraw);
        assert_eq!(s.scene.technique, Technique::None);
        assert!(s.notice.as_deref().is_some_and(|n| n.contains("no other technique")), "{:?}", s.notice);
        // Horizon shadows need heights too.
        assert_eq!(s.apply(Action::ToggleHorizon), Effect::Redraw);
        assert!(s.notice.as_deref().is_some_and(|n| n.contains("height map")), "{:?}", s.notice);
        assert_eq!(s.scene.shadows, Shadows::None);
    }

    #[test]
    fn steps_amplitude_and_shadows_change_the_scene_and_ask_for_a_rebuild() {
        let mut s = ViewState::new(sphere().with_technique(Technique::Occlusion).unwrap());
        let p = s.scene.params;
        assert_eq!(s.apply(Action::MoreSteps), Effect::Rebuild);
        assert_eq!((s.scene.params.min_steps, s.scene.params.max_steps), (p.min_steps * 2, p.max_steps * 2));
        s.apply(Action::FewerSteps);
        s.apply(Action::FewerSteps);
        assert_eq!(s.scene.params.max_steps, p.max_steps / 2);
        for _ in 0..20 {
            s.apply(Action::FewerSteps);
        }
        assert_eq!((s.scene.params.min_steps, s.scene.params.max_steps), (1, 1), "never zero");
        assert_eq!(s.apply(Action::FewerSteps), Effect::Nothing, "already at the floor");
        for _ in 0..20 {
            s.apply(Action::MoreSteps);
        }
        assert_eq!(s.scene.params.max_steps, MAX_STEPS);
        s.apply(Action::MoreRefine);
        assert_eq!(s.scene.params.refine_steps, p.refine_steps + 1);

        let a = s.scene.material.amplitude;
        assert_eq!(s.apply(Action::AmplitudeUp), Effect::Rebuild);
        assert!((s.scene.material.amplitude - a * AMPLITUDE_FACTOR).abs() < 1e-7);
        for _ in 0..100 {
            s.apply(Action::AmplitudeDown);
        }
        assert_eq!(s.scene.material.amplitude, AMPLITUDE_RANGE.0);

        assert_eq!(s.apply(Action::ToggleHorizon), Effect::Rebuild);
        assert!(matches!(s.scene.shadows, Shadows::Horizon { directions: HORIZON_DIRECTIONS, .. }));
        assert!(s.params_line().contains("horizon 8"), "{}", s.params_line());
        assert_eq!(s.apply(Action::ToggleParallaxShadows), Effect::Rebuild);
        assert!(matches!(s.scene.shadows, Shadows::Parallax { .. }));
        s.apply(Action::ToggleParallaxShadows);
        assert_eq!(s.scene.shadows, Shadows::None);
        assert!(s.technique_line().starts_with("pom "), "{}", s.technique_line());
    }

    #[test]
    fn the_option_keys_toggle_the_render_options_and_rebuild() {
        let ch = |c: &str| action_for_key(&Key::Character(c.into())).unwrap();
        let mut s = ViewState::new(sphere());
        assert_eq!(s.apply(ch("d")), Effect::Rebuild);
        assert!(s.scene.options.depth_offset);
        s.apply(ch("s"));
        s.apply(ch("m"));
        s.apply(ch("g"));
        let o = s.scene.options;
        assert!(o.silhouette && o.mip_steps);
        let (a, b) = o.fade.expect("fade on");
        assert!((a - 3.0 * FADE_RANGE.0).abs() < 1e-5 && (b - 3.0 * FADE_RANGE.1).abs() < 1e-5, "{a} {b}");
        assert!(s.params_line().contains("depth  silhouette  fade  mip steps"), "{}", s.params_line());
        s.apply(ch("g"));
        assert_eq!(s.scene.options.fade, None);
        // Both shadows: horizon shadows come on with the march on top; again turns the march off.
        s.apply(ch("b"));
        assert!(matches!(s.scene.shadows, Shadows::Horizon { .. }) && s.scene.options.parallax_shadows);
        assert!(s.params_line().contains("rgba8+parallax"), "{}", s.params_line());
        s.apply(ch("b"));
        assert!(matches!(s.scene.shadows, Shadows::Horizon { .. }) && !s.scene.options.parallax_shadows);
        s.apply(ch("u"));
        assert_eq!(s.scene.options.horizon_format, relief_render::HorizonFormat::Unorm16);
        s.apply(ch("u"));
        s.apply(ch("u"));
        assert_eq!(s.scene.options.horizon_format, relief_render::HorizonFormat::Unorm8);
    }

    #[test]
    fn the_light_turns_and_rises_and_reset_brings_the_scene_back() {
        let mut s = ViewState::new(sphere());
        let start = s.light;
        assert!((start - Vec3::new(0.6, 0.5, 0.6).normalize()).length() < 1e-6, "towards the light");
        let (a, e) = azimuth_elevation(start);
        assert!((direction(a, e) - start).length() < 1e-5, "round trip");
        s.apply(Action::LightAzimuth(90.0));
        let (a2, e2) = azimuth_elevation(s.light);
        assert!((a2 - (a + 90.0)).abs() < 1e-3 && (e2 - e).abs() < 1e-3, "{a2} {e2}");
        for _ in 0..40 {
            s.apply(Action::LightElevation(5.0));
        }
        assert!((azimuth_elevation(s.light).1 - 89.0).abs() < 1e-3, "stops below the zenith");
        match s.lights().lights[0] {
            relief_render::Light::Directional { towards, .. } => assert!((towards - s.light).length() < 1e-6),
            relief_render::Light::Point { .. } => panic!("the scene's light is directional"),
        }
        s.apply(Action::ResetView);
        assert_eq!(s.light, start);
    }

    #[test]
    fn orbit_keeps_the_distance_and_stops_before_the_pole_and_zoom_scales_it() {
        let mut s = ViewState::new(sphere());
        let target = s.scene.camera.target;
        let d0 = (s.eye - target).length();
        assert_eq!(s.camera().eye, Vec3::new(0.0, 0.0, 3.0), "the scene's camera, exactly");
        s.apply(Action::Orbit { yaw: 0.5, pitch: 0.3 });
        assert!(((s.eye - target).length() - d0).abs() < 1e-4);
        assert!(s.eye.x > 0.0 && s.eye.y > 0.0, "{:?}", s.eye);
        for _ in 0..20 {
            s.apply(Action::Orbit { yaw: 0.0, pitch: 0.3 });
        }
        let up_angle = (s.eye - target).normalize().dot(Vec3::Y).acos().to_degrees();
        assert!(up_angle >= 4.9, "{up_angle}");
        s.apply(Action::Zoom(0.5));
        assert!(((s.eye - target).length() - d0 * 0.5).abs() < 1e-3);
        for _ in 0..100 {
            s.apply(Action::Zoom(0.5));
        }
        assert!((s.eye - target).length() >= d0 * 0.05 - 1e-4, "never through the target");
        assert_eq!(s.apply(Action::Orbit { yaw: f32::NAN, pitch: 0.0 }), Effect::Nothing);
        assert!(s.eye.is_finite());
        s.apply(Action::ResetView);
        assert_eq!(s.eye, Vec3::new(0.0, 0.0, 3.0));
    }

    #[test]
    fn keys_map_to_their_actions() {
        let ch = |c: &str| Key::Character(c.into());
        assert_eq!(action_for_key(&ch("t")), Some(Action::NextTechnique));
        assert_eq!(action_for_key(&ch("T")), Some(Action::PreviousTechnique));
        assert_eq!(action_for_key(&ch("]")), Some(Action::MoreSteps));
        assert_eq!(action_for_key(&ch("=")), Some(Action::AmplitudeUp));
        assert_eq!(action_for_key(&ch("h")), Some(Action::ToggleHorizon));
        assert_eq!(action_for_key(&ch("o")), Some(Action::ToggleOverlay));
        assert_eq!(action_for_key(&Key::Named(NamedKey::Escape)), Some(Action::Quit));
        assert_eq!(action_for_key(&Key::Named(NamedKey::ArrowUp)), Some(Action::LightElevation(LIGHT_STEP_DEGREES)));
        assert_eq!(action_for_key(&ch("y")), None);
        // Every key the help names does something.
        for key in ["t", "T", "[", "]", "{", "}", "-", "=", "h", "p", "c", "r", "f", "o", "?", "q", "z", "x"] {
            assert!(action_for_key(&ch(key)).is_some(), "{key}");
        }
    }
}
