//! From a planned, baked scene to what `relief-render` draws: its meshes, material, camera and
//! lights.
//!
//! [`prepare`] reads the maps of a [`Baked`] run (the cache's or fresh bakes) for one scene of a
//! [`Plan`] and builds a [`Prepared`] scene; [`Prepared::render`] uploads it and draws it.
//! Scene files state the mesh in their own terms (the plane is a unit quad in the XZ plane facing
//! `+y`), so the mapping to the renderer's shapes is made here, once.
//!
//! Mesh tangents are not taken from the plan's bakes: the renderer computes MikkTSpace tangents
//! itself for a glTF primitive without them; nor is the ambient-occlusion map, which only exports
//! carry (see [`skip_for_render`]).

use std::path::Path;

use glam::{Mat4, Vec2, Vec3};
use relief_field::{HeightField, Surface};
use relief_render::{
    ColorMap, ConeMap, GpuMaterial, GpuMesh, HorizonMaps, Light as RLight, Lights, Material as RMaterial, Mesh as RMesh,
    MinMaxPyramid, NormalMap, ParallaxParams, RelaxedConeMap, RenderError, Renderer, RgbaImage, Technique as RTechnique,
};

use crate::bake::Baked;
use crate::cache::Map;
use crate::plan::{Bake, Plan, Product, SceneMaps};
use crate::{Albedo, Light, Mesh, Primitive, Scene, Shadows, Technique};

/// Why a baked scene could not be turned into a picture.
#[derive(Debug, thiserror::Error)]
pub enum RenderSceneError {
    /// The renderer refused (no adapter, bad size, invalid map...).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A baked map or a file the scene names is not what the renderer needs.
    #[error("{what}: {message}")]
    Map {
        /// Which map or file.
        what: String,
        /// Why.
        message: String,
    },
    /// The scene index is not in the plan.
    #[error("the plan has {scenes} scene(s), not scene {index}")]
    NoSuchScene {
        /// Asked for.
        index: usize,
        /// Planned.
        scenes: usize,
    },
}

fn map_error(what: impl Into<String>, message: impl ToString) -> RenderSceneError {
    RenderSceneError::Map { what: what.into(), message: message.to_string() }
}

/// Whether a bake of the plan is left out when rendering, so that a render pays only for what it
/// draws: mesh tangents, which the renderer computes itself (MikkTSpace) when it loads a glTF
/// primitive without them, and the ambient-occlusion map, which only exports carry (the renderer
/// reads the horizon maps themselves). Pass it to [`crate::execute_except`].
#[must_use]
pub fn skip_for_render(bake: &Bake) -> bool {
    matches!(bake.product, Product::Tangents | Product::AmbientOcclusion)
}

/// The renderer's technique for a scene's.
#[must_use]
pub fn technique(t: Technique) -> RTechnique {
    match t {
        Technique::None | Technique::Normal => RTechnique::NormalMapping,
        Technique::Offset => RTechnique::Offset,
        Technique::OffsetLimited => RTechnique::OffsetLimiting,
        Technique::Steep => RTechnique::Steep,
        Technique::Pom => RTechnique::Occlusion,
        Technique::Relief => RTechnique::Relief,
        Technique::Secant => RTechnique::Secant,
        Technique::Cone => RTechnique::Cone,
        Technique::RelaxedCone => RTechnique::RelaxedCone,
        Technique::MaxMip => RTechnique::MaximumMipmap,
    }
}

/// The renderer's camera for a scene's.
#[must_use]
pub fn camera(scene: &Scene) -> relief_render::Camera {
    let c = scene.camera;
    let mut cam = relief_render::Camera::looking_at(c.eye, c.target);
    cam.up = c.up;
    cam.fov_y = c.fov_degrees.to_radians();
    cam
}

/// The renderer's lights: scene lights give the direction they travel, the renderer wants the
/// direction towards the light; intensity is folded into the colour.
#[must_use]
pub fn lights(scene: &Scene) -> Lights {
    let lights = scene
        .lights
        .iter()
        .map(|l| match *l {
            Light::Directional { direction, color, intensity } => {
                RLight::Directional { towards: -direction, color: color * intensity }
            }
            Light::Point { position, color, intensity } => RLight::Point { position, color: color * intensity },
        })
        .collect();
    Lights { lights, ..Lights::default() }
}

/// The meshes of a scene with their object-to-world transform, UVs scaled by the material's
/// `uv_scale`.
///
/// # Errors
/// [`RenderSceneError::Render`] when a glTF primitive cannot be loaded.
pub fn meshes(scene: &Scene) -> Result<Vec<(RMesh, Mat4)>, RenderSceneError> {
    let parts = match &scene.mesh {
        Mesh::Primitive(p) => {
            let (mesh, transform) = match p {
                Primitive::Sphere => (RMesh::uv_sphere(64, 32), Mat4::IDENTITY),
                // The renderer's plane is side 2 in xy facing +z; the scene's is a unit quad in xz
                // facing +y. Turning +z to +y sends +v to -z: the top of the picture lies far.
                Primitive::Plane => (
                    RMesh::plane(),
                    Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2) * Mat4::from_scale(Vec3::splat(0.5)),
                ),
                Primitive::Cube => (RMesh::cube(), Mat4::from_scale(Vec3::splat(0.5))),
                Primitive::Torus => (RMesh::torus(64, 32, false), Mat4::IDENTITY),
            };
            vec![(mesh, transform)]
        }
        Mesh::Gltf { path, info } => {
            // Every primitive where the file's scene places its mesh (glTF's frame, +y up, is the
            // scene's), each mesh loaded once however many nodes show it.
            let file = relief_io::gltf::GltfFile::read(path).map_err(|e| map_error(path.display().to_string(), e))?;
            let instances = file.mesh_instances().map_err(|e| map_error(path.display().to_string(), e))?;
            let mut parts = Vec::new();
            for p in &info.primitives {
                let placed: Vec<Mat4> = instances.iter().filter(|i| i.mesh == p.mesh).map(|i| i.transform).collect();
                if placed.is_empty() {
                    continue;
                }
                let mesh = RMesh::from_gltf(path, p.mesh, p.primitive)?;
                parts.extend(placed.into_iter().map(|t| (mesh.clone(), t)));
            }
            if parts.is_empty() {
                return Err(map_error(path.display().to_string(), "the file's scene places none of its meshes"));
            }
            parts
        }
    };
    let scale = scene.material.uv_scale;
    if scale == 1.0 {
        return Ok(parts);
    }
    parts
        .into_iter()
        .map(|(m, t)| -> Result<(RMesh, Mat4), RenderSceneError> {
            // A uniform UV scale keeps the tangent frame's directions, so the tangents stay.
            let vertices = m
                .vertices()
                .iter()
                .map(|v| relief_render::Vertex { uv: [v.uv[0] * scale, v.uv[1] * scale], ..*v })
                .collect();
            Ok((RMesh::new(vertices, m.indices().to_vec())?, t))
        })
        .collect()
}

fn baked<'a>(baked: &'a Baked, index: Option<usize>, what: &str) -> Result<Option<&'a [Map]>, RenderSceneError> {
    let Some(i) = index else { return Ok(None) };
    match baked.maps.get(i) {
        Some(m) if !m.is_empty() => Ok(Some(m.as_slice())),
        _ => Err(map_error(what, "the run holds no maps for it")),
    }
}

fn first<'a>(maps: &'a [Map], what: &str, channels: u32) -> Result<&'a Map, RenderSceneError> {
    let m = maps.first().ok_or_else(|| map_error(what, "no map"))?;
    if m.channels != channels {
        return Err(map_error(what, format!("{} channels, expected {channels}", m.channels)));
    }
    Ok(m)
}

fn read_image(path: &Path, what: &str) -> Result<relief_io::Raster, RenderSceneError> {
    relief_io::read_raster(path, &relief_io::Limits::default()).map_err(|e| map_error(what, e))
}

fn albedo_map(path: &Path) -> Result<ColorMap, RenderSceneError> {
    let r = read_image(path, "albedo texture")?;
    let c = usize::from(r.channels);
    let byte = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    // relief-io already put row 0 at v = 0; grey and grey-alpha images become RGB.
    let texels = r
        .data
        .chunks_exact(c.max(1))
        .map(|t| match c {
            1 => [byte(t[0]), byte(t[0]), byte(t[0]), 255],
            2 => [byte(t[0]), byte(t[0]), byte(t[0]), byte(t[1])],
            3 => [byte(t[0]), byte(t[1]), byte(t[2]), 255],
            _ => [byte(t[0]), byte(t[1]), byte(t[2]), byte(t[3])],
        })
        .collect();
    Ok(ColorMap::new(r.width, r.height, texels)?)
}

fn supplied_normal_map(path: &Path, y_down: bool) -> Result<NormalMap, RenderSceneError> {
    let r = read_image(path, "normal map")?;
    if r.channels < 3 {
        return Err(map_error(format!("normal map {}", path.display()), format!("{} channels, need RGB", r.channels)));
    }
    let rgb: Vec<[f32; 3]> = r
        .data
        .chunks_exact(usize::from(r.channels))
        // A Y- (DirectX) map points green down v: mirror it into relief's Y+.
        .map(|t| [t[0], if y_down { 1.0 - t[1] } else { t[1] }, t[2]])
        .collect();
    Ok(NormalMap::from_encoded(r.width, r.height, &rgb)?)
}

/// `map` (one level) with its mip chain, so a minified normal map is filtered, not aliased: each
/// level holds the unnormalised mean of the level-0 normals it covers (relief-normal's
/// `mip_chain`), whose shortening below 1 where they disagree is what the renderer's Toksvig
/// gloss correction reads.
fn with_mips(map: NormalMap) -> Result<NormalMap, RenderSceneError> {
    let (w, h) = map.size();
    let level0 = relief_normal::NormalMap::new(w, h, map.levels()[0].clone())
        .map_err(|e| map_error("normal map", e))?;
    let levels = level0
        .mip_chain()
        .iter()
        .map(|l| l.normals.as_slice().iter().zip(&l.length).map(|(&n, &len)| n * len).collect())
        .collect();
    Ok(NormalMap::with_mips(w, h, levels)?)
}

/// The renderer's material for one planned scene, from the maps of `run`.
///
/// # Errors
/// [`RenderSceneError::Map`] when a map the plan names is missing or has the wrong shape, or a
/// file the scene names cannot be read; [`RenderSceneError::Render`] when the renderer refuses a map.
pub fn material(scene: &Scene, maps: &SceneMaps, run: &Baked) -> Result<RMaterial, RenderSceneError> {
    let m = &scene.material;
    let mut out = RMaterial {
        specular: Vec3::splat(m.specular),
        shininess: m.shininess,
        technique: technique(scene.technique),
        edge: m.edge,
        ..RMaterial::default()
    };
    match &m.albedo {
        Albedo::Color(c) => out.albedo = *c,
        Albedo::Texture(path) => {
            out.albedo = Vec3::ONE;
            out.albedo_map = Some(albedo_map(path)?);
        }
    }
    if let Some(hm) = baked(run, maps.height, "height field")? {
        let h = first(hm, "height field", 1)?;
        let field = HeightField::new(h.width, h.height, h.data.clone()).map_err(|e| map_error("height field", e))?;
        out.height = Some(Surface::new(field, m.amplitude, m.edge).map_err(|e| map_error("height field", e))?);
    }
    if scene.technique.uses_normal_map() {
        let level0 = if let Some(file) = &m.normal_map {
            Some(supplied_normal_map(&file.path, file.y_down)?)
        } else if let Some(nm) = baked(run, maps.normal, "normal map")? {
            let n = first(nm, "normal map", 3)?;
            let normals = n.data.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
            Some(NormalMap::new(n.width, n.height, normals)?)
        } else {
            None
        };
        out.normal_map = level0.map(with_mips).transpose()?;
    }
    if let Some(cm) = baked(run, maps.cone, "cone map")? {
        if scene.technique == Technique::RelaxedCone {
            let c = first(cm, "relaxed cone map", 1)?;
            out.relaxed_cone_map = Some(RelaxedConeMap::new(c.width, c.height, c.data.clone())?);
        } else {
            let c = first(cm, "cone map", 2)?;
            let data = c.data.chunks_exact(2).map(|p| [p[0], p[1]]).collect();
            out.cone_map = Some(ConeMap::new(c.width, c.height, data)?);
        }
    }
    if let Some(levels) = baked(run, maps.min_max, "min-max pyramid")? {
        let levels: Vec<(u32, u32, Vec<Vec2>)> = levels
            .iter()
            .map(|l| (l.width, l.height, l.data.chunks_exact(2).map(|p| Vec2::new(p[0], p[1])).collect()))
            .collect();
        out.min_max_pyramid = Some(MinMaxPyramid::new(levels)?);
    }
    let p = &scene.params;
    let mut params = ParallaxParams::default();
    match scene.technique {
        Technique::Steep => params.max_steps = p.steps,
        Technique::Cone | Technique::MaxMip => params.budget = p.steps,
        Technique::RelaxedCone => {
            params.max_steps = p.steps;
            params.refine_steps = p.refine_steps;
        }
        Technique::Pom | Technique::Relief | Technique::Secant => {
            params.min_steps = p.min_steps;
            params.max_steps = p.max_steps.max(p.min_steps);
            params.refine_steps = p.refine_steps;
        }
        _ => {}
    }
    match scene.shadows {
        Shadows::None => {}
        Shadows::Parallax { softness } => {
            params.self_shadow = true;
            // The renderer's hardness is a gain on the deepest blocker: the inverse of a band width.
            params.shadow_hardness = if softness > 1e-3 { (1.0 / softness).min(1e3) } else { 1e3 };
        }
        Shadows::Horizon { directions, softness, .. } => {
            let hz = baked(run, maps.horizon, "horizon maps")?.ok_or_else(|| map_error("horizon maps", "not planned"))?;
            out.horizon_maps = Some(horizon_maps(hz, directions)?);
            out.horizon_softness = softness;
        }
    }
    out.parallax = params;
    out.validate()?;
    Ok(out)
}

/// Horizon maps as the renderer takes them, from the bake's `directions / 4` RGBA maps (channel
/// `c` of map `i` holds azimuth `4 i + c`).
fn horizon_maps(maps: &[Map], directions: u32) -> Result<HorizonMaps, RenderSceneError> {
    let what = "horizon maps";
    let first = maps.first().ok_or_else(|| map_error(what, "no map"))?;
    let (w, h) = (first.width, first.height);
    if directions as usize != 4 * maps.len() || maps.iter().any(|m| m.width != w || m.height != h || m.channels != 4) {
        return Err(map_error(what, format!("{} maps of mixed shapes for {directions} directions", maps.len())));
    }
    let n = w as usize * h as usize;
    let count = directions as usize;
    let mut data = vec![0.0f32; n * count];
    for (i, m) in maps.iter().enumerate() {
        for t in 0..n {
            for c in 0..4 {
                data[t * count + 4 * i + c] = m.data[t * 4 + c];
            }
        }
    }
    Ok(HorizonMaps::new(w, h, directions, data)?)
}

/// A scene ready to upload: meshes, material, camera and lights.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The meshes with their object-to-world transforms.
    pub meshes: Vec<(RMesh, Mat4)>,
    /// The material shared by every mesh.
    pub material: RMaterial,
    /// The camera.
    pub camera: relief_render::Camera,
    /// The lights.
    pub lights: Lights,
}

/// Builds scene `index` of `plan` from the maps of `run` (as [`crate::execute`] returned them).
///
/// # Errors
/// [`RenderSceneError::NoSuchScene`], and as [`material`] and [`meshes`].
pub fn prepare(scene: &Scene, plan: &Plan, index: usize, run: &Baked) -> Result<Prepared, RenderSceneError> {
    let maps = plan.scenes.get(index).ok_or(RenderSceneError::NoSuchScene { index, scenes: plan.scenes.len() })?;
    Ok(Prepared { meshes: meshes(scene)?, material: material(scene, maps, run)?, camera: camera(scene), lights: lights(scene) })
}

impl Prepared {
    /// Uploads the meshes and material and draws a `width x height` picture.
    ///
    /// # Errors
    /// [`RenderSceneError::Render`] as the renderer reports it.
    pub fn render(&self, renderer: &Renderer, width: u32, height: u32) -> Result<RgbaImage, RenderSceneError> {
        let material: GpuMaterial = renderer.upload_material(&self.material)?;
        let mut scene = relief_render::Scene::new(self.camera, self.lights.clone());
        for (mesh, transform) in &self.meshes {
            let gpu: GpuMesh = renderer.upload_mesh(mesh)?;
            scene.add(gpu, material.clone(), *transform);
        }
        Ok(renderer.render(&scene, width, height)?)
    }
}
