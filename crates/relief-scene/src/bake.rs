//! Running a [`Plan`]: each bake is taken from the cache when it is there, else baked from its
//! inputs and stored.

use std::path::{Path, PathBuf};

use relief_field::{HeightField, Surface};

use crate::cache::{Cache, Map};
use crate::plan::{Bake, Plan, Product, Recipe};
use crate::{NormalFilter, SceneError};

/// The stages that do the baking. [`StageBakers`] runs relief's own crates; tests and other
/// front ends may substitute their own (to count calls, or to bake on a GPU).
///
/// Every map follows relief-field's conventions (row 0 at `v = 0`, tangent space `+x = +u`,
/// `+y = +v`); errors are one-line causes.
pub trait Bakers {
    /// Heights from an image file (`depth`: the file stores depth).
    ///
    /// # Errors
    /// The file cannot be read as heights.
    fn height_file(&self, path: &Path, depth: bool) -> Result<HeightField, String>;
    /// A tangent-space normal map, Y+: three channels `(x, y, z)`, unit length.
    ///
    /// # Errors
    /// The stage fails.
    fn normal_map(&self, surface: &Surface, filter: NormalFilter) -> Result<Map, String>;
    /// A cone map, ratios in UV units per unit of normalised height (independent of the
    /// amplitude): exact cones as two channels `(ratio, apex height)` per cell entry of the
    /// bilinear surface, relaxed cones as one ratio per texel.
    ///
    /// # Errors
    /// The stage fails.
    fn cone_map(&self, surface: &Surface, relaxed: bool) -> Result<Map, String>;
    /// The min-max pyramid, finest level first, two channels `(min, max)` per entry.
    ///
    /// # Errors
    /// The stage fails.
    fn min_max(&self, surface: &Surface) -> Result<Vec<Map>, String>;
    /// Horizon maps, `directions / 4` RGBA maps of signed `sin(alpha)`; channel `c` of map `i`
    /// holds azimuth `360 * (4 i + c) / directions` degrees from `+u` toward `+v`.
    ///
    /// # Errors
    /// The stage fails.
    fn horizon(&self, surface: &Surface, directions: u32, max_distance: Option<f32>) -> Result<Vec<Map>, String>;
    /// Ambient visibility (1 = open sky) from horizon maps as [`Bakers::horizon`] returns them.
    ///
    /// # Errors
    /// The stage fails.
    fn ambient_occlusion(&self, horizon: &[Map]) -> Result<Map, String>;
    /// Per primitive, MikkTSpace tangents `(x, y, z, w)` as a `count x 1` map of four channels.
    ///
    /// # Errors
    /// The mesh cannot be read or has no UVs.
    fn tangents(&self, files: &[PathBuf]) -> Result<Vec<Map>, String>;
}

/// Whether a bake of a run came from the cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Baked now (and stored).
    Baked,
    /// Read from the cache.
    Cached,
    /// Left out by the caller (see [`execute_except`]); its maps are empty.
    Skipped,
}

/// The maps of a run, one entry per bake of the plan (same indices).
#[derive(Debug, Clone, PartialEq)]
pub struct Baked {
    /// The maps of each bake.
    pub maps: Vec<Vec<Map>>,
    /// What happened to each bake.
    pub outcomes: Vec<Outcome>,
}

impl Baked {
    /// How many bakes ran (were not cached).
    #[must_use]
    pub fn baked(&self) -> usize {
        self.outcomes.iter().filter(|o| **o == Outcome::Baked).count()
    }

    /// How many came from the cache.
    #[must_use]
    pub fn cached(&self) -> usize {
        self.outcomes.iter().filter(|o| **o == Outcome::Cached).count()
    }
}

fn stage_error(bake: &Bake, message: String) -> SceneError {
    SceneError::Bake { product: bake.product.to_string(), message }
}

fn height_of(maps: &[Map]) -> Result<HeightField, String> {
    let m = maps.first().ok_or("its height field was skipped")?;
    HeightField::new(m.width, m.height, m.data.clone()).map_err(|e| e.to_string())
}

/// Runs `plan`: every bake is read from `cache` when present, else baked with `bakers` (its
/// inputs first) and stored. `progress` hears about each bake as it finishes.
///
/// # Errors
/// [`SceneError::Bake`] when a stage fails, [`SceneError::Cache`] when an entry cannot be stored.
pub fn execute(
    plan: &Plan,
    cache: &Cache,
    bakers: &dyn Bakers,
    progress: &mut dyn FnMut(&Bake, Outcome),
) -> Result<Baked, SceneError> {
    execute_except(plan, cache, bakers, &|_| false, progress)
}

/// [`execute`], leaving out the bakes `skip` names (for example mesh tangents when only maps are
/// exported). A skipped bake gets no maps and [`Outcome::Skipped`]; a bake that reads a skipped
/// one fails.
///
/// # Errors
/// As [`execute`].
pub fn execute_except(
    plan: &Plan,
    cache: &Cache,
    bakers: &dyn Bakers,
    skip: &dyn Fn(&Bake) -> bool,
    progress: &mut dyn FnMut(&Bake, Outcome),
) -> Result<Baked, SceneError> {
    let mut maps: Vec<Vec<Map>> = Vec::with_capacity(plan.bakes.len());
    let mut outcomes = Vec::with_capacity(plan.bakes.len());
    for bake in &plan.bakes {
        let kind = bake.product.kind();
        if skip(bake) {
            maps.push(Vec::new());
            outcomes.push(Outcome::Skipped);
            progress(bake, Outcome::Skipped);
            continue;
        }
        if let Some(m) = cache.load(kind, bake.key) {
            maps.push(m);
            outcomes.push(Outcome::Cached);
            progress(bake, Outcome::Cached);
            continue;
        }
        let made = run_one(bake, &maps, bakers).map_err(|m| stage_error(bake, m))?;
        if made.is_empty() {
            return Err(stage_error(bake, "the stage returned no map".into()));
        }
        if made.iter().any(|m| m.data.iter().any(|v| !v.is_finite())) {
            return Err(stage_error(bake, "the stage returned a NaN or infinite value".into()));
        }
        cache.store(kind, bake.key, &made)?;
        maps.push(made);
        outcomes.push(Outcome::Baked);
        progress(bake, Outcome::Baked);
    }
    Ok(Baked { maps, outcomes })
}

fn run_one(bake: &Bake, done: &[Vec<Map>], bakers: &dyn Bakers) -> Result<Vec<Map>, String> {
    let input = |i: usize| {
        done.get(i).filter(|m| !m.is_empty()).ok_or_else(|| "an input was skipped or planned after its user".to_string())
    };
    match &bake.recipe {
        Recipe::HeightFile { path, depth } => {
            let f = bakers.height_file(path, *depth)?;
            Ok(vec![Map::new(f.width(), f.height(), 1, f.into_vec()).map_err(|e| e.to_string())?])
        }
        Recipe::HeightProcedural { generator, size } => {
            let f = generator.generate(*size, *size).map_err(|e| e.to_string())?;
            Ok(vec![Map::new(f.width(), f.height(), 1, f.into_vec()).map_err(|e| e.to_string())?])
        }
        Recipe::FromHeight { input: i, amplitude, edge, filter, max_distance } => {
            let field = height_of(input(*i)?)?;
            let surface = Surface::new(field, *amplitude, *edge).map_err(|e| e.to_string())?;
            match bake.product {
                Product::NormalMap => {
                    let filter = match *filter {
                        "central" => NormalFilter::Central,
                        "sobel5" => NormalFilter::Sobel5,
                        "scharr" => NormalFilter::Scharr,
                        "prewitt" => NormalFilter::Prewitt,
                        _ => NormalFilter::Sobel3,
                    };
                    Ok(vec![bakers.normal_map(&surface, filter)?])
                }
                Product::ConeMap { relaxed } => Ok(vec![bakers.cone_map(&surface, relaxed)?]),
                Product::MinMaxPyramid => bakers.min_max(&surface),
                Product::HorizonMaps { directions } => bakers.horizon(&surface, directions, *max_distance),
                other => Err(format!("{other} is not baked from heights")),
            }
        }
        Recipe::FromHorizon { input: i } => Ok(vec![bakers.ambient_occlusion(input(*i)?)?]),
        Recipe::Mesh { files } => bakers.tangents(files),
    }
}

/// The bakers of relief's own stage crates.
#[derive(Debug, Clone, Copy, Default)]
pub struct StageBakers;

impl Bakers for StageBakers {
    fn height_file(&self, path: &Path, depth: bool) -> Result<HeightField, String> {
        let opts = relief_io::HeightReadOptions { depth, ..Default::default() };
        relief_io::read_height(path, &opts).map_err(|e| e.to_string())
    }

    fn normal_map(&self, surface: &Surface, filter: NormalFilter) -> Result<Map, String> {
        crate::stages::normal_map(surface, filter)
    }

    fn cone_map(&self, surface: &Surface, relaxed: bool) -> Result<Map, String> {
        crate::stages::cone_map(surface, relaxed)
    }

    fn min_max(&self, surface: &Surface) -> Result<Vec<Map>, String> {
        crate::stages::min_max(surface)
    }

    fn horizon(&self, surface: &Surface, directions: u32, max_distance: Option<f32>) -> Result<Vec<Map>, String> {
        use relief_horizon::{Directions, HorizonOptions, Method, TextureRange};
        let d = Directions::try_from_count(directions).map_err(|e| e.to_string())?;
        let mut opts = HorizonOptions::new(d);
        if let Some(m) = max_distance {
            opts = opts.try_with_max_distance(m).map_err(|e| e.to_string())?;
        }
        let map = relief_horizon::bake(surface, &opts, Method::Sweep);
        (0..d.textures())
            .map(|i| {
                let data = map.texture(i, TextureRange::Signed).map_err(|e| e.to_string())?;
                Map::new(map.width(), map.height(), 4, data).map_err(|e| e.to_string())
            })
            .collect()
    }

    fn ambient_occlusion(&self, horizon: &[Map]) -> Result<Map, String> {
        use relief_horizon::{Directions, HorizonMap};
        let first = horizon.first().ok_or("no horizon maps")?;
        let d = Directions::try_from_count(4 * horizon.len() as u32).map_err(|e| e.to_string())?;
        let (w, h) = (first.width, first.height);
        let n = w as usize * h as usize;
        let count = d.count() as usize;
        let mut sin_alpha = vec![0.0f32; n * count];
        for (i, m) in horizon.iter().enumerate() {
            if m.width != w || m.height != h || m.channels != 4 {
                return Err("horizon maps of different shapes".into());
            }
            for t in 0..n {
                for c in 0..4 {
                    sin_alpha[t * count + 4 * i + c] = m.data[t * 4 + c];
                }
            }
        }
        let map = HorizonMap::from_sin_alpha(w, h, d, sin_alpha).map_err(|e| e.to_string())?;
        Map::new(w, h, 1, map.ambient_occlusion()).map_err(|e| e.to_string())
    }

    fn tangents(&self, files: &[PathBuf]) -> Result<Vec<Map>, String> {
        crate::stages::tangents(files)
    }
}
