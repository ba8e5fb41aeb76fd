//! The scene file: its TOML schema, and the checked [`Scene`] it becomes.

use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::Vec3;
use relief_field::Edge;
use relief_field::procedural::{Bricks, Bumps, Generator, Noise, Rocks, WaveShape, Waves};
use serde::Deserialize;
use toml::Spanned;

use crate::error::{Source, line_column};
use crate::gltf_probe::{self, GltfInfo};
use crate::SceneError;

// ---------------------------------------------------------------------------------------------
// The checked model.

/// How a surface is drawn: plain lighting, normal mapping, or a parallax technique (which also
/// normal-maps).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Technique {
    /// Blinn-Phong with the mesh's own normals: no map at all.
    None,
    /// Normal (bump) mapping.
    Normal,
    /// Offset mapping, the lecture's full equation.
    Offset,
    /// Offset limiting, the lecture's practical equation.
    OffsetLimited,
    /// Steep parallax mapping: equal layers.
    Steep,
    /// Parallax occlusion mapping.
    Pom,
    /// Relief mapping: linear then binary search.
    Relief,
    /// Linear search then secant refinement.
    Secant,
    /// Cone step mapping.
    Cone,
    /// Relaxed cone step mapping.
    RelaxedCone,
    /// Maximum-mipmap (min-max pyramid) tracing.
    MaxMip,
}

impl Technique {
    /// Every technique, in the lecture's order.
    pub const ALL: [Technique; 11] = [
        Technique::None,
        Technique::Normal,
        Technique::Offset,
        Technique::OffsetLimited,
        Technique::Steep,
        Technique::Pom,
        Technique::Relief,
        Technique::Secant,
        Technique::Cone,
        Technique::RelaxedCone,
        Technique::MaxMip,
    ];

    /// The name a scene file and the command line use.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Technique::None => "none",
            Technique::Normal => "normal",
            Technique::Offset => "offset",
            Technique::OffsetLimited => "offset-limited",
            Technique::Steep => "steep",
            Technique::Pom => "pom",
            Technique::Relief => "relief",
            Technique::Secant => "secant",
            Technique::Cone => "cone",
            Technique::RelaxedCone => "relaxed-cone",
            Technique::MaxMip => "maxmip",
        }
    }

    /// The technique of that name.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Technique> {
        Technique::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Whether lighting uses a normal map (every technique but `none`).
    #[must_use]
    pub fn uses_normal_map(self) -> bool {
        self != Technique::None
    }

    /// Whether the technique shifts texture coordinates by the view (and so traces a height map).
    #[must_use]
    pub fn is_parallax(self) -> bool {
        !matches!(self, Technique::None | Technique::Normal)
    }

    /// Whether the technique needs a per-vertex tangent frame (anything that reads a tangent-space
    /// map).
    #[must_use]
    pub fn is_tangent_space(self) -> bool {
        self != Technique::None
    }

    /// Whether it needs a cone map.
    #[must_use]
    pub fn needs_cone_map(self) -> bool {
        matches!(self, Technique::Cone | Technique::RelaxedCone)
    }

    /// Whether it needs a min-max pyramid.
    #[must_use]
    pub fn needs_min_max(self) -> bool {
        self == Technique::MaxMip
    }

    /// Which of [`TechniqueParams`]' fields the technique reads.
    #[must_use]
    pub fn params(self) -> &'static [&'static str] {
        match self {
            Technique::None | Technique::Normal | Technique::Offset | Technique::OffsetLimited => &[],
            Technique::Steep | Technique::Cone | Technique::MaxMip => &["steps"],
            Technique::Pom => &["min_steps", "max_steps"],
            Technique::Relief | Technique::Secant => &["min_steps", "max_steps", "refine_steps"],
            Technique::RelaxedCone => &["steps", "refine_steps"],
        }
    }
}

impl std::fmt::Display for Technique {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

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

/// The mesh to draw.
#[derive(Debug, Clone, PartialEq)]
pub enum Mesh {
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

impl Mesh {
    /// Whether every part of the mesh has texture coordinates.
    #[must_use]
    pub fn has_uv(&self) -> bool {
        match self {
            Mesh::Primitive(_) => true,
            Mesh::Gltf { info, .. } => info.all_have_uv(),
        }
    }

    /// Whether every part of the mesh already has tangents.
    #[must_use]
    pub fn has_tangents(&self) -> bool {
        match self {
            Mesh::Primitive(_) => true,
            Mesh::Gltf { info, .. } => info.all_have_tangents(),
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
}

/// The filter that turns heights into normals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NormalFilter {
    /// The lecture's central difference.
    Central,
    /// Sobel 3x3.
    Sobel3,
    /// Sobel 5x5.
    Sobel5,
    /// Scharr 3x3.
    Scharr,
    /// Prewitt 3x3.
    Prewitt,
}

impl NormalFilter {
    /// The name a scene file uses.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            NormalFilter::Central => "central",
            NormalFilter::Sobel3 => "sobel3",
            NormalFilter::Sobel5 => "sobel5",
            NormalFilter::Scharr => "scharr",
            NormalFilter::Prewitt => "prewitt",
        }
    }
}

/// A normal map the scene supplies, so that none is baked.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalMapFile {
    /// The image, resolved against the scene's folder.
    pub path: PathBuf,
    /// True for a DirectX-style (Y-) map, whose green channel points down `v`.
    pub y_down: bool,
}

/// The colour of the surface.
#[derive(Debug, Clone, PartialEq)]
pub enum Albedo {
    /// A linear RGB colour.
    Color(Vec3),
    /// An sRGB image, resolved against the scene's folder.
    Texture(PathBuf),
}

/// What the surface is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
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
    /// The filter for a baked normal map.
    pub normal_filter: NormalFilter,
    /// Specular strength of Blinn-Phong.
    pub specular: f32,
    /// Blinn-Phong exponent.
    pub shininess: f32,
    /// Texture repeats across the mesh's UV range.
    pub uv_scale: f32,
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
    },
}

/// A light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// A light at infinity.
    Directional {
        /// The direction the light travels (from the light into the scene), unit length.
        direction: Vec3,
        /// Linear RGB colour.
        color: Vec3,
        /// Intensity multiplier.
        intensity: f32,
    },
    /// A point light.
    Point {
        /// Where it is, in world space.
        position: Vec3,
        /// Linear RGB colour.
        color: Vec3,
        /// Intensity multiplier.
        intensity: f32,
    },
}

/// A look-at camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Where the eye is.
    pub eye: Vec3,
    /// The point it looks at.
    pub target: Vec3,
    /// Which way is up (not parallel to the view).
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov_degrees: f32,
}

/// A checked scene: every file it names exists, every value is in range, and every combination
/// can be shown.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The scene file (for messages); relative paths inside it were resolved against its folder.
    pub path: PathBuf,
    /// The mesh.
    pub mesh: Mesh,
    /// The material.
    pub material: Material,
    /// The technique.
    pub technique: Technique,
    /// Its step counts.
    pub params: TechniqueParams,
    /// Self-shadowing.
    pub shadows: Shadows,
    /// The lights (at least one).
    pub lights: Vec<Light>,
    /// The camera.
    pub camera: Camera,
    /// Output size in pixels, `(width, height)`.
    pub size: (u32, u32),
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
        let raw: RawScene = toml::from_str(text).map_err(|e| {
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
            mesh: Mesh::Primitive(Primitive::Plane),
            material: Material {
                albedo: Albedo::Color(Vec3::splat(0.8)),
                height,
                depth,
                amplitude,
                edge,
                normal_map: None,
                normal_filter: NormalFilter::Sobel3,
                specular: 0.5,
                shininess: 32.0,
                uv_scale: 1.0,
            },
            technique,
            params: TechniqueParams::default(),
            shadows,
            lights: vec![default_light()],
            camera: default_camera(),
            size: (800, 600),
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
                Mesh::Gltf { path, info } => {
                    let p = info.primitives.iter().find(|p| !p.has_uv).map(|p| p.describe()).unwrap_or_default();
                    format!("{} ({p}) has no TEXCOORD_0", path.display())
                }
                Mesh::Primitive(_) => String::from("the mesh has no UVs"),
            };
            return Some(format!(
                "technique `{t}` works in tangent space, which needs texture coordinates, but {what}; \
                 use technique = \"none\" or a mesh with UVs"
            ));
        }
        if t.is_parallax() && !self.has_height() {
            return Some(format!(
                "technique `{t}` traces a height map, but the material has none; \
                 add material.height_map or a [material.procedural] table"
            ));
        }
        if t == Technique::Normal && !self.has_height() && self.material.normal_map.is_none() {
            return Some(
                "technique `normal` needs a normal map or a height map to bake one from; add \
                 material.normal_map, material.height_map or a [material.procedural] table"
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

fn default_light() -> Light {
    Light::Directional { direction: Vec3::new(-0.5, -0.6, -0.6).normalize(), color: Vec3::ONE, intensity: 1.0 }
}

fn default_camera() -> Camera {
    Camera { eye: Vec3::new(0.0, 0.0, 3.0), target: Vec3::ZERO, up: Vec3::Y, fov_degrees: 45.0 }
}

// ---------------------------------------------------------------------------------------------
// The file format, as serde reads it. Every table rejects unknown keys; values keep their spans so
// that later checks can point at them.

type S<T> = Spanned<T>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    mesh: Option<S<RawMesh>>,
    material: Option<S<RawMaterial>>,
    technique: Option<S<RawTechnique>>,
    shadows: Option<S<RawShadows>>,
    #[serde(default)]
    light: Vec<S<RawLight>>,
    camera: Option<RawCamera>,
    output: Option<RawOutput>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    primitive: Option<S<String>>,
    gltf: Option<S<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    albedo: Option<S<[f32; 3]>>,
    albedo_texture: Option<S<String>>,
    height_map: Option<S<String>>,
    procedural: Option<S<RawProcedural>>,
    depth: Option<bool>,
    amplitude: Option<S<f32>>,
    edge: Option<S<String>>,
    normal_map: Option<S<String>>,
    normal_y: Option<S<String>>,
    normal_filter: Option<S<String>>,
    specular: Option<S<f32>>,
    shininess: Option<S<f32>>,
    uv_scale: Option<S<f32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProcedural {
    size: Option<S<u32>>,
    bricks: Option<RawBricks>,
    noise: Option<RawNoise>,
    rocks: Option<RawRocks>,
    bumps: Option<RawBumps>,
    waves: Option<RawWaves>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBricks {
    columns: Option<u32>,
    rows: Option<u32>,
    mortar: Option<S<f32>>,
    mortar_depth: Option<S<f32>>,
    bevel: Option<S<f32>>,
    jitter: Option<S<f32>>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNoise {
    frequency: Option<u32>,
    octaves: Option<S<u32>>,
    gain: Option<S<f32>>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRocks {
    cells: Option<u32>,
    roundness: Option<S<f32>>,
    jitter: Option<S<f32>>,
    roughness: Option<S<f32>>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBumps {
    columns: Option<u32>,
    rows: Option<u32>,
    radius: Option<S<f32>>,
    jitter: Option<S<f32>>,
    seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWaves {
    frequency_u: Option<u32>,
    frequency_v: Option<u32>,
    shape: Option<S<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTechnique {
    name: S<String>,
    steps: Option<S<u32>>,
    min_steps: Option<S<u32>>,
    max_steps: Option<S<u32>>,
    refine_steps: Option<S<u32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShadows {
    kind: S<String>,
    directions: Option<S<u32>>,
    softness: Option<S<f32>>,
    max_distance: Option<S<f32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    kind: S<String>,
    direction: Option<S<[f32; 3]>>,
    position: Option<S<[f32; 3]>>,
    color: Option<S<[f32; 3]>>,
    intensity: Option<S<f32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    eye: Option<S<[f32; 3]>>,
    target: Option<S<[f32; 3]>>,
    up: Option<S<[f32; 3]>>,
    fov: Option<S<f32>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    size: Option<S<[u32; 2]>>,
}

// ---------------------------------------------------------------------------------------------
// Checks.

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
    fn check(self, src: &Source<'_>) -> Result<Scene, SceneError> {
        let mesh = match &self.mesh {
            None => Mesh::Primitive(Primitive::Sphere),
            Some(m) => {
                let raw = m.get_ref();
                match (&raw.primitive, &raw.gltf) {
                    (Some(p), None) => Mesh::Primitive(choice(
                        src,
                        p,
                        "mesh.primitive",
                        &[
                            ("sphere", Primitive::Sphere),
                            ("plane", Primitive::Plane),
                            ("cube", Primitive::Cube),
                            ("torus", Primitive::Torus),
                        ],
                    )?),
                    (None, Some(g)) => {
                        let path = file(src, g, "mesh.gltf")?;
                        let info = gltf_probe::probe(&path)?;
                        Mesh::Gltf { path, info }
                    }
                    (Some(_), Some(g)) => {
                        return Err(src.invalid(&g.span(), "[mesh] takes either `primitive` or `gltf`, not both"));
                    }
                    (None, None) => {
                        return Err(src.invalid(&m.span(), "[mesh] needs `primitive = \"sphere\"` (or plane, cube, torus) or `gltf = \"FILE\"`"));
                    }
                }
            }
        };

        let material = match &self.material {
            None => Material {
                albedo: Albedo::Color(Vec3::splat(0.8)),
                height: HeightSource::None,
                depth: false,
                amplitude: 0.05,
                edge: Edge::Wrap,
                normal_map: None,
                normal_filter: NormalFilter::Sobel3,
                specular: 0.5,
                shininess: 32.0,
                uv_scale: 1.0,
            },
            Some(m) => check_material(src, m)?,
        };

        let (technique, params, technique_span) = match &self.technique {
            None => {
                let t = if material.height != HeightSource::None || material.normal_map.is_some() {
                    Technique::Normal
                } else {
                    Technique::None
                };
                (t, TechniqueParams::default(), at_start())
            }
            Some(t) => {
                let raw = t.get_ref();
                let tech = Technique::from_name(raw.name.get_ref()).ok_or_else(|| {
                    let names: Vec<String> = Technique::ALL.iter().map(|t| format!("`{t}`")).collect();
                    src.invalid(
                        &raw.name.span(),
                        format!("technique `{}` is not one of {}", raw.name.get_ref(), names.join(", ")),
                    )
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
                (tech, p, raw.name.span())
            }
        };

        let (shadows, shadow_span) = match &self.shadows {
            None => (Shadows::None, at_start()),
            Some(s) => {
                let raw = s.get_ref();
                #[derive(Clone, Copy)]
                enum K {
                    None,
                    Parallax,
                    Horizon,
                }
                let kind = choice(
                    src,
                    &raw.kind,
                    "shadows.kind",
                    &[("none", K::None), ("parallax", K::Parallax), ("horizon", K::Horizon)],
                )?;
                let only_horizon = |v: &Option<S<u32>>, w: &Option<S<f32>>, name: &str| -> Result<(), SceneError> {
                    let span = v.as_ref().map(|s| s.span()).or_else(|| w.as_ref().map(|s| s.span()));
                    match span {
                        Some(span) => Err(src.invalid(&span, format!("`{name}` belongs to horizon shadows (kind = \"horizon\")"))),
                        None => Ok(()),
                    }
                };
                let shadows = match kind {
                    K::None => {
                        only_horizon(&raw.directions, &None, "directions")?;
                        only_horizon(&None, &raw.max_distance, "max_distance")?;
                        if let Some(s) = &raw.softness {
                            return Err(src.invalid(&s.span(), "`softness` needs shadows (kind = \"parallax\" or \"horizon\")"));
                        }
                        Shadows::None
                    }
                    K::Parallax => {
                        only_horizon(&raw.directions, &None, "directions")?;
                        only_horizon(&None, &raw.max_distance, "max_distance")?;
                        Shadows::Parallax { softness: ranged(src, &raw.softness, "shadows.softness", 0.0, 1.0, 0.05)? }
                    }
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
                        Shadows::Horizon {
                            directions,
                            softness: ranged(src, &raw.softness, "shadows.softness", 0.0, 1.0, 0.05)?,
                            max_distance,
                        }
                    }
                };
                (shadows, raw.kind.span())
            }
        };

        let mut lights = Vec::new();
        for l in &self.light {
            let raw = l.get_ref();
            #[derive(Clone, Copy)]
            enum K {
                Directional,
                Point,
            }
            let kind = choice(src, &raw.kind, "light.kind", &[("directional", K::Directional), ("point", K::Point)])?;
            let color = color(src, &raw.color, "light.color")?;
            let intensity = ranged(src, &raw.intensity, "light.intensity", 0.0, 1e6, 1.0)?;
            lights.push(match kind {
                K::Directional => {
                    if let Some(p) = &raw.position {
                        return Err(src.invalid(&p.span(), "a directional light has a `direction`, not a `position`"));
                    }
                    let d = raw.direction.as_ref().ok_or_else(|| src.invalid(&l.span(), "a directional light needs `direction = [x, y, z]` (the way its light travels)"))?;
                    let v = vec3(src, d, "light.direction")?;
                    if v.length_squared() < 1e-12 {
                        return Err(src.invalid(&d.span(), "light.direction must not be zero"));
                    }
                    Light::Directional { direction: v.normalize(), color, intensity }
                }
                K::Point => {
                    if let Some(d) = &raw.direction {
                        return Err(src.invalid(&d.span(), "a point light has a `position`, not a `direction`"));
                    }
                    let p = raw.position.as_ref().ok_or_else(|| src.invalid(&l.span(), "a point light needs `position = [x, y, z]`"))?;
                    Light::Point { position: vec3(src, p, "light.position")?, color, intensity }
                }
            });
        }
        if lights.is_empty() {
            lights.push(default_light());
        }

        let mut camera = default_camera();
        if let Some(c) = &self.camera {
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
                camera.fov_degrees = x;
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
        }

        let mut size = (800, 600);
        if let Some(o) = &self.output
            && let Some(s) = &o.size
        {
            let [w, h] = *s.get_ref();
            if !(1..=16384).contains(&w) || !(1..=16384).contains(&h) {
                return Err(src.invalid(&s.span(), format!("output.size must be within 1..=16384 on each side, got {w}x{h}")));
            }
            size = (w, h);
        }

        let scene = Scene {
            path: src.path.to_path_buf(),
            mesh,
            material,
            technique,
            params,
            shadows,
            lights,
            camera,
            size,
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

fn check_material(src: &Source<'_>, m: &S<RawMaterial>) -> Result<Material, SceneError> {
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
        Some(e) => choice(src, e, "material.edge", &[("clamp", Edge::Clamp), ("wrap", Edge::Wrap), ("mirror", Edge::Mirror)])?,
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
    let normal_filter = match &raw.normal_filter {
        None => NormalFilter::Sobel3,
        Some(f) => choice(
            src,
            f,
            "material.normal_filter",
            &[
                ("central", NormalFilter::Central),
                ("sobel3", NormalFilter::Sobel3),
                ("sobel5", NormalFilter::Sobel5),
                ("scharr", NormalFilter::Scharr),
                ("prewitt", NormalFilter::Prewitt),
            ],
        )?,
    };
    Ok(Material {
        albedo,
        height,
        depth: raw.depth.unwrap_or(false),
        amplitude,
        edge,
        normal_map,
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
