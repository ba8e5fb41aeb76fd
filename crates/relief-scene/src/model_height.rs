//! Parallax and horizon shadows for a glTF model's own materials.
//!
//! glTF has no height-map slot, so a model's material gets its heights, in this order:
//! 1. named for it from outside: a scene's `[materials."NAME"]` (or `[materials.INDEX]`) table,
//!    or `relief render model.glb --height-map MATERIAL=FILE` ([`HeightOverride`]);
//! 2. named in the material's `extras` ([`relief_io::gltf::ReliefExtras`]):
//!    `"extras": {"relief": {"height_map": "bricks_h.png", "amplitude": 0.02, "depth": false}}`,
//!    the URI relative to the glTF file's folder;
//! 3. rebuilt from the material's `normalTexture` (its `scale` applied) by relief-normal's
//!    inverse (`height = "from-normal-map"`, `Recipe::HeightFromModelNormals`), scaled to
//!    `[0, 1]`.
//!
//! The depth of a height of 1 ([`MaterialRelief::amplitude`], UV units as everywhere in relief)
//! is the one named (with the height map, in the extras' `amplitude`, a scene table's
//! `amplitude`); else, for heights rebuilt from the normal map, the relief that map describes
//! ([`natural_relief`]: the parallax then agrees with the normal map's shading); else
//! [`DEFAULT_AMPLITUDE`].
//!
//! A material with none of these (no height named and no normal map) stays as
//! [`Model::material`](crate::Model) made it; [`Model::with_technique`](crate::Model::with_technique)
//! and [`Model::with_shadows`] say in [`Model::notes`] which parts stay normal-mapped or flat.
//!
//! # Bakes
//! [`Model::plan`] plans every material's bakes at once with the scene planner ([`Plan`]),
//! one planned scene per material that traces or shadows, so the cache keys and reuse are the
//! scenes' own: a second render bakes nothing. A material's own normal texture is drawn as
//! [`Model::load`] decoded it, so no normal map is baked for it; a material with a height map and
//! no normal texture gets the normal map baked from its heights. **Horizon maps are flat**:
//! relief-horizon's sweep over the material's height field in its own UV square (the mesh-exact
//! bake, `Recipe::MeshHorizonMaps`, is for a scene's one mesh), exact where the asset's UV
//! mapping is close to isometric, as the lecture's tangent-space horizon mapping assumes.
//! [`Model::use_bakes`] puts the maps into the parts' materials.

use std::path::{Path, PathBuf};

use relief_io::gltf::GltfFile;
use relief_render::Technique;

use crate::bake::Baked;
use crate::cache::Cache;
use crate::model::{Model, ModelPart};
use crate::plan::{Plan, Purpose};
use crate::{HeightSource, MaterialSource, MeshSource, ModelNormalMap, Primitive, Scene, SceneError, Shadows};

/// The depth of a height of 1 (UV units) of a model material's heights when none is named: what
/// a scene's `[material]` gets.
pub const DEFAULT_AMPLITUDE: f32 = 0.05;

/// The largest side of the normal-map level [`natural_relief`] integrates.
const RELIEF_LEVEL_SIDE: u32 = 128;

/// The height, in UV units, of the relief a normal map describes: the map (or its first mip
/// level at most 128 texels a side, so that loading a model stays quick) integrated by
/// relief-normal's inverse with the material's edge rule, tallest minus lowest. Mip levels
/// average away detail finer than their texels, so for a larger map this is a slight
/// underestimate. `None` for a flat map or when the inverse fails.
#[must_use]
pub fn natural_relief(material: &relief_render::Material) -> Option<f32> {
    let map = material.normal_map.as_ref()?;
    let small = |m: &relief_normal::NormalMap| m.width().max(m.height()) <= RELIEF_LEVEL_SIDE;
    let level = if small(map) { map } else { material.normal_mips.iter().map(|l| &l.normals).find(|m| small(m))? };
    let opts = relief_normal::InverseOptions { edge: material.edge, ..Default::default() };
    let relief = relief_normal::height_from_normals(level, &opts).ok()?.relief();
    (relief.is_finite() && relief > 1e-6).then_some(relief.min(1.0))
}

/// One of a model's materials, as a scene or the command line names it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MaterialKey {
    /// Its index in the file's `materials`.
    Index(usize),
    /// Its `name`.
    Name(String),
}

impl MaterialKey {
    /// A name, or an index where the text is all digits.
    #[must_use]
    pub fn parse(text: &str) -> MaterialKey {
        match text.parse::<usize>() {
            Ok(i) if text.bytes().all(|b| b.is_ascii_digit()) => MaterialKey::Index(i),
            _ => MaterialKey::Name(text.to_string()),
        }
    }

    fn matches(&self, index: Option<usize>, name: Option<&str>) -> bool {
        match self {
            MaterialKey::Index(i) => index == Some(*i),
            MaterialKey::Name(n) => name == Some(n.as_str()),
        }
    }
}

impl std::fmt::Display for MaterialKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MaterialKey::Index(i) => write!(f, "material {i}"),
            MaterialKey::Name(n) => write!(f, "material \"{n}\""),
        }
    }
}

/// A height map named for one of a model's materials from outside the file.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightOverride {
    /// The material.
    pub material: MaterialKey,
    /// The image (PNG, JPEG, EXR), laid out like the material's textures; `None` keeps the
    /// material's heights (from its extras or its normal map) and sets only their amplitude.
    pub height_map: Option<PathBuf>,
    /// The image stores depth (white = deep).
    pub depth: bool,
    /// Displacement of a height of 1 in UV units; `None` keeps the material's (its extras', else
    /// its normal map's relief, else [`DEFAULT_AMPLITUDE`]).
    pub amplitude: Option<f32>,
}

/// Where a model material's heights come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ModelHeight {
    /// None: the material is drawn without parallax or self-shadowing.
    None,
    /// An image file.
    File {
        /// The image.
        path: PathBuf,
        /// It stores depth.
        depth: bool,
    },
    /// Rebuilt from the material's own normal texture.
    FromNormalMap,
}

/// The relief of one of a model's materials: where its heights come from and how deep they are.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialRelief {
    /// The material's index in the file (`None`: glTF's default material).
    pub index: Option<usize>,
    /// Its name, if it has one.
    pub name: Option<String>,
    /// `material M ("name")`, for messages.
    pub describe: String,
    /// Its heights.
    pub height: ModelHeight,
    /// Displacement of a height of 1, in UV units.
    pub amplitude: f32,
    /// Its own normal texture, when it has one (drawn as loaded; heights may be rebuilt from it).
    pub normal: Option<ModelNormalMap>,
}

fn missing(file: &Path, material: &str, by: &str) -> SceneError {
    SceneError::BadFile {
        file: file.to_path_buf(),
        source: format!("{material}: the height map {by} does not exist").into(),
    }
}

/// Whether a part has texture coordinates (tangent space needs them).
fn part_has_uv(scene: &Scene, part: &ModelPart) -> bool {
    match &scene.mesh {
        MeshSource::Gltf { info, .. } => {
            info.primitives.iter().any(|p| p.mesh == part.mesh_index && p.primitive == part.primitive && p.has_uv)
        }
        MeshSource::Primitive(_) => true,
    }
}

/// Every distinct material of `parts`, its heights from its extras, else its normal map.
pub(crate) fn reliefs(path: &Path, file: &GltfFile, parts: &[ModelPart], base: &Path, gltf_files: &[PathBuf]) -> Result<Vec<MaterialRelief>, SceneError> {
    let mut out: Vec<MaterialRelief> = Vec::new();
    for part in parts {
        let g = &part.gltf_material;
        if out.iter().any(|r| r.index == g.index) {
            continue;
        }
        let normal = g.normal_texture.as_ref().map(|t| {
            let mut files = gltf_files.to_vec();
            files.extend(file.image_path(t.image, Some(base)));
            ModelNormalMap { gltf: path.to_path_buf(), primitive: (part.mesh_index, part.primitive), files }
        });
        let extras = g.relief.as_ref();
        let (height, amplitude) = match extras.and_then(|r| r.height_map.as_ref()) {
            Some(uri) => {
                let file = base.join(uri);
                if !file.is_file() {
                    return Err(missing(&file, &g.describe(), &format!("its extras name ({})", path.display())));
                }
                (ModelHeight::File { path: file, depth: extras.is_some_and(|r| r.depth) }, extras.and_then(|r| r.amplitude))
            }
            None if normal.is_some() => {
                let named = extras.and_then(|r| r.amplitude);
                (ModelHeight::FromNormalMap, named.or_else(|| natural_relief(&part.material)))
            }
            None => (ModelHeight::None, None),
        };
        out.push(MaterialRelief {
            index: g.index,
            name: g.name.clone(),
            describe: g.describe(),
            height,
            amplitude: amplitude.unwrap_or(DEFAULT_AMPLITUDE),
            normal,
        });
    }
    Ok(out)
}

impl Model {
    /// The same model with height maps named for some of its materials (a scene's
    /// `[materials.X]` tables, `--height-map`); they replace the extras' and the rebuilt heights.
    ///
    /// # Errors
    /// [`SceneError::Conflict`] when a key names no material of the model (the message lists
    /// them); [`SceneError::BadFile`] naming the file and the material when a height map does
    /// not exist, or an amplitude is not finite and >= 0.
    pub fn with_heights(mut self, overrides: &[HeightOverride]) -> Result<Model, SceneError> {
        for o in overrides {
            let Some(r) = self.reliefs.iter_mut().find(|r| o.material.matches(r.index, r.name.as_deref())) else {
                let known: Vec<&str> = self.reliefs.iter().map(|r| r.describe.as_str()).collect();
                return Err(SceneError::Conflict {
                    message: format!("{}: the model has no {}; its materials: {}", self.scene.path.display(), o.material, known.join(", ")),
                });
            };
            if let Some(h) = o.height_map.as_ref().filter(|h| !h.is_file()) {
                return Err(missing(h, &r.describe, "named for it"));
            }
            if let Some(a) = o.amplitude {
                if !(a.is_finite() && a >= 0.0) {
                    return Err(SceneError::BadFile {
                        file: o.height_map.clone().unwrap_or_else(|| self.scene.path.clone()),
                        source: format!("{}: amplitude must be finite and >= 0 (UV units), got {a}", r.describe).into(),
                    });
                }
                r.amplitude = a;
            }
            if let Some(h) = &o.height_map {
                r.height = ModelHeight::File { path: h.clone(), depth: o.depth };
                if !self.files.contains(h) {
                    self.files.push(h.clone());
                }
            }
        }
        Ok(self)
    }

    /// The reliefs that trace or shadow under the scene's technique and shadows, with the parts
    /// (indices) that use each: only parts with texture coordinates.
    fn traced(&self) -> Vec<(usize, Vec<usize>)> {
        let s = &self.scene;
        if !(s.technique.is_parallax() || s.shadows != Shadows::None) {
            return Vec::new();
        }
        self.reliefs
            .iter()
            .enumerate()
            .filter(|(_, r)| r.height != ModelHeight::None)
            .map(|(i, r)| {
                let parts = (0..self.parts.len())
                    .filter(|&p| self.parts[p].gltf_material.index == r.index && part_has_uv(s, &self.parts[p]))
                    .collect::<Vec<_>>();
                (i, parts)
            })
            .filter(|(_, parts)| !parts.is_empty())
            .collect()
    }

    /// The scene the planner plans for one material: the model's technique, shadows, options,
    /// lights and camera, the material's heights, on the plane (so its horizon maps are flat).
    fn material_scene(&self, relief: &MaterialRelief, part: &ModelPart) -> Scene {
        let height = match &relief.height {
            ModelHeight::None => HeightSource::None,
            ModelHeight::File { path, .. } => HeightSource::File(path.clone()),
            ModelHeight::FromNormalMap => HeightSource::FromNormalMap,
        };
        let material = MaterialSource {
            height,
            depth: matches!(relief.height, ModelHeight::File { depth: true, .. }),
            amplitude: relief.amplitude,
            edge: part.material.edge,
            model_normal: relief.normal.clone(),
            ..MaterialSource::default()
        };
        Scene { mesh: MeshSource::Primitive(Primitive::Plane), material, ..self.scene.clone() }
    }

    /// Plans the bakes of every material that traces or shadows under the model's technique and
    /// shadows (one planned scene per such material, in the order of [`Model::reliefs`]);
    /// empty when none does.
    ///
    /// # Errors
    /// [`SceneError::BadFile`] when an input file cannot be read for hashing.
    pub fn plan(&self, cache: &Cache) -> Result<Plan, SceneError> {
        let scenes: Vec<Scene> =
            self.traced().into_iter().map(|(r, parts)| self.material_scene(&self.reliefs[r], &self.parts[parts[0]])).collect();
        Plan::for_scenes(&scenes, cache, Purpose::Render)
    }

    /// Puts the maps of `run` (a run of [`Model::plan`]'s plan) into the parts' materials: the
    /// heights, cone maps, pyramid and horizon maps, the technique's parameters, and a normal
    /// map baked from the heights where the material has none of its own.
    ///
    /// # Errors
    /// [`SceneError::Conflict`] when the plan is not this model's; [`SceneError::BadFile`] naming
    /// the model when a map does not fit the renderer.
    pub fn use_bakes(&mut self, plan: &Plan, run: &Baked) -> Result<(), SceneError> {
        let traced = self.traced();
        if plan.scenes.len() != traced.len() || plan.purpose != Purpose::Render {
            return Err(SceneError::Conflict { message: "the plan was not made by this model's Model::plan".into() });
        }
        let t = self.scene.technique;
        for (k, (r, parts)) in traced.into_iter().enumerate() {
            let scene = self.material_scene(&self.reliefs[r], &self.parts[parts[0]]);
            let what = self.reliefs[r].describe.clone();
            let bad = |e: &dyn std::fmt::Display| SceneError::BadFile {
                file: self.scene.path.clone(),
                source: format!("{what}: {e}").into(),
            };
            let baked = crate::render::material(&scene, &plan.scenes[k], run).map_err(|e| bad(&crate::error_chain(&e)))?;
            for p in parts {
                let m = &mut self.parts[p].material;
                m.height = baked.height.clone();
                m.cone_map = baked.cone_map.clone();
                m.relaxed_cone_map = baked.relaxed_cone_map.clone();
                m.min_max_pyramid = baked.min_max_pyramid.clone();
                m.horizon_map = baked.horizon_map.clone();
                m.horizon_softness = baked.horizon_softness;
                m.horizon_format = baked.horizon_format;
                m.parallax = baked.parallax;
                if m.normal_map.is_none() && baked.normal_map.is_some() {
                    m.normal_map = baked.normal_map.clone();
                    m.normal_mips = baked.normal_mips.clone();
                }
                if t.is_parallax() || (t == Technique::Normal && m.normal_map.is_some()) {
                    m.technique = t;
                }
                m.validate().map_err(|e| bad(&e))?;
            }
        }
        Ok(())
    }

    /// A scene whose `[mesh]` is a glTF file and which has `[materials]` tables: the model
    /// drawn with its own materials and the scene's camera, lights, output size, technique,
    /// shadows and switches, the tables' heights in place of the extras' or the rebuilt ones.
    ///
    /// # Errors
    /// [`SceneError::Conflict`] when the scene has no `[materials]` or no glTF mesh, a table
    /// names no material of the file, or the technique or shadows have nothing to trace; and as
    /// [`Model::load`] and [`Model::with_heights`].
    pub fn from_scene(scene: &Scene) -> Result<Model, SceneError> {
        let (Some(overrides), MeshSource::Gltf { path, .. }) = (&scene.model_materials, &scene.mesh) else {
            return Err(SceneError::Conflict {
                message: format!("{}: only a scene with [mesh] gltf and [materials] draws a model's own materials", scene.path.display()),
            });
        };
        let mut model = Model::load(path)?;
        let s = &mut model.scene;
        (s.camera, s.lights, s.size, s.params, s.options) = (scene.camera, scene.lights.clone(), scene.size, scene.params, scene.options);
        let in_scene = |e: SceneError| match e {
            SceneError::Conflict { message } => SceneError::Conflict { message: format!("{}: {message}", scene.path.display()) },
            e => e,
        };
        let model = model.with_heights(overrides).map_err(in_scene)?;
        model.with_technique(scene.technique).map_err(in_scene)?.with_shadows(scene.shadows).map_err(in_scene)
    }

    /// Notes the parts a technique or shadows cannot reach: no height to trace and none to
    /// rebuild, or no texture coordinates.
    pub(crate) fn note_untraced(&mut self, what: &str) {
        let mut notes = Vec::new();
        for part in &self.parts {
            let g = &part.gltf_material;
            let relief = self.reliefs.iter().find(|r| r.index == g.index);
            let why = if !part_has_uv(&self.scene, part) {
                Some("has no texture coordinates")
            } else if relief.is_none_or(|r| r.height == ModelHeight::None) {
                Some("has no height map and no normal map to rebuild one from")
            } else {
                None
            };
            if let Some(why) = why {
                let stays = if part.material.normal_map.is_some() { "stays normal-mapped" } else { "is drawn without it" };
                notes.push(format!("mesh {} primitive {} ({}) {why}; {what}: it {stays}", part.mesh_index, part.primitive, g.describe()));
            }
        }
        for n in notes {
            if !self.notes.contains(&n) {
                self.notes.push(n);
            }
        }
    }

    /// Whether some part can trace or shadow (has a height and texture coordinates).
    pub(crate) fn any_traceable(&self) -> bool {
        self.parts.iter().any(|p| {
            part_has_uv(&self.scene, p)
                && self.reliefs.iter().any(|r| r.index == p.gltf_material.index && r.height != ModelHeight::None)
        })
    }

    /// The same model with self-shadowing: every part whose material has (or can rebuild) a
    /// height; [`Model::notes`] says which parts stay without.
    ///
    /// # Errors
    /// [`SceneError::Conflict`] when shadows are asked for and no part has a height to shadow.
    pub fn with_shadows(mut self, shadows: Shadows) -> Result<Model, SceneError> {
        if shadows != Shadows::None && !self.any_traceable() {
            return Err(SceneError::Conflict {
                message: format!(
                    "{}: self-shadowing needs heights, but no material of the model has a height map or a normal map to rebuild one from; name one with --height-map MATERIAL=FILE",
                    self.scene.path.display()
                ),
            });
        }
        self.scene.shadows = shadows;
        if shadows != Shadows::None {
            self.note_untraced("self-shadowing");
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::natural_relief;
    use relief_field::procedural::Bumps;
    use relief_field::{Edge, Surface};
    use relief_normal::{Filter, NormalOptions, Threads};

    fn material(side: u32, amplitude: f32) -> relief_render::Material {
        let field = Bumps::default().generate(side, side).unwrap();
        let map = relief_normal::normal_map(&Surface::new(field, amplitude, Edge::Wrap).unwrap(), &NormalOptions { filter: Filter::Central, depth: false, threads: Threads::All });
        let normal_mips = map.mip_chain().into_iter().skip(1).collect();
        relief_render::Material { normal_map: Some(map), normal_mips, edge: Edge::Wrap, ..Default::default() }
    }

    #[test]
    fn a_large_map_is_measured_on_a_small_level_close_to_its_full_relief() {
        let m = material(256, 0.05);
        let full = relief_normal::height_from_normals(m.normal_map.as_ref().unwrap(), &relief_normal::InverseOptions { edge: Edge::Wrap, ..Default::default() })
            .unwrap()
            .relief();
        let small = natural_relief(&m).unwrap();
        eprintln!("relief of a 256^2 bumps map: {small:.5} from its 128^2 level, {full:.5} at full size");
        assert!(small <= full * 1.02 && small > 0.8 * full, "{small} vs {full}");
        // Twice the amplitude, twice the relief; a flat map has none.
        let twice = natural_relief(&material(256, 0.1)).unwrap();
        assert!((twice / small - 2.0).abs() < 0.05, "{twice} vs {small}");
        assert_eq!(natural_relief(&material(16, 0.0)), None);
    }
}
