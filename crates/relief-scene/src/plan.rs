//! The planner: from scenes, the fewest bakes and pipeline variants that show them.

use std::fmt;
use std::path::PathBuf;

use relief_field::Edge;
use relief_field::procedural::{Generator, WaveShape};

use crate::cache::Cache;
use crate::hash::{Key, KeyHasher};
use crate::{HeightSource, Mesh, Scene, SceneError, Shadows, Technique};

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
    /// MikkTSpace tangents for a glTF mesh that has none.
    Tangents,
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
            Product::Tangents => "tangents",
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
            Product::Tangents => f.write_str("mesh tangents"),
        }
    }
}

/// The parameters a bake reads beyond its input products (what the cache key covers).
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
    /// A map baked from the height product at `input` (an index into [`Plan::bakes`]).
    FromHeight {
        /// The height bake.
        input: usize,
        /// Physical amplitude (used only by products that depend on it).
        amplitude: f32,
        /// Edge rule.
        edge: Edge,
        /// Normal filter name (normal maps only).
        filter: &'static str,
        /// Horizon search distance (horizon maps only).
        max_distance: Option<f32>,
    },
    /// Ambient occlusion from the horizon bake at `input`.
    FromHorizon {
        /// The horizon bake.
        input: usize,
    },
    /// Tangents for a glTF file.
    Mesh {
        /// The files of the mesh (the glTF and its buffers).
        files: Vec<PathBuf>,
    },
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
}

impl fmt::Display for Features {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts: Vec<String> = vec!["blinn-phong".into()];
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
    /// The ambient-occlusion map.
    pub ambient_occlusion: Option<usize>,
    /// The mesh tangents.
    pub tangents: Option<usize>,
    /// Index into [`Plan::variants`].
    pub variant: usize,
}

impl SceneMaps {
    /// The bakes the scene shows directly (not those only baked as inputs).
    #[must_use]
    pub fn shown(&self) -> Vec<usize> {
        [self.height, self.normal, self.cone, self.min_max, self.horizon, self.ambient_occlusion, self.tangents]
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
}

fn height_key(h: &mut KeyHasher, source: &HeightSource, depth: bool) -> Result<(), SceneError> {
    match source {
        HeightSource::None => {}
        HeightSource::File(path) => {
            h.file("file", path).map_err(|e| SceneError::BadFile { file: path.clone(), message: e.to_string() })?;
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

fn edge_name(e: Edge) -> &'static str {
    match e {
        Edge::Clamp => "clamp",
        Edge::Wrap => "wrap",
        Edge::Mirror => "mirror",
    }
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

    fn derived(&mut self, scene: &Scene, height: usize, product: Product, reason: String) -> usize {
        let m = &scene.material;
        let mut h = KeyHasher::new(product.kind(), product.version());
        h.key("height", self.plan.bakes[height].key).str("edge", edge_name(m.edge));
        let mut filter = "";
        let mut max_distance = None;
        if product.depends_on_amplitude() {
            h.f32("amplitude", m.amplitude);
        }
        match product {
            Product::NormalMap => {
                filter = m.normal_filter.name();
                h.str("filter", filter);
            }
            Product::HorizonMaps { directions } => {
                h.u64("directions", directions.into());
                if let Shadows::Horizon { max_distance: Some(d), .. } = scene.shadows {
                    h.f32("max_distance", d);
                    max_distance = Some(d);
                }
            }
            _ => {}
        }
        let recipe = Recipe::FromHeight { input: height, amplitude: m.amplitude, edge: m.edge, filter, max_distance };
        self.add(product, recipe, h.finish(), reason)
    }
}

impl Plan {
    /// Plans one scene.
    ///
    /// # Errors
    /// [`SceneError::BadFile`] when an input file cannot be read for hashing.
    pub fn new(scene: &Scene, cache: &Cache) -> Result<Plan, SceneError> {
        Plan::for_scenes(std::slice::from_ref(scene), cache)
    }

    /// Plans several scenes at once, sharing bakes and variants between them.
    ///
    /// The rules: the height field only where a parallax technique or parallax shadows trace it,
    /// or another map is baked from it; a normal map only where lighting uses one and the scene
    /// supplies none; a cone map only for cone techniques; a min-max pyramid only for maxmip;
    /// horizon maps (and AO) only with horizon shadows, with the directions asked for; tangents
    /// only for a glTF mesh without them under a tangent-space technique or self-shadowing.
    ///
    /// # Errors
    /// [`SceneError::BadFile`] when an input file cannot be read for hashing.
    pub fn for_scenes(scenes: &[Scene], cache: &Cache) -> Result<Plan, SceneError> {
        let mut b = Builder { cache, plan: Plan { bakes: vec![], variants: vec![], scenes: vec![] } };
        for scene in scenes {
            let m = &scene.material;
            let t = scene.technique;
            let mut maps = SceneMaps::default();
            let horizon_dirs = match scene.shadows {
                Shadows::Horizon { directions, .. } => Some(directions),
                _ => None,
            };
            let parallax_shadows = matches!(scene.shadows, Shadows::Parallax { .. });
            let wants_normal = t.uses_normal_map() && m.normal_map.is_none();
            let traces = t.is_parallax() || parallax_shadows;
            let needs_height =
                traces || wants_normal || t.needs_cone_map() || t.needs_min_max() || horizon_dirs.is_some();

            let recipe = match &m.height {
                HeightSource::File(path) => Some(Recipe::HeightFile { path: path.clone(), depth: m.depth }),
                HeightSource::Procedural { generator, size } => {
                    Some(Recipe::HeightProcedural { generator: *generator, size: *size })
                }
                HeightSource::None => None,
            };
            let height = match recipe {
                Some(recipe) if needs_height => {
                    let mut h = KeyHasher::new(Product::Height.kind(), Product::Height.version());
                    height_key(&mut h, &m.height, m.depth)?;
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
                if wants_normal {
                    maps.normal = Some(b.derived(scene, hi, Product::NormalMap, format!("`{t}` lights with a normal map")));
                }
                if t.needs_cone_map() {
                    let p = Product::ConeMap { relaxed: t == Technique::RelaxedCone };
                    maps.cone = Some(b.derived(scene, hi, p, format!("`{t}` steps along cones")));
                }
                if t.needs_min_max() {
                    maps.min_max = Some(b.derived(scene, hi, Product::MinMaxPyramid, "maxmip traverses it".into()));
                }
                if let Some(directions) = horizon_dirs {
                    let hz = b.derived(scene, hi, Product::HorizonMaps { directions }, "horizon shadows".into());
                    maps.horizon = Some(hz);
                    let key = KeyHasher::new("ao", Product::AmbientOcclusion.version()).key("horizon", b.plan.bakes[hz].key).finish();
                    let why = "ambient occlusion from the horizon maps (exports carry it; renders leave it out)";
                    maps.ambient_occlusion =
                        Some(b.add(Product::AmbientOcclusion, Recipe::FromHorizon { input: hz }, key, why.into()));
                }
            }
            let tangent_frame = t.is_tangent_space() || scene.shadows != Shadows::None;
            if let Mesh::Gltf { info, .. } = &scene.mesh
                && tangent_frame
                && !info.all_have_tangents()
            {
                let mut h = KeyHasher::new(Product::Tangents.kind(), Product::Tangents.version());
                h.str("method", "mikktspace");
                for f in &info.files {
                    h.file("mesh", f).map_err(|e| SceneError::BadFile { file: f.clone(), message: e.to_string() })?;
                }
                let recipe = Recipe::Mesh { files: info.files.clone() };
                maps.tangents = Some(b.add(Product::Tangents, recipe, h.finish(), "the mesh has no TANGENT".into()));
            }
            let features = Features {
                normal_map: t.uses_normal_map(),
                parallax: t.is_parallax().then_some(t),
                parallax_shadows,
                horizon_directions: horizon_dirs,
                albedo_texture: matches!(m.albedo, crate::Albedo::Texture(_)),
                point_lights: scene.lights.iter().any(|l| matches!(l, crate::Light::Point { .. })),
                directional_lights: scene.lights.iter().any(|l| matches!(l, crate::Light::Directional { .. })),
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
