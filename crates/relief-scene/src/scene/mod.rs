//! The checked scene model ([`Scene`] and its parts), the scene file's schema (`raw`) and the
//! checks that turn one into the other (`check`).

mod check;
mod raw;

use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_field::Edge;
use relief_field::procedural::Generator;
use relief_normal::Filter;
use relief_render::{Camera, Light, Lights, Shading};

use crate::SceneError;
use crate::error::{Source, line_column};
use relief_io::gltf::GltfInfo;

use relief_render::Technique;

/// The picture size of a scene without `[output] size`.
pub(crate) const DEFAULT_SIZE: (u32, u32) = (800, 600);

/// Step counts of the tracing techniques (each reads only the fields [`Technique::params`]
/// names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TechniqueParams {
    /// Layers of steep parallax, or iterations of cone and maximum-mipmap tracing.
    pub steps: u32,
    /// Fewest linear-search layers (looking straight on).
    pub min_steps: u32,
    /// Most linear-search layers (at grazing angles).
    pub max_steps: u32,
    /// Binary or secant refinement steps.
    pub refine_steps: u32,
}

impl Default for TechniqueParams {
    fn default() -> Self {
        Self { steps: 32, min_steps: 8, max_steps: 32, refine_steps: 6 }
    }
}

/// The renderer's switches a scene file sets beside the technique and the shadows. The parallax
/// ones apply to the techniques that trace the relief; normal mapping ignores them.
///
/// | key | meaning |
/// |---|---|
/// | `[technique] depth_offset = true` | write the hit's depth (pixel depth offset): the relief occludes and is occluded where it really lies |
/// | `[technique] silhouette = true` | discard fragments whose hit leaves the unit UV square (a bounded quad's or box's silhouette) |
/// | `[technique] fade = [start, end]` | fade the parallax shift out between these distances from the eye (world units); none, and no samples, beyond `end` |
/// | `[technique] mip_steps = true` | halve the layer count per mip level of the height map at the pixel, chosen before the march |
/// | `[shadows] parallax = true` | with `kind = "horizon"`: parallax self-shadowing as well (the two multiply) |
/// | `[shadows] format = "rgba8"` | with `kind = "horizon"`: the GPU storage of the horizon map, `rgba8` (default), `rgba16` or `float` |
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RenderOptions {
    /// Write the hit's depth to the depth buffer.
    pub depth_offset: bool,
    /// Discard fragments whose hit leaves the unit UV square.
    pub silhouette: bool,
    /// Fade the parallax shift out from `start` to `end` (world units from the eye).
    pub fade: Option<(f32, f32)>,
    /// Choose the layer count from the height map's mip level.
    pub mip_steps: bool,
    /// Parallax self-shadowing on top of horizon shadows.
    pub parallax_shadows: bool,
    /// How horizon maps are stored on the GPU.
    pub horizon_format: relief_render::HorizonFormat,
}

/// A built-in mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Primitive {
    /// The lecture's UV sphere.
    Sphere,
    /// A unit quad in the XZ plane facing +Y.
    Plane,
    /// A cube.
    Cube,
    /// A torus.
    Torus,
}

impl Primitive {
    /// The name a scene file uses.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Primitive::Sphere => "sphere",
            Primitive::Plane => "plane",
            Primitive::Cube => "cube",
            Primitive::Torus => "torus",
        }
    }
}

/// Where the mesh to draw comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshSource {
    /// A built-in primitive (always with UVs, normals and tangents).
    Primitive(Primitive),
    /// A glTF or GLB file.
    Gltf {
        /// The file, resolved against the scene's folder.
        path: PathBuf,
        /// What its primitives carry.
        info: GltfInfo,
    },
}

impl MeshSource {
    /// Whether every part of the mesh has texture coordinates.
    #[must_use]
    pub fn has_uv(&self) -> bool {
        match self {
            MeshSource::Primitive(_) => true,
            MeshSource::Gltf { info, .. } => info.all_have_uv(),
        }
    }

    /// Whether every part of the mesh already has tangents.
    #[must_use]
    pub fn has_tangents(&self) -> bool {
        match self {
            MeshSource::Primitive(_) => true,
            MeshSource::Gltf { info, .. } => info.all_have_tangents(),
        }
    }
}

/// Where the material's heights come from.
#[derive(Debug, Clone, PartialEq)]
pub enum HeightSource {
    /// No height map.
    None,
    /// An image file (PNG, JPEG or EXR), resolved against the scene's folder.
    File(PathBuf),
    /// A procedural generator at `size` x `size` texels.
    Procedural {
        /// The generator and its parameters.
        generator: Generator,
        /// Texels along each side.
        size: u32,
    },
    /// Integrated from the material's supplied normal map (`height = "from-normal-map"`,
    /// relief-normal's least-squares inverse): the shape of the heights comes from the map's
    /// slopes, scaled to `[0, 1]`; their depth is the material's `amplitude`, as for any height map.
    FromNormalMap,
}

/// A normal map the scene supplies, so that none is baked.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalMapFile {
    /// The image, resolved against the scene's folder.
    pub path: PathBuf,
    /// True for a DirectX-style (Y-) map, whose green channel points down `v`.
    pub y_down: bool,
}

/// A normal map baked from a detailed mesh onto the scene's mesh (relief-bake's high -> low bake,
/// in the scene mesh's MikkTSpace frame), so that none is baked from heights.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalFromMesh {
    /// The detailed mesh (glTF or GLB), resolved against the scene's folder.
    pub path: PathBuf,
    /// The map's side in texels.
    pub size: u32,
}

/// A glTF material's own normal texture, which a [`crate::Model`] draws (so that the planner bakes
/// and decodes no normal map for it) and from which `height = "from-normal-map"` integrates
/// heights (`Recipe::HeightFromModelNormals`).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelNormalMap {
    /// The glTF file.
    pub gltf: PathBuf,
    /// A primitive drawn with the material: `(mesh, primitive)` indices.
    pub primitive: (usize, usize),
    /// The files the texture's texels come from (the glTF file, its buffers, an external image):
    /// the cache key hashes their contents.
    pub files: Vec<PathBuf>,
}

/// The colour of the surface.
#[derive(Debug, Clone, PartialEq)]
pub enum Albedo {
    /// A linear RGB colour.
    Color(Vec3),
    /// An sRGB image, resolved against the scene's folder.
    Texture(PathBuf),
}

/// What the surface is made of, as the scene states it: the sources its maps are baked or read
/// from (relief-render's [`relief_render::Material`] is what is drawn).
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialSource {
    /// Its colour.
    pub albedo: Albedo,
    /// Its heights.
    pub height: HeightSource,
    /// True when the height file stores depth (white = deep); turned into heights on reading.
    pub depth: bool,
    /// Displacement of a height of 1, in UV units (relief-field's convention).
    pub amplitude: f32,
    /// How reads beyond the texture's border are answered.
    pub edge: Edge,
    /// A normal map supplied by the scene, if any.
    pub normal_map: Option<NormalMapFile>,
    /// A normal map to bake from a detailed mesh, if any (not with `normal_map`).
    pub normal_from_mesh: Option<NormalFromMesh>,
    /// A glTF material's own normal texture (a model's material; not with `normal_map`).
    pub model_normal: Option<ModelNormalMap>,
    /// The filter for a baked normal map.
    pub normal_filter: Filter,
    /// How the surface reflects light (`shading = "blinn-phong" | "pbr"`; Blinn-Phong by default).
    pub shading: Shading,
    /// Specular strength of Blinn-Phong.
    pub specular: f32,
    /// Blinn-Phong exponent.
    pub shininess: f32,
    /// Metalness of the PBR shading (glTF's metallic-roughness BRDF), in `[0, 1]`; 0 (a
    /// dielectric) by default.
    pub metallic: f32,
    /// Perceptual roughness of the PBR shading, in `[0, 1]`; 0.5 by default.
    pub roughness: f32,
    /// Texture repeats across the mesh's UV range.
    pub uv_scale: f32,
}

impl Default for MaterialSource {
    /// A grey surface with no maps: what a scene without `[material]` gets.
    fn default() -> Self {
        MaterialSource {
            albedo: Albedo::Color(Vec3::splat(0.8)),
            height: HeightSource::None,
            depth: false,
            amplitude: 0.05,
            edge: Edge::Wrap,
            normal_map: None,
            normal_from_mesh: None,
            model_normal: None,
            normal_filter: Filter::Sobel3,
            shading: Shading::BlinnPhong,
            specular: 0.5,
            shininess: 32.0,
            metallic: 0.0,
            roughness: 0.5,
            uv_scale: 1.0,
        }
    }
}

/// Self-shadowing of the relief.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shadows {
    /// None.
    None,
    /// Parallax soft shadows: a ray march toward the light in the fragment shader, no bake.
    Parallax {
        /// Width of the soft band, in height units.
        softness: f32,
    },
    /// Horizon maps.
    Horizon {
        /// Stored azimuths: 4, 8 or 16.
        directions: u32,
        /// Width of the soft band, in units of sin(elevation).
        softness: f32,
        /// How far (UV units) a texel looks for its horizon; `None` for the whole field.
        max_distance: Option<f32>,
        /// Horizons traced per interval between stored azimuths when the maps are baked on a
        /// mesh, the stored values fitted to them (relief-bake's `azimuth_samples`, 1 to 16); 1
        /// stores the traced horizons. A plane's flat bake is exact at its azimuths and takes no
        /// fit.
        azimuth_samples: u32,
    },
}

/// A checked scene: every file it names exists, every value is in range, and every combination
/// can be shown.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The scene file (for messages); relative paths inside it were resolved against its folder.
    pub path: PathBuf,
    /// The mesh.
    pub mesh: MeshSource,
    /// The material.
    pub material: MaterialSource,
    /// The technique.
    pub technique: Technique,
    /// Its step counts.
    pub params: TechniqueParams,
    /// Self-shadowing.
    pub shadows: Shadows,
    /// Depth offset, silhouettes, fading, mip-chosen steps, combined shadows, horizon storage.
    pub options: RenderOptions,
    /// The lights (at least one) and the ambient term.
    pub lights: Lights,
    /// The camera.
    pub camera: Camera,
    /// Output size in pixels, `(width, height)`.
    pub size: (u32, u32),
    /// `Some` where the scene draws its glTF mesh with the file's own materials (`[materials]`
    /// tables; [`crate::Model::from_scene`]), with the heights the tables name; `None` where
    /// `material` covers the whole mesh.
    pub model_materials: Option<Vec<crate::HeightOverride>>,
}

impl Scene {
    /// Reads and checks a scene file.
    ///
    /// # Errors
    /// [`SceneError::Read`], [`SceneError::Syntax`] (with line and column), [`SceneError::Invalid`],
    /// [`SceneError::MissingFile`] or [`SceneError::BadFile`].
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| SceneError::Read { path: path.to_path_buf(), source })?;
        Scene::from_toml(&text, path)
    }

    /// Parses and checks scene text as if it were the file `path` (relative paths in it resolve
    /// against `path`'s folder; messages name `path`).
    ///
    /// # Errors
    /// As [`Scene::load`].
    pub fn from_toml(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let raw: raw::RawScene = toml::from_str(text).map_err(|e| {
            let (line, column) = line_column(text, e.span().map_or(0, |s| s.start));
            SceneError::Syntax { path: path.to_path_buf(), line, column, message: e.message().to_string() }
        })?;
        let src = Source { path, text };
        raw.check(&src)
    }

    /// A scene for one height map and one technique, as `relief bake HEIGHT --technique T` needs:
    /// a plane, default lights and camera.
    ///
    /// # Errors
    /// [`SceneError::Conflict`] when the technique and shadows cannot be shown with this height.
    pub fn for_height(
        height: HeightSource,
        technique: Technique,
        shadows: Shadows,
        amplitude: f32,
        edge: Edge,
        depth: bool,
    ) -> Result<Scene, SceneError> {
        let scene = Scene {
            path: PathBuf::from("(command line)"),
            mesh: MeshSource::Primitive(Primitive::Plane),
            material: MaterialSource { height, depth, amplitude, edge, ..MaterialSource::default() },
            technique,
            params: TechniqueParams::default(),
            shadows,
            options: RenderOptions::default(),
            lights: default_lights(),
            camera: default_camera(),
            size: DEFAULT_SIZE,
            model_materials: None,
        };
        if !amplitude.is_finite() || amplitude < 0.0 {
            return Err(SceneError::Conflict { message: format!("amplitude must be finite and >= 0, got {amplitude}") });
        }
        scene.conflict().map_or(Ok(scene), |message| Err(SceneError::Conflict { message }))
    }

    /// The same scene drawn with another technique (a command-line override).
    ///
    /// # Errors
    /// [`SceneError::Conflict`] when the scene cannot be shown with that technique.
    pub fn with_technique(&self, technique: Technique) -> Result<Scene, SceneError> {
        let mut s = self.clone();
        s.technique = technique;
        match s.conflict() {
            Some(message) => Err(SceneError::Conflict { message: format!("{}: {message}", self.path.display()) }),
            None => Ok(s),
        }
    }

    /// Whether the scene has heights to bake from.
    #[must_use]
    pub fn has_height(&self) -> bool {
        self.material.height != HeightSource::None
    }

    /// Why this combination cannot be shown, or `None` when it can.
    fn conflict(&self) -> Option<String> {
        let t = self.technique;
        if t.is_tangent_space() && !self.mesh.has_uv() {
            let what = match &self.mesh {
                MeshSource::Gltf { path, info } => {
                    let p = info.primitives.iter().find(|p| !p.has_uv).map(|p| p.describe()).unwrap_or_default();
                    format!("{} ({p}) has no TEXCOORD_0", path.display())
                }
                MeshSource::Primitive(_) => String::from("the mesh has no UVs"),
            };
            return Some(format!(
                "technique `{t}` works in tangent space, which needs texture coordinates, but {what}; \
                 use technique = \"none\" or a mesh with UVs"
            ));
        }
        if self.model_materials.is_some() {
            // The file's own materials decide what can trace (Model::from_scene says).
            return None;
        }
        if t.is_parallax() && !self.has_height() {
            return Some(format!(
                "technique `{t}` traces a height map, but the material has none; \
                 add material.height_map or a [material.procedural] table"
            ));
        }
        if t == Technique::Normal
            && !self.has_height()
            && self.material.normal_map.is_none()
            && self.material.normal_from_mesh.is_none()
        {
            return Some(
                "technique `normal` needs a normal map, a detailed mesh or a height map to bake one from; \
                 add material.normal_map, material.normal_from_mesh, material.height_map or a \
                 [material.procedural] table"
                    .into(),
            );
        }
        match self.shadows {
            Shadows::Horizon { .. } if !self.has_height() => Some(
                "horizon shadows are baked from a height map, but the material has none; add \
                 material.height_map or a [material.procedural] table, or set shadows.kind = \"none\""
                    .into(),
            ),
            Shadows::Parallax { .. } if !self.has_height() => Some(
                "parallax shadows march the height map toward the light, but the material has none"
                    .into(),
            ),
            Shadows::Horizon { .. } | Shadows::Parallax { .. } if !self.mesh.has_uv() => Some(
                "self-shadowing works in tangent space, which needs texture coordinates, but the mesh has none".into(),
            ),
            _ => None,
        }
    }
}

/// The light a scene without `[[light]]` gets: white, travelling along `(-0.5, -0.6, -0.6)`.
pub(crate) fn default_light() -> Light {
    Light::Directional { towards: -Vec3::new(-0.5, -0.6, -0.6).normalize(), color: Vec3::ONE }
}

pub(crate) fn default_lights() -> Lights {
    Lights { lights: vec![default_light()], ..Lights::default() }
}

/// The camera a scene without `[camera]` gets.
pub(crate) fn default_camera() -> Camera {
    Camera::looking_at(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO)
}

