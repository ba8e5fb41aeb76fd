//! From the scene file's schema to the checked [`Scene`]: one function per table, each pointing
//! at the offending text when it refuses.

use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_field::Edge;
use relief_field::procedural::{Bricks, Bumps, Generator, Noise, Rocks, WaveShape, Waves};
use relief_normal::Filter;
use relief_render::{Camera, HorizonFormat, Light, Lights, Shading};

use super::raw::{
    RawCamera, RawLight, RawMaterial, RawMesh, RawModelMaterial, RawOutput, RawProcedural, RawScene, RawShadows, RawTechnique, S,
};
use crate::model_height::{HeightOverride, MaterialKey};
use super::{
    Albedo, DEFAULT_SIZE, HeightSource, MaterialSource, MeshSource, NormalFromMesh, NormalMapFile, Primitive, RenderOptions, Scene, Shadows, Technique,
    TechniqueParams, default_camera, default_light, default_lights,
};
use crate::SceneError;
use crate::error::Source;


fn choice<'a, T: Copy>(
    src: &Source<'_>,
    value: &S<String>,
    key: &str,
    options: &'a [(&'a str, T)],
) -> Result<T, SceneError> {
    options.iter().find(|(n, _)| *n == value.get_ref().as_str()).map(|(_, t)| *t).ok_or_else(|| {
        let names: Vec<String> = options.iter().map(|(n, _)| format!("`{n}`")).collect();
        src.invalid(&value.span(), format!("{key} `{}` is not one of {}", value.get_ref(), names.join(", ")))
    })
}

fn ranged(src: &Source<'_>, v: &Option<S<f32>>, key: &str, lo: f32, hi: f32, default: f32) -> Result<f32, SceneError> {
    match v {
        None => Ok(default),
        Some(s) => {
            let x = *s.get_ref();
            if x.is_finite() && (lo..=hi).contains(&x) {
                Ok(x)
            } else {
                Err(src.invalid(&s.span(), format!("{key} must be in [{lo}, {hi}], got {x}")))
            }
        }
    }
}

fn vec3(src: &Source<'_>, v: &S<[f32; 3]>, key: &str) -> Result<Vec3, SceneError> {
    let a = *v.get_ref();
    if a.iter().all(|x| x.is_finite()) {
        Ok(Vec3::from_array(a))
    } else {
        Err(src.invalid(&v.span(), format!("{key} must be three finite numbers")))
    }
}

fn color(src: &Source<'_>, v: &Option<S<[f32; 3]>>, key: &str) -> Result<Vec3, SceneError> {
    match v {
        None => Ok(Vec3::ONE),
        Some(s) => {
            let c = vec3(src, s, key)?;
            if c.min_element() < 0.0 {
                return Err(src.invalid(&s.span(), format!("{key} must not be negative")));
            }
            Ok(c)
        }
    }
}

fn file(src: &Source<'_>, v: &S<String>, key: &str) -> Result<PathBuf, SceneError> {
    let dir = src.path.parent().unwrap_or(Path::new(""));
    let p = dir.join(v.get_ref());
    if p.is_file() { Ok(p) } else { Err(src.missing(&v.span(), key, p)) }
}

fn at_start() -> Range<usize> {
    0..0
}

impl RawScene {
    pub(super) fn check(self, src: &Source<'_>) -> Result<Scene, SceneError> {
        let mesh = check_mesh(src, self.mesh.as_ref())?;
        let material = match &self.material {
            None => MaterialSource::default(),
            Some(m) => check_material(src, m)?,
        };
        let model_materials = check_model_materials(src, self.materials.as_ref(), &mesh, self.material.as_ref())?;
        let (mut technique, params, technique_span) = check_technique(src, self.technique.as_ref(), &material)?;
        if model_materials.is_some() && self.technique.is_none() {
            // The model's own default: each part normal-mapped where its material has a map.
            technique = Technique::Normal;
        }
        let (shadows, shadow_span) = match &self.shadows {
            None => (Shadows::None, at_start()),
            Some(s) => (check_shadows(src, s.get_ref())?, s.get_ref().kind.span()),
        };
        let options = check_options(src, self.technique.as_ref().map(S::get_ref), self.shadows.as_ref().map(S::get_ref), shadows)?;
        let mut lights = Vec::new();
        for l in &self.light {
            lights.push(check_light(src, l)?);
        }
        if lights.is_empty() {
            lights.push(default_light());
        }
        let camera = match &self.camera {
            None => default_camera(),
            Some(c) => check_camera(src, c)?,
        };
        let size = check_output(src, self.output.as_ref())?;

        let scene = Scene {
            path: src.path.to_path_buf(),
            mesh,
            material,
            technique,
            params,
            shadows,
            options,
            lights: Lights { lights, ..default_lights() },
            camera,
            size,
            model_materials,
        };
        if let Some(message) = scene.conflict() {
            // Point at what asked for the impossible: shadows when they are the problem, else the
            // technique.
            let shadow_problem = {
                let mut s = scene.clone();
                s.shadows = Shadows::None;
                s.conflict().is_none()
            };
            let span = if shadow_problem { shadow_span } else { technique_span };
            return Err(src.invalid(&span, message));
        }
        Ok(scene)
    }
}

/// `[materials.X]` tables: the glTF mesh drawn with its own materials, heights named for some.
fn check_model_materials(
    src: &Source<'_>,
    raw: Option<&S<std::collections::BTreeMap<String, S<RawModelMaterial>>>>,
    mesh: &MeshSource,
    material: Option<&S<RawMaterial>>,
) -> Result<Option<Vec<HeightOverride>>, SceneError> {
    let Some(tables) = raw else { return Ok(None) };
    if !matches!(mesh, MeshSource::Gltf { .. }) {
        return Err(src.invalid(&tables.span(), "[materials] names a glTF mesh's own materials; it needs [mesh] gltf = \"FILE\""));
    }
    if let Some(m) = material {
        return Err(src.invalid(
            &m.span(),
            "[material] draws the whole mesh with one material, [materials] with the glTF file's own: give one of them",
        ));
    }
    let mut out = Vec::new();
    for (name, t) in tables.get_ref() {
        let raw = t.get_ref();
        let key = format!("materials.\"{name}\"");
        let height_map = raw.height_map.as_ref().map(|h| file(src, h, &format!("{key}.height_map"))).transpose()?;
        let amplitude = match &raw.amplitude {
            None => None,
            // As [material]'s amplitude: any finite depth, however tall.
            Some(a) => {
                let x = *a.get_ref();
                if !(x.is_finite() && x >= 0.0) {
                    return Err(src.invalid(&a.span(), format!("{key}.amplitude must be finite and >= 0, got {x}")));
                }
                Some(x)
            }
        };
        if raw.depth.is_some() && height_map.is_none() {
            return Err(src.invalid(&t.span(), format!("{key}: `depth` describes a height_map; the table has none")));
        }
        out.push(HeightOverride { material: MaterialKey::parse(name), height_map, depth: raw.depth.unwrap_or(false), amplitude });
    }
    Ok(Some(out))
}

fn check_mesh(src: &Source<'_>, mesh: Option<&S<RawMesh>>) -> Result<MeshSource, SceneError> {
    let Some(m) = mesh else { return Ok(MeshSource::Primitive(Primitive::Sphere)) };
    let raw = m.get_ref();
    match (&raw.primitive, &raw.gltf) {
        (Some(p), None) => Ok(MeshSource::Primitive(choice(
            src,
            p,
            "mesh.primitive",
            &[
                ("sphere", Primitive::Sphere),
                ("plane", Primitive::Plane),
                ("cube", Primitive::Cube),
                ("torus", Primitive::Torus),
            ],
        )?)),
        (None, Some(g)) => {
            let path = file(src, g, "mesh.gltf")?;
            let info = relief_io::gltf::probe(&path)?;
            Ok(MeshSource::Gltf { path, info })
        }
        (Some(_), Some(g)) => Err(src.invalid(&g.span(), "[mesh] takes either `primitive` or `gltf`, not both")),
        (None, None) => Err(src.invalid(
            &m.span(),
            "[mesh] needs `primitive = \"sphere\"` (or plane, cube, torus) or `gltf = \"FILE\"`",
        )),
    }
}

/// The technique, its step counts, and where it was named (for messages).
fn check_technique(
    src: &Source<'_>,
    technique: Option<&S<RawTechnique>>,
    material: &MaterialSource,
) -> Result<(Technique, TechniqueParams, Range<usize>), SceneError> {
    let Some(t) = technique else {
        let t = if material.height != HeightSource::None || material.normal_map.is_some() || material.normal_from_mesh.is_some() {
            Technique::Normal
        } else {
            Technique::None
        };
        return Ok((t, TechniqueParams::default(), at_start()));
    };
    let raw = t.get_ref();
    let tech = Technique::from_name(raw.name.get_ref()).ok_or_else(|| {
        let names: Vec<String> = Technique::ALL.iter().map(|t| format!("`{t}`")).collect();
        src.invalid(&raw.name.span(), format!("technique `{}` is not one of {}", raw.name.get_ref(), names.join(", ")))
    })?;
    let mut p = TechniqueParams::default();
    if tech == Technique::MaxMip {
        p.steps = 64;
    }
    for (key, value, slot) in [
        ("steps", &raw.steps, &mut p.steps),
        ("min_steps", &raw.min_steps, &mut p.min_steps),
        ("max_steps", &raw.max_steps, &mut p.max_steps),
        ("refine_steps", &raw.refine_steps, &mut p.refine_steps),
    ] {
        if let Some(v) = value {
            if !tech.params().contains(&key) {
                let uses = if tech.params().is_empty() {
                    "takes no step counts".to_string()
                } else {
                    format!("reads only {}", tech.params().join(", "))
                };
                return Err(src.invalid(&v.span(), format!("technique `{tech}` has no `{key}`: it {uses}")));
            }
            let n = *v.get_ref();
            if !(1..=1024).contains(&n) {
                return Err(src.invalid(&v.span(), format!("{key} must be in 1..=1024, got {n}")));
            }
            *slot = n;
        }
    }
    if p.min_steps > p.max_steps {
        let span = raw.min_steps.as_ref().map_or(raw.name.span(), |s| s.span());
        return Err(src.invalid(&span, format!("min_steps ({}) exceeds max_steps ({})", p.min_steps, p.max_steps)));
    }
    Ok((tech, p, raw.name.span()))
}

/// The renderer switches of `[technique]` and `[shadows]` ([`RenderOptions`]).
fn check_options(
    src: &Source<'_>,
    technique: Option<&RawTechnique>,
    shadows_raw: Option<&RawShadows>,
    shadows: Shadows,
) -> Result<RenderOptions, SceneError> {
    let mut o = RenderOptions::default();
    if let Some(t) = technique {
        o.depth_offset = t.depth_offset.unwrap_or(false);
        o.silhouette = t.silhouette.unwrap_or(false);
        o.mip_steps = t.mip_steps.unwrap_or(false);
        if let Some(f) = &t.fade {
            let [start, end] = *f.get_ref();
            if !(start.is_finite() && end.is_finite() && start >= 0.0 && start < end) {
                return Err(src.invalid(&f.span(), format!("technique.fade = [start, end] needs finite 0 <= start < end, got [{start}, {end}]")));
            }
            o.fade = Some((start, end));
        }
    }
    if let Some(raw) = shadows_raw {
        let horizon = matches!(shadows, Shadows::Horizon { .. });
        if let Some(p) = &raw.parallax {
            if !horizon {
                return Err(src.invalid(&p.span(), "`shadows.parallax` adds parallax self-shadowing to horizon shadows (kind = \"horizon\"); kind = \"parallax\" alone marches already"));
            }
            o.parallax_shadows = *p.get_ref();
        }
        if let Some(f) = &raw.format {
            if !horizon {
                return Err(src.invalid(&f.span(), "`shadows.format` is the horizon map's storage (kind = \"horizon\")"));
            }
            let formats: Vec<(&str, HorizonFormat)> = HorizonFormat::ALL.iter().map(|f| (f.name(), *f)).collect();
            o.horizon_format = choice(src, f, "shadows.format", &formats)?;
        }
    }
    Ok(o)
}

fn check_shadows(src: &Source<'_>, raw: &RawShadows) -> Result<Shadows, SceneError> {
    #[derive(Clone, Copy)]
    enum K {
        None,
        Parallax,
        Horizon,
    }
    let kind =
        choice(src, &raw.kind, "shadows.kind", &[("none", K::None), ("parallax", K::Parallax), ("horizon", K::Horizon)])?;
    let only_horizon = |span: Option<Range<usize>>, name: &str| -> Result<(), SceneError> {
        match span {
            Some(span) => Err(src.invalid(&span, format!("`{name}` belongs to horizon shadows (kind = \"horizon\")"))),
            None => Ok(()),
        }
    };
    if !matches!(kind, K::Horizon) {
        only_horizon(raw.directions.as_ref().map(S::span), "directions")?;
        only_horizon(raw.max_distance.as_ref().map(S::span), "max_distance")?;
        only_horizon(raw.azimuth_samples.as_ref().map(S::span), "azimuth_samples")?;
    }
    Ok(match kind {
        K::None => {
            if let Some(s) = &raw.softness {
                return Err(src.invalid(&s.span(), "`softness` needs shadows (kind = \"parallax\" or \"horizon\")"));
            }
            Shadows::None
        }
        K::Parallax => Shadows::Parallax { softness: ranged(src, &raw.softness, "shadows.softness", 0.0, 1.0, 0.05)? },
        K::Horizon => {
            let directions = match &raw.directions {
                None => 8,
                Some(d) if [4, 8, 16].contains(d.get_ref()) => *d.get_ref(),
                Some(d) => {
                    return Err(src.invalid(&d.span(), format!("shadows.directions must be 4, 8 or 16, got {}", d.get_ref())));
                }
            };
            let max_distance = match &raw.max_distance {
                None => None,
                Some(_) => Some(ranged(src, &raw.max_distance, "shadows.max_distance", 1e-6, 1e6, 1.0)?),
            };
            let azimuth_samples = match &raw.azimuth_samples {
                None => 1,
                Some(a) if (1..=16).contains(a.get_ref()) => *a.get_ref(),
                Some(a) => {
                    return Err(src.invalid(&a.span(), format!("shadows.azimuth_samples must be 1 to 16, got {}", a.get_ref())));
                }
            };
            Shadows::Horizon {
                directions,
                softness: ranged(src, &raw.softness, "shadows.softness", 0.0, 1.0, 0.05)?,
                max_distance,
                azimuth_samples,
            }
        }
    })
}

/// One `[[light]]`, as the renderer takes it: the scene file gives the direction a directional
/// light travels and an intensity; the renderer wants the direction towards the light and the
/// intensity folded into the colour.
fn check_light(src: &Source<'_>, l: &S<RawLight>) -> Result<Light, SceneError> {
    let raw = l.get_ref();
    #[derive(Clone, Copy)]
    enum K {
        Directional,
        Point,
    }
    let kind = choice(src, &raw.kind, "light.kind", &[("directional", K::Directional), ("point", K::Point)])?;
    let color = color(src, &raw.color, "light.color")?;
    let intensity = ranged(src, &raw.intensity, "light.intensity", 0.0, 1e6, 1.0)?;
    Ok(match kind {
        K::Directional => {
            if let Some(p) = &raw.position {
                return Err(src.invalid(&p.span(), "a directional light has a `direction`, not a `position`"));
            }
            let d = raw.direction.as_ref().ok_or_else(|| {
                src.invalid(&l.span(), "a directional light needs `direction = [x, y, z]` (the way its light travels)")
            })?;
            let v = vec3(src, d, "light.direction")?;
            if v.length_squared() < 1e-12 {
                return Err(src.invalid(&d.span(), "light.direction must not be zero"));
            }
            Light::Directional { towards: -v.normalize(), color: color * intensity }
        }
        K::Point => {
            if let Some(d) = &raw.direction {
                return Err(src.invalid(&d.span(), "a point light has a `position`, not a `direction`"));
            }
            let p = raw.position.as_ref().ok_or_else(|| src.invalid(&l.span(), "a point light needs `position = [x, y, z]`"))?;
            Light::Point { position: vec3(src, p, "light.position")?, color: color * intensity }
        }
    })
}

fn check_camera(src: &Source<'_>, c: &RawCamera) -> Result<Camera, SceneError> {
    let mut camera = default_camera();
    if let Some(v) = &c.eye {
        camera.eye = vec3(src, v, "camera.eye")?;
    }
    if let Some(v) = &c.target {
        camera.target = vec3(src, v, "camera.target")?;
    }
    if let Some(v) = &c.up {
        camera.up = vec3(src, v, "camera.up")?;
    }
    if let Some(f) = &c.fov {
        let x = *f.get_ref();
        if !(x.is_finite() && x > 0.0 && x < 180.0) {
            return Err(src.invalid(&f.span(), format!("camera.fov must be in (0, 180) degrees, got {x}")));
        }
        camera.fov_y = x.to_radians();
    }
    let view = camera.target - camera.eye;
    let span = c.eye.as_ref().or(c.target.as_ref()).map_or(at_start(), |s| s.span());
    if view.length_squared() < 1e-12 {
        return Err(src.invalid(&span, "camera.eye and camera.target are the same point"));
    }
    if camera.up.cross(view).length_squared() < 1e-12 * view.length_squared() * camera.up.length_squared().max(1e-30) {
        let span = c.up.as_ref().map_or(span, |s| s.span());
        return Err(src.invalid(&span, "camera.up is zero or parallel to the view direction"));
    }
    Ok(camera)
}

fn check_output(src: &Source<'_>, output: Option<&RawOutput>) -> Result<(u32, u32), SceneError> {
    let Some(s) = output.and_then(|o| o.size.as_ref()) else { return Ok(DEFAULT_SIZE) };
    let [w, h] = *s.get_ref();
    if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
        return Err(src.invalid(&s.span(), format!("output.size must be within 1..=16384 on each side, got {w}x{h}")));
    }
    Ok((w, h))
}

fn check_material(src: &Source<'_>, m: &S<RawMaterial>) -> Result<MaterialSource, SceneError> {
    let raw = m.get_ref();
    let albedo = match (&raw.albedo, &raw.albedo_texture) {
        (Some(_), Some(t)) => return Err(src.invalid(&t.span(), "material takes `albedo` or `albedo_texture`, not both")),
        (Some(c), None) => {
            let c = color(src, &Some(c.clone()), "material.albedo")?;
            Albedo::Color(c)
        }
        (None, Some(t)) => Albedo::Texture(file(src, t, "material.albedo_texture")?),
        (None, None) => Albedo::Color(Vec3::splat(0.8)),
    };
    let height = match (&raw.height_map, &raw.procedural) {
        (Some(_), Some(p)) => {
            return Err(src.invalid(&p.span(), "material takes `height_map` or [material.procedural], not both"));
        }
        (Some(h), None) => HeightSource::File(file(src, h, "material.height_map")?),
        (None, Some(p)) => check_procedural(src, p)?,
        (None, None) => HeightSource::None,
    };
    let height = match &raw.height {
        None => height,
        Some(h) => {
            choice(src, h, "material.height", &[("from-normal-map", ())])?;
            if height != HeightSource::None {
                return Err(src.invalid(&h.span(), "`height = \"from-normal-map\"` stands for a height_map or [material.procedural]; give one"));
            }
            if raw.normal_map.is_none() {
                return Err(src.invalid(&h.span(), "`height = \"from-normal-map\"` integrates material.normal_map; the material has none"));
            }
            if raw.depth.is_some() {
                return Err(src.invalid(&h.span(), "`depth` describes a height_map file, not heights from a normal map"));
            }
            HeightSource::FromNormalMap
        }
    };
    if raw.depth.is_some() && matches!(height, HeightSource::Procedural { .. }) {
        return Err(src.invalid(&m.span(), "`depth` describes a height_map file; procedural heights are always heights"));
    }
    let amplitude = match &raw.amplitude {
        None => 0.05,
        Some(a) => {
            let x = *a.get_ref();
            if !(x.is_finite() && x >= 0.0) {
                return Err(src.invalid(&a.span(), format!("material.amplitude must be finite and >= 0, got {x}")));
            }
            x
        }
    };
    let edge = match &raw.edge {
        None => Edge::Wrap,
        Some(e) => choice(src, e, "material.edge", &Edge::ALL.map(|e| (e.name(), e)))?,
    };
    let y_down = match &raw.normal_y {
        None => false,
        Some(y) => {
            if raw.normal_map.is_none() {
                return Err(src.invalid(&y.span(), "`normal_y` describes a supplied normal_map; the scene has none"));
            }
            choice(src, y, "material.normal_y", &[("up", false), ("down", true)])?
        }
    };
    let normal_map = match &raw.normal_map {
        None => None,
        Some(n) => Some(NormalMapFile { path: file(src, n, "material.normal_map")?, y_down }),
    };
    let normal_from_mesh = match &raw.normal_from_mesh {
        None => {
            if let Some(n) = &raw.normal_size {
                return Err(src.invalid(&n.span(), "`normal_size` describes a normal_from_mesh bake; the scene has none"));
            }
            None
        }
        Some(m) => {
            if raw.normal_map.is_some() {
                return Err(src.invalid(&m.span(), "material takes `normal_map` or `normal_from_mesh`, not both"));
            }
            let size = match &raw.normal_size {
                None => 1024,
                Some(n) => {
                    let v = *n.get_ref();
                    if !(1..=16384).contains(&v) {
                        return Err(src.invalid(&n.span(), "`material.normal_size` must be 1 to 16384 texels"));
                    }
                    v
                }
            };
            Some(NormalFromMesh { path: file(src, m, "material.normal_from_mesh")?, size })
        }
    };
    let normal_filter = match &raw.normal_filter {
        None => Filter::Sobel3,
        Some(f) => {
            let names: Vec<(&str, Filter)> = Filter::ALL.iter().map(|f| (f.name(), *f)).collect();
            choice(src, f, "material.normal_filter", &names)?
        }
    };
    let shading = match &raw.shading {
        None => Shading::BlinnPhong,
        Some(s) => {
            let names: Vec<(&str, Shading)> = Shading::ALL.iter().map(|s| (s.name(), *s)).collect();
            choice(src, s, "material.shading", &names)?
        }
    };
    let pbr_only = [("metallic", &raw.metallic), ("roughness", &raw.roughness)];
    let blinn_only = [("specular", &raw.specular), ("shininess", &raw.shininess)];
    let (unused, needs) = if shading == Shading::Pbr { (&blinn_only, "blinn-phong") } else { (&pbr_only, "pbr") };
    if let Some((key, Some(v))) = unused.iter().find(|(_, v)| v.is_some()) {
        return Err(src.invalid(&v.span(), format!("`material.{key}` applies to shading = \"{needs}\" only")));
    }
    let defaults = MaterialSource::default();
    Ok(MaterialSource {
        albedo,
        shading,
        metallic: ranged(src, &raw.metallic, "material.metallic", 0.0, 1.0, defaults.metallic)?,
        roughness: ranged(src, &raw.roughness, "material.roughness", 0.0, 1.0, defaults.roughness)?,
        height,
        depth: raw.depth.unwrap_or(false),
        amplitude,
        edge,
        normal_map,
        normal_from_mesh,
        model_normal: None,
        normal_filter,
        specular: ranged(src, &raw.specular, "material.specular", 0.0, 100.0, 0.5)?,
        shininess: ranged(src, &raw.shininess, "material.shininess", 1.0, 10000.0, 32.0)?,
        uv_scale: ranged(src, &raw.uv_scale, "material.uv_scale", 1e-3, 1e4, 1.0)?,
    })
}

fn check_procedural(src: &Source<'_>, p: &S<RawProcedural>) -> Result<HeightSource, SceneError> {
    let raw = p.get_ref();
    let size = match &raw.size {
        None => 512,
        Some(s) => {
            let n = *s.get_ref();
            if !(1..=8192).contains(&n) {
                return Err(src.invalid(&s.span(), format!("procedural size must be in 1..=8192, got {n}")));
            }
            n
        }
    };
    let count = [raw.bricks.is_some(), raw.noise.is_some(), raw.rocks.is_some(), raw.bumps.is_some(), raw.waves.is_some()]
        .iter()
        .filter(|b| **b)
        .count();
    if count != 1 {
        return Err(src.invalid(
            &p.span(),
            format!(
                "[material.procedural] needs exactly one generator table (bricks, noise, rocks, bumps or waves), found {count}"
            ),
        ));
    }
    let unit = |v: &Option<S<f32>>, key: &str, d: f32| ranged(src, v, key, 0.0, 1.0, d);
    let generator = if let Some(b) = &raw.bricks {
        let d = Bricks::default();
        Generator::Bricks(Bricks {
            columns: b.columns.unwrap_or(d.columns).max(1),
            rows: b.rows.unwrap_or(d.rows).max(1),
            mortar: unit(&b.mortar, "bricks.mortar", d.mortar)?,
            mortar_depth: unit(&b.mortar_depth, "bricks.mortar_depth", d.mortar_depth)?,
            bevel: unit(&b.bevel, "bricks.bevel", d.bevel)?,
            jitter: unit(&b.jitter, "bricks.jitter", d.jitter)?,
            seed: b.seed.unwrap_or(d.seed),
        })
    } else if let Some(n) = &raw.noise {
        let d = Noise::default();
        let octaves = match &n.octaves {
            Some(o) if !(1..=16).contains(o.get_ref()) => {
                return Err(src.invalid(&o.span(), format!("noise.octaves must be in 1..=16, got {}", o.get_ref())));
            }
            Some(o) => *o.get_ref(),
            None => d.octaves,
        };
        Generator::Noise(Noise {
            frequency: n.frequency.unwrap_or(d.frequency).max(1),
            octaves,
            gain: unit(&n.gain, "noise.gain", d.gain)?,
            seed: n.seed.unwrap_or(d.seed),
        })
    } else if let Some(r) = &raw.rocks {
        let d = Rocks::default();
        Generator::Rocks(Rocks {
            cells: r.cells.unwrap_or(d.cells).max(1),
            roundness: ranged(src, &r.roundness, "rocks.roundness", 1e-3, 1.0, d.roundness)?,
            jitter: unit(&r.jitter, "rocks.jitter", d.jitter)?,
            roughness: unit(&r.roughness, "rocks.roughness", d.roughness)?,
            seed: r.seed.unwrap_or(d.seed),
        })
    } else if let Some(b) = &raw.bumps {
        let d = Bumps::default();
        Generator::Bumps(Bumps {
            columns: b.columns.unwrap_or(d.columns).max(1),
            rows: b.rows.unwrap_or(d.rows).max(1),
            radius: ranged(src, &b.radius, "bumps.radius", 1e-3, 0.5, d.radius)?,
            jitter: unit(&b.jitter, "bumps.jitter", d.jitter)?,
            seed: b.seed.unwrap_or(d.seed),
        })
    } else if let Some(w) = &raw.waves {
        let shape = match &w.shape {
            None => WaveShape::Product,
            Some(s) => choice(src, s, "waves.shape", &[("product", WaveShape::Product), ("sum", WaveShape::Sum)])?,
        };
        Generator::Waves(Waves { frequency_u: w.frequency_u.unwrap_or(4), frequency_v: w.frequency_v.unwrap_or(4), shape })
    } else {
        // Counted above; kept as an error rather than a panic should the two ever disagree.
        return Err(src.invalid(&p.span(), "[material.procedural] needs a generator table"));
    };
    Ok(HeightSource::Procedural { generator, size })
}
