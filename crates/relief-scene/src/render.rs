//! From a planned, baked scene to what `relief-render` draws: its meshes, material, camera and
//! lights.
//!
//! [`prepare`] reads the maps of a [`Baked`] run (the cache's or fresh bakes) for one scene of a
//! [`Plan`] and builds a [`Prepared`] scene; [`Prepared::render`] uploads it and draws it.
//! Scene files state the mesh in their own terms (the plane is a unit quad in the XZ plane facing
//! `+y`), so the mapping to the renderer's shapes is made here, once.
//!
//! The plan must be a [`Purpose::Render`] one. Mesh tangents are not in it: the renderer computes
//! MikkTSpace tangents itself for a glTF primitive without them.

use std::path::Path;

use glam::{Mat4, Vec3};
use relief_field::Surface;
use relief_render::{
    ColorMap, DrawMesh, GpuMaterial, GpuMesh, Lights, Material, ParallaxParams, RenderError, Renderer, RgbaImage, Technique,
};

use crate::bake::Baked;
use crate::plan::{Plan, Purpose, SceneMaps};
use crate::product::ProductData;
use crate::{Albedo, MeshSource, Primitive, Scene, Shadows};

/// Why a baked scene could not be turned into a picture.
#[derive(Debug, thiserror::Error)]
pub enum RenderSceneError {
    /// The renderer refused (no adapter, bad size, invalid map...).
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A baked map or a file the scene names is not what the renderer needs.
    #[error("{what}")]
    Map {
        /// Which map or file.
        what: String,
        /// Why.
        #[source]
        source: crate::Cause,
    },
    /// The plan was made for an export: it has no mip chains and may lack what a render reads.
    #[error("the plan was made for an export, not for rendering")]
    NotForRender,
    /// The scene index is not in the plan.
    #[error("the plan has {scenes} scene(s), not scene {index}")]
    NoSuchScene {
        /// Asked for.
        index: usize,
        /// Planned.
        scenes: usize,
    },
}

fn map_error(what: impl Into<String>, source: impl Into<crate::Cause>) -> RenderSceneError {
    RenderSceneError::Map { what: what.into(), source: source.into() }
}

/// The meshes of a scene with their object-to-world transform, UVs scaled by the material's
/// `uv_scale`.
///
/// # Errors
/// [`RenderSceneError::Render`] when a glTF primitive cannot be loaded.
pub fn meshes(scene: &Scene) -> Result<Vec<(DrawMesh, Mat4)>, RenderSceneError> {
    let parts = match &scene.mesh {
        MeshSource::Primitive(p) => {
            let (mesh, transform) = match p {
                Primitive::Sphere => (DrawMesh::uv_sphere(64, 32), Mat4::IDENTITY),
                // The renderer's plane is side 2 in xy facing +z; the scene's is a unit quad in xz
                // facing +y. Turning +z to +y sends +v to -z: the top of the picture lies far.
                Primitive::Plane => (
                    DrawMesh::plane(),
                    Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2) * Mat4::from_scale(Vec3::splat(0.5)),
                ),
                Primitive::Cube => (DrawMesh::cube(), Mat4::from_scale(Vec3::splat(0.5))),
                Primitive::Torus => (DrawMesh::torus(64, 32, false), Mat4::IDENTITY),
            };
            vec![(mesh, transform)]
        }
        MeshSource::Gltf { path, info } => {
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
                let mesh = DrawMesh::from_gltf(path, p.mesh, p.primitive)?;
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
        .map(|(m, t)| -> Result<(DrawMesh, Mat4), RenderSceneError> {
            // A uniform UV scale keeps the tangent frame's directions, so the tangents stay.
            let vertices = m
                .vertices()
                .iter()
                .map(|v| relief_render::Vertex {
                    uv: [v.uv[0] * scale, v.uv[1] * scale],
                    // The drop per square UV unit falls with the square of the repeats.
                    quadric: [v.quadric[0] / (scale * scale), v.quadric[1] / (scale * scale)],
                    ..*v
                })
                .collect();
            Ok((DrawMesh::new(vertices, m.indices().to_vec())?, t))
        })
        .collect()
}

/// The product of bake `index` of `run`, where the plan has one.
fn baked<'a>(run: &'a Baked, index: Option<usize>, what: &str) -> Result<Option<&'a ProductData>, RenderSceneError> {
    let Some(i) = index else { return Ok(None) };
    run.get(i).map(Some).ok_or_else(|| map_error(what, "the run holds no product for it"))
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

/// The renderer's material for one planned scene, from the maps of `run`.
///
/// # Errors
/// [`RenderSceneError::Map`] when a map the plan names is missing or has the wrong shape, or a
/// file the scene names cannot be read; [`RenderSceneError::Render`] when the renderer refuses a map.
pub fn material(scene: &Scene, maps: &SceneMaps, run: &Baked) -> Result<Material, RenderSceneError> {
    let m = &scene.material;
    let mut out = Material {
        shading: m.shading,
        specular: Vec3::splat(m.specular),
        shininess: m.shininess,
        metallic: m.metallic,
        roughness: m.roughness,
        technique: scene.technique,
        edge: m.edge,
        ..Material::default()
    };
    match &m.albedo {
        Albedo::Color(c) => out.albedo = *c,
        Albedo::Texture(path) => {
            out.albedo = Vec3::ONE;
            out.albedo_map = Some(albedo_map(path)?);
        }
    }
    if let Some(p) = baked(run, maps.height, "height field")? {
        let ProductData::Height(field) = p else { return Err(map_error("height field", "the bake is another product")) };
        out.height = Some(Surface::new(field.clone(), m.amplitude, m.edge).map_err(|e| map_error("height field", e))?);
    }
    if scene.technique.uses_normal_map() {
        // The chain's level 0 is the map itself; the renderer takes the levels below it apart,
        // so that a minified map is filtered and Toksvig reads the means' shortening.
        match baked(run, maps.normal_mips, "normal map mip chain")? {
            Some(ProductData::NormalMips(levels)) => {
                let (first, rest) = levels.split_first().ok_or_else(|| map_error("normal map mip chain", "no levels"))?;
                out.normal_map = Some(first.normals.clone());
                out.normal_mips = rest.to_vec();
            }
            Some(_) => return Err(map_error("normal map mip chain", "the bake is another product")),
            None => {}
        }
    }
    match baked(run, maps.cone, "cone map")? {
        Some(ProductData::RelaxedConeMap(c)) => out.relaxed_cone_map = Some(c.clone()),
        Some(ProductData::ConeMap(c)) => out.cone_map = Some(c.clone()),
        Some(_) => return Err(map_error("cone map", "the bake is another product")),
        None => {}
    }
    match baked(run, maps.min_max, "min-max pyramid")? {
        Some(ProductData::MinMaxPyramid(p)) => out.min_max_pyramid = Some(p.clone()),
        Some(_) => return Err(map_error("min-max pyramid", "the bake is another product")),
        None => {}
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
        Technique::SlopeIterated => params.refine_steps = p.refine_steps,
        Technique::Occlusion | Technique::Relief | Technique::Secant | Technique::CurvedRelief => {
            params.min_steps = p.min_steps;
            params.max_steps = p.max_steps.max(p.min_steps);
            params.refine_steps = p.refine_steps;
        }
        _ => {}
    }
    // The renderer's hardness is a gain on the deepest blocker: the inverse of a band width.
    let hardness = |softness: f32| if softness > 1e-3 { (1.0 / softness).min(1e3) } else { 1e3 };
    match scene.shadows {
        Shadows::None => {}
        Shadows::Parallax { softness } => {
            params.self_shadow = true;
            params.shadow_hardness = hardness(softness);
        }
        Shadows::Horizon { softness, .. } => {
            let Some(ProductData::HorizonMap(hz)) = baked(run, maps.horizon, "horizon maps")? else {
                return Err(map_error("horizon maps", "not planned"));
            };
            out.horizon_map = Some(hz.clone());
            out.horizon_softness = softness;
            out.horizon_format = scene.options.horizon_format;
            // Both shadows at once: the march's band is the horizon's softness in height units.
            if scene.options.parallax_shadows {
                params.self_shadow = true;
                params.shadow_hardness = hardness(softness);
            }
        }
    }
    let o = &scene.options;
    params.depth_offset = o.depth_offset;
    params.silhouette = o.silhouette;
    params.mip_steps = o.mip_steps;
    params.fade = o.fade.map(|(start, end)| relief_parallax::Fade { start, end });
    out.parallax = params;
    out.validate()?;
    Ok(out)
}

/// A scene ready to upload: meshes, material, camera and lights.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The meshes with their object-to-world transforms.
    pub meshes: Vec<(DrawMesh, Mat4)>,
    /// The material shared by every mesh.
    pub material: Material,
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
    if plan.purpose != Purpose::Render {
        return Err(RenderSceneError::NotForRender);
    }
    let maps = plan.scenes.get(index).ok_or(RenderSceneError::NoSuchScene { index, scenes: plan.scenes.len() })?;
    Ok(Prepared { meshes: meshes(scene)?, material: material(scene, maps, run)?, camera: scene.camera, lights: scene.lights.clone() })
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
