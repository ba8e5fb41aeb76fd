//! The products of a plan as typed values: what each stage bakes, as that stage's own type, from
//! the bake to the renderer. [`Map`]s (plain float arrays) appear only at the disk boundary: the
//! cache stores a product as maps and rebuilds the typed value when it reads them back.

use glam::Vec3;
use relief_field::{Edge, HeightField};
use relief_horizon::{HorizonMap, TextureRange};
use relief_normal::{MipLevel, NormalMap};
use relief_parallax::cone::{ConeMap, RelaxedConeMap};
use relief_parallax::pyramid::{Level, MinMaxPyramid};

use crate::bake::BakeError;
use crate::cache::Map;
use crate::plan::Product;

/// Cosine-weighted ambient visibility per texel (1 = open sky), row-major, row 0 at `v = 0`, as
/// [`HorizonMap::ambient_occlusion`] computes it.
#[derive(Debug, Clone, PartialEq)]
pub struct AmbientOcclusionMap {
    /// Texels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Visibility per texel, in `[0, 1]`.
    pub visibility: Vec<f32>,
}

/// One baked product, as its stage made it.
#[derive(Debug, Clone, PartialEq)]
pub enum ProductData {
    /// The height field.
    Height(HeightField),
    /// A tangent-space normal map (Y+), baked from heights or decoded from the scene's file.
    NormalMap(NormalMap),
    /// A normal map's mip chain, level 0 first (relief-normal's unnormalised means, whose lengths
    /// Toksvig's correction reads).
    NormalMips(Vec<MipLevel>),
    /// An exact cone map.
    ConeMap(ConeMap),
    /// A relaxed cone map.
    RelaxedConeMap(RelaxedConeMap),
    /// The min-max pyramid.
    MinMaxPyramid(MinMaxPyramid),
    /// Horizon maps.
    HorizonMap(HorizonMap),
    /// Ambient visibility from the horizon maps.
    AmbientOcclusion(AmbientOcclusionMap),
}

/// What a product's stored maps need to be read back that the maps themselves do not say: the
/// layout of the field it was baked from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Layout {
    /// The height field's size in texels.
    pub field_size: (u32, u32),
    /// The edge rule of the bake.
    pub edge: Edge,
}

fn map(width: u32, height: u32, channels: u32, data: Vec<f32>) -> Map {
    Map { width, height, channels, data }
}

impl ProductData {
    /// Which product this is.
    #[must_use]
    pub fn product(&self) -> Product {
        match self {
            ProductData::Height(_) => Product::Height,
            ProductData::NormalMap(_) => Product::NormalMap,
            ProductData::NormalMips(_) => Product::NormalMips,
            ProductData::ConeMap(_) => Product::ConeMap { relaxed: false },
            ProductData::RelaxedConeMap(_) => Product::ConeMap { relaxed: true },
            ProductData::MinMaxPyramid(_) => Product::MinMaxPyramid,
            ProductData::HorizonMap(h) => Product::HorizonMaps { directions: h.directions().count() },
            ProductData::AmbientOcclusion(_) => Product::AmbientOcclusion,
        }
    }

    /// Whether every value is finite (stages promise it; a substituted baker might not keep it).
    #[must_use]
    pub fn is_finite(&self) -> bool {
        let normals = |n: &NormalMap| n.as_slice().iter().all(|v| v.is_finite());
        match self {
            ProductData::Height(f) => f.as_slice().iter().all(|v| v.is_finite()),
            ProductData::NormalMap(n) => normals(n),
            ProductData::NormalMips(levels) => {
                levels.iter().all(|l| normals(&l.normals) && l.length.iter().all(|v| v.is_finite()))
            }
            ProductData::ConeMap(c) => c.as_slice().iter().flatten().all(|v| v.is_finite()),
            ProductData::RelaxedConeMap(c) => c.as_slice().iter().all(|v| v.is_finite()),
            ProductData::MinMaxPyramid(p) => {
                p.levels().iter().all(|l| l.min.iter().chain(&l.max).all(|v| v.is_finite()))
            }
            ProductData::HorizonMap(h) => h.as_slice().iter().all(|v| v.is_finite()),
            ProductData::AmbientOcclusion(a) => a.visibility.iter().all(|v| v.is_finite()),
        }
    }

    /// The maps the cache stores: heights one channel; normals `(x, y, z)`; mips `(x, y, z,
    /// length)` per level; cones `(ratio, top)` per cell entry or one ratio per texel; the
    /// pyramid `(min, max)` per level; horizon maps their signed RGBA textures; AO one channel.
    #[must_use]
    pub(crate) fn to_maps(&self) -> Vec<Map> {
        let normals = |n: &NormalMap| n.as_slice().iter().flat_map(|v| v.to_array()).collect();
        match self {
            ProductData::Height(f) => vec![map(f.width(), f.height(), 1, f.as_slice().to_vec())],
            ProductData::NormalMap(n) => vec![map(n.width(), n.height(), 3, normals(n))],
            ProductData::NormalMips(levels) => levels
                .iter()
                .map(|l| {
                    let data = l.normals.as_slice().iter().zip(&l.length).flat_map(|(n, len)| [n.x, n.y, n.z, *len]).collect();
                    map(l.normals.width(), l.normals.height(), 4, data)
                })
                .collect(),
            ProductData::ConeMap(c) => {
                let (w, h) = c.size();
                vec![map(w, h, 2, c.as_slice().iter().flatten().copied().collect())]
            }
            ProductData::RelaxedConeMap(c) => {
                let (w, h) = c.size();
                vec![map(w, h, 1, c.as_slice().to_vec())]
            }
            ProductData::MinMaxPyramid(p) => p
                .levels()
                .iter()
                .map(|l| map(l.width, l.height, 2, l.min.iter().zip(&l.max).flat_map(|(a, b)| [*a, *b]).collect()))
                .collect(),
            ProductData::HorizonMap(h) => (0..h.directions().textures())
                .map(|i| {
                    let data = h.texture(i, TextureRange::Signed).expect("every index below textures() exists");
                    map(h.width(), h.height(), 4, data)
                })
                .collect(),
            ProductData::AmbientOcclusion(a) => vec![map(a.width, a.height, 1, a.visibility.clone())],
        }
    }

    /// Rebuilds a `product` from the maps [`ProductData::to_maps`] made, checking every shape and
    /// value as the product's own constructor does.
    ///
    /// # Errors
    /// [`BakeError::Stored`] when the maps do not describe such a product, or the stage's error.
    pub(crate) fn from_maps(product: Product, layout: Option<Layout>, maps: Vec<Map>) -> Result<Self, BakeError> {
        let stored = |why: String| BakeError::Stored { product, why };
        let shape = |m: &Map, channels: u32| -> Result<(), BakeError> {
            if m.channels == channels {
                Ok(())
            } else {
                Err(stored(format!("{} channels, expected {channels}", m.channels)))
            }
        };
        let layout = || layout.ok_or_else(|| stored("the layout of its height field is unknown".into()));
        let one = |maps: Vec<Map>| -> Result<Map, BakeError> {
            let n = maps.len();
            let mut it = maps.into_iter();
            match (it.next(), n) {
                (Some(m), 1) => Ok(m),
                _ => Err(stored(format!("{n} maps, expected 1"))),
            }
        };
        let vec3s = |data: &[f32], stride: usize| data.chunks_exact(stride).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
        Ok(match product {
            Product::Height => {
                let m = one(maps)?;
                shape(&m, 1)?;
                ProductData::Height(HeightField::new(m.width, m.height, m.data)?)
            }
            Product::NormalMap => {
                let m = one(maps)?;
                shape(&m, 3)?;
                ProductData::NormalMap(NormalMap::from_stored(m.width, m.height, vec3s(&m.data, 3))?)
            }
            Product::NormalMips => {
                let mut levels = Vec::with_capacity(maps.len());
                for m in &maps {
                    shape(m, 4)?;
                    let normals = NormalMap::from_stored(m.width, m.height, vec3s(&m.data, 4))?;
                    levels.push(MipLevel::new(normals, m.data.chunks_exact(4).map(|c| c[3]).collect())?);
                }
                if levels.is_empty() {
                    return Err(stored("no levels".into()));
                }
                ProductData::NormalMips(levels)
            }
            Product::ConeMap { relaxed: false } => {
                let m = one(maps)?;
                shape(&m, 2)?;
                let l = layout()?;
                ProductData::ConeMap(ConeMap::from_parts(l.field_size.0, l.field_size.1, l.edge, m.data.chunks_exact(2).map(|p| [p[0], p[1]]).collect())?)
            }
            Product::ConeMap { relaxed: true } => {
                let m = one(maps)?;
                shape(&m, 1)?;
                ProductData::RelaxedConeMap(RelaxedConeMap::from_parts(m.width, m.height, layout()?.edge, m.data)?)
            }
            Product::MinMaxPyramid => {
                let l = layout()?;
                let mut levels = Vec::with_capacity(maps.len());
                for m in maps {
                    shape(&m, 2)?;
                    let (min, max) = m.data.chunks_exact(2).map(|p| (p[0], p[1])).unzip();
                    levels.push(Level { width: m.width, height: m.height, min, max });
                }
                ProductData::MinMaxPyramid(MinMaxPyramid::from_levels(l.field_size.0, l.field_size.1, l.edge, levels)?)
            }
            Product::HorizonMaps { directions } => {
                let first = maps.first().ok_or_else(|| stored("no textures".into()))?;
                let (w, h) = (first.width, first.height);
                for m in &maps {
                    shape(m, 4)?;
                    if (m.width, m.height) != (w, h) {
                        return Err(stored("textures of different sizes".into()));
                    }
                }
                let map = HorizonMap::from_textures(w, h, &maps.into_iter().map(|m| m.data).collect::<Vec<_>>())?;
                if map.directions().count() != directions {
                    return Err(stored(format!("{} directions, expected {directions}", map.directions().count())));
                }
                ProductData::HorizonMap(map)
            }
            Product::AmbientOcclusion => {
                let m = one(maps)?;
                shape(&m, 1)?;
                if m.data.iter().any(|v| !(0.0..=1.0).contains(v)) {
                    return Err(stored("a visibility outside [0, 1]".into()));
                }
                ProductData::AmbientOcclusion(AmbientOcclusionMap { width: m.width, height: m.height, visibility: m.data })
            }
        })
    }
}
