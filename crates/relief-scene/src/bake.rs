//! Running a [`Plan`]: each bake is taken from the cache when it is there, else baked from its
//! inputs and stored. Products stay typed ([`ProductData`]) from the stage to the caller.

use std::path::Path;

use glam::Vec3;
use relief_field::{HeightField, Surface};
use relief_horizon::{Directions, HorizonMap, HorizonOptions};
use relief_normal::{Filter, MipLevel, NormalMap, NormalOptions};
use relief_parallax::MapKind;
use relief_parallax::cone::{ConeMap, RelaxedConeMap};
use relief_parallax::pyramid::MinMaxPyramid;

use crate::{MeshSource, SceneError};
use crate::cache::Cache;
use crate::error::Cause;
use crate::plan::{Bake, Plan, Product, Recipe};
use crate::product::{AmbientOcclusionMap, Layout, ProductData};

/// Why one bake failed.
#[derive(Debug, thiserror::Error)]
pub enum BakeError {
    /// Reading an input file failed.
    #[error(transparent)]
    Io(#[from] relief_io::IoError),
    /// A height field or surface was refused.
    #[error(transparent)]
    Field(#[from] relief_field::FieldError),
    /// The normal-map stage refused.
    #[error(transparent)]
    Normal(#[from] relief_normal::NormalError),
    /// The parallax stage refused.
    #[error(transparent)]
    Parallax(#[from] relief_parallax::ParallaxError),
    /// The horizon stage refused.
    #[error(transparent)]
    Horizon(#[from] relief_horizon::HorizonError),
    /// A mesh file for a mesh bake could not be read.
    #[error(transparent)]
    Gltf(#[from] relief_io::gltf::GltfError),
    /// A mesh for a mesh bake is not a valid mesh.
    #[error(transparent)]
    Tangent(#[from] relief_tangent::TangentError),
    /// The mesh bake refused.
    #[error(transparent)]
    MeshBake(#[from] relief_bake::BakeError),
    /// The normal bake from a detailed mesh refused.
    #[error(transparent)]
    NormalFromMesh(#[from] relief_bake::normals::NormalBakeError),
    /// A baker other than relief's own failed.
    #[error(transparent)]
    Custom(Cause),
    /// A baker returned a NaN or an infinity.
    #[error("the stage returned a NaN or infinite value")]
    NotFinite,
    /// A baker returned another product than the one asked for.
    #[error("the stage returned a {got}, not a {want}")]
    WrongProduct {
        /// What the plan asked for.
        want: Product,
        /// What came back.
        got: Product,
    },
    /// An input of the bake is not in the run (skipped by a custom run, or planned after it).
    #[error("its input, bake {0}, is not in the run")]
    MissingInput(usize),
    /// Maps read back (from the cache) that do not describe the product.
    #[error("stored {product} does not fit: {why}")]
    Stored {
        /// What was read.
        product: Product,
        /// What does not fit.
        why: String,
    },
}

/// The stages that do the baking. [`StageBakers`] runs relief's own crates; tests and other
/// front ends may substitute their own (to count calls, or to bake on a GPU).
///
/// Every product follows relief-field's conventions (row 0 at `v = 0`, tangent space `+x = +u`,
/// `+y = +v`, heights not depths).
pub trait Bakers {
    /// Heights from an image file (`depth`: the file stores depth).
    ///
    /// # Errors
    /// The file cannot be read as heights.
    fn height_file(&self, path: &Path, depth: bool) -> Result<HeightField, BakeError>;
    /// A supplied normal-map image decoded into unit Y+ normals (`y_down`: a DirectX-style map,
    /// whose green channel is mirrored).
    ///
    /// # Errors
    /// The file cannot be read as a normal map.
    fn normal_file(&self, path: &Path, y_down: bool) -> Result<NormalMap, BakeError>;
    /// Heights integrated from a normal map's slopes (relief-normal's least-squares inverse, with
    /// `edge` as its boundary condition), scaled to `[0, 1]` (a flat map gives zeros).
    ///
    /// # Errors
    /// The stage fails.
    fn height_from_normals(&self, map: &NormalMap, edge: relief_field::Edge) -> Result<HeightField, BakeError> {
        let opts = relief_normal::InverseOptions { edge, ..Default::default() };
        Ok(relief_normal::height_from_normals(map, &opts)?.to_field(None)?.0)
    }
    /// A tangent-space normal map, Y+, unit length.
    ///
    /// # Errors
    /// The stage fails.
    fn normal_map(&self, surface: &Surface, filter: Filter) -> Result<NormalMap, BakeError>;
    /// The mip chain of a normal map, level 0 first.
    ///
    /// # Errors
    /// The stage fails.
    fn normal_mips(&self, map: &NormalMap) -> Result<Vec<MipLevel>, BakeError>;
    /// Exact cones (ratios in UV units per unit of normalised height, independent of the
    /// amplitude).
    ///
    /// # Errors
    /// The stage fails.
    fn cone_map(&self, surface: &Surface) -> Result<ConeMap, BakeError>;
    /// Relaxed cones, one ratio per texel.
    ///
    /// # Errors
    /// The stage fails.
    fn relaxed_cone_map(&self, surface: &Surface) -> Result<RelaxedConeMap, BakeError>;
    /// The min-max pyramid.
    ///
    /// # Errors
    /// The stage fails.
    fn min_max(&self, surface: &Surface) -> Result<MinMaxPyramid, BakeError>;
    /// Horizon maps with `directions` azimuths.
    ///
    /// # Errors
    /// The stage fails.
    fn horizon(&self, surface: &Surface, directions: Directions, max_distance: Option<f32>) -> Result<HorizonMap, BakeError>;
    /// Horizon maps with `directions` azimuths baked on `mesh` displaced by `surface`
    /// (relief-bake; the atlas at the field's size, the amplitude turned into world units by the
    /// mesh's own UV-to-world scale), fitted to `azimuth_samples` horizons per interval, searched
    /// within `max_distance` (UV units) or over the whole mesh.
    ///
    /// # Errors
    /// The stage fails.
    fn mesh_horizon(
        &self,
        mesh: &relief_tangent::SplitMesh,
        surface: &Surface,
        directions: Directions,
        azimuth_samples: u32,
        max_distance: Option<f32>,
    ) -> Result<HorizonMap, BakeError> {
        let options = relief_bake::horizon::MeshHorizonOptions { directions, azimuth_samples, max_distance, ..Default::default() };
        Ok(relief_bake::horizon::bake(mesh, surface, &options)?.map)
    }
    /// A normal map of `size` x `size` texels baked from the detailed mesh `high` onto `low`'s
    /// UV layout, in `low`'s MikkTSpace frame (relief-bake's high -> low bake, its default search
    /// distance). Texels whose ray finds nothing stay flat.
    ///
    /// # Errors
    /// The stage fails.
    fn normal_from_mesh(&self, low: &relief_tangent::SplitMesh, high: &relief_tangent::Mesh, size: u32) -> Result<NormalMap, BakeError> {
        let options = relief_bake::normals::NormalBakeOptions::new(size, size);
        Ok(relief_bake::normals::bake(low, high, &options)?.map)
    }
    /// Ambient visibility (1 = open sky) from horizon maps.
    ///
    /// # Errors
    /// The stage fails.
    fn ambient_occlusion(&self, horizon: &HorizonMap) -> Result<AmbientOcclusionMap, BakeError>;
}

/// Whether a bake of a run came from the cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Baked now (and stored).
    Baked,
    /// Read from the cache.
    Cached,
}

/// The products of a run, one per bake of the plan (same indices).
#[derive(Debug, Clone, PartialEq)]
pub struct Baked {
    /// The product of each bake.
    pub products: Vec<ProductData>,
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

    /// The product of bake `index`, if the run has it.
    #[must_use]
    pub fn get(&self, index: usize) -> Option<&ProductData> {
        self.products.get(index)
    }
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
    let mut products: Vec<ProductData> = Vec::with_capacity(plan.bakes.len());
    let mut outcomes = Vec::with_capacity(plan.bakes.len());
    for bake in &plan.bakes {
        let fail = |source: BakeError| SceneError::Bake { product: bake.product, source };
        let layout = layout(bake, &products);
        // A damaged or stale entry counts as absent: it is baked again and overwritten.
        let cached = cache
            .load(bake.product.kind(), bake.key)
            .and_then(|maps| ProductData::from_maps(bake.product, layout, maps).ok());
        if let Some(p) = cached {
            products.push(p);
            outcomes.push(Outcome::Cached);
            progress(bake, Outcome::Cached);
            continue;
        }
        let made = run_one(bake, &products, bakers).map_err(fail)?;
        if made.product() != bake.product {
            return Err(fail(BakeError::WrongProduct { want: bake.product, got: made.product() }));
        }
        if !made.is_finite() {
            return Err(fail(BakeError::NotFinite));
        }
        cache.store(bake.product.kind(), bake.key, &made.to_maps())?;
        products.push(made);
        outcomes.push(Outcome::Baked);
        progress(bake, Outcome::Baked);
    }
    Ok(Baked { products, outcomes })
}

/// The field layout a stored product needs to be read back (cone maps and pyramids store cells,
/// not texels).
fn layout(bake: &Bake, done: &[ProductData]) -> Option<Layout> {
    let edge = match bake.recipe {
        Recipe::ConeMap { edge, .. } | Recipe::MinMaxPyramid { edge, .. } => edge,
        _ => return None,
    };
    match done.get(bake.recipe.height_input()?)? {
        ProductData::Height(f) => Some(Layout { field_size: f.size(), edge }),
        _ => None,
    }
}

fn run_one(bake: &Bake, done: &[ProductData], bakers: &dyn Bakers) -> Result<ProductData, BakeError> {
    let input = |i: usize| done.get(i).ok_or(BakeError::MissingInput(i));
    let surface = |i: usize, amplitude: f32, edge| -> Result<Surface, BakeError> {
        match input(i)? {
            ProductData::Height(f) => Ok(Surface::new(f.clone(), amplitude, edge)?),
            other => Err(BakeError::WrongProduct { want: Product::Height, got: other.product() }),
        }
    };
    Ok(match &bake.recipe {
        Recipe::HeightFile { path, depth } => ProductData::Height(bakers.height_file(path, *depth)?),
        Recipe::HeightProcedural { generator, size } => ProductData::Height(generator.generate(*size, *size)?),
        Recipe::NormalFile { path, y_down } => ProductData::NormalMap(bakers.normal_file(path, *y_down)?),
        Recipe::HeightFromNormals { path, y_down, edge } => {
            let map = bakers.normal_file(path, *y_down)?;
            ProductData::Height(bakers.height_from_normals(&map, *edge)?)
        }
        Recipe::HeightFromModelNormals { gltf, primitive: (m, p), edge } => {
            let file = relief_io::gltf::GltfFile::read(gltf)?;
            let g = file.primitive_material(*m, *p)?;
            let t = g.normal_texture.as_ref().ok_or_else(|| {
                BakeError::Custom(format!("{}: {} has no normalTexture to integrate", gltf.display(), g.describe()).into())
            })?;
            let base = gltf.parent().filter(|b| !b.as_os_str().is_empty()).unwrap_or(Path::new("."));
            let img = file.texture_image(&g, t, Some(base), &relief_io::Limits::default())?;
            let map = crate::model::normal_map(&img, g.normal_scale)?;
            ProductData::Height(bakers.height_from_normals(&map, *edge)?)
        }
        Recipe::NormalMap { height, amplitude, edge, filter } => {
            ProductData::NormalMap(bakers.normal_map(&surface(*height, *amplitude, *edge)?, *filter)?)
        }
        // Cone maps and pyramids are in units of normalised height: the amplitude does not enter.
        Recipe::ConeMap { height, edge, relaxed: false } => ProductData::ConeMap(bakers.cone_map(&surface(*height, 1.0, *edge)?)?),
        Recipe::ConeMap { height, edge, relaxed: true } => {
            ProductData::RelaxedConeMap(bakers.relaxed_cone_map(&surface(*height, 1.0, *edge)?)?)
        }
        Recipe::MinMaxPyramid { height, edge } => ProductData::MinMaxPyramid(bakers.min_max(&surface(*height, 1.0, *edge)?)?),
        Recipe::HorizonMaps { height, amplitude, edge, directions, max_distance } => {
            let d = Directions::try_from_count(*directions)?;
            ProductData::HorizonMap(bakers.horizon(&surface(*height, *amplitude, *edge)?, d, *max_distance)?)
        }
        Recipe::MeshHorizonMaps { height, amplitude, edge, directions, mesh, uv_scale, azimuth_samples, max_distance, .. } => {
            let d = Directions::try_from_count(*directions)?;
            let split = crate::mesh_bake::split_mesh(mesh, *uv_scale)?;
            ProductData::HorizonMap(bakers.mesh_horizon(&split, &surface(*height, *amplitude, *edge)?, d, *azimuth_samples, *max_distance)?)
        }
        Recipe::NormalFromMesh { high, mesh, uv_scale, size } => {
            let low = crate::mesh_bake::split_mesh(mesh, *uv_scale)?;
            let info = relief_io::gltf::probe(high)?;
            let high = crate::mesh_bake::split_mesh(&MeshSource::Gltf { path: high.clone(), info }, 1.0)?;
            ProductData::NormalMap(bakers.normal_from_mesh(&low, &high.mesh, *size)?)
        }
        Recipe::AmbientOcclusion { horizon } => match input(*horizon)? {
            ProductData::HorizonMap(h) => ProductData::AmbientOcclusion(bakers.ambient_occlusion(h)?),
            other => return Err(BakeError::WrongProduct { want: Product::HorizonMaps { directions: 0 }, got: other.product() }),
        },
        Recipe::NormalMips { normal } => match input(*normal)? {
            ProductData::NormalMap(n) => ProductData::NormalMips(bakers.normal_mips(n)?),
            other => return Err(BakeError::WrongProduct { want: Product::NormalMap, got: other.product() }),
        },
    })
}

/// The bakers of relief's own stage crates.
#[derive(Debug, Clone, Copy, Default)]
pub struct StageBakers;

impl Bakers for StageBakers {
    fn height_file(&self, path: &Path, depth: bool) -> Result<HeightField, BakeError> {
        let opts = relief_io::HeightReadOptions { depth, ..Default::default() };
        Ok(relief_io::read_height(path, &opts)?)
    }

    fn normal_file(&self, path: &Path, y_down: bool) -> Result<NormalMap, BakeError> {
        let r = relief_io::read_raster(path, &relief_io::Limits::default())?;
        let c = usize::from(r.channels);
        if c < 3 {
            return Err(BakeError::Custom(format!("{} channels, a normal map needs RGB", r.channels).into()));
        }
        // `n = 2 c - 1`; a Y- (DirectX) map points green down v: mirror it into relief's Y+.
        // NormalMap::new renormalises, and a zero vector becomes +z.
        let normals = r
            .data
            .chunks_exact(c)
            .map(|t| {
                let g = if y_down { 1.0 - t[1] } else { t[1] };
                Vec3::new(2.0 * t[0] - 1.0, 2.0 * g - 1.0, 2.0 * t[2] - 1.0)
            })
            .collect();
        Ok(NormalMap::new(r.width, r.height, normals)?)
    }

    fn normal_map(&self, surface: &Surface, filter: Filter) -> Result<NormalMap, BakeError> {
        // Heights were already turned from depth on reading, so the stage sees heights.
        Ok(relief_normal::normal_map(surface, &NormalOptions { filter, ..Default::default() }))
    }

    fn normal_mips(&self, map: &NormalMap) -> Result<Vec<MipLevel>, BakeError> {
        Ok(map.mip_chain())
    }

    fn cone_map(&self, surface: &Surface) -> Result<ConeMap, BakeError> {
        Ok(ConeMap::bake(&surface.field, surface.edge, MapKind::Height))
    }

    fn relaxed_cone_map(&self, surface: &Surface) -> Result<RelaxedConeMap, BakeError> {
        Ok(RelaxedConeMap::bake(&surface.field, surface.edge, MapKind::Height))
    }

    fn min_max(&self, surface: &Surface) -> Result<MinMaxPyramid, BakeError> {
        Ok(MinMaxPyramid::new(&surface.field, surface.edge, MapKind::Height))
    }

    fn horizon(&self, surface: &Surface, directions: Directions, max_distance: Option<f32>) -> Result<HorizonMap, BakeError> {
        let mut opts = HorizonOptions::new(directions);
        if let Some(m) = max_distance {
            opts = opts.try_with_max_distance(m)?;
        }
        Ok(relief_horizon::bake(surface, &opts, relief_horizon::Method::Sweep))
    }

    fn ambient_occlusion(&self, horizon: &HorizonMap) -> Result<AmbientOcclusionMap, BakeError> {
        Ok(AmbientOcclusionMap { width: horizon.width(), height: horizon.height(), visibility: horizon.ambient_occlusion() })
    }
}
