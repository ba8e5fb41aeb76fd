//! The planner: from scenes, the fewest bakes and pipeline variants that show them.

use std::fmt;
use std::path::PathBuf;

use relief_field::Edge;
use relief_field::procedural::{Generator, WaveShape};
use relief_normal::Filter;

use crate::cache::Cache;
use crate::hash::{Key, KeyHasher};
use relief_render::Technique;

use crate::{HeightSource, MeshSource, Scene, SceneError, Shadows};

/// What a plan serves: a picture, or files for another program. Each bakes only what it uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Purpose {
    /// Drawing the scene with relief-render: normal maps with their mip chains (a supplied normal
    /// map is decoded into the plan too, so its chain is cached like a baked one); no
    /// ambient-occlusion map (the renderer reads the horizon maps themselves).
    Render,
    /// `relief bake`'s files: the maps relief bakes, the ambient-occlusion map included; no mip
    /// chains (engines make their own) and no supplied map (the scene already has it).
    Export,
}

/// Something the planner may bake.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Product {
    /// The height field itself (decoded from the file, depth turned into height, or generated):
    /// the renderer traces it for parallax, and every other map is baked from it.
    Height,
    /// A tangent-space normal map (Y+).
    NormalMap,
    /// A cone map (`relaxed` for relaxed cone stepping).
    ConeMap {
        /// Relaxed cones.
        relaxed: bool,
    },
    /// The min-max pyramid of maximum-mipmap tracing.
    MinMaxPyramid,
    /// Horizon maps with this many azimuths.
    HorizonMaps {
        /// 4, 8 or 16.
        directions: u32,
    },
    /// Ambient occlusion derived from the horizon maps.
    AmbientOcclusion,
    /// A normal map's mip chain (renders only).
    NormalMips,
}

impl Product {
    /// A short name, used in cache file names and in the plan's text.
    #[must_use]
    pub fn kind(self) -> &'static str {
        match self {
            Product::Height => "height",
            Product::NormalMap => "normal",
            Product::ConeMap { relaxed: false } => "cone",
            Product::ConeMap { relaxed: true } => "relaxed-cone",
            Product::MinMaxPyramid => "minmax",
            Product::HorizonMaps { .. } => "horizon",
            Product::AmbientOcclusion => "ao",
            Product::NormalMips => "normal-mips",
        }
    }

    /// Whether the product changes with the material's amplitude.
    #[must_use]
    pub fn depends_on_amplitude(self) -> bool {
        matches!(self, Product::NormalMap | Product::HorizonMaps { .. } | Product::AmbientOcclusion)
    }

    /// Bumped when a baker's output changes, so that old cache entries stop matching.
    fn version(self) -> u32 {
        1
    }
}

impl fmt::Display for Product {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Product::Height => f.write_str("height field"),
            Product::NormalMap => f.write_str("normal map"),
            Product::ConeMap { relaxed: false } => f.write_str("cone map"),
            Product::ConeMap { relaxed: true } => f.write_str("relaxed cone map"),
            Product::MinMaxPyramid => f.write_str("min-max pyramid"),
            Product::HorizonMaps { directions } => write!(f, "horizon maps ({directions} directions)"),
            Product::AmbientOcclusion => f.write_str("ambient occlusion map"),
            Product::NormalMips => f.write_str("normal map mip chain"),
        }
    }
}

/// What a bake reads: its input bakes (indices into [`Plan::bakes`], always earlier ones) and
/// parameters. The cache key covers all of it.
#[derive(Debug, Clone, PartialEq)]
pub enum Recipe {
    /// Heights from an image file.
    HeightFile {
        /// The file.
        path: PathBuf,
        /// It stores depth.
        depth: bool,
    },
    /// Heights from a generator.
    HeightProcedural {
        /// The generator.
        generator: Generator,
        /// Side in texels.
        size: u32,
    },
    /// Heights integrated from the scene's normal map (relief-normal's inverse), scaled to
    /// `[0, 1]`.
    HeightFromNormals {
        /// The normal-map image.
        path: PathBuf,
        /// It is a DirectX-style (Y-) map.
        y_down: bool,
        /// The boundary condition of the integration (the material's edge rule).
        edge: Edge,
    },
    /// Heights integrated from a glTF material's own normal texture (relief-normal's inverse, as
    /// [`Recipe::HeightFromNormals`]), scaled to `[0, 1]`.
    HeightFromModelNormals {
        /// The glTF file.
        gltf: PathBuf,
        /// A primitive drawn with the material, `(mesh, primitive)`: its material's
        /// `normalTexture` (with its `scale`) is the map.
        primitive: (usize, usize),
        /// The boundary condition of the integration (the material's edge rule).
        edge: Edge,
    },
    /// A normal map the scene supplies, decoded into relief's Y+ frame.
    NormalFile {
        /// The image.
        path: PathBuf,
        /// It is a DirectX-style (Y-) map.
        y_down: bool,
    },
    /// A normal map baked from the heights.
    NormalMap {
        /// The height bake.
        height: usize,
        /// Physical amplitude.
        amplitude: f32,
        /// Edge rule.
        edge: Edge,
        /// The slope filter.
        filter: Filter,
    },
    /// A cone map of the heights.
    ConeMap {
        /// The height bake.
        height: usize,
        /// Edge rule (the cell layout).
        edge: Edge,
        /// Relaxed cones.
        relaxed: bool,
    },
    /// The min-max pyramid of the heights.
    MinMaxPyramid {
        /// The height bake.
        height: usize,
        /// Edge rule (the cell layout).
        edge: Edge,
    },
    /// Horizon maps of the heights.
    HorizonMaps {
        /// The height bake.
        height: usize,
        /// Physical amplitude.
        amplitude: f32,
        /// Edge rule.
        edge: Edge,
        /// 4, 8 or 16.
        directions: u32,
        /// How far (UV units) a texel looks; `None` for the whole field.
        max_distance: Option<f32>,
    },
    /// Horizon maps of the heights baked on the scene's mesh (every mesh but the plane).
    MeshHorizonMaps {
        /// The height bake.
        height: usize,
        /// Physical amplitude (UV units; the mesh's UV-to-world scale turns it into world units).
        amplitude: f32,
        /// Edge rule (how texels of repeated UV tiles are read).
        edge: Edge,
        /// 4, 8 or 16.
        directions: u32,
        /// The mesh.
        mesh: MeshSource,
        /// The material's UV scale, applied to the mesh's UVs.
        uv_scale: f32,
        /// Horizons traced per interval between stored azimuths (1: the traced ones stored).
        azimuth_samples: u32,
        /// Search distance (UV units, horizontal), or the whole mesh.
        max_distance: Option<f32>,
        /// The mesh's identity in the cache key: its primitive's name or its files' contents.
        mesh_key: Key,
    },
    /// A normal map baked from a detailed mesh onto the scene's mesh (relief-bake's high -> low
    /// bake).
    NormalFromMesh {
        /// The detailed mesh.
        high: PathBuf,
        /// The scene's mesh, the one the map is for.
        mesh: MeshSource,
        /// The material's UV scale, applied to the scene mesh's UVs.
        uv_scale: f32,
        /// The map's side in texels.
        size: u32,
    },
    /// Ambient occlusion from a horizon bake.
    AmbientOcclusion {
        /// The horizon bake.
        horizon: usize,
    },
    /// The mip chain of a normal map bake.
    NormalMips {
        /// The normal map bake (baked or decoded).
        normal: usize,
    },
}

impl Recipe {
    /// The product this recipe makes.
    #[must_use]
    pub fn product(&self) -> Product {
        match self {
            Recipe::HeightFile { .. }
            | Recipe::HeightProcedural { .. }
            | Recipe::HeightFromNormals { .. }
            | Recipe::HeightFromModelNormals { .. } => Product::Height,
            Recipe::NormalFile { .. } | Recipe::NormalMap { .. } | Recipe::NormalFromMesh { .. } => Product::NormalMap,
            Recipe::ConeMap { relaxed, .. } => Product::ConeMap { relaxed: *relaxed },
            Recipe::MinMaxPyramid { .. } => Product::MinMaxPyramid,
            Recipe::HorizonMaps { directions, .. } | Recipe::MeshHorizonMaps { directions, .. } => {
                Product::HorizonMaps { directions: *directions }
            }
            Recipe::AmbientOcclusion { .. } => Product::AmbientOcclusion,
            Recipe::NormalMips { .. } => Product::NormalMips,
        }
    }

    /// The height bake this recipe reads, if any.
    #[must_use]
    pub fn height_input(&self) -> Option<usize> {
        match self {
            Recipe::NormalMap { height, .. }
            | Recipe::ConeMap { height, .. }
            | Recipe::MinMaxPyramid { height, .. }
            | Recipe::HorizonMaps { height, .. }
            | Recipe::MeshHorizonMaps { height, .. } => Some(*height),
            _ => None,
        }
    }
}

/// One bake of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Bake {
    /// What it makes.
    pub product: Product,
    /// Its inputs and parameters.
    pub recipe: Recipe,
    /// The cache key: a hash of the recipe and of its inputs' keys.
    pub key: Key,
    /// Whether the cache already holds it (when the plan was made).
    pub cached: bool,
    /// Why the scene needs it, for the plan's text.
    pub reason: String,
}

/// The shader features a pipeline variant compiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Features {
    /// Lighting reads a normal map.
    pub normal_map: bool,
    /// The parallax technique, if any (`None` for plain and normal-mapped lighting).
    pub parallax: Option<Technique>,
    /// Parallax soft shadows.
    pub parallax_shadows: bool,
    /// Horizon-map shadows with this many directions.
    pub horizon_directions: Option<u32>,
    /// Albedo from a texture rather than a colour.
    pub albedo_texture: bool,
    /// At least one point light.
    pub point_lights: bool,
    /// At least one directional light.
    pub directional_lights: bool,
    /// glTF's metallic-roughness BRDF instead of Blinn-Phong (`shading = "pbr"`).
    pub pbr: bool,
}

impl fmt::Display for Features {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts: Vec<String> = vec![if self.pbr { "pbr" } else { "blinn-phong" }.into()];
        if self.normal_map {
            parts.push("normal-map".into());
        }
        if let Some(t) = self.parallax {
            parts.push(t.name().into());
        }
        if self.parallax_shadows {
            parts.push("parallax-shadows".into());
        }
        if let Some(d) = self.horizon_directions {
            parts.push(format!("horizon{d}"));
        }
        if self.albedo_texture {
            parts.push("albedo-texture".into());
        }
        if self.directional_lights {
            parts.push("directional".into());
        }
        if self.point_lights {
            parts.push("point".into());
        }
        f.write_str(&parts.join("+"))
    }
}

/// Which bakes (indices into [`Plan::bakes`]) and which variant one scene uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SceneMaps {
    /// The height field, where the renderer traces it.
    pub height: Option<usize>,
    /// The baked normal map (absent when the scene supplies one or lighting uses none).
    pub normal: Option<usize>,
    /// The cone map.
    pub cone: Option<usize>,
    /// The min-max pyramid.
    pub min_max: Option<usize>,
    /// The horizon maps.
    pub horizon: Option<usize>,
    /// The ambient-occlusion map (exports).
    pub ambient_occlusion: Option<usize>,
    /// The normal map's mip chain (renders): of the baked map, or of the scene's own.
    pub normal_mips: Option<usize>,
    /// Index into [`Plan::variants`].
    pub variant: usize,
}

impl SceneMaps {
    /// The bakes the scene shows directly (not those only baked as inputs).
    #[must_use]
    pub fn shown(&self) -> Vec<usize> {
        [self.height, self.normal, self.cone, self.min_max, self.horizon, self.ambient_occlusion, self.normal_mips]
            .into_iter()
            .flatten()
            .collect()
    }
}

/// The bakes and pipeline variants for a set of scenes, shared where they agree.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Every bake, inputs before the bakes that read them.
    pub bakes: Vec<Bake>,
    /// Every distinct feature set.
    pub variants: Vec<Features>,
    /// Per scene, in the order given.
    pub scenes: Vec<SceneMaps>,
    /// What the plan serves.
    pub purpose: Purpose,
}

fn height_key(h: &mut KeyHasher, source: &HeightSource, depth: bool, m: &crate::MaterialSource) -> Result<(), SceneError> {
    match source {
        HeightSource::None => {}
        HeightSource::FromNormalMap => {
            if let Some(n) = &m.model_normal {
                // The material is named by its primitive; the texels by the files' contents.
                h.str("source", "from-model-normals").str("edge", m.edge.name());
                h.u64("mesh", n.primitive.0 as u64).u64("primitive", n.primitive.1 as u64);
                for f in &n.files {
                    h.file("file", f).map_err(|e| SceneError::BadFile { file: f.clone(), source: e.into() })?;
                }
            } else if let Some(n) = &m.normal_map {
                h.str("source", "from-normal-map").bool("y_down", n.y_down).str("edge", m.edge.name());
                h.file("file", &n.path).map_err(|e| SceneError::BadFile { file: n.path.clone(), source: e.into() })?;
            }
        }
        HeightSource::File(path) => {
            h.file("file", path).map_err(|e| SceneError::BadFile { file: path.clone(), source: e.into() })?;
            h.bool("depth", depth);
        }
        HeightSource::Procedural { generator, size } => {
            h.u64("size", u64::from(*size)).str("generator", generator.name());
            match generator {
                Generator::Bricks(b) => {
                    h.u64("columns", b.columns.into()).u64("rows", b.rows.into()).f32("mortar", b.mortar);
                    h.f32("mortar_depth", b.mortar_depth).f32("bevel", b.bevel).f32("jitter", b.jitter).u64("seed", b.seed);
                }
                Generator::Noise(n) => {
                    h.u64("frequency", n.frequency.into()).u64("octaves", n.octaves.into()).f32("gain", n.gain).u64("seed", n.seed);
                }
                Generator::Rocks(r) => {
                    h.u64("cells", r.cells.into()).f32("roundness", r.roundness).f32("jitter", r.jitter);
                    h.f32("roughness", r.roughness).u64("seed", r.seed);
                }
                Generator::Bumps(b) => {
                    h.u64("columns", b.columns.into()).u64("rows", b.rows.into()).f32("radius", b.radius);
                    h.f32("jitter", b.jitter).u64("seed", b.seed);
                }
                Generator::Waves(w) => {
                    h.u64("frequency_u", w.frequency_u.into()).u64("frequency_v", w.frequency_v.into());
                    h.str("shape", if w.shape == WaveShape::Product { "product" } else { "sum" });
                }
            }
        }
    }
    Ok(())
}

/// The identity of a mesh in the cache key of a mesh bake: a built-in shape's name, or the
/// contents of a glTF file and its buffers.
fn mesh_key(mesh: &MeshSource) -> Result<Key, SceneError> {
    let mut h = KeyHasher::new("mesh", 1);
    match mesh {
        MeshSource::Primitive(p) => {
            h.str("primitive", p.name());
        }
        MeshSource::Gltf { info, .. } => {
            for file in &info.files {
                h.file("file", file).map_err(|e| SceneError::BadFile { file: file.clone(), source: e.into() })?;
            }
        }
    }
    Ok(h.finish())
}

struct Builder<'a> {
    cache: &'a Cache,
    plan: Plan,
}

impl Builder<'_> {
    /// Adds a bake, or finds the same one already planned (by product and key).
    fn add(&mut self, product: Product, recipe: Recipe, key: Key, reason: String) -> usize {
        if let Some(i) = self.plan.bakes.iter().position(|b| b.product == product && b.key == key) {
            return i;
        }
        let cached = self.cache.contains(product.kind(), key);
        self.plan.bakes.push(Bake { product, recipe, key, cached, reason });
        self.plan.bakes.len() - 1
    }

    /// Adds a map baked from the heights (the recipe names the height bake). The key's fields and
    /// their order are the cache format's: changing them needs a new [`Product::version`].
    fn derived(&mut self, recipe: Recipe, scene: &Scene, reason: String) -> usize {
        let m = &scene.material;
        let product = recipe.product();
        let height = recipe.height_input().expect("derived recipes read a height bake");
        let mut h = KeyHasher::new(product.kind(), product.version());
        h.key("height", self.plan.bakes[height].key).str("edge", m.edge.name());
        if product.depends_on_amplitude() {
            h.f32("amplitude", m.amplitude);
        }
        match &recipe {
            Recipe::NormalMap { filter, .. } => {
                h.str("filter", filter.name());
            }
            Recipe::HorizonMaps { directions, max_distance, .. } => {
                h.u64("directions", (*directions).into());
                if let Some(d) = max_distance {
                    h.f32("max_distance", *d);
                }
            }
            Recipe::MeshHorizonMaps { directions, uv_scale, mesh_key, azimuth_samples, max_distance, .. } => {
                h.u64("directions", (*directions).into()).key("mesh", *mesh_key).f32("uv_scale", *uv_scale);
                // Only a fit changes the bake: the keys of exact bakes stay what they were.
                if *azimuth_samples > 1 {
                    h.u64("azimuth_samples", (*azimuth_samples).into());
                }
                if let Some(d) = max_distance {
                    h.f32("max_distance", *d);
                }
            }
            _ => {}
        }
        self.add(product, recipe, h.finish(), reason)
    }

    /// Adds a bake made from the one bake at `input` alone.
    fn add_from_one(&mut self, input: usize, name: &str, recipe: Recipe, reason: &str) -> usize {
        let product = recipe.product();
        let key = KeyHasher::new(product.kind(), product.version()).key(name, self.plan.bakes[input].key).finish();
        self.add(product, recipe, key, reason.into())
    }
}

impl Plan {
    /// Plans one scene for `purpose`.
    ///
    /// # Errors
    /// [`SceneError::BadFile`] when an input file cannot be read for hashing.
    pub fn new(scene: &Scene, cache: &Cache, purpose: Purpose) -> Result<Plan, SceneError> {
        Plan::for_scenes(std::slice::from_ref(scene), cache, purpose)
    }

    /// Plans several scenes at once for `purpose`, sharing bakes and variants between them.
    ///
    /// The rules: the height field only where a parallax technique or parallax shadows trace it,
    /// or another map is baked from it; a normal map only where lighting uses one and the scene
    /// supplies none; a cone map only for cone techniques; a min-max pyramid only for maxmip;
    /// horizon maps only with horizon shadows, with the directions asked for. Renders add each
    /// normal map's mip chain; exports add the ambient-occlusion map. Mesh tangents are not
    /// planned: the renderer computes MikkTSpace tangents where it loads a mesh without them, and
    /// `relief tangents` writes them into a glTF file.
    ///
    /// # Errors
    /// [`SceneError::BadFile`] when an input file cannot be read for hashing.
    pub fn for_scenes(scenes: &[Scene], cache: &Cache, purpose: Purpose) -> Result<Plan, SceneError> {
        let mut b = Builder { cache, plan: Plan { bakes: vec![], variants: vec![], scenes: vec![], purpose } };
        for scene in scenes {
            let m = &scene.material;
            let t = scene.technique;
            let mut maps = SceneMaps::default();
            let horizon_dirs = match scene.shadows {
                Shadows::Horizon { directions, .. } => Some(directions),
                _ => None,
            };
            let parallax_shadows = matches!(scene.shadows, Shadows::Parallax { .. })
                || (scene.options.parallax_shadows && matches!(scene.shadows, Shadows::Horizon { .. }));
            let wants_normal =
                t.uses_normal_map() && m.normal_map.is_none() && m.normal_from_mesh.is_none() && m.model_normal.is_none();
            let traces = t.is_parallax() || parallax_shadows;
            let needs_height =
                traces || wants_normal || t.needs_cone_map() || t.needs_min_max() || horizon_dirs.is_some();

            let recipe = match &m.height {
                HeightSource::File(path) => Some(Recipe::HeightFile { path: path.clone(), depth: m.depth }),
                HeightSource::Procedural { generator, size } => {
                    Some(Recipe::HeightProcedural { generator: *generator, size: *size })
                }
                HeightSource::FromNormalMap => match (&m.model_normal, &m.normal_map) {
                    (Some(n), _) => Some(Recipe::HeightFromModelNormals { gltf: n.gltf.clone(), primitive: n.primitive, edge: m.edge }),
                    (None, Some(n)) => Some(Recipe::HeightFromNormals { path: n.path.clone(), y_down: n.y_down, edge: m.edge }),
                    (None, None) => None,
                },
                HeightSource::None => None,
            };
            let height = match recipe {
                Some(recipe) if needs_height => {
                    let mut h = KeyHasher::new(Product::Height.kind(), Product::Height.version());
                    height_key(&mut h, &m.height, m.depth, m)?;
                    let reason = if traces {
                        format!("{} traces it", if t.is_parallax() { t.name() } else { "parallax shadowing" })
                    } else {
                        "input of the maps below".to_string()
                    };
                    Some(b.add(Product::Height, recipe, h.finish(), reason))
                }
                _ => None,
            };
            if traces {
                maps.height = height;
            }
            if let Some(hi) = height {
                let (amplitude, edge) = (m.amplitude, m.edge);
                if wants_normal {
                    let recipe = Recipe::NormalMap { height: hi, amplitude, edge, filter: m.normal_filter };
                    let why = format!("`{t}` lights with a normal map");
                    maps.normal = Some(b.derived(recipe, scene, why));
                }
                if t.needs_cone_map() {
                    let relaxed = t == Technique::RelaxedCone;
                    let recipe = Recipe::ConeMap { height: hi, edge, relaxed };
                    let why = format!("`{t}` steps along cones");
                    maps.cone = Some(b.derived(recipe, scene, why));
                }
                if t.needs_min_max() {
                    let recipe = Recipe::MinMaxPyramid { height: hi, edge };
                    maps.min_max = Some(b.derived(recipe, scene, "maxmip traverses it".into()));
                }
                if let Some(directions) = horizon_dirs {
                    let (max_distance, azimuth_samples) = match scene.shadows {
                        Shadows::Horizon { max_distance, azimuth_samples, .. } => (max_distance, azimuth_samples),
                        _ => (None, 1),
                    };
                    let (recipe, why) = if crate::mesh_bake::bakes_on_mesh(&scene.mesh) {
                        // Baked on the mesh displaced by the heights.
                        let mesh = scene.mesh.clone();
                        let (uv_scale, mesh_key) = (m.uv_scale, mesh_key(&mesh)?);
                        let recipe = Recipe::MeshHorizonMaps {
                            height: hi,
                            amplitude,
                            edge,
                            directions,
                            mesh,
                            uv_scale,
                            mesh_key,
                            azimuth_samples,
                            max_distance,
                        };
                        (recipe, "horizon shadows, baked on the mesh")
                    } else {
                        (Recipe::HorizonMaps { height: hi, amplitude, edge, directions, max_distance }, "horizon shadows")
                    };
                    let hz = b.derived(recipe, scene, why.into());
                    maps.horizon = Some(hz);
                    if purpose == Purpose::Export {
                        let recipe = Recipe::AmbientOcclusion { horizon: hz };
                        let why = "ambient occlusion from the horizon maps";
                        maps.ambient_occlusion = Some(b.add_from_one(hz, "horizon", recipe, why));
                    }
                }
            }
            // A normal map baked from a detailed mesh stands for the one baked from heights, in a
            // render and in an export alike.
            if let (true, Some(nm)) = (t.uses_normal_map(), &m.normal_from_mesh) {
                let mesh = scene.mesh.clone();
                let mut h = KeyHasher::new(Product::NormalMap.kind(), Product::NormalMap.version());
                h.str("source", "mesh").key("low", mesh_key(&mesh)?).f32("uv_scale", m.uv_scale).u64("size", nm.size.into());
                h.file("high", &nm.path).map_err(|e| SceneError::BadFile { file: nm.path.clone(), source: e.into() })?;
                let recipe = Recipe::NormalFromMesh { high: nm.path.clone(), mesh, uv_scale: m.uv_scale, size: nm.size };
                maps.normal = Some(b.add(Product::NormalMap, recipe, h.finish(), "baked from the detailed mesh".into()));
            }
            if purpose == Purpose::Render && t.uses_normal_map() {
                let normal = match &m.normal_map {
                    Some(file) => {
                        let mut h = KeyHasher::new(Product::NormalMap.kind(), Product::NormalMap.version());
                        h.str("source", "file").bool("y_down", file.y_down);
                        h.file("file", &file.path)
                            .map_err(|e| SceneError::BadFile { file: file.path.clone(), source: e.into() })?;
                        let recipe = Recipe::NormalFile { path: file.path.clone(), y_down: file.y_down };
                        Some(b.add(Product::NormalMap, recipe, h.finish(), "the scene's normal map, decoded".into()))
                    }
                    None => maps.normal,
                };
                if let Some(n) = normal {
                    let why = "minified normal mapping filters it (and Toksvig reads it)";
                    maps.normal_mips = Some(b.add_from_one(n, "normal", Recipe::NormalMips { normal: n }, why));
                }
            }
            let features = Features {
                normal_map: t.uses_normal_map(),
                parallax: t.is_parallax().then_some(t),
                parallax_shadows,
                horizon_directions: horizon_dirs,
                albedo_texture: matches!(m.albedo, crate::Albedo::Texture(_)),
                point_lights: scene.lights.lights.iter().any(|l| matches!(l, relief_render::Light::Point { .. })),
                directional_lights: scene.lights.lights.iter().any(|l| matches!(l, relief_render::Light::Directional { .. })),
                pbr: m.shading == relief_render::Shading::Pbr,
            };
            maps.variant = match b.plan.variants.iter().position(|v| *v == features) {
                Some(i) => i,
                None => {
                    b.plan.variants.push(features);
                    b.plan.variants.len() - 1
                }
            };
            b.plan.scenes.push(maps);
        }
        Ok(b.plan)
    }

    /// How many bakes must run (are not cached).
    #[must_use]
    pub fn to_bake(&self) -> usize {
        self.bakes.iter().filter(|b| !b.cached).count()
    }
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.bakes.is_empty() {
            writeln!(f, "bakes: none")?;
        } else {
            writeln!(f, "bakes: {} ({} to bake, {} cached)", self.bakes.len(), self.to_bake(), self.bakes.len() - self.to_bake())?;
            for b in &self.bakes {
                let state = if b.cached { "cached" } else { "bake  " };
                writeln!(f, "  {state} {:<28} {}  ({})", b.product.to_string(), b.key, b.reason)?;
            }
        }
        writeln!(f, "pipeline variants: {}", self.variants.len())?;
        for (i, v) in self.variants.iter().enumerate() {
            writeln!(f, "  [{i}] {v}")?;
        }
        Ok(())
    }
}
