//! The renderer switches `relief render` takes on top of a scene file's (the scene keys of
//! `relief_scene::RenderOptions`): depth offset, silhouettes, fading, mip-chosen steps, combined
//! shadows and the horizon map's storage.

use relief_render::HorizonFormat;
use relief_scene::{Scene, Shadows};

use crate::error::CliError;

/// Flags that turn the scene's render options on (they never turn one off).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RenderFlags {
    /// Write the parallax hit's depth (pixel depth offset; scene key technique.depth_offset).
    #[arg(long)]
    pub depth_offset: bool,
    /// Discard fragments whose parallax hit leaves the unit UV square (technique.silhouette).
    #[arg(long)]
    pub silhouette: bool,
    /// Fade the parallax shift out between START and END world units from the eye
    /// (technique.fade).
    #[arg(long, value_name = "START,END")]
    pub fade: Option<String>,
    /// Halve the layer count per mip level of the height map (technique.mip_steps).
    #[arg(long)]
    pub mip_steps: bool,
    /// Parallax self-shadowing: on top of the scene's horizon shadows (shadows.parallax), or
    /// alone where the scene has none.
    #[arg(long)]
    pub parallax_shadows: bool,
    /// GPU storage of horizon maps: rgba8 (default), rgba16 or float (shadows.format).
    #[arg(long, value_name = "FORMAT")]
    pub horizon_format: Option<String>,
}

/// `START,END` with finite `0 <= START < END`.
pub fn fade_arg(text: &str) -> Result<(f32, f32), CliError> {
    let bad = || CliError::usage(format!("--fade wants START,END with 0 <= START < END, e.g. 4,12, got `{text}`"));
    let (a, b) = text.split_once(',').ok_or_else(bad)?;
    let (a, b): (f32, f32) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
    if !(a.is_finite() && b.is_finite() && a >= 0.0 && a < b) {
        return Err(bad());
    }
    Ok((a, b))
}

impl RenderFlags {
    /// `scene` with these flags applied.
    ///
    /// # Errors
    /// A usage error for a malformed `--fade` or an unknown `--horizon-format`.
    pub fn apply(&self, mut scene: Scene) -> Result<Scene, CliError> {
        let o = &mut scene.options;
        o.depth_offset |= self.depth_offset;
        o.silhouette |= self.silhouette;
        o.mip_steps |= self.mip_steps;
        if let Some(f) = &self.fade {
            o.fade = Some(fade_arg(f)?);
        }
        if let Some(name) = &self.horizon_format {
            o.horizon_format = HorizonFormat::from_name(name).ok_or_else(|| {
                let names: Vec<&str> = HorizonFormat::ALL.iter().map(|f| f.name()).collect();
                CliError::usage(format!("--horizon-format `{name}` is not one of {}", names.join(", ")))
            })?;
        }
        if self.parallax_shadows {
            match scene.shadows {
                Shadows::Horizon { .. } => scene.options.parallax_shadows = true,
                Shadows::Parallax { .. } => {}
                Shadows::None => scene.shadows = Shadows::Parallax { softness: 0.05 },
            }
        }
        Ok(scene)
    }
}

#[cfg(test)]
mod tests {
    use super::{RenderFlags, fade_arg};
    use relief_scene::{Scene, Shadows};

    #[test]
    fn fade_needs_two_ordered_numbers() {
        assert_eq!(fade_arg("4, 12").unwrap(), (4.0, 12.0));
        for bad in ["4", "12,4", "a,b", "-1,2", "inf,2"] {
            assert!(fade_arg(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn flags_reach_the_scene_options() {
        let scene = Scene::from_toml("[mesh]\nprimitive = \"plane\"\n[material.procedural]\nsize = 16\nbricks = {}\n[technique]\nname = \"pom\"\n[shadows]\nkind = \"horizon\"\n", std::path::Path::new("s.toml")).unwrap();
        let flags = RenderFlags { depth_offset: true, silhouette: true, fade: Some("1,3".into()), mip_steps: true, parallax_shadows: true, horizon_format: Some("float".into()) };
        let s = flags.apply(scene.clone()).unwrap();
        assert!(s.options.depth_offset && s.options.silhouette && s.options.mip_steps && s.options.parallax_shadows);
        assert_eq!(s.options.fade, Some((1.0, 3.0)));
        assert_eq!(s.options.horizon_format, relief_render::HorizonFormat::Float);
        assert!(matches!(s.shadows, Shadows::Horizon { .. }));
        let none = RenderFlags { parallax_shadows: true, ..RenderFlags::default() };
        let mut plain = scene.clone();
        plain.shadows = Shadows::None;
        assert!(matches!(none.apply(plain).unwrap().shadows, Shadows::Parallax { .. }));
        assert!(RenderFlags { horizon_format: Some("rgb5".into()), ..RenderFlags::default() }.apply(scene).is_err());
    }
}
